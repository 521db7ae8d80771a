//! `.epf` Encoder Parameter Files (overview Annex C; `docs/BITSTREAM.md` §8.3): per-plane coding
//! parameters for the FBA encoder.
//!
//! Whitespace separated; `#` starts a comment line and `//` a comment to the end of the line (as
//! the overview's syntax listing annotates its lines). `FBM` starts a plane; every other tag
//! modifies the current plane. Tags are matched case-insensitively.

use std::io::{BufRead, Write};
use std::path::Path;

use super::lex::{self, LineReader, Token};
use super::write::write_atomically;
use super::{Error, Loaded, Pos, SourceInfo, SyntaxError, Warnings};
use crate::anim::{FrameRate, GroupMask, TimeCode};
use crate::standard::bap::BAP_GROUPS;
use crate::standard::fap::FAP_GROUPS;
use crate::standard::{NUM_BAP_GROUPS, NUM_BAPS, NUM_FAP_GROUPS, NUM_FAPS};

/// Number of low-level FAPs carried by `FIX`/`FIN`/`FPX`/`FPN` (FAPs 3–68).
pub const LOW_LEVEL_FAPS: usize = NUM_FAPS - 2;

/// The parameters of one plane (`FBM` … up to the next `FBM`).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct PlaneParams {
    /// `FBM`: fba_object_mask, 1 FAPs, 2 BAPs, 3 both.
    pub fba_mask: u8,
    /// `FFR`: the FAP frame number to take from the `.fap` file.
    pub face_frame: Option<u32>,
    /// `BFR`: the BAP frame number to take from the `.bap` file.
    pub body_frame: Option<u32>,
    /// `ISI`: is_intra.
    pub is_intra: bool,
    /// `FRR`.
    pub face_frame_rate: Option<FrameRate>,
    /// `BRR`.
    pub body_frame_rate: Option<FrameRate>,
    /// `TC`.
    pub face_time_code: Option<TimeCode>,
    /// `BTC` (reference parser only).
    pub body_time_code: Option<TimeCode>,
    /// `SKN`: number_of_frames_to_skip.
    pub face_skip_frames: Option<u32>,
    /// `BSK` (reference parser only).
    pub body_skip_frames: Option<u32>,
    /// `FMT`: the 10 FAP groups.
    pub fap_mask_types: Option<Vec<GroupMask>>,
    /// `BMT`: the 24 BAP groups (members in bitstream order).
    pub bap_mask_types: Option<Vec<GroupMask>>,
    /// `FQU`: fap_quant, 0–31.
    pub fap_quant: Option<u8>,
    /// `BQU`: bap_quant, 0–31.
    pub bap_quant: Option<u8>,
    /// `FIX`: I-frame maxima of FAPs 3–68 (QP units).
    pub fap_i_max: Option<Vec<i32>>,
    /// `FIN`: I-frame minima of FAPs 3–68.
    pub fap_i_min: Option<Vec<i32>>,
    /// `FPX`: P-frame maxima of FAPs 3–68.
    pub fap_p_max: Option<Vec<i32>>,
    /// `FPN`: P-frame minima of FAPs 3–68.
    pub fap_p_min: Option<Vec<i32>>,
    /// `BIX`: I-frame maxima of BAPs 1–296.
    pub bap_i_max: Option<Vec<i32>>,
    /// `BIN`.
    pub bap_i_min: Option<Vec<i32>>,
    /// `BPX`.
    pub bap_p_max: Option<Vec<i32>>,
    /// `BPN`.
    pub bap_p_min: Option<Vec<i32>>,
    /// `GDR`: fba_suggested_gender, 1 male, 0 female.
    pub gender: Option<bool>,
    /// `CDM`: coding type, 0 frame-based (predictive), 1 segment-based (DCT).
    pub coding_type: Option<u8>,
}

/// The whole file: one entry per plane.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct EncoderParams {
    pub planes: Vec<PlaneParams>,
}

/// An owned token.
#[derive(Debug, Clone)]
struct Tok {
    text: Vec<u8>,
    pos: Pos,
}

impl Tok {
    fn display(&self) -> String {
        Token {
            bytes: &self.text,
            pos: self.pos,
        }
        .display()
    }
}

/// The tokens of the whole file, a line at a time, without comments.
struct Toks<R> {
    lines: LineReader<R>,
    line: Vec<Tok>,
    at: usize,
    last_pos: Pos,
}

impl<R: BufRead> Toks<R> {
    fn new(reader: R, file: &str) -> Self {
        Toks {
            lines: LineReader::new(reader, file),
            line: Vec::new(),
            at: 0,
            last_pos: Pos { line: 1, col: 1 },
        }
    }

    /// Makes sure a token is at hand; false at the end of the input.
    fn fill(&mut self) -> Result<bool, Error> {
        while self.at >= self.line.len() {
            let Some(line) = self.lines.next_line()? else {
                return Ok(false);
            };
            self.line.clear();
            self.at = 0;
            self.last_pos = line.end_pos();
            if line.is_blank_or_comment() {
                continue;
            }
            for t in line.tokens() {
                if t.bytes.starts_with(b"//") {
                    break;
                }
                self.line.push(Tok {
                    text: t.bytes.to_vec(),
                    pos: t.pos,
                });
            }
        }
        Ok(true)
    }

    fn peek(&mut self) -> Result<Option<&Tok>, Error> {
        Ok(if self.fill()? {
            Some(&self.line[self.at])
        } else {
            None
        })
    }

    fn next(&mut self) -> Result<Option<Tok>, Error> {
        if !self.fill()? {
            return Ok(None);
        }
        self.at += 1;
        Ok(Some(self.line[self.at - 1].clone()))
    }
}

fn is_tag(t: &[u8]) -> bool {
    !t.is_empty() && t.iter().all(|b| b.is_ascii_alphabetic())
}

struct Parser<'w, R> {
    toks: Toks<R>,
    file: String,
    warnings: &'w mut Warnings,
}

impl<R: BufRead> Parser<'_, R> {
    fn err(&self, pos: Pos, kind: SyntaxError) -> Error {
        Error::syntax(&self.file, pos, kind)
    }

    /// Reads an integer argument of `tag` within `min..=max`.
    fn int(&mut self, tag: &str, what: &str, min: i64, max: i64) -> Result<i64, Error> {
        let Some(t) = self.toks.next()? else {
            let pos = self.toks.last_pos;
            return Err(self.err(
                pos,
                SyntaxError::MissingToken {
                    expected: format!("{what} for {tag}"),
                },
            ));
        };
        let Some(v) = lex::parse_int(&t.text) else {
            return Err(self.err(
                t.pos,
                SyntaxError::Expected {
                    expected: format!("{what} (a whole number) for {tag}"),
                    found: t.display(),
                },
            ));
        };
        if !(min..=max).contains(&v) {
            return Err(self.err(
                t.pos,
                SyntaxError::OutOfRange {
                    what: format!("{tag} {what}"),
                    value: v,
                    min,
                    max,
                },
            ));
        }
        Ok(v)
    }

    fn flag(&mut self, tag: &str, what: &str) -> Result<bool, Error> {
        Ok(self.int(tag, what, 0, 1)? == 1)
    }

    fn frame_rate(&mut self, tag: &str) -> Result<FrameRate, Error> {
        Ok(FrameRate {
            rate: self.int(tag, "frame_rate", 0, 255)? as u8,
            seconds: self.int(tag, "seconds", 0, 15)? as u8,
            frequency_offset: self.flag(tag, "frequency_offset")?,
        })
    }

    /// True when the token after the next one is a tag or the end: `FRR <n>` with a single
    /// argument, the overview's typo for `FFR <n>` in its minimal example.
    fn single_argument(&mut self) -> Result<bool, Error> {
        if !self.toks.fill()? {
            return Ok(false);
        }
        let at = self.toks.at;
        if at + 1 < self.toks.line.len() {
            return Ok(is_tag(&self.toks.line[at + 1].text));
        }
        // The argument ends its line: look at the next line's first token.
        let arg = self.toks.next()?.expect("filled above");
        let follows = self.toks.peek()?.is_none_or(|t| is_tag(&t.text));
        // Put the argument back in front of whatever is current.
        self.toks.line.insert(self.toks.at, arg);
        Ok(follows)
    }

    fn time_code(&mut self, tag: &str) -> Result<TimeCode, Error> {
        Ok(TimeCode {
            hours: self.int(tag, "hours", 0, 23)? as u8,
            minutes: self.int(tag, "minutes", 0, 59)? as u8,
            marker: self.flag(tag, "marker_bit")?,
            seconds: self.int(tag, "seconds", 0, 59)? as u8,
        })
    }

    fn ints(&mut self, tag: &str, n: usize) -> Result<Vec<i32>, Error> {
        (0..n)
            .map(|i| {
                self.int(
                    tag,
                    &format!("value {}", i + 1),
                    i64::from(i32::MIN),
                    i64::from(i32::MAX),
                )
                .map(|v| v as i32)
            })
            .collect()
    }

    fn group_masks(
        &mut self,
        tag: &str,
        sizes: &[usize],
        allow_type2: bool,
    ) -> Result<Vec<GroupMask>, Error> {
        let mut out = Vec::with_capacity(sizes.len());
        for (g, &size) in sizes.iter().enumerate() {
            let last = self.toks.last_pos;
            let pos = self.toks.peek()?.map_or(last, |t| t.pos);
            let mask_type = self.int(tag, &format!("mask type of group {}", g + 1), 0, 3)? as u8;
            if mask_type == 2 && !allow_type2 {
                return Err(self.err(
                    pos,
                    SyntaxError::Expected {
                        expected: "BAP mask type 0, 1 or 3 (type 2 exists only for FAPs)".into(),
                        found: "2".into(),
                    },
                ));
            }
            let mask = if mask_type == 1 || mask_type == 2 {
                (0..size)
                    .map(|i| self.flag(tag, &format!("group {} mask bit {}", g + 1, i + 1)))
                    .collect::<Result<_, _>>()?
            } else {
                Vec::new()
            };
            out.push(GroupMask { mask_type, mask });
        }
        Ok(out)
    }
}

/// Reads an `.epf` stream.
pub fn read_epf<R: BufRead>(reader: R, file: &str) -> Result<Loaded<EncoderParams>, Error> {
    let mut warnings = Warnings::new(file);
    let mut p = Parser {
        toks: Toks::new(reader, file),
        file: file.to_string(),
        warnings: &mut warnings,
    };
    let fap_sizes: Vec<usize> = FAP_GROUPS.iter().map(|g| g.members.len()).collect();
    let bap_sizes: Vec<usize> = BAP_GROUPS.iter().map(|g| g.members.len()).collect();
    debug_assert_eq!(fap_sizes.len(), NUM_FAP_GROUPS);
    debug_assert_eq!(bap_sizes.len(), NUM_BAP_GROUPS);

    let mut planes: Vec<PlaneParams> = Vec::new();
    while let Some(t) = p.toks.next()? {
        if !is_tag(&t.text) {
            return Err(p.err(
                t.pos,
                SyntaxError::Expected {
                    expected: "an EPF tag (FBM, FFR, ISI, …)".into(),
                    found: t.display(),
                },
            ));
        }
        let tag = String::from_utf8_lossy(&t.text).to_ascii_uppercase();
        if tag == "FBM" {
            let m = p.int("FBM", "fba_object_mask", 0, 3)? as u8;
            planes.push(PlaneParams {
                fba_mask: m,
                ..PlaneParams::default()
            });
            continue;
        }
        let Some(plane) = planes.last_mut() else {
            return Err(p.err(
                t.pos,
                SyntaxError::Expected {
                    expected: "FBM (each plane starts with FBM)".into(),
                    found: t.display(),
                },
            ));
        };
        let face = plane.fba_mask & 1 != 0;
        let body = plane.fba_mask & 2 != 0;
        let intra = plane.is_intra;
        let (needs_face, needs_body, intra_only) = match tag.as_str() {
            "FFR" | "FRR" | "TC" | "SKN" | "FQU" | "FMT" | "FIX" | "FIN" | "FPX" | "FPN" => {
                (true, false, !matches!(tag.as_str(), "FFR"))
            }
            "BFR" | "BRR" | "BTC" | "BSK" | "BQU" | "BMT" | "BIX" | "BIN" | "BPX" | "BPN" => {
                (false, true, !matches!(tag.as_str(), "BFR"))
            }
            "ISI" => (false, false, false),
            "GDR" | "CDM" => (false, false, true),
            _ => {
                return Err(p.err(t.pos, SyntaxError::UnknownTag { found: t.display() }));
            }
        };
        let frr_typo = tag == "FRR" && p.single_argument()?;
        let plane = planes.last_mut().expect("checked above");
        let mut ignored = false;
        if (needs_face && !face) || (needs_body && !body) {
            ignored = true;
        }
        match tag.as_str() {
            "FFR" => {
                plane.face_frame = Some(p.int("FFR", "frame number", 0, u32::MAX.into())? as u32)
            }
            "FRR" if frr_typo => {
                p.warnings.push(
                    "frr-typo",
                    t.pos,
                    "FRR with one argument read as FFR (the frame number), as in the overview's \
                     minimal example",
                );
                plane.face_frame = Some(p.int("FRR", "frame number", 0, u32::MAX.into())? as u32);
            }
            "BFR" => {
                plane.body_frame = Some(p.int("BFR", "frame number", 0, u32::MAX.into())? as u32)
            }
            "ISI" => plane.is_intra = p.flag("ISI", "is_intra")?,
            "FRR" => plane.face_frame_rate = Some(p.frame_rate("FRR")?),
            "BRR" => plane.body_frame_rate = Some(p.frame_rate("BRR")?),
            "TC" => plane.face_time_code = Some(p.time_code("TC")?),
            "BTC" => plane.body_time_code = Some(p.time_code("BTC")?),
            "SKN" => {
                plane.face_skip_frames =
                    Some(p.int("SKN", "frames to skip", 0, u32::MAX.into())? as u32)
            }
            "BSK" => {
                plane.body_skip_frames =
                    Some(p.int("BSK", "frames to skip", 0, u32::MAX.into())? as u32)
            }
            "FQU" => plane.fap_quant = Some(p.int("FQU", "fap_quant", 0, 31)? as u8),
            "BQU" => plane.bap_quant = Some(p.int("BQU", "bap_quant", 0, 31)? as u8),
            "FMT" => plane.fap_mask_types = Some(p.group_masks("FMT", &fap_sizes, true)?),
            "BMT" => plane.bap_mask_types = Some(p.group_masks("BMT", &bap_sizes, false)?),
            "FIX" => plane.fap_i_max = Some(p.ints("FIX", LOW_LEVEL_FAPS)?),
            "FIN" => plane.fap_i_min = Some(p.ints("FIN", LOW_LEVEL_FAPS)?),
            "FPX" => plane.fap_p_max = Some(p.ints("FPX", LOW_LEVEL_FAPS)?),
            "FPN" => plane.fap_p_min = Some(p.ints("FPN", LOW_LEVEL_FAPS)?),
            "BIX" => plane.bap_i_max = Some(p.ints("BIX", NUM_BAPS)?),
            "BIN" => plane.bap_i_min = Some(p.ints("BIN", NUM_BAPS)?),
            "BPX" => plane.bap_p_max = Some(p.ints("BPX", NUM_BAPS)?),
            "BPN" => plane.bap_p_min = Some(p.ints("BPN", NUM_BAPS)?),
            "GDR" => plane.gender = Some(p.flag("GDR", "gender")?),
            "CDM" => plane.coding_type = Some(p.int("CDM", "coding type", 0, 1)? as u8),
            _ => unreachable!("tags filtered above"),
        }
        if ignored {
            p.warnings.push(
                "epf-mask",
                t.pos,
                format!(
                    "{tag} is a {} tag but this plane's FBM {} carries no {}; kept, unused",
                    if needs_face { "FAP" } else { "BAP" },
                    plane.fba_mask,
                    if needs_face { "FAPs" } else { "BAPs" }
                ),
            );
        } else if intra_only && !intra && !frr_typo {
            p.warnings.push(
                "epf-intra-only",
                t.pos,
                format!("{tag} belongs only in an I-frame (after ISI 1); this plane is a P-frame"),
            );
        }
    }
    let params = EncoderParams { planes };
    Ok(Loaded {
        value: params,
        source: SourceInfo {
            format: "epf".into(),
            ..SourceInfo::default()
        },
        warnings: warnings.finish(),
    })
}

/// Reads an `.epf` file.
pub fn read_epf_file(path: &Path) -> Result<Loaded<EncoderParams>, Error> {
    let f = std::fs::File::open(path).map_err(|source| Error::Io {
        file: path.display().to_string(),
        source,
    })?;
    read_epf(
        std::io::BufReader::with_capacity(1 << 16, f),
        &path.display().to_string(),
    )
}

fn write_ints(w: &mut dyn Write, tag: &str, v: &Option<Vec<i32>>) -> std::io::Result<()> {
    if let Some(v) = v {
        write!(w, "{tag}")?;
        for x in v {
            write!(w, " {x}")?;
        }
        writeln!(w)?;
    }
    Ok(())
}

fn write_groups(w: &mut dyn Write, tag: &str, g: &Option<Vec<GroupMask>>) -> std::io::Result<()> {
    if let Some(g) = g {
        write!(w, "{tag}")?;
        for m in g {
            write!(w, " {}", m.mask_type)?;
            for b in &m.mask {
                write!(w, " {}", u8::from(*b))?;
            }
        }
        writeln!(w)?;
    }
    Ok(())
}

/// Writes an `.epf` stream: every plane, each field that is set, in the overview's order.
pub fn write_epf(params: &EncoderParams, w: &mut dyn Write) -> std::io::Result<()> {
    writeln!(w, "# fbaview encoder parameter file")?;
    for p in &params.planes {
        writeln!(w, "FBM {}", p.fba_mask)?;
        if let Some(n) = p.face_frame {
            writeln!(w, "FFR {n}")?;
        }
        if let Some(n) = p.body_frame {
            writeln!(w, "BFR {n}")?;
        }
        writeln!(w, "ISI {}", u8::from(p.is_intra))?;
        for (tag, r) in [("FRR", &p.face_frame_rate), ("BRR", &p.body_frame_rate)] {
            if let Some(r) = r {
                writeln!(
                    w,
                    "{tag} {} {} {}",
                    r.rate,
                    r.seconds,
                    u8::from(r.frequency_offset)
                )?;
            }
        }
        for (tag, t) in [("TC", &p.face_time_code), ("BTC", &p.body_time_code)] {
            if let Some(t) = t {
                writeln!(
                    w,
                    "{tag} {} {} {} {}",
                    t.hours,
                    t.minutes,
                    u8::from(t.marker),
                    t.seconds
                )?;
            }
        }
        for (tag, s) in [("SKN", p.face_skip_frames), ("BSK", p.body_skip_frames)] {
            if let Some(s) = s {
                writeln!(w, "{tag} {s}")?;
            }
        }
        write_groups(w, "FMT", &p.fap_mask_types)?;
        write_groups(w, "BMT", &p.bap_mask_types)?;
        if let Some(q) = p.fap_quant {
            writeln!(w, "FQU {q}")?;
        }
        if let Some(q) = p.bap_quant {
            writeln!(w, "BQU {q}")?;
        }
        write_ints(w, "FIX", &p.fap_i_max)?;
        write_ints(w, "FIN", &p.fap_i_min)?;
        write_ints(w, "FPX", &p.fap_p_max)?;
        write_ints(w, "FPN", &p.fap_p_min)?;
        write_ints(w, "BIX", &p.bap_i_max)?;
        write_ints(w, "BIN", &p.bap_i_min)?;
        write_ints(w, "BPX", &p.bap_p_max)?;
        write_ints(w, "BPN", &p.bap_p_min)?;
        if let Some(g) = p.gender {
            writeln!(w, "GDR {}", u8::from(g))?;
        }
        if let Some(c) = p.coding_type {
            writeln!(w, "CDM {c}")?;
        }
    }
    Ok(())
}

/// Writes an `.epf` file atomically.
pub fn write_epf_file(params: &EncoderParams, path: &Path) -> Result<(), Error> {
    write_atomically(path, |w| write_epf(params, w))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn read(s: &str) -> Loaded<EncoderParams> {
        read_epf(s.as_bytes(), "t.epf").unwrap_or_else(|e| panic!("{e}"))
    }

    /// The plausible minimal EPF of `docs/BITSTREAM.md` §8.3, with full range lists.
    fn example() -> String {
        let list = |v: i32| vec![v.to_string(); LOW_LEVEL_FAPS].join(" ");
        format!(
            "# plane 0: intra, FAPs only, 25 fps\nFBM 1\nFFR 0\nISI 1\nFRR 25 0 0\nFQU 1\n\
             FMT 0 3 3 3 3 3 3 3 3 3\nFIX {}\nFIN {}\nFPX {}\nFPN {}\nFBM 1\nFFR 1\nISI 0\n",
            list(1080),
            list(-1080),
            list(360),
            list(-360)
        )
    }

    #[test]
    fn reads_the_minimal_example() {
        let e = read(&example());
        assert!(e.warnings.is_empty(), "{:?}", e.warnings);
        let p = &e.value.planes;
        assert_eq!(p.len(), 2);
        assert_eq!(
            (p[0].fba_mask, p[0].face_frame, p[0].is_intra),
            (1, Some(0), true)
        );
        assert_eq!(
            p[0].face_frame_rate,
            Some(FrameRate {
                rate: 25,
                seconds: 0,
                frequency_offset: false
            })
        );
        assert_eq!(p[0].fap_quant, Some(1));
        let fmt = p[0].fap_mask_types.as_ref().unwrap();
        assert_eq!(fmt.len(), 10);
        assert_eq!(fmt[0].mask_type, 0);
        assert!(
            fmt[1..]
                .iter()
                .all(|g| g.mask_type == 3 && g.mask.is_empty())
        );
        assert_eq!(p[0].fap_i_max.as_ref().unwrap()[0], 1080);
        assert_eq!(p[0].fap_p_min.as_ref().unwrap()[65], -360);
        assert_eq!((p[1].face_frame, p[1].is_intra), (Some(1), false));
    }

    #[test]
    fn group_masks_follow_mask_types_1_and_2() {
        // Group 1 (2 FAPs) type 1 with its mask, group 2 (16 FAPs) type 2 with its mask.
        let g2 = "1 0 1 0 1 0 1 0 1 0 1 0 1 0 1 0";
        let e = read(&format!(
            "FBM 1\nFFR 0\nISI 1\nFMT 1 1 0 2 {g2} 0 0 0 0 0 0 0 0\n"
        ));
        let fmt = e.value.planes[0].fap_mask_types.clone().unwrap();
        assert_eq!(
            fmt[0],
            GroupMask {
                mask_type: 1,
                mask: vec![true, false]
            }
        );
        assert_eq!(fmt[1].mask_type, 2);
        assert_eq!(fmt[1].mask.len(), 16);
        assert!(fmt[1].mask[0] && !fmt[1].mask[1]);
        // BMT: group 6 (5 BAPs) type 1.
        let rest = " 0".repeat(17);
        let e = read(&format!(
            "FBM 2\nBFR 0\nISI 1\nBMT 0 0 0 0 0 1 1 0 0 1 0 3{rest}\n"
        ));
        let bmt = e.value.planes[0].bap_mask_types.clone().unwrap();
        assert_eq!(bmt.len(), 24);
        assert_eq!(bmt[5].mask, vec![true, false, false, true, false]);
        assert_eq!(bmt[6].mask_type, 3);
    }

    #[test]
    fn overview_frr_typo_and_comments() {
        let e = read("FBM 1 // each frame starts with this line\nFRR 7\nISI 0\n");
        assert_eq!(e.value.planes[0].face_frame, Some(7));
        assert!(e.warnings[0].message.contains("read as FFR"));
        // At the very end of the file too.
        let e = read("FBM 1\nISI 0\nFRR 9");
        assert_eq!(e.value.planes[0].face_frame, Some(9));
        // A real FRR spanning lines is not the typo.
        let e = read("FBM 1\nFFR 0\nISI 1\nFRR 30\n0 1\n");
        let r = e.value.planes[0].face_frame_rate.unwrap();
        assert_eq!((r.rate, r.seconds, r.frequency_offset), (30, 0, true));
        assert!((r.fps() - 29.97).abs() < 0.001);
    }

    #[test]
    fn warns_for_intra_only_tags_in_p_planes_and_tags_outside_fbm() {
        let e = read("FBM 1\nFFR 1\nISI 0\nFQU 2\nBQU 3\n");
        let m: Vec<&str> = e.warnings.iter().map(|w| w.message.as_str()).collect();
        assert!(m[0].contains("FQU belongs only in an I-frame"), "{m:?}");
        assert!(
            m[1].contains("BQU is a BAP tag but this plane's FBM 1"),
            "{m:?}"
        );
        assert_eq!(e.warnings[0].pos, Pos { line: 4, col: 1 });
    }

    #[test]
    fn write_read_round_trip() {
        let mut e = read(&example()).value;
        e.planes[1].body_frame = Some(3);
        e.planes[1].fba_mask = 3;
        e.planes[0].bap_i_max = Some((0..NUM_BAPS as i32).collect());
        e.planes[0].face_time_code = Some(TimeCode {
            hours: 1,
            minutes: 2,
            marker: true,
            seconds: 3,
        });
        e.planes[0].gender = Some(true);
        e.planes[0].coding_type = Some(0);
        e.planes[0].face_skip_frames = Some(15);
        let mut out = Vec::new();
        write_epf(&e, &mut out).unwrap();
        let back = read_epf(&out[..], "w.epf").unwrap();
        assert_eq!(back.value, e);
    }
}

//! `fbaview info`: format, version, name, rate, frames, the parameters ever active with the
//! value ranges seen, notes and warnings.

use serde::Serialize;

use crate::anim::{BapAngleUnit, EXPRESSION_SLOTS, Track, TrackKind, VISEME_SLOTS};
use crate::convention::{ConventionId, detect};
use crate::load::LoadedFile;
use crate::standard::bap::{BapKind, bap};
use crate::standard::expression::expression;
use crate::standard::fap::fap;
use crate::standard::viseme::viseme;

/// Statistics of one parameter over a track.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct ParamStats {
    pub number: u16,
    pub name: &'static str,
    /// Frames whose mask sets the parameter.
    pub frames_set: u64,
    pub min: f32,
    pub max: f32,
}

/// One track's summary.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct TrackInfo {
    pub fps: f64,
    /// Stored frames.
    pub frames: u64,
    pub first_frame: Option<u32>,
    pub last_frame: Option<u32>,
    pub duration_s: f64,
    pub distinct_masks: u64,
    /// Low-level FAPs or BAPs ever set, in number order.
    pub params: Vec<ParamStats>,
    /// Viseme numbers selected (FAP 1, select1 or select2), with names.
    pub visemes: Vec<String>,
    /// Expression numbers selected (FAP 2), with names.
    pub expressions: Vec<String>,
}

/// What `info` adds for an `.fba` stream.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct StreamSummary {
    pub planes: u64,
    pub i_planes: u64,
    pub bytes: u64,
    /// Average bits per plane (frame).
    pub bits_per_frame: f64,
    /// Distinct fap_quant / bap_quant values of the I-planes.
    pub fap_quant: Vec<u8>,
    pub bap_quant: Vec<u8>,
    /// `predictive` (the only mode fbaview decodes).
    pub coding_type: &'static str,
    pub frame_rate: Option<f64>,
    /// The BAP step table used to dequantise.
    pub bap_steps: &'static str,
}

/// Everything `info` says about one file.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct FileInfo {
    pub file: String,
    pub format: String,
    pub version: Option<String>,
    pub name: String,
    pub header_frames: Option<u64>,
    pub mask_entries: Option<usize>,
    /// The producer convention the file is read with (`crate::convention`).
    pub convention: &'static str,
    /// Why: the detection's evidence, or that `--convention` chose it.
    pub convention_evidence: String,
    /// Every convention the file's evidence allows.
    pub convention_fits: Vec<&'static str>,
    /// The BAP angle unit in effect.
    pub bap_angle_unit: Option<&'static str>,
    pub face: Option<TrackInfo>,
    pub body: Option<TrackInfo>,
    /// For `.fba` streams.
    pub stream: Option<StreamSummary>,
    /// Observations about the content (units, extension BAPs).
    pub notes: Vec<String>,
    pub warnings: Vec<String>,
}

fn track_info(track: &Track) -> TrackInfo {
    let kind = track.kind();
    let mut stats: Vec<Option<ParamStats>> = vec![None; kind.params()];
    let mut visemes = [false; 15];
    let mut expressions = [false; 7];
    for f in track.frames() {
        let mut at = 0;
        for p in f.mask.iter() {
            let w = kind.slot_width(p);
            let vals = &f.values[at..at + w];
            at += w;
            match (kind, p) {
                (TrackKind::Face, 0) => {
                    debug_assert_eq!(w, VISEME_SLOTS);
                    for &s in &vals[0..2] {
                        visemes[(s as usize).min(14)] = true;
                    }
                }
                (TrackKind::Face, 1) => {
                    debug_assert_eq!(w, EXPRESSION_SLOTS);
                    for &s in [&vals[0], &vals[2]] {
                        expressions[(s as usize).min(6)] = true;
                    }
                }
                _ => {
                    let v = vals[0];
                    let (number, name) = match kind {
                        TrackKind::Face => {
                            let d = fap(p as u8 + 1).expect("FAP index");
                            (u16::from(d.number), d.name)
                        }
                        TrackKind::Body => {
                            let d = bap(p as u16 + 1).expect("BAP index");
                            (d.number, d.name)
                        }
                    };
                    let s = stats[p].get_or_insert(ParamStats {
                        number,
                        name,
                        frames_set: 0,
                        min: v,
                        max: v,
                    });
                    s.frames_set += 1;
                    s.min = s.min.min(v);
                    s.max = s.max.max(v);
                }
            }
        }
    }
    let range = track.number_range();
    TrackInfo {
        fps: track.fps(),
        frames: track.len() as u64,
        first_frame: range.map(|r| r.0),
        last_frame: range.map(|r| r.1),
        duration_s: track.duration(),
        distinct_masks: track.distinct_masks() as u64,
        params: stats.into_iter().flatten().collect(),
        visemes: (0..15u8)
            .filter(|&i| visemes[usize::from(i)])
            .map(|i| format!("{i} {}", viseme(i).map_or("?", |v| v.name)))
            .collect(),
        expressions: (0..7u8)
            .filter(|&i| expressions[usize::from(i)])
            .map(|i| format!("{i} {}", expression(i).map_or("?", |e| e.name)))
            .collect(),
    }
}

/// No joint turns further than half a revolution: a rotational BAP (other than the root's
/// 184–186) beyond this many radians means the angle unit is wrong.
const PLAUSIBLE_JOINT_ANGLE: f64 = std::f64::consts::PI;

/// A root translation (181–183, mm) beyond this many millimetres is implausible (100 m).
const PLAUSIBLE_TRANSLATION_MM: f64 = 100_000.0;

/// Notes on BAP values: extension BAPs, and values that look implausible for the unit.
fn body_notes(body: &TrackInfo, unit: BapAngleUnit, notes: &mut Vec<String>) {
    let ext = body.params.iter().filter(|p| p.number > 186).count();
    if ext > 0 {
        notes.push(format!(
            "{ext} extension BAPs (187-296) are set; they are carried but move nothing"
        ));
    }
    let peak = |p: &ParamStats| f64::from(p.min.abs().max(p.max.abs()));
    let mut worst: Option<(&ParamStats, f64)> = None;
    for p in &body.params {
        let def = bap(p.number).expect("BAP number");
        match def.kind {
            BapKind::Rotation if !(184..=186).contains(&p.number) => {
                let rad = peak(p) * unit.radians_per_unit();
                if rad > PLAUSIBLE_JOINT_ANGLE && worst.is_none_or(|(_, w)| rad > w) {
                    worst = Some((p, rad));
                }
            }
            BapKind::Translation if peak(p) > PLAUSIBLE_TRANSLATION_MM => notes.push(format!(
                "BAP {} {} reaches {} mm; root translations are millimetres",
                p.number,
                p.name,
                peak(p)
            )),
            _ => {}
        }
    }
    let rotations = body
        .params
        .iter()
        .any(|p| bap(p.number).is_some_and(|d| d.kind == BapKind::Rotation));
    match worst {
        Some((p, rad)) => notes.push(format!(
            "BAP values look implausible for the angle unit {}: {} {} reaches {:.2} rad ({:.0} deg), more than half a turn; try --bap-angle-unit",
            unit.name(),
            p.number,
            p.name,
            rad,
            rad.to_degrees(),
        )),
        None if rotations => notes.push(format!(
            "BAP angles read as {} ({:.4e} rad per unit); every joint rotation stays within 180 deg",
            unit.name(),
            unit.radians_per_unit()
        )),
        None => {}
    }
}

fn stream_summary(s: &crate::load::StreamInfo) -> StreamSummary {
    let distinct = |get: &dyn Fn(&crate::codec::PlaneInfo) -> Option<u8>| {
        let mut v: Vec<u8> = s
            .planes
            .iter()
            .filter(|p| p.is_intra)
            .filter_map(get)
            .collect();
        v.sort_unstable();
        v.dedup();
        v
    };
    let bits: u64 = s.planes.iter().map(|p| p.bits).sum();
    StreamSummary {
        planes: s.planes.len() as u64,
        i_planes: s.planes.iter().filter(|p| p.is_intra).count() as u64,
        bytes: s.bytes as u64,
        bits_per_frame: if s.planes.is_empty() {
            0.0
        } else {
            bits as f64 / s.planes.len() as f64
        },
        fap_quant: distinct(&|p| p.fap_quant),
        bap_quant: distinct(&|p| p.bap_quant),
        coding_type: "predictive",
        frame_rate: s.frame_rate,
        bap_steps: s.bap_steps.name(),
    }
}

/// Computes the `info` report for one loaded file.
///
/// The convention is the one detected from the file unless `convention` forces one; the BAP
/// angle unit is that convention's for the file's version unless `unit` overrides it.
pub fn file_info(
    f: &LoadedFile,
    convention: Option<ConventionId>,
    unit: Option<BapAngleUnit>,
) -> FileInfo {
    let face = f.animation.face.as_ref().map(track_info);
    let body = f.animation.body.as_ref().map(track_info);
    let mut notes = Vec::new();
    let found = detect(f);
    let (id, evidence) = match convention {
        Some(c) if c != found.convention => (
            c,
            format!("--convention; the file points to {}", found.line()),
        ),
        Some(c) => (c, format!("--convention; {}", found.evidence)),
        None => {
            if let Some(n) = &found.note {
                notes.push(n.clone());
            }
            (found.convention, found.evidence.clone())
        }
    };
    let c = id.convention();
    let unit = unit.unwrap_or_else(|| c.bap_angle_unit.get(f.source.version.as_deref()));
    if let Some(b) = &body {
        if !c.reads_bap {
            notes.push(format!(
                "{} plays faces only: the body is read with the overview's table",
                c.player
            ));
        }
        body_notes(b, unit, &mut notes);
    }
    FileInfo {
        file: f.path.display().to_string(),
        format: f.source.format.clone(),
        version: f.source.version.clone(),
        name: f.animation.name.clone(),
        header_frames: f.source.header_frames,
        mask_entries: f.source.mask_len,
        convention: id.name(),
        convention_evidence: evidence,
        convention_fits: found.fits.iter().map(|c| c.name()).collect(),
        bap_angle_unit: body.as_ref().map(|_| unit.name()),
        face,
        body,
        stream: f.stream.as_ref().map(stream_summary),
        notes,
        warnings: f.warnings.iter().map(ToString::to_string).collect(),
    }
}

impl FileInfo {
    /// The human-readable report.
    pub fn to_text(&self) -> String {
        use std::fmt::Write;
        let mut s = String::new();
        let _ = writeln!(s, "{}", self.file);
        let _ = writeln!(
            s,
            "  format   {} {}",
            self.format,
            self.version.as_deref().unwrap_or("(no header)")
        );
        let _ = writeln!(s, "  name     {}", self.name);
        if let Some(n) = self.mask_entries {
            let _ = writeln!(s, "  masks    {n} entries");
        }
        if let Some(n) = self.header_frames {
            let _ = writeln!(s, "  header   {n} frames");
        }
        let _ = writeln!(
            s,
            "  convention  {} ({})",
            self.convention, self.convention_evidence
        );
        if self.convention_fits.len() > 1 {
            let _ = writeln!(s, "  fits     {}", self.convention_fits.join(", "));
        }
        if let Some(st) = &self.stream {
            let q = |v: &[u8]| {
                v.iter()
                    .map(ToString::to_string)
                    .collect::<Vec<_>>()
                    .join(",")
            };
            let _ = writeln!(
                s,
                "  stream   {} planes ({} I), {} bytes, {:.1} bits/frame, fap_quant [{}], \
                 bap_quant [{}], {} coding, BAP steps {}",
                st.planes,
                st.i_planes,
                st.bytes,
                st.bits_per_frame,
                q(&st.fap_quant),
                q(&st.bap_quant),
                st.coding_type,
                st.bap_steps
            );
        }
        for (label, t) in [("face", &self.face), ("body", &self.body)] {
            let Some(t) = t else { continue };
            let _ = writeln!(
                s,
                "  {label}     {} frames ({}..{}) at {} fps, {:.3} s, {} distinct masks",
                t.frames,
                t.first_frame.map_or("-".into(), |n| n.to_string()),
                t.last_frame.map_or("-".into(), |n| n.to_string()),
                t.fps,
                t.duration_s,
                t.distinct_masks
            );
            if !t.visemes.is_empty() {
                let _ = writeln!(s, "    visemes     {}", t.visemes.join(", "));
            }
            if !t.expressions.is_empty() {
                let _ = writeln!(s, "    expressions {}", t.expressions.join(", "));
            }
            let _ = writeln!(s, "    {} parameters ever set:", t.params.len());
            for p in &t.params {
                let _ = writeln!(
                    s,
                    "    {:>4} {:<28} {:>6} frames  {} .. {}",
                    p.number, p.name, p.frames_set, p.min, p.max
                );
            }
        }
        for n in &self.notes {
            let _ = writeln!(s, "  note: {n}");
        }
        for w in &self.warnings {
            let _ = writeln!(s, "  {w}");
        }
        s
    }
}

//! `fbaview dump`: the values in effect per frame, after mask semantics, listing only the
//! parameters the animation ever sets.

use serde_json::{Map, Value, json};

use super::json_number;
use crate::anim::{Animation, Frame, ParamMask};

/// An inclusive range of frames on the animation's grid (`A..B`, `A..`, `..B`, `N`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FrameRange {
    pub first: u64,
    pub last: Option<u64>,
}

impl std::str::FromStr for FrameRange {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        let bad = || format!("`{s}` is not a frame range (expected A..B, A.., ..B or N)");
        let num = |t: &str| t.trim().parse::<u64>().map_err(|_| bad());
        match s.split_once("..") {
            None => {
                let n = num(s)?;
                Ok(FrameRange {
                    first: n,
                    last: Some(n),
                })
            }
            Some((a, b)) => {
                let b = b.strip_prefix('=').unwrap_or(b);
                let first = if a.is_empty() { 0 } else { num(a)? };
                let last = if b.is_empty() { None } else { Some(num(b)?) };
                if last.is_some_and(|l| l < first) {
                    return Err(format!("frame range `{s}` ends before it starts"));
                }
                Ok(FrameRange { first, last })
            }
        }
    }
}

impl FrameRange {
    /// The frames of the range that exist in an animation of `count` frames.
    pub fn clamp(&self, count: u64) -> std::ops::Range<u64> {
        let end = self.last.map_or(count, |l| l.saturating_add(1).min(count));
        self.first.min(end)..end
    }
}

struct Sets {
    faps: ParamMask,
    baps: ParamMask,
}

fn sets(anim: &Animation) -> Sets {
    Sets {
        faps: anim
            .face
            .as_ref()
            .map_or(ParamMask::EMPTY, |t| t.ever_set()),
        baps: anim
            .body
            .as_ref()
            .map_or(ParamMask::EMPTY, |t| t.ever_set()),
    }
}

fn frame_json(i: u64, f: &Frame, s: &Sets) -> Value {
    let mut o = Map::new();
    o.insert("frame".into(), json!(i));
    let mut faps = Map::new();
    for p in s.faps.iter().filter(|&p| p >= 2) {
        faps.insert((p + 1).to_string(), json_number(f.faps[p]));
    }
    o.insert("fap".into(), Value::Object(faps));
    let mut baps = Map::new();
    for p in s.baps.iter() {
        baps.insert((p + 1).to_string(), json_number(f.baps[p]));
    }
    o.insert("bap".into(), Value::Object(baps));
    let v = &f.viseme;
    o.insert(
        "viseme".into(),
        if s.faps.get(0) {
            json!({"select1": v.select1, "select2": v.select2, "blend": v.blend, "def": v.def})
        } else {
            json!({})
        },
    );
    let e = &f.expression;
    o.insert(
        "expression".into(),
        if s.faps.get(1) {
            json!({"select1": e.select1, "intensity1": e.intensity1, "select2": e.select2,
                   "intensity2": e.intensity2, "init_face": e.init_face, "def": e.def})
        } else {
            json!({})
        },
    );
    Value::Object(o)
}

/// The JSON dump: `{"fps":..,"frames":[{"frame":n,"fap":{..},"bap":{..},"viseme":{..},
/// "expression":{..}}]}`.
pub fn dump_json(anim: &Animation, range: FrameRange) -> Value {
    let s = sets(anim);
    let frames: Vec<Value> = range
        .clamp(anim.frame_count())
        .map(|i| frame_json(i, &anim.frame(i), &s))
        .collect();
    json!({"fps": anim.fps(), "frames": frames})
}

/// The text dump: one line per frame.
pub fn dump_text(
    anim: &Animation,
    range: FrameRange,
    out: &mut dyn std::io::Write,
) -> std::io::Result<()> {
    let s = sets(anim);
    writeln!(
        out,
        "# {} at {} fps, {} frames",
        anim.name,
        anim.fps(),
        anim.frame_count()
    )?;
    for i in range.clamp(anim.frame_count()) {
        let f = anim.frame(i);
        write!(out, "{i} t={:.3}", f.time)?;
        if s.faps.get(0) {
            let v = f.viseme;
            write!(out, " viseme={}/{}/{}", v.select1, v.select2, v.blend)?;
        }
        if s.faps.get(1) {
            let e = f.expression;
            write!(
                out,
                " expression={}:{}/{}:{}",
                e.select1, e.intensity1, e.select2, e.intensity2
            )?;
        }
        for p in s.faps.iter().filter(|&p| p >= 2) {
            write!(out, " F{}={}", p + 1, f.faps[p])?;
        }
        for p in s.baps.iter() {
            write!(out, " B{}={}", p + 1, f.baps[p])?;
        }
        writeln!(out)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frame_ranges() {
        let r: FrameRange = "3..5".parse().unwrap();
        assert_eq!(r.clamp(100), 3..6);
        assert_eq!(r.clamp(4), 3..4);
        assert_eq!("7".parse::<FrameRange>().unwrap().clamp(10), 7..8);
        assert_eq!("..2".parse::<FrameRange>().unwrap().clamp(10), 0..3);
        assert_eq!("8..".parse::<FrameRange>().unwrap().clamp(10), 8..10);
        assert_eq!("2..=4".parse::<FrameRange>().unwrap().clamp(10), 2..5);
        assert!("5..3".parse::<FrameRange>().is_err());
        assert!("x".parse::<FrameRange>().is_err());
        assert_eq!("20..30".parse::<FrameRange>().unwrap().clamp(10), 10..10);
    }
}

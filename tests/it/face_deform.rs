//! The face deformation (issue #13, point 2) on every frame of every public `.fap` sample and
//! on synthetic extremes at the Annex 1 ranges: no face triangle flips (its normal turns more
//! than 90° from the neutral face), no edge stretches beyond 3× or shrinks below 0.2×, and the
//! displacement field has no step where a zone meets the border of a region that shapes it
//! (the `face` region, the eyelids): the largest difference between neighbouring vertices
//! across those borders is no larger than on either side of them.

use crate::common;

use std::collections::BTreeSet;

use fbaview::anim::{Animation, Expression, Frame, Viseme};
use fbaview::avatar::Avatar;
use fbaview::character::{Character, Posed};
use fbaview::convention;
use fbaview::standard::fap::FAPS;
use glam::Vec3;

/// The regions whose borders are checked for steps; the mouth's slit between `upper_lip` and
/// `lower_lip` (and `jaw`) is left out: the lips part there by design.
const BORDERS: [&str; 5] = [
    "face",
    "l_upper_eyelid",
    "r_upper_eyelid",
    "l_lower_eyelid",
    "r_lower_eyelid",
];

/// The default avatar's face as the checks see it.
struct Face {
    avatar: Avatar,
    body: usize,
    regions: std::collections::BTreeMap<String, Vec<u32>>,
    /// Triangles with every corner on the face, and their edges.
    triangles: Vec<[u32; 3]>,
    edges: Vec<(u32, u32)>,
    /// Per checked border: the edges across it, and those on either side of it (inside the
    /// region, and outside it from the ring of vertices just outside).
    across: Vec<Vec<(u32, u32)>>,
    beside: Vec<Vec<(u32, u32)>>,
}

/// What the frames of one file did to the face.
struct Stats {
    frames: usize,
    worst_turn_deg: f32,
    /// The frame (or case) of the worst turn.
    worst_at: String,
    stretch: (f32, f32),
    across: [f32; BORDERS.len()],
    beside: [f32; BORDERS.len()],
}

impl Face {
    fn new() -> Face {
        let avatar = Avatar::default_avatar().expect("default avatar");
        let binding = avatar
            .face
            .clone()
            .expect("the default avatar binds a face");
        let body = binding.mesh;
        let regions = binding.regions;
        let set = |name: &str| -> BTreeSet<u32> { regions[name].iter().copied().collect() };
        let face = set("face");
        let mesh = &avatar.meshes[body];
        let all: Vec<[u32; 3]> = mesh.triangles().collect();
        let triangles: Vec<[u32; 3]> = all
            .iter()
            .filter(|t| t.iter().all(|v| face.contains(v)))
            .copied()
            .collect();
        let edges: BTreeSet<(u32, u32)> = triangles
            .iter()
            .flat_map(|t| (0..3).map(move |k| (t[k].min(t[(k + 1) % 3]), t[k].max(t[(k + 1) % 3]))))
            .collect();
        let all_edges: BTreeSet<(u32, u32)> = all
            .iter()
            .flat_map(|t| (0..3).map(move |k| (t[k].min(t[(k + 1) % 3]), t[k].max(t[(k + 1) % 3]))))
            .collect();
        let mut across = vec![Vec::new(); BORDERS.len()];
        let mut beside = vec![Vec::new(); BORDERS.len()];
        for (k, name) in BORDERS.iter().enumerate() {
            let r = set(name);
            let ring: BTreeSet<u32> = all_edges
                .iter()
                .filter(|(a, b)| r.contains(a) != r.contains(b))
                .map(|&(a, b)| if r.contains(&a) { b } else { a })
                .collect();
            for &(a, b) in &all_edges {
                match (r.contains(&a), r.contains(&b)) {
                    (true, true) => beside[k].push((a, b)),
                    (true, false) | (false, true) => across[k].push((a, b)),
                    (false, false) if ring.contains(&a) || ring.contains(&b) => {
                        beside[k].push((a, b))
                    }
                    _ => {}
                }
            }
        }
        Face {
            avatar,
            body,
            regions,
            triangles,
            edges: edges.into_iter().collect(),
            across,
            beside,
        }
    }

    /// Poses `frames` (named by the closure's label) on `c` and measures the face.
    fn measure(&self, c: &Character, frames: impl Iterator<Item = (String, Frame)>) -> Stats {
        let rest = &self.avatar.meshes[self.body].positions;
        let mut posed: Posed = c.new_posed();
        let mut neutral = Vec::new();
        c.skin_mesh(&posed, self.body, &mut neutral);
        let mut now = Vec::new();
        let mut s = Stats {
            frames: 0,
            worst_turn_deg: 0.0,
            worst_at: String::new(),
            stretch: (f32::MAX, 0.0),
            across: [0.0; BORDERS.len()],
            beside: [0.0; BORDERS.len()],
        };
        let normal = |p: &[Vec3], t: &[u32; 3]| {
            (p[t[1] as usize] - p[t[0] as usize]).cross(p[t[2] as usize] - p[t[0] as usize])
        };
        for (label, mut frame) in frames {
            // The head's rotation (FAPs 48–50) turns the whole head rigidly: it neither folds
            // nor stretches the face, but over the face's long edges it would read as a step.
            frame.faps[47..50].fill(0.0);
            c.pose_into(&frame, &mut posed);
            c.skin_mesh(&posed, self.body, &mut now);
            s.frames += 1;
            for t in &self.triangles {
                let turn = normal(&neutral, t)
                    .angle_between(normal(&now, t))
                    .to_degrees();
                if turn.is_finite() && turn > s.worst_turn_deg {
                    s.worst_turn_deg = turn;
                    s.worst_at = format!("{label}, triangle {t:?} at {:?}", rest[t[0] as usize]);
                }
            }
            for &(a, b) in &self.edges {
                let r = now[a as usize].distance(now[b as usize])
                    / rest[a as usize].distance(rest[b as usize]);
                s.stretch = (s.stretch.0.min(r), s.stretch.1.max(r));
            }
            let step = |&(a, b): &(u32, u32)| {
                let da = now[a as usize] - neutral[a as usize];
                let db = now[b as usize] - neutral[b as usize];
                da.distance(db)
            };
            for k in 0..BORDERS.len() {
                s.across[k] = self.across[k].iter().map(step).fold(s.across[k], f32::max);
                s.beside[k] = self.beside[k].iter().map(step).fold(s.beside[k], f32::max);
            }
        }
        s
    }

    /// Prints one line for `name` and returns what broke the criteria (the border steps only
    /// when `steps`).
    fn judge(&self, name: &str, s: &Stats, steps_too: bool) -> Vec<String> {
        let steps: Vec<String> = BORDERS
            .iter()
            .enumerate()
            .map(|(k, r)| format!("{r} {:.2}/{:.2}", s.across[k] * 1e3, s.beside[k] * 1e3))
            .collect();
        eprintln!(
            "{name}: {} frames; worst normal turn {:.1}° ({}), edge length {:.2}..{:.2} of \
             neutral; largest neighbour step across/beside (mm): {}",
            s.frames,
            s.worst_turn_deg,
            s.worst_at,
            s.stretch.0,
            s.stretch.1,
            steps.join(", ")
        );
        let mut failures = Vec::new();
        if s.frames == 0 {
            return failures;
        }
        if s.worst_turn_deg > 90.0 {
            failures.push(format!(
                "{name}: a face triangle turns {:.1}° ({})",
                s.worst_turn_deg, s.worst_at
            ));
        }
        if s.stretch.1 > 3.0 || s.stretch.0 < 0.2 {
            failures.push(format!(
                "{name}: edges reach {:.2}..{:.2} of their neutral length",
                s.stretch.0, s.stretch.1
            ));
        }
        for (k, r) in BORDERS.iter().enumerate().filter(|_| steps_too) {
            if s.across[k] > s.beside[k] {
                failures.push(format!(
                    "{name}: a step of {:.2} mm across the border of {r} (beside it at most \
                     {:.2} mm)",
                    s.across[k] * 1e3,
                    s.beside[k] * 1e3
                ));
            }
        }
        failures
    }

    fn default_character(&self) -> Character {
        Character::with_reading(self.avatar.clone(), convention::Reading::default(), None)
    }
}

/// Every frame of every public `.fap` (each read with its producer's convention), measured
/// and judged; `steps_too` adds the border-step criterion.
fn check_samples(steps_too: bool) {
    let face = Face::new();
    assert!(face.regions.contains_key("face"));
    let mut failures = Vec::new();
    for (name, c, anim) in fap_samples(&face.avatar) {
        let frames = (0..anim.frame_count()).map(|i| (format!("frame {i}"), anim.frame(i)));
        let stats = face.measure(&c, frames);
        failures.extend(face.judge(&name, &stats, steps_too));
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// Every public `.fap` sample (`../shared/samples`): its file name, `avatar` bound with the
/// producer's convention detected from the file, and its frames.
pub(crate) fn fap_samples(avatar: &Avatar) -> Vec<(String, Character, Animation)> {
    common::all_samples()
        .into_iter()
        .filter(|p| p.extension().is_some_and(|e| e == "fap"))
        .map(|path| {
            let file = fbaview::load::load_file(&path).expect("sample loads");
            let reading = convention::detect_files(std::slice::from_ref(&file), None);
            let c = Character::with_reading(avatar.clone(), reading, None);
            let anim = fbaview::load::combine(std::slice::from_ref(&file)).expect("combines");
            let name = path.file_name().unwrap().to_string_lossy().into_owned();
            (name, c, anim)
        })
        .collect()
}

#[test]
fn every_sample_frame_deforms_without_flips_or_tears() {
    check_samples(false);
}

/// The border-step criterion on every sample frame (Greta's full blinks close the lids by
/// more than 1024 IRISD while the mouth speaks). `docs/AVATAR.md`, "Deformation near region
/// borders", has the numbers; `--nocapture` prints them.
#[test]
fn every_sample_frame_deforms_without_border_steps() {
    check_samples(true);
}

/// One frame setting `values` (FAP number, value) on the neutral face.
pub(crate) fn frame_with(values: &[(u8, f32)]) -> Frame {
    let mut f = Frame::neutral(0.0);
    for &(n, v) in values {
        f.faps[usize::from(n) - 1] = v;
    }
    f
}

/// Every low-level FAP alone at both ends of its Annex 1 range (`FapDef::value_range`, the
/// I-frame range the codec accepts: open_jaw to 4320 MNS, the brows to 1800 ENS), and the
/// fourteen visemes and six expressions at full weight.
pub(crate) fn synthetic_cases() -> Vec<(String, Frame)> {
    let mut cases = Vec::new();
    for d in FAPS.iter().filter(|d| d.number >= 3) {
        let (lo, hi) = d.value_range();
        for v in [lo, hi] {
            cases.push((format!("{} = {v}", d.name), frame_with(&[(d.number, v)])));
        }
    }
    for v in 1..=14u8 {
        let mut f = Frame::neutral(0.0);
        f.viseme = Viseme {
            select1: v,
            select2: 0,
            blend: 63,
            def: false,
        };
        cases.push((format!("viseme {v}"), f));
    }
    for e in 1..=6u8 {
        let mut f = Frame::neutral(0.0);
        f.expression = Expression {
            select1: e,
            intensity1: 63,
            ..Expression::default()
        };
        cases.push((format!("expression {e}"), f));
    }
    cases
}

/// The synthetic extremes: no flips and no torn or crushed edges anywhere.
#[test]
fn synthetic_extremes_deform_without_flips_or_tears() {
    check_cases(synthetic_cases(), false);
}

/// The border-step criterion on every single-FAP extreme, viseme and expression of
/// [`synthetic_cases`] (the lids at ±1080 and ±600 IRISD, the brows at ±1800 ENS, the cheeks
/// and ears at the ends of their ranges, ...).
#[test]
fn synthetic_extremes_have_no_border_steps() {
    check_cases(synthetic_cases(), true);
}

/// Every low-level FAP at the same end of its Annex 1 range at once (the brows 95 mm down
/// while the cheeks puff and the lids close): not asked by issue #13 (which asks for each FAP
/// at its extremes and for every sample frame), and not met: the lids' outer corners still
/// fold (`docs/AVATAR.md`, "Deformation near region borders"). Run it with
/// `cargo test --test it face_deform:: -- --ignored --nocapture`.
#[test]
#[ignore = "every FAP at its extreme at once still folds the lids' corners (docs/AVATAR.md)"]
fn every_fap_at_its_extreme_at_once() {
    let cases = [0usize, 1].map(|pick| {
        let all: Vec<(u8, f32)> = FAPS
            .iter()
            .filter(|d| d.number >= 3)
            .map(|d| {
                let (lo, hi) = d.value_range();
                (d.number, [lo, hi][pick])
            })
            .collect();
        let label = ["every FAP at its minimum", "every FAP at its maximum"][pick];
        (label.to_string(), frame_with(&all))
    });
    check_cases(cases.into_iter().collect(), true);
}

/// Each case posed alone on the default character (MPEG-4 reading), measured and judged;
/// `steps_too` adds the border-step criterion.
fn check_cases(cases: Vec<(String, Frame)>, steps_too: bool) {
    let face = Face::new();
    let c = face.default_character();
    let mut failures = Vec::new();
    for (label, frame) in cases {
        let stats = face.measure(&c, std::iter::once((label.clone(), frame)));
        failures.extend(face.judge(&label, &stats, steps_too));
    }
    assert!(
        failures.is_empty(),
        "{} failures:\n{}",
        failures.len(),
        failures.join("\n")
    );
}

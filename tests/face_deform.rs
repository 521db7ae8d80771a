//! The face deformation on every frame of every public `.fap` sample (issue #13, point 2): no
//! face triangle flips (its normal turns more than 90° from the neutral face), no edge stretches
//! beyond 3× or shrinks below 0.2×, and the displacement field has no step where a zone meets the
//! border of a region that shapes it (the `face` region, the eyelids a zone leaves alone): the
//! largest difference between neighbouring vertices across those borders is no larger than
//! inside the regions.

mod common;

use std::collections::BTreeSet;

use fbaview::avatar::Avatar;
use fbaview::character::Character;
use fbaview::convention;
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

struct Stats {
    frames: usize,
    worst_turn_deg: f32,
    stretch: (f32, f32),
    /// Per border region: the largest neighbour step across its border and inside it.
    across: [f32; BORDERS.len()],
    inside: [f32; BORDERS.len()],
}

/// Not met yet (issue #13 stays open): under `greta_cpp_bari21_1.fap` and the Xface files the
/// lower lip folds (triangles turn up to 169°, edges shrink to 0.04×) and the upper lids step at
/// their border (7.8 mm across, 3.5 mm inside); `docs/AVATAR.md`, "Deformation", has the
/// numbers. Run it with `cargo test --test face_deform -- --ignored --nocapture`.
#[test]
#[ignore = "issue #13: the lips fold and the lids step under strong real FAPs (docs/AVATAR.md)"]
fn every_sample_frame_deforms_without_flips_tears_or_steps() {
    let avatar = Avatar::default_avatar().expect("default avatar");
    let binding = avatar
        .face
        .clone()
        .expect("the default avatar binds a face");
    let body = binding.mesh;
    let region = |name: &str| -> BTreeSet<u32> { binding.regions[name].iter().copied().collect() };
    let face = region("face");
    let mesh = &avatar.meshes[body];
    let triangles: Vec<[u32; 3]> = mesh
        .primitives
        .iter()
        .flat_map(|p| p.indices.chunks_exact(3).map(|t| [t[0], t[1], t[2]]))
        .filter(|t| t.iter().all(|v| face.contains(v)))
        .collect();
    let mut edges: BTreeSet<(u32, u32)> = BTreeSet::new();
    for t in &triangles {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            edges.insert((a.min(b), a.max(b)));
        }
    }
    // Edges across a checked border (one end in the region, one out, both on the face or one
    // end just outside it) and edges inside a region.
    let borders: Vec<BTreeSet<u32>> = BORDERS.iter().map(|n| region(n)).collect();
    let mut across_edges: Vec<Vec<(u32, u32)>> = vec![Vec::new(); BORDERS.len()];
    let mut inside_edges: Vec<Vec<(u32, u32)>> = vec![Vec::new(); BORDERS.len()];
    for p in &mesh.primitives {
        for t in p.indices.chunks_exact(3) {
            for k in 0..3 {
                let (a, b) = (t[k], t[(k + 1) % 3]);
                for (k, r) in borders.iter().enumerate() {
                    match (r.contains(&a), r.contains(&b)) {
                        (true, true) => inside_edges[k].push((a, b)),
                        (true, false) | (false, true) => across_edges[k].push((a, b)),
                        _ => {}
                    }
                }
            }
        }
    }
    let rest = &mesh.positions;
    let normal = |p: &[Vec3], t: &[u32; 3]| {
        (p[t[1] as usize] - p[t[0] as usize]).cross(p[t[2] as usize] - p[t[0] as usize])
    };
    let mut failures = Vec::new();
    for path in common::all_samples() {
        if path.extension().is_none_or(|e| e != "fap") {
            continue;
        }
        let file = fbaview::load::load_file(&path).expect("sample loads");
        let reading = convention::detect_files(std::slice::from_ref(&file), None);
        let c = Character::with_reading(avatar.clone(), reading, None);
        let anim = fbaview::load::combine(std::slice::from_ref(&file)).expect("combines");
        let mut posed = c.new_posed();
        let mut neutral = Vec::new();
        c.skin_mesh(&posed, body, &mut neutral);
        let mut now = Vec::new();
        let mut s = Stats {
            frames: 0,
            worst_turn_deg: 0.0,
            stretch: (f32::MAX, 0.0),
            across: [0.0; BORDERS.len()],
            inside: [0.0; BORDERS.len()],
        };
        for i in 0..anim.frame_count() {
            c.pose_into(&anim.frame(i), &mut posed);
            c.skin_mesh(&posed, body, &mut now);
            s.frames += 1;
            for t in &triangles {
                let (n0, n1) = (normal(&neutral, t), normal(&now, t));
                let turn = n0.angle_between(n1).to_degrees();
                if turn.is_finite() && turn > s.worst_turn_deg {
                    s.worst_turn_deg = turn;
                    if std::env::var("FACE_DEFORM_DEBUG").is_ok() {
                        let names: Vec<&String> = binding
                            .regions
                            .iter()
                            .filter(|(_, l)| l.contains(&t[0]))
                            .map(|(n, _)| n)
                            .collect();
                        eprintln!(
                            "  frame {i} triangle {t:?} at {:?} turns {turn:.0}° {names:?}",
                            rest[t[0] as usize]
                        );
                    }
                }
            }
            for &(a, b) in &edges {
                let l0 = rest[a as usize].distance(rest[b as usize]);
                let l1 = now[a as usize].distance(now[b as usize]);
                let r = l1 / l0;
                s.stretch = (s.stretch.0.min(r), s.stretch.1.max(r));
            }
            let step = |&(a, b): &(u32, u32)| {
                let da = now[a as usize] - neutral[a as usize];
                let db = now[b as usize] - neutral[b as usize];
                da.distance(db)
            };
            for k in 0..BORDERS.len() {
                s.across[k] = across_edges[k].iter().map(step).fold(s.across[k], f32::max);
                s.inside[k] = inside_edges[k].iter().map(step).fold(s.inside[k], f32::max);
            }
        }
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        let steps: Vec<String> = BORDERS
            .iter()
            .enumerate()
            .map(|(k, r)| format!("{r} {:.2}/{:.2}", s.across[k] * 1e3, s.inside[k] * 1e3))
            .collect();
        eprintln!(
            "{name}: {} frames; worst normal turn {:.1}°, edge length {:.2}..{:.2} of neutral; \
             largest neighbour step across/inside (mm): {}",
            s.frames,
            s.worst_turn_deg,
            s.stretch.0,
            s.stretch.1,
            steps.join(", ")
        );
        if s.frames == 0 {
            continue;
        }
        if s.worst_turn_deg > 90.0 {
            failures.push(format!(
                "{name}: a face triangle turns {:.1}°",
                s.worst_turn_deg
            ));
        }
        if s.stretch.1 > 3.0 || s.stretch.0 < 0.2 {
            failures.push(format!(
                "{name}: edges reach {:.2}..{:.2} of their neutral length",
                s.stretch.0, s.stretch.1
            ));
        }
        for (k, r) in BORDERS.iter().enumerate() {
            if s.across[k] > s.inside[k] {
                failures.push(format!(
                    "{name}: a step of {:.2} mm across the border of {r} (inside at most {:.2} mm)",
                    s.across[k] * 1e3,
                    s.inside[k] * 1e3
                ));
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

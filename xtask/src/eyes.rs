//! Generated eyeballs (`docs/AVATAR.md`: sclera, iris and pupil as separate primitives), in place
//! of the base mesh's 70-face helper spheres, so that gaze (FAPs 23–26) and pupil size (FAPs
//! 29–30) are visible. Each eye is a UV sphere about its centre with the pole on the gaze axis
//! (+Z); the iris and pupil are caps around the pole sized from the face's own neutral
//! measures: the iris as wide as the lid opening (IRISD0, "eyelids tangent to the iris",
//! `docs/BODY-AND-FACE.md` §4.1) and the pupil a third of the iris diameter (§4.1).

use glam::Vec3;

/// Points around each ring.
const SEGMENTS: usize = 32;
/// Rings inside the pupil, across the iris, and over the sclera (front to back).
const PUPIL_RINGS: usize = 2;
const IRIS_RINGS: usize = 3;
const SCLERA_RINGS: usize = 12;

/// Both eyes: one vertex set, three triangle lists.
#[derive(Debug, Clone, PartialEq)]
pub struct Eyes {
    pub positions: Vec<Vec3>,
    pub normals: Vec<Vec3>,
    /// 0 for the left eye's vertices, 1 for the right's.
    pub side: Vec<u8>,
    pub sclera: Vec<[u32; 3]>,
    pub iris: Vec<[u32; 3]>,
    pub pupil: Vec<[u32; 3]>,
    /// Per eye: the pupil's vertices, the centre (the pole, FP 3.5/3.6) first.
    pub pupil_vertices: [Vec<u32>; 2],
}

/// Two eyeballs of radius `radius` at `centres` (left, right) with an iris of diameter
/// `iris_diameter` (clamped to a plausible 25–75 % of the eyeball's).
pub fn eyes(centres: [Vec3; 2], radius: f32, iris_diameter: f32) -> Eyes {
    let iris_r = (0.5 * iris_diameter).clamp(0.25 * radius, 0.75 * radius);
    let theta_iris = (iris_r / radius).asin();
    let theta_pupil = (iris_r / 3.0 / radius).asin();
    // Ring angles from the front pole; the boundaries between parts are shared rings.
    let mut rings = Vec::new();
    for k in 1..=PUPIL_RINGS {
        rings.push(theta_pupil * k as f32 / PUPIL_RINGS as f32);
    }
    for k in 1..=IRIS_RINGS {
        rings.push(theta_pupil + (theta_iris - theta_pupil) * k as f32 / IRIS_RINGS as f32);
    }
    for k in 1..SCLERA_RINGS {
        rings.push(
            theta_iris + (std::f32::consts::PI - theta_iris) * k as f32 / SCLERA_RINGS as f32,
        );
    }
    let mut e = Eyes {
        positions: Vec::new(),
        normals: Vec::new(),
        side: Vec::new(),
        sclera: Vec::new(),
        iris: Vec::new(),
        pupil: Vec::new(),
        pupil_vertices: [Vec::new(), Vec::new()],
    };
    for (s, &c) in centres.iter().enumerate() {
        let base = e.positions.len() as u32;
        let push = |n: Vec3, e: &mut Eyes| {
            e.positions.push(c + n * radius);
            e.normals.push(n);
            e.side.push(s as u8);
        };
        push(Vec3::Z, &mut e);
        for &th in &rings {
            for k in 0..SEGMENTS {
                let phi = std::f32::consts::TAU * k as f32 / SEGMENTS as f32;
                let n = Vec3::new(th.sin() * phi.cos(), th.sin() * phi.sin(), th.cos());
                push(n, &mut e);
            }
        }
        push(Vec3::NEG_Z, &mut e);
        let ring = |r: usize, k: usize| base + 1 + (r * SEGMENTS + k % SEGMENTS) as u32;
        let back = base + 1 + (rings.len() * SEGMENTS) as u32;
        // Which part the band outside ring r (between ring r and r + 1) belongs to.
        let part = |r: usize| {
            if r + 1 < PUPIL_RINGS {
                0
            } else if r + 1 < PUPIL_RINGS + IRIS_RINGS {
                1
            } else {
                2
            }
        };
        for k in 0..SEGMENTS {
            e.pupil.push([base, ring(0, k), ring(0, k + 1)]);
        }
        for r in 0..rings.len() - 1 {
            for k in 0..SEGMENTS {
                let quad = [
                    [ring(r, k), ring(r + 1, k), ring(r + 1, k + 1)],
                    [ring(r, k), ring(r + 1, k + 1), ring(r, k + 1)],
                ];
                let list = match part(r) {
                    0 => &mut e.pupil,
                    1 => &mut e.iris,
                    _ => &mut e.sclera,
                };
                list.extend(quad);
            }
        }
        let last = rings.len() - 1;
        for k in 0..SEGMENTS {
            e.sclera.push([back, ring(last, k + 1), ring(last, k)]);
        }
        let mut pv = vec![base];
        pv.extend((0..PUPIL_RINGS * SEGMENTS).map(|k| base + 1 + k as u32));
        e.pupil_vertices[s] = pv;
    }
    e
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn caps_and_outward_winding() {
        let e = eyes(
            [Vec3::new(0.03, 1.6, 0.1), Vec3::new(-0.03, 1.6, 0.1)],
            0.012,
            0.011,
        );
        assert_eq!(
            e.positions.len(),
            2 * (2 + (PUPIL_RINGS + IRIS_RINGS + SCLERA_RINGS - 1) * SEGMENTS)
        );
        assert_eq!(e.pupil_vertices[0][0], 0);
        assert_eq!(e.positions[0], Vec3::new(0.03, 1.6, 0.112));
        // Every triangle faces away from its eye's centre.
        for t in e.sclera.iter().chain(&e.iris).chain(&e.pupil) {
            let p = t.map(|i| e.positions[i as usize]);
            let c = if e.side[t[0] as usize] == 0 {
                Vec3::new(0.03, 1.6, 0.1)
            } else {
                Vec3::new(-0.03, 1.6, 0.1)
            };
            let n = (p[1] - p[0]).cross(p[2] - p[0]);
            assert!(n.dot((p[0] + p[1] + p[2]) / 3.0 - c) > 0.0);
        }
        // The pupil's rim is a third of the iris's.
        let rim = e.positions[e.pupil_vertices[0][PUPIL_RINGS * SEGMENTS] as usize];
        let r = ((rim.x - 0.03).powi(2) + (rim.y - 1.6).powi(2)).sqrt();
        assert!((r - 0.011 / 6.0).abs() < 1e-5);
    }
}

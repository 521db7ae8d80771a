//! Vertex colours (`COLOR_0`) painted on the generated meshes from the bound feature points and
//! the head's joints: brows along FP 4.x, the lips' vermilion inside the outer lip contour
//! (FP 8.x), a lash line on the lid margins, short hair on the scalp, flushed cheeks, nose and
//! ears, low-frequency skin variation, and an iris with a darker limbal ring and radial
//! striations. The colours multiply each material's base colour (glTF §3.9.2), so the paint
//! moves with the skin wherever the face and body move it. Generated data only (no textures).
//! `docs/AVATAR.md`, "Painted detail".

use std::collections::HashMap;

use anyhow::{Context, Result};
use glam::{Vec2, Vec3, Vec3Swizzles};

use crate::face_points::{FaceBinding, FpVertex};
use crate::model::Mesh;

/// The skin colour (linear) that the paint below is relative to.
pub const SKIN: [f32; 3] = [0.80, 0.56, 0.45];

/// glTF keeps `COLOR_0` within 0..1, so the skin material is this much brighter than [`SKIN`]
/// and the body's vertex colours this much darker: paint up to 8 % brighter than the skin
/// (flush, variation) stays representable.
pub const HEADROOM: f32 = 1.08;

/// The skin material's base colour: [`SKIN`] × [`HEADROOM`].
pub const SKIN_MATERIAL: [f32; 3] = [0.864, 0.6048, 0.486];

/// Linear colours painted (absolute; divided by [`SKIN`] into tints).
const BROW: [f32; 3] = [0.022, 0.014, 0.010];
const HAIR: [f32; 3] = [0.026, 0.016, 0.010];
const LIP: [f32; 3] = [0.50, 0.17, 0.16];
const LASH: [f32; 3] = [0.015, 0.010, 0.008];
const FLUSH: [f32; 3] = [0.82, 0.44, 0.38];

fn tint(c: [f32; 3]) -> Vec3 {
    Vec3::from_array(c) / Vec3::from_array(SKIN)
}

/// A hash of a lattice point to [0, 1).
fn hash(i: i32, j: i32, k: i32) -> f32 {
    let mut h = (i as u32).wrapping_mul(0x8da6_b343)
        ^ (j as u32).wrapping_mul(0xd816_3841)
        ^ (k as u32).wrapping_mul(0xcb1a_b31f);
    h ^= h >> 13;
    h = h.wrapping_mul(0x5bd1_e995);
    h ^= h >> 15;
    (h & 0x00ff_ffff) as f32 / 16_777_216.0
}

/// Smooth value noise in [0, 1) with features `size` metres apart.
fn noise(p: Vec3, size: f32) -> f32 {
    let q = p / size;
    let b = q.floor();
    let f = q - b;
    let s = f * f * (Vec3::splat(3.0) - 2.0 * f);
    let (i, j, k) = (b.x as i32, b.y as i32, b.z as i32);
    let mut v = 0.0;
    for dz in 0..2 {
        for dy in 0..2 {
            for dx in 0..2 {
                let w = (if dx == 1 { s.x } else { 1.0 - s.x })
                    * (if dy == 1 { s.y } else { 1.0 - s.y })
                    * (if dz == 1 { s.z } else { 1.0 - s.z });
                v += w * hash(i + dx, j + dy, k + dz);
            }
        }
    }
    v
}

fn smoothstep(e0: f32, e1: f32, x: f32) -> f32 {
    let t = ((x - e0) / (e1 - e0)).clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

/// Distance from `p` to segment `a`–`b` and the parameter of the nearest point.
fn segment(p: Vec2, a: Vec2, b: Vec2) -> (f32, f32) {
    let ab = b - a;
    let t = ((p - a).dot(ab) / ab.length_squared().max(1e-12)).clamp(0.0, 1.0);
    ((a + ab * t - p).length(), t)
}

/// A closed Catmull-Rom curve through `points`, `per` samples per span.
fn closed_spline(points: &[Vec2], per: usize) -> Vec<Vec2> {
    let n = points.len();
    let mut out = Vec::with_capacity(n * per);
    for i in 0..n {
        let (p0, p1, p2, p3) = (
            points[(i + n - 1) % n],
            points[i],
            points[(i + 1) % n],
            points[(i + 2) % n],
        );
        for s in 0..per {
            let t = s as f32 / per as f32;
            let (t2, t3) = (t * t, t * t * t);
            out.push(
                0.5 * ((2.0 * p1)
                    + (p2 - p0) * t
                    + (2.0 * p0 - 5.0 * p1 + 4.0 * p2 - p3) * t2
                    + (3.0 * p1 - p0 - 3.0 * p2 + p3) * t3),
            );
        }
    }
    out
}

/// Signed distance from `p` to the closed polygon `poly` (positive inside).
fn signed_distance(poly: &[Vec2], p: Vec2) -> f32 {
    let mut d = f32::MAX;
    let mut inside = false;
    for i in 0..poly.len() {
        let (a, b) = (poly[i], poly[(i + 1) % poly.len()]);
        d = d.min(segment(p, a, b).0);
        if (a.y > p.y) != (b.y > p.y) && p.x < a.x + (p.y - a.y) / (b.y - a.y) * (b.x - a.x) {
            inside = !inside;
        }
    }
    if inside { d } else { -d }
}

/// The head's landmarks the paint needs.
pub struct Head {
    /// Left and right eyeball centres.
    pub eyes: [Vec3; 2],
    /// The skullbase joint.
    pub skullbase: Vec3,
}

/// The body's vertex colours (one per vertex).
pub fn body_colors(body: &Mesh, face: &FaceBinding, head: &Head) -> Result<Vec<[f32; 4]>> {
    let points: HashMap<&str, Vec3> = face
        .points
        .iter()
        .filter_map(|(l, v)| match v {
            FpVertex::Body(i) => Some((*l, body.positions[*i as usize])),
            _ => None,
        })
        .collect();
    let at = |l: &str| {
        points
            .get(l)
            .copied()
            .with_context(|| format!("feature point {l} is not on the body"))
    };
    let eye_mid = 0.5 * (head.eyes[0] + head.eyes[1]);
    let es = (head.eyes[0] - head.eyes[1]).length();

    // Brows: a band along 4.1-4.3-4.5 (left) and 4.2-4.4-4.6 (right) in the front view, fuller
    // at the inner end, tapering outwards.
    let brows = [
        [at("4.1")?, at("4.3")?, at("4.5")?],
        [at("4.2")?, at("4.4")?, at("4.6")?],
    ];
    // The vermilion: inside the outer lip contour (front view), on the lips' front surface.
    let outer: Vec<Vec2> = ["8.3", "8.5", "8.1", "8.6", "8.4", "8.8", "8.2", "8.7"]
        .iter()
        .map(|l| at(l).map(|p| p.xy()))
        .collect::<Result<_>>()?;
    let contour = closed_spline(&outer, 12);
    let lip_front = at("8.1")?.z.max(at("8.2")?.z);
    let cheeks = [at("5.3")?, at("5.4")?];
    let nose_tip = at("9.3")?;
    let lash_line = lid_margins(body, head)?;
    let brow_top = brows.iter().flatten().map(|p| p.y).fold(f32::MIN, f32::max);

    let n = body.positions.len();
    let mut out = Vec::with_capacity(n);
    for (i, &p) in body.positions.iter().enumerate() {
        // Skin: low-frequency variation of a few percent, slightly warmer on the face.
        let v = noise(p, 0.05) - 0.5;
        let mut c = Vec3::ONE * (1.0 + 0.06 * v) + Vec3::new(0.02, -0.01, -0.015) * v;
        let face_near = (p - eye_mid).length() < 1.3 * es && p.z > head.skullbase.z;

        // Flush on cheeks, nose tip and ears.
        let mut flush = 0.0f32;
        for ch in cheeks {
            flush = flush.max(0.4 * (1.0 - smoothstep(0.0, 0.030, (p - ch).length())));
        }
        flush = flush.max(0.45 * (1.0 - smoothstep(0.0, 0.016, (p - nose_tip).length())));
        c = c.lerp(tint(FLUSH), flush);

        if face_near {
            // Brows.
            for (side, b) in brows.iter().enumerate() {
                let sx = if side == 0 { 1.0 } else { -1.0 };
                if p.x * sx < 0.0 || p.z < head.eyes[side].z - 0.005 {
                    continue;
                }
                let q = p.xy();
                let (d1, t1) = segment(q, b[0].xy(), b[1].xy());
                let (d2, t2) = segment(q, b[1].xy(), b[2].xy());
                let (d, t) = if d1 <= d2 {
                    (d1, 0.5 * t1)
                } else {
                    (d2, 0.5 + 0.5 * t2)
                };
                let half = 0.0062 + (0.0030 - 0.0062) * t;
                let strands = 0.75 + 0.25 * noise(p, 0.0025);
                let w = (1.0 - smoothstep(half - 0.0009, half + 0.0011, d)) * strands;
                c = c.lerp(tint(BROW), w.clamp(0.0, 0.97));
            }
            // Lips.
            if p.z > lip_front - 0.014 {
                let s = signed_distance(&contour, p.xy());
                let w = smoothstep(-0.0006, 0.0008, s);
                // A little darker and more saturated towards the mouth's slit.
                let inner = smoothstep(0.002, 0.006, s);
                let lip = tint(LIP) * (1.0 - 0.18 * inner) * (0.94 + 0.06 * noise(p, 0.002));
                c = c.lerp(lip, w);
            }
        }
        // Lash line: the lid margins, darker on the upper lid.
        if let Some(w) = lash_line.get(&(i as u32)) {
            c = c.lerp(tint(LASH), *w);
        }
        // Short hair: the scalp above a hairline that runs from the forehead over the ears to
        // the nape, with a soft edge and strands.
        let hair = hair_weight(p, head, brow_top, es);
        if hair > 0.0 {
            let strands = 0.8 + 0.4 * noise(p * Vec3::new(1.0, 0.35, 1.0), 0.003);
            c = c.lerp(tint(HAIR) * strands, hair);
        }
        let c = (c / HEADROOM).clamp(Vec3::ZERO, Vec3::ONE);
        out.push([c.x, c.y, c.z, 1.0]);
    }
    Ok(out)
}

/// How much hair covers a body vertex at `p` (0: skin, 1: hair).
fn hair_weight(p: Vec3, head: &Head, brow_top: f32, es: f32) -> f32 {
    let eye_y = 0.5 * (head.eyes[0].y + head.eyes[1].y);
    if p.y < head.skullbase.y - 0.05 {
        return 0.0;
    }
    // The head's vertical axis: over the skullbase, half-way back from the eyes.
    let axis_z = 0.5 * (head.skullbase.z + 0.5 * (head.eyes[0].z + head.eyes[1].z)) - 0.01;
    let r = Vec2::new(p.x, p.z - axis_z);
    if r.length() > 1.9 * es {
        return 0.0;
    }
    let phi = r.x.atan2(r.y).abs().to_degrees();
    // Hairline height by azimuth (0° = front): forehead, temples, above the ears, nape.
    let keys = [
        (0.0, brow_top + 0.74 * es),
        (35.0, brow_top + 0.70 * es),
        (62.0, eye_y + 0.55 * es),
        (82.0, eye_y + 0.30 * es),
        (105.0, eye_y + 0.30 * es),
        (130.0, eye_y - 0.05 * es),
        (180.0, head.skullbase.y - 0.10 * es),
    ];
    let mut h = keys[keys.len() - 1].1;
    for w in keys.windows(2) {
        if phi <= w[1].0 {
            let t = (phi - w[0].0) / (w[1].0 - w[0].0);
            h = w[0].1 + (w[1].1 - w[0].1) * t;
            break;
        }
    }
    // The ears stay skin: they stand out from the head's side below the hairline's top.
    smoothstep(h - 0.004, h + 0.006, p.y) * 0.97
}

/// Lash-line weights of the vertices on and next to each eye's opening: the boundary loop of
/// the body mesh around each eyeball, its upper half dark, its lower half light.
fn lid_margins(body: &Mesh, head: &Head) -> Result<HashMap<u32, f32>> {
    let tris = &body
        .primitives
        .iter()
        .find(|p| p.0 == "skin")
        .context("no skin primitive")?
        .1;
    let mut edges: HashMap<(u32, u32), u32> = HashMap::new();
    for t in tris {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            *edges.entry((a.min(b), a.max(b))).or_default() += 1;
        }
    }
    let mut out: HashMap<u32, f32> = HashMap::new();
    let es = (head.eyes[0] - head.eyes[1]).length();
    let mut margin = Vec::new();
    for (&(a, b), &count) in &edges {
        if count != 1 {
            continue;
        }
        for v in [a, b] {
            let p = body.positions[v as usize];
            if let Some(e) = head.eyes.iter().find(|e| (p - **e).length() < 0.45 * es) {
                let w = if p.y > e.y { 0.9 } else { 0.35 };
                margin.push((v, w));
            }
        }
    }
    margin.sort_by_key(|m| m.0);
    margin.dedup_by_key(|m| m.0);
    // One ring out, fainter: the lashes' roots.
    for t in tris {
        for k in 0..3 {
            if let Ok(ix) = margin.binary_search_by_key(&t[k], |m| m.0) {
                let w = margin[ix].1;
                for j in 1..3 {
                    let u = t[(k + j) % 3];
                    let e = out.entry(u).or_default();
                    *e = e.max(0.45 * w);
                }
            }
        }
    }
    for (v, w) in margin {
        out.insert(v, w);
    }
    Ok(out)
}

/// The eyes' vertex colours: on the iris a darker limbal ring at its rim, a lighter collarette
/// around the pupil and radial striations; the sclera slightly warmer towards the corners.
pub fn eye_colors(eyes: &Mesh, centres: [Vec3; 2], iris_radius: f32) -> Vec<[f32; 4]> {
    eyes.positions
        .iter()
        .map(|&p| {
            let (c, side) = if (p - centres[0]).length() < (p - centres[1]).length() {
                (centres[0], 0)
            } else {
                (centres[1], 1)
            };
            let d = p - c;
            let lateral = Vec2::new(d.x, d.y);
            let r = lateral.length();
            if d.z <= 0.0 {
                return [1.0; 4];
            }
            let u = (r / iris_radius).min(2.0);
            if u <= 1.02 {
                let angle = lateral.y.atan2(lateral.x);
                let streak = hash((angle * 11.0).floor() as i32, side, 7) - 0.5;
                // Relative to the iris material's base colour, which is its brightest (the
                // collarette); colours stay within 0..1 (glTF `COLOR_0`).
                let limbal = 1.0 - 0.55 * smoothstep(0.72, 1.0, u);
                let collarette = 1.0 - 0.25 * smoothstep(0.35, 0.55, u);
                let k = (limbal * collarette * (1.0 + 0.3 * streak)).clamp(0.0, 1.0);
                [k, k, k * 0.97, 1.0]
            } else {
                // Sclera: a faint warm tint away from the cornea.
                let w = smoothstep(1.2, 2.0, u) * 0.08;
                [1.0, 1.0 - w, 1.0 - 1.4 * w, 1.0]
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_skin_material_leaves_headroom() {
        for k in 0..3 {
            assert!((SKIN_MATERIAL[k] - SKIN[k] * HEADROOM).abs() < 1e-6);
            assert!(SKIN_MATERIAL[k] <= 1.0);
        }
    }

    #[test]
    fn noise_is_smooth_and_in_range() {
        let mut last = noise(Vec3::new(0.0, 0.3, -0.2), 0.05);
        for i in 1..2000 {
            let v = noise(Vec3::new(i as f32 * 1e-4, 0.3, -0.2), 0.05);
            assert!((0.0..1.0).contains(&v));
            assert!((v - last).abs() < 0.02, "a step at {i}");
            last = v;
        }
    }

    #[test]
    fn signed_distance_is_positive_inside() {
        let square = [
            Vec2::new(0.0, 0.0),
            Vec2::new(1.0, 0.0),
            Vec2::new(1.0, 1.0),
            Vec2::new(0.0, 1.0),
        ];
        assert!((signed_distance(&square, Vec2::new(0.5, 0.4)) - 0.4).abs() < 1e-6);
        assert!((signed_distance(&square, Vec2::new(1.5, 0.5)) + 0.5).abs() < 1e-6);
        let curve = closed_spline(&square, 8);
        assert_eq!(curve.len(), 32);
        assert_eq!(curve[0], square[0]);
    }
}

//! Picking: what is under the pointer in the 3D view. Joints and feature points are spheres in
//! an obvhs BVH built from the current pose (microseconds for a hundred spheres,
//! `docs/GRAPHICS.md` §5); a ray from the pixel finds the nearest one it passes through. Where
//! it passes through no sphere, the skinned surface answers: [`ray_mesh`] finds the triangle
//! under the pointer and the viewport takes the joint that moves it most. One ray per click
//! tests every triangle once (about 29 000 for the default avatar, a fraction of a
//! millisecond), which is less work than building or refitting a triangle BVH for it.

use glam::{Mat4, Vec2, Vec3, Vec3A};
use obvhs::aabb::Aabb;
use obvhs::bvh2::Bvh2;
use obvhs::bvh2::insertion_removal::build_bvh2_by_insertion;
use obvhs::ray::{Ray, RayHit};

/// What can be picked.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Pick {
    /// A model joint (palette index).
    Joint(usize),
    /// A feature point, by label (`"2.1"`).
    FeaturePoint(String),
}

/// One pickable sphere.
#[derive(Debug, Clone, PartialEq)]
pub struct Sphere {
    /// What it stands for.
    pub pick: Pick,
    /// Centre (model units).
    pub centre: Vec3,
    /// Radius (model units).
    pub radius: f32,
}

/// Spheres in a BVH.
pub struct Picker {
    spheres: Vec<Sphere>,
    bvh: Option<Bvh2>,
}

impl Picker {
    /// Builds the BVH over `spheres` (non-finite ones are left out).
    pub fn new(spheres: Vec<Sphere>) -> Picker {
        let spheres: Vec<Sphere> = spheres
            .into_iter()
            .filter(|s| s.centre.is_finite() && s.radius.is_finite() && s.radius > 0.0)
            .collect();
        let aabbs: Vec<Aabb> = spheres
            .iter()
            .map(|s| {
                let c = Vec3A::from(s.centre);
                let r = Vec3A::splat(s.radius);
                Aabb::new(c - r, c + r)
            })
            .collect();
        // Built by insertion: obvhs's other builders time themselves with
        // `std::time::Instant`, which panics in a page (issue #18); for the few hundred spheres
        // of a character the insertion build is as quick.
        let bvh = (!aabbs.is_empty()).then(|| build_bvh2_by_insertion(&aabbs));
        Picker { spheres, bvh }
    }

    /// The nearest sphere the ray `origin + t·dir` (t > 0) passes through, and its `t`.
    pub fn pick(&self, origin: Vec3, dir: Vec3) -> Option<(&Sphere, f32)> {
        let bvh = self.bvh.as_ref()?;
        let dir = dir.try_normalize()?;
        let ray = Ray::new_inf(origin.into(), dir.into());
        let mut hit = RayHit::none();
        let found = bvh.ray_traverse(ray, &mut hit, |r, id| {
            let s = &self.spheres[bvh.primitive_indices[id] as usize];
            ray_sphere(r, s.centre, s.radius)
        });
        if !found {
            return None;
        }
        let s = &self.spheres[bvh.primitive_indices[hit.primitive_id as usize] as usize];
        Some((s, hit.t))
    }
}

/// Where a ray meets a triangle mesh.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SurfaceHit {
    /// Distance along the (unit) ray.
    pub t: f32,
    /// The triangle (index into the triangle list).
    pub triangle: usize,
    /// Barycentric weights of the triangle's three corners at the hit.
    pub weights: [f32; 3],
}

/// Triangles per bounding box in [`ray_mesh`]'s first pass.
const CHUNK: usize = 32;

/// The nearest triangle of `indices` (a triangle list into `positions`) that the ray
/// `origin + t·dir` (t > 0) crosses, from either side; degenerate triangles are never hit.
///
/// Triangles are taken [`CHUNK`] at a time: the chunk's bounding box first (a mesh's triangle
/// order keeps neighbours together, so most boxes are small and missed), then its triangles.
pub fn ray_mesh(
    origin: Vec3,
    dir: Vec3,
    positions: &[Vec3],
    indices: &[u32],
) -> Option<SurfaceHit> {
    let dir = dir.try_normalize()?;
    let inv_dir = dir.recip();
    let mut best: Option<SurfaceHit> = None;
    let corners = |t: &[u32]| -> Option<[Vec3; 3]> {
        Some([
            *positions.get(t[0] as usize)?,
            *positions.get(t[1] as usize)?,
            *positions.get(t[2] as usize)?,
        ])
    };
    for (c, chunk) in indices.chunks(3 * CHUNK).enumerate() {
        let (mut lo, mut hi) = (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY));
        for &i in chunk {
            if let Some(&p) = positions.get(i as usize) {
                lo = lo.min(p);
                hi = hi.max(p);
            }
        }
        let limit = best.map_or(f32::INFINITY, |h| h.t);
        if !ray_box(origin, inv_dir, lo, hi, limit) {
            continue;
        }
        for (k, t) in chunk.chunks_exact(3).enumerate() {
            let Some([a, b, c3]) = corners(t) else {
                continue;
            };
            if let Some((dist, weights)) = ray_triangle(origin, dir, a, b, c3)
                && best.is_none_or(|h| dist < h.t)
            {
                best = Some(SurfaceHit {
                    t: dist,
                    triangle: c * CHUNK + k,
                    weights,
                });
            }
        }
    }
    best
}

/// Whether the ray (direction given by its reciprocal) enters the box before `limit`.
fn ray_box(origin: Vec3, inv_dir: Vec3, lo: Vec3, hi: Vec3, limit: f32) -> bool {
    let t0 = (lo - origin) * inv_dir;
    let t1 = (hi - origin) * inv_dir;
    let near = t0.min(t1).max_element();
    let far = t0.max(t1).min_element();
    // NaN (a zero direction component on the box's plane) compares false: the box is kept.
    !(near > far || far < 0.0 || near > limit)
}

/// Möller–Trumbore: distance and barycentric weights where the ray crosses triangle `abc`.
fn ray_triangle(origin: Vec3, dir: Vec3, a: Vec3, b: Vec3, c: Vec3) -> Option<(f32, [f32; 3])> {
    let (e1, e2) = (b - a, c - a);
    let p = dir.cross(e2);
    let det = e1.dot(p);
    if det.abs() < 1e-12 {
        return None;
    }
    let inv = 1.0 / det;
    let s = origin - a;
    let u = s.dot(p) * inv;
    if !(0.0..=1.0).contains(&u) {
        return None;
    }
    let q = s.cross(e1);
    let v = dir.dot(q) * inv;
    if v < 0.0 || u + v > 1.0 {
        return None;
    }
    let dist = e2.dot(q) * inv;
    (dist > 0.0).then_some((dist, [1.0 - u - v, u, v]))
}

/// Distance along `r` to the sphere's first surface crossing (or, starting inside, the exit),
/// `f32::INFINITY` when it misses or lies outside `r.tmin..r.tmax`.
fn ray_sphere(r: &Ray, centre: Vec3, radius: f32) -> f32 {
    let o = Vec3::from(r.origin) - centre;
    let d = Vec3::from(r.direction);
    let b = o.dot(d);
    let c = o.length_squared() - radius * radius;
    let disc = b * b - c;
    if disc < 0.0 {
        return f32::INFINITY;
    }
    let s = disc.sqrt();
    for t in [-b - s, -b + s] {
        if t > r.tmin && t < r.tmax {
            return t;
        }
    }
    f32::INFINITY
}

/// The ray through pixel `px` of a `size` view (pixels, y down) for `view_proj` (wgpu clip
/// space): origin on the near plane and unit direction.
pub fn pixel_ray(px: Vec2, size: Vec2, view_proj: Mat4) -> (Vec3, Vec3) {
    let ndc = Vec2::new(
        px.x / size.x.max(1.0) * 2.0 - 1.0,
        1.0 - px.y / size.y.max(1.0) * 2.0,
    );
    let inv = view_proj.inverse();
    let near = inv.project_point3(ndc.extend(0.0));
    let far = inv.project_point3(ndc.extend(1.0));
    (near, (far - near).normalize_or_zero())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::Camera;

    fn spheres() -> Vec<Sphere> {
        (0..50)
            .map(|i| Sphere {
                pick: Pick::Joint(i),
                centre: Vec3::new(i as f32 * 0.1 - 2.5, 1.0, 0.0),
                radius: 0.03,
            })
            .chain([Sphere {
                pick: Pick::FeaturePoint("2.1".into()),
                centre: Vec3::new(0.0, 1.6, 0.1),
                radius: 0.01,
            }])
            .collect()
    }

    #[test]
    fn the_pixel_of_a_projected_centre_picks_that_sphere() {
        let cam = Camera::look_at(Vec3::new(0.3, 1.2, 3.0), Vec3::new(0.0, 1.0, 0.0), Vec3::Y);
        let (w, h) = (640u32, 480u32);
        let vp = cam.view_proj(w as f32 / h as f32);
        let picker = Picker::new(spheres());
        for target in [
            Pick::Joint(7),
            Pick::Joint(30),
            Pick::FeaturePoint("2.1".into()),
        ] {
            let s = spheres().into_iter().find(|s| s.pick == target).unwrap();
            let px = cam.project(s.centre, w, h).unwrap();
            let (o, d) = pixel_ray(px, Vec2::new(w as f32, h as f32), vp);
            let (hit, t) = picker.pick(o, d).expect("hit");
            assert_eq!(hit.pick, target);
            assert!((o + d * t).distance(s.centre) <= s.radius * 1.01);
        }
        // Between the spheres: nothing.
        let px = cam.project(Vec3::new(0.05, 1.3, 0.0), w, h).unwrap();
        let (o, d) = pixel_ray(px, Vec2::new(w as f32, h as f32), vp);
        assert!(picker.pick(o, d).is_none());
    }

    #[test]
    fn a_ray_meets_the_nearest_triangle_with_its_barycentric_weights() {
        // Two unit squares facing +Z, at z = 0 and z = -1, each two triangles.
        let mut positions = Vec::new();
        let mut indices = Vec::new();
        for z in [0.0, -1.0] {
            let base = positions.len() as u32;
            positions.extend([
                Vec3::new(0.0, 0.0, z),
                Vec3::new(1.0, 0.0, z),
                Vec3::new(1.0, 1.0, z),
                Vec3::new(0.0, 1.0, z),
            ]);
            indices.extend([base, base + 1, base + 2, base, base + 2, base + 3]);
        }
        let origin = Vec3::new(0.75, 0.25, 5.0);
        let hit = ray_mesh(origin, Vec3::NEG_Z, &positions, &indices).expect("hit");
        assert_eq!(hit.triangle, 0);
        assert!((hit.t - 5.0).abs() < 1e-5);
        let at: Vec3 = hit
            .weights
            .iter()
            .zip(&indices[0..3])
            .map(|(w, &i)| positions[i as usize] * *w)
            .sum();
        assert!(at.distance(Vec3::new(0.75, 0.25, 0.0)) < 1e-5);
        // From behind, the far square is the nearer one; beside the squares, nothing.
        let back = ray_mesh(Vec3::new(0.25, 0.75, -5.0), Vec3::Z, &positions, &indices);
        assert_eq!(back.map(|h| h.triangle), Some(3));
        assert!(ray_mesh(Vec3::new(2.0, 0.5, 5.0), Vec3::NEG_Z, &positions, &indices).is_none());
        // Out-of-range indices and a zero direction are ignored.
        assert!(ray_mesh(origin, Vec3::NEG_Z, &positions, &[0, 1, 99]).is_none());
        assert!(ray_mesh(origin, Vec3::ZERO, &positions, &indices).is_none());
    }

    #[test]
    fn empty_and_degenerate_input_do_not_panic() {
        assert!(Picker::new(Vec::new()).pick(Vec3::ZERO, Vec3::Z).is_none());
        let p = Picker::new(vec![Sphere {
            pick: Pick::Joint(0),
            centre: Vec3::NAN,
            radius: 1.0,
        }]);
        assert!(p.pick(Vec3::ZERO, Vec3::ZERO).is_none());
    }

    #[test]
    fn a_sweep_of_rays_finds_each_sphere_in_turn() {
        // (Its speed is measured in docs/PERFORMANCE.md, not asserted: the machine's load varies.)
        let picker = Picker::new(spheres());
        let mut found = std::collections::BTreeSet::new();
        for i in 0..1000 {
            let x = i as f32 / 1000.0 * 5.0 - 2.5;
            if let Some((s, _)) = picker.pick(Vec3::new(x, 1.0, 5.0), Vec3::NEG_Z) {
                found.insert(format!("{:?}", s.pick));
            }
        }
        assert_eq!(found.len(), 50);
    }
}

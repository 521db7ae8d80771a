//! Picking: what is under the pointer in the 3D view. Joints and feature points are spheres in
//! an obvhs BVH built from the current pose (microseconds for a hundred spheres,
//! graphics-stack.md §5); a ray from the pixel finds the nearest one it passes through.

use std::time::Duration;

use glam::{Mat4, Vec2, Vec3, Vec3A};
use obvhs::BvhBuildParams;
use obvhs::aabb::Aabb;
use obvhs::bvh2::Bvh2;
use obvhs::bvh2::builder::build_bvh2;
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
        let bvh = (!aabbs.is_empty()).then(|| {
            build_bvh2(
                &aabbs,
                BvhBuildParams::fastest_build(),
                &mut Duration::default(),
            )
        });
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

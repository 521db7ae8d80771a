//! FAPU from the bound feature points (`docs/BODY-AND-FACE.md` §4.1: ES0 = 3.5.x − 3.6.x,
//! IRISD0 = 3.1.y − 3.3.y, ENS0 = 3.5.y − 9.15.y, MNS0 = 9.15.y − 2.2.y, MW0 = 8.3.x − 8.4.x)
//! and the checks of the binding: the FAPU positive, left/right points mirror images, midline
//! points on x = 0, the inner lip contour inside the outer one.

use anyhow::{Result, ensure};
use fbaview::standard::feature_points::feature_point;
use glam::Vec3;

/// FAPU lengths, metres.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Fapu0 {
    pub es0: f32,
    pub irisd0: f32,
    pub ens0: f32,
    pub mns0: f32,
    pub mw0: f32,
}

impl Fapu0 {
    /// From feature point positions.
    pub fn measure(at: &dyn Fn(&str) -> Result<Vec3>) -> Result<Fapu0> {
        Ok(Fapu0 {
            es0: at("3.5")?.x - at("3.6")?.x,
            irisd0: at("3.1")?.y - at("3.3")?.y,
            ens0: at("3.5")?.y - at("9.15")?.y,
            mns0: at("9.15")?.y - at("2.2")?.y,
            mw0: at("8.3")?.x - at("8.4")?.x,
        })
    }

    /// The five lengths with their names.
    pub fn named(&self) -> [(&'static str, f32); 5] {
        [
            ("ES0", self.es0),
            ("IRISD0", self.irisd0),
            ("ENS0", self.ens0),
            ("MNS0", self.mns0),
            ("MW0", self.mw0),
        ]
    }

    /// The same lengths on the estimated neutral face of `docs/BODY-AND-FACE.md` §4.5
    /// (`FeaturePointDef::estimate`), for comparison.
    pub fn estimate() -> Result<Fapu0> {
        Fapu0::measure(&|label| {
            feature_point(label)
                .and_then(|f| f.estimate)
                .map(Vec3::from_array)
                .ok_or_else(|| anyhow::anyhow!("no estimate for {label}"))
        })
    }
}

/// The checks; returns one summary line.
pub fn check(
    fapu: &Fapu0,
    pairs: &[(&'static str, &'static str)],
    at: &dyn Fn(&str) -> Result<Vec3>,
) -> Result<String> {
    for (name, v) in fapu.named() {
        ensure!(v > 0.0, "FAPU {name} = {v} is not positive");
    }
    let mut worst = 0f32;
    for &(l, r) in pairs {
        let (a, b) = (at(l)?, at(r)?);
        worst = worst.max((a - Vec3::new(-b.x, b.y, b.z)).length());
        ensure!(
            a.x > 0.0 && b.x < 0.0,
            "{l} should lie on the left (+x), {r} on the right"
        );
    }
    ensure!(
        worst < 1e-4,
        "left/right points differ from mirror images by {worst} m"
    );
    for label in [
        "2.1", "2.2", "2.3", "2.10", "8.1", "8.2", "9.3", "9.15", "6.1", "6.2",
    ] {
        ensure!(at(label)?.x.abs() < 1e-4, "{label} is off the midline");
    }
    let outer: Vec<Vec3> = ["8.3", "8.5", "8.1", "8.6", "8.4", "8.8", "8.2", "8.7"]
        .iter()
        .map(|l| at(l))
        .collect::<Result<_>>()?;
    for label in ["2.2", "2.3", "2.4", "2.5", "2.6", "2.7", "2.8", "2.9"] {
        ensure!(
            inside_or_on(&outer, at(label)?, 1e-4),
            "inner lip point {label} lies outside the outer lip contour"
        );
    }
    ensure!(
        at("2.2")?.y < at("8.1")?.y && at("2.3")?.y > at("8.2")?.y,
        "the inner lip midpoints do not lie between the outer ones"
    );
    Ok(format!(
        "left/right points mirror each other within {worst:.1e} m; midline points on x = 0; the \
         inner lip points lie inside the outer lip contour (front view)"
    ))
}

/// Whether `p` lies inside the polygon `poly` (x-y plane) or within `tol` of its boundary.
fn inside_or_on(poly: &[Vec3], p: Vec3, tol: f32) -> bool {
    let mut inside = false;
    let n = poly.len();
    for k in 0..n {
        let (a, b) = (poly[k], poly[(k + 1) % n]);
        let ab = (b - a).truncate();
        let ap = (p - a).truncate();
        let t = (ap.dot(ab) / ab.length_squared().max(1e-20)).clamp(0.0, 1.0);
        if (ap - ab * t).length() <= tol {
            return true;
        }
        if (a.y > p.y) != (b.y > p.y) {
            let x = a.x + (p.y - a.y) / (b.y - a.y) * (b.x - a.x);
            if p.x < x {
                inside = !inside;
            }
        }
    }
    inside
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn polygon_inside_on_and_outside() {
        let sq = [
            Vec3::new(0.0, 0.0, 0.0),
            Vec3::new(1.0, 0.0, 0.0),
            Vec3::new(1.0, 1.0, 0.0),
            Vec3::new(0.0, 1.0, 0.0),
        ];
        assert!(inside_or_on(&sq, Vec3::new(0.5, 0.5, 3.0), 1e-6));
        assert!(inside_or_on(&sq, Vec3::new(1.0, 0.5, 0.0), 1e-6));
        assert!(!inside_or_on(&sq, Vec3::new(1.5, 0.5, 0.0), 1e-6));
    }

    #[test]
    fn the_estimated_face_gives_the_documented_fapu() {
        // docs/BODY-AND-FACE.md §4.5: ES0 0.0672, IRISD0 0.0124, ENS0 0.0405, MNS0 0.0248,
        // MW0 0.0531.
        let f = Fapu0::estimate().unwrap();
        for (got, want) in [
            (f.es0, 0.0672),
            (f.irisd0, 0.0124),
            (f.ens0, 0.0405),
            (f.mns0, 0.0248),
            (f.mw0, 0.0530),
        ] {
            assert!((got - want).abs() < 2e-4, "{got} vs {want}");
        }
    }
}

//! FAPU measured on the neutral face (overview Table 1; `docs/BODY-AND-FACE.md` §4.1).

use std::collections::BTreeMap;

use glam::Vec3;

use super::FaceError;
use crate::standard::fap::Fapu;

/// The neutral-face distances the FAP units derive from, in model units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Fapu0 {
    /// `IRISD0 = 3.1.y − 3.3.y` (left eye lid opening = iris diameter).
    pub irisd: f32,
    /// `ES0 = 3.5.x − 3.6.x` (pupil separation).
    pub es: f32,
    /// `ENS0 = 3.5.y − 9.15.y` (eye–nose separation).
    pub ens: f32,
    /// `MNS0 = 9.15.y − 2.2.y` (mouth–nose separation).
    pub mns: f32,
    /// `MW0 = 8.3.x − 8.4.x` (mouth width).
    pub mw: f32,
}

impl Fapu0 {
    /// Measures the distances on the neutral feature point positions (label → rest position).
    pub fn measure(fp: &BTreeMap<String, Vec3>) -> Result<Fapu0, FaceError> {
        let p = |l: &'static str| fp.get(l).copied().ok_or(FaceError::MissingFapuPoint(l));
        let f = Fapu0 {
            irisd: p("3.1")?.y - p("3.3")?.y,
            es: p("3.5")?.x - p("3.6")?.x,
            ens: p("3.5")?.y - p("9.15")?.y,
            mns: p("9.15")?.y - p("2.2")?.y,
            mw: p("8.3")?.x - p("8.4")?.x,
        };
        for (name, value) in [
            ("IRISD", f.irisd),
            ("ES", f.es),
            ("ENS", f.ens),
            ("MNS", f.mns),
            ("MW", f.mw),
        ] {
            if !(value.is_finite() && value > 0.0) {
                return Err(FaceError::BadFapu { name, value });
            }
        }
        Ok(f)
    }

    /// Model units (or radians for `Au`) per FAP value: the distance / 1024, or 1e-5 rad.
    pub fn unit(&self, u: Fapu) -> f32 {
        match u {
            Fapu::Irisd => self.irisd / 1024.0,
            Fapu::Es => self.es / 1024.0,
            Fapu::Ens => self.ens / 1024.0,
            Fapu::Mns => self.mns / 1024.0,
            Fapu::Mw => self.mw / 1024.0,
            Fapu::Au => 1e-5,
            Fapu::None => 0.0,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn estimates() -> BTreeMap<String, Vec3> {
        crate::standard::feature_points::FEATURE_POINTS
            .iter()
            .filter_map(|f| Some((f.id.to_string(), Vec3::from_array(f.estimate?))))
            .collect()
    }

    #[test]
    fn fapu_of_the_estimated_layout_matches_body_and_face_4_5() {
        // §4.5: ES0 0.0672, IRISD0 0.0124, ENS0 0.0405, MNS0 0.0248, MW0 0.0531 (metres).
        let f = Fapu0::measure(&estimates()).unwrap();
        for (got, want) in [
            (f.es, 0.0672),
            (f.irisd, 0.0124),
            (f.ens, 0.0405),
            (f.mns, 0.0248),
            (f.mw, 0.0531),
        ] {
            assert!((got - want).abs() < 2e-4, "{got} vs {want}");
        }
        assert!((f.unit(Fapu::Mw) * 1024.0 - f.mw).abs() < 1e-7);
        assert_eq!(f.unit(Fapu::Au), 1e-5);
    }

    #[test]
    fn missing_and_inverted_points_are_errors() {
        let mut fp = estimates();
        fp.remove("9.15");
        assert_eq!(
            Fapu0::measure(&fp),
            Err(FaceError::MissingFapuPoint("9.15"))
        );
        let mut fp = estimates();
        fp.insert("3.6".into(), Vec3::new(1.0, 1.6, 0.06));
        assert!(matches!(
            Fapu0::measure(&fp),
            Err(FaceError::BadFapu { name: "ES", .. })
        ));
    }
}

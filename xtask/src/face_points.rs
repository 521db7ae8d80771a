//! Binding the MPEG-4 facial feature points to vertices (`docs/BODY-AND-FACE.md` §4.4, and §4.5:
//! on a real mesh the feature points are picked on the mesh itself).
//!
//! Every point a low-level FAP moves (the feature points of FAPs 3–68 in `standard::fap`) is
//! bound, plus 9.15, which the FAPU ENS0 and MNS0 need. Points on the figure's left are found by
//! the rules below; their right partners are the base mesh's mirror vertices (`hm08.mirror`),
//! the pairs coming from `standard::fap::FAP_LR_PAIRS` and FAP 47's two tongue borders. The
//! rules look at the re-posed neutral face ([`Face`]): "visible" means not hidden in the front
//! view; "lower" (lip, jaw) means the bones below the rig's `jaw` carry at least half of the
//! vertex's weight; the search windows are measured in eye separations (ES).
//!
//! * 9.3 pronasale: the most forward midline vertex 0.3–0.9 ES below the eyes.
//! * 2.1 menton: the midline vertex at the tail of the rig's `jaw` bone (MakeHuman ends it at
//!   the bottom of the chin).
//! * The *lip line*, the mouth's slit: visible lip vertices (with weight on an `oris*` bone)
//!   between 2.1 and 9.3 next to a hidden one. 2.2 / 2.3: its midline vertex on the upper /
//!   lower lip; 2.4: its lateral end; 2.6 / 2.8: its upper / lower vertex nearest (in x) halfway
//!   between the midline and 2.4.
//! * 8.1 / 8.2 labrale superius / inferius: the most forward visible midline vertex of the upper
//!   / lower lip (lip bones carrying a quarter of the weight). 8.3: the lip corner, the visible
//!   neighbour of 2.4 furthest out (one step past the slit: on this closed neutral mouth the
//!   outer corner nearly coincides with the inner). 8.5 / 8.7: in the column halfway (in x)
//!   between the midline and 8.3, the upper / lower lip vertex whose distance over the lip
//!   from the lip line is that of 8.1 / 8.2.
//! * 2.10 chin boss: below the labiomental fold (the deepest point of the upper half of the
//!   midline profile between 2.1 and 8.2), the most forward midline vertex.
//! * 9.15 subnasale: the midline point between 8.1 and 9.3 deepest behind the chord from 8.1
//!   to 9.3.
//! * 3.1 / 3.3: the *lid margins* are the visible vertices around the eye next to a vertex
//!   hidden behind the eyeball; the upper / lower one closest to the pupil's x.
//! * 4.1 / 4.3 / 4.5, 5.1 / 5.3 and 9.1: the vertex that the face unit made for that feature
//!   moves most (`browInnerUp`, `browDownLeft`, `browOuterUpLeft`; `cheekPuff` beside the lip
//!   corner, `cheekSquintLeft` between the eye and 9.15; `noseSneerLeft` between 9.15 and the
//!   window of 9.3).
//! * 10.1 / 10.3: the highest / rearmost vertex of the ear, i.e. of the vertices that
//!   MakeHuman's `l-ear-trans-up` target moves as a whole.
//! * 3.5: the pole of the generated left eyeball (`eyes` mesh).
//! * 6.1: the tongue's foremost midline vertex; 6.2: the highest midline vertex of its middle
//!   third (front to back); 6.3: its leftmost vertex (`teeth` mesh: the tongue is its second
//!   primitive, sharing its vertices).

use std::collections::BTreeMap;

use anyhow::{Context as _, Result, ensure};
use fbaview::standard::fap::{FAP_LR_PAIRS, FAPS, fap};
use fbaview::standard::feature_points::FEATURE_POINTS;
use glam::Vec3;

use crate::eyes::Eyes;
use crate::face::{Face, best};
use crate::face_regions::{self, REGION_SHARE};
use crate::fapu::{self, Fapu0};
use crate::model::Mesh;

/// Where a feature point lies.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FpVertex {
    Body(u32),
    Eyes(u32),
    Teeth(u32),
}

/// The face binding.
#[derive(Debug, Clone, PartialEq)]
pub struct FaceBinding {
    /// Feature point id → vertex, in `FEATURE_POINTS` order.
    pub points: Vec<(&'static str, FpVertex)>,
    /// Region name → body vertices (increasing).
    pub regions: Vec<(&'static str, Vec<u32>)>,
    /// Left and right pupil vertices of the eyes mesh (the centre first).
    pub pupils: [Vec<u32>; 2],
    pub fapu: Fapu0,
    /// Summary lines.
    pub report: Vec<String>,
}

/// The lid margin points (3.1/3.2 upper, 3.3/3.4 lower; body vertices, left then right) and
/// the lid openings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Lids {
    pub upper: [u32; 2],
    pub lower: [u32; 2],
    pub opening: [f32; 2],
}

impl Lids {
    /// IRISD0: the lid opening (§4.1: the iris diameter "by definition … equal to the distance
    /// between upper and lower eyelid" in the neutral face).
    pub fn irisd0(&self) -> f32 {
        0.5 * (self.opening[0] + self.opening[1])
    }
}

/// The feature points every FAP 3–68 moves, plus 9.15.
pub fn needed() -> Vec<&'static str> {
    let mut v: Vec<&'static str> = FAPS
        .iter()
        .filter(|f| f.number >= 3)
        .flat_map(|f| f.feature_point.into_iter().chain(f.feature_point_2))
        .chain(["9.15"])
        .collect();
    v.sort_unstable();
    v.dedup();
    v
}

/// Left/right feature point pairs `(left, right)`.
pub fn pairs() -> Vec<(&'static str, &'static str)> {
    let mut out: Vec<(&'static str, &'static str)> = Vec::new();
    let pair = FAP_LR_PAIRS
        .iter()
        .filter_map(|&(l, r)| Some((fap(l)?.feature_point?, fap(r)?.feature_point?)));
    let both = FAPS
        .iter()
        .filter_map(|f| Some((f.feature_point?, f.feature_point_2?)));
    for p in pair.chain(both) {
        if p.0 != p.1 && !out.contains(&p) {
            out.push(p);
        }
    }
    out
}

impl Face<'_> {
    /// The lid margin points.
    pub fn lids(&self) -> Result<Lids> {
        let c = self.eye_centres[0];
        let margin =
            self.opening_edge(|i| self.p(i).distance(c) < 0.5 * self.es && self.p(i).z > c.z);
        let pick = |above: bool| {
            best(
                margin
                    .iter()
                    .copied()
                    .filter(|&i| (self.p(i).y > c.y) == above),
                |i| (self.p(i).x - c.x).abs(),
            )
            .with_context(|| format!("no {} lid margin", if above { "upper" } else { "lower" }))
        };
        let (u, l) = (pick(true)?, pick(false)?);
        let upper = [u, self.mirror[u as usize]];
        let lower = [l, self.mirror[l as usize]];
        let opening = [0, 1].map(|s| self.p(upper[s]).y - self.p(lower[s]).y);
        ensure!(opening[0] > 0.0, "the lids are closed or crossed");
        Ok(Lids {
            upper,
            lower,
            opening,
        })
    }

    /// The rules for the body points on the left and on the midline.
    fn left_points(&self, lids: &Lids) -> Result<BTreeMap<&'static str, u32>> {
        let es = self.es;
        let eye = self.eye_centres[0];
        let mut left = BTreeMap::new();
        let y = |i: u32| self.p(i).y;
        let x = |i: u32| self.p(i).x;
        let z = |i: u32| self.p(i).z;

        let nose_tip = best(
            self.midline_visible(|i| y(i) < eye.y - 0.3 * es && y(i) > eye.y - 0.9 * es),
            |i| -z(i),
        )
        .context("no nose tip")?;
        let jaw_tail = self.mh.rig.bones[self.mh.rig.bone("jaw")?].tail;
        let menton = best(self.vertices().filter(|&i| self.midline(i)), |i| {
            self.mh.positions[self.base[i as usize] as usize].distance(jaw_tail)
        })
        .context("no chin")?;

        // The lip line and the inner contour.
        let in_mouth = |i: u32| {
            self.lip[i as usize] > 0.0
                && y(i) < y(nose_tip)
                && y(i) > y(menton)
                && x(i).abs() < 0.8 * es
        };
        let line = self.opening_edge(in_mouth);
        let lower = |i: u32| self.jaw[i as usize] >= 0.5;
        let upper_line: Vec<u32> = line.iter().copied().filter(|&i| !lower(i)).collect();
        let lower_line: Vec<u32> = line.iter().copied().filter(|&i| lower(i)).collect();
        let p22 = best(upper_line.iter().copied().filter(|&i| self.midline(i)), y)
            .context("the lip line misses the midline (upper lip)")?;
        let p23 = best(
            lower_line.iter().copied().filter(|&i| self.midline(i)),
            |i| -y(i),
        )
        .context("the lip line misses the midline (lower lip)")?;
        let p24 = best(line.iter().copied().filter(|&i| x(i) > 0.0), |i| -x(i))
            .context("no lip corner")?;
        let halfway = |set: &[u32]| {
            best(set.iter().copied().filter(|&i| x(i) > 0.0), |i| {
                (x(i) - 0.5 * x(p24)).abs()
            })
        };
        let p26 = halfway(&upper_line).context("no upper lip line")?;
        let p28 = halfway(&lower_line).context("no lower lip line")?;

        // The outer contour.
        let lip = |i: u32| self.lip[i as usize] >= REGION_SHARE;
        let p81 = best(self.midline_visible(|i| lip(i) && !lower(i)), |i| -z(i))
            .context("no upper lip")?;
        let p82 = best(self.midline_visible(|i| lip(i) && lower(i)), |i| -z(i))
            .context("no lower lip")?;
        let p83 = best(
            self.neighbours[p24 as usize]
                .iter()
                .copied()
                .filter(|&j| self.visible[j as usize] && x(j) > x(p24)),
            |j| -x(j),
        )
        .unwrap_or(p24);
        let upper_d = self.geodesic(&upper_line, |i| !lower(i) && in_mouth(i));
        let lower_d = self.geodesic(&lower_line, |i| lower(i) && in_mouth(i));
        let column = |i: u32| (x(i) - 0.5 * x(p83)).abs() < 0.05 * es && self.visible[i as usize];
        let level = |d: &[f32], target: f32| {
            best(
                self.vertices()
                    .filter(|&i| column(i) && d[i as usize].is_finite()),
                |i| (d[i as usize] - target).abs(),
            )
        };
        let p85 = level(&upper_d, upper_d[p81 as usize]).context("no outer upper lip")?;
        let p87 = level(&lower_d, lower_d[p82 as usize]).context("no outer lower lip")?;

        // Chin boss below the labiomental fold; subnasale.
        let profile: Vec<u32> = self
            .midline_visible(|i| y(i) > y(menton) && y(i) < y(p82))
            .collect();
        let half_y = 0.5 * (y(menton) + y(p82));
        let fold = best(profile.iter().copied().filter(|&i| y(i) > half_y), z)
            .context("no chin profile")?;
        let p210 = best(profile.iter().copied().filter(|&i| y(i) < y(fold)), |i| {
            -z(i)
        })
        .context("no chin boss")?;
        let philtrum: Vec<u32> = self
            .midline_visible(|i| y(i) > y(p81) && y(i) < y(nose_tip))
            .collect();
        let p915 = self
            .deepest_behind_chord(&philtrum, self.p(p81), self.p(nose_tip))
            .context("no subnasale")?;

        // Brows, cheeks and the nose wing from the face units.
        let brow = |i: u32| x(i) > 0.0 && y(i) > eye.y;
        let p41 = self.unit_peak("browInnerUp", brow)?;
        let p43 = self.unit_peak("browDownLeft", brow)?;
        let p45 = self.unit_peak("browOuterUpLeft", brow)?;
        let p51 = self.unit_peak("cheekPuff", |i| x(i) > x(p83))?;
        let p53 = self.unit_peak("cheekSquintLeft", |i| {
            x(i) > 0.0 && y(i) < eye.y && y(i) > y(p915)
        })?;
        let p91 = self.unit_peak("noseSneerLeft", |i| {
            x(i) > 0.0 && y(i) >= y(p915) && y(i) < eye.y - 0.3 * es
        })?;

        // Ears.
        let ear: Vec<u32> = self
            .mh
            .left_ear
            .iter()
            .filter_map(|v| self.body_of.get(v).copied())
            .collect();
        let p101 = best(ear.iter().copied(), |i| -y(i)).context("no ear")?;
        let p103 = best(ear.iter().copied(), z).context("no ear")?;

        for (label, v) in [
            ("2.1", menton),
            ("2.2", p22),
            ("2.3", p23),
            ("2.4", p24),
            ("2.6", p26),
            ("2.8", p28),
            ("2.10", p210),
            ("3.1", lids.upper[0]),
            ("3.3", lids.lower[0]),
            ("4.1", p41),
            ("4.3", p43),
            ("4.5", p45),
            ("5.1", p51),
            ("5.3", p53),
            ("8.1", p81),
            ("8.2", p82),
            ("8.3", p83),
            ("8.5", p85),
            ("8.7", p87),
            ("9.1", p91),
            ("9.3", nose_tip),
            ("9.15", p915),
            ("10.1", p101),
            ("10.3", p103),
        ] {
            left.insert(label, v);
        }
        Ok(left)
    }

    /// Binds every point, then the regions and the FAPU, and checks them.
    pub fn bind(
        &self,
        teeth: &Mesh,
        tongue: &[u32],
        teeth_mirror: &dyn Fn(u32) -> Option<u32>,
        eyes: &Eyes,
        lids: Lids,
    ) -> Result<FaceBinding> {
        let mut points: BTreeMap<&'static str, FpVertex> = self
            .left_points(&lids)?
            .into_iter()
            .map(|(k, v)| (k, FpVertex::Body(v)))
            .collect();
        points.insert("3.5", FpVertex::Eyes(eyes.pupil_vertices[0][0]));
        points.insert("3.6", FpVertex::Eyes(eyes.pupil_vertices[1][0]));

        // Tongue.
        let tp = |i: u32| teeth.positions[i as usize];
        let mid: Vec<u32> = tongue
            .iter()
            .copied()
            .filter(|&i| teeth_mirror(i) == Some(i))
            .collect();
        let (z0, z1) = tongue
            .iter()
            .fold((f32::INFINITY, f32::NEG_INFINITY), |(a, b), &i| {
                (a.min(tp(i).z), b.max(tp(i).z))
            });
        let middle_third =
            |i: u32| (tp(i).z - z0) * 3.0 > z1 - z0 && (z1 - tp(i).z) * 3.0 > z1 - z0;
        let tip = best(mid.iter().copied(), |i| -tp(i).z).context("no tongue tip")?;
        let top = best(mid.iter().copied().filter(|&i| middle_third(i)), |i| {
            -tp(i).y
        })
        .context("no tongue body")?;
        let border = best(tongue.iter().copied().filter(|&i| tp(i).x > 0.0), |i| {
            -tp(i).x
        })
        .context("no tongue border")?;
        points.insert("6.1", FpVertex::Teeth(tip));
        points.insert("6.2", FpVertex::Teeth(top));
        points.insert("6.3", FpVertex::Teeth(border));

        // Right partners by mirror.
        let pairs = pairs();
        for &(l, r) in &pairs {
            let Some(&v) = points.get(l) else { continue };
            let m = match v {
                FpVertex::Body(i) => FpVertex::Body(self.mirror[i as usize]),
                FpVertex::Teeth(i) => {
                    FpVertex::Teeth(teeth_mirror(i).with_context(|| format!("{l} has no mirror"))?)
                }
                FpVertex::Eyes(_) => continue,
            };
            points.insert(r, m);
        }
        let needed = needed();
        for n in &needed {
            ensure!(points.contains_key(n), "feature point {n} is not bound");
        }

        let at = |label: &str| -> Result<Vec3> {
            Ok(
                match points
                    .get(label)
                    .with_context(|| format!("{label} unbound"))?
                {
                    FpVertex::Body(i) => self.p(*i),
                    FpVertex::Eyes(i) => eyes.positions[*i as usize],
                    FpVertex::Teeth(i) => tp(*i),
                },
            )
        };
        let fapu = Fapu0::measure(&at)?;
        let report = vec![fapu::check(&fapu, &pairs, &at)?];

        let body_point = |label: &str| match points.get(label) {
            Some(FpVertex::Body(i)) => Some(*i),
            _ => None,
        };
        let all_body: Vec<u32> = needed.iter().filter_map(|l| body_point(l)).collect();
        let regions = face_regions::regions(self, &body_point, &all_body)?;

        let ordered: Vec<(&'static str, FpVertex)> = FEATURE_POINTS
            .iter()
            .filter_map(|fp| points.get(fp.id).map(|&v| (fp.id, v)))
            .collect();
        ensure!(
            ordered.len() == points.len(),
            "a bound point is not in the feature point table"
        );
        Ok(FaceBinding {
            points: ordered,
            regions,
            pupils: eyes.pupil_vertices.clone(),
            fapu,
            report,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn points_and_pairs_from_the_fap_table() {
        let n = needed();
        assert_eq!(n.len(), 46);
        for fp in ["2.1", "2.10", "3.5", "6.4", "8.8", "9.15", "10.4"] {
            assert!(n.contains(&fp), "{fp}");
        }
        assert!(!n.contains(&"7.1"));
        let p = pairs();
        assert!(p.contains(&("2.4", "2.5")));
        assert!(p.contains(&("3.5", "3.6")));
        assert!(p.contains(&("6.3", "6.4")));
        assert!(p.contains(&("10.3", "10.4")));
        assert_eq!(p.len(), 18);
    }
}

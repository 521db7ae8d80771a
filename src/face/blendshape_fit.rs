//! FAPs onto a model's named face targets (ARKit, VRM, Oculus visemes): the blendshape fit
//! (`docs/AVATAR.md`, "The blendshape fit").
//!
//! Once per model, [`BlendshapeFit::new`] measures
//! * `J`: what [`FaceRig`] does to the feature points per unit of each FAP it moves the skin
//!   with (the translations of Annex 1: FAPs 3–22, 31–46 and 51–68), from small single-FAP
//!   deformations, the jaw's motion skinned in;
//! * `B`: each named target's displacement at the same points, at weight 1;
//!
//! and keeps the normal equations `A = BᵀB + λI` and `M = BᵀJ`. Per frame,
//! [`BlendshapeFit::frame`] solves `min ‖B w − J f‖²` over `0 ≤ w ≤ 1` (f: the frame's low-level
//! FAPs) by projected over-relaxed Gauss-Seidel on `A w = M f` from `w = 0` (so a frame's
//! weights do not depend on the frames before it), the gradient kept up to date so that a
//! weight held at a bound costs nothing in a sweep. Visemes and expressions (FAPs 1–2) go straight onto the
//! targets that stand for them where the model has them (`viseme_aa`, VRM `happy`); where it has
//! none they are expanded into low-level FAPs first ([`super::highlevel`]) and fitted.
//!
//! The eyeballs, pupils, head and tongue roll (FAPs 23–30, 47–50) are not fitted: they stay the
//! rig's joint motions ([`FaceRig::deform_rigid`]).

use glam::{Mat4, Vec3};

use super::FaceError;
use super::highlevel::{EXPRESSION_PRESETS, VISEME_PRESETS};
use super::rig::{FaceDeform, FaceRig};
use crate::anim::{Expression, Viseme};
use crate::avatar::{Avatar, FaceTargets, FaceUnit, FpVertex};
use crate::standard::NUM_FAPS;
use crate::standard::fap::{Directionality, FAP_GROUPS, FAPS, FapMotion};

/// The ridge added to the normal matrix, as a fraction of its mean diagonal: it keeps targets
/// that move the points alike (a smile and a dimple) from trading large opposite weights.
const RIDGE: f32 = 1e-3;

/// The feature-point displacement (metres) of the single-FAP deformations `J` is measured
/// from: small enough that no limit or fold guard acts.
const PROBE_M: f32 = 0.002;

/// The feature-point displacement (metres) at which [`GroupResidual`] measures each FAP.
pub const RESIDUAL_PROBE_M: f32 = 0.005;

/// A target whose largest displacement at the fitted points is below this (metres) takes no
/// part in the fit.
const MOVES_NOTHING_M: f32 = 1e-4;

/// At most this many Gauss-Seidel sweeps per frame.
const MAX_SWEEPS: usize = 200;

/// Sweeps stop when no weight changes by more than this (a weight of 1e-5 moves a point of the
/// default avatar's largest target, 37 mm, by 0.4 µm).
const SWEEP_TOLERANCE: f64 = 1e-5;

/// Over-relaxation of the sweeps (projected SOR converges for 0 < ω < 2 on a positive definite
/// `A`; above 1 it needs fewer sweeps where targets move the points alike).
const RELAXATION: f64 = 1.5;

/// How well the fit reproduces the FAPs of one FAP group (overview §2.1) on this model.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct GroupResidual {
    /// Group number, 1–10.
    pub group: u8,
    /// The group's name.
    pub name: &'static str,
    /// Cases measured: each fitted FAP of the group at +[`RESIDUAL_PROBE_M`] (and − where
    /// it is bidirectional); for group 1, each viseme and expression preset not driven directly.
    pub cases: usize,
    /// RMS over the cases of `‖B w − J f‖ / ‖J f‖` (0: exact, 1: nothing of it reproduced).
    pub relative: f32,
    /// The largest feature-point miss over the cases, metres.
    pub worst_m: f32,
}

/// The fit of one model.
#[derive(Debug, Clone, PartialEq)]
pub struct BlendshapeFit {
    /// Per fit column, its index in [`FaceTargets::targets`].
    columns: Vec<usize>,
    /// How many named targets the model has (the length of the weights).
    targets: usize,
    /// The feature points fitted, in row order (three rows each).
    points: Vec<String>,
    /// The FAPs fitted (0-based FAP index), in the column order of `j`.
    faps: Vec<usize>,
    /// `BᵀB + λI`, columns × columns, row-major.
    a: Vec<f64>,
    /// `BᵀJ`, columns × faps, row-major.
    m: Vec<f64>,
    /// `B`, rows × columns, row-major (for the residuals).
    b: Vec<f32>,
    /// `J`, rows × faps, row-major.
    j: Vec<f32>,
    /// The target (index in [`FaceTargets::targets`]) standing for each viseme 0–14.
    visemes: [Option<usize>; 15],
    /// The target standing for each expression 0–6.
    expressions: [Option<usize>; 7],
    residuals: Vec<GroupResidual>,
    /// Model units per metre.
    upm: f32,
}

/// The feature points the fit compares (those of the fitted FAPs that the rig binds), and how
/// much of each the jaw carries.
struct Probe<'a> {
    labels: Vec<&'a str>,
    points: Vec<(FpVertex, Vec3)>,
    jaw_weight: Vec<f32>,
}

impl<'a> Probe<'a> {
    fn new(avatar: &Avatar, rig: &FaceRig, faps: &[usize]) -> Probe<'a> {
        let mut labels: Vec<&'a str> = faps
            .iter()
            .flat_map(|&k| [FAPS[k].feature_point, FAPS[k].feature_point_2])
            .flatten()
            .filter(|l| rig.feature_point(l).is_some())
            .collect();
        labels.sort_unstable();
        labels.dedup();
        let points: Vec<(FpVertex, Vec3)> =
            labels.iter().filter_map(|l| rig.feature_point(l)).collect();
        let jaw_joint = avatar.joint_for("temporomandibular");
        let jaw_weight = points
            .iter()
            .map(|(v, _)| {
                jaw_joint.map_or(0.0, |k| {
                    avatar.meshes[v.mesh].weight_on(v.vertex as usize, k as u16)
                })
            })
            .collect();
        Probe {
            labels,
            points,
            jaw_weight,
        }
    }

    /// Rows of the least-squares system: x, y and z of each point.
    fn rows(&self) -> usize {
        3 * self.points.len()
    }
}

/// J (rows × FAPs, row-major): the rig's point motion per unit of each FAP, probed at
/// [`PROBE_M`] (both ways for a bidirectional FAP).
fn fap_motion(rig: &FaceRig, faps: &[usize], probe: &Probe<'_>, upm: f32) -> Vec<f32> {
    let fapu = rig.fapu();
    let points = &probe.points;
    let mut j = vec![0f32; probe.rows() * faps.len()];
    let mut deform = rig.new_deform();
    let mut values = [0f32; NUM_FAPS];
    let mut moved = vec![Vec3::ZERO; points.len()];
    for (c, &k) in faps.iter().enumerate() {
        let unit = fapu.unit(FAPS[k].units);
        if unit.is_nan() || unit <= 0.0 {
            continue;
        }
        let v = PROBE_M * upm / unit;
        let two_sided = FAPS[k].directionality == Directionality::Bidirectional;
        let mut column = vec![Vec3::ZERO; points.len()];
        for s in if two_sided {
            &[1.0, -1.0][..]
        } else {
            &[1.0][..]
        } {
            values[k] = v * s;
            rig.deform_values(&values, &mut deform);
            point_motion(points, &probe.jaw_weight, &deform, &mut moved);
            let share = s / (v * if two_sided { 2.0 } else { 1.0 });
            for (col, m) in column.iter_mut().zip(&moved) {
                *col += *m * share;
            }
        }
        values[k] = 0.0;
        for (p, d) in column.iter().enumerate() {
            for a in 0..3 {
                j[(3 * p + a) * faps.len() + c] = d[a];
            }
        }
    }
    j
}

/// The targets that move the points (VRM's `neutral` and targets that move nothing left out)
/// and B (rows × those targets, row-major): each one's displacement at the points.
fn target_motion(
    avatar: &Avatar,
    targets: &FaceTargets,
    probe: &Probe<'_>,
    upm: f32,
) -> (Vec<usize>, Vec<f32>) {
    let mut columns = Vec::new();
    let mut b_cols: Vec<Vec<f32>> = Vec::new();
    for t in 0..targets.targets.len() {
        if targets.targets[t].unit == FaceUnit::Vrm(crate::avatar::face_names::VrmPreset::Neutral) {
            continue;
        }
        let col: Vec<f32> = probe
            .points
            .iter()
            .flat_map(|(v, _)| targets.delta_at(avatar, t, *v).to_array())
            .collect();
        let largest = col
            .chunks(3)
            .map(|d| Vec3::from_slice(d).length())
            .fold(0.0, f32::max);
        if largest >= MOVES_NOTHING_M * upm {
            columns.push(t);
            b_cols.push(col);
        }
    }
    let n = columns.len();
    let mut b = vec![0f32; probe.rows() * n];
    for (c, col) in b_cols.iter().enumerate() {
        for (r, x) in col.iter().enumerate() {
            b[r * n + c] = *x;
        }
    }
    (columns, b)
}

/// The normal equations of the fit for B of `rows` × `n` and J of `rows` × `nf`: A = BᵀB with a ridge of [`RIDGE`] times its mean diagonal
/// (n × n), and M = BᵀJ (n × FAPs), both row-major in f64.
fn normal_equations(
    b: &[f32],
    j: &[f32],
    rows: usize,
    n: usize,
    nf: usize,
) -> (Vec<f64>, Vec<f64>) {
    let mut a = transposed_product(b, n, b, n, rows);
    let mean_diag = (0..n).map(|i| a[i * n + i]).sum::<f64>() / n.max(1) as f64;
    for i in 0..n {
        a[i * n + i] += f64::from(RIDGE) * mean_diag;
    }
    let m = transposed_product(b, n, j, nf, rows);
    (a, m)
}

/// XᵀY in f64 (`nx` × `ny`, row-major) for X of `rows` × `nx` and Y of `rows` × `ny`.
fn transposed_product(x: &[f32], nx: usize, y: &[f32], ny: usize, rows: usize) -> Vec<f64> {
    let mut out = vec![0f64; nx * ny];
    for r in 0..nx {
        for c in 0..ny {
            out[r * ny + c] = (0..rows)
                .map(|i| f64::from(x[i * nx + r]) * f64::from(y[i * ny + c]))
                .sum();
        }
    }
    out
}

impl BlendshapeFit {
    /// Measures the fit of `avatar`'s named `targets` to what `rig` does.
    pub fn new(
        avatar: &Avatar,
        rig: &FaceRig,
        targets: &FaceTargets,
    ) -> Result<BlendshapeFit, FaceError> {
        if targets.is_empty() {
            return Err(FaceError::NoFaceTargets);
        }
        let upm = avatar.units_per_metre;
        let faps: Vec<usize> = FAPS
            .iter()
            .enumerate()
            .filter(|(_, d)| fitted(d.number, d.motion) && rig.drives(d.number))
            .map(|(k, _)| k)
            .collect();
        let probe = Probe::new(avatar, rig, &faps);
        let j = fap_motion(rig, &faps, &probe, upm);
        let (columns, b) = target_motion(avatar, targets, &probe, upm);
        let (a, m) = normal_equations(&b, &j, probe.rows(), columns.len(), faps.len());
        let labels = probe.labels;
        let unit_of = |u: FaceUnit| targets.find(u);
        let mut fit = BlendshapeFit {
            columns,
            targets: targets.targets.len(),
            points: labels.iter().map(|l| l.to_string()).collect(),
            faps,
            a,
            m,
            b,
            j,
            visemes: std::array::from_fn(|v| {
                (v > 0)
                    .then(|| unit_of(FaceUnit::Viseme(v as u8)))
                    .flatten()
            }),
            expressions: std::array::from_fn(|e| {
                (e > 0)
                    .then(|| unit_of(FaceUnit::Expression(e as u8)))
                    .flatten()
            }),
            residuals: Vec::new(),
            upm,
        };
        fit.residuals = fit.measure_residuals(rig);
        Ok(fit)
    }

    /// One frame: fills `weights` (one per [`FaceTargets::targets`], in 0..1) and returns the
    /// low-level FAP values the rig's rigid part ([`FaceRig::deform_rigid`]) takes: `faps` with
    /// the viseme and expression expanded where the model has no target for them.
    pub fn frame(
        &self,
        faps: &[f32; NUM_FAPS],
        viseme: &Viseme,
        expression: &Expression,
        weights: &mut Vec<f32>,
    ) -> [f32; NUM_FAPS] {
        weights.clear();
        weights.resize(self.targets, 0.0);
        let mut values = [0f32; NUM_FAPS];
        let mut high = |preset: Option<&&[(u8, f32)]>, direct: Option<usize>, w: f32| {
            if w <= 0.0 {
                return;
            }
            match direct {
                Some(t) => weights[t] += w,
                None => {
                    for &(n, x) in preset.into_iter().flat_map(|p| p.iter()) {
                        values[usize::from(n) - 1] += x * w;
                    }
                }
            }
        };
        let b = f32::from(viseme.blend.min(63)) / 63.0;
        for (sel, w) in [(viseme.select1, b), (viseme.select2, 1.0 - b)] {
            let s = usize::from(sel);
            high(
                VISEME_PRESETS.get(s),
                self.visemes.get(s).copied().flatten(),
                w,
            );
        }
        for (sel, i) in [
            (expression.select1, expression.intensity1),
            (expression.select2, expression.intensity2),
        ] {
            let s = usize::from(sel);
            let w = f32::from(i.min(63)) / 63.0;
            high(
                EXPRESSION_PRESETS.get(s),
                self.expressions.get(s).copied().flatten(),
                w,
            );
        }
        for (o, v) in values.iter_mut().zip(faps).skip(2) {
            if v.is_finite() {
                *o += *v;
            }
        }
        let f: Vec<f64> = self.faps.iter().map(|&k| f64::from(values[k])).collect();
        let solved = self.solve(&f);
        for (&t, w) in self.columns.iter().zip(&solved) {
            weights[t] += *w as f32;
        }
        for w in weights.iter_mut() {
            *w = w.clamp(0.0, 1.0);
        }
        values
    }

    /// Projected over-relaxed Gauss-Seidel on `A w = M f` over `0 ≤ w ≤ 1`, from `w = 0`.
    fn solve(&self, f: &[f64]) -> Vec<f64> {
        let n = self.columns.len();
        let nf = self.faps.len();
        let rhs: Vec<f64> = (0..n)
            .map(|r| dot(&self.m[r * nf..(r + 1) * nf], f))
            .collect();
        // The gradient `A w − M f`, kept up to date as weights change: a weight held at a bound
        // costs nothing in a sweep.
        let mut w = vec![0f64; n];
        let mut g: Vec<f64> = rhs.iter().map(|r| -r).collect();
        for _ in 0..MAX_SWEEPS {
            let mut change = 0f64;
            for i in 0..n {
                let d = self.a[i * n + i];
                if d <= 0.0 {
                    continue;
                }
                let next = (w[i] - RELAXATION * g[i] / d).clamp(0.0, 1.0);
                let delta = next - w[i];
                if delta != 0.0 {
                    // A is symmetric: its row i is its column i.
                    for (gk, a) in g.iter_mut().zip(&self.a[i * n..(i + 1) * n]) {
                        *gk += delta * a;
                    }
                    w[i] = next;
                    change = change.max(delta.abs());
                }
            }
            if change < SWEEP_TOLERANCE {
                break;
            }
        }
        w
    }

    /// `(‖B w − J f‖² per point, ‖J f‖²)` for the low-level values `values`.
    fn miss(&self, values: &[f32; NUM_FAPS]) -> (Vec<f32>, f32) {
        let f: Vec<f64> = self.faps.iter().map(|&k| f64::from(values[k])).collect();
        let w = self.solve(&f);
        let (n, nf) = (self.columns.len(), self.faps.len());
        let mut per_point = vec![0f32; self.points.len()];
        let mut want = 0f32;
        for r in 0..3 * self.points.len() {
            let y: f64 = (0..nf).map(|c| f64::from(self.j[r * nf + c]) * f[c]).sum();
            let got: f64 = (0..n).map(|c| f64::from(self.b[r * n + c]) * w[c]).sum();
            per_point[r / 3] += ((got - y) * (got - y)) as f32;
            want += (y * y) as f32;
        }
        (per_point, want)
    }

    fn measure_residuals(&self, rig: &FaceRig) -> Vec<GroupResidual> {
        let fapu = rig.fapu();
        let mut out = Vec::new();
        for g in FAP_GROUPS.iter() {
            let mut cases: Vec<[f32; NUM_FAPS]> = Vec::new();
            if g.number == 1 {
                for (v, p) in VISEME_PRESETS.iter().enumerate().skip(1) {
                    if self.visemes[v].is_none() {
                        cases.push(preset_values(p));
                    }
                }
                for (e, p) in EXPRESSION_PRESETS.iter().enumerate().skip(1) {
                    if self.expressions[e].is_none() {
                        cases.push(preset_values(p));
                    }
                }
            } else {
                for &n in g.members {
                    let k = usize::from(n) - 1;
                    if !self.faps.contains(&k) {
                        continue;
                    }
                    let unit = fapu.unit(FAPS[k].units);
                    let own = self.own_motion(k);
                    if !(unit > 0.0 && own > 0.0) {
                        continue;
                    }
                    let v = RESIDUAL_PROBE_M * self.upm / own;
                    let signs: &[f32] = if FAPS[k].directionality == Directionality::Bidirectional {
                        &[1.0, -1.0]
                    } else {
                        &[1.0]
                    };
                    for s in signs {
                        let mut values = [0f32; NUM_FAPS];
                        values[k] = v * s;
                        cases.push(values);
                    }
                }
            }
            let mut sum_rel = 0f32;
            let mut worst = 0f32;
            let mut counted = 0usize;
            for values in &cases {
                let (per_point, want) = self.miss(values);
                if want <= 0.0 {
                    continue;
                }
                let total: f32 = per_point.iter().sum();
                sum_rel += total / want;
                worst = per_point.iter().fold(worst, |w, p| w.max(p.sqrt()));
                counted += 1;
            }
            if counted > 0 {
                out.push(GroupResidual {
                    group: g.number,
                    name: g.name,
                    cases: counted,
                    relative: (sum_rel / counted as f32).sqrt(),
                    worst_m: worst / self.upm,
                });
            }
        }
        out
    }

    /// The largest point motion per unit of FAP `k` (0-based) in `J`.
    fn own_motion(&self, k: usize) -> f32 {
        let Some(c) = self.faps.iter().position(|&x| x == k) else {
            return 0.0;
        };
        let nf = self.faps.len();
        (0..self.points.len())
            .map(|p| {
                Vec3::new(
                    self.j[(3 * p) * nf + c],
                    self.j[(3 * p + 1) * nf + c],
                    self.j[(3 * p + 2) * nf + c],
                )
                .length()
            })
            .fold(0.0, f32::max)
    }

    /// The fit's residual per FAP group (overview §2.1), groups the fit reaches only.
    pub fn residuals(&self) -> &[GroupResidual] {
        &self.residuals
    }

    /// The targets the fit solves for (indices into [`FaceTargets::targets`]).
    pub fn fitted_targets(&self) -> &[usize] {
        &self.columns
    }

    /// The targets FAPs 1–2 drive directly: `(viseme or expression unit, target index)`.
    pub fn direct_targets(&self) -> Vec<(FaceUnit, usize)> {
        let v = self
            .visemes
            .iter()
            .enumerate()
            .filter_map(|(i, t)| t.map(|t| (FaceUnit::Viseme(i as u8), t)));
        let e = self
            .expressions
            .iter()
            .enumerate()
            .filter_map(|(i, t)| t.map(|t| (FaceUnit::Expression(i as u8), t)));
        v.chain(e).collect()
    }

    /// The feature points the fit reproduces.
    pub fn feature_points(&self) -> impl Iterator<Item = &str> {
        self.points.iter().map(String::as_str)
    }

    /// The FAPs the fit reproduces (numbers 1–68).
    pub fn fitted_faps(&self) -> impl Iterator<Item = u8> + '_ {
        self.faps.iter().map(|&k| FAPS[k].number)
    }
}

/// Whether FAP `number` moves the skin and is fitted: the translations, less the eyeballs'
/// thrust (27–28, a joint motion).
fn fitted(number: u8, motion: FapMotion) -> bool {
    matches!(motion, FapMotion::Translate(_)) && !matches!(number, 27 | 28)
}

/// `Σ a_i b_i` with four running sums (the compiler keeps a single sum in order, unvectorised).
fn dot(a: &[f64], b: &[f64]) -> f64 {
    let mut acc = [0f64; 4];
    let (ca, cb) = (a.chunks_exact(4), b.chunks_exact(4));
    let tail: f64 = ca
        .remainder()
        .iter()
        .zip(cb.remainder())
        .map(|(x, y)| x * y)
        .sum();
    for (x, y) in ca.zip(cb) {
        for k in 0..4 {
            acc[k] += x[k] * y[k];
        }
    }
    acc[0] + acc[1] + acc[2] + acc[3] + tail
}

/// A preset's low-level values at full weight.
fn preset_values(p: &[(u8, f32)]) -> [f32; NUM_FAPS] {
    let mut v = [0f32; NUM_FAPS];
    for &(n, x) in p {
        v[usize::from(n) - 1] += x;
    }
    v
}

/// Each point's displacement from rest under `deform` (its offsets and the jaw's motion, the
/// head at rest): `Σ_c w_c M_c (p + o) − p`, `M` the jaw for the jaw's share, else identity.
fn point_motion(
    points: &[(FpVertex, Vec3)],
    jaw_weight: &[f32],
    deform: &FaceDeform,
    out: &mut [Vec3],
) {
    let jaw: Mat4 = deform.joints.jaw;
    for (((v, rest), w), o) in points.iter().zip(jaw_weight).zip(out.iter_mut()) {
        let off = deform
            .offsets
            .get(v.mesh)
            .and_then(|b| b.get(v.vertex as usize))
            .copied()
            .unwrap_or(Vec3::ZERO);
        let p = *rest + off;
        *o = p + (jaw.transform_point3(p) - p) * *w - *rest;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A fit of two targets onto one point moved by two FAPs: target 0 moves the point +x,
    /// target 1 moves it +x and +y; FAP 0 moves it +x, FAP 1 +y (per unit).
    fn two_targets() -> BlendshapeFit {
        let b = vec![1.0, 1.0, 0.0, 1.0, 0.0, 0.0]; // rows x, y, z; columns t0, t1
        let j = vec![1.0, 0.0, 0.0, 1.0, 0.0, 0.0]; // rows x, y, z; columns f0, f1
        let gram = |p: &[f32], q: &[f32], np: usize, nq: usize, r: usize, c: usize| -> f64 {
            (0..3)
                .map(|i| f64::from(p[i * np + r]) * f64::from(q[i * nq + c]))
                .sum()
        };
        let a = (0..4).map(|k| gram(&b, &b, 2, 2, k / 2, k % 2)).collect();
        let m = (0..4).map(|k| gram(&b, &j, 2, 2, k / 2, k % 2)).collect();
        BlendshapeFit {
            columns: vec![0, 1],
            targets: 2,
            points: vec!["2.1".into()],
            faps: vec![0, 1],
            a,
            m,
            b,
            j,
            visemes: [None; 15],
            expressions: [None; 7],
            residuals: Vec::new(),
            upm: 1.0,
        }
    }

    #[test]
    fn the_bounded_solution_inside_the_box_is_exact() {
        let fit = two_targets();
        // (0.7, 0.2) = 0.5 t0 + 0.2 t1.
        let w = fit.solve(&[0.7, 0.2]);
        assert!(
            (w[0] - 0.5).abs() < 1e-4 && (w[1] - 0.2).abs() < 1e-4,
            "{w:?}"
        );
        let (miss, want) = fit.miss(&{
            let mut v = [0f32; NUM_FAPS];
            v[0] = 0.7;
            v[1] = 0.2;
            v
        });
        assert!(miss[0] < 1e-7 && want > 0.5);
    }

    #[test]
    fn weights_stay_in_the_box() {
        let fit = two_targets();
        // -x cannot be reached with w ≥ 0; +3x is beyond w ≤ 1.
        let w = fit.solve(&[-1.0, 0.0]);
        assert_eq!(w, vec![0.0, 0.0]);
        let w = fit.solve(&[3.0, 0.0]);
        assert!(
            w.iter().all(|x| (0.0..=1.0).contains(x)) && w[0] == 1.0,
            "{w:?}"
        );
    }

    #[test]
    fn dot_matches_the_plain_sum() {
        let a: Vec<f64> = (0..11).map(f64::from).collect();
        let b: Vec<f64> = (0..11).map(|x| f64::from(x) * 0.5 - 1.0).collect();
        let plain: f64 = a.iter().zip(&b).map(|(x, y)| x * y).sum();
        assert!((dot(&a, &b) - plain).abs() < 1e-12);
    }
}

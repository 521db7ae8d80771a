//! What `fbaview info model.glb` reports: the model, how its joints bind to the MPEG-4 skeleton
//! (by H-Anim name, through a rig's name map, or not at all), the H-Anim joints it lacks (folded,
//! `docs/BODY-AND-FACE.md` §2.5), the feature points it binds, and its face binding: the kind
//! of its named face targets and how well the blendshape fit reproduces each FAP group
//! (`docs/AVATAR.md`, "Face binding kinds", "The blendshape fit").

use serde::Serialize;

use crate::avatar::{Avatar, BindKind, FaceTargets, FaceUnit};
use crate::character::{Character, FaceBlend};
use crate::face::GroupResidual;
use crate::standard::fap::FAPS;
use crate::standard::joints::JOINTS;

/// The report.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AvatarInfo {
    pub source: String,
    pub meshes: Vec<MeshInfo>,
    pub vertices: usize,
    pub triangles: usize,
    /// "H-Anim", "Mixamo", ...
    pub naming: String,
    pub units_per_metre: f32,
    /// Height of the rest pose, metres.
    pub height_m: f32,
    /// Joints carrying H-Anim names.
    pub bound: Vec<String>,
    /// `(model joint, H-Anim joint)` matched through the rig's name map.
    pub mapped: Vec<(String, String)>,
    /// Model joints with no H-Anim counterpart (they follow their parent).
    pub unbound: Vec<String>,
    /// BAP joints (Annex 5) the model lacks: their rotations are folded into kept joints.
    pub missing: Vec<String>,
    /// Feature points a FAP moves that the model binds, and those it lacks.
    pub feature_points: Vec<String>,
    pub missing_feature_points: Vec<String>,
    /// FAPU distances in metres, when the face binds (IRISD0, ES0, ENS0, MNS0, MW0).
    pub fapu_m: Option<[f32; 5]>,
    /// Why the face cannot move, when it cannot.
    pub face_error: Option<String>,
    /// The named face targets and their fit.
    pub face_binding: FaceBindingInfo,
}

/// The face binding of a model's named targets (`--face blendshapes`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FaceBindingInfo {
    /// "ARKit", "VRM", "Oculus visemes" (the naming most of its targets follow) or "none".
    pub kind: String,
    /// Every naming its targets follow, with how many units of each.
    pub namings: Vec<(String, usize)>,
    /// How many named face targets it has (one per unit, over every mesh).
    pub named_targets: usize,
    /// The targets the fit solves for.
    pub targets_used: Vec<String>,
    /// `(viseme or expression, target)` that FAPs 1–2 drive directly.
    pub direct: Vec<(String, String)>,
    /// The feature points the fit reproduces.
    pub fitted_feature_points: usize,
    /// The fit's residual per FAP group (each FAP moving its point 5 mm; group 1: the viseme
    /// and expression presets).
    pub residuals: Vec<GroupResidual>,
    /// Why the face cannot play on its targets, when it cannot.
    pub error: Option<String>,
}

/// The face binding of `avatar`, whose face rig is `c.face`.
fn face_binding(avatar: &Avatar, c: &Character) -> FaceBindingInfo {
    let targets = FaceTargets::of(avatar);
    let namings: Vec<(String, usize)> = targets
        .namings
        .iter()
        .map(|(n, k)| (n.label().to_string(), *k))
        .collect();
    let mut info = FaceBindingInfo {
        kind: namings
            .first()
            .map_or_else(|| "none".to_string(), |n| n.0.clone()),
        namings,
        named_targets: targets.targets.len(),
        targets_used: Vec::new(),
        direct: Vec::new(),
        fitted_feature_points: 0,
        residuals: Vec::new(),
        error: None,
    };
    let blend = c
        .face
        .as_ref()
        .map_err(Clone::clone)
        .and_then(|rig| FaceBlend::new(avatar, rig));
    match blend {
        Ok(b) => {
            let name = |t: usize| b.targets.targets[t].name.clone();
            info.targets_used = b.fit.fitted_targets().iter().map(|&t| name(t)).collect();
            info.direct = b
                .fit
                .direct_targets()
                .into_iter()
                .map(|(u, t)| (unit_label(u), name(t)))
                .collect();
            info.fitted_feature_points = b.fit.feature_points().count();
            info.residuals = b.fit.residuals().to_vec();
        }
        Err(e) => info.error = Some(e.to_string()),
    }
    info
}

/// "viseme 10 aa", "expression 1 joy".
fn unit_label(u: FaceUnit) -> String {
    match u {
        FaceUnit::Viseme(v) => format!(
            "viseme {v} {}",
            crate::standard::viseme::viseme(v).map_or("", |d| d.name)
        ),
        FaceUnit::Expression(e) => format!(
            "expression {e} {}",
            crate::standard::expression::EXPRESSIONS
                .get(usize::from(e))
                .map_or("", |d| d.name)
        ),
        other => format!("{other:?}"),
    }
}

/// One mesh.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MeshInfo {
    pub name: String,
    pub vertices: usize,
    pub triangles: usize,
    pub morph_targets: usize,
}

/// Describes a model.
pub fn avatar_info(avatar: &Avatar) -> AvatarInfo {
    let c = Character::new(avatar.clone(), Default::default());
    let mut bound = Vec::new();
    let mut mapped = Vec::new();
    let mut unbound = Vec::new();
    for j in &avatar.joints {
        match (j.bind, j.hanim) {
            (BindKind::Direct, Some(h)) => bound.push(h.to_string()),
            (BindKind::Mapped(_), Some(h)) => mapped.push((j.name.clone(), h.to_string())),
            _ => unbound.push(j.name.clone()),
        }
    }
    let has = |name: &str| avatar.joints.iter().any(|j| j.hanim == Some(name));
    let missing = JOINTS
        .iter()
        .filter(|d| d.annex5_centre.is_some() && !has(d.name))
        .map(|d| d.name.to_string())
        .collect();
    let mut wanted: Vec<&str> = FAPS.iter().filter_map(|f| f.feature_point).collect();
    wanted.extend(["3.5", "3.6", "9.15"]); // the FAPU points
    wanted.sort_by_key(|l| fp_order(l));
    wanted.dedup();
    let binding = avatar.face.as_ref();
    let (mut found, mut lacking) = (Vec::new(), Vec::new());
    for l in wanted {
        if binding.is_some_and(|b| b.feature_points.contains_key(l)) {
            found.push(l.to_string());
        } else {
            lacking.push(l.to_string());
        }
    }
    let upm = avatar.units_per_metre;
    let (fapu_m, face_error) = match &c.face {
        Ok(f) => {
            let u = f.fapu();
            (
                Some([u.irisd, u.es, u.ens, u.mns, u.mw].map(|v| v / upm)),
                None,
            )
        }
        Err(e) => (None, Some(e.to_string())),
    };
    let (lo, hi) = avatar.bounds();
    AvatarInfo {
        source: avatar.source.clone(),
        meshes: avatar
            .meshes
            .iter()
            .map(|m| MeshInfo {
                name: m.name.clone(),
                vertices: m.positions.len(),
                triangles: m.triangle_count(),
                morph_targets: m.morph_targets.len(),
            })
            .collect(),
        vertices: avatar.vertex_count(),
        triangles: avatar.meshes.iter().map(|m| m.triangle_count()).sum(),
        naming: avatar.naming.label().to_string(),
        units_per_metre: upm,
        height_m: (hi.y - lo.y) / upm,
        bound,
        mapped,
        unbound,
        missing,
        feature_points: found,
        missing_feature_points: lacking,
        fapu_m,
        face_error,
        face_binding: face_binding(avatar, &c),
    }
}

/// "2.10" after "2.9".
fn fp_order(l: &str) -> (u32, u32) {
    let (g, i) = l.split_once('.').unwrap_or((l, "0"));
    (g.parse().unwrap_or(0), i.parse().unwrap_or(0))
}

impl AvatarInfo {
    /// The text `info` prints.
    pub fn to_text(&self) -> String {
        let mut s = format!(
            "{}: glTF model, {} vertices, {} triangles, {:.2} m tall ({} units per metre)\n",
            self.source, self.vertices, self.triangles, self.height_m, self.units_per_metre
        );
        for m in &self.meshes {
            s.push_str(&format!(
                "  mesh {:<12} {:>6} vertices {:>6} triangles {:>3} morph targets\n",
                m.name, m.vertices, m.triangles, m.morph_targets
            ));
        }
        s.push_str(&format!("joints: naming {}\n", self.naming));
        s.push_str(&format!(
            "  bound by H-Anim name ({}): {}\n",
            self.bound.len(),
            self.bound.join(" ")
        ));
        if !self.mapped.is_empty() {
            let m: Vec<String> = self
                .mapped
                .iter()
                .map(|(a, b)| format!("{a}->{b}"))
                .collect();
            s.push_str(&format!("  mapped ({}): {}\n", m.len(), m.join(" ")));
        }
        if !self.unbound.is_empty() {
            s.push_str(&format!(
                "  unbound, follow their parent ({}): {}\n",
                self.unbound.len(),
                self.unbound.join(" ")
            ));
        }
        s.push_str(&format!(
            "  missing BAP joints, folded ({}): {}\n",
            self.missing.len(),
            if self.missing.is_empty() {
                "none".to_string()
            } else {
                self.missing.join(" ")
            }
        ));
        s.push_str(&format!(
            "feature points: {} bound{}\n",
            self.feature_points.len(),
            if self.missing_feature_points.is_empty() {
                String::new()
            } else {
                format!(", missing {}", self.missing_feature_points.join(" "))
            }
        ));
        match (&self.fapu_m, &self.face_error) {
            (Some(f), _) => s.push_str(&format!(
                "FAPU (mm): IRISD0 {:.2} ES0 {:.2} ENS0 {:.2} MNS0 {:.2} MW0 {:.2}\n",
                f[0] * 1e3,
                f[1] * 1e3,
                f[2] * 1e3,
                f[3] * 1e3,
                f[4] * 1e3
            )),
            (None, Some(e)) => s.push_str(&format!("face: cannot move: {e}\n")),
            _ => {}
        }
        s.push_str(&self.face_binding.to_text());
        s
    }
}

impl FaceBindingInfo {
    /// The lines `info` prints.
    pub fn to_text(&self) -> String {
        let kinds: Vec<String> = self
            .namings
            .iter()
            .map(|(n, k)| format!("{n} ({k})"))
            .collect();
        let mut s = format!(
            "face targets: {}, {} named{}\n",
            self.kind,
            self.named_targets,
            if kinds.len() > 1 {
                format!(" ({})", kinds.join(" + "))
            } else {
                String::new()
            }
        );
        if let Some(e) = &self.error {
            s.push_str(&format!("  --face blendshapes: cannot play: {e}\n"));
            return s;
        }
        s.push_str(&format!(
            "  fitted ({} targets onto {} feature points): {}\n",
            self.targets_used.len(),
            self.fitted_feature_points,
            self.targets_used.join(" ")
        ));
        if !self.direct.is_empty() {
            let d: Vec<String> = self
                .direct
                .iter()
                .map(|(u, t)| format!("{u}->{t}"))
                .collect();
            s.push_str(&format!("  driven directly: {}\n", d.join(", ")));
        }
        s.push_str("  fit residual per FAP group (relative RMS, worst point miss):\n");
        for r in &self.residuals {
            s.push_str(&format!(
                "    {:>2} {:<48} {:>5.1} % {:>6.2} mm ({} cases)\n",
                r.group,
                r.name,
                r.relative * 100.0,
                r.worst_m * 1e3,
                r.cases
            ));
        }
        s
    }
}

//! The named face targets of a model (`docs/AVATAR.md`, "Face binding kinds"): its morph
//! targets whose names [`super::face_names`] knows, one entry per face unit over every mesh that
//! carries it (the default avatar's `jawOpen` moves the skin of `body` and the lower teeth of
//! `teeth`), and the vertex offsets a set of weights gives.

use glam::Vec3;

use super::face_names::{self, FaceNaming, FaceUnit};
use super::{Avatar, FpVertex};

/// One face unit of a model.
#[derive(Debug, Clone, PartialEq)]
pub struct NamedTarget {
    /// The target's name as the model spells it (its first mesh's).
    pub name: String,
    /// The naming it was matched in.
    pub naming: FaceNaming,
    /// What it stands for.
    pub unit: FaceUnit,
    /// `(mesh, morph target index)` of every mesh that carries it.
    pub slots: Vec<(usize, usize)>,
}

/// The named face targets of one model, in the order of the first mesh that carries them.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct FaceTargets {
    /// One per face unit.
    pub targets: Vec<NamedTarget>,
    /// The namings the model's target names follow, with how many units of each (most first).
    pub namings: Vec<(FaceNaming, usize)>,
}

impl FaceTargets {
    /// The named targets of `avatar` (none when no name matches).
    pub fn of(avatar: &Avatar) -> FaceTargets {
        let mut targets: Vec<NamedTarget> = Vec::new();
        for (mi, m) in avatar.meshes.iter().enumerate() {
            for (ti, t) in m.morph_targets.iter().enumerate() {
                let Some((naming, unit)) = face_names::map(&t.name) else {
                    continue;
                };
                match targets.iter_mut().find(|n| n.unit == unit) {
                    Some(n) => {
                        if !n.slots.iter().any(|s| s.0 == mi) {
                            n.slots.push((mi, ti));
                        }
                    }
                    None => targets.push(NamedTarget {
                        name: t.name.clone(),
                        naming,
                        unit,
                        slots: vec![(mi, ti)],
                    }),
                }
            }
        }
        let namings = face_names::detect(
            avatar
                .meshes
                .iter()
                .flat_map(|m| m.morph_targets.iter().map(|t| t.name.as_str())),
        );
        FaceTargets { targets, namings }
    }

    /// Whether the model has no named face target.
    pub fn is_empty(&self) -> bool {
        self.targets.is_empty()
    }

    /// The index of the target standing for `unit`.
    pub fn find(&self, unit: FaceUnit) -> Option<usize> {
        self.targets.iter().position(|t| t.unit == unit)
    }

    /// What target `t` at weight 1 moves vertex `v` by (zero where it does not move it).
    pub fn delta_at(&self, avatar: &Avatar, t: usize, v: FpVertex) -> Vec3 {
        let Some(target) = self.targets.get(t) else {
            return Vec3::ZERO;
        };
        target
            .slots
            .iter()
            .filter(|s| s.0 == v.mesh)
            .filter_map(|&(m, k)| avatar.meshes.get(m)?.morph_targets.get(k))
            .flat_map(|mt| mt.deltas.iter())
            .filter(|(i, _)| *i == v.vertex)
            .map(|(_, d)| *d)
            .sum()
    }

    /// Adds `Σ weights[t] · delta_t` to the rest-frame vertex offsets of every mesh (`offsets`
    /// indexed as [`Avatar::meshes`]; a mesh's empty buffer is sized when a target moves it).
    /// Weights at or below `1e-5` are skipped.
    pub fn apply(&self, avatar: &Avatar, weights: &[f32], offsets: &mut [Vec<Vec3>]) {
        for (target, &w) in self.targets.iter().zip(weights) {
            if w.is_nan() || w <= 1e-5 {
                continue;
            }
            for &(m, k) in &target.slots {
                let (Some(mesh), Some(buf)) = (avatar.meshes.get(m), offsets.get_mut(m)) else {
                    continue;
                };
                let Some(mt) = mesh.morph_targets.get(k) else {
                    continue;
                };
                if buf.len() != mesh.positions.len() {
                    buf.resize(mesh.positions.len(), Vec3::ZERO);
                }
                for &(i, d) in &mt.deltas {
                    if let Some(o) = buf.get_mut(i as usize) {
                        *o += d * w;
                    }
                }
            }
        }
    }
}

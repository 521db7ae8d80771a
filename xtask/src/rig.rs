//! The MakeHuman default rig of the wheel (`rigs/standard/rig.default.json`,
//! `weights.default.json`) and the base mesh's vertex groups
//! (`mesh_metadata/basemesh_vertex_groups.json`), whose `joint-*` cubes mark MakeHuman's joint
//! centres (`docs/BODY-AND-FACE.md` §5.2, §5.3 step 2).

use std::collections::BTreeMap;

use anyhow::{Context, Result, bail};
use glam::Vec3;
use serde_json::Value;

/// Vertex groups: name → vertex indices (the file stores inclusive `[first, last]` ranges).
pub fn vertex_groups(json: &Value, vertex_count: usize) -> Result<BTreeMap<String, Vec<u32>>> {
    let obj = json
        .as_object()
        .context("basemesh_vertex_groups.json: not an object")?;
    let mut out = BTreeMap::new();
    for (name, ranges) in obj {
        let mut v = Vec::new();
        for r in ranges
            .as_array()
            .with_context(|| format!("vertex group {name}: not a list of ranges"))?
        {
            let pair = r.as_array().filter(|p| p.len() == 2);
            let (a, b) = match pair.map(|p| (p[0].as_u64(), p[1].as_u64())) {
                Some((Some(a), Some(b))) if a <= b && (b as usize) < vertex_count => (a, b),
                _ => bail!("vertex group {name}: bad range {r}"),
            };
            v.extend(a as u32..=b as u32);
        }
        out.insert(name.clone(), v);
    }
    Ok(out)
}

/// The mean of the positions of `vertices`.
pub fn centroid(vertices: &[u32], positions: &[Vec3]) -> Option<Vec3> {
    if vertices.is_empty() {
        return None;
    }
    let sum: Vec3 = vertices.iter().map(|&i| positions[i as usize]).sum();
    Some(sum / vertices.len() as f32)
}

/// One bone: where its head and tail are on this mesh.
#[derive(Debug, Clone, PartialEq)]
pub struct Bone {
    pub name: String,
    /// Index of the parent bone.
    pub parent: Option<usize>,
    pub head: Vec3,
    pub tail: Vec3,
}

/// The rig: bones and, per vertex, `(bone, weight)` pairs.
#[derive(Debug, Clone, PartialEq)]
pub struct Rig {
    pub bones: Vec<Bone>,
    pub weights: Vec<Vec<(usize, f32)>>,
}

impl Rig {
    /// The bone named `name`.
    pub fn bone(&self, name: &str) -> Result<usize> {
        self.bones
            .iter()
            .position(|b| b.name == name)
            .with_context(|| format!("the rig has no bone {name}"))
    }

    /// True when `bone` is `ancestor` or lies below it.
    pub fn descends_from(&self, bone: usize, ancestor: usize) -> bool {
        let mut b = Some(bone);
        let mut steps = 0;
        while let Some(i) = b {
            if i == ancestor {
                return true;
            }
            b = self.bones[i].parent;
            steps += 1;
            if steps > self.bones.len() {
                return false; // a cycle: the loader refuses those, this is only a guard
            }
        }
        false
    }
}

/// Where a bone end is: `CUBE` (centroid of a joint cube), `VERTEX` (one vertex) or `MEAN`
/// (mean of vertices); the `default_position` in the file is for another body shape and is not
/// used.
fn end_point(
    spec: &Value,
    what: &str,
    groups: &BTreeMap<String, Vec<u32>>,
    positions: &[Vec3],
) -> Result<Vec3> {
    let vertex = |v: &Value| -> Result<Vec3> {
        v.as_u64()
            .filter(|&i| (i as usize) < positions.len())
            .map(|i| positions[i as usize])
            .with_context(|| format!("{what}: bad vertex index {v}"))
    };
    match spec.get("strategy").and_then(Value::as_str) {
        Some("CUBE") => {
            let cube = spec
                .get("cube_name")
                .and_then(Value::as_str)
                .with_context(|| format!("{what}: CUBE without cube_name"))?;
            let vs = groups
                .get(cube)
                .with_context(|| format!("{what}: no vertex group {cube}"))?;
            centroid(vs, positions).with_context(|| format!("{what}: group {cube} is empty"))
        }
        Some("VERTEX") => vertex(spec.get("vertex_index").unwrap_or(&Value::Null)),
        Some("MEAN") => {
            let list = spec
                .get("vertex_indices")
                .and_then(Value::as_array)
                .filter(|l| !l.is_empty())
                .with_context(|| format!("{what}: MEAN without vertex_indices"))?;
            let mut sum = Vec3::ZERO;
            for v in list {
                sum += vertex(v)?;
            }
            Ok(sum / list.len() as f32)
        }
        other => bail!("{what}: unknown strategy {other:?}"),
    }
}

/// Reads the rig and its weights, placing bone ends on `positions`.
pub fn load(
    rig_json: &Value,
    weights_json: &Value,
    groups: &BTreeMap<String, Vec<u32>>,
    positions: &[Vec3],
) -> Result<Rig> {
    let obj = rig_json
        .as_object()
        .context("rig.default.json: not an object")?;
    let names: Vec<&String> = obj.keys().collect();
    let mut bones = Vec::with_capacity(names.len());
    for (name, b) in obj {
        let parent = match b.get("parent").and_then(Value::as_str) {
            None | Some("") => None,
            Some(p) => Some(
                names
                    .iter()
                    .position(|n| n.as_str() == p)
                    .with_context(|| format!("bone {name}: unknown parent {p}"))?,
            ),
        };
        let head = end_point(
            b.get("head").unwrap_or(&Value::Null),
            &format!("bone {name} head"),
            groups,
            positions,
        )?;
        let tail = end_point(
            b.get("tail").unwrap_or(&Value::Null),
            &format!("bone {name} tail"),
            groups,
            positions,
        )?;
        bones.push(Bone {
            name: name.clone(),
            parent,
            head,
            tail,
        });
    }
    // Refuse cycles in the parent links.
    for i in 0..bones.len() {
        let mut b = bones[i].parent;
        for _ in 0..=bones.len() {
            match b {
                Some(p) if p == i => bail!("bone {}: its parents form a cycle", bones[i].name),
                Some(p) => b = bones[p].parent,
                None => break,
            }
        }
    }
    let wobj = weights_json
        .get("weights")
        .and_then(Value::as_object)
        .context("weights.default.json: no `weights` object")?;
    let mut weights = vec![Vec::new(); positions.len()];
    for (bone, list) in wobj {
        let bi = names
            .iter()
            .position(|n| *n == bone)
            .with_context(|| format!("weights for unknown bone {bone}"))?;
        for pair in list
            .as_array()
            .with_context(|| format!("weights of {bone}: not a list"))?
        {
            let p = pair.as_array().filter(|p| p.len() == 2);
            let (v, w) = match p.map(|p| (p[0].as_u64(), p[1].as_f64())) {
                Some((Some(v), Some(w))) if (v as usize) < positions.len() && w.is_finite() => {
                    (v as usize, w as f32)
                }
                _ => bail!("weights of {bone}: bad entry {pair}"),
            };
            if w > 0.0 {
                weights[v].push((bi, w));
            }
        }
    }
    Ok(Rig { bones, weights })
}

//! Baking an animation onto an avatar as a glTF 2.0 binary (`convert IN... -o out.glb`).
//!
//! The file holds the avatar in its rest pose (meshes in world space, one skin over every model
//! joint, inverse bind matrices = inverse rest transforms) and one animation, one keyframe per
//! frame of the animation's frame grid:
//! * joint channels: for each joint whose local transform ever changes, `rotation` and
//!   `translation` (LINEAR). A joint's posed world transform is `palette_k · W_rest,k` (the
//!   palette of [`crate::avatar::AvatarRig`]), its local transform `W_parent⁻¹ · W_k`, so the
//!   body (BAPs), the head (FAPs 48–50), the eyes and the jaw are all joint motion;
//! * the face's vertex offsets (low-level FAPs through the zones of [`crate::face`]) cannot be
//!   expressed by the avatar's ARKit face units, so each distinct face frame becomes one sparse
//!   morph target of its mesh, and a `weights` channel (STEP) switches the frame's target on.
//!   The avatar's own morph targets are not written (nothing drives them).
//!
//! Written through a temporary file and a rename ([`crate::formats::write_atomically`]).

use std::collections::HashMap;
use std::path::Path;

use glam::{Mat4, Quat, Vec3};
use serde_json::{Value, json};

use super::glb::{AccessorOptions, GlbBuilder, GlbError};
use crate::anim::Animation;
use crate::character::Character;

/// Why a glTF export failed.
#[derive(Debug, thiserror::Error)]
pub enum GltfExportError {
    #[error("{file}: the animation has no frames")]
    Empty { file: String },
    #[error("{file}: {source}")]
    Glb {
        file: String,
        #[source]
        source: GlbError,
    },
    #[error(transparent)]
    Write(#[from] crate::formats::Error),
}

impl crate::blame::BadInput for GltfExportError {
    /// True when the input is at fault.
    fn is_bad_input(&self) -> bool {
        match self {
            GltfExportError::Empty { .. } => true,
            GltfExportError::Glb { .. } => false,
            GltfExportError::Write(e) => e.is_bad_input(),
        }
    }
}

/// One face frame of one mesh: vertex indices and their offsets.
type SparseOffsets = (Vec<u32>, Vec<[f32; 3]>);

/// Offsets smaller than this (model units) are not written.
const OFFSET_EPS: f32 = 1e-7;

/// The `.glb` bytes of `animation` played on `character`.
pub fn gltf_bytes(
    character: &Character,
    animation: &Animation,
    file: &str,
) -> Result<Vec<u8>, GltfExportError> {
    let frames = animation.frame_count();
    if frames == 0 {
        return Err(GltfExportError::Empty { file: file.into() });
    }
    let glb_err = |source| GltfExportError::Glb {
        file: file.into(),
        source,
    };
    let avatar = &character.avatar;
    let nj = avatar.joints.len();
    let rest_world: Vec<Mat4> = avatar
        .joints
        .iter()
        .map(|j| Mat4::from_rotation_translation(j.rest_rotation, j.rest_position))
        .collect();
    let local_of = |world: &[Mat4], k: usize| -> (Vec3, Quat) {
        let m = match avatar.joints[k].parent {
            Some(p) => world[p].inverse() * world[k],
            None => world[k],
        };
        let (_, r, t) = m.to_scale_rotation_translation();
        (t, r.normalize())
    };

    // Sample every frame.
    let mut posed = character.new_posed();
    let fps = animation_fps(animation);
    let mut times = Vec::with_capacity(frames as usize);
    let mut locals: Vec<Vec<(Vec3, Quat)>> = vec![Vec::with_capacity(frames as usize); nj];
    // Per mesh: distinct offset sets (sparse) and, per frame, which one is on.
    let nm = avatar.meshes.len();
    let mut face_sets: Vec<Vec<SparseOffsets>> = vec![Vec::new(); nm];
    let mut face_index: Vec<HashMap<Vec<u32>, usize>> = vec![HashMap::new(); nm];
    let mut face_on: Vec<Vec<Option<usize>>> = vec![Vec::with_capacity(frames as usize); nm];
    let mut world = vec![Mat4::IDENTITY; nj];
    for i in 0..frames {
        let frame = animation.frame(i);
        character.pose_into(&frame, &mut posed);
        times.push((i as f64 / fps) as f32);
        for k in 0..nj {
            world[k] = posed.pose.palette[k] * rest_world[k];
        }
        for (k, l) in locals.iter_mut().enumerate() {
            l.push(local_of(&world, k));
        }
        for m in 0..nm {
            let offs = posed
                .deform
                .offsets
                .get(m)
                .map_or(&[][..], |o| o.as_slice());
            let (ix, vals): (Vec<u32>, Vec<[f32; 3]>) = offs
                .iter()
                .enumerate()
                .filter(|(_, o)| o.abs().max_element() > OFFSET_EPS)
                .map(|(v, o)| (v as u32, o.to_array()))
                .unzip();
            if ix.is_empty() {
                face_on[m].push(None);
                continue;
            }
            // Key by the exact bits: identical frames share one target.
            let mut key = ix.clone();
            key.extend(vals.iter().flat_map(|v| v.map(f32::to_bits)));
            let next = face_sets[m].len();
            let t = *face_index[m].entry(key).or_insert(next);
            if t == next {
                face_sets[m].push((ix, vals));
            }
            face_on[m].push(Some(t));
        }
    }

    let mut b = GlbBuilder::new();
    let mut nodes: Vec<Value> = Vec::new();
    // Joint nodes: index = palette index.
    let rest_locals: Vec<(Vec3, Quat)> = (0..nj).map(|k| local_of(&rest_world, k)).collect();
    for (k, j) in avatar.joints.iter().enumerate() {
        let (t, r) = rest_locals[k];
        let children: Vec<usize> = (0..nj)
            .filter(|&c| avatar.joints[c].parent == Some(k))
            .collect();
        let mut n = json!({
            "name": j.name,
            "translation": t.to_array(),
            "rotation": r.to_array(),
        });
        if !children.is_empty() {
            n["children"] = json!(children);
        }
        nodes.push(n);
    }
    let uses_static = avatar.meshes.iter().any(|m| {
        m.joints
            .iter()
            .zip(&m.weights)
            .any(|(j, w)| (0..4).any(|c| w[c] > 0.0 && j[c] == avatar.static_joint()))
    });
    let mut skin_joints: Vec<usize> = (0..nj).collect();
    let mut ibms: Vec<[f32; 16]> = rest_world
        .iter()
        .map(|m| m.inverse().to_cols_array())
        .collect();
    if uses_static {
        nodes.push(json!({"name": "fbaview_static"}));
        skin_joints.push(nj);
        ibms.push(Mat4::IDENTITY.to_cols_array());
    }
    let ibm_acc = b
        .push_accessor(&ibms, AccessorOptions::plain())
        .map_err(glb_err)?;

    // Materials and meshes.
    let mut materials: Vec<Value> = Vec::new();
    let mut material_of: HashMap<[u32; 5], usize> = HashMap::new();
    let mut meshes_json = Vec::new();
    let mut mesh_nodes = Vec::new();
    let mut target_counts = vec![0usize; nm];
    for (mi, m) in avatar.meshes.iter().enumerate() {
        let pos: Vec<[f32; 3]> = m.positions.iter().map(|p| p.to_array()).collect();
        let nor: Vec<[f32; 3]> = m.normals.iter().map(|p| p.to_array()).collect();
        let joints: Vec<[u16; 4]> = m.joints.clone();
        let weights: Vec<[f32; 4]> = m.weights.clone();
        let a_pos = b
            .push_accessor(&pos, AccessorOptions::vertices(true))
            .map_err(glb_err)?;
        let a_nor = b
            .push_accessor(&nor, AccessorOptions::vertices(false))
            .map_err(glb_err)?;
        let a_j = b
            .push_accessor(&joints, AccessorOptions::vertices(false))
            .map_err(glb_err)?;
        let a_w = b
            .push_accessor(&weights, AccessorOptions::vertices(false))
            .map_err(glb_err)?;
        // Vertex colours only where the avatar has some (white everywhere is no colour).
        let a_c = if m.colors.iter().any(|c| *c != [1.0; 4]) {
            Some(
                b.push_accessor(&m.colors, AccessorOptions::vertices(false))
                    .map_err(glb_err)?,
            )
        } else {
            None
        };
        let mut targets = Vec::new();
        for (ix, vals) in &face_sets[mi] {
            let a = b
                .push_sparse_accessor(m.positions.len(), ix, vals, AccessorOptions::vertices(true))
                .map_err(glb_err)?;
            targets.push(json!({"POSITION": a}));
        }
        target_counts[mi] = targets.len();
        let mut prims = Vec::new();
        for p in &m.primitives {
            if p.indices.is_empty() {
                continue;
            }
            let a_i = b
                .push_accessor(&p.indices, AccessorOptions::indices())
                .map_err(glb_err)?;
            let key = [
                p.base_color[0].to_bits(),
                p.base_color[1].to_bits(),
                p.base_color[2].to_bits(),
                p.base_color[3].to_bits(),
                p.roughness.to_bits(),
            ];
            let mat = *material_of.entry(key).or_insert_with(|| {
                materials.push(json!({
                    "pbrMetallicRoughness": {
                        "baseColorFactor": p.base_color,
                        "metallicFactor": 0.0,
                        "roughnessFactor": p.roughness,
                    }
                }));
                materials.len() - 1
            });
            let mut prim = json!({
                "attributes": {"POSITION": a_pos, "NORMAL": a_nor, "JOINTS_0": a_j, "WEIGHTS_0": a_w},
                "indices": a_i,
                "material": mat,
            });
            if let Some(a) = a_c {
                prim["attributes"]["COLOR_0"] = json!(a);
            }
            if !targets.is_empty() {
                prim["targets"] = json!(targets);
            }
            prims.push(prim);
        }
        let mut mj = json!({"name": m.name, "primitives": prims});
        if !targets.is_empty() {
            mj["weights"] = json!(vec![0.0f32; targets.len()]);
        }
        meshes_json.push(mj);
        mesh_nodes.push(nodes.len());
        nodes.push(json!({"name": m.name, "mesh": meshes_json.len() - 1, "skin": 0}));
    }

    // The animation.
    // Sampler inputs need min/max (glTF §3.11 "Animations").
    let time_opts = AccessorOptions {
        target: None,
        bounds: true,
    };
    let a_time = b.push_accessor(&times, time_opts).map_err(glb_err)?;
    let mut samplers = Vec::new();
    let mut channels = Vec::new();
    for (k, l) in locals.iter().enumerate() {
        let (t0, r0) = rest_locals[k];
        let moves_t = l.iter().any(|(t, _)| (*t - t0).abs().max_element() > 1e-7);
        let moves_r = l.iter().any(|(_, r)| r.dot(r0).abs() < 1.0 - 1e-9);
        if moves_r {
            let rs: Vec<[f32; 4]> = continuous(l.iter().map(|(_, r)| *r)).collect();
            let a = b
                .push_accessor(&rs, AccessorOptions::plain())
                .map_err(glb_err)?;
            samplers.push(json!({"input": a_time, "output": a, "interpolation": "LINEAR"}));
            channels.push(
                json!({"sampler": samplers.len() - 1, "target": {"node": k, "path": "rotation"}}),
            );
        }
        if moves_t {
            let ts: Vec<[f32; 3]> = l.iter().map(|(t, _)| t.to_array()).collect();
            let a = b
                .push_accessor(&ts, AccessorOptions::plain())
                .map_err(glb_err)?;
            samplers.push(json!({"input": a_time, "output": a, "interpolation": "LINEAR"}));
            channels.push(json!({"sampler": samplers.len() - 1, "target": {"node": k, "path": "translation"}}));
        }
    }
    for m in 0..nm {
        let n = target_counts[m];
        if n == 0 {
            continue;
        }
        let mut w = Vec::with_capacity(frames as usize * n);
        for on in &face_on[m] {
            w.extend((0..n).map(|t| if *on == Some(t) { 1.0f32 } else { 0.0 }));
        }
        let a = b
            .push_accessor(&w, AccessorOptions::plain())
            .map_err(glb_err)?;
        samplers.push(json!({"input": a_time, "output": a, "interpolation": "STEP"}));
        channels.push(json!({"sampler": samplers.len() - 1, "target": {"node": mesh_nodes[m], "path": "weights"}}));
    }

    let roots: Vec<usize> = (0..nj)
        .filter(|&k| avatar.joints[k].parent.is_none())
        .chain(uses_static.then_some(nj))
        .chain(mesh_nodes.iter().copied())
        .collect();
    let mut doc = json!({
        "asset": {
            "version": "2.0",
            "generator": concat!("fbaview ", env!("CARGO_PKG_VERSION")),
        },
        "scene": 0,
        "scenes": [{"nodes": roots}],
        "nodes": nodes,
        "meshes": meshes_json,
        "materials": materials,
        "skins": [{"joints": skin_joints, "inverseBindMatrices": ibm_acc}],
    });
    if !channels.is_empty() {
        doc["animations"] = json!([{
            "name": if animation.name.is_empty() { "animation" } else { animation.name.as_str() },
            "samplers": samplers,
            "channels": channels,
        }]);
    }
    b.finish(doc).map_err(glb_err)
}

/// Writes the `.glb` of `animation` on `character` to `path` (temporary file + rename).
pub fn write_gltf_file(
    character: &Character,
    animation: &Animation,
    path: &Path,
) -> Result<(), GltfExportError> {
    let bytes = gltf_bytes(character, animation, &path.display().to_string())?;
    crate::formats::write_atomically(path, |w| w.write_all(&bytes))?;
    Ok(())
}

/// Frames per second of the animation's frame grid ([`Animation::frame`]).
fn animation_fps(a: &Animation) -> f64 {
    let fps = a.fps();
    if fps.is_finite() && fps > 0.0 {
        fps
    } else {
        25.0
    }
}

/// Quaternions with consecutive signs chosen for the short way round (LINEAR slerps between
/// keyframes).
fn continuous(qs: impl Iterator<Item = Quat>) -> impl Iterator<Item = [f32; 4]> {
    let mut prev: Option<Quat> = None;
    qs.map(move |q| {
        let q = match prev {
            Some(p) if p.dot(q) < 0.0 => -q,
            _ => q,
        };
        prev = Some(q);
        q.to_array()
    })
}

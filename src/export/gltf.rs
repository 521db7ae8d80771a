//! Baking an animation onto an avatar as a glTF 2.0 binary (`convert IN... -o out.glb`).
//!
//! The file holds the avatar in its rest pose (meshes in world space, one skin over every model
//! joint, inverse bind matrices = inverse rest transforms) and one animation, one keyframe per
//! frame of the animation's frame grid:
//! * joint channels: for each joint whose local transform ever changes, `rotation` and
//!   `translation` (LINEAR). A joint's posed world transform is `palette_k · W_rest,k` (the
//!   palette of [`crate::avatar::AvatarRig`]), its local transform `W_parent⁻¹ · W_k`, so the
//!   body (BAPs), the head (FAPs 48–50), the eyes and the jaw are all joint motion;
//! * the face, by [`FaceExport`] (`docs/AVATAR.md`, "The face in glTF exports"):
//!   * [`FaceExport::Targets`] (the default): the model's named face targets (the default
//!     avatar's 52 ARKit face units) are written as its meshes' morph targets, named in
//!     `mesh.extras.targetNames`, and a `weights` channel (LINEAR, like the joints) carries each
//!     frame's weights from the blendshape fit ([`crate::face::BlendshapeFit`]). The jaw moves
//!     by its targets (`jawOpen`, ...), the eyes and head by their joints. Any tool that plays
//!     ARKit-named targets plays the face;
//!   * [`FaceExport::Frames`]: the feature-point face exactly as the viewer shows it: each
//!     distinct face frame becomes one sparse morph target of its mesh (named `frame_N`), and a
//!     `weights` channel (STEP) switches the frame's target on. Files grow with the number of
//!     distinct frames and no other avatar can take the motion;
//! * the animation is named [`GltfOptions::name`] (the CLI gives the input file's stem).
//!
//! Written through a temporary file and a rename ([`crate::formats::write_atomically`]).

use std::collections::HashMap;
use std::path::Path;

use glam::{Mat4, Quat, Vec3};
use serde_json::{Value, json};

use super::glb::{AccessorOptions, GlbBuilder, GlbError};
use crate::anim::Animation;
use crate::avatar::{Avatar, AvatarMesh, Primitive};
use crate::character::{Character, FaceMode};
use crate::face::FaceError;

/// How the face is written (`convert --face-export`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, clap::ValueEnum)]
pub enum FaceExport {
    /// The model's named face targets (ARKit names on the default avatar), weights per frame
    /// from the blendshape fit, LINEAR.
    #[default]
    Targets,
    /// One morph target per distinct face frame (the feature-point face), STEP.
    Frames,
}

/// What the export writes besides the character and the animation.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct GltfOptions {
    /// The animation's name (empty: `animation`).
    pub name: String,
    /// How the face is written.
    pub face: FaceExport,
}

/// Why a glTF export failed.
#[derive(Debug, thiserror::Error)]
pub enum GltfExportError {
    #[error("{file}: the animation has no frames")]
    Empty { file: String },
    #[error(
        "{file}: the face cannot be written as named targets: {source} (--face-export frames writes it frame by frame)"
    )]
    NoFaceTargets {
        file: String,
        #[source]
        source: FaceError,
    },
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
            GltfExportError::Empty { .. } | GltfExportError::NoFaceTargets { .. } => true,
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
    options: &GltfOptions,
) -> Result<Vec<u8>, GltfExportError> {
    let frames = animation.frame_count();
    if frames == 0 {
        return Err(GltfExportError::Empty { file: file.into() });
    }
    let blended;
    let character = match options.face {
        FaceExport::Frames => character,
        FaceExport::Targets => {
            match character.clone().with_face_mode(FaceMode::Blendshapes) {
                Ok(c) => {
                    blended = c;
                    &blended
                }
                // A body alone, or a model whose face does not move: nothing is lost.
                Err(_) if animation.face.is_none() || character.face.is_err() => character,
                Err(source) => {
                    return Err(GltfExportError::NoFaceTargets {
                        file: file.into(),
                        source,
                    });
                }
            }
        }
    };
    write_glb(character, animation, frames, options).map_err(|source| GltfExportError::Glb {
        file: file.into(),
        source,
    })
}

/// The `.glb` of an animation with `frames` frames: the joint nodes and skin, the meshes, the
/// animation and the document that ties them.
fn write_glb(
    character: &Character,
    animation: &Animation,
    frames: u64,
    options: &GltfOptions,
) -> Result<Vec<u8>, GlbError> {
    let avatar = &character.avatar;
    let nj = avatar.joints.len();
    let rest_world: Vec<Mat4> = avatar
        .joints
        .iter()
        .map(|j| Mat4::from_rotation_translation(j.rest_rotation, j.rest_position))
        .collect();
    let samples = sample_frames(character, animation, frames, &rest_world);

    let mut b = GlbBuilder::new();
    let rest_locals: Vec<(Vec3, Quat)> =
        (0..nj).map(|k| local_of(avatar, &rest_world, k)).collect();
    let mut nodes = joint_nodes(avatar, &rest_locals);
    let skin = write_skin(&mut b, avatar, &rest_world, &mut nodes)?;
    let meshes = write_meshes(&mut b, character, &samples, &mut nodes)?;
    let anim = write_animation(&mut b, &samples, &rest_locals, &meshes)?;

    let roots: Vec<usize> = (0..nj)
        .filter(|&k| avatar.joints[k].parent.is_none())
        .chain(skin.uses_static.then_some(nj))
        .chain(meshes.nodes.iter().copied())
        .collect();
    let mut doc = json!({
        "asset": {
            "version": "2.0",
            "generator": concat!("fbaview ", env!("CARGO_PKG_VERSION")),
        },
        "scene": 0,
        "scenes": [{"nodes": roots}],
        "nodes": nodes,
        "meshes": meshes.meshes,
        "materials": meshes.materials,
        "skins": [{"joints": skin.joints, "inverseBindMatrices": skin.ibm_accessor}],
    });
    if !anim.channels.is_empty() {
        doc["animations"] = json!([{
            "name": if options.name.is_empty() { "animation" } else { options.name.as_str() },
            "samplers": anim.samplers,
            "channels": anim.channels,
        }]);
    }
    b.finish(doc)
}

/// Joint `k`'s local transform (translation, rotation) when the joints' world transforms are
/// `world`.
fn local_of(avatar: &Avatar, world: &[Mat4], k: usize) -> (Vec3, Quat) {
    let m = match avatar.joints[k].parent {
        Some(p) => world[p].inverse() * world[k],
        None => world[k],
    };
    let (_, r, t) = m.to_scale_rotation_translation();
    (t, r.normalize())
}

/// Every frame of the animation, sampled on the frame grid.
struct Samples {
    /// Each frame's time, in seconds.
    times: Vec<f32>,
    /// Per joint, its local transform at each frame.
    locals: Vec<Vec<(Vec3, Quat)>>,
    /// The face frames of each mesh (not under [`FaceMode::Blendshapes`]).
    faces: FaceFrames,
    /// Under [`FaceMode::Blendshapes`], each frame's weights of the named face targets.
    weights: Vec<Vec<f32>>,
}

/// Per mesh: distinct offset sets (sparse) and, per frame, which one is on.
struct FaceFrames {
    /// Per mesh, its distinct offset sets.
    sets: Vec<Vec<SparseOffsets>>,
    /// Per mesh, each set's index by its exact bits.
    index: Vec<HashMap<Vec<u32>, usize>>,
    /// Per mesh and frame, the set that is on.
    on: Vec<Vec<Option<usize>>>,
}

impl FaceFrames {
    /// No face frames yet for `meshes` meshes, room for `frames` frames.
    fn new(meshes: usize, frames: usize) -> FaceFrames {
        FaceFrames {
            sets: vec![Vec::new(); meshes],
            index: vec![HashMap::new(); meshes],
            on: vec![Vec::with_capacity(frames); meshes],
        }
    }

    /// Adds one frame's vertex offsets of mesh `m`: none on, or the set equal to them.
    fn push(&mut self, m: usize, offs: &[Vec3]) {
        let (ix, vals): (Vec<u32>, Vec<[f32; 3]>) = offs
            .iter()
            .enumerate()
            .filter(|(_, o)| o.abs().max_element() > OFFSET_EPS)
            .map(|(v, o)| (v as u32, o.to_array()))
            .unzip();
        if ix.is_empty() {
            self.on[m].push(None);
            return;
        }
        // Key by the exact bits: identical frames share one target.
        let mut key = ix.clone();
        key.extend(vals.iter().flat_map(|v| v.map(f32::to_bits)));
        let next = self.sets[m].len();
        let t = *self.index[m].entry(key).or_insert(next);
        if t == next {
            self.sets[m].push((ix, vals));
        }
        self.on[m].push(Some(t));
    }
}

/// Sample every frame.
fn sample_frames(
    character: &Character,
    animation: &Animation,
    frames: u64,
    rest_world: &[Mat4],
) -> Samples {
    let avatar = &character.avatar;
    let nj = avatar.joints.len();
    let mut posed = character.new_posed();
    let fps = animation_fps(animation);
    let mut times = Vec::with_capacity(frames as usize);
    let mut locals: Vec<Vec<(Vec3, Quat)>> = vec![Vec::with_capacity(frames as usize); nj];
    let nm = avatar.meshes.len();
    let mut faces = FaceFrames::new(nm, frames as usize);
    let mut weights = Vec::new();
    let blended = character.face_mode() == FaceMode::Blendshapes;
    let mut world = vec![Mat4::IDENTITY; nj];
    for i in 0..frames {
        let frame = animation.frame(i);
        character.pose_into(&frame, &mut posed);
        times.push((i as f64 / fps) as f32);
        for k in 0..nj {
            world[k] = posed.pose.palette[k] * rest_world[k];
        }
        for (k, l) in locals.iter_mut().enumerate() {
            l.push(local_of(avatar, &world, k));
        }
        if blended {
            weights.push(posed.face_weights.clone());
            continue;
        }
        for m in 0..nm {
            let offs = posed
                .deform
                .offsets
                .get(m)
                .map_or(&[][..], |o| o.as_slice());
            faces.push(m, offs);
        }
    }
    Samples {
        times,
        locals,
        faces,
        weights,
    }
}

/// Joint nodes: index = palette index.
fn joint_nodes(avatar: &Avatar, rest_locals: &[(Vec3, Quat)]) -> Vec<Value> {
    let nj = avatar.joints.len();
    let mut nodes: Vec<Value> = Vec::new();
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
    nodes
}

/// The skin over every joint (and the static node, when a vertex uses it).
struct Skin {
    /// Whether a vertex uses the static joint, which becomes a node of its own.
    uses_static: bool,
    /// The skin's joint nodes.
    joints: Vec<usize>,
    /// The accessor of its inverse bind matrices.
    ibm_accessor: usize,
}

/// The skin: every joint, plus a `fbaview_static` node (pushed onto `nodes`) when some vertex
/// follows the static joint, and the inverse bind matrices.
fn write_skin(
    b: &mut GlbBuilder,
    avatar: &Avatar,
    rest_world: &[Mat4],
    nodes: &mut Vec<Value>,
) -> Result<Skin, GlbError> {
    let nj = avatar.joints.len();
    let uses_static = avatar.meshes.iter().any(|m| {
        m.joints
            .iter()
            .zip(&m.weights)
            .any(|(j, w)| (0..4).any(|c| w[c] > 0.0 && j[c] == avatar.static_joint()))
    });
    let mut joints: Vec<usize> = (0..nj).collect();
    let mut ibms: Vec<[f32; 16]> = rest_world
        .iter()
        .map(|m| m.inverse().to_cols_array())
        .collect();
    if uses_static {
        nodes.push(json!({"name": "fbaview_static"}));
        joints.push(nj);
        ibms.push(Mat4::IDENTITY.to_cols_array());
    }
    let ibm_accessor = b.push_accessor(&ibms, AccessorOptions::plain())?;
    Ok(Skin {
        uses_static,
        joints,
        ibm_accessor,
    })
}

/// The materials and meshes written, and the node of each mesh.
struct Meshes {
    materials: Vec<Value>,
    meshes: Vec<Value>,
    /// Per mesh, its node.
    nodes: Vec<usize>,
    /// Per mesh, its morph targets: under [`FaceMode::Blendshapes`] the named face target
    /// (index into [`crate::avatar::FaceTargets::targets`]) each stands for, else `None` for
    /// each face frame.
    targets: Vec<Vec<Option<usize>>>,
}

/// Materials and meshes: each mesh with its face morph targets (its named face targets, or
/// its face frames), and its node (pushed onto `nodes`).
fn write_meshes(
    b: &mut GlbBuilder,
    character: &Character,
    samples: &Samples,
    nodes: &mut Vec<Value>,
) -> Result<Meshes, GlbError> {
    let avatar = &character.avatar;
    let mut out = Meshes {
        materials: Vec::new(),
        meshes: Vec::new(),
        nodes: Vec::new(),
        targets: vec![Vec::new(); avatar.meshes.len()],
    };
    let mut material_of: HashMap<[u32; 5], usize> = HashMap::new();
    for (mi, m) in avatar.meshes.iter().enumerate() {
        let attributes = write_vertices(b, m)?;
        let mut targets = Vec::new();
        let mut names = Vec::new();
        let sparse: Vec<(Option<usize>, String, SparseOffsets)> = match character.face_blend() {
            Some(blend) => named_targets(m, mi, &blend.targets),
            None => samples.faces.sets[mi]
                .iter()
                .enumerate()
                .map(|(k, set)| (None, format!("frame_{k}"), set.clone()))
                .collect(),
        };
        for (unit, name, (ix, vals)) in sparse {
            let a = b.push_sparse_accessor(
                m.positions.len(),
                &ix,
                &vals,
                AccessorOptions::vertices(true),
            )?;
            targets.push(json!({"POSITION": a}));
            names.push(name);
            out.targets[mi].push(unit);
        }
        let mut prims = Vec::new();
        for p in &m.primitives {
            if p.indices.is_empty() {
                continue;
            }
            let a_i = b.push_accessor(&p.indices, AccessorOptions::indices())?;
            let mat = material(&mut out.materials, &mut material_of, p);
            let mut prim = json!({
                "attributes": attributes,
                "indices": a_i,
                "material": mat,
            });
            if !targets.is_empty() {
                prim["targets"] = json!(targets);
            }
            prims.push(prim);
        }
        let mut mj = json!({"name": m.name, "primitives": prims});
        if !targets.is_empty() {
            mj["weights"] = json!(vec![0.0f32; targets.len()]);
            mj["extras"] = json!({"targetNames": names});
        }
        out.meshes.push(mj);
        out.nodes.push(nodes.len());
        nodes.push(json!({"name": m.name, "mesh": out.meshes.len() - 1, "skin": 0}));
    }
    Ok(out)
}

/// Mesh `mi`'s morph targets that are named face targets: the face target each stands for,
/// its name and its deltas (sparse, vertices increasing; a target that moves nothing keeps one
/// zero entry, as a sparse accessor needs one).
fn named_targets(
    m: &AvatarMesh,
    mi: usize,
    face: &crate::avatar::FaceTargets,
) -> Vec<(Option<usize>, String, SparseOffsets)> {
    let mut out = Vec::new();
    for (k, mt) in m.morph_targets.iter().enumerate() {
        let Some(t) = face.targets.iter().position(|t| t.slots.contains(&(mi, k))) else {
            continue;
        };
        let mut d: Vec<(u32, [f32; 3])> = mt
            .deltas
            .iter()
            .filter(|(i, _)| (*i as usize) < m.positions.len())
            .map(|(i, v)| (*i, v.to_array()))
            .collect();
        d.sort_by_key(|e| e.0);
        d.dedup_by_key(|e| e.0);
        if d.is_empty() {
            d.push((0, [0.0; 3]));
        }
        let (ix, vals) = d.into_iter().unzip();
        out.push((Some(t), mt.name.clone(), (ix, vals)));
    }
    out
}

/// Writes a mesh's vertex accessors; returns its primitives' `attributes`.
fn write_vertices(b: &mut GlbBuilder, m: &AvatarMesh) -> Result<Value, GlbError> {
    let pos: Vec<[f32; 3]> = m.positions.iter().map(|p| p.to_array()).collect();
    let nor: Vec<[f32; 3]> = m.normals.iter().map(|p| p.to_array()).collect();
    let joints: Vec<[u16; 4]> = m.joints.clone();
    let weights: Vec<[f32; 4]> = m.weights.clone();
    let a_pos = b.push_accessor(&pos, AccessorOptions::vertices(true))?;
    let a_nor = b.push_accessor(&nor, AccessorOptions::vertices(false))?;
    let a_j = b.push_accessor(&joints, AccessorOptions::vertices(false))?;
    let a_w = b.push_accessor(&weights, AccessorOptions::vertices(false))?;
    let mut attributes =
        json!({"POSITION": a_pos, "NORMAL": a_nor, "JOINTS_0": a_j, "WEIGHTS_0": a_w});
    // Vertex colours only where the avatar has some (white everywhere is no colour).
    if m.colors.iter().any(|c| *c != [1.0; 4]) {
        let a_c = b.push_accessor(&m.colors, AccessorOptions::vertices(false))?;
        attributes["COLOR_0"] = json!(a_c);
    }
    Ok(attributes)
}

/// The material of a primitive: one per distinct base colour and roughness, added to
/// `materials` the first time.
fn material(
    materials: &mut Vec<Value>,
    material_of: &mut HashMap<[u32; 5], usize>,
    p: &Primitive,
) -> usize {
    let key = [
        p.base_color[0].to_bits(),
        p.base_color[1].to_bits(),
        p.base_color[2].to_bits(),
        p.base_color[3].to_bits(),
        p.roughness.to_bits(),
    ];
    *material_of.entry(key).or_insert_with(|| {
        materials.push(json!({
            "pbrMetallicRoughness": {
                "baseColorFactor": p.base_color,
                "metallicFactor": 0.0,
                "roughnessFactor": p.roughness,
            }
        }));
        materials.len() - 1
    })
}

/// The animation's samplers and channels, all over one time accessor.
struct Channels {
    /// The time accessor every sampler reads.
    input: usize,
    samplers: Vec<Value>,
    channels: Vec<Value>,
}

impl Channels {
    /// Adds a sampler over `output` and the channel that drives `path` of `node` with it.
    fn push(&mut self, output: usize, interpolation: &str, node: usize, path: &str) {
        self.samplers
            .push(json!({"input": self.input, "output": output, "interpolation": interpolation}));
        self.channels.push(
            json!({"sampler": self.samplers.len() - 1, "target": {"node": node, "path": path}}),
        );
    }
}

/// The animation: a rotation and a translation channel for each joint that moves, and a
/// weights channel for each mesh with face frames.
fn write_animation(
    b: &mut GlbBuilder,
    samples: &Samples,
    rest_locals: &[(Vec3, Quat)],
    meshes: &Meshes,
) -> Result<Channels, GlbError> {
    // Sampler inputs need min/max (glTF §3.11 "Animations").
    let time_opts = AccessorOptions {
        target: None,
        bounds: true,
    };
    let mut out = Channels {
        input: b.push_accessor(&samples.times, time_opts)?,
        samplers: Vec::new(),
        channels: Vec::new(),
    };
    for (k, l) in samples.locals.iter().enumerate() {
        let (t0, r0) = rest_locals[k];
        let moves_t = l.iter().any(|(t, _)| (*t - t0).abs().max_element() > 1e-7);
        let moves_r = l.iter().any(|(_, r)| r.dot(r0).abs() < 1.0 - 1e-9);
        if moves_r {
            let rs: Vec<[f32; 4]> = continuous(l.iter().map(|(_, r)| *r)).collect();
            let a = b.push_accessor(&rs, AccessorOptions::plain())?;
            out.push(a, "LINEAR", k, "rotation");
        }
        if moves_t {
            let ts: Vec<[f32; 3]> = l.iter().map(|(t, _)| t.to_array()).collect();
            let a = b.push_accessor(&ts, AccessorOptions::plain())?;
            out.push(a, "LINEAR", k, "translation");
        }
    }
    for (m, units) in meshes.targets.iter().enumerate() {
        let n = units.len();
        if n == 0 {
            continue;
        }
        let mut w = Vec::with_capacity(samples.times.len() * n);
        let interpolation = if samples.weights.is_empty() {
            for on in &samples.faces.on[m] {
                w.extend((0..n).map(|t| if *on == Some(t) { 1.0f32 } else { 0.0 }));
            }
            "STEP"
        } else {
            for frame in &samples.weights {
                w.extend(
                    units
                        .iter()
                        .map(|u| u.and_then(|t| frame.get(t).copied()).unwrap_or(0.0)),
                );
            }
            "LINEAR"
        };
        if w.iter().all(|&x| x == 0.0) {
            continue;
        }
        let a = b.push_accessor(&w, AccessorOptions::plain())?;
        out.push(a, interpolation, meshes.nodes[m], "weights");
    }
    Ok(out)
}

/// Writes the `.glb` of `animation` on `character` to `path` (temporary file + rename).
pub fn write_gltf_file(
    character: &Character,
    animation: &Animation,
    path: &Path,
    options: &GltfOptions,
) -> Result<(), GltfExportError> {
    let bytes = gltf_bytes(character, animation, &path.display().to_string(), options)?;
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

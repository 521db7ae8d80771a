//! glTF 2.0 to [`Avatar`]: node world transforms, the joint palette, meshes skinned once into
//! their rest pose, morph targets, and the `extras.mpeg4` face binding (`docs/AVATAR.md`).
//!
//! Every mesh ends up in world space in the rest pose; a vertex is then posed by
//! `S_k · v` with the palette matrices of [`super::AvatarRig`]. Skinned meshes use the glTF rule
//! (the mesh node's own transform is ignored, `v_rest = Σ w_i · W(joint_i) · IBM_i · v`);
//! rigid meshes are placed by their node's world transform and follow the nearest joint above
//! them (or never move). Only `JOINTS_0`/`WEIGHTS_0` are read: four influences per vertex.

use std::collections::{BTreeMap, HashMap};
use std::path::Path;

use glam::{Mat3, Mat4, Vec3};
use gltf::mesh::Mode;

use super::names::{BindKind, RigNaming};
use super::{
    Avatar, AvatarError, AvatarMesh, FaceBinding, FpVertex, ModelJoint, MorphTarget, Primitive,
};

/// Four palette indices and weights.
type Influences = ([u16; 4], [f32; 4]);

/// Where a `.gltf`'s external buffer files (`"uri": "model.bin"`) are found.
#[derive(Clone, Copy)]
pub(super) enum External<'a> {
    /// Nowhere: only the GLB BIN chunk and `data:` URIs.
    None,
    /// In this directory (the model's own).
    Dir(&'a Path),
    /// Among files handed over with the model (a page's file input or drop), by file name.
    Files(&'a [(String, Vec<u8>)]),
}

/// Reads a `.glb` or `.gltf`; `external` resolves external buffer files.
pub(super) fn read(
    bytes: &[u8],
    source: &str,
    external: External<'_>,
) -> Result<Avatar, AvatarError> {
    precheck(bytes).map_err(|detail| AvatarError::Gltf {
        file: source.to_string(),
        detail,
    })?;
    let gltf = gltf::Gltf::from_slice(bytes).map_err(|e| AvatarError::Gltf {
        file: source.to_string(),
        detail: e.to_string(),
    })?;
    let buffers = load_buffers(&gltf, source, external)?;
    let doc = &gltf.document;
    let tree = node_tree(doc).map_err(|detail| invalid(source, detail))?;
    let palette = joint_palette(doc, &tree);
    let scene = Scene {
        source,
        doc,
        buffers: &buffers,
        static_joint: palette.joints.len() as u16,
        tree,
        palette_of: palette.of,
    };
    let SceneMeshes {
        meshes,
        face_json,
        eyes_mesh,
    } = read_meshes(&scene)?;
    if meshes.is_empty() {
        return Err(invalid(source, "no triangle mesh in the scene".into()));
    }

    let face = match face_json {
        Some((mi, v)) => Some(
            face_binding(mi, &v, eyes_mesh, &meshes).map_err(|detail| invalid(source, detail))?,
        ),
        None => None,
    };
    let mut avatar = Avatar {
        source: source.to_string(),
        joints: palette.joints,
        meshes,
        face,
        units_per_metre: 1.0,
        naming: palette.naming,
    };
    avatar.units_per_metre = units_per_metre(&avatar);
    Ok(avatar)
}

/// An [`AvatarError::Invalid`] about `source`.
fn invalid(source: &str, detail: String) -> AvatarError {
    AvatarError::Invalid {
        file: source.to_string(),
        detail,
    }
}

/// The node tree: parents and world transforms, in depth-first order of the scene.
struct NodeTree {
    /// Each node's parent.
    parent: Vec<Option<usize>>,
    /// Each node's world transform.
    world: Vec<Mat4>,
    /// The nodes of the scene, depth first.
    order: Vec<usize>,
}

/// Node tree: parents and world transforms, in depth-first order of the scene.
fn node_tree(doc: &gltf::Document) -> Result<NodeTree, String> {
    let n_nodes = doc.nodes().len();
    let mut parent: Vec<Option<usize>> = vec![None; n_nodes];
    for node in doc.nodes() {
        for c in node.children() {
            parent[c.index()] = Some(node.index());
        }
    }
    let roots: Vec<gltf::Node<'_>> = match doc.default_scene().or_else(|| doc.scenes().next()) {
        Some(s) => s.nodes().collect(),
        None => doc
            .nodes()
            .filter(|n| parent[n.index()].is_none())
            .collect(),
    };
    let mut world = vec![Mat4::IDENTITY; n_nodes];
    let mut order = Vec::with_capacity(n_nodes);
    let mut seen = vec![false; n_nodes];
    let mut stack: Vec<(gltf::Node<'_>, Mat4)> = roots
        .into_iter()
        .rev()
        .map(|n| (n, Mat4::IDENTITY))
        .collect();
    while let Some((node, up)) = stack.pop() {
        let i = node.index();
        if std::mem::replace(&mut seen[i], true) {
            return Err(format!("node {i} appears twice in the scene tree"));
        }
        let w = up * Mat4::from_cols_array_2d(&node.transform().matrix());
        world[i] = w;
        order.push(i);
        let kids: Vec<_> = node.children().collect();
        for c in kids.into_iter().rev() {
            stack.push((c, w));
        }
    }
    Ok(NodeTree {
        parent,
        world,
        order,
    })
}

/// The palette index of node `i`'s nearest joint: itself or the closest joint above it.
fn nearest_joint(
    parent: &[Option<usize>],
    palette_of: &[Option<usize>],
    mut i: usize,
) -> Option<usize> {
    loop {
        if let Some(k) = palette_of[i] {
            return Some(k);
        }
        i = parent[i]?;
    }
}

/// Node `i`'s name, or `node{i}` for a node without one.
fn node_name(doc: &gltf::Document, i: usize) -> String {
    doc.nodes()
        .nth(i)
        .and_then(|n| n.name().map(str::to_string))
        .unwrap_or_else(|| format!("node{i}"))
}

/// The joint palette, its joints and the rig naming that binds them.
struct Palette {
    /// Each node's palette index, for the nodes that are joints.
    of: Vec<Option<usize>>,
    /// The joints in palette order.
    joints: Vec<ModelJoint>,
    /// The naming that bound the joints.
    naming: RigNaming,
}

/// The joint palette: every node some skin uses, in scene order (parents first).
fn joint_palette(doc: &gltf::Document, tree: &NodeTree) -> Palette {
    let n_nodes = tree.parent.len();
    let mut is_joint = vec![false; n_nodes];
    for skin in doc.skins() {
        for j in skin.joints() {
            is_joint[j.index()] = true;
        }
    }
    let palette_nodes: Vec<usize> = tree
        .order
        .iter()
        .copied()
        .filter(|&i| is_joint[i])
        .collect();
    let mut palette_of = vec![None; n_nodes];
    for (k, &i) in palette_nodes.iter().enumerate() {
        palette_of[i] = Some(k);
    }
    let names: Vec<String> = palette_nodes.iter().map(|&i| node_name(doc, i)).collect();
    let naming = RigNaming::detect(names.iter().map(String::as_str));
    let joints: Vec<ModelJoint> = palette_nodes
        .iter()
        .zip(&names)
        .map(|(&i, name)| {
            let (_, rot, pos) = tree.world[i].to_scale_rotation_translation();
            let (hanim, bind) = match RigNaming::HAnim.map(name) {
                Some(h) => (Some(h), BindKind::Direct),
                None => match naming.map(name) {
                    Some(h) => (Some(h), BindKind::Mapped(naming)),
                    None => (None, BindKind::Unbound),
                },
            };
            ModelJoint {
                name: name.clone(),
                parent: tree.parent[i].and_then(|p| nearest_joint(&tree.parent, &palette_of, p)),
                rest_position: pos,
                rest_rotation: rot.normalize(),
                hanim,
                bind,
            }
        })
        .collect();
    Palette {
        of: palette_of,
        joints,
        naming,
    }
}

/// What the mesh pass reads: the document, its buffers, the node tree and the joint palette.
struct Scene<'a> {
    /// The file name, for errors.
    source: &'a str,
    doc: &'a gltf::Document,
    buffers: &'a [Vec<u8>],
    tree: NodeTree,
    /// Each node's palette index, for the nodes that are joints.
    palette_of: Vec<Option<usize>>,
    /// The palette index of the identity transform (one past the last joint).
    static_joint: u16,
}

impl<'a> Scene<'a> {
    /// The buffer lookup the `gltf` readers take.
    fn get(&self) -> impl Clone + Fn(gltf::Buffer<'_>) -> Option<&'a [u8]> + 'a {
        let buffers = self.buffers;
        move |b| buffers.get(b.index()).map(|d| d.as_slice())
    }

    /// The palette index of node `i`'s nearest joint.
    fn nearest_joint(&self, i: usize) -> Option<usize> {
        nearest_joint(&self.tree.parent, &self.palette_of, i)
    }

    /// An [`AvatarError::Invalid`] about this file.
    fn invalid(&self, detail: String) -> AvatarError {
        invalid(self.source, detail)
    }
}

/// The meshes of a scene, with the first face binding found and the mesh named `eyes`.
struct SceneMeshes {
    meshes: Vec<AvatarMesh>,
    /// The mesh carrying `extras.mpeg4`, and that value.
    face_json: Option<(usize, serde_json::Value)>,
    eyes_mesh: Option<usize>,
}

/// Meshes: every node's triangle mesh, in scene order, in world space at rest.
fn read_meshes(scene: &Scene<'_>) -> Result<SceneMeshes, AvatarError> {
    let mut meshes = Vec::new();
    let mut face_json: Option<(usize, serde_json::Value)> = None;
    let mut eyes_mesh = None;
    for &ni in &scene.tree.order {
        let Some(node) = scene.doc.nodes().nth(ni) else {
            continue;
        };
        let Some(mesh) = node.mesh() else { continue };
        let Some(out) = read_mesh(scene, &node, &mesh)? else {
            continue;
        };
        let mi = meshes.len();
        if let Some(m) = extras_value(mesh.extras()).and_then(|v| v.get("mpeg4").cloned()) {
            face_json.get_or_insert((mi, m));
        }
        if out.name == "eyes" {
            eyes_mesh.get_or_insert(mi);
        }
        meshes.push(out);
    }
    Ok(SceneMeshes {
        meshes,
        face_json,
        eyes_mesh,
    })
}

/// How a mesh node's vertices are placed at rest.
struct RestSkin {
    /// Whether the node has a skin.
    skinned: bool,
    /// Skin matrices at rest, by skin joint index.
    mats: Vec<Mat4>,
    /// The skin → palette map.
    palette: Vec<u16>,
    /// The joint an unskinned vertex follows.
    rigid_joint: u16,
    /// The node's world transform, which places unskinned vertices.
    world: Mat4,
}

/// Skin matrices at rest, by skin joint index, and the skin → palette map.
fn rest_skin(scene: &Scene<'_>, node: &gltf::Node<'_>) -> Result<RestSkin, AvatarError> {
    let skin = node.skin();
    let (mats, palette): (Vec<Mat4>, Vec<u16>) = match &skin {
        Some(s) => {
            let ibms: Vec<Mat4> = match s.reader(scene.get()).read_inverse_bind_matrices() {
                Some(it) => it.map(|m| Mat4::from_cols_array_2d(&m)).collect(),
                None => vec![Mat4::IDENTITY; s.joints().len()],
            };
            if ibms.len() < s.joints().len() {
                return Err(scene.invalid(format!(
                    "skin {} has {} inverse bind matrices for {} joints",
                    s.index(),
                    ibms.len(),
                    s.joints().len()
                )));
            }
            s.joints()
                .zip(&ibms)
                .map(|(j, ibm)| {
                    let k = scene.palette_of[j.index()].unwrap_or(0) as u16;
                    (scene.tree.world[j.index()] * *ibm, k)
                })
                .unzip()
        }
        None => (Vec::new(), Vec::new()),
    };
    let ni = node.index();
    Ok(RestSkin {
        skinned: skin.is_some(),
        mats,
        palette,
        rigid_joint: scene
            .nearest_joint(ni)
            .map_or(scene.static_joint, |k| k as u16),
        world: scene.tree.world[ni],
    })
}

/// One node's mesh in world space at rest; `None` when it has no triangles.
fn read_mesh(
    scene: &Scene<'_>,
    node: &gltf::Node<'_>,
    mesh: &gltf::Mesh<'_>,
) -> Result<Option<AvatarMesh>, AvatarError> {
    let rest = rest_skin(scene, node)?;
    let name = mesh
        .name()
        .map(str::to_string)
        .unwrap_or_else(|| node_name(scene.doc, node.index()));
    let mut out = AvatarMesh {
        name,
        positions: Vec::new(),
        normals: Vec::new(),
        joints: Vec::new(),
        weights: Vec::new(),
        colors: Vec::new(),
        primitives: Vec::new(),
        morph_targets: Vec::new(),
    };
    let mut targets = morph_target_slots(mesh);
    // Primitives sharing one POSITION accessor share their vertices.
    let mut base_of_accessor: HashMap<usize, u32> = HashMap::new();
    for prim in mesh.primitives() {
        if prim.mode() != Mode::Triangles {
            continue; // points and lines are not part of a character's surface
        }
        let Some(pos_acc) = prim.get(&gltf::Semantic::Positions) else {
            continue;
        };
        let reader = prim.reader(scene.get());
        let base = match base_of_accessor.get(&pos_acc.index()) {
            Some(&b) => b,
            None => {
                let base = out.positions.len() as u32;
                base_of_accessor.insert(pos_acc.index(), base);
                read_vertices(
                    scene,
                    &rest,
                    &reader,
                    mesh.index(),
                    base,
                    &mut out,
                    &mut targets,
                )?;
                base
            }
        };
        let primitive = read_primitive(scene, mesh, &prim, &reader, base, out.positions.len())?;
        out.primitives.push(primitive);
    }
    if out.positions.is_empty() {
        return Ok(None);
    }
    if out.normals.contains(&Vec3::ZERO) {
        fill_missing_normals(&mut out);
    }
    out.morph_targets = targets;
    Ok(Some(out))
}

/// The morph targets of a mesh, named and still empty; none unless every primitive has the
/// same number.
fn morph_target_slots(mesh: &gltf::Mesh<'_>) -> Vec<MorphTarget> {
    let target_names = target_names(mesh.extras());
    let n_targets = mesh
        .primitives()
        .map(|p| p.morph_targets().len())
        .min()
        .unwrap_or(0);
    let all_same_targets = mesh
        .primitives()
        .all(|p| p.morph_targets().len() == n_targets);
    if all_same_targets {
        (0..n_targets)
            .map(|t| MorphTarget {
                name: target_names
                    .get(t)
                    .cloned()
                    .unwrap_or_else(|| format!("target{t}")),
                deltas: Vec::new(),
            })
            .collect()
    } else {
        Vec::new()
    }
}

/// Appends one POSITION accessor's vertices, placed at rest, to `out` (of mesh `mesh`, from
/// vertex `base` on), and their morph deltas to `targets`.
fn read_vertices<'a, 's, F>(
    scene: &Scene<'_>,
    rest: &RestSkin,
    reader: &gltf::mesh::Reader<'a, 's, F>,
    mesh: usize,
    base: u32,
    out: &mut AvatarMesh,
    targets: &mut [MorphTarget],
) -> Result<(), AvatarError>
where
    F: Clone + Fn(gltf::Buffer<'a>) -> Option<&'s [u8]>,
{
    let local: Vec<Vec3> = reader
        .read_positions()
        .ok_or_else(|| scene.invalid(format!("mesh {}: unreadable POSITION", mesh)))?
        .map(Vec3::from_array)
        .collect();
    let n = local.len();
    let colors: Vec<[f32; 4]> = reader
        .read_colors(0)
        .map(|c| c.into_rgba_f32().collect())
        .filter(|v: &Vec<[f32; 4]>| v.len() == n)
        .unwrap_or_else(|| vec![[1.0; 4]; n]);
    out.colors.extend(colors);
    let normals: Option<Vec<Vec3>> = reader
        .read_normals()
        .map(|it| it.map(Vec3::from_array).collect())
        .filter(|v: &Vec<Vec3>| v.len() == n);
    let (jw, mats) = influences(scene, rest, mesh, reader, n)?;
    for (i, p) in local.iter().enumerate() {
        let m = mats[i];
        out.positions.push(m.transform_point3(*p));
        if let Some(ns) = &normals {
            let nm = Mat3::from_mat4(m).inverse().transpose();
            out.normals.push((nm * ns[i]).normalize_or_zero());
        }
        out.joints.push(jw[i].0);
        out.weights.push(jw[i].1);
    }
    if normals.is_none() {
        out.normals.resize(out.positions.len(), Vec3::ZERO);
    }
    if !targets.is_empty() {
        read_morph_deltas(reader, &mats, base, n, targets);
    }
    Ok(())
}

/// The influences and rest matrix of each of `n` vertices: from `JOINTS_0`/`WEIGHTS_0` on a
/// skinned node, else the rigid joint and the node's world transform.
fn influences<'a, 's, F>(
    scene: &Scene<'_>,
    rest: &RestSkin,
    mesh: usize,
    reader: &gltf::mesh::Reader<'a, 's, F>,
    n: usize,
) -> Result<(Vec<Influences>, Vec<Mat4>), AvatarError>
where
    F: Clone + Fn(gltf::Buffer<'a>) -> Option<&'s [u8]>,
{
    match (rest.skinned, reader.read_joints(0), reader.read_weights(0)) {
        (true, Some(j), Some(w)) => {
            let j: Vec<[u16; 4]> = j.into_u16().collect();
            let w: Vec<[f32; 4]> = w.into_f32().collect();
            if j.len() != n || w.len() != n {
                return Err(scene.invalid(format!(
                    "mesh {mesh}: JOINTS_0/WEIGHTS_0 count differs from POSITION"
                )));
            }
            let mut jw = Vec::with_capacity(n);
            let mut mats = Vec::with_capacity(n);
            for (js, ws) in j.iter().zip(&w) {
                let (pj, pw, m) =
                    skin_vertex(js, ws, &rest.mats, &rest.palette, scene.static_joint).ok_or_else(
                        || scene.invalid(format!("mesh {mesh}: a joint index is outside the skin")),
                    )?;
                jw.push((pj, pw));
                mats.push(m);
            }
            Ok((jw, mats))
        }
        _ => Ok((
            vec![([rest.rigid_joint, 0, 0, 0], [1.0, 0.0, 0.0, 0.0]); n],
            vec![rest.world; n],
        )),
    }
}

/// Adds the nonzero morph deltas of `n` vertices from `base` on, turned by their rest
/// matrices, to `targets`.
fn read_morph_deltas<'a, 's, F>(
    reader: &gltf::mesh::Reader<'a, 's, F>,
    mats: &[Mat4],
    base: u32,
    n: usize,
    targets: &mut [MorphTarget],
) where
    F: Clone + Fn(gltf::Buffer<'a>) -> Option<&'s [u8]>,
{
    for (t, mt) in reader.read_morph_targets().enumerate() {
        let Some(tt) = targets.get_mut(t) else { break };
        if let Some(d) = mt.0 {
            for (i, d) in d.enumerate().take(n) {
                let d = Mat3::from_mat4(mats[i]) * Vec3::from_array(d);
                if d.length_squared() > 0.0 {
                    tt.deltas.push((base + i as u32, d));
                }
            }
        }
    }
}

/// A triangle primitive over the vertices from `base` on (of `len` so far), its indices checked.
fn read_primitive<'a, 's, F>(
    scene: &Scene<'_>,
    mesh: &gltf::Mesh<'_>,
    prim: &gltf::Primitive<'_>,
    reader: &gltf::mesh::Reader<'a, 's, F>,
    base: u32,
    len: usize,
) -> Result<Primitive, AvatarError>
where
    F: Clone + Fn(gltf::Buffer<'a>) -> Option<&'s [u8]>,
{
    let count = (len as u32).saturating_sub(base);
    let indices: Vec<u32> = match reader.read_indices() {
        Some(ix) => ix.into_u32().collect(),
        None => (0..count).collect(),
    };
    if let Some(bad) = indices.iter().find(|&&i| i >= count) {
        return Err(scene.invalid(format!(
            "mesh {} primitive {}: index {bad} outside its {count} vertices",
            mesh.index(),
            prim.index()
        )));
    }
    let whole = indices.len() / 3 * 3;
    Ok(Primitive {
        indices: indices[..whole].iter().map(|i| i + base).collect(),
        base_color: prim.material().pbr_metallic_roughness().base_color_factor(),
        roughness: prim.material().pbr_metallic_roughness().roughness_factor(),
    })
}

/// Checks what the `gltf` crate uses without checking (both found by the `glb` fuzz target): the
/// GLB header's length (gltf 1.4.1 subtracts the header size from it unchecked), and every
/// primitive's attribute, index and morph-target accessors (gltf-json 1.4.1 indexes the `POSITION`
/// accessor during validation). Anything else is left to `gltf::Gltf::from_slice`, which
/// reports it.
fn precheck(bytes: &[u8]) -> Result<(), String> {
    let json: &[u8] = if bytes.starts_with(b"glTF") {
        // The GLB header's total length (gltf 1.4.1 subtracts 12 from it unchecked).
        let word = |at: usize| {
            bytes
                .get(at..at + 4)
                .map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as usize)
        };
        let total = word(8).ok_or("a GLB header shorter than 12 bytes")?;
        if total < 12 || total > bytes.len() {
            return Err(format!(
                "the GLB header declares {total} bytes, the file holds {}",
                bytes.len()
            ));
        }
        match (word(12), word(16)) {
            (Some(len), Some(0x4E4F_534A)) => match bytes.get(20..20usize.saturating_add(len)) {
                Some(j) => j,
                None => return Ok(()), // a short JSON chunk: gltf reports it
            },
            _ => return Ok(()),
        }
    } else {
        bytes
    };
    let Ok(doc) = serde_json::from_slice::<serde_json::Value>(json) else {
        return Ok(()); // not JSON: gltf reports it
    };
    let accessors = doc
        .get("accessors")
        .and_then(|a| a.as_array())
        .map_or(0, Vec::len) as u64;
    let meshes = doc.get("meshes").and_then(|m| m.as_array());
    for (mi, mesh) in meshes.into_iter().flatten().enumerate() {
        let prims = mesh.get("primitives").and_then(|p| p.as_array());
        for (pi, prim) in prims.into_iter().flatten().enumerate() {
            let mut refs: Vec<(&str, &serde_json::Value)> = Vec::new();
            if let Some(a) = prim.get("attributes").and_then(|a| a.as_object()) {
                refs.extend(a.iter().map(|(k, v)| (k.as_str(), v)));
            }
            if let Some(i) = prim.get("indices") {
                refs.push(("indices", i));
            }
            for t in prim
                .get("targets")
                .and_then(|t| t.as_array())
                .into_iter()
                .flatten()
            {
                if let Some(o) = t.as_object() {
                    refs.extend(o.iter().map(|(k, v)| (k.as_str(), v)));
                }
            }
            for (what, v) in refs {
                if v.as_u64().is_some_and(|i| i >= accessors) {
                    return Err(format!(
                        "mesh {mi} primitive {pi}: {what} refers to accessor {v}, but there are {accessors}"
                    ));
                }
            }
        }
    }
    Ok(())
}

/// One vertex's four influences: palette indices, normalised weights, and the blended rest
/// skin matrix. `None` when an index is outside the skin.
fn skin_vertex(
    js: &[u16; 4],
    ws: &[f32; 4],
    mats: &[Mat4],
    palette: &[u16],
    static_joint: u16,
) -> Option<([u16; 4], [f32; 4], Mat4)> {
    let sum: f32 = ws.iter().filter(|w| w.is_finite() && **w > 0.0).sum();
    if sum <= 0.0 {
        return Some((
            [static_joint, 0, 0, 0],
            [1.0, 0.0, 0.0, 0.0],
            Mat4::IDENTITY,
        ));
    }
    let mut pj = [0u16; 4];
    let mut pw = [0f32; 4];
    let mut m = Mat4::ZERO;
    for c in 0..4 {
        let w = if ws[c].is_finite() && ws[c] > 0.0 {
            ws[c] / sum
        } else {
            0.0
        };
        let j = usize::from(js[c]);
        if w > 0.0 {
            m += *mats.get(j)? * w;
            pj[c] = *palette.get(j)?;
        }
        pw[c] = w;
    }
    Some((pj, pw, m))
}

/// Area-weighted vertex normals where the file gave none.
fn fill_missing_normals(m: &mut AvatarMesh) {
    let mut acc = vec![Vec3::ZERO; m.positions.len()];
    for p in &m.primitives {
        for t in p.indices.chunks_exact(3) {
            let [a, b, c] = [t[0], t[1], t[2]].map(|i| i as usize);
            let n = (m.positions[b] - m.positions[a]).cross(m.positions[c] - m.positions[a]);
            acc[a] += n;
            acc[b] += n;
            acc[c] += n;
        }
    }
    for (n, a) in m.normals.iter_mut().zip(acc) {
        if *n == Vec3::ZERO {
            *n = a.normalize_or(Vec3::Y);
        }
    }
}

/// The bytes of the external buffer file `uri` of `source`.
fn external_buffer(
    source: &str,
    uri: &str,
    external: External<'_>,
) -> Result<Vec<u8>, AvatarError> {
    let name = percent_decode(uri);
    match external {
        External::None => Err(AvatarError::Unsupported {
            file: source.to_string(),
            detail: format!("external buffer {uri:?} (load the model from a file)"),
        }),
        External::Dir(dir) => {
            let path = dir.join(&name);
            std::fs::read(&path).map_err(|e| AvatarError::Io {
                file: path.display().to_string(),
                source: e,
            })
        }
        External::Files(files) => {
            let wanted = Path::new(&name).file_name();
            files
                .iter()
                .find(|(n, _)| Path::new(n).file_name() == wanted)
                .map(|(_, b)| b.clone())
                .ok_or_else(|| AvatarError::Unsupported {
                    file: source.to_string(),
                    detail: format!("external buffer {uri:?}: open it together with the model"),
                })
        }
    }
}

/// Buffer bytes: the GLB BIN chunk, `data:` URIs (base64) or files beside the model.
fn load_buffers(
    gltf: &gltf::Gltf,
    source: &str,
    external: External<'_>,
) -> Result<Vec<Vec<u8>>, AvatarError> {
    let mut out = Vec::new();
    for b in gltf.document.buffers() {
        let data = match b.source() {
            gltf::buffer::Source::Bin => gltf.blob.clone().ok_or_else(|| AvatarError::Invalid {
                file: source.to_string(),
                detail: "buffer 0 refers to a missing GLB BIN chunk".into(),
            })?,
            gltf::buffer::Source::Uri(uri) => {
                if let Some(rest) = uri.strip_prefix("data:") {
                    let b64 = rest.split_once(";base64,").map(|(_, d)| d).ok_or_else(|| {
                        AvatarError::Unsupported {
                            file: source.to_string(),
                            detail: "a data: URI that is not base64".into(),
                        }
                    })?;
                    base64_decode(b64).ok_or_else(|| AvatarError::Invalid {
                        file: source.to_string(),
                        detail: "a data: URI with invalid base64".into(),
                    })?
                } else {
                    external_buffer(source, uri, external)?
                }
            }
        };
        if data.len() < b.length() {
            return Err(AvatarError::Invalid {
                file: source.to_string(),
                detail: format!(
                    "buffer {} holds {} bytes, the file declares {}",
                    b.index(),
                    data.len(),
                    b.length()
                ),
            });
        }
        out.push(data);
    }
    Ok(out)
}

/// Standard base64 (RFC 4648), padding optional.
fn base64_decode(s: &str) -> Option<Vec<u8>> {
    let val = |c: u8| -> Option<u32> {
        Some(match c {
            b'A'..=b'Z' => c - b'A',
            b'a'..=b'z' => c - b'a' + 26,
            b'0'..=b'9' => c - b'0' + 52,
            b'+' | b'-' => 62,
            b'/' | b'_' => 63,
            _ => return None,
        } as u32)
    };
    let bytes: Vec<u8> = s.bytes().filter(|c| !c.is_ascii_whitespace()).collect();
    let body = bytes
        .strip_suffix(b"==")
        .or_else(|| bytes.strip_suffix(b"="));
    let body = body.unwrap_or(&bytes);
    let mut out = Vec::with_capacity(body.len() * 3 / 4);
    for chunk in body.chunks(4) {
        let mut acc = 0u32;
        for &c in chunk {
            acc = acc << 6 | val(c)?;
        }
        match chunk.len() {
            4 => out.extend_from_slice(&[(acc >> 16) as u8, (acc >> 8) as u8, acc as u8]),
            3 => out.extend_from_slice(&[(acc >> 10) as u8, (acc >> 2) as u8]),
            2 => out.push((acc >> 4) as u8),
            _ => return None,
        }
    }
    Some(out)
}

/// `%20` and friends in relative URIs.
fn percent_decode(s: &str) -> String {
    let b = s.as_bytes();
    let mut out = Vec::with_capacity(b.len());
    let mut i = 0;
    while i < b.len() {
        let hex = |c: u8| (c as char).to_digit(16);
        if b[i] == b'%'
            && i + 2 < b.len()
            && let (Some(h), Some(l)) = (hex(b[i + 1]), hex(b[i + 2]))
        {
            out.push((h * 16 + l) as u8);
            i += 3;
            continue;
        }
        out.push(b[i]);
        i += 1;
    }
    String::from_utf8_lossy(&out).into_owned()
}

fn extras_value(extras: &gltf::json::Extras) -> Option<serde_json::Value> {
    extras
        .as_ref()
        .and_then(|raw| serde_json::from_str(raw.get()).ok())
}

/// `mesh.extras.targetNames` (the common convention for naming morph targets).
fn target_names(extras: &gltf::json::Extras) -> Vec<String> {
    extras_value(extras)
        .and_then(|v| v.get("targetNames").cloned())
        .and_then(|v| serde_json::from_value(v).ok())
        .unwrap_or_default()
}

/// `extras.mpeg4` of `docs/AVATAR.md`, checked against the meshes.
fn face_binding(
    mesh: usize,
    v: &serde_json::Value,
    eyes_mesh: Option<usize>,
    meshes: &[AvatarMesh],
) -> Result<FaceBinding, String> {
    let n = meshes[mesh].positions.len() as u64;
    let index = |x: &serde_json::Value, what: &str, limit: u64| -> Result<u32, String> {
        x.as_u64()
            .filter(|&i| i < limit)
            .map(|i| i as u32)
            .ok_or_else(|| format!("extras.mpeg4: {what}: {x} is not a vertex of the mesh"))
    };
    // A feature point is a vertex index of the face mesh, or {"mesh": name, "vertex": i} for
    // points on another mesh (the tongue, the eyes).
    let mut feature_points = BTreeMap::new();
    if let Some(fps) = v.get("feature_points").and_then(|f| f.as_object()) {
        for (label, x) in fps {
            if crate::standard::feature_points::feature_point(label).is_none() {
                return Err(format!("extras.mpeg4: unknown feature point {label:?}"));
            }
            let (m, vx) = match x.get("mesh").and_then(|m| m.as_str()) {
                Some(name) => {
                    let m = meshes.iter().position(|k| k.name == name).ok_or_else(|| {
                        format!("extras.mpeg4: feature point {label}: no mesh named {name:?}")
                    })?;
                    (m, x.get("vertex").unwrap_or(&serde_json::Value::Null))
                }
                None => (mesh, x),
            };
            let limit = meshes[m].positions.len() as u64;
            let vertex = index(vx, label, limit)?;
            feature_points.insert(label.clone(), FpVertex { mesh: m, vertex });
        }
    }
    let mut regions = BTreeMap::new();
    if let Some(rs) = v.get("face_regions").and_then(|f| f.as_object()) {
        for (name, list) in rs {
            let list = list
                .as_array()
                .ok_or_else(|| format!("extras.mpeg4: face_regions.{name} is not a list"))?;
            let ix = list
                .iter()
                .map(|x| index(x, name, n))
                .collect::<Result<Vec<_>, _>>()?;
            regions.insert(name.clone(), ix);
        }
    }
    let mut pupils: [Vec<u32>; 2] = Default::default();
    if let (Some(e), Some(em)) = (v.get("eyes"), eyes_mesh) {
        let ne = meshes[em].positions.len() as u64;
        for (side, key) in ["l_pupil_vertices", "r_pupil_vertices"].iter().enumerate() {
            if let Some(list) = e.get(*key).and_then(|l| l.as_array()) {
                pupils[side] = list
                    .iter()
                    .map(|x| index(x, key, ne))
                    .collect::<Result<Vec<_>, _>>()?;
            }
        }
    }
    Ok(FaceBinding {
        mesh,
        feature_points,
        regions,
        eyes_mesh,
        pupils,
    })
}

/// Model units per metre from the rest-pose height, assuming a person 1–2.5 m tall: the power of
/// ten that brings the height closest to 1.75 m.
fn units_per_metre(a: &Avatar) -> f32 {
    let (lo, hi) = a.bounds();
    let h = hi.y - lo.y;
    if !(h.is_finite() && h > 0.0) {
        return 1.0;
    }
    let e = (h / 1.75).log10().round().clamp(-3.0, 3.0);
    10f32.powf(e)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn base64_round_values() {
        assert_eq!(base64_decode("TWFu").unwrap(), b"Man");
        assert_eq!(base64_decode("TWE=").unwrap(), b"Ma");
        assert_eq!(base64_decode("TQ==").unwrap(), b"M");
        assert!(base64_decode("T").is_none());
        assert!(base64_decode("@@@@").is_none());
    }

    #[test]
    fn percent_decoding() {
        assert_eq!(percent_decode("a%20b.bin"), "a b.bin");
        assert_eq!(percent_decode("plain.bin"), "plain.bin");
        assert_eq!(percent_decode("bad%2"), "bad%2");
    }
}

//! The glTF document of the avatar (`docs/AVATAR.md`), written through
//! `fbaview::export::glb`: one node per H-Anim joint (identity rotation, translation from the
//! parent's centre), the skinned meshes `body`, `eyes` and `teeth` at the scene root, the face
//! units as sparse morph targets named in `extras.targetNames`, the face binding in
//! `extras.mpeg4` of the body mesh, and the CC0 notice in `asset.copyright`.

use anyhow::{Context, Result};
use fbaview::export::glb::{AccessorOptions, GlbBuilder};
use fbaview::standard::joints::JOINTS;
use glam::Vec3;
use serde_json::{Map, Value, json};

use crate::face_points::FpVertex;
use crate::licence;
use crate::model::{Avatar, Mesh};

/// Materials: name and linear base colour (plain `pbrMetallicRoughness`, no textures).
const MATERIALS: [(&str, [f32; 3], f32); 6] = [
    ("skin", crate::paint::SKIN_MATERIAL, 0.6),
    ("sclera", [0.90, 0.90, 0.88], 0.3),
    ("iris", [0.14, 0.30, 0.56], 0.3),
    ("pupil", [0.01, 0.01, 0.01], 0.2),
    ("teeth", [0.86, 0.84, 0.76], 0.4),
    ("tongue", [0.62, 0.22, 0.22], 0.5),
];

fn material_index(name: &str) -> Result<usize> {
    MATERIALS
        .iter()
        .position(|m| m.0 == name)
        .with_context(|| format!("no material {name}"))
}

fn arr3(v: Vec3) -> [f32; 3] {
    v.to_array()
}

/// One mesh's accessors and JSON.
fn mesh_json(
    b: &mut GlbBuilder,
    m: &Mesh,
    target_names: &[String],
    extras: Option<Map<String, Value>>,
) -> Result<Value> {
    let positions: Vec<[f32; 3]> = m.positions.iter().copied().map(arr3).collect();
    let normals: Vec<[f32; 3]> = m.normals.iter().copied().map(arr3).collect();
    let pos = b.push_accessor(&positions, AccessorOptions::vertices(true))?;
    let nor = b.push_accessor(&normals, AccessorOptions::vertices(false))?;
    let joints = b.push_accessor(&m.joints, AccessorOptions::vertices(false))?;
    let weights = b.push_accessor(&m.weights, AccessorOptions::vertices(false))?;
    let colors = if m.colors.is_empty() {
        None
    } else {
        Some(b.push_accessor(&m.colors, AccessorOptions::vertices(false))?)
    };
    let mut targets = Vec::new();
    for deltas in &m.targets {
        // A target that moves nothing still needs one entry (a sparse accessor has count ≥ 1).
        let (idx, val): (Vec<u32>, Vec<[f32; 3]>) = if deltas.is_empty() {
            (vec![0], vec![[0.0; 3]])
        } else {
            deltas.iter().map(|&(i, d)| (i, arr3(d))).unzip()
        };
        let acc = b.push_sparse_accessor(
            m.positions.len(),
            &idx,
            &val,
            AccessorOptions {
                target: None,
                bounds: true,
            },
        )?;
        targets.push(json!({ "POSITION": acc }));
    }
    let mut prims = Vec::new();
    for (material, tris) in &m.primitives {
        let flat: Vec<u16> = tris
            .iter()
            .flatten()
            .map(|&i| u16::try_from(i).context("more than 65536 vertices in one mesh"))
            .collect::<Result<_>>()?;
        let ind = b.push_accessor(&flat, AccessorOptions::indices())?;
        let mut p = Map::new();
        p.insert(
            "attributes".into(),
            json!({"POSITION": pos, "NORMAL": nor, "JOINTS_0": joints, "WEIGHTS_0": weights}),
        );
        if let Some(c) = colors {
            p["attributes"]["COLOR_0"] = json!(c);
        }
        p.insert("indices".into(), json!(ind));
        p.insert("material".into(), json!(material_index(material)?));
        if !targets.is_empty() {
            p.insert("targets".into(), Value::Array(targets.clone()));
        }
        prims.push(Value::Object(p));
    }
    let mut mesh = Map::new();
    mesh.insert("name".into(), json!(m.name));
    mesh.insert("primitives".into(), Value::Array(prims));
    let mut extras = extras.unwrap_or_default();
    if !m.targets.is_empty() {
        mesh.insert("weights".into(), json!(vec![0.0f32; m.targets.len()]));
        extras.insert("targetNames".into(), json!(target_names));
    }
    if !extras.is_empty() {
        mesh.insert("extras".into(), Value::Object(extras));
    }
    Ok(Value::Object(mesh))
}

/// `extras.mpeg4` of the body mesh.
fn mpeg4_json(a: &Avatar) -> Value {
    let mut fps = Map::new();
    for (label, v) in &a.face.points {
        let value = match *v {
            FpVertex::Body(i) => json!(i),
            FpVertex::Eyes(i) => json!({"mesh": "eyes", "vertex": i}),
            FpVertex::Teeth(i) => json!({"mesh": "teeth", "vertex": i}),
        };
        fps.insert((*label).to_string(), value);
    }
    let mut regions = Map::new();
    for (name, list) in &a.face.regions {
        regions.insert((*name).to_string(), json!(list));
    }
    json!({
        "feature_points": fps,
        "face_regions": regions,
        "eyes": {
            "l_pupil_vertices": a.face.pupils[0],
            "r_pupil_vertices": a.face.pupils[1],
        },
    })
}

/// The `.glb` bytes.
pub fn glb(a: &Avatar) -> Result<Vec<u8>> {
    let mut b = GlbBuilder::new();

    // Joints: JOINTS lists parents before children; world centres are accumulated from the
    // written translations exactly as a reader composes them.
    let mut nodes = Vec::new();
    let mut world = Vec::with_capacity(JOINTS.len());
    for j in JOINTS {
        let c = a.centres[j.name];
        let (t, w) = match j.parent {
            Some(p) => {
                let pi = JOINTS
                    .iter()
                    .position(|x| x.name == p)
                    .with_context(|| format!("{}: unknown parent {p}", j.name))?;
                let t = c - a.centres[p];
                (t, world[pi] + t)
            }
            None => (c, c),
        };
        world.push(w);
        let children: Vec<usize> = JOINTS
            .iter()
            .enumerate()
            .filter(|(_, k)| k.parent == Some(j.name))
            .map(|(i, _)| i)
            .collect();
        let mut n = Map::new();
        n.insert("name".into(), json!(j.name));
        n.insert("translation".into(), json!(arr3(t)));
        if !children.is_empty() {
            n.insert("children".into(), json!(children));
        }
        nodes.push(Value::Object(n));
    }
    let ibm: Vec<[f32; 16]> = world
        .iter()
        .map(|w| {
            [
                1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, -w.x, -w.y, -w.z, 1.0,
            ]
        })
        .collect();
    let ibm = b.push_accessor(&ibm, AccessorOptions::plain())?;

    let mut extras = Map::new();
    extras.insert("mpeg4".into(), mpeg4_json(a));
    let meshes = vec![
        mesh_json(&mut b, &a.body, &a.target_names, Some(extras))?,
        mesh_json(&mut b, &a.eyes, &a.target_names, None)?,
        mesh_json(&mut b, &a.teeth, &a.target_names, None)?,
    ];
    let first_mesh_node = nodes.len();
    for (k, m) in [&a.body, &a.eyes, &a.teeth].iter().enumerate() {
        nodes.push(json!({"name": m.name, "mesh": k, "skin": 0}));
    }
    let materials: Vec<Value> = MATERIALS
        .iter()
        .map(|(name, c, rough)| {
            json!({
                "name": name,
                "pbrMetallicRoughness": {
                    "baseColorFactor": [c[0], c[1], c[2], 1.0],
                    "metallicFactor": 0.0,
                    "roughnessFactor": rough,
                },
            })
        })
        .collect();
    let doc = json!({
        "asset": {
            "version": "2.0",
            "generator": "fbaview xtask avatar (MakeHuman data from anny 0.6.2)",
            "copyright": licence::COPYRIGHT,
        },
        "scene": 0,
        "scenes": [{
            "name": "avatar",
            "nodes": [0, first_mesh_node, first_mesh_node + 1, first_mesh_node + 2],
        }],
        "nodes": nodes,
        "skins": [{
            "name": "H-Anim",
            "inverseBindMatrices": ibm,
            "skeleton": 0,
            "joints": (0..JOINTS.len()).collect::<Vec<_>>(),
        }],
        "meshes": meshes,
        "materials": materials,
    });
    Ok(b.finish(doc)?)
}

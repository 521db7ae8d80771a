//! The avatar in memory: the re-posed meshes with their H-Anim skin, morph targets and face
//! binding, built from the MakeHuman data (`docs/BODY-AND-FACE.md` §5.3; `docs/AVATAR.md`).

use std::collections::BTreeMap;

use anyhow::{Context, Result, ensure};
use glam::Vec3;

use crate::eyes;
use crate::face;
use crate::face_points::{self, FaceBinding};
use crate::mapping::{self, Influence};
use crate::mh::MakeHuman;
use crate::paint;
use crate::repose::Repose;
use crate::skin::{self, Palette};

/// Morph deltas shorter than this (metres) are dropped (the Face Units files carry many
/// sub-micrometre entries once converted).
pub const MIN_DELTA: f32 = 1e-6;

/// One glTF mesh: vertices shared by its primitives.
#[derive(Debug, Clone, PartialEq)]
pub struct Mesh {
    pub name: &'static str,
    pub positions: Vec<Vec3>,
    pub normals: Vec<Vec3>,
    pub joints: Vec<[u8; 4]>,
    pub weights: Vec<[f32; 4]>,
    /// Linear RGBA vertex colours multiplying the materials' base colours (`crate::paint`;
    /// empty: none).
    pub colors: Vec<[f32; 4]>,
    /// `(material, triangles)`.
    pub primitives: Vec<(&'static str, Vec<[u32; 3]>)>,
    /// One sparse delta list per name of [`Avatar::target_names`] (empty when the mesh has no
    /// targets).
    pub targets: Vec<Vec<(u32, Vec3)>>,
}

/// Everything the writer needs.
#[derive(Debug, Clone)]
pub struct Avatar {
    /// Every H-Anim joint → its centre in the bind pose.
    pub centres: BTreeMap<&'static str, Vec3>,
    pub body: Mesh,
    pub eyes: Mesh,
    pub teeth: Mesh,
    /// The 52 face units' ARKit names, in target order.
    pub target_names: Vec<String>,
    pub face: FaceBinding,
    /// Lines for the summary.
    pub notes: Vec<String>,
}

impl Avatar {
    /// Where a bound feature point is.
    pub fn fp_position(&self, v: face_points::FpVertex) -> Vec3 {
        match v {
            face_points::FpVertex::Body(i) => self.body.positions[i as usize],
            face_points::FpVertex::Eyes(i) => self.eyes.positions[i as usize],
            face_points::FpVertex::Teeth(i) => self.teeth.positions[i as usize],
        }
    }
}

/// How many times the rig's weights are averaged over the body's edges before they blend the
/// re-posing maps.
const BLEND_SMOOTHING: usize = 8;

/// The weights that blend the re-posing maps: the rig's weights averaged `iterations` times
/// with those of the neighbouring body vertices. Where two bones' maps differ a lot (the
/// forearm stretched by a fifth meets the hand shortened by a tenth) the rig's narrow
/// transitions leave a visible crease; the wider transition spreads it. The skin itself keeps
/// the rig's weights.
fn blend_weights(mh: &MakeHuman, iterations: usize) -> Vec<Vec<(usize, f32)>> {
    let mut w = mh.rig.weights.clone();
    let nb = fbaview::avatar::vertex_neighbours(mh.positions.len(), mh.body.iter().copied());
    let mut scratch = vec![0f32; mh.rig.bones.len()];
    for _ in 0..iterations {
        let mut next = w.clone();
        for &v in &mh.body_vertices {
            let around = &nb[v as usize];
            for &u in std::iter::once(&v).chain(around) {
                for &(b, x) in &w[u as usize] {
                    scratch[b] += x;
                }
            }
            let total: f32 = scratch.iter().sum();
            let mut out = Vec::new();
            for (b, x) in scratch.iter_mut().enumerate() {
                if *x > 0.0 {
                    out.push((b, *x / total));
                }
                *x = 0.0;
            }
            next[v as usize] = out;
        }
        w = next;
    }
    w
}

/// Area-weighted vertex normals (unit length; +Y where a vertex has no area around it).
pub fn vertex_normals(positions: &[Vec3], triangles: &[[u32; 3]]) -> Vec<Vec3> {
    let mut n = vec![Vec3::ZERO; positions.len()];
    for t in triangles {
        let p = t.map(|i| positions[i as usize]);
        let f = (p[1] - p[0]).cross(p[2] - p[0]);
        for &i in t {
            n[i as usize] += f;
        }
    }
    n.into_iter()
        .map(|v| v.try_normalize().unwrap_or(Vec3::Y))
        .collect()
}

/// A subset of the base mesh: `vertices` (base-mesh indices, in mesh order) re-posed, with the
/// given skin and primitives and the face units carried over.
struct Part<'a> {
    mh: &'a MakeHuman,
    repose: &'a Repose,
    /// The weights that blend the bone maps (by base-mesh vertex).
    blend: &'a [Vec<(usize, f32)>],
    vertices: Vec<u32>,
    /// Base-mesh index → index in this mesh.
    local: BTreeMap<u32, u32>,
}

impl<'a> Part<'a> {
    fn new(
        mh: &'a MakeHuman,
        repose: &'a Repose,
        blend: &'a [Vec<(usize, f32)>],
        vertices: Vec<u32>,
    ) -> Part<'a> {
        let local = vertices
            .iter()
            .enumerate()
            .map(|(i, &v)| (v, i as u32))
            .collect();
        Part {
            mh,
            repose,
            blend,
            vertices,
            local,
        }
    }

    fn positions(&self) -> Result<Vec<Vec3>> {
        self.vertices
            .iter()
            .map(|&v| {
                self.repose
                    .point(&self.blend[v as usize], self.mh.positions[v as usize])
                    .with_context(|| format!("base-mesh vertex {v}"))
            })
            .collect()
    }

    fn triangles(&self, tris: &[[u32; 3]]) -> Result<Vec<[u32; 3]>> {
        tris.iter()
            .map(|t| {
                let mut out = [0; 3];
                for (k, v) in t.iter().enumerate() {
                    out[k] = *self
                        .local
                        .get(v)
                        .with_context(|| format!("triangle vertex {v} is outside the part"))?;
                }
                Ok(out)
            })
            .collect()
    }

    /// The face units on this part: deltas in metres carried by the local linear part of the
    /// re-posing, short ones dropped.
    fn targets(&self) -> Result<Vec<Vec<(u32, Vec3)>>> {
        let mut out = Vec::with_capacity(self.mh.targets.len());
        for t in &self.mh.targets {
            let mut list = Vec::new();
            for &(v, d) in &t.deltas {
                let Some(&i) = self.local.get(&v) else {
                    continue;
                };
                let j = self
                    .repose
                    .jacobian(&self.blend[v as usize], self.mh.positions[v as usize])?;
                let d = j * d;
                if d.length() >= MIN_DELTA {
                    list.push((i, d));
                }
            }
            list.sort_by_key(|p| p.0);
            out.push(list);
        }
        Ok(out)
    }
}

/// Builds the avatar.
pub fn build(mh: &MakeHuman) -> Result<Avatar> {
    let repose = Repose::new(mh)?;
    let influences = mapping::influences(&mh.rig)?;
    let centres = repose.centres.clone();
    let palette = Palette::new(|n| {
        centres
            .get(n)
            .map(|c| c.y)
            .with_context(|| format!("no centre for {n}"))
    })?;
    let mut notes = repose.notes.clone();

    // Body.
    let blend = blend_weights(mh, BLEND_SMOOTHING);
    let body_part = Part::new(mh, &repose, &blend, mh.body_vertices.clone());
    let positions = body_part.positions()?;
    let triangles = body_part.triangles(&mh.body)?;
    let mut joints = Vec::with_capacity(positions.len());
    let mut weights = Vec::with_capacity(positions.len());
    for (i, &v) in body_part.vertices.iter().enumerate() {
        let (j, w) = palette.top4(&mh.rig.weights[v as usize], &influences, positions[i].y)?;
        joints.push(j);
        weights.push(w);
    }
    let body = Mesh {
        name: "body",
        normals: vertex_normals(&positions, &triangles),
        positions,
        joints,
        weights,
        colors: Vec::new(),
        primitives: vec![("skin", triangles)],
        targets: body_part.targets()?,
    };

    // Teeth and tongue: one vertex set, two primitives; rigid on skullbase / temporomandibular.
    let upper = mh.group("helper-upper-teeth")?.to_vec();
    let lower = mh.group("helper-lower-teeth")?.to_vec();
    let tongue = mh.group("helper-tongue")?.to_vec();
    let mut teeth_vertices = upper.clone();
    teeth_vertices.extend(&lower);
    teeth_vertices.extend(&tongue);
    let teeth_part = Part::new(mh, &repose, &blend, teeth_vertices);
    ensure!(
        teeth_part.local.len() == teeth_part.vertices.len(),
        "the teeth and tongue groups overlap"
    );
    let positions = teeth_part.positions()?;
    let mut teeth_tris = teeth_part.triangles(&mh.upper_teeth)?;
    teeth_tris.extend(teeth_part.triangles(&mh.lower_teeth)?);
    let tongue_tris = teeth_part.triangles(&mh.tongue)?;
    let mut skin_of = Vec::with_capacity(positions.len());
    for _ in &upper {
        skin_of.push(skin::rigid("skullbase")?);
    }
    for _ in lower.iter().chain(&tongue) {
        skin_of.push(skin::rigid("temporomandibular")?);
    }
    let mut all_tris = teeth_tris.clone();
    all_tris.extend(&tongue_tris);
    let teeth = Mesh {
        name: "teeth",
        normals: vertex_normals(&positions, &all_tris),
        positions,
        joints: skin_of.iter().map(|s| s.0).collect(),
        weights: skin_of.iter().map(|s| s.1).collect(),
        colors: Vec::new(),
        primitives: vec![("teeth", teeth_tris), ("tongue", tongue_tris)],
        targets: teeth_part.targets()?,
    };
    let tongue_local: Vec<u32> = tongue.iter().map(|v| teeth_part.local[v]).collect();

    // Face binding on the body (the lids first: they size the iris), then the eyes.
    let eye_centres = [centres["l_eyeball_joint"], centres["r_eyeball_joint"]];
    let eye_radius = repose.head_scale * 0.5 * (mh.eyes[0].radius + mh.eyes[1].radius);
    let face_ctx = face::Face::new(mh, &influences, &body, eye_centres, eye_radius)?;
    let lids = face_ctx.lids()?;
    let irisd0 = lids.irisd0();
    let generated = eyes::eyes(eye_centres, eye_radius, irisd0);
    let eye_skin = [
        skin::rigid("l_eyeball_joint")?,
        skin::rigid("r_eyeball_joint")?,
    ];
    let eyes_mesh = Mesh {
        name: "eyes",
        positions: generated.positions.clone(),
        normals: generated.normals.clone(),
        joints: generated
            .side
            .iter()
            .map(|&s| eye_skin[usize::from(s)].0)
            .collect(),
        weights: generated
            .side
            .iter()
            .map(|&s| eye_skin[usize::from(s)].1)
            .collect(),
        colors: Vec::new(),
        primitives: vec![
            ("sclera", generated.sclera.clone()),
            ("iris", generated.iris.clone()),
            ("pupil", generated.pupil.clone()),
        ],
        targets: Vec::new(),
    };
    let teeth_mirror = |i: u32| -> Option<u32> {
        let v = *teeth_part.vertices.get(i as usize)?;
        teeth_part.local.get(&mh.mirror[v as usize]).copied()
    };
    let face = face_ctx.bind(&teeth, &tongue_local, &teeth_mirror, &generated, lids)?;
    let mut body = body;
    let head = paint::Head {
        eyes: eye_centres,
        skullbase: centres["skullbase"],
    };
    body.colors = paint::body_colors(&body, &face, &head)?;
    let mut eyes_mesh = eyes_mesh;
    eyes_mesh.colors = paint::eye_colors(&eyes_mesh, eye_centres, 0.5 * irisd0);
    notes.push(format!(
        "eyes: radius {eye_radius:.4} m, iris diameter {:.4} m (= IRISD0), pupil a third of it",
        irisd0
    ));

    Ok(Avatar {
        centres,
        body,
        eyes: eyes_mesh,
        teeth,
        target_names: mh.targets.iter().map(|t| t.name.clone()).collect(),
        face,
        notes,
    })
}

/// The share of a vertex's weight on bones whose vertices go to `temporomandibular` (the jaw,
/// the lower lip, the tongue).
pub fn jaw_share(influences: &[Influence], weights: &[(usize, f32)]) -> f32 {
    let total: f32 = weights.iter().map(|w| w.1).sum();
    if total <= 0.0 {
        return 0.0;
    }
    weights
        .iter()
        .filter(|(b, _)| influences[*b] == Influence::Joint("temporomandibular"))
        .map(|w| w.1)
        .sum::<f32>()
        / total
}

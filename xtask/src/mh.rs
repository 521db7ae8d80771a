//! The MakeHuman model as the generator uses it ("MakeHuman space"): the base mesh in metres
//! with the body's lowest point on y = 0 (`docs/BODY-AND-FACE.md` §5.3 step 1; the file is in
//! decimetres, +Y up, facing +Z, +X the figure's left, like the H-Anim frame of §0), the kept
//! groups as triangles, the rig, the 52 face units, the left/right vertex mirror table and the
//! helper eyeballs.

use std::collections::BTreeMap;
use std::io::Read;

use anyhow::{Context, Result, bail, ensure};
use glam::Vec3;

use crate::obj;
use crate::rig::{self, Rig};
use crate::targets::{self, Target};
use crate::wheel::{FACE_UNITS, MPFB2, Wheel};

/// The file's unit in metres.
const DECIMETRE: f32 = 0.1;

/// A helper eyeball of the base mesh: a low-poly sphere.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HelperEye {
    pub centre: Vec3,
    /// Mean distance of its vertices from the centre.
    pub radius: f32,
}

/// What the generator takes from the wheel.
#[derive(Debug, Clone)]
pub struct MakeHuman {
    /// Every base-mesh vertex (metres, MakeHuman space).
    pub positions: Vec<Vec3>,
    /// The `body` group's base-mesh vertices in increasing order (the body mesh's vertex `i`
    /// is base-mesh vertex `body_vertices[i]`).
    pub body_vertices: Vec<u32>,
    /// Triangles in base-mesh vertex indices.
    pub body: Vec<[u32; 3]>,
    pub upper_teeth: Vec<[u32; 3]>,
    pub lower_teeth: Vec<[u32; 3]>,
    pub tongue: Vec<[u32; 3]>,
    /// Vertex groups (`joint-*` cubes and the helpers).
    pub groups: BTreeMap<String, Vec<u32>>,
    pub rig: Rig,
    /// Face units, deltas in metres, sorted by name.
    pub targets: Vec<Target>,
    /// `mirror[i]`: the base-mesh vertex mirroring `i` across x = 0.
    pub mirror: Vec<u32>,
    /// Left and right helper eyeballs.
    pub eyes: [HelperEye; 2],
    /// The left ear: the base-mesh vertices that MakeHuman's `l-ear-trans-up` target (which
    /// moves the ear up as a whole) moves by its full amount.
    pub left_ear: Vec<u32>,
}

impl MakeHuman {
    /// Reads everything from the wheel.
    pub fn load(wheel: &mut Wheel) -> Result<MakeHuman> {
        let licence = wheel.read_text(&format!("{MPFB2}LICENSE.md"))?;
        ensure!(
            licence.contains("CC0 1.0"),
            "anny/data/mpfb2/LICENSE.md is not the CC0 1.0 text this generator expects"
        );
        let text = wheel.read_text(&format!("{MPFB2}3dobjs/base.obj"))?;
        let obj = obj::parse(&text)?;
        let mut positions: Vec<Vec3> = obj.positions.iter().map(|p| *p * DECIMETRE).collect();

        let body_faces = &obj.group("body")?.faces;
        let mut body_vertices: Vec<u32> = body_faces.iter().flatten().copied().collect();
        body_vertices.sort_unstable();
        body_vertices.dedup();
        let floor = body_vertices
            .iter()
            .map(|&i| positions[i as usize].y)
            .fold(f32::INFINITY, f32::min);
        for p in &mut positions {
            p.y -= floor;
        }

        let tris = |name: &str| -> Result<Vec<[u32; 3]>> {
            Ok(obj::triangulate(&obj.group(name)?.faces, &positions))
        };
        let body = obj::triangulate(body_faces, &positions);
        let upper_teeth = tris("helper-upper-teeth")?;
        let lower_teeth = tris("helper-lower-teeth")?;
        let tongue = tris("helper-tongue")?;

        let groups = rig::vertex_groups(
            &wheel.read_json(&format!("{MPFB2}mesh_metadata/basemesh_vertex_groups.json"))?,
            positions.len(),
        )?;
        let rig = rig::load(
            &wheel.read_json(&format!("{MPFB2}rigs/standard/rig.default.json"))?,
            &wheel.read_json(&format!("{MPFB2}rigs/standard/weights.default.json"))?,
            &groups,
            &positions,
        )?;

        let mut targets = Vec::new();
        for name in wheel.names(FACE_UNITS, ".target") {
            let text = wheel.read_text(&name)?;
            let stem = name
                .strip_prefix(FACE_UNITS)
                .and_then(|n| n.strip_suffix(".target"))
                .unwrap_or(&name);
            let mut t = targets::parse(stem, &text, positions.len())?;
            for (_, d) in &mut t.deltas {
                *d *= DECIMETRE;
            }
            targets.push(t);
        }
        ensure!(
            targets.len() == 52,
            "expected the 52 face units in {FACE_UNITS}, found {}",
            targets.len()
        );

        let mirror = read_mirror(
            &wheel.read_text(&format!("{MPFB2}mesh_metadata/hm08.mirror"))?,
            positions.len(),
        )?;

        let eye = |g: &str| -> Result<HelperEye> {
            let vs = groups
                .get(g)
                .with_context(|| format!("no vertex group {g}"))?;
            let centre = rig::centroid(vs, &positions).with_context(|| format!("{g} is empty"))?;
            let radius = vs
                .iter()
                .map(|&i| positions[i as usize].distance(centre))
                .sum::<f32>()
                / vs.len() as f32;
            Ok(HelperEye { centre, radius })
        };
        let eyes = [eye("helper-l-eye")?, eye("helper-r-eye")?];
        ensure!(
            eyes[0].centre.x > 0.0 && eyes[1].centre.x < 0.0,
            "the left helper eye should lie at +x (the figure's left)"
        );

        let ear_name = format!("{MPFB2}targets/ears/l-ear-trans-up.target.gz");
        let mut text = String::new();
        flate2::read::GzDecoder::new(wheel.read(&ear_name)?.as_slice())
            .read_to_string(&mut text)
            .with_context(|| format!("{ear_name}: not gzip text"))?;
        let ear = targets::parse("l-ear-trans-up", &text, positions.len())?;
        let most = ear.deltas.iter().map(|d| d.1.length()).fold(0.0, f32::max);
        let left_ear: Vec<u32> = ear
            .deltas
            .iter()
            .filter(|d| d.1.length() >= 0.99 * most)
            .map(|d| d.0)
            .collect();
        ensure!(!left_ear.is_empty(), "{ear_name} moves nothing");

        Ok(MakeHuman {
            positions,
            body_vertices,
            body,
            upper_teeth,
            lower_teeth,
            tongue,
            groups,
            rig,
            targets,
            mirror,
            eyes,
            left_ear,
        })
    }

    /// The centre of MakeHuman joint cube `joint-<name>` (e.g. `"l-knee"`).
    pub fn joint(&self, name: &str) -> Result<Vec3> {
        let g = format!("joint-{name}");
        let vs = self
            .groups
            .get(&g)
            .with_context(|| format!("no joint cube {g}"))?;
        rig::centroid(vs, &self.positions).with_context(|| format!("joint cube {g} is empty"))
    }

    /// The base-mesh vertices of a vertex group.
    pub fn group(&self, name: &str) -> Result<&[u32]> {
        self.groups
            .get(name)
            .map(Vec::as_slice)
            .with_context(|| format!("no vertex group {name}"))
    }
}

/// `hm08.mirror`: one `vertex mirror side` line per vertex.
fn read_mirror(text: &str, n: usize) -> Result<Vec<u32>> {
    let mut mirror = vec![u32::MAX; n];
    for (k, line) in text.lines().enumerate() {
        let w: Vec<&str> = line.split_whitespace().collect();
        if w.is_empty() {
            continue;
        }
        let parse = |s: &str| s.parse::<u32>().ok().filter(|&v| (v as usize) < n);
        match (
            w.first().and_then(|s| parse(s)),
            w.get(1).and_then(|s| parse(s)),
        ) {
            (Some(a), Some(b)) => mirror[a as usize] = b,
            _ => bail!("hm08.mirror:{}: expected `vertex mirror side`", k + 1),
        }
    }
    if let Some(i) = mirror.iter().position(|&m| m == u32::MAX) {
        bail!("hm08.mirror: vertex {i} has no mirror entry");
    }
    Ok(mirror)
}

//! The neutral face as the feature-point rules see it ([`crate::face_points`]): the re-posed
//! body seen from the front (orthographic, z-buffered, with the eyeballs in place) so that each
//! vertex is known to be visible or hidden, the mesh's edges, the left/right mirror, and per
//! vertex the share of its weight that the jaw and the lip bones carry.

use std::collections::{BTreeMap, BTreeSet, BinaryHeap};

use anyhow::{Context as _, Result, ensure};
use glam::{Vec2, Vec3};

use crate::mapping::Influence;
use crate::mh::MakeHuman;
use crate::model::{Mesh, jaw_share};
use crate::render::{Layer, Picture, View};

/// The front view's resolution: 0.2 mm per pixel.
const PIXEL: f32 = 0.0002;
/// How far behind the rendered surface a vertex may lie and still count as visible.
const VISIBLE_TOLERANCE: f32 = 0.0005;

/// The element of `items` with the smallest key (ties: the smaller vertex index).
pub fn best(items: impl Iterator<Item = u32>, key: impl Fn(u32) -> f32) -> Option<u32> {
    items.min_by(|&a, &b| key(a).total_cmp(&key(b)).then(a.cmp(&b)))
}

/// What the rules look at; body vertex indices throughout.
pub struct Face<'a> {
    pub mh: &'a MakeHuman,
    body: &'a Mesh,
    /// Body vertex → base-mesh vertex.
    pub base: &'a [u32],
    /// Base-mesh vertex → body vertex.
    pub body_of: BTreeMap<u32, u32>,
    /// Body vertex → its mirror body vertex.
    pub mirror: Vec<u32>,
    pub neighbours: Vec<Vec<u32>>,
    pub visible: Vec<bool>,
    /// Share of the weight on bones below the rig's `jaw` (the ones mapped to
    /// `temporomandibular`).
    pub jaw: Vec<f32>,
    /// Share of the weight on lip bones (`oris*`).
    pub lip: Vec<f32>,
    pub eye_centres: [Vec3; 2],
    /// Eye separation, the yardstick of the search windows.
    pub es: f32,
}

impl<'a> Face<'a> {
    /// Prepares the front view (body and eyeballs of `eye_radius` at `eye_centres`).
    pub fn new(
        mh: &'a MakeHuman,
        influences: &[Influence],
        body: &'a Mesh,
        eye_centres: [Vec3; 2],
        eye_radius: f32,
    ) -> Result<Face<'a>> {
        let base = mh.body_vertices.as_slice();
        let body_of: BTreeMap<u32, u32> = base
            .iter()
            .enumerate()
            .map(|(i, &v)| (v, i as u32))
            .collect();
        let mirror = base
            .iter()
            .map(|&v| {
                body_of
                    .get(&mh.mirror[v as usize])
                    .copied()
                    .with_context(|| format!("body vertex {v} mirrors outside the body"))
            })
            .collect::<Result<Vec<_>>>()?;
        let mut nb: Vec<BTreeSet<u32>> = vec![BTreeSet::new(); base.len()];
        for t in &body.primitives[0].1 {
            for k in 0..3 {
                let (a, b) = (t[k], t[(k + 1) % 3]);
                nb[a as usize].insert(b);
                nb[b as usize].insert(a);
            }
        }
        let neighbours = nb.into_iter().map(|s| s.into_iter().collect()).collect();

        // The front view of the head with the eyeballs in place.
        let es = eye_centres[0].x - eye_centres[1].x;
        ensure!(es > 0.0, "the left eye should lie at +x");
        let ball = crate::eyes::eyes(eye_centres, eye_radius, eye_radius);
        let mut ball_tris = ball.sclera.clone();
        ball_tris.extend(&ball.iris);
        ball_tris.extend(&ball.pupil);
        let half = 2.5 * es;
        let view = View {
            name: "front view for the face rules",
            right: Vec3::X,
            up: Vec3::Y,
            toward: Vec3::Z,
            centre: 0.5 * (eye_centres[0] + eye_centres[1]) - Vec3::Y * es,
            half_height: half,
            clip_x: None,
        };
        let n = (2.0 * half / PIXEL) as usize;
        let layers = [
            Layer {
                positions: &body.positions,
                triangles: &body.primitives[0].1,
                colour: [0; 3],
            },
            Layer {
                positions: &ball.positions,
                triangles: &ball_tris,
                colour: [0; 3],
            },
        ];
        let pic = Picture::new(view, n, n, &layers);
        let visible = body
            .positions
            .iter()
            .map(|&p| pic.visible(p, VISIBLE_TOLERANCE))
            .collect();

        let lip_bones: Vec<bool> = mh
            .rig
            .bones
            .iter()
            .map(|b| b.name.starts_with("oris"))
            .collect();
        let mut jaw = Vec::with_capacity(base.len());
        let mut lip = Vec::with_capacity(base.len());
        for &v in base {
            let w = &mh.rig.weights[v as usize];
            jaw.push(jaw_share(influences, w));
            let total: f32 = w.iter().map(|p| p.1).sum();
            let l: f32 = w.iter().filter(|p| lip_bones[p.0]).map(|p| p.1).sum();
            lip.push(if total > 0.0 { l / total } else { 0.0 });
        }
        Ok(Face {
            mh,
            body,
            base,
            body_of,
            mirror,
            neighbours,
            visible,
            jaw,
            lip,
            eye_centres,
            es,
        })
    }

    /// A body vertex's position.
    pub fn p(&self, i: u32) -> Vec3 {
        self.body.positions[i as usize]
    }

    /// Its own mirror image: on x = 0.
    pub fn midline(&self, i: u32) -> bool {
        self.mirror[i as usize] == i
    }

    pub fn vertices(&self) -> impl Iterator<Item = u32> + '_ {
        0..self.body.positions.len() as u32
    }

    /// Share of a vertex's weight on the named bones.
    pub fn bone_share(&self, i: u32, names: &[&str]) -> f32 {
        let w = &self.mh.rig.weights[self.base[i as usize] as usize];
        let total: f32 = w.iter().map(|p| p.1).sum();
        let on: f32 = w
            .iter()
            .filter(|p| names.contains(&self.mh.rig.bones[p.0].name.as_str()))
            .map(|p| p.1)
            .sum();
        if total > 0.0 { on / total } else { 0.0 }
    }

    /// Midline vertices that are visible and pass `filter`.
    pub fn midline_visible<'s>(
        &'s self,
        filter: impl Fn(u32) -> bool + 's,
    ) -> impl Iterator<Item = u32> + 's {
        self.vertices()
            .filter(move |&i| self.midline(i) && self.visible[i as usize] && filter(i))
    }

    /// Visible vertices passing `region` that have a hidden neighbour passing it too (the
    /// edge of an opening: the mouth's slit, the lids around the eyeball).
    pub fn opening_edge(&self, region: impl Fn(u32) -> bool) -> Vec<u32> {
        self.vertices()
            .filter(|&i| region(i) && self.visible[i as usize])
            .filter(|&i| {
                self.neighbours[i as usize]
                    .iter()
                    .any(|&j| region(j) && !self.visible[j as usize])
            })
            .collect()
    }

    /// Among `candidates`, the point furthest behind the chord from `a` to `b` in the side view
    /// (the y-z plane; "behind" is toward −z).
    pub fn deepest_behind_chord(&self, candidates: &[u32], a: Vec3, b: Vec3) -> Option<u32> {
        let d = Vec2::new(b.y - a.y, b.z - a.z).normalize_or_zero();
        let mut forward = Vec2::new(-d.y, d.x);
        if forward.y < 0.0 {
            forward = -forward;
        }
        best(candidates.iter().copied(), |i| {
            let p = self.p(i);
            Vec2::new(p.y - a.y, p.z - a.z).dot(forward)
        })
    }

    /// Shortest distances over the surface (along mesh edges) from `seeds` through vertices
    /// that pass `allowed`; infinite where not reached.
    pub fn geodesic(&self, seeds: &[u32], allowed: impl Fn(u32) -> bool) -> Vec<f32> {
        let mut d = vec![f32::INFINITY; self.body.positions.len()];
        let mut heap = BinaryHeap::new();
        for &s in seeds {
            d[s as usize] = 0.0;
            heap.push((std::cmp::Reverse(OrdF32(0.0)), s));
        }
        while let Some((std::cmp::Reverse(OrdF32(du)), u)) = heap.pop() {
            if du > d[u as usize] {
                continue;
            }
            for &v in &self.neighbours[u as usize] {
                if !allowed(v) {
                    continue;
                }
                let dv = du + self.p(u).distance(self.p(v));
                if dv < d[v as usize] {
                    d[v as usize] = dv;
                    heap.push((std::cmp::Reverse(OrdF32(dv)), v));
                }
            }
        }
        d
    }

    /// The vertex that the face unit `name` moves most, among those passing `filter`.
    pub fn unit_peak(&self, name: &str, filter: impl Fn(u32) -> bool) -> Result<u32> {
        let t = self
            .mh
            .targets
            .iter()
            .find(|t| t.name == name)
            .with_context(|| format!("no face unit {name}"))?;
        let moved: BTreeMap<u32, f32> = t
            .deltas
            .iter()
            .filter_map(|(v, d)| self.body_of.get(v).map(|&i| (i, d.length())))
            .filter(|&(i, _)| filter(i))
            .collect();
        best(moved.keys().copied(), |i| -moved[&i])
            .with_context(|| format!("face unit {name} moves nothing where it was looked for"))
    }
}

/// A float ordered by `total_cmp`, for the distance queue.
#[derive(Debug, Clone, Copy, PartialEq)]
struct OrdF32(f32);

impl Eq for OrdF32 {}

impl PartialOrd for OrdF32 {
    fn partial_cmp(&self, other: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(other))
    }
}

impl Ord for OrdF32 {
    fn cmp(&self, other: &Self) -> std::cmp::Ordering {
        self.0.total_cmp(&other.0)
    }
}

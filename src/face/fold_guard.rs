//! [`FoldGuard`]: the last step of a face frame, which keeps the face's skin from folding over
//! or being crushed (`docs/AVATAR.md`, "Deformation near region borders").
//!
//! The FAP zones ([`super::rig`]) are smooth, but strong real values can still ask for more
//! than a skin can give: Greta lowers the inner lower lip by 297 MNS while the outer lip moves
//! 33 (the inner lip would pass below the outer one), closes the lids by a whole 1024 IRISD
//! at every blink (the dense rows at the eye's corners would pass over each other). For every
//! triangle of what the face moves whose deformed normal turns more than 70°
//! ([`TURN_LIMIT_COS`]) from its rest normal, or whose edge leaves [`STRETCH_LIMITS`] of its
//! rest length, the guard draws the
//! displacements of its three vertices most of the way ([`PULL`]) towards their mean, the
//! jaw's motion counted in; then it looks again at the triangles around what moved, round
//! after round, until none is strained or [`GUARD_ROUNDS`] rounds are spent. Feature points
//! keep their FAP displacements (Annex 1): at first the skin around a point gives way and the
//! point stays; only a point that still folds its skin once the strained set stops shrinking
//! ([`STALL_ROUNDS`], at most [`POINTS_HELD_ROUNDS`]) moves (an inner lip drawn past its outer
//! lip).
//!
//! The guard also runs the [`Seams`] (the band around the face's and the lids' borders): before
//! its first round, and again where it moved, [`SEAM_PASSES`] times; a last seams pass is kept
//! only in the chunks where it strains nothing. A frame that strains nothing and moves nothing
//! near a border is left exactly as the zones made it.
//!
//! The mouth's slit and the eyes' openings are holes in the mesh: no triangle couples the
//! lips or the lids across them.

use glam::{Mat4, Vec3, Vec3A};

use super::seams::{Changes, SeamScratch, Seams};

/// Cosine of the largest turn of a triangle's normal the guard lets pass: 70° (cos 0.34),
/// 20° short of the 90° of a fold.
const TURN_LIMIT_COS: f32 = 0.34;

/// Shortest and longest edge, as a fraction of its rest length, the guard lets pass.
const STRETCH_LIMITS: (f32, f32) = (0.3, 2.8);

/// How far a strained triangle's vertices move towards their mean displacement per round.
const PULL: f32 = 0.8;

/// Rounds in which feature points stay where their FAPs put them (the skin around them gives
/// way); after these, a point that still folds its skin gives way too.
const POINTS_HELD_ROUNDS: usize = 100;

/// At most this many rounds per frame and pass.
const GUARD_ROUNDS: usize = 400;

/// Rounds without fewer strained triangles after which the feature points give way too.
const STALL_ROUNDS: usize = 3;

/// Passes of the seams' relaxation ([`super::seams`]) and the guard after it: each pass
/// relaxes the seams where the guard moved in the pass before.
const SEAM_PASSES: usize = 3;

/// The face's triangles on the body mesh, bound once.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct FoldGuard {
    /// Rest positions of the body.
    positions: Vec<Vec3>,
    /// The vertices guarded: the face region and every vertex a zone reaches (body-mesh
    /// indices).
    vertices: Vec<u32>,
    /// The triangles with all three corners guarded, and their rest shapes.
    triangles: Vec<[u32; 3]>,
    rest: Vec<RestTriangle>,
    /// Per body vertex `v`: the face triangles it belongs to,
    /// `vertex_triangles[tri_start[v]..tri_start[v + 1]]`.
    tri_start: Vec<u32>,
    vertex_triangles: Vec<u32>,
    /// Per body vertex: its skin weight on the jaw joint.
    jaw_weight: Vec<f32>,
    /// Per body vertex: a feature point, held while the skin around it can give way.
    point: Vec<bool>,
    /// The band around the region borders, relaxed last.
    seams: Option<Seams>,
}

/// What the strain check of one face triangle needs of its rest shape, computed once and kept
/// together: the check then gathers only the three corners' displacements.
#[derive(Debug, Clone, Copy, PartialEq)]
struct RestTriangle {
    /// The corners' rest positions.
    corners: [Vec3A; 3],
    /// The unit normal.
    normal: Vec3A,
    /// Per edge (0→1, 1→2, 2→0): the shortest and the longest squared length
    /// [`STRETCH_LIMITS`] let pass.
    shortest: [f32; 3],
    longest: [f32; 3],
}

impl RestTriangle {
    fn new(p: [Vec3; 3]) -> RestTriangle {
        let lengths = [
            p[0].distance_squared(p[1]),
            p[1].distance_squared(p[2]),
            p[2].distance_squared(p[0]),
        ];
        let (short, long) = (
            STRETCH_LIMITS.0 * STRETCH_LIMITS.0,
            STRETCH_LIMITS.1 * STRETCH_LIMITS.1,
        );
        RestTriangle {
            corners: p.map(Vec3A::from),
            normal: Vec3A::from((p[1] - p[0]).cross(p[2] - p[0]).normalize()),
            shortest: lengths.map(|r| short * r),
            longest: lengths.map(|r| long * r),
        }
    }
}

/// Per-frame buffers of [`FoldGuard`], kept between frames.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct FoldScratch {
    /// Per body vertex: offset plus the jaw's displacement.
    total: Vec<Vec3A>,
    /// Per body vertex: moved this round.
    moved: Vec<bool>,
    /// Per face triangle: queued for the next look.
    queued: Vec<bool>,
    active: Vec<u32>,
    /// The triangles queued for a look, at its start: it is as long as every face triangle
    /// and one more, since a round writes each triangle it meets before knowing it is new.
    next: Vec<u32>,
    touched: Vec<u32>,
    /// Per body vertex: moved in any round; and the list of those.
    changed: Vec<bool>,
    changed_list: Vec<u32>,
    /// Per body vertex: moved by the guard in this pass; and the list of those.
    in_pass: Vec<bool>,
    pass_list: Vec<u32>,
    seam: SeamScratch,
}

impl FoldGuard {
    /// Binds the face of the body mesh: its rest `positions`, the `face` region's vertices,
    /// the mesh's `triangles` (those with a corner off the face are left out) and every
    /// vertex's skin weight on the jaw.
    pub(super) fn new(
        positions: &[Vec3],
        face: &[u32],
        triangles: impl Iterator<Item = [u32; 3]>,
        points: &[u32],
        jaw_weight: Vec<f32>,
    ) -> FoldGuard {
        let n = positions.len();
        let mut point = vec![false; n];
        for &v in points {
            if let Some(x) = point.get_mut(v as usize) {
                *x = true;
            }
        }
        let mut in_face = vec![false; n];
        for &v in face {
            if let Some(x) = in_face.get_mut(v as usize) {
                *x = true;
            }
        }
        let vertices: Vec<u32> = (0..n as u32).filter(|&v| in_face[v as usize]).collect();
        let triangles: Vec<[u32; 3]> = triangles
            .filter(|t| t.iter().all(|&v| in_face.get(v as usize) == Some(&true)))
            .collect();
        let triangles: Vec<[u32; 3]> = triangles
            .into_iter()
            .filter(|t| {
                let p = |k: usize| positions[t[k] as usize];
                (p(1) - p(0)).cross(p(2) - p(0)).length_squared() > 0.0
            })
            .collect();
        // In vertex order, so that a scan walks the vertex buffers forward.
        let mut triangles = triangles;
        triangles.sort_unstable_by_key(|t| *t.iter().min().unwrap_or(&0));
        let rest = triangles
            .iter()
            .map(|t| RestTriangle::new(t.map(|v| positions[v as usize])))
            .collect();
        let mut count = vec![0u32; n + 1];
        for t in &triangles {
            for &v in t {
                count[v as usize + 1] += 1;
            }
        }
        for v in 0..n {
            count[v + 1] += count[v];
        }
        let tri_start = count.clone();
        let mut fill = count;
        let mut vertex_triangles = vec![0u32; triangles.len() * 3];
        for (k, t) in triangles.iter().enumerate() {
            for &v in t {
                vertex_triangles[fill[v as usize] as usize] = k as u32;
                fill[v as usize] += 1;
            }
        }
        FoldGuard {
            positions: positions.to_vec(),
            vertices,
            triangles,
            rest,
            tri_start,
            vertex_triangles,
            jaw_weight,
            point,
            seams: None,
        }
    }

    /// The same guard, ending every frame with the relaxation of `seams`.
    pub(super) fn with_seams(self, seams: Seams) -> FoldGuard {
        FoldGuard {
            seams: Some(seams),
            ..self
        }
    }

    /// Per body vertex: whether it is a feature point.
    pub(super) fn points(&self) -> &[bool] {
        &self.point
    }

    /// Per body vertex: whether the guard moves it.
    pub(super) fn guarded(&self) -> Vec<bool> {
        let mut g = vec![false; self.positions.len()];
        for &v in &self.vertices {
            g[v as usize] = true;
        }
        g
    }

    /// Unfolds the body's rest-frame `offsets` in place (see the module's doc), with the jaw's
    /// rigid motion `jaw` (rest frame) counted in the strain.
    pub(super) fn apply(&self, offsets: &mut [Vec3], jaw: Mat4, s: &mut FoldScratch) {
        if offsets.len() != self.positions.len() || self.triangles.is_empty() {
            return;
        }
        self.totals(offsets, jaw, s);
        let n = self.positions.len();
        s.moved.resize(n, false);
        s.changed.resize(n, false);
        s.in_pass.resize(n, false);
        s.queued.resize(self.triangles.len(), false);
        if let Some(seams) = &self.seams {
            seams.relax(
                &mut s.total,
                |total, v| total[v] != Vec3A::ZERO,
                Changes {
                    flags: &mut s.changed,
                    list: &mut s.changed_list,
                    relaxed: &mut s.touched,
                },
                None,
                &mut s.seam,
            );
        }
        s.active.clear();
        s.active.extend(
            (0..self.triangles.len() as u32).filter(|&k| self.strained(&s.total, k as usize)),
        );
        self.unfold(s);
        for _ in 1..SEAM_PASSES {
            let Some(seams) = &self.seams else { break };
            if s.pass_list.is_empty() {
                break;
            }
            seams.relax(
                &mut s.total,
                |_, v| s.in_pass[v],
                Changes {
                    flags: &mut s.changed,
                    list: &mut s.changed_list,
                    relaxed: &mut s.touched,
                },
                None,
                &mut s.seam,
            );
            for &v in &s.pass_list {
                s.in_pass[v as usize] = false;
            }
            s.pass_list.clear();
            self.queue_around_moved(s);
            self.unfold(s);
        }
        // Last, the seams where the guard moved once more, each chunk kept only where it
        // strains nothing.
        if let Some(seams) = &self.seams
            && !s.pass_list.is_empty()
        {
            let unstrained = |total: &[Vec3A], verts: &[u32]| {
                verts.iter().all(|&v| {
                    let r = self.tri_start[v as usize] as usize
                        ..self.tri_start[v as usize + 1] as usize;
                    self.vertex_triangles[r]
                        .iter()
                        .all(|&k| !self.strained(total, k as usize))
                })
            };
            seams.relax(
                &mut s.total,
                |_, v| s.in_pass[v],
                Changes {
                    flags: &mut s.changed,
                    list: &mut s.changed_list,
                    relaxed: &mut s.touched,
                },
                Some(&unstrained),
                &mut s.seam,
            );
        }
        for &v in &s.pass_list {
            s.in_pass[v as usize] = false;
        }
        s.pass_list.clear();
        self.write_back(offsets, jaw, s);
    }

    /// Relaxes the strained triangles of `s.active` and those around what moved, round after
    /// round, until none is strained. Feature points are held until the strained set stops
    /// shrinking for [`STALL_ROUNDS`] rounds (at most [`POINTS_HELD_ROUNDS`]).
    fn unfold(&self, s: &mut FoldScratch) {
        let (mut fewest, mut stalled) = (usize::MAX, 0);
        let mut hold = true;
        for round in 0..GUARD_ROUNDS {
            if s.active.is_empty() {
                break;
            }
            if s.active.len() < fewest {
                (fewest, stalled) = (s.active.len(), 0);
            } else {
                stalled += 1;
            }
            hold &= round < POINTS_HELD_ROUNDS && stalled < STALL_ROUNDS;
            self.relax_active(s, hold);
            for &v in &s.touched {
                mark(&mut s.in_pass, &mut s.pass_list, v);
            }
            self.queue_around_moved(s);
        }
    }

    /// Offsets plus what the jaw adds under linear-blend skinning (its rigid motion of the
    /// offset position, by the vertex's jaw weight).
    fn totals(&self, offsets: &[Vec3], jaw: Mat4, s: &mut FoldScratch) {
        s.total.clear();
        s.total.extend(offsets.iter().map(|o| Vec3A::from(*o)));
        if jaw == Mat4::IDENTITY {
            return;
        }
        for &v in &self.vertices {
            let w = self.jaw_weight[v as usize];
            if w > 0.0 {
                let p = self.positions[v as usize] + offsets[v as usize];
                s.total[v as usize] += Vec3A::from((jaw.transform_point3(p) - p) * w);
            }
        }
    }

    /// Whether face triangle `k` is folded, crushed or torn under the displacements `total`.
    /// Past the test for a triangle moved as a whole, without branches on the data: about
    /// half of what a round looks at is strained, which no predictor guesses.
    #[inline(always)]
    fn strained(&self, total: &[Vec3A], k: usize) -> bool {
        let t = self.triangles[k];
        let d = t.map(|v| total[v as usize]);
        if d[0] == d[1] && d[1] == d[2] {
            return false; // moved as a whole (most of a face at rest or moved as one)
        }
        let r = &self.rest[k];
        let (a, b, c) = (
            r.corners[0] + d[0],
            r.corners[1] + d[1],
            r.corners[2] + d[2],
        );
        let (e0, e1, e2) = (b - a, c - b, a - c);
        let n1 = e0.cross(-e2);
        let along = r.normal.dot(n1);
        let turned = (along <= 0.0)
            | (along * along < TURN_LIMIT_COS * TURN_LIMIT_COS * n1.length_squared());
        let mut stretched = false;
        for ((e, short), long) in [e0, e1, e2].iter().zip(r.shortest).zip(r.longest) {
            let l = e.length_squared();
            stretched |= (l < short) | (l > long);
        }
        turned | stretched
    }

    /// One round: each strained triangle's vertices move towards their mean displacement
    /// (Gauss–Seidel: a vertex shared by two strained triangles sees the first move).
    fn relax_active(&self, s: &mut FoldScratch, hold_points: bool) {
        s.touched.clear();
        for &k in &s.active {
            let t = self.triangles[k as usize];
            let held = t.map(|v| hold_points && self.point[v as usize]);
            let free = held.iter().filter(|&&h| !h).count();
            if free == 0 {
                continue;
            }
            let d = t.map(|v| s.total[v as usize]);
            let mean = (d[0] + d[1] + d[2]) / 3.0;
            // A held point's share of the pull goes to the other corners.
            let carried = (0..3)
                .filter(|&i| held[i])
                .map(|i| (mean - d[i]) * PULL)
                .sum::<Vec3A>()
                / free as f32;
            for i in (0..3).filter(|&i| !held[i]) {
                let v = t[i];
                s.total[v as usize] += (mean - d[i]) * PULL - carried;
                mark(&mut s.moved, &mut s.touched, v);
                mark(&mut s.changed, &mut s.changed_list, v);
            }
        }
    }

    /// The offsets that give the moved vertices their new total displacements under the jaw:
    /// a vertex of jaw weight `w` lands at `(1 − w)(p + o) + w J(p + o)`, so
    /// `p + o = ((1 − w) I + w R)⁻¹ (p + total − w t)` for `J = (R, t)`.
    fn write_back(&self, offsets: &mut [Vec3], jaw: Mat4, s: &mut FoldScratch) {
        let rotation = glam::Mat3::from_mat4(jaw);
        let shift = jaw.w_axis.truncate();
        for &v in &s.changed_list {
            let i = v as usize;
            s.changed[i] = false;
            let (p, total, w) = (
                self.positions[i],
                Vec3::from(s.total[i]),
                self.jaw_weight[i],
            );
            offsets[i] = if jaw == Mat4::IDENTITY || w <= 0.0 {
                total
            } else {
                let blend = glam::Mat3::IDENTITY * (1.0 - w) + rotation * w;
                blend.inverse() * (p + total - shift * w) - p
            };
        }
        s.changed_list.clear();
    }

    /// The next round's triangles: those around what moved that are (still) strained.
    fn queue_around_moved(&self, s: &mut FoldScratch) {
        // Without branches on the data (whether a triangle was queued already is a coin
        // toss): every triangle around a moved vertex is written, and kept when it is new
        // (`next` holds every triangle once, and one more written over).
        s.next.resize(self.triangles.len() + 1, 0);
        let mut queued = 0;
        for &v in &s.touched {
            s.moved[v as usize] = false;
            let range =
                self.tri_start[v as usize] as usize..self.tri_start[v as usize + 1] as usize;
            for &k in &self.vertex_triangles[range] {
                let seen = std::mem::replace(&mut s.queued[k as usize], true);
                s.next[queued] = k;
                queued += usize::from(!seen);
            }
        }
        s.active.clear();
        for &k in &s.next[..queued] {
            s.queued[k as usize] = false;
            if self.strained(&s.total, k as usize) {
                s.active.push(k);
            }
        }
    }
}

/// Flags vertex `v` and lists it when it was not flagged yet, without a branch on the flag
/// (whether a corner of a strained triangle was met before is a coin toss).
#[inline]
fn mark(flags: &mut [bool], list: &mut Vec<u32>, v: u32) {
    let seen = std::mem::replace(&mut flags[v as usize], true);
    list.push(v);
    list.truncate(list.len() - usize::from(seen));
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A strip of two triangles in the xy plane, (0,0) (1,0) (0,1) (1,1).
    fn strip() -> FoldGuard {
        let positions = vec![
            Vec3::new(0.0, 0.0, 0.0),
            Vec3::new(1.0, 0.0, 0.0),
            Vec3::new(0.0, 1.0, 0.0),
            Vec3::new(1.0, 1.0, 0.0),
        ];
        FoldGuard::new(
            &positions,
            &[0, 1, 2, 3],
            [[0, 1, 2], [1, 3, 2]].into_iter(),
            &[],
            vec![0.0; 4],
        )
    }

    #[test]
    fn a_gentle_frame_is_left_exactly_as_it_is() {
        let g = strip();
        let mut offsets = vec![Vec3::ZERO, Vec3::new(0.0, 0.2, 0.0), Vec3::ZERO, Vec3::ZERO];
        let before = offsets.clone();
        g.apply(&mut offsets, Mat4::IDENTITY, &mut FoldScratch::default());
        assert_eq!(offsets, before);
    }

    #[test]
    fn a_vertex_pulled_across_its_neighbours_is_unfolded() {
        let g = strip();
        // Vertex 3 dragged to (-0.5, -0.5): both triangles fold over.
        let mut offsets = vec![
            Vec3::ZERO,
            Vec3::ZERO,
            Vec3::ZERO,
            Vec3::new(-1.5, -1.5, 0.0),
        ];
        let mut s = FoldScratch::default();
        g.totals(&offsets, Mat4::IDENTITY, &mut s);
        assert!(g.strained(&s.total, 1));
        g.apply(&mut offsets, Mat4::IDENTITY, &mut s);
        g.totals(&offsets, Mat4::IDENTITY, &mut s);
        assert!((0..2).all(|k| !g.strained(&s.total, k)), "{offsets:?}");
        // It still moves in the direction it was pulled.
        assert!(offsets[3].x < -0.1 && offsets[3].y < -0.1, "{offsets:?}");
    }

    #[test]
    fn the_jaw_counts_in_the_strain() {
        let positions = vec![
            Vec3::new(0.0, 0.0, 0.0),
            Vec3::new(1.0, 0.0, 0.0),
            Vec3::new(0.0, 1.0, 0.0),
        ];
        let g = FoldGuard::new(
            &positions,
            &[0, 1, 2],
            [[0, 1, 2]].into_iter(),
            &[],
            vec![0.0, 0.0, 1.0],
        );
        // The jaw drops vertex 2 by 1.5: the triangle turns over unless the guard acts.
        let jaw = Mat4::from_translation(Vec3::new(0.0, -1.5, 0.0));
        let mut offsets = vec![Vec3::ZERO; 3];
        let mut s = FoldScratch::default();
        g.totals(&offsets, jaw, &mut s);
        assert!(g.strained(&s.total, 0));
        g.apply(&mut offsets, jaw, &mut s);
        g.totals(&offsets, jaw, &mut s);
        assert!(!g.strained(&s.total, 0), "{offsets:?}");
    }
}

//! [`Seams`]: the band around the face's region borders (the `face` region and the eyelids),
//! where the displacement field is relaxed so that it crosses each border with no step
//! (`docs/AVATAR.md`, "Deformation near region borders", step 6).
//!
//! The zones fade at the borders and the fold guard unfolds what strong values fold, but
//! neither knows that the mesh's edges are of very different lengths on either side of a
//! border (the lids' dense rows, the long edges of the eye's socket behind them): a field that
//! is smooth in distance still changes most over one long edge across the border. The
//! vertices within [`BAND_INSIDE`] edges inside and [`BAND_OUTSIDE`] edges outside a border
//! are relaxed towards the weighted mean of their neighbours' displacements (Gauss–Seidel,
//! [`SEAM_ROUNDS`] rounds), the vertices around the band and the feature points held. Edges
//! across a border weigh [`SEAM_STIFFNESS`] times an edge beside it, so that the border is
//! the stiffest part of the band: the change of the field is taken by the edges on either
//! side of the border, which it crosses at a smaller slope.
//!
//! The band is cut into chunks of neighbouring vertices; a frame relaxes only the chunks
//! where something moves (and their neighbouring chunks), so a frame that moves nothing near
//! a border costs one look at the band.

use glam::Vec3A;

/// Edges inside a region's border that the band reaches (the lids are 3–5 edges deep; their
/// margin stays where the lid's turn puts it).
const BAND_INSIDE: usize = 1;

/// Edges outside a region's border that the band reaches.
const BAND_OUTSIDE: usize = 2;

/// Weight of an edge across a border, against 1 for the others.
const SEAM_STIFFNESS: f32 = 6.0;

/// Relaxation rounds per chunk and pass.
const SEAM_ROUNDS: usize = 8;

/// The most vertices in one chunk of the band.
const CHUNK: usize = 48;

/// Where [`Seams::relax`] records what it changed.
pub(super) struct Changes<'a> {
    /// Per body vertex: changed by this frame's guard or seams.
    pub flags: &'a mut [bool],
    /// The vertices flagged, each once.
    pub list: &'a mut Vec<u32>,
    /// Every vertex relaxed by this call (cleared first).
    pub relaxed: &'a mut Vec<u32>,
}

/// Whether a chunk's relaxed displacements may stay, given them (per body vertex) and the
/// chunk's vertices.
pub(super) type Accept<'a> = &'a dyn Fn(&[Vec3A], &[u32]) -> bool;

/// The band's vertices and their weighted neighbourhoods, bound once.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct Seams {
    /// The band's vertices (body-mesh indices), chunk after chunk.
    free: Vec<u32>,
    /// Per band vertex `k` (its index in `free`): its neighbours `nbr[start[k]..start[k + 1]]`,
    /// with weights that sum to 1.
    start: Vec<u32>,
    nbr: Vec<u32>,
    weight: Vec<f32>,
    /// Chunk `c` is `free[chunk_start[c]..chunk_start[c + 1]]`.
    chunk_start: Vec<u32>,
    /// Chunk `c`'s neighbouring chunks: `chunk_nbr[chunk_nbr_start[c]..chunk_nbr_start[c + 1]]`.
    chunk_nbr_start: Vec<u32>,
    chunk_nbr: Vec<u32>,
    /// Chunk `c`'s vertices and their neighbours, each once (body-mesh indices):
    /// `watch[watch_start[c]..watch_start[c + 1]]`, what decides whether it is relaxed.
    watch_start: Vec<u32>,
    watch: Vec<u32>,
}

/// Per-frame buffers of [`Seams`].
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SeamScratch {
    /// Per chunk: relaxed this pass.
    relax: Vec<bool>,
    /// A chunk's displacements before it was relaxed.
    kept: Vec<Vec3A>,
}

impl Seams {
    /// Binds the band around the borders of `regions` (body-mesh vertex lists) on a mesh of
    /// vertex `neighbours`; only vertices where `movable` is true and `held` is false are
    /// relaxed.
    pub(super) fn new(
        neighbours: &[Vec<u32>],
        regions: &[&[u32]],
        movable: &[bool],
        held: &[bool],
    ) -> Seams {
        let n = neighbours.len();
        let mut in_band = vec![false; n];
        // Per vertex, a bit per region it belongs to: an edge whose ends differ crosses a
        // border.
        let mut member = vec![0u8; n];
        for (r, list) in regions.iter().enumerate().take(8) {
            let mut inside = vec![false; n];
            for &v in *list {
                if let Some(x) = inside.get_mut(v as usize) {
                    *x = true;
                    member[v as usize] |= 1 << r;
                }
            }
            for (side, reach) in [(true, BAND_INSIDE), (false, BAND_OUTSIDE)] {
                mark_band(neighbours, &inside, side, reach, &mut in_band);
            }
        }
        let ok =
            |v: usize| in_band[v] && movable.get(v) == Some(&true) && held.get(v) != Some(&true);
        let (free, chunk_start) = chunks(neighbours, &ok);
        let mut chunk_of = vec![u32::MAX; n];
        for c in 0..chunk_start.len() - 1 {
            for &v in &free[chunk_start[c] as usize..chunk_start[c + 1] as usize] {
                chunk_of[v as usize] = c as u32;
            }
        }
        let mut start = vec![0u32];
        let mut nbr = Vec::new();
        let mut weight = Vec::new();
        let mut chunk_nbr_start = vec![0u32];
        let mut chunk_nbr = Vec::new();
        let mut watch_start = vec![0u32];
        let mut watch = Vec::new();
        for c in 0..chunk_start.len() - 1 {
            let mut adjacent: Vec<u32> = Vec::new();
            let mut seen: Vec<u32> = Vec::new();
            for &v in &free[chunk_start[c] as usize..chunk_start[c + 1] as usize] {
                let ns = &neighbours[v as usize];
                let w: Vec<f32> = ns
                    .iter()
                    .map(|&u| {
                        if member[u as usize] != member[v as usize] {
                            SEAM_STIFFNESS
                        } else {
                            1.0
                        }
                    })
                    .collect();
                let sum: f32 = w.iter().sum();
                if sum > 0.0 {
                    nbr.extend_from_slice(ns);
                    weight.extend(w.iter().map(|x| x / sum));
                }
                start.push(nbr.len() as u32);
                seen.push(v);
                seen.extend_from_slice(ns);
                adjacent.extend(
                    ns.iter()
                        .map(|&u| chunk_of[u as usize])
                        .filter(|&o| o != u32::MAX && o != c as u32),
                );
            }
            adjacent.sort_unstable();
            adjacent.dedup();
            chunk_nbr.extend(adjacent);
            chunk_nbr_start.push(chunk_nbr.len() as u32);
            seen.sort_unstable();
            seen.dedup();
            watch.extend(seen);
            watch_start.push(watch.len() as u32);
        }
        Seams {
            free,
            start,
            nbr,
            weight,
            chunk_start,
            chunk_nbr_start,
            chunk_nbr,
            watch_start,
            watch,
        }
    }

    /// Relaxes the band's displacements `total` (per body vertex) in place, in the chunks
    /// where `moving` is true for a vertex of the chunk or a neighbour of one (and in their
    /// neighbouring chunks). A chunk whose relaxed displacements `accept` refuses is put back
    /// as it was. What it changes goes to `changes`.
    pub(super) fn relax(
        &self,
        total: &mut [Vec3A],
        moving: impl Fn(&[Vec3A], usize) -> bool,
        changes: Changes<'_>,
        accept: Option<Accept<'_>>,
        s: &mut SeamScratch,
    ) {
        let Changes {
            flags: changed,
            list: changed_list,
            relaxed,
        } = changes;
        relaxed.clear();
        if total.len() != changed.len() {
            return;
        }
        let chunks = self.chunk_start.len() - 1;
        s.relax.clear();
        s.relax.resize(chunks, false);
        for c in 0..chunks {
            let watched = self.watch_start[c] as usize..self.watch_start[c + 1] as usize;
            let lively = self.watch[watched]
                .iter()
                .any(|&v| moving(total, v as usize));
            if lively {
                s.relax[c] = true;
                let r = self.chunk_nbr_start[c] as usize..self.chunk_nbr_start[c + 1] as usize;
                for &o in &self.chunk_nbr[r] {
                    s.relax[o as usize] = true;
                }
            }
        }
        for c in (0..chunks).filter(|&c| s.relax[c]) {
            let verts = &self.free[self.vertices(c)];
            if accept.is_some() {
                s.kept.clear();
                s.kept.extend(verts.iter().map(|&v| total[v as usize]));
            }
            for _ in 0..SEAM_ROUNDS {
                for k in self.vertices(c) {
                    let r = self.start[k] as usize..self.start[k + 1] as usize;
                    let mean = self.nbr[r.clone()]
                        .iter()
                        .zip(&self.weight[r])
                        .map(|(&u, &w)| total[u as usize] * w)
                        .sum::<Vec3A>();
                    total[self.free[k] as usize] = mean;
                }
            }
            if let Some(ok) = accept
                && !ok(total, verts)
            {
                for (&v, &x) in verts.iter().zip(&s.kept) {
                    total[v as usize] = x;
                }
                continue;
            }
            for k in self.vertices(c) {
                let v = self.free[k];
                relaxed.push(v);
                if !std::mem::replace(&mut changed[v as usize], true) {
                    changed_list.push(v);
                }
            }
        }
    }

    /// The band indices of chunk `c`.
    fn vertices(&self, c: usize) -> std::ops::Range<usize> {
        self.chunk_start[c] as usize..self.chunk_start[c + 1] as usize
    }
}

/// Marks in `band` the vertices on the `side` of a region (`inside`: true inside) within
/// `reach` edges of its border.
fn mark_band(
    neighbours: &[Vec<u32>],
    inside: &[bool],
    side: bool,
    reach: usize,
    band: &mut [bool],
) {
    let n = neighbours.len();
    let mut front: Vec<u32> = (0..n as u32)
        .filter(|&v| {
            inside[v as usize] == side
                && neighbours[v as usize]
                    .iter()
                    .any(|&u| inside[u as usize] != side)
        })
        .collect();
    let mut seen = vec![false; n];
    for &v in &front {
        seen[v as usize] = true;
    }
    for _ in 0..reach {
        let mut next = Vec::new();
        for &v in &front {
            band[v as usize] = true;
            for &u in &neighbours[v as usize] {
                if inside[u as usize] == side && !seen[u as usize] {
                    seen[u as usize] = true;
                    next.push(u);
                }
            }
        }
        front = next;
    }
}

/// The vertices where `ok` holds, cut into chunks of at most [`CHUNK`] neighbouring vertices
/// (breadth first along the mesh's edges): the vertices chunk after chunk, and where each
/// chunk starts (with the end last).
fn chunks(neighbours: &[Vec<u32>], ok: &dyn Fn(usize) -> bool) -> (Vec<u32>, Vec<u32>) {
    let n = neighbours.len();
    let mut taken = vec![false; n];
    let mut free = Vec::new();
    let mut start = vec![0u32];
    // Vertices a full chunk left on its front: they seed the next chunks, so that chunks stay
    // next to each other.
    let mut pending: Vec<u32> = Vec::new();
    let mut scan = 0;
    loop {
        let seed = match pending.pop() {
            Some(p) if taken[p as usize] => continue,
            Some(p) => p as usize,
            None => {
                while scan < n && (taken[scan] || !ok(scan)) {
                    scan += 1;
                }
                if scan == n {
                    break;
                }
                scan
            }
        };
        let mut queue = std::collections::VecDeque::from([seed as u32]);
        taken[seed] = true;
        let mut size = 0;
        while let Some(v) = queue.pop_front() {
            if size == CHUNK {
                for u in std::iter::once(v).chain(queue.drain(..)) {
                    taken[u as usize] = false;
                    pending.push(u);
                }
                break;
            }
            free.push(v);
            size += 1;
            for &u in &neighbours[v as usize] {
                if !taken[u as usize] && ok(u as usize) {
                    taken[u as usize] = true;
                    queue.push_back(u);
                }
            }
        }
        start.push(free.len() as u32);
    }
    (free, start)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A chain 0–1–…–7 whose first four vertices are the region.
    fn chain() -> (Vec<Vec<u32>>, Vec<u32>) {
        let n = 8u32;
        let neighbours = (0..n)
            .map(|v| {
                [v.wrapping_sub(1), v + 1]
                    .into_iter()
                    .filter(|&u| u < n)
                    .collect()
            })
            .collect();
        (neighbours, vec![0, 1, 2, 3])
    }

    fn relax(seams: &Seams, total: &mut [Vec3A]) -> Vec<u32> {
        let (mut flags, mut list, mut relaxed) = (vec![false; total.len()], vec![], vec![]);
        seams.relax(
            total,
            |t, v| t[v] != Vec3A::ZERO,
            Changes {
                flags: &mut flags,
                list: &mut list,
                relaxed: &mut relaxed,
            },
            None,
            &mut SeamScratch::default(),
        );
        list
    }

    #[test]
    fn a_step_at_the_border_is_spread_beside_it() {
        let (nb, region) = chain();
        let seams = Seams::new(&nb, &[&region], &[true; 8], &[false; 8]);
        // The region moves as one, the rest stays: the whole step lies across the border.
        let mut total: Vec<Vec3A> = (0..8)
            .map(|v| Vec3A::X * f32::from(u8::from(v < 4)))
            .collect();
        let changed = relax(&seams, &mut total);
        assert_eq!(changed, vec![3, 4, 5], "the band: one inside, two outside");
        let step = |a: usize, b: usize| total[a].distance(total[b]);
        assert!(
            step(3, 4) < step(2, 3) && step(3, 4) < step(4, 5),
            "{total:?}"
        );
        // It still falls from the region's motion to rest, in order.
        assert!((1..8).all(|v| total[v].x <= total[v - 1].x), "{total:?}");
    }

    #[test]
    fn a_band_where_nothing_moves_is_left_alone() {
        let (nb, region) = chain();
        let seams = Seams::new(&nb, &[&region], &[true; 8], &[false; 8]);
        let mut total = vec![Vec3A::ZERO; 8];
        total[0] = Vec3A::Y; // far from the band: its chunk's neighbours do not move
        let before = total.clone();
        let mut held = [false; 8];
        held[3] = true;
        let held_seams = Seams::new(&nb, &[&region], &[true; 8], &held);
        assert!(
            !held_seams.free.contains(&3),
            "a held vertex is not relaxed"
        );
        relax(&seams, &mut total);
        assert_eq!(total, before);
    }
}

//! A reduced level of detail of a mesh: fewer triangles over the same vertices, for views in
//! which the mesh is small on screen.
//!
//! The triangles come from meshoptimizer's edge-collapse simplifier (quadric error metric),
//! which keeps a subset of the original vertices. So the reduced mesh shares the vertex buffer,
//! the skin weights and the per-frame vertex offsets (the face deformation) of the full one:
//! only an index list is added. Borders are locked, so primitives that meet along an edge (two
//! materials of one surface) stay closed, and so are the vertices on either side of an edge where
//! the vertex colour changes (a painted brow, lip or hairline keeps its outline).
//!
//! [`Reduction::error`] is the simplifier's estimate of the largest distance between the two
//! surfaces, in the mesh's units (metres): a caller turns it into pixels for its camera and
//! draws the reduced mesh only where that is below what the eye can see.

use super::mesh::MeshData;

/// Aim for this fraction of the triangles.
pub const TARGET_RATIO: f32 = 0.25;

/// Never deviate more than this from the full surface (metres).
pub const MAX_ERROR: f32 = 0.004;

/// Primitives with fewer triangles are kept whole: reducing them saves little.
pub const MIN_TRIANGLES: usize = 256;

/// An edge whose ends' colours differ by more than this in a channel is an outline of the
/// paint: its vertices are locked.
pub const COLOUR_EDGE: f32 = 0.08;

/// Vertices on a colour outline (none when the mesh has no vertex colours).
#[cfg(not(target_arch = "wasm32"))]
fn colour_locks(data: &MeshData) -> Vec<bool> {
    let mut lock = vec![false; data.positions.len()];
    if data.colors.is_empty() {
        return lock;
    }
    for p in &data.primitives {
        for t in p.indices.chunks_exact(3) {
            for k in 0..3 {
                let (a, b) = (t[k] as usize, t[(k + 1) % 3] as usize);
                let (ca, cb) = (data.colors[a], data.colors[b]);
                if (0..3).any(|c| (ca[c] - cb[c]).abs() > COLOUR_EDGE) {
                    lock[a] = true;
                    lock[b] = true;
                }
            }
        }
    }
    lock
}

/// The reduced index lists of a [`MeshData`], one per primitive, in the same order.
#[derive(Clone, Debug, PartialEq)]
pub struct Reduction {
    /// Triangle lists over the mesh's vertices.
    pub primitives: Vec<Vec<u32>>,
    /// Largest deviation from the full surface over all primitives (metres, the simplifier's
    /// estimate).
    pub error: f32,
}

impl Reduction {
    /// Triangles in all primitives.
    pub fn triangle_count(&self) -> usize {
        self.primitives.iter().map(|p| p.len() / 3).sum()
    }
}

/// Reduces `data` (validated) to about [`TARGET_RATIO`] of its triangles within [`MAX_ERROR`].
/// `None` when that removes less than a quarter of the triangles: drawing the full mesh then
/// costs about the same.
///
/// In a web build there is no meshoptimizer (a C++ library, which `wasm32-unknown-unknown` has
/// no C++ standard library for): [`reduce`] gives `None` there, and moving views draw the full
/// meshes, as on a GPU they cost little more.
#[cfg(not(target_arch = "wasm32"))]
pub fn reduce(data: &MeshData) -> Option<Reduction> {
    let bytes: &[u8] = bytemuck::cast_slice(&data.positions);
    let vertices = meshopt::VertexDataAdapter::new(bytes, size_of::<[f32; 3]>(), 0).ok()?;
    let locks = colour_locks(data);
    let mut error = 0.0f32;
    let primitives: Vec<Vec<u32>> = data
        .primitives
        .iter()
        .map(|p| {
            let triangles = p.indices.len() / 3;
            if triangles < MIN_TRIANGLES {
                return p.indices.clone();
            }
            let target = ((triangles as f32 * TARGET_RATIO) as usize).max(1) * 3;
            let mut e = 0.0f32;
            let reduced = meshopt::simplify_with_locks(
                &p.indices,
                &vertices,
                &locks,
                target,
                MAX_ERROR,
                meshopt::SimplifyOptions::LockBorder | meshopt::SimplifyOptions::ErrorAbsolute,
                Some(&mut e),
            );
            error = error.max(e);
            reduced
        })
        .collect();
    let full: usize = data.primitives.iter().map(|p| p.indices.len() / 3).sum();
    let reduction = Reduction { primitives, error };
    (reduction.triangle_count() * 4 <= full * 3).then_some(reduction)
}

/// No reduced meshes in a web build (see the native [`reduce`]).
#[cfg(target_arch = "wasm32")]
pub fn reduce(_data: &MeshData) -> Option<Reduction> {
    None
}

/// `data` and `r` with the vertices renumbered so that those the reduction uses come first
/// (in the order it first uses them), then the rest; and the new order (new index → old).
///
/// The reduced triangles then draw from one compact range of the vertex buffer. llvmpipe
/// shades the vertices of an indexed draw over the range its indices span, so without this a
/// reduced mesh paid for the vertices of the full one (0.8 ms of the 3D view's 7 ms).
pub(crate) fn reduced_first(data: &MeshData, r: &Reduction) -> (MeshData, Reduction, Vec<u32>) {
    let n = data.positions.len();
    let mut remap = vec![u32::MAX; n];
    let mut order = Vec::with_capacity(n);
    let used = r.primitives.iter().flatten().copied();
    let full = data
        .primitives
        .iter()
        .flat_map(|p| p.indices.iter().copied());
    // Reduced triangles' vertices, then the full mesh's, then any no triangle uses.
    for old in used.chain(full).chain(0..n as u32) {
        if remap[old as usize] == u32::MAX {
            remap[old as usize] = order.len() as u32;
            order.push(old);
        }
    }
    let pick = |v: &[[f32; 3]]| order.iter().map(|&o| v[o as usize]).collect::<Vec<_>>();
    let renumber = |i: &[u32]| i.iter().map(|&o| remap[o as usize]).collect::<Vec<_>>();
    let out = MeshData {
        positions: pick(&data.positions),
        normals: pick(&data.normals),
        joints: if data.joints.is_empty() {
            Vec::new()
        } else {
            order.iter().map(|&o| data.joints[o as usize]).collect()
        },
        weights: if data.weights.is_empty() {
            Vec::new()
        } else {
            order.iter().map(|&o| data.weights[o as usize]).collect()
        },
        colors: if data.colors.is_empty() {
            Vec::new()
        } else {
            order.iter().map(|&o| data.colors[o as usize]).collect()
        },
        primitives: data
            .primitives
            .iter()
            .map(|p| super::mesh::Primitive {
                indices: renumber(&p.indices),
                base_color: p.base_color,
                roughness: p.roughness,
            })
            .collect(),
    };
    let reduced = Reduction {
        primitives: r.primitives.iter().map(|p| renumber(p)).collect(),
        error: r.error,
    };
    (out, reduced, order)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::Primitive;

    /// A unit UV sphere of `rings × segments` quads (two triangles each), counter-clockwise
    /// from outside, with its poles as single vertices.
    fn sphere(rings: u32, segments: u32) -> MeshData {
        let mut positions = vec![[0.0, 1.0, 0.0]];
        for r in 1..rings {
            let theta = std::f32::consts::PI * r as f32 / rings as f32;
            for s in 0..segments {
                let phi = std::f32::consts::TAU * s as f32 / segments as f32;
                positions.push([
                    theta.sin() * phi.cos(),
                    theta.cos(),
                    -theta.sin() * phi.sin(),
                ]);
            }
        }
        positions.push([0.0, -1.0, 0.0]);
        let south = positions.len() as u32 - 1;
        let at = |r: u32, s: u32| 1 + (r - 1) * segments + s % segments;
        let mut indices = Vec::new();
        for s in 0..segments {
            indices.extend([0, at(1, s), at(1, s + 1)]);
            indices.extend([south, at(rings - 1, s + 1), at(rings - 1, s)]);
        }
        for r in 1..rings - 1 {
            for s in 0..segments {
                let (a, b, c, d) = (at(r, s), at(r, s + 1), at(r + 1, s), at(r + 1, s + 1));
                indices.extend([a, c, d, a, d, b]);
            }
        }
        MeshData {
            normals: positions.clone(),
            positions,
            primitives: vec![Primitive {
                indices,
                base_color: [1.0; 4],
                roughness: 0.6,
            }],
            ..Default::default()
        }
    }

    #[test]
    fn a_fine_sphere_keeps_a_quarter_of_its_triangles_over_its_own_vertices() {
        let m = sphere(64, 128);
        m.validate().unwrap();
        let full = m.primitives[0].indices.len() / 3;
        let r = reduce(&m).expect("a fine sphere reduces");
        let kept = r.triangle_count();
        assert!(
            kept <= full / 4 + 3 && kept * 5 >= full,
            "{kept} of {full} triangles"
        );
        assert!(r.error > 0.0 && r.error <= MAX_ERROR, "error {}", r.error);
        let n = m.positions.len() as u32;
        assert!(r.primitives[0].iter().all(|&i| i < n));
        assert_eq!(r.primitives[0].len() % 3, 0);
        // Still a closed sphere: every edge is shared by exactly two triangles, once each way.
        let mut edges = std::collections::HashMap::new();
        for t in r.primitives[0].chunks(3) {
            for k in 0..3 {
                *edges.entry((t[k], t[(k + 1) % 3])).or_insert(0) += 1;
            }
        }
        for (&(a, b), &count) in &edges {
            assert_eq!(count, 1, "edge {a}-{b} used {count} times one way");
            assert_eq!(edges.get(&(b, a)), Some(&1), "edge {a}-{b} has no twin");
        }
    }

    #[test]
    fn a_painted_outline_keeps_its_vertices() {
        let mut m = sphere(64, 128);
        // A dark band 0.2 < y < 0.4 on white.
        m.colors = m
            .positions
            .iter()
            .map(|p| {
                if p[1] > 0.2 && p[1] < 0.4 {
                    [0.1, 0.1, 0.1, 1.0]
                } else {
                    [1.0; 4]
                }
            })
            .collect();
        m.validate().unwrap();
        let locks = colour_locks(&m);
        let locked = locks.iter().filter(|l| **l).count();
        // Two rings on each of the band's two edges.
        assert_eq!(locked, 4 * 128);
        let r = reduce(&m).expect("reduces");
        let kept: std::collections::HashSet<u32> = r.primitives[0].iter().copied().collect();
        for (v, l) in locks.iter().enumerate() {
            if *l {
                assert!(kept.contains(&(v as u32)), "outline vertex {v} collapsed");
            }
        }
        assert!(r.triangle_count() * 2 < m.primitives[0].indices.len() / 3);
    }

    #[test]
    fn renumbering_puts_the_reduced_vertices_first_and_keeps_every_triangle() {
        let m = sphere(64, 128);
        let r = reduce(&m).unwrap();
        let (m2, r2, order) = reduced_first(&m, &r);
        m2.validate().unwrap();
        // A permutation of all vertices.
        let mut sorted = order.clone();
        sorted.sort_unstable();
        assert_eq!(sorted, (0..m.positions.len() as u32).collect::<Vec<_>>());
        // The reduced triangles use exactly the first k vertices.
        let k = r2.primitives[0].iter().max().unwrap() + 1;
        let mut used: Vec<u32> = r2.primitives[0].clone();
        used.sort_unstable();
        used.dedup();
        assert_eq!(used.len() as u32, k);
        // Same triangles, same positions.
        let at = |mesh: &MeshData, i: u32| mesh.positions[i as usize];
        for (a, b) in r.primitives[0].iter().zip(&r2.primitives[0]) {
            assert_eq!(at(&m, *a), at(&m2, *b));
        }
        for (a, b) in m.primitives[0]
            .indices
            .iter()
            .zip(&m2.primitives[0].indices)
        {
            assert_eq!(at(&m, *a), at(&m2, *b));
            assert_eq!(m.normals[*a as usize], m2.normals[*b as usize]);
        }
        assert_eq!(r2.error, r.error);
    }

    #[test]
    fn coarse_meshes_and_small_primitives_are_not_reduced() {
        // 2 × 8 × 8 = 128 triangles: under MIN_TRIANGLES, kept whole, so no reduction at all.
        assert_eq!(reduce(&sphere(8, 8)), None);
        // A coarse sphere the error bound stops early: a 1 m sphere of 12 × 24 quads cannot
        // lose three quarters of its triangles within 4 mm.
        let m = sphere(12, 24);
        assert!(m.primitives[0].indices.len() / 3 >= MIN_TRIANGLES);
        assert_eq!(reduce(&m), None);
    }

    #[test]
    fn primitives_are_reduced_apart_and_stay_joined_along_their_border() {
        // The sphere's northern and southern halves as two materials.
        let mut m = sphere(64, 128);
        let all = std::mem::take(&mut m.primitives[0].indices);
        let (north, south): (Vec<[u32; 3]>, Vec<[u32; 3]>) = all
            .chunks(3)
            .map(|t| [t[0], t[1], t[2]])
            .partition(|t| t.iter().map(|&i| m.positions[i as usize][1]).sum::<f32>() > 0.0);
        m.primitives = [north, south]
            .into_iter()
            .map(|h| Primitive {
                indices: h.concat(),
                base_color: [1.0; 4],
                roughness: 0.6,
            })
            .collect();
        let r = reduce(&m).expect("reduces");
        assert_eq!(r.primitives.len(), 2);
        // The equator's vertices are on both halves' borders: locked, so all kept, and every
        // equator edge appears in both halves (no crack).
        let equator: Vec<u32> = (0..m.positions.len() as u32)
            .filter(|&i| m.positions[i as usize][1].abs() < 1e-6)
            .collect();
        assert_eq!(equator.len(), 128);
        let edges = |p: &Vec<u32>| {
            p.chunks(3)
                .flat_map(|t| {
                    (0..3).map(move |k| (t[k].min(t[(k + 1) % 3]), t[k].max(t[(k + 1) % 3])))
                })
                .filter(|(a, b)| equator.contains(a) && equator.contains(b))
                .collect::<std::collections::HashSet<_>>()
        };
        let (n, s) = (edges(&r.primitives[0]), edges(&r.primitives[1]));
        assert_eq!(n.len(), 128);
        assert_eq!(n, s);
    }
}

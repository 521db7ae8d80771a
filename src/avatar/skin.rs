//! Linear-blend skinning on the CPU: the reference the GPU shader mirrors, and what tests and
//! `fbaview pose` measure.

use glam::{Mat4, Vec3};

use super::AvatarMesh;

/// Posed positions of `mesh`: `Σ w_i · palette[j_i] · (rest + offset)`. `offsets`, when given,
/// has one displacement per vertex (rest frame, added before skinning: the face deformation).
pub fn skin_positions(
    mesh: &AvatarMesh,
    palette: &[Mat4],
    offsets: Option<&[Vec3]>,
    out: &mut Vec<Vec3>,
) {
    out.clear();
    out.reserve(mesh.positions.len());
    for (i, (p, (j, w))) in mesh
        .positions
        .iter()
        .zip(mesh.joints.iter().zip(&mesh.weights))
        .enumerate()
    {
        let v = match offsets {
            Some(o) => *p + o.get(i).copied().unwrap_or(Vec3::ZERO),
            None => *p,
        };
        out.push(skin_point(v, j, w, palette));
    }
}

/// One point skinned by four influences.
#[inline]
pub fn skin_point(v: Vec3, j: &[u16; 4], w: &[f32; 4], palette: &[Mat4]) -> Vec3 {
    let mut acc = Vec3::ZERO;
    for c in 0..4 {
        if w[c] != 0.0 {
            let m = palette
                .get(usize::from(j[c]))
                .copied()
                .unwrap_or(Mat4::IDENTITY);
            acc += m.transform_point3(v) * w[c];
        }
    }
    acc
}

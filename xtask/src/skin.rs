//! Skin weights on the H-Anim joints (`docs/BODY-AND-FACE.md` §5.3 steps 3 and 5): the rig's
//! weights gathered onto the joints of [`crate::mapping`], the top four kept and renormalised.

use anyhow::{Context, Result};
use fbaview::standard::joints::JOINTS;

use crate::mapping::{self, Influence};

/// The joint palette (= `JOINTS` order, = the skin's `joints` and the glTF node order) and the
/// spine chain with its centre heights.
pub struct Palette {
    chain: Vec<usize>,
    /// Height of the chain's joints, and of `skullbase` after them.
    heights: Vec<f32>,
}

/// Palette index of an H-Anim joint.
pub fn index(name: &str) -> Result<usize> {
    JOINTS
        .iter()
        .position(|j| j.name == name)
        .with_context(|| format!("no H-Anim joint {name}"))
}

impl Palette {
    /// `height(name)`: the re-posed centre height of a joint.
    pub fn new(height: impl Fn(&str) -> Result<f32>) -> Result<Palette> {
        let names = mapping::spine_chain()?;
        let chain = names.iter().map(|n| index(n)).collect::<Result<Vec<_>>>()?;
        let mut heights = names
            .iter()
            .map(|n| height(n))
            .collect::<Result<Vec<_>>>()?;
        heights.push(height("skullbase")?);
        Ok(Palette { chain, heights })
    }

    /// Shares a spine weight at height `y` between the two vertebrae whose segment middles
    /// bracket it (a joint's segment runs from its centre to the next joint up): weights vary
    /// linearly from one vertebra to the next, so bending one vertebra bends the skin smoothly.
    fn spine(&self, y: f32, w: f32, out: &mut Vec<(usize, f32)>) {
        let mids: Vec<f32> = self
            .heights
            .windows(2)
            .map(|p| 0.5 * (p[0] + p[1]))
            .collect();
        if y <= mids[0] {
            out.push((self.chain[0], w));
            return;
        }
        for i in 0..mids.len() - 1 {
            if y <= mids[i + 1] {
                let t = (y - mids[i]) / (mids[i + 1] - mids[i]);
                out.push((self.chain[i], w * (1.0 - t)));
                out.push((self.chain[i + 1], w * t));
                return;
            }
        }
        out.push((self.chain[self.chain.len() - 1], w));
    }

    /// The four strongest joints of a vertex (palette indices, strongest first, ties by index)
    /// with weights summing to 1; unused slots are joint 0 with weight 0.
    pub fn top4(
        &self,
        bone_weights: &[(usize, f32)],
        influences: &[Influence],
        y: f32,
    ) -> Result<([u8; 4], [f32; 4])> {
        let mut raw = Vec::new();
        for &(b, w) in bone_weights {
            match influences[b] {
                Influence::Joint(name) => raw.push((index(name)?, w)),
                Influence::Spine => self.spine(y, w, &mut raw),
            }
        }
        Ok(strongest4(raw))
    }
}

/// Sums the weights per joint and keeps the four strongest, renormalised.
pub fn strongest4(raw: Vec<(usize, f32)>) -> ([u8; 4], [f32; 4]) {
    let mut sum = vec![0f32; JOINTS.len()];
    for (j, w) in raw {
        sum[j] += w;
    }
    let mut list: Vec<(usize, f32)> = sum
        .into_iter()
        .enumerate()
        .filter(|&(_, w)| w > 0.0)
        .collect();
    list.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.0.cmp(&b.0)));
    list.truncate(4);
    let total: f32 = list.iter().map(|p| p.1).sum();
    let mut joints = [0u8; 4];
    let mut weights = [0f32; 4];
    for (k, (j, w)) in list.into_iter().enumerate() {
        joints[k] = j as u8;
        weights[k] = w / total;
    }
    (joints, weights)
}

/// All weight on one joint.
pub fn rigid(name: &str) -> Result<([u8; 4], [f32; 4])> {
    Ok(([index(name)? as u8, 0, 0, 0], [1.0, 0.0, 0.0, 0.0]))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn four_strongest_renormalised() {
        let (j, w) = strongest4(vec![
            (3, 0.1),
            (1, 0.4),
            (2, 0.2),
            (3, 0.1),
            (5, 0.1),
            (7, 0.1),
        ]);
        assert_eq!(j, [1, 2, 3, 5]);
        let s: f32 = w.iter().sum();
        assert!((s - 1.0).abs() < 1e-6);
        assert!((w[0] - 0.4 / 0.9).abs() < 1e-6);
        let (j, w) = strongest4(vec![(9, 1.0)]);
        assert_eq!((j, w), ([9, 0, 0, 0], [1.0, 0.0, 0.0, 0.0]));
    }
}

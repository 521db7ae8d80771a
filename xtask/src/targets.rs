//! The Face Units pack's 52 ARKit-named blendshapes (`faceunits01/targets/faceunits/*.target`;
//! `docs/BODY-AND-FACE.md` §5.2): MakeHuman target text, one `vertex dx dy dz` line per moved
//! vertex, in the base mesh's units (decimetres).

use anyhow::{Context, Result, bail};
use glam::Vec3;

/// One morph target of the base mesh: sparse deltas in the base mesh's units.
#[derive(Debug, Clone, PartialEq)]
pub struct Target {
    /// The ARKit name, from the file name (`jawOpen`).
    pub name: String,
    /// `(vertex, delta)`, vertices increasing.
    pub deltas: Vec<(u32, Vec3)>,
}

/// Parses one `.target` file. Lines starting with `#` and blank lines are skipped; a vertex may
/// occur only once.
pub fn parse(name: &str, text: &str, vertex_count: usize) -> Result<Target> {
    let mut deltas = Vec::new();
    for (n, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let at = || format!("{name}.target:{}", n + 1);
        let w: Vec<&str> = line.split_whitespace().collect();
        if w.len() != 4 {
            bail!("{}: expected `vertex dx dy dz`", at());
        }
        let v: u32 = w[0]
            .parse()
            .with_context(|| format!("{}: bad vertex {:?}", at(), w[0]))?;
        if v as usize >= vertex_count {
            bail!("{}: vertex {v} is not in the base mesh", at());
        }
        let mut d = [0f32; 3];
        for (k, x) in d.iter_mut().enumerate() {
            *x = w[k + 1]
                .parse()
                .with_context(|| format!("{}: bad number {:?}", at(), w[k + 1]))?;
            if !x.is_finite() {
                bail!("{}: {} is not finite", at(), w[k + 1]);
            }
        }
        deltas.push((v, Vec3::from_array(d)));
    }
    deltas.sort_by_key(|&(v, _)| v);
    if deltas.windows(2).any(|p| p[0].0 == p[1].0) {
        bail!("{name}.target: a vertex is listed twice");
    }
    Ok(Target {
        name: name.to_string(),
        deltas,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_sparse_deltas() {
        let t = parse("jawOpen", "# x\n5 0 -.001 0\n\n2 .5 0 1\n", 10).unwrap();
        assert_eq!(
            t.deltas,
            vec![
                (2, Vec3::new(0.5, 0.0, 1.0)),
                (5, Vec3::new(0.0, -0.001, 0.0))
            ]
        );
        assert!(parse("a", "11 0 0 0\n", 10).is_err());
        assert!(parse("a", "1 0 0\n", 10).is_err());
        assert!(parse("a", "1 0 0 0\n1 0 0 0\n", 10).is_err());
    }
}

//! A Wavefront OBJ reader for the MakeHuman base mesh (`3dobjs/base.obj`; `docs/BODY-AND-FACE.md`
//! §5.2): vertex positions and faces by group. Texture coordinates and normals are skipped (the
//! avatar has no textures; normals are recomputed after re-posing).

use anyhow::{Context, Result, bail};
use glam::Vec3;

/// One `g` group: faces as 0-based vertex indices. Groups that occur several times in the file
/// are merged.
#[derive(Debug, Clone, PartialEq)]
pub struct Group {
    pub name: String,
    pub faces: Vec<Vec<u32>>,
}

/// The positions (file units) and the groups in the order they first appear.
#[derive(Debug, Clone, PartialEq)]
pub struct Obj {
    pub positions: Vec<Vec3>,
    pub groups: Vec<Group>,
}

impl Obj {
    /// The group named `name`.
    pub fn group(&self, name: &str) -> Result<&Group> {
        self.groups
            .iter()
            .find(|g| g.name == name)
            .with_context(|| format!("base.obj has no group {name}"))
    }
}

/// Parses OBJ text. Vertex references may be `v`, `v/vt`, `v/vt/vn` or `v//vn`, 1-based or
/// negative (relative to the last vertex so far).
pub fn parse(text: &str) -> Result<Obj> {
    let mut positions = Vec::new();
    let mut groups: Vec<Group> = Vec::new();
    let mut current: Option<usize> = None;
    for (n, line) in text.lines().enumerate() {
        let at = || format!("base.obj:{}", n + 1);
        let mut words = line.split_whitespace();
        match words.next() {
            Some("v") => {
                let mut c = [0f32; 3];
                for x in &mut c {
                    let w = words
                        .next()
                        .with_context(|| format!("{}: short vertex", at()))?;
                    *x = w
                        .parse()
                        .with_context(|| format!("{}: bad coordinate {w:?}", at()))?;
                    if !x.is_finite() {
                        bail!("{}: coordinate {w} is not finite", at());
                    }
                }
                positions.push(Vec3::from_array(c));
            }
            Some("g") => {
                let name = words.collect::<Vec<_>>().join(" ");
                current = Some(match groups.iter().position(|g| g.name == name) {
                    Some(i) => i,
                    None => {
                        groups.push(Group {
                            name,
                            faces: Vec::new(),
                        });
                        groups.len() - 1
                    }
                });
            }
            Some("f") => {
                let mut face = Vec::new();
                for w in words {
                    let v = w.split('/').next().unwrap_or_default();
                    let i: i64 = v
                        .parse()
                        .with_context(|| format!("{}: bad vertex reference {w:?}", at()))?;
                    let index = if i > 0 {
                        i - 1
                    } else {
                        positions.len() as i64 + i
                    };
                    if index < 0 || index >= positions.len() as i64 {
                        bail!("{}: vertex reference {i} outside the vertices so far", at());
                    }
                    face.push(index as u32);
                }
                if face.len() < 3 {
                    bail!("{}: a face needs at least 3 vertices", at());
                }
                let g = match current {
                    Some(g) => g,
                    None => {
                        groups.push(Group {
                            name: "default".into(),
                            faces: Vec::new(),
                        });
                        current = Some(groups.len() - 1);
                        groups.len() - 1
                    }
                };
                groups[g].faces.push(face);
            }
            _ => {}
        }
    }
    if positions.is_empty() {
        bail!("base.obj has no vertices");
    }
    Ok(Obj { positions, groups })
}

/// Triangles of polygonal faces: a quad is split along its shorter diagonal (the better-shaped
/// pair), larger polygons are fanned from their first vertex.
pub fn triangulate(faces: &[Vec<u32>], positions: &[Vec3]) -> Vec<[u32; 3]> {
    let mut out = Vec::with_capacity(faces.len() * 2);
    for f in faces {
        if f.len() == 4 {
            let p = |k: usize| positions[f[k] as usize];
            if p(0).distance_squared(p(2)) <= p(1).distance_squared(p(3)) {
                out.push([f[0], f[1], f[2]]);
                out.push([f[0], f[2], f[3]]);
            } else {
                out.push([f[0], f[1], f[3]]);
                out.push([f[1], f[2], f[3]]);
            }
        } else {
            for k in 1..f.len() - 1 {
                out.push([f[0], f[k], f[k + 1]]);
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn groups_faces_and_references() {
        let obj = parse(
            "# c\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\ng a\nf 1/1 2/1 3/1 4/1\ng b\nf -1 -2 -3\ng a\nf 1//1 2//1 3//1\n",
        )
        .unwrap();
        assert_eq!(obj.positions.len(), 4);
        assert_eq!(obj.groups.len(), 2);
        assert_eq!(
            obj.group("a").unwrap().faces,
            vec![vec![0, 1, 2, 3], vec![0, 1, 2]]
        );
        assert_eq!(obj.group("b").unwrap().faces, vec![vec![3, 2, 1]]);
        let tris = triangulate(&obj.group("a").unwrap().faces, &obj.positions);
        assert_eq!(tris.len(), 3);
    }

    #[test]
    fn bad_input_is_an_error() {
        assert!(parse("v 0 0\n").is_err());
        assert!(parse("v 0 0 0\nf 1 2 3\n").is_err());
        assert!(parse("v 0 0 nan\n").is_err());
        assert!(parse("").is_err());
    }
}

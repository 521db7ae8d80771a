//! BioVision `.bvh` export: the skeleton as a BVH `HIERARCHY` and one `MOTION` row per frame of
//! the animation's frame grid.
//!
//! * Joints carry their H-Anim names; each `OFFSET` is the joint's Annex 5 centre minus its
//!   parent's (metres, the body frame of `docs/BODY-AND-FACE.md` §0: +Y up, +Z forward, +X the
//!   figure's left, which is BVH's right-handed, Y-up frame).
//! * `HumanoidRoot` has `OFFSET 0 0 0` and the channels `Xposition Yposition Zposition`, which
//!   hold its absolute position (Annex 5 centre + BAPs 182, 181, 183 in metres), so readers that
//!   add the root offset to the position channels and readers that replace it agree.
//! * Every joint has `Zrotation Yrotation Xrotation` (degrees): BVH applies the channels in the
//!   order listed, `R = Rz · Ry · Rx` (Greta's composition, `docs/BODY-AND-FACE.md` §2.2). Under
//!   the BVH reading `M_j = M_parent · T(offset_j) · R_j`, joint positions equal those of
//!   [`PoseRig::pose_into`].
//! * A joint without children gets an `End Site` continuing its bone by the same vector (the
//!   skullbase: 0.1064 m up, to the height of H-Anim's `skull_tip` site, 1.7504 m; §1.2).
//! * `Frame Time` is 1 / the animation's fps; frame *i* is `Animation::frame(i)`.

use std::io::{self, Write};
use std::path::Path;

use super::ExportError;
use crate::anim::Animation;
use crate::body::PoseRig;

/// `skull_tip` height (H-Anim, `docs/BODY-AND-FACE.md` §1.2) minus the Annex 5 skullbase height.
const SKULL_END: [f32; 3] = [0.0, 1.7504 - 1.6440, 0.0];

/// A number as written: fixed 6 decimals, never `-0.000000`.
fn num(v: f64) -> String {
    let s = format!("{v:.6}");
    if s.trim_start_matches('-')
        .bytes()
        .all(|b| b == b'0' || b == b'.')
    {
        "0.000000".into()
    } else {
        s
    }
}

/// The joints in depth-first order (the order of the BVH channels).
fn dfs_order(rig: &PoseRig) -> Vec<usize> {
    let s = rig.skeleton();
    let mut order = Vec::with_capacity(s.len());
    let mut stack = vec![0usize];
    while let Some(j) = stack.pop() {
        order.push(j);
        let mut kids: Vec<usize> = s.children(j).collect();
        kids.reverse();
        stack.extend(kids);
    }
    order
}

fn write_joint(rig: &PoseRig, j: usize, depth: usize, w: &mut dyn Write) -> io::Result<()> {
    let s = rig.skeleton();
    let joint = &s.joints()[j];
    let pad = "\t".repeat(depth);
    let offset = match joint.parent {
        None => glam::Vec3::ZERO,
        Some(p) => joint.centre - s.joints()[p].centre,
    };
    if joint.parent.is_none() {
        writeln!(w, "{pad}ROOT {}", joint.name)?;
    } else {
        writeln!(w, "{pad}JOINT {}", joint.name)?;
    }
    writeln!(w, "{pad}{{")?;
    writeln!(
        w,
        "{pad}\tOFFSET {} {} {}",
        num(offset.x.into()),
        num(offset.y.into()),
        num(offset.z.into())
    )?;
    if joint.parent.is_none() {
        writeln!(
            w,
            "{pad}\tCHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation Xrotation"
        )?;
    } else {
        writeln!(w, "{pad}\tCHANNELS 3 Zrotation Yrotation Xrotation")?;
    }
    let kids: Vec<usize> = s.children(j).collect();
    if kids.is_empty() {
        let end = if joint.name == "skullbase" {
            glam::Vec3::from_array(SKULL_END)
        } else {
            offset
        };
        writeln!(w, "{pad}\tEnd Site")?;
        writeln!(w, "{pad}\t{{")?;
        writeln!(
            w,
            "{pad}\t\tOFFSET {} {} {}",
            num(end.x.into()),
            num(end.y.into()),
            num(end.z.into())
        )?;
        writeln!(w, "{pad}\t}}")?;
    }
    for k in kids {
        write_joint(rig, k, depth + 1, w)?;
    }
    writeln!(w, "{pad}}}")
}

/// Writes `anim` posed on `rig` as BVH text.
pub fn write_bvh(anim: &Animation, rig: &PoseRig, w: &mut dyn Write) -> io::Result<()> {
    writeln!(w, "HIERARCHY")?;
    write_joint(rig, 0, 0, w)?;
    let frames = anim.frame_count();
    writeln!(w, "MOTION")?;
    writeln!(w, "Frames: {frames}")?;
    writeln!(w, "Frame Time: {:.9}", 1.0 / anim.fps())?;
    let order = dfs_order(rig);
    let root_centre = rig.skeleton().joints()[0].centre;
    let mut line = String::new();
    for i in 0..frames {
        let f = anim.frame(i);
        line.clear();
        let p = root_centre + rig.root_translation(&f.baps);
        for v in p.to_array() {
            line.push_str(&num(v.into()));
            line.push(' ');
        }
        for &j in &order {
            for a in rig.local_euler_zyx(&f.baps, j).to_array() {
                line.push_str(&num(f64::from(a).to_degrees()));
                line.push(' ');
            }
        }
        line.pop();
        writeln!(w, "{line}")?;
    }
    Ok(())
}

/// Writes `anim` as a `.bvh` file, atomically (through a temporary file renamed into place).
pub fn write_bvh_file(anim: &Animation, rig: &PoseRig, path: &Path) -> Result<(), ExportError> {
    if anim.body.is_none() {
        return Err(ExportError::NoBody {
            file: path.display().to_string(),
        });
    }
    crate::formats::write_atomically(path, |w| write_bvh(anim, rig, w))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers() {
        assert_eq!(num(-0.0), "0.000000");
        assert_eq!(num(-0.0000001), "0.000000");
        assert_eq!(num(1.5), "1.500000");
        assert_eq!(num(-0.25), "-0.250000");
    }

    #[test]
    fn hierarchy_shape() {
        let rig = PoseRig::full(Default::default());
        let mut out = Vec::new();
        write_bvh(&Animation::default(), &rig, &mut out).unwrap();
        let text = String::from_utf8(out).unwrap();
        assert!(text.starts_with("HIERARCHY\nROOT HumanoidRoot\n{\n\tOFFSET 0.000000 0.000000"));
        assert_eq!(text.matches("JOINT ").count(), 86);
        assert_eq!(
            text.matches("CHANNELS 3 Zrotation Yrotation Xrotation")
                .count(),
            86
        );
        // Leaves: 2 metatarsals, the skullbase, 2 × (4 fingers + thumb).
        assert_eq!(text.matches("End Site").count(), 13);
        assert!(text.contains("MOTION\nFrames: 0\nFrame Time: 0.040000000\n"));
        assert_eq!(dfs_order(&rig), (0..87).collect::<Vec<_>>());
    }
}

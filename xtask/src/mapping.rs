//! Which H-Anim joint moves the vertices of each MakeHuman bone (`docs/BODY-AND-FACE.md` §5.3
//! step 3, the table "H-Anim | MakeHuman default rig"):
//!
//! * limbs one to one, twist bones (`upperarm02`, `lowerarm02`, `upperleg02`, `lowerleg02`)
//!   into their parent's joint, `foot` into `*_ankle` (subtalar and midtarsal have no bone and
//!   are folded into the ankle as in §2.5), all toe bones into `*_metatarsal`;
//! * `pelvis.L/R` into `sacroiliac` (the pelvis segment), `root` into `HumanoidRoot`;
//! * the spine and neck bones (and `breast.L/R`, which hang from `spine02`) into the chain of
//!   vertebrae `HumanoidRoot, vl5 … vc1`: each vertex's weight is shared between the two
//!   vertebrae whose segments it lies between (see [`crate::skin`]);
//! * the face: `head` into `skullbase`, `eye.L/R` into the eyeball joints, every bone below `jaw`
//!   (the lower lip `oris01`, `oris07.*`, the tongue) into `temporomandibular`, every other bone
//!   below `head` (upper lip, eyelids, cheeks, brows) into `skullbase`.

use anyhow::{Context, Result, bail};
use fbaview::standard::joints::joint;

use crate::rig::Rig;

/// Where a bone's weights go.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Influence {
    /// One H-Anim joint.
    Joint(&'static str),
    /// The vertebra chain, shared by height.
    Spine,
}

/// The H-Anim side prefix of a MakeHuman `.L`/`.R` bone, and the bone name without it.
fn side(bone: &str) -> (Option<&'static str>, &str) {
    if let Some(b) = bone.strip_suffix(".L") {
        (Some("l_"), b)
    } else if let Some(b) = bone.strip_suffix(".R") {
        (Some("r_"), b)
    } else {
        (None, bone)
    }
}

/// The H-Anim joint name `prefix + name`, checked against `standard::joints`.
fn hanim(prefix: Option<&str>, name: &str, bone: &str) -> Result<Influence> {
    let full = format!("{}{name}", prefix.unwrap_or_default());
    let def = joint(&full).with_context(|| format!("bone {bone}: no H-Anim joint {full}"))?;
    Ok(Influence::Joint(def.name))
}

/// The influence of every bone of the rig, by bone index.
pub fn influences(rig: &Rig) -> Result<Vec<Influence>> {
    let head = rig.bone("head")?;
    let jaw = rig.bone("jaw")?;
    let mut out = Vec::with_capacity(rig.bones.len());
    for (i, b) in rig.bones.iter().enumerate() {
        let (s, base) = side(&b.name);
        let need_side = || s.with_context(|| format!("bone {}: expected a .L/.R bone", b.name));
        let inf = match base {
            "root" => hanim(None, "HumanoidRoot", &b.name)?,
            "pelvis" => hanim(None, "sacroiliac", &b.name)?,
            "spine01" | "spine02" | "spine03" | "spine04" | "spine05" | "neck01" | "neck02"
            | "neck03" | "breast" => Influence::Spine,
            "head" => hanim(None, "skullbase", &b.name)?,
            "clavicle" => hanim(Some(need_side()?), "sternoclavicular", &b.name)?,
            "shoulder01" => hanim(Some(need_side()?), "acromioclavicular", &b.name)?,
            "upperarm01" | "upperarm02" => hanim(Some(need_side()?), "shoulder", &b.name)?,
            "lowerarm01" | "lowerarm02" => hanim(Some(need_side()?), "elbow", &b.name)?,
            "wrist" => hanim(Some(need_side()?), "wrist", &b.name)?,
            "upperleg01" | "upperleg02" => hanim(Some(need_side()?), "hip", &b.name)?,
            "lowerleg01" | "lowerleg02" => hanim(Some(need_side()?), "knee", &b.name)?,
            "foot" => hanim(Some(need_side()?), "ankle", &b.name)?,
            "eye" => hanim(Some(need_side()?), "eyeball_joint", &b.name)?,
            _ if base.starts_with("toe") => hanim(Some(need_side()?), "metatarsal", &b.name)?,
            _ if base.starts_with("metacarpal") => {
                let finger = match base {
                    "metacarpal1" => "index0",
                    "metacarpal2" => "middle0",
                    "metacarpal3" => "ring0",
                    "metacarpal4" => "pinky0",
                    _ => bail!("bone {}: unknown metacarpal", b.name),
                };
                hanim(Some(need_side()?), finger, &b.name)?
            }
            _ if base.starts_with("finger") => {
                let (digit, phalanx) = finger_parts(base)
                    .with_context(|| format!("bone {}: expected fingerN-K", b.name))?;
                hanim(Some(need_side()?), &finger_joint(digit, phalanx)?, &b.name)?
            }
            _ if rig.descends_from(i, jaw) => hanim(None, "temporomandibular", &b.name)?,
            _ if rig.descends_from(i, head) => hanim(None, "skullbase", &b.name)?,
            _ => bail!("bone {}: no H-Anim joint is assigned to it", b.name),
        };
        out.push(inf);
    }
    Ok(out)
}

/// `fingerN-K` → `(N, K)`.
pub fn finger_parts(base: &str) -> Option<(u8, u8)> {
    let rest = base.strip_prefix("finger")?;
    let (n, k) = rest.split_once('-')?;
    Some((n.parse().ok()?, k.parse().ok()?))
}

/// MakeHuman finger `N` (1 = thumb … 5 = little finger), phalanx `K` (1–3) → the H-Anim joint
/// name without side: thumb `thumb1–3`, the others `index1–3`, `middle1–3`, `ring1–3`,
/// `pinky1–3`.
pub fn finger_joint(digit: u8, phalanx: u8) -> Result<String> {
    let name = match digit {
        1 => "thumb",
        2 => "index",
        3 => "middle",
        4 => "ring",
        5 => "pinky",
        _ => bail!("finger {digit} does not exist"),
    };
    if !(1..=3).contains(&phalanx) {
        bail!("finger {digit} has no phalanx {phalanx}");
    }
    Ok(format!("{name}{phalanx}"))
}

/// The vertebra chain from `HumanoidRoot` up to `vc1` (the parents of `skullbase`, from
/// `standard::joints`), bottom first.
pub fn spine_chain() -> Result<Vec<&'static str>> {
    let mut chain = Vec::new();
    let mut j = joint("skullbase").context("no skullbase joint")?.parent;
    while let Some(name) = j {
        chain.push(name);
        j = joint(name).and_then(|d| d.parent);
        if chain.len() > 64 {
            bail!("the joint table's parents form a cycle");
        }
    }
    chain.reverse();
    if chain.first() != Some(&"HumanoidRoot") {
        bail!("the spine chain does not start at HumanoidRoot");
    }
    Ok(chain)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn chain_and_fingers() {
        let chain = spine_chain().unwrap();
        assert_eq!(chain.len(), 25);
        assert_eq!(chain[1], "vl5");
        assert_eq!(chain[24], "vc1");
        assert_eq!(finger_parts("finger3-2"), Some((3, 2)));
        assert_eq!(finger_joint(1, 3).unwrap(), "thumb3");
        assert!(finger_joint(6, 1).is_err());
    }
}

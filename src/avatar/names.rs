//! Rig bone names to H-Anim joint names (`docs/BODY-AND-FACE.md` §5.3 for the MakeHuman rigs, §6
//! for game rigs; the Mixamo and Unreal-style names are the rigs' published conventions).
//!
//! A model is bound by the one naming that matches most of its joints: H-Anim names themselves
//! (also with an `hanim_` prefix, any case), the MakeHuman default rig, Mixamo (`mixamorig:`
//! prefix optional) or the Unreal/game-engine rig (MakeHuman's `game_engine` rig uses the same
//! names). Joints of the rig with no H-Anim counterpart (twist bones, helpers, the face bones
//! other than jaw and eyes) follow their parent; H-Anim joints the rig lacks are folded
//! (`body::rotation_sources`, §2.5).

/// How a model's joint names were matched.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum RigNaming {
    /// H-Anim joint names (`l_hip`, `skullbase`).
    #[default]
    HAnim,
    /// The MakeHuman default rig (`upperleg01.L`, `spine05`).
    MakeHuman,
    /// Mixamo (`mixamorig:LeftUpLeg`).
    Mixamo,
    /// Unreal / game-engine rig (`thigh_l`, `spine_01`).
    GameEngine,
}

impl RigNaming {
    /// Every naming, in the order ties are broken.
    pub const ALL: [RigNaming; 4] = [
        RigNaming::HAnim,
        RigNaming::MakeHuman,
        RigNaming::Mixamo,
        RigNaming::GameEngine,
    ];

    /// A short human-readable name.
    pub fn label(self) -> &'static str {
        match self {
            RigNaming::HAnim => "H-Anim",
            RigNaming::MakeHuman => "MakeHuman default rig",
            RigNaming::Mixamo => "Mixamo",
            RigNaming::GameEngine => "Unreal/game-engine rig",
        }
    }

    /// The H-Anim joint a bone of this naming stands for.
    pub fn map(self, bone: &str) -> Option<&'static str> {
        match self {
            RigNaming::HAnim => hanim(bone),
            RigNaming::MakeHuman => makehuman(bone),
            RigNaming::Mixamo => mixamo(bone),
            RigNaming::GameEngine => game_engine(bone),
        }
    }

    /// The naming that maps most of `bones` (ties go to the earlier naming of [`Self::ALL`]).
    pub fn detect<'a>(bones: impl Iterator<Item = &'a str> + Clone) -> RigNaming {
        let mut best = (0usize, RigNaming::HAnim);
        for n in Self::ALL {
            let hits = bones.clone().filter(|b| n.map(b).is_some()).count();
            if hits > best.0 {
                best = (hits, n);
            }
        }
        best.1
    }
}

/// How one model joint was bound.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum BindKind {
    /// The node carries the H-Anim name.
    Direct,
    /// Through the rig's name map.
    Mapped(RigNaming),
    /// No H-Anim counterpart: follows its parent.
    Unbound,
}

/// `hanim_l_hip`, `HAnim_l_hip`, `l_hip` → `l_hip`.
fn hanim(bone: &str) -> Option<&'static str> {
    let b = strip_prefix_ci(bone, "hanim_").unwrap_or(bone);
    crate::standard::joints::JOINTS
        .iter()
        .find(|j| j.name.eq_ignore_ascii_case(b))
        .map(|j| j.name)
}

fn strip_prefix_ci<'a>(s: &'a str, prefix: &str) -> Option<&'a str> {
    let head = s.get(..prefix.len())?;
    head.eq_ignore_ascii_case(prefix)
        .then(|| &s[prefix.len()..])
}

/// Splits a sided name into (side, base): `upperleg01.L` → (`l`, `upperleg01`).
fn side_suffix<'a>(bone: &'a str, left: &str, right: &str) -> Option<(char, &'a str)> {
    if let Some(b) = bone.strip_suffix(left) {
        Some(('l', b))
    } else {
        bone.strip_suffix(right).map(|b| ('r', b))
    }
}

/// Looks `base` up in a table of (rig base name, H-Anim name without its `l_`/`r_` side).
fn sided(side: char, base: &str, table: &[(&str, &str)]) -> Option<&'static str> {
    let (_, h) = table.iter().find(|(b, _)| *b == base)?;
    hanim(&format!("{side}_{h}"))
}

/// MakeHuman default rig, §5.3.
fn makehuman(bone: &str) -> Option<&'static str> {
    const CENTRE: &[(&str, &str)] = &[
        ("root", "HumanoidRoot"),
        ("spine05", "vl5"),
        ("spine04", "vl3"),
        ("spine03", "vl1"),
        ("spine02", "vt10"),
        ("spine01", "vt5"),
        ("neck01", "vc7"),
        ("neck02", "vc5"),
        ("neck03", "vc3"),
        ("head", "skullbase"),
        ("jaw", "temporomandibular"),
    ];
    const SIDED: &[(&str, &str)] = &[
        ("upperleg01", "hip"),
        ("lowerleg01", "knee"),
        ("foot", "ankle"),
        ("toe1-1", "metatarsal"),
        ("clavicle", "sternoclavicular"),
        ("shoulder01", "acromioclavicular"),
        ("upperarm01", "shoulder"),
        ("lowerarm01", "elbow"),
        ("wrist", "wrist"),
        ("finger1-1", "thumb1"),
        ("finger1-2", "thumb2"),
        ("finger1-3", "thumb3"),
        ("metacarpal1", "index0"),
        ("finger2-1", "index1"),
        ("finger2-2", "index2"),
        ("finger2-3", "index3"),
        ("metacarpal2", "middle0"),
        ("finger3-1", "middle1"),
        ("finger3-2", "middle2"),
        ("finger3-3", "middle3"),
        ("metacarpal3", "ring0"),
        ("finger4-1", "ring1"),
        ("finger4-2", "ring2"),
        ("finger4-3", "ring3"),
        ("metacarpal4", "pinky0"),
        ("finger5-1", "pinky1"),
        ("finger5-2", "pinky2"),
        ("finger5-3", "pinky3"),
        ("eye", "eyeball_joint"),
    ];
    if let Some((_, h)) = CENTRE.iter().find(|(b, _)| *b == bone) {
        return hanim(h);
    }
    let (side, base) = side_suffix(bone, ".L", ".R")?;
    sided(side, base, SIDED)
}

/// Mixamo, `mixamorig:` prefix optional. Mixamo's Left is the character's left, as in H-Anim.
fn mixamo(bone: &str) -> Option<&'static str> {
    let b = bone
        .strip_prefix("mixamorig:")
        .or_else(|| bone.strip_prefix("mixamorig_"))
        .unwrap_or(bone);
    const CENTRE: &[(&str, &str)] = &[
        ("Hips", "HumanoidRoot"),
        ("Spine", "vl1"),
        ("Spine1", "vt10"),
        ("Spine2", "vt5"),
        ("Neck", "vc4"),
        ("Head", "skullbase"),
    ];
    const SIDED: &[(&str, &str)] = &[
        ("UpLeg", "hip"),
        ("Leg", "knee"),
        ("Foot", "ankle"),
        ("ToeBase", "metatarsal"),
        ("Shoulder", "sternoclavicular"),
        ("Arm", "shoulder"),
        ("ForeArm", "elbow"),
        ("Hand", "wrist"),
        ("HandThumb1", "thumb1"),
        ("HandThumb2", "thumb2"),
        ("HandThumb3", "thumb3"),
        ("HandIndex1", "index1"),
        ("HandIndex2", "index2"),
        ("HandIndex3", "index3"),
        ("HandMiddle1", "middle1"),
        ("HandMiddle2", "middle2"),
        ("HandMiddle3", "middle3"),
        ("HandRing1", "ring1"),
        ("HandRing2", "ring2"),
        ("HandRing3", "ring3"),
        ("HandPinky1", "pinky1"),
        ("HandPinky2", "pinky2"),
        ("HandPinky3", "pinky3"),
        ("Eye", "eyeball_joint"),
    ];
    if let Some((_, h)) = CENTRE.iter().find(|(n, _)| *n == b) {
        return hanim(h);
    }
    let (side, base) = if let Some(r) = b.strip_prefix("Left") {
        ('l', r)
    } else {
        ('r', b.strip_prefix("Right")?)
    };
    sided(side, base, SIDED)
}

/// Unreal mannequin / MakeHuman `game_engine` rig (`thigh_l`, `spine_01`).
fn game_engine(bone: &str) -> Option<&'static str> {
    const CENTRE: &[(&str, &str)] = &[
        ("pelvis", "HumanoidRoot"),
        ("spine_01", "vl1"),
        ("spine_02", "vt10"),
        ("spine_03", "vt5"),
        ("spine_04", "vt3"),
        ("spine_05", "vt1"),
        ("neck_01", "vc4"),
        ("neck_02", "vc2"),
        ("head", "skullbase"),
        ("jaw", "temporomandibular"),
    ];
    const SIDED: &[(&str, &str)] = &[
        ("thigh", "hip"),
        ("calf", "knee"),
        ("foot", "ankle"),
        ("ball", "metatarsal"),
        ("clavicle", "sternoclavicular"),
        ("upperarm", "shoulder"),
        ("lowerarm", "elbow"),
        ("hand", "wrist"),
        ("thumb_01", "thumb1"),
        ("thumb_02", "thumb2"),
        ("thumb_03", "thumb3"),
        ("index_metacarpal", "index0"),
        ("index_01", "index1"),
        ("index_02", "index2"),
        ("index_03", "index3"),
        ("middle_metacarpal", "middle0"),
        ("middle_01", "middle1"),
        ("middle_02", "middle2"),
        ("middle_03", "middle3"),
        ("ring_metacarpal", "ring0"),
        ("ring_01", "ring1"),
        ("ring_02", "ring2"),
        ("ring_03", "ring3"),
        ("pinky_metacarpal", "pinky0"),
        ("pinky_01", "pinky1"),
        ("pinky_02", "pinky2"),
        ("pinky_03", "pinky3"),
        ("eye", "eyeball_joint"),
    ];
    if let Some((_, h)) = CENTRE.iter().find(|(n, _)| *n == bone) {
        return hanim(h);
    }
    let (side, base) = side_suffix(bone, "_l", "_r")?;
    sided(side, base, SIDED)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hanim_names_with_and_without_prefix() {
        assert_eq!(RigNaming::HAnim.map("l_hip"), Some("l_hip"));
        assert_eq!(RigNaming::HAnim.map("hanim_L_Hip"), Some("l_hip"));
        assert_eq!(RigNaming::HAnim.map("HumanoidRoot"), Some("HumanoidRoot"));
        assert_eq!(RigNaming::HAnim.map("upperleg01.L"), None);
    }

    #[test]
    fn makehuman_rig_per_body_and_face_5_3() {
        let m = RigNaming::MakeHuman;
        assert_eq!(m.map("upperleg01.L"), Some("l_hip"));
        assert_eq!(m.map("lowerarm01.R"), Some("r_elbow"));
        assert_eq!(m.map("finger3-2.L"), Some("l_middle2"));
        assert_eq!(m.map("metacarpal4.R"), Some("r_pinky0"));
        assert_eq!(m.map("spine05"), Some("vl5"));
        assert_eq!(m.map("neck03"), Some("vc3"));
        assert_eq!(m.map("jaw"), Some("temporomandibular"));
        assert_eq!(m.map("eye.R"), Some("r_eyeball_joint"));
        assert_eq!(
            m.map("upperarm02.L"),
            None,
            "twist bones follow their parent"
        );
    }

    #[test]
    fn mixamo_and_game_engine() {
        assert_eq!(RigNaming::Mixamo.map("mixamorig:LeftUpLeg"), Some("l_hip"));
        assert_eq!(RigNaming::Mixamo.map("RightForeArm"), Some("r_elbow"));
        assert_eq!(
            RigNaming::Mixamo.map("mixamorig:LeftHandIndex2"),
            Some("l_index2")
        );
        assert_eq!(
            RigNaming::Mixamo.map("mixamorig:Hips"),
            Some("HumanoidRoot")
        );
        assert_eq!(RigNaming::GameEngine.map("thigh_l"), Some("l_hip"));
        assert_eq!(RigNaming::GameEngine.map("lowerarm_r"), Some("r_elbow"));
        assert_eq!(RigNaming::GameEngine.map("ring_02_l"), Some("l_ring2"));
        assert_eq!(RigNaming::GameEngine.map("head"), Some("skullbase"));
    }

    #[test]
    fn detection_picks_the_best_map() {
        let mix = [
            "mixamorig:Hips",
            "mixamorig:Spine",
            "mixamorig:LeftUpLeg",
            "foo",
        ];
        assert_eq!(RigNaming::detect(mix.iter().copied()), RigNaming::Mixamo);
        let ue = ["root", "pelvis", "spine_01", "thigh_l", "calf_l"];
        assert_eq!(RigNaming::detect(ue.iter().copied()), RigNaming::GameEngine);
        let h = ["HumanoidRoot", "sacroiliac", "l_hip"];
        assert_eq!(RigNaming::detect(h.iter().copied()), RigNaming::HAnim);
    }
}

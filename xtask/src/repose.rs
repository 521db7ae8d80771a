//! Re-posing and re-proportioning the MakeHuman mesh onto the MPEG-4 skeleton
//! (`docs/BODY-AND-FACE.md` §5.3 step 4; the neutral body posture of the overview, section 3:
//! standing, arms straight down at the sides, palms facing the thighs, feet forward).
//!
//! Every bone gets a map from MakeHuman space to the H-Anim frame; a vertex moves to the
//! weight-blended image of its position under the maps of its bones (linear-blend skinning with
//! the rig's weights, widened a little, see `model::blend_weights`). The maps:
//!
//! * **Limbs** (upper arm, forearm, hand, fingers, thigh, shin, foot) are
//!   `M_b = T(c_H) · R_b · S_b · T(-c_MH)`: the MakeHuman joint `c_MH` lands on its Annex 5
//!   centre `c_H` (`JointDef::annex5_centre`), `R_b` turns the MakeHuman bone onto the H-Anim
//!   segment (joint to child joint) and fixes the roll about it, `S_b` scales by the length ratio
//!   along the bone and by a milder factor across it. The roll: the upper arm keeps the elbow's
//!   hinge axis so the forearm bends forward; the forearm's near half keeps that hinge, its far
//!   half and the hand turn so that the knuckle line runs front to back (thumb forward, palm
//!   facing the thigh, §0 "palms facing the thighs"), which spreads the pronation along the
//!   forearm as the rig's two forearm bones intend; fingers keep the hand's roll; thighs and
//!   shins keep the knee facing forward; the foot turns about the vertical only (its sole stays
//!   level), is scaled along the ground to the H-Anim ankle-to-metatarsal length and vertically so
//!   that its lowest point lands on the ground (y = 0), the sole taking precedence over the
//!   metatarsal's height.
//!
//! The hand is shaped by the wrist, the middle knuckle and the knuckle line (length and knuckle
//! width to the Annex 5 ones); the fingers and thumb segments each land on their Annex 5 joints;
//! the phalanx past the last Annex 5 joint continues its segment by MakeHuman's proportion.
//! * **Torso** (root, pelvis, spine, breasts, clavicles, shoulder blades): one smooth warp
//!   ([`TorsoWarp`]) anchored at the hips and shoulders. The Annex 5 vertebrae lie 7 cm behind
//!   the hip joints, MakeHuman's spine bones run through the middle of the trunk: mapping spine
//!   joint onto vertebra would shear the trunk backwards off the pelvis, so the trunk follows the
//!   hip and shoulder joints (both exact) and the vertebrae end up near the back (reported).
//! * **Neck**: the similarity that takes the MakeHuman neck joint to the torso warp's image of
//!   it and the head joint onto `skullbase`.
//! * **Head** (with face, eyes, teeth, tongue): one similarity, no rotation, the head joint onto
//!   `skullbase`, scaled so that the eyes are as far apart as the H-Anim eyeball joints
//!   (0.0672 m, `hanim_centre` of `l/r_eyeball_joint`; the eyeball joints then sit at the
//!   mesh's eye centres, `docs/AVATAR.md`).

use std::collections::BTreeMap;

use anyhow::{Context, Result, bail, ensure};
use fbaview::standard::joints::{JOINTS, joint};
use glam::{Affine3A, Mat3, Vec3};

use crate::mapping;
use crate::mh::MakeHuman;

/// Forward (+Z), the direction the figure faces.
const FORWARD: Vec3 = Vec3::Z;

/// Inner edge (|x|, MakeHuman space, m) of the torso warp's sideways ramp: the middle of the
/// trunk and the neck keep their width.
const TORSO_RAMP_START: f32 = 0.04;

/// The Annex 5 centre of an H-Anim joint.
pub fn annex5(name: &str) -> Result<Vec3> {
    joint(name)
        .and_then(|j| j.annex5_centre)
        .map(Vec3::from_array)
        .with_context(|| format!("no Annex 5 centre for {name}"))
}

/// The H-Anim 200x default centre of a joint (used for the face joints, which Annex 5 lacks).
fn hanim_default(name: &str) -> Result<Vec3> {
    joint(name)
        .map(|j| Vec3::from_array(j.hanim_centre))
        .with_context(|| format!("no H-Anim joint {name}"))
}

/// An orthonormal right-handed frame (columns): `primary`, `secondary` made orthogonal to it,
/// and their cross product.
fn frame(primary: Vec3, secondary: Vec3) -> Result<Mat3> {
    let e1 = primary.try_normalize().context("a bone of zero length")?;
    let e2 = (secondary - e1 * secondary.dot(e1))
        .try_normalize()
        .context("a bone frame's second axis runs along the bone")?;
    Ok(Mat3::from_cols(e1, e2, e1.cross(e2)))
}

/// `T(to) · F_to · diag(scales) · F_fromᵀ · T(-from)`: the frame `f_from` at `from` onto the
/// frame `f_to` at `to`, scaling by `scales` along the frame's axes.
fn frame_map(from: Vec3, f_from: Mat3, scales: Vec3, to: Vec3, f_to: Mat3) -> Affine3A {
    let lin = f_to * Mat3::from_diagonal(scales) * f_from.transpose();
    Affine3A::from_mat3_translation(lin, to - lin * from)
}

/// The angle (degrees) of the rotation part of `f_to · f_fromᵀ` about the bone axis, i.e. the
/// roll a limb map adds relative to the shortest turn.
fn roll_degrees(f_from: Mat3, f_to: Mat3) -> f32 {
    let r = f_to * f_from.transpose();
    let shortest = glam::Quat::from_rotation_arc(f_from.x_axis, f_to.x_axis);
    let e2 = shortest * f_from.y_axis;
    let got = r * f_from.y_axis;
    let s = e2.cross(got).dot(f_to.x_axis);
    let c = e2.dot(got);
    s.atan2(c).to_degrees()
}

/// The smooth step 0 → 1 between `a` and `b`.
fn smoothstep(a: f32, b: f32, x: f32) -> f32 {
    let t = ((x - a) / (b - a)).clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

/// The trunk's warp: heights and depths are scaled alike and leaned so that the middle of the
/// hips and the middle of the shoulders land on their Annex 5 places, widths are scaled towards the sides only, from 1 at
/// |x| ≤ [`TORSO_RAMP_START`] to the hip ratio (at hip height) or the shoulder ratio (at shoulder
/// height) at the joints' own |x|, so both hip joints and both shoulder joints land exactly on
/// their Annex 5 centres.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TorsoWarp {
    hip_mh: Vec3,
    hip_h: Vec3,
    shoulder_mh: Vec3,
    shoulder_h: Vec3,
    /// |x| of the MakeHuman hip and shoulder joints.
    hip_half: f32,
    shoulder_half: f32,
    /// Width ratios at the joints.
    hip_ratio: f32,
    shoulder_ratio: f32,
}

impl TorsoWarp {
    fn t(&self, y: f32) -> f32 {
        (y - self.hip_mh.y) / (self.shoulder_mh.y - self.hip_mh.y)
    }

    /// The vertical scale.
    pub fn height_ratio(&self) -> f32 {
        (self.shoulder_h.y - self.hip_h.y) / (self.shoulder_mh.y - self.hip_mh.y)
    }

    /// The image of a MakeHuman-space point.
    pub fn apply(&self, p: Vec3) -> Vec3 {
        let t = self.t(p.y);
        let tc = t.clamp(0.0, 1.0);
        let y = self.hip_h.y + (p.y - self.hip_mh.y) * self.height_ratio();
        // Depth scaled like height about the hips, plus the lean that brings the middle of the
        // shoulders onto its Annex 5 place.
        let k = self.height_ratio();
        let lean = (self.shoulder_h.z - self.hip_h.z) - (self.shoulder_mh.z - self.hip_mh.z) * k;
        let z = self.hip_h.z + (p.z - self.hip_mh.z) * k + lean * t;
        let edge = self.hip_half + (self.shoulder_half - self.hip_half) * tc;
        let ratio = self.hip_ratio + (self.shoulder_ratio - self.hip_ratio) * tc;
        let kx = 1.0 + (ratio - 1.0) * smoothstep(TORSO_RAMP_START, edge, p.x.abs());
        Vec3::new(p.x * kx, y, z)
    }

    /// The Jacobian at `p` (central differences; the warp is C¹).
    pub fn jacobian(&self, p: Vec3) -> Mat3 {
        let h = 1e-4;
        let col = |d: Vec3| (self.apply(p + d) - self.apply(p - d)) / (2.0 * h);
        Mat3::from_cols(col(Vec3::X * h), col(Vec3::Y * h), col(Vec3::Z * h))
    }
}

/// A bone's map.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum BoneMap {
    Affine(Affine3A),
    Torso,
}

/// The maps of all bones, the joint centres of the result, and what was measured on the way.
#[derive(Debug, Clone)]
pub struct Repose {
    /// By bone index.
    pub maps: Vec<BoneMap>,
    pub torso: TorsoWarp,
    /// Uniform scale of the head map.
    pub head_scale: f32,
    /// Every H-Anim joint of `JOINTS` → its centre in the result.
    pub centres: BTreeMap<&'static str, Vec3>,
    /// Lines for the summary: ratios and rolls per limb.
    pub notes: Vec<String>,
}

/// Which map a bone uses (before the maps are built).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
enum Part {
    Torso,
    Neck,
    Head,
    UpperArm(Side),
    ForearmNear(Side),
    ForearmFar(Side),
    Hand(Side),
    Finger(Side, u8, u8),
    Thigh(Side),
    Shin(Side),
    Foot(Side),
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Side {
    Left,
    Right,
}

impl Side {
    /// The MakeHuman cube prefix (`l-`) and the H-Anim prefix (`l_`).
    fn prefixes(self) -> (&'static str, &'static str) {
        match self {
            Side::Left => ("l-", "l_"),
            Side::Right => ("r-", "r_"),
        }
    }
}

fn part_of(mh: &MakeHuman, bone: usize) -> Result<Part> {
    let rig = &mh.rig;
    let name = rig.bones[bone].name.as_str();
    let head = rig.bone("head")?;
    if rig.descends_from(bone, head) {
        return Ok(Part::Head);
    }
    let (side, base) = if let Some(b) = name.strip_suffix(".L") {
        (Some(Side::Left), b)
    } else if let Some(b) = name.strip_suffix(".R") {
        (Some(Side::Right), b)
    } else {
        (None, name)
    };
    let s = || side.with_context(|| format!("bone {name}: expected .L or .R"));
    Ok(match base {
        "root" | "pelvis" | "spine01" | "spine02" | "spine03" | "spine04" | "spine05"
        | "breast" | "clavicle" | "shoulder01" => Part::Torso,
        "neck01" | "neck02" | "neck03" => Part::Neck,
        "upperarm01" | "upperarm02" => Part::UpperArm(s()?),
        "lowerarm01" => Part::ForearmNear(s()?),
        "lowerarm02" => Part::ForearmFar(s()?),
        "wrist" => Part::Hand(s()?),
        "upperleg01" | "upperleg02" => Part::Thigh(s()?),
        "lowerleg01" | "lowerleg02" => Part::Shin(s()?),
        "foot" => Part::Foot(s()?),
        _ if base.starts_with("metacarpal") => Part::Hand(s()?),
        _ if base.starts_with("toe") => Part::Foot(s()?),
        _ if base.starts_with("finger") => {
            let (d, k) = mapping::finger_parts(base)
                .with_context(|| format!("bone {name}: expected fingerN-K"))?;
            mapping::finger_joint(d, k)?;
            Part::Finger(s()?, d, k)
        }
        _ => bail!("bone {name}: no re-posing map for it"),
    })
}

/// MakeHuman joint cube name of finger `d` (1 = thumb), joint `k` (1–4, 4 = tip).
fn finger_cube(p: &str, d: u8, k: u8) -> String {
    format!("{p}finger-{d}-{k}")
}

/// The limb maps of one side.
struct Limbs {
    upper_arm: Affine3A,
    forearm_near: Affine3A,
    forearm_far: Affine3A,
    hand: Affine3A,
    /// `fingers[d-1][k-1]`.
    fingers: [[Affine3A; 3]; 5],
    thigh: Affine3A,
    shin: Affine3A,
    foot: Affine3A,
}

/// Thickness scale for a segment stretched by `along`: the cube root, so a 33 % longer upper
/// arm gets 10 % thicker, not 33 %.
fn across(along: f32) -> f32 {
    along.cbrt()
}

fn limbs(mh: &MakeHuman, side: Side, notes: &mut Vec<String>) -> Result<Limbs> {
    let (m, h) = side.prefixes();
    let mj = |n: &str| mh.joint(&format!("{m}{n}"));
    let aj = |n: &str| annex5(&format!("{h}{n}"));
    let tag = if side == Side::Left { "left" } else { "right" };

    // Arm.
    let (sh, el, wr) = (mj("shoulder")?, mj("elbow")?, mj("hand")?);
    let (a_sh, a_el, a_wr) = (aj("shoulder")?, aj("elbow")?, aj("wrist")?);
    let knuckle = |d: u8| mh.joint(&finger_cube(m, d, 1));
    let (k_index, k_middle, k_pinky) = (knuckle(2)?, knuckle(3)?, knuckle(5)?);
    let (a_index, a_middle, a_pinky) = (aj("index1")?, aj("middle1")?, aj("pinky1")?);
    let across_mh = k_pinky - k_index;
    let across_h = a_pinky - a_index;

    let ua = el - sh;
    let fa = wr - el;
    let ua_h = a_el - a_sh;
    let fa_h = a_wr - a_el;
    let bend_mh = fa - ua * (fa.dot(ua) / ua.length_squared());
    let f_ua = frame(ua, bend_mh)?;
    let f_ua_h = frame(ua_h, FORWARD)?;
    let s_ua = ua_h.length() / ua.length();
    let upper_arm = frame_map(
        sh,
        f_ua,
        Vec3::new(s_ua, across(s_ua), across(s_ua)),
        a_sh,
        f_ua_h,
    );

    let hinge_mh = ua.cross(fa);
    let hinge_h = ua_h.cross(FORWARD);
    let s_fa = fa_h.length() / fa.length();
    let sc_fa = Vec3::new(s_fa, across(s_fa), across(s_fa));
    let f_fa_near = frame(fa, hinge_mh)?;
    let f_fa_near_h = frame(fa_h, hinge_h)?;
    let forearm_near = frame_map(el, f_fa_near, sc_fa, a_el, f_fa_near_h);
    let f_fa_far = frame(fa, across_mh)?;
    let f_fa_far_h = frame(fa_h, across_h)?;
    let forearm_far = frame_map(el, f_fa_far, sc_fa, a_el, f_fa_far_h);
    let elbow_deg = ua.angle_between(fa).to_degrees();
    notes.push(format!(
        "{tag} arm: MakeHuman elbow bent {elbow_deg:.0}°, upper arm ×{s_ua:.3} (roll {:.0}°), \
         forearm ×{s_fa:.3} (near roll {:.0}°, far roll {:.0}°: {:.0}° of pronation spread \
         along the forearm)",
        roll_degrees(f_ua, f_ua_h),
        roll_degrees(f_fa_near, f_fa_near_h),
        roll_degrees(f_fa_far, f_fa_far_h),
        (roll_degrees(f_fa_far, f_fa_far_h) - roll_degrees(f_fa_near, f_fa_near_h)).abs()
    ));

    // Hand: wrist to middle knuckle, knuckle line.
    let d_mh = k_middle - wr;
    let d_h = a_middle - a_wr;
    let f_hand = frame(d_mh, across_mh)?;
    let f_hand_h = frame(d_h, across_h)?;
    let s_len = d_h.length() / d_mh.length();
    let width = |v: Vec3, f: Mat3| v.dot(f.y_axis).abs();
    let s_width = width(across_h, f_hand_h) / width(across_mh, f_hand);
    let s_thick = (s_len * s_width).sqrt();
    let hand = frame_map(
        wr,
        f_hand,
        Vec3::new(s_len, s_width, s_thick),
        a_wr,
        f_hand_h,
    );
    notes.push(format!(
        "{tag} hand: length ×{s_len:.3}, knuckle width ×{s_width:.3}, thickness ×{s_thick:.3}"
    ));

    // Fingers: each phalanx onto its H-Anim segment, keeping the hand's roll (the thumb keeps
    // the palm normal's).
    let palm_mh = d_mh.cross(across_mh);
    let palm_h = d_h.cross(across_h);
    let names = ["thumb", "index", "middle", "ring", "pinky"];
    let mut fingers = [[Affine3A::IDENTITY; 3]; 5];
    for d in 1..=5u8 {
        let name = names[usize::from(d - 1)];
        let mhp: Vec<Vec3> = (1..=4)
            .map(|k| mh.joint(&finger_cube(m, d, k)))
            .collect::<Result<_>>()?;
        let mut hp: Vec<Vec3> = (1..=3)
            .map(|k| aj(&format!("{name}{k}")))
            .collect::<Result<_>>()?;
        // No tip in Annex 5: continue the last segment by MakeHuman's last-phalanx proportion.
        let last = hp[2] - hp[1];
        let prop = (mhp[3] - mhp[2]).length() / (mhp[2] - mhp[1]).length();
        hp.push(hp[2] + last * prop);
        let (sec_mh, sec_h) = if d == 1 {
            (palm_mh, palm_h)
        } else {
            (across_mh, across_h)
        };
        for k in 0..3 {
            let seg = mhp[k + 1] - mhp[k];
            let seg_h = hp[k + 1] - hp[k];
            let s = seg_h.length() / seg.length();
            fingers[usize::from(d - 1)][k] = frame_map(
                mhp[k],
                frame(seg, sec_mh)?,
                Vec3::new(s, s_thick, s_thick),
                hp[k],
                frame(seg_h, sec_h)?,
            );
        }
    }

    // Leg.
    let (hip, knee, ankle) = (mj("upper-leg")?, mj("knee")?, mj("ankle")?);
    let (a_hip, a_knee, a_ankle, a_meta) =
        (aj("hip")?, aj("knee")?, aj("ankle")?, aj("metatarsal")?);
    let seg_map = |from: Vec3, to: Vec3, a_from: Vec3, a_to: Vec3| -> Result<(Affine3A, f32)> {
        let s = (a_to - a_from).length() / (to - from).length();
        Ok((
            frame_map(
                from,
                frame(to - from, FORWARD)?,
                Vec3::new(s, across(s), across(s)),
                a_from,
                frame(a_to - a_from, FORWARD)?,
            ),
            s,
        ))
    };
    let (thigh, s_thigh) = seg_map(hip, knee, a_hip, a_knee)?;
    let (shin, s_shin) = seg_map(knee, ankle, a_knee, a_ankle)?;

    // Foot: ankle to the mean of the toes' first joints (the ball of the foot, H-Anim
    // metatarsal), measured on the ground plane: turned about the vertical so it points where
    // the H-Anim foot points (forward), scaled to the H-Anim length along it, and scaled
    // vertically so that the sole lands on y = 0 (which leaves the MakeHuman ball of the foot
    // 8 mm above the Annex 5 metatarsal height of 9 mm: the sole wins).
    let toes: Vec<Vec3> = (1..=5)
        .map(|t| mh.joint(&format!("{m}toe-{t}-1")))
        .collect::<Result<_>>()?;
    let ball = toes.iter().copied().sum::<Vec3>() / toes.len() as f32;
    let flat = |v: Vec3| Vec3::new(v.x, 0.0, v.z);
    let f_foot = frame(flat(ball - ankle), Vec3::Y)?;
    let f_foot_h = frame(flat(a_meta - a_ankle), Vec3::Y)?;
    let s_foot = flat(a_meta - a_ankle).length() / flat(ball - ankle).length();
    let foot_vertices = foot_vertices(mh, side)?;
    let height = solve_foot_height(mh, &foot_vertices, |s2| {
        frame_map(
            ankle,
            f_foot,
            Vec3::new(s_foot, s2, across(s_foot)),
            a_ankle,
            f_foot_h,
        )
    })?;
    let foot = frame_map(
        ankle,
        f_foot,
        Vec3::new(s_foot, height, across(s_foot)),
        a_ankle,
        f_foot_h,
    );
    let toe_out = flat(ball - ankle).angle_between(Vec3::Z).to_degrees();
    notes.push(format!(
        "{tag} leg: MakeHuman knee→ankle {:.0}° off vertical, foot turned out {toe_out:.0}°; \
         thigh ×{s_thigh:.3}, shin ×{s_shin:.3}, foot length ×{s_foot:.3}, height \
         ×{height:.3} (sole on y = 0)",
        (ankle - knee).angle_between(Vec3::NEG_Y).to_degrees()
    ));

    Ok(Limbs {
        upper_arm,
        forearm_near,
        forearm_far,
        hand,
        fingers,
        thigh,
        shin,
        foot,
    })
}

/// Base-mesh body vertices whose heaviest bone is the foot or a toe of `side`.
fn foot_vertices(mh: &MakeHuman, side: Side) -> Result<Vec<u32>> {
    let mut out = Vec::new();
    for &v in &mh.body_vertices {
        let Some(&(b, _)) = mh.rig.weights[v as usize]
            .iter()
            .max_by(|a, b| a.1.total_cmp(&b.1))
        else {
            continue;
        };
        if part_of(mh, b)? == Part::Foot(side) {
            out.push(v);
        }
    }
    ensure!(!out.is_empty(), "no vertices on the foot");
    Ok(out)
}

/// The foot's height scale that puts its lowest vertex on y = 0 (bisection: the lowest point
/// falls as the height grows).
fn solve_foot_height(
    mh: &MakeHuman,
    vertices: &[u32],
    map: impl Fn(f32) -> Affine3A,
) -> Result<f32> {
    let lowest = |s: f32| {
        let m = map(s);
        vertices
            .iter()
            .map(|&v| m.transform_point3(mh.positions[v as usize]).y)
            .fold(f32::INFINITY, f32::min)
    };
    let (mut lo, mut hi) = (0.5f32, 2.0f32);
    ensure!(
        lowest(lo) > 0.0 && lowest(hi) < 0.0,
        "the foot cannot be fitted to the ground by a height scale between 0.5 and 2"
    );
    for _ in 0..40 {
        let mid = 0.5 * (lo + hi);
        if lowest(mid) > 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Ok(0.5 * (lo + hi))
}

impl Repose {
    /// Builds every bone's map from the rig, the joint cubes and the Annex 5 table.
    pub fn new(mh: &MakeHuman) -> Result<Repose> {
        let mut notes = Vec::new();
        let mid = |a: Vec3, b: Vec3| 0.5 * (a + b);
        let hip_mh = mid(mh.joint("l-upper-leg")?, mh.joint("r-upper-leg")?);
        let sh_mh = mid(mh.joint("l-shoulder")?, mh.joint("r-shoulder")?);
        let hip_h = mid(annex5("l_hip")?, annex5("r_hip")?);
        let sh_h = mid(annex5("l_shoulder")?, annex5("r_shoulder")?);
        let hip_half = mh.joint("l-upper-leg")?.x;
        let sh_half = mh.joint("l-shoulder")?.x;
        ensure!(
            hip_half > TORSO_RAMP_START && sh_half > TORSO_RAMP_START && sh_mh.y > hip_mh.y,
            "unexpected MakeHuman hip/shoulder joints"
        );
        let torso = TorsoWarp {
            hip_mh,
            hip_h,
            shoulder_mh: sh_mh,
            shoulder_h: sh_h,
            hip_half,
            shoulder_half: sh_half,
            hip_ratio: annex5("l_hip")?.x / hip_half,
            shoulder_ratio: annex5("l_shoulder")?.x / sh_half,
        };
        notes.push(format!(
            "trunk: height ×{:.3}, width at the hips ×{:.3}, at the shoulders ×{:.3}",
            torso.height_ratio(),
            torso.hip_ratio,
            torso.shoulder_ratio
        ));

        // Head: the head joint onto skullbase, eyes as far apart as the H-Anim eyeball joints.
        let head_mh = mh.joint("head")?;
        let skullbase = annex5("skullbase")?;
        let es_h = hanim_default("l_eyeball_joint")?.distance(hanim_default("r_eyeball_joint")?);
        let es_mh = mh.eyes[0].centre.distance(mh.eyes[1].centre);
        let head_scale = es_h / es_mh;
        let head =
            Affine3A::from_scale(Vec3::splat(head_scale)) * Affine3A::from_translation(-head_mh);
        let head = Affine3A::from_translation(skullbase) * head;
        notes.push(format!(
            "head: ×{head_scale:.3} (eye separation {es_mh:.4} m → {es_h:.4} m)"
        ));

        // Neck: MakeHuman neck joint onto the trunk's image of it, head joint onto skullbase.
        let neck_mh = mh.joint("neck")?;
        let neck_h = torso.apply(neck_mh);
        let s_neck = (skullbase - neck_h).length() / (head_mh - neck_mh).length();
        let r_neck = glam::Quat::from_rotation_arc(
            (head_mh - neck_mh).normalize(),
            (skullbase - neck_h).normalize(),
        );
        let neck = Affine3A::from_translation(neck_h)
            * Affine3A::from_quat(r_neck)
            * Affine3A::from_scale(Vec3::splat(s_neck))
            * Affine3A::from_translation(-neck_mh);
        notes.push(format!(
            "neck: ×{s_neck:.3}, turned {:.1}°",
            r_neck.angle_between(glam::Quat::IDENTITY).to_degrees()
        ));

        let left = limbs(mh, Side::Left, &mut notes)?;
        let right = limbs(mh, Side::Right, &mut notes)?;
        let side = |s: Side| if s == Side::Left { &left } else { &right };
        let mut maps = Vec::with_capacity(mh.rig.bones.len());
        for b in 0..mh.rig.bones.len() {
            maps.push(match part_of(mh, b)? {
                Part::Torso => BoneMap::Torso,
                Part::Neck => BoneMap::Affine(neck),
                Part::Head => BoneMap::Affine(head),
                Part::UpperArm(s) => BoneMap::Affine(side(s).upper_arm),
                Part::ForearmNear(s) => BoneMap::Affine(side(s).forearm_near),
                Part::ForearmFar(s) => BoneMap::Affine(side(s).forearm_far),
                Part::Hand(s) => BoneMap::Affine(side(s).hand),
                Part::Finger(s, d, k) => {
                    BoneMap::Affine(side(s).fingers[usize::from(d - 1)][usize::from(k - 1)])
                }
                Part::Thigh(s) => BoneMap::Affine(side(s).thigh),
                Part::Shin(s) => BoneMap::Affine(side(s).shin),
                Part::Foot(s) => BoneMap::Affine(side(s).foot),
            });
        }

        // Joint centres: Annex 5 where it has one; the face joints from the mesh.
        let jaw_pivot = head.transform_point3(mh.rig.bones[mh.rig.bone("jaw")?].head);
        let eye = [
            head.transform_point3(mh.eyes[0].centre),
            head.transform_point3(mh.eyes[1].centre),
        ];
        let mut centres = BTreeMap::new();
        for j in JOINTS {
            let c = match (j.annex5_centre, j.name) {
                (Some(c), _) => Vec3::from_array(c),
                (None, "temporomandibular") => jaw_pivot,
                (None, "l_eyeball_joint" | "l_eyelid_joint") => eye[0],
                (None, "r_eyeball_joint" | "r_eyelid_joint") => eye[1],
                (None, "l_eyebrow_joint" | "r_eyebrow_joint") => {
                    let (e, ball) = if j.name.starts_with("l_") {
                        (eye[0], "l_eyeball_joint")
                    } else {
                        (eye[1], "r_eyeball_joint")
                    };
                    e + (Vec3::from_array(j.hanim_centre) - hanim_default(ball)?)
                }
                (None, other) => bail!("no rule places joint {other}"),
            };
            centres.insert(j.name, c);
        }

        Ok(Repose {
            maps,
            torso,
            head_scale,
            centres,
            notes,
        })
    }

    /// A bone map applied to a point.
    fn apply(&self, bone: usize, p: Vec3) -> Vec3 {
        match self.maps[bone] {
            BoneMap::Affine(m) => m.transform_point3(p),
            BoneMap::Torso => self.torso.apply(p),
        }
    }

    fn linear(&self, bone: usize, p: Vec3) -> Mat3 {
        match self.maps[bone] {
            BoneMap::Affine(m) => Mat3::from(m.matrix3),
            BoneMap::Torso => self.torso.jacobian(p),
        }
    }

    /// Where a MakeHuman-space point with these bone weights goes (weights need not sum to 1).
    pub fn point(&self, weights: &[(usize, f32)], p: Vec3) -> Result<Vec3> {
        let total: f32 = weights.iter().map(|w| w.1).sum();
        ensure!(total > 0.0, "a vertex without weights");
        Ok(weights
            .iter()
            .map(|&(b, w)| self.apply(b, p) * (w / total))
            .sum())
    }

    /// The local linear part of the deformation at `p` (the blend of the maps' Jacobians),
    /// which carries morph-target deltas into the re-posed mesh.
    pub fn jacobian(&self, weights: &[(usize, f32)], p: Vec3) -> Result<Mat3> {
        let total: f32 = weights.iter().map(|w| w.1).sum();
        ensure!(total > 0.0, "a vertex without weights");
        let mut m = Mat3::ZERO;
        for &(b, w) in weights {
            m += self.linear(b, p) * (w / total);
        }
        Ok(m)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frame_map_takes_one_frame_onto_the_other() {
        let f1 = frame(Vec3::new(1.0, -1.0, 0.0), Vec3::Z).unwrap();
        let f2 = frame(Vec3::NEG_Y, Vec3::Z).unwrap();
        let from = Vec3::new(0.2, 1.3, 0.0);
        let to = Vec3::new(0.2, 1.4, -0.03);
        let m = frame_map(from, f1, Vec3::new(2.0, 1.0, 1.0), to, f2);
        assert!(m.transform_point3(from).distance(to) < 1e-6);
        // One unit along the first bone axis becomes two units along the second.
        let along = from + Vec3::new(1.0, -1.0, 0.0).normalize();
        assert!(m.transform_point3(along).distance(to + Vec3::NEG_Y * 2.0) < 1e-5);
        // The rotation is proper (no mirror).
        assert!((f2 * f1.transpose()).determinant() > 0.99);
        assert!(roll_degrees(f1, f2).abs() < 1e-3);
        assert!(frame(Vec3::X, Vec3::X).is_err());
        assert!(frame(Vec3::ZERO, Vec3::Y).is_err());
    }

    #[test]
    fn torso_warp_puts_hips_and_shoulders_on_their_centres() {
        let w = TorsoWarp {
            hip_mh: Vec3::new(0.0, 0.86, 0.012),
            hip_h: Vec3::new(0.0, 0.94, 0.0),
            shoulder_mh: Vec3::new(0.0, 1.34, 0.015),
            shoulder_h: Vec3::new(0.0, 1.46, -0.026),
            hip_half: 0.11,
            shoulder_half: 0.17,
            hip_ratio: 0.87,
            shoulder_ratio: 1.17,
        };
        let l_hip = w.apply(Vec3::new(0.11, 0.86, 0.012));
        assert!(l_hip.distance(Vec3::new(0.11 * 0.87, 0.94, 0.0)) < 1e-6);
        let r_sh = w.apply(Vec3::new(-0.17, 1.34, 0.015));
        assert!(r_sh.distance(Vec3::new(-0.17 * 1.17, 1.46, -0.026)) < 1e-6);
        // The middle keeps its width; the Jacobian there is the height scale and 1 across.
        let j = w.jacobian(Vec3::new(0.0, 1.1, 0.05));
        assert!((j.x_axis.x - 1.0).abs() < 1e-3);
        assert!((j.y_axis.y - w.height_ratio()).abs() < 1e-3);
        assert!(smoothstep(0.0, 1.0, 2.0) == 1.0 && smoothstep(0.0, 1.0, -1.0) == 0.0);
    }
}

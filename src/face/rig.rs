//! [`FaceRig`]: what each low-level FAP moves on one avatar, and the per-frame deformation
//! (`docs/BODY-AND-FACE.md` §3, §4.3, §4.6; `docs/AVATAR.md`, "Deformation near region
//! borders").
//!
//! * Translation FAPs move their feature point by `value × FAPU` along the signed axis of
//!   Annex 1 (`standard::fap`), exactly: the point's own weight is 1. The surrounding skin
//!   follows with a raised-cosine weight `½(1 + cos(π d / R))` (d: rest distance to the point,
//!   R: the zone radius of the point's region, a fraction of the model's FAPU distances), over the
//!   vertices the face regions allow ([`super::regions`]), smoothed over the mesh's edges and
//!   made to interpolate between the points of one region (each point 1 at itself, 0 at the
//!   others).
//! * The jaw (FAPs 3, 14, 15 on point 2.1) is a rigid motion of what is skinned to
//!   `temporomandibular`: a rotation about the jaw pivot that opens the mouth, plus the
//!   translation that puts 2.1 where the FAPs say, within what a jaw can do. Lower-lip FAPs then
//!   add to the jaw-driven lip (§3).
//! * Eyeball FAPs 23–26 rotate the eyes about their centres (yaw + = gaze to the face's left for
//!   both eyes, pitch + = down); 27–28 push them along +Z (ES); 29–30 scale the pupil rims
//!   (IRISD, on the pupil diameter).
//! * Head FAPs 48–50 rotate the head on top of the skullbase BAPs (§3): `Rz · Ry · Rx`.
//! * Eyelids (FAPs 19–22) turn over the eyeball about the eye's horizontal axis, so that
//!   top + bottom = 1024 IRISD closes the eye; what other zones push into the eye is put back.
//! * Tongue roll (47) turns the tongue's sides about its midline.
//! * Last, the fold guard ([`super::fold_guard`]) unfolds what strong values fold, taking
//!   turns with the seams ([`super::seams`]), which let the field cross the borders of the
//!   `face` region and the eyelids without a step.

use std::collections::BTreeMap;

use glam::{EulerRot, Mat4, Quat, Vec3};

use super::FaceError;
use super::fapu::Fapu0;
use super::fold_guard::{FoldGuard, FoldScratch};
use super::highlevel;
use super::regions::{FpRegion, confined, excluded, fp_region};
use super::seams::Seams;
use crate::anim::{Expression, Viseme};
use crate::avatar::{Avatar, AvatarMesh, FaceJoints, FpVertex};
use crate::standard::NUM_FAPS;
use crate::standard::fap::{FAPS, FapMotion};

/// What one FAP drives.
#[derive(Debug, Clone, PartialEq)]
enum Channel {
    /// Not bound on this model (its feature point is missing), or high-level.
    None,
    /// Offsets `value × step × w` on the zone's vertices of `mesh`.
    Zone {
        mesh: usize,
        step: Vec3,
        zone: Vec<(u32, f32)>,
    },
    /// Displacement of point 2.1 per unit value.
    Jaw(Vec3),
    /// An eyelid of the body mesh turning over its eyeball about the eye's horizontal axis:
    /// the feature point turns so that its height changes by `step` (model units per value,
    /// positive up) on the circle of `radius` about the eye's centre where it stands at `elevation`
    /// (radians above the eye's horizontal plane); every vertex of `zone` turns by its share
    /// of that angle (its rest position relative to the eye's centre beside it).
    Lid {
        elevation: f32,
        radius: f32,
        step: f32,
        zone: Vec<(u32, f32, Vec3)>,
    },
    /// Eye rotation: side and axis (radians per unit value along the axis).
    EyeRotate(usize, Vec3),
    /// Eye thrust along +Z per unit value.
    EyeThrust(usize, f32),
    /// Pupil diameter change per unit value.
    Pupil(usize, f32),
    /// Head rotation axis (radians per unit).
    Head(Vec3),
    /// Tongue roll, radians per unit.
    TongueRoll(f32),
}

/// The jaw of this model.
#[derive(Debug, Clone, PartialEq)]
struct JawRig {
    /// Rest position of 2.1.
    chin: Vec3,
    /// The pivot (temporomandibular joint centre).
    pivot: Vec3,
    /// Skin weight of the chin vertex on the jaw joint: the jaw's motion is scaled by 1/w so
    /// that 2.1 itself moves by exactly the FAP displacement.
    chin_weight: f32,
}

/// One eye: centre and the pupil rim.
#[derive(Debug, Clone, PartialEq, Default)]
struct EyeRig {
    centre: Vec3,
    radius: f32,
    pupil_centre: Vec3,
    pupil_radius: f32,
}

/// The tongue: mesh, vertices, midline.
#[derive(Debug, Clone, PartialEq)]
struct TongueRig {
    mesh: usize,
    /// Vertices off the midline: (vertex, signed distance from the midline in x, rest position).
    sides: Vec<(u32, f32, Vec3)>,
    /// A point on the midline axis (the roll axis is +Z through it).
    axis_point: Vec3,
}

/// A face bound to one avatar.
#[derive(Debug, Clone, PartialEq)]
pub struct FaceRig {
    fapu: Fapu0,
    channels: Vec<Channel>,
    /// Rest positions of the bound feature points.
    points: BTreeMap<String, (FpVertex, Vec3)>,
    jaw: Option<JawRig>,
    eyes: [Option<EyeRig>; 2],
    eyes_mesh: Option<usize>,
    /// Pupil rim vertices of the eyes mesh and their rest offset from the pupil centre in the
    /// eye's xy plane.
    pupils: [Vec<(u32, Vec3)>; 2],
    tongue: Option<TongueRig>,
    /// Eyelid vertices of the body mesh with their rest positions, per eye, kept outside the
    /// eyeball.
    lids: [Vec<(u32, Vec3)>; 2],
    /// The last pass over the face's offsets (no folds, no crushed edges).
    fold_guard: Option<FoldGuard>,
    body_mesh: usize,
    mesh_sizes: Vec<usize>,
}

/// One frame of face deformation.
#[derive(Debug, Clone, PartialEq)]
pub struct FaceDeform {
    /// Per avatar mesh: one rest-frame offset per vertex, or empty when the face moves nothing
    /// of that mesh.
    pub offsets: Vec<Vec<Vec3>>,
    /// Jaw, eye and head motions for [`crate::avatar::AvatarRig::pose_into`].
    pub joints: FaceJoints,
    /// The low-level FAP values applied (visemes and expressions expanded), FAP n at `[n-1]`.
    pub faps: [f32; NUM_FAPS],
    /// Buffers of the fold guard, kept between frames.
    scratch: FoldScratch,
}

impl FaceDeform {
    /// No deformation, for an avatar of `meshes` meshes (offsets are sized on first use).
    pub fn neutral(meshes: usize) -> FaceDeform {
        FaceDeform {
            offsets: vec![Vec::new(); meshes],
            joints: FaceJoints::default(),
            faps: [0.0; NUM_FAPS],
            scratch: FoldScratch::default(),
        }
    }
}

impl FaceRig {
    /// Binds the face of `avatar` (its `extras.mpeg4` binding, `docs/AVATAR.md`).
    pub fn new(avatar: &Avatar) -> Result<FaceRig, FaceError> {
        let binding = avatar.face.as_ref().ok_or(FaceError::NoBinding)?;
        let body = binding.mesh;
        let pos = |v: &FpVertex| avatar.meshes[v.mesh].positions[v.vertex as usize];
        let points: BTreeMap<String, (FpVertex, Vec3)> = binding
            .feature_points
            .iter()
            .map(|(l, v)| (l.clone(), (*v, pos(v))))
            .collect();
        let rest: BTreeMap<String, Vec3> =
            points.iter().map(|(l, (_, p))| (l.clone(), *p)).collect();
        let fapu = Fapu0::measure(&rest)?;

        // Region name → geodesic distance of every body vertex from the region, for the zone
        // rules (0 inside; beyond `REGION_REACH` ES0, infinite).
        let neighbours = avatar.meshes[body].neighbours();
        let in_region = RegionFields::new(
            &avatar.meshes[body].positions,
            &neighbours,
            &binding.regions,
            REGION_REACH * fapu.es,
        );

        let jaw_joint = avatar.joint_for("temporomandibular");
        let jaw = bind_jaw(avatar, &points, jaw_joint);
        let eyes_mesh = binding.eyes_mesh;
        let eyes = bind_eyes(avatar, eyes_mesh, &binding.pupils);
        let lids = lid_vertices(&avatar.meshes[body].positions, &binding.regions);
        let pupils = [0, 1].map(|side| match (eyes_mesh, &eyes[side]) {
            (Some(em), Some(e)) => {
                pupil_rim(&avatar.meshes[em].positions, &binding.pupils[side], e)
            }
            _ => Vec::new(),
        });
        let tongue = points
            .get("6.1")
            .filter(|(fpv, _)| fpv.mesh != body)
            .map(|(fpv, tip)| bind_tongue(&avatar.meshes[fpv.mesh], *fpv, *tip));

        let mut rig = FaceRig {
            fapu,
            channels: Vec::with_capacity(NUM_FAPS),
            points,
            jaw,
            eyes,
            eyes_mesh,
            pupils,
            tongue,
            lids,
            fold_guard: None,
            body_mesh: body,
            mesh_sizes: avatar.meshes.iter().map(|m| m.positions.len()).collect(),
        };
        for def in FAPS.iter() {
            let ch = rig.channel(def, avatar, &in_region);
            rig.channels.push(ch);
        }
        rig.smooth_zones(&avatar.meshes[body].positions, &neighbours, ZONE_SMOOTHING);
        rig.interpolate_zones();
        rig.fold_guard = rig
            .bind_fold_guard(avatar, binding.regions.get("face"), jaw_joint)
            .map(|g| {
                let borders: Vec<&[u32]> = SEAM_REGIONS
                    .iter()
                    .filter_map(|r| binding.regions.get(*r).map(Vec::as_slice))
                    .collect();
                let seams = Seams::new(&neighbours, &borders, &g.guarded(), g.points());
                g.with_seams(seams)
            });
        Ok(rig)
    }

    /// The FAPU distances of this model.
    pub fn fapu(&self) -> Fapu0 {
        self.fapu
    }

    /// Labels of the bound feature points.
    pub fn feature_points(&self) -> impl Iterator<Item = &str> {
        self.points.keys().map(String::as_str)
    }

    /// The vertex and rest position of a feature point.
    pub fn feature_point(&self, label: &str) -> Option<(FpVertex, Vec3)> {
        self.points.get(label).copied()
    }

    /// Whether FAP `n` (1–68) moves anything on this model.
    pub fn drives(&self, n: u8) -> bool {
        match n {
            1 | 2 => true,
            _ => self
                .channels
                .get(usize::from(n).wrapping_sub(1))
                .is_some_and(|c| *c != Channel::None),
        }
    }

    fn channel(
        &self,
        def: &crate::standard::fap::FapDef,
        avatar: &Avatar,
        in_region: &RegionFields,
    ) -> Channel {
        let unit = self.fapu.unit(def.units);
        match (def.number, def.motion) {
            (23 | 25, FapMotion::Rotate(a)) if self.eyes[0].is_some() => {
                Channel::EyeRotate(0, a.vector() * unit)
            }
            (24 | 26, FapMotion::Rotate(a)) if self.eyes[1].is_some() => {
                Channel::EyeRotate(1, a.vector() * unit)
            }
            (27, _) if self.eyes[0].is_some() => Channel::EyeThrust(0, unit),
            (28, _) if self.eyes[1].is_some() => Channel::EyeThrust(1, unit),
            (29, FapMotion::Dilate) if self.pupil_ok(0) => Channel::Pupil(0, unit),
            (30, FapMotion::Dilate) if self.pupil_ok(1) => Channel::Pupil(1, unit),
            (48..=50, FapMotion::Rotate(a)) if avatar.joint_for("skullbase").is_some() => {
                Channel::Head(a.vector() * unit)
            }
            (47, FapMotion::TongueRoll) if self.tongue.is_some() => Channel::TongueRoll(unit),
            (3 | 14 | 15, FapMotion::Translate(a)) if self.jaw.is_some() => {
                Channel::Jaw(a.vector() * unit)
            }
            (_, FapMotion::Translate(a)) => {
                let Some(label) = def.feature_point else {
                    return Channel::None;
                };
                let Some((fpv, centre)) = self.points.get(label) else {
                    return Channel::None;
                };
                let region = fp_region(label);
                let zone = self.zone(avatar, *fpv, *centre, region, in_region);
                if let Some(eye) = self.lid_eye(label).filter(|_| fpv.mesh == self.body_mesh)
                    && let Some(zone) = self.lid_zone(avatar, *fpv, region, eye, in_region)
                {
                    let q = *centre - eye;
                    return Channel::Lid {
                        elevation: q.y.atan2(q.z),
                        radius: q.y.hypot(q.z),
                        step: a.vector().y * self.fapu.unit(def.units),
                        zone,
                    };
                }
                Channel::Zone {
                    mesh: fpv.mesh,
                    step: a.vector() * unit,
                    zone,
                }
            }
            _ => Channel::None,
        }
    }

    /// The fold guard over what the face moves on the body mesh: the `face` region and every
    /// vertex a zone or an eyelid reaches (the ears lie outside the face region).
    fn bind_fold_guard(
        &self,
        avatar: &Avatar,
        face: Option<&Vec<u32>>,
        jaw_joint: Option<usize>,
    ) -> Option<FoldGuard> {
        let m = &avatar.meshes[self.body_mesh];
        let mut moved: Vec<u32> = face?.clone();
        for ch in &self.channels {
            match ch {
                Channel::Zone { mesh, zone, .. } if *mesh == self.body_mesh => {
                    moved.extend(zone.iter().map(|z| z.0));
                }
                Channel::Lid { zone, .. } => moved.extend(zone.iter().map(|z| z.0)),
                _ => {}
            }
        }
        moved.sort_unstable();
        moved.dedup();
        let jaw_weight = (0..m.positions.len())
            .map(|i| jaw_joint.map_or(0.0, |k| m.weight_on(i, k as u16)))
            .collect();
        let points: Vec<u32> = self
            .points
            .values()
            .filter(|(v, _)| v.mesh == self.body_mesh)
            .map(|(v, _)| v.vertex)
            .collect();
        Some(FoldGuard::new(
            &m.positions,
            &moved,
            m.triangles(),
            &points,
            jaw_weight,
        ))
    }

    /// Smooths the weights of every body-mesh zone (and eyelid turn) by `rounds` umbrella
    /// steps over the mesh's edges, then scales them back to the feature point's own weight: where a zone is
    /// cut by a region's border or ends at its radius the weight bends over a few edges instead
    /// of breaking. The mouth's slit and the eyes' openings have no edges across them, so the
    /// lips and lids stay apart.
    fn smooth_zones(&mut self, positions: &[Vec3], neighbours: &[Vec<u32>], rounds: usize) {
        let n = self.mesh_sizes[self.body_mesh];
        let mut w = vec![0f32; n];
        let mut next = vec![0f32; n];
        let mut live = vec![false; n];
        for k in 0..self.channels.len() {
            // The feature point's vertex comes first in a zone and in a lid's turn.
            let list: Vec<(u32, f32)> = match &self.channels[k] {
                Channel::Zone { mesh, zone, .. } if *mesh == self.body_mesh => zone.clone(),
                Channel::Lid { zone, .. } => zone.iter().map(|z| (z.0, z.1)).collect(),
                _ => continue,
            };
            let Some(&(fixed, held)) = list.first() else {
                continue;
            };
            let mut support: Vec<u32> = Vec::new();
            for &(i, x) in &list {
                w[i as usize] = x;
                if !live[i as usize] {
                    live[i as usize] = true;
                    support.push(i);
                }
            }
            for _ in 0..rounds {
                let grown = support.len();
                for s in 0..grown {
                    for &j in &neighbours[support[s] as usize] {
                        if !live[j as usize] {
                            live[j as usize] = true;
                            support.push(j);
                        }
                    }
                }
                for &i in &support {
                    let ns = &neighbours[i as usize];
                    next[i as usize] = if ns.is_empty() {
                        w[i as usize]
                    } else {
                        let mean = ns.iter().map(|&j| w[j as usize]).sum::<f32>() / ns.len() as f32;
                        w[i as usize] + 0.5 * (mean - w[i as usize])
                    };
                }
                for &i in &support {
                    w[i as usize] = next[i as usize];
                }
            }
            // Scaled back so that the point keeps its weight (holding it during the steps would
            // leave a spike at the point).
            let scale = if w[fixed as usize] > 1e-3 {
                held / w[fixed as usize]
            } else {
                1.0
            };
            let mut smoothed: Vec<(u32, f32)> = vec![(fixed, held)];
            smoothed.extend(
                support
                    .iter()
                    .filter(|&&i| i != fixed && w[i as usize] * scale > 1e-4)
                    .map(|&i| (i, w[i as usize] * scale)),
            );
            for &i in &support {
                w[i as usize] = 0.0;
                live[i as usize] = false;
            }
            match &mut self.channels[k] {
                Channel::Zone { zone, .. } => *zone = smoothed,
                Channel::Lid { zone, .. } => {
                    // The eye's centre, from any vertex's rest position and its offset from it.
                    let Some(&(i0, _, q0)) = zone.first() else {
                        continue;
                    };
                    let centre = positions[i0 as usize] - q0;
                    *zone = smoothed
                        .into_iter()
                        .map(|(i, x)| (i, x, positions[i as usize] - centre))
                        .collect();
                }
                _ => {}
            }
        }
    }

    /// Makes the zones of the feature points of one region interpolate: each point's zone is
    /// replaced by its cardinal combination of the region's raised cosines, 1 at the point and 0
    /// at the region's other points, so that overlapping zones (inner and outer lip) move each
    /// point by exactly its own FAPs and the skin between them in between, without the sum
    /// overshooting.
    fn interpolate_zones(&mut self) {
        // A group: the points of one region on one contour (the inner lip's 2.x, the outer
        // lip's 8.x) whose FAPs move them along the same axis.
        type Key = (usize, String, String, usize);
        let mut groups: BTreeMap<Key, Vec<(u32, usize)>> = BTreeMap::new();
        for (k, def) in FAPS.iter().enumerate() {
            if let (Channel::Zone { mesh, zone, step }, Some(label)) =
                (&self.channels[k], def.feature_point)
            {
                let contour = label.split('.').next().unwrap_or("").to_string();
                let axis = (0..3)
                    .max_by(|&a, &b| step[a].abs().total_cmp(&step[b].abs()))
                    .unwrap_or(0);
                let key = (*mesh, format!("{:?}", fp_region(label)), contour, axis);
                groups.entry(key).or_default().push((zone[0].0, k));
            }
        }
        for ((mesh, ..), members) in groups {
            let mut points: Vec<u32> = members.iter().map(|m| m.0).collect();
            points.sort_unstable();
            points.dedup();
            if points.len() < 2 {
                continue;
            }
            let n = self.mesh_sizes[mesh];
            // Dense raised cosine per point (any FAP on the point has the same zone).
            let phi: Vec<Vec<f32>> = points
                .iter()
                .map(|p| {
                    let k = members.iter().find(|m| m.0 == *p).unwrap().1;
                    let mut f = vec![0f32; n];
                    if let Channel::Zone { zone, .. } = &self.channels[k] {
                        for &(i, w) in zone {
                            f[i as usize] = w;
                        }
                    }
                    f
                })
                .collect();
            let k = points.len();
            // Points that nearly coincide (a mouth corner's inner and outer points, a
            // millimetre apart) cannot hold each other still: they are left out of each
            // other's conditions and move together.
            let mut a: Vec<Vec<f64>> = (0..k)
                .map(|r| {
                    (0..k)
                        .map(|c| {
                            let x = phi[c][points[r] as usize];
                            if r == c || x < COINCIDENT_WEIGHT {
                                f64::from(x)
                            } else {
                                0.0
                            }
                        })
                        .collect()
                })
                .collect();
            let Some(inv) = invert(&mut a) else { continue };
            for (pa, &p) in points.iter().enumerate() {
                let mut w = vec![0f32; n];
                for (b, f) in phi.iter().enumerate() {
                    let c = inv[b][pa] as f32;
                    if c != 0.0 {
                        for (wi, fi) in w.iter_mut().zip(f) {
                            *wi += c * fi;
                        }
                    }
                }
                let own = w[p as usize];
                if own.is_nan() || own <= 0.1 {
                    continue;
                }
                let mut zone = vec![(p, 1.0)];
                zone.extend(
                    w.iter()
                        .enumerate()
                        .filter(|(i, x)| *i as u32 != p && (*x / own).abs() > 1e-4)
                        .map(|(i, x)| (i as u32, *x / own)),
                );
                for m in members.iter().filter(|m| m.0 == p) {
                    if let Channel::Zone { zone: z, .. } = &mut self.channels[m.1] {
                        *z = zone.clone();
                    }
                }
            }
        }
    }

    /// For an eyelid point (3.1–3.4) in front of a bound eye: the eye's centre.
    fn lid_eye(&self, label: &str) -> Option<Vec3> {
        let side = match label {
            "3.1" | "3.3" => 0,
            "3.2" | "3.4" => 1,
            _ => return None,
        };
        let eye = self.eyes[side].as_ref()?;
        let q = self.points.get(label)?.1 - eye.centre;
        (q.z > 0.0).then_some(eye.centre)
    }

    /// The vertices of an eyelid's region that turn with it, each with its share of the turn
    /// at the feature point and its rest position relative to the eye's centre: the share
    /// rises from 0 at the region's border (the crease, the eye's corners, where the other lid
    /// begins) to 1 at the feature point's geodesic depth, and follows the lids' opening along
    /// the eye, a raised cosine from the feature point to 0 at the eye's corners.
    fn lid_zone(
        &self,
        avatar: &Avatar,
        fpv: FpVertex,
        region: FpRegion,
        eye: Vec3,
        in_region: &RegionFields,
    ) -> Option<Vec<(u32, f32, Vec3)>> {
        let (this, other) = match region {
            FpRegion::UpperEyelid(s) => (confined(region)?, confined(FpRegion::LowerEyelid(s))?),
            FpRegion::LowerEyelid(s) => (confined(region)?, confined(FpRegion::UpperEyelid(s))?),
            _ => return None,
        };
        let field = in_region.fields.get(this)?;
        let ps = &avatar.meshes[fpv.mesh].positions;
        let depth = field.inside[fpv.vertex as usize];
        if !(depth.is_finite() && depth > 0.0) {
            return None;
        }
        let regions = &avatar.face.as_ref()?.regions;
        let (mine, theirs) = (regions.get(this)?, regions.get(other)?);
        let upper = matches!(region, FpRegion::UpperEyelid(_));
        let (top, bottom) = if upper {
            (mine, theirs)
        } else {
            (theirs, mine)
        };
        let profile = LidOpening::measure(ps, top, bottom, eye)?;
        let x_point = ps[fpv.vertex as usize].x;
        let fade = self.fapu.es * LID_FADE;
        let point = (fpv.vertex, 1.0, ps[fpv.vertex as usize] - eye);
        Some(
            std::iter::once(point)
                .chain(
                    (0..ps.len() as u32)
                        .filter(|&i| i != fpv.vertex)
                        .filter_map(|i| {
                            let s = field.signed(i as usize);
                            if s >= fade {
                                return None;
                            }
                            let q = ps[i as usize] - eye;
                            let depth_share = 1.0 - smoothstep(-depth, fade, s);
                            let w = depth_share * profile.share(ps[i as usize].x, x_point);
                            (w > 1e-4).then_some((i, w, q))
                        }),
                )
                .collect(),
        )
    }

    fn pupil_ok(&self, side: usize) -> bool {
        self.eyes_mesh.is_some()
            && !self.pupils[side].is_empty()
            && self.eyes[side]
                .as_ref()
                .is_some_and(|e| e.pupil_radius > 0.0)
    }

    /// Radius of the zone of influence around a point of `region`, model units.
    fn radius(&self, region: FpRegion) -> f32 {
        let f = self.fapu;
        match region {
            // The upper-lip zone stops short of the nose (9.15 sits about 0.6 MNS0 above 8.1).
            FpRegion::UpperLip | FpRegion::LowerLip => 0.25 * f.mw,
            FpRegion::LipCorner => 0.4 * f.mw,
            FpRegion::Chin => 0.6 * f.mns,
            FpRegion::UpperEyelid(_) | FpRegion::LowerEyelid(_) => 0.45 * f.es,
            FpRegion::Eye(_) => 0.15 * f.es,
            FpRegion::Eyebrow(_) => 0.3 * f.es,
            FpRegion::Cheek(_) => 0.35 * f.es,
            FpRegion::Nose => 0.35 * f.ens,
            FpRegion::Ear(_) => 0.5 * f.es,
            FpRegion::Tongue => 0.4 * f.mw,
            FpRegion::Other => 0.2 * f.es,
        }
    }

    /// The raised-cosine zone around a feature point, shaped by the face regions
    /// (`regions::confined`, `regions::excluded`, and the `face` region itself) without a step
    /// at their borders: a confining region (and `face`) fades out over [`CONFINE_FADE`] ES0 of
    /// geodesic distance outside it; an excluded region's stillness gives way over a band
    /// from [`EXCLUDE_INTO`] ES0 inside its border to [`EXCLUDE_FADE`] ES0 outside it (less
    /// where the feature point is nearer, so that the point itself keeps its whole motion): the
    /// skin at the top of an upper lid follows a raised brow a little, the lid's margin stays. Geodesic distance runs along the mesh's edges, so the lips, which touch
    /// across the mouth's slit, stay apart.
    fn zone(
        &self,
        avatar: &Avatar,
        fpv: FpVertex,
        centre: Vec3,
        region: FpRegion,
        in_region: &RegionFields,
    ) -> Vec<(u32, f32)> {
        let r = self.radius(region);
        let m = &avatar.meshes[fpv.mesh];
        let on_body = fpv.mesh == self.body_mesh;
        let field = |name: &str| in_region.fields.get(name).filter(|_| on_body);
        let confine = confined(region).and_then(field);
        // The ears lie outside the face region: their zones are not held to it.
        let face = field("face").filter(|_| !matches!(region, FpRegion::Ear(_)));
        let exclude: Vec<&RegionField> = if on_body {
            excluded(region).iter().filter_map(|n| field(n)).collect()
        } else {
            Vec::new()
        };
        let fade_out = self.fapu.es * CONFINE_FADE;
        let into = self.fapu.es * EXCLUDE_INTO;
        let fade_in: Vec<f32> = exclude
            .iter()
            .map(|e| (self.fapu.es * EXCLUDE_FADE).min(e.signed(fpv.vertex as usize)))
            .collect();
        // Off the body (the tongue in the `teeth` mesh, the pupils in `eyes`) a zone keeps to
        // the part of the mesh its point is joined to: the tongue's zones leave the teeth still.
        let part = (!on_body).then(|| joined_to(m, fpv.vertex));
        let mut zone = vec![(fpv.vertex, 1.0)];
        for (i, p) in m.positions.iter().enumerate() {
            if i as u32 == fpv.vertex || part.as_ref().is_some_and(|part| !part[i]) {
                continue;
            }
            let d = p.distance(centre);
            if d >= r {
                continue;
            }
            let mut w = 0.5 * (1.0 + (std::f32::consts::PI * d / r).cos());
            for c in confine.iter().chain(face.iter()) {
                w *= 1.0 - smoothstep(0.0, fade_out, c.outside[i]);
            }
            for (e, fade) in exclude.iter().zip(&fade_in) {
                w *= if *fade > 0.0 {
                    smoothstep(-into, *fade, e.signed(i))
                } else {
                    // The point lies in the region it excludes (no model the generator
                    // builds does): the region stays still.
                    f32::from(u8::from(e.outside[i] > 0.0))
                };
            }
            if w > 1e-4 {
                zone.push((i as u32, w));
            }
        }
        zone
    }

    /// The low-level FAP values of a frame: the viseme and expression presets
    /// ([`highlevel`]) plus the low-level values on top.
    pub fn effective_faps(
        faps: &[f32; NUM_FAPS],
        viseme: &Viseme,
        expression: &Expression,
    ) -> [f32; NUM_FAPS] {
        let mut out = highlevel::expand(viseme, expression);
        for (o, v) in out.iter_mut().zip(faps).skip(2) {
            if v.is_finite() {
                *o += *v;
            }
        }
        out[0] = 0.0;
        out[1] = 0.0;
        out
    }

    /// A deformation buffer sized for this rig.
    pub fn new_deform(&self) -> FaceDeform {
        FaceDeform::neutral(self.mesh_sizes.len())
    }

    /// Deforms one frame: `faps` are the low-level values (FAP n at `[n-1]`; 1 and 2 ignored),
    /// with `viseme` and `expression` expanded on top. Reuses `out`'s buffers.
    pub fn deform(
        &self,
        faps: &[f32; NUM_FAPS],
        viseme: &Viseme,
        expression: &Expression,
        out: &mut FaceDeform,
    ) {
        let values = Self::effective_faps(faps, viseme, expression);
        self.deform_values(&values, out);
    }

    /// Deforms from low-level values only (FAP n at `[n-1]`).
    pub fn deform_values(&self, values: &[f32; NUM_FAPS], out: &mut FaceDeform) {
        self.deform_parts(values, true, out);
    }

    /// The rigid part of a frame only: the eyes (FAPs 23–28), the pupils (29–30), the head
    /// (48–50) and the tongue's roll (47); the skin is left at rest and the jaw closed. The
    /// blendshape path (`docs/AVATAR.md`, "The blendshape fit") adds its targets' offsets to
    /// this: the skin, the lids and the jaw are what its targets carry.
    pub fn deform_rigid(&self, values: &[f32; NUM_FAPS], out: &mut FaceDeform) {
        self.deform_parts(values, false, out);
    }

    /// [`Self::deform_values`], or with `skin` false [`Self::deform_rigid`].
    fn deform_parts(&self, values: &[f32; NUM_FAPS], skin: bool, out: &mut FaceDeform) {
        out.faps = *values;
        out.offsets.resize(self.mesh_sizes.len(), Vec::new());
        for o in out.offsets.iter_mut() {
            o.iter_mut().for_each(|v| *v = Vec3::ZERO);
        }
        let mut jaw_d = Vec3::ZERO;
        let mut eye_rot = [Vec3::ZERO; 2];
        let mut eye_thrust = [0f32; 2];
        let mut pupil = [0f32; 2];
        let mut head = Vec3::ZERO;
        let mut roll = 0f32;
        for (ch, &v) in self.channels.iter().zip(values.iter()) {
            if v == 0.0 || !v.is_finite() {
                continue;
            }
            if !skin
                && matches!(
                    ch,
                    Channel::Zone { .. } | Channel::Lid { .. } | Channel::Jaw(_)
                )
            {
                continue;
            }
            match ch {
                Channel::None => {}
                Channel::Zone { mesh, step, zone } => {
                    let buf = &mut out.offsets[*mesh];
                    if buf.is_empty() {
                        buf.resize(self.mesh_sizes[*mesh], Vec3::ZERO);
                    }
                    let d = *step * v;
                    for &(i, w) in zone {
                        buf[i as usize] += d * w;
                    }
                }
                Channel::Jaw(step) => jaw_d += *step * v,
                Channel::Lid {
                    elevation,
                    radius,
                    step,
                    zone,
                } => {
                    let buf = &mut out.offsets[self.body_mesh];
                    if buf.is_empty() {
                        buf.resize(self.mesh_sizes[self.body_mesh], Vec3::ZERO);
                    }
                    // The turn that puts the point's height where the FAP says (Annex 1: top
                    // + bottom = 1024 IRISD, IRISD0 being 3.1's height over 3.3, closes the
                    // eye), at most to the top or bottom of its circle.
                    let height = (radius * elevation.sin() + step * v).clamp(-*radius, *radius);
                    let turn = elevation - (height / radius).asin();
                    for &(i, w, q) in zone {
                        let (s, c) = (turn * w).sin_cos();
                        let turned = Vec3::new(q.x, q.y * c - q.z * s, q.y * s + q.z * c);
                        buf[i as usize] += turned - q;
                    }
                }
                Channel::EyeRotate(s, a) => eye_rot[*s] += *a * v,
                Channel::EyeThrust(s, u) => eye_thrust[*s] += u * v,
                Channel::Pupil(s, u) => pupil[*s] += u * v,
                Channel::Head(a) => head += *a * v,
                Channel::TongueRoll(u) => roll += u * v,
            }
        }
        self.keep_lids_on_eyes(out);
        out.joints.jaw = self.jaw_motion(jaw_d);
        if let Some(g) = self.fold_guard.as_ref().filter(|_| skin) {
            let body = &mut out.offsets[self.body_mesh];
            if body.is_empty() && out.joints.jaw != Mat4::IDENTITY {
                body.resize(self.mesh_sizes[self.body_mesh], Vec3::ZERO);
            }
            if !body.is_empty() {
                g.apply(body, out.joints.jaw, &mut out.scratch);
            }
        }
        for s in 0..2 {
            out.joints.eyes[s] = self.eye_motion(s, eye_rot[s], eye_thrust[s]);
            self.dilate(s, pupil[s], out);
        }
        // Rz · Ry · Rx, X applied first (as the BAPs, body::pose).
        out.joints.head = Quat::from_euler(EulerRot::ZYX, head.z, head.y, head.x);
        self.roll_tongue(roll, out);
    }

    /// Jaw: rotation about the pivot by the opening angle, then the translation that puts 2.1
    /// at `chin + d / w` (so the skinned chin moves by `d`).
    fn jaw_motion(&self, d: Vec3) -> Mat4 {
        let Some(j) = &self.jaw else {
            return Mat4::IDENTITY;
        };
        if d == Vec3::ZERO {
            return Mat4::IDENTITY;
        }
        let target = j.chin + d / j.chin_weight;
        let lever = j.chin - j.pivot;
        // Opening (chin down) is a positive rotation about +X for a chin below and in front of
        // the pivot; the angle is the arc the chin's downward motion spans on the lever.
        let open = (-d.y / j.chin_weight).max(0.0);
        let angle = (open / lever.length().max(1e-6)).min(JAW_OPENING_LIMIT);
        let r = Mat4::from_translation(j.pivot)
            * Mat4::from_rotation_x(angle)
            * Mat4::from_translation(-j.pivot);
        let moved = r.transform_point3(j.chin);
        let slide = (target - moved).clamp_length_max(JAW_SLIDE_LIMIT * self.fapu.mns);
        Mat4::from_translation(slide) * r
    }

    fn eye_motion(&self, side: usize, rot: Vec3, thrust: f32) -> Mat4 {
        let Some(e) = &self.eyes[side] else {
            return Mat4::IDENTITY;
        };
        if rot == Vec3::ZERO && thrust == 0.0 {
            return Mat4::IDENTITY;
        }
        let rot = rot.clamp(Vec3::splat(-EYE_TURN_LIMIT), Vec3::splat(EYE_TURN_LIMIT));
        let thrust = thrust.clamp(
            -EYE_THRUST_LIMIT * self.fapu.es,
            EYE_THRUST_LIMIT * self.fapu.es,
        );
        // Yaw about Y then pitch about the turned X axis: gaze = Ry(yaw) · Rx(pitch) · +Z.
        let q = Quat::from_rotation_y(rot.y)
            * Quat::from_rotation_x(rot.x)
            * Quat::from_rotation_z(rot.z);
        Mat4::from_translation(e.centre + Vec3::Z * thrust)
            * Mat4::from_quat(q)
            * Mat4::from_translation(-e.centre)
    }

    /// Pupil rim vertices move radially (in the eye's xy plane) so that the pupil diameter
    /// changes by `delta` model units.
    fn dilate(&self, side: usize, delta: f32, out: &mut FaceDeform) {
        let (Some(em), Some(e)) = (self.eyes_mesh, &self.eyes[side]) else {
            return;
        };
        if delta == 0.0 || e.pupil_radius <= 0.0 {
            return;
        }
        let scale = ((e.pupil_radius + 0.5 * delta) / e.pupil_radius).max(0.05) - 1.0;
        let buf = &mut out.offsets[em];
        if buf.is_empty() {
            buf.resize(self.mesh_sizes[em], Vec3::ZERO);
        }
        for &(v, dir) in &self.pupils[side] {
            buf[v as usize] += dir * scale;
        }
    }

    /// Keeps the lids off the eyeball: a moved lid vertex that comes nearer the eye's centre
    /// than the eyeball's surface (or than it was at rest, where it was already nearer) is
    /// pushed back out along the radius, so that nothing moves at zero offset.
    fn keep_lids_on_eyes(&self, out: &mut FaceDeform) {
        let body = &mut out.offsets[self.body_mesh];
        if body.is_empty() {
            return;
        }
        for (side, lids) in self.lids.iter().enumerate() {
            let Some(e) = &self.eyes[side] else { continue };
            if e.radius <= 0.0 {
                continue;
            }
            let r = e.radius * 1.04;
            for &(v, rest) in lids {
                let off = body[v as usize];
                if off == Vec3::ZERO {
                    continue;
                }
                let need = r.min(rest.distance(e.centre));
                let q = rest + off - e.centre;
                let d = q.length();
                if q.z > 0.0 && d < need && d > 1e-9 {
                    body[v as usize] += q * (need / d - 1.0);
                }
            }
        }
    }

    fn roll_tongue(&self, angle: f32, out: &mut FaceDeform) {
        let Some(t) = &self.tongue else { return };
        if angle == 0.0 {
            return;
        }
        let buf = &mut out.offsets[t.mesh];
        if buf.is_empty() {
            buf.resize(self.mesh_sizes[t.mesh], Vec3::ZERO);
        }
        for &(v, dx, p) in &t.sides {
            let rel = p - t.axis_point;
            let a = if dx > 0.0 { angle } else { -angle };
            let (s, c) = a.sin_cos();
            let rotated = Vec3::new(rel.x * c - rel.y * s, rel.x * s + rel.y * c, rel.z);
            buf[v as usize] += rotated - rel;
        }
    }
}

/// The regions whose borders the displacement field crosses without a step
/// ([`super::seams`]); the mouth's slit between the lips is not one of them (the lips part
/// there).
const SEAM_REGIONS: [&str; 5] = [
    "face",
    "l_upper_eyelid",
    "r_upper_eyelid",
    "l_lower_eyelid",
    "r_lower_eyelid",
];

/// How far (ES0) a confining region's influence reaches past its border.
const CONFINE_FADE: f32 = 0.12;

/// Over how much geodesic distance (ES0) outside its region an eyelid's turn dies out (the lid
/// itself is thin: its skin above the crease follows a closing lid).
const LID_FADE: f32 = 0.2;

/// Over how much (ES0) an excluded region's stillness gives way outside its border.
const EXCLUDE_FADE: f32 = 0.06;

/// How far (ES0) inside an excluded region's border a zone still moves the skin a little.
const EXCLUDE_INTO: f32 = 0.12;

/// The widest the jaw opens (radians about its pivot, about 26°: a mouth opened as far as a
/// person can). Annex 1 lets open_jaw reach 4320 MNS (four mouth-nose separations); the chin
/// goes no further than this rotation takes it.
const JAW_OPENING_LIMIT: f32 = 0.45;

/// How far (MNS0) the jaw slides beyond its rotation (thrust_jaw, shift_jaw, and the part of
/// open_jaw the rotation does not cover): about 10 mm, a jaw's reach forward or sideways.
const JAW_SLIDE_LIMIT: f32 = 0.5;

/// The farthest an eyeball turns (radians, per axis: about 40°, the eye's range in its
/// socket); Annex 1 lets yaw reach ±1.5 rad.
const EYE_TURN_LIMIT: f32 = 0.7;

/// How far (ES0) an eyeball moves along its axis (FAPs 27–28): about 7 mm, beyond what an eye
/// bulges or sinks.
const EYE_THRUST_LIMIT: f32 = 0.1;

/// A zone weight at another point of its region above which the two points count as one
/// ([`FaceRig::interpolate_zones`]).
const COINCIDENT_WEIGHT: f32 = 0.8;

/// Umbrella smoothing steps over every zone's weights at binding ([`FaceRig::smooth_zones`]).
const ZONE_SMOOTHING: usize = 10;

/// How far (ES0) the region distance fields are computed.
const REGION_REACH: f32 = 0.25;

/// The inverse of a small square matrix by Gauss-Jordan elimination with partial pivoting, or
/// `None` when it is singular.
fn invert(a: &mut [Vec<f64>]) -> Option<Vec<Vec<f64>>> {
    let n = a.len();
    let mut inv: Vec<Vec<f64>> = (0..n)
        .map(|r| (0..n).map(|c| f64::from(u8::from(r == c))).collect())
        .collect();
    for col in 0..n {
        let pivot = (col..n).max_by(|&x, &y| a[x][col].abs().total_cmp(&a[y][col].abs()))?;
        if a[pivot][col].abs() < 1e-9 {
            return None;
        }
        a.swap(col, pivot);
        inv.swap(col, pivot);
        let d = a[col][col];
        for c in 0..n {
            a[col][c] /= d;
            inv[col][c] /= d;
        }
        for r in 0..n {
            if r != col {
                let f = a[r][col];
                if f != 0.0 {
                    for c in 0..n {
                        a[r][c] -= f * a[col][c];
                        inv[r][c] -= f * inv[col][c];
                    }
                }
            }
        }
    }
    Some(inv)
}

fn smoothstep(e0: f32, e1: f32, x: f32) -> f32 {
    let t = ((x - e0) / (e1 - e0)).clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

/// The jaw: point 2.1 and the pivot of `temporomandibular`, when the chin's vertex is skinned to
/// the jaw by at least 0.2 (else the jaw FAPs are bound to nothing).
fn bind_jaw(
    avatar: &Avatar,
    points: &BTreeMap<String, (FpVertex, Vec3)>,
    jaw_joint: Option<usize>,
) -> Option<JawRig> {
    let (fpv, chin) = points.get("2.1")?;
    let k = jaw_joint? as u16;
    let chin_weight = avatar.meshes[fpv.mesh].weight_on(fpv.vertex as usize, k);
    (chin_weight >= 0.2).then(|| JawRig {
        chin: *chin,
        pivot: avatar.joints[k as usize].rest_position,
        chin_weight,
    })
}

/// Each eye: its centre (the eyeball joint), its radius (the farthest vertex of the eyes mesh
/// skinned to it) and its pupil rim's centre and radius.
fn bind_eyes(
    avatar: &Avatar,
    eyes_mesh: Option<usize>,
    pupils: &[Vec<u32>; 2],
) -> [Option<EyeRig>; 2] {
    let mut eyes: [Option<EyeRig>; 2] = [None, None];
    for (side, name) in ["l_eyeball_joint", "r_eyeball_joint"].iter().enumerate() {
        let Some(k) = avatar.joint_for(name) else {
            continue;
        };
        let centre = avatar.joints[k].rest_position;
        let mut rig = EyeRig {
            centre,
            ..EyeRig::default()
        };
        if let Some(em) = eyes_mesh {
            let m = &avatar.meshes[em];
            rig.radius = m
                .positions
                .iter()
                .zip(&m.joints)
                .filter(|(_, j)| j[0] == k as u16)
                .map(|(p, _)| p.distance(centre))
                .fold(0.0, f32::max);
            let pupil: Vec<Vec3> = pupils[side]
                .iter()
                .map(|&v| m.positions[v as usize])
                .collect();
            if !pupil.is_empty() {
                let c = pupil.iter().copied().sum::<Vec3>() / pupil.len() as f32;
                rig.pupil_centre = c;
                rig.pupil_radius = pupil
                    .iter()
                    .map(|p| (*p - c).truncate().length())
                    .sum::<f32>()
                    / pupil.len() as f32;
            }
        }
        eyes[side] = Some(rig);
    }
    eyes
}

/// Per eye, the vertices of both its lids with their rest positions (kept off the eyeball).
fn lid_vertices(positions: &[Vec3], regions: &BTreeMap<String, Vec<u32>>) -> [Vec<(u32, Vec3)>; 2] {
    [
        ("l_upper_eyelid", "l_lower_eyelid"),
        ("r_upper_eyelid", "r_lower_eyelid"),
    ]
    .map(|(a, b)| {
        let mut v: Vec<u32> = [a, b]
            .iter()
            .filter_map(|r| regions.get(*r))
            .flatten()
            .copied()
            .collect();
        v.sort_unstable();
        v.dedup();
        v.into_iter().map(|i| (i, positions[i as usize])).collect()
    })
}

/// A pupil's rim vertices and their rest offsets from the pupil's centre in the eye's xy plane.
fn pupil_rim(positions: &[Vec3], rim: &[u32], eye: &EyeRig) -> Vec<(u32, Vec3)> {
    rim.iter()
        .map(|&v| {
            let p = positions[v as usize];
            (v, (p - eye.pupil_centre) * Vec3::new(1.0, 1.0, 0.0))
        })
        .collect()
}

/// The tongue (its own mesh): every vertex off the midline through the tip 6.1 (`fpv`) and
/// joined to it (the default avatar's `teeth` mesh also holds the teeth, which the roll leaves
/// alone, `docs/AVATAR.md`), with its side distance, and the roll axis's point (midway up the
/// mesh).
fn bind_tongue(m: &AvatarMesh, fpv: FpVertex, tip: Vec3) -> TongueRig {
    let mid_x = tip.x;
    let part = joined_to(m, fpv.vertex);
    let (lo, hi) = m.positions.iter().fold(
        (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)),
        |(l, h), p| (l.min(*p), h.max(*p)),
    );
    let sides = m
        .positions
        .iter()
        .enumerate()
        .filter(|(i, _)| part[*i])
        .map(|(i, p)| (i as u32, p.x - mid_x, *p))
        .filter(|(_, dx, _)| dx.abs() > 1e-6)
        .collect();
    TongueRig {
        mesh: fpv.mesh,
        sides,
        axis_point: Vec3::new(mid_x, (lo.y + hi.y) * 0.5, 0.0),
    }
}

/// Which vertices of `m` its triangles join to `start` (itself included).
fn joined_to(m: &AvatarMesh, start: u32) -> Vec<bool> {
    let near = m.neighbours();
    let mut seen = vec![false; m.positions.len()];
    let mut todo = vec![start];
    seen[start as usize] = true;
    while let Some(v) = todo.pop() {
        for &n in &near[v as usize] {
            if !seen[n as usize] {
                seen[n as usize] = true;
                todo.push(n);
            }
        }
    }
    seen
}

/// Where along the eye (x) the eyelids stand open: between the corners, found as the ends of
/// the span where the upper lid's margin stands above the lower lid's (both seen as angles
/// about the eye's centre in the vertical plane, in bins across the eye's width).
struct LidOpening {
    corners: (f32, f32),
}

impl LidOpening {
    const BINS: usize = 24;

    fn measure(ps: &[Vec3], top: &[u32], bottom: &[u32], eye: Vec3) -> Option<LidOpening> {
        let xs = top.iter().chain(bottom).map(|&i| ps[i as usize].x);
        let (lo, hi) = xs.fold((f32::MAX, f32::MIN), |(l, h), x| (l.min(x), h.max(x)));
        if hi <= lo {
            return None;
        }
        let width = (hi - lo) / Self::BINS as f32;
        let bin = |x: f32| (((x - lo) / width) as usize).min(Self::BINS - 1);
        let angle = |i: u32| {
            let q = ps[i as usize] - eye;
            (q.z > 0.0).then(|| q.y.atan2(q.z))
        };
        let mut upper = [f32::MAX; Self::BINS];
        let mut lower = [f32::MIN; Self::BINS];
        for &i in top {
            if let Some(a) = angle(i) {
                let b = bin(ps[i as usize].x);
                upper[b] = upper[b].min(a);
            }
        }
        for &i in bottom {
            if let Some(a) = angle(i) {
                let b = bin(ps[i as usize].x);
                lower[b] = lower[b].max(a);
            }
        }
        let open: Vec<f32> = upper
            .iter()
            .zip(&lower)
            .map(|(u, l)| {
                if *u < f32::MAX && *l > f32::MIN {
                    (u - l).max(0.0)
                } else {
                    0.0
                }
            })
            .collect();
        let most = open.iter().copied().fold(0.0, f32::max);
        let first = open.iter().position(|&a| a > 0.05 * most)?;
        let last = open.iter().rposition(|&a| a > 0.05 * most)?;
        Some(LidOpening {
            corners: (lo + first as f32 * width, lo + (last + 1) as f32 * width),
        })
    }

    /// The share of the turn at `x` for a lid whose feature point is at `x_point`: 1 there,
    /// falling as a raised cosine to 0 at each corner.
    fn share(&self, x: f32, x_point: f32) -> f32 {
        let (a, b) = self.corners;
        if x <= a || x >= b {
            return 0.0;
        }
        let corner = if x < x_point { a } else { b };
        let span = (corner - x_point).abs().max(1e-6);
        let u = ((x - x_point).abs() / span).min(1.0);
        0.5 * (1.0 + (std::f32::consts::PI * u).cos())
    }
}

/// One face region's geodesic distance fields over the body, along the mesh's edges up to a
/// reach (infinite beyond).
struct RegionField {
    /// From the region: 0 inside.
    outside: Vec<f32>,
    /// From the rest of the mesh: 0 outside.
    inside: Vec<f32>,
}

impl RegionField {
    /// Signed distance from the region's border: positive outside, negative inside.
    fn signed(&self, i: usize) -> f32 {
        self.outside[i] - self.inside[i]
    }
}

/// Every face region's [`RegionField`].
struct RegionFields {
    fields: BTreeMap<String, RegionField>,
}

impl RegionFields {
    fn new(
        positions: &[Vec3],
        neighbours: &[Vec<u32>],
        regions: &BTreeMap<String, Vec<u32>>,
        reach: f32,
    ) -> Self {
        let fields = regions
            .iter()
            .map(|(name, list)| {
                let mut member = vec![false; positions.len()];
                for &v in list {
                    if let Some(x) = member.get_mut(v as usize) {
                        *x = true;
                    }
                }
                let rest: Vec<u32> = (0..positions.len() as u32)
                    .filter(|&v| !member[v as usize])
                    .collect();
                let field = RegionField {
                    outside: geodesic(positions, neighbours, list, reach),
                    inside: geodesic(positions, neighbours, &rest, reach),
                };
                (name.clone(), field)
            })
            .collect();
        RegionFields { fields }
    }
}

/// Dijkstra along the mesh's edges from every vertex of `sources`, stopping at `reach`.
fn geodesic(positions: &[Vec3], neighbours: &[Vec<u32>], sources: &[u32], reach: f32) -> Vec<f32> {
    use std::cmp::Reverse;
    use std::collections::BinaryHeap;
    let mut dist = vec![f32::INFINITY; positions.len()];
    // The heap orders by the distance's bits (non-negative floats order as their bits do).
    let mut heap = BinaryHeap::new();
    for &s in sources {
        if let Some(d) = dist.get_mut(s as usize) {
            *d = 0.0;
            heap.push((Reverse(0u32), s));
        }
    }
    while let Some((Reverse(bits), v)) = heap.pop() {
        let d = dist[v as usize];
        if d.to_bits() != bits {
            continue;
        }
        for &u in &neighbours[v as usize] {
            let nd = d + positions[v as usize].distance(positions[u as usize]);
            if nd < dist[u as usize] && nd <= reach {
                dist[u as usize] = nd;
                heap.push((Reverse(nd.to_bits()), u));
            }
        }
    }
    dist
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn geodesic_distance_follows_the_edges() {
        // A strip 0-1-2-3 along x, 1 apart; 3 and 0 are near in space but not joined.
        let p = [
            Vec3::ZERO,
            Vec3::X,
            Vec3::new(2.0, 0.0, 0.0),
            Vec3::new(0.0, 0.1, 0.0),
        ];
        let nb = vec![vec![1], vec![0, 2], vec![1, 3], vec![2]];
        let d = geodesic(&p, &nb, &[0], 10.0);
        assert_eq!(d[0], 0.0);
        assert_eq!(d[1], 1.0);
        assert_eq!(d[2], 2.0);
        assert!((d[3] - (2.0 + Vec3::new(2.0, -0.1, 0.0).length())).abs() < 1e-6);
        let near = geodesic(&p, &nb, &[0], 1.5);
        assert!(near[2].is_infinite());
    }
}

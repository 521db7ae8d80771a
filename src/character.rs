//! A [`Character`]: an avatar with its body rig and face rig, posed from animation frames. This is
//! the glue every consumer shares (the `pose` and `render` commands, the viewer, the tests): a
//! [`Frame`] in, joint palette and vertex offsets out.

use glam::Vec3;

use crate::anim::Frame;
use crate::avatar::rig::AvatarPose;
use crate::avatar::skin::{skin_point, skin_positions};
use crate::avatar::{Avatar, AvatarError, AvatarRig, FaceTargets, FpVertex};
use crate::body::PoseOptions;
use crate::convention::{FapReading, Reading};
use crate::face::{BlendshapeFit, FaceDeform, FaceError, FaceRig};
use crate::standard::NUM_FAPS;

/// How the face plays (`--face`, `docs/AVATAR.md`, "Face binding kinds").
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, clap::ValueEnum)]
pub enum FaceMode {
    /// The FAPs move the feature points and the skin around them ([`FaceRig`]).
    #[default]
    Fp,
    /// The FAPs drive the model's named face targets through the blendshape fit
    /// ([`BlendshapeFit`]); the eyes, pupils, head and tongue roll stay joint motions.
    Blendshapes,
}

/// A model's named face targets and their fit to its face rig.
#[derive(Debug, Clone, PartialEq)]
pub struct FaceBlend {
    /// The named targets.
    pub targets: FaceTargets,
    /// The fit.
    pub fit: BlendshapeFit,
}

impl FaceBlend {
    /// Gathers `avatar`'s named targets and fits them to `rig`.
    pub fn new(avatar: &Avatar, rig: &FaceRig) -> Result<FaceBlend, FaceError> {
        let targets = FaceTargets::of(avatar);
        let fit = BlendshapeFit::new(avatar, rig, &targets)?;
        Ok(FaceBlend { targets, fit })
    }
}

/// An avatar ready to play frames.
#[derive(Debug, Clone)]
pub struct Character {
    /// The model.
    pub avatar: Avatar,
    /// Its joints bound to the MPEG-4 skeleton.
    pub rig: AvatarRig,
    /// Its face, when the model binds the feature points.
    pub face: Result<FaceRig, FaceError>,
    /// The producer conventions the frames are read with (`crate::convention`): the body's is
    /// built into `rig`, the face's is `faps`.
    reading: Reading,
    /// `reading`'s face reading, resolved once (it runs on every posed frame).
    faps: FapReading,
    /// The named targets and their fit, when the face plays on them.
    blend: Option<FaceBlend>,
}

/// One posed frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Posed {
    /// Body and face joints.
    pub pose: AvatarPose,
    /// Face offsets and joint motions.
    pub deform: FaceDeform,
    /// Under [`FaceMode::Blendshapes`], each named face target's weight (as
    /// [`FaceTargets::targets`]); empty otherwise.
    pub face_weights: Vec<f32>,
}

impl Character {
    /// Binds `avatar` with the given BAP reading options (FAPs read as the overview does).
    pub fn new(avatar: Avatar, options: PoseOptions) -> Character {
        let face = FaceRig::new(&avatar);
        Character::assemble(avatar, face, Reading::default(), Some(options))
    }

    /// Binds `avatar` to play files read with `reading` (its body options, unless `options`
    /// overrides them).
    pub fn with_reading(avatar: Avatar, reading: Reading, options: Option<PoseOptions>) -> Self {
        let face = FaceRig::new(&avatar);
        Character::assemble(avatar, face, reading, options)
    }

    /// The same avatar read with other conventions: a new body rig, the face rig kept.
    pub fn reread(&self, reading: Reading, options: Option<PoseOptions>) -> Self {
        let mut c = Character::assemble(self.avatar.clone(), self.face.clone(), reading, options);
        c.blend = self.blend.clone();
        c
    }

    /// The same character with its face played as `mode` says. [`FaceMode::Blendshapes`] needs
    /// a bound face and named face targets ([`FaceError::NoBinding`],
    /// [`FaceError::NoFaceTargets`]).
    pub fn with_face_mode(mut self, mode: FaceMode) -> Result<Character, FaceError> {
        match mode {
            FaceMode::Fp => self.blend = None,
            FaceMode::Blendshapes if self.blend.is_none() => {
                let rig = self.face.as_ref().map_err(Clone::clone)?;
                self.blend = Some(FaceBlend::new(&self.avatar, rig)?);
            }
            FaceMode::Blendshapes => {}
        }
        Ok(self)
    }

    /// How the face plays.
    pub fn face_mode(&self) -> FaceMode {
        if self.blend.is_some() {
            FaceMode::Blendshapes
        } else {
            FaceMode::Fp
        }
    }

    /// The named face targets and their fit, under [`FaceMode::Blendshapes`].
    pub fn face_blend(&self) -> Option<&FaceBlend> {
        self.blend.as_ref()
    }

    fn assemble(
        avatar: Avatar,
        face: Result<FaceRig, FaceError>,
        reading: Reading,
        options: Option<PoseOptions>,
    ) -> Self {
        let rig = AvatarRig::new(&avatar, options.unwrap_or_else(|| reading.pose_options()));
        let faps = reading.fap_reading();
        Character {
            avatar,
            rig,
            face,
            reading,
            faps,
            blend: None,
        }
    }

    /// The producer conventions the frames are read with.
    pub fn reading(&self) -> &Reading {
        &self.reading
    }

    /// The embedded default avatar.
    pub fn default_avatar(options: PoseOptions) -> Result<Character, AvatarError> {
        Ok(Self::new(Avatar::default_avatar()?, options))
    }

    /// Buffers for [`Character::pose_into`] (the neutral pose).
    pub fn new_posed(&self) -> Posed {
        let deform = match &self.face {
            Ok(f) => f.new_deform(),
            Err(_) => FaceDeform::neutral(self.avatar.meshes.len()),
        };
        let pose = self
            .rig
            .pose(&[0.0; crate::standard::NUM_BAPS], &deform.joints);
        Posed {
            pose,
            deform,
            face_weights: Vec::new(),
        }
    }

    /// Poses one frame: face first (its joint motions feed the body rig), then the body.
    pub fn pose_into(&self, frame: &Frame, out: &mut Posed) {
        if let Ok(f) = &self.face {
            let mut read: [f32; NUM_FAPS];
            let faps = if self.faps.is_as_written() {
                &frame.faps
            } else {
                read = frame.faps;
                self.faps.apply(&mut read);
                &read
            };
            match &self.blend {
                None => {
                    out.face_weights.clear();
                    f.deform(faps, &frame.viseme, &frame.expression, &mut out.deform);
                }
                Some(b) => {
                    let values = b.fit.frame(
                        faps,
                        &frame.viseme,
                        &frame.expression,
                        &mut out.face_weights,
                    );
                    f.deform_rigid(&values, &mut out.deform);
                    b.targets
                        .apply(&self.avatar, &out.face_weights, &mut out.deform.offsets);
                }
            }
        }
        self.rig
            .pose_into(&frame.baps, &out.deform.joints, &mut out.pose);
    }

    /// Posed vertex positions of mesh `m` (CPU skinning, the renderer's reference).
    pub fn skin_mesh(&self, posed: &Posed, m: usize, out: &mut Vec<Vec3>) {
        let offsets = posed.deform.offsets.get(m).filter(|o| !o.is_empty());
        skin_positions(
            &self.avatar.meshes[m],
            &posed.pose.palette,
            offsets.map(|o| o.as_slice()),
            out,
        );
    }

    /// Posed world position of one vertex.
    pub fn vertex_position(&self, posed: &Posed, v: FpVertex) -> Vec3 {
        let mesh = &self.avatar.meshes[v.mesh];
        let i = v.vertex as usize;
        let off = posed
            .deform
            .offsets
            .get(v.mesh)
            .and_then(|o| o.get(i))
            .copied()
            .unwrap_or(Vec3::ZERO);
        skin_point(
            mesh.positions[i] + off,
            &mesh.joints[i],
            &mesh.weights[i],
            &posed.pose.palette,
        )
    }

    /// Posed world positions of every bound feature point, by label (model units).
    pub fn feature_point_positions(&self, posed: &Posed) -> Vec<(String, Vec3)> {
        let Some(b) = &self.avatar.face else {
            return Vec::new();
        };
        b.feature_points
            .iter()
            .map(|(l, v)| (l.clone(), self.vertex_position(posed, *v)))
            .collect()
    }
}

//! The stage: a posed [`Character`] turned into what the renderer draws (mesh data once; per frame
//! the palette, the face offsets, overlay lines and points) and the camera presets of
//! `fbaview render --camera` and the viewer. The renderer stays ignorant of FAPs and BAPs; this is
//! where the two meet.

use glam::{Mat4, Vec3};

use crate::avatar::Avatar;
use crate::character::{Character, Posed};
use crate::render::{
    Camera, LineSegment, MeshData, MeshId, MeshInstance, Point, Primitive, ViewDirection,
};

/// Where the camera looks from: the presets of `fbaview render --camera`, of the viewer's
/// toolbar and keys, and of `fbaview view --camera`. [`camera`] frames each of them.
#[derive(
    Debug,
    Clone,
    Copy,
    PartialEq,
    Eq,
    Default,
    clap::ValueEnum,
    serde::Serialize,
    serde::Deserialize,
)]
#[serde(rename_all = "kebab-case")]
pub enum CameraPreset {
    /// From the front (+Z), the whole figure.
    #[default]
    Front,
    /// From the front, the figure from the hips up: gestures and the face both read (where the
    /// viewer starts).
    Upper,
    /// From the figure's left.
    Side,
    /// From the front-left, slightly above.
    ThreeQuarter,
    /// A frontal close-up of the face.
    Face,
    /// From the front-left, reframed on the figure every frame.
    Follow,
}

/// Which overlays to draw (remembered by the viewer's settings, issue #17: a missing field is
/// off).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(default)]
pub struct Overlays {
    /// Bones between the bound joints.
    pub skeleton: bool,
    /// Joint centres.
    pub joints: bool,
    /// The bound MPEG-4 feature points.
    pub feature_points: bool,
    /// The ground grid.
    pub grid: bool,
    /// The edges of the avatar's triangles.
    pub wireframe: bool,
}

impl Overlays {
    /// Parses `skeleton,joints,feature-points,grid,wireframe` (any subset, `none` for none).
    pub fn parse(s: &str) -> Result<Overlays, String> {
        let mut o = Overlays::default();
        for part in s.split(',').map(str::trim).filter(|p| !p.is_empty()) {
            match part {
                "skeleton" => o.skeleton = true,
                "joints" => o.joints = true,
                "feature-points" | "fp" => o.feature_points = true,
                "grid" => o.grid = true,
                "wireframe" => o.wireframe = true,
                "none" => {}
                other => {
                    return Err(format!(
                        "unknown overlay {other:?} (expected skeleton, joints, feature-points, grid, wireframe or none)"
                    ));
                }
            }
        }
        Ok(o)
    }
}

/// Colours of the overlays (linear RGBA).
const BONE: [f32; 4] = [0.95, 0.75, 0.10, 1.0];
const JOINT: [f32; 4] = [0.10, 0.55, 1.00, 1.0];
const FEATURE_POINT: [f32; 4] = [1.00, 0.15, 0.35, 1.0];

/// The renderer's copy of every avatar mesh (rest pose, skinned to the palette).
pub fn mesh_data(avatar: &Avatar) -> Vec<MeshData> {
    avatar
        .meshes
        .iter()
        .map(|m| MeshData {
            positions: m.positions.iter().map(|p| p.to_array()).collect(),
            normals: m.normals.iter().map(|p| p.to_array()).collect(),
            joints: m.joints.clone(),
            weights: m.weights.clone(),
            colors: m.colors.clone(),
            primitives: m
                .primitives
                .iter()
                .map(|p| Primitive {
                    indices: p.indices.clone(),
                    base_color: p.base_color,
                    roughness: p.roughness,
                })
                .collect(),
        })
        .collect()
}

/// One frame's draw data, buffers reused between frames.
#[derive(Debug, Clone, Default)]
pub struct StageFrame {
    /// Skinning palette.
    pub palette: Vec<Mat4>,
    /// Per mesh: offsets (empty when the face leaves the mesh alone).
    pub offsets: Vec<Vec<[f32; 3]>>,
    /// Overlay lines.
    pub lines: Vec<LineSegment>,
    /// Overlay points.
    pub points: Vec<Point>,
}

impl StageFrame {
    /// The meshes uploaded as `meshes` (in [`mesh_data`]'s order), each with this frame's
    /// offsets when the face moves it.
    pub fn instances<'a>(&'a self, meshes: &[MeshId]) -> Vec<MeshInstance<'a>> {
        meshes
            .iter()
            .zip(&self.offsets)
            .map(|(&id, off)| {
                if off.is_empty() {
                    MeshInstance::new(id)
                } else {
                    MeshInstance::with_offsets(id, off)
                }
            })
            .collect()
    }

    /// Fills the frame from a posed character.
    pub fn update(&mut self, c: &Character, posed: &Posed, overlays: Overlays) {
        self.palette.clear();
        self.palette.extend_from_slice(&posed.pose.palette);
        self.offsets.resize(c.avatar.meshes.len(), Vec::new());
        for (out, off) in self.offsets.iter_mut().zip(&posed.deform.offsets) {
            out.clear();
            if off.iter().any(|v| *v != Vec3::ZERO) {
                out.extend(off.iter().map(|v| v.to_array()));
            }
        }
        self.lines.clear();
        self.points.clear();
        let bound = |k: usize| c.avatar.joints[k].hanim.is_some();
        if overlays.skeleton {
            for k in 0..c.avatar.joints.len() {
                if !bound(k) {
                    continue;
                }
                // The nearest bound ancestor.
                let mut up = c.avatar.joints[k].parent;
                while let Some(p) = up {
                    if bound(p) {
                        break;
                    }
                    up = c.avatar.joints[p].parent;
                }
                if let Some(p) = up {
                    self.lines.push(LineSegment::new(
                        posed.pose.positions[p],
                        posed.pose.positions[k],
                        BONE,
                    ));
                }
            }
        }
        if overlays.joints {
            for k in 0..c.avatar.joints.len() {
                if bound(k) {
                    self.points.push(Point::new(posed.pose.positions[k], JOINT));
                }
            }
        }
        if overlays.feature_points {
            for (_, p) in c.feature_point_positions(posed) {
                self.points.push(Point {
                    size: 5.0,
                    ..Point::new(p, FEATURE_POINT)
                });
            }
        }
    }
}

/// Bounds of the posed joints, grown by `pad` (flesh around the bones).
pub fn joint_bounds(posed: &Posed, pad: f32) -> (Vec3, Vec3) {
    let mut lo = Vec3::splat(f32::INFINITY);
    let mut hi = Vec3::splat(f32::NEG_INFINITY);
    for p in &posed.pose.positions {
        lo = lo.min(*p);
        hi = hi.max(*p);
    }
    (lo - Vec3::splat(pad), hi + Vec3::splat(pad))
}

/// How many pixels one metre spans at the part of the posed figure nearest the eye, in an
/// image `height_px` pixels high: the finest scale at which any of its surface is seen. The
/// nearest part is a joint centre brought `flesh` closer (never nearer than the near plane);
/// without joints it is taken to be at the near plane, the finest scale possible.
pub fn nearest_pixels_per_metre(camera: &Camera, posed: &Posed, flesh: f32, height_px: u32) -> f32 {
    let nearest = posed
        .pose
        .positions
        .iter()
        .map(|p| p.distance(camera.eye) - flesh)
        .fold(f32::INFINITY, f32::min);
    let nearest = if nearest.is_finite() {
        nearest.max(camera.near)
    } else {
        camera.near
    };
    height_px as f32 / (2.0 * nearest * (camera.fov_y * 0.5).tan())
}

/// Padding around joints that approximates the flesh: 7 % of the avatar's height.
pub fn flesh(avatar: &Avatar) -> f32 {
    let (lo, hi) = avatar.bounds();
    0.07 * (hi.y - lo.y).max(1e-3)
}

/// The camera of a preset for an image of `aspect`. `bounds` is what the whole-figure presets
/// frame (the union over the frames being rendered, so that the camera stays put); `posed` is the
/// frame itself, which `Face` and `Follow` look at; `Upper` frames the rest pose.
pub fn camera(
    preset: CameraPreset,
    c: &Character,
    posed: &Posed,
    bounds: (Vec3, Vec3),
    aspect: f32,
) -> Camera {
    match preset {
        CameraPreset::Front => Camera::frame_box(bounds.0, bounds.1, ViewDirection::Front, aspect),
        CameraPreset::Upper => {
            let (centre, radius) = upper_body_sphere(&c.avatar);
            Camera::face(centre, radius, aspect)
        }
        CameraPreset::Side => Camera::frame_box(bounds.0, bounds.1, ViewDirection::Side, aspect),
        CameraPreset::ThreeQuarter => {
            Camera::frame_box(bounds.0, bounds.1, ViewDirection::ThreeQuarter, aspect)
        }
        CameraPreset::Follow => {
            let (lo, hi) = joint_bounds(posed, flesh(&c.avatar));
            Camera::frame_box(lo, hi, ViewDirection::ThreeQuarter, aspect)
        }
        CameraPreset::Face => {
            let (centre, radius) = face_sphere(c, posed);
            Camera::face(centre, radius, aspect)
        }
    }
}

/// What [`CameraPreset::Upper`] frames: from just above the hip joints to a hand's length over
/// the head (a wave still shows), on the rest pose, so that the framing stays put while the
/// figure moves.
fn upper_body_sphere(a: &Avatar) -> (Vec3, f32) {
    let upm = a.units_per_metre;
    let hips = ["l_hip", "r_hip", "sacroiliac"]
        .iter()
        .filter_map(|j| a.joint_for(j))
        .map(|k| a.joints[k].rest_position.y)
        .fold(f32::NAN, f32::min);
    let (rest_lo, rest_hi) = a.bounds();
    let top = rest_hi.y + 0.12 * upm;
    let floor = if hips.is_finite() {
        hips + 0.1 * upm
    } else {
        rest_lo.y
    };
    let centre = Vec3::new(
        0.5 * (rest_lo.x + rest_hi.x),
        0.5 * (floor + top),
        0.5 * (rest_lo.z + rest_hi.z),
    );
    (centre, 0.5 * (top - floor).max(1e-3))
}

/// Centre and radius of the head: from the feature points when bound, else around the skullbase.
pub fn face_sphere(c: &Character, posed: &Posed) -> (Vec3, f32) {
    let fps = c.feature_point_positions(posed);
    let upm = c.avatar.units_per_metre;
    if fps.len() >= 4 {
        let n = fps.len() as f32;
        let centre = fps.iter().map(|(_, p)| *p).sum::<Vec3>() / n;
        let radius = fps
            .iter()
            .map(|(_, p)| p.distance(centre))
            .fold(0.0f32, f32::max)
            .max(0.08 * upm);
        return (centre, radius * 1.05);
    }
    let head = c
        .avatar
        .joint_for("skullbase")
        .map(|k| posed.pose.positions[k])
        .unwrap_or_else(|| {
            let (lo, hi) = c.avatar.bounds();
            Vec3::new((lo.x + hi.x) * 0.5, hi.y - 0.12 * upm, (lo.z + hi.z) * 0.5)
        });
    (head + Vec3::new(0.0, 0.06, 0.03) * upm, 0.13 * upm)
}

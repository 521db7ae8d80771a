//! A perspective look-at camera, an orbit helper and framing helpers.
//!
//! Conventions (docs/AVATAR.md): metres, +Y up, the figure faces +Z and +X is the figure's left.
//! Matrices are right-handed with wgpu's clip space (depth 0..1, +Y up in NDC), built with
//! `glam::camera::rh` (glam 0.34 dropped `Mat4::perspective_rh`; `docs/GRAPHICS.md` §8, item 3).

use glam::{Mat4, Vec2, Vec3};

/// Vertical field of view the framing helpers use: 30°, a portrait lens that flattens the face
/// less than a wide angle would.
pub const DEFAULT_FOV_Y: f32 = 30.0 * std::f32::consts::PI / 180.0;

/// Free space the framing helpers leave around what they frame (10 % of the view).
const FRAME_MARGIN: f32 = 1.1;

/// Where a framing helper looks from, relative to a figure that faces +Z.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ViewDirection {
    /// From the front (+Z), level.
    Front,
    /// From the figure's left (+X), level.
    Side,
    /// From the front-left, 35° around and 10° above.
    ThreeQuarter,
}

impl ViewDirection {
    /// Unit vector from the framed object towards the eye.
    pub fn to_eye(self) -> Vec3 {
        match self {
            Self::Front => Vec3::Z,
            Self::Side => Vec3::X,
            Self::ThreeQuarter => orbit_direction(35f32.to_radians(), 10f32.to_radians()),
        }
    }
}

/// A perspective camera looking from `eye` at `target`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    /// Eye position (world, m).
    pub eye: Vec3,
    /// The point looked at; it lands in the centre of the image.
    pub target: Vec3,
    /// Approximate up direction (need not be orthogonal to the view direction).
    pub up: Vec3,
    /// Vertical field of view in radians, in (0, π).
    pub fov_y: f32,
    /// Near clipping distance (m), > 0.
    pub near: f32,
    /// Far clipping distance (m), > `near`.
    pub far: f32,
}

impl Default for Camera {
    /// A standing figure of about 1.8 m seen from the front.
    fn default() -> Self {
        Self::look_at(Vec3::new(0.0, 1.0, 4.5), Vec3::new(0.0, 0.9, 0.0), Vec3::Y)
    }
}

impl Camera {
    /// A camera at `eye` looking at `target`, with the default field of view and a near/far
    /// range of 1/100 to 50 times the viewing distance.
    pub fn look_at(eye: Vec3, target: Vec3, up: Vec3) -> Self {
        let distance = eye.distance(target).max(1e-3);
        Self {
            eye,
            target,
            up,
            fov_y: DEFAULT_FOV_Y,
            near: distance * 0.01,
            far: distance * 50.0,
        }
    }

    /// A camera on a sphere around `target`: `yaw` (radians) turns around +Y from the front (+Z,
    /// yaw 0) towards the figure's left (+X, yaw π/2); `pitch` (radians) raises the eye.
    pub fn orbit(target: Vec3, distance: f32, yaw: f32, pitch: f32) -> Self {
        Self::look_at(
            target + orbit_direction(yaw, pitch) * distance,
            target,
            Vec3::Y,
        )
    }

    /// Frames the axis-aligned box `min..max` from `direction`: the box centre in the image
    /// centre and all eight corners inside the image with a margin, for an image of `aspect`
    /// (width / height).
    pub fn frame_box(min: Vec3, max: Vec3, direction: ViewDirection, aspect: f32) -> Self {
        let centre = (min + max) * 0.5;
        let half = (max - min) * 0.5;
        let corners = (0..8).map(|i| {
            Vec3::new(
                if i & 1 == 0 { -half.x } else { half.x },
                if i & 2 == 0 { -half.y } else { half.y },
                if i & 4 == 0 { -half.z } else { half.z },
            )
        });
        let back = direction.to_eye();
        let basis = Basis::new(back, Vec3::Y);
        let tan_v = (DEFAULT_FOV_Y * 0.5).tan() / FRAME_MARGIN;
        let tan_h = tan_v * aspect.max(1e-3);
        // A corner at offset o sits at depth (d - o·back) before the eye; it is inside the view
        // when |o·right| <= tan_h · depth and |o·up| <= tan_v · depth.
        let mut distance = 0.0f32;
        let mut nearest = f32::INFINITY;
        for o in corners {
            let (x, y, z) = (o.dot(basis.right), o.dot(basis.up), o.dot(basis.back));
            distance = distance.max(z + x.abs() / tan_h).max(z + y.abs() / tan_v);
            nearest = nearest.min(-z);
        }
        let distance = distance.max(1e-3);
        let mut camera = Self::look_at(centre + back * distance, centre, Vec3::Y);
        let depth_nearest = distance + nearest;
        camera.near = (depth_nearest * 0.5).clamp(1e-3, distance * 0.5);
        camera.far = distance * 50.0 + half.length();
        camera
    }

    /// A frontal close-up (from +Z) of the sphere at `point` with `radius` (e.g. the head, or a
    /// feature point and its neighbourhood), for an image of `aspect` (width / height).
    pub fn face(point: Vec3, radius: f32, aspect: f32) -> Self {
        let half_v = DEFAULT_FOV_Y * 0.5;
        let half_h = (half_v.tan() * aspect.max(1e-3)).atan();
        let distance = radius.max(1e-4) * FRAME_MARGIN / half_v.min(half_h).sin();
        let mut camera = Self::look_at(point + Vec3::Z * distance, point, Vec3::Y);
        camera.near = (distance - radius * 2.0).max(distance * 0.01);
        camera
    }

    /// The world-to-view matrix.
    pub fn view(&self) -> Mat4 {
        let basis = Basis::new(self.eye - self.target, self.up);
        glam::camera::rh::view::look_at_mat4(self.eye, self.target, basis.up)
    }

    /// The view-to-clip matrix for an image of `aspect` (width / height), wgpu depth 0..1.
    pub fn projection(&self, aspect: f32) -> Mat4 {
        let fov = self.fov_y.clamp(1e-3, std::f32::consts::PI - 1e-3);
        let near = self.near.max(1e-6);
        let far = self.far.max(near * 1.001);
        glam::camera::rh::proj::directx::perspective(fov, aspect.max(1e-6), near, far)
    }

    /// `projection × view`.
    pub fn view_proj(&self, aspect: f32) -> Mat4 {
        self.projection(aspect) * self.view()
    }

    /// Where `point` lands in a `width × height` image, in pixels (x right, y down, the centre
    /// of pixel (i, j) at (i + 0.5, j + 0.5)); `None` if it is behind the eye.
    pub fn project(&self, point: Vec3, width: u32, height: u32) -> Option<Vec2> {
        let clip = self.view_proj(width as f32 / height as f32) * point.extend(1.0);
        if clip.w <= 1e-9 {
            return None;
        }
        let ndc = clip.truncate() / clip.w;
        Some(Vec2::new(
            (ndc.x + 1.0) * 0.5 * width as f32,
            (1.0 - ndc.y) * 0.5 * height as f32,
        ))
    }

    /// The camera's unit right, up and back (towards the eye) vectors.
    pub fn basis(&self) -> (Vec3, Vec3, Vec3) {
        let b = Basis::new(self.eye - self.target, self.up);
        (b.right, b.up, b.back)
    }
}

/// Unit vector for an orbit position (see [`Camera::orbit`]).
fn orbit_direction(yaw: f32, pitch: f32) -> Vec3 {
    Vec3::new(
        pitch.cos() * yaw.sin(),
        pitch.sin(),
        pitch.cos() * yaw.cos(),
    )
}

/// An orthonormal camera frame; falls back to another up vector when `up` is parallel to the
/// viewing direction (looking straight down), so the matrices never degenerate.
struct Basis {
    right: Vec3,
    up: Vec3,
    back: Vec3,
}

impl Basis {
    fn new(back: Vec3, up: Vec3) -> Self {
        let back = back.try_normalize().unwrap_or(Vec3::Z);
        let right = up
            .cross(back)
            .try_normalize()
            .or_else(|| Vec3::NEG_Z.cross(back).try_normalize())
            .unwrap_or(Vec3::X);
        Self {
            right,
            up: back.cross(right),
            back,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const W: u32 = 320;
    const H: u32 = 240;

    #[test]
    fn target_projects_to_the_image_centre() {
        let c = Camera::orbit(Vec3::new(0.3, 1.2, -0.4), 3.0, 0.7, 0.2);
        let p = c.project(c.target, W, H).expect("in front");
        assert!((p - Vec2::new(160.0, 120.0)).length() < 1e-3, "{p}");
    }

    #[test]
    fn up_is_up_and_left_is_left_in_the_front_view() {
        let c = Camera::look_at(Vec3::new(0.0, 0.0, 5.0), Vec3::ZERO, Vec3::Y);
        let above = c.project(Vec3::Y, W, H).expect("in front");
        let figure_left = c.project(Vec3::X, W, H).expect("in front");
        assert!(above.y < 120.0, "{above}");
        // Seen from the front, the figure's left (+X) is on the image's right.
        assert!(figure_left.x > 160.0, "{figure_left}");
    }

    #[test]
    fn behind_the_eye_is_none() {
        let c = Camera::look_at(Vec3::new(0.0, 0.0, 5.0), Vec3::ZERO, Vec3::Y);
        assert!(c.project(Vec3::new(0.0, 0.0, 6.0), W, H).is_none());
    }

    #[test]
    fn orbit_keeps_the_distance() {
        let c = Camera::orbit(Vec3::ONE, 2.5, 1.0, -0.3);
        assert!((c.eye.distance(c.target) - 2.5).abs() < 1e-5);
        assert!(
            Camera::orbit(Vec3::ZERO, 1.0, std::f32::consts::FRAC_PI_2, 0.0)
                .eye
                .x
                > 0.99
        );
    }

    #[test]
    fn frame_box_keeps_every_corner_inside_and_touches_an_edge() {
        let (min, max) = (Vec3::new(-0.3, 0.0, -0.2), Vec3::new(0.3, 1.8, 0.25));
        for direction in [
            ViewDirection::Front,
            ViewDirection::Side,
            ViewDirection::ThreeQuarter,
        ] {
            for (w, h) in [(W, H), (H, W), (640, 480)] {
                let c = Camera::frame_box(min, max, direction, w as f32 / h as f32);
                let mut lo = Vec2::splat(f32::INFINITY);
                let mut hi = Vec2::splat(f32::NEG_INFINITY);
                for i in 0..8 {
                    let corner = Vec3::select(
                        glam::BVec3::new(i & 1 == 1, i & 2 == 2, i & 4 == 4),
                        max,
                        min,
                    );
                    let p = c.project(corner, w, h).expect("in front");
                    lo = lo.min(p);
                    hi = hi.max(p);
                    let depth = (corner - c.eye).dot(-c.basis().2);
                    assert!(depth > c.near && depth < c.far, "{direction:?}: {depth}");
                }
                assert!(lo.x >= 0.0 && lo.y >= 0.0, "{direction:?} {w}x{h}: {lo}");
                assert!(
                    hi.x <= w as f32 && hi.y <= h as f32,
                    "{direction:?} {w}x{h}: {hi}"
                );
                // Tight: along one axis the box spans at least 80 % of the image.
                let span = (hi - lo) / Vec2::new(w as f32, h as f32);
                assert!(span.max_element() > 0.8, "{direction:?} {w}x{h}: {span}");
            }
        }
    }

    #[test]
    fn face_close_up_fits_the_sphere() {
        let point = Vec3::new(0.0, 1.65, 0.1);
        let c = Camera::face(point, 0.12, 4.0 / 3.0);
        let top = c
            .project(point + Vec3::Y * 0.12, 640, 480)
            .expect("in front");
        let centre = c.project(point, 640, 480).expect("in front");
        assert!((centre - Vec2::new(320.0, 240.0)).length() < 1e-2);
        assert!(top.y > 0.0 && top.y < 40.0, "{top}");
        assert!(c.near < 0.12 * FRAME_MARGIN / (DEFAULT_FOV_Y * 0.5).sin() - 0.12);
    }

    #[test]
    fn looking_straight_down_does_not_degenerate() {
        let c = Camera::look_at(Vec3::new(0.0, 5.0, 0.0), Vec3::ZERO, Vec3::Y);
        assert!(c.view_proj(1.0).is_finite());
        let p = c.project(Vec3::ZERO, W, H).expect("in front");
        assert!((p - Vec2::new(160.0, 120.0)).length() < 1e-3);
    }
}

//! The viewer's camera: an orbit around a target (drag to orbit, pan, wheel to zoom), presets
//! (front, side, face) framed with the renderer's helpers, and follow-the-root.

use glam::Vec3;

use crate::render::Camera;

/// Steepest pitch (radians): just short of the poles, where the view would flip.
const MAX_PITCH: f32 = 1.5;

/// An orbit camera: yaw around +Y from the front (+Z), pitch up, distance from the target.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Orbit {
    /// The point looked at (model units).
    pub target: Vec3,
    /// Distance from eye to target (model units).
    pub distance: f32,
    /// Radians around +Y; 0 looks from the front, π/2 from the figure's left.
    pub yaw: f32,
    /// Radians above the horizon.
    pub pitch: f32,
}

impl Default for Orbit {
    fn default() -> Self {
        Orbit {
            target: Vec3::new(0.0, 0.9, 0.0),
            distance: 4.5,
            yaw: 0.0,
            pitch: 0.0,
        }
    }
}

impl Orbit {
    /// The orbit that matches a framing camera (its target, distance and direction).
    pub fn from_camera(c: &Camera) -> Orbit {
        let back = (c.eye - c.target).try_normalize().unwrap_or(Vec3::Z);
        Orbit {
            target: c.target,
            distance: c.eye.distance(c.target).max(1e-3),
            yaw: back.x.atan2(back.z),
            pitch: back.y.clamp(-1.0, 1.0).asin(),
        }
    }

    /// The renderer's camera; near and far follow the distance.
    pub fn camera(&self) -> Camera {
        Camera::orbit(self.target, self.distance, self.yaw, self.pitch)
    }

    /// Turns by a pointer drag of `dx, dy` pixels (a full turn for 600 px).
    pub fn rotate(&mut self, dx: f32, dy: f32) {
        let k = std::f32::consts::TAU / 600.0;
        self.yaw = (self.yaw - dx * k).rem_euclid(std::f32::consts::TAU);
        self.pitch = (self.pitch + dy * k).clamp(-MAX_PITCH, MAX_PITCH);
    }

    /// Moves the target in the view plane by a drag of `dx, dy` pixels in a view `height` px
    /// high, so the point under the pointer stays under it.
    pub fn pan(&mut self, dx: f32, dy: f32, height: f32) {
        let c = self.camera();
        let (right, up, _) = c.basis();
        let per_px = 2.0 * self.distance * (c.fov_y * 0.5).tan() / height.max(1.0);
        self.target += (-right * dx + up * dy) * per_px;
    }

    /// Zooms by `factor` (> 1 closer), limited to sane distances.
    pub fn zoom(&mut self, factor: f32) {
        if factor.is_finite() && factor > 0.0 {
            self.distance = (self.distance / factor).clamp(1e-2, 1e4);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn from_camera_round_trips() {
        let o = Orbit {
            target: Vec3::new(0.1, 1.0, 0.2),
            distance: 3.0,
            yaw: 0.6,
            pitch: 0.3,
        };
        let back = Orbit::from_camera(&o.camera());
        assert!((back.yaw - o.yaw).abs() < 1e-4 && (back.pitch - o.pitch).abs() < 1e-4);
        assert!((back.distance - 3.0).abs() < 1e-4);
    }

    #[test]
    fn rotate_clamps_the_pitch_and_zoom_the_distance() {
        let mut o = Orbit::default();
        o.rotate(0.0, 10_000.0);
        assert_eq!(o.pitch, MAX_PITCH);
        o.zoom(2.0);
        assert!((o.distance - 2.25).abs() < 1e-5);
        o.zoom(f32::NAN);
        o.zoom(0.0);
        assert!((o.distance - 2.25).abs() < 1e-5);
    }

    #[test]
    fn pan_keeps_the_distance_and_moves_sideways() {
        let mut o = Orbit::default();
        o.pan(100.0, 0.0, 500.0);
        assert!(o.target.x < 0.0, "{}", o.target);
        assert!((o.target.y - 0.9).abs() < 1e-5);
    }
}

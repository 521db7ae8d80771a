//! What the panels of the viewer share and none of them owns (issue #16): the view's options,
//! its anti-aliasing, the parameters a curve can plot. This file imports no panel, so the panels
//! and [`super::app`] import it without a module cycle.

use std::sync::Arc;

use glam::Vec3;

use crate::anim::Frame;
use crate::character::{Character, Posed};
use crate::render::SAMPLE_COUNT;
use crate::stage::Overlays;
use crate::standard;

/// What the 3D view shows besides the avatar.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ViewOptions {
    /// Skeleton, joints, feature points, grid.
    pub overlays: Overlays,
    /// Joint names and feature point labels beside the overlays.
    pub labels: bool,
    /// Lines from each feature point's neutral-face position to where the FAPs move it.
    pub fap_vectors: bool,
    /// Keep the camera on the figure as it moves.
    pub follow: bool,
    /// When the 3D view is multisampled (the window picks the default for its adapter).
    pub antialiasing: Antialiasing,
}

impl Default for ViewOptions {
    fn default() -> Self {
        ViewOptions {
            overlays: Overlays {
                grid: true,
                ..Overlays::default()
            },
            labels: true,
            fap_vectors: false,
            follow: false,
            antialiasing: Antialiasing::default(),
        }
    }
}

/// When the 3D view is multisampled ([`SAMPLE_COUNT`] samples per pixel) rather than drawn
/// with one sample. Named in settings files (issue #17) as on the command line: `always`,
/// `still`, `off`.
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
pub enum Antialiasing {
    /// Always multisampled.
    #[default]
    Always,
    /// One sample while the view moves (playing, scrubbing, dragging the camera), multisampled
    /// again as soon as it stands still: on a software rasteriser a 4× frame of the avatar
    /// costs about twice a 1× one (docs/PERFORMANCE.md).
    #[value(name = "still")]
    #[serde(rename = "still")]
    WhenStill,
    /// Never multisampled.
    Off,
}

impl Antialiasing {
    /// The three choices, in the order the toolbar offers them.
    pub const ALL: [Antialiasing; 3] = [
        Antialiasing::Always,
        Antialiasing::WhenStill,
        Antialiasing::Off,
    ];

    /// Samples per pixel for a view that is (`moving`) or is not changing from frame to frame.
    pub fn samples(self, moving: bool) -> u32 {
        match self {
            Antialiasing::Always => SAMPLE_COUNT,
            Antialiasing::WhenStill if !moving => SAMPLE_COUNT,
            Antialiasing::WhenStill | Antialiasing::Off => 1,
        }
    }

    /// A short label.
    pub fn label(self) -> &'static str {
        match self {
            Antialiasing::Always => "AA 4×",
            Antialiasing::WhenStill => "AA 4× still",
            Antialiasing::Off => "AA off",
        }
    }

    /// The default for an adapter: multisampling whenever a GPU does it in hardware, only
    /// while still on a CPU rasteriser (lavapipe, llvmpipe, WARP).
    pub fn for_adapter(device_type: wgpu::DeviceType) -> Self {
        match device_type {
            wgpu::DeviceType::Cpu => Antialiasing::WhenStill,
            _ => Antialiasing::Always,
        }
    }
}

/// A plottable parameter (in settings files, issue #17: `{"fap": 3}`, `{"bap": 39}`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Param {
    /// Low-level FAP 3–68.
    Fap(u8),
    /// BAP 1–296.
    Bap(u16),
}

impl Param {
    /// `FAP 3 open_jaw`.
    pub fn label(self) -> String {
        match self {
            Param::Fap(n) => format!("FAP {n} {}", standard::fap::fap(n).map_or("?", |d| d.name)),
            Param::Bap(n) => format!("BAP {n} {}", standard::bap::bap(n).map_or("?", |d| d.name)),
        }
    }

    /// The value in file units in `frame`.
    pub fn value(self, frame: &Frame) -> f32 {
        match self {
            Param::Fap(n) => frame.fap(usize::from(n)),
            Param::Bap(n) => frame.bap(usize::from(n)),
        }
    }
}

/// The posed character at the playhead.
pub struct Scene {
    /// The avatar and its rigs.
    pub character: Arc<Character>,
    /// The pose of the frame at the playhead.
    pub posed: Posed,
    /// The same body with a neutral face (for FAP displacement vectors).
    pub neutral_face: Posed,
    /// What the whole-figure presets frame.
    pub bounds: (Vec3, Vec3),
    /// Which model this is: counts the models opened, so that the renderer knows when to
    /// upload new meshes.
    pub model: u64,
}

/// What the drawing and the window's 3D renderer share about the 3D view.
#[derive(Debug, Clone, Copy, Default)]
pub struct ViewportLink {
    /// The texture showing the 3D view (set by the window; `None` in tests).
    pub texture: Option<egui::TextureId>,
    /// The view's rectangle in points, as last laid out.
    pub rect: Option<egui::Rect>,
    /// Pixels per point of the last layout.
    pub pixels_per_point: f32,
    /// The window copies the 3D view into the frame under the panels (egui draws nothing
    /// there but labels).
    pub drawn_behind: bool,
}

/// What the viewer has to tell the user, shown over the 3D view until dismissed.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Messages {
    /// The last load error (shown until dismissed or the next successful load).
    pub error: Option<String>,
    /// Where the last screenshot went, or why it failed.
    pub notice: Option<String>,
}

/// What a key or a button asked of the window, taken by the window after it drew the frame.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Requests {
    /// A screenshot (F12).
    pub screenshot: bool,
    /// Closing (Ctrl+Q), as for a close request.
    pub quit: bool,
}

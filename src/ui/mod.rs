//! The interactive viewer (issue #7): a winit window with egui panels around a 3D view drawn by
//! [`crate::render::SceneRenderer`].
//!
//! State and drawing are apart: [`App`] holds everything the viewer knows (document, transport,
//! lanes, camera, overlays, inspector, selection, messages) and lays out the panels from it, so
//! tests run it headless through egui_kittest; [`window`] is the only part that needs a display
//! (the winit event loop, the surface, the 3D render into a texture, screenshots).
//!
//! Files: [`app`] (the model and the layout), [`transport`] (playhead and playback),
//! [`transport_bar`], [`timeline`], [`lanes`] (enable/solo/offset per track), [`inspector`],
//! [`conventions`] (the producer convention per track, chosen live), [`live`] (a live take
//! shown as it grows),
//! [`curves`], [`viewport`] (the 3D view's egui side), [`orbit`] (the camera), [`picking`],
//! [`loading`] (files off the UI thread), [`gui_painter`] (egui's triangles on wgpu), [`presenter`] (frames presented off the UI thread), [`toolbar`], [`stats`] (F3), [`render3d`] (the 3D view
//! into a texture), [`screenshot`] (F12) (a paired `.wav` is read by `formats::wav`),
//! [`settings`] (what the viewer remembers between runs, issue #17),
//! [`audio`] (playback in sync: the audio clock drives the playhead), [`audio_out`] (ALSA,
//! loaded at run time), [`window`].

pub mod app;
pub mod audio;
pub mod audio_out;
pub mod conventions;
pub mod curves;
pub mod gui_painter;
pub mod inspector;
pub mod lanes;
pub mod live;
pub mod loading;
pub mod orbit;
pub mod picking;
pub mod presenter;
pub mod render3d;
pub mod screenshot;
pub mod settings;
pub mod stats;
pub mod timeline;
pub mod toolbar;
pub mod transport;
pub mod transport_bar;
pub mod viewport;
pub mod window;

pub use app::App;
pub use loading::Document;
pub use render3d::Antialiasing;
pub use settings::{FileStore, Settings, SettingsStore};
pub use window::{ViewOptions as WindowOptions, run};

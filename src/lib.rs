//! fbaview: a viewer and toolkit for MPEG-4 Face and Body Animation (ISO/IEC 14496-2 FBA).
//!
//! Data flows one way (see `docs/ARCHITECTURE.md`): [`formats`] (text files) produce an
//! [`anim::Animation`]; everything downstream consumes one. [`standard`] holds the MPEG-4
//! tables as data. [`load`] picks a reader by file type, and [`report`] computes what `info`
//! and `dump` print.

pub mod anim;
pub mod avatar;
pub mod blame;
pub mod body;
pub mod character;
pub mod codec;
pub mod convention;
pub mod export;
pub mod face;
pub mod formats;
pub mod live;
pub mod load;
#[cfg(target_arch = "wasm32")]
pub mod page_render;
pub mod render;
pub mod render_job;
pub mod report;
pub mod stage;
pub mod standard;
pub mod ui;
#[cfg(not(target_arch = "wasm32"))]
pub mod web_server;

/// The bundled demo animation (authored for fbaview by `cargo xtask demo`; see
/// `assets/README.md`).
pub mod demo {
    /// `assets/demo.fba`: the demo as our encoder wrote it (what the viewer opens on).
    pub const FBA: &[u8] = include_bytes!("../assets/demo.fba");
    /// `assets/demo.wav`: the voice in sync with the demo's visemes.
    pub const WAV: &[u8] = include_bytes!("../assets/demo.wav");
    /// `assets/demo.fap`: the decoded face track as text.
    pub const FAP: &[u8] = include_bytes!("../assets/demo.fap");
    /// `assets/demo.bap`: the decoded body track as text.
    pub const BAP: &[u8] = include_bytes!("../assets/demo.bap");
}

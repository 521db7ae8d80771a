//! The integration tests, as one test binary: each of them used to be its own binary, and each
//! linked wgpu and egui (issue #16). A module per area; `common` holds the helpers they share.
//!
//! One process runs them all, on parallel threads: a test may not change the process's
//! environment or current directory, and whatever else they share (a display number, a port, a
//! file under `target/`) must be taken so that two tests never get the same one
//! (`common::xvfb::start`, ports chosen by the system with `:0`, `tempfile` directories).
//!
//! `cargo test --test it` runs them; `cargo test --test it golden::` one module, for example.

mod common;

mod avatar;
mod body_bvh;
mod body_pose;
mod cli;
mod cli_bad_input;
mod codec_bits;
mod codec_errors;
mod codec_roundtrip;
mod conventions;
mod export_gltf;
mod face;
mod face_blendshapes;
mod face_collisions;
mod face_deform;
mod fuzz_regressions;
mod golden;
mod gui_painter;
mod lod;
mod render;
mod roundtrip;
mod samples;
mod ui;
mod ui_cli;
mod variants;
mod web;

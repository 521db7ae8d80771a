//! The toolbar above the 3D view: the document and the Recent menu (issue #17), camera presets,
//! overlay switches, panels.

use std::path::PathBuf;

use super::session::{Antialiasing, ViewOptions};
use super::settings::RecentFiles;
use crate::stage::CameraPreset;

/// What the toolbar shows and switches.
#[derive(Debug)]
pub struct Toolbar<'a> {
    /// The document's title.
    pub title: &'a str,
    /// Loads are running.
    pub loading: bool,
    /// The files opened last.
    pub recent: &'a RecentFiles,
    /// The camera preset last chosen.
    pub preset: CameraPreset,
    /// Overlays and camera behaviour, switched in place.
    pub view: &'a mut ViewOptions,
    /// Set when anti-aliasing is chosen here.
    pub antialiasing_chosen: &'a mut bool,
    /// The inspector is shown.
    pub inspector_open: &'a mut bool,
    /// The frame-time overlay is shown.
    pub show_stats: &'a mut bool,
}

/// What the toolbar asks of the viewer, in the order it was asked.
#[derive(Debug, Clone, PartialEq)]
pub enum ToolbarAction {
    /// Apply this camera preset (the one in effect: reset the camera).
    Preset(CameraPreset),
    /// Pose again (the FAP vectors were switched).
    RefreshPose,
    /// Open these files (an entry of the Recent menu).
    Open(Vec<PathBuf>),
    /// Empty the recent list and save the settings.
    ClearRecent,
    /// Ask the platform for files to open (a page's file picker).
    PickFiles,
}

/// Draws the toolbar; returns what it was asked to do.
pub fn show(ui: &mut egui::Ui, bar: Toolbar<'_>) -> Vec<ToolbarAction> {
    let mut actions = Vec::new();
    ui.horizontal_wrapped(|ui| {
        ui.strong(format!("fbaview — {}", bar.title));
        recent_menu(ui, bar.recent, &mut actions);
        if super::platform::PICKS_FILES
            && ui
                .button("Open…")
                .on_hover_text(
                    "Open .fap, .bap, .fba, .epf and .wav files, or a model (.glb, .gltf with its \
                     .bin, .vrm); dropping them on the page does too",
                )
                .clicked()
        {
            actions.push(ToolbarAction::PickFiles);
        }
        if bar.loading {
            ui.spinner();
            ui.label("loading…");
        }
        ui.separator();
        for (label, preset, key) in [
            ("Front", CameraPreset::Front, "1"),
            ("Upper", CameraPreset::Upper, "2"),
            ("Side", CameraPreset::Side, "3"),
            ("Face", CameraPreset::Face, "F"),
        ] {
            if ui
                .selectable_label(bar.preset == preset, label)
                .on_hover_text(format!("Camera preset ({key})"))
                .clicked()
            {
                actions.push(ToolbarAction::Preset(preset));
            }
        }
        if ui
            .button("Reset")
            .on_hover_text("Reset the camera (R)")
            .clicked()
        {
            actions.push(ToolbarAction::Preset(bar.preset));
        }
        ui.checkbox(&mut bar.view.follow, "Follow")
            .on_hover_text("Keep the camera on the figure (C)");
        ui.separator();
        let o = &mut bar.view.overlays;
        ui.checkbox(&mut o.skeleton, "Skeleton");
        ui.checkbox(&mut o.joints, "Joints");
        ui.checkbox(&mut o.feature_points, "Feature points");
        let vectors = ui
            .checkbox(&mut bar.view.fap_vectors, "FAP vectors")
            .on_hover_text("From each feature point's neutral position to where the FAPs move it");
        if vectors.changed() {
            actions.push(ToolbarAction::RefreshPose);
        }
        ui.checkbox(&mut bar.view.labels, "Labels");
        ui.checkbox(&mut bar.view.overlays.grid, "Grid");
        ui.checkbox(&mut bar.view.overlays.wireframe, "Wireframe")
            .on_hover_text("The edges of the avatar's triangles (W)");
        egui::ComboBox::from_id_salt("antialiasing")
            .selected_text(bar.view.antialiasing.label())
            .show_ui(ui, |ui| {
                for a in Antialiasing::ALL {
                    if ui
                        .selectable_value(&mut bar.view.antialiasing, a, a.label())
                        .clicked()
                    {
                        // Remembered from now on; the adapter's default no longer applies.
                        *bar.antialiasing_chosen = true;
                    }
                }
            })
            .response
            .on_hover_text(
                "Anti-aliasing of the 3D view: 4× MSAA always, 4× only while the view stands \
                 still (one sample while playing or dragging: faster on a CPU rasteriser), or off",
            );
        ui.separator();
        ui.toggle_value(bar.inspector_open, "Inspector");
        ui.toggle_value(bar.show_stats, "Stats")
            .on_hover_text("Frame times (F3)");
    });
    actions
}

/// The Recent menu: the files opened last by file name (full paths on hover), most recent first;
/// one that is gone is shown disabled. A click opens the entry as a dropped file would be
/// (its same-named companions paired again).
fn recent_menu(ui: &mut egui::Ui, recent: &RecentFiles, actions: &mut Vec<ToolbarAction>) {
    ui.menu_button("Recent", |ui| {
        if recent.is_empty() {
            ui.weak("No recent files");
            return;
        }
        let entries = recent.entries().to_vec();
        let labels: Vec<String> = entries.iter().map(|e| e.label()).collect();
        let mut open = None;
        for (entry, label) in entries.iter().zip(&labels) {
            // Two entries of the same name: the folder tells them apart.
            let text = if labels.iter().filter(|l| *l == label).count() > 1 {
                let folder = entry.files[0]
                    .parent()
                    .map(|d| d.display().to_string())
                    .unwrap_or_default();
                format!("{label}  ({folder})")
            } else {
                label.clone()
            };
            let exists = entry.exists();
            let r = ui
                .add_enabled(exists, egui::Button::new(text))
                .on_hover_text(entry.paths())
                .on_disabled_hover_text(format!("No longer there:\n{}", entry.paths()));
            if r.clicked() {
                open = Some(entry.files.clone());
            }
        }
        ui.separator();
        if ui.button("Clear recent").clicked() {
            actions.push(ToolbarAction::ClearRecent);
        }
        if let Some(files) = open {
            actions.push(ToolbarAction::Open(files));
            ui.close();
        }
    });
}

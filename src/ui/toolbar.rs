//! The toolbar above the 3D view: the document and the Recent menu (issue #17), camera presets,
//! overlay switches, panels.

use super::app::{App, CameraPreset};
use super::render3d::Antialiasing;

/// Draws the toolbar.
pub fn show(ui: &mut egui::Ui, app: &mut App) {
    ui.horizontal_wrapped(|ui| {
        ui.strong(format!("fbaview — {}", app.doc.title));
        recent_menu(ui, app);
        if app.loading() {
            ui.spinner();
            ui.label("loading…");
        }
        ui.separator();
        let aspect = app.viewport_aspect();
        for (label, preset, key) in [
            ("Front", CameraPreset::Front, "1"),
            ("Upper", CameraPreset::Upper, "2"),
            ("Side", CameraPreset::Side, "3"),
            ("Face", CameraPreset::Face, "F"),
        ] {
            if ui
                .selectable_label(app.preset == preset, label)
                .on_hover_text(format!("Camera preset ({key})"))
                .clicked()
            {
                app.apply_preset(preset, aspect);
            }
        }
        if ui
            .button("Reset")
            .on_hover_text("Reset the camera (R)")
            .clicked()
        {
            app.apply_preset(app.preset, aspect);
        }
        ui.checkbox(&mut app.view.follow, "Follow")
            .on_hover_text("Keep the camera on the figure (C)");
        ui.separator();
        let o = &mut app.view.overlays;
        ui.checkbox(&mut o.skeleton, "Skeleton");
        ui.checkbox(&mut o.joints, "Joints");
        ui.checkbox(&mut o.feature_points, "Feature points");
        let vectors = ui
            .checkbox(&mut app.view.fap_vectors, "FAP vectors")
            .on_hover_text("From each feature point's neutral position to where the FAPs move it");
        if vectors.changed() {
            app.refresh_pose();
        }
        ui.checkbox(&mut app.view.labels, "Labels");
        ui.checkbox(&mut app.view.overlays.grid, "Grid");
        ui.checkbox(&mut app.view.overlays.wireframe, "Wireframe")
            .on_hover_text("The edges of the avatar's triangles (W)");
        egui::ComboBox::from_id_salt("antialiasing")
            .selected_text(app.view.antialiasing.label())
            .show_ui(ui, |ui| {
                for a in Antialiasing::ALL {
                    if ui
                        .selectable_value(&mut app.view.antialiasing, a, a.label())
                        .clicked()
                    {
                        // Remembered from now on; the adapter's default no longer applies.
                        app.antialiasing_chosen = true;
                    }
                }
            })
            .response
            .on_hover_text(
                "Anti-aliasing of the 3D view: 4× MSAA always, 4× only while the view stands \
                 still (one sample while playing or dragging: faster on a CPU rasteriser), or off",
            );
        ui.separator();
        ui.toggle_value(&mut app.inspector.open, "Inspector");
        ui.toggle_value(&mut app.show_stats, "Stats")
            .on_hover_text("Frame times (F3)");
    });
}

/// The Recent menu: the files opened last by file name (full paths on hover), most recent first;
/// one that is gone is shown disabled. A click opens the entry as a dropped file would be
/// (its same-named companions paired again).
fn recent_menu(ui: &mut egui::Ui, app: &mut App) {
    ui.menu_button("Recent", |ui| {
        if app.recent.is_empty() {
            ui.weak("No recent files");
            return;
        }
        let entries = app.recent.entries().to_vec();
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
            app.recent.clear();
            let _ = app.save_settings();
        }
        if let Some(files) = open {
            app.open(files);
            ui.close();
        }
    });
}

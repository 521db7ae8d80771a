//! The 3D view's egui side: the rendered image (the window renders it into a texture), camera
//! input (drag to orbit, right/middle or Shift-drag to pan, wheel to zoom), picking on click,
//! labels of joints and feature points, the selection, the frame-time overlay and messages.

use egui::{Align2, Color32, FontId, Pos2, Rect, Sense, Stroke, pos2, vec2};
use glam::{Mat4, Vec2, Vec3};

use super::app::App;
use super::picking::{self, Pick, Picker, Sphere, pixel_ray};
use crate::render::{LineSegment, Point};

/// Background of the view when no image is there (tests, before the first render): the
/// renderer's default background in sRGB.
const EMPTY: Color32 = Color32::from_rgb(64, 66, 70);
const SELECTED: [f32; 4] = [0.1, 1.0, 0.3, 1.0];
const FAP_VECTOR: [f32; 4] = [1.0, 0.9, 0.1, 1.0];

/// Draws the view and handles its input.
pub fn show(ui: &mut egui::Ui, app: &mut App) {
    let rect = ui.available_rect_before_wrap();
    let response = ui.allocate_rect(rect, Sense::click_and_drag());
    app.viewport.rect = Some(rect);
    app.viewport.pixels_per_point = ui.ctx().pixels_per_point();
    let aspect = rect.width() / rect.height().max(1.0);
    app.frame_view_once(aspect);
    camera_input(ui, app, &response, rect);
    if response.clicked()
        && let Some(p) = response.interact_pointer_pos()
    {
        let start = std::time::Instant::now();
        let pick = pick_at(app, p - rect.min, rect.size());
        app.stats.last_pick = Some(start.elapsed());
        app.select(pick);
    }

    let painter = ui.painter_at(rect);
    match app.viewport.texture {
        Some(tex) => {
            let uv = Rect::from_min_max(pos2(0.0, 0.0), pos2(1.0, 1.0));
            painter.image(tex, rect, uv, Color32::WHITE);
        }
        None if app.viewport.drawn_behind => {}
        None => {
            painter.rect_filled(rect, 0.0, EMPTY);
        }
    }
    labels(&painter, app, rect);
    if app.show_stats {
        stats_overlay(&painter, app, rect);
    }
    if ui.ctx().input(|i| !i.raw.hovered_files.is_empty()) {
        painter.rect_filled(rect, 0.0, Color32::from_black_alpha(140));
        painter.text(
            rect.center(),
            Align2::CENTER_CENTER,
            "Drop .fap / .bap / .fba files to open them",
            FontId::proportional(22.0),
            Color32::WHITE,
        );
    }
    messages(ui, app, rect);
}

fn camera_input(ui: &egui::Ui, app: &mut App, r: &egui::Response, rect: Rect) {
    let shift = ui.input(|i| i.modifiers.shift);
    let d = r.drag_delta();
    if r.dragged_by(egui::PointerButton::Primary) && !shift {
        app.orbit.rotate(d.x, d.y);
    } else if r.dragged_by(egui::PointerButton::Secondary)
        || r.dragged_by(egui::PointerButton::Middle)
        || (r.dragged_by(egui::PointerButton::Primary) && shift)
    {
        app.orbit.pan(d.x, d.y, rect.height());
    }
    if r.hovered() {
        let (scroll, zoom) = ui.input(|i| (i.smooth_scroll_delta.y, i.zoom_delta()));
        let factor = (scroll / 300.0).exp() * zoom;
        if factor != 1.0 {
            app.orbit.zoom(factor);
        }
    }
}

/// The view-projection matrix of the current camera for a view of `size`.
fn view_proj(app: &App, size: egui::Vec2) -> Mat4 {
    app.orbit.camera().view_proj(size.x / size.y.max(1.0))
}

/// Where world point `p` lands in `rect` (points), `None` behind the eye.
fn to_screen(vp: Mat4, p: Vec3, rect: Rect) -> Option<Pos2> {
    let clip = vp * p.extend(1.0);
    if clip.w <= 1e-6 {
        return None;
    }
    let ndc = clip.truncate() / clip.w;
    Some(pos2(
        rect.left() + (ndc.x + 1.0) * 0.5 * rect.width(),
        rect.top() + (1.0 - ndc.y) * 0.5 * rect.height(),
    ))
}

/// The pickable spheres of the current pose: bound joints always, feature points when shown.
pub fn pick_spheres(app: &App) -> Vec<Sphere> {
    let Some(s) = &app.scene else {
        return Vec::new();
    };
    let c = &s.character;
    let (lo, hi) = c.avatar.bounds();
    let height = (hi.y - lo.y).max(1e-3);
    let mut out: Vec<Sphere> = c
        .avatar
        .joints
        .iter()
        .enumerate()
        .filter(|(_, j)| j.hanim.is_some())
        .filter_map(|(k, _)| {
            Some(Sphere {
                pick: Pick::Joint(k),
                centre: *s.posed.pose.positions.get(k)?,
                radius: 0.03 * height,
            })
        })
        .collect();
    if app.view.overlays.feature_points {
        out.extend(
            c.feature_point_positions(&s.posed)
                .into_iter()
                .map(|(label, p)| Sphere {
                    pick: Pick::FeaturePoint(label),
                    centre: p,
                    radius: 0.006 * height,
                }),
        );
    }
    out
}

/// What is under `at` (points from the view's corner) in a view of `size` points: a joint or
/// feature point sphere the ray passes through, else the joint that moves the skinned surface
/// under the pointer most (the largest skin weight of the triangle's corner nearest the hit,
/// or its nearest ancestor bound to an H-Anim joint).
pub fn pick_at(app: &App, at: egui::Vec2, size: egui::Vec2) -> Option<Pick> {
    let picker = Picker::new(pick_spheres(app));
    let (o, d) = pixel_ray(
        Vec2::new(at.x, at.y),
        Vec2::new(size.x, size.y),
        view_proj(app, size),
    );
    if let Some((s, _)) = picker.pick(o, d) {
        return Some(s.pick.clone());
    }
    surface_joint(app, o, d).map(Pick::Joint)
}

/// The joint that moves the surface where the ray `o + t·d` first meets the posed avatar.
fn surface_joint(app: &App, o: Vec3, d: Vec3) -> Option<usize> {
    let s = app.scene.as_ref()?;
    let avatar = &s.character.avatar;
    let mut skinned = Vec::new();
    let mut best: Option<(f32, usize, u32)> = None;
    for (m, mesh) in avatar.meshes.iter().enumerate() {
        s.character.skin_mesh(&s.posed, m, &mut skinned);
        for p in &mesh.primitives {
            if let Some(hit) = picking::ray_mesh(o, d, &skinned, &p.indices)
                && best.is_none_or(|b| hit.t < b.0)
            {
                let corner = (0..3)
                    .max_by(|&a, &b| hit.weights[a].total_cmp(&hit.weights[b]))
                    .unwrap_or(0);
                best = Some((hit.t, m, p.indices[hit.triangle * 3 + corner]));
            }
        }
    }
    let (_, m, v) = best?;
    let mesh = &avatar.meshes[m];
    let (joints, weights) = (mesh.joints.get(v as usize)?, mesh.weights.get(v as usize)?);
    let strongest = (0..4).max_by(|&a, &b| weights[a].total_cmp(&weights[b]))?;
    let mut k = Some(usize::from(joints[strongest]));
    while let Some(j) = k {
        let joint = avatar.joints.get(j)?;
        if joint.hanim.is_some() {
            return Some(j);
        }
        k = joint.parent;
    }
    None
}

/// Extra overlays the 3D renderer draws: the selection and the FAP displacement vectors.
pub fn overlay_extras(app: &App, lines: &mut Vec<LineSegment>, points: &mut Vec<Point>) {
    let Some(s) = &app.scene else { return };
    let c = &s.character;
    if app.view.fap_vectors {
        let neutral: std::collections::HashMap<String, Vec3> = c
            .feature_point_positions(&s.neutral_face)
            .into_iter()
            .collect();
        for (label, p) in c.feature_point_positions(&s.posed) {
            if let Some(&n) = neutral.get(&label)
                && n.distance(p) > 1e-6
            {
                lines.push(LineSegment {
                    width: 2.0,
                    ..LineSegment::new(n, p, FAP_VECTOR)
                });
                points.push(Point {
                    size: 4.0,
                    ..Point::new(n, FAP_VECTOR)
                });
            }
        }
    }
    match &app.selection {
        Some(Pick::Joint(k)) => {
            if let Some(&p) = s.posed.pose.positions.get(*k) {
                points.push(Point {
                    size: 14.0,
                    ..Point::new(p, SELECTED)
                });
            }
        }
        Some(Pick::FeaturePoint(l)) => {
            if let Some((_, p)) = c
                .feature_point_positions(&s.posed)
                .into_iter()
                .find(|(x, _)| x == l)
            {
                points.push(Point {
                    size: 10.0,
                    ..Point::new(p, SELECTED)
                });
            }
        }
        None => {}
    }
}

/// Labels placed so far; a label that would overlap one is left out (a crowded hand or spine
/// shows a few names, zooming in shows the rest).
struct Placed(Vec<Rect>);

impl Placed {
    fn text(
        &mut self,
        painter: &egui::Painter,
        at: Pos2,
        anchor: Align2,
        text: &str,
        font: FontId,
        colour: Color32,
    ) {
        let galley = painter.layout_no_wrap(text.to_owned(), font, colour);
        let r = anchor.anchor_size(at, galley.size());
        if self.0.iter().any(|p| p.intersects(r)) || !painter.clip_rect().contains_rect(r) {
            return;
        }
        self.0.push(r);
        painter.galley(r.min, galley, colour);
    }
}

fn labels(painter: &egui::Painter, app: &App, rect: Rect) {
    let Some(s) = &app.scene else { return };
    let vp = view_proj(app, rect.size());
    let font = FontId::proportional(11.0);
    let o = app.view.overlays;
    let mut placed = Placed(Vec::new());
    if app.view.labels && (o.skeleton || o.joints) {
        for (k, j) in s.character.avatar.joints.iter().enumerate() {
            let (Some(h), Some(&p)) = (j.hanim, s.posed.pose.positions.get(k)) else {
                continue;
            };
            if let Some(at) = to_screen(vp, p, rect) {
                placed.text(
                    painter,
                    at + vec2(5.0, -5.0),
                    Align2::LEFT_BOTTOM,
                    h,
                    font.clone(),
                    Color32::from_rgb(250, 210, 90),
                );
            }
        }
    }
    if app.view.labels && o.feature_points {
        for (l, p) in s.character.feature_point_positions(&s.posed) {
            if let Some(at) = to_screen(vp, p, rect) {
                placed.text(
                    painter,
                    at + vec2(4.0, 0.0),
                    Align2::LEFT_CENTER,
                    &l,
                    FontId::proportional(10.0),
                    Color32::from_rgb(255, 130, 160),
                );
            }
        }
    }
    if let Some(sel) = &app.selection {
        let p = match sel {
            Pick::Joint(k) => s.posed.pose.positions.get(*k).copied(),
            Pick::FeaturePoint(l) => s
                .character
                .feature_point_positions(&s.posed)
                .into_iter()
                .find(|(x, _)| x == l)
                .map(|(_, p)| p),
        };
        if let Some(at) = p.and_then(|p| to_screen(vp, p, rect)) {
            painter.circle_stroke(at, 9.0, Stroke::new(2.0, Color32::from_rgb(30, 255, 80)));
            let (_, _, title) = app.selection_params(sel);
            painter.text(
                at + vec2(12.0, -12.0),
                Align2::LEFT_BOTTOM,
                title,
                FontId::proportional(13.0),
                Color32::WHITE,
            );
        }
    }
}

fn stats_overlay(painter: &egui::Painter, app: &App, rect: Rect) {
    let i = app.stats.interval();
    let w = app.stats.work();
    let mut text = format!(
        "frame interval {:5.2} ms mean, {:5.2} p95, {:5.2} max ({} frames)\nUI work       {:5.2} ms mean, {:5.2} p95, {:5.2} max",
        i.mean, i.p95, i.max, i.count, w.mean, w.p95, w.max
    );
    if let Some(p) = app.stats.last_pick {
        text.push_str(&format!("\nlast pick {:.3} ms", p.as_secs_f64() * 1e3));
    }
    if let Some(feed) = &app.live {
        // Issue #15: from a frame's arrival to the drawn frame that shows it.
        let l = feed.latency();
        text.push_str(&format!(
            "\nlive latency  {:5.1} ms mean, {:5.1} p99, {:5.1} max ({} frames; buffer {}, {} after their time)",
            l.mean,
            feed.latency_p99(),
            l.max,
            l.count,
            feed.delay_text(),
            feed.late_for_buffer()
        ));
    }
    if let Some(r) = app.viewport.rect {
        let ppp = app.viewport.pixels_per_point;
        text.push_str(&format!(
            "\n3D view {}×{} px",
            (r.width() * ppp).round(),
            (r.height() * ppp).round()
        ));
    }
    let galley = painter.layout_no_wrap(text, FontId::monospace(12.0), Color32::WHITE);
    let at = rect.left_top() + vec2(8.0, 8.0);
    painter.rect_filled(
        Rect::from_min_size(at, galley.size() + vec2(12.0, 8.0)),
        4.0,
        Color32::from_black_alpha(170),
    );
    painter.galley(at + vec2(6.0, 4.0), galley, Color32::WHITE);
}

fn messages(ui: &mut egui::Ui, app: &mut App, rect: Rect) {
    let area = Rect::from_min_max(
        pos2(rect.left() + 8.0, rect.bottom() - 120.0),
        pos2(rect.right() - 8.0, rect.bottom() - 8.0),
    );
    let mut child = ui.new_child(
        egui::UiBuilder::new()
            .max_rect(area)
            .layout(egui::Layout::bottom_up(egui::Align::LEFT)),
    );
    if let Some(e) = app.error.clone() {
        egui::Frame::new()
            .fill(Color32::from_rgb(120, 30, 30))
            .inner_margin(8.0)
            .corner_radius(4.0)
            .show(&mut child, |ui| {
                ui.horizontal(|ui| {
                    ui.label(
                        egui::RichText::new(format!("Could not open: {e}")).color(Color32::WHITE),
                    );
                    if ui.button("Dismiss").clicked() {
                        app.error = None;
                    }
                });
            });
    }
    if let Some(n) = app.notice.clone() {
        egui::Frame::new()
            .fill(Color32::from_rgb(30, 70, 40))
            .inner_margin(6.0)
            .corner_radius(4.0)
            .show(&mut child, |ui| {
                ui.horizontal(|ui| {
                    ui.label(egui::RichText::new(n).color(Color32::WHITE));
                    if ui.small_button("x").clicked() {
                        app.notice = None;
                    }
                });
            });
    }
}

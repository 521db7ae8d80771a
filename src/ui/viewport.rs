//! The 3D view's egui side: the rendered image (the window renders it into a texture), camera
//! input (drag to orbit, right/middle or Shift-drag to pan, wheel to zoom), picking on click,
//! labels of joints and feature points, the selection, the frame-time overlay and messages.
//! [`ViewportPanel`] owns what is the view's own (the camera, the preset it was framed with, what
//! it shows, the frame-time statistics); the viewer lends it the rest ([`Viewport`]).

use egui::{Align2, Color32, FontId, Pos2, Rect, Sense, Stroke, pos2, vec2};
use glam::{Mat4, Vec2, Vec3};

use super::live::LiveFeed;
use super::orbit::Orbit;
use super::picking::{self, Pick, Picker, Sphere, pixel_ray};
use super::session::{Messages, Scene, ViewOptions, ViewportLink};
use super::stats::FrameStats;
use crate::render::{LineSegment, Point};
use crate::stage::{self, CameraPreset, Overlays};

/// Background of the view when no image is there (tests, before the first render): the
/// renderer's default background in sRGB.
const EMPTY: Color32 = Color32::from_rgb(64, 66, 70);
const SELECTED: [f32; 4] = [0.1, 1.0, 0.3, 1.0];
const FAP_VECTOR: [f32; 4] = [1.0, 0.9, 0.1, 1.0];

/// The 3D view's own state (issue #16).
#[derive(Debug, Default)]
pub struct ViewportPanel {
    /// The camera.
    pub orbit: Orbit,
    /// The preset last chosen (re-applied on reset).
    pub preset: CameraPreset,
    /// Overlays and camera behaviour.
    pub view: ViewOptions,
    /// [`ViewOptions::antialiasing`] was chosen (in the toolbar, on the command line or in the
    /// remembered settings) rather than left to the adapter's default.
    pub antialiasing_chosen: bool,
    /// The texture the window renders the view into, and the view's layout.
    pub link: ViewportLink,
    /// Frame-time statistics (F3).
    pub stats: FrameStats,
    /// Show the frame-time overlay.
    pub show_stats: bool,
    /// The document (its address) the camera was framed for.
    framed_for: Option<usize>,
}

/// What the 3D view shows and does not own.
pub struct Viewport<'a> {
    /// The posed character.
    pub scene: Option<&'a Scene>,
    /// What is selected and its title.
    pub selection: Option<(&'a Pick, String)>,
    /// A live take being shown (its latency in the overlay).
    pub live: Option<&'a LiveFeed>,
    /// The error and the notice shown over the view (dismissed here).
    pub messages: &'a mut Messages,
}

impl ViewportPanel {
    /// A view to be framed by `preset` at its first layout.
    pub fn showing(preset: CameraPreset) -> Self {
        ViewportPanel {
            preset,
            ..ViewportPanel::default()
        }
    }

    /// Applies a camera preset for a view of `aspect` (no scene: the default camera).
    pub fn apply_preset(&mut self, preset: CameraPreset, scene: Option<&Scene>, aspect: f32) {
        self.preset = preset;
        let Some(s) = scene else {
            self.orbit = Orbit::default();
            return;
        };
        let camera = stage::camera(preset, &s.character, &s.posed, s.bounds, aspect);
        self.orbit = Orbit::from_camera(&camera);
    }

    /// Frames the figure for a view of `aspect` once per document (its address, `doc`): the
    /// first layout, a new file.
    pub fn frame_once(&mut self, doc: usize, scene: Option<&Scene>, aspect: f32) {
        if self.framed_for != Some(doc) {
            self.framed_for = Some(doc);
            self.apply_preset(self.preset, scene, aspect);
        }
    }

    /// Frames again at the next layout (a new document, a preset from the settings).
    pub fn reframe(&mut self) {
        self.framed_for = None;
    }

    /// Width / height of the view as last laid out.
    pub fn aspect(&self) -> f32 {
        self.link
            .rect
            .map(|r| r.width() / r.height().max(1.0))
            .filter(|a| a.is_finite() && *a > 0.0)
            .unwrap_or(16.0 / 9.0)
    }

    /// Lays out the view in `rect` and handles its input ([`input`]): returns what a click
    /// picked in `scene` (`Some(None)`: nothing under it).
    pub fn input(
        &mut self,
        ui: &mut egui::Ui,
        rect: Rect,
        scene: Option<&Scene>,
    ) -> Option<Option<Pick>> {
        input(
            ui,
            rect,
            ViewportInput {
                link: &mut self.link,
                orbit: &mut self.orbit,
                scene,
                overlays: self.view.overlays,
                stats: &mut self.stats,
            },
        )
    }

    /// Draws the view in `rect` ([`paint`]).
    pub fn paint(&self, ui: &mut egui::Ui, rect: Rect, cx: Viewport<'_>) {
        paint(
            ui,
            rect,
            ViewportPaint {
                link: &self.link,
                scene: cx.scene,
                orbit: &self.orbit,
                view: &self.view,
                selection: cx.selection,
                show_stats: self.show_stats,
                stats: &self.stats,
                live: cx.live,
                error: &mut cx.messages.error,
                notice: &mut cx.messages.notice,
            },
        );
    }

    /// What is under `at` (points from the view's corner) in a view of `size` points
    /// ([`pick_at`]).
    #[cfg(feature = "testing")]
    pub fn pick_at(&self, scene: Option<&Scene>, at: egui::Vec2, size: egui::Vec2) -> Option<Pick> {
        pick_at(scene, &self.orbit, self.view.overlays, at, size)
    }
}

/// What the pointer acts on in the 3D view.
struct ViewportInput<'a> {
    /// Where the view was laid out (set here).
    pub link: &'a mut ViewportLink,
    /// The camera the pointer moves.
    pub orbit: &'a mut Orbit,
    /// What a click picks in.
    pub scene: Option<&'a Scene>,
    /// Feature points are pickable while shown.
    pub overlays: Overlays,
    /// Where the time of the last pick goes.
    pub stats: &'a mut FrameStats,
}

/// What the 3D view draws over its image.
struct ViewportPaint<'a> {
    /// The image and the view's layout.
    pub link: &'a ViewportLink,
    /// The posed character (labels).
    pub scene: Option<&'a Scene>,
    /// The camera.
    pub orbit: &'a Orbit,
    /// Which labels are shown.
    pub view: &'a ViewOptions,
    /// What is selected and its title.
    pub selection: Option<(&'a Pick, String)>,
    /// Show the frame-time overlay.
    pub show_stats: bool,
    /// Frame-time statistics.
    pub stats: &'a FrameStats,
    /// A live take being shown (its latency in the overlay).
    pub live: Option<&'a LiveFeed>,
    /// The last load error (dismissed here).
    pub error: &'a mut Option<String>,
    /// Where the last screenshot went, or why it failed (dismissed here).
    pub notice: &'a mut Option<String>,
}

/// Lays out the view in `rect` and handles its input: drags and the wheel move the camera, a
/// click picks. Returns what a click picked (`Some(None)`: nothing under it).
fn input(ui: &mut egui::Ui, rect: Rect, cx: ViewportInput<'_>) -> Option<Option<Pick>> {
    let response = ui.allocate_rect(rect, Sense::click_and_drag());
    cx.link.rect = Some(rect);
    cx.link.pixels_per_point = ui.ctx().pixels_per_point();
    camera_input(ui, cx.orbit, &response, rect);
    if response.clicked()
        && let Some(p) = response.interact_pointer_pos()
    {
        let start = web_time::Instant::now();
        let pick = pick_at(cx.scene, cx.orbit, cx.overlays, p - rect.min, rect.size());
        cx.stats.last_pick = Some(start.elapsed());
        return Some(pick);
    }
    None
}

/// Draws the view in `rect`: its image, labels, the frame-time overlay and messages.
fn paint(ui: &mut egui::Ui, rect: Rect, cx: ViewportPaint<'_>) {
    let painter = ui.painter_at(rect);
    match cx.link.texture {
        Some(tex) => {
            let uv = Rect::from_min_max(pos2(0.0, 0.0), pos2(1.0, 1.0));
            painter.image(tex, rect, uv, Color32::WHITE);
        }
        None if cx.link.drawn_behind => {}
        None => {
            painter.rect_filled(rect, 0.0, EMPTY);
        }
    }
    labels(&painter, &cx, rect);
    if cx.show_stats {
        stats_overlay(&painter, &cx, rect);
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
    messages(ui, cx.error, cx.notice, rect);
}

fn camera_input(ui: &egui::Ui, orbit: &mut Orbit, r: &egui::Response, rect: Rect) {
    let shift = ui.input(|i| i.modifiers.shift);
    let d = r.drag_delta();
    if r.dragged_by(egui::PointerButton::Primary) && !shift {
        orbit.rotate(d.x, d.y);
    } else if r.dragged_by(egui::PointerButton::Secondary)
        || r.dragged_by(egui::PointerButton::Middle)
        || (r.dragged_by(egui::PointerButton::Primary) && shift)
    {
        orbit.pan(d.x, d.y, rect.height());
    }
    if r.hovered() {
        let (scroll, zoom) = ui.input(|i| (i.smooth_scroll_delta.y, i.zoom_delta()));
        let factor = (scroll / 300.0).exp() * zoom;
        if factor != 1.0 {
            orbit.zoom(factor);
        }
    }
}

/// The view-projection matrix of the current camera for a view of `size`.
fn view_proj(orbit: &Orbit, size: egui::Vec2) -> Mat4 {
    orbit.camera().view_proj(size.x / size.y.max(1.0))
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
pub fn pick_spheres(scene: Option<&Scene>, overlays: Overlays) -> Vec<Sphere> {
    let Some(s) = scene else {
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
    if overlays.feature_points {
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
pub fn pick_at(
    scene: Option<&Scene>,
    orbit: &Orbit,
    overlays: Overlays,
    at: egui::Vec2,
    size: egui::Vec2,
) -> Option<Pick> {
    let picker = Picker::new(pick_spheres(scene, overlays));
    let (o, d) = pixel_ray(
        Vec2::new(at.x, at.y),
        Vec2::new(size.x, size.y),
        view_proj(orbit, size),
    );
    if let Some((s, _)) = picker.pick(o, d) {
        return Some(s.pick.clone());
    }
    surface_joint(scene, o, d).map(Pick::Joint)
}

/// The joint that moves the surface where the ray `o + t·d` first meets the posed avatar.
fn surface_joint(scene: Option<&Scene>, o: Vec3, d: Vec3) -> Option<usize> {
    let s = scene?;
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
pub fn overlay_extras(
    scene: Option<&Scene>,
    fap_vectors: bool,
    selection: Option<&Pick>,
    lines: &mut Vec<LineSegment>,
    points: &mut Vec<Point>,
) {
    let Some(s) = scene else { return };
    let c = &s.character;
    if fap_vectors {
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
    match selection {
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

fn labels(painter: &egui::Painter, cx: &ViewportPaint<'_>, rect: Rect) {
    let Some(s) = cx.scene else { return };
    let vp = view_proj(cx.orbit, rect.size());
    let font = FontId::proportional(11.0);
    let o = cx.view.overlays;
    let mut placed = Placed(Vec::new());
    if cx.view.labels && (o.skeleton || o.joints) {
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
    if cx.view.labels && o.feature_points {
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
    if let Some((sel, title)) = &cx.selection {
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

fn stats_overlay(painter: &egui::Painter, cx: &ViewportPaint<'_>, rect: Rect) {
    let i = cx.stats.interval();
    let w = cx.stats.work();
    let mut text = format!(
        "frame interval {:5.2} ms mean, {:5.2} p95, {:5.2} max ({} frames)\nUI work       {:5.2} ms mean, {:5.2} p95, {:5.2} max",
        i.mean, i.p95, i.max, i.count, w.mean, w.p95, w.max
    );
    if let Some(p) = cx.stats.last_pick {
        text.push_str(&format!("\nlast pick {:.3} ms", p.as_secs_f64() * 1e3));
    }
    if let Some(feed) = cx.live {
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
    if let Some(r) = cx.link.rect {
        let ppp = cx.link.pixels_per_point;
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

fn messages(
    ui: &mut egui::Ui,
    error: &mut Option<String>,
    notice: &mut Option<String>,
    rect: Rect,
) {
    let area = Rect::from_min_max(
        pos2(rect.left() + 8.0, rect.bottom() - 120.0),
        pos2(rect.right() - 8.0, rect.bottom() - 8.0),
    );
    let mut child = ui.new_child(
        egui::UiBuilder::new()
            .max_rect(area)
            .layout(egui::Layout::bottom_up(egui::Align::LEFT)),
    );
    if let Some(e) = error.clone() {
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
                        *error = None;
                    }
                });
            });
    }
    if let Some(n) = notice.clone() {
        egui::Frame::new()
            .fill(Color32::from_rgb(30, 70, 40))
            .inner_margin(6.0)
            .corner_radius(4.0)
            .show(&mut child, |ui| {
                ui.horizontal(|ui| {
                    ui.label(egui::RichText::new(n).color(Color32::WHITE));
                    if ui.small_button("x").clicked() {
                        *notice = None;
                    }
                });
            });
    }
}

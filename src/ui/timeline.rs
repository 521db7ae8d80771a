//! The timeline across the full width: a ruler in frames and seconds, the play range, the
//! playhead (drag anywhere on the ruler or the lanes to scrub; scrubbing pauses), and one lane
//! per track with enable, solo and offset, its extent, markers where the mask changes and, for
//! `.fba` streams, the I-planes; the audio lane (a paired `.wav`) adds mute and draws the
//! waveform.

use egui::{Align2, Color32, FontId, Rect, Sense, Stroke, StrokeKind, pos2, vec2};

use super::audio::AudioPlayer;
use super::lanes::{LaneKind, Lanes};
use super::loading::Document;
use super::transport::Transport;

/// Width of the lane headers on the left.
pub const HEADER_WIDTH: f32 = 230.0;
/// Height of the ruler.
const RULER_HEIGHT: f32 = 24.0;
/// Height of one lane.
const LANE_HEIGHT: f32 = 24.0;

const PLAYHEAD: Color32 = Color32::from_rgb(230, 70, 60);
const RANGE_EDGE: Color32 = Color32::from_rgb(90, 170, 250);
const FACE: Color32 = Color32::from_rgb(70, 150, 140);
const BODY: Color32 = Color32::from_rgb(150, 110, 190);
const MASK_MARK: Color32 = Color32::from_rgb(230, 230, 230);
const I_PLANE: Color32 = Color32::from_rgb(250, 200, 60);
const AUDIO: Color32 = Color32::from_rgb(120, 180, 240);
const AUDIO_PROBLEM: Color32 = Color32::from_rgb(240, 170, 60);

/// Where the timeline's time area was last laid out: frame `0` at `left`, the last frame's end
/// at `right`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TimelineGeometry {
    /// The time area (ruler and lanes), in points.
    pub area: Rect,
    /// Frames shown (the whole grid).
    pub frames: u64,
}

impl TimelineGeometry {
    /// The x of frame position `f` (frames, fractional).
    pub fn x_of(&self, f: f64) -> f32 {
        self.area.left() + (f / self.frames.max(1) as f64) as f32 * self.area.width()
    }

    /// The frame position (fractional) at `x`, clamped to the grid.
    pub fn frame_at(&self, x: f32) -> f64 {
        let u = ((x - self.area.left()) / self.area.width().max(1.0)).clamp(0.0, 1.0);
        (f64::from(u) * self.frames.max(1) as f64).min(self.frames.saturating_sub(1) as f64)
    }
}

/// What a drag on the time area moves.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DragTarget {
    /// The playhead (scrubbing).
    Playhead,
    /// The first frame of the play range.
    RangeIn,
    /// The last frame of the play range.
    RangeOut,
}

/// The timeline's own state: where it was laid out and what a drag on it moves.
#[derive(Debug, Clone, Copy, Default)]
pub struct TimelinePanel {
    /// Where the time area was last laid out (tests drag on it).
    pub geometry: Option<TimelineGeometry>,
    /// What a drag on the time area moves, while one is going on.
    pub drag: Option<DragTarget>,
}

/// What the timeline shows and changes.
pub struct Timeline<'a> {
    /// The animation shown.
    pub doc: &'a Document,
    /// Playhead, play range and playback.
    pub transport: &'a mut Transport,
    /// Per-track enable/solo/offset.
    pub lanes: &'a mut Lanes,
    /// The paired `.wav` (mute, and why there is no sound).
    pub audio: &'a mut AudioPlayer,
}

impl TimelinePanel {
    /// Draws the lanes and the ruler of `cx`, and handles scrubbing; returns whether a lane
    /// changed (the frame is then posed again).
    pub fn show(&mut self, ui: &mut egui::Ui, mut cx: Timeline<'_>) -> bool {
        self.lay_out(ui, &mut cx)
    }

    fn lay_out(&mut self, ui: &mut egui::Ui, cx: &mut Timeline<'_>) -> bool {
        let lanes: Vec<LaneKind> = LaneKind::ALL
            .into_iter()
            .filter(|k| match k {
                LaneKind::Face => cx.doc.animation.face.is_some(),
                LaneKind::Body => cx.doc.animation.body.is_some(),
                LaneKind::Audio => cx.doc.audio.is_some(),
            })
            .collect();
        let rows = lanes.len();
        let width = ui.available_width();
        let height = RULER_HEIGHT + rows as f32 * LANE_HEIGHT + 4.0;
        let (outer, _) = ui.allocate_exact_size(vec2(width, height), Sense::hover());
        let area = Rect::from_min_max(
            pos2(outer.left() + HEADER_WIDTH, outer.top()),
            pos2(outer.right() - 8.0, outer.bottom()),
        );
        let geo = TimelineGeometry {
            area,
            frames: cx.transport.frame_count(),
        };
        self.geometry = Some(geo);

        // Lane headers: real widgets in the left column.
        let mut changed = false;
        for (row, kind) in lanes.iter().enumerate() {
            let top = outer.top() + RULER_HEIGHT + row as f32 * LANE_HEIGHT;
            let rect = Rect::from_min_size(
                pos2(outer.left(), top),
                vec2(HEADER_WIDTH - 6.0, LANE_HEIGHT),
            );
            let mut header = ui.new_child(
                egui::UiBuilder::new()
                    .max_rect(rect)
                    .layout(egui::Layout::left_to_right(egui::Align::Center)),
            );
            changed |= lane_header(&mut header, cx, *kind);
        }

        let response = ui
            .interact(
                area,
                ui.scope_id().with("timeline-area"),
                Sense::click_and_drag(),
            )
            .on_hover_cursor(egui::CursorIcon::ResizeHorizontal);
        response.widget_info(|| egui::WidgetInfo::labeled(egui::Role::Slider, true, "Timeline"));
        handle_drag(ui, &mut self.drag, cx.transport, &response, geo);

        let painter = ui.painter_at(outer);
        paint_ruler(&painter, ui, cx, geo);
        for (row, kind) in lanes.iter().enumerate() {
            let top = area.top() + RULER_HEIGHT + row as f32 * LANE_HEIGHT;
            let strip = Rect::from_min_max(
                pos2(area.left(), top + 2.0),
                pos2(area.right(), top + LANE_HEIGHT - 2.0),
            );
            if *kind == LaneKind::Audio {
                paint_waveform(&painter, ui, cx, strip, geo);
            } else {
                paint_lane(&painter, cx, *kind, strip, geo);
            }
        }
        paint_play_range(&painter, cx, geo);
        paint_playhead(&painter, cx, geo);
        changed
    }
}

/// The play range: everything outside it dimmed, its edges marked on the ruler.
fn paint_play_range(painter: &egui::Painter, cx: &Timeline<'_>, geo: TimelineGeometry) {
    let area = geo.area;
    let (lo, hi) = cx.transport.range();
    let dim = Color32::from_black_alpha(110);
    let (x_in, x_out) = (geo.x_of(lo as f64), geo.x_of(hi as f64 + 1.0));
    if x_in > area.left() {
        painter.rect_filled(
            Rect::from_min_max(area.left_top(), pos2(x_in, area.bottom())),
            0.0,
            dim,
        );
    }
    if x_out < area.right() {
        painter.rect_filled(
            Rect::from_min_max(pos2(x_out, area.top()), area.right_bottom()),
            0.0,
            dim,
        );
    }
    for x in [x_in, x_out] {
        painter.line_segment(
            [pos2(x, area.top()), pos2(x, area.top() + RULER_HEIGHT)],
            Stroke::new(2.0, RANGE_EDGE),
        );
    }
}

/// The playhead: a line across the lanes with a marker on the ruler.
fn paint_playhead(painter: &egui::Painter, cx: &Timeline<'_>, geo: TimelineGeometry) {
    let area = geo.area;
    let x = geo.x_of(cx.transport.position());
    painter.line_segment(
        [pos2(x, area.top()), pos2(x, area.bottom())],
        Stroke::new(2.0, PLAYHEAD),
    );
    let head = [
        pos2(x - 6.0, area.top()),
        pos2(x + 6.0, area.top()),
        pos2(x, area.top() + 8.0),
    ];
    painter.add(egui::Shape::convex_polygon(
        head.to_vec(),
        PLAYHEAD,
        Stroke::NONE,
    ));
}

/// A lane's header; returns whether the lane changed.
fn lane_header(ui: &mut egui::Ui, cx: &mut Timeline<'_>, kind: LaneKind) -> bool {
    let audio_state = (kind == LaneKind::Audio).then(|| audio_state(cx));
    let lane = cx.lanes.get_mut(kind);
    let before = *lane;
    ui.checkbox(&mut lane.enabled, "")
        .on_hover_text("Enable this track");
    let title = ui.label(kind.title());
    if let Some(state) = &audio_state {
        title.on_hover_text(state);
    }
    ui.toggle_value(&mut lane.solo, "S")
        .on_hover_text("Solo: play only the soloed tracks");
    if let Some(state) = &audio_state {
        ui.toggle_value(&mut cx.audio.muted, "M")
            .on_hover_text(format!(
                "Mute the audio (the playhead then follows the wall clock)\n{state}"
            ));
    }
    ui.add(
        egui::DragValue::new(&mut lane.offset)
            .range(-100_000..=100_000)
            .suffix(" f"),
    )
    .on_hover_text(if kind == LaneKind::Audio {
        "Offset of the sound in frames (positive: heard later)"
    } else {
        "Offset in frames (positive: later)"
    });
    *lane != before
}

/// The `.wav`'s name and what the audio does now, for the audio lane's tooltips.
fn audio_state(cx: &Timeline<'_>) -> String {
    let name = cx
        .doc
        .audio
        .as_ref()
        .and_then(|a| a.file_name())
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let state = match cx
        .audio
        .silence(cx.transport, cx.doc.pcm.as_ref(), cx.lanes)
    {
        None => "Playing: the audio clock drives the playhead".into(),
        Some(s) => s.describe(),
    };
    format!("{name}\n{state}")
}

fn handle_drag(
    ui: &egui::Ui,
    drag: &mut Option<DragTarget>,
    transport: &mut Transport,
    r: &egui::Response,
    geo: TimelineGeometry,
) {
    let Some(pos) = r.interact_pointer_pos() else {
        if !r.dragged() {
            *drag = None;
        }
        return;
    };
    // The target is chosen where the press began (egui recognises a drag only a few pixels
    // later, when the pointer may have left a range edge).
    let pressed = r.is_pointer_button_down_on() || r.drag_started() || r.clicked();
    if pressed && drag.is_none() {
        // On the ruler, near a range edge: move that edge; anywhere else: scrub.
        let (lo, hi) = transport.range();
        let on_ruler = pos.y < geo.area.top() + RULER_HEIGHT;
        let near = |f: f64| (geo.x_of(f) - pos.x).abs() <= 5.0;
        let target = if on_ruler && near(lo as f64) && lo != 0 {
            DragTarget::RangeIn
        } else if on_ruler && near(hi as f64 + 1.0) && hi + 1 != geo.frames {
            DragTarget::RangeOut
        } else {
            DragTarget::Playhead
        };
        *drag = Some(target);
    }
    let f = geo.frame_at(pos.x);
    match *drag {
        Some(DragTarget::Playhead) => {
            transport.playing = false;
            transport.seek(f);
        }
        Some(DragTarget::RangeIn) => transport.set_range_in(f.round() as u64),
        Some(DragTarget::RangeOut) => transport.set_range_out((f.round() as u64).saturating_sub(1)),
        None => {}
    }
    if r.drag_stopped() || (!r.dragged() && !r.is_pointer_button_down_on()) {
        *drag = None;
    }
    ui.ctx().request_repaint();
}

/// Tick spacing: the smallest of 1, 2, 5, 10, 25, 50, 100, … frames that leaves `min_px`.
fn tick_step(px_per_frame: f32, min_px: f32) -> u64 {
    let mut base = 1u64;
    loop {
        for m in [1, 2, 5] {
            let s = base * m;
            if s as f32 * px_per_frame >= min_px {
                return s;
            }
        }
        base *= 10;
        if base > 1_000_000_000 {
            return base;
        }
    }
}

fn paint_ruler(painter: &egui::Painter, ui: &egui::Ui, cx: &Timeline<'_>, geo: TimelineGeometry) {
    let area = geo.area;
    let ruler = Rect::from_min_size(area.left_top(), vec2(area.width(), RULER_HEIGHT));
    painter.rect_filled(ruler, 2.0, ui.visuals().extreme_bg_color);
    let fps = cx.transport.fps();
    let ppf = area.width() / geo.frames.max(1) as f32;
    let major = tick_step(ppf, 80.0);
    let minor = tick_step(ppf, 8.0).min(major);
    let text = ui.visuals().text_color();
    let weak = ui.visuals().weak_text_color();
    let mut f = 0;
    while f <= geo.frames {
        let x = geo.x_of(f as f64);
        let is_major = f % major == 0;
        let h = if is_major { 10.0 } else { 4.0 };
        painter.line_segment(
            [pos2(x, ruler.bottom() - h), pos2(x, ruler.bottom())],
            Stroke::new(1.0, if is_major { text } else { weak }),
        );
        if is_major && x + 40.0 < area.right() + 20.0 {
            painter.text(
                pos2(x + 3.0, ruler.top() + 1.0),
                Align2::LEFT_TOP,
                format!("{f}  {:.2}s", f as f64 / fps),
                FontId::monospace(10.0),
                text,
            );
        }
        f += minor;
    }
    let x = geo.x_of(cx.transport.position());
    let label = format!("{}", cx.transport.frame());
    let galley = painter.layout_no_wrap(label, FontId::monospace(11.0), Color32::WHITE);
    let r = Rect::from_min_size(
        pos2(x + 7.0, ruler.top() + 10.0),
        galley.size() + vec2(6.0, 0.0),
    );
    let r = r.translate(vec2((area.right() - r.right()).min(0.0), 0.0));
    painter.rect_filled(r, 2.0, PLAYHEAD);
    painter.galley(r.min + vec2(3.0, 0.0), galley, Color32::WHITE);
}

fn paint_lane(
    painter: &egui::Painter,
    cx: &Timeline<'_>,
    kind: LaneKind,
    strip: Rect,
    geo: TimelineGeometry,
) {
    let anim = &cx.doc.animation;
    let (track, markers, colour) = match kind {
        LaneKind::Face => (anim.face.as_ref(), &cx.doc.face_markers, FACE),
        LaneKind::Body => (anim.body.as_ref(), &cx.doc.body_markers, BODY),
        LaneKind::Audio => return,
    };
    let Some(track) = track else { return };
    let audible = cx.lanes.audible(kind);
    let offset = cx.lanes.get(kind).offset as f64;
    let fps = anim.fps();
    let (start, end) = match track.number_range() {
        Some((a, b)) => {
            let scale = fps / track.fps();
            (
                f64::from(a) * scale + offset,
                f64::from(b + 1) * scale + offset,
            )
        }
        None => (offset, offset),
    };
    let colour = if audible {
        colour
    } else {
        colour.gamma_multiply(0.3)
    };
    let x0 = geo.x_of(start).max(strip.left());
    let x1 = geo.x_of(end).min(strip.right());
    painter.rect_stroke(
        strip,
        2.0,
        Stroke::new(1.0, Color32::from_gray(60)),
        StrokeKind::Inside,
    );
    if x1 > x0 {
        painter.rect_filled(
            Rect::from_min_max(pos2(x0, strip.top()), pos2(x1, strip.bottom())),
            2.0,
            colour.gamma_multiply(0.55),
        );
    }
    // One mark per pixel column at most.
    let mut marks = Columns::new(MASK_MARK.gamma_multiply(if audible { 0.8 } else { 0.3 }));
    let mut last_px = i64::MIN;
    for &m in markers {
        let x = geo.x_of(m as f64 + offset);
        if x < strip.left() || x > strip.right() || x.floor() as i64 == last_px {
            continue;
        }
        last_px = x.floor() as i64;
        marks.push(x, strip.top() + 3.0, strip.bottom() - 3.0);
    }
    marks.paint(painter);
    let mut last_px = i64::MIN;
    for &p in &cx.doc.i_planes {
        let x = geo.x_of(p as f64 + offset);
        if x < strip.left() || x > strip.right() || x.round() as i64 == last_px {
            continue;
        }
        last_px = x.round() as i64;
        let c = pos2(x, strip.bottom() - 4.0);
        let d = [
            c + vec2(0.0, -4.0),
            c + vec2(4.0, 0.0),
            c + vec2(0.0, 4.0),
            c + vec2(-4.0, 0.0),
        ];
        painter.add(egui::Shape::convex_polygon(
            d.to_vec(),
            I_PLANE,
            Stroke::NONE,
        ));
    }
}

/// The `.wav`'s min/max envelope, placed by time on the frame grid (shifted by the lane's
/// offset), and why there is no sound when the file or the device failed.
fn paint_waveform(
    painter: &egui::Painter,
    ui: &egui::Ui,
    cx: &Timeline<'_>,
    strip: Rect,
    geo: TimelineGeometry,
) {
    painter.rect_stroke(
        strip,
        2.0,
        Stroke::new(1.0, Color32::from_gray(60)),
        StrokeKind::Inside,
    );
    if let Some(Ok(w)) = &cx.doc.waveform {
        paint_envelope(painter, cx, w, strip, geo);
    }
    let problem = match (&cx.doc.waveform, cx.audio.problem()) {
        (Some(Err(e)), _) => Some(e.to_string()),
        (_, Some(why)) => Some(format!("audio: {why}")),
        _ => None,
    };
    if let Some(text) = problem {
        let galley = painter.layout_no_wrap(text, FontId::proportional(11.0), AUDIO_PROBLEM);
        let at = strip.left_center() + vec2(4.0, -galley.size().y * 0.5);
        let back = Rect::from_min_size(at, galley.size()).expand(2.0);
        painter.rect_filled(back, 2.0, ui.visuals().extreme_bg_color);
        painter.galley(at, galley, AUDIO_PROBLEM);
    }
}

/// The min/max envelope of `w`, dimmed when the sound is not heard.
fn paint_envelope(
    painter: &egui::Painter,
    cx: &Timeline<'_>,
    w: &crate::formats::wav::Waveform,
    strip: Rect,
    geo: TimelineGeometry,
) {
    let heard = cx.lanes.audible(LaneKind::Audio) && !cx.audio.muted;
    let colour = if heard {
        AUDIO
    } else {
        AUDIO.gamma_multiply(0.3)
    };
    let offset = cx.lanes.audio.offset as f64;
    let fps = cx.transport.fps();
    let n = w.peaks.len().max(1) as f64;
    let mid = strip.center().y;
    let half = strip.height() * 0.5;
    let mut columns = Columns::new(colour);
    let mut last_px = i64::MIN;
    for (k, (lo, hi)) in w.peaks.iter().enumerate() {
        let x = geo.x_of(k as f64 / n * w.duration * fps + offset);
        if x > strip.right() {
            break;
        }
        // Silence draws nothing (as an empty lane).
        if x < strip.left() || x.floor() as i64 == last_px || (hi - lo) * half < 0.5 {
            continue;
        }
        last_px = x.floor() as i64;
        columns.push(x, mid - hi * half, mid - lo * half + 1.0);
    }
    columns.paint(painter);
}

/// Vertical bars one point wide (waveform columns, mask marks) gathered into one mesh of two
/// triangles each. As line segments each was six triangles with anti-aliasing feathers
/// (about 12 000 triangles for the demo's lanes, 70 % of the UI's); bars on the point grid
/// need no feathering.
struct Columns {
    mesh: egui::Mesh,
    colour: Color32,
}

impl Columns {
    fn new(colour: Color32) -> Self {
        Columns {
            mesh: egui::Mesh::default(),
            colour,
        }
    }

    /// A bar over the column that holds `x`, from `top` to `bottom` (points).
    fn push(&mut self, x: f32, top: f32, bottom: f32) {
        let (top, bottom) = (top.min(bottom), top.max(bottom));
        // The column of points that holds x.
        let x = x.floor();
        let rect = Rect::from_min_max(pos2(x, top), pos2(x + 1.0, bottom));
        self.mesh.add_colored_rect(rect, self.colour);
    }

    fn paint(self, painter: &egui::Painter) {
        if !self.mesh.is_empty() {
            painter.add(egui::Shape::mesh(self.mesh));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tick_steps_are_round_numbers() {
        assert_eq!(tick_step(10.0, 8.0), 1);
        assert_eq!(tick_step(1.0, 80.0), 100);
        assert_eq!(tick_step(0.3, 80.0), 500);
        assert_eq!(tick_step(0.0, 80.0), 10_000_000_000);
    }

    #[test]
    fn geometry_maps_frames_and_back() {
        let g = TimelineGeometry {
            area: Rect::from_min_size(pos2(100.0, 0.0), vec2(1000.0, 50.0)),
            frames: 100,
        };
        assert_eq!(g.x_of(50.0), 600.0);
        assert_eq!(g.frame_at(600.0), 50.0);
        assert_eq!(g.frame_at(-5.0), 0.0);
        assert_eq!(g.frame_at(5000.0), 99.0);
    }
}

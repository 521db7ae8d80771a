//! The transport row above the timeline: play/pause, direction, steps, loop, speed, mode,
//! play range and the playhead read out in frames and seconds; for a live take the Live
//! toggle and its status line.

use super::live::LiveFeed;
use super::transport::{PlayMode, SPEED_PRESETS, SPEED_RANGE, Transport};

/// Draws the transport row for `t`, and below it the live row while a take (`live`) is shown.
pub fn show(ui: &mut egui::Ui, t: &mut Transport, live: Option<&mut LiveFeed>) {
    ui.horizontal(|ui| {
        steps(ui, t);
        ui.separator();
        speed_and_mode(ui, t);
        ui.separator();
        play_range(ui, t);
        ui.separator();
        readout(ui, t);
    });
    if let Some(feed) = live {
        ui.horizontal(|ui| live_row(ui, feed, t));
    }
}

/// Start, step back, play or pause, step forward, end, reverse and loop.
fn steps(ui: &mut egui::Ui, t: &mut Transport) {
    if ui
        .button("|<<")
        .on_hover_text("To the start of the play range (Home)")
        .clicked()
    {
        t.go_start();
    }
    if ui
        .button("<|")
        .on_hover_text("Back one frame (Left)")
        .clicked()
    {
        t.step(-1);
    }
    let label = if t.playing { "Pause" } else { "Play" };
    if ui
        .add(egui::Button::new(label).min_size(egui::vec2(56.0, 0.0)))
        .on_hover_text("Play or pause (Space; Ctrl+Shift+Space plays backwards)")
        .clicked()
    {
        t.toggle_play();
    }
    if ui
        .button("|>")
        .on_hover_text("Forward one frame (Right)")
        .clicked()
    {
        t.step(1);
    }
    if ui
        .button(">>|")
        .on_hover_text("To the end of the play range (End)")
        .clicked()
    {
        t.go_end();
    }
    ui.toggle_value(&mut t.reverse, "Reverse")
        .on_hover_text("Play backwards");
    ui.toggle_value(&mut t.looping, "Loop")
        .on_hover_text("Loop (L)");
}

/// The speed (presets and a slider) and the play mode.
fn speed_and_mode(ui: &mut egui::Ui, t: &mut Transport) {
    let mut speed = t.speed();
    egui::ComboBox::new("speed", "Speed")
        .width(64.0)
        .selected_text(format!("{speed:.2}×"))
        .show_ui(ui, |ui| {
            for p in SPEED_PRESETS {
                ui.selectable_value(&mut speed, p, format!("{p}×"));
            }
        });
    ui.add(
        egui::Slider::new(&mut speed, SPEED_RANGE.0..=SPEED_RANGE.1)
            .logarithmic(true)
            .show_value(false),
    )
    .on_hover_text("Playback speed");
    t.set_speed(speed);
    egui::ComboBox::new("mode", "Mode")
        .width(96.0)
        .selected_text(match t.mode {
            PlayMode::RealTime => "Real time",
            PlayMode::EveryFrame => "Every frame",
        })
        .show_ui(ui, |ui| {
            ui.selectable_value(&mut t.mode, PlayMode::RealTime, "Real time")
                .on_hover_text("Follow the clock, skipping frames when drawing is slow");
            ui.selectable_value(&mut t.mode, PlayMode::EveryFrame, "Every frame")
                .on_hover_text("Show every frame once, whatever the clock says");
        });
}

/// The play range's in and out frames.
fn play_range(ui: &mut egui::Ui, t: &mut Transport) {
    let last = t.frame_count() - 1;
    let (mut lo, mut hi) = t.range();
    ui.label("In");
    let in_changed = ui
        .add(egui::DragValue::new(&mut lo).range(0..=last))
        .on_hover_text("First frame of the play range (I sets it at the playhead)")
        .changed();
    ui.label("Out");
    let out_changed = ui
        .add(egui::DragValue::new(&mut hi).range(0..=last))
        .on_hover_text("Last frame of the play range (O sets it at the playhead)")
        .changed();
    if in_changed {
        t.set_range_in(lo);
    }
    if out_changed {
        t.set_range_out(hi);
    }
}

/// The playhead in frames and seconds, and the rate.
fn readout(ui: &mut egui::Ui, t: &Transport) {
    let last = t.frame_count() - 1;
    ui.monospace(format!(
        "{:>5} / {}  {:.3} s / {:.3} s  {} fps",
        t.frame(),
        last,
        t.time(),
        t.frame_count() as f64 / t.fps(),
        t.fps()
    ));
}

/// The Live toggle and the take's status line (its bad lines on hover).
fn live_row(ui: &mut egui::Ui, feed: &mut LiveFeed, t: &mut Transport) {
    let text = egui::RichText::new("Live").strong();
    let text = if feed.follow && feed.running() {
        text.color(egui::Color32::from_rgb(230, 70, 60))
    } else {
        text
    };
    let live = ui.selectable_label(feed.follow, text).on_hover_text(
        "Keep the playhead on the take's schedule, a buffer's delay behind the newest frame \
         (moving it turns this off)",
    );
    if live.clicked() {
        feed.follow = !feed.follow;
        if feed.follow {
            t.seek((t.frame_count() - 1) as f64);
        }
    }
    let status = ui.label(feed.line());
    if !feed.bad.is_empty() {
        status.on_hover_text(feed.bad.join("\n"));
    }
}

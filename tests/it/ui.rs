//! The viewer's UI through egui_kittest (egui-wgpu on lavapipe, `RendererOptions::PREDICTABLE`):
//! keys, scrubbing, loading errors, and snapshot images of the timeline and the inspector
//! (`tests/snapshots/*.png`; `UPDATE_SNAPSHOTS=1` rewrites them).

use crate::common;

use std::sync::{Arc, Mutex, OnceLock};
use std::time::Duration;

use egui::{Key, pos2, vec2};
use egui_kittest::Harness;
use egui_kittest::kittest::{NodeT, Queryable};

use fbaview::character::Character;
use fbaview::formats::wav::Pcm;
use fbaview::ui::AudioError;
use fbaview::ui::Param;
use fbaview::ui::{App, Document};
use fbaview::ui::{AudioPlayer, AudioSink};

/// One character for every test in this process (loading the avatar takes a while).
fn character() -> Arc<Character> {
    static C: OnceLock<Arc<Character>> = OnceLock::new();
    C.get_or_init(|| Arc::new(Character::default_avatar(Default::default()).expect("avatar")))
        .clone()
}

/// The viewer on the bundled demo. Its sound goes to [`NoDevice`]: tests never play to the
/// machine's sound card (the audio tests below bring their own clocks).
fn demo_app() -> App {
    let mut app = App::new(Document::demo().expect("demo"), Some(character()));
    app.audio = AudioPlayer::new(Box::new(NoDevice));
    app
}

/// The transport bar and the timeline alone, as wide as the window (the snapshots' view).
fn timeline_window(app: App) -> Harness<'static, App> {
    Harness::builder()
        .with_size(vec2(1280.0, 135.0))
        .build_ui_state(|ui, app: &mut App| app.transport_and_timeline(ui), app)
}

fn window(app: App) -> Harness<'static, App> {
    Harness::builder()
        .with_size(vec2(1280.0, 720.0))
        .build_ui_state(|ui, app: &mut App| app.ui(ui), app)
}

#[test]
fn space_starts_and_stops_playback() {
    let mut h = window(demo_app());
    assert!(!h.state().transport.playing);
    h.key_press(Key::Space);
    h.run_steps(3);
    assert!(h.state().transport.playing);
    let before = h.state().transport.position();
    h.run_steps(5);
    assert!(
        h.state().transport.position() > before,
        "the playhead moves while playing"
    );
    h.key_press(Key::Space);
    h.run_steps(1);
    assert!(!h.state().transport.playing);
    // The button says what Space does.
    h.get_by_label("Play").click();
    h.run_steps(1);
    assert!(h.state().transport.playing);
}

/// The keys still work after a click on a button (a clicked button keeps egui's keyboard
/// focus, which would otherwise swallow every shortcut until the user clicks elsewhere).
#[test]
fn shortcuts_work_after_clicking_a_button() {
    let mut h = window(demo_app());
    h.run_steps(1);
    h.get_by_label("Play").click();
    h.run_steps(1);
    assert!(h.state().transport.playing);
    h.key_press(Key::Space);
    h.run_steps(1);
    assert!(!h.state().transport.playing, "Space pauses after the click");
    h.key_press(Key::F12);
    h.run_steps(1);
    assert!(h.state().requests().screenshot, "F12 after the click");
}

#[test]
fn arrows_home_end_step_frames() {
    let mut h = window(demo_app());
    let last = h.state().transport.frame_count() - 1;
    let mut press = |k: Key| {
        h.key_press(k);
        h.run_steps(1);
        h.state().transport.frame()
    };
    assert_eq!(press(Key::ArrowRight), 1);
    assert_eq!(press(Key::ArrowRight), 2);
    assert_eq!(press(Key::ArrowLeft), 1);
    assert_eq!(press(Key::ArrowUp), 11);
    assert_eq!(press(Key::ArrowDown), 1);
    assert_eq!(press(Key::End), last);
    assert_eq!(press(Key::Home), 0);
    assert_eq!(press(Key::ArrowLeft), 0);
    let looping = h.state().transport.looping;
    h.key_press(Key::L);
    h.run_steps(1);
    assert_eq!(h.state().transport.looping, !looping);
}

#[test]
fn the_inspector_follows_the_playhead() {
    let mut h = window(demo_app());
    h.key_press(Key::ArrowUp);
    h.run_steps(1);
    assert_eq!(*h.state().frame(), {
        let app = h.state();
        app.lanes.compose(&app.doc.animation, 10)
    });
    assert!(h.query_by_label_contains("frame 10").is_some());
}

#[test]
fn dragging_the_playhead_changes_the_frame_and_pauses() {
    let mut h = window(demo_app());
    h.key_press(Key::Space);
    h.run_steps(2);
    assert!(h.state().transport.playing);
    let geo = h.state().timeline.geometry.expect("timeline laid out");
    let y = geo.area.top() + 40.0;
    let start = pos2(geo.x_of(10.5), y);
    let end = pos2(geo.x_of(40.5), y);
    h.hover_at(start);
    h.run_steps(1);
    h.drag_at(start);
    h.run_steps(1);
    assert!(!h.state().transport.playing, "scrubbing pauses");
    for k in 1..=4 {
        let t = k as f32 / 4.0;
        h.hover_at(start + (end - start) * t);
        h.run_steps(1);
    }
    assert_eq!(h.state().transport.frame(), 40);
    // Sub-frame exact.
    assert!((h.state().transport.position() - 40.5).abs() < 0.05);
    h.drop_at(end);
    h.run_steps(2);
    assert!(!h.state().transport.playing, "play resumes only when asked");
    assert_eq!(h.state().transport.frame(), 40);
}

#[test]
fn a_malformed_file_shows_its_error_and_keeps_the_animation() {
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("broken.fap");
    std::fs::write(&bad, "2.1 broken 25 2\n1 1 1\nnot a number\n").unwrap();
    let mut h = window(demo_app());
    h.key_press(Key::ArrowUp);
    h.run_steps(1);
    let frames = h.state().transport.frame_count();
    h.state_mut().open(vec![bad]);
    h.state_mut().wait_for_loads(Duration::from_secs(20));
    h.run_steps(2);
    let app = h.state();
    let e = app.error().expect("an error is shown");
    assert!(e.contains("broken.fap:"), "{e}");
    assert_eq!(app.doc.title, "demo");
    assert_eq!(app.transport.frame_count(), frames);
    assert_eq!(app.transport.frame(), 10, "the playhead stays");
    assert!(h.query_by_label_contains("Could not open").is_some());
    h.get_by_label("Dismiss").click();
    h.run_steps(1);
    assert!(h.state().error().is_none());
}

#[test]
fn a_good_file_replaces_the_demo() {
    let dir = tempfile::tempdir().unwrap();
    let fap = dir.path().join("nod.fap");
    // Two frames: open_jaw 0, then 500.
    let mask = |on: &[usize]| {
        (1..=68)
            .map(|n| if on.contains(&n) { "1" } else { "0" })
            .collect::<Vec<_>>()
            .join(" ")
    };
    std::fs::write(
        &fap,
        format!("2.1 nod 25 2\n{}\n0 0\n{}\n1 500\n", mask(&[3]), mask(&[3])),
    )
    .unwrap();
    let mut h = window(demo_app());
    h.state_mut().open(vec![fap]);
    h.state_mut().wait_for_loads(Duration::from_secs(20));
    h.run_steps(1);
    let app = h.state();
    assert!(app.error().is_none(), "{:?}", app.error());
    assert_eq!(app.doc.title, "nod");
    assert_eq!(app.transport.frame_count(), 2);
}

/// A model opened (or dropped) while the viewer runs becomes the character the document plays
/// on, framed anew; the document and the playhead stay. A model that does not load shows its
/// error and the character on screen stays.
#[test]
fn an_opened_model_replaces_the_character_and_the_animation_stays() {
    let dir = tempfile::tempdir().unwrap();
    let arm = dir.path().join("arm.glb");
    std::fs::write(&arm, crate::avatar::mixamo_a_pose_glb(1.0)).unwrap();
    let mut h = window(demo_app());
    h.key_press(Key::ArrowUp);
    h.run_steps(1);
    let before = h
        .state()
        .scene
        .as_ref()
        .unwrap()
        .character
        .avatar
        .vertex_count();
    h.state_mut().open(vec![arm.clone()]);
    h.run_steps(2);
    let app = h.state();
    assert!(app.error().is_none(), "{:?}", app.error());
    let s = app.scene.as_ref().unwrap();
    assert_eq!(s.character.avatar.source, arm.display().to_string());
    assert_ne!(s.character.avatar.vertex_count(), before);
    assert_eq!(s.model, 1, "the renderer is told to upload the new meshes");
    // The arm model's bounds (1.75 m tall, hips at 1 m) are what the presets frame now.
    assert!((s.bounds.1.y - 1.75).abs() < 0.2, "{:?}", s.bounds);
    assert_eq!(app.doc.title, "demo");
    assert_eq!(app.transport.frame(), 10, "the playhead stays");

    let bad = dir.path().join("bad.glb");
    std::fs::write(&bad, b"glTF not really").unwrap();
    h.state_mut().open(vec![bad]);
    h.run_steps(1);
    let app = h.state();
    let e = app.error().expect("the broken model's error is shown");
    assert!(e.contains("bad.glb"), "{e}");
    let s = app.scene.as_ref().unwrap();
    assert_eq!(s.character.avatar.source, arm.display().to_string());

    // A .gltf dropped with its .bin: the buffer is read beside the model, not opened as a file.
    let (gltf, bin) = crate::web::split_glb(&crate::avatar::mixamo_a_pose_glb(1.0), "arm.bin");
    let (gltf_path, bin_path) = (dir.path().join("arm.gltf"), dir.path().join("arm.bin"));
    std::fs::write(&gltf_path, gltf).unwrap();
    std::fs::write(&bin_path, bin).unwrap();
    h.state_mut().open(vec![gltf_path.clone(), bin_path]);
    h.state_mut().wait_for_loads(Duration::from_secs(20));
    h.run_steps(1);
    let app = h.state();
    assert!(app.error().is_none(), "{:?}", app.error());
    let s = app.scene.as_ref().unwrap();
    assert_eq!(s.character.avatar.source, gltf_path.display().to_string());
    assert_eq!(s.model, 2);
    assert_eq!(app.doc.title, "demo");
}

/// The timeline and transport bar alone, at a fixed frame with a play range.
#[test]
fn timeline_snapshot() {
    let mut app = demo_app();
    app.transport.seek(30.0);
    app.transport.set_range_in(12);
    app.transport.set_range_out(80);
    app.lanes.body.offset = 5;
    let mut h = timeline_window(app);
    h.run_steps(2);
    h.snapshot("timeline");
}

/// The inspector alone, at a frame of the demo with two curves plotted.
#[test]
fn inspector_snapshot() {
    let mut app = demo_app();
    app.transport.seek(40.0);
    app.update_frame();
    app.inspector.plotted = vec![Param::Fap(3), Param::Bap(39)];
    let mut h = Harness::builder()
        .with_size(vec2(400.0, 700.0))
        .build_ui_state(|ui, app: &mut App| app.inspector_ui(ui), app);
    h.run_steps(2);
    h.snapshot("inspector");
}

#[test]
fn clicking_a_joint_selects_it_and_the_inspector_shows_its_baps() {
    let mut h = window(demo_app());
    h.run_steps(2);
    let (rect, target) = {
        let app = h.state();
        let rect = app.viewport.link.rect.expect("3D view laid out");
        let s = app.scene.as_ref().expect("character");
        let k = s.character.avatar.joint_for("r_elbow").expect("r_elbow");
        let cam = app.viewport.orbit.camera();
        let vp = cam.view_proj(rect.width() / rect.height());
        let clip = vp * s.posed.pose.positions[k].extend(1.0);
        let ndc = clip.truncate() / clip.w;
        let at = pos2(
            rect.left() + (ndc.x + 1.0) * 0.5 * rect.width(),
            rect.top() + (1.0 - ndc.y) * 0.5 * rect.height(),
        );
        (rect, (k, at))
    };
    assert!(rect.contains(target.1));
    // The pick itself, timed on the real avatar.
    let start = std::time::Instant::now();
    let pick = h.state().pick_at(target.1 - rect.min, rect.size());
    let took = start.elapsed();
    // Timed for the record only (no timing asserts in tests: the machine's load varies); the
    // budget is measured in docs/PERFORMANCE.md.
    eprintln!("pick on the avatar: {took:?}");
    assert_eq!(pick, Some(fbaview::ui::Pick::Joint(target.0)));
    // Through the UI: a click (press and release without moving).
    h.hover_at(target.1);
    h.run_steps(1);
    h.drag_at(target.1);
    h.run_steps(1);
    h.drop_at(target.1);
    h.run_steps(2);
    assert_eq!(
        h.state().selection(),
        Some(&fbaview::ui::Pick::Joint(target.0))
    );
    assert!(h.query_by_label_contains("Selected: joint").is_some());
    assert!(h.query_by_label("r_elbow_flexion").is_some());
    // Its curves are plotted: the demo sets r_elbow_flexion (BAP 39) and no other r_elbow BAP.
    assert_eq!(h.state().inspector.plotted, [fbaview::ui::Param::Bap(39)]);
}

#[test]
fn clicking_the_skin_between_joints_selects_the_joint_that_moves_it() {
    let mut h = window(demo_app());
    h.run_steps(2);
    let app = h.state();
    let rect = app.viewport.link.rect.expect("3D view laid out");
    let s = app.scene.as_ref().expect("character");
    let avatar = &s.character.avatar;
    let cam = app.viewport.orbit.camera();
    let vp = cam.view_proj(rect.width() / rect.height());
    let screen = |p: glam::Vec3| {
        let clip = vp * p.extend(1.0);
        let ndc = clip.truncate() / clip.w;
        egui::vec2(
            (ndc.x + 1.0) * 0.5 * rect.width(),
            (1.0 - ndc.y) * 0.5 * rect.height(),
        )
    };
    // Halfway down the thigh and the upper arm (front view): skin, far from any joint sphere.
    for (upper, lower) in [("r_hip", "r_knee"), ("l_shoulder", "l_elbow")] {
        let (a, b) = (
            avatar.joint_for(upper).expect(upper),
            avatar.joint_for(lower).expect(lower),
        );
        let mid = (s.posed.pose.positions[a] + s.posed.pose.positions[b]) * 0.5;
        let start = std::time::Instant::now();
        let pick = app.pick_at(screen(mid), rect.size());
        eprintln!("surface pick {upper}: {:?}", start.elapsed());
        assert_eq!(
            pick,
            Some(fbaview::ui::Pick::Joint(a)),
            "halfway from {upper} to {lower}"
        );
    }
    // Beside the figure: nothing.
    let beside = screen(s.posed.pose.positions[avatar.joint_for("r_hip").unwrap()])
        + egui::vec2(-0.3 * rect.width(), 0.0);
    assert_eq!(app.pick_at(beside, rect.size()), None);
}

#[test]
fn f3_toggles_the_frame_times_f12_asks_for_a_screenshot_and_ctrl_q_to_close() {
    let mut h = window(demo_app());
    h.key_press(Key::F3);
    h.run_steps(1);
    assert!(h.state().viewport.show_stats);
    h.key_press(Key::F12);
    h.run_steps(1);
    assert!(h.state().requests().screenshot);
    h.key_press(Key::F3);
    h.run_steps(1);
    assert!(!h.state().viewport.show_stats);
    // Ctrl+Q asks the window to close (it then saves the settings, issue #17).
    assert!(!h.state().requests().quit);
    h.key_press_modifiers(egui::Modifiers::COMMAND, Key::Q);
    h.run_steps(1);
    assert!(h.state().requests().quit);
}

#[test]
fn camera_presets_and_lanes_change_the_view_and_the_frame() {
    let mut h = window(demo_app());
    h.run_steps(1);
    // The viewer starts on the upper-body framing (hips up, from the front).
    assert_eq!(h.state().viewport.preset, fbaview::ui::CameraPreset::Upper);
    let upper = h.state().viewport.orbit;
    assert!(upper.yaw.abs() < 1e-3, "{upper:?}");
    let front = upper;
    h.key_press(Key::Num3);
    h.run_steps(1);
    let side = h.state().viewport.orbit;
    assert!(
        (side.yaw - std::f32::consts::FRAC_PI_2).abs() < 1e-3,
        "{side:?}"
    );
    h.key_press(Key::F);
    h.run_steps(1);
    assert!(h.state().viewport.orbit.distance < front.distance / 2.0);
    h.get_by_label("Front").click();
    h.run_steps(1);
    assert!((h.state().viewport.orbit.yaw).abs() < 1e-3);
    // The whole figure needs the camera farther back than the upper body.
    let whole = h.state().viewport.orbit;
    assert!(
        whole.distance > upper.distance * 1.3,
        "front {} upper {}",
        whole.distance,
        upper.distance
    );
    h.key_press(Key::Num2);
    h.run_steps(1);
    assert!((h.state().viewport.orbit.distance - upper.distance).abs() < 1e-4);
    // Disabling the body lane makes the frame's BAPs neutral.
    h.key_press(Key::ArrowUp);
    h.key_press(Key::ArrowUp);
    h.run_steps(1);
    assert!(h.state().frame().baps.iter().any(|&v| v != 0.0));
    h.state_mut().lanes.body.enabled = false;
    h.state_mut().refresh_pose();
    assert!(h.state().frame().baps.iter().all(|&v| v == 0.0));
}

/// A file dropped onto the window, as egui-winit hands it over.
#[derive(Debug)]
struct Dropped(std::path::PathBuf);

impl egui::DroppedFile for Dropped {
    fn path(&self) -> &std::path::Path {
        &self.0
    }
    fn bytes(&self) -> Result<Vec<u8>, String> {
        std::fs::read(&self.0).map_err(|e| e.to_string())
    }
}

#[test]
fn dropping_a_file_opens_it_with_its_same_named_partner() {
    let dir = tempfile::tempdir().unwrap();
    let assets = concat!(env!("CARGO_MANIFEST_DIR"), "/assets");
    std::fs::copy(format!("{assets}/demo.fap"), dir.path().join("talk.fap")).unwrap();
    std::fs::copy(format!("{assets}/demo.bap"), dir.path().join("talk.bap")).unwrap();
    let mut h = window(demo_app());
    h.input_mut()
        .dropped_files
        .push(Arc::new(Dropped(dir.path().join("talk.fap"))));
    h.run_steps(1);
    assert!(h.state().loading(), "loads off the UI thread");
    h.state_mut().wait_for_loads(Duration::from_secs(20));
    h.run_steps(1);
    let app = h.state();
    assert!(app.error().is_none(), "{:?}", app.error());
    assert_eq!(app.doc.title, "talk");
    assert!(app.doc.animation.face.is_some() && app.doc.animation.body.is_some());
    assert_eq!(app.doc.files.len(), 2);
}

/// A mono 16-bit 8 kHz WAV: a tone whose loudness swells and fades, like a spoken phrase.
fn phrase_wav(seconds: f64) -> Vec<u8> {
    let rate = 8000u32;
    let n = (seconds * f64::from(rate)) as usize;
    let mut data = Vec::with_capacity(n * 2);
    for i in 0..n {
        let t = i as f32 / rate as f32;
        let loud = (t * 2.5 * std::f32::consts::PI).sin().abs() * 0.8;
        let v = (t * 220.0 * std::f32::consts::TAU).sin() * loud;
        data.extend_from_slice(&((v * 32767.0) as i16).to_le_bytes());
    }
    let mut out = b"RIFF".to_vec();
    out.extend_from_slice(&(36 + data.len() as u32).to_le_bytes());
    out.extend_from_slice(b"WAVEfmt ");
    for v in [16u32, 1 | (1 << 16), rate, rate * 2, 2 | (16 << 16)] {
        out.extend_from_slice(&v.to_le_bytes());
    }
    out.extend_from_slice(b"data");
    out.extend_from_slice(&(data.len() as u32).to_le_bytes());
    out.extend_from_slice(&data);
    out
}

#[test]
fn a_wav_beside_the_animation_shows_its_waveform() {
    let dir = tempfile::tempdir().unwrap();
    let assets = concat!(env!("CARGO_MANIFEST_DIR"), "/assets");
    std::fs::copy(format!("{assets}/demo.fap"), dir.path().join("talk.fap")).unwrap();
    std::fs::copy(format!("{assets}/demo.bap"), dir.path().join("talk.bap")).unwrap();
    std::fs::write(dir.path().join("talk.wav"), phrase_wav(2.0)).unwrap();
    let mut app = demo_app();
    app.open(vec![dir.path().join("talk.fap")]);
    app.wait_for_loads(Duration::from_secs(20));
    assert!(app.error().is_none(), "{:?}", app.error());
    assert!(app.doc.audio.is_some());
    let w = app.doc.waveform.clone().expect("read").expect("a waveform");
    assert!((w.duration - 2.0).abs() < 1e-6);
    app.transport.seek(20.0);
    let mut h = timeline_window(app);
    h.run_steps(2);
    h.snapshot("timeline_audio");
}

/// The demo's tracks as `talk.fap` + `talk.bap` with a 2 s `talk.wav` beside them, opened.
fn talking_app(dir: &std::path::Path) -> App {
    let assets = concat!(env!("CARGO_MANIFEST_DIR"), "/assets");
    std::fs::copy(format!("{assets}/demo.fap"), dir.join("talk.fap")).unwrap();
    std::fs::copy(format!("{assets}/demo.bap"), dir.join("talk.bap")).unwrap();
    std::fs::write(dir.join("talk.wav"), phrase_wav(2.0)).unwrap();
    let mut app = demo_app();
    app.open(vec![dir.join("talk.fap")]);
    app.wait_for_loads(Duration::from_secs(20));
    assert!(app.error().is_none(), "{:?}", app.error());
    app
}

/// A sound device whose clock the test sets: `heard` sample frames since the last start.
struct SetClock(Arc<Mutex<(Vec<i64>, f64)>>);

impl AudioSink for SetClock {
    fn start(&mut self, _pcm: Arc<Pcm>, from: i64) {
        let mut c = self.0.lock().unwrap();
        c.0.push(from);
        c.1 = 0.0;
    }

    fn stop(&mut self) {}

    fn position(&mut self) -> Result<Option<f64>, AudioError> {
        let c = self.0.lock().unwrap();
        Ok(c.0.last().map(|from| *from as f64 + c.1))
    }
}

#[test]
fn the_audio_clock_drives_the_playhead_and_mute_hands_it_back_to_the_wall_clock() {
    let dir = tempfile::tempdir().unwrap();
    let mut app = talking_app(dir.path());
    assert_eq!(
        app.doc.pcm.as_ref().map(|p| (p.rate, p.frames())),
        Some((8000, 16000))
    );
    let clock = Arc::new(Mutex::new((Vec::new(), 0.0)));
    app.audio = AudioPlayer::new(Box::new(SetClock(clock.clone())));
    let fps = app.transport.fps();
    let mut h = window(app);
    h.key_press(Key::Space);
    h.run_steps(1);
    assert_eq!(
        clock.lock().unwrap().0,
        [0],
        "the sound starts at the playhead"
    );
    // However many UI frames pass, the playhead stays where the sound is.
    h.run_steps(5);
    assert_eq!(h.state().transport.position(), 0.0);
    clock.lock().unwrap().1 = 4000.0;
    h.run_steps(3);
    assert!((h.state().transport.position() - 0.5 * fps).abs() < 1e-9);
    assert!(h.state().audio.driving());
    // Muted, the playhead moves on the wall clock.
    h.get_by_label("M").click();
    h.run_steps(3);
    assert!(h.state().audio.muted && !h.state().audio.driving());
    assert!(h.state().transport.position() > 0.5 * fps);
}

/// A machine without a sound device.
struct NoDevice;

impl AudioSink for NoDevice {
    fn start(&mut self, _pcm: Arc<Pcm>, _from: i64) {}

    fn stop(&mut self) {}

    fn position(&mut self) -> Result<Option<f64>, AudioError> {
        Err(AudioError::Open {
            device: "default".into(),
            reason: "No such file or directory".into(),
        })
    }
}

#[test]
fn without_a_sound_device_a_wav_plays_silently_and_says_why() {
    let dir = tempfile::tempdir().unwrap();
    let mut app = talking_app(dir.path());
    app.audio = AudioPlayer::new(Box::new(NoDevice));
    let mut h = window(app);
    h.key_press(Key::Space);
    h.run_steps(6);
    let app = h.state();
    assert!(app.transport.playing && app.transport.position() > 0.0);
    let why = app.audio.problem().expect("a reason");
    assert!(why.contains("No such file or directory"), "{why}");
}

#[test]
fn an_fba_stream_marks_its_i_planes_and_a_real_sample_its_mask_changes() {
    let dir = tempfile::tempdir().unwrap();
    let demo = Document::demo().unwrap();
    let report = fbaview::codec::encode(
        &demo.animation,
        &fbaview::codec::EncodeOptions {
            intra_period: 25,
            ..Default::default()
        },
    )
    .expect("encode the demo");
    let fba = dir.path().join("demo.fba");
    std::fs::write(&fba, &report.bytes).unwrap();
    let doc = Document::load(&[fba]).expect("decode");
    assert!(doc.i_planes.len() >= 3, "{:?}", doc.i_planes);
    assert_eq!(doc.i_planes[0], 0);
    let sample = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../shared/samples/greta_cpp_bari21_1.fap");
    let doc = Document::load(&[sample]).expect("a real sample");
    assert!(!doc.face_markers.is_empty());
}

#[test]
fn i_and_o_set_the_play_range_and_its_edges_drag_on_the_ruler() {
    let mut h = window(demo_app());
    for _ in 0..2 {
        h.key_press(Key::ArrowUp);
    }
    h.key_press(Key::I);
    h.run_steps(1);
    for _ in 0..3 {
        h.key_press(Key::ArrowUp);
    }
    h.key_press(Key::O);
    h.run_steps(1);
    assert_eq!(h.state().transport.range(), (20, 50));
    // Drag the "in" edge on the ruler from frame 20 to frame 30.
    let geo = h.state().timeline.geometry.expect("timeline laid out");
    let y = geo.area.top() + 12.0;
    let from = pos2(geo.x_of(20.0), y);
    let to = pos2(geo.x_of(30.0), y);
    h.hover_at(from);
    h.run_steps(1);
    h.drag_at(from);
    h.run_steps(1);
    for k in 1..=3 {
        h.hover_at(from + (to - from) * (k as f32 / 3.0));
        h.run_steps(1);
    }
    h.drop_at(to);
    h.run_steps(1);
    assert_eq!(h.state().transport.range(), (30, 50));
    // Home goes to the start of the range.
    h.key_press(Key::Home);
    h.run_steps(1);
    assert_eq!(h.state().transport.frame(), 30);
}

/// The inspector names the convention each track plays with and the evidence, and choosing
/// another in its combo box re-reads the file at once: VREng's `hi.bap` waves above the
/// shoulder under the detected `vreng` and hangs low under `mpeg4` (`conventions` has
/// the numbers).
#[test]
fn the_inspector_shows_the_convention_and_switches_it_live() {
    use fbaview::convention::ConventionId;
    let mut h = window(demo_app());
    h.state_mut().open(vec![common::sample("hi.bap")]);
    h.state_mut().wait_for_loads(Duration::from_secs(20));
    h.run_steps(2);
    assert!(h.state().error().is_none(), "{:?}", h.state().error());
    assert!(
        h.query_by_label_contains("vreng (version 3.2 with 186-entry masks: VREng's player)")
            .is_some()
    );
    assert_eq!(h.state().reading().body.0, ConventionId::Vreng);
    // The highest any wrist rises above its shoulder over the file, model units.
    let highest_wrist = |app: &App| {
        let c = &app.scene.as_ref().expect("character").character;
        let joint = |name: &str| c.avatar.joint_for(name).expect(name);
        let sides = [
            (joint("l_wrist"), joint("l_shoulder")),
            (joint("r_wrist"), joint("r_shoulder")),
        ];
        let mut posed = c.new_posed();
        let mut highest = f32::MIN;
        for i in 0..app.doc.animation.frame_count() {
            c.pose_into(&app.doc.animation.frame(i), &mut posed);
            let p = &posed.pose.positions;
            for (w, s) in sides {
                highest = highest.max(p[w].y - p[s].y);
            }
        }
        highest
    };
    let units_per_metre = h
        .state()
        .scene
        .as_ref()
        .unwrap()
        .character
        .avatar
        .units_per_metre;
    let vreng = highest_wrist(h.state()) / units_per_metre;
    assert!(vreng > 0.05, "a wrist {vreng} m above its shoulder");
    // Choose mpeg4 for the body in the combo box.
    h.get_by_role_and_label(egui::accesskit::Role::ComboBox, "Body (hi.bap)")
        .click();
    h.run_steps(2);
    h.get_by_label("mpeg4").click();
    h.run_steps(2);
    let app = h.state();
    assert_eq!(app.conventions().body, Some(ConventionId::Mpeg4));
    assert_eq!(app.reading().body.0, ConventionId::Mpeg4);
    assert_eq!(
        app.scene.as_ref().unwrap().character.reading().body.0,
        ConventionId::Mpeg4
    );
    let mpeg4 = highest_wrist(app) / units_per_metre;
    assert!(mpeg4 < -0.3, "under mpeg4 the wrists stay {mpeg4} m below");
    assert!(
        h.query_by_label_contains("mpeg4 (chosen; the file points to vreng")
            .is_some()
    );
}

/// The demo's tracks copied as `NAME.fap` + `NAME.bap` into `dir`; the `.fap`'s path.
fn copy_demo_as(dir: &std::path::Path, name: &str) -> std::path::PathBuf {
    let assets = concat!(env!("CARGO_MANIFEST_DIR"), "/assets");
    std::fs::copy(
        format!("{assets}/demo.bap"),
        dir.join(format!("{name}.bap")),
    )
    .unwrap();
    let fap = dir.join(format!("{name}.fap"));
    std::fs::copy(format!("{assets}/demo.fap"), &fap).unwrap();
    fap
}

/// Issue #17: the settings survive a restart. A viewer whose settings live in a temporary
/// directory gets its camera preset, overlays, inspector and anti-aliasing changed through the
/// UI and opens files; it is closed (the call the window makes on exit) and a new viewer on the
/// same settings file comes back with all of it, its Recent menu listing the files: the one
/// still there opens from the menu (paired with its `.bap`), the deleted one is disabled.
#[test]
fn settings_survive_a_restart_and_the_recent_menu_reopens_a_file() {
    use egui::accesskit::Role;
    use fbaview::stage::CameraPreset;
    use fbaview::ui::{Antialiasing, SettingsStore};
    use fbaview::ui::{FileStore, Settings};

    let dir = tempfile::tempdir().unwrap();
    let settings = dir.path().join("config").join("settings.json");
    let talk = copy_demo_as(dir.path(), "talk");
    let gone = copy_demo_as(dir.path(), "gone");

    let mut app = demo_app();
    let warning = app.use_settings(Box::new(FileStore::new(&settings)));
    assert_eq!(warning, None, "no file yet: defaults, silently");
    assert_eq!(app.settings(), Settings::default());
    let mut h = window(app);
    h.run_steps(2);
    let default_width = h.state().inspector.width.expect("inspector laid out");
    h.get_by_label("Side").click();
    for overlay in ["Skeleton", "Feature points", "Grid", "Labels", "Follow"] {
        h.get_by_label(overlay).click();
    }
    h.get_by_label("FAP vectors").click();
    h.get_by_label("Every parameter set so far").click();
    h.run_steps(1);
    h.get(
        egui_kittest::kittest::by()
            .role(Role::ComboBox)
            .value("AA 4×"),
    )
    .click();
    h.run_steps(2);
    h.get_by_label("AA off").click();
    h.run_steps(1);
    // Drag the inspector's left edge 80 points to the left.
    let edge = {
        let app = h.state();
        let view = app.viewport.link.rect.expect("3D view laid out");
        pos2(view.right() + 1.0, view.center().y)
    };
    h.hover_at(edge);
    h.run_steps(1);
    h.drag_at(edge);
    h.run_steps(1);
    for k in 1..=4 {
        h.hover_at(edge - vec2(20.0 * k as f32, 0.0));
        h.run_steps(1);
    }
    h.drop_at(edge - vec2(80.0, 0.0));
    h.run_steps(2);
    let width = h.state().inspector.width.unwrap();
    assert!(
        (width - (default_width + 80.0)).abs() < 2.0,
        "dragged from {default_width} to {width}"
    );
    for f in [&talk, &gone] {
        h.state_mut().open(vec![f.clone()]);
        h.state_mut().wait_for_loads(Duration::from_secs(20));
        h.run_steps(1);
        assert!(h.state().error().is_none(), "{:?}", h.state().error());
    }
    // The recent list changed: saved at once, before the viewer closes.
    let saved = FileStore::new(&settings).load().unwrap().expect("saved");
    assert_eq!(saved.recent.entries().len(), 2);
    h.state_mut().inspector.plotted = vec![Param::Fap(3), Param::Bap(39)];
    let before = h.state().settings();
    assert_eq!(before.camera, CameraPreset::Side);
    assert_eq!(before.antialiasing, Some(Antialiasing::Off));
    h.state_mut().save_settings().expect("saved on close");
    drop(h);
    std::fs::remove_file(&gone).unwrap();

    // A new viewer on the same file.
    let mut app = demo_app();
    assert_eq!(app.use_settings(Box::new(FileStore::new(&settings))), None);
    assert_eq!(app.settings(), before);
    assert_eq!(app.viewport.preset, CameraPreset::Side);
    let o = app.viewport.view.overlays;
    assert!(o.skeleton && o.feature_points && !o.grid && !o.joints && !o.wireframe);
    assert!(!app.viewport.view.labels && app.viewport.view.fap_vectors && app.viewport.view.follow);
    assert_eq!(app.viewport.view.antialiasing, Antialiasing::Off);
    assert!(
        app.viewport.antialiasing_chosen,
        "the adapter's default does not replace it"
    );
    assert!(app.inspector.open && app.inspector.show_all_set);
    assert_eq!(app.inspector.plotted, [Param::Fap(3), Param::Bap(39)]);
    let recent: Vec<_> = app
        .recent()
        .entries()
        .iter()
        .map(|r| r.files.clone())
        .collect();
    assert_eq!(recent, [vec![gone.clone()], vec![talk.clone()]]);
    let mut h = window(app);
    h.run_steps(2);
    // Laid out as remembered: the inspector as wide, the camera from the side.
    let laid_out = h.state().inspector.width.unwrap();
    assert!((laid_out - width).abs() < 1.0, "{laid_out} vs {width}");
    assert!((h.state().viewport.orbit.yaw - std::f32::consts::FRAC_PI_2).abs() < 1e-3);
    assert!(
        h.query(
            egui_kittest::kittest::by()
                .role(Role::ComboBox)
                .value("AA off")
        )
        .is_some()
    );

    h.get_by_label("Recent").click();
    h.run_steps(2);
    let entry = h.get_by_role_and_label(Role::Button, "gone.fap");
    assert!(
        entry.accesskit_node().is_disabled(),
        "a file that is gone cannot be opened"
    );
    let entry = h.get_by_role_and_label(Role::Button, "talk.fap");
    assert!(!entry.accesskit_node().is_disabled());
    entry.click();
    h.run_steps(2);
    assert!(h.query_by_label("gone.fap").is_none(), "the menu closed");
    h.state_mut().wait_for_loads(Duration::from_secs(20));
    h.run_steps(1);
    let app = h.state();
    assert!(app.error().is_none(), "{:?}", app.error());
    assert_eq!(app.doc.title, "talk");
    assert_eq!(
        app.doc.files.len(),
        2,
        "paired with talk.bap as when dropped"
    );
    assert_eq!(app.recent().entries()[0].files, std::slice::from_ref(&talk));

    // Closed with the inspector hidden: it stays hidden.
    h.get_by_role_and_label(Role::Button, "Inspector").click();
    h.run_steps(1);
    h.state_mut().save_settings().unwrap();
    drop(h);
    let mut app = demo_app();
    app.use_settings(Box::new(FileStore::new(&settings)));
    assert!(!app.inspector.open);
    assert_eq!(app.recent().entries()[0].files, [talk]);
}

/// Issue #17: a settings file that cannot be read (cut short, or valid JSON of the wrong shape)
/// gives one warning line naming file:line:column and the default settings; the viewer runs,
/// and the next save keeps the unreadable file as `settings.json.corrupt`.
#[test]
fn a_corrupt_settings_file_warns_once_and_starts_with_the_defaults() {
    use fbaview::ui::{FileStore, Settings};

    for (text, at, message) in [
        ("{\"camera\": ", "1:11", "EOF while parsing a value"),
        (
            "{\n  \"camera\": \"side\",\n  \"overlays\": \"all\"\n}\n",
            "3:19",
            "invalid type: string \"all\", expected struct Overlays",
        ),
        (
            "\"side\"\n",
            "1:6",
            "invalid type: string \"side\", expected struct Settings",
        ),
    ] {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("settings.json");
        std::fs::write(&path, text).unwrap();
        let store = FileStore::new(&path);
        let kept = store.corrupt_path();
        let mut app = demo_app();
        let warning = app.use_settings(Box::new(store)).expect("a warning");
        assert_eq!(
            warning,
            format!(
                "fbaview: ignoring settings {}:{at}: {message}; starting with defaults",
                path.display()
            )
        );
        assert!(!warning.contains('\n'));
        assert_eq!(app.settings(), Settings::default());
        let mut h = window(app);
        h.run_steps(2);
        assert_eq!(
            std::fs::read_to_string(&path).unwrap(),
            text,
            "untouched until saved"
        );
        h.state_mut().save_settings().unwrap();
        assert_eq!(std::fs::read_to_string(&kept).unwrap(), text);
        let mut again = demo_app();
        assert_eq!(again.use_settings(Box::new(FileStore::new(&path))), None);
    }
}

/// Runs the viewer until its live feed has bound its socket (within 20 s of `start`): the
/// address.
fn bound_address(h: &mut Harness<'static, App>, start: std::time::Instant) -> std::net::SocketAddr {
    loop {
        h.run_steps(1);
        if let Some(a) = h.state().live().and_then(|l| l.bound()) {
            return a;
        }
        assert!(start.elapsed() < Duration::from_secs(20), "never bound");
        std::thread::sleep(Duration::from_millis(10));
    }
}

#[test]
fn a_live_take_grows_the_timeline_follows_its_newest_frame_and_can_be_scrubbed_back() {
    use fbaview::live::{Endpoint, SendOptions};
    use fbaview::ui::live::{LiveFeed, LiveSpec, LiveState};

    let sample = common::sample("xface_anger.fap");
    let file = fbaview::formats::fap::read_fap_file(&sample).unwrap().value;
    let frames = file.frame_count();
    let mut h = window(demo_app());
    h.state_mut().listen(LiveFeed::start(LiveSpec {
        duration: Some(Duration::from_secs(60)),
        again: false,
        ..LiveSpec::new(Endpoint::Udp("127.0.0.1:0".into()))
    }));
    // Wait for the socket.
    let start = std::time::Instant::now();
    let addr = bound_address(&mut h, start);
    h.get_by_label_contains("no frame yet");
    // The sender at its real frame rate (25 fps: 4.3 s for 108 frames).
    let sender = std::thread::spawn(move || {
        fbaview::live::send(
            &sample,
            &Endpoint::Udp(addr.to_string()),
            &SendOptions::default(),
            |_| {},
        )
        .unwrap()
    });
    let mut seen = Vec::new();
    let mut scrubbed_back = None;
    while h.state().live().is_some_and(|l| l.running()) {
        h.run_steps(1);
        std::thread::sleep(Duration::from_millis(20));
        let app = h.state();
        let n = app.transport.frame_count();
        if app.doc.title.starts_with("udp://") && seen.last() != Some(&n) {
            seen.push(n);
            if scrubbed_back.is_none() && app.live().unwrap().receiving() {
                // While "Live" is on, the playhead follows the take's schedule: the buffer (two
                // frames) behind the newest frame, and a few more for the test's own steps.
                let behind = n - 1 - app.transport.frame();
                assert!(behind <= 2 + 4, "{behind} frames behind the newest");
            }
        }
        if scrubbed_back.is_none() && n > frames / 2 && app.doc.title.starts_with("udp://") {
            // Back to the start: the take goes on growing, the playhead stays.
            h.key_press(Key::Home);
            h.run_steps(1);
            scrubbed_back = Some(h.state().transport.frame_count());
        }
        assert!(
            start.elapsed() < Duration::from_secs(60),
            "the take never ended"
        );
    }
    let sent = sender.join().unwrap();
    assert_eq!(sent.frames, frames);
    let app = h.state();
    assert!(matches!(app.live().unwrap().state, LiveState::Ended(_)));
    assert!(
        seen.len() >= 5 && seen.windows(2).all(|w| w[0] < w[1]),
        "the timeline grew step by step: {seen:?}"
    );
    assert_eq!(app.transport.frame_count(), frames, "every frame arrived");
    assert!(scrubbed_back.is_some_and(|n| n < frames));
    assert_eq!(
        app.transport.frame(),
        0,
        "the playhead stayed where it was scrubbed to"
    );
    assert!(!app.live().unwrap().follow, "moving the playhead left Live");
    // The take is the file.
    assert!(app.doc.animation.face == file.face);
    h.get_by_label_contains("108 frames (fap, 25 fps), 0 late, 0 lost, 0 bad");
    // Live again: to the newest frame.
    h.get_by_label("Live").click();
    h.run_steps(2);
    assert_eq!(h.state().transport.frame(), frames - 1);
}

/// Issue #15: a TCP sender that disconnects and connects again begins a new take on the same
/// port; each take is handed to `on_end` with its number, and the viewer shows the new one.
#[test]
fn a_tcp_sender_that_reconnects_begins_a_new_take() {
    use fbaview::live::{Endpoint, SendOptions};
    use fbaview::ui::live::{LiveFeed, LiveSpec, OnEnd};
    use std::sync::{Arc, Mutex};

    let ended: Arc<Mutex<Vec<(usize, u64)>>> = Arc::default();
    let seen = ended.clone();
    let on_end: OnEnd = Arc::new(move |take, number| {
        seen.lock().unwrap().push((number, take.status.frames));
        Ok(format!("take {number}"))
    });
    let mut h = window(demo_app());
    h.state_mut().listen(LiveFeed::start(LiveSpec {
        on_end: Some(on_end),
        ..LiveSpec::new(Endpoint::Tcp("127.0.0.1:0".into()))
    }));
    let start = std::time::Instant::now();
    let wait = |h: &mut Harness<'static, App>, what: &str, done: &dyn Fn(&App) -> bool| {
        while !done(h.state()) {
            h.run_steps(1);
            std::thread::sleep(Duration::from_millis(10));
            assert!(start.elapsed() < Duration::from_secs(60), "never {what}");
        }
    };
    let bound = |app: &App| app.live().and_then(|l| l.bound());
    wait(&mut h, "bound", &|app| bound(app).is_some());
    let addr = bound(h.state()).unwrap();
    let fast = SendOptions {
        rate: 0.0,
        ..SendOptions::default()
    };
    let first = common::sample("xface_test.fap");
    let second = common::sample("bof.bap");
    fbaview::live::send(&first, &Endpoint::Tcp(addr.to_string()), &fast, |_| {}).unwrap();
    wait(&mut h, "ended the first take", &|_| {
        ended.lock().unwrap().len() == 1
    });
    // Listening again, on the same port.
    wait(&mut h, "listened again", &|app| bound(app) == Some(addr));
    fbaview::live::send(&second, &Endpoint::Tcp(addr.to_string()), &fast, |_| {}).unwrap();
    wait(&mut h, "ended the second take", &|_| {
        ended.lock().unwrap().len() == 2
    });
    // Its end reached the viewer (`on_end` runs on the worker first, so the count above can be
    // 2 while the viewer still shows the take as it grew).
    wait(&mut h, "shown the second take whole", &|app| {
        app.live().is_some_and(|l| l.ended >= 2) && app.doc.animation.body.is_some()
    });
    let want = |p: &std::path::Path| fbaview::load::load_file(p).unwrap().animation;
    let (a, b) = (want(&first), want(&second));
    assert_eq!(
        *ended.lock().unwrap(),
        vec![
            (1, a.face.as_ref().unwrap().len() as u64),
            (2, b.body.as_ref().unwrap().len() as u64)
        ]
    );
    let app = h.state();
    assert_eq!(app.live().unwrap().takes, 2);
    assert!(app.doc.animation.body == b.body, "the second take is shown");
    assert!(app.live().unwrap().line().contains("take 2"));
}

/// Issue #15: a sender that floods (ten times its real rate) leaves the viewer drawing: the
/// take keeps at most its cap of frames and counts the rest, the document never holds more;
/// a sender that starts again after its end datagram begins a new take on the same port.
#[test]
fn a_flood_is_capped_and_a_sender_that_starts_again_begins_a_new_take() {
    use fbaview::live::{Endpoint, SendOptions};
    use fbaview::ui::live::{LiveFeed, LiveSpec};

    let cap = 200;
    let mut h = window(demo_app());
    h.state_mut().listen(LiveFeed::start(LiveSpec {
        cap,
        ..LiveSpec::new(Endpoint::Udp("127.0.0.1:0".into()))
    }));
    let start = std::time::Instant::now();
    let addr = bound_address(&mut h, start);
    let sample = common::sample("xface_test.fap");
    let frames_per_pass = fbaview::formats::fap::read_fap_file(&sample)
        .unwrap()
        .value
        .face
        .unwrap()
        .len() as u64;
    let passes = 12;
    let flood = {
        let sample = sample.clone();
        std::thread::spawn(move || {
            let options = SendOptions {
                rate: 10.0,
                passes,
                ..SendOptions::default()
            };
            fbaview::live::send(&sample, &Endpoint::Udp(addr.to_string()), &options, |_| {})
                .unwrap()
        })
    };
    let (mut steps, mut slowest, mut most) = (0u32, Duration::ZERO, 0usize);
    let ended = |app: &App, n: usize| app.live().is_some_and(|l| l.ended >= n);
    while !flood.is_finished() || !ended(h.state(), 1) {
        let t = std::time::Instant::now();
        h.run_steps(1);
        slowest = slowest.max(t.elapsed());
        steps += 1;
        if h.state().doc.title.starts_with("udp://") {
            most = most.max(h.state().doc.animation.face.as_ref().map_or(0, |f| f.len()));
        }
        std::thread::sleep(Duration::from_millis(5));
        assert!(
            start.elapsed() < Duration::from_secs(60),
            "the flood never ended"
        );
    }
    let sent = flood.join().unwrap();
    assert_eq!(sent.frames, frames_per_pass * u64::from(passes));
    eprintln!(
        "flood: {} frames at 10x in {steps} UI steps (slowest {:.1} ms), kept {most}",
        sent.frames,
        slowest.as_secs_f64() * 1e3
    );
    let app = h.state();
    let feed = app.live().unwrap();
    assert!(
        steps >= 10,
        "the viewer kept drawing through the flood ({steps} steps)"
    );
    assert_eq!(
        most, cap as usize,
        "the document never held more than the cap"
    );
    assert_eq!(feed.status.frames, cap);
    assert_eq!(feed.status.over_cap, sent.frames - cap);
    assert!(feed.line().contains("beyond the cap of"), "{}", feed.line());
    // The sender starts again: a new take on the same port.
    assert_eq!(feed.takes, 1);
    let again = fbaview::live::send(
        &sample,
        &Endpoint::Udp(addr.to_string()),
        &SendOptions {
            rate: 0.0,
            ..SendOptions::default()
        },
        |_| {},
    )
    .unwrap();
    while !ended(h.state(), 2) {
        h.run_steps(1);
        std::thread::sleep(Duration::from_millis(5));
        assert!(start.elapsed() < Duration::from_secs(60), "no second take");
    }
    let feed = h.state().live().unwrap();
    assert_eq!(feed.takes, 2);
    assert_eq!(feed.status.frames, again.frames);
    assert_eq!(feed.status.over_cap, 0);
}

/// Issue #15: a UDP sender that starts again without ending (its header comes again after
/// frames, as when VREng or `fbaview send` is restarted) ends the take there, and the viewer
/// takes the new stream from its header on.
#[test]
fn a_udp_sender_that_restarts_without_ending_begins_a_new_take() {
    use fbaview::live::Endpoint;
    use fbaview::ui::live::{LiveFeed, LiveSpec};

    let mut h = window(demo_app());
    h.state_mut()
        .listen(LiveFeed::start(LiveSpec::new(Endpoint::Udp(
            "127.0.0.1:0".into(),
        ))));
    let start = std::time::Instant::now();
    let addr = bound_address(&mut h, start);
    // The sample as VREng's vaps sends it: the header, then a frame per datagram (mask and
    // values on one line).
    let text = std::fs::read_to_string(common::sample("xface_test.fap")).unwrap();
    let lines: Vec<&str> = text.lines().filter(|l| !l.trim().is_empty()).collect();
    let header = lines[0];
    let frames: Vec<String> = lines[1..]
        .chunks(2)
        .map(|p| format!("{} {}", p[0].trim(), p[1].trim()))
        .collect();
    let socket = std::net::UdpSocket::bind("127.0.0.1:0").unwrap();
    let send = |d: &str| {
        socket.send_to(d.as_bytes(), addr).unwrap();
        std::thread::sleep(Duration::from_millis(2));
    };
    send(header);
    for f in &frames[..5] {
        send(f);
    }
    // Restarted: the header again, then the whole file and its end.
    send(header);
    for f in &frames {
        send(f);
    }
    send("");
    while h.state().live().unwrap().ended < 2 {
        h.run_steps(1);
        std::thread::sleep(Duration::from_millis(5));
        assert!(start.elapsed() < Duration::from_secs(60), "no second take");
    }
    let app = h.state();
    let feed = app.live().unwrap();
    assert_eq!(feed.takes, 2);
    assert_eq!(feed.status.frames, frames.len() as u64);
    assert_eq!(feed.status.bad_total() + feed.status.late, 0);
    assert!(
        app.doc
            .animation
            .face
            .as_ref()
            .is_some_and(|f| f.len() == frames.len())
    );
}

#[test]
fn the_face_plays_on_its_targets_with_face_blendshapes() {
    // `view --face blendshapes`: the same frame, the face's offsets from the fitted targets and
    // the weights beside them; back to fp, no weights.
    let mut app = demo_app();
    let frame = app.frame().clone();
    app.set_face_mode(fbaview::character::FaceMode::Blendshapes)
        .expect("the default avatar's ARKit targets");
    let s = app.scene.as_ref().unwrap();
    assert_eq!(
        s.character.face_mode(),
        fbaview::character::FaceMode::Blendshapes
    );
    let mut posed = s.character.new_posed();
    s.character.pose_into(&frame, &mut posed);
    assert_eq!(posed.face_weights.len(), 52);
    app.set_face_mode(fbaview::character::FaceMode::Fp).unwrap();
    let s = app.scene.as_ref().unwrap();
    assert_eq!(s.character.face_mode(), fbaview::character::FaceMode::Fp);
}

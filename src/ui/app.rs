//! [`App`]: the viewer's state (document, transport, lanes, camera, overlays, inspector,
//! selection, messages) and the one place that lays out the panels. Drawing lives in the other
//! files of `ui/`, each given the part of the state it shows; the state itself needs no window,
//! so tests drive it through egui_kittest. What it remembers between runs (issue #17) goes through
//! [`App::use_settings`] and [`App::save_settings`] to a [`SettingsStore`].

use std::path::{Path, PathBuf};
use std::sync::Arc;

use egui::{Key, Modifiers};
use glam::Vec3;

use super::audio::AudioPlayer;
use super::curves::Param;
use super::inspector::{Inspector, InspectorPanel};
use super::lanes::{self, Lanes};
use super::loading::{Document, LoadError, Loader};
use super::picking::Pick;
use super::session::{Messages, Requests, Scene};
use super::settings::{Remembered, Settings, SettingsError, SettingsStore};
use super::timeline::{Timeline, TimelinePanel};
use super::toolbar::{Toolbar, ToolbarAction};
use super::transport::Transport;
use super::viewport::{Viewport, ViewportPanel};
use crate::anim::Frame;
use crate::avatar::{Avatar, is_model_file};
use crate::body::BapMeaning;
use crate::character::{Character, FaceMode};
use crate::convention::{Choice, Reading};
use crate::stage;
use crate::standard;

pub use crate::stage::CameraPreset;

/// The viewer: the document and what plays it (transport, lanes, audio, the posed scene), the
/// panels, each owning its own state, and what they share (selection, conventions, messages).
pub struct App {
    /// The animation shown.
    pub doc: Arc<Document>,
    /// Playhead and playback.
    pub transport: Transport,
    /// Per-track enable/solo/offset.
    pub lanes: Lanes,
    /// The paired `.wav` played in sync (the audio clock drives the playhead while it plays).
    pub audio: AudioPlayer,
    /// The character, when one could be loaded.
    pub scene: Option<Scene>,
    /// The 3D view: camera, overlays, frame-time statistics.
    pub viewport: ViewportPanel,
    /// The inspector's layout, plotted parameters and their curves.
    pub inspector: InspectorPanel,
    /// The timeline's layout and drag.
    pub timeline: TimelinePanel,
    /// The frame in effect at the playhead (after the lanes).
    pub(crate) frame: Frame,
    /// The producer conventions the user chose per track over the detected ones (kept across
    /// documents; [`App::set_conventions`]).
    pub(crate) conventions: Choice,
    /// What the user picked in the 3D view.
    pub(crate) selection: Option<Pick>,
    /// The error and notice shown over the 3D view.
    pub(crate) messages: Messages,
    /// What the window does after drawing (F12, Ctrl+Q).
    pub(crate) requests: Requests,
    /// The recent files and window geometry, and where the settings are kept.
    pub(crate) remembered: Remembered,
    /// A live take being shown (issue #15; `view --listen`, `fbaview listen`).
    pub(crate) live: Option<super::live::LiveFeed>,
    loader: Loader,
    posed_for: Option<(u64, Lanes, (usize, u64))>,
}

impl App {
    /// A viewer showing `doc` on `character` (none: the 3D view stays empty).
    pub fn new(doc: Document, character: Option<Arc<Character>>) -> App {
        let doc = Arc::new(doc);
        let transport = Transport::new(doc.animation.frame_count(), doc.animation.fps());
        let scene = character.map(|c| {
            let posed = c.new_posed();
            Scene {
                neutral_face: posed.clone(),
                posed,
                bounds: c.avatar.bounds(),
                character: c,
                model: 0,
            }
        });
        let mut app = App {
            frame: Frame::neutral(0.0),
            doc,
            transport,
            lanes: Lanes::default(),
            audio: AudioPlayer::platform(),
            scene,
            viewport: ViewportPanel::showing(CameraPreset::Upper),
            inspector: InspectorPanel {
                open: true,
                ..InspectorPanel::default()
            },
            timeline: TimelinePanel::default(),
            conventions: Choice::default(),
            selection: None,
            messages: Messages::default(),
            requests: Requests::default(),
            remembered: Remembered::default(),
            live: None,
            loader: Loader::default(),
            posed_for: None,
        };
        app.apply_reading();
        app.install_bounds();
        app.update_frame();
        app
    }

    /// The demo on the default avatar (the avatar left out when it cannot be loaded).
    pub fn demo() -> App {
        let character = Character::default_avatar(Default::default())
            .ok()
            .map(Arc::new);
        let doc = Document::demo().unwrap_or_default();
        App::new(doc, character)
    }

    /// Starts loading `paths` in the background; a model among them (`.glb`, `.gltf`, `.vrm`)
    /// is read at once and becomes the character the animation plays on.
    pub fn open(&mut self, paths: Vec<PathBuf>) {
        let (models, paths): (Vec<PathBuf>, Vec<PathBuf>) =
            paths.into_iter().partition(|p| is_model_file(p));
        // What is neither animation nor sound goes with the model (a `.gltf`'s `.bin` dropped
        // beside it, read from the model's folder).
        let paths: Vec<PathBuf> = paths
            .into_iter()
            .filter(|p| models.is_empty() || is_document_file(p))
            .collect();
        if let Some(model) = models.first() {
            match Avatar::from_path(model) {
                Ok(avatar) => self.set_model(avatar),
                Err(e) => self.messages.error = Some(e.to_string()),
            }
        }
        if !paths.is_empty() {
            self.loader.request(paths);
        }
    }

    /// Plays the animation on `avatar` (a model opened or dropped): bound and read with the
    /// conventions in effect, its face played as before where it can be, the camera reframed.
    pub fn set_model(&mut self, avatar: Avatar) {
        let before = self.scene.as_ref();
        let mode = before.map_or(FaceMode::Fp, |s| s.character.face_mode());
        let model = before.map_or(0, |s| s.model + 1);
        let bound = Character::with_reading(avatar, self.reading(), None);
        // A new character plays its face through the feature points; only the blendshape mode
        // needs the fit, and the character kept aside in case the model has no targets for it.
        let character = match mode {
            FaceMode::Fp => bound,
            FaceMode::Blendshapes => match bound.clone().with_face_mode(mode) {
                Ok(c) => c,
                Err(e) => {
                    self.messages.notice = Some(format!(
                        "{}: its face plays through the feature points ({e})",
                        bound.avatar.source
                    ));
                    bound
                }
            },
        };
        let posed = character.new_posed();
        self.scene = Some(Scene {
            neutral_face: posed.clone(),
            posed,
            bounds: character.avatar.bounds(),
            character: Arc::new(character),
            model,
        });
        self.selection = None;
        self.messages.error = None;
        self.posed_for = None;
        self.viewport.reframe();
        self.install_bounds();
        self.update_frame();
    }

    /// Opens files handed over as names and bytes (a browser's file input, a drop, `?src=`):
    /// read at once, as a page has no threads to read them on. A failure is shown and the
    /// document on screen stays.
    pub fn open_bytes(&mut self, files: Vec<(String, Vec<u8>)>) {
        let (models, files): (Vec<_>, Vec<_>) = files
            .into_iter()
            .partition(|(n, _)| is_model_file(Path::new(n)));
        // What is neither animation nor sound goes with the model (a `.gltf`'s `.bin`).
        let (files, companions): (Vec<_>, Vec<_>) = files
            .into_iter()
            .partition(|(n, _)| models.is_empty() || is_document_file(Path::new(n)));
        if let Some((name, bytes)) = models.first() {
            match Avatar::from_files(name, bytes, &companions) {
                Ok(avatar) => {
                    self.set_model(avatar);
                    super::platform::opened(Ok(()));
                }
                Err(e) => {
                    let message = e.to_string();
                    super::platform::opened(Err(&message));
                    self.messages.error = Some(message);
                    return;
                }
            }
            if files.is_empty() {
                return;
            }
        }
        match Document::from_bytes(&files) {
            Ok(doc) => {
                self.install(Arc::new(doc));
                super::platform::opened(Ok(()));
            }
            Err(e) => {
                let message = e.to_string();
                super::platform::opened(Err(&message));
                self.messages.error = Some(message);
            }
        }
    }

    /// Loads still running.
    pub fn loading(&self) -> bool {
        self.loader.pending() > 0
    }

    /// Waits for running loads and takes their results (tests, the smoke script).
    pub fn wait_for_loads(&mut self, timeout: std::time::Duration) {
        let results = self.loader.wait(timeout);
        self.take_results(results);
    }

    fn take_results(&mut self, results: Vec<Result<Arc<Document>, LoadError>>) {
        for r in results {
            match r {
                Ok(doc) => self.install(doc),
                Err(e) => self.messages.error = Some(e.to_string()),
            }
        }
    }

    /// Shows a new document: playhead to its start, lanes reset, the camera reframed. The files
    /// it was opened from go first in the recent list, and the settings are saved when the list
    /// changed.
    pub fn install(&mut self, doc: Arc<Document>) {
        if self.remembered.recent.add(doc.opened.clone()) {
            let _ = self.save_settings();
        }
        self.transport
            .reset_grid(doc.animation.frame_count(), doc.animation.fps());
        self.doc = doc;
        self.lanes = Lanes::default();
        self.messages.error = None;
        self.posed_for = None;
        self.viewport.reframe();
        self.inspector.plotted.clear();
        self.apply_reading();
        self.install_bounds();
        self.update_frame();
    }

    /// Shows the live take `feed` as it arrives: its first frames replace the document, later
    /// ones grow it (the playhead stays, or follows the newest frame while "Live" is on).
    pub fn listen(&mut self, feed: super::live::LiveFeed) {
        self.live = Some(feed);
    }

    /// What the caches of posed frames, curves and pictures are keyed by: the document's
    /// address and how often it grew in place.
    pub fn doc_key(&self) -> (usize, u64) {
        (Arc::as_ptr(&self.doc) as usize, self.doc.revision)
    }

    /// Takes what the live take brought since the last frame, and while "Live" is on puts the
    /// playhead where the take's schedule says (issue #15).
    fn poll_live(&mut self) {
        let Some(feed) = &mut self.live else { return };
        // A playhead moved since we put it (scrubbed, stepped, played) stops following.
        if feed.follow
            && let Some(p) = feed.placed
            && p != self.transport.position()
        {
            feed.follow = false;
        }
        let polled = feed.poll();
        let follow = feed.follow;
        for p in polled {
            match p {
                super::live::Polled::Started(doc) => self.install(Arc::new(doc)),
                super::live::Polled::Ended(doc) => {
                    // The same take, whole, with the readers' warnings: the view stays.
                    self.doc = Arc::new(doc);
                    self.transport.grow_grid(self.doc.animation.frame_count());
                    self.apply_reading();
                }
                super::live::Polled::Tail(tail) => {
                    // The framing bounds stay those of the first frames: posing the take again
                    // as it grows would cost the viewer its frame rate, and the camera should
                    // not move while the take grows.
                    let grown = Arc::make_mut(&mut self.doc).grow(&tail);
                    if let Err(e) = grown {
                        self.messages.error = Some(format!("{}: {e}", self.doc.title));
                    }
                    self.transport.grow_grid(self.doc.animation.frame_count());
                    self.apply_reading();
                }
            }
        }
        let Some(feed) = &mut self.live else { return };
        if follow {
            let now = web_time::Instant::now();
            let last = self.transport.frame_count().saturating_sub(1) as f64;
            let at = if feed.receiving() {
                // The picture shows about one frame's work after now.
                let ahead =
                    std::time::Duration::from_secs_f64(self.viewport.stats.work().mean / 1e3);
                feed.playhead(now, ahead).map(|x| x.clamp(0.0, last))
            } else {
                Some(last)
            };
            if let Some(x) = at {
                self.transport.seek(x);
                feed.placed = Some(self.transport.position());
                if feed.receiving() {
                    feed.presented(self.transport.frame(), now);
                }
            }
        } else {
            feed.placed = None;
        }
        self.update_frame();
    }

    /// Remembers settings in `store` from now on: reads what it holds and applies it. Returns the
    /// warning to print (one line, `fbaview: ignoring settings PATH:LINE:COLUMN: …; starting with
    /// defaults`) when what it holds cannot be read; the viewer then starts with the defaults and
    /// the next save replaces it ([`super::settings::FileStore`] keeps the unreadable file aside).
    pub fn use_settings(&mut self, store: Box<dyn SettingsStore>) -> Option<String> {
        match self.remembered.use_store(store) {
            Ok(Some(s)) => {
                self.apply_settings(&s);
                None
            }
            Ok(None) => None,
            Err(e) => Some(format!(
                "fbaview: ignoring settings {e}; starting with defaults"
            )),
        }
    }

    /// The settings as they are now.
    pub fn settings(&self) -> Settings {
        let v = &self.viewport;
        Settings {
            window: self.remembered.window,
            inspector: super::settings::InspectorSettings {
                open: self.inspector.open,
                width: self.inspector.width,
                show_all_set: self.inspector.show_all_set,
                plotted: self.inspector.plotted.clone(),
            },
            camera: v.preset,
            overlays: v.view.overlays,
            labels: v.view.labels,
            fap_vectors: v.view.fap_vectors,
            follow: v.view.follow,
            antialiasing: v.antialiasing_chosen.then_some(v.view.antialiasing),
            recent: self.remembered.recent.clone(),
        }
    }

    /// Takes over `s`: camera preset (framed at the next layout), overlays, inspector layout,
    /// anti-aliasing when one was chosen, the window's geometry, the recent list.
    pub fn apply_settings(&mut self, s: &Settings) {
        self.remembered.window = s.window;
        self.inspector.open = s.inspector.open;
        self.inspector.width = s.inspector.width;
        self.inspector.show_all_set = s.inspector.show_all_set;
        self.inspector.plotted = s.inspector.plotted.clone();
        let v = &mut self.viewport;
        v.preset = s.camera;
        v.reframe();
        v.view.overlays = s.overlays;
        v.view.labels = s.labels;
        v.view.fap_vectors = s.fap_vectors;
        v.view.follow = s.follow;
        if let Some(a) = s.antialiasing {
            v.view.antialiasing = a;
            v.antialiasing_chosen = true;
        }
        self.remembered.recent = s.recent.clone();
        self.refresh_pose();
    }

    /// Saves the settings to the store given to [`App::use_settings`] (none: nothing to do). The
    /// window calls this when it closes; [`App::install`] when the recent list changed. A failure
    /// is returned and printed as one line on stderr (the first one of a session only).
    pub fn save_settings(&mut self) -> Result<(), SettingsError> {
        let settings = self.settings();
        self.remembered.save(&settings)
    }

    /// The conventions the document plays with: what its files point to, each track replaced
    /// where [`App::conventions`] names one.
    pub fn reading(&self) -> Reading {
        Reading::of(&self.doc.conventions, self.conventions)
    }

    /// Chooses the conventions per track (`None`: detected) and plays the document with them.
    pub fn set_conventions(&mut self, choice: Choice) {
        if choice == self.conventions {
            return;
        }
        self.conventions = choice;
        self.apply_reading();
        self.install_bounds();
        self.refresh_pose();
    }

    /// Plays the face as `mode` says (`--face`): the character is rebound, the pose redone.
    pub fn set_face_mode(
        &mut self,
        mode: crate::character::FaceMode,
    ) -> Result<(), crate::face::FaceError> {
        let Some(s) = &mut self.scene else {
            return Ok(());
        };
        if s.character.face_mode() == mode {
            return Ok(());
        }
        s.character = Arc::new((*s.character).clone().with_face_mode(mode)?);
        s.posed = s.character.new_posed();
        s.neutral_face = s.posed.clone();
        self.posed_for = None;
        self.refresh_pose();
        Ok(())
    }

    /// Rebinds the character when the reading changed (a new document or a new choice): the
    /// body rig is rebuilt, the avatar and its face rig kept.
    fn apply_reading(&mut self) {
        let reading = self.reading();
        let Some(s) = &mut self.scene else { return };
        if *s.character.reading() == reading {
            return;
        }
        s.character = Arc::new(s.character.reread(reading, None));
        s.posed = s.character.new_posed();
        s.neutral_face = s.posed.clone();
        self.posed_for = None;
    }

    /// What the whole-figure presets frame: the rest mesh and the posed joints of up to 100
    /// frames spread over the animation, so the camera stays put while it plays.
    fn install_bounds(&mut self) {
        let Some(s) = &mut self.scene else { return };
        let c = &s.character;
        let (mut lo, mut hi) = c.avatar.bounds();
        let n = self.doc.animation.frame_count();
        let step = n.div_ceil(100).max(1);
        let mut posed = c.new_posed();
        let pad = stage::flesh(&c.avatar);
        for i in (0..n).step_by(step as usize) {
            c.pose_into(&self.doc.animation.frame(i), &mut posed);
            let (l, h) = stage::joint_bounds(&posed, pad);
            lo = lo.min(l);
            hi = hi.max(h);
        }
        s.bounds = (lo, hi);
    }

    /// Recomposes the frame at the playhead and poses the character when it changed.
    pub fn update_frame(&mut self) {
        let key = (self.transport.frame(), self.lanes, self.doc_key());
        if self.posed_for == Some(key) {
            return;
        }
        self.posed_for = Some(key);
        self.frame = self.lanes.compose(&self.doc.animation, key.0);
        if let Some(s) = &mut self.scene {
            let before = stage::joint_bounds(&s.posed, 0.0);
            s.character.pose_into(&self.frame, &mut s.posed);
            if self.viewport.view.fap_vectors {
                s.character
                    .pose_into(&lanes::without_face(&self.frame), &mut s.neutral_face);
            }
            if self.viewport.view.follow {
                let after = stage::joint_bounds(&s.posed, 0.0);
                let centre = |b: (Vec3, Vec3)| (b.0 + b.1) * 0.5;
                let d = centre(after) - centre(before);
                if d.is_finite() {
                    self.viewport.orbit.target += d;
                }
            }
        }
    }

    /// Poses again on the next update (lanes or overlays changed).
    pub fn refresh_pose(&mut self) {
        self.posed_for = None;
        self.update_frame();
    }

    /// Applies a camera preset for a view of `aspect`.
    pub fn apply_preset(&mut self, preset: CameraPreset, aspect: f32) {
        self.viewport
            .apply_preset(preset, self.scene.as_ref(), aspect);
    }

    /// The whole frame: input, playback, panels.
    pub fn ui(&mut self, ui: &mut egui::Ui) {
        let ctx = ui.ctx().clone();
        let results = self.loader.poll();
        self.take_results(results);
        self.poll_live();
        let dropped: Vec<PathBuf> = ctx.input(|i| {
            i.raw
                .dropped_files
                .iter()
                .map(|f| f.path().to_path_buf())
                .filter(|p| !p.as_os_str().is_empty())
                .collect()
        });
        self.open(dropped);
        let handed = super::platform::take_opened();
        if !handed.is_empty() {
            self.open_bytes(handed);
        }
        self.handle_keys(&ctx);
        let dt = f64::from(ctx.input(|i| i.stable_dt));
        self.audio
            .advance(&mut self.transport, dt, self.doc.pcm.as_ref(), &self.lanes);
        self.update_frame();

        // Where the window clears to the panel colour, the panels leave their background to
        // the clear: on a software rasteriser every egui pixel costs (docs/PERFORMANCE.md).
        let frame = egui::Frame::side_top_panel(ui.style());
        let frame = if self.viewport.link.drawn_behind {
            frame.fill(egui::Color32::TRANSPARENT)
        } else {
            frame
        };
        egui::Panel::top("toolbar")
            .frame(frame)
            .show(ui, |ui| self.toolbar(ui));
        egui::Panel::bottom("timeline")
            .frame(frame)
            .resizable(false)
            .show(ui, |ui| self.transport_and_timeline(ui));
        if self.inspector.open {
            let panel = egui::Panel::right("inspector")
                .frame(frame)
                .default_size(self.inspector.width.unwrap_or(400.0).max(260.0))
                .min_size(260.0)
                .show(ui, |ui| self.inspector_ui(ui));
            self.inspector.width = Some(panel.response.rect.width());
        }
        egui::CentralPanel::no_frame().show(ui, |ui| self.viewport_ui(ui));

        if self.transport.playing {
            ctx.request_repaint();
        } else if let Some(feed) = self.live.as_ref().filter(|l| l.running()) {
            // Again when the take's next frame is due (while following), or to look at what
            // came.
            let next = feed
                .until_next_frame(web_time::Instant::now())
                .filter(|_| feed.follow && feed.receiving())
                .unwrap_or(super::live::STATUS_EVERY);
            ctx.request_repaint_after(next.min(super::live::STATUS_EVERY));
        } else if self.loading() {
            ctx.request_repaint_after(std::time::Duration::from_millis(50));
        }
    }

    /// The transport bar and below it the timeline (a lane changed: the frame is posed again).
    pub fn transport_and_timeline(&mut self, ui: &mut egui::Ui) {
        super::transport_bar::show(ui, &mut self.transport, self.live.as_mut());
        let changed = self.timeline.show(
            ui,
            Timeline {
                doc: &self.doc,
                transport: &mut self.transport,
                lanes: &mut self.lanes,
                audio: &mut self.audio,
            },
        );
        if changed {
            self.refresh_pose();
        }
    }

    /// The inspector: a choice of conventions re-reads the animation, clearing the selection
    /// clears it.
    pub fn inspector_ui(&mut self, ui: &mut egui::Ui) {
        let selection = self.selection.as_ref().map(|p| self.selection_params(p));
        let outcome = self.inspector.show(
            ui,
            Inspector {
                doc: &self.doc,
                doc_key: self.doc_key(),
                frame: &self.frame,
                conventions: self.conventions,
                character: self.scene.as_ref().map(|s| &*s.character),
                selection,
                lanes: &self.lanes,
                transport: &mut self.transport,
            },
        );
        if outcome.clear_selection {
            self.selection = None;
        }
        self.set_conventions(outcome.conventions);
    }

    /// What physical values need from the character and the conventions in effect.
    #[cfg(feature = "testing")]
    pub fn units(&self) -> super::inspector::Units {
        super::inspector::units(&self.reading(), self.scene.as_ref().map(|s| &*s.character))
    }

    /// Selects `pick` (or clears the selection) and plots the curves of its parameters that
    /// the animation sets; a selection whose parameters the animation never sets leaves the
    /// plot as it was.
    pub fn select(&mut self, pick: Option<Pick>) {
        if let Some(p) = &pick {
            let (faps, baps, _) = self.selection_params(p);
            let anim = &self.doc.animation;
            let face = anim.face.as_ref().map(|t| t.ever_set());
            let body = anim.body.as_ref().map(|t| t.ever_set());
            let set: Vec<Param> = faps
                .iter()
                .filter(|&&n| face.is_some_and(|m| m.get(usize::from(n) - 1)))
                .map(|&n| Param::Fap(n))
                .chain(
                    baps.iter()
                        .filter(|&&n| body.is_some_and(|m| m.get(usize::from(n) - 1)))
                        .map(|&n| Param::Bap(n)),
                )
                .collect();
            if !set.is_empty() {
                self.inspector.plotted = set;
            }
        }
        self.selection = pick;
    }

    /// The FAPs and BAPs of a picked joint or feature point, and its title.
    pub fn selection_params(&self, pick: &Pick) -> (Vec<u8>, Vec<u16>, String) {
        match pick {
            Pick::FeaturePoint(label) => {
                let faps = standard::fap::FAPS
                    .iter()
                    .filter(|d| {
                        d.feature_point == Some(label.as_str())
                            || d.feature_point_2 == Some(label.as_str())
                    })
                    .map(|d| d.number)
                    .collect();
                let desc =
                    standard::feature_points::feature_point(label).map_or("", |d| d.description);
                (faps, Vec::new(), format!("feature point {label} {desc}"))
            }
            Pick::Joint(k) => {
                let joint = self
                    .scene
                    .as_ref()
                    .and_then(|s| s.character.avatar.joints.get(*k));
                let hanim = joint.and_then(|j| j.hanim);
                // What turns the joint under the body's convention (VREng's old numbering turns
                // vc1 by 48-50), and for the root its translations too.
                let body = self.reading().pose_options();
                let baps = standard::bap::BAPS
                    .iter()
                    .map(|d| d.number)
                    .filter(|&n| match (body.meaning(n), hanim) {
                        (BapMeaning::Rotation { joint }, Some(h)) => joint == h,
                        (BapMeaning::Translation { .. }, Some(h)) => h == "HumanoidRoot",
                        _ => false,
                    })
                    .collect();
                let name = joint.map_or("?".to_string(), |j| j.name.clone());
                let title = match hanim {
                    Some(h) if h != name => format!("joint {name} ({h})"),
                    _ => format!("joint {name}"),
                };
                (Vec::new(), baps, title)
            }
        }
    }

    /// The 3D view: framed once per document, the camera moved by the pointer, a
    /// click selects what is under it; then its image, labels, overlay and messages.
    fn viewport_ui(&mut self, ui: &mut egui::Ui) {
        let rect = ui.available_rect_before_wrap();
        let doc = self.doc_key().0;
        let aspect = rect.width() / rect.height().max(1.0);
        self.viewport.frame_once(doc, self.scene.as_ref(), aspect);
        if let Some(pick) = self.viewport.input(ui, rect, self.scene.as_ref()) {
            self.select(pick);
        }
        let selection = self
            .selection
            .as_ref()
            .map(|p| (p, self.selection_params(p).2));
        self.viewport.paint(
            ui,
            rect,
            Viewport {
                scene: self.scene.as_ref(),
                selection,
                live: self.live.as_ref(),
                messages: &mut self.messages,
            },
        );
    }

    /// What is under `at` (points from the 3D view's corner) in a view of `size` points.
    #[cfg(feature = "testing")]
    pub fn pick_at(&self, at: egui::Vec2, size: egui::Vec2) -> Option<Pick> {
        self.viewport.pick_at(self.scene.as_ref(), at, size)
    }

    /// The toolbar, and what it asked for.
    fn toolbar(&mut self, ui: &mut egui::Ui) {
        let actions = super::toolbar::show(
            ui,
            Toolbar {
                title: &self.doc.title,
                loading: self.loading(),
                recent: &self.remembered.recent,
                preset: self.viewport.preset,
                view: &mut self.viewport.view,
                antialiasing_chosen: &mut self.viewport.antialiasing_chosen,
                inspector_open: &mut self.inspector.open,
                show_stats: &mut self.viewport.show_stats,
            },
        );
        let aspect = self.viewport.aspect();
        for action in actions {
            match action {
                ToolbarAction::Preset(preset) => self.apply_preset(preset, aspect),
                ToolbarAction::RefreshPose => self.refresh_pose(),
                ToolbarAction::Open(files) => self.open(files),
                ToolbarAction::ClearRecent => {
                    self.remembered.recent.clear();
                    let _ = self.save_settings();
                }
                ToolbarAction::PickFiles => super::platform::pick_files(),
            }
        }
    }

    /// Blender's animation-player keys (unless a text field has the keyboard): the transport's
    /// ([`transport_keys`]), then the view's and the window's.
    fn handle_keys(&mut self, ctx: &egui::Context) {
        if ctx.egui_wants_keyboard_input() {
            return;
        }
        transport_keys(ctx, &mut self.transport);
        let (f12, f3, wire, front, upper, side, face, reset, follow, quit) = ctx.input_mut(|i| {
            (
                i.consume_key(Modifiers::NONE, Key::F12),
                i.consume_key(Modifiers::NONE, Key::F3),
                i.consume_key(Modifiers::NONE, Key::W),
                i.consume_key(Modifiers::NONE, Key::Num1),
                i.consume_key(Modifiers::NONE, Key::Num2),
                i.consume_key(Modifiers::NONE, Key::Num3),
                i.consume_key(Modifiers::NONE, Key::F),
                i.consume_key(Modifiers::NONE, Key::R),
                i.consume_key(Modifiers::NONE, Key::C),
                i.consume_key(Modifiers::COMMAND, Key::Q),
            )
        });
        self.requests.screenshot |= f12;
        if f12 {
            // The window takes the picture after this frame, on the next one: ask for it (keys
            // pressed and released between two frames leave no further input to wake it).
            ctx.request_repaint();
        }
        self.requests.quit |= quit;
        self.viewport.show_stats ^= f3;
        self.viewport.view.overlays.wireframe ^= wire;
        self.viewport.view.follow ^= follow;
        let aspect = self.viewport.aspect();
        for (on, preset) in [
            (front, CameraPreset::Front),
            (upper, CameraPreset::Upper),
            (side, CameraPreset::Side),
            (face, CameraPreset::Face),
            (reset, self.viewport.preset),
        ] {
            if on {
                self.apply_preset(preset, aspect);
            }
        }
    }
}

/// What the tests read (the `testing` feature).
#[cfg(feature = "testing")]
impl App {
    /// The last load error shown (until dismissed or the next successful load).
    pub fn error(&self) -> Option<&str> {
        self.messages.error.as_deref()
    }

    /// The frame in effect at the playhead (after the lanes).
    pub fn frame(&self) -> &Frame {
        &self.frame
    }

    /// What the user picked in the 3D view.
    pub fn selection(&self) -> Option<&Pick> {
        self.selection.as_ref()
    }

    /// What the window will do after drawing this frame (F12, Ctrl+Q).
    pub fn requests(&self) -> Requests {
        self.requests
    }

    /// The live take being shown.
    pub fn live(&self) -> Option<&super::live::LiveFeed> {
        self.live.as_ref()
    }

    /// The conventions chosen per track over the detected ones.
    pub fn conventions(&self) -> Choice {
        self.conventions
    }

    /// The files opened last, most recent first.
    pub fn recent(&self) -> &super::settings::RecentFiles {
        &self.remembered.recent
    }
}

/// The transport's keys: Space (Ctrl+Shift+Space backwards), arrows, Home/End, L(oop), I/O
/// (range in/out), Alt+P (clear the range).
fn transport_keys(ctx: &egui::Context, t: &mut Transport) {
    let shift = Modifiers::SHIFT;
    let ctrl_shift = Modifiers::CTRL | Modifiers::SHIFT;
    ctx.input_mut(|i| {
        if i.consume_key(ctrl_shift, Key::Space) {
            t.reverse = true;
            t.toggle_play();
        }
        if i.consume_key(Modifiers::NONE, Key::Space) {
            if !t.playing {
                t.reverse = false;
            }
            t.toggle_play();
        }
        if i.consume_key(shift, Key::ArrowLeft) {
            t.go_start();
        }
        if i.consume_key(shift, Key::ArrowRight) {
            t.go_end();
        }
        if i.consume_key(Modifiers::NONE, Key::ArrowLeft) {
            t.step(-1);
        }
        if i.consume_key(Modifiers::NONE, Key::ArrowRight) {
            t.step(1);
        }
        if i.consume_key(Modifiers::NONE, Key::ArrowUp) {
            t.step(10);
        }
        if i.consume_key(Modifiers::NONE, Key::ArrowDown) {
            t.step(-10);
        }
        if i.consume_key(Modifiers::NONE, Key::Home) {
            t.go_start();
        }
        if i.consume_key(Modifiers::NONE, Key::End) {
            t.go_end();
        }
        if i.consume_key(Modifiers::NONE, Key::L) {
            t.looping = !t.looping;
        }
        if i.consume_key(Modifiers::NONE, Key::I) {
            t.set_range_in(t.frame());
        }
        if i.consume_key(Modifiers::NONE, Key::O) {
            t.set_range_out(t.frame());
        }
        if i.consume_key(Modifiers::ALT, Key::P) {
            t.clear_range();
        }
    });
}

/// An animation, sound or encoder parameter file (what a document is made of).
fn is_document_file(path: &Path) -> bool {
    path.extension().and_then(|e| e.to_str()).is_some_and(|e| {
        ["fap", "bap", "fba", "epf", "wav"]
            .iter()
            .any(|k| e.eq_ignore_ascii_case(k))
    })
}

//! The interactive viewer (issue #7): a winit window with egui panels around a 3D view drawn by
//! [`crate::render::SceneRenderer`].
//!
//! State and drawing are apart: [`App`] holds the document, transport, lanes, scene, audio,
//! camera, selection and messages, and one value per panel that owns the panel's own state
//! (`TimelinePanel`, `InspectorPanel`); it lays out the panels, giving each a narrow context of
//! what it shows (`Timeline`, `Inspector`, `Toolbar`, `ViewportInput`/`ViewportPaint`) and
//! acting on what the panel returns (`ToolbarAction`, `InspectorOutcome`), so no panel imports
//! `app` and the files of `ui` have no module cycle (a test below checks). Tests run it headless
//! through egui_kittest; `window` is the only part that needs a display (the winit event loop,
//! the surface, the 3D render into a texture, screenshots).
//!
//! Files: `app` (the model and the layout), `session` (what the panels share and none owns:
//! view options, anti-aliasing, plottable parameters, the scene), `transport` (playhead and playback),
//! `transport_bar`, `timeline`, `lanes` (enable/solo/offset per track), `inspector`,
//! `conventions` (the producer convention per track, chosen live), [`live`] (a live take
//! shown as it grows),
//! `curves`, `viewport` (the 3D view's egui side), `orbit` (the camera), `picking`,
//! `loading` (files off the UI thread), `gui_painter` (egui's triangles on wgpu), `presenter` (frames presented off the UI thread), `toolbar`, `stats` (F3), `render3d` (the 3D view
//! into a texture), `screenshot` (F12) (a paired `.wav` is read by `formats::wav`),
//! `settings` (what the viewer remembers between runs, issue #17),
//! `audio` (playback in sync: the audio clock drives the playhead), `audio_out` (ALSA,
//! loaded at run time), `window`.

mod app;
mod audio;
#[cfg(not(target_arch = "wasm32"))]
mod audio_alsa;
mod audio_out;
#[cfg(target_arch = "wasm32")]
mod audio_web;
mod conventions;
mod curves;
mod gui_painter;
mod inspector;
mod lanes;
pub mod live;
mod loading;
mod orbit;
#[cfg(target_arch = "wasm32")]
mod page;
mod picking;
mod platform;
mod presenter;
mod render3d;
mod screenshot;
mod session;
// The settings file (`FileStore`, the config directory) is the desktop's; a page keeps them in
// localStorage (`platform::web::LocalStore`).
#[cfg_attr(target_arch = "wasm32", allow(dead_code))]
mod settings;
mod stats;
mod timeline;
mod toolbar;
mod transport;
mod transport_bar;
mod viewport;
mod window;

// What `main` runs (`fbaview view`, `fbaview listen`: [`run`], [`WindowOptions`],
// [`Antialiasing`], [`live`]).
pub use render3d::Antialiasing;
#[cfg(not(target_arch = "wasm32"))]
pub use window::run;
pub use window::{ViewOptions as WindowOptions, WindowError};

// What the web build (`web/`) runs: the viewer in the page, and the files the page hands over.
#[cfg(target_arch = "wasm32")]
pub use {page::start as start_in_page, platform::web::hand_over};

// What the tests and benches drive (the `testing` feature, which the crate's dev-dependency on
// itself turns on): the viewer headless, its settings, its sound device, the GUI painter and the
// 3D view's readback.
#[cfg(feature = "testing")]
pub use {
    app::{App, CameraPreset},
    audio::{AudioPlayer, AudioSink},
    audio_out::AudioError,
    curves::Param,
    gui_painter::{GuiPainter, Screen},
    loading::{Document, LoadError},
    picking::Pick,
    render3d::MAX_REDUCTION_PX,
    screenshot::read_texture,
    settings::{FileStore, Settings, SettingsError, SettingsStore},
};

#[cfg(test)]
mod module_graph {
    //! No module cycles inside `src/ui` (issue #16): the graph of `super::X` and `crate::ui::X`
    //! references between the files of `src/ui`, and its strongly connected components.

    use std::collections::{BTreeMap, BTreeSet};

    /// The files of `src/ui` (but `mod.rs`) and the sibling modules each refers to.
    fn graph() -> BTreeMap<String, BTreeSet<String>> {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("src/ui");
        let mut files = BTreeMap::new();
        for entry in std::fs::read_dir(&dir).unwrap() {
            let path = entry.unwrap().path();
            let name = path.file_stem().unwrap().to_string_lossy().into_owned();
            if path.extension().is_some_and(|e| e == "rs") && name != "mod" {
                files.insert(name, std::fs::read_to_string(&path).unwrap());
            }
        }
        let names: BTreeSet<String> = files.keys().cloned().collect();
        files
            .iter()
            .map(|(name, text)| {
                // Comments are no references.
                let code: String = text
                    .lines()
                    .map(|l| l.split("//").next().unwrap_or(""))
                    .collect::<Vec<_>>()
                    .join("\n");
                let mut refs = BTreeSet::new();
                for prefix in ["super::", "crate::ui::"] {
                    for (at, _) in code.match_indices(prefix) {
                        for target in first_segments(&code[at + prefix.len()..]) {
                            if target != name && names.contains(target) {
                                refs.insert(target.to_string());
                            }
                        }
                    }
                }
                (name.clone(), refs)
            })
            .collect()
    }

    /// The first path segment after a `super::` (`x` of `x::Y`), or of each path in a group
    /// (`{x::Y, z}`, over several lines too).
    fn first_segments(rest: &str) -> Vec<&str> {
        let ident = |s: &str| -> usize {
            s.find(|c: char| !(c.is_alphanumeric() || c == '_'))
                .unwrap_or(s.len())
        };
        let Some(group) = rest.strip_prefix('{') else {
            return vec![&rest[..ident(rest)]];
        };
        let mut out = Vec::new();
        let (mut depth, mut start) = (0usize, 0usize);
        for (i, c) in group.char_indices() {
            match c {
                '{' => depth += 1,
                '}' if depth == 0 => {
                    let part = group[start..i].trim_start();
                    out.push(&part[..ident(part)]);
                    break;
                }
                '}' => depth -= 1,
                ',' if depth == 0 => {
                    let part = group[start..i].trim_start();
                    out.push(&part[..ident(part)]);
                    start = i + 1;
                }
                _ => {}
            }
        }
        out
    }

    /// The strongly connected components of more than one file (Tarjan's algorithm).
    fn cycles(graph: &BTreeMap<String, BTreeSet<String>>) -> Vec<Vec<String>> {
        struct State<'a> {
            graph: &'a BTreeMap<String, BTreeSet<String>>,
            index: BTreeMap<&'a str, usize>,
            low: BTreeMap<&'a str, usize>,
            stack: Vec<&'a str>,
            on_stack: BTreeSet<&'a str>,
            found: Vec<Vec<String>>,
        }
        fn visit<'a>(s: &mut State<'a>, v: &'a str) {
            let i = s.index.len();
            s.index.insert(v, i);
            s.low.insert(v, i);
            s.stack.push(v);
            s.on_stack.insert(v);
            for w in &s.graph[v] {
                let w = w.as_str();
                if !s.index.contains_key(w) {
                    visit(s, w);
                    let l = s.low[v].min(s.low[w]);
                    s.low.insert(v, l);
                } else if s.on_stack.contains(w) {
                    let l = s.low[v].min(s.index[w]);
                    s.low.insert(v, l);
                }
            }
            if s.low[v] == s.index[v] {
                let mut component = Vec::new();
                while let Some(w) = s.stack.pop() {
                    s.on_stack.remove(w);
                    component.push(w.to_string());
                    if w == v {
                        break;
                    }
                }
                if component.len() > 1 {
                    component.sort();
                    s.found.push(component);
                }
            }
        }
        let mut s = State {
            graph,
            index: BTreeMap::new(),
            low: BTreeMap::new(),
            stack: Vec::new(),
            on_stack: BTreeSet::new(),
            found: Vec::new(),
        };
        for v in graph.keys() {
            if !s.index.contains_key(v.as_str()) {
                visit(&mut s, v);
            }
        }
        s.found.sort();
        s.found
    }

    /// What the test reports: each component, and the two-way references in it.
    fn report(graph: &BTreeMap<String, BTreeSet<String>>) -> String {
        let mut out = String::new();
        for component in cycles(graph) {
            out += &format!("cycle among {}:", component.join(", "));
            for a in &component {
                for b in &graph[a] {
                    if a < b && graph[b].contains(a) {
                        out += &format!(" {a} <-> {b};");
                    }
                }
            }
            out += "\n";
        }
        out
    }

    #[test]
    fn reads_paths_and_groups() {
        assert_eq!(first_segments("app::App;"), ["app"]);
        assert_eq!(
            first_segments("{app::{App, Scene},\n    lanes, transport::Transport};"),
            ["app", "lanes", "transport"]
        );
    }

    #[test]
    fn finds_a_cycle() {
        let g: BTreeMap<String, BTreeSet<String>> = [
            ("a", vec!["b"]),
            ("b", vec!["c"]),
            ("c", vec!["a"]),
            ("d", vec!["a"]),
        ]
        .into_iter()
        .map(|(k, v)| (k.into(), v.into_iter().map(String::from).collect()))
        .collect();
        assert_eq!(cycles(&g), vec![vec!["a", "b", "c"]]);
    }

    #[test]
    fn no_cycles_among_ui_files() {
        let report = report(&graph());
        assert!(report.is_empty(), "module cycles in src/ui:\n{report}");
    }
}

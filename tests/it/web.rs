//! The viewer in a real browser (issue #18): `dist/` (built by `scripts/web`) served by
//! `fbaview::web_server` and opened in headless Chromium (WebGL2 on SwiftShader). The page
//! reaches its first frame; the avatar and the timeline are on screen; a `.fap` given through
//! the page's file input changes the document and the picture; a malformed file shows its error
//! while the animation on screen stays.
//!
//! `scripts/test` builds `dist/`, installs Debian's `chromium` and sets `FBAVIEW_WEB_TEST=1`,
//! which makes a missing `dist/` or browser a failure; a plain `cargo test` without them says
//! what it skipped.

use std::path::PathBuf;
use std::time::Duration;

use crate::common::cdp::{Browser, chromium};
use crate::common::sample;
use fbaview::render::Tolerance;

const WIDTH: u32 = 1280;
const HEIGHT: u32 = 720;

/// `dist/` and the browser, or why the test cannot run.
fn setup() -> Option<(PathBuf, String)> {
    let required = std::env::var_os("FBAVIEW_WEB_TEST").is_some();
    let dist = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("dist");
    let missing = if !dist.join("index.html").is_file() {
        Some(format!(
            "{}: no web build (run scripts/web)",
            dist.display()
        ))
    } else {
        None
    };
    let browser = chromium();
    let why = missing.or_else(|| {
        browser
            .is_none()
            .then(|| "no chromium (apt-get install chromium)".to_string())
    });
    match why {
        Some(why) if required => panic!("the browser test cannot run: {why}"),
        Some(why) => {
            eprintln!("web: skipped ({why}); scripts/test runs it");
            None
        }
        None => Some((dist, browser.unwrap())),
    }
}

/// Pixels of `img` inside `(x0, y0)..(x1, y1)` for which `keep` holds.
fn count(
    img: &image::RgbaImage,
    (x0, y0, x1, y1): (u32, u32, u32, u32),
    keep: impl Fn([u8; 3]) -> bool,
) -> usize {
    (y0..y1.min(img.height()))
        .flat_map(|y| (x0..x1.min(img.width())).map(move |x| (x, y)))
        .filter(|&(x, y)| {
            let p = img.get_pixel(x, y).0;
            keep([p[0], p[1], p[2]])
        })
        .count()
}

/// Skin-like: red above green above blue, clearly lit (the avatar's skin under the viewer's
/// lights; the background and panels are grey).
fn skin(p: [u8; 3]) -> bool {
    let [r, g, b] = p.map(i32::from);
    r > 90 && r - g > 12 && g - b > 4
}

/// Pixels that differ between two pictures of one size by more than 24 in a channel.
fn changed(a: &image::RgbaImage, b: &image::RgbaImage) -> usize {
    a.pixels()
        .zip(b.pixels())
        .filter(|(p, q)| (0..3).any(|c| p.0[c].abs_diff(q.0[c]) > 24))
        .count()
}

/// The first finished `.png` in `dir` (a download still being written ends in `.crdownload`).
fn wait_for_download(dir: &std::path::Path, timeout: Duration) -> Option<PathBuf> {
    let start = std::time::Instant::now();
    while start.elapsed() < timeout {
        let found = std::fs::read_dir(dir)
            .ok()?
            .filter_map(|e| e.ok().map(|e| e.path()))
            .find(|p| p.extension().is_some_and(|x| x == "png"));
        if found.is_some() {
            return found;
        }
        std::thread::sleep(Duration::from_millis(100));
    }
    None
}

/// `dist/` served and the page open in a browser started with `switches` at
/// `WIDTH`×`HEIGHT`, once it drew three frames; how long they took from navigation. The server
/// must live as long as the page is used.
fn open_page(
    dist: &std::path::Path,
    binary: &str,
    switches: &[&str],
) -> (fbaview::web_server::WebServer, Browser, Duration) {
    let server =
        fbaview::web_server::WebServer::start(dist, "127.0.0.1:0".parse().unwrap()).unwrap();
    let mut b = Browser::start_with(binary, WIDTH, HEIGHT, switches);
    b.navigate(&format!("http://{}/", server.addr()));
    let first = b
        .wait_for(
            "Number(document.body.dataset.frames || 0) >= 3",
            Duration::from_secs(120),
        )
        .unwrap_or_else(|| panic!("no frame; console:\n{}", b.console.join("\n")));
    (server, b, first)
}

/// A copy of `dist/` to add files to, served beside the page.
fn site_with_the_page(dist: &std::path::Path) -> tempfile::TempDir {
    let site = tempfile::tempdir().unwrap();
    for entry in std::fs::read_dir(dist).unwrap() {
        let p = entry.unwrap().path();
        if p.is_file() {
            std::fs::copy(&p, site.path().join(p.file_name().unwrap())).unwrap();
        }
    }
    site
}

/// The frames the page presented so far (`data-frames`).
fn frames(b: &mut Browser) -> u64 {
    b.body_data("frames")
        .and_then(|f| f.parse().ok())
        .unwrap_or(0)
}

#[test]
fn the_page_shows_the_avatar_and_opens_files_through_its_input() {
    let Some((dist, binary)) = setup() else {
        return;
    };
    let server =
        fbaview::web_server::WebServer::start(&dist, "127.0.0.1:0".parse().unwrap()).unwrap();
    let mut b = Browser::start(&binary, WIDTH, HEIGHT);
    b.navigate(&format!("http://{}/", server.addr()));
    let first = b
        .wait_for(
            "Number(document.body.dataset.frames || 0) >= 1",
            Duration::from_secs(120),
        )
        .unwrap_or_else(|| {
            let text = b.eval("document.body.innerText");
            panic!(
                "no frame within 120 s; the page says {text:?}; its console:\n{}",
                b.console.join("\n")
            )
        });
    eprintln!(
        "web: first frame {:.2} s after navigation",
        first.as_secs_f64()
    );
    // A few frames more, so that the layout settled (egui lays out twice at the start); a
    // pointer moving over the page asks for them as a user's would.
    for x in [400, 500, 600] {
        b.send(
            "Input.dispatchMouseEvent",
            serde_json::json!({"type": "mouseMoved", "x": x, "y": 300}),
        );
    }
    b.wait_for(
        "Number(document.body.dataset.frames || 0) >= 5",
        Duration::from_secs(60),
    );
    assert_eq!(b.body_data("title").as_deref(), Some("demo"));
    let demo_length = b.body_data("length");
    let out = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("target/web-out");
    std::fs::create_dir_all(&out).unwrap();
    let before = b.screenshot();
    before.save(out.join("demo.png")).unwrap();
    assert_eq!((before.width(), before.height()), (WIDTH, HEIGHT));
    // The avatar: skin in the 3D view (left of the inspector, above the timeline).
    let view = (0, 40, WIDTH * 2 / 3, HEIGHT - 200);
    let avatar = count(&before, view, skin);
    assert!(avatar > 2000, "{avatar} skin pixels in the 3D view");
    // The timeline: the bottom panel is egui's, lighter text on a dark panel, not the 3D
    // view's backdrop.
    let timeline = (0, HEIGHT - 120, WIDTH, HEIGHT);
    let text = count(&before, timeline, |p| p.iter().all(|&c| c > 150));
    assert!(
        text > 200,
        "{text} light (text) pixels in the timeline strip"
    );

    // Playing (a click on the transport bar's Play button, where the demo's layout puts it at
    // this size; the demo's voice starts through the Web Audio API after this first gesture):
    // the frame time while it plays, for docs/PERFORMANCE.md.
    let play_button = (113, HEIGHT - 115);
    assert_ne!(
        b.body_data("audio").as_deref(),
        Some("running, playing"),
        "no sound before the first gesture"
    );
    b.click(play_button);
    // The click is the gesture that lets the page's audio context run: the demo's voice plays.
    b.wait_for(
        "document.body.dataset.audio === 'running, playing'",
        Duration::from_secs(10),
    )
    .unwrap_or_else(|| {
        panic!(
            "the voice did not start: data-audio is {:?}; console:\n{}",
            b.body_data("audio"),
            b.console.join("\n")
        )
    });
    std::thread::sleep(Duration::from_millis(500));
    let (f0, t0) = (frames(&mut b), std::time::Instant::now());
    std::thread::sleep(Duration::from_secs(3));
    let (f1, t1) = (frames(&mut b), std::time::Instant::now());
    let played = f1.saturating_sub(f0);
    assert!(played >= 3, "{played} frames drawn in 3 s of playing");
    eprintln!(
        "web: playing, {played} frames in {:.2} s: {:.1} ms a frame",
        (t1 - t0).as_secs_f64(),
        (t1 - t0).as_secs_f64() * 1e3 / played as f64
    );
    b.click(play_button);
    b.wait_for(
        "document.body.dataset.audio === 'running, stopped'",
        Duration::from_secs(10),
    )
    .expect("pausing stops the voice");

    // F12: the frame as a PNG download.
    let downloads = tempfile::tempdir().unwrap();
    b.browser_call(
        "Browser.setDownloadBehavior",
        serde_json::json!({"behavior": "allow", "downloadPath": downloads.path()}),
    );
    for kind in ["keyDown", "keyUp"] {
        b.send(
            "Input.dispatchKeyEvent",
            serde_json::json!({"type": kind, "key": "F12", "code": "F12", "windowsVirtualKeyCode": 123}),
        );
    }
    let png = wait_for_download(downloads.path(), Duration::from_secs(30)).unwrap_or_else(|| {
        panic!(
            "F12 downloaded no PNG within 30 s; console:\n{}",
            b.console.join("\n")
        )
    });
    let shot = image::open(&png).unwrap().to_rgba8();
    shot.save(out.join("f12.png")).unwrap();
    assert!(
        shot.width() >= WIDTH / 2 && shot.height() >= HEIGHT / 2,
        "{:?}",
        shot.dimensions()
    );
    let skin_in_shot = count(&shot, (0, 0, shot.width(), shot.height()), skin);
    assert!(
        skin_in_shot > 2000,
        "{skin_in_shot} skin pixels in the F12 PNG"
    );

    // A .fap through the file input: a new document, a new picture.
    b.set_files("#files", &[sample("xface_anger.fap")]);
    b.wait_for(
        "document.body.dataset.title === 'xface_anger'",
        Duration::from_secs(60),
    )
    .unwrap_or_else(|| {
        let error = b.body_data("error");
        panic!(
            "the .fap did not open: {error:?}; console:\n{}",
            b.console.join("\n")
        )
    });
    assert_eq!(b.body_data("error").as_deref(), Some(""));
    let length = b.body_data("length");
    assert_ne!(length, demo_length, "the frame counter changed");
    // The frames the new document asked for (reframing, its first pose).
    let drawn = frames(&mut b);
    b.wait_for(
        &format!("Number(document.body.dataset.frames) >= {}", drawn + 2),
        Duration::from_secs(2),
    );
    let after = b.screenshot();
    after.save(out.join("fap.png")).unwrap();
    let moved = changed(&before, &after);
    assert!(moved > 500, "{moved} pixels changed after opening the file");

    // A malformed file: its error in the page, the animation on screen stays.
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("broken.fap");
    std::fs::write(&bad, "2.1 broken 25 3\n1 1 1\n").unwrap();
    b.set_files("#files", &[bad]);
    b.wait_for(
        "(document.body.dataset.error || '').length > 0",
        Duration::from_secs(30),
    )
    .expect("the malformed file's error reaches the page");
    let error = b.body_data("error").unwrap();
    assert!(error.contains("broken.fap"), "{error}");
    assert_eq!(b.body_data("title").as_deref(), Some("xface_anger"));
    assert_eq!(b.body_data("length"), length);
    let shown = b.screenshot();
    shown.save(out.join("bad-file.png")).unwrap();
    let avatar = count(&shown, view, skin);
    assert!(avatar > 2000, "{avatar} skin pixels after the bad file");
}

/// `?src=FILE` opens a file served beside the page (a link to an animation); a `src` on another
/// origin is refused in the page.
#[test]
fn a_src_parameter_opens_a_file_beside_the_page() {
    let Some((dist, binary)) = setup() else {
        return;
    };
    // The page's files and a sample, served together.
    let site = site_with_the_page(&dist);
    std::fs::copy(sample("xface_test.fap"), site.path().join("xface_test.fap")).unwrap();
    let server =
        fbaview::web_server::WebServer::start(site.path(), "127.0.0.1:0".parse().unwrap()).unwrap();
    let mut b = Browser::start(&binary, 960, 540);
    b.navigate(&format!("http://{}/?src=xface_test.fap", server.addr()));
    b.wait_for(
        "document.body.dataset.title === 'xface_test'",
        Duration::from_secs(120),
    )
    .unwrap_or_else(|| {
        let error = b.body_data("error");
        panic!(
            "?src= did not open the file: {error:?}; console:\n{}",
            b.console.join("\n")
        )
    });
    assert_eq!(b.body_data("error").as_deref(), Some(""));
    b.navigate(&format!(
        "http://{}/?src=http://example.invalid/x.fap",
        server.addr()
    ));
    b.wait_for(
        "(document.body.dataset.error || '').includes('must name a file on this site')",
        Duration::from_secs(120),
    )
    .expect("a src on another origin is refused");
}

/// The files that show `scene` in `fbaview render FILES --frame N`: its sample, or a one-frame
/// `.fap` / `.bap` written from the frame's values (none for the neutral pose); and `N`.
fn scene_files(scene: &crate::golden::Scene) -> (Vec<(String, Vec<u8>)>, u64) {
    use fbaview::anim::{Animation, ParamMask, TrackBuilder, TrackKind};
    if let Some((file, i)) = scene.sample {
        return (
            vec![(file.to_string(), std::fs::read(sample(file)).unwrap())],
            i,
        );
    }
    let f = &scene.frame;
    let mut face_mask: Vec<usize> = (2..f.faps.len()).filter(|&i| f.faps[i] != 0.0).collect();
    let mut face_values: Vec<f32> = Vec::new();
    if f.expression != Default::default() {
        face_mask.insert(0, 1);
        face_values.extend(f.expression.to_slots());
    }
    if f.viseme != Default::default() {
        face_mask.insert(0, 0);
        face_values.splice(0..0, f.viseme.to_slots());
    }
    face_values.extend(face_mask.iter().filter(|&&i| i >= 2).map(|&i| f.faps[i]));
    let body_mask: Vec<usize> = (0..f.baps.len()).filter(|&i| f.baps[i] != 0.0).collect();
    let body_values: Vec<f32> = body_mask.iter().map(|&i| f.baps[i]).collect();
    let mut files = Vec::new();
    for (kind, mask, values) in [
        (TrackKind::Face, face_mask, face_values),
        (TrackKind::Body, body_mask, body_values),
    ] {
        if mask.is_empty() {
            continue;
        }
        let mut track = TrackBuilder::new(kind, 25.0);
        track
            .push(0, ParamMask::from_indices(&mask), &values)
            .unwrap();
        let face = kind == TrackKind::Face;
        let track = Some(track.finish());
        let anim = Animation {
            name: scene.name.clone(),
            face: if face { track.clone() } else { None },
            body: if face { None } else { track },
        };
        let mut bytes = Vec::new();
        let name = if face {
            fbaview::formats::fap::write_fap(&anim, &mut bytes).unwrap();
            format!("{}.fap", scene.name)
        } else {
            fbaview::formats::bap::write_bap(&anim, &mut bytes).unwrap();
            format!("{}.bap", scene.name)
        };
        files.push((name, bytes));
    }
    (files, 0)
}

/// `render --overlays`'s spelling of `o`.
fn overlay_names(o: fbaview::stage::Overlays) -> String {
    let names: Vec<&str> = [
        (o.skeleton, "skeleton"),
        (o.joints, "joints"),
        (o.feature_points, "feature-points"),
        (o.grid, "grid"),
        (o.wireframe, "wireframe"),
    ]
    .into_iter()
    .filter_map(|(on, n)| on.then_some(n))
    .collect();
    if names.is_empty() {
        "none".into()
    } else {
        names.join(",")
    }
}

/// How closely a page's render of `scene` must match its golden: within
/// [`Tolerance::across_rasterisers`] (±16 levels, one pixel aside, 0.05 % of pixels beyond).
/// Scenes with overlay lines and points or the wireframe differ more (0.14–0.46 % of pixels
/// beyond, 2026-12-24): the overlays' antialiased edges come out a level band apart on the two
/// rasterisers all along their length, so those scenes may differ on 0.5 % of pixels
/// (`docs/GRAPHICS.md` §9).
fn tolerance_for(scene: &crate::golden::Scene) -> Tolerance {
    let o = scene.overlays;
    if o.skeleton || o.joints || o.feature_points || o.wireframe {
        Tolerance {
            max_differing_fraction: 0.005,
            ..Tolerance::across_rasterisers()
        }
    } else {
        Tolerance::across_rasterisers()
    }
}

/// The goldens' scenes rendered in the page (`render_still`: the offscreen renderer of
/// `fbaview render`, on WebGL2 in SwiftShader) match the native goldens (lavapipe) within
/// [`tolerance_for`] the scene. Each page render is kept in `target/golden-out/web/`, with a
/// diff image where it differs.
#[test]
fn the_goldens_scenes_render_in_the_page_as_on_the_desktop() {
    let Some((dist, binary)) = setup() else {
        return;
    };
    let failures = golden_failures(&dist, &binary, &[], "web");
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// The switches that give headless Chromium a WebGPU adapter on SwiftShader's Vulkan whose
/// canvas reaches the page's screenshots (with `Vulkan` alone the adapter draws, but the
/// screenshot stays white).
const WEBGPU: [&str; 3] = [
    "--enable-unsafe-webgpu",
    "--enable-features=Vulkan,WebGPUService",
    "--use-vulkan=swiftshader",
];

/// Where the browser has WebGPU, the page draws through it (WebGL2 otherwise): the viewer's
/// first frame with the avatar and the timeline, and the goldens' scenes as on WebGL2.
#[test]
fn the_page_draws_with_webgpu_where_the_browser_has_it() {
    let Some((dist, binary)) = setup() else {
        return;
    };
    let (_server, mut b, first) = open_page(&dist, &binary, &WEBGPU);
    eprintln!(
        "web (WebGPU): 3 frames {:.2} s after navigation",
        first.as_secs_f64()
    );
    let drawing = b
        .console
        .iter()
        .find(|l| l.starts_with("fbaview: drawing with"))
        .cloned()
        .unwrap_or_default();
    assert!(drawing.contains("BrowserWebGpu"), "{drawing}");
    let errors: Vec<&String> = b
        .console
        .iter()
        .filter(|l| l.contains("GPU error") || l.contains("panicked"))
        .collect();
    assert!(errors.is_empty(), "{errors:?}");
    let shot = b.screenshot();
    let out = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("target/web-out");
    std::fs::create_dir_all(&out).unwrap();
    shot.save(out.join("webgpu.png")).unwrap();
    let avatar = count(&shot, (0, 40, WIDTH * 2 / 3, HEIGHT - 200), skin);
    assert!(
        avatar > 2000,
        "{avatar} skin pixels in the 3D view on WebGPU"
    );
    let text = count(&shot, (0, HEIGHT - 120, WIDTH, HEIGHT), |p| {
        p.iter().all(|&c| c > 150)
    });
    assert!(
        text > 200,
        "{text} light (text) pixels in the timeline strip"
    );
    drop(b);
    let failures = golden_failures(&dist, &binary, &WEBGPU, "webgpu");
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// Renders every golden scene in a page of a browser started with `switches`, compares each
/// with its golden ([`tolerance_for`]) and keeps the renders in `target/golden-out/<dir>/`;
/// the scenes that differ, with their diff images.
fn golden_failures(
    dist: &std::path::Path,
    binary: &str,
    switches: &[&str],
    dir: &str,
) -> Vec<String> {
    use clap::ValueEnum;
    let scenes: Vec<crate::golden::Scene> = [
        crate::golden::neutral_scenes(),
        crate::golden::preset_scenes(),
        crate::golden::bap_scenes(),
        crate::golden::sample_scenes(),
    ]
    .into_iter()
    .flatten()
    .collect();
    // The page and every scene's files, served together.
    let site = site_with_the_page(dist);
    let requests: Vec<(Vec<String>, u64)> = scenes
        .iter()
        .map(|s| {
            let (files, frame) = scene_files(s);
            for (name, bytes) in &files {
                std::fs::write(site.path().join(name), bytes).unwrap();
            }
            (files.into_iter().map(|(n, _)| n).collect(), frame)
        })
        .collect();
    let server =
        fbaview::web_server::WebServer::start(site.path(), "127.0.0.1:0".parse().unwrap()).unwrap();
    let mut b = Browser::start_with(binary, 640, 480, switches);
    b.navigate(&format!("http://{}/", server.addr()));
    // The viewer's first frame first: its device is open, the stills' comes second.
    b.wait_for(
        "typeof window.fbaview === 'object' && Number(document.body.dataset.frames || 0) >= 1",
        Duration::from_secs(120),
    )
    .unwrap_or_else(|| panic!("the page did not start; console:\n{}", b.console.join("\n")));
    let out = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("target/golden-out")
        .join(dir);
    std::fs::create_dir_all(&out).unwrap();
    let mut failures = Vec::new();
    for (scene, (names, frame)) in scenes.iter().zip(&requests) {
        let camera = scene.camera.to_possible_value().unwrap();
        let expression = format!(
            "window.fbaview.still({}, {frame}, {:?}, {:?}, 320, 240)",
            serde_json::json!(names),
            camera.get_name(),
            overlay_names(scene.overlays),
        );
        let png = b.eval_async(&expression);
        let png = crate::common::cdp::base64_decode(png.as_str().expect("a base64 PNG"));
        let image = image::load_from_memory(&png).unwrap().to_rgba8();
        image.save(out.join(format!("{}.png", scene.name))).unwrap();
        let golden = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
            .join("tests/golden")
            .join(format!("{}.png", scene.name));
        let expected = image::open(&golden).unwrap().to_rgba8();
        let cmp = fbaview::render::compare(&image, &expected, tolerance_for(scene)).unwrap();
        eprintln!("{dir}: {}: {}", scene.name, cmp.summary());
        if !cmp.passed() {
            let diff = out.join(format!("{}.diff.png", scene.name));
            fbaview::render::write_diff(&cmp, &diff).unwrap();
            failures.push(format!(
                "{}: {} ({})",
                scene.name,
                cmp.summary(),
                diff.display()
            ));
        }
    }
    let drawn = b
        .console
        .iter()
        .find(|l| l.starts_with("fbaview: stills drawn with"))
        .cloned()
        .unwrap_or_default();
    eprintln!("{dir}: {drawn}");
    let backend = if switches.is_empty() {
        "Gl"
    } else {
        "BrowserWebGpu"
    };
    if !drawn.contains(backend) {
        failures.push(format!(
            "the stills were not drawn with {backend}: {drawn:?}"
        ));
    }
    failures
}

/// The `.gltf` JSON and `.bin` buffer of a `.glb` (its two chunks), the JSON's buffer pointing
/// at `bin_name`: a model whose buffer is a file beside it.
pub(crate) fn split_glb(glb: &[u8], bin_name: &str) -> (Vec<u8>, Vec<u8>) {
    let chunk = |at: usize| {
        let len = u32::from_le_bytes(glb[at..at + 4].try_into().unwrap()) as usize;
        (&glb[at + 8..at + 8 + len], at + 8 + len)
    };
    let (json, next) = chunk(12);
    let (bin, _) = chunk(next);
    let mut doc: serde_json::Value = serde_json::from_slice(json).unwrap();
    doc["buffers"][0]["uri"] = serde_json::json!(bin_name);
    (serde_json::to_vec(&doc).unwrap(), bin.to_vec())
}

/// Models open through the page's file input (`.glb`, `.vrm`, and a `.gltf` with its `.bin`):
/// the animation plays on them instead of the default avatar; a broken model shows its error
/// and the model on screen stays.
#[test]
fn models_open_through_the_page() {
    let Some((dist, binary)) = setup() else {
        return;
    };
    let (_server, mut b, _) = open_page(&dist, &binary, &[]);
    let view = (0, 40, WIDTH * 2 / 3, HEIGHT - 200);
    // The picture once the page drew a few frames after `change`.
    let settle = |b: &mut Browser| {
        let n = frames(b);
        b.wait_for(
            &format!("Number(document.body.dataset.frames) >= {}", n + 3),
            Duration::from_secs(10),
        );
        b.screenshot()
    };
    let avatar = settle(&mut b);
    let skin_before = count(&avatar, view, skin);
    assert!(
        skin_before > 2000,
        "{skin_before} skin pixels on the default avatar"
    );

    let dir = tempfile::tempdir().unwrap();
    let glb = crate::avatar::mixamo_a_pose_glb(1.0);
    let (gltf, bin) = split_glb(&glb, "arm.bin");
    let out = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("target/web-out");
    std::fs::create_dir_all(&out).unwrap();
    let mut files: Vec<(&str, Vec<PathBuf>)> = Vec::new();
    for (name, bytes) in [
        ("arm.glb", &glb),
        ("arm.vrm", &glb),
        ("arm.gltf", &gltf),
        ("arm.bin", &bin),
    ] {
        std::fs::write(dir.path().join(name), bytes).unwrap();
    }
    let p = |n: &str| dir.path().join(n);
    files.push(("glb", vec![p("arm.glb")]));
    files.push(("vrm", vec![p("arm.vrm")]));
    files.push(("gltf", vec![p("arm.gltf"), p("arm.bin")]));
    for (kind, paths) in &files {
        // Back to the default avatar between models is not possible from the page; each model
        // replaces the one before, so check each against the default avatar's picture.
        b.eval("document.body.dataset.error = 'pending'");
        b.set_files("#files", paths);
        b.wait_for(
            "document.body.dataset.error !== 'pending'",
            Duration::from_secs(30),
        )
        .expect("the page answers the model");
        assert_eq!(
            b.body_data("error").as_deref(),
            Some(""),
            "the .{kind} model opened"
        );
        let shown = settle(&mut b);
        shown.save(out.join(format!("model-{kind}.png"))).unwrap();
        let skin_after = count(&shown, view, skin);
        assert!(
            skin_after * 10 < skin_before,
            ".{kind}: {skin_after} skin pixels, {skin_before} on the default avatar"
        );
        assert!(
            changed(&avatar, &shown) > 2000,
            ".{kind}: the picture changed"
        );
        assert_eq!(
            b.body_data("title").as_deref(),
            Some("demo"),
            "the demo plays on"
        );
    }
    // A .gltf without its buffer: the error names what is missing; the model stays.
    b.set_files("#files", &[p("arm.gltf")]);
    b.wait_for(
        "(document.body.dataset.error || '').length > 0",
        Duration::from_secs(30),
    )
    .expect("the missing buffer's error reaches the page");
    let error = b.body_data("error").unwrap();
    assert!(error.contains("arm.bin"), "{error}");
    let after = settle(&mut b);
    after.save(out.join("model-missing-buffer.png")).unwrap();
    let skin_after = count(&after, view, skin);
    assert!(
        skin_after * 10 < skin_before,
        "{skin_after} skin pixels: the model before stays"
    );
}

/// A click on the avatar picks (in a page too: the picking BVH is built without the clock
/// `std::time` lacks there) and the page draws on; the toolbar's "Open…" opens the page's file
/// picker.
#[test]
fn picking_and_the_toolbars_open_work_in_the_page() {
    let Some((dist, binary)) = setup() else {
        return;
    };
    let (_server, mut b, _) = open_page(&dist, &binary, &[]);
    // The chest of the avatar in the upper-body framing at this size.
    b.click((380, 300));
    let n = frames(&mut b);
    b.wait_for(
        &format!("Number(document.body.dataset.frames) >= {}", n + 3),
        Duration::from_secs(20),
    )
    .unwrap_or_else(|| {
        panic!(
            "the page stopped drawing; console:\n{}",
            b.console.join("\n")
        )
    });
    let panics: Vec<&String> = b
        .console
        .iter()
        .filter(|l| l.contains("panicked"))
        .collect();
    assert!(panics.is_empty(), "{panics:?}");
    let picked = b.screenshot();
    let out = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("target/web-out");
    std::fs::create_dir_all(&out).unwrap();
    picked.save(out.join("picked.png")).unwrap();

    // "Open…" clicks the hidden file input (the picker itself is the browser's; the test
    // stops it there).
    b.eval(
        "window.__picked = 0; document.getElementById('files').addEventListener('click', \
         (e) => { window.__picked += 1; e.preventDefault(); }); 1",
    );
    b.click(OPEN_BUTTON);
    b.wait_for("window.__picked === 1", Duration::from_secs(10))
        .expect("Open… opens the file picker");
}

/// Where the toolbar's "Open…" is at 1280×720 (after the title and the Recent menu).
const OPEN_BUTTON: (u32, u32) = (200, 12);

/// Files dropped on the page open as on the desktop: read together, `x.fap` and `x.bap` pair
/// into one document (face and body).
#[test]
fn dropped_files_open_and_pair() {
    let Some((dist, binary)) = setup() else {
        return;
    };
    let (_server, mut b, _) = open_page(&dist, &binary, &[]);
    let dir = tempfile::tempdir().unwrap();
    let (fap, bap) = (dir.path().join("x.fap"), dir.path().join("x.bap"));
    std::fs::copy(sample("xface_anger.fap"), &fap).unwrap();
    std::fs::copy(sample("clap.bap"), &bap).unwrap();
    let files: Vec<String> = [&fap, &bap]
        .iter()
        .map(|p| std::fs::canonicalize(p).unwrap().display().to_string())
        .collect();
    let data = serde_json::json!({"items": [], "files": files, "dragOperationsMask": 1});
    for kind in ["dragEnter", "dragOver", "drop"] {
        b.send(
            "Input.dispatchDragEvent",
            serde_json::json!({"type": kind, "x": 500, "y": 300, "data": data}),
        );
    }
    b.wait_for(
        "document.body.dataset.title === 'x'",
        Duration::from_secs(30),
    )
    .unwrap_or_else(|| {
        panic!(
            "the drop did not open x: title {:?}, error {:?}",
            b.body_data("title"),
            b.body_data("error")
        )
    });
    assert_eq!(b.body_data("error").as_deref(), Some(""));
    // One document with both tracks: as long as the longer of the two.
    let face = crate::common::load("xface_anger.fap")
        .animation
        .frame_count();
    let body = crate::common::load("clap.bap").animation.frame_count();
    let length: u64 = b.body_data("length").unwrap().parse().unwrap();
    assert_eq!(length, face.max(body), "face {face}, body {body} frames");
}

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
    let click = |b: &mut Browser, (x, y): (u32, u32)| {
        for kind in ["mousePressed", "mouseReleased"] {
            b.send(
                "Input.dispatchMouseEvent",
                serde_json::json!({"type": kind, "x": x, "y": y, "button": "left", "clickCount": 1}),
            );
        }
    };
    let play_button = (113, HEIGHT - 115);
    click(&mut b, play_button);
    let frames_now = |b: &mut Browser| -> u64 {
        b.body_data("frames")
            .and_then(|f| f.parse().ok())
            .unwrap_or(0)
    };
    std::thread::sleep(Duration::from_millis(500));
    let (f0, t0) = (frames_now(&mut b), std::time::Instant::now());
    std::thread::sleep(Duration::from_secs(3));
    let (f1, t1) = (frames_now(&mut b), std::time::Instant::now());
    let played = f1.saturating_sub(f0);
    assert!(played >= 3, "{played} frames drawn in 3 s of playing");
    eprintln!(
        "web: playing, {played} frames in {:.2} s: {:.1} ms a frame",
        (t1 - t0).as_secs_f64(),
        (t1 - t0).as_secs_f64() * 1e3 / played as f64
    );
    click(&mut b, play_button);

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
    let frames: u64 = b
        .body_data("frames")
        .and_then(|f| f.parse().ok())
        .unwrap_or(0);
    b.wait_for(
        &format!("Number(document.body.dataset.frames) >= {}", frames + 2),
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
    let site = tempfile::tempdir().unwrap();
    for entry in std::fs::read_dir(&dist).unwrap() {
        let p = entry.unwrap().path();
        if p.is_file() {
            std::fs::copy(&p, site.path().join(p.file_name().unwrap())).unwrap();
        }
    }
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

//! What differs between the desktop and a browser (issue #18), behind one small seam so that the
//! panels, the timeline, the inspector and the 3D view are the same code on both: where log lines
//! go, where a screenshot is kept, what the page is told about drawn frames, and files opened as
//! bytes (a browser has no paths: the page's file input and drops hand over names and bytes).

use std::path::Path;

/// Writes one line of the viewer's log: stderr on the desktop, the browser's console in a page.
pub fn log(line: &str) {
    #[cfg(not(target_arch = "wasm32"))]
    eprintln!("{line}");
    #[cfg(target_arch = "wasm32")]
    web_sys::console::log_1(&line.into());
}

/// Keeps a screenshot: written to `path` on the desktop, offered as a download named after
/// `path`'s file name in a page. Returns where it went, or why it could not be kept.
pub fn keep_png(img: &image::RgbaImage, path: &Path) -> Result<String, String> {
    #[cfg(not(target_arch = "wasm32"))]
    {
        img.save(path)
            .map_err(|e| format!("{}: {e}", path.display()))?;
        Ok(path.display().to_string())
    }
    #[cfg(target_arch = "wasm32")]
    {
        let name = path
            .file_name()
            .map_or("fbaview.png".into(), |n| n.to_string_lossy().into_owned());
        let mut png = Vec::new();
        img.write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png)
            .map_err(|e| e.to_string())?;
        web::download(&name, &png, "image/png").map_err(|e| format!("{e:?}"))?;
        Ok(format!("{name} (downloaded)"))
    }
}

/// Whether the toolbar offers "Open…" ([`pick_files`]): in a page, which has a file picker; the
/// desktop opens files from the command line, a drop or the Recent menu.
pub const PICKS_FILES: bool = cfg!(target_arch = "wasm32");

/// Opens the page's file picker (its hidden `#files` input, whose files the page hands over);
/// nothing on the desktop. Browsers open a picker only shortly after a user gesture, which the
/// click on "Open…" is.
pub fn pick_files() {
    #[cfg(target_arch = "wasm32")]
    if let Some(input) = web_sys::window()
        .and_then(|w| w.document())
        .and_then(|d| d.get_element_by_id("files"))
        .and_then(|e| wasm_bindgen::JsCast::dyn_into::<web_sys::HtmlElement>(e).ok())
    {
        input.click();
    }
}

/// The screenshot `shot`, once read back: the desktop waits for it at once; a page, which
/// cannot block on its GPU, asks again on each frame until it is there (`None` until then).
pub fn screenshot_ready(
    shot: &super::screenshot::PendingShot,
    gpu: &crate::render::Gpu,
) -> Option<Result<image::RgbaImage, crate::render::RenderError>> {
    #[cfg(not(target_arch = "wasm32"))]
    return Some(shot.wait(gpu));
    #[cfg(target_arch = "wasm32")]
    shot.try_take(gpu)
}

/// Tells the page how many frames were presented and what is shown: `data-frames`,
/// `data-title` (the document's title) and `data-length` (its frames) on its body, what the
/// browser tests read; nothing on the desktop.
#[cfg_attr(not(target_arch = "wasm32"), allow(unused_variables))]
pub fn frame_presented(frames: u64, title: &str, length: u64) {
    #[cfg(target_arch = "wasm32")]
    {
        web::set_body_data("frames", &frames.to_string());
        web::set_body_data("title", title);
        web::set_body_data("length", &length.to_string());
    }
}

/// Files the page handed over since the last call, as names and bytes (always none on the
/// desktop, where files are opened by path).
pub fn take_opened() -> Vec<(String, Vec<u8>)> {
    #[cfg(target_arch = "wasm32")]
    return web::OPENED.with(|o| std::mem::take(&mut *o.borrow_mut()));
    #[cfg(not(target_arch = "wasm32"))]
    Vec::new()
}

/// Tells the page what went wrong with the files it handed over, or that they opened
/// (`data-error` on its body: empty when the last files opened); nothing on the desktop.
#[cfg_attr(not(target_arch = "wasm32"), allow(unused_variables))]
pub fn opened(outcome: Result<(), &str>) {
    #[cfg(target_arch = "wasm32")]
    web::set_body_data("error", outcome.err().unwrap_or(""));
}

/// The page's side of the seam.
#[cfg(target_arch = "wasm32")]
pub mod web {
    use std::cell::RefCell;

    use wasm_bindgen::JsValue;

    thread_local! {
        /// Files handed over by the page, not yet taken by the viewer.
        pub(super) static OPENED: RefCell<Vec<(String, Vec<u8>)>> = const { RefCell::new(Vec::new()) };
        /// Asks the window for a frame (set once the window is open).
        static WAKE: RefCell<Option<Box<dyn Fn()>>> = const { RefCell::new(None) };
    }

    /// Queues files the page read together (its file input, a drop, `?src=`), paired as on the
    /// desktop and taken by the viewer at its next frame, which this asks for.
    pub fn hand_over(files: Vec<(String, Vec<u8>)>) {
        OPENED.with(|o| o.borrow_mut().extend(files));
        WAKE.with(|w| {
            if let Some(wake) = &*w.borrow() {
                wake();
            }
        });
    }

    /// What [`hand_over`] calls to have the files taken (the window's redraw request).
    pub fn set_waker(wake: impl Fn() + 'static) {
        WAKE.with(|w| *w.borrow_mut() = Some(Box::new(wake)));
    }

    /// Sets `data-KEY` on the page's body.
    pub fn set_body_data(key: &str, value: &str) {
        if let Some(body) = web_sys::window()
            .and_then(|w| w.document())
            .and_then(|d| d.body())
        {
            let _ = body.set_attribute(&format!("data-{key}"), value);
        }
    }

    /// Offers `bytes` as a download named `name`.
    pub fn download(name: &str, bytes: &[u8], mime: &str) -> Result<(), JsValue> {
        let document = web_sys::window()
            .and_then(|w| w.document())
            .ok_or_else(|| JsValue::from_str("no document"))?;
        let parts = js_sys::Array::of1(&js_sys::Uint8Array::from(bytes));
        let options = web_sys::BlobPropertyBag::new();
        options.set_type(mime);
        let blob = web_sys::Blob::new_with_u8_array_sequence_and_options(&parts, &options)?;
        let url = web_sys::Url::create_object_url_with_blob(&blob)?;
        let a: web_sys::HtmlAnchorElement =
            wasm_bindgen::JsCast::dyn_into(document.create_element("a")?)?;
        a.set_href(&url);
        a.set_download(name);
        a.click();
        web_sys::Url::revoke_object_url(&url)
    }

    /// Settings kept in the browser's `localStorage` under `fbaview.settings` (issue #17's
    /// settings, as the desktop's `settings.json`).
    pub struct LocalStore;

    /// The `localStorage` key.
    const KEY: &str = "fbaview.settings";

    fn storage() -> Result<web_sys::Storage, crate::ui::settings::SettingsError> {
        web_sys::window()
            .and_then(|w| w.local_storage().ok().flatten())
            .ok_or_else(|| crate::ui::settings::SettingsError::Io {
                path: KEY.into(),
                reason: "the browser gives no localStorage".into(),
            })
    }

    impl crate::ui::settings::SettingsStore for LocalStore {
        fn load(
            &mut self,
        ) -> Result<Option<crate::ui::settings::Settings>, crate::ui::settings::SettingsError>
        {
            let Some(text) = storage()?.get_item(KEY).ok().flatten() else {
                return Ok(None);
            };
            crate::ui::settings::Settings::from_json(text.as_bytes())
                .map(|s| Some(s.sanitized()))
                .map_err(|e| crate::ui::settings::SettingsError::Parse {
                    path: KEY.into(),
                    at: e,
                })
        }

        fn save(
            &mut self,
            settings: &crate::ui::settings::Settings,
        ) -> Result<(), crate::ui::settings::SettingsError> {
            storage()?.set_item(KEY, &settings.to_json()).map_err(|e| {
                crate::ui::settings::SettingsError::Io {
                    path: KEY.into(),
                    reason: format!("{e:?}"),
                }
            })
        }
    }
}

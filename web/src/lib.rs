//! fbaview in a web page (issue #18): the viewer of the desktop, started on the page's canvas,
//! with the files the page reads handed over as bytes. `web/index.html` is the page;
//! `scripts/web` builds both into `dist/`.

#[cfg(target_arch = "wasm32")]
mod page {
    use wasm_bindgen::prelude::*;

    /// Runs when the module loads: the viewer starts on the default avatar and the demo.
    #[wasm_bindgen(start)]
    pub fn start() -> Result<(), JsValue> {
        fbaview::ui::start_in_page().map_err(|e| JsValue::from_str(&e.to_string()))
    }

    /// Opens files the page read together (the file input, a drop, `?src=`): `names[i]` names
    /// `contents[i]`. They pair by base name as on the desktop (`x.fap` + `x.wav`).
    #[wasm_bindgen]
    pub fn open_files(names: Vec<String>, contents: Vec<js_sys::Uint8Array>) {
        let files = names
            .into_iter()
            .zip(contents)
            .map(|(n, c)| (n, c.to_vec()))
            .collect();
        fbaview::ui::hand_over(files);
    }

    /// Renders `frame` of the files (none: the neutral pose) as `fbaview render FILES --frame N
    /// --camera C --overlays O --size WxH` does, on the page's GPU, and resolves to the PNG's
    /// bytes (the browser test compares them with the goldens).
    #[wasm_bindgen]
    pub async fn render_still(
        names: Vec<String>,
        contents: Vec<js_sys::Uint8Array>,
        frame: u32,
        camera: String,
        overlays: String,
        width: u32,
        height: u32,
    ) -> Result<js_sys::Uint8Array, JsValue> {
        let files: Vec<(String, Vec<u8>)> = names
            .into_iter()
            .zip(contents)
            .map(|(n, c)| (n, c.to_vec()))
            .collect();
        let png = fbaview::page_render::still_png(fbaview::page_render::StillRequest {
            files: &files,
            frame: u64::from(frame),
            camera: &camera,
            overlays: &overlays,
            size: (width, height),
        })
        .await
        .map_err(|e| JsValue::from_str(&e.to_string()))?;
        Ok(js_sys::Uint8Array::from(png.as_slice()))
    }
}

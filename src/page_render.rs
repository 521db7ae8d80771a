//! `fbaview render` in a web page (issue #18): one frame of the files the page hands over,
//! rendered offscreen on the browser's GPU (WebGL2 on an `OffscreenCanvas`) exactly as the
//! desktop's `fbaview render FILES --frame N --camera C --overlays O` renders it, and returned
//! as PNG bytes. The browser test renders the goldens' scenes through it and compares them with
//! `tests/golden/`.

use std::path::Path;

use crate::character::Character;
use crate::convention;
use crate::load::{self, LoadOptions};
use crate::render::{Gpu, RenderError};
use crate::render_job::{Still, View};
use crate::stage::{CameraPreset, Overlays};

/// Why a still could not be rendered in the page.
#[derive(Debug, thiserror::Error)]
pub enum PageRenderError {
    /// A camera name `render --camera` does not know.
    #[error("unknown camera {0:?} (front, upper, side, three-quarter, face or follow)")]
    Camera(String),
    /// An overlay list `render --overlays` would refuse.
    #[error("{0}")]
    Overlays(String),
    /// A file the page handed over did not load.
    #[error(transparent)]
    Load(#[from] load::LoadError),
    /// The default avatar did not load.
    #[error(transparent)]
    Avatar(#[from] crate::avatar::AvatarError),
    /// The `OffscreenCanvas` or its device.
    #[error("{0}")]
    Canvas(String),
    /// Rendering or reading back.
    #[error(transparent)]
    Render(#[from] RenderError),
    /// The request (a frame past the end).
    #[error(transparent)]
    Job(#[from] crate::render_job::RenderJobError),
    /// Encoding the PNG.
    #[error("encoding the PNG: {0}")]
    Png(String),
}

/// What to render: `frame` of `files` (names and bytes; none: the neutral pose) at
/// `width × height`, from `camera` with `overlays` (the names of `render`'s options).
pub struct StillRequest<'a> {
    /// The files, as the page read them.
    pub files: &'a [(String, Vec<u8>)],
    /// The frame on the animation's grid.
    pub frame: u64,
    /// `render --camera`.
    pub camera: &'a str,
    /// `render --overlays`.
    pub overlays: &'a str,
    /// Image size in pixels.
    pub size: (u32, u32),
}

/// Renders `request` on the default avatar, under the conventions detected from the files, and
/// encodes it as a PNG. Awaits the browser between polls of the GPU (a page cannot block).
pub async fn still_png(request: StillRequest<'_>) -> Result<Vec<u8>, PageRenderError> {
    use clap::ValueEnum;
    let camera = CameraPreset::from_str(request.camera, true)
        .map_err(|_| PageRenderError::Camera(request.camera.to_string()))?;
    let overlays = Overlays::parse(request.overlays).map_err(PageRenderError::Overlays)?;
    let loaded = request
        .files
        .iter()
        .map(|(name, bytes)| load::load_bytes(Path::new(name), bytes, &LoadOptions::default()))
        .collect::<Result<Vec<_>, _>>()?;
    let reading = convention::detect_files(&loaded, None);
    let pose = reading.pose_options();
    let avatar = crate::avatar::Avatar::default_avatar()?;
    let character = Character::with_reading(avatar, reading, Some(pose));
    let anim = if loaded.is_empty() {
        None
    } else {
        Some(load::combine(&loaded)?)
    };
    let gpu = offscreen_gpu().await?;
    let still = Still::submit(
        &gpu,
        &character,
        anim.as_ref(),
        request.frame,
        request.size,
        View { camera, overlays },
    )?;
    let image = loop {
        if let Some(image) = still.try_image() {
            break image?;
        }
        next_turn().await;
    };
    let mut png = Vec::new();
    image::DynamicImage::ImageRgba8(image)
        .write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png)
        .map_err(|e| PageRenderError::Png(e.to_string()))?;
    Ok(png)
}

thread_local! {
    /// The device of the first still, kept for the next ones: a page has a handful of WebGL
    /// contexts before the browser drops its oldest (the viewer's own).
    static GPU: std::cell::RefCell<Option<Gpu>> = const { std::cell::RefCell::new(None) };
}

/// The page's offscreen device, opened on the first call (WebGL2 needs a canvas even to
/// render offscreen; the renderer's own targets set the image size).
async fn offscreen_gpu() -> Result<Gpu, PageRenderError> {
    if let Some(gpu) = GPU.with_borrow(Clone::clone) {
        return Ok(gpu);
    }
    let gpu = open_offscreen_gpu().await?;
    web_sys::console::log_1(&format!("fbaview: stills drawn with {}", gpu.describe()).into());
    GPU.set(Some(gpu.clone()));
    Ok(gpu)
}

/// A device on a 1×1 `OffscreenCanvas` (it only gives the context; the renderer draws into
/// targets of its own size).
async fn open_offscreen_gpu() -> Result<Gpu, PageRenderError> {
    let canvas = web_sys::OffscreenCanvas::new(1, 1)
        .map_err(|e| PageRenderError::Canvas(format!("an OffscreenCanvas: {e:?}")))?;
    let instance = crate::render::gpu::page_instance().await;
    let surface = instance
        .create_surface(wgpu::SurfaceTarget::OffscreenCanvas(canvas))
        .map_err(|e| PageRenderError::Canvas(format!("its WebGL2 context: {e}")))?;
    Ok(Gpu::for_canvas(instance, &surface).await?)
}

/// Resolves on the browser's next turn of its event loop (a zero-delay timeout), so that the
/// GPU's work and its callbacks run.
async fn next_turn() {
    let promise = js_sys::Promise::new(&mut |resolve, _| {
        if let Some(window) = web_sys::window() {
            let _ = window.set_timeout_with_callback_and_timeout_and_arguments_0(&resolve, 1);
        }
    });
    let _ = wasm_bindgen_futures::JsFuture::from(promise).await;
}

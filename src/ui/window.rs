//! The window: a winit 0.30 [`ApplicationHandler`] driving egui-winit for input and our
//! [`GuiPainter`] for drawing, with the 3D view rendered by [`ViewportRenderer`] into a texture first
//! (`docs/GRAPHICS.md` §4.1). Everything the viewer knows lives in [`App`]; this file only moves
//! events in and pixels out, and tells the app where the window is so that it is remembered
//! (issue #17).

use std::path::PathBuf;
use std::sync::Arc;
use std::time::Duration;

use web_time::Instant;

use winit::application::ApplicationHandler;
use winit::event::WindowEvent;
use winit::event_loop::{ActiveEventLoop, ControlFlow, EventLoop};
use winit::window::{Window, WindowId};

use super::app::App;
use super::gui_painter::{GuiPainter, Screen};
use super::presenter::Presenter;
use super::render3d::{Antialiasing, Placement, ViewState, ViewportRenderer};
use super::screenshot;
use crate::render::Gpu;
use crate::render::targets::texture_2d;

/// How the viewer starts.
#[derive(Debug, Clone, Default)]
pub struct ViewOptions {
    /// Files to open (the bundled demo when empty).
    pub files: Vec<PathBuf>,
    /// Window size in logical pixels.
    pub size: Option<(u32, u32)>,
    /// Start playing.
    pub play: bool,
    /// Start at this frame.
    pub frame: Option<u64>,
    /// Start in the Every-frame mode (one animation frame per drawn frame).
    pub every_frame: bool,
    /// Overlays to switch on (`render --overlays` syntax).
    pub overlays: Option<crate::stage::Overlays>,
    /// Show the frame-time overlay.
    pub stats: bool,
    /// The camera preset to start with.
    pub camera: Option<super::app::CameraPreset>,
    /// Show the FAP displacement vectors.
    pub fap_vectors: bool,
    /// Close after this many frames, printing the frame-time statistics.
    pub exit_after_frames: Option<u64>,
    /// Write a screenshot here when closing after `exit_after_frames`.
    pub screenshot: Option<PathBuf>,
    /// Anti-aliasing of the 3D view (default: chosen for the adapter).
    pub antialiasing: Option<Antialiasing>,
    /// Show a live take as it arrives (`view --listen`, `fbaview listen`; issue #15).
    pub listen: Option<super::live::LiveSpec>,
    /// Read every file with this producer convention (`--convention`; default: detected).
    pub convention: Option<crate::convention::ConventionId>,
    /// How the face plays (`--face`; `docs/AVATAR.md`, "Face binding kinds").
    pub face: crate::character::FaceMode,
    /// Neither read nor write the remembered settings (`--no-settings`; issue #17). Otherwise
    /// they come from [`super::settings::FileStore::from_env`], and the options above win over
    /// them.
    pub no_settings: bool,
}

/// Why the viewer window could not be shown or drawn (one line).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum WindowError {
    /// No event loop (no display): winit's words.
    #[error("cannot open a window: {0}")]
    Open(String),
    /// The event loop stopped with an error: winit's words.
    #[error("the event loop failed: {0}")]
    EventLoop(String),
    /// The window could not be created: winit's words.
    #[error("cannot create the window: {0}")]
    Create(String),
    /// No surface to draw into: wgpu's words.
    #[error("cannot draw into the window: {0}")]
    Surface(String),
    /// No GPU adapter or device, or the 3D view's renderer could not be made: why.
    #[error("{0}")]
    Gpu(String),
    /// The surface offers no format to draw in.
    #[error("the window surface offers no format")]
    NoFormat,
}

/// What wakes the event loop besides the platform's events.
pub(crate) enum Wake {
    /// In a browser: the device for the window's canvas, opened asynchronously (the page's
    /// event loop must run meanwhile).
    #[cfg(target_arch = "wasm32")]
    Gpu(Result<(wgpu::Surface<'static>, Gpu), WindowError>),
}

/// Opens the viewer window and runs until it is closed.
#[cfg(not(target_arch = "wasm32"))]
pub fn run(options: ViewOptions) -> Result<(), WindowError> {
    let event_loop = EventLoop::<Wake>::with_user_event()
        .build()
        .map_err(|e| WindowError::Open(e.to_string()))?;
    let mut app = App::demo();
    if !options.no_settings {
        match super::settings::FileStore::from_env() {
            Some(store) => {
                if let Some(warning) = app.use_settings(Box::new(store)) {
                    eprintln!("{warning}");
                }
            }
            None => eprintln!(
                "fbaview: no settings directory (set HOME, XDG_CONFIG_HOME or {}); settings are not remembered",
                super::settings::CONFIG_DIR_VAR
            ),
        }
    }
    prepare(&mut app, &options);
    let mut handler = Handler::new(options, app);
    event_loop
        .run_app(&mut handler)
        .map_err(|e| WindowError::EventLoop(e.to_string()))?;
    match handler.error {
        Some(e) => Err(e),
        None => Ok(()),
    }
}

/// Starts the viewer in the page (a web build): the window is a canvas appended to the page's
/// body, and the browser runs the event loop from here on.
#[cfg(target_arch = "wasm32")]
pub fn start_in_page(mut app: App, options: ViewOptions) -> Result<(), WindowError> {
    use winit::platform::web::EventLoopExtWebSys;
    let event_loop = EventLoop::<Wake>::with_user_event()
        .build()
        .map_err(|e| WindowError::Open(e.to_string()))?;
    prepare(&mut app, &options);
    let mut handler = Handler::new(options, app);
    handler.proxy = Some(event_loop.create_proxy());
    event_loop.spawn_app(handler);
    Ok(())
}

/// Applies the options that override the remembered settings: the conventions, a live take,
/// the files to open, overlays, frame, stats, camera, FAP vectors, anti-aliasing, play mode.
fn prepare(app: &mut App, options: &ViewOptions) {
    app.set_conventions(crate::convention::Choice::both(options.convention));
    if let Err(e) = app.set_face_mode(options.face) {
        eprintln!("fbaview: --face: {e}; the face plays by its feature points");
    }
    if let Some(spec) = options.listen.clone() {
        app.listen(super::live::LiveFeed::start(spec));
    }
    if !options.files.is_empty() {
        // A new document clears the plot: the remembered parameters stay plotted on it.
        let plotted = app.inspector.plotted.clone();
        app.open(options.files.clone());
        // Start on the files rather than flashing the demo: wait briefly for the load.
        app.wait_for_loads(Duration::from_secs(20));
        app.inspector.plotted = plotted;
    }
    if let Some(o) = options.overlays {
        app.viewport.view.overlays = o;
    }
    if let Some(f) = options.frame {
        app.transport.seek(f as f64);
    }
    app.viewport.show_stats = options.stats;
    if let Some(c) = options.camera {
        app.viewport.preset = c;
    }
    app.viewport.view.fap_vectors |= options.fap_vectors;
    if let Some(a) = options.antialiasing {
        app.viewport.view.antialiasing = a;
        app.viewport.antialiasing_chosen = true;
    }
    if options.every_frame {
        app.transport.mode = super::transport::PlayMode::EveryFrame;
    }
    app.refresh_pose();
    app.transport.playing = options.play;
}

struct Handler {
    options: ViewOptions,
    app: App,
    window: Option<WindowState>,
    error: Option<WindowError>,
    frames: u64,
    last_start: Option<Instant>,
    /// The window was destroyed from outside (not closed through the window manager): it can no
    /// longer be asked for its geometry.
    destroyed: bool,
    /// The title bar as last set: `fbaview — <the document's title>`.
    title: String,
    /// A screenshot (F12, `--screenshot`) being read back, and where it goes.
    shot: Option<(screenshot::PendingShot, PathBuf)>,
    /// In a browser: where the device opened for the canvas is sent ([`Wake::Gpu`]).
    #[cfg(target_arch = "wasm32")]
    proxy: Option<winit::event_loop::EventLoopProxy<Wake>>,
    /// In a browser: the window whose device is being opened.
    #[cfg(target_arch = "wasm32")]
    opening: Option<Arc<Window>>,
}

impl Handler {
    fn new(options: ViewOptions, app: App) -> Self {
        Handler {
            options,
            app,
            window: None,
            error: None,
            frames: 0,
            last_start: None,
            destroyed: false,
            title: String::new(),
            shot: None,
            #[cfg(target_arch = "wasm32")]
            proxy: None,
            #[cfg(target_arch = "wasm32")]
            opening: None,
        }
    }
}

/// The window's title for a document: the program first (window lists and the smoke test find
/// it by that), then what is open, as desktop viewers show it.
fn window_title(document: &str) -> String {
    if document.is_empty() {
        "fbaview".to_owned()
    } else {
        format!("fbaview — {document}")
    }
}

struct WindowState {
    /// Presents finished frames off the UI thread. First, so that it is dropped first: a
    /// frame in flight is presented before the surface goes.
    presenter: Presenter,
    window: Arc<Window>,
    surface: wgpu::Surface<'static>,
    config: wgpu::SurfaceConfiguration,
    gpu: Gpu,
    egui_state: egui_winit::State,
    painter: GuiPainter,
    viewport: ViewportRenderer,
    /// Summed time of layout (with tessellation), the wait for the last present + surface
    /// acquire, 3D encode, submit.
    phases: [Duration; 4],
    /// The frame is drawn here and copied to the surface (when the surface allows copies).
    offscreen: Option<Offscreen>,
    copy_to_surface: bool,
    /// The adapter's default [`Antialiasing`], given to the app when the window opens.
    antialiasing: Antialiasing,
}

/// The offscreen frame of one window size.
struct Offscreen {
    texture: wgpu::Texture,
    view: wgpu::TextureView,
    size: (u32, u32),
}

impl Offscreen {
    fn new(device: &wgpu::Device, format: wgpu::TextureFormat, size: (u32, u32)) -> Self {
        let texture = texture_2d(
            device,
            "window frame",
            size,
            1,
            format,
            wgpu::TextureUsages::RENDER_ATTACHMENT
                | wgpu::TextureUsages::COPY_SRC
                | wgpu::TextureUsages::COPY_DST,
        );
        let view = texture.create_view(&wgpu::TextureViewDescriptor::default());
        Offscreen {
            texture,
            view,
            size,
        }
    }
}

/// Where the window opens: its inner size in logical pixels, its outer position in physical
/// ones (`None`: where the platform puts it), maximised or not.
struct Geometry {
    size: (u32, u32),
    position: Option<winit::dpi::PhysicalPosition<i32>>,
    maximized: bool,
}

impl Geometry {
    /// `--size` over the remembered size over 1280×720; the remembered position when enough of
    /// the window would be on a monitor there (a monitor unplugged since: the platform's choice).
    fn new(event_loop: &ActiveEventLoop, options: &ViewOptions, app: &App) -> Geometry {
        let remembered = app.remembered.window;
        let size = options
            .size
            .or(remembered
                .size
                .filter(|s| s.is_sensible())
                .map(|s| (s.width, s.height)))
            .unwrap_or((1280, 720));
        let position = remembered.position.filter(|p| {
            let monitors: Vec<_> = event_loop.available_monitors().collect();
            // At least 64×16 pixels of the window's top strip (where it is grabbed) on a monitor.
            let (w, h) = (i64::from(size.0), 32i64);
            let (x, y) = (i64::from(p.x), i64::from(p.y));
            monitors.is_empty()
                || monitors.iter().any(|m| {
                    let (mp, ms) = (m.position(), m.size());
                    let (mx, my) = (i64::from(mp.x), i64::from(mp.y));
                    let (mw, mh) = (i64::from(ms.width), i64::from(ms.height));
                    let overlap_x = (x + w).min(mx + mw) - x.max(mx);
                    let overlap_y = (y + h).min(my + mh) - y.max(my);
                    overlap_x >= 64 && overlap_y >= 16
                })
        });
        Geometry {
            size,
            position: position.map(|p| winit::dpi::PhysicalPosition::new(p.x, p.y)),
            maximized: remembered.maximized && options.size.is_none(),
        }
    }
}

/// Tells `app` the window's size and position, to be remembered (issue #17). A maximised or
/// fullscreen window keeps the size and position from before.
fn remember_geometry(window: &Window, app: &mut App) {
    let maximized = window.is_maximized();
    app.remembered.window.maximized = maximized;
    if maximized || window.fullscreen().is_some() || window.is_minimized() == Some(true) {
        return;
    }
    let size = window.inner_size().to_logical::<f64>(window.scale_factor());
    let size = super::settings::WindowSize {
        width: size.width.round() as u32,
        height: size.height.round() as u32,
    };
    if size.is_sensible() {
        app.remembered.window.size = Some(size);
    }
    // Wayland does not say where a window is: the position stays as it was.
    if let Ok(p) = window.outer_position() {
        app.remembered.window.position = Some(super::settings::WindowPosition { x: p.x, y: p.y });
    }
}

/// The surface's configuration for the window's size: a format without sRGB encoding (egui
/// blends in gamma space), and whether frames are drawn offscreen and copied in (true where the
/// surface takes copies: software swapchain images can be slow to read back, and egui blends,
/// that is reads, a lot).
fn surface_config(
    surface: &wgpu::Surface<'_>,
    gpu: &Gpu,
    inner: winit::dpi::PhysicalSize<u32>,
) -> Result<(wgpu::SurfaceConfiguration, bool), WindowError> {
    let caps = surface.get_capabilities(gpu.adapter());
    let format = caps
        .formats
        .iter()
        .copied()
        .find(|f| !f.is_srgb())
        .or_else(|| caps.formats.first().copied())
        .ok_or(WindowError::NoFormat)?;
    let copy_to_surface = caps.usages.contains(wgpu::TextureUsages::COPY_DST);
    let config = wgpu::SurfaceConfiguration {
        usage: if copy_to_surface {
            wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_DST
        } else {
            wgpu::TextureUsages::RENDER_ATTACHMENT
        },
        format,
        width: inner.width.max(1),
        height: inner.height.max(1),
        present_mode: wgpu::PresentMode::AutoVsync,
        desired_maximum_frame_latency: 2,
        alpha_mode: caps
            .alpha_modes
            .first()
            .copied()
            .unwrap_or(wgpu::CompositeAlphaMode::Auto),
        view_formats: vec![],
        color_space: wgpu::SurfaceColorSpace::Auto,
    };
    Ok((config, copy_to_surface))
}

/// Opens the window (in a browser: a canvas appended to the page's body, sized by the page).
fn open_window(
    event_loop: &ActiveEventLoop,
    geometry: &Geometry,
) -> Result<Arc<Window>, WindowError> {
    let size = geometry.size;
    let mut attrs = Window::default_attributes()
        .with_title("fbaview")
        .with_maximized(geometry.maximized);
    // In a page the canvas takes the size its style gives it (the whole page, `web/index.html`).
    #[cfg(not(target_arch = "wasm32"))]
    {
        attrs = attrs.with_inner_size(winit::dpi::LogicalSize::new(size.0, size.1));
    }
    #[cfg(target_arch = "wasm32")]
    {
        use winit::platform::web::WindowAttributesExtWebSys;
        let _ = size;
        attrs = attrs.with_append(true);
    }
    if let Some(p) = geometry.position {
        attrs = attrs.with_position(p);
    }
    event_loop
        .create_window(attrs)
        .map(Arc::new)
        .map_err(|e| WindowError::Create(e.to_string()))
}

/// The window's surface and a device that draws into it.
#[cfg(not(target_arch = "wasm32"))]
fn surface_and_gpu(
    event_loop: &ActiveEventLoop,
    window: &Arc<Window>,
) -> Result<(wgpu::Surface<'static>, Gpu), WindowError> {
    let desc = crate::render::gpu::instance_descriptor()
        .with_display_handle(Box::new(event_loop.owned_display_handle()));
    let instance = wgpu::Instance::new(desc);
    let surface = instance
        .create_surface(window.clone())
        .map_err(|e| WindowError::Surface(e.to_string()))?;
    let gpu = Gpu::new(instance, Some(&surface)).map_err(|e| WindowError::Gpu(e.to_string()))?;
    Ok((surface, gpu))
}

/// The canvas's surface and a device for it, opened as the browser answers.
#[cfg(target_arch = "wasm32")]
async fn surface_and_gpu_in_page(
    window: Arc<Window>,
) -> Result<(wgpu::Surface<'static>, Gpu), WindowError> {
    let instance = crate::render::gpu::page_instance().await;
    let surface = instance
        .create_surface(window)
        .map_err(|e| WindowError::Surface(e.to_string()))?;
    let gpu = Gpu::for_canvas(instance, &surface)
        .await
        .map_err(|e| WindowError::Gpu(e.to_string()))?;
    Ok((surface, gpu))
}

impl WindowState {
    /// The window's state once it has a surface and a device: the surface configured, egui's
    /// input state, the painters, the presenter.
    fn with_gpu(
        window: Arc<Window>,
        surface: wgpu::Surface<'static>,
        gpu: Gpu,
        app: &App,
    ) -> Result<Self, WindowError> {
        let (config, copy_to_surface) = surface_config(&surface, &gpu, window.inner_size())?;
        let format = config.format;
        surface.configure(gpu.device(), &config);
        let ctx = egui::Context::default();
        let egui_state = egui_winit::State::new(
            ctx,
            egui::ViewportId::ROOT,
            &window,
            Some(window.scale_factor() as f32),
            None,
            Some(gpu.device().limits().max_texture_dimension_2d as usize),
        );
        let painter = GuiPainter::new(gpu.device(), format);
        let character = app.scene.as_ref().map(|s| s.character.as_ref());
        let placement = if copy_to_surface {
            Placement::Frame(format)
        } else {
            Placement::Egui
        };
        let viewport = ViewportRenderer::new(&gpu, character, placement)
            .map_err(|e| WindowError::Gpu(e.to_string()))?;
        let antialiasing = Antialiasing::for_adapter(gpu.adapter().get_info().device_type);
        let presenter = Presenter::new(gpu.queue());
        super::platform::log(&format!(
            "fbaview: drawing with {} (surface {format:?}, {})",
            gpu.describe(),
            if copy_to_surface {
                "copied from an offscreen frame"
            } else {
                "drawn directly"
            }
        ));
        Ok(WindowState {
            window,
            surface,
            config,
            gpu,
            egui_state,
            painter,
            viewport,
            presenter,
            phases: [Duration::ZERO; 4],
            offscreen: None,
            copy_to_surface,
            antialiasing,
        })
    }

    fn resize(&mut self, width: u32, height: u32) {
        if width > 0 && height > 0 {
            self.config.width = width;
            self.config.height = height;
            self.presenter.wait();
            self.surface.configure(self.gpu.device(), &self.config);
        }
    }

    /// Lays out, renders and presents one frame; returns how long until the next one is
    /// needed (`None`: only on input) and the screenshot if one was asked for.
    ///
    /// With an offscreen frame the whole UI is submitted before the surface is acquired: the
    /// [`Presenter`] may still be presenting the previous frame meanwhile, and the rasteriser
    /// starts on this one. Only the copy into the surface image waits for that present.
    fn frame(&mut self, app: &mut App, screenshot: bool) -> Result<FrameOutcome, WindowError> {
        let t0 = Instant::now();
        let (ctx, pass) = self.lay_out(app);
        let UiPass {
            jobs,
            screen,
            repaint,
            mut textures,
        } = pass;
        let t_ui = t0.elapsed();
        let (device, queue) = (self.gpu.device().clone(), self.gpu.queue().clone());
        let size = (self.config.width, self.config.height);
        if self.copy_to_surface && self.offscreen.as_ref().is_none_or(|o| o.size != size) {
            self.offscreen = Some(Offscreen::new(&device, self.config.format, size));
        }
        let offscreen = self.offscreen.as_ref().filter(|_| self.copy_to_surface);

        // Drawn directly: the surface image is the target, so it is acquired first.
        let mut t_acquire = Duration::ZERO;
        let mut direct = None;
        if offscreen.is_none() {
            let t = Instant::now();
            direct = acquire(&mut self.presenter, &self.surface, &device, &self.config);
            t_acquire = t.elapsed();
            if direct.is_none() {
                // Drained, as egui wants (`docs/GRAPHICS.md` §4, pitfall 2).
                set_textures(&mut self.painter, &device, &queue, &mut textures);
                free_textures(&mut self.painter, &mut textures);
                return Ok(FrameOutcome::again(None));
            }
        }
        let surface_view = direct.as_ref().map(|f| {
            f.texture
                .create_view(&wgpu::TextureViewDescriptor::default())
        });
        let Some(view) = offscreen.map(|o| &o.view).or(surface_view.as_ref()) else {
            return Ok(FrameOutcome::again(None));
        };
        let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
            label: Some("window frame"),
        });
        set_textures(&mut self.painter, &device, &queue, &mut textures);
        if offscreen.is_some() {
            // Cleared to the panels' colour first (they leave their background to it), the 3D
            // view copied in, then egui draws over both.
            clear_to(&mut encoder, view, ctx.global_style().visuals.panel_fill);
        }
        let t2 = Instant::now();
        let moving = view_is_moving(&ctx, app);
        render_view(
            &mut self.viewport,
            &mut self.painter,
            app,
            &mut encoder,
            offscreen.map(|o| &o.texture),
            moving,
        );
        let t_scene = t2.elapsed();
        self.painter.prepare(&device, &queue, &jobs, screen);
        paint_gui(&mut self.painter, &mut encoder, view, offscreen.is_some());
        let t3 = Instant::now();
        queue.submit([encoder.finish()]);
        let mut t_submit = t3.elapsed();
        let shot = screenshot.then(|| self.screenshot(offscreen, screen));
        free_textures(&mut self.painter, &mut textures);
        let frame = match (direct, offscreen) {
            (Some(f), _) => Some(f),
            (None, Some(o)) => {
                let t = Instant::now();
                let acquired = acquire(&mut self.presenter, &self.surface, &device, &self.config);
                t_acquire = t.elapsed();
                // Lost or outdated (`None`): the next frame draws again.
                acquired.inspect(|f| {
                    let t = Instant::now();
                    copy_to_surface(&device, &queue, o, f, size);
                    t_submit += t.elapsed();
                })
            }
            (None, None) => None,
        };
        let Some(frame) = frame else {
            return Ok(FrameOutcome::again(shot));
        };
        self.window.pre_present_notify();
        self.presenter.present(frame);
        for (k, d) in [t_ui, t_acquire, t_scene, t_submit].into_iter().enumerate() {
            self.phases[k] += d;
        }
        Ok(FrameOutcome {
            repaint,
            screenshot: shot,
        })
    }
}

/// Records the 3D view of `app` into `target` (the offscreen frame) or egui's texture; a failure
/// is shown as the app's error.
fn render_view(
    renderer: &mut ViewportRenderer,
    painter: &mut GuiPainter,
    app: &mut App,
    encoder: &mut wgpu::CommandEncoder,
    target: Option<&wgpu::Texture>,
    moving: bool,
) {
    let shown = ViewState {
        doc_key: app.doc_key(),
        frame: app.transport.frame(),
        lanes: app.lanes,
        panel: &mut app.viewport,
        scene: app.scene.as_ref(),
        selection: app.selection.as_ref(),
    };
    if let Err(e) = renderer.render(shown, encoder, painter, target, moving) {
        app.messages.error = Some(format!("3D view: {e}"));
    }
}

/// What laying out one frame gives: egui's triangles, the screen they are for, when egui wants
/// the next frame, and its texture changes.
struct UiPass {
    jobs: Vec<egui::ClippedPrimitive>,
    screen: Screen,
    repaint: Option<Duration>,
    textures: egui::TexturesDelta,
}

impl FrameOutcome {
    /// Nothing was presented: draw again at once.
    fn again(screenshot: Option<screenshot::PendingShot>) -> Self {
        FrameOutcome {
            repaint: Some(Duration::ZERO),
            screenshot,
        }
    }
}

impl WindowState {
    /// The picture just drawn: the offscreen frame, or what egui drew into the surface.
    fn screenshot(&self, offscreen: Option<&Offscreen>, screen: Screen) -> screenshot::PendingShot {
        match offscreen {
            Some(o) => screenshot::request_texture(&self.gpu, &o.texture, self.config.format),
            None => screenshot::capture(
                &self.gpu,
                &self.painter,
                screen.size_in_pixels,
                self.config.format,
            ),
        }
    }

    /// Runs the app's UI for one frame (input in, platform output out) and tessellates it.
    fn lay_out(&mut self, app: &mut App) -> (egui::Context, UiPass) {
        let raw = self.egui_state.take_egui_input(&self.window);
        let ctx = self.egui_state.egui_ctx().clone();
        let out = ctx.run_ui(raw, |ui| app.ui(ui));
        self.egui_state
            .handle_platform_output(&self.window, out.platform_output);
        let jobs = ctx.tessellate(out.shapes, out.pixels_per_point);
        let screen = Screen {
            size_in_pixels: [self.config.width, self.config.height],
            pixels_per_point: out.pixels_per_point,
        };
        let repaint = out
            .viewport_output
            .get(&egui::ViewportId::ROOT)
            .map(|v| v.repaint_delay);
        let pass = UiPass {
            jobs,
            screen,
            repaint,
            textures: out.textures_delta,
        };
        (ctx, pass)
    }
}

/// Uploads the textures egui set this frame.
fn set_textures(
    painter: &mut GuiPainter,
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    textures: &mut egui::TexturesDelta,
) {
    for (id, deltas) in textures.set.drain() {
        for d in &deltas {
            painter.update_texture(device, queue, id, d);
        }
    }
}

/// Frees the textures egui let go of this frame.
fn free_textures(painter: &mut GuiPainter, textures: &mut egui::TexturesDelta) {
    for id in textures.free.drain() {
        painter.free_texture(id);
    }
}

/// Clears `view` to `colour` (the panels' colour, behind the panels that leave their
/// background to it).
fn clear_to(encoder: &mut wgpu::CommandEncoder, view: &wgpu::TextureView, colour: egui::Color32) {
    let [r, g, b, _] = colour.to_array();
    let c = |v: u8| f64::from(v) / 255.0;
    encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
        label: Some("clear"),
        color_attachments: &[Some(wgpu::RenderPassColorAttachment {
            view,
            depth_slice: None,
            resolve_target: None,
            ops: wgpu::Operations {
                load: wgpu::LoadOp::Clear(wgpu::Color {
                    r: c(r),
                    g: c(g),
                    b: c(b),
                    a: 1.0,
                }),
                store: wgpu::StoreOp::Store,
            },
        })],
        ..Default::default()
    });
}

/// Playing, scrubbing, or a drag that began on the 3D view (orbit, pan): the view changes
/// every frame. A press on the panels (a checkbox, a slider) does not count.
fn view_is_moving(ctx: &egui::Context, app: &App) -> bool {
    let view_rect = app.viewport.link.rect;
    let orbiting = ctx.input(|i| {
        i.pointer.any_down()
            && i.pointer
                .press_origin()
                .is_some_and(|p| view_rect.is_some_and(|r| r.contains(p)))
    });
    app.transport.playing || app.timeline.drag.is_some() || orbiting
}

/// Paints egui's triangles into `view`: over what is there (`over`: the cleared panels and
/// the 3D view), or onto black.
fn paint_gui(
    painter: &mut GuiPainter,
    encoder: &mut wgpu::CommandEncoder,
    view: &wgpu::TextureView,
    over: bool,
) {
    let mut pass = encoder
        .begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("egui"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view,
                depth_slice: None,
                resolve_target: None,
                ops: wgpu::Operations {
                    load: if over {
                        wgpu::LoadOp::Load
                    } else {
                        wgpu::LoadOp::Clear(wgpu::Color::BLACK)
                    },
                    store: wgpu::StoreOp::Store,
                },
            })],
            ..Default::default()
        })
        .forget_lifetime();
    painter.paint(&mut pass);
}

/// Copies the offscreen frame into the surface image `f` (one submit).
fn copy_to_surface(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    o: &Offscreen,
    f: &wgpu::SurfaceTexture,
    size: (u32, u32),
) {
    let mut copy = device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
        label: Some("frame to surface"),
    });
    copy.copy_texture_to_texture(
        o.texture.as_image_copy(),
        f.texture.as_image_copy(),
        wgpu::Extent3d {
            width: size.0,
            height: size.1,
            depth_or_array_layers: 1,
        },
    );
    queue.submit([copy.finish()]);
}

/// Waits until the frame in flight has been presented (wgpu hands out one surface image at a
/// time), then acquires the surface's next image. A lost or outdated surface is reconfigured
/// and gives `None`: the frame is drawn again next time.
///
/// A window destroyed from outside (`xdotool windowclose`) loses its surface before winit
/// reports it destroyed; reconfiguring then fails wgpu's validation, which would panic. That
/// error is caught here: the frame is skipped until the `Destroyed` event closes the viewer.
fn acquire(
    presenter: &mut Presenter,
    surface: &wgpu::Surface<'_>,
    device: &wgpu::Device,
    config: &wgpu::SurfaceConfiguration,
) -> Option<wgpu::SurfaceTexture> {
    presenter.wait();
    match surface.get_current_texture() {
        wgpu::CurrentSurfaceTexture::Success(f) | wgpu::CurrentSurfaceTexture::Suboptimal(f) => {
            Some(f)
        }
        _ => {
            let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
            surface.configure(device, config);
            // The pop takes effect at once; what it caught is dropped with the future.
            drop(scope.pop());
            None
        }
    }
}

struct FrameOutcome {
    repaint: Option<Duration>,
    screenshot: Option<screenshot::PendingShot>,
}

/// Writes (or, in a page, downloads) a screenshot and says where it went.
fn keep_screenshot(
    result: Result<image::RgbaImage, crate::render::RenderError>,
    path: &std::path::Path,
) -> String {
    match result
        .map_err(|e| e.to_string())
        .and_then(|img| super::platform::keep_png(&img, path))
    {
        Ok(place) => {
            super::platform::log(&format!("fbaview: screenshot {place}"));
            format!("Screenshot: {place}")
        }
        Err(e) => format!("Screenshot failed: {e}"),
    }
}

impl Handler {
    fn fail(&mut self, event_loop: &ActiveEventLoop, e: WindowError) {
        self.error = Some(e);
        event_loop.exit();
    }

    fn redraw(&mut self, event_loop: &ActiveEventLoop) {
        let Some(w) = &mut self.window else { return };
        // A size that changed unreported (in a page the canvas is sized while its device is
        // still being opened, before there is a surface to resize).
        let size = w.window.inner_size();
        if size.width == 0 || size.height == 0 {
            // Nothing to draw into (a minimised window; a page's canvas before its first
            // layout): egui would lay out a 10 000-point screen, and the 3D view's targets at
            // that size exhaust a software device's memory. The next resize asks again.
            return;
        }
        if (size.width, size.height) != (w.config.width, w.config.height) {
            w.resize(size.width, size.height);
        }
        let start = Instant::now();
        let last = self
            .options
            .exit_after_frames
            .is_some_and(|n| self.frames + 1 >= n);
        let wanted = std::mem::take(&mut self.app.requests.screenshot);
        let shot = wanted || (last && self.options.screenshot.is_some());
        let outcome = match w.frame(&mut self.app, shot) {
            Ok(o) => o,
            Err(e) => return self.fail(event_loop, e),
        };
        let work = start.elapsed();
        if let Some(prev) = self.last_start {
            self.app.viewport.stats.record(start - prev, work);
        }
        self.last_start = Some(start);
        self.frames += 1;
        let title = window_title(&self.app.doc.title);
        if title != self.title {
            w.window.set_title(&title);
            self.title = title;
        }
        super::platform::frame_presented(
            self.frames,
            &self.app.doc.title,
            self.app.transport.frame_count(),
        );
        if self.frames == 1 {
            let s = w.window.inner_size();
            super::platform::log(&format!(
                "fbaview: first frame presented ({}x{})",
                s.width, s.height
            ));
        }
        if let Some(shot) = outcome.screenshot {
            let path = match (&self.options.screenshot, last && !wanted) {
                (Some(p), true) => p.clone(),
                _ => screenshot::next_path(std::path::Path::new(".")),
            };
            self.shot = Some((shot, path));
        }
        if let Some((shot, path)) = &self.shot {
            match super::platform::screenshot_ready(shot, &w.gpu) {
                Some(result) => {
                    self.app.messages.notice = Some(keep_screenshot(result, path));
                    self.shot = None;
                }
                // Read back on a later frame (a page's GPU answers between frames).
                None => w.window.request_redraw(),
            }
        }
        if last {
            let i = self.app.viewport.stats.interval();
            let k = self.app.viewport.stats.work();
            eprintln!(
                "fbaview: {} frames; frame interval mean {:.2} ms, p95 {:.2} ms, max {:.2} ms; UI work mean {:.2} ms, p95 {:.2} ms, max {:.2} ms",
                self.frames, i.mean, i.p95, i.max, k.mean, k.p95, k.max
            );
            let ms = |d: Duration| d.as_secs_f64() * 1e3 / self.frames.max(1) as f64;
            let [a, b, c, d] = w.phases;
            eprintln!(
                "fbaview: per frame: layout {:.2} ms, wait for the last present + acquire {:.2} ms, 3D encode {:.2} ms, submit {:.2} ms",
                ms(a),
                ms(b),
                ms(c),
                ms(d)
            );
            event_loop.exit();
            return;
        }
        if std::mem::take(&mut self.app.requests.quit) {
            // Ctrl+Q: closes as a close request does (`exiting` saves the settings).
            event_loop.exit();
            return;
        }
        match outcome.repaint {
            Some(d) if d.is_zero() || self.options.exit_after_frames.is_some() => {
                w.window.request_redraw();
            }
            Some(d) if d < Duration::from_secs(3600) => {
                event_loop.set_control_flow(ControlFlow::WaitUntil(Instant::now() + d));
            }
            _ => {}
        }
    }
}

impl Handler {
    /// The window is open once it has a surface and a device; without them the viewer fails.
    fn finish_opening(
        &mut self,
        event_loop: &ActiveEventLoop,
        window: Arc<Window>,
        opened: Result<(wgpu::Surface<'static>, Gpu), WindowError>,
    ) {
        let made = opened
            .and_then(|(surface, gpu)| WindowState::with_gpu(window, surface, gpu, &self.app));
        match made {
            Ok(w) => {
                if !self.app.viewport.antialiasing_chosen {
                    self.app.viewport.view.antialiasing = w.antialiasing;
                }
                #[cfg(target_arch = "wasm32")]
                {
                    let window = w.window.clone();
                    super::platform::web::set_waker(move || window.request_redraw());
                }
                w.window.request_redraw();
                self.window = Some(w);
            }
            Err(e) => self.fail(event_loop, e),
        }
    }
}

impl ApplicationHandler<Wake> for Handler {
    fn resumed(&mut self, event_loop: &ActiveEventLoop) {
        if self.window.is_some() {
            return;
        }
        #[cfg(target_arch = "wasm32")]
        if self.opening.is_some() {
            return;
        }
        let geometry = Geometry::new(event_loop, &self.options, &self.app);
        let window = match open_window(event_loop, &geometry) {
            Ok(w) => w,
            Err(e) => return self.fail(event_loop, e),
        };
        #[cfg(not(target_arch = "wasm32"))]
        {
            let opened = surface_and_gpu(event_loop, &window);
            self.finish_opening(event_loop, window, opened);
        }
        #[cfg(target_arch = "wasm32")]
        {
            self.opening = Some(window.clone());
            let proxy = self.proxy.clone();
            wasm_bindgen_futures::spawn_local(async move {
                let opened = surface_and_gpu_in_page(window).await;
                if let Some(p) = proxy {
                    let _ = p.send_event(Wake::Gpu(opened));
                }
            });
        }
    }

    #[allow(unused_variables)]
    fn user_event(&mut self, event_loop: &ActiveEventLoop, event: Wake) {
        #[cfg(target_arch = "wasm32")]
        match event {
            Wake::Gpu(opened) => {
                if let Some(window) = self.opening.take() {
                    self.finish_opening(event_loop, window, opened);
                }
            }
        }
    }

    fn window_event(&mut self, event_loop: &ActiveEventLoop, _id: WindowId, event: WindowEvent) {
        let Some(w) = &mut self.window else { return };
        if self.destroyed {
            return;
        }
        let response = w.egui_state.on_window_event(&w.window, &event);
        match event {
            WindowEvent::CloseRequested => event_loop.exit(),
            // Destroyed from outside (`xdotool windowclose`, a dying window manager): nothing
            // left to draw into, so close as for a close request.
            WindowEvent::Destroyed => {
                self.destroyed = true;
                event_loop.exit();
            }
            WindowEvent::Resized(s) => {
                w.resize(s.width, s.height);
                remember_geometry(&w.window, &mut self.app);
                w.window.request_redraw();
            }
            WindowEvent::Moved(_) => remember_geometry(&w.window, &mut self.app),
            WindowEvent::RedrawRequested => self.redraw(event_loop),
            _ => {
                if response.repaint {
                    w.window.request_redraw();
                }
            }
        }
    }

    /// However the viewer closes (the window closed, `--exit-after-frames` reached, a failure
    /// once the window was open), the settings are saved with the window's last geometry.
    fn exiting(&mut self, _event_loop: &ActiveEventLoop) {
        if let Some(w) = &self.window {
            // Destroyed: the geometry from its last resize or move stands.
            if !self.destroyed {
                remember_geometry(&w.window, &mut self.app);
            }
            // A failure is printed by `save_settings`; closing goes on.
            let _ = self.app.save_settings();
        }
    }

    fn new_events(&mut self, _event_loop: &ActiveEventLoop, cause: winit::event::StartCause) {
        if let winit::event::StartCause::ResumeTimeReached { .. } = cause
            && let Some(w) = &self.window
        {
            w.window.request_redraw();
        }
    }
}

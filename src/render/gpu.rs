//! Instance, adapter and device: one [`Gpu`] per process, headless or for a window surface.
//!
//! Adapter choice (`docs/GRAPHICS.md` §3): every backend stays enabled (never only Vulkan), the
//! adapters are ordered Vulkan first (lavapipe on a machine without a GPU), then Metal, DX12
//! and GL, and within a backend real GPUs before software ones. The first adapter that opens a
//! device wins, so a broken Vulkan driver falls back to GL by itself. `WGPU_BACKEND` restricts
//! the backends and `WGPU_ADAPTER_NAME` (a case-insensitive substring) picks an adapter by name.

use super::RenderError;

/// An open device and queue, with the instance and adapter they came from.
///
/// Cheap to clone (wgpu handles are reference counted), so several renderers and tests can share
/// one: opening a device on lavapipe costs 30–300 ms.
#[derive(Clone, Debug)]
pub struct Gpu {
    instance: wgpu::Instance,
    adapter: wgpu::Adapter,
    device: wgpu::Device,
    queue: wgpu::Queue,
    info: wgpu::AdapterInfo,
}

/// The instance descriptor the renderer uses: all backends (or `WGPU_BACKEND`), debug flags
/// from the build configuration and `WGPU_DEBUG`/`WGPU_VALIDATION`, no display handle.
///
/// A windowed caller adds its display handle (`.with_display_handle(..)`, needed by GL/EGL),
/// builds the instance, creates its surface and passes both to [`Gpu::new`].
pub fn instance_descriptor() -> wgpu::InstanceDescriptor {
    let mut desc = wgpu::InstanceDescriptor::new_without_display_handle();
    // In a browser, WebGPU where the browser gives an adapter ([`page_instance`] decides), else
    // WebGL2 through wgpu's GL backend.
    #[cfg(target_arch = "wasm32")]
    {
        desc.backends = wgpu::Backends::BROWSER_WEBGPU | wgpu::Backends::GL;
    }
    #[cfg(not(target_arch = "wasm32"))]
    {
        desc.backends = wgpu::Backends::all().with_env();
    }
    desc.flags = wgpu::InstanceFlags::from_build_config().with_env();
    desc
}

/// A page's instance: WebGPU when the browser can give an adapter for it, WebGL2 otherwise
/// (`?webgl` in the page's address forces WebGL2, for comparison).
#[cfg(target_arch = "wasm32")]
pub async fn page_instance() -> wgpu::Instance {
    let mut desc = instance_descriptor();
    let forced = web_sys::window()
        .and_then(|w| w.location().search().ok())
        .is_some_and(|q| q.trim_start_matches('?').split('&').any(|p| p == "webgl"));
    if forced {
        desc.backends = wgpu::Backends::GL;
    }
    wgpu::util::new_instance_with_webgpu_detection(desc).await
}

impl Gpu {
    /// Opens a device for offscreen rendering (no window, no display needed).
    pub fn headless() -> Result<Self, RenderError> {
        Self::new(wgpu::Instance::new(instance_descriptor()), None)
    }

    /// Opens a device on `instance`; with `compatible_surface`, only adapters that can present
    /// to it are considered.
    pub fn new(
        instance: wgpu::Instance,
        compatible_surface: Option<&wgpu::Surface<'_>>,
    ) -> Result<Self, RenderError> {
        let backends = instance_descriptor().backends;
        let mut adapters = pollster::block_on(instance.enumerate_adapters(backends));
        if let Some(surface) = compatible_surface {
            adapters.retain(|a| a.is_surface_supported(surface));
        }
        if let Ok(wanted) = std::env::var("WGPU_ADAPTER_NAME") {
            let wanted = wanted.to_lowercase();
            adapters.retain(|a| a.get_info().name.to_lowercase().contains(&wanted));
        }
        if adapters.is_empty() {
            return Err(RenderError::NoAdapter {
                backends: backend_names(backends),
            });
        }
        adapters.sort_by_key(|a| {
            let info = a.get_info();
            preference(info.backend, info.device_type)
        });

        let mut tried = Vec::new();
        for adapter in adapters {
            let info = adapter.get_info();
            match pollster::block_on(adapter.request_device(&device_descriptor(&adapter))) {
                Ok((device, queue)) => {
                    return Ok(Self {
                        instance,
                        adapter,
                        device,
                        queue,
                        info,
                    });
                }
                Err(e) => tried.push(format!("{} ({:?}): {e}", info.name, info.backend)),
            }
        }
        Err(RenderError::NoDevice { tried })
    }

    /// Opens a device that draws into `surface`, a page's canvas (issue #18): the adapter the
    /// browser gives for it (WebGL2 through wgpu's GL backend), with the same limits as on the
    /// desktop. Awaited rather than blocked on, as the page's own event loop answers.
    #[cfg(target_arch = "wasm32")]
    pub async fn for_canvas(
        instance: wgpu::Instance,
        surface: &wgpu::Surface<'_>,
    ) -> Result<Self, RenderError> {
        let backends = instance_descriptor().backends;
        let adapter = instance
            .request_adapter(&wgpu::RequestAdapterOptions {
                compatible_surface: Some(surface),
                ..Default::default()
            })
            .await
            .map_err(|_| RenderError::NoAdapter {
                backends: backend_names(backends),
            })?;
        let info = adapter.get_info();
        match adapter.request_device(&device_descriptor(&adapter)).await {
            Ok((device, queue)) => {
                // WebGPU reports errors later, outside [`Gpu::scoped`]: to the console, not as
                // a panic that would stop the page.
                device.on_uncaptured_error(std::sync::Arc::new(|e: wgpu::Error| {
                    web_sys::console::error_1(&format!("fbaview: GPU error: {e}").into());
                }));
                Ok(Self {
                    instance,
                    adapter,
                    device,
                    queue,
                    info,
                })
            }
            Err(e) => Err(RenderError::NoDevice {
                tried: vec![format!("{} ({:?}): {e}", info.name, info.backend)],
            }),
        }
    }

    /// The instance (to create further surfaces).
    pub fn instance(&self) -> &wgpu::Instance {
        &self.instance
    }

    /// The adapter the device was opened on.
    pub fn adapter(&self) -> &wgpu::Adapter {
        &self.adapter
    }

    /// The device.
    pub fn device(&self) -> &wgpu::Device {
        &self.device
    }

    /// The device's queue.
    pub fn queue(&self) -> &wgpu::Queue {
        &self.queue
    }

    /// Name, backend, driver of the adapter.
    pub fn info(&self) -> &wgpu::AdapterInfo {
        &self.info
    }

    /// The adapter's name, e.g. `llvmpipe (LLVM 15.0.6, 256 bits)`.
    pub fn adapter_name(&self) -> &str {
        &self.info.name
    }

    /// One line for logs and test output: name, backend, device type and driver, e.g.
    /// `llvmpipe (LLVM 15.0.6, 256 bits), Vulkan, Cpu, llvmpipe Mesa 22.3.6 (LLVM 15.0.6)`.
    pub fn describe(&self) -> String {
        let i = &self.info;
        let mut parts = vec![
            i.name.clone(),
            format!("{:?}", i.backend),
            format!("{:?}", i.device_type),
        ];
        let driver = format!("{} {}", i.driver, i.driver_info);
        if !driver.trim().is_empty() {
            parts.push(driver.trim().to_owned());
        }
        parts.join(", ")
    }

    /// Runs `f` inside error scopes and turns anything wgpu reports (validation, out of memory,
    /// internal) into [`RenderError::Gpu`] instead of wgpu's default panic.
    pub(crate) fn scoped<T>(
        &self,
        during: &'static str,
        f: impl FnOnce() -> T,
    ) -> Result<T, RenderError> {
        // A browser's WebGPU answers the scopes through promises that run after this returns:
        // its errors go to the uncaptured-error handler instead ([`Gpu::for_canvas`]).
        if self.info.backend == wgpu::Backend::BrowserWebGpu {
            return Ok(f());
        }
        let oom = self.device.push_error_scope(wgpu::ErrorFilter::OutOfMemory);
        let internal = self.device.push_error_scope(wgpu::ErrorFilter::Internal);
        let validation = self.device.push_error_scope(wgpu::ErrorFilter::Validation);
        let value = f();
        // Scopes pop innermost first.
        let errors = [validation.pop(), internal.pop(), oom.pop()].map(pollster::block_on);
        match errors.into_iter().flatten().next() {
            Some(source) => Err(RenderError::Gpu { during, source }),
            None => Ok(value),
        }
    }
}

/// The device every [`Gpu`] opens on `adapter`: WebGL2's limits (what the renderer keeps to, so
/// that the desktop and a page draw the same), raised to the adapter's resolution and alignment.
fn device_descriptor(adapter: &wgpu::Adapter) -> wgpu::DeviceDescriptor<'static> {
    wgpu::DeviceDescriptor {
        label: Some("fbaview"),
        required_limits: wgpu::Limits::downlevel_webgl2_defaults()
            .using_resolution(adapter.limits())
            .using_alignment(adapter.limits()),
        ..Default::default()
    }
}

/// `vulkan, gl, ...` for the backends in `set`.
fn backend_names(set: wgpu::Backends) -> String {
    let names: Vec<&str> = wgpu::Backend::ALL
        .iter()
        .filter(|&&b| set.contains(b.into()))
        .map(|b| b.to_str())
        .collect();
    names.join(", ")
}

/// Sort key: lower is preferred. Backend first (Vulkan, Metal, DX12, GL), then device type.
fn preference(backend: wgpu::Backend, device_type: wgpu::DeviceType) -> (u8, u8) {
    let backend = match backend {
        wgpu::Backend::Vulkan => 0,
        wgpu::Backend::Metal => 1,
        wgpu::Backend::Dx12 => 2,
        wgpu::Backend::Gl => 3,
        _ => 4,
    };
    let device = match device_type {
        wgpu::DeviceType::DiscreteGpu => 0,
        wgpu::DeviceType::IntegratedGpu => 1,
        wgpu::DeviceType::VirtualGpu => 2,
        wgpu::DeviceType::Cpu => 3,
        wgpu::DeviceType::Other => 4,
    };
    (backend, device)
}

#[cfg(test)]
mod tests {
    use super::*;
    use wgpu::{Backend, DeviceType};

    #[test]
    fn vulkan_software_beats_gl_hardware() {
        assert!(
            preference(Backend::Vulkan, DeviceType::Cpu)
                < preference(Backend::Gl, DeviceType::DiscreteGpu)
        );
    }

    #[test]
    fn backend_names_are_listed() {
        assert_eq!(
            backend_names(wgpu::Backends::VULKAN | wgpu::Backends::GL),
            "vulkan, gl"
        );
    }

    #[test]
    fn real_gpu_beats_software_on_one_backend() {
        assert!(
            preference(Backend::Vulkan, DeviceType::IntegratedGpu)
                < preference(Backend::Vulkan, DeviceType::Cpu)
        );
    }
}

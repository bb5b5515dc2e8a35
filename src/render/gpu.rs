//! Device setup: one wgpu instance, adapter, device and queue, and where the device's own
//! errors go.
//!
//! wgpu's default for an error nothing catches is a panic. Here every such error (and the loss
//! of the device) is kept instead, for the renderer to report as a [`RenderError`] and the
//! viewer to show while it keeps its last good frame.

use std::any::{Any, TypeId};
use std::collections::HashMap;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, PoisonError};

use std::time::Instant;

use super::RenderError;
use crate::assets::Limits;
use crate::core::repeats::RepeatFilter;

/// The GPU (or the software adapter standing in for one). Cloning it shares the device: every
/// renderer of a process can draw with one.
#[derive(Clone)]
pub struct Gpu {
    pub instance: wgpu::Instance,
    pub adapter: wgpu::Adapter,
    pub device: wgpu::Device,
    pub queue: wgpu::Queue,
    errors: Arc<Mutex<ErrorSink>>,
    lost: Arc<AtomicBool>,
    /// What the device's users share, one of each type: see [`Self::shared`].
    shared: Arc<Mutex<HashMap<TypeId, Arc<dyn Any + Send + Sync>>>>,
}

/// The backends `WGPU_BACKEND` names, `None` when it is unset. A value naming none of them is
/// refused as such: wgpu would go on with no backend and report no adapter, which sends the
/// user off to install one.
fn backends_from_env() -> Result<Option<wgpu::Backends>, RenderError> {
    match wgpu::Backends::from_env() {
        Some(backends) if backends.is_empty() => Err(RenderError::Settings(format!(
            "WGPU_BACKEND={:?} names no graphics backend: use vulkan, gl, metal or dx12 (or several, comma-separated)",
            std::env::var("WGPU_BACKEND").unwrap_or_default()
        ))),
        backends => Ok(backends),
    }
}

impl Gpu {
    /// Writes `bytes` into `buffer`, made (larger, for `usage`) first where they do not fit; how
    /// many buffers it made.
    pub(crate) fn grow_and_write(
        &self,
        buffer: &mut Option<wgpu::Buffer>,
        label: &str,
        usage: wgpu::BufferUsages,
        bytes: &[u8],
    ) -> u64 {
        let needed = bytes.len() as u64;
        if needed == 0 {
            return 0;
        }
        let mut made = 0;
        if buffer.as_ref().is_none_or(|b| b.size() < needed) {
            made = 1;
            // Room to grow, within what one buffer of the device may hold.
            let largest = self.device.limits().max_buffer_size;
            *buffer = Some(self.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size: needed.next_power_of_two().min(largest).max(needed),
                usage: usage | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            }));
        }
        if let Some(buffer) = buffer {
            self.queue.write_buffer(buffer, 0, bytes);
        }
        made
    }

    /// A device for offscreen rendering. `WGPU_BACKEND` (vulkan, gl, ...) picks the backend;
    /// without it Vulkan (and Metal, DX12) is tried first and GL only when none answers, which
    /// also spares the logs the EGL probing noise on machines that have Vulkan.
    pub fn headless() -> Result<Self, RenderError> {
        Self::headless_limited(|adapter| adapter.limits())
    }

    /// Like [`Self::headless`], with the device's limits chosen from the adapter's: what tests
    /// use to stand in for a smaller GPU.
    pub fn headless_limited(
        limits: impl Fn(&wgpu::Adapter) -> wgpu::Limits,
    ) -> Result<Self, RenderError> {
        let attempts = match backends_from_env()? {
            Some(backends) => vec![backends],
            None => vec![wgpu::Backends::PRIMARY, wgpu::Backends::GL],
        };
        let mut last_error = RenderError::NoAdapter("no backend enabled".into());
        for backends in attempts {
            let mut descriptor = wgpu::InstanceDescriptor::new_without_display_handle_from_env();
            descriptor.backends = backends;
            match Self::request(wgpu::Instance::new(descriptor), None, &limits) {
                Ok(gpu) => return Ok(gpu),
                Err(e) => last_error = e,
            }
        }
        Err(last_error)
    }

    /// A device on `instance`, able to present to `surface` where one is given.
    pub fn with_instance(
        instance: wgpu::Instance,
        surface: Option<&wgpu::Surface<'_>>,
    ) -> Result<Self, RenderError> {
        backends_from_env()?;
        Self::request(instance, surface, &|adapter| adapter.limits())
    }

    fn request(
        instance: wgpu::Instance,
        surface: Option<&wgpu::Surface<'_>>,
        limits: &dyn Fn(&wgpu::Adapter) -> wgpu::Limits,
    ) -> Result<Self, RenderError> {
        let adapter = pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions {
            power_preference: wgpu::PowerPreference::HighPerformance,
            force_fallback_adapter: false,
            compatible_surface: surface,
            apply_limit_buckets: false,
        }))
        .map_err(|e| RenderError::NoAdapter(e.to_string()))?;
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("phong device"),
            // Everything the adapter offers by default: software adapters have smaller limits
            // than the WebGPU defaults, and the renderer sizes its buffers from these.
            required_limits: limits(&adapter),
            // Timestamps only the report reads; multi-draws naming their first instance draw
            // many meshes in one call; triangles drawn as lines are the edges overlay. Each
            // asked for where the adapter has it.
            required_features: adapter.features()
                & (wgpu::Features::TIMESTAMP_QUERY
                    | wgpu::Features::INDIRECT_FIRST_INSTANCE
                    | wgpu::Features::POLYGON_MODE_LINE),
            ..Default::default()
        }))
        .map_err(|e| RenderError::Device(e.to_string()))?;
        log::info!(
            "graphics adapter: {} ({:?})",
            adapter.get_info().name,
            adapter.get_info().backend
        );
        let errors = Arc::new(Mutex::new(ErrorSink::default()));
        let sink = errors.clone();
        device.on_uncaptured_error(Arc::new(move |error: wgpu::Error| {
            push(&sink, error.to_string());
        }));
        let sink = errors.clone();
        let lost = Arc::new(AtomicBool::new(false));
        let flag = lost.clone();
        device.set_device_lost_callback(move |reason, message| {
            flag.store(true, Ordering::SeqCst);
            if reason != wgpu::DeviceLostReason::Destroyed {
                push(&sink, format!("the graphics device was lost: {message}"));
            }
        });
        Ok(Self {
            instance,
            adapter,
            device,
            queue,
            errors,
            lost,
            shared: Arc::default(),
        })
    }

    /// The one `T` of this device, made by `make` on first use and shared by every clone of
    /// this `Gpu` from then on: what renderers build once per device (shaders, layouts,
    /// pipelines). A `make` that fails stores nothing, so the next call tries again.
    pub fn shared<T: Any + Send + Sync>(
        &self,
        make: impl FnOnce() -> Result<T, String>,
    ) -> Result<Arc<T>, String> {
        let mut shared = self.shared.lock().unwrap_or_else(PoisonError::into_inner);
        if let Some(found) = shared.get(&TypeId::of::<T>()) {
            return Ok(found
                .clone()
                .downcast::<T>()
                .expect("each value is stored under its own type"));
        }
        let made = Arc::new(make()?);
        shared.insert(TypeId::of::<T>(), made.clone());
        Ok(made)
    }

    /// The device's errors since the last call, each once however often it came: validation
    /// failures nothing caught, running out of memory, the device lost.
    pub fn take_errors(&self) -> Vec<String> {
        self.errors
            .lock()
            .map(|mut sink| std::mem::take(&mut sink.untaken))
            .unwrap_or_default()
    }

    /// Whether the device is gone (its driver reset, or it was destroyed): nothing more can be
    /// drawn with it.
    pub fn is_lost(&self) -> bool {
        self.lost.load(Ordering::SeqCst)
    }

    /// What assets must fit to be drawn on this device.
    pub fn asset_limits(&self) -> Limits {
        let limits = self.device.limits();
        Limits {
            max_texture_side: limits.max_texture_dimension_2d,
            max_buffer_bytes: limits.max_buffer_size,
        }
    }

    /// This machine's [`asset_limits`](Self::asset_limits) where they hold more than every
    /// WebGPU device's ([`Limits::default`]), a device opened only to ask: what a command that
    /// draws nothing tries after a scene fails the default limits (a texture past 8192 pixels a
    /// side, say). `None` without a device, or where it holds no more.
    pub fn wider_asset_limits() -> Option<Limits> {
        let every_device = Limits::default();
        Self::headless()
            .ok()
            .map(|gpu| gpu.asset_limits())
            .filter(|device| {
                device.max_texture_side > every_device.max_texture_side
                    || device.max_buffer_bytes > every_device.max_buffer_bytes
            })
    }

    pub fn has_timestamps(&self) -> bool {
        self.device
            .features()
            .contains(wgpu::Features::TIMESTAMP_QUERY)
    }

    /// Whether the device draws indirect multi-draws whose draws name their first instance.
    pub fn has_multi_draw(&self) -> bool {
        let indirect = self
            .adapter
            .get_downlevel_capabilities()
            .flags
            .contains(wgpu::DownlevelFlags::INDIRECT_EXECUTION);
        indirect
            && self
                .device
                .features()
                .contains(wgpu::Features::INDIRECT_FIRST_INSTANCE)
    }

    /// "llvmpipe (Vulkan)" and the like, for logs and reports.
    pub fn describe(&self) -> String {
        let info = self.adapter.get_info();
        format!("{} ({:?})", info.name, info.backend)
    }

    /// Runs `work` with the device's validation and out-of-memory errors caught, and returns
    /// what it made, or the first error it caused.
    pub fn scoped<T>(&self, work: impl FnOnce() -> T) -> Result<T, String> {
        let out_of_memory = self.device.push_error_scope(wgpu::ErrorFilter::OutOfMemory);
        let validation = self.device.push_error_scope(wgpu::ErrorFilter::Validation);
        let made = work();
        let validation = pollster::block_on(validation.pop());
        let out_of_memory = pollster::block_on(out_of_memory.pop());
        match validation.or(out_of_memory) {
            None => Ok(made),
            Some(error) => Err(error.to_string()),
        }
    }
}

/// The device's errors, each kept once until taken: whoever takes them reports them (the
/// renderer's caller fails with them, the viewer shows them), so here they are only logged for
/// `-vv`, once and then counted (one that repeats every frame is not logged every frame).
#[derive(Default)]
struct ErrorSink {
    untaken: Vec<String>,
    said: RepeatFilter,
}

/// More distinct errors than anyone reads between two takes: the rest are only logged.
const UNTAKEN_ERRORS: usize = 64;

fn push(sink: &Mutex<ErrorSink>, message: String) {
    let Ok(mut sink) = sink.lock() else {
        return;
    };
    if let Some(line) = sink.said.admit(&message, Instant::now()) {
        log::debug!("the graphics device reported: {line}");
    }
    if sink.untaken.len() < UNTAKEN_ERRORS && !sink.untaken.contains(&message) {
        sink.untaken.push(message);
    }
}

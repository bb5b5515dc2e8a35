//! Device setup: one wgpu instance, adapter, device and queue.

use super::RenderError;

/// The GPU (or the software adapter standing in for one).
pub struct Gpu {
    pub instance: wgpu::Instance,
    pub adapter: wgpu::Adapter,
    pub device: wgpu::Device,
    pub queue: wgpu::Queue,
}

impl Gpu {
    /// A device for offscreen rendering. `WGPU_BACKEND` (vulkan, gl, ...) picks the backend;
    /// without it Vulkan (and Metal, DX12) is tried first and GL only when none answers, which
    /// also spares the logs the EGL probing noise on machines that have Vulkan.
    pub fn headless() -> Result<Self, RenderError> {
        let chosen = wgpu::Backends::from_env();
        let attempts = match chosen {
            Some(backends) => vec![backends],
            None => vec![wgpu::Backends::PRIMARY, wgpu::Backends::GL],
        };
        let mut last_error = RenderError::NoAdapter("no backend enabled".into());
        for backends in attempts {
            let mut descriptor = wgpu::InstanceDescriptor::new_without_display_handle_from_env();
            descriptor.backends = backends;
            match Self::with_instance(wgpu::Instance::new(descriptor), None) {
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
        let adapter = pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions {
            power_preference: wgpu::PowerPreference::HighPerformance,
            force_fallback_adapter: false,
            compatible_surface: surface,
            apply_limit_buckets: false,
        }))
        .map_err(|e| RenderError::NoAdapter(e.to_string()))?;
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("phong device"),
            // Everything the adapter offers: software adapters have smaller limits than the
            // WebGPU defaults, and the renderer sizes its buffers from these.
            required_limits: adapter.limits(),
            // Only the report reads them; asked for where the adapter has them.
            required_features: adapter.features() & wgpu::Features::TIMESTAMP_QUERY,
            ..Default::default()
        }))
        .map_err(|e| RenderError::Device(e.to_string()))?;
        log::info!(
            "graphics adapter: {} ({:?})",
            adapter.get_info().name,
            adapter.get_info().backend
        );
        Ok(Self {
            instance,
            adapter,
            device,
            queue,
        })
    }

    pub fn has_timestamps(&self) -> bool {
        self.device
            .features()
            .contains(wgpu::Features::TIMESTAMP_QUERY)
    }

    /// "llvmpipe (Vulkan)" and the like, for logs and reports.
    pub fn describe(&self) -> String {
        let info = self.adapter.get_info();
        format!("{} ({:?})", info.name, info.backend)
    }
}

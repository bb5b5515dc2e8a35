//! The interactive window: winit's event loop, input → camera controller, the animation clock,
//! hot reload, and presenting the Phong pass to a surface.
//!
//! The only module that knows about windows. It runs the same World, schedule and renderer as
//! `phong render`; what it adds is input, time and files changing underneath.

use std::path::PathBuf;
use std::sync::Arc;
use std::time::Instant;

use bevy_ecs::prelude::*;
use glam::{Vec2, Vec3};
use winit::application::ApplicationHandler;
use winit::dpi::PhysicalSize;
use winit::event::{ElementState, MouseButton, MouseScrollDelta, WindowEvent};
use winit::event_loop::{ActiveEventLoop, ControlFlow, EventLoop, EventLoopProxy};
use winit::keyboard::{KeyCode, PhysicalKey};
use winit::window::{Window, WindowId};

use crate::camera::{CameraController, CameraInput, ViewInfo};
use crate::ecs::components::{Animated, Camera, SceneClock, SceneLook};
use crate::ecs::systems::scene_bounds;
use crate::reload::{ReloadOutcome, Reloader};
use crate::render::{self, Attachments, Gpu, OffscreenTarget, PhongRenderer, TargetFormat};
use crate::scene::ColorMode;

/// The keys, as `--help`, the README and the H key show them.
pub const CONTROLS: &str = "left-drag orbit · right/middle-drag pan · wheel zoom · F frame all · R reset view · \
Space pause · [ ] slower/faster · P screenshot · Tab fly mode (WASD, Q/E down/up, drag to look) · H help · Esc quit";

/// Scene time per frame when `--frames` is given, so scripted runs are reproducible.
pub const SCRIPTED_FRAME_SECONDS: f64 = 1.0 / 60.0;

#[derive(Clone, Debug)]
pub struct ViewOptions {
    pub scene: PathBuf,
    pub size: (u32, u32),
    pub msaa: u32,
    /// Render this many frames, then exit (with `screenshot`, saving the last one).
    pub frames: Option<u32>,
    pub screenshot: Option<PathBuf>,
}

#[derive(Debug, thiserror::Error)]
pub enum ViewerError {
    #[error(
        "cannot open a window: {0}. Without a display, use `phong render` to write a PNG instead"
    )]
    NoDisplay(String),
    #[error("{0}")]
    Render(#[from] render::RenderError),
    #[error("{0}")]
    Other(String),
}

/// Sent by the file watcher's thread to wake the sleeping event loop.
#[derive(Debug, Clone, Copy)]
struct FilesChanged;

/// Opens the window and runs until it closes.
pub fn run(options: ViewOptions) -> Result<(), ViewerError> {
    if cfg!(target_os = "linux")
        && ["DISPLAY", "WAYLAND_DISPLAY"]
            .iter()
            .all(|v| std::env::var_os(v).is_none())
    {
        return Err(ViewerError::NoDisplay(
            "no display (DISPLAY and WAYLAND_DISPLAY are unset)".into(),
        ));
    }
    let event_loop = EventLoop::<FilesChanged>::with_user_event()
        .build()
        .map_err(|e| ViewerError::NoDisplay(e.to_string()))?;
    event_loop.set_control_flow(ControlFlow::Wait);
    let mut app = App {
        proxy: event_loop.create_proxy(),
        options,
        running: None,
        failure: None,
    };
    event_loop
        .run_app(&mut app)
        .map_err(|e| ViewerError::Other(e.to_string()))?;
    app.failure.map_or(Ok(()), Err)
}

struct App {
    proxy: EventLoopProxy<FilesChanged>,
    options: ViewOptions,
    running: Option<Running>,
    failure: Option<ViewerError>,
}

impl ApplicationHandler<FilesChanged> for App {
    fn resumed(&mut self, event_loop: &ActiveEventLoop) {
        if self.running.is_some() {
            return;
        }
        match Running::new(event_loop, &self.options, self.proxy.clone()) {
            Ok(running) => self.running = Some(running),
            Err(e) => {
                self.failure = Some(e);
                event_loop.exit();
            }
        }
    }

    fn user_event(&mut self, _: &ActiveEventLoop, _: FilesChanged) {
        if let Some(running) = &mut self.running {
            running.apply_reload();
        }
    }

    fn window_event(&mut self, event_loop: &ActiveEventLoop, _: WindowId, event: WindowEvent) {
        let Some(running) = &mut self.running else {
            return;
        };
        match event {
            WindowEvent::CloseRequested => event_loop.exit(),
            WindowEvent::Resized(size) => running.resize(size),
            WindowEvent::RedrawRequested => match running.frame() {
                Ok(FrameResult::Continue) => {}
                Ok(FrameResult::Done) => event_loop.exit(),
                Err(e) => {
                    self.failure = Some(e);
                    event_loop.exit();
                }
            },
            other => {
                if running.input.handle(&other) == Some(Command::Quit) {
                    event_loop.exit();
                } else {
                    running.window.request_redraw();
                }
            }
        }
    }

    fn about_to_wait(&mut self, _: &ActiveEventLoop) {
        if let Some(running) = &mut self.running
            && running.wants_frames()
        {
            running.window.request_redraw();
        }
    }
}

/// Keys that do something other than move the camera.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Command {
    Quit,
    TogglePause,
    Slower,
    Faster,
    Screenshot,
    ToggleHelp,
}

/// Input gathered between frames.
#[derive(Default)]
struct Input {
    camera: CameraInput,
    commands: Vec<Command>,
    cursor: Option<Vec2>,
    orbiting: bool,
    panning: bool,
    held: std::collections::HashSet<KeyCode>,
}

impl Input {
    /// Records an event; returns a command that must act at once (quitting).
    fn handle(&mut self, event: &WindowEvent) -> Option<Command> {
        match event {
            WindowEvent::CursorMoved { position, .. } => {
                let position = Vec2::new(position.x as f32, position.y as f32);
                if let Some(last) = self.cursor {
                    let delta = position - last;
                    if self.orbiting {
                        self.camera.orbit_drag += delta;
                    }
                    if self.panning {
                        self.camera.pan_drag += delta;
                    }
                }
                self.cursor = Some(position);
            }
            WindowEvent::MouseInput { state, button, .. } => {
                let pressed = *state == ElementState::Pressed;
                match button {
                    MouseButton::Left => self.orbiting = pressed,
                    MouseButton::Right | MouseButton::Middle => self.panning = pressed,
                    _ => {}
                }
            }
            WindowEvent::MouseWheel { delta, .. } => {
                self.camera.zoom_steps += match delta {
                    MouseScrollDelta::LineDelta(_, lines) => *lines,
                    MouseScrollDelta::PixelDelta(pixels) => pixels.y as f32 / 40.0,
                };
            }
            WindowEvent::KeyboardInput { event, .. } => {
                let PhysicalKey::Code(code) = event.physical_key else {
                    return None;
                };
                if event.state == ElementState::Released {
                    self.held.remove(&code);
                    return None;
                }
                self.held.insert(code);
                if event.repeat {
                    return None;
                }
                let command = match code {
                    KeyCode::Escape => return Some(Command::Quit),
                    KeyCode::KeyF => {
                        self.camera.frame_all = true;
                        None
                    }
                    KeyCode::KeyR => {
                        self.camera.reset = true;
                        None
                    }
                    KeyCode::Tab => {
                        self.camera.toggle_fly = true;
                        None
                    }
                    KeyCode::Space => Some(Command::TogglePause),
                    KeyCode::BracketLeft => Some(Command::Slower),
                    KeyCode::BracketRight => Some(Command::Faster),
                    KeyCode::KeyP => Some(Command::Screenshot),
                    KeyCode::KeyH => Some(Command::ToggleHelp),
                    _ => None,
                };
                self.commands.extend(command);
            }
            _ => {}
        }
        None
    }

    /// Held movement keys as a fly direction (x right, y up, z forward).
    fn fly_move(&self) -> Vec3 {
        let axis = |plus: KeyCode, minus: KeyCode| {
            f32::from(u8::from(self.held.contains(&plus)))
                - f32::from(u8::from(self.held.contains(&minus)))
        };
        Vec3::new(
            axis(KeyCode::KeyD, KeyCode::KeyA),
            axis(KeyCode::KeyE, KeyCode::KeyQ),
            axis(KeyCode::KeyW, KeyCode::KeyS),
        )
    }

    fn take(&mut self) -> (CameraInput, Vec<Command>) {
        let mut camera = std::mem::take(&mut self.camera);
        camera.fly_move = self.fly_move();
        (camera, std::mem::take(&mut self.commands))
    }
}

enum FrameResult {
    Continue,
    Done,
}

struct Running {
    window: Arc<Window>,
    surface: wgpu::Surface<'static>,
    config: wgpu::SurfaceConfiguration,
    gpu: Gpu,
    attachments: Attachments,
    target: TargetFormat,
    color_mode: ColorMode,
    msaa: u32,
    world: World,
    schedule: bevy_ecs::schedule::Schedule,
    reloader: Reloader,
    controller: CameraController,
    input: Input,
    scene_name: String,
    paused: bool,
    speed: f64,
    show_help: bool,
    last_frame: Option<Instant>,
    frames_drawn: u32,
    frames: Option<u32>,
    screenshot: Option<PathBuf>,
    screenshots_taken: u32,
}

impl Running {
    fn new(
        event_loop: &ActiveEventLoop,
        options: &ViewOptions,
        proxy: EventLoopProxy<FilesChanged>,
    ) -> Result<Self, ViewerError> {
        let attributes = Window::default_attributes()
            .with_title("phong")
            .with_inner_size(PhysicalSize::new(options.size.0, options.size.1));
        let window = Arc::new(
            event_loop
                .create_window(attributes)
                .map_err(|e| ViewerError::NoDisplay(e.to_string()))?,
        );
        let display = Box::new(event_loop.owned_display_handle());
        let instance = wgpu::Instance::new(
            wgpu::InstanceDescriptor::new_with_display_handle_from_env(display),
        );
        let surface = instance
            .create_surface(window.clone())
            .map_err(|e| ViewerError::Other(format!("cannot draw into the window: {e}")))?;
        let gpu = Gpu::with_instance(instance, Some(&surface))?;

        let mut world = World::new();
        let reloader = Reloader::start(&options.scene, &mut world, move || {
            let _ = proxy.send_event(FilesChanged);
        });
        if let Some(problems) = reloader.error() {
            eprintln!("{problems}");
        }
        let color_mode = world
            .get_resource::<SceneLook>()
            .map_or(ColorMode::Direct, |l| l.color);
        let size = window.inner_size();
        let config = surface_config(&surface, &gpu, color_mode, size)?;
        let target = target_format(&gpu, config.format, options.msaa);
        world.insert_resource(PhongRenderer::new(
            &gpu.device,
            &gpu.queue,
            target,
            color_mode,
        ));
        let mut schedule = crate::ecs::frame_schedule();
        render::add_systems(&mut schedule);
        let controller = controller_for(&mut world);
        let scene_name = options
            .scene
            .file_name()
            .map_or_else(|| "scene".into(), |n| n.to_string_lossy().into_owned());
        let running = Self {
            attachments: Attachments::new(&gpu.device, target, (config.width, config.height)),
            window,
            surface,
            config,
            gpu,
            target,
            color_mode,
            msaa: options.msaa,
            world,
            schedule,
            reloader,
            controller,
            input: Input::default(),
            scene_name,
            paused: false,
            speed: 1.0,
            show_help: false,
            last_frame: None,
            frames_drawn: 0,
            frames: options.frames,
            screenshot: options.screenshot.clone(),
            screenshots_taken: 0,
        };
        running.update_title();
        running.window.request_redraw();
        Ok(running)
    }

    fn resize(&mut self, size: PhysicalSize<u32>) {
        // A minimised window has no area: keep the old surface until it comes back.
        if size.width == 0 || size.height == 0 {
            return;
        }
        self.config.width = size.width;
        self.config.height = size.height;
        self.surface.configure(&self.gpu.device, &self.config);
        self.attachments =
            Attachments::new(&self.gpu.device, self.target, (size.width, size.height));
        self.window.request_redraw();
    }

    fn animated(&mut self) -> bool {
        self.world
            .query_filtered::<(), With<Animated>>()
            .iter(&self.world)
            .next()
            .is_some()
    }

    /// Whether the next frame must come without waiting for input: a scripted run, moving
    /// animation, or a camera still gliding to where the user sent it.
    fn wants_frames(&mut self) -> bool {
        self.frames.is_some()
            || (!self.paused && self.animated())
            || !self.controller.is_settled()
            || self.input.fly_move() != Vec3::ZERO
    }

    fn apply_reload(&mut self) {
        let Some(outcome) = self.reloader.poll(&mut self.world) else {
            return;
        };
        match outcome {
            ReloadOutcome::Applied {
                changed_files,
                report,
                took,
            } => {
                let files: Vec<String> = changed_files
                    .iter()
                    .map(|f| f.display().to_string())
                    .collect();
                log::info!(
                    "reloaded in {:.1} ms ({}): {} spawned, {} updated, {} despawned{}",
                    took.as_secs_f64() * 1e3,
                    files.join(", "),
                    report.spawned,
                    report.updated,
                    report.despawned,
                    if report.camera_changed {
                        ", camera from the scene file"
                    } else {
                        ""
                    }
                );
                eprintln!(
                    "reloaded {} in {:.1} ms",
                    files.join(", "),
                    took.as_secs_f64() * 1e3
                );
                if report.camera_changed {
                    self.controller = controller_for(&mut self.world);
                }
                if let Err(e) = self.follow_color_mode() {
                    eprintln!("error: {e}");
                }
            }
            ReloadOutcome::Failed(problems) => {
                eprintln!("{problems}\n(keeping the last good scene)")
            }
        }
        self.update_title();
        self.window.request_redraw();
    }

    /// A reload that switched between the direct and the sRGB pipeline needs another surface
    /// format, and so a new renderer (which takes everything from the World afresh).
    fn follow_color_mode(&mut self) -> Result<(), ViewerError> {
        let mode = self.world.resource::<SceneLook>().color;
        if mode == self.color_mode {
            return Ok(());
        }
        self.config = surface_config(&self.surface, &self.gpu, mode, self.window.inner_size())?;
        self.target = target_format(&self.gpu, self.config.format, self.msaa);
        self.attachments = Attachments::new(
            &self.gpu.device,
            self.target,
            (self.config.width, self.config.height),
        );
        self.world.insert_resource(PhongRenderer::new(
            &self.gpu.device,
            &self.gpu.queue,
            self.target,
            mode,
        ));
        self.color_mode = mode;
        Ok(())
    }

    fn update_title(&self) {
        let mut title = format!("phong — {}", self.scene_name);
        if self.paused {
            title.push_str(" — paused");
        }
        if self.speed != 1.0 {
            title.push_str(&format!(" — time ×{}", self.speed));
        }
        if let Some(problems) = self.reloader.error() {
            let first = problems
                .0
                .first()
                .map(ToString::to_string)
                .unwrap_or_default();
            title.push_str(&format!(" — ERROR: {first}"));
        }
        if self.show_help {
            title.push_str(&format!(" — {CONTROLS}"));
        } else {
            title.push_str(" — H for help");
        }
        self.window.set_title(&title);
    }

    fn frame(&mut self) -> Result<FrameResult, ViewerError> {
        let now = Instant::now();
        let dt = match (self.frames, self.last_frame) {
            (Some(_), _) => SCRIPTED_FRAME_SECONDS,
            (None, Some(last)) => now.duration_since(last).as_secs_f64(),
            (None, None) => 0.0,
        };
        self.last_frame = Some(now);
        let (camera_input, commands) = self.input.take();
        let mut screenshot_now = false;
        for command in commands {
            match command {
                Command::TogglePause => self.paused = !self.paused,
                Command::Slower => self.speed /= 2.0,
                Command::Faster => self.speed *= 2.0,
                Command::Screenshot => screenshot_now = true,
                Command::ToggleHelp => self.show_help = !self.show_help,
                Command::Quit => {}
            }
            self.update_title();
        }
        // The first frame shows time zero, like `phong render --time 0`.
        if !self.paused && self.frames_drawn > 0 && self.animated() {
            self.world.resource_mut::<SceneClock>().seconds += dt * self.speed;
        }
        self.move_camera(&camera_input, dt);
        self.schedule.run(&mut self.world);

        let frame = match self.surface.get_current_texture() {
            wgpu::CurrentSurfaceTexture::Success(frame)
            | wgpu::CurrentSurfaceTexture::Suboptimal(frame) => frame,
            wgpu::CurrentSurfaceTexture::Outdated | wgpu::CurrentSurfaceTexture::Lost => {
                self.surface.configure(&self.gpu.device, &self.config);
                self.window.request_redraw();
                return Ok(FrameResult::Continue);
            }
            _ => return Ok(FrameResult::Continue),
        };
        let output = frame.texture.create_view(&Default::default());
        let mut encoder = self.gpu.device.create_command_encoder(&Default::default());
        let (color, resolve, depth) = self.attachments.views(&output);
        let size = self.attachments.size;
        self.world
            .resource_scope(|world, mut renderer: Mut<PhongRenderer>| {
                renderer.draw(world, &mut encoder, color, resolve, depth, size);
            });
        self.frames_drawn += 1;
        let last_scripted = self.frames.is_some_and(|n| self.frames_drawn >= n);
        if screenshot_now || (last_scripted && self.screenshot.is_some()) {
            let image = self.read_frame(encoder, &frame.texture)?;
            let path = self
                .screenshot
                .clone()
                .filter(|_| last_scripted)
                .unwrap_or_else(|| {
                    self.screenshots_taken += 1;
                    PathBuf::from(format!("phong-screenshot-{}.png", self.screenshots_taken))
                });
            image
                .save(&path)
                .map_err(|e| ViewerError::Other(format!("cannot write {}: {e}", path.display())))?;
            eprintln!("wrote {}", path.display());
        } else {
            self.gpu.queue.submit([encoder.finish()]);
        }
        self.window.pre_present_notify();
        self.gpu.queue.present(frame);
        Ok(if last_scripted {
            FrameResult::Done
        } else {
            FrameResult::Continue
        })
    }

    /// The pixels of the frame just recorded: copied from the surface where it allows, else
    /// drawn once more offscreen in the same format.
    fn read_frame(
        &mut self,
        mut encoder: wgpu::CommandEncoder,
        surface_texture: &wgpu::Texture,
    ) -> Result<image::RgbaImage, ViewerError> {
        let (device, queue) = (&self.gpu.device, &self.gpu.queue);
        if self.config.usage.contains(wgpu::TextureUsages::COPY_SRC) {
            return Ok(render::read_texture(
                device,
                queue,
                encoder,
                surface_texture,
            )?);
        }
        let offscreen = OffscreenTarget::new(device, self.target, self.attachments.size);
        let (color, resolve, depth) = offscreen.views();
        let size = self.attachments.size;
        self.world
            .resource_scope(|world, mut renderer: Mut<PhongRenderer>| {
                renderer.draw(world, &mut encoder, color, resolve, depth, size);
            });
        Ok(offscreen.read_back(device, queue, encoder)?)
    }

    fn move_camera(&mut self, input: &CameraInput, dt: f64) {
        let bounds = if input.frame_all {
            scene_bounds(&mut self.world)
        } else {
            None
        };
        let mut cameras = self.world.query::<&mut Camera>();
        let Some(mut camera) = cameras.iter_mut(&mut self.world).next() else {
            return;
        };
        let view = ViewInfo {
            fov_y_degrees: camera.fov_y_degrees,
            aspect: self.config.width as f32 / self.config.height.max(1) as f32,
            viewport_height_px: self.config.height as f32,
            scene_bounds: bounds,
        };
        self.controller.update(input, dt, &view);
        let moved = Camera {
            eye: self.controller.eye(),
            target: self.controller.target(),
            up: self.controller.up(),
            ..*camera
        };
        camera.set_if_neq(moved);
    }
}

fn controller_for(world: &mut World) -> CameraController {
    let mut cameras = world.query::<&Camera>();
    let camera = cameras.iter(world).next().copied().unwrap_or(Camera {
        eye: Vec3::new(0.0, 0.0, 3.0),
        target: Vec3::ZERO,
        up: Vec3::Y,
        fov_y_degrees: 45.0,
        near: 0.1,
        far: 100.0,
    });
    CameraController::new(camera.eye, camera.target, camera.up)
}

/// The pass's target for a surface format, at the asked sample count where the format allows.
fn target_format(gpu: &Gpu, color: wgpu::TextureFormat, msaa: u32) -> TargetFormat {
    let supported = gpu
        .adapter
        .get_texture_format_features(color)
        .flags
        .sample_count_supported(msaa);
    TargetFormat {
        color,
        sample_count: if msaa > 1 && supported { msaa } else { 1 },
    }
}

/// The surface format matching the colour mode: a plain 8-bit one for the original program's
/// direct look, an sRGB one for the linear pipeline.
fn surface_config(
    surface: &wgpu::Surface<'_>,
    gpu: &Gpu,
    mode: ColorMode,
    size: PhysicalSize<u32>,
) -> Result<wgpu::SurfaceConfiguration, ViewerError> {
    let caps = surface.get_capabilities(&gpu.adapter);
    let wants_srgb = mode == ColorMode::Srgb;
    let format = caps
        .formats
        .iter()
        .copied()
        .find(|f| {
            f.is_srgb() == wants_srgb
                && matches!(
                    f,
                    wgpu::TextureFormat::Bgra8Unorm
                        | wgpu::TextureFormat::Rgba8Unorm
                        | wgpu::TextureFormat::Bgra8UnormSrgb
                        | wgpu::TextureFormat::Rgba8UnormSrgb
                )
        })
        .or_else(|| caps.formats.first().copied())
        .ok_or_else(|| ViewerError::Other("the window offers no surface format".into()))?;
    // Screenshots copy the presented image back; where the surface cannot be copied, P is off.
    let usage =
        wgpu::TextureUsages::RENDER_ATTACHMENT | (caps.usages & wgpu::TextureUsages::COPY_SRC);
    let config = wgpu::SurfaceConfiguration {
        usage,
        format,
        width: size.width.max(1),
        height: size.height.max(1),
        color_space: wgpu::SurfaceColorSpace::Auto,
        present_mode: wgpu::PresentMode::AutoVsync,
        desired_maximum_frame_latency: 2,
        alpha_mode: caps
            .alpha_modes
            .first()
            .copied()
            .unwrap_or(wgpu::CompositeAlphaMode::Auto),
        view_formats: vec![],
    };
    surface.configure(&gpu.device, &config);
    Ok(config)
}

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

use crate::camera::CameraInput;
use crate::ecs::Interact;
use crate::ecs::components::{
    Animated, Camera, CameraRig, FrameInput, Meshes, Playback, SceneLook, Textures,
};
use crate::reload::{HotReload, ReloadOutcome, Reloader, apply_reload};
use crate::render::{self, Attachments, Gpu, OffscreenTarget, PhongRenderer, TargetFormat};
use crate::scene::ColorMode;

/// The keys, as `--help`, the README and the H key show them.
pub const CONTROLS: &str = "left-drag orbit · right/middle-drag pan · wheel zoom · F frame all · R reset view · \
Space pause · [ ] slower/faster · P screenshot · Tab fly mode (WASD, Q/E down/up, drag to look) · H help · Esc quit";

/// Frames per second of scene time when `--frames` is given, so scripted runs are
/// reproducible: frame k shows k / 60 s, as `phong render --time` does.
pub const SCRIPTED_FRAMES_PER_SECOND: f64 = 60.0;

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
        // The reload itself runs in the next frame's schedule.
        if let Some(running) = &self.running {
            running.window.request_redraw();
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
    /// The scene, with the camera rig, playback and hot reload as resources.
    world: World,
    schedule: bevy_ecs::schedule::Schedule,
    input: Input,
    scene_name: String,
    show_help: bool,
    /// When the first frame was drawn: scene time is worked from the time since.
    first_frame: Option<Instant>,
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

        // What the first frames show if the scene is broken at launch: the background, until
        // a fixed version loads.
        let mut world = World::new();
        world.insert_resource(SceneLook::default());
        world.insert_resource(Meshes::default());
        world.insert_resource(Textures::default());
        let reloader = Reloader::start(&options.scene, &mut world, move || {
            let _ = proxy.send_event(FilesChanged);
        });
        if let Some(problems) = reloader.error() {
            eprintln!("{problems}");
        }
        world.insert_resource(HotReload::new(reloader));
        world.insert_resource(Playback::default());
        world.insert_resource(FrameInput::default());
        if let Some(camera) = world.query::<&Camera>().iter(&world).next().copied() {
            world.insert_resource(CameraRig::from_camera(&camera));
        }
        let color_mode = world
            .get_resource::<SceneLook>()
            .map_or(ColorMode::Direct, |l| l.color);
        let config = surface_config(&surface, &gpu, color_mode, window.inner_size())?;
        let target = target_format(&gpu, config.format, options.msaa);
        world.insert_resource(PhongRenderer::new(
            &gpu.device,
            &gpu.queue,
            target,
            color_mode,
        ));
        let mut schedule = crate::ecs::frame_schedule();
        schedule.add_systems(apply_reload.before(Interact));
        crate::ecs::add_interactive_systems(&mut schedule);
        render::add_systems(&mut schedule);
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
            input: Input::default(),
            scene_name,
            show_help: false,
            first_frame: None,
            last_frame: None,
            frames_drawn: 0,
            frames: options.frames,
            screenshot: options.screenshot.clone(),
            screenshots_taken: 0,
        };
        running.update_title(None);
        running.window.request_redraw();
        Ok(running)
    }

    fn resize(&mut self, size: PhysicalSize<u32>) {
        // A minimised window has no area: keep the old surface until it comes back.
        if size.width == 0 || size.height == 0 {
            return;
        }
        // A window larger than the device's largest texture is drawn at that size, stretched.
        let largest = self.gpu.device.limits().max_texture_dimension_2d;
        self.config.width = size.width.min(largest);
        self.config.height = size.height.min(largest);
        self.surface.configure(&self.gpu.device, &self.config);
        self.attachments = Attachments::new(
            &self.gpu.device,
            self.target,
            (self.config.width, self.config.height),
        );
        self.window.request_redraw();
    }

    /// Whether the next frame must come without waiting for input: a scripted run, moving
    /// animation, or a camera still gliding to where the user sent it.
    fn wants_frames(&mut self) -> bool {
        let playing = !self.world.resource::<Playback>().is_paused()
            && self
                .world
                .query_filtered::<(), With<Animated>>()
                .iter(&self.world)
                .next()
                .is_some();
        let gliding = self
            .world
            .get_resource::<CameraRig>()
            .is_some_and(|rig| !rig.0.is_settled());
        self.frames.is_some() || playing || gliding || self.input.fly_move() != Vec3::ZERO
    }

    /// After a frame's reload: report it, and follow a change of colour pipeline.
    fn after_reload(&mut self, outcome: &ReloadOutcome) -> Result<(), ViewerError> {
        eprintln!("{outcome}");
        if self.follow_color_mode()? {
            // The new renderer has nothing yet: this frame's uploads must run again for it,
            // with the frame's input already spent.
            let mut input = self.world.resource_mut::<FrameInput>();
            input.camera = CameraInput::default();
            input.dt = 0.0;
            self.schedule.run(&mut self.world);
        }
        let error = self.world.resource_mut::<HotReload>().error();
        self.update_title(error.as_ref());
        Ok(())
    }

    /// A reload that switched between the direct and the sRGB pipeline needs another surface
    /// format, and so a new renderer (which takes everything from the World afresh); returns
    /// whether it made one.
    fn follow_color_mode(&mut self) -> Result<bool, ViewerError> {
        let mode = self.world.resource::<SceneLook>().color;
        if mode == self.color_mode {
            return Ok(false);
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
        Ok(true)
    }

    fn update_title(&self, error: Option<&crate::error::Problems>) {
        let playback = self.world.resource::<Playback>();
        let mut title = format!("phong — {}", self.scene_name);
        if playback.is_paused() {
            title.push_str(" — paused");
        }
        if playback.speed() != 1.0 {
            title.push_str(&format!(" — time ×{}", playback.speed()));
        }
        if let Some(first) = error.and_then(|p| p.0.first()) {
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
        // The first frame shows time zero, like `phong render --time 0`.
        let elapsed = now.duration_since(*self.first_frame.get_or_insert(now));
        let dt = match (self.frames, self.last_frame) {
            (_, None) => 0.0,
            (Some(_), Some(_)) => 1.0 / SCRIPTED_FRAMES_PER_SECOND,
            (None, Some(last)) => now.duration_since(last).as_secs_f64(),
        };
        self.last_frame = Some(now);
        // Counted in frames drawn, so a frame the surface dropped does not skip a moment.
        let scripted_time = self
            .frames
            .map(|_| f64::from(self.frames_drawn) / SCRIPTED_FRAMES_PER_SECOND);
        let (camera_input, commands) = self.input.take();
        let mut screenshot_now = false;
        for command in &commands {
            let mut playback = self.world.resource_mut::<Playback>();
            match command {
                Command::TogglePause => playback.toggle_pause(elapsed),
                Command::Slower => playback.scale_speed(elapsed, 0.5),
                Command::Faster => playback.scale_speed(elapsed, 2.0),
                Command::Screenshot => screenshot_now = true,
                Command::ToggleHelp => self.show_help = !self.show_help,
                Command::Quit => {}
            }
        }
        if !commands.is_empty() {
            let error = self.world.resource_mut::<HotReload>().error();
            self.update_title(error.as_ref());
        }
        *self.world.resource_mut::<FrameInput>() = FrameInput {
            camera: camera_input,
            dt,
            elapsed,
            scripted_time,
            viewport: (self.config.width, self.config.height),
        };
        self.schedule.run(&mut self.world);
        if let Some(outcome) = self.world.resource_mut::<HotReload>().take_outcome() {
            self.after_reload(&outcome)?;
        }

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
        let views = self.attachments.views(&output);
        self.world
            .resource_scope(|world, mut renderer: Mut<PhongRenderer>| {
                renderer.draw(world, &mut encoder, views);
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
        // Removal events are read within the frame they happen; without this they pile up.
        self.world.clear_trackers();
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
        let views = offscreen.views();
        self.world
            .resource_scope(|world, mut renderer: Mut<PhongRenderer>| {
                renderer.draw(world, &mut encoder, views);
            });
        Ok(offscreen.read_back(device, queue, encoder)?)
    }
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

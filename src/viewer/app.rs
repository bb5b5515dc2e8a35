//! The viewer's state between frames: the World with its schedule and renderer, the window's
//! surface, gathered input, and what a frame does with them.
//!
//! A frame acquires the surface texture first; only then does it take the gathered input and
//! run the schedule, so input that arrives while no frame can be drawn waits for the next one.
//! One-shot commands (screenshots) stay pending until a frame is presented.

use std::path::PathBuf;
use std::sync::Arc;

use bevy_ecs::prelude::*;
use glam::Vec3;
use winit::dpi::PhysicalSize;
use winit::event_loop::{ActiveEventLoop, EventLoopProxy};
use winit::window::Window;

use super::input::{Command, FrameClock, Input};
use super::surface::{Acquired, WindowSurface};
use super::{CONTROLS, FilesChanged, ViewOptions, ViewerError};
use crate::assets::Limits;
use crate::core::camera::CameraInput;
use crate::core::color::ColorMode;
use crate::core::error::Problems;
use crate::ecs::Interact;
use crate::ecs::components::{
    Animated, CameraRig, FrameInput, Meshes, Playback, SceneLook, Textures,
};
use crate::reload::{HotReload, ReloadOutcome, Reloader, apply_reload};
use crate::render::{self, Gpu, OffscreenTarget, PhongRenderer, RenderError};

pub(super) enum FrameResult {
    Continue,
    Done,
}

pub(super) struct Viewer {
    gpu: Gpu,
    surface: WindowSurface,
    color_mode: ColorMode,
    /// The scene, with the camera rig, playback and hot reload in it.
    world: World,
    schedule: Schedule,
    pub input: Input,
    clock: FrameClock,
    scene_name: String,
    show_help: bool,
    frames_presented: u32,
    /// Present this many frames, then stop (a scripted run).
    frames: Option<u32>,
    /// Where a scripted run saves its last frame.
    screenshot: Option<PathBuf>,
    /// P was pressed: the next presented frame is saved.
    screenshot_pending: bool,
    screenshots_taken: u32,
    /// The latest thing the graphics device refused, shown in the title.
    device_problem: Option<String>,
}

impl Viewer {
    pub fn new(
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

        let world = scene_world(&options.scene, gpu.asset_limits(), proxy);
        let color_mode = world.resource::<SceneLook>().color;
        let surface = WindowSurface::new(&gpu, window, surface, color_mode, options.msaa)?;
        let mut viewer = Self {
            gpu,
            surface,
            color_mode,
            world,
            schedule: frame_schedule(),
            input: Input::default(),
            clock: FrameClock::new(options.frames.is_some()),
            scene_name: options
                .scene
                .file_name()
                .map_or_else(|| "scene".into(), |n| n.to_string_lossy().into_owned()),
            show_help: false,
            frames_presented: 0,
            frames: options.frames,
            screenshot: options.screenshot.clone(),
            screenshot_pending: false,
            screenshots_taken: 0,
            device_problem: None,
        };
        viewer.insert_renderer()?;
        viewer.update_title();
        viewer.window().request_redraw();
        Ok(viewer)
    }

    pub fn window(&self) -> &Window {
        self.surface.window()
    }

    pub fn resize(&mut self, size: PhysicalSize<u32>) {
        self.surface.resize(&self.gpu, size);
    }

    /// Whether the next frame must come without waiting for input: a scripted run, moving
    /// animation, or a camera still gliding to where the user sent it.
    pub fn wants_frames(&mut self) -> bool {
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

    pub fn frame(&mut self) -> Result<FrameResult, ViewerError> {
        if self.gpu.is_lost() {
            let why = self.gpu.take_errors().join("; ");
            return Err(ViewerError::Render(RenderError::Device(why)));
        }
        let frame = match self.surface.acquire(&self.gpu) {
            Acquired::Frame(frame) => frame,
            Acquired::Retry => {
                self.window().request_redraw();
                return Ok(FrameResult::Continue);
            }
            Acquired::Hidden => return Ok(FrameResult::Continue),
        };
        let (camera_input, commands) = self.input.take();
        let input =
            self.clock
                .frame_input(camera_input, self.frames_presented, self.surface.size());
        self.apply_commands(&commands, input.elapsed);
        *self.world.resource_mut::<FrameInput>() = input;
        self.schedule.run(&mut self.world);
        let outcomes = self.world.non_send_mut::<HotReload>().take_outcomes();
        if !outcomes.is_empty() && self.after_reload(&outcomes)? {
            // The frame was acquired in the old colour mode's format: draw the new one next.
            drop(frame);
            self.window().request_redraw();
            return Ok(FrameResult::Continue);
        }

        let output = frame.texture.create_view(&Default::default());
        let mut encoder = self.gpu.device.create_command_encoder(&Default::default());
        self.world
            .resource_scope(|world, mut renderer: Mut<PhongRenderer>| {
                renderer.draw(world, &mut encoder, self.surface.views(&output));
            });
        let last_scripted = self.frames.is_some_and(|n| self.frames_presented + 1 >= n);
        let save_to = if last_scripted && self.screenshot.is_some() {
            self.screenshot.clone()
        } else if self.screenshot_pending {
            Some(self.next_screenshot_path())
        } else {
            None
        };
        let image = match save_to {
            Some(path) => Some((self.read_frame(encoder, &frame.texture)?, path)),
            None => {
                self.gpu.queue.submit([encoder.finish()]);
                None
            }
        };
        if self.device_refused_something() {
            // The window keeps showing the last good frame.
            return Ok(FrameResult::Continue);
        }
        if let Some((image, path)) = image {
            image
                .save(&path)
                .map_err(|e| ViewerError::Other(format!("cannot write {}: {e}", path.display())))?;
            eprintln!("wrote {}", path.display());
        }
        self.window().pre_present_notify();
        self.gpu.queue.present(frame);
        self.frames_presented += 1;
        self.screenshot_pending = false;
        // Removal events are read within the frame they happen; without this they pile up.
        self.world.clear_trackers();
        Ok(if last_scripted {
            FrameResult::Done
        } else {
            FrameResult::Continue
        })
    }

    /// Reports what the device refused while drawing the frame just recorded, in stderr and the
    /// title; returns whether there was anything, so the frame is not shown.
    fn device_refused_something(&mut self) -> bool {
        let problems = self.world.resource_mut::<PhongRenderer>().take_problems();
        if problems.is_empty() {
            return false;
        }
        for problem in &problems {
            eprintln!("error: {problem}");
        }
        self.device_problem = problems.into_iter().next();
        self.update_title();
        true
    }

    fn apply_commands(&mut self, commands: &[Command], now: std::time::Duration) {
        for command in commands {
            let mut playback = self.world.resource_mut::<Playback>();
            match command {
                Command::TogglePause => playback.toggle_pause(now),
                Command::Slower => playback.scale_speed(now, 0.5),
                Command::Faster => playback.scale_speed(now, 2.0),
                Command::Screenshot => self.screenshot_pending = true,
                Command::ToggleHelp => self.show_help = !self.show_help,
                Command::Quit => {}
            }
        }
        if !commands.is_empty() {
            self.update_title();
        }
    }

    /// After a frame's reload: report it, and follow a change of colour pipeline. Returns
    /// whether the surface changed format, so the frame in hand cannot be drawn.
    fn after_reload(&mut self, outcomes: &[ReloadOutcome]) -> Result<bool, ViewerError> {
        for outcome in outcomes {
            eprintln!("{outcome}");
        }
        let mode = self.world.resource::<SceneLook>().color;
        let switched = mode != self.color_mode;
        if switched {
            self.surface.set_color_mode(&self.gpu, mode)?;
            self.color_mode = mode;
            // A new renderer has nothing yet: it takes everything from the World on its first
            // upload.
            self.insert_renderer()?;
        }
        self.update_title();
        Ok(switched)
    }

    fn insert_renderer(&mut self) -> Result<(), ViewerError> {
        let renderer = PhongRenderer::new(&self.gpu, self.surface.target(), self.color_mode)?;
        self.world.insert_resource(renderer);
        Ok(())
    }

    fn update_title(&self) {
        let playback = self.world.resource::<Playback>();
        let mut title = format!("phong — {}", self.scene_name);
        if playback.is_paused() {
            title.push_str(" — paused");
        }
        if playback.speed() != 1.0 {
            title.push_str(&format!(" — time ×{}", playback.speed()));
        }
        let error: Option<&Problems> = self.world.non_send::<HotReload>().error();
        if let Some(first) = error.and_then(|p| p.0.first()) {
            title.push_str(&format!(" — ERROR: {first}"));
        } else if let Some(problem) = &self.device_problem {
            title.push_str(&format!(" — GPU ERROR: {problem}"));
        }
        if self.show_help {
            title.push_str(&format!(" — {CONTROLS}"));
        } else {
            title.push_str(" — H for help");
        }
        self.window().set_title(&window_title(&title));
    }

    fn next_screenshot_path(&mut self) -> PathBuf {
        self.screenshots_taken += 1;
        PathBuf::from(format!("phong-screenshot-{}.png", self.screenshots_taken))
    }

    /// The pixels of the frame just recorded: copied from the surface where it allows, else
    /// drawn once more offscreen in the same format.
    fn read_frame(
        &mut self,
        mut encoder: wgpu::CommandEncoder,
        surface_texture: &wgpu::Texture,
    ) -> Result<image::RgbaImage, ViewerError> {
        let (device, queue) = (&self.gpu.device, &self.gpu.queue);
        if self.surface.copyable() {
            return Ok(render::read_texture(
                device,
                queue,
                encoder,
                surface_texture,
            )?);
        }
        let offscreen = OffscreenTarget::new(device, self.surface.target(), self.surface.size());
        self.world
            .resource_scope(|world, mut renderer: Mut<PhongRenderer>| {
                renderer.draw(world, &mut encoder, offscreen.views());
            });
        Ok(offscreen.read_back(device, queue, encoder)?)
    }
}

/// The World the viewer starts with: the scene (or, broken at launch, the background alone
/// until a fixed version loads), the reloader watching its files, playback and the camera rig.
fn scene_world(
    scene: &std::path::Path,
    limits: Limits,
    proxy: EventLoopProxy<FilesChanged>,
) -> World {
    let mut world = World::new();
    world.insert_resource(SceneLook::default());
    world.insert_resource(Meshes::default());
    world.insert_resource(Textures::default());
    let reloader = Reloader::start(scene, limits, &mut world, move || {
        let _ = proxy.send_event(FilesChanged);
    });
    if let Some(problems) = reloader.error() {
        eprintln!("{problems}");
    }
    world.insert_non_send(HotReload::new(reloader));
    world.insert_resource(Playback::default());
    world.insert_resource(FrameInput {
        camera: CameraInput::default(),
        ..FrameInput::default()
    });
    crate::ecs::rig_from_scene_camera(&mut world);
    world
}

/// The viewer's frame: reload, then the interactive and scene systems, then the uploads.
fn frame_schedule() -> Schedule {
    let mut schedule = crate::ecs::frame_schedule();
    schedule.add_systems(apply_reload.before(Interact));
    crate::ecs::add_interactive_systems(&mut schedule);
    render::add_systems(&mut schedule);
    schedule
}

/// The longest title the viewer sets: window managers cut longer ones anyway.
const MAX_TITLE_CHARS: usize = 200;

/// `text` as a window title: control characters (winit refuses a NUL, and a message quoting a
/// broken file may hold any byte) shown as U+FFFD, and the length kept within
/// [`MAX_TITLE_CHARS`].
fn window_title(text: &str) -> String {
    let mut title: String = text
        .chars()
        .map(|c| if c.is_control() { '\u{FFFD}' } else { c })
        .take(MAX_TITLE_CHARS)
        .collect();
    if text.chars().count() > MAX_TITLE_CHARS {
        title.pop();
        title.push('…');
    }
    title
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn titles_hold_no_control_characters_and_stay_short() {
        assert_eq!(window_title("a\0b\nc"), "a\u{FFFD}b\u{FFFD}c");
        let long = "x".repeat(500);
        let title = window_title(&long);
        assert_eq!(title.chars().count(), MAX_TITLE_CHARS);
        assert!(title.ends_with('…'));
        assert_eq!(window_title("phong — scene.ron"), "phong — scene.ron");
    }
}

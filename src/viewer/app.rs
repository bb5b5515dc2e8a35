//! The viewer's state between frames: the World with its schedule and renderer, the window's
//! surface, gathered input, and what a frame does with them.
//!
//! A frame acquires the surface texture first; only then does it take the gathered input and
//! run the schedule, so input that arrives while no frame can be drawn waits for the next one.
//! One-shot commands (screenshots) stay pending until a frame is presented.

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::{Duration, Instant};

use bevy_ecs::prelude::*;
use glam::Vec3;
use winit::dpi::PhysicalSize;
use winit::event_loop::{ActiveEventLoop, EventLoopProxy};
use winit::window::Window;

use super::failures::PresentFailures;
use super::input::{Command, FrameClock, Input};
use super::surface::{Acquired, WindowSurface};
use super::title::{Loading, ShownTitle, TITLE_REFRESH, Title};
use super::{FilesChanged, ViewOptions, ViewerError};
use crate::assets::Limits;
use crate::core::camera::CameraInput;
use crate::core::color::ColorMode;
use crate::core::repeats::RepeatFilter;
use crate::core::terminal;
use crate::ecs::Interact;
use crate::ecs::components::{
    CameraRig, FrameInput, HeadlightsOn, Meshes, Playback, SceneLook, Textures, ViewAids,
};
use crate::output::StillFormat;
use crate::reload::{HotReload, ReloadOutcome, Reloader, apply_reload};
use crate::render::preview::{Pacing, Preview};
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
    options: ViewOptions,
    proxy: EventLoopProxy<FilesChanged>,
    scene_name: String,
    show_help: bool,
    show_timing: bool,
    /// How long the last presented frame took, input to present.
    frame_time: Option<Duration>,
    /// What the title shows now, and when it was set.
    title: ShownTitle,
    /// When the scene the viewer opened started loading.
    opened_at: Instant,
    frames_presented: u32,
    /// Present this many frames, then stop (a scripted run).
    frames: Option<u32>,
    /// Where a scripted run saves its last frame.
    screenshot: Option<PathBuf>,
    /// P was pressed: the next presented frame is saved.
    screenshot_pending: bool,
    /// The number of the last screenshot written, so the next free one is looked for after it.
    last_screenshot_number: u32,
    /// The latest thing the graphics device refused, shown in the title.
    device_problem: Option<String>,
    /// Frames in a row that could not be shown.
    failures: PresentFailures,
    /// What the viewer logs that may come every frame: said once, then counted.
    said: RepeatFilter,
    /// The grid and edges asked for, kept across scenes opened in the window.
    aids: ViewAids,
    /// How long frames take, and how small a moving one is drawn.
    pacing: Pacing,
    /// The small target moving frames are drawn in, where they must be.
    preview: Option<Preview>,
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
                .map_err(|e| ViewerError::NoDisplay(without_source_location(&e.to_string())))?,
        );
        let display = Box::new(event_loop.owned_display_handle());
        let instance = wgpu::Instance::new(
            wgpu::InstanceDescriptor::new_with_display_handle_from_env(display),
        );
        let surface = instance
            .create_surface(window.clone())
            .map_err(|e| ViewerError::Other(format!("cannot draw into the window: {e}")))?;
        let gpu = Gpu::with_instance(instance, Some(&surface))?;

        let world = scene_world(options, gpu.asset_limits(), proxy.clone())?;
        let color_mode = world.resource::<SceneLook>().color;
        let surface = WindowSurface::new(&gpu, window, surface, color_mode, options.msaa)?;
        let mut viewer = Self {
            gpu,
            surface,
            color_mode,
            world,
            schedule: frame_schedule(),
            input: Input::default(),
            clock: FrameClock::new(options.frames.is_some(), options.start_time),
            options: options.clone(),
            proxy,
            scene_name: display_name(&options.scene),
            show_help: false,
            show_timing: false,
            frame_time: None,
            title: ShownTitle::default(),
            opened_at: Instant::now(),
            frames_presented: 0,
            frames: options.frames,
            screenshot: options.screenshot.clone(),
            screenshot_pending: false,
            last_screenshot_number: 0,
            device_problem: None,
            failures: PresentFailures::default(),
            said: RepeatFilter::default(),
            aids: options.aids,
            pacing: Pacing::with_budget(options.moving_budget_seconds),
            preview: None,
        };
        viewer.insert_renderer()?;
        viewer.update_title();
        viewer.window().request_redraw();
        Ok(viewer)
    }

    /// Opens another scene or model in this window (one dropped on it): the new one loads
    /// while the window shows the background, then replaces the old.
    pub fn open(&mut self, path: PathBuf) -> Result<(), ViewerError> {
        let openable =
            crate::assets::model::is_model(&path) || crate::assets::model::is_scene_file(&path);
        if !openable {
            log::error!(
                "cannot open {}: drop a scene (.ron) or a model (.obj)",
                path.display()
            );
            return Ok(());
        }
        log::info!("opening {}", path.display());
        self.options.scene = path;
        self.world = scene_world(&self.options, self.gpu.asset_limits(), self.proxy.clone())?;
        self.world.insert_resource(self.aids);
        // Systems belong to the World they first ran in.
        self.schedule = frame_schedule();
        self.scene_name = display_name(&self.options.scene);
        self.opened_at = Instant::now();
        self.device_problem = None;
        self.follow_color_mode()?;
        self.insert_renderer()?;
        self.update_title();
        self.window().request_redraw();
        Ok(())
    }

    /// While the first load is under way, the title counts its time: when to look again.
    pub fn next_title_update(&mut self) -> Option<Instant> {
        if !self.world.non_send::<HotReload>().reloader().is_loading() {
            return None;
        }
        self.update_title();
        Some(Instant::now() + TITLE_REFRESH)
    }

    pub fn window(&self) -> &Window {
        self.surface.window()
    }

    pub fn resize(&mut self, size: PhysicalSize<u32>) {
        self.surface.resize(&self.gpu, size);
    }

    /// Whether the next frame must come without waiting for input: a scripted run, moving
    /// animation, a camera still gliding to where the user sent it, or an image still written
    /// over frames after a reload.
    pub fn wants_frames(&mut self) -> bool {
        let playing = !self.world.resource::<Playback>().is_paused()
            && self
                .world
                .run_system_cached(crate::ecs::is_animated)
                .unwrap_or(false);
        let gliding = self
            .world
            .get_resource::<CameraRig>()
            .is_some_and(|rig| !rig.0.is_settled());
        // A preview is followed by a whole frame once the camera stops.
        self.frames.is_some()
            || playing
            || gliding
            || self.pacing.previewed
            || self.input.fly_move() != Vec3::ZERO
            || (self.world.get_resource::<PhongRenderer>())
                .is_some_and(PhongRenderer::uploads_pending)
    }

    pub fn frame(&mut self) -> Result<FrameResult, ViewerError> {
        let started = Instant::now();
        if self.gpu.is_lost() {
            let why = self.gpu.take_errors().join("; ");
            return Err(ViewerError::Render(RenderError::Device(why)));
        }
        let frame = match self.surface.acquire(&self.gpu) {
            Acquired::Frame(frame) => frame,
            Acquired::Retry(why) => {
                self.not_shown(why)?;
                return Ok(FrameResult::Continue);
            }
            Acquired::Hidden => return Ok(FrameResult::Continue),
        };
        let (camera_input, commands) = self.input.take();
        let steered = camera_input != CameraInput::default();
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

        let last_scripted = self.frames.is_some_and(|n| self.frames_presented + 1 >= n);
        let save_to = self.save_to(last_scripted);
        let gliding = self
            .world
            .get_resource::<CameraRig>()
            .is_some_and(|rig| !rig.0.is_settled());
        let moving = steered || gliding;
        // A scripted run and a screenshot are drawn whole.
        let divisor = if moving && self.frames.is_none() && save_to.is_none() {
            self.pacing.divisor()
        } else {
            1
        };
        let output = frame.texture.create_view(&Default::default());
        let mut encoder = self.gpu.device.create_command_encoder(&Default::default());
        self.draw(&mut encoder, &output, divisor);
        let image = match save_to {
            Some(path) => Some((self.read_frame(encoder, &frame.texture)?, path)),
            None => {
                self.gpu.queue.submit([encoder.finish()]);
                None
            }
        };
        if let Some(problem) = self.device_refused_something() {
            // The window keeps showing the last good frame.
            self.not_shown(problem)?;
            return Ok(FrameResult::Continue);
        }
        if let Some((image, path)) = image {
            write_screenshot(&image, &path, last_scripted)?;
        }
        self.present(frame, divisor, moving, started);
        Ok(if last_scripted {
            FrameResult::Done
        } else {
            FrameResult::Continue
        })
    }

    /// Where this frame is saved, if it is: a scripted run's last frame where the script asked,
    /// a frame after P under the next free screenshot name.
    fn save_to(&mut self, last_scripted: bool) -> Option<PathBuf> {
        if last_scripted && self.screenshot.is_some() {
            self.screenshot.clone()
        } else if self.screenshot_pending {
            Some(self.next_screenshot_path())
        } else {
            None
        }
    }

    /// Records the frame into `output`: where `divisor` is above 1, drawn that many times
    /// smaller and scaled up.
    fn draw(
        &mut self,
        encoder: &mut wgpu::CommandEncoder,
        output: &wgpu::TextureView,
        divisor: u32,
    ) {
        if divisor > 1 {
            let (target, size) = (self.surface.target(), self.surface.size());
            if !self
                .preview
                .as_ref()
                .is_some_and(|p| p.fits(target, size, divisor))
            {
                self.preview = Some(Preview::new(&self.gpu, target, size, divisor));
            }
            let preview = self.preview.as_ref().expect("made above");
            self.world
                .resource_scope(|world, mut renderer: Mut<PhongRenderer>| {
                    preview.draw(&mut renderer, world, encoder, output);
                });
        } else {
            self.world
                .resource_scope(|world, mut renderer: Mut<PhongRenderer>| {
                    renderer.draw(world, encoder, self.surface.views(output));
                });
        }
    }

    /// Shows the frame recorded and takes note: the pacing's timing, the end of a run of
    /// failures, a screenshot taken, the frame time in the title.
    fn present(
        &mut self,
        frame: wgpu::SurfaceTexture,
        divisor: u32,
        moving: bool,
        started: Instant,
    ) {
        self.window().pre_present_notify();
        self.gpu.queue.present(frame);
        self.pacing.presented(divisor, moving, Instant::now());
        self.frames_presented += 1;
        if self.failures.in_a_row > 0 {
            self.failures.presented();
            self.device_problem = None;
        }
        log::trace!("frame {} presented", self.frames_presented);
        self.screenshot_pending = false;
        self.frame_time = Some(started.elapsed());
        self.update_title();
        // Removal events are read within the frame they happen; without this they pile up.
        self.world.clear_trackers();
    }

    /// Reports what the device refused while drawing the frame just recorded, in stderr (each
    /// problem once, then counted) and the title; returns the first, so the frame is not shown.
    fn device_refused_something(&mut self) -> Option<String> {
        let problems = self.world.resource_mut::<PhongRenderer>().take_problems();
        for problem in &problems {
            self.say(log::Level::Error, problem);
        }
        let first = problems.into_iter().next()?;
        self.device_problem = Some(first.clone());
        self.update_title();
        Some(first)
    }

    /// A frame that could not be shown: said (once, then counted) and in the title, tried again
    /// shortly; `Err` once too many have failed in a row.
    fn not_shown(&mut self, why: String) -> Result<(), ViewerError> {
        self.say(log::Level::Warn, &why);
        self.failures
            .failed(why, Instant::now())
            .map_err(ViewerError::CannotPresent)?;
        self.update_title();
        Ok(())
    }

    /// Logs `message` unless it was just said: a repeat is counted instead.
    fn say(&mut self, level: log::Level, message: &str) {
        if let Some(line) = self.said.admit(message, Instant::now()) {
            log::log!(level, "{line}");
        }
    }

    /// When a frame that could not be shown is to be tried again; asks for it once that is now.
    pub fn retry(&mut self) -> Option<Instant> {
        let at = self.failures.retry_at?;
        if at <= Instant::now() {
            self.failures.retry_at = None;
            self.window().request_redraw();
            return None;
        }
        Some(at)
    }

    /// What was counted but not said yet: for when the viewer closes.
    pub fn flush_repeats(&mut self) {
        for line in self.said.flush() {
            log::warn!("{line}");
        }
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
                Command::ToggleTiming => self.show_timing = !self.show_timing,
                Command::ToggleHeadlight => {
                    crate::ecs::toggle_headlight(&mut self.world);
                }
                Command::ToggleGrid => self.aids.grid = !self.aids.grid,
                Command::ToggleEdges => self.aids.edges = !self.aids.edges,
                Command::Quit => {}
            }
        }
        if self.world.get_resource::<ViewAids>() != Some(&self.aids) {
            self.world.insert_resource(self.aids);
        }
    }

    /// After a frame's reload: report it, and follow a change of colour pipeline. Returns
    /// whether the surface changed format, so the frame in hand cannot be drawn.
    fn after_reload(&mut self, outcomes: &[ReloadOutcome]) -> Result<bool, ViewerError> {
        let has_scene = self
            .world
            .non_send::<HotReload>()
            .reloader()
            .scene()
            .is_some();
        // What loaded the reloader logs; what failed is the user's to see.
        for outcome in outcomes {
            if let ReloadOutcome::Failed(problems) = outcome {
                let mut lines = problems.diagnostics();
                // Broken at launch, there is no last good scene to keep.
                if has_scene {
                    lines.push(ReloadOutcome::KEEPING.to_string());
                }
                terminal::eprint_each(lines.iter().map(String::as_str));
            }
        }
        let switched = self.follow_color_mode()?;
        self.update_title();
        Ok(switched)
    }

    /// Gives the surface and renderer the scene's colour pipeline (the one `--color` asked for,
    /// which the reloader loads every version in); returns whether they changed.
    fn follow_color_mode(&mut self) -> Result<bool, ViewerError> {
        let mode = self.world.resource::<SceneLook>().color;
        if mode == self.color_mode {
            return Ok(false);
        }
        let target = self.surface.set_color_mode(&self.gpu, mode)?;
        self.color_mode = mode;
        // A World just opened has no renderer yet: it gets one made for the new mode.
        if let Some(mut renderer) = self.world.get_resource_mut::<PhongRenderer>() {
            renderer.set_target(target, mode);
        }
        Ok(true)
    }

    fn insert_renderer(&mut self) -> Result<(), ViewerError> {
        let renderer = PhongRenderer::new(&self.gpu, self.surface.target(), self.color_mode)?
            .with_lighting(self.options.lighting);
        self.world.insert_resource(renderer);
        Ok(())
    }

    /// Sets the window title to what the viewer is doing, at once when anything but the frame
    /// time changed, the frame time at most every [`TITLE_REFRESH`].
    fn update_title(&mut self) {
        let hot = self.world.non_send::<HotReload>();
        let playback = self.world.resource::<Playback>();
        let error = hot
            .error()
            .and_then(|p| p.errors.first())
            .map(|first| format!("ERROR: {first}"))
            .or_else(|| {
                self.device_problem
                    .as_ref()
                    .map(|problem| format!("GPU ERROR: {problem}"))
            })
            .or_else(|| {
                self.failures
                    .why
                    .as_ref()
                    .map(|why| format!("CANNOT DRAW: {why}"))
            })
            .or_else(|| {
                // A soft problem loads (a missing texture, say); the title still says so.
                let warnings = &hot.reloader().scene()?.warnings;
                let first = warnings.first()?;
                Some(match warnings.len() {
                    1 => format!("warning: {first}"),
                    n => format!("{n} warnings, first: {first}"),
                })
            });
        let headlight_off = self
            .world
            .get_resource::<HeadlightsOn>()
            .is_some_and(|on| !on.0);
        let title = Title {
            scene: self.scene_name.clone(),
            preview: Some(self.pacing.divisor()).filter(|_| self.pacing.previewed),
            aids: self.aids,
            headlight_off,
            loading: hot.reloader().is_loading().then(|| Loading {
                took: self.opened_at.elapsed(),
                progress: hot.reloader().progress(),
            }),
            camera: self
                .world
                .get_resource::<CameraRig>()
                .map(|rig| rig.0.mode()),
            paused: playback.is_paused(),
            speed: playback.speed(),
            error,
            frame_time: self.frame_time.filter(|_| self.show_timing),
            help: self.show_help,
        };
        self.title.show(self.surface.window(), title);
    }

    /// The first `phong-screenshot-N.png` in the current folder that does not exist yet, so
    /// screenshots of earlier runs are kept.
    fn next_screenshot_path(&mut self) -> PathBuf {
        let (number, path) = (self.last_screenshot_number + 1..)
            .map(|n| (n, PathBuf::from(format!("phong-screenshot-{n}.png"))))
            .find(|(_, path)| !path.exists())
            .expect("some number is free");
        self.last_screenshot_number = number;
        path
    }

    /// The pixels of the frame just recorded: copied from the surface where it allows, else
    /// (or larger, with `--screenshot-scale`) drawn once more offscreen in the same format.
    fn read_frame(
        &mut self,
        mut encoder: wgpu::CommandEncoder,
        surface_texture: &wgpu::Texture,
    ) -> Result<image::RgbaImage, ViewerError> {
        let (device, queue) = (&self.gpu.device, &self.gpu.queue);
        let scale = self.options.screenshot_scale.max(1);
        if self.surface.copyable() && scale == 1 {
            return Ok(render::read_texture(
                device,
                queue,
                encoder,
                surface_texture,
            )?);
        }
        // The same view, as large as the device's textures allow.
        let largest = device.limits().max_texture_dimension_2d;
        let (width, height) = self.surface.size();
        let fits = (largest / width.max(height).max(1)).max(1);
        let scale = scale.min(fits);
        let size = (width * scale, height * scale);
        let offscreen = OffscreenTarget::new(device, self.surface.target(), size);
        self.world
            .resource_scope(|world, mut renderer: Mut<PhongRenderer>| {
                renderer.draw(world, &mut encoder, offscreen.views());
            });
        Ok(offscreen.read_back(device, queue, encoder)?)
    }
}

/// Writes a frame saved from the window to `path`, and says so. A scripted run fails where it
/// cannot (the image is its one result); a key's screenshot is reported and the viewer goes on.
fn write_screenshot(
    image: &image::RgbaImage,
    path: &Path,
    last_scripted: bool,
) -> Result<(), ViewerError> {
    let written =
        StillFormat::of(path).and_then(|format| crate::output::write_still(image, path, format));
    match written {
        Ok(()) => terminal::print(&format!(
            "wrote {} ({}x{})",
            path.display(),
            image.width(),
            image.height()
        )),
        Err(why) if last_scripted => return Err(ViewerError::Unwritable(why)),
        Err(why) => log::error!("{why}"),
    }
    Ok(())
}

/// The World the viewer starts with: the reloader loading the scene and then watching its
/// files, playback and, once the scene has loaded, the camera rig. A scripted run waits for the
/// first load, so its frames are of the scene, and a scene that does not load fails the run (a
/// script has no one to watch the window); otherwise the window shows the background (or,
/// broken at launch, goes on showing it) until the load is done.
fn scene_world(
    options: &ViewOptions,
    limits: Limits,
    proxy: EventLoopProxy<FilesChanged>,
) -> Result<World, ViewerError> {
    let mut world = World::new();
    world.insert_resource(SceneLook::default());
    world.insert_resource(Meshes::default());
    world.insert_resource(Textures::default());
    let wake = move || {
        let _ = proxy.send_event(FilesChanged);
    };
    let mut reloader =
        Reloader::start_loading_with(&options.scene, limits, options.overrides, wake);
    if options.frames.is_some() {
        reloader.wait_for_first(&mut world);
        if let Some(problems) = reloader.error() {
            return Err(ViewerError::Scene(problems.clone()));
        }
    }
    world.insert_non_send(HotReload::new(reloader));
    world.insert_resource(Playback::starting_at(options.start_time));
    world.insert_resource(options.aids);
    world.insert_resource(FrameInput {
        camera: CameraInput::default(),
        ..FrameInput::default()
    });
    crate::ecs::rig_from_scene_camera(&mut world);
    Ok(world)
}

/// The scene's file name, as the title shows it.
fn display_name(path: &Path) -> String {
    path.file_name()
        .map_or_else(|| "scene".into(), |n| n.to_string_lossy().into_owned())
}

/// The viewer's frame: reload, then the interactive and scene systems, then the uploads.
fn frame_schedule() -> Schedule {
    let mut schedule = crate::ecs::frame_schedule();
    schedule.add_systems(apply_reload.before(Interact));
    crate::ecs::add_interactive_systems(&mut schedule);
    render::add_systems(&mut schedule);
    schedule
}

/// winit's OS errors begin "os error at FILE:LINE: ", a path into winit's own source that tells a
/// user nothing: the message is what follows.
pub(super) fn without_source_location(message: &str) -> String {
    message
        .strip_prefix("os error at ")
        .and_then(|rest| rest.split_once(": "))
        .map_or(message, |(_, what)| what)
        .to_string()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn winit_error_messages_lose_the_path_into_winits_source() {
        assert_eq!(
            without_source_location(
                "os error at /root/.cargo/registry/src/x/winit-0.30.13/src/platform_impl/linux/mod.rs:788: Failed to open connection to X server"
            ),
            "Failed to open connection to X server"
        );
        assert_eq!(without_source_location("no display"), "no display");
    }
}

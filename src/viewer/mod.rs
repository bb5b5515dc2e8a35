//! The interactive window: winit's event loop, input, the animation clock, hot reload, and
//! presenting the Phong pass to a surface.
//!
//! The only module that knows about windows. It runs the same World, schedule and renderer as
//! `phong render`; what it adds is input, time and files changing underneath. Split as wgpu's
//! example framework splits a window app: `surface` wraps the window's surface, `input`
//! turns winit events into the frame's input, `app` holds the state a frame works on (with
//! `title`, what the window's title says, and `failures`, the frames that could not be shown),
//! and this file is the event adapter.

mod app;
mod failures;
mod input;
mod surface;
mod title;

use std::path::PathBuf;

use winit::application::ApplicationHandler;
use winit::event::WindowEvent;
use winit::event_loop::{ActiveEventLoop, ControlFlow, EventLoop, EventLoopProxy};
use winit::window::WindowId;

use crate::render;
use app::{FrameResult, Viewer};
use input::Command;

/// The keys, as `--help` and the README show them.
pub const CONTROLS: &str = "left-drag orbit · right/middle-drag pan · wheel zoom · F frame all · R reset view · \
Space pause · [ ] slower/faster · P screenshot · Tab fly mode (WASD, Q/E down/up, drag to look) · \
L headlight · G grid · M edges · T frame time · H help · Esc quit · drop a .ron or .obj file to open it";

/// The keys in few words, as H shows them in the title.
pub const SHORT_CONTROLS: &str = "drag orbit · right-drag pan · wheel zoom · F frame · R reset · Space pause · [ ] speed · P shot · Tab fly · L light · G grid · M edges · T timing · Esc quit";

/// The same in fly mode, where the mouse and keys steer the eye.
pub const SHORT_FLY_CONTROLS: &str = "WASD move · Q/E down/up · drag look · F frame · R reset · Space pause · [ ] speed · P shot · Tab orbit · L light · G grid · M edges · T timing · Esc quit";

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
    /// Screenshots are drawn again offscreen at this many times the window's size.
    pub screenshot_scale: u32,
    /// Moving frames slower than this are drawn smaller ([`crate::render::preview`]); 0: never.
    pub moving_budget_seconds: f64,
    /// What the command line asks over the scene (`--color`, `--background`, `--up`).
    pub overrides: crate::assets::Overrides,
    /// The grid and edges to start with (`--grid`, `--edges`); G and M turn them.
    pub aids: crate::ecs::components::ViewAids,
    pub lighting: render::Lighting,
    /// The scene time the viewer starts at, in seconds.
    pub start_time: f64,
}

#[derive(Debug, thiserror::Error)]
pub enum ViewerError {
    #[error(
        "cannot open a window: {0}. Without a display, use `phong render` to write a PNG instead"
    )]
    NoDisplay(String),
    /// A scripted run's scene did not load.
    #[error("{0}")]
    Scene(crate::core::error::Problems),
    /// A scripted run's screenshot could not be written.
    #[error("{0}")]
    Unwritable(String),
    #[error("{0}")]
    Render(#[from] render::RenderError),
    /// The window would not take frames, however often they were drawn.
    #[error("{0}")]
    CannotPresent(String),
    #[error("{0}")]
    Other(String),
}

/// Sent by the reloader's loader thread when a load (first or reload) is ready, to wake the
/// sleeping event loop.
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
        .map_err(|e| {
            let display =
                std::env::var("DISPLAY").map_or(String::new(), |d| format!(" (DISPLAY={d})"));
            ViewerError::NoDisplay(format!(
                "{}{display}",
                app::without_source_location(&e.to_string())
            ))
        })?;
    event_loop.set_control_flow(ControlFlow::Wait);
    let mut app = App {
        proxy: event_loop.create_proxy(),
        options,
        viewer: None,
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
    viewer: Option<Viewer>,
    failure: Option<ViewerError>,
}

impl ApplicationHandler<FilesChanged> for App {
    fn resumed(&mut self, event_loop: &ActiveEventLoop) {
        if self.viewer.is_some() {
            return;
        }
        match Viewer::new(event_loop, &self.options, self.proxy.clone()) {
            Ok(viewer) => self.viewer = Some(viewer),
            Err(e) => {
                self.failure = Some(e);
                event_loop.exit();
            }
        }
    }

    fn user_event(&mut self, _: &ActiveEventLoop, _: FilesChanged) {
        // The reload itself runs in the next frame's schedule.
        if let Some(viewer) = &self.viewer {
            viewer.window().request_redraw();
        }
    }

    fn window_event(&mut self, event_loop: &ActiveEventLoop, _: WindowId, event: WindowEvent) {
        let Some(viewer) = &mut self.viewer else {
            return;
        };
        match event {
            WindowEvent::CloseRequested => event_loop.exit(),
            WindowEvent::Resized(size) => viewer.resize(size),
            WindowEvent::DroppedFile(path) => {
                if let Err(e) = viewer.open(path) {
                    self.failure = Some(e);
                    event_loop.exit();
                }
            }
            WindowEvent::RedrawRequested => match viewer.frame() {
                Ok(FrameResult::Continue) => {}
                Ok(FrameResult::Done) => event_loop.exit(),
                Err(e) => {
                    self.failure = Some(e);
                    event_loop.exit();
                }
            },
            other => {
                if viewer.input.handle(&other) == Some(Command::Quit) {
                    event_loop.exit();
                } else {
                    viewer.window().request_redraw();
                }
            }
        }
    }

    fn exiting(&mut self, _: &ActiveEventLoop) {
        if let Some(viewer) = &mut self.viewer {
            viewer.flush_repeats();
        }
    }

    fn about_to_wait(&mut self, event_loop: &ActiveEventLoop) {
        let Some(viewer) = &mut self.viewer else {
            return;
        };
        let retry = viewer.retry();
        if retry.is_none() && viewer.wants_frames() {
            viewer.window().request_redraw();
        }
        // Asleep until the next event, or, while a scene loads, until its title counts on, or
        // until a frame that could not be shown is tried again.
        let wake = [viewer.next_title_update(), retry]
            .into_iter()
            .flatten()
            .min();
        event_loop.set_control_flow(wake.map_or(ControlFlow::Wait, ControlFlow::WaitUntil));
    }
}

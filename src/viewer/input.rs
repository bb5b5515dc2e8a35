//! winit events → what the frame schedule reads: camera input gathered between frames, and the
//! keys that do something other than move the camera.

use std::collections::HashSet;
use std::time::Instant;

use glam::{Vec2, Vec3};
use winit::event::{ElementState, MouseButton, MouseScrollDelta, WindowEvent};
use winit::keyboard::{KeyCode, PhysicalKey};

use super::SCRIPTED_FRAMES_PER_SECOND;
use crate::core::camera::CameraInput;
use crate::ecs::components::FrameInput;

/// Keys that do something other than move the camera.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Command {
    Quit,
    TogglePause,
    Slower,
    Faster,
    Screenshot,
    ToggleHelp,
    ToggleTiming,
    ToggleHeadlight,
    ToggleGrid,
    ToggleEdges,
}

/// Input gathered between frames.
#[derive(Default)]
pub(super) struct Input {
    camera: CameraInput,
    commands: Vec<Command>,
    cursor: Option<Vec2>,
    orbiting: bool,
    panning: bool,
    held: HashSet<KeyCode>,
}

impl Input {
    /// Records an event; returns a command that must act at once (quitting).
    pub fn handle(&mut self, event: &WindowEvent) -> Option<Command> {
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
                    KeyCode::KeyT => Some(Command::ToggleTiming),
                    KeyCode::KeyL => Some(Command::ToggleHeadlight),
                    KeyCode::KeyG => Some(Command::ToggleGrid),
                    KeyCode::KeyM => Some(Command::ToggleEdges),
                    _ => None,
                };
                self.commands.extend(command);
            }
            _ => {}
        }
        None
    }

    /// Held movement keys as a fly direction (x right, y up, z forward).
    pub fn fly_move(&self) -> Vec3 {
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

    /// The camera input and commands gathered since the last call.
    pub fn take(&mut self) -> (CameraInput, Vec<Command>) {
        let mut camera = std::mem::take(&mut self.camera);
        camera.fly_move = self.fly_move();
        (camera, std::mem::take(&mut self.commands))
    }
}

/// Where each frame is in time: elapsed time since the first frame for the scene clock, the
/// frame time for the camera's glide, or, in a scripted run, time worked from the frame count.
pub(super) struct FrameClock {
    first_frame: Option<Instant>,
    last_frame: Option<Instant>,
    scripted: bool,
    /// The scene time a scripted run starts at.
    start_seconds: f64,
}

impl FrameClock {
    pub fn new(scripted: bool, start_seconds: f64) -> Self {
        Self {
            first_frame: None,
            last_frame: None,
            scripted,
            start_seconds,
        }
    }

    /// The frame's input, with `camera` gathered since the last one; `frames_presented` times
    /// a scripted run, so a frame the surface dropped does not skip a moment.
    pub fn frame_input(
        &mut self,
        camera: CameraInput,
        frames_presented: u32,
        viewport: (u32, u32),
    ) -> FrameInput {
        let now = Instant::now();
        // The first frame shows time zero, like `phong render --time 0`.
        let elapsed = now.duration_since(*self.first_frame.get_or_insert(now));
        let dt = match (self.scripted, self.last_frame) {
            (_, None) => 0.0,
            (true, Some(_)) => 1.0 / SCRIPTED_FRAMES_PER_SECOND,
            (false, Some(last)) => now.duration_since(last).as_secs_f64(),
        };
        self.last_frame = Some(now);
        FrameInput {
            camera,
            dt,
            elapsed,
            scripted_time: self.scripted.then(|| {
                self.start_seconds + f64::from(frames_presented) / SCRIPTED_FRAMES_PER_SECOND
            }),
            viewport,
        }
    }
}

//! The interactive viewer's camera controller: orbit, pan, zoom, fly, frame-all and reset, and the
//! smoothing that eases the shown camera toward where the input put it.
//!
//! Pure math: it knows nothing of winit, the World or wgpu. Each frame the viewer turns window
//! events into a [`CameraInput`], calls [`CameraController::update`], and writes
//! [`CameraController::eye`], [`CameraController::target`] and [`CameraController::up`] into the
//! scene's `Camera` component.
//!
//! Poses are kept in f64, as the `Camera`'s eye and target are: exponential smoothing in f32 stalls
//! a few ulps short of its goal when the target is far from the origin relative to the distance,
//! and a camera that never settles keeps the viewer redrawing forever.
//!
//! Split by job: `input` is what the user did, `settings` how strongly it moves the camera, `view`
//! the pose and its geometry (directions, eye, bounds), and `controller` the state machine that
//! turns input into poses and glides between them.

mod controller;
mod input;
mod settings;
mod view;

pub use controller::CameraController;
pub use input::{CameraInput, CameraMode};
pub use settings::ControllerSettings;
pub use view::{FRAMED_SHARE, Framing, OrbitPose, ViewInfo};

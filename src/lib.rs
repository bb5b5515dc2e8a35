//! phong: a small scene engine. A RON scene names OBJ files; each OBJ part becomes an entity of
//! a bevy_ecs World; a wgpu pass draws them with the Phong model of the original lighting-course
//! program.
//!
//! Data flows one way, and the modules are layers: each uses only the ones listed before it
//! (`tests/layers.rs` holds the code to this).
//!
//! | layer | owns |
//! | --- | --- |
//! | [`core`] | plain types and maths: transform, material, mesh, texture image, colour mode, animation curves, camera controller, the lighting model's shading and light count, input errors, text as a terminal shows it, the filter that says a repeating message once |
//! | [`scene`] | the RON format: serde types, parsing with file:line:col, validation |
//! | [`assets`] | files → CPU data: reading bytes, OBJ, MTL, images, materials decided, the content cache |
//! | [`ecs`] | the World: components, bringing it in step with a loaded scene, the frame systems |
//! | [`render`] | wgpu: device, the Phong pass, uploads, offscreen targets and readback |
//! | [`reference`](mod@reference) | the f64 CPU rasterizer, ground truth for tests and the report (feature `tools`) |
//! | [`reload`] | the file watcher and the hot-reload policy |
//! | [`output`] | files out: the names and formats `-o` and `--screenshot` give, written whole or not at all (images, and `init`'s scene), removed when unfinished at a signal; which frames a sequence draws at what scene time |
//! | [`report`], [`bench`](mod@bench) | measurement: error ladder, drift, stability suite, benchmarks (feature `tools`) |
//! | [`viewer`] | the winit window loop |
//! | [`cli`] | the command line (feature `tools`) |
//!
//! The `tools` feature (on by default, needed by the `phong` binary) carries the measurement
//! layers and their dependencies; `default-features = false` gives the engine alone.

pub mod core;

pub mod scene;

pub mod assets;

pub mod ecs;

pub mod render;

#[cfg(feature = "tools")]
pub mod reference;

pub mod reload;

pub mod output;

#[cfg(feature = "tools")]
pub mod bench;
#[cfg(feature = "tools")]
pub mod report;

pub mod viewer;

#[cfg(feature = "tools")]
pub mod cli;

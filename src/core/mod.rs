//! Plain types and maths every other layer shares: transforms and draw matrices, materials and
//! where they came from, mesh data and its tangents, texture images and their mip chains, the colour mode,
//! animation curves, the camera controller, the lighting model (shading, light count), input
//! errors, the filter that says a repeating message once, and the one way text reaches a
//! terminal.
//!
//! The bottom layer: it imports nothing else of phong, holds no files, no World and no GPU
//! objects, so every type here can be built and tested on its own (the spirit of rend3's
//! `rend3-types`). `Transform` derives bevy_ecs's `Component`, which gives it no behaviour.

pub mod animation;
pub mod camera;
pub mod color;
pub mod error;
pub mod lighting;
pub mod material;
pub mod mesh;
pub mod mipmaps;
pub mod repeats;
pub mod tangents;
pub mod terminal;
pub mod texture;
pub mod transform;

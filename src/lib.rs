//! phong: a small scene engine. A RON scene names OBJ files; each OBJ part becomes an entity of
//! a bevy_ecs World; a wgpu pass draws them with the Phong model of the original lighting-course
//! program.
//!
//! Data flows one way: [`scene`] (the file format) → [`assets`] (files read, materials decided)
//! → [`ecs`] (entities and systems) → [`render`] (GPU).

pub mod animation;
pub mod assets;
pub mod bench;
pub mod camera;
pub mod cli;
pub mod ecs;
pub mod error;
pub mod material;
pub mod reference;
pub mod reload;
pub mod render;
pub mod report;
pub mod scene;
pub mod source;
pub mod viewer;

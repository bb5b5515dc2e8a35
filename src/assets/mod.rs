//! Loading: a scene file plus the files it names → plain CPU data for each part.
//!
//! Owns reading bytes (through [`source`], so the built-in scene needs no disk), the OBJ, MTL
//! and image readers, deciding each part's material, and the content-keyed cache that lets a
//! reload parse only what changed. It never touches wgpu or the World; `ecs::sync` turns what it
//! returns into entities.

mod cache;
mod lines;
mod loader;
pub mod model;
pub mod mtl;
pub mod obj;
mod progress;
pub mod source;
pub mod texture;
mod view;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use crate::core::animation::Animation;
use crate::core::color::ColorMode;
use crate::core::error::{InputError, Problems, summarize};
use crate::core::material::{MapRole, Maps, Material, MaterialSource};
use crate::core::mesh::MeshData;
use crate::core::texture::TextureImage;
use crate::scene::{self, SceneDesc, TransformDesc};
pub use cache::AssetCache;
pub use obj::Reading;
pub use progress::{LoadProgress, ProgressReport};

/// What the graphics device can hold, checked at load so that an asset too large for it is
/// refused with its file named, before anything is decoded or uploaded.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Limits {
    /// The longest texture side, in pixels.
    pub max_texture_side: u32,
    /// The largest buffer, in bytes: one part's vertices or indices must fit in one.
    pub max_buffer_bytes: u64,
}

impl Default for Limits {
    /// What every WebGPU device offers: the limits to check against without a device at hand.
    fn default() -> Self {
        Self {
            max_texture_side: 8192,
            max_buffer_bytes: 256 << 20,
        }
    }
}

/// A scene with every file it names read and every material decided.
#[derive(Clone, Debug)]
pub struct LoadedScene {
    pub path: PathBuf,
    /// Every file the scene is made of, the scene file first: what hot reload watches.
    pub files: Vec<PathBuf>,
    pub desc: SceneDesc,
    pub objects: Vec<LoadedObject>,
    /// Images in first-use order; parts refer to them by index.
    pub textures: Vec<Arc<TextureImage>>,
    pub warnings: Vec<InputError>,
}

impl LoadedScene {
    /// The triangles of every part of every object.
    pub fn triangle_count(&self) -> usize {
        self.sum_over_meshes(MeshData::triangle_count)
    }

    /// The line segments (of `l` elements) of every part of every object.
    pub fn line_count(&self) -> usize {
        self.sum_over_meshes(MeshData::line_count)
    }

    /// The points (of `p` elements) of every part of every object.
    pub fn point_count(&self) -> usize {
        self.sum_over_meshes(MeshData::point_count)
    }

    fn sum_over_meshes(&self, count: impl Fn(&MeshData) -> usize) -> usize {
        self.objects
            .iter()
            .flat_map(|o| &o.parts)
            .map(|p| count(&p.mesh))
            .sum()
    }
}

#[derive(Clone, Debug)]
pub struct LoadedObject {
    pub name: String,
    /// The OBJ file, resolved against the scene's folder.
    pub obj: PathBuf,
    /// Unique among the scene's objects: the name, with its index when names repeat.
    pub key: String,
    /// How the OBJ's `g` lines were read.
    pub reading: Reading,
    pub transform: TransformDesc,
    pub animations: Vec<Animation>,
    pub part_animations: BTreeMap<String, Vec<Animation>>,
    pub parts: Vec<LoadedPart>,
}

#[derive(Clone, Debug)]
pub struct LoadedPart {
    pub name: String,
    pub face_count: usize,
    pub mesh: Arc<MeshData>,
    /// Shared by every part of the load whose material is equal.
    pub material: Arc<Material>,
    pub material_source: MaterialSource,
    /// Indices into [`LoadedScene::textures`].
    pub maps: Maps<usize>,
}

/// What the command line asks of every scene it opens, over what the scene says.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Overrides {
    /// The colour pipeline (`--color`).
    pub color: Option<ColorMode>,
    /// The background (`--background`), as the scene file would write it.
    pub background: Option<scene::Rgb>,
    /// Which way is up in a bare model (`--up`): its camera and lights stand that way. A scene
    /// file's camera says its own.
    pub up: model::UpAxis,
    /// Every warning is an error (`--strict`): a scene that loads only with a default in place
    /// of something it names (a missing MTL or texture, say) does not load.
    pub strict: bool,
}

impl Overrides {
    fn apply(&self, scene: &mut LoadedScene) {
        if let Some(color) = self.color {
            scene.desc.color = color;
        }
        if let Some(background) = self.background {
            scene.desc.background = background;
        }
    }
}

/// Reads a scene file (or a bare OBJ model) and everything it names.
pub fn load_scene(path: &Path) -> Result<LoadedScene, Problems> {
    load_scene_cached(path, &mut AssetCache::default())
}

/// Like [`load_scene`], parsing only what changed since `cache` last saw it. A path ending in
/// `.obj` is a bare model, opened in the scene [`model`] makes for it. A scene file whose RON
/// parses but whose values do not validate still has its files read: the errors then hold the
/// values' problems and the files', and the warnings beside them.
pub fn load_scene_cached(path: &Path, cache: &mut AssetCache) -> Result<LoadedScene, Problems> {
    load_scene_with(path, cache, &Overrides::default())
}

/// Like [`load_scene_cached`], with the command line's `overrides` taken over the scene's.
pub fn load_scene_with(
    path: &Path,
    cache: &mut AssetCache,
    overrides: &Overrides,
) -> Result<LoadedScene, Problems> {
    let mut scene = read_scene(path, cache, overrides.up).map_err(|mut problems| {
        let warnings = summarize(std::mem::take(&mut problems.warnings));
        if overrides.strict {
            problems.errors.extend(warnings);
        } else {
            problems.warnings = warnings;
        }
        problems
    })?;
    scene.warnings = summarize(std::mem::take(&mut scene.warnings));
    if overrides.strict && !scene.warnings.is_empty() {
        return Err(Problems::from(scene.warnings));
    }
    overrides.apply(&mut scene);
    if !cache.unlit {
        make_mip_chains(&scene);
    }
    Ok(scene)
}

/// Makes each image's mip chain as the scene's parts read it (colour maps in the scene's
/// colour mode, data maps as stored), images over the cores: an upload then copies levels, and
/// no frame waits while an 8192² image is averaged down (0.35 s of a core here). A chain
/// outlives the load with its image, which the cache keeps while the file is unchanged.
fn make_mip_chains(scene: &LoadedScene) {
    let mut wanted: Vec<(usize, ColorMode)> = scene
        .objects
        .iter()
        .flat_map(|object| &object.parts)
        .flat_map(|part| {
            MapRole::ALL.into_iter().filter_map(|role| {
                let mode = if role.is_colour() {
                    scene.desc.color
                } else {
                    ColorMode::Direct
                };
                part.maps.get(role).map(|&image| (image, mode))
            })
        })
        .collect();
    wanted.sort_unstable_by_key(|&(image, mode)| (image, mode == ColorMode::Srgb));
    wanted.dedup();
    obj::in_parallel(wanted, |(image, mode)| {
        scene.textures[image].mip_chain(mode);
    });
}

fn read_scene(
    path: &Path,
    cache: &mut AssetCache,
    up: model::UpAxis,
) -> Result<LoadedScene, Problems> {
    if model::is_model(path) {
        return model::load(path, cache, up).map(with_view_warnings);
    }
    if let Some(format) = model::other_format_named(path) {
        return Err(model::refuse_other_format(path, format).into());
    }
    cache.begin_load(path);
    let (bytes, _) = cache
        .read(path, source::FileKind::Scene)
        .map_err(|e| InputError::new(path, format!("cannot read scene file: {e}")))?;
    if let Some(format) = model::other_format_within(&bytes) {
        return Err(model::refuse_other_format(path, format).into());
    }
    let desc = parse_scene_bytes(&bytes, path)?;
    let invalid = scene::validation_errors(&desc, path);
    if invalid.is_empty() {
        return load_scene_assets_cached(desc, path, cache);
    }
    // The files it names are read all the same, so one run reports every problem.
    let mut problems = Problems::from(invalid);
    match loader::load(desc, path, cache) {
        Ok(scene) => problems.warnings = scene.warnings,
        Err(more) => {
            problems.errors.extend(more.errors);
            problems.warnings = more.warnings;
        }
    }
    Err(problems)
}

/// Parses scene bytes into a description, its values not yet validated; names nothing else.
fn parse_scene_bytes(bytes: &[u8], path: &Path) -> Result<SceneDesc, Problems> {
    let text = source::utf8(bytes).map_err(|e| InputError {
        column: Some(e.byte),
        ..InputError::at_line(path, e.line, "the scene file is not UTF-8 text")
    })?;
    scene::parse_scene_syntax(text, path)
}

/// Reads what a parsed description names, relative to `scene_path`. Problems in one object do
/// not stop the others from being checked: all of them are returned together.
pub fn load_scene_assets(desc: SceneDesc, scene_path: &Path) -> Result<LoadedScene, Problems> {
    load_scene_assets_cached(desc, scene_path, &mut AssetCache::default())
}

pub fn load_scene_assets_cached(
    desc: SceneDesc,
    scene_path: &Path,
    cache: &mut AssetCache,
) -> Result<LoadedScene, Problems> {
    loader::load(desc, scene_path, cache).map(with_view_warnings)
}

/// The scene with warnings about what its camera will not see (see [`view`]).
fn with_view_warnings(mut scene: LoadedScene) -> LoadedScene {
    let warnings = view::warnings(&scene);
    let path = scene.path.clone();
    scene
        .warnings
        .extend(warnings.into_iter().map(|w| InputError::new(&path, w)));
    scene
}

//! Loading: a scene description plus the files it names → plain CPU data for each part.
//!
//! Owns reading OBJ, MTL and image files (through [`source`], so the built-in scene needs no
//! disk), and deciding each part's material. It never touches wgpu or the World; `ecs::spawn`
//! turns what it returns into entities.

pub mod mesh;
pub mod mtl;
pub mod obj;
pub mod texture;

use std::collections::{BTreeMap, HashMap};
use std::fmt;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use crate::animation::Animation;
use crate::error::{InputError, Problems};
use crate::material::{self, Material};
use crate::scene::{self, MaterialDesc, ObjectDesc, SceneDesc, TransformDesc};
use crate::source;
use mesh::MeshData;
use obj::ObjPart;
use texture::TextureImage;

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

#[derive(Clone, Debug)]
pub struct LoadedObject {
    pub name: String,
    /// Unique among the scene's objects: the name, with its index when names repeat.
    pub key: String,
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
    pub material: Material,
    pub material_source: MaterialSource,
    /// Index into [`LoadedScene::textures`].
    pub texture: Option<usize>,
}

/// Where a part's material was decided, as `inspect` reports it.
#[derive(Clone, Debug, PartialEq)]
pub enum MaterialSource {
    /// `usemtl` naming a material of an MTL file.
    Mtl(PathBuf),
    /// A `material PRESET` line in the OBJ file.
    ObjPresetLine { obj: PathBuf, line: usize },
    /// `Preset(..)` in the scene file.
    ScenePreset,
    /// `Inline(..)` in the scene file.
    Inline,
    /// Nothing named a material.
    Fallback,
}

impl fmt::Display for MaterialSource {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Mtl(path) => write!(f, "MTL {}", path.display()),
            Self::ObjPresetLine { obj, line } => {
                write!(f, "preset, `material` line {}:{line}", obj.display())
            }
            Self::ScenePreset => write!(f, "preset, scene file"),
            Self::Inline => write!(f, "inline, scene file"),
            Self::Fallback => write!(f, "default (none named)"),
        }
    }
}

/// Parsed files by path, each with a hash of the bytes it was parsed from: a reload parses
/// again only files whose content changed, and unchanged ones keep their identity (the same
/// `Arc`), which tells the renderer it has them already.
#[derive(Default)]
pub struct AssetCache {
    objs: HashMap<PathBuf, (u64, Arc<obj::ObjFile>)>,
    mtls: HashMap<PathBuf, (u64, Arc<HashMap<String, Material>>)>,
    textures: HashMap<PathBuf, (u64, Arc<TextureImage>)>,
    last_files: Vec<PathBuf>,
}

impl AssetCache {
    /// Every file the last load through this cache read or tried to read, the scene file
    /// first: also after a failed load, whose fixed files hot reload must then notice.
    pub fn last_files(&self) -> &[PathBuf] {
        &self.last_files
    }
}

fn content_hash(bytes: &[u8]) -> u64 {
    use std::hash::{Hash, Hasher};
    let mut hasher = std::collections::hash_map::DefaultHasher::new();
    bytes.hash(&mut hasher);
    hasher.finish()
}

/// Looks `path` up in `cache`, parsing its bytes with `parse` when new or changed.
fn cached<T>(
    cache: &mut HashMap<PathBuf, (u64, Arc<T>)>,
    path: &Path,
    bytes: &[u8],
    parse: impl FnOnce(&[u8]) -> Result<T, InputError>,
) -> Result<Arc<T>, InputError> {
    let hash = content_hash(bytes);
    if let Some((known, value)) = cache.get(path)
        && *known == hash
    {
        return Ok(value.clone());
    }
    let value = Arc::new(parse(bytes)?);
    cache.insert(path.to_path_buf(), (hash, value.clone()));
    Ok(value)
}

/// Reads a scene file and everything it names.
pub fn load_scene(path: &Path) -> Result<LoadedScene, Problems> {
    load_scene_cached(path, &mut AssetCache::default())
}

/// Like [`load_scene`], parsing only what changed since `cache` last saw it.
pub fn load_scene_cached(path: &Path, cache: &mut AssetCache) -> Result<LoadedScene, Problems> {
    cache.last_files = vec![path.to_path_buf()];
    let desc = scene::load_scene_desc(path)?;
    load_scene_assets_cached(desc, path, cache)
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
    let scene_folder = scene_path.parent().unwrap_or(Path::new("")).to_path_buf();
    let mut loader = Loader {
        scene_path,
        scene_folder,
        cache,
        files: vec![scene_path.to_path_buf()],
        texture_index: HashMap::new(),
        textures: Vec::new(),
        problems: Vec::new(),
        warnings: Vec::new(),
    };
    let mut objects: Vec<LoadedObject> = desc
        .objects
        .iter()
        .enumerate()
        .filter_map(|(i, object)| loader.object(i, object))
        .collect();
    for i in 0..objects.len() {
        if objects.iter().filter(|o| o.name == objects[i].name).count() > 1 {
            objects[i].key = format!("{}#{i}", objects[i].name);
        }
    }
    loader.cache.last_files.clone_from(&loader.files);
    if !loader.problems.is_empty() {
        return Err(Problems(loader.problems));
    }
    Ok(LoadedScene {
        path: scene_path.to_path_buf(),
        files: loader.files,
        desc,
        objects,
        textures: loader.textures,
        warnings: loader.warnings,
    })
}

struct Loader<'a> {
    scene_path: &'a Path,
    scene_folder: PathBuf,
    cache: &'a mut AssetCache,
    files: Vec<PathBuf>,
    texture_index: HashMap<PathBuf, usize>,
    textures: Vec<Arc<TextureImage>>,
    problems: Vec<InputError>,
    warnings: Vec<InputError>,
}

impl Loader<'_> {
    fn object(&mut self, index: usize, desc: &ObjectDesc) -> Option<LoadedObject> {
        let obj_path = source::normalize(&self.scene_folder.join(&desc.obj));
        self.files.push(obj_path.clone());
        let obj_file = match source::read_bytes(&obj_path)
            .map_err(|e| InputError::new(&obj_path, format!("cannot read OBJ file: {e}")))
            .and_then(|bytes| {
                cached(&mut self.cache.objs, &obj_path, &bytes, |bytes| {
                    let text = std::str::from_utf8(bytes)
                        .map_err(|_| InputError::new(&obj_path, "OBJ file is not UTF-8 text"))?;
                    obj::parse_obj(text, &obj_path)
                })
            }) {
            Ok(file) => file,
            Err(e) => {
                self.problems.push(e);
                return None;
            }
        };
        self.warnings.extend(obj_file.warnings.iter().cloned());
        let problems_before = self.problems.len();
        let libraries = self.material_libraries(&obj_path, &obj_file.material_libraries);
        // A library that failed to load is already reported; its materials are not missing too.
        let libraries_complete = self.problems.len() == problems_before;
        let name = desc.name.clone().unwrap_or_else(|| {
            obj_path
                .file_stem()
                .map_or_else(|| "object".into(), |s| s.to_string_lossy().into_owned())
        });
        for part_name in desc.parts.keys().chain(desc.part_animations.keys()) {
            if !obj_file.parts.iter().any(|p| &p.name == part_name) {
                let known: Vec<&str> = obj_file.parts.iter().map(|p| p.name.as_str()).collect();
                self.problems.push(InputError::new(
                    self.scene_path,
                    format!(
                        "objects[{index}] ({name}): no part named '{part_name}' in {} (its parts: {})",
                        obj_path.display(),
                        known.join(", ")
                    ),
                ));
            }
        }
        if obj_file.parts.is_empty() {
            self.warnings
                .push(InputError::new(&obj_path, "no faces: nothing to draw"));
        }
        let parts = obj_file
            .parts
            .iter()
            .filter_map(|part| {
                let choice = desc.parts.get(&part.name).or(desc.material.as_ref());
                let (material, material_source) = self.material(
                    index,
                    &name,
                    &obj_path,
                    part,
                    choice,
                    &libraries,
                    libraries_complete,
                )?;
                let texture = material
                    .diffuse_texture
                    .as_deref()
                    .and_then(|path| self.texture(path, &material.name));
                Some(LoadedPart {
                    name: part.name.clone(),
                    face_count: part.face_count,
                    mesh: part.mesh.clone(),
                    material,
                    material_source,
                    texture,
                })
            })
            .collect();
        Some(LoadedObject {
            key: name.clone(),
            name,
            transform: desc.transform.clone(),
            animations: desc.animations.clone(),
            part_animations: desc.part_animations.clone(),
            parts,
        })
    }

    /// Every material defined by the OBJ's `mtllib` lines, by name; the first definition wins.
    /// A line listing several files needs one of them to exist, as in tinyobjloader.
    fn material_libraries(
        &mut self,
        obj_path: &Path,
        libraries: &[obj::MaterialLibrary],
    ) -> HashMap<String, (Material, PathBuf)> {
        let folder = obj_path.parent().unwrap_or(Path::new(""));
        let mut materials = HashMap::new();
        for library in libraries {
            let mut loaded_any = false;
            let mut last_error = None;
            for file in &library.files {
                self.files.push(file.clone());
                let loaded = source::read_bytes(file)
                    .map_err(|e| InputError::new(file, format!("cannot read MTL file: {e}")))
                    .and_then(|bytes| {
                        cached(&mut self.cache.mtls, file, &bytes, |bytes| {
                            mtl::parse_mtl(bytes, file)
                        })
                    });
                match loaded {
                    Ok(found) => {
                        loaded_any = true;
                        for (name, material) in found.iter() {
                            materials.entry(name.clone()).or_insert_with(|| {
                                let mut material = material.clone();
                                material.diffuse_texture = material
                                    .diffuse_texture
                                    .map(|t| source::normalize(&folder.join(t)));
                                (material, file.clone())
                            });
                        }
                    }
                    Err(e) => last_error = Some(e),
                }
            }
            if !loaded_any {
                let reason = last_error.map_or_else(String::new, |e| e.to_string());
                self.problems.push(InputError::at_line(
                    obj_path,
                    library.line,
                    format!("mtllib: no material library could be loaded ({reason})"),
                ));
            }
        }
        materials
    }

    #[allow(clippy::too_many_arguments)]
    fn material(
        &mut self,
        index: usize,
        object_name: &str,
        obj_path: &Path,
        part: &ObjPart,
        choice: Option<&MaterialDesc>,
        libraries: &HashMap<String, (Material, PathBuf)>,
        libraries_complete: bool,
    ) -> Option<(Material, MaterialSource)> {
        let scene_error = |message: String| {
            InputError::new(
                self.scene_path,
                format!(
                    "objects[{index}] ({object_name}), part '{}': {message}",
                    part.name
                ),
            )
        };
        let result = match choice.unwrap_or(&MaterialDesc::Mtl) {
            MaterialDesc::Preset(name) => material::preset(name)
                .map(|m| (m.clone(), MaterialSource::ScenePreset))
                .map_err(|e| scene_error(e.to_string())),
            MaterialDesc::Inline(inline) => Ok((
                Material {
                    name: format!("{object_name}/{}", part.name),
                    ambient: inline.ambient.into(),
                    diffuse: inline.diffuse.into(),
                    specular: inline.specular.into(),
                    shininess: inline.shininess,
                    emission: inline.emission.into(),
                    diffuse_texture: inline
                        .texture
                        .as_ref()
                        .map(|t| source::normalize(&self.scene_folder.join(t))),
                },
                MaterialSource::Inline,
            )),
            MaterialDesc::Mtl => match (&part.preset, &part.usemtl) {
                (Some(preset), _) => material::preset(&preset.name)
                    .map(|m| {
                        let source = MaterialSource::ObjPresetLine {
                            obj: obj_path.to_path_buf(),
                            line: preset.line,
                        };
                        (m.clone(), source)
                    })
                    .map_err(|e| InputError::at_line(obj_path, preset.line, e.to_string())),
                (None, Some((name, line))) => match libraries.get(name) {
                    Some((m, file)) => Ok((m.clone(), MaterialSource::Mtl(file.clone()))),
                    None if !libraries_complete => {
                        Ok((Material::fallback(), MaterialSource::Fallback))
                    }
                    None => Err(InputError::at_line(
                        obj_path,
                        *line,
                        format!(
                            "usemtl '{name}': no material of that name in the file's mtllib libraries"
                        ),
                    )),
                },
                (None, None) => Ok((Material::fallback(), MaterialSource::Fallback)),
            },
        };
        result.map_err(|e| self.problems.push(e)).ok()
    }

    fn texture(&mut self, path: &Path, material_name: &str) -> Option<usize> {
        if let Some(&index) = self.texture_index.get(path) {
            return Some(index);
        }
        self.files.push(path.to_path_buf());
        let loaded = source::read_bytes(path)
            .map_err(|e| InputError::new(path, format!("cannot read texture: {e}")))
            .and_then(|bytes| {
                cached(&mut self.cache.textures, path, &bytes, |bytes| {
                    texture::decode_texture(bytes, path)
                })
            });
        match loaded {
            Ok(image) => {
                self.textures.push(image);
                self.texture_index
                    .insert(path.to_path_buf(), self.textures.len() - 1);
                Some(self.textures.len() - 1)
            }
            Err(mut e) => {
                e.message = format!(
                    "{} (diffuse texture of material '{material_name}')",
                    e.message
                );
                self.problems.push(e);
                None
            }
        }
    }
}

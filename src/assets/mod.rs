//! Loading: a scene description plus the files it names → plain CPU data for each part.
//!
//! Owns reading OBJ, MTL and image files (through [`source`], so the built-in scene needs no
//! disk), and deciding each part's material. It never touches wgpu or the World; `ecs::spawn`
//! turns what it returns into entities.

pub mod mesh;
pub mod mtl;
pub mod obj;
pub mod source;
pub mod texture;

use std::collections::HashMap;
use std::fmt;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use crate::error::{InputError, Problems};
use crate::material::{self, Material};
use crate::scene::{self, MaterialDesc, ObjectDesc, SceneDesc, TransformDesc};
use mesh::MeshData;
use obj::ObjPart;
use texture::TextureImage;

/// A scene with every file it names read and every material decided.
#[derive(Clone, Debug)]
pub struct LoadedScene {
    pub path: PathBuf,
    pub desc: SceneDesc,
    pub objects: Vec<LoadedObject>,
    /// Images in first-use order; parts refer to them by index.
    pub textures: Vec<Arc<TextureImage>>,
    pub warnings: Vec<InputError>,
}

#[derive(Clone, Debug)]
pub struct LoadedObject {
    pub name: String,
    pub transform: TransformDesc,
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

/// Reads a scene file and everything it names.
pub fn load_scene(path: &Path) -> Result<LoadedScene, Problems> {
    let desc = scene::load_scene_desc(path)?;
    load_scene_assets(desc, path)
}

/// Reads what a parsed description names, relative to `scene_path`. Problems in one object do
/// not stop the others from being checked: all of them are returned together.
pub fn load_scene_assets(desc: SceneDesc, scene_path: &Path) -> Result<LoadedScene, Problems> {
    let scene_folder = scene_path.parent().unwrap_or(Path::new("")).to_path_buf();
    let mut loader = Loader {
        scene_path,
        scene_folder,
        texture_index: HashMap::new(),
        textures: Vec::new(),
        problems: Vec::new(),
        warnings: Vec::new(),
    };
    let objects = desc
        .objects
        .iter()
        .enumerate()
        .filter_map(|(i, object)| loader.object(i, object))
        .collect();
    if !loader.problems.is_empty() {
        return Err(Problems(loader.problems));
    }
    Ok(LoadedScene {
        path: scene_path.to_path_buf(),
        desc,
        objects,
        textures: loader.textures,
        warnings: loader.warnings,
    })
}

struct Loader<'a> {
    scene_path: &'a Path,
    scene_folder: PathBuf,
    texture_index: HashMap<PathBuf, usize>,
    textures: Vec<Arc<TextureImage>>,
    problems: Vec<InputError>,
    warnings: Vec<InputError>,
}

impl Loader<'_> {
    fn object(&mut self, index: usize, desc: &ObjectDesc) -> Option<LoadedObject> {
        let obj_path = source::normalize(&self.scene_folder.join(&desc.obj));
        let obj_file = match source::read_text(&obj_path)
            .map_err(|e| InputError::new(&obj_path, format!("cannot read OBJ file: {e}")))
            .and_then(|text| obj::parse_obj(&text, &obj_path))
        {
            Ok(file) => file,
            Err(e) => {
                self.problems.push(e);
                return None;
            }
        };
        self.warnings.extend(obj_file.warnings);
        let problems_before = self.problems.len();
        let libraries = self.material_libraries(&obj_path, &obj_file.material_libraries);
        // A library that failed to load is already reported; its materials are not missing too.
        let libraries_complete = self.problems.len() == problems_before;
        let name = desc.name.clone().unwrap_or_else(|| {
            obj_path
                .file_stem()
                .map_or_else(|| "object".into(), |s| s.to_string_lossy().into_owned())
        });
        for part_name in desc.parts.keys() {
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
            .into_iter()
            .filter_map(|part| {
                let choice = desc.parts.get(&part.name).or(desc.material.as_ref());
                let (material, material_source) = self.material(
                    index,
                    &name,
                    &obj_path,
                    &part,
                    choice,
                    &libraries,
                    libraries_complete,
                )?;
                let texture = material
                    .diffuse_texture
                    .as_deref()
                    .and_then(|path| self.texture(path, &material.name));
                Some(LoadedPart {
                    name: part.name,
                    face_count: part.face_count,
                    mesh: Arc::new(part.mesh),
                    material,
                    material_source,
                    texture,
                })
            })
            .collect();
        Some(LoadedObject {
            name,
            transform: desc.transform.clone(),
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
                match mtl::load_mtl(file, folder) {
                    Ok(found) => {
                        loaded_any = true;
                        for (name, material) in found {
                            materials.entry(name).or_insert((material, file.clone()));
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
        match texture::load_texture(path) {
            Ok(image) => {
                self.textures.push(Arc::new(image));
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

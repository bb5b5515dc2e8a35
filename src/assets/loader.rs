//! The walk over a scene's objects: each OBJ read (through the cache), its material libraries
//! and textures found, and every part's material decided. Problems are collected, not returned
//! at the first, so `phong check` can list them all.

use std::collections::{HashMap, HashSet};
use std::path::{Path, PathBuf};
use std::sync::Arc;

use super::cache::{AssetCache, ObjError, cached};
use super::obj::{self, ObjFile, ObjPart, ReadOptions};
use super::source::{FileKind, ReadError};
use super::texture::{ImageUse, TextureRefusal};
use super::{Limits, LoadedObject, LoadedPart, LoadedScene, mtl, source, texture};
use crate::core::error::{InputError, Problems};
use crate::core::material::{self, MapRole, Maps, Material, MaterialSource, SharedMaterials};
use crate::core::mesh::MeshData;
use crate::core::texture::TextureImage;
use crate::scene::{self, MaterialDesc, Normals, ObjectDesc, SceneDesc};
use LibraryRefusal::{Broken, Unread};

/// Reads what `desc` names, relative to `scene_path`, through `cache`.
pub(super) fn load(
    desc: SceneDesc,
    scene_path: &Path,
    cache: &mut AssetCache,
) -> Result<LoadedScene, Problems> {
    load_with(desc, scene_path, cache, Some(source::normalize(scene_path)))
}

/// Reads what a description made for a bare model names: its one object is the file itself.
pub(super) fn load_model(
    desc: SceneDesc,
    model_path: &Path,
    cache: &mut AssetCache,
) -> Result<LoadedScene, Problems> {
    load_with(desc, model_path, cache, None)
}

fn load_with(
    desc: SceneDesc,
    scene_path: &Path,
    cache: &mut AssetCache,
    scene_file: Option<PathBuf>,
) -> Result<LoadedScene, Problems> {
    let scene_folder = scene_path.parent().unwrap_or(Path::new("")).to_path_buf();
    let mut loader = Loader {
        scene_path,
        scene_file,
        scene_folder,
        cache,
        files: vec![scene_path.to_path_buf()],
        listed: HashSet::from([scene_path.to_path_buf()]),
        objs: HashMap::new(),
        materials: SharedMaterials::default(),
        libraries: HashMap::new(),
        mtls: HashMap::new(),
        texture_index: HashMap::new(),
        with_tangents: HashMap::new(),
        placeless_normal_maps: HashSet::new(),
        textures: Vec::new(),
        problems: Vec::new(),
        unknown_materials_warned: HashSet::new(),
        warnings: scene::warnings(&desc)
            .into_iter()
            .map(|warning| InputError::new(scene_path, warning))
            .collect(),
    };
    let mut objects: Vec<LoadedObject> = desc
        .objects
        .iter()
        .enumerate()
        .filter_map(|(i, object)| loader.object(i, object))
        .collect();
    give_repeated_names_their_index(&mut objects);
    loader.cache.last_files.clone_from(&loader.files);
    if !loader.problems.is_empty() {
        return Err(Problems {
            errors: loader.problems,
            warnings: loader.warnings,
        });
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

/// Objects that share a name get keys with their index, so each stays its own entity.
fn give_repeated_names_their_index(objects: &mut [LoadedObject]) {
    let mut count: HashMap<String, usize> = HashMap::new();
    for object in objects.iter() {
        *count.entry(object.name.clone()).or_default() += 1;
    }
    for (i, object) in objects.iter_mut().enumerate() {
        if count[&object.name] > 1 {
            object.key = format!("{}#{i}", object.name);
        }
    }
}

struct Loader<'a> {
    scene_path: &'a Path,
    /// The scene path normalised, for telling an `obj` that names the scene file itself; none
    /// for a bare model, whose one object is the file.
    scene_file: Option<PathBuf>,
    scene_folder: PathBuf,
    cache: &'a mut AssetCache,
    files: Vec<PathBuf>,
    /// What `files` holds, so a file many objects share is listed (and watched) once.
    listed: HashSet<PathBuf>,
    /// Each OBJ read so far in this load (`None`: it failed, and that is reported): a scene of
    /// a thousand copies of one model reads it once.
    objs: HashMap<(PathBuf, ReadOptions), Option<Arc<ObjFile>>>,
    /// One copy of each material the parts take (a million parts in four presets: four).
    materials: SharedMaterials,
    libraries: HashMap<PathBuf, Libraries>,
    /// Each MTL file read so far in this load: many OBJs naming one library read it once, and
    /// its warnings are reported once.
    mtls: HashMap<PathBuf, Arc<mtl::MtlFile>>,
    /// Each image read so far in this load, by file: its index in `textures`, or `None` where it
    /// failed (reported once, for the first material naming it, and not read again).
    texture_index: HashMap<(PathBuf, ImageUse), Option<usize>>,
    textures: Vec<Arc<TextureImage>>,
    /// By the mesh read (its address, while the load holds it): the mesh with tangents.
    with_tangents: HashMap<usize, Arc<MeshData>>,
    /// The meshes whose parts' normal maps were dropped for want of texture coordinates.
    placeless_normal_maps: HashSet<usize>,
    problems: Vec<InputError>,
    warnings: Vec<InputError>,
    /// The `usemtl` lines warned of, by OBJ and line: parts that share one are told of once.
    unknown_materials_warned: HashSet<(PathBuf, usize)>,
}

impl Loader<'_> {
    fn list(&mut self, file: &Path) {
        if self.listed.insert(file.to_path_buf()) {
            self.files.push(file.to_path_buf());
        }
    }

    fn object(&mut self, index: usize, desc: &ObjectDesc) -> Option<LoadedObject> {
        if desc.obj.as_os_str().is_empty() {
            // Validation's to report (an invalid scene's files are still read, for its other
            // problems); joined to the folder, it would name the folder.
            return None;
        }
        let obj_path = source::normalize(&self.scene_folder.join(&desc.obj));
        if self.scene_file.as_ref() == Some(&obj_path) {
            self.problems.push(InputError::new(
                self.scene_path,
                format!("objects[{index}].obj names the scene file itself: name an OBJ file"),
            ));
            return None;
        }
        let reading = ReadOptions {
            groups: desc.groups,
            normals: if self.cache.unlit {
                Normals::Flat
            } else {
                desc.normals
            },
            unlit: self.cache.unlit,
        };
        let obj_file = self.obj_file(&obj_path, reading, index)?;
        let libraries = self.libraries_of(&obj_path, &obj_file.material_libraries);
        // A library that failed to load is already reported; its materials are not missing too.
        let libraries_complete = libraries.complete;
        let libraries = libraries.materials;
        let name = desc.display_name();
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
        // As many as the file has: collected from a filter, a Vec would start at four, which a
        // scene of a million one-part objects pays for a million times.
        let mut parts = Vec::with_capacity(obj_file.parts.len());
        parts.extend(obj_file.parts.iter().filter_map(|part| {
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
            let mut maps = material
                .maps
                .map(|role, path| self.texture(path, &material, role));
            let mesh = self.mesh_for(part, &mut maps, &obj_path, &material.name);
            Some(LoadedPart {
                name: part.name.clone(),
                face_count: part.face_count,
                mesh,
                material: self.materials.share(material),
                material_source,
                maps,
            })
        }));
        Some(LoadedObject {
            key: name.clone(),
            name,
            obj: obj_path,
            reading: obj_file.reading,
            transform: desc.transform.clone(),
            animations: desc.animations.clone(),
            part_animations: desc.part_animations.clone(),
            parts,
        })
    }

    /// The mesh `part` is drawn with: with tangents where a normal map turns its normals,
    /// made once a load for each mesh (and not for a load nothing is drawn from). A part
    /// without texture coordinates cannot place a normal map: it is drawn without one, with a
    /// warning (once for each mesh).
    fn mesh_for(
        &mut self,
        part: &ObjPart,
        maps: &mut Maps<usize>,
        obj_path: &Path,
        material_name: &str,
    ) -> Arc<MeshData> {
        if maps.normal.is_none() {
            return part.mesh.clone();
        }
        // The mesh's address, while the load holds it.
        let mesh = Arc::as_ptr(&part.mesh) as usize;
        if !part.mesh.has_uvs {
            maps.normal = None;
            if self.placeless_normal_maps.insert(mesh) {
                self.warnings.push(InputError::new(
                    obj_path,
                    format!(
                        "part '{}' has no texture coordinates to place the normal map of material '{material_name}' by; drawn without it",
                        part.name
                    ),
                ));
            }
            return part.mesh.clone();
        }
        if self.cache.unlit {
            return part.mesh.clone();
        }
        (self.with_tangents.entry(mesh))
            .or_insert_with(|| Arc::new(part.mesh.with_tangents()))
            .clone()
    }

    /// The OBJ at `path` read as `reading` says: from this load's own list when another object
    /// named it already, else through the cache. Its warnings, or why it cannot be read, are
    /// reported once, for the first object that names it.
    fn obj_file(
        &mut self,
        path: &Path,
        reading: ReadOptions,
        index: usize,
    ) -> Option<Arc<ObjFile>> {
        let key = (path.to_path_buf(), reading);
        if let Some(known) = self.objs.get(&key) {
            return known.clone();
        }
        self.list(path);
        let limits = self.cache.limits;
        let read = self
            .cache
            .obj(path, reading)
            .map_err(|e| match e {
                // A bare model is its own scene: there is no scene file to point into.
                ObjError::Read(e) if self.scene_file.is_none() => {
                    InputError::new(path, format!("cannot read OBJ file: {e}"))
                }
                ObjError::Read(e) => {
                    let asked = format!("objects[{index}] of {}", self.scene_path.display());
                    InputError::new(path, format!("cannot read OBJ file ({asked}): {e}"))
                }
                ObjError::Parse(e) => e,
            })
            .and_then(|file| check_part_sizes(&file, path, &limits).map(|()| file));
        let file = match read {
            Ok(file) => {
                self.warnings.extend(file.warnings.iter().cloned());
                if file.parts.is_empty() {
                    self.warnings.push(InputError::new(
                        path,
                        "no faces, lines or points: nothing to draw",
                    ));
                }
                Some(file)
            }
            Err(e) => {
                self.problems.push(e);
                None
            }
        };
        self.objs.insert(key, file.clone());
        file
    }

    /// The materials of an OBJ's libraries, read once per OBJ in a load.
    fn libraries_of(&mut self, obj_path: &Path, libraries: &[obj::MaterialLibrary]) -> Libraries {
        if let Some(known) = self.libraries.get(obj_path) {
            return known.clone();
        }
        let problems_before = self.problems.len();
        let (materials, every_library_read) = self.material_libraries(obj_path, libraries);
        let found = Libraries {
            materials: Arc::new(materials),
            complete: every_library_read && self.problems.len() == problems_before,
        };
        self.libraries.insert(obj_path.to_path_buf(), found.clone());
        found
    }

    /// Every material defined by the OBJ's `mtllib` lines, by name (the first definition wins),
    /// and whether every line found a library. A line listing several files needs one of them
    /// to exist, as in tinyobjloader.
    fn material_libraries(
        &mut self,
        obj_path: &Path,
        libraries: &[obj::MaterialLibrary],
    ) -> (HashMap<String, (Material, PathBuf)>, bool) {
        let folder = obj_path.parent().unwrap_or(Path::new(""));
        let mut materials = HashMap::new();
        let mut every_library_read = true;
        for library in libraries {
            let mut loaded_any = false;
            let mut errors = Vec::new();
            for file in &library.files {
                self.list(file);
                let loaded = match self.mtls.get(file) {
                    Some(known) => Ok(known.clone()),
                    None => self
                        .read_as_named(file, FileKind::Mtl, "MTL file")
                        .map_err(|e| {
                            let asked =
                                format!("mtllib on {}:{}", obj_path.display(), library.line);
                            Unread(InputError::new(
                                file,
                                format!("cannot read MTL file ({asked}): {e}"),
                            ))
                        })
                        .and_then(|bytes| {
                            // A library that is there but broken is the file's to mend.
                            cached(&mut self.cache.mtls, file, bytes, |bytes| {
                                mtl::parse_mtl(bytes, file)
                            })
                            .map_err(Broken)
                        })
                        .inspect(|found| {
                            self.warnings.extend(found.warnings.iter().cloned());
                            self.mtls.insert(file.clone(), found.clone());
                        }),
                };
                match loaded {
                    Err(Broken(e)) => {
                        loaded_any = true;
                        self.problems.push(e);
                    }
                    Ok(found) => {
                        loaded_any = true;
                        for (name, material) in found.materials.iter() {
                            materials.entry(name.clone()).or_insert_with(|| {
                                let mut material = material.clone();
                                material.maps = material
                                    .maps
                                    .map(|_, t| Some(source::normalize(&folder.join(t))));
                                (material, file.clone())
                            });
                        }
                    }
                    Err(Unread(e)) => errors.push(e),
                }
            }
            // A line naming several libraries needs one of them, as in tinyobjloader. A model
            // shipped without its MTL loads as tobj, Blender and trimesh load it: its faces
            // in the default material.
            if !loaded_any {
                self.warnings.extend(errors.into_iter().map(|mut e| {
                    e.message.push_str("; the materials it would define are missing, so the faces using them get the default material");
                    e
                }));
                every_library_read = false;
            }
        }
        (materials, every_library_read)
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
                    opacity: inline.opacity,
                    maps: Maps {
                        diffuse: inline.texture.clone(),
                        specular: inline.specular_texture.clone(),
                        emission: inline.emission_texture.clone(),
                        alpha: inline.alpha_texture.clone(),
                        normal: inline.normal_texture.clone(),
                    }
                    .map(|_, t| Some(source::normalize(&self.scene_folder.join(t)))),
                    height_scale: None,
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
                // `usemtl` naming nothing was warned of where the OBJ was read.
                (None, Some((name, _))) if name.is_empty() => {
                    Ok((Material::fallback(), MaterialSource::Fallback))
                }
                (None, Some((name, line))) => match libraries.get(name) {
                    Some((m, file)) => Ok((m.clone(), MaterialSource::Mtl(file.clone()))),
                    None => {
                        // Exporters leave such names behind (McGuire's CornellBox-Glossy names a
                        // `light` its MTL lacks); tobj and Blender draw the part in a default
                        // material too. With a library that failed, that failure is the report.
                        let warned = (obj_path.to_path_buf(), *line);
                        if libraries_complete && self.unknown_materials_warned.insert(warned) {
                            self.warnings.push(InputError::at_line(
                                obj_path,
                                *line,
                                format!(
                                    "usemtl '{name}': no material of that name in the file's mtllib libraries; its faces get the default material"
                                ),
                            ));
                        }
                        Ok((
                            Material::fallback(),
                            MaterialSource::UnknownName(name.clone()),
                        ))
                    }
                },
                (None, None) => Ok((Material::fallback(), MaterialSource::Fallback)),
            },
        };
        result.map_err(|e| self.problems.push(e)).ok()
    }

    /// Reads `path` through the cache, or where it is not there the file beside it whose name
    /// differs only in letter case: that one is said as taken for `what`, and watched.
    fn read_as_named(
        &mut self,
        path: &Path,
        kind: FileKind,
        what: &str,
    ) -> Result<(Vec<u8>, u64), ReadError> {
        let (bytes, hash, other) = self.cache.read_as_named(path, kind)?;
        if let Some(other) = other {
            self.list(&other);
            self.warnings.push(InputError::new(
                path,
                format!(
                    "no such file; took {}, whose name differs only in letter case, as the {what}",
                    other.display()
                ),
            ));
        }
        Ok((bytes, hash))
    }

    /// The image `path` names for `role` of `material`, loaded once a scene for each way maps
    /// read it (see [`ImageUse`]).
    fn texture(&mut self, path: &Path, material: &Material, role: MapRole) -> Option<usize> {
        let material_name = &material.name;
        let usage = ImageUse::of(role, material.height_scale);
        let role = match usage {
            ImageUse::HeightsToNormals(_) => "bump".to_string(),
            _ => role.to_string(),
        };
        let key = (path.to_path_buf(), usage);
        if let Some(&known) = self.texture_index.get(&key) {
            return known;
        }
        self.list(path);
        let limits = self.cache.limits;
        let loaded = self
            .read_as_named(path, FileKind::Texture, &format!("{role} texture"))
            .map_err(|e| {
                TextureRefusal::Unreadable(InputError::new(
                    path,
                    format!("cannot read texture: {e}"),
                ))
            })
            .and_then(|bytes| {
                cached(&mut self.cache.textures, &key, bytes, |bytes| {
                    Ok(usage.apply(texture::decode_texture(bytes, path, &limits)?))
                })
            });
        let of = format!("{role} texture of material '{material_name}'");
        match loaded {
            Ok(image) => {
                self.textures.push(image);
                self.texture_index
                    .insert(key, Some(self.textures.len() - 1));
                Some(self.textures.len() - 1)
            }
            Err(TextureRefusal::TooLarge(mut e)) => {
                e.message = format!("{} ({of})", e.message);
                self.problems.push(e);
                self.texture_index.insert(key, None);
                None
            }
            // Drawn without it, as peers draw a model whose texture is missing or unreadable.
            Err(TextureRefusal::Unreadable(mut e)) => {
                e.message = format!("{} ({of}); drawn without it", e.message);
                self.warnings.push(e);
                self.texture_index.insert(key, None);
                None
            }
        }
    }
}

/// Why a library of an `mtllib` line gave no materials.
enum LibraryRefusal {
    /// It could not be read (not there, say): the OBJ loads without its materials.
    Unread(InputError),
    /// It was read and is broken: an error.
    Broken(InputError),
}

/// The materials of one OBJ's `mtllib` lines, by name, with the file each came from.
#[derive(Clone)]
struct Libraries {
    materials: Arc<HashMap<String, (Material, PathBuf)>>,
    /// Every library loaded: a material missing from them is then the OBJ's own mistake.
    complete: bool,
}

/// Every part of `file` fits the graphics device's buffers.
fn check_part_sizes(file: &ObjFile, path: &Path, limits: &Limits) -> Result<(), InputError> {
    for part in &file.parts {
        let bytes = part.mesh.largest_buffer_bytes();
        if bytes > limits.max_buffer_bytes {
            return Err(InputError::new(
                path,
                format!(
                    "part '{}' needs a {bytes}-byte buffer ({} vertices, {} triangles); the graphics device holds at most {} bytes in one",
                    part.name,
                    part.mesh.vertices.len(),
                    part.mesh.triangle_count(),
                    limits.max_buffer_bytes
                ),
            ));
        }
    }
    Ok(())
}

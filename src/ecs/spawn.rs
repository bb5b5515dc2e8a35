//! A loaded scene → entities: one per part, light, light marker, and the camera. The same
//! function fills an empty World and brings a running one up to date after a reload, touching
//! only what differs, so change detection uploads only what changed.

use std::collections::HashMap;
use std::sync::Arc;

use bevy_ecs::prelude::*;
use glam::{Quat, Vec3};

use super::components::*;
use crate::assets::mesh::MeshData;
use crate::assets::{LoadedScene, MaterialSource};
use crate::material::Material;
use crate::scene::{CameraDesc, LightDesc, TransformDesc};

/// The marker cube's half size as a share of the scene's bounding-box diagonal, so it reads the
/// same in a scene one unit or one kilometre across.
const MARKER_SIZE_SHARE: f32 = 0.01;

/// What a sync did, for the reload log.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct SyncReport {
    pub spawned: usize,
    pub updated: usize,
    pub despawned: usize,
    /// The World's camera was set from the scene file (the first load, or an edit of its
    /// camera): the viewer then leaves the user's view for it.
    pub camera_changed: bool,
}

/// The components one scene entity should have; `None` means it should not have that one.
#[derive(Default)]
struct Desired {
    name: String,
    part_of: Option<PartOf>,
    transform: Option<Transform>,
    mesh: Option<MeshId>,
    surface: Option<Surface>,
    light: Option<Light>,
    marker_of: Option<String>,
    animated: Option<Animated>,
}

/// Makes the World hold exactly the scene: spawns what is new, updates what changed, despawns
/// what went away. Resources (meshes, textures, look, clock) are replaced only when different.
pub fn sync_scene(world: &mut World, scene: &LoadedScene) -> SyncReport {
    let desc = &scene.desc;
    let mut report = SyncReport::default();
    set_resource(
        world,
        SceneLook {
            background: desc.background.into(),
            color: desc.color,
        },
    );
    if !world.contains_resource::<SceneClock>() {
        world.insert_resource(SceneClock::default());
    }
    report.camera_changed = sync_camera(world, &desc.camera);

    let mut meshes: Vec<Arc<MeshData>> = Vec::new();
    let mut desired: Vec<(String, Desired)> = Vec::new();
    let mut bounds: Option<(Vec3, Vec3)> = None;
    let clock = world.resource::<SceneClock>().seconds;
    for object in &scene.objects {
        let base = transform_from_desc(&object.transform);
        // A group split by material gives parts of one name: each still needs its own key.
        let mut repeats: HashMap<&str, usize> = HashMap::new();
        for part in &object.parts {
            let repeat = repeats.entry(part.name.as_str()).or_default();
            let key = match *repeat {
                0 => format!("{}/{}", object.key, part.name),
                n => format!("{}/{}#{n}", object.key, part.name),
            };
            *repeat += 1;
            if let Some((lo, hi)) = part.mesh.bounds_under(base.matrix()) {
                bounds = Some(bounds.map_or((lo, hi), |(l, h)| (l.min(lo), h.max(hi))));
            }
            let mesh = mesh_id(&mut meshes, &part.mesh);
            let animations: Vec<_> = object
                .animations
                .iter()
                .chain(object.part_animations.get(&part.name).into_iter().flatten())
                .cloned()
                .collect();
            let (transform, animated) = posed(base, animations, clock);
            desired.push((
                key,
                Desired {
                    name: part.name.clone(),
                    part_of: Some(PartOf(object.name.clone())),
                    transform: Some(transform),
                    mesh: Some(mesh),
                    surface: Some(Surface {
                        material: part.material.clone(),
                        texture: part.texture.map(|t| TextureId(t as u32)),
                        source: part.material_source.clone(),
                    }),
                    animated,
                    ..Desired::default()
                },
            ));
        }
    }

    let marker_half_size = bounds.map_or(0.05, |(lo, hi)| {
        let size = MARKER_SIZE_SHARE * (hi - lo).length();
        if size.is_finite() && size > 0.0 {
            size
        } else {
            0.05
        }
    });
    let mut marker_mesh = None;
    for (i, light) in desc.lights.iter().enumerate() {
        let (component, position, marker, animations) = light_from_desc(light);
        let (transform, animated) = posed(
            Transform::from_translation(position),
            animations.to_vec(),
            clock,
        );
        let key = format!("light {i}");
        if marker {
            let mesh = *marker_mesh.get_or_insert_with(|| mesh_id(&mut meshes, marker_cube()));
            desired.push((
                format!("{key} marker"),
                Desired {
                    name: format!("{key} marker"),
                    transform: Some(Transform {
                        scale: Vec3::splat(marker_half_size),
                        ..transform
                    }),
                    mesh: Some(mesh),
                    surface: Some(Surface {
                        material: Material::unlit("light marker", marker_colour(&component)),
                        texture: None,
                        source: MaterialSource::Fallback,
                    }),
                    marker_of: Some(key.clone()),
                    ..Desired::default()
                },
            ));
        }
        desired.push((
            key.clone(),
            Desired {
                name: key,
                transform: Some(transform),
                light: Some(component),
                animated,
                ..Desired::default()
            },
        ));
    }
    set_meshes(world, meshes);
    set_textures(world, &scene.textures);

    // Lights first, so markers can name the entity they follow.
    desired.sort_by_key(|(_, d)| d.marker_of.is_some());
    let mut existing: HashMap<String, Entity> = world
        .query::<(Entity, &SceneKey)>()
        .iter(world)
        .map(|(e, k)| (k.0.clone(), e))
        .collect();
    let mut entity_of_key: HashMap<String, Entity> = HashMap::new();
    for (key, wanted) in desired {
        let entity = match existing.remove(&key) {
            Some(entity) => {
                if apply(world, entity, wanted, &entity_of_key) {
                    report.updated += 1;
                }
                entity
            }
            None => {
                let entity = world.spawn(SceneKey(key.clone())).id();
                apply(world, entity, wanted, &entity_of_key);
                report.spawned += 1;
                entity
            }
        };
        entity_of_key.insert(key, entity);
    }
    for (_, entity) in existing.into_iter().filter(|(key, _)| key != CAMERA_KEY) {
        world.despawn(entity);
        report.despawned += 1;
    }
    report
}

const CAMERA_KEY: &str = "camera";

/// The transform an entity shows now, and its animations: a reload while the clock stands
/// (paused, or at any moment) must not snap animated entities back to their first pose.
fn posed(
    base: Transform,
    animations: Vec<crate::animation::Animation>,
    clock: f64,
) -> (Transform, Option<Animated>) {
    if animations.is_empty() {
        return (base, None);
    }
    let now = crate::animation::apply(&animations, &base, clock);
    (now, Some(Animated { base, animations }))
}

/// One cube for every marker of every reload, so a reload never uploads it again.
fn marker_cube() -> &'static Arc<MeshData> {
    static CUBE: std::sync::OnceLock<Arc<MeshData>> = std::sync::OnceLock::new();
    CUBE.get_or_init(|| Arc::new(MeshData::cube(1.0)))
}

/// Spawns the camera, or moves it to the scene's camera when the scene file's camera changed;
/// returns whether the World's camera now is the scene file's.
fn sync_camera(world: &mut World, desc: &CameraDesc) -> bool {
    let camera = Camera {
        eye: desc.eye.into(),
        target: desc.target.into(),
        up: desc.up.into(),
        fov_y_degrees: desc.fov_y,
        near: desc.near,
        far: desc.far,
    };
    let mut cameras = world.query::<(&mut SceneCamera, &mut Camera)>();
    match cameras.iter_mut(world).next() {
        Some((mut scene_camera, mut live)) => {
            if scene_camera.0 == camera {
                return false;
            }
            scene_camera.0 = camera;
            *live = camera;
            true
        }
        None => {
            world.spawn((
                SceneKey(CAMERA_KEY.into()),
                Name::new("camera"),
                camera,
                SceneCamera(camera),
            ));
            true
        }
    }
}

/// Gives `entity` exactly the wanted components; returns whether anything changed.
fn apply(
    world: &mut World,
    entity: Entity,
    wanted: Desired,
    entity_of_key: &HashMap<String, Entity>,
) -> bool {
    let marker = wanted
        .marker_of
        .as_ref()
        .and_then(|key| entity_of_key.get(key))
        .map(|&light| LightMarker { light });
    let matrices = wanted.transform.as_ref().map(WorldMatrices::of);
    let mut changed = set(world, entity, Some(Name::new(wanted.name)));
    changed |= set(world, entity, wanted.part_of);
    changed |= set(world, entity, wanted.transform);
    if changed_or_missing::<WorldMatrices>(world, entity, matrices.as_ref()) {
        set(world, entity, matrices);
    }
    changed |= set(world, entity, wanted.mesh);
    changed |= set(world, entity, wanted.surface);
    changed |= set(world, entity, wanted.light);
    changed |= set(world, entity, marker);
    changed |= set(world, entity, wanted.animated);
    changed
}

fn changed_or_missing<C: Component + PartialEq>(
    world: &World,
    entity: Entity,
    wanted: Option<&C>,
) -> bool {
    world.get::<C>(entity) != wanted
}

/// Inserts, replaces or removes one component, only when it differs, so unchanged components
/// keep their change ticks.
fn set<C: Component + PartialEq>(world: &mut World, entity: Entity, wanted: Option<C>) -> bool {
    let current = world.get::<C>(entity);
    if current == wanted.as_ref() {
        return false;
    }
    let mut entity = world.entity_mut(entity);
    match wanted {
        Some(component) => {
            entity.insert(component);
        }
        None => {
            entity.remove::<C>();
        }
    }
    true
}

fn set_resource<R: Resource + PartialEq>(world: &mut World, value: R) {
    if world.get_resource::<R>() != Some(&value) {
        world.insert_resource(value);
    }
}

/// Meshes are identified by their `Arc`: an unchanged file keeps its mesh objects, so the list
/// (and the renderer's copy of it) stays the same.
fn set_meshes(world: &mut World, meshes: Vec<Arc<MeshData>>) {
    let same = world.get_resource::<Meshes>().is_some_and(|current| {
        current.0.len() == meshes.len()
            && current
                .0
                .iter()
                .zip(&meshes)
                .all(|(a, b)| Arc::ptr_eq(a, b))
    });
    if !same {
        world.insert_resource(Meshes(meshes));
    }
}

fn set_textures(world: &mut World, textures: &[Arc<crate::assets::texture::TextureImage>]) {
    let same = world.get_resource::<Textures>().is_some_and(|current| {
        current.0.len() == textures.len()
            && current
                .0
                .iter()
                .zip(textures)
                .all(|(a, b)| Arc::ptr_eq(a, b))
    });
    if !same {
        world.insert_resource(Textures(textures.to_vec()));
    }
}

fn mesh_id(meshes: &mut Vec<Arc<MeshData>>, mesh: &Arc<MeshData>) -> MeshId {
    let index = meshes
        .iter()
        .position(|m| Arc::ptr_eq(m, mesh))
        .unwrap_or_else(|| {
            meshes.push(mesh.clone());
            meshes.len() - 1
        });
    MeshId(index as u32)
}

pub fn transform_from_desc(desc: &TransformDesc) -> Transform {
    let rotation = desc
        .rotate
        .as_ref()
        .and_then(|r| {
            Vec3::from(r.axis)
                .try_normalize()
                .map(|axis| (axis, r.degrees))
        })
        .map_or(Quat::IDENTITY, |(axis, degrees)| {
            Quat::from_axis_angle(axis, degrees.to_radians())
        });
    Transform {
        translation: desc.translate.into(),
        rotation,
        scale: desc.scale.into(),
    }
}

/// The light component, its position, whether it wants a marker, and its animations.
fn light_from_desc(desc: &LightDesc) -> (Light, Vec3, bool, &[crate::animation::Animation]) {
    match desc {
        LightDesc::Point(p) => (
            Light {
                kind: LightKind::Point {
                    attenuation: p.attenuation.map(Vec3::from),
                },
                ambient: p.ambient.into(),
                diffuse: p.diffuse.into(),
                specular: p.specular.into(),
            },
            p.position.into(),
            p.marker,
            &p.animations,
        ),
        LightDesc::Directional(d) => (
            Light {
                kind: LightKind::Directional {
                    direction: Vec3::from(d.direction).normalize(),
                },
                ambient: d.ambient.into(),
                diffuse: d.diffuse.into(),
                specular: d.specular.into(),
            },
            Vec3::ZERO,
            false,
            &[],
        ),
    }
}

/// The marker shows the light's brightest term, capped at white: the original program's white
/// cube for its white light.
fn marker_colour(light: &Light) -> Vec3 {
    light.diffuse.max(light.specular).min(Vec3::ONE)
}

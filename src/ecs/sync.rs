//! A loaded scene → entities: one per part, light, light marker, and the camera. The same
//! function fills an empty World and brings a running one up to date after a reload, touching
//! only what differs, so change detection uploads only what changed.

use std::collections::HashMap;
use std::sync::Arc;

use bevy_ecs::prelude::*;
use glam::{DVec3, Vec3};

use super::components::*;
use crate::assets::LoadedScene;
use crate::core::animation::{self, Animation};
use crate::core::color::ColorMode;
use crate::core::material::{Maps, Material, MaterialSource, SharedMaterials};
use crate::core::mesh::MeshData;
use crate::core::texture::TextureImage;
use crate::core::transform::Transform;
use crate::scene::{CameraDesc, LightDesc};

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
    headlight: Option<Headlight>,
    marker_of: Option<String>,
    animated: Option<Animated>,
}

/// Makes the World hold exactly the scene: spawns what is new, updates what changed, despawns
/// what went away. Resources (meshes, textures, look, clock) are replaced only when different.
pub fn sync_scene(world: &mut World, scene: &LoadedScene) -> SyncReport {
    set_resource(
        world,
        SceneLook {
            background: scene.desc.color.linear(scene.desc.background.into()),
            shading: scene.desc.shading,
            color: scene.desc.color,
        },
    );
    if !world.contains_resource::<SceneClock>() {
        world.insert_resource(SceneClock::default());
    }
    let camera_changed = sync_camera(world, &scene.desc.camera);
    let clock = world.resource::<SceneClock>().seconds;
    // Each part's entity is applied as it is planned: a plan of a million entities held whole
    // would be the load's peak.
    let mut entities = Entities::of(world);
    let mut meshes = MeshList::default();
    let mut materials = SharedMaterials::default();
    let bounds = plan_parts(scene, clock, &mut meshes, &mut materials, |key, wanted| {
        entities.apply(world, key, wanted);
    });
    let mut lights = plan_lights(
        &scene.desc.lights,
        &scene.desc.camera,
        scene.desc.color,
        marker_half_size(bounds),
        clock,
        &mut meshes,
    );
    // Lights before markers, so markers can name the entity they follow.
    lights.sort_by_key(|(_, wanted)| wanted.marker_of.is_some());
    for (key, wanted) in lights {
        let light = key.clone();
        let entity = entities.apply(world, key, wanted);
        entities.lights.insert(light, entity);
    }
    set_meshes(world, meshes.list);
    set_textures(world, &scene.textures);
    SyncReport {
        camera_changed,
        ..entities.finish(world)
    }
}

/// One entity per part, given to `apply` with its key as it is planned; returns the bounds of
/// every part, for sizing the light markers.
fn plan_parts(
    scene: &LoadedScene,
    clock: f64,
    meshes: &mut MeshList,
    materials: &mut SharedMaterials,
    mut apply: impl FnMut(String, Desired),
) -> Option<(DVec3, DVec3)> {
    let mut bounds: Option<(DVec3, DVec3)> = None;
    let mut looks = SharedLooks::default();
    for object in &scene.objects {
        let base = object.transform.transform();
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
            let animations: Vec<_> = object
                .animations
                .iter()
                .chain(object.part_animations.get(&part.name).into_iter().flatten())
                .cloned()
                .collect();
            let (transform, animated) = posed(base, animations, clock);
            let desired = Desired {
                name: part.name.clone(),
                part_of: Some(PartOf(object.name.clone())),
                transform: Some(transform),
                mesh: Some(meshes.id(&part.mesh)),
                surface: Some(looks.share(
                    materials.share(part.material.in_linear(scene.desc.color)),
                    part.maps.map(|_, &t| Some(TextureId(t as u32))),
                    &part.material_source,
                )),
                animated,
                ..Desired::default()
            };
            apply(key, desired);
        }
    }
    bounds
}

/// One [`Surface`] for all the parts of a sync that look the same: same material (shared
/// already), maps and source.
#[derive(Default)]
struct SharedLooks<'a> {
    by_look: HashMap<(*const Material, Maps<TextureId>, &'a MaterialSource), Surface>,
}

impl<'a> SharedLooks<'a> {
    fn share(
        &mut self,
        material: Arc<Material>,
        maps: Maps<TextureId>,
        source: &'a MaterialSource,
    ) -> Surface {
        (self.by_look.entry((Arc::as_ptr(&material), maps, source)))
            .or_insert_with(|| {
                Surface(Arc::new(Look {
                    material,
                    maps,
                    source: source.clone(),
                }))
            })
            .clone()
    }
}

/// One entity per light, and a marker cube beside each point or spot light that wants one.
fn plan_lights(
    lights: &[LightDesc],
    camera: &CameraDesc,
    color: ColorMode,
    marker_half_size: f32,
    clock: f64,
    meshes: &mut MeshList,
) -> Vec<(String, Desired)> {
    let mut planned = Vec::with_capacity(2 * lights.len());
    for (i, light) in lights.iter().enumerate() {
        let (component, position, marker, animations) = light_from_desc(light, camera, color);
        let (transform, animated) = posed(
            Transform::from_translation(position),
            animations.to_vec(),
            clock,
        );
        let key = format!("light {i}");
        if marker {
            let desired = Desired {
                name: format!("{key} marker"),
                transform: Some(Transform {
                    scale: Vec3::splat(marker_half_size),
                    ..transform
                }),
                mesh: Some(meshes.id(marker_cube())),
                surface: Some(Surface(Arc::new(Look {
                    material: Arc::new(Material::unlit("light marker", marker_colour(&component))),
                    maps: Maps::default(),
                    source: MaterialSource::Fallback,
                }))),
                marker_of: Some(key.clone()),
                ..Desired::default()
            };
            planned.push((format!("{key} marker"), desired));
        }
        let headlight = match light {
            LightDesc::Headlight(_) => Some(Headlight {
                ambient: component.ambient,
                diffuse: component.diffuse,
                specular: component.specular,
            }),
            _ => None,
        };
        let desired = Desired {
            name: key.clone(),
            transform: Some(transform),
            light: Some(component),
            headlight,
            animated,
            ..Desired::default()
        };
        planned.push((key, desired));
    }
    planned
}

/// The meshes the scene's entities draw, each once, in first-use order.
#[derive(Default)]
struct MeshList {
    list: Vec<Arc<MeshData>>,
    /// Meshes are told apart by their `Arc`'s address: the same file part is the same mesh.
    id_of: HashMap<*const MeshData, MeshId>,
}

impl MeshList {
    fn id(&mut self, mesh: &Arc<MeshData>) -> MeshId {
        *self.id_of.entry(Arc::as_ptr(mesh)).or_insert_with(|| {
            self.list.push(mesh.clone());
            MeshId(self.list.len() as u32 - 1)
        })
    }
}

/// The marker cube's half size: a share of the scene's bounding-box diagonal.
fn marker_half_size(bounds: Option<(DVec3, DVec3)>) -> f32 {
    const FALLBACK: f32 = 0.05;
    bounds.map_or(FALLBACK, |(lo, hi)| {
        let size = MARKER_SIZE_SHARE * (hi - lo).length() as f32;
        if size.is_finite() && size > 0.0 {
            size
        } else {
            FALLBACK
        }
    })
}

/// The World's scene entities being brought in line with the scene: each entity asked for
/// updates the one of its key, or is spawned; [`Entities::finish`] despawns every scene entity
/// no longer asked for.
struct Entities {
    /// Scene entities not yet asked for, by key.
    existing: HashMap<String, Entity>,
    /// The light entities, by key, for their markers to follow.
    lights: HashMap<String, Entity>,
    report: SyncReport,
}

impl Entities {
    fn of(world: &mut World) -> Self {
        Self {
            existing: world
                .query::<(Entity, &SceneKey)>()
                .iter(world)
                .map(|(e, k)| (k.0.clone(), e))
                .collect(),
            lights: HashMap::new(),
            report: SyncReport::default(),
        }
    }

    fn apply(&mut self, world: &mut World, key: String, wanted: Desired) -> Entity {
        match self.existing.remove(&key) {
            Some(entity) => {
                if apply(world, entity, wanted, &self.lights) {
                    self.report.updated += 1;
                }
                entity
            }
            None => {
                self.report.spawned += 1;
                spawn(world, key, wanted, &self.lights)
            }
        }
    }

    fn finish(self, world: &mut World) -> SyncReport {
        let mut report = self.report;
        for (_, entity) in self
            .existing
            .into_iter()
            .filter(|(key, _)| key != CAMERA_KEY)
        {
            world.despawn(entity);
            report.despawned += 1;
        }
        report
    }
}

const CAMERA_KEY: &str = "camera";

/// The transform an entity shows now, and its animations: a reload while the clock stands
/// (paused, or at any moment) must not snap animated entities back to their first pose.
fn posed(base: Transform, animations: Vec<Animation>, clock: f64) -> (Transform, Option<Animated>) {
    if animations.is_empty() {
        return (base, None);
    }
    let now = animation::apply(&animations, &base, clock);
    let animations = animations.into_iter().collect();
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
        up: DVec3::from(desc.up).as_vec3(),
        fov_y_degrees: desc.fov_y,
        near: desc.near,
        far: desc.far,
    };
    let animation =
        (!desc.animations.is_empty() || !desc.target_animations.is_empty()).then(|| {
            AnimatedCamera {
                eye: desc.animations.clone(),
                target: desc.target_animations.clone(),
            }
        });
    let mut cameras = world.query::<(Entity, &SceneCamera, Option<&AnimatedCamera>)>();
    let existing = cameras
        .iter(world)
        .next()
        .map(|(entity, scene_camera, animated)| {
            let unchanged = scene_camera.0 == camera && animated == animation.as_ref();
            (entity, unchanged)
        });
    let entity = match existing {
        Some((_, true)) => return false,
        Some((entity, false)) => {
            world
                .entity_mut(entity)
                .insert((camera, SceneCamera(camera)));
            entity
        }
        None => world
            .spawn((
                SceneKey(CAMERA_KEY.into()),
                Name::new("camera"),
                camera,
                SceneCamera(camera),
            ))
            .id(),
    };
    let mut entity = world.entity_mut(entity);
    match animation {
        Some(animation) => entity.insert(animation),
        None => entity.remove::<AnimatedCamera>(),
    };
    true
}

/// A new entity with the wanted components. A part's come as one bundle, so it is moved into
/// its archetype once: inserted one at a time, each of a million cubes was moved through seven
/// archetypes on its way.
fn spawn(
    world: &mut World,
    key: String,
    wanted: Desired,
    lights: &HashMap<String, Entity>,
) -> Entity {
    match wanted {
        Desired {
            name,
            part_of: Some(part_of),
            transform: Some(transform),
            mesh: Some(mesh),
            surface: Some(surface),
            light: None,
            headlight: None,
            marker_of: None,
            animated,
        } => {
            let matrices = WorldMatrices::of(&transform);
            let bundle = (SceneKey(key), Name::new(name), part_of, transform, matrices);
            let mut entity = world.spawn((bundle, mesh, surface));
            if let Some(animated) = animated {
                entity.insert(animated);
            }
            entity.id()
        }
        wanted => {
            let entity = world.spawn(SceneKey(key)).id();
            apply(world, entity, wanted, lights);
            entity
        }
    }
}

/// Gives `entity` exactly the wanted components; returns whether anything changed.
fn apply(
    world: &mut World,
    entity: Entity,
    wanted: Desired,
    lights: &HashMap<String, Entity>,
) -> bool {
    let marker = wanted
        .marker_of
        .as_ref()
        .and_then(|key| lights.get(key))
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
    changed |= set(world, entity, wanted.headlight);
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

/// Meshes and images are identified by their `Arc`: an unchanged file keeps its objects, so the
/// list (and the renderer's copy of it) stays the same.
fn set_meshes(world: &mut World, meshes: Vec<Arc<MeshData>>) {
    if !world
        .get_resource::<Meshes>()
        .is_some_and(|current| same_arcs(&current.0, &meshes))
    {
        world.insert_resource(Meshes(meshes));
    }
}

fn set_textures(world: &mut World, textures: &[Arc<TextureImage>]) {
    if !world
        .get_resource::<Textures>()
        .is_some_and(|current| same_arcs(&current.0, textures))
    {
        world.insert_resource(Textures(textures.to_vec()));
    }
}

fn same_arcs<T>(a: &[Arc<T>], b: &[Arc<T>]) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(a, b)| Arc::ptr_eq(a, b))
}

/// The light component, its position, whether it wants a marker, and its animations. A
/// headlight shines the way the scene's camera looks, until `aim_headlights` follows the camera.
fn light_from_desc<'a>(
    desc: &'a LightDesc,
    camera: &CameraDesc,
    color: ColorMode,
) -> (Light, DVec3, bool, &'a [Animation]) {
    let linear = |written: crate::scene::Rgb| color.linear(written.into());
    match desc {
        LightDesc::Point(p) => (
            Light {
                kind: LightKind::Point {
                    attenuation: p.attenuation.map(Vec3::from),
                },
                ambient: linear(p.ambient),
                diffuse: linear(p.diffuse),
                specular: linear(p.specular),
                shadows: p.shadows,
            },
            p.position.into(),
            p.marker,
            &p.animations,
        ),
        LightDesc::Spot(s) => (
            Light {
                kind: LightKind::Spot {
                    direction: DVec3::from(s.direction).normalize().as_vec3(),
                    cos_inner: s.inner_degrees.to_radians().cos(),
                    cos_outer: s.outer_degrees.to_radians().cos(),
                    attenuation: s.attenuation.map(Vec3::from),
                },
                ambient: linear(s.ambient),
                diffuse: linear(s.diffuse),
                specular: linear(s.specular),
                shadows: s.shadows,
            },
            s.position.into(),
            s.marker,
            &s.animations,
        ),
        LightDesc::Directional(d) => (
            Light {
                kind: LightKind::Directional {
                    direction: DVec3::from(d.direction).normalize().as_vec3(),
                },
                ambient: linear(d.ambient),
                diffuse: linear(d.diffuse),
                specular: linear(d.specular),
                shadows: d.shadows,
            },
            DVec3::ZERO,
            false,
            &[],
        ),
        LightDesc::Headlight(h) => (
            Light {
                kind: LightKind::Directional {
                    direction: crate::core::transform::unit_direction(
                        DVec3::from(camera.target) - DVec3::from(camera.eye),
                    )
                    .as_vec3(),
                },
                ambient: linear(h.ambient),
                diffuse: linear(h.diffuse),
                specular: linear(h.specular),
                shadows: false,
            },
            DVec3::ZERO,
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

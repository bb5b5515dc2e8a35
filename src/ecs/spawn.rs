//! A loaded scene → entities: one per part, light, light marker, and the camera.

use std::sync::Arc;

use bevy_ecs::prelude::*;
use glam::{Quat, Vec3};

use super::components::*;
use crate::assets::mesh::MeshData;
use crate::assets::{LoadedScene, MaterialSource};
use crate::material::Material;
use crate::scene::{LightDesc, TransformDesc};

/// The marker cube's half size as a share of the scene's bounding-box diagonal, so it reads the
/// same in a scene one unit or one kilometre across.
const MARKER_SIZE_SHARE: f32 = 0.01;

/// Fills an empty World with the scene.
pub fn spawn_scene(world: &mut World, scene: &LoadedScene) {
    let desc = &scene.desc;
    world.insert_resource(SceneLook {
        background: desc.background.into(),
        color: desc.color,
    });
    let camera = &desc.camera;
    world.spawn((
        Name::new("camera"),
        Camera {
            eye: camera.eye.into(),
            target: camera.target.into(),
            up: camera.up.into(),
            fov_y_degrees: camera.fov_y,
            near: camera.near,
            far: camera.far,
        },
    ));

    let mut meshes = Vec::new();
    let mut bounds: Option<(Vec3, Vec3)> = None;
    for object in &scene.objects {
        let transform = transform_from_desc(&object.transform);
        for part in &object.parts {
            if let Some((lo, hi)) = part.mesh.bounds() {
                let model = transform.matrix();
                let (a, b) = (model.transform_point3(lo), model.transform_point3(hi));
                let (lo, hi) = (a.min(b), a.max(b));
                bounds = Some(bounds.map_or((lo, hi), |(l, h)| (l.min(lo), h.max(hi))));
            }
            meshes.push(part.mesh.clone());
            world.spawn((
                Name::new(part.name.clone()),
                PartOf(object.name.clone()),
                transform,
                WorldMatrices::of(&transform),
                MeshId(meshes.len() as u32 - 1),
                Surface {
                    material: part.material.clone(),
                    texture: part.texture.map(|t| TextureId(t as u32)),
                    source: part.material_source.clone(),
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
        let (component, position, marker) = light_from_desc(light);
        let transform = Transform::from_translation(position);
        let light_entity = world
            .spawn((Name::new(format!("light {i}")), component, transform))
            .id();
        if marker {
            let mesh = *marker_mesh.get_or_insert_with(|| {
                meshes.push(Arc::new(MeshData::cube(1.0)));
                MeshId(meshes.len() as u32 - 1)
            });
            let marker_transform = Transform {
                scale: Vec3::splat(marker_half_size),
                ..transform
            };
            world.spawn((
                Name::new(format!("light {i} marker")),
                LightMarker {
                    light: light_entity,
                },
                marker_transform,
                WorldMatrices::of(&marker_transform),
                mesh,
                Surface {
                    material: Material::unlit("light marker", marker_colour(&component)),
                    texture: None,
                    source: MaterialSource::Fallback,
                },
            ));
        }
    }
    world.insert_resource(Meshes(meshes));
    world.insert_resource(Textures(scene.textures.clone()));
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

/// The light component, its position, and whether it wants a marker.
fn light_from_desc(desc: &LightDesc) -> (Light, Vec3, bool) {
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
        ),
    }
}

/// The marker shows the light's brightest term, capped at white: the original program's white
/// cube for its white light.
fn marker_colour(light: &Light) -> Vec3 {
    light.diffuse.max(light.specular).min(Vec3::ONE)
}

//! Shadow maps, made only in a scene where some light casts shadows: one depth layer per spot
//! of at most 60°, six per point light or wider spot (a cube, one face per axis direction), and
//! a few cascades per directional light (`cascades`). Each frame the layers' light matrices are
//! worked out relative to the eye, in f64 as every position is, and the parts' depth is drawn
//! (by `shadow_pass`) into each layer whose light, bounds, fit or casters changed
//! ([`LayerSource`]) before the main pass reads them.

use glam::{DMat4, DVec3, Mat4};

use crate::core::mesh::box_corners;
use wgpu::util::DeviceExt;

use super::cascades::{CASCADES, CameraView, CascadeFit, cascade_views};
use crate::core::lighting::MAX_LIGHTS;
use crate::ecs::components::{Light, LightKind};
use crate::render::gpu_types::{LayerLayout, ShadowSlot};

/// Layers enough for every light to be a point light.
pub const MAX_SHADOW_LAYERS: usize = MAX_LIGHTS * 6;
/// Texels a side of each layer.
pub const SHADOW_MAP_SIZE: u32 = 1024;
/// Texels a side of each layer in a scene where a directional light casts shadows: its
/// cascades spread a map over the whole depth of the view, where a point light's face covers
/// a room at most. At 1024 the conference room seen from inside has 94.3 % of its shadow
/// edges within 2 pixels of shadow rays' (the blinds and picture frames at the far wall lose
/// theirs); at 2048, 98.6 % with the old bias and 99.8 % with the cascades' own (README,
/// "Shadows").
pub const CASCADE_MAP_SIZE: u32 = 2048;
pub const SHADOW_DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;

/// A spot light wider than this many degrees (its outer half angle) is given a cube, as a
/// point light is: one perspective map that wide would spread its texels thin, and past 90°
/// could not hold the cone at all.
const WIDEST_SINGLE_MAP_SPOT_DEGREES: f32 = 60.0;

/// How a shadow-casting light's layers cover what it lights.
fn layout(light: &Light) -> LayerLayout {
    match light.kind {
        LightKind::Point { .. } => LayerLayout::Cube,
        LightKind::Spot { cos_outer, .. }
            if cos_outer < WIDEST_SINGLE_MAP_SPOT_DEGREES.to_radians().cos() =>
        {
            LayerLayout::Cube
        }
        LightKind::Spot { .. } => LayerLayout::Single,
        LightKind::Directional { .. } => LayerLayout::Cascades(CASCADES),
    }
}

/// The texels a side of the layers of lights in `slots`.
pub fn map_size(slots: &[Option<ShadowSlot>]) -> u32 {
    let cascades = |slot: &ShadowSlot| matches!(slot.layout, LayerLayout::Cascades(_));
    if slots.iter().flatten().any(cascades) {
        CASCADE_MAP_SIZE
    } else {
        SHADOW_MAP_SIZE
    }
}

/// Each light's layers (none for a light without shadows), in order, and how many there are
/// in all.
pub fn assign_layers<'a>(
    lights: impl Iterator<Item = &'a Light>,
) -> (Vec<Option<ShadowSlot>>, u32) {
    let mut next = 0;
    let slots = lights
        .map(|light| {
            light.shadows.then(|| {
                let slot = ShadowSlot {
                    first_layer: next,
                    layout: layout(light),
                };
                next += slot.layout.layers();
                slot
            })
        })
        .collect();
    (slots, next)
}

/// The light's views of the scene, each a projection of positions relative to the eye, and
/// for a directional light each cascade's fit: one view for a spot of at most 60°, six for a
/// point light or a wider spot, a few cascades fitted to `view` for a directional light (its
/// fits kept from `previous`, by cascade, while they serve, each snapped to a layer of
/// `map_size` texels a side). `at` is the light's position, `bounds` those of every part, both
/// in world space.
pub fn light_views(
    light: &Light,
    at: DVec3,
    view: CameraView,
    bounds: (DVec3, DVec3),
    (previous, map_size): (&[Option<CascadeFit>], u32),
) -> Vec<(Mat4, Option<CascadeFit>)> {
    let eye = view.camera.eye;
    let (lo, hi) = bounds;
    let centre = (lo + hi) * 0.5 - eye;
    let radius = ((hi - lo).length() * 0.5).max(1e-9);
    let from = at - eye;
    // The farthest the scene reaches from the light.
    let far = (from - centre).length() + radius;
    let look = |towards: DVec3| {
        let up = if towards.normalize().y.abs() < 0.99 {
            DVec3::Y
        } else {
            DVec3::Z
        };
        glam::dcamera::rh::view::look_at_mat4(from, from + towards, up)
    };
    let perspective =
        |fov: f64| glam::dcamera::rh::proj::directx::perspective(fov, 1.0, far * 1e-4, far);
    let views: Vec<(DMat4, Option<CascadeFit>)> = match (light.kind, layout(light)) {
        (LightKind::Directional { direction }, _) => {
            cascade_views(direction, view, bounds, (previous, map_size))
                .into_iter()
                .map(|(matrix, fit)| (matrix, Some(fit)))
                .collect()
        }
        (
            LightKind::Spot {
                direction,
                cos_outer,
                ..
            },
            LayerLayout::Single,
        ) => {
            let axis = direction.as_dvec3().normalize();
            let corners = box_corners(lo - eye, hi - eye);
            let fov = spot_field_of_view(from, axis, cos_outer, &corners);
            vec![(perspective(fov) * look(axis), None)]
        }
        // Point lights, and spot lights too wide for one map.
        _ => [
            DVec3::X,
            DVec3::NEG_X,
            DVec3::Y,
            DVec3::NEG_Y,
            DVec3::Z,
            DVec3::NEG_Z,
        ]
        .iter()
        .map(|&axis| (perspective(cube_face_fov(map_size)) * look(axis), None))
        .collect(),
    };
    views
        .into_iter()
        .map(|(matrix, fit)| (matrix.as_mat4(), fit))
        .collect()
}

/// A spot light's field of view: its cone, or where the scene's bounds (their `corners`) lie
/// wholly ahead of the light within a narrower angle, that angle; a little wider than either,
/// so PCF at its edge reads inside the map. `from` is the light's position, `axis` its unit
/// direction.
fn spot_field_of_view(from: DVec3, axis: DVec3, cos_outer: f32, corners: &[DVec3; 8]) -> f64 {
    let cone = f64::from(cos_outer).acos();
    let mut angles = corners.iter().map(|&c| {
        let towards = c - from;
        let along = towards.dot(axis);
        (along > 0.0).then(|| (along / towards.length()).clamp(-1.0, 1.0).acos())
    });
    let widest = angles.try_fold(0.0f64, |widest, angle| Some(widest.max(angle?)));
    2.0 * widest.map_or(cone, |widest| cone.min(widest)) * 1.05
}

/// The field of view of a cube face `map_size` texels a side: wider than 90° by what puts a
/// point at the face's border (45° off its axis) two texels inside its edge, so the filter
/// around it reads depth the face drew.
fn cube_face_fov(map_size: u32) -> f64 {
    let border = 1.0 - 4.0 / f64::from(map_size);
    2.0 * (1.0 / border).atan()
}

/// The layers the maps' texture is made with for `layers` in use. wgpu's GL backend guesses a
/// texture's kind from its layer count (one: a plain 2D texture; six or a multiple: cube maps),
/// and a 2D array sampled as an array then reads nothing (gfx-rs/wgpu#1614): there, a count it
/// would take for another kind gets one layer more, unused.
fn allocated_layers(layers: u32, backend: wgpu::Backend) -> u32 {
    let layers = layers.max(1);
    if backend == wgpu::Backend::Gl && (layers == 1 || layers.is_multiple_of(6)) {
        layers + 1
    } else {
        layers
    }
}

/// The shadow maps and what reads and writes them.
pub struct ShadowMaps {
    /// One view per layer, for the shadow pass to draw into.
    pub layer_views: Vec<wgpu::TextureView>,
    pub matrices: wgpu::Buffer,
    /// The maps, their sampler and the matrices: group 3 of the main pass.
    pub main_group: wgpu::BindGroup,
    /// The matrices and the layer indices: group 3 of the shadow pass, which writes the maps;
    /// layer k binds it at `layer_offset(k)`.
    pub pass_group: wgpu::BindGroup,
    layer_stride: u32,
    /// Texels a side of each layer.
    pub size: u32,
    /// What each layer's depth was last drawn from (`None`: not drawn yet).
    pub drawn_from: Vec<Option<LayerSource>>,
}

/// What a layer's depth is drawn from. The eye is not part of it: a layer's matrix is taken
/// relative to the eye, but the light's view of the world it stands for, and so the depth the
/// layer holds, does not move with the eye. While its source stays and no caster it sees
/// moved, a layer is kept as drawn.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LayerSource {
    /// The light's kind, with its direction and cone (its attenuation too, which only costs a
    /// redraw when it changes).
    pub kind: LightKind,
    pub at: DVec3,
    pub bounds: (DVec3, DVec3),
    /// The draw list and mesh arena the casters were drawn from, by their counts.
    pub casters: (u64, u64),
    /// A cascade's fit to the view.
    pub fit: Option<CascadeFit>,
}

impl ShadowMaps {
    pub fn new(
        device: &wgpu::Device,
        backend: wgpu::Backend,
        (layers, size): (u32, u32),
        main_layout: &wgpu::BindGroupLayout,
        pass_layout: &wgpu::BindGroupLayout,
    ) -> Self {
        let maps = device.create_texture(&wgpu::TextureDescriptor {
            label: Some("shadow maps"),
            size: wgpu::Extent3d {
                width: size,
                height: size,
                depth_or_array_layers: allocated_layers(layers, backend),
            },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: SHADOW_DEPTH_FORMAT,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::TEXTURE_BINDING,
            view_formats: &[],
        });
        let layer_views = (0..layers)
            .map(|layer| {
                maps.create_view(&wgpu::TextureViewDescriptor {
                    dimension: Some(wgpu::TextureViewDimension::D2),
                    base_array_layer: layer,
                    array_layer_count: Some(1),
                    ..Default::default()
                })
            })
            .collect();
        let array_view = maps.create_view(&wgpu::TextureViewDescriptor {
            dimension: Some(wgpu::TextureViewDimension::D2Array),
            ..Default::default()
        });
        let matrices = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("shadow matrices"),
            contents: bytemuck::cast_slice(&[Mat4::IDENTITY.to_cols_array_2d(); MAX_SHADOW_LAYERS]),
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
        });
        let sampler = device.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("shadow maps"),
            mag_filter: wgpu::FilterMode::Linear,
            min_filter: wgpu::FilterMode::Linear,
            compare: Some(wgpu::CompareFunction::LessEqual),
            ..Default::default()
        });
        let main_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("shadow maps"),
            layout: main_layout,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: wgpu::BindingResource::TextureView(&array_view),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: wgpu::BindingResource::Sampler(&sampler),
                },
                wgpu::BindGroupEntry {
                    binding: 2,
                    resource: matrices.as_entire_binding(),
                },
            ],
        });
        let (pass_group, layer_stride) = pass_group(device, pass_layout, &matrices);
        Self {
            layer_views,
            matrices,
            main_group,
            pass_group,
            layer_stride,
            size,
            drawn_from: vec![None; layers as usize],
        }
    }

    /// The dynamic offset of the pass group that draws into `layer`.
    pub fn layer_offset(&self, layer: u32) -> u32 {
        layer * self.layer_stride
    }

    pub fn layer_count(&self) -> u32 {
        self.layer_views.len() as u32
    }
}

/// The shadow pass's group 3 (the light matrices and every layer's index), and the stride
/// between the indices: the dynamic offset that binds layer k is k strides.
fn pass_group(
    device: &wgpu::Device,
    layout: &wgpu::BindGroupLayout,
    matrices: &wgpu::Buffer,
) -> (wgpu::BindGroup, u32) {
    // Each layer's index at its own offset: the pass picks its layer by dynamic offset, as
    // instances already name the entities.
    let layer_stride = device.limits().min_uniform_buffer_offset_alignment.max(16);
    let mut indices = vec![0u32; MAX_SHADOW_LAYERS * layer_stride as usize / 4];
    for layer in 0..MAX_SHADOW_LAYERS {
        indices[layer * layer_stride as usize / 4] = layer as u32;
    }
    let layer_indices = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some("shadow layer indices"),
        contents: bytemuck::cast_slice(&indices),
        usage: wgpu::BufferUsages::UNIFORM,
    });
    let group = device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("shadow pass"),
        layout,
        entries: &[
            wgpu::BindGroupEntry {
                binding: 2,
                resource: matrices.as_entire_binding(),
            },
            wgpu::BindGroupEntry {
                binding: 3,
                resource: wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                    buffer: &layer_indices,
                    offset: 0,
                    size: wgpu::BufferSize::new(16),
                }),
            },
        ],
    });
    (group, layer_stride)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn light(kind: LightKind, shadows: bool) -> Light {
        Light {
            kind,
            ambient: glam::Vec3::ZERO,
            diffuse: glam::Vec3::ONE,
            specular: glam::Vec3::ONE,
            shadows,
        }
    }

    #[test]
    fn lights_take_one_layer_a_cube_of_six_or_cascades_and_none_without_shadows() {
        let point = light(LightKind::Point { attenuation: None }, true);
        let sun = light(
            LightKind::Directional {
                direction: glam::Vec3::NEG_Y,
            },
            true,
        );
        let plain = light(LightKind::Point { attenuation: None }, false);
        let wide_spot = light(
            LightKind::Spot {
                direction: glam::Vec3::NEG_Y,
                cos_inner: 0.5,
                cos_outer: 70f32.to_radians().cos(),
                attenuation: None,
            },
            true,
        );
        let narrow_spot = light(
            LightKind::Spot {
                direction: glam::Vec3::NEG_Y,
                cos_inner: 0.9,
                cos_outer: 0.8,
                attenuation: None,
            },
            true,
        );
        let lights = [&sun, &plain, &point, &sun, &wide_spot, &narrow_spot];
        let (slots, total) = assign_layers(lights.into_iter());
        let first: Vec<Option<(u32, LayerLayout)>> = slots
            .iter()
            .map(|s| s.map(|s| (s.first_layer, s.layout)))
            .collect();
        let cascades = LayerLayout::Cascades(CASCADES);
        assert_eq!(
            first,
            [
                Some((0, cascades)),
                None,
                Some((4, LayerLayout::Cube)),
                Some((10, cascades)),
                Some((14, LayerLayout::Cube)),
                Some((20, LayerLayout::Single)),
            ]
        );
        assert_eq!(total, 21);
    }

    #[test]
    fn every_point_of_the_scene_lies_inside_the_view_that_sees_it() {
        let bounds = (DVec3::new(-1.0, 0.0, -1.0), DVec3::new(1.0, 2.0, 1.0));
        let camera = crate::ecs::components::Camera {
            eye: DVec3::new(0.3, 1.0, 5.0),
            target: DVec3::new(0.0, 1.0, 0.0),
            up: glam::Vec3::Y,
            fov_y_degrees: 60.0,
            near: 0.1,
            far: 100.0,
        };
        let eye = camera.eye;
        let view = CameraView {
            camera: &camera,
            aspect: 1.0,
        };
        let inside = |m: &Mat4, p: DVec3| {
            let clip = m.as_dmat4() * (p - eye).extend(1.0);
            let ndc = clip.truncate() / clip.w;
            // A corner on a cube face's edge (as far along two axes) is in both, to the f32
            // rounding of the matrices.
            let edge = 1.0 + 1e-6;
            clip.w > 0.0
                && ndc.x.abs() <= edge
                && ndc.y.abs() <= edge
                && (0.0..=1.0).contains(&ndc.z)
        };
        let corners = box_corners(bounds.0, bounds.1);
        let sun = light(
            LightKind::Directional {
                direction: glam::Vec3::new(0.3, -1.0, 0.2).normalize(),
            },
            true,
        );
        // The whole box is in the camera's view: each corner lies in some cascade.
        let cascades = light_views(&sun, DVec3::ZERO, view, bounds, (&[], 1024));
        assert_eq!(cascades.len(), CASCADES as usize);
        for c in corners {
            assert!(
                cascades.iter().any(|(m, _)| inside(m, c)),
                "{c} is in no cascade"
            );
        }
        // A point light in the box: each corner is in the face of its largest axis from it.
        let lamp = light(LightKind::Point { attenuation: None }, true);
        let at = DVec3::new(0.0, 1.5, 0.0);
        let faces = light_views(&lamp, at, view, bounds, (&[], 1024));
        for c in corners {
            let d = c - at;
            let a = d.abs();
            let face = if a.x >= a.y && a.x >= a.z {
                usize::from(d.x <= 0.0)
            } else if a.y >= a.z {
                2 + usize::from(d.y <= 0.0)
            } else {
                4 + usize::from(d.z <= 0.0)
            };
            assert!(inside(&faces[face].0, c), "{c} is not in face {face}");
        }
    }

    #[test]
    fn a_spot_wider_than_the_scene_narrows_its_view_to_the_scene() {
        let axis = DVec3::new(0.0, -1.0, 0.0);
        let cos_outer = 55f32.to_radians().cos();
        // A box 1 across, 10 below the light: 4° off the axis at most.
        let corners = box_corners(DVec3::new(-0.5, -11.0, -0.5), DVec3::new(0.5, -10.0, 0.5));
        let fov = spot_field_of_view(DVec3::ZERO, axis, cos_outer, &corners);
        let widest = (0.5f64 * 2f64.sqrt() / 10.0).atan();
        assert!(
            (fov - 2.0 * widest * 1.05).abs() < 1e-12,
            "{fov} against {widest}"
        );
        // The light within the scene's bounds: the cone.
        let around = box_corners(DVec3::splat(-5.0), DVec3::splat(5.0));
        let fov = spot_field_of_view(DVec3::ZERO, axis, cos_outer, &around);
        assert!(
            (fov - 2.0 * 55f64.to_radians() * 1.05).abs() < 1e-6,
            "{fov}"
        );
    }

    #[test]
    fn a_cube_face_holds_the_filter_around_a_point_at_its_border() {
        // Points 45° off a face's axis (on the border with the next face, so either may be
        // chosen), seen by the face: two texels inside its edge, where the filter's taps (a
        // texel out at most) read what the face drew.
        let lamp = light(LightKind::Point { attenuation: None }, true);
        let camera = crate::ecs::components::Camera {
            eye: DVec3::new(0.0, 0.0, 5.0),
            target: DVec3::ZERO,
            up: glam::Vec3::Y,
            fov_y_degrees: 60.0,
            near: 0.1,
            far: 100.0,
        };
        let view = CameraView {
            camera: &camera,
            aspect: 1.0,
        };
        let bounds = (DVec3::splat(-3.0), DVec3::splat(3.0));
        let faces = light_views(&lamp, DVec3::ZERO, view, bounds, (&[], 1024));
        let texel = 1.0 / 1024.0;
        // The -y face (3) and the +x face (0) meet where x = -y.
        for (face, p) in [
            (3, DVec3::new(2.0, -2.0, 0.7)),
            (0, DVec3::new(2.0, -2.0, -0.3)),
        ] {
            let ndc = faces[face].0.as_dmat4().project_point3(p - camera.eye);
            let uv = DVec3::new(ndc.x * 0.5 + 0.5, 0.5 - ndc.y * 0.5, ndc.z);
            let inside = |c: f64| (1.5 * texel..=1.0 - 1.5 * texel).contains(&c);
            assert!(inside(uv.x) && inside(uv.y), "{p} at {uv} in face {face}");
        }
    }
}

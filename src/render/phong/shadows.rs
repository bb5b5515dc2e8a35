//! Shadow maps, made only in a scene where some light casts shadows: one depth layer per
//! directional light or spot of at most 60°, six per point light or wider spot (a cube, one
//! face per axis direction). Each
//! frame the layers' light matrices are worked out relative to the eye, in f64 as every position
//! is, and the parts' depth is drawn (by `shadow_pass`) into each layer whose light, bounds or
//! casters changed ([`LayerSource`]) before the main pass reads them.

use glam::{DMat4, DVec3, Mat4};
use wgpu::util::DeviceExt;

use crate::core::lighting::MAX_LIGHTS;
use crate::ecs::components::{Light, LightKind};
use crate::render::gpu_types::ShadowSlot;

/// Layers enough for every light to be a point light.
pub const MAX_SHADOW_LAYERS: usize = MAX_LIGHTS * 6;
/// Texels a side of each layer.
pub const SHADOW_MAP_SIZE: u32 = 1024;
pub const SHADOW_DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;

/// A spot light wider than this many degrees (its outer half angle) is given a cube, as a
/// point light is: one perspective map that wide would spread its texels thin, and past 90°
/// could not hold the cone at all.
const WIDEST_SINGLE_MAP_SPOT_DEGREES: f32 = 60.0;

/// Whether a shadow-casting light needs a cube of layers.
fn uses_cube(light: &Light) -> bool {
    match light.kind {
        LightKind::Point { .. } => true,
        LightKind::Spot { cos_outer, .. } => {
            cos_outer < WIDEST_SINGLE_MAP_SPOT_DEGREES.to_radians().cos()
        }
        LightKind::Directional { .. } => false,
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
                    cube: uses_cube(light),
                };
                next += if slot.cube { 6 } else { 1 };
                slot
            })
        })
        .collect();
    (slots, next)
}

/// The light's views of the scene, each a projection of positions relative to the eye: one for a
/// directional light or a spot of at most 60°, six for a point light or a wider spot. `at` is the
/// light's position, `bounds` those of every part, both in world space.
pub fn light_views(light: &Light, at: DVec3, eye: DVec3, bounds: (DVec3, DVec3)) -> Vec<Mat4> {
    let (lo, hi) = bounds;
    let centre = (lo + hi) * 0.5 - eye;
    let radius = ((hi - lo).length() * 0.5).max(1e-9);
    let from = at - eye;
    // The farthest the scene reaches from a light at `from`.
    let reach = |from: DVec3| (from - centre).length() + radius;
    let view = |from: DVec3, towards: DVec3| {
        let up = if towards.normalize().y.abs() < 0.99 {
            DVec3::Y
        } else {
            DVec3::Z
        };
        glam::dcamera::rh::view::look_at_mat4(from, from + towards, up)
    };
    let cube = |from: DVec3| {
        let far = reach(from);
        let projection =
            glam::dcamera::rh::proj::directx::perspective(90f64.to_radians(), 1.0, far * 1e-4, far);
        [
            DVec3::X,
            DVec3::NEG_X,
            DVec3::Y,
            DVec3::NEG_Y,
            DVec3::Z,
            DVec3::NEG_Z,
        ]
        .iter()
        .map(|&axis| projection * view(from, axis))
        .collect()
    };
    let views: Vec<DMat4> = match light.kind {
        LightKind::Directional { direction } => {
            let d = direction.as_dvec3();
            let from = centre - d * 2.0 * radius;
            let projection = glam::dcamera::rh::proj::directx::orthographic(
                -radius,
                radius,
                -radius,
                radius,
                0.5 * radius,
                3.5 * radius,
            );
            vec![projection * view(from, d)]
        }
        LightKind::Spot {
            direction,
            cos_outer,
            ..
        } if !uses_cube(light) => {
            let far = reach(from);
            // A little wider than the cone, so PCF at its edge reads inside the map.
            let fov = 2.0 * f64::from(cos_outer).acos() * 1.05;
            let projection =
                glam::dcamera::rh::proj::directx::perspective(fov, 1.0, far * 1e-4, far);
            vec![projection * view(from, direction.as_dvec3())]
        }
        // Point lights, and spot lights too wide for one map.
        _ => cube(from),
    };
    views.iter().map(DMat4::as_mat4).collect()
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
}

impl ShadowMaps {
    pub fn new(
        device: &wgpu::Device,
        backend: wgpu::Backend,
        layers: u32,
        main_layout: &wgpu::BindGroupLayout,
        pass_layout: &wgpu::BindGroupLayout,
    ) -> Self {
        let maps = device.create_texture(&wgpu::TextureDescriptor {
            label: Some("shadow maps"),
            size: wgpu::Extent3d {
                width: SHADOW_MAP_SIZE,
                height: SHADOW_MAP_SIZE,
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
    fn lights_take_one_layer_or_a_cube_of_six_and_none_without_shadows() {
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
        let (slots, total) = assign_layers([&sun, &plain, &point, &sun, &wide_spot].into_iter());
        let first: Vec<Option<(u32, bool)>> = slots
            .iter()
            .map(|s| s.map(|s| (s.first_layer, s.cube)))
            .collect();
        assert_eq!(
            first,
            [
                Some((0, false)),
                None,
                Some((1, true)),
                Some((7, false)),
                Some((8, true))
            ]
        );
        assert_eq!(total, 14);
    }

    #[test]
    fn every_point_of_the_scene_lies_inside_the_view_that_sees_it() {
        let bounds = (DVec3::new(-1.0, 0.0, -1.0), DVec3::new(1.0, 2.0, 1.0));
        let eye = DVec3::new(0.3, 1.0, 5.0);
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
        let corners = crate::core::mesh::box_corners(bounds.0, bounds.1);
        let sun = light(
            LightKind::Directional {
                direction: glam::Vec3::new(0.3, -1.0, 0.2).normalize(),
            },
            true,
        );
        let [view] = light_views(&sun, DVec3::ZERO, eye, bounds)[..] else {
            panic!("one view");
        };
        assert!(corners.iter().all(|&c| inside(&view, c)));
        // A point light in the box: each corner is in the face of its largest axis from it.
        let lamp = light(LightKind::Point { attenuation: None }, true);
        let at = DVec3::new(0.0, 1.5, 0.0);
        let faces = light_views(&lamp, at, eye, bounds);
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
            assert!(inside(&faces[face], c), "{c} is not in face {face}");
        }
    }
}

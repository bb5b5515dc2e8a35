//! The GPU-side layout of the shader's uniforms, in one visible place: each `repr(C)` struct
//! mirrors a struct of `shaders/phong.wgsl` (a test holds them to naga's reading of it) and is
//! made from components by its `new`.
//!
//! Positions reach the GPU relative to the eye: lights are moved there in f64 every frame (there
//! are at most 16), objects carry their translation as a pair of f32s that the shader takes the
//! eye's pair from, so an object's slot does not change when the camera moves.

use glam::{DVec3, Vec3};

use super::phong::ShadowSlot;
use crate::core::transform::DrawMatrices;
use crate::ecs::components::{Camera, Light, LightKind, Surface};
use crate::scene::MAX_LIGHTS;

#[repr(C)]
#[derive(Clone, Copy, Debug, bytemuck::Pod, bytemuck::Zeroable)]
pub struct LightRaw {
    position: [f32; 4],
    ambient: [f32; 4],
    diffuse: [f32; 4],
    specular: [f32; 4],
    attenuation: [f32; 4],
    spot_direction: [f32; 4],
    cone: [f32; 4],
    shadow: [f32; 4],
}

#[repr(C)]
#[derive(Clone, Copy, Debug, bytemuck::Pod, bytemuck::Zeroable)]
pub struct GlobalsRaw {
    view_proj: [[f32; 4]; 4],
    eye_high: [f32; 4],
    eye_low: [f32; 4],
    lights: [LightRaw; MAX_LIGHTS],
}

/// One entity as the vertex stage reads it, an instance-rate vertex attribute each field: where
/// it is and which material it has. Read as instance attributes rather than from a storage
/// buffer by index, because a software rasterizer fetches an instance's attributes once and
/// gathers an indexed buffer's fields vertex by vertex (on lavapipe the gather was half the
/// cost of drawing the bunny).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct InstanceRaw {
    /// The model's 3x3 part (rotation and scale), as columns.
    linear: [[f32; 3]; 3],
    translation_high: [f32; 3],
    translation_low: [f32; 3],
    /// Inverse-transpose of the model's 3x3, as columns.
    normal_matrix: [[f32; 3]; 3],
    /// The material's index times two, plus 1 where the model matrix mirrors.
    surface: u32,
}

/// A material, which any number of entities share by index.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct MaterialRaw {
    ambient: [f32; 4],
    diffuse: [f32; 4],
    specular: [f32; 4],
    emission: [f32; 4],
}

fn rgb(v: Vec3) -> [f32; 4] {
    v.extend(0.0).to_array()
}

/// An f64 position as two f32s whose sum it is, to one part in 2^48: the shader subtracts the
/// eye's pair from an object's pair by parts, so what it keeps of a position a billion units
/// out is its offset from the eye, exact to the f32 rounding of that offset.
fn split(v: DVec3) -> (Vec3, Vec3) {
    let high = v.as_vec3();
    (high, (v - high.as_dvec3()).as_vec3())
}

impl GlobalsRaw {
    pub fn new<'a>(
        camera: &Camera,
        aspect: f32,
        lights: impl Iterator<Item = (&'a Light, DVec3, Option<ShadowSlot>)>,
    ) -> Self {
        let (eye_high, eye_low) = split(camera.eye);
        let (eye_high, eye_low) = (rgb(eye_high), rgb(eye_low));
        let mut raw = Self {
            view_proj: (camera.projection(aspect) * camera.view_rotation()).to_cols_array_2d(),
            eye_high,
            eye_low,
            lights: [LightRaw::zeroed(); MAX_LIGHTS],
        };
        for (slot, (light, position, shadows)) in raw.lights.iter_mut().zip(lights) {
            *slot = LightRaw::new(light, position - camera.eye, shadows);
        }
        raw
    }
}

impl LightRaw {
    fn zeroed() -> Self {
        bytemuck::Zeroable::zeroed()
    }

    /// `from_eye` is the light's position relative to the eye, in f64 until here;
    /// `shadows` where its shadow maps are, where it casts shadows.
    fn new(light: &Light, from_eye: DVec3, shadows: Option<ShadowSlot>) -> Self {
        let falloff =
            |attenuation: Option<Vec3>| attenuation.map_or([0.0; 4], |a| a.extend(1.0).to_array());
        let at = from_eye.as_vec3().extend(1.0);
        let (position, attenuation, spot_direction, cone) = match light.kind {
            LightKind::Point { attenuation } => (at, falloff(attenuation), [0.0; 4], [0.0; 4]),
            LightKind::Directional { direction } => {
                (direction.extend(0.0), [0.0; 4], [0.0; 4], [0.0; 4])
            }
            LightKind::Spot {
                direction,
                cos_inner,
                cos_outer,
                attenuation,
            } => (
                at,
                falloff(attenuation),
                direction.extend(1.0).to_array(),
                [cos_inner, cos_outer, 0.0, 0.0],
            ),
        };
        Self {
            position: position.to_array(),
            ambient: rgb(light.ambient),
            diffuse: rgb(light.diffuse),
            specular: rgb(light.specular),
            attenuation,
            spot_direction,
            cone,
            shadow: [
                shadows.map_or(-1.0, |s| s.first_layer as f32),
                f32::from(u8::from(shadows.is_some_and(|s| s.cube))),
                0.0,
                0.0,
            ],
        }
    }
}

impl InstanceRaw {
    /// `material` is the index of the entity's material in the material buffer.
    pub fn new(matrices: &DrawMatrices, material: u32) -> Self {
        let (high, low) = split(matrices.translation);
        Self {
            linear: matrices.linear.to_cols_array_2d(),
            translation_high: high.to_array(),
            translation_low: low.to_array(),
            normal_matrix: matrices.normal.to_cols_array_2d(),
            surface: material * 2 + u32::from(matrices.mirrored),
        }
    }

    pub fn material(&self) -> u32 {
        self.surface / 2
    }

    /// The instance buffer's attributes, from shader location `first` on: the linear part's
    /// columns, the translation's high and low parts, the normal matrix's columns, the surface.
    pub fn attributes(first: u32) -> [wgpu::VertexAttribute; 9] {
        use std::mem::offset_of;
        let vec3 = wgpu::VertexFormat::Float32x3;
        let column = |field: usize, i: usize| (field + i * 12) as u64;
        let at = [
            (vec3, column(offset_of!(Self, linear), 0)),
            (vec3, column(offset_of!(Self, linear), 1)),
            (vec3, column(offset_of!(Self, linear), 2)),
            (vec3, offset_of!(Self, translation_high) as u64),
            (vec3, offset_of!(Self, translation_low) as u64),
            (vec3, column(offset_of!(Self, normal_matrix), 0)),
            (vec3, column(offset_of!(Self, normal_matrix), 1)),
            (vec3, column(offset_of!(Self, normal_matrix), 2)),
            (wgpu::VertexFormat::Uint32, offset_of!(Self, surface) as u64),
        ];
        std::array::from_fn(|i| wgpu::VertexAttribute {
            format: at[i].0,
            offset: at[i].1,
            shader_location: first + i as u32,
        })
    }
}

impl MaterialRaw {
    pub fn new(surface: &Surface) -> Self {
        let m = &surface.material;
        Self {
            ambient: rgb(m.ambient),
            diffuse: rgb(m.diffuse),
            specular: m.specular.extend(m.shininess).to_array(),
            emission: rgb(m.emission),
        }
    }

    /// The material's bits, by which equal materials are found (every field is finite, as
    /// the scene's validation demands, so equal bits are equal values).
    pub fn bits(&self) -> [u32; 16] {
        bytemuck::cast(*self)
    }
}

#[cfg(test)]
mod tests {
    use std::mem::{offset_of, size_of};

    use super::*;

    /// A struct's size and its fields' names and offsets, as Rust lays them out.
    macro_rules! layout {
        ($name:ident: $($field:ident),+) => {
            (
                stringify!($name),
                size_of::<$name>() as u32,
                vec![$((stringify!($field), offset_of!($name, $field) as u32)),+],
            )
        };
    }

    /// The instance record is the shader's `Entity`: each attribute at its field, in order of
    /// location, packed to 100 bytes.
    #[test]
    fn instance_attributes_lie_on_the_record_fields() {
        assert_eq!(size_of::<InstanceRaw>(), 100);
        let attributes = InstanceRaw::attributes(3);
        let offsets: Vec<u64> = attributes.iter().map(|a| a.offset).collect();
        assert_eq!(offsets, [0, 12, 24, 36, 48, 60, 72, 84, 96]);
        let locations: Vec<u32> = attributes.iter().map(|a| a.shader_location).collect();
        assert_eq!(locations, (3..12).collect::<Vec<_>>());
        let module = naga::front::wgsl::parse_str(&crate::render::phong::shader_source())
            .expect("the shader parses");
        let (_, entity) = module
            .types
            .iter()
            .find(|(_, ty)| ty.name.as_deref() == Some("Entity"))
            .expect("the shader's Entity");
        let naga::TypeInner::Struct { members, .. } = &entity.inner else {
            panic!("Entity is a struct");
        };
        let bound: Vec<Option<naga::Binding>> = members.iter().map(|m| m.binding.clone()).collect();
        for (binding, attribute) in bound.iter().zip(&attributes) {
            assert!(
                matches!(binding, Some(naga::Binding::Location { location, .. }) if *location == attribute.shader_location),
                "{binding:?} against {attribute:?}"
            );
        }
        assert_eq!(bound.len(), attributes.len());
    }

    /// Every uniform struct matches the shader's own: naga reads `shaders/phong.wgsl` as the
    /// device gets it, with and without `shadows.wgsl`, and lays its structs out by the WGSL
    /// rules.
    #[test]
    fn layouts_match_the_shader_as_naga_reads_it() {
        for source in [
            crate::render::phong::shader_source(),
            crate::render::phong::shadowed_shader_source(),
        ] {
            check_layouts(&source);
        }
    }

    fn check_layouts(source: &str) {
        let module = naga::front::wgsl::parse_str(source).expect("the shader parses");
        // Bindings, stages and types, as the device would check them.
        naga::valid::Validator::new(
            naga::valid::ValidationFlags::all(),
            naga::valid::Capabilities::default(),
        )
        .validate(&module)
        .expect("the shader validates");
        let mut layouter = naga::proc::Layouter::default();
        layouter.update(module.to_ctx()).unwrap();
        let rust = [
            layout!(
                LightRaw: position,
                ambient,
                diffuse,
                specular,
                attenuation,
                spot_direction,
                cone,
                shadow
            ),
            layout!(GlobalsRaw: view_proj, eye_high, eye_low, lights),
            layout!(MaterialRaw: ambient, diffuse, specular, emission),
        ];
        for (rust_name, size, fields) in rust {
            let shader_name = rust_name.trim_end_matches("Raw");
            let (handle, ty) = module
                .types
                .iter()
                .find(|(_, ty)| ty.name.as_deref() == Some(shader_name))
                .unwrap_or_else(|| panic!("no struct {shader_name} in the shader"));
            let naga::TypeInner::Struct { members, .. } = &ty.inner else {
                panic!("{shader_name} is not a struct");
            };
            let shader_fields: Vec<(&str, u32)> = members
                .iter()
                .map(|m| (m.name.as_deref().unwrap_or(""), m.offset))
                .collect();
            assert_eq!(shader_fields, fields, "{shader_name}: fields and offsets");
            assert_eq!(layouter[handle].size, size, "{shader_name}: size");
        }
    }
}

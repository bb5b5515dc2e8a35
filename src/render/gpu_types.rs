//! The GPU-side layout of the shader's uniforms, in one visible place: each `repr(C)` struct
//! mirrors a struct of `shaders/phong.wgsl` (a test holds them to naga's reading of it) and is
//! made from components by its `new`.
//!
//! Positions reach the GPU relative to the eye: lights are moved there in f64 every frame (there
//! are at most 16), objects carry their translation as a pair of f32s that the shader takes the
//! eye's pair from, so an object's slot does not change when the camera moves.

use glam::{DVec3, Mat3, Mat4, Vec3};

use super::phong::ShadowSlot;
use crate::core::transform::DrawMatrices;
use crate::ecs::components::{Camera, Light, LightKind, Surface};
use crate::scene::{MAX_LIGHTS, Shading};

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
    options: [u32; 4],
    lights: [LightRaw; MAX_LIGHTS],
}

#[repr(C)]
#[derive(Clone, Copy, Debug, bytemuck::Pod, bytemuck::Zeroable)]
pub struct ObjectRaw {
    linear: [[f32; 4]; 3],
    translation_high: [f32; 3],
    material: u32,
    translation_low: [f32; 3],
    mirrored: u32,
    normal_matrix: [[f32; 4]; 3],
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

fn columns(m: Mat3) -> [[f32; 4]; 3] {
    let padded = Mat4::from_mat3(m).to_cols_array_2d();
    [padded[0], padded[1], padded[2]]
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
        shading: Shading,
        lights: impl Iterator<Item = (&'a Light, DVec3, Option<ShadowSlot>)>,
    ) -> Self {
        let (eye_high, eye_low) = split(camera.eye);
        let (eye_high, eye_low) = (rgb(eye_high), rgb(eye_low));
        let blinn_phong = u32::from(shading == Shading::BlinnPhong);
        let mut raw = Self {
            view_proj: (camera.projection(aspect) * camera.view_rotation()).to_cols_array_2d(),
            eye_high,
            eye_low,
            options: [0, blinn_phong, 0, 0],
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

impl ObjectRaw {
    /// `material` is the index of the entity's material in the material buffer.
    pub fn new(matrices: &DrawMatrices, material: u32) -> Self {
        let (high, low) = split(matrices.translation);
        Self {
            linear: columns(matrices.linear),
            translation_high: high.to_array(),
            material,
            translation_low: low.to_array(),
            mirrored: u32::from(matrices.mirrored),
            normal_matrix: columns(matrices.normal),
        }
    }

    pub fn material(&self) -> u32 {
        self.material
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
            layout!(GlobalsRaw: view_proj, eye_high, eye_low, options, lights),
            layout!(
                ObjectRaw: linear,
                translation_high,
                material,
                translation_low,
                mirrored,
                normal_matrix
            ),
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

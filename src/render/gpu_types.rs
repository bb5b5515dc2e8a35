//! The GPU-side layout of the shader's uniforms, in one visible place: each `#[repr(C)]` struct
//! mirrors a struct of `shaders/phong.wgsl` and is made from components by a `from_*` function.

use glam::{Mat4, Vec3};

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
}

#[repr(C)]
#[derive(Clone, Copy, Debug, bytemuck::Pod, bytemuck::Zeroable)]
pub struct GlobalsRaw {
    view_proj: [[f32; 4]; 4],
    eye: [f32; 4],
    light_count: [u32; 4],
    lights: [LightRaw; MAX_LIGHTS],
}

#[repr(C)]
#[derive(Clone, Copy, Debug, bytemuck::Pod, bytemuck::Zeroable)]
pub struct ObjectRaw {
    model: [[f32; 4]; 4],
    normal_matrix: [[f32; 4]; 3],
    ambient: [f32; 4],
    diffuse: [f32; 4],
    specular: [f32; 4],
    emission: [f32; 4],
    flags: [u32; 4],
}

fn rgb(v: Vec3) -> [f32; 4] {
    v.extend(0.0).to_array()
}

impl GlobalsRaw {
    pub fn new<'a>(
        camera: &Camera,
        aspect: f32,
        lights: impl Iterator<Item = (&'a Light, Vec3)>,
    ) -> Self {
        let mut raw = Self {
            view_proj: (camera.projection(aspect) * camera.view()).to_cols_array_2d(),
            eye: camera.eye.extend(1.0).to_array(),
            light_count: [0; 4],
            lights: [LightRaw::zeroed(); MAX_LIGHTS],
        };
        for (slot, (light, position)) in raw.lights.iter_mut().zip(lights) {
            *slot = LightRaw::new(light, position);
            raw.light_count[0] += 1;
        }
        raw
    }
}

impl LightRaw {
    fn zeroed() -> Self {
        bytemuck::Zeroable::zeroed()
    }

    fn new(light: &Light, position: Vec3) -> Self {
        let (position, attenuation) = match light.kind {
            LightKind::Point { attenuation } => (
                position.extend(1.0),
                attenuation.map_or([0.0; 4], |a| a.extend(1.0).to_array()),
            ),
            LightKind::Directional { direction } => (direction.extend(0.0), [0.0; 4]),
        };
        Self {
            position: position.to_array(),
            ambient: rgb(light.ambient),
            diffuse: rgb(light.diffuse),
            specular: rgb(light.specular),
            attenuation,
        }
    }
}

impl ObjectRaw {
    pub fn new(matrices: &DrawMatrices, surface: &Surface) -> Self {
        let m = &surface.material;
        let normal = Mat4::from_mat3(matrices.normal).to_cols_array_2d();
        Self {
            model: matrices.model.to_cols_array_2d(),
            normal_matrix: [normal[0], normal[1], normal[2]],
            ambient: rgb(m.ambient),
            diffuse: rgb(m.diffuse),
            specular: m.specular.extend(m.shininess).to_array(),
            emission: rgb(m.emission),
            flags: [u32::from(matrices.mirrored), 0, 0, 0],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Offsets the WGSL uniform layout rules give the shader's structs.
    #[test]
    fn sizes_match_the_wgsl_layout() {
        assert_eq!(std::mem::size_of::<LightRaw>(), 80);
        assert_eq!(std::mem::size_of::<GlobalsRaw>(), 96 + 80 * MAX_LIGHTS);
        assert_eq!(std::mem::size_of::<ObjectRaw>(), 64 + 48 + 4 * 16 + 16);
    }
}

//! The GPU-side layout of the shader's uniforms, instance records and materials, in one visible
//! place: each `repr(C)` struct mirrors a struct of `shaders/phong.wgsl` (`phong/layouts.rs`
//! holds them to naga's reading of it) and is
//! made from components by its `new`.
//!
//! Positions reach the GPU relative to the eye: lights are moved there in f64 every frame (there
//! are at most 16), objects carry their translation as a pair of f32s that the shader takes the
//! eye's pair from, so an object's slot does not change when the camera moves.

use glam::{DVec3, Vec3};

use crate::core::lighting::MAX_LIGHTS;
use crate::core::transform::DrawMatrices;
use crate::ecs::components::{Camera, Light, LightKind, Surface};

/// Where a light's shadows are kept: its layers from `first_layer` on.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ShadowSlot {
    pub first_layer: u32,
    pub layout: LayerLayout,
}

/// How a light's shadow layers cover what it lights.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LayerLayout {
    /// One view: a spot light's cone.
    Single,
    /// Six views, one per axis direction: a point light, or a spot too wide for one.
    Cube,
    /// This many views of a directional light, each fitted to a slice of the camera's view,
    /// nearest first.
    Cascades(u32),
}

impl LayerLayout {
    pub fn layers(self) -> u32 {
        match self {
            LayerLayout::Single => 1,
            LayerLayout::Cube => 6,
            LayerLayout::Cascades(count) => count,
        }
    }

    /// The shader's code for it (`shadow.y`: 0 one view, 1 a cube, 2 cascades) and the count of
    /// cascades (`shadow.z`).
    fn code(self) -> (f32, f32) {
        match self {
            LayerLayout::Single => (0.0, 0.0),
            LayerLayout::Cube => (1.0, 0.0),
            LayerLayout::Cascades(count) => (2.0, count as f32),
        }
    }
}

#[repr(C)]
#[derive(Clone, Copy, Debug, bytemuck::Pod, bytemuck::Zeroable)]
pub struct LightRaw {
    pub(crate) position: [f32; 4],
    pub(crate) ambient: [f32; 4],
    pub(crate) diffuse: [f32; 4],
    pub(crate) specular: [f32; 4],
    pub(crate) attenuation: [f32; 4],
    pub(crate) spot_direction: [f32; 4],
    pub(crate) cone: [f32; 4],
    pub(crate) shadow: [f32; 4],
}

#[repr(C)]
#[derive(Clone, Copy, Debug, bytemuck::Pod, bytemuck::Zeroable)]
pub struct GlobalsRaw {
    pub(crate) view_proj: [[f32; 4]; 4],
    pub(crate) eye_high: [f32; 4],
    pub(crate) eye_low: [f32; 4],
    /// xy: how far one pixel reaches across and up, in clip space (2 / size), which a point's
    /// square is measured in.
    pub(crate) pixel: [f32; 4],
    pub(crate) lights: [LightRaw; MAX_LIGHTS],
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
    pub(crate) linear: [[f32; 3]; 3],
    pub(crate) translation_high: [f32; 3],
    pub(crate) translation_low: [f32; 3],
    /// The material's index times two, plus 1 where the model matrix mirrors. The normal
    /// matrix is not sent: the vertex stage makes it from `linear`'s cofactors.
    pub(crate) surface: u32,
}

/// A material, which any number of entities share by index.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct MaterialRaw {
    pub(crate) ambient: [f32; 4],
    pub(crate) diffuse: [f32; 4],
    pub(crate) specular: [f32; 4],
    pub(crate) emission: [f32; 4],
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
    /// The globals of a frame of `size` pixels.
    pub fn new<'a>(
        camera: &Camera,
        size: (u32, u32),
        lights: impl Iterator<Item = (&'a Light, DVec3, Option<ShadowSlot>)>,
    ) -> Self {
        let (eye_high, eye_low) = split(camera.eye);
        let (eye_high, eye_low) = (rgb(eye_high), rgb(eye_low));
        let (width, height) = (size.0.max(1) as f32, size.1.max(1) as f32);
        let mut raw = Self {
            view_proj: (camera.projection(width / height) * camera.view_rotation())
                .to_cols_array_2d(),
            eye_high,
            eye_low,
            pixel: [2.0 / width, 2.0 / height, 0.0, 0.0],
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
            shadow: shadows.map_or([-1.0, 0.0, 0.0, 0.0], |s| {
                let (layout, cascades) = s.layout.code();
                [s.first_layer as f32, layout, cascades, 0.0]
            }),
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
            surface: material * 2 + u32::from(matrices.mirrored),
        }
    }

    pub fn material(&self) -> u32 {
        self.surface / 2
    }

    /// The instance buffer's attributes, from shader location `first` on: the linear part's
    /// columns, the translation's high and low parts, the surface.
    pub fn attributes(first: u32) -> [wgpu::VertexAttribute; 6] {
        use std::mem::offset_of;
        let vec3 = wgpu::VertexFormat::Float32x3;
        let column = |field: usize, i: usize| (field + i * 12) as u64;
        let at = [
            (vec3, column(offset_of!(Self, linear), 0)),
            (vec3, column(offset_of!(Self, linear), 1)),
            (vec3, column(offset_of!(Self, linear), 2)),
            (vec3, offset_of!(Self, translation_high) as u64),
            (vec3, offset_of!(Self, translation_low) as u64),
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
            diffuse: m.diffuse.extend(m.opacity).to_array(),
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

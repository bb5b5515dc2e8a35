//! The ground truth: a CPU rasterizer in f64 of exactly the model the GPU path draws (same camera
//! and perspective, triangles and normals, Phong terms, lights, attenuation, emission, two-sided
//! rule and trilinear (mipmapped) texture sampling) with N×N supersampling per pixel. Depth is
//! compared in f64 with a standard projection: the GPU's reversed-Z buffer sorts the same.
//! Blended surfaces are composited over the nearest opaque one at each sample, sorted by depth
//! there, which the GPU's order by part matches wherever parts do not interleave; a surface's
//! alpha map cuts it out where it is below one half, and neither casts shadows.
//!
//! It reads the same World the renderer reads (components and resources) and shares no code with
//! the wgpu path or the shader, so agreeing with it is an independent check of both. Tiles of the
//! image are rendered in parallel with rayon.
//!
//! Here: what is read from the World, the tiles, and the shading of each sample; `raster` clips
//! triangles and finds the surface each sample sees, `textures` samples the maps, `rays` traces
//! shadow rays.

mod raster;
mod rays;
mod textures;

use std::sync::Arc;

use bevy_ecs::prelude::*;
use glam::{DMat4, DVec2, DVec3, DVec4};
use rayon::prelude::*;

use crate::core::color::ColorMode;
use crate::core::lighting::Shading;
use crate::core::material::{MapRole, Maps};
use crate::core::mesh::MeshData;
use crate::core::transform::Transform;
use crate::ecs::components::*;
use raster::{
    Corner, Hit, SampleHits, ScreenTriangle, clip, perspective_weights, screen_weights, to_screen,
};
use rays::Occluders;
use textures::ImageChains;

/// Size and supersampling of a reference render.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ReferenceSettings {
    pub width: u32,
    pub height: u32,
    /// N: each pixel averages N×N samples on a regular grid (N = 1 samples the pixel centre).
    pub samples_per_axis: u32,
}

/// Final pixel values in 0..=1 (clamped per sample like an 8-bit target, and in the scene's
/// colour mode), plus which pixels lie on a silhouette.
#[derive(Clone, Debug)]
pub struct ReferenceImage {
    pub width: u32,
    pub height: u32,
    pub pixels: Vec<[f64; 3]>,
    /// Pixels whose samples see more than one surface (an entity or the background), grown by
    /// one pixel: where rasterizers may legitimately disagree on coverage.
    pub edges: Vec<bool>,
}

impl ReferenceImage {
    pub fn pixel(&self, x: u32, y: u32) -> [f64; 3] {
        self.pixels[(y * self.width + x) as usize]
    }
}

const TILE: u32 = 32;

/// Renders what the World holds now (run the frame schedule first, so matrices are current).
pub fn render_reference(world: &mut World, settings: ReferenceSettings) -> ReferenceImage {
    let scene = SceneSnapshot::gather(world, settings);
    let (w, h) = (settings.width, settings.height);
    let tiles: Vec<(u32, u32)> = (0..h.div_ceil(TILE))
        .flat_map(|ty| (0..w.div_ceil(TILE)).map(move |tx| (tx * TILE, ty * TILE)))
        .collect();
    let rendered: Vec<Tile> = tiles
        .par_iter()
        .map(|&(x0, y0)| scene.render_tile(x0, y0))
        .collect();
    let mut pixels = vec![[0.0; 3]; (w * h) as usize];
    let mut mixed = vec![false; (w * h) as usize];
    for tile in rendered {
        for (i, (colour, is_mixed)) in tile.pixels.into_iter().enumerate() {
            let (x, y) = (
                tile.x0 + i as u32 % tile.width,
                tile.y0 + i as u32 / tile.width,
            );
            pixels[(y * w + x) as usize] = colour;
            mixed[(y * w + x) as usize] = is_mixed;
        }
    }
    let edges = grow(&mixed, w, h);
    ReferenceImage {
        width: w,
        height: h,
        pixels,
        edges,
    }
}

/// Marks each pixel with a marked neighbour (8-connected) too.
fn grow(marked: &[bool], w: u32, h: u32) -> Vec<bool> {
    let at = |x: i64, y: i64| {
        x >= 0
            && y >= 0
            && x < i64::from(w)
            && y < i64::from(h)
            && marked[(y * i64::from(w) + x) as usize]
    };
    (0..h as i64)
        .flat_map(|y| (0..w as i64).map(move |x| (x, y)))
        .map(|(x, y)| (-1..=1).any(|dy| (-1..=1).any(|dx| at(x + dx, y + dy))))
        .collect()
}

struct Light {
    /// Position for point and spot lights, the direction travelled for directional ones.
    vector: DVec3,
    point: bool,
    attenuation: Option<DVec3>,
    /// A spot light's axis and the cosines of its inner and outer half angles.
    spot: Option<(DVec3, f64, f64)>,
    /// Whether parts between it and a surface shadow it.
    shadows: bool,
    ambient: DVec3,
    diffuse: DVec3,
    specular: DVec3,
}

struct Material {
    ambient: DVec3,
    diffuse: DVec3,
    specular: DVec3,
    shininess: f64,
    emission: DVec3,
    opacity: f64,
    maps: Maps<usize>,
    mirrored: bool,
}

/// Everything the reference needs from the World, in f64.
struct SceneSnapshot {
    settings: ReferenceSettings,
    eye: DVec3,
    background: DVec3,
    color: ColorMode,
    shading: Shading,
    lights: Vec<Light>,
    materials: Vec<Material>,
    /// Each image's mip chain, read as colour and as data (a specular map's strengths, an alpha
    /// map's coverage).
    textures: Vec<ImageChains>,
    /// What shadow rays are traced against: only gathered when some light casts shadows.
    occluders: Occluders,
    triangles: Vec<ScreenTriangle>,
}

struct Tile {
    x0: u32,
    y0: u32,
    width: u32,
    pixels: Vec<([f64; 3], bool)>,
}

const BACKGROUND: usize = usize::MAX;

impl SceneSnapshot {
    fn gather(world: &mut World, settings: ReferenceSettings) -> Self {
        let camera = *world
            .query::<&Camera>()
            .iter(world)
            .next()
            .expect("a scene has a camera");
        let look = *world.resource::<SceneLook>();
        let meshes = world.resource::<Meshes>().0.clone();
        let images = world
            .get_resource::<Textures>()
            .map(|t| t.0.clone())
            .unwrap_or_default();
        let lights: Vec<Light> = world
            .query::<(&crate::ecs::components::Light, &Transform)>()
            .iter(world)
            .map(|(light, transform)| Light::new(light, transform.translation))
            .collect();
        let occluders = Occluders::new(if lights.iter().any(|l| l.shadows) {
            occluders(world, &meshes)
        } else {
            Vec::new()
        });
        let view_proj = view_projection(&camera, settings);
        let (materials, triangles) = surfaces(world, &meshes, view_proj, look.color, settings);
        let textures = images
            .iter()
            .enumerate()
            .map(|(i, image)| {
                let data = (materials.iter()).any(|m| {
                    MapRole::ALL
                        .iter()
                        .any(|&role| !role.is_colour() && m.maps.get(role) == Some(&i))
                });
                ImageChains::new(image, look.color, data)
            })
            .collect();
        Self {
            settings,
            eye: camera.eye,
            background: look.background.as_dvec3(),
            color: look.color,
            shading: look.shading,
            lights,
            materials,
            textures,
            occluders,
            triangles,
        }
    }

    fn render_tile(&self, x0: u32, y0: u32) -> Tile {
        let ReferenceSettings {
            width,
            height,
            samples_per_axis: n,
        } = self.settings;
        let (tw, th) = ((width - x0).min(TILE), (height - y0).min(TILE));
        let (lo, hi) = (
            DVec2::new(f64::from(x0), f64::from(y0)),
            DVec2::new(f64::from(x0 + tw), f64::from(y0 + th)),
        );
        let candidates: Vec<usize> = (0..self.triangles.len())
            .filter(|&i| {
                let t = &self.triangles[i];
                t.max.x >= lo.x && t.min.x <= hi.x && t.max.y >= lo.y && t.min.y <= hi.y
            })
            .collect();
        let samples = (n * n) as usize;
        let mut hits = SampleHits::new((tw * th) as usize * samples);
        for &index in &candidates {
            self.rasterize(index, (x0, y0), tw, th, &mut hits, |hit| self.covers(hit));
        }
        let pixels = (hits
            .opaque
            .chunks(samples)
            .zip(hits.blended.chunks(samples)))
        .map(|(opaque, blended)| {
            let mut sum = DVec3::ZERO;
            let mut first = None;
            let mut mixed = false;
            for (opaque, blended) in opaque.iter().zip(blended) {
                let (colour, seen) = self.composite(*opaque, blended);
                mixed |= *first.get_or_insert(seen) != seen;
                sum += colour;
            }
            let mean = sum / samples as f64;
            let out = match self.color {
                ColorMode::Direct => mean,
                ColorMode::Srgb => DVec3::new(
                    srgb_encode(mean.x),
                    srgb_encode(mean.y),
                    srgb_encode(mean.z),
                ),
            };
            (out.to_array(), mixed)
        })
        .collect();
        Tile {
            x0,
            y0,
            width: tw,
            pixels,
        }
    }

    /// What one sample shows: the `opaque` hit (or the background), with the `blended` hits in
    /// front of it blended over it farthest first, each colour clamped as an 8-bit target
    /// stores it; and what it sees, as a number that differs where the surfaces seen differ.
    fn composite(&self, opaque: Option<Hit>, blended: &[Hit]) -> (DVec3, u64) {
        let surface = |hit: Option<&Hit>| {
            hit.map_or(BACKGROUND, |h| self.triangles[h.triangle].surface) as u64
        };
        let mut seen = surface(opaque.as_ref());
        let mut colour = opaque
            .map_or(self.background, |h| self.shade(&h))
            .clamp(DVec3::ZERO, DVec3::ONE);
        let mut in_front: Vec<&Hit> = (blended.iter())
            .filter(|b| opaque.is_none_or(|o| b.depth < o.depth))
            .collect();
        in_front.sort_by(|a, b| b.depth.total_cmp(&a.depth));
        for hit in in_front {
            let alpha = self.materials[self.triangles[hit.triangle].material].opacity;
            let over = self.shade(hit).clamp(DVec3::ZERO, DVec3::ONE);
            colour = over * alpha + colour * (1.0 - alpha);
            seen = seen
                .wrapping_mul(1_000_003)
                .wrapping_add(surface(Some(hit)));
        }
        (colour, seen)
    }

    /// Where on its surface `hit` is: the texture coordinate, and its change one pixel right
    /// and one down, on the triangle's plane, as the GPU takes it between neighbouring pixels.
    fn uv_at(&self, hit: &Hit) -> (DVec2, DVec2, DVec2) {
        let t = &self.triangles[hit.triangle];
        let uv_of =
            |w: [f64; 3]| w[0] * t.corners[0].uv + w[1] * t.corners[1].uv + w[2] * t.corners[2].uv;
        let uv = uv_of(hit.weights);
        let step = |dx: f64, dy: f64| {
            let p = DVec3::new(hit.at.x + dx, hit.at.y + dy, 0.0);
            uv_of(perspective_weights(t, screen_weights(t, p))) - uv
        };
        (uv, step(1.0, 0.0), step(0.0, 1.0))
    }

    /// Whether the surface is there at `hit`: not where its alpha map is below one half.
    fn covers(&self, hit: &Hit) -> bool {
        let m = &self.materials[self.triangles[hit.triangle].material];
        m.maps.alpha.is_none_or(|image| {
            let (uv, per_x, per_y) = self.uv_at(hit);
            self.textures[image]
                .sample(MapRole::Alpha, uv, per_x, per_y)
                .x
                >= 0.5
        })
    }

    /// The shader's lighting, in f64.
    fn shade(&self, hit: &Hit) -> DVec3 {
        let t = &self.triangles[hit.triangle];
        let m = &self.materials[t.material];
        let w = hit.weights;
        let blend = |f: fn(&Corner) -> DVec3| {
            w[0] * f(&t.corners[0]) + w[1] * f(&t.corners[1]) + w[2] * f(&t.corners[2])
        };
        let position = blend(|c| c.world);
        let view = safe_normalize(self.eye - position, DVec3::Z);
        let (uv, per_x, per_y) = self.uv_at(hit);
        let interpolated = blend(|c| c.normal);
        let mut normal = match m.maps.normal {
            Some(image) if t.corners[0].tangent != DVec4::ZERO => {
                let tangent = w[0] * t.corners[0].tangent
                    + w[1] * t.corners[1].tangent
                    + w[2] * t.corners[2].tangent;
                let written = self.textures[image].sample(MapRole::Normal, uv, per_x, per_y);
                turned_by_map(written, interpolated, tangent)
            }
            _ => interpolated,
        };
        normal = safe_normalize(normal, view);
        if t.front_facing == m.mirrored {
            normal = -normal;
        }
        // What each map multiplies its term by; one where the part has none.
        let tint = |role: MapRole| {
            m.maps.get(role).map_or(DVec3::ONE, |&i| {
                self.textures[i].sample(role, uv, per_x, per_y)
            })
        };
        let mut ambient_diffuse = DVec3::ZERO;
        let mut specular = DVec3::ZERO;
        for light in &self.lights {
            let (to_light, falloff) = if light.point {
                let to_light = light.vector - position;
                let falloff = light.attenuation.map_or(1.0, |a| {
                    let d = to_light.length();
                    1.0 / (a.x + a.y * d + a.z * d * d).max(1e-30)
                });
                (to_light, falloff)
            } else {
                (-light.vector, 1.0)
            };
            let l = safe_normalize(to_light, normal);
            // Smooth between the outer cone (0) and the inner (1); inner = outer is a step.
            // A light on the surface lights it fully, cone or not.
            let on_surface = to_light.length_squared() <= 1e-30;
            let cone =
                light
                    .spot
                    .filter(|_| !on_surface)
                    .map_or(1.0, |(axis, cos_inner, cos_outer)| {
                        let past_outer = (-l).dot(axis) - cos_outer;
                        if cos_inner > cos_outer {
                            (past_outer / (cos_inner - cos_outer)).clamp(0.0, 1.0)
                        } else {
                            f64::from(u8::from(past_outer >= 0.0))
                        }
                    });
            let highlight = match self.shading {
                Shading::Phong => {
                    let r = -l - 2.0 * normal.dot(-l) * normal;
                    r.dot(view)
                }
                Shading::BlinnPhong => normal.dot(safe_normalize(l + view, DVec3::ZERO)),
            }
            .max(0.0);
            let n_dot_l = normal.dot(l).max(0.0);
            let power = if m.shininess == 0.0 {
                1.0
            } else {
                highlight.powf(m.shininess)
            };
            // A shadow ray, from just off the surface on the light's side toward the light; not
            // traced where the light adds nothing anyway.
            let shadowed = light.shadows
                && cone > 0.0
                && (n_dot_l > 0.0 || power > 0.0)
                && self.in_shadow(position, normal, (l, to_light), light.point);
            let direct = if shadowed { 0.0 } else { cone };
            ambient_diffuse += (light.ambient * m.ambient
                + light.diffuse * m.diffuse * n_dot_l * direct)
                * falloff;
            specular += light.specular * m.specular * power * direct * falloff;
        }
        m.emission * tint(MapRole::Emission)
            + ambient_diffuse * tint(MapRole::Diffuse) * blend(|c| c.color)
            + specular * tint(MapRole::Specular)
    }

    /// Whether a shadow ray from `position` (on a surface facing `normal`) toward the light
    /// meets an occluder: `l` is the unit direction to the light, `to_light` the way to a point
    /// light (for a directional one, along it).
    fn in_shadow(
        &self,
        position: DVec3,
        normal: DVec3,
        (l, to_light): (DVec3, DVec3),
        point: bool,
    ) -> bool {
        let reach = if point { 1.0 } else { f64::INFINITY };
        let ray = if point { to_light } else { l };
        // Off the surface by a ten-millionth of the scene as this point sees it (the way to a
        // point light, or to the eye), and never by less than many roundings of where it lies:
        // a scene a millimetre across a million units out is lifted a tenth of a nanometre,
        // not a tenth of a unit.
        let seen_across = if point {
            to_light.length()
        } else {
            (self.eye - position).length()
        };
        let lift = (seen_across * 1e-7).max(position.abs().max_element() * 1e-13);
        let off = if normal.dot(l) >= 0.0 {
            normal
        } else {
            -normal
        };
        self.occluders.blocked(position + off * lift, ray, reach)
    }
}

fn safe_normalize(v: DVec3, fallback: DVec3) -> DVec3 {
    let length_squared = v.length_squared();
    if length_squared > 1e-30 && length_squared < 1e30 {
        v / length_squared.sqrt()
    } else {
        fallback
    }
}

impl Light {
    /// `light` at `at` (its position, which a directional light does without), in f64.
    fn new(light: &crate::ecs::components::Light, at: DVec3) -> Self {
        let (vector, point, attenuation, spot) = match light.kind {
            LightKind::Point { attenuation } => (at, true, attenuation.map(|a| a.as_dvec3()), None),
            LightKind::Directional { direction } => (direction.as_dvec3(), false, None, None),
            LightKind::Spot {
                direction,
                cos_inner,
                cos_outer,
                attenuation,
            } => (
                at,
                true,
                attenuation.map(|a| a.as_dvec3()),
                Some((
                    direction.as_dvec3(),
                    f64::from(cos_inner),
                    f64::from(cos_outer),
                )),
            ),
        };
        Light {
            vector,
            point,
            attenuation,
            spot,
            shadows: light.shadows,
            ambient: light.ambient.as_dvec3(),
            diffuse: light.diffuse.as_dvec3(),
            specular: light.specular.as_dvec3(),
        }
    }
}

/// The camera's view and projection for an image of `settings`' size: a standard projection,
/// depth running from 0 at near to 1 at far.
fn view_projection(camera: &Camera, settings: ReferenceSettings) -> DMat4 {
    let aspect = f64::from(settings.width) / f64::from(settings.height);
    glam::dcamera::rh::proj::directx::perspective(
        f64::from(camera.fov_y_degrees).to_radians(),
        aspect,
        f64::from(camera.near),
        f64::from(camera.far),
    ) * glam::dcamera::rh::view::look_at_mat4(camera.eye, camera.target, camera.up.as_dvec3())
}

/// Every triangle that can shadow, in world space: on screen or not, but for a light's marker
/// (it would hide its own light) and blended or cut-out parts.
fn occluders(world: &mut World, meshes: &[Arc<MeshData>]) -> Vec<[DVec3; 3]> {
    let mut occluders = Vec::new();
    let mut casting =
        world.query_filtered::<(&MeshId, &WorldMatrices, &Surface), Without<LightMarker>>();
    for (mesh, matrices, surface) in casting.iter(world) {
        let Ok(matrices) = matrices.0 else { continue };
        if surface.material.is_blended() || surface.maps.alpha.is_some() {
            continue;
        }
        let model = matrices.model();
        let mesh = &meshes[mesh.0 as usize];
        let at = |i: u32| {
            model.transform_point3(glam::Vec3::from(mesh.vertices[i as usize].position).as_dvec3())
        };
        occluders.extend(
            mesh.indices
                .chunks_exact(3)
                .map(|t| [at(t[0]), at(t[1]), at(t[2])]),
        );
    }
    occluders
}

/// Each drawn part's material, and its triangles through the vertex stage (`view_proj`,
/// vertex colours read in `color` mode), clipped and put on screen; a triangle's surface is
/// its part's place in the World's order.
fn surfaces(
    world: &mut World,
    meshes: &[Arc<MeshData>],
    view_proj: DMat4,
    color: ColorMode,
    settings: ReferenceSettings,
) -> (Vec<Material>, Vec<ScreenTriangle>) {
    let mut materials = Vec::new();
    let mut triangles = Vec::new();
    let mut drawn = world.query::<(&MeshId, &WorldMatrices, &Surface)>();
    for (surface_index, (mesh, matrices, surface)) in drawn.iter(world).enumerate() {
        let Ok(matrices) = matrices.0 else { continue };
        let model = matrices.model();
        // Worked here from the model matrix, not taken from the engine's own normal matrix.
        let normal_matrix = matrices.linear_f64().inverse().transpose();
        let m = &surface.material;
        materials.push(Material {
            ambient: m.ambient.as_dvec3(),
            diffuse: m.diffuse.as_dvec3(),
            specular: m.specular.as_dvec3(),
            shininess: f64::from(m.shininess),
            emission: m.emission.as_dvec3(),
            opacity: f64::from(m.opacity),
            maps: surface.maps.map(|_, t| Some(t.0 as usize)),
            mirrored: normal_matrix.determinant() < 0.0,
        });
        let material = materials.len() - 1;
        let mesh = &meshes[mesh.0 as usize];
        let normal_mapped = surface.maps.normal.is_some() && !mesh.tangents.is_empty();
        let linear = matrices.linear_f64();
        let side = if normal_matrix.determinant() < 0.0 {
            -1.0
        } else {
            1.0
        };
        let corner = |index: u32| {
            let v = &mesh.vertices[index as usize];
            let world = model.transform_point3(glam::Vec3::from(v.position).as_dvec3());
            let written = DVec3::from(mesh.color(index as usize).map(f64::from));
            let normal = normal_matrix * glam::Vec3::from(v.normal).as_dvec3();
            // A tangent goes with the surface; mirrored, the bitangent's cross product turns.
            let tangent = normal_mapped.then(|| {
                let t = glam::Vec4::from(mesh.tangents[index as usize]).as_dvec4();
                safe_normalize(linear * t.truncate(), DVec3::ZERO).extend(t.w * side)
            });
            Corner {
                clip: view_proj * world.extend(1.0),
                world,
                normal: match tangent {
                    Some(_) => safe_normalize(normal, DVec3::Z),
                    None => normal,
                },
                uv: glam::Vec2::from(v.uv).as_dvec2(),
                color: match color {
                    ColorMode::Direct => written,
                    ColorMode::Srgb => written.map(srgb_decode),
                },
                tangent: tangent.unwrap_or(DVec4::ZERO),
            }
        };
        for t in mesh.indices.chunks_exact(3) {
            let polygon = clip([corner(t[0]), corner(t[1]), corner(t[2])]);
            for i in 1..polygon.len().saturating_sub(1) {
                if let Some(triangle) = to_screen(
                    [polygon[0], polygon[i], polygon[i + 1]],
                    settings,
                    (surface_index, material),
                    m.is_blended(),
                ) {
                    triangles.push(triangle);
                }
            }
        }
    }
    (materials, triangles)
}

/// The normal a normal map's texel `written` (0..1 a channel) gives a surface whose normal
/// and tangent are interpolated as `normal` and `tangent` (w the bitangent's sign): in
/// MikkTSpace's tangent space, the bitangent the sign times normal × tangent, neither
/// normalised first. The surface's own normal where the texel says nothing.
fn turned_by_map(written: DVec3, normal: DVec3, tangent: DVec4) -> DVec3 {
    let n = written * 2.0 - DVec3::ONE;
    let t = tangent.truncate();
    let bitangent = tangent.w * normal.cross(t);
    safe_normalize(n.x * t + n.y * bitangent + n.z * normal, normal)
}

/// The sRGB transfer function, written here again rather than taken from `core::color`: the
/// reference is the oracle the engine is checked against, so it shares none of its arithmetic.
pub fn srgb_encode(linear: f64) -> f64 {
    if linear <= 0.003_130_8 {
        12.92 * linear
    } else {
        1.055 * linear.powf(1.0 / 2.4) - 0.055
    }
}

pub fn srgb_decode(encoded: f64) -> f64 {
    if encoded <= 0.040_45 {
        encoded / 12.92
    } else {
        ((encoded + 0.055) / 1.055).powf(2.4)
    }
}

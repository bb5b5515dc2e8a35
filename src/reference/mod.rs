//! The ground truth: a CPU rasterizer in f64 of exactly the model the GPU path draws (same
//! camera and perspective, triangles and normals, Phong terms, lights, attenuation, emission,
//! two-sided rule and bilinear texture sampling) with N×N supersampling per pixel. Depth is
//! compared in f64 with a standard projection: the GPU's reversed-Z buffer sorts the same.
//!
//! It reads the same World the renderer reads (components and resources) and shares no code
//! with the wgpu path or the shader, so agreeing with it is an independent check of both.
//! Tiles of the image are rendered in parallel with rayon.

use glam::{DVec2, DVec3, DVec4};
use rayon::prelude::*;

use bevy_ecs::prelude::*;

use crate::core::color::ColorMode;
use crate::core::lighting::Shading;
use crate::core::material::{MapRole, Maps};
use crate::core::texture::TextureImage;
use crate::core::transform::Transform;
use crate::ecs::components::*;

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
    maps: Maps<usize>,
    mirrored: bool,
}

/// A triangle corner after the vertex stage.
#[derive(Clone, Copy)]
struct Corner {
    clip: DVec4,
    world: DVec3,
    normal: DVec3,
    uv: DVec2,
    /// The vertex colour, as lighting reads it (white where the mesh has none).
    color: DVec3,
}

impl Corner {
    fn lerp(&self, other: &Corner, t: f64) -> Corner {
        Corner {
            clip: self.clip.lerp(other.clip, t),
            world: self.world.lerp(other.world, t),
            normal: self.normal.lerp(other.normal, t),
            uv: self.uv.lerp(other.uv, t),
            color: self.color.lerp(other.color, t),
        }
    }
}

/// A clipped triangle in screen space, ready to rasterize.
struct ScreenTriangle {
    /// Pixel coordinates (y down), NDC depth, and 1/w per corner.
    screen: [DVec3; 3],
    inverse_w: [f64; 3],
    corners: [Corner; 3],
    front_facing: bool,
    surface: usize,
    material: usize,
    min: DVec2,
    max: DVec2,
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
    /// Each image's mip chain, read as colour and as data (a specular map's strengths).
    textures: Vec<ImageChains>,
    /// What shadow rays are traced against: only gathered when some light casts shadows.
    occluders: Vec<[DVec3; 3]>,
    triangles: Vec<ScreenTriangle>,
}

struct Tile {
    x0: u32,
    y0: u32,
    width: u32,
    pixels: Vec<([f64; 3], bool)>,
}

/// What the nearest surface at one sample is.
#[derive(Clone, Copy)]
struct Hit {
    depth: f64,
    triangle: usize,
    weights: [f64; 3],
    /// Where on screen the sample is, in pixels: textures take their level of detail from how
    /// fast coordinates change across pixels there.
    at: DVec2,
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
        let textures = world
            .get_resource::<Textures>()
            .map(|t| t.0.clone())
            .unwrap_or_default();
        let lights: Vec<Light> = world
            .query::<(&crate::ecs::components::Light, &Transform)>()
            .iter(world)
            .map(|(light, transform)| {
                let (vector, point, attenuation, spot) = match light.kind {
                    LightKind::Point { attenuation } => (
                        transform.translation,
                        true,
                        attenuation.map(|a| a.as_dvec3()),
                        None,
                    ),
                    LightKind::Directional { direction } => {
                        (direction.as_dvec3(), false, None, None)
                    }
                    LightKind::Spot {
                        direction,
                        cos_inner,
                        cos_outer,
                        attenuation,
                    } => (
                        transform.translation,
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
            })
            .collect();
        let eye = camera.eye;
        let aspect = f64::from(settings.width) / f64::from(settings.height);
        let view_proj =
            glam::dcamera::rh::proj::directx::perspective(
                f64::from(camera.fov_y_degrees).to_radians(),
                aspect,
                f64::from(camera.near),
                f64::from(camera.far),
            ) * glam::dcamera::rh::view::look_at_mat4(eye, camera.target, camera.up.as_dvec3());

        // Every triangle that can shadow, in world space: on screen or not, a light's marker
        // aside (it would hide its own light).
        let lights_cast_shadows = lights.iter().any(|l: &Light| l.shadows);
        let mut occluders = Vec::new();
        let mut casting = world.query_filtered::<(&MeshId, &WorldMatrices), Without<LightMarker>>();
        for (mesh, matrices) in casting.iter(world).filter(|_| lights_cast_shadows) {
            let Ok(matrices) = matrices.0 else { continue };
            let model = matrices.model();
            let mesh = &meshes[mesh.0 as usize];
            let at = |i: u32| {
                model.transform_point3(
                    glam::Vec3::from(mesh.vertices[i as usize].position).as_dvec3(),
                )
            };
            occluders.extend(
                mesh.indices
                    .chunks_exact(3)
                    .map(|t| [at(t[0]), at(t[1]), at(t[2])]),
            );
        }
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
                maps: surface.maps.map(|_, t| Some(t.0 as usize)),
                mirrored: normal_matrix.determinant() < 0.0,
            });
            let material = materials.len() - 1;
            let mesh = &meshes[mesh.0 as usize];
            let corner = |index: u32| {
                let v = &mesh.vertices[index as usize];
                let world = model.transform_point3(glam::Vec3::from(v.position).as_dvec3());
                let written = DVec3::from(mesh.color(index as usize).map(f64::from));
                Corner {
                    clip: view_proj * world.extend(1.0),
                    world,
                    normal: normal_matrix * glam::Vec3::from(v.normal).as_dvec3(),
                    uv: glam::Vec2::from(v.uv).as_dvec2(),
                    color: match look.color {
                        ColorMode::Direct => written,
                        ColorMode::Srgb => written.map(srgb_decode),
                    },
                }
            };
            for t in mesh.indices.chunks_exact(3) {
                let polygon = clip([corner(t[0]), corner(t[1]), corner(t[2])]);
                for i in 1..polygon.len().saturating_sub(1) {
                    if let Some(triangle) = to_screen(
                        [polygon[0], polygon[i], polygon[i + 1]],
                        settings,
                        surface_index,
                        material,
                    ) {
                        triangles.push(triangle);
                    }
                }
            }
        }
        let textures = textures
            .iter()
            .enumerate()
            .map(|(i, image)| ImageChains {
                colour: MipLevel::chain(image, look.color),
                // Read otherwise only in Srgb mode, and only where a specular map uses it.
                data: (look.color == ColorMode::Srgb
                    && materials
                        .iter()
                        .any(|m: &Material| m.maps.specular == Some(i)))
                .then(|| MipLevel::chain(image, ColorMode::Direct)),
            })
            .collect();
        Self {
            settings,
            eye,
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
        let mut hits: Vec<Option<Hit>> = vec![None; (tw * th) as usize * samples];
        for &index in &candidates {
            self.rasterize(index, x0, y0, tw, th, &mut hits);
        }
        let pixels = hits
            .chunks(samples)
            .map(|pixel_hits| {
                let mut sum = DVec3::ZERO;
                let first =
                    pixel_hits[0].map_or(BACKGROUND, |h| self.triangles[h.triangle].surface);
                let mut mixed = false;
                for hit in pixel_hits {
                    let surface = hit.map_or(BACKGROUND, |h| self.triangles[h.triangle].surface);
                    mixed |= surface != first;
                    let colour = hit.map_or(self.background, |h| self.shade(&h));
                    // An 8-bit target clamps each sample before the resolve averages them.
                    sum += colour.clamp(DVec3::ZERO, DVec3::ONE);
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

    fn rasterize(
        &self,
        index: usize,
        x0: u32,
        y0: u32,
        tw: u32,
        th: u32,
        hits: &mut [Option<Hit>],
    ) {
        let t = &self.triangles[index];
        let n = self.settings.samples_per_axis;
        let [a, b, c] = t.screen;
        let first_x = (t.min.x.floor() as i64).max(i64::from(x0));
        let last_x = (t.max.x.ceil() as i64).min(i64::from(x0 + tw) - 1);
        let first_y = (t.min.y.floor() as i64).max(i64::from(y0));
        let last_y = (t.max.y.ceil() as i64).min(i64::from(y0 + th) - 1);
        for py in first_y..=last_y {
            for px in first_x..=last_x {
                for sy in 0..n {
                    for sx in 0..n {
                        let p = DVec3::new(
                            px as f64 + (f64::from(sx) + 0.5) / f64::from(n),
                            py as f64 + (f64::from(sy) + 0.5) / f64::from(n),
                            0.0,
                        );
                        let l = screen_weights(t, p);
                        if l.iter().any(|&v| v < 0.0) {
                            continue;
                        }
                        let depth = l[0] * a.z + l[1] * b.z + l[2] * c.z;
                        let slot = (((py - i64::from(y0)) * i64::from(tw) + (px - i64::from(x0)))
                            as usize)
                            * (n * n) as usize
                            + (sy * n + sx) as usize;
                        if hits[slot].is_some_and(|h| h.depth <= depth) {
                            continue;
                        }
                        hits[slot] = Some(Hit {
                            depth,
                            triangle: index,
                            weights: perspective_weights(t, l),
                            at: DVec2::new(p.x, p.y),
                        });
                    }
                }
            }
        }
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
        let mut normal = safe_normalize(blend(|c| c.normal), view);
        if t.front_facing == m.mirrored {
            normal = -normal;
        }
        let uv_of =
            |w: [f64; 3]| w[0] * t.corners[0].uv + w[1] * t.corners[1].uv + w[2] * t.corners[2].uv;
        let uv = uv_of(w);
        // The change of uv one pixel right and one down, on the triangle's plane, as the GPU
        // takes it between neighbouring pixels.
        let step = |dx: f64, dy: f64| {
            let p = DVec3::new(hit.at.x + dx, hit.at.y + dy, 0.0);
            uv_of(perspective_weights(t, screen_weights(t, p))) - uv
        };
        let (per_x, per_y) = (step(1.0, 0.0), step(0.0, 1.0));
        // What each map multiplies its term by; one where the part has none.
        let tint = |role: MapRole| {
            m.maps.get(role).map_or(DVec3::ONE, |&i| {
                self.sample_texture(self.textures[i].read_as(role), uv, per_x, per_y)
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
            let shadowed = light.shadows && cone > 0.0 && (n_dot_l > 0.0 || power > 0.0) && {
                let reach = if light.point { 1.0 } else { f64::INFINITY };
                let ray = if light.point { to_light } else { l };
                let scale = position.abs().max_element().max(to_light.length()).max(1.0);
                let off = if normal.dot(l) >= 0.0 {
                    normal
                } else {
                    -normal
                };
                self.blocked(position + off * 1e-7 * scale, ray, reach)
            };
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

    /// Whether any occluder meets the ray `origin + t · ray` for t in (0, reach) (Möller and
    /// Trumbore's test).
    fn blocked(&self, origin: DVec3, ray: DVec3, reach: f64) -> bool {
        self.occluders.iter().any(|[a, b, c]| {
            let (e1, e2) = (*b - *a, *c - *a);
            let p = ray.cross(e2);
            let det = e1.dot(p);
            if det.abs() < 1e-300 {
                return false;
            }
            let s = origin - *a;
            let u = s.dot(p) / det;
            let q = s.cross(e1);
            let v = ray.dot(q) / det;
            let t = e2.dot(q) / det;
            (0.0..=1.0).contains(&u)
                && v >= 0.0
                && u + v <= 1.0
                && t > 1e-9
                && t < reach * (1.0 - 1e-9)
        })
    }

    /// Trilinear filtering with repeat, as the GPU sampler: the level of detail from the
    /// coordinates' change across a pixel (the larger of the two axes, in texels), then
    /// bilinear samples of the two levels about it, blended.
    fn sample_texture(&self, levels: &[MipLevel], uv: DVec2, per_x: DVec2, per_y: DVec2) -> DVec3 {
        let size = DVec2::new(f64::from(levels[0].width), f64::from(levels[0].height));
        let rho = (per_x * size).length().max((per_y * size).length());
        let lod = rho.log2().clamp(0.0, (levels.len() - 1) as f64);
        if !lod.is_finite() || lod == 0.0 {
            return levels[0].bilinear(uv);
        }
        let below = lod.floor() as usize;
        let above = (below + 1).min(levels.len() - 1);
        levels[below]
            .bilinear(uv)
            .lerp(levels[above].bilinear(uv), lod - lod.floor())
    }
}

/// An image's mip chain as colour, and as data where it differs (a specular map in Srgb mode).
struct ImageChains {
    colour: Vec<MipLevel>,
    data: Option<Vec<MipLevel>>,
}

impl ImageChains {
    fn read_as(&self, role: MapRole) -> &[MipLevel] {
        match &self.data {
            Some(data) if !role.is_colour() => data,
            _ => &self.colour,
        }
    }
}

/// One level of a texture's mip chain, in linear f64 (sRGB texels decoded).
struct MipLevel {
    width: u32,
    height: u32,
    texels: Vec<DVec3>,
}

impl MipLevel {
    /// Level 0 and every half-size level down to 1x1, each texel the mean of the 2x2 above.
    fn chain(image: &TextureImage, color: ColorMode) -> Vec<MipLevel> {
        let decode = |v: u8| {
            let v = f64::from(v) / 255.0;
            match color {
                ColorMode::Direct => v,
                ColorMode::Srgb => srgb_decode(v),
            }
        };
        let mut chain = vec![MipLevel {
            width: image.width,
            height: image.height,
            texels: image
                .rgba
                .chunks_exact(4)
                .map(|t| DVec3::new(decode(t[0]), decode(t[1]), decode(t[2])))
                .collect(),
        }];
        while let Some(last) = chain.last().filter(|l| l.width > 1 || l.height > 1) {
            let (w, h) = ((last.width / 2).max(1), (last.height / 2).max(1));
            // The area of texel (x, y) below that texel (sx, sy) above covers, per axis: the
            // overlap of [sx, sx + 1) with [x, x + 1) scaled up to the level above.
            let overlap = |below: u32, above_size: u32, below_size: u32, source: u32| {
                let scale = f64::from(above_size) / f64::from(below_size);
                let (start, end) = (f64::from(below) * scale, f64::from(below + 1) * scale);
                (end.min(f64::from(source) + 1.0) - start.max(f64::from(source))).max(0.0) / scale
            };
            let texels = (0..h)
                .flat_map(|y| (0..w).map(move |x| (x, y)))
                .map(|(x, y)| {
                    let mut sum = DVec3::ZERO;
                    // At most three texels a side reach one below.
                    let reach = |below: u32, above_size: u32| {
                        (2 * below).saturating_sub(1)..(2 * below + 3).min(above_size)
                    };
                    for sy in reach(y, last.height) {
                        let wy = overlap(y, last.height, h, sy);
                        if wy == 0.0 {
                            continue;
                        }
                        for sx in reach(x, last.width) {
                            let wx = overlap(x, last.width, w, sx);
                            sum += last.texels[(sy * last.width + sx) as usize] * wx * wy;
                        }
                    }
                    sum
                })
                .collect();
            chain.push(MipLevel {
                width: w,
                height: h,
                texels,
            });
        }
        chain
    }

    /// Bilinear filtering with repeat.
    fn bilinear(&self, uv: DVec2) -> DVec3 {
        let (w, h) = (i64::from(self.width), i64::from(self.height));
        let x = uv.x * w as f64 - 0.5;
        let y = uv.y * h as f64 - 0.5;
        let (x0, y0) = (x.floor(), y.floor());
        let (fx, fy) = (x - x0, y - y0);
        let texel = |tx: i64, ty: i64| {
            let (tx, ty) = (tx.rem_euclid(w), ty.rem_euclid(h));
            self.texels[(ty * w + tx) as usize]
        };
        // Wrapped while still f64: a huge coordinate saturates i64, and x0 + 1 would overflow.
        let (x0, y0) = (
            x0.rem_euclid(w as f64) as i64,
            y0.rem_euclid(h as f64) as i64,
        );
        let top = texel(x0, y0).lerp(texel(x0 + 1, y0), fx);
        let bottom = texel(x0, y0 + 1).lerp(texel(x0 + 1, y0 + 1), fx);
        top.lerp(bottom, fy)
    }
}

/// The screen-space barycentric weights of `p` on the triangle's plane (negative outside it).
fn screen_weights(t: &ScreenTriangle, p: DVec3) -> [f64; 3] {
    let [a, b, c] = t.screen;
    let area = edge(a, b, c);
    [
        edge(b, c, p) / area,
        edge(c, a, p) / area,
        edge(a, b, p) / area,
    ]
}

/// Perspective-correct weights from screen-space ones: interpolate attribute/w, then divide.
fn perspective_weights(t: &ScreenTriangle, l: [f64; 3]) -> [f64; 3] {
    let p = [
        l[0] * t.inverse_w[0],
        l[1] * t.inverse_w[1],
        l[2] * t.inverse_w[2],
    ];
    let total = p[0] + p[1] + p[2];
    [p[0] / total, p[1] / total, p[2] / total]
}

/// Twice the signed area of (a, b, p) in pixel space.
fn edge(a: DVec3, b: DVec3, p: DVec3) -> f64 {
    (b.x - a.x) * (p.y - a.y) - (b.y - a.y) * (p.x - a.x)
}

fn safe_normalize(v: DVec3, fallback: DVec3) -> DVec3 {
    let length_squared = v.length_squared();
    if length_squared > 1e-30 && length_squared < 1e30 {
        v / length_squared.sqrt()
    } else {
        fallback
    }
}

/// Clips a triangle to the near (z ≥ 0) and far (z ≤ w) planes of wgpu's clip space.
fn clip(triangle: [Corner; 3]) -> Vec<Corner> {
    let mut polygon = triangle.to_vec();
    for plane in [|c: &Corner| c.clip.z, |c: &Corner| c.clip.w - c.clip.z] {
        let mut out = Vec::with_capacity(polygon.len() + 1);
        for (i, current) in polygon.iter().enumerate() {
            let next = &polygon[(i + 1) % polygon.len()];
            let (dc, dn) = (plane(current), plane(next));
            if dc >= 0.0 {
                out.push(*current);
            }
            if (dc >= 0.0) != (dn >= 0.0) {
                out.push(current.lerp(next, dc / (dc - dn)));
            }
        }
        polygon = out;
        if polygon.len() < 3 {
            return Vec::new();
        }
    }
    polygon
}

fn to_screen(
    corners: [Corner; 3],
    settings: ReferenceSettings,
    surface: usize,
    material: usize,
) -> Option<ScreenTriangle> {
    let (w, h) = (f64::from(settings.width), f64::from(settings.height));
    let mut screen = [DVec3::ZERO; 3];
    let mut inverse_w = [0.0; 3];
    for (i, c) in corners.iter().enumerate() {
        if c.clip.w <= 0.0 {
            return None;
        }
        let ndc = c.clip.truncate() / c.clip.w;
        screen[i] = DVec3::new((ndc.x + 1.0) * 0.5 * w, (1.0 - ndc.y) * 0.5 * h, ndc.z);
        inverse_w[i] = 1.0 / c.clip.w;
    }
    let area = edge(screen[0], screen[1], screen[2]);
    if area == 0.0 || !area.is_finite() {
        return None;
    }
    let min = screen
        .iter()
        .fold(DVec2::splat(f64::INFINITY), |m, p| m.min(p.truncate()));
    let max = screen
        .iter()
        .fold(DVec2::splat(f64::NEG_INFINITY), |m, p| m.max(p.truncate()));
    Some(ScreenTriangle {
        screen,
        inverse_w,
        corners,
        // Counter-clockwise in NDC (y up) is clockwise in pixel space (y down).
        front_facing: area < 0.0,
        surface,
        material,
        min,
        max,
    })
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

#[cfg(test)]
mod tests {
    use super::*;

    /// Repeat wraps any coordinate, however large: the texel read is the one the coordinate's
    /// integer part wraps to (its fraction is gone at that size).
    #[test]
    fn bilinear_wraps_huge_coordinates_to_a_texel() {
        let texels: Vec<DVec3> = (0..6).map(|i| DVec3::splat(f64::from(i))).collect();
        let level = MipLevel {
            width: 3,
            height: 2,
            texels,
        };
        // In exact integers (Python's, on the same doubles): floor(3e38 · 3 − 0.5) mod 3 = 1 and
        // floor(−3e38 · 2 − 0.5) mod 2 = 0, so texel (1, 0).
        assert_eq!(level.bilinear(DVec2::new(3e38, -3e38)), DVec3::ONE);
        assert_eq!(level.bilinear(DVec2::new(0.5 / 3.0, 0.25)), DVec3::ZERO);
        assert_eq!(
            level.bilinear(DVec2::new(1.5 / 3.0, 1.5 / 2.0)),
            DVec3::splat(4.0)
        );
    }
}

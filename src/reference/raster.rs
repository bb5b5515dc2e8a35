//! Triangles from the vertex stage to the samples they cover: clipped to the near and far
//! planes, projected to pixels, and each sample of a tile given the nearest opaque surface over
//! it and every blended one, with the weights its attributes are interpolated with
//! (perspective-correct). What a surface looks like is not known here, only whether it is
//! blended and whether it covers a sample: that is the shading's, in the parent module.

use glam::{DVec2, DVec3, DVec4};

use super::{ReferenceSettings, SceneSnapshot};

/// A triangle corner after the vertex stage.
#[derive(Clone, Copy)]
pub(super) struct Corner {
    pub clip: DVec4,
    pub world: DVec3,
    pub normal: DVec3,
    pub uv: DVec2,
    /// The vertex colour, as lighting reads it (white where the mesh has none).
    pub color: DVec3,
    /// The unit tangent in the world, and in w the sign its bitangent takes; zero where no
    /// normal map is drawn (whose parts' normals are then unit too).
    pub tangent: DVec4,
}

impl Corner {
    fn lerp(&self, other: &Corner, t: f64) -> Corner {
        Corner {
            clip: self.clip.lerp(other.clip, t),
            world: self.world.lerp(other.world, t),
            normal: self.normal.lerp(other.normal, t),
            uv: self.uv.lerp(other.uv, t),
            color: self.color.lerp(other.color, t),
            tangent: self.tangent.lerp(other.tangent, t),
        }
    }
}

/// A clipped triangle in screen space, ready to rasterize.
pub(super) struct ScreenTriangle {
    /// Pixel coordinates (y down), NDC depth, and 1/w per corner.
    screen: [DVec3; 3],
    inverse_w: [f64; 3],
    pub corners: [Corner; 3],
    pub front_facing: bool,
    pub surface: usize,
    pub material: usize,
    /// What lies behind it shows through: it is blended over the nearest opaque surface.
    pub blended: bool,
    pub min: DVec2,
    pub max: DVec2,
}

/// What a surface at one sample is.
#[derive(Clone, Copy)]
pub(super) struct Hit {
    pub depth: f64,
    pub triangle: usize,
    pub weights: [f64; 3],
    /// Where on screen the sample is, in pixels: textures take their level of detail from how
    /// fast coordinates change across pixels there.
    pub at: DVec2,
}

/// What a tile's samples see, by pixel, then sample.
pub(super) struct SampleHits {
    /// The nearest opaque surface.
    pub opaque: Vec<Option<Hit>>,
    /// Every blended surface, in no order.
    pub blended: Vec<Vec<Hit>>,
}

impl SampleHits {
    pub fn new(samples: usize) -> Self {
        Self {
            opaque: vec![None; samples],
            blended: vec![Vec::new(); samples],
        }
    }
}

impl SceneSnapshot {
    /// Tests every sample of the tile at (`x0`, `y0`), `tw` by `th` pixels, against triangle
    /// `index`, keeping in `hits` what each sample sees of it where `covers` says the surface
    /// is there (not cut out).
    pub(super) fn rasterize(
        &self,
        index: usize,
        (x0, y0): (u32, u32),
        tw: u32,
        th: u32,
        hits: &mut SampleHits,
        covers: impl Fn(&Hit) -> bool,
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
                        if !t.blended && hits.opaque[slot].is_some_and(|h| h.depth <= depth) {
                            continue;
                        }
                        let hit = Hit {
                            depth,
                            triangle: index,
                            weights: perspective_weights(t, l),
                            at: DVec2::new(p.x, p.y),
                        };
                        if !covers(&hit) {
                            continue;
                        }
                        if t.blended {
                            hits.blended[slot].push(hit);
                        } else {
                            hits.opaque[slot] = Some(hit);
                        }
                    }
                }
            }
        }
    }
}

/// The screen-space barycentric weights of `p` on the triangle's plane (negative outside it).
pub(super) fn screen_weights(t: &ScreenTriangle, p: DVec3) -> [f64; 3] {
    let [a, b, c] = t.screen;
    let area = edge(a, b, c);
    [
        edge(b, c, p) / area,
        edge(c, a, p) / area,
        edge(a, b, p) / area,
    ]
}

/// Perspective-correct weights from screen-space ones: interpolate attribute/w, then divide.
pub(super) fn perspective_weights(t: &ScreenTriangle, l: [f64; 3]) -> [f64; 3] {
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

/// Clips a triangle to the near (z ≥ 0) and far (z ≤ w) planes of wgpu's clip space.
pub(super) fn clip(triangle: [Corner; 3]) -> Vec<Corner> {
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

pub(super) fn to_screen(
    corners: [Corner; 3],
    settings: ReferenceSettings,
    (surface, material): (usize, usize),
    blended: bool,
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
        blended,
        min,
        max,
    })
}

//! Cascaded shadow maps for directional lights: the camera's view of the scene, from the
//! nearest surface it can see to the farthest, cut into slices by the practical split scheme
//! (half logarithmic, half even), and each slice given a square layer in the light's view that
//! holds the slice's part of the scene's bounds.
//!
//! A layer is fitted in a frame fixed to the world (the light's direction), its side one of a
//! ladder of sizes and its centre a whole number of texels along each axis: so a refit of the
//! same size lays the same texels over the world, and shadow edges do not crawl as the camera
//! moves. A fit is kept while it still holds its slice and is not much bigger than a fresh
//! one: a camera moving a little redraws no layer at all.

use glam::{DMat4, DVec2, DVec3, Vec3};

use crate::core::mesh::box_corners;
use crate::ecs::components::Camera;

/// Cascades of each directional light that casts shadows.
pub const CASCADES: u32 = 4;

/// The practical split scheme's weight of the logarithmic split against the even one.
const LOGARITHMIC_SHARE: f64 = 0.5;

/// How much wider than its slice a fresh fit is: room for the camera to move before a refit.
const ROOM: f64 = 1.25;

/// A kept fit is refitted once it is this many times wider than its slice needs.
const LOOSEST: f64 = 2.5;

/// Steps of the ladder of layer sizes per doubling.
const SIZE_STEPS_PER_DOUBLING: f64 = 4.0;

/// What a cascade's layer covers, in the light's frame: a square `2 · half` across around
/// `centre`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CascadeFit {
    pub centre: DVec2,
    pub half: f64,
}

impl CascadeFit {
    /// A fit with room around the rectangle `lo..hi`, its size on the ladder and its centre on
    /// the texel grid that size lays in a layer `map_size` texels a side.
    fn around(lo: DVec2, hi: DVec2, map_size: u32) -> Self {
        let needed = ((hi - lo).max_element() * 0.5).max(f64::MIN_POSITIVE);
        let steps = ((needed * ROOM).log2() * SIZE_STEPS_PER_DOUBLING).ceil();
        let half = (steps / SIZE_STEPS_PER_DOUBLING).exp2();
        let texel = 2.0 * half / f64::from(map_size);
        Self {
            centre: ((lo + hi) * 0.5 / texel).round() * texel,
            half,
        }
    }

    /// Whether the fit still serves the rectangle `lo..hi`: it holds it, and is not too loose.
    fn serves(&self, lo: DVec2, hi: DVec2) -> bool {
        let needed = (hi - lo).max_element() * 0.5;
        (self.centre - self.half).cmple(lo).all()
            && (self.centre + self.half).cmpge(hi).all()
            && self.half <= needed * LOOSEST
    }
}

/// The view the cascades are fitted to: the camera, and the shape of its image.
#[derive(Clone, Copy, Debug)]
pub struct CameraView<'a> {
    pub camera: &'a Camera,
    pub aspect: f64,
}

/// Each cascade's light matrix (for positions relative to the eye) and fit, nearest first, of
/// a light shining along `direction` on a scene within `bounds`: `previous` holds the fits the
/// layers were last drawn with, each kept while it serves, and layers are `map_size` texels a
/// side.
pub fn cascade_views(
    direction: Vec3,
    view: CameraView,
    bounds: (DVec3, DVec3),
    (previous, map_size): (&[Option<CascadeFit>], u32),
) -> Vec<(DMat4, CascadeFit)> {
    let eye = view.camera.eye;
    let turn = light_turn(direction.as_dvec3());
    let to_light = |p: DVec3| turn.transform_point3(p);
    let scene_corners = box_corners(bounds.0, bounds.1).map(to_light);
    let (scene_lo, scene_hi) = extent(&scene_corners);
    // Depths along the light (its view looks down -z), the scene's whole, with a little room.
    let room = (scene_hi.z - scene_lo.z) * 0.01 + scene_lo.abs().max(scene_hi.abs()).z * 1e-12;
    let (near, far) = (-scene_hi.z - room, -scene_lo.z + room);
    let slices = slices(view, bounds);
    (0..CASCADES as usize)
        .map(|k| {
            let needed = slices.as_ref().and_then(|slices| {
                let corners = slice_corners(view, slices[k], slices[k + 1]).map(to_light);
                let (lo, hi) = extent(&corners);
                let (lo, hi) = (lo.max(scene_lo).truncate(), hi.min(scene_hi).truncate());
                lo.cmple(hi).all().then_some((lo, hi))
            });
            let kept = previous.get(k).copied().flatten();
            let fit = match (needed, kept) {
                (Some((lo, hi)), Some(kept)) if kept.serves(lo, hi) => kept,
                (Some((lo, hi)), _) => CascadeFit::around(lo, hi, map_size),
                // No part of the scene in this slice: what it held before does, or the scene.
                (None, Some(kept)) => kept,
                (None, None) => {
                    CascadeFit::around(scene_lo.truncate(), scene_hi.truncate(), map_size)
                }
            };
            let projection = glam::dcamera::rh::proj::directx::orthographic(
                fit.centre.x - fit.half,
                fit.centre.x + fit.half,
                fit.centre.y - fit.half,
                fit.centre.y + fit.half,
                near,
                far,
            );
            (projection * turn * DMat4::from_translation(eye), fit)
        })
        .collect()
}

/// The light's frame, fixed to the world: a rotation that looks along `direction`.
fn light_turn(direction: DVec3) -> DMat4 {
    let d = direction.normalize();
    let up = if d.y.abs() < 0.99 { DVec3::Y } else { DVec3::Z };
    glam::dcamera::rh::view::look_at_mat4(DVec3::ZERO, d, up)
}

fn extent(points: &[DVec3]) -> (DVec3, DVec3) {
    points
        .iter()
        .fold((DVec3::INFINITY, DVec3::NEG_INFINITY), |(lo, hi), &p| {
            (lo.min(p), hi.max(p))
        })
}

/// The distances along the view where the slices begin and end, nearest first: from the
/// nearest to the farthest the scene's bounds reach within the camera's depth range; `None`
/// where the scene lies wholly out of it.
fn slices(view: CameraView, (lo, hi): (DVec3, DVec3)) -> Option<Vec<f64>> {
    let camera = view.camera;
    let forward = (camera.target - camera.eye).normalize();
    let depths = box_corners(lo, hi).map(|c| (c - camera.eye).dot(forward));
    let nearest = depths.iter().copied().fold(f64::INFINITY, f64::min);
    let farthest = depths.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let first = nearest.max(f64::from(camera.near));
    let last = farthest.min(f64::from(camera.far));
    (first < last).then(|| {
        let count = f64::from(CASCADES);
        (0..=CASCADES)
            .map(|i| {
                let share = f64::from(i) / count;
                let logarithmic = first * (last / first).powf(share);
                let even = first + (last - first) * share;
                LOGARITHMIC_SHARE * logarithmic + (1.0 - LOGARITHMIC_SHARE) * even
            })
            .collect()
    })
}

/// The eight corners, in the world, of the part of the camera's view between distances
/// `from` and `to` along it.
fn slice_corners(view: CameraView, from: f64, to: f64) -> [DVec3; 8] {
    let camera = view.camera;
    let forward = (camera.target - camera.eye).normalize();
    let right = forward.cross(camera.up.as_dvec3()).normalize();
    let up = right.cross(forward);
    let tan_y = (f64::from(camera.fov_y_degrees).to_radians() * 0.5).tan();
    let tan_x = tan_y * view.aspect;
    let mut corners = [DVec3::ZERO; 8];
    for (i, corner) in corners.iter_mut().enumerate() {
        let distance = if i & 4 == 0 { from } else { to };
        let x = if i & 1 == 0 { -tan_x } else { tan_x };
        let y = if i & 2 == 0 { -tan_y } else { tan_y };
        *corner = camera.eye + (forward + right * x + up * y) * distance;
    }
    corners
}

#[cfg(test)]
mod tests {
    use super::*;

    fn camera(eye: DVec3, target: DVec3) -> Camera {
        Camera {
            eye,
            target,
            up: Vec3::Y,
            fov_y_degrees: 60.0,
            near: 0.1,
            far: 1000.0,
        }
    }

    /// Where `p` falls in the layer of `matrix` (texture coordinates and depth), for a matrix
    /// of positions relative to `eye`.
    fn in_layer(matrix: DMat4, eye: DVec3, p: DVec3) -> DVec3 {
        let ndc = matrix.project_point3(p - eye);
        DVec3::new(ndc.x * 0.5 + 0.5, 0.5 - ndc.y * 0.5, ndc.z)
    }

    #[test]
    fn each_slice_of_the_view_lies_in_its_cascade_and_nearer_cascades_are_finer() {
        // A floor 200 across seen from just above it, looking along it.
        let bounds = (
            DVec3::new(-100.0, 0.0, -100.0),
            DVec3::new(100.0, 5.0, 100.0),
        );
        let camera = camera(DVec3::new(0.0, 2.0, 90.0), DVec3::new(0.0, 0.0, 0.0));
        let view = CameraView {
            camera: &camera,
            aspect: 4.0 / 3.0,
        };
        let sun = Vec3::new(-0.3, -1.0, -0.4).normalize();
        let cascades = cascade_views(sun, view, bounds, (&[], 2048));
        assert_eq!(cascades.len(), CASCADES as usize);
        let splits = slices(view, bounds).unwrap();
        for (k, (matrix, _)) in cascades.iter().enumerate() {
            // Points through the slice, clamped into the scene's bounds.
            for i in 0..=8 {
                for j in 0..=8 {
                    let corners = slice_corners(view, splits[k], splits[k + 1]);
                    let depth = f64::from(i) / 8.0;
                    let across = f64::from(j) / 8.0;
                    let near = corners[0].lerp(corners[1], across);
                    let far = corners[4].lerp(corners[5], across);
                    let p = near.lerp(far, depth).clamp(bounds.0, bounds.1);
                    let at = in_layer(*matrix, camera.eye, p);
                    assert!(
                        (0.0..=1.0).contains(&at.x)
                            && (0.0..=1.0).contains(&at.y)
                            && (0.0..=1.0).contains(&at.z),
                        "{p} of slice {k} falls at {at} in its layer"
                    );
                }
            }
        }
        let halves: Vec<f64> = cascades.iter().map(|(_, fit)| fit.half).collect();
        assert!(halves.windows(2).all(|w| w[0] < w[1]), "{halves:?}");
        assert!(halves[0] * 4.0 < halves[3], "{halves:?}");
    }

    #[test]
    fn a_fit_is_kept_while_the_camera_moves_a_little_and_refits_land_on_the_same_texels() {
        let bounds = (
            DVec3::new(-100.0, 0.0, -100.0),
            DVec3::new(100.0, 5.0, 100.0),
        );
        let sun = Vec3::new(-0.3, -1.0, -0.4).normalize();
        let fits = |eye: DVec3, previous: &[Option<CascadeFit>]| -> Vec<CascadeFit> {
            let camera = camera(eye, eye + DVec3::new(0.0, -0.5, -1.0));
            let view = CameraView {
                camera: &camera,
                aspect: 4.0 / 3.0,
            };
            cascade_views(sun, view, bounds, (previous, 2048))
                .into_iter()
                .map(|(_, fit)| fit)
                .collect()
        };
        let first = fits(DVec3::new(0.0, 3.0, 50.0), &[]);
        let kept: Vec<Option<CascadeFit>> = first.iter().copied().map(Some).collect();
        assert_eq!(fits(DVec3::new(0.01, 3.0, 50.0), &kept), first);
        // Far enough to refit: each cascade of the old size sits on the old texel grid.
        let moved = fits(DVec3::new(0.0, 3.0, 20.0), &kept);
        assert_ne!(moved, first);
        for (old, new) in first.iter().zip(&moved) {
            if old.half == new.half {
                let texel = 2.0 * old.half / 2048.0;
                let shift = (new.centre - old.centre) / texel;
                assert!(
                    (shift - shift.round()).abs().max_element() < 1e-6,
                    "{shift}"
                );
            }
        }
    }
}

//! Frustum culling: the main pass draws only the instances whose bounding sphere reaches into
//! the camera's view, and each shadow layer (`shadow_pass`) the casters that reach into its
//! light's view, in or out of the camera's: one out of view can shade what is in it.
//!
//! Spheres are taken relative to the eye, in f64 until the subtraction, so culling holds a
//! billion units from the origin as it does at it. The visible list is worked out again only
//! when the view, a slot or the draw list changed: a still frame reuses it, and so does the
//! order the blended instances in view are drawn in, farthest first.

use std::ops::Range;

use bevy_tasks::{ComputeTaskPool, ParallelSlice, TaskPool};
use glam::{DVec3, Mat4, Vec3, Vec4};

use super::PhongRenderer;
use super::draw_list::Batch;
use crate::core::transform::DrawMatrices;
use crate::ecs::components::Camera;

/// The six planes of a view, inward-facing, from its eye-relative view-projection matrix
/// (Gribb and Hartmann): left, right, bottom, top, and the two depth planes, which clip space
/// puts at 0 and w whichever way the depth runs.
#[derive(Clone, Copy, Debug)]
pub(super) struct Frustum {
    planes: [Vec4; 6],
}

impl Frustum {
    pub fn new(view_projection: Mat4) -> Self {
        let row = |i| view_projection.row(i);
        let planes = [
            row(3) + row(0),
            row(3) - row(0),
            row(3) + row(1),
            row(3) - row(1),
            row(2),
            row(3) - row(2),
        ]
        .map(|plane| plane / plane.truncate().length());
        Self { planes }
    }

    /// Whether a sphere (eye-relative centre) reaches inside every plane. Spheres near a corner
    /// outside may still pass: they cost a draw, never a missing pixel.
    pub fn holds(&self, center: Vec3, radius: f32) -> bool {
        self.planes
            .iter()
            .all(|plane| plane.truncate().dot(center) + plane.w >= -radius)
    }

    /// [`Self::holds`] for a sphere with its centre in the world, the view's eye at `eye`.
    pub fn holds_around(&self, eye: DVec3, (center, radius): (DVec3, f32)) -> bool {
        self.holds((center - eye).as_vec3(), radius)
    }
}

/// A mesh's bounding sphere in its own space, from its bounds.
pub(super) fn sphere_of((lo, hi): (Vec3, Vec3)) -> (Vec3, f32) {
    ((lo + hi) * 0.5, (hi - lo).length() * 0.5)
}

/// An entity's bounding sphere in the world: its mesh's sphere moved by its matrices, the
/// radius grown by the largest axis scale.
pub(super) fn world_sphere(matrices: &DrawMatrices, (center, radius): (Vec3, f32)) -> (DVec3, f32) {
    let linear = matrices.linear;
    let longest_axis = linear
        .x_axis
        .length_squared()
        .max(linear.y_axis.length_squared())
        .max(linear.z_axis.length_squared())
        .sqrt();
    (
        matrices.translation + (linear * center).as_dvec3(),
        radius * longest_axis,
    )
}

/// How a view sees an instance.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Sight {
    /// Its bounding sphere lies out of the view.
    Unseen,
    /// In view, from outside: were its mesh solid, only its front faces could show.
    FromOutside,
    /// In view, from where even a solid mesh's back faces may show: the eye so near its
    /// sphere that the near plane may cut it open, or through a mirroring matrix, which turns
    /// its winding round on screen; or an instance without bounds, which is never culled.
    Closely,
}

impl Frustum {
    /// How the view from `eye` sees `sphere` (world centre and radius), where the near plane's
    /// corners lie `near_reach` from the eye.
    pub fn sight(&self, eye: DVec3, sphere: Option<(DVec3, f32)>, near_reach: f64) -> Sight {
        match sphere {
            None => Sight::Closely,
            Some(sphere) if !self.holds_around(eye, sphere) => Sight::Unseen,
            Some((center, radius))
                if center.distance_squared(eye) > (f64::from(radius) + near_reach).powi(2) =>
            {
                Sight::FromOutside
            }
            Some(_) => Sight::Closely,
        }
    }
}

/// The sight of each of `slots`, worked out over the cores: every entity of an animated scene
/// moves every frame, and this is the one loop over all of them in a frame.
pub(super) fn sights(slots: &[u32], sight: &(impl Fn(u32) -> Sight + Sync)) -> Vec<Sight> {
    slots
        .par_chunk_map(
            ComputeTaskPool::get_or_init(TaskPool::default),
            8192,
            |_, slots| {
                slots
                    .iter()
                    .map(|&slot| sight(slot))
                    .collect::<Vec<Sight>>()
            },
        )
        .concat()
}

/// A batch's instances in view: its run of the kept slots, and whether every one of them is
/// seen from outside.
#[derive(Clone, Debug, PartialEq)]
pub(super) struct SeenRun {
    pub instances: Range<u32>,
    pub from_outside: bool,
}

/// The slots of `batches` (their runs of the draw list's `slots`) that `seen` keeps, batch
/// after batch, and each batch's run of them.
pub(super) fn seen_runs<'a>(
    batches: impl Iterator<Item = &'a Batch>,
    slots: &[u32],
    seen: &[Sight],
) -> (Vec<u32>, Vec<SeenRun>) {
    let mut kept = Vec::with_capacity(slots.len());
    let runs = batches
        .map(|batch| {
            let start = kept.len() as u32;
            let range = batch.instances.start as usize..batch.instances.end as usize;
            let mut from_outside = true;
            for (&slot, &sight) in slots[range.clone()].iter().zip(&seen[range]) {
                if sight != Sight::Unseen {
                    kept.push(slot);
                    from_outside &= sight == Sight::FromOutside;
                }
            }
            SeenRun {
                instances: start..kept.len() as u32,
                from_outside,
            }
        })
        .collect();
    (kept, runs)
}

/// A blended instance in view: its batch, its place among the visible instances, and whether
/// its matrix mirrors (which swaps its sides on screen).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct BlendedInstance {
    pub batch: usize,
    pub place: u32,
    pub mirrors: bool,
}

/// The blended instances of `ranges` (the visible runs of `batches`, whose slots `visible`
/// lists), sorted by their `depth` (what the view sees of a slot, the larger the farther),
/// farthest first, so each is blended over those behind it; `mirrors` says whose matrix
/// mirrors. Equal depths keep batch order. By part, not by triangle: two parts that cut
/// through each other blend in one order everywhere, as in three.js and Bevy.
pub(super) fn back_to_front(
    batches: &[Batch],
    ranges: &[SeenRun],
    visible: &[u32],
    depth: impl Fn(u32) -> f64,
    mirrors: impl Fn(u32) -> bool,
) -> Vec<BlendedInstance> {
    let mut blended: Vec<(f64, BlendedInstance)> = (batches.iter().zip(ranges).enumerate())
        .filter(|(_, (batch, _))| batch.key.coverage.blended)
        .flat_map(|(index, (_, run))| run.instances.clone().map(move |place| (index, place)))
        .map(|(batch, place)| {
            let slot = visible[place as usize];
            let instance = BlendedInstance {
                batch,
                place,
                mirrors: mirrors(slot),
            };
            (depth(slot), instance)
        })
        .collect();
    blended.sort_by(|(a, _), (b, _)| b.total_cmp(a));
    blended.into_iter().map(|(_, instance)| instance).collect()
}

/// The instances the main pass draws, batch by batch, and what they were worked out from.
#[derive(Default)]
pub(super) struct Visible {
    /// Each batch's visible instances, in the batches' order.
    pub ranges: Vec<SeenRun>,
    /// The blended ones, in the order they are drawn.
    pub back_to_front: Vec<BlendedInstance>,
    /// Their records, in that order.
    pub instances: super::instances::InstanceRecords,
    pub count: usize,
    /// The view and the counts of slot writes and draw lists the list was made for.
    pub made_for: Option<([f32; 16], [f64; 3], u64, u64)>,
    /// Counts the times the list was worked out, for the draws made from it.
    pub version: u64,
}

impl PhongRenderer {
    /// Works out which instances of the draw list `camera` sees, where the view, a slot or
    /// the list changed since the last time.
    pub(super) fn cull(&mut self, camera: &Camera, aspect: f32) {
        let view_projection = camera.projection(aspect) * camera.view_rotation();
        let made_for = (
            view_projection.to_cols_array(),
            camera.eye.to_array(),
            self.stats.object_slots,
            self.stats.draw_lists,
        );
        if self.visible.made_for == Some(made_for) {
            return;
        }
        self.visible.made_for = Some(made_for);
        self.visible.version += 1;
        let frustum = Frustum::new(view_projection);
        let near_reach = camera.near_corner_distance(aspect);
        let objects = &self.objects;
        let sight = |slot| match frustum.sight(camera.eye, objects.sphere(slot), near_reach) {
            Sight::FromOutside if objects.mirrors(slot) => Sight::Closely,
            sight => sight,
        };
        let seen = sights(&self.draw_list.slots, &sight);
        let (visible, ranges) =
            seen_runs(self.draw_list.batches.iter(), &self.draw_list.slots, &seen);
        // How far along the view each bounding sphere's centre lies.
        let forward = (camera.target - camera.eye).normalize_or_zero();
        let depth = |slot| {
            objects
                .sphere(slot)
                .map_or(0.0, |(center, _)| (center - camera.eye).dot(forward))
        };
        self.visible.back_to_front =
            back_to_front(&self.draw_list.batches, &ranges, &visible, depth, |slot| {
                objects.mirrors(slot)
            });
        self.visible.ranges = ranges;
        self.visible.count = visible.len();
        let sent = self.visible.instances.update(
            &self.gpu,
            "visible instances",
            visible,
            self.objects.records(),
            &self.objects.changed,
        );
        self.stats.object_writes += sent.writes;
        self.stats.buffers += sent.buffers;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spheres_inside_touching_and_outside_the_view() {
        let camera = crate::ecs::components::Camera {
            eye: DVec3::ZERO,
            target: DVec3::NEG_Z,
            up: Vec3::Y,
            fov_y_degrees: 90.0,
            near: 0.1,
            far: 100.0,
        };
        let frustum = Frustum::new(camera.projection(1.0) * camera.view_rotation());
        // Straight ahead, and behind.
        assert!(frustum.holds(Vec3::new(0.0, 0.0, -10.0), 0.5));
        assert!(!frustum.holds(Vec3::new(0.0, 0.0, 10.0), 0.5));
        // A 90° view reaches x = ±10 at 10 ahead: a unit sphere centred 0.9 past the edge
        // still reaches in (0.9 / √2 from the plane), one 1.5 past does not.
        assert!(frustum.holds(Vec3::new(10.9, 0.0, -10.0), 1.0));
        assert!(!frustum.holds(Vec3::new(11.5, 0.0, -10.0), 1.0));
        // Past far, and straddling near.
        assert!(!frustum.holds(Vec3::new(0.0, 0.0, -102.0), 1.0));
        assert!(frustum.holds(Vec3::new(0.0, 0.0, 0.5), 1.0));
    }
}

//! Shadow maps against f64 shadow rays, pixel by pixel: which pixels each finds in shadow, and
//! how near each one's shadow edges lie to the other's.
//!
//! A pixel is classified where its light's direct share is worth telling apart (more than 12
//! levels over the three channels): it is shadowed where less than half of that share reaches
//! it. Both sides are drawn with one sample a pixel, at its centre, so a pixel's class is the
//! one of one point on each side.

mod common;

use common::{CUBE_ON_FLOOR_OBJ, QUAD_OBJ, folder_with, load};
use glam::DVec3;
use phong::ecs::components::Light;
use phong::reference::{ReferenceSettings, render_reference};
use phong::render::SceneRenderer;
use phong::report::unit_rgb;

/// Lit (false), shadowed (true), or too faintly lit by its light to tell (`None`), by pixel.
type Classes = Vec<Option<bool>>;

/// How the GPU's shadows agree with the reference's.
#[derive(Debug)]
struct Agreement {
    /// Pixels both sides classify.
    classified: usize,
    /// Of those, the share one side finds shadowed and the other lit.
    differ: f64,
    /// Shares of the reference's edge pixels with a GPU edge within 2 pixels, and the other
    /// way round.
    reference_edges_met: f64,
    gpu_edges_met: f64,
    /// Pixels the reference finds shadowed.
    shadowed: usize,
}

fn set_lights(renderer: &mut SceneRenderer, change: impl Fn(&mut Light)) {
    let mut lights = renderer.world.query::<&mut Light>();
    for mut light in lights.iter_mut(&mut renderer.world) {
        change(&mut light);
    }
}

/// The GPU's and the reference's images of the World as it stands, at one sample a pixel.
fn images(renderer: &mut SceneRenderer, (width, height): (u32, u32)) -> [Vec<[f64; 3]>; 2] {
    let gpu = unit_rgb(&renderer.render().unwrap());
    let settings = ReferenceSettings {
        width,
        height,
        samples_per_axis: 1,
    };
    [gpu, render_reference(&mut renderer.world, settings).pixels]
}

/// Each side's classes: the scene drawn with its shadows, without, and with its lights'
/// ambient terms alone.
fn classes(renderer: &mut SceneRenderer, size: (u32, u32)) -> [Classes; 2] {
    let shadowed = images(renderer, size);
    set_lights(renderer, |light| light.shadows = false);
    let unshadowed = images(renderer, size);
    set_lights(renderer, |light| {
        light.diffuse = glam::Vec3::ZERO;
        light.specular = glam::Vec3::ZERO;
    });
    let ambient = images(renderer, size);
    let classify = |side: usize| {
        let sum = |p: &[f64; 3]| p.iter().sum::<f64>();
        (shadowed[side]
            .iter()
            .zip(&unshadowed[side])
            .zip(&ambient[side]))
        .map(|((shadowed, unshadowed), ambient)| {
            let direct = sum(unshadowed) - sum(ambient);
            (direct > 12.0 / 255.0).then(|| sum(shadowed) - sum(ambient) < direct * 0.5)
        })
        .collect()
    };
    [classify(0), classify(1)]
}

/// The classified pixels with a 4-neighbour of the other class.
fn edges(classes: &Classes, (width, height): (u32, u32)) -> Vec<bool> {
    let (w, h) = (width as usize, height as usize);
    (0..w * h)
        .map(|i| {
            let (x, y) = (i % w, i / w);
            let Some(class) = classes[i] else {
                return false;
            };
            let neighbours = [
                (x > 0).then(|| i - 1),
                (x + 1 < w).then(|| i + 1),
                (y > 0).then(|| i - w),
                (y + 1 < h).then(|| i + w),
            ];
            neighbours
                .into_iter()
                .flatten()
                .any(|j| classes[j] == Some(!class))
        })
        .collect()
}

/// The share of `edges` with one of `others` within `reach` pixels (along each axis).
fn edges_met(edges: &[bool], others: &[bool], (width, height): (u32, u32), reach: i64) -> f64 {
    let (w, h) = (i64::from(width), i64::from(height));
    let at = |x: i64, y: i64| x >= 0 && y >= 0 && x < w && y < h && others[(y * w + x) as usize];
    let (mut total, mut met) = (0, 0);
    for (i, _) in edges.iter().enumerate().filter(|&(_, &edge)| edge) {
        let (x, y) = (i as i64 % w, i as i64 / w);
        total += 1;
        let near = (-reach..=reach).any(|dy| (-reach..=reach).any(|dx| at(x + dx, y + dy)));
        met += usize::from(near);
    }
    if total == 0 {
        1.0
    } else {
        met as f64 / total as f64
    }
}

fn agreement(renderer: &mut SceneRenderer, size: (u32, u32)) -> Agreement {
    let [gpu, truth] = classes(renderer, size);
    let both: Vec<(bool, bool)> = gpu
        .iter()
        .zip(&truth)
        .filter_map(|(g, t)| g.zip(*t))
        .collect();
    let differ = both.iter().filter(|(g, t)| g != t).count();
    let (gpu_edges, truth_edges) = (edges(&gpu, size), edges(&truth, size));
    Agreement {
        classified: both.len(),
        differ: differ as f64 / both.len().max(1) as f64,
        reference_edges_met: edges_met(&truth_edges, &gpu_edges, size, 2),
        gpu_edges_met: edges_met(&gpu_edges, &truth_edges, size, 2),
        shadowed: truth.iter().filter(|&&c| c == Some(true)).count(),
    }
}

/// `scene`'s agreement at `width`x`height`.
fn agreement_of(scene: &phong::assets::LoadedScene, size: (u32, u32)) -> Agreement {
    let mut renderer = common::renderer(scene, size.0, size.1, 1);
    let agreement = agreement(&mut renderer, size);
    eprintln!("{agreement:?}");
    agreement
}

/// A folder holding the RON `scene` as `scene.ron`, beside the `quad.obj` and `cube.obj` it
/// may name.
fn floor_and_cube(scene: &str) -> tempfile::TempDir {
    folder_with(&[
        ("quad.obj", QUAD_OBJ),
        ("cube.obj", CUBE_ON_FLOOR_OBJ),
        ("scene.ron", scene),
    ])
}

/// The agreement, at 320x240, of the scene in `dir`'s `scene.ron`.
fn agreement_in(dir: &tempfile::TempDir) -> Agreement {
    agreement_of(&load(&dir.path().join("scene.ron")), (320, 240))
}

impl Agreement {
    /// More than `shadowed` pixels in the rays' shadow, at most a share `differ` of the
    /// classified pixels classed otherwise, and 99 % of each side's edges met by the other's.
    fn assert_within(&self, shadowed: usize, differ: f64) {
        assert!(self.shadowed > shadowed, "{self:?}");
        assert!(self.differ <= differ, "{self:?}");
        assert!(self.reference_edges_met >= 0.99, "{self:?}");
        assert!(self.gpu_edges_met >= 0.99, "{self:?}");
    }
}

/// The conference room (McGuire's `conference.obj`, 27 MB, not in this repository: the test
/// reads it from `PHONG_CONFERENCE`) with its ceiling (group `mesh5`) left out, seen from
/// inside and lit by a slanting sun that casts shadows.
#[test]
#[ignore = "reads conference.obj from PHONG_CONFERENCE"]
fn the_conference_room_under_a_sun_is_shadowed_where_shadow_rays_find_it() {
    let model = std::env::var("PHONG_CONFERENCE").expect("PHONG_CONFERENCE names conference.obj");
    let text = std::fs::read_to_string(&model).unwrap();
    let mut in_ceiling = false;
    let without_ceiling: String = text
        .lines()
        .filter(|line| {
            if let Some(group) = line.strip_prefix("g ") {
                in_ceiling = group.trim() == "mesh5";
            }
            !(in_ceiling && line.starts_with("f "))
        })
        .flat_map(|line| [line, "\n"])
        .collect();
    let scene = "Scene(
        camera: (eye: (1500, 420, 500), target: (-400, 150, -700), fov_y: 60, near: 5, far: 5000),
        lights: [Directional(direction: (-0.5, -0.8, -0.6), ambient: (0.15, 0.15, 0.15), diffuse: (0.8, 0.8, 0.8), specular: (0.2, 0.2, 0.2), shadows: true)],
        objects: [(obj: \"room.obj\", material: Preset(\"pearl\"))])";
    let dir = folder_with(&[("room.obj", &without_ceiling), ("scene.ron", scene)]);
    let agreement = agreement_of(&load(&dir.path().join("scene.ron")), (800, 600));
    assert!(agreement.classified > 200_000, "{agreement:?}");
    agreement.assert_within(20_000, 0.01);
}

/// A floor 200 units across with two rows of posts 0.6 wide running away from the camera, lit
/// by a slanting sun: shadows from 2 to 100 units off, where one map over the floor would give
/// the shadows texels of 0.14 units, several pixels wide near the camera.
fn posts_under_a_sun() -> tempfile::TempDir {
    let posts: Vec<String> = (0..20)
        .map(|i| {
            let (x, z) = (
                if i % 2 == 0 { -2.5 } else { 2.5 },
                4.0 - 5.0 * f64::from(i / 2),
            );
            format!(
                "(obj: \"cube.obj\", transform: (translate: ({x}, 0, {z}), scale: (0.6, 2.5, 0.6)))"
            )
        })
        .collect();
    let scene = format!(
        "Scene(camera: (eye: (0, 1.6, 10), target: (0, 0.8, -10), fov_y: 60, near: 0.1, far: 400),
            lights: [Directional(direction: (1, -0.6, 0.5), ambient: (0.2, 0.2, 0.2), diffuse: (0.8, 0.8, 0.8), specular: (0, 0, 0), shadows: true)],
            objects: [
                (obj: \"quad.obj\", transform: (rotate: (axis: (1, 0, 0), degrees: -90), scale: 100)),
                {}])",
        posts.join(",\n")
    );
    floor_and_cube(&scene)
}

#[test]
fn cascades_give_near_and_far_shadows_the_edges_of_shadow_rays() {
    let agreement = agreement_in(&posts_under_a_sun());
    agreement.assert_within(2_000, 0.01);
}

fn layers_drawn(renderer: &SceneRenderer) -> u64 {
    renderer
        .world
        .resource::<phong::render::PhongRenderer>()
        .shadow_layers_drawn()
}

fn move_eye(renderer: &mut SceneRenderer, by: DVec3) {
    let mut cameras = renderer
        .world
        .query::<&mut phong::ecs::components::Camera>();
    for mut camera in cameras.iter_mut(&mut renderer.world) {
        camera.eye += by;
        camera.target += by;
    }
}

/// A cascade is drawn again only when its slice of the view outgrows it or shrinks well
/// inside it: a camera moving a few centimetres draws none again, one walking down the row
/// draws some again, and its shadows then still agree with shadow rays.
#[test]
fn cascades_are_kept_while_the_camera_moves_a_little_and_refitted_when_it_walks_on() {
    let dir = posts_under_a_sun();
    let scene = load(&dir.path().join("scene.ron"));
    let size = (320, 240);
    let mut renderer = common::renderer(&scene, size.0, size.1, 1);
    renderer.render().unwrap();
    assert_eq!(layers_drawn(&renderer), 4, "each cascade drawn once");
    for _ in 0..5 {
        move_eye(&mut renderer, DVec3::new(0.01, 0.0, -0.01));
        renderer.render().unwrap();
    }
    assert_eq!(layers_drawn(&renderer), 4, "no cascade drawn again");
    move_eye(&mut renderer, DVec3::new(0.0, 0.0, -20.0));
    renderer.render().unwrap();
    let drawn = layers_drawn(&renderer);
    assert!((5..=8).contains(&drawn), "{drawn} layers drawn in all");
    let agreement = agreement(&mut renderer, size);
    assert!(agreement.differ <= 0.01, "{agreement:?}");
    assert!(agreement.reference_edges_met >= 0.99, "{agreement:?}");
}

/// A spot of 55° over a small scene: its one layer narrowed to the scene, where its cone would
/// spread the map over an area many times the scene's (which puts 0.15 % of the pixels in the
/// wrong class, five times as many).
#[test]
fn a_wide_spot_over_a_small_scene_shadows_it_as_shadow_rays_do() {
    let scene = "Scene(camera: (eye: (0, 3, 4), target: (0, 0.3, 0), fov_y: 60),
        lights: [Spot(position: (5, 6, 2), direction: (-5, -6, -2), inner_degrees: 50, outer_degrees: 55, ambient: (0.2, 0.2, 0.2), specular: (0, 0, 0), shadows: true)],
        objects: [
            (obj: \"quad.obj\", transform: (rotate: (axis: (1, 0, 0), degrees: -90), scale: 2)),
            (obj: \"cube.obj\", transform: (rotate: (axis: (0, 1, 0), degrees: 30), scale: (0.5, 1.2, 0.3))),
            (obj: \"cube.obj\", transform: (translate: (-1, 0, 0.8), scale: (0.2, 0.5, 0.2)))])";
    let agreement = agreement_in(&floor_and_cube(scene));
    agreement.assert_within(800, 0.001);
}

/// The shadowed Cornell box, whose point light grazes the side walls: no acne where the walls
/// are lit (a GPU shadow the rays do not cast), no light under the boxes' edges (the reverse).
#[test]
fn the_shadowed_cornell_box_is_shadowed_where_shadow_rays_find_it() {
    let scene = load(&common::repo().join("scenes/shadowed_cornell_box.ron"));
    let agreement = agreement_of(&scene, (320, 240));
    agreement.assert_within(2_000, 0.01);
}

/// A box on a floor, seen from close by at its base corner, under a point light low beside it:
/// the shadow starts where the box meets the floor, with no lit line between them.
#[test]
fn a_box_corner_on_the_floor_lets_no_light_under_it() {
    let scene = "Scene(camera: (eye: (0.9, 0.35, 0.9), target: (0.45, 0, 0.45), fov_y: 60, near: 0.01),
        lights: [Point(position: (-1.5, 0.6, -1.0), ambient: (0.2, 0.2, 0.2), specular: (0, 0, 0), shadows: true, marker: false)],
        objects: [
            (obj: \"quad.obj\", transform: (rotate: (axis: (1, 0, 0), degrees: -90), scale: 3)),
            (obj: \"cube.obj\", transform: (scale: 0.8))])";
    let agreement = agreement_in(&floor_and_cube(scene));
    agreement.assert_within(5_000, 0.01);
}

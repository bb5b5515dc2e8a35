//! Rendering on the software adapter, checked against the Phong formula worked in f64, and the
//! built-in Cornell box checked by regions.

mod common;

use bevy_ecs::prelude::*;
use common::{
    QUAD_OBJ, assert_close, folder_with, inside_polygon, load, pixel, pixel_at, polygon_obj, render,
};
use glam::DVec3;
use phong::assets::source::builtin_scene_path;
use phong::render::{Gpu, Lighting, PhongRenderer, RenderSettings, SceneRenderer};

const ONE_LEVEL: f64 = 1.0 / 255.0;
const SIZE: u32 = 101;
const FOV_Y: f64 = 60.0;

struct Lit {
    ka: [f64; 3],
    kd: [f64; 3],
    ks: [f64; 3],
    shininess: f64,
    la: f64,
    ld: f64,
    ls: f64,
}

const QUAD_MATERIAL: Lit = Lit {
    ka: [0.2, 0.4, 0.6],
    kd: [0.5, 0.3, 0.2],
    ks: [0.3, 0.2, 0.1],
    shininess: 16.0,
    la: 0.5,
    ld: 0.6,
    ls: 0.5,
};

/// A scene of the unit quad with [`QUAD_MATERIAL`], one point light and a camera on the z axis.
fn quad_scene(eye_z: f64, light: [f64; 3], transform: &str, extra_light_fields: &str) -> String {
    format!(
        "Scene(
            camera: (eye: (0, 0, {eye_z}), target: (0, 0, 0), fov_y: {FOV_Y}),
            background: (0, 0, 0),
            lights: [{}],
            objects: [(obj: \"quad.obj\", transform: ({transform}), material: {})],
        )",
        quad_light(light, extra_light_fields),
        quad_material(),
    )
}

/// A point light at `at` in [`QUAD_MATERIAL`]'s light colours, with `extra_fields`.
fn quad_light(at: [f64; 3], extra_fields: &str) -> String {
    let (la, ld, ls) = (QUAD_MATERIAL.la, QUAD_MATERIAL.ld, QUAD_MATERIAL.ls);
    format!(
        "Point(position: {}, ambient: ({la}, {la}, {la}), diffuse: ({ld}, {ld}, {ld}), specular: ({ls}, {ls}, {ls}), {extra_fields})",
        tuple(at)
    )
}

/// [`QUAD_MATERIAL`] as the scene file writes it.
fn quad_material() -> String {
    let m = QUAD_MATERIAL;
    format!(
        "Inline(ambient: {}, diffuse: {}, specular: {}, shininess: {})",
        tuple(m.ka),
        tuple(m.kd),
        tuple(m.ks),
        m.shininess
    )
}

fn tuple([x, y, z]: [f64; 3]) -> String {
    format!("({x}, {y}, {z})")
}

fn render_quad_scene(scene: &str, msaa: u32) -> image::RgbaImage {
    let dir = folder_with(&[("quad.obj", QUAD_OBJ), ("scene.ron", scene)]);
    render(&load(&dir.path().join("scene.ron")), SIZE, SIZE, msaa)
}

/// The seed's Phong sum for one point light, in f64.
fn phong(m: &Lit, position: DVec3, normal: DVec3, eye: DVec3, light: DVec3) -> [f64; 3] {
    let n = normal.normalize();
    let l = (light - position).normalize();
    let v = (eye - position).normalize();
    let r = -l - 2.0 * n.dot(-l) * n;
    let diffuse = n.dot(l).max(0.0);
    let specular = r.dot(v).max(0.0).powf(m.shininess);
    [0, 1, 2].map(|c| m.la * m.ka[c] + m.ld * m.kd[c] * diffuse + m.ls * m.ks[c] * specular)
}

/// Where the ray through the centre of pixel (x, y) meets the plane z = 0, for a camera on the
/// z axis looking at the origin.
fn hit_on_quad_plane(eye_z: f64, x: u32, y: u32) -> DVec3 {
    let half = (FOV_Y.to_radians() / 2.0).tan();
    let ndc_x = 2.0 * (f64::from(x) + 0.5) / f64::from(SIZE) - 1.0;
    let ndc_y = 1.0 - 2.0 * (f64::from(y) + 0.5) / f64::from(SIZE);
    // Looking at the origin from +z, screen right is +x; from -z it is -x. The image is square.
    let right = eye_z.signum();
    let direction = DVec3::new(right * ndc_x * half, ndc_y * half, -eye_z.signum());
    let eye = DVec3::new(0.0, 0.0, eye_z);
    eye + direction * (-eye_z / direction.z)
}

#[test]
fn centre_pixel_is_ambient_plus_diffuse_plus_specular() {
    let image = render_quad_scene(&quad_scene(2.0, [0.0, 0.0, 1.0], "", "marker: false"), 1);
    let m = QUAD_MATERIAL;
    let expected = [0, 1, 2].map(|c| m.la * m.ka[c] + m.ld * m.kd[c] + m.ls * m.ks[c]);
    assert_close(
        pixel(&image, SIZE / 2, SIZE / 2),
        expected,
        ONE_LEVEL,
        "centre",
    );
}

#[test]
fn off_axis_pixels_match_the_formula_for_their_n_l_and_v() {
    let eye_z = 2.0;
    let light = DVec3::new(0.4, -0.3, 0.8);
    let image = render_quad_scene(&quad_scene(eye_z, light.to_array(), "", "marker: false"), 1);
    for (x, y) in [(30, 30), (70, 40), (45, 65), (62, 62), (50, 20)] {
        let hit = hit_on_quad_plane(eye_z, x, y);
        assert!(
            hit.x.abs() < 1.0 && hit.y.abs() < 1.0,
            "pixel ({x}, {y}) is off the quad"
        );
        let expected = phong(
            &QUAD_MATERIAL,
            hit,
            DVec3::Z,
            DVec3::new(0.0, 0.0, eye_z),
            light,
        );
        assert_close(
            pixel(&image, x, y),
            expected,
            ONE_LEVEL,
            &format!("pixel ({x}, {y}) at {hit}"),
        );
    }
}

#[test]
fn back_faces_are_lit_with_the_normal_turned_toward_the_viewer() {
    // Camera and light behind the quad: lit exactly as the front is from the front.
    let image = render_quad_scene(&quad_scene(-2.0, [0.0, 0.0, -1.0], "", "marker: false"), 1);
    let m = QUAD_MATERIAL;
    let full = [0, 1, 2].map(|c| m.la * m.ka[c] + m.ld * m.kd[c] + m.ls * m.ks[c]);
    assert_close(
        pixel(&image, SIZE / 2, SIZE / 2),
        full,
        ONE_LEVEL,
        "back face, light behind",
    );
    // Camera behind, light in front: the turned normal faces away from the light, ambient only.
    let image = render_quad_scene(&quad_scene(-2.0, [0.0, 0.0, 1.0], "", "marker: false"), 1);
    let ambient = [0, 1, 2].map(|c| m.la * m.ka[c]);
    assert_close(
        pixel(&image, SIZE / 2, SIZE / 2),
        ambient,
        ONE_LEVEL,
        "back face, light in front",
    );
}

#[test]
fn mirroring_keeps_the_front_face_lit_as_front() {
    let image = render_quad_scene(
        &quad_scene(2.0, [0.0, 0.0, 1.0], "scale: (-1, 1, 1)", "marker: false"),
        1,
    );
    let m = QUAD_MATERIAL;
    let full = [0, 1, 2].map(|c| m.la * m.ka[c] + m.ld * m.kd[c] + m.ls * m.ks[c]);
    assert_close(
        pixel(&image, SIZE / 2, SIZE / 2),
        full,
        ONE_LEVEL,
        "mirrored quad",
    );
}

#[test]
fn non_uniform_scale_and_rotation_light_through_the_normal_matrix() {
    // The quad turned 30 degrees about y and stretched along x: still a plane through the
    // origin, whose normal is the rotated z axis.
    let eye_z = 2.0;
    let light = DVec3::new(0.0, 0.0, 1.0);
    let transform = "rotate: (axis: (0, 1, 0), degrees: 30), scale: (3, 1, 0.5)";
    let image = render_quad_scene(
        &quad_scene(eye_z, light.to_array(), transform, "marker: false"),
        1,
    );
    let normal = DVec3::new(30f64.to_radians().sin(), 0.0, 30f64.to_radians().cos());
    let eye = DVec3::new(0.0, 0.0, eye_z);
    for (x, y) in [(50, 50), (40, 60), (60, 35)] {
        let ray = hit_on_quad_plane(eye_z, x, y) - eye;
        let hit = eye + ray * (-(eye.dot(normal)) / ray.dot(normal));
        let expected = phong(&QUAD_MATERIAL, hit, normal, eye, light);
        assert_close(
            pixel(&image, x, y),
            expected,
            ONE_LEVEL,
            &format!("pixel ({x}, {y})"),
        );
    }
}

#[test]
fn a_tilted_face_stretched_unevenly_lights_through_the_inverse_transpose_at_any_scale() {
    // A quad in the plane z = x / 2, stretched by (3, 1, 0.5): the world plane z = x / 12, whose
    // normal the model matrix itself would turn the wrong way (towards (-3, 0, 1)). The normal
    // matrix is made on the GPU from the model's cofactors, products of two scales; the scene
    // scaled whole by 1e-12 and 1e12, camera and light with it, lights the same.
    const TILTED_QUAD_OBJ: &str = "v -1 -1 -0.5\nv 1 -1 0.5\nv 1 1 0.5\nv -1 1 -0.5\nf 1 2 3 4\n";
    let light = DVec3::new(0.5, 0.3, 1.0);
    let scene = |s: f64| {
        format!(
            "Scene(camera: (eye: (0, 0, {}), target: (0, 0, 0), fov_y: {FOV_Y}, near: {}, far: {}),
                lights: [{}],
                objects: [(obj: \"quad.obj\", transform: (scale: ({}, {s}, {})), material: {})])",
            2.0 * s,
            0.1 * s,
            10.0 * s,
            quad_light((light * s).to_array(), "marker: false"),
            3.0 * s,
            0.5 * s,
            quad_material(),
        )
    };
    let normal = DVec3::new(-1.0 / 12.0, 0.0, 1.0);
    let eye = DVec3::new(0.0, 0.0, 2.0);
    for s in [1.0, 1e-12, 1e12] {
        let dir = folder_with(&[("quad.obj", TILTED_QUAD_OBJ), ("scene.ron", &scene(s))]);
        let image = render(&load(&dir.path().join("scene.ron")), SIZE, SIZE, 1);
        for (x, y) in [(50, 50), (38, 56), (63, 44)] {
            let ray = hit_on_quad_plane(eye.z, x, y) - eye;
            let hit = eye + ray * (-(eye.dot(normal)) / ray.dot(normal));
            assert_close(
                pixel(&image, x, y),
                phong(&QUAD_MATERIAL, hit, normal, eye, light),
                ONE_LEVEL,
                &format!("scale {s}, pixel ({x}, {y})"),
            );
        }
    }
}

#[test]
fn msaa_4_gives_the_same_interior_colour() {
    let scene = quad_scene(2.0, [0.0, 0.0, 1.0], "", "marker: false");
    let one = render_quad_scene(&scene, 1);
    let four = render_quad_scene(&scene, 4);
    assert_close(
        pixel(&four, 50, 50),
        pixel(&one, 50, 50),
        ONE_LEVEL,
        "centre at 4x",
    );
}

#[test]
fn the_light_marker_is_drawn_unlit_in_the_light_colour() {
    let scene = quad_scene(2.0, [0.0, 0.0, 1.0], "", "marker: true");
    let image = render_quad_scene(&scene, 1);
    // The marker sits between camera and quad; the light's brightest term is its diffuse 0.6
    // against specular 0.5.
    assert_close(pixel(&image, 50, 50), [0.6; 3], ONE_LEVEL, "marker");
}

#[test]
fn concave_faces_and_a_ring_face_cover_exactly_their_outline() {
    // Drawn in the ambient colour alone, the image is the polygon's coverage: compared pixel by
    // pixel with an even-odd test on the outline, off its edges.
    let circle = |radius: f64, k: usize, n: usize| {
        let angle = k as f64 * std::f64::consts::TAU / n as f64;
        [radius * angle.cos(), radius * angle.sin()]
    };
    let u_shape = vec![
        [-0.2, 0.6],
        [-0.6, 0.6],
        [-0.6, -0.6],
        [0.6, -0.6],
        [0.6, 0.6],
        [0.2, 0.6],
        [0.2, -0.2],
        [-0.2, -0.2],
    ];
    let mut ring: Vec<[f64; 2]> = (0..=32).map(|k| circle(0.7, k % 32, 32)).collect();
    ring.extend((0..=32).map(|k| circle(0.35, (32 - k) % 32, 32)));
    for (what, outline) in [("U", u_shape), ("ring", ring)] {
        let obj = polygon_obj(&outline);
        let scene = format!(
            "Scene(camera: (eye: (0, 0, 2), target: (0, 0, 0), fov_y: {FOV_Y}), background: (0, 0, 0),
                lights: [Point(position: (0, 0, 1), ambient: (1, 1, 1), diffuse: (0, 0, 0), specular: (0, 0, 0), marker: false)],
                objects: [(obj: \"face.obj\", material: Inline(ambient: (0.8, 0.6, 0.4), diffuse: (0, 0, 0), specular: (0, 0, 0)))])"
        );
        let dir = folder_with(&[("face.obj", &obj), ("scene.ron", &scene)]);
        let image = render(&load(&dir.path().join("scene.ron")), SIZE, SIZE, 1);
        let pixel_size = 2.0 * 2.0 * (FOV_Y.to_radians() / 2.0).tan() / f64::from(SIZE);
        let (mut checked, mut inside_count) = (0, 0);
        for y in 0..SIZE {
            for x in 0..SIZE {
                let hit = hit_on_quad_plane(2.0, x, y);
                let (inside, nearest) = inside_polygon(&outline, [hit.x, hit.y]);
                if nearest < 1.5 * pixel_size {
                    continue;
                }
                let expected = if inside { [0.8, 0.6, 0.4] } else { [0.0; 3] };
                assert_close(
                    pixel(&image, x, y),
                    expected,
                    ONE_LEVEL,
                    &format!("{what} at ({x}, {y})"),
                );
                checked += 1;
                inside_count += usize::from(inside);
            }
        }
        assert!(
            checked > 8000 && inside_count > 1500,
            "{what}: {checked} pixels checked, {inside_count} inside"
        );
    }
}

#[test]
fn vertex_colours_multiply_ambient_and_diffuse_interpolated_across_the_face() {
    // Red on the left corners, blue on the right: along x the colour is (1 - t, 0, t) on both
    // triangles, so each pixel is Ka * La * colour + Kd * Ld * (N·L) * colour, worked here.
    let obj = "v -1 -1 0 1 0 0\nv 1 -1 0 0 0 1\nv 1 1 0 0 0 1\nv -1 1 0 1 0 0\nf 1 2 3 4\n";
    let scene = format!(
        "Scene(camera: (eye: (0, 0, 2), target: (0, 0, 0), fov_y: {FOV_Y}), background: (0, 0, 0),
            lights: [Point(position: (0, 0, 1), ambient: (0.5, 0.5, 0.5), diffuse: (0.4, 0.4, 0.4), specular: (1, 1, 1), marker: false)],
            objects: [(obj: \"face.obj\", material: Inline(ambient: (0.8, 0.8, 0.8), diffuse: (1, 0.5, 1), specular: (0, 0, 0)))])"
    );
    let dir = folder_with(&[("face.obj", obj), ("scene.ron", &scene)]);
    let loaded = load(&dir.path().join("scene.ron"));
    for lighting in [Lighting::PerFragment, Lighting::PerVertex] {
        let settings = RenderSettings {
            lighting,
            ..RenderSettings::sized(SIZE, SIZE, 1)
        };
        let mut renderer = SceneRenderer::new(Gpu::headless().unwrap(), &loaded, settings).unwrap();
        let image = renderer.render().unwrap();
        let phong = renderer.world.resource::<PhongRenderer>();
        assert!(phong.has_color_resources());
        assert_eq!(phong.pipeline_count(), 1, "the coloured pipeline alone");
        for (x, y) in [(50, 50), (20, 50), (80, 30), (35, 70), (65, 60)] {
            let hit = hit_on_quad_plane(2.0, x, y);
            let t = (hit.x + 1.0) / 2.0;
            let color = [1.0 - t, 0.0, t];
            // Per vertex, N·L is the corners' (each 1/√3 off the light's axis), interpolated.
            let n_l = match lighting {
                Lighting::PerFragment => (DVec3::new(0.0, 0.0, 1.0) - hit).normalize().z,
                Lighting::PerVertex => 1.0 / 3f64.sqrt(),
            };
            let kd = [1.0, 0.5, 1.0];
            let expected = [0, 1, 2].map(|c| (0.8 * 0.5 + kd[c] * 0.4 * n_l) * color[c]);
            assert_close(
                pixel(&image, x, y),
                expected,
                ONE_LEVEL,
                &format!("{lighting:?} ({x}, {y})"),
            );
        }
    }
}

/// Where `p` lands on the screen of a [`SIZE`]² image from (0, 0, `eye_z`) looking at the
/// origin, in pixels from the top left corner (pixel (x, y) covers x..x+1, y..y+1).
fn on_screen(eye_z: f64, p: DVec3) -> (f64, f64) {
    let half = (FOV_Y.to_radians() / 2.0).tan();
    let ndc = |c: f64| c / ((eye_z - p.z) * half);
    let size = f64::from(SIZE);
    ((ndc(p.x) + 1.0) / 2.0 * size, (1.0 - ndc(p.y)) / 2.0 * size)
}

#[test]
fn segments_and_points_are_drawn_unlit_where_they_project_hidden_behind_nearer_faces() {
    // `l` and `p` elements in their material's diffuse colour whatever the light, a coloured
    // point and segment in their vertex colour; a black quad nearer the eye hides the segment
    // where it crosses it. Checked against the projection worked here: in each column the
    // segment crosses, the pixel whose centre lies nearest it; a point, the pixels whose centres
    // lie inside its 3-pixel square.
    let plain = "v -0.8 0.3 0\nv 0.8 0.55 0\nv -0.5 -0.5 0\nv 0.35 -0.6 0\nl 1 2\np 3 4\n";
    let tinted = "v 0 -0.25 0 1 0.5 0.25\nv -0.6 -0.8 0 1 0 0\nv 0.6 -0.8 0 1 0 0\np 1\nl 2 3\n";
    let cover = "v 0.2 0.2 0.2\nv 0.5 0.2 0.2\nv 0.5 0.8 0.2\nv 0.2 0.8 0.2\nf 1 2 3 4\n";
    let scene = format!(
        "Scene(camera: (eye: (0, 0, 2), target: (0, 0, 0), fov_y: {FOV_Y}), background: (0.1, 0.1, 0.1),
            lights: [Point(position: (0, 0, 1), ambient: (0.5, 0.5, 0.5), diffuse: (0.3, 0.3, 0.3), specular: (1, 1, 1), marker: false)],
            objects: [
                (obj: \"plain.obj\", material: Inline(ambient: (0.3, 0.3, 0.3), diffuse: (0.8, 0.6, 0.4), specular: (1, 1, 1))),
                (obj: \"tinted.obj\", material: Inline(ambient: (0, 0, 0), diffuse: (1, 1, 1), specular: (0, 0, 0))),
                (obj: \"cover.obj\", material: Inline(ambient: (0, 0, 0), diffuse: (0, 0, 0), specular: (0, 0, 0))),
            ])"
    );
    let dir = folder_with(&[
        ("plain.obj", plain),
        ("tinted.obj", tinted),
        ("cover.obj", cover),
        ("scene.ron", &scene),
    ]);
    let mut renderer = common::renderer(&load(&dir.path().join("scene.ron")), SIZE, SIZE, 1);
    let image = renderer.render().unwrap();
    assert_eq!(
        renderer.world.resource::<PhongRenderer>().pipeline_count(),
        5,
        "the quad's, and segments and points each with and without vertex colours"
    );
    let background = [0.1; 3];
    let kd = [0.8, 0.6, 0.4];
    let at = |x: f64, y: f64, z: f64| on_screen(2.0, DVec3::new(x, y, z));
    // Each segment: its ends on screen, its colour, and whether it passes behind the quad,
    // which spans these columns.
    let (cover_left, cover_right) = (at(0.2, 0.5, 0.2).0, at(0.5, 0.5, 0.2).0);
    let segments = [
        (at(-0.8, 0.3, 0.0), at(0.8, 0.55, 0.0), kd, true),
        (
            at(-0.6, -0.8, 0.0),
            at(0.6, -0.8, 0.0),
            [1.0, 0.0, 0.0],
            false,
        ),
    ];
    let (mut columns_checked, mut columns_hidden) = (0, 0);
    for ((x0, y0), (x1, y1), color, behind) in segments {
        for x in (x0 + 2.0) as u32..(x1 - 2.0) as u32 {
            let centre = f64::from(x) + 0.5;
            let y = y0 + (centre - x0) / (x1 - x0) * (y1 - y0);
            if (y - y.round()).abs() < 0.1 {
                continue; // between two rows: either may be drawn
            }
            let hidden = behind && centre > cover_left + 1.0 && centre < cover_right - 1.0;
            let near = (centre - cover_left).abs() < 1.0 || (centre - cover_right).abs() < 1.0;
            if behind && near {
                continue;
            }
            let expected = if hidden { [0.0; 3] } else { color };
            let what = format!("segment to ({x1:.1}, {y1:.1}) at column {x}");
            assert_close(pixel(&image, x, y as u32), expected, ONE_LEVEL, &what);
            columns_checked += 1;
            columns_hidden += usize::from(hidden);
        }
    }
    assert!(
        columns_checked > 80 && columns_hidden > 5,
        "{columns_checked} columns checked, {columns_hidden} hidden"
    );
    let points = [
        (at(-0.5, -0.5, 0.0), kd),
        (at(0.35, -0.6, 0.0), kd),
        (at(0.0, -0.25, 0.0), [1.0, 0.5, 0.25]),
    ];
    for ((sx, sy), color) in points {
        let mut inside = 0;
        for y in sy as u32 - 4..sy as u32 + 5 {
            for x in sx as u32 - 4..sx as u32 + 5 {
                let reach = (f64::from(x) + 0.5 - sx)
                    .abs()
                    .max((f64::from(y) + 0.5 - sy).abs());
                let expected = if reach < 1.25 {
                    inside += 1;
                    color
                } else if reach > 1.75 {
                    background
                } else {
                    continue;
                };
                let what = format!("point at ({sx:.1}, {sy:.1}), pixel ({x}, {y})");
                assert_close(pixel(&image, x, y), expected, ONE_LEVEL, &what);
            }
        }
        assert!(
            inside >= 4,
            "{inside} pixels inside the point at ({sx:.1}, {sy:.1})"
        );
    }
}

#[test]
fn a_replaced_texture_is_streamed_over_frames_the_old_one_drawn_until_the_new_one_is_whole() {
    use phong::core::texture::TextureImage;
    use phong::ecs::components::Textures;
    use std::sync::Arc;
    // A hot reload hands the World a new image at the old one's place. Of the same size, it is
    // written a share at a time, and every frame until it is whole draws the old one; of
    // another size, it is another texture, written whole at once.
    let dir = folder_with(&[
        ("quad.obj", MAPPED_QUAD_OBJ),
        ("quad.mtl", "newmtl m\nKa 1 1 1\nKd 1 1 1\nmap_Kd tex.png\n"),
        (
            "scene.ron",
            "Scene(camera: (eye: (0, 0, 2), target: (0, 0, 0)),
                lights: [Point(position: (0, 0, 1), marker: false)], objects: [(obj: \"quad.obj\")])",
        ),
    ]);
    image::RgbaImage::from_pixel(2, 2, image::Rgba([255; 4]))
        .save(dir.path().join("tex.png"))
        .unwrap();
    let scene = load(&dir.path().join("scene.ron"));
    let side = 256;
    let solid = |rgb: [u8; 3]| {
        let texel = [rgb[0], rgb[1], rgb[2], 255];
        Arc::new(TextureImage::new(
            side,
            side,
            texel.repeat((side * side) as usize),
        ))
    };
    let place = |r: &mut SceneRenderer, image| r.world.resource_mut::<Textures>().0[0] = image;
    let (old, new) = (solid([200, 100, 50]), solid([10, 20, 30]));
    let settings = RenderSettings::sized(32, 32, 1);
    let drawn_with = |image: &Arc<TextureImage>| {
        let mut fresh = SceneRenderer::new(Gpu::headless().unwrap(), &scene, settings).unwrap();
        place(&mut fresh, image.clone());
        fresh.render().unwrap()
    };
    let (showing_old, showing_new) = (drawn_with(&old), drawn_with(&new));
    assert!(showing_old != showing_new);

    let mut renderer = SceneRenderer::new(Gpu::headless().unwrap(), &scene, settings).unwrap();
    let share = 64 << 10;
    renderer
        .world
        .resource_mut::<PhongRenderer>()
        .set_stream_share(share);
    place(&mut renderer, old.clone());
    assert!(
        renderer.render().unwrap() == showing_old,
        "another size: drawn at once"
    );
    place(&mut renderer, new.clone());
    let mut frames_showing_old = 0;
    loop {
        let frame = renderer.render().unwrap();
        if frame != showing_old {
            assert!(
                frame == showing_new,
                "frame {frames_showing_old}: neither image"
            );
            break;
        }
        frames_showing_old += 1;
        let pending = renderer.world.resource::<PhongRenderer>().uploads_pending();
        assert!(
            pending && frames_showing_old < 100,
            "the old image drawn with nothing to wait for"
        );
    }
    // Every level, 4 bytes a texel: 256² and a third more.
    let bytes: u64 = (0..9).map(|level| 4 * (256u64 >> level).pow(2)).sum();
    assert!(
        frames_showing_old >= bytes.div_ceil(share),
        "{frames_showing_old} frames for {bytes} bytes at {share} a frame"
    );
    assert!(!renderer.world.resource::<PhongRenderer>().uploads_pending());
}

#[test]
fn a_singular_transform_skips_the_part_and_the_rest_still_draws() {
    // The quad lies in z = 0, so scaling z to 0 leaves it covering the centre: were it drawn,
    // the centre would be ruby, not the green quad behind it.
    let dir = folder_with(&[
        ("quad.obj", QUAD_OBJ),
        (
            "scene.ron",
            "Scene(camera: (eye: (0, 0, 2), target: (0, 0, 0)), background: (0.2, 0.2, 0.2),
                lights: [Point(position: (0, 0, 1), marker: false)],
                objects: [
                    (name: \"flat\", obj: \"quad.obj\", transform: (scale: (1, 1, 0)), material: Preset(\"ruby\")),
                    (name: \"ok\", obj: \"quad.obj\", transform: (translate: (0, 0, -5), scale: (10, 10, 1)), material: Inline(diffuse: (0, 1, 0))),
                ])",
        ),
    ]);
    let image = render(&load(&dir.path().join("scene.ron")), 64, 64, 1);
    let centre = pixel(&image, 32, 32);
    assert!(
        centre[1] > 0.05 && centre[0] < ONE_LEVEL,
        "the far quad shows: {centre:?}"
    );
}

#[test]
fn a_diffuse_texture_multiplies_ambient_and_diffuse() {
    // 4x4 texture: red, green, blue, white quadrants (top left, top right, bottom left,
    // bottom right as seen from the front with OBJ's v up).
    let mut texture = image::RgbaImage::new(4, 4);
    for (x, y, p) in texture.enumerate_pixels_mut() {
        *p = match (x < 2, y < 2) {
            (true, true) => image::Rgba([200, 0, 0, 255]),
            (false, true) => image::Rgba([0, 200, 0, 255]),
            (true, false) => image::Rgba([0, 0, 200, 255]),
            (false, false) => image::Rgba([200, 200, 200, 255]),
        };
    }
    let dir = folder_with(&[
        ("quad.obj", QUAD_OBJ),
        (
            "scene.ron",
            "Scene(camera: (eye: (0, 0, 2), target: (0, 0, 0), fov_y: 60),
                lights: [Point(position: (0, 0, 50), ambient: (0.2, 0.2, 0.2), diffuse: (0.6, 0.6, 0.6), specular: (0, 0, 0), marker: false)],
                objects: [(obj: \"quad.obj\", material: Inline(ambient: (1, 1, 1), diffuse: (1, 1, 1), texture: \"checker.png\"))])",
        ),
    ]);
    texture.save(dir.path().join("checker.png")).unwrap();
    let image = render(&load(&dir.path().join("scene.ron")), SIZE, SIZE, 1);
    let lit = 0.2 + 0.6; // the light is far along the normal: N·L is 1 to within 1e-4
    let level = 200.0 / 255.0 * lit;
    assert_close(
        pixel(&image, 38, 38),
        [level, 0.0, 0.0],
        2.0 * ONE_LEVEL,
        "top left",
    );
    assert_close(
        pixel(&image, 62, 38),
        [0.0, level, 0.0],
        2.0 * ONE_LEVEL,
        "top right",
    );
    assert_close(
        pixel(&image, 38, 62),
        [0.0, 0.0, level],
        2.0 * ONE_LEVEL,
        "bottom left",
    );
    assert_close(
        pixel(&image, 62, 62),
        [level; 3],
        2.0 * ONE_LEVEL,
        "bottom right",
    );
}

/// The unit quad with UVs, using material `m` of `quad.mtl`.
const MAPPED_QUAD_OBJ: &str = "mtllib quad.mtl
v -1 -1 0\nv 1 -1 0\nv 1 1 0\nv -1 1 0
vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1
usemtl m
f 1/1 2/2 3/3 4/4
";

/// 4x4 quadrants: red, green, blue, grey (top left, top right, bottom left, bottom right).
fn quadrants() -> image::RgbaImage {
    image::RgbaImage::from_fn(4, 4, |x, y| match (x < 2, y < 2) {
        (true, true) => image::Rgba([200, 0, 0, 255]),
        (false, true) => image::Rgba([0, 200, 0, 255]),
        (true, false) => image::Rgba([0, 0, 200, 255]),
        (false, false) => image::Rgba([128, 128, 128, 255]),
    })
}

/// The quad of `mtl`, lit by one light of the given intensities, in `color` mode, with the
/// quadrants saved as `map.png`.
fn render_mapped_quad(mtl: &str, light: &str, color: &str) -> image::RgbaImage {
    let scene = format!(
        "Scene(camera: (eye: (0, 0, 2), target: (0, 0, 0), fov_y: 60), background: (0, 0, 0), color: {color},
            lights: [Point(position: (0, 0, 50), {light}, marker: false)],
            objects: [(obj: \"quad.obj\")])"
    );
    let dir = folder_with(&[
        ("quad.obj", MAPPED_QUAD_OBJ),
        ("quad.mtl", mtl),
        ("scene.ron", &scene),
    ]);
    quadrants().save(dir.path().join("map.png")).unwrap();
    render(&load(&dir.path().join("scene.ron")), SIZE, SIZE, 1)
}

#[test]
fn an_emission_map_multiplies_the_emission() {
    let image = render_mapped_quad(
        "newmtl m\nKa 0 0 0\nKd 0 0 0\nKe 1 0.5 1\nmap_Ke map.png\n",
        "ambient: (0, 0, 0), diffuse: (0, 0, 0), specular: (0, 0, 0)",
        "Direct",
    );
    let level = 200.0 / 255.0;
    let grey = 128.0 / 255.0;
    for ((x, y), expected) in [
        ((38, 38), [level, 0.0, 0.0]),
        ((62, 38), [0.0, level * 0.5, 0.0]),
        ((38, 62), [0.0, 0.0, level]),
        ((62, 62), [grey, grey * 0.5, grey]),
    ] {
        assert_close(
            pixel(&image, x, y),
            expected,
            2.0 * ONE_LEVEL,
            &format!("({x}, {y})"),
        );
    }
}

#[test]
fn a_specular_map_multiplies_ks_and_is_read_as_strengths_not_srgb_colour() {
    // Ns 0.0001: the highlight term is 1 to within 0.0002 wherever R·V > 0, as it is over the
    // whole quad, so the pixel is Ls * Ks * the map's value. (Ns 0 itself means no highlight.)
    let image = render_mapped_quad(
        "newmtl m\nKa 0 0 0\nKd 0 0 0\nKs 1 1 1\nNs 0.0001\nmap_Ks map.png\n",
        "ambient: (0, 0, 0), diffuse: (0, 0, 0), specular: (1, 1, 1)",
        "Srgb",
    );
    // In Srgb mode the output is encoded: a strength of 128/255 shows as encode(128/255), where
    // a map misread as an sRGB colour would show 128/255 itself.
    let strength = |v: f64| srgb_encode(v / 255.0);
    for ((x, y), expected) in [
        ((38, 38), [strength(200.0), 0.0, 0.0]),
        ((62, 62), [strength(128.0); 3]),
    ] {
        assert_close(
            pixel(&image, x, y),
            expected,
            2.0 * ONE_LEVEL,
            &format!("({x}, {y})"),
        );
    }
}

#[test]
fn a_minified_texture_shows_the_mean_of_what_each_pixel_covers() {
    // A 256x256 checkerboard of single black and white texels, on a quad about 32 pixels
    // across: some 8 texels a pixel, where one sample per pixel would alias.
    let texture = image::RgbaImage::from_fn(256, 256, |x, y| {
        if (x + y) % 2 == 0 {
            image::Rgba([0, 0, 0, 255])
        } else {
            image::Rgba([255, 255, 255, 255])
        }
    });
    let dir = folder_with(&[
        ("quad.obj", QUAD_OBJ),
        (
            "scene.ron",
            "Scene(camera: (eye: (0, 0, 5.5), target: (0, 0, 0), fov_y: 60), background: (0, 0, 1),
                lights: [Point(position: (0, 0, 50), ambient: (1, 1, 1), diffuse: (0, 0, 0), specular: (0, 0, 0), marker: false)],
                objects: [(obj: \"quad.obj\", material: Inline(ambient: (1, 1, 1), texture: \"checker.png\"))])",
        ),
    ]);
    texture.save(dir.path().join("checker.png")).unwrap();
    let image = render(&load(&dir.path().join("scene.ron")), SIZE, SIZE, 1);
    let quad: Vec<[f64; 3]> = (38..=62)
        .flat_map(|y| (38..=62).map(move |x| (x, y)))
        .map(|(x, y)| pixel(&image, x, y))
        .collect();
    assert!(
        quad.iter().all(|p| p[2] < 0.9),
        "the test pixels are on the quad"
    );
    for p in quad {
        assert_close(
            p,
            [0.5; 3],
            2.0 * ONE_LEVEL,
            "a minified checker is its mean",
        );
    }
}

#[test]
fn a_part_between_a_light_and_a_surface_leaves_it_the_ambient_term_for_every_kind_of_light() {
    // The floor quad at z = 0, and a small quad at z = 0.5 above its middle; every light is
    // up and to the right, so the small quad's shadow falls left of it, where the camera (on
    // the z axis) sees the floor.
    let (la, ld, ka, kd) = (0.2, 0.8, 0.5, 0.9);
    let scene = |light: &str| {
        format!(
            "Scene(camera: (eye: (0, 0, 3), target: (0, 0, 0), fov_y: {FOV_Y}), background: (0, 0, 0),
                lights: [{light}],
                objects: [
                    (obj: \"quad.obj\", material: Inline(ambient: ({ka}, {ka}, {ka}), diffuse: ({kd}, {kd}, {kd}))),
                    (obj: \"quad.obj\", transform: (translate: (0, 0, 0.5), scale: 0.3),
                     material: Inline(ambient: (0, 0, 1), diffuse: (0, 0, 1))),
                ])"
        )
    };
    let light_at = DVec3::new(1.0, 0.0, 1.0);
    let intensities =
        format!("ambient: ({la}, {la}, {la}), diffuse: ({ld}, {ld}, {ld}), specular: (0, 0, 0)");
    let lights = [
        (
            format!("Directional(direction: (-1, 0, -1), {intensities}, shadows: true)"),
            None,
        ),
        (
            format!("Point(position: (1, 0, 1), {intensities}, marker: false, shadows: true)"),
            Some(light_at),
        ),
        (
            format!(
                "Spot(position: (1, 0, 1), direction: (-0.6, 0, -1), inner_degrees: 70, outer_degrees: 80, {intensities}, marker: false, shadows: true)"
            ),
            Some(light_at),
        ),
    ];
    let column_at = |world_x: f64| {
        (0..SIZE)
            .min_by(|&a, &b| {
                let off = |x| (hit_on_quad_plane(3.0, x, SIZE / 2).x - world_x).abs();
                off(a).total_cmp(&off(b))
            })
            .unwrap()
    };
    for (light, position) in lights {
        let image = render_quad_scene(&scene(&light), 1);
        // Well inside the shadow and well outside it: PCF softens a few map texels at its edge
        // (the directional light's falls at -0.8).
        for (world_x, shadowed) in [(-0.6, true), (-0.7, true), (0.6, false), (0.85, false)] {
            let x = column_at(world_x);
            let hit = hit_on_quad_plane(3.0, x, SIZE / 2);
            let to_light = position
                .map_or(DVec3::new(1.0, 0.0, 1.0), |p| p - hit)
                .normalize();
            let direct = if shadowed { 0.0 } else { ld * kd * to_light.z };
            let expected = [la * ka + direct; 3];
            assert_close(
                pixel(&image, x, SIZE / 2),
                expected,
                2.0 * ONE_LEVEL,
                &format!("{light}: floor at x {world_x}"),
            );
        }
    }
}

#[test]
fn anisotropic_filtering_is_on_by_default_and_keeps_a_grazing_texture_sharp() {
    // Stripes across a floor seen at a grazing angle: one pixel spans many texels along the
    // view and few across it. Isotropic filtering takes the level of detail of the long side
    // and greys the stripes out; anisotropic keeps them.
    let texture = image::RgbaImage::from_fn(256, 256, |x, _| {
        if (x / 4) % 2 == 0 {
            image::Rgba([0, 0, 0, 255])
        } else {
            image::Rgba([255, 255, 255, 255])
        }
    });
    let dir = folder_with(&[
        ("quad.obj", QUAD_OBJ),
        (
            "scene.ron",
            "Scene(camera: (eye: (0, 0.08, 1.2), target: (0, 0, -1)), background: (0, 0, 1),
                lights: [Point(position: (0, 0, 50), ambient: (1, 1, 1), diffuse: (0, 0, 0), specular: (0, 0, 0), marker: false)],
                objects: [(obj: \"quad.obj\", transform: (rotate: (axis: (1, 0, 0), degrees: -90)),
                           material: Inline(ambient: (1, 1, 1), texture: \"stripes.png\"))])",
        ),
    ]);
    texture.save(dir.path().join("stripes.png")).unwrap();
    let scene = load(&dir.path().join("scene.ron"));
    let contrast = |anisotropic: bool| {
        let settings = RenderSettings {
            anisotropic,
            ..RenderSettings::sized(SIZE, SIZE, 1)
        };
        let image = SceneRenderer::new(Gpu::headless().unwrap(), &scene, settings)
            .unwrap()
            .render()
            .unwrap();
        // The row where the floor is farthest and most foreshortened, away from the edges.
        let row: Vec<f64> = (30..70)
            .map(|x| pixel(&image, x, SIZE / 2 + 2))
            .filter(|p| p[2] < 0.9 || p[0] > 0.1)
            .map(|p| p[0])
            .collect();
        let mean = row.iter().sum::<f64>() / row.len() as f64;
        (row.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / row.len() as f64).sqrt()
    };
    assert!(RenderSettings::default().anisotropic);
    let adapter = Gpu::headless().unwrap().adapter;
    let flags = adapter.get_downlevel_capabilities().flags;
    let (sharp, grey) = (contrast(true), contrast(false));
    if flags.contains(wgpu::DownlevelFlags::ANISOTROPIC_FILTERING) {
        assert!(
            sharp > 1.5 * grey,
            "stripes keep {sharp:.3} of contrast with anisotropy, {grey:.3} without"
        );
    } else {
        assert_eq!(sharp, grey, "an adapter without it ignores the setting");
    }
}

/// sRGB's transfer function (IEC 61966-2-1): linear light → the value stored.
fn srgb_encode(c: f64) -> f64 {
    if c <= 0.0031308 {
        12.92 * c
    } else {
        1.055 * c.powf(1.0 / 2.4) - 0.055
    }
}

/// Its inverse: a stored (written) value → linear light.
fn srgb_decode(c: f64) -> f64 {
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

#[test]
fn srgb_mode_shows_an_unlit_colour_as_written() {
    let dir = folder_with(&[(
        "scene.ron",
        "Scene(camera: (eye: (0, 0, 2), target: (0, 0, 0)), background: (0.5, 0.2, 0.0), color: Srgb)",
    )]);
    let image = render(&load(&dir.path().join("scene.ron")), 8, 8, 1);
    // Read as sRGB, lit in linear light, stored as sRGB again: the colour the scene wrote.
    let written = [0.5, 0.2, 0.0];
    assert_close(
        pixel(&image, 4, 4),
        written.map(|c| srgb_encode(srgb_decode(c))),
        ONE_LEVEL,
        "background",
    );
}

#[test]
fn srgb_mode_reads_material_and_light_colours_as_srgb_and_lights_in_linear() {
    let eye_z = 2.0;
    let light = DVec3::new(0.3, -0.2, 0.8);
    let scene = quad_scene(eye_z, light.to_array(), "", "marker: false").replace(
        "background: (0, 0, 0),",
        "background: (0, 0, 0), color: Srgb,",
    );
    let image = render_quad_scene(&scene, 1);
    let m = QUAD_MATERIAL;
    let linear = Lit {
        ka: m.ka.map(srgb_decode),
        kd: m.kd.map(srgb_decode),
        ks: m.ks.map(srgb_decode),
        shininess: m.shininess,
        la: srgb_decode(m.la),
        ld: srgb_decode(m.ld),
        ls: srgb_decode(m.ls),
    };
    let eye = DVec3::new(0.0, 0.0, eye_z);
    for (x, y) in [(50, 50), (30, 62), (70, 40), (55, 20)] {
        let hit = hit_on_quad_plane(eye_z, x, y);
        let expected = phong(&linear, hit, DVec3::Z, eye, light).map(srgb_encode);
        assert_close(
            pixel(&image, x, y),
            expected,
            ONE_LEVEL,
            &format!("({x}, {y})"),
        );
    }
}

/// The Blinn-Phong sum for one point light, in f64: the specular term from the half vector.
fn blinn_phong(m: &Lit, position: DVec3, normal: DVec3, eye: DVec3, light: DVec3) -> [f64; 3] {
    let n = normal.normalize();
    let l = (light - position).normalize();
    let v = (eye - position).normalize();
    let h = (l + v).normalize();
    let diffuse = n.dot(l).max(0.0);
    let specular = n.dot(h).max(0.0).powf(m.shininess);
    [0, 1, 2].map(|c| m.la * m.ka[c] + m.ld * m.kd[c] * diffuse + m.ls * m.ks[c] * specular)
}

#[test]
fn blinn_phong_shading_takes_the_highlight_from_the_half_vector() {
    let eye_z = 2.0;
    let light = DVec3::new(0.4, 0.3, 0.6);
    let scene = quad_scene(eye_z, light.to_array(), "", "marker: false").replace(
        "background: (0, 0, 0),",
        "background: (0, 0, 0), shading: BlinnPhong,",
    );
    let image = render_quad_scene(&scene, 1);
    let eye = DVec3::new(0.0, 0.0, eye_z);
    let mut differs_from_phong = false;
    for (x, y) in [(50, 50), (62, 40), (70, 30), (35, 65), (80, 80)] {
        let hit = hit_on_quad_plane(eye_z, x, y);
        let expected = blinn_phong(&QUAD_MATERIAL, hit, DVec3::Z, eye, light);
        assert_close(
            pixel(&image, x, y),
            expected,
            ONE_LEVEL,
            &format!("({x}, {y})"),
        );
        let phong_there = phong(&QUAD_MATERIAL, hit, DVec3::Z, eye, light);
        differs_from_phong |=
            (0..3).any(|c| (phong_there[c] - expected[c]).abs() > 4.0 * ONE_LEVEL);
    }
    assert!(
        differs_from_phong,
        "the test pixels tell the two models apart"
    );
}

#[test]
fn a_spot_light_lights_its_cone_fully_its_edge_smoothly_and_beyond_only_ambiently() {
    let eye_z = 2.0;
    let light = DVec3::new(0.0, 0.0, 1.0);
    let (inner, outer) = (10.0f64, 25.0f64);
    let m = QUAD_MATERIAL;
    let scene = format!(
        "Scene(
            camera: (eye: (0, 0, {eye_z}), target: (0, 0, 0), fov_y: {FOV_Y}),
            background: (0, 0, 0),
            lights: [Spot(position: (0, 0, 1), direction: (0, 0, -4), inner_degrees: {inner}, outer_degrees: {outer},
                          ambient: ({la}, {la}, {la}), diffuse: ({ld}, {ld}, {ld}), specular: ({ls}, {ls}, {ls}), marker: false)],
            objects: [(obj: \"quad.obj\", material: Inline(ambient: {}, diffuse: {}, specular: {}, shininess: {}))],
        )",
        tuple(m.ka),
        tuple(m.kd),
        tuple(m.ks),
        m.shininess,
        la = m.la,
        ld = m.ld,
        ls = m.ls,
    );
    // The direction is written four units long: only where it points counts.
    let image = render_quad_scene(&scene, 1);
    let eye = DVec3::new(0.0, 0.0, eye_z);
    let mut seen = [false; 3];
    for x in (50..=90).step_by(2) {
        let hit = hit_on_quad_plane(eye_z, x, 50);
        // The angle off the spot's axis at which the light reaches this point.
        let angle = (light - hit).normalize().dot(DVec3::Z).acos().to_degrees();
        let cone = ((angle.to_radians().cos() - outer.to_radians().cos())
            / (inner.to_radians().cos() - outer.to_radians().cos()))
        .clamp(0.0, 1.0);
        let full = phong(&m, hit, DVec3::Z, eye, light);
        let ambient = [0, 1, 2].map(|c| m.la * m.ka[c]);
        let expected = [0, 1, 2].map(|c| ambient[c] + (full[c] - ambient[c]) * cone);
        assert_close(
            pixel(&image, x, 50),
            expected,
            ONE_LEVEL,
            &format!("x {x}, {angle:.1}°"),
        );
        seen[if cone == 1.0 {
            0
        } else if cone == 0.0 {
            2
        } else {
            1
        }] = true;
    }
    assert_eq!(
        seen, [true; 3],
        "the row crosses the cone, its edge and beyond"
    );
}

#[test]
fn built_in_cornell_box_regions_have_their_colours_and_no_nan_pixels() {
    let scene = load(&builtin_scene_path());
    let image = render(&scene, 400, 300, 4);
    let dominant =
        |p: [f64; 3], channel: usize| (0..3).all(|c| c == channel || p[channel] > 2.0 * p[c]);
    let left = pixel_at(&image, 0.18, 0.5);
    assert!(dominant(left, 0), "left wall red: {left:?}");
    let right = pixel_at(&image, 0.82, 0.5);
    assert!(dominant(right, 1), "right wall green: {right:?}");
    let short_box = pixel_at(&image, 0.60, 0.85);
    assert!(dominant(short_box, 0), "short box ruby: {short_box:?}");
    let tall_box = pixel_at(&image, 0.43, 0.55);
    assert!(
        tall_box[0] > 1.5 * tall_box[2] && tall_box[1] > 1.2 * tall_box[2] && tall_box[0] > 0.2,
        "tall box gold: {tall_box:?}"
    );
    let light = pixel_at(&image, 0.5, 0.15);
    assert!(
        light.iter().all(|c| *c > 0.98),
        "light quad glows: {light:?}"
    );
    // NaN reaches an 8-bit target as 0. Every surface in the box has some ambient, so no pixel
    // inside the box's frame may be pure black.
    let (w, h) = (image.width(), image.height());
    for y in (h / 10)..(h * 9 / 10) {
        for x in (w * 3 / 20)..(w * 17 / 20) {
            let p = image.get_pixel(x, y).0;
            assert!(p[..3] != [0, 0, 0], "black (NaN?) pixel at ({x}, {y})");
        }
    }
}

#[test]
fn an_untextured_scene_builds_no_texture_work_and_one_pipeline() {
    let scene = load(&builtin_scene_path());
    let mut renderer = common::renderer(&scene, 32, 24, 1);
    renderer.render().unwrap();
    let phong = renderer.world.resource::<PhongRenderer>();
    assert!(!phong.has_texture_resources());
    assert!(!phong.has_shadow_resources(), "no light asks for shadows");
    assert!(!phong.has_color_resources(), "no mesh has vertex colours");
    assert!(!phong.has_tangent_resources(), "no part has a normal map");
    assert_eq!(phong.pipeline_count(), 1);

    let crates = load(&common::repo().join("scenes/textured_crates.ron"));
    let mut renderer = common::renderer(&crates, 32, 24, 1);
    renderer.render().unwrap();
    let phong = renderer.world.resource::<PhongRenderer>();
    assert!(phong.has_texture_resources());
    assert_eq!(
        phong.pipeline_count(),
        2,
        "textured crates and the untextured light marker"
    );
    assert!(
        !phong.has_tangent_resources(),
        "a diffuse map needs no tangents"
    );
    // Only the meshes of normal-mapped parts hold tangents, and only they take the
    // normal-mapped pipeline: the sphere and one plaque of scenes/normal_maps.ron, beside a
    // plain sphere and the light marker.
    let dir = tempfile::tempdir().unwrap();
    let assets = common::repo().join("assets");
    let scene = format!(
        "Scene(camera: (eye: (0, 1, 6), target: (0, 1, 0)), lights: [Point(position: (0, 3, 3))],
            objects: [
                (obj: {:?}, parts: {{\"grooves\": Preset(\"jade\")}}),
                (obj: {:?}, transform: (scale: 0.006), material: Inline(texture: {:?})),
            ])",
        assets.join("normal_maps/plaques.obj"),
        assets.join("sphere/sphere-cylcoords-1k.obj"),
        assets.join("crate/crate.png"),
    );
    std::fs::write(dir.path().join("scene.ron"), scene).unwrap();
    let bumpy = load(&dir.path().join("scene.ron"));
    let meshes: Vec<_> = bumpy.objects.iter().flat_map(|o| &o.parts).collect();
    let with_tangents: Vec<_> = meshes.iter().map(|p| !p.mesh.tangents.is_empty()).collect();
    assert_eq!(
        with_tangents,
        [true, false, false],
        "bumps, grooves (jade), sphere"
    );
    let mut renderer = common::renderer(&bumpy, 32, 24, 1);
    renderer.render().unwrap();
    let phong = renderer.world.resource::<PhongRenderer>();
    assert!(phong.has_tangent_resources());
    assert_eq!(
        phong.pipeline_count(),
        3,
        "normal-mapped (bumps), textured (the sphere) and untextured (grooves, the marker)"
    );
}

#[test]
fn solids_among_open_meshes_draw_front_faces_only_once_they_pay_for_a_second_pipeline() {
    // The many-cubes grid (every mesh solid) with one open quad among it: a few hundred solid
    // triangles are drawn two-sided by the quad's pipeline, a hundred thousand get their own.
    let counts = |objects: usize| {
        let dir = tempfile::tempdir().unwrap();
        let path = phong::bench::write_many_cubes(dir.path(), objects, false).unwrap();
        std::fs::write(dir.path().join("quad.obj"), QUAD_OBJ).unwrap();
        let grid = std::fs::read_to_string(&path).unwrap();
        let with_quad = grid.replacen(
            "    objects: [\n",
            "    objects: [\n        (obj: \"quad.obj\", transform: (translate: (0, 1, 0))),\n",
            1,
        );
        std::fs::write(&path, with_quad).unwrap();
        let scene = load(&path);
        let mut renderer = common::renderer(&scene, 64, 48, 1);
        renderer.render().unwrap();
        let phong = renderer.world.resource::<PhongRenderer>();
        (
            phong.drawn_instances(),
            phong.front_only_instances(),
            phong.pipeline_count(),
        )
    };
    assert_eq!(counts(100), (101, 0, 1), "100 objects, 1,068 triangles");
    let (drawn, front_only, pipelines) = counts(10_000);
    assert_eq!(
        (front_only, pipelines),
        (drawn - 1, 2),
        "10,000 objects, 106,668 triangles"
    );
}

#[test]
fn renderers_on_one_device_build_each_pipeline_once() {
    let gpu = Gpu::headless().unwrap();
    let settings = RenderSettings::sized(32, 24, 1);
    let cornell = load(&builtin_scene_path());
    let renderer_of = |gpu: &Gpu, scene, settings| {
        let mut renderer = SceneRenderer::new(gpu.clone(), scene, settings).unwrap();
        let image = renderer.render().unwrap();
        (renderer, image)
    };
    let counts = |r: &SceneRenderer| {
        let phong = r.world.resource::<PhongRenderer>();
        (phong.pipeline_count(), phong.pipelines_built_on_device())
    };
    let (first, first_image) = renderer_of(&gpu, &cornell, settings);
    assert_eq!(counts(&first), (1, 1));

    let (second, second_image) = renderer_of(&gpu, &cornell, settings);
    assert_eq!(counts(&second), (1, 1), "the second builds nothing");
    assert!(first_image == second_image, "and draws the same");

    let crates = load(&common::repo().join("scenes/textured_crates.ron"));
    // Crates and marker are all solid: drawn front faces only, by two pipelines both new.
    let (textured, _) = renderer_of(&gpu, &crates, settings);
    assert_eq!(counts(&textured), (2, 3), "the textured pipeline is new");
    assert_eq!(
        counts(&first),
        (1, 3),
        "and on the device the first draws with"
    );
    let phong = first.world.resource::<PhongRenderer>();
    assert!(
        !phong.has_texture_resources(),
        "an untextured scene holds no texture layout, though its device has one"
    );

    let (multisampled, _) = renderer_of(&gpu, &cornell, RenderSettings::sized(32, 24, 4));
    assert_eq!(
        counts(&multisampled),
        (1, 4),
        "four samples: a pipeline of its own"
    );
    let (elsewhere, _) = renderer_of(&Gpu::headless().unwrap(), &cornell, settings);
    assert_eq!(counts(&elsewhere), (1, 1), "another device builds its own");
}

/// Two parts of one OBJ sharing a textured material, a quad in a preset and a quad with an
/// image of its own, and the light's marker: five batches, in three runs of pipeline and maps
/// (the marker and the preset quad are both untextured).
fn five_batches_in_three_runs() -> tempfile::TempDir {
    const TWO_PARTS: &str = "mtllib two.mtl\nusemtl wood
v -2 -1 0\nv -0.2 -1 0\nv -0.2 1 0\nv -2 1 0\nv 0 -1 0\nv 2 -1 0\nv 2 1 0\nv 0 1 0
vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1
g left\nf 1/1 2/2 3/3 4/4\ng right\nf 5/1 6/2 7/3 8/4\n";
    let scene =
        "Scene(camera: (eye: (0, 0, 9), target: (0, 0, 0)), lights: [Point(position: (0, 0, 5))],
        objects: [
            (obj: \"two.obj\"),
            (obj: \"quad.obj\", material: Preset(\"gold\"), transform: (translate: (0, 2.5, 0))),
            (obj: \"quad.obj\", material: Inline(diffuse: (1, 1, 1), texture: \"stone.png\"),
                transform: (translate: (0, -2.5, 0))),
        ])";
    let dir = folder_with(&[
        ("two.obj", TWO_PARTS),
        ("two.mtl", "newmtl wood\nKd 1 1 1\nmap_Kd wood.png\n"),
        ("quad.obj", QUAD_OBJ),
        ("scene.ron", scene),
    ]);
    for (name, colour) in [
        ("wood.png", [200, 120, 40, 255]),
        ("stone.png", [90, 90, 100, 255]),
    ] {
        image::RgbaImage::from_pixel(4, 4, image::Rgba(colour))
            .save(dir.path().join(name))
            .unwrap();
    }
    dir
}

#[test]
fn multi_draws_draw_what_a_call_per_batch_draws_in_fewer_calls() {
    let gpu = Gpu::headless().unwrap();
    let mixed = five_batches_in_three_runs();
    for (scene, batches, multi_draws) in [
        // Every part untextured: one multi-draw for the eight parts and the light marker.
        (common::repo().join("scenes/cornell_box.ron"), 9, 1),
        (mixed.path().join("scene.ron"), 5, 3),
    ] {
        let scene = load(&scene);
        let draw = |multi_draw| {
            let settings = RenderSettings {
                multi_draw,
                ..RenderSettings::sized(64, 48, 4)
            };
            let mut renderer = SceneRenderer::new(gpu.clone(), &scene, settings).unwrap();
            let image = renderer.render().unwrap();
            let phong = renderer.world.resource::<PhongRenderer>();
            assert_eq!(phong.batch_count(), batches);
            (image, phong.draw_calls(), phong.multi_draws())
        };
        let (single, single_calls, off) = draw(false);
        assert!(!off, "turned off");
        assert_eq!(single_calls, batches, "a call per batch, all in view");
        let (multi, multi_calls, on) = draw(true);
        let can = gpu
            .device
            .features()
            .contains(wgpu::Features::INDIRECT_FIRST_INSTANCE);
        assert_eq!(on, can, "multi-draws where the device has them");
        // Without them, the renderer falls back to a call per batch.
        assert_eq!(multi_calls, if can { multi_draws } else { batches });
        assert!(multi == single, "the same pixels either way");
    }
}

#[test]
fn a_changed_mesh_list_packs_the_meshes_again_and_uploads_only_the_new_one() {
    use phong::core::mesh::MeshData;
    use phong::ecs::components::Meshes;
    let gpu = Gpu::headless().unwrap();
    let scene = load(&builtin_scene_path());
    let settings = RenderSettings::sized(64, 48, 4);
    // A larger first mesh moves every other one in the packed buffers.
    let replace_first = |world: &mut World| {
        world.resource_mut::<Meshes>().0[0] = std::sync::Arc::new(MeshData::cube(0.2));
    };
    let mut edited = SceneRenderer::new(gpu.clone(), &scene, settings).unwrap();
    edited.render().unwrap();
    let uploads = |r: &SceneRenderer| r.world.resource::<PhongRenderer>().upload_stats().meshes;
    let first = uploads(&edited);
    replace_first(&mut edited.world);
    let after_edit = edited.render().unwrap();
    assert_eq!(uploads(&edited), first + 1, "the new mesh alone is written");

    let mut fresh = SceneRenderer::new(gpu.clone(), &scene, settings).unwrap();
    replace_first(&mut fresh.world);
    assert!(
        after_edit == fresh.render().unwrap(),
        "the meshes kept draw as they would uploaded anew"
    );
    assert!(
        after_edit
            != SceneRenderer::new(gpu, &scene, settings)
                .unwrap()
                .render()
                .unwrap(),
        "and the edit shows"
    );
}

#[test]
fn a_mesh_edited_into_view_is_drawn_though_its_entity_did_not_change() {
    // The quad starts far to the side, out of view, so culling leaves it out; an edit of its
    // file (the same part, so the same entity and mesh number) brings it before the camera.
    let far_quad = QUAD_OBJ.replace("v -1 ", "v 99 ").replace("v 1 ", "v 101 ");
    let dir = folder_with(&[
        ("quad.obj", &far_quad),
        (
            "scene.ron",
            "Scene(camera: (eye: (0, 0, 3), target: (0, 0, 0)), lights: [Directional(direction: (0, 0, -1))],
                objects: [(obj: \"quad.obj\", material: Preset(\"gold\"))])",
        ),
    ]);
    let scene = load(&dir.path().join("scene.ron"));
    let gpu = Gpu::headless().unwrap();
    let mut renderer = SceneRenderer::new(gpu, &scene, RenderSettings::sized(32, 32, 1)).unwrap();
    let before = renderer.render().unwrap();
    let background = *before.get_pixel(16, 16);
    assert_eq!(
        renderer.world.resource::<PhongRenderer>().drawn_instances(),
        0
    );

    std::fs::write(dir.path().join("quad.obj"), QUAD_OBJ).unwrap();
    let edited = load(&dir.path().join("scene.ron"));
    let report = phong::ecs::sync::sync_scene(&mut renderer.world, &edited);
    assert_eq!(
        (report.spawned, report.updated),
        (0, 0),
        "the entity is as it was"
    );
    let after = renderer.render().unwrap();
    assert_ne!(
        *after.get_pixel(16, 16),
        background,
        "the quad is drawn where it now is"
    );
}

#[test]
fn only_what_changed_is_uploaded_and_still_scenes_do_no_animation_work() {
    let settings = RenderSettings::sized(32, 24, 1);
    let animated = load(&common::repo().join("scenes/animated_cornell_box.ron"));
    let mut renderer = SceneRenderer::new(Gpu::headless().unwrap(), &animated, settings).unwrap();
    let stats = |r: &SceneRenderer| r.world.resource::<PhongRenderer>().upload_stats();
    renderer.render().unwrap();
    let first = stats(&renderer);
    // 8 box parts and the light marker; 8 part meshes and the marker cube.
    assert_eq!(
        (first.object_slots, first.meshes, first.textures),
        (9, 9, 0)
    );
    renderer.render().unwrap();
    assert_eq!(stats(&renderer), first, "nothing changed, nothing uploaded");
    renderer.set_time(1.0);
    renderer.render().unwrap();
    let moved = stats(&renderer);
    assert_eq!(
        moved.object_slots - first.object_slots,
        3,
        "tall box, short box and the light marker moved"
    );
    assert_eq!(moved.meshes, first.meshes);

    let still = load(&builtin_scene_path());
    let mut renderer = SceneRenderer::new(Gpu::headless().unwrap(), &still, settings).unwrap();
    renderer.render().unwrap();
    let first = stats(&renderer);
    renderer.set_time(100.0);
    renderer.render().unwrap();
    assert_eq!(
        stats(&renderer),
        first,
        "a still scene does nothing when time moves"
    );
}

#[test]
fn many_entities_draw_as_one_batch_per_mesh_and_frames_make_no_buffers() {
    let settings = RenderSettings::sized(32, 24, 1);
    let stats = |r: &SceneRenderer| r.world.resource::<PhongRenderer>().upload_stats();
    let dir = tempfile::tempdir().unwrap();
    let animated = load(&phong::bench::write_many_cubes(dir.path(), 300, true).unwrap());
    let mut renderer = SceneRenderer::new(Gpu::headless().unwrap(), &animated, settings).unwrap();
    renderer.render().unwrap();
    let first = stats(&renderer);
    assert_eq!(
        renderer.world.resource::<PhongRenderer>().batch_count(),
        2,
        "300 entities of two meshes"
    );
    assert_eq!((first.object_slots, first.draw_lists), (300, 1));
    assert_eq!(
        renderer.world.resource::<PhongRenderer>().material_count(),
        4,
        "four presets, each sent once"
    );
    for frame in 1..=3 {
        renderer.set_time(0.1 * f64::from(frame));
        renderer.render().unwrap();
    }
    let moved = stats(&renderer);
    assert_eq!(moved.object_slots - first.object_slots, 3 * 300);
    assert_eq!(
        moved.object_writes - first.object_writes,
        3,
        "all 300 slots changed each frame, so each frame sends them in one write"
    );
    assert_eq!(
        (moved.buffers, moved.draw_lists),
        (first.buffers, first.draw_lists),
        "moving entities makes no buffer and keeps the draw list"
    );

    // One entity moved: its slot alone is written.
    let still = load(&phong::bench::write_many_cubes(dir.path(), 300, false).unwrap());
    let mut renderer = SceneRenderer::new(Gpu::headless().unwrap(), &still, settings).unwrap();
    renderer.render().unwrap();
    let first = stats(&renderer);
    let entity = renderer
        .world
        .query_filtered::<Entity, With<phong::ecs::components::MeshId>>()
        .iter(&renderer.world)
        .nth(123)
        .unwrap();
    renderer
        .world
        .get_mut::<phong::core::transform::Transform>(entity)
        .unwrap()
        .translation
        .y += 1.0;
    renderer.render().unwrap();
    renderer.render().unwrap();
    let after = stats(&renderer);
    assert_eq!(
        (after.object_slots, after.object_writes),
        (first.object_slots + 1, first.object_writes + 1)
    );
    assert_eq!(
        (after.buffers, after.draw_lists),
        (first.buffers, first.draw_lists)
    );

    // Its material edited: one new material, its slot alone written again.
    let mut surface = renderer
        .world
        .get_mut::<phong::ecs::components::Surface>(entity)
        .unwrap();
    let look = std::sync::Arc::make_mut(&mut surface.0);
    std::sync::Arc::make_mut(&mut look.material).diffuse = glam::Vec3::new(0.1, 0.9, 0.1);
    renderer.render().unwrap();
    let edited = stats(&renderer);
    assert_eq!(edited.object_slots, after.object_slots + 1);
    assert_eq!(
        renderer.world.resource::<PhongRenderer>().material_count(),
        5
    );
    let after = edited;

    // An entity gone: the list is built again without it, and nothing else is sent.
    renderer.world.despawn(entity);
    renderer.render().unwrap();
    let despawned = stats(&renderer);
    assert_eq!(despawned.draw_lists, after.draw_lists + 1);
    assert_eq!(despawned.object_slots, after.object_slots);
    assert!(!renderer.world.resource::<PhongRenderer>().has_slot(entity));
}

/// A similarity applied to a whole scene (camera, lights and objects): scale, mirror x, rotate,
/// translate. Phong shading has no absolute position, orientation or size in it, so the image
/// must not change, except for a left-right flip when the similarity mirrors.
#[derive(Clone, Copy, Debug)]
struct Similarity {
    translate: DVec3,
    axis: DVec3,
    degrees: f64,
    scale: f64,
    mirror_x: bool,
}

impl Similarity {
    const IDENTITY: Self = Self {
        translate: DVec3::ZERO,
        axis: DVec3::Y,
        degrees: 0.0,
        scale: 1.0,
        mirror_x: false,
    };

    fn rotation(&self) -> glam::DQuat {
        glam::DQuat::from_axis_angle(self.axis.normalize(), self.degrees.to_radians())
    }

    fn mirrored(&self, v: DVec3) -> DVec3 {
        if self.mirror_x {
            v * DVec3::new(-1.0, 1.0, 1.0)
        } else {
            v
        }
    }

    fn point(&self, p: DVec3) -> DVec3 {
        self.translate + self.rotation() * (self.scale * self.mirrored(p))
    }

    fn direction(&self, d: DVec3) -> DVec3 {
        self.rotation() * self.mirrored(d)
    }
}

/// The Cornell box with its demo materials, moved as a whole by `g`. The eye and the light sit a
/// little aside of the box's centre line, so that a mirror shows and so that rounding each to
/// f32 on its own far from the origin would move them apart. No light marker: the marker is an
/// axis-aligned cube by design and does not turn with the scene.
fn cornell_moved_by(g: &Similarity) -> String {
    let v = |p: DVec3| format!("({:?}, {:?}, {:?})", p.x, p.y, p.z);
    let x_scale = if g.mirror_x { -g.scale } else { g.scale };
    format!(
        "Scene(camera: (eye: {eye}, target: {target}, up: {up}, near: {near:?}, far: {far:?}),
            lights: [Point(position: {light}, marker: false)],
            objects: [(obj: {obj:?}, groups: Closing,
                transform: (translate: {t}, rotate: (axis: {axis}, degrees: {degrees:?}),
                            scale: ({x_scale:?}, {s:?}, {s:?})),
                parts: {{\"backWall\": Preset(\"chrome\"), \"tallBox\": Preset(\"gold\"),
                         \"shortBox\": Preset(\"ruby\")}})])",
        eye = v(g.point(DVec3::new(0.1, 1.0, 3.4))),
        target = v(g.point(DVec3::new(0.1, 1.0, 0.0))),
        up = v(g.direction(DVec3::Y)),
        near = 0.1 * g.scale,
        far = 100.0 * g.scale,
        light = v(g.point(DVec3::new(0.25, 1.5, 0.9))),
        t = v(g.translate),
        axis = v(g.axis),
        degrees = g.degrees,
        s = g.scale,
        obj = common::repo().join("assets/cornell_box/CornellBox-Original.obj"),
    )
}

const MOVED_SIZE: (u32, u32) = (200, 150);

/// The box moved by `g`, rendered.
fn render_cornell_moved_by(g: &Similarity) -> (image::RgbaImage, SceneRenderer) {
    let dir = folder_with(&[("scene.ron", &cornell_moved_by(g))]);
    let scene = load(&dir.path().join("scene.ron"));
    let (w, h) = MOVED_SIZE;
    let mut renderer = common::renderer(&scene, w, h, 1);
    (renderer.render().unwrap(), renderer)
}

/// Renders the box as it is and moved by each of `cases`, and asserts each moved image within
/// one level of the original (mirrored left to right when `flipped`) away from the f64
/// reference's silhouette pixels, where one sample more or less of a triangle changes the
/// colour, so no two rasterisations agree.
fn assert_each_renders_as_the_original(cases: &[Similarity], flipped: bool) {
    let (original, mut renderer) = render_cornell_moved_by(&Similarity::IDENTITY);
    let (width, height) = MOVED_SIZE;
    let settings = phong::reference::ReferenceSettings {
        width,
        height,
        samples_per_axis: 2,
    };
    let edges = phong::reference::render_reference(&mut renderer.world, settings).edges;
    for g in cases {
        let (moved, _) = render_cornell_moved_by(g);
        let worst = worst_level_off_silhouettes(&original, &edges, &moved, flipped);
        let what = if flipped {
            "the mirrored original"
        } else {
            "the original"
        };
        assert!(worst <= 1, "{g:?}: a pixel is {worst} levels off {what}");
    }
}

/// The most levels any channel of `moved` is off `original` away from silhouettes; pixel (x, y)
/// of the original is compared with (w-1-x, y) when `flipped`.
fn worst_level_off_silhouettes(
    original: &image::RgbaImage,
    edges: &[bool],
    moved: &image::RgbaImage,
    flipped: bool,
) -> u8 {
    let (w, h) = original.dimensions();
    let mut worst = 0;
    for y in 0..h {
        for x in 0..w {
            let mx = if flipped { w - 1 - x } else { x };
            if edges[(y * w + x) as usize] || edges[(y * w + mx) as usize] {
                continue;
            }
            let (a, b) = (original.get_pixel(x, y).0, moved.get_pixel(mx, y).0);
            for c in 0..3 {
                worst = worst.max(a[c].abs_diff(b[c]));
            }
        }
    }
    worst
}

#[test]
fn moving_turning_and_scaling_the_whole_scene_leaves_the_image_as_it_was() {
    let cases = [
        Similarity {
            translate: DVec3::new(3.0, -2.0, 5.0),
            ..Similarity::IDENTITY
        },
        Similarity {
            axis: DVec3::new(1.0, 2.0, 3.0),
            degrees: 30.0,
            ..Similarity::IDENTITY
        },
        Similarity {
            axis: DVec3::X,
            degrees: 90.0,
            ..Similarity::IDENTITY
        },
        Similarity {
            scale: 2.5,
            ..Similarity::IDENTITY
        },
        Similarity {
            scale: 1e-3,
            ..Similarity::IDENTITY
        },
        Similarity {
            translate: DVec3::new(-40.0, 7.0, 12.5),
            axis: DVec3::new(-2.0, 1.0, 0.5),
            degrees: 135.0,
            scale: 7.0,
            mirror_x: false,
        },
    ];
    assert_each_renders_as_the_original(&cases, false);
}

#[test]
fn mirroring_the_whole_scene_mirrors_the_image() {
    let cases = [
        Similarity {
            mirror_x: true,
            ..Similarity::IDENTITY
        },
        Similarity {
            translate: DVec3::new(2.0, 0.0, -3.0),
            axis: DVec3::new(0.0, 1.0, 1.0),
            degrees: 60.0,
            scale: 0.5,
            mirror_x: true,
        },
    ];
    assert_each_renders_as_the_original(&cases, true);
}

#[test]
fn far_from_the_origin_the_box_renders_as_at_the_origin() {
    // Rounding the eye and the light to f32 on their own would move them apart by up to half a
    // unit at 1e7 and 32 units at 1e9.
    let far = [1e5, 1e7, 1e9].map(|offset| Similarity {
        translate: DVec3::new(offset, 0.0, 0.0),
        ..Similarity::IDENTITY
    });
    assert_each_renders_as_the_original(&far, false);
}

/// A reload that switches the colour mode draws what a renderer made in the new mode draws,
/// uploading no mesh again and making only the colour image again; switching back builds no
/// pipeline, the one for each target kept.
#[test]
fn a_colour_mode_switch_draws_in_the_new_mode_and_uploads_no_mesh_again() {
    use phong::core::color::ColorMode;
    let direct = load(&common::repo().join("scenes/textured_crates.ron"));
    assert_eq!(direct.desc.color, ColorMode::Direct);
    let mut srgb = direct.clone();
    srgb.desc.color = ColorMode::Srgb;
    let settings = RenderSettings::sized(96, 72, 1);
    let (made_srgb, made_direct) = (render(&srgb, 96, 72, 1), render(&direct, 96, 72, 1));
    assert!(made_srgb != made_direct, "the modes draw differently");

    let stats = |r: &SceneRenderer| r.world.resource::<PhongRenderer>().upload_stats();
    let pipelines = |r: &SceneRenderer| r.world.resource::<PhongRenderer>().pipeline_count();
    let mut renderer = SceneRenderer::new(Gpu::headless().unwrap(), &srgb, settings).unwrap();
    // Images compared whole: a mismatch names the frame, not a million bytes.
    assert!(renderer.render().unwrap() == made_srgb, "the first frame");
    let first = stats(&renderer);
    assert_eq!(first.textures, 1, "one crate image, as colour");
    let built = pipelines(&renderer);

    phong::ecs::sync::sync_scene(&mut renderer.world, &direct);
    assert!(
        renderer.render().unwrap() == made_direct,
        "switched to Direct, it draws what a renderer made for Direct draws"
    );
    let switched = stats(&renderer);
    assert_eq!(switched.meshes, first.meshes, "no mesh uploaded again");
    assert_eq!(
        switched.textures - first.textures,
        1,
        "the colour image made again for the new mode"
    );
    assert_eq!(
        pipelines(&renderer),
        2 * built,
        "the new target's pipelines"
    );

    phong::ecs::sync::sync_scene(&mut renderer.world, &srgb);
    assert!(renderer.render().unwrap() == made_srgb, "switched back");
    assert_eq!(stats(&renderer).meshes, first.meshes);
    assert_eq!(
        pipelines(&renderer),
        2 * built,
        "both targets' pipelines kept"
    );
}

/// Vertex colours are stored as the colour mode reads them: after a switch, a coloured mesh
/// draws what a renderer made in the new mode draws, without its mesh uploaded again.
#[test]
fn a_colour_mode_switch_decodes_vertex_colours_again() {
    use phong::core::color::ColorMode;
    let cube = common::repo().join("tests/fixtures/assimp/cube_with_vertexcolors.obj");
    let scene = format!(
        "Scene(camera: (eye: (2.4, 1.9, 2.8), target: (0.5, 0.5, 0.5)), lights: [Point(position: (2, 3, 2))],
            objects: [(obj: {cube:?}, material: Inline(ambient: (1, 1, 1), diffuse: (1, 1, 1)))])"
    );
    let dir = folder_with(&[("scene.ron", &scene)]);
    let direct = load(&dir.path().join("scene.ron"));
    let mut srgb = direct.clone();
    srgb.desc.color = ColorMode::Srgb;
    let made_srgb = render(&srgb, 96, 72, 1);
    let mut renderer = common::renderer(&direct, 96, 72, 1);
    assert!(renderer.render().unwrap() == render(&direct, 96, 72, 1));
    let meshes = renderer
        .world
        .resource::<PhongRenderer>()
        .upload_stats()
        .meshes;
    phong::ecs::sync::sync_scene(&mut renderer.world, &srgb);
    assert!(renderer.render().unwrap() == made_srgb, "switched to Srgb");
    let after = renderer
        .world
        .resource::<PhongRenderer>()
        .upload_stats()
        .meshes;
    assert_eq!(after, meshes, "no mesh uploaded again");
}

/// Moves the entity named `caster`, as a system of the app would.
fn move_caster(renderer: &mut SceneRenderer, to: impl FnOnce(&mut DVec3)) {
    let world = &mut renderer.world;
    let caster = world
        .query::<(Entity, &phong::ecs::components::SceneKey)>()
        .iter(world)
        .find(|(_, key)| key.0.starts_with("caster"))
        .map(|(entity, _)| entity)
        .expect("the caster");
    let mut transform = world
        .get_mut::<phong::core::transform::Transform>(caster)
        .unwrap();
    to(&mut transform.translation);
}

/// Shadow maps are fitted to the casters' bounds, which are taken again only when something
/// moved: a renderer that drew the scene before its caster moved out of the old bounds draws,
/// after it, exactly what a renderer that first sees the moved scene draws.
#[test]
fn shadow_maps_follow_a_caster_that_moved() {
    let dir = folder_with(&[
        ("quad.obj", QUAD_OBJ),
        (
            "scene.ron",
            "Scene(camera: (eye: (0, 0, 3), target: (0, 0, 0)), background: (0, 0, 0),
                lights: [Directional(direction: (-1, 0, -1), shadows: true)],
                objects: [
                    (name: \"floor\", obj: \"quad.obj\", transform: (scale: 2)),
                    (name: \"caster\", obj: \"quad.obj\", transform: (translate: (0, 0, 0.2), scale: 0.3)),
                ])",
        ),
    ]);
    let scene = load(&dir.path().join("scene.ron"));
    let settings = RenderSettings::sized(96, 96, 1);
    let lift_caster = |renderer: &mut SceneRenderer| move_caster(renderer, |at| at.z = 1.2);
    let mut seen_before = SceneRenderer::new(Gpu::headless().unwrap(), &scene, settings).unwrap();
    let before = seen_before.render().unwrap();
    lift_caster(&mut seen_before);
    let after = seen_before.render().unwrap();
    let mut fresh = SceneRenderer::new(Gpu::headless().unwrap(), &scene, settings).unwrap();
    lift_caster(&mut fresh);
    assert!(before != after, "the shadow moved with the caster");
    assert!(
        fresh.render().unwrap() == after,
        "the maps were fitted to the old bounds"
    );
}

/// A floor and a small caster over it, lit by a spot light (one shadow layer) and a point light
/// straight above the caster (six): seven layers in all.
fn two_shadowing_lights() -> tempfile::TempDir {
    folder_with(&[
        ("quad.obj", QUAD_OBJ),
        (
            "scene.ron",
            "Scene(camera: (eye: (0.5, -2.5, 2.5), target: (0, 0, 0)), background: (0, 0, 0),
                lights: [
                    Spot(position: (2, -0.6, 2), direction: (-1, 0.3, -1), inner_degrees: 40, outer_degrees: 45, diffuse: (0.4, 0.4, 0.4), shadows: true),
                    Point(position: (0, 0, 2), diffuse: (0.6, 0.6, 0.6), shadows: true),
                ],
                objects: [
                    (name: \"floor\", obj: \"quad.obj\", transform: (scale: 2)),
                    (name: \"caster\", obj: \"quad.obj\", transform: (translate: (0, 0, 0.5), scale: 0.15)),
                ])",
        ),
    ])
}

fn layers_drawn(renderer: &SceneRenderer) -> u64 {
    renderer
        .world
        .resource::<PhongRenderer>()
        .shadow_layers_drawn()
}

fn set_eye(renderer: &mut SceneRenderer, eye: DVec3) {
    let world = &mut renderer.world;
    for mut camera in world
        .query::<&mut phong::ecs::components::Camera>()
        .iter_mut(world)
    {
        camera.eye = eye;
    }
}

/// Shadow layers are drawn again only when what they show changed: a camera going round a
/// still scene draws none, and the frames it draws are those of a renderer that drew its
/// layers from the new eye.
#[test]
fn a_camera_moving_round_a_still_shadowed_scene_draws_no_shadow_layer_again() {
    let dir = two_shadowing_lights();
    let scene = load(&dir.path().join("scene.ron"));
    let settings = RenderSettings::sized(96, 96, 1);
    let mut renderer = SceneRenderer::new(Gpu::headless().unwrap(), &scene, settings).unwrap();
    renderer.render().unwrap();
    assert_eq!(layers_drawn(&renderer), 7, "each layer drawn once");
    let eyes = [(2.5, -1.0, 2.0), (-2.0, -2.0, 1.5), (-0.5, 2.5, 2.5)];
    for eye in eyes.map(DVec3::from) {
        set_eye(&mut renderer, eye);
        let kept = renderer.render().unwrap();
        let mut fresh = SceneRenderer::new(Gpu::headless().unwrap(), &scene, settings).unwrap();
        set_eye(&mut fresh, eye);
        assert!(
            kept == fresh.render().unwrap(),
            "kept layers draw what new ones do, from {eye}"
        );
    }
    assert_eq!(layers_drawn(&renderer), 7, "no layer drawn again");
}

/// A caster that moves has the layers that see it drawn again, and only those: here the
/// spot light's, and the face of the point light's cube that looks down on it.
#[test]
fn a_moving_caster_draws_again_only_the_shadow_layers_that_see_it() {
    let dir = two_shadowing_lights();
    let scene = load(&dir.path().join("scene.ron"));
    let settings = RenderSettings::sized(96, 96, 1);
    let shift_caster = |renderer: &mut SceneRenderer, x: f64| move_caster(renderer, |at| at.x = x);
    let mut renderer = SceneRenderer::new(Gpu::headless().unwrap(), &scene, settings).unwrap();
    let before = renderer.render().unwrap();
    for (step, x) in [0.2, 0.4].into_iter().enumerate() {
        shift_caster(&mut renderer, x);
        let moved = renderer.render().unwrap();
        assert_eq!(layers_drawn(&renderer), 7 + 2 * (step as u64 + 1));
        let mut fresh = SceneRenderer::new(Gpu::headless().unwrap(), &scene, settings).unwrap();
        shift_caster(&mut fresh, x);
        assert!(
            moved == fresh.render().unwrap(),
            "the shadows followed the caster to {x}"
        );
        assert!(moved != before, "the shadows moved");
    }
}

/// Each shadow layer draws only the casters whose bounding sphere reaches into its view: a
/// point light amid six small quads, one a unit out along each axis, draws one into each face
/// of its cube, six in all where every caster in every face would be 36; and the picture is
/// that of shadow rays (`reference.rs` holds each kind of light to them).
#[test]
fn each_face_of_a_point_lights_cube_draws_only_the_casters_on_its_side() {
    let quad = |axis: &str, degrees: i32, at: (i32, i32, i32)| {
        format!(
            "(obj: \"quad.obj\", transform: (translate: {at:?}, rotate: (axis: {axis}, degrees: {degrees}), scale: 0.2))"
        )
    };
    let casters = [
        quad("(0, 1, 0)", 90, (1, 0, 0)),
        quad("(0, 1, 0)", 90, (-1, 0, 0)),
        quad("(1, 0, 0)", 90, (0, 1, 0)),
        quad("(1, 0, 0)", 90, (0, -1, 0)),
        quad("(1, 0, 0)", 0, (0, 0, 1)),
        quad("(1, 0, 0)", 0, (0, 0, -1)),
    ]
    .join(", ");
    let scene = format!(
        "Scene(camera: (eye: (2.5, 2, 3), target: (0, 0, 0)),
            lights: [Point(position: (0, 0, 0), shadows: true)], objects: [{casters}])"
    );
    let dir = folder_with(&[("quad.obj", QUAD_OBJ), ("scene.ron", &scene)]);
    let scene = load(&dir.path().join("scene.ron"));
    let mut renderer = common::renderer(&scene, 64, 64, 1);
    renderer.render().unwrap();
    let pass = renderer.world.resource::<PhongRenderer>();
    assert_eq!(pass.shadow_layers_drawn(), 6);
    assert_eq!(pass.shadow_casters_drawn(), 6, "one caster a face");
}

#[test]
fn a_normal_map_a_reload_brings_or_takes_away_draws_as_a_fresh_renderer_does() {
    // The plaques of scenes/normal_maps.ron, first in a preset (no maps, no tangents), then
    // with their MTL's normal and bump maps, then in the preset again: a renderer that lives
    // through the two syncs draws what a renderer made for each scene draws, and holds tangents
    // only while a part has a normal map.
    let plaques = common::repo().join("assets/normal_maps/plaques.obj");
    let dir = tempfile::tempdir().unwrap();
    let scene = |material: &str| {
        let text = format!(
            "Scene(camera: (eye: (0.5, 0.3, 4), target: (0, 0, 0)), lights: [Point(position: (-2, 2.5, 3))],
                objects: [(obj: {plaques:?}{material})])"
        );
        std::fs::write(dir.path().join("scene.ron"), text).unwrap();
        load(&dir.path().join("scene.ron"))
    };
    let (plain, mapped) = (scene(", material: Preset(\"jade\")"), scene(""));
    let gpu = Gpu::headless().unwrap();
    let settings = RenderSettings::sized(96, 64, 4);
    let fresh = |scene| {
        SceneRenderer::new(gpu.clone(), scene, settings)
            .unwrap()
            .render()
            .unwrap()
    };
    let mut renderer = SceneRenderer::new(gpu.clone(), &plain, settings).unwrap();
    renderer.render().unwrap();
    let tangents = |r: &SceneRenderer| r.world.resource::<PhongRenderer>().has_tangent_resources();
    assert!(!tangents(&renderer));
    for (scene, with_tangents) in [(&mapped, true), (&plain, false)] {
        phong::ecs::sync::sync_scene(&mut renderer.world, scene);
        let image = renderer.render().unwrap();
        assert_eq!(tangents(&renderer), with_tangents);
        assert!(image == fresh(scene), "with tangents: {with_tangents}");
    }
    assert!(fresh(&mapped) != fresh(&plain), "and the maps show");
}

//! Polygons into triangles: convex ones stay the fans they always were, concave ones are
//! ear-clipped in their plane, a ring given as one bridged polygon keeps its hole, and a polygon
//! that crosses itself is fanned. Coverage is checked against an even-odd test on the outline,
//! which knows nothing of how the loader splits it.

mod common;

use std::path::Path;

use common::{inside_polygon, polygon_obj, repo};
use glam::DVec2;
use phong::assets::obj;
use phong::core::mesh::MeshData;
use phong::scene::Groups;

fn parse(text: &str) -> obj::ObjFile {
    obj::parse_obj(text.as_bytes(), Path::new("p.obj"), Groups::Auto).unwrap()
}

/// The mesh's triangles, seen through `project` (3D position → the polygon's plane).
fn triangles_of(mesh: &MeshData, project: impl Fn([f32; 3]) -> DVec2) -> Vec<[DVec2; 3]> {
    let corner = |k: u32| project(mesh.vertices[k as usize].position);
    mesh.indices
        .chunks_exact(3)
        .map(|t| [corner(t[0]), corner(t[1]), corner(t[2])])
        .collect()
}

fn in_xy([x, y, _]: [f32; 3]) -> DVec2 {
    DVec2::new(f64::from(x), f64::from(y))
}

/// The triangles cover exactly the polygon: each winds its way (counter-clockwise in the plane
/// as given), and on a grid of points none is covered twice and those covered are those inside.
fn assert_covers_exactly(triangles: &[[DVec2; 3]], outline: &[[f64; 2]]) {
    for [a, b, c] in triangles {
        assert!(
            (*b - *a).perp_dot(*c - *a) >= 0.0,
            "a triangle winds against the polygon"
        );
    }
    let (lo, hi) = outline
        .iter()
        .fold((DVec2::MAX, DVec2::MIN), |(lo, hi), &p| {
            (lo.min(p.into()), hi.max(p.into()))
        });
    for i in 0..60 {
        for j in 0..60 {
            // Off the grid of the outline's corners, so no point sits on an edge.
            let p = lo + (hi - lo) * DVec2::new(i as f64 + 0.37, j as f64 + 0.61) / 60.0;
            let covering = triangles
                .iter()
                .filter(|[a, b, c]| {
                    [(*a, *b), (*b, *c), (*c, *a)]
                        .iter()
                        .all(|(from, to)| (*to - *from).perp_dot(p - *from) > 0.0)
                })
                .count();
            let (inside, _) = inside_polygon(outline, p.into());
            assert_eq!(
                covering,
                usize::from(inside),
                "point {p} covered {covering} times"
            );
        }
    }
}

fn circle(radius: f64, k: usize, corners: usize) -> [f64; 2] {
    let angle = k as f64 * std::f64::consts::TAU / corners as f64;
    [radius * angle.cos(), radius * angle.sin()]
}

#[test]
fn convex_polygons_stay_fans_and_concave_ones_are_ear_clipped() {
    let convex = [
        [0.0, 0.0],
        [2.0, 0.0],
        [3.0, 1.0],
        [2.0, 2.0],
        [0.0, 2.0],
        [-1.0, 1.0],
    ];
    let fan = parse(&polygon_obj(&convex));
    assert_eq!(
        fan.parts[0].mesh.indices,
        [0, 1, 2, 0, 2, 3, 0, 3, 4, 0, 4, 5]
    );
    // A U whose first corner cannot see the inside of the notch: a fan would cover it.
    let u = [
        [1.0, 3.0],
        [0.0, 3.0],
        [0.0, 0.0],
        [3.0, 0.0],
        [3.0, 3.0],
        [2.0, 3.0],
        [2.0, 1.0],
        [1.0, 1.0],
    ];
    let clipped = parse(&polygon_obj(&u));
    assert_eq!(clipped.parts[0].mesh.triangle_count(), u.len() - 2);
    assert_covers_exactly(&triangles_of(&clipped.parts[0].mesh, in_xy), &u);
    // A star, concave at every other corner, wound clockwise: its normal is -z, and seen from
    // there (y mirrored) it winds counter-clockwise.
    let star: Vec<[f64; 2]> = (0..10)
        .rev()
        .map(|k| circle(if k % 2 == 0 { 2.0 } else { 0.7 }, k, 10))
        .collect();
    let clipped = parse(&polygon_obj(&star));
    let mesh = &clipped.parts[0].mesh;
    assert_eq!(mesh.vertices[0].normal, [0.0, 0.0, -1.0]);
    let mirrored: Vec<[f64; 2]> = star.iter().map(|&[x, y]| [x, -y]).collect();
    let seen_from_below = |p: [f32; 3]| in_xy(p) * DVec2::new(1.0, -1.0);
    assert_covers_exactly(&triangles_of(mesh, seen_from_below), &mirrored);
}

#[test]
fn a_ring_given_as_one_polygon_with_a_bridge_keeps_its_hole() {
    // 32 corners out, along the bridge to 32 corners in the other way, and back: 66 corners.
    let mut ring: Vec<[f64; 2]> = (0..=32).map(|k| circle(2.0, k % 32, 32)).collect();
    ring.extend((0..=32).map(|k| circle(1.0, (32 - k) % 32, 32)));
    assert_eq!(ring.len(), 66);
    let obj = parse(&polygon_obj(&ring));
    assert_covers_exactly(&triangles_of(&obj.parts[0].mesh, in_xy), &ring);
    assert!(
        !inside_polygon(&ring, [0.0, 0.0]).0,
        "the oracle sees the hole"
    );
}

#[test]
fn a_polygon_that_crosses_itself_is_fanned() {
    // A bow tie: no triangulation covers it; the fan covers its vector area, as before.
    let obj = parse("v 0 0 0\nv 2 2 0\nv 3 0 0\nv 0 1 0\nf 1 2 3 4\n");
    assert_eq!(obj.parts[0].mesh.indices, [0, 1, 2, 0, 2, 3]);
}

#[test]
fn assimps_ring_face_is_clipped_into_the_ring_and_keeps_its_hole() {
    // LightWave's export: one face runs round the outside, along a bridge to the inside, round
    // it the other way and back, in the plane x = -1.146 facing +x. Seen from +x, (z, y) winds
    // the way (y, z) does from -x, so the outline is read as (z, y) to wind counter-clockwise.
    let path = repo().join("tests/fixtures/assimp/concave_polygon.obj");
    let bytes = std::fs::read(&path).unwrap();
    let text = String::from_utf8_lossy(&bytes);
    let positions: Vec<[f64; 2]> = text
        .lines()
        .filter_map(|line| line.strip_prefix("v "))
        .map(|rest| {
            let xyz: Vec<f64> = rest
                .split_whitespace()
                .map(|x| x.parse().unwrap())
                .collect();
            [xyz[2], xyz[1]]
        })
        .collect();
    let outline: Vec<[f64; 2]> = text
        .lines()
        .find_map(|line| line.strip_prefix("f "))
        .unwrap()
        .split_whitespace()
        .map(|corner| {
            let index: usize = corner.split('/').next().unwrap().parse().unwrap();
            positions[index - 1]
        })
        .collect();
    assert_eq!(outline.len(), 66);
    let file = obj::parse_obj(&bytes, &path, Groups::Auto).unwrap();
    let mesh = &file.parts[0].mesh;
    assert_eq!(
        mesh.triangle_count(),
        64,
        "a polygon of 66 corners, 2 of them repeated"
    );
    let in_zy = |[_, y, z]: [f32; 3]| DVec2::new(f64::from(z), f64::from(y));
    let triangles = triangles_of(mesh, in_zy);
    let wound = |t: &[DVec2; 3]| (t[1] - t[0]).perp_dot(t[2] - t[0]) >= 0.0;
    // Which way the file winds it, the triangles wind the same way; the coverage check wants
    // counter-clockwise, so both are mirrored together if need be.
    let (triangles, outline) = if triangles.iter().all(wound) {
        (triangles, outline)
    } else {
        let flip = |p: DVec2| DVec2::new(p.x, -p.y);
        (
            triangles.iter().map(|t| t.map(flip)).collect(),
            outline.iter().map(|&[x, y]| [x, -y]).collect(),
        )
    };
    assert_covers_exactly(&triangles, &outline);
    assert!(
        !inside_polygon(&outline, [2.35, 2.4]).0,
        "the oracle sees the hole"
    );
}

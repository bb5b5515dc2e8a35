//! The many-cubes scene, laid out as Bevy's `many_cubes` stress test: a square grid of small
//! meshes (a cube and an octahedron) in four presets, one directional light, and a camera above
//! the grid that sees all of it. Deterministic: the same count writes the same files.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// A unit cube centred on its origin, 12 triangles.
const CUBE_OBJ: &str = "# a unit cube, written by phong bench
v -0.5 -0.5 -0.5
v 0.5 -0.5 -0.5
v 0.5 0.5 -0.5
v -0.5 0.5 -0.5
v -0.5 -0.5 0.5
v 0.5 -0.5 0.5
v 0.5 0.5 0.5
v -0.5 0.5 0.5
f 1 4 3 2
f 5 6 7 8
f 1 2 6 5
f 4 8 7 3
f 1 5 8 4
f 2 3 7 6
";

/// An octahedron of radius 0.6, 8 triangles.
const OCTAHEDRON_OBJ: &str = "# an octahedron, written by phong bench
v 0.6 0 0
v -0.6 0 0
v 0 0.6 0
v 0 -0.6 0
v 0 0 0.6
v 0 0 -0.6
f 1 3 5
f 3 2 5
f 2 4 5
f 4 1 5
f 3 1 6
f 2 3 6
f 4 2 6
f 1 4 6
";

const PRESETS: [&str; 4] = ["gold", "ruby", "emerald", "chrome"];

/// Writes `cube.obj`, `octahedron.obj` and `many_cubes_N.ron` (N objects) into `folder` and
/// returns the scene's path. With `animated`, every object spins about its own vertical axis,
/// each at its own rate, so every entity's matrices change every frame.
pub fn write_many_cubes(folder: &Path, count: usize, animated: bool) -> std::io::Result<PathBuf> {
    std::fs::write(folder.join("cube.obj"), CUBE_OBJ)?;
    std::fs::write(folder.join("octahedron.obj"), OCTAHEDRON_OBJ)?;
    let side = (count as f64).sqrt().ceil().max(1.0) as usize;
    let spacing = 2.0;
    let half = (side - 1) as f64 * spacing / 2.0;
    // Straight down would need an up vector other than +y; a slight tilt sees the same grid.
    let height = 1.2 * half + 4.0;
    let mut scene = String::with_capacity(count * 140 + 400);
    let _ = write!(
        scene,
        "// {count} objects in a {side}x{side} grid, written by phong bench entities\n\
         Scene(\n    camera: (eye: (0, {height}, {tilt}), target: (0, 0, 0), fov_y: 80, near: 0.5, far: {far}),\n    \
         lights: [Directional(direction: (-0.3, -1, -0.5), diffuse: (0.9, 0.9, 0.9))],\n    objects: [\n",
        tilt = 0.2 * height,
        far = 4.0 * height,
    );
    for i in 0..count {
        let (row, column) = (i / side, i % side);
        let x = column as f64 * spacing - half;
        let z = row as f64 * spacing - half;
        let mesh = if i % 3 == 2 { "octahedron" } else { "cube" };
        let preset = PRESETS[i % PRESETS.len()];
        let _ = write!(
            scene,
            "        (obj: \"{mesh}.obj\", material: Preset(\"{preset}\"), transform: (translate: ({x}, 0, {z}))"
        );
        if animated {
            let period = 3.0 + (i % 11) as f64 * 0.5;
            let _ = write!(
                scene,
                ", animations: [Spin(axis: (0, 1, 0), period: {period})]"
            );
        }
        scene.push_str("),\n");
    }
    scene.push_str("    ],\n)\n");
    let path = folder.join(format!("many_cubes_{count}.ron"));
    std::fs::write(&path, scene)?;
    Ok(path)
}

/// One OBJ of `count` cubes in a square grid, each a group of its own and so a part with a
/// mesh of its own: what the draws of a scene of many distinct meshes cost (a model of many
/// pieces, as an architectural or CAD export is).
pub fn many_parts_obj(count: usize) -> String {
    let side = (count as f64).sqrt().ceil().max(1.0) as usize;
    let mut obj = String::with_capacity(count * 300);
    let _ = writeln!(
        obj,
        "# {count} cubes, each its own group, written by phong bench frame"
    );
    for i in 0..count {
        let (x, z) = ((i % side) as f64 * 2.0, (i / side) as f64 * 2.0);
        let _ = writeln!(obj, "g part_{i}");
        for corner in 0..8 {
            let (dx, dy, dz) = (corner & 1, (corner >> 1) & 1, (corner >> 2) & 1);
            let _ = writeln!(obj, "v {} {dy} {}", x + f64::from(dx), z + f64::from(dz));
        }
        let first = 8 * i + 1;
        for face in [
            [0, 2, 3, 1],
            [4, 5, 7, 6],
            [0, 1, 5, 4],
            [2, 6, 7, 3],
            [0, 4, 6, 2],
            [1, 3, 7, 5],
        ] {
            let _ = writeln!(
                obj,
                "f {} {} {} {}",
                first + face[0],
                first + face[1],
                first + face[2],
                first + face[3]
            );
        }
    }
    obj
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_grid_loads_with_every_object_in_view_and_no_warnings() {
        let dir = tempfile::tempdir().unwrap();
        let path = write_many_cubes(dir.path(), 50, true).unwrap();
        let scene = crate::assets::load_scene(&path).unwrap();
        assert_eq!(scene.objects.len(), 50);
        // 34 cubes of 12 triangles and 16 octahedra of 8.
        assert_eq!(scene.triangle_count(), 34 * 12 + 16 * 8);
        assert!(scene.objects.iter().all(|o| o.animations.len() == 1));
        // The view warnings would name any object behind, beside or beyond the camera.
        assert!(scene.warnings.is_empty(), "{:?}", scene.warnings);
    }

    #[test]
    fn many_parts_are_each_a_cube_of_their_own() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("parts.obj");
        std::fs::write(&path, many_parts_obj(30)).unwrap();
        let model = crate::assets::load_scene(&path).unwrap();
        let parts = &model.objects[0].parts;
        assert_eq!(parts.len(), 30);
        let mut corners = std::collections::HashSet::new();
        for part in parts {
            assert_eq!(part.mesh.triangle_count(), 12);
            let (lo, hi) = part.mesh.bounds().unwrap();
            assert_eq!(hi - lo, glam::Vec3::ONE, "{}", part.name);
            corners.insert(lo.to_array().map(f32::to_bits));
        }
        assert_eq!(corners.len(), 30, "each cube in a place of its own");
        assert!(model.warnings.is_empty(), "{:?}", model.warnings);
    }
}

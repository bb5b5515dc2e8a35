//! Helpers shared by the integration tests: scenes written into a temp folder, rendering, and
//! pixel access.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

pub mod x11;

use image::RgbaImage;
use phong::assets::{self, LoadedScene};
use phong::render::{self, RenderSettings};

pub fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// A temp folder holding the given files.
pub fn folder_with(files: &[(&str, &str)]) -> tempfile::TempDir {
    let dir = tempfile::tempdir().expect("temp folder");
    for (name, text) in files {
        let path = dir.path().join(name);
        std::fs::create_dir_all(path.parent().unwrap()).unwrap();
        std::fs::write(path, text).unwrap();
    }
    dir
}

/// A private runtime folder for child processes, so Mesa does not print "XDG_RUNTIME_DIR is
/// invalid" among the messages a test reads: the one the environment names, or one made once.
pub fn runtime_dir() -> PathBuf {
    if let Some(dir) = std::env::var_os("XDG_RUNTIME_DIR") {
        return PathBuf::from(dir);
    }
    static DIR: std::sync::OnceLock<PathBuf> = std::sync::OnceLock::new();
    DIR.get_or_init(|| {
        let dir = std::env::temp_dir().join(format!("phong-tests-runtime-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            std::fs::set_permissions(&dir, std::fs::Permissions::from_mode(0o700)).unwrap();
        }
        dir
    })
    .clone()
}

/// Every file under `folder` (in its subfolders too) whose name ends in `.{extension}`, sorted.
pub fn files_under(folder: &Path, extension: &str) -> Vec<PathBuf> {
    let mut files = Vec::new();
    for entry in std::fs::read_dir(folder).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            files.extend(files_under(&path, extension));
        } else if path.extension().is_some_and(|e| e == extension) {
            files.push(path);
        }
    }
    files.sort();
    files
}

pub fn load(path: &Path) -> LoadedScene {
    match assets::load_scene(path) {
        Ok(scene) => scene,
        Err(problems) => panic!("{problems}"),
    }
}

/// A renderer of `scene` on a fresh headless device, for tests that look into it after a frame.
pub fn renderer(scene: &LoadedScene, width: u32, height: u32, msaa: u32) -> render::SceneRenderer {
    let settings = RenderSettings::sized(width, height, msaa);
    render::SceneRenderer::new(render::Gpu::headless().expect("a device"), scene, settings)
        .expect("a renderer")
}

pub fn render(scene: &LoadedScene, width: u32, height: u32, msaa: u32) -> RgbaImage {
    render::render_scene(scene, RenderSettings::sized(width, height, msaa)).expect("render")
}

/// A pixel as 0..=1 floats.
pub fn pixel(image: &RgbaImage, x: u32, y: u32) -> [f64; 3] {
    let p = image.get_pixel(x, y).0;
    [p[0], p[1], p[2]].map(|c| f64::from(c) / 255.0)
}

/// A pixel at a fraction of the image's width and height.
pub fn pixel_at(image: &RgbaImage, fx: f64, fy: f64) -> [f64; 3] {
    let x = (fx * f64::from(image.width())) as u32;
    let y = (fy * f64::from(image.height())) as u32;
    pixel(image, x, y)
}

/// Asserts every channel within `tolerance` of the expected value.
pub fn assert_close(actual: [f64; 3], expected: [f64; 3], tolerance: f64, what: &str) {
    for c in 0..3 {
        assert!(
            (actual[c] - expected[c]).abs() <= tolerance,
            "{what}: channel {c} is {:.4}, expected {:.4} (±{tolerance:.4}); pixel {actual:.4?} vs {expected:.4?}",
            actual[c],
            expected[c]
        );
    }
}

/// A unit quad in the z = 0 plane, facing +z (counter-clockwise seen from +z), with UVs.
pub const QUAD_OBJ: &str = "\
v -1 -1 0
v 1 -1 0
v 1 1 0
v -1 1 0
vt 0 0
vt 1 0
vt 1 1
vt 0 1
g quad
f 1/1 2/2 3/3 4/4
";

/// Runs the `phong` binary in `cwd`; a panic fails the test whatever the command.
pub fn phong<A: AsRef<std::ffi::OsStr> + std::fmt::Debug>(cwd: &Path, args: &[A]) -> Output {
    let output = Command::new(env!("CARGO_BIN_EXE_phong"))
        .args(args)
        .current_dir(cwd)
        .env("XDG_RUNTIME_DIR", runtime_dir())
        .output()
        .expect("run phong");
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(
        !stderr.contains("panicked"),
        "phong {args:?} panicked:\n{stderr}"
    );
    output
}

pub fn stdout(output: &Output) -> String {
    String::from_utf8_lossy(&output.stdout).into_owned()
}

pub fn stderr(output: &Output) -> String {
    String::from_utf8_lossy(&output.stderr).into_owned()
}

/// An OBJ of one polygon in z = 0 through `outline`, in order.
pub fn polygon_obj(outline: &[[f64; 2]]) -> String {
    let mut obj: String = outline
        .iter()
        .map(|[x, y]| format!("v {x} {y} 0\n"))
        .collect();
    let corners: Vec<String> = (1..=outline.len()).map(|k| k.to_string()).collect();
    obj.push_str(&format!("f {}\n", corners.join(" ")));
    obj
}

/// Whether `p` is inside `outline` by the even-odd rule (a bridge edge, run both ways, crosses
/// nothing), worked out from the outline alone; and its distance to the nearest edge.
pub fn inside_polygon(outline: &[[f64; 2]], p: [f64; 2]) -> (bool, f64) {
    let (mut inside, mut nearest) = (false, f64::INFINITY);
    for (k, &a) in outline.iter().enumerate() {
        let b = outline[(k + 1) % outline.len()];
        if (a[1] > p[1]) != (b[1] > p[1])
            && p[0] < a[0] + (p[1] - a[1]) / (b[1] - a[1]) * (b[0] - a[0])
        {
            inside = !inside;
        }
        let (a, b, p) = (
            glam::DVec2::from(a),
            glam::DVec2::from(b),
            glam::DVec2::from(p),
        );
        let t = ((p - a).dot(b - a) / (b - a).length_squared()).clamp(0.0, 1.0);
        nearest = nearest.min(p.distance(a + (b - a) * t));
    }
    (inside, nearest)
}

/// A unit cube from (-0.5, 0, -0.5) to (0.5, 1, 0.5), standing on y = 0, faces outward.
pub const CUBE_ON_FLOOR_OBJ: &str = "\
v -0.5 0 -0.5
v 0.5 0 -0.5
v 0.5 1 -0.5
v -0.5 1 -0.5
v -0.5 0 0.5
v 0.5 0 0.5
v 0.5 1 0.5
v -0.5 1 0.5
g cube
f 1 4 3 2
f 5 6 7 8
f 1 5 8 4
f 2 3 7 6
f 4 8 7 3
f 1 2 6 5
";

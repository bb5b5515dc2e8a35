//! The `phong` binary as a user meets it: outputs, exit codes, and the errors bad input gets.

mod common;

use std::path::Path;
use std::process::Command;

use common::{QUAD_OBJ, folder_with, phong, stderr, stdout};

/// Runs a command that must fail on bad input: exit code 2 and every `expected` in stderr.
fn assert_input_error(cwd: &Path, args: &[&str], expected: &[&str]) {
    let output = phong(cwd, args);
    let text = stderr(&output);
    assert_eq!(output.status.code(), Some(2), "phong {args:?}:\n{text}");
    for e in expected {
        assert!(text.contains(e), "phong {args:?}: missing {e:?} in\n{text}");
    }
}

const GOOD_SCENE: &str = "Scene(camera: (eye: (0, 0, 3), target: (0, 0, 0)),
    lights: [Point(position: (0, 0, 2))],
    objects: [(obj: \"quad.obj\", material: Preset(\"ruby\"))])";

#[test]
fn render_without_arguments_writes_the_built_in_cornell_box_here() {
    let dir = tempfile::tempdir().unwrap();
    let output = phong(dir.path(), &["render", "--width", "80", "--height", "60"]);
    assert!(output.status.success(), "{}", stderr(&output));
    let image = image::open(dir.path().join("cornell_box.png")).unwrap();
    assert_eq!((image.width(), image.height()), (80, 60));
}

#[test]
fn render_names_the_output_after_the_scene_or_takes_dash_o() {
    let dir = folder_with(&[("quad.obj", QUAD_OBJ), ("my_scene.ron", GOOD_SCENE)]);
    let output = phong(
        dir.path(),
        &[
            "render",
            "my_scene.ron",
            "--width",
            "40",
            "--height",
            "30",
            "--msaa",
            "1",
        ],
    );
    assert!(output.status.success(), "{}", stderr(&output));
    assert!(dir.path().join("my_scene.png").exists());
    let output = phong(
        dir.path(),
        &[
            "render",
            "my_scene.ron",
            "-o",
            "other.png",
            "--width",
            "40",
            "--height",
            "30",
        ],
    );
    assert!(output.status.success(), "{}", stderr(&output));
    assert!(dir.path().join("other.png").exists());
}

#[test]
fn bad_arguments_are_input_errors() {
    let dir = tempfile::tempdir().unwrap();
    assert_input_error(
        dir.path(),
        &["render", "--msaa", "2"],
        &["--msaa 2 is not supported: use 1 or 4"],
    );
    assert_input_error(
        dir.path(),
        &["render", "--width", "0"],
        &["0x600 is not a usable size"],
    );
    assert_input_error(
        dir.path(),
        &["render", "--time", "NaN"],
        &["--time NaN must be a finite number"],
    );
    // Negative values reach their own messages, not clap's advice to write `-- -1`.
    for (args, said) in [
        (
            &["render", "--time", "-1"][..],
            "--time -1 must be a finite number of seconds, 0 or more",
        ),
        (
            &["view", "--time", "-0.5"],
            "--time -0.5 must be a finite number of seconds, 0 or more",
        ),
        (
            &["render", "--frames", "3", "--fps", "-30"],
            "--fps -30 must be a finite number of frames per second",
        ),
        (
            &["render", "--frames", "-3..2"],
            "\"-3\" is not a frame number",
        ),
        (
            &["view", "--frames", "5..9"],
            "\"5..9\" is not a number of frames: view draws N frames",
        ),
        (
            &["render", "--turntable", "-1s"],
            "\"-1s\" is not a time above 0",
        ),
        // A benchmark's inputs are loaded before it measures anything, and said as every
        // command says them.
        (
            &["bench", "load", "nothere.obj"],
            "nothere.obj: error: cannot read OBJ file: no such file",
        ),
        (
            &["bench", "frame", "."],
            ".: error: cannot read scene file: a folder, not a regular file",
        ),
        (
            &["bench", "reload", "--obj", "nothere.obj"],
            "nothere.obj: error: cannot read OBJ file: no such file",
        ),
        // Sizes are bounded before anything is allocated for them.
        (
            &["bench", "entities", "--counts", "10,0"],
            "invalid value '0' for '--counts <COUNTS>': a whole number from 1 to 2000000",
        ),
        (
            &["bench", "entities", "--counts", "100000000"],
            "invalid value '100000000' for '--counts <COUNTS>': a whole number from 1 to 2000000",
        ),
        (
            &["bench", "load", "--triangles", "1000000000"],
            "invalid value '1000000000' for '--triangles <TRIANGLES>': a whole number from 1 to 20000000",
        ),
        (
            &["bench", "frame", "--parts", "100000000"],
            "invalid value '100000000' for '--parts <PARTS>': a whole number from 0 to 1000000",
        ),
        (
            &["bench", "frame", "--frames", "0"],
            "invalid value '0' for '--frames <FRAMES>': a whole number from 1 to 100000",
        ),
    ] {
        assert_input_error(dir.path(), args, &[said]);
    }
}

#[test]
fn a_missing_scene_is_named() {
    let dir = tempfile::tempdir().unwrap();
    assert_input_error(
        dir.path(),
        &["render", "nowhere.ron"],
        &["nowhere.ron: error: cannot read scene file"],
    );
    // A bare model has no scene file to point into.
    let output = phong(dir.path(), &["check", "nowhere.obj"]);
    assert_eq!(output.status.code(), Some(2));
    assert_eq!(
        stderr(&output),
        "nowhere.obj: error: cannot read OBJ file: no such file\n"
    );
}

#[test]
fn malformed_ron_names_line_and_column() {
    let dir = folder_with(&[(
        "broken.ron",
        "Scene(\n  camera: (eye: (0, 0, 3), target: (0, 0, 0)),\n  lights: [Point(position: (0, 0))],\n)",
    )]);
    assert_input_error(dir.path(), &["check", "broken.ron"], &["broken.ron:3:"]);
}

#[test]
fn malformed_obj_names_its_line() {
    let dir = folder_with(&[
        ("bad.obj", "v 0 0 0\nv 1 0 0\nf 1 2 3\n"),
        (
            "scene.ron",
            "Scene(camera: (eye: (0, 0, 3), target: (0, 0, 0)), objects: [(obj: \"bad.obj\")])",
        ),
    ]);
    assert_input_error(
        dir.path(),
        &["render", "scene.ron"],
        &["bad.obj:3: error: face vertex '3': vertex index 3 is out of range (2 defined so far)"],
    );
}

#[test]
fn malformed_mtl_and_missing_mtl_are_named() {
    let dir = folder_with(&[
        ("a.obj", &format!("mtllib a.mtl\nusemtl red\n{QUAD_OBJ}")),
        ("a.mtl", "newmtl red\nKd 1 zero 0\n"),
        ("b.obj", &format!("mtllib nothing.mtl\n{QUAD_OBJ}")),
        (
            "scene.ron",
            "Scene(camera: (eye: (0, 0, 3), target: (0, 0, 0)), objects: [(obj: \"a.obj\"), (obj: \"b.obj\")])",
        ),
    ]);
    assert_input_error(
        dir.path(),
        &["check", "scene.ron"],
        &[
            "a.mtl:2: error: Kd component 'zero' is not a number",
            // A model shipped without its MTL loads, as peers load it.
            "nothing.mtl: warning: cannot read MTL file (mtllib on b.obj:1): no such file; the materials it would define are missing",
        ],
    );
}

#[test]
fn a_missing_texture_names_the_file_and_the_material() {
    let dir = folder_with(&[
        ("quad.obj", QUAD_OBJ),
        (
            "scene.ron",
            "Scene(camera: (eye: (0, 0, 3), target: (0, 0, 0)),
                objects: [(obj: \"quad.obj\", material: Inline(diffuse: (1, 1, 1), texture: \"wood.png\"))])",
        ),
    ]);
    // Drawn without it, as peers draw a model whose texture is missing, and said.
    let output = phong(dir.path(), &["render", "scene.ron"]);
    assert!(output.status.success(), "{}", stderr(&output));
    assert!(
        stderr(&output).contains(
            "wood.png: warning: cannot read texture: no such file (diffuse texture of material 'quad/quad'); drawn without it"
        ),
        "{}",
        stderr(&output)
    );
    // --strict makes it an error, as every warning.
    assert_input_error(
        dir.path(),
        &["render", "scene.ron", "--strict"],
        &[
            "wood.png: error: cannot read texture: no such file (diffuse texture of material 'quad/quad')",
        ],
    );
    assert_input_error(
        dir.path(),
        &["check", "scene.ron", "--strict"],
        &["wood.png: error: cannot read texture"],
    );
}

#[test]
fn an_unknown_preset_suggests_the_nearest() {
    let dir = folder_with(&[
        ("quad.obj", QUAD_OBJ),
        ("seed.obj", &format!("{QUAD_OBJ}material rubi\n")),
        (
            "scene.ron",
            "Scene(camera: (eye: (0, 0, 3), target: (0, 0, 0)),
                objects: [(obj: \"quad.obj\", material: Preset(\"goldd\")), (obj: \"seed.obj\")])",
        ),
    ]);
    assert_input_error(
        dir.path(),
        &["check", "scene.ron"],
        &[
            "unknown material preset 'goldd' (did you mean gold?)",
            "seed.obj:11: error: unknown material preset 'rubi' (did you mean ruby?)",
        ],
    );
}

#[test]
fn a_part_override_for_a_part_that_does_not_exist_lists_the_parts() {
    let dir = folder_with(&[
        ("quad.obj", QUAD_OBJ),
        (
            "scene.ron",
            "Scene(camera: (eye: (0, 0, 3), target: (0, 0, 0)),
                objects: [(obj: \"quad.obj\", parts: {\"qaud\": Preset(\"gold\")})])",
        ),
    ]);
    assert_input_error(
        dir.path(),
        &["check", "scene.ron"],
        &["no part named 'qaud'", "(its parts: quad)"],
    );
}

#[test]
fn nan_in_a_scene_is_refused_with_the_field() {
    let dir = folder_with(&[(
        "scene.ron",
        "Scene(camera: (eye: (0, 0, 3), target: (0, 0, 0)), lights: [Point(position: (0, NaN, 1))])",
    )]);
    assert_input_error(
        dir.path(),
        &["render", "scene.ron"],
        &["scene.ron: error: lights[0].position [0.0, NaN, 1.0] is not finite"],
    );
}

#[test]
fn check_passes_a_good_scene_and_lists_every_problem_of_a_bad_one() {
    let dir = folder_with(&[
        ("quad.obj", QUAD_OBJ),
        ("good.ron", GOOD_SCENE),
        (
            "bad.ron",
            "Scene(camera: (eye: (0, 0, 3), target: (0, 0, 0)),
                objects: [(obj: \"missing.obj\"), (obj: \"quad.obj\", material: Preset(\"unobtainium\")), (obj: \"gone.obj\")])",
        ),
    ]);
    let output = phong(dir.path(), &["check", "good.ron"]);
    assert_eq!(output.status.code(), Some(0), "{}", stderr(&output));
    assert!(
        stdout(&output).contains("good.ron: ok (1 object, 1 part, 2 triangles, 1 light"),
        "{}",
        stdout(&output)
    );
    let output = phong(dir.path(), &["check", "bad.ron"]);
    assert_eq!(output.status.code(), Some(2));
    assert_eq!(
        stderr(&output).matches("error: ").count(),
        3,
        "{}",
        stderr(&output)
    );
}

#[test]
fn inspect_lists_entities_with_materials_and_their_sources() {
    let dir = tempfile::tempdir().unwrap();
    let output = phong(dir.path(), &["inspect"]);
    assert!(output.status.success());
    let text = stdout(&output);
    // entity, object (two words), triangles, material, source.
    let columns = |name: &str| -> Vec<String> {
        text.lines()
            .find(|l| l.starts_with(&format!("{name} ")))
            .unwrap_or_else(|| panic!("no line for {name} in\n{text}"))
            .split_whitespace()
            .map(str::to_string)
            .collect()
    };
    assert_eq!(
        columns("tallBox")[3..],
        ["12", "gold", "preset,", "scene", "file"]
    );
    assert_eq!(
        columns("leftWall")[3..],
        [
            "2",
            "leftWall",
            "MTL",
            "<builtin>/assets/cornell_box/CornellBox-Original.mtl"
        ]
    );
    assert!(text.contains("light 0: point at (0, 1.5, 0.9)"), "{text}");
    assert!(
        !text.contains("textures"),
        "an untextured scene lists none:\n{text}"
    );
    let seed = common::repo().join("scenes/seed_cornell_box.ron");
    let text = stdout(&phong(dir.path(), &["inspect", seed.to_str().unwrap()]));
    assert!(text.contains("preset, `material` line"), "{text}");
    // Four crates share one image: one line, its size as the PNG's header says.
    let crates = common::repo().join("scenes/textured_crates.ron");
    let text = stdout(&phong(dir.path(), &["inspect", crates.to_str().unwrap()]));
    let png = common::repo().join("assets/crate/crate.png");
    let (width, height) = image::image_dimensions(&png).unwrap();
    assert!(
        text.contains(&format!(
            "textures\n  {}: {width}x{height}, diffuse map of crate\nlights",
            png.display()
        )),
        "{text}"
    );
    assert!(!text.contains("vertex colours"), "{text}");
    // A part whose positions carry colours says so.
    let cube = common::repo().join("tests/fixtures/assimp/cube_with_vertexcolors.obj");
    let text = stdout(&phong(dir.path(), &["inspect", cube.to_str().unwrap()]));
    let part = text
        .lines()
        .find(|l| l.starts_with("cube "))
        .unwrap_or_default();
    assert!(part.ends_with(", vertex colours"), "{text}");
    // Normal-mapped parts say so, and a height map says it was made a normal map.
    let bumpy = common::repo().join("scenes/normal_maps.ron");
    let text = stdout(&phong(dir.path(), &["inspect", bumpy.to_str().unwrap()]));
    for part in ["bumps ", "grooves ", "Sphere "] {
        let line = text.lines().find(|l| l.starts_with(part));
        assert!(
            line.is_some_and(|l| l.ends_with(", normal-mapped")),
            "{part}: {text}"
        );
    }
    assert!(
        text.contains(
            "grooves.png: 128x128, height map (bump, times 4) made the normal map of grooves"
        ),
        "{text}"
    );
}

#[test]
fn materials_prints_the_24_presets_with_their_numbers() {
    let dir = tempfile::tempdir().unwrap();
    let text = stdout(&phong(dir.path(), &["materials"]));
    assert_eq!(text.lines().count(), 25);
    let ruby = text.lines().find(|l| l.starts_with("ruby")).unwrap();
    assert!(
        ruby.contains("0.1745 0.01175 0.01175") && ruby.trim_end().ends_with("76.800"),
        "{ruby}"
    );
}

#[test]
fn view_without_a_display_points_to_render() {
    let dir = tempfile::tempdir().unwrap();
    let output = Command::new(env!("CARGO_BIN_EXE_phong"))
        .args(["view", "--frames", "1"])
        .current_dir(dir.path())
        .env_remove("DISPLAY")
        .env_remove("WAYLAND_DISPLAY")
        .output()
        .unwrap();
    assert_eq!(output.status.code(), Some(1));
    let text = stderr(&output);
    assert!(
        text.contains("cannot open a window: no display") && text.contains("use `phong render`"),
        "{text}"
    );

    // A display that is not there: the message names it, not a path into winit's source.
    let output = Command::new(env!("CARGO_BIN_EXE_phong"))
        .args(["view", "--frames", "1"])
        .current_dir(dir.path())
        .env("DISPLAY", ":4242")
        .env_remove("WAYLAND_DISPLAY")
        .output()
        .unwrap();
    assert_eq!(output.status.code(), Some(1));
    let text = stderr(&output);
    assert!(
        text.starts_with("phong: error: cannot open a window: ")
            && text.contains("(DISPLAY=:4242)")
            && !text.contains(".rs:"),
        "{text}"
    );
}

#[test]
fn an_oversized_or_undecodable_texture_is_refused_before_the_gpu_sees_it() {
    let dir = folder_with(&[
        ("quad.obj", QUAD_OBJ),
        ("broken.png", "not a png"),
        (
            "scene.ron",
            "Scene(camera: (eye: (0, 0, 3), target: (0, 0, 0)), objects: [
                (obj: \"quad.obj\", material: Inline(diffuse: (1, 1, 1), texture: \"wide.png\")),
                (obj: \"quad.obj\", material: Inline(diffuse: (1, 1, 1), texture: \"broken.png\")),
            ])",
        ),
    ]);
    // Wider than any graphics device's textures.
    image::RgbaImage::new(100_000, 1)
        .save(dir.path().join("wide.png"))
        .unwrap();
    assert_input_error(
        dir.path(),
        &["check", "scene.ron"],
        &[
            // Too large for any device: the scene must change.
            "wide.png: error: texture is 100000x1: each side must be 1..=",
            // Not an image: the part is drawn without it.
            "broken.png: warning: cannot decode texture",
        ],
    );
}

#[test]
fn check_reports_every_warning_render_prints_in_one_diagnostic_format_and_quiet_silences_them() {
    let dir = folder_with(&[
        ("quad.obj", QUAD_OBJ),
        (
            "scene.ron",
            "Scene(camera: (eye: (0, 0, 3), target: (0, 0, 0)), objects: [(obj: \"quad.obj\", transform: (scale: (1, 0, 1))), (obj: \"quad.obj\", transform: (scale: 0.5))])",
        ),
    ]);
    let expected = [
        "scene.ron: warning: the scene has no lights",
        "scene.ron: warning: objects[0] (quad) transform: the model matrix is singular",
    ];
    let check = phong(dir.path(), &["check", "scene.ron"]);
    let render = phong(
        dir.path(),
        &["render", "scene.ron", "--width", "8", "--height", "8"],
    );
    for output in [&check, &render] {
        assert!(output.status.success(), "{}", stderr(output));
        // Phong's own lines: a graphics driver may add some of its own.
        let lines: Vec<&str> = stderr(output)
            .leak()
            .lines()
            .filter(|l| l.starts_with("scene.ron"))
            .collect();
        assert_eq!(lines.len(), 2, "each warning once: {lines:#?}");
        for (line, expected) in lines.iter().zip(expected) {
            assert!(line.starts_with(expected), "{line:?}");
        }
    }
    assert!(
        stdout(&check).contains("ok (2 objects, 2 parts, 4 triangles, 0 lights, 2 warnings)"),
        "{}",
        stdout(&check)
    );
    let quiet = phong(dir.path(), &["check", "-q", "scene.ron"]);
    assert!(
        quiet.status.success() && stderr(&quiet).is_empty(),
        "{}",
        stderr(&quiet)
    );
}

#[test]
fn verbose_says_what_phong_does_without_the_graphics_libraries_noise() {
    let dir = tempfile::tempdir().unwrap();
    let output = Command::new(env!("CARGO_BIN_EXE_phong"))
        .args(["-vv", "render", "--width", "8", "--height", "8"])
        .current_dir(dir.path())
        .env("XDG_RUNTIME_DIR", common::runtime_dir())
        .env_remove("RUST_LOG")
        .output()
        .unwrap();
    let text = stderr(&output);
    assert!(output.status.success(), "{text}");
    assert!(text.contains("phong: info: graphics adapter:"), "{text}");
    let foreign: Vec<&str> = text
        .lines()
        .filter(|l| !l.starts_with("phong: ") && !l.contains(": warning: "))
        .collect();
    assert!(foreign.is_empty(), "only phong's own lines: {foreign:#?}");
}

#[test]
fn every_argument_of_every_subcommand_is_described_in_its_help() {
    let dir = tempfile::tempdir().unwrap();
    for command in [
        "render", "view", "inspect", "check", "init", "report", "bench",
    ] {
        let output = phong(dir.path(), &[command, "--help"]);
        let text = stdout(&output);
        assert!(output.status.success(), "{text}");
        // clap's long help puts each argument on a line of its own (indented 2 or 6) and its
        // description on the lines after (indented 10); one without a description is followed
        // by a blank line or by its default alone.
        let lines: Vec<&str> = text.lines().collect();
        let indent = |l: &str| l.len() - l.trim_start().len();
        let bare: Vec<&str> = lines
            .iter()
            .enumerate()
            .filter(|(i, l)| {
                let is_argument = indent(l) <= 6 && l.trim_start().starts_with(['-', '[', '<']);
                let described = lines.get(i + 1).is_some_and(|next| {
                    indent(next) >= 10
                        && !next.trim().is_empty()
                        && !next.trim().starts_with("[default")
                });
                // Where every description is short, clap writes it on the same line.
                let same_line = l.trim().split_once("  ").is_some_and(|(_, d)| {
                    !d.trim().is_empty() && !d.trim().starts_with("[default")
                });
                is_argument && !described && !same_line
            })
            .map(|(_, l)| l.trim())
            .collect();
        assert!(
            bare.is_empty(),
            "phong {command} --help: undescribed {bare:?}"
        );
    }
}

#[test]
fn the_stability_suite_refuses_a_scene_and_an_output_it_would_ignore() {
    let dir = tempfile::tempdir().unwrap();
    for args in [
        &["report", "--stability", "scene.ron"][..],
        &["report", "--stability", "--out", "x"],
    ] {
        let output = phong(dir.path(), args);
        assert_eq!(output.status.code(), Some(2), "{args:?}");
        assert!(
            stderr(&output).contains("cannot be used with"),
            "{}",
            stderr(&output)
        );
    }
}

#[test]
fn inspect_prints_numbers_as_the_scene_wrote_them_and_each_objects_bounds() {
    let dir = folder_with(&[
        ("quad.obj", QUAD_OBJ),
        (
            "scene.ron",
            "Scene(camera: (eye: (0, 0, 3), target: (0, 0, 0)),
                lights: [Point(position: (0.1, -0.4, 0.3), ambient: (0.3, 0.3, 0.3)), Directional(direction: (0, -1, -1))],
                objects: [(obj: \"quad.obj\", transform: (translate: (0, 0, -0.4), scale: 0.5))])",
        ),
    ]);
    let output = phong(dir.path(), &["inspect", "scene.ron"]);
    let text = stdout(&output);
    assert!(output.status.success(), "{}", stderr(&output));
    for expected in [
        "point at (0.1, -0.4, 0.3), attenuation none, ambient (0.3, 0.3, 0.3)",
        "directional along (0, -1, -1)",
        "1 part, groups read standard, bounds (-0.5, -0.5, -0.4) to (0.5, 0.5, -0.4)",
    ] {
        assert!(text.contains(expected), "missing {expected:?} in\n{text}");
    }
}

#[test]
fn the_materials_table_keeps_its_columns_aligned() {
    let output = phong(Path::new("."), &["materials"]);
    let text = stdout(&output);
    let lines: Vec<&str> = text.lines().collect();
    let header = lines[0];
    let columns: Vec<usize> = ["ambient", "diffuse", "specular"]
        .iter()
        .map(|c| header.find(c).unwrap())
        .collect();
    for line in &lines[1..] {
        for &at in &columns {
            let (before, here) = (line.as_bytes()[at - 1], line.as_bytes()[at]);
            assert!(
                before == b' ' && here.is_ascii_digit(),
                "a column does not start at {at}: {line:?}"
            );
        }
        assert_eq!(line.len(), header.len(), "{line:?}");
    }
    assert_eq!(lines.len(), 25);
}

#[test]
fn bench_load_reads_a_generated_obj_with_both_readers_and_prints_their_ratio() {
    let dir = tempfile::tempdir().unwrap();
    let output = phong(dir.path(), &["bench", "load", "--triangles", "2000"]);
    let table = stdout(&output);
    assert!(output.status.success(), "{}", stderr(&output));
    let row = table
        .lines()
        .find(|l| l.starts_with("| generated.obj"))
        .unwrap_or_else(|| panic!("no row for the generated OBJ:\n{table}"));
    let cells: Vec<&str> = row.split('|').map(str::trim).collect();
    // 2 triangles a quad, on the smallest square grid holding 2000: 32 x 32.
    assert_eq!(
        cells[3], "2048",
        "its triangles, as the engine read them: {row}"
    );
    let ratio: f64 = cells[8].parse().unwrap();
    assert!(ratio > 0.0 && ratio.is_finite(), "{row}");
}

/// Files the engine reads that tobj's own code cannot: a one-value colour in the MTL (tobj's
/// MTL reader panics on it) and faces with and without texture coordinates (tobj's arrays are
/// then short of some).
#[test]
fn bench_load_measures_files_tobj_reads_only_in_part() {
    let dir = folder_with(&[
        ("grey.mtl", "newmtl grey\nKd 0.5\n"),
        (
            "grey.obj",
            "mtllib grey.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl grey\nf 1 2 3\n",
        ),
        (
            "mixed.obj",
            "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nf 1/1 2/1 3/1\nf 1 2 3\n",
        ),
    ]);
    let args = ["bench", "load", "grey.obj", "mixed.obj", "--triangles", "2"];
    let output = phong(dir.path(), &args);
    let table = stdout(&output);
    assert!(output.status.success(), "{}", stderr(&output));
    for (file, triangles) in [("grey.obj", "1"), ("mixed.obj", "2")] {
        let row = table
            .lines()
            .find(|l| l.starts_with(&format!("| {file} ")))
            .unwrap_or_else(|| panic!("no row for {file}:\n{table}"));
        assert_eq!(
            row.split('|').map(str::trim).nth(3),
            Some(triangles),
            "{row}"
        );
    }
}

#[test]
fn check_and_inspect_open_no_graphics_device_unless_a_limit_asks_for_one() {
    let dir = folder_with(&[
        ("quad.obj", QUAD_OBJ),
        (
            "scene.ron",
            "Scene(camera: (eye: (0, 0, 3), target: (0, 0, 0)), objects: [(obj: \"quad.obj\")])",
        ),
        (
            "wide.ron",
            "Scene(camera: (eye: (0, 0, 3), target: (0, 0, 0)), objects: [
                (obj: \"quad.obj\", material: Inline(diffuse: (1, 1, 1), texture: \"wide.png\"))])",
        ),
    ]);
    // Past WebGPU's default 8192 a side, within what lavapipe and desktop GPUs take.
    image::RgbaImage::new(9000, 1)
        .save(dir.path().join("wide.png"))
        .unwrap();
    let run = |args: &[&str], backend: Option<&str>| {
        let mut command = Command::new(env!("CARGO_BIN_EXE_phong"));
        command
            .args(args)
            .current_dir(dir.path())
            .env("XDG_RUNTIME_DIR", common::runtime_dir());
        if let Some(backend) = backend {
            command.env("WGPU_BACKEND", backend);
        }
        command.output().unwrap()
    };
    for command in ["check", "inspect"] {
        // -v logs the adapter whenever a device is made.
        let output = run(&["-v", command, "scene.ron"], None);
        assert!(output.status.success(), "{}", stderr(&output));
        assert!(
            !stderr(&output).contains("graphics adapter"),
            "{command} opened a device:\n{}",
            stderr(&output)
        );
        // Nor needs one: with no backend at all it still answers.
        let output = run(&[command, "scene.ron"], Some("bogus"));
        assert!(output.status.success(), "{}", stderr(&output));
    }
    // The wide texture is past the defaults: the device is asked, and takes it.
    let output = run(&["-v", "check", "wide.ron"], None);
    assert!(output.status.success(), "{}", stderr(&output));
    assert!(
        stderr(&output).contains("graphics adapter"),
        "{}",
        stderr(&output)
    );
}

#[test]
fn without_a_runtime_folder_phong_prints_only_its_own_lines() {
    // Where XDG_RUNTIME_DIR is unset (a container, a CI job), Mesa would begin every command
    // with "error: XDG_RUNTIME_DIR is invalid or not set in the environment."
    let dir = tempfile::tempdir().unwrap();
    for args in [
        &["render", "--width", "32", "--height", "24"][..],
        &[
            "-v",
            "render",
            "--width",
            "32",
            "--height",
            "24",
            "-o",
            "again.png",
        ],
    ] {
        let output = Command::new(env!("CARGO_BIN_EXE_phong"))
            .args(args)
            .current_dir(dir.path())
            .env_remove("XDG_RUNTIME_DIR")
            .env_remove("DISPLAY")
            .env_remove("WAYLAND_DISPLAY")
            .output()
            .unwrap();
        let said = stderr(&output);
        assert!(!said.contains("XDG_RUNTIME_DIR"), "{args:?}: {said}");
        assert!(
            said.lines().all(|line| line.starts_with("phong")),
            "{args:?}: a line not phong's own:\n{said}"
        );
    }
}

#[test]
fn a_wgpu_backend_that_names_nothing_is_refused_as_such() {
    let dir = tempfile::tempdir().unwrap();
    let output = Command::new(env!("CARGO_BIN_EXE_phong"))
        .args(["render", "-o", "out.png"])
        .current_dir(dir.path())
        .env("WGPU_BACKEND", "bogus")
        .output()
        .unwrap();
    let said = stderr(&output);
    assert_eq!(output.status.code(), Some(1), "{said}");
    assert!(
        said.contains("WGPU_BACKEND=\"bogus\" names no graphics backend: use vulkan, gl"),
        "{said}"
    );
    assert!(!said.contains("install Mesa's lavapipe"), "{said}");
    assert!(!dir.path().join("out.png").exists());
}

/// A bare model is framed by a camera whose near and far are f32: one spanning nearly f32's
/// own range is refused at once, naming its extent, and a huge one within it still opens.
#[test]
fn a_bare_model_too_large_to_frame_is_refused_and_a_huge_one_framed() {
    let triangle = |c: &str| format!("v -{c} -{c} -{c}\nv {c} -{c} -{c}\nv {c} {c} {c}\nf 1 2 3\n");
    let dir = folder_with(&[
        ("too_large.obj", &triangle("3e38")),
        ("huge.obj", &triangle("1e30")),
    ]);
    let output = phong(dir.path(), &["check", "too_large.obj"]);
    assert_eq!(output.status.code(), Some(2));
    assert!(
        stderr(&output).contains(
            "too_large.obj: error: the model spans -3.000e38 to 3.000e38: too large for a camera to frame"
        ),
        "{}",
        stderr(&output)
    );
    let output = phong(dir.path(), &["check", "huge.obj"]);
    assert!(output.status.success(), "{}", stderr(&output));
}

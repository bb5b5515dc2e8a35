//! What `phong render` writes: image sequences, animated GIFs and turntables, formats chosen by
//! extension, and failures that leave no file behind.

mod common;

use std::path::Path;

use common::{QUAD_OBJ, folder_with, phong, stderr, stdout};
use image::{AnimationDecoder, RgbaImage};

const SIZE: [&str; 4] = ["--width", "96", "--height", "72"];

fn animated_scene() -> String {
    common::repo()
        .join("scenes/animated_cornell_box.ron")
        .display()
        .to_string()
}

fn render(dir: &Path, args: &[&str]) -> String {
    let output = phong(dir, &[&["render"], args, &SIZE].concat());
    assert!(output.status.success(), "{args:?}: {}", stderr(&output));
    stdout(&output)
}

fn open(path: &Path) -> RgbaImage {
    image::open(path)
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
        .into_rgba8()
}

/// What `folder` holds, by name, sorted.
fn names_in(folder: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(folder)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
}

/// The mean difference of two images, in levels of 255 per channel.
fn mean_difference(a: &RgbaImage, b: &RgbaImage) -> f64 {
    assert_eq!(a.dimensions(), b.dimensions());
    let sum: u64 = a
        .as_raw()
        .iter()
        .zip(b.as_raw())
        .map(|(x, y)| u64::from(x.abs_diff(*y)))
        .sum();
    sum as f64 / a.as_raw().len() as f64
}

#[test]
fn frame_k_of_a_sequence_is_exactly_the_render_at_k_over_fps() {
    let dir = tempfile::tempdir().unwrap();
    let scene = animated_scene();
    let said = render(
        dir.path(),
        &[
            &scene,
            "--frames",
            "2..=5",
            "--fps",
            "7",
            "-o",
            "out/f_{frame:03}.png",
        ],
    );
    assert!(
        said.contains("4 frames, out/f_002.png to out/f_005.png"),
        "{said}"
    );
    assert!(!dir.path().join("out/f_001.png").exists());
    assert!(!dir.path().join("out/f_006.png").exists());
    let mut frames = Vec::new();
    for k in [2u32, 3, 5] {
        let time = (f64::from(k) / 7.0).to_string();
        render(dir.path(), &[&scene, "--time", &time, "-o", "still.png"]);
        let frame = open(&dir.path().join(format!("out/f_{k:03}.png")));
        assert!(
            frame == open(&dir.path().join("still.png")),
            "frame {k} differs from --time {time}"
        );
        frames.push(frame);
    }
    assert!(
        frames[0] != frames[2],
        "the scene moved between frames 2 and 5"
    );
}

#[test]
fn a_gif_holds_every_frame_loops_and_plays_at_the_given_rate() {
    let dir = tempfile::tempdir().unwrap();
    let scene = animated_scene();
    render(
        dir.path(),
        &[&scene, "--frames", "3", "--fps", "10", "-o", "a.gif"],
    );
    let bytes = std::fs::read(dir.path().join("a.gif")).unwrap();
    assert!(
        bytes.windows(11).any(|w| w == b"NETSCAPE2.0"),
        "the GIF loops (it has the NETSCAPE2.0 extension)"
    );
    let decoder = image::codecs::gif::GifDecoder::new(std::io::Cursor::new(bytes)).unwrap();
    let frames = decoder.into_frames().collect_frames().unwrap();
    assert_eq!(frames.len(), 3);
    for (k, frame) in frames.iter().enumerate() {
        assert_eq!(
            frame.delay().numer_denom_ms(),
            (100, 1),
            "10 fps is 100 ms a frame"
        );
        render(
            dir.path(),
            &[
                &scene,
                "--time",
                &(k as f64 / 10.0).to_string(),
                "-o",
                "still.png",
            ],
        );
        // A GIF has 256 colours a frame: close to the render, not equal to it.
        let difference = mean_difference(frame.buffer(), &open(&dir.path().join("still.png")));
        assert!(
            difference < 2.0,
            "frame {k} is {difference:.2} levels off on average"
        );
    }
}

#[test]
fn a_turntable_takes_the_camera_once_round_its_target() {
    let dir = folder_with(&[
        ("quad.obj", QUAD_OBJ),
        (
            "front.ron",
            "Scene(camera: (eye: (0.5, 1, 3), target: (0, 0, 0)), lights: [Point(position: (0, 0, 2)), Point(position: (0, 0, -2))], objects: [(obj: \"quad.obj\", material: Preset(\"ruby\"))])",
        ),
        (
            "back.ron",
            "Scene(camera: (eye: (-0.5, 1, -3), target: (0, 0, 0)), lights: [Point(position: (0, 0, 2)), Point(position: (0, 0, -2))], objects: [(obj: \"quad.obj\", material: Preset(\"ruby\"))])",
        ),
    ]);
    render(
        dir.path(),
        &[
            "front.ron",
            "--turntable",
            "2s",
            "--fps",
            "2",
            "-o",
            "t_{frame}.png",
        ],
    );
    assert!(
        dir.path().join("t_3.png").exists(),
        "2 s at 2 fps is 4 frames"
    );
    assert!(
        !dir.path().join("t_4.png").exists(),
        "one loop: frame 4 would be frame 0"
    );
    render(dir.path(), &["front.ron", "-o", "front.png"]);
    render(dir.path(), &["back.ron", "-o", "back.png"]);
    let frame = |k: u32| open(&dir.path().join(format!("t_{k}.png")));
    assert!(
        frame(0) == open(&dir.path().join("front.png")),
        "the turntable starts at the scene's camera"
    );
    // Half way round, the eye stands mirrored through the vertical axis of the target.
    let half = mean_difference(&frame(2), &open(&dir.path().join("back.png")));
    assert!(
        half < 0.05,
        "half way round is {half:.3} levels from the mirrored camera"
    );
    // A quarter turn sees the quad edge on.
    assert!(
        mean_difference(&frame(0), &frame(1)) > 0.5,
        "the camera moved in the first quarter"
    );
}

#[test]
fn a_bare_obj_renders_framed_and_turns_into_a_gif() {
    let dir = folder_with(&[("quad.obj", QUAD_OBJ)]);
    render(dir.path(), &["quad.obj"]);
    let image = open(&dir.path().join("quad.png"));
    let background = *image.get_pixel(0, 0);
    let lit: Vec<(u32, u32)> = image
        .enumerate_pixels()
        .filter(|(_, _, p)| **p != background)
        .map(|(x, y, _)| (x, y))
        .collect();
    assert!(
        lit.len() > image.len() / 4 / 8,
        "the model fills a good part of the frame: {} pixels",
        lit.len()
    );
    let on_border = lit
        .iter()
        .filter(|(x, y)| *x == 0 || *y == 0 || *x == 95 || *y == 71)
        .count();
    assert_eq!(on_border, 0, "the whole model is in view");
    let said = render(dir.path(), &["quad.obj", "--turntable", "1s", "--fps", "4"]);
    assert!(
        said.contains("quad_turntable.gif: 4 frames at 4 fps"),
        "{said}"
    );
}

#[test]
fn formats_follow_the_extension_and_unknown_ones_are_refused_before_anything_is_written() {
    let dir = tempfile::tempdir().unwrap();
    render(dir.path(), &["-o", "box.png"]);
    render(dir.path(), &["-o", "box.jpg"]);
    let jpeg = std::fs::read(dir.path().join("box.jpg")).unwrap();
    assert_eq!(&jpeg[..3], &[0xFF, 0xD8, 0xFF], "a JPEG");
    let difference = mean_difference(
        &open(&dir.path().join("box.jpg")),
        &open(&dir.path().join("box.png")),
    );
    assert!(
        difference < 4.0,
        "the JPEG is {difference:.2} levels off the PNG"
    );

    for (args, expected) in [
        (
            &["-o", "box.bmp"][..],
            "phong writes .png, .jpg (or .jpeg) and .gif",
        ),
        (
            &["--frames", "3", "-o", "same.png"],
            "a sequence needs {frame} in the file name",
        ),
        (&["-o", "f_{frame}.png"], "give --frames A..B"),
        (
            &["--frames", "3", "-o", "f_{frame:4}.png"],
            "write the frame number as {frame} or {frame:04}",
        ),
        (&["--frames", "3..3"], "holds no frames"),
        (&["--turntable", "0s"], "is not a time above 0"),
        (&["--frames", "2", "--fps", "0"], "--fps 0 must be"),
        (
            &["-o", "."],
            "cannot write .: it is a folder; name a file in it",
        ),
    ] {
        let output = phong(dir.path(), &[&["render"], args, &SIZE].concat());
        assert_eq!(
            output.status.code(),
            Some(2),
            "{args:?}: {}",
            stderr(&output)
        );
        assert!(
            stderr(&output).contains(expected),
            "{args:?}: {}",
            stderr(&output)
        );
    }
    assert_eq!(
        names_in(dir.path()),
        ["box.jpg", "box.png"],
        "refusals write nothing"
    );
}

#[test]
fn an_unwritable_output_is_a_user_error_and_leaves_no_file() {
    let dir = folder_with(&[("a_file", "not a folder")]);
    let output = phong(
        dir.path(),
        &[&["render", "-o", "a_file/x.png"], &SIZE[..]].concat(),
    );
    assert_eq!(output.status.code(), Some(2), "{}", stderr(&output));
    assert!(stderr(&output).contains("a_file"), "{}", stderr(&output));

    assert_eq!(
        names_in(dir.path()),
        ["a_file"],
        "only a_file is there, and no temporary file"
    );
}

#[test]
fn a_gif_plays_at_the_nearest_rate_its_hundredths_allow_and_says_so() {
    let dir = tempfile::tempdir().unwrap();
    for (fps, delay_ms, said) in [
        ("25", 40, "3 frames at 25 fps"),
        ("15", 70, "3 frames at 14.286 fps"),
        (
            "30",
            30,
            "3 frames at 33.333 fps (GIF delays are whole hundredths",
        ),
        ("60", 20, "3 frames at 50.000 fps"),
    ] {
        let output = render(dir.path(), &["--frames", "3", "--fps", fps, "-o", "a.gif"]);
        assert!(output.contains(said), "{fps} fps: {output}");
        let file = std::fs::File::open(dir.path().join("a.gif")).unwrap();
        let decoder = image::codecs::gif::GifDecoder::new(std::io::BufReader::new(file)).unwrap();
        let frames = decoder.into_frames().collect_frames().unwrap();
        assert_eq!(frames.len(), 3, "{fps} fps");
        for frame in frames {
            let (numerator, denominator) = frame.delay().numer_denom_ms();
            assert_eq!(numerator / denominator, delay_ms, "{fps} fps");
        }
    }
    // Without --frames, a still: one frame and no rate to tell of.
    let output = render(dir.path(), &["-o", "still.gif"]);
    assert!(
        output.contains("wrote still.gif: 1 frame, 96x72"),
        "{output}"
    );
    let file = std::fs::File::open(dir.path().join("still.gif")).unwrap();
    let decoder = image::codecs::gif::GifDecoder::new(std::io::BufReader::new(file)).unwrap();
    assert_eq!(decoder.into_frames().collect_frames().unwrap().len(), 1);
}

#[test]
fn braces_that_are_not_a_frame_number_are_part_of_the_name() {
    let dir = tempfile::tempdir().unwrap();
    render(dir.path(), &["-o", "renders{v2}/box.png"]);
    assert!(dir.path().join("renders{v2}/box.png").exists());
    render(dir.path(), &["--frames", "2", "-o", "{x}/f_{frame:02}.png"]);
    assert!(dir.path().join("{x}/f_01.png").exists());
}

#[test]
fn a_turntable_loops_seamlessly_and_refuses_a_camera_that_moves_already() {
    let dir = folder_with(&[
        ("quad.obj", QUAD_OBJ),
        (
            "front.ron",
            "Scene(camera: (eye: (0.5, 1, 3), target: (0, 0, 0)), lights: [Point(position: (0, 0, 2))], objects: [(obj: \"quad.obj\", material: Preset(\"ruby\"))])",
        ),
        // The eye of front.ron turned 45° about the target's vertical.
        (
            "turned.ron",
            "Scene(camera: (eye: (2.4748737341529163, 1, 1.7677669529663689), target: (0, 0, 0)), lights: [Point(position: (0, 0, 2))], objects: [(obj: \"quad.obj\", material: Preset(\"ruby\"))])",
        ),
    ]);
    // 2 s at 3.9 fps is 7.8 frames: 8, each an eighth of the turn (frame 1 at 0.25 s, where
    // 1 / 3.9 s would be 46.2°).
    render(
        dir.path(),
        &[
            "front.ron",
            "--turntable",
            "2s",
            "--fps",
            "3.9",
            "-o",
            "t_{frame}.png",
        ],
    );
    assert!(dir.path().join("t_7.png").exists() && !dir.path().join("t_8.png").exists());
    render(dir.path(), &["turned.ron", "-o", "turned.png"]);
    let off = mean_difference(
        &open(&dir.path().join("t_1.png")),
        &open(&dir.path().join("turned.png")),
    );
    assert!(off < 0.05, "frame 1 is {off:.3} levels from the 45° camera");

    let turntable = common::repo().join("scenes/bunny_turntable.ron");
    let output = phong(
        dir.path(),
        &["render", turntable.to_str().unwrap(), "--turntable", "2s"],
    );
    assert_eq!(output.status.code(), Some(2));
    assert!(
        stderr(&output).contains("is animated already: render its own animation with --frames"),
        "{}",
        stderr(&output)
    );
}

#[test]
fn a_failed_rename_into_place_leaves_neither_the_file_nor_a_temporary_one() {
    let dir = folder_with(&[("taken.png/inside", "a folder where the image would go")]);
    let output = phong(
        dir.path(),
        &[&["render", "-o", "taken.png"], &SIZE[..]].concat(),
    );
    assert_eq!(output.status.code(), Some(2), "{}", stderr(&output));
    assert!(
        stderr(&output).contains("cannot write taken.png"),
        "{}",
        stderr(&output)
    );
    assert_eq!(
        names_in(dir.path()),
        ["taken.png"],
        "no temporary file is left"
    );
}

#[test]
fn init_writes_the_scene_a_bare_model_opens_in_and_keeps_an_existing_file() {
    let dir = folder_with(&[("models/quad.obj", QUAD_OBJ)]);
    let said = phong(
        dir.path(),
        &["init", "models/quad.obj", "-o", "scenes/quad.ron"],
    );
    assert!(said.status.success(), "{}", stderr(&said));
    let text = std::fs::read_to_string(dir.path().join("scenes/quad.ron")).unwrap();
    assert!(text.contains("obj: \"../models/quad.obj\""), "{text}");
    assert!(
        text.starts_with("// The scene `phong init` made for quad.obj."),
        "{text}"
    );

    // The file says exactly what the model opens in, so both draw the same pixels.
    let scene = phong::assets::load_scene(&dir.path().join("scenes/quad.ron")).unwrap();
    let model = phong::assets::load_scene(&dir.path().join("models/quad.obj")).unwrap();
    let mut written = scene.desc.clone();
    written.objects[0].obj = model.desc.objects[0].obj.clone();
    assert_eq!(written, model.desc);
    render(dir.path(), &["scenes/quad.ron", "-o", "from_scene.png"]);
    render(dir.path(), &["models/quad.obj", "-o", "from_model.png"]);
    assert!(open(&dir.path().join("from_scene.png")) == open(&dir.path().join("from_model.png")));

    // The user's edit to the file survives a second init, and --force replaces it.
    let edited = format!("{text}// my edit\n");
    std::fs::write(dir.path().join("scenes/quad.ron"), &edited).unwrap();
    let again = phong(
        dir.path(),
        &["init", "models/quad.obj", "-o", "scenes/quad.ron"],
    );
    assert_eq!(again.status.code(), Some(2));
    assert!(stderr(&again).contains("exists already: --force replaces it"));
    let kept = std::fs::read_to_string(dir.path().join("scenes/quad.ron")).unwrap();
    assert_eq!(kept, edited);
    let forced = phong(
        dir.path(),
        &[
            "init",
            "models/quad.obj",
            "-o",
            "scenes/quad.ron",
            "--force",
        ],
    );
    assert!(forced.status.success());
    let replaced = std::fs::read_to_string(dir.path().join("scenes/quad.ron")).unwrap();
    assert_eq!(replaced, text);
    let not_a_model = phong(dir.path(), &["init", "scenes/quad.ron"]);
    assert_eq!(not_a_model.status.code(), Some(2));
    let over_the_model = phong(
        dir.path(),
        &[
            "init",
            "models/quad.obj",
            "-o",
            "models/quad.obj",
            "--force",
        ],
    );
    assert_eq!(over_the_model.status.code(), Some(2));
    assert!(
        stderr(&over_the_model).contains("models/quad.obj: a scene file is named .ron"),
        "{}",
        stderr(&over_the_model)
    );
    assert_eq!(
        std::fs::read_to_string(dir.path().join("models/quad.obj")).unwrap(),
        QUAD_OBJ
    );
}

/// SIGINT, SIGTERM and SIGHUP at moments spread over a run: phong exits with the shell's code
/// for the signal (or has finished), leaves no temporary file, every image it wrote is whole,
/// and an unfinished GIF is not written at all.
#[test]
fn a_signal_at_any_moment_leaves_whole_files_and_no_temporary_one() {
    let scene = animated_scene();
    // Moments from just after start-up to past the end of a short run, different for each
    // signal and output (a fixed spread, so a failure comes back on the next run).
    let mut moment_ms = 150u64;
    for (signal, code) in [
        (libc::SIGINT, 130),
        (libc::SIGTERM, 143),
        (libc::SIGHUP, 129),
    ] {
        for output in ["frame_{frame:03}.png", "out.gif"] {
            for _ in 0..2 {
                moment_ms = 100 + (moment_ms * 7 + 311) % 2900;
                let dir = tempfile::tempdir().unwrap();
                let child = std::process::Command::new(env!("CARGO_BIN_EXE_phong"))
                    .current_dir(dir.path())
                    .env("XDG_RUNTIME_DIR", common::runtime_dir())
                    .args(["render", &scene, "--frames", "1500", "-o", output])
                    .args(["--width", "160", "--height", "120"])
                    .stdout(std::process::Stdio::null())
                    .stderr(std::process::Stdio::piped())
                    .spawn()
                    .unwrap();
                std::thread::sleep(std::time::Duration::from_millis(moment_ms));
                // SAFETY: kill sends a signal to the child this test started and still owns.
                unsafe { libc::kill(child.id() as i32, signal) };
                let ended = child.wait_with_output().unwrap();
                let said = String::from_utf8_lossy(&ended.stderr);
                let what = format!("signal {signal} at {moment_ms} ms, -o {output}: {said}");
                let finished = ended.status.success();
                assert!(finished || ended.status.code() == Some(code), "{what}");
                let names = names_in(dir.path());
                assert!(
                    !names.iter().any(|n| n.starts_with(".phong-")),
                    "{what}: {names:?}"
                );
                if output.ends_with(".gif") {
                    assert_eq!(names.contains(&"out.gif".to_string()), finished, "{what}");
                    if finished {
                        let gif = std::fs::File::open(dir.path().join("out.gif")).unwrap();
                        let decoder =
                            image::codecs::gif::GifDecoder::new(std::io::BufReader::new(gif))
                                .unwrap();
                        assert_eq!(decoder.into_frames().count(), 1500, "{what}");
                    } else {
                        assert!(
                            said.contains("out.gif was not finished and is not written"),
                            "{what}"
                        );
                    }
                } else {
                    for name in &names {
                        assert_eq!(
                            open(&dir.path().join(name)).dimensions(),
                            (160, 120),
                            "{what}"
                        );
                    }
                    assert!(finished || names.len() < 1500, "{what}");
                }
            }
        }
    }
}

//! The real window under an X server of the test's own (`common::x11`): the viewer driven as a
//! user drives it, through its event loop with input from the server, and what it shows read
//! back from the server, compared with what `phong render` writes for the same scene. The
//! scripted `--frames` path is held to the same renders.

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

use common::x11::{
    Needs, Phong, drop_file, grab, grab_until, left_drag, looks_like, session,
    share_off_by_more_than, title, title_with, xdotool,
};

/// User plus system CPU seconds a process has used so far.
fn cpu_seconds(pid: u32) -> f64 {
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).unwrap();
    // The fields after the command name, which is in parentheses and may hold spaces.
    let fields: Vec<&str> = stat
        .rsplit_once(')')
        .unwrap()
        .1
        .split_whitespace()
        .collect();
    let ticks: f64 = fields[11].parse::<f64>().unwrap() + fields[12].parse::<f64>().unwrap();
    ticks / 100.0
}

/// What a viewer did over two seconds.
struct TwoSeconds {
    /// User plus system CPU seconds.
    cpu: f64,
    /// Frames presented, counted from its trace log.
    frames: usize,
}

/// The viewer's log with each presented frame traced, and the load's line.
const FRAME_LOG: &str = "warn,phong::viewer=trace,phong::reload=info";

fn frames_presented(viewer: &Phong) -> usize {
    viewer.stderr().matches(" presented").count()
}

/// What a viewer does over two seconds once its scene has loaded and been drawn. Without a scene
/// it is started as a new user would, with no arguments at all.
fn viewer_over_two_seconds(display: &str, scene: Option<&str>) -> TwoSeconds {
    let args = match scene {
        Some(scene) => vec!["view", "--width", "320", "--height", "240", scene],
        None => vec![],
    };
    let mut viewer = Phong::start(display, Path::new("."), &args, FRAME_LOG);
    // Measured from half a second after the scene loaded and a frame was presented, however
    // long those took.
    viewer.wait_for_log("loaded in");
    viewer.wait_for_log("presented");
    std::thread::sleep(Duration::from_millis(500));
    let (cpu_before, frames_before) = (cpu_seconds(viewer.id()), frames_presented(&viewer));
    std::thread::sleep(Duration::from_secs(2));
    TwoSeconds {
        cpu: cpu_seconds(viewer.id()) - cpu_before,
        frames: frames_presented(&viewer) - frames_before,
    }
}

/// Runs `phong ARGS` to its end; panics unless it succeeds.
fn phong(display: &str, args: &[&str]) {
    let output = Command::new(env!("CARGO_BIN_EXE_phong"))
        .args(args)
        .env("DISPLAY", display)
        .env("XDG_RUNTIME_DIR", common::runtime_dir())
        .output()
        .expect("run phong");
    assert!(
        output.status.success(),
        "phong {args:?} failed:\n{}",
        String::from_utf8_lossy(&output.stderr)
    );
}

/// What `phong render SCENE --width W --height H` writes, read back.
fn rendered(scene: &Path, (width, height): (u32, u32), more: &[&str]) -> image::RgbaImage {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("render.png");
    let (width, height) = (width.to_string(), height.to_string());
    let mut args = vec![
        "render",
        scene.to_str().unwrap(),
        "--width",
        &width,
        "--height",
        &height,
        "-o",
        out.to_str().unwrap(),
    ];
    args.extend(more);
    let output = Command::new(env!("CARGO_BIN_EXE_phong"))
        .args(&args)
        .env("XDG_RUNTIME_DIR", common::runtime_dir())
        .output()
        .expect("run phong render");
    assert!(
        output.status.success(),
        "phong {args:?} failed:\n{}",
        String::from_utf8_lossy(&output.stderr)
    );
    image::open(&out).unwrap().into_rgba8()
}

/// The Stanford bunny, opened bare: a real model, in the sRGB pipeline a bare model gets.
fn bunny() -> PathBuf {
    common::repo().join("assets/bunny/stanford-bunny.obj")
}

/// `phong view ARGS` in a 160x120 window, run in `dir`.
fn small_viewer(display: &str, dir: &Path, args: &[&str]) -> Phong {
    let mut all = vec!["view", "--width", "160", "--height", "120"];
    all.extend(args);
    Phong::start(display, dir, &all, FRAME_LOG)
}

#[test]
fn window_screenshot_matches_the_headless_render_of_the_same_moment() {
    let Some(server) = session(Needs::Display) else {
        return;
    };
    let display = server.display.clone();
    let dir = tempfile::tempdir().unwrap();
    let out = |name: &str| dir.path().join(name).to_string_lossy().into_owned();
    let animated = common::repo().join("scenes/animated_cornell_box.ron");
    let animated = animated.to_str().unwrap();
    // 30 frames at 1/60 s each: the last one shows 29/60 s after the start.
    let moment = format!("{}", 29.0 / 60.0);
    let later = format!("{}", 1.25 + 29.0 / 60.0);
    let look = ["--color", "srgb", "--lighting", "per-vertex"];
    let size = ["--width", "320", "--height", "240"];
    for (scene, start, time, look) in [
        (None, "0", "0", &[][..]),
        (Some(animated), "0", moment.as_str(), &[]),
        // The viewer takes the look and the start time `render` takes.
        (Some(animated), "1.25", later.as_str(), &look[..]),
    ] {
        let mut view = vec!["view"];
        view.extend(scene);
        view.extend(size);
        view.extend(look);
        let (window_png, headless_png) = (out("window.png"), out("headless.png"));
        view.extend([
            "--time",
            start,
            "--frames",
            "30",
            "--screenshot",
            &window_png,
        ]);
        phong(&display, &view);
        let mut render = vec!["render"];
        render.extend(scene);
        render.extend(size);
        render.extend(look);
        render.extend(["--time", time, "-o", &headless_png]);
        phong(&display, &render);
        let window = image::open(&window_png).unwrap().into_rgba8();
        let headless = image::open(&headless_png).unwrap().into_rgba8();
        let off = share_off_by_more_than(&window, &headless, 2);
        assert!(
            off < 0.001,
            "{scene:?} {look:?} from {start}: {:.3} % of pixels differ by more than 2 levels",
            off * 100.0
        );
    }
}

/// `phong view SCENE --frames 2 --screenshot SHOT` at 64x48 in `dir`: its exit code and stderr.
fn scripted_view(display: &str, dir: &Path, scene: &str, shot: &str) -> (Option<i32>, String) {
    let output = Command::new(env!("CARGO_BIN_EXE_phong"))
        .args(["view", scene, "--frames", "2", "--screenshot", shot])
        .args(["--width", "64", "--height", "48"])
        .current_dir(dir)
        .env("DISPLAY", display)
        .env("XDG_RUNTIME_DIR", common::runtime_dir())
        .output()
        .unwrap();
    let said = String::from_utf8_lossy(&output.stderr).into_owned();
    (output.status.code(), said)
}

#[test]
fn a_scripted_view_fails_as_render_does_and_its_screenshot_follows_the_output_rules() {
    let Some(server) = session(Needs::Display) else {
        return;
    };
    let display = server.display.clone();
    let dir = common::folder_with(&[
        (
            "broken.ron",
            "Scene(camera: (eye: (0, 0, 3), target: (0, 0, 0)), objects: [(obj: \"missing.obj\")])",
        ),
        ("quad.obj", common::QUAD_OBJ),
    ]);
    let (code, said) = scripted_view(&display, dir.path(), "broken.ron", "shot.png");
    assert_eq!(code, Some(2), "{said}");
    assert!(
        said.contains("missing.obj: error: cannot read OBJ file (objects[0] of broken.ron)"),
        "{said}"
    );
    assert!(!dir.path().join("shot.png").exists());

    let (code, said) = scripted_view(&display, dir.path(), "quad.obj", "shot.bmp");
    assert_eq!(code, Some(2), "{said}");
    assert!(
        said.contains("cannot write shot.bmp: a still image is a .png or a .jpg"),
        "{said}"
    );
    assert!(!dir.path().join("shot.bmp").exists());

    let (code, said) = scripted_view(&display, dir.path(), "quad.obj", "shot.jpg");
    assert_eq!(code, Some(0), "{said}");
    let jpeg = std::fs::read(dir.path().join("shot.jpg")).unwrap();
    assert_eq!(
        image::guess_format(&jpeg).unwrap(),
        image::ImageFormat::Jpeg
    );
    let decoded = image::load_from_memory(&jpeg).unwrap();
    assert_eq!((decoded.width(), decoded.height()), (64, 48));

    // A folder in the way of the file: refused after drawing, with nothing left behind.
    std::fs::create_dir(dir.path().join("taken.png")).unwrap();
    let (code, said) = scripted_view(&display, dir.path(), "quad.obj", "taken.png");
    assert_eq!(code, Some(2), "{said}");
    assert!(said.contains("cannot write taken.png"), "{said}");
    let left: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|name| name.starts_with(".phong-"))
        .collect();
    assert!(left.is_empty(), "temporary files left: {left:?}");
}

#[test]
fn an_idle_viewer_sleeps_and_an_animated_one_draws() {
    let Some(server) = session(Needs::Display) else {
        return;
    };
    let display = server.display.clone();
    let idle = viewer_over_two_seconds(&display, None);
    assert_eq!(
        idle.frames, 0,
        "a still scene with no input was drawn again"
    );
    // A loop that spins without drawing shows only here; an idle process uses next to nothing,
    // so this bound holds on any machine.
    assert!(
        idle.cpu < 0.1,
        "a still scene with no input used {:.2} s of CPU in 2 s",
        idle.cpu
    );
    let animated = common::repo().join("scenes/animated_cornell_box.ron");
    let busy = viewer_over_two_seconds(&display, animated.to_str());
    assert!(
        busy.frames >= 2,
        "an animated scene presented {} frames in 2 s",
        busy.frames
    );
}

/// Presses P in the focused viewer and returns the n-th screenshot it writes into `dir`.
fn screenshot(display: &str, dir: &Path, n: u32) -> image::RgbaImage {
    xdotool(display, &["key", "p"]);
    let path = dir.join(format!("phong-screenshot-{n}.png"));
    let started = Instant::now();
    loop {
        if let Ok(image) = image::open(&path) {
            return image.into_rgba8();
        }
        assert!(
            started.elapsed() < Duration::from_secs(10),
            "no {}",
            path.display()
        );
        std::thread::sleep(Duration::from_millis(100));
    }
}

/// What the viewer said, less the frame trace: warnings and errors only.
fn complaints(viewer: &Phong) -> String {
    viewer
        .stderr()
        .lines()
        .filter(|line| line.contains("warning") || line.contains("error"))
        .collect::<Vec<_>>()
        .join("\n")
}

#[test]
fn a_bare_model_draws_in_the_window_after_its_load_arrives() {
    let Some(server) = session(Needs::Display) else {
        return;
    };
    let display = &server.display;
    let dir = tempfile::tempdir().unwrap();
    let mut viewer = small_viewer(display, dir.path(), &[bunny().to_str().unwrap()]);
    let window = viewer.window(display);
    let expected = rendered(&bunny(), (160, 120), &[]);
    grab_until(
        display,
        &window,
        "the bare bunny never showed in the window as `phong render` draws it",
        |shot| looks_like(shot, &expected),
    );
    // The load came after the first frame was on the screen: the path every bare model takes,
    // which the scripted runs (loaded before their first frame) never took.
    let log = viewer.stderr();
    let first_frame = log.find("frame 1 presented").expect("a frame traced");
    let loaded = log.find("loaded in").expect("the load logged");
    assert!(first_frame < loaded, "the load came first:\n{log}");
    assert_eq!(complaints(&viewer), "");
    assert!(viewer.is_running());
}

/// A quad in ruby under a point light, in `color`.
fn ruby_quad_scene(color: &str) -> String {
    format!(
        "Scene(camera: (eye: (0, 0, 3), target: (0, 0, 0)), color: {color}, lights: [Point(position: (0.5, 0.5, 2))], objects: [(obj: \"quad.obj\", material: Preset(\"ruby\"))])"
    )
}

#[test]
fn the_window_follows_reloads_from_direct_to_srgb_and_back() {
    let Some(server) = session(Needs::Display) else {
        return;
    };
    let display = &server.display;
    let dir = common::folder_with(&[
        ("quad.obj", common::QUAD_OBJ),
        ("scene.ron", &ruby_quad_scene("Direct")),
    ]);
    let scene = dir.path().join("scene.ron");
    let mut viewer = small_viewer(display, dir.path(), &["scene.ron"]);
    let window = viewer.window(display);
    let direct = rendered(&scene, (160, 120), &[]);
    std::fs::write(&scene, ruby_quad_scene("Srgb")).unwrap();
    let srgb = rendered(&scene, (160, 120), &[]);
    assert!(!looks_like(&direct, &srgb), "the two modes look alike");
    std::fs::write(&scene, ruby_quad_scene("Direct")).unwrap();
    grab_until(display, &window, "the Direct scene never showed", |shot| {
        looks_like(shot, &direct)
    });
    for (color, expected) in [("Srgb", &srgb), ("Direct", &direct), ("Srgb", &srgb)] {
        std::fs::write(&scene, ruby_quad_scene(color)).unwrap();
        grab_until(
            display,
            &window,
            &format!("the window never showed the scene reloaded in {color}"),
            |shot| looks_like(shot, expected),
        );
    }
    assert_eq!(complaints(&viewer), "");
    assert!(viewer.is_running());
}

#[test]
fn a_resize_storm_and_a_minimise_end_in_the_scene_at_the_last_size() {
    let Some(server) = session(Needs::Xdotool) else {
        return;
    };
    let display = &server.display;
    let dir = tempfile::tempdir().unwrap();
    let mut viewer = small_viewer(display, dir.path(), &[bunny().to_str().unwrap()]);
    let window = viewer.window(display);
    let small = rendered(&bunny(), (160, 120), &[]);
    grab_until(display, &window, "the bunny never showed", |shot| {
        looks_like(shot, &small)
    });
    // Sizes one after another, as fast as xdotool sends them, some frames surely still held.
    for i in 0..30u32 {
        let (w, h) = (1 + (i * 37) % 500, 1 + (i * 53) % 400);
        xdotool(
            display,
            &["windowsize", &window, &w.to_string(), &h.to_string()],
        );
    }
    xdotool(display, &["windowsize", &window, "300", "200"]);
    xdotool(display, &["windowunmap", &window]);
    std::thread::sleep(Duration::from_millis(300));
    xdotool(display, &["windowmap", &window]);
    let large = rendered(&bunny(), (300, 200), &[]);
    grab_until(
        display,
        &window,
        "after the storm the window never showed the bunny at 300x200",
        |shot| looks_like(shot, &large),
    );
    assert_eq!(complaints(&viewer), "");
    assert!(viewer.is_running());
}

#[test]
fn p_twice_saves_two_screenshots_of_what_the_window_shows() {
    let Some(server) = session(Needs::Xdotool) else {
        return;
    };
    let display = &server.display;
    let dir = tempfile::tempdir().unwrap();
    let mut viewer = small_viewer(display, dir.path(), &[bunny().to_str().unwrap()]);
    let window = viewer.window(display);
    let expected = rendered(&bunny(), (160, 120), &[]);
    let shown = grab_until(display, &window, "the bunny never showed", |shot| {
        looks_like(shot, &expected)
    });
    xdotool(display, &["windowfocus", "--sync", &window]);
    for n in [1, 2] {
        let saved = screenshot(display, dir.path(), n);
        assert!(
            looks_like(&saved, &shown),
            "screenshot {n} is not what the window shows"
        );
    }
    let started = Instant::now();
    while !viewer.stdout().contains("wrote phong-screenshot-2.png") {
        assert!(
            started.elapsed() < Duration::from_secs(10),
            "{}",
            viewer.stdout()
        );
        std::thread::sleep(Duration::from_millis(50));
    }
    assert!(
        viewer
            .stdout()
            .contains("wrote phong-screenshot-1.png (160x120)"),
        "{}",
        viewer.stdout()
    );
    assert_eq!(complaints(&viewer), "");
}

#[test]
fn resizing_hiding_real_input_and_esc_work() {
    let Some(server) = session(Needs::Xdotool) else {
        return;
    };
    let display = &server.display;
    let dir = tempfile::tempdir().unwrap();
    let mut viewer = Phong::start(
        display,
        dir.path(),
        &["view", "--width", "320", "--height", "240"],
        FRAME_LOG,
    );
    let window = viewer.window(display);
    for size in [["200", "150"], ["1", "1"], ["3000", "2000"], ["640", "480"]] {
        xdotool(display, &["windowsize", &window, size[0], size[1]]);
        std::thread::sleep(Duration::from_millis(400));
        assert!(viewer.is_running(), "the viewer died at {size:?}");
    }
    // Hidden and shown again, as minimising does where a window manager runs.
    xdotool(display, &["windowunmap", &window]);
    std::thread::sleep(Duration::from_millis(400));
    xdotool(display, &["windowmap", &window]);
    std::thread::sleep(Duration::from_millis(400));
    assert!(viewer.is_running(), "the viewer died when hidden");
    let builtin = common::repo().join("scenes/cornell_box.ron");
    let expected = rendered(&builtin, (640, 480), &[]);
    let before = grab_until(
        display,
        &window,
        "the window never showed the box at its new size",
        |shot| looks_like(shot, &expected),
    );
    // Real input (XTEST) into the focused window: winit ignores synthetic events. A left-drag
    // orbits.
    xdotool(display, &["windowfocus", "--sync", &window]);
    left_drag(display, &window, (200, 240), (320, 240));
    grab_until(
        display,
        &window,
        "a drag moved no more than a fifth of the pixels",
        |after| share_off_by_more_than(&before, after, 2) > 0.2,
    );
    xdotool(display, &["key", "Escape"]);
    let status = viewer.wait_for_exit(Duration::from_secs(10));
    assert!(status.success(), "{status:?}");
}

#[test]
fn a_scene_broken_at_launch_shows_once_fixed_and_its_camera_then_orbits() {
    let Some(server) = session(Needs::Xdotool) else {
        return;
    };
    let display = &server.display;
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("scene.ron");
    std::fs::write(&scene, "Scene(camera: (eye: (0, 0, 3), target: (0, 0, 0)), lights: [Point(position: (0, 0, 2))], objects: [(obj: \"quad.obj\")])").unwrap();
    let mut viewer = small_viewer(display, dir.path(), &["scene.ron"]);
    let window = viewer.window(display);
    xdotool(display, &["windowfocus", "--sync", &window]);
    let broken_title = title_with(display, &window, "ERROR");
    assert!(
        broken_title.contains("ERROR: quad.obj: cannot read OBJ file"),
        "{broken_title:?}"
    );
    let lit = |image: &image::RgbaImage| image.pixels().filter(|p| p.0[0] > 40).count();
    assert_eq!(
        lit(&grab(display, &window)),
        0,
        "a broken scene shows only the background"
    );
    std::fs::write(
        dir.path().join("quad.obj"),
        "v -1 -1 0\nv 1 -1 0\nv 1 1 0\nv -1 1 0\nf 1 2 3 4\n",
    )
    .unwrap();
    let expected = rendered(&scene, (160, 120), &[]);
    let fixed = grab_until(
        display,
        &window,
        "the fixed scene never showed its quad",
        |shot| lit(shot) > 1000 && looks_like(shot, &expected),
    );
    left_drag(display, &window, (40, 60), (100, 60));
    grab_until(
        display,
        &window,
        "the camera rig does not work after the late load",
        |orbited| share_off_by_more_than(&fixed, orbited, 2) > 0.05,
    );
    assert!(viewer.is_running(), "the viewer is alive");
}

#[test]
fn the_title_says_what_the_viewer_is_doing_and_screenshots_keep_earlier_ones() {
    let Some(server) = session(Needs::Xdotool) else {
        return;
    };
    let display = &server.display;
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("phong-screenshot-1.png"), "an earlier one").unwrap();
    let mut viewer = small_viewer(display, dir.path(), &[]);
    let window = viewer.window(display);
    xdotool(display, &["windowfocus", "--sync", &window]);
    let loaded = title_with(display, &window, "orbit");
    assert!(
        loaded.starts_with("phong — cornell_box.ron — orbit — H help"),
        "{loaded:?}"
    );
    for (key, expected) in [
        ("Tab", "— fly —"),
        ("space", "— paused —"),
        ("bracketright", "— time ×2 —"),
        ("t", " ms ("),
        // Still in fly mode: its own keys.
        ("h", "WASD move · Q/E down/up · drag look"),
        ("Tab", "drag orbit · right-drag pan"),
    ] {
        xdotool(display, &["key", key]);
        let now = title_with(display, &window, expected);
        assert!(now.chars().count() <= 200, "{now:?}");
    }
    // The next free number; the earlier file is kept.
    let shot = screenshot(display, dir.path(), 2);
    assert_eq!(shot.dimensions(), (160, 120));
    assert_eq!(
        std::fs::read(dir.path().join("phong-screenshot-1.png")).unwrap(),
        b"an earlier one"
    );
    xdotool(display, &["key", "Escape"]);
    assert!(viewer.wait_for_exit(Duration::from_secs(10)).success());
    assert!(
        viewer
            .stdout()
            .contains("wrote phong-screenshot-2.png (160x120)"),
        "{}",
        viewer.stdout()
    );
    assert!(
        viewer.stderr().contains("loaded in "),
        "{}",
        viewer.stderr()
    );
}

#[test]
fn the_window_shows_at_once_counts_a_large_load_and_esc_quits_during_it() {
    let Some(server) = session(Needs::Xdotool) else {
        return;
    };
    let display = &server.display;
    let dir = tempfile::tempdir().unwrap();
    // A 600x600 grid of quads: about 25 MB, seconds of parsing in a debug build.
    let side = 600;
    let mut obj = String::with_capacity(30 << 20);
    for y in 0..side {
        for x in 0..side {
            obj.push_str(&format!("v {x}.0001 {y}.0001 0.0001\n"));
        }
    }
    for y in 0..side - 1 {
        for x in 0..side - 1 {
            let a = y * side + x + 1;
            obj.push_str(&format!("f {a} {} {} {}\n", a + 1, a + side + 1, a + side));
        }
    }
    std::fs::write(dir.path().join("grid.obj"), obj).unwrap();
    let mut viewer = small_viewer(display, dir.path(), &["grid.obj"]);
    let window = viewer.window(display);
    let loading = title_with(display, &window, "loading grid.obj");
    assert!(loading.contains(" %… "), "{loading:?}");
    xdotool(display, &["windowfocus", "--sync", &window]);
    xdotool(display, &["key", "Escape"]);
    let status = viewer.wait_for_exit(Duration::from_secs(30));
    assert!(status.success(), "{status:?}");
    assert!(
        !viewer.stderr().contains("loaded in"),
        "Esc waited for the load to finish:\n{}",
        viewer.stderr()
    );
    assert!(title(display, &window).is_empty(), "the window is gone");
}

#[test]
fn a_scene_or_model_dropped_on_the_window_opens_in_it() {
    let Some(server) = session(Needs::Xdotool) else {
        return;
    };
    let display = &server.display;
    let dir = common::folder_with(&[
        ("quad.obj", common::QUAD_OBJ),
        ("quad.ron", &ruby_quad_scene("Direct")),
        ("notes.txt", "not a scene"),
    ]);
    let mut viewer = small_viewer(display, dir.path(), &[]);
    let window = viewer.window(display);
    title_with(display, &window, "cornell_box.ron — orbit");
    drop_file(display, &window, &dir.path().join("quad.ron"));
    title_with(display, &window, "phong — quad.ron — orbit");
    let ruby = rendered(&dir.path().join("quad.ron"), (160, 120), &[]);
    grab_until(
        display,
        &window,
        "the dropped ruby quad never showed",
        |shot| looks_like(shot, &ruby),
    );
    drop_file(display, &window, &dir.path().join("notes.txt"));
    // A bare model switches the window to the sRGB pipeline.
    drop_file(display, &window, &dir.path().join("quad.obj"));
    title_with(display, &window, "phong — quad.obj — orbit");
    let model = rendered(&dir.path().join("quad.obj"), (160, 120), &[]);
    grab_until(display, &window, "the dropped model never showed", |shot| {
        looks_like(shot, &model)
    });
    let said = viewer.stderr();
    assert!(
        said.contains("cannot open")
            && said.contains("notes.txt: drop a scene (.ron) or a model (.obj)"),
        "{said}"
    );
    assert!(viewer.is_running());
}

/// Presses `key` until the title says `shown`: once, and once more if five seconds pass
/// without it. In one CI run (debug build, 16 viewers beside each other on 2 cores) the first
/// key sent after `windowfocus` never reached the viewer, its title unchanged for 20 s; what
/// is tested is what a key does, so a press the X server lost is sent again, once. The viewer
/// draws a key's effect within a frame, far under five seconds, so the second press cannot
/// land on top of a first that was only slow.
fn press_until_title(display: &str, window: &str, key: &str, shown: &str) {
    xdotool(display, &["key", key]);
    let started = std::time::Instant::now();
    while started.elapsed() < std::time::Duration::from_secs(5) {
        if title(display, window).contains(shown) {
            return;
        }
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
    xdotool(display, &["key", key]);
    title_with(display, window, shown);
}

#[test]
fn g_m_and_l_turn_the_grid_the_edges_and_the_headlight() {
    let Some(server) = session(Needs::Xdotool) else {
        return;
    };
    let display = &server.display;
    let dir = tempfile::tempdir().unwrap();
    let mut viewer = small_viewer(display, dir.path(), &[bunny().to_str().unwrap()]);
    let window = viewer.window(display);
    let expected = rendered(&bunny(), (160, 120), &[]);
    grab_until(display, &window, "the bunny never showed", |shot| {
        looks_like(shot, &expected)
    });
    xdotool(display, &["windowfocus", "--sync", &window]);
    for (key, shown, flag) in [("g", "— grid —", "--grid"), ("m", "— edges —", "--edges")] {
        press_until_title(display, &window, key, shown);
        let with = rendered(&bunny(), (160, 120), &[flag]);
        assert!(!looks_like(&with, &expected), "{flag} changes nothing");
        grab_until(
            display,
            &window,
            &format!("{key} never drew as {flag}"),
            |shot| looks_like(shot, &with),
        );
        xdotool(display, &["key", key]);
        grab_until(
            display,
            &window,
            &format!("{key} again never took it away"),
            |shot| looks_like(shot, &expected),
        );
    }
    let brightness =
        |image: &image::RgbaImage| image.pixels().map(|p| u64::from(p.0[1])).sum::<u64>();
    press_until_title(display, &window, "l", "— headlight off —");
    grab_until(display, &window, "L never dimmed the bunny", |shot| {
        !looks_like(shot, &expected) && brightness(shot) < brightness(&expected)
    });
    xdotool(display, &["key", "l"]);
    grab_until(display, &window, "L again never lit it as before", |shot| {
        looks_like(shot, &expected)
    });
    assert_eq!(complaints(&viewer), "");
}

#[test]
fn screenshots_can_be_larger_than_the_window() {
    let Some(server) = session(Needs::Xdotool) else {
        return;
    };
    let display = &server.display;
    let dir = tempfile::tempdir().unwrap();
    let mut viewer = small_viewer(
        display,
        dir.path(),
        &[bunny().to_str().unwrap(), "--screenshot-scale", "3"],
    );
    let window = viewer.window(display);
    let shown = rendered(&bunny(), (160, 120), &[]);
    grab_until(display, &window, "the bunny never showed", |shot| {
        looks_like(shot, &shown)
    });
    xdotool(display, &["windowfocus", "--sync", &window]);
    let saved = screenshot(display, dir.path(), 1);
    assert_eq!(saved.dimensions(), (480, 360));
    assert!(
        looks_like(&saved, &rendered(&bunny(), (480, 360), &[])),
        "the large screenshot is not the scene drawn at 480x360"
    );
    assert_eq!(complaints(&viewer), "");
}

#[test]
fn a_slow_moving_frame_is_drawn_small_and_the_frame_after_the_drag_whole() {
    let Some(server) = session(Needs::Xdotool) else {
        return;
    };
    let display = &server.display;
    let dir = tempfile::tempdir().unwrap();
    // Every moving frame is over a budget of a millisecond.
    let mut viewer = small_viewer(
        display,
        dir.path(),
        &[bunny().to_str().unwrap(), "--moving-budget", "1"],
    );
    let window = viewer.window(display);
    let still = rendered(&bunny(), (160, 120), &[]);
    grab_until(display, &window, "the bunny never showed", |shot| {
        looks_like(shot, &still)
    });
    xdotool(display, &["windowfocus", "--sync", &window]);
    xdotool(
        display,
        &[
            "mousemove",
            "--window",
            &window,
            "40",
            "60",
            "mousedown",
            "1",
        ],
    );
    let started = Instant::now();
    let mut x = 40;
    while !title(display, &window).contains("moving: 1/") {
        assert!(
            started.elapsed() < Duration::from_secs(20),
            "the title never said the frame was drawn small: {}",
            title(display, &window)
        );
        x = if x >= 120 { 40 } else { x + 4 };
        xdotool(
            display,
            &["mousemove", "--window", &window, &x.to_string(), "60"],
        );
        std::thread::sleep(Duration::from_millis(30));
    }
    xdotool(display, &["mouseup", "1"]);
    // Once the glide ends the frame is whole again: the window shows what a screenshot (always
    // drawn whole) of the same moment shows.
    let started = Instant::now();
    while title(display, &window).contains("moving") {
        assert!(started.elapsed() < Duration::from_secs(20), "still moving");
        std::thread::sleep(Duration::from_millis(50));
    }
    let shown = grab(display, &window);
    let saved = screenshot(display, dir.path(), 1);
    assert!(
        looks_like(&shown, &saved),
        "the frame after the drag is not drawn whole"
    );
    assert_eq!(complaints(&viewer), "");
}

#[test]
fn a_missing_texture_is_a_warning_in_the_title_and_the_part_still_draws() {
    let Some(server) = session(Needs::Display) else {
        return;
    };
    let display = &server.display;
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(
        dir.path().join("quad.obj"),
        "mtllib quad.mtl\nv -1 -1 0\nv 1 -1 0\nv 1 1 0\nv -1 1 0\n\
         vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nusemtl wood\nf 1/1 2/2 3/3 4/4\n",
    )
    .unwrap();
    std::fs::write(
        dir.path().join("quad.mtl"),
        "newmtl wood\nKa 0.2 0.2 0.2\nKd 1 1 1\nmap_Kd wood.png\n",
    )
    .unwrap();
    let scene = dir.path().join("scene.ron");
    std::fs::write(&scene, "Scene(camera: (eye: (0, 0, 3), target: (0, 0, 0)), lights: [Point(position: (0, 0, 2))], objects: [(obj: \"quad.obj\")])").unwrap();
    let mut viewer = small_viewer(display, dir.path(), &["scene.ron"]);
    let window = viewer.window(display);
    let warned = title_with(display, &window, "warning");
    assert!(
        warned.contains("warning: ") && warned.contains("wood.png: cannot read texture"),
        "{warned:?}"
    );
    let untextured = rendered(&scene, (160, 120), &[]);
    let shown = grab_until(
        display,
        &window,
        "the quad is not drawn without its texture",
        |shot| looks_like(shot, &untextured),
    );
    assert!(shown.pixels().filter(|p| p.0[0] > 100).count() > 1000);

    // The texture arrives: the warning goes and the quad takes its colour.
    image::RgbaImage::from_pixel(4, 4, image::Rgba([0, 0, 255, 255]))
        .save(dir.path().join("wood.png"))
        .unwrap();
    let started = Instant::now();
    while title(display, &window).contains("warning") {
        assert!(
            started.elapsed() < Duration::from_secs(20),
            "the warning outlived the texture's arrival: {}",
            title(display, &window)
        );
        std::thread::sleep(Duration::from_millis(50));
    }
    let textured = rendered(&scene, (160, 120), &[]);
    grab_until(display, &window, "the texture never showed", |shot| {
        looks_like(shot, &textured)
    });
    assert!(viewer.is_running());
}

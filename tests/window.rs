//! The real window under X: `phong view --frames N --screenshot` gives the image `phong render`
//! gives for the same moment. Uses the display in `DISPLAY`, or starts its own Xvfb; without
//! either it says so and passes, except under CI (`CI` set), where a missing display fails.

mod common;

use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// An X server this test started, stopped when dropped.
struct Xvfb(Child);

/// Held while a server starts or stops. A server that is stopping removes its socket file after
/// its lock, so a server starting meanwhile could take the freed number and lose its socket.
static SERVER_CHANGES: std::sync::Mutex<()> = std::sync::Mutex::new(());

impl Drop for Xvfb {
    /// SIGTERM, so the server removes its lock and socket (SIGKILL would leave them behind).
    fn drop(&mut self) {
        let _changing = SERVER_CHANGES.lock();
        let terminated = Command::new("kill").arg(self.0.id().to_string()).status();
        if !terminated.is_ok_and(|s| s.success()) {
            let _ = self.0.kill();
        }
        let _ = self.0.wait();
    }
}

/// The display to use, and the server to keep alive while using it.
fn display() -> Option<(String, Option<Xvfb>)> {
    if let Ok(display) = std::env::var("DISPLAY") {
        return Some((display, None));
    }
    // Tests run in parallel, each with its own server. `-displayfd` lets Xvfb pick a free
    // display number itself and write it once it accepts connections, so no test guesses a
    // number another server holds or connects before the server listens.
    let _changing = SERVER_CHANGES.lock();
    let mut child = Command::new("Xvfb")
        .args([
            "-displayfd",
            "1",
            "-screen",
            "0",
            "1024x768x24",
            "-nolisten",
            "tcp",
            // By default the server resets when its last client leaves, and refuses clients
            // while it does: a viewer starting just as xdotool disconnects would find no server.
            "-noreset",
        ])
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .ok()?;
    let stdout = child.stdout.take()?;
    let server = Xvfb(child);
    let mut number = String::new();
    std::io::BufRead::read_line(&mut std::io::BufReader::new(stdout), &mut number).ok()?;
    let number = number.trim();
    (!number.is_empty()).then(|| (format!(":{number}"), Some(server)))
}

#[derive(PartialEq)]
enum Needs {
    Display,
    Xdotool,
}

/// The display for one test and the server behind it; `None` (after saying why) when this
/// machine cannot run the test, which CI must be able to.
fn session(needs: Needs) -> Option<(String, Option<Xvfb>)> {
    let in_ci = std::env::var_os("CI").is_some();
    let Some(session) = display() else {
        assert!(!in_ci, "CI must provide Xvfb for the window tests");
        eprintln!("skipped: no DISPLAY and no Xvfb to start");
        return None;
    };
    if needs == Needs::Xdotool && xdotool(&session.0, &["version"]).is_none() {
        assert!(!in_ci, "CI must provide xdotool for the window tests");
        eprintln!("skipped: no xdotool");
        return None;
    }
    Some(session)
}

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

/// What a viewer does over two seconds once its scene has loaded and been drawn. Without a scene it is
/// started as a new user would, with no arguments at all.
fn viewer_over_two_seconds(display: &str, scene: Option<&str>) -> TwoSeconds {
    use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
    let args = match scene {
        Some(scene) => vec!["view", "--width", "320", "--height", "240", scene],
        None => vec![],
    };
    let mut child = Command::new(env!("CARGO_BIN_EXE_phong"))
        .args(&args)
        .env("DISPLAY", display)
        .env("RUST_LOG", "warn,phong::viewer=trace,phong::reload=info")
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let presented = std::sync::Arc::new(AtomicUsize::new(0));
    let loaded = std::sync::Arc::new(AtomicBool::new(false));
    let stderr = child.stderr.take().unwrap();
    let reader = {
        let (presented, loaded) = (presented.clone(), loaded.clone());
        std::thread::spawn(move || {
            let mut said = String::new();
            for line in std::io::BufRead::lines(std::io::BufReader::new(stderr)) {
                let line = line.unwrap_or_default();
                if line.contains("presented") {
                    presented.fetch_add(1, Ordering::SeqCst);
                } else if line.contains("loaded in") {
                    loaded.store(true, Ordering::SeqCst);
                } else {
                    said.push_str(&line);
                    said.push('\n');
                }
            }
            said
        })
    };
    // Measured from half a second after the scene loaded and a frame was presented, however
    // long those took.
    let started = Instant::now();
    while presented.load(Ordering::SeqCst) == 0 || !loaded.load(Ordering::SeqCst) {
        if let Some(status) = child.try_wait().unwrap() {
            panic!(
                "the viewer exited early ({status}):\n{}",
                reader.join().unwrap()
            );
        }
        assert!(
            started.elapsed() < Duration::from_secs(60),
            "no scene loaded and drawn"
        );
        std::thread::sleep(Duration::from_millis(50));
    }
    std::thread::sleep(Duration::from_millis(500));
    let (cpu_before, frames_before) = (cpu_seconds(child.id()), presented.load(Ordering::SeqCst));
    std::thread::sleep(Duration::from_secs(2));
    let used = TwoSeconds {
        cpu: cpu_seconds(child.id()) - cpu_before,
        frames: presented.load(Ordering::SeqCst) - frames_before,
    };
    let _ = child.kill();
    let _ = child.wait();
    used
}

fn phong(display: &str, args: &[&str]) {
    let output = Command::new(env!("CARGO_BIN_EXE_phong"))
        .args(args)
        .env("DISPLAY", display)
        .output()
        .expect("run phong");
    assert!(
        output.status.success(),
        "phong {args:?} failed:\n{}",
        String::from_utf8_lossy(&output.stderr)
    );
}

/// The share of pixels that differ by more than `levels` in any channel.
fn share_off_by_more_than(a: &image::RgbaImage, b: &image::RgbaImage, levels: u8) -> f64 {
    assert_eq!(a.dimensions(), b.dimensions());
    let off = a
        .pixels()
        .zip(b.pixels())
        .filter(|(p, q)| (0..3).any(|c| p.0[c].abs_diff(q.0[c]) > levels))
        .count();
    off as f64 / f64::from(a.width() * a.height())
}

#[test]
fn window_screenshot_matches_the_headless_render_of_the_same_moment() {
    let Some((display, _server)) = session(Needs::Display) else {
        return;
    };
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
        .output()
        .unwrap();
    let said = String::from_utf8_lossy(&output.stderr).into_owned();
    (output.status.code(), said)
}

#[test]
fn a_scripted_view_fails_as_render_does_and_its_screenshot_follows_the_output_rules() {
    let Some((display, _server)) = session(Needs::Display) else {
        return;
    };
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
    let Some((display, _server)) = session(Needs::Display) else {
        return;
    };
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

/// The X window of a viewer process, once it has one.
fn window_of(display: &str, child: &mut std::process::Child) -> String {
    let pid = child.id().to_string();
    let started = Instant::now();
    loop {
        let found = xdotool(display, &["search", "--pid", &pid]).unwrap_or_default();
        if let Some(id) = found.lines().next() {
            return id.to_string();
        }
        if let Some(status) = child.try_wait().unwrap() {
            let mut stderr = String::new();
            if let Some(mut pipe) = child.stderr.take() {
                std::io::Read::read_to_string(&mut pipe, &mut stderr).unwrap();
            }
            panic!("the viewer exited ({status}) before showing a window:\n{stderr}");
        }
        assert!(
            started.elapsed() < Duration::from_secs(20),
            "no window appeared"
        );
        std::thread::sleep(Duration::from_millis(100));
    }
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

/// Screenshots numbered from `*next` on, one after another, until one satisfies `done`: for
/// what the viewer does a frame or a camera glide after an event. Fails after 10 s.
fn screenshot_until(
    display: &str,
    dir: &Path,
    next: &mut u32,
    what: &str,
    done: impl Fn(&image::RgbaImage) -> bool,
) -> image::RgbaImage {
    let started = Instant::now();
    loop {
        let shot = screenshot(display, dir, *next);
        *next += 1;
        if done(&shot) {
            return shot;
        }
        assert!(started.elapsed() < Duration::from_secs(10), "{what}");
        std::thread::sleep(Duration::from_millis(100));
    }
}

/// Presses the left button at `from` in the window, moves to `to` and lets go (XTEST input).
fn left_drag(display: &str, window: &str, from: (u32, u32), to: (u32, u32)) {
    let (from, to) = (
        [from.0.to_string(), from.1.to_string()],
        [to.0.to_string(), to.1.to_string()],
    );
    xdotool(
        display,
        &[
            "mousemove",
            "--window",
            window,
            &from[0],
            &from[1],
            "mousedown",
            "1",
        ],
    );
    xdotool(
        display,
        &[
            "mousemove",
            "--window",
            window,
            &to[0],
            &to[1],
            "mouseup",
            "1",
        ],
    );
}

/// Runs `xdotool` against the display; `None` when it is not installed.
fn xdotool(display: &str, args: &[&str]) -> Option<String> {
    let output = Command::new("xdotool")
        .args(args)
        .env("DISPLAY", display)
        .output()
        .ok()?;
    Some(String::from_utf8_lossy(&output.stdout).trim().to_string())
}

#[test]
fn resizing_hiding_real_input_screenshots_and_esc_work() {
    let Some((display, _server)) = session(Needs::Xdotool) else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let mut child = Command::new(env!("CARGO_BIN_EXE_phong"))
        .args(["view", "--width", "320", "--height", "240"])
        .current_dir(dir.path())
        .env("DISPLAY", &display)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let window = window_of(&display, &mut child);
    for size in [["200", "150"], ["1", "1"], ["3000", "2000"], ["640", "480"]] {
        xdotool(&display, &["windowsize", &window, size[0], size[1]]);
        std::thread::sleep(Duration::from_millis(400));
        assert!(
            child.try_wait().unwrap().is_none(),
            "the viewer died at {size:?}"
        );
    }
    // Hidden and shown again, as minimising does where a window manager runs.
    xdotool(&display, &["windowunmap", &window]);
    std::thread::sleep(Duration::from_millis(400));
    xdotool(&display, &["windowmap", &window]);
    std::thread::sleep(Duration::from_millis(400));
    assert!(
        child.try_wait().unwrap().is_none(),
        "the viewer died when hidden"
    );
    // Real input (XTEST) into the focused window: winit ignores synthetic events. P saves a
    // screenshot; a left-drag orbits; P again; the two must differ.
    xdotool(&display, &["windowfocus", "--sync", &window]);
    let mut next = 1;
    let before = screenshot_until(
        &display,
        dir.path(),
        &mut next,
        "the screenshots never had the window's new size",
        |shot| shot.dimensions() == (640, 480),
    );
    left_drag(&display, &window, (200, 240), (320, 240));
    screenshot_until(
        &display,
        dir.path(),
        &mut next,
        "a drag moved no more than a fifth of the pixels",
        |after| share_off_by_more_than(&before, after, 2) > 0.2,
    );
    xdotool(&display, &["key", "Escape"]);
    let started = Instant::now();
    let status = loop {
        if let Some(status) = child.try_wait().unwrap() {
            break status;
        }
        if started.elapsed() > Duration::from_secs(10) {
            let _ = child.kill();
            panic!("Esc did not quit the viewer");
        }
        std::thread::sleep(Duration::from_millis(50));
    };
    assert!(status.success(), "{status:?}");
}

#[test]
fn a_scene_broken_at_launch_shows_once_fixed_and_its_camera_then_orbits() {
    let Some((display, _server)) = session(Needs::Xdotool) else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("scene.ron");
    std::fs::write(&scene, "Scene(camera: (eye: (0, 0, 3), target: (0, 0, 0)), lights: [Point(position: (0, 0, 2))], objects: [(obj: \"quad.obj\")])").unwrap();
    let mut child = small_viewer(&display, dir.path(), &["scene.ron"]);
    let window = window_of(&display, &mut child);
    xdotool(&display, &["windowfocus", "--sync", &window]);
    let broken_title = title_with(&display, &window, "ERROR");
    assert!(
        broken_title.contains("ERROR: quad.obj: cannot read OBJ file"),
        "{broken_title:?}"
    );
    let lit = |image: &image::RgbaImage| image.pixels().filter(|p| p.0[0] > 40).count();
    let broken = screenshot(&display, dir.path(), 1);
    assert_eq!(lit(&broken), 0, "a broken scene shows only the background");
    std::fs::write(
        dir.path().join("quad.obj"),
        "v -1 -1 0\nv 1 -1 0\nv 1 1 0\nv -1 1 0\nf 1 2 3 4\n",
    )
    .unwrap();
    let mut next = 2;
    let fixed = screenshot_until(
        &display,
        dir.path(),
        &mut next,
        "the fixed scene never showed its quad",
        |shot| lit(shot) > 1000,
    );
    left_drag(&display, &window, (40, 60), (100, 60));
    screenshot_until(
        &display,
        dir.path(),
        &mut next,
        "the camera rig does not work after the late load",
        |orbited| share_off_by_more_than(&fixed, orbited, 2) > 0.05,
    );
    assert!(child.try_wait().unwrap().is_none(), "the viewer is alive");
    let _ = child.kill();
    let _ = child.wait();
}

/// `phong view ARGS` in a 160x120 window, run in `dir`, its output piped.
fn small_viewer(display: &str, dir: &Path, args: &[&str]) -> std::process::Child {
    Command::new(env!("CARGO_BIN_EXE_phong"))
        .args(["view", "--width", "160", "--height", "120"])
        .args(args)
        .current_dir(dir)
        .env("DISPLAY", display)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

/// The viewer's window title.
fn title(display: &str, window: &str) -> String {
    xdotool(display, &["getwindowname", window]).unwrap_or_default()
}

/// Waits until the title holds `part`; returns it.
fn title_with(display: &str, window: &str, part: &str) -> String {
    let started = Instant::now();
    loop {
        let now = title(display, window);
        if now.contains(part) {
            return now;
        }
        assert!(
            started.elapsed() < Duration::from_secs(10),
            "the title never said {part:?}: {now:?}"
        );
        std::thread::sleep(Duration::from_millis(50));
    }
}

#[test]
fn the_title_says_what_the_viewer_is_doing_and_screenshots_keep_earlier_ones() {
    let Some((display, _server)) = session(Needs::Xdotool) else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("phong-screenshot-1.png"), "an earlier one").unwrap();
    // -v: the load's log line, which the Esc-during-a-load test looks for, is seen here.
    let mut child = small_viewer(&display, dir.path(), &["-v"]);
    let window = window_of(&display, &mut child);
    xdotool(&display, &["windowfocus", "--sync", &window]);
    let loaded = title_with(&display, &window, "orbit");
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
        xdotool(&display, &["key", key]);
        let now = title_with(&display, &window, expected);
        assert!(now.chars().count() <= 200, "{now:?}");
    }
    // The next free number; the earlier file is kept.
    let shot = screenshot(&display, dir.path(), 2);
    assert_eq!(shot.dimensions(), (160, 120));
    assert_eq!(
        std::fs::read(dir.path().join("phong-screenshot-1.png")).unwrap(),
        b"an earlier one"
    );
    xdotool(&display, &["key", "Escape"]);
    let output = child.wait_with_output().unwrap();
    let said = String::from_utf8_lossy(&output.stdout);
    assert!(
        said.contains("wrote phong-screenshot-2.png (160x120)"),
        "{said}"
    );
    let logged = String::from_utf8_lossy(&output.stderr);
    assert!(logged.contains("loaded in "), "{logged}");
}

#[test]
fn the_window_shows_at_once_counts_a_large_load_and_esc_quits_during_it() {
    let Some((display, _server)) = session(Needs::Xdotool) else {
        return;
    };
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
    // -v logs "loaded in … ms" when the World takes the loaded scene.
    let mut child = small_viewer(&display, dir.path(), &["-v", "grid.obj"]);
    let window = window_of(&display, &mut child);
    let loading = title_with(&display, &window, "loading grid.obj");
    assert!(loading.contains(" %… "), "{loading:?}");
    xdotool(&display, &["windowfocus", "--sync", &window]);
    xdotool(&display, &["key", "Escape"]);
    let asked = Instant::now();
    while child.try_wait().unwrap().is_none() {
        if asked.elapsed() > Duration::from_secs(30) {
            let _ = child.kill();
            panic!("Esc did not quit the viewer");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    let output = child.wait_with_output().unwrap();
    assert!(output.status.success(), "{:?}", output.status);
    let said = String::from_utf8_lossy(&output.stderr);
    assert!(
        !said.contains("loaded in"),
        "Esc waited for the load to finish:\n{said}"
    );
    assert!(title(&display, &window).is_empty(), "the window is gone");
}

/// Drops `file` on `window` as a file manager does: the XDND protocol, with this test as the
/// source holding the selection that names the file.
fn drop_file(display: &str, window: &str, file: &Path) {
    use x11rb::connection::Connection;
    use x11rb::protocol::Event;
    use x11rb::protocol::xproto::{
        ClientMessageEvent, ConnectionExt as _, CreateWindowAux, EventMask, PropMode,
        SELECTION_NOTIFY_EVENT, SelectionNotifyEvent, WindowClass,
    };
    use x11rb::wrapper::ConnectionExt as _;

    let (conn, screen) = x11rb::connect(Some(display)).expect("connect to X");
    let root = conn.setup().roots[screen].root;
    let target: u32 = window.parse().expect("a window id");
    let source = conn.generate_id().unwrap();
    conn.create_window(
        0,
        source,
        root,
        0,
        0,
        1,
        1,
        0,
        WindowClass::INPUT_OUTPUT,
        0,
        &CreateWindowAux::new(),
    )
    .unwrap();
    let atom = |name: &str| {
        conn.intern_atom(false, name.as_bytes())
            .unwrap()
            .reply()
            .unwrap()
            .atom
    };
    let [
        selection,
        uri_list,
        enter,
        position,
        drop,
        status,
        finished,
        copy,
    ] = [
        "XdndSelection",
        "text/uri-list",
        "XdndEnter",
        "XdndPosition",
        "XdndDrop",
        "XdndStatus",
        "XdndFinished",
        "XdndActionCopy",
    ]
    .map(atom);
    conn.set_selection_owner(source, selection, x11rb::CURRENT_TIME)
        .unwrap();
    let send = |kind: u32, data: [u32; 5]| {
        let message = ClientMessageEvent::new(32, target, kind, data);
        conn.send_event(false, target, EventMask::NO_EVENT, message)
            .unwrap();
        conn.flush().unwrap();
    };
    // Version 5, one type: a list of URIs.
    send(enter, [source, 5 << 24, uri_list, 0, 0]);
    send(position, [source, 0, (10 << 16) | 10, 0, copy]);
    let uri = format!("file://{}\r\n", file.display());
    let (mut served, mut accepted) = (false, false);
    let started = Instant::now();
    let mut wait_for = |done: &dyn Fn(bool, bool) -> bool| {
        while !done(served, accepted) {
            assert!(
                started.elapsed() < Duration::from_secs(10),
                "the window did not take the drop"
            );
            match conn.poll_for_event().unwrap() {
                Some(Event::SelectionRequest(request)) => {
                    conn.change_property8(
                        PropMode::REPLACE,
                        request.requestor,
                        request.property,
                        request.target,
                        uri.as_bytes(),
                    )
                    .unwrap();
                    let notify = SelectionNotifyEvent {
                        response_type: SELECTION_NOTIFY_EVENT,
                        sequence: 0,
                        time: request.time,
                        requestor: request.requestor,
                        selection: request.selection,
                        target: request.target,
                        property: request.property,
                    };
                    conn.send_event(false, request.requestor, EventMask::NO_EVENT, notify)
                        .unwrap();
                    conn.flush().unwrap();
                    served = true;
                }
                Some(Event::ClientMessage(message)) if message.type_ == status => {
                    accepted = message.data.as_data32()[1] & 1 == 1;
                }
                Some(Event::ClientMessage(message)) if message.type_ == finished => {
                    return;
                }
                _ => std::thread::sleep(Duration::from_millis(10)),
            }
        }
    };
    wait_for(&|served, accepted| served && accepted);
    // The window reads the selection before it can take the drop.
    std::thread::sleep(Duration::from_millis(300));
    send(drop, [source, 0, 0, 0, 0]);
    wait_for(&|_, _| false);
}

#[test]
fn a_scene_or_model_dropped_on_the_window_opens_in_it() {
    let Some((display, _server)) = session(Needs::Xdotool) else {
        return;
    };
    let dir = common::folder_with(&[
        ("quad.obj", common::QUAD_OBJ),
        (
            "quad.ron",
            "Scene(camera: (eye: (0, 0, 3), target: (0, 0, 0)), lights: [Point(position: (0, 0, 2))], objects: [(obj: \"quad.obj\", material: Preset(\"ruby\"))])",
        ),
        ("notes.txt", "not a scene"),
    ]);
    let mut child = small_viewer(&display, dir.path(), &[]);
    let window = window_of(&display, &mut child);
    title_with(&display, &window, "cornell_box.ron — orbit");
    drop_file(&display, &window, &dir.path().join("quad.ron"));
    title_with(&display, &window, "phong — quad.ron — orbit");
    xdotool(&display, &["windowfocus", "--sync", &window]);
    let ruby = screenshot(&display, dir.path(), 1);
    let red = ruby
        .pixels()
        .filter(|p| p.0[0] > 60 && p.0[1] < 30 && p.0[2] < 30)
        .count();
    assert!(red > 2000, "the dropped ruby quad shows: {red} red pixels");
    drop_file(&display, &window, &dir.path().join("notes.txt"));
    drop_file(&display, &window, &dir.path().join("quad.obj"));
    title_with(&display, &window, "phong — quad.obj — orbit");
    let _ = child.kill();
    let output = child.wait_with_output().unwrap();
    let said = String::from_utf8_lossy(&output.stderr);
    assert!(
        said.contains("cannot open")
            && said.contains("notes.txt: drop a scene (.ron) or a model (.obj)"),
        "{said}"
    );
}

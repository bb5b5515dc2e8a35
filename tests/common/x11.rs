//! Driving the real viewer as a user does: an X server of the test's own, the viewer started as
//! a process, input through the server (XTEST, by xdotool), and the window's pixels read from
//! the server, as a screenshot tool sees them, not through the engine's own readback.
//!
//! Every test starts its own Xvfb, whether `DISPLAY` is set or not: a user's desktop has its own
//! focus, windows and compositor, which a test must not borrow. Without Xvfb (or xdotool, where
//! a test needs input) a test says so and passes, except under CI (`CI` set), which installs
//! both. The server and every viewer are stopped when their guards drop, also when a test fails.

use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use image::RgbaImage;

/// An X server this test started, stopped when dropped.
pub struct Xvfb {
    child: Child,
    pub display: String,
}

/// Held while a server starts or stops. A server that is stopping removes its socket file after
/// its lock, so a server starting meanwhile could take the freed number and lose its socket.
static SERVER_CHANGES: std::sync::Mutex<()> = std::sync::Mutex::new(());

impl Drop for Xvfb {
    /// SIGTERM, so the server removes its lock and socket (SIGKILL would leave them behind).
    fn drop(&mut self) {
        let _changing = SERVER_CHANGES.lock();
        let terminated = Command::new("kill")
            .arg(self.child.id().to_string())
            .status();
        if !terminated.is_ok_and(|s| s.success()) {
            let _ = self.child.kill();
        }
        let _ = self.child.wait();
    }
}

/// Starts a server of this test's own; `None` when Xvfb is not installed.
fn start_xvfb() -> Option<Xvfb> {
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
    let mut number = String::new();
    let read = std::io::BufRead::read_line(&mut std::io::BufReader::new(stdout), &mut number);
    let server = Xvfb {
        child,
        display: format!(":{}", number.trim()),
    };
    (read.is_ok() && !number.trim().is_empty()).then_some(server)
}

#[derive(PartialEq)]
pub enum Needs {
    Display,
    Xdotool,
}

/// The server for one test; `None` (after saying why) when this machine cannot run the test,
/// which CI must be able to.
pub fn session(needs: Needs) -> Option<Xvfb> {
    let in_ci = std::env::var_os("CI").is_some();
    let Some(server) = start_xvfb() else {
        assert!(!in_ci, "CI must provide Xvfb for the window tests");
        eprintln!("skipped: no Xvfb to start");
        return None;
    };
    if needs == Needs::Xdotool && xdotool(&server.display, &["version"]).is_none() {
        assert!(!in_ci, "CI must provide xdotool for the window tests");
        eprintln!("skipped: no xdotool");
        return None;
    }
    Some(server)
}

/// A `phong` process on the test's display, killed when dropped, so a failing test leaves no
/// viewer running. What it prints is gathered as it prints it, so a chatty viewer never blocks
/// on a full pipe, and a test can wait for a log line.
pub struct Phong {
    child: Child,
    stdout: Arc<Mutex<String>>,
    stderr: Arc<Mutex<String>>,
}

impl Drop for Phong {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// Reads `pipe` into `into` until it closes.
fn gather(pipe: impl std::io::Read + Send + 'static, into: Arc<Mutex<String>>) {
    std::thread::spawn(move || {
        for line in std::io::BufRead::lines(std::io::BufReader::new(pipe)) {
            let Ok(line) = line else { break };
            let mut text = into.lock().unwrap();
            text.push_str(&line);
            text.push('\n');
        }
    });
}

impl Phong {
    /// `phong ARGS` in `dir` on `display`, with `RUST_LOG` set to `log`.
    pub fn start(display: &str, dir: &Path, args: &[&str], log: &str) -> Self {
        let mut child = Command::new(env!("CARGO_BIN_EXE_phong"))
            .args(args)
            .current_dir(dir)
            .env("DISPLAY", display)
            .env("RUST_LOG", log)
            .env("XDG_RUNTIME_DIR", super::runtime_dir())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("start phong");
        let (stdout, stderr) = (Arc::default(), Arc::default());
        gather(child.stdout.take().unwrap(), Arc::clone(&stdout));
        gather(child.stderr.take().unwrap(), Arc::clone(&stderr));
        Self {
            child,
            stdout,
            stderr,
        }
    }

    pub fn id(&self) -> u32 {
        self.child.id()
    }

    pub fn is_running(&mut self) -> bool {
        self.child.try_wait().unwrap().is_none()
    }

    /// What it has printed to stdout so far.
    pub fn stdout(&self) -> String {
        self.stdout.lock().unwrap().clone()
    }

    /// What it has printed to stderr so far.
    pub fn stderr(&self) -> String {
        self.stderr.lock().unwrap().clone()
    }

    /// Waits until its stderr holds `part`.
    pub fn wait_for_log(&mut self, part: &str) {
        let started = Instant::now();
        while !self.stderr().contains(part) {
            assert!(
                self.is_running(),
                "phong exited before saying {part:?}:\n{}",
                self.stderr()
            );
            assert!(
                started.elapsed() < Duration::from_secs(30),
                "phong never said {part:?}:\n{}",
                self.stderr()
            );
            std::thread::sleep(Duration::from_millis(20));
        }
    }

    /// Waits for it to exit by itself, and returns how.
    pub fn wait_for_exit(&mut self, within: Duration) -> std::process::ExitStatus {
        let started = Instant::now();
        loop {
            if let Some(status) = self.child.try_wait().unwrap() {
                // The pipes' last lines.
                std::thread::sleep(Duration::from_millis(100));
                return status;
            }
            assert!(started.elapsed() < within, "phong did not exit");
            std::thread::sleep(Duration::from_millis(20));
        }
    }

    /// The X window of the process, once it has one.
    pub fn window(&mut self, display: &str) -> String {
        let pid = self.id().to_string();
        let started = Instant::now();
        loop {
            let found = xdotool(display, &["search", "--pid", &pid]).unwrap_or_default();
            if let Some(id) = found.lines().next() {
                return id.to_string();
            }
            if !self.is_running() {
                std::thread::sleep(Duration::from_millis(100));
                panic!(
                    "the viewer exited before showing a window:\n{}",
                    self.stderr()
                );
            }
            assert!(
                started.elapsed() < Duration::from_secs(20),
                "no window appeared"
            );
            std::thread::sleep(Duration::from_millis(100));
        }
    }
}

/// Runs `xdotool` against the display; `None` when it is not installed.
pub fn xdotool(display: &str, args: &[&str]) -> Option<String> {
    let output = Command::new("xdotool")
        .args(args)
        .env("DISPLAY", display)
        .output()
        .ok()?;
    Some(String::from_utf8_lossy(&output.stdout).trim().to_string())
}

/// The window's pixels as the X server holds them: what a screenshot tool (`import -window`)
/// takes, whatever the engine thinks it drew.
pub fn grab(display: &str, window: &str) -> RgbaImage {
    use x11rb::connection::Connection;
    use x11rb::protocol::xproto::{ConnectionExt as _, ImageFormat};

    let (conn, screen) = x11rb::connect(Some(display)).expect("connect to X");
    let id: u32 = window.parse().expect("a window id");
    let geometry = conn.get_geometry(id).unwrap().reply().unwrap();
    let (width, height) = (geometry.width, geometry.height);
    let reply = conn
        .get_image(ImageFormat::Z_PIXMAP, id, 0, 0, width, height, !0)
        .unwrap()
        .reply()
        .unwrap();
    let setup = conn.setup();
    assert_eq!(reply.depth, 24, "a 24-bit visual");
    let bits = setup
        .pixmap_formats
        .iter()
        .find(|f| f.depth == 24)
        .map(|f| f.bits_per_pixel)
        .unwrap();
    assert_eq!(bits, 32, "pixels of 4 bytes");
    let visual = setup.roots[screen]
        .allowed_depths
        .iter()
        .flat_map(|d| &d.visuals)
        .find(|v| v.visual_id == reply.visual)
        .unwrap();
    let shift = |mask: u32| mask.trailing_zeros();
    let (r, g, b) = (
        shift(visual.red_mask),
        shift(visual.green_mask),
        shift(visual.blue_mask),
    );
    let little_endian = setup.image_byte_order == x11rb::protocol::xproto::ImageOrder::LSB_FIRST;
    let mut image = RgbaImage::new(u32::from(width), u32::from(height));
    for (pixel, bytes) in image.pixels_mut().zip(reply.data.chunks_exact(4)) {
        let bytes: [u8; 4] = bytes.try_into().unwrap();
        let value = if little_endian {
            u32::from_le_bytes(bytes)
        } else {
            u32::from_be_bytes(bytes)
        };
        let channel = |at: u32| ((value >> at) & 0xff) as u8;
        *pixel = image::Rgba([channel(r), channel(g), channel(b), 255]);
    }
    image
}

/// Grabs the window until `done` holds for what it shows (a frame or a camera glide after an
/// event); the image that did. Fails after 20 s, naming `what`.
pub fn grab_until(
    display: &str,
    window: &str,
    what: &str,
    done: impl Fn(&RgbaImage) -> bool,
) -> RgbaImage {
    let started = Instant::now();
    loop {
        let shot = grab(display, window);
        if done(&shot) {
            return shot;
        }
        if started.elapsed() > Duration::from_secs(20) {
            let keep = std::env::temp_dir().join("phong-window-test-last-grab.png");
            let _ = shot.save(&keep);
            panic!("{what} (the last grab is in {})", keep.display());
        }
        std::thread::sleep(Duration::from_millis(100));
    }
}

/// The share of pixels that differ by more than `levels` in any channel.
pub fn share_off_by_more_than(a: &RgbaImage, b: &RgbaImage, levels: u8) -> f64 {
    if a.dimensions() != b.dimensions() {
        return 1.0;
    }
    let off = a
        .pixels()
        .zip(b.pixels())
        .filter(|(p, q)| (0..3).any(|c| p.0[c].abs_diff(q.0[c]) > levels))
        .count();
    off as f64 / f64::from(a.width() * a.height())
}

/// Whether the window shows what `phong render` writes for the same scene and size: at most
/// 0.1 % of pixels more than 2 levels off (the rasterizer's edge pixels between the window's
/// surface format and the offscreen one).
pub fn looks_like(shown: &RgbaImage, rendered: &RgbaImage) -> bool {
    share_off_by_more_than(shown, rendered, 2) < 0.001
}

/// The window's title.
pub fn title(display: &str, window: &str) -> String {
    xdotool(display, &["getwindowname", window]).unwrap_or_default()
}

/// Waits until the title holds `part`; returns it.
pub fn title_with(display: &str, window: &str, part: &str) -> String {
    let started = Instant::now();
    loop {
        let now = title(display, window);
        if now.contains(part) {
            return now;
        }
        assert!(
            started.elapsed() < Duration::from_secs(20),
            "the title never said {part:?}: {now:?}"
        );
        std::thread::sleep(Duration::from_millis(50));
    }
}

/// Presses the left button at `from` in the window, moves to `to` and lets go (XTEST input).
pub fn left_drag(display: &str, window: &str, from: (u32, u32), to: (u32, u32)) {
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

/// Drops `file` on `window` as a file manager does: the XDND protocol, with this test as the
/// source holding the selection that names the file.
pub fn drop_file(display: &str, window: &str, file: &Path) {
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

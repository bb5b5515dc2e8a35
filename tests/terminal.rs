//! What phong prints, whatever the names it prints hold: no byte a terminal acts on reaches it,
//! every message stays one line, and `init` writes only scenes that load (or refuses the name).

mod common;

use std::ffi::OsStr;
use std::os::unix::ffi::OsStrExt;
use std::path::Path;

use common::{QUAD_OBJ, folder_with, phong, stderr, stdout};
use proptest::prelude::*;

/// The output's text, checked to hold no control character but the line breaks.
fn shown(bytes: &[u8]) -> String {
    let text = String::from_utf8_lossy(bytes).into_owned();
    assert!(
        !text.chars().any(|c| c != '\n' && c.is_control()),
        "a control character reached the terminal: {text:?}"
    );
    text
}

#[test]
fn every_print_in_the_source_goes_through_the_terminal_module() {
    let direct = [
        "println!",
        "print!(",
        "eprintln!",
        "eprint!(",
        "dbg!",
        "io::stdout()",
        "io::stderr()",
    ];
    let mut bypasses = Vec::new();
    for file in common::files_under(&common::repo().join("src"), "rs") {
        if file.ends_with("core/terminal.rs") {
            continue;
        }
        let text = std::fs::read_to_string(&file).unwrap();
        for (i, line) in text.lines().enumerate() {
            let code = line.split("//").next().unwrap_or("");
            let prints = direct.iter().any(|p| code.contains(p));
            // A progress bar's message is drawn on the terminal too.
            let unescaped_message = code.contains("set_message(") && !code.contains("visible");
            if prints || unescaped_message {
                bypasses.push(format!("{}:{}: {}", file.display(), i + 1, line.trim()));
            }
        }
    }
    assert!(
        bypasses.is_empty(),
        "printed without core::terminal:\n{}",
        bypasses.join("\n")
    );
}

#[test]
fn a_newline_in_a_file_name_stays_in_its_one_message() {
    let dir = tempfile::tempdir().unwrap();
    let output = phong(dir.path(), &["check", "a\nb.ron: error: forged"]);
    assert_eq!(output.status.code(), Some(2));
    let text = shown(&output.stderr);
    assert_eq!(
        text,
        "a\\nb.ron: error: forged: error: cannot read scene file: no such file\n"
    );
}

#[test]
fn the_names_in_wrote_lines_and_inspect_rows_are_escaped() {
    let scene = "Scene(camera: (eye: (0, 0, 3), target: (0, 0, 0)),
        lights: [Point(position: (0, 0, 2))],
        objects: [(name: \"lid\\u{1b}[2J\\nforged row\", obj: \"quad.obj\")])";
    let dir = folder_with(&[("quad.obj", QUAD_OBJ), ("scene.ron", scene)]);
    let output = phong(
        dir.path(),
        &[
            "render",
            "scene.ron",
            "-o",
            "x\u{1b}]0;title\u{7}.png",
            "--width",
            "8",
            "--height",
            "8",
        ],
    );
    assert!(output.status.success(), "{}", stderr(&output));
    assert_eq!(shown(&output.stdout), "wrote x\\e]0;title\\u{7}.png, 8x8\n");
    assert!(dir.path().join("x\u{1b}]0;title\u{7}.png").exists());

    let output = phong(dir.path(), &["inspect", "scene.ron"]);
    assert!(output.status.success(), "{}", stderr(&output));
    let text = shown(&output.stdout);
    assert!(
        text.lines()
            .any(|l| l.starts_with("  lid\\e[2J\\nforged row: quad.obj")),
        "{text}"
    );
    assert!(!text.lines().any(|l| l.starts_with("forged row")), "{text}");
}

#[test]
fn a_frame_pattern_keeps_every_byte_of_the_name() {
    let dir = folder_with(&[("quad.obj", QUAD_OBJ)]);
    let pattern = OsStr::from_bytes(b"caf\xe9_{frame:02}\xff.png");
    let args = [
        "render", "quad.obj", "--frames", "2", "--width", "8", "--height", "8", "-o",
    ];
    let args: Vec<&OsStr> = args.iter().map(OsStr::new).chain([pattern]).collect();
    let output = phong(dir.path(), &args);
    assert!(output.status.success(), "{}", stderr(&output));
    for frame in [b"00", b"01"] {
        let name = [&b"caf\xe9_"[..], frame, b"\xff.png"].concat();
        let path = dir.path().join(OsStr::from_bytes(&name));
        assert!(path.exists(), "{} was not written", path.display());
    }
}

#[test]
fn init_refuses_a_name_that_is_not_utf8_naming_it() {
    let dir = tempfile::tempdir().unwrap();
    let model = dir.path().join(OsStr::from_bytes(b"caf\xe9.obj"));
    std::fs::write(&model, QUAD_OBJ).unwrap();
    let output = phong(
        dir.path(),
        &[OsStr::new("init"), OsStr::from_bytes(b"caf\xe9.obj")],
    );
    assert_eq!(output.status.code(), Some(2), "{}", stderr(&output));
    assert!(
        stderr(&output).starts_with("phong init: error: caf\u{FFFD}.obj: the name is not UTF-8"),
        "{}",
        stderr(&output)
    );
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
}

/// Bytes a file name may hold on Linux (anything but `/` and NUL), weighted toward those that
/// need escaping in RON or on a terminal.
fn name_byte() -> impl Strategy<Value = u8> {
    prop_oneof![
        b'a'..=b'z',
        Just(b'"'),
        Just(b'\\'),
        Just(b'\n'),
        Just(b'\r'),
        Just(b'\t'),
        Just(0x1b),
        Just(0x7f),
        Just(b' '),
        Just(b'{'),
        Just(b'}'),
        Just(b'/').prop_map(|_| b'-'),
        0x80u8..=0xff,
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]

    /// For any model name, `init` writes a scene that `check` loads, naming that model, or
    /// refuses the name with one message: never a broken or wrong file.
    #[test]
    fn init_then_check_succeeds_or_init_refused(
        stem in prop::collection::vec(name_byte(), 1..10)
            .prop_map(|mut b| { b.extend_from_slice(b".obj"); b })
    ) {
        let dir = tempfile::tempdir().unwrap();
        let name = OsStr::from_bytes(&stem);
        std::fs::write(dir.path().join(name), QUAD_OBJ).unwrap();
        let run = |args: &[&OsStr]| phong(dir.path(), args);
        let init = run(&[
            OsStr::new("init"),
            OsStr::new("-o"),
            OsStr::new("scene.ron"),
            OsStr::new("--"),
            name,
        ]);
        let said = shown(&init.stderr);
        if init.status.success() {
            let check = run(&[OsStr::new("check"), OsStr::new("scene.ron")]);
            prop_assert!(check.status.success(), "{:?}: {}", name, stderr(&check));
            prop_assert!(stdout(&check).contains("1 object, 1 part, 2 triangles"));
            // The scene names the model itself, byte for byte.
            let written = std::fs::read_to_string(dir.path().join("scene.ron")).unwrap();
            let scene = phong::scene::parse_scene_syntax(&written, Path::new("scene.ron")).unwrap();
            prop_assert_eq!(scene.objects[0].obj.as_os_str().as_bytes(), &stem[..]);
        } else {
            prop_assert_eq!(init.status.code(), Some(2));
            prop_assert_eq!(said.lines().count(), 1, "{}", said);
            prop_assert!(said.starts_with("phong init: error: "), "{}", said);
            prop_assert!(!dir.path().join("scene.ron").exists());
        }
    }
}

//! The bad-input corpus: every folder of `tests/bad_input/` is a scene with the files it names,
//! and its `expected` file holds exactly what loading it says: `ok`, each object's reading of
//! its groups and each part's triangles (and segments and points) and material, then its
//! warnings; or every error, each naming the file (and line and byte where there is one) and
//! what is wrong, then the warnings. Files no repository can hold (a FIFO, a device) are made
//! here.
//!
//! Each line is shown as a terminal shows it (control characters escaped). The `terminal-*`
//! cases, whose names and paths hold bytes a terminal acts on, also keep in `printed` exactly
//! what `phong check` prints for them, stdout then stderr.
//!
//! `PHONG_BLESS=1 cargo test --test bad_input` writes the `expected` and `printed` files afresh
//! and then fails, so a blessing run never passes; read every changed line before committing it.

mod common;

use std::path::Path;

use std::sync::Arc;

use phong::assets;
use phong::core::error::Severity;
use phong::core::terminal;
use phong::core::texture::TextureImage;

/// What loading the scene in `folder` says, with the folder's path left out of file names.
fn outcome(folder: &Path) -> String {
    let prefix = format!("{}/", folder.display());
    let lines: Vec<String> = match assets::load_scene(&folder.join("scene.ron")) {
        Ok(scene) => std::iter::once("ok".to_string())
            .chain(scene.objects.iter().flat_map(|object| {
                std::iter::once(format!(
                    "object {:?}: groups {:?}",
                    object.name, object.reading
                ))
                .chain(
                    object
                        .parts
                        .iter()
                        .map(|part| part_line(part, &scene.textures)),
                )
            }))
            .chain(
                scene
                    .warnings
                    .iter()
                    .map(|w| w.diagnostic(Severity::Warning)),
            )
            .collect(),
        // Errors, then what the failed load also warned of.
        Err(problems) => problems.diagnostics(),
    };
    // A folder itself (named as `.`) has no slash after it.
    let folder_itself = folder.display().to_string();
    lines
        .iter()
        .map(|line| terminal::visible(line))
        .collect::<Vec<_>>()
        .join("\n")
        .replace(&prefix, "")
        .replace(&folder_itself, ".")
        + "\n"
}

/// What `phong check scene.ron` prints in `folder`, stdout then stderr, checked to hold no byte
/// a terminal acts on but the line breaks.
fn printed(folder: &Path) -> Vec<u8> {
    let output = common::phong(folder, &["check", "scene.ron"]);
    let shown = [output.stdout, output.stderr].concat();
    let text = String::from_utf8_lossy(&shown);
    assert!(
        !text.chars().any(|c| c != '\n' && c.is_control()),
        "{}: phong check printed a control character: {text:?}",
        folder.display()
    );
    shown
}

/// A part as the corpus shows it: name, triangles, the material's name, source and terms, each
/// map's size and first pixel, so a texture read in another format or through another spelling
/// of its name is seen to be read, and the first vertex colour where there are colours.
fn part_line(part: &assets::LoadedPart, textures: &[Arc<TextureImage>]) -> String {
    let maps = &part.maps;
    let shown: String = [
        ("map_Kd", maps.diffuse),
        ("map_Ks", maps.specular),
        ("map_Ke", maps.emission),
        ("map_d", maps.alpha),
        ("norm", maps.normal),
    ]
    .into_iter()
    .filter_map(|(role, index)| {
        let image = &textures[index?];
        let [r, g, b, a] = image.rgba[..4] else {
            unreachable!("an image has a pixel")
        };
        Some(format!(
            " {role} {}x{} first pixel ({r} {g} {b} {a})",
            image.width, image.height
        ))
    })
    .collect();
    let colors = match part.mesh.colors.first() {
        Some([r, g, b]) => format!(" vertex colours, first ({r} {g} {b})"),
        None => String::new(),
    };
    let unlit: String = [
        (part.mesh.line_count(), "line segments"),
        (part.mesh.point_count(), "points"),
    ]
    .into_iter()
    .filter(|&(n, _)| n > 0)
    .map(|(n, what)| format!(", {n} {what}"))
    .collect();
    let material = &part.material;
    let rgb = |v: glam::Vec3| format!("({} {} {})", v.x, v.y, v.z);
    let opacity = if material.opacity < 1.0 {
        format!(" d {}", material.opacity)
    } else {
        String::new()
    };
    format!(
        "  part {:?}: {} triangles{unlit}, material {:?} from {}: Ka {} Kd {} Ks {} Ns {} Ke {}{opacity}{shown}{colors}",
        part.name,
        part.mesh.triangle_count(),
        material.name,
        part.material_source,
        rgb(material.ambient),
        rgb(material.diffuse),
        rgb(material.specular),
        material.shininess,
        rgb(material.emission)
    )
}

#[test]
fn every_case_of_the_corpus_says_exactly_what_is_expected() {
    let corpus = common::repo().join("tests/bad_input");
    let bless = std::env::var_os("PHONG_BLESS").is_some();
    assert!(
        !bless || std::env::var_os("CI").is_none(),
        "PHONG_BLESS is set under CI: the corpus would check nothing"
    );
    let mut cases: Vec<_> = std::fs::read_dir(&corpus)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.is_dir())
        .collect();
    cases.sort();
    assert!(cases.len() >= 40, "the corpus holds {} cases", cases.len());
    let mut wrong = Vec::new();
    for case in &cases {
        let printed_path = case.join("printed");
        let terminal_case = case
            .file_name()
            .unwrap()
            .to_string_lossy()
            .starts_with("terminal-");
        if terminal_case {
            let shown = printed(case);
            if bless {
                std::fs::write(&printed_path, &shown).unwrap();
            } else if std::fs::read(&printed_path).ok().as_ref() != Some(&shown) {
                wrong.push(format!(
                    "{}: phong check printed\n{}",
                    case.display(),
                    String::from_utf8_lossy(&shown)
                ));
            }
        }
        let said = outcome(case);
        let expected_path = case.join("expected");
        if bless {
            std::fs::write(&expected_path, &said).unwrap();
            continue;
        }
        let expected = std::fs::read_to_string(&expected_path)
            .unwrap_or_else(|_| panic!("{} has no expected file", case.display()));
        if said != expected {
            wrong.push(format!(
                "{}:\n  expected: {}\n  said:     {}",
                case.file_name().unwrap().to_string_lossy(),
                expected.trim_end().replace('\n', "\n            "),
                said.trim_end().replace('\n', "\n            ")
            ));
        }
    }
    assert!(
        !bless,
        "wrote the {} expected files afresh: read the diff, then run again without PHONG_BLESS",
        cases.len()
    );
    assert!(wrong.is_empty(), "{}", wrong.join("\n"));
}

const SCENE: &str = "Scene(camera: (eye: (0, 0, 3), target: (0, 0, 0)), lights: [Point(position: (0, 0, 2))], objects: [(obj: \"a.obj\")])";

#[cfg(unix)]
#[test]
fn a_fifo_or_a_device_is_refused_at_once_not_read() {
    use std::os::unix::fs::symlink;

    let dir = common::folder_with(&[("scene.ron", SCENE)]);
    let fifo = dir.path().join("a.obj");
    let made = std::process::Command::new("mkfifo").arg(&fifo).status();
    if !made.is_ok_and(|s| s.success()) {
        eprintln!("skipped: mkfifo is not available");
        return;
    }
    // Reading a FIFO with no writer would wait forever: the test would hang, not fail.
    assert_eq!(
        outcome(dir.path()),
        "a.obj: error: cannot read OBJ file (objects[0] of scene.ron): a named pipe (FIFO), not a regular file\n"
    );
    std::fs::remove_file(&fifo).unwrap();
    symlink("/dev/zero", &fifo).unwrap();
    assert_eq!(
        outcome(dir.path()),
        "a.obj: error: cannot read OBJ file (objects[0] of scene.ron): a device, not a regular file\n"
    );
    let scene = dir.path().join("scene.ron");
    std::fs::remove_file(&scene).unwrap();
    symlink("/dev/zero", &scene).unwrap();
    assert_eq!(
        outcome(dir.path()),
        "scene.ron: error: cannot read scene file: a device, not a regular file\n"
    );
}

/// A file whose size, taken before it is read, leaves no room for the byte-order mark it starts
/// with: what a file growing while it is opened (an editor saving in place during hot reload)
/// looks like. `/proc/self/environ` is sized 0 and holds the environment, here one variable
/// whose name starts with a mark.
#[cfg(target_os = "linux")]
#[test]
fn a_file_sized_smaller_than_its_byte_order_mark_is_read_not_panicked_on() {
    let dir = tempfile::tempdir().unwrap();
    let output = std::process::Command::new(env!("CARGO_BIN_EXE_phong"))
        .args(["check", "/proc/self/environ"])
        .current_dir(dir.path())
        .env_clear()
        .env("\u{FEFF}A", "1")
        .output()
        .unwrap();
    let said = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(2), "{said}");
    // Read past its mark, it is a scene file whose RON does not parse.
    assert!(said.contains("/proc/self/environ:1:1: error:"), "{said}");
}

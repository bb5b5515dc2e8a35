//! Where input bytes come from: the disk, or the copy of the built-in scene compiled into the
//! binary so that `phong render` works from any folder.
//!
//! Every loader reads through here; paths under [`BUILTIN_ROOT`] are answered from the embedded
//! files, named by their place in the repository.

use std::io;
use std::path::{Component, Path, PathBuf};

/// The folder the built-in files appear to live in.
pub const BUILTIN_ROOT: &str = "<builtin>";

/// The built-in default scene.
pub fn builtin_scene_path() -> PathBuf {
    Path::new(BUILTIN_ROOT).join("scenes/cornell_box.ron")
}

const EMBEDDED: &[(&str, &[u8])] = &[
    (
        "scenes/cornell_box.ron",
        include_bytes!("../../scenes/cornell_box.ron"),
    ),
    (
        "assets/cornell_box/CornellBox-Original.obj",
        include_bytes!("../../assets/cornell_box/CornellBox-Original.obj"),
    ),
    (
        "assets/cornell_box/CornellBox-Original.mtl",
        include_bytes!("../../assets/cornell_box/CornellBox-Original.mtl"),
    ),
];

/// True for paths that name an embedded file's folder tree rather than the disk.
pub fn is_builtin(path: &Path) -> bool {
    path.starts_with(BUILTIN_ROOT)
}

/// Resolves `.` and `..` without touching the disk, so `<builtin>/scenes/../assets/x` finds
/// `assets/x`.
pub fn normalize(path: &Path) -> PathBuf {
    let mut out = PathBuf::new();
    for component in path.components() {
        match component {
            Component::CurDir => {}
            Component::ParentDir if out.file_name().is_some() => {
                out.pop();
            }
            other => out.push(other),
        }
    }
    out
}

pub fn read_bytes(path: &Path) -> io::Result<Vec<u8>> {
    if !is_builtin(path) {
        return std::fs::read(path);
    }
    let normalized = normalize(path);
    let inner = normalized
        .strip_prefix(BUILTIN_ROOT)
        .expect("is_builtin checked the prefix");
    EMBEDDED
        .iter()
        .find(|(name, _)| Path::new(name) == inner)
        .map(|(_, bytes)| bytes.to_vec())
        .ok_or_else(|| io::Error::new(io::ErrorKind::NotFound, "not among the built-in files"))
}

pub fn read_text(path: &Path) -> io::Result<String> {
    String::from_utf8(read_bytes(path)?)
        .map_err(|_| io::Error::new(io::ErrorKind::InvalidData, "file is not UTF-8 text"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn builtin_paths_resolve_through_parent_folders() {
        let obj = builtin_scene_path()
            .parent()
            .unwrap()
            .join("../assets/cornell_box/CornellBox-Original.obj");
        let text = read_text(&obj).unwrap();
        assert!(text.contains("g shortBox"));
        assert_eq!(
            read_bytes(Path::new("<builtin>/nothing.obj"))
                .unwrap_err()
                .kind(),
            io::ErrorKind::NotFound
        );
    }

    #[test]
    fn embedded_files_match_the_repository() {
        for (name, bytes) in EMBEDDED {
            let on_disk = std::fs::read(Path::new(env!("CARGO_MANIFEST_DIR")).join(name)).unwrap();
            assert_eq!(&on_disk, bytes, "{name}");
        }
    }
}

//! Where input bytes come from: the disk, or the copy of the built-in scene compiled into the
//! binary so that `phong render` works from any folder.
//!
//! Every loader reads through here, from a [`Source`]: OBJ files as a stream, which their reader
//! never holds whole, the others whole ([`Source::read_all`]). Paths under [`BUILTIN_ROOT`] are
//! answered from the embedded files, named by their place in the repository. Only regular files are
//! read (a folder, a FIFO or a device is refused before it is opened, so none can hang or flood the
//! reader), and no more than the [`FileKind`]'s limit.

use std::fmt;
use std::io::{self, Read, Seek};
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

/// What a file is read as, which sets how large it may be.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FileKind {
    Scene,
    Obj,
    Mtl,
    Texture,
}

impl FileKind {
    /// The largest file of this kind phong reads: far beyond any real scene, and small enough
    /// that a mistaken path (a disk image, a log) is refused before it fills memory.
    pub fn max_bytes(self) -> u64 {
        const MIB: u64 = 1 << 20;
        match self {
            // A million objects take about 90 MiB of RON.
            FileKind::Scene => 256 * MIB,
            FileKind::Obj => 2048 * MIB,
            FileKind::Mtl => 64 * MIB,
            FileKind::Texture => 512 * MIB,
        }
    }
}

/// Why a file could not be read.
#[derive(Debug, thiserror::Error)]
pub enum ReadError {
    #[error("the path is empty")]
    EmptyPath,
    #[error("no such file")]
    NotFound,
    #[error("{0}, not a regular file")]
    NotRegular(&'static str),
    #[error("the file is {} and larger than the {} phong reads at most from one", Size(*.size), Size(*.limit))]
    TooLarge { size: u64, limit: u64 },
    #[error("{0}")]
    Io(io::Error),
}

/// Byte counts as people read them.
struct Size(u64);

impl fmt::Display for Size {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        const UNITS: [&str; 4] = ["bytes", "KiB", "MiB", "GiB"];
        let mut value = self.0 as f64;
        let mut unit = 0;
        while value >= 1024.0 && unit + 1 < UNITS.len() {
            value /= 1024.0;
            unit += 1;
        }
        if unit == 0 {
            write!(f, "{} bytes", self.0)
        } else {
            write!(f, "{value:.1} {}", UNITS[unit])
        }
    }
}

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
    // `.` (or `a/..`) is the current folder, not an empty path.
    if out.as_os_str().is_empty() && !path.as_os_str().is_empty() {
        out.push(".");
    }
    out
}

/// `file` as seen from `folder`, with `..` where it lies outside it, so a scene written in
/// `folder` keeps finding its model when both move together. Worked on the text of the paths,
/// as the loader resolves them (a symbolic link is not followed, so `mtllib` is looked for where
/// the model is named); the absolute path where a folder cannot be known.
pub fn relative_to(folder: &Path, file: &Path) -> PathBuf {
    let absolute = |p: &Path| std::path::absolute(p).map(|p| normalize(&p));
    let (Ok(from), Ok(to)) = (absolute(folder), absolute(file)) else {
        return file.to_path_buf();
    };
    let shared = from
        .components()
        .zip(to.components())
        .take_while(|(a, b)| a == b)
        .count();
    let mut relative: PathBuf = from.components().skip(shared).map(|_| "..").collect();
    relative.extend(to.components().skip(shared));
    relative
}

/// A file name as Windows exporters write it, with backslashes between folders
/// (`.\textures\wood.png`), as a path of this system; `None` where it has none (or this system
/// takes them as they are).
pub fn with_backslashes_as_separators(name: &str) -> Option<String> {
    (std::path::MAIN_SEPARATOR == '/' && name.contains('\\')).then(|| name.replace('\\', "/"))
}

/// The one file in `path`'s folder whose name matches its file name but for letter case (a
/// model made on Windows names `Wood.PNG` what lies there as `wood.png`); `None` where there is
/// none, or more than one.
pub fn differing_in_case(path: &Path) -> Option<PathBuf> {
    if is_builtin(path) {
        return None;
    }
    let wanted = path.file_name()?.to_str()?.to_lowercase();
    let folder = match path.parent() {
        Some(parent) if !parent.as_os_str().is_empty() => parent,
        _ => Path::new("."),
    };
    let mut found = std::fs::read_dir(folder)
        .ok()?
        .filter_map(Result::ok)
        .map(|entry| entry.path())
        .filter(|candidate| {
            candidate
                .file_name()
                .and_then(|n| n.to_str())
                .is_some_and(|n| n.to_lowercase() == wanted)
        });
    let first = found.next()?;
    found.next().is_none().then_some(first)
}

/// An input opened to be read as a stream, a leading UTF-8 byte-order mark left out: a large
/// OBJ is parsed a window at a time and never held whole.
pub struct Source {
    reader: SourceReader,
    len: u64,
    read: u64,
    limit: u64,
}

enum SourceReader {
    File(std::fs::File),
    Bytes(io::Cursor<Vec<u8>>),
}

impl Source {
    /// A source over bytes already in memory (an embedded file, a test's).
    pub fn from_bytes(bytes: Vec<u8>) -> Self {
        let bytes = without_bom(bytes);
        Self {
            len: bytes.len() as u64,
            read: 0,
            limit: u64::MAX,
            reader: SourceReader::Bytes(io::Cursor::new(bytes)),
        }
    }

    /// The size the source had when it was opened, a byte-order mark left out: what a reader
    /// expects to read, for its progress.
    pub fn len(&self) -> u64 {
        self.len
    }

    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Everything the source holds, for the inputs read whole (scenes, MTL files, images).
    pub fn read_all(mut self) -> Result<Vec<u8>, ReadError> {
        // The size is a hint taken at opening; the limit is what is read at most.
        let mut bytes = Vec::with_capacity(self.len.min(self.limit) as usize);
        self.read_to_end(&mut bytes).map_err(|e| {
            // The limit a growing file ran into comes back as itself, not as an I/O error.
            let too_large = match e.get_ref().and_then(|inner| inner.downcast_ref()) {
                Some(&ReadError::TooLarge { size, limit }) => {
                    Some(ReadError::TooLarge { size, limit })
                }
                _ => None,
            };
            too_large.unwrap_or_else(|| io_error(e))
        })?;
        Ok(bytes)
    }
}

impl Read for Source {
    fn read(&mut self, buf: &mut [u8]) -> io::Result<usize> {
        let n = match &mut self.reader {
            SourceReader::File(file) => file.read(buf)?,
            SourceReader::Bytes(bytes) => bytes.read(buf)?,
        };
        self.read += n as u64;
        // A file that grows while it is read stops at the limit too.
        if self.read > self.limit {
            return Err(io::Error::other(ReadError::TooLarge {
                size: self.read,
                limit: self.limit,
            }));
        }
        Ok(n)
    }
}

/// Opens a regular file of at most `kind`'s size, or an embedded one, to be read as a stream.
pub fn open(path: &Path, kind: FileKind) -> Result<Source, ReadError> {
    if is_builtin(path) {
        return read_builtin(path).map(Source::from_bytes);
    }
    let (mut file, mut len) = open_regular_file(path, kind.max_bytes())?;
    let mut head = [0; BOM.len()];
    let has_bom = file.read_exact(&mut head).is_ok() && head == *BOM;
    if has_bom {
        // The size was taken before the read: a file that grew in between (an editor saving in
        // place), or one the kernel sizes as 0 (/proc), can hold a mark its size leaves no room for.
        len = len.saturating_sub(BOM.len() as u64);
    } else {
        file.seek(io::SeekFrom::Start(0)).map_err(io_error)?;
    }
    Ok(Source {
        reader: SourceReader::File(file),
        len,
        read: 0,
        limit: kind.max_bytes(),
    })
}

/// The bytes of a regular file of at most `kind`'s size, or an embedded one, a leading UTF-8
/// byte-order mark left out.
pub fn read_bytes(path: &Path, kind: FileKind) -> Result<Vec<u8>, ReadError> {
    open(path, kind)?.read_all()
}

/// `bytes` without a leading UTF-8 byte-order mark.
fn without_bom(mut bytes: Vec<u8>) -> Vec<u8> {
    if bytes.starts_with(BOM) {
        bytes.drain(..BOM.len());
    }
    bytes
}

const BOM: &[u8] = b"\xEF\xBB\xBF";

fn read_builtin(path: &Path) -> Result<Vec<u8>, ReadError> {
    let normalized = normalize(path);
    let inner = normalized
        .strip_prefix(BUILTIN_ROOT)
        .expect("is_builtin checked the prefix");
    EMBEDDED
        .iter()
        .find(|(name, _)| Path::new(name) == inner)
        .map(|(_, bytes)| bytes.to_vec())
        .ok_or(ReadError::NotFound)
}

/// A regular file of at most `limit` bytes, opened, and its size.
fn open_regular_file(path: &Path, limit: u64) -> Result<(std::fs::File, u64), ReadError> {
    if path.as_os_str().is_empty() {
        return Err(ReadError::EmptyPath);
    }
    // Checked before opening: opening a FIFO for reading waits for a writer.
    let metadata = std::fs::metadata(path).map_err(io_error)?;
    check_regular(&metadata)?;
    let file = std::fs::File::open(path).map_err(io_error)?;
    // Checked again on what was opened, in case the path changed in between.
    let metadata = file.metadata().map_err(io_error)?;
    check_regular(&metadata)?;
    if metadata.len() > limit {
        return Err(ReadError::TooLarge {
            size: metadata.len(),
            limit,
        });
    }
    Ok((file, metadata.len()))
}

fn check_regular(metadata: &std::fs::Metadata) -> Result<(), ReadError> {
    let file_type = metadata.file_type();
    if file_type.is_file() {
        return Ok(());
    }
    Err(ReadError::NotRegular(if file_type.is_dir() {
        "a folder"
    } else {
        special_file_kind(&file_type)
    }))
}

#[cfg(unix)]
fn special_file_kind(file_type: &std::fs::FileType) -> &'static str {
    use std::os::unix::fs::FileTypeExt;
    if file_type.is_fifo() {
        "a named pipe (FIFO)"
    } else if file_type.is_char_device() || file_type.is_block_device() {
        "a device"
    } else if file_type.is_socket() {
        "a socket"
    } else {
        "a special file"
    }
}

#[cfg(not(unix))]
fn special_file_kind(_: &std::fs::FileType) -> &'static str {
    "a special file"
}

fn io_error(error: io::Error) -> ReadError {
    match error.kind() {
        io::ErrorKind::NotFound => ReadError::NotFound,
        _ => ReadError::Io(error),
    }
}

/// Text that is not UTF-8, with where the first bad byte sits.
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
#[error("the text is not UTF-8: byte {byte} of line {line} cannot be read")]
pub struct NotUtf8 {
    /// 1-based.
    pub line: usize,
    /// 1-based, counted in bytes from the start of the line.
    pub byte: usize,
}

/// `bytes` as text, or where the first byte that is not UTF-8 sits.
pub fn utf8(bytes: &[u8]) -> Result<&str, NotUtf8> {
    std::str::from_utf8(bytes).map_err(|e| {
        let before = &bytes[..e.valid_up_to()];
        let line_start = before
            .iter()
            .rposition(|&b| b == b'\n')
            .map_or(0, |i| i + 1);
        NotUtf8 {
            line: before.iter().filter(|&&b| b == b'\n').count() + 1,
            byte: e.valid_up_to() - line_start + 1,
        }
    })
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
        let bytes = read_bytes(&obj, FileKind::Obj).unwrap();
        assert!(utf8(&bytes).unwrap().contains("g shortBox"));
        assert!(matches!(
            read_bytes(Path::new("<builtin>/nothing.obj"), FileKind::Obj),
            Err(ReadError::NotFound)
        ));
    }

    #[test]
    fn embedded_files_match_the_repository() {
        for (name, bytes) in EMBEDDED {
            let on_disk = std::fs::read(Path::new(env!("CARGO_MANIFEST_DIR")).join(name)).unwrap();
            assert_eq!(&on_disk, bytes, "{name}");
        }
    }

    #[test]
    fn a_file_that_grows_past_its_limit_while_read_whole_is_too_large() {
        // Opened at 4 bytes, it holds 10 by the time it is read.
        let grown = Source {
            reader: SourceReader::Bytes(io::Cursor::new(b"0123456789".to_vec())),
            len: 4,
            read: 0,
            limit: 4,
        };
        let error = grown.read_all().unwrap_err();
        assert!(
            matches!(error, ReadError::TooLarge { size: 10, limit: 4 }),
            "{error:?}"
        );
    }

    #[test]
    fn only_regular_files_are_read() {
        let folder = std::env::temp_dir();
        let error = read_bytes(&folder, FileKind::Scene).unwrap_err();
        assert_eq!(error.to_string(), "a folder, not a regular file");
        #[cfg(unix)]
        {
            let error = read_bytes(Path::new("/dev/zero"), FileKind::Obj).unwrap_err();
            assert_eq!(error.to_string(), "a device, not a regular file");
        }
        let error = read_bytes(Path::new(""), FileKind::Obj).unwrap_err();
        assert_eq!(error.to_string(), "the path is empty");
    }

    #[test]
    fn a_byte_order_mark_is_left_out_and_bad_bytes_are_placed() {
        let dir = std::env::temp_dir().join(format!("phong-source-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("bom.ron");
        std::fs::write(&path, b"\xEF\xBB\xBF(a)").unwrap();
        assert_eq!(read_bytes(&path, FileKind::Scene).unwrap(), b"(a)");
        let streamed = |path: &Path| {
            let mut source = open(path, FileKind::Scene).unwrap();
            let mut bytes = Vec::new();
            source.read_to_end(&mut bytes).unwrap();
            (source.len(), bytes)
        };
        assert_eq!(streamed(&path), (3, b"(a)".to_vec()));
        std::fs::write(&path, b"\xEF\xBB").unwrap();
        assert_eq!(
            streamed(&path),
            (2, b"\xEF\xBB".to_vec()),
            "too short for a mark"
        );
        std::fs::remove_dir_all(&dir).unwrap();
        assert_eq!(utf8(b"ok\nab\xE9c\n"), Err(NotUtf8 { line: 2, byte: 3 }));
    }

    #[test]
    fn sizes_read_as_people_write_them() {
        assert_eq!(Size(512).to_string(), "512 bytes");
        assert_eq!(Size(16 << 20).to_string(), "16.0 MiB");
        assert_eq!(Size(3 << 30).to_string(), "3.0 GiB");
    }
}

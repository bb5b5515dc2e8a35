//! Where rendered images go: the output path (one file, a `{frame}` pattern, or an animated
//! GIF), the image format its extension names, checked before anything is drawn, writes that
//! leave the whole file or nothing, and which frames a sequence draws at what scene time
//! ([`Frames`]).
//!
//! Every file being written is known until it is in place, so that a process told to stop can
//! remove what it left unfinished ([`remove_unfinished`]).
//!
//! Knows images and paths only; what is drawn is the caller's business.

use std::cell::RefCell;
use std::ffi::{OsStr, OsString};
use std::fmt;
use std::fs::File;
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};
use std::rc::Rc;
use std::str::FromStr;
use std::sync::{Mutex, MutexGuard, PoisonError};

use image::codecs::gif::{GifEncoder, Repeat};
use image::{Delay, Frame, ImageFormat, RgbaImage};
use tempfile::TempPath;

mod frames;
pub use frames::Frames;

/// The frames of a sequence: `A..B` (B not included), `A..=B`, or `N` for `0..N`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FrameRange {
    pub first: u32,
    /// One past the last frame.
    pub end: u32,
}

impl FrameRange {
    pub fn frames(&self) -> std::ops::Range<u32> {
        self.first..self.end
    }
}

impl FromStr for FrameRange {
    type Err = String;

    fn from_str(text: &str) -> Result<Self, String> {
        let number = |s: &str| {
            s.trim()
                .parse::<u32>()
                .map_err(|_| format!("{s:?} is not a frame number (0, 1, 2, ...)"))
        };
        let (first, end) = if let Some((a, b)) = text.split_once("..=") {
            let last = number(b)?;
            (
                number(a)?,
                last.checked_add(1).ok_or("the last frame is too large")?,
            )
        } else if let Some((a, b)) = text.split_once("..") {
            (number(a)?, number(b)?)
        } else {
            (0, number(text)?)
        };
        if end <= first {
            return Err(format!(
                "{text:?} holds no frames: write A..B (B not included), A..=B, or a count"
            ));
        }
        Ok(Self { first, end })
    }
}

/// A length of time as the command line writes it: `4s`, `4`, `0.5s` or `500ms`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Seconds(pub f64);

impl FromStr for Seconds {
    type Err = String;

    fn from_str(text: &str) -> Result<Self, String> {
        let (number, scale) = if let Some(ms) = text.strip_suffix("ms") {
            (ms, 1e-3)
        } else {
            (text.strip_suffix('s').unwrap_or(text), 1.0)
        };
        let seconds = number
            .trim()
            .parse::<f64>()
            .ok()
            .map(|n| n * scale)
            .filter(|s| s.is_finite() && *s > 0.0)
            .ok_or_else(|| format!("{text:?} is not a time above 0: write 4s, 0.5s or 500ms"))?;
        Ok(Self(seconds))
    }
}

/// The still-image formats phong writes, by extension.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StillFormat {
    Png,
    Jpeg,
}

impl StillFormat {
    /// The format `path`'s extension names.
    pub fn of(path: &Path) -> Result<Self, String> {
        match ImageFormat::from_path(path) {
            Ok(ImageFormat::Png) => Ok(Self::Png),
            Ok(ImageFormat::Jpeg) => Ok(Self::Jpeg),
            _ => Err(format!(
                "cannot write {}: a still image is a .png or a .jpg (or .jpeg)",
                path.display()
            )),
        }
    }
}

/// Where a render of `scene` goes when `-o` names nothing: in the current folder, the scene's
/// own name (every byte of it) and `.png`; `_{frame:04}.png` for a sequence, `_turntable.gif`
/// for a turntable.
pub fn default_path(scene: &Path, sequence: bool, turntable: bool) -> PathBuf {
    let mut name = scene.file_stem().unwrap_or_default().to_os_string();
    name.push(match (sequence, turntable) {
        (false, _) => ".png",
        (true, false) => "_{frame:04}.png",
        (true, true) => "_turntable.gif",
    });
    PathBuf::from(name)
}

/// What `-o` names.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Output {
    /// Image files: one, or one per frame.
    Images { names: Names, format: StillFormat },
    /// One looping animated GIF, of one frame or many.
    Gif { path: PathBuf },
}

/// The file names of image files.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Names {
    One(PathBuf),
    /// One per frame, made from a pattern holding `{frame}` or `{frame:0N}`.
    Numbered(FramePattern),
}

impl Names {
    pub fn path(&self, frame: u32) -> PathBuf {
        match self {
            Self::One(path) => path.clone(),
            Self::Numbered(pattern) => pattern.path(frame),
        }
    }
}

impl Output {
    /// Reads `-o`: whether a sequence is being made decides what may be named. Everything wrong
    /// with it is found here, before a frame is drawn or a file touched.
    pub fn parse(path: &Path, sequence: bool) -> Result<Self, String> {
        if path.is_dir() {
            return Err(format!(
                "cannot write {}: it is a folder; name a file in it, such as {}",
                path.display(),
                path.join("out.png").display()
            ));
        }
        let format = match ImageFormat::from_path(path) {
            Ok(ImageFormat::Gif) => None,
            _ => Some(StillFormat::of(path).map_err(|_| {
                format!(
                    "cannot write {}: phong writes .png, .jpg (or .jpeg) and .gif",
                    path.display()
                )
            })?),
        };
        // Other braces are a name's own: `renders{v2}/a.png` is a plain path.
        let has_pattern = FramePattern::holds_mark(path.as_os_str().as_encoded_bytes());
        let names = match (format, sequence, has_pattern) {
            (None, _, true) => {
                return Err(format!(
                    "{}: a GIF holds every frame in one file, so it takes no {{frame}} pattern",
                    path.display()
                ));
            }
            (None, _, false) => {
                return Ok(Self::Gif {
                    path: path.to_path_buf(),
                });
            }
            (Some(_), true, true) => Names::Numbered(FramePattern::parse(path.as_os_str())?),
            (Some(_), true, false) => {
                return Err(format!(
                    "{}: a sequence needs {{frame}} in the file name (frame_{{frame:04}}.png), or a .gif",
                    path.display()
                ));
            }
            (Some(_), false, true) => {
                return Err(format!(
                    "{}: {{frame}} names the frames of a sequence; give --frames A..B",
                    path.display()
                ));
            }
            (Some(_), false, false) => Names::One(path.to_path_buf()),
        };
        Ok(Self::Images {
            names,
            format: format.expect("a still format"),
        })
    }
}

/// Where drawn frames go, opened before the first is drawn: image files written one by one,
/// or a GIF that grows by a frame each time.
pub enum FrameSink {
    Images {
        names: Names,
        format: StillFormat,
        /// The first and the last file written, and how many.
        written: Option<(PathBuf, PathBuf, u64)>,
    },
    Gif {
        writer: GifWriter,
        frames: u64,
        fps: f64,
    },
}

impl FrameSink {
    /// `fps` is the GIF's playback rate.
    pub fn open(output: Output, fps: f64) -> Result<Self, String> {
        Ok(match output {
            Output::Images { names, format } => Self::Images {
                names,
                format,
                written: None,
            },
            Output::Gif { path } => Self::Gif {
                writer: GifWriter::create(&path, fps)?,
                frames: 0,
                fps,
            },
        })
    }

    /// The file frame `frame` goes to.
    pub fn destination(&self, frame: u32) -> PathBuf {
        match self {
            Self::Images { names, .. } => names.path(frame),
            Self::Gif { writer, .. } => writer.path.clone(),
        }
    }

    pub fn add(&mut self, frame: u32, image: RgbaImage) -> Result<(), String> {
        match self {
            Self::Images {
                names,
                format,
                written,
            } => {
                let path = names.path(frame);
                write_still(&image, &path, *format)?;
                *written = Some(match written.take() {
                    None => (path.clone(), path, 1),
                    Some((first, _, count)) => (first, path, count + 1),
                });
            }
            Self::Gif { writer, frames, .. } => {
                writer.add(image)?;
                *frames += 1;
            }
        }
        Ok(())
    }

    /// Completes the output; what was written, in words.
    pub fn finish(self) -> Result<String, String> {
        match self {
            Self::Images { written, .. } => Ok(match written {
                None => "nothing".to_string(),
                Some((only, _, 1)) => only.display().to_string(),
                Some((first, last, count)) => {
                    format!("{count} frames, {} to {}", first.display(), last.display())
                }
            }),
            Self::Gif {
                writer,
                frames,
                fps,
            } => {
                let path = writer.path.clone();
                let plays_at = writer.playback_fps();
                writer.finish()?;
                if frames == 1 {
                    // A still: it has no rate to play at.
                    return Ok(format!("{}: 1 frame", path.display()));
                }
                let rate = if (plays_at - fps).abs() <= fps * 0.005 {
                    format!("{fps} fps")
                } else {
                    format!(
                        "{plays_at:.3} fps (GIF delays are whole hundredths of a second, 2 or more; {fps} fps cannot be kept)"
                    )
                };
                Ok(format!("{}: {frames} frames at {rate}", path.display()))
            }
        }
    }
}

/// A file name with one `{frame}` or `{frame:0N}` in it (F3D's convention). The name around
/// it is kept byte for byte, whatever the file system allows in it.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct FramePattern {
    before: OsString,
    /// The digits frame numbers are padded to with zeros: 0 pads nothing.
    width: usize,
    after: OsString,
}

impl FramePattern {
    /// What starts the frame number in a name.
    const MARK: &[u8] = b"{frame";

    fn holds_mark(name: &[u8]) -> bool {
        name.windows(Self::MARK.len()).any(|w| w == Self::MARK)
    }

    pub fn parse(name: &OsStr) -> Result<Self, String> {
        let bad = || {
            format!(
                "{}: write the frame number as {{frame}} or {{frame:04}}, once",
                Path::new(name).display()
            )
        };
        let bytes = name.as_encoded_bytes();
        let open = bytes
            .windows(Self::MARK.len())
            .position(|w| w == Self::MARK)
            .ok_or_else(bad)?;
        let close = open
            + bytes[open..]
                .iter()
                .position(|&b| b == b'}')
                .ok_or_else(bad)?;
        let width = match &bytes[open + 1..close] {
            b"frame" => 0,
            spec => std::str::from_utf8(spec)
                .ok()
                .and_then(|spec| spec.strip_prefix("frame:0"))
                .and_then(|digits| digits.parse::<usize>().ok())
                .filter(|w| *w <= 10)
                .ok_or_else(bad)?,
        };
        let after = &bytes[close + 1..];
        if Self::holds_mark(after) {
            return Err(bad());
        }
        // SAFETY: both pieces come from `as_encoded_bytes` of one OsStr, split just before the
        // ASCII `{` and just after the ASCII `}`, which the standard library allows.
        let piece = |bytes: &[u8]| unsafe { OsStr::from_encoded_bytes_unchecked(bytes) }.to_owned();
        Ok(Self {
            before: piece(&bytes[..open]),
            width,
            after: piece(after),
        })
    }

    pub fn path(&self, frame: u32) -> PathBuf {
        let mut name = self.before.clone();
        name.push(format!("{frame:0width$}", width = self.width));
        name.push(&self.after);
        PathBuf::from(name)
    }
}

/// Writes `image` to `path` as a whole or not at all: into a temporary file beside it, renamed
/// into place once complete, so a failure leaves no partial or empty file.
pub fn write_still(image: &RgbaImage, path: &Path, format: StillFormat) -> Result<(), String> {
    let (file, temporary) = temporary_beside(path)?;
    let mut writer = BufWriter::new(file);
    let written = match format {
        StillFormat::Png => image.write_to(&mut writer, ImageFormat::Png),
        // JPEG has no alpha channel.
        StillFormat::Jpeg => image::DynamicImage::ImageRgba8(image.clone())
            .to_rgb8()
            .write_to(&mut writer, ImageFormat::Jpeg),
    };
    written.map_err(|e| cannot_write(path, e))?;
    writer.flush().map_err(|e| cannot_write(path, e))?;
    temporary.put_in_place()
}

/// Writes `bytes` to `path` as a whole or not at all, as [`write_still`] does.
pub fn write_file(path: &Path, bytes: &[u8]) -> Result<(), String> {
    let (mut file, temporary) = temporary_beside(path)?;
    file.write_all(bytes)
        .and_then(|()| file.flush())
        .map_err(|e| cannot_write(path, e))?;
    temporary.put_in_place()
}

/// A looping animated GIF, written frame by frame into a temporary file and moved into place by
/// [`GifWriter::finish`]; dropped unfinished, it leaves nothing.
pub struct GifWriter {
    encoder: GifEncoder<KeepsErrors>,
    first_error: Rc<RefCell<Option<io::Error>>>,
    temporary: Unfinished,
    path: PathBuf,
    centiseconds: u16,
}

impl GifWriter {
    /// The palette quantiser's speed, 1 (best, slowest) to 30: 10 is image's own suggestion.
    const QUANTISER_SPEED: i32 = 10;

    pub fn create(path: &Path, fps: f64) -> Result<Self, String> {
        let (file, temporary) = temporary_beside(path)?;
        let first_error = Rc::default();
        let writer = KeepsErrors {
            inner: BufWriter::new(file),
            first_error: Rc::clone(&first_error),
        };
        let mut encoder = GifEncoder::new_with_speed(writer, Self::QUANTISER_SPEED);
        encoder
            .set_repeat(Repeat::Infinite)
            .map_err(|e| cannot_write(path, e))?;
        Ok(Self {
            encoder,
            first_error,
            temporary,
            path: path.to_path_buf(),
            centiseconds: Self::centiseconds(fps),
        })
    }

    /// A GIF's frame delay is whole hundredths of a second, and browsers slow anything under 2
    /// to 10: the nearest delay of 2 or more.
    fn centiseconds(fps: f64) -> u16 {
        (100.0 / fps).round().clamp(2.0, f64::from(u16::MAX)) as u16
    }

    /// The rate the GIF plays at, which its whole-hundredth delays allow.
    pub fn playback_fps(&self) -> f64 {
        100.0 / f64::from(self.centiseconds)
    }

    pub fn add(&mut self, image: RgbaImage) -> Result<(), String> {
        self.encoder
            .encode_frame(Frame::from_parts(
                image,
                0,
                0,
                Delay::from_numer_denom_ms(u32::from(self.centiseconds) * 10, 1),
            ))
            .map_err(|e| cannot_write(&self.path, e))
    }

    pub fn finish(self) -> Result<(), String> {
        // The encoder writes the GIF's trailer when dropped, and the writer flushes when
        // dropped; their errors are kept, since drop cannot return them.
        drop(self.encoder);
        if let Some(error) = self.first_error.take() {
            return Err(cannot_write(&self.path, error));
        }
        self.temporary.put_in_place()
    }
}

/// A writer that keeps its first error, for writers that are finished by dropping them.
struct KeepsErrors {
    inner: BufWriter<File>,
    first_error: Rc<RefCell<Option<io::Error>>>,
}

impl KeepsErrors {
    fn keep<T>(&self, result: io::Result<T>) -> io::Result<T> {
        if let Err(e) = &result {
            self.first_error
                .borrow_mut()
                .get_or_insert_with(|| io::Error::new(e.kind(), e.to_string()));
        }
        result
    }
}

impl Write for KeepsErrors {
    fn write(&mut self, bytes: &[u8]) -> io::Result<usize> {
        let result = self.inner.write(bytes);
        self.keep(result)
    }

    fn flush(&mut self) -> io::Result<()> {
        let result = self.inner.flush();
        self.keep(result)
    }
}

impl Drop for KeepsErrors {
    fn drop(&mut self) {
        let _ = self.flush();
    }
}

/// A file being written: a temporary file beside its destination, removed when dropped
/// unfinished, and listed in [`UNFINISHED`] until then.
struct Unfinished {
    temporary: Option<TempPath>,
    listed: PathBuf,
    destination: PathBuf,
}

/// Every [`Unfinished`] file of the process: its temporary path and its destination.
static UNFINISHED: Mutex<Vec<(PathBuf, PathBuf)>> = Mutex::new(Vec::new());

fn unfinished() -> MutexGuard<'static, Vec<(PathBuf, PathBuf)>> {
    // A list of paths is whole whatever panicked while holding it.
    UNFINISHED.lock().unwrap_or_else(PoisonError::into_inner)
}

impl Unfinished {
    fn put_in_place(mut self) -> Result<(), String> {
        let temporary = self.temporary.take().expect("put in place once");
        temporary
            .persist(&self.destination)
            .map_err(|e| cannot_write(&self.destination, e.error))
    }
}

impl Drop for Unfinished {
    fn drop(&mut self) {
        // Removed (when unfinished) before it leaves the list, so that a signal between the
        // two finds nothing left behind.
        drop(self.temporary.take());
        unfinished().retain(|(listed, _)| *listed != self.listed);
    }
}

/// Removes every file this process was writing and had not finished, and keeps any other from
/// being started: for a process about to exit on a signal, which runs no destructors. Returns
/// the destinations left unwritten.
pub fn remove_unfinished() -> Vec<PathBuf> {
    let list = unfinished();
    let destinations = list
        .iter()
        .filter(|(temporary, _)| std::fs::remove_file(temporary).is_ok())
        .map(|(_, destination)| destination.clone())
        .collect();
    // Held until the process ends: a writer that starts a file now waits for that.
    std::mem::forget(list);
    destinations
}

/// A temporary file in the destination's folder (made if missing), so the final rename never
/// crosses file systems.
fn temporary_beside(path: &Path) -> Result<(File, Unfinished), String> {
    let folder = match path.parent() {
        Some(parent) if !parent.as_os_str().is_empty() => parent,
        _ => Path::new("."),
    };
    std::fs::create_dir_all(folder)
        .map_err(|e| format!("cannot create folder {}: {e}", folder.display()))?;
    let mut builder = tempfile::Builder::new();
    builder.prefix(".phong-");
    // A temporary file is private (0600) by default; the image it becomes should be as any
    // new file is, the umask deciding.
    #[cfg(unix)]
    builder.permissions(std::os::unix::fs::PermissionsExt::from_mode(0o666));
    // Made and listed under the lock, so no file is made unseen by `remove_unfinished`.
    let mut list = unfinished();
    let (file, temporary) = builder
        .tempfile_in(folder)
        .map_err(|e| format!("cannot write into {}: {e}", folder.display()))?
        .into_parts();
    list.push((temporary.to_path_buf(), path.to_path_buf()));
    Ok((
        file,
        Unfinished {
            listed: temporary.to_path_buf(),
            temporary: Some(temporary),
            destination: path.to_path_buf(),
        },
    ))
}

fn cannot_write(path: &Path, error: impl fmt::Display) -> String {
    format!("cannot write {}: {error}", path.display())
}

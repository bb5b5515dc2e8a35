//! The window's title: the scene, then what the viewer is doing (the load under way, the latest
//! problem, frame time, camera mode, playback, the aids shown), made safe for the window system
//! and kept short. How the title reads and when it is set again live here; `app` gathers what
//! goes into it.

use std::time::{Duration, Instant};

use winit::window::Window;

use super::{SHORT_CONTROLS, SHORT_FLY_CONTROLS};
use crate::assets::ProgressReport;
use crate::core::camera::CameraMode;
use crate::core::terminal;
use crate::ecs::components::ViewAids;

/// How often a title that counts time (loading, frame time) is set again.
pub(super) const TITLE_REFRESH: Duration = Duration::from_millis(250);

/// The first load under way: for how long, and how far it has got.
#[derive(Clone, Debug, Default, PartialEq)]
pub(super) struct Loading {
    pub took: Duration,
    pub progress: Option<ProgressReport>,
}

/// What the window title tells: the scene, then what the viewer is doing.
#[derive(Clone, Debug, PartialEq)]
pub(super) struct Title {
    pub scene: String,
    /// The frame shown was drawn this many times smaller, the camera moving.
    pub preview: Option<u32>,
    /// The grid and edges shown.
    pub aids: ViewAids,
    /// The user turned the headlight off (L).
    pub headlight_off: bool,
    /// How far the first load has got, while it runs.
    pub loading: Option<Loading>,
    /// None until a scene has given the viewer a camera.
    pub camera: Option<CameraMode>,
    pub paused: bool,
    pub speed: f64,
    pub error: Option<String>,
    /// Shown when the user asked for it (T).
    pub frame_time: Option<Duration>,
    pub help: bool,
}

impl Title {
    fn text(&self) -> String {
        let mut parts = vec![format!("phong — {}", self.scene)];
        if let Some(loading) = &self.loading {
            let what = loading.progress.as_ref().map_or(String::new(), |p| {
                let name = p.file.file_name().unwrap_or_default().to_string_lossy();
                format!(" {name} {:.0} %", p.share * 100.0)
            });
            parts.push(format!(
                "loading{what}… {:.1} s",
                loading.took.as_secs_f64()
            ));
        }
        if let Some(error) = &self.error {
            parts.push(error.clone());
        }
        if let Some(frame) = self.frame_time {
            let ms = frame.as_secs_f64() * 1e3;
            parts.push(format!("{ms:.1} ms ({:.0} fps)", 1e3 / ms.max(1e-3)));
        }
        if let Some(mode) = self.camera {
            parts.push(match mode {
                CameraMode::Orbit => "orbit".to_string(),
                CameraMode::Fly => "fly".to_string(),
            });
        }
        if self.paused {
            parts.push("paused".to_string());
        }
        if let Some(divisor) = self.preview {
            parts.push(format!("moving: 1/{divisor} resolution"));
        }
        for (shown, what) in [
            (self.aids.grid, "grid"),
            (self.aids.edges, "edges"),
            (self.headlight_off, "headlight off"),
        ] {
            if shown {
                parts.push(what.to_string());
            }
        }
        if self.speed != 1.0 {
            parts.push(format!("time ×{}", self.speed));
        }
        parts.push(if self.help {
            match self.camera {
                Some(CameraMode::Fly) => SHORT_FLY_CONTROLS.to_string(),
                _ => SHORT_CONTROLS.to_string(),
            }
        } else {
            "H help".to_string()
        });
        parts.join(" — ")
    }

    /// Whether anything other than the counting times changed: worth a new title at once.
    fn differs_beyond_timing(&self, other: &Title) -> bool {
        let still = |t: &Title| Title {
            loading: t.loading.as_ref().map(|_| Loading::default()),
            frame_time: t.frame_time.map(|_| Duration::ZERO),
            ..t.clone()
        };
        still(self) != still(other)
    }
}

/// The title the window shows, and when it was set.
#[derive(Default)]
pub(super) struct ShownTitle(Option<(Title, Instant)>);

impl ShownTitle {
    /// Sets `title` on `window`: at once when anything but the counting times changed, the
    /// counting times at most every [`TITLE_REFRESH`].
    pub fn show(&mut self, window: &Window, title: Title) {
        let now = Instant::now();
        let due = match &self.0 {
            None => true,
            Some((shown, at)) => {
                shown.differs_beyond_timing(&title)
                    || (*shown != title && now.duration_since(*at) >= TITLE_REFRESH)
            }
        };
        if due {
            window.set_title(&window_title(&title.text()));
            self.0 = Some((title, now));
        }
    }
}

/// The longest title the viewer sets: window managers cut longer ones anyway.
const MAX_TITLE_CHARS: usize = 200;

/// `text` as a window title: control characters (winit refuses a NUL, and a message quoting a
/// broken file may hold any byte) made [`visible`](terminal::visible) as on a terminal, and the
/// length kept within [`MAX_TITLE_CHARS`].
fn window_title(text: &str) -> String {
    let text = terminal::visible(text);
    let mut title: String = text.chars().take(MAX_TITLE_CHARS).collect();
    if text.chars().count() > MAX_TITLE_CHARS {
        title.pop();
        title.push('…');
    }
    title
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn titles_hold_no_control_characters_and_stay_short() {
        assert_eq!(window_title("a\0b\nc\u{1b}"), "a\\u{0}b\\nc\\e");
        let long = "x".repeat(500);
        let title = window_title(&long);
        assert_eq!(title.chars().count(), MAX_TITLE_CHARS);
        assert!(title.ends_with('…'));
        assert_eq!(window_title("phong — scene.ron"), "phong — scene.ron");
    }
}

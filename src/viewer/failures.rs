//! Frames that could not reach the window: counted in a row, each tried again after a pause
//! so a window that cannot present does not spin, and given up on after too many. Only the
//! count and its verdict live here; what the viewer says about them is `app`'s.

use std::time::{Duration, Instant};

/// How many frames in a row may fail to reach the window before the viewer gives up: with
/// [`RETRY_AFTER`] between them, some seconds of a window that cannot show anything.
const MAX_FAILED_FRAMES: u32 = 100;

/// How long a frame that could not be shown waits before it is tried again, so a window that
/// cannot present does not spin.
const RETRY_AFTER: Duration = Duration::from_millis(30);

/// Frames in a row that could not be shown, and why the last one could not.
#[derive(Debug, Default)]
pub(super) struct PresentFailures {
    pub in_a_row: u32,
    pub why: Option<String>,
    /// When the next try is due.
    pub retry_at: Option<Instant>,
}

impl PresentFailures {
    /// Counts a frame that could not be shown; `Err` with the reason once there have been
    /// [`MAX_FAILED_FRAMES`] in a row.
    pub fn failed(&mut self, why: String, now: Instant) -> Result<(), String> {
        self.in_a_row += 1;
        self.retry_at = Some(now + RETRY_AFTER);
        let given_up = self.in_a_row >= MAX_FAILED_FRAMES;
        self.why = Some(why);
        if given_up {
            let why = self.why.as_deref().unwrap_or_default();
            return Err(format!(
                "the window could not show {MAX_FAILED_FRAMES} frames in a row: {why}"
            ));
        }
        Ok(())
    }

    pub fn presented(&mut self) {
        *self = Self::default();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_window_that_cannot_show_frames_is_given_up_after_a_bounded_number_in_a_row() {
        let mut failures = PresentFailures::default();
        let now = Instant::now();
        for _ in 1..MAX_FAILED_FRAMES {
            failures.failed("timed out".into(), now).unwrap();
        }
        assert_eq!(failures.retry_at, Some(now + RETRY_AFTER), "not at once");
        // One shown frame starts the count again.
        failures.presented();
        assert_eq!(failures.in_a_row, 0);
        assert!(failures.why.is_none());
        for _ in 1..MAX_FAILED_FRAMES {
            failures.failed("lost".into(), now).unwrap();
        }
        let given_up = failures.failed("lost".into(), now).unwrap_err();
        assert_eq!(
            given_up,
            format!("the window could not show {MAX_FAILED_FRAMES} frames in a row: lost")
        );
    }
}

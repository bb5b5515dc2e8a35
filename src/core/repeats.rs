//! A message that keeps coming is said once, then counted: what the viewer and the device's
//! error handler print when something fails every frame (a surface that cannot present would
//! otherwise print the same lines sixty times a second).

use std::collections::HashMap;
use std::time::{Duration, Instant};

/// How often a repeating message's count is printed, at most.
pub const REPORT_EVERY: Duration = Duration::from_secs(1);

/// Distinct messages remembered; past it the oldest counts are forgotten (a message that quotes
/// a changing number is a new message each time, and must not grow the map without end).
const REMEMBERED: usize = 256;

/// Turns a stream of messages into the lines worth printing: each message the first time it
/// comes, then `… (repeated N times)` at most once per [`REPORT_EVERY`] while it keeps coming.
#[derive(Debug, Default)]
pub struct RepeatFilter {
    seen: HashMap<String, Repeats>,
}

#[derive(Debug)]
struct Repeats {
    /// Arrivals since the message or its count was last printed.
    unreported: u64,
    reported_at: Instant,
}

impl RepeatFilter {
    /// The line to print for `message` arriving at `now`, if any.
    pub fn admit(&mut self, message: &str, now: Instant) -> Option<String> {
        if let Some(repeats) = self.seen.get_mut(message) {
            repeats.unreported += 1;
            if now.duration_since(repeats.reported_at) < REPORT_EVERY {
                return None;
            }
            let line = repeated(message, repeats.unreported);
            repeats.unreported = 0;
            repeats.reported_at = now;
            return Some(line);
        }
        if self.seen.len() >= REMEMBERED {
            let oldest = self
                .seen
                .iter()
                .min_by_key(|(_, r)| r.reported_at)
                .map(|(m, _)| m.clone());
            self.seen.remove(&oldest.expect("the map is full"));
        }
        self.seen.insert(
            message.to_string(),
            Repeats {
                unreported: 0,
                reported_at: now,
            },
        );
        Some(message.to_string())
    }

    /// The counts not printed yet, as lines, and forgets them: for the end of a run, so the
    /// last second's repeats are not lost.
    pub fn flush(&mut self) -> Vec<String> {
        let mut lines: Vec<(Instant, String)> = self
            .seen
            .drain()
            .filter(|(_, r)| r.unreported > 0)
            .map(|(message, r)| (r.reported_at, repeated(&message, r.unreported)))
            .collect();
        lines.sort();
        lines.into_iter().map(|(_, line)| line).collect()
    }
}

fn repeated(message: &str, times: u64) -> String {
    let plural = if times == 1 { "" } else { "s" };
    format!("{message} (repeated {times} time{plural})")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_message_is_said_once_then_counted_at_most_once_a_second() {
        let mut filter = RepeatFilter::default();
        let start = Instant::now();
        let at = |ms: u64| start + Duration::from_millis(ms);
        assert_eq!(filter.admit("lost", at(0)).as_deref(), Some("lost"));
        // 60 frames a second for a second: nothing more until the second is up.
        for frame in 1..60 {
            assert_eq!(filter.admit("lost", at(frame * 16)), None);
        }
        assert_eq!(
            filter.admit("lost", at(1000)).as_deref(),
            Some("lost (repeated 60 times)")
        );
        // Another message is its own.
        assert_eq!(filter.admit("other", at(1001)).as_deref(), Some("other"));
        assert_eq!(filter.admit("lost", at(1500)), None);
        assert_eq!(filter.admit("lost", at(1600)), None);
        assert_eq!(filter.flush(), ["lost (repeated 2 times)"]);
        assert!(filter.flush().is_empty());
        // Forgotten after a flush: said again in full.
        assert_eq!(filter.admit("lost", at(1700)).as_deref(), Some("lost"));
    }

    #[test]
    fn messages_that_never_repeat_do_not_grow_it_without_end() {
        let mut filter = RepeatFilter::default();
        let now = Instant::now();
        for i in 0..10 * REMEMBERED {
            assert!(filter.admit(&format!("frame {i} failed"), now).is_some());
        }
        assert!(filter.seen.len() <= REMEMBERED);
    }
}

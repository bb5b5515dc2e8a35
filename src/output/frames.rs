//! Which frames a sequence draws and the scene time each shows: frame k of `--frames` at
//! k / fps, or one seamless loop of the turntable.
//!
//! Numbers only; what a frame shows and where it is written are the caller's.

use super::FrameRange;

/// The frames `render` draws, each with its number and the scene time it shows.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Frames {
    Still(f64),
    /// Frame k shows k / fps: exactly what `--time k/fps` shows.
    AtRate {
        range: FrameRange,
        fps: f64,
    },
    /// One seamless loop of `frames` frames: frame k shows k · period / frames, so the step from
    /// the last back to the first is a step like any other.
    Loop {
        frames: u32,
        period: f64,
    },
}

impl Frames {
    /// One loop of `period` seconds at about `fps` frames a second.
    pub fn turntable_loop(period: f64, fps: f64) -> Result<Self, String> {
        let frames = (period * fps).round().max(1.0);
        if frames > f64::from(u32::MAX) {
            return Err(format!(
                "--turntable {period}s at {fps} fps is more than {} frames",
                u32::MAX
            ));
        }
        Ok(Self::Loop {
            frames: frames as u32,
            period,
        })
    }

    pub fn count(&self) -> u64 {
        match self {
            Self::Still(_) => 1,
            Self::AtRate { range, .. } => u64::from(range.end - range.first),
            Self::Loop { frames, .. } => u64::from(*frames),
        }
    }

    /// Frame numbers with their scene times, made as they are drawn.
    pub fn times(&self) -> Box<dyn Iterator<Item = (u32, f64)> + '_> {
        match *self {
            Self::Still(time) => Box::new(std::iter::once((0, time))),
            Self::AtRate { range, fps } => {
                Box::new(range.frames().map(move |k| (k, f64::from(k) / fps)))
            }
            Self::Loop { frames, period } => {
                Box::new((0..frames).map(move |k| (k, f64::from(k) * period / f64::from(frames))))
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_loop_ends_one_step_before_it_starts_again() {
        let frames = Frames::turntable_loop(4.0, 30.0).unwrap();
        let times: Vec<(u32, f64)> = frames.times().collect();
        assert_eq!(frames.count(), 120);
        assert_eq!(times.len(), 120);
        assert_eq!(times[0], (0, 0.0));
        let step = 4.0 / 120.0;
        assert!(
            (times[119].1 + step - 4.0).abs() < 1e-12,
            "{:?}",
            times[119]
        );
    }

    #[test]
    fn frames_at_a_rate_show_k_over_fps() {
        let frames = Frames::AtRate {
            range: FrameRange { first: 3, end: 6 },
            fps: 24.0,
        };
        let times: Vec<(u32, f64)> = frames.times().collect();
        assert_eq!(times, [(3, 3.0 / 24.0), (4, 4.0 / 24.0), (5, 5.0 / 24.0)]);
    }

    #[test]
    fn a_loop_of_more_frames_than_a_u32_counts_is_refused() {
        assert!(Frames::turntable_loop(1e9, 1e3).is_err());
        assert_eq!(Frames::turntable_loop(0.001, 30.0).unwrap().count(), 1);
    }
}

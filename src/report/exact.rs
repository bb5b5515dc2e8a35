//! Closed forms worked in integers, as truths the engine's floating-point path is measured
//! against: they share none of its arithmetic.

/// The fraction of a cycle of `period` seconds that `seconds` whole seconds leave over, with no
/// rounding before the last division: a period is mantissa · 2^exponent, so the remainder of
/// seconds by it can be taken in integers.
pub fn cycle_fraction(seconds: u64, period: f64) -> f64 {
    let (mantissa, exponent) = mantissa_and_exponent(period);
    if exponent >= 0 {
        let period = u128::from(mantissa) << exponent;
        (u128::from(seconds) % period) as f64 / period as f64
    } else {
        let scaled = u128::from(seconds) << -exponent;
        (scaled % u128::from(mantissa)) as f64 / mantissa as f64
    }
}

/// `period` = mantissa · 2^exponent, for a positive, finite, normal `period` small enough that
/// seconds · 2^-exponent fits in 128 bits (any period above 2^-60 s).
fn mantissa_and_exponent(period: f64) -> (u64, i32) {
    let bits = period.to_bits();
    let exponent = ((bits >> 52) & 0x7ff) as i32 - 1075;
    let mantissa = (bits & ((1 << 52) - 1)) | (1 << 52);
    (mantissa, exponent)
}

/// The angle of a cycle after `seconds`, in radians in [0, 2π).
pub fn cycle_angle(seconds: u64, period: f64) -> f64 {
    std::f64::consts::TAU * cycle_fraction(seconds, period)
}

/// The angle of the rotation taking `exact` to `shown`. atan2 keeps it accurate near 0 (glam's
/// `angle_between` uses an approximate acos, off by about 1e-4 there) and independent of how far
/// the f32 quaternion is from unit length.
pub fn angle_between(shown: glam::Quat, exact: glam::DQuat) -> f64 {
    let difference = exact.conjugate() * shown.as_dquat();
    2.0 * difference.xyz().length().atan2(difference.w.abs())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fractions_match_hand_worked_ones() {
        assert_eq!(cycle_fraction(10, 4.0), 0.5);
        assert_eq!(cycle_fraction(7, 0.5), 0.0);
        // 1e9 s of a 0.75 s cycle: 1e9 = 1333333333 · 0.75 + 0.25.
        assert_eq!(cycle_fraction(1_000_000_000, 0.75), 0.25 / 0.75);
        // 0.7 is no binary fraction: the remainder is of the f64 nearest 0.7, worked exactly
        // (Python: `float((Fraction(10**9) % Fraction(0.7)) / Fraction(0.7))`). Dividing first,
        // as `(1e9 / 0.7).fract()` does, is off by 1.1e-7 of a cycle.
        assert_eq!(cycle_fraction(1_000_000_000, 0.7), 0.5714286620590224);
    }
}

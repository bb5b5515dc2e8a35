//! Closed forms worked in integers, as truths the engine's floating-point path is measured
//! against: they share none of its arithmetic.

/// The fraction of a cycle of `period` seconds that `nanos` nanoseconds leave over, with no
/// rounding before the last division: a period is mantissa · 2^exponent, so the remainder of
/// nanos · 2^-exponent by mantissa · 10^9 can be taken in integers. `None` for periods whose
/// exponents would overflow 128 bits (below about 2^-60 s or above 2^40 s).
pub fn cycle_fraction_of_nanos(nanos: u128, period: f64) -> Option<f64> {
    let (mantissa, exponent) = mantissa_and_exponent(period)?;
    let per_second = u128::from(mantissa) * 1_000_000_000;
    let (numerator, denominator) = if exponent >= 0 {
        (nanos, per_second.checked_shl(exponent as u32)?)
    } else {
        let scaled = nanos.checked_shl(exponent.unsigned_abs())?;
        (scaled.checked_shr(exponent.unsigned_abs())? == nanos).then_some(())?;
        (scaled, per_second)
    };
    Some((numerator % denominator) as f64 / denominator as f64)
}

/// Like [`cycle_fraction_of_nanos`], for whole seconds.
pub fn cycle_fraction(seconds: u64, period: f64) -> f64 {
    cycle_fraction_of_nanos(u128::from(seconds) * 1_000_000_000, period)
        .expect("a period the report uses")
}

/// `value` = mantissa · 2^exponent with the mantissa odd, for a positive, finite `value`.
fn mantissa_and_exponent(value: f64) -> Option<(u64, i32)> {
    if !(value.is_finite() && value > 0.0) {
        return None;
    }
    let bits = value.to_bits();
    let biased = ((bits >> 52) & 0x7ff) as i32;
    let fraction = bits & ((1 << 52) - 1);
    let (mut mantissa, mut exponent) = if biased == 0 {
        (fraction, -1074)
    } else {
        (fraction | (1 << 52), biased - 1075)
    };
    let zeros = mantissa.trailing_zeros();
    mantissa >>= zeros;
    exponent += zeros as i32;
    Some((mantissa, exponent))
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
        assert!((cycle_fraction(1_000_000_000, 0.75) - 0.25 / 0.75).abs() < 1e-15);
        // 0.7 is no binary fraction: the remainder is of the f64 nearest 0.7, worked exactly
        // (Python: `float((Fraction(10**9) % Fraction(0.7)) / Fraction(0.7))`). Dividing first,
        // as `(1e9 / 0.7).fract()` does, is off by 1.1e-7 of a cycle.
        // The last division rounds its two integers to f64 first: within two steps of f64.
        let close = |a: f64, b: f64| (a - b).abs() <= 2.0 * f64::EPSILON;
        assert!(close(
            cycle_fraction(1_000_000_000, 0.7),
            0.5714286620590224
        ));
        // A year, 7 ms and 321 ns of a 3.1 s cycle (Python, as above, with Fraction(n, 10**9)).
        let nanos = 31_536_000_007_000_321;
        let fraction = cycle_fraction_of_nanos(nanos, 3.1).unwrap();
        assert!(close(fraction, 0.22806461938595635), "{fraction}");
        assert_eq!(cycle_fraction_of_nanos(nanos, 0.0), None);
    }
}

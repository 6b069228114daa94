//! Angle units and wrapping.

use std::f64::consts::{PI, TAU};

/// Degrees to radians.
#[inline]
pub fn deg(degrees: f64) -> f64 {
    degrees.to_radians()
}

/// Radians to degrees, with `-0` printed as `0`.
#[inline]
pub fn rad_to_deg(radians: f64) -> f64 {
    let d = radians.to_degrees();
    if d == 0.0 { 0.0 } else { d }
}

/// The angle equal to `a` modulo 2π in `[-π, π)`.
///
/// Angles within a few turns (all the kinematics produces) take one or two subtractions;
/// larger ones fall back to a division. Non-finite input is returned as it is.
#[inline]
pub fn wrap_to_pi(a: f64) -> f64 {
    if (-PI..PI).contains(&a) {
        return a;
    }
    if !a.is_finite() {
        return a;
    }
    let mut w = if a.abs() < 4.0 * TAU {
        a
    } else {
        a - TAU * (a / TAU).round()
    };
    while w >= PI {
        w -= TAU;
    }
    while w < -PI {
        w += TAU;
    }
    w
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wraps_into_half_open_interval() {
        assert!((wrap_to_pi(3.0 * PI) - -PI).abs() < 1e-12);
        assert!((wrap_to_pi(-PI) - -PI).abs() < 1e-12);
        assert!((wrap_to_pi(0.5 + 4.0 * TAU) - 0.5).abs() < 1e-12);
        assert!((wrap_to_pi(-0.5 - 2.0 * TAU) - -0.5).abs() < 1e-12);
    }

    #[test]
    fn wraps_far_angles_and_passes_non_finite_through() {
        let far = 1e6 + 0.25;
        let expected = (far + PI).rem_euclid(TAU) - PI;
        assert!((wrap_to_pi(far) - expected).abs() < 1e-9);
        assert!(wrap_to_pi(f64::NAN).is_nan());
        assert!((wrap_to_pi(PI) - -PI).abs() < 1e-15);
    }

    #[test]
    fn negative_zero_prints_as_zero() {
        assert!(rad_to_deg(-0.0).is_sign_positive());
        assert!((rad_to_deg(PI) - 180.0).abs() < 1e-12);
    }
}

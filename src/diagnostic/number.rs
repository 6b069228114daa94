//! Numbers as messages print them.

/// A number with at most 3 decimals, no trailing zeros; very large or small magnitudes in
/// exponent form with at most 4 significant digits (`1e300`, `4e10`, `1.235e-5`).
pub fn short(v: f64) -> String {
    if !v.is_finite() {
        return v.to_string();
    }
    if v != 0.0 && !(1e-3..1e9).contains(&v.abs()) {
        let text = format!("{v:.3e}");
        let (mantissa, exponent) = text.split_once('e').unwrap_or((&text, "0"));
        let mantissa = mantissa.trim_end_matches('0').trim_end_matches('.');
        return format!("{mantissa}e{exponent}");
    }
    let text = format!("{v:.3}");
    let text = text.trim_end_matches('0').trim_end_matches('.');
    if text == "-0" {
        "0".to_string()
    } else {
        text.to_string()
    }
}

#[cfg(test)]
mod tests {
    use super::short;

    #[test]
    fn numbers_are_short_at_every_magnitude() {
        assert_eq!(short(0.0), "0");
        assert_eq!(short(-0.0001), "-1e-4");
        assert_eq!(short(1.5), "1.5");
        assert_eq!(short(2.0 / 3.0), "0.667");
        assert_eq!(short(1e300), "1e300");
        // A duration a planner works out: not 17 digits of it.
        assert_eq!(short(4.000_000_000_003_998_6e10), "4e10");
        assert_eq!(short(1.234_567_89e-5), "1.235e-5");
        assert_eq!(short(-8.64e10), "-8.64e10");
        assert_eq!(short(f64::INFINITY), "inf");
    }
}

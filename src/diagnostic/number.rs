//! Numbers as messages print them.

/// A number with at most 3 decimals, no trailing zeros; very large or small magnitudes in
/// exponent form (`1e300`).
pub fn short(v: f64) -> String {
    if v != 0.0 && !(1e-3..1e9).contains(&v.abs()) {
        return format!("{v:e}");
    }
    let text = format!("{v:.3}");
    let text = text.trim_end_matches('0').trim_end_matches('.');
    if text == "-0" {
        "0".to_string()
    } else {
        text.to_string()
    }
}

//! The one numeric search of the planner: the smallest factor for which something fits (a
//! run's time scale, the stretch an `in D` needs), by growing or shrinking a bracket and then
//! bisecting it.

/// The smallest positive factor for which `fits` holds, searching up from 1 and down, or
/// `None` if even a million does not fit.
pub(super) fn smallest(fits: impl Fn(f64) -> bool) -> Option<f64> {
    let (mut low, mut high);
    if fits(1.0) {
        high = 1.0;
        low = 0.7;
        while fits(low) {
            high = low;
            low *= 0.7;
            if low < 1e-6 {
                return Some(high);
            }
        }
    } else {
        low = 1.0;
        high = 1.5;
        while !fits(high) {
            low = high;
            high *= 1.5;
            if high > 1e6 {
                return None;
            }
        }
    }
    for _ in 0..40 {
        let mid = 0.5 * (low + high);
        if fits(mid) {
            high = mid;
        } else {
            low = mid;
        }
    }
    Some(high)
}

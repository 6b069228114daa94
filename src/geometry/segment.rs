//! The distance between two line segments: what two capsules' clearance reduces to.

use nalgebra::Vector3;

/// The smallest distance between the segments `p1 q1` and `p2 q2`, mm.
///
/// Closed form (Ericson, *Real-Time Collision Detection*, 5.1.9): the closest parameters of
/// the two infinite lines, clamped to the segments in the right order. Degenerate segments
/// (points) are handled.
pub fn segment_distance(
    p1: &Vector3<f64>,
    q1: &Vector3<f64>,
    p2: &Vector3<f64>,
    q2: &Vector3<f64>,
) -> f64 {
    const EPS: f64 = 1e-12;
    let d1 = q1 - p1;
    let d2 = q2 - p2;
    let r = p1 - p2;
    let a = d1.norm_squared();
    let e = d2.norm_squared();
    let f = d2.dot(&r);
    let (s, t) = if a <= EPS && e <= EPS {
        (0.0, 0.0)
    } else if a <= EPS {
        (0.0, (f / e).clamp(0.0, 1.0))
    } else {
        let c = d1.dot(&r);
        if e <= EPS {
            ((-c / a).clamp(0.0, 1.0), 0.0)
        } else {
            let b = d1.dot(&d2);
            let denom = a * e - b * b;
            let mut s = if denom > EPS * a * e {
                ((b * f - c * e) / denom).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let mut t = (b * s + f) / e;
            if t < 0.0 {
                t = 0.0;
                s = (-c / a).clamp(0.0, 1.0);
            } else if t > 1.0 {
                t = 1.0;
                s = ((b - c) / a).clamp(0.0, 1.0);
            }
            (s, t)
        }
    };
    ((p1 + d1 * s) - (p2 + d2 * t)).norm()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The distance by dense search over both parameters, then refined.
    fn brute(p1: &Vector3<f64>, q1: &Vector3<f64>, p2: &Vector3<f64>, q2: &Vector3<f64>) -> f64 {
        let at = |s: f64, t: f64| ((p1 + (q1 - p1) * s) - (p2 + (q2 - p2) * t)).norm();
        let n = 400;
        let mut best = f64::INFINITY;
        for i in 0..=n {
            for j in 0..=n {
                best = best.min(at(f64::from(i) / f64::from(n), f64::from(j) / f64::from(n)));
            }
        }
        best
    }

    #[test]
    fn matches_a_dense_search_on_awkward_cases() {
        let v = Vector3::new;
        let cases = [
            // Crossing in projection, 5 apart in z.
            (
                v(-1.0, 0.0, 0.0),
                v(1.0, 0.0, 0.0),
                v(0.0, -1.0, 5.0),
                v(0.0, 1.0, 5.0),
            ),
            // Parallel, overlapping.
            (
                v(0.0, 0.0, 0.0),
                v(10.0, 0.0, 0.0),
                v(3.0, 2.0, 0.0),
                v(20.0, 2.0, 0.0),
            ),
            // Parallel, end to end.
            (
                v(0.0, 0.0, 0.0),
                v(1.0, 0.0, 0.0),
                v(3.0, 0.0, 0.0),
                v(5.0, 0.0, 0.0),
            ),
            // Skew, closest at an end of one.
            (
                v(0.0, 0.0, 0.0),
                v(1.0, 1.0, 0.0),
                v(4.0, -2.0, 1.0),
                v(4.0, 3.0, 2.0),
            ),
            // A point and a segment.
            (
                v(1.0, 1.0, 1.0),
                v(1.0, 1.0, 1.0),
                v(0.0, 0.0, 0.0),
                v(2.0, 0.0, 0.0),
            ),
            // Two points.
            (
                v(1.0, 2.0, 3.0),
                v(1.0, 2.0, 3.0),
                v(4.0, 6.0, 3.0),
                v(4.0, 6.0, 3.0),
            ),
            // Touching.
            (
                v(0.0, 0.0, 0.0),
                v(2.0, 2.0, 2.0),
                v(1.0, 1.0, 1.0),
                v(5.0, -3.0, 0.0),
            ),
        ];
        for (p1, q1, p2, q2) in cases {
            let exact = segment_distance(&p1, &q1, &p2, &q2);
            let dense = brute(&p1, &q1, &p2, &q2);
            // The search only ever overestimates; by at most the grid's spacing.
            assert!(exact <= dense + 1e-9, "{exact} > {dense}");
            assert!(dense - exact < 0.02, "{exact} vs {dense}");
            assert!((segment_distance(&p2, &q2, &p1, &q1) - exact).abs() < 1e-9);
        }
        let d = segment_distance(
            &v(-1.0, 0.0, 0.0),
            &v(1.0, 0.0, 0.0),
            &v(0.0, -1.0, 5.0),
            &v(0.0, 1.0, 5.0),
        );
        assert!((d - 5.0).abs() < 1e-12);
        let d = segment_distance(
            &v(0.0, 0.0, 0.0),
            &v(1.0, 0.0, 0.0),
            &v(3.0, 0.0, 0.0),
            &v(5.0, 0.0, 0.0),
        );
        assert!((d - 2.0).abs() < 1e-12);
    }
}

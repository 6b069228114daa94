//! A joint-space spline through knots, continuous in position, velocity and acceleration.
//!
//! Knot velocities and accelerations come from the C2 cubic spline with the given end
//! velocities (a tridiagonal solve per joint); each piece is then the quintic that meets
//! position, velocity and acceleration at both its knots. Interior pieces are exactly the cubic
//! spline's; the first and last also meet the end accelerations (0 from rest, or what a line
//! needs when the spline flies into it), which a cubic cannot.
//!
//! The planner no longer times runs with it (runs of joint moves are fly pieces, `fly/`, with
//! `in D` too); it remains a [`super::trajectory::Motion`] a segment can hold, which a unit
//! test of the dense check builds by hand. [`Boundary`] and [`JointState`], here since the
//! spline was the first joint motion, are used everywhere.

use crate::robot::{DOF, Joints};

/// Velocity and acceleration at one end of a spline.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Boundary {
    /// Joint velocities, rad/s.
    pub velocity: Joints,
    /// Joint accelerations, rad/s^2.
    pub acceleration: Joints,
}

impl Boundary {
    /// At rest.
    pub fn rest() -> Boundary {
        Boundary {
            velocity: Joints::zeros(),
            acceleration: Joints::zeros(),
        }
    }
}

/// Joint state and its derivatives at one time.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointState {
    /// Position, rad.
    pub q: Joints,
    /// Velocity, rad/s.
    pub qd: Joints,
    /// Acceleration, rad/s^2.
    pub qdd: Joints,
    /// Jerk, rad/s^3.
    pub qddd: Joints,
}

/// One quintic piece: `q(t) = sum c[k] (t - start)^k` per joint.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Piece {
    start: f64,
    duration: f64,
    coefficients: [[f64; 6]; DOF],
}

/// A timed spline.
#[derive(Clone, Debug, PartialEq)]
pub struct Spline {
    pieces: Vec<Piece>,
    end: JointState,
}

impl Spline {
    /// The spline through `points` (at least two) with `durations[k]` between point `k` and
    /// `k + 1` (positive), starting and ending as the boundaries say.
    pub fn through(
        points: &[Joints],
        durations: &[f64],
        start: &Boundary,
        end: &Boundary,
    ) -> Spline {
        let n = durations.len().min(points.len().saturating_sub(1));
        let velocities = knot_velocities(points, durations, start, end);
        let mut accelerations = vec![Joints::zeros(); n + 1];
        accelerations[0] = start.acceleration;
        accelerations[n] = end.acceleration;
        for k in 1..n {
            // The cubic piece's acceleration at its left end.
            let h = durations[k];
            accelerations[k] = (points[k + 1] - points[k]) * (6.0 / (h * h))
                - (velocities[k] * 4.0 + velocities[k + 1] * 2.0) / h;
        }
        let mut pieces = Vec::with_capacity(n);
        let mut t = 0.0;
        for k in 0..n {
            let h = durations[k];
            let mut coefficients = [[0.0; 6]; DOF];
            for (i, c) in coefficients.iter_mut().enumerate() {
                *c = quintic(
                    (points[k][i], velocities[k][i], accelerations[k][i]),
                    (
                        points[k + 1][i],
                        velocities[k + 1][i],
                        accelerations[k + 1][i],
                    ),
                    h,
                );
            }
            pieces.push(Piece {
                start: t,
                duration: h,
                coefficients,
            });
            t += h;
        }
        Spline {
            pieces,
            end: JointState {
                q: points[n],
                qd: end.velocity,
                qdd: end.acceleration,
                qddd: Joints::zeros(),
            },
        }
    }

    /// Total duration, s.
    pub fn duration(&self) -> f64 {
        self.pieces.last().map_or(0.0, |p| p.start + p.duration)
    }

    /// The times of the knots after the first (where each point is passed).
    pub fn knot_times(&self) -> impl Iterator<Item = f64> + '_ {
        self.pieces.iter().map(|p| p.start + p.duration)
    }

    /// State at time `t` (clamped to the spline).
    pub fn sample(&self, t: f64) -> JointState {
        let index = self.pieces.partition_point(|p| p.start + p.duration <= t);
        let Some(piece) = self.pieces.get(index) else {
            return self.end;
        };
        let tau = (t - piece.start).clamp(0.0, piece.duration);
        let mut out = JointState {
            q: Joints::zeros(),
            qd: Joints::zeros(),
            qdd: Joints::zeros(),
            qddd: Joints::zeros(),
        };
        for (i, c) in piece.coefficients.iter().enumerate() {
            out.q[i] =
                c[0] + tau * (c[1] + tau * (c[2] + tau * (c[3] + tau * (c[4] + tau * c[5]))));
            out.qd[i] = c[1]
                + tau * (2.0 * c[2] + tau * (3.0 * c[3] + tau * (4.0 * c[4] + tau * 5.0 * c[5])));
            out.qdd[i] = 2.0 * c[2] + tau * (6.0 * c[3] + tau * (12.0 * c[4] + tau * 20.0 * c[5]));
            out.qddd[i] = 6.0 * c[3] + tau * (24.0 * c[4] + tau * 60.0 * c[5]);
        }
        out
    }
}

/// Knot velocities of the C2 cubic spline with clamped end velocities (Thomas algorithm, per
/// joint): `V[k-1]/h[k-1] + 2 V[k] (1/h[k-1] + 1/h[k]) + V[k+1]/h[k] =
/// 3 (D[k-1]/h[k-1]^2 + D[k]/h[k]^2)`.
fn knot_velocities(points: &[Joints], h: &[f64], start: &Boundary, end: &Boundary) -> Vec<Joints> {
    let n = h.len();
    let mut v = vec![Joints::zeros(); n + 1];
    v[0] = start.velocity;
    v[n] = end.velocity;
    if n < 2 {
        return v;
    }
    for i in 0..DOF {
        let m = n - 1; // unknowns V[1..n-1]
        let mut diag = vec![0.0; m];
        let mut upper = vec![0.0; m];
        let mut lower = vec![0.0; m];
        let mut rhs = vec![0.0; m];
        for k in 1..n {
            let (ha, hb) = (h[k - 1], h[k]);
            let da = points[k][i] - points[k - 1][i];
            let db = points[k + 1][i] - points[k][i];
            let r = k - 1;
            lower[r] = 1.0 / ha;
            diag[r] = 2.0 * (1.0 / ha + 1.0 / hb);
            upper[r] = 1.0 / hb;
            rhs[r] = 3.0 * (da / (ha * ha) + db / (hb * hb));
        }
        rhs[0] -= lower[0] * v[0][i];
        rhs[m - 1] -= upper[m - 1] * v[n][i];
        // Forward elimination; the system is strictly diagonally dominant, so no pivoting.
        for r in 1..m {
            let w = lower[r] / diag[r - 1];
            diag[r] -= w * upper[r - 1];
            rhs[r] -= w * rhs[r - 1];
        }
        let mut x = vec![0.0; m];
        x[m - 1] = rhs[m - 1] / diag[m - 1];
        for r in (0..m - 1).rev() {
            x[r] = (rhs[r] - upper[r] * x[r + 1]) / diag[r];
        }
        for k in 1..n {
            v[k][i] = x[k - 1];
        }
    }
    v
}

/// Coefficients of the quintic on `[0, h]` meeting `(p, v, a)` at both ends.
fn quintic((p0, v0, a0): (f64, f64, f64), (p1, v1, a1): (f64, f64, f64), h: f64) -> [f64; 6] {
    let d = p1 - p0;
    let (h2, h3) = (h * h, h * h * h);
    [
        p0,
        v0,
        0.5 * a0,
        (20.0 * d - (8.0 * v1 + 12.0 * v0) * h - (3.0 * a0 - a1) * h2) / (2.0 * h3),
        (-30.0 * d + (14.0 * v1 + 16.0 * v0) * h + (3.0 * a0 - 2.0 * a1) * h2) / (2.0 * h3 * h),
        (12.0 * d - 6.0 * (v1 + v0) * h + (a1 - a0) * h2) / (2.0 * h3 * h2),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    fn j(v: [f64; 6]) -> Joints {
        Joints::from(v)
    }

    #[test]
    fn passes_every_point_with_continuous_velocity_and_acceleration() {
        let points = [
            j([0.0, 0.0, 0.0, 0.0, 0.0, 0.0]),
            j([0.5, -0.2, 0.3, 0.0, 0.1, 0.0]),
            j([0.9, 0.1, 0.6, -0.4, 0.2, 0.3]),
            j([1.2, 0.3, 0.2, -0.1, 0.0, 0.5]),
        ];
        let start = Boundary {
            velocity: j([0.1, 0.0, 0.0, 0.0, 0.0, -0.2]),
            acceleration: Joints::zeros(),
        };
        let spline = Spline::through(&points, &[0.8, 1.1, 0.6], &start, &Boundary::rest());
        let times: Vec<f64> = std::iter::once(0.0).chain(spline.knot_times()).collect();
        for (t, p) in times.iter().zip(&points) {
            assert!((spline.sample(*t).q - p).amax() < 1e-12);
        }
        for &t in &times[1..times.len() - 1] {
            let (a, b) = (spline.sample(t - 1e-9), spline.sample(t + 1e-9));
            assert!((a.q - b.q).amax() < 1e-8);
            assert!((a.qd - b.qd).amax() < 1e-6);
            assert!((a.qdd - b.qdd).amax() < 1e-5);
        }
        assert!((spline.sample(0.0).qd - start.velocity).amax() < 1e-12);
        assert!(spline.sample(0.0).qdd.amax() < 1e-12);
        let end = spline.sample(spline.duration());
        assert!(end.qd.amax() < 1e-12 && end.qdd.amax() < 1e-12);
    }
}

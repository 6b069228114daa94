//! Differential kinematics: the geometric Jacobian, a singularity measure, and joint velocities
//! from a Cartesian twist, damped near singularities.

use nalgebra::{Matrix6, SVD, Vector3, Vector6};

use super::fk::LinkFrames;
use super::model::{DOF, Joints, Robot};

/// A Cartesian velocity of the tool point in the base frame: `[vx, vy, vz]` in mm/s, then
/// `[wx, wy, wz]` in rad/s.
pub type Twist = Vector6<f64>;

/// Below this smallest singular value of the scaled Jacobian, [`Robot::joint_velocities`] damps.
pub const DAMPING_THRESHOLD: f64 = 0.04;
/// The damping factor reached exactly on a singularity.
pub const MAX_DAMPING: f64 = 0.04;

/// Joint velocities for a twist, and how near a singularity they were computed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DampedVelocities {
    /// Joint velocities, rad/s.
    pub qd: Joints,
    /// Smallest singular value of the scaled Jacobian at the state.
    pub sigma_min: f64,
    /// The damping factor used (0 away from singularities, where the result is exact).
    pub damping: f64,
}

impl Robot {
    /// The geometric Jacobian at the tool point, base frame: column `i` maps joint `i`'s
    /// velocity (rad/s) to the tool's linear velocity (mm/s, rows 0-2) and angular velocity
    /// (rad/s, rows 3-5).
    pub fn jacobian(&self, q: &Joints) -> Matrix6<f64> {
        self.link_frames(q).jacobian()
    }

    /// The time derivative of the Jacobian at `q` moving with joint velocities `qd`:
    /// `d/dt J(q(t))`. With it, a path `q(s)` whose tool twist per unit `s` is constant
    /// (`J q' = T`) has `q'' = -J^-1 J-dot(q, q') q'`, which is how lines get their joint
    /// accelerations without finite differences.
    pub fn jacobian_derivative(&self, q: &Joints, qd: &Joints) -> Matrix6<f64> {
        self.link_frames(q).jacobian_derivative(qd)
    }

    /// The characteristic length (mm) that makes the Jacobian dimensionless: the two long links,
    /// `a2 + a3`. Linear rows are divided by it before singular values are compared.
    pub fn characteristic_length(&self) -> f64 {
        self.dh()[1].a + self.dh()[2].a
    }

    /// How far `q` is from a singularity: the smallest singular value of the Jacobian with its
    /// linear rows divided by [`Robot::characteristic_length`]. 0 on a singularity; about 0.1
    /// to 1 in the open workspace.
    pub fn singularity_measure(&self, q: &Joints) -> f64 {
        self.scaled_jacobian(q).singular_values().min()
    }

    /// The joint velocities that produce `twist` at `q`. Away from singularities this is the
    /// exact inverse; where the smallest scaled singular value `s` is below
    /// [`DAMPING_THRESHOLD`] it is damped least squares with
    /// `lambda^2 = (1 - (s / threshold)^2) * MAX_DAMPING^2`, so the velocities stay bounded
    /// through a singularity.
    pub fn joint_velocities(&self, q: &Joints, twist: &Twist) -> DampedVelocities {
        let scale = self.characteristic_length();
        let js = self.scaled_jacobian(q);
        let mut scaled_twist = *twist;
        for k in 0..3 {
            scaled_twist[k] /= scale;
        }
        let svd = SVD::new(js, true, true);
        let sigma_min = svd.singular_values.min();
        let lambda_sq = if sigma_min < DAMPING_THRESHOLD {
            (1.0 - (sigma_min / DAMPING_THRESHOLD).powi(2)) * MAX_DAMPING * MAX_DAMPING
        } else {
            0.0
        };
        let mut qd = Joints::zeros();
        if let (Some(u), Some(v_t)) = (svd.u, svd.v_t) {
            for k in 0..DOF {
                let s = svd.singular_values[k];
                let gain = if lambda_sq == 0.0 {
                    if s > 0.0 { 1.0 / s } else { 0.0 }
                } else {
                    s / (s * s + lambda_sq)
                };
                let along = u.column(k).dot(&scaled_twist) * gain;
                qd += v_t.row(k).transpose() * along;
            }
        }
        DampedVelocities {
            qd,
            sigma_min,
            damping: lambda_sq.sqrt(),
        }
    }

    fn scaled_jacobian(&self, q: &Joints) -> Matrix6<f64> {
        let mut j = self.jacobian(q);
        let scale = self.characteristic_length();
        for k in 0..3 {
            j.row_mut(k).unscale_mut(scale);
        }
        j
    }
}

impl LinkFrames {
    /// The geometric Jacobian of these frames (see [`Robot::jacobian`]), for callers that
    /// already have them.
    pub fn jacobian(&self) -> Matrix6<f64> {
        let (axes, origins) = self.axes();
        jacobian_of(&axes, &origins, &self.tool.translation.vector)
    }

    /// Each joint's axis (unit, base frame) and a point on it (the origin of the frame it is
    /// the z axis of).
    fn axes(&self) -> ([Vector3<f64>; DOF], [Vector3<f64>; DOF]) {
        (
            std::array::from_fn(|i| self.frames[i].rotation * Vector3::z()),
            std::array::from_fn(|i| self.frames[i].translation.vector),
        )
    }

    /// The joint rates along a path whose tool twist per unit of its parameter is the constant
    /// `twist`: `q' = J^-1 T` and `q'' = -J^-1 (J-dot(q, q') q')` (see
    /// [`Robot::jacobian_derivative`]), from one factorization of the Jacobian. `None` where
    /// the Jacobian is singular.
    pub fn path_rates(&self, twist: &Twist) -> Option<(Joints, Joints)> {
        let (axes, origins) = self.axes();
        let tip = self.tool.translation.vector;
        let lu = Lu6::new(&jacobian_of(&axes, &origins, &tip))?;
        let dq = lu.solve(twist);
        let ddq = lu.solve(&-derivative_times(&axes, &origins, &tip, &dq));
        Some((dq, ddq))
    }

    /// `J-dot(q, qd) qd`, the tool's acceleration (linear rows, then angular) when the joints
    /// move at `qd` without accelerating: [`LinkFrames::jacobian_derivative`] times `qd`,
    /// without forming the matrix.
    pub fn jacobian_derivative_times(&self, qd: &Joints) -> Twist {
        let (axes, origins) = self.axes();
        derivative_times(&axes, &origins, &self.tool.translation.vector, qd)
    }

    /// The Jacobian's time derivative moving with `qd` (see [`Robot::jacobian_derivative`]).
    pub fn jacobian_derivative(&self, qd: &Joints) -> Matrix6<f64> {
        let tip = self.tool.translation.vector;
        let axes: [Vector3<f64>; DOF] =
            std::array::from_fn(|i| self.frames[i].rotation * Vector3::z());
        let origins: [Vector3<f64>; DOF] =
            std::array::from_fn(|i| self.frames[i].translation.vector);
        let tip_velocity = (0..DOF).fold(Vector3::zeros(), |v, i| {
            v + axes[i].cross(&(tip - origins[i])) * qd[i]
        });
        let mut jd = Matrix6::zeros();
        for j in 0..DOF {
            // Angular velocity of the frame carrying axis j, and the velocity of its origin.
            let (omega, origin_velocity) =
                (0..j).fold((Vector3::zeros(), Vector3::zeros()), |(w, v), i| {
                    (
                        w + axes[i] * qd[i],
                        v + axes[i].cross(&(origins[j] - origins[i])) * qd[i],
                    )
                });
            let axis_rate = omega.cross(&axes[j]);
            let linear = axis_rate.cross(&(tip - origins[j]))
                + axes[j].cross(&(tip_velocity - origin_velocity));
            jd.fixed_view_mut::<3, 1>(0, j).copy_from(&linear);
            jd.fixed_view_mut::<3, 1>(3, j).copy_from(&axis_rate);
        }
        jd
    }
}

/// The geometric Jacobian at `tip` of joints with these axes through these points.
fn jacobian_of(
    axes: &[Vector3<f64>; DOF],
    origins: &[Vector3<f64>; DOF],
    tip: &Vector3<f64>,
) -> Matrix6<f64> {
    let mut j = Matrix6::zeros();
    for i in 0..DOF {
        let lever = tip - origins[i];
        j.fixed_view_mut::<3, 1>(0, i)
            .copy_from(&axes[i].cross(&lever));
        j.fixed_view_mut::<3, 1>(3, i).copy_from(&axes[i]);
    }
    j
}

/// `J-dot(q, qd) qd` at `tip` in one pass over the joints. Column `j` of `J-dot` is
/// `[w_j x z_j x (p - o_j) + z_j x (v_p - v_j); w_j x z_j]`, with `w_j` the angular velocity of
/// the frame carrying axis `j` (`sum over i < j of qd_i z_i`), `v_j` the velocity of its origin
/// (`sum over i < j of qd_i z_i x (o_j - o_i)`, that is `w_j x o_j - s_j` with
/// `s_j = sum over i < j of qd_i z_i x o_i`) and `v_p` the tip's velocity: both sums run along.
fn derivative_times(
    axes: &[Vector3<f64>; DOF],
    origins: &[Vector3<f64>; DOF],
    tip: &Vector3<f64>,
    qd: &Joints,
) -> Twist {
    let tip_velocity = (0..DOF).fold(Vector3::zeros(), |v, i| {
        v + axes[i].cross(&(tip - origins[i])) * qd[i]
    });
    let (mut omega, mut moment) = (Vector3::zeros(), Vector3::zeros());
    let (mut linear, mut angular) = (Vector3::zeros(), Vector3::zeros());
    for j in 0..DOF {
        let origin_velocity = omega.cross(&origins[j]) - moment;
        let axis_rate = omega.cross(&axes[j]);
        linear += (axis_rate.cross(&(tip - origins[j]))
            + axes[j].cross(&(tip_velocity - origin_velocity)))
            * qd[j];
        angular += axis_rate * qd[j];
        omega += axes[j] * qd[j];
        moment += axes[j].cross(&origins[j]) * qd[j];
    }
    let mut out = Twist::zeros();
    out.fixed_rows_mut::<3>(0).copy_from(&linear);
    out.fixed_rows_mut::<3>(3).copy_from(&angular);
    out
}

/// A 6x6 matrix factored as `P A = L U` (partial pivoting), for solving several right-hand
/// sides with one factorization: the Jacobian's two solves per line sample.
struct Lu6 {
    /// `L` below the diagonal (its unit diagonal implied), `U` on and above it; row-major.
    lu: [[f64; DOF]; DOF],
    /// Row `i` of `P A` is row `perm[i]` of `A`.
    perm: [usize; DOF],
    /// `1 / U[i][i]`.
    inverse: [f64; DOF],
}

impl Lu6 {
    /// Factors `a`: `None` when it is singular (a zero or NaN pivot); a non-finite entry
    /// elsewhere spreads into the solutions.
    fn new(a: &Matrix6<f64>) -> Option<Lu6> {
        let mut lu: [[f64; DOF]; DOF] = std::array::from_fn(|r| std::array::from_fn(|c| a[(r, c)]));
        let mut perm: [usize; DOF] = std::array::from_fn(|i| i);
        let mut inverses = [0.0; DOF];
        for k in 0..DOF {
            let mut pivot = k;
            for i in k + 1..DOF {
                if lu[i][k].abs() > lu[pivot][k].abs() {
                    pivot = i;
                }
            }
            // Also refuses a NaN pivot.
            if lu[pivot][k].abs().partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) {
                return None;
            }
            lu.swap(k, pivot);
            perm.swap(k, pivot);
            let inverse = 1.0 / lu[k][k];
            inverses[k] = inverse;
            let row = lu[k];
            for r in &mut lu[k + 1..] {
                let f = r[k] * inverse;
                r[k] = f;
                for c in k + 1..DOF {
                    r[c] -= f * row[c];
                }
            }
        }
        Some(Lu6 {
            lu,
            perm,
            inverse: inverses,
        })
    }

    /// `x` with `A x = b`.
    fn solve(&self, b: &Vector6<f64>) -> Vector6<f64> {
        let mut x = [0.0; DOF];
        for i in 0..DOF {
            let row = &self.lu[i];
            let s = (0..i).fold(b[self.perm[i]], |s, c| s - row[c] * x[c]);
            x[i] = s;
        }
        for i in (0..DOF).rev() {
            let row = &self.lu[i];
            let s = (i + 1..DOF).fold(x[i], |s, c| s - row[c] * x[c]);
            x[i] = s * self.inverse[i];
        }
        Vector6::from(x)
    }
}

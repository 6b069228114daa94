//! Poses as `(x, y, z, rx, ry, rz)`: position in mm, orientation as intrinsic X-Y'-Z' Euler
//! angles, `R = Rx(rx) * Ry(ry) * Rz(rz)` (the convention `CoppeliaSim`'s UI shows).

use nalgebra::{Rotation3, Translation3, UnitQuaternion, Vector3};

use super::Pose;

/// Below this `cos(ry)` the orientation is treated as gimbal-locked: `rx` and `rz` turn about
/// the same axis, so `rz` is reported as 0 and `rx` carries the whole turn. Setting `rz` to 0
/// leaves an error of about `2 cos(ry)`, hence the tiny threshold; above it the general formulas
/// are exact to rounding.
const GIMBAL_LOCK_COS: f64 = 1e-12;

/// Intrinsic X-Y'-Z' Euler angles, radians.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EulerXyz {
    /// Rotation about the base x axis, applied first.
    pub rx: f64,
    /// Rotation about the once-rotated y axis, in `[-π/2, π/2]`.
    pub ry: f64,
    /// Rotation about the twice-rotated z axis.
    pub rz: f64,
    /// `ry` is ±90 deg: only `rx + rz` (or `rx - rz`) is determined, and `rz` is set to 0.
    pub gimbal_lock: bool,
}

/// The rotation `Rx(rx) * Ry(ry) * Rz(rz)`.
pub fn rotation_from_euler_xyz(rx: f64, ry: f64, rz: f64) -> UnitQuaternion<f64> {
    UnitQuaternion::from_axis_angle(&Vector3::x_axis(), rx)
        * UnitQuaternion::from_axis_angle(&Vector3::y_axis(), ry)
        * UnitQuaternion::from_axis_angle(&Vector3::z_axis(), rz)
}

/// The pose at `(x, y, z)` mm with orientation `Rx(rx) * Ry(ry) * Rz(rz)` (radians).
pub fn pose_from_xyz_euler(position: [f64; 3], euler: [f64; 3]) -> Pose {
    let [x, y, z] = position;
    let [rx, ry, rz] = euler;
    Pose::from_parts(
        Translation3::new(x, y, z),
        rotation_from_euler_xyz(rx, ry, rz),
    )
}

/// The X-Y'-Z' Euler angles of a rotation.
///
/// `ry` comes from `atan2(r13, cos ry)`, exact everywhere; `rx` from the third column (or, at
/// gimbal lock, from the lower-left block with `rz = 0`); `rz` is then the residual rotation about
/// the final z axis. Computing `rz` as the residual keeps the round trip exact to rounding even
/// next to the lock, where `rx` and `rz` on their own are ill-conditioned.
pub fn euler_xyz(rotation: &UnitQuaternion<f64>) -> EulerXyz {
    let m: Rotation3<f64> = rotation.to_rotation_matrix();
    let m = m.matrix();
    let cos_ry = m[(1, 2)].hypot(m[(2, 2)]);
    let ry = m[(0, 2)].atan2(cos_ry);
    let gimbal_lock = cos_ry < GIMBAL_LOCK_COS;
    let rx = if gimbal_lock {
        m[(2, 1)].atan2(m[(1, 1)])
    } else {
        (-m[(1, 2)]).atan2(m[(2, 2)])
    };
    let first_two = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), rx)
        * UnitQuaternion::from_axis_angle(&Vector3::y_axis(), ry);
    let residual = (first_two.inverse() * rotation).to_rotation_matrix();
    let r = residual.matrix();
    let rz = r[(1, 0)].atan2(r[(0, 0)]);
    EulerXyz {
        rx,
        ry,
        rz,
        gimbal_lock,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::FRAC_PI_2;

    #[test]
    fn matches_the_explicit_inverse_formulas_off_lock() {
        let (rx, ry, rz) = (0.3, -0.7, 2.1);
        let e = euler_xyz(&rotation_from_euler_xyz(rx, ry, rz));
        assert!((e.rx - rx).abs() < 1e-12 && (e.ry - ry).abs() < 1e-12);
        assert!((e.rz - rz).abs() < 1e-12);
        assert!(!e.gimbal_lock);
    }

    #[test]
    fn gimbal_lock_puts_the_whole_turn_in_rx() {
        let e = euler_xyz(&rotation_from_euler_xyz(0.4, FRAC_PI_2, 0.3));
        assert!(e.gimbal_lock);
        assert!((e.rx - 0.7).abs() < 1e-9, "{e:?}");
        assert!(e.rz.abs() < 1e-9);
    }
}

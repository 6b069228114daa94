//! The X-Y'-Z' pose convention, including gimbal lock.

use std::f64::consts::{FRAC_PI_2, PI};

use armscript::geometry::{euler_xyz, rotation_from_euler_xyz};
use nalgebra::{Matrix3, UnitQuaternion, Vector3};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn matrix(q: &UnitQuaternion<f64>) -> Matrix3<f64> {
    q.to_rotation_matrix().into_inner()
}

#[test]
fn composition_order_is_x_then_y_then_z_intrinsic() {
    let r = rotation_from_euler_xyz(0.3, 0.5, 0.7);
    let expected = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), 0.3)
        * UnitQuaternion::from_axis_angle(&Vector3::y_axis(), 0.5)
        * UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 0.7);
    assert!((matrix(&r) - matrix(&expected)).amax() < 1e-15);
    // The reference's closed forms: ry = asin(r13), rx = atan2(-r23, r33), rz = atan2(-r12, r11).
    let m = matrix(&r);
    assert!((m[(0, 2)].asin() - 0.5).abs() < 1e-12);
    assert!(((-m[(1, 2)]).atan2(m[(2, 2)]) - 0.3).abs() < 1e-12);
    assert!(((-m[(0, 1)]).atan2(m[(0, 0)]) - 0.7).abs() < 1e-12);
}

#[test]
fn suction_down_example_points_the_tool_axis_down() {
    let r = rotation_from_euler_xyz(PI, 0.0, -FRAC_PI_2);
    assert!((r * Vector3::z() - Vector3::new(0.0, 0.0, -1.0)).norm() < 1e-12);
}

#[test]
fn round_trip_on_random_angles() {
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    for _ in 0..20_000 {
        let (rx, ry, rz) = (
            rng.random_range(-PI..PI),
            rng.random_range(-FRAC_PI_2..FRAC_PI_2),
            rng.random_range(-PI..PI),
        );
        let r = rotation_from_euler_xyz(rx, ry, rz);
        let e = euler_xyz(&r);
        assert!((e.rx - rx).abs() < 1e-8 && (e.ry - ry).abs() < 1e-12 && (e.rz - rz).abs() < 1e-8);
        let back = rotation_from_euler_xyz(e.rx, e.ry, e.rz);
        assert!((matrix(&back) - matrix(&r)).amax() < 1e-14);
    }
}

#[test]
fn round_trip_at_and_next_to_gimbal_lock() {
    let mut rng = ChaCha8Rng::seed_from_u64(12);
    for k in 0..20_000 {
        let sign = if k % 2 == 0 { 1.0 } else { -1.0 };
        // Exactly on the lock, and within 1e-14 to 1e-3 rad of it.
        let offset = if k % 5 == 0 {
            0.0
        } else {
            10f64.powf(rng.random_range(-14.0..-3.0))
        };
        let ry = sign * (FRAC_PI_2 - offset);
        let r = rotation_from_euler_xyz(rng.random_range(-PI..PI), ry, rng.random_range(-PI..PI));
        let e = euler_xyz(&r);
        assert!(e.rx.is_finite() && e.ry.is_finite() && e.rz.is_finite());
        if e.gimbal_lock {
            assert!(e.rz == 0.0 || e.rz.abs() < 1e-8, "{e:?}");
        }
        let back = rotation_from_euler_xyz(e.rx, e.ry, e.rz);
        let error = (matrix(&back) - matrix(&r)).amax();
        // Off the lock the decomposition is exact to rounding; on it, setting rz = 0 costs at
        // most 2 cos(ry) (below 2e-12 by the lock threshold).
        let bound = if e.gimbal_lock {
            2.0 * ry.cos().abs() + 1e-14
        } else {
            1e-14
        };
        assert!(
            error < bound,
            "ry offset {offset}: error {error}, lock {}",
            e.gimbal_lock
        );
    }
}

#[test]
fn zero_position_orientation_is_locked_with_rx_90() {
    let m = Matrix3::new(0.0, 0.0, 1.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0);
    let q = UnitQuaternion::from_matrix(&m);
    let e = euler_xyz(&q);
    assert!(e.gimbal_lock);
    assert!((e.rx - FRAC_PI_2).abs() < 1e-12 && (e.ry - FRAC_PI_2).abs() < 1e-12);
    assert!(e.rz.abs() < 1e-12);
}

//! The closed form, step by step (see the module docs of `ik` for the derivation).
//!
//! Each branch pair shares its transcendental work: the two solutions of a sign choice differ
//! only by the sign of a sine, so `atan2(-y, x) = -atan2(y, x)` halves the calls, and the sines
//! and cosines of joints 1 and 6 come from the vectors they were solved from, not from `sin_cos`.

use std::f64::consts::PI;

use nalgebra::{Isometry3, Matrix3, Vector3};

use super::{IkReport, ReachFailure};
use crate::geometry::wrap_to_pi;
use crate::robot::branch::{Branch, Elbow, Shoulder, Singularities, Wrist};
use crate::robot::fk::LinkFrames;
use crate::robot::model::{DOF, Joints, Robot};

/// Below this, the shoulder or elbow half-gap (a sine) is snapped to zero: the two branches are
/// one. Rounding in the chain of transforms leaves ~1e-12 mm in the wrist position, which a
/// stretched elbow turns into ~1e-7 rad of spurious bend; snapping it costs nothing, as the
/// position depends on that angle quadratically there (below 1e-10 mm on the ZJU-I).
const SNAP_SINE: f64 = 1e-6;

/// Below this `|sin t5|`, joint 6's axis is parallel to joints 2-4 and joint 6 is free (only
/// `t4 ± t6` and the planar arm together are determined). The pose error of treating a pose
/// this close as singular is below 1e-7 mm.
const WRIST_SINGULAR_SINE: f64 = 1e-10;

/// Step of the scan for a free joint 6 on the wrist singularity (rad): 1 deg.
const FREE_WRIST_STEP: f64 = PI / 180.0;

/// Rounding allowance (mm) before a reach test fails.
const REACH_TOLERANCE_MM: f64 = 1e-9;

/// One of the eight closed-form branches before the joint limits are applied.
#[derive(Clone, Copy)]
pub(super) struct Candidate {
    pub(super) branch: Branch,
    pub(super) singular: Singularities,
    /// DH angles `theta`, or why this branch cannot place the wrist.
    pub(super) theta: Result<[f64; DOF], (ReachFailure, f64)>,
}

/// The flange pose as the steps use it.
struct Target {
    r06: Matrix3<f64>,
    p06: Vector3<f64>,
}

/// Frame 1 for one choice of joint 1.
struct ArmPlane {
    r01: Matrix3<f64>,
    p01: Vector3<f64>,
}

/// Joint 4's origin in frame 1 (the planar arm's target), its distance from the shoulder, and
/// `t2 + t3 + t4`.
struct Planar {
    x: f64,
    y: f64,
    dist: f64,
    theta234: f64,
}

/// One value of joint 1 (its cosine and sine computed without `sin_cos`).
struct ShoulderChoice {
    shoulder: Shoulder,
    facing_sign: f64,
    theta1: f64,
    c1: f64,
    s1: f64,
    singular: bool,
}

/// One shoulder and wrist choice: joints 1 and 5 fixed.
struct WristChoice {
    shoulder: Shoulder,
    wrist: Wrist,
    facing_sign: f64,
    theta1: f64,
    theta5: f64,
    c5: f64,
    s5: f64,
    singular: Singularities,
}

impl WristChoice {
    /// Both elbows of this choice missing, for the same reason.
    fn missed(&self, miss: (ReachFailure, f64), report: &mut IkReport, robot: &Robot) {
        for elbow in [Elbow::Up, Elbow::Down] {
            robot.accept(
                report,
                Candidate {
                    branch: self.branch(elbow),
                    singular: self.singular,
                    theta: Err(miss),
                },
            );
        }
    }

    fn branch(&self, elbow: Elbow) -> Branch {
        Branch {
            shoulder: self.shoulder,
            elbow,
            wrist: self.wrist,
        }
    }
}

impl Robot {
    /// Solves the eight closed-form branches of the flange pose and hands each to
    /// [`Robot::accept`], which applies the joint limits.
    pub(super) fn solve_branches(
        &self,
        flange: &Isometry3<f64>,
        hint: &Joints,
        report: &mut IkReport,
    ) {
        let dh = self.dh();
        let st = self.structure;
        let target = Target {
            r06: flange.rotation.to_rotation_matrix().into_inner(),
            p06: flange.translation.vector,
        };
        let a = target.r06.column(2);

        // Step 1: joint 1 from the wrist centre. r sin(t1 - phi) = s_alpha1 D, so with
        // delta = t1 - phi: sin(delta) = ratio and cos(delta) = ±gap.
        let p5 = target.p06 - dh[5].d * a;
        let r = (p5.x * p5.x + p5.y * p5.y).sqrt();
        let offset = st.wrist_offset.abs();
        let shoulders = [(1.0, st.facing), (-1.0, st.facing.other())];
        if r < offset - REACH_TOLERANCE_MM {
            for (_, shoulder) in shoulders {
                for wrist in [Wrist::NoFlip, Wrist::Flip] {
                    for elbow in [Elbow::Up, Elbow::Down] {
                        let candidate = Candidate {
                            branch: Branch {
                                shoulder,
                                elbow,
                                wrist,
                            },
                            singular: Singularities::default(),
                            theta: Err((ReachFailure::NearBaseAxis, offset - r)),
                        };
                        self.accept(report, candidate);
                    }
                }
            }
            return;
        }
        let (cos_phi, sin_phi) = if r > 0.0 {
            (p5.x / r, p5.y / r)
        } else {
            (1.0, 0.0)
        };
        let phi = p5.y.atan2(p5.x);
        let mut ratio = if r > 0.0 {
            (st.s_alpha1 * st.wrist_offset / r).clamp(-1.0, 1.0)
        } else {
            0.0
        };
        let mut gap = (1.0 - ratio * ratio).max(0.0).sqrt();
        let shoulder_singular = gap < SNAP_SINE;
        if shoulder_singular {
            gap = 0.0;
            ratio = ratio.signum();
        }
        let delta_facing = ratio.atan2(gap);

        for (facing_sign, shoulder) in shoulders {
            if report.restrict.is_some_and(|b| b.shoulder != shoulder) {
                continue;
            }
            let delta = if facing_sign > 0.0 {
                delta_facing
            } else {
                PI - delta_facing
            };
            let (cos_delta, sin_delta) = (facing_sign * gap, ratio);
            let choice = ShoulderChoice {
                shoulder,
                facing_sign,
                theta1: phi + delta,
                c1: cos_phi * cos_delta - sin_phi * sin_delta,
                s1: sin_phi * cos_delta + cos_phi * sin_delta,
                singular: shoulder_singular,
            };
            self.shoulder_branches(&target, &choice, p5, hint, report);
        }
    }

    /// Steps 2 to 4 for one value of joint 1: both wrists, both elbows.
    fn shoulder_branches(
        &self,
        target: &Target,
        shoulder: &ShoulderChoice,
        p5: Vector3<f64>,
        hint: &Joints,
        report: &mut IkReport,
    ) {
        let dh = self.dh();
        let st = self.structure;
        let (n, o, a) = (
            target.r06.column(0),
            target.r06.column(1),
            target.r06.column(2),
        );
        let (c1, s1) = (shoulder.c1, shoulder.s1);
        let z1 = st.s_alpha1 * Vector3::new(s1, -c1, 0.0);
        let arm = ArmPlane {
            r01: dh_rotation(c1, s1, self.alpha_cs[0]),
            p01: Vector3::new(0.0, 0.0, dh[0].d),
        };

        // Step 2: joint 5 from the tool axis against z1; the two wrists are ±t5.
        let c5 = (-st.s_alpha4 * st.s_alpha5 * a.dot(&z1)).clamp(-1.0, 1.0);
        let s5_abs = a.cross(&z1).norm().min(1.0);
        let theta5_abs = s5_abs.atan2(c5);
        let wrist_singular = s5_abs < WRIST_SINGULAR_SINE;

        // Step 3: joint 6 for the sin t5 >= 0 wrist (x6 . z1 = s_alpha4 s5 c6,
        // y6 . z1 = -s_alpha4 s5 s6); the other wrist adds half a turn.
        let (x6, y6) = (st.s_alpha4 * n.dot(&z1), -st.s_alpha4 * o.dot(&z1));
        let (theta6_plus, c6, s6) = if wrist_singular {
            let theta6 = hint[5] + dh[5].theta_offset;
            let (s6, c6) = theta6.sin_cos();
            (theta6, c6, s6)
        } else {
            let norm = (x6 * x6 + y6 * y6).sqrt();
            (y6.atan2(x6), x6 / norm, y6 / norm)
        };

        // The wrist with sin t5 >= 0 is `noflip` (on the ZJU-I: joint 5 within ±90 deg).
        for (wrist_sign, wrist) in [(1.0, Wrist::NoFlip), (-1.0, Wrist::Flip)] {
            if report.restrict.is_some_and(|b| b.wrist != wrist) {
                continue;
            }
            let choice = WristChoice {
                shoulder: shoulder.shoulder,
                wrist,
                facing_sign: shoulder.facing_sign,
                theta1: shoulder.theta1,
                theta5: wrist_sign * theta5_abs,
                c5,
                s5: wrist_sign * s5_abs,
                singular: Singularities {
                    shoulder: shoulder.singular,
                    elbow: false,
                    wrist: wrist_singular,
                },
            };
            let (theta6, c6, s6) = if wrist_sign > 0.0 {
                (theta6_plus, c6, s6)
            } else {
                (theta6_plus + PI, -c6, -s6)
            };
            if wrist_singular {
                self.free_wrist(target, &arm, &choice, theta6, p5, report);
                continue;
            }
            // Step 4: the planar arm in frame 1.
            let planar = self.planar_wrist(target, &arm, &choice, (c6, s6));
            match self.planar_miss(planar.dist) {
                Some(miss) => choice.missed(miss, report, self),
                None => {
                    for candidate in self.elbow_candidates(&choice, theta6, &planar) {
                        self.accept(report, candidate);
                    }
                }
            }
        }
    }

    /// Joint 4's origin in frame 1 and `t2 + t3 + t4`, given joints 1, 5 and 6:
    /// `T14 = T01^-1 T06 T46^-1` with `T46 = T45 T56`. Only the first column of `R14` and the
    /// first two coordinates of `p14` are needed.
    fn planar_wrist(
        &self,
        target: &Target,
        arm: &ArmPlane,
        choice: &WristChoice,
        (c6, s6): (f64, f64),
    ) -> Planar {
        let dh = self.dh();
        let r45 = dh_rotation(choice.c5, choice.s5, self.alpha_cs[4]);
        let r56 = dh_rotation(c6, s6, self.alpha_cs[5]);
        let r46 = r45 * r56;
        let p46 = Vector3::new(0.0, 0.0, dh[4].d) + r45.column(2) * dh[5].d;
        // T64 = T46^-1: the x axis of frame 4 and its origin, seen from frame 6.
        let x4_in_6 = r46.row(0).transpose();
        let o4_in_6 = -(r46.transpose() * p46);
        let x4 = arm.r01.tr_mul(&(target.r06 * x4_in_6));
        let o4 = arm
            .r01
            .tr_mul(&(target.r06 * o4_in_6 + target.p06 - arm.p01));
        Planar {
            x: o4.x,
            y: o4.y,
            dist: (o4.x * o4.x + o4.y * o4.y).sqrt(),
            theta234: x4.y.atan2(x4.x),
        }
    }

    /// Whether the planar two-link arm (joints 2 and 3) can reach `dist` from the shoulder.
    fn planar_miss(&self, dist: f64) -> Option<(ReachFailure, f64)> {
        let (a2, a3) = (self.dh()[1].a, self.dh()[2].a);
        if dist > a2 + a3 + REACH_TOLERANCE_MM {
            Some((ReachFailure::TooFar, dist - (a2 + a3)))
        } else if dist < (a2 - a3).abs() - REACH_TOLERANCE_MM {
            Some((ReachFailure::TooClose, (a2 - a3).abs() - dist))
        } else {
            None
        }
    }

    /// Step 4's last part, for both elbows: the law of cosines gives `±t3`, then
    /// `t2 = atan2(y, x) ∓ atan2(a3 s3, a2 + a3 c3)` and `t4 = t234 - t2 - t3`.
    fn elbow_candidates(
        &self,
        choice: &WristChoice,
        theta6: f64,
        planar: &Planar,
    ) -> [Candidate; 2] {
        let dh = self.dh();
        let (a2, a3) = (dh[1].a, dh[2].a);
        let dist = planar.dist;
        let c3 = ((dist * dist - a2 * a2 - a3 * a3) / (2.0 * a2 * a3)).clamp(-1.0, 1.0);
        let mut s3_abs = (1.0 - c3 * c3).max(0.0).sqrt();
        let elbow_singular = s3_abs < SNAP_SINE;
        if elbow_singular {
            s3_abs = 0.0;
        }
        let toward_wrist = planar.y.atan2(planar.x);
        let theta3_abs = s3_abs.atan2(c3);
        let lean_abs = (a3 * s3_abs).atan2(a2 + a3 * c3);
        // Elbow `up` is s3 * (-s_alpha1) * facing_sign > 0.
        let up_sign = -self.structure.s_alpha1 * choice.facing_sign;
        [Elbow::Up, Elbow::Down].map(|elbow| {
            let sign = if elbow == Elbow::Up {
                up_sign
            } else {
                -up_sign
            };
            let theta3 = sign * theta3_abs;
            let theta2 = toward_wrist - sign * lean_abs;
            let theta4 = planar.theta234 - theta2 - theta3;
            Candidate {
                branch: choice.branch(elbow),
                singular: Singularities {
                    elbow: elbow_singular,
                    ..choice.singular
                },
                theta: Ok([choice.theta1, theta2, theta3, theta4, choice.theta5, theta6]),
            }
        })
    }

    /// Both elbows of a wrist-singular branch. Joint 6 is free there (with joints 2-4 following
    /// it), so the value nearest `theta6` is used that the planar arm can reach and that keeps
    /// every joint within its limits: first the nearest reachable value (exact), then, if the
    /// limits refuse it, a scan outward in steps of [`FREE_WRIST_STEP`].
    fn free_wrist(
        &self,
        target: &Target,
        arm: &ArmPlane,
        choice: &WristChoice,
        theta6: f64,
        p5: Vector3<f64>,
        report: &mut IkReport,
    ) {
        let planar_at = |theta6: f64| {
            let (s6, c6) = theta6.sin_cos();
            self.planar_wrist(target, arm, choice, (c6, s6))
        };
        let start = match self.planar_miss(planar_at(theta6).dist) {
            None => Ok(theta6),
            Some(_) => self.reachable_free_theta6(arm, theta6, p5, &planar_at),
        };
        let start = match start {
            Ok(start) => start,
            Err(miss) => return choice.missed(miss, report, self),
        };
        let first = self.elbow_candidates(choice, start, &planar_at(start));
        let mut found: [Option<Candidate>; 2] = [None, None];
        let steps = (PI / FREE_WRIST_STEP).ceil() as i32;
        for k in 0..=2 * steps {
            // 0, +1, -1, +2, -2, ... steps away from the start.
            let offset = f64::from((k + 1) / 2) * if k % 2 == 1 { 1.0 } else { -1.0 };
            let theta6 = start + offset * FREE_WRIST_STEP;
            let planar = planar_at(theta6);
            if self.planar_miss(planar.dist).is_some() {
                continue;
            }
            let candidates = self.elbow_candidates(choice, theta6, &planar);
            for (slot, candidate) in found.iter_mut().zip(candidates) {
                if slot.is_none()
                    && candidate
                        .theta
                        .as_ref()
                        .is_ok_and(|theta| self.fits_limits(theta))
                {
                    *slot = Some(candidate);
                }
            }
            if found.iter().all(Option::is_some) {
                break;
            }
        }
        // An elbow the limits refuse everywhere keeps the start, so its miss names the joint.
        for (slot, fallback) in found.into_iter().zip(first) {
            self.accept(report, slot.unwrap_or(fallback));
        }
    }

    /// On the wrist singularity, turning joint 6 swings joint 4's origin on a circle of radius
    /// `d5` round the wrist centre, in the arm plane. The value of joint 6 nearest `theta6` that
    /// puts joint 4 within the planar arm's reach, or by how much the whole circle misses.
    fn reachable_free_theta6(
        &self,
        arm: &ArmPlane,
        theta6: f64,
        p5: Vector3<f64>,
        planar_at: &dyn Fn(f64) -> Planar,
    ) -> Result<f64, (ReachFailure, f64)> {
        let dh = self.dh();
        let (a2, a3, d5) = (dh[1].a, dh[2].a, dh[4].d.abs());
        let (reach_min, reach_max) = ((a2 - a3).abs(), a2 + a3);
        let centre = arm.r01.tr_mul(&(p5 - arm.p01));
        let rho = centre.x.hypot(centre.y);
        if rho + d5 < reach_min {
            return Err((ReachFailure::TooClose, reach_min - (rho + d5)));
        }
        if (rho - d5).abs() > reach_max {
            return Err((ReachFailure::TooFar, (rho - d5).abs() - reach_max));
        }
        if rho < 1e-12 {
            return Ok(theta6);
        }
        // Where joint 4 sits now on the circle, and which way it turns with joint 6.
        let angle_of = |p: &Planar| (p.y - centre.y).atan2(p.x - centre.x);
        let here = angle_of(&planar_at(theta6));
        let turn = wrap_to_pi(angle_of(&planar_at(theta6 + 0.5 * PI)) - here).signum();
        // |centre + d5 u(angle)|^2 = rho^2 + d5^2 + 2 d5 rho cos(angle - towards): the cosine is
        // bounded by the reach annulus; the margin keeps the result inside it.
        let margin = 1e-12;
        let bound = |reach: f64| (reach * reach - rho * rho - d5 * d5) / (2.0 * d5 * rho);
        let near = (bound(reach_max) - margin).clamp(-1.0, 1.0).acos();
        let far = (bound(reach_min) + margin)
            .clamp(-1.0, 1.0)
            .acos()
            .max(near);
        let towards = centre.y.atan2(centre.x);
        let offset = wrap_to_pi(here - towards);
        let wanted = offset.abs().clamp(near, far).copysign(offset);
        Ok(theta6 + turn * wrap_to_pi(wanted - offset))
    }
}

impl Robot {
    /// The branch a joint state lies on, labelled as [`Robot::ik`] labels its solutions, and
    /// the singularities it lies on (where the neighbouring branch's label also applies).
    pub fn branch_of(&self, q: &Joints) -> (Branch, Singularities) {
        self.branch_of_frames(q, &self.link_frames(q))
    }

    /// [`Robot::branch_of`] for a caller that already has the link frames of `q`.
    pub fn branch_of_frames(&self, q: &Joints, frames: &LinkFrames) -> (Branch, Singularities) {
        let dh = self.dh();
        let st = self.structure;
        let frames = &frames.frames;
        let p5 = frames[5].translation.vector;
        let x1 = frames[1].rotation * Vector3::x();
        let r = (p5.x * p5.x + p5.y * p5.y).sqrt();
        // Facing: the arm's x1 axis points toward the wrist centre (cos(t1 - phi) >= 0).
        let ahead = x1.x * p5.x + x1.y * p5.y;
        let facing_sign = if ahead >= 0.0 { 1.0 } else { -1.0 };
        let shoulder = if facing_sign > 0.0 {
            st.facing
        } else {
            st.facing.other()
        };
        let s3 = (q[2] + dh[2].theta_offset).sin();
        let up_sign = -st.s_alpha1 * facing_sign;
        let s5 = (q[4] + dh[4].theta_offset).sin();
        let branch = Branch {
            shoulder,
            elbow: if s3 * up_sign >= 0.0 {
                Elbow::Up
            } else {
                Elbow::Down
            },
            wrist: if s5 >= 0.0 {
                Wrist::NoFlip
            } else {
                Wrist::Flip
            },
        };
        let singular = Singularities {
            shoulder: r > 0.0 && ahead.abs() / r < SNAP_SINE,
            elbow: s3.abs() < SNAP_SINE,
            wrist: s5.abs() < WRIST_SINGULAR_SINE,
        };
        (branch, singular)
    }
}

/// `Rz(theta) * Rx(alpha)` from `cos theta`, `sin theta` and `(cos alpha, sin alpha)`.
#[inline]
fn dh_rotation(c: f64, s: f64, (ca, sa): (f64, f64)) -> Matrix3<f64> {
    Matrix3::new(c, -s * ca, s * sa, s, c * ca, -c * sa, 0.0, sa, ca)
}

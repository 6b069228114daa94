//! Whether a world meets the scene's `expect` statements: one function, used on the world at
//! the end of a plan (`arm check`) and on the simulator's world at the end of a run (`arm run`).

use nalgebra::Vector3;

use super::World;
use crate::diagnostic::short;
use crate::geometry::{rad_to_deg, wrap_to_pi};
use crate::lang::mission::{Expect, Place};

/// How one `expect` came out.
#[derive(Clone, Debug, PartialEq)]
pub struct Verdict {
    /// Whether it holds.
    pub ok: bool,
    /// How far the block's bottom-face centre is from where it should be, mm (infinite while
    /// the cup still holds it, or holds the block it should stand on).
    pub miss_mm: f64,
    /// How far its yaw is from the one it should have, deg.
    pub miss_deg: f64,
    /// What is expected, in words: `` `b2` on `b1` ``.
    pub expected: String,
    /// What was found, in words: where the block is, and by how much it misses.
    pub detail: String,
}

/// Evaluates `expect` on `world` (whose blocks are the scene's, in its order).
pub fn evaluate(expect: &Expect, world: &World) -> Verdict {
    let Some(block) = world.blocks.get(expect.block) else {
        return unknown(String::new());
    };
    let name = &block.name;
    let held = |i: usize| world.held.is_some_and(|h| h.block == i);
    let within = format!(
        "within {} mm, {} deg",
        short(expect.tolerance_mm),
        short(rad_to_deg(expect.tolerance_rad))
    );
    let (goal, yaw, what, expected) = match &expect.place {
        Place::On(other) => {
            let Some(below) = world.blocks.get(*other) else {
                return unknown(format!("`{name}` on another block"));
            };
            let expected = format!("`{name}` on `{}`", below.name);
            if held(*other) {
                let detail = format!(
                    "`{}` is still in the cup, so `{name}` cannot stand on it",
                    below.name
                );
                return still_held(expected, detail);
            }
            (
                below.top_centre(),
                below.yaw(),
                format!("the top of `{}`", below.name),
                expected,
            )
        }
        Place::At(pose) => {
            let x_axis = pose.rotation * Vector3::x();
            let shown = crate::lang::value::Value::Pose(*pose).to_string();
            let expected = format!("`{name}` at {shown}");
            (
                pose.translation.vector,
                x_axis.y.atan2(x_axis.x),
                shown,
                expected,
            )
        }
    };
    if held(expect.block) {
        return still_held(expected, format!("`{name}` is still in the cup"));
    }
    let at = block.pose.translation.vector;
    let miss_mm = (at - goal).norm();
    let miss_deg = rad_to_deg(wrap_to_pi(block.yaw() - yaw).abs());
    let ok = miss_mm <= expect.tolerance_mm && miss_deg <= rad_to_deg(expect.tolerance_rad);
    let detail = format!(
        "`{name}` ends {miss_mm:.1} mm from {what} and {miss_deg:.1} deg off its yaw \
         ({within}), its bottom face at ({}, {}, {}) mm, yaw {} deg",
        round(at.x),
        round(at.y),
        round(at.z),
        round(rad_to_deg(block.yaw()))
    );
    Verdict {
        ok,
        miss_mm,
        miss_deg,
        expected,
        detail,
    }
}

/// A value to one decimal, without trailing zeros or `-0`.
fn round(v: f64) -> String {
    short((v * 10.0).round() / 10.0)
}

fn still_held(expected: String, detail: String) -> Verdict {
    Verdict {
        ok: false,
        miss_mm: f64::INFINITY,
        miss_deg: 0.0,
        expected,
        detail,
    }
}

/// An `expect` naming a block the world does not have (elaboration rules this out).
fn unknown(expected: String) -> Verdict {
    Verdict {
        ok: false,
        miss_mm: f64::INFINITY,
        miss_deg: 0.0,
        expected,
        detail: "the block is not in this world".to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::pose_from_xyz_euler;
    use crate::lang::mission::{Block, Scene};
    use crate::robot::Robot;
    use crate::source::{FileId, Span};

    fn span() -> Span {
        Span::new(FileId(0), 0, 0)
    }

    /// Two 30 mm blocks: `a` on the table, `b` at `b_at` turned by `b_yaw` deg.
    fn world(b_at: [f64; 3], b_yaw: f64) -> World {
        let block = |name: &str, at: [f64; 3], yaw: f64| Block {
            name: name.to_string(),
            pose: pose_from_xyz_euler(at, [0.0, 0.0, yaw.to_radians()]),
            size: Vector3::new(30.0, 30.0, 30.0),
            span: span(),
        };
        World::new(&Scene {
            table: Some((0.0, span())),
            blocks: vec![block("a", [300.0, 0.0, 0.0], 10.0), block("b", b_at, b_yaw)],
            ..Scene::default()
        })
    }

    fn on(tolerance_mm: f64) -> Expect {
        Expect {
            block: 1,
            place: Place::On(0),
            tolerance_mm,
            tolerance_rad: 3f64.to_radians(),
            span: span(),
        }
    }

    #[test]
    fn on_holds_within_the_tolerances_and_says_by_how_much_it_misses() {
        let stacked = world([302.0, 0.0, 30.0], 11.0);
        let v = evaluate(&on(3.0), &stacked);
        assert!(v.ok, "{v:?}");
        assert!((v.miss_mm - 2.0).abs() < 1e-9 && (v.miss_deg - 1.0).abs() < 1e-9);
        let v = evaluate(&on(1.0), &stacked);
        assert!(!v.ok);
        assert!(
            v.detail.contains("2.0 mm from the top of `a`"),
            "{}",
            v.detail
        );
        assert_eq!(v.expected, "`b` on `a`");
        // Turned 4 deg off: out of the 3 deg tolerance; turned by a whole turn: the same yaw.
        assert!(!evaluate(&on(3.0), &world([300.0, 0.0, 30.0], 14.0)).ok);
        assert!(evaluate(&on(3.0), &world([300.0, 0.0, 30.0], 370.0)).ok);
        // Beside it on the table: 50 mm away horizontally and 30 mm below its top.
        let beside = evaluate(&on(3.0), &world([340.0, 0.0, 0.0], 10.0));
        assert!(
            !beside.ok && (beside.miss_mm - 50.0).abs() < 1e-9,
            "{beside:?}"
        );
        assert!(
            beside.detail.contains("(340, 0, 0) mm"),
            "{}",
            beside.detail
        );
    }

    #[test]
    fn a_block_still_in_the_cup_is_nowhere_it_is_expected() {
        let mut w = world([300.0, 0.0, 30.0], 10.0);
        let cup = Robot::zju1();
        let top = w.blocks[1].top();
        assert!(matches!(
            w.suction_on(&top, cup.suction()),
            super::super::Capture::Took(1)
        ));
        let v = evaluate(&on(3.0), &w);
        assert!(!v.ok && v.detail.contains("still in the cup"), "{v:?}");
        let at = Expect {
            place: Place::At(w.blocks[1].pose),
            ..on(3.0)
        };
        assert!(!evaluate(&at, &w).ok);
        w.suction_off(&top);
        assert!(evaluate(&at, &w).ok);
    }
}

//! Jogging: a small motion from where the arm is, built as a one-instruction mission so that
//! the checker, the planner and the dense checks judge it exactly as they judge a script.
//! Pure: the arm's state and the command in, a mission out.

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};

use super::command::{Amount, Jog, JogAxis};
use crate::lang::mission::{
    DEFAULT_LINEAR_ACCEL, DEFAULT_LINEAR_SPEED, Instruction, InstructionKind, Limits, Mission,
    Move, MoveKind, Scene, Target, Waypoint,
};
use crate::robot::Robot;
use crate::source::Span;
use crate::state::ArmState;

/// How jogs move.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JogSettings {
    /// The share of the arm's joint speed and acceleration, and of the default line speed and
    /// acceleration, that jogs move at.
    pub speed: f64,
    /// The step of `jog x +` (mm).
    pub length_step: f64,
    /// The step of `jog j1 +` and `jog rx +` (rad).
    pub angle_step: f64,
}

impl Default for JogSettings {
    /// 20% speed, steps of 5 mm and 5 deg.
    fn default() -> JogSettings {
        JogSettings {
            speed: 0.2,
            length_step: 5.0,
            angle_step: 5f64.to_radians(),
        }
    }
}

impl JogSettings {
    /// The limits a jog moves within.
    pub fn limits(&self) -> Limits {
        Limits {
            joint_speed: self.speed,
            joint_accel: self.speed,
            linear_speed: DEFAULT_LINEAR_SPEED * self.speed,
            linear_accel: DEFAULT_LINEAR_ACCEL * self.speed,
            ..Limits::default()
        }
    }
}

/// The mission of one jog from `state` with the tool `tool` (the `tool` setting), in `scene`:
/// a joint move for a joint, a straight line for the rest. Its spans are `span`, the typed
/// command.
pub fn mission(
    Jog { axis, amount }: Jog,
    settings: &JogSettings,
    state: &ArmState,
    tool: &Isometry3<f64>,
    robot: &Robot,
    scene: &Scene,
    span: Span,
) -> Mission {
    let step = if axis.angular() {
        settings.angle_step
    } else {
        settings.length_step
    };
    let by = match amount {
        Amount::Step { back: false } => step,
        Amount::Step { back: true } => -step,
        Amount::Exactly(v) => v,
    };
    let pose = robot.clone().with_tool(*tool).fk(&state.joints);
    let (kind, target) = match axis {
        JogAxis::Joint(j) => {
            let mut q = state.joints;
            q[j] += by;
            (MoveKind::Joint, Target::Joints(q))
        }
        JogAxis::Along { axis, tool: false } => {
            let d = Translation3::from(Vector3::ith(axis, by));
            (MoveKind::Linear, Target::Pose(d * pose))
        }
        JogAxis::Along { axis, tool: true } => {
            let d = Translation3::from(Vector3::ith(axis, by));
            (MoveKind::Linear, Target::Pose(pose * d))
        }
        JogAxis::About { axis, tool } => {
            let turn = UnitQuaternion::from_axis_angle(&Vector3::ith_axis(axis), by);
            let rotation = if tool {
                pose.rotation * turn
            } else {
                turn * pose.rotation
            };
            let turned = Isometry3::from_parts(pose.translation, rotation);
            (MoveKind::Linear, Target::Pose(turned))
        }
    };
    let motion = Move {
        kind,
        target: Waypoint { target, span },
        via: Vec::new(),
        limits: settings.limits(),
        duration: None,
        conf: None,
        fly: None,
        tool: *tool,
    };
    Mission {
        instructions: vec![Instruction {
            kind: InstructionKind::Move(motion),
            span,
            calls: Vec::new(),
        }],
        scene: scene.clone(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::robot::Joints;
    use crate::source::FileId;

    fn target(axis: JogAxis, by: f64, tool: &Isometry3<f64>) -> (MoveKind, Target) {
        let robot = Robot::zju1();
        let q = Joints::from([0.3, -0.4, 1.2, 0.2, 1.0, -0.5]);
        let state = ArmState::new(&Scene::default(), q);
        let span = Span::new(FileId(0), 0, 1);
        let m = mission(
            Jog {
                axis,
                amount: Amount::Exactly(by),
            },
            &JogSettings::default(),
            &state,
            tool,
            &robot,
            &Scene::default(),
            span,
        );
        let InstructionKind::Move(mv) = &m.instructions[0].kind else {
            panic!("not a motion");
        };
        (mv.kind, mv.target.target)
    }

    #[test]
    fn each_axis_moves_what_it_names_and_nothing_else() {
        let robot = Robot::zju1();
        let q = Joints::from([0.3, -0.4, 1.2, 0.2, 1.0, -0.5]);
        let tool = Isometry3::translation(0.0, 0.0, 40.0);
        let start = robot.clone().with_tool(tool).fk(&q);
        let (kind, Target::Joints(to)) = target(JogAxis::Joint(2), 0.1, &tool) else {
            panic!("a joint jog goes to joints");
        };
        assert_eq!(kind, MoveKind::Joint);
        assert!(((to - q) - Joints::ith(2, 0.1)).amax() < 1e-15);
        let pose = |axis, by| match target(axis, by, &tool) {
            (MoveKind::Linear, Target::Pose(p)) => p,
            other => panic!("a Cartesian jog is a line to a pose: {other:?}"),
        };
        let along_z = pose(
            JogAxis::Along {
                axis: 2,
                tool: false,
            },
            7.0,
        );
        let moved = along_z.translation.vector - start.translation.vector;
        assert!((moved - Vector3::new(0.0, 0.0, 7.0)).norm() < 1e-9);
        assert!(along_z.rotation.angle_to(&start.rotation) < 1e-12);
        // Along the tool's own z: 7 mm along the third column of its rotation.
        let tool_z = pose(
            JogAxis::Along {
                axis: 2,
                tool: true,
            },
            7.0,
        );
        let moved = tool_z.translation.vector - start.translation.vector;
        assert!((moved - start.rotation * Vector3::new(0.0, 0.0, 7.0)).norm() < 1e-9);
        // Turns keep the tool point where it is.
        for tool_frame in [false, true] {
            let turned = pose(
                JogAxis::About {
                    axis: 0,
                    tool: tool_frame,
                },
                0.3,
            );
            let moved = turned.translation.vector - start.translation.vector;
            assert!(moved.norm() < 1e-9);
            assert!((turned.rotation.angle_to(&start.rotation) - 0.3).abs() < 1e-9);
            // About the base's x, the base's x axis of the tool is unchanged in the base frame;
            // about the tool's own x, the tool's x axis is.
            let x = |p: &Isometry3<f64>| p.rotation * Vector3::x();
            if tool_frame {
                assert!((x(&turned) - x(&start)).norm() < 1e-9);
            } else {
                let relative = turned.rotation * start.rotation.inverse();
                assert!((relative * Vector3::x() - Vector3::x()).norm() < 1e-9);
            }
        }
    }

    #[test]
    fn the_step_is_taken_either_way_when_no_amount_is_given() {
        let robot = Robot::zju1();
        let state = ArmState::new(&Scene::default(), Joints::zeros());
        let settings = JogSettings {
            angle_step: 0.25,
            ..JogSettings::default()
        };
        let span = Span::new(FileId(0), 0, 1);
        for (back, sign) in [(false, 1.0), (true, -1.0)] {
            let m = mission(
                Jog {
                    axis: JogAxis::Joint(0),
                    amount: Amount::Step { back },
                },
                &settings,
                &state,
                &Isometry3::identity(),
                &robot,
                &Scene::default(),
                span,
            );
            let InstructionKind::Move(mv) = &m.instructions[0].kind else {
                panic!("not a motion");
            };
            assert_eq!(
                mv.target.target,
                Target::Joints(Joints::ith(0, sign * 0.25))
            );
            assert!((mv.limits.joint_speed - 0.2).abs() < 1e-15);
            assert!((mv.limits.linear_speed - 20.0).abs() < 1e-12);
        }
    }
}

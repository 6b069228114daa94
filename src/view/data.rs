//! What the page is given: the scene, the arm's shapes, and every frame of the arm over time,
//! as one JSON value. The page draws this and computes nothing of the arm's kinematics.
//!
//! Poses are 7 numbers, `[x, y, z, qx, qy, qz, qw]`: a position in mm (rounded to 0.01 mm) and
//! a unit quaternion (rounded to 1e-5), in the base frame unless said otherwise.

use nalgebra::{Isometry3, Vector3};
use serde::Serialize;

/// The version of this format, written into the page: the page's script checks it.
pub const FORMAT: u32 = 1;

/// Poses per frame in [`Frames::poses`]: DH frames 1 to 6 (frame 6 is the flange), then the
/// tool point. Frame 0, the base, is the identity and is not written.
pub const POSES_PER_FRAME: usize = crate::robot::DOF + 1;

/// Numbers per pose.
pub const POSE_LEN: usize = 7;

/// Everything the page shows.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct View {
    /// [`FORMAT`].
    pub format: u32,
    /// Whether this is a plan or a run.
    pub source: Source,
    /// The script, as given on the command line.
    pub title: String,
    /// The time the frames span, s.
    pub duration_s: f64,
    /// The arm's shapes.
    pub robot: RobotShape,
    /// The table, when the scene declares one.
    pub table: Option<Table>,
    /// The scene's obstacles.
    pub obstacles: Vec<BoxShape>,
    /// The blocks, each with where it is over time.
    pub blocks: Vec<BlockTrack>,
    /// The arm's frames over time.
    pub frames: Frames,
    /// Whether the suction is on at the start, then each switch.
    pub suction: Suction,
    /// The plan's segments: one per statement, with its line and text.
    pub segments: Vec<SegmentInfo>,
    /// Findings of the check (and the run's fault) that happen at a time.
    pub findings: Vec<Finding>,
}

/// What the frames come from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Source {
    /// The planned trajectory, sampled at [`super::RATE_HZ`].
    Plan,
    /// The joints the arm (or the simulator) measured during a run.
    Run,
}

/// The arm as the collision check sees it.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RobotShape {
    /// The robot's name.
    pub name: String,
    /// How far the arm reaches from joint 2's axis, mm: sizes the view.
    pub reach_mm: f64,
    /// The collision model's link capsules.
    pub links: Vec<Capsule>,
}

/// A capsule: the segment from `a` to `b` in a frame, thickened by `radius`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Capsule {
    /// What it is: `forearm`, `suction cup`, `tool`.
    pub name: String,
    /// The frame it moves with: 0 the base, 1 to 6 the DH frames.
    pub frame: usize,
    /// One end of its axis in that frame, mm.
    pub a: [f64; 3],
    /// The other end, mm.
    pub b: [f64; 3],
    /// Radius, mm.
    pub radius: f64,
    /// A cylinder with flat ends (the base column) rather than a capsule.
    #[serde(skip_serializing_if = "std::ops::Not::not")]
    pub flat: bool,
}

/// The table: the half-space below `z`, drawn as a square.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Table {
    /// Height of its top, mm.
    pub z: f64,
    /// Half the side of the square drawn, mm (the table itself has no edge in the check).
    pub half_size: f64,
}

/// An axis-aligned box of the scene.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct BoxShape {
    /// Its name.
    pub name: String,
    /// Centre, mm.
    pub centre: [f64; 3],
    /// Full extents, mm.
    pub size: [f64; 3],
}

/// A block and where it is over time.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct BlockTrack {
    /// Its name.
    pub name: String,
    /// Full extents, mm; its pose is that of its bottom-face centre.
    pub size: [f64; 3],
    /// From each time on, until the next: standing at a pose, or held by the cup.
    pub states: Vec<BlockSpan>,
}

/// Where a block is from `t` on.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct BlockSpan {
    /// From when, s.
    pub t: f64,
    /// Whether the cup holds it.
    pub held: bool,
    /// Its bottom-face pose: in the base frame when standing, in the flange frame (DH frame 6)
    /// while held, so that it moves with the flange.
    pub pose: [f64; POSE_LEN],
}

/// The arm's frames at a fixed rate (a plan) or at the run's setpoints.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Frames {
    /// [`POSES_PER_FRAME`].
    pub poses_per_frame: usize,
    /// The time of each frame, s, increasing.
    pub t: Vec<f64>,
    /// Per frame, [`POSES_PER_FRAME`] poses of [`POSE_LEN`] numbers, one flat list.
    pub poses: Vec<f64>,
}

/// The suction over time.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Suction {
    /// On at the start.
    pub start: bool,
    /// Each switch: its time, and on or off.
    pub switches: Vec<(f64, bool)>,
}

/// A segment of the plan: one statement's part of it.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SegmentInfo {
    /// Start, s.
    pub start: f64,
    /// End, s.
    pub end: f64,
    /// `moveJ`, `moveL`, `wait`, `suction`, `log`.
    pub kind: String,
    /// The statement's file, as the script names it.
    pub file: String,
    /// Its line.
    pub line: usize,
    /// Its first line of text.
    pub statement: String,
    /// The line of the outermost call it came through, if any.
    pub called_from: Option<usize>,
    /// Where the tool point is at its start, mm: a boundary on the drawn path.
    pub tool_start: [f64; 3],
    /// The stick from the flange to a `tool` point, when the segment has one.
    pub stick: Option<Capsule>,
}

/// A finding placed in time and space.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Finding {
    /// When, s.
    pub t: f64,
    /// `error` or `warning`.
    pub severity: String,
    /// `arm::collision`, or `run` for the fault that stopped a run.
    pub code: String,
    /// What it says.
    pub message: String,
    /// The statement's line (0 if none).
    pub line: usize,
    /// Where, mm: on the part that hits, or the tool point.
    pub place: [f64; 3],
    /// The part of the arm it is about, when one is named.
    pub part: Option<String>,
}

/// Rounds to `1 / scale` (`scale` a power of ten). Dividing by the scale, rather than
/// multiplying by the step, gives the double nearest the decimal, which JSON then writes short:
/// `123.46`, not `123.46000000000001`.
fn round(value: f64, scale: f64) -> f64 {
    let r = (value * scale).round() / scale;
    // No `-0` in the data.
    if r == 0.0 { 0.0 } else { r }
}

/// A time in the data, s (to the microsecond).
pub fn time(t: f64) -> f64 {
    round(t, 1e6)
}

/// A length in the data, mm (to 0.01 mm).
pub fn mm(v: f64) -> f64 {
    round(v, 100.0)
}

/// A point in the data, mm.
pub fn point(v: &Vector3<f64>) -> [f64; 3] {
    [mm(v.x), mm(v.y), mm(v.z)]
}

/// A pose in the data: position to 0.01 mm, quaternion to 1e-5, its scalar part not negative.
pub fn pose(p: &Isometry3<f64>) -> [f64; POSE_LEN] {
    let t = p.translation.vector;
    let q = p.rotation.quaternion();
    let sign = if q.w < 0.0 { -1.0 } else { 1.0 };
    let unit = |v: f64| round(sign * v, 1e5);
    [
        mm(t.x),
        mm(t.y),
        mm(t.z),
        unit(q.i),
        unit(q.j),
        unit(q.k),
        unit(q.w),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Translation3, UnitQuaternion};

    #[test]
    #[allow(clippy::float_cmp)] // rounded values are exact decimals, as the page reads them
    fn poses_are_rounded_and_keep_their_rotation() {
        let rotation = UnitQuaternion::from_euler_angles(0.3, -1.2, 2.9);
        let p = Isometry3::from_parts(Translation3::new(123.456_78, -0.001, 9.999), rotation);
        let [x, y, z, qx, qy, qz, qw] = pose(&p);
        assert_eq!([x, y, z], [123.46, 0.0, 10.0]);
        assert!(qw >= 0.0);
        let back = UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(qw, qx, qy, qz));
        assert!(
            back.angle_to(&rotation) < 3e-5,
            "{}",
            back.angle_to(&rotation)
        );
        assert_eq!(time(0.060_000_000_000_001), 0.06);
        // Written short.
        let json = serde_json::to_string(&pose(&p)).unwrap_or_default();
        assert!(json.starts_with("[123.46,0.0,10.0,"), "{json}");
        assert!(json.len() < 3 + 7 * 9, "{json}");
    }
}

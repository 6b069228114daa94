//! The trajectory sampled at a fixed rate: the rows of `arm plan --csv` and the points of its
//! plot.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::Path;

use nalgebra::Isometry3;

use super::check::FileResult;
use super::output::tidy;
use crate::geometry::{euler_xyz, rad_to_deg};
use crate::lang::mission::InstructionKind;
use crate::plan::trajectory::{EventKind, Trajectory};
use crate::robot::{DOF, Robot};

/// The CSV header: a contract other tools read by name.
pub(crate) const HEADER: &str = "t,q1,q2,q3,q4,q5,q6,qd1,qd2,qd3,qd4,qd5,qd6,\
qdd1,qdd2,qdd3,qdd4,qdd5,qdd6,x,y,z,rx,ry,rz,suction,line";

/// One sample, in the units of the CSV file.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Row {
    /// Time, s.
    pub(crate) t: f64,
    /// Joint positions, deg.
    pub(crate) q: [f64; DOF],
    /// Joint velocities, deg/s.
    pub(crate) qd: [f64; DOF],
    /// Joint accelerations, deg/s^2.
    pub(crate) qdd: [f64; DOF],
    /// Tool point, mm.
    pub(crate) position: [f64; 3],
    /// Tool orientation, XY'Z' Euler angles, deg.
    pub(crate) euler: [f64; 3],
    /// Whether the suction is on.
    pub(crate) suction: bool,
    /// Source line of the statement being executed.
    pub(crate) line: usize,
}

/// The sample times at `rate` Hz: `k / rate` up to the duration, and the end itself unless it
/// is within the CSV's 1 µs resolution of the last of those (two rows never show one time).
pub(crate) fn times(duration: f64, rate: f64) -> impl Iterator<Item = f64> {
    let steps = (duration * rate + 1e-9).floor().max(0.0) as usize;
    let last_on_grid = steps as f64 / rate;
    let end = (duration - last_on_grid >= 1e-6).then_some(duration);
    (0..=steps).map(move |k| k as f64 / rate).chain(end)
}

/// The tool in use during each segment: that of the motion, or of the last motion before it.
fn tools(trajectory: &Trajectory, result: &FileResult, robot: &Robot) -> Vec<Isometry3<f64>> {
    let mut tool = *robot.tool();
    trajectory
        .segments
        .iter()
        .map(|seg| {
            if let Some(InstructionKind::Move(mv)) = result
                .mission
                .instructions
                .get(seg.instruction)
                .map(|i| &i.kind)
            {
                tool = mv.tool;
            }
            tool
        })
        .collect()
}

/// The trajectory sampled at `rate` Hz.
pub(crate) fn rows<'a>(
    trajectory: &'a Trajectory,
    result: &'a FileResult,
    robot: &'a Robot,
    rate: f64,
) -> impl Iterator<Item = Row> + 'a {
    let tools = tools(trajectory, result, robot);
    let lines: Vec<usize> = trajectory
        .segments
        .iter()
        .map(|seg| {
            result
                .mission
                .instructions
                .get(seg.instruction)
                .map_or(0, |i| super::plan::line_of(result, i.span))
        })
        .collect();
    // Times only increase: follow the events along instead of searching them for every row.
    let mut next_event = 0;
    let mut suction = false;
    times(trajectory.duration(), rate).map(move |t| {
        while let Some(e) = trajectory.events.get(next_event).filter(|e| e.time <= t) {
            if let EventKind::Suction(on) = e.kind {
                suction = on;
            }
            next_event += 1;
        }
        let sample = trajectory.sample(t);
        let state = sample.state;
        let tool = tools.get(sample.segment).copied().unwrap_or(*robot.tool());
        let pose = robot.flange(&state.q) * tool;
        let euler = euler_xyz(&pose.rotation);
        let p = pose.translation.vector;
        Row {
            t: sample.t,
            q: std::array::from_fn(|j| rad_to_deg(state.q[j])),
            qd: std::array::from_fn(|j| rad_to_deg(state.qd[j])),
            qdd: std::array::from_fn(|j| rad_to_deg(state.qdd[j])),
            position: [p.x, p.y, p.z],
            euler: [euler.rx, euler.ry, euler.rz].map(rad_to_deg),
            suction,
            line: lines.get(sample.segment).copied().unwrap_or(0),
        }
    })
}

/// Writes the samples at `rate` Hz to `path` as CSV.
pub(crate) fn write_csv(
    path: &Path,
    trajectory: &Trajectory,
    result: &FileResult,
    robot: &Robot,
    rate: f64,
) -> std::io::Result<()> {
    let mut out = BufWriter::new(File::create(path)?);
    writeln!(out, "{HEADER}")?;
    for row in rows(trajectory, result, robot, rate) {
        write!(out, "{}", number(row.t))?;
        for v in row.q.iter().chain(&row.qd).chain(&row.qdd) {
            write!(out, ",{}", number(*v))?;
        }
        for v in row.position.iter().chain(&row.euler) {
            write!(out, ",{}", number(*v))?;
        }
        writeln!(out, ",{},{}", u8::from(row.suction), row.line)?;
    }
    out.flush()
}

/// Six decimals, and never `-0.000000`.
fn number(value: f64) -> String {
    format!("{:.6}", tidy(value, 6))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sample_times_cover_the_whole_trajectory_once() {
        let t: Vec<f64> = times(0.0025, 1000.0).collect();
        assert_eq!(t, vec![0.0, 0.001, 0.002, 0.0025]);
        let t: Vec<f64> = times(0.003, 1000.0).collect();
        assert_eq!(t, vec![0.0, 0.001, 0.002, 0.003]);
        assert_eq!(times(0.0, 1000.0).collect::<Vec<_>>(), vec![0.0]);
        assert_eq!(times(2.0, 10.0).count(), 21);
        // An end within a microsecond of the grid is the grid's last row.
        assert_eq!(times(0.002_000_2, 1000.0).count(), 3);
        assert_eq!(times(2e-7, 1000.0).collect::<Vec<_>>(), vec![0.0]);
    }

    #[test]
    fn the_header_has_every_column_once() {
        let columns: Vec<&str> = HEADER.split(',').collect();
        assert_eq!(columns.len(), 1 + 3 * DOF + 6 + 2);
        assert_eq!(columns[0], "t");
        assert_eq!(columns[1], "q1");
        assert_eq!(columns[7], "qd1");
        assert_eq!(columns[13], "qdd1");
        assert_eq!(
            columns[19..],
            ["x", "y", "z", "rx", "ry", "rz", "suction", "line"]
        );
    }
}

//! The trajectory sampled at a fixed rate: the rows of `arm plan --csv` and the points of its
//! plot.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::Path;

use super::check::FileResult;
use super::output::tidy;
use crate::diagnostic::short;
use crate::geometry::{euler_xyz, rad_to_deg};
use crate::plan::trajectory::Trajectory;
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

/// The trajectory sampled at `rate` Hz (the core's fixed-period sampler), in the CSV's units.
pub(crate) fn rows<'a>(
    trajectory: &'a Trajectory,
    result: &'a FileResult,
    robot: &'a Robot,
    rate: f64,
) -> impl Iterator<Item = Row> + 'a {
    trajectory.ticks(1.0 / rate).map(move |tick| {
        let state = tick.state;
        let pose = robot.flange(&state.q) * tick.tool;
        let euler = euler_xyz(&pose.rotation);
        let p = pose.translation.vector;
        Row {
            t: tick.t,
            q: std::array::from_fn(|j| rad_to_deg(state.q[j])),
            qd: std::array::from_fn(|j| rad_to_deg(state.qd[j])),
            qdd: std::array::from_fn(|j| rad_to_deg(state.qdd[j])),
            position: [p.x, p.y, p.z],
            euler: [euler.rx, euler.ry, euler.rz].map(rad_to_deg),
            suction: tick.suction,
            line: tick.segment.map_or(0, |k| result.segment_line(k)),
        }
    })
}

/// The most rows `arm plan --csv` writes (about 1 GB of CSV): a plan that would need more at
/// its `--rate` is refused before anything is written.
pub(crate) const MAX_ROWS: usize = 4_000_000;

/// Whether the samples of `trajectory` at `rate` Hz fit in [`MAX_ROWS`]; if not, why, in words
/// that say which rate would fit.
pub(crate) fn fits(trajectory: &Trajectory, rate: f64) -> Result<(), String> {
    let rows = trajectory.ticks(1.0 / rate).len();
    if rows <= MAX_ROWS {
        return Ok(());
    }
    let duration = trajectory.duration();
    // The highest rate that fits, rounded down to two significant digits.
    let most = (MAX_ROWS - 1) as f64 / duration.max(1e-9);
    let scale = 10f64.powf(most.log10().floor() - 1.0);
    let fitting = (most / scale).floor() * scale;
    Err(format!(
        "the plan lasts {} s, so {rows} rows at {} Hz; at most {MAX_ROWS} rows (about 1 GB) are \
         written: give `--rate {}` or less",
        short(duration),
        short(rate),
        short(fitting),
    ))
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

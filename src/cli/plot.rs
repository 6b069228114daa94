//! `arm plan --plot OUT.svg`: per joint, position, velocity and acceleration over time, the
//! arm's limits as dashed lines, and the segment boundaries as faint verticals.

use std::path::Path;

use plotters::prelude::*;

use super::Failure;
use super::check::FileResult;
use super::samples::{Row, rows};
use crate::geometry::rad_to_deg;
use crate::plan::trajectory::Trajectory;
use crate::robot::{DOF, Robot};

/// Points per curve: dense enough to show every phase of an S-curve on a page.
const POINTS: f64 = 3000.0;

/// Picture size, px.
const SIZE: (u32, u32) = (1600, 1800);

/// The three quantities plotted per joint.
#[derive(Clone, Copy)]
enum Quantity {
    Position,
    Velocity,
    Acceleration,
}

impl Quantity {
    const ALL: [Quantity; 3] = [
        Quantity::Position,
        Quantity::Velocity,
        Quantity::Acceleration,
    ];

    fn title(self) -> &'static str {
        match self {
            Quantity::Position => "position (deg)",
            Quantity::Velocity => "velocity (deg/s)",
            Quantity::Acceleration => "acceleration (deg/s²)",
        }
    }

    fn value(self, row: &Row, joint: usize) -> f64 {
        match self {
            Quantity::Position => row.q[joint],
            Quantity::Velocity => row.qd[joint],
            Quantity::Acceleration => row.qdd[joint],
        }
    }

    fn colour(self) -> RGBColor {
        match self {
            Quantity::Position => RGBColor(31, 119, 180),
            Quantity::Velocity => RGBColor(44, 160, 44),
            Quantity::Acceleration => RGBColor(255, 127, 14),
        }
    }

    /// The arm's limits of this quantity for `joint`, deg units: (low, high).
    fn limits(self, robot: &Robot, joint: usize) -> (f64, f64) {
        let l = &robot.limits()[joint];
        match self {
            Quantity::Position => (rad_to_deg(l.min), rad_to_deg(l.max)),
            Quantity::Velocity => (-rad_to_deg(l.max_velocity), rad_to_deg(l.max_velocity)),
            Quantity::Acceleration => (
                -rad_to_deg(l.max_acceleration),
                rad_to_deg(l.max_acceleration),
            ),
        }
    }
}

/// A usage error unless `path` names an SVG file: the pictures (`arm plan --plot`,
/// `arm reach --plot`) are drawn as SVG, and a `.png` holding SVG opens nowhere.
pub(crate) fn check_svg_name(path: &Path) -> Result<(), Failure> {
    if path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("svg"))
    {
        Ok(())
    } else {
        eprintln!(
            "error: --plot {}: the picture is written as SVG; name the file `.svg`",
            path.display()
        );
        Err(Failure::Usage)
    }
}

/// Draws the plot and writes it to `path`.
pub(crate) fn write_svg(
    path: &Path,
    trajectory: &Trajectory,
    result: &FileResult,
    robot: &Robot,
) -> std::io::Result<()> {
    // Named after the script, not the picture.
    let title = format!("{}: {:.2} s", result.path.display(), trajectory.duration());
    let svg = draw(trajectory, result, robot, &title).map_err(std::io::Error::other)?;
    std::fs::write(path, svg)
}

/// The SVG text of the plot.
pub(crate) fn draw(
    trajectory: &Trajectory,
    result: &FileResult,
    robot: &Robot,
    title: &str,
) -> Result<String, String> {
    let duration = trajectory.duration();
    let rate = POINTS / duration.max(1e-3);
    let samples: Vec<Row> = rows(trajectory, result, robot, rate).collect();
    let boundaries: Vec<f64> = trajectory
        .segments
        .iter()
        .filter(|s| s.duration > 0.0 && s.start > 0.0)
        .map(|s| s.start)
        .collect();
    let x_end = duration.max(1e-3);
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, SIZE).into_drawing_area();
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        let root = root
            .titled(title, ("sans-serif", 24))
            .map_err(|e| e.to_string())?;
        let cells = root.split_evenly((DOF, Quantity::ALL.len()));
        for (index, cell) in cells.iter().enumerate() {
            let joint = index / Quantity::ALL.len();
            let quantity = Quantity::ALL[index % Quantity::ALL.len()];
            let (low, high) = quantity.limits(robot, joint);
            let pad = 0.08 * (high - low);
            // The bottom row says what its axis is: the time, for every chart above it too.
            let bottom = joint + 1 == DOF;
            let mut chart = ChartBuilder::on(cell)
                .caption(
                    format!("joint {} {}", joint + 1, quantity.title()),
                    ("sans-serif", 15),
                )
                .margin(6)
                .x_label_area_size(if bottom { 36 } else { 22 })
                .y_label_area_size(48)
                .build_cartesian_2d(0.0..x_end, (low - pad)..(high + pad))
                .map_err(|e| e.to_string())?;
            chart
                .configure_mesh()
                .x_desc(if bottom { "time (s)" } else { "" })
                .disable_x_mesh()
                .y_max_light_lines(1)
                .x_labels(6)
                .y_labels(5)
                .label_style(("sans-serif", 11))
                .draw()
                .map_err(|e| e.to_string())?;
            let faint = BLACK.mix(0.12);
            for &t in &boundaries {
                chart
                    .draw_series(LineSeries::new([(t, low - pad), (t, high + pad)], faint))
                    .map_err(|e| e.to_string())?;
            }
            for limit in [low, high] {
                chart
                    .draw_series(DashedLineSeries::new(
                        [(0.0, limit), (x_end, limit)],
                        6,
                        4,
                        RED.stroke_width(1),
                    ))
                    .map_err(|e| e.to_string())?;
            }
            let curve = samples.iter().map(|r| (r.t, quantity.value(r, joint)));
            chart
                .draw_series(LineSeries::new(curve, quantity.colour().stroke_width(1)))
                .map_err(|e| e.to_string())?;
        }
        root.present().map_err(|e| e.to_string())?;
    }
    Ok(svg)
}

//! `arm reach`: where the tool can be with one orientation. A top view at one height and a
//! side view through the base, each a grid of what the arm can do at every cell (the grid is
//! `Robot::reach_grid`, pure); a summary in words, the grid as JSON, or a picture
//! (`reach_plot.rs`) with the table and a script's scene.

use std::fmt::Write as _;
use std::path::PathBuf;

use clap::Args;
use serde_json::json;

use super::output::{OutputFormat, compact, print, print_json};
use super::{Failure, finite_number};
use crate::geometry::{deg, rotation_from_euler_xyz};
use crate::lang::mission::Scene;
use crate::robot::{GridPlane, Reach, Robot};

/// The default orientation: the suction cup pointing straight down, turned as the lab task
/// holds it (`p(370, -90, 115, 180, 0, -90)` in `scripts/lab5_stack.arm`), X-Y'-Z' degrees.
pub(crate) const CUP_DOWN_DEG: [f64; 3] = [180.0, 0.0, -90.0];

/// The default height of the top view: the lab task's carrying height (its points A and B), mm.
const LAB_CARRY_HEIGHT_MM: f64 = 115.0;

/// The grid spacing allowed, mm: finer is slow (a grid of 1 mm takes seconds), coarser shows
/// nothing.
const STEP_RANGE_MM: (f64, f64) = (1.0, 50.0);

/// Arguments of `arm reach`.
#[derive(Debug, Args)]
pub(crate) struct ReachArgs {
    /// The tool's orientation, X-Y'-Z' degrees (default: the cup pointing down as the lab task
    /// holds it, 180 0 -90).
    #[arg(
        long,
        num_args = 3,
        value_names = ["RX", "RY", "RZ"],
        value_parser = finite_number,
        allow_negative_numbers = true
    )]
    orientation: Option<Vec<f64>>,
    /// Height of the top view, mm (default: 115, the lab task's carrying height).
    #[arg(long, value_name = "MM", value_parser = finite_number, allow_negative_numbers = true)]
    z: Option<f64>,
    /// Distance between grid points, mm (1 to 50).
    #[arg(long, value_name = "MM", default_value_t = 5.0, value_parser = step_mm)]
    step: f64,
    /// Draw the two views as an SVG picture here.
    #[arg(long, value_name = "OUT.svg")]
    plot: Option<PathBuf>,
    /// Draw the scene (table, obstacles, blocks) of this script too.
    #[arg(long, value_name = "FILE.arm")]
    scene: Option<PathBuf>,
    #[command(flatten)]
    output: OutputFormat,
}

/// Parses `--step`: a finite number of mm within [`STEP_RANGE_MM`].
fn step_mm(text: &str) -> Result<f64, String> {
    let v = finite_number(text)?;
    let (low, high) = STEP_RANGE_MM;
    if (low..=high).contains(&v) {
        Ok(v)
    } else {
        Err(format!(
            "must be between {} and {} mm",
            compact(low, 1),
            compact(high, 1)
        ))
    }
}

/// One view: its plane and what the arm can do at every cell, row 0 first.
pub(crate) struct View {
    /// The plane.
    pub(crate) plane: GridPlane,
    /// The cells, `rows` rows of `columns`.
    pub(crate) cells: Vec<Reach>,
}

impl View {
    /// The cell at `(column, row)`.
    pub(crate) fn cell(&self, column: usize, row: usize) -> Reach {
        self.cells
            .get(row * self.plane.columns + column)
            .copied()
            .unwrap_or(Reach::OutOfReach)
    }
}

/// What `arm reach` computed: the orientation, both views and the scene drawn with them.
pub(crate) struct ReachMap {
    /// The orientation, degrees.
    pub(crate) orientation_deg: [f64; 3],
    /// Height of the top view, mm.
    pub(crate) z: f64,
    /// The top view at `z`.
    pub(crate) top: View,
    /// The side view, in the plane y = 0.
    pub(crate) side: View,
    /// The scene given, or none.
    pub(crate) scene: Scene,
    /// Whether a scene file was given (a scene may be empty).
    pub(crate) scene_given: bool,
}

/// `arm reach`.
pub(crate) fn run(args: &ReachArgs) -> Result<(), Failure> {
    if let Some(path) = &args.plot {
        super::plot::check_svg_name(path)?;
    }
    let robot = Robot::zju1();
    let orientation_deg = match args.orientation.as_deref() {
        Some(&[rx, ry, rz]) => [rx, ry, rz],
        _ => CUP_DOWN_DEG,
    };
    let scene = match &args.scene {
        Some(path) => super::sim::load_scene(path, &robot)?,
        None => Scene::default(),
    };
    let z = args.z.unwrap_or(LAB_CARRY_HEIGHT_MM);
    let map = compute(
        &robot,
        orientation_deg,
        z,
        args.step,
        scene,
        args.scene.is_some(),
    );
    if let Some(path) = &args.plot {
        let svg = super::reach_plot::draw(&map, &robot).map_err(|e| {
            eprintln!("error: cannot draw the picture: {e}");
            Failure::Usage
        })?;
        std::fs::write(path, svg).map_err(|e| {
            eprintln!(
                "error: cannot write {}: {}",
                path.display(),
                super::io_reason(&e)
            );
            Failure::Usage
        })?;
    }
    if args.output.json() {
        return print_json(&to_json(&map));
    }
    let mut text = summary(&map);
    if let Some(path) = &args.plot {
        let _ = writeln!(text, "picture: {}", path.display());
    }
    print(&text)
}

/// Both views for one orientation (degrees), top view at `z`, cells `step` apart.
pub(crate) fn compute(
    robot: &Robot,
    orientation_deg: [f64; 3],
    z: f64,
    step: f64,
    scene: Scene,
    scene_given: bool,
) -> ReachMap {
    let [rx, ry, rz] = orientation_deg;
    let rotation = rotation_from_euler_xyz(deg(rx), deg(ry), deg(rz));
    let ball = robot.reach_ball();
    let view = |plane: GridPlane| View {
        cells: robot.reach_grid(&rotation, &plane),
        plane,
    };
    ReachMap {
        orientation_deg,
        z,
        top: view(GridPlane::top(&ball, z, step)),
        side: view(GridPlane::side(&ball, step)),
        scene,
        scene_given,
    }
}

/// How one kind of cell spreads over a view: its count and the range of a coordinate.
struct Spread {
    cells: usize,
    low: f64,
    high: f64,
}

/// One line of the summary: where `kind` is (`span` words its range), or nowhere.
fn list(
    text: &mut String,
    width: usize,
    kind: Reach,
    s: &Spread,
    span: impl Fn(String, String) -> String,
) {
    let place = if s.cells == 0 {
        "nowhere".to_string()
    } else {
        let range = span(compact(s.low, 0), compact(s.high, 0));
        format!("{range} ({} cells)", s.cells)
    };
    let _ = writeln!(text, "  {:<width$}  {place}", kind.words());
}

/// The spread of `kind` over `view`, measuring each cell by `measure`.
fn spread(view: &View, kind: Reach, measure: impl Fn(&nalgebra::Vector3<f64>) -> f64) -> Spread {
    let mut s = Spread {
        cells: 0,
        low: f64::INFINITY,
        high: f64::NEG_INFINITY,
    };
    for row in 0..view.plane.rows {
        for column in 0..view.plane.columns {
            if view.cell(column, row) == kind {
                let m = measure(&view.plane.at(column, row));
                s.cells += 1;
                s.low = s.low.min(m);
                s.high = s.high.max(m);
            }
        }
    }
    s
}

/// Distance of a cell from joint 1's axis, mm.
fn radius(p: &nalgebra::Vector3<f64>) -> f64 {
    p.x.hypot(p.y)
}

/// The kinds a summary lists, in its order.
const LISTED: [Reach; 3] = [Reach::Facing, Reach::ReachingBack, Reach::BeyondLimits];

/// The summary in words: per view and kind of cell, how many and how far out.
fn summary(map: &ReachMap) -> String {
    let [rx, ry, rz] = map.orientation_deg.map(|v| compact(v, 3));
    let mut text = String::new();
    let _ = writeln!(
        text,
        "tool orientation ({rx}, {ry}, {rz}) deg, grid {} mm",
        compact(map.top.plane.step, 3)
    );
    let width = LISTED.iter().map(|k| k.words().len()).max().unwrap_or(0);
    let _ = writeln!(text, "top view at z = {} mm:", compact(map.z, 3));
    for kind in LISTED {
        let s = spread(&map.top, kind, radius);
        list(&mut text, width, kind, &s, |low, high| {
            format!("{low} to {high} mm from joint 1's axis")
        });
    }
    let _ = writeln!(text, "side view in the plane y = 0:");
    for kind in LISTED {
        let s = spread(&map.side, kind, |p| p.z);
        list(&mut text, width, kind, &s, |low, high| {
            format!("z from {low} to {high} mm")
        });
    }
    text
}

/// The JSON key of a kind of cell.
fn key(kind: Reach) -> &'static str {
    match kind {
        Reach::OutOfReach => "out_of_reach",
        Reach::BeyondLimits => "beyond_limits",
        Reach::ReachingBack => "reaching_back",
        Reach::Facing => "facing",
    }
}

/// One view as JSON: where its cells are, the cells as rows of codes, and per kind the count
/// and range of `measure` (`measure_key`).
fn view_json(
    view: &View,
    fixed: (&str, f64),
    axes: (&str, &str),
    measure: (&str, fn(&nalgebra::Vector3<f64>) -> f64),
) -> serde_json::Value {
    let plane = &view.plane;
    let rows: Vec<Vec<u8>> = (0..plane.rows)
        .map(|row| {
            (0..plane.columns)
                .map(|column| view.cell(column, row).code())
                .collect()
        })
        .collect();
    let mut kinds = serde_json::Map::new();
    for kind in Reach::ALL {
        let s = spread(view, kind, measure.1);
        let range = if s.cells == 0 {
            serde_json::Value::Null
        } else {
            json!([s.low, s.high])
        };
        kinds.insert(
            key(kind).to_string(),
            json!({"cells": s.cells, measure.0: range}),
        );
    }
    let origin = |axis: &nalgebra::Vector3<f64>| plane.origin.dot(axis);
    let mut out = serde_json::Map::new();
    out.insert(format!("{}_mm", fixed.0), json!(fixed.1));
    out.insert(format!("{}0_mm", axes.0), json!(origin(&plane.across)));
    out.insert(format!("{}0_mm", axes.1), json!(origin(&plane.up)));
    out.insert("columns".to_string(), json!(plane.columns));
    out.insert("rows".to_string(), json!(plane.rows));
    out.insert("kinds".to_string(), serde_json::Value::Object(kinds));
    out.insert("cells".to_string(), json!(rows));
    serde_json::Value::Object(out)
}

/// The JSON of `arm reach --json` (its fields are listed in `docs/language.md`).
fn to_json(map: &ReachMap) -> serde_json::Value {
    let legend: Vec<&str> = Reach::ALL.iter().map(|k| k.words()).collect();
    json!({
        "orientation_deg": map.orientation_deg,
        "step_mm": map.top.plane.step,
        "legend": legend,
        "top": view_json(&map.top, ("z", map.z), ("x", "y"), ("radius_mm", radius)),
        "side": view_json(&map.side, ("y", 0.0), ("x", "z"), ("z_mm", |p| p.z)),
    })
}

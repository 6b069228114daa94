//! `arm reach --plot OUT.svg`: the top view and the side view of where the tool can be, side by
//! side and to one scale, with the arm's base, the table and the scene drawn on them.

use plotters::coord::Shift;
use plotters::prelude::*;

use super::reach::{ReachMap, View};
use crate::lang::mission::Scene;
use crate::robot::{Reach, Robot};

/// Picture size, px.
const SIZE: (u32, u32) = (1500, 860);

/// The colour of a kind of cell (none: out of reach stays white).
fn colour(kind: Reach) -> Option<RGBColor> {
    match kind {
        Reach::OutOfReach => None,
        Reach::BeyondLimits => Some(RGBColor(222, 222, 222)),
        Reach::ReachingBack => Some(RGBColor(253, 190, 120)),
        Reach::Facing => Some(RGBColor(116, 196, 118)),
    }
}

/// Colour of the scene's outlines.
const SCENE: RGBColor = RGBColor(90, 60, 160);
/// Colour of the table.
const TABLE: RGBColor = RGBColor(150, 110, 70);

/// Which view a panel shows.
#[derive(Clone, Copy, PartialEq)]
enum Side {
    /// Looking down: x across, y up.
    Top,
    /// Looking along +y at the plane y = 0: x across, z up.
    Side,
}

/// The SVG text of the picture.
pub(crate) fn draw(map: &ReachMap, robot: &Robot) -> Result<String, String> {
    let [rx, ry, rz] = map.orientation_deg.map(|v| super::output::compact(v, 3));
    let title = format!("where the tool can be with orientation ({rx}, {ry}, {rz}) deg");
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, SIZE).into_drawing_area();
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        let root = root
            .titled(&title, ("sans-serif", 24))
            .map_err(|e| e.to_string())?;
        let (panels, legend) = root.split_vertically(SIZE.1 - 100);
        let (left, right) = panels.split_horizontally(SIZE.0 / 2);
        let table = map.scene.table.map(|(z, _)| z);
        let top_caption = format!(
            "top view at z = {} mm{}",
            super::output::compact(map.z, 3),
            match table {
                Some(z) if map.scene_given => {
                    format!(
                        " ({} mm above the table)",
                        super::output::compact(map.z - z, 3)
                    )
                }
                _ => String::new(),
            }
        );
        panel(&left, &map.top, Side::Top, &top_caption, map, robot)?;
        panel(
            &right,
            &map.side,
            Side::Side,
            "side view through the base, plane y = 0 (the scene seen from -y)",
            map,
            robot,
        )?;
        draw_legend(&legend, map)?;
        root.present().map_err(|e| e.to_string())?;
    }
    Ok(svg)
}

/// One view in its panel.
fn panel(
    area: &DrawingArea<SVGBackend<'_>, Shift>,
    view: &View,
    side: Side,
    caption: &str,
    map: &ReachMap,
    robot: &Robot,
) -> Result<(), String> {
    let plane = &view.plane;
    let half = 0.5 * plane.step;
    let start = |axis: &nalgebra::Vector3<f64>| plane.origin.dot(axis) - half;
    let (x0, y0) = (start(&plane.across), start(&plane.up));
    let x1 = x0 + plane.step * plane.columns as f64;
    let y1 = y0 + plane.step * plane.rows as f64;
    let mut chart = ChartBuilder::on(area)
        .caption(caption, ("sans-serif", 17))
        .margin(12)
        .x_label_area_size(34)
        .y_label_area_size(52)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(|e| e.to_string())?;
    let (x_name, y_name) = match side {
        Side::Top => ("x (mm)", "y (mm)"),
        Side::Side => ("x (mm)", "z (mm)"),
    };
    chart
        .configure_mesh()
        .x_desc(x_name)
        .y_desc(y_name)
        .x_labels(9)
        .y_labels(9)
        .x_label_formatter(&|v| format!("{v:.0}"))
        .y_label_formatter(&|v| format!("{v:.0}"))
        .light_line_style(WHITE.mix(0.0))
        .bold_line_style(BLACK.mix(0.08))
        .label_style(("sans-serif", 12))
        .draw()
        .map_err(|e| e.to_string())?;
    // Cells, one rectangle per run of equal cells along a row (a few thousand, not a hundred
    // thousand).
    let mut runs = Vec::new();
    for row in 0..plane.rows {
        let mut column = 0;
        while column < plane.columns {
            let kind = view.cell(column, row);
            let mut end = column;
            while end + 1 < plane.columns && view.cell(end + 1, row) == kind {
                end += 1;
            }
            if let Some(c) = colour(kind) {
                let ya = y0 + plane.step * row as f64;
                let xa = x0 + plane.step * column as f64;
                let xb = x0 + plane.step * (end + 1) as f64;
                runs.push(Rectangle::new(
                    [(xa, ya), (xb, ya + plane.step)],
                    c.filled(),
                ));
            }
            column = end + 1;
        }
    }
    chart.draw_series(runs).map_err(|e| e.to_string())?;
    draw_base(&mut chart, side, robot)?;
    draw_table(&mut chart, side, map, (x0, x1, y0))?;
    draw_scene(&mut chart, side, &map.scene, map.z)?;
    if side == Side::Side {
        // Where the top view cuts.
        chart
            .draw_series(DashedLineSeries::new(
                [(x0, map.z), (x1, map.z)],
                8,
                5,
                BLACK.mix(0.6).stroke_width(1),
            ))
            .map_err(|e| e.to_string())?;
        chart
            .draw_series([Text::new(
                format!("top view, z = {}", super::output::compact(map.z, 3)),
                (x0 + 10.0, map.z + 8.0),
                ("sans-serif", 12),
            )])
            .map_err(|e| e.to_string())?;
    }
    Ok(())
}

type Chart<'a, 'b> = ChartContext<
    'a,
    SVGBackend<'b>,
    Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
>;

/// The arm's base column (the first capsule of its collision model) and joint 1's axis.
fn draw_base(chart: &mut Chart<'_, '_>, side: Side, robot: &Robot) -> Result<(), String> {
    let style = BLACK.mix(0.7).stroke_width(2);
    if let Some(base) = robot.collision().links.first() {
        let r = base.radius;
        match side {
            Side::Top => {
                let circle: Vec<(f64, f64)> = (0..=64)
                    .map(|k| {
                        let a = std::f64::consts::TAU * f64::from(k) / 64.0;
                        (base.a[0] + r * a.cos(), base.a[1] + r * a.sin())
                    })
                    .collect();
                chart
                    .draw_series([PathElement::new(circle, style)])
                    .map_err(|e| e.to_string())?;
            }
            Side::Side => {
                // A capsule's round ends reach past its axis; a cylinder's flat ends do not.
                let cap = match base.kind {
                    crate::robot::LinkKind::Capsule => r,
                    crate::robot::LinkKind::Cylinder => 0.0,
                };
                let (low, high) = (
                    base.a[2].min(base.b[2]) - cap,
                    base.a[2].max(base.b[2]) + cap,
                );
                let low = low.max(0.0);
                chart
                    .draw_series([Rectangle::new(
                        [(base.a[0] - r, low), (base.a[0] + r, high)],
                        style,
                    )])
                    .map_err(|e| e.to_string())?;
            }
        }
    }
    Ok(())
}

/// The table: in the side view, a band below its surface (with no table declared, the plane
/// the arm stands on, z = 0, drawn as a line).
fn draw_table(
    chart: &mut Chart<'_, '_>,
    side: Side,
    map: &ReachMap,
    (x0, x1, bottom): (f64, f64, f64),
) -> Result<(), String> {
    if side == Side::Top {
        return Ok(());
    }
    if let Some((z, _)) = map.scene.table {
        let band_bottom = bottom.min(z);
        chart
            .draw_series([Rectangle::new(
                [(x0, band_bottom), (x1, z)],
                TABLE.mix(0.18).filled(),
            )])
            .map_err(|e| e.to_string())?;
        chart
            .draw_series([PathElement::new(
                vec![(x0, z), (x1, z)],
                TABLE.stroke_width(2),
            )])
            .map_err(|e| e.to_string())?;
        chart
            .draw_series([Text::new(
                format!("table, z = {}", super::output::compact(z, 3)),
                (x1 - 150.0, z - 20.0),
                ("sans-serif", 12).into_font().color(&TABLE),
            )])
            .map_err(|e| e.to_string())?;
    } else {
        chart
            .draw_series([PathElement::new(
                vec![(x0, 0.0), (x1, 0.0)],
                TABLE.stroke_width(1),
            )])
            .map_err(|e| e.to_string())?;
        chart
            .draw_series([Text::new(
                "z = 0: the plane the arm stands on (no table declared)",
                (x0 + 10.0, -20.0),
                ("sans-serif", 12).into_font().color(&TABLE),
            )])
            .map_err(|e| e.to_string())?;
    }
    Ok(())
}

/// A box of the scene as drawn: its name, its footprint's corners, its bottom and top.
struct SceneBox {
    name: String,
    corners: Vec<(f64, f64)>,
    heights: (f64, f64),
}

/// Obstacles and blocks: footprints in the top view (solid where the box spans the view's
/// height, dashed otherwise), outlines seen from the side in the side view.
fn draw_scene(chart: &mut Chart<'_, '_>, side: Side, scene: &Scene, z: f64) -> Result<(), String> {
    let mut boxes: Vec<SceneBox> = Vec::new();
    for o in &scene.obstacles {
        let (c, h) = (o.centre, o.size * 0.5);
        let corners = [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)]
            .map(|(sx, sy)| (c.x + sx * h.x, c.y + sy * h.y))
            .to_vec();
        boxes.push(SceneBox {
            name: o.name.clone(),
            corners,
            heights: (c.z - h.z, c.z + h.z),
        });
    }
    for b in &scene.blocks {
        let (h, p) = (b.size * 0.5, b.pose.translation.vector);
        let corners = [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)]
            .map(|(sx, sy)| {
                let q = b.pose * nalgebra::Point3::new(sx * h.x, sy * h.y, 0.0);
                (q.x, q.y)
            })
            .to_vec();
        boxes.push(SceneBox {
            name: b.name.clone(),
            corners,
            heights: (p.z, p.z + b.size.z),
        });
    }
    for SceneBox {
        name,
        corners,
        heights: (low, high),
    } in boxes
    {
        let outline: Vec<(f64, f64)> = match side {
            Side::Top => corners.clone(),
            Side::Side => {
                let (a, b) = corners
                    .iter()
                    .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), c| {
                        (a.min(c.0), b.max(c.0))
                    });
                vec![(a, low), (b, low), (b, high), (a, high)]
            }
        };
        let cut = side == Side::Side || (low..=high).contains(&z);
        let mut closed = outline.clone();
        if let Some(first) = outline.first() {
            closed.push(*first);
        }
        if cut {
            chart
                .draw_series([Polygon::new(outline.clone(), SCENE.mix(0.15).filled())])
                .map_err(|e| e.to_string())?;
            chart
                .draw_series([PathElement::new(closed, SCENE.stroke_width(2))])
                .map_err(|e| e.to_string())?;
        } else {
            chart
                .draw_series(DashedLineSeries::new(closed, 5, 4, SCENE.stroke_width(1)))
                .map_err(|e| e.to_string())?;
        }
        let (lx, ly) = outline
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(x, y), p| {
                (x.min(p.0), y.max(p.1))
            });
        chart
            .draw_series([Text::new(
                name,
                (lx, ly + 22.0),
                ("sans-serif", 12).into_font().color(&SCENE),
            )])
            .map_err(|e| e.to_string())?;
    }
    Ok(())
}

/// The colour key, and a line on what the scene outlines mean.
fn draw_legend(area: &DrawingArea<SVGBackend<'_>, Shift>, map: &ReachMap) -> Result<(), String> {
    let mut x = 70;
    for kind in [
        Reach::Facing,
        Reach::ReachingBack,
        Reach::BeyondLimits,
        Reach::OutOfReach,
    ] {
        let fill = colour(kind).unwrap_or(WHITE);
        area.draw(&Rectangle::new([(x, 20), (x + 22, 40)], fill.filled()))
            .map_err(|e| e.to_string())?;
        area.draw(&Rectangle::new([(x, 20), (x + 22, 40)], BLACK.mix(0.5)))
            .map_err(|e| e.to_string())?;
        area.draw(&Text::new(kind.words(), (x + 30, 25), ("sans-serif", 15)))
            .map_err(|e| e.to_string())?;
        x += 36 + 8 * i32::try_from(kind.words().len()).unwrap_or(40);
    }
    let note = if map.scene_given {
        "scene: obstacles and blocks outlined (top view: solid where they span its height, dashed \
         below or above it); reach is of the tool point, collisions are not drawn"
    } else {
        "reach is of the tool point (the suction-cup tip) within the joint limits; collisions are \
         not drawn (give --scene FILE.arm to see a scene)"
    };
    area.draw(&Text::new(note, (70, 60), ("sans-serif", 14)))
        .map_err(|e| e.to_string())?;
    Ok(())
}

//! `trace.png`: a top view of one run — table, basket, the scan's descents, the pad
//! rectangles that fired, the probe sweeps and their contacts, p1/p2 with their rays, the
//! estimated centres against the true ones, the grasp attempts and where each object ended.

use std::path::Path;

use nalgebra::{Point2, Vector2};
use plotters::prelude::*;

use blindgrasp_method::Event;
use blindgrasp_model::geometry::Cell;

use crate::run::RunResult;

use crate::font::FAMILY as FONT_FAMILY;

#[derive(Debug, thiserror::Error)]
#[error("trace {path}: {message}")]
pub struct TraceError {
    path: String,
    message: String,
}

/// Metres on the table → pixels: x right, y away from the robot drawn upwards.
const VIEW_X: (f64, f64) = (-0.55, 1.1);
const VIEW_Y: (f64, f64) = (-0.25, 1.3);
const SIZE: (u32, u32) = (900, 850);

pub fn draw_trace(result: &RunResult, cell: &Cell, path: &Path) -> Result<(), TraceError> {
    let error = |message: String| TraceError {
        path: path.display().to_string(),
        message,
    };
    if !crate::font::register() {
        return Err(error("the embedded font does not load".into()));
    }
    let root = BitMapBackend::new(path, SIZE).into_drawing_area();
    draw(result, cell, &root).map_err(|e| error(e.to_string()))?;
    root.present().map_err(|e| error(e.to_string()))
}

type Area<'a> = DrawingArea<BitMapBackend<'a>, plotters::coord::Shift>;

fn draw(result: &RunResult, cell: &Cell, root: &Area) -> Result<(), Box<dyn std::error::Error>> {
    root.fill(&WHITE)?;
    let title = format!(
        "{:?} method, seed {}: {} of {} in the basket, {:.0} s simulated",
        result.method,
        result.seed,
        result.objects_in_basket,
        result.objects_total,
        result.sim_time_s
    );
    let mut chart = ChartBuilder::on(root)
        .caption(title, (FONT_FAMILY, 20))
        .margin(12)
        .x_label_area_size(30)
        .y_label_area_size(40)
        .build_cartesian_2d(VIEW_X.0..VIEW_X.1, VIEW_Y.0..VIEW_Y.1)?;
    chart
        .configure_mesh()
        .x_desc("x (m)")
        .y_desc("y (m)")
        .label_style((FONT_FAMILY, 12))
        .light_line_style(WHITE)
        .draw()?;

    let rect = |min: Point2<f64>, max: Point2<f64>| [(min.x, min.y), (max.x, max.y)];
    chart.draw_series([Rectangle::new(
        rect(cell.table.min, cell.table.max),
        RGBColor(235, 225, 205).filled(),
    )])?;
    chart.draw_series([Rectangle::new(
        rect(cell.basket.min, cell.basket.max),
        RGBColor(200, 200, 200).stroke_width(3),
    )])?;
    chart.draw_series([Circle::new((0.0, 0.0), 12, BLACK.filled())])?;

    let grey = RGBColor(150, 150, 150);
    let blue = RGBColor(40, 90, 200);
    let orange = RGBColor(230, 130, 20);
    let red = RGBColor(200, 30, 30);
    let green = RGBColor(20, 150, 60);
    for event in &result.timeline {
        match &event.event {
            Event::Descent { pan_rad, touched } => {
                let reach = 1.2;
                let end = (pan_rad.cos() * reach, pan_rad.sin() * reach);
                let colour = if *touched {
                    blue.mix(0.6)
                } else {
                    grey.mix(0.25)
                };
                chart.draw_series([PathElement::new(vec![(0.0, 0.0), end], colour)])?;
            }
            Event::SkinTouch { area, .. } => {
                let mut corners: Vec<(f64, f64)> =
                    area.corners().iter().map(|c| (c.x, c.y)).collect();
                corners.push(corners[0]);
                chart.draw_series([PathElement::new(corners, blue.stroke_width(2))])?;
            }
            Event::Sweep { sweep, contact, .. } => {
                chart.draw_series([PathElement::new(
                    vec![(sweep.start.x, sweep.start.y), (sweep.end.x, sweep.end.y)],
                    grey.mix(0.8),
                )])?;
                if let Some(p) = contact {
                    chart.draw_series([Circle::new((p.x, p.y), 4, orange.filled())])?;
                }
            }
            Event::CentreEstimate {
                p1,
                v1,
                p2,
                v2,
                centre,
                ..
            } => {
                for (p, v) in [(p1, v1), (p2, v2)] {
                    let far = p + v * 0.35;
                    chart.draw_series([PathElement::new(
                        vec![(p.x, p.y), (far.x, far.y)],
                        orange.stroke_width(2),
                    )])?;
                }
                chart.draw_series([Cross::new((centre.x, centre.y), 7, red.stroke_width(3))])?;
            }
            Event::GraspAttempt { pose, success, .. } => {
                let colour = if *success { green } else { red };
                arrow(&mut chart, pose.centre, pose.approach, colour)?;
            }
            _ => {}
        }
    }
    for object in &result.objects {
        chart.draw_series([Circle::new((object.x, object.y), 6, BLACK.stroke_width(2))])?;
        if let Some([x, y]) = object.true_centre_at_estimate {
            chart.draw_series([Circle::new((x, y), 5, green.stroke_width(2))])?;
        }
        let end = (object.final_x, object.final_y);
        let fate = if object.in_basket { green } else { red };
        chart.draw_series([TriangleMarker::new(end, 8, fate.filled())])?;
        chart.draw_series([Text::new(
            object.kind.clone(),
            (object.x + 0.03, object.y + 0.03),
            (FONT_FAMILY, 13),
        )])?;
    }
    legend(
        root,
        &[
            ("descents (touched: blue)", grey),
            ("pad rectangle that fired", blue),
            ("sweep, contact (dot), rays", orange),
            ("estimated centre (x)", red),
            ("true centre at the estimate (o)", green),
            ("grasp attempt: held / failed", green),
            ("where each object ended (triangle)", BLACK),
        ],
    )?;
    Ok(())
}

fn arrow(
    chart: &mut ChartContext<
        '_,
        BitMapBackend<'_>,
        Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
    >,
    at: Point2<f64>,
    direction: Vector2<f64>,
    colour: RGBColor,
) -> Result<(), Box<dyn std::error::Error>> {
    let tail = at - direction * 0.08;
    chart.draw_series([PathElement::new(
        vec![(tail.x, tail.y), (at.x, at.y)],
        colour.stroke_width(2),
    )])?;
    chart.draw_series([Circle::new((at.x, at.y), 3, colour.filled())])?;
    Ok(())
}

fn legend(root: &Area, entries: &[(&str, RGBColor)]) -> Result<(), Box<dyn std::error::Error>> {
    let (x0, y0) = (SIZE.0 as i32 - 290, SIZE.1 as i32 - 210);
    for (i, (label, colour)) in entries.iter().enumerate() {
        let y = y0 + 20 * i as i32;
        root.draw(&Rectangle::new(
            [(x0, y), (x0 + 14, y + 10)],
            colour.filled(),
        ))?;
        root.draw(&Text::new(
            label.to_string(),
            (x0 + 20, y - 2),
            (FONT_FAMILY, 13),
        ))?;
    }
    Ok(())
}

//! The paper's figures from a campaign's summary, as PNG and SVG: the position heatmap
//! (Fig. 5), the shape × rotation bubbles (Fig. 6), the pair matrix (Fig. 7) and the stacked
//! bars of the triples (Fig. 8). Success is colour (red 0 → green 1); time is circle size.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;

use blindgrasp_model::objects::ObjectKind;

use crate::judge::Cause;
use crate::protocol::{Experiment, Setting, settings};
use crate::summary::{ExperimentSummary, Group};

use crate::font::FAMILY as FONT_FAMILY;

#[derive(Debug, thiserror::Error)]
#[error("figure {path}: {message}")]
pub struct FigureError {
    path: String,
    message: String,
}

type DrawResult = Result<(), Box<dyn std::error::Error>>;

/// Success rate as a colour, red (0) through yellow to green (1).
fn success_colour(rate: f64) -> RGBColor {
    let r = rate.clamp(0.0, 1.0);
    let (red, green) = if r < 0.5 {
        (220.0, 60.0 + 2.0 * r * 160.0)
    } else {
        (220.0 - (r - 0.5) * 2.0 * 180.0, 220.0)
    };
    RGBColor(red as u8, green as u8, 60)
}

fn object_colour(kind: ObjectKind) -> RGBColor {
    match kind {
        ObjectKind::ChipsCan => RGBColor(200, 40, 40),
        ObjectKind::MustardBottle => RGBColor(230, 190, 30),
        ObjectKind::BleachCleanser => RGBColor(60, 120, 220),
        ObjectKind::WindexBottle => RGBColor(60, 180, 200),
        _ => RGBColor(150, 100, 50),
    }
}

fn short(kind: ObjectKind) -> &'static str {
    match kind {
        ObjectKind::ChipsCan => "can",
        ObjectKind::MustardBottle => "mustard",
        ObjectKind::BleachCleanser => "bleach",
        ObjectKind::WindexBottle => "windex",
        ObjectKind::WoodBlock => "block",
        other => other.name(),
    }
}

/// Two letters that tell the YCB objects apart under a narrow bar.
fn initials(kind: ObjectKind) -> String {
    let name = kind.name();
    name[..1].to_uppercase() + &name[1..2]
}

/// Circle radius in pixels for a group's mean run time: 8 to 30, the longest the largest.
fn bubble_sizes(groups: &[(Setting, &Group)]) -> impl Fn(&Group) -> i32 + use<> {
    let longest = groups
        .iter()
        .filter_map(|(_, g)| g.time_s.as_ref().map(|t| t.mean))
        .fold(1.0, f64::max);
    move |group| {
        let time = group.time_s.as_ref().map_or(0.0, |t| t.mean);
        (8.0 + 22.0 * time / longest) as i32
    }
}

/// Each setting of `experiment` with its group in the summary, if it ran.
fn with_groups(experiment: Experiment, summary: &ExperimentSummary) -> Vec<(Setting, &Group)> {
    settings(experiment)
        .into_iter()
        .filter_map(|s| summary.settings.get(&s.id).map(|g| (s, g)))
        .collect()
}

/// Draws every figure whose experiment is in `summary` into `dir`, as PNG and SVG; returns
/// the PNG files written.
pub fn draw_figures(
    summary: &BTreeMap<String, ExperimentSummary>,
    dir: &Path,
) -> Result<Vec<PathBuf>, FigureError> {
    if !crate::font::register() {
        return Err(FigureError {
            path: dir.display().to_string(),
            message: "the embedded font does not load".into(),
        });
    }
    let figures = [
        (Experiment::Position, "fig5_position", (760, 700)),
        (Experiment::Shape, "fig6_shape", (760, 520)),
        (Experiment::Pairs, "fig7_pairs", (640, 600)),
        (Experiment::Triples, "fig8_triples", (1100, 580)),
        (Experiment::Random, "random_tables", (640, 480)),
    ];
    let mut written = Vec::new();
    for (experiment, name, size) in figures {
        let Some(data) = summary.get(experiment.name()) else {
            continue;
        };
        let png_path = dir.join(format!("{name}.png"));
        let svg_path = dir.join(format!("{name}.svg"));
        let error = |path: &Path, e: Box<dyn std::error::Error>| FigureError {
            path: path.display().to_string(),
            message: e.to_string(),
        };
        {
            let root = BitMapBackend::new(&png_path, size).into_drawing_area();
            draw_one(experiment, data, &root).map_err(|e| error(&png_path, e))?;
            root.present().map_err(|e| error(&png_path, e.into()))?;
        }
        {
            let root = SVGBackend::new(&svg_path, size).into_drawing_area();
            draw_one(experiment, data, &root).map_err(|e| error(&svg_path, e))?;
            root.present().map_err(|e| error(&svg_path, e.into()))?;
        }
        written.push(png_path);
    }
    if summary
        .values()
        .any(|e| !e.overall.lost_by_cause.is_empty())
    {
        let png_path = dir.join("lost_by_cause.png");
        let failed = |e: &dyn std::fmt::Display| FigureError {
            path: png_path.display().to_string(),
            message: e.to_string(),
        };
        {
            let root = BitMapBackend::new(&png_path, (900, 420)).into_drawing_area();
            lost_by_cause(summary, &root).map_err(|e| failed(&e))?;
            root.present().map_err(|e| failed(&e))?;
        }
        written.push(png_path.clone());
    }
    Ok(written)
}

/// One colour per cause (a new cause does not compile without one).
fn cause_colour(cause: Cause) -> RGBColor {
    match cause {
        Cause::NeverTouched => RGBColor(120, 120, 120),
        Cause::TouchedNotLocalized => RGBColor(170, 170, 170),
        Cause::LocalizedOntoAnother => RGBColor(31, 119, 180),
        Cause::LocalizedOff => RGBColor(114, 170, 230),
        Cause::Unreachable => RGBColor(148, 103, 189),
        Cause::GraspsFailed => RGBColor(197, 176, 213),
        Cause::KnockedOverByItsOwnHandling => RGBColor(214, 39, 40),
        Cause::KnockedOverHandlingAnother => RGBColor(255, 127, 14),
        Cause::KnockedOverBySearch => RGBColor(255, 187, 120),
        Cause::KnockedOverDuringCarry => RGBColor(140, 86, 75),
        Cause::LostFromGripper => RGBColor(44, 160, 44),
        Cause::PushedOffTable => RGBColor(188, 189, 34),
        Cause::TimeLimit => RGBColor(23, 190, 207),
    }
}

/// Per experiment, the objects not placed as a share of all its objects, split by cause.
fn lost_by_cause<DB: DrawingBackend>(
    summary: &BTreeMap<String, ExperimentSummary>,
    root: &DrawingArea<DB, Shift>,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE)?;
    // Table I's rows are about time, and mix the baseline in.
    let rows: Vec<(&String, &ExperimentSummary)> = summary
        .iter()
        .filter(|(name, e)| e.overall.success.objects > 0 && name.as_str() != "table1")
        .collect();
    let worst = rows
        .iter()
        .map(|(_, e)| 1.0 - e.overall.success.rate)
        .fold(0.05, f64::max);
    let names: Vec<String> = rows.iter().map(|(name, _)| (*name).clone()).collect();
    let label = |y: &f64| {
        let row = y.round();
        match names.get(row as usize) {
            Some(name) if (y - row).abs() < 1e-6 && row >= 0.0 => name.clone(),
            _ => String::new(),
        }
    };
    let (chart_area, legend_area) = root.split_horizontally(560);
    let mut chart = ChartBuilder::on(&chart_area)
        .caption("Objects not placed, by first cause", (FONT_FAMILY, 18))
        .margin(12)
        .x_label_area_size(30)
        .y_label_area_size(70)
        .build_cartesian_2d(0.0..100.0 * worst, -0.5..rows.len() as f64 - 0.5)?;
    chart
        .configure_mesh()
        .x_desc("% of the experiment's objects")
        .y_labels(rows.len().max(1))
        .y_label_formatter(&label)
        .label_style((FONT_FAMILY, 13))
        .disable_y_mesh()
        .draw()?;
    for (row, (_, experiment)) in rows.iter().enumerate() {
        let objects = experiment.overall.success.objects as f64;
        let y = row as f64;
        let mut from = 0.0;
        for cause in Cause::ALL {
            let count = experiment
                .overall
                .lost_by_cause
                .get(&cause.name())
                .copied()
                .unwrap_or(0);
            let to = from + 100.0 * count as f64 / objects;
            if count > 0 {
                chart.draw_series([Rectangle::new(
                    [(from, y - 0.2), (to, y + 0.2)],
                    cause_colour(cause).filled(),
                )])?;
            }
            from = to;
        }
    }
    for (k, cause) in Cause::ALL.into_iter().enumerate() {
        let y = 30 + 26 * k as i32;
        legend_area.draw(&Rectangle::new(
            [(10, y), (24, y + 12)],
            cause_colour(cause).filled(),
        ))?;
        legend_area.draw(&Text::new(
            cause.name().replace('_', " "),
            (30, y - 1),
            (FONT_FAMILY, 13),
        ))?;
    }
    Ok(())
}

fn draw_one<DB: DrawingBackend>(
    experiment: Experiment,
    data: &ExperimentSummary,
    root: &DrawingArea<DB, Shift>,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    match experiment {
        Experiment::Position => position(data, root),
        Experiment::Shape => shape(data, root),
        Experiment::Pairs => pairs(data, root),
        Experiment::Triples => triples(data, root),
        Experiment::Random => random(data, root),
        Experiment::Table1 | Experiment::Real => Ok(()),
    }
}

fn position<DB: DrawingBackend>(
    data: &ExperimentSummary,
    root: &DrawingArea<DB, Shift>,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE)?;
    let caption = format!(
        "Fig. 5: chips can by position, success {:.1} %",
        100.0 * data.overall.success.rate
    );
    let mut chart = ChartBuilder::on(root)
        .caption(caption, (FONT_FAMILY, 20))
        .margin(15)
        .x_label_area_size(35)
        .y_label_area_size(45)
        .build_cartesian_2d(-0.32..0.32, 0.28..0.92)?;
    chart
        .configure_mesh()
        .x_desc("x (m)")
        .y_desc("y (m)")
        .label_style((FONT_FAMILY, 12))
        .disable_mesh()
        .draw()?;
    for (setting, group) in with_groups(Experiment::Position, data) {
        let (x, y) = (setting.objects[0].x_m, setting.objects[0].y_m);
        chart.draw_series([Rectangle::new(
            [(x - 0.02, y - 0.02), (x + 0.02, y + 0.02)],
            success_colour(group.success.rate).filled(),
        )])?;
    }
    Ok(())
}

fn shape<DB: DrawingBackend>(data: &ExperimentSummary, root: &DrawingArea<DB, Shift>) -> DrawResult
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE)?;
    let caption = format!(
        "Fig. 6: shape × rotation, success {:.1} % (size: mean time)",
        100.0 * data.overall.success.rate
    );
    let kinds = ObjectKind::YCB;
    let mut chart = ChartBuilder::on(root)
        .caption(caption, (FONT_FAMILY, 20))
        .margin(15)
        .x_label_area_size(35)
        .y_label_area_size(70)
        .build_cartesian_2d(-0.5..4.5, -112.5..112.5)?;
    chart
        .configure_mesh()
        .x_labels(5)
        .x_label_formatter(&|i: &f64| {
            kinds
                .get(i.round().max(0.0) as usize)
                .map_or(String::new(), |k| short(*k).to_string())
        })
        .y_desc("rotation (°)")
        .label_style((FONT_FAMILY, 12))
        .disable_mesh()
        .draw()?;
    let groups = with_groups(Experiment::Shape, data);
    let radius = bubble_sizes(&groups);
    for (setting, group) in groups {
        let placed = setting.objects[0];
        let column = kinds.iter().position(|k| *k == placed.kind).unwrap_or(0) as f64;
        chart.draw_series([Circle::new(
            (column, placed.yaw_deg),
            radius(group),
            success_colour(group.success.rate).filled(),
        )])?;
    }
    Ok(())
}

fn pairs<DB: DrawingBackend>(data: &ExperimentSummary, root: &DrawingArea<DB, Shift>) -> DrawResult
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE)?;
    let caption = format!(
        "Fig. 7: pairs (column met first), success {:.1} %",
        100.0 * data.overall.success.rate
    );
    let kinds = ObjectKind::YCB;
    let mut chart = ChartBuilder::on(root)
        .caption(caption, (FONT_FAMILY, 20))
        .margin(15)
        .x_label_area_size(35)
        .y_label_area_size(70)
        .build_cartesian_2d(-0.5..4.5, -0.5..4.5)?;
    let label = |i: &f64| {
        kinds
            .get(i.round().max(0.0) as usize)
            .map_or(String::new(), |k| short(*k).to_string())
    };
    chart
        .configure_mesh()
        .x_labels(5)
        .y_labels(5)
        .x_label_formatter(&label)
        .y_label_formatter(&label)
        .label_style((FONT_FAMILY, 12))
        .disable_mesh()
        .draw()?;
    let groups = with_groups(Experiment::Pairs, data);
    let radius = bubble_sizes(&groups);
    for (setting, group) in groups {
        let index = |k: ObjectKind| kinds.iter().position(|x| *x == k).unwrap_or(0) as f64;
        let (first, second) = (setting.objects[0].kind, setting.objects[1].kind);
        chart.draw_series([Circle::new(
            (index(first), index(second)),
            radius(group),
            success_colour(group.success.rate).filled(),
        )])?;
    }
    Ok(())
}

fn triples<DB: DrawingBackend>(
    data: &ExperimentSummary,
    root: &DrawingArea<DB, Shift>,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE)?;
    let caption = format!(
        "Fig. 8: triples, each object's own success (bottom: met first, as measured), {:.1} %",
        100.0 * data.overall.success.rate
    );
    let groups = with_groups(Experiment::Triples, data);
    let mut chart = ChartBuilder::on(root)
        .caption(caption, (FONT_FAMILY, 20))
        .margin(15)
        .x_label_area_size(60)
        .y_label_area_size(50)
        .build_cartesian_2d(0.0..groups.len().max(1) as f64, 0.0..1.0)?;
    chart
        .configure_mesh()
        .y_desc("success rate")
        .x_labels(0)
        .label_style((FONT_FAMILY, 12))
        .disable_mesh()
        .draw()?;
    // Each object's own success is its segment's height (a third of the bar at most); the
    // segments stack in the order the method met the objects, as measured.
    for (i, (setting, group)) in groups.iter().enumerate() {
        let mut order: Vec<usize> = (0..setting.objects.len().min(group.slots.len())).collect();
        order.sort_by(|&a, &b| {
            group.slots[a]
                .mean_met_rank
                .total_cmp(&group.slots[b].mean_met_rank)
        });
        let mut lo = 0.0;
        for k in order {
            let hi = lo + group.slots[k].placed / setting.objects.len() as f64;
            chart.draw_series([Rectangle::new(
                [(i as f64 + 0.1, lo), (i as f64 + 0.9, hi)],
                object_colour(setting.objects[k].kind).filled(),
            )])?;
            lo = hi;
        }
        // Under each bar its objects by their positions' order, one initial a line.
        let (x, y) = chart.backend_coord(&(i as f64 + 0.5, 0.0));
        for (line, placement) in setting.objects.iter().enumerate() {
            let at = (x - 7, y + 6 + 14 * line as i32);
            root.draw(&Text::new(initials(placement.kind), at, (FONT_FAMILY, 12)))?;
        }
    }
    if let Some((setting, _)) = groups.first() {
        let at: Vec<String> = setting
            .objects
            .iter()
            .map(|p| format!("({}, {})", p.x_m, p.y_m))
            .collect();
        let positions = format!("under each bar, top to bottom: at {}", at.join(", "));
        root.draw(&Text::new(positions, (600, 555), (FONT_FAMILY, 13)))?;
    }
    for (k, kind) in ObjectKind::YCB.iter().enumerate() {
        let x = 20 + 110 * k as i32;
        root.draw(&Rectangle::new(
            [(x, 556), (x + 14, 568)],
            object_colour(*kind).filled(),
        ))?;
        let label = format!("{} {}", initials(*kind), short(*kind));
        root.draw(&Text::new(label, (x + 18, 555), (FONT_FAMILY, 13)))?;
    }
    Ok(())
}

/// Success against the number of objects on a random table: each count's rate and its 95 %
/// interval, with the tables it ran; with other kinds of tables (lying objects, beside the
/// base), every kind a bar of its own.
fn random<DB: DrawingBackend>(data: &ExperimentSummary, root: &DrawingArea<DB, Shift>) -> DrawResult
where
    DB::ErrorType: 'static,
{
    if !data.by_variant.is_empty() {
        return random_kinds(data, root);
    }
    root.fill(&WHITE)?;
    let counts: Vec<usize> = data.by_object_count.keys().copied().collect();
    let (first, last) = (
        counts.first().copied().unwrap_or(1),
        counts.last().copied().unwrap_or(1),
    );
    let caption = format!(
        "Random tables: objects placed, {:.1} % of {}",
        100.0 * data.overall.success.rate,
        data.overall.success.objects
    );
    let mut chart = ChartBuilder::on(root)
        .caption(caption, (FONT_FAMILY, 20))
        .margin(15)
        .x_label_area_size(40)
        .y_label_area_size(50)
        .build_cartesian_2d(first as f64 - 0.5..last as f64 + 0.5, 0.0..1.0)?;
    chart
        .configure_mesh()
        .x_desc("objects on the table")
        .y_desc("success rate (95 % interval)")
        .x_labels(last - first + 1)
        .x_label_formatter(&|x| format!("{x:.0}"))
        .label_style((FONT_FAMILY, 12))
        .draw()?;
    for (&count, group) in &data.by_object_count {
        rate_bar(&mut chart, count as f64, group)?;
    }
    Ok(())
}

/// One kind of table's bar at `x`: its success rate in its colour, the 95 % interval, and
/// how many tables it ran.
fn rate_bar<DB: DrawingBackend>(
    chart: &mut ChartContext<DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>,
    x: f64,
    group: &Group,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    let rate = &group.success;
    chart.draw_series([Rectangle::new(
        [(x - 0.3, 0.0), (x + 0.3, rate.rate)],
        success_colour(rate.rate).filled(),
    )])?;
    chart.draw_series([PathElement::new(
        vec![(x, rate.low_95), (x, rate.high_95)],
        BLACK.stroke_width(2),
    )])?;
    chart.draw_series([Text::new(
        format!("{} tables", group.runs),
        (x - 0.28, rate.rate.min(0.93) + 0.03),
        (FONT_FAMILY, 12),
    )])?;
    Ok(())
}

/// [`random`] with every kind of table a bar: the plain ones by their object count, then each
/// other kind by its name (`n1-near`, `n5-lying30`).
fn random_kinds<DB: DrawingBackend>(
    data: &ExperimentSummary,
    root: &DrawingArea<DB, Shift>,
) -> DrawResult
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE)?;
    let bars: Vec<(String, &Group)> = data
        .by_object_count
        .iter()
        .map(|(count, g)| (format!("n{count}"), g))
        .chain(data.by_variant.iter().map(|(name, g)| (name.clone(), g)))
        .collect();
    let caption = format!(
        "Random tables: objects placed, {:.1} % of {}",
        100.0 * data.overall.success.rate,
        data.overall.success.objects
    );
    let mut chart = ChartBuilder::on(root)
        .caption(caption, (FONT_FAMILY, 20))
        .margin(15)
        .x_label_area_size(40)
        .y_label_area_size(50)
        .build_cartesian_2d(-0.5..bars.len() as f64 - 0.5, 0.0..1.0)?;
    let labels: Vec<String> = bars.iter().map(|(label, _)| label.clone()).collect();
    chart
        .configure_mesh()
        .x_desc("tables: objects on each (n), lying, beside the base (near)")
        .y_desc("success rate (95 % interval)")
        .x_labels(bars.len())
        .x_label_formatter(&|x| {
            let i = x.round();
            let fits = (x - i).abs() < 1e-6 && i >= 0.0;
            let label = fits.then(|| labels.get(i as usize)).flatten();
            label.cloned().unwrap_or_default()
        })
        .label_style((FONT_FAMILY, 12))
        .draw()?;
    for (i, (_, group)) in bars.iter().enumerate() {
        rate_bar(&mut chart, i as f64, group)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn success_runs_from_red_to_green() {
        let (low, high) = (success_colour(0.0), success_colour(1.0));
        assert!(low.0 > low.1 && high.1 > high.0, "{low:?} {high:?}");
    }
}

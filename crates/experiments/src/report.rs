//! `report.md`: the paper's Table I and Table II with our numbers beside them, from a summary.

use std::collections::BTreeMap;
use std::fmt::Write;

use crate::summary::{ExperimentSummary, Group};

/// Table I of the paper: runtimes, s.
const PAPER_TABLE1: [(&str, &str, f64); 4] = [
    ("Baseline, no object", "baseline/empty", 1135.0),
    ("Baseline, object", "baseline/object", 1198.0),
    ("With skin, no object", "skin/empty", 87.0),
    ("With skin, object", "skin/object", 197.0),
];

/// Table II of the paper: success rates, % (simulation, real world).
const PAPER_TABLE2: [(&str, &str, f64, Option<f64>); 4] = [
    ("Position variability (Fig. 5)", "position", 83.1, None),
    ("Shape variability (Fig. 6)", "shape", 75.7, Some(85.7)),
    ("Two objects at a time (Fig. 7)", "pairs", 85.5, Some(89.0)),
    (
        "Three objects at a time (Fig. 8)",
        "triples",
        81.5,
        Some(88.0),
    ),
];

fn mean_time(group: &Group) -> String {
    group
        .time_s
        .as_ref()
        .map_or("–".into(), |t| format!("{:.0} ± {:.0}", t.mean, t.sd))
}

/// The report's text. `provenance` says which command and commit made the runs; `figures`
/// are the picture files beside the report.
pub fn render(
    summary: &BTreeMap<String, ExperimentSummary>,
    provenance: &str,
    figures: &[String],
) -> String {
    let mut md = String::new();
    let _ = writeln!(
        md,
        "# blindgrasp: the paper's experiments\n\n{provenance}\n"
    );
    let _ = writeln!(md, "## Table I: runtimes (simulated s, mean ± sd)\n");
    let _ = writeln!(md, "| | ours | runs | paper |\n|---|---|---|---|");
    for (label, setting, paper) in PAPER_TABLE1 {
        let ours = summary.get("table1").and_then(|t| t.settings.get(setting));
        let _ = writeln!(
            md,
            "| {label} | {} | {} | {paper:.0} |",
            ours.map_or("–".into(), mean_time),
            ours.map_or(0, |g| g.runs)
        );
    }
    let _ = writeln!(
        md,
        "\n## Table II: success rates (objects placed in the basket by the gripper)\n"
    );
    let _ = writeln!(
        md,
        "| | ours (95 % interval) | pushed in | runs | failed runs | paper, simulation | paper, real |\n|---|---|---|---|---|---|---|"
    );
    for (label, experiment, paper_sim, paper_real) in PAPER_TABLE2 {
        let ours = summary.get(experiment).map(|e| &e.overall);
        let rate = ours.map_or("–".into(), |g| {
            format!(
                "{:.1} % ({:.1}–{:.1} %)",
                100.0 * g.success.rate,
                100.0 * g.success.low_95,
                100.0 * g.success.high_95
            )
        });
        let _ = writeln!(
            md,
            "| {label} | {rate} | {} | {} | {} | {paper_sim:.1} % | {} |",
            ours.map_or(0, |g| g.pushed_in),
            ours.map_or(0, |g| g.runs),
            ours.map_or(0, |g| g.failed_runs),
            paper_real.map_or("–".into(), |r| format!("{r:.1} %"))
        );
    }
    random_tables(&mut md, summary);
    lost_objects(&mut md, summary);
    let _ = writeln!(md, "\n## Grasp attempts per found object (mean ± sd)\n");
    let _ = writeln!(
        md,
        "| experiment | ours | paper, simulation |\n|---|---|---|"
    );
    for (name, experiment) in summary {
        let attempts = experiment
            .overall
            .grasp_attempts
            .as_ref()
            .map_or("–".into(), |a| format!("{:.2} ± {:.2}", a.mean, a.sd));
        let paper = if name == "shape" { "2.2 ± 1.9" } else { "–" };
        let _ = writeln!(md, "| {name} | {attempts} | {paper} |");
    }
    if !figures.is_empty() {
        let _ = writeln!(
            md,
            "\n## Figures\n\nSuccess is colour, red (0) to green (1); circle size is the mean run time.\n"
        );
        for figure in figures {
            let _ = writeln!(md, "![{figure}]({figure})\n");
        }
    }
    let _ = writeln!(
        md,
        "\nPer-setting numbers are in `summary.json` (also as SVG beside each PNG)."
    );
    md
}

/// Several campaigns side by side (`names[i]` made `summaries[i]`): Table I, Table II and the
/// lost objects by cause, each with the paper's numbers.
pub fn render_comparison(
    names: &[String],
    identities: &[String],
    summaries: &[BTreeMap<String, ExperimentSummary>],
) -> String {
    let mut md = String::new();
    let header = |md: &mut String, paper: &str| {
        let _ = writeln!(
            md,
            "| | {} | {paper} |\n|---|{}---|",
            names.join(" | "),
            "---|".repeat(names.len())
        );
    };
    let _ = writeln!(md, "# blindgrasp: methods side by side\n");
    for (name, identity) in names.iter().zip(identities) {
        let _ = writeln!(md, "- {name}: {identity}");
    }
    let _ = writeln!(md);
    let _ = writeln!(md, "## Table I: runtimes (simulated s, mean ± sd)\n");
    header(&mut md, "the paper");
    for (label, setting, paper) in PAPER_TABLE1 {
        let cells: Vec<String> = summaries
            .iter()
            .map(|s| {
                s.get("table1")
                    .and_then(|t| t.settings.get(setting))
                    .map_or("–".into(), mean_time)
            })
            .collect();
        let _ = writeln!(md, "| {label} | {} | {paper:.0} |", cells.join(" | "));
    }
    let _ = writeln!(
        md,
        "\n## Table II: objects placed by the gripper (95 % interval)\n"
    );
    let _ = writeln!(
        md,
        "| | {} | the paper, simulation | the paper, real |\n|---|{}---|---|",
        names.join(" | "),
        "---|".repeat(names.len())
    );
    for (label, experiment, paper_sim, paper_real) in PAPER_TABLE2 {
        let cells: Vec<String> = summaries
            .iter()
            .map(|s| {
                s.get(experiment).map_or("–".into(), |e| {
                    let r = &e.overall.success;
                    format!(
                        "{:.1} % ({:.1}–{:.1})",
                        100.0 * r.rate,
                        100.0 * r.low_95,
                        100.0 * r.high_95
                    )
                })
            })
            .collect();
        let _ = writeln!(
            md,
            "| {label} | {} | {paper_sim:.1} % | {} |",
            cells.join(" | "),
            paper_real.map_or("–".into(), |r| format!("{r:.1} %"))
        );
    }
    let _ = writeln!(md, "\n## Objects not placed, by the first cause\n");
    let _ = writeln!(
        md,
        "| experiment, cause | {} |\n|---|{}",
        names.join(" | "),
        "---|".repeat(names.len())
    );
    let mut rows: std::collections::BTreeSet<(String, String)> = Default::default();
    for summary in summaries {
        for (experiment, e) in summary {
            for cause in e.overall.lost_by_cause.keys() {
                rows.insert((experiment.clone(), cause.clone()));
            }
        }
    }
    for (experiment, cause) in rows {
        let cells: Vec<String> = summaries
            .iter()
            .map(|s| {
                let count = s
                    .get(&experiment)
                    .and_then(|e| e.overall.lost_by_cause.get(&cause));
                count.map_or("–".into(), |c| c.to_string())
            })
            .collect();
        let _ = writeln!(
            md,
            "| {experiment}, {} | {} |",
            cause.replace('_', " "),
            cells.join(" | ")
        );
    }
    md
}

/// Every object not placed, by the first thing that went wrong with it, per experiment.
/// `random`'s rows, by the tables' object count (no paper column: the paper set no such
/// table).
fn random_tables(md: &mut String, summary: &BTreeMap<String, ExperimentSummary>) {
    let Some(random) = summary.get("random") else {
        return;
    };
    let _ = writeln!(
        md,
        "\n## Random tables (ours: `experiment random`)\n\n| objects | placed (95 % interval) | pushed in | tables | failed runs | time (s) |\n|---|---|---|---|---|---|"
    );
    let rows = random
        .by_object_count
        .iter()
        .map(|(count, g)| (count.to_string(), g))
        .chain(
            random
                .by_variant
                .iter()
                .map(|(name, g)| (variant_label(name), g)),
        );
    for (tables, g) in rows {
        let _ = writeln!(
            md,
            "| {tables} | {:.1} % ({:.1}–{:.1} %) | {} | {} | {} | {} |",
            100.0 * g.success.rate,
            100.0 * g.success.low_95,
            100.0 * g.success.high_95,
            g.pushed_in,
            g.runs,
            g.failed_runs,
            mean_time(g)
        );
    }
}

/// `n5-lying30-near` as a row's first cell: `5, each lying at 30 %, beside the base`.
fn variant_label(name: &str) -> String {
    let Some(t) = crate::random_tables::tables_of(&format!("{name}/")) else {
        return name.to_string();
    };
    let mut label = t.objects.to_string();
    if t.lying_percent > 0 {
        label.push_str(&format!(", each lying at {} %", t.lying_percent));
    }
    if t.near_base {
        label.push_str(", beside the base");
    }
    label
}

fn lost_objects(md: &mut String, summary: &BTreeMap<String, ExperimentSummary>) {
    let _ = writeln!(
        md,
        "\n## Objects not placed, by the first thing that went wrong\n\n| experiment | cause | objects |\n|---|---|---|"
    );
    for (name, experiment) in summary {
        let mut causes: Vec<(&String, &usize)> = experiment.overall.lost_by_cause.iter().collect();
        causes.sort_by(|a, b| b.1.cmp(a.1).then(a.0.cmp(b.0)));
        for (cause, count) in causes {
            let _ = writeln!(md, "| {name} | {} | {count} |", cause.replace('_', " "));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::records::RunRecord;
    use crate::summary::summarize;

    #[test]
    fn campaigns_side_by_side_share_the_papers_columns() {
        let record = |setting: &str, placed: u64, cause: &str| RunRecord {
            version: 1,
            experiment: "shape".into(),
            setting: setting.into(),
            repetition: 0,
            seed: 0,
            method: "m".into(),
            method_hash: String::new(),
            sensors: "lab".into(),
            world: "physical".into(),
            world_hash: String::new(),
            engine: "rapier".into(),
            result: crate::records::StoredResult::from_value(serde_json::json!({
                "objects_placed": placed, "objects_total": 1, "sim_time_s": 100.0,
                "objects": [{"outcome": if placed == 1 { "placed" } else { "lying_on_table" },
                             "problem": {"cause": cause}}],
            }))
            .unwrap(),
        };
        let a = summarize(&[record("x", 1, ""), record("y", 0, "grasps_failed")]);
        let b = summarize(&[record("x", 0, "localized_off")]);
        let identities = ["method tuned 1".to_string(), "method paper 2".to_string()];
        let md = render_comparison(&["a".into(), "b".into()], &identities, &[a, b]);
        assert!(
            md.contains("- a: method tuned 1\n- b: method paper 2\n"),
            "{md}"
        );
        assert!(
            md.contains("| Shape variability (Fig. 6) | 50.0 % ("),
            "{md}"
        );
        assert!(md.contains(" | 0.0 % (0.0–"), "{md}");
        assert!(md.contains("| shape, grasps failed | 1 | – |"), "{md}");
        assert!(md.contains("| shape, localized off | – | 1 |"), "{md}");
        assert!(md.contains("75.7 %"), "{md}");
    }

    #[test]
    fn the_tables_carry_our_numbers_beside_the_papers() {
        let run = |experiment: &str, setting: &str, time: f64, in_basket: u64| RunRecord {
            version: 1,
            experiment: experiment.into(),
            setting: setting.into(),
            repetition: 0,
            seed: 0,
            method: "tuned".into(),
            method_hash: String::new(),
            sensors: "lab".into(),
            world: "physical".into(),
            world_hash: String::new(),
            engine: "rapier".into(),
            result: crate::records::StoredResult::from_value(serde_json::json!({
                "failure": null, "objects_in_basket": in_basket, "objects_total": 1,
                "sim_time_s": time, "objects": [{"found": true, "grasp_attempts": 1}],
            }))
            .unwrap(),
        };
        let summary = summarize(&[
            run("table1", "skin/object", 140.0, 1),
            run("table1", "baseline/object", 400.0, 1),
            run("shape", "wood_block@+45", 200.0, 0),
            run("shape", "chips_can@+0", 90.0, 1),
        ]);
        let md = render(&summary, "made by a test", &["fig6_shape.png".into()]);
        assert!(md.contains("![fig6_shape.png](fig6_shape.png)"), "{md}");
        assert!(
            md.contains("| With skin, object | 140 ± 0 | 1 | 197 |"),
            "{md}"
        );
        assert!(
            md.contains("| Baseline, object | 400 ± 0 | 1 | 1198 |"),
            "{md}"
        );
        assert!(
            md.contains("| Shape variability (Fig. 6) | 50.0 % ("),
            "{md}"
        );
        assert!(md.contains("| 75.7 % | 85.7 % |"), "{md}");
        assert!(
            md.contains("| Position variability (Fig. 5) | – | 0 |"),
            "{md}"
        );
    }
}

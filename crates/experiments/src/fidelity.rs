//! `results/fidelity.md`: campaigns beside the paper's two anchors — its simulation column
//! (the full protocols) and its real robot's (the runs the real robot ran,
//! `protocol::in_real_protocol`) — with intervals, and the trends the paper reports, from the
//! runs alone.

use std::collections::BTreeMap;
use std::fmt::Write;

use crate::protocol::in_real_protocol;
use crate::records::RunRecord;
use crate::summary::{ExperimentSummary, Group, summarize};

/// One campaign: its records and how the report names it.
pub struct Column {
    pub label: String,
    pub records: Vec<RunRecord>,
}

impl Column {
    /// `folder`'s records, named by what made them: method, world and sensors.
    pub fn of(folder: &str, records: Vec<RunRecord>) -> Column {
        let names = |field: fn(&RunRecord) -> &str| {
            let mut all: Vec<&str> = records.iter().map(field).collect();
            all.sort();
            all.dedup();
            all.join("+")
        };
        let label = format!(
            "`{}` in `{}`, sensors `{}` ({folder})",
            names(|r| r.method.as_str()),
            names(|r| r.world.as_str()),
            names(|r| r.sensors.as_str())
        );
        Column { label, records }
    }

    fn real(&self) -> Vec<RunRecord> {
        self.records
            .iter()
            .filter(|r| in_real_protocol(&r.experiment, &r.setting, r.repetition))
            .cloned()
            .collect()
    }
}

/// The paper's Table II: protocol, label, simulation, real robot (%).
const TABLE2: [(&str, &str, f64, Option<f64>); 4] = [
    ("position", "Position variability (Fig. 5)", 83.1, None),
    ("shape", "Shape variability (Fig. 6)", 75.7, Some(85.7)),
    ("pairs", "Two objects at a time (Fig. 7)", 85.5, Some(89.0)),
    (
        "triples",
        "Three objects at a time (Fig. 8)",
        81.5,
        Some(88.0),
    ),
];

fn rate(group: Option<&Group>) -> String {
    group.map_or("–".into(), |g| {
        let s = &g.success;
        format!(
            "{:.1} % ({:.1}–{:.1})",
            100.0 * s.rate,
            100.0 * s.low_95,
            100.0 * s.high_95
        )
    })
}

/// Within `points` of the paper's `paper` %: "yes", or how far off.
fn within(group: Option<&Group>, paper: f64, points: f64) -> String {
    group.map_or("–".into(), |g| {
        let off = 100.0 * g.success.rate - paper;
        if off.abs() <= points {
            format!("yes ({off:+.1})")
        } else {
            format!("**no ({off:+.1})**")
        }
    })
}

type Summary = BTreeMap<String, ExperimentSummary>;

fn overall<'a>(summary: &'a Summary, experiment: &str) -> Option<&'a Group> {
    summary.get(experiment).map(|e| &e.overall)
}

/// The report over `columns`.
pub fn render(columns: &[Column], provenance: &str) -> String {
    let sim: Vec<Summary> = columns.iter().map(|c| summarize(&c.records)).collect();
    let real: Vec<Summary> = columns.iter().map(|c| summarize(&c.real())).collect();
    let mut md = String::new();
    let _ = writeln!(
        md,
        "# Our world against the paper's two anchors\n\n{provenance}\n\n\
         The paper measured its method in its simulator (PyBullet, pyUR) and on the real robot \
         (III, Table II). Each campaign below is set beside both: the simulation column over \
         the full protocols, the real column over the runs the real robot ran (the shape \
         experiment; the pairs, 5 repetitions; ten triples, 5 repetitions: `experiment real`). \
         Success is the objects placed by the gripper, with the 95 % interval of the runs.\n"
    );
    let _ = writeln!(md, "## Campaigns\n");
    for (k, column) in columns.iter().enumerate() {
        let _ = writeln!(
            md,
            "{}. {}: {} runs",
            k + 1,
            column.label,
            column.records.len()
        );
    }
    let numbers: Vec<String> = (1..=columns.len()).map(|k| k.to_string()).collect();
    let _ = writeln!(md, "\n## Table II beside the paper's simulation\n");
    let _ = writeln!(
        md,
        "| | {} | the paper, simulation | {} |\n|---|{}---|{}",
        numbers.join(" | "),
        numbers
            .iter()
            .map(|n| format!("{n}: within 10 points"))
            .collect::<Vec<_>>()
            .join(" | "),
        "---|".repeat(columns.len()),
        "---|".repeat(columns.len())
    );
    for (experiment, label, paper_sim, _) in TABLE2 {
        let rates: Vec<String> = sim.iter().map(|s| rate(overall(s, experiment))).collect();
        let checks: Vec<String> = sim
            .iter()
            .map(|s| within(overall(s, experiment), paper_sim, 10.0))
            .collect();
        let _ = writeln!(
            md,
            "| {label} | {} | {paper_sim:.1} % | {} |",
            rates.join(" | "),
            checks.join(" | ")
        );
    }
    let _ = writeln!(
        md,
        "\n## Table II beside the paper's real robot (the runs it ran)\n"
    );
    let _ = writeln!(
        md,
        "| | {} | the paper, real robot | {} |\n|---|{}---|{}",
        numbers.join(" | "),
        numbers
            .iter()
            .map(|n| format!("{n}: within 10 points"))
            .collect::<Vec<_>>()
            .join(" | "),
        "---|".repeat(columns.len()),
        "---|".repeat(columns.len())
    );
    for (experiment, label, _, paper_real) in TABLE2 {
        let Some(paper_real) = paper_real else {
            continue;
        };
        let rates: Vec<String> = real.iter().map(|s| rate(overall(s, experiment))).collect();
        let checks: Vec<String> = real
            .iter()
            .map(|s| within(overall(s, experiment), paper_real, 10.0))
            .collect();
        let _ = writeln!(
            md,
            "| {label} | {} | {paper_real:.1} % | {} |",
            rates.join(" | "),
            checks.join(" | ")
        );
    }
    table1(&mut md, &sim, &numbers);
    trends(&mut md, &sim, &numbers);
    lost(&mut md, &sim, &numbers);
    md
}

fn table1(md: &mut String, sim: &[Summary], numbers: &[String]) {
    let _ = writeln!(
        md,
        "\n## Table I beside the paper's (simulated s, mean ± sd; within 20 %?)\n"
    );
    let _ = writeln!(
        md,
        "| | {} | the paper |\n|---|{}---|",
        numbers.join(" | "),
        "---|".repeat(numbers.len())
    );
    for (label, setting, paper) in [
        ("With skin, no object", "skin/empty", 87.0),
        ("With skin, object", "skin/object", 197.0),
        ("Baseline, no object", "baseline/empty", 1135.0),
        ("Baseline, object", "baseline/object", 1198.0),
    ] {
        let cells: Vec<String> = sim
            .iter()
            .map(|s| {
                let group = s.get("table1").and_then(|t| t.settings.get(setting));
                group
                    .and_then(|g| g.time_s.as_ref())
                    .map_or("–".into(), |t| {
                        let off = t.mean / paper - 1.0;
                        let mark = if off.abs() <= 0.2 { "yes" } else { "no" };
                        format!(
                            "{:.0} ± {:.0} ({mark}, {:+.0} %)",
                            t.mean,
                            t.sd,
                            100.0 * off
                        )
                    })
            })
            .collect();
        let _ = writeln!(md, "| {label} | {} | {paper:.0} |", cells.join(" | "));
    }
}

/// The success of the settings of `experiment` that `keep` accepts, pooled over their
/// objects.
fn pooled(summary: &Summary, experiment: &str, keep: impl Fn(&str) -> bool) -> Option<f64> {
    let settings = &summary.get(experiment)?.settings;
    let (placed, objects) =
        settings
            .iter()
            .filter(|(id, _)| keep(id))
            .fold((0.0, 0usize), |(p, n), (_, g)| {
                (
                    p + g.success.rate * g.success.objects as f64,
                    n + g.success.objects,
                )
            });
    (objects > 0).then(|| placed / objects as f64)
}

fn percent(value: Option<f64>) -> String {
    value.map_or("–".into(), |v| format!("{:.0} %", 100.0 * v))
}

/// The position setting id's coordinates (`x+0.02_y0.30`).
fn grid_xy(id: &str) -> Option<(f64, f64)> {
    let (x, y) = id.strip_prefix('x')?.split_once("_y")?;
    Some((x.parse().ok()?, y.parse().ok()?))
}

fn trends(md: &mut String, sim: &[Summary], numbers: &[String]) {
    let _ = writeln!(md, "\n## The trends the paper reports\n");
    let _ = writeln!(
        md,
        "| trend | {} | the paper |\n|---|{}---|",
        numbers.join(" | "),
        "---|".repeat(numbers.len())
    );
    let row = |md: &mut String, label: &str, cells: Vec<String>, paper: &str| {
        let _ = writeln!(md, "| {label} | {} | {paper} |", cells.join(" | "));
    };
    let objects = [
        "chips_can",
        "mustard_bottle",
        "bleach_cleanser",
        "windex_bottle",
        "wood_block",
    ];
    let hardest: Vec<String> = sim
        .iter()
        .map(|s| {
            let mut rates: Vec<(f64, &str)> = objects
                .iter()
                .filter_map(|o| Some((pooled(s, "shape", |id| id.starts_with(o))?, *o)))
                .collect();
            rates.sort_by(|a, b| a.0.total_cmp(&b.0));
            rates
                .iter()
                .take(2)
                .map(|(r, o)| format!("{o} {:.0} %", 100.0 * r))
                .collect::<Vec<_>>()
                .join(", ")
        })
        .collect();
    row(
        md,
        "shape: the hardest objects",
        hardest,
        "block, slightly over 50 % (sim); block, then Windex (real)",
    );
    let by_rotation: Vec<String> = sim
        .iter()
        .map(|s| {
            let at = |suffixes: &[&str]| {
                pooled(s, "shape", |id| {
                    !id.starts_with("chips_can") && suffixes.iter().any(|x| id.ends_with(x))
                })
            };
            format!(
                "0°: {}, ±90°: {}, ±45°: {}",
                percent(at(&["@+0"])),
                percent(at(&["@+90", "@-90"])),
                percent(at(&["@+45", "@-45"]))
            )
        })
        .collect();
    row(
        md,
        "shape: by rotation (all but the can)",
        by_rotation,
        "0° and ±90° best, ±45° worst",
    );
    let regions: Vec<String> = sim
        .iter()
        .map(|s| {
            let region = |keep: fn(f64, f64) -> bool| {
                pooled(s, "position", |id| {
                    grid_xy(id).is_some_and(|(x, y)| keep(x, y))
                })
            };
            format!(
                "near the base (y ≤ 0.38): {}, middle: {}, edges (|x| ≥ 0.26 or y ≥ 0.86): {}",
                percent(region(|_, y| y <= 0.38 + 1e-9)),
                percent(region(
                    |x, y| x.abs() <= 0.18 + 1e-9 && (0.42..=0.78).contains(&y)
                )),
                percent(region(|x, y| x.abs() >= 0.26 - 1e-9 || y >= 0.86 - 1e-9))
            )
        })
        .collect();
    row(
        md,
        "position: where it fails",
        regions,
        "≥ 80 % around the middle; drops nearest the base (to 0 % at times) and at the edges",
    );
    let pairs_to_triples: Vec<String> = sim
        .iter()
        .map(|s| {
            match (
                overall(s, "pairs").map(|g| g.success.rate),
                overall(s, "triples").map(|g| g.success.rate),
            ) {
                (Some(p), Some(t)) => format!("{:+.1} points", 100.0 * (t - p)),
                _ => "–".into(),
            }
        })
        .collect();
    row(
        md,
        "pairs → triples",
        pairs_to_triples,
        "−4.0 points (sim), −1.0 (real)",
    );
    let block_order: Vec<String> = sim
        .iter()
        .map(|s| {
            format!(
                "first: {}, second: {}",
                percent(pooled(s, "pairs", |id| id.starts_with("wood_block+"))),
                percent(pooled(s, "pairs", |id| id.ends_with("+wood_block")))
            )
        })
        .collect();
    row(
        md,
        "pairs with the block met first / second",
        block_order,
        "60–75 % first, 75–90 % second (sim)",
    );
    let attempts: Vec<String> = sim
        .iter()
        .map(|s| {
            overall(s, "shape")
                .and_then(|g| g.grasp_attempts.as_ref())
                .map_or("–".into(), |a| format!("{:.1} ± {:.1}", a.mean, a.sd))
        })
        .collect();
    row(
        md,
        "shape: grasp attempts per found object",
        attempts,
        "2.2 ± 1.9 (sim), 1.2 ± 0.6 (real)",
    );
}

fn lost(md: &mut String, sim: &[Summary], numbers: &[String]) {
    let _ = writeln!(
        md,
        "\n## Objects not placed, by the first thing that went wrong (full protocols)\n"
    );
    let _ = writeln!(
        md,
        "| experiment, cause | {} |\n|---|{}",
        numbers.join(" | "),
        "---|".repeat(numbers.len())
    );
    let mut rows = std::collections::BTreeSet::new();
    for summary in sim {
        for (experiment, e) in summary {
            for cause in e.overall.lost_by_cause.keys() {
                rows.insert((experiment.clone(), cause.clone()));
            }
        }
    }
    for (experiment, cause) in rows {
        let cells: Vec<String> = sim
            .iter()
            .map(|s| {
                s.get(&experiment)
                    .and_then(|e| e.overall.lost_by_cause.get(&cause))
                    .map_or("–".into(), |c| c.to_string())
            })
            .collect();
        let _ = writeln!(
            md,
            "| {experiment}, {} | {} |",
            cause.replace('_', " "),
            cells.join(" | ")
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::records::{RECORD_VERSION, StoredResult};

    fn record(experiment: &str, setting: &str, repetition: usize, placed: u64) -> RunRecord {
        RunRecord {
            version: RECORD_VERSION,
            experiment: experiment.into(),
            setting: setting.into(),
            repetition,
            seed: 1,
            method: "paper".into(),
            method_hash: "00".into(),
            sensors: "paper".into(),
            world: "pyur".into(),
            world_hash: "11".into(),
            engine: "rapier".into(),
            result: StoredResult::from_value(serde_json::json!({
                "objects_total": 1,
                "objects_placed": placed,
                "sim_time_s": 100.0,
                "objects": [{"found": true, "grasp_attempts": 1,
                    "outcome": if placed == 1 { "placed" } else { "lying_on_table" },
                    "problem": if placed == 1 { serde_json::Value::Null } else { serde_json::json!({"cause": "localized_off"}) }}],
            }))
            .unwrap(),
        }
    }

    #[test]
    fn the_real_column_counts_only_the_runs_the_real_robot_ran() {
        // Pairs: 10 repetitions placed in the first 5, lost in the last 5.
        let records: Vec<RunRecord> = (0..10)
            .map(|rep| record("pairs", "chips_can+wood_block", rep, u64::from(rep < 5)))
            .collect();
        let column = Column::of("runs", records);
        assert!(
            column.label.contains("`paper` in `pyur`"),
            "{}",
            column.label
        );
        let md = render(&[column], "test");
        let sim_row = md
            .lines()
            .find(|l| l.starts_with("| Two objects") && l.contains("85.5 %"))
            .unwrap();
        assert!(sim_row.contains("50.0 %"), "{sim_row}");
        let real_row = md
            .lines()
            .find(|l| l.starts_with("| Two objects") && l.contains("89.0 %"))
            .unwrap();
        assert!(real_row.contains("100.0 %"), "{real_row}");
        assert!(md.contains("pairs, localized off | 5"), "{md}");
    }
}

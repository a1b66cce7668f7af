//! `summary.json`, from `runs.jsonl` alone: per experiment and per setting, the success rate
//! with a 95 % interval and the mean ± sd of the time and of the grasp attempts.

use std::collections::BTreeMap;

use serde::Serialize;

use crate::protocol::Experiment;
use crate::random_tables::tables_of;
use crate::records::{ObjectView, RunRecord};

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MeanSd {
    pub mean: f64,
    pub sd: f64,
}

impl MeanSd {
    fn of(values: &[f64]) -> Option<MeanSd> {
        if values.is_empty() {
            return None;
        }
        let n = values.len() as f64;
        let mean = values.iter().sum::<f64>() / n;
        let var = values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0).max(1.0);
        Some(MeanSd {
            mean,
            sd: var.sqrt(),
        })
    }
}

/// Success rate (objects placed over objects) with a 95 % Wilson score interval whose sample
/// size is the effective one for objects clustered in runs: the objects of one run share its
/// seed, its arm and each other's fate, so they are not independent trials.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Rate {
    pub rate: f64,
    pub low_95: f64,
    pub high_95: f64,
    pub objects: usize,
    /// Trials the interval counts: the objects divided by the design effect of their runs
    /// (the cluster-robust variance over the binomial one), between the runs and the objects.
    pub effective_trials: f64,
}

impl Rate {
    /// From each run's (placed, objects).
    fn clustered(runs: &[(usize, usize)]) -> Rate {
        let (k, n): (usize, usize) = runs
            .iter()
            .fold((0, 0), |(k, n), (placed, total)| (k + placed, n + total));
        let clusters = runs.iter().filter(|(_, total)| *total > 0).count();
        if n == 0 {
            return Rate {
                rate: f64::NAN,
                low_95: f64::NAN,
                high_95: f64::NAN,
                objects: 0,
                effective_trials: 0.0,
            };
        }
        let p = k as f64 / n as f64;
        let binomial = p * (1.0 - p) / n as f64;
        // The ratio estimator's variance over runs (clusters).
        let m = clusters as f64;
        let spread: f64 = runs
            .iter()
            .map(|(placed, total)| (*placed as f64 - p * *total as f64).powi(2))
            .sum();
        let robust = if m > 1.0 {
            m / (m - 1.0) * spread / (n as f64).powi(2)
        } else {
            binomial
        };
        // Without any spread (all or nothing placed) nothing measures the clustering: count
        // runs, the cautious end.
        let effective = if binomial > 0.0 && robust > 0.0 {
            (n as f64 * binomial / robust).clamp(m, n as f64)
        } else {
            m
        };
        let (low_95, high_95) = wilson(p, effective);
        Rate {
            rate: p,
            low_95,
            high_95,
            objects: n,
            effective_trials: effective,
        }
    }
}

/// The Wilson score interval (95 %) of rate `p` over `n` trials.
fn wilson(p: f64, n: f64) -> (f64, f64) {
    let z = 1.96;
    let centre = (p + z * z / (2.0 * n)) / (1.0 + z * z / n);
    let half = z / (1.0 + z * z / n) * (p * (1.0 - p) / n + z * z / (4.0 * n * n)).sqrt();
    ((centre - half).max(0.0), (centre + half).min(1.0))
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Group {
    pub runs: usize,
    pub failed_runs: usize,
    /// Objects placed in the basket by the gripper, over objects.
    pub success: Rate,
    /// Objects that reached the basket pushed off the table, not placed (not in `success`).
    pub pushed_in: usize,
    /// Objects not placed, by the first thing that went wrong with them (`judge::Cause`;
    /// `unexplained` in records from before the judge explained them).
    pub lost_by_cause: BTreeMap<String, usize>,
    /// Simulated seconds of the whole run.
    pub time_s: Option<MeanSd>,
    /// Per object that was found.
    pub grasp_attempts: Option<MeanSd>,
    /// Per object slot (the setting's order of objects): its own success, and how the
    /// method met it, as measured.
    pub slots: Vec<Slot>,
}

/// One object position of a setting, over its runs.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Slot {
    /// Fraction of runs it was placed in.
    pub placed: f64,
    /// Fraction of runs it was the first object met.
    pub met_first: f64,
    /// Its mean place in the order objects were met (0 = first; never met counts last).
    pub mean_met_rank: f64,
}

/// Each object slot's success and meeting order over `records`.
fn slots(records: &[&RunRecord]) -> Vec<Slot> {
    let count = records
        .iter()
        .map(|r| r.result.view.objects.len())
        .max()
        .unwrap_or(0);
    let mut sums = vec![(0.0, 0.0, 0.0); count];
    for record in records {
        let objects = &record.result.view.objects;
        let met = |o: &ObjectView| o.met_s.unwrap_or(f64::INFINITY);
        for (i, object) in objects.iter().enumerate() {
            let rank = objects
                .iter()
                .filter(|other| met(other) < met(object))
                .count();
            sums[i].0 += f64::from(u8::from(object.placed()));
            sums[i].1 += f64::from(u8::from(rank == 0 && met(object).is_finite()));
            sums[i].2 += rank as f64;
        }
    }
    let n = records.len().max(1) as f64;
    sums.into_iter()
        .map(|(placed, first, rank)| Slot {
            placed: placed / n,
            met_first: first / n,
            mean_met_rank: rank / n,
        })
        .collect()
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ExperimentSummary {
    pub overall: Group,
    pub settings: BTreeMap<String, Group>,
    /// `random`'s tables by their object count (absent for the paper's protocols, whose
    /// settings each hold one count).
    #[serde(skip_serializing_if = "BTreeMap::is_empty")]
    pub by_object_count: BTreeMap<usize, Group>,
    /// `random`'s other tables (lying objects, beside the base), by their name
    /// (`n5-lying30`, `n2-near`).
    #[serde(skip_serializing_if = "BTreeMap::is_empty")]
    pub by_variant: BTreeMap<String, Group>,
}

fn group(records: &[&RunRecord]) -> Group {
    let mut per_run = Vec::new();
    let mut times = Vec::new();
    let mut attempts = Vec::new();
    let mut failed_runs = 0;
    let mut pushed_in = 0;
    let mut lost_by_cause = BTreeMap::new();
    for record in records {
        let r = &record.result.view;
        if r.failure.is_some() {
            failed_runs += 1;
        }
        per_run.push((r.placed(), r.objects_total));
        for object in &r.objects {
            if object.pushed_in {
                pushed_in += 1;
            }
            if !object.placed() {
                let cause = object.problem.as_ref().map_or("unexplained", |p| &p.cause);
                *lost_by_cause.entry(cause.to_string()).or_default() += 1;
            }
        }
        if let Some(t) = r.sim_time_s {
            times.push(t);
        }
        for object in r.objects.iter().filter(|o| o.found) {
            attempts.push(object.grasp_attempts as f64);
        }
    }
    Group {
        runs: records.len(),
        failed_runs,
        success: Rate::clustered(&per_run),
        pushed_in,
        lost_by_cause,
        time_s: MeanSd::of(&times),
        grasp_attempts: MeanSd::of(&attempts),
        slots: slots(records),
    }
}

/// Summarizes the records by experiment and setting (in the order given: pass them sorted,
/// as `Runs::sorted_records` does, for sums that do not depend on the order runs finished).
pub fn summarize(records: &[RunRecord]) -> BTreeMap<String, ExperimentSummary> {
    let mut by_experiment: BTreeMap<String, Vec<&RunRecord>> = BTreeMap::new();
    for record in records {
        by_experiment
            .entry(record.experiment.clone())
            .or_default()
            .push(record);
    }
    by_experiment
        .into_iter()
        .map(|(name, runs)| {
            let mut by_setting: BTreeMap<String, Vec<&RunRecord>> = BTreeMap::new();
            for run in &runs {
                by_setting.entry(run.setting.clone()).or_default().push(run);
            }
            let mut by_count: BTreeMap<usize, Vec<&RunRecord>> = BTreeMap::new();
            let mut by_variant: BTreeMap<String, Vec<&RunRecord>> = BTreeMap::new();
            if name == Experiment::Random.name() {
                for run in &runs {
                    match tables_of(&run.setting) {
                        Some(t) if t.lying_percent == 0 && !t.near_base => {
                            by_count.entry(t.objects).or_default().push(run);
                        }
                        Some(t) => by_variant.entry(t.name()).or_default().push(run),
                        None => {}
                    }
                }
            }
            let summary = ExperimentSummary {
                overall: group(&runs),
                settings: by_setting
                    .into_iter()
                    .map(|(id, runs)| (id, group(&runs)))
                    .collect(),
                by_object_count: by_count
                    .into_iter()
                    .map(|(count, runs)| (count, group(&runs)))
                    .collect(),
                by_variant: by_variant
                    .into_iter()
                    .map(|(name, runs)| (name, group(&runs)))
                    .collect(),
            };
            (name, summary)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn single_object_runs_give_the_wilson_interval() {
        let runs: Vec<(usize, usize)> = (0..10).map(|i| (usize::from(i < 8), 1)).collect();
        let r = Rate::clustered(&runs);
        assert_eq!(r.rate, 0.8);
        assert!((r.effective_trials - 10.0).abs() < 1e-9, "{r:?}");
        assert!(
            (r.low_95 - 0.490).abs() < 0.005 && (r.high_95 - 0.943).abs() < 0.005,
            "{r:?}"
        );
        let all = Rate::clustered(&[(1, 1); 10]);
        assert_eq!(all.high_95, 1.0);
        assert!(all.low_95 > 0.69 && all.low_95 < 0.73);
    }

    #[test]
    fn objects_that_share_their_runs_fate_count_as_fewer_trials() {
        // Triples cleared all or nothing: 10 runs of 3 are 10 trials, not 30.
        let together: Vec<(usize, usize)> =
            (0..10).map(|i| (if i < 7 { 3 } else { 0 }, 3)).collect();
        let clustered = Rate::clustered(&together);
        assert!(
            (clustered.effective_trials - 10.0).abs() < 1e-9,
            "{clustered:?}"
        );
        // Objects whose fates are independent of their run's keep (about) their count.
        let mixed = [
            (2, 3),
            (2, 3),
            (3, 3),
            (1, 3),
            (2, 3),
            (2, 3),
            (3, 3),
            (1, 3),
            (2, 3),
            (3, 3),
        ];
        let independent = Rate::clustered(&mixed);
        assert!(independent.effective_trials > 20.0, "{independent:?}");
        let (low, high) = wilson(0.7, 30.0);
        assert!(
            clustered.high_95 - clustered.low_95 > 1.5 * (high - low),
            "{clustered:?}: wider than 30 independent trials would give"
        );
    }

    #[test]
    fn runs_group_by_experiment_and_setting() {
        let record = |setting: &str, in_basket: u64, time: f64| RunRecord {
            version: 1,
            experiment: "shape".into(),
            setting: setting.into(),
            repetition: 0,
            seed: 1,
            method: "tuned".into(),
            method_hash: String::new(),
            sensors: "lab".into(),
            world: "physical".into(),
            world_hash: String::new(),
            engine: "rapier".into(),
            result: crate::records::StoredResult::from_value(serde_json::json!({
                "failure": null, "objects_in_basket": in_basket, "objects_total": 1,
                "sim_time_s": time,
                "objects": [{"found": true, "grasp_attempts": 2}],
            }))
            .unwrap(),
        };
        let records = vec![
            record("a", 1, 100.0),
            record("a", 0, 200.0),
            record("b", 1, 90.0),
        ];
        let summary = summarize(&records);
        let shape = &summary["shape"];
        assert_eq!(shape.overall.runs, 3);
        assert!((shape.overall.success.rate - 2.0 / 3.0).abs() < 1e-12);
        let a = &shape.settings["a"];
        assert_eq!(a.success.rate, 0.5);
        let time = a.time_s.as_ref().unwrap();
        assert!((time.mean - 150.0).abs() < 1e-12 && (time.sd - 70.710678).abs() < 1e-5);
        assert_eq!(shape.overall.grasp_attempts.as_ref().unwrap().mean, 2.0);
    }

    #[test]
    fn a_summary_does_not_depend_on_the_order_runs_finished_in() {
        use crate::records::Runs;
        // Times whose sum changes in the last digit with the order of addition.
        let line = |repetition: usize, time: f64| {
            serde_json::to_string(&RunRecord {
                version: 1,
                experiment: "shape".into(),
                setting: "a".into(),
                repetition,
                seed: 1,
                method: "tuned".into(),
                method_hash: String::new(),
                sensors: "lab".into(),
                world: "physical".into(),
                world_hash: String::new(),
                engine: "rapier".into(),
                result: crate::records::StoredResult::from_value(
                    serde_json::json!({"objects_total": 1, "sim_time_s": time, "objects": []}),
                )
                .unwrap(),
            })
            .unwrap()
                + "\n"
        };
        let times = [0.1, 1e16, -1e16, 0.2, 0.3];
        let forwards: String = times.iter().enumerate().map(|(i, t)| line(i, *t)).collect();
        let backwards: String = times
            .iter()
            .enumerate()
            .rev()
            .map(|(i, t)| line(i, *t))
            .collect();
        let summary = |text: &str| {
            let summary = summarize(&Runs::parse(text.as_bytes()).sorted_records());
            serde_json::to_string(&summary).unwrap()
        };
        assert_eq!(summary(&forwards), summary(&backwards));
        // Unsorted, the order shows.
        let unsorted = |text: &str| {
            let records: Vec<RunRecord> = Runs::parse(text.as_bytes())
                .records
                .into_iter()
                .map(|(r, _)| r)
                .collect();
            serde_json::to_string(&summarize(&records)).unwrap()
        };
        assert_ne!(unsorted(&forwards), unsorted(&backwards));
    }

    #[test]
    fn each_slot_has_its_own_success_and_the_order_it_was_met_in() {
        let run = |repetition: usize, objects: serde_json::Value| RunRecord {
            version: 1,
            experiment: "triples".into(),
            setting: "a+b+c".into(),
            repetition,
            seed: 1,
            method: "tuned".into(),
            method_hash: String::new(),
            sensors: "lab".into(),
            world: "physical".into(),
            world_hash: String::new(),
            engine: "rapier".into(),
            result: crate::records::StoredResult::from_value(
                serde_json::json!({"objects_total": 3, "objects_placed": 2, "objects": objects}),
            )
            .unwrap(),
        };
        let records = vec![
            run(
                0,
                serde_json::json!([
                    {"outcome": "placed", "met_s": 90.0},
                    {"outcome": "placed", "met_s": 30.0},
                    {"outcome": "lying_on_table", "met_s": null},
                ]),
            ),
            run(
                1,
                serde_json::json!([
                    {"outcome": "lying_on_table", "met_s": 95.0},
                    {"outcome": "placed", "met_s": 35.0},
                    {"outcome": "placed", "met_s": 200.0},
                ]),
            ),
        ];
        let slots = &summarize(&records)["triples"].settings["a+b+c"].slots;
        let placed: Vec<f64> = slots.iter().map(|s| s.placed).collect();
        assert_eq!(placed, [0.5, 1.0, 0.5]);
        let first: Vec<f64> = slots.iter().map(|s| s.met_first).collect();
        assert_eq!(first, [0.0, 1.0, 0.0]);
        // The middle object was met first both times; the never-met one counts last.
        assert_eq!(slots[1].mean_met_rank, 0.0);
        assert_eq!(slots[0].mean_met_rank, 1.0);
        assert_eq!(slots[2].mean_met_rank, 2.0);
    }
}

//! `summary.json`, from `runs.jsonl` alone: per experiment and per setting, the success rate
//! with a 95 % interval and the mean ± sd of the time and of the grasp attempts.

use std::collections::BTreeMap;

use serde::Serialize;

use crate::records::RunRecord;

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

/// Success rate (objects in the basket over objects) with its Wilson score interval.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Rate {
    pub rate: f64,
    pub low_95: f64,
    pub high_95: f64,
    pub objects: usize,
}

impl Rate {
    fn of(successes: usize, trials: usize) -> Rate {
        if trials == 0 {
            return Rate {
                rate: f64::NAN,
                low_95: f64::NAN,
                high_95: f64::NAN,
                objects: 0,
            };
        }
        let (k, n, z) = (successes as f64, trials as f64, 1.96);
        let p = k / n;
        let centre = (p + z * z / (2.0 * n)) / (1.0 + z * z / n);
        let half = z / (1.0 + z * z / n) * (p * (1.0 - p) / n + z * z / (4.0 * n * n)).sqrt();
        Rate {
            rate: p,
            low_95: (centre - half).max(0.0),
            high_95: (centre + half).min(1.0),
            objects: trials,
        }
    }
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Group {
    pub runs: usize,
    pub failed_runs: usize,
    pub success: Rate,
    /// Simulated seconds of the whole run.
    pub time_s: Option<MeanSd>,
    /// Per object that was found.
    pub grasp_attempts: Option<MeanSd>,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ExperimentSummary {
    pub overall: Group,
    pub settings: BTreeMap<String, Group>,
}

fn group(records: &[&RunRecord]) -> Group {
    let (mut successes, mut trials) = (0, 0);
    let mut times = Vec::new();
    let mut attempts = Vec::new();
    let mut failed_runs = 0;
    for record in records {
        let r = &record.result;
        if !r["failure"].is_null() {
            failed_runs += 1;
        }
        successes += r["objects_in_basket"].as_u64().unwrap_or(0) as usize;
        trials += r["objects_total"].as_u64().unwrap_or(0) as usize;
        if let Some(t) = r["sim_time_s"].as_f64() {
            times.push(t);
        }
        for object in r["objects"].as_array().into_iter().flatten() {
            if object["found"].as_bool() == Some(true) {
                attempts.push(object["grasp_attempts"].as_f64().unwrap_or(0.0));
            }
        }
    }
    Group {
        runs: records.len(),
        failed_runs,
        success: Rate::of(successes, trials),
        time_s: MeanSd::of(&times),
        grasp_attempts: MeanSd::of(&attempts),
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
            let summary = ExperimentSummary {
                overall: group(&runs),
                settings: by_setting
                    .into_iter()
                    .map(|(id, runs)| (id, group(&runs)))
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
    fn the_wilson_interval_brackets_the_rate() {
        let r = Rate::of(8, 10);
        assert_eq!(r.rate, 0.8);
        assert!(
            (r.low_95 - 0.490).abs() < 0.005 && (r.high_95 - 0.943).abs() < 0.005,
            "{r:?}"
        );
        let all = Rate::of(10, 10);
        assert_eq!(all.high_95, 1.0);
        assert!(all.low_95 > 0.69 && all.low_95 < 0.73);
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
            result: serde_json::json!({
                "failure": null, "objects_in_basket": in_basket, "objects_total": 1,
                "sim_time_s": time,
                "objects": [{"found": true, "grasp_attempts": 2}],
            }),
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
                result: serde_json::json!({"objects_total": 1, "sim_time_s": time, "objects": []}),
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
}

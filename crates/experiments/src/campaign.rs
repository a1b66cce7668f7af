//! Campaigns: every run of some experiments, in parallel, appended to `runs.jsonl` as each
//! finishes, and resumable. Rerunning the same campaign in the same folder skips the runs
//! already there, so a killed campaign loses at most the runs in flight.

use std::collections::HashSet;
use std::fs::{File, OpenOptions};
use std::io::{BufRead, BufReader, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};

use serde::{Deserialize, Serialize};

use blindgrasp_method::{Method, Search};
use blindgrasp_model::scene::{Scene, SensorSettings};
use blindgrasp_model::workcell::Workcell;
use blindgrasp_sim::SimConfig;

use crate::protocol::{Experiment, MethodRole, Setting, scene_of, settings, shard};
use crate::run::{RunResult, run_scene};

/// What to run.
#[derive(Debug, Clone, PartialEq)]
pub struct Campaign {
    pub experiments: Vec<Experiment>,
    /// The method every setting runs, but Table I's baseline settings.
    pub method: Method,
    /// Table I's comparison.
    pub baseline: Method,
    /// The sensor preset every scene runs with (`lab` or `paper`, see
    /// `model::scene::SensorSettings::preset`).
    pub sensors: String,
    /// Repetitions per setting; the paper's when `None`.
    pub repetitions: Option<usize>,
    /// A small but complete version: a few settings of each experiment, one repetition.
    pub quick: bool,
    /// Only the `index`-th of `count` slices of the settings.
    pub shard: Option<(usize, usize)>,
    pub jobs: usize,
    pub out: PathBuf,
    /// Stop after starting this many runs (the rest stay for the next invocation).
    pub max_runs: Option<usize>,
    /// The workcell every run stands in, built once.
    pub workcell: Arc<Workcell>,
}

/// One run as stored: one line of `runs.jsonl`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunRecord {
    pub experiment: String,
    pub setting: String,
    pub repetition: usize,
    pub seed: u64,
    /// The method's name and parameters hash (as in `result`); empty in records written
    /// before methods were named.
    #[serde(default)]
    pub method: String,
    #[serde(default)]
    pub method_hash: String,
    /// The sensor preset the scene ran with.
    #[serde(default = "lab_sensors")]
    pub sensors: String,
    pub result: serde_json::Value,
}

fn lab_sensors() -> String {
    "lab".to_string()
}

/// What identifies a run: the same setting and repetition by the same method and parameters
/// with the same sensors.
type RunKey = (String, String, usize, String, String, String);

impl RunRecord {
    fn key(&self) -> RunKey {
        (
            self.experiment.clone(),
            self.setting.clone(),
            self.repetition,
            self.method.clone(),
            self.method_hash.clone(),
            self.sensors.clone(),
        )
    }
}

#[derive(Debug, thiserror::Error)]
pub enum CampaignError {
    #[error("unknown sensor preset `{name}`, expected lab or paper")]
    UnknownSensors { name: String },
    #[error("{path}: {source}")]
    Io {
        path: String,
        source: std::io::Error,
    },
}

/// How much a campaign did this time.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Progress {
    pub planned: usize,
    pub already_done: usize,
    pub ran: usize,
}

/// Settings `--quick` keeps of each experiment, spread evenly over its list.
const QUICK_SETTINGS: usize = 4;

impl Campaign {
    /// Every (setting, repetition) of the campaign, in a fixed order.
    pub fn plan(&self) -> Vec<(Setting, usize)> {
        let mut runs = Vec::new();
        for &experiment in &self.experiments {
            let mut all = settings(experiment);
            // A whole-table method has no skin column to fill in Table I.
            if matches!(self.method.config.search, Search::WholeTable { .. }) {
                all.retain(|s| {
                    !(s.experiment == Experiment::Table1 && s.method == MethodRole::Chosen)
                });
            }
            if self.quick {
                let stride = all.len().div_ceil(QUICK_SETTINGS).max(1);
                all = all
                    .into_iter()
                    .enumerate()
                    .filter(|(i, _)| i % stride == 0)
                    .map(|(_, s)| s)
                    .collect();
            }
            if let Some((index, count)) = self.shard {
                all = shard(all, index, count);
            }
            let reps = match (self.quick, self.repetitions) {
                (_, Some(n)) => n,
                (true, None) => 1,
                (false, None) => experiment.repetitions(),
            };
            for setting in all {
                for repetition in 0..reps {
                    runs.push((setting.clone(), repetition));
                }
            }
        }
        runs
    }

    pub fn runs_path(&self) -> PathBuf {
        self.out.join("runs.jsonl")
    }

    /// The method that runs `setting`.
    pub fn method_of(&self, setting: &Setting) -> &Method {
        match setting.method {
            MethodRole::Chosen => &self.method,
            MethodRole::Baseline => &self.baseline,
        }
    }

    fn key_of(&self, setting: &Setting, repetition: usize) -> RunKey {
        let method = self.method_of(setting);
        (
            setting.experiment.name().to_string(),
            setting.id.clone(),
            repetition,
            method.name.clone(),
            method.parameters_hash(),
            self.sensors.clone(),
        )
    }

    /// The scene of one run, with the campaign's sensors.
    pub fn scene_of(&self, setting: &Setting, repetition: usize) -> Result<Scene, CampaignError> {
        let sensors =
            SensorSettings::preset(&self.sensors).ok_or_else(|| CampaignError::UnknownSensors {
                name: self.sensors.clone(),
            })?;
        Ok(Scene {
            sensors,
            ..scene_of(setting, repetition)
        })
    }

    /// `out/methods/NAME-HASH.toml` for every method the plan runs: what the hashes in
    /// `runs.jsonl` stand for.
    fn write_methods(&self, plan: &[(Setting, usize)]) -> std::io::Result<()> {
        let dir = self.out.join("methods");
        std::fs::create_dir_all(&dir)?;
        for method in [&self.method, &self.baseline] {
            if plan
                .iter()
                .any(|(s, _)| std::ptr::eq(self.method_of(s), method))
            {
                let path = dir.join(format!("{}-{}.toml", method.name, method.parameters_hash()));
                std::fs::write(path, method.to_toml())?;
            }
        }
        Ok(())
    }

    /// Runs what is not in `runs.jsonl` yet; `on_run` sees each finished run.
    pub fn run(&self, on_run: &(dyn Fn(&RunRecord) + Sync)) -> Result<Progress, CampaignError> {
        let io = |path: &Path| {
            let path = path.display().to_string();
            move |source| CampaignError::Io {
                path: path.clone(),
                source,
            }
        };
        std::fs::create_dir_all(&self.out).map_err(io(&self.out))?;
        let path = self.runs_path();
        let done = read_done(&path).map_err(io(&path))?;
        let plan = self.plan();
        if let Some((setting, repetition)) = plan.first() {
            self.scene_of(setting, *repetition)?;
        }
        self.write_methods(&plan).map_err(io(&self.out))?;
        let mut pending: Vec<(Setting, usize)> = plan
            .iter()
            .filter(|(s, r)| !done.contains(&self.key_of(s, *r)))
            .cloned()
            .collect();
        let already_done = plan.len() - pending.len();
        if let Some(max) = self.max_runs {
            pending.truncate(max);
        }
        let file = OpenOptions::new()
            .create(true)
            .append(true)
            .open(&path)
            .map_err(io(&path))?;
        let writer = Mutex::new(file);
        let next = AtomicUsize::new(0);
        let failure: Mutex<Option<CampaignError>> = Mutex::new(None);
        std::thread::scope(|scope| {
            for _ in 0..self.jobs.max(1) {
                scope.spawn(|| {
                    loop {
                        let i = next.fetch_add(1, Ordering::SeqCst);
                        let Some((setting, repetition)) = pending.get(i) else {
                            break;
                        };
                        let Ok(scene) = self.scene_of(setting, *repetition) else {
                            break;
                        };
                        let method = self.method_of(setting);
                        let result: RunResult =
                            run_scene(&scene, &self.workcell, method, SimConfig::default());
                        let record = RunRecord {
                            experiment: setting.experiment.name().to_string(),
                            setting: setting.id.clone(),
                            repetition: *repetition,
                            seed: scene.seed,
                            method: result.method.clone(),
                            method_hash: result.method_hash.clone(),
                            sensors: self.sensors.clone(),
                            result: serde_json::to_value(&result).unwrap_or_default(),
                        };
                        let mut line = serde_json::to_string(&record).unwrap_or_default();
                        line.push('\n');
                        // One whole line per write, flushed: a kill leaves whole lines only,
                        // or one torn last line, which the next start drops.
                        let written = writer
                            .lock()
                            .map_err(|_| std::io::Error::other("writer poisoned"))
                            .and_then(|mut f| {
                                f.write_all(line.as_bytes())?;
                                f.flush()
                            });
                        if let Err(e) = written {
                            if let Ok(mut slot) = failure.lock() {
                                slot.get_or_insert(io(&path)(e));
                            }
                            break;
                        }
                        on_run(&record);
                    }
                });
            }
        });
        if let Some(error) = failure.into_inner().ok().flatten() {
            return Err(error);
        }
        Ok(Progress {
            planned: plan.len(),
            already_done,
            ran: pending.len(),
        })
    }
}

/// Combines the `runs.jsonl` of `dirs` into `out/runs.jsonl`: every run once (the first copy
/// met wins), in a stable order. Returns how many runs it holds.
pub fn merge(out: &Path, dirs: &[PathBuf]) -> Result<usize, CampaignError> {
    let mut seen = HashSet::new();
    let mut merged: Vec<RunRecord> = Vec::new();
    for dir in dirs {
        let path = dir.join("runs.jsonl");
        let records = crate::summary::read_records(&path).map_err(|source| CampaignError::Io {
            path: path.display().to_string(),
            source,
        })?;
        for record in records {
            if seen.insert(record.key()) {
                merged.push(record);
            }
        }
    }
    merged.sort_by_key(RunRecord::key);
    std::fs::create_dir_all(out).map_err(|source| CampaignError::Io {
        path: out.display().to_string(),
        source,
    })?;
    let mut text = String::new();
    for record in &merged {
        text.push_str(&serde_json::to_string(record).unwrap_or_default());
        text.push('\n');
    }
    let path = out.join("runs.jsonl");
    std::fs::write(&path, text).map_err(|source| CampaignError::Io {
        path: path.display().to_string(),
        source,
    })?;
    Ok(merged.len())
}

/// The keys of the runs already in `runs.jsonl`. A torn last line (a kill mid-write) is cut
/// off the file so that new lines append cleanly.
fn read_done(path: &Path) -> std::io::Result<HashSet<RunKey>> {
    let mut done = HashSet::new();
    let Ok(file) = File::open(path) else {
        return Ok(done);
    };
    let mut good_bytes = 0u64;
    let mut torn = false;
    for line in BufReader::new(file).split(b'\n') {
        let line = line?;
        match serde_json::from_slice::<RunRecord>(&line) {
            Ok(record) => {
                done.insert(record.key());
                good_bytes += line.len() as u64 + 1;
            }
            Err(_) => {
                torn = true;
                break;
            }
        }
    }
    if torn {
        OpenOptions::new()
            .write(true)
            .open(path)?
            .set_len(good_bytes)?;
    }
    Ok(done)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shards_merged_equal_one_unsharded_campaign() {
        let base = std::env::temp_dir().join(format!("blindgrasp-shards-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&base);
        let quick = |out: PathBuf, shard| Campaign {
            experiments: vec![Experiment::Table1, Experiment::Shape],
            method: Method::named("tuned").unwrap(),
            baseline: Method::named("baseline").unwrap(),
            sensors: "lab".into(),
            repetitions: Some(1),
            quick: true,
            shard,
            jobs: 2,
            out,
            max_runs: None,
            workcell: Arc::new(Workcell::default()),
        };
        quick(base.join("whole"), None).run(&|_| {}).unwrap();
        quick(base.join("a"), Some((0, 2))).run(&|_| {}).unwrap();
        quick(base.join("b"), Some((1, 2))).run(&|_| {}).unwrap();
        let n = merge(&base.join("merged"), &[base.join("a"), base.join("b")]).unwrap();
        let comparable = |dir: &str| {
            let mut runs: Vec<(String, String, usize, String)> = records(&base.join(dir))
                .into_iter()
                .map(|mut r| {
                    r.result["wall_time_s"] = serde_json::Value::Null;
                    (r.experiment, r.setting, r.repetition, r.result.to_string())
                })
                .collect();
            runs.sort();
            runs
        };
        assert_eq!(n, comparable("whole").len());
        assert_eq!(comparable("merged"), comparable("whole"));
        let _ = std::fs::remove_dir_all(&base);
    }

    fn campaign(dir: &Path, max_runs: Option<usize>) -> Campaign {
        Campaign {
            experiments: vec![Experiment::Table1],
            method: Method::named("tuned").unwrap(),
            baseline: Method::named("baseline").unwrap(),
            sensors: "lab".into(),
            repetitions: Some(1),
            quick: false,
            shard: None,
            jobs: 2,
            out: dir.to_path_buf(),
            max_runs,
            workcell: Arc::new(Workcell::default()),
        }
    }

    fn records(dir: &Path) -> Vec<RunRecord> {
        std::fs::read_to_string(dir.join("runs.jsonl"))
            .unwrap()
            .lines()
            .map(|l| serde_json::from_str(l).unwrap())
            .collect()
    }

    #[test]
    fn a_stopped_campaign_resumes_to_every_run_exactly_once() {
        let dir = std::env::temp_dir().join(format!("blindgrasp-campaign-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        // Two runs, then a kill that tears the last line mid-write.
        let first = campaign(&dir, Some(2)).run(&|_| {}).unwrap();
        assert_eq!((first.planned, first.already_done, first.ran), (4, 0, 2));
        let mut file = OpenOptions::new()
            .append(true)
            .open(dir.join("runs.jsonl"))
            .unwrap();
        file.write_all(b"{\"experiment\":\"table1\",\"setting\":\"ba")
            .unwrap();
        drop(file);
        // The rerun drops the torn line and runs only what is missing.
        let second = campaign(&dir, None).run(&|_| {}).unwrap();
        assert_eq!((second.already_done, second.ran), (2, 2));
        let all = records(&dir);
        let keys: HashSet<_> = all.iter().map(RunRecord::key).collect();
        assert_eq!(all.len(), 4);
        assert_eq!(keys.len(), 4, "a run was stored twice");
        // Nothing left to do.
        let third = campaign(&dir, None).run(&|_| {}).unwrap();
        assert_eq!((third.already_done, third.ran), (4, 0));
        // The results are real runs: the skin method's empty table was scanned to the end.
        let empty = all.iter().find(|r| r.setting == "skin/empty").unwrap();
        assert_eq!(empty.result["objects_total"], 0);
        assert!(empty.result["sim_time_s"].as_f64().unwrap() > 60.0);
        let _ = std::fs::remove_dir_all(&dir);
    }
}

//! Campaigns: every run of some experiments, in parallel, appended to `runs.jsonl` as each
//! finishes, and resumable. Rerunning the same campaign in the same folder skips the runs
//! already there, so a killed campaign loses at most the runs in flight.

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::PathBuf;
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

use blindgrasp_method::{Method, Search};
use blindgrasp_model::scene::{Scene, SensorSettings};

use crate::identity::{Identity, MixedRuns};
use crate::protocol::{Experiment, MethodRole, Setting, scene_of, settings, shard};
use crate::random_tables;
use crate::records::{
    Appender, METHODS_FOLDER, RECORD_VERSION, RecordsError, RunKey, RunRecord, Runs, StoredResult,
    WORLDS_FOLDER,
};
use crate::run::{RunResult, Simulation, failed_run, run_scene};

/// What to run.
#[derive(Debug, Clone, PartialEq)]
pub struct Campaign {
    pub experiments: Vec<Experiment>,
    /// The method every setting runs, but Table I's baseline settings.
    pub method: Method,
    /// Table I's comparison.
    pub baseline: Method,
    /// The sensors every scene runs with.
    pub sensors: Sensors,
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
    /// Which of `random`'s tables.
    pub random_tables: random_tables::Tables,
    /// The cell every run stands in: the workcell (built once) and the world's physics.
    pub simulation: Simulation,
}

#[derive(Debug, thiserror::Error)]
pub enum CampaignError {
    #[error("unknown sensor preset `{name}`, expected one of {}", SensorSettings::PRESET_NAMES.join(", "))]
    UnknownSensors { name: String },
    #[error("{path}: {source}")]
    Io {
        path: String,
        source: std::io::Error,
    },
    #[error(transparent)]
    Records(#[from] RecordsError),
    #[error(
        "{path} holds runs of another campaign ({held}); this one is {this}: use another --out"
    )]
    OtherCampaign {
        path: String,
        held: Box<Identity>,
        this: Box<Identity>,
    },
    #[error("{path} {mixed}: split it before running into it")]
    Mixed { path: String, mixed: MixedRuns },
}

/// A campaign's sensors: their settings and the name its runs are stored under (a preset's,
/// `model::scene::SensorSettings::preset`, or a variant's).
#[derive(Debug, Clone, PartialEq)]
pub struct Sensors {
    pub name: String,
    pub settings: SensorSettings,
}

impl Sensors {
    pub fn preset(name: &str) -> Result<Sensors, CampaignError> {
        let settings =
            SensorSettings::preset(name).ok_or_else(|| CampaignError::UnknownSensors {
                name: name.to_string(),
            })?;
        Ok(Sensors {
            name: name.to_string(),
            settings,
        })
    }
}

/// One run of a campaign, as its runner gets it.
pub struct PlannedRun<'a> {
    pub scene: &'a Scene,
    pub method: &'a Method,
    /// `EXPERIMENT-SETTING-repN-METHOD`, safe as a file name (a recording is named by it).
    pub name: String,
}

/// Makes one run's result.
pub type Runner<'r> = dyn Fn(&PlannedRun) -> RunResult + Sync + 'r;

fn run_name(setting: &Setting, repetition: usize, method: &Method) -> String {
    format!(
        "{}-{}-rep{repetition}-{}",
        setting.experiment.name(),
        setting.id,
        method.name
    )
    .chars()
    .map(|c| match c {
        'a'..='z' | 'A'..='Z' | '0'..='9' | '.' | '_' | '-' | '+' | '@' => c,
        _ => '_',
    })
    .collect()
}

fn planned_run((setting, repetition): &(Setting, usize)) -> crate::planned::PlannedRun {
    crate::planned::PlannedRun {
        experiment: setting.experiment.name().to_string(),
        setting: setting.id.clone(),
        repetition: *repetition,
    }
}

/// How much a campaign did this time.
#[derive(Debug, Clone, PartialEq, Eq)]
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
        let mut planned = std::collections::HashSet::new();
        for &experiment in &self.experiments {
            let mut all = match experiment {
                Experiment::Random => random_tables::settings(
                    &self.simulation.workcell.cell,
                    self.random_tables,
                    random_tables::TABLES,
                ),
                paper => settings(paper),
            };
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
            for setting in all {
                let reps = match (self.quick, self.repetitions) {
                    (_, Some(n)) => n,
                    (true, None) => 1,
                    (false, None) => experiment.repetitions_of(&setting),
                };
                for repetition in 0..reps {
                    // `real` beside the experiments it is drawn from plans each run once.
                    let key = (setting.experiment, setting.id.clone(), repetition);
                    if planned.insert(key) {
                        runs.push((setting.clone(), repetition));
                    }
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
        let world = &self.simulation.world;
        RunKey {
            experiment: setting.experiment.name().to_string(),
            setting: setting.id.clone(),
            repetition,
            method: method.name.clone(),
            method_hash: method.parameters_hash(),
            sensors: self.sensors.name.clone(),
            world: world.name.clone(),
            world_hash: world.parameters_hash(),
            engine: self.simulation.config.engine.name().to_string(),
        }
    }

    /// The scene of one run, with the campaign's sensors.
    pub fn scene_of(&self, setting: &Setting, repetition: usize) -> Scene {
        Scene {
            sensors: self.sensors.settings,
            ..scene_of(setting, repetition)
        }
    }

    /// `out/methods/NAME-HASH.toml` for every method the plan runs and
    /// `out/worlds/NAME-HASH.toml` for its world: what the hashes in `runs.jsonl` stand for.
    fn write_parameters(&self, plan: &[(Setting, usize)]) -> std::io::Result<()> {
        let dir = self.out.join(METHODS_FOLDER);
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
        let world = &self.simulation.world;
        let dir = self.out.join(WORLDS_FOLDER);
        std::fs::create_dir_all(&dir)?;
        let path = dir.join(format!("{}-{}.toml", world.name, world.parameters_hash()));
        std::fs::write(path, world.to_toml())
    }

    /// Runs what is not in `runs.jsonl` yet; `on_run` sees each finished run.
    pub fn run(&self, on_run: &(dyn Fn(&RunRecord) + Sync)) -> Result<Progress, CampaignError> {
        self.run_with(
            &|run| run_scene(run.scene, &self.simulation, run.method),
            on_run,
        )
    }

    /// `run` with `runner` making each run's result: a panic inside it becomes a failed run,
    /// recorded, and the campaign goes on.
    pub fn run_with(
        &self,
        runner: &Runner<'_>,
        on_run: &(dyn Fn(&RunRecord) + Sync),
    ) -> Result<Progress, CampaignError> {
        std::fs::create_dir_all(&self.out).map_err(|source| CampaignError::Io {
            path: self.out.display().to_string(),
            source,
        })?;
        let (appender, existing) = Appender::open(&self.runs_path())?;
        self.refuse_other_campaigns(&existing)?;
        let done = existing.keys();
        let plan = self.plan();
        self.write_parameters(&plan)
            .and_then(|()| crate::planned::add(&self.out, plan.iter().map(planned_run)))
            .map_err(|source| CampaignError::Io {
                path: self.out.display().to_string(),
                source,
            })?;
        let mut pending: Vec<(Setting, usize)> = plan
            .iter()
            .filter(|(s, r)| !done.contains(&self.key_of(s, *r)))
            .cloned()
            .collect();
        let already_done = plan.len() - pending.len();
        if let Some(max) = self.max_runs {
            pending.truncate(max);
        }
        let writer = Mutex::new(appender);
        let next = AtomicUsize::new(0);
        let failure: Mutex<Option<CampaignError>> = Mutex::new(None);
        std::thread::scope(|scope| {
            for _ in 0..self.jobs.max(1) {
                scope.spawn(|| {
                    while let Some((setting, repetition)) =
                        pending.get(next.fetch_add(1, Ordering::SeqCst))
                    {
                        let scene = self.scene_of(setting, *repetition);
                        let record = self.record_of(setting, *repetition, &scene, runner);
                        let written = match writer.lock() {
                            Ok(mut appender) => {
                                appender.append(&record).map_err(CampaignError::from)
                            }
                            Err(_) => Err(CampaignError::Io {
                                path: self.runs_path().display().to_string(),
                                source: std::io::Error::other("a writer panicked"),
                            }),
                        };
                        if let Err(e) = written {
                            if let Ok(mut slot) = failure.lock() {
                                slot.get_or_insert(e);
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

    /// Runs of another method, sensors or world already in the folder: this campaign does not
    /// run beside them.
    fn refuse_other_campaigns(&self, existing: &Runs) -> Result<(), CampaignError> {
        let path = self.runs_path().display().to_string();
        let held =
            Identity::of_records(existing.records.iter().map(|(r, _)| r)).map_err(|mixed| {
                CampaignError::Mixed {
                    path: path.clone(),
                    mixed,
                }
            })?;
        let this = Identity::of_campaign(self);
        match held {
            Some(held) if !held.agrees_with(&this) => Err(CampaignError::OtherCampaign {
                path,
                held: Box::new(held),
                this: Box::new(this),
            }),
            _ => Ok(()),
        }
    }

    /// One run, isolated: a panic in `runner` is a failed run with the panic's message.
    fn record_of(
        &self,
        setting: &Setting,
        repetition: usize,
        scene: &Scene,
        runner: &Runner<'_>,
    ) -> RunRecord {
        let method = self.method_of(setting);
        let run = PlannedRun {
            scene,
            method,
            name: run_name(setting, repetition, method),
        };
        let result = catch_unwind(AssertUnwindSafe(|| runner(&run))).unwrap_or_else(|panic| {
            let message = panic
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| panic.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown".to_string());
            failed_run(
                scene,
                &self.simulation,
                method,
                format!("the run panicked: {message}"),
            )
        });
        RunRecord {
            version: RECORD_VERSION,
            experiment: setting.experiment.name().to_string(),
            setting: setting.id.clone(),
            repetition,
            seed: scene.seed,
            method: result.method.clone(),
            method_hash: result.method_hash.clone(),
            sensors: self.sensors.name.clone(),
            world: result.world.clone(),
            world_hash: result.world_hash.clone(),
            engine: result.engine.clone(),
            result: StoredResult::of(&result),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::records::{Runs, merge};
    use blindgrasp_model::workcell::Workcell;
    use blindgrasp_model::world::World;
    use std::collections::HashSet;
    use std::io::Write;
    use std::path::Path;
    use std::sync::Arc;

    fn campaign(dir: &Path, experiments: Vec<Experiment>, max_runs: Option<usize>) -> Campaign {
        Campaign {
            experiments,
            method: Method::named("tuned").unwrap(),
            baseline: Method::named("baseline").unwrap(),
            sensors: Sensors::preset("lab").unwrap(),
            repetitions: Some(1),
            quick: true,
            shard: None,
            jobs: 2,
            out: dir.to_path_buf(),
            max_runs,
            random_tables: random_tables::Tables::DEFAULT,
            simulation: Simulation::new(&Arc::new(Workcell::default()), World::physical()),
        }
    }

    fn temp(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("blindgrasp-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        dir
    }

    fn records(dir: &Path) -> Vec<RunRecord> {
        Runs::read(&dir.join("runs.jsonl"))
            .unwrap()
            .sorted_records()
    }

    /// The lines of `dir`'s runs.jsonl, sorted, with the wall time (which no two runs share)
    /// blanked in place.
    fn lines_but_wall_time(dir: &Path) -> Vec<String> {
        let text = std::fs::read_to_string(dir.join("runs.jsonl")).unwrap();
        let mut lines: Vec<String> = text
            .lines()
            .map(|line| {
                let at = line.find("\"wall_time_s\":").unwrap() + "\"wall_time_s\":".len();
                let end = at + line[at..].find([',', '}']).unwrap();
                format!("{}{}", &line[..at], &line[end..])
            })
            .collect();
        lines.sort();
        lines
    }

    #[test]
    fn shards_merged_equal_one_unsharded_campaign_byte_for_byte() {
        let base = temp("shards");
        let sharded = |out: PathBuf, shard| Campaign {
            shard,
            ..campaign(&out, vec![Experiment::Table1, Experiment::Shape], None)
        };
        sharded(base.join("whole"), None).run(&|_| {}).unwrap();
        sharded(base.join("a"), Some((0, 2))).run(&|_| {}).unwrap();
        sharded(base.join("b"), Some((1, 2))).run(&|_| {}).unwrap();
        let (n, bad) = merge(&base.join("merged"), &[base.join("a"), base.join("b")]).unwrap();
        assert!(bad.is_empty());
        assert_eq!(n, records(&base.join("whole")).len());
        assert_eq!(
            lines_but_wall_time(&base.join("merged")),
            lines_but_wall_time(&base.join("whole"))
        );
        // Each shard asked for its slice; merged, they asked for the whole.
        let plan = |dir: &str| crate::planned::read(&base.join(dir)).unwrap().unwrap();
        assert_eq!(plan("merged"), plan("whole"));
        assert!(plan("a").len() < plan("whole").len());
        let _ = std::fs::remove_dir_all(&base);
    }

    #[test]
    fn a_stopped_campaign_resumes_to_every_run_exactly_once() {
        let dir = temp("campaign");
        let table1 = || campaign(&dir, vec![Experiment::Table1], None);
        // Two runs, then a kill that tears the last line mid-write.
        let first = Campaign {
            max_runs: Some(2),
            ..table1()
        }
        .run(&|_| {})
        .unwrap();
        assert_eq!((first.planned, first.already_done, first.ran), (4, 0, 2));
        let mut file = std::fs::OpenOptions::new()
            .append(true)
            .open(dir.join("runs.jsonl"))
            .unwrap();
        file.write_all(b"{\"experiment\":\"table1\",\"setting\":\"ba")
            .unwrap();
        drop(file);
        // The rerun drops the torn line and runs only what is missing.
        let second = table1().run(&|_| {}).unwrap();
        assert_eq!((second.already_done, second.ran), (2, 2));
        let all = records(&dir);
        let keys: HashSet<_> = all.iter().map(RunRecord::key).collect();
        assert_eq!(all.len(), 4);
        assert_eq!(keys.len(), 4, "a run was stored twice");
        let third = table1().run(&|_| {}).unwrap();
        assert_eq!((third.already_done, third.ran), (4, 0));
        // The results are real runs: the skin method's empty table was scanned to the end.
        let empty = all.iter().find(|r| r.setting == "skin/empty").unwrap();
        assert_eq!(empty.result.view.objects_total, 0);
        assert!(empty.result.view.sim_time_s.unwrap() > 60.0);
        // Another method's runs are another campaign's: refused, nothing run, nothing written.
        let paper = Campaign {
            method: Method::named("paper").unwrap(),
            ..table1()
        }
        .run(&|_| {})
        .unwrap_err();
        let message = paper.to_string();
        assert!(
            message.contains("holds runs of another campaign (method tuned "),
            "{message}"
        );
        assert!(message.contains("this one is method paper "), "{message}");
        assert_eq!(records(&dir).len(), 4);
        let noisy = Campaign {
            sensors: Sensors::preset("noisy-ft").unwrap(),
            ..table1()
        };
        assert!(matches!(
            noisy.run(&|_| {}),
            Err(CampaignError::OtherCampaign { .. })
        ));
        // Nor the same campaign on another engine: refused before anything runs.
        let mut other_engine = table1();
        other_engine.simulation.config.engine = blindgrasp_sim::Engine::Mujoco;
        let refused = other_engine.run(&|_| {}).unwrap_err().to_string();
        assert!(refused.contains("engine mujoco"), "{refused}");
        assert_eq!(records(&dir).len(), 4);
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn a_panicking_run_is_recorded_as_failed_and_the_campaign_goes_on() {
        let dir = temp("panic");
        let shape = campaign(&dir, vec![Experiment::Shape], None);
        let progress = shape
            .run_with(
                &|run| {
                    if run.scene.objects[0].model.kind.name() == "wood_block" {
                        panic!("a solver blew up");
                    }
                    let simulation =
                        Simulation::new(&Arc::new(Workcell::default()), World::physical());
                    failed_run(
                        run.scene,
                        &simulation,
                        run.method,
                        "not simulated in this test".into(),
                    )
                },
                &|_| {},
            )
            .unwrap();
        assert_eq!(progress.ran, 4);
        let all = records(&dir);
        assert_eq!(all.len(), 4);
        let failures: Vec<&str> = all
            .iter()
            .filter_map(|r| r.result.view.failure.as_deref())
            .filter(|f| f.contains("panicked: a solver blew up"))
            .collect();
        assert_eq!(failures.len(), 1, "{all:?}");
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn runs_of_configurations_the_cell_cannot_run_fail_and_the_campaign_finishes() {
        let dir = temp("refused");
        let shape = campaign(&dir, vec![Experiment::Shape], None);
        // Built in code, past the file's validation: the run itself must refuse them.
        let mut too_high = shape.method.clone();
        too_high.config.motion.travel_height_m = 1e9;
        let mut too_wide = shape.method.clone();
        too_wide.config.scan.as_mut().unwrap().pad_margin_m = 1e4;
        let started = AtomicUsize::new(0);
        let progress = shape
            .run_with(
                &|run| {
                    let method = match started.fetch_add(1, Ordering::SeqCst) {
                        0 => &too_high,
                        1 => &too_wide,
                        _ => run.method,
                    };
                    run_scene(run.scene, &shape.simulation, method)
                },
                &|_| {},
            )
            .unwrap();
        assert_eq!(progress.ran, 4);
        let all = records(&dir);
        let refused: Vec<&str> = all
            .iter()
            .filter_map(|r| r.result.view.failure.as_deref())
            .filter(|f| f.starts_with("the configuration was refused: "))
            .collect();
        assert_eq!(refused.len(), 2, "{refused:?}");
        assert!(refused.iter().any(|f| f.contains("motion.travel_height_m")));
        assert!(refused.iter().any(|f| f.contains("scan.pad_margin_m")));
        let placed: usize = all.iter().map(|r| r.result.view.placed()).sum();
        assert!(placed >= 1, "the valid runs ran: {all:?}");
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn random_tables_are_planned_with_the_campaigns_object_count() {
        let dir = temp("random-plan");
        let random = Campaign {
            random_tables: random_tables::Tables {
                objects: 7,
                ..random_tables::Tables::DEFAULT
            },
            ..campaign(&dir, vec![Experiment::Random], None)
        };
        let plan = random.plan();
        assert_eq!(plan.len(), 4, "--quick: four tables, once");
        for (setting, repetition) in &plan {
            assert_eq!(setting.objects.len(), 7, "{}", setting.id);
            assert!(setting.id.starts_with("n7/"), "{}", setting.id);
            let scene = random.scene_of(setting, *repetition);
            assert_eq!(
                scene.validate_placement(&random.simulation.workcell.cell),
                Ok(())
            );
        }
        let full = Campaign {
            quick: false,
            repetitions: None,
            ..random
        };
        assert_eq!(full.plan().len(), random_tables::TABLES);
    }
}

//! `--record`: MCAP recordings of a run or of a campaign's runs, and `run --cell --out DIR`'s
//! `run.mcap`. Without the cargo feature `record` the flags stay, and say that this binary
//! cannot record; a cell run says it wrote no recording.

use std::path::{Path, PathBuf};

use blindgrasp_experiments::campaign::Campaign;
use blindgrasp_experiments::campaign::Progress;
use blindgrasp_experiments::records::RunRecord;
use blindgrasp_experiments::{RunResult, Simulation};
use blindgrasp_method::Method;
use blindgrasp_model::scene::Scene;

use crate::Failure;

/// Which of a campaign's runs to keep, and where.
#[cfg_attr(not(feature = "record"), allow(dead_code))]
pub struct CampaignRequest {
    keep_all: bool,
    dir: PathBuf,
}

/// `--record failures|all DIR`.
pub fn parse_campaign_request(
    values: Option<&[String]>,
) -> Result<Option<CampaignRequest>, Failure> {
    let Some([which, dir]) = values else {
        return Ok(None);
    };
    let keep_all = match which.as_str() {
        "failures" => false,
        "all" => true,
        other => {
            return Err(Failure::Input(format!(
                "--record: `{other}`, expected failures or all, then the folder"
            )));
        }
    };
    let dir = PathBuf::from(dir);
    crate::output_folder("--record", &dir)?;
    Ok(Some(CampaignRequest { keep_all, dir }))
}

#[cfg(feature = "record")]
mod enabled {
    use super::*;
    use blindgrasp_experiments::record::{
        Attachment, CampaignRecorder, Keep, RecordError, Recording, partial_path,
    };
    use blindgrasp_experiments::run::COMMIT;
    use blindgrasp_hardware::tap::Tap;
    use blindgrasp_method::{Observer, RunLog, TimedEvent};
    use blindgrasp_model::workcell::Workcell;
    use std::sync::Arc;

    /// A cell run's recording, `run.mcap` in the run's folder once it is closed.
    pub struct CellRecording {
        recording: Recording,
        path: PathBuf,
        workcell: Arc<Workcell>,
    }

    impl CellRecording {
        pub fn start(dir: &Path, workcell: &Arc<Workcell>) -> Result<Option<Self>, Failure> {
            let path = dir.join("run.mcap");
            let recording = Recording::create(&partial_path(&path), workcell, Vec::new())
                .map_err(|e| Failure::Input(format!("--out {e}")))?;
            Ok(Some(CellRecording {
                recording,
                path,
                workcell: Arc::clone(workcell),
            }))
        }

        pub fn tap(&self) -> Box<dyn Tap> {
            Box::new(self.recording.clone())
        }

        /// Closes the recording at `end_time_s` with the files that say what ran on what.
        pub fn finish(
            self,
            end_time_s: f64,
            log: &RunLog,
            method: &Method,
            cell_toml: String,
        ) -> Result<String, anyhow::Error> {
            let log_json = serde_json::to_string_pretty(log)?;
            let attachments = vec![
                Attachment::urdf(&self.workcell),
                Attachment::toml("method.toml", method.to_toml()),
                Attachment::toml("cell.toml", cell_toml),
                Attachment::json("log.json", log_json),
            ];
            let metadata = [
                ("method", method.name.clone()),
                ("method_hash", method.parameters_hash()),
                ("commit", COMMIT.to_string()),
                ("backend", "cell".to_string()),
            ];
            let stats = self.recording.close(end_time_s, attachments, &metadata)?;
            std::fs::rename(partial_path(&self.path), &self.path)
                .map_err(|e| anyhow::anyhow!("{}: {e}", self.path.display()))?;
            Ok(format!(
                "recorded {} ({} messages, {:.1} MB)",
                self.path.display(),
                stats.messages,
                stats.bytes as f64 / 1e6
            ))
        }
    }

    impl<R> Observer<R> for CellRecording {
        fn on_event(&mut self, robot: &R, event: &TimedEvent) {
            self.recording.on_event(robot, event);
        }
    }

    /// One run into `path`, written beside it as `path.partial` and renamed once closed, so
    /// that a killed run leaves `path` as it was; the note says what was written, or the
    /// recording's own failure.
    pub fn run_recorded(
        simulation: &Simulation,
        scene: &Scene,
        method: &Method,
        path: &Path,
    ) -> Result<(RunResult, Result<Option<String>, anyhow::Error>), Failure> {
        let partial = partial_path(path);
        // Errors name the file the user asked for.
        let named = |e: RecordError| RecordError {
            path: path.display().to_string(),
            ..e
        };
        let recording = Recording::of_scene(&partial, simulation, scene)
            .map_err(|e| Failure::Input(format!("--record {}", named(e))))?;
        let (result, closed) = recording.run(simulation, scene, method);
        let closed = closed
            .map_err(|e| anyhow::Error::from(named(e)))
            .and_then(|stats| {
                std::fs::rename(&partial, path)
                    .map(|()| stats)
                    .map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))
            });
        if closed.is_err() {
            let _ = std::fs::remove_file(&partial);
        }
        let note = closed.map(|stats| {
            Some(format!(
                "recorded {} ({} messages, {:.1} MB)",
                path.display(),
                stats.messages,
                stats.bytes as f64 / 1e6
            ))
        });
        Ok((result, note))
    }

    pub fn run_campaign(
        campaign: &Campaign,
        request: CampaignRequest,
        on_run: &(dyn Fn(&RunRecord) + Sync),
    ) -> Result<(Progress, Option<String>), Failure> {
        let keep = if request.keep_all {
            Keep::All
        } else {
            Keep::Failures
        };
        let recorder = CampaignRecorder::new(&request.dir, keep, &campaign.simulation);
        let progress = campaign
            .run_with(&|run| recorder.run(run), on_run)
            .map_err(crate::campaign_failure)?;
        let problems = recorder.problems.into_inner().unwrap_or_default();
        for problem in &problems {
            eprintln!("warning: {}", crate::one_line(problem));
        }
        let note = format!(
            "kept {} recordings in {}{}",
            recorder.kept.into_inner(),
            request.dir.display(),
            if problems.is_empty() {
                String::new()
            } else {
                format!(", {} failed", problems.len())
            }
        );
        Ok((progress, Some(note)))
    }
}

#[cfg(not(feature = "record"))]
mod enabled {
    use super::*;
    use blindgrasp_hardware::tap::Tap;
    use blindgrasp_method::{Observer, RunLog, TimedEvent};
    use blindgrasp_model::workcell::Workcell;
    use std::sync::Arc;

    /// No recording in this build: there is never one.
    pub enum CellRecording {}

    impl CellRecording {
        pub fn start(_: &Path, _: &Arc<Workcell>) -> Result<Option<Self>, Failure> {
            Ok(None)
        }

        pub fn tap(&self) -> Box<dyn Tap> {
            match *self {}
        }

        pub fn finish(
            self,
            _: f64,
            _: &RunLog,
            _: &Method,
            _: String,
        ) -> Result<String, anyhow::Error> {
            match self {}
        }
    }

    impl<R> Observer<R> for CellRecording {
        fn on_event(&mut self, _: &R, _: &TimedEvent) {
            match *self {}
        }
    }

    fn not_built() -> Failure {
        Failure::Input(
            "--record: this binary was built without recording (cargo feature `record`)".into(),
        )
    }

    pub fn run_recorded(
        _: &Simulation,
        _: &Scene,
        _: &Method,
        _: &Path,
    ) -> Result<(RunResult, Result<Option<String>, anyhow::Error>), Failure> {
        Err(not_built())
    }

    pub fn run_campaign(
        _: &Campaign,
        _: CampaignRequest,
        _: &(dyn Fn(&RunRecord) + Sync),
    ) -> Result<(Progress, Option<String>), Failure> {
        Err(not_built())
    }
}

pub use enabled::{CellRecording, run_campaign, run_recorded};

//! A run as an MCAP recording that Foxglove, Lichtblick or Rerun replays: the arm's frames and
//! joints, the cell and its objects as they truly are, every skin and wrist sample, and what
//! the method did and believed. Stamped in simulated time (log time and message stamps alike),
//! in ROS conventions (REP 103/105: `base_link`, z up, SI units). Topics (README, "Recordings"):
//!
//! | topic | schema | rate |
//! |---|---|---|
//! | `/tf` | `foxglove.FrameTransforms` | every skin sample (30 Hz) |
//! | `/joint_states` | `foxglove.JointStates` | 30 Hz |
//! | `/scene` | `foxglove.SceneUpdate`: table, basket, floor, objects | 30 Hz |
//! | `/skin/pads` | `foxglove.SceneUpdate`: the pads coloured by value | 30 Hz |
//! | `/skin/v1` | `skin.Skin` (ours): each pad's value and touch | 30 Hz |
//! | `/wrench/v1` | `wrench.Wrench` (ours): the wrist force and torque | every sample (500 Hz) |
//! | `/method` | `foxglove.Log`: phases and events | as they happen |
//! | `/method/scene` | `foxglove.SceneUpdate`: areas, sweeps, contacts, rays, centres, grasps | as they happen |
//! | `/method/map` | `foxglove.Grid`: the table map, where the pads and the probe swept | after each pan, silent descent and sweep |
//! | `/robot_description` | `std_msgs/msg/String` (JSON): the URDF | once, at 0 s |
//!
//! Attachments: `robot.urdf`, `scene.toml`, `method.toml` and `world.toml` (with them
//! `blindgrasp run` runs the same run again), `result.json`.
//! Recording only watches: a run's result is the same with or without it.

mod custom;
mod messages;
pub mod robot_model;

use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

use foxglove::Encode;
use foxglove::messages::{FrameTransforms, Grid, JointStates, Log, SceneUpdate, log::Level};
use mcap::records::MessageHeader;
use serde_json::json;

use blindgrasp_hardware::tap::{CellState, Tap};
use blindgrasp_hardware::{SkinReading, Wrench};
use blindgrasp_method::map::TableMap;
use blindgrasp_method::{Event, Method, Observer, TimedEvent};
use blindgrasp_model::objects::ObjectModel;
use blindgrasp_model::scene::Scene;
use blindgrasp_model::workcell::Workcell;

use crate::run::{RunResult, Simulation, run_observed};
use messages::{
    cell_scene, joint_states, map_grid, method_scene, nanos, skin_scene, stamp, transforms,
};

#[derive(Debug, thiserror::Error)]
#[error("recording {path}: {message}")]
pub struct RecordError {
    pub path: String,
    pub message: String,
}

/// What a finished recording holds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RecordingStats {
    pub messages: u64,
    pub bytes: u64,
}

const STRING_SCHEMA: &str =
    r#"{"title":"std_msgs/msg/String","type":"object","properties":{"data":{"type":"string"}}}"#;

struct Channels {
    tf: u16,
    joint_states: u16,
    scene: u16,
    skin_pads: u16,
    skin: u16,
    wrench: u16,
    method_log: u16,
    method_scene: u16,
    method_map: u16,
    robot_description: u16,
}

/// Where a recording to `path` is written until it is closed: beside its final name, so a
/// crash leaves no half recording under it, nor overwrites one there.
pub fn partial_path(path: &Path) -> PathBuf {
    let mut partial = path.as_os_str().to_owned();
    partial.push(".partial");
    PathBuf::from(partial)
}

/// A recording being written.
struct Writing {
    path: PathBuf,
    writer: mcap::Writer<BufWriter<File>>,
    channels: Channels,
    workcell: Arc<Workcell>,
    models: Vec<ObjectModel>,
    messages: u64,
    events: usize,
    /// The table map as the method builds it, from the same events.
    map: TableMap,
    /// The first write that failed; the run goes on, the recording is reported broken.
    error: Option<String>,
    /// Closed: later samples (a robot still streaming) are not written.
    closed: bool,
}

/// A file the recording carries: its name, media type and text.
pub struct Attachment {
    pub name: &'static str,
    pub media_type: &'static str,
    pub text: String,
}

/// An open recording of one run. Its clones write to the same file: one is the robot's tap,
/// one the method's observer, whichever backend the robot is.
#[derive(Clone)]
pub struct Recording(Arc<Mutex<Writing>>);

impl Recording {
    /// A new recording at `path` of a run in `workcell` whose objects (if anybody knows them)
    /// are `models`, with the robot's description at 0 s.
    pub fn create(
        path: &Path,
        workcell: &Arc<Workcell>,
        models: Vec<ObjectModel>,
    ) -> Result<Recording, RecordError> {
        let fail = |message: String| RecordError {
            path: path.display().to_string(),
            message,
        };
        let file = File::create(path).map_err(|e| fail(e.to_string()))?;
        let options = mcap::WriteOptions::new()
            // LZ4's fast level: a third the size of no compression, for a third more
            // instructions per run (HC levels: 12 % smaller, twice the run's time; BENCHMARKS.md).
            .compression(Some(mcap::Compression::Lz4))
            .compression_level(0)
            .library(concat!("blindgrasp ", env!("CARGO_PKG_VERSION")));
        let mut writer = options
            .create(BufWriter::new(file))
            .map_err(|e| fail(e.to_string()))?;
        let channels = Channels::add(&mut writer).map_err(|e| fail(e.to_string()))?;
        let mut writing = Writing {
            path: path.to_path_buf(),
            writer,
            channels,
            workcell: Arc::clone(workcell),
            models,
            messages: 0,
            events: 0,
            map: TableMap::new(workcell),
            error: None,
            closed: false,
        };
        let urdf = robot_model::urdf(workcell);
        let description = json!({ "data": urdf }).to_string();
        writing.write(
            writing.channels.robot_description,
            0.0,
            description.as_bytes(),
        );
        Ok(Recording(Arc::new(Mutex::new(writing))))
    }

    /// A new recording at `path` of a simulated run of `scene`.
    pub fn of_scene(
        path: &Path,
        simulation: &Simulation,
        scene: &Scene,
    ) -> Result<Recording, RecordError> {
        let models = scene.objects.iter().map(|o| o.model.clone()).collect();
        Recording::create(path, &simulation.workcell, models)
    }

    /// Runs `method` on `scene` in `simulation` into this recording, and closes it with the
    /// files that run it again.
    pub fn run(
        self,
        simulation: &Simulation,
        scene: &Scene,
        method: &Method,
    ) -> (RunResult, Result<RecordingStats, RecordError>) {
        let tap = Box::new(self.clone());
        let result = run_observed(scene, simulation, method, Some(tap), &mut self.clone());
        let result_json = serde_json::to_string_pretty(&result).unwrap_or_default();
        let attachments = vec![
            Attachment::urdf(&simulation.workcell),
            Attachment::toml("scene.toml", scene.to_toml()),
            Attachment::toml("method.toml", method.to_toml()),
            Attachment::toml("world.toml", simulation.world.to_toml()),
            Attachment::json("result.json", result_json),
        ];
        let metadata = [
            ("method", result.method.clone()),
            ("method_hash", result.method_hash.clone()),
            ("world", result.world.clone()),
            ("world_hash", result.world_hash.clone()),
            ("engine", result.engine.clone()),
            ("commit", result.commit.clone()),
            ("seed", result.seed.to_string()),
        ];
        let closed = self.close(result.sim_time_s, attachments, &metadata);
        (result, closed)
    }

    /// Ends the recording at `end_time_s` with `attachments` and the `metadata` pairs; what
    /// its clones write after this is dropped.
    pub fn close(
        &self,
        end_time_s: f64,
        attachments: Vec<Attachment>,
        metadata: &[(&str, String)],
    ) -> Result<RecordingStats, RecordError> {
        self.writing().close(end_time_s, attachments, metadata)
    }

    fn writing(&self) -> std::sync::MutexGuard<'_, Writing> {
        self.0
            .lock()
            .unwrap_or_else(|poisoned| poisoned.into_inner())
    }
}

impl Attachment {
    pub fn urdf(workcell: &Workcell) -> Attachment {
        Attachment {
            name: "robot.urdf",
            media_type: "application/xml",
            text: robot_model::urdf(workcell),
        }
    }

    pub fn toml(name: &'static str, text: String) -> Attachment {
        Attachment {
            name,
            media_type: "application/toml",
            text,
        }
    }

    pub fn json(name: &'static str, text: String) -> Attachment {
        Attachment {
            name,
            media_type: "application/json",
            text,
        }
    }
}

impl Writing {
    fn close(
        &mut self,
        end_time_s: f64,
        attachments: Vec<Attachment>,
        metadata: &[(&str, String)],
    ) -> Result<RecordingStats, RecordError> {
        let fail = |message: String| RecordError {
            path: self.path.display().to_string(),
            message,
        };
        if self.closed {
            return Err(fail("closed twice".into()));
        }
        self.closed = true;
        let end_ns = nanos(end_time_s);
        let mut outcome: Result<(), String> = self.error.take().map_or(Ok(()), Err);
        for attachment in attachments {
            if outcome.is_ok() {
                outcome = self
                    .writer
                    .attach(&mcap::Attachment {
                        log_time: end_ns,
                        create_time: end_ns,
                        name: attachment.name.into(),
                        media_type: attachment.media_type.into(),
                        data: attachment.text.into_bytes().into(),
                    })
                    .map_err(|e| e.to_string());
            }
        }
        let metadata = metadata
            .iter()
            .map(|(key, value)| (key.to_string(), value.clone()))
            .collect();
        if outcome.is_ok() {
            outcome = self
                .writer
                .write_metadata(&mcap::records::Metadata {
                    name: "blindgrasp".into(),
                    metadata,
                })
                .map_err(|e| e.to_string());
        }
        let finished = outcome.and_then(|()| self.writer.finish().map_err(|e| e.to_string()));
        finished.map_err(fail)?;
        let bytes = std::fs::metadata(&self.path)
            .map_err(|e| fail(e.to_string()))?
            .len();
        Ok(RecordingStats {
            messages: self.messages,
            bytes,
        })
    }

    fn write(&mut self, channel_id: u16, time_s: f64, data: &[u8]) {
        if self.error.is_some() || self.closed {
            return;
        }
        let time_ns = nanos(time_s);
        let header = MessageHeader {
            channel_id,
            sequence: self.messages as u32,
            log_time: time_ns,
            publish_time: time_ns,
        };
        match self.writer.write_to_known_channel(&header, data) {
            Ok(()) => self.messages += 1,
            Err(e) => self.error = Some(e.to_string()),
        }
    }

    fn write_encoded(&mut self, channel_id: u16, time_s: f64, message: &impl Encode) {
        let mut data = Vec::with_capacity(message.encoded_len().unwrap_or(256));
        match message.encode(&mut data) {
            Ok(()) => self.write(channel_id, time_s, &data),
            Err(e) => self.error = self.error.take().or(Some(e.to_string())),
        }
    }

    fn skin_sample(&mut self, reading: &SkinReading, state: &CellState) {
        let t = reading.time_s;
        let c = &self.channels;
        let (tf, joints, scene, pads, skin) = (c.tf, c.joint_states, c.scene, c.skin_pads, c.skin);
        let frames = transforms(&self.workcell, t, &state.joints, state.finger_openings_m);
        self.write_encoded(tf, t, &frames);
        let states = joint_states(t, &state.joints, state.finger_openings_m);
        self.write_encoded(joints, t, &states);
        let cell = cell_scene(&self.workcell, t, &self.models, state.objects);
        self.write_encoded(scene, t, &cell);
        let coloured = skin_scene(&self.workcell, reading);
        self.write_encoded(pads, t, &coloured);
        let values = custom::Skin {
            timestamp: stamp(t),
            value: reading
                .pads
                .iter()
                .map(|p| p.value.unwrap_or(f64::NAN))
                .collect(),
            lost: reading.pads.iter().map(|p| p.value.is_none()).collect(),
            touched: reading.pads.iter().map(|p| p.touched).collect(),
            touch_threshold: self.workcell.skin.touch_threshold,
        };
        self.write_encoded(skin, t, &values);
    }

    fn wrench_sample(&mut self, reading: &Wrench) {
        let message = custom::Wrench {
            timestamp: stamp(reading.time_s),
            frame_id: robot_model::BASE_FRAME.into(),
            force_n: messages::vector(&reading.force_n),
            torque_nm: messages::vector(&reading.torque_nm),
        };
        self.write_encoded(self.channels.wrench, reading.time_s, &message);
    }

    fn event(&mut self, event: &TimedEvent) {
        let t = event.time_s;
        let level = match event.event {
            Event::GaveUp | Event::SweepBlocked { .. } | Event::GraspUnreachable { .. } => {
                Level::Warning
            }
            _ => Level::Info,
        };
        let log = Log {
            timestamp: Some(stamp(t)),
            level: level as i32,
            message: serde_json::to_string(&event.event).unwrap_or_default(),
            name: "method".into(),
            ..Default::default()
        };
        self.write_encoded(self.channels.method_log, t, &log);
        if let Some(update) = method_scene(t, self.events, &event.event) {
            self.write_encoded(self.channels.method_scene, t, &update);
        }
        self.map.observe(&event.event);
        if matches!(
            event.event,
            Event::Pan { .. } | Event::Descent { touched: false, .. } | Event::Sweep { .. }
        ) {
            let grid = map_grid(t, &self.map);
            self.write_encoded(self.channels.method_map, t, &grid);
        }
        self.events += 1;
    }
}

impl Channels {
    fn add(writer: &mut mcap::Writer<BufWriter<File>>) -> mcap::McapResult<Channels> {
        let string_schema = writer.add_schema(
            "std_msgs/msg/String",
            "jsonschema",
            STRING_SCHEMA.as_bytes(),
        )?;
        Ok(Channels {
            tf: channel::<FrameTransforms>(writer, "/tf")?,
            joint_states: channel::<JointStates>(writer, "/joint_states")?,
            scene: channel::<SceneUpdate>(writer, "/scene")?,
            skin_pads: channel::<SceneUpdate>(writer, "/skin/pads")?,
            skin: channel::<custom::Skin>(writer, "/skin/v1")?,
            wrench: channel::<custom::Wrench>(writer, "/wrench/v1")?,
            method_log: channel::<Log>(writer, "/method")?,
            method_scene: channel::<SceneUpdate>(writer, "/method/scene")?,
            method_map: channel::<Grid>(writer, "/method/map")?,
            robot_description: writer.add_channel(
                string_schema,
                "/robot_description",
                "json",
                &BTreeMap::new(),
            )?,
        })
    }
}

/// A channel for messages of type `T`, with its schema.
fn channel<T: Encode>(
    writer: &mut mcap::Writer<BufWriter<File>>,
    topic: &str,
) -> mcap::McapResult<u16> {
    let schema = T::get_schema().expect("Foxglove's and our derived schemas are known");
    let id = writer.add_schema(&schema.name, &schema.encoding, &schema.data)?;
    writer.add_channel(id, topic, &T::get_message_encoding(), &BTreeMap::new())
}

impl Tap for Recording {
    fn skin_sample(&mut self, reading: &SkinReading, state: &CellState) {
        self.writing().skin_sample(reading, state);
    }
    fn wrench_sample(&mut self, reading: &Wrench) {
        self.writing().wrench_sample(reading);
    }
}

impl<R> Observer<R> for Recording {
    fn on_event(&mut self, _: &R, event: &TimedEvent) {
        self.writing().event(event);
    }
}

/// Which runs of a campaign keep their recording.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Keep {
    /// The runs that did not place every object (or failed).
    Failures,
    All,
}

/// A campaign's runner that records each run into `dir/NAME.mcap` and keeps what `keep`
/// asks for. A recording that fails does not fail the run: it is said in `problems`.
pub struct CampaignRecorder {
    pub dir: PathBuf,
    pub keep: Keep,
    pub simulation: Simulation,
    pub kept: std::sync::atomic::AtomicUsize,
    pub problems: std::sync::Mutex<Vec<String>>,
}

impl CampaignRecorder {
    pub fn new(dir: &Path, keep: Keep, simulation: &Simulation) -> CampaignRecorder {
        CampaignRecorder {
            dir: dir.to_path_buf(),
            keep,
            simulation: simulation.clone(),
            kept: Default::default(),
            problems: Default::default(),
        }
    }

    pub fn run(&self, run: &crate::campaign::PlannedRun) -> RunResult {
        let path = self.dir.join(format!("{}.mcap", run.name));
        let partial = partial_path(&path);
        let (result, closed) = match Recording::of_scene(&partial, &self.simulation, run.scene) {
            Ok(recording) => recording.run(&self.simulation, run.scene, run.method),
            Err(e) => {
                self.problem(e.to_string());
                return crate::run::run_scene(run.scene, &self.simulation, run.method);
            }
        };
        let lost_one = result.failure.is_some() || result.objects_placed < result.objects_total;
        let keep = self.keep == Keep::All || lost_one;
        let moved = match (&closed, keep) {
            (Ok(_), true) => std::fs::rename(&partial, &path),
            _ => std::fs::remove_file(&partial),
        };
        if let Err(e) = closed {
            self.problem(e.to_string());
        } else if let Err(e) = moved {
            self.problem(format!("{}: {e}", path.display()));
        } else if keep {
            self.kept.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        }
        result
    }

    fn problem(&self, message: String) {
        if let Ok(mut problems) = self.problems.lock() {
            problems.push(message);
        }
    }
}

//! `runs.jsonl`: one run record per line, and the only code that appends, reads and merges
//! it. Nothing here ever deletes a record: only a torn final line (a kill mid-write) is cut,
//! any other line that is not a record is reported with its number and left where it is.

use std::collections::HashSet;
use std::fs::{File, OpenOptions, TryLockError};
use std::io::{Read, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::run::RunResult;
use blindgrasp_sim::Engine;

/// Written into every record; records without one are from before versions (0).
pub const RECORD_VERSION: u32 = 1;

/// One run as stored: one line of `runs.jsonl`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunRecord {
    #[serde(default)]
    pub version: u32,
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
    /// The world's name and values hash (as in `result`); empty in records written before the
    /// world was data, whose physics no world reproduces.
    #[serde(default)]
    pub world: String,
    #[serde(default)]
    pub world_hash: String,
    /// The physics engine (as in `result`); records written before there were two ran on
    /// the default one.
    #[serde(default = "default_engine")]
    pub engine: String,
    /// The `RunResult`, as written, with the fields summaries read typed.
    pub result: StoredResult,
}

/// A stored `RunResult`: the whole of it as written, and the fields summaries read, typed and
/// checked when the record is read (a record whose fields have the wrong types is a bad line).
/// Fields added to results over time have the defaults their absence meant.
#[derive(Debug, Clone, PartialEq)]
pub struct StoredResult {
    pub raw: serde_json::Value,
    pub view: ResultView,
}

#[derive(Debug, Clone, PartialEq, Default, Deserialize)]
pub struct ResultView {
    #[serde(default)]
    pub commit: Option<String>,
    #[serde(default)]
    pub failure: Option<String>,
    #[serde(default)]
    pub sim_time_s: Option<f64>,
    #[serde(default)]
    pub objects_total: usize,
    #[serde(default)]
    pub objects_in_basket: usize,
    /// Absent before placing was told apart from pushing in.
    #[serde(default)]
    pub objects_placed: Option<usize>,
    #[serde(default)]
    pub objects: Vec<ObjectView>,
}

#[derive(Debug, Clone, PartialEq, Default, Deserialize)]
pub struct ObjectView {
    #[serde(default)]
    pub found: bool,
    #[serde(default)]
    pub met_s: Option<f64>,
    #[serde(default)]
    pub in_basket: bool,
    #[serde(default)]
    pub grasp_attempts: usize,
    #[serde(default)]
    pub pushed_in: bool,
    /// `judge::Outcome`'s name; absent before the judge.
    #[serde(default)]
    pub outcome: Option<String>,
    #[serde(default)]
    pub problem: Option<ProblemView>,
}

#[derive(Debug, Clone, PartialEq, Deserialize)]
pub struct ProblemView {
    /// `judge::Cause`'s name.
    pub cause: String,
}

impl ResultView {
    /// Objects placed by the gripper; before the judge, the basket's count.
    pub fn placed(&self) -> usize {
        self.objects_placed.unwrap_or(self.objects_in_basket)
    }
}

impl ObjectView {
    pub fn placed(&self) -> bool {
        match &self.outcome {
            Some(outcome) => outcome == "placed",
            None => self.in_basket,
        }
    }
}

impl StoredResult {
    pub fn from_value(raw: serde_json::Value) -> Result<StoredResult, serde_json::Error> {
        let view = ResultView::deserialize(&raw)?;
        Ok(StoredResult { raw, view })
    }

    pub fn of(result: &RunResult) -> StoredResult {
        let raw = serde_json::to_value(result).expect("a run result serializes");
        StoredResult::from_value(raw).expect("a run result has its own fields' types")
    }
}

impl Serialize for StoredResult {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        self.raw.serialize(serializer)
    }
}

impl<'de> Deserialize<'de> for StoredResult {
    fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        let raw = serde_json::Value::deserialize(deserializer)?;
        StoredResult::from_value(raw).map_err(serde::de::Error::custom)
    }
}

fn lab_sensors() -> String {
    "lab".to_string()
}

fn default_engine() -> String {
    Engine::default().name().to_string()
}

/// What identifies a run: the same setting and repetition by the same method and parameters
/// with the same sensors in the same world on the same engine. Ordered field by field, as records are sorted.
#[derive(Debug, Clone, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct RunKey {
    pub experiment: String,
    pub setting: String,
    pub repetition: usize,
    pub method: String,
    pub method_hash: String,
    pub sensors: String,
    pub world: String,
    pub world_hash: String,
    pub engine: String,
}

impl RunRecord {
    pub fn key(&self) -> RunKey {
        RunKey {
            experiment: self.experiment.clone(),
            setting: self.setting.clone(),
            repetition: self.repetition,
            method: self.method.clone(),
            method_hash: self.method_hash.clone(),
            sensors: self.sensors.clone(),
            world: self.world.clone(),
            world_hash: self.world_hash.clone(),
            engine: self.engine.clone(),
        }
    }
}

/// A line that is not a run record.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct BadLine {
    /// 1-based.
    pub line: usize,
    pub problem: String,
}

impl std::fmt::Display for BadLine {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "line {}: {} (left in place, not counted)",
            self.line, self.problem
        )
    }
}

/// A whole `runs.jsonl`, read.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Runs {
    /// Every record once, in file order, with its line as written (a later copy of a key is
    /// a duplicate and is left out).
    pub records: Vec<(RunRecord, String)>,
    pub bad_lines: Vec<BadLine>,
    pub duplicates: usize,
    /// The last line has no newline and is not a record: a write cut short.
    pub torn_tail: bool,
}

impl Runs {
    /// Parses `bytes`; never fails (a file of garbage is all bad lines).
    pub fn parse(bytes: &[u8]) -> Runs {
        let mut runs = Runs::default();
        let mut seen = HashSet::new();
        let ends_in_newline = bytes.last() == Some(&b'\n');
        let lines: Vec<&[u8]> = bytes.split(|b| *b == b'\n').collect();
        // After the final newline split gives one empty piece that is not a line.
        let count = if ends_in_newline {
            lines.len() - 1
        } else {
            lines.len()
        };
        for (i, line) in lines.iter().take(count).enumerate() {
            let parsed = std::str::from_utf8(line)
                .map_err(|e| format!("not UTF-8 ({e})"))
                .and_then(|text| {
                    serde_json::from_str::<RunRecord>(text)
                        .map(|record| (record, text.to_string()))
                        .map_err(|e| format!("not a run record ({e})"))
                });
            match parsed {
                Ok((record, text)) => {
                    if seen.insert(record.key()) {
                        runs.records.push((record, text));
                    } else {
                        runs.duplicates += 1;
                    }
                }
                Err(_) if i + 1 == count && !ends_in_newline => runs.torn_tail = true,
                Err(problem) if line.is_empty() => runs.bad_lines.push(BadLine {
                    line: i + 1,
                    problem: format!("blank; {problem}"),
                }),
                Err(problem) => runs.bad_lines.push(BadLine {
                    line: i + 1,
                    problem,
                }),
            }
        }
        runs
    }

    /// Reads `path`, or, where it is missing, its gzipped copy `path.gz` (a committed
    /// campaign); neither holds no runs.
    pub fn read(path: &Path) -> std::io::Result<Runs> {
        match std::fs::read(path) {
            Ok(bytes) => Ok(Runs::parse(&bytes)),
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
                let gzipped = gzipped_path(path);
                match std::fs::File::open(&gzipped) {
                    Ok(file) => {
                        let mut bytes = Vec::new();
                        flate2::read::GzDecoder::new(file).read_to_end(&mut bytes)?;
                        Ok(Runs::parse(&bytes))
                    }
                    Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(Runs::default()),
                    Err(e) => Err(e),
                }
            }
            Err(e) => Err(e),
        }
    }

    /// `path` or its gzipped copy exists.
    pub fn exist(path: &Path) -> bool {
        path.is_file() || gzipped_path(path).is_file()
    }

    pub fn keys(&self) -> HashSet<RunKey> {
        self.records.iter().map(|(r, _)| r.key()).collect()
    }

    /// The records alone, sorted by key: what summaries are computed over, so that they do
    /// not depend on the order runs finished in.
    pub fn sorted_records(&self) -> Vec<RunRecord> {
        let mut records: Vec<RunRecord> = self.records.iter().map(|(r, _)| r.clone()).collect();
        records.sort_by_key(RunRecord::key);
        records
    }
}

/// `runs.jsonl` → `runs.jsonl.gz`.
pub fn gzipped_path(path: &Path) -> PathBuf {
    let mut name = path.as_os_str().to_owned();
    name.push(".gz");
    PathBuf::from(name)
}

#[derive(Debug, thiserror::Error)]
pub enum RecordsError {
    #[error("{path}: {source}")]
    Io {
        path: String,
        source: std::io::Error,
    },
    #[error(
        "{path} is in use by another campaign (its lock {lock} is held); wait for it or use another --out"
    )]
    Busy { path: String, lock: String },
    #[error("the folders {0}: merge only the shards of one campaign")]
    Mixed(#[from] crate::identity::MixedRuns),
}

fn io_error(path: &Path) -> impl Fn(std::io::Error) -> RecordsError + '_ {
    move |source| RecordsError::Io {
        path: path.display().to_string(),
        source,
    }
}

/// The lock of `path`'s folder, held until the file returned is dropped: the writer's, and a
/// report's while it reads (a report rewritten under a running campaign would be of half).
pub fn lock_runs(path: &Path) -> Result<File, RecordsError> {
    let lock_path = path.with_extension("lock");
    let lock = OpenOptions::new()
        .create(true)
        .truncate(false)
        .write(true)
        .open(&lock_path)
        .map_err(io_error(&lock_path))?;
    match lock.try_lock() {
        Ok(()) => Ok(lock),
        Err(TryLockError::WouldBlock) => Err(RecordsError::Busy {
            path: path.display().to_string(),
            lock: lock_path.display().to_string(),
        }),
        Err(TryLockError::Error(e)) => Err(io_error(&lock_path)(e)),
    }
}

/// The one writer of a `runs.jsonl`: holds the folder's lock for as long as it lives (the
/// operating system releases it if the process dies), and appends whole lines.
pub struct Appender {
    file: File,
    path: PathBuf,
    _lock: File,
}

impl Appender {
    /// Locks `path`'s folder, cuts a torn final line, ends a last line that lacks its newline,
    /// and returns the runs already there.
    pub fn open(path: &Path) -> Result<(Appender, Runs), RecordsError> {
        let lock = lock_runs(path)?;
        // A committed campaign resumes from its gzipped copy.
        if !path.exists() && gzipped_path(path).is_file() {
            let mut bytes = Vec::new();
            File::open(gzipped_path(path))
                .and_then(|f| flate2::read::GzDecoder::new(f).read_to_end(&mut bytes))
                .and_then(|_| std::fs::write(path, &bytes))
                .map_err(io_error(path))?;
        }
        let mut file = OpenOptions::new()
            .create(true)
            .read(true)
            .append(true)
            .open(path)
            .map_err(io_error(path))?;
        let mut bytes = Vec::new();
        file.read_to_end(&mut bytes).map_err(io_error(path))?;
        let runs = Runs::parse(&bytes);
        if runs.torn_tail {
            let keep = bytes.iter().rposition(|b| *b == b'\n').map_or(0, |i| i + 1);
            file.set_len(keep as u64).map_err(io_error(path))?;
        } else if !bytes.is_empty() && bytes.last() != Some(&b'\n') {
            file.write_all(b"\n").map_err(io_error(path))?;
        }
        file.seek(SeekFrom::End(0)).map_err(io_error(path))?;
        Ok((
            Appender {
                file,
                path: path.to_path_buf(),
                _lock: lock,
            },
            runs,
        ))
    }

    /// One whole line per write, flushed: a kill leaves whole lines, or one torn last line.
    pub fn append(&mut self, record: &RunRecord) -> Result<(), RecordsError> {
        let mut line = serde_json::to_string(record).map_err(|e| RecordsError::Io {
            path: self.path.display().to_string(),
            source: std::io::Error::other(e),
        })?;
        line.push('\n');
        self.file
            .write_all(line.as_bytes())
            .and_then(|()| self.file.flush())
            .map_err(io_error(&self.path))
    }
}

/// The folders beside `runs.jsonl` that say what its hashes stand for, `NAME-HASH.toml`:
/// the methods' parameters and the worlds'.
pub const METHODS_FOLDER: &str = "methods";
pub const WORLDS_FOLDER: &str = "worlds";
const PARAMETER_FOLDERS: [&str; 2] = [METHODS_FOLDER, WORLDS_FOLDER];

/// Combines the `runs.jsonl` of `dirs` into `out/runs.jsonl`: every run once (the first copy
/// met wins), sorted by key, each line exactly as it was written; and the parameter files of
/// every folder (`PARAMETER_FOLDERS`), which a hash names uniquely. Returns the merged runs
/// and every bad line met, by file.
pub fn merge(
    out: &Path,
    dirs: &[PathBuf],
) -> Result<(usize, Vec<(PathBuf, BadLine)>), RecordsError> {
    let mut seen = HashSet::new();
    let mut merged: Vec<(RunKey, String)> = Vec::new();
    let mut records = Vec::new();
    let mut bad = Vec::new();
    for dir in dirs {
        let path = dir.join("runs.jsonl");
        if !path.exists() {
            return Err(io_error(&path)(std::io::ErrorKind::NotFound.into()));
        }
        let runs = Runs::read(&path).map_err(io_error(&path))?;
        bad.extend(runs.bad_lines.into_iter().map(|b| (path.clone(), b)));
        for (record, text) in runs.records {
            if seen.insert(record.key()) {
                merged.push((record.key(), text));
                records.push(record);
            }
        }
    }
    crate::identity::Identity::of_records(&records)?;
    merged.sort();
    std::fs::create_dir_all(out).map_err(io_error(out))?;
    let path = out.join("runs.jsonl");
    let (mut appender, existing) = Appender::open(&path)?;
    if !existing.records.is_empty() || !existing.bad_lines.is_empty() {
        return Err(io_error(&path)(std::io::Error::other(
            "already holds runs; merge into an empty folder",
        )));
    }
    let text: String = merged.iter().map(|(_, line)| format!("{line}\n")).collect();
    appender
        .file
        .write_all(text.as_bytes())
        .map_err(io_error(&path))?;
    for dir in dirs {
        copy_parameters(dir, out)?;
    }
    crate::planned::merge(out, dirs).map_err(io_error(out))?;
    Ok((merged.len(), bad))
}

/// `from`'s parameter files into `to`, each once: a file already there is the same hash's.
fn copy_parameters(from: &Path, to: &Path) -> Result<(), RecordsError> {
    for folder in PARAMETER_FOLDERS {
        let source = from.join(folder);
        let Ok(entries) = std::fs::read_dir(&source) else {
            continue;
        };
        let target = to.join(folder);
        std::fs::create_dir_all(&target).map_err(io_error(&target))?;
        for entry in entries {
            let entry = entry.map_err(io_error(&source))?;
            let destination = target.join(entry.file_name());
            if !destination.exists() {
                std::fs::copy(entry.path(), &destination).map_err(io_error(&destination))?;
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn record(setting: &str) -> RunRecord {
        RunRecord {
            version: RECORD_VERSION,
            experiment: "shape".into(),
            setting: setting.into(),
            repetition: 0,
            seed: 1,
            method: "tuned".into(),
            method_hash: "00".into(),
            sensors: "lab".into(),
            world: "physical".into(),
            world_hash: String::new(),
            engine: "rapier".into(),
            result: StoredResult::from_value(
                serde_json::json!({"objects_total": 1, "sim_time_s": 0.1 + 0.2}),
            )
            .unwrap(),
        }
    }

    fn line(setting: &str) -> String {
        serde_json::to_string(&record(setting)).unwrap() + "\n"
    }

    fn dir(name: &str) -> PathBuf {
        let dir =
            std::env::temp_dir().join(format!("blindgrasp-records-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    #[test]
    fn a_bad_line_in_the_middle_is_reported_and_kept() {
        let dir = dir("middle");
        let path = dir.join("runs.jsonl");
        let mut text = line("a") + "{\"experiment\":\"sh\n" + "\n" + &line("b");
        text.push('\u{1}');
        let mut bytes = text.into_bytes();
        bytes.extend_from_slice(&[0xff, b'\n']);
        bytes.extend_from_slice(line("c").as_bytes());
        std::fs::write(&path, &bytes).unwrap();
        let (mut appender, runs) = Appender::open(&path).unwrap();
        let settings: Vec<&str> = runs
            .records
            .iter()
            .map(|(r, _)| r.setting.as_str())
            .collect();
        assert_eq!(settings, ["a", "b", "c"]);
        let lines: Vec<usize> = runs.bad_lines.iter().map(|b| b.line).collect();
        assert_eq!(lines, [2, 3, 5]);
        assert!(
            runs.bad_lines[2].problem.contains("UTF-8"),
            "{:?}",
            runs.bad_lines
        );
        appender.append(&record("d")).unwrap();
        drop(appender);
        // Nothing was deleted; the new record follows on its own line.
        let after = std::fs::read(&path).unwrap();
        assert_eq!(after[..bytes.len()], bytes[..]);
        assert_eq!(Runs::read(&path).unwrap().records.len(), 4);
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn a_record_whose_result_has_a_field_of_the_wrong_type_is_a_bad_line() {
        let wrong = line("b").replace("\"objects_total\":1", "\"objects_total\":\"one\"");
        assert_ne!(wrong, line("b"));
        let runs = Runs::parse(format!("{}{wrong}{}", line("a"), line("c")).as_bytes());
        let settings: Vec<&str> = runs
            .records
            .iter()
            .map(|(r, _)| r.setting.as_str())
            .collect();
        assert_eq!(settings, ["a", "c"]);
        assert_eq!(runs.bad_lines.len(), 1);
        assert_eq!(runs.bad_lines[0].line, 2);
        assert!(
            runs.bad_lines[0].problem.contains("objects_total")
                || runs.bad_lines[0].problem.contains("invalid type"),
            "{:?}",
            runs.bad_lines
        );
        // The typed view reads what summaries need; the raw result keeps every field.
        assert_eq!(runs.records[0].0.result.view.objects_total, 1);
        assert_eq!(runs.records[0].0.result.raw["sim_time_s"], 0.1 + 0.2);
    }

    #[test]
    fn a_torn_last_line_is_cut_and_a_missing_newline_added() {
        let dir = dir("tail");
        let path = dir.join("runs.jsonl");
        std::fs::write(&path, line("a") + "{\"experiment\":\"sha").unwrap();
        let (mut appender, runs) = Appender::open(&path).unwrap();
        assert!(runs.torn_tail && runs.bad_lines.is_empty());
        appender.append(&record("b")).unwrap();
        drop(appender);
        assert_eq!(
            std::fs::read_to_string(&path).unwrap(),
            line("a") + &line("b")
        );
        // A whole last record without its newline is kept and ended.
        let whole = line("a");
        std::fs::write(&path, whole.trim_end()).unwrap();
        let (mut appender, runs) = Appender::open(&path).unwrap();
        assert_eq!(runs.records.len(), 1);
        appender.append(&record("b")).unwrap();
        drop(appender);
        assert_eq!(
            std::fs::read_to_string(&path).unwrap(),
            line("a") + &line("b")
        );
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn a_committed_gzipped_copy_reads_like_the_file() {
        use std::io::Write as _;
        let dir = dir("gzip");
        let path = dir.join("runs.jsonl");
        let text = line("a") + &line("b");
        let mut encoder = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::best());
        encoder.write_all(text.as_bytes()).unwrap();
        std::fs::write(gzipped_path(&path), encoder.finish().unwrap()).unwrap();
        assert!(Runs::exist(&path));
        assert_eq!(Runs::read(&path).unwrap(), Runs::parse(text.as_bytes()));
        // Resuming there starts from the copy.
        let (_, runs) = Appender::open(&path).unwrap();
        assert_eq!(runs.records.len(), 2);
        assert_eq!(std::fs::read_to_string(&path).unwrap(), text);
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn a_second_writer_is_refused_while_the_first_holds_the_folder() {
        let dir = dir("lock");
        let path = dir.join("runs.jsonl");
        let first = Appender::open(&path).unwrap();
        let second = Appender::open(&path);
        assert!(matches!(second, Err(RecordsError::Busy { .. })));
        drop(first);
        assert!(Appender::open(&path).is_ok());
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn merging_keeps_every_line_byte_for_byte_and_each_run_once() {
        let base = dir("merge");
        let (a, b) = (base.join("a"), base.join("b"));
        std::fs::create_dir_all(&a).unwrap();
        std::fs::create_dir_all(&b).unwrap();
        // A float whose shortest form is long: 0.30000000000000004.
        std::fs::write(a.join("runs.jsonl"), line("y") + &line("x")).unwrap();
        std::fs::write(b.join("runs.jsonl"), line("x") + "garbage\n" + &line("z")).unwrap();
        let (count, bad) = merge(&base.join("out"), &[a, b.clone()]).unwrap();
        assert_eq!(count, 3);
        assert_eq!(bad.len(), 1);
        assert_eq!(bad[0].0, b.join("runs.jsonl"));
        let merged = std::fs::read_to_string(base.join("out/runs.jsonl")).unwrap();
        assert_eq!(merged, line("x") + &line("y") + &line("z"));
        let _ = std::fs::remove_dir_all(&base);
    }

    #[test]
    fn merging_carries_the_parameters_behind_every_hash() {
        let base = dir("merge-parameters");
        let (a, b) = (base.join("a"), base.join("b"));
        for (shard, setting, method) in [(&a, "x", "tuned-00"), (&b, "y", "paper-11")] {
            std::fs::create_dir_all(shard.join("methods")).unwrap();
            std::fs::create_dir_all(shard.join("worlds")).unwrap();
            std::fs::write(shard.join("runs.jsonl"), line(setting)).unwrap();
            std::fs::write(shard.join(format!("methods/{method}.toml")), method).unwrap();
            std::fs::write(shard.join("worlds/physical-22.toml"), "w").unwrap();
        }
        merge(&base.join("out"), &[a, b]).unwrap();
        let read = |path: &str| std::fs::read_to_string(base.join("out").join(path)).unwrap();
        assert_eq!(read("methods/tuned-00.toml"), "tuned-00");
        assert_eq!(read("methods/paper-11.toml"), "paper-11");
        assert_eq!(read("worlds/physical-22.toml"), "w");
        let _ = std::fs::remove_dir_all(&base);
    }

    #[test]
    fn merging_two_campaigns_is_refused() {
        let base = dir("merge-mixed");
        let (a, b) = (base.join("a"), base.join("b"));
        std::fs::create_dir_all(&a).unwrap();
        std::fs::create_dir_all(&b).unwrap();
        let noisy = RunRecord {
            sensors: "noisy-ft".into(),
            ..record("y")
        };
        std::fs::write(a.join("runs.jsonl"), line("x")).unwrap();
        std::fs::write(
            b.join("runs.jsonl"),
            serde_json::to_string(&noisy).unwrap() + "\n",
        )
        .unwrap();
        let error = merge(&base.join("out"), &[a, b]).unwrap_err().to_string();
        assert!(
            error.contains("sensors lab; and sensors noisy-ft"),
            "{error}"
        );
        assert!(!base.join("out/runs.jsonl").exists());
        let _ = std::fs::remove_dir_all(&base);
    }
}

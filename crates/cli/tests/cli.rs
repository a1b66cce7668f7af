//! The binary as a user meets it: exit statuses and one-line errors.

use std::path::PathBuf;
use std::process::{Command, Output};

fn blindgrasp(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_blindgrasp"))
        .args(args)
        .output()
        .expect("the binary runs")
}

/// The refusal `args` earn: exit status 2, and one line on stderr that names `named`.
fn assert_refused(args: &[&str], named: &str) {
    let out = blindgrasp(args);
    assert_eq!(out.status.code(), Some(2), "{args:?}: {out:?}");
    let message = String::from_utf8(out.stderr).unwrap();
    assert!(message.contains(named), "{args:?}: {message}");
    assert_eq!(message.lines().count(), 1, "{args:?}: {message}");
}

/// A served cell, ended when the test ends, passed or failed.
struct Served(std::process::Child);

impl Drop for Served {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// `cell serve` with `extra`, once the cell file that reaches it is at `cell`.
fn serve_cell(cell: &std::path::Path, extra: &[&str]) -> Served {
    let server = Command::new(env!("CARGO_BIN_EXE_blindgrasp"))
        .args(["cell", "serve", "--write-cell"])
        .arg(cell)
        .args(extra)
        .stdout(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(20);
    while !cell.exists() {
        assert!(
            std::time::Instant::now() < deadline,
            "the cell did not start"
        );
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    Served(server)
}

/// A scene file with `text`, in a folder of this test's own.
fn scene_file(name: &str, text: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("blindgrasp-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path
}

#[test]
fn a_valid_scene_is_summarized() {
    let path = scene_file(
        "ok.toml",
        "seed = 3\n[[object]]\nkind = \"wood_block\"\nx = 0.0\ny = 0.6\nyaw_deg = 45.0\n",
    );
    let out = blindgrasp(&["scene", "check", path.to_str().unwrap()]);
    assert!(out.status.success(), "{out:?}");
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(
        text.contains("valid") && text.contains("wood_block"),
        "{text}"
    );
    assert!(text.contains("+45.0°"), "{text}");
}

#[test]
fn every_bad_scene_gets_one_line_naming_the_field_and_status_2() {
    let cases = [
        ("unknown_key.toml", "colour = \"red\"\n", "colour"),
        (
            "unknown_kind.toml",
            "[[object]]\nkind = \"teapot\"\nx = 0.0\ny = 0.6\n",
            "object[0].kind",
        ),
        (
            "nan.toml",
            "[[object]]\nkind = \"chips_can\"\nx = nan\ny = 0.6\n",
            "object[0].x",
        ),
        (
            "off_table.toml",
            "[[object]]\nkind = \"chips_can\"\nx = 0.5\ny = 0.6\n",
            "off the table",
        ),
        (
            "out_of_reach.toml",
            "[[object]]\nkind = \"chips_can\"\nx = 0.38\ny = 1.05\n",
            "out of reach",
        ),
        (
            "overlap.toml",
            "[[object]]\nkind = \"chips_can\"\nx = 0.0\ny = 0.6\n[[object]]\nkind = \"mustard_bottle\"\nx = 0.02\ny = 0.62\n",
            "overlaps object[0]",
        ),
        ("syntax.toml", "seed = = 1\n", "line 1"),
    ];
    for (name, text, names) in cases {
        let path = scene_file(name, text);
        let out = blindgrasp(&["scene", "check", path.to_str().unwrap()]);
        assert_eq!(out.status.code(), Some(2), "{name}: {out:?}");
        let stderr = String::from_utf8(out.stderr).unwrap();
        assert_eq!(stderr.lines().count(), 1, "{name}: {stderr}");
        assert!(stderr.contains(names), "{name}: {stderr}");
        assert!(!stderr.contains("panicked"), "{name}: {stderr}");
    }
}

#[test]
fn a_recording_that_cannot_be_written_or_asked_wrongly_is_an_input_error() {
    let nowhere = std::env::temp_dir().join("blindgrasp-no-such-folder/run.mcap");
    let out = blindgrasp(&["run", "--record", nowhere.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2), "{out:?}");
    let error = String::from_utf8(out.stderr).unwrap();
    assert!(
        error.starts_with("error: --record recording ") && error.lines().count() == 1,
        "{error}"
    );
    let dir = std::env::temp_dir().join(format!("blindgrasp-cli-rec-{}", std::process::id()));
    let out = blindgrasp(&[
        "experiment",
        "shape",
        "--quick",
        "--record",
        "sometimes",
        dir.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(2), "{out:?}");
    let error = String::from_utf8(out.stderr).unwrap();
    assert!(error.contains("expected failures or all"), "{error}");
}

#[test]
fn a_missing_file_and_bad_arguments_are_input_errors() {
    let out = blindgrasp(&["scene", "check", "/nonexistent/scene.toml"]);
    assert_eq!(out.status.code(), Some(2));
    assert_eq!(String::from_utf8(out.stderr).unwrap().lines().count(), 1);
    let out = blindgrasp(&["bench", "--frobnicate"]);
    assert_eq!(out.status.code(), Some(2));
}

#[test]
fn bench_reports_json() {
    let out = blindgrasp(&["bench", "--json"]);
    assert!(out.status.success(), "{out:?}");
    let report: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!(report["sim_time_s"].as_f64().unwrap() >= 60.0);
    assert!(report["real_time_factor"].as_f64().unwrap() > 0.0);
    assert!(report["steps_per_s"].as_f64().unwrap() > 0.0);
}

/// A run killed while it records leaves the file under the asked name as it was: the
/// recording is written beside it and renamed only once closed.
#[test]
fn a_killed_recording_run_leaves_the_old_recording_in_place() {
    let dir = std::env::temp_dir().join(format!("blindgrasp-cli-kill-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let recording = dir.join("run.mcap");
    std::fs::write(&recording, b"an earlier recording").unwrap();
    let partial = dir.join("run.mcap.partial");
    let _ = std::fs::remove_file(&partial);
    let mut child = Command::new(env!("CARGO_BIN_EXE_blindgrasp"))
        .args(["run", "--record", recording.to_str().unwrap()])
        .stdout(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let started = std::time::Instant::now();
    while !partial.exists() && child.try_wait().unwrap().is_none() {
        assert!(started.elapsed().as_secs() < 60, "no recording begun");
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    assert_eq!(std::fs::read(&recording).unwrap(), b"an earlier recording");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn run_writes_its_result_and_a_picture() {
    let dir = std::env::temp_dir().join(format!("blindgrasp-cli-run-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let recording = dir.join("run.mcap");
    let out = blindgrasp(&[
        "run",
        "--seed",
        "1",
        "--out",
        dir.to_str().unwrap(),
        "--record",
        recording.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{out:?}");
    let summary = String::from_utf8(out.stdout).unwrap();
    assert!(
        summary.contains(&format!("recorded {}", recording.display())),
        "{summary}"
    );
    let mcap = std::fs::read(&recording).unwrap();
    assert_eq!(&mcap[..8], b"\x89MCAP0\r\n");
    assert!(
        summary.contains("chips_can") && summary.contains("in the basket"),
        "{summary}"
    );
    assert!(summary.contains("; outcome placed\n"), "{summary}");
    // An object not placed says how it ended and the first thing that went wrong.
    let paper = blindgrasp(&["run", "--method", "paper", "--seed", "1"]);
    let told = String::from_utf8(paper.stdout).unwrap();
    assert!(
        told.contains("; outcome standing_on_table; first problem localized_off at "),
        "{told}"
    );
    assert!(
        summary.contains(&format!("wrote {}", dir.display())),
        "{summary}"
    );
    let result: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join("result.json")).unwrap()).unwrap();
    assert_eq!(result["objects_in_basket"], 1);
    assert_eq!(result["method"], "tuned");
    assert!(result["failure"].is_null());
    // The parameters that made it are beside it, and hash to what the result says.
    let shown = blindgrasp(&["method", "show", "tuned"]);
    let shown = String::from_utf8(shown.stdout).unwrap();
    let hash = result["method_hash"].as_str().unwrap();
    assert!(
        shown.starts_with(&format!("# method tuned, parameters hash {hash}\n")),
        "{shown}"
    );
    let written = std::fs::read_to_string(dir.join("method.toml")).unwrap();
    assert!(shown.ends_with(&format!("{written}\n")), "{written}");
    assert!(!result["commit"].as_str().unwrap().is_empty());
    assert!(result["timeline"].as_array().unwrap().len() > 10);
    let png = std::fs::read(dir.join("trace.png")).unwrap();
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
    assert!(png.len() > 20_000, "a picture with something in it");
}

#[test]
fn a_method_config_overrides_parameters_and_a_bad_one_is_refused() {
    let dir = std::env::temp_dir().join(format!("blindgrasp-cli-config-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let good = dir.join("slower.toml");
    std::fs::write(&good, "[localization]\nsweep_speed_m_s = 0.04\n").unwrap();
    let out = blindgrasp(&[
        "method",
        "show",
        "paper",
        "--config",
        good.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{out:?}");
    let shown = String::from_utf8(out.stdout).unwrap();
    assert!(shown.contains("sweep_speed_m_s = 0.04\n"), "{shown}");
    assert!(shown.contains("[localization.probe_height]\nkind = \"pad_lowest\""));
    for (text, field) in [
        ("[grasp]\nforce = 3.0\n", "grasp.force: unknown parameter"),
        (
            "[grasp]\nforce_n = -1.0\n",
            "grasp.force_n: must be positive",
        ),
        (
            "[grasp]\nforce_n = inf\n",
            "grasp.force_n: must be a finite number",
        ),
        (
            "[scan.pattern]\npan_step_rad = 0.0\n",
            "scan.pattern.pan_step_rad: must be positive",
        ),
    ] {
        let bad = dir.join("bad.toml");
        std::fs::write(&bad, text).unwrap();
        for args in [
            vec!["method", "show", "tuned", "--config", bad.to_str().unwrap()],
            vec!["run", "--config", bad.to_str().unwrap()],
            vec!["experiment", "table1", "--config", bad.to_str().unwrap()],
        ] {
            assert_refused(&args, field);
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_readme_lists_every_command_with_the_options_it_takes() {
    let readme =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../../README.md")).unwrap();
    let start = readme.find("## Commands\n\n```sh\n").unwrap();
    let block = &readme[start..start + readme[start..].find("\n```\n").unwrap()];
    let mut command = Vec::new();
    let mut listed = Vec::new();
    for line in block.lines().skip(3) {
        let words: Vec<&str> = line
            .split("  #")
            .next()
            .unwrap()
            .split_whitespace()
            .collect();
        if words.first() == Some(&"blindgrasp") {
            // `method show`, `scene check`, `world show`, `experiment merge`: two words.
            let two = words.len() > 2
                && !words[2].starts_with(['[', '-'])
                && words[2].chars().all(|c| c.is_ascii_lowercase());
            command = words[1..if two { 3 } else { 2 }].to_vec();
            listed.push(command.join(" "));
        }
        for flag in words
            .iter()
            .filter(|w| w.trim_start_matches('[').starts_with("--"))
        {
            let flag = flag
                .trim_start_matches('[')
                .split([']', ' '])
                .next()
                .unwrap();
            let mut args = command.clone();
            if args == ["experiment", "merge"] {
                args.truncate(1);
            }
            args.push("--help");
            let help = String::from_utf8(blindgrasp(&args).stdout).unwrap();
            assert!(
                help.contains(flag),
                "README: `blindgrasp {}` has no {flag}",
                command.join(" ")
            );
        }
    }
    let help = String::from_utf8(blindgrasp(&["--help"]).stdout).unwrap();
    let commands = &help[help.find("Commands:").unwrap()..help.find("Options:").unwrap()];
    for line in commands.lines().skip(1) {
        let Some(name) = line.split_whitespace().next().filter(|n| *n != "help") else {
            continue;
        };
        assert!(
            listed.iter().any(|l| l.split(' ').next() == Some(name)),
            "README's list lacks `blindgrasp {name}`: {listed:?}"
        );
    }
}

/// The field names the README's paragraph on `run --json` lists.
fn documented_json_fields() -> std::collections::BTreeSet<String> {
    let readme =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../../README.md")).unwrap();
    let start = readme
        .find("`--json` prints the run result instead.")
        .unwrap();
    let end = start + readme[start..].find("(below).").unwrap();
    readme[start..end]
        .split('`')
        .skip(1)
        .step_by(2)
        .filter(|name| name.chars().all(|c| c.is_ascii_lowercase() || c == '_'))
        .map(str::to_string)
        .collect()
}

#[test]
fn run_json_prints_the_result_and_a_bad_scene_is_refused() {
    let out = blindgrasp(&["run", "--method", "baseline", "--json", "--seed", "1"]);
    assert!(out.status.success(), "{out:?}");
    let result: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(result["method"], "baseline");
    // The README lists every field, top level and per object, and no other.
    let mut emitted: std::collections::BTreeSet<String> =
        result.as_object().unwrap().keys().cloned().collect();
    emitted.extend(result["objects"][0].as_object().unwrap().keys().cloned());
    assert_eq!(documented_json_fields(), emitted);
    let path = scene_file(
        "bad_run.toml",
        "[[object]]\nkind = \"chips_can\"\nx = 9.0\ny = 0.6\n",
    );
    let out = blindgrasp(&["run", path.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    assert_eq!(String::from_utf8(out.stderr).unwrap().lines().count(), 1);
}

#[test]
fn an_experiment_resumes_and_its_report_is_rebuilt_from_the_runs() {
    // table1 has no figure; `all --quick` below draws them.
    let dir = std::env::temp_dir().join(format!("blindgrasp-cli-campaign-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let args = [
        "experiment",
        "table1",
        "--quick",
        "--reps",
        "1",
        "--out",
        dir.to_str().unwrap(),
    ];
    let out = blindgrasp(&args);
    assert!(out.status.success(), "{out:?}");
    assert!(String::from_utf8(out.stdout).unwrap().contains("4 run now"));
    let lines = std::fs::read_to_string(dir.join("runs.jsonl")).unwrap();
    assert_eq!(lines.lines().count(), 4);
    // Again: nothing to do, nothing duplicated.
    let again = blindgrasp(&args);
    assert!(
        String::from_utf8(again.stdout)
            .unwrap()
            .contains("0 run now")
    );
    assert_eq!(
        std::fs::read_to_string(dir.join("runs.jsonl")).unwrap(),
        lines
    );
    // The report names the campaign its runs are of.
    let report = std::fs::read_to_string(dir.join("report.md")).unwrap();
    assert!(report.contains("runs of method tuned "), "{report}");
    assert!(report.contains("sensors lab, world physical "), "{report}");
    // Another campaign's runs do not go into this folder: refused, in one line, nothing run.
    for other in [["--method", "paper"], ["--sensors", "noisy-ft"]] {
        let refused = blindgrasp(&[&args[..], &other[..]].concat());
        assert_eq!(refused.status.code(), Some(2), "{refused:?}");
        let message = String::from_utf8(refused.stderr).unwrap();
        assert!(
            message.contains("holds runs of another campaign (method tuned "),
            "{message}"
        );
        assert_eq!(message.lines().count(), 1, "{message}");
        assert_eq!(
            std::fs::read_to_string(dir.join("runs.jsonl")).unwrap(),
            lines
        );
    }
    // While a campaign writes the folder, neither a report nor another campaign touches it:
    // exit 2, as for a merge into it.
    {
        let _writing = blindgrasp_experiments::records::lock_runs(&dir.join("runs.jsonl")).unwrap();
        for busy in [
            blindgrasp(&["report", dir.to_str().unwrap()]),
            blindgrasp(&args),
        ] {
            assert_eq!(busy.status.code(), Some(2), "{busy:?}");
            let message = String::from_utf8(busy.stderr).unwrap();
            assert!(
                message.contains("is in use by another campaign"),
                "{message}"
            );
        }
        assert_eq!(
            std::fs::read_to_string(dir.join("runs.jsonl")).unwrap(),
            lines
        );
    }
    // A run the folder's plan never asked for (a repetition beyond it) is said and not counted.
    let first = lines.lines().next().unwrap();
    let stray = first.replacen("\"repetition\":0", "\"repetition\":7", 1);
    assert_ne!(stray, first);
    std::fs::write(dir.join("runs.jsonl"), format!("{lines}{stray}\n")).unwrap();
    let counted = blindgrasp(&["report", dir.to_str().unwrap()]);
    assert!(counted.status.success(), "{counted:?}");
    let said = String::from_utf8(counted.stderr).unwrap();
    assert!(said.contains("1 runs of no plan of the folder"), "{said}");
    assert!(
        String::from_utf8(counted.stdout)
            .unwrap()
            .contains("table1: 4 runs")
    );
    std::fs::write(dir.join("runs.jsonl"), &lines).unwrap();
    // A damaged line is said once, and left in place.
    std::fs::write(dir.join("runs.jsonl"), format!("{lines}not a record\n")).unwrap();
    let damaged = blindgrasp(&args);
    assert!(damaged.status.success(), "{damaged:?}");
    let warnings = String::from_utf8(damaged.stderr).unwrap();
    assert_eq!(
        warnings.matches("not a run record").count(),
        1,
        "{warnings}"
    );
    // The summary comes from runs.jsonl alone.
    std::fs::remove_file(dir.join("summary.json")).unwrap();
    let report = blindgrasp(&["report", dir.to_str().unwrap()]);
    assert!(report.status.success(), "{report:?}");
    let summary: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["table1"]["overall"]["runs"], 4);
    assert_eq!(
        summary["table1"]["settings"]["skin/object"]["success"]["rate"],
        1.0
    );
    // Committed gzipped, the runs rebuild the same summary and report, byte for byte.
    let files = |dir: &std::path::Path| {
        ["summary.json", "report.md"].map(|f| std::fs::read(dir.join(f)).unwrap())
    };
    let before = files(&dir);
    let mut gz = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::best());
    std::io::Write::write_all(&mut gz, lines.as_bytes()).unwrap();
    std::fs::write(dir.join("runs.jsonl.gz"), gz.finish().unwrap()).unwrap();
    std::fs::remove_file(dir.join("runs.jsonl")).unwrap();
    let report = blindgrasp(&["report", dir.to_str().unwrap()]);
    assert!(report.status.success(), "{report:?}");
    assert!(
        files(&dir) == before,
        "the report changed when rebuilt from runs.jsonl.gz"
    );
    let _ = std::fs::remove_dir_all(&dir);
    // Bad names and shards are input errors.
    assert_eq!(blindgrasp(&["experiment", "fig9"]).status.code(), Some(2));
    assert_eq!(
        blindgrasp(&["experiment", "all", "--shard", "0/4"])
            .status
            .code(),
        Some(2)
    );
}

#[test]
fn experiment_all_quick_produces_every_file() {
    let dir = std::env::temp_dir().join(format!("blindgrasp-cli-all-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let out = blindgrasp(&[
        "experiment",
        "all",
        "--quick",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{out:?}");
    for file in ["runs.jsonl", "summary.json", "report.md"] {
        assert!(dir.join(file).exists(), "{file} missing");
    }
    for figure in ["fig5_position", "fig6_shape", "fig7_pairs", "fig8_triples"] {
        let png = std::fs::read(dir.join(format!("{figure}.png"))).unwrap();
        assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n", "{figure}");
        let svg = std::fs::read_to_string(dir.join(format!("{figure}.svg"))).unwrap();
        assert!(svg.contains("<svg"), "{figure}");
    }
    // Fig. 8 names each bar's three objects under it: four bars here.
    let fig8 = std::fs::read_to_string(dir.join("fig8_triples.svg")).unwrap();
    let initials: usize = ["Ch", "Mu", "Bl", "Wi", "Wo"]
        .iter()
        .map(|i| fig8.matches(&format!("\n{i}\n</text>")).count())
        .sum();
    assert_eq!(initials, 12, "{fig8}");
    assert!(
        fig8.contains("under each bar, top to bottom: at (0.25, 0.75), (0, 0.6), (-0.2, 0.55)")
    );
    let report = std::fs::read_to_string(dir.join("report.md")).unwrap();
    assert!(
        report.contains("Table II") && report.contains("![fig8_triples.png]"),
        "{report}"
    );
    // Table I's baseline loses its can: the lost objects are explained, in a table and a
    // figure.
    let png = std::fs::read(dir.join("lost_by_cause.png")).unwrap();
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
    assert!(
        report.contains("## Objects not placed, by the first thing that went wrong")
            && report.contains("| table1 | "),
        "{report}"
    );
    let summary: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join("summary.json")).unwrap()).unwrap();
    for experiment in ["table1", "position", "shape", "pairs", "triples"] {
        assert!(
            summary[experiment]["overall"]["runs"].as_u64().unwrap() >= 1,
            "{experiment}"
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_closed_stdout_ends_the_run_quietly() {
    use std::process::Stdio;
    // `run --json | true`: the reader is gone before the result is written.
    let mut child = Command::new(env!("CARGO_BIN_EXE_blindgrasp"))
        .args(["run", "--json", "--seed", "1"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let out = child.wait_with_output().unwrap();
    assert_eq!(out.status.code(), Some(0), "{out:?}");
    assert!(
        out.stderr.is_empty(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn rough_input_gets_one_escaped_line_and_exit_2() {
    let file = scene_file("not-a-folder.toml", "");
    let kind = scene_file(
        "kind.toml",
        "[[object]]\nkind = \"a\\nb\\u0007\"\nx = 0.0\ny = 0.6\n",
    );
    let latin1 = scene_file("latin1.toml", "");
    std::fs::write(&latin1, b"seed = 1\n# caf\xe9\n").unwrap();
    let far = scene_file("far.toml", "[motion]\ntravel_height_m = 1e9\n");
    let wide = scene_file("wide.toml", "[scan]\npad_margin_m = 1e4\n");
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (
            vec!["scene", "check", latin1.to_str().unwrap()],
            "latin1.toml: line 2: not UTF-8 text (byte 0xe9)",
        ),
        (
            vec![
                "run",
                "--method",
                "tuned",
                "--config",
                far.to_str().unwrap(),
            ],
            "motion.travel_height_m: must be within 0..",
        ),
        (
            vec!["experiment", "shape", "--config", wide.to_str().unwrap()],
            "scan.pad_margin_m: must be within 0..",
        ),
        (
            vec!["experiment", "random", "--objects", "9"],
            "--objects 9: 1 to 8 objects",
        ),
        (
            vec!["experiment", "shape", "--objects", "3"],
            "--objects is for `experiment random`, not `shape`",
        ),
        (
            vec!["experiment", "table1", "results/x"],
            "unexpected argument `results/x`",
        ),
        (
            vec!["experiment", "table1", "--reps", "1000000000000"],
            "--reps 1000000000000: at most",
        ),
        (
            vec!["experiment", "table1", "--out", file.to_str().unwrap()],
            "not a folder",
        ),
        (vec!["run", "--out", file.to_str().unwrap()], "--out"),
        (
            vec!["compare", "out.md", file.to_str().unwrap()],
            "not-a-folder.toml: not a campaign folder",
        ),
        (
            vec!["scene", "check", kind.to_str().unwrap()],
            "unknown kind `a\\nb\\u{7}`",
        ),
    ];
    for (args, expected) in cases {
        assert_refused(&args, expected);
    }
}

#[test]
fn a_world_is_shown_whole_overridden_by_a_file_and_refused_by_field() {
    let out = blindgrasp(&["world", "show", "pyur"]);
    assert!(out.status.success(), "{out:?}");
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.starts_with("# world pyur, parameters hash "), "{text}");
    assert!(
        text.contains("kind = \"bullet\"") && text.contains("mass_kg = 0.1"),
        "{text}"
    );
    // The shown TOML reads back as the same world.
    let shown = scene_file("shown-pyur.toml", &text);
    let again = blindgrasp(&["world", "show", shown.to_str().unwrap()]);
    let again_text = String::from_utf8(again.stdout).unwrap();
    assert_eq!(
        again_text.lines().skip(1).collect::<Vec<_>>(),
        text.lines().skip(1).collect::<Vec<_>>()
    );
    // A file overrides a preset; the run records the world by name and hash.
    let heavy = scene_file(
        "heavy.toml",
        "preset = \"physical\"\n[objects.chips_can]\nmass_kg = 0.6\n",
    );
    let out = blindgrasp(&["run", "--json", "--world", heavy.to_str().unwrap()]);
    assert!(out.status.success(), "{out:?}");
    let result: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(result["world"], "heavy");
    let physical = blindgrasp(&["world", "show", "physical"]);
    let physical_hash = String::from_utf8(physical.stdout).unwrap();
    assert!(!physical_hash.contains(result["world_hash"].as_str().unwrap()));
    // Bad values are named, with exit status 2.
    for (name, text, field) in [
        (
            "negative.toml",
            "[surfaces.table]\nfriction = -1.0\n",
            "surfaces.table.friction",
        ),
        (
            "unknown.toml",
            "[objects.teapot]\nmass_kg = 1.0\n",
            "objects.teapot",
        ),
        ("preset.toml", "preset = \"mujoco\"\n", "preset"),
    ] {
        let path = scene_file(name, text);
        let out = blindgrasp(&["world", "show", path.to_str().unwrap()]);
        assert_eq!(out.status.code(), Some(2), "{name}: {out:?}");
        let stderr = String::from_utf8(out.stderr).unwrap();
        assert_eq!(stderr.lines().count(), 1, "{name}: {stderr}");
        assert!(stderr.contains(field), "{name}: {stderr}");
    }
    let out = blindgrasp(&["run", "--world", "bullet"]);
    assert_eq!(out.status.code(), Some(2), "{out:?}");
}

#[test]
fn a_bad_cell_file_or_cell_option_is_refused_in_one_line_naming_it() {
    let dir = std::env::temp_dir().join(format!("blindgrasp-cli-cell-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let good = dir.join("cell.toml");
    std::fs::write(&good, "[robot]\nhost = \"192.0.2.1\"\n").unwrap();
    let out = blindgrasp(&["cell", "check", good.to_str().unwrap()]);
    assert!(out.status.success(), "{out:?}");
    let shown = String::from_utf8(out.stdout).unwrap();
    assert!(
        shown.contains("host = \"192.0.2.1\"") && shown.contains("[skin]"),
        "{shown}"
    );
    let moved = dir.join("moved.toml");
    // The basket on the other side of the table: the preset drops beside it.
    std::fs::write(
        &moved,
        "[geometry]\nbasket_min_m = [-1.0, 0.65]\nbasket_max_m = [-0.5, 1.15]\n",
    )
    .unwrap();
    let moved = moved.to_str().unwrap();
    let bad = dir.join("bad.toml");
    std::fs::write(&bad, "[gripper]\ntimeout_s = -1.0\n").unwrap();
    let bad = bad.to_str().unwrap();
    for (args, named) in [
        (vec!["cell", "check", bad], "gripper.timeout_s"),
        (vec!["run", "--cell", bad, "--yes"], "gripper.timeout_s"),
        (vec!["run", "--yes"], "--yes"),
        (vec!["run", "--dry-run"], "--dry-run"),
        (
            vec!["run", "--cell", moved, "--method", "map", "--dry-run"],
            "drop",
        ),
        (vec!["run", "--cell", bad, "--seed", "3"], "--cell"),
        (vec!["cell", "serve", "--time-scale", "0"], "--time-scale"),
        (
            vec!["cell", "check", "no-such-cell.toml"],
            "no-such-cell.toml",
        ),
    ] {
        assert_refused(&args, named);
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_lock_stepped_cell_served_from_a_port_base_is_reached_there() {
    let dir = std::env::temp_dir().join(format!("blindgrasp-cli-base-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let cell = dir.join("cell.toml");
    // Off the standard ports and off the kernel's ephemeral range (32768 on).
    let base = 20000 + (std::process::id() % 5000) as u16 * 2;
    let server = serve_cell(&cell, &["--port-base", &base.to_string(), "--lock-step"]);
    let text = std::fs::read_to_string(&cell).unwrap();
    assert!(text.contains("lock_step = true\n"), "{text}");
    for (key, port) in [
        ("rtde_port", base),
        ("dashboard_port", base + 1),
        ("script_port", base + 2),
    ] {
        assert!(text.contains(&format!("{key} = {port}\n")), "{key}: {text}");
    }
    let checked = blindgrasp(&["cell", "check", cell.to_str().unwrap(), "--connect"]);
    assert!(checked.status.success(), "{checked:?}");
    drop(server);
    assert_refused(&["cell", "serve", "--port-base", "80"], "--port-base 80");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_served_cell_stopped_by_sigterm_writes_its_truth_and_exits_cleanly() {
    let dir = std::env::temp_dir().join(format!("blindgrasp-cli-term-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let (cell, truth) = (dir.join("cell.toml"), dir.join("truth.json"));
    let mut server = serve_cell(&cell, &["--any-ports", "--truth", truth.to_str().unwrap()]);
    std::fs::remove_file(&truth).unwrap();
    let pid = server.0.id().to_string();
    let killed = Command::new("kill").args(["-TERM", &pid]).status().unwrap();
    assert!(killed.success());
    let status = server.0.wait().unwrap();
    // Ended by its own handler (a status), not by the signal (none).
    assert_eq!(status.code(), Some(0), "{status:?}");
    let written: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&truth).unwrap()).unwrap();
    assert_eq!(written["objects"][0]["in_basket"], false);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn cell_grip_moves_the_gripper_alone_and_only_when_told_to() {
    let dir = std::env::temp_dir().join(format!("blindgrasp-cli-grip-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let cell = dir.join("cell.toml");
    let server = serve_cell(&cell, &["--any-ports"]);
    let cell = cell.to_str().unwrap();
    let refused = blindgrasp(&["cell", "grip", cell, "50", "--force-n", "40"]);
    assert_eq!(refused.status.code(), Some(2), "{refused:?}");
    let said = String::from_utf8(refused.stdout).unwrap();
    assert!(
        said.contains("gripper width 150.0 mm, busy false"),
        "{said}"
    );
    let moved = blindgrasp(&["cell", "grip", cell, "50", "--force-n", "40", "--yes"]);
    assert!(moved.status.success(), "{moved:?}");
    let said = String::from_utf8(moved.stdout).unwrap();
    // The simulated fingers stop within a few tenths of a millimetre of the command.
    let last = said.lines().last().unwrap_or_default();
    let width_mm: f64 = last
        .strip_prefix("gripper width ")
        .and_then(|rest| rest.split(' ').next())
        .and_then(|w| w.parse().ok())
        .unwrap_or_else(|| panic!("{said}"));
    assert!((width_mm - 50.0).abs() < 0.5, "{said}");
    assert!(last.ends_with("grip detected false"), "{said}");
    drop(server);
    assert_refused(
        &["cell", "grip", cell, "200", "--force-n", "40"],
        "WIDTH_MM 200",
    );
    assert_refused(
        &["cell", "grip", cell, "50", "--force-n", "500"],
        "--force-n 500",
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_run_on_a_cell_moves_nothing_unless_told_to() {
    let dir = std::env::temp_dir().join(format!("blindgrasp-cli-serve-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let cell = dir.join("cell.toml");
    let server = serve_cell(&cell, &["--any-ports"]);
    let cell = cell.to_str().unwrap();
    let joints = |out: &std::process::Output| {
        let text = String::from_utf8(out.stdout.clone()).unwrap();
        text.lines()
            .find(|l| l.starts_with("joints"))
            .map(str::to_owned)
            .unwrap_or_else(|| panic!("{text}"))
    };
    let before = blindgrasp(&["cell", "check", cell, "--connect"]);
    assert!(before.status.success(), "{before:?}");
    let said = String::from_utf8(before.stdout.clone()).unwrap();
    assert!(
        said.contains(
            "dashboard: PolyScope 5.15.0.0, robot RUNNING, safety NORMAL, program Stopped"
        ),
        "{said}"
    );
    // No --yes, and no terminal to answer on: the state printed, nothing moved.
    let refused = blindgrasp(&["run", "--cell", cell, "--method", "map"]);
    assert_eq!(refused.status.code(), Some(2), "{refused:?}");
    assert!(String::from_utf8_lossy(&refused.stderr).contains("--yes"));
    assert_eq!(joints(&refused), joints(&before));
    // A rehearsal plans the whole empty-table scan on the cell's model and moves nothing.
    let rehearsed = blindgrasp(&["run", "--cell", cell, "--method", "tuned", "--dry-run"]);
    assert!(rehearsed.status.success(), "{rehearsed:?}");
    let said = String::from_utf8(rehearsed.stdout.clone()).unwrap();
    assert!(
        said.contains("motions planned") && said.contains("nothing moved"),
        "{said}"
    );
    std::thread::sleep(std::time::Duration::from_millis(200));
    let after = blindgrasp(&["cell", "check", cell, "--connect"]);
    assert_eq!(joints(&after), joints(&before));
    drop(server);
    let _ = std::fs::remove_dir_all(&dir);
}

/// A cell run's `run.mcap`: the simulated run's topics, the wrist at the controller's rate,
/// as many skin samples as `skin.csv` holds, every event, and the files that say what ran.
#[cfg(feature = "record")]
fn recorded_like_a_simulated_run(
    path: &std::path::Path,
    log: &serde_json::Value,
    skin_samples: usize,
) {
    let bytes = std::fs::read(path).unwrap();
    let mut counts = std::collections::BTreeMap::<String, usize>::new();
    let (mut first_ns, mut last_ns) = (u64::MAX, 0);
    for message in mcap::MessageStream::new(&bytes).unwrap() {
        let message = message.unwrap();
        if message.channel.topic == "/wrench/v1" {
            first_ns = first_ns.min(message.log_time);
            last_ns = last_ns.max(message.log_time);
        }
        *counts.entry(message.channel.topic.clone()).or_default() += 1;
    }
    let events = log["timeline"].as_array().unwrap().len();
    assert_eq!(counts["/method"], events);
    let wrench_s = (last_ns - first_ns) as f64 * 1e-9;
    assert!(
        (counts["/wrench/v1"] as f64 - 500.0 * wrench_s).abs() < 5.0,
        "{counts:?} over {wrench_s} s"
    );
    for topic in ["/skin/v1", "/tf", "/joint_states", "/scene", "/skin/pads"] {
        assert_eq!(counts[topic], skin_samples, "{topic}");
    }
    assert_eq!(counts["/robot_description"], 1);
    let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
    let attached: Vec<String> = summary
        .attachment_indexes
        .iter()
        .map(|a| a.name.clone())
        .collect();
    assert_eq!(
        attached,
        ["robot.urdf", "method.toml", "cell.toml", "log.json"]
    );
}

#[test]
fn run_on_a_served_cell_clears_the_default_table_and_the_truth_says_so() {
    let dir = std::env::temp_dir().join(format!("blindgrasp-cli-e2e-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let (cell, truth) = (dir.join("cell.toml"), dir.join("truth.json"));
    let truth_arg = truth.to_str().unwrap();
    let server = serve_cell(
        &cell,
        &["--any-ports", "--time-scale", "20", "--truth", truth_arg],
    );
    let before: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&truth).unwrap()).unwrap();
    assert_eq!(before["objects"][0]["in_basket"], false);
    let files = dir.join("run");
    let out = blindgrasp(&[
        "run",
        "--cell",
        cell.to_str().unwrap(),
        "--method",
        "map",
        "--yes",
        "--out",
        files.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{out:?}");
    let timeline = std::fs::read_to_string(files.join("timeline.jsonl")).unwrap();
    let logged: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(files.join("log.json")).unwrap()).unwrap();
    assert_eq!(
        timeline.lines().count(),
        logged["timeline"].as_array().unwrap().len()
    );
    assert_eq!(logged["end"]["kind"], "completed");
    let written = std::fs::read_to_string(files.join("cell.toml")).unwrap();
    assert!(written.contains("[geometry]"), "{written}");
    let skin_lines = std::fs::read_to_string(files.join("skin.csv"))
        .unwrap()
        .lines()
        .count()
        - 1;
    let event_s = |i: usize| logged["timeline"][i]["time_s"].as_f64().unwrap();
    let run_s = event_s(logged["timeline"].as_array().unwrap().len() - 1) - event_s(0);
    // The skin's 30 Hz for the whole run.
    assert!(
        skin_lines as f64 > 29.0 * run_s,
        "{skin_lines} skin samples in {run_s} s"
    );
    #[cfg(feature = "record")]
    recorded_like_a_simulated_run(&files.join("run.mcap"), &logged, skin_lines);
    let log = String::from_utf8(out.stdout).unwrap();
    assert!(log.contains("\"event\":\"released\""), "{log}");
    assert!(log.contains("run ended: Completed"), "{log}");
    // The session's end rewrote the truth: the can is in the basket.
    let after = std::time::Instant::now() + std::time::Duration::from_secs(5);
    let in_basket = loop {
        let read: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&truth).unwrap()).unwrap();
        if read["objects"][0]["in_basket"] == true || std::time::Instant::now() > after {
            break read["objects"][0]["in_basket"].clone();
        }
        std::thread::sleep(std::time::Duration::from_millis(100));
    };
    assert_eq!(in_basket, true);
    drop(server);
    let _ = std::fs::remove_dir_all(&dir);
}

//! `--engine`: the engine is named on the command line, carried by the results, and a binary
//! without MuJoCo says so instead of running something else.

use std::process::{Command, Output};

fn blindgrasp(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_blindgrasp"))
        .args(args)
        .output()
        .expect("the binary runs")
}

fn refusal(args: &[&str]) -> String {
    let out = blindgrasp(args);
    assert_eq!(out.status.code(), Some(2), "{args:?}: {out:?}");
    let message = String::from_utf8(out.stderr).unwrap();
    assert_eq!(message.lines().count(), 1, "{args:?}: {message}");
    message
}

#[test]
fn an_unknown_engine_is_refused_naming_the_ones_there_are() {
    for command in [
        &["run"][..],
        &["bench"],
        &["experiment", "table1", "--quick"],
    ] {
        let args = [command, &["--engine", "bullet"]].concat();
        let message = refusal(&args);
        assert!(
            message.contains("--engine bullet: not an engine (rapier, mujoco)"),
            "{message}"
        );
    }
}

#[test]
fn the_results_say_which_engine_ran_them() {
    let out = blindgrasp(&["run", "--json", "--engine", "rapier"]);
    assert!(out.status.success(), "{out:?}");
    let result: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(result["engine"], "rapier");
}

#[cfg(not(feature = "mujoco"))]
#[test]
fn a_binary_without_mujoco_refuses_it_and_says_how_to_get_it() {
    let message = refusal(&["run", "--engine", "mujoco"]);
    assert!(
        message.contains("--engine mujoco: this binary was built without it"),
        "{message}"
    );
    assert!(message.contains("scripts/fetch-mujoco"), "{message}");
}

/// The first of issue 24's "done when": the default scene's can placed in MuJoCo.
#[cfg(feature = "mujoco")]
#[test]
fn mujoco_places_the_default_scene_s_can() {
    let out = blindgrasp(&["run", "--json", "--engine", "mujoco"]);
    assert!(out.status.success(), "{out:?}");
    let result: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(result["engine"], "mujoco");
    assert_eq!(result["objects_placed"], 1, "{}", result["objects"]);
    assert_eq!(result["collision_stops"], 0);
    assert_eq!(result["force_limit_stops"], 0);
}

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

/// `run --method map --engine mujoco --json` on the scene `toml`, its result.
#[cfg(feature = "mujoco")]
fn map_on_mujoco(name: &str, toml: &str) -> serde_json::Value {
    let scene = std::env::temp_dir().join(format!("blindgrasp-{name}-{}.toml", std::process::id()));
    std::fs::write(&scene, toml).unwrap();
    let out = blindgrasp(&[
        "run",
        scene.to_str().unwrap(),
        "--method",
        "map",
        "--engine",
        "mujoco",
        "--json",
    ]);
    let _ = std::fs::remove_file(&scene);
    assert!(out.status.success(), "{out:?}");
    let result: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(
        result["failure"],
        serde_json::Value::Null,
        "{}",
        result["failure"]
    );
    result
}

/// In MuJoCo's first campaign this run's bottle was shot off at 20 m/s (shape,
/// `bleach_cleanser@+0`, repetition 5): the native collider put a contact 15 cm through the
/// RG6's body touching its side (the collider's unit tests hold the poses). Guarded, it is
/// placed at the first grasp.
#[cfg(feature = "mujoco")]
#[test]
fn mujoco_places_the_bottle_its_first_campaign_threw_off() {
    let result = map_on_mujoco(
        "bleach",
        "seed = 5722245681699562647\n\n[[object]]\nkind = \"bleach_cleanser\"\n\
         x = 0.0021399205143336434\ny = 0.5999888458490298\nyaw_rad = -0.019044371862654563\n",
    );
    assert_eq!(result["objects_placed"], 1, "{}", result["objects"]);
}

/// Pairs, `chips_can+windex_bottle`, repetition 0: with the fingers' integral kept while a
/// finger ran ahead of its target, the finger the spray bottle leant on as the jaws opened over
/// the crate pushed on with up to the RG6's 120 N, and the bottle went over the crate's side
/// and off the table (every repetition of that pair). Dropped once the finger runs ahead, the
/// bottle falls into the crate.
#[cfg(feature = "mujoco")]
#[test]
fn mujoco_drops_the_spray_bottle_into_the_crate_not_over_it() {
    let result = map_on_mujoco(
        "windex",
        "seed = 244343349591069695\n\n\
         [[object]]\nkind = \"chips_can\"\nx = 0.24773606786000593\ny = 0.7488082798111123\n\
         yaw_rad = 0.03321285644547017\n\n\
         [[object]]\nkind = \"windex_bottle\"\nx = -0.19972186637010447\ny = 0.55062663061541\n\
         yaw_rad = -0.03218925748558752\n",
    );
    assert_eq!(result["objects_placed"], 2, "{}", result["objects"]);
}

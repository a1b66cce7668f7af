//! A recorded run read back as a viewer would: every topic with its schema, timestamps in
//! order, message counts at the sensors' rates, a URDF that parses and agrees with `/tf`, the
//! attachments, and the same result as without recording.

#![cfg(feature = "record")]

use std::collections::BTreeMap;
use std::sync::Arc;

use foxglove::Decode;
use foxglove::messages::{FrameTransforms, Grid, JointStates};
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};

use blindgrasp_experiments::record::Recording;
use blindgrasp_experiments::{Simulation, run_scene};
use blindgrasp_method::map::TableMap;
use blindgrasp_method::{Event, Method};
use blindgrasp_model::scene::Scene;
use blindgrasp_model::workcell::Workcell;
use blindgrasp_model::world::World;

const TOPICS: [(&str, &str, &str); 10] = [
    ("/tf", "foxglove.FrameTransforms", "protobuf"),
    ("/joint_states", "foxglove.JointStates", "protobuf"),
    ("/scene", "foxglove.SceneUpdate", "protobuf"),
    ("/skin/pads", "foxglove.SceneUpdate", "protobuf"),
    ("/skin/v1", "skin.Skin", "protobuf"),
    ("/wrench/v1", "wrench.Wrench", "protobuf"),
    ("/method", "foxglove.Log", "protobuf"),
    ("/method/scene", "foxglove.SceneUpdate", "protobuf"),
    ("/method/map", "foxglove.Grid", "protobuf"),
    ("/robot_description", "std_msgs/msg/String", "json"),
];

#[test]
fn a_recorded_run_reads_back_complete_and_changes_nothing() {
    let workcell = Arc::new(Workcell::default());
    let simulation = Simulation::new(&workcell, World::physical());
    let scene = Scene::default();
    let method = Method::named("tuned").unwrap();
    let path =
        std::env::temp_dir().join(format!("blindgrasp-recording-{}.mcap", std::process::id()));
    let recording = Recording::of_scene(&path, &simulation, &scene).unwrap();
    let (recorded, stats) = recording.run(&simulation, &scene, &method);
    let stats = stats.unwrap();
    assert_eq!(recorded.objects_placed, 1, "the default scene is cleared");

    let bytes = std::fs::read(&path).unwrap();
    assert_eq!(bytes.len() as u64, stats.bytes);
    let mut counts: BTreeMap<String, u64> = BTreeMap::new();
    let mut last_ns: BTreeMap<String, u64> = BTreeMap::new();
    let mut file_order_ns = 0;
    let mut tf_and_joints: Vec<(FrameTransforms, JointStates)> = Vec::new();
    let mut pending_tf = None;
    let mut urdf_from_topic = None;
    let mut last_map = None;
    for message in mcap::MessageStream::new(&bytes).unwrap() {
        let message = message.unwrap();
        let topic = message.channel.topic.clone();
        let schema = message
            .channel
            .schema
            .as_ref()
            .expect("every channel has a schema");
        let expected = TOPICS
            .iter()
            .find(|(t, ..)| *t == topic)
            .unwrap_or_else(|| panic!("unexpected topic {topic}"));
        assert_eq!(
            (
                schema.name.as_str(),
                message.channel.message_encoding.as_str()
            ),
            (expected.1, expected.2),
            "{topic}"
        );
        assert_eq!(message.log_time, message.publish_time);
        assert!(
            message.log_time >= file_order_ns,
            "{topic} goes back in time"
        );
        file_order_ns = message.log_time;
        assert!(message.log_time >= *last_ns.get(&topic).unwrap_or(&0));
        last_ns.insert(topic.clone(), message.log_time);
        *counts.entry(topic.clone()).or_default() += 1;
        match topic.as_str() {
            "/tf" => pending_tf = Some(FrameTransforms::decode(&message.data[..]).unwrap()),
            "/joint_states" => {
                let joints = JointStates::decode(&message.data[..]).unwrap();
                tf_and_joints.push((pending_tf.take().expect("/tf before /joint_states"), joints));
            }
            "/method/map" => last_map = Some(Grid::decode(&message.data[..]).unwrap()),
            "/robot_description" => {
                let json: serde_json::Value = serde_json::from_slice(&message.data).unwrap();
                urdf_from_topic = Some(json["data"].as_str().unwrap().to_string());
            }
            _ => {}
        }
    }
    for (topic, ..) in TOPICS {
        assert!(counts.contains_key(topic), "{topic} missing");
    }
    // The sensors' rates over the run's simulated time (the robot starts at 0 s).
    let sim_s = recorded.sim_time_s;
    let expect_about = |topic: &str, rate_hz: f64| {
        let expected = sim_s * rate_hz;
        let got = counts[topic] as f64;
        assert!(
            (got - expected).abs() <= 2.0,
            "{topic}: {got} messages, {expected} expected"
        );
    };
    expect_about("/skin/v1", workcell.skin.rate_hz);
    expect_about("/wrench/v1", workcell.ft.rate_hz);
    for topic in ["/tf", "/joint_states", "/scene", "/skin/pads"] {
        assert_eq!(
            counts[topic], counts["/skin/v1"],
            "{topic} beside every skin sample"
        );
    }
    assert_eq!(counts["/method"], recorded.timeline.len() as u64);
    // The map after every event that swept the table, the last as the run left it.
    let sweeping = recorded
        .timeline
        .iter()
        .filter(|e| {
            matches!(
                e.event,
                Event::Pan { .. } | Event::Descent { touched: false, .. } | Event::Sweep { .. }
            )
        })
        .count();
    assert_eq!(counts["/method/map"], sweeping as u64);
    let map = TableMap::from_events(&workcell, recorded.timeline.iter().map(|e| &e.event));
    let grid = last_map.expect("a map was recorded");
    let (columns, rows, _) = map.grid();
    assert_eq!(grid.column_count as usize, columns);
    assert_eq!(grid.data.len(), 4 * columns * rows);
    let known = map
        .cells()
        .filter(|(_, k)| k.probed || k.swept_by_pads)
        .count();
    let opaque = grid.data.chunks(4).filter(|rgba| rgba[3] > 0).count();
    assert!(
        known > 0 && opaque == known,
        "{opaque} cells drawn, {known} known"
    );
    assert_eq!(counts["/robot_description"], 1);

    // The Foxglove layout in the repository shows topics this recording has.
    let layout: serde_json::Value =
        serde_json::from_str(include_str!("../../../docs/foxglove_layout.json")).unwrap();
    let mut named = Vec::new();
    topics_named(&layout, &mut named);
    assert!(named.len() >= 5, "{named:?}");
    for topic in named {
        assert!(
            counts.contains_key(&topic),
            "the layout shows {topic}, not recorded"
        );
    }

    // The URDF parses, and its joints put every link where /tf says it is.
    let urdf_text = urdf_from_topic.unwrap();
    let robot = urdf_rs::read_from_string(&urdf_text).unwrap();
    for (tf, joints) in tf_and_joints.iter().step_by(97) {
        let positions: BTreeMap<&str, f64> = joints
            .joints
            .iter()
            .map(|j| (j.name.as_str(), j.position.unwrap()))
            .collect();
        for transform in &tf.transforms {
            let joint = robot
                .joints
                .iter()
                .find(|j| j.child.link == transform.child_frame_id)
                .unwrap_or_else(|| panic!("no joint makes {}", transform.child_frame_id));
            assert_eq!(joint.parent.link, transform.parent_frame_id);
            let q = positions.get(joint.name.as_str()).copied().unwrap_or(0.0);
            let from_urdf = joint_transform(joint, q);
            let t = transform.translation.as_ref().unwrap();
            let r = transform.rotation.as_ref().unwrap();
            let from_tf = Isometry3::from_parts(
                Translation3::new(t.x, t.y, t.z),
                UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(r.w, r.x, r.y, r.z)),
            );
            let gap = from_urdf.inverse() * from_tf;
            assert!(
                gap.translation.vector.norm() < 1e-5,
                "{}: {gap:?}",
                joint.name
            );
            assert!(gap.rotation.angle() < 1e-5, "{}: {gap:?}", joint.name);
        }
    }

    // Attachments: the URDF, the result, and the scene and method that made it.
    let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
    let attachments: BTreeMap<String, Vec<u8>> = summary
        .attachment_indexes
        .iter()
        .map(|index| {
            let a = mcap::read::attachment(&bytes, index).unwrap();
            (a.name.clone(), a.data.into_owned())
        })
        .collect();
    assert_eq!(
        String::from_utf8(attachments["robot.urdf"].clone()).unwrap(),
        urdf_text
    );
    let result: serde_json::Value = serde_json::from_slice(&attachments["result.json"]).unwrap();
    assert_eq!(result, serde_json::to_value(&recorded).unwrap());
    // The attached scene, method and world run the same run again, without recording:
    // recording watched only, and the file holds what it takes to reproduce it.
    let scene_text = String::from_utf8(attachments["scene.toml"].clone()).unwrap();
    let again_scene = Scene::from_toml(&scene_text, &workcell.cell).unwrap();
    assert_eq!(again_scene, scene);
    let method_text = String::from_utf8(attachments["method.toml"].clone()).unwrap();
    let again_method = Method::named("tuned")
        .unwrap()
        .with_overrides(&method_text, &workcell)
        .unwrap();
    let world_text = String::from_utf8(attachments["world.toml"].clone()).unwrap();
    let again_world = World::from_toml(&world_text, "physical").unwrap();
    assert_eq!(again_world, simulation.world);
    let again_simulation = Simulation::new(&workcell, again_world);
    let again = run_scene(&again_scene, &again_simulation, &again_method);
    let without_wall = |r: &blindgrasp_experiments::RunResult| {
        let mut json = serde_json::to_value(r).unwrap();
        json.as_object_mut().unwrap().remove("wall_time_s");
        json
    };
    assert_eq!(without_wall(&again), without_wall(&recorded));
    let _ = std::fs::remove_file(&path);
}

fn joint_transform(joint: &urdf_rs::Joint, q: f64) -> Isometry3<f64> {
    let [x, y, z] = joint.origin.xyz.0;
    let [roll, pitch, yaw] = joint.origin.rpy.0;
    let origin = Isometry3::from_parts(
        Translation3::new(x, y, z),
        UnitQuaternion::from_euler_angles(roll, pitch, yaw),
    );
    let axis = Vector3::from(joint.axis.xyz.0);
    let motion = match joint.joint_type {
        urdf_rs::JointType::Revolute => Isometry3::rotation(axis * q),
        urdf_rs::JointType::Prismatic => Isometry3::translation(axis.x * q, axis.y * q, axis.z * q),
        _ => Isometry3::identity(),
    };
    origin * motion
}

/// Every topic a layout names: config keys and values that start with a slash, up to a
/// message path's first field.
fn topics_named(value: &serde_json::Value, out: &mut Vec<String>) {
    let mut note = |text: &str| {
        if text.starts_with('/') {
            out.push(text.split(['.', '[']).next().unwrap().to_string());
        }
    };
    match value {
        serde_json::Value::String(text) => note(text),
        serde_json::Value::Array(items) => items.iter().for_each(|v| topics_named(v, out)),
        serde_json::Value::Object(map) => {
            for (key, v) in map {
                if key.starts_with('/') {
                    out.push(key.clone());
                }
                topics_named(v, out);
            }
        }
        _ => {}
    }
}

#[test]
fn a_campaign_keeps_the_recordings_of_the_runs_that_lost_an_object() {
    // The paper's method loses the shape objects it grasps at pad height; ours places them.
    let (paper_lost, paper_kept) = recorded_shape_campaign("paper");
    assert!(!paper_lost.is_empty());
    assert_eq!(paper_kept, paper_lost);
    let (tuned_lost, tuned_kept) = recorded_shape_campaign("tuned");
    assert_eq!(
        tuned_kept, tuned_lost,
        "placed every object: no recording kept, none left half-written"
    );
}

/// Two runs of the quick shape experiment with `--record failures`: the runs that lost an
/// object, by their records, and the files the recordings folder holds.
fn recorded_shape_campaign(method: &str) -> (Vec<String>, Vec<String>) {
    use blindgrasp_experiments::campaign::Campaign;
    use blindgrasp_experiments::protocol::Experiment;
    use blindgrasp_experiments::record::{CampaignRecorder, Keep};
    use blindgrasp_experiments::records::Runs;

    let dir = std::env::temp_dir().join(format!(
        "blindgrasp-recordings-{method}-{}",
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&dir);
    let recordings = dir.join("recordings");
    std::fs::create_dir_all(&recordings).unwrap();
    let workcell = Arc::new(Workcell::default());
    let simulation = Simulation::new(&workcell, World::physical());
    let campaign = Campaign {
        experiments: vec![Experiment::Shape],
        method: Method::named(method).unwrap(),
        baseline: Method::named("baseline").unwrap(),
        sensors: blindgrasp_experiments::campaign::Sensors::preset("lab").unwrap(),
        repetitions: Some(1),
        quick: true,
        shard: None,
        jobs: 2,
        out: dir.clone(),
        max_runs: Some(2),
        random_tables: blindgrasp_experiments::random_tables::Tables::DEFAULT,
        simulation: simulation.clone(),
    };
    let recorder = CampaignRecorder::new(&recordings, Keep::Failures, &simulation);
    campaign
        .run_with(&|run| recorder.run(run), &|_| {})
        .unwrap();
    assert!(recorder.problems.lock().unwrap().is_empty());
    let runs = Runs::read(&campaign.runs_path()).unwrap();
    let mut lost: Vec<String> = runs
        .sorted_records()
        .iter()
        .filter(|r| r.result.view.placed() != r.result.view.objects_total)
        .map(|r| format!("shape-{}-rep{}-{method}.mcap", r.setting, r.repetition))
        .collect();
    lost.sort();
    let mut kept: Vec<String> = std::fs::read_dir(&recordings)
        .unwrap()
        .map(|entry| entry.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    kept.sort();
    assert_eq!(
        recorder.kept.load(std::sync::atomic::Ordering::Relaxed),
        kept.len()
    );
    let _ = std::fs::remove_dir_all(&dir);
    (lost, kept)
}

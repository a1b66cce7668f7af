//! Honest physics: objects rest, fast pushes disturb more than slow ones, runs repeat.

mod support;

use std::f64::consts::FRAC_PI_2;

use blindgrasp_hardware::{JointMoveSettings, LinearMoveSettings, Robot, StopCause, StopWhen};
use blindgrasp_model::objects::ObjectKind;
use blindgrasp_model::scene::{PlacedObject, Scene, SensorSettings};
use blindgrasp_model::ur10e::Ur10e;
use blindgrasp_model::world::World;
use blindgrasp_sim::{SimConfig, SimRobot};
use nalgebra::{Point3, Vector2, Vector3};
use support::*;

#[test]
fn each_object_settles_upright_and_stays_put() {
    // The solver runs every step: the free-space fast path would freeze resting objects and
    // prove nothing.
    let config = SimConfig {
        free_space_fast_path: false,
        ..SimConfig::default()
    };
    let objects = ObjectKind::YCB
        .iter()
        .enumerate()
        .map(|(i, kind)| placed(*kind, -0.3 + 0.15 * i as f64, 0.6, 20.0 * i as f64))
        .collect();
    let scene = scene(objects, NO_NOISE, 1);
    let mut robot = SimRobot::new(&scene, &lab(), &World::physical(), config, Ur10e::HOME).unwrap();
    let settled = robot.objects();
    robot.wait(2.0).unwrap();
    assert!(robot.stats().free_space_ticks == 0);
    for (before, after) in settled.iter().zip(robot.objects()) {
        let drift = (after.pose.translation.vector - before.pose.translation.vector).norm();
        assert!(after.tilt_rad.to_degrees() < 2.0, "{:?} tilts", after.kind);
        assert!(
            drift < 0.001,
            "{:?} drifted {:.2} mm",
            after.kind,
            drift * 1e3
        );
    }
}

#[test]
fn each_object_placed_lying_rests_on_its_side_where_the_scene_put_it() {
    let config = SimConfig {
        free_space_fast_path: false,
        ..SimConfig::default()
    };
    // Each along its yaw, 16 cm apart across the table.
    let objects: Vec<PlacedObject> = ObjectKind::YCB
        .iter()
        .enumerate()
        .map(|(i, kind)| {
            placed(*kind, -0.32 + 0.16 * i as f64, 0.75, 90.0 + 5.0 * i as f64).lying()
        })
        .collect();
    let scene = scene(objects.clone(), NO_NOISE, 1);
    scene.validate_placement(&lab().cell).unwrap();
    let mut robot = SimRobot::new(&scene, &lab(), &World::physical(), config, Ur10e::HOME).unwrap();
    robot.wait(2.0).unwrap();
    for (placed, after) in objects.iter().zip(robot.objects()) {
        // Its middle, half its height up its own axis from its frame's origin.
        let middle = after.pose * nalgebra::Point3::new(0.0, 0.0, placed.model.height_m / 2.0);
        let off_m = (middle.xy() - placed.centre()).norm();
        assert!(
            off_m < 0.01,
            "{:?} {:.1} mm from where it was put",
            after.kind,
            off_m * 1e3
        );
        assert!(
            (after.tilt_rad.to_degrees() - 90.0).abs() < 2.0,
            "{:?} tilts {:.1}°",
            after.kind,
            after.tilt_rad.to_degrees()
        );
        // Its axis along the yaw, either way.
        let axis = after.pose.rotation * nalgebra::Vector3::z();
        let along = nalgebra::Vector3::new(placed.yaw_rad.cos(), placed.yaw_rad.sin(), 0.0);
        assert!(
            axis.dot(&along).abs() > 0.999,
            "{:?} axis {axis:?}",
            after.kind
        );
        let resting_m = middle.z - placed.lying_rest_height_m();
        assert!(
            resting_m.abs() < 0.003,
            "{:?} {:.1} mm off the table",
            after.kind,
            resting_m * 1e3
        );
    }
}

#[test]
fn a_new_workcell_starts_with_every_object_resting_on_the_mat() {
    // The fast path on: placed just above the mat, objects must still be let down onto it.
    let objects = ObjectKind::YCB
        .iter()
        .enumerate()
        .map(|(i, kind)| placed(*kind, -0.3 + 0.15 * i as f64, 0.6, 0.0))
        .collect();
    let robot = robot_at(&scene(objects, NO_NOISE, 1), Ur10e::HOME);
    for object in robot.objects() {
        let z = object.pose.translation.z;
        assert!(z.abs() < 2e-4, "{:?} rests at z = {z} m", object.kind);
    }
}

/// The open gripper's leading finger swept along −x into a standing chips can at
/// `speed_m_s`, low (below the can's tipping height r/μ ≈ 4.7 cm), stopping when the wrist
/// feels it; how far the can ends from where it stood, and its tilt.
fn push_can(speed_m_s: f64) -> (f64, f64) {
    let scene = scene(
        vec![placed(ObjectKind::ChipsCan, 0.0, 0.6, 0.0)],
        NO_NOISE,
        4,
    );
    let mut robot = robot_at(&scene, Ur10e::HOME);
    robot.open_gripper(0.15).unwrap();
    let height = 0.04;
    go_tool_down(
        &mut robot,
        Point3::new(0.25, 0.6, height + 0.2),
        Vector2::x(),
    );
    line(&mut robot, Point3::new(0.25, 0.6, height), 0.2);
    let push = LinearMoveSettings {
        speed_m_s,
        accel_m_s2: 8.0,
    };
    let outcome = robot
        .move_linear(
            Point3::new(-0.1, 0.6, height),
            push,
            StopWhen::force_against(-Vector3::x(), 3.0),
        )
        .unwrap();
    assert!(outcome.detection.is_some(), "the push was not felt");
    robot.wait(2.0).unwrap();
    let can = &robot.objects()[0];
    let moved = (can.pose.translation.vector - Vector3::new(0.0, 0.6, 0.0)).norm();
    (moved, can.tilt_rad.to_degrees())
}

#[test]
fn a_fast_push_disturbs_a_light_object_more_than_a_slow_one() {
    let (slow_moved, slow_tilt) = push_can(0.05);
    let (fast_moved, fast_tilt) = push_can(1.0);
    // Slowly, the arm stops within millimetres of touching: the can barely moves.
    assert!(
        slow_moved < 0.01,
        "the slow push moved the can {slow_moved:.3} m"
    );
    assert!(
        slow_tilt < 5.0,
        "the slow push tipped the can ({slow_tilt:.0}°)"
    );
    // Fast, the same detection comes later in distance and the braking is longer: the can is
    // shoved centimetres, or knocked over.
    assert!(
        fast_moved > slow_moved + 0.02 || fast_tilt > 45.0,
        "fast: {fast_moved:.3} m, {fast_tilt:.0}°; slow: {slow_moved:.3} m, {slow_tilt:.0}°"
    );
}

/// A short scripted session touching everything: skin descent onto an object, a tool sweep
/// with force detection, a grasp.
fn session(scene: &Scene) -> (Vec<u32>, Vec<f64>) {
    let mut robot = robot_at(scene, stretched(FRAC_PI_2, 0.35));
    let mut readings = Vec::new();
    let descent = JointMoveSettings {
        speed_rad_s: 0.3,
        accel_rad_s2: 1.4,
    };
    robot
        .move_joints(stretched(FRAC_PI_2, 0.0), descent, StopWhen::skin())
        .unwrap();
    readings.extend(robot.skin().pads.iter().filter_map(|p| p.value));
    robot
        .move_joints(stretched(FRAC_PI_2, 0.35), descent, StopWhen::NEVER)
        .unwrap();
    robot
        .move_joints(Ur10e::HOME, JointMoveSettings::default(), StopWhen::NEVER)
        .unwrap();
    robot.open_gripper(0.15).unwrap();
    go_tool_down(&mut robot, Point3::new(0.0, 0.8, 0.245), Vector2::y());
    line(&mut robot, Point3::new(0.0, 0.8, 0.045), 0.2);
    robot
        .move_linear(
            Point3::new(0.0, 0.5, 0.045),
            LinearMoveSettings::at_speed(0.05),
            StopWhen::force_against(-Vector3::y(), 3.0),
        )
        .unwrap();
    let wrench = robot.wrench();
    readings.extend(wrench.force_n.iter().chain(wrench.torque_nm.iter()));
    readings.push(robot.time_s());
    (robot.state_bits(), readings)
}

#[test]
fn the_same_scene_and_seed_give_bit_identical_runs_and_another_seed_other_noise() {
    let objects = vec![placed(ObjectKind::MustardBottle, 0.0, 0.6, 30.0)];
    let first = session(&scene(objects.clone(), SensorSettings::default(), 42));
    let again = session(&scene(objects.clone(), SensorSettings::default(), 42));
    assert_eq!(first.0, again.0, "body states differ");
    assert_eq!(
        first.1.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
        again.1.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
        "sensor readings differ"
    );
    let other = session(&scene(objects, SensorSettings::default(), 43));
    assert_ne!(first.1, other.1, "another seed must change the noise");
}

#[test]
fn a_motion_carried_on_in_controller_cycles_is_the_motion_run_at_once() {
    // A descent onto a bottle, stopping on the skin: run whole, and in 2 ms cycles as a
    // virtual controller would step it.
    let objects = vec![placed(ObjectKind::MustardBottle, 0.0, 0.6, 30.0)];
    let scene = scene(objects, SensorSettings::default(), 42);
    let descent = JointMoveSettings {
        speed_rad_s: 0.3,
        accel_rad_s2: 1.4,
    };
    let (start, target) = (stretched(FRAC_PI_2, 0.35), stretched(FRAC_PI_2, 0.0));
    let mut whole = robot_at(&scene, start);
    let at_once = whole
        .move_joints(target, descent, StopWhen::skin())
        .unwrap();
    let mut cycled = robot_at(&scene, start);
    cycled
        .start_joint_move(target, descent, StopWhen::skin())
        .unwrap();
    let mut cycles = 0;
    let outcome = loop {
        cycles += 1;
        let until = cycled.time_s() + 0.002;
        if let Some(outcome) = cycled.advance(until).unwrap() {
            break outcome;
        }
        assert!(
            cycled.time_s() >= until - 1e-12,
            "a cycle short of its time"
        );
    };
    assert!(cycles > 100, "{cycles} cycles");
    assert!(matches!(
        outcome.detection.as_ref().map(|d| &d.cause),
        Some(StopCause::Skin { .. })
    ));
    assert_eq!(outcome, at_once);
    assert_eq!(
        cycled.state_bits(),
        whole.state_bits(),
        "body states differ"
    );
    // Nothing started: the arm holds where it is while the clock goes on.
    let (joints, until) = (cycled.joints(), cycled.time_s() + 1.0);
    assert_eq!(cycled.advance(until).unwrap(), None);
    assert!(cycled.time_s() >= until - 1e-9);
    assert_eq!(cycled.joints(), joints);
    // A motion stopped on the way decelerates and ends short of its target.
    cycled
        .start_joint_move(start, descent, StopWhen::NEVER)
        .unwrap();
    assert_eq!(cycled.advance(cycled.time_s() + 0.3).unwrap(), None);
    cycled.stop_motion();
    let stopped = loop {
        if let Some(outcome) = cycled.advance(cycled.time_s() + 0.002).unwrap() {
            break outcome;
        }
    };
    assert!(
        stopped.end_joints.distance(&start) > 0.05,
        "it went on to its target"
    );
    assert_eq!(stopped.detection, None);
}

/// A chips can lying on the mat with its axis along y, its frame's origin where it must be
/// for the cylinder (r 3.75 cm, 25 cm long) to rest centred at (x, y).
fn lying_can_pose(x: f64, y: f64) -> blindgrasp_model::Pose {
    blindgrasp_model::Pose::new(Vector3::new(x, y + 0.125, 0.0375), Vector3::x() * FRAC_PI_2)
}

#[test]
fn a_can_rolling_on_the_mat_stops_within_a_few_centimetres() {
    let config = SimConfig {
        free_space_fast_path: false,
        ..SimConfig::default()
    };
    let scene = scene(
        vec![placed(ObjectKind::ChipsCan, -0.2, 0.6, 0.0)],
        NO_NOISE,
        2,
    );
    let mut robot = SimRobot::new(&scene, &lab(), &World::physical(), config, Ur10e::HOME).unwrap();
    let (speed, radius) = (0.2, 0.0375);
    robot.set_object_state(
        0,
        &lying_can_pose(-0.2, 0.6),
        &Vector3::new(speed, 0.0, 0.0),
        &Vector3::new(0.0, speed / radius, 0.0),
    );
    robot.wait(1.5).unwrap();
    let p = robot.objects()[0].pose.translation.vector;
    let rolled = p.x + 0.2;
    assert!(
        (0.01..0.06).contains(&rolled),
        "rolled {:.1} cm",
        rolled * 100.0
    );
    robot.wait(0.5).unwrap();
    let still = robot.objects()[0].pose.translation.vector;
    assert!(
        (still - p).norm() < 1e-3,
        "still rolling: {:.1} mm in 0.5 s",
        (still - p).norm() * 1e3
    );
}

#[test]
fn a_can_rolled_off_the_table_lands_on_the_floor_and_stays_in_the_cell() {
    let scene = scene(
        vec![placed(ObjectKind::ChipsCan, -0.38, 0.6, 0.0)],
        NO_NOISE,
        2,
    );
    let mut robot = robot_at(&scene, Ur10e::HOME);
    let (speed, radius) = (1.0, 0.0375);
    robot.set_object_state(
        0,
        &lying_can_pose(-0.38, 0.6),
        &Vector3::new(-speed, 0.0, 0.0),
        &Vector3::new(0.0, -speed / radius, 0.0),
    );
    robot.wait(20.0).expect("no physics failure");
    let can = &robot.objects()[0];
    let p = can.pose.translation.vector;
    let cell = lab().cell;
    assert!(can.off_table, "{p:?}");
    assert!((p.z - cell.floor_z_m).abs() < 0.05, "{p:?}");
    assert!(
        cell.fence.contains(nalgebra::Point2::new(p.x, p.y)),
        "{p:?}"
    );
    let before = p;
    robot.wait(1.0).unwrap();
    let after = robot.objects()[0].pose.translation.vector;
    assert!((after - before).norm() < 1e-3, "still moving on the floor");
}

/// A detection as a scripted session saw it: what fired, when, and where the tool was.
type Seen = (String, f64, Point3<f64>);

/// What a scripted session saw and did: each motion's detection and where the object ended,
/// with the given simulator settings.
fn scripted_outcome(config: SimConfig) -> (Vec<Option<Seen>>, blindgrasp_model::Pose, u64) {
    let scene = scene(
        vec![placed(ObjectKind::ChipsCan, 0.0, 0.7, 0.0)],
        SensorSettings::default(),
        8,
    );
    let mut robot = SimRobot::new(
        &scene,
        &lab(),
        &World::physical(),
        config,
        stretched(FRAC_PI_2, 0.35),
    )
    .unwrap();
    let descent = JointMoveSettings {
        speed_rad_s: 0.12,
        accel_rad_s2: 2.8,
    };
    let mut seen = Vec::new();
    let mut note = |outcome: blindgrasp_hardware::MotionOutcome| {
        seen.push(
            outcome
                .detection
                .map(|d| (format!("{:?}", d.cause), d.time_s, d.tcp)),
        );
    };
    for pan_deg in [80.0f64, 90.0] {
        let pan = pan_deg.to_radians();
        note(
            robot
                .move_joints(
                    stretched(pan, 0.35),
                    JointMoveSettings::default(),
                    StopWhen::skin(),
                )
                .unwrap(),
        );
        note(
            robot
                .move_joints(stretched(pan, 0.0), descent, StopWhen::skin())
                .unwrap(),
        );
        note(
            robot
                .move_joints(stretched(pan, 0.35), descent, StopWhen::NEVER)
                .unwrap(),
        );
    }
    note(
        robot
            .move_joints(Ur10e::HOME, JointMoveSettings::default(), StopWhen::NEVER)
            .unwrap(),
    );
    go_tool_down(&mut robot, Point3::new(0.0, 0.95, 0.24), Vector2::y());
    line(&mut robot, Point3::new(0.0, 0.95, 0.04), 0.15);
    note(
        robot
            .move_linear(
                Point3::new(0.0, 0.5, 0.04),
                LinearMoveSettings::at_speed(0.05),
                StopWhen::force_against(-Vector3::y(), 3.0),
            )
            .unwrap(),
    );
    (
        seen,
        robot.objects()[0].pose,
        robot.stats().free_space_ticks,
    )
}

#[test]
fn the_free_space_fast_path_changes_no_outcome() {
    let (fast, fast_pose, fast_ticks) = scripted_outcome(SimConfig::default());
    let (full, full_pose, full_ticks) = scripted_outcome(SimConfig {
        free_space_fast_path: false,
        ..SimConfig::default()
    });
    assert!(fast_ticks > 0 && full_ticks == 0);
    assert_eq!(fast.len(), full.len());
    let skin_period_s = 1.0 / lab().skin.rate_hz;
    for (a, b) in fast.iter().zip(&full) {
        match (a, b) {
            (None, None) => {}
            (Some((cause_a, t_a, tcp_a)), Some((cause_b, t_b, tcp_b))) => {
                let kind = cause_a.split(' ').next();
                assert_eq!(kind, cause_b.split(' ').next());
                if kind == Some("Skin") {
                    assert!((t_a - t_b).abs() <= skin_period_s, "{t_a} vs {t_b}");
                } else {
                    // The fast path carries the fingers at their openings, the solver lets them
                    // sag under the arm's accelerations: the leading finger meets the can
                    // within a few millimetres of the same place.
                    let apart = (tcp_a - tcp_b).norm();
                    assert!(apart < 0.004, "felt {:.1} mm apart", apart * 1e3);
                }
            }
            _ => panic!("the paths disagree: {a:?} vs {b:?}"),
        }
    }
    // Both descents and the sweep meet the can.
    assert!(
        fast[1].is_some() && fast[4].is_some() && fast[7].is_some(),
        "{fast:?}"
    );
    // Pushed by the sweep until felt, the can ends where the two detections were, give or take.
    let moved = (fast_pose.translation.vector - full_pose.translation.vector).norm();
    assert!(moved < 0.005, "the can ends {:.1} mm apart", moved * 1e3);
}

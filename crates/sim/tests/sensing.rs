//! The skin and the wrist force sensor, against what really touches what.

mod support;

use std::f64::consts::FRAC_PI_2;

use blindgrasp_hardware::{JointMoveSettings, LinearMoveSettings, Robot, StopCause, StopWhen};
use blindgrasp_model::objects::ObjectKind;
use blindgrasp_model::scene::SensorSettings;
use blindgrasp_model::skin::arm_pads;
use blindgrasp_model::trajectory::Trajectory;
use blindgrasp_model::ur10e::Link;
use nalgebra::{Point3, Vector2, Vector3};
use support::*;

/// Lift speed of the descent: the pads near the elbow move at about 0.1 m/s.
const DESCENT: JointMoveSettings = JointMoveSettings {
    speed_rad_s: 0.15,
    accel_rad_s2: 1.4,
};

#[test]
fn lowering_the_stretched_arm_fires_the_pad_that_touches_within_a_skin_period() {
    let skin = lab().skin;
    let threshold_depth_m = skin.touch_threshold / skin.gain_per_m;
    for kind in ObjectKind::YCB {
        let scene = scene(vec![placed(kind, 0.0, 0.6, 0.0)], NO_NOISE, 3);
        let start = stretched(FRAC_PI_2, 0.35);
        let mut robot = robot_at(&scene, start);
        let target = stretched(FRAC_PI_2, 0.0);

        // When would a pad first touch, and first be pressed to the threshold, if nothing
        // stopped the arm? Sampled every millisecond along the same planned motion.
        let plan = Trajectory::joint_move(robot.arm(), start, target, DESCENT).unwrap();
        let mut first_touch = None;
        let mut threshold_reached = None;
        let mut t = 0.0;
        while t < plan.duration() && threshold_reached.is_none() {
            let depth = robot.pad_compression_at(&plan.joints_at(t))[..10]
                .iter()
                .cloned()
                .fold(0.0, f64::max);
            if depth > 0.0 && first_touch.is_none() {
                first_touch = Some(t);
            }
            if depth > threshold_depth_m {
                threshold_reached = Some(t);
            }
            t += 1e-3;
        }
        let t0 = robot.time_s();
        let first_touch = t0 + first_touch.expect("the descent meets the object");
        let threshold_reached = t0 + threshold_reached.expect("and presses into it");

        let outcome = robot
            .move_joints(target, DESCENT, StopWhen::skin())
            .unwrap();
        let detection = outcome.detection.expect("a pad fires");
        let StopCause::Skin { pads } = &detection.cause else {
            panic!("{kind:?}: stopped by {:?}", detection.cause)
        };
        let skin_period = 1.0 / skin.rate_hz;
        assert!(
            detection.time_s >= first_touch,
            "{kind:?}: fired before contact"
        );
        assert!(
            detection.time_s <= threshold_reached + skin_period + 1e-9,
            "{kind:?}: fired at {:.4} s, pressed to threshold at {:.4} s",
            detection.time_s,
            threshold_reached
        );
        // The arm keeps moving for the latency, then decelerates: it ends past the detection.
        assert!(outcome.end_time_s >= detection.time_s + skin.latency_s);
        let compression = robot.pad_compression_at(&outcome.end_joints);
        for &pad in pads {
            assert!(
                compression[pad] > 0.0,
                "{kind:?}: pad {pad} fired but touches nothing"
            );
            let link = arm_pads()[pad].link;
            assert!(
                matches!(link, Link::UpperArm | Link::Forearm),
                "{kind:?}: pad {pad} on {link:?}"
            );
        }
    }
}

#[test]
fn an_empty_table_never_fires_a_pad() {
    let scene = scene(vec![], SensorSettings::default(), 5);
    let mut robot = robot_at(&scene, stretched(FRAC_PI_2, 0.35));
    // Down to the safety height, with the default noise.
    let outcome = robot
        .move_joints(stretched(FRAC_PI_2, 0.0), DESCENT, StopWhen::skin())
        .unwrap();
    assert_eq!(outcome.detection, None);
    // Lowered into the table, the pads ignore it: the robot protective-stops on the contact.
    let outcome = robot
        .move_joints(stretched(FRAC_PI_2, -0.12), DESCENT, StopWhen::skin())
        .unwrap();
    let detection = outcome.detection.expect("the arm meets the table");
    assert!(
        matches!(detection.cause, StopCause::Protective { .. }),
        "{:?}",
        detection.cause
    );
    assert!(robot.skin().touched_pads().is_empty());
}

/// The contact-detection threshold a sweep uses, N: above the tool's own inertia at the
/// default 1.2 m/s² (1.2 N) and ~4σ of the 50 ms mean of the UR10e's force noise.
const SWEEP_THRESHOLD_N: f64 = 3.0;
const SWEEP_SPEED_M_S: f64 = 0.05;
/// Low enough that the finger pushes the objects sliding, not toppling.
const PROBE_HEIGHT_M: f64 = 0.045;

#[test]
fn a_slow_tool_sweep_into_an_object_detects_it_within_a_few_millimetres() {
    for kind in ObjectKind::YCB {
        let scene = scene(
            vec![placed(kind, 0.0, 0.6, 0.0)],
            SensorSettings::default(),
            11,
        );
        let mut robot = robot_at(&scene, blindgrasp_model::ur10e::Ur10e::HOME);
        robot.open_gripper(0.15).unwrap();
        let start = Point3::new(0.0, 0.78, PROBE_HEIGHT_M);
        go_tool_down(&mut robot, start + Vector3::z() * 0.2, Vector2::y());
        line(&mut robot, start, 0.1);
        let gap = robot.gripper_object_gap_m();
        let direction = -Vector3::y();
        let outcome = robot
            .move_linear(
                Point3::new(0.0, 0.45, PROBE_HEIGHT_M),
                LinearMoveSettings::at_speed(SWEEP_SPEED_M_S),
                StopWhen::force_against(direction, SWEEP_THRESHOLD_N),
            )
            .unwrap();
        let detection = outcome.detection.expect("the object is felt");
        let travelled = (detection.tcp - start).norm();
        assert!(
            travelled > gap,
            "{kind:?}: detected after {travelled:.4} m, before contact at {gap:.4} m"
        );
        assert!(
            travelled - gap < 0.005,
            "{kind:?}: detected {:.1} mm after contact",
            (travelled - gap) * 1e3
        );
        let object = &robot.objects()[0];
        assert!(object.tilt_rad.to_degrees() < 10.0, "{kind:?} toppled");
    }
}

#[test]
fn a_long_sweep_over_an_empty_table_detects_nothing() {
    let scene = scene(vec![], SensorSettings::default(), 13);
    let mut robot = robot_at(&scene, blindgrasp_model::ur10e::Ur10e::HOME);
    let start = Point3::new(-0.35, 1.0, PROBE_HEIGHT_M);
    go_tool_down(&mut robot, start + Vector3::z() * 0.2, Vector2::y());
    line(&mut robot, start, 0.1);
    // 0.6 m out and back: 24 s of sweeping with the full sensor noise.
    for target in [Point3::new(0.35, 1.0, PROBE_HEIGHT_M), start] {
        let direction = target - tcp(&robot);
        let outcome = robot
            .move_linear(
                target,
                LinearMoveSettings::at_speed(SWEEP_SPEED_M_S),
                StopWhen::force_against(direction, SWEEP_THRESHOLD_N),
            )
            .unwrap();
        assert_eq!(outcome.detection, None);
    }
}

#[test]
fn the_wrist_reads_no_load_at_rest_and_the_gripper_weight_is_compensated() {
    let scene = scene(vec![], NO_NOISE, 1);
    let mut robot = robot_at(&scene, blindgrasp_model::ur10e::Ur10e::HOME);
    robot.wait(0.5).unwrap();
    let at_rest = robot.wrench();
    assert!(at_rest.force_n.norm() < 0.2, "{:?}", at_rest.force_n);
    // With noise on, the samples scatter with the stated standard deviation.
    let noisy = scene_with_noise();
    let mut robot = robot_at(&noisy, blindgrasp_model::ur10e::Ur10e::HOME);
    let mut sum = 0.0;
    let mut sum_sq = 0.0;
    let n = 400;
    for _ in 0..n {
        robot.wait(0.01).unwrap();
        let f = robot.wrench().force_n.x;
        sum += f;
        sum_sq += f * f;
    }
    let mean = sum / n as f64;
    let sd = (sum_sq / n as f64 - mean * mean).sqrt();
    assert!(mean.abs() < 0.6, "mean {mean}");
    assert!((sd - 3.6).abs() < 0.4, "sd {sd}");
}

fn scene_with_noise() -> blindgrasp_model::scene::Scene {
    scene(vec![], SensorSettings::default(), 21)
}

//! The sensor faults a scene can switch on, each against the truth; and the paper's preset.

mod support;

use std::f64::consts::FRAC_PI_2;

use blindgrasp_hardware::{JointMoveSettings, ProtectiveStop, Robot, StopCause, StopWhen};
use blindgrasp_model::objects::ObjectKind;
use blindgrasp_model::scene::SensorSettings;
use blindgrasp_model::ur10e::Ur10e;
use support::*;

#[test]
fn a_drifting_wrist_wanders_slowly_from_zero_and_a_steady_one_does_not() {
    let drifting = SensorSettings {
        ft_drift_n_per_sqrt_s: 1.0,
        ..NO_NOISE
    };
    let mut robot = robot_at(&scene(vec![], drifting, 3), Ur10e::HOME);
    let mut steady = robot_at(&scene(vec![], NO_NOISE, 3), Ur10e::HOME);
    robot.wait(10.0).unwrap();
    steady.wait(10.0).unwrap();
    let offset = robot.wrench().force_n - steady.wrench().force_n;
    // σ after 10 s is √10 ≈ 3.2 N per axis.
    assert!(offset.norm() > 0.5, "drifted only {offset:?}");
    assert!(offset.norm() < 20.0, "drifted {offset:?}");
    // A random walk of the bias, not noise: two samples 2 ms apart nearly agree.
    let before = robot.wrench().force_n;
    robot.wait(0.002).unwrap();
    let step = (robot.wrench().force_n - before).norm();
    assert!(step < 0.2, "jumped {step} N in one sample");
}

#[test]
fn a_saturating_wrist_clips_at_its_range_while_the_safety_still_sees_the_load() {
    let saturating = SensorSettings {
        ft_saturates: true,
        ..NO_NOISE
    };
    let block = placed(ObjectKind::WoodBlock, 0.0, 0.6, 0.0);
    let mut robot = robot_at(&scene(vec![block], saturating, 1), Ur10e::HOME);
    let range_n = lab().ft.range_n;
    let weight_n = 9.81 * lab().gripper.total_mass_kg();
    let outcome = press_block_with_palm(&mut robot);
    let cause = outcome.detection.expect("a protective stop").cause;
    assert!(
        matches!(
            cause,
            StopCause::Protective {
                stop: ProtectiveStop::ForceLimit { .. }
            }
        ),
        "{cause:?}"
    );
    // Pressed with over 150 N, the sensor reads at most its range (plus the weight the
    // controller adds back when it compensates the gripper).
    let reading = robot.wrench().force_n;
    assert!(
        reading.iter().all(|f| f.abs() <= range_n + weight_n + 1e-9),
        "{reading:?}"
    );
}

#[test]
fn a_skin_with_false_positives_fires_with_nothing_touching() {
    let spurious = SensorSettings {
        skin_false_positive: 0.01,
        ..NO_NOISE
    };
    let descent = JointMoveSettings {
        speed_rad_s: 0.15,
        accel_rad_s2: 1.4,
    };
    let mut robot = robot_at(&scene(vec![], spurious, 5), stretched(FRAC_PI_2, 0.35));
    let outcome = robot
        .move_joints(stretched(FRAC_PI_2, 0.0), descent, StopWhen::skin())
        .unwrap();
    let detection = outcome
        .detection
        .expect("a spurious touch within the descent");
    let StopCause::Skin { pads } = &detection.cause else {
        panic!("{:?}", detection.cause)
    };
    let compression = robot.pad_compression_at(&detection.joints);
    assert!(pads.iter().all(|&p| compression[p] == 0.0));
}

#[test]
fn the_papers_preset_has_a_noise_free_wrist() {
    let mut robot = robot_at(&scene(vec![], SensorSettings::PAPER, 9), Ur10e::HOME);
    robot.wait(0.5).unwrap();
    assert!(robot.wrench().force_n.norm() < 0.2);
    let mut lab = robot_at(&scene(vec![], SensorSettings::LAB, 9), Ur10e::HOME);
    lab.wait(0.5).unwrap();
    assert!(
        lab.wrench().force_n.norm() > 0.5,
        "the lab's wrist is noisy"
    );
}

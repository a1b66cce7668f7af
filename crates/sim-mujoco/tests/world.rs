//! The MuJoCo world built from the workcell: objects rest where the scene puts them, the
//! gripper hangs on the weld with its weight, the fingers close on their servos.
#![cfg(feature = "mujoco")]

use blindgrasp_model::Pose;
use blindgrasp_model::objects::{ObjectKind, ObjectModel};
use blindgrasp_model::scene::{PlacedObject, Scene};
use blindgrasp_model::ur10e::{LinkFrames, Ur10e};
use blindgrasp_model::workcell::Workcell;
use blindgrasp_model::world::World;
use blindgrasp_sim_mujoco::{MujocoSettings, MujocoWorld};

const TICK_S: f64 = 1.0 / 240.0;

fn settings() -> MujocoSettings {
    MujocoSettings {
        timestep_s: TICK_S / 4.0,
        finger_servo_gain_n_s_m: 1.0e3,
    }
}

fn world_with(kind: ObjectKind) -> (MujocoWorld, PlacedObject) {
    let workcell = Workcell::default();
    let placed = PlacedObject::at(ObjectModel::ycb(kind).unwrap(), 0.1, 0.7, 0.3);
    let scene = Scene {
        objects: vec![placed.clone()],
        ..Scene::default()
    };
    let frames = workcell.arm.link_frames(&Ur10e::HOME);
    let world = MujocoWorld::new(
        &scene,
        &workcell,
        &World::physical(),
        &frames,
        &settings(),
        4,
    )
    .expect("the model loads");
    (world, placed)
}

#[test]
fn every_object_settles_where_the_scene_put_it() {
    for kind in [
        ObjectKind::ChipsCan,
        ObjectKind::MustardBottle,
        ObjectKind::WoodBlock,
    ] {
        let (mut world, placed) = world_with(kind);
        for _ in 0..240 {
            world.step();
        }
        let pose = world.object_pose(0);
        let start = placed.start_pose();
        let moved_m = (pose.translation.vector - start.translation.vector).norm();
        let (speed, spin) = world.object_speeds(0);
        assert!(moved_m < 2e-3, "{kind:?} moved {moved_m} m settling");
        assert!(
            speed < 2e-3 && spin < 2e-2,
            "{kind:?} still moving: {speed} m/s, {spin} rad/s"
        );
        assert!(world.state_is_finite());
    }
}

#[test]
fn the_weld_carries_the_gripper_s_weight() {
    let (mut world, _) = world_with(ObjectKind::ChipsCan);
    for _ in 0..240 {
        world.step();
    }
    let rg6 = Workcell::default().gripper;
    let weight_n = (rg6.body_mass_kg + 2.0 * rg6.finger_mass_kg) * 9.81;
    let (force, _) = world.weld_wrench_on_gripper();
    assert!(
        (force.z - weight_n).abs() < 0.01 * weight_n,
        "{force} N on a {weight_n} N gripper"
    );
    assert!(force.xy().norm() < 0.01 * weight_n, "{force}");
    let flange = Workcell::default()
        .arm
        .flange_pose(&Ur10e::HOME)
        .translation
        .vector;
    let lag_m = (world.palm_pose().translation.vector - flange).norm();
    assert!(lag_m < 1e-3, "the palm hangs {lag_m} m off the flange");
}

/// The links carry the path's speed: welded to a MuJoCo mocap body, which has none, the
/// gripper read 19.75 N lowered at 5 cm/s.
#[test]
fn the_weld_reads_the_gripper_s_weight_while_the_arm_moves() {
    let (mut world, _) = world_with(ObjectKind::ChipsCan);
    let rg6 = Workcell::default().gripper;
    let weight_n = (rg6.body_mass_kg + 2.0 * rg6.finger_mass_kg) * 9.81;
    let home = Workcell::default().arm.link_frames(&Ur10e::HOME);
    let speed_m_s = 0.05;
    for tick in 1..=480 {
        let dz = -speed_m_s * tick as f64 * TICK_S;
        let lowered = LinkFrames {
            poses: home.poses.map(|p| Pose::translation(0.0, 0.0, dz) * p),
        };
        world.drive_arm(&lowered);
        world.step();
        if tick > 120 {
            let (force, _) = world.weld_wrench_on_gripper();
            assert!(
                (force.z - weight_n).abs() < 0.01 * weight_n,
                "tick {tick}: {force} N"
            );
        }
    }
}

/// The servo is solved implicitly: MuJoCo's velocity actuator, once its force is bounded,
/// swung each finger between ±0.28 m/s from one step to the next.
#[test]
fn the_fingers_close_at_their_commanded_speed() {
    let (mut world, _) = world_with(ObjectKind::ChipsCan);
    let start = world.finger_openings_m();
    for finger in 0..2 {
        world.set_finger_motor(finger, -0.08, 40.0);
    }
    for _ in 0..60 {
        world.step();
    }
    let (openings, speeds) = (world.finger_openings_m(), world.finger_speeds_m_s());
    for (k, ((from, now), speed)) in start.iter().zip(openings).zip(speeds).enumerate() {
        let moved_m = from - now;
        assert!(
            (moved_m - 0.08 * 60.0 * TICK_S).abs() < 1e-3,
            "finger {k} moved {moved_m} m"
        );
        assert!((speed + 0.08).abs() < 1e-3, "finger {k} at {speed} m/s");
    }
}

#[test]
fn the_fingers_close_on_their_servos_and_stop_at_zero() {
    let (mut world, _) = world_with(ObjectKind::ChipsCan);
    for finger in 0..2 {
        world.set_finger_motor(finger, -0.08, 40.0);
    }
    for _ in 0..480 {
        world.step();
    }
    for opening in world.finger_openings_m() {
        assert!(
            opening.abs() < 1e-3,
            "a finger stopped {opening} m off the centre"
        );
    }
}

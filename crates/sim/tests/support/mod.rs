//! Shared set-ups for the workcell tests.
#![allow(dead_code)]

use blindgrasp_hardware::{JointMoveSettings, LinearMoveSettings, Robot, StopWhen};
use blindgrasp_model::gripper::{lateral, tool_down};
use blindgrasp_model::objects::{ObjectKind, ObjectModel};
use blindgrasp_model::scene::{PlacedObject, Scene, SensorSettings};
use blindgrasp_model::ur10e::Ur10e;
use blindgrasp_model::workcell::Workcell;
use blindgrasp_model::world::World;
use blindgrasp_model::{Joints, Pose};
use blindgrasp_sim::{Engine, SimConfig, SimRobot};
use nalgebra::{Point3, Translation3, UnitQuaternion, Vector2};
use std::sync::Arc;

pub const NO_NOISE: SensorSettings = SensorSettings {
    skin_noise: 0.0,
    ft_noise_n: 0.0,
    ..SensorSettings::LAB
};

/// The lab's workcell, as every test builds it.
pub fn lab() -> Arc<Workcell> {
    Arc::new(Workcell::default())
}

pub fn placed(kind: ObjectKind, x_m: f64, y_m: f64, yaw_deg: f64) -> PlacedObject {
    let model = ObjectModel::ycb(kind).expect("a YCB kind");
    PlacedObject::at(model, x_m, y_m, yaw_deg.to_radians())
}

pub fn scene(objects: Vec<PlacedObject>, sensors: SensorSettings, seed: u64) -> Scene {
    Scene {
        seed,
        time_limit_s: 600.0,
        objects,
        sensors,
    }
}

pub fn robot_at(scene: &Scene, start: Joints) -> SimRobot {
    robot_in(scene, &World::physical(), start)
}

/// As [`robot_at`], on `engine`.
pub fn robot_on(scene: &Scene, engine: Engine, start: Joints) -> SimRobot {
    let config = SimConfig {
        engine,
        ..SimConfig::default()
    };
    SimRobot::new(scene, &lab(), &World::physical(), config, start).expect("a valid start")
}

/// The engines this build has: rapier, and MuJoCo with the `mujoco` feature.
pub fn engines() -> Vec<Engine> {
    let mut engines = vec![Engine::Rapier];
    if cfg!(feature = "mujoco") {
        engines.push(Engine::Mujoco);
    }
    engines
}

/// As [`robot_at`], in `world`.
pub fn robot_in(scene: &Scene, world: &World, start: Joints) -> SimRobot {
    SimRobot::new(scene, &lab(), world, SimConfig::default(), start).expect("a valid start")
}

/// The arm stretched forward (see `Ur10e::stretched`).
pub fn stretched(pan_rad: f64, raise_rad: f64) -> Joints {
    Ur10e::stretched(pan_rad, raise_rad)
}

/// Joints that put the tool centre point at `tcp` with `rotation`, nearest to `reference`.
fn tool_at(tcp: Point3<f64>, rotation: UnitQuaternion<f64>, reference: &Joints) -> Joints {
    let tcp_pose = Pose::from_parts(Translation3::from(tcp.coords), rotation);
    let flange = tcp_pose
        * blindgrasp_model::gripper::Rg6::default()
            .flange_from_tcp()
            .inverse();
    Ur10e::default()
        .inverse_nearest(&flange, reference)
        .expect("reachable")
}

/// Moves the robot (not touching anything) to a lateral pose at `tcp`.
pub fn go_lateral(robot: &mut SimRobot, tcp: Point3<f64>, approach: Vector2<f64>) {
    let q = tool_at(tcp, lateral(approach), &robot.joints());
    robot
        .move_joints(q, JointMoveSettings::default(), StopWhen::NEVER)
        .expect("free motion");
}

/// Moves the robot (not touching anything) to a tool-down pose at `tcp`.
pub fn go_tool_down(robot: &mut SimRobot, tcp: Point3<f64>, fingers_along: Vector2<f64>) {
    let q = tool_at(tcp, tool_down(fingers_along), &robot.joints());
    robot
        .move_joints(q, JointMoveSettings::default(), StopWhen::NEVER)
        .expect("free motion");
}

pub fn line(robot: &mut SimRobot, to: Point3<f64>, speed_m_s: f64) {
    robot
        .move_linear(to, LinearMoveSettings::at_speed(speed_m_s), StopWhen::NEVER)
        .expect("free motion");
}

pub fn tcp(robot: &SimRobot) -> Point3<f64> {
    Point3::from(robot.tcp_pose().translation.vector)
}

/// Height of the palm's underside above the tool centre with the tool pointing down, m.
pub fn palm_above_tcp_m() -> f64 {
    let rg6 = lab().gripper;
    rg6.tcp_from_flange_m - (rg6.body_centre_z_m + rg6.body_half_m.z)
}

/// With the wood block standing at (0, 0.6): tool down over it, the palm's underside 5 cm above
/// its top (20 cm), then down 10 cm, not watching anything: the open fingers straddle the
/// block and the palm presses it into the mat.
pub fn press_block_with_palm(robot: &mut SimRobot) -> blindgrasp_hardware::MotionOutcome {
    let above = Point3::new(0.0, 0.6, 0.25 - palm_above_tcp_m());
    go_tool_down(robot, above, Vector2::x());
    robot
        .move_linear(
            above - nalgebra::Vector3::z() * 0.1,
            LinearMoveSettings::at_speed(0.05),
            StopWhen::NEVER,
        )
        .expect("a reachable press")
}

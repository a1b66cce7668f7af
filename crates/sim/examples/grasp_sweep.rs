//! How firmly the simulated RG6 holds each object, for a set of solver settings: the
//! measurement behind the `physical` world's contact stiffness and `SimConfig`'s iterations
//! and friction model.
//!
//! Each object stands at (0.25, 0.75); a lateral grasp (at 0.10 m) approaches along +x, closes,
//! lifts 0.2 m and carries 0.5 m at 0.5 m/s. Slip is the motion of the object's grasp point
//! relative to the gripper body during the carry. Then the arm pans the base joint ten times
//! by 0.15 rad (to 1.5 rad), and turn is the largest rotation of the object relative to the
//! tool over the pans: what a carry's swing to the basket does to a held object.
//!
//! cargo run --release -p blindgrasp-sim --example grasp_sweep -- 60,4,3,40,coulomb 60,12,1,40,coulomb
//!
//! A sixth field names the engine (`rapier`, the default, or `mujoco` with the `mujoco`
//! feature): `60,4,3,40,coulomb,mujoco`; a seventh the grasp's height instead of 0.10 m (the
//! paper's, at the touched pad's lowest point, comes near the objects' tops):
//! `60,4,3,40,coulomb,rapier,0.245`.

use blindgrasp_hardware::{JointMoveSettings, LinearMoveSettings, Robot, StopWhen};
use blindgrasp_model::Pose;
use blindgrasp_model::gripper::lateral;
use blindgrasp_model::objects::{ObjectKind, ObjectModel};
use blindgrasp_model::scene::{PlacedObject, Scene, SensorSettings};
use blindgrasp_model::ur10e::Ur10e;
use blindgrasp_model::world::World;
use blindgrasp_sim::{Engine, SimConfig, SimRobot};
use nalgebra::{Point3, Translation3, Vector2, Vector3};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let settings: Vec<String> = std::env::args().skip(1).collect();
    if settings.is_empty() {
        return Err(
            "give settings as HZ,SUBSTEPS,PASSES,FORCE_N,coulomb|simple[,ENGINE[,HEIGHT_M]]".into(),
        );
    }
    for setting in settings {
        let fields: Vec<&str> = setting.split(',').collect();
        let (engine, height, fields) = match fields[..] {
            [.., engine, height] if fields.len() == 7 => (engine, height, &fields[..5]),
            [.., engine] if fields.len() == 6 => (engine, "0.10", &fields[..5]),
            _ => ("rapier", "0.10", &fields[..]),
        };
        let height_m: f64 = height.parse()?;
        let [hz, substeps, passes, force, friction] = fields[..] else {
            return Err(format!("bad setting `{setting}`").into());
        };
        let engine = Engine::named(engine).ok_or(format!("bad engine `{engine}`"))?;
        let substeps: usize = substeps.parse()?;
        let hz: f64 = hz.parse()?;
        let mut world = World::physical();
        world.config.contact.moving.natural_frequency_hz = hz;
        world.config.contact.fixed.natural_frequency_hz = 2.0 * hz;
        // Clear of the objects, half the substeps, as in `SimConfig::default`.
        let config = SimConfig {
            solver_substeps: substeps,
            solver_substeps_free_gripper: substeps.div_ceil(2),
            solver_pgs_iterations: passes.parse()?,
            coulomb_friction: friction == "coulomb",
            engine,
            ..SimConfig::default()
        };
        let force_n: f64 = force.parse()?;
        let (mut worst_mm, mut worst_deg) = (0.0f64, 0.0f64);
        let mut lost = 0;
        for kind in ObjectKind::YCB {
            let held = carry_and_pan(kind, &world, config, force_n, height_m)?;
            match held {
                Some(Held { slip_mm, turn_deg }) => {
                    worst_mm = worst_mm.max(slip_mm);
                    worst_deg = worst_deg.max(turn_deg);
                }
                None => lost += 1,
            }
            println!(
                "  {:16} {}",
                kind.name(),
                held.map_or("lost".into(), |h| format!(
                    "slip {:.2} mm, turn {:.2}°",
                    h.slip_mm, h.turn_deg
                ))
            );
        }
        println!("{setting}: worst slip {worst_mm:.2} mm, worst turn {worst_deg:.2}°, {lost} lost");
    }
    Ok(())
}

/// How an object stayed in the jaws: its grasp point's slip over the carry, and its largest
/// turn relative to the tool over the pans.
#[derive(Clone, Copy)]
struct Held {
    slip_mm: f64,
    turn_deg: f64,
}

/// `None` when the gripper lost the object on the way.
fn carry_and_pan(
    kind: ObjectKind,
    world: &World,
    config: SimConfig,
    force_n: f64,
    height_m: f64,
) -> Result<Option<Held>, Box<dyn std::error::Error>> {
    let scene = Scene {
        seed: 2,
        time_limit_s: 600.0,
        objects: vec![PlacedObject::at(
            ObjectModel::ycb(kind).ok_or("not a YCB kind")?,
            0.25,
            0.75,
            0.0,
        )],
        sensors: SensorSettings {
            skin_noise: 0.0,
            ft_noise_n: 0.0,
            ..SensorSettings::LAB
        },
    };
    let workcell = std::sync::Arc::new(blindgrasp_model::workcell::Workcell::default());
    let mut robot = SimRobot::new(&scene, &workcell, world, config, Ur10e::HOME)?;
    robot.open_gripper(0.15)?;
    let centre = Point3::new(0.25, 0.75, height_m);
    let approach = Pose::from_parts(
        Translation3::from(centre.coords - Vector3::x() * 0.25),
        lateral(Vector2::x()),
    );
    let q = robot.arm().inverse_nearest(
        &(approach * workcell.gripper.flange_from_tcp().inverse()),
        &robot.joints(),
    )?;
    robot.move_joints(q, JointMoveSettings::default(), StopWhen::NEVER)?;
    let slow = LinearMoveSettings::at_speed(0.1);
    robot.move_linear(centre, slow, StopWhen::NEVER)?;
    robot.close_gripper(force_n)?;
    let lifted = centre + Vector3::z() * 0.2;
    robot.move_linear(lifted, slow, StopWhen::NEVER)?;
    let grasp_point = |robot: &SimRobot| {
        (robot.objects()[0].pose * Point3::new(0.0, 0.0, height_m)).coords
            - robot.palm_origin().coords
    };
    let before = grasp_point(&robot);
    robot.move_linear(
        lifted + Vector3::x() * 0.5,
        LinearMoveSettings::at_speed(0.5),
        StopWhen::NEVER,
    )?;
    let slip_mm = (grasp_point(&robot) - before).norm() * 1e3;
    let in_jaws =
        |robot: &SimRobot| robot.tcp_pose().rotation.inverse() * robot.objects()[0].pose.rotation;
    let (start, carried) = (in_jaws(&robot), robot.joints());
    let mut turn_deg = 0.0f64;
    for pan in 1..=10 {
        let mut q = carried;
        q[0] += 0.15 * pan as f64;
        robot.move_joints(q, JointMoveSettings::default(), StopWhen::NEVER)?;
        turn_deg = turn_deg.max(start.angle_to(&in_jaws(&robot)).to_degrees());
    }
    Ok(robot
        .gripper()
        .grip_detected
        .then_some(Held { slip_mm, turn_deg }))
}

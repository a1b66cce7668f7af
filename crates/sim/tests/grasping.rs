//! The RG6 on the five objects: hold, carry, release into the basket; and failures that are
//! physics, not rules.

mod support;

use blindgrasp_hardware::{JointMoveSettings, Robot, StopWhen};
use blindgrasp_model::objects::ObjectKind;
use blindgrasp_model::ur10e::Ur10e;
use blindgrasp_sim::Engine;
use nalgebra::{Point3, Vector2, Vector3};
use support::*;

/// Squeeze per finger: a third of the RG6's 120 N.
const GRIP_FORCE_N: f64 = 40.0;

/// Grasp height on the objects' bodies.
const GRASP_HEIGHT_M: f64 = 0.10;

/// Lateral grasp at `centre`: tool horizontal, approaching along +x from 0.25 m away, jaws
/// closing along world y.
fn lateral_grasp(
    robot: &mut blindgrasp_sim::SimRobot,
    centre: Point3<f64>,
) -> blindgrasp_hardware::GripperState {
    robot.open_gripper(0.15).unwrap();
    go_lateral(robot, centre - Vector3::x() * 0.25, Vector2::x());
    line(robot, centre, 0.1);
    robot.close_gripper(GRIP_FORCE_N).unwrap()
}

/// A stalled finger presses with the force it was given, in every engine: MuJoCo's servo
/// once pressed a quarter of it (its gain solved for a free finger). Read with the can
/// lifted, so that the mat's friction takes none of the squeeze (rapier's fingers read 37-40 N
/// as the lift shakes them).
#[test]
fn the_fingers_squeeze_what_they_hold_with_the_commanded_force() {
    for engine in engines() {
        let scene = scene(
            vec![placed(ObjectKind::ChipsCan, 0.25, 0.75, 0.0)],
            NO_NOISE,
            2,
        );
        let mut robot = robot_on(&scene, engine, Ur10e::HOME);
        let grip = lateral_grasp(&mut robot, Point3::new(0.25, 0.75, GRASP_HEIGHT_M));
        assert!(grip.grip_detected, "{engine:?}: {grip:?}");
        let lifted = tcp(&robot) + Vector3::z() * 0.1;
        line(&mut robot, lifted, 0.1);
        for squeeze_n in robot.finger_squeeze_n() {
            assert!(
                (squeeze_n - GRIP_FORCE_N).abs() < 0.1 * GRIP_FORCE_N,
                "{engine:?}: a finger presses {squeeze_n:.2} N for {GRIP_FORCE_N} N"
            );
        }
    }
}

#[test]
fn each_object_is_held_carried_and_released_into_the_basket() {
    for (engine, kind) in engines()
        .into_iter()
        .flat_map(|e| ObjectKind::YCB.map(|k| (e, k)))
    {
        let scene = scene(vec![placed(kind, 0.25, 0.75, 0.0)], NO_NOISE, 2);
        let mut robot = robot_on(&scene, engine, Ur10e::HOME);
        let grip = lateral_grasp(&mut robot, Point3::new(0.25, 0.75, GRASP_HEIGHT_M));
        assert!(grip.grip_detected, "{engine:?} {kind:?}: {grip:?}");
        assert!(grip.width_m > 0.05, "{engine:?} {kind:?}: {grip:?}");

        let lifted = tcp(&robot) + Vector3::z() * 0.2;
        line(&mut robot, lifted, 0.1);
        // Slip: how far the grasped point of the object moves relative to the gripper body;
        // swing: how far the object turns in the jaws.
        let grasped_point = |robot: &blindgrasp_sim::SimRobot| {
            let object = &robot.objects()[0];
            (object.pose * Point3::new(0.0, 0.0, GRASP_HEIGHT_M)) - robot.palm_origin()
        };
        let before = (grasped_point(&robot), robot.objects()[0].pose.rotation);
        line(&mut robot, lifted + Vector3::x() * 0.5, 0.5);
        let after = (grasped_point(&robot), robot.objects()[0].pose.rotation);
        let slip = (after.0 - before.0).norm();
        assert!(
            slip < 0.005,
            "{engine:?} {kind:?} slipped {:.1} mm while carried",
            slip * 1e3
        );
        let swing = after.1.angle_to(&before.1).to_degrees();
        assert!(
            swing < 8.0,
            "{engine:?} {kind:?} swung {swing:.1}° in the jaws"
        );
        assert!(
            robot.gripper().grip_detected,
            "{engine:?} {kind:?}: lost while carried"
        );

        robot.open_gripper(0.15).unwrap();
        robot.wait(1.5).unwrap();
        assert!(
            robot.objects()[0].in_basket,
            "{engine:?} {kind:?}: {:?}",
            robot.objects()[0]
        );
    }
}

#[test]
fn closing_on_nothing_reports_no_grip() {
    for engine in engines() {
        let scene = scene(vec![], NO_NOISE, 2);
        let mut robot = robot_on(&scene, engine, Ur10e::HOME);
        let state = robot.close_gripper(GRIP_FORCE_N).unwrap();
        assert!(!state.grip_detected, "{engine:?}: {state:?}");
        assert!(state.width_m < 0.002, "{engine:?}: {state:?}");
        let state = robot.open_gripper(0.10).unwrap();
        assert!(
            (state.width_m - 0.10).abs() < 0.002,
            "{engine:?}: {state:?}"
        );
    }
}

#[test]
fn an_off_centre_grasp_pushes_the_object_before_it_closes() {
    for engine in engines() {
        let scene = scene(
            vec![placed(ObjectKind::ChipsCan, 0.25, 0.75, 0.0)],
            NO_NOISE,
            2,
        );
        let mut robot = robot_on(&scene, engine, Ur10e::HOME);
        // Jaws centred 2.5 cm beside the can along their closing axis: the open fingers clear
        // it by 12 mm on the way in, then one meets it first and pushes the held part towards
        // the jaws' centre (pushed at 10 cm, above r/μ = 3.75 cm, the can tips rather than
        // slides).
        lateral_grasp(&mut robot, Point3::new(0.25, 0.775, GRASP_HEIGHT_M));
        let held = robot.objects()[0].pose * Point3::new(0.0, 0.0, GRASP_HEIGHT_M);
        let moved = held - Point3::new(0.25, 0.75, GRASP_HEIGHT_M);
        assert!(
            moved.y > 0.01,
            "{engine:?}: the finger did not push the can: its grasped part moved {moved:?}"
        );
    }
}

/// Squeezed across its diagonal at 40°, the block's corner contacts form a couple that only
/// friction resists (tangential/normal force ≈ 0.09 at 40°).
#[test]
fn friction_decides_whether_a_diagonal_grasp_on_the_block_holds() {
    for engine in engines() {
        let yaw_after_grasp = |friction: f64| {
            let mut block = placed(ObjectKind::WoodBlock, 0.25, 0.75, 40.0);
            block.friction = Some(friction);
            let scene = scene(vec![block], NO_NOISE, 2);
            let mut robot = robot_on(&scene, engine, Ur10e::HOME);
            let grip = lateral_grasp(&mut robot, Point3::new(0.25, 0.75, GRASP_HEIGHT_M));
            let yaw = robot.objects()[0].pose.rotation.euler_angles().2;
            (yaw.to_degrees(), grip)
        };
        // Rubber on wood: the first finger turns it a little, then it is held by its edges,
        // the jaws wider than any face.
        let (yaw, grip) = yaw_after_grasp(0.8);
        assert!(
            grip.grip_detected && grip.width_m > 0.10,
            "{engine:?}: {grip:?} at yaw {yaw:.1}°"
        );
        // Slippery: the couple wins and the block turns square in the jaws, a face grasp.
        let (yaw, grip) = yaw_after_grasp(0.05);
        let off_square = (yaw.rem_euclid(90.0) + 45.0).rem_euclid(90.0) - 45.0;
        assert!(off_square.abs() < 5.0, "{engine:?}: yaw {yaw:.1}°");
        assert!(
            grip.grip_detected && grip.width_m < 0.09,
            "{engine:?}: {grip:?}"
        );
    }
}

/// `kind` grasped square at `height_m` and lifted, then the arm panned 0.15 rad at a time,
/// ten times: the largest rotation of the object relative to the tool (turned or tilted), in
/// degrees, whether it is held, and the fingers' squeeze at the end.
fn turn_in_the_jaws_deg(engine: Engine, kind: ObjectKind, height_m: f64) -> (f64, bool, [f64; 2]) {
    let scene = scene(vec![placed(kind, 0.25, 0.75, 0.0)], NO_NOISE, 2);
    let mut robot = robot_on(&scene, engine, Ur10e::HOME);
    lateral_grasp(&mut robot, Point3::new(0.25, 0.75, height_m));
    let lifted = tcp(&robot) + Vector3::z() * 0.2;
    line(&mut robot, lifted, 0.1);
    let in_jaws = |robot: &blindgrasp_sim::SimRobot| {
        robot.tcp_pose().rotation.inverse() * robot.objects()[0].pose.rotation
    };
    let (start, start_q) = (in_jaws(&robot), robot.joints());
    let mut worst_deg: f64 = 0.0;
    for step in 1..=10 {
        let mut q = start_q;
        q[0] += 0.15 * step as f64;
        robot
            .move_joints(q, JointMoveSettings::default(), StopWhen::NEVER)
            .expect("free motion");
        worst_deg = worst_deg.max(start.angle_to(&in_jaws(&robot)).to_degrees());
    }
    (
        worst_deg,
        robot.gripper().grip_detected,
        robot.finger_squeeze_n(),
    )
}

/// Held at 40 N with friction 0.8, the block turns with the jaws in every engine: what would
/// turn it in them (its inertia under the pan's acceleration, a few mN·m) is far below what the
/// pads' friction holds (about 1 N·m). rapier's contact recycling once froze the pads' normals
/// in world space while the jaws turned up to 11.5°, and the block turned 37° in them.
#[test]
fn a_held_object_turns_with_the_gripper() {
    for engine in engines() {
        let (turned_deg, held, _) =
            turn_in_the_jaws_deg(engine, ObjectKind::WoodBlock, GRASP_HEIGHT_M);
        assert!(
            held && turned_deg < 2.0,
            "{engine:?}: turned {turned_deg:.1}° in the jaws, held {held}"
        );
    }
}

/// The paper grasps at the touched pad's lowest point, and on a bottle that can be its neck:
/// the bleach bottle pinched 5 mm below its top, over 1.8 cm of the pads. It swings in the
/// jaws as the arm pans, and the fingers keep squeezing with their force in every engine:
/// MuJoCo's finger servo once dropped what it had taken up whenever the swing ran a finger
/// past its target speed, the squeeze fell to 9 N, and the bottle fell out.
#[test]
fn a_bottle_pinched_by_its_neck_stays_squeezed_through_the_pans() {
    for engine in engines() {
        let (turned_deg, held, squeeze_n) =
            turn_in_the_jaws_deg(engine, ObjectKind::BleachCleanser, 0.245);
        assert!(
            held && squeeze_n
                .iter()
                .all(|f| (f - GRIP_FORCE_N).abs() < 0.1 * GRIP_FORCE_N),
            "{engine:?}: held {held}, squeeze {squeeze_n:?} N, turned {turned_deg:.1}°"
        );
    }
}

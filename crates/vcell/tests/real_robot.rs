//! The method's `Robot`, `RealRobot`, driving the virtual cell over RTDE and the program's
//! registers and its RG6 over Modbus: what the method would do on a real cell, against the
//! simulator.

mod support;

use std::sync::Arc;
use std::time::Duration;

use blindgrasp_hardware::{JointMoveSettings, LinearMoveSettings, Robot, StopCause, StopWhen};
use blindgrasp_model::objects::Footprint;
use blindgrasp_model::workcell::Workcell;
use blindgrasp_real::rg6_link::Rg6Link;
use blindgrasp_real::robot::RealRobot;
use blindgrasp_real::rtde_server::START_TIME_S;
use blindgrasp_real::skin::TcprosSkin;
use blindgrasp_real::tcpros::SKIN_TOPIC;
use nalgebra::Point3;
use support::{can, serve_whole, tool_down_at};

#[test]
fn the_robot_trait_drives_the_virtual_cell_over_the_real_protocols() {
    let workcell = Arc::new(Workcell::default());
    let start = tool_down_at(0.0, 0.6, 0.44);
    let (served, cell) = serve_whole(start, vec![can()], 1.0);
    // A squeeze runs the simulator at a quarter of the wall's pace: the virtual RG6 is slow.
    let rg6 = Rg6Link::connect(served.rg6, Duration::from_secs(30)).unwrap();
    let mut robot = RealRobot::connect(Arc::clone(&workcell), served.rtde, Duration::from_secs(5))
        .unwrap()
        .with_gripper(rg6)
        .unwrap();
    robot.start_program(served.script).unwrap();
    assert!((robot.gripper().width_m - workcell.gripper.max_opening_m).abs() < 1e-3);
    robot.wait(0.05).unwrap();
    assert!(robot.time_s() > START_TIME_S);
    assert!(robot.joints().distance(&start) < 1e-9);

    let up = tool_down_at(0.0, 0.6, 0.46);
    let moved = robot
        .move_joints(up, JointMoveSettings::default(), StopWhen::NEVER)
        .unwrap();
    assert_eq!(moved.detection, None);
    assert!(moved.end_joints.distance(&up) < 1e-9);
    assert!(robot.joints().distance(&up) < 1e-9);

    // Straight down onto the can: the open fingers straddle it and the palm lands on its top.
    let landed = robot
        .move_linear(
            Point3::new(0.0, 0.6, 0.15),
            LinearMoveSettings::at_speed(0.1),
            StopWhen::force_above(10.0),
        )
        .unwrap();
    let detection = landed.detection.expect("the palm lands on the can");
    let StopCause::Force { force_n: [x, y, z] } = detection.cause else {
        panic!("{:?}", detection.cause);
    };
    let force_n = (x * x + y * y + z * z).sqrt();
    assert!((10.0..150.0).contains(&force_n), "{force_n} N");
    // Stopped on the can's top (25 cm), well above the ordered 15 cm.
    assert!(detection.tcp.z > 0.18, "{:?}", detection.tcp);
    assert!(detection.time_s > START_TIME_S && detection.time_s <= landed.end_time_s);

    let before = robot.time_s();
    robot.wait(0.2).unwrap();
    assert!(robot.time_s() >= before + 0.2);
    assert!(robot.wrench().force_n.iter().all(|f| f.is_finite()));

    // The fingers close on the can through the Compute Box's registers, and it rises with them.
    let held = robot.close_gripper(40.0).unwrap();
    assert!(held.grip_detected, "{held:?}");
    let Footprint::Circle { radius_m } = can().model.footprint else {
        panic!("a can is round");
    };
    let diameter_m = 2.0 * radius_m;
    assert!((held.width_m - diameter_m).abs() < 0.01, "{held:?}");
    let lifted = robot
        .move_linear(
            Point3::new(detection.tcp.x, detection.tcp.y, detection.tcp.z + 0.1),
            LinearMoveSettings::at_speed(0.1),
            StopWhen::NEVER,
        )
        .unwrap();
    assert_eq!(lifted.detection, None);
    let can_z = cell.lock().unwrap().robot().objects()[0].pose.translation.z;
    assert!(
        can_z > 0.08,
        "the can stayed on the table: centre at {can_z} m"
    );
    let opened = robot.open_gripper(0.1).unwrap();
    assert!(
        !opened.grip_detected && (opened.width_m - 0.1).abs() < 0.002,
        "{opened:?}"
    );
}

#[test]
fn a_touch_on_the_skin_stops_the_arm_through_the_network_where_it_stops_in_process() {
    let workcell = Arc::new(Workcell::default());
    let start = tool_down_at(0.0, 0.6, 0.26);
    let descent = |robot: &mut dyn Robot| {
        robot
            .move_linear(
                Point3::new(0.0, 0.6, 0.15),
                // Slow: at 0.1 m/s the palm meets the can's top harder than the arm's safety
                // allows before the gripper's pad fires.
                LinearMoveSettings::at_speed(0.02),
                StopWhen {
                    include_gripper_pad: true,
                    ..StopWhen::skin()
                },
            )
            .unwrap()
            .detection
            .expect("the gripper's pad meets the can")
    };
    let in_process = descent(&mut support::simulator(start, vec![can()]));

    let (served, _cell) = serve_whole(start, vec![can()], 1.0);
    let silence = Duration::from_secs(5);
    let skin = TcprosSkin::connect(served.skin, SKIN_TOPIC, silence).unwrap();
    let mut robot = RealRobot::connect(Arc::clone(&workcell), served.rtde, silence)
        .unwrap()
        .with_skin(Box::new(skin), silence)
        .unwrap();
    robot.start_program(served.script).unwrap();
    let networked = descent(&mut robot);
    assert_eq!(networked.cause, in_process.cause);
    // The host sees the sample a few controller cycles late and orders the stop itself.
    let late_m = (networked.tcp - in_process.tcp).norm();
    assert!(
        late_m < 0.005,
        "{:?} against {:?}",
        networked.tcp,
        in_process.tcp
    );
}

#[test]
fn on_a_table_below_the_base_the_host_plans_in_the_table_s_frame_and_the_arm_goes_there() {
    let defaults = Workcell::default();
    // The real cell's table top 10 cm below the arm's base; the virtual one's arm stands on its
    // own base plane, so where its tool ends is where the host's frames sent it.
    let text = "[geometry]\ntable_top_z_m = -0.1\n";
    let cell = blindgrasp_real::cell::CellFile::from_toml(text, &defaults).unwrap();
    let calibrated = Arc::new(cell.workcell(&defaults));
    let start = tool_down_at(0.0, 0.6, 0.44);
    let (served, virtual_cell) = serve_whole(start, Vec::new(), 1.0);
    let mut robot =
        RealRobot::connect(Arc::clone(&calibrated), served.rtde, Duration::from_secs(5)).unwrap();
    robot.start_program(served.script).unwrap();
    // The host reads the arm in the table's frame: 10 cm higher than over the base.
    let tool_z = robot.tcp_pose().translation.z;
    assert!((tool_z - 0.54).abs() < 1e-6, "{tool_z}");
    let target = Point3::new(0.05, 0.65, 0.50);
    let moved = robot
        .move_linear(target, LinearMoveSettings::at_speed(0.1), StopWhen::NEVER)
        .unwrap();
    assert_eq!(moved.detection, None);
    let there = virtual_cell
        .lock()
        .unwrap()
        .robot()
        .tcp_pose()
        .translation
        .vector;
    assert!(
        (there - nalgebra::Vector3::new(0.05, 0.65, 0.40)).norm() < 1e-4,
        "the tool at {there:?} in base_link"
    );
    assert!((robot.tcp_pose().translation.vector - target.coords).norm() < 1e-4);
}

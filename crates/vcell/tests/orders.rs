//! The host's RTDE session orders the virtual cell over TCP, in the program's registers:
//! the simulated arm moves, stops on a force, stops when told, and reports each in turn.

mod support;

use std::time::Duration;

use blindgrasp_model::Joints;
use blindgrasp_model::ur10e::Ur10e;
use blindgrasp_model::workcell::Workcell;
use blindgrasp_real::frames::to_controller;
use blindgrasp_real::program::{
    ForceWatch, Motion, ORDER_FIELDS, Order, OrderState, REPORT_FIELDS, Report,
};
use blindgrasp_real::rtde::Value;
use blindgrasp_real::rtde_client::RtdeClient;
use support::{can, serve_one, tool_down_at};

fn connect(address: std::net::SocketAddr) -> RtdeClient {
    let mut outputs = vec!["timestamp", "actual_q"];
    outputs.extend(REPORT_FIELDS);
    RtdeClient::connect(
        address,
        500.0,
        &outputs,
        &[&ORDER_FIELDS],
        Duration::from_secs(5),
    )
    .unwrap()
}

/// The report of the order numbered `sequence`, once it is no longer moving.
fn settled(client: &RtdeClient, sequence: i32) -> (Report, [f64; 6]) {
    let mut after = 0.0;
    loop {
        let sample = client.sample_after(after, Duration::from_secs(5)).unwrap();
        after = sample.time_s;
        let report = Report::from_registers(&sample.values[2..]).unwrap();
        if report.sequence == sequence
            && !matches!(report.state, OrderState::Moving | OrderState::Idle)
        {
            let Some(Value::Vector6d(q)) = client.field(&sample, "actual_q") else {
                panic!("no joints");
            };
            return (report, q);
        }
    }
}

#[test]
fn a_joint_move_ordered_over_rtde_ends_at_its_target_and_a_stop_ends_one_short() {
    let start = Ur10e::HOME;
    let mut client = connect(serve_one(start, Vec::new()));
    let mut target = start.0;
    target[0] += 0.3;
    let order = |target: [f64; 6]| Order::Move {
        motion: Motion::Joints { target },
        speed: 1.0,
        accel: 2.0,
        watch: None,
    };
    client.send(0, &order(target).registers(1)).unwrap();
    let (report, q) = settled(&client, 1);
    assert_eq!(report.state, OrderState::Done);
    assert!(
        q.iter().zip(target).all(|(a, b)| (a - b).abs() < 1e-9),
        "{q:?}"
    );
    // A long move, stopped on the way: it decelerates and ends short of its target.
    let far = start.0;
    client.send(0, &order(far).registers(2)).unwrap();
    std::thread::sleep(Duration::from_millis(150));
    client.send(0, &Order::Stop.registers(3)).unwrap();
    let (report, q) = settled(&client, 3);
    assert_eq!(report.state, OrderState::Stopped);
    assert!(
        (q[0] - far[0]).abs() > 0.05,
        "it went on to its target: {q:?}"
    );
}

#[test]
fn a_straight_move_in_the_controllers_frame_ends_at_its_target_and_a_turning_one_is_refused() {
    let start = tool_down_at(0.1, 0.6, 0.40);
    let mut client = connect(serve_one(start, Vec::new()));
    // 10 cm towards the base, in our frame; the controller's base is turned half round.
    let goal = blindgrasp_model::Pose::from_parts(
        nalgebra::Translation3::new(0.1, 0.5, 0.40),
        blindgrasp_model::gripper::tool_down(nalgebra::Vector2::x()),
    );
    let straight = |target| Order::Move {
        motion: Motion::Linear { target },
        speed: 0.1,
        accel: 1.2,
        watch: None,
    };
    client
        .send(0, &straight(to_controller(&goal)).registers(1))
        .unwrap();
    let (report, q) = settled(&client, 1);
    assert_eq!(report.state, OrderState::Done);
    let workcell = Workcell::default();
    let tcp = workcell.arm.flange_pose(&Joints(q)) * workcell.gripper.flange_from_tcp();
    assert!(
        (tcp.translation.vector - goal.translation.vector).norm() < 1e-6,
        "{tcp:?}"
    );
    let mut turned = to_controller(&goal);
    turned[5] += 0.3;
    client.send(0, &straight(turned).registers(2)).unwrap();
    assert_eq!(settled(&client, 2).0.state, OrderState::Refused);
}

#[test]
fn a_move_ordered_down_onto_a_can_stops_on_the_force_watch_and_says_with_what_force() {
    // The open fingers straddle the can; ordered down, the palm comes onto its top.
    let start = tool_down_at(0.0, 0.6, 0.44);
    let mut client = connect(serve_one(start, vec![can()]));
    let down = Order::Move {
        motion: Motion::Joints {
            target: tool_down_at(0.0, 0.6, 0.15).0,
        },
        speed: 0.2,
        accel: 1.4,
        watch: Some(ForceWatch {
            threshold_n: 10.0,
            window_samples: 25,
            motion_direction: None,
        }),
    };
    client.send(0, &down.registers(1)).unwrap();
    let (report, _) = settled(&client, 1);
    assert_eq!(report.state, OrderState::StoppedByForce);
    // Over the threshold, and well under the protective stop the controller would make.
    let [x, y, z] = report.latched_force_n;
    let force_n = (x * x + y * y + z * z).sqrt();
    assert!((10.0..150.0).contains(&force_n), "{report:?}");
    assert!(report.latched_after_s > 0.0);
}

//! What a real cell's run records and replays: the tap on `RealRobot` hears every controller
//! sample and every skin sample, and a recorded skin played again stops the arm as the live
//! one does.

mod support;

use std::sync::{Arc, Mutex};
use std::time::Duration;

use blindgrasp_hardware::tap::{CellState, Tap};
use blindgrasp_hardware::{
    LinearMoveSettings, PAD_COUNT, Robot, SkinReading, StopCause, StopWhen, Wrench,
};
use blindgrasp_model::workcell::Workcell;
use blindgrasp_real::rg6_link::Rg6Link;
use blindgrasp_real::robot::RealRobot;
use blindgrasp_real::skin::{RecordedSkin, ReplaySkin, TcprosSkin};
use blindgrasp_real::tcpros::SKIN_TOPIC;
use nalgebra::Point3;
use support::{serve_whole, tool_down_at};

#[derive(Default)]
struct Heard {
    wrench_times_s: Vec<f64>,
    skin: Vec<(SkinReading, f64)>,
}

impl Tap for Heard {
    fn skin_sample(&mut self, reading: &SkinReading, state: &CellState) {
        let fingers_m = state.finger_openings_m[0] + state.finger_openings_m[1];
        self.skin.push((*reading, fingers_m));
    }
    fn wrench_sample(&mut self, reading: &Wrench) {
        self.wrench_times_s.push(reading.time_s);
    }
}

#[test]
fn the_tap_hears_every_controller_sample_and_every_skin_sample() {
    let workcell = Arc::new(Workcell::default());
    let start = tool_down_at(0.0, 0.6, 0.44);
    let (served, _cell) = serve_whole(start, Vec::new(), 1.0);
    let silence = Duration::from_secs(5);
    let skin = TcprosSkin::connect(served.skin, SKIN_TOPIC, silence).unwrap();
    let rg6 = Rg6Link::connect(served.rg6, Duration::from_secs(30)).unwrap();
    let mut robot = RealRobot::connect(Arc::clone(&workcell), served.rtde, silence)
        .unwrap()
        .with_gripper(rg6)
        .unwrap()
        .with_skin(Box::new(skin), silence)
        .unwrap();
    let heard = Arc::new(Mutex::new(Heard::default()));
    robot.tap_into(Box::new(Arc::clone(&heard)));
    let from_s = robot.time_s();
    robot.wait(1.0).unwrap();
    let to_s = robot.time_s();
    let heard = heard.lock().unwrap();
    let times = &heard.wrench_times_s;
    // Every 2 ms cycle once, in order, none missed.
    assert!(times.windows(2).all(|w| (w[1] - w[0] - 0.002).abs() < 1e-9));
    let covered_s = times.last().unwrap() - times.first().unwrap();
    assert!(covered_s >= to_s - from_s - 0.004, "{covered_s} s");
    // The skin at its 30 Hz, stamped with the controller's time, every pad read.
    let skin_hz = heard.skin.len() as f64 / covered_s;
    assert!((25.0..35.0).contains(&skin_hz), "{skin_hz} Hz");
    let (first, fingers_m) = &heard.skin[0];
    assert!(first.time_s >= from_s - 0.1 && first.time_s <= to_s);
    assert!(first.pads.iter().all(|p| p.value.is_some()));
    assert!(
        (fingers_m - workcell.gripper.max_opening_m).abs() < 1e-3,
        "{fingers_m} m"
    );
}

#[test]
fn a_replayed_touch_stops_the_arm_over_an_empty_table() {
    let workcell = Arc::new(Workcell::default());
    let threshold = workcell.skin.touch_threshold as f32;
    let start = tool_down_at(0.0, 0.6, 0.44);
    let (served, _cell) = serve_whole(start, Vec::new(), 1.0);
    // Quiet pads, then pad 2 pressed from 0.6 s on, as a recording of a touch says.
    let samples = (0..60)
        .map(|i| {
            let after_s = f64::from(i) / 30.0;
            let mut pressures = vec![0.0; PAD_COUNT];
            if after_s >= 0.6 {
                pressures[2] = 2.0 * threshold;
            }
            RecordedSkin { after_s, pressures }
        })
        .collect();
    let silence = Duration::from_secs(5);
    let mut robot = RealRobot::connect(Arc::clone(&workcell), served.rtde, silence)
        .unwrap()
        .with_skin(Box::new(ReplaySkin::start(samples)), silence)
        .unwrap();
    robot.start_program(served.script).unwrap();
    let target = Point3::new(0.0, 0.6, 0.20);
    let moved = robot
        .move_linear(target, LinearMoveSettings::at_speed(0.05), StopWhen::skin())
        .unwrap();
    let detection = moved
        .detection
        .expect("the replayed touch stops the descent");
    assert_eq!(detection.cause, StopCause::Skin { pads: vec![2] });
    assert!(detection.tcp.z > target.z + 0.1, "{:?}", detection.tcp);
    // Once the recording ends the skin is gone: a watching motion is refused, not blind.
    std::thread::sleep(Duration::from_millis(1500));
    let after_end = robot.move_linear(target, LinearMoveSettings::at_speed(0.05), StopWhen::skin());
    assert!(after_end.is_err(), "{after_end:?}");
}

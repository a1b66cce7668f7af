//! Faults between the host and the cell: each is a clear error (or, for a reading the skin
//! lost, a reading marked lost), never a hang, and the arm is stopped.

mod support;

use std::io::{Read, Write};
use std::net::{Shutdown, SocketAddr, TcpListener, TcpStream};
use std::sync::{Arc, Mutex};
use std::time::Duration;

use blindgrasp_hardware::{HardwareError, JointMoveSettings, Robot, StopWhen};
use blindgrasp_model::Joints;
use blindgrasp_model::workcell::Workcell;
use blindgrasp_real::modbus_server::{self, Refused, Registers};
use blindgrasp_real::rg6::UNIT_ID;
use blindgrasp_real::rg6_link::Rg6Link;
use blindgrasp_real::robot::RealRobot;
use blindgrasp_real::skin::{TcprosSkin, read_frame};
use blindgrasp_real::tcpros::{SKIN_MD5, SKIN_TOPIC, encode_header, encode_pressures, frame};
use blindgrasp_vcell::SharedCell;
use support::{serve_whole, tool_down_at};

const SILENCE: Duration = Duration::from_millis(500);

/// A slow joint move across the table: seconds long, far from where it starts.
fn far() -> Joints {
    tool_down_at(0.3, 0.9, 0.5)
}

fn slowly() -> JointMoveSettings {
    JointMoveSettings {
        speed_rad_s: 0.1,
        accel_rad_s2: 0.5,
    }
}

/// What happens between a client and a server.
#[derive(Clone, Copy, PartialEq)]
enum Link {
    Open,
    /// Nothing passes either way.
    Paused,
    /// Both connections closed.
    Cut,
}

/// A TCP link to `server` whose state a test sets.
fn proxy(server: SocketAddr) -> (SocketAddr, Arc<Mutex<Link>>) {
    let listener = TcpListener::bind("127.0.0.1:0").unwrap();
    let address = listener.local_addr().unwrap();
    let link = Arc::new(Mutex::new(Link::Open));
    let state = Arc::clone(&link);
    std::thread::spawn(move || {
        let (client, _) = listener.accept().unwrap();
        let upstream = TcpStream::connect(server).unwrap();
        for (from, to) in [
            (client.try_clone().unwrap(), upstream.try_clone().unwrap()),
            (upstream, client),
        ] {
            let state = Arc::clone(&state);
            std::thread::spawn(move || forward(from, to, &state));
        }
    });
    (address, link)
}

fn forward(mut from: TcpStream, mut to: TcpStream, link: &Mutex<Link>) {
    let mut buffer = [0u8; 4096];
    loop {
        let state = *link.lock().unwrap();
        match state {
            Link::Cut => break,
            Link::Paused => {
                std::thread::sleep(Duration::from_millis(5));
                continue;
            }
            Link::Open => {}
        }
        from.set_read_timeout(Some(Duration::from_millis(5)))
            .unwrap();
        match from.read(&mut buffer) {
            Ok(0) => break,
            Ok(n) if *link.lock().unwrap() == Link::Open => {
                if to.write_all(&buffer[..n]).is_err() {
                    break;
                }
            }
            Ok(_) => {}
            Err(e) if e.kind() == std::io::ErrorKind::WouldBlock => {}
            Err(e) if e.kind() == std::io::ErrorKind::TimedOut => {}
            Err(_) => break,
        }
    }
    let _ = from.shutdown(Shutdown::Both);
    let _ = to.shutdown(Shutdown::Both);
}

/// The simulated arm, after the host is gone: it stands still, short of `target`.
fn assert_stopped_short_of(cell: &SharedCell, target: Joints) {
    // The cell's own clock takes over a second after its session's last package.
    std::thread::sleep(Duration::from_millis(1500));
    let joints = || cell.lock().unwrap().robot().joints();
    let (first, time) = (joints(), cell.lock().unwrap().robot().time_s());
    std::thread::sleep(Duration::from_millis(300));
    assert!(
        cell.lock().unwrap().robot().time_s() > time,
        "the clock goes on"
    );
    assert!(joints().distance(&first) < 1e-9, "the arm still moves");
    assert!(first.distance(&target) > 0.1, "the arm reached the target");
}

fn lost_link_stops_the_arm(fault: Link) {
    let workcell = Arc::new(Workcell::default());
    let (served, cell) = serve_whole(tool_down_at(0.0, 0.6, 0.44), vec![], 1.0);
    let (address, link) = proxy(served.rtde);
    let mut robot = RealRobot::connect(workcell, address, SILENCE).unwrap();
    robot.start_program(served.script).unwrap();
    let faulty = Arc::clone(&link);
    std::thread::spawn(move || {
        std::thread::sleep(Duration::from_millis(300));
        *faulty.lock().unwrap() = fault;
    });
    let moved = robot.move_joints(far(), slowly(), StopWhen::NEVER);
    assert!(
        matches!(moved, Err(HardwareError::LinkLost(_))),
        "{moved:?}"
    );
    assert_stopped_short_of(&cell, far());
    *link.lock().unwrap() = Link::Cut;
}

#[test]
fn a_link_cut_mid_move_is_a_lost_link_and_the_watchdog_stops_the_arm() {
    lost_link_stops_the_arm(Link::Cut);
}

#[test]
fn a_stream_silent_for_seconds_is_a_lost_link_and_the_watchdog_stops_the_arm() {
    lost_link_stops_the_arm(Link::Paused);
}

/// A gripper that never stops being busy.
struct Stuck;

impl Registers for Stuck {
    fn read(&mut self, _: u16, count: u16) -> Option<Vec<u16>> {
        let mut block = vec![0; usize::from(count)];
        // The status register (268) of the state block read from 258: busy.
        block[10] = 1;
        Some(block)
    }
    fn write(&mut self, _: u16, _: &[u16]) -> Result<(), Refused> {
        Ok(())
    }
}

#[test]
fn a_gripper_stuck_busy_is_refused_after_its_timeout() {
    let listener = TcpListener::bind("127.0.0.1:0").unwrap();
    let address = listener.local_addr().unwrap();
    std::thread::spawn(move || {
        let (stream, _) = listener.accept().unwrap();
        let _ = modbus_server::serve(stream, UNIT_ID, &mut Stuck);
    });
    let mut rg6 = Rg6Link::connect(address, Duration::from_millis(300)).unwrap();
    let grip = rg6.grip(0.0, 40.0);
    let Err(HardwareError::Refused(why)) = grip else {
        panic!("{grip:?}");
    };
    assert!(why.contains("not free"), "{why}");
}

/// A skin publisher that sends `pressures` `count` times at 30 Hz, then stays connected and
/// silent.
fn publisher(pressures: Vec<f32>, count: usize) -> SocketAddr {
    let listener = TcpListener::bind("127.0.0.1:0").unwrap();
    let address = listener.local_addr().unwrap();
    std::thread::spawn(move || {
        let (mut stream, _) = listener.accept().unwrap();
        read_frame(&mut stream).unwrap();
        let header = encode_header(&[("md5sum", SKIN_MD5), ("type", "airskin/AirskinStatus")]);
        stream.write_all(&header).unwrap();
        let message = frame(&encode_pressures(&pressures));
        for _ in 0..count {
            if stream.write_all(&message).is_err() {
                return;
            }
            std::thread::sleep(Duration::from_millis(33));
        }
        std::thread::sleep(Duration::from_secs(30));
    });
    address
}

#[test]
fn a_skin_gone_silent_mid_move_is_a_lost_link_and_the_arm_is_stopped() {
    let workcell = Arc::new(Workcell::default());
    let (served, cell) = serve_whole(tool_down_at(0.0, 0.6, 0.44), vec![], 1.0);
    let skin = TcprosSkin::connect(publisher(vec![0.0; 11], 10), SKIN_TOPIC, SILENCE).unwrap();
    let mut robot = RealRobot::connect(workcell, served.rtde, SILENCE)
        .unwrap()
        .with_skin(Box::new(skin), SILENCE)
        .unwrap();
    robot.start_program(served.script).unwrap();
    let moved = robot.move_joints(far(), slowly(), StopWhen::skin());
    let Err(HardwareError::LinkLost(why)) = moved else {
        panic!("{moved:?}");
    };
    assert!(why.contains("skin"), "{why}");
    drop(robot);
    assert_stopped_short_of(&cell, far());
}

#[test]
fn a_skin_of_nan_reads_as_lost_pads_and_stops_nothing() {
    let workcell = Arc::new(Workcell::default());
    let start = tool_down_at(0.0, 0.6, 0.44);
    let (served, _cell) = serve_whole(start, vec![], 1.0);
    let skin =
        TcprosSkin::connect(publisher(vec![f32::NAN; 11], 1000), SKIN_TOPIC, SILENCE).unwrap();
    let mut robot = RealRobot::connect(workcell, served.rtde, SILENCE)
        .unwrap()
        .with_skin(Box::new(skin), SILENCE)
        .unwrap();
    robot.start_program(served.script).unwrap();
    assert!(
        robot
            .skin()
            .pads
            .iter()
            .all(|p| p.value.is_none() && !p.touched)
    );
    let up = tool_down_at(0.0, 0.6, 0.47);
    let moved = robot
        .move_joints(up, JointMoveSettings::default(), StopWhen::skin())
        .unwrap();
    assert_eq!(moved.detection, None);
    assert!(moved.end_joints.distance(&up) < 1e-6);
}

#[test]
fn an_order_to_a_controller_without_our_program_is_refused_not_waited_for() {
    let workcell = Arc::new(Workcell::default());
    let (served, cell) = serve_whole(tool_down_at(0.0, 0.6, 0.44), vec![], 1.0);
    // Connected, but the program never uploaded: nobody takes the order.
    let mut robot = RealRobot::connect(workcell, served.rtde, SILENCE).unwrap();
    let moved = robot.move_joints(far(), slowly(), StopWhen::NEVER);
    let Err(HardwareError::Refused(why)) = moved else {
        panic!("{moved:?}");
    };
    assert!(why.contains("program"), "{why}");
    assert!(cell.lock().unwrap().robot().joints().distance(&far()) > 0.1);
}

/// A straight move into the table from above the can's spot: the simulator's clearance watch
/// protective-stops it.
fn into_the_table(
    robot: &mut dyn Robot,
) -> Result<blindgrasp_hardware::MotionOutcome, HardwareError> {
    robot.move_linear(
        nalgebra::Point3::new(0.0, 0.6, -0.05),
        blindgrasp_hardware::LinearMoveSettings::at_speed(0.1),
        StopWhen::NEVER,
    )
}

#[test]
fn a_protective_stop_is_an_error_for_a_person_to_clear_unless_the_cell_allows_recovery() {
    let workcell = Arc::new(Workcell::default());
    let start = tool_down_at(0.0, 0.6, 0.10);
    let (served, cell) = serve_whole(start, vec![], 1.0);
    let mut robot = RealRobot::connect(Arc::clone(&workcell), served.rtde, SILENCE).unwrap();
    robot.start_program(served.script).unwrap();
    let refused = into_the_table(&mut robot);
    let Err(HardwareError::Refused(why)) = refused else {
        panic!("{refused:?}");
    };
    assert!(why.contains("pendant"), "{why}");
    assert!(cell.lock().unwrap().protective_stopped());
    assert!(!cell.lock().unwrap().program_running());
    drop(robot);

    // The virtual cell's file allows recovery: the stop is the motion's end, and the next
    // motion runs.
    let cell_file = served.cell_file(&workcell);
    let mut robot = cell_file.connect(Arc::clone(&workcell)).unwrap();
    cell.lock().unwrap().unlock_protective_stop();
    robot.start_program(served.script).unwrap();
    let stopped = into_the_table(&mut robot).unwrap();
    assert!(
        matches!(
            stopped.detection.map(|d| d.cause),
            Some(blindgrasp_hardware::StopCause::Protective { .. })
        ),
        "the protective stop ends the motion"
    );
    assert!(!cell.lock().unwrap().protective_stopped(), "unlocked");
    let up = tool_down_at(0.0, 0.6, 0.2);
    let moved = robot
        .move_joints(up, JointMoveSettings::default(), StopWhen::NEVER)
        .unwrap();
    assert!(moved.end_joints.distance(&up) < 1e-6);
}

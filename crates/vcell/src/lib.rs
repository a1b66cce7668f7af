//! A virtual cell: the simulated workcell behind the real cell's protocols. Its RTDE port
//! reports the simulated arm on the controller's clock and takes the host's orders in the
//! registers of `blindgrasp_real::program`, doing what our program on a real controller does
//! with them: joint moves and straight tool moves (with the force watch) and stops, carried on
//! in the simulator one data package's period at a time (`SimRobot::advance`). Poses are the
//! controller's (`blindgrasp_real::frames`). A straight move that would turn the tool is
//! refused: the method's keep their orientation. The RG6 is the simulated gripper behind the
//! Compute Box's Modbus registers (`rg6`); the skin's readings are published on its topic over
//! TCPROS (`skin`).

use blindgrasp_hardware::{
    Detection, HardwareError, JointMoveSettings, LinearMoveSettings, MotionOutcome, Robot,
    StopCause, StopWhen,
};
use blindgrasp_model::Joints;
use blindgrasp_real::cell::CellFile;
use blindgrasp_real::dashboard::{DashboardState, ProgramState, RobotMode, SafetyStatus};
use blindgrasp_real::frames::{
    from_controller, to_controller, vector_from_controller, vector_to_controller,
};
use blindgrasp_real::program::{
    ForceWatch, HEARTBEAT_FIELDS, Motion, ORDER_FIELDS, Order, OrderState, REPORT_FIELDS, Report,
    WATCHDOG,
};
use blindgrasp_real::rg6::UNIT_ID;
use blindgrasp_real::ros1::advertise;
use blindgrasp_real::rtde::{FieldType, Recipe, Value};
use blindgrasp_real::rtde_server::{CONTROLLER_VERSION, Pace, START_TIME_S, State, serve};
use blindgrasp_real::tcpros::{SKIN_TOPIC, SKIN_TYPE};
use blindgrasp_sim::SimRobot;
use nalgebra::Point3;
use std::net::{SocketAddr, TcpListener};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

mod rg6;
mod skin;
pub use rg6::VirtualRg6;
use skin::SkinPublisher;

/// An RTDE session that has not moved the clock for this long has stopped streaming.
const SESSION_GONE: Duration = Duration::from_secs(1);
/// The cell's own clock step without a session: one controller cycle.
const IDLE_STEP_S: f64 = 0.002;

/// `safety_status_bits`: bit 0 normal mode, bit 2 protective stopped (ur_rtde's header).
const SAFETY_NORMAL: u32 = 1;
const SAFETY_PROTECTIVE_STOPPED: u32 = 1 << 2;

/// How far a straight move's target may turn the tool from where it points: a rounding's
/// worth, not a turn.
const MAX_TURN_RAD: f64 = 1e-6;

/// The simulated arm behind a virtual controller.
pub struct VirtualCell {
    robot: SimRobot,
    report: Report,
    /// A stop was ordered for the motion in hand.
    stopping: bool,
    /// Why the simulation ended, once it did: the controller then reports nothing new.
    failed: Option<HardwareError>,
    /// The controller's clock less the simulator's: each session's clock starts at
    /// `START_TIME_S`, the simulator's goes on.
    clock_offset_s: f64,
    /// When an RTDE session last moved the clock: without one, the cell keeps its own.
    session_advanced: Option<Instant>,
    /// When the simulator took the order in hand.
    order_taken_s: f64,
    /// The skin's topic, when served: each new sample goes to it.
    skin: Option<SkinPublisher>,
    last_skin_s: f64,
    /// The host's last heartbeat: once it has beaten, a motion outlives its silence by at
    /// most the watchdog's period (`program::WATCHDOG`, wall time, as the beats keep).
    heartbeat: Option<Instant>,
    /// The last motion ended in a protective stop, whose hold the simulator has already
    /// run: the controller reports it until its clock catches up.
    protective: bool,
}

impl VirtualCell {
    /// A cell to share between the threads that serve it.
    pub fn shared(robot: SimRobot) -> SharedCell {
        Arc::new(Mutex::new(VirtualCell::new(robot)))
    }

    pub fn new(robot: SimRobot) -> VirtualCell {
        VirtualCell {
            clock_offset_s: START_TIME_S - robot.time_s(),
            session_advanced: None,
            order_taken_s: 0.0,
            skin: None,
            last_skin_s: f64::NAN,
            heartbeat: None,
            robot,
            report: Report {
                sequence: 0,
                state: OrderState::Idle,
                latched_force_n: [0.0; 3],
                latched_after_s: 0.0,
            },
            stopping: false,
            failed: None,
            protective: false,
        }
    }

    /// The simulator carried on to `sim_time_s`, the motion in hand finished when it ends;
    /// stopped first when the host has gone quiet.
    fn advance_simulator(&mut self, sim_time_s: f64) {
        if self.failed.is_some() {
            return;
        }
        let host_quiet = self.heartbeat.is_some_and(|at| at.elapsed() > WATCHDOG);
        if host_quiet && self.report.state == OrderState::Moving && !self.stopping {
            self.stopping = true;
            self.robot.stop_motion();
        }
        match self.robot.advance(sim_time_s) {
            Ok(Some(outcome)) => self.finish(outcome),
            Ok(None) => {}
            Err(e) => self.failed = Some(e),
        }
        let reading = self.robot.skin();
        if let Some(skin) = &self.skin
            && reading.time_s != self.last_skin_s
        {
            self.last_skin_s = reading.time_s;
            skin.publish(&reading);
        }
    }

    /// With no RTDE session streaming, the cell's own clock moves `step_s`: the gripper
    /// moves when told over Modbus, as a real RG6 does whoever watches the arm.
    pub fn idle_tick(&mut self, step_s: f64) {
        if self
            .session_advanced
            .is_none_or(|at| at.elapsed() > SESSION_GONE)
        {
            let to = self.robot.time_s() + step_s;
            self.advance_simulator(to);
        }
    }

    /// `safety_status_bits`: normal, or protective-stopped while the simulator holds the arm.
    fn safety_status_bits(&self, time_s: f64) -> u32 {
        if self.protective && time_s - self.clock_offset_s < self.robot.time_s() {
            SAFETY_PROTECTIVE_STOPPED
        } else {
            SAFETY_NORMAL
        }
    }

    /// The simulated arm, for what only a simulation knows.
    pub fn robot(&self) -> &SimRobot {
        &self.robot
    }

    /// The simulated arm, for a device of the cell that drives it (the gripper).
    pub fn robot_mut(&mut self) -> &mut SimRobot {
        &mut self.robot
    }

    fn take(&mut self, sequence: i32, order: Order) {
        self.report.sequence = sequence;
        self.order_taken_s = self.robot.time_s();
        self.protective = false;
        match order {
            Order::Stop => {
                self.stopping = true;
                self.robot.stop_motion();
            }
            Order::Move {
                motion: Motion::Joints { target },
                speed,
                accel,
                watch,
            } => {
                let settings = JointMoveSettings {
                    speed_rad_s: speed,
                    accel_rad_s2: accel,
                };
                self.stopping = false;
                self.report.state =
                    match self
                        .robot
                        .start_joint_move(Joints(target), settings, stop_when(watch))
                    {
                        Ok(()) => OrderState::Moving,
                        Err(_) => OrderState::Refused,
                    };
            }
            Order::Move {
                motion: Motion::Linear { target },
                speed,
                accel,
                watch,
            } => {
                let settings = LinearMoveSettings {
                    speed_m_s: speed,
                    accel_m_s2: accel,
                };
                let goal = from_controller(&target);
                self.stopping = false;
                let keeps_orientation =
                    goal.rotation.angle_to(&self.robot.tcp_pose().rotation) < MAX_TURN_RAD;
                let to = Point3::from(goal.translation.vector);
                let started = keeps_orientation
                    && self
                        .robot
                        .start_linear_move(to, settings, stop_when(watch))
                        .is_ok();
                self.report.state = if started {
                    OrderState::Moving
                } else {
                    OrderState::Refused
                };
            }
        }
    }

    fn finish(&mut self, outcome: MotionOutcome) {
        self.report.state = match &outcome.detection {
            Some(Detection {
                cause: StopCause::Force { force_n },
                time_s,
                ..
            }) => {
                self.report.latched_force_n = vector_to_controller(&(*force_n).into());
                self.report.latched_after_s = time_s - self.order_taken_s;
                OrderState::StoppedByForce
            }
            Some(Detection {
                cause: StopCause::Protective { .. },
                ..
            }) => {
                self.protective = true;
                OrderState::Stopped
            }
            Some(_) => OrderState::Stopped,
            None if self.stopping => OrderState::Stopped,
            None => OrderState::Done,
        };
    }
}

/// The force watch as the simulator's stop condition.
fn stop_when(watch: Option<ForceWatch>) -> StopWhen {
    let Some(watch) = watch else {
        return StopWhen::NEVER;
    };
    let stop = match watch.motion_direction {
        Some(direction) => {
            StopWhen::force_against(vector_from_controller(direction), watch.threshold_n)
        }
        None => StopWhen::force_above(watch.threshold_n),
    };
    stop.with_force_window(Some(watch.window_samples as usize))
}

impl State for VirtualCell {
    fn advance(&mut self, time_s: f64) {
        if time_s <= START_TIME_S {
            // A session's first package: its clock starts again, the simulator's goes on.
            self.clock_offset_s = time_s - self.robot.time_s();
        }
        self.session_advanced = Some(Instant::now());
        self.advance_simulator(time_s - self.clock_offset_s);
    }

    fn value(&mut self, name: &str, kind: FieldType, time_s: f64) -> Value {
        if let Some(at) = REPORT_FIELDS.iter().position(|f| *f == name) {
            return self.report.registers()[at];
        }
        match name {
            "timestamp" => Value::Double(time_s),
            "safety_status_bits" => Value::Uint32(self.safety_status_bits(time_s)),
            "actual_q" | "target_q" => Value::Vector6d(self.robot.joints().0),
            "actual_TCP_pose" => Value::Vector6d(to_controller(&self.robot.tcp_pose())),
            "actual_TCP_force" => {
                let wrench = self.robot.wrench();
                let [fx, fy, fz] = vector_to_controller(&wrench.force_n);
                let [tx, ty, tz] = vector_to_controller(&wrench.torque_nm);
                Value::Vector6d([fx, fy, fz, tx, ty, tz])
            }
            _ => Value::zero(kind),
        }
    }

    fn receive(&mut self, recipe: &Recipe, values: &[Value]) {
        let names: Vec<&str> = recipe.fields.iter().map(|(n, _)| n.as_str()).collect();
        if names == HEARTBEAT_FIELDS {
            self.heartbeat = Some(Instant::now());
            return;
        }
        if names != ORDER_FIELDS {
            return;
        }
        if let Some((sequence, order)) = Order::from_registers(values)
            && sequence != self.report.sequence
        {
            self.take(sequence, order);
        }
    }
}

/// A virtual cell shared by the threads that serve its devices.
pub type SharedCell = Arc<Mutex<VirtualCell>>;

/// The controller's side of a shared cell: each call holds the cell for its moment.
struct Controller {
    cell: SharedCell,
}

impl State for Controller {
    fn advance(&mut self, time_s: f64) {
        self.cell.lock().expect("the cell's lock").advance(time_s);
    }
    fn value(&mut self, name: &str, kind: FieldType, time_s: f64) -> Value {
        self.cell
            .lock()
            .expect("the cell's lock")
            .value(name, kind, time_s)
    }
    fn receive(&mut self, recipe: &Recipe, values: &[Value]) {
        self.cell
            .lock()
            .expect("the cell's lock")
            .receive(recipe, values);
    }
}

/// Where a virtual cell serves its devices, and how fast its clock runs.
#[derive(Debug, Clone, PartialEq)]
pub struct Serving {
    pub host: String,
    /// The controller's RTDE and dashboard ports, the Compute Box's Modbus port; 0 for one
    /// the system picks.
    pub rtde_port: u16,
    pub dashboard_port: u16,
    pub rg6_port: u16,
    /// The skin topic's TCPROS port.
    pub skin_port: u16,
    /// The ROS master to register the skin's topic with, if any.
    pub ros_master: Option<String>,
    pub pace: Pace,
}

impl Serving {
    /// The real cell's ports on `host` (ur_rtde's and urcl's defaults), but the RG6's on
    /// 5020: Modbus TCP's 502 needs root, and 5020 is the stand-in pymodbus's examples use.
    pub fn standard(host: &str) -> Serving {
        Serving {
            host: host.into(),
            rtde_port: 30004,
            dashboard_port: 29999,
            rg6_port: 5020,
            skin_port: SKIN_PORT,
            ros_master: None,
            pace: Pace::REAL_TIME,
        }
    }

    /// Ports the system picks on this machine's loopback, the clock `time_scale` times the
    /// wall's: for tests.
    pub fn loopback(time_scale: f64) -> Serving {
        Serving {
            host: "127.0.0.1".into(),
            rtde_port: 0,
            dashboard_port: 0,
            rg6_port: 0,
            skin_port: 0,
            ros_master: None,
            pace: Pace { time_scale },
        }
    }
}

/// The addresses a virtual cell serves on, once bound.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Served {
    pub rtde: SocketAddr,
    pub dashboard: SocketAddr,
    pub rg6: SocketAddr,
    pub skin: SocketAddr,
}

/// How long a virtual cell's links may stay silent, s: the simulator holds the virtual
/// controller's clock while it computes (a protective stop's hold is one computation), so
/// its links wait longer than a real cell's.
const VIRTUAL_SILENCE_S: f64 = 30.0;

impl Served {
    /// The cell file that reaches these devices.
    pub fn cell_file(&self) -> CellFile {
        let mut cell = CellFile::default();
        cell.robot.silence_s = VIRTUAL_SILENCE_S;
        cell.skin.silence_s = VIRTUAL_SILENCE_S;
        cell.gripper.timeout_s = VIRTUAL_SILENCE_S;
        cell.robot.host = self.rtde.ip().to_string();
        cell.robot.rtde_port = self.rtde.port();
        cell.robot.dashboard_port = self.dashboard.port();
        cell.gripper.host = self.rg6.ip().to_string();
        cell.gripper.port = self.rg6.port();
        cell.skin.host = self.skin.ip().to_string();
        cell.skin.port = self.skin.port();
        cell
    }

    /// The cell file that finds the skin's topic through the ROS master at `master`.
    pub fn cell_file_with_master(&self, master: &str) -> CellFile {
        let mut cell = self.cell_file();
        cell.skin.master = master.to_owned();
        cell
    }
}

/// Serves `cell` (shared: whoever else holds it sees the simulator's truth) as a cell's devices: RTDE and the dashboard as its controller, the RG6's
/// Modbus registers as its Compute Box, the skin's topic (registered with `ros_master`, if
/// any); one client after another on each, until the process ends. `on_listen` hears the
/// addresses once all are bound.
pub fn serve_cell(
    cell: SharedCell,
    serving: &Serving,
    on_listen: impl FnOnce(Served),
) -> std::io::Result<()> {
    let bind = |port: u16| TcpListener::bind((serving.host.as_str(), port));
    let rtde = bind(serving.rtde_port)?;
    let dashboard = bind(serving.dashboard_port)?;
    let rg6 = bind(serving.rg6_port)?;
    let skin_listener = bind(serving.skin_port)?;
    if let Some(master) = &serving.ros_master {
        let skin = skin_listener.local_addr()?;
        advertise(master, NODE, SKIN_TOPIC, SKIN_TYPE, skin)
            .map_err(|e| std::io::Error::other(format!("--ros-master {master}: {e}")))?;
    }
    on_listen(Served {
        rtde: rtde.local_addr()?,
        dashboard: dashboard.local_addr()?,
        rg6: rg6.local_addr()?,
        skin: skin_listener.local_addr()?,
    });
    let skin = SkinPublisher::default();
    cell.lock().expect("the cell's lock").skin = Some(skin.clone());
    std::thread::spawn(move || skin.accept(skin_listener));
    std::thread::spawn(move || {
        let mut state = DashboardState {
            polyscope_version: POLYSCOPE_VERSION.into(),
            robot_mode: RobotMode::Running,
            safety_status: SafetyStatus::Normal,
            program: ProgramState::Playing,
            program_name: "blindgrasp".into(),
            remote_control: true,
        };
        for stream in dashboard.incoming().flatten() {
            // A client that leaves ends its session; the next one is served.
            let _ = blindgrasp_real::dashboard_server::serve(stream, &mut state);
        }
    });
    let ticking = Arc::clone(&cell);
    let tick = Duration::from_secs_f64(IDLE_STEP_S / serving.pace.time_scale);
    std::thread::spawn(move || {
        loop {
            std::thread::sleep(tick);
            ticking
                .lock()
                .expect("the cell's lock")
                .idle_tick(IDLE_STEP_S);
        }
    });
    let mut gripper = VirtualRg6::new(Arc::clone(&cell));
    std::thread::spawn(move || {
        for stream in rg6.incoming().flatten() {
            let _ = blindgrasp_real::modbus_server::serve(stream, UNIT_ID, &mut gripper);
        }
    });
    let mut controller = Controller { cell };
    for stream in rtde.incoming().flatten() {
        let _ = serve(stream, CONTROLLER_VERSION, &mut controller, serving.pace);
    }
    Ok(())
}

const POLYSCOPE_VERSION: &str = "5.15.0.0";
/// The virtual cell's name among a ROS master's nodes.
const NODE: &str = "/blindgrasp_vcell";
/// The skin topic's port: a publisher's TCPROS port is its own choice (rospy takes any free
/// one and tells the master); this is a fixed one for a cell file to name.
const SKIN_PORT: u16 = 30010;

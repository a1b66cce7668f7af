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
use blindgrasp_real::frames::{
    from_controller, to_controller, vector_from_controller, vector_to_controller,
};
use blindgrasp_real::lock_step::{ACK_FIELDS, SKIN_COUNT_FIELD};
use blindgrasp_real::program::{
    ForceWatch, HEARTBEAT_FIELDS, Motion, ORDER_FIELDS, Order, OrderState, REPORT_FIELDS, Report,
    WATCHDOG,
};
use blindgrasp_real::rtde::{FieldType, Recipe, Value};
use blindgrasp_real::rtde_fields::{
    RUNTIME_PLAYING, RUNTIME_STOPPED, SAFETY_NORMAL, SAFETY_PROTECTIVE_STOPPED,
};
use blindgrasp_real::rtde_server::{START_TIME_S, State};
use blindgrasp_sim::SimRobot;
use nalgebra::Point3;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

mod rg6;
mod serve;
mod skin;
pub mod truth;
pub use rg6::VirtualRg6;
pub use serve::{Served, Serving, SharedCell, serve_cell};
use skin::SkinPublisher;

/// An RTDE session that has not moved the clock for this long has stopped streaming.
const SESSION_GONE: Duration = Duration::from_secs(1);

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
    /// Our program runs (uploaded to the script port): only then are orders taken.
    program_running: bool,
    /// The last order's number in the input registers, taken or not.
    ordered_sequence: i32,
    /// The skin's topic, when served: each new sample goes to it.
    skin: Option<SkinPublisher>,
    last_skin_s: f64,
    /// The host's last heartbeat: once it has beaten, a motion outlives its silence by at
    /// most the watchdog's period (`program::WATCHDOG`, wall time, as the beats keep).
    heartbeat: Option<Instant>,
    /// How many of its session's packages the host is done with (`blindgrasp_real::lock_step`).
    acknowledged: u64,
    /// The last motion ended in a protective stop: as on a real controller, our program has
    /// halted and the stop holds until the dashboard unlocks it (the simulator has already
    /// held the arm for its own stop).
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
            program_running: false,
            ordered_sequence: 0,
            skin: None,
            last_skin_s: f64::NAN,
            heartbeat: None,
            acknowledged: 0,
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

    /// `safety_status_bits`: normal, or protective-stopped until unlocked.
    fn safety_status_bits(&self) -> u32 {
        if self.protective {
            SAFETY_PROTECTIVE_STOPPED
        } else {
            SAFETY_NORMAL
        }
    }

    pub fn protective_stopped(&self) -> bool {
        self.protective
    }

    pub fn program_running(&self) -> bool {
        self.program_running
    }

    /// The dashboard's unlock: motions may start again once the program does.
    pub fn unlock_protective_stop(&mut self) {
        self.protective = false;
    }

    /// The program stopped (the dashboard's `stop`): orders are no longer taken.
    pub fn stop_program(&mut self) {
        self.program_running = false;
    }

    /// Our program starts, as `blindgrasp.script` does: an order already in the registers is
    /// an old one, not taken.
    pub fn start_program(&mut self) {
        self.program_running = true;
        self.report = Report {
            sequence: self.ordered_sequence,
            state: OrderState::Idle,
            latched_force_n: [0.0; 3],
            latched_after_s: 0.0,
        };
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
                self.program_running = false;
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
            self.acknowledged = 0;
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
            SKIN_COUNT_FIELD => {
                let sent = self.skin.as_ref().map_or(0, SkinPublisher::sent_to_newest);
                Value::Int32(i32::try_from(sent).unwrap_or(i32::MAX))
            }
            "safety_status_bits" => Value::Uint32(self.safety_status_bits()),
            "runtime_state" => Value::Uint32(if self.program_running {
                RUNTIME_PLAYING
            } else {
                RUNTIME_STOPPED
            }),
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

    fn acknowledged(&mut self) -> u64 {
        self.acknowledged
    }

    fn receive(&mut self, recipe: &Recipe, values: &[Value]) {
        let names: Vec<&str> = recipe.fields.iter().map(|(n, _)| n.as_str()).collect();
        if names == HEARTBEAT_FIELDS {
            self.heartbeat = Some(Instant::now());
            return;
        }
        if names == ACK_FIELDS {
            if let [Value::Int32(done)] = values {
                self.acknowledged = u64::try_from(*done).unwrap_or(0);
            }
            return;
        }
        if names != ORDER_FIELDS {
            return;
        }
        let Some((sequence, order)) = Order::from_registers(values) else {
            return;
        };
        self.ordered_sequence = sequence;
        if self.program_running && sequence != self.report.sequence {
            self.take(sequence, order);
        }
    }
}

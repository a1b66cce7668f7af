//! `RealRobot`: the method's `Robot` over a controller's RTDE port and the register protocol
//! of our program on it (`program`). A motion is an order; the program's report ends it. The
//! clock is the controller's; the gripper is the RG6 over its Modbus link; the skin comes from
//! a `SkinSource`, its touches judged on the host by the simulator's rule (a pad's value above
//! `workcell.skin.touch_threshold`) and a touch during a watching motion stops it with a stop
//! order. A protective stop (`safety_status_bits`) ends the motion it stopped, reported as a
//! force limit at the wrist's force: RTDE does not say why; the backend recovers from it
//! (unlock, re-upload) only when the cell file allows, else a person does. A recording taps
//! every sample (`tap_into`); a lock-stepped virtual controller moves its clock only as this
//! robot reads it (`crate::lock_step`).

use std::io::Write;
use std::net::{SocketAddr, TcpStream};
use std::sync::Arc;
use std::time::{Duration, Instant};

use nalgebra::{Point3, Translation3, Vector3};

use blindgrasp_hardware::tap::Tap;
use blindgrasp_hardware::{
    Detection, GRIPPER_PAD, GripperState, HardwareError, JointMoveSettings, LinearMoveSettings,
    MotionOutcome, ProtectiveStop, Robot, SkinReading, StopCause, StopWhen, Wrench,
};
use blindgrasp_model::Joints;
use blindgrasp_model::workcell::Workcell;

use crate::dashboard::Command;
use crate::dashboard_client::DashboardLink;
use crate::frames::{to_controller, vector_from_controller, vector_to_controller};
use crate::lock_step::{ACK_FIELDS, SKIN_COUNT_FIELD};
use crate::program::{
    ForceWatch, HEARTBEAT_FIELDS, HEARTBEAT_PERIOD, Motion, ORDER_FIELDS, Order, OrderState,
    REPORT_FIELDS, Report, SCRIPT,
};
use crate::rg6_link::{GripClock, Rg6Link};
use crate::rtde::Value;
use crate::rtde_client::{ClientError, RtdeClient, Sample};
use crate::rtde_fields::{RUNTIME_PLAYING, SAFETY_PROTECTIVE_STOPPED};
use crate::skin::SkinSource;
use crate::tap::{SharedTap, Tapped, skin_reading, wrench_of};

/// The outputs the backend reads, the program's report after them.
const OUTPUTS: [&str; 5] = [
    "timestamp",
    "actual_q",
    "actual_TCP_force",
    "safety_status_bits",
    "runtime_state",
];
/// The longest a program upload may take to be running and reporting.
const PROGRAM_START: Duration = Duration::from_secs(10);
/// The rate it asks for: the e-Series controller's own (500 Hz).
const RATE_HZ: f64 = 500.0;
/// The input recipe of lock-step's acknowledgements (after the order's and the heartbeat's).
const ACK_INPUT: usize = 2;
/// How often a lock-stepped host looks for the skin samples it waits for.
const SKIN_POLL: Duration = Duration::from_micros(100);

/// A UR10e driven over its controller's protocols.
pub struct RealRobot {
    workcell: Arc<Workcell>,
    rtde: RtdeClient,
    /// The last order's number.
    sequence: i32,
    /// The longest the controller may stay silent before the link counts as lost.
    silence: Duration,
    /// The RG6, once linked; without it a grip is refused.
    rg6: Option<Rg6Link>,
    /// What the gripper last reported.
    gripper: GripperState,
    /// The skin's pressures, once linked; without them a motion that watches the skin is
    /// refused.
    skin: Option<Box<dyn SkinSource>>,
    /// The oldest a skin sample may be while a motion watches the skin.
    skin_silence: Duration,
    /// Every skin stop so far, as measured.
    skin_stops: Vec<SkinStop>,
    /// How to recover from a protective stop, when the cell allows the backend to.
    recovery: Option<Recovery>,
    /// Where a recording's samples go, once tapped.
    tapped: Option<SharedTap>,
    /// The controller is a lock-stepped virtual one (`crate::lock_step`).
    lock_step: bool,
}

struct Recovery {
    dashboard: DashboardLink,
    script: SocketAddr,
}

/// One stop on a skin touch, measured: from the touching sample's arrival on the host to the
/// stop order's leaving it (wall time), and from the order to the arm's standstill as the
/// program reports it (controller time).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SkinStop {
    pub sample_to_order_s: f64,
    pub ordered_at_s: f64,
    pub order_to_standstill_s: f64,
}

impl RealRobot {
    /// Connects to the controller at `address`, the cell described by `workcell`.
    pub fn connect(
        workcell: Arc<Workcell>,
        address: SocketAddr,
        silence: Duration,
    ) -> Result<RealRobot, HardwareError> {
        RealRobot::open(workcell, address, silence, false)
    }

    /// Connects to a lock-stepped virtual controller (`crate::lock_step`): its clock moves
    /// only as this robot reads it.
    pub fn connect_lock_stepped(
        workcell: Arc<Workcell>,
        address: SocketAddr,
        silence: Duration,
    ) -> Result<RealRobot, HardwareError> {
        RealRobot::open(workcell, address, silence, true)
    }

    fn open(
        workcell: Arc<Workcell>,
        address: SocketAddr,
        silence: Duration,
        lock_step: bool,
    ) -> Result<RealRobot, HardwareError> {
        let mut outputs = OUTPUTS.to_vec();
        outputs.extend(REPORT_FIELDS);
        let mut inputs: Vec<&[&str]> = vec![&ORDER_FIELDS, &HEARTBEAT_FIELDS];
        if lock_step {
            outputs.push(SKIN_COUNT_FIELD);
            inputs.push(&ACK_FIELDS);
        }
        let rtde =
            RtdeClient::connect(address, RATE_HZ, &outputs, &inputs, silence).map_err(lost)?;
        rtde.keep_alive(1, HEARTBEAT_PERIOD);
        // The first sample before anything asks where the arm is.
        rtde.sample_after(f64::NEG_INFINITY, silence)
            .map_err(lost)?;
        Ok(RealRobot {
            workcell,
            rtde,
            sequence: 0,
            silence,
            rg6: None,
            gripper: GripperState {
                width_m: f64::NAN,
                grip_detected: false,
            },
            skin: None,
            skin_silence: silence,
            skin_stops: Vec::new(),
            recovery: None,
            tapped: None,
            lock_step,
        })
    }

    /// The controller's first sample after `after_s`. Lock-stepped, each sample up to it is
    /// acknowledged in turn (after whatever was ordered on seeing it), and each new one read
    /// only once the skin samples published before it have come.
    fn sample_after(&mut self, after_s: f64) -> Result<Sample, HardwareError> {
        if !self.lock_step {
            return self.rtde.sample_after(after_s, self.silence).map_err(lost);
        }
        loop {
            let newest = self.latest().expect("connecting waited for a sample");
            if newest.time_s > after_s {
                return self.rtde.sample_after(after_s, self.silence).map_err(lost);
            }
            let done = i32::try_from(newest.index + 1).unwrap_or(i32::MAX);
            self.rtde
                .send(ACK_INPUT, &[Value::Int32(done)])
                .map_err(lost)?;
            let next = self
                .rtde
                .sample_after(newest.time_s, self.silence)
                .map_err(lost)?;
            self.wait_for_skin_of(&next)?;
        }
    }

    /// Lock-stepped: until the skin has brought every sample the cell published before
    /// `sample`.
    fn wait_for_skin_of(&self, sample: &Sample) -> Result<(), HardwareError> {
        let (Some(skin), Some(Value::Int32(published))) =
            (&self.skin, self.rtde.field(sample, SKIN_COUNT_FIELD))
        else {
            return Ok(());
        };
        let published = u64::try_from(published).unwrap_or(0);
        let deadline = Instant::now() + self.skin_silence;
        while skin.latest()?.map_or(0, |s| s.count) < published {
            if Instant::now() >= deadline {
                return Err(HardwareError::LinkLost(format!(
                    "the skin brought fewer samples than the cell published within {:?}",
                    self.skin_silence
                )));
            }
            std::thread::sleep(SKIN_POLL);
        }
        Ok(())
    }

    /// The same robot with its skin from `source`, a sample older than `silence` counting as
    /// none while a motion watches it.
    /// Waits for the source's first sample: an error when none comes within `silence`.
    pub fn with_skin(
        mut self,
        source: Box<dyn SkinSource>,
        silence: Duration,
    ) -> Result<RealRobot, HardwareError> {
        let deadline = Instant::now() + silence;
        while source.latest()?.is_none() {
            if Instant::now() >= deadline {
                return Err(HardwareError::LinkLost(format!(
                    "the skin sent nothing within {silence:?}"
                )));
            }
            std::thread::sleep(Duration::from_millis(5));
        }
        self.skin = Some(source);
        self.skin_silence = silence;
        Ok(self)
    }

    /// The pads the skin's newest sample has touched (the gripper's channel only when
    /// `include_gripper_pad`), and when the sample arrived: an error when the skin is lost or
    /// silent.
    fn touched_pads(
        &self,
        include_gripper_pad: bool,
    ) -> Result<(Vec<usize>, Instant), HardwareError> {
        let source = self
            .skin
            .as_ref()
            .ok_or_else(|| HardwareError::Refused("this cell has no skin source".into()))?;
        let sample = source.latest()?;
        let Some(sample) = sample.filter(|s| s.arrived.elapsed() <= self.skin_silence) else {
            return Err(HardwareError::LinkLost(format!(
                "the skin sent nothing for {:?}",
                self.skin_silence
            )));
        };
        let reading = self.reading(&sample.pressures);
        let pads = reading
            .touched_pads()
            .into_iter()
            .filter(|&pad| include_gripper_pad || pad != GRIPPER_PAD)
            .collect();
        Ok((pads, sample.arrived))
    }

    fn reading(&self, pressures: &[f32]) -> SkinReading {
        skin_reading(pressures, self.workcell.skin.touch_threshold, self.time_s())
    }

    /// From now on every sample the cell sends also to `tap`: each wrist sample as the
    /// controller streams it, each skin sample as it arrives (with the joints and gripper as
    /// the host last heard them).
    pub fn tap_into(&mut self, tap: Box<dyn Tap>) {
        let tapped = Tapped::shared(tap, self.joints(), self.gripper.width_m);
        let (recipe, on_controller) = (self.rtde.outputs.clone(), Arc::clone(&tapped));
        self.rtde.on_sample(Box::new(move |sample| {
            lock(&on_controller).controller_sample(&recipe, sample);
        }));
        if let Some(skin) = &self.skin {
            let (threshold, on_skin) = (self.workcell.skin.touch_threshold, Arc::clone(&tapped));
            skin.on_sample(Box::new(move |sample| {
                lock(&on_skin).skin_sample(&sample.pressures, threshold);
            }));
        }
        self.tapped = Some(tapped);
    }

    /// The tap of `tap_into` hears nothing more: its files can be closed, each holding the
    /// same samples.
    pub fn end_tap(&mut self) {
        if let Some(tapped) = self.tapped.take() {
            lock(&tapped).end();
        }
    }

    /// The same robot allowed to recover from a protective stop itself: the dashboard at
    /// `dashboard` unlocks it and closes its popup, and our program is uploaded again to
    /// `script`. Without it a protective stop is an error: a person unlocks it on the pendant.
    pub fn with_recovery(mut self, dashboard: DashboardLink, script: SocketAddr) -> RealRobot {
        self.recovery = Some(Recovery { dashboard, script });
        self
    }

    /// After a protective stop: the cell unlocked and the program running again, when the cell
    /// allows it.
    fn recover(&mut self) -> Result<(), HardwareError> {
        let Some(recovery) = self.recovery.as_mut() else {
            return Err(HardwareError::Refused(
                "the controller protective-stopped: inspect the cell and unlock the stop on \
                 the pendant (robot.recover_protective_stops lets the backend do it)"
                    .into(),
            ));
        };
        recovery.dashboard.ask(&Command::UnlockProtectiveStop)?;
        recovery.dashboard.ask(&Command::CloseSafetyPopup)?;
        let script = recovery.script;
        self.start_program(script)
    }

    /// The skin stops of this session, in order.
    pub fn skin_stops(&self) -> &[SkinStop] {
        &self.skin_stops
    }

    /// Uploads our program to the controller's script port at `script` and waits until it
    /// plays and reports idle (ur_rtde's lesson: an upload is not yet a running program).
    /// Nothing moves before this; orders before it are not taken.
    pub fn start_program(&mut self, script: SocketAddr) -> Result<(), HardwareError> {
        let refused = |e: std::io::Error| {
            HardwareError::Refused(format!("uploading the program to {script}: {e}"))
        };
        let mut stream = TcpStream::connect_timeout(&script, self.silence).map_err(refused)?;
        stream.write_all(SCRIPT.as_bytes()).map_err(refused)?;
        stream.flush().map_err(refused)?;
        if self.lock_step {
            // A lock-stepped cell closes the upload once the program runs: its clock, ours
            // to move, then moves on with the program running at the same sample every time.
            stream
                .shutdown(std::net::Shutdown::Write)
                .map_err(refused)?;
            stream
                .set_read_timeout(Some(self.silence))
                .map_err(refused)?;
            std::io::copy(&mut stream, &mut std::io::sink()).map_err(refused)?;
        }
        // The end of the connection ends the program's text.
        drop(stream);
        let deadline = Instant::now() + PROGRAM_START.max(self.silence);
        let mut after = self.time_s();
        loop {
            let sample = self.sample_after(after)?;
            after = sample.time_s;
            let playing = matches!(
                self.rtde.field(&sample, "runtime_state"),
                Some(Value::Uint32(RUNTIME_PLAYING))
            );
            let report = self.report_of(&sample)?;
            if playing && report.state == OrderState::Idle {
                // The program numbers from the last order the registers hold, maybe another
                // session's: ours go on from there.
                self.sequence = report.sequence;
                return Ok(());
            }
            if Instant::now() >= deadline {
                return Err(HardwareError::Refused(format!(
                    "the program uploaded to {script} is not running after {PROGRAM_START:?}"
                )));
            }
        }
    }

    /// The same robot with its gripper behind `rg6`.
    pub fn with_gripper(mut self, mut rg6: Rg6Link) -> Result<RealRobot, HardwareError> {
        let state = rg6.state()?;
        self.gripper = GripperState {
            width_m: state.width_m,
            grip_detected: state.grip_detected,
        };
        self.rg6 = Some(rg6);
        Ok(self)
    }

    /// The fingers to `width_m` with at most `force_n`, through the RG6's link; lock-stepped,
    /// its waits pass on the controller's clock.
    fn grip(&mut self, width_m: f64, force_n: f64) -> Result<GripperState, HardwareError> {
        let mut rg6 = self
            .rg6
            .take()
            .ok_or_else(|| HardwareError::Refused("this cell has no gripper link".into()))?;
        let gripped = if self.lock_step {
            rg6.grip_on(width_m, force_n, &mut ControllerClock(self))
        } else {
            rg6.grip(width_m, force_n)
        };
        self.rg6 = Some(rg6);
        self.gripper = gripped?;
        if let Some(tapped) = &self.tapped {
            lock(tapped).gripper_width(self.gripper.width_m);
        }
        Ok(self.gripper)
    }

    fn latest(&self) -> Option<Sample> {
        self.rtde.latest()
    }

    /// Sends `order` and waits for the program's report of it to leave `Moving`. With
    /// `skin` (whether the gripper's channel counts), a touch orders the arm to stop and is
    /// the detection; a skin gone silent stops the arm too, and is the error. A protective
    /// stop is the detection whatever else came: the controller stopped the arm and halted
    /// our program, which `recover` starts again when the cell allows it.
    fn carry_out(&mut self, order: Order, skin: Option<bool>) -> Result<Carried, HardwareError> {
        self.send(&order)?;
        let sent = Instant::now();
        let order_sequence = self.sequence;
        let mut taken_at_s = None;
        let mut after = self.time_s();
        let mut watch = SkinWatch::default();
        loop {
            let sample = self.sample_after(after)?;
            after = sample.time_s;
            if self.protective_stopped(&sample) {
                let force_n = self.wrench().force_n.norm();
                let cause = StopCause::Protective {
                    stop: ProtectiveStop::ForceLimit { force_n },
                };
                let detection = self.detection_at(&sample, cause);
                self.recover()?;
                let sample = self.sample_after(after)?;
                return Ok(Carried {
                    report: self.report_of(&sample)?,
                    taken_at_s: taken_at_s.unwrap_or(detection.time_s),
                    sample,
                    detection: Some(detection),
                });
            }
            let report = self.report_of(&sample)?;
            if report.sequence == order_sequence {
                taken_at_s.get_or_insert(sample.time_s);
            }
            if taken_at_s.is_none() && sent.elapsed() > self.silence {
                return Err(HardwareError::Refused(format!(
                    "order {order_sequence} was not taken within {:?}: is our program running?",
                    self.silence
                )));
            }
            if let Some(include_gripper_pad) = skin {
                self.watch_skin(&sample, include_gripper_pad, &mut watch)?;
            }
            if report.sequence == self.sequence && report.state != OrderState::Moving {
                if let Some(stop) = watch.stop.take() {
                    self.skin_stops.push(SkinStop {
                        order_to_standstill_s: sample.time_s - stop.ordered_at_s,
                        ..stop
                    });
                }
                return match watch.failure {
                    Some(e) => Err(e),
                    None => Ok(Carried {
                        report,
                        taken_at_s: taken_at_s.unwrap_or(sample.time_s),
                        sample,
                        detection: watch.touch,
                    }),
                };
            }
        }
    }

    /// The skin at `sample`, until it has touched or failed: either orders the arm to stop.
    fn watch_skin(
        &mut self,
        sample: &Sample,
        include_gripper_pad: bool,
        watch: &mut SkinWatch,
    ) -> Result<(), HardwareError> {
        if watch.touch.is_some() || watch.failure.is_some() {
            return Ok(());
        }
        match self.touched_pads(include_gripper_pad) {
            Ok((pads, _)) if pads.is_empty() => return Ok(()),
            Ok((pads, arrived)) => {
                watch.touch = Some(self.detection_at(sample, StopCause::Skin { pads }));
                watch.stop = Some(SkinStop {
                    sample_to_order_s: arrived.elapsed().as_secs_f64(),
                    ordered_at_s: sample.time_s,
                    order_to_standstill_s: f64::NAN,
                });
            }
            Err(e) => watch.failure = Some(e),
        }
        self.send(&Order::Stop)
    }

    fn report_of(&self, sample: &Sample) -> Result<Report, HardwareError> {
        Report::from_registers(&sample.values[OUTPUTS.len()..OUTPUTS.len() + REPORT_FIELDS.len()])
            .ok_or_else(|| HardwareError::LinkLost("the program's report is unreadable".into()))
    }

    fn protective_stopped(&self, sample: &Sample) -> bool {
        matches!(
            self.rtde.field(sample, "safety_status_bits"),
            Some(Value::Uint32(bits)) if bits & SAFETY_PROTECTIVE_STOPPED != 0
        )
    }

    fn send(&mut self, order: &Order) -> Result<(), HardwareError> {
        self.sequence += 1;
        self.rtde
            .send(0, &order.registers(self.sequence))
            .map_err(lost)
    }

    /// A detection of `cause` at the controller's sample `sample`.
    fn detection_at(&self, sample: &Sample, cause: StopCause) -> Detection {
        let joints = joints_of(&self.rtde, sample);
        let tcp = self.arm().flange_pose(&joints) * self.gripper_model().flange_from_tcp();
        Detection {
            cause,
            time_s: sample.time_s,
            joints,
            tcp: Point3::from(tcp.translation.vector),
        }
    }

    /// A motion's order carried out, and its outcome.
    fn motion(
        &mut self,
        motion: Motion,
        speed: f64,
        accel: f64,
        stop: StopWhen,
    ) -> Result<MotionOutcome, HardwareError> {
        let watch = stop.force_above_n.map(|threshold_n| ForceWatch {
            threshold_n,
            window_samples: stop
                .force_window_samples
                .unwrap_or(self.workcell.ft.filter_window_samples)
                as u32,
            motion_direction: stop.force_along.map(|along| vector_to_controller(&-along)),
        });
        let skin = stop.skin_touch.then_some(stop.include_gripper_pad);
        let order = Order::Move {
            motion,
            speed,
            accel,
            watch,
        };
        let Carried {
            report,
            sample,
            detection,
            taken_at_s,
        } = self.carry_out(order, skin)?;
        let end_joints = joints_of(&self.rtde, &sample);
        let detection = match report.state {
            _ if detection.is_some() => detection,
            OrderState::Done => None,
            OrderState::StoppedByForce => {
                let force = vector_from_controller(report.latched_force_n);
                let cause = StopCause::Force {
                    force_n: [force.x, force.y, force.z],
                };
                Some(Detection {
                    time_s: taken_at_s + report.latched_after_s,
                    ..self.detection_at(&sample, cause)
                })
            }
            OrderState::Refused => {
                return Err(HardwareError::Refused(format!("order {}", report.sequence)));
            }
            other => {
                return Err(HardwareError::Refused(format!(
                    "order {} ended {other:?}",
                    report.sequence
                )));
            }
        };
        Ok(MotionOutcome {
            detection,
            end_time_s: sample.time_s,
            end_joints,
        })
    }
}

/// What the skin did during one order: the touch that stopped it and the stop's measure, or
/// the failure that did.
#[derive(Default)]
struct SkinWatch {
    touch: Option<Detection>,
    stop: Option<SkinStop>,
    failure: Option<HardwareError>,
}

/// An order carried out: the program's last report of it, the sample that carried it, what
/// stopped the motion if something did, and the controller time the program took the order.
struct Carried {
    report: Report,
    sample: Sample,
    detection: Option<Detection>,
    taken_at_s: f64,
}

/// A lock-stepped controller's clock, moved by reading its samples.
struct ControllerClock<'a>(&'a mut RealRobot);

impl GripClock for ControllerClock<'_> {
    fn now_s(&mut self) -> f64 {
        self.0.time_s()
    }
    fn pause(&mut self, duration: Duration) -> Result<(), HardwareError> {
        let until = self.0.time_s() + duration.as_secs_f64();
        self.0.sample_after(until).map(|_| ())
    }
}

fn lock(tapped: &SharedTap) -> std::sync::MutexGuard<'_, Tapped> {
    tapped
        .lock()
        .unwrap_or_else(|poisoned| poisoned.into_inner())
}

fn lost(error: ClientError) -> HardwareError {
    HardwareError::LinkLost(error.to_string())
}

fn joints_of(rtde: &RtdeClient, sample: &Sample) -> Joints {
    match rtde.field(sample, "actual_q") {
        Some(Value::Vector6d(q)) => Joints(q),
        _ => Joints([f64::NAN; 6]),
    }
}

impl Robot for RealRobot {
    fn workcell(&self) -> &Workcell {
        &self.workcell
    }

    fn time_s(&self) -> f64 {
        self.latest().map_or(0.0, |s| s.time_s)
    }

    fn joints(&self) -> Joints {
        self.latest()
            .map_or(Joints([f64::NAN; 6]), |s| joints_of(&self.rtde, &s))
    }

    fn move_joints(
        &mut self,
        target: Joints,
        settings: JointMoveSettings,
        stop: StopWhen,
    ) -> Result<MotionOutcome, HardwareError> {
        // The model's plan first: what it cannot do is the method's `Plan` error, as in the
        // simulator, not a controller's refusal mid-run.
        self.joint_path(target, settings)?;
        let motion = Motion::Joints { target: target.0 };
        self.motion(motion, settings.speed_rad_s, settings.accel_rad_s2, stop)
    }

    fn move_linear(
        &mut self,
        target: Point3<f64>,
        settings: LinearMoveSettings,
        stop: StopWhen,
    ) -> Result<MotionOutcome, HardwareError> {
        self.linear_path(target, settings)?;
        let mut pose = self.tcp_pose();
        pose.translation.vector = target.coords;
        // Our world is the table's frame: `base_link` is where the arm's model stands in it.
        let in_base_link = Translation3::new(0.0, 0.0, -self.workcell.arm.base_z_m()) * pose;
        let motion = Motion::Linear {
            target: to_controller(&in_base_link),
        };
        self.motion(motion, settings.speed_m_s, settings.accel_m_s2, stop)
    }

    fn wait(&mut self, duration_s: f64) -> Result<(), HardwareError> {
        let until = self.time_s() + duration_s;
        if self.lock_step {
            self.sample_after(until)?;
            return Ok(());
        }
        let timeout = self.silence + Duration::from_secs_f64(duration_s.max(0.0));
        self.rtde.sample_after(until, timeout).map_err(lost)?;
        Ok(())
    }

    fn skin(&self) -> SkinReading {
        let latest = self.skin.as_ref().and_then(|s| s.latest().ok().flatten());
        self.reading(latest.as_ref().map_or(&[], |s| &s.pressures))
    }

    fn wrench(&self) -> Wrench {
        match self.latest() {
            Some(sample) => wrench_of(&self.rtde.outputs, &sample),
            None => Wrench {
                time_s: 0.0,
                force_n: Vector3::zeros(),
                torque_nm: Vector3::zeros(),
            },
        }
    }

    /// Opens with the RG6's full force: the simulator's opening is not force-limited either.
    fn open_gripper(&mut self, width_m: f64) -> Result<GripperState, HardwareError> {
        let force_n = self.gripper_model().max_force_n;
        self.grip(width_m, force_n)
    }

    /// Closes to width 0: the fingers stop on whatever they meet.
    fn close_gripper(&mut self, force_n: f64) -> Result<GripperState, HardwareError> {
        self.grip(0.0, force_n)
    }

    fn gripper(&self) -> GripperState {
        self.gripper
    }
}

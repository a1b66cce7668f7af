//! [`SimRobot`]: the simulated workcell behind the [`Robot`] trait.
//!
//! Time advances in ticks of the physics step. Near contact every tick is a solver step; in
//! free space (every object at rest, the gripper idle, no robot shape near any object until
//! the next skin sample) the robot is moved kinematically to the next skin sample at once.
//! Sensors are sampled on simulated time at their own rates in both cases, so a run is the
//! same whichever path a stretch took, and bit-identical for the same scene and seed.

use nalgebra::{Point3, Vector3};
use rapier3d::parry::bounding_volume::{Aabb, BoundingVolume};

use blindgrasp_hardware::detect::ForceDetector;
use blindgrasp_hardware::{
    Collision, Detection, GRIPPER_PAD, GripperState, HardwareError, JointMoveSettings,
    LinearMoveSettings, MotionOutcome, ProtectiveStop, Robot, SkinReading, StopCause, StopWhen,
    Wrench,
};
use blindgrasp_model::clearance;
use blindgrasp_model::geometry::lowest_arm_point;
use blindgrasp_model::objects::ObjectKind;
use blindgrasp_model::scene::Scene;
use blindgrasp_model::trajectory::Trajectory;
use blindgrasp_model::ur10e::{Link, LinkFrames, Ur10e};
use blindgrasp_model::workcell::Workcell;
use blindgrasp_model::world::World;
use blindgrasp_model::{Joints, Pose};
use std::sync::Arc;
use std::time::Instant;

use crate::config::{Engine, SimConfig};
use crate::ft::{FtSensor, GRAVITY_M_S2};
use crate::gripper::{GripperControl, GripperMode};
use crate::physics::{
    Physics, capsules_meet, gripper_object_gap_m, gripper_part_bounds, implausible_state,
};
use crate::rapier::RapierWorld;
use crate::skin::SkinSensor;
use blindgrasp_hardware::tap::{CellState, ObjectTruth, Tap};

/// Work done by the simulator so far.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct SimStats {
    pub physics_steps: u64,
    /// Ticks covered by the free-space fast path.
    pub free_space_ticks: u64,
    pub skin_samples: u64,
    pub ft_samples: u64,
    /// Lowest point the arm's links (not the gripper) reached above the table, m.
    pub lowest_arm_point_m: f64,
    /// Ticks at which a commanded joint position lay outside its limits (should stay 0).
    pub ticks_outside_joint_limits: u64,
    /// Protective stops: a robot part met the table or the basket, or the force on the tool
    /// or the arm passed the safety limit.
    pub collision_stops: u64,
    pub force_limit_stops: u64,
}

/// The engine `config` names, holding the scene with the arm at `start`.
fn physics(
    scene: &Scene,
    workcell: &Workcell,
    world: &World,
    config: &SimConfig,
    start: &Joints,
) -> Result<Box<dyn Physics>, HardwareError> {
    let frames = workcell.arm.link_frames(start);
    match config.engine {
        Engine::Rapier => Ok(Box::new(RapierWorld::new(
            scene, workcell, world, config, &frames,
        ))),
        #[cfg(feature = "mujoco")]
        Engine::Mujoco => {
            crate::mujoco::MujocoPhysics::new(scene, workcell, world, config, &frames)
                .map(|physics| Box::new(physics) as Box<dyn Physics>)
                .map_err(HardwareError::Physics)
        }
        #[cfg(not(feature = "mujoco"))]
        Engine::Mujoco => Err(HardwareError::InvalidCommand(
            "this binary was built without MuJoCo: scripts/fetch-mujoco, then build with \
             --features mujoco"
                .into(),
        )),
    }
}

/// The longest lever of any link about its frame origin, m: bounds how far a rotation can
/// move its shapes.
const MAX_LINK_LEVER_M: f64 = 0.75;

pub struct SimRobot {
    workcell: Arc<Workcell>,
    config: SimConfig,
    time_limit_s: f64,
    engine: Box<dyn Physics>,
    /// The scene's objects, in its order.
    object_kinds: Vec<ObjectKind>,
    ticks: u64,
    joints: Joints,
    skin: SkinSensor,
    ft: FtSensor,
    ft_samples_taken: u64,
    gripper: GripperControl,
    stats: SimStats,
    stage_times: StageTimes,
    /// The motion [`SimRobot::advance`] carries on, once started.
    active: Option<Motion>,
    /// When the fingers' last command started without a motion to wait for them gives up.
    gripper_deadline_s: f64,
    /// Every tick is a solver step (the objects' first settling).
    settling: bool,
    tap: Option<Box<dyn Tap>>,
}

impl SimRobot {
    /// `workcell` with the scene's objects in `world`'s physics, the arm at `start`, the
    /// gripper open.
    pub fn new(
        scene: &Scene,
        workcell: &Arc<Workcell>,
        world: &World,
        config: SimConfig,
        start: Joints,
    ) -> Result<SimRobot, HardwareError> {
        SimRobot::tapped(scene, workcell, world, config, start, None)
    }

    /// As [`SimRobot::new`], every sample from the first one on also handed to `tap`.
    pub fn tapped(
        scene: &Scene,
        workcell: &Arc<Workcell>,
        world: &World,
        config: SimConfig,
        start: Joints,
        tap: Option<Box<dyn Tap>>,
    ) -> Result<SimRobot, HardwareError> {
        if !workcell.arm.limits.contains(&start) || !start.is_finite() {
            return Err(HardwareError::InvalidCommand(
                "start configuration outside the joint limits".into(),
            ));
        }
        let rg6 = &workcell.gripper;
        let engine = physics(scene, workcell, world, &config, &start)?;
        let mut robot = SimRobot {
            workcell: Arc::clone(workcell),
            config,
            time_limit_s: scene.time_limit_s,
            engine,
            object_kinds: scene.objects.iter().map(|o| o.model.kind).collect(),
            ticks: 0,
            joints: start,
            skin: SkinSensor::new(scene.seed, scene.sensors, workcell),
            ft: FtSensor::new(scene.seed, scene.sensors, workcell),
            ft_samples_taken: 0,
            gripper: GripperControl::new(rg6),
            stats: SimStats {
                physics_steps: 0,
                free_space_ticks: 0,
                skin_samples: 0,
                ft_samples: 0,
                lowest_arm_point_m: f64::INFINITY,
                ticks_outside_joint_limits: 0,
                collision_stops: 0,
                force_limit_stops: 0,
            },
            stage_times: StageTimes::default(),
            active: None,
            gripper_deadline_s: 0.0,
            settling: false,
            tap,
        };
        // Let the objects settle on the table before anything starts, through the solver: they
        // are placed just above the mat with no speed, which the fast path would take for rest.
        robot.settling = true;
        robot.hold_for(0.5)?;
        robot.settling = false;
        Ok(robot)
    }

    pub fn stats(&self) -> SimStats {
        self.stats
    }

    /// Where the wall time went, stage by stage.
    pub fn stage_times(&self) -> StageTimes {
        self.stage_times
    }

    /// The true state of every object.
    pub fn objects(&self) -> Vec<ObjectTruth> {
        (0..self.object_kinds.len())
            .map(|i| {
                let pose = self.engine.object_pose(i);
                let p = pose.translation.vector;
                let up = pose.rotation * Vector3::z();
                let in_basket = self
                    .workcell
                    .cell
                    .basket
                    .contains(nalgebra::Point2::new(p.x, p.y))
                    && p.z < self.workcell.cell.basket_rim_z_m;
                ObjectTruth {
                    kind: self.object_kinds[i],
                    in_basket,
                    off_table: !in_basket && p.z < -self.workcell.cell.table_thickness_m,
                    tilt_rad: up.angle(&Vector3::z()),
                    pose,
                }
            })
            .collect()
    }

    /// Sets object `i`'s pose and velocity, for tests that start from a state no scene file
    /// can describe (a can already rolling).
    pub fn set_object_state(
        &mut self,
        i: usize,
        pose: &Pose,
        linear_m_s: &Vector3<f64>,
        angular_rad_s: &Vector3<f64>,
    ) {
        self.engine
            .set_object_state(i, pose, linear_m_s, angular_rad_s);
    }

    /// The bits of every body's state: equal for equal runs.
    pub fn state_bits(&self) -> Vec<u32> {
        self.engine.state_bits()
    }

    /// Lowest point of the arm's collision capsules above the table, m (negative: in it).
    pub fn arm_clearance_above_table_m(&self) -> f64 {
        lowest_arm_point(
            &self.workcell.capsules,
            &self.workcell.arm.link_frames(&self.joints),
        )
    }

    /// Noise-free compression of every pad (m) if the arm stood at `joints` among the objects
    /// as they are now.
    pub fn pad_compression_at(&self, joints: &Joints) -> [f64; blindgrasp_hardware::PAD_COUNT] {
        self.skin
            .compression_m(&self.workcell.arm.link_frames(joints), self.engine.as_ref())
    }

    /// Smallest distance between the gripper and any object, m.
    pub fn gripper_object_gap_m(&self) -> f64 {
        gripper_object_gap_m(self.engine.as_ref())
    }

    /// Where object `i`'s centre of mass is, in the world (for tests of the world's mass
    /// layout).
    pub fn object_centre_of_mass(&self, i: usize) -> Point3<f64> {
        self.engine.object_centre_of_mass(i)
    }

    /// The friction of each contact between a finger and an object, as the solver takes it.
    pub fn finger_contact_frictions(&self) -> Vec<f64> {
        self.engine.finger_contact_frictions()
    }

    /// How hard each finger presses on objects, N (the squeeze the grasp tests check).
    pub fn finger_squeeze_n(&self) -> [f64; 2] {
        self.engine.finger_squeeze_n()
    }

    /// Where the gripper body really is (it is welded, not rigidly attached).
    pub fn palm_origin(&self) -> Point3<f64> {
        self.engine.palm_origin()
    }

    fn tick_s(&self) -> f64 {
        1.0 / self.config.physics_rate_hz
    }

    fn now(&self) -> f64 {
        self.ticks as f64 * self.tick_s()
    }

    fn ticks_per_skin_sample(&self) -> u64 {
        ((self.config.physics_rate_hz / self.workcell.skin.rate_hz).round() as u64).max(1)
    }

    fn ticks_at_or_after(&self, time_s: f64) -> u64 {
        (time_s * self.config.physics_rate_hz - 1e-9)
            .ceil()
            .max(0.0) as u64
    }

    /// A motion that keeps the arm where it is.
    fn standing_still(&self) -> Result<Trajectory, HardwareError> {
        Ok(Trajectory::joint_move(
            &self.workcell.arm,
            self.joints,
            self.joints,
            JointMoveSettings::default(),
        )?)
    }

    fn hold_for(&mut self, duration_s: f64) -> Result<(), HardwareError> {
        let hold = self.standing_still()?;
        self.execute(hold, StopWhen::NEVER, duration_s, false, true)
            .map(|_| ())
    }

    /// Runs a motion to its end (and at least `min_duration_s`, and until the gripper has
    /// settled when `wait_for_gripper`), stopping it early when `stop` fires or the robot
    /// protective-stops. Each pass through the loop is the same five stages: watch (is it
    /// over, is the time up), decide the path (a free-space jump or one solver tick), the
    /// clearance watch, the step, the sensors' samples, and the stop.
    fn execute(
        &mut self,
        trajectory: Trajectory,
        stop: StopWhen,
        min_duration_s: f64,
        wait_for_gripper: bool,
        safety: bool,
    ) -> Result<MotionOutcome, HardwareError> {
        let mut motion = self.begin(trajectory, stop, min_duration_s, wait_for_gripper, safety);
        loop {
            if let Some(outcome) = self.pass(&mut motion)? {
                return Ok(outcome);
            }
        }
    }

    /// One pass through the motion loop's stages; the motion's outcome once it is over.
    fn pass(&mut self, motion: &mut Motion) -> Result<Option<MotionOutcome>, HardwareError> {
        if !self.timed(Stage::Watch, |robot| robot.watch(motion))? {
            return self.end(motion).map(Some);
        }
        let stride = self.timed(Stage::Decide, |robot| robot.decide_path(motion));
        if let Some(collision) =
            self.timed(Stage::Clearance, |r| r.collision_ahead(motion, &stride))
        {
            // The table stops the link where it strikes: the arm halts at its last clear
            // pose.
            self.stats.collision_stops += 1;
            let cause = StopCause::Protective {
                stop: ProtectiveStop::Collision { collision },
            };
            return self.protective_stop(self.detection_here(cause)).map(Some);
        }
        let fast = stride.fast;
        self.timed(Stage::Step, |robot| robot.step(motion, stride))?;
        self.timed(Stage::Sample, |robot| robot.sample(motion, fast));
        self.timed(Stage::Stop, |robot| robot.stop_when_due(motion));
        Ok(None)
    }

    /// Starts a joint move that [`SimRobot::advance`] carries on, in whatever steps of time a
    /// caller keeps (a virtual controller's cycles): the same motion `move_joints` runs to its
    /// end at once.
    pub fn start_joint_move(
        &mut self,
        target: Joints,
        settings: JointMoveSettings,
        stop: StopWhen,
    ) -> Result<(), HardwareError> {
        let trajectory = Robot::joint_path(self, target, settings)?;
        self.active = Some(self.begin(trajectory, stop, 0.0, false, true));
        Ok(())
    }

    /// Starts a straight tool move to `target`, orientation kept, for [`SimRobot::advance`]:
    /// the motion `move_linear` runs at once.
    pub fn start_linear_move(
        &mut self,
        target: Point3<f64>,
        settings: LinearMoveSettings,
        stop: StopWhen,
    ) -> Result<(), HardwareError> {
        let trajectory = Robot::linear_path(self, target, settings)?;
        self.active = Some(self.begin(trajectory, stop, 0.0, false, true));
        Ok(())
    }

    /// The started motion carried on until the simulated clock reaches `time_s` or the motion
    /// ends: its outcome then, `None` while it goes on. With no motion started, the arm holds
    /// where it is until then, as a controller's arm stands between motions.
    pub fn advance(&mut self, time_s: f64) -> Result<Option<MotionOutcome>, HardwareError> {
        let Some(mut motion) = self.active.take() else {
            if time_s > self.now() {
                self.hold_for(time_s - self.now())?;
            }
            return Ok(None);
        };
        while self.now() < time_s {
            if let Some(outcome) = self.pass(&mut motion)? {
                return Ok(Some(outcome));
            }
        }
        self.active = Some(motion);
        Ok(None)
    }

    /// Tells the fingers to open to `width_m` and returns at once: [`SimRobot::advance`]
    /// moves them with the arm, as an RG6 moves on its own while the arm does.
    pub fn start_gripper_opening(&mut self, width_m: f64) -> Result<(), HardwareError> {
        let mode = self.opening(width_m)?;
        self.start_gripper(mode);
        Ok(())
    }

    /// Tells the fingers to close with at most `force_n` each and returns at once.
    pub fn start_gripper_squeeze(&mut self, force_n: f64) -> Result<(), HardwareError> {
        let mode = self.squeeze(force_n)?;
        self.start_gripper(mode);
        Ok(())
    }

    fn start_gripper(&mut self, mode: GripperMode) {
        self.gripper.command(mode);
        self.gripper_deadline_s = self.now() + self.config.gripper_timeout_s;
    }

    /// The fingers still move toward their last command started without blocking: where
    /// they were told, or stopped on something, they are not; nor past the time a blocking
    /// command waits for them (`SimConfig::gripper_timeout_s`). While they move, every tick
    /// goes through the solver, as while a blocking command waits.
    pub fn gripper_busy(&self) -> bool {
        self.now() < self.gripper_deadline_s
            && !self.gripper.settled(self.engine.as_ref(), &self.config)
    }

    /// The started motion ends in a deceleration from here, as a controller's `stopj` does;
    /// [`SimRobot::advance`] carries it to its end.
    pub fn stop_motion(&mut self) {
        let now = self.now();
        if let Some(motion) = self.active.as_mut()
            && !motion.stopped
        {
            motion.trajectory.stop_at(now - motion.start_s);
            motion.stopped = true;
        }
    }

    /// `stage` of the motion loop, its wall time added to the stage's.
    fn timed<T>(&mut self, stage: Stage, run: impl FnOnce(&mut Self) -> T) -> T {
        let started = Instant::now();
        let result = run(self);
        self.stage_times.add(stage, started.elapsed().as_secs_f64());
        result
    }

    fn begin(
        &self,
        trajectory: Trajectory,
        stop: StopWhen,
        min_duration_s: f64,
        wait_for_gripper: bool,
        safety: bool,
    ) -> Motion {
        let start_s = self.now();
        let frames_now = self.workcell.arm.link_frames(&self.joints);
        Motion {
            detectors: Detectors::new(&stop, safety, &self.workcell),
            // Only a motion that starts clear can collide: one that starts in contact may
            // leave it.
            watch_clearance: safety && self.collision_at(&frames_now).is_none(),
            frames_now,
            trajectory,
            stop,
            start_s,
            min_duration_s,
            wait_for_gripper,
            gripper_deadline_s: start_s + self.config.gripper_timeout_s,
            detection: None,
            stop_tick: None,
            stopped: false,
        }
    }

    /// Whether the motion goes on: not at its end (nor waiting for the gripper), and the
    /// scene's time not up.
    fn watch(&self, motion: &Motion) -> Result<bool, HardwareError> {
        let elapsed = self.now() - motion.start_s;
        let motion_done = elapsed >= motion.trajectory.duration() - 1e-12
            && elapsed >= motion.min_duration_s - 1e-12;
        let gripper_done = !motion.wait_for_gripper
            || self.gripper.settled(self.engine.as_ref(), &self.config)
            || self.now() >= motion.gripper_deadline_s;
        if motion_done && gripper_done {
            return Ok(false);
        }
        if self.now() >= self.time_limit_s {
            return Err(HardwareError::TimeLimit {
                limit_s: self.time_limit_s,
            });
        }
        Ok(true)
    }

    /// Where the next stretch takes the robot: a free-space jump to the next skin sample, or
    /// one tick through the solver.
    fn decide_path(&mut self, motion: &Motion) -> Stride {
        let pending_stop = motion.stop_tick.filter(|_| !motion.stopped);
        let end_s = motion.start_s + motion.trajectory.duration().max(motion.min_duration_s);
        let object_aabbs = self.engine.object_aabbs();
        let jump = FreeJump {
            ticks: self.free_jump_ticks(pending_stop, end_s),
            start_s: motion.start_s,
            watch_clearance: motion.watch_clearance,
        };
        let far = (!motion.wait_for_gripper && !self.gripper_busy())
            .then(|| {
                self.free_space_jump(&motion.frames_now, &object_aabbs, &motion.trajectory, &jump)
            })
            .flatten();
        let fast = far.is_some();
        let ticks = if fast { jump.ticks } else { 1 };
        let (q_next, frames_next) = far.unwrap_or_else(|| {
            let t_rel = (self.ticks + ticks) as f64 * self.tick_s() - motion.start_s;
            let q_next = motion.trajectory.joints_at(t_rel);
            (q_next, self.workcell.arm.link_frames(&q_next))
        });
        Stride {
            ticks,
            fast,
            q_next,
            frames_next,
            object_aabbs,
        }
    }

    /// The part of the robot the stride would put into the table, the basket or the safety
    /// plane, when the motion watches for it.
    fn collision_ahead(&self, motion: &Motion, stride: &Stride) -> Option<Collision> {
        motion
            .watch_clearance
            .then(|| self.collision_at(&stride.frames_next))
            .flatten()
    }

    /// The robot carried through the stride: placed where it goes in free space, driven
    /// through the solver otherwise.
    fn step(&mut self, motion: &mut Motion, stride: Stride) -> Result<(), HardwareError> {
        self.ticks += stride.ticks;
        if stride.fast {
            let t_rel = self.now() - motion.start_s;
            let (linear, angular) = flange_twist(&self.workcell.arm, &motion.trajectory, t_rel);
            self.engine
                .place_robot(&stride.frames_next, &linear, &angular);
            self.stats.free_space_ticks += stride.ticks;
        } else {
            self.solver_step(
                &motion.frames_now,
                &stride.frames_next,
                &stride.object_aabbs,
            )?;
        }
        self.joints = stride.q_next;
        self.note_pose(&stride.frames_next);
        motion.frames_now = stride.frames_next;
        Ok(())
    }

    /// Every sensor sample that fell due; the first detection sets when the stop reaches
    /// the arm.
    fn sample(&mut self, motion: &mut Motion, fast: bool) {
        let flange = *motion.frames_now.flange();
        let fired = self
            .sample_sensors(
                fast,
                &flange,
                &motion.trajectory,
                motion.start_s,
                &motion.stop,
                &mut motion.detectors,
            )
            .or_else(|| self.arm_force_limit(fast, &mut motion.detectors));
        if motion.detection.is_none()
            && let Some(found) = fired
        {
            let latency_s = self.stop_latency_s(&found.cause);
            motion.stop_tick = Some(self.ticks_at_or_after(found.time_s + latency_s));
            motion.detection = Some(found);
        }
    }

    /// Once the stop command reaches the arm, the rest of the motion is its deceleration.
    fn stop_when_due(&mut self, motion: &mut Motion) {
        if let (Some(at), false) = (motion.stop_tick, motion.stopped)
            && self.ticks >= at
        {
            motion.trajectory.stop_at(self.now() - motion.start_s);
            motion.stopped = true;
        }
    }

    /// The motion's outcome; a force-limit stop holds the arm first.
    fn end(&mut self, motion: &Motion) -> Result<MotionOutcome, HardwareError> {
        let outcome = MotionOutcome {
            detection: motion.detection.clone(),
            end_time_s: self.now(),
            end_joints: self.joints,
        };
        match &outcome.detection {
            Some(d)
                if matches!(
                    d.cause,
                    StopCause::Protective {
                        stop: ProtectiveStop::ForceLimit { .. }
                    }
                ) =>
            {
                self.stats.force_limit_stops += 1;
                self.protective_stop(d.clone())
            }
            _ => Ok(outcome),
        }
    }

    /// How many ticks the next step may cover: in free space up to the next skin sample, never
    /// past a pending stop or the motion's end at `end_s`.
    fn free_jump_ticks(&self, pending_stop: Option<u64>, end_s: f64) -> u64 {
        let per_skin = self.ticks_per_skin_sample();
        let mut ticks = per_skin - self.ticks % per_skin;
        if let Some(at) = pending_stop {
            ticks = ticks.min(at.saturating_sub(self.ticks).max(1));
        }
        let end_tick = self.ticks_at_or_after(end_s);
        if end_tick > self.ticks {
            ticks = ticks.min(end_tick - self.ticks);
        }
        ticks
    }

    /// A protective stop when the last solver step pressed an arm link harder than the limit.
    fn arm_force_limit(&self, fast: bool, detectors: &mut Detectors) -> Option<Detection> {
        let safety = detectors.safety.as_mut()?;
        // In free space nothing touches the arm.
        let force_n = if fast {
            0.0
        } else {
            self.engine.arm_contact_force_n()
        };
        safety
            .arm_exceeded(force_n, self.workcell.safety.force_limit_n)
            .then(|| {
                self.detection_here(StopCause::Protective {
                    stop: ProtectiveStop::ForceLimit { force_n },
                })
            })
    }

    /// From a detection to the stop command reaching the arm.
    fn stop_latency_s(&self, cause: &StopCause) -> f64 {
        match cause {
            StopCause::Skin { .. } => self.workcell.skin.latency_s,
            StopCause::Force { .. } | StopCause::Protective { .. } => self.workcell.ft.latency_s,
        }
    }

    /// One solver step carrying the arm from `frames_now` to `frames_next`.
    fn solver_step(
        &mut self,
        frames_now: &LinkFrames,
        frames_next: &LinkFrames,
        object_aabbs: &[Aabb],
    ) -> Result<(), HardwareError> {
        let dt = self.tick_s();
        self.gripper.drive(self.engine.as_mut(), dt, &self.config);
        self.engine.drive_arm(frames_next);
        let gripper_busy = matches!(self.gripper.mode, GripperMode::Squeeze { .. })
            || !self.gripper_clear_of_objects(frames_now, frames_next, object_aabbs);
        let substeps = if gripper_busy {
            self.config.solver_substeps
        } else {
            self.config.solver_substeps_free_gripper
        };
        self.engine.step(substeps);
        self.stats.physics_steps += 1;
        match implausible_state(
            self.engine.as_ref(),
            &self.workcell.cell,
            &self.object_kinds,
        ) {
            Some(reason) => Err(HardwareError::Physics(format!(
                "{reason} at t = {:.3} s",
                self.now()
            ))),
            None => Ok(()),
        }
    }

    fn note_pose(&mut self, frames: &LinkFrames) {
        self.stats.lowest_arm_point_m = self
            .stats
            .lowest_arm_point_m
            .min(lowest_arm_point(&self.workcell.capsules, frames));
        if !self.workcell.arm.limits.contains(&self.joints) {
            self.stats.ticks_outside_joint_limits += 1;
        }
    }

    /// The gripper's three boxes with the flange at `frames`, the fingers where they are.
    fn gripper_bounds(&self, frames: &LinkFrames) -> [Aabb; 3] {
        gripper_part_bounds(
            &self.workcell.gripper,
            frames,
            self.engine.finger_openings_m(),
        )
    }

    /// The robot part that would be inside the table or the basket at `frames`.
    fn collision_at(&self, frames: &LinkFrames) -> Option<Collision> {
        let opening = self.engine.finger_openings_m();
        clearance::collision(&self.workcell, frames, opening[0].max(opening[1]))
    }

    /// The arm holds still, stopped, for the time the stop takes to clear; the motion ends
    /// with `detection`.
    fn protective_stop(&mut self, detection: Detection) -> Result<MotionOutcome, HardwareError> {
        let hold = self.standing_still()?;
        self.execute(
            hold,
            StopWhen::NEVER,
            self.workcell.safety.stop_hold_s,
            false,
            false,
        )?;
        Ok(MotionOutcome {
            detection: Some(detection),
            end_time_s: self.now(),
            end_joints: self.joints,
        })
    }

    fn detection_here(&self, cause: StopCause) -> Detection {
        let tcp =
            self.workcell.arm.flange_pose(&self.joints) * self.workcell.gripper.flange_from_tcp();
        Detection {
            cause,
            time_s: self.now(),
            joints: self.joints,
            tcp: Point3::from(tcp.translation.vector),
        }
    }

    /// Where the fast path carries the robot in one jump (`jump.ticks` on), or `None` when this
    /// stretch needs the solver. Free space: every object rests, the gripper holds still, and
    /// no arm capsule or the gripper's envelope comes within the margin of an object before
    /// the jump's end. The pads do not count: the skin is read from the geometry at its own
    /// rate on either path, and a pad touching a resting object moves nothing. The conditions
    /// that need no look ahead come first, so a solver step does not pay for the jump's pose.
    fn free_space_jump(
        &self,
        frames_now: &LinkFrames,
        object_aabbs: &[Aabb],
        trajectory: &Trajectory,
        jump: &FreeJump,
    ) -> Option<(Joints, LinkFrames)> {
        if !self.config.free_space_fast_path
            || self.settling
            || !self.engine.objects_at_rest(&self.config)
            || !self.gripper.idle(self.engine.as_ref())
            || !self.robot_clear_of_objects(frames_now, object_aabbs, 0.0)
        {
            return None;
        }
        let t_rel = (self.ticks + jump.ticks) as f64 * self.tick_s() - jump.start_s;
        let q_far = trajectory.joints_at(t_rel);
        let frames_far = self.workcell.arm.link_frames(&q_far);
        let sweep_m = Link::ALL
            .iter()
            .map(|&link| {
                let (a, b) = (frames_now.pose(link), frames_far.pose(link));
                (a.translation.vector - b.translation.vector).norm()
                    + a.rotation.angle_to(&b.rotation) * MAX_LINK_LEVER_M
            })
            .fold(0.0, f64::max);
        let clear = self.robot_clear_of_objects(frames_now, object_aabbs, sweep_m)
            && !(jump.watch_clearance && self.collision_at(&frames_far).is_some());
        clear.then_some((q_far, frames_far))
    }

    /// No arm capsule or gripper box at `frames` within the free-space margin plus `sweep_m`
    /// of any object. Looser bounds only ever meet more, so a pose that fails with no sweep
    /// fails with any.
    fn robot_clear_of_objects(
        &self,
        frames: &LinkFrames,
        object_aabbs: &[Aabb],
        sweep_m: f64,
    ) -> bool {
        let objects = loosened(object_aabbs, self.config.free_space_margin_m + sweep_m);
        let gripper = self.gripper_bounds(frames);
        objects.is_empty()
            || !(gripper_meets(&gripper, &objects)
                || capsules_meet(frames, &self.workcell.capsules, &objects))
    }

    /// The gripper's envelope cannot come within the free-space margin of any object between
    /// the two poses.
    fn gripper_clear_of_objects(
        &self,
        frames_now: &LinkFrames,
        frames_next: &LinkFrames,
        object_aabbs: &[Aabb],
    ) -> bool {
        let (a, b) = (frames_now.flange(), frames_next.flange());
        let sweep_m = (a.translation.vector - b.translation.vector).norm()
            + a.rotation.angle_to(&b.rotation) * self.workcell.gripper.finger_centre_z_m;
        let objects = loosened(object_aabbs, self.config.free_space_margin_m + sweep_m);
        !gripper_meets(&self.gripper_bounds(frames_now), &objects)
    }

    /// Takes every sensor sample that fell due by now; returns what fired, if anything.
    fn sample_sensors(
        &mut self,
        fast: bool,
        flange: &Pose,
        trajectory: &Trajectory,
        start_s: f64,
        stop: &StopWhen,
        detectors: &mut Detectors,
    ) -> Option<Detection> {
        let mut fired = None;
        let now = self.now();
        let gripper_mass = self.workcell.gripper.total_mass_kg();
        // The weld's load, held over the samples of this step: from the solver, or, when no
        // solver step carried the gripper, its weight and inertia at the step's end.
        let com_lever = flange.rotation * Vector3::new(0.0, 0.0, self.rg6_com_from_flange_m());
        let gravity_torque = com_lever.cross(&(gripper_mass * GRAVITY_M_S2));
        let (force, torque) = if fast {
            let accel = flange_accel(&self.workcell.arm, trajectory, now - start_s, flange);
            let load = gripper_mass * (accel - GRAVITY_M_S2);
            (load, com_lever.cross(&load))
        } else {
            self.engine.weld_wrench_on_gripper()
        };
        // The robot's safety watches the true load (a UR estimates it from its joint
        // currents), not the wrist sensor with its noise, drift and range.
        let true_tool_load_n = -force - gripper_mass * GRAVITY_M_S2;
        loop {
            let t_sample = self.ft_samples_taken as f64 / self.workcell.ft.rate_hz;
            if t_sample > now + 1e-12 {
                break;
            }
            self.ft_samples_taken += 1;
            let reading = self.ft.sample(t_sample, force, torque, gravity_torque);
            self.stats.ft_samples += 1;
            if let Some(tap) = self.tap.as_mut() {
                tap.wrench_sample(&reading);
            }
            if fired.is_none()
                && let Some(safety) = detectors.safety.as_mut()
                && let Some(mean) = safety.tool_exceeded(true_tool_load_n)
            {
                let stop = ProtectiveStop::ForceLimit {
                    force_n: mean.norm(),
                };
                fired = Some(self.detection_at(
                    StopCause::Protective { stop },
                    t_sample,
                    trajectory,
                    start_s,
                ));
            }
            if fired.is_none()
                && let Some(detector) = detectors.asked.as_mut()
                && let Some(mean) = detector.push(reading.force_n)
            {
                fired = Some(self.detection_at(
                    StopCause::Force {
                        force_n: [mean.x, mean.y, mean.z],
                    },
                    t_sample,
                    trajectory,
                    start_s,
                ));
            }
        }
        if self.ticks.is_multiple_of(self.ticks_per_skin_sample()) {
            let frames = self.workcell.arm.link_frames(&self.joints);
            let reading = self.skin.sample(now, &frames, self.engine.as_ref());
            self.stats.skin_samples += 1;
            self.tap_skin_sample(&reading);
            if stop.skin_touch && fired.is_none() {
                let pads: Vec<usize> = reading
                    .touched_pads()
                    .into_iter()
                    .filter(|&p| stop.include_gripper_pad || p != GRIPPER_PAD)
                    .collect();
                if !pads.is_empty() {
                    fired =
                        Some(self.detection_at(StopCause::Skin { pads }, now, trajectory, start_s));
                }
            }
        }
        fired
    }

    fn tap_skin_sample(&mut self, reading: &SkinReading) {
        let Some(mut tap) = self.tap.take() else {
            return;
        };
        let objects = self.objects();
        tap.skin_sample(
            reading,
            &CellState {
                time_s: reading.time_s,
                joints: self.joints,
                finger_openings_m: self.engine.finger_openings_m(),
                objects: &objects,
            },
        );
        self.tap = Some(tap);
    }

    fn detection_at(
        &self,
        cause: StopCause,
        time_s: f64,
        trajectory: &Trajectory,
        start_s: f64,
    ) -> Detection {
        let joints = trajectory.joints_at(time_s - start_s);
        let tcp = self.workcell.arm.flange_pose(&joints) * self.workcell.gripper.flange_from_tcp();
        Detection {
            cause,
            time_s,
            joints,
            tcp: Point3::from(tcp.translation.vector),
        }
    }

    fn rg6_com_from_flange_m(&self) -> f64 {
        (self.workcell.gripper.body_mass_kg * self.workcell.gripper.body_centre_z_m
            + 2.0 * self.workcell.gripper.finger_mass_kg * self.workcell.gripper.finger_centre_z_m)
            / self.workcell.gripper.total_mass_kg()
    }

    fn gripper_state(&self) -> GripperState {
        let openings = self.engine.finger_openings_m();
        let width_m = openings[0] + openings[1];
        let touching = self.engine.fingers_touch_object();
        GripperState {
            width_m,
            grip_detected: matches!(self.gripper.mode, GripperMode::Squeeze { .. })
                && width_m > self.config.closed_width_m
                && touching.iter().all(|t| *t),
        }
    }

    fn opening(&self, width_m: f64) -> Result<GripperMode, HardwareError> {
        if !(0.0..=self.workcell.gripper.max_opening_m).contains(&width_m) {
            return Err(HardwareError::InvalidCommand(format!(
                "gripper width {width_m} m outside 0..{} m",
                self.workcell.gripper.max_opening_m
            )));
        }
        Ok(GripperMode::Position {
            opening_m: width_m / 2.0,
        })
    }

    fn squeeze(&self, force_n: f64) -> Result<GripperMode, HardwareError> {
        if !(force_n > 0.0 && force_n <= self.workcell.gripper.max_force_n) {
            return Err(HardwareError::InvalidCommand(format!(
                "grip force {force_n} N outside 0..{} N",
                self.workcell.gripper.max_force_n
            )));
        }
        Ok(GripperMode::Squeeze { force_n })
    }

    fn run_gripper(&mut self, mode: GripperMode) -> Result<GripperState, HardwareError> {
        self.gripper.command(mode);
        let hold = self.standing_still()?;
        self.execute(hold, StopWhen::NEVER, 0.0, true, true)?;
        Ok(self.gripper_state())
    }
}

fn loosened(aabbs: &[Aabb], margin_m: f64) -> Vec<Aabb> {
    aabbs.iter().map(|a| a.loosened(margin_m as f32)).collect()
}

/// One look ahead of the fast path: how far, from which motion start, and whether the
/// motion watches the table's clearance.
struct FreeJump {
    ticks: u64,
    start_s: f64,
    watch_clearance: bool,
}

/// One motion in progress: what it follows and watches, and what it has met.
struct Motion {
    trajectory: Trajectory,
    stop: StopWhen,
    start_s: f64,
    min_duration_s: f64,
    wait_for_gripper: bool,
    gripper_deadline_s: f64,
    detectors: Detectors,
    watch_clearance: bool,
    frames_now: LinkFrames,
    detection: Option<Detection>,
    /// The tick the stop command reaches the arm, once something fired.
    stop_tick: Option<u64>,
    stopped: bool,
}

/// Where the next stretch of a motion goes: `ticks` on, by the fast path or the solver.
struct Stride {
    ticks: u64,
    fast: bool,
    q_next: Joints,
    frames_next: LinkFrames,
    object_aabbs: Vec<Aabb>,
}

/// The stages of the motion loop ([`SimRobot::execute`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Stage {
    Watch,
    Decide,
    Clearance,
    Step,
    Sample,
    Stop,
}

/// Wall time spent in each stage of the motion loop, and how often each ran: the
/// simulator's profile (`blindgrasp bench --json`). Nothing simulated depends on it.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize)]
pub struct StageTimes {
    pub watch_s: f64,
    pub decide_s: f64,
    pub clearance_s: f64,
    pub step_s: f64,
    pub sample_s: f64,
    pub stop_s: f64,
    /// Passes through the loop.
    pub passes: u64,
}

impl StageTimes {
    fn add(&mut self, stage: Stage, seconds: f64) {
        let slot = match stage {
            Stage::Watch => {
                self.passes += 1;
                &mut self.watch_s
            }
            Stage::Decide => &mut self.decide_s,
            Stage::Clearance => &mut self.clearance_s,
            Stage::Step => &mut self.step_s,
            Stage::Sample => &mut self.sample_s,
            Stage::Stop => &mut self.stop_s,
        };
        *slot += seconds;
    }
}

fn gripper_meets(parts: &[Aabb], objects: &[Aabb]) -> bool {
    parts
        .iter()
        .any(|p| objects.iter().any(|o| p.intersects(o)))
}

/// The force detectors of one motion: the one the motion asked for, and the safety limit.
struct Detectors {
    asked: Option<ForceDetector>,
    safety: Option<SafetyLimit>,
}

/// The protective stop's force limit on the tool (its true load, filtered like the wrist's
/// force) and on the arm. Each trips only once the
/// force has been below the limit during the motion, so that the arm can always move off
/// whatever it was stopped against (as a UR is jogged out of a protective stop).
struct SafetyLimit {
    tool: ForceDetector,
    tool_armed: bool,
    arm_armed: bool,
}

impl Detectors {
    fn new(stop: &StopWhen, safety: bool, workcell: &Workcell) -> Self {
        let window = workcell.ft.filter_window_samples;
        let asked_window = stop.force_window_samples.unwrap_or(window);
        Detectors {
            asked: stop
                .force_above_n
                .map(|threshold| ForceDetector::new(asked_window, threshold, stop.force_along)),
            safety: safety.then(|| SafetyLimit {
                tool: ForceDetector::new(window, workcell.safety.force_limit_n, None),
                tool_armed: false,
                arm_armed: false,
            }),
        }
    }
}

impl SafetyLimit {
    /// The tool's filtered force, if it is over the limit and the limit is armed.
    fn tool_exceeded(&mut self, force_n: Vector3<f64>) -> Option<Vector3<f64>> {
        let over = self.tool.push(force_n);
        if self.tool.is_full() && over.is_none() {
            self.tool_armed = true;
        }
        over.filter(|_| self.tool_armed)
    }

    fn arm_exceeded(&mut self, force_n: f64, limit_n: f64) -> bool {
        if force_n <= limit_n {
            self.arm_armed = true;
        }
        self.arm_armed && force_n > limit_n
    }
}

/// Linear and angular velocity of the flange at `t`, by differentiating the trajectory.
fn flange_twist(arm: &Ur10e, trajectory: &Trajectory, t: f64) -> (Vector3<f64>, Vector3<f64>) {
    let h = 1e-3;
    let before = arm.flange_pose(&trajectory.joints_at((t - h).max(0.0)));
    let after = arm.flange_pose(&trajectory.joints_at(t + h));
    let span = t + h - (t - h).max(0.0);
    let linear = (after.translation.vector - before.translation.vector) / span;
    let angular = (after.rotation * before.rotation.inverse()).scaled_axis() / span;
    (linear, angular)
}

/// Linear acceleration of the flange at `t`, where it is at `flange_at_t`.
fn flange_accel(arm: &Ur10e, trajectory: &Trajectory, t: f64, flange_at_t: &Pose) -> Vector3<f64> {
    let h = 2e-3;
    if t < h {
        return Vector3::zeros();
    }
    let p = |time: f64| {
        arm.flange_pose(&trajectory.joints_at(time))
            .translation
            .vector
    };
    (p(t + h) - 2.0 * flange_at_t.translation.vector + p(t - h)) / (h * h)
}

impl Robot for SimRobot {
    fn workcell(&self) -> &Workcell {
        &self.workcell
    }

    fn time_s(&self) -> f64 {
        self.now()
    }

    fn joints(&self) -> Joints {
        self.joints
    }

    fn move_joints(
        &mut self,
        target: Joints,
        settings: JointMoveSettings,
        stop: StopWhen,
    ) -> Result<MotionOutcome, HardwareError> {
        let trajectory = Robot::joint_path(self, target, settings)?;
        self.execute(trajectory, stop, 0.0, false, true)
    }

    fn move_linear(
        &mut self,
        target: Point3<f64>,
        settings: LinearMoveSettings,
        stop: StopWhen,
    ) -> Result<MotionOutcome, HardwareError> {
        let trajectory = Robot::linear_path(self, target, settings)?;
        self.execute(trajectory, stop, 0.0, false, true)
    }

    fn wait(&mut self, duration_s: f64) -> Result<(), HardwareError> {
        if !(duration_s.is_finite() && duration_s >= 0.0) {
            return Err(HardwareError::InvalidCommand(format!(
                "wait of {duration_s} s"
            )));
        }
        self.hold_for(duration_s)
    }

    fn skin(&self) -> SkinReading {
        self.skin.latest()
    }

    fn wrench(&self) -> Wrench {
        self.ft.latest()
    }

    fn open_gripper(&mut self, width_m: f64) -> Result<GripperState, HardwareError> {
        let mode = self.opening(width_m)?;
        self.run_gripper(mode)
    }

    fn close_gripper(&mut self, force_n: f64) -> Result<GripperState, HardwareError> {
        let mode = self.squeeze(force_n)?;
        self.run_gripper(mode)
    }

    fn gripper(&self) -> GripperState {
        self.gripper_state()
    }
}

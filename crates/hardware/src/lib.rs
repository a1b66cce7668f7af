//! The robot as the method sees it: one trait, [`Robot`], and the value types it speaks.
//!
//! Motions are blocking from the caller's side; the backend advances time (simulated time in
//! the simulator, the wall clock on a real arm). A motion can be asked to stop when a skin pad
//! fires or when the wrist force rises above a threshold; it then decelerates within the
//! arm's limits, so it ends a little past the point of detection, as a real arm does.

pub mod detect;
#[cfg(feature = "fake")]
pub mod fake;
pub mod tap;

use nalgebra::{Point3, Vector3};
use serde::Serialize;

pub use blindgrasp_model::clearance::{Collision, Obstacle, RobotPart};
pub use blindgrasp_model::skin::{GRIPPER_PAD, PAD_COUNT};
pub use blindgrasp_model::trajectory::{
    JointMoveSettings, LinearMoveSettings, PlanError, Trajectory,
};
pub use blindgrasp_model::{Joints, Pose};

use blindgrasp_model::gripper::Rg6;
use blindgrasp_model::ur10e::Ur10e;
pub use blindgrasp_model::workcell::Workcell;

/// One pad's reading: its value (pressure rise, arbitrary units) and the touch detector's
/// verdict. `value` is `None` when the reading was lost (dropout).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PadReading {
    pub value: Option<f64>,
    pub touched: bool,
}

impl PadReading {
    /// A reading that did not come (a dropout, a NaN on the topic).
    pub const LOST: PadReading = PadReading {
        value: None,
        touched: false,
    };

    /// `value` judged by the touch rule every backend shares: a touch above `threshold`.
    pub fn judged(value: f64, threshold: f64) -> PadReading {
        PadReading {
            value: Some(value),
            touched: value > threshold,
        }
    }

    /// The value as the skin's topic carries it: an f32, NaN for a lost reading.
    pub fn pressure(&self) -> f32 {
        self.value.map_or(f32::NAN, |v| v as f32)
    }
}

/// All pads at one sample time.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SkinReading {
    pub time_s: f64,
    pub pads: [PadReading; PAD_COUNT],
}

impl SkinReading {
    /// Indices of the pads whose detector fired.
    pub fn touched_pads(&self) -> Vec<usize> {
        (0..PAD_COUNT).filter(|&i| self.pads[i].touched).collect()
    }
}

/// Wrist force and torque, gravity-compensated for the gripper, in the world frame.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Wrench {
    pub time_s: f64,
    pub force_n: Vector3<f64>,
    pub torque_nm: Vector3<f64>,
}

/// What the gripper reports.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct GripperState {
    /// Distance between the inner finger faces.
    pub width_m: f64,
    /// The fingers stopped on something before closing fully (the RG6's status bit; in the
    /// simulator, the paper's "finger contact" criterion).
    pub grip_detected: bool,
}

/// When a motion should stop early.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct StopWhen {
    /// Any skin pad's detector fires (the gripper channel included when `include_gripper_pad`).
    pub skin_touch: bool,
    pub include_gripper_pad: bool,
    /// The low-passed wrist force exceeds this, N: its magnitude, or its component along
    /// `force_along` when given.
    pub force_above_n: Option<f64>,
    /// Unit vector to measure the force along; for a sweep, against the motion, so the
    /// detector sees the object's resistance and not the noise of the other axes.
    pub force_along: Option<Vector3<f64>>,
    /// Samples the force's mean runs over; `None`: the sensor's own filter
    /// (`Workcell::ft.filter_window_samples`). A longer mean is quieter and later.
    pub force_window_samples: Option<usize>,
}

impl StopWhen {
    pub const NEVER: StopWhen = StopWhen {
        skin_touch: false,
        include_gripper_pad: false,
        force_above_n: None,
        force_along: None,
        force_window_samples: None,
    };
    pub fn skin() -> StopWhen {
        StopWhen {
            skin_touch: true,
            ..StopWhen::NEVER
        }
    }
    pub fn force_above(threshold_n: f64) -> StopWhen {
        StopWhen {
            force_above_n: Some(threshold_n),
            ..StopWhen::NEVER
        }
    }
    /// Stop when the force against `motion_direction` exceeds `threshold_n`.
    pub fn force_against(motion_direction: Vector3<f64>, threshold_n: f64) -> StopWhen {
        StopWhen {
            force_above_n: Some(threshold_n),
            force_along: motion_direction.try_normalize(1e-12).map(|d| -d),
            ..StopWhen::NEVER
        }
    }
    /// The same stop with the force's mean over `samples` samples.
    pub fn with_force_window(self, samples: Option<usize>) -> StopWhen {
        StopWhen {
            force_window_samples: samples.or(self.force_window_samples),
            ..self
        }
    }
}

/// What made a motion stop.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum StopCause {
    /// A pad the motion watched fired.
    Skin { pads: Vec<usize> },
    /// The wrist force the motion watched rose above its threshold.
    Force { force_n: [f64; 3] },
    /// The robot's own safety stopped it, whatever the motion watched.
    Protective { stop: ProtectiveStop },
}

/// Why the robot protective-stopped. On the real UR10e each is a protective stop: the arm
/// brakes, the controller refuses motion until the stop is unlocked (from the pendant or the
/// dashboard server), and the program decides what to do next. The simulator holds the arm for
/// `Workcell::safety.stop_hold_s` and then accepts motions again.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum ProtectiveStop {
    /// A robot part met the table or the basket. On the real cell, a crash: the joint torques
    /// exceed their model and the arm stops where it struck. The arm stops at its last pose
    /// clear of them.
    Collision { collision: Collision },
    /// The force on the tool or on the arm exceeded the safety limit (UR10e default: 150 N).
    ForceLimit { force_n: f64 },
}

/// A detection: what fired, when, and where the arm was at that moment.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Detection {
    pub cause: StopCause,
    /// Time of the sensor sample that fired.
    pub time_s: f64,
    pub joints: Joints,
    /// Tool centre point at the sample time.
    pub tcp: Point3<f64>,
}

/// How a motion ended.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MotionOutcome {
    /// `None`: the motion reached its target.
    pub detection: Option<Detection>,
    pub end_time_s: f64,
    pub end_joints: Joints,
}

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum HardwareError {
    #[error("motion not possible: {0}")]
    Plan(#[from] PlanError),
    #[error("time limit of {limit_s} s reached")]
    TimeLimit { limit_s: f64 },
    #[error("physics failed: {0}")]
    Physics(String),
    #[error("invalid command: {0}")]
    InvalidCommand(String),
    /// A real cell's link went quiet or closed.
    #[error("the link to the controller is lost: {0}")]
    LinkLost(String),
    /// A real cell's controller would not do what it was asked.
    #[error("the controller refused: {0}")]
    Refused(String),
}

/// A UR10e with skin, wrist F/T sensor and RG6 gripper.
pub trait Robot {
    /// The workcell this robot stands in: arm, gripper, pads, table, sensors.
    fn workcell(&self) -> &Workcell;
    /// The arm's kinematics and limits.
    fn arm(&self) -> &Ur10e {
        &self.workcell().arm
    }
    fn gripper_model(&self) -> &Rg6 {
        &self.workcell().gripper
    }
    /// Current time, s.
    fn time_s(&self) -> f64;
    fn joints(&self) -> Joints;

    /// Joint-space move to `target`.
    fn move_joints(
        &mut self,
        target: Joints,
        settings: JointMoveSettings,
        stop: StopWhen,
    ) -> Result<MotionOutcome, HardwareError>;

    /// Straight tool-centre-point move to `target`, orientation unchanged.
    fn move_linear(
        &mut self,
        target: Point3<f64>,
        settings: LinearMoveSettings,
        stop: StopWhen,
    ) -> Result<MotionOutcome, HardwareError>;

    /// Let time pass with the arm holding still.
    fn wait(&mut self, duration_s: f64) -> Result<(), HardwareError>;

    /// The latest skin sample.
    fn skin(&self) -> SkinReading;
    /// The latest wrist sample.
    fn wrench(&self) -> Wrench;

    /// Open to `width_m` between the finger faces; blocks until there.
    fn open_gripper(&mut self, width_m: f64) -> Result<GripperState, HardwareError>;
    /// Close with at most `force_n` per finger; blocks until the fingers stop.
    fn close_gripper(&mut self, force_n: f64) -> Result<GripperState, HardwareError>;
    fn gripper(&self) -> GripperState;

    /// The joint move from where the arm is to `target`, as the model plans it: every
    /// backend's check before it moves.
    fn joint_path(
        &self,
        target: Joints,
        settings: JointMoveSettings,
    ) -> Result<Trajectory, PlanError> {
        Trajectory::joint_move(self.arm(), self.joints(), target, settings)
    }

    /// The tool centre's straight line from where it is to `target`, orientation kept.
    fn linear_path(
        &self,
        target: Point3<f64>,
        settings: LinearMoveSettings,
    ) -> Result<Trajectory, PlanError> {
        let flange_from_tcp = self.gripper_model().flange_from_tcp();
        Trajectory::linear_move(
            self.arm(),
            self.joints(),
            &flange_from_tcp,
            target,
            settings,
        )
    }

    /// Tool centre point pose at the current joints.
    fn tcp_pose(&self) -> Pose {
        self.arm().flange_pose(&self.joints()) * self.gripper_model().flange_from_tcp()
    }
}

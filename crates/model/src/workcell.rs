//! The workcell as one immutable description, built once and passed to everything that needs
//! it — the simulator, scene validation, the method (through `hardware::Robot`) and the
//! pictures — as MuJoCo separates its model from its data. What changes during a run lives in
//! the simulator; what differs between runs (sensor noise and faults) in the scene.

use crate::geometry::{Cell, LinkCapsule, arm_capsules};
use crate::gripper::Rg6;
use crate::skin::{PadBox, arm_pads};
use crate::ur10e::Ur10e;

/// The lab's UR10e with AIRSKIN, wrist F/T sensor and RG6 over its table (`docs/workcell.md`).
#[derive(Debug, Clone, PartialEq)]
pub struct Workcell {
    pub arm: Ur10e,
    pub gripper: Rg6,
    /// The ten arm pads (pyUR's layout); the gripper's channel is the gripper's surface.
    pub pads: [PadBox; 10],
    /// The arm's collision capsules, inside its pads.
    pub capsules: [LinkCapsule; 9],
    /// Table, basket, floor, fence and the safety plane.
    pub cell: Cell,
    pub skin: SkinSensor,
    pub ft: FtSensor,
    pub safety: Safety,
}

/// The AIRSKIN pads as read through the lab's controller.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SkinSensor {
    /// The paper reads the pads at 30 Hz.
    pub rate_hz: f64,
    /// From a pad's sample to the stop command reaching the arm: one controller cycle plus ROS
    /// transport. Not public; 20 ms.
    pub latency_s: f64,
    /// Pad value per metre of compression of the air cushion (pyUR's 10⁴ per metre).
    pub gain_per_m: f64,
    /// A pad's detector fires above this value: 2 mm of compression, 20× the default noise.
    /// The paper's thresholds are not public.
    pub touch_threshold: f64,
    /// The gripper channel reads contact within this band of the gripper's surface.
    pub gripper_band_m: f64,
}

/// The UR10e's built-in wrist force/torque sensor, at the flange.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FtSensor {
    /// UR samples it at 500 Hz.
    pub rate_hz: f64,
    /// From a sample to the stop command: the UR controller runs at 500 Hz; one cycle.
    pub latency_s: f64,
    /// Samples the controller's force detector averages (`hardware::detect::ForceDetector`).
    pub filter_window_samples: usize,
    /// The datasheet's force range: readings saturate here when the scene asks for it.
    pub range_n: f64,
    /// The datasheet's torque precision, taken as one standard deviation of the torque's noise
    /// wherever the force is noisy.
    pub torque_precision_nm: f64,
}

/// The robot's own safety configuration.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Safety {
    /// Protective stop above this force on the tool (the wrist's filtered force) or on any arm
    /// link: the UR10e's default safety configuration, 150 N.
    pub force_limit_n: f64,
    /// How long a protective stop holds the arm before motions are accepted again: braking,
    /// the program noticing, and the unlock call. Not public; 2 s.
    pub stop_hold_s: f64,
}

impl Default for Workcell {
    fn default() -> Self {
        Workcell {
            arm: Ur10e::default(),
            gripper: Rg6::default(),
            pads: arm_pads(),
            capsules: arm_capsules(),
            cell: Cell::default(),
            skin: SkinSensor {
                rate_hz: 30.0,
                latency_s: 0.02,
                gain_per_m: 1.0e4,
                touch_threshold: 20.0,
                gripper_band_m: 0.002,
            },
            ft: FtSensor {
                rate_hz: 500.0,
                latency_s: 0.002,
                filter_window_samples: 25,
                range_n: 100.0,
                torque_precision_nm: 0.2,
            },
            safety: Safety {
                force_limit_n: 150.0,
                stop_hold_s: 2.0,
            },
        }
    }
}

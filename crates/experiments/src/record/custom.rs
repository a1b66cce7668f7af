//! Our own message schemas (protobuf, from Foxglove's derive: schema `skin.Skin` and
//! `wrench.Wrench`). Their topics carry the version (`/skin/v1`, `/wrench/v1`): a changed
//! field list is a new topic, so old recordings stay readable.

use foxglove::messages::{Timestamp, Vector3};

/// Every AIRSKIN pad at one sample: 0–9 on the arm (pyUR's channels), 10 the gripper.
#[derive(Debug, Clone, foxglove::Encode)]
pub struct Skin {
    pub timestamp: Timestamp,
    /// Pressure rise per pad, arbitrary units; NaN where the reading was lost.
    pub value: Vec<f64>,
    pub lost: Vec<bool>,
    /// The pad's touch detector fired.
    pub touched: Vec<bool>,
    pub touch_threshold: f64,
}

/// The wrist force/torque sensor as the method reads it: gravity-compensated for the
/// gripper, in `base_link` axes.
#[derive(Debug, Clone, foxglove::Encode)]
pub struct Wrench {
    pub timestamp: Timestamp,
    pub frame_id: String,
    pub force_n: Vector3,
    pub torque_nm: Vector3,
}

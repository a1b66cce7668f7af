//! The simulated workcell: a UR10e with AIRSKIN pads, a wrist F/T sensor and an RG6 gripper
//! over a table with YCB objects, on rapier3d or (with the `mujoco` feature) MuJoCo. It
//! implements `blindgrasp_hardware::Robot`; nothing of either engine leaves this crate.

pub mod bench;
mod config;
mod convert;
mod ft;
mod gripper;
#[cfg(feature = "mujoco")]
mod mujoco;
mod noise;
mod physics;
mod rapier;
mod robot;
mod skin;

pub use config::{Engine, SimConfig};
pub use robot::{SimRobot, SimStats, StageTimes};

//! The simulated workcell: a UR10e with AIRSKIN pads, a wrist F/T sensor and an RG6 gripper
//! over a table with YCB objects, on rapier3d. It implements `blindgrasp_hardware::Robot`;
//! nothing of the engine leaves this crate.

pub mod bench;
mod config;
mod convert;
mod engine;
mod ft;
mod gripper;
mod noise;
mod robot;
mod skin;

pub use config::SimConfig;
pub use robot::{SimRobot, SimStats, StageTimes};

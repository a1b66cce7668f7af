//! A window onto the simulated cell as time passes, for recordings: every sensor sample as the
//! method could read it, and the cell's true state beside each skin sample. Nothing of the
//! engine crosses it; a tap only watches, so a run is the same with or without one.

use blindgrasp_hardware::{SkinReading, Wrench};
use blindgrasp_model::Joints;

use crate::robot::ObjectTruth;

/// The truth at one skin sample.
#[derive(Debug, Clone, Copy)]
pub struct CellState<'a> {
    pub time_s: f64,
    /// The commanded joints (the arm's links are placed along them).
    pub joints: Joints,
    /// Each finger's inner face from the gripper's centre plane, m (+y finger first).
    pub finger_openings_m: [f64; 2],
    pub objects: &'a [ObjectTruth],
}

/// Receives the samples in time order.
pub trait Tap: Send {
    /// Every skin sample (the pads' rate), with the cell's true state then.
    fn skin_sample(&mut self, reading: &SkinReading, state: &CellState);
    /// Every wrist force/torque sample (the sensor's rate).
    fn wrench_sample(&mut self, reading: &Wrench);
}

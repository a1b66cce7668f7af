//! A window onto a cell as time passes, for recordings: every sensor sample as the method
//! could read it, and the cell's state beside each skin sample. A simulator adds the truth of
//! its objects; a real cell knows none. A tap only watches, so a run is the same with or
//! without one.

use blindgrasp_model::objects::ObjectKind;
use blindgrasp_model::{Joints, Pose};

use crate::{SkinReading, Wrench};

/// Where an object is, as only a simulator knows it.
#[derive(Debug, Clone, PartialEq)]
pub struct ObjectTruth {
    pub kind: ObjectKind,
    pub pose: Pose,
    pub in_basket: bool,
    /// Fallen off the table, and not into the basket: on the floor (or on its way there).
    pub off_table: bool,
    /// Tilt of the object's up axis from vertical, rad.
    pub tilt_rad: f64,
}

/// The cell at one skin sample.
#[derive(Debug, Clone, Copy)]
pub struct CellState<'a> {
    pub time_s: f64,
    /// The arm's joints then (a simulator's commanded ones, a controller's measured ones).
    pub joints: Joints,
    /// Each finger's inner face from the gripper's centre plane, m (+y finger first).
    pub finger_openings_m: [f64; 2],
    /// The objects' truth: empty where nobody knows it (a real cell).
    pub objects: &'a [ObjectTruth],
}

/// Receives the samples in time order.
pub trait Tap: Send {
    /// Every skin sample (the pads' rate), with the cell's state then.
    fn skin_sample(&mut self, reading: &SkinReading, state: &CellState);
    /// Every wrist force/torque sample (the sensor's rate).
    fn wrench_sample(&mut self, reading: &Wrench);
}

/// Two taps fed the same samples (a recording and a log beside it).
impl<A: Tap, B: Tap> Tap for (A, B) {
    fn skin_sample(&mut self, reading: &SkinReading, state: &CellState) {
        self.0.skin_sample(reading, state);
        self.1.skin_sample(reading, state);
    }
    fn wrench_sample(&mut self, reading: &Wrench) {
        self.0.wrench_sample(reading);
        self.1.wrench_sample(reading);
    }
}

impl<T: Tap + ?Sized> Tap for Box<T> {
    fn skin_sample(&mut self, reading: &SkinReading, state: &CellState) {
        (**self).skin_sample(reading, state);
    }
    fn wrench_sample(&mut self, reading: &Wrench) {
        (**self).wrench_sample(reading);
    }
}

/// A tap shared with whoever reads it after the run (the robot keeps its own handle).
impl<T: Tap> Tap for std::sync::Arc<std::sync::Mutex<T>> {
    fn skin_sample(&mut self, reading: &SkinReading, state: &CellState) {
        let mut tap = self.lock().unwrap_or_else(|poisoned| poisoned.into_inner());
        tap.skin_sample(reading, state);
    }
    fn wrench_sample(&mut self, reading: &Wrench) {
        let mut tap = self.lock().unwrap_or_else(|poisoned| poisoned.into_inner());
        tap.wrench_sample(reading);
    }
}

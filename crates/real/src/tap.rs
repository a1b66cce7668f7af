//! A recording's tap on a real cell: every wrist sample as the controller streams it (500 Hz,
//! in the RTDE reader's thread) and every skin sample as it arrives (in the skin's thread),
//! each with the cell's state as the host last heard it. The cell knows no object's truth, so
//! a recording of it shows the table and basket, not what lies on them.

use std::sync::{Arc, Mutex};

use blindgrasp_hardware::tap::{CellState, Tap};
use blindgrasp_hardware::{PAD_COUNT, PadReading, SkinReading, Wrench};
use blindgrasp_model::Joints;
use nalgebra::Vector3;

use crate::frames::vector_from_controller;
use crate::rtde::{Recipe, Value};
use crate::rtde_client::Sample;

/// What the host last heard of the cell, and where it goes.
pub struct Tapped {
    tap: Box<dyn Tap>,
    /// Ended: later samples go nowhere.
    ended: bool,
    time_s: f64,
    joints: Joints,
    finger_openings_m: [f64; 2],
}

pub type SharedTap = Arc<Mutex<Tapped>>;

impl Tapped {
    pub fn shared(tap: Box<dyn Tap>, joints: Joints, gripper_width_m: f64) -> SharedTap {
        let mut tapped = Tapped {
            tap,
            ended: false,
            time_s: f64::NAN,
            joints,
            finger_openings_m: [0.0; 2],
        };
        tapped.gripper_width(gripper_width_m);
        Arc::new(Mutex::new(tapped))
    }

    /// The RG6 moves its fingers symmetrically.
    pub fn gripper_width(&mut self, width_m: f64) {
        self.finger_openings_m = [width_m / 2.0; 2];
    }

    /// No sample goes to the tap from now on.
    pub fn end(&mut self) {
        self.ended = true;
    }

    /// A controller sample of `recipe`: the wrist's wrench to the tap, its time and joints kept.
    pub fn controller_sample(&mut self, recipe: &Recipe, sample: &Sample) {
        if self.ended {
            return;
        }
        self.time_s = sample.time_s;
        if let Some(Value::Vector6d(q)) = recipe.value(sample, "actual_q") {
            self.joints = Joints(q);
        }
        let wrench = wrench_of(recipe, sample);
        self.tap.wrench_sample(&wrench);
    }

    /// A skin sample's `pressures`, judged with `threshold`, at the controller's newest time.
    pub fn skin_sample(&mut self, pressures: &[f32], threshold: f64) {
        if self.ended || self.time_s.is_nan() {
            return;
        }
        let reading = skin_reading(pressures, threshold, self.time_s);
        let state = CellState {
            time_s: self.time_s,
            joints: self.joints,
            finger_openings_m: self.finger_openings_m,
            objects: &[],
        };
        self.tap.skin_sample(&reading, &state);
    }
}

/// The wrist's wrench of a sample, in the base frame; zero when the sample lacks it.
pub fn wrench_of(recipe: &Recipe, sample: &Sample) -> Wrench {
    let Some(Value::Vector6d([fx, fy, fz, tx, ty, tz])) = recipe.value(sample, "actual_TCP_force")
    else {
        return Wrench {
            time_s: sample.time_s,
            force_n: Vector3::zeros(),
            torque_nm: Vector3::zeros(),
        };
    };
    Wrench {
        time_s: sample.time_s,
        force_n: vector_from_controller([fx, fy, fz]),
        torque_nm: vector_from_controller([tx, ty, tz]),
    }
}

/// The pads' values and the touch rule's verdict on them (a value above `threshold`); a NaN
/// (or a missing pad) is a lost reading.
pub fn skin_reading(pressures: &[f32], threshold: f64, time_s: f64) -> SkinReading {
    let mut pads = [PadReading::LOST; PAD_COUNT];
    for (pad, pressure) in pads.iter_mut().zip(pressures) {
        let value = f64::from(*pressure);
        if value.is_finite() {
            *pad = PadReading::judged(value, threshold);
        }
    }
    SkinReading { time_s, pads }
}

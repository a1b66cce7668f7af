//! The touch-only method, against the `hardware::Robot` trait only: the same code can drive
//! the simulator or a real arm.
//!
//! - [`Strategy::Paper`]: whole-body rough scan with the skin, precise localization with the
//!   wrist force sensor (Algorithm 1), lateral grasp with retries, placing in the basket.
//! - [`Strategy::Baseline`]: no skin; the whole table is swept with the force sensor.

mod baseline;
pub mod config;
pub mod events;
pub mod geometry;
mod grasp;
mod localize;
mod scan;
mod session;

use serde::Serialize;

use blindgrasp_hardware::{HardwareError, Robot};

pub use config::MethodConfig;
pub use events::{Event, Observer, Phase, TimedEvent};

use session::Session;

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Strategy {
    Paper,
    Baseline,
}

/// How a run ended.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum RunEnd {
    /// The scan reached its end.
    Completed,
    /// The scene's time limit came first.
    TimeLimit,
    /// The robot failed (physics, or a motion the method did not expect to be impossible).
    Failed { reason: String },
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RunLog {
    pub end: RunEnd,
    pub timeline: Vec<TimedEvent>,
}

/// Clears the table with `strategy`.
pub fn run<R: Robot, O: Observer<R>>(
    robot: &mut R,
    strategy: Strategy,
    config: &MethodConfig,
    observer: &mut O,
) -> RunLog {
    let mut session = Session::new(robot, config, observer);
    let result = match strategy {
        Strategy::Paper => session.rough_scan(),
        Strategy::Baseline => session.baseline(),
    };
    let end = match result {
        Ok(()) => RunEnd::Completed,
        Err(HardwareError::TimeLimit { .. }) => RunEnd::TimeLimit,
        Err(e) => RunEnd::Failed {
            reason: e.to_string(),
        },
    };
    session.emit(Event::Phase { phase: Phase::Done });
    RunLog {
        end,
        timeline: session.timeline,
    }
}

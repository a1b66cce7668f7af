//! The touch-only methods, against the `hardware::Robot` trait only: the same code can drive
//! the simulator or a real arm. A method is a parameter set ([`MethodConfig`]); the named ones
//! are in [`presets`]:
//!
//! - `paper`: whole-body rough scan with the skin, precise localization with the wrist force
//!   sensor (Algorithm 1), lateral grasp with retries, placing in the basket — as published.
//! - `tuned`: the same pipeline with our measured departures, each named in [`presets`].
//! - `baseline`: no skin; Algorithm 1 over the whole table.

pub mod algorithm1;
mod baseline;
pub mod carry;
pub mod config;
pub mod events;
pub mod force_filter;
pub mod free_moves;
pub mod geometry;
pub mod grasp;
pub mod localize;
pub mod map;
pub mod presets;
pub mod scan;
mod session;
pub mod validate;

use serde::Serialize;

use blindgrasp_hardware::{HardwareError, Robot};

pub use config::{ConfigError, MethodConfig, Search};
pub use events::{Event, Observer, Phase, TimedEvent};
pub use presets::{METHOD_NAMES, Method};

use scan::Scanner;
use session::Session;

/// How a run ended.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum RunEnd {
    /// The search reached its end.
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

/// Clears the table with the method `config`; a `config` the robot's cell cannot run
/// ([`MethodConfig::validate`]) fails before any motion.
pub fn run<R: Robot, O: Observer<R>>(
    robot: &mut R,
    config: &MethodConfig,
    observer: &mut O,
) -> RunLog {
    if let Err(error) = config.validate(robot.workcell()) {
        return RunLog {
            end: RunEnd::Failed {
                reason: format!("the configuration was refused: {error}"),
            },
            timeline: Vec::new(),
        };
    }
    let mut session = Session::new(robot, config, observer);
    let result = session
        .adapt_force_filter()
        .and_then(|()| match &config.search {
            Search::Skin => match &config.scan {
                Some(scan) => Scanner::new(&mut session, scan).run(),
                // Validation gives a skin search its scan.
                None => Ok(()),
            },
            Search::WholeTable {
                area,
                max_finds_per_line,
                min_object_height_m,
            } => baseline::clear_whole_table(
                &mut session,
                area,
                *max_finds_per_line,
                *min_object_height_m,
            ),
        });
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

//! The RG6's controller: two force-limited finger motors, coupled so the fingers stay
//! centred, as the RG6's linkage keeps them.

use blindgrasp_model::gripper::Rg6;

use crate::config::SimConfig;
use crate::physics::{Finger, Physics};

/// Gain that pulls each finger back to the fingers' mean opening, 1/s. Low enough not to
/// fight a squeeze: at 30/s held objects crept up to 8 mm in the jaws, at 5/s under 3 mm,
/// and one finger still pushes an off-centre object towards the middle.
const COUPLING_GAIN_PER_S: f64 = 5.0;
/// The fingers count as where they were told within this (the settled test's 0.5 mm, doubled:
/// the arm's accelerations shake them by a fraction of a millimetre).
const IDLE_TOLERANCE_M: f64 = 1e-3;
/// Gain of the opening position loop, 1/s.
const POSITION_GAIN_PER_S: f64 = 20.0;

#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum GripperMode {
    /// Drive both fingers to this opening (inner face from the centre plane) and hold it.
    Position { opening_m: f64 },
    /// Close at full speed with at most this force per finger, and keep squeezing.
    Squeeze { force_n: f64 },
}

pub(crate) struct GripperControl {
    pub mode: GripperMode,
    rg6: Rg6,
    stalled_for_s: f64,
}

impl GripperControl {
    pub fn new(rg6: &Rg6) -> Self {
        GripperControl {
            mode: GripperMode::Position {
                opening_m: rg6.max_opening_m / 2.0,
            },
            rg6: *rg6,
            stalled_for_s: 0.0,
        }
    }

    pub fn command(&mut self, mode: GripperMode) {
        self.mode = mode;
        self.stalled_for_s = 0.0;
    }

    /// Sets the finger motors for the coming step.
    pub fn drive(&mut self, engine: &mut dyn Physics, dt_s: f64, config: &SimConfig) {
        let openings = engine.finger_openings_m();
        let mean = (openings[0] + openings[1]) / 2.0;
        let speeds = engine.finger_speeds_m_s();
        let stalled = speeds
            .iter()
            .all(|v| v.abs() < config.finger_stall_speed_m_s);
        self.stalled_for_s = if stalled {
            self.stalled_for_s + dt_s
        } else {
            0.0
        };
        let max_speed = self.rg6.finger_speed_m_s;
        for finger in Finger::BOTH {
            let opening = openings[finger as usize];
            let centring = -COUPLING_GAIN_PER_S * (opening - mean);
            let (speed, force) = match self.mode {
                GripperMode::Position { opening_m } => (
                    (POSITION_GAIN_PER_S * (opening_m - opening)).clamp(-max_speed, max_speed),
                    self.rg6.max_force_n,
                ),
                GripperMode::Squeeze { force_n } => (-max_speed, force_n),
            };
            engine.set_finger_motor(finger, speed + centring, force);
        }
    }

    /// Holding still where told, so the fingers can ride with the flange without the solver:
    /// the free-space fast path needs only this, not the stall timer a command waits for
    /// (an arm's accelerations keep the fingers' speeds above the stall speed).
    pub fn idle(&self, engine: &dyn Physics) -> bool {
        match self.mode {
            GripperMode::Position { opening_m } => engine
                .finger_openings_m()
                .iter()
                .all(|o| (o - opening_m).abs() < IDLE_TOLERANCE_M),
            GripperMode::Squeeze { .. } => false,
        }
    }

    /// The fingers are where they were told, or stopped on something.
    pub fn settled(&self, engine: &dyn Physics, config: &SimConfig) -> bool {
        let openings = engine.finger_openings_m();
        match self.mode {
            GripperMode::Position { opening_m } => {
                openings.iter().all(|o| (o - opening_m).abs() < 5e-4)
                    && self.stalled_for_s >= config.finger_stall_time_s
            }
            GripperMode::Squeeze { .. } => self.stalled_for_s >= config.finger_stall_time_s,
        }
    }
}

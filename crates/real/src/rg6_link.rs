//! The RG6 over Modbus TCP (its Compute Box), through tokio-modbus's blocking client: a grip
//! waits for the gripper to be free, writes its three command registers, waits for the busy
//! flag to rise (or the fingers to move) and then to fall, and reads where the fingers
//! stopped (`docs/real-cell.md`, "OnRobot RG6").

use std::net::SocketAddr;
use std::thread::sleep;
use std::time::{Duration, Instant};

use tokio_modbus::client::sync::{Context, Reader, Writer, tcp};
use tokio_modbus::prelude::Slave;

use blindgrasp_hardware::{GripperState, HardwareError};

use crate::rg6::{self, COMMAND_REGISTER, Rg6State, STATE_REGISTER, STATE_REGISTERS, UNIT_ID};

/// How often the state block is read while waiting.
const POLL: Duration = Duration::from_millis(10);
/// The busy flag may lag the command: past this with the fingers not moving, the command
/// counts as taken and done (the community drivers' experience, `docs/real-cell.md`).
const BUSY_LAG: Duration = Duration::from_millis(100);
/// Fingers that moved less than this between two reads stand still.
const STILL_M: f64 = 1e-4;

/// How a grip's waits pass: on the wall's clock, or on a lock-stepped controller's, which
/// moves only when the host lets it (`crate::lock_step`).
pub trait GripClock {
    /// Seconds on this clock.
    fn now_s(&mut self) -> f64;
    /// Lets `duration` pass on it.
    fn pause(&mut self, duration: Duration) -> Result<(), HardwareError>;
}

/// The wall's clock, from when it was made.
pub struct WallClock(Instant);

impl WallClock {
    pub fn new() -> WallClock {
        WallClock(Instant::now())
    }
}

impl Default for WallClock {
    fn default() -> Self {
        WallClock::new()
    }
}

impl GripClock for WallClock {
    fn now_s(&mut self) -> f64 {
        self.0.elapsed().as_secs_f64()
    }
    fn pause(&mut self, duration: Duration) -> Result<(), HardwareError> {
        sleep(duration);
        Ok(())
    }
}

/// A session with the RG6's Compute Box.
pub struct Rg6Link {
    context: Context,
    /// The longest a grip may take, its wait for a free gripper included.
    timeout: Duration,
}

impl Rg6Link {
    /// Connects to the Compute Box at `address`; every request answered within `timeout`.
    pub fn connect(address: SocketAddr, timeout: Duration) -> Result<Rg6Link, HardwareError> {
        let context = tcp::connect_slave_with_timeout(address, Slave(UNIT_ID), Some(timeout))
            .map_err(|e| lost(&e))?;
        Ok(Rg6Link { context, timeout })
    }

    /// The gripper's state now.
    pub fn state(&mut self) -> Result<Rg6State, HardwareError> {
        let block = self
            .context
            .read_holding_registers(STATE_REGISTER, STATE_REGISTERS)
            .map_err(|e| lost(&e))?
            .map_err(|e| refused(&e))?;
        let state = Rg6State::from_registers(&block).map_err(|e| refused(&e))?;
        if state.safety_fault {
            return Err(HardwareError::Refused(
                "the RG6's safety circuit tripped: power-cycle the gripper".into(),
            ));
        }
        Ok(state)
    }

    /// Moves the fingers to `width_m` with at most `force_n`, and waits until they stop.
    pub fn grip(&mut self, width_m: f64, force_n: f64) -> Result<GripperState, HardwareError> {
        self.grip_on(width_m, force_n, &mut WallClock::new())
    }

    /// [`Rg6Link::grip`], its waits passing on `clock`.
    pub fn grip_on(
        &mut self,
        width_m: f64,
        force_n: f64,
        clock: &mut dyn GripClock,
    ) -> Result<GripperState, HardwareError> {
        let command = rg6::grip(width_m, force_n).map_err(|e| refused(&e))?;
        let deadline_s = clock.now_s() + self.timeout.as_secs_f64();
        self.wait_until(clock, deadline_s, "free", |state, _| !state.busy)?;
        let before = self.state()?;
        self.context
            .write_multiple_registers(COMMAND_REGISTER, &command)
            .map_err(|e| lost(&e))?
            .map_err(|e| refused(&e))?;
        let lag_deadline_s = (clock.now_s() + BUSY_LAG.as_secs_f64()).min(deadline_s);
        let mut last_width = before.width_m;
        self.wait_until(clock, deadline_s, "moving", |state, now_s| {
            let moving = (state.width_m - last_width).abs() > STILL_M;
            last_width = state.width_m;
            state.busy || moving || now_s >= lag_deadline_s
        })?;
        let done = self.wait_until(clock, deadline_s, "done", |state, _| !state.busy)?;
        Ok(GripperState {
            width_m: done.width_m,
            grip_detected: done.grip_detected,
        })
    }

    /// Reads the state until `done` says so, or refuses once `deadline_s` passes on `clock`.
    fn wait_until(
        &mut self,
        clock: &mut dyn GripClock,
        deadline_s: f64,
        what: &str,
        mut done: impl FnMut(&Rg6State, f64) -> bool,
    ) -> Result<Rg6State, HardwareError> {
        loop {
            let state = self.state()?;
            let now_s = clock.now_s();
            if done(&state, now_s) {
                return Ok(state);
            }
            if now_s >= deadline_s {
                return Err(HardwareError::Refused(format!(
                    "the RG6 was not {what} within {:?} (busy {})",
                    self.timeout, state.busy
                )));
            }
            clock.pause(POLL)?;
        }
    }
}

fn lost(error: &dyn std::fmt::Display) -> HardwareError {
    HardwareError::LinkLost(format!("the RG6's Modbus link: {error}"))
}

fn refused(error: &dyn std::fmt::Display) -> HardwareError {
    HardwareError::Refused(format!("the RG6: {error}"))
}

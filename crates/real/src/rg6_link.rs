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
        let command = rg6::grip(width_m, force_n).map_err(|e| refused(&e))?;
        let deadline = Instant::now() + self.timeout;
        self.wait_until(deadline, "free", |state, _| !state.busy)?;
        let before = self.state()?;
        self.context
            .write_multiple_registers(COMMAND_REGISTER, &command)
            .map_err(|e| lost(&e))?
            .map_err(|e| refused(&e))?;
        let taken_at = Instant::now();
        let lag_deadline = (taken_at + BUSY_LAG).min(deadline);
        let mut last_width = before.width_m;
        self.wait_until(deadline, "moving", |state, now| {
            let moving = (state.width_m - last_width).abs() > STILL_M;
            last_width = state.width_m;
            state.busy || moving || now >= lag_deadline
        })?;
        let done = self.wait_until(deadline, "done", |state, _| !state.busy)?;
        Ok(GripperState {
            width_m: done.width_m,
            grip_detected: done.grip_detected,
        })
    }

    /// Reads the state until `done` says so, or refuses once `deadline` passes.
    fn wait_until(
        &mut self,
        deadline: Instant,
        what: &str,
        mut done: impl FnMut(&Rg6State, Instant) -> bool,
    ) -> Result<Rg6State, HardwareError> {
        loop {
            let state = self.state()?;
            let now = Instant::now();
            if done(&state, now) {
                return Ok(state);
            }
            if now >= deadline {
                return Err(HardwareError::Refused(format!(
                    "the RG6 was not {what} within {:?} (busy {})",
                    self.timeout, state.busy
                )));
            }
            sleep(POLL);
        }
    }
}

fn lost(error: &dyn std::fmt::Display) -> HardwareError {
    HardwareError::LinkLost(format!("the RG6's Modbus link: {error}"))
}

fn refused(error: &dyn std::fmt::Display) -> HardwareError {
    HardwareError::Refused(format!("the RG6: {error}"))
}

//! The virtual cell's RG6: the simulated gripper behind the Compute Box's Modbus registers
//! (`blindgrasp_real::rg6`). A grip to width 0 squeezes with the command's force per finger;
//! a grip to any other width opens (or closes) the fingers to it at the RG6's full force, as
//! the simulator's opening does. The state block reads the simulated fingers: their width,
//! busy while they move toward the command, and the simulator's grip detection.

use std::sync::{Arc, Mutex};

use blindgrasp_hardware::Robot;
use blindgrasp_real::modbus_server::{Refused, Registers};
use blindgrasp_real::rg6::COMMAND_REGISTER;

use crate::VirtualCell;

/// Registers the Compute Box answers for: the command block and the state block, and zeros
/// between, as far as the pymodbus emulator of `docs/real-cell.md` serves.
const REGISTER_COUNT: u16 = 300;
const WIDTH_REGISTER: u16 = 267;
const STATUS_REGISTER: u16 = 268;
const WIDTH_WITH_OFFSET_REGISTER: u16 = 275;
const BUSY: u16 = 1;
const GRIP_DETECTED: u16 = 1 << 1;
const GRIP: u16 = 1;
const STOP: u16 = 8;

/// The RG6 of a shared virtual cell.
pub struct VirtualRg6 {
    cell: Arc<Mutex<VirtualCell>>,
    /// Target force, target width, control: what was last written.
    command: [u16; 3],
}

impl VirtualRg6 {
    pub fn new(cell: Arc<Mutex<VirtualCell>>) -> VirtualRg6 {
        VirtualRg6 {
            cell,
            command: [0; 3],
        }
    }

    fn register(&self, cell: &VirtualCell, address: u16) -> u16 {
        let robot = cell.robot();
        let width = (robot.gripper().width_m * 1e4).round().clamp(0.0, 65535.0) as u16;
        match address {
            COMMAND_REGISTER..=2 => self.command[usize::from(address)],
            WIDTH_REGISTER | WIDTH_WITH_OFFSET_REGISTER => width,
            STATUS_REGISTER => {
                let busy = if robot.gripper_busy() { BUSY } else { 0 };
                let grip = if robot.gripper().grip_detected {
                    GRIP_DETECTED
                } else {
                    0
                };
                busy | grip
            }
            _ => 0,
        }
    }

    /// The command block written: a grip starts the simulated fingers.
    fn command(&mut self, cell: &mut VirtualCell) -> Result<(), Refused> {
        let [force, width, control] = self.command;
        let robot = cell.robot_mut();
        let started = match control {
            GRIP if width == 0 => robot.start_gripper_squeeze(f64::from(force) / 10.0),
            GRIP => robot.start_gripper_opening(f64::from(width) * 1e-4),
            STOP => robot.start_gripper_opening(robot.gripper().width_m),
            _ => return Err(Refused::Value),
        };
        started.map_err(|_| Refused::Value)
    }
}

impl Registers for VirtualRg6 {
    fn read(&mut self, address: u16, count: u16) -> Option<Vec<u16>> {
        if u32::from(address) + u32::from(count) > u32::from(REGISTER_COUNT) {
            return None;
        }
        let cell = self.cell.lock().expect("the cell's lock");
        Some(
            (address..address + count)
                .map(|a| self.register(&cell, a))
                .collect(),
        )
    }

    fn write(&mut self, address: u16, values: &[u16]) -> Result<(), Refused> {
        let end = usize::from(address) + values.len();
        if end > 3 {
            // Only the command block takes writes; the state block is the gripper's.
            return Err(Refused::Address);
        }
        let before = self.command;
        self.command[usize::from(address)..end].copy_from_slice(values);
        if end < 3 {
            // The control register starts a command; the others wait for it.
            return Ok(());
        }
        let cell = Arc::clone(&self.cell);
        let mut cell = cell.lock().expect("the cell's lock");
        self.command(&mut cell)
            .inspect_err(|_| self.command = before)
    }
}

//! A Modbus TCP server for one unit's holding registers, for a virtual cell's RG6: the
//! MBAP frame (transaction, protocol 0, length, unit) around three functions — read holding
//! registers (3), write one (6), write several (16) — and the standard exceptions. Sources:
//! the Modbus Application Protocol Specification v1.1b3 and Modbus Messaging on TCP/IP
//! Implementation Guide v1.0b (modbus.org); checked against tokio-modbus and pymodbus clients.

use std::io::{ErrorKind, Read, Write};
use std::net::TcpStream;

const READ_HOLDING: u8 = 3;
const WRITE_SINGLE: u8 = 6;
const WRITE_MULTIPLE: u8 = 16;

/// The exception codes a request can earn.
const ILLEGAL_FUNCTION: u8 = 1;
const ILLEGAL_ADDRESS: u8 = 2;
const ILLEGAL_VALUE: u8 = 3;
/// A gateway (the Compute Box) asked for a unit it does not have.
const GATEWAY_TARGET_FAILED: u8 = 0x0B;

/// The most registers one request may read (125) or write (123), by the specification.
const MAX_READ: u16 = 125;
const MAX_WRITE: u16 = 123;

/// A unit's holding registers.
pub trait Registers {
    /// `count` registers from `address`; `None` where the unit has none.
    fn read(&mut self, address: u16, count: u16) -> Option<Vec<u16>>;
    /// Writes `values` from `address`: `Err(Refused::Address)` where the unit has no
    /// registers, `Err(Refused::Value)` for a value it cannot take.
    fn write(&mut self, address: u16, values: &[u16]) -> Result<(), Refused>;
}

/// Why a write was refused.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Refused {
    Address,
    Value,
}

/// Serves requests for `unit` on `stream` until the client leaves.
pub fn serve(
    mut stream: TcpStream,
    unit: u8,
    registers: &mut dyn Registers,
) -> std::io::Result<()> {
    stream.set_nodelay(true)?;
    loop {
        let mut header = [0u8; 7];
        match stream.read_exact(&mut header) {
            Ok(()) => {}
            Err(e)
                if matches!(
                    e.kind(),
                    ErrorKind::UnexpectedEof | ErrorKind::ConnectionReset
                ) =>
            {
                return Ok(());
            }
            Err(e) => return Err(e),
        }
        let length = usize::from(u16::from_be_bytes([header[4], header[5]]));
        if u16::from_be_bytes([header[2], header[3]]) != 0 || length < 2 {
            // Not Modbus: nothing sensible to answer.
            return Ok(());
        }
        let mut pdu = vec![0u8; length - 1];
        stream.read_exact(&mut pdu)?;
        let reply = if header[6] == unit {
            answer(&pdu, registers)
        } else {
            exception(pdu[0], GATEWAY_TARGET_FAILED)
        };
        let mut frame = header[..4].to_vec();
        frame.extend_from_slice(&(reply.len() as u16 + 1).to_be_bytes());
        frame.push(header[6]);
        frame.extend_from_slice(&reply);
        stream.write_all(&frame)?;
    }
}

/// The reply PDU to a request PDU.
fn answer(pdu: &[u8], registers: &mut dyn Registers) -> Vec<u8> {
    let function = pdu[0];
    let word = |at: usize| {
        pdu.get(at..at + 2)
            .map(|b| u16::from_be_bytes([b[0], b[1]]))
    };
    match function {
        READ_HOLDING => {
            let (Some(address), Some(count)) = (word(1), word(3)) else {
                return exception(function, ILLEGAL_VALUE);
            };
            if !(1..=MAX_READ).contains(&count) {
                return exception(function, ILLEGAL_VALUE);
            }
            let Some(values) = registers.read(address, count) else {
                return exception(function, ILLEGAL_ADDRESS);
            };
            let mut reply = vec![function, (values.len() * 2) as u8];
            values
                .iter()
                .for_each(|v| reply.extend_from_slice(&v.to_be_bytes()));
            reply
        }
        WRITE_SINGLE => {
            let (Some(address), Some(value)) = (word(1), word(3)) else {
                return exception(function, ILLEGAL_VALUE);
            };
            written(
                registers.write(address, &[value]),
                pdu[..5].to_vec(),
                function,
            )
        }
        WRITE_MULTIPLE => {
            let (Some(address), Some(count)) = (word(1), word(3)) else {
                return exception(function, ILLEGAL_VALUE);
            };
            let bytes = pdu.get(5).copied().map(usize::from);
            let values: Option<Vec<u16>> =
                (0..usize::from(count)).map(|i| word(6 + 2 * i)).collect();
            let (Some(values), true) = (
                values,
                (1..=MAX_WRITE).contains(&count) && bytes == Some(2 * usize::from(count)),
            ) else {
                return exception(function, ILLEGAL_VALUE);
            };
            written(
                registers.write(address, &values),
                pdu[..5].to_vec(),
                function,
            )
        }
        _ => exception(function, ILLEGAL_FUNCTION),
    }
}

fn written(result: Result<(), Refused>, echo: Vec<u8>, function: u8) -> Vec<u8> {
    match result {
        Ok(()) => echo,
        Err(Refused::Address) => exception(function, ILLEGAL_ADDRESS),
        Err(Refused::Value) => exception(function, ILLEGAL_VALUE),
    }
}

fn exception(function: u8, code: u8) -> Vec<u8> {
    vec![function | 0x80, code]
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Ten registers at 100.
    struct Block([u16; 10]);

    impl Registers for Block {
        fn read(&mut self, address: u16, count: u16) -> Option<Vec<u16>> {
            let from = usize::from(address.checked_sub(100)?);
            self.0
                .get(from..from + usize::from(count))
                .map(<[u16]>::to_vec)
        }
        fn write(&mut self, address: u16, values: &[u16]) -> Result<(), Refused> {
            if values.contains(&0xFFFF) {
                return Err(Refused::Value);
            }
            let from = usize::from(address.checked_sub(100).ok_or(Refused::Address)?);
            let to = self
                .0
                .get_mut(from..from + values.len())
                .ok_or(Refused::Address)?;
            to.copy_from_slice(values);
            Ok(())
        }
    }

    #[test]
    fn requests_are_answered_as_the_specification_frames_them() {
        let mut block = Block([0; 10]);
        // Write 2 registers at 101: [16, 0x0065, 0x0002, 4 bytes, 0x000A, 0x0102].
        let write = [16, 0, 0x65, 0, 2, 4, 0, 0x0A, 1, 2];
        assert_eq!(answer(&write, &mut block), [16, 0, 0x65, 0, 2]);
        assert_eq!(
            answer(&[3, 0, 0x64, 0, 3], &mut block),
            [3, 6, 0, 0, 0, 0x0A, 1, 2]
        );
        assert_eq!(answer(&[6, 0, 0x64, 0, 7], &mut block), [6, 0, 0x64, 0, 7]);
        assert_eq!(
            answer(&[3, 0, 0, 0, 1], &mut block),
            [0x83, ILLEGAL_ADDRESS]
        );
        assert_eq!(
            answer(&[3, 0, 0x64, 0, 0], &mut block),
            [0x83, ILLEGAL_VALUE]
        );
        assert_eq!(
            answer(&[6, 0, 0x64, 0xFF, 0xFF], &mut block),
            [0x86, ILLEGAL_VALUE]
        );
        // A byte count that disagrees with the register count.
        assert_eq!(
            answer(&[16, 0, 0x64, 0, 2, 3, 0, 1, 0, 2], &mut block),
            [0x90, ILLEGAL_VALUE]
        );
        assert_eq!(
            answer(&[5, 0, 0, 0xFF, 0], &mut block),
            [0x85, ILLEGAL_FUNCTION]
        );
    }
}

//! The host's side of the dashboard (port 29999): the greeting read, then one command line
//! and its reply line at a time, each reply read as its command's (`dashboard`).

use std::io::{BufRead, BufReader, Write};
use std::net::{SocketAddr, TcpStream};
use std::time::Duration;

use blindgrasp_hardware::HardwareError;

use crate::dashboard::{Command, Reply, parse_reply};

/// A session with a controller's dashboard server.
pub struct DashboardLink {
    reader: BufReader<TcpStream>,
    writer: TcpStream,
}

impl DashboardLink {
    /// Connects and reads the greeting; every reply awaited at most `timeout`.
    pub fn connect(address: SocketAddr, timeout: Duration) -> Result<DashboardLink, HardwareError> {
        let lost =
            |e: std::io::Error| HardwareError::LinkLost(format!("the dashboard at {address}: {e}"));
        let writer = TcpStream::connect_timeout(&address, timeout).map_err(lost)?;
        writer.set_read_timeout(Some(timeout)).map_err(lost)?;
        let mut reader = BufReader::new(writer.try_clone().map_err(lost)?);
        let mut greeting = String::new();
        reader.read_line(&mut greeting).map_err(lost)?;
        Ok(DashboardLink { reader, writer })
    }

    /// `command`, and its reply; a reply of another kind is the controller's refusal.
    pub fn ask(&mut self, command: &Command) -> Result<Reply, HardwareError> {
        let lost = |e: std::io::Error| HardwareError::LinkLost(format!("the dashboard: {e}"));
        self.writer
            .write_all(command.line().as_bytes())
            .map_err(lost)?;
        let mut line = String::new();
        self.reader.read_line(&mut line).map_err(lost)?;
        parse_reply(command, &line).map_err(|e| HardwareError::Refused(e.to_string()))
    }
}

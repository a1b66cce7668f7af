//! The cell file (`cell.toml`): where a cell's devices are and how long the host waits for
//! each. Every key has a default, the virtual cell's on this machine (`blindgrasp cell
//! serve`), and a file overrides any of them; a key the file does not know, a value of the
//! wrong type or out of range is refused, named by its path. `connect` links every device
//! into one `RealRobot`.

use std::net::{SocketAddr, ToSocketAddrs};
use std::sync::Arc;
use std::time::Duration;

use serde::{Deserialize, Serialize};

use blindgrasp_hardware::HardwareError;
use blindgrasp_model::params::{ParamError, overlay};
use blindgrasp_model::workcell::Workcell;

use crate::rg6_link::Rg6Link;
use crate::robot::RealRobot;
use crate::ros1::find_publisher;
use crate::skin::TcprosSkin;
use crate::tcpros::SKIN_TOPIC;

/// The host's name among a ROS master's nodes.
const NODE: &str = "/blindgrasp";

/// The longest any wait may be set to: a minute.
const MAX_WAIT_S: f64 = 60.0;

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CellFile {
    pub robot: RobotLink,
    pub gripper: GripperLink,
    pub skin: SkinLink,
}

/// The UR controller.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotLink {
    pub host: String,
    /// RTDE: 30004 on every UR controller.
    pub rtde_port: u16,
    /// The dashboard server: 29999.
    pub dashboard_port: u16,
    /// Where our program is uploaded: the realtime interface's 30003, as ur_rtde uploads.
    pub script_port: u16,
    /// No data package for this long and the link counts as lost (the controller sends one
    /// every 2 ms).
    pub silence_s: f64,
}

/// The RG6's Compute Box.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GripperLink {
    pub host: String,
    /// Modbus TCP: 502 on a Compute Box; the virtual cell's 5020.
    pub port: u16,
    /// The longest one grip may take, its wait for a free gripper included.
    pub timeout_s: f64,
}

/// The skin's topic: found through a ROS master, or straight from its publisher's TCPROS
/// port.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SkinLink {
    /// The ROS master's URI (`http://host:11311`); empty: the publisher at `host`:`port`.
    pub master: String,
    pub host: String,
    pub port: u16,
    pub topic: String,
    /// The oldest a skin sample may be while a motion watches the skin (it comes at 30 Hz).
    pub silence_s: f64,
}

impl Default for CellFile {
    fn default() -> CellFile {
        let host = "127.0.0.1".to_owned();
        CellFile {
            robot: RobotLink {
                host: host.clone(),
                rtde_port: 30004,
                dashboard_port: 29999,
                script_port: 30003,
                silence_s: 0.5,
            },
            gripper: GripperLink {
                host: host.clone(),
                port: 5020,
                timeout_s: 10.0,
            },
            skin: SkinLink {
                master: String::new(),
                host,
                port: 30010,
                topic: SKIN_TOPIC.into(),
                silence_s: 0.5,
            },
        }
    }
}

impl CellFile {
    /// The defaults with `text`'s values in their place, each checked.
    pub fn from_toml(text: &str) -> Result<CellFile, ParamError> {
        let cell: CellFile = overlay(&CellFile::default(), text)?;
        let waits = [
            ("robot.silence_s", cell.robot.silence_s),
            ("gripper.timeout_s", cell.gripper.timeout_s),
            ("skin.silence_s", cell.skin.silence_s),
        ];
        for (field, wait_s) in waits {
            if !(wait_s > 0.0 && wait_s <= MAX_WAIT_S) {
                return Err(ParamError::new(
                    field,
                    format!("must be more than 0 and at most {MAX_WAIT_S} s, is {wait_s}"),
                ));
            }
        }
        for (field, host) in [
            ("robot.host", &cell.robot.host),
            ("gripper.host", &cell.gripper.host),
            ("skin.host", &cell.skin.host),
        ] {
            if host.trim().is_empty() {
                return Err(ParamError::new(field, "must name a host"));
            }
        }
        if !(cell.skin.master.is_empty() || cell.skin.master.starts_with("http://")) {
            return Err(ParamError::new(
                "skin.master",
                format!("must be an http:// URI or empty, is {:?}", cell.skin.master),
            ));
        }
        if !cell.skin.topic.starts_with('/') {
            return Err(ParamError::new(
                "skin.topic",
                format!(
                    "must be a global name (start with /), is {:?}",
                    cell.skin.topic
                ),
            ));
        }
        Ok(cell)
    }

    pub fn to_toml(&self) -> String {
        toml::to_string(self).expect("a cell file serializes")
    }

    pub fn rtde_address(&self) -> Result<SocketAddr, HardwareError> {
        resolve("robot.host", &self.robot.host, self.robot.rtde_port)
    }

    pub fn script_address(&self) -> Result<SocketAddr, HardwareError> {
        resolve("robot.host", &self.robot.host, self.robot.script_port)
    }

    pub fn dashboard_address(&self) -> Result<SocketAddr, HardwareError> {
        resolve("robot.host", &self.robot.host, self.robot.dashboard_port)
    }

    /// Every device linked: the arm over RTDE, the gripper over Modbus, the skin's topic.
    pub fn connect(&self, workcell: Arc<Workcell>) -> Result<RealRobot, HardwareError> {
        let silence = Duration::from_secs_f64(self.robot.silence_s);
        let gripper = Rg6Link::connect(
            resolve("gripper.host", &self.gripper.host, self.gripper.port)?,
            Duration::from_secs_f64(self.gripper.timeout_s),
        )?;
        let skin_silence = Duration::from_secs_f64(self.skin.silence_s);
        let publisher = if self.skin.master.is_empty() {
            resolve("skin.host", &self.skin.host, self.skin.port)?
        } else {
            find_publisher(&self.skin.master, NODE, &self.skin.topic).map_err(|e| {
                HardwareError::LinkLost(format!("skin.master {}: {e}", self.skin.master))
            })?
        };
        let skin = TcprosSkin::connect(publisher, &self.skin.topic, skin_silence)?;
        RealRobot::connect(workcell, self.rtde_address()?, silence)?
            .with_gripper(gripper)?
            .with_skin(Box::new(skin), skin_silence)
    }
}

fn resolve(field: &str, host: &str, port: u16) -> Result<SocketAddr, HardwareError> {
    (host, port)
        .to_socket_addrs()
        .map_err(|e| HardwareError::LinkLost(format!("{field} {host}: {e}")))?
        .next()
        .ok_or_else(|| HardwareError::LinkLost(format!("{field} {host}: no address")))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_cell_file_overrides_the_defaults_and_is_refused_by_field() {
        let cell = CellFile::from_toml("[robot]\nhost = \"192.168.1.10\"\n").unwrap();
        assert_eq!(cell.robot.host, "192.168.1.10");
        assert_eq!(cell.gripper, CellFile::default().gripper);
        assert_eq!(CellFile::from_toml(&cell.to_toml()).unwrap(), cell);
        let refused = |text: &str| CellFile::from_toml(text).unwrap_err().field;
        assert_eq!(refused("[robot]\nsilence_s = 0.0\n"), "robot.silence_s");
        assert_eq!(refused("[gripper]\ntimeout_s = 1e9\n"), "gripper.timeout_s");
        assert_eq!(refused("[gripper]\nport = 70000\n"), "gripper.port");
        assert_eq!(refused("[skin]\ntopic = \"airskin\"\n"), "skin.topic");
        assert_eq!(refused("[skin]\nhost = \" \"\n"), "skin.host");
        assert_eq!(
            refused("[skin]\nmaster = \"localhost:11311\"\n"),
            "skin.master"
        );
        assert!(CellFile::from_toml("[robot]\nspeed = 1\n").is_err());
    }
}

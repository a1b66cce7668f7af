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
use blindgrasp_model::geometry::Rect;
use blindgrasp_model::params::{ParamError, overlay};
use blindgrasp_model::workcell::Workcell;
use nalgebra::Point2;

use crate::dashboard_client::DashboardLink;
use crate::rg6_link::Rg6Link;
use crate::robot::RealRobot;
use crate::ros1::find_publisher;
use crate::skin::{RecordedSkin, ReplaySkin, SkinSource, TcprosSkin};
use crate::tcpros::SKIN_TOPIC;

/// A UR controller's ports: RTDE, the dashboard, and the realtime interface our program is
/// uploaded to (ur_rtde's and urcl's defaults).
pub const RTDE_PORT: u16 = 30004;
pub const DASHBOARD_PORT: u16 = 29999;
pub const SCRIPT_PORT: u16 = 30003;
/// The virtual cell's RG6: Modbus TCP's 502 needs root, and 5020 is the stand-in pymodbus's
/// examples use.
pub const VIRTUAL_RG6_PORT: u16 = 5020;
/// The virtual cell's skin topic: a publisher's TCPROS port is its own choice (rospy takes any
/// free one and tells the master); this is a fixed one for a cell file to name.
pub const VIRTUAL_SKIN_PORT: u16 = 30010;

/// The host's name among a ROS master's nodes.
const NODE: &str = "/blindgrasp";

/// The farthest a table or basket corner may be from the base: the UR cell's guard, 3 m
/// square around the robot (docs/workcell.md).
const MAX_EXTENT_M: f64 = 1.5;
/// The farthest a rim or safety plane may be from the table top, or the table top from the base.
const MAX_HEIGHT_M: f64 = 1.0;

/// The longest any wait may be set to: a minute.
const MAX_WAIT_S: f64 = 60.0;

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CellFile {
    pub robot: RobotLink,
    pub gripper: GripperLink,
    pub skin: SkinLink,
    pub geometry: Geometry,
}

/// The cell as calibrated, in `base_link` (m): the method plans in it instead of the
/// simulated workcell's.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Geometry {
    /// The table top's height in `base_link`. The method plans every height from the table
    /// top: off the base's height, it plans in the table's frame, the arm's base that far
    /// below (or above) it.
    pub table_top_z_m: f64,
    /// The table top's corners (x, y).
    pub table_min_m: [f64; 2],
    pub table_max_m: [f64; 2],
    /// The basket's inner opening (x, y) and the height of its rim.
    pub basket_min_m: [f64; 2],
    pub basket_max_m: [f64; 2],
    pub basket_rim_z_m: f64,
    /// The UR safety plane the cell sets: no arm link below it.
    pub safety_plane_z_m: f64,
}

impl Geometry {
    fn of(workcell: &Workcell) -> Geometry {
        let cell = &workcell.cell;
        Geometry {
            table_top_z_m: 0.0,
            table_min_m: [cell.table.min.x, cell.table.min.y],
            table_max_m: [cell.table.max.x, cell.table.max.y],
            basket_min_m: [cell.basket.min.x, cell.basket.min.y],
            basket_max_m: [cell.basket.max.x, cell.basket.max.y],
            basket_rim_z_m: cell.basket_rim_z_m,
            safety_plane_z_m: cell.safety_plane_z_m,
        }
    }

    fn check(&self) -> Result<(), ParamError> {
        if !(-MAX_HEIGHT_M..=MAX_HEIGHT_M).contains(&self.table_top_z_m) {
            return Err(ParamError::new(
                "geometry.table_top_z_m",
                format!(
                    "must be within ±{MAX_HEIGHT_M} m of the base, is {}",
                    self.table_top_z_m
                ),
            ));
        }
        let heights = [
            (
                "geometry.basket_rim_z_m",
                self.basket_rim_z_m - self.table_top_z_m,
            ),
            (
                "geometry.safety_plane_z_m",
                self.safety_plane_z_m - self.table_top_z_m,
            ),
        ];
        for (field, z_m) in heights {
            if !(-MAX_HEIGHT_M..=MAX_HEIGHT_M).contains(&z_m) {
                return Err(ParamError::new(
                    field,
                    format!("must be within ±{MAX_HEIGHT_M} m of the table top, is {z_m}"),
                ));
            }
        }
        let rects = [
            ("geometry.table", self.table_min_m, self.table_max_m),
            ("geometry.basket", self.basket_min_m, self.basket_max_m),
        ];
        for (field, min, max) in rects {
            let inside = |v: f64| (-MAX_EXTENT_M..=MAX_EXTENT_M).contains(&v);
            if !(min.iter().chain(&max).all(|v| inside(*v)) && min[0] < max[0] && min[1] < max[1]) {
                return Err(ParamError::new(
                    format!("{field}_min_m, {field}_max_m"),
                    format!(
                        "must be corners, the first below the second on both axes, within \
                         ±{MAX_EXTENT_M} m of the base: {min:?}, {max:?}"
                    ),
                ));
            }
        }
        Ok(())
    }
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
    /// After a protective stop, the backend unlocks it on the dashboard and starts the
    /// program again by itself. Off by default: on a real cell a person looks first.
    pub recover_protective_stops: bool,
    /// A virtual cell whose clock moves only as the host reads (`crate::lock_step`), for
    /// runs that are the same every time. Off: a real controller streams on its own.
    pub lock_step: bool,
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
/// port; or a recording of pressures played again.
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
    /// A recording to play as the skin instead of the topic (`skin.csv` of a cell run's
    /// folder); empty: the topic. The pads then say what they said then, not what they feel.
    pub replay: String,
}

impl CellFile {
    /// The virtual cell's links on this machine and `workcell`'s geometry: every key's
    /// default.
    pub fn defaults(workcell: &Workcell) -> CellFile {
        let host = "127.0.0.1".to_owned();
        CellFile {
            robot: RobotLink {
                host: host.clone(),
                rtde_port: RTDE_PORT,
                dashboard_port: DASHBOARD_PORT,
                script_port: SCRIPT_PORT,
                silence_s: 0.5,
                recover_protective_stops: false,
                lock_step: false,
            },
            gripper: GripperLink {
                host: host.clone(),
                port: VIRTUAL_RG6_PORT,
                timeout_s: 10.0,
            },
            skin: SkinLink {
                master: String::new(),
                host,
                port: VIRTUAL_SKIN_PORT,
                topic: SKIN_TOPIC.into(),
                silence_s: 0.5,
                replay: String::new(),
            },
            geometry: Geometry::of(workcell),
        }
    }

    /// The defaults with `text`'s values in their place, each checked.
    pub fn from_toml(text: &str, workcell: &Workcell) -> Result<CellFile, ParamError> {
        let cell: CellFile = overlay(&CellFile::defaults(workcell), text)?;
        cell.geometry.check()?;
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
        if !cell.skin.replay.is_empty() {
            if cell.robot.lock_step {
                return Err(ParamError::new(
                    "skin.replay",
                    "plays in the wall's time: a lock-stepped cell's skin is its topic",
                ));
            }
            cell.skin.recording()?;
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

    /// `workcell` with this cell's calibrated geometry in place of its own.
    pub fn workcell(&self, workcell: &Workcell) -> Workcell {
        let g = &self.geometry;
        let mut calibrated = workcell.clone();
        let rect = |min: [f64; 2], max: [f64; 2]| Rect {
            min: Point2::new(min[0], min[1]),
            max: Point2::new(max[0], max[1]),
        };
        calibrated.cell.table = rect(g.table_min_m, g.table_max_m);
        calibrated.cell.basket = rect(g.basket_min_m, g.basket_max_m);
        // Heights are the table top's from here on (the world's z = 0 on it).
        calibrated.arm = workcell.arm.mounted_at(-g.table_top_z_m);
        calibrated.cell.basket_rim_z_m = g.basket_rim_z_m - g.table_top_z_m;
        calibrated.cell.safety_plane_z_m = g.safety_plane_z_m - g.table_top_z_m;
        calibrated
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

    /// The RG6 alone, over its Compute Box's Modbus.
    pub fn connect_gripper(&self) -> Result<Rg6Link, HardwareError> {
        Rg6Link::connect(
            resolve("gripper.host", &self.gripper.host, self.gripper.port)?,
            Duration::from_secs_f64(self.gripper.timeout_s),
        )
    }

    /// The skin: the replay when the file names one, else the topic.
    fn skin_source(&self, silence: Duration) -> Result<Box<dyn SkinSource>, HardwareError> {
        if !self.skin.replay.is_empty() {
            let samples = self
                .skin
                .recording()
                .map_err(|e| HardwareError::Refused(e.to_string()))?;
            return Ok(Box::new(ReplaySkin::start(samples)));
        }
        let publisher = if self.skin.master.is_empty() {
            resolve("skin.host", &self.skin.host, self.skin.port)?
        } else {
            find_publisher(&self.skin.master, NODE, &self.skin.topic).map_err(|e| {
                HardwareError::LinkLost(format!("skin.master {}: {e}", self.skin.master))
            })?
        };
        Ok(Box::new(TcprosSkin::connect(
            publisher,
            &self.skin.topic,
            silence,
        )?))
    }

    /// Every device linked: the arm over RTDE, the gripper over Modbus, the skin's topic.
    pub fn connect(&self, workcell: Arc<Workcell>) -> Result<RealRobot, HardwareError> {
        let silence = Duration::from_secs_f64(self.robot.silence_s);
        let gripper = self.connect_gripper()?;
        let skin_silence = Duration::from_secs_f64(self.skin.silence_s);
        let skin = self.skin_source(skin_silence)?;
        let address = self.rtde_address()?;
        let robot = if self.robot.lock_step {
            RealRobot::connect_lock_stepped(workcell, address, silence)?
        } else {
            RealRobot::connect(workcell, address, silence)?
        };
        let robot = robot.with_gripper(gripper)?.with_skin(skin, skin_silence)?;
        if !self.robot.recover_protective_stops {
            return Ok(robot);
        }
        let dashboard = DashboardLink::connect(self.dashboard_address()?, silence)?;
        Ok(robot.with_recovery(dashboard, self.script_address()?))
    }
}

impl SkinLink {
    /// The recording `replay` names, read and checked.
    fn recording(&self) -> Result<Vec<RecordedSkin>, ParamError> {
        let text = std::fs::read_to_string(&self.replay)
            .map_err(|e| ParamError::new("skin.replay", format!("{}: {e}", self.replay)))?;
        ReplaySkin::parse(&text)
            .map_err(|e| ParamError::new("skin.replay", format!("{}: {e}", self.replay)))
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
        let workcell = Workcell::default();
        let cell = CellFile::from_toml("[robot]\nhost = \"192.168.1.10\"\n", &workcell).unwrap();
        assert_eq!(cell.robot.host, "192.168.1.10");
        assert_eq!(cell.gripper, CellFile::defaults(&workcell).gripper);
        assert_eq!(
            CellFile::from_toml(&cell.to_toml(), &workcell).unwrap(),
            cell
        );
        assert_eq!(
            cell.workcell(&workcell),
            workcell,
            "the defaults are the workcell's"
        );
        let refused = |text: &str| CellFile::from_toml(text, &workcell).unwrap_err().field;
        assert_eq!(refused("[robot]\nsilence_s = 0.0\n"), "robot.silence_s");
        assert_eq!(refused("[gripper]\ntimeout_s = 1e9\n"), "gripper.timeout_s");
        assert_eq!(refused("[gripper]\nport = 70000\n"), "gripper.port");
        assert_eq!(refused("[skin]\ntopic = \"airskin\"\n"), "skin.topic");
        assert_eq!(refused("[skin]\nhost = \" \"\n"), "skin.host");
        assert_eq!(
            refused("[skin]\nmaster = \"localhost:11311\"\n"),
            "skin.master"
        );
        assert!(CellFile::from_toml("[robot]\nspeed = 1\n", &workcell).is_err());
        assert_eq!(
            refused("[skin]\nreplay = \"/nowhere/skin.csv\"\n"),
            "skin.replay"
        );
        let bad =
            std::env::temp_dir().join(format!("blindgrasp-bad-skin-{}.csv", std::process::id()));
        std::fs::write(&bad, "time_s,pad_0\n0.0,1.0\nlater,2.0\n").unwrap();
        let bad_replay = format!("[skin]\nreplay = {:?}\n", bad.display().to_string());
        let refusal = CellFile::from_toml(&bad_replay, &workcell).unwrap_err();
        assert_eq!(refusal.field, "skin.replay");
        assert!(refusal.problem.contains("line 3"), "{refusal}");
        std::fs::remove_file(bad).unwrap();
        assert_eq!(
            refused("[geometry]\ntable_top_z_m = 1.5\n"),
            "geometry.table_top_z_m"
        );
        // The rim's height is the base's: 1.2 m over a table 0.3 m below is beyond a metre.
        assert_eq!(
            refused("[geometry]\ntable_top_z_m = -0.3\nbasket_rim_z_m = 0.9\n"),
            "geometry.basket_rim_z_m"
        );
        assert_eq!(
            refused("[geometry]\nbasket_min_m = [1.2, 0.65]\n"),
            "geometry.basket_min_m, geometry.basket_max_m"
        );
        assert_eq!(
            refused("[geometry]\nsafety_plane_z_m = -5.0\n"),
            "geometry.safety_plane_z_m"
        );
    }

    #[test]
    fn the_cell_s_calibrated_geometry_replaces_the_workcell_s() {
        let workcell = Workcell::default();
        let text = "[geometry]\nbasket_min_m = [-1.0, 0.65]\nbasket_max_m = [-0.5, 1.15]\n\
                    safety_plane_z_m = 0.01\n";
        let calibrated = CellFile::from_toml(text, &workcell)
            .unwrap()
            .workcell(&workcell);
        assert_eq!(calibrated.cell.basket.min, Point2::new(-1.0, 0.65));
        assert_eq!(calibrated.cell.basket.max, Point2::new(-0.5, 1.15));
        assert_eq!(calibrated.cell.safety_plane_z_m, 0.01);
        assert_eq!(calibrated.cell.table, workcell.cell.table);
        assert_eq!(calibrated.arm, workcell.arm);
    }

    #[test]
    fn a_table_top_below_the_base_is_the_world_s_zero_the_arm_raised_over_it() {
        let workcell = Workcell::default();
        let text = "[geometry]\ntable_top_z_m = -0.1\nbasket_rim_z_m = 0.05\n\
                    safety_plane_z_m = -0.09\n";
        let calibrated = CellFile::from_toml(text, &workcell)
            .unwrap()
            .workcell(&workcell);
        // Heights are the table top's: the rim 15 cm above it, the safety plane 1 cm.
        assert!((calibrated.cell.basket_rim_z_m - 0.15).abs() < 1e-12);
        assert!((calibrated.cell.safety_plane_z_m - 0.01).abs() < 1e-12);
        let q = blindgrasp_model::ur10e::Ur10e::HOME;
        let (on_table, on_base) = (calibrated.arm.flange_pose(&q), workcell.arm.flange_pose(&q));
        let raised = on_table.translation.vector - on_base.translation.vector;
        assert!((raised - nalgebra::Vector3::new(0.0, 0.0, 0.1)).norm() < 1e-12);
        assert!(
            (calibrated.arm.shoulder_height_m() - workcell.arm.shoulder_height_m() - 0.1).abs()
                < 1e-12
        );
        let back = calibrated.arm.inverse_nearest(&on_table, &q).unwrap();
        assert!(back.distance(&q) < 1e-9, "IK round-trips on the raised arm");
    }
}

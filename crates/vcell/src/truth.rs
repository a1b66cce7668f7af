//! The simulator's truth behind a virtual cell, kept in a file: where each object is and how
//! it ended — in the basket, on the floor, still on the table — so a run through the network
//! is judged as an in-process one is, by what really happened.

use std::path::Path;

use serde::Serialize;

use blindgrasp_hardware::Robot;
use blindgrasp_sim::SimRobot;

/// Every object's end, at the simulator's time.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Truth {
    pub time_s: f64,
    pub objects: Vec<ObjectEnd>,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ObjectEnd {
    pub kind: String,
    /// Its centre now, m.
    pub x: f64,
    pub y: f64,
    pub z: f64,
    /// Its up axis from vertical.
    pub tilt_deg: f64,
    pub in_basket: bool,
    pub off_table: bool,
}

pub fn of(robot: &SimRobot) -> Truth {
    Truth {
        time_s: robot.time_s(),
        objects: robot
            .objects()
            .into_iter()
            .map(|o| {
                let at = o.pose.translation.vector;
                ObjectEnd {
                    kind: o.kind.name().to_owned(),
                    x: at.x,
                    y: at.y,
                    z: at.z,
                    tilt_deg: o.tilt_rad.to_degrees(),
                    in_basket: o.in_basket,
                    off_table: o.off_table,
                }
            })
            .collect(),
    }
}

/// `truth` as JSON at `path`, whole or not at all: written beside it, then renamed.
pub fn write(truth: &Truth, path: &Path) -> std::io::Result<()> {
    let text = serde_json::to_string_pretty(truth).map_err(std::io::Error::other)?;
    let partial = path.with_extension("json.partial");
    std::fs::write(&partial, text)?;
    std::fs::rename(&partial, path)
}

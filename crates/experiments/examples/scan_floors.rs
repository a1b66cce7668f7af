//! How low the rough scan's lowered arm sweeps: the lowest point of the robot's underside
//! (pads, capsules, gripper; `model::clearance::underside_over_table`) over the table in
//! every 5 cm ring from the base axis, the arm pointing along +y, for a method's scan (map
//! unless named).
//!
//! ```sh
//! cargo run --release -p blindgrasp-experiments --example scan_floors [-- METHOD]
//! ```

use std::f64::consts::FRAC_PI_2;

use blindgrasp_method::presets::Method;
use blindgrasp_model::clearance::underside_over_table;
use blindgrasp_model::workcell::Workcell;

const RING_M: f64 = 0.05;

fn main() {
    let name = std::env::args().nth(1).unwrap_or_else(|| "map".into());
    let Some(scan) = Method::named(&name).and_then(|m| m.config.scan) else {
        eprintln!("no skin method named {name}: paper, tuned or map");
        std::process::exit(2);
    };
    let cell = Workcell::default();
    let frames = cell.arm.link_frames(&scan.lowered().at(FRAC_PI_2));
    let mut floors: Vec<f64> = Vec::new();
    for p in underside_over_table(&cell, &frames, 0.0) {
        let ring = (p.xy().coords.norm() / RING_M) as usize;
        if floors.len() <= ring {
            floors.resize(ring + 1, f64::INFINITY);
        }
        floors[ring] = floors[ring].min(p.z);
    }
    println!("| from the base axis | lowest point over the table |");
    println!("|---|---|");
    for (ring, floor_m) in floors.iter().enumerate().filter(|(_, z)| z.is_finite()) {
        let from_m = ring as f64 * RING_M;
        println!("| {from_m:.2}–{:.2} m | {floor_m:.3} m |", from_m + RING_M);
    }
}

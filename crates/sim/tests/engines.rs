//! The two engines on the same scenario: the bench script's every stop, side by side.
#![cfg(feature = "mujoco")]

use std::sync::Arc;

use blindgrasp_hardware::StopCause;
use blindgrasp_model::workcell::Workcell;
use blindgrasp_model::world::World;
use blindgrasp_sim::bench::run_bench;
use blindgrasp_sim::{Engine, SimConfig};

/// The same stops, of the same kinds, in the same order, each within 1 % of the simulated
/// time of the other engine's. They are not identical: where an arm link wedges an object
/// against the table MuJoCo pushes it out faster (docs/workcell.md, "The second engine").
#[test]
fn the_bench_scenario_stops_alike_in_both_engines() {
    let workcell = Arc::new(Workcell::default());
    let report = |engine| {
        let config = SimConfig {
            engine,
            ..SimConfig::default()
        };
        run_bench(&workcell, &World::physical(), config).expect("the scenario runs")
    };
    let (rapier, mujoco) = (report(Engine::Rapier), report(Engine::Mujoco));
    assert_eq!(rapier.stops.len(), mujoco.stops.len());
    let tolerance_s = 0.01 * rapier.sim_time_s;
    for (a, b) in rapier.stops.iter().zip(&mujoco.stops) {
        let kind = |cause: &StopCause| std::mem::discriminant(cause);
        assert_eq!(kind(&a.cause), kind(&b.cause), "{a:?} / {b:?}");
        assert!((a.time_s - b.time_s).abs() < tolerance_s, "{a:?} / {b:?}");
    }
    assert!((rapier.sim_time_s - mujoco.sim_time_s).abs() < tolerance_s);
    assert_eq!((mujoco.collision_stops, mujoco.force_limit_stops), (0, 0));
}

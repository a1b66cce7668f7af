//! The fixed scenario behind `blindgrasp bench`: simulator throughput on a mix of free-space
//! motion and contact, as a run of the method has.
//!
//! The five YCB objects stand in a row at y = 0.6. The stretched arm is lowered onto the row
//! at seven pan angles (stopping on the skin), then the tool sweeps the row at 4.5 cm with
//! force detection, pushing objects, until 60 s of simulated time have passed. Sensors are
//! read at their rates throughout.

use std::f64::consts::PI;
use std::time::Instant;

use nalgebra::{Point3, Translation3, Vector2, Vector3};

use blindgrasp_hardware::{
    Detection, HardwareError, JointMoveSettings, LinearMoveSettings, MotionOutcome, Robot, StopWhen,
};
use blindgrasp_model::Pose;
use blindgrasp_model::gripper::tool_down;
use blindgrasp_model::objects::{ObjectKind, ObjectModel};
use blindgrasp_model::scene::{PlacedObject, Scene, SensorSettings};
use blindgrasp_model::ur10e::Ur10e;
use blindgrasp_model::workcell::Workcell;
use blindgrasp_model::world::World;
use std::sync::Arc;

use crate::{SimConfig, SimRobot, StageTimes};

pub const BENCH_SIM_TIME_S: f64 = 60.0;

#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct BenchReport {
    pub sim_time_s: f64,
    pub wall_time_s: f64,
    /// Simulated seconds per wall-clock second.
    pub real_time_factor: f64,
    pub physics_steps: u64,
    /// Solver steps per wall-clock second.
    pub steps_per_s: f64,
    /// Share of simulated time covered by the free-space fast path.
    pub free_space_fraction: f64,
    pub skin_samples: u64,
    pub ft_samples: u64,
    /// The same script over an empty table: what free-space motion costs.
    pub empty_table_real_time_factor: f64,
    /// The contact scenario's wall time by stage of the motion loop.
    pub stages: StageTimes,
    /// Its collision and force-limit protective stops.
    pub collision_stops: u64,
    pub force_limit_stops: u64,
    /// Every stop of the contact scenario, in order: what fired, when and where. Two engines
    /// are compared on these, stop by stop.
    pub stops: Vec<Detection>,
}

pub fn bench_scene() -> Scene {
    Scene {
        seed: 7,
        // One round of the script lasts up to ~50 s; the last one may run past the minute.
        time_limit_s: BENCH_SIM_TIME_S * 3.0,
        objects: ObjectKind::YCB
            .iter()
            .enumerate()
            .map(|(i, kind)| {
                let model = ObjectModel::ycb(*kind).expect("a YCB kind");
                PlacedObject::at(model, -0.3 + 0.15 * i as f64, 0.6, 0.0)
            })
            .collect(),
        sensors: SensorSettings::default(),
    }
}

/// Runs the scenario in `workcell` and `world` with `config`, then the same script over an
/// empty table.
pub fn run_bench(
    workcell: &Arc<Workcell>,
    world: &World,
    config: SimConfig,
) -> Result<BenchReport, HardwareError> {
    let started = Instant::now();
    let (robot, stops) = run_script(&bench_scene(), workcell, world, config)?;
    let wall_time_s = started.elapsed().as_secs_f64();
    let empty_started = Instant::now();
    let (empty, _) = run_script(
        &Scene {
            objects: Vec::new(),
            ..bench_scene()
        },
        workcell,
        world,
        config,
    )?;
    let empty_table_real_time_factor = empty.time_s() / empty_started.elapsed().as_secs_f64();
    let stats = robot.stats();
    let sim_time_s = robot.time_s();
    Ok(BenchReport {
        sim_time_s,
        wall_time_s,
        real_time_factor: sim_time_s / wall_time_s,
        physics_steps: stats.physics_steps,
        steps_per_s: stats.physics_steps as f64 / wall_time_s,
        free_space_fraction: stats.free_space_ticks as f64
            / (stats.free_space_ticks + stats.physics_steps).max(1) as f64,
        skin_samples: stats.skin_samples,
        ft_samples: stats.ft_samples,
        empty_table_real_time_factor,
        stages: robot.stage_times(),
        collision_stops: stats.collision_stops,
        force_limit_stops: stats.force_limit_stops,
        stops,
    })
}

/// The scripted session, until the simulated minute is over, and every stop it made.
fn run_script(
    scene: &Scene,
    workcell: &Arc<Workcell>,
    world: &World,
    config: SimConfig,
) -> Result<(SimRobot, Vec<Detection>), HardwareError> {
    let mut stops = Vec::new();
    let mut note = |outcome: MotionOutcome| stops.extend(outcome.detection);
    let start = Ur10e::stretched(PI / 2.0, 0.4);
    let mut robot = SimRobot::new(scene, workcell, world, config, start)?;
    let descent = JointMoveSettings {
        speed_rad_s: 0.3,
        accel_rad_s2: 1.4,
    };
    while robot.time_s() < BENCH_SIM_TIME_S {
        for step in 0..7 {
            let pan = PI / 2.0 - 0.3 + 0.1 * step as f64;
            robot.move_joints(
                Ur10e::stretched(pan, 0.4),
                JointMoveSettings::default(),
                StopWhen::NEVER,
            )?;
            note(robot.move_joints(Ur10e::stretched(pan, 0.0), descent, StopWhen::skin())?);
            robot.move_joints(Ur10e::stretched(pan, 0.4), descent, StopWhen::NEVER)?;
        }
        robot.move_joints(Ur10e::HOME, JointMoveSettings::default(), StopWhen::NEVER)?;
        let tcp = |x: f64, z: f64| {
            Pose::from_parts(Translation3::new(x, 0.6, z), tool_down(Vector2::y()))
                * robot.gripper_model().flange_from_tcp().inverse()
        };
        let above = robot
            .arm()
            .inverse_nearest(&tcp(0.4, 0.25), &robot.joints())
            .map_err(blindgrasp_hardware::PlanError::from)?;
        robot.move_joints(above, JointMoveSettings::default(), StopWhen::NEVER)?;
        let slow = LinearMoveSettings::at_speed(0.1);
        robot.move_linear(Point3::new(0.4, 0.6, 0.045), slow, StopWhen::NEVER)?;
        note(robot.move_linear(
            Point3::new(-0.4, 0.6, 0.045),
            LinearMoveSettings::at_speed(0.05),
            StopWhen::force_against(-Vector3::x(), 3.0),
        )?);
        let up = Point3::from(robot.tcp_pose().translation.vector + Vector3::z() * 0.2);
        robot.move_linear(up, slow, StopWhen::NEVER)?;
        robot.move_joints(
            Ur10e::stretched(PI / 2.0, 0.4),
            JointMoveSettings::default(),
            StopWhen::NEVER,
        )?;
    }
    Ok((robot, stops))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_bench_scenario_runs_its_simulated_minute_and_touches_things() {
        let report = run_bench(
            &Arc::new(Workcell::default()),
            &World::physical(),
            SimConfig::default(),
        )
        .unwrap();
        assert!(report.sim_time_s >= BENCH_SIM_TIME_S);
        // Sensors at their rates: 30 Hz skin, 500 Hz F/T, over the whole run.
        let expected_skin = report.sim_time_s * 30.0;
        assert!((report.skin_samples as f64 - expected_skin).abs() < 2.0);
        assert!((report.ft_samples as f64 - report.sim_time_s * 500.0).abs() < 2.0);
        // Both regimes are exercised.
        assert!(report.physics_steps > 1000);
        assert!(report.free_space_fraction > 0.05 && report.free_space_fraction < 0.95);
        // A pass through the motion loop for every solver step and every free-space jump.
        assert!(report.stages.passes > report.physics_steps);
    }
}

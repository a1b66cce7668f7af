//! One run: a scene, a method, a seed → the run result (fields documented in the README).

use std::time::Instant;

use serde::Serialize;

use blindgrasp_hardware::Robot;

use crate::judge::{Judge, Outcome, Problem, Sample, Story, Watched, attribute};
use blindgrasp_hardware::tap::Tap;
use blindgrasp_method::{Method, Observer, RunEnd, TimedEvent};
use blindgrasp_model::scene::{Scene, SensorSettings};
use blindgrasp_model::ur10e::Ur10e;
use blindgrasp_model::workcell::Workcell;
use blindgrasp_model::world::World;
use blindgrasp_sim::{SimConfig, SimRobot};
use std::sync::Arc;

/// The simulated cell a run stands in: the workcell (built once), the world's physics and the
/// simulator's own settings.
#[derive(Debug, Clone, PartialEq)]
pub struct Simulation {
    pub workcell: Arc<Workcell>,
    pub world: World,
    pub config: SimConfig,
}

impl Simulation {
    /// `workcell` in `world`, with the simulator's default settings.
    pub fn new(workcell: &Arc<Workcell>, world: World) -> Simulation {
        Simulation {
            workcell: Arc::clone(workcell),
            world,
            config: SimConfig::default(),
        }
    }
}

/// What became of one object.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ObjectResult {
    pub kind: String,
    /// As placed.
    pub x: f64,
    pub y: f64,
    pub yaw_deg: f64,
    /// Placed lying (said only when it was).
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub lying: bool,
    /// A centre estimate was made for it.
    pub found: bool,
    /// When the method first met it: a touched pad's footprint held it, or (without the skin)
    /// an estimate went to it. The order objects were met in, as measured.
    pub met_s: Option<f64>,
    pub in_basket: bool,
    pub grasp_attempts: usize,
    /// First estimated centre against the true centre at that moment, m.
    pub localization_error_m: Option<f64>,
    /// Where the object's centre really was at that first estimate.
    pub true_centre_at_estimate: Option<[f64; 2]>,
    pub time_in_basket_s: Option<f64>,
    /// It reached the basket without being let go over it: pushed off the table (the basket
    /// stands beside the table's +x edge). Counted in the basket all the same, as the paper
    /// counts what ends there; said here so it is not mistaken for a grasp.
    pub pushed_in: bool,
    /// It ended on the floor: pushed or dropped off the table, not into the basket.
    pub off_table: bool,
    /// How it ended, and the first thing that went wrong with it (`judge::Cause`), with the
    /// phase, the motion and the object the method was handling then.
    pub outcome: Outcome,
    pub problem: Option<Problem>,
    /// Where it ended.
    pub final_x: f64,
    pub final_y: f64,
    pub final_z: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RunResult {
    /// The method's name and the hash of its parameters: `blindgrasp method show NAME` prints
    /// a named method's, and `--out` folders keep the TOML of the ones they ran.
    pub method: String,
    pub method_hash: String,
    /// The physical world's name and the hash of its values (`blindgrasp world show NAME`).
    pub world: String,
    pub world_hash: String,
    /// The physics engine that ran it (`blindgrasp_sim::Engine::name`).
    pub engine: String,
    /// The commit the binary was built from (`-dirty`: with uncommitted changes).
    pub commit: String,
    /// The scene's sensor noise and faults.
    pub sensors: SensorSettings,
    pub seed: u64,
    pub sim_time_s: f64,
    pub wall_time_s: f64,
    pub objects_total: usize,
    pub objects_in_basket: usize,
    /// In the basket because the gripper let them go there (not pushed in): the success.
    pub objects_placed: usize,
    pub success_rate: f64,
    /// `None` when the run ended normally (scan completed or time limit reached).
    pub failure: Option<String>,
    pub end: RunEnd,
    /// Lowest point any arm link reached above the table, m (the gripper not included).
    pub lowest_arm_point_m: f64,
    /// Simulator ticks with a joint commanded outside its limits.
    pub ticks_outside_joint_limits: u64,
    /// Protective stops: a robot part met the table or the basket (a crash on the real cell),
    /// or the force on the tool or an arm link passed the safety limit.
    pub collision_stops: u64,
    pub force_limit_stops: u64,
    pub objects: Vec<ObjectResult>,
    pub timeline: Vec<TimedEvent>,
}

/// Every object of `scene` where it was placed, nothing yet known about it.
fn as_placed(scene: &Scene) -> Vec<ObjectResult> {
    scene
        .objects
        .iter()
        .map(|o| ObjectResult {
            kind: o.model.kind.name().to_string(),
            x: o.x_m,
            y: o.y_m,
            yaw_deg: o.yaw_rad.to_degrees(),
            lying: o.lying,
            found: false,
            met_s: None,
            in_basket: false,
            grasp_attempts: 0,
            localization_error_m: None,
            true_centre_at_estimate: None,
            time_in_basket_s: None,
            pushed_in: false,
            off_table: false,
            outcome: Outcome::StandingOnTable,
            problem: None,
            final_x: o.x_m,
            final_y: o.y_m,
            final_z: 0.0,
        })
        .collect()
}

/// Object `i`'s result from the run's samples and story.
fn judged(result: &mut ObjectResult, i: usize, samples: &[Sample], story: &Story, timed_out: bool) {
    let (outcome, problem) = attribute(i, samples, story, timed_out);
    let last = samples.last().expect("a first sample").objects[i];
    result.found = story.first_error_m[i].is_some();
    result.met_s = story.met_s[i];
    result.localization_error_m = story.first_error_m[i];
    result.true_centre_at_estimate = story.truth_at_first_estimate[i];
    result.grasp_attempts = story.attempts[i];
    result.time_in_basket_s = samples
        .iter()
        .find(|s| s.objects[i].in_basket)
        .map(|s| s.time_s);
    result.in_basket = last.in_basket;
    result.pushed_in = outcome == Outcome::PushedIntoBasket;
    result.off_table = last.off_table;
    (result.final_x, result.final_y, result.final_z) = (last.xy.x, last.xy.y, last.z_m);
    result.outcome = outcome;
    result.problem = problem;
}

/// The result of a run that could not be run (`reason`): every object where it was placed.
pub fn failed_run(
    scene: &Scene,
    simulation: &Simulation,
    method: &Method,
    reason: String,
) -> RunResult {
    let objects = as_placed(scene);
    let world = &simulation.world;
    RunResult {
        method: method.name.clone(),
        method_hash: method.parameters_hash(),
        world: world.name.clone(),
        world_hash: world.parameters_hash(),
        engine: simulation.config.engine.name().to_string(),
        commit: COMMIT.to_string(),
        sensors: scene.sensors,
        seed: scene.seed,
        sim_time_s: 0.0,
        wall_time_s: 0.0,
        objects_total: objects.len(),
        objects_in_basket: 0,
        objects_placed: 0,
        success_rate: if objects.is_empty() { 1.0 } else { 0.0 },
        failure: Some(reason.clone()),
        end: RunEnd::Failed { reason },
        lowest_arm_point_m: f64::NAN,
        ticks_outside_joint_limits: 0,
        collision_stops: 0,
        force_limit_stops: 0,
        objects,
        timeline: Vec::new(),
    }
}

/// The commit this binary was built from.
pub const COMMIT: &str = env!("BLINDGRASP_COMMIT");

/// Runs `method` on `scene` in `simulation`.
pub fn run_scene(scene: &Scene, simulation: &Simulation, method: &Method) -> RunResult {
    run_observed(scene, simulation, method, None, &mut ())
}

/// As [`run_scene`], the simulator's samples also handed to `tap` and the method's events to
/// `observer` (a recording): they watch, they do not change the run.
pub(crate) fn run_observed<O: Observer<Watched>>(
    scene: &Scene,
    simulation: &Simulation,
    method: &Method,
    tap: Option<Box<dyn Tap>>,
    observer: &mut O,
) -> RunResult {
    let started = Instant::now();
    let mut objects = as_placed(scene);
    let Simulation {
        workcell,
        world,
        config,
    } = simulation;
    let robot = match SimRobot::tapped(scene, workcell, world, *config, Ur10e::HOME, tap) {
        Ok(robot) => robot,
        Err(e) => return failed_run(scene, simulation, method, e.to_string()),
    };
    let mut watched = Watched::new(robot, scene);
    let mut observers = (Judge::new(objects.len()), observer);
    let log = blindgrasp_method::run(&mut watched, &method.config, &mut observers);
    let judge = observers.0;
    let timed_out = log.end == RunEnd::TimeLimit;
    for (i, result) in objects.iter_mut().enumerate() {
        judged(result, i, &watched.samples, &judge.story, timed_out);
    }
    let (sim_time_s, stats) = (watched.robot.time_s(), watched.robot.stats());
    let objects_in_basket = objects.iter().filter(|o| o.in_basket).count();
    let objects_placed = objects
        .iter()
        .filter(|o| o.outcome == Outcome::Placed)
        .count();
    let objects_total = objects.len();
    let failure = match &log.end {
        RunEnd::Failed { reason } => Some(reason.clone()),
        _ => None,
    };
    RunResult {
        method: method.name.clone(),
        method_hash: method.parameters_hash(),
        world: world.name.clone(),
        world_hash: world.parameters_hash(),
        engine: config.engine.name().to_string(),
        commit: COMMIT.to_string(),
        sensors: scene.sensors,
        seed: scene.seed,
        sim_time_s,
        wall_time_s: started.elapsed().as_secs_f64(),
        objects_total,
        objects_in_basket,
        objects_placed,
        success_rate: if objects_total == 0 {
            1.0
        } else {
            objects_placed as f64 / objects_total as f64
        },
        failure,
        end: log.end,
        lowest_arm_point_m: stats.lowest_arm_point_m,
        ticks_outside_joint_limits: stats.ticks_outside_joint_limits,
        collision_stops: stats.collision_stops,
        force_limit_stops: stats.force_limit_stops,
        objects,
        timeline: log.timeline,
    }
}

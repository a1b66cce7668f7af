//! One run: a scene, a method, a seed → the run result (fields documented in the README).

use std::time::Instant;

use nalgebra::Point2;
use serde::Serialize;

use blindgrasp_hardware::Robot;
use blindgrasp_method::{Event, Method, Observer, RunEnd, TimedEvent};
use blindgrasp_model::scene::{Scene, SensorSettings};
use blindgrasp_model::ur10e::Ur10e;
use blindgrasp_model::workcell::Workcell;
use blindgrasp_sim::{SimConfig, SimRobot};
use std::sync::Arc;

/// What became of one object.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ObjectResult {
    pub kind: String,
    /// As placed.
    pub x: f64,
    pub y: f64,
    pub yaw_deg: f64,
    /// A centre estimate was made for it.
    pub found: bool,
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
    /// The commit the binary was built from (`-dirty`: with uncommitted changes).
    pub commit: String,
    /// The scene's sensor noise and faults.
    pub sensors: SensorSettings,
    pub seed: u64,
    pub sim_time_s: f64,
    pub wall_time_s: f64,
    pub objects_total: usize,
    pub objects_in_basket: usize,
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

/// Follows the run with the truth at hand: which object each estimate and grasp was about,
/// and when each object reached the basket.
struct Judge {
    objects: Vec<ObjectResult>,
    /// The object the current grasps are aimed at.
    target: Option<usize>,
    /// When the gripper last let go over the basket.
    last_release_s: Option<f64>,
}

/// An object that reaches the basket this soon after a release was placed there.
const PLACED_WITHIN_S: f64 = 3.0;

impl Judge {
    fn note_basket(&mut self, robot: &SimRobot, time_s: f64) {
        let placed = self
            .last_release_s
            .is_some_and(|released| time_s - released <= PLACED_WITHIN_S);
        for (result, truth) in self.objects.iter_mut().zip(robot.objects()) {
            if truth.in_basket && result.time_in_basket_s.is_none() {
                result.time_in_basket_s = Some(time_s);
                result.pushed_in = !placed;
            }
        }
    }
}

impl Observer<SimRobot> for Judge {
    fn on_event(&mut self, robot: &SimRobot, event: &TimedEvent) {
        match &event.event {
            Event::CentreEstimate { centre, .. } => {
                let nearest = robot
                    .objects()
                    .iter()
                    .enumerate()
                    .filter(|(_, o)| !o.in_basket)
                    .map(|(i, o)| {
                        let p = o.pose.translation.vector;
                        (i, Point2::new(p.x, p.y))
                    })
                    .min_by(|a, b| (a.1 - centre).norm().total_cmp(&(b.1 - centre).norm()));
                self.target = nearest.map(|(i, _)| i);
                if let Some((i, truth)) = nearest {
                    let result = &mut self.objects[i];
                    result.found = true;
                    if result.localization_error_m.is_none() {
                        result.localization_error_m = Some((truth - centre).norm());
                        result.true_centre_at_estimate = Some([truth.x, truth.y]);
                    }
                }
            }
            Event::GraspAttempt { .. } => {
                if let Some(i) = self.target {
                    self.objects[i].grasp_attempts += 1;
                }
            }
            Event::Released => self.last_release_s = Some(event.time_s),
            _ => {}
        }
        self.note_basket(robot, event.time_s);
    }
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
            found: false,
            in_basket: false,
            grasp_attempts: 0,
            localization_error_m: None,
            true_centre_at_estimate: None,
            time_in_basket_s: None,
            pushed_in: false,
            off_table: false,
            final_x: o.x_m,
            final_y: o.y_m,
            final_z: 0.0,
        })
        .collect()
}

/// The result of a run that could not be run (`reason`): every object where it was placed.
pub fn failed_run(scene: &Scene, method: &Method, reason: String) -> RunResult {
    let objects = as_placed(scene);
    RunResult {
        method: method.name.clone(),
        method_hash: method.parameters_hash(),
        commit: COMMIT.to_string(),
        sensors: scene.sensors,
        seed: scene.seed,
        sim_time_s: 0.0,
        wall_time_s: 0.0,
        objects_total: objects.len(),
        objects_in_basket: 0,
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

/// Runs `method` on `scene` in the simulated `workcell`.
pub fn run_scene(
    scene: &Scene,
    workcell: &Arc<Workcell>,
    method: &Method,
    sim: SimConfig,
) -> RunResult {
    let started = Instant::now();
    let mut judge = Judge {
        objects: as_placed(scene),
        target: None,
        last_release_s: None,
    };
    let (log, sim_time_s, truth, stats) = match SimRobot::new(scene, workcell, sim, Ur10e::HOME) {
        Ok(mut robot) => {
            let log = blindgrasp_method::run(&mut robot, &method.config, &mut judge);
            judge.note_basket(&robot, robot.time_s());
            (log, robot.time_s(), robot.objects(), Some(robot.stats()))
        }
        Err(e) => (
            blindgrasp_method::RunLog {
                end: RunEnd::Failed {
                    reason: e.to_string(),
                },
                timeline: Vec::new(),
            },
            0.0,
            Vec::new(),
            None,
        ),
    };
    let mut objects = judge.objects;
    for (result, truth) in objects.iter_mut().zip(&truth) {
        let p = truth.pose.translation.vector;
        result.in_basket = truth.in_basket;
        result.off_table = truth.off_table;
        (result.final_x, result.final_y, result.final_z) = (p.x, p.y, p.z);
    }
    let objects_in_basket = objects.iter().filter(|o| o.in_basket).count();
    let objects_total = objects.len();
    let failure = match &log.end {
        RunEnd::Failed { reason } => Some(reason.clone()),
        _ => None,
    };
    RunResult {
        method: method.name.clone(),
        method_hash: method.parameters_hash(),
        commit: COMMIT.to_string(),
        sensors: scene.sensors,
        seed: scene.seed,
        sim_time_s,
        wall_time_s: started.elapsed().as_secs_f64(),
        objects_total,
        objects_in_basket,
        success_rate: if objects_total == 0 {
            1.0
        } else {
            objects_in_basket as f64 / objects_total as f64
        },
        failure,
        end: log.end,
        lowest_arm_point_m: stats.map_or(f64::NAN, |s| s.lowest_arm_point_m),
        ticks_outside_joint_limits: stats.map_or(0, |s| s.ticks_outside_joint_limits),
        collision_stops: stats.map_or(0, |s| s.collision_stops),
        force_limit_stops: stats.map_or(0, |s| s.force_limit_stops),
        objects,
        timeline: log.timeline,
    }
}

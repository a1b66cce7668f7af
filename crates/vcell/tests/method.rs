//! The method end to end through the network: `map` on the virtual cell through
//! `RealRobot` (RTDE, the RG6's Modbus, the skin's TCPROS) places what the same method places
//! in process on the same scene, and finds each object where it does.

mod support;

use std::sync::Arc;

use blindgrasp_method::{Event, Method, RunEnd, RunLog};
use blindgrasp_model::objects::{ObjectKind, ObjectModel};
use blindgrasp_model::scene::{PlacedObject, Scene};
use blindgrasp_model::ur10e::Ur10e;
use blindgrasp_model::workcell::Workcell;
use blindgrasp_model::world::World;
use blindgrasp_sim::{SimConfig, SimRobot};
use blindgrasp_vcell::{Served, SharedCell};
use nalgebra::Point2;
use support::{serve_lock_stepped, serve_robot};

/// The virtual controller's clock against the wall's: fast, and slow enough for the host's
/// reactions (its reader and the gripper's polls keep wall time) to come within a cycle or
/// two.
const TIME_SCALE: f64 = 20.0;
/// Lock-stepped, the host paces the clock; this only caps it.
const LOCK_STEPPED_TIME_SCALE: f64 = 1000.0;

fn simulator(scene: &Scene, workcell: &Arc<Workcell>) -> SimRobot {
    SimRobot::new(
        scene,
        workcell,
        &World::physical(),
        SimConfig::default(),
        Ur10e::HOME,
    )
    .unwrap()
}

/// Which objects ended in the basket, and the method's log.
fn in_process(scene: &Scene) -> (Vec<bool>, RunLog) {
    let workcell = Arc::new(Workcell::default());
    let mut robot = simulator(scene, &workcell);
    let log = blindgrasp_method::run(&mut robot, &Method::named("map").unwrap().config, &mut ());
    (robot.objects().iter().map(|o| o.in_basket).collect(), log)
}

fn networked(scene: &Scene) -> (Vec<bool>, RunLog) {
    let workcell = Arc::new(Workcell::default());
    run_through(
        serve_robot(simulator(scene, &workcell), TIME_SCALE),
        &workcell,
    )
}

/// As [`networked`], the virtual controller's clock moved only as the host reads it.
fn lock_stepped(scene: &Scene) -> (Vec<bool>, RunLog) {
    let workcell = Arc::new(Workcell::default());
    let served = serve_lock_stepped(simulator(scene, &workcell), LOCK_STEPPED_TIME_SCALE);
    run_through(served, &workcell)
}

fn run_through(
    (served, cell): (Served, SharedCell),
    workcell: &Arc<Workcell>,
) -> (Vec<bool>, RunLog) {
    let cell_file = served.cell_file(workcell);
    let mut robot = cell_file.connect(Arc::clone(workcell)).unwrap();
    robot
        .start_program(cell_file.script_address().unwrap())
        .unwrap();
    let log = blindgrasp_method::run(&mut robot, &Method::named("map").unwrap().config, &mut ());
    let placed = cell.lock().unwrap().robot().objects();
    (placed.iter().map(|o| o.in_basket).collect(), log)
}

/// Where the method's grasps aimed, in order.
fn grasp_centres(log: &RunLog) -> Vec<Point2<f64>> {
    log.timeline
        .iter()
        .filter_map(|e| match &e.event {
            Event::GraspAttempt { pose, .. } => Some(pose.centre),
            _ => None,
        })
        .collect()
}

/// `objects` cleared in process and through the network (`through`: free-running or
/// lock-stepped) to the same outcome, each grasp aimed within 5 mm of the other's.
fn same_run_through_the_network(
    objects: Vec<PlacedObject>,
    through: fn(&Scene) -> (Vec<bool>, RunLog),
) {
    let scene = Scene {
        objects,
        ..Scene::default()
    };
    let (placed_here, log_here) = in_process(&scene);
    let (placed_there, log_there) = through(&scene);
    assert_eq!(log_there.end, RunEnd::Completed, "{:?}", log_there.end);
    assert_eq!(log_here.end, RunEnd::Completed);
    // Each scene is one the method clears in process: the comparison is of whole successes.
    assert!(placed_here.iter().all(|p| *p), "{placed_here:?}");
    assert_eq!(placed_there, placed_here);
    let (here, there) = (grasp_centres(&log_here), grasp_centres(&log_there));
    assert_eq!(here.len(), there.len(), "{here:?} against {there:?}");
    for (a, b) in here.iter().zip(&there) {
        assert!((a - b).norm() < 0.005, "{a:?} against {b:?}");
    }
}

fn at(kind: ObjectKind, x: f64, y: f64) -> PlacedObject {
    PlacedObject::at(ObjectModel::ycb(kind).unwrap(), x, y, 0.0)
}

#[test]
fn the_empty_table_is_scanned_through_the_network_as_in_process() {
    same_run_through_the_network(vec![], networked);
}

/// Lock-stepped: see the two objects'.
#[test]
fn the_default_scenes_can_is_placed_through_the_network_as_in_process() {
    same_run_through_the_network(Scene::default().objects, lock_stepped);
}

/// Lock-stepped, as the default can's: free-running, a loaded machine (a campaign on both
/// cores) delays the host's reactions enough that a grasp was aimed more than 5 mm off the
/// in-process one (seen for both).
#[test]
fn two_objects_are_placed_through_the_network_as_in_process() {
    let objects = vec![
        at(ObjectKind::ChipsCan, 0.0, 0.6),
        at(ObjectKind::WoodBlock, -0.25, 0.85),
    ];
    same_run_through_the_network(objects, lock_stepped);
}

#[test]
fn a_lock_stepped_run_through_the_network_is_the_same_every_time() {
    let scene = Scene::default();
    let (placed, first) = lock_stepped(&scene);
    assert_eq!(first.end, RunEnd::Completed, "{:?}", first.end);
    assert_eq!(placed, [true]);
    let (placed_again, second) = lock_stepped(&scene);
    assert_eq!(placed_again, placed);
    // Event for event, to the bit of every time and pose.
    let json = |log: &RunLog| serde_json::to_string(log).unwrap();
    assert_eq!(json(&second), json(&first));
}

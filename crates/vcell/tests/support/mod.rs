//! Set-ups the virtual cell's tests share.
#![allow(dead_code)]

use std::net::{SocketAddr, TcpListener};
use std::sync::Arc;

use blindgrasp_model::gripper::tool_down;
use blindgrasp_model::objects::{ObjectKind, ObjectModel};
use blindgrasp_model::scene::{PlacedObject, Scene, SensorSettings};
use blindgrasp_model::ur10e::Ur10e;
use blindgrasp_model::workcell::Workcell;
use blindgrasp_model::world::World;
use blindgrasp_model::{Joints, Pose};
use blindgrasp_real::rtde_server::{CONTROLLER_VERSION, Pace, serve};
use blindgrasp_sim::{SimConfig, SimRobot};
use blindgrasp_vcell::{Served, Serving, SharedCell, VirtualCell, serve_cell};
use nalgebra::{Translation3, Vector2};

/// A simulator with `objects` on the table (a noise-free wrist), its arm at `start`.
pub fn simulator(start: Joints, objects: Vec<PlacedObject>) -> SimRobot {
    let scene = Scene {
        objects,
        sensors: SensorSettings {
            ft_noise_n: 0.0,
            ..SensorSettings::LAB
        },
        ..Scene::default()
    };
    let workcell = Arc::new(Workcell::default());
    SimRobot::new(
        &scene,
        &workcell,
        &World::physical(),
        SimConfig::default(),
        start,
    )
    .unwrap()
}

/// A virtual controller over [`simulator`], serving one RTDE client on a free port of this
/// machine.
pub fn serve_one(start: Joints, objects: Vec<PlacedObject>) -> SocketAddr {
    let listener = TcpListener::bind("127.0.0.1:0").unwrap();
    let address = listener.local_addr().unwrap();
    std::thread::spawn(move || {
        let mut cell = VirtualCell::new(simulator(start, objects));
        cell.start_program();
        let (stream, _) = listener.accept().unwrap();
        let _ = serve(stream, CONTROLLER_VERSION, &mut cell, Pace::REAL_TIME);
    });
    address
}

/// The whole virtual cell over [`simulator`] on free ports of this machine, its clock
/// `time_scale` times the wall's; the cell itself for its truth.
pub fn serve_whole(
    start: Joints,
    objects: Vec<PlacedObject>,
    time_scale: f64,
) -> (Served, SharedCell) {
    serve_robot(simulator(start, objects), time_scale)
}

/// The whole virtual cell over `robot`, as [`serve_whole`].
pub fn serve_robot(robot: SimRobot, time_scale: f64) -> (Served, SharedCell) {
    serve_as(robot, Serving::loopback(time_scale))
}

/// The whole virtual cell over `robot`, its clock moved only by its host, at most `time_scale`
/// times the wall's.
pub fn serve_lock_stepped(robot: SimRobot, time_scale: f64) -> (Served, SharedCell) {
    let mut serving = Serving::loopback(time_scale);
    serving.pace.lock_step = true;
    serve_as(robot, serving)
}

fn serve_as(robot: SimRobot, serving: Serving) -> (Served, SharedCell) {
    let cell = VirtualCell::shared(robot);
    let (sender, served) = std::sync::mpsc::channel();
    let shared = Arc::clone(&cell);
    std::thread::spawn(move || {
        serve_cell(shared, &serving, |s| sender.send(s).unwrap()).unwrap();
    });
    (served.recv().unwrap(), cell)
}

/// A chips can standing at (0, 0.6).
pub fn can() -> PlacedObject {
    PlacedObject::at(
        ObjectModel::ycb(ObjectKind::ChipsCan).unwrap(),
        0.0,
        0.6,
        0.0,
    )
}

/// The joints that put the tool centre at (x, y, z), pointing down.
pub fn tool_down_at(x: f64, y: f64, z: f64) -> Joints {
    let workcell = Workcell::default();
    let tcp = Pose::from_parts(Translation3::new(x, y, z), tool_down(Vector2::x()));
    let flange = tcp * workcell.gripper.flange_from_tcp().inverse();
    workcell.arm.inverse_nearest(&flange, &Ur10e::HOME).unwrap()
}

use blindgrasp_hardware::*;
use blindgrasp_model::objects::{ObjectKind, ObjectModel};
use blindgrasp_model::scene::{PlacedObject, Scene, SensorSettings};
use blindgrasp_model::ur10e::Ur10e;
use blindgrasp_sim::*;

#[test]
fn probe2() {
    for k in ObjectKind::YCB {
        for x in [0.0, 0.2] {
            let scene = Scene {
                seed: 1,
                time_limit_s: 600.0,
                objects: vec![PlacedObject {
                    model: ObjectModel::ycb(k).unwrap(),
                    x_m: x,
                    y_m: 0.6,
                    yaw_rad: 0.0,
                }],
                sensors: SensorSettings {
                    skin_noise: 0.0,
                    skin_dropout: 0.0,
                    ft_noise_n: 0.0,
                },
            };
            let mut robot = SimRobot::new(&scene, SimConfig::default(), Ur10e::HOME).unwrap();
            let b = robot.objects()[0].clone();
            robot.wait(2.0).unwrap();
            let a = robot.objects()[0].clone();
            println!(
                "{:?} x {x} z {:.4} drift {:.5} tilt {:.3}deg  {:?}",
                a.kind,
                a.pose.translation.z,
                (a.pose.translation.vector - b.pose.translation.vector).norm(),
                a.tilt_rad.to_degrees(),
                robot.stats()
            );
        }
    }
}

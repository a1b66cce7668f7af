//! The MuJoCo world (`blindgrasp-sim-mujoco`) as the simulated robot's physics. The shapes the
//! skin and the fast path query are parry's, built from the same parts as the rapier world's
//! colliders and posed where MuJoCo moved the bodies.

use nalgebra::{Point3, Vector3};
use rapier3d::parry::bounding_volume::Aabb;
use rapier3d::parry::shape::SharedShape;

use blindgrasp_model::Pose;
use blindgrasp_model::gripper::Rg6;
use blindgrasp_model::scene::Scene;
use blindgrasp_model::ur10e::LinkFrames;
use blindgrasp_model::workcell::Workcell;
use blindgrasp_model::world::World;
use blindgrasp_sim_mujoco::{MujocoSettings, MujocoWorld};

use crate::config::SimConfig;
use crate::convert::to_engine_pose;
use crate::physics::{
    FINGER_SERVO_GAIN_N_S_M, Finger, Physics, ShapeAt, ShapePose, finger_local_pose, part_shape,
};

pub(crate) struct MujocoPhysics {
    world: MujocoWorld,
    /// Each object's parts: the object's index, the shape, its pose in the object frame.
    object_parts: Vec<(usize, SharedShape, ShapePose)>,
    /// The gripper's body and each finger as boxes.
    palm_box: SharedShape,
    finger_box: SharedShape,
    rg6: Rg6,
}

impl MujocoPhysics {
    /// MuJoCo steps `solver_substeps` times a tick, near contact or not: its contacts' time
    /// constant is tied to its step (`blindgrasp-sim-mujoco`'s MJCF).
    pub fn new(
        scene: &Scene,
        workcell: &Workcell,
        world: &World,
        config: &SimConfig,
        frames: &LinkFrames,
    ) -> Result<MujocoPhysics, String> {
        let steps = config.solver_substeps.max(1);
        let settings = MujocoSettings {
            timestep_s: config.physics_dt_s() / steps as f64,
            finger_servo_gain_n_s_m: FINGER_SERVO_GAIN_N_S_M,
        };
        let mujoco = MujocoWorld::new(scene, workcell, world, frames, &settings, steps)?;
        let object_parts = scene
            .objects
            .iter()
            .enumerate()
            .flat_map(|(i, placed)| {
                placed.model.parts.iter().map(move |part| {
                    let (shape, local) = part_shape(part);
                    (i, shape, to_engine_pose(&local))
                })
            })
            .collect();
        let rg6 = workcell.gripper;
        Ok(MujocoPhysics {
            world: mujoco,
            object_parts,
            palm_box: SharedShape::cuboid(
                rg6.body_half_m.x as f32,
                rg6.body_half_m.y as f32,
                rg6.body_half_m.z as f32,
            ),
            finger_box: SharedShape::cuboid(
                rg6.finger_half_m.x as f32,
                rg6.finger_half_m.y as f32,
                rg6.finger_half_m.z as f32,
            ),
            rg6,
        })
    }
}

impl Physics for MujocoPhysics {
    fn step(&mut self, _substeps: usize) {
        self.world.step();
    }

    fn drive_arm(&mut self, frames: &LinkFrames) {
        self.world.drive_arm(frames);
    }

    fn place_robot(
        &mut self,
        frames: &LinkFrames,
        flange_linear_m_s: &Vector3<f64>,
        flange_angular_rad_s: &Vector3<f64>,
    ) {
        self.world
            .place_robot(frames, flange_linear_m_s, flange_angular_rad_s);
    }

    fn finger_openings_m(&self) -> [f64; 2] {
        self.world.finger_openings_m()
    }

    fn finger_speeds_m_s(&self) -> [f64; 2] {
        self.world.finger_speeds_m_s()
    }

    fn set_finger_motor(&mut self, finger: Finger, speed_m_s: f64, max_force_n: f64) {
        self.world
            .set_finger_motor(finger as usize, speed_m_s, max_force_n);
    }

    fn weld_wrench_on_gripper(&self) -> (Vector3<f64>, Vector3<f64>) {
        self.world.weld_wrench_on_gripper()
    }

    fn arm_contact_force_n(&self) -> f64 {
        self.world.arm_contact_force_n()
    }

    fn fingers_touch_object(&self) -> [bool; 2] {
        self.world.fingers_touch_object()
    }

    fn finger_squeeze_n(&self) -> [f64; 2] {
        self.world.finger_squeeze_n()
    }

    fn set_object_state(
        &mut self,
        i: usize,
        pose: &Pose,
        linear_m_s: &Vector3<f64>,
        angular_rad_s: &Vector3<f64>,
    ) {
        self.world
            .set_object_state(i, pose, linear_m_s, angular_rad_s);
    }

    fn object_centre_of_mass(&self, i: usize) -> Point3<f64> {
        self.world.object_centre_of_mass(i)
    }

    fn finger_contact_frictions(&self) -> Vec<f64> {
        self.world.finger_contact_frictions()
    }

    fn object_pose(&self, i: usize) -> Pose {
        self.world.object_pose(i)
    }

    fn objects_at_rest(&self, config: &SimConfig) -> bool {
        (0..self.world.object_count()).all(|i| {
            let (linear, angular) = self.world.object_speeds(i);
            linear < config.rest_linear_m_s && angular < config.rest_angular_rad_s
        })
    }

    fn object_shapes(&self) -> Box<dyn Iterator<Item = ShapeAt<'_>> + '_> {
        let poses: Vec<ShapePose> = (0..self.world.object_count())
            .map(|i| to_engine_pose(&self.world.object_pose(i)))
            .collect();
        Box::new(
            self.object_parts
                .iter()
                .map(move |(i, shape, local)| ShapeAt {
                    pose: poses[*i] * *local,
                    shape: shape.as_ref(),
                }),
        )
    }

    fn gripper_shapes(&self) -> Box<dyn Iterator<Item = ShapeAt<'_>> + '_> {
        let palm = self.world.palm_pose();
        let openings = self.world.finger_openings_m();
        let body = ShapeAt {
            pose: to_engine_pose(&(palm * Pose::translation(0.0, 0.0, self.rg6.body_centre_z_m))),
            shape: self.palm_box.as_ref(),
        };
        let fingers = Finger::BOTH.map(|finger| {
            let local = finger_local_pose(&self.rg6, finger, openings[finger as usize]);
            ShapeAt {
                pose: to_engine_pose(&(palm * local)),
                shape: self.finger_box.as_ref(),
            }
        });
        Box::new(std::iter::once(body).chain(fingers))
    }

    fn object_aabbs(&mut self) -> Vec<Aabb> {
        self.object_shapes()
            .map(|part| part.shape.compute_aabb(&part.pose))
            .collect()
    }

    fn state_is_finite(&self) -> bool {
        self.world.state_is_finite()
    }

    fn object_speed_m_s(&self, i: usize) -> f64 {
        self.world.object_speeds(i).0
    }

    fn state_bits(&self) -> Vec<u32> {
        self.world.state_bits()
    }

    fn palm_origin(&self) -> Point3<f64> {
        Point3::from(self.world.palm_pose().translation.vector)
    }
}

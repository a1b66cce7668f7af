//! The workcell on MuJoCo 3.17: the second engine behind the simulated robot. Built from the
//! same `model::Workcell`, `Scene` and `World` as the rapier world (`mjcf`), it drives the
//! arm's links along the commanded path (at its speed), welds the RG6 to the flange with two
//! servoed fingers, and lets the objects move. It reads back what the simulated robot needs:
//! the weld's wrench (the wrist F/T), the contacts on the arm and the fingers, the fingers'
//! travel, the objects' state. The sensors themselves are the simulator's, not this crate's.
//!
//! Empty without the `mujoco` feature, so that a workspace build needs no MuJoCo.
#![cfg(feature = "mujoco")]

mod mjcf;

use mujoco_rs::mujoco_c::{_mjtObjBase, mjtConstraint, mjtDisableBit};
use mujoco_rs::prelude::{MjData, MjModel};
use nalgebra::{Point3, Quaternion, Translation3, UnitQuaternion, Vector3};

use blindgrasp_model::Pose;
use blindgrasp_model::scene::Scene;
use blindgrasp_model::ur10e::{Link, LinkFrames};
use blindgrasp_model::workcell::Workcell;
use blindgrasp_model::world::World;

pub use mjcf::MujocoSettings;

/// One MuJoCo step whose contacts, where MuJoCo's native convex collider reports one deeper
/// than anything here can press, come from its other one (libccd's). With several contacts
/// per pair, the native collider of MuJoCo 3.17 can put one on the far face of a box lying
/// flat against a cylinder's side: 15 cm deep for the RG6's body just touching a bleach bottle
/// (the test below), which the solver answers by throwing the bottle off at 20 m/s. The native
/// collider stays the rule: it is MuJoCo's default, and over the bench scenario the one whose
/// stops match rapier's.
fn step_with_sound_contacts(data: &mut MjData<Box<MjModel>>) {
    data.step1();
    if deepest_contact_m(data) > IMPLAUSIBLE_DEPTH_M {
        let native = mjtDisableBit::mjDSBL_NATIVECCD as i32;
        data.model_opt_mut().disableflags |= native;
        data.step1();
        data.model_opt_mut().disableflags &= !native;
    }
    data.step2();
}

/// How far the deepest of the contacts reaches into its geoms, m.
fn deepest_contact_m(data: &MjData<Box<MjModel>>) -> f64 {
    data.contact().iter().map(|c| -c.dist).fold(0.0, f64::max)
}

/// A contact deeper than anything in the cell presses, m. MuJoCo's contacts here have a time
/// constant of two steps (2.1 ms), so a body meeting another at speed v goes in less than
/// v × 2.1 ms: 6 mm for an object dropped from 0.4 m (2.8 m/s), 2 mm for the arm at 1 m/s.
const IMPLAUSIBLE_DEPTH_M: f64 = 0.01;

/// Where a body's coordinates start in `qpos` and `qvel`.
#[derive(Debug, Clone, Copy)]
struct Joint {
    qpos: usize,
    dof: usize,
}

/// The time constant of a finger servo's integral, s: a stalled finger's force rises from
/// the proportional part to the bound in about three of them (rapier's constraint: in one
/// 4 ms step), well inside the 0.1 s the gripper waits stalled before it reports.
const SQUEEZE_TAKE_UP_S: f64 = 0.003;

/// One object: its body and free joint, and its geoms.
struct Object {
    body: usize,
    joint: Joint,
    geoms: std::ops::Range<usize>,
}

pub struct MujocoWorld {
    data: MjData<Box<MjModel>>,
    steps_per_tick: usize,
    timestep_s: f64,
    /// Each link's free joint, and where it was and must be by the end of the tick.
    links: [Joint; 6],
    link_from: [Pose; 6],
    link_to: [Pose; 6],
    palm_body: usize,
    palm_joint: Joint,
    finger_joints: [Joint; 2],
    /// Each finger's motor: the speed it drives toward and the force it may use.
    finger_motors: [(f64, f64); 2],
    /// Each finger servo's integral: the force its contacts have held back, N.
    finger_held_back_n: [f64; 2],
    finger_mass_kg: f64,
    finger_servo_gain_n_s_m: f64,
    finger_geoms: [usize; 2],
    /// The arm's capsule geoms and the link each belongs to.
    arm_geoms: Vec<(usize, Link)>,
    weld: usize,
    objects: Vec<Object>,
}

impl MujocoWorld {
    /// The workcell with the scene's objects in `world`'s physics, the arm at `frames`, the
    /// gripper half open; each tick is `steps_per_tick` MuJoCo steps of `settings.timestep_s`.
    pub fn new(
        scene: &Scene,
        workcell: &Workcell,
        world: &World,
        frames: &LinkFrames,
        settings: &MujocoSettings,
        steps_per_tick: usize,
    ) -> Result<MujocoWorld, String> {
        let xml = mjcf::document(scene, workcell, world, frames, settings);
        let model = MjModel::from_xml_string(&xml).map_err(|e| format!("MuJoCo model: {e}"))?;
        let id = |kind: _mjtObjBase, name: &str| {
            model
                .name_to_id(kind, name)
                .ok_or_else(|| format!("MuJoCo model has no {name}"))
        };
        let body = |name: &str| id(_mjtObjBase::mjOBJ_BODY, name);
        let geom = |name: &str| id(_mjtObjBase::mjOBJ_GEOM, name);
        let joint = |name: &str| {
            let j = id(_mjtObjBase::mjOBJ_JOINT, name)?;
            Ok::<_, String>(Joint {
                qpos: model.jnt_qposadr()[j] as usize,
                dof: model.jnt_dofadr()[j] as usize,
            })
        };
        let mut links = [Joint { qpos: 0, dof: 0 }; 6];
        for link in Link::ALL {
            links[link.index()] = joint(&mjcf::link_body(link))?;
        }
        let mut arm_geoms = Vec::new();
        for (k, capsule) in workcell.capsules.iter().enumerate() {
            arm_geoms.push((geom(&mjcf::arm_geom(k))?, capsule.link));
        }
        let finger_joints = [joint(&mjcf::finger(0))?, joint(&mjcf::finger(1))?];
        let finger_geoms = [geom(&mjcf::finger(0))?, geom(&mjcf::finger(1))?];
        let mut objects = Vec::new();
        for (i, placed) in scene.objects.iter().enumerate() {
            let b = body(&mjcf::object_body(i))?;
            let first = geom(&mjcf::object_geom(i, 0))?;
            objects.push(Object {
                body: b,
                joint: Joint {
                    qpos: model.jnt_qposadr()[model.body_jntadr()[b] as usize] as usize,
                    dof: model.body_dofadr()[b] as usize,
                },
                geoms: first..first + placed.model.parts.len(),
            });
        }
        let palm_body = body(mjcf::PALM)?;
        let palm_joint = joint(mjcf::PALM)?;
        let weld = id(_mjtObjBase::mjOBJ_EQUALITY, mjcf::WELD)?;
        let mut data = MjData::new(Box::new(model));
        let half_open = workcell.gripper.max_opening_m / 2.0;
        for finger in finger_joints {
            data.qpos_mut()[finger.qpos] = half_open;
        }
        data.forward();
        Ok(MujocoWorld {
            data,
            steps_per_tick: steps_per_tick.max(1),
            timestep_s: settings.timestep_s,
            links,
            link_from: frames.poses,
            link_to: frames.poses,
            palm_body,
            palm_joint,
            finger_joints,
            finger_motors: [(0.0, workcell.gripper.max_force_n); 2],
            finger_held_back_n: [0.0; 2],
            finger_mass_kg: workcell.gripper.finger_mass_kg,
            finger_servo_gain_n_s_m: settings.finger_servo_gain_n_s_m,
            finger_geoms,
            arm_geoms,
            weld,
            objects,
        })
    }

    /// One tick: each of its MuJoCo steps starts with the links where the path has them then,
    /// moving at the tick's speed.
    pub fn step(&mut self) {
        let tick_s = self.timestep_s * self.steps_per_tick as f64;
        for s in 0..self.steps_per_tick {
            let along = s as f64 / self.steps_per_tick as f64;
            for k in 0..6 {
                let (from, to) = (self.link_from[k], self.link_to[k]);
                let pose = from.lerp_slerp(&to, along);
                let linear = (to.translation.vector - from.translation.vector) / tick_s;
                let angular = (to.rotation * from.rotation.inverse()).scaled_axis() / tick_s;
                self.set_free_joint(self.links[k], &pose, &linear, &angular);
            }
            for (index, force) in self.finger_forces_n().into_iter().enumerate() {
                self.data.ctrl_mut()[index] = force;
            }
            step_with_sound_contacts(&mut self.data);
        }
        self.link_from = self.link_to;
    }

    /// The link bodies where they must be at the end of the next tick.
    pub fn drive_arm(&mut self, frames: &LinkFrames) {
        self.link_to = frames.poses;
    }

    /// A free joint's body at `pose`, moving with `linear_m_s` (of its frame's origin) and
    /// `angular_rad_s` (world frame).
    fn set_free_joint(
        &mut self,
        joint: Joint,
        pose: &Pose,
        linear_m_s: &Vector3<f64>,
        angular_rad_s: &Vector3<f64>,
    ) {
        let (q, v) = (joint.qpos, joint.dof);
        let position: [f64; 3] = pose.translation.vector.into();
        self.data.qpos_mut()[q..q + 3].copy_from_slice(&position);
        self.data.qpos_mut()[q + 3..q + 7].copy_from_slice(&quat(pose));
        // A free joint's angular velocity is in its body's frame.
        let local = pose.rotation.inverse() * angular_rad_s;
        let twist = [
            linear_m_s.x,
            linear_m_s.y,
            linear_m_s.z,
            local.x,
            local.y,
            local.z,
        ];
        self.data.qvel_mut()[v..v + 6].copy_from_slice(&twist);
    }

    /// The whole robot at `frames` at once, the gripper moving with the flange's twist.
    pub fn place_robot(
        &mut self,
        frames: &LinkFrames,
        linear_m_s: &Vector3<f64>,
        angular_rad_s: &Vector3<f64>,
    ) {
        self.link_from = frames.poses;
        self.link_to = frames.poses;
        for (k, pose) in frames.poses.iter().enumerate() {
            self.set_free_joint(self.links[k], pose, &Vector3::zeros(), &Vector3::zeros());
        }
        self.set_free_joint(self.palm_joint, frames.flange(), linear_m_s, angular_rad_s);
        for finger in self.finger_joints {
            self.data.qvel_mut()[finger.dof] = 0.0;
        }
        self.data.forward();
    }

    /// Each finger's inner face from the centre plane, m.
    pub fn finger_openings_m(&self) -> [f64; 2] {
        self.finger_joints.map(|j| self.data.qpos()[j.qpos])
    }

    /// Each finger's opening speed, m/s (negative while closing).
    pub fn finger_speeds_m_s(&self) -> [f64; 2] {
        self.finger_joints.map(|j| self.data.qvel()[j.dof])
    }

    /// The finger's motor: a target opening speed and the force it may use.
    pub fn set_finger_motor(&mut self, index: usize, speed_m_s: f64, max_force_n: f64) {
        self.finger_motors[index] = (speed_m_s, max_force_n);
    }

    /// The fingers' motor forces for the coming step. rapier's motor is a velocity constraint
    /// solved with the contacts: a finger runs at its target speed, or, stalled, presses with
    /// its whole bound. Here the servo's proportional part is its pull toward the target
    /// speed solved implicitly over the step for the free finger (MuJoCo's velocity actuator,
    /// once bounded, is explicit and at this gain swings ±0.28 m/s step by step); stalled,
    /// that part alone presses gain·m/(m + dt·gain) × speed, 10 N at 0.08 m/s. While a finger
    /// touches an object, an integral takes up what the contacts hold back, up to the bound.
    fn finger_forces_n(&mut self) -> [f64; 2] {
        let (m, gain, dt) = (
            self.finger_mass_kg,
            self.finger_servo_gain_n_s_m,
            self.timestep_s,
        );
        let implicit_gain = gain * m / (m + dt * gain);
        let touching = self.fingers_touch_object();
        std::array::from_fn(|k| {
            let (target_m_s, max_force_n) = self.finger_motors[k];
            let speed = self.data.qvel()[self.finger_joints[k].dof];
            let pull_n = implicit_gain * (target_m_s - speed);
            let held_back_n = &mut self.finger_held_back_n[k];
            // A command the other way (the jaws opening on what they squeezed) drops it: kept
            // through the opening, it flung a released spray bottle over the crate. A finger
            // that only runs ahead of its target unwinds it: dropped there too, a bottle held
            // by its neck swung the fingers past their target every few steps, and the
            // squeeze fell to 9 N and let it go.
            *held_back_n = if touching[k] && target_m_s * *held_back_n >= 0.0 {
                (*held_back_n + pull_n * dt / SQUEEZE_TAKE_UP_S).clamp(-max_force_n, max_force_n)
            } else {
                0.0
            };
            (pull_n + *held_back_n).clamp(-max_force_n, max_force_n)
        })
    }

    /// The force (N) and the torque about the flange origin (N·m) the weld exerted on the
    /// gripper in the last step, world frame: the weld rows' forces through their Jacobian onto
    /// the palm's free joint (whose origin is the flange's, its rotations in its own frame).
    pub fn weld_wrench_on_gripper(&self) -> (Vector3<f64>, Vector3<f64>) {
        let d = self.data.ffi();
        let nefc = d.nefc as usize;
        // SAFETY: with the sparse Jacobian (`jacobian="sparse"`), row r's nonzeros are
        // efc_J[rowadr[r]..][..rownnz[r]] in the columns colind at the same places; each array
        // is as long as MuJoCo made it for this step's nefc rows.
        let (rownnz, rowadr) = unsafe {
            (
                std::slice::from_raw_parts(d.efc_J_rownnz, nefc),
                std::slice::from_raw_parts(d.efc_J_rowadr, nefc),
            )
        };
        let types = self.data.efc_type();
        let ids = self.data.efc_id();
        // SAFETY: efc_force holds nefc numbers after a step.
        let forces = unsafe { self.data.efc_force() };
        let palm = self.palm_joint.dof..self.palm_joint.dof + 6;
        let mut wrench = [0.0; 6];
        for row in 0..nefc {
            if types[row] != mjtConstraint::mjCNSTR_EQUALITY || ids[row] as usize != self.weld {
                continue;
            }
            let (start, count) = (rowadr[row] as usize, rownnz[row] as usize);
            // SAFETY: as above, the row's nonzeros.
            let (columns, values) = unsafe {
                (
                    std::slice::from_raw_parts(d.efc_J_colind.add(start), count),
                    std::slice::from_raw_parts(d.efc_J.add(start), count),
                )
            };
            for (&column, value) in columns.iter().zip(values) {
                let column = column as usize;
                if palm.contains(&column) {
                    wrench[column - palm.start] += value * forces[row];
                }
            }
        }
        let rotation = self.palm_pose().rotation;
        (
            Vector3::new(wrench[0], wrench[1], wrench[2]),
            rotation * Vector3::new(wrench[3], wrench[4], wrench[5]),
        )
    }

    /// The largest contact force on one arm link in the last step, N.
    pub fn arm_contact_force_n(&self) -> f64 {
        let mut per_link = [0.0f64; 6];
        for (k, contact) in self.data.contact().iter().enumerate() {
            let Some(link) = contact
                .geom
                .iter()
                .find_map(|&g| self.arm_geoms.iter().find(|(a, _)| *a as i32 == g))
                .map(|(_, link)| *link)
            else {
                continue;
            };
            per_link[link.index()] += self.data.contact_force(k)[0].abs();
        }
        per_link.into_iter().fold(0.0, f64::max)
    }

    /// Whether each finger touches any object.
    pub fn fingers_touch_object(&self) -> [bool; 2] {
        self.finger_geoms
            .map(|finger| self.finger_object_contacts(finger).next().is_some())
    }

    /// How hard each finger presses on objects in the last step: its contacts' normal forces, N.
    pub fn finger_squeeze_n(&self) -> [f64; 2] {
        self.finger_geoms.map(|finger| {
            self.finger_object_contacts(finger)
                .map(|(k, _)| self.data.contact_force(k)[0])
                .sum()
        })
    }

    /// The friction of every contact between a finger and an object.
    pub fn finger_contact_frictions(&self) -> Vec<f64> {
        self.finger_geoms
            .iter()
            .flat_map(|&finger| {
                self.finger_object_contacts(finger)
                    .map(|(_, c)| c.friction[0])
            })
            .collect()
    }

    /// Each contact between `finger` and an object, with its index.
    fn finger_object_contacts(
        &self,
        finger: usize,
    ) -> impl Iterator<Item = (usize, &mujoco_rs::wrappers::mj_auxiliary::MjContact)> {
        self.data
            .contact()
            .iter()
            .enumerate()
            .filter(move |(_, c)| {
                let g = c.geom.map(|g| g as usize);
                (g[0] == finger && self.is_object_geom(g[1]))
                    || (g[1] == finger && self.is_object_geom(g[0]))
            })
    }

    fn is_object_geom(&self, geom: usize) -> bool {
        self.objects.iter().any(|o| o.geoms.contains(&geom))
    }

    /// Object `i` at `pose`, moving with the given velocities of its frame's origin.
    pub fn set_object_state(
        &mut self,
        i: usize,
        pose: &Pose,
        linear_m_s: &Vector3<f64>,
        angular_rad_s: &Vector3<f64>,
    ) {
        let Some(object) = self.objects.get(i) else {
            return;
        };
        self.set_free_joint(object.joint, pose, linear_m_s, angular_rad_s);
        self.data.forward();
    }

    pub fn object_count(&self) -> usize {
        self.objects.len()
    }

    /// Pose of object `i`'s frame (its base's centre).
    pub fn object_pose(&self, i: usize) -> Pose {
        self.body_pose(self.objects[i].body)
    }

    /// Where object `i`'s centre of mass is.
    pub fn object_centre_of_mass(&self, i: usize) -> Point3<f64> {
        Point3::from(self.data.xipos()[self.objects[i].body])
    }

    /// Object `i`'s speeds: linear (of its frame's origin) and angular, m/s and rad/s.
    pub fn object_speeds(&self, i: usize) -> (f64, f64) {
        let v = &self.data.qvel()[self.objects[i].joint.dof..][..6];
        (
            Vector3::new(v[0], v[1], v[2]).norm(),
            Vector3::new(v[3], v[4], v[5]).norm(),
        )
    }

    /// The gripper body's pose (the palm's frame is the flange's) and each finger's.
    pub fn palm_pose(&self) -> Pose {
        self.body_pose(self.palm_body)
    }

    fn body_pose(&self, body: usize) -> Pose {
        let p = self.data.xpos()[body];
        let q = self.data.xquat()[body];
        Pose::from_parts(
            Translation3::new(p[0], p[1], p[2]),
            UnitQuaternion::from_quaternion(Quaternion::new(q[0], q[1], q[2], q[3])),
        )
    }

    /// No coordinate or speed is infinite or NaN.
    pub fn state_is_finite(&self) -> bool {
        self.data
            .qpos()
            .iter()
            .chain(self.data.qvel())
            .all(|v| v.is_finite())
    }

    /// The bits of every coordinate and velocity.
    pub fn state_bits(&self) -> Vec<u32> {
        self.data
            .qpos()
            .iter()
            .chain(self.data.qvel())
            .flat_map(|v| {
                let bits = v.to_bits();
                [(bits >> 32) as u32, bits as u32]
            })
            .collect()
    }
}

fn quat(pose: &Pose) -> [f64; 4] {
    let q = pose.rotation.quaternion();
    [q.w, q.i, q.j, q.k]
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The RG6's body (a box, its long axis toward the bottle) just touching a bleach bottle's
    /// cylinder, both as they were in the campaign run that threw the bottle (shape protocol,
    /// the bottle at 0°, repetition 5) at the step its 15 cm contact appeared.
    fn palm_on_bottle() -> MjData<Box<MjModel>> {
        let xml = r#"<mujoco><worldbody>
<body pos="-0.0023491253 0.6026343630 5.2296823e-5" quat="0.9998826969 -0.0007402809 8.30703e-5 -0.0152982869">
<freejoint/><geom name="bottle" type="cylinder" pos="0.017 0 0.1" size="0.034 0.1" mass="1"/></body>
<body pos="0.1766236767 0.5048211719 0.0799964781" quat="0.1874185186 -0.6819766995 0.1876078388 0.6816050023">
<geom name="palm" type="box" pos="0 0 0.08" size="0.035 0.055 0.075"/></body>
</worldbody><contact><pair geom1="bottle" geom2="palm"/></contact></mujoco>"#;
        MjData::new(Box::new(
            MjModel::from_xml_string(xml).expect("the model loads"),
        ))
    }

    #[test]
    fn mujoco_s_native_collider_puts_a_contact_through_the_palm() {
        let mut data = palm_on_bottle();
        data.step();
        assert!(
            deepest_contact_m(&data) > 0.1,
            "{}",
            deepest_contact_m(&data)
        );
    }

    #[test]
    fn a_step_takes_libccd_s_contacts_where_the_native_ones_are_implausible() {
        let mut data = palm_on_bottle();
        step_with_sound_contacts(&mut data);
        let deepest_m = deepest_contact_m(&data);
        assert!(deepest_m < 1e-4, "{deepest_m}");
        assert!(
            !data.contact().is_empty(),
            "the bottle still touches the palm"
        );
        let native = mjtDisableBit::mjDSBL_NATIVECCD as i32;
        assert_eq!(
            data.model_opt().disableflags & native,
            0,
            "native again next step"
        );
    }
}

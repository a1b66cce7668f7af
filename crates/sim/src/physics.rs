//! What the simulated robot needs of a physics engine: the bodies it moves (the arm's links
//! along the commanded path, the RG6's fingers by their motors), the forces it reads (the weld
//! at the wrist, contacts on the arm and the fingers) and the objects' state. Everything else
//! of the workcell — the sensors, the fast path, the protective stops, the clearance watch —
//! is `SimRobot`'s, the same over every engine. The geometry the sensors query (the skin's
//! pads against the objects' shapes) is parry's, built from `model::objects` for both engines,
//! so the skin feels exactly the same shapes wherever they were moved.

use nalgebra::{Point2, Point3, Vector3};
use rapier3d::parry::bounding_volume::Aabb;
use rapier3d::parry::shape::{Cuboid, Shape, SharedShape};

use blindgrasp_model::Pose;
use blindgrasp_model::geometry::{Cell, LinkCapsule};
use blindgrasp_model::gripper::Rg6;
use blindgrasp_model::objects::{ObjectKind, Part};
use blindgrasp_model::ur10e::LinkFrames;

use crate::config::SimConfig;
use crate::convert::{to_engine_pose, to_engine_vector};

/// The geometry type the sensors query: parry's pose (f32).
pub(crate) type ShapePose = rapier3d::math::Pose;

/// One shape of the world where it is now.
pub(crate) struct ShapeAt<'a> {
    pub pose: ShapePose,
    pub shape: &'a dyn Shape,
}

/// How hard a finger's motor drives it toward its target speed, N per m/s: stiff beside the
/// finger's 0.15 kg, so it runs at the commanded speed until its force bound holds it.
pub(crate) const FINGER_SERVO_GAIN_N_S_M: f64 = 1.0e3;

/// Which finger: +y side or −y side of the flange frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Finger {
    PlusY = 0,
    MinusY = 1,
}

impl Finger {
    pub const BOTH: [Finger; 2] = [Finger::PlusY, Finger::MinusY];
    pub fn sign(self) -> f64 {
        match self {
            Finger::PlusY => 1.0,
            Finger::MinusY => -1.0,
        }
    }
}

/// A physics engine holding the workcell: the fixed cell, the arm's links moved kinematically,
/// the RG6 welded to the flange with two motorized fingers, and the scene's objects in the
/// scene's order.
pub(crate) trait Physics: Send {
    /// One physics step of the configured length in `substeps` solver substeps.
    fn step(&mut self, substeps: usize);
    /// Where the link bodies must be at the end of the next step.
    fn drive_arm(&mut self, frames: &LinkFrames);
    /// Puts the whole robot at `frames` at once, the gripper moving with the flange at
    /// `flange_linear_m_s` / `flange_angular_rad_s` (so resuming the solver causes no jolt).
    fn place_robot(
        &mut self,
        frames: &LinkFrames,
        flange_linear_m_s: &Vector3<f64>,
        flange_angular_rad_s: &Vector3<f64>,
    );
    /// Each finger's inner face from the gripper's centre plane, m.
    fn finger_openings_m(&self) -> [f64; 2];
    /// Each finger's speed along its opening direction (negative while closing), m/s.
    fn finger_speeds_m_s(&self) -> [f64; 2];
    /// The finger's motor for the coming steps: a target speed and the force it may use.
    fn set_finger_motor(&mut self, finger: Finger, speed_m_s: f64, max_force_n: f64);
    /// The force (N) and torque about the flange origin (N·m) that the flange exerts on the
    /// gripper through the weld in the last step, world frame.
    fn weld_wrench_on_gripper(&self) -> (Vector3<f64>, Vector3<f64>);
    /// The largest contact force on any arm link in the last step, N: what the arm's joints
    /// would feel pushing an object.
    fn arm_contact_force_n(&self) -> f64;
    /// Whether each finger touches any object.
    fn fingers_touch_object(&self) -> [bool; 2];
    /// How hard each finger presses on objects in the last step: its contacts' normal forces, N.
    fn finger_squeeze_n(&self) -> [f64; 2];
    /// Puts object `i` at `pose` moving with the given velocities (of its frame's origin).
    fn set_object_state(
        &mut self,
        i: usize,
        pose: &Pose,
        linear_m_s: &Vector3<f64>,
        angular_rad_s: &Vector3<f64>,
    );
    /// Where object `i`'s centre of mass is, in the world.
    fn object_centre_of_mass(&self, i: usize) -> Point3<f64>;
    /// The friction coefficient of every contact between a finger and an object.
    fn finger_contact_frictions(&self) -> Vec<f64>;
    /// Pose of object `i`'s frame (footprint centre on its base).
    fn object_pose(&self, i: usize) -> Pose;
    /// Every object at rest (or asleep).
    fn objects_at_rest(&self, config: &SimConfig) -> bool;
    /// Every object's shapes where they are, object by object in the scene's order.
    fn object_shapes(&self) -> Box<dyn Iterator<Item = ShapeAt<'_>> + '_>;
    /// The gripper's body and fingers where they are.
    fn gripper_shapes(&self) -> Box<dyn Iterator<Item = ShapeAt<'_>> + '_>;
    /// Bounds of every object's shapes, in the order of `object_shapes` (an engine may keep
    /// those of shapes that did not move).
    fn object_aabbs(&mut self) -> Vec<Aabb>;
    /// No body's pose or speed is infinite or NaN.
    fn state_is_finite(&self) -> bool;
    /// How fast object `i` moves, m/s.
    fn object_speed_m_s(&self, i: usize) -> f64;
    /// The bits of every body's pose and velocity, for determinism checks.
    fn state_bits(&self) -> Vec<u32>;
    /// Where the gripper body really is (it is welded, not rigidly attached).
    fn palm_origin(&self) -> Point3<f64>;
}

/// A part's parry shape and its pose in the object frame.
pub(crate) fn part_shape(part: &Part) -> (SharedShape, Pose) {
    match part {
        Part::Cylinder {
            radius_m,
            height_m,
            base_m,
        } => (
            // The engine's cylinders stand along y; turn them upright.
            SharedShape::cylinder((height_m / 2.0) as f32, *radius_m as f32),
            Pose::new(
                Vector3::new(base_m[0], base_m[1], base_m[2] + height_m / 2.0),
                Vector3::x() * std::f64::consts::FRAC_PI_2,
            ),
        ),
        Part::Cuboid { half_m, centre_m } => (
            SharedShape::cuboid(half_m[0] as f32, half_m[1] as f32, half_m[2] as f32),
            Pose::translation(centre_m[0], centre_m[1], centre_m[2]),
        ),
    }
}

/// Pose of a finger body in the flange frame, with its inner face `opening_m` off centre.
pub(crate) fn finger_local_pose(rg6: &Rg6, finger: Finger, opening_m: f64) -> Pose {
    Pose::translation(
        0.0,
        finger.sign() * (opening_m + rg6.finger_half_m.y),
        rg6.finger_centre_z_m,
    )
}

/// The arm moves at most ~2 m/s and a dropped object falls ~4 m/s: far beyond that, the solver
/// has pushed an object out of a squeeze.
const MAX_PLAUSIBLE_OBJECT_SPEED_M_S: f64 = 20.0;

/// Why an engine's state cannot be real, if it cannot: a non-finite value, or one of the
/// objects (`kinds`, in the scene's order) through the floor or the fence, or moving faster
/// than anything in the workcell can make it.
pub(crate) fn implausible_state(
    physics: &dyn Physics,
    cell: &Cell,
    kinds: &[ObjectKind],
) -> Option<String> {
    if !physics.state_is_finite() {
        return Some("non-finite body state".into());
    }
    kinds.iter().enumerate().find_map(|(i, kind)| {
        let p = physics.object_pose(i).translation.vector;
        if p.z < cell.floor_z_m - 0.1 || !cell.fence.contains(Point2::new(p.x, p.y)) {
            return Some(format!(
                "{} passed through the floor or the fence, to ({:.2}, {:.2}, {:.2})",
                kind.name(),
                p.x,
                p.y,
                p.z
            ));
        }
        let speed = physics.object_speed_m_s(i);
        (speed > MAX_PLAUSIBLE_OBJECT_SPEED_M_S)
            .then(|| format!("{} shot off at {speed:.0} m/s", kind.name()))
    })
}

/// Bounds of the gripper's body and fingers at `openings_m` with the flange at `frames`: three
/// boxes hug a turned gripper far closer than one box round all of it.
pub(crate) fn gripper_part_bounds(
    rg6: &Rg6,
    frames: &LinkFrames,
    openings_m: [f64; 2],
) -> [Aabb; 3] {
    let flange = frames.flange();
    rg6.boxes(openings_m[0].max(openings_m[1]))
        .map(|(centre, half)| {
            Cuboid::new(to_engine_vector(&half)).aabb(&to_engine_pose(
                &(flange * Pose::translation(centre.x, centre.y, centre.z)),
            ))
        })
}

/// The smallest distance between the gripper and any object, m.
pub(crate) fn gripper_object_gap_m(physics: &dyn Physics) -> f64 {
    let mut gap = f64::INFINITY;
    for gripper in physics.gripper_shapes() {
        for object in physics.object_shapes() {
            if let Ok(d) = rapier3d::parry::query::distance(
                &gripper.pose,
                gripper.shape,
                &object.pose,
                object.shape,
            ) {
                gap = gap.min(d.distance as f64);
            }
        }
    }
    gap
}

/// Whether an arm capsule at `frames` reaches into any of `bounds`, from the model's geometry
/// (an engine's own poses may lag a teleport until the next step). A capsule is tested as
/// spheres every half radius along its axis, each 3 % larger to cover the dimples between them.
pub(crate) fn capsules_meet(
    frames: &LinkFrames,
    capsules: &[LinkCapsule],
    bounds: &[Aabb],
) -> bool {
    capsules.iter().any(|capsule| {
        let pose = frames.pose(capsule.link);
        let (a, b) = (pose * capsule.a, pose * capsule.b);
        let samples = ((b - a).norm() / (capsule.radius_m / 2.0)).ceil().max(1.0) as usize;
        let reach = capsule.radius_m as f32 * 1.03;
        (0..=samples).any(|k| {
            let centre = to_engine_vector(&(a + (b - a) * (k as f64 / samples as f64)).coords);
            bounds.iter().any(|bound| {
                let nearest = centre.max(bound.mins).min(bound.maxs);
                (centre - nearest).length() < reach
            })
        })
    })
}

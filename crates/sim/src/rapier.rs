//! The rapier world: table, basket, robot base, the arm's links as kinematic bodies, the RG6
//! as dynamic bodies welded to the flange, and the objects, with the physics of a
//! `model::world::World`: every collider's friction multiplies (rapier's `Multiply` rule),
//! Bullet's ceiling is a contact hook, and the resistance to rolling and spinning, which the
//! engine does not have, is applied here (`resist_rotation`).
//!
//! The arm is position-controlled and stiff, so its links are kinematic bodies moved along the
//! commanded trajectory: they push objects but nothing pushes them. The gripper is dynamic so
//! that its fingers squeeze with a bounded force and the weld to the flange carries the wrist
//! wrench.

use nalgebra::{Point3, Vector3};
use rapier3d::parry::bounding_volume::Aabb;
use rapier3d::prelude::*;

use blindgrasp_model::Pose;
use blindgrasp_model::geometry::{BASE_HEIGHT_M, BASE_RADIUS_M, Cell};
use blindgrasp_model::gripper::Rg6;
use blindgrasp_model::scene::Scene;
use blindgrasp_model::ur10e::{Link, LinkFrames};
use blindgrasp_model::workcell::Workcell;
use blindgrasp_model::world::{MassLayout, Surface, World};

use crate::config::SimConfig;
use crate::convert::{from_engine_pose, from_engine_vector, to_engine_pose, to_engine_vector};
use crate::physics::{
    FINGER_SERVO_GAIN_N_S_M, Finger, Physics, ShapeAt, finger_local_pose, part_shape,
};

const FIXED: Group = Group::GROUP_1;
const ARM: Group = Group::GROUP_2;
const GRIPPER: Group = Group::GROUP_3;
const OBJECT: Group = Group::GROUP_4;

fn groups(member: Group, filter: Group) -> InteractionGroups {
    InteractionGroups::new(member, filter, InteractionTestMode::And)
}

/// One object in the world.
struct ObjectBody {
    body: RigidBodyHandle,
    colliders: Vec<ColliderHandle>,
    /// What resists its rolling and spinning on the floors (none where nothing does).
    resisting: Option<Resisting>,
}

/// A joint from the ground to an object whose angular motors hold the object's rotation, each
/// with a torque bounded by lever × the normal force on the floors it rests on: Bullet's
/// rolling friction, a velocity constraint whose impulse is bounded by the coefficient times
/// the contact's normal impulse, solved with the contacts. The joint frame is the ground's: z
/// is the floors' normal (spinning), x and y lie along them (rolling).
struct Resisting {
    joint: ImpulseJointHandle,
    /// The floors, with the pair's rolling and spinning levers (m).
    floors: Vec<(ColliderHandle, f64, f64)>,
}

/// The damping of the motors that hold a rotation: stiff enough that their softness
/// (1/(substep × damping)) is negligible beside the objects' inverse inertias (10²–10⁴).
const HOLD_DAMPING_NM_S: f32 = 1.0e4;

pub(crate) struct RapierWorld {
    physics: PhysicsWorld,
    links: [RigidBodyHandle; 6],
    palm: RigidBodyHandle,
    fingers: [RigidBodyHandle; 2],
    weld: ImpulseJointHandle,
    finger_joints: [ImpulseJointHandle; 2],
    gripper_colliders: Vec<ColliderHandle>,
    objects: Vec<ObjectBody>,
    /// Bullet's ceiling on a pair's friction, when the world has one.
    friction_ceiling: Option<FrictionCeiling>,
    rg6: Rg6,
    /// Each object shape's bounds with the pose they were computed at (`object_aabbs`).
    aabb_cache: Vec<Option<(rapier3d::math::Pose, Aabb)>>,
}

impl RapierWorld {
    pub fn new(
        scene: &Scene,
        workcell: &Workcell,
        world: &World,
        config: &SimConfig,
        frames: &LinkFrames,
    ) -> RapierWorld {
        let rg6 = &workcell.gripper;
        let surfaces = &world.config.surfaces;
        let mut physics = PhysicsWorld::new();
        physics.gravity = Vector::new(0.0, 0.0, -9.81);
        let params = &mut physics.integration_parameters;
        params.dt = config.physics_dt_s() as f32;
        params.num_solver_iterations = config.solver_substeps;
        params.num_internal_pgs_iterations = config.solver_pgs_iterations;
        let softness = &world.config.contact;
        params.contact_softness = SpringCoefficients::new(
            softness.moving.natural_frequency_hz as f32,
            softness.moving.damping_ratio as f32,
        );
        params.static_contact_softness = SpringCoefficients::new(
            softness.fixed.natural_frequency_hz as f32,
            softness.fixed.damping_ratio as f32,
        );
        params.contact_recycling = config.contact_recycling;
        if config.coulomb_friction {
            params.friction_model = FrictionModel::Coulomb;
            params.friction_in_bias_pass = true;
        }
        let floors = build_fixed(&mut physics, &workcell.cell, surfaces);

        let links = Link::ALL.map(|link| {
            let body = physics.insert_body(
                RigidBodyBuilder::kinematic_position_based()
                    .pose(to_engine_pose(frames.pose(link)))
                    .can_sleep(false),
            );
            for capsule in workcell.capsules.iter().filter(|c| c.link == link) {
                let collider = ColliderBuilder::capsule_from_endpoints(
                    to_engine_vector(&capsule.a.coords),
                    to_engine_vector(&capsule.b.coords),
                    capsule.radius_m as f32,
                )
                .friction(surfaces.arm.friction as f32)
                .friction_combine_rule(CoefficientCombineRule::Multiply)
                .collision_groups(groups(ARM, OBJECT));
                physics.insert_collider(collider, Some(body));
            }
            body
        });

        let flange = *frames.flange();
        let gripper_groups = groups(GRIPPER, FIXED | OBJECT);
        let palm = physics.insert_body(
            RigidBodyBuilder::dynamic()
                .pose(to_engine_pose(&flange))
                .can_sleep(false),
        );
        let mut gripper_colliders = vec![
            physics.insert_collider(
                ColliderBuilder::cuboid(
                    rg6.body_half_m.x as f32,
                    rg6.body_half_m.y as f32,
                    rg6.body_half_m.z as f32,
                )
                .translation(Vector::new(0.0, 0.0, rg6.body_centre_z_m as f32))
                .mass(rg6.body_mass_kg as f32)
                .friction(surfaces.gripper_body.friction as f32)
                .friction_combine_rule(CoefficientCombineRule::Multiply)
                .collision_groups(gripper_groups),
                Some(palm),
            ),
        ];
        let weld = physics.impulse_joints.insert(
            links[Link::Wrist3.index()],
            palm,
            FixedJointBuilder::new().contacts_enabled(false),
            true,
        );
        let half_open = rg6.max_opening_m / 2.0;
        let finger_joints_and_bodies = Finger::BOTH.map(|finger| {
            let local = finger_local_pose(rg6, finger, half_open);
            let body = physics.insert_body(
                RigidBodyBuilder::dynamic()
                    .pose(to_engine_pose(&(flange * local)))
                    .can_sleep(false),
            );
            gripper_colliders.push(
                physics.insert_collider(
                    ColliderBuilder::cuboid(
                        rg6.finger_half_m.x as f32,
                        rg6.finger_half_m.y as f32,
                        rg6.finger_half_m.z as f32,
                    )
                    .mass(rg6.finger_mass_kg as f32)
                    .friction(surfaces.finger.friction as f32)
                    .friction_combine_rule(CoefficientCombineRule::Multiply)
                    .collision_groups(gripper_groups),
                    Some(body),
                ),
            );
            let axis = Vector::new(0.0, finger.sign() as f32, 0.0);
            let joint = PrismaticJointBuilder::new(axis)
                .local_anchor1(Vector::new(0.0, 0.0, rg6.finger_centre_z_m as f32))
                .local_anchor2(Vector::new(
                    0.0,
                    -(finger.sign() * rg6.finger_half_m.y) as f32,
                    0.0,
                ))
                .limits([0.0, half_open as f32])
                .motor_model(MotorModel::ForceBased)
                .motor_velocity(0.0, FINGER_SERVO_GAIN_N_S_M as f32)
                .motor_max_force(rg6.max_force_n as f32)
                .contacts_enabled(false);
            (physics.impulse_joints.insert(palm, body, joint, true), body)
        });
        let finger_joints = finger_joints_and_bodies.map(|(j, _)| j);
        let fingers = finger_joints_and_bodies.map(|(_, b)| b);

        let friction_ceiling = world
            .config
            .combine
            .friction_ceiling()
            .map(|max| FrictionCeiling { max: max as f32 });
        let ground = floors
            .first()
            .and_then(|(c, _)| physics.colliders.get(*c)?.parent());
        let objects = scene
            .objects
            .iter()
            .map(|placed| {
                let physics_of = world.object(placed);
                let object = ObjectSpec {
                    placed,
                    layout: physics_of.layout(&placed.model),
                    friction: physics_of.surface.friction,
                    hooked: friction_ceiling.is_some(),
                };
                let (body, colliders) = insert_object(&mut physics, &object);
                let on_floors = floors
                    .iter()
                    .map(|(c, floor)| {
                        let pair = world.config.combine.on_floor(&physics_of.surface, floor);
                        (*c, pair.rolling_m, pair.spinning_m)
                    })
                    .collect();
                let resisting = ground
                    .and_then(|ground| resisting_joint(&mut physics, ground, body, on_floors));
                ObjectBody {
                    body,
                    colliders,
                    resisting,
                }
            })
            .collect();

        RapierWorld {
            physics,
            links,
            palm,
            fingers,
            weld,
            finger_joints,
            gripper_colliders,
            objects,
            friction_ceiling,
            rg6: *rg6,
            aabb_cache: Vec::new(),
        }
    }

    /// The engine has no resistance to rolling or spinning: without it a toppled can rolls
    /// off the table and across the floor. Before each step every object's resisting joint
    /// gets its torque bounds from the last step's normal forces on the floors: b·N against
    /// rolling (about the horizontal axes), s·N against spinning (about the vertical).
    fn resist_rotation(&mut self) {
        let dt = self.physics.integration_parameters.dt as f64;
        for object in &self.objects {
            let Some(resisting) = &object.resisting else {
                continue;
            };
            let (mut rolling_nm, mut spinning_nm) = (0.0, 0.0);
            for &(floor, rolling_m, spinning_m) in &resisting.floors {
                let force_n = object
                    .colliders
                    .iter()
                    .filter_map(|&c| self.physics.narrow_phase.contact_pair(c, floor))
                    .map(|pair| normal_impulse(pair.solver_manifolds()))
                    .sum::<f64>()
                    / dt;
                rolling_nm += rolling_m * force_n;
                spinning_nm += spinning_m * force_n;
            }
            let Some(joint) = self.physics.impulse_joints.get_mut(resisting.joint, false) else {
                continue;
            };
            for (axis, bound_nm) in [
                (JointAxis::AngX, rolling_nm),
                (JointAxis::AngY, rolling_nm),
                (JointAxis::AngZ, spinning_nm),
            ] {
                joint.data.set_motor_max_force(axis, bound_nm as f32);
            }
        }
    }

    /// Every object's colliders, object by object.
    fn object_colliders(&self) -> impl Iterator<Item = (usize, &Collider)> + '_ {
        self.objects
            .iter()
            .enumerate()
            .flat_map(move |(i, object)| {
                object
                    .colliders
                    .iter()
                    .filter_map(move |h| self.physics.colliders.get(*h).map(|c| (i, c)))
            })
    }

    /// The contact pairs between `finger` and the objects.
    fn finger_object_pairs(&self, finger: Finger) -> impl Iterator<Item = &ContactPair> {
        let collider = self.gripper_colliders[1 + finger as usize];
        self.physics
            .narrow_phase
            .contact_pairs_with(collider)
            .filter(|pair| self.is_object_pair(pair))
    }

    fn is_object_pair(&self, pair: &ContactPair) -> bool {
        let object_collider = |h: ColliderHandle| {
            self.physics
                .colliders
                .get(h)
                .is_some_and(|c| c.collision_groups().memberships.contains(OBJECT))
        };
        object_collider(pair.collider1) || object_collider(pair.collider2)
    }
}

impl Physics for RapierWorld {
    /// One physics step in `substeps` solver substeps (rapier's `num_solver_iterations`).
    fn step(&mut self, substeps: usize) {
        self.physics.integration_parameters.num_solver_iterations = substeps;
        self.resist_rotation();
        match &self.friction_ceiling {
            Some(ceiling) => self.physics.step_with_events(ceiling, &()),
            None => self.physics.step(),
        }
    }

    /// Where the link bodies must be at the end of the next step.
    fn drive_arm(&mut self, frames: &LinkFrames) {
        for link in Link::ALL {
            if let Some(body) = self.physics.bodies.get_mut(self.links[link.index()]) {
                body.set_next_kinematic_position(to_engine_pose(frames.pose(link)));
            }
        }
    }

    /// Puts the whole robot at `frames` at once, the gripper moving with the flange at
    /// `flange_linear_m_s` / `flange_angular_rad_s` (so resuming the solver causes no jolt).
    fn place_robot(
        &mut self,
        frames: &LinkFrames,
        flange_linear_m_s: &Vector3<f64>,
        flange_angular_rad_s: &Vector3<f64>,
    ) {
        for link in Link::ALL {
            if let Some(body) = self.physics.bodies.get_mut(self.links[link.index()]) {
                let pose = to_engine_pose(frames.pose(link));
                body.set_position(pose, false);
                body.set_next_kinematic_position(pose);
            }
        }
        let flange = *frames.flange();
        let origin = flange.translation.vector;
        let finger_openings = self.finger_openings_m();
        let parts = [
            (self.palm, Pose::identity()),
            (
                self.fingers[0],
                finger_local_pose(&self.rg6, Finger::PlusY, finger_openings[0]),
            ),
            (
                self.fingers[1],
                finger_local_pose(&self.rg6, Finger::MinusY, finger_openings[1]),
            ),
        ];
        for (handle, local) in parts {
            let pose = flange * local;
            let lever = pose.translation.vector - origin;
            let linear = flange_linear_m_s + flange_angular_rad_s.cross(&lever);
            if let Some(body) = self.physics.bodies.get_mut(handle) {
                body.set_position(to_engine_pose(&pose), true);
                body.set_linvel(to_engine_vector(&linear), true);
                body.set_angvel(to_engine_vector(flange_angular_rad_s), true);
            }
        }
    }

    /// Each finger's inner face from the gripper's centre plane, m.
    fn finger_openings_m(&self) -> [f64; 2] {
        let Some(palm) = self.physics.bodies.get(self.palm) else {
            return [0.0; 2];
        };
        let palm_pose = from_engine_pose(palm.position());
        Finger::BOTH.map(|finger| {
            self.physics
                .bodies
                .get(self.fingers[finger as usize])
                .map_or(0.0, |body| {
                    let local = palm_pose.inverse() * from_engine_pose(body.position());
                    finger.sign() * local.translation.y - self.rg6.finger_half_m.y
                })
        })
    }

    /// Each finger's speed along its opening direction (negative while closing), m/s.
    fn finger_speeds_m_s(&self) -> [f64; 2] {
        let bodies = &self.physics.bodies;
        let (Some(palm), [Some(f0), Some(f1)]) =
            (bodies.get(self.palm), self.fingers.map(|f| bodies.get(f)))
        else {
            return [0.0; 2];
        };
        let palm_pose = from_engine_pose(palm.position());
        let axis = palm_pose.rotation * Vector3::y();
        let palm_v = from_engine_vector(palm.linvel());
        [(f0, 1.0), (f1, -1.0)]
            .map(|(f, sign)| sign * (from_engine_vector(f.linvel()) - palm_v).dot(&axis))
    }

    fn set_finger_motor(&mut self, finger: Finger, speed_m_s: f64, max_force_n: f64) {
        if let Some(joint) = self
            .physics
            .impulse_joints
            .get_mut(self.finger_joints[finger as usize], true)
        {
            joint
                .data
                .set_motor_velocity(
                    JointAxis::LinX,
                    speed_m_s as f32,
                    FINGER_SERVO_GAIN_N_S_M as f32,
                )
                .set_motor_max_force(JointAxis::LinX, max_force_n as f32);
        }
    }

    /// The force (N) and torque about the flange origin (N·m) that the flange exerts on the
    /// gripper through the weld, world frame: the last step's joint impulses over the step.
    fn weld_wrench_on_gripper(&self) -> (Vector3<f64>, Vector3<f64>) {
        let (Some(joint), Some(flange)) = (
            self.physics.impulse_joints.get(self.weld),
            self.physics.bodies.get(self.links[Link::Wrist3.index()]),
        ) else {
            return (Vector3::zeros(), Vector3::zeros());
        };
        let params = &self.physics.integration_parameters;
        // The joint's impulses act on its first body (the flange); the gripper feels the
        // opposite. They are the last substep's, so the force is impulse / substep length.
        let scale = -(params.num_solver_iterations as f64) / params.dt as f64;
        let i = joint.impulses.map(|v| v as f64 * scale);
        let rotation = from_engine_pose(flange.position()).rotation;
        (
            rotation * Vector3::new(i[0], i[1], i[2]),
            rotation * Vector3::new(i[3], i[4], i[5]),
        )
    }

    /// The largest contact force on any arm link in the last step, N: what the arm's joints
    /// would feel pushing an object.
    fn arm_contact_force_n(&self) -> f64 {
        let dt = self.physics.integration_parameters.dt as f64;
        self.links
            .iter()
            .filter_map(|&link| self.physics.bodies.get(link))
            .map(|body| {
                body.colliders()
                    .iter()
                    .flat_map(|&c| self.physics.narrow_phase.contact_pairs_with(c))
                    .map(|pair| normal_impulse(pair.solver_manifolds()))
                    .sum::<f64>()
                    / dt
            })
            .fold(0.0, f64::max)
    }

    /// Whether any finger touches any object.
    fn fingers_touch_object(&self) -> [bool; 2] {
        Finger::BOTH.map(|finger| {
            self.finger_object_pairs(finger)
                .any(|pair| pair.has_any_active_contact())
        })
    }

    fn finger_squeeze_n(&self) -> [f64; 2] {
        let dt = self.physics.integration_parameters.dt as f64;
        Finger::BOTH.map(|finger| {
            self.finger_object_pairs(finger)
                .map(|pair| normal_impulse(pair.solver_manifolds()))
                .sum::<f64>()
                / dt
        })
    }

    /// Puts object `i` at `pose` moving with the given velocities (of its frame's origin).
    fn set_object_state(
        &mut self,
        i: usize,
        pose: &Pose,
        linear_m_s: &Vector3<f64>,
        angular_rad_s: &Vector3<f64>,
    ) {
        let Some(object) = self.objects.get(i) else {
            return;
        };
        if let Some(body) = self.physics.bodies.get_mut(object.body) {
            body.set_position(to_engine_pose(pose), true);
            let com = pose.rotation * from_engine_vector(body.local_center_of_mass());
            let com_velocity = linear_m_s + angular_rad_s.cross(&com);
            body.set_linvel(to_engine_vector(&com_velocity), true);
            body.set_angvel(to_engine_vector(angular_rad_s), true);
        }
    }

    /// Where object `i`'s centre of mass is, in the world.
    fn object_centre_of_mass(&self, i: usize) -> Point3<f64> {
        self.physics
            .bodies
            .get(self.objects[i].body)
            .map_or(Point3::origin(), |b| {
                Point3::from(from_engine_vector(b.center_of_mass()))
            })
    }

    /// The friction coefficient of every contact manifold between a finger and an object.
    fn finger_contact_frictions(&self) -> Vec<f64> {
        Finger::BOTH
            .into_iter()
            .flat_map(|finger| self.finger_object_pairs(finger))
            .flat_map(|pair| pair.solver_manifolds().iter())
            .map(|m| m.data.friction as f64)
            .collect()
    }

    /// Pose of object `i`'s frame (footprint centre on its base).
    fn object_pose(&self, i: usize) -> Pose {
        self.physics
            .bodies
            .get(self.objects[i].body)
            .map_or(Pose::identity(), |b| from_engine_pose(b.position()))
    }

    /// Every object at rest (or asleep).
    fn objects_at_rest(&self, config: &SimConfig) -> bool {
        self.objects.iter().all(|object| {
            self.physics.bodies.get(object.body).is_none_or(|b| {
                b.is_sleeping()
                    || ((b.linvel().length() as f64) < config.rest_linear_m_s
                        && (b.angvel().length() as f64) < config.rest_angular_rad_s)
            })
        })
    }

    fn object_shapes(&self) -> Box<dyn Iterator<Item = ShapeAt<'_>> + '_> {
        Box::new(self.object_colliders().map(|(_, collider)| ShapeAt {
            pose: *collider.position(),
            shape: collider.shape(),
        }))
    }

    /// The gripper's shapes with their world poses, taken from the bodies: a collider's own
    /// pose lags a teleport until the next step.
    fn gripper_shapes(&self) -> Box<dyn Iterator<Item = ShapeAt<'_>> + '_> {
        Box::new(self.gripper_colliders.iter().filter_map(|h| {
            let collider = self.physics.colliders.get(*h)?;
            let body = self.physics.bodies.get(collider.parent()?)?;
            let local = collider.position_wrt_parent().copied().unwrap_or_default();
            Some(ShapeAt {
                pose: *body.position() * local,
                shape: collider.shape(),
            })
        }))
    }

    /// Bounds of every object's shapes, in the order of `object_shapes`.
    /// Recomputed only for shapes that moved since the last call: resting objects keep theirs.
    fn object_aabbs(&mut self) -> Vec<Aabb> {
        let mut cache = std::mem::take(&mut self.aabb_cache);
        let aabbs: Vec<Aabb> = self
            .object_colliders()
            .enumerate()
            .map(|(k, (_, collider))| {
                let pose = *collider.position();
                if k >= cache.len() {
                    cache.resize(k + 1, None);
                }
                match cache[k] {
                    Some((at, aabb)) if at == pose => aabb,
                    _ => {
                        let aabb = collider.compute_aabb();
                        cache[k] = Some((pose, aabb));
                        aabb
                    }
                }
            })
            .collect();
        self.aabb_cache = cache;
        aabbs
    }

    fn state_is_finite(&self) -> bool {
        self.physics.bodies.iter().all(|(_, b)| {
            b.translation().is_finite() && b.linvel().is_finite() && b.angvel().is_finite()
        })
    }

    fn object_speed_m_s(&self, i: usize) -> f64 {
        self.physics
            .bodies
            .get(self.objects[i].body)
            .map_or(0.0, |b| b.linvel().length() as f64)
    }

    /// Snapshot of every body's pose and velocity, for determinism checks.
    fn state_bits(&self) -> Vec<u32> {
        let mut bits = Vec::new();
        for (_, b) in self.physics.bodies.iter() {
            let p = b.position();
            for v in [
                p.translation.x,
                p.translation.y,
                p.translation.z,
                p.rotation.x,
                p.rotation.y,
                p.rotation.z,
                p.rotation.w,
                b.linvel().x,
                b.linvel().y,
                b.linvel().z,
            ] {
                bits.push(v.to_bits());
            }
        }
        bits
    }

    /// Centre of the gripper palm in the world, for tests.
    fn palm_origin(&self) -> Point3<f64> {
        self.physics
            .bodies
            .get(self.palm)
            .map_or(Point3::origin(), |b| {
                Point3::from(from_engine_vector(b.translation()))
            })
    }
}

/// The sum of the normal impulses the solver applied at `manifolds`' contact points over the
/// last step, N·s. Only the points behind the solver's contacts count: a manifold can hold
/// more points than the solver takes, and the others keep impulses nothing applied.
fn normal_impulse(manifolds: &[ContactManifold]) -> f64 {
    manifolds
        .iter()
        .flat_map(|m| {
            m.data
                .solver_contacts
                .iter()
                .filter_map(|contact| m.points.get(contact.contact_indices()[0] as usize))
        })
        .map(|p| p.data.impulse.abs() as f64)
        .sum()
}

/// Bullet's ceiling on a contact's friction (`btManifoldResult::calculateCombinedFriction`),
/// as a contact hook on the objects: rapier's `Multiply` has none.
struct FrictionCeiling {
    max: f32,
}

impl PhysicsHooks for FrictionCeiling {
    fn modify_solver_contacts(&self, context: &mut ContactModificationContext) {
        if let Some(rigid) = context.rigid_mut() {
            *rigid.friction = rigid.friction.min(self.max);
        }
    }
}

/// A resisting joint from the ground to `object`, its motors holding the object's rotation
/// with no torque yet; `None` when no floor resists.
fn resisting_joint(
    physics: &mut PhysicsWorld,
    ground: RigidBodyHandle,
    object: RigidBodyHandle,
    floors: Vec<(ColliderHandle, f64, f64)>,
) -> Option<Resisting> {
    if floors.iter().all(|&(_, r, s)| r <= 0.0 && s <= 0.0) {
        return None;
    }
    let mut builder = GenericJointBuilder::new(JointAxesMask::empty()).contacts_enabled(true);
    for axis in [JointAxis::AngX, JointAxis::AngY, JointAxis::AngZ] {
        builder = builder
            .motor_model(axis, MotorModel::ForceBased)
            .motor_velocity(axis, 0.0, HOLD_DAMPING_NM_S)
            .motor_max_force(axis, 0.0);
    }
    let joint = physics.impulse_joints.insert(ground, object, builder, true);
    Some(Resisting { joint, floors })
}

/// What an object's colliders and body are built from.
struct ObjectSpec<'a> {
    placed: &'a blindgrasp_model::scene::PlacedObject,
    layout: MassLayout,
    friction: f64,
    /// Its contacts go through the friction ceiling.
    hooked: bool,
}

/// The object's body, its mass laid out as the world says, and its colliders.
fn insert_object(
    physics: &mut PhysicsWorld,
    object: &ObjectSpec,
) -> (RigidBodyHandle, Vec<ColliderHandle>) {
    let placed = object.placed;
    let pose = placed.start_pose();
    let mut builder = RigidBodyBuilder::dynamic()
        .pose(to_engine_pose(&pose))
        // Squeezed between a finger and the table, an object can be shot out fast enough to
        // pass through a thin collider in one step.
        .ccd_enabled(true);
    if let Some(lumped) = object.layout.lumped {
        let [x, y, z] = lumped.centre_m.map(|v| v as f32);
        let [ix, iy, iz] = lumped.principal_inertia_kg_m2.map(|v| v as f32);
        builder = builder.additional_mass_properties(MassProperties::new(
            Vector::new(x, y, z),
            lumped.mass_kg as f32,
            Vector::new(ix, iy, iz),
        ));
    }
    let body = physics.insert_body(builder);
    let shapes: Vec<(SharedShape, Pose)> = placed.model.parts.iter().map(part_shape).collect();
    let volumes: Vec<f32> = shapes
        .iter()
        .map(|(shape, _)| shape.mass_properties(1.0).mass())
        .collect();
    let total: f32 = volumes.iter().sum();
    let hooks = if object.hooked {
        ActiveHooks::MODIFY_SOLVER_CONTACTS
    } else {
        ActiveHooks::empty()
    };
    let colliders = shapes
        .into_iter()
        .zip(volumes)
        .map(|((shape, local), volume)| {
            let collider = ColliderBuilder::new(shape)
                .position(to_engine_pose(&local))
                .mass(object.layout.spread_kg as f32 * volume / total)
                .friction(object.friction as f32)
                .friction_combine_rule(CoefficientCombineRule::Multiply)
                .active_hooks(hooks)
                .collision_groups(groups(OBJECT, FIXED | ARM | GRIPPER | OBJECT));
            physics.insert_collider(collider, Some(body))
        })
        .collect();
    (body, colliders)
}

/// Table, basket, the robot's base column, and the fenced floor (`Cell::fixed_boxes`), with
/// their surfaces; the floors objects can rest on (table top, basket floor, lab floor), with
/// theirs.
fn build_fixed(
    physics: &mut PhysicsWorld,
    workcell: &Cell,
    surfaces: &blindgrasp_model::world::Surfaces,
) -> Vec<(ColliderHandle, Surface)> {
    let fixed_groups = groups(FIXED, GRIPPER | OBJECT);
    let ground = physics.insert_body(RigidBodyBuilder::fixed());
    let mut floors = Vec::new();
    for fixed in workcell.fixed_boxes() {
        let ([x, y, z], [hx, hy, hz]) = (fixed.centre_m, fixed.half_m);
        let (friction, floor) = surfaces.of_fixed(fixed.surface);
        let collider = ColliderBuilder::cuboid(hx as f32, hy as f32, hz as f32)
            .translation(Vector::new(x as f32, y as f32, z as f32))
            .friction(friction as f32)
            .friction_combine_rule(CoefficientCombineRule::Multiply)
            .collision_groups(fixed_groups);
        let handle = physics.insert_collider(collider, Some(ground));
        floors.extend(floor.map(|surface| (handle, surface)));
    }
    let base = ColliderBuilder::cylinder((BASE_HEIGHT_M / 2.0) as f32, BASE_RADIUS_M as f32)
        .position(to_engine_pose(&Pose::new(
            Vector3::new(0.0, 0.0, BASE_HEIGHT_M / 2.0),
            Vector3::x() * std::f64::consts::FRAC_PI_2,
        )))
        .friction(surfaces.arm.friction as f32)
        .friction_combine_rule(CoefficientCombineRule::Multiply)
        .collision_groups(fixed_groups);
    physics.insert_collider(base, Some(ground));
    floors
}

#[cfg(test)]
mod tests {
    use super::*;
    use blindgrasp_model::objects::ObjectKind;
    use blindgrasp_model::objects::ObjectModel;
    use blindgrasp_model::scene::PlacedObject;
    use blindgrasp_model::ur10e::Ur10e;

    /// A cylinder on a box makes a manifold of five points of which the solver uses four; the
    /// fifth keeps an impulse nothing applied (twice the can's weight with four substeps),
    /// which the rolling resistance and the arm's force limit once read as load.
    #[test]
    fn the_normal_force_read_from_contacts_is_what_the_solver_applied() {
        let workcell = Workcell::default();
        let world = World::physical();
        let frames = workcell.arm.link_frames(&Ur10e::HOME);
        for kind in [
            ObjectKind::ChipsCan,
            ObjectKind::WoodBlock,
            ObjectKind::MustardBottle,
        ] {
            let placed = PlacedObject::at(ObjectModel::ycb(kind).unwrap(), 0.0, 0.6, 0.0);
            let weight_n = world.object(&placed).mass_kg * 9.81;
            let scene = Scene {
                objects: vec![placed],
                ..Scene::default()
            };
            for substeps in [1, 2, 4] {
                let config = SimConfig::default();
                let mut engine = RapierWorld::new(&scene, &workcell, &world, &config, &frames);
                for _ in 0..480 {
                    engine.step(substeps);
                }
                let impulse: f64 = engine.objects[0]
                    .colliders
                    .iter()
                    .flat_map(|&c| engine.physics.narrow_phase.contact_pairs_with(c))
                    .map(|pair| normal_impulse(pair.solver_manifolds()))
                    .sum();
                let force_n = impulse * config.physics_rate_hz;
                assert!(
                    (force_n - weight_n).abs() < 0.01 * weight_n,
                    "{kind:?}, {substeps} substeps: {force_n} N read, {weight_n} N weight"
                );
            }
        }
    }
}

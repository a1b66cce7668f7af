//! Whether the robot (arm capsules and gripper boxes) would enter the fixed workcell: the
//! table and the basket. Pure geometry, so the simulator's protective stop and the method's
//! planning ask the same question.

use nalgebra::{Point3, Vector3};
use serde::Serialize;

use crate::geometry::{Cell, lowest_arm_point};
use crate::trajectory::Trajectory;
use crate::ur10e::{Link, LinkFrames};
use crate::workcell::Workcell;

/// A part of the robot: an arm link, or the gripper.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum RobotPart {
    Arm(Link),
    Gripper,
}

/// Something fixed the robot can hit, or a limit it must not cross.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Obstacle {
    Table,
    Basket,
    /// The UR safety plane at the table top (`Cell::safety_plane_z_m`): no arm link below
    /// it, beside the table either.
    SafetyPlane,
}

/// A robot part inside an obstacle.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct Collision {
    pub part: RobotPart,
    pub obstacle: Obstacle,
}

/// An axis-aligned box.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Block {
    min: Point3<f64>,
    max: Point3<f64>,
}

impl Block {
    fn distance_to(&self, p: &Point3<f64>) -> f64 {
        let nearest = p.coords.sup(&self.min.coords).inf(&self.max.coords);
        (p.coords - nearest).norm()
    }
    fn contains(&self, p: &Point3<f64>) -> bool {
        (0..3).all(|i| p[i] >= self.min[i] && p[i] <= self.max[i])
    }
}

/// The fixed blocks of the workcell: the table, the basket's floor and its four walls.
fn obstacles(cell: &Cell) -> Vec<(Obstacle, Block)> {
    let t = cell.table;
    let mut blocks = vec![(
        Obstacle::Table,
        Block {
            min: Point3::new(t.min.x, t.min.y, -cell.table_thickness_m),
            max: Point3::new(t.max.x, t.max.y, 0.0),
        },
    )];
    let (b, w) = (cell.basket, cell.basket_wall_m);
    let (floor, rim) = (cell.basket_floor_z_m - w, cell.basket_rim_z_m);
    let walls = [
        (
            [b.min.x - w, b.min.y - w, floor],
            [b.max.x + w, b.max.y + w, floor + w],
        ),
        (
            [b.min.x - w, b.min.y - w, floor],
            [b.min.x, b.max.y + w, rim],
        ),
        (
            [b.max.x, b.min.y - w, floor],
            [b.max.x + w, b.max.y + w, rim],
        ),
        ([b.min.x, b.min.y - w, floor], [b.max.x, b.min.y, rim]),
        ([b.min.x, b.max.y, floor], [b.max.x, b.max.y + w, rim]),
    ];
    for (min, max) in walls {
        blocks.push((
            Obstacle::Basket,
            Block {
                min: Point3::from(min),
                max: Point3::from(max),
            },
        ));
    }
    blocks
}

/// The first robot part found inside the table or the basket at `frames`, the gripper's
/// fingers `finger_opening_m` from its centre plane (each). Capsules are tested as spheres
/// every quarter radius along their axes (exact to 3 % of the radius); the gripper's boxes by
/// their corners and a grid on their faces.
pub fn collision(
    workcell: &Workcell,
    frames: &LinkFrames,
    finger_opening_m: f64,
) -> Option<Collision> {
    if above_every_obstacle(workcell, frames, finger_opening_m) {
        return None;
    }
    let cell = &workcell.cell;
    let blocks = obstacles(cell);
    for capsule in &workcell.capsules {
        let pose = frames.pose(capsule.link);
        let (a, b) = (pose * capsule.a, pose * capsule.b);
        if a.z.min(b.z) - capsule.radius_m < cell.safety_plane_z_m {
            return Some(Collision {
                part: RobotPart::Arm(capsule.link),
                obstacle: Obstacle::SafetyPlane,
            });
        }
        for p in along_axis(a, b, capsule.radius_m / 4.0) {
            if let Some((obstacle, _)) = blocks
                .iter()
                .find(|(_, block)| block.distance_to(&p) < capsule.radius_m)
            {
                return Some(Collision {
                    part: RobotPart::Arm(capsule.link),
                    obstacle: *obstacle,
                });
            }
        }
    }
    let flange = frames.flange();
    for (centre, half) in workcell.gripper.boxes(finger_opening_m) {
        for p in box_surface_points(&half) {
            let world = flange * Point3::from(centre + p);
            if let Some((obstacle, _)) = blocks.iter().find(|(_, block)| block.contains(&world)) {
                return Some(Collision {
                    part: RobotPart::Gripper,
                    obstacle: *obstacle,
                });
            }
        }
    }
    None
}

/// An object in the fingers, as the arm can strike it: the segment from its base to its top,
/// each in the tool's frame, and its radius around it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HeldObject {
    pub base_in_tool: Point3<f64>,
    pub top_in_tool: Point3<f64>,
    pub radius_m: f64,
}

/// How deep the object `held` in the fingers at `frames` reaches into the arm's pads (the
/// outermost of the arm, over its capsules), the flange's own link's aside (the gripper stands
/// between them): negative, the gap left between them. Tested as spheres every quarter
/// radius along its axis, no finer than `HELD_AXIS_FINEST_STEP_M` (a gripper may report a
/// width of nought).
pub fn held_object_depth_in_arm_m(
    workcell: &Workcell,
    frames: &LinkFrames,
    held: &HeldObject,
) -> f64 {
    let tcp = frames.flange() * workcell.gripper.flange_from_tcp();
    let (base, top) = (tcp * held.base_in_tool, tcp * held.top_in_tool);
    let pads: Vec<_> = workcell
        .pads
        .iter()
        .filter(|pad| pad.link != Link::Wrist3)
        .map(|pad| {
            let block = Block {
                min: pad.min,
                max: pad.max,
            };
            (frames.pose(pad.link).inverse(), block)
        })
        .collect();
    let step_m = (held.radius_m / 4.0).max(HELD_AXIS_FINEST_STEP_M);
    along_axis(base, top, step_m)
        .flat_map(|p| {
            pads.iter().map(move |(link_from_world, block)| {
                held.radius_m - block.distance_to(&(link_from_world * p))
            })
        })
        .fold(f64::NEG_INFINITY, f64::max)
}

/// Whether the tool centre can stand at `tcp`: any inverse-kinematics solution with no part
/// of the robot, fingers open, in the table, the basket or below the safety plane.
pub fn reachable_clear(workcell: &Workcell, tcp: &crate::Pose) -> bool {
    let flange = tcp * workcell.gripper.flange_from_tcp().inverse();
    let open_m = workcell.gripper.max_opening_m / 2.0;
    workcell
        .arm
        .inverse_all(&flange, &crate::ur10e::Ur10e::HOME)
        .is_ok_and(|solutions| {
            solutions
                .iter()
                .any(|q| collision(workcell, &workcell.arm.link_frames(q), open_m).is_none())
        })
}

/// The cheap common case: every part higher than the top of every obstacle.
fn above_every_obstacle(workcell: &Workcell, frames: &LinkFrames, finger_opening_m: f64) -> bool {
    let cell = &workcell.cell;
    let top = cell.basket_rim_z_m.max(0.0).max(cell.safety_plane_z_m);
    lowest_arm_point(&workcell.capsules, frames) > top
        && gripper_lowest_points(workcell, frames, finger_opening_m)
            .iter()
            .all(|p| p.z > top)
}

/// The lowest corner of each of the gripper's boxes at `frames`, in the world.
fn gripper_lowest_points(
    workcell: &Workcell,
    frames: &LinkFrames,
    finger_opening_m: f64,
) -> [Point3<f64>; 3] {
    let flange = frames.flange();
    workcell
        .gripper
        .boxes(finger_opening_m)
        .map(|(centre, half)| {
            // Each axis of the box taken to the side that points down.
            let down: Vector3<f64> = (0..3)
                .map(|i| {
                    let axis = flange.rotation * Vector3::ith(i, half[i]);
                    if axis.z > 0.0 { -axis } else { axis }
                })
                .sum();
            flange * Point3::from(centre) + down
        })
}

/// The lowest point of the gripper over the table along `trajectory`, checked every
/// `step_s`; `None` when the gripper never passes over it. Objects stand on the table, so a
/// free move whose gripper dips low over it can strike one.
pub fn lowest_gripper_over_table_along(
    workcell: &Workcell,
    trajectory: &Trajectory,
    finger_opening_m: f64,
    step_s: f64,
) -> Option<f64> {
    let table = workcell.cell.table;
    let steps = (trajectory.duration() / step_s).ceil() as usize;
    (0..=steps)
        .flat_map(|k| {
            let t = (k as f64 * step_s).min(trajectory.duration());
            let frames = workcell.arm.link_frames(&trajectory.joints_at(t));
            gripper_lowest_points(workcell, &frames, finger_opening_m)
        })
        .filter(|p| table.contains(p.xy()))
        .map(|p| p.z)
        .reduce(f64::min)
}

/// The robot's underside over the table at `frames`: a grid on every face of each skin pad
/// (the pads stand out of the arm by their air cushion, and meet an object first), each arm
/// capsule's lowest point every radius along its axis, and each gripper box's lowest corner,
/// where they stand over the table: what a free move passing low would strike an object with.
pub fn underside_over_table(
    workcell: &Workcell,
    frames: &LinkFrames,
    finger_opening_m: f64,
) -> Vec<Point3<f64>> {
    let mut points: Vec<Point3<f64>> = workcell
        .capsules
        .iter()
        .flat_map(|capsule| {
            let pose = frames.pose(capsule.link);
            along_axis(pose * capsule.a, pose * capsule.b, capsule.radius_m)
                .map(|p| Point3::new(p.x, p.y, p.z - capsule.radius_m))
        })
        .collect();
    points.extend(gripper_lowest_points(workcell, frames, finger_opening_m));
    for pad in &workcell.pads {
        let pose = frames.pose(pad.link);
        let centre = pad.centre().coords;
        points.extend(
            box_surface_points(&pad.half_extents())
                .into_iter()
                .map(|p| pose * Point3::from(centre + p)),
        );
    }
    points.retain(|p| workcell.cell.table.contains(p.xy()));
    points
}

/// The finest a held object's axis is sampled: a thinner object's depth is then off by a
/// fraction of a millimetre.
const HELD_AXIS_FINEST_STEP_M: f64 = 0.0025;

/// Points from `a` to `b`, both included, at most `spacing_m` apart (`spacing_m` > 0).
fn along_axis(a: Point3<f64>, b: Point3<f64>, spacing_m: f64) -> impl Iterator<Item = Point3<f64>> {
    let samples = ((b - a).norm() / spacing_m).ceil().max(1.0) as usize;
    (0..=samples).map(move |k| a + (b - a) * (k as f64 / samples as f64))
}

/// Points on a box's surface about its centre: a 5 × 5 grid on each face.
fn box_surface_points(half: &Vector3<f64>) -> Vec<Vector3<f64>> {
    let steps = [-1.0, -0.5, 0.0, 0.5, 1.0];
    let mut points = Vec::new();
    for axis in 0..3 {
        for side in [-1.0, 1.0] {
            for u in steps {
                for v in steps {
                    let mut p = Vector3::zeros();
                    p[axis] = side * half[axis];
                    p[(axis + 1) % 3] = u * half[(axis + 1) % 3];
                    p[(axis + 2) % 3] = v * half[(axis + 2) % 3];
                    points.push(p);
                }
            }
        }
    }
    points
}

/// The first time along `trajectory` at which the robot would enter the table or the basket,
/// checked every `step_s`, with the collision.
pub fn first_collision_along(
    workcell: &Workcell,
    trajectory: &Trajectory,
    finger_opening_m: f64,
    step_s: f64,
) -> Option<(f64, Collision)> {
    let steps = (trajectory.duration() / step_s).ceil() as usize;
    (0..=steps).find_map(|k| {
        let t = (k as f64 * step_s).min(trajectory.duration());
        let frames = workcell.arm.link_frames(&trajectory.joints_at(t));
        collision(workcell, &frames, finger_opening_m).map(|c| (t, c))
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ur10e::Ur10e;

    #[test]
    fn a_can_held_beside_the_base_and_raised_straight_up_meets_the_forearm_over_it() {
        use std::f64::consts::FRAC_PI_2;
        // random n5/026 (b34f13d + the carry above the objects): a chips can grasped at
        // (-0.27, 0.19), 8 cm up, lifted straight up; at the tool's 0.46-0.47 m its top
        // pressed against the forearm folded over it and the wrist felt 40 N (the joints as
        // recorded then).
        let workcell = Workcell::default();
        let grasped = [2.43236, -1.00716, 2.0678, -1.06065, -2.05747, -FRAC_PI_2];
        let raised = [2.43236, -1.45627, 1.8087, -0.35243, -2.05747, -FRAC_PI_2];
        let tcp = |q: [f64; 6]| {
            workcell.arm.flange_pose(&crate::Joints(q)) * workcell.gripper.flange_from_tcp()
        };
        let at_grasp = tcp(grasped);
        let on_table = |z_m| {
            let t = at_grasp.translation.vector;
            at_grasp.inverse() * Point3::new(t.x, t.y, z_m)
        };
        let can = HeldObject {
            base_in_tool: on_table(0.0),
            top_in_tool: on_table(0.25),
            radius_m: 0.0375,
        };
        let meets = |q: [f64; 6]| {
            let frames = workcell.arm.link_frames(&crate::Joints(q));
            held_object_depth_in_arm_m(&workcell, &frames, &can) > 0.0
        };
        assert!((tcp(grasped).translation.z - 0.08).abs() < 1e-3);
        assert!((tcp(raised).translation.z - 0.472).abs() < 1e-3);
        assert!(!meets(grasped));
        assert!(meets(raised));
        // As thin as a line (the gripper reported no width): still an answer, the can's less
        // its radius (sampled finer).
        let line = HeldObject {
            radius_m: 0.0,
            ..can
        };
        let frames = workcell.arm.link_frames(&crate::Joints(raised));
        let can_depth_m = held_object_depth_in_arm_m(&workcell, &frames, &can);
        let line_depth_m = held_object_depth_in_arm_m(&workcell, &frames, &line);
        let thinner_by_m = can_depth_m - line_depth_m;
        assert!(
            (thinner_by_m - can.radius_m).abs() < 0.005,
            "{thinner_by_m}"
        );
    }

    #[test]
    fn beside_the_base_the_tool_down_probe_cannot_reach_and_a_grasp_from_outside_can() {
        use crate::gripper::{lateral, tool_down};
        use nalgebra::{Translation3, Vector2};
        let workcell = Workcell::default();
        let at = |y: f64, z: f64, rotation| {
            reachable_clear(
                &workcell,
                &crate::Pose::from_parts(Translation3::new(0.0, y, z), rotation),
            )
        };
        // The probe, tool down with its centre 4 cm over the table, reaches no nearer than
        // 0.42 m from the base axis (examples/reach.rs maps every direction): the forearm or
        // the wrist would go below the table top.
        let probe = tool_down(Vector2::x());
        assert!(!at(0.27, 0.04, probe));
        assert!(!at(0.41, 0.04, probe));
        assert!(at(0.43, 0.04, probe));
        // A lateral grasp approaching towards the base reaches an object 0.27 m out; one
        // approaching away from the base does not.
        assert!(at(0.27, 0.10, lateral(-Vector2::y())));
        assert!(!at(0.27, 0.10, lateral(Vector2::y())));
    }

    #[test]
    fn the_home_pose_is_clear_and_an_arm_lowered_into_the_table_is_not() {
        let workcell = Workcell::default();
        let (arm, open) = (&workcell.arm, workcell.gripper.max_opening_m / 2.0);
        assert_eq!(
            collision(&workcell, &arm.link_frames(&Ur10e::HOME), open),
            None
        );
        // Stretched horizontally the pads are 10 cm above the table; lowered 0.2 rad the
        // forearm is in it.
        let level = Ur10e::stretched(std::f64::consts::FRAC_PI_2, 0.0);
        assert_eq!(collision(&workcell, &arm.link_frames(&level), open), None);
        let low = Ur10e::stretched(std::f64::consts::FRAC_PI_2, -0.2);
        let hit = collision(&workcell, &arm.link_frames(&low), open).expect("a collision");
        assert_eq!(hit.obstacle, Obstacle::SafetyPlane);
    }

    #[test]
    fn a_descent_into_the_table_is_found_where_the_fingers_reach_it() {
        let workcell = Workcell::default();
        let (arm, rg6) = (&workcell.arm, &workcell.gripper);
        let open = rg6.max_opening_m / 2.0;
        let down = crate::gripper::tool_down(nalgebra::Vector2::x());
        let tcp = |z: f64| {
            crate::Pose::from_parts(nalgebra::Translation3::new(0.0, 0.6, z), down)
                * rg6.flange_from_tcp().inverse()
        };
        let start = arm.inverse_nearest(&tcp(0.3), &Ur10e::HOME).unwrap();
        // Tool centre to 2 cm: the fingers (3.65 cm below it) end 1.65 cm deep in the table.
        let path = Trajectory::linear_move(
            arm,
            start,
            &rg6.flange_from_tcp(),
            Point3::new(0.0, 0.6, 0.02),
            crate::trajectory::LinearMoveSettings::at_speed(0.1),
        )
        .unwrap();
        let (t, hit) = first_collision_along(&workcell, &path, open, 0.01)
            .expect("the fingers meet the table");
        assert_eq!(
            hit,
            Collision {
                part: RobotPart::Gripper,
                obstacle: Obstacle::Table
            }
        );
        let tip_z = arm.flange_pose(&path.joints_at(t)).translation.z
            - rg6.finger_centre_z_m
            - rg6.finger_half_m.z;
        assert!(
            (-0.002..0.0).contains(&tip_z),
            "found with the tips at {tip_z} m"
        );
    }
    #[test]
    fn reorienting_by_a_joint_move_dips_the_gripper_where_a_straight_line_does_not() {
        use crate::gripper::{lateral, tool_down};
        use crate::trajectory::{JointMoveSettings, LinearMoveSettings};
        use nalgebra::{Translation3, Vector2};
        let workcell = Workcell::default();
        let (arm, rg6) = (&workcell.arm, &workcell.gripper);
        let open = rg6.max_opening_m / 2.0;
        let joints_at = |x: f64, y: f64, rotation, near: &crate::Joints| {
            let tcp = crate::Pose::from_parts(Translation3::new(x, y, 0.36), rotation);
            arm.inverse_nearest(&(tcp * rg6.flange_from_tcp().inverse()), near)
                .unwrap()
        };
        // From the probe's pose at the end of a sweep to a grasp's start 2 cm away, both with
        // the tool centre 36 cm up: the tool turns from pointing down to pointing along −x.
        let probe = joints_at(-0.08, 0.466, tool_down(Vector2::x()), &Ur10e::HOME);
        let grasp = joints_at(-0.10, 0.46, lateral(-Vector2::x()), &probe);
        let turn = Trajectory::joint_move(arm, probe, grasp, JointMoveSettings::default()).unwrap();
        let lowest = lowest_gripper_over_table_along(&workcell, &turn, open, 0.01).unwrap();
        assert!(lowest < 0.27, "the turn keeps the gripper at {lowest} m");

        // Along a straight line the fingers' tips stay 3.65 cm under the tool centre.
        let line = Trajectory::linear_move(
            arm,
            probe,
            &rg6.flange_from_tcp(),
            Point3::new(0.1, 0.6, 0.36),
            LinearMoveSettings::at_speed(0.2),
        )
        .unwrap();
        let lowest = lowest_gripper_over_table_along(&workcell, &line, open, 0.01).unwrap();
        let tips = 0.36 - rg6.finger_half_m.z;
        assert!((lowest - tips).abs() < 1e-6, "{lowest} m, tips at {tips} m");
    }
}

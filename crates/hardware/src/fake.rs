//! A scripted fake [`Robot`] for testing the method's control flow without physics.
//!
//! The arm's kinematics, limits and planning are the real ones (`model::trajectory`), so an
//! unreachable pose is unreachable here too; the world is a few fixed cylinders on the table,
//! found by geometry instead of contact forces:
//!
//! - a probe sweep (tool down, force watched against the motion) stops where the leading
//!   finger's front meets a cylinder below its top;
//! - a descent that watches the force stops where any part of the tool's footprint comes down
//!   on a cylinder (tool down: the body's or a finger's box, as wide open as the fingers are);
//! - a lateral approach that watches the force stops where the palm meets one;
//! - a joint move that watches the skin stops at the first sample where a pad's box reaches a
//!   cylinder, from above or from the side;
//! - closing the gripper holds a cylinder that sits between the jaws; opening it over the
//!   basket clears it.
//!
//! Objects never move: tests about pushing, toppling or slipping belong to the simulator.
//! Every motion is logged for the test to read back.

use std::collections::VecDeque;

use nalgebra::{Point2, Point3, Vector2, Vector3};

use blindgrasp_model::skin::{GRIPPER_PAD, PAD_COUNT};
use blindgrasp_model::trajectory::{JointMoveSettings, LinearMoveSettings, Trajectory};
use blindgrasp_model::ur10e::Ur10e;
use blindgrasp_model::workcell::Workcell;
use blindgrasp_model::{Joints, Pose};

/// A cylinder's points checked against the pads: this far apart up its axis, this many round.
const AXIS_STEP_M: f64 = 0.01;
const ROUND_STEPS: usize = 24;

/// The axis and surface points of an object, `AXIS_STEP_M` apart in height and along its
/// length.
fn cylinder_points(o: &FakeObject) -> impl Iterator<Item = Point3<f64>> + '_ {
    let levels = (o.height_m / AXIS_STEP_M).ceil() as usize;
    let stations = (2.0 * o.half_length.norm() / AXIS_STEP_M).ceil() as usize;
    (0..=stations).flat_map(move |s| {
        let along = if stations == 0 {
            0.0
        } else {
            2.0 * s as f64 / stations as f64 - 1.0
        };
        let middle = o.centre + o.half_length * along;
        (0..=levels).flat_map(move |k| {
            let z = (k as f64 * AXIS_STEP_M).min(o.height_m);
            (0..=ROUND_STEPS).map(move |j| {
                if j == ROUND_STEPS {
                    return Point3::new(middle.x, middle.y, z);
                }
                let angle = std::f64::consts::TAU * j as f64 / ROUND_STEPS as f64;
                Point3::new(
                    middle.x + o.radius_m * angle.cos(),
                    middle.y + o.radius_m * angle.sin(),
                    z,
                )
            })
        })
    })
}

/// The world-aligned box around the box `min`..`max` of the frame `pose`.
fn world_bounds(pose: &Pose, min: Point3<f64>, max: Point3<f64>) -> (Point3<f64>, Point3<f64>) {
    let mut low = Point3::from([f64::INFINITY; 3]);
    let mut high = Point3::from([f64::NEG_INFINITY; 3]);
    for corner in 0..8 {
        let pick = |axis: usize| {
            if corner >> axis & 1 == 0 {
                min[axis]
            } else {
                max[axis]
            }
        };
        let p = pose * Point3::new(pick(0), pick(1), pick(2));
        for axis in 0..3 {
            low[axis] = low[axis].min(p[axis]);
            high[axis] = high[axis].max(p[axis]);
        }
    }
    (low, high)
}

use crate::{
    Detection, GripperState, HardwareError, MotionOutcome, PadReading, Robot, SkinReading,
    StopCause, StopWhen, Wrench,
};

/// A fixed upright cylinder on the table, or, drawn along `half_length` either side of its
/// centre, an upright stadium (an object lying along it, as the fake sees it).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FakeObject {
    pub centre: Point2<f64>,
    pub radius_m: f64,
    pub height_m: f64,
    /// Read by the wrist while held.
    pub mass_kg: f64,
    /// From the centre to one end of its axis; zero for a cylinder.
    pub half_length: Vector2<f64>,
}

impl FakeObject {
    /// An upright cylinder.
    pub fn cylinder(centre: Point2<f64>, radius_m: f64, height_m: f64, mass_kg: f64) -> Self {
        FakeObject {
            centre,
            radius_m,
            height_m,
            mass_kg,
            half_length: Vector2::zeros(),
        }
    }

    /// The point of its axis nearest `p`.
    fn axis_point_nearest(&self, p: Point2<f64>) -> Point2<f64> {
        let length_sq = self.half_length.norm_squared();
        if length_sq == 0.0 {
            return self.centre;
        }
        let along = ((p - self.centre).dot(&self.half_length) / length_sq).clamp(-1.0, 1.0);
        self.centre + self.half_length * along
    }

    /// How far `p` lies from its surface's footprint, inside negative.
    fn distance_m(&self, p: Point2<f64>) -> f64 {
        (p - self.axis_point_nearest(p)).norm() - self.radius_m
    }
}

/// One motion as the fake executed it.
#[derive(Debug, Clone, PartialEq)]
pub enum FakeMotion {
    Joints {
        from: Joints,
        to: Joints,
        settings: JointMoveSettings,
        watched_skin: bool,
        touched_pad: Option<usize>,
    },
    Linear {
        from: Point3<f64>,
        to: Point3<f64>,
        settings: LinearMoveSettings,
        /// Where it stopped on a contact, if it did.
        contact: Option<Point3<f64>>,
        watched_force: bool,
    },
    Gripper {
        closed: bool,
        held: Option<usize>,
    },
}

/// A straight tool motion that watched the force.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WatchedLine {
    pub from: Point3<f64>,
    pub to: Point3<f64>,
    pub contact: Option<Point3<f64>>,
}

pub struct FakeRobot {
    workcell: Workcell,
    joints: Joints,
    time_s: f64,
    time_limit_s: f64,
    opening_m: f64,
    grip: GripperState,
    held: Option<usize>,
    last_skin: SkinReading,
    pub objects: Vec<FakeObject>,
    /// Objects let go over the basket, in order.
    pub cleared: Vec<usize>,
    pub log: Vec<FakeMotion>,
    /// Pads to report touched, each after letting this many skin-watched moves pass.
    pending_skin: VecDeque<(usize, usize)>,
    pending_misses: usize,
    pending_slips: usize,
    pending_topples: usize,
    /// Widths the next closings on an object report instead of its diameter.
    pending_widths: VecDeque<f64>,
}

/// A chips can lying down: its diameter.
const LYING_CAN_HEIGHT_M: f64 = 0.075;

/// The time steps at which the fake looks for contacts along a motion.
const SAMPLE_S: f64 = 0.005;

impl FakeRobot {
    pub fn new(workcell: Workcell, objects: Vec<FakeObject>, time_limit_s: f64) -> Self {
        let opening_m = workcell.gripper.max_opening_m;
        FakeRobot {
            workcell,
            joints: Ur10e::HOME,
            time_s: 0.0,
            time_limit_s,
            opening_m,
            grip: GripperState {
                width_m: opening_m,
                grip_detected: false,
            },
            held: None,
            last_skin: SkinReading {
                time_s: 0.0,
                pads: [PadReading {
                    value: Some(0.0),
                    touched: false,
                }; PAD_COUNT],
            },
            objects,
            cleared: Vec::new(),
            log: Vec::new(),
            pending_skin: VecDeque::new(),
            pending_misses: 0,
            pending_slips: 0,
            pending_topples: 0,
            pending_widths: VecDeque::new(),
        }
    }

    /// The same fake with the arm at `joints` instead of home.
    pub fn starting_at(mut self, joints: Joints) -> Self {
        self.joints = joints;
        self
    }

    /// The linear motions that watched the force, in order: the probe sweeps, descents and
    /// approaches.
    pub fn watched_lines(&self) -> Vec<WatchedLine> {
        self.log
            .iter()
            .filter_map(|m| match m {
                FakeMotion::Linear {
                    from,
                    to,
                    contact,
                    watched_force: true,
                    ..
                } => Some(WatchedLine {
                    from: *from,
                    to: *to,
                    contact: *contact,
                }),
                _ => None,
            })
            .collect()
    }

    fn advance(&mut self, duration_s: f64) -> Result<(), HardwareError> {
        self.time_s += duration_s;
        if self.time_s > self.time_limit_s {
            return Err(HardwareError::TimeLimit {
                limit_s: self.time_limit_s,
            });
        }
        Ok(())
    }

    fn tcp_at(&self, q: &Joints) -> Pose {
        self.workcell.arm.flange_pose(q) * self.workcell.gripper.flange_from_tcp()
    }

    /// The first object the tool touches with the tool at `tcp`, moving along `motion`.
    fn tool_contact(&self, tcp: &Pose, motion: Vector3<f64>) -> Option<usize> {
        let gripper = &self.workcell.gripper;
        let axis = tcp.rotation * Vector3::z();
        let at = Point2::new(tcp.translation.vector.x, tcp.translation.vector.y);
        let tips_z = tcp.translation.vector.z - gripper.finger_half_m.z;
        let lead_m = self.opening_m / 2.0 + 2.0 * gripper.finger_half_m.y;
        let horizontal = Vector2::new(motion.x, motion.y);
        self.objects.iter().enumerate().position(|(i, o)| {
            if Some(i) == self.held || self.cleared.contains(&i) {
                return false;
            }
            let below_top = if axis.z < -0.7 {
                tips_z < o.height_m
            } else {
                tcp.translation.vector.z < o.height_m
            };
            if !below_top {
                return false;
            }
            match horizontal.try_normalize(1e-9) {
                // Tool down, moving sideways: the leading finger.
                Some(dir) if axis.z < -0.7 => {
                    o.distance_m(at + dir * lead_m) <= gripper.finger_half_m.x
                }
                // Lateral, moving along the tool axis: the palm, 4 cm behind the tool centre.
                Some(dir) => o.distance_m(at - dir * 0.04) <= 0.0,
                // Coming down tool down: under the body or a finger.
                None if axis.z < -0.7 => self.comes_down_on(tcp, o),
                // Coming down: anywhere under the tool.
                None => o.distance_m(at) <= lead_m,
            }
        })
    }

    /// Whether the tool, pointing down at `tcp`, has its body or a finger over `o` and lower
    /// than its top (each box's footprint widened by the cylinder's radius, taken round the
    /// point of its axis nearest the box).
    fn comes_down_on(&self, tcp: &Pose, o: &FakeObject) -> bool {
        let gripper = &self.workcell.gripper;
        let flange = tcp * gripper.flange_from_tcp().inverse();
        gripper
            .boxes(self.opening_m / 2.0)
            .iter()
            .any(|(centre, half)| {
                let world = flange * Point3::from(*centre);
                let over = Point2::new(world.x, world.y);
                let d = o.axis_point_nearest(over) - over;
                let (x, y) = (
                    flange.rotation * Vector3::x(),
                    flange.rotation * Vector3::y(),
                );
                world.z - half.z < o.height_m
                    && d.dot(&Vector2::new(x.x, x.y)).abs() <= half.x + o.radius_m
                    && d.dot(&Vector2::new(y.x, y.y)).abs() <= half.y + o.radius_m
            })
    }

    /// A pad whose box reaches into an object at `q`, from above or from the side: a point
    /// of the cylinder (its axis and its surface, every centimetre up and every 15° round)
    /// inside the box.
    fn pad_contact(&self, q: &Joints) -> Option<usize> {
        let frames = self.workcell.arm.link_frames(q);
        let standing = || {
            self.objects
                .iter()
                .enumerate()
                .filter(|(i, _)| Some(*i) != self.held && !self.cleared.contains(i))
                .map(|(_, o)| o)
        };
        self.workcell.pads.iter().find_map(|pad| {
            let pose = frames.pose(pad.link);
            let to_pad = pose.inverse();
            let inside = |p: Point3<f64>| {
                let local = to_pad * p;
                (0..3).all(|i| (pad.min[i]..=pad.max[i]).contains(&local[i]))
            };
            // A point inside the box lies inside both bounding boxes: only a cylinder whose
            // box meets the pad's has its points tested.
            let (low, high) = world_bounds(pose, pad.min, pad.max);
            standing()
                .filter(|o| {
                    let (x_m, y_m) = (
                        o.radius_m + o.half_length.x.abs(),
                        o.radius_m + o.half_length.y.abs(),
                    );
                    o.centre.x + x_m >= low.x
                        && o.centre.x - x_m <= high.x
                        && o.centre.y + y_m >= low.y
                        && o.centre.y - y_m <= high.y
                        && low.z <= o.height_m
                        && high.z >= 0.0
                })
                .any(|o| cylinder_points(o).any(inside))
                .then_some(pad.index)
        })
    }

    /// Walks `path` in time, no further than the run's time limit; the first sample where
    /// `contact` fires, if any.
    fn first_contact<T>(
        &self,
        path: &Trajectory,
        mut contact: impl FnMut(&Joints) -> Option<T>,
    ) -> Option<(f64, Joints, T)> {
        let time_left_s = (self.time_limit_s - self.time_s).max(0.0) + SAMPLE_S;
        let steps = (path.duration().min(time_left_s) / SAMPLE_S).ceil() as usize;
        (1..=steps.max(1)).find_map(|k| {
            let t = (k as f64 * SAMPLE_S).min(path.duration());
            let q = path.joints_at(t);
            contact(&q).map(|found| (t, q, found))
        })
    }

    fn set_skin(&mut self, touched: Option<usize>) {
        self.last_skin.time_s = self.time_s;
        for (i, pad) in self.last_skin.pads.iter_mut().enumerate() {
            let on = Some(i) == touched;
            *pad = PadReading {
                value: Some(if on { 100.0 } else { 0.0 }),
                touched: on,
            };
        }
    }

    /// Logs `motion`, puts the arm at `end` and lets its time pass.
    fn finish(
        &mut self,
        motion: FakeMotion,
        end: Joints,
        duration_s: f64,
        detection: Option<Detection>,
    ) -> Result<MotionOutcome, HardwareError> {
        self.log.push(motion);
        self.joints = end;
        self.advance(duration_s)?;
        Ok(MotionOutcome {
            detection,
            end_time_s: self.time_s,
            end_joints: end,
        })
    }

    /// Queues a pad to report touched on the next motion that watches the skin, whatever the
    /// geometry says (a false positive).
    pub fn queue_skin_touch(&mut self, pad: usize) {
        self.queue_skin_touch_after(0, pad);
    }

    /// Queues a pad to report touched on the skin-watched joint move after the next
    /// `moves_between` of them.
    pub fn queue_skin_touch_after(&mut self, moves_between: usize, pad: usize) {
        self.pending_skin.push_back((moves_between, pad));
    }

    /// The queued touch due on this skin-watched move, if one is.
    fn queued_touch(&mut self) -> Option<usize> {
        match self.pending_skin.front_mut()? {
            (0, _) => self.pending_skin.pop_front().map(|(_, pad)| pad),
            (wait, _) => {
                *wait -= 1;
                None
            }
        }
    }

    /// Makes the next closing of the gripper hold nothing, whatever is between the jaws (an
    /// object that slipped out as the fingers closed).
    pub fn queue_grasp_miss(&mut self) {
        self.pending_misses += 1;
    }

    /// Makes the next closing on an object knock it over instead: it holds nothing, and the
    /// object lies where it stood, as tall as a chips can lying down (7.5 cm).
    pub fn queue_topple(&mut self) {
        self.pending_topples += 1;
    }

    /// Makes the next closings on an object report these widths, in order: a box the fingers
    /// meet at a different angle each time.
    pub fn queue_grasp_widths(&mut self, widths_m: &[f64]) {
        self.pending_widths.extend(widths_m);
    }

    /// Makes the next closing on an object report it gripped (its width, the grip bit) while
    /// the object stays on the table: fingers on an edge it slips out of as it is lifted.
    pub fn queue_grasp_slip(&mut self) {
        self.pending_slips += 1;
    }
}

impl Robot for FakeRobot {
    fn workcell(&self) -> &Workcell {
        &self.workcell
    }

    fn time_s(&self) -> f64 {
        self.time_s
    }

    fn joints(&self) -> Joints {
        self.joints
    }

    fn move_joints(
        &mut self,
        target: Joints,
        settings: JointMoveSettings,
        stop: StopWhen,
    ) -> Result<MotionOutcome, HardwareError> {
        let path = self.joint_path(target, settings)?;
        let start_s = self.time_s;
        let found = if stop.skin_touch {
            match self.queued_touch() {
                Some(pad) => Some((
                    path.duration() / 2.0,
                    path.joints_at(path.duration() / 2.0),
                    pad,
                )),
                None => self.first_contact(&path, |q| self.pad_contact(q)),
            }
        } else {
            None
        };
        let (duration_s, end, detection) = match found {
            Some((t, q, pad)) if pad != GRIPPER_PAD || stop.include_gripper_pad => (
                t,
                q,
                Some(Detection {
                    cause: StopCause::Skin { pads: vec![pad] },
                    time_s: start_s + t,
                    joints: q,
                    tcp: Point3::from(self.tcp_at(&q).translation.vector),
                }),
            ),
            _ => (path.duration(), path.end_joints(), None),
        };
        self.set_skin(found.map(|(_, _, pad)| pad));
        let motion = FakeMotion::Joints {
            from: path.joints_at(0.0),
            to: target,
            settings,
            watched_skin: stop.skin_touch,
            touched_pad: found.map(|(_, _, pad)| pad),
        };
        self.finish(motion, end, duration_s, detection)
    }

    fn move_linear(
        &mut self,
        target: Point3<f64>,
        settings: LinearMoveSettings,
        stop: StopWhen,
    ) -> Result<MotionOutcome, HardwareError> {
        let path = self.linear_path(target, settings)?;
        let from = Point3::from(self.tcp_at(&self.joints).translation.vector);
        let motion = target - from;
        let watched_force = stop.force_above_n.is_some();
        let found = if watched_force {
            let sideways = match stop.force_along {
                Some(_) => motion,
                None => Vector3::zeros(),
            };
            self.first_contact(&path, |q| self.tool_contact(&self.tcp_at(q), sideways))
        } else {
            None
        };
        let start_s = self.time_s;
        let (duration_s, end, detection) = match found {
            Some((t, q, _)) => {
                let tcp = Point3::from(self.tcp_at(&q).translation.vector);
                (
                    t,
                    q,
                    Some(Detection {
                        cause: StopCause::Force {
                            force_n: [0.0, 0.0, 0.0],
                        },
                        time_s: start_s + t,
                        joints: q,
                        tcp,
                    }),
                )
            }
            None => (path.duration(), path.end_joints(), None),
        };
        let motion = FakeMotion::Linear {
            from,
            to: target,
            settings,
            contact: detection.as_ref().map(|d| d.tcp),
            watched_force,
        };
        self.finish(motion, end, duration_s, detection)
    }

    fn wait(&mut self, duration_s: f64) -> Result<(), HardwareError> {
        self.advance(duration_s)
    }

    fn skin(&self) -> SkinReading {
        self.last_skin
    }

    /// Gravity-compensated for the gripper, noise-free: the held object's weight alone.
    fn wrench(&self) -> Wrench {
        let held_kg = self.held.map_or(0.0, |i| self.objects[i].mass_kg);
        Wrench {
            time_s: self.time_s,
            force_n: Vector3::new(0.0, 0.0, -9.81 * held_kg),
            torque_nm: Vector3::zeros(),
        }
    }

    fn open_gripper(&mut self, width_m: f64) -> Result<GripperState, HardwareError> {
        if let Some(i) = self.held.take() {
            let tcp = self.tcp_pose().translation.vector;
            if self
                .workcell
                .cell
                .basket
                .contains(Point2::new(tcp.x, tcp.y))
            {
                self.cleared.push(i);
            } else {
                self.objects[i].centre = Point2::new(tcp.x, tcp.y);
            }
        }
        self.opening_m = width_m.min(self.workcell.gripper.max_opening_m);
        self.grip = GripperState {
            width_m: self.opening_m,
            grip_detected: false,
        };
        self.log.push(FakeMotion::Gripper {
            closed: false,
            held: None,
        });
        self.advance(1.0)?;
        Ok(self.grip)
    }

    fn close_gripper(&mut self, _force_n: f64) -> Result<GripperState, HardwareError> {
        let tcp = self.tcp_pose();
        let at = Point2::new(tcp.translation.vector.x, tcp.translation.vector.y);
        let across = tcp.rotation * Vector3::y();
        let across = Vector2::new(across.x, across.y);
        let opening_m = self.opening_m;
        let missed = self.pending_misses > 0;
        self.pending_misses = self.pending_misses.saturating_sub(1);
        let width_m = |o: &FakeObject| 2.0 * (o.radius_m + o.half_length.dot(&across).abs());
        let between = self.objects.iter().enumerate().position(|(i, o)| {
            let d = o.axis_point_nearest(at) - at;
            !self.cleared.contains(&i)
                && width_m(o) < opening_m
                && tcp.translation.vector.z < o.height_m
                && d.dot(&across).abs() < opening_m / 2.0
                && (d - across * d.dot(&across)).norm() < o.radius_m
        });
        let between = between.filter(|_| !missed);
        let toppled = between.filter(|_| self.pending_topples > 0);
        if let Some(i) = toppled {
            self.pending_topples -= 1;
            self.objects[i].height_m = LYING_CAN_HEIGHT_M;
        }
        let between = between.filter(|_| toppled.is_none());
        let slipped = between.is_some() && self.pending_slips > 0;
        if slipped {
            self.pending_slips -= 1;
        }
        self.held = between.filter(|_| !slipped);
        let scripted_m = between.and_then(|_| self.pending_widths.pop_front());
        self.grip = GripperState {
            width_m: between.map_or(0.0, |i| scripted_m.unwrap_or(width_m(&self.objects[i]))),
            grip_detected: between.is_some(),
        };
        self.opening_m = self.grip.width_m;
        self.log.push(FakeMotion::Gripper {
            closed: true,
            held: self.held,
        });
        self.advance(1.0)?;
        Ok(self.grip)
    }

    fn gripper(&self) -> GripperState {
        self.grip
    }
}

//! Lifting what the fingers closed on, weighing it, and carrying it to the basket (paper
//! II-D): `Carrier` drives it; where the lift ends is the pure function here, the weighing's
//! rule is `force_filter`'s.

use nalgebra::{Point3, UnitQuaternion, Vector2, Vector3};

use blindgrasp_hardware::{LinearMoveSettings, MotionOutcome, Robot, StopWhen};
use blindgrasp_model::clearance::{HeldObject, held_object_depth_in_arm_m};
use blindgrasp_model::geometry::Cell;
use blindgrasp_model::gripper::{lateral, tool_down};
use blindgrasp_model::trajectory::{JointMoveSettings, Trajectory};
use blindgrasp_model::ur10e::LinkFrames;
use blindgrasp_model::workcell::Workcell;
use blindgrasp_model::{Joints, Pose};

use crate::config::{CarryRoute, GraspConfig, HoldCheck, MotionConfig, Release};
use crate::events::{Event, FreeMove, Observer, Phase};
use crate::force_filter::Weighing;
use crate::free_moves::heights_above;
use crate::session::{CLEARANCE_CHECK_STEP_S, Session, Step, is_unreachable};

/// Where a lift from `tcp` ends: `grasp.lift_m` up, and at least at the travel height.
pub fn lift_target(tcp: Point3<f64>, grasp: &GraspConfig, motion: &MotionConfig) -> Point3<f64> {
    Point3::new(
        tcp.x,
        tcp.y,
        (tcp.z + grasp.lift_m).max(motion.travel_height_m),
    )
}

/// Where the gripper opens over the basket for the object released `earlier` others before
/// it: at `drop_point`, or at its spot beside it and below, where the object held
/// `grasp_height_m` over its base (the table top is z = 0) has its base `above_rim_m` over the
/// basket's rim; never above the drop point.
pub fn release_point(
    drop_point: Point3<f64>,
    release: Release,
    earlier: usize,
    grasp_height_m: f64,
    cell: &Cell,
) -> Point3<f64> {
    match release {
        Release::AtDropPoint => drop_point,
        Release::Lowered {
            above_rim_m,
            spot_spacing_m,
        } => {
            let half = spot_spacing_m / 2.0;
            let [dx, dy] =
                [[-half, -half], [half, half], [half, -half], [-half, half]][earlier % 4];
            let z = cell.basket_rim_z_m + above_rim_m + grasp_height_m;
            Point3::new(drop_point.x + dx, drop_point.y + dy, z.min(drop_point.z))
        }
    }
}

/// The tool heights a carry under `CarryRoute::HeldAboveObjects` goes at, lowest first: the
/// first where the held object's base, `held_below_tcp_m` under the tool, is `clear_height_m`
/// over the table, never under where the lift ended (`lifted_z_m`); then `raise_step_m`
/// higher each, up to `max_height_m`.
pub fn carry_heights(
    lifted_z_m: f64,
    held_below_tcp_m: f64,
    (clear_height_m, raise_step_m, max_height_m): (f64, f64, f64),
) -> Vec<f64> {
    let lowest = (held_below_tcp_m + clear_height_m).max(lifted_z_m);
    std::iter::once(lowest)
        .chain(heights_above(lowest, raise_step_m, max_height_m))
        .collect()
}

/// Whether along `path` (checked every `CLEARANCE_CHECK_STEP_S`) the object `held` keeps its
/// base `clear_height_m` over the table wherever it passes over it (or where it starts lower,
/// no lower than there), and comes no deeper into the arm's own pads than touching them (or
/// where it starts deeper, no deeper than there; `held_object_depth_in_arm_m`). A joint move
/// turns the tool, and the object with it; beside the base the forearm folds over the tool.
/// The object's top is an upper bound: where the arm already reaches into it, the object is
/// shorter, and no way may bring the arm nearer.
pub fn keeps_held_clear(
    workcell: &Workcell,
    path: &Trajectory,
    held: &HeldObject,
    clear_height_m: f64,
) -> bool {
    let flange_from_tcp = workcell.gripper.flange_from_tcp();
    let frames_at = |t| workcell.arm.link_frames(&path.joints_at(t));
    let depth_at = |frames: &LinkFrames| held_object_depth_in_arm_m(workcell, frames, held);
    let base_at = |frames: &LinkFrames| frames.flange() * flange_from_tcp * held.base_in_tool;
    let start = frames_at(0.0);
    let floor_m = clear_height_m.min(base_at(&start).z) - 1e-9;
    let allowed_m = depth_at(&start).max(0.0) + 1e-9;
    let steps = (path.duration() / CLEARANCE_CHECK_STEP_S).ceil() as usize;
    (0..=steps).all(|k| {
        let frames = frames_at((k as f64 * CLEARANCE_CHECK_STEP_S).min(path.duration()));
        let base = base_at(&frames);
        let over_table = workcell.cell.table.contains(base.xy());
        (!over_table || base.z >= floor_m) && depth_at(&frames) <= allowed_m
    })
}

/// The object in the fingers closed at `tcp_at_grasp`, `width_m` wide: from the table top
/// under the tool up to `held_height_m` where the grip is lateral (its top is not known
/// where the probe cannot reach), up to the tool centre where it was grasped from above (a
/// low object under the fingers).
pub fn held_object(
    tcp_at_grasp: &Pose,
    grip: Grip,
    held_height_m: f64,
    width_m: f64,
) -> HeldObject {
    let t = tcp_at_grasp.translation.vector;
    let top_m = match grip {
        Grip::Lateral => held_height_m,
        Grip::FromAbove => t.z,
    };
    let in_tool = |z_m| tcp_at_grasp.inverse() * Point3::new(t.x, t.y, z_m);
    HeldObject {
        base_in_tool: in_tool(0.0),
        top_in_tool: in_tool(top_m),
        radius_m: width_m / 2.0,
    }
}

/// One motion of a carry above the objects.
#[derive(Debug, Clone, Copy, PartialEq)]
enum CarryStep {
    /// The tool centre in a straight line to a point.
    Line(Point3<f64>, LinearMoveSettings),
    /// A joint move.
    Joints(Joints, JointMoveSettings),
}

/// How fast the tool centre moves anywhere along `path` (sampled every
/// `CLEARANCE_CHECK_STEP_S`).
pub fn peak_tool_speed_m_s(workcell: &Workcell, path: &Trajectory) -> f64 {
    let flange_from_tcp = workcell.gripper.flange_from_tcp();
    let tcp_at = |t: f64| {
        let q = path.joints_at(t.min(path.duration()));
        (workcell.arm.flange_pose(&q) * flange_from_tcp)
            .translation
            .vector
    };
    let steps = (path.duration() / CLEARANCE_CHECK_STEP_S).ceil() as usize;
    (0..steps)
        .map(|k| k as f64 * CLEARANCE_CHECK_STEP_S)
        .map(|t| (tcp_at(t + CLEARANCE_CHECK_STEP_S) - tcp_at(t)).norm() / CLEARANCE_CHECK_STEP_S)
        .fold(0.0, f64::max)
}

/// The joint move from `from` to `to` at `settings`, slowed where the tool centre would
/// move faster than `max_tool_speed_m_s` (speed and acceleration scaled together, so the
/// path stays the same): a held object swung by the joints goes no faster than the carry's
/// line carries it (a stretched arm's joint move at travel speed swings the tool at 1.1 m/s,
/// and threw a spray bottle out of the fingers).
pub fn gentle_joint_move(
    workcell: &Workcell,
    (from, to): (Joints, Joints),
    settings: JointMoveSettings,
    max_tool_speed_m_s: f64,
) -> Option<(Trajectory, JointMoveSettings)> {
    let mut settings = settings;
    // A joint at its own limit keeps the scaling from being exact: a few rounds close it.
    for _ in 0..4 {
        let path = Trajectory::joint_move(&workcell.arm, from, to, settings).ok()?;
        let peak_m_s = peak_tool_speed_m_s(workcell, &path);
        if peak_m_s <= max_tool_speed_m_s * (1.0 + 1e-6) {
            return Some((path, settings));
        }
        let scale = max_tool_speed_m_s / peak_m_s;
        settings = JointMoveSettings {
            speed_rad_s: settings.speed_rad_s * scale,
            accel_rad_s2: settings.accel_rad_s2 * scale * scale,
        };
    }
    None
}

/// How the fingers hold what they closed on: the tool horizontal (the lateral grasp) or
/// pointing down (`GraspFrom::AboveWhenLow`). The carry keeps the tool so.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Grip {
    Lateral,
    FromAbove,
}

impl Grip {
    /// The tool's turn over the basket where the carry's line cannot be driven.
    fn at_drop(self) -> UnitQuaternion<f64> {
        match self {
            Grip::Lateral => lateral(Vector2::x()),
            Grip::FromAbove => tool_down(Vector2::y()),
        }
    }
}

/// Lifts, weighs and carries one grasped object.
pub(crate) struct Carrier<'s, 'a, R: Robot, O: Observer<R>> {
    session: &'s mut Session<'a, R, O>,
}

impl<'s, 'a, R: Robot, O: Observer<R>> Carrier<'s, 'a, R, O> {
    pub fn new(session: &'s mut Session<'a, R, O>) -> Self {
        Carrier { session }
    }

    /// Lifts what the fingers closed on and, if it holds, carries it over the basket and lets
    /// go; whether it held (if not, the gripper opened where the lift ended).
    pub fn lift_and_place(
        &mut self,
        empty_forces: Option<Vec<Vector3<f64>>>,
        grip: Grip,
    ) -> Step<bool> {
        let tcp_at_grasp = self.session.robot.tcp_pose();
        let held = self.lift(empty_forces.as_deref())?;
        if held {
            self.carry_and_release(&tcp_at_grasp, grip)?;
        }
        Ok(held)
    }

    /// Lift what the fingers closed on; weighed against `empty_forces` (the wrist at the
    /// approach's start) when given. Whether it holds: if not, the gripper opened there.
    fn lift(&mut self, empty_forces: Option<&[Vector3<f64>]>) -> Step<bool> {
        let session = &mut *self.session;
        session.emit(Event::Phase {
            phase: Phase::Placing,
        });
        let config = session.config;
        let lifted = lift_target(session.tcp(), &config.grasp, &config.motion);
        session.robot.move_linear(
            lifted,
            LinearMoveSettings::at_speed(config.motion.descend_speed_m_s),
            StopWhen::NEVER,
        )?;
        let (
            Some(empty),
            HoldCheck::Weigh {
                settle_s,
                min_weight_n,
                ..
            },
        ) = (empty_forces, config.grasp.hold_check)
        else {
            return Ok(true);
        };
        session.robot.wait(settle_s)?;
        let lifted_forces = session.forces_to_weigh()?;
        let weighing = Weighing::of(empty, &lifted_forces);
        let held = weighing.holds(min_weight_n);
        session.emit(Event::Weighed {
            load_n: weighing.load_n,
            noise_n: weighing.noise_n,
            held,
        });
        if !held {
            let max_opening = session.robot.gripper_model().max_opening_m;
            session.robot.open_gripper(max_opening)?;
            session.emit(Event::Phase {
                phase: Phase::Grasping,
            });
        }
        Ok(held)
    }

    /// The held object carried over the basket and let go where `grasp.release` says; the
    /// gripper ends at the drop point's height, straight above where it opened.
    fn carry_and_release(&mut self, tcp_at_grasp: &Pose, grip: Grip) -> Step<()> {
        let session = &mut *self.session;
        let config = session.config;
        let drop_point = config.grasp.drop_point;
        let grasp_height_m = tcp_at_grasp.translation.z;
        let width_m = session.robot.gripper().width_m;
        session.free_move(FreeMove::Carry, |session, watch| {
            carry_to(session, drop_point, (tcp_at_grasp, grip, width_m), watch)
        })?;
        let cell = &session.robot.workcell().cell;
        let earlier = session
            .timeline
            .iter()
            .filter(|e| e.event == Event::Released)
            .count();
        let release = config.grasp.release;
        let release_at = release_point(drop_point, release, earlier, grasp_height_m, cell);
        let above = Point3::new(release_at.x, release_at.y, drop_point.z);
        let lowered = release_at != drop_point && lower(session, above, release_at)?;
        if grip == Grip::Lateral {
            lean_towards_basket_middle(session, config.grasp.release_lean_rad)?;
        }
        let max_opening = session.robot.gripper_model().max_opening_m;
        session.robot.open_gripper(max_opening)?;
        session.robot.wait(config.grasp.release_wait_s)?;
        session.emit(Event::Released);
        if lowered {
            let rise = LinearMoveSettings::at_speed(config.motion.rise_speed_m_s);
            session.robot.move_linear(above, rise, StopWhen::NEVER)?;
        }
        Ok(())
    }
}

/// The tool turned about its approach (the last joint) so that the held object leans
/// `lean_rad` from upright towards the basket's middle; not where the joint cannot turn so.
fn lean_towards_basket_middle<R: Robot, O: Observer<R>>(
    session: &mut Session<'_, R, O>,
    lean_rad: f64,
) -> Step<()> {
    if lean_rad <= 0.0 {
        return Ok(());
    }
    let middle = session.robot.workcell().cell.basket.centre();
    let approach = session.robot.tcp_pose() * Vector3::z();
    let towards = middle - session.tcp().xy();
    // Turned by φ about the approach, "up" goes to up·cos φ + (approach × up)·sin φ.
    let side = approach.cross(&Vector3::z()).xy().dot(&towards);
    let turn_rad = if side >= 0.0 { lean_rad } else { -lean_rad };
    let turned = session.robot.joints().with_tool_turned(turn_rad);
    match session
        .robot
        .move_joints(turned, session.config.motion.travel, StopWhen::NEVER)
    {
        Err(e) if is_unreachable(&e) => Ok(()),
        moved => moved.map(|_| ()),
    }
}

/// The held object to `above` its spot and straight down to `release_at`, watched as the
/// carry is (a stop lets go where it stopped); whether the arm moved (not where it cannot drive
/// the lines).
fn lower<R: Robot, O: Observer<R>>(
    session: &mut Session<'_, R, O>,
    above: Point3<f64>,
    release_at: Point3<f64>,
) -> Step<bool> {
    let carry = session.config.motion.carry;
    let down = LinearMoveSettings::at_speed(session.config.motion.descend_speed_m_s);
    let tcp = session.tcp();
    let moves = [(above, carry), (release_at, down)];
    for (to, settings) in moves.into_iter().filter(|(to, _)| (to - tcp).norm() > 1e-9) {
        let watch = session.free_move_stop(FreeMove::Carry);
        match session.robot.move_linear(to, settings, watch) {
            Err(e) if is_unreachable(&e) => return Ok(false),
            Err(e) => return Err(e),
            Ok(moved) if moved.detection.is_some() => return Ok(true),
            Ok(_) => {}
        }
    }
    Ok(true)
}

/// The held object to `drop_point`, stopping as `stop` says: above the objects where the
/// carry route says so and a way there exists (`way_above`); else a straight line from where
/// it is, which keeps the object level (a joint move dips between its ends, and a wide object
/// then clips the table's edge), and a joint move only where the line cannot be driven.
fn carry_to<R: Robot, O: Observer<R>>(
    session: &mut Session<'_, R, O>,
    drop_point: Point3<f64>,
    (tcp_at_grasp, grip, width_m): (&Pose, Grip, f64),
    stop: StopWhen,
) -> Step<MotionOutcome> {
    if let CarryRoute::HeldAboveObjects { held_height_m, .. } = session.config.motion.carry_route {
        let held = held_object(tcp_at_grasp, grip, held_height_m, width_m);
        if let Some(steps) = way_above(session, drop_point, grip, &held) {
            return carry_along(session, steps, stop);
        }
    }
    let motion = &session.config.motion;
    match session.robot.move_linear(drop_point, motion.carry, stop) {
        Err(e) if is_unreachable(&e) => {
            let drop = session.reach(drop_point, grip.at_drop())?;
            session.robot.move_joints(drop, motion.travel, stop)
        }
        carried => carried,
    }
}

/// Under `CarryRoute::HeldAboveObjects`, a way the arm can drive with the object `held`
/// clear (`keeps_held_clear`), at the lowest of the heights (`carry_heights`) that has one:
/// straight up there and the level line to over the drop point, the tool's orientation kept;
/// or, where that cannot be driven (beside the base the arm must change its shape to reach
/// the basket), from there a joint move to over the drop point; or a joint move to that
/// height over where the object stood, the tool turned to its orientation over the basket,
/// then the level line or a joint move to over the drop point. Then straight to the drop
/// point. Every joint move no faster at the tool than the carry's line (`gentle_joint_move`).
/// (A joint move straight to the basket dips the object 10–15 cm between its ends; the turn
/// in place can take an IK solution whose tool loops a metre up and back.)
fn way_above<R: Robot, O: Observer<R>>(
    session: &Session<'_, R, O>,
    drop_point: Point3<f64>,
    grip: Grip,
    held: &HeldObject,
) -> Option<Vec<CarryStep>> {
    let motion = &session.config.motion;
    let CarryRoute::HeldAboveObjects {
        clear_height_m,
        raise_step_m,
        max_height_m,
        ..
    } = motion.carry_route
    else {
        return None;
    };
    let (workcell, tcp) = (session.robot.workcell(), session.robot.tcp_pose());
    let flange_from_tcp = workcell.gripper.flange_from_tcp();
    let (here, at_here) = (Point3::from(tcp.translation.vector), session.robot.joints());
    let held_below_tcp_m = here.z - (tcp * held.base_in_tool).z;
    let heights = carry_heights(
        here.z,
        held_below_tcp_m,
        (clear_height_m, raise_step_m, max_height_m),
    );
    let vertical = LinearMoveSettings::at_speed(motion.descend_speed_m_s);
    let clear = |path: &Trajectory| keeps_held_clear(workcell, path, held, clear_height_m);
    let line = |from: Joints, to: Point3<f64>, settings| {
        Trajectory::linear_move(&workcell.arm, from, &flange_from_tcp, to, settings)
            .ok()
            .filter(|path| session.check_clearance(path).is_ok() && clear(path))
            .map(|path| (CarryStep::Line(to, settings), path.end_joints()))
    };
    let joint_move = |from: Joints, to: Joints| {
        let carry_m_s = motion.carry.speed_m_s;
        let (path, settings) = gentle_joint_move(workcell, (from, to), motion.travel, carry_m_s)?;
        (session.check_clearance(&path).is_ok() && clear(&path))
            .then_some((CarryStep::Joints(to, settings), to))
    };
    let way_at = |z: f64| {
        let (above, over_drop) = (
            Point3::new(here.x, here.y, z),
            Point3::new(drop_point.x, drop_point.y, z),
        );
        let up = line(at_here, above, vertical);
        let level = || {
            let (up, risen) = up?;
            let (leg, end) = line(risen, over_drop, motion.carry)?;
            Some((vec![up, leg], end))
        };
        let risen = up.map(|(step, risen)| (vec![step], risen));
        // From where it rose to, the joints straight to over the drop point.
        let joints_over = || {
            let (mut steps, from) = risen.clone()?;
            let (leg, end) = joint_move(from, session.reach(over_drop, grip.at_drop()).ok()?)?;
            steps.push(leg);
            Some((steps, end))
        };
        // Turned where it rose to, else on the way up.
        let turned = || {
            risen
                .clone()
                .into_iter()
                .chain([(vec![], at_here)])
                .find_map(|(mut steps, from)| {
                    let (turn, turned) =
                        joint_move(from, session.reach(above, grip.at_drop()).ok()?)?;
                    let (leg, end) = line(turned, over_drop, motion.carry).or_else(|| {
                        joint_move(turned, session.reach(over_drop, grip.at_drop()).ok()?)
                    })?;
                    steps.extend([turn, leg]);
                    Some((steps, end))
                })
        };
        let (mut steps, end) = level().or_else(joints_over).or_else(turned)?;
        let (down, _) = line(end, drop_point, vertical)?;
        steps.push(down);
        Some(steps)
    };
    heights.into_iter().find_map(way_at)
}

/// The carry's `steps` one after the other, each stopping as `stop` says (none where the tool
/// is at its end already); the first that stopped, or the last.
fn carry_along<R: Robot, O: Observer<R>>(
    session: &mut Session<'_, R, O>,
    steps: Vec<CarryStep>,
    stop: StopWhen,
) -> Step<MotionOutcome> {
    let mut last = None;
    for step in steps {
        let outcome = match step {
            CarryStep::Line(to, _) if (to - session.tcp()).norm() < 1e-9 => continue,
            CarryStep::Line(to, settings) => session.robot.move_linear(to, settings, stop)?,
            CarryStep::Joints(q, settings) => session.robot.move_joints(q, settings, stop)?,
        };
        let stopped = outcome.detection.is_some();
        last = Some(outcome);
        if stopped {
            break;
        }
    }
    Ok(last.unwrap_or_else(|| MotionOutcome {
        detection: None,
        end_time_s: session.robot.time_s(),
        end_joints: session.robot.joints(),
    }))
}

#[cfg(test)]
mod tests {
    use std::f64::consts::FRAC_PI_2;

    use blindgrasp_hardware::fake::{FakeMotion, FakeObject, FakeRobot};

    use super::*;
    use crate::presets::Method;

    /// What a carry did, each of its motions replayed from where the arm stood at the
    /// speeds it was commanded: the lowest the held object's base came over the table, the
    /// highest the tool centre went, the fastest it moved, and whether the object was let go
    /// over the basket.
    struct Carried {
        lowest_base_m: f64,
        highest_tcp_m: f64,
        peak_tool_m_s: f64,
        placed: bool,
    }

    /// A cylinder (`radius_m`, `height_m`) grasped from the side at `grasp_z_m` under where
    /// the arm stands at `lifted` (the lift's end), carried to the basket under `route`.
    fn carry_from(
        (lifted, grasp_z_m): (Joints, f64),
        (radius_m, height_m): (f64, f64),
        route: CarryRoute,
    ) -> Carried {
        let mut config = Method::named("map").unwrap().config;
        config.motion.carry_route = route;
        let workcell = Workcell::default();
        let flange_from_tcp = workcell.gripper.flange_from_tcp();
        let at_lift = workcell.arm.flange_pose(&lifted) * flange_from_tcp;
        let mut at_grasp = at_lift;
        at_grasp.translation.z = grasp_z_m;
        let centre = at_grasp.translation.vector.xy().into();
        let held = FakeObject::cylinder(centre, radius_m, height_m, 0.6);
        let mut robot = FakeRobot::new(workcell.clone(), vec![held], 600.0).starting_at(lifted);
        let line = LinearMoveSettings::at_speed(config.motion.descend_speed_m_s);
        robot
            .move_linear(at_grasp.translation.vector.into(), line, StopWhen::NEVER)
            .unwrap();
        robot.close_gripper(config.grasp.force_n).unwrap();
        robot
            .move_linear(at_lift.translation.vector.into(), line, StopWhen::NEVER)
            .unwrap();
        robot.log.clear();
        let held = held_object(&at_grasp, Grip::Lateral, 0.0, 0.0);
        let mut observer = ();
        let mut session = Session::new(&mut robot, &config, &mut observer);
        Carrier::new(&mut session)
            .carry_and_release(&at_grasp, Grip::Lateral)
            .unwrap();
        let base_over_table = |q: &Joints| {
            let base = workcell.arm.flange_pose(q) * flange_from_tcp * held.base_in_tool;
            workcell.cell.table.contains(base.xy()).then_some(base.z)
        };
        let mut q = lifted;
        let mut carried = Carried {
            lowest_base_m: f64::INFINITY,
            highest_tcp_m: f64::NEG_INFINITY,
            peak_tool_m_s: 0.0,
            placed: robot.cleared == vec![0],
        };
        for motion in &robot.log {
            let path = match motion {
                FakeMotion::Joints { to, settings, .. } => {
                    Trajectory::joint_move(&workcell.arm, q, *to, *settings)
                }
                FakeMotion::Linear { to, settings, .. } => {
                    Trajectory::linear_move(&workcell.arm, q, &flange_from_tcp, *to, *settings)
                }
                FakeMotion::Gripper { .. } => continue,
            }
            .unwrap();
            carried.peak_tool_m_s = carried
                .peak_tool_m_s
                .max(peak_tool_speed_m_s(&workcell, &path));
            for k in 0..=100 {
                let at = path.joints_at(path.duration() * k as f64 / 100.0);
                let tcp_z = (workcell.arm.flange_pose(&at) * flange_from_tcp)
                    .translation
                    .z;
                carried.highest_tcp_m = carried.highest_tcp_m.max(tcp_z);
                let lowest = carried.lowest_base_m;
                carried.lowest_base_m = base_over_table(&at).map_or(lowest, |z| lowest.min(z));
            }
            q = path.end_joints();
        }
        carried
    }

    /// random n5/000 (b34f13d): a mustard bottle 0.35 m from the base's axis, grasped from
    /// the side 8 cm up and lifted to 0.36 m (the joints as recorded there).
    const MUSTARD_BESIDE_THE_BASE: (Joints, f64) = (
        Joints([1.76816, -1.45311, 2.02495, -0.57184, -2.40346, -FRAC_PI_2]),
        0.08,
    );

    #[test]
    fn a_carry_from_beside_the_base_keeps_the_held_objects_base_as_high_as_after_the_lift() {
        let map_route = Method::named("map").unwrap().config.motion.carry_route;
        let above = carry_from(MUSTARD_BESIDE_THE_BASE, (0.03, 0.19), map_route);
        assert!(above.placed);
        assert!(
            above.lowest_base_m >= 0.28 - 1e-3,
            "{}",
            above.lowest_base_m
        );
        // The arm changes its shape on the way, the joints slowed to the carry's speed.
        let carry_m_s = Method::named("map").unwrap().config.motion.carry.speed_m_s;
        assert!(
            above.peak_tool_m_s <= carry_m_s * 1.01,
            "{}",
            above.peak_tool_m_s
        );
        // The direct carry: the line cannot be driven from there, and the joint move to the
        // basket dips the bottle's base to 14 cm, through a 19 cm bottle standing on the way.
        let direct = carry_from(MUSTARD_BESIDE_THE_BASE, (0.03, 0.19), CarryRoute::Direct);
        assert!(direct.placed);
        assert!(direct.lowest_base_m < 0.16, "{}", direct.lowest_base_m);
    }

    /// Triples windex_bottle+bleach_cleanser+chips_can rep 9 (298feff): the spray bottle at
    /// (0.248, 0.750) grasped from the side 23 cm up and lifted to 0.38 m (the joints as
    /// recorded). The
    /// tool turned where it rose took the IK solution nearest in joints, pan and elbow
    /// flipped: the tool looped up to 1.48 m and back at 1.1 m/s and threw the bottle out.
    #[test]
    fn a_carry_from_the_far_corner_neither_loops_the_tool_high_nor_swings_it_faster_than_the_carry()
    {
        let lifted = Joints([0.634, -1.129, 1.590, -0.462, -0.428, -FRAC_PI_2]);
        let config = Method::named("map").unwrap().config;
        let carried = carry_from((lifted, 0.23), (0.045, 0.27), config.motion.carry_route);
        assert!(carried.placed);
        let CarryRoute::HeldAboveObjects { max_height_m, .. } = config.motion.carry_route else {
            panic!("map carries above the objects");
        };
        let highest_allowed_m = max_height_m + config.grasp.lift_m;
        assert!(
            carried.highest_tcp_m <= highest_allowed_m,
            "{}",
            carried.highest_tcp_m
        );
        let carry_m_s = config.motion.carry.speed_m_s;
        assert!(
            carried.peak_tool_m_s <= carry_m_s * 1.01,
            "{}",
            carried.peak_tool_m_s
        );
    }

    #[test]
    fn a_gentle_joint_move_ends_where_the_joint_move_does_with_the_tool_no_faster_than_asked() {
        let workcell = Workcell::default();
        let travel = Method::named("map").unwrap().config.motion.travel;
        let from = Joints([0.634, -1.143, 1.573, -0.430, -0.428, -FRAC_PI_2]);
        let to = Joints([-1.253, -1.938, -1.661, -2.683, 0.317, -FRAC_PI_2]);
        let fast = Trajectory::joint_move(&workcell.arm, from, to, travel).unwrap();
        assert!(peak_tool_speed_m_s(&workcell, &fast) > 1.0);
        let (gentle, settings) = gentle_joint_move(&workcell, (from, to), travel, 0.5).unwrap();
        assert!(peak_tool_speed_m_s(&workcell, &gentle) <= 0.5 * (1.0 + 1e-6));
        assert!(settings.speed_rad_s < travel.speed_rad_s);
        assert_eq!(gentle.end_joints(), fast.end_joints());
        assert!(gentle.duration() > fast.duration());
    }

    #[test]
    fn a_carry_goes_where_the_held_base_clears_the_tallest_object_or_higher() {
        let heights = carry_heights(0.36, 0.08, (0.30, 0.05, 0.50));
        assert_eq!(heights.len(), 3);
        assert!((heights[0] - 0.38).abs() < 1e-12 && (heights[2] - 0.48).abs() < 1e-12);
        // Lifted higher than that already: from where the lift ended.
        assert!((carry_heights(0.45, 0.08, (0.30, 0.05, 0.50))[0] - 0.45).abs() < 1e-12);
    }

    #[test]
    fn a_lift_rises_by_its_height_and_at_least_to_the_travel_height() {
        let config = Method::named("map").unwrap().config;
        let (grasp, motion) = (&config.grasp, &config.motion);
        let low = lift_target(Point3::new(0.1, 0.6, 0.05), grasp, motion);
        assert_eq!(low.z, motion.travel_height_m.max(0.05 + grasp.lift_m));
        let high_z = motion.travel_height_m + 0.1;
        let high = lift_target(Point3::new(0.1, 0.6, high_z), grasp, motion);
        assert!((high.z - (high_z + grasp.lift_m)).abs() < 1e-12);
        assert_eq!((high.x, high.y), (0.1, 0.6));
    }

    #[test]
    fn a_lowered_release_puts_the_base_over_the_rim_at_its_spot_and_never_above_the_drop_point() {
        let cell = Cell::default();
        let drop = Point3::new(0.75, 0.85, 0.45);
        let lowered = Release::Lowered {
            above_rim_m: 0.02,
            spot_spacing_m: 0.2,
        };
        let at = |earlier, height_m| release_point(drop, lowered, earlier, height_m, &cell);
        assert!((at(0, 0.10).z - (cell.basket_rim_z_m + 0.12)).abs() < 1e-12);
        let spots: Vec<_> = (0..4).map(|n| (at(n, 0.1) - drop).xy()).collect();
        for (i, a) in spots.iter().enumerate() {
            assert!((a.abs() - Vector2::new(0.1, 0.1)).norm() < 1e-12, "{a}");
            for b in &spots[i + 1..] {
                assert!((a - b).norm() >= 0.2 - 1e-12, "{a} {b}");
            }
            assert!(cell.basket.contains(drop.xy() + a));
        }
        assert_eq!(at(4, 0.1), at(0, 0.1));
        assert_eq!(at(0, 0.60).z, drop.z);
        let at_drop = release_point(drop, Release::AtDropPoint, 3, 0.1, &cell);
        assert_eq!(at_drop, drop);
    }
}

//! Lifting what the fingers closed on, weighing it, and carrying it to the basket (paper
//! II-D): `Carrier` drives it; where the lift ends is the pure function here, the weighing's
//! rule is `force_filter`'s.

use nalgebra::{Point3, UnitQuaternion, Vector2, Vector3};

use blindgrasp_hardware::{LinearMoveSettings, MotionOutcome, Robot, StopWhen};
use blindgrasp_model::geometry::Cell;
use blindgrasp_model::gripper::{lateral, tool_down};

use crate::config::{GraspConfig, HoldCheck, MotionConfig, Release};
use crate::events::{Event, FreeMove, Observer, Phase};
use crate::force_filter::Weighing;
use crate::session::{Session, Step, is_unreachable};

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
        let grasp_height_m = self.session.tcp().z;
        let held = self.lift(empty_forces.as_deref())?;
        if held {
            self.carry_and_release(grasp_height_m, grip)?;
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
    fn carry_and_release(&mut self, grasp_height_m: f64, grip: Grip) -> Step<()> {
        let session = &mut *self.session;
        let config = session.config;
        let drop_point = config.grasp.drop_point;
        session.free_move(FreeMove::Carry, |session, watch| {
            carry_to(session, drop_point, grip, watch)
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

/// The held object to `drop_point`, stopping as `stop` says. A straight line at the carry
/// height keeps the object level and high (a joint move dips between its ends, and a wide
/// object then clips the table's edge); a joint move only where the line cannot be driven.
fn carry_to<R: Robot, O: Observer<R>>(
    session: &mut Session<'_, R, O>,
    drop_point: Point3<f64>,
    grip: Grip,
    stop: StopWhen,
) -> Step<MotionOutcome> {
    let motion = &session.config.motion;
    match session.robot.move_linear(drop_point, motion.carry, stop) {
        Err(e) if is_unreachable(&e) => {
            let drop = session.reach(drop_point, grip.at_drop())?;
            session.robot.move_joints(drop, motion.travel, stop)
        }
        carried => carried,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::presets::Method;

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

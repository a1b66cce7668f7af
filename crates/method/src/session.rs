//! The executor: one run of the method on one robot — the robot, the parameters, the
//! timeline and what the run has learnt (the map, the force mean) — and the tool motions every
//! stage uses, each the thin layer that turns a rule (`free_moves`, the stages' planners) into
//! `Robot` calls and events. The stages (`scan`, `localize`, `grasp`, `carry`, `baseline`)
//! drive it; none of them holds state of its own beyond one call.

use nalgebra::{Point2, Point3, Translation3, UnitQuaternion, Vector2, Vector3};

use blindgrasp_hardware::{
    Detection, HardwareError, LinearMoveSettings, MotionOutcome, PlanError, Robot, StopWhen,
};
use blindgrasp_model::clearance::{
    first_collision_along, lowest_gripper_over_table_along, underside_over_table,
};
use blindgrasp_model::geometry::lowest_arm_point;
use blindgrasp_model::trajectory::Trajectory;
use blindgrasp_model::ur10e::Ur10e;
use blindgrasp_model::{Joints, Pose};

use crate::config::{ForceFilter, FreeMoveWatch, KnownGround, MethodConfig, TravelRoute};
use crate::events::{Event, FreeMove, Observer, TimedEvent};
use crate::force_filter::{RestNoise, weighing_window, with_force_mean};
use crate::free_moves;
use crate::map::TableMap;

pub(crate) struct Session<'a, R: Robot, O: Observer<R>> {
    pub robot: &'a mut R,
    pub config: &'a MethodConfig,
    observer: &'a mut O,
    pub timeline: Vec<TimedEvent>,
    /// The wrist's noise at rest, once the run has measured it: the force mean of every
    /// force stop after, and the weighings' sample counts.
    pub rest_noise: Option<RestNoise>,
    /// What the run has learnt of the table, from every event so far.
    pub map: TableMap,
}

/// A motion failed for a reason that ends only this step of the method (unreachable pose),
/// or the whole run (time limit, physics).
pub(crate) type Step<T> = Result<T, HardwareError>;

/// Planned motions are checked against the fixed workcell this often along their time: at the
/// travel speed a link moves under 2 cm between checks, less than any capsule's radius.
pub(crate) const CLEARANCE_CHECK_STEP_S: f64 = 0.01;

pub(crate) fn is_unreachable(error: &HardwareError) -> bool {
    matches!(error, HardwareError::Plan(_))
}

impl<'a, R: Robot, O: Observer<R>> Session<'a, R, O> {
    pub fn new(robot: &'a mut R, config: &'a MethodConfig, observer: &'a mut O) -> Self {
        let map = TableMap::new(robot.workcell());
        Session {
            map,
            robot,
            config,
            observer,
            timeline: Vec::new(),
            rest_noise: None,
        }
    }

    pub fn emit(&mut self, event: Event) {
        let timed = TimedEvent {
            time_s: self.robot.time_s(),
            event,
        };
        self.map.observe(&timed.event);
        self.observer.on_event(self.robot, &timed);
        self.timeline.push(timed);
    }

    /// The IK solution nearest the current joints that keeps every arm link above the table
    /// (IK alone happily puts the elbow under it).
    pub fn reach(&self, tcp: Point3<f64>, rotation: UnitQuaternion<f64>) -> Step<Joints> {
        let pose = Pose::from_parts(Translation3::from(tcp.coords), rotation);
        let flange = pose * self.robot.gripper_model().flange_from_tcp().inverse();
        let workcell = self.robot.workcell();
        let capsules = &workcell.capsules;
        workcell
            .arm
            .inverse_all(&flange, &self.robot.joints())
            .map_err(|e| HardwareError::Plan(PlanError::from(e)))?
            .into_iter()
            .find(|q| {
                lowest_arm_point(capsules, &workcell.arm.link_frames(q))
                    >= self.config.motion.min_arm_clearance_m
            })
            .ok_or(HardwareError::Plan(PlanError::Unreachable(
                blindgrasp_model::ur10e::IkError::OutsideJointLimits,
            )))
    }

    /// A free joint move (nothing is near), refused before it starts when the way there
    /// would take a part of the robot into the table, the basket or below the table top;
    /// watched as the config says.
    pub fn travel_to(&mut self, target: Joints) -> Step<MotionOutcome> {
        self.free_move(FreeMove::Travel, |session, watch| {
            session.travel_once(target, watch)
        })
    }

    /// A free move `go`, watched as the config says. After a stop, the event, a climb, and
    /// the move once more from there; stopped again, the move goes on unwatched (the robot's
    /// own force limit still guards it): a run must not end for a way it cannot see.
    pub fn free_move(
        &mut self,
        motion: FreeMove,
        go: impl Fn(&mut Self, StopWhen) -> Step<MotionOutcome>,
    ) -> Step<MotionOutcome> {
        let FreeMoveWatch::SkinAndForce { climb_m, .. } = self.config.motion.free_move_watch else {
            // Unwatched, a stop is the robot's own, and the method goes on from there.
            return go(self, StopWhen::NEVER);
        };
        let outcome = go(self, self.free_move_stop(motion))?;
        let Some(stopped) = outcome.detection else {
            return Ok(outcome);
        };
        self.emit_free_move_stop(motion, stopped);
        self.climb(climb_m)?;
        let outcome = go(self, self.free_move_stop(motion))?;
        let Some(stopped) = outcome.detection else {
            return Ok(outcome);
        };
        self.emit_free_move_stop(motion, stopped);
        go(self, StopWhen::NEVER)
    }

    /// What a free move of kind `motion` watches, starting now (`free_moves::watch`).
    pub(crate) fn free_move_stop(&self, motion: FreeMove) -> StopWhen {
        let pads_clear = self.robot.skin().touched_pads().is_empty();
        free_moves::watch(self.config.motion.free_move_watch, motion, pads_clear)
    }

    /// The tool `climb_m` straight up, out of whatever stopped it; skipped where the arm
    /// cannot drive it.
    fn climb(&mut self, climb_m: f64) -> Step<()> {
        let up = free_moves::climb_target(self.tcp(), climb_m);
        let speed = LinearMoveSettings::at_speed(self.config.motion.descend_speed_m_s);
        match self.robot.move_linear(up, speed, StopWhen::NEVER) {
            Err(e) if !is_unreachable(&e) => Err(e),
            _ => Ok(()),
        }
    }

    fn emit_free_move_stop(&mut self, motion: FreeMove, stopped: Detection) {
        self.emit(Event::FreeMoveStopped {
            motion,
            tcp: stopped.tcp,
            cause: stopped.cause,
        });
    }

    /// The travel's joint move, or its way above the objects; either stops as `watch` says.
    fn travel_once(&mut self, target: Joints, watch: StopWhen) -> Step<MotionOutcome> {
        let travel = self.config.motion.travel;
        let path = Trajectory::joint_move(self.robot.arm(), self.robot.joints(), target, travel)?;
        self.check_clearance(&path)?;
        let Some(above) = self.way_above_objects(&path, target) else {
            return self.robot.move_joints(target, travel, watch);
        };
        let outcome = self.robot.move_joints(above, travel, watch)?;
        if outcome.detection.is_some() {
            return Ok(outcome);
        }
        let end =
            self.robot.arm().flange_pose(&target) * self.robot.gripper_model().flange_from_tcp();
        self.robot.move_linear(
            Point3::from(end.translation.vector),
            LinearMoveSettings::at_speed(self.config.motion.rise_speed_m_s),
            watch,
        )
    }

    /// Where `path` would take the gripper below the route's clear height over the table,
    /// the joints of the lowest pose above `target`'s tool centre, in its orientation, that
    /// the arm reaches with the gripper clear and comes down from in a straight line.
    fn way_above_objects(&self, path: &Trajectory, target: Joints) -> Option<Joints> {
        let TravelRoute::AboveObjects {
            clear_height_m,
            raise_step_m,
            max_height_m,
        } = self.config.motion.travel_route
        else {
            return None;
        };
        let (workcell, opening_m) = (self.robot.workcell(), self.robot.gripper().width_m / 2.0);
        let dips = |path: &Trajectory| {
            lowest_gripper_over_table_along(workcell, path, opening_m, CLEARANCE_CHECK_STEP_S)
                .is_some_and(|z| z < clear_height_m)
        };
        if !dips(path) {
            return None;
        }
        let flange_from_tcp = self.robot.gripper_model().flange_from_tcp();
        let end = workcell.arm.flange_pose(&target) * flange_from_tcp;
        let down_speed = LinearMoveSettings::at_speed(self.config.motion.rise_speed_m_s);
        let mut heights = free_moves::heights_above(end.translation.z, raise_step_m, max_height_m);
        heights.find_map(|z| {
            let above = Point3::new(end.translation.x, end.translation.y, z);
            let q = self.reach(above, end.rotation).ok()?;
            let up = Trajectory::joint_move(
                self.robot.arm(),
                self.robot.joints(),
                q,
                self.config.motion.travel,
            )
            .ok()?;
            let down = Trajectory::linear_move(
                self.robot.arm(),
                q,
                &flange_from_tcp,
                Point3::from(end.translation.vector),
                down_speed,
            )
            .ok()?;
            let clear = !dips(&up) && self.check_clearance(&up).is_ok();
            (clear && self.check_clearance(&down).is_ok()).then_some(q)
        })
    }

    /// How far below what the map allows over the table any part of the robot passes along
    /// `paths`, one after the other (0 where they keep above it): the map's known top
    /// (`TableMap::known_top_at`, with what the silent skin says of the ground under the robot
    /// now), the travel route's clear height where it knows nothing. `None` for a path that
    /// meets the fixed workcell, and without that route.
    pub fn depth_under_known_ground_m(
        &self,
        paths: &[Trajectory],
        known: &KnownGround,
    ) -> Option<f64> {
        let TravelRoute::AboveObjects { clear_height_m, .. } = self.config.motion.travel_route
        else {
            return None;
        };
        let (workcell, opening_m) = (self.robot.workcell(), self.robot.gripper().width_m / 2.0);
        let underside =
            |q: &Joints| underside_over_table(workcell, &workcell.arm.link_frames(q), opening_m);
        // Where the robot stands now, nothing presses its silent skin.
        let mut map = self.map.clone();
        if self.robot.skin().touched_pads().is_empty() {
            map.note_silent_skin(&underside(&self.robot.joints()));
        }
        // A pad that comes that much lower than the known top at worst fires on what stands
        // there, and stops the move.
        let firing_m = workcell.skin.touch_threshold / workcell.skin.gain_per_m;
        let depth_at = |q: &Joints| {
            underside(q)
                .iter()
                .map(|p| map.known_top_at(p.xy(), known).unwrap_or(clear_height_m) - firing_m - p.z)
                .fold(0.0, f64::max)
        };
        let mut deepest_m: f64 = 0.0;
        for path in paths {
            self.check_clearance(path).ok()?;
            let steps = (path.duration() / CLEARANCE_CHECK_STEP_S).ceil() as usize;
            for k in 0..=steps {
                let t = (k as f64 * CLEARANCE_CHECK_STEP_S).min(path.duration());
                deepest_m = deepest_m.max(depth_at(&path.joints_at(t)));
            }
        }
        Some(deepest_m)
    }

    /// An error for a planned motion that would meet the fixed workcell somewhere along it.
    pub fn check_clearance(&self, path: &Trajectory) -> Step<()> {
        let opening_m = self.robot.gripper().width_m / 2.0;
        let workcell = self.robot.workcell();
        match first_collision_along(workcell, path, opening_m, CLEARANCE_CHECK_STEP_S) {
            Some((at_s, collision)) => {
                Err(HardwareError::Plan(PlanError::Collides { at_s, collision }))
            }
            None => Ok(()),
        }
    }

    /// Straight up from where the tool is to the travel height; where a straight rise cannot
    /// be driven (near the base, or at the edge of reach), back to the home pose instead.
    pub fn rise(&mut self) -> Step<()> {
        let motion = &self.config.motion;
        let Some(up) = free_moves::rise_target(self.tcp(), motion.travel_height_m) else {
            return Ok(());
        };
        match self.robot.move_linear(
            up,
            LinearMoveSettings::at_speed(motion.rise_speed_m_s),
            StopWhen::NEVER,
        ) {
            Ok(_) => Ok(()),
            Err(e) if is_unreachable(&e) => self.travel_to(Ur10e::HOME).map(|_| ()),
            Err(e) => Err(e),
        }
    }

    /// To `distance_m` behind `from` against `direction`, at its height, watching nothing; a
    /// way back the arm cannot drive is skipped, and the arm stays.
    pub fn back_from(
        &mut self,
        from: Point3<f64>,
        direction: Vector2<f64>,
        distance_m: f64,
        speed_m_s: f64,
    ) -> Step<()> {
        match self.robot.move_linear(
            free_moves::behind(from, direction, distance_m),
            LinearMoveSettings::at_speed(speed_m_s),
            StopWhen::NEVER,
        ) {
            Err(e) if !is_unreachable(&e) => Err(e),
            _ => Ok(()),
        }
    }

    /// The tool centre where it is now.
    pub fn tcp(&self) -> Point3<f64> {
        Point3::from(self.robot.tcp_pose().translation.vector)
    }

    /// Over the table at travel height to `at`, then straight down to `height_m`, with the
    /// tool in `rotation`. The way down stops on a force (something under the tool), and on a
    /// pad where the free moves watch the skin.
    pub fn place_tool(
        &mut self,
        at: Point2<f64>,
        height_m: f64,
        rotation: UnitQuaternion<f64>,
    ) -> Step<MotionOutcome> {
        let config = self.config;
        let down_speed = LinearMoveSettings::at_speed(config.motion.descend_speed_m_s);
        let above = Point3::new(at.x, at.y, config.motion.travel_height_m);
        let q = self.reach(above, rotation)?;
        // Plan the way down before going there: a pose found unreachable only after the arm
        // has swung over the table is a knocked-over object.
        let down = Trajectory::linear_move(
            self.robot.arm(),
            q,
            &self.robot.gripper_model().flange_from_tcp(),
            Point3::new(at.x, at.y, height_m),
            down_speed,
        )?;
        self.check_clearance(&down)?;
        self.rise()?;
        self.travel_to(q)?;
        let landing = self.force_stop(StopWhen::force_above(config.localization.landing_force_n));
        // Where the free moves watch the skin, so does the way down: an arm link can come
        // down on a taller neighbour, and the wrist does not feel it.
        let watch_skin = self.free_move_stop(FreeMove::Travel).skin_touch;
        self.robot.move_linear(
            Point3::new(at.x, at.y, height_m),
            down_speed,
            StopWhen {
                skin_touch: watch_skin,
                ..landing
            },
        )
    }

    /// Up, then to the home pose above the table: a safe way between the stretched scan
    /// poses and the tool-down probing poses.
    pub fn go_home(&mut self) -> Step<()> {
        self.rise()?;
        self.travel_to(Ur10e::HOME)?;
        Ok(())
    }

    /// Measures the wrist's noise at rest and sets the force mean every later force stop
    /// uses, when the method asks for it.
    pub fn adapt_force_filter(&mut self) -> Step<()> {
        let ForceFilter::FromRestNoise { rest_s, sigmas } = self.config.localization.force_filter
        else {
            return Ok(());
        };
        let samples = self.forces_at_rest(rest_s, usize::MAX)?;
        let noise = RestNoise::of(
            &samples,
            sigmas,
            self.config.smallest_force_threshold_n(),
            self.robot.workcell().ft.filter_window_samples,
        );
        self.rest_noise = Some(noise);
        self.emit(Event::ForceNoise {
            sigma_n: noise.sigma_n,
            samples: samples.len(),
            window_samples: noise.window_samples,
        });
        Ok(())
    }

    /// New wrist force samples, the arm still, until there are `count` or `max_s` has passed.
    pub fn forces_at_rest(&mut self, max_s: f64, count: usize) -> Step<Vec<Vector3<f64>>> {
        let period_s = 1.0 / self.robot.workcell().ft.rate_hz;
        let mut samples = Vec::new();
        let mut last_time_s = f64::NEG_INFINITY;
        let end_s = self.robot.time_s() + max_s;
        while self.robot.time_s() < end_s && samples.len() < count {
            self.robot.wait(period_s)?;
            let wrench = self.robot.wrench();
            if wrench.time_s > last_time_s {
                last_time_s = wrench.time_s;
                samples.push(wrench.force_n);
            }
        }
        Ok(samples)
    }

    /// The wrist's forces at rest over one side of a weighing (`weighing_window`); none where
    /// the grasp is trusted.
    pub fn forces_to_weigh(&mut self) -> Step<Vec<Vector3<f64>>> {
        match weighing_window(self.config.grasp.hold_check, self.rest_noise) {
            Some((max_s, count)) => self.forces_at_rest(max_s, count),
            None => Ok(Vec::new()),
        }
    }

    /// `stop` with the force mean this run chose.
    pub fn force_stop(&self, stop: StopWhen) -> StopWhen {
        with_force_mean(stop, self.rest_noise)
    }
}

#[cfg(test)]
mod tests {
    use blindgrasp_hardware::fake::FakeRobot;
    use blindgrasp_model::gripper::lateral;
    use blindgrasp_model::workcell::Workcell;

    use super::*;
    use crate::presets::Method;

    #[test]
    fn the_way_from_the_basket_to_the_pan_passes_low_only_over_ground_the_map_knows() {
        let config = Method::named("map").unwrap().config;
        let mut robot = FakeRobot::new(Workcell::default(), vec![], 600.0);
        let mut observer = ();
        let mut session = Session::new(&mut robot, &config, &mut observer);
        let drop = session
            .reach(config.grasp.drop_point, lateral(Vector2::x()))
            .unwrap();
        session
            .robot
            .move_joints(drop, config.motion.travel, StopWhen::NEVER)
            .unwrap();
        let raised = Ur10e::stretched(1.2, config.scan.as_ref().unwrap().raise_rad);
        let way = Trajectory::joint_move(session.robot.arm(), drop, raised, config.motion.travel)
            .unwrap();
        let crate::config::WayBack::DirectOverKnownGround(known) =
            config.scan.as_ref().unwrap().way_back
        else {
            panic!("map goes back over known ground");
        };
        let depth = |session: &Session<'_, FakeRobot, ()>| {
            session
                .depth_under_known_ground_m(std::slice::from_ref(&way), &known)
                .unwrap()
        };
        // Nothing known: the raised arm's upper half is lower over the table than the tallest
        // object.
        let unknown = depth(&session);
        assert!(unknown > 0.10, "{unknown}");
        session.emit(Event::Pan {
            from_rad: config.scan.as_ref().unwrap().pan_start_rad,
            to_rad: config.scan.as_ref().unwrap().pan_end_rad,
            touched: false,
            arm: blindgrasp_model::ur10e::ScanArm::stretched(0.0),
        });
        // Over ground the pan swept, only the shoulder's pad dips a few centimetres under its
        // floor beside the base.
        let over_swept_ground = depth(&session);
        assert!(over_swept_ground < 0.05, "{over_swept_ground}");
        // An object left behind where the arm passes lowest, its upper arm 21 cm up beside
        // the base.
        let beside_the_base = Point2::new(-0.12, 0.25);
        session.emit(Event::CentreEstimate {
            p1: beside_the_base,
            v1: -Vector2::y(),
            p2: beside_the_base,
            v2: Vector2::x(),
            centre: beside_the_base,
            grasp_height_m: 0.1,
        });
        session.emit(Event::GaveUp);
        assert!(
            depth(&session) > over_swept_ground + 0.04,
            "{}",
            depth(&session)
        );
    }
}

//! Precise localization with the wrist force sensor: the sweeps Algorithm 1 asks for
//! (`algorithm1`), run on the robot by `Localizer`; the rules that set their height, spacing
//! and ends are the pure functions here.

use nalgebra::{Point2, Point3, Vector2, Vector3};

use blindgrasp_hardware::{LinearMoveSettings, Robot, StopWhen};
use blindgrasp_model::gripper::{Rg6, tool_down};

use crate::algorithm1::{
    Algorithm1, Blocked, Localization, Next, Placement, StartSearch, SweepGeometry, SweepOutcome,
    SweepRole,
};
use crate::config::{
    LineSpacing, LocalizationConfig, MethodConfig, PadPoint, ProbeHeight, ProbePoint,
    RiseAfterContact,
};
use crate::events::{Event, Observer};
use crate::geometry::{OrientedRect, Sweep, probe_face_width_m};
use crate::session::{Session, Step, is_unreachable};

/// The shared geometry of every sweep at `height_m` among objects whose tops are at least
/// `objects_top_m` high: the line spacing, the finger's lead, the margins.
pub fn sweep_geometry(
    config: &MethodConfig,
    gripper: &Rg6,
    height_m: f64,
    objects_top_m: f64,
) -> SweepGeometry {
    let l = &config.localization;
    let lead_m = config.finger_lead_m(2.0 * gripper.finger_half_m.y);
    let step_m = match l.line_spacing {
        LineSpacing::ProbeWidth { .. } => {
            probe_face_width_m(gripper, l.probe_opening_m / 2.0, height_m, objects_top_m)
        }
        LineSpacing::Fixed { step_m } => step_m,
    };
    SweepGeometry {
        step_m,
        lead_m,
        clearance_m: l.sweep_clearance_m,
        orthogonal_depth_m: lead_m + l.orthogonal_depth_beyond_lead_m,
    }
}

/// The probe's tool-centre height, from the touched pad's lowest point when the rule wants it
/// (`None` for a search without a touch, which validation gives a fixed height).
pub fn probe_height_m(
    l: &LocalizationConfig,
    gripper: &Rg6,
    pad_lowest_m: Option<f64>,
) -> Option<f64> {
    match l.probe_height {
        ProbeHeight::PadLowest {
            reference: ProbePoint::ToolCentre,
        } => pad_lowest_m,
        ProbeHeight::PadLowest {
            reference: ProbePoint::Fingertips,
        } => Some(pad_lowest_m? + gripper.finger_half_m.z),
        ProbeHeight::Fixed { height_m } => Some(height_m),
    }
}

/// How tall the line spacing takes the objects a pad met to be, from the pad's lowest and
/// highest points at the touch.
pub fn objects_top_m(l: &LocalizationConfig, pad_lowest_m: f64, pad_highest_m: f64) -> f64 {
    match l.line_spacing {
        LineSpacing::ProbeWidth {
            objects_top: PadPoint::Highest,
        } => pad_highest_m,
        _ => pad_lowest_m,
    }
}

/// The ends a sweep from `start` towards `end` along `direction` tries, in turn: an end the arm
/// cannot reach in a straight line (near the base, or past its reach) comes `step_m` nearer
/// the start, while the line stays at least `min_length_m` long.
pub fn sweep_ends(
    start: Point2<f64>,
    end: Point2<f64>,
    direction: Vector2<f64>,
    step_m: f64,
    min_length_m: f64,
) -> impl Iterator<Item = Point2<f64>> {
    std::iter::successors(Some(end), move |&e| Some(e - direction * step_m))
        .take_while(move |&e| (e - start).norm() >= min_length_m)
}

/// Runs Algorithm 1's sweeps on the robot, one localization at a time.
pub(crate) struct Localizer<'s, 'a, R: Robot, O: Observer<R>> {
    session: &'s mut Session<'a, R, O>,
}

impl<'s, 'a, R: Robot, O: Observer<R>> Localizer<'s, 'a, R, O> {
    pub fn new(session: &'s mut Session<'a, R, O>) -> Self {
        Localizer { session }
    }

    /// Algorithm 1 over `area` at `height_m`, from its first line, until two contacts or the
    /// area's end, among objects whose tops are at least `objects_top_m` high.
    pub fn localize(
        &mut self,
        area: &OrientedRect,
        height_m: f64,
        objects_top_m: f64,
    ) -> Step<Option<Localization>> {
        let config = self.session.config;
        let geometry = sweep_geometry(
            config,
            self.session.robot.gripper_model(),
            height_m,
            objects_top_m,
        );
        let mut planner = Algorithm1::new(*area, geometry, &config.localization);
        self.localize_with(&mut planner, height_m)
    }

    /// Runs the sweeps `planner` asks for until it has found something or is exhausted.
    pub fn localize_with(
        &mut self,
        planner: &mut Algorithm1,
        height_m: f64,
    ) -> Step<Option<Localization>> {
        loop {
            match planner.next() {
                Next::Sweep { role, sweep } => {
                    let outcome = self.probe_line(role, sweep, height_m)?;
                    planner.report(outcome);
                }
                Next::Found(found) => return Ok(Some(found)),
                Next::Exhausted => {
                    self.session.emit(Event::NothingFound);
                    return Ok(None);
                }
            }
        }
    }

    /// Runs one sweep at `height_m`, the probe rising after it.
    pub fn probe_line(
        &mut self,
        role: SweepRole,
        line: Sweep,
        height_m: f64,
    ) -> Step<SweepOutcome> {
        let start = match self.start_sweep(role, line, height_m)? {
            Ok(start) => start,
            Err(blocked) => return Ok(SweepOutcome::Blocked(blocked)),
        };
        let config = self.session.config;
        let l = &config.localization;
        let direction = line.direction();
        let stop = self.session.force_stop(StopWhen::force_against(
            Vector3::new(direction.x, direction.y, 0.0),
            l.contact_force_n,
        ));
        let speed = LinearMoveSettings::at_speed(l.sweep_speed_m_s);
        let ends = sweep_ends(
            start,
            line.end,
            direction,
            l.unreachable_end_step_m,
            l.min_sweep_length_m,
        );
        let mut driven = None;
        for end in ends {
            let to = Point3::new(end.x, end.y, height_m);
            match self.session.robot.move_linear(to, speed, stop) {
                Ok(outcome) => {
                    driven = Some((
                        end,
                        outcome.detection.map(|d| Point2::new(d.tcp.x, d.tcp.y)),
                    ));
                    break;
                }
                Err(e) if is_unreachable(&e) => {}
                Err(e) => return Err(e),
            }
        }
        let Some((end, contact)) = driven else {
            // Nothing of the line can be driven from this start: it did not run.
            let blocked = self.give_up_line(role, line, Blocked::OutOfReach)?;
            return Ok(SweepOutcome::Blocked(blocked));
        };
        let finger_half_m = self.session.robot.gripper_model().finger_half_m;
        self.session.emit(Event::Sweep {
            role,
            sweep: Sweep { start, end },
            contact,
            lead_m: config.finger_lead_m(2.0 * finger_half_m.y),
            // Tool down, the finger's x lies across the sweep.
            finger_width_m: 2.0 * finger_half_m.x,
        });
        if contact.is_some() {
            // Off the object before rising, so the fingers do not drag it along.
            let tcp = self.session.tcp();
            self.session
                .back_from(tcp, direction, l.back_off_m, l.back_off_speed_m_s)?;
            self.rise_after_contact(direction)?;
        } else {
            self.session.rise()?;
        }
        Ok(contact.map_or(SweepOutcome::Clear, SweepOutcome::Touched))
    }

    /// Up from beside what a sweep along `direction` touched, as the rule says.
    fn rise_after_contact(&mut self, direction: Vector2<f64>) -> Step<()> {
        let config = self.session.config;
        let l = &config.localization;
        let RiseAfterContact::Watched {
            force_n,
            retreat_m,
            max_retreats,
        } = l.rise_after_contact
        else {
            return self.session.rise();
        };
        let motion = &config.motion;
        let at_descent_speed = LinearMoveSettings::at_speed(motion.descend_speed_m_s);
        for _ in 0..max_retreats {
            let from = self.session.tcp();
            let up = Point3::new(from.x, from.y, motion.travel_height_m);
            // Against the rise: the pull of an object being lifted, on one axis's noise.
            let watched = self
                .session
                .force_stop(StopWhen::force_against(Vector3::z(), force_n));
            // At the descents' speed: fast, the arm could not stop before the object tips.
            match self
                .session
                .robot
                .move_linear(up, at_descent_speed, watched)
            {
                Ok(outcome) if outcome.detection.is_none() => return Ok(()),
                Ok(_) => {
                    // Back down watching the landing force as any descent: what the finger
                    // lifted may have moved under it.
                    let landing = StopWhen::force_against(-Vector3::z(), l.landing_force_n);
                    let landing = self.session.force_stop(landing);
                    self.session
                        .robot
                        .move_linear(from, at_descent_speed, landing)?;
                    let tcp = self.session.tcp();
                    self.session
                        .back_from(tcp, direction, retreat_m, l.back_off_speed_m_s)?;
                }
                Err(e) if is_unreachable(&e) => break,
                Err(e) => return Err(e),
            }
        }
        self.session.rise()
    }

    /// `line` given up before it ran, and why (an event says it); the probe rises.
    fn give_up_line(&mut self, role: SweepRole, line: Sweep, blocked: Blocked) -> Step<Blocked> {
        self.session.emit(Event::SweepBlocked {
            role,
            sweep: line,
            blocked,
        });
        self.session.rise()?;
        Ok(blocked)
    }

    /// Puts the probe down at the first start along `line` that is reachable and clear; why
    /// not (and an event saying it) when there is none.
    fn start_sweep(
        &mut self,
        role: SweepRole,
        line: Sweep,
        height_m: f64,
    ) -> Step<Result<Point2<f64>, Blocked>> {
        let direction = line.direction();
        // Tool down, the fingers opening along the sweep so one leads.
        let rotation = tool_down(direction);
        let config = self.session.config;
        let mut search = StartSearch::new((line.end - line.start).norm(), &config.localization);
        let mut at = line.start;
        loop {
            let placement = match self.session.place_tool(at, height_m, rotation) {
                Ok(outcome) if outcome.detection.is_none() => return Ok(Ok(at)),
                Ok(_) => {
                    self.session.rise()?;
                    Placement::Landed
                }
                Err(e) if is_unreachable(&e) => Placement::Unreachable,
                Err(e) => return Err(e),
            };
            match search.after(placement) {
                Ok(step_m) => at += direction * step_m,
                Err(blocked) => return Ok(Err(self.give_up_line(role, line, blocked)?)),
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use blindgrasp_model::workcell::Workcell;

    use super::*;
    use crate::presets::Method;

    fn config(method: &str) -> MethodConfig {
        Method::named(method).unwrap().config
    }

    #[test]
    fn the_probe_lines_at_the_touched_pad_s_lowest_point_by_the_point_the_rule_names() {
        let gripper = Workcell::default().gripper;
        let mut l = config("paper").localization;
        assert_eq!(probe_height_m(&l, &gripper, Some(0.12)), Some(0.12));
        assert_eq!(probe_height_m(&l, &gripper, None), None);
        l.probe_height = ProbeHeight::PadLowest {
            reference: ProbePoint::Fingertips,
        };
        let tips = probe_height_m(&l, &gripper, Some(0.12)).unwrap();
        assert!((tips - (0.12 + gripper.finger_half_m.z)).abs() < 1e-12);
        let baseline = config("baseline").localization;
        assert_eq!(probe_height_m(&baseline, &gripper, None), Some(0.04));
    }

    #[test]
    fn the_lines_are_spaced_by_the_probe_s_face_at_the_objects_top_the_rule_takes() {
        let cell = Workcell::default();
        let mut paper = config("paper");
        assert_eq!(objects_top_m(&paper.localization, 0.10, 0.14), 0.10);
        paper.localization.line_spacing = LineSpacing::ProbeWidth {
            objects_top: PadPoint::Highest,
        };
        assert_eq!(objects_top_m(&paper.localization, 0.10, 0.14), 0.14);
        let face = |config: &MethodConfig| sweep_geometry(config, &cell.gripper, 0.08, 0.10);
        let expected = probe_face_width_m(
            &cell.gripper,
            paper.localization.probe_opening_m / 2.0,
            0.08,
            0.10,
        );
        assert_eq!(face(&paper).step_m, expected);
        paper.localization.line_spacing = LineSpacing::Fixed { step_m: 0.03 };
        assert_eq!(face(&paper).step_m, 0.03);
        let geometry = face(&paper);
        assert_eq!(
            geometry.orthogonal_depth_m,
            geometry.lead_m + paper.localization.orthogonal_depth_beyond_lead_m
        );
    }

    #[test]
    fn an_end_out_of_reach_comes_nearer_the_start_while_the_line_stays_long_enough() {
        let (start, end) = (Point2::new(0.0, 0.9), Point2::new(0.0, 0.5));
        let ends: Vec<Point2<f64>> = sweep_ends(start, end, -Vector2::y(), 0.1, 0.15).collect();
        // 0.40, 0.30, 0.20 m long; 0.10 m is under the least.
        assert_eq!(ends.len(), 3);
        assert_eq!(ends[0], end);
        assert!((ends[2] - Point2::new(0.0, 0.7)).norm() < 1e-12);
        assert_eq!(sweep_ends(start, end, -Vector2::y(), 0.1, 0.5).count(), 0);
    }
}

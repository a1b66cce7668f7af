//! Grasping with retries (paper II-D): `Grasper` drives the lateral grasps around an estimate
//! and hands what holds to the carry; the rules (the grasp's height and side, what counts as
//! closed on something, where to look again, which turned grasp to keep) are the pure
//! functions and types here.

use nalgebra::{Point2, Point3, Vector2, Vector3};
use serde::Serialize;

use blindgrasp_hardware::{LinearMoveSettings, Robot, StopCause, StopWhen};
use blindgrasp_model::gripper::{Rg6, lateral, tool_down};
use blindgrasp_model::trajectory::Trajectory;

use crate::algorithm1::{Localization, SweepOutcome, SweepRole};
use crate::carry::{Carrier, Grip};
use crate::config::{
    AfterFailedGrasp, AfterGivingUp, AlongAxis, ApproachSide, ApproachStop, FromAbove, GraspConfig,
    GraspFrom, GraspHeight, HoldCheck, TopProbe, WideGrasp,
};
use crate::events::{Event, Observer, Phase};
use crate::geometry::{GraspOffset, GraspPose, OrientedRect, Sweep};
use crate::localize::Localizer;
use crate::map::TableMap;
use crate::session::{Session, Step, is_unreachable};

/// The initial grasp: jaws centred on the estimate, approaching along v2 (II-D), at a height.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct GraspPlan {
    pub initial: GraspPose,
    pub height_m: f64,
}

impl GraspPlan {
    /// `None` when the height rule needs a pad height and there was no touch (validation
    /// keeps that from happening).
    pub fn new(
        found: &Localization,
        pad_lowest_m: Option<f64>,
        config: &GraspConfig,
    ) -> Option<Self> {
        let height_m = match config.height {
            GraspHeight::PadLowest => pad_lowest_m?,
            GraspHeight::BelowPad {
                depth_m,
                min_height_m,
            } => (pad_lowest_m? - depth_m).max(min_height_m),
            GraspHeight::Fixed { height_m } => height_m,
        };
        Some(GraspPlan {
            initial: GraspPose {
                centre: found.centre,
                approach: found.p2.direction,
            },
            height_m,
        })
    }
}

/// Where the probe searches again for an object a grasp missed: the height it sweeps at, and
/// how tall the objects are at least.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Reprobe {
    pub height_m: f64,
    pub objects_top_m: f64,
}

/// Where the fingers stopped, and the wrist's forces at rest before the approach when the
/// grasp is to be weighed.
pub(crate) struct Closed {
    pub width_m: f64,
    pub empty_forces: Option<Vec<Vector3<f64>>>,
}

/// How one driven grasp closed.
enum Closing {
    OnSomething(Closed),
    OnNothing,
    Unreachable,
}

/// How a turn through the grasp list ended.
enum Tried {
    Placed,
    /// A grasp closed on nothing, and the probe then found the top at this height, low.
    Low(f64),
    /// A driven grasp did not hold, and the turn stopped there.
    NotHeld,
    /// Every pose failed or was out of reach.
    Exhausted,
}

/// How a grasp ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GraspOutcome {
    /// Held, carried and let go over the basket.
    Placed,
    /// Every pose failed or was out of reach.
    GaveUp,
}

/// The event that reports a localization's estimate and the grasp planned on it.
pub fn estimate_event(found: &Localization, plan: &GraspPlan) -> Event {
    Event::CentreEstimate {
        p1: found.p1.point,
        v1: found.p1.direction,
        p2: found.p2.point,
        v2: found.p2.direction,
        centre: found.centre,
        grasp_height_m: plan.height_m,
    }
}

/// `initial` turned to come from the side the rule wants: under `ApproachSide::FreerSide`,
/// from the opposite side when the map knows more of that way in to be free.
pub fn approach_side(
    config: &GraspConfig,
    gripper: &Rg6,
    map: &TableMap,
    initial: GraspPose,
) -> GraspPose {
    if config.approach_side == ApproachSide::AlongV2 {
        return initial;
    }
    let half_width_m = gripper.max_opening_m / 2.0 + 2.0 * gripper.finger_half_m.y;
    let distance_m = config.approach_distance_m;
    let way_in = |pose: &GraspPose| OrientedRect {
        centre: pose.centre - pose.approach * (distance_m / 2.0),
        rear: pose.approach,
        half_length_m: distance_m / 2.0,
        half_width_m,
    };
    let turned = GraspPose {
        approach: -initial.approach,
        ..initial
    };
    if map.known_free_share(&way_in(&turned)) > map.known_free_share(&way_in(&initial)) {
        turned
    } else {
        initial
    }
}

/// Whether fingers that stopped `width_m` apart with the grip bit `grip_detected` closed on
/// something (II-D: the width and the bit).
pub fn closed_on_something(config: &GraspConfig, width_m: f64, grip_detected: bool) -> bool {
    width_m >= config.min_grip_width_m && grip_detected
}

/// The stop of a grasp's approach along `approach`, as the rule says.
pub fn approach_stop(rule: ApproachStop, approach: Vector2<f64>) -> StopWhen {
    match rule {
        ApproachStop::Never => StopWhen::NEVER,
        ApproachStop::ForceAgainst { force_n } => {
            StopWhen::force_against(Vector3::new(approach.x, approach.y, 0.0), force_n)
        }
    }
}

/// How often an object is localized again after a grasp that did not hold, and over what
/// square (half its side): never under the paper's rule.
pub fn relocalizations(rule: AfterFailedGrasp) -> (usize, f64) {
    match rule {
        AfterFailedGrasp::NextOffset => (0, 0.0),
        AfterFailedGrasp::Relocalize {
            half_size_m,
            max_times,
        } => (max_times, half_size_m),
    }
}

/// The square `half_size_m` either side of `centre` that a relocalization sweeps, its rear
/// away from the base.
pub fn relocalization_area(centre: Point2<f64>, half_size_m: f64) -> OrientedRect {
    OrientedRect {
        centre,
        rear: centre.coords.try_normalize(1e-9).unwrap_or_else(Vector2::y),
        half_length_m: half_size_m,
        half_width_m: half_size_m,
    }
}

/// The tool centre's height for a grasp from above on a top at `top_m`, with fingers
/// reaching `finger_half_length_m` either side of it: the fingers' upper ends
/// `body_clearance_m` over the top, and no lower than keeps the fingertips
/// `fingertip_clearance_m` over the table.
pub fn above_grasp_height_m(top_m: f64, finger_half_length_m: f64, above: &FromAbove) -> f64 {
    let body_clear_m = top_m + above.body_clearance_m - finger_half_length_m;
    let tips_clear_m = above.fingertip_clearance_m + finger_half_length_m;
    body_clear_m.max(tips_clear_m)
}

/// The directions the fingers close along in turn for a grasp from above planned on
/// `approach`: across it first (as the lateral grasp's fingers close), then turned by
/// `turn_step_rad` each time, short of half a turn (which closes along the first again).
pub fn above_turns(approach: Vector2<f64>, turn_step_rad: f64) -> Vec<Vector2<f64>> {
    let across = Vector2::new(-approach.y, approach.x);
    let turns = (std::f64::consts::PI / turn_step_rad - 1e-9).ceil() as usize;
    (0..turns)
        .map(|k| nalgebra::Rotation2::new(k as f64 * turn_step_rad) * across)
        .collect()
}

/// The middle of one object whose ends the two end sweeps' tool centres touched at, each
/// `lead_m` behind its finger's front: none where the ends they imply lie farther apart than
/// `longest_object_m` (a neighbour met) or crossed (the line passed beside it).
pub fn middle_of_ends(
    touched: [Point2<f64>; 2],
    lead_m: f64,
    longest_object_m: f64,
) -> Option<Point2<f64>> {
    let length_m = (touched[0] - touched[1]).norm() - 2.0 * lead_m;
    (length_m > 0.0 && length_m <= longest_object_m)
        .then(|| nalgebra::center(&touched[0], &touched[1]))
}

/// `AlongAxis::EndsSwept`'s turns at a lying object's middle: `first` (the turn that reached
/// down by the estimate), then turned either way by `fine_step_rad` in turn up to half
/// `coarse_step_rad` (an object that fills the stroke at its middle fits only near its
/// axis), then the coarse turns of `all` other than `first`.
pub fn middle_turns(
    first: Vector2<f64>,
    fine_step_rad: f64,
    coarse_step_rad: f64,
    all: &[Vector2<f64>],
) -> Vec<Vector2<f64>> {
    let steps = (coarse_step_rad / 2.0 / fine_step_rad + 1e-9).floor() as usize;
    let fine = (1..=steps).flat_map(|k| {
        [1.0, -1.0].map(|side| nalgebra::Rotation2::new(side * k as f64 * fine_step_rad) * first)
    });
    std::iter::once(first)
        .chain(fine)
        .chain(all.iter().copied().filter(|&t| (t - first).norm() > 1e-9))
        .collect()
}

/// `AlongAxis::EndsSwept`'s two sweeps along `axis` towards `centre`, from `reach_m` on
/// either side. The tool centres where they touch lie the same lead behind either end, so
/// their middle is the object's.
pub fn end_sweeps(centre: Point2<f64>, axis: Vector2<f64>, reach_m: f64) -> [Sweep; 2] {
    let axis = axis.normalize();
    [1.0, -1.0].map(|side| Sweep {
        start: centre + axis * (side * reach_m),
        end: centre,
    })
}

/// `WideGrasp::TryTurned`'s choice among a grasp that closed too wide (across a corner) and
/// the same grasp turned either way: the first narrow enough, else the narrowest (the
/// earliest of equals).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TurnedGrasps {
    wider_than_m: f64,
    narrowest: (GraspPose, f64),
}

impl TurnedGrasps {
    /// The choice after `pose` closed `width_m` wide, when that is too wide to lift; `None`
    /// when it is narrow enough, or the rule lifts whatever closed.
    pub fn after(rule: WideGrasp, pose: GraspPose, width_m: f64) -> Option<(Self, [GraspPose; 2])> {
        let WideGrasp::TryTurned {
            wider_than_m,
            turn_rad,
        } = rule
        else {
            return None;
        };
        if width_m <= wider_than_m {
            return None;
        }
        let turned = |turn_rad| {
            GraspOffset {
                turn_rad,
                ..GraspOffset::NONE
            }
            .apply(&pose)
        };
        let choice = TurnedGrasps {
            wider_than_m,
            narrowest: (pose, width_m),
        };
        Some((choice, [turned(turn_rad), turned(-turn_rad)]))
    }

    pub fn wider_than_m(&self) -> f64 {
        self.wider_than_m
    }

    /// A turned grasp closed `width_m` wide at `pose`: whether it is narrow enough to lift.
    pub fn closed(&mut self, pose: GraspPose, width_m: f64) -> bool {
        if width_m < self.narrowest.1 {
            self.narrowest = (pose, width_m);
        }
        width_m <= self.wider_than_m
    }

    /// The narrowest grasp so far.
    pub fn narrowest(&self) -> GraspPose {
        self.narrowest.0
    }
}

/// Runs the grasps on one object, with its retries, and carries what holds to the basket.
pub(crate) struct Grasper<'s, 'a, R: Robot, O: Observer<R>> {
    session: &'s mut Session<'a, R, O>,
    /// Where a relocalization sweeps.
    reprobe: Reprobe,
    /// Whether `TopProbe::AfterEmptyClose` has probed this object's top.
    top_probed: bool,
}

impl<'s, 'a, R: Robot, O: Observer<R>> Grasper<'s, 'a, R, O> {
    pub fn new(session: &'s mut Session<'a, R, O>, reprobe: Reprobe) -> Self {
        Grasper {
            session,
            reprobe,
            top_probed: false,
        }
    }

    /// The grasps on one object: from above where the rule finds it low
    /// (`GraspFrom::AboveWhenLow`), else from the side (`lateral_grasps`); where the lateral
    /// ones gave up on an object the probe then finds lying (knocked over by its own
    /// handling), from above after all.
    pub fn grasp_and_place(&mut self, plan: GraspPlan) -> Step<GraspOutcome> {
        self.session.emit(Event::Phase {
            phase: Phase::Grasping,
        });
        let from = self.session.config.grasp.from;
        if let GraspFrom::AboveWhenLow(above) = from
            && above.probe == TopProbe::BeforeFirstGrasp
            && let Some(Some(top_m)) = self.probe_top_m(plan.initial.centre, &above)?
            && top_m < above.side_from_top_m
        {
            return self.grasp_from_above_or_leave_lying(&plan, top_m, above);
        }
        let (tried, plan) = self.lateral_grasps(plan)?;
        match (tried, from) {
            (Tried::Placed, _) => return Ok(GraspOutcome::Placed),
            (Tried::Low(top_m), GraspFrom::AboveWhenLow(above)) => {
                return self.grasp_from_above_or_leave_lying(&plan, top_m, above);
            }
            _ => {}
        }
        self.session.emit(Event::GaveUp);
        let top_m = self.probe_top(plan.initial.centre)?;
        match (from, top_m) {
            (GraspFrom::AboveWhenLow(above), Some(top_m)) if top_m < above.side_from_top_m => {
                self.grasps_from_above(&plan, top_m, above)
            }
            _ => Ok(GraspOutcome::GaveUp),
        }
    }

    /// The grasps from above on a top found low before any was given up on; where none holds,
    /// given up on and reported lying.
    fn grasp_from_above_or_leave_lying(
        &mut self,
        plan: &GraspPlan,
        top_m: f64,
        above: FromAbove,
    ) -> Step<GraspOutcome> {
        let outcome = self.grasps_from_above(plan, top_m, above)?;
        if outcome == GraspOutcome::GaveUp {
            self.session.emit(Event::GaveUp);
            self.session.emit(Event::ObjectTop {
                centre: plan.initial.centre,
                top_m: Some(top_m),
                lying: true,
            });
        }
        Ok(outcome)
    }

    /// The initial lateral grasp, then the refinements in order until one holds; after a
    /// grasp that did not hold, the object probed again where the rule says so. How it ended
    /// (`Placed`, `Low`, or `Exhausted` for given up), and the plan of the last estimate.
    fn lateral_grasps(&mut self, mut plan: GraspPlan) -> Step<(Tried, GraspPlan)> {
        let config = &self.session.config.grasp;
        let (max_times, half_size_m) = relocalizations(config.after_failure);
        for relocalized in 0..=max_times {
            let gripper = self.session.robot.gripper_model();
            plan.initial = approach_side(config, gripper, &self.session.map, plan.initial);
            match self.grasps_in_turn(&plan, relocalized < max_times)? {
                tried @ (Tried::Placed | Tried::Low(_)) => return Ok((tried, plan)),
                Tried::Exhausted => break,
                Tried::NotHeld => match self.relocalize(&plan, half_size_m)? {
                    Some(fresh) => plan = fresh,
                    None => break,
                },
            }
        }
        Ok((Tried::Exhausted, plan))
    }

    /// Where the method gave up on an object: the closed probe comes down on `centre` for the
    /// object's top, when the method asks for it (`AfterGivingUp::ProbeTop`); the top, where
    /// it landed on one.
    fn probe_top(&mut self, centre: Point2<f64>) -> Step<Option<f64>> {
        let AfterGivingUp::ProbeTop {
            lying_below_m,
            fingertip_clearance_m,
        } = self.session.config.grasp.after_giving_up
        else {
            return Ok(None);
        };
        Ok(self
            .reported_top(centre, fingertip_clearance_m, lying_below_m)?
            .flatten())
    }

    /// Before a grasp under `GraspFrom::AboveWhenLow`: the object's top as the closed probe
    /// finds it on `centre` (as `landing_on` says), reported.
    fn probe_top_m(&mut self, centre: Point2<f64>, above: &FromAbove) -> Step<Option<Option<f64>>> {
        self.reported_top(centre, above.fingertip_clearance_m, above.side_from_top_m)
    }

    /// `landing_on` at `centre`, reported (`Event::ObjectTop`) where it landed or found
    /// nothing: lying where the top is under `lying_below_m`.
    fn reported_top(
        &mut self,
        centre: Point2<f64>,
        fingertip_clearance_m: f64,
        lying_below_m: f64,
    ) -> Step<Option<Option<f64>>> {
        let landed = self.landing_on(centre, fingertip_clearance_m)?;
        if let Some(top_m) = landed {
            self.session.emit(Event::ObjectTop {
                centre,
                top_m,
                lying: top_m.is_some_and(|z| z < lying_below_m),
            });
        }
        Ok(landed)
    }

    /// The closed probe, pointing down, comes down on `centre` until it lands or its
    /// fingertips are `fingertip_clearance_m` over the table, and rises again, the fingers
    /// open: the height it landed at (`Some(None)`: nothing there), or `None` where it learnt
    /// nothing (a pad met something on the way, or the probe cannot reach there).
    fn landing_on(
        &mut self,
        centre: Point2<f64>,
        fingertip_clearance_m: f64,
    ) -> Step<Option<Option<f64>>> {
        let gripper = self.session.robot.gripper_model();
        let (tips_below_tcp_m, max_opening) = (gripper.finger_half_m.z, gripper.max_opening_m);
        self.session.rise()?;
        self.session.robot.open_gripper(0.0)?;
        let down = self.session.place_tool(
            centre,
            tips_below_tcp_m + fingertip_clearance_m,
            tool_down(Vector2::x()),
        );
        let landed = match down.map(|outcome| outcome.detection) {
            Ok(None) => Some(None),
            Ok(Some(d)) if matches!(d.cause, StopCause::Force { .. }) => {
                Some(Some(d.tcp.z - tips_below_tcp_m))
            }
            // A pad met something on the way down, or the probe cannot reach there: nothing
            // learnt of this object's top.
            Ok(Some(_)) => None,
            Err(e) if is_unreachable(&e) => None,
            Err(e) => return Err(e),
        };
        self.session.rise()?;
        self.session.robot.open_gripper(max_opening)?;
        Ok(landed)
    }

    /// The grasps from above on an object whose top the probe found at `top_m`, turned in
    /// turn (`above_turns`) until one holds and is placed; the first turn that reaches down
    /// centres them along the object's axis first, where the rule says (`AlongAxis`).
    fn grasps_from_above(
        &mut self,
        plan: &GraspPlan,
        top_m: f64,
        above: FromAbove,
    ) -> Step<GraspOutcome> {
        let gripper = self.session.robot.gripper_model();
        let height_m = above_grasp_height_m(top_m, gripper.finger_half_m.z, &above);
        let mut centre = plan.initial.centre;
        self.session.emit(Event::GraspFromAbove {
            centre,
            top_m,
            height_m,
        });
        let mut centred = above.along_axis == AlongAxis::AtEstimate;
        let mut turns = above_turns(plan.initial.approach, above.turn_step_rad);
        let (mut turn, mut attempt) = (0, 0);
        while let Some(along) = turns.get(turn) {
            let pose = GraspPose {
                centre,
                approach: Vector2::new(along.y, -along.x),
            };
            let this_attempt = attempt;
            attempt += 1;
            if !self.down_from_above(this_attempt, pose, height_m)? {
                turn += 1;
                continue;
            }
            if let (
                false,
                AlongAxis::EndsSwept {
                    reach_m,
                    fine_turn_step_rad,
                    longest_object_m,
                },
            ) = (centred, above.along_axis)
            {
                // Down beside the object: its axis lies across the stroke, to within a turn.
                centred = true;
                self.session.rise()?;
                let sweeps = end_sweeps(centre, pose.approach, reach_m);
                centre = self
                    .middle_along(centre, sweeps, top_m, longest_object_m, above)?
                    .unwrap_or(centre);
                turns = middle_turns(*along, fine_turn_step_rad, above.turn_step_rad, &turns);
                turn = 0;
                continue;
            }
            if let Closing::OnSomething(closed) = self.close_down_here(this_attempt, pose)? {
                if Carrier::new(self.session)
                    .lift_and_place(closed.empty_forces, Grip::FromAbove)?
                {
                    return Ok(GraspOutcome::Placed);
                }
                self.session.rise()?;
            }
            turn += 1;
        }
        Ok(GraspOutcome::GaveUp)
    }

    /// The open fingers down over `pose`'s centre, closing across its approach, to
    /// `height_m`: whether they got there. A way down that landed on something is not a
    /// place to grasp from (reported unreachable; the tool rises).
    fn down_from_above(&mut self, attempt: usize, pose: GraspPose, height_m: f64) -> Step<bool> {
        let session = &mut *self.session;
        let max_opening = session.robot.gripper_model().max_opening_m;
        session.robot.open_gripper(max_opening)?;
        let along = Vector2::new(-pose.approach.y, pose.approach.x);
        let down = session.place_tool(pose.centre, height_m, tool_down(along));
        let landed = match down.map(|outcome| outcome.detection) {
            Ok(None) => return Ok(true),
            Ok(Some(_)) => true,
            Err(e) if is_unreachable(&e) => false,
            Err(e) => return Err(e),
        };
        session.emit(Event::GraspUnreachable { attempt, pose });
        if landed {
            session.rise()?;
        }
        Ok(false)
    }

    /// The fingers, down from above, closed where they are; fingers closed on nothing open
    /// and rise.
    fn close_down_here(&mut self, attempt: usize, pose: GraspPose) -> Step<Closing> {
        let closed = self.closed_here()?;
        if self.reported_closing(attempt, pose, &closed) {
            return Ok(Closing::OnSomething(closed));
        }
        let session = &mut *self.session;
        let max_opening = session.robot.gripper_model().max_opening_m;
        session.robot.open_gripper(max_opening)?;
        session.rise()?;
        Ok(Closing::OnNothing)
    }

    /// Whether the fingers, `closed` at `pose`, closed on something (`closed_on_something`),
    /// reported as the grasp attempt `attempt`.
    fn reported_closing(&mut self, attempt: usize, pose: GraspPose, closed: &Closed) -> bool {
        let grip_detected = self.session.robot.gripper().grip_detected;
        let success =
            closed_on_something(&self.session.config.grasp, closed.width_m, grip_detected);
        self.session.emit(Event::GraspAttempt {
            attempt,
            pose,
            width_m: closed.width_m,
            success,
        });
        success
    }

    /// `AlongAxis::EndsSwept`: the probe's `sweeps` towards the estimate `centre` from either
    /// side; the middle between the two ends they touched (`middle_of_ends`), reported.
    fn middle_along(
        &mut self,
        centre: Point2<f64>,
        sweeps: [Sweep; 2],
        top_m: f64,
        longest_object_m: f64,
        above: FromAbove,
    ) -> Step<Option<Point2<f64>>> {
        let finger_half_m = self.session.robot.gripper_model().finger_half_m;
        let height_m = finger_half_m.z + (top_m / 2.0).max(above.fingertip_clearance_m);
        let mut ends = [centre; 2];
        for (end, sweep) in ends.iter_mut().zip(sweeps) {
            let outcome =
                Localizer::new(self.session).probe_line(SweepRole::LyingEnd, sweep, height_m)?;
            let SweepOutcome::Touched(contact) = outcome else {
                return Ok(None);
            };
            *end = contact;
        }
        let lead_m = self.session.config.finger_lead_m(2.0 * finger_half_m.y);
        let Some(middle) = middle_of_ends(ends, lead_m, longest_object_m) else {
            return Ok(None);
        };
        self.session.emit(Event::LyingMiddle {
            estimate: centre,
            middle,
        });
        Ok(Some(middle))
    }

    /// The wrist weighed at rest where the hold check asks for it, then the fingers closed
    /// where they stand.
    fn closed_here(&mut self) -> Step<Closed> {
        let session = &mut *self.session;
        let config = &session.config.grasp;
        let empty_forces = match config.hold_check {
            HoldCheck::Trust => None,
            HoldCheck::Weigh { settle_s, .. } => {
                session.robot.wait(settle_s)?;
                Some(session.forces_to_weigh()?)
            }
        };
        let width_m = session.robot.close_gripper(config.force_n)?.width_m;
        Ok(Closed {
            width_m,
            empty_forces,
        })
    }

    /// The grasps of the offset list around `plan`'s estimate, in order, until one holds (and
    /// is placed), or, when `stop_when_not_held`, until the first driven one did not hold.
    fn grasps_in_turn(&mut self, plan: &GraspPlan, stop_when_not_held: bool) -> Step<Tried> {
        let config = &self.session.config.grasp;
        for (attempt, offset) in config.offsets.iter().enumerate() {
            let pose = offset.seen_as(config.behind).apply(&plan.initial);
            match self.close_at(attempt, pose, plan.height_m)? {
                Closing::Unreachable => continue,
                Closing::OnNothing => {
                    if let Some(top_m) = self.low_top_after_empty_close(pose.centre)? {
                        return Ok(Tried::Low(top_m));
                    }
                }
                Closing::OnSomething(closed) => {
                    if let Some(closed) =
                        self.narrowest_turn(attempt, pose, plan.height_m, closed)?
                        && Carrier::new(self.session)
                            .lift_and_place(closed.empty_forces, Grip::Lateral)?
                    {
                        return Ok(Tried::Placed);
                    }
                }
            }
            if stop_when_not_held {
                return Ok(Tried::NotHeld);
            }
        }
        Ok(Tried::Exhausted)
    }

    /// Under `TopProbe::AfterEmptyClose`, once an object, after a grasp that closed on nothing:
    /// the top the probe finds on `centre`, where it is low.
    fn low_top_after_empty_close(&mut self, centre: Point2<f64>) -> Step<Option<f64>> {
        let GraspFrom::AboveWhenLow(above) = self.session.config.grasp.from else {
            return Ok(None);
        };
        if above.probe != TopProbe::AfterEmptyClose || self.top_probed {
            return Ok(None);
        }
        self.top_probed = true;
        let top_m = self.probe_top_m(centre, &above)?.flatten();
        Ok(top_m.filter(|&z| z < above.side_from_top_m))
    }

    /// One grasp driven and closed, reported; withdrawn if the fingers closed on nothing.
    fn close_at(&mut self, attempt: usize, pose: GraspPose, height_m: f64) -> Step<Closing> {
        match self.try_grasp(pose, height_m) {
            Ok(Some(closed)) => {
                if self.reported_closing(attempt, pose, &closed) {
                    return Ok(Closing::OnSomething(closed));
                }
                self.withdraw(pose)?;
                Ok(Closing::OnNothing)
            }
            Ok(None) => {
                self.session.emit(Event::GraspUnreachable { attempt, pose });
                Ok(Closing::Unreachable)
            }
            Err(e) if is_unreachable(&e) => {
                self.session.emit(Event::GraspUnreachable { attempt, pose });
                self.session.rise()?;
                Ok(Closing::Unreachable)
            }
            Err(e) => Err(e),
        }
    }

    /// The grasp to lift, where `closed` (at `pose`) may be across a corner: itself, or what
    /// `TurnedGrasps` chooses. `None`: the fingers stand open and withdrawn, nothing held.
    fn narrowest_turn(
        &mut self,
        attempt: usize,
        pose: GraspPose,
        height_m: f64,
        closed: Closed,
    ) -> Step<Option<Closed>> {
        let rule = self.session.config.grasp.wide_grasp;
        let Some((mut choice, turned)) = TurnedGrasps::after(rule, pose, closed.width_m) else {
            return Ok(Some(closed));
        };
        self.session.emit(Event::GraspTooWide {
            width_m: closed.width_m,
            wider_than_m: choice.wider_than_m(),
        });
        // The grasp the fingers are closed on, if any.
        let mut holding = Some((pose, closed));
        for turned in turned {
            if let Some((at, _)) = holding.take() {
                self.withdraw(at)?;
            }
            let Closing::OnSomething(closed) = self.close_at(attempt, turned, height_m)? else {
                continue;
            };
            if choice.closed(turned, closed.width_m) {
                return Ok(Some(closed));
            }
            holding = Some((turned, closed));
        }
        match holding {
            Some((at, closed)) if at == choice.narrowest() => return Ok(Some(closed)),
            Some((at, _)) => self.withdraw(at)?,
            None => {}
        }
        match self.close_at(attempt, choice.narrowest(), height_m)? {
            Closing::OnSomething(closed) => Ok(Some(closed)),
            Closing::OnNothing | Closing::Unreachable => Ok(None),
        }
    }

    /// Algorithm 1 again over a square `half_size_m` either side of `plan`'s estimate; the
    /// grasp on what it finds, if it finds anything.
    fn relocalize(&mut self, plan: &GraspPlan, half_size_m: f64) -> Step<Option<GraspPlan>> {
        self.session.emit(Event::Phase {
            phase: Phase::Localization,
        });
        let area = relocalization_area(plan.initial.centre, half_size_m);
        let Reprobe {
            height_m,
            objects_top_m,
        } = self.reprobe;
        let Some(found) = Localizer::new(self.session).localize(&area, height_m, objects_top_m)?
        else {
            return Ok(None);
        };
        let fresh = GraspPlan {
            initial: GraspPose {
                centre: found.centre,
                approach: found.p2.direction,
            },
            height_m: plan.height_m,
        };
        self.session.emit(estimate_event(&found, &fresh));
        self.session.emit(Event::Phase {
            phase: Phase::Grasping,
        });
        Ok(Some(fresh))
    }

    /// Approach and close; where the fingers stopped, or `None` if out of reach.
    fn try_grasp(&mut self, pose: GraspPose, height_m: f64) -> Step<Option<Closed>> {
        let session = &mut *self.session;
        let config = &session.config.grasp;
        let rotation = lateral(pose.approach);
        let centre = Point3::new(pose.centre.x, pose.centre.y, height_m);
        let start = pose.centre - pose.approach * config.approach_distance_m;
        let approach_speed = LinearMoveSettings::at_speed(config.approach_speed_m_s);
        // The whole approach must be drivable before the arm goes anywhere near the object.
        let Ok(at_start) = session.reach(Point3::new(start.x, start.y, height_m), rotation) else {
            return Ok(None);
        };
        let approach = Trajectory::linear_move(
            session.robot.arm(),
            at_start,
            &session.robot.gripper_model().flange_from_tcp(),
            centre,
            approach_speed,
        );
        match approach {
            Ok(path) if session.check_clearance(&path).is_ok() => {}
            _ => return Ok(None),
        }
        let max_opening = session.robot.gripper_model().max_opening_m;
        session.robot.open_gripper(max_opening)?;
        if session
            .place_tool(start, height_m, rotation)?
            .detection
            .is_some()
        {
            // Landed on something on the way down: not a place to grasp from.
            session.rise()?;
            return Ok(None);
        }
        let empty_forces = match config.hold_check {
            HoldCheck::Trust => None,
            HoldCheck::Weigh { settle_s, .. } => {
                session.robot.wait(settle_s)?;
                Some(session.forces_to_weigh()?)
            }
        };
        let stop = session.force_stop(approach_stop(config.approach_stop, pose.approach));
        session.robot.move_linear(centre, approach_speed, stop)?;
        let width_m = session.robot.close_gripper(config.force_n)?.width_m;
        Ok(Some(Closed {
            width_m,
            empty_forces,
        }))
    }

    /// Open, back out along the approach and rise.
    fn withdraw(&mut self, pose: GraspPose) -> Step<()> {
        let session = &mut *self.session;
        let config = &session.config.grasp;
        let max_opening = session.robot.gripper_model().max_opening_m;
        session.robot.open_gripper(max_opening)?;
        let tcp = session.tcp();
        session.back_from(
            tcp,
            pose.approach,
            config.approach_distance_m,
            config.approach_speed_m_s,
        )?;
        session.rise()
    }
}

#[cfg(test)]
mod tests {
    use blindgrasp_model::workcell::Workcell;

    use super::*;
    use crate::algorithm1::Contact;
    use crate::presets::Method;

    fn grasp_of(method: &str) -> GraspConfig {
        Method::named(method).unwrap().config.grasp
    }

    fn from_above() -> FromAbove {
        let GraspFrom::AboveWhenLow(above) = grasp_of("map").from else {
            panic!("map grasps low objects from above");
        };
        above
    }

    #[test]
    fn a_grasp_from_above_keeps_the_body_over_the_top_and_the_fingertips_off_the_mat() {
        let above = from_above();
        let half_m = 0.0365;
        // A tall top: the fingers' upper ends 1 cm over it.
        let tall = above_grasp_height_m(0.12, half_m, &above);
        assert!((tall + half_m - (0.12 + above.body_clearance_m)).abs() < 1e-12);
        // A top lower than the fingers are long: the tips 1 cm over the mat.
        let low = above_grasp_height_m(0.03, half_m, &above);
        assert!((low - half_m - above.fingertip_clearance_m).abs() < 1e-12);
    }

    #[test]
    fn the_grasps_from_above_close_across_the_approach_first_then_turn_short_of_half_a_turn() {
        let turns = above_turns(Vector2::x(), 30f64.to_radians());
        assert_eq!(turns.len(), 6);
        assert!((turns[0] - Vector2::y()).norm() < 1e-12);
        for (k, along) in turns.iter().enumerate() {
            let turned = (along.y.atan2(along.x) - std::f64::consts::FRAC_PI_2)
                .rem_euclid(std::f64::consts::TAU);
            assert!(
                (turned - (k as f64 * 30f64.to_radians())).abs() < 1e-9,
                "{k}"
            );
        }
        // A quarter-turn step tries the two squares.
        assert_eq!(
            above_turns(Vector2::x(), std::f64::consts::FRAC_PI_2).len(),
            2
        );
    }

    #[test]
    fn the_end_sweeps_come_along_the_axis_from_either_side_and_one_objects_ends_give_its_middle() {
        let centre = Point2::new(0.1, 0.7);
        let [first, second] = end_sweeps(centre, Vector2::new(0.0, 2.0), 0.4);
        assert!((first.start - Point2::new(0.1, 1.1)).norm() < 1e-12);
        assert!((second.start - Point2::new(0.1, 0.3)).norm() < 1e-12);
        assert_eq!((first.end, second.end), (centre, centre));
        // The same lead behind either end: their middle is the object's.
        let (lead_m, half_length_m, middle) = (0.05, 0.12, Point2::new(0.1, 0.62));
        let touched = [
            middle + Vector2::y() * (half_length_m + lead_m),
            middle - Vector2::y() * (half_length_m + lead_m),
        ];
        let found = middle_of_ends(touched, lead_m, 0.27).unwrap();
        assert!((found - middle).norm() < 1e-12, "{found}");
        // Two objects' ends, 30 cm apart; ends that crossed.
        let apart = touched.map(|t| t + (t - middle) * 0.2);
        assert_eq!(middle_of_ends(apart, lead_m, 0.27), None);
        assert_eq!(middle_of_ends(touched, 0.2, 0.27), None);
        assert!((first.direction() + Vector2::y()).norm() < 1e-12);
        assert!((second.direction() - Vector2::y()).norm() < 1e-12);
    }

    #[test]
    fn at_the_middle_the_turn_that_reached_down_comes_first_then_finer_turns_then_the_rest() {
        let all = above_turns(Vector2::x(), 30f64.to_radians());
        let turns = middle_turns(all[2], 5f64.to_radians(), 30f64.to_radians(), &all);
        let angle = |t: &Vector2<f64>| t.y.atan2(t.x).to_degrees();
        let from_first: Vec<f64> = turns
            .iter()
            .map(|t| (angle(t) - angle(&all[2]) + 540.0).rem_euclid(360.0) - 180.0)
            .collect();
        let expected = [0.0, 5.0, -5.0, 10.0, -10.0, 15.0, -15.0];
        for (got, want) in from_first.iter().zip(expected) {
            assert!((got - want).abs() < 1e-9, "{from_first:?}");
        }
        assert_eq!(turns.len(), expected.len() + all.len() - 1);
        assert_eq!(
            turns[expected.len()..],
            [all[0], all[1], all[3], all[4], all[5]]
        );
    }

    fn pose() -> GraspPose {
        GraspPose {
            centre: Point2::new(0.1, 0.7),
            approach: Vector2::y(),
        }
    }

    #[test]
    fn the_grasp_is_centred_on_the_estimate_along_v2_at_the_height_the_rule_gives() {
        let found = Localization {
            p1: Contact {
                point: Point2::new(0.08, 0.7),
                direction: Vector2::x(),
            },
            p2: Contact {
                point: Point2::new(0.1, 0.68),
                direction: Vector2::y(),
            },
            centre: Point2::new(0.1, 0.7),
        };
        let paper = grasp_of("paper");
        let plan = GraspPlan::new(&found, Some(0.11), &paper).unwrap();
        assert_eq!(plan.initial, pose());
        assert_eq!(plan.height_m, 0.11);
        assert_eq!(GraspPlan::new(&found, None, &paper), None);
        let baseline = GraspPlan::new(&found, None, &grasp_of("baseline")).unwrap();
        assert_eq!(baseline.height_m, 0.10);
        let Event::CentreEstimate { grasp_height_m, .. } = estimate_event(&found, &plan) else {
            panic!("an estimate");
        };
        assert_eq!(grasp_height_m, 0.11);
    }

    #[test]
    fn a_grasp_closed_on_something_is_wide_enough_with_the_grip_bit_set() {
        let paper = grasp_of("paper");
        let wide = paper.min_grip_width_m + 0.01;
        assert!(closed_on_something(&paper, wide, true));
        assert!(!closed_on_something(&paper, wide, false));
        assert!(!closed_on_something(
            &paper,
            paper.min_grip_width_m - 1e-4,
            true
        ));
    }

    #[test]
    fn the_map_turns_the_approach_to_the_freer_side() {
        let cell = Workcell::default();
        let map_grasp = grasp_of("map");
        assert_ne!(map_grasp.approach_side, ApproachSide::AlongV2);
        let mut map = TableMap::new(&cell);
        // Nothing known either way: the estimate's side.
        assert_eq!(
            approach_side(&map_grasp, &cell.gripper, &map, pose()),
            pose()
        );
        // The pads swept the far side (+y of the object): come from there.
        map.observe(&Event::Pan {
            from_rad: 80f64.to_radians(),
            to_rad: 100f64.to_radians(),
            touched: false,
            arm: blindgrasp_model::ur10e::ScanArm::stretched(0.0),
        });
        let far = GraspPose {
            centre: Point2::new(0.0, 0.7),
            approach: Vector2::y(),
        };
        let chosen = approach_side(&map_grasp, &cell.gripper, &map, far);
        assert_eq!(chosen.approach, -Vector2::y(), "{chosen:?}");
        // The paper's rule keeps v2.
        let paper = grasp_of("paper");
        assert_eq!(approach_side(&paper, &cell.gripper, &map, far), far);
    }

    #[test]
    fn a_grasp_too_wide_tries_both_turns_and_keeps_the_first_narrow_one_or_the_narrowest() {
        let rule = WideGrasp::TryTurned {
            wider_than_m: 0.09,
            turn_rad: 0.5,
        };
        assert_eq!(TurnedGrasps::after(WideGrasp::Lift, pose(), 0.14), None);
        assert_eq!(TurnedGrasps::after(rule, pose(), 0.08), None);
        let (mut choice, [left, right]) = TurnedGrasps::after(rule, pose(), 0.14).unwrap();
        assert!((left.approach.angle(&pose().approach) - 0.5).abs() < 1e-9);
        assert!((right.approach.angle(&pose().approach) - 0.5).abs() < 1e-9);
        assert_ne!(left, right);
        assert!(!choice.closed(left, 0.12));
        assert!(!choice.closed(right, 0.12));
        // Equals keep the earlier.
        assert_eq!(choice.narrowest(), left);
        assert!(choice.closed(right, 0.07));
    }

    #[test]
    fn a_grasp_that_did_not_hold_is_searched_again_around_its_estimate_when_the_rule_says() {
        assert_eq!(relocalizations(grasp_of("paper").after_failure), (0, 0.0));
        let (times, half_size_m) = relocalizations(grasp_of("map").after_failure);
        assert!(times > 0 && half_size_m > 0.0);
        let area = relocalization_area(Point2::new(0.0, 0.7), 0.06);
        assert!(area.contains(Point2::new(0.05, 0.75)));
        assert!(!area.contains(Point2::new(0.07, 0.7)));
        assert_eq!(area.rear, Vector2::y());
        assert_eq!(
            relocalization_area(Point2::origin(), 0.06).rear,
            Vector2::y()
        );
    }

    #[test]
    fn an_approach_stops_on_a_force_against_it_only_where_the_rule_says() {
        assert_eq!(
            approach_stop(ApproachStop::Never, Vector2::y()),
            StopWhen::NEVER
        );
        let stop = approach_stop(ApproachStop::ForceAgainst { force_n: 8.0 }, Vector2::y());
        assert_eq!(stop.force_above_n, Some(8.0));
        assert_eq!(stop.force_along, Some(-Vector3::y()));
    }
}

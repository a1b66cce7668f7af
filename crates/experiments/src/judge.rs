//! How each object ended, and the first thing that went wrong with it, from the truth.
//!
//! The method drives a [`Watched`] simulator: every motion passes through to the `SimRobot`
//! and ends with a sample of every object's true state. The [`Judge`] follows the method's
//! events (which object is being handled, in which phase). [`attribute`] then reads the
//! samples against that context: a pure function, tested on hand-made histories.

use nalgebra::{Point2, Point3};
use serde::Serialize;

use blindgrasp_hardware::{
    GripperState, HardwareError, JointMoveSettings, Joints, LinearMoveSettings, MotionOutcome,
    Robot, SkinReading, StopWhen, Workcell, Wrench,
};
use blindgrasp_method::{Event, Observer, Phase, TimedEvent};
use blindgrasp_model::scene::Scene;
use blindgrasp_sim::SimRobot;

/// An object tilted more than this from upright is lying.
const LYING_TILT_RAD: f64 = std::f64::consts::FRAC_PI_4;
/// An object this far above where it stood is off the table top: held, or falling.
const LIFTED_M: f64 = 0.02;
/// An estimate further than this from the object's true centre is off.
pub const LOCALIZED_OFF_M: f64 = 0.03;
/// An object that reaches the basket this soon after a release was placed there.
pub const PLACED_WITHIN_S: f64 = 3.0;
/// A grasp holds the object whose centre is nearest the tool centre, if it is within this
/// (the RG6 opens 15 cm): the one truly between the fingers, whichever the method aimed at.
const BETWEEN_THE_FINGERS_M: f64 = 0.1;

/// What kind of motion a sample closes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Motion {
    JointMove,
    LinearMove,
    Gripper,
    Wait,
}

/// One object's true state at a sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ObjectState {
    pub xy: Point2<f64>,
    pub z_m: f64,
    pub lying: bool,
    pub in_basket: bool,
    /// Above the basket's opening, not in it yet.
    pub over_basket: bool,
    pub off_table: bool,
}

/// Every object's state at the end of one motion.
#[derive(Debug, Clone, PartialEq)]
pub struct Sample {
    pub time_s: f64,
    pub motion: Motion,
    pub objects: Vec<ObjectState>,
}

/// Each object's state now; `xy` its base's centre, or for an object placed lying its axis's
/// middle (its base is then an end), half `lying_half_lengths_m[i]` up its axis.
fn states(robot: &SimRobot, lying_half_lengths_m: &[Option<f64>]) -> Vec<ObjectState> {
    let basket = robot.workcell().cell.basket;
    robot
        .objects()
        .iter()
        .zip(lying_half_lengths_m)
        .map(|(o, half_length_m)| {
            let p = o.pose.translation.vector;
            let xy = match half_length_m {
                Some(h) => (o.pose * Point3::new(0.0, 0.0, *h)).xy(),
                None => Point2::new(p.x, p.y),
            };
            ObjectState {
                xy,
                z_m: p.z,
                lying: o.tilt_rad > LYING_TILT_RAD,
                in_basket: o.in_basket,
                over_basket: !o.in_basket && basket.contains(xy),
                off_table: o.off_table,
            }
        })
        .collect()
}

/// The simulator with the truth sampled at the end of every motion.
pub struct Watched {
    pub robot: SimRobot,
    pub samples: Vec<Sample>,
    /// Half the length of each object the scene placed lying (`states`).
    lying_half_lengths_m: Vec<Option<f64>>,
}

impl Watched {
    pub fn new(robot: SimRobot, scene: &Scene) -> Self {
        let lying_half_lengths_m: Vec<Option<f64>> = scene
            .objects
            .iter()
            .map(|o| o.lying.then_some(o.model.height_m / 2.0))
            .collect();
        let first = Sample {
            time_s: robot.time_s(),
            motion: Motion::Wait,
            objects: states(&robot, &lying_half_lengths_m),
        };
        Watched {
            robot,
            samples: vec![first],
            lying_half_lengths_m,
        }
    }

    fn states(&self) -> Vec<ObjectState> {
        states(&self.robot, &self.lying_half_lengths_m)
    }

    fn sampled<T>(&mut self, motion: Motion, result: T) -> T {
        self.samples.push(Sample {
            time_s: self.robot.time_s(),
            motion,
            objects: self.states(),
        });
        result
    }
}

impl Robot for Watched {
    fn workcell(&self) -> &Workcell {
        self.robot.workcell()
    }
    fn time_s(&self) -> f64 {
        self.robot.time_s()
    }
    fn joints(&self) -> Joints {
        self.robot.joints()
    }
    fn move_joints(
        &mut self,
        target: Joints,
        settings: JointMoveSettings,
        stop: StopWhen,
    ) -> Result<MotionOutcome, HardwareError> {
        let result = self.robot.move_joints(target, settings, stop);
        self.sampled(Motion::JointMove, result)
    }
    fn move_linear(
        &mut self,
        target: Point3<f64>,
        settings: LinearMoveSettings,
        stop: StopWhen,
    ) -> Result<MotionOutcome, HardwareError> {
        let result = self.robot.move_linear(target, settings, stop);
        self.sampled(Motion::LinearMove, result)
    }
    fn wait(&mut self, duration_s: f64) -> Result<(), HardwareError> {
        let result = self.robot.wait(duration_s);
        self.sampled(Motion::Wait, result)
    }
    fn skin(&self) -> SkinReading {
        self.robot.skin()
    }
    fn wrench(&self) -> Wrench {
        self.robot.wrench()
    }
    fn open_gripper(&mut self, width_m: f64) -> Result<GripperState, HardwareError> {
        let result = self.robot.open_gripper(width_m);
        self.sampled(Motion::Gripper, result)
    }
    fn close_gripper(&mut self, force_n: f64) -> Result<GripperState, HardwareError> {
        let result = self.robot.close_gripper(force_n);
        self.sampled(Motion::Gripper, result)
    }
    fn gripper(&self) -> GripperState {
        self.robot.gripper()
    }
}

/// What the method was doing from `time_s` on.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Context {
    pub time_s: f64,
    pub phase: Phase,
    /// The object the current estimate and grasps are about.
    pub target: Option<usize>,
    /// Before an estimate: the objects in the touched pad's footprint, as bits.
    pub searching: u64,
}

impl Context {
    fn searching(&self, i: usize) -> bool {
        i < 64 && self.searching >> i & 1 == 1
    }
}

/// The method's story as it bears on the objects, gathered from its events.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Story {
    pub contexts: Vec<Context>,
    /// Per object: a pad's footprint held it when the pad fired.
    pub touched: Vec<bool>,
    /// Per object: when the method first met it (a pad's footprint held it, or, without the
    /// skin, an estimate went to it).
    pub met_s: Vec<Option<f64>>,
    /// Per object: the first estimate's distance from its true centre then, and that centre.
    pub first_error_m: Vec<Option<f64>>,
    pub truth_at_first_estimate: Vec<Option<[f64; 2]>>,
    /// Per object: grasps closed on it (reachable attempts).
    pub attempts: Vec<usize>,
    /// Per object: estimates that went to another object while its pad's footprint held it.
    pub localized_onto_another: Vec<Option<f64>>,
    /// Per object: a grasp held it, at this time.
    pub held_s: Vec<Option<f64>>,
    /// Per object: every grasp pose tried on it was out of reach / it was given up on.
    pub unreachable_s: Vec<Option<f64>>,
    pub gave_up_s: Vec<Option<f64>>,
    pub releases_s: Vec<f64>,
    attempts_reached: Vec<bool>,
}

/// Follows the run's events with the truth at hand.
pub struct Judge {
    pub story: Story,
}

impl Judge {
    pub fn new(objects: usize) -> Self {
        Judge {
            story: Story {
                contexts: vec![Context {
                    time_s: 0.0,
                    phase: Phase::RoughScan,
                    target: None,
                    searching: 0,
                }],
                touched: vec![false; objects],
                met_s: vec![None; objects],
                first_error_m: vec![None; objects],
                truth_at_first_estimate: vec![None; objects],
                attempts: vec![0; objects],
                localized_onto_another: vec![None; objects],
                held_s: vec![None; objects],
                unreachable_s: vec![None; objects],
                gave_up_s: vec![None; objects],
                attempts_reached: vec![false; objects],
                ..Story::default()
            },
        }
    }

    /// From `time_s` on, the last context changed by `change`.
    fn update(&mut self, time_s: f64, change: impl FnOnce(&mut Context)) {
        let mut context = *self.story.contexts.last().expect("a first context");
        context.time_s = time_s;
        change(&mut context);
        self.story.contexts.push(context);
    }

    fn current(&self) -> Context {
        *self.story.contexts.last().expect("a first context")
    }
}

/// The object a closed grasp holds, from the truth.
fn between_the_fingers(robot: &SimRobot, objects: &[ObjectState]) -> Option<usize> {
    let tcp = robot.tcp_pose().translation.vector;
    let tcp = Point2::new(tcp.x, tcp.y);
    (0..objects.len())
        .filter(|&i| !objects[i].in_basket)
        .map(|i| (i, (objects[i].xy - tcp).norm()))
        .filter(|&(_, d)| d <= BETWEEN_THE_FINGERS_M)
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .map(|(i, _)| i)
}

impl Observer<Watched> for Judge {
    fn on_event(&mut self, robot: &Watched, event: &TimedEvent) {
        let t = event.time_s;
        let now = robot.states();
        match &event.event {
            // Localizing a touch keeps the touch; the scan moving on drops it and the target;
            // grasping and placing keep both.
            Event::Phase { phase } => self.update(t, |c| {
                c.phase = *phase;
                match phase {
                    Phase::Grasping | Phase::Placing => {}
                    Phase::Localization => c.target = None,
                    Phase::RoughScan | Phase::BaselineSweeps | Phase::Done => {
                        c.target = None;
                        c.searching = 0;
                    }
                }
            }),
            Event::SkinTouch { area, .. } => {
                let held: Vec<usize> = (0..now.len())
                    .filter(|&i| !now[i].in_basket && area.contains(now[i].xy))
                    .collect();
                for &i in &held {
                    self.story.touched[i] = true;
                    self.story.met_s[i].get_or_insert(t);
                }
                let bits = held
                    .iter()
                    .filter(|&&i| i < 64)
                    .fold(0u64, |b, &i| b | 1 << i);
                self.update(t, |c| c.searching = bits);
            }
            Event::CentreEstimate { centre, .. } => {
                let nearest = (0..now.len())
                    .filter(|&i| !now[i].in_basket)
                    .min_by(|&a, &b| {
                        (now[a].xy - centre)
                            .norm()
                            .total_cmp(&(now[b].xy - centre).norm())
                    });
                let searched = self.current();
                if let Some(i) = nearest {
                    let story = &mut self.story;
                    story.met_s[i].get_or_insert(t);
                    if story.first_error_m[i].is_none() {
                        story.first_error_m[i] = Some((now[i].xy - centre).norm());
                        story.truth_at_first_estimate[i] = Some([now[i].xy.x, now[i].xy.y]);
                    }
                    for j in (0..now.len()).filter(|&j| j != i && searched.searching(j)) {
                        story.localized_onto_another[j].get_or_insert(t);
                    }
                }
                self.update(t, |c| {
                    c.target = nearest;
                    c.searching = 0;
                });
            }
            Event::GraspAttempt { success, .. } => {
                if let Some(i) = self.current().target {
                    self.story.attempts_reached[i] = true;
                    self.story.attempts[i] += 1;
                }
                if *success && let Some(held) = between_the_fingers(&robot.robot, &now) {
                    self.story.held_s[held].get_or_insert(t);
                }
            }
            Event::GaveUp => {
                if let Some(i) = self.current().target {
                    let reached = self.story.attempts_reached[i];
                    let slot = if reached {
                        &mut self.story.gave_up_s[i]
                    } else {
                        &mut self.story.unreachable_s[i]
                    };
                    slot.get_or_insert(t);
                }
            }
            Event::Released => self.story.releases_s.push(t),
            _ => {}
        }
    }
}

/// How an object ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Outcome {
    /// Let go over the basket by the gripper.
    Placed,
    /// In the basket without being let go there: pushed off the table's +x edge.
    PushedIntoBasket,
    /// On the floor.
    OffTable,
    StandingOnTable,
    LyingOnTable,
}

/// The first thing that went wrong with an object.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Cause {
    /// No pad's footprint ever held it when the pad fired.
    NeverTouched,
    /// A pad's footprint held it, but no estimate came of it.
    TouchedNotLocalized,
    /// The estimate from its touch went to another object.
    LocalizedOntoAnother,
    /// Its first estimate was more than 3 cm off.
    LocalizedOff,
    /// Every grasp pose was out of reach.
    Unreachable,
    /// Every grasp reached it and none held.
    GraspsFailed,
    /// Tipped over by the arm while it handled this object (localizing or grasping it).
    KnockedOverByItsOwnHandling,
    /// Tipped over while the arm handled another object.
    KnockedOverHandlingAnother,
    /// Tipped over by the rough scan or a search sweep before any estimate.
    KnockedOverBySearch,
    /// Tipped over by a carried object or the carrying arm.
    KnockedOverDuringCarry,
    /// Held, and lost before the basket.
    LostFromGripper,
    /// Pushed off the table: onto the floor, or over the +x edge into the basket.
    PushedOffTable,
    /// Still on the table when the time ran out.
    TimeLimit,
}

impl Cause {
    /// Every cause, in the order of the pipeline (the figures' order).
    pub const ALL: [Cause; 13] = [
        Cause::NeverTouched,
        Cause::TouchedNotLocalized,
        Cause::LocalizedOntoAnother,
        Cause::LocalizedOff,
        Cause::Unreachable,
        Cause::GraspsFailed,
        Cause::KnockedOverByItsOwnHandling,
        Cause::KnockedOverHandlingAnother,
        Cause::KnockedOverBySearch,
        Cause::KnockedOverDuringCarry,
        Cause::LostFromGripper,
        Cause::PushedOffTable,
        Cause::TimeLimit,
    ];

    /// Its name in the run records.
    pub fn name(self) -> String {
        serde_json::to_value(self)
            .ok()
            .and_then(|v| v.as_str().map(str::to_string))
            .unwrap_or_default()
    }
}

/// An object's first problem: what, when, in which phase, during which motion, and which
/// object the method was handling then.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Problem {
    pub cause: Cause,
    pub time_s: f64,
    pub phase: Phase,
    pub motion: Option<Motion>,
    pub handling: Option<usize>,
}

/// Object `i`'s outcome and first problem, from the samples and the story.
pub fn attribute(
    i: usize,
    samples: &[Sample],
    story: &Story,
    timed_out: bool,
) -> (Outcome, Option<Problem>) {
    let context_at = |t: f64| {
        story
            .contexts
            .iter()
            .rev()
            .find(|c| c.time_s <= t)
            .copied()
            .unwrap_or(story.contexts[0])
    };
    let last = samples.last().expect("a first sample").objects[i];
    let start = samples[0].objects[i];
    let basket_s = samples
        .iter()
        .find(|s| s.objects[i].in_basket)
        .map(|s| s.time_s);
    // The release event follows the wait over the basket, so the object may be in first.
    let placed = basket_s.is_some_and(|t| {
        story
            .releases_s
            .iter()
            .any(|r| (t - r).abs() <= PLACED_WITHIN_S)
    }) && story.held_s[i].is_some();
    let outcome = match (last.in_basket, placed, last.off_table, last.lying) {
        (true, true, _, _) => Outcome::Placed,
        (true, false, _, _) => Outcome::PushedIntoBasket,
        (false, _, true, _) => Outcome::OffTable,
        (false, _, false, true) => Outcome::LyingOnTable,
        (false, _, false, false) => Outcome::StandingOnTable,
    };
    let problem = |cause, time_s: f64, motion| {
        let context = context_at(time_s);
        Problem {
            cause,
            time_s,
            phase: context.phase,
            motion,
            handling: context.target,
        }
    };
    let mut problems: Vec<Problem> = Vec::new();
    // From the truth, motion by motion.
    for pair in samples.windows(2) {
        let (before, after) = (pair[0].objects[i], pair[1].objects[i]);
        let (t, motion) = (pair[1].time_s, Some(pair[1].motion));
        let context = context_at(pair[0].time_s);
        // Held: truly between the fingers at a grasp that held, whatever the method aimed at.
        let held = story.held_s[i].is_some_and(|h| h <= t);
        if !before.lying && after.lying && !after.in_basket {
            let cause = match (context.phase, context.target) {
                (Phase::Placing, _) if held => Cause::LostFromGripper,
                (Phase::Placing, _) => Cause::KnockedOverDuringCarry,
                (_, Some(j)) if j == i => Cause::KnockedOverByItsOwnHandling,
                (_, Some(_)) => Cause::KnockedOverHandlingAnother,
                (_, None) if context.searching(i) => Cause::KnockedOverByItsOwnHandling,
                (_, None) if context.searching != 0 => Cause::KnockedOverHandlingAnother,
                (_, None) => Cause::KnockedOverBySearch,
            };
            problems.push(problem(cause, t, motion));
        }
        // Down from the gripper's height, but not lowered over the basket to be let go there.
        let lifted = |s: &ObjectState| s.z_m > start.z_m + LIFTED_M && !s.in_basket;
        let came_down = !after.in_basket && !after.over_basket && !after.off_table;
        if lifted(&before) && !lifted(&after) && came_down {
            problems.push(problem(Cause::LostFromGripper, t, motion));
        }
        // Into the basket, but not let go there by the gripper holding it: pushed off the
        // table's +x edge, or carried along beside the held object.
        let released = story
            .releases_s
            .iter()
            .any(|r| (t - r).abs() <= PLACED_WITHIN_S);
        let placed_here = released && story.held_s[i].is_some_and(|h| h <= t);
        if !before.in_basket && after.in_basket && !placed_here {
            problems.push(problem(Cause::PushedOffTable, t, motion));
        }
        if !before.off_table && after.off_table {
            let cause = if held && context.phase == Phase::Placing {
                Cause::LostFromGripper
            } else {
                Cause::PushedOffTable
            };
            problems.push(problem(cause, t, motion));
        }
    }
    // From the story.
    let end_s = samples.last().map_or(0.0, |s| s.time_s);
    let estimated = story.contexts.iter().find(|c| c.target == Some(i));
    if let Some(context) =
        estimated.filter(|_| story.first_error_m[i].is_some_and(|e| e > LOCALIZED_OFF_M))
    {
        problems.push(Problem {
            cause: Cause::LocalizedOff,
            time_s: context.time_s,
            phase: context.phase,
            motion: None,
            handling: Some(i),
        });
    }
    // At the estimate's own context: it is the one the estimate event opened.
    if let Some(t) = story.localized_onto_another[i] {
        let at = story.contexts.iter().find(|c| c.time_s >= t - 1e-9);
        if let Some(context) = at {
            problems.push(Problem {
                cause: Cause::LocalizedOntoAnother,
                time_s: t,
                phase: context.phase,
                motion: None,
                handling: context.target,
            });
        }
    }
    if let Some(t) = story.unreachable_s[i] {
        problems.push(problem(Cause::Unreachable, t, None));
    }
    if let Some(t) = story.gave_up_s[i] {
        problems.push(problem(Cause::GraspsFailed, t, None));
    }
    problems.sort_by(|a, b| a.time_s.total_cmp(&b.time_s));
    let mut first = problems.first().copied();
    if first.is_none() && outcome != Outcome::Placed {
        let cause = if story.first_error_m[i].is_some() {
            if timed_out {
                Cause::TimeLimit
            } else {
                Cause::GraspsFailed
            }
        } else if story.touched[i] {
            Cause::TouchedNotLocalized
        } else if timed_out {
            Cause::TimeLimit
        } else {
            Cause::NeverTouched
        };
        first = Some(problem(cause, end_s, None));
    }
    (outcome, first)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn standing(x: f64) -> ObjectState {
        ObjectState {
            xy: Point2::new(x, 0.6),
            z_m: 0.1,
            lying: false,
            in_basket: false,
            over_basket: false,
            off_table: false,
        }
    }

    fn sample(time_s: f64, motion: Motion, objects: Vec<ObjectState>) -> Sample {
        Sample {
            time_s,
            motion,
            objects,
        }
    }

    fn context(time_s: f64, phase: Phase, target: Option<usize>) -> Context {
        Context {
            time_s,
            phase,
            target,
            searching: 0,
        }
    }

    fn story(contexts: Vec<Context>) -> Story {
        let mut judge = Judge::new(2);
        judge.story.contexts = contexts;
        judge.story
    }

    #[test]
    fn a_neighbour_knocked_over_while_another_is_grasped_is_collateral() {
        let (a, b) = (standing(0.0), standing(0.2));
        let lying = ObjectState {
            lying: true,
            z_m: 0.04,
            ..b
        };
        let samples = vec![
            sample(0.0, Motion::Wait, vec![a, b]),
            sample(10.0, Motion::LinearMove, vec![a, b]),
            sample(12.0, Motion::LinearMove, vec![a, lying]),
        ];
        let mut story = story(vec![
            context(0.0, Phase::RoughScan, None),
            context(5.0, Phase::Grasping, Some(0)),
        ]);
        story.first_error_m = vec![Some(0.01), None];
        let (outcome, problem) = attribute(1, &samples, &story, false);
        assert_eq!(outcome, Outcome::LyingOnTable);
        let problem = problem.unwrap();
        assert_eq!(problem.cause, Cause::KnockedOverHandlingAnother);
        assert_eq!((problem.time_s, problem.handling), (12.0, Some(0)));
        assert_eq!(problem.motion, Some(Motion::LinearMove));
    }

    /// Object 0 searched for, grasped at 15 s and held from `held_s` on, then carried.
    fn object_0_held_from(held_s: f64) -> Story {
        let mut story = story(vec![
            context(0.0, Phase::RoughScan, None),
            context(15.0, Phase::Grasping, Some(0)),
            context(held_s, Phase::Placing, Some(0)),
        ]);
        story.held_s[0] = Some(held_s);
        story
    }

    #[test]
    fn a_held_object_that_falls_on_the_carry_is_lost_from_the_gripper() {
        let a = standing(0.0);
        let up = ObjectState { z_m: 0.3, ..a };
        let fallen = ObjectState {
            lying: true,
            z_m: 0.04,
            ..a
        };
        let samples = vec![
            sample(0.0, Motion::Wait, vec![a]),
            sample(20.0, Motion::LinearMove, vec![up]),
            sample(24.0, Motion::LinearMove, vec![fallen]),
        ];
        let story = object_0_held_from(19.0);
        let (outcome, problem) = attribute(0, &samples, &story, false);
        assert_eq!(outcome, Outcome::LyingOnTable);
        assert_eq!(problem.unwrap().cause, Cause::LostFromGripper);
    }

    /// `map` lowers what it carries until its base is just over the basket's rim, below the
    /// height it was lifted from, and lets go there: placed, nothing lost.
    #[test]
    fn a_held_object_lowered_over_the_basket_and_let_go_there_is_placed() {
        let a = standing(0.0);
        let up = ObjectState { z_m: 0.3, ..a };
        let over = ObjectState {
            xy: Point2::new(0.75, 0.85),
            z_m: -0.005,
            over_basket: true,
            ..a
        };
        let in_basket = ObjectState {
            z_m: -0.32,
            over_basket: false,
            in_basket: true,
            ..over
        };
        let samples = vec![
            sample(0.0, Motion::Wait, vec![a]),
            sample(20.0, Motion::LinearMove, vec![up]),
            sample(24.0, Motion::LinearMove, vec![over]),
            sample(25.0, Motion::Gripper, vec![in_basket]),
        ];
        let mut story = object_0_held_from(19.0);
        story.releases_s = vec![25.0];
        assert_eq!(
            attribute(0, &samples, &story, false),
            (Outcome::Placed, None)
        );
    }

    /// The method aims at object 0, its grasp closes on object 1 (a neighbour that stood in
    /// the jaws' way), and object 0 falls over during the carry: knocked over, never held.
    #[test]
    fn the_aimed_at_object_falling_during_a_carry_of_another_was_never_in_the_gripper() {
        let (aimed, taken) = (standing(0.0), standing(-0.2));
        let up = ObjectState { z_m: 0.3, ..taken };
        let fallen = ObjectState {
            lying: true,
            z_m: 0.04,
            ..aimed
        };
        let samples = vec![
            sample(0.0, Motion::Wait, vec![aimed, taken]),
            sample(20.0, Motion::LinearMove, vec![aimed, up]),
            sample(24.0, Motion::LinearMove, vec![fallen, up]),
        ];
        let mut story = story(vec![
            context(0.0, Phase::RoughScan, None),
            context(15.0, Phase::Grasping, Some(0)),
            context(19.0, Phase::Placing, Some(0)),
        ]);
        story.held_s[1] = Some(19.0);
        let (outcome, problem) = attribute(0, &samples, &story, false);
        assert_eq!(outcome, Outcome::LyingOnTable);
        let problem = problem.unwrap();
        assert_eq!(problem.cause, Cause::KnockedOverDuringCarry);
        assert_eq!(problem.handling, Some(0));
    }

    #[test]
    fn only_an_object_let_go_over_the_basket_counts_as_placed() {
        let a = standing(0.0);
        let in_basket = ObjectState {
            in_basket: true,
            ..a
        };
        let samples = vec![
            sample(0.0, Motion::Wait, vec![a]),
            sample(30.0, Motion::Wait, vec![in_basket]),
        ];
        let mut story = story(vec![context(0.0, Phase::RoughScan, None)]);
        // Pushed in: nobody let it go.
        assert_eq!(
            attribute(0, &samples, &story, false).0,
            Outcome::PushedIntoBasket
        );
        let (_, problem) = attribute(0, &samples, &story, false);
        assert_eq!(problem.unwrap().cause, Cause::PushedOffTable);
        // Carried along while the gripper let go of another object: still not placed.
        story.releases_s = vec![30.4];
        let (outcome, problem) = attribute(0, &samples, &story, false);
        assert_eq!(outcome, Outcome::PushedIntoBasket);
        assert_eq!(problem.unwrap().cause, Cause::PushedOffTable);
        story.held_s[0] = Some(25.0);
        assert_eq!(
            attribute(0, &samples, &story, false),
            (Outcome::Placed, None)
        );
    }

    #[test]
    fn every_cause_has_its_own_record_name() {
        let names: std::collections::HashSet<String> =
            Cause::ALL.iter().map(|c| c.name()).collect();
        assert_eq!(names.len(), Cause::ALL.len());
        assert!(names.contains("knocked_over_handling_another"));
    }

    #[test]
    fn an_object_no_pad_touched_was_never_touched_or_ran_out_of_time() {
        let samples = vec![sample(0.0, Motion::Wait, vec![standing(0.0)])];
        let story = story(vec![context(0.0, Phase::RoughScan, None)]);
        let cause = |timed_out| attribute(0, &samples, &story, timed_out).1.unwrap().cause;
        assert_eq!(cause(false), Cause::NeverTouched);
        assert_eq!(cause(true), Cause::TimeLimit);
    }
}

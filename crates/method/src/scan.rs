//! The whole-body rough scan with the skin: the paper's (II-B, Fig. 3), where the stretched
//! arm steps from right to left and descends at every step, or ours, where the lowered arm
//! pans over the table in one motion; either watches every pad. `Scanner` drives it; the rules
//! (where it descends, what a touch means, where a pass goes on) are the pure functions here.

use serde::Serialize;

use blindgrasp_hardware::{Detection, JointMoveSettings, Robot, StopCause, StopWhen};
use blindgrasp_model::Joints;
use blindgrasp_model::geometry::Rect;
use blindgrasp_model::skin::PadBox;
use blindgrasp_model::trajectory::Trajectory;
use blindgrasp_model::ur10e::{ScanArm, Ur10e};
use blindgrasp_model::workcell::Workcell;

use crate::config::{OffTableTouches, PanSpeed, ScanConfig, ScanPattern, WayBack};
use crate::events::{Event, Observer, Phase};
use crate::geometry::{OrientedRect, beside_footprint, pad_footprint, pan_clear_of};
use crate::grasp::{GraspOutcome, GraspPlan, Grasper, Reprobe, estimate_event};
use crate::localize::{Localizer, objects_top_m, probe_height_m};
use crate::session::{Session, Step};

/// A pad touched something: where to search, and the pad's lowest and highest points at the
/// touch.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Touch {
    pub pad: usize,
    /// The pad's footprint on the table, inflated (II-C); beside it for a touch met sideways.
    pub area: OrientedRect,
    pub pad_lowest_m: f64,
    pub pad_highest_m: f64,
}

/// How the arm met what it touched.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Met {
    /// Coming down on it: the object is under the pad.
    FromAbove,
    /// Panning into it, towards increasing pan angles (`true`) or decreasing ones.
    Sideways { increasing_pan: bool },
}

/// The pans the paper's stretched arm descends at: every `pan_step_rad` from `pan_start_rad`
/// up to `pan_end_rad`.
pub fn descent_pans(scan: &ScanConfig, pan_step_rad: f64) -> impl Iterator<Item = f64> + use<> {
    let start = scan.pan_start_rad;
    let steps = ((scan.pan_end_rad - start) / pan_step_rad).floor() as usize;
    (0..=steps).map(move |k| start + k as f64 * pan_step_rad)
}

/// The pad a skin stop on `pads` means: the one that read the most (`value`).
pub fn strongest_pad(pads: &[usize], value: impl Fn(usize) -> f64) -> Option<usize> {
    pads.iter()
        .copied()
        .max_by(|&a, &b| value(a).total_cmp(&value(b)))
}

/// Where the object a pad met can be, from the pad's `footprint` at the touch: under it,
/// inflated (II-C), or beside its leading side when the pan met it sideways.
pub fn touch_area(footprint: &OrientedRect, met: Met, scan: &ScanConfig) -> OrientedRect {
    match (met, scan.pattern) {
        (Met::Sideways { increasing_pan }, ScanPattern::Pan { side_depth_m, .. }) => {
            beside_footprint(footprint, increasing_pan, side_depth_m, scan.pad_margin_m)
        }
        _ => footprint.inflated(scan.pad_margin_m),
    }
}

/// Whether a touch's `area` is searched: always, or where `rule` passes touches wholly off the
/// table, only where it overlaps the table.
pub fn is_searched(area: &OrientedRect, table: &Rect, rule: OffTableTouches) -> bool {
    rule == OffTableTouches::Searched || OrientedRect::of_rect(table).overlaps(area)
}

/// Where a pass over `(from, to)` that stopped at `stopped` goes on once the touch there was
/// handled: `resume_back_rad` back on swept ground if its object was placed (never behind
/// where the pass began), else at the first pan where no pad of the lowered arm is over the
/// area searched.
pub fn resume_pan_at(
    outcome: GraspOutcome,
    area: &OrientedRect,
    stopped: f64,
    (from, to): (f64, f64),
    resume_back_rad: f64,
    scan: &ScanConfig,
    (arm, pads): (&Ur10e, &[PadBox]),
) -> f64 {
    match outcome {
        GraspOutcome::Placed => {
            let back = stopped - (to - from).signum() * resume_back_rad;
            if (back - from) * (to - from) > 0.0 {
                back
            } else {
                from
            }
        }
        GraspOutcome::GaveUp => pan_clear_of(arm, pads, area, scan.lowered(), stopped, to),
    }
}

/// How much faster than the pattern's speeds the lowered arm may move while it stands at
/// the pans `pans` under `rule`: under `FollowTable`, the farthest pad's distance from the
/// base's axis over the farthest of a pad over the table (never less than 1; unbounded where
/// no pad is over the table); 1 under `Constant`.
pub fn speed_factor_at(rule: PanSpeed, pans: &[f64], scan: &ScanConfig, cell: &Workcell) -> f64 {
    if rule == PanSpeed::Constant {
        return 1.0;
    }
    let table = OrientedRect::of_rect(&cell.cell.table);
    let farthest = |pan: f64, over_table: bool| {
        let q = scan.lowered().at(pan);
        cell.pads
            .iter()
            .map(|pad| pad_footprint(&cell.arm, pad, &q).0)
            .filter(|footprint| !over_table || footprint.overlaps(&table))
            .flat_map(|footprint| footprint.corners())
            .map(|corner| corner.coords.norm())
            .fold(0.0, f64::max)
    };
    let over_table_m = pans
        .iter()
        .map(|&pan| farthest(pan, true))
        .fold(0.0, f64::max);
    if over_table_m == 0.0 {
        return f64::INFINITY;
    }
    (farthest(pans[0], false) / over_table_m).max(1.0)
}

/// `settings` sped up by `factor`, up to the pan joint's limit.
fn sped_up(settings: JointMoveSettings, factor: f64, cell: &Workcell) -> JointMoveSettings {
    JointMoveSettings {
        speed_rad_s: (settings.speed_rad_s * factor).min(cell.arm.limits.speed_rad_s[0]),
        ..settings
    }
}

/// The moves of a pan from `from` to `to` with the arm lowered, each to a pan at a speed: one
/// at `speed` under `PanSpeed::Constant`; under `FollowTable`, moves of its step, each sped up
/// by `speed_factor_at` its start, middle and end, consecutive moves at one speed merged.
pub fn pan_moves(
    rule: PanSpeed,
    speed: JointMoveSettings,
    (from, to): (f64, f64),
    scan: &ScanConfig,
    cell: &Workcell,
) -> Vec<(f64, JointMoveSettings)> {
    let PanSpeed::FollowTable { step_rad } = rule else {
        return vec![(to, speed)];
    };
    let steps = ((to - from).abs() / step_rad).ceil().max(1.0) as usize;
    let pan_at = |k: usize| from + (to - from) * (k as f64 / steps as f64);
    let mut moves: Vec<(f64, JointMoveSettings)> = Vec::new();
    for k in 1..=steps {
        let (a, b) = (pan_at(k - 1), pan_at(k));
        let factor = speed_factor_at(rule, &[a, (a + b) / 2.0, b], scan, cell);
        let settings = sped_up(speed, factor, cell);
        match moves.last_mut() {
            Some(last) if last.1 == settings => last.0 = b,
            _ => moves.push((b, settings)),
        }
    }
    moves
}

/// Whether the pan looks again after a pass that touched `touches` times: more than once
/// (handling one object may move another onto swept ground), or the map holds what the method
/// has not dealt with (`TableMap::needs_another_look`).
pub fn another_pass(touches: usize, map_needs_another_look: bool) -> bool {
    touches > 1 || map_needs_another_look
}

/// How the lowered arm pans (`ScanPattern::Pan`).
#[derive(Debug, Clone, Copy)]
struct PanPass {
    speed: JointMoveSettings,
    speed_over_table: PanSpeed,
    resume_back_rad: f64,
    explained_within_m: f64,
}

/// Whether `q` is the arm of a scan pose, at whatever pan, raise and dip.
fn is_scan_pose(q: &Joints) -> bool {
    ScanArm::of(q).is_some()
}

/// Runs the rough scan on the robot, clearing what each touch found.
pub(crate) struct Scanner<'s, 'a, R: Robot, O: Observer<R>> {
    session: &'s mut Session<'a, R, O>,
    scan: &'a ScanConfig,
}

impl<'s, 'a, R: Robot, O: Observer<R>> Scanner<'s, 'a, R, O> {
    pub fn new(session: &'s mut Session<'a, R, O>, scan: &'a ScanConfig) -> Self {
        Scanner { session, scan }
    }

    pub fn run(&mut self) -> Step<()> {
        self.session.emit(Event::Phase {
            phase: Phase::RoughScan,
        });
        let scan = self.scan;
        match scan.pattern {
            ScanPattern::Pan {
                speed,
                max_passes,
                resume_back_rad,
                explained_within_m,
                speed_over_table,
                ..
            } => {
                let pass = PanPass {
                    speed,
                    speed_over_table,
                    resume_back_rad,
                    explained_within_m,
                };
                self.pan_scan(pass, max_passes)
            }
            ScanPattern::Descents {
                pan_step_rad,
                after_clearing,
            } => {
                for pan in descent_pans(scan, pan_step_rad) {
                    for _ in 0..after_clearing.max_descents() {
                        if !self.descend_and_clear(pan)? {
                            break;
                        }
                    }
                }
                Ok(())
            }
        }
    }

    /// One descent of the stretched arm at `pan`, and the search and grasp of what it
    /// touched; whether it touched.
    fn descend_and_clear(&mut self, pan: f64) -> Step<bool> {
        let (config, scan) = (self.session.config, self.scan);
        let raised = scan.raised().at(pan);
        let lowest = scan.lowered().at(pan);
        self.reach_scan_pose(raised)?;
        let robot = &mut *self.session.robot;
        let down = robot.move_joints(lowest, scan.descent, StopWhen::skin())?;
        self.session.emit(Event::Descent {
            pan_rad: pan,
            touched: down.detection.is_some(),
            arm: scan.lowered(),
        });
        let Some(detection) = down.detection else {
            let robot = &mut *self.session.robot;
            robot.move_joints(raised, config.motion.travel, StopWhen::NEVER)?;
            return Ok(false);
        };
        let touch = self.touch_of(&detection, Met::FromAbove);
        let robot = &mut *self.session.robot;
        robot.move_joints(raised, scan.descent, StopWhen::NEVER)?;
        if let Some(touch) = touch {
            self.search_and_clear(touch)?;
        }
        self.session.emit(Event::Phase {
            phase: Phase::RoughScan,
        });
        Ok(true)
    }

    /// Passes of the lowered arm over the table, turning back while the last one may have
    /// moved something behind it.
    fn pan_scan(&mut self, pass: PanPass, max_passes: usize) -> Step<()> {
        let (mut from, mut to) = (self.scan.pan_start_rad, self.scan.pan_end_rad);
        for _ in 0..max_passes {
            if !self.pan_pass(from, to, pass)? {
                break;
            }
            (from, to) = (to, from);
        }
        Ok(())
    }

    /// One pass of the lowered arm from pan `from` to `to`, handling what it touches on the
    /// way; whether another pass should look again (`another_pass`).
    fn pan_pass(&mut self, from: f64, to: f64, pass: PanPass) -> Step<bool> {
        let (config, scan) = (self.session.config, self.scan);
        let mut at = from;
        let mut touches = 0;
        while (to - at) * (to - from) > 0.0 {
            let Some((detection, met)) = self.lower_and_pan(at, to, pass)? else {
                break;
            };
            touches += 1;
            let stopped = self.session.robot.joints()[0];
            let touch = self.touch_of(&detection, met);
            // Straight up, away from what stopped it and from everything else.
            self.session.robot.move_joints(
                scan.raised().at(stopped),
                config.motion.travel,
                StopWhen::NEVER,
            )?;
            // Not a pad's touch (a protective stop): nothing to search, and no way on.
            let Some(touch) = touch else {
                return Ok(true);
            };
            let outcome = self.search_and_clear(touch)?;
            let workcell = self.session.robot.workcell();
            at = resume_pan_at(
                outcome,
                &touch.area,
                stopped,
                (from, to),
                pass.resume_back_rad,
                scan,
                (&workcell.arm, &workcell.pads),
            );
            self.session.emit(Event::Phase {
                phase: Phase::RoughScan,
            });
        }
        let map = &self.session.map;
        Ok(another_pass(
            touches,
            map.needs_another_look(pass.explained_within_m),
        ))
    }

    /// Lowers the arm at pan `at` and pans it to `to` (`pan_moves`); what stopped it, if
    /// anything did.
    fn lower_and_pan(&mut self, at: f64, to: f64, pass: PanPass) -> Step<Option<(Detection, Met)>> {
        let scan = self.scan;
        let lowered = |pan| scan.lowered().at(pan);
        self.reach_scan_pose(scan.raised().at(at))?;
        let cell = self.session.robot.workcell();
        let factor = speed_factor_at(pass.speed_over_table, &[at], scan, cell);
        let descent = sped_up(scan.descent, factor, cell);
        let robot = &mut *self.session.robot;
        let down = robot.move_joints(lowered(at), descent, StopWhen::skin())?;
        if let Some(detection) = down.detection {
            self.session.emit(Event::Descent {
                pan_rad: at,
                touched: true,
                arm: scan.lowered(),
            });
            return Ok(Some((detection, Met::FromAbove)));
        }
        let met = Met::Sideways {
            increasing_pan: to > at,
        };
        let cell = self.session.robot.workcell();
        let moves = pan_moves(pass.speed_over_table, pass.speed, (at, to), scan, cell);
        let mut from_rad = at;
        for (to_rad, speed) in moves {
            let robot = &mut *self.session.robot;
            let moved = robot.move_joints(lowered(to_rad), speed, StopWhen::skin())?;
            let reached_rad = self.session.robot.joints()[0];
            self.session.emit(Event::Pan {
                from_rad,
                to_rad: reached_rad,
                touched: moved.detection.is_some(),
                arm: scan.lowered(),
            });
            if let Some(detection) = moved.detection {
                return Ok(Some((detection, met)));
            }
            from_rad = reached_rad;
        }
        Ok(None)
    }

    /// Moves to a raised scan pose, handling any object the arm meets on the way.
    fn reach_scan_pose(&mut self, raised: Joints) -> Step<()> {
        let travel = self.session.config.motion.travel;
        for _ in 0..self.scan.max_touches_per_move {
            self.leave_for(raised, travel)?;
            let moved = self
                .session
                .robot
                .move_joints(raised, travel, StopWhen::skin())?;
            let Some(detection) = moved.detection else {
                return Ok(());
            };
            if let Some(touch) = self.touch_of(&detection, Met::FromAbove) {
                self.search_and_clear(touch)?;
            }
        }
        self.leave_for(raised, travel)?;
        self.session
            .robot
            .move_joints(raised, travel, StopWhen::NEVER)?;
        Ok(())
    }

    /// To the home pose first, unless the way from here to `target` needs no detour
    /// (`way_is_known_clear`): wherever the arm stands, a search or a stop may have left it.
    fn leave_for(&mut self, target: Joints, settings: JointMoveSettings) -> Step<()> {
        if !self.way_is_known_clear(target, settings) {
            self.session.go_home()?;
        }
        Ok(())
    }

    /// Whether the joint move from where the arm is to `target` needs no detour by the home
    /// pose: under `via_home` none (every handling of an object ends there already); from a
    /// scan pose or the home pose itself none; otherwise where the move passes no deeper under
    /// what the map allows than the way by the home pose would
    /// (`Session::depth_under_known_ground_m`).
    fn way_is_known_clear(&self, target: Joints, settings: JointMoveSettings) -> bool {
        let from = self.session.robot.joints();
        let WayBack::DirectOverKnownGround(known) = self.scan.way_back else {
            return true;
        };
        if is_scan_pose(&from) || from == Ur10e::HOME {
            return true;
        }
        let arm = self.session.robot.arm();
        let path = |a, b| Trajectory::joint_move(arm, a, b, settings).ok();
        let depth = |paths: Option<Vec<Trajectory>>| {
            paths.and_then(|paths| self.session.depth_under_known_ground_m(&paths, &known))
        };
        let Some(direct) = depth(path(from, target).map(|p| vec![p])) else {
            return false;
        };
        // Clear of what the map allows, no way is better; else the way home decides.
        let via_home = || {
            depth(
                path(from, Ur10e::HOME)
                    .zip(path(Ur10e::HOME, target))
                    .map(|(a, b)| vec![a, b]),
            )
        };
        direct == 0.0 || via_home().is_none_or(|via_home| direct <= via_home)
    }

    /// The touch a detection means: the strongest pad, its footprint and height. Read before
    /// the arm moves on: the pads' values are then gone.
    fn touch_of(&self, detection: &Detection, met: Met) -> Option<Touch> {
        let StopCause::Skin { pads } = &detection.cause else {
            return None;
        };
        let robot = &*self.session.robot;
        let reading = robot.skin();
        let pad = strongest_pad(pads, |p| reading.pads[p].value.unwrap_or(0.0))?;
        let layout = robot.workcell().pads.into_iter().find(|p| p.index == pad)?;
        let (footprint, [pad_lowest_m, pad_highest_m]) =
            pad_footprint(robot.arm(), &layout, &detection.joints);
        Some(Touch {
            pad,
            area: touch_area(&footprint, met, self.scan),
            pad_lowest_m,
            pad_highest_m,
        })
    }

    /// A pad fired: search where its object can be with the probe, grasp what is there, then
    /// go back over the table by way of the home pose; whether an object was placed.
    fn search_and_clear(&mut self, touch: Touch) -> Step<GraspOutcome> {
        self.session.emit(Event::SkinTouch {
            pad: touch.pad,
            area: touch.area,
            pad_lowest_m: touch.pad_lowest_m,
            pad_highest_m: touch.pad_highest_m,
        });
        let table = &self.session.robot.workcell().cell.table;
        if !is_searched(&touch.area, table, self.scan.off_table_touches) {
            self.session.emit(Event::TouchOffTable);
            return Ok(GraspOutcome::GaveUp);
        }
        self.session.go_home()?;
        self.session.emit(Event::Phase {
            phase: Phase::Localization,
        });
        let config = self.session.config;
        let l = &config.localization;
        let gripper = self.session.robot.gripper_model();
        let height = probe_height_m(l, gripper, Some(touch.pad_lowest_m));
        let objects_top_m = objects_top_m(l, touch.pad_lowest_m, touch.pad_highest_m);
        let mut outcome = GraspOutcome::GaveUp;
        if let Some(height_m) = height
            && let Some(found) =
                Localizer::new(self.session).localize(&touch.area, height_m, objects_top_m)?
            && let Some(plan) = GraspPlan::new(&found, Some(touch.pad_lowest_m), &config.grasp)
        {
            self.session.emit(estimate_event(&found, &plan));
            let reprobe = Reprobe {
                height_m,
                objects_top_m,
            };
            outcome = Grasper::new(self.session, reprobe).grasp_and_place(plan)?;
        }
        if self.scan.way_back == WayBack::ViaHome {
            self.session.go_home()?;
        }
        Ok(outcome)
    }
}

#[cfg(test)]
mod tests {
    use nalgebra::{Point2, Vector2};

    use blindgrasp_model::workcell::Workcell;

    use super::*;
    use crate::presets::Method;

    fn scan_of(method: &str) -> ScanConfig {
        Method::named(method).unwrap().config.scan.unwrap()
    }

    fn footprint() -> OrientedRect {
        OrientedRect {
            centre: Point2::new(0.0, 0.8),
            rear: Vector2::y(),
            half_length_m: 0.10,
            half_width_m: 0.065,
        }
    }

    #[test]
    fn the_paper_s_arm_descends_at_every_step_from_its_first_pan_to_its_last() {
        let scan = scan_of("paper");
        let step = 8f64.to_radians();
        assert_eq!(
            scan.pattern,
            ScanPattern::Descents {
                pan_step_rad: step,
                after_clearing: crate::config::AfterClearing::NextStep
            }
        );
        let pans: Vec<f64> = descent_pans(&scan, step).collect();
        // 35°…145° every 8°: 14 steps, the last at 139°.
        assert_eq!(pans.len(), 14);
        assert_eq!(pans[0], scan.pan_start_rad);
        assert!(pans.windows(2).all(|w| (w[1] - w[0] - step).abs() < 1e-12));
        assert!(*pans.last().unwrap() <= scan.pan_end_rad);
        assert!(*pans.last().unwrap() + step > scan.pan_end_rad);
    }

    #[test]
    fn a_touch_is_the_pad_that_read_the_most() {
        let readings = [0.0, 0.3, 0.9, 0.2];
        assert_eq!(strongest_pad(&[1, 2, 3], |p| readings[p]), Some(2));
        assert_eq!(strongest_pad(&[3], |p| readings[p]), Some(3));
        assert_eq!(strongest_pad(&[], |p| readings[p]), None);
    }

    #[test]
    fn an_object_met_from_above_is_under_the_pad_and_one_met_sideways_beside_it() {
        let scan = scan_of("map");
        let below = touch_area(&footprint(), Met::FromAbove, &scan);
        assert_eq!(below, footprint().inflated(scan.pad_margin_m));
        let ScanPattern::Pan { side_depth_m, .. } = scan.pattern else {
            panic!("map pans");
        };
        let left = touch_area(
            &footprint(),
            Met::Sideways {
                increasing_pan: true,
            },
            &scan,
        );
        // Increasing pan turns the arm to its left (−x here): the object is on that side.
        let beyond = footprint().half_width_m + side_depth_m;
        assert!(
            (left.centre - Point2::new(-beyond, 0.8)).norm() < 1e-12,
            "{left:?}"
        );
        assert_eq!(left.half_width_m, scan.pad_margin_m);
        let right = touch_area(
            &footprint(),
            Met::Sideways {
                increasing_pan: false,
            },
            &scan,
        );
        assert!((right.centre - Point2::new(beyond, 0.8)).norm() < 1e-12);
        // The paper's descents never meet anything sideways.
        let paper = scan_of("paper");
        let sideways = touch_area(
            &footprint(),
            Met::Sideways {
                increasing_pan: true,
            },
            &paper,
        );
        assert_eq!(sideways, footprint().inflated(paper.pad_margin_m));
    }

    #[test]
    fn a_pass_resumes_back_on_swept_ground_after_a_placed_object_and_past_the_area_otherwise() {
        let scan = scan_of("map");
        let cell = Workcell::default();
        let arm_pads = (&cell.arm, &cell.pads[..]);
        let pass = (0.6, 2.5);
        let resume = |outcome, stopped| {
            resume_pan_at(outcome, &footprint(), stopped, pass, 0.2, &scan, arm_pads)
        };
        assert!((resume(GraspOutcome::Placed, 1.5) - 1.3).abs() < 1e-12);
        // Never behind where the pass began.
        assert_eq!(resume(GraspOutcome::Placed, 0.7), 0.6);
        // The other way, back is towards the larger pans.
        let back = resume_pan_at(
            GraspOutcome::Placed,
            &footprint(),
            1.5,
            (2.5, 0.6),
            0.2,
            &scan,
            arm_pads,
        );
        assert!((back - 1.7).abs() < 1e-12);
        // Left behind: on past the area, at a pan where no pad is over it.
        let touched_at = std::f64::consts::FRAC_PI_2;
        let past = resume(GraspOutcome::GaveUp, touched_at);
        assert!(past > touched_at && past <= pass.1, "{past}");
        let lowered = scan.lowered().at(past);
        let area = footprint();
        assert!(cell.pads.iter().all(|pad| {
            let (pad_area, _) = pad_footprint(&cell.arm, pad, &lowered);
            !pad_area.overlaps(&area)
        }));
    }

    #[test]
    fn the_pan_turns_faster_where_the_table_ends_nearer_than_the_arm_reaches() {
        let scan = scan_of("map");
        let cell = Workcell::default();
        let ScanPattern::Pan {
            speed,
            speed_over_table,
            ..
        } = scan.pattern
        else {
            panic!("map pans");
        };
        let pass = (scan.pan_start_rad, scan.pan_end_rad);
        assert_eq!(
            pan_moves(PanSpeed::Constant, speed, pass, &scan, &cell),
            [(scan.pan_end_rad, speed)]
        );
        let moves = pan_moves(speed_over_table, speed, pass, &scan, &cell);
        for (to, settings) in &moves {
            eprintln!(
                "to {:.1}° at {:.3} rad/s",
                to.to_degrees(),
                settings.speed_rad_s
            );
        }
        assert_eq!(moves.last().unwrap().0, scan.pan_end_rad);
        assert!(
            moves
                .iter()
                .all(|(_, s)| s.speed_rad_s >= speed.speed_rad_s)
        );
        assert!(
            moves
                .iter()
                .all(|(_, s)| s.accel_rad_s2 == speed.accel_rad_s2)
        );
        // Over the middle of the table the farthest pad is over it: the pattern's speed.
        let middle = moves
            .iter()
            .find(|(to, _)| *to > 90f64.to_radians())
            .unwrap();
        assert_eq!(middle.1.speed_rad_s, speed.speed_rad_s);
        // At the right-hand edge the table ends half a metre out along the arm.
        assert!(
            moves[0].1.speed_rad_s > 1.8 * speed.speed_rad_s,
            "{moves:?}"
        );
        let time = |moves: &[(f64, JointMoveSettings)]| {
            let mut from = pass.0;
            moves.iter().fold(0.0, |t, (to, s)| {
                let dt = (to - from).abs() / s.speed_rad_s;
                from = *to;
                t + dt
            })
        };
        let constant_s = time(&[(pass.1, speed)]);
        eprintln!("{:.1} s against {constant_s:.1} s", time(&moves));
        assert!(time(&moves) < constant_s - 3.0);
    }

    #[test]
    fn the_lowering_for_a_pan_follows_the_table_as_the_pan_does() {
        let scan = scan_of("map");
        let cell = Workcell::default();
        let rule = PanSpeed::FollowTable { step_rad: 0.17 };
        let factor = |degrees: f64| speed_factor_at(rule, &[degrees.to_radians()], &scan, &cell);
        // Along +y only the last of the pads reaches past the table's far edge.
        assert!((1.0..1.15).contains(&factor(90.0)), "{}", factor(90.0));
        // At the pan's first angle the table ends about 0.55 m out: 2.4 times as fast.
        assert!((2.2..2.6).contains(&factor(14.3)), "{}", factor(14.3));
        assert_eq!(
            speed_factor_at(PanSpeed::Constant, &[0.25], &scan, &cell),
            1.0
        );
    }

    #[test]
    fn another_pass_follows_a_pass_that_touched_twice_or_left_the_map_unexplained() {
        assert!(!another_pass(0, false));
        assert!(!another_pass(1, false));
        assert!(another_pass(2, false));
        assert!(another_pass(1, true));
    }

    #[test]
    fn a_touch_wholly_off_the_table_is_passed_only_where_the_rule_says() {
        let table = Workcell::default().cell.table;
        let area = |x: f64| OrientedRect {
            centre: Point2::new(x, 0.85),
            rear: Vector2::new(0.8, 0.6),
            half_length_m: 0.11,
            half_width_m: 0.04,
        };
        // Over the basket (x 0.5-1.0): the strip comes no nearer than 0.66 m.
        let over_basket = area(0.77);
        assert!(!is_searched(&over_basket, &table, OffTableTouches::Passed));
        assert!(is_searched(&over_basket, &table, OffTableTouches::Searched));
        // Across the table's +x edge (0.4275 m): searched either way.
        let across_edge = area(0.45);
        assert!(is_searched(&across_edge, &table, OffTableTouches::Passed));
    }
}

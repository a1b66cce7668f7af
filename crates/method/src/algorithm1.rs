//! The paper's Algorithm 1 (precise localization) as a pure state machine: given the search
//! area and the outcome of the last sweep, which sweep runs next, or the two contacts and the
//! centre they give, or that the area is exhausted. The skin method (in a pad's footprint) and
//! the baseline (over the whole table) both drive this one planner; `localize` runs its
//! sweeps on a robot.
//!
//! Also here: where a sweep can start ([`StartSearch`]) when the probe lands on something or
//! the arm cannot reach the line's start.

use nalgebra::{Point2, Vector2};
use serde::Serialize;

use crate::config::{
    CentreEstimate, LocalizationConfig, OrthogonalOutOfReach, SpanCheckStart, SpanFit,
    WithoutSecondContact,
};
use crate::geometry::{
    OrientedRect, Sweep, circle_through, orthogonal_sweep, ray_intersection, surfaces_plus_radius,
    sweep,
};

/// Where the probe felt something: the tool centre at the detection, and the sweep's
/// direction (the paper's p and v).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Contact {
    pub point: Point2<f64>,
    pub direction: Vector2<f64>,
}

/// Algorithm 1's output: the two contacts, and the centre they give. `p2` is the orthogonal
/// sweep's contact, or where that sweep was out of reach (`OrthogonalOutOfReach::
/// CentreFromLines`) the span check's, or p1 again; the grasp approaches along its direction.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Localization {
    pub p1: Contact,
    pub p2: Contact,
    pub centre: Point2<f64>,
}

/// Why a sweep runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum SweepRole {
    /// S_n → G_n, towards the base (`index` 0 = leftmost).
    Line { index: usize },
    /// Ours (`SurfacesPlusRadius`): the line after the one that touched, to see whether the
    /// object spans both.
    SpanCheck { index: usize },
    /// S_o → G_o, across the line that gave p1.
    Orthogonal,
    /// Ours: a sweep through the estimate that fixes one coordinate.
    Refinement { step: usize },
    /// Ours (`AlongAxis::EndsSwept`, not Algorithm 1's): along a low object's axis towards
    /// the estimate, to one of its ends.
    LyingEnd,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Next {
    Sweep {
        role: SweepRole,
        sweep: Sweep,
    },
    Found(Localization),
    /// Every line of the area ran without two contacts.
    Exhausted,
}

/// What a sweep the planner asked for came to.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SweepOutcome {
    /// The force rose, the tool centre here.
    Touched(Point2<f64>),
    /// It ran to its end and felt nothing.
    Clear,
    /// It could not run.
    Blocked(Blocked),
}

impl SweepOutcome {
    pub fn contact(self) -> Option<Point2<f64>> {
        match self {
            SweepOutcome::Touched(at) => Some(at),
            SweepOutcome::Clear | SweepOutcome::Blocked(_) => None,
        }
    }
}

/// Two neighbouring lines both touched: the circle through their contacts.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Span {
    centre: Point2<f64>,
    /// The second line's contact.
    second: Point2<f64>,
}

/// The geometry every sweep of one area shares.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SweepGeometry {
    /// Between neighbouring lines.
    pub step_m: f64,
    /// How far the leading finger's front is ahead of the tool centre.
    pub lead_m: f64,
    pub clearance_m: f64,
    /// From p1's tool centre to the orthogonal line, along v1.
    pub orthogonal_depth_m: f64,
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum State {
    Line {
        index: usize,
    },
    SpanCheck {
        index: usize,
        p1: Point2<f64>,
    },
    Orthogonal {
        index: usize,
        p1: Point2<f64>,
        spanned: Option<Span>,
    },
    Refining {
        index: usize,
        p1: Contact,
        p2: Contact,
        along: Point2<f64>,
        across: Point2<f64>,
        step: usize,
    },
    Found {
        index: usize,
        localization: Localization,
    },
    Exhausted,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Algorithm1 {
    area: OrientedRect,
    geometry: SweepGeometry,
    without_second_contact: WithoutSecondContact,
    orthogonal_out_of_reach: OrthogonalOutOfReach,
    estimate: CentreEstimate,
    span_fit: SpanFit,
    span_check_start: SpanCheckStart,
    state: State,
    /// Times the current line ran again after an unconfirmed p1.
    repeats: usize,
    /// Objects found on the current line.
    finds: usize,
}

impl Algorithm1 {
    pub fn new(area: OrientedRect, geometry: SweepGeometry, config: &LocalizationConfig) -> Self {
        let mut planner = Algorithm1 {
            area,
            geometry,
            without_second_contact: config.without_second_contact,
            orthogonal_out_of_reach: config.orthogonal_out_of_reach,
            estimate: config.centre_estimate,
            span_fit: config.span_fit,
            span_check_start: config.span_check_start,
            state: State::Exhausted,
            repeats: 0,
            finds: 0,
        };
        planner.enter_line(0);
        planner
    }

    fn line(&self, index: usize) -> Option<Sweep> {
        let g = &self.geometry;
        sweep(&self.area, index, g.step_m, g.lead_m, g.clearance_m)
    }

    /// Line `index` if the area has it (`InsideArea`), else the end.
    fn enter_line(&mut self, index: usize) {
        self.state = match self.line(index) {
            Some(_) => State::Line { index },
            None => State::Exhausted,
        };
    }

    fn next_line(&mut self, index: usize) {
        self.repeats = 0;
        self.finds = 0;
        self.enter_line(index + 1);
    }

    /// What to do now.
    pub fn next(&self) -> Next {
        let g = &self.geometry;
        let sweep = |role, sweep| Next::Sweep { role, sweep };
        match self.state {
            State::Line { index } => sweep(
                SweepRole::Line { index },
                self.line(index).expect("entered"),
            ),
            State::SpanCheck { index, p1 } => sweep(
                SweepRole::SpanCheck { index: index + 1 },
                self.span_check(self.line(index + 1).expect("checked"), p1),
            ),
            State::Orthogonal { index, p1, spanned } => {
                let v1 = self.line(index).expect("entered").direction();
                let depth =
                    spanned.map_or(g.orthogonal_depth_m, |span| (span.centre - p1).dot(&v1));
                sweep(
                    SweepRole::Orthogonal,
                    orthogonal_sweep(&self.area, p1, depth, g.lead_m, g.clearance_m),
                )
            }
            State::Refining {
                p1,
                p2,
                along,
                across,
                step,
                ..
            } => {
                let (depth, overrun) = self.refinement_depths();
                let centre = surfaces_plus_radius(along, p1.direction, across, p2.direction, depth);
                let v = if step % 2 == 0 {
                    p1.direction
                } else {
                    p2.direction
                };
                sweep(
                    SweepRole::Refinement { step },
                    Sweep {
                        start: centre - v * (2.0 * depth + g.clearance_m),
                        end: centre + v * overrun,
                    },
                )
            }
            State::Found { localization, .. } => Next::Found(localization),
            State::Exhausted => Next::Exhausted,
        }
    }

    /// The span check's `line` after the first line touched at `p1`, started as the rule says;
    /// never before the line's own start.
    fn span_check(&self, line: Sweep, p1: Point2<f64>) -> Sweep {
        let (SpanCheckStart::NearFirstContact, CentreEstimate::SurfacesPlusRadius { radius_m, .. }) =
            (self.span_check_start, self.estimate)
        else {
            return line;
        };
        let v = line.direction();
        let skipped_m = (p1 - line.start).dot(&v) - 2.0 * radius_m - self.geometry.clearance_m;
        Sweep {
            start: line.start + v * skipped_m.max(0.0),
            ..line
        }
    }

    /// From the tool centre at a contact to the object's assumed centre, and how far the
    /// refinement sweeps run past it.
    fn refinement_depths(&self) -> (f64, f64) {
        match self.estimate {
            CentreEstimate::SurfacesPlusRadius {
                radius_m,
                refinement_overrun_m,
                ..
            } => (self.geometry.lead_m + radius_m, refinement_overrun_m),
            CentreEstimate::RayIntersection => (self.geometry.lead_m, 0.0),
        }
    }

    /// The outcome of the sweep `next` asked for.
    pub fn report(&mut self, outcome: SweepOutcome) {
        if let Some(found) = self.centre_from_lines(outcome) {
            self.state = found;
            return;
        }
        self.state = match (self.state, outcome.contact()) {
            (State::Line { index }, None) => {
                self.next_line(index);
                return;
            }
            (State::Line { index }, Some(p1)) => match self.estimate {
                CentreEstimate::SurfacesPlusRadius { .. } if self.line(index + 1).is_some() => {
                    State::SpanCheck { index, p1 }
                }
                _ => State::Orthogonal {
                    index,
                    p1,
                    spanned: None,
                },
            },
            (State::SpanCheck { index, p1 }, second) => {
                let v1 = self.line(index).expect("entered").direction();
                let lead = self.geometry.lead_m;
                let spanned = match (self.estimate, second) {
                    (CentreEstimate::SurfacesPlusRadius { radius_m, .. }, Some(p1b))
                        if self.one_object(p1, p1b, v1, radius_m) =>
                    {
                        Some(Span {
                            centre: circle_through(p1 + v1 * lead, p1b + v1 * lead, radius_m, v1),
                            second: p1b,
                        })
                    }
                    _ => None,
                };
                State::Orthogonal { index, p1, spanned }
            }
            (State::Orthogonal { index, .. }, None) => {
                self.without_p2(index);
                return;
            }
            (State::Orthogonal { index, p1, spanned }, Some(p2)) => {
                let v1 = self.line(index).expect("entered").direction();
                let v2 = self.next_direction();
                self.second_contact(
                    index,
                    Contact {
                        point: p1,
                        direction: v1,
                    },
                    Contact {
                        point: p2,
                        direction: v2,
                    },
                    spanned.map(|span| span.centre),
                )
            }
            (state @ State::Refining { .. }, found) => self.refined(state, found),
            (state @ (State::Found { .. } | State::Exhausted), _) => state,
        };
    }

    /// Whether the fronts of two neighbouring lines' contacts can be one circle's.
    fn one_object(&self, a: Point2<f64>, b: Point2<f64>, v1: Vector2<f64>, radius_m: f64) -> bool {
        match self.span_fit {
            SpanFit::AnyTwo => true,
            SpanFit::WithinDiameter => (b - a).dot(&v1).abs() <= 2.0 * radius_m,
        }
    }

    /// The object placed from the lines' contacts alone, when the orthogonal sweep could not
    /// be driven and the rule says so: the span's circle, or one line's front plus the radius.
    fn centre_from_lines(&self, outcome: SweepOutcome) -> Option<State> {
        let State::Orthogonal { index, p1, spanned } = self.state else {
            return None;
        };
        let CentreEstimate::SurfacesPlusRadius { radius_m, .. } = self.estimate else {
            return None;
        };
        let out_of_reach = outcome == SweepOutcome::Blocked(Blocked::OutOfReach);
        if !out_of_reach || self.orthogonal_out_of_reach != OrthogonalOutOfReach::CentreFromLines {
            return None;
        }
        let v1 = self.line(index).expect("entered").direction();
        let contact = |point| Contact {
            point,
            direction: v1,
        };
        let (second, centre) = match spanned {
            Some(span) => (span.second, span.centre),
            None => (p1, p1 + v1 * (self.geometry.lead_m + radius_m)),
        };
        Some(State::Found {
            index,
            localization: Localization {
                p1: contact(p1),
                p2: contact(second),
                centre,
            },
        })
    }

    /// After refinement sweep `step`: the contact replaces the coordinate its direction fixes;
    /// without one, or after the last, the centre.
    fn refined(&self, state: State, found: Option<Point2<f64>>) -> State {
        let State::Refining {
            index,
            p1,
            p2,
            mut along,
            mut across,
            step,
        } = state
        else {
            return state;
        };
        match (found, step % 2) {
            (Some(c), 0) => along = c,
            (Some(c), _) => across = c,
            (None, _) => {}
        }
        let refinements = match self.estimate {
            CentreEstimate::SurfacesPlusRadius { refinements, .. } => refinements,
            CentreEstimate::RayIntersection => 0,
        };
        if found.is_some() && step + 1 < refinements {
            return State::Refining {
                index,
                p1,
                p2,
                along,
                across,
                step: step + 1,
            };
        }
        let (depth, _) = self.refinement_depths();
        let centre = surfaces_plus_radius(along, p1.direction, across, p2.direction, depth);
        State::Found {
            index,
            localization: Localization { p1, p2, centre },
        }
    }

    /// The direction of the sweep `next` currently asks for.
    fn next_direction(&self) -> Vector2<f64> {
        match self.next() {
            Next::Sweep { sweep, .. } => sweep.direction(),
            _ => Vector2::zeros(),
        }
    }

    fn second_contact(
        &self,
        index: usize,
        p1: Contact,
        p2: Contact,
        spanned: Option<Point2<f64>>,
    ) -> State {
        let found = |centre| State::Found {
            index,
            localization: Localization { p1, p2, centre },
        };
        let (v1, v2) = (p1.direction, p2.direction);
        match (self.estimate, spanned) {
            (CentreEstimate::RayIntersection, _) => {
                found(ray_intersection(p1.point, v1, p2.point, v2))
            }
            // Along v1 from the two-line fit, along v2 from the head-on contact.
            (CentreEstimate::SurfacesPlusRadius { radius_m, .. }, Some(fit)) => {
                let depth = self.geometry.lead_m + radius_m;
                found(surfaces_plus_radius(
                    fit - v1 * depth,
                    v1,
                    p2.point,
                    v2,
                    depth,
                ))
            }
            (
                CentreEstimate::SurfacesPlusRadius {
                    radius_m,
                    refinements: 0,
                    ..
                },
                None,
            ) => {
                let depth = self.geometry.lead_m + radius_m;
                found(surfaces_plus_radius(p1.point, v1, p2.point, v2, depth))
            }
            (CentreEstimate::SurfacesPlusRadius { .. }, None) => State::Refining {
                index,
                p1,
                p2,
                along: p1.point,
                across: p2.point,
                step: 0,
            },
        }
    }

    /// The orthogonal sweep found nothing: p1 is discarded.
    fn without_p2(&mut self, index: usize) {
        match self.without_second_contact {
            WithoutSecondContact::RepeatLine { max_repeats } if self.repeats < max_repeats => {
                self.repeats += 1;
                self.state = State::Line { index };
            }
            _ => self.next_line(index),
        }
    }

    /// The found object was dealt with; search on (the baseline clears the whole table): the
    /// same line again, since another object may stand on it, up to `max_finds_per_line`.
    pub fn resume_after_clearing(&mut self, max_finds_per_line: usize) {
        if let State::Found { index, .. } = self.state {
            self.finds += 1;
            self.repeats = 0;
            if self.finds < max_finds_per_line {
                self.state = State::Line { index };
            } else {
                self.next_line(index);
            }
        }
    }
}

/// How a try to put the probe down at a sweep's start went.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Placement {
    /// Down at the probe height, nothing under it: the sweep can run.
    Clear,
    /// It came down on something.
    Landed,
    /// The arm cannot get there.
    Unreachable,
}

/// Why a line was given up before it ran.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Blocked {
    /// No start both reachable and clear: every reachable start lands on something.
    Landing,
    /// No start within reach leaves a sweep worth running.
    OutOfReach,
}

/// Where along its line a sweep starts. Tries move the start back (away from the line's
/// direction) after a landing and forward after an unreachable start; every offset is signed
/// along the line from its planned start, so the search ends: backwards at most
/// `max_landing_retreat_m` behind the first landing, forwards never onto or past the latest
/// landing, nor past the line's end.
#[derive(Debug, Clone, PartialEq)]
pub struct StartSearch {
    offset_m: f64,
    line_length_m: f64,
    first_landing_m: Option<f64>,
    latest_landing_m: Option<f64>,
    retreat_m: f64,
    max_retreat_m: f64,
    advance_m: f64,
    min_sweep_m: f64,
}

impl StartSearch {
    pub fn new(line_length_m: f64, config: &LocalizationConfig) -> Self {
        StartSearch {
            offset_m: 0.0,
            line_length_m,
            first_landing_m: None,
            latest_landing_m: None,
            retreat_m: config.landing_retreat_m,
            max_retreat_m: config.max_landing_retreat_m,
            advance_m: config.unreachable_start_step_m,
            min_sweep_m: config.min_sweep_length_m,
        }
    }

    /// The offset to try now.
    pub fn offset_m(&self) -> f64 {
        self.offset_m
    }

    /// After a try at `offset_m` that did not come down clear: how far to move the start
    /// along the line for the next try (negative: back), or why the line cannot be started.
    pub fn after(&mut self, placement: Placement) -> Result<f64, Blocked> {
        let at = self.offset_m;
        let step = match placement {
            Placement::Clear => return Ok(0.0),
            Placement::Landed => {
                let first = *self.first_landing_m.get_or_insert(at);
                self.latest_landing_m = Some(at);
                if at - self.retreat_m < first - self.max_retreat_m - 1e-9 {
                    return Err(Blocked::Landing);
                }
                -self.retreat_m
            }
            Placement::Unreachable => {
                let on = at + self.advance_m;
                if self
                    .latest_landing_m
                    .is_some_and(|landed| on >= landed - 1e-9)
                {
                    return Err(Blocked::Landing);
                }
                if on > self.line_length_m - self.min_sweep_m {
                    return Err(Blocked::OutOfReach);
                }
                self.advance_m
            }
        };
        self.offset_m += step;
        Ok(step)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::presets::{map, paper, tuned};

    fn area() -> OrientedRect {
        OrientedRect {
            centre: Point2::new(0.0, 0.6),
            rear: Vector2::y(),
            half_length_m: 0.2,
            half_width_m: 0.1,
        }
    }

    fn geometry() -> SweepGeometry {
        SweepGeometry {
            step_m: 0.08,
            lead_m: 0.1,
            clearance_m: 0.02,
            orthogonal_depth_m: 0.14,
        }
    }

    /// Runs the planner with `outcomes` as the sweeps' contacts, in order; the roles it asked
    /// for and how it ended.
    fn drive(planner: &mut Algorithm1, outcomes: &[Option<Point2<f64>>]) -> (Vec<SweepRole>, Next) {
        let mut roles = Vec::new();
        for outcome in outcomes {
            match planner.next() {
                Next::Sweep { role, .. } => {
                    roles.push(role);
                    planner.report(outcome.map_or(SweepOutcome::Clear, SweepOutcome::Touched));
                }
                done => return (roles, done),
            }
        }
        (roles, planner.next())
    }

    #[test]
    fn an_empty_area_is_swept_line_by_line_from_left_to_right_then_exhausted() {
        let mut planner = Algorithm1::new(area(), geometry(), &paper().localization);
        let mut starts = Vec::new();
        while let Next::Sweep { role, sweep } = planner.next() {
            assert_eq!(
                role,
                SweepRole::Line {
                    index: starts.len()
                }
            );
            assert!(
                (sweep.direction() + Vector2::y()).norm() < 1e-12,
                "towards the base"
            );
            starts.push(sweep.start.x);
            planner.report(SweepOutcome::Clear);
        }
        assert_eq!(planner.next(), Next::Exhausted);
        // Across 0.2 m at 0.08 m: x = −0.1, −0.02, 0.06 (left is −x facing +y).
        assert_eq!(starts.len(), 3);
        assert!((starts[0] + 0.1).abs() < 1e-12 && (starts[2] - 0.06).abs() < 1e-12);
    }

    #[test]
    fn the_paper_sweeps_across_after_p1_and_intersects_the_rays() {
        let mut planner = Algorithm1::new(area(), geometry(), &paper().localization);
        planner.report(SweepOutcome::Clear);
        let p1 = Point2::new(-0.02, 0.72);
        planner.report(SweepOutcome::Touched(p1));
        let Next::Sweep { role, sweep } = planner.next() else {
            panic!("the orthogonal sweep")
        };
        assert_eq!(role, SweepRole::Orthogonal);
        assert!(
            (sweep.direction() - Vector2::x()).norm() < 1e-12,
            "left to right"
        );
        // `orthogonal_depth_m` nearer the base than p1.
        assert!((sweep.start.y - (0.72 - 0.14)).abs() < 1e-12);
        let p2 = Point2::new(-0.09, 0.58);
        planner.report(SweepOutcome::Touched(p2));
        let Next::Found(found) = planner.next() else {
            panic!("two contacts")
        };
        assert_eq!(found.p1.point, p1);
        assert_eq!(found.p2.point, p2);
        assert!(
            (found.centre - Point2::new(-0.02, 0.58)).norm() < 1e-12,
            "r1 ∩ r2"
        );
    }

    #[test]
    fn without_p2_the_paper_repeats_the_same_line_and_tuned_goes_on() {
        let p1 = Some(Point2::new(0.06, 0.7));
        let mut planner = Algorithm1::new(area(), geometry(), &paper().localization);
        let (roles, _) = drive(&mut planner, &[None, p1, None, p1, None, p1, None, None]);
        let (line, orth) = (|index| SweepRole::Line { index }, SweepRole::Orthogonal);
        // max_repeats = 2: the line runs three times with its p1 discarded, then the next.
        assert_eq!(
            roles,
            [
                line(0),
                line(1),
                orth,
                line(1),
                orth,
                line(1),
                orth,
                line(2)
            ]
        );
        let mut planner = Algorithm1::new(area(), geometry(), &tuned().localization);
        let (roles, _) = drive(&mut planner, &[p1, None, None, None, None]);
        assert_eq!(
            roles,
            [
                line(0),
                SweepRole::SpanCheck { index: 1 },
                orth,
                line(1),
                line(2)
            ]
        );
        assert_eq!(planner.next(), Next::Exhausted);
    }

    #[test]
    fn tuned_fits_two_lines_or_refines_a_single_touch() {
        let mut planner = Algorithm1::new(area(), geometry(), &tuned().localization);
        // Both lines touch a can of radius 4 cm at (−0.06, 0.6): the circle through the two
        // finger fronts, and the head-on contact across.
        let front = |x: f64| Point2::new(x, 0.6 + (0.04f64.powi(2) - (x + 0.06).powi(2)).sqrt());
        let lead = Vector2::new(0.0, 0.1);
        let (roles, _) = drive(
            &mut planner,
            &[
                Some(front(-0.1 + 0.01) + lead),
                Some(front(-0.02 - 0.01) + lead),
            ],
        );
        assert_eq!(roles.len(), 2);
        let Next::Sweep { role, sweep } = planner.next() else {
            panic!()
        };
        assert_eq!(role, SweepRole::Orthogonal);
        assert!(
            (sweep.start.y - 0.6).abs() < 1e-9,
            "through the fitted centre: {sweep:?}"
        );
        planner.report(SweepOutcome::Touched(Point2::new(-0.06 - 0.04 - 0.1, 0.6)));
        let Next::Found(found) = planner.next() else {
            panic!()
        };
        assert!(
            (found.centre - Point2::new(-0.06, 0.6)).norm() < 1e-9,
            "{found:?}"
        );

        // One line only: a refinement along v1 through the estimate, then done.
        let mut planner = Algorithm1::new(area(), geometry(), &tuned().localization);
        let (roles, _) = drive(
            &mut planner,
            &[
                Some(Point2::new(-0.1, 0.74)),
                None,
                Some(Point2::new(-0.24, 0.6)),
            ],
        );
        assert_eq!(roles[2], SweepRole::Orthogonal);
        let Next::Sweep { role, sweep } = planner.next() else {
            panic!()
        };
        assert_eq!(role, SweepRole::Refinement { step: 0 });
        assert!(
            (sweep.direction() + Vector2::y()).norm() < 1e-12,
            "along v1"
        );
        planner.report(SweepOutcome::Touched(Point2::new(-0.1, 0.75)));
        assert!(matches!(planner.next(), Next::Found(_)));
    }

    #[test]
    fn the_map_s_span_check_starts_the_diameter_and_the_clearance_before_the_first_contact() {
        let span_check_start = |config: &LocalizationConfig, p1_y: f64| {
            let mut planner = Algorithm1::new(area(), geometry(), config);
            planner.report(SweepOutcome::Touched(Point2::new(-0.1, p1_y)));
            match planner.next() {
                Next::Sweep {
                    role: SweepRole::SpanCheck { index: 1 },
                    sweep,
                } => sweep.start,
                other => panic!("the span check: {other:?}"),
            }
        };
        // Lines run towards the base from y = 0.6 + 0.2 + 0.1 + 0.02 = 0.92; the circle's 4 cm
        // radius and the 2 cm clearance put the start 10 cm before p1.
        let map = map().localization;
        let start = span_check_start(&map, 0.65);
        assert!((start - Point2::new(-0.02, 0.75)).norm() < 1e-9, "{start}");
        // Never before the line's own start, which is where every line starts in `tuned`.
        let line_start = Point2::new(-0.02, 0.92);
        assert!((span_check_start(&map, 0.85) - line_start).norm() < 1e-9);
        let tuned = tuned().localization;
        assert!((span_check_start(&tuned, 0.65) - line_start).norm() < 1e-9);
    }

    #[test]
    fn the_map_fits_no_circle_through_two_lines_that_touched_two_objects() {
        // Line 0 meets a block's face at y = 0.64, line 1 a bottle 20 cm further out.
        let lead = Vector2::new(0.0, 0.1);
        let touches = [
            Some(Point2::new(-0.1, 0.64) + lead),
            Some(Point2::new(-0.02, 0.84) + lead),
        ];
        let orthogonal_start_y = |config: &LocalizationConfig| {
            let mut planner = Algorithm1::new(area(), geometry(), config);
            let (roles, _) = drive(&mut planner, &touches);
            assert_eq!(roles[1], SweepRole::SpanCheck { index: 1 });
            match planner.next() {
                Next::Sweep {
                    role: SweepRole::Orthogonal,
                    sweep,
                } => sweep.start.y,
                other => panic!("the orthogonal sweep: {other:?}"),
            }
        };
        // `orthogonal_depth_m` nearer the base than p1's tool centre: across the block.
        let map_y = orthogonal_start_y(&map().localization);
        assert!((map_y - (0.74 - 0.14)).abs() < 1e-9, "{map_y}");
        // `tuned` fits the circle anyway, and crosses between the two.
        let tuned_y = orthogonal_start_y(&tuned().localization);
        assert!(tuned_y > 0.7, "{tuned_y}");
    }

    #[test]
    fn an_orthogonal_sweep_out_of_reach_leaves_the_lines_to_place_the_object_for_the_map_only() {
        // Both lines touch a can of radius 4 cm at (−0.06, 0.6); the line across its middle
        // cannot be driven.
        let front = |x: f64| Point2::new(x, 0.6 + (0.04f64.powi(2) - (x + 0.06).powi(2)).sqrt());
        let lead = Vector2::new(0.0, 0.1);
        let (first, second) = (front(-0.09) + lead, front(-0.03) + lead);
        let touches = [Some(first), Some(second)];
        let out_of_reach = SweepOutcome::Blocked(Blocked::OutOfReach);

        let mut planner = Algorithm1::new(area(), geometry(), &map().localization);
        drive(&mut planner, &touches);
        planner.report(out_of_reach);
        let Next::Found(found) = planner.next() else {
            panic!("the span's circle: {:?}", planner.next())
        };
        assert!(
            (found.centre - Point2::new(-0.06, 0.6)).norm() < 1e-9,
            "{found:?}"
        );
        assert_eq!(found.p2.point, second);
        assert!(
            (found.p2.direction + Vector2::y()).norm() < 1e-12,
            "the grasp comes along the lines, the way the probe reached"
        );

        // One line touched: its front plus the radius.
        let mut planner = Algorithm1::new(area(), geometry(), &map().localization);
        drive(&mut planner, &[Some(first), None]);
        planner.report(out_of_reach);
        let Next::Found(found) = planner.next() else {
            panic!("the line's front: {:?}", planner.next())
        };
        assert!(
            (found.centre - (first - Vector2::new(0.0, 0.1 + 0.04))).norm() < 1e-9,
            "{found:?}"
        );

        // Nothing found across is not out of reach: the map discards p1 as before.
        let mut planner = Algorithm1::new(area(), geometry(), &map().localization);
        drive(&mut planner, &touches);
        planner.report(SweepOutcome::Clear);
        assert!(!matches!(planner.next(), Next::Found(_)));

        // `tuned` keeps the paper's one case.
        let mut planner = Algorithm1::new(area(), geometry(), &tuned().localization);
        drive(&mut planner, &touches);
        planner.report(out_of_reach);
        assert!(!matches!(planner.next(), Next::Found(_)));
    }

    #[test]
    fn after_clearing_the_same_line_runs_again_up_to_the_finds_per_line() {
        let p = Some(Point2::new(-0.1, 0.7));
        let mut planner = Algorithm1::new(area(), geometry(), &paper().localization);
        for _ in 0..2 {
            drive(&mut planner, &[p, p]);
            assert!(matches!(planner.next(), Next::Found(_)));
            planner.resume_after_clearing(2);
        }
        // Twice found on line 0: line 1 is next.
        assert!(matches!(
            planner.next(),
            Next::Sweep {
                role: SweepRole::Line { index: 1 },
                ..
            }
        ));
    }

    #[test]
    fn a_start_search_always_ends_within_its_budgets() {
        let config = tuned().localization;
        // Every sequence of landings and unreachable starts over a 1 m line.
        for pattern in 0u32..(1 << 16) {
            let mut search = StartSearch::new(1.0, &config);
            let mut tries = 0;
            let ended = (0..200).any(|k| {
                tries += 1;
                let placement = if pattern >> (k % 16) & 1 == 1 {
                    Placement::Landed
                } else {
                    Placement::Unreachable
                };
                let outcome = search.after(placement);
                let offset = search.offset_m();
                assert!(
                    offset >= -config.max_landing_retreat_m - 1e-9,
                    "{pattern:b}"
                );
                outcome.is_err()
            });
            assert!(
                ended,
                "pattern {pattern:b} still searching after {tries} tries"
            );
        }
        // A landing at the start backs off three times, then gives up.
        let mut search = StartSearch::new(1.0, &config);
        let offsets: Vec<_> = (0..4).map(|_| search.after(Placement::Landed)).collect();
        assert_eq!(offsets[..3], [Ok(-0.05); 3]);
        assert_eq!(offsets[3], Err(Blocked::Landing));
        assert!((search.offset_m() + 0.15).abs() < 1e-12);
        // Unreachable all along: out of reach before the line gets too short.
        let mut search = StartSearch::new(0.3, &config);
        let last = (0..100)
            .map(|_| search.after(Placement::Unreachable))
            .find(|r| r.is_err());
        assert_eq!(last, Some(Err(Blocked::OutOfReach)));
        assert!(search.offset_m() <= 0.3 - config.min_sweep_length_m);
    }
}

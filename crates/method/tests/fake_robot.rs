//! Algorithm 1's control flow and the grasp retries on a scripted fake robot: the real arm
//! kinematics and planning, fixed cylinders for objects, no physics — milliseconds per run.

use nalgebra::{Point2, Point3, Vector2};

use blindgrasp_hardware::fake::{FakeObject, FakeRobot};
use blindgrasp_method::algorithm1::SweepRole;
use blindgrasp_method::config::{GraspHeight, ProbeHeight, ScanPattern, Search};
use blindgrasp_method::geometry::{GraspPose, OrientedRect};
use blindgrasp_method::{Event, Method, RunEnd, TimedEvent};
use blindgrasp_model::workcell::Workcell;

fn can(x: f64, y: f64, radius_m: f64) -> FakeObject {
    FakeObject::cylinder(Point2::new(x, y), radius_m, 0.25, 0.45)
}

/// Records every event.
#[derive(Default)]
struct Events(Vec<TimedEvent>);

impl<R> blindgrasp_method::Observer<R> for Events {
    fn on_event(&mut self, _: &R, event: &TimedEvent) {
        self.0.push(event.clone());
    }
}

fn run(method: &Method, objects: Vec<FakeObject>) -> (FakeRobot, Vec<Event>, RunEnd) {
    run_scripted(method, objects, |_| {})
}

/// `run`, the fake told first what is to go wrong (`script`).
fn run_scripted(
    method: &Method,
    objects: Vec<FakeObject>,
    script: impl FnOnce(&mut FakeRobot),
) -> (FakeRobot, Vec<Event>, RunEnd) {
    let mut robot = FakeRobot::new(Workcell::default(), objects, 3600.0);
    script(&mut robot);
    let mut events = Events::default();
    let log = blindgrasp_method::run(&mut robot, &method.config, &mut events);
    (
        robot,
        events.0.into_iter().map(|e| e.event).collect(),
        log.end,
    )
}

/// `name`'s Algorithm 1 run directly over `area` (a whole-table search of that area), with
/// fixed probe and grasp heights. Objects are assumed only 5 cm tall, so that just the fingers
/// face them and the paper's lines run 25 mm apart.
fn over_area(name: &str, area: OrientedRect) -> Method {
    let mut method = Method::named(name).unwrap();
    method.config.search = Search::WholeTable {
        area,
        max_finds_per_line: 1,
        min_object_height_m: 0.05,
    };
    method.config.scan = None;
    method.config.localization.probe_height = ProbeHeight::Fixed { height_m: 0.04 };
    method.config.grasp.height = GraspHeight::Fixed { height_m: 0.10 };
    method.validate(&Workcell::default()).unwrap();
    method
}

#[test]
fn a_motion_longer_than_the_time_left_ends_at_the_time_limit() {
    use blindgrasp_hardware::{HardwareError, LinearMoveSettings, Robot, StopWhen};
    use nalgebra::Point3;
    // The fake walks a watched motion sample by sample: a crawl that outlasts the run must end
    // at its time limit, not after the whole walk (it took hours at 5e-324 m/s).
    let mut robot = FakeRobot::new(Workcell::default(), vec![], 10.0);
    let tcp = robot.tcp_pose().translation.vector;
    let crawl = LinearMoveSettings {
        speed_m_s: 1e-12,
        accel_m_s2: 1e-12,
    };
    let down = Point3::new(tcp.x, tcp.y, tcp.z - 0.1);
    let moved = robot.move_linear(down, crawl, StopWhen::force_above(5.0));
    assert!(
        matches!(moved, Err(HardwareError::TimeLimit { limit_s }) if limit_s == 10.0),
        "{moved:?}"
    );
}

fn area() -> OrientedRect {
    OrientedRect {
        centre: Point2::new(0.0, 0.6),
        rear: Vector2::y(),
        half_length_m: 0.12,
        half_width_m: 0.1,
    }
}

fn sweeps(events: &[Event]) -> Vec<(SweepRole, bool)> {
    events
        .iter()
        .filter_map(|e| match e {
            Event::Sweep { role, contact, .. } => Some((*role, contact.is_some())),
            _ => None,
        })
        .collect()
}

fn line(index: usize) -> SweepRole {
    SweepRole::Line { index }
}

fn first<T>(events: &[Event], pick: impl Fn(&Event) -> Option<T>) -> T {
    events.iter().find_map(pick).expect("the event happened")
}

#[test]
fn the_paper_method_finds_grasps_and_clears_a_can() {
    let (robot, events, end) = run(&Method::named("paper").unwrap(), vec![can(0.0, 0.6, 0.035)]);
    assert_eq!(end, RunEnd::Completed);
    assert_eq!(robot.cleared, [0]);
    let order: Vec<&str> = events
        .iter()
        .filter_map(|e| match e {
            Event::SkinTouch { .. } => Some("touch"),
            Event::Sweep {
                role: SweepRole::Orthogonal,
                contact: Some(_),
                ..
            } => Some("p2"),
            Event::CentreEstimate { .. } => Some("estimate"),
            Event::GraspAttempt { success: true, .. } => Some("grasp"),
            Event::Released => Some("release"),
            _ => None,
        })
        .collect();
    assert_eq!(order, ["touch", "p2", "estimate", "grasp", "release"]);
    // The paper probes and grasps at the touched pad's lowest point.
    let pad_lowest = first(&events, |e| match e {
        Event::SkinTouch { pad_lowest_m, .. } => Some(*pad_lowest_m),
        _ => None,
    });
    let grasp_height = first(&events, |e| match e {
        Event::CentreEstimate { grasp_height_m, .. } => Some(*grasp_height_m),
        _ => None,
    });
    assert_eq!(grasp_height, pad_lowest);
    assert!(
        robot
            .watched_lines()
            .iter()
            .any(|l| (l.to.z - pad_lowest).abs() < 1e-9)
    );
}

/// The probe's height and the line spacing under each reading of the paper's rules: the tool
/// centre or the fingertips at the pad's lowest point; the pad's lowest or highest point as
/// the objects' top.
#[test]
fn each_reading_of_the_papers_probe_rules_does_what_it_says() {
    use blindgrasp_method::config::{LineSpacing, PadPoint, ProbePoint};
    let probe = |reference, objects_top| {
        let mut method = Method::named("paper").unwrap();
        method.config.localization.probe_height = ProbeHeight::PadLowest { reference };
        method.config.localization.line_spacing = LineSpacing::ProbeWidth { objects_top };
        let (robot, events, _) = run(&method, vec![can(0.0, 0.6, 0.035)]);
        let (pad_lowest, pad_highest) = first(&events, |e| match e {
            Event::SkinTouch {
                pad_lowest_m,
                pad_highest_m,
                ..
            } => Some((*pad_lowest_m, *pad_highest_m)),
            _ => None,
        });
        assert!(
            pad_highest > pad_lowest + 0.05,
            "{pad_lowest} {pad_highest}"
        );
        let starts: Vec<Point2<f64>> = events
            .iter()
            .filter_map(|e| match e {
                Event::Sweep {
                    role: SweepRole::Line { .. } | SweepRole::SpanCheck { .. },
                    sweep,
                    ..
                } => Some(sweep.start),
                _ => None,
            })
            .collect();
        let spacing = (starts[1] - starts[0]).norm();
        let level: Vec<f64> = robot
            .watched_lines()
            .iter()
            .filter(|l| (l.from.z - l.to.z).abs() < 1e-9)
            .map(|l| l.to.z - pad_lowest)
            .collect();
        (level[0], spacing)
    };
    let finger_half = Workcell::default().gripper.finger_half_m.z;
    let (above, spacing) = probe(ProbePoint::ToolCentre, PadPoint::Lowest);
    assert!(above.abs() < 1e-9, "{above}");
    // At the pad's lowest point only a finger faces the objects: 25 mm.
    assert!((spacing - 0.025).abs() < 1e-9, "{spacing}");
    let (above, _) = probe(ProbePoint::Fingertips, PadPoint::Lowest);
    assert!((above - finger_half).abs() < 1e-9, "{above}");
    // Objects as tall as the pad's highest point face the gripper's 7 cm body too.
    let (_, spacing) = probe(ProbePoint::ToolCentre, PadPoint::Highest);
    assert!((spacing - 0.07).abs() < 1e-9, "{spacing}");
}

#[test]
fn lines_run_s1_to_g1_then_s2_to_g2_the_paper_spacing_apart() {
    let (robot, events, end) = run(&over_area("paper", area()), vec![]);
    assert_eq!(end, RunEnd::Completed);
    // 0.2 m across at the finger's 25 mm width: 9 lines, none touching.
    let expected: Vec<_> = (0..9).map(|i| (line(i), false)).collect();
    assert_eq!(sweeps(&events), expected);
    assert!(events.iter().any(|e| matches!(e, Event::NothingFound)));
    let level: Vec<_> = robot
        .watched_lines()
        .into_iter()
        .filter(|l| (l.from.z - l.to.z).abs() < 1e-6)
        .collect();
    assert_eq!(level.len(), 9);
    for (k, l) in level.iter().enumerate() {
        assert!(l.to.y < l.from.y, "towards the base");
        let x = -0.1 + 0.025 * k as f64;
        assert!((l.from.x - x).abs() < 1e-6, "line {k} at x {}", l.from.x);
    }
}

#[test]
fn p1_then_the_orthogonal_sweep_then_the_grasp_on_the_estimate() {
    let (robot, events, _) = run(&over_area("paper", area()), vec![can(0.0, 0.6, 0.03)]);
    let roles = sweeps(&events);
    let touch = roles.iter().position(|(_, touched)| *touched).unwrap();
    assert!(matches!(roles[touch].0, SweepRole::Line { .. }));
    assert_eq!(roles[touch + 1], (SweepRole::Orthogonal, true));
    assert_eq!(robot.cleared, [0]);
}

#[test]
fn without_p2_the_paper_sweeps_the_same_line_again_and_tuned_the_next() {
    // A rod 5 mm thick: the orthogonal line, a typical radius past p1, passes in front of it.
    let rod = || vec![can(-0.1, 0.6, 0.005)];
    let orth = (SweepRole::Orthogonal, false);
    let (_, events, _) = run(&over_area("paper", area()), rod());
    assert_eq!(
        sweeps(&events)[..7],
        [
            (line(0), true),
            orth,
            (line(0), true),
            orth,
            (line(0), true),
            orth,
            (line(1), false)
        ]
    );
    let (_, events, _) = run(&over_area("tuned", area()), rod());
    assert_eq!(
        sweeps(&events)[..4],
        [
            (line(0), true),
            (SweepRole::SpanCheck { index: 1 }, false),
            orth,
            (line(1), false)
        ]
    );
}

#[test]
fn every_grasp_offset_is_tried_in_order_before_giving_up() {
    // Wider than the open jaws: no grasp can hold it.
    let (robot, events, end) = run(&over_area("paper", area()), vec![can(0.0, 0.6, 0.08)]);
    assert_eq!(end, RunEnd::Completed);
    assert!(robot.cleared.is_empty());
    let grasp = Method::named("paper").unwrap().config.grasp;
    let offsets = grasp.offsets;
    let initial = first(&events, |e| match e {
        Event::CentreEstimate { centre, v2, .. } => Some(GraspPose {
            centre: *centre,
            approach: *v2,
        }),
        _ => None,
    });
    // Up to the first give-up (the baseline's search then goes on and meets it again).
    let gave_up = events
        .iter()
        .position(|e| matches!(e, Event::GaveUp))
        .unwrap();
    let tried: Vec<_> = events[..gave_up]
        .iter()
        .filter_map(|e| match e {
            Event::GraspAttempt { attempt, pose, .. }
            | Event::GraspUnreachable { attempt, pose } => Some((*attempt, *pose)),
            _ => None,
        })
        .collect();
    let expected: Vec<_> = offsets
        .iter()
        .enumerate()
        .map(|(k, o)| (k, o.seen_as(grasp.behind).apply(&initial)))
        .collect();
    assert_eq!(tried, expected);
    // The paper's "behind the center" runs on past it, away from the gripper.
    let behind = tried
        .iter()
        .find(|(k, _)| offsets[*k].behind_m > 0.0)
        .unwrap();
    let deeper = (behind.1.centre - initial.centre).dot(&initial.approach);
    assert!(deeper > 0.0, "{deeper}");
}

/// Found with this fake: a line whose start lay beyond reach and whose first reachable start
/// came down on an object made the old retreat (a distance from the line's start in either
/// direction) step back and forth between the two for the rest of the run (1566 motions, to
/// the time limit).
#[test]
fn a_line_that_cannot_start_clear_is_given_up_and_said_so() {
    use blindgrasp_model::gripper::{Rg6, tool_down};
    use blindgrasp_model::ur10e::Ur10e;
    let method = Method::named("tuned").unwrap();
    let travel_height_m = method.config.motion.travel_height_m;
    // The farthest y a tool-down pose at travel height reaches along x = 0.
    let flange_from_tcp = Rg6::default().flange_from_tcp();
    let reachable = |y: f64| {
        let tcp = blindgrasp_model::Pose::from_parts(
            nalgebra::Translation3::new(0.0, y, travel_height_m),
            tool_down(-Vector2::y()),
        );
        Ur10e::default()
            .inverse_nearest(&(tcp * flange_from_tcp.inverse()), &Ur10e::HOME)
            .is_ok()
    };
    let mut edge = 0.9;
    while reachable(edge + 0.01) {
        edge += 0.01;
    }
    // One line, starting 9 cm beyond reach (past the area by the finger's lead and the
    // clearance), with a can under its first reachable starts.
    let beyond_area_m = method.config.finger_lead_m(0.031) + 0.07;
    let method = over_area(
        "tuned",
        OrientedRect {
            centre: Point2::new(0.0, edge - 0.2),
            rear: Vector2::y(),
            half_length_m: 0.2 + 0.09 - beyond_area_m,
            half_width_m: 0.001,
        },
    );
    let (robot, events, end) = run(&method, vec![can(0.0, edge - 0.05, 0.04)]);
    assert_eq!(end, RunEnd::Completed, "{} motions", robot.log.len());
    assert!(
        events
            .iter()
            .any(|e| matches!(e, Event::SweepBlocked { .. })),
        "{events:?}"
    );
}

#[test]
fn a_pad_firing_over_nothing_is_searched_and_the_scan_goes_on() {
    let method = Method::named("paper").unwrap();
    let mut robot = FakeRobot::new(Workcell::default(), vec![], 3600.0);
    // The first watched motion (the way to the first scan pose) reads a spurious touch.
    robot.queue_skin_touch(6);
    let mut events = Events::default();
    let log = blindgrasp_method::run(&mut robot, &method.config, &mut events);
    assert_eq!(log.end, RunEnd::Completed);
    let events: Vec<Event> = events.0.into_iter().map(|e| e.event).collect();
    let touch = events
        .iter()
        .position(|e| matches!(e, Event::SkinTouch { pad: 6, .. }))
        .expect("the touch is searched");
    let nothing = events
        .iter()
        .position(|e| matches!(e, Event::NothingFound))
        .expect("and nothing is found");
    assert!(touch < nothing);
    assert!(
        !events
            .iter()
            .any(|e| matches!(e, Event::GraspAttempt { .. }))
    );
    // Every descent of the scan still runs.
    let scan = method.config.scan.as_ref().unwrap();
    let ScanPattern::Descents { pan_step_rad, .. } = scan.pattern else {
        panic!("the paper's descents");
    };
    let steps = ((scan.pan_end_rad - scan.pan_start_rad) / pan_step_rad).floor() as usize + 1;
    let descents = events
        .iter()
        .filter(|e| matches!(e, Event::Descent { .. }))
        .count();
    assert_eq!(descents, steps);
}

/// Each motion of the lowered arm, in degrees: from, to, touched. A pan runs as moves at
/// speeds that follow the table (`scan::pan_moves`), each its own event; one motion is the
/// events that follow each other, each from where the last, untouched, ended, the same way.
fn pans(events: &[Event]) -> Vec<(f64, f64, bool)> {
    let mut motions: Vec<(f64, f64, bool)> = Vec::new();
    let mut previous_was_pan = false;
    for event in events {
        let Event::Pan {
            from_rad,
            to_rad,
            touched,
            ..
        } = *event
        else {
            previous_was_pan = false;
            continue;
        };
        let (from, to) = (from_rad.to_degrees(), to_rad.to_degrees());
        match motions.last_mut() {
            Some(last)
                if previous_was_pan
                    && !last.2
                    && (last.1 - from).abs() < 1e-9
                    && (last.1 - last.0) * (to - from) > 0.0 =>
            {
                (last.1, last.2) = (to, touched);
            }
            _ => motions.push((from, to, touched)),
        }
        previous_was_pan = true;
    }
    motions
}

/// The map method's pan range, degrees.
fn pan_range() -> (f64, f64) {
    let scan = Method::named("map").unwrap().config.scan.unwrap();
    (
        scan.pan_start_rad.to_degrees(),
        scan.pan_end_rad.to_degrees(),
    )
}

#[test]
fn the_map_method_scans_an_empty_table_in_one_pan_without_descending() {
    let (_, events, end) = run(&Method::named("map").unwrap(), vec![]);
    assert_eq!(end, RunEnd::Completed);
    let pans = pans(&events);
    assert_eq!(pans.len(), 1, "{pans:?}");
    let (from, to, touched) = pans[0];
    let (start, end) = pan_range();
    assert!((from - start).abs() < 1e-9 && (to - end).abs() < 1e-6 && !touched);
    assert!(!events.iter().any(|e| matches!(e, Event::Descent { .. })));
}

#[test]
fn a_pan_that_meets_a_can_stops_searches_beside_the_pad_and_clears_it() {
    let can = can(0.0, 0.6, 0.035);
    let (robot, events, end) = run(&Method::named("map").unwrap(), vec![can]);
    assert_eq!(end, RunEnd::Completed);
    assert_eq!(robot.cleared, [0]);
    let pans = pans(&events);
    // The first pan stopped on the can, short of the pan pointing at it.
    let (_, stopped, touched) = pans[0];
    assert!(touched && stopped < 90.0, "{pans:?}");
    // The area searched lies beside the pad, and holds the can.
    let area = first(&events, |e| match e {
        Event::SkinTouch { area, .. } => Some(*area),
        _ => None,
    });
    assert!(area.contains(can.centre), "{area:?}");
    // The pan went on where it stopped, and with a single object handled cleanly, no
    // second pass runs.
    assert_eq!(pans.len(), 2, "{pans:?}");
    let (start, end) = pan_range();
    assert!(pans[1].0 < stopped && (pans[1].1 - end).abs() < 1e-6 && !pans[1].2);
    assert!(pans[0].0 == start);
}

#[test]
fn after_a_pass_that_touched_two_objects_a_second_pass_runs_the_other_way() {
    let cans = vec![can(0.2, 0.7, 0.035), can(-0.2, 0.7, 0.035)];
    let (robot, events, end) = run(&Method::named("map").unwrap(), cans);
    assert_eq!(end, RunEnd::Completed);
    assert_eq!(robot.cleared.len(), 2);
    let pans = pans(&events);
    let (from, to, touched) = *pans.last().unwrap();
    let (start, end) = pan_range();
    assert!(
        (from - end).abs() < 1e-6 && (to - start).abs() < 1e-6 && !touched,
        "{pans:?}"
    );
}

#[test]
fn a_grasp_that_did_not_hold_leads_to_a_fresh_localization_for_the_map_method_only() {
    let after_a_miss = |name: &str| {
        let method = Method::named(name).unwrap();
        let (robot, events, end) = run_scripted(
            &method,
            vec![can(0.0, 0.6, 0.035)],
            FakeRobot::queue_grasp_miss,
        );
        assert_eq!(end, RunEnd::Completed);
        assert_eq!(robot.cleared, [0], "{name}");
        let story: Vec<String> = events
            .iter()
            .filter_map(|e| match e {
                Event::CentreEstimate { .. } => Some("estimate".to_string()),
                Event::GraspAttempt {
                    attempt, success, ..
                } => Some(format!("grasp {attempt} {success}")),
                _ => None,
            })
            .collect();
        story
    };
    // The paper's list goes on from the first estimate; ours probes the object again and
    // starts the list over at the new estimate.
    assert_eq!(
        after_a_miss("tuned"),
        ["estimate", "grasp 0 false", "grasp 1 true"]
    );
    assert_eq!(
        after_a_miss("map"),
        ["estimate", "grasp 0 false", "estimate", "grasp 0 true"]
    );
}

/// The grasps driven on one can (where every turn of the approach is reachable), as (width in
/// mm, the approach's turn from the first in degrees), the fake reporting `widths_m` for its
/// first closings.
fn grasps_after_widths(name: &str, widths_m: &[f64]) -> Vec<(i64, i64)> {
    let (robot, events, end) = run_scripted(
        &Method::named(name).unwrap(),
        vec![can(0.0, 0.75, 0.035)],
        |robot| robot.queue_grasp_widths(widths_m),
    );
    assert_eq!(end, RunEnd::Completed);
    assert_eq!(robot.cleared, [0], "{name}");
    let approaches: Vec<(f64, Vector2<f64>)> = events
        .iter()
        .filter_map(|e| match e {
            Event::GraspAttempt { pose, width_m, .. } => Some((*width_m, pose.approach)),
            _ => None,
        })
        .collect();
    let first = approaches[0].1;
    approaches
        .iter()
        .map(|(width_m, approach)| {
            let turn = first.perp(approach).atan2(first.dot(approach));
            (
                (width_m * 1e3).round() as i64,
                turn.to_degrees().round() as i64,
            )
        })
        .collect()
}

#[test]
fn a_grasp_wider_than_a_face_is_tried_turned_and_the_narrowest_is_carried() {
    // Ours: too wide, turned 30° one way: narrow enough, carried.
    assert_eq!(
        grasps_after_widths("map", &[0.11, 0.08]),
        [(110, 0), (80, 30)]
    );
    // Both turns too wide: the narrower of them is the last, and it is carried.
    assert_eq!(
        grasps_after_widths("map", &[0.11, 0.115, 0.105]),
        [(110, 0), (115, 30), (105, -30)]
    );
    // The first was the narrowest: it is closed on again.
    assert_eq!(
        grasps_after_widths("map", &[0.10, 0.115, 0.12]),
        [(100, 0), (115, 30), (120, -30), (70, 0)]
    );
    // A width below the rule's is carried at once; the paper's rule carries any width.
    assert_eq!(grasps_after_widths("map", &[0.095]), [(95, 0)]);
    assert_eq!(grasps_after_widths("tuned", &[0.11]), [(110, 0)]);
}

#[test]
fn a_lifted_grasp_that_weighs_nothing_is_found_out_and_the_object_probed_again() {
    let after_a_slip = |name: &str| {
        let method = Method::named(name).unwrap();
        let (robot, events, end) = run_scripted(
            &method,
            vec![can(0.0, 0.6, 0.035)],
            FakeRobot::queue_grasp_slip,
        );
        assert_eq!(end, RunEnd::Completed);
        let story: Vec<String> = events
            .iter()
            .filter_map(|e| match e {
                Event::CentreEstimate { .. } => Some("estimate".to_string()),
                Event::GraspAttempt { success, .. } => Some(format!("grasp {success}")),
                Event::Weighed { load_n, held, .. } => Some(format!("weighed {load_n:.1} {held}")),
                Event::Released => Some("released".to_string()),
                _ => None,
            })
            .collect();
        (story, robot.cleared)
    };
    // The paper trusts the close and lets go of nothing over the basket; ours feels no
    // weight after the lift, probes the can again and clears it (4.4 N: 450 g).
    let (tuned, _) = after_a_slip("tuned");
    assert_eq!(tuned[..3], ["estimate", "grasp true", "released"]);
    let (map, cleared) = after_a_slip("map");
    assert_eq!(
        map,
        [
            "estimate",
            "grasp true",
            "weighed 0.0 false",
            "estimate",
            "grasp true",
            "weighed 4.4 true",
            "released"
        ]
    );
    assert_eq!(cleared, [0]);
}

#[test]
fn a_can_knocked_over_by_its_grasp_is_found_lying_and_grasped_from_above() {
    use blindgrasp_method::config::GraspFrom;
    let after_a_topple = |method: &Method| {
        let (robot, events, end) =
            run_scripted(method, vec![can(0.0, 0.6, 0.035)], FakeRobot::queue_topple);
        assert_eq!(end, RunEnd::Completed);
        let tops: Vec<(Option<f64>, bool)> = events
            .iter()
            .filter_map(|e| match *e {
                Event::ObjectTop { top_m, lying, .. } => Some((top_m, lying)),
                _ => None,
            })
            .collect();
        let gave_up = events.iter().filter(|e| matches!(e, Event::GaveUp)).count();
        (tops, gave_up, robot.cleared)
    };
    // Ours finds the standing can's top first (25 cm: grasped from the side), probes the
    // lying can again, gives up on its lateral grasps once (its top is below every one), finds
    // its top at 7.5 cm from above, and grasps it from there.
    let map = Method::named("map").unwrap();
    let (tops, gave_up, cleared) = after_a_topple(&map);
    let [(Some(standing_m), false), (Some(top_m), true)] = tops[..] else {
        panic!("{tops:?}");
    };
    assert!((standing_m - 0.25).abs() < 0.01, "{standing_m}");
    assert!((top_m - 0.075).abs() < 0.01, "{top_m}");
    assert_eq!((gave_up, cleared), (1, vec![0]));
    // Grasping from the side only, it says the can lies there and leaves it.
    let mut side_only = map.clone();
    side_only.config.grasp.from = GraspFrom::Side;
    let (tops, _, cleared) = after_a_topple(&side_only);
    assert_eq!((tops.len(), cleared), (1, vec![]));
    // The paper's method moves on without looking.
    let tuned = Method::named("tuned").unwrap();
    assert_eq!(after_a_topple(&tuned).0, []);
}

#[test]
fn the_map_method_approaches_from_the_side_its_pan_has_swept() {
    let first_approach = |name: &str| {
        let (_, events, _) = run(&Method::named(name).unwrap(), vec![can(0.0, 0.6, 0.035)]);
        first(&events, |e| match e {
            Event::GraspAttempt { pose, .. } => Some(pose.approach),
            _ => None,
        })
    };
    // v2 runs left to right: the paper's approach comes from the left, where the pan, which
    // stopped at the can coming from the right, has not been.
    assert!(first_approach("tuned").x > 0.5);
    assert!(first_approach("map").x < -0.5);
}

#[test]
fn the_map_methods_joint_moves_keep_the_gripper_above_the_tallest_object() {
    use blindgrasp_hardware::fake::FakeMotion;
    use blindgrasp_method::config::TravelRoute;
    use blindgrasp_model::clearance::lowest_gripper_over_table_along;
    use blindgrasp_model::trajectory::Trajectory;
    // The lowest the gripper came over the table in any joint move between two poses at the
    // travel height or above (the scan's moves keep the stretched arm low on purpose).
    let lowest = |method: &Method| {
        let (robot, _, _) = run(method, vec![can(-0.26, 0.5, 0.035)]);
        let workcell = Workcell::default();
        let motion = &method.config.motion;
        let opening_m = workcell.gripper.max_opening_m / 2.0;
        let tcp_z = |q: &blindgrasp_model::Joints| {
            (workcell.arm.flange_pose(q) * workcell.gripper.flange_from_tcp())
                .translation
                .z
        };
        let high = |q: &blindgrasp_model::Joints| tcp_z(q) >= motion.travel_height_m - 1e-3;
        robot
            .log
            .iter()
            .filter_map(|m| match m {
                FakeMotion::Joints { from, to, .. } if high(from) && high(to) => {
                    Trajectory::joint_move(&workcell.arm, *from, *to, motion.travel).ok()
                }
                _ => None,
            })
            .filter(|path| path.duration() > 0.0)
            .filter_map(|path| lowest_gripper_over_table_along(&workcell, &path, opening_m, 0.01))
            .fold(f64::INFINITY, f64::min)
    };
    let mut map = Method::named("map").unwrap();
    let TravelRoute::AboveObjects { clear_height_m, .. } = map.config.motion.travel_route else {
        panic!("map goes above the objects");
    };
    let above = lowest(&map);
    assert!(above >= clear_height_m, "{above} m");
    // The same moves direct, turning the tool between a sweep and a grasp, dip under it (the
    // way back over known ground needs the route's clear height: home it goes).
    map.config.motion.travel_route = TravelRoute::Direct;
    map.config.scan.as_mut().unwrap().way_back = blindgrasp_method::config::WayBack::ViaHome;
    let direct = lowest(&map);
    assert!(direct < clear_height_m, "{direct} m");
}

/// Whether a joint move stopped on a touch and the next motion climbed straight up 20 cm.
fn climbed_after_a_stop(log: &[blindgrasp_hardware::fake::FakeMotion]) -> bool {
    use blindgrasp_hardware::fake::FakeMotion;
    log.windows(2).any(|pair| match pair {
        [
            FakeMotion::Joints {
                touched_pad: Some(_),
                ..
            },
            FakeMotion::Linear { from, to, .. },
        ] => (to.z - from.z - 0.20).abs() < 1e-6 && (to.xy() - from.xy()).norm() < 1e-6,
        _ => false,
    })
}

#[test]
fn a_travel_that_touches_stops_climbs_and_goes_on_and_the_table_is_looked_at_again() {
    use blindgrasp_method::events::FreeMove;
    let method = Method::named("map").unwrap();
    // A spurious touch on each skin-watched joint move in turn, until one falls in a travel
    // the arm can climb out of (the stretched arm's way home after the pan cannot).
    let stopped_travel = (0..12).find_map(|moves_between| {
        let mut robot = FakeRobot::new(Workcell::default(), vec![can(0.0, 0.6, 0.035)], 3600.0);
        robot.queue_skin_touch_after(moves_between, 4);
        let mut events = Events::default();
        let log = blindgrasp_method::run(&mut robot, &method.config, &mut events);
        let events: Vec<Event> = events.0.into_iter().map(|e| e.event).collect();
        climbed_after_a_stop(&robot.log).then_some((robot, events, log.end))
    });
    let (robot, events, end) = stopped_travel.expect("a travel watched the skin and climbed");
    assert!(events.iter().any(|e| matches!(
        e,
        Event::FreeMoveStopped {
            motion: FreeMove::Travel,
            ..
        }
    )));
    assert_eq!(end, RunEnd::Completed);
    assert_eq!(robot.cleared, [0]);
    // One touch and one object make one pass (stopped at the can, then on to its end); the
    // unexplained touch makes a second, the other way.
    let pans = pans(&events);
    assert_eq!(pans.len(), 3, "{pans:?}");
    assert!(pans[2].1 < pans[2].0, "{pans:?}");

    // The same touches on tuned's travels are not seen: they watch nothing.
    let tuned = Method::named("tuned").unwrap();
    for moves_between in 0..12 {
        let mut robot = FakeRobot::new(Workcell::default(), vec![can(0.0, 0.6, 0.035)], 3600.0);
        robot.queue_skin_touch_after(moves_between, 4);
        blindgrasp_method::run(&mut robot, &tuned.config, &mut ());
        assert!(!climbed_after_a_stop(&robot.log));
    }
}

#[test]
fn the_map_s_pan_turns_faster_past_the_table_s_edges_and_sweeps_the_same_range() {
    use blindgrasp_hardware::Robot;
    use blindgrasp_method::config::PanSpeed;
    let map = Method::named("map").unwrap();
    let mut constant = map.clone();
    let scan = constant.config.scan.as_mut().unwrap();
    let ScanPattern::Pan {
        speed_over_table, ..
    } = &mut scan.pattern
    else {
        panic!("map pans");
    };
    assert!(matches!(speed_over_table, PanSpeed::FollowTable { .. }));
    *speed_over_table = PanSpeed::Constant;
    let (following, following_events, _) = run(&map, vec![]);
    let (steady, steady_events, _) = run(&constant, vec![]);
    assert_eq!(pans(&following_events), pans(&steady_events));
    let saved_s = steady.time_s() - following.time_s();
    assert!(saved_s > 2.0, "{saved_s} s saved");
}

/// The carried can's grasp and release: the tool's height where the fingers closed on it,
/// where they opened again, and where the tool went next if it went straight.
fn grasp_and_release(method: &Method) -> (f64, Point3<f64>, Option<Point3<f64>>) {
    use blindgrasp_hardware::fake::FakeMotion;
    let (robot, _, end) = run(method, vec![can(0.0, 0.6, 0.035)]);
    assert_eq!((end, robot.cleared.clone()), (RunEnd::Completed, vec![0]));
    let workcell = Workcell::default();
    let tcp_at = |q| {
        let tcp = workcell.arm.flange_pose(q) * workcell.gripper.flange_from_tcp();
        Point3::from(tcp.translation.vector)
    };
    let (mut tool_at, mut grasped_z) = (None, None);
    for (i, motion) in robot.log.iter().enumerate() {
        match motion {
            FakeMotion::Linear { to, contact, .. } => tool_at = Some(contact.unwrap_or(*to)),
            FakeMotion::Joints { to, .. } => tool_at = Some(tcp_at(to)),
            FakeMotion::Gripper {
                closed: true,
                held: Some(_),
            } => grasped_z = tool_at.map(|p: Point3<f64>| p.z),
            FakeMotion::Gripper { closed: false, .. } if grasped_z.is_some() => {
                let then = match robot.log.get(i + 1) {
                    Some(FakeMotion::Linear { to, .. }) => Some(*to),
                    _ => None,
                };
                return (grasped_z.unwrap(), tool_at.unwrap(), then);
            }
            _ => {}
        }
    }
    panic!("nothing carried was let go: {:?}", robot.log);
}

/// The turn of the tool just before the fingers open on the carried can, if the motion
/// before the opening turned only the last joint: by how much, and how far the held can's
/// axis (the tool's -x, up while the grip is lateral) then leant towards +y.
fn turn_before_release(method: &Method) -> Option<(f64, f64)> {
    use blindgrasp_hardware::fake::FakeMotion;
    let (robot, _, end) = run(method, vec![can(0.0, 0.6, 0.035)]);
    assert_eq!((end, robot.cleared.clone()), (RunEnd::Completed, vec![0]));
    let opened = robot.log.iter().rposition(|m| {
        matches!(
            m,
            FakeMotion::Gripper {
                closed: false,
                held: _
            }
        )
    })?;
    let FakeMotion::Joints { from, to, .. } = robot.log.get(opened.checked_sub(1)?)? else {
        return None;
    };
    let turned_only_the_last = (0..5).all(|j| (to.0[j] - from.0[j]).abs() < 1e-9);
    let workcell = Workcell::default();
    let tool = workcell.arm.flange_pose(to) * workcell.gripper.flange_from_tcp();
    let axis = tool * -nalgebra::Vector3::x();
    turned_only_the_last.then(|| (to.0[5] - from.0[5], axis.y.atan2(axis.z)))
}

#[test]
fn maps_lateral_release_leans_the_held_object_towards_the_baskets_middle_first() {
    let map = Method::named("map").unwrap();
    let (turn_rad, lean_rad) = turn_before_release(&map).expect("map turns the tool");
    let wanted_rad = map.config.grasp.release_lean_rad;
    assert!((turn_rad.abs() - wanted_rad).abs() < 1e-9, "{turn_rad}");
    // The drop point is 5 cm short of the basket's middle towards +y.
    assert!((lean_rad - wanted_rad).abs() < 0.02, "{lean_rad}");
    // The paper is silent: tuned lets go upright.
    assert_eq!(turn_before_release(&Method::named("tuned").unwrap()), None);
}

#[test]
fn a_lowered_release_lets_go_with_the_base_over_the_rim_at_the_objects_spot() {
    use blindgrasp_method::config::Release;
    let mut map = Method::named("map").unwrap();
    map.config.grasp.release = Release::Lowered {
        above_rim_m: 0.02,
        spot_spacing_m: 0.2,
    };
    let drop_point = map.config.grasp.drop_point;
    let (grasped_z, opened_at, then) = grasp_and_release(&map);
    let rim_z = Workcell::default().cell.basket_rim_z_m;
    // The can's base, 2 cm over the rim, at the first spot (the basket's corner nearest the
    // table); straight back up to the drop point's height after.
    assert!(
        (opened_at.z - (rim_z + 0.02 + grasped_z)).abs() < 1e-9,
        "{opened_at}"
    );
    assert!(opened_at.z < drop_point.z - 0.2, "{opened_at}");
    let spot = opened_at.xy() - drop_point.xy();
    assert!(
        (spot - Vector2::new(-0.1, -0.1)).norm() < 1e-9,
        "{opened_at}"
    );
    let above = Point3::new(opened_at.x, opened_at.y, drop_point.z);
    assert!(then.is_some_and(|p| (p - above).norm() < 1e-9), "{then:?}");
    // The paper is silent: `tuned` (and `map`, for now) lets go at the drop point.
    let tuned = Method::named("tuned").unwrap();
    let (_, opened_at, _) = grasp_and_release(&tuned);
    let opened_off_m = (opened_at - tuned.config.grasp.drop_point).norm();
    assert!(opened_off_m < 1e-6, "{opened_at}");
}

#[test]
fn the_map_goes_back_from_the_basket_to_the_pan_in_one_move_where_it_knows_the_way() {
    use blindgrasp_hardware::fake::FakeMotion;
    use blindgrasp_method::config::WayBack;
    use blindgrasp_model::ur10e::Ur10e;
    // The joint moves from the object's release up to the first that ends on the stretched
    // arm of a scan pose.
    let way_back = |way_back: WayBack| {
        let mut map = Method::named("map").unwrap();
        map.config.scan.as_mut().unwrap().way_back = way_back;
        let (robot, events, _) = run(&map, vec![can(0.0, 0.6, 0.035)]);
        assert!(events.contains(&Event::Released), "the can is placed");
        let released = robot
            .log
            .iter()
            .rposition(|m| matches!(m, FakeMotion::Gripper { closed: false, .. }))
            .unwrap();
        let targets = robot.log[released + 1..].iter().filter_map(|m| match m {
            FakeMotion::Joints { to, .. } => Some(*to),
            _ => None,
        });
        let mut moves = Vec::new();
        for to in targets {
            moves.push(to);
            if to == Ur10e::stretched(to[0], -to[1]) {
                break;
            }
        }
        moves
    };
    let map_s = Method::named("map").unwrap().config.scan.unwrap().way_back;
    assert!(matches!(map_s, WayBack::DirectOverKnownGround(_)));
    assert_eq!(way_back(map_s).len(), 1);
    let via_home = way_back(WayBack::ViaHome);
    assert_eq!(via_home.len(), 2);
    assert_eq!(via_home[0], Ur10e::HOME);
}

/// A can lying down as the fake sees it: an upright cylinder as tall as the lying can's
/// diameter.
fn lying_can(x: f64, y: f64) -> FakeObject {
    FakeObject {
        height_m: 0.075,
        ..can(x, y, 0.035)
    }
}

#[test]
fn only_the_dipped_arm_s_pads_meet_an_object_lower_than_the_stretched_arm_s_floor() {
    let touches = |dip_rad: f64| {
        let mut map = Method::named("map").unwrap();
        map.config.scan.as_mut().unwrap().lowest_dip_rad = dip_rad;
        let (_, events, _) = run(&map, vec![lying_can(0.0, 0.7)]);
        events
            .iter()
            .filter(|e| matches!(e, Event::SkinTouch { .. }))
            .count()
    };
    // The stretched arm's pads pass 10 cm over the table, over the 7.5 cm can.
    assert_eq!(touches(0.0), 0);
    assert!(touches(0.12) > 0);
}

#[test]
fn an_object_whose_top_the_probe_finds_low_is_grasped_from_above_and_cleared() {
    use blindgrasp_method::config::GraspFrom;
    let cleared_from_above = |from: GraspFrom| {
        let mut map = Method::named("map").unwrap();
        map.config.grasp.from = from;
        let (robot, events, end) = run(&map, vec![lying_can(0.0, 0.7)]);
        assert_eq!(end, RunEnd::Completed);
        let above: Vec<(f64, f64)> = events
            .iter()
            .filter_map(|e| match *e {
                Event::GraspFromAbove {
                    top_m, height_m, ..
                } => Some((top_m, height_m)),
                _ => None,
            })
            .collect();
        (robot.cleared, above)
    };
    let map_from = Method::named("map").unwrap().config.grasp.from;
    let (cleared, above) = cleared_from_above(map_from);
    assert_eq!(cleared, [0]);
    // The probe landed on its top; the fingers' upper ends 1 cm over it (their centre half
    // the finger's 7.3 cm lower) leave the tips over the mat's 1 cm.
    let [(top_m, height_m)] = above[..] else {
        panic!("{above:?}");
    };
    assert!((top_m - 0.075).abs() < 0.005, "{top_m}");
    assert!(
        (height_m - (top_m + 0.01 - 0.0365)).abs() < 1e-9,
        "{height_m}"
    );
    // From the side the fingers close 8 cm up, over its top, on nothing.
    let (cleared, above) = cleared_from_above(GraspFrom::Side);
    assert_eq!((cleared, above), (vec![], vec![]));
}

#[test]
fn probed_only_after_an_empty_close_a_tall_object_is_never_probed_and_a_low_one_is() {
    use blindgrasp_method::config::{GraspFrom, TopProbe};
    let mut map = Method::named("map").unwrap();
    let GraspFrom::AboveWhenLow(above) = &mut map.config.grasp.from else {
        panic!("map grasps low objects from above");
    };
    above.probe = TopProbe::AfterEmptyClose;
    let story = |object: FakeObject| {
        let (robot, events, _) = run(&map, vec![object]);
        let story: Vec<&str> = events
            .iter()
            .filter_map(|e| match e {
                Event::GraspAttempt { success: true, .. } => Some("held"),
                Event::GraspAttempt { success: false, .. } => Some("empty"),
                Event::ObjectTop { .. } => Some("probed"),
                Event::GraspFromAbove { .. } => Some("from above"),
                Event::Released => Some("released"),
                _ => None,
            })
            .collect();
        (story, robot.cleared)
    };
    // The standing can: held at once, never probed.
    assert_eq!(
        story(can(0.0, 0.7, 0.035)),
        (vec!["held", "released"], vec![0])
    );
    // The low one: the lateral fingers close over its top, then it is probed and grasped from
    // above.
    let (low, cleared) = story(lying_can(0.0, 0.7));
    assert_eq!(low[..3], ["empty", "probed", "from above"], "{low:?}");
    assert_eq!((low.last(), cleared), (Some(&"released"), vec![0]));
}

/// A box lying along `axis`, 25 cm long, 9.9 cm wide and 8.3 cm high (the scenes' tea box
/// on its side), as the fake sees it: a stadium.
fn lying_box(x: f64, y: f64, axis: Vector2<f64>) -> FakeObject {
    let radius_m = 0.0495;
    FakeObject {
        half_length: axis.normalize() * (0.125 - radius_m),
        ..FakeObject::cylinder(Point2::new(x, y), radius_m, 0.083, 0.3)
    }
}

#[test]
fn a_lying_objects_grasp_from_above_closes_at_its_middle_found_by_sweeping_for_its_ends() {
    use blindgrasp_method::config::{AlongAxis, GraspFrom};
    let closes_at = |along_axis: AlongAxis| {
        let mut map = Method::named("map").unwrap();
        let GraspFrom::AboveWhenLow(above) = &mut map.config.grasp.from else {
            panic!("map grasps low objects from above");
        };
        above.along_axis = along_axis;
        let (robot, events, _) = run(&map, vec![lying_box(0.05, 0.7, Vector2::new(1.0, 0.3))]);
        let estimate = first(&events, |e| match e {
            Event::GraspFromAbove { centre, .. } => Some(*centre),
            _ => None,
        });
        let closed: Vec<Point2<f64>> = events
            .iter()
            .skip_while(|e| !matches!(e, Event::GraspFromAbove { .. }))
            .filter_map(|e| match e {
                Event::GraspAttempt { pose, .. } => Some(pose.centre),
                _ => None,
            })
            .collect();
        let found_middle = events.iter().find_map(|e| match e {
            Event::LyingMiddle { middle, .. } => Some(*middle),
            _ => None,
        });
        (estimate, closed, found_middle, robot.cleared)
    };
    let middle = Point2::new(0.05, 0.7);
    let (estimate, at_estimate, none, _) = closes_at(AlongAxis::AtEstimate);
    let preset = Method::named("map").unwrap();
    let GraspFrom::AboveWhenLow(above) = preset.config.grasp.from else {
        panic!("map grasps low objects from above");
    };
    // Algorithm 1's circle lands near the box's end, and the grasp closes there first.
    assert!((estimate - middle).norm() > 0.05, "{estimate}");
    assert_eq!((at_estimate.first(), none), (Some(&estimate), None));
    // Ours sweeps for its two ends first, along the first turn that reached down by the
    // estimate (here 39° off the box's axis: the sweeps cross it obliquely), and every grasp
    // closes there, the one that held too.
    let (_, swept, found_middle, cleared) = closes_at(above.along_axis);
    let found_middle = found_middle.expect("the ends were swept");
    assert!(
        (found_middle - middle).norm() < (estimate - middle).norm() / 2.0,
        "{found_middle}"
    );
    assert!(!swept.is_empty() && swept.iter().all(|&c| c == found_middle));
    assert_eq!(cleared, [0]);
}

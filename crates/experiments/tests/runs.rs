//! Whole runs of the named methods in the simulated workcell, judged on their results.

use blindgrasp_experiments::judge::{Cause, Motion, Outcome};
use blindgrasp_experiments::{RunResult, Simulation, run_scene};
use blindgrasp_method::config::ScanPattern;
use blindgrasp_method::{Event, Method, RunEnd};
use blindgrasp_model::objects::{ObjectKind, ObjectModel};
use blindgrasp_model::scene::{PlacedObject, Scene};
use blindgrasp_model::world::World;
use blindgrasp_sim::SimConfig;

fn scene_of(objects: &[(ObjectKind, f64, f64)], seed: u64) -> Scene {
    Scene {
        seed,
        objects: objects
            .iter()
            .map(|&(kind, x_m, y_m)| {
                PlacedObject::at(ObjectModel::ycb(kind).expect("a YCB kind"), x_m, y_m, 0.0)
            })
            .collect(),
        ..Scene::default()
    }
}

fn run(scene: &Scene, method: &str) -> RunResult {
    run_method(scene, &Method::named(method).expect("a named method"))
}

fn run_method(scene: &Scene, method: &Method) -> RunResult {
    run_scene(scene, &physical(), method)
}

/// `map` with its pan at one speed, as when the runs two tests pin showed their mechanisms
/// (before `scan.pattern.speed_over_table` followed the table): on the same seed the arm then
/// meets the objects at the same instants.
/// `map` as it ran before it looked for lying objects: the stretched arm's pan and lateral
/// grasps only, for the runs that showed a mechanism of that method.
fn map_stretched() -> Method {
    use blindgrasp_method::config::GraspFrom;
    let mut map = Method::named("map").unwrap();
    map.config.scan.as_mut().unwrap().lowest_dip_rad = 0.0;
    map.config.grasp.from = GraspFrom::Side;
    map
}

/// `map_stretched` panning at its pattern's speed all the way.
fn map_with_constant_pan() -> Method {
    use blindgrasp_method::config::PanSpeed;
    let mut map = map_stretched();
    let scan = map.config.scan.as_mut().unwrap();
    let ScanPattern::Pan {
        speed_over_table, ..
    } = &mut scan.pattern
    else {
        panic!("map pans");
    };
    *speed_over_table = PanSpeed::Constant;
    map
}

/// `map` letting go lowered into the basket (`grasp.release`, not its default yet: BENCHMARKS.md,
/// "Letting go lower"), at spots `spot_spacing_m` apart, passing touches off the table; back to
/// the pan by way of the home pose and its span check from the line's start, upright and
/// carried straight, as when the run its test pins showed the mechanism.
fn map_lowered(spot_spacing_m: f64) -> Method {
    use blindgrasp_method::config::{
        CarryRoute, OffTableTouches, Release, SpanCheckStart, WayBack,
    };
    let mut map = Method::named("map").unwrap();
    map.config.scan.as_mut().unwrap().way_back = WayBack::ViaHome;
    map.config.localization.span_check_start = SpanCheckStart::LineStart;
    map.config.grasp.release = Release::Lowered {
        above_rim_m: 0.02,
        spot_spacing_m,
    };
    map.config.scan.as_mut().unwrap().off_table_touches = OffTableTouches::Passed;
    map.config.grasp.release_lean_rad = 0.0;
    map.config.motion.carry_route = CarryRoute::Direct;
    map
}

/// The lab's workcell in the `physical` world.
fn physical() -> Simulation {
    let workcell = std::sync::Arc::new(blindgrasp_model::workcell::Workcell::default());
    Simulation::new(&workcell, World::physical())
}

fn count(result: &RunResult, matches: impl Fn(&Event) -> bool) -> usize {
    result.timeline.iter().filter(|e| matches(&e.event)).count()
}

/// Where the fingers stopped at each grasp that closed, in order.
fn widths_m(result: &RunResult) -> Vec<f64> {
    let widths = result.timeline.iter().filter_map(|e| match e.event {
        Event::GraspAttempt { width_m, .. } => Some(width_m),
        _ => None,
    });
    widths.collect()
}

#[test]
fn the_default_scene_ends_with_the_can_in_the_basket() {
    let result = &run(&Scene::default(), "tuned");
    assert_eq!(result.failure, None);
    assert_eq!(result.end, RunEnd::Completed);
    assert_eq!((result.objects_total, result.objects_in_basket), (1, 1));
    assert_eq!(result.success_rate, 1.0);
    let can = &result.objects[0];
    assert_eq!(can.kind, "chips_can");
    assert!(can.found && can.in_basket && !can.pushed_in);
    assert!(can.grasp_attempts >= 1);
    let error = can.localization_error_m.expect("an estimate was made");
    assert!(error < 0.03, "estimate {error:.3} m off");
    let in_basket = can.time_in_basket_s.expect("a time it reached the basket");
    assert!(in_basket < result.sim_time_s);
    // The judge saw the gripper place it, and nothing go wrong.
    assert_eq!(can.outcome, Outcome::Placed);
    assert_eq!(can.problem, None);
    assert_eq!(result.objects_placed, 1);
    assert!(can.met_s.expect("the skin met it") < in_basket);
    // The timeline tells the story in order: touch, localize, grasp, release.
    let order: Vec<&str> = result
        .timeline
        .iter()
        .filter_map(|e| match e.event {
            Event::SkinTouch { .. } => Some("touch"),
            Event::CentreEstimate { .. } => Some("estimate"),
            Event::GraspAttempt { success: true, .. } => Some("grasp"),
            Event::Released => Some("release"),
            _ => None,
        })
        .collect();
    let first = |what| order.iter().position(|o| *o == what).unwrap();
    assert!(first("touch") < first("estimate") && first("estimate") < first("grasp"));
    assert!(first("grasp") < first("release"));
}

#[test]
fn each_ycb_object_at_the_centre_is_cleared_for_most_seeds() {
    for kind in ObjectKind::YCB {
        let cleared = (0..3)
            .filter(|&seed| {
                run(&scene_of(&[(kind, 0.0, 0.6)], seed), "tuned").objects_in_basket == 1
            })
            .count();
        assert!(cleared >= 2, "{kind:?}: cleared in {cleared} of 3 runs");
    }
}

#[test]
fn an_empty_table_is_scanned_to_the_end_with_nothing_found() {
    let result = run(&scene_of(&[], 4), "tuned");
    assert_eq!(result.end, RunEnd::Completed);
    assert_eq!(result.objects_total, 0);
    let descents = count(&result, |e| matches!(e, Event::Descent { .. }));
    let touches = count(&result, |e| matches!(e, Event::SkinTouch { .. }));
    let grasps = count(&result, |e| matches!(e, Event::GraspAttempt { .. }));
    let scan = Method::named("tuned").unwrap().config.scan.unwrap();
    let ScanPattern::Descents { pan_step_rad, .. } = scan.pattern else {
        panic!("the paper's descents");
    };
    let steps = ((scan.pan_end_rad - scan.pan_start_rad) / pan_step_rad).floor() as usize + 1;
    assert_eq!((descents, touches, grasps), (steps, 0, 0));
    // The rough scan never takes an arm link below the 10 cm safety height.
    assert!(
        result.lowest_arm_point_m >= 0.10,
        "an arm link reached {:.3} m",
        result.lowest_arm_point_m
    );
}

#[test]
fn two_objects_both_end_in_the_basket_for_most_seeds() {
    let objects = [
        (ObjectKind::ChipsCan, 0.25, 0.75),
        (ObjectKind::MustardBottle, -0.2, 0.55),
    ];
    // Placed by the gripper, not pushed off the table into the basket.
    let both = (0..3)
        .filter(|&seed| {
            run(&scene_of(&objects, seed), "tuned")
                .objects
                .iter()
                .filter(|o| o.in_basket && !o.pushed_in)
                .count()
                == 2
        })
        .count();
    assert!(both >= 2, "both placed in {both} of 3 runs");
}

#[test]
fn the_skin_is_faster_than_the_baseline_with_and_without_an_object() {
    // Table I's runs are timed to the end of the search.
    let timed = |scene: Scene| Scene {
        time_limit_s: 3600.0,
        ..scene
    };
    let empty = timed(scene_of(&[], 0));
    let one = timed(Scene::default());
    let skin_empty = run(&empty, "tuned");
    let base_empty = run(&empty, "baseline");
    let skin_one = run(&one, "tuned");
    let base_one = run(&one, "baseline");
    for result in [&skin_empty, &base_empty, &skin_one, &base_one] {
        assert_eq!(result.end, RunEnd::Completed, "{}", result.method);
    }
    assert_eq!(skin_one.objects_in_basket, 1);
    assert!(
        base_one.objects[0].found,
        "the baseline's sweeps find the can"
    );
    assert!(
        skin_empty.sim_time_s * 3.0 < base_empty.sim_time_s,
        "empty table: skin {:.0} s, baseline {:.0} s",
        skin_empty.sim_time_s,
        base_empty.sim_time_s
    );
    assert!(
        skin_one.sim_time_s * 2.0 < base_one.sim_time_s,
        "one object: skin {:.0} s, baseline {:.0} s",
        skin_one.sim_time_s,
        base_one.sim_time_s
    );
}

#[test]
fn the_arm_never_touches_the_table_nor_leaves_its_joint_limits_while_clearing_objects() {
    let objects = [
        (ObjectKind::WindexBottle, 0.25, 0.75),
        (ObjectKind::WoodBlock, -0.2, 0.55),
    ];
    for method in ["tuned", "baseline"] {
        let result = run(&scene_of(&objects, 1), method);
        assert!(
            result.lowest_arm_point_m > 0.0,
            "{method}: an arm link reached {:.3} m",
            result.lowest_arm_point_m
        );
        assert_eq!(result.ticks_outside_joint_limits, 0, "{method}");
    }
}

#[test]
fn the_same_scene_and_seed_give_the_same_result() {
    let scene = scene_of(&[(ObjectKind::BleachCleanser, 0.0, 0.6)], 9);
    let strip = |mut r: RunResult| {
        r.wall_time_s = 0.0;
        serde_json::to_string(&r).unwrap()
    };
    assert_eq!(strip(run(&scene, "tuned")), strip(run(&scene, "tuned")));
}

/// Found by the full campaign: a straight rise out of reach after a probe sweep ended the run
/// as "pose out of reach of the arm".
#[test]
fn a_rise_out_of_reach_goes_home_instead_of_ending_the_run() {
    use blindgrasp_experiments::protocol::{Experiment, scene_of, settings};
    let setting = settings(Experiment::Triples)
        .into_iter()
        .find(|s| s.id == "chips_can+bleach_cleanser+mustard_bottle")
        .unwrap();
    let result = run(&scene_of(&setting, 1), "tuned");
    assert_eq!(result.failure, None);
    assert_eq!(result.end, RunEnd::Completed);
}

/// Near the base, reaching the can takes poses whose way there dips the upper arm below the
/// table top: planning refuses them before the arm moves, instead of protective-stopping on
/// each try (153 stops in this run when motions were not checked along their path).
#[test]
fn a_can_near_the_base_never_drives_the_arm_into_the_table() {
    let result = run(&scene_of(&[(ObjectKind::ChipsCan, 0.10, 0.30)], 5), "tuned");
    assert_eq!(result.collision_stops, 0);
    assert!(result.lowest_arm_point_m >= 0.0);
    assert_eq!(result.failure, None);
}

/// The paper's method as published, in our world: its probe, as high as the touched pad's
/// lowest point, pushes the can away before the wrist feels it (docs/fidelity.md), and the
/// judge says so: the can is tipped over, or localized where it no longer stands. Repetition
/// 0 of the position protocol at (−0.14, 0.70): pushed 8.8 cm before the estimate, then down.
#[test]
fn the_papers_high_probe_pushes_the_can_away_and_the_judge_says_so() {
    use blindgrasp_experiments::judge::Cause;
    use blindgrasp_method::Phase;
    let scene = campaign_scene(
        2422664346834882453,
        "chips_can",
        [
            -0.13971180598472124,
            0.6981976022313096,
            -1.7890416968466332,
        ],
    );
    let result = run(&scene, "paper");
    let can = &result.objects[0];
    assert_eq!(can.outcome, Outcome::LyingOnTable, "{can:?}");
    let problem = can.problem.expect("a cause");
    assert!(
        matches!(
            problem.cause,
            Cause::KnockedOverByItsOwnHandling | Cause::LocalizedOff
        ),
        "{problem:?}"
    );
    assert_eq!(problem.phase, Phase::Localization);
    if let Some([x, y]) = can.true_centre_at_estimate {
        let pushed_m = (x - can.x).hypot(y - can.y);
        assert!(pushed_m > 0.05, "pushed only {pushed_m:.3} m");
    }
    assert_eq!(result.objects_placed, 0);
}

#[test]
fn a_shadowed_object_is_found_by_descending_again_where_one_was_cleared() {
    use blindgrasp_experiments::judge::Cause;
    use blindgrasp_method::config::AfterClearing;
    // A triple at the paper's positions: at pan 67° the upper arm's pads meet the bleach
    // bottle at (0, 0.6) before the forearm's reach the can at (0.25, 0.75); at 75° the can
    // only grazes a pad's edge. Moving on after the bottle, the scan never finds the can.
    let scene = scene_of(
        &[
            (ObjectKind::ChipsCan, 0.25, 0.75),
            (ObjectKind::BleachCleanser, 0.0, 0.6),
            (ObjectKind::MustardBottle, -0.2, 0.55),
        ],
        7,
    );
    let moving_on = run(&scene, "tuned");
    let can = &moving_on.objects[0];
    assert_eq!(
        can.problem.as_ref().map(|p| p.cause),
        Some(Cause::NeverTouched),
        "{can:?}"
    );

    let mut again = Method::named("tuned").unwrap();
    let scan = again.config.scan.as_mut().unwrap();
    let ScanPattern::Descents { after_clearing, .. } = &mut scan.pattern else {
        panic!("tuned descends");
    };
    *after_clearing = AfterClearing::DescendAgain { max_repeats: 1 };
    let descending_again = run_method(&scene, &again);
    let can = &descending_again.objects[0];
    assert!(can.met_s.is_some(), "{can:?}");
    assert_eq!(can.outcome, Outcome::Placed, "{can:?}");
    let descents: Vec<(i64, bool)> = descending_again
        .timeline
        .iter()
        .filter_map(|e| match e.event {
            Event::Descent {
                pan_rad, touched, ..
            } => Some((pan_rad.to_degrees().round() as i64, touched)),
            _ => None,
        })
        .collect();
    assert!(
        descents
            .windows(2)
            .any(|w| w[0].0 == w[1].0 && w[0].1 && w[1].1),
        "a second descent at the same pan touched: {descents:?}"
    );
}

#[test]
fn an_object_the_gripper_carries_into_the_basket_is_placed_whichever_was_aimed_at() {
    // A triple of the tuned campaign (repetition 0 of chips can + bleach + Windex): the
    // approach to the bleach bottle starts 20 cm out on −x, on the Windex bottle; the open
    // fingers come down around it and the grasp closes with the Windex between them, which is
    // carried and let go over the basket. The judge once called the Windex pushed in, and
    // the bleach lost from the gripper, because the method was aiming at the bottle in the
    // middle.
    let scene = Scene::from_toml(
        "seed = 6157725879959488329\n\
         [[object]]\nkind = \"chips_can\"\nx = 0.2472560395991471\ny = 0.7503524251207645\nyaw_deg = 0.17867832074334933\n\
         [[object]]\nkind = \"bleach_cleanser\"\nx = 0.0012475986416546224\ny = 0.601553814605715\nyaw_deg = -1.6148798859100069\n\
         [[object]]\nkind = \"windex_bottle\"\nx = -0.19799138982667283\ny = 0.5524228508300906\nyaw_deg = 1.6085838561720411\n",
        &blindgrasp_model::geometry::Cell::default(),
    )
    .unwrap();
    let result = run(&scene, "tuned");
    let windex = &result.objects[2];
    assert!(windex.in_basket, "{windex:?}");
    assert!(
        !windex.found,
        "the method never estimated the Windex: {windex:?}"
    );
    assert_eq!(windex.outcome, Outcome::Placed, "{windex:?}");
    assert!(!windex.pushed_in);
    // The bleach was aimed at, not held, as the Windex went: nothing went wrong with it then
    // (it once fell over during that carry; since the simulator's stale contacts went, it
    // stands and is placed by the next grasp), and it is not lost from the gripper.
    let bleach = &result.objects[1];
    assert_eq!(bleach.outcome, Outcome::Placed, "{bleach:?}");
    assert!(bleach.problem.is_none(), "{bleach:?}");
}

#[test]
fn lowered_into_the_basket_the_windex_cannot_be_thrown_out_by_its_head() {
    // A pair of the map campaign (repetition 3 of Windex + chips can): let go 0.45 m up, the
    // bottle dropped 10 cm before its trigger head landed on the top of the finger opening under
    // it, and was thrown off it over the basket's wall to the floor.
    let scene = Scene::from_toml(
        "seed = 8269788272333707542\n\
         [[object]]\nkind = \"windex_bottle\"\nx = 0.24748622049850846\ny = 0.7506587856532428\nyaw_deg = 0.6642793014561374\n\
         [[object]]\nkind = \"chips_can\"\nx = -0.20002413482504816\ny = 0.5496665928193711\nyaw_deg = 0.7155450517444866\n",
        &blindgrasp_model::geometry::Cell::default(),
    )
    .unwrap();
    let result = run_method(&scene, &map_lowered(0.0));
    assert_eq!(count(&result, |e| matches!(e, Event::Released)), 2);
    for object in &result.objects {
        assert_eq!(object.outcome, Outcome::Placed, "{object:?}");
    }
}

#[test]
fn lowered_each_to_its_own_spot_objects_stand_apart_and_what_stands_in_the_basket_is_passed() {
    use blindgrasp_method::config::OffTableTouches;
    // A triple of the map campaign at 7373939 (repetition 8 of chips can + bleach + mustard),
    // when every object was lowered at the drop point: the bleach stood on the can, and the
    // second pass, sweeping past the table's +x edge, met it; searched, the probe knocked the
    // mustard bottle over into the basket (pushed, not placed). Now each object has its spot.
    let scene = Scene::from_toml(
        "seed = 5320988825932740498\n\
         [[object]]\nkind = \"chips_can\"\nx = 0.249640235255485\ny = 0.7474037836991564\nyaw_deg = 1.464405458243717\n\
         [[object]]\nkind = \"bleach_cleanser\"\nx = -0.0018607413091603067\ny = 0.6005549348717067\nyaw_deg = 1.5967448420076003\n\
         [[object]]\nkind = \"mustard_bottle\"\nx = -0.19703661263485733\ny = 0.5489568411590185\nyaw_deg = -0.6766670504139998\n",
        &blindgrasp_model::geometry::Cell::default(),
    )
    .unwrap();
    let spread = run_method(&scene, &map_lowered(0.20));
    for object in &spread.objects {
        assert_eq!(object.outcome, Outcome::Placed, "{object:?}");
    }
    let passed_off_table = |r: &RunResult| count(r, |e| matches!(e, Event::TouchOffTable));
    assert_eq!(passed_off_table(&spread), 0);

    // At one spot the pan meets the stack in the basket and passes it, searched nowhere.
    let mut one_spot = map_lowered(0.0);
    let stacked = run_method(&scene, &one_spot);
    assert!(passed_off_table(&stacked) > 0);
    let scan = one_spot.config.scan.as_mut().unwrap();
    scan.off_table_touches = OffTableTouches::Searched;
    let searched = run_method(&scene, &one_spot);
    assert_eq!(passed_off_table(&searched), 0);
    // Searched, the same touch sends the probe into the basket.
    let localizing = |e: &Event| {
        matches!(
            e,
            Event::Phase {
                phase: blindgrasp_method::Phase::Localization
            }
        )
    };
    assert!(count(&searched, localizing) > count(&stacked, localizing));
}

#[test]
fn with_the_wrist_noise_doubled_the_map_method_measures_it_and_still_clears_the_can() {
    use blindgrasp_method::config::ForceFilter;
    use blindgrasp_model::scene::SensorSettings;
    let scene = Scene {
        sensors: SensorSettings::NOISY_FT,
        ..Scene::default()
    };
    let adapted = run(&scene, "map");
    let (sigma_n, window) = adapted
        .timeline
        .iter()
        .find_map(|e| match e.event {
            Event::ForceNoise {
                sigma_n,
                window_samples,
                ..
            } => Some((sigma_n, window_samples)),
            _ => None,
        })
        .expect("the noise was measured");
    // 7.2 N per sample (and the cell's own jitter at rest): four times the sensor's 25.
    assert!((6.8..9.0).contains(&sigma_n), "σ = {sigma_n} N");
    assert!(window >= 4 * 25, "{window} samples");
    assert_eq!(
        adapted.objects[0].outcome,
        Outcome::Placed,
        "{:?}",
        adapted.objects[0]
    );
    // The lifted can (450 g: 4.4 N) weighed through the doubled noise over more samples than
    // at the sensor's own (86 each side), its 2.2 N clear of the verdict's line by 4σ or so.
    let weighed: Vec<(f64, f64, bool)> = adapted
        .timeline
        .iter()
        .filter_map(|e| match e.event {
            Event::Weighed {
                load_n,
                noise_n,
                held,
            } => Some((load_n, noise_n, held)),
            _ => None,
        })
        .collect();
    let [(load_n, noise_n, true)] = weighed[..] else {
        panic!("one weighing, held: {weighed:?}");
    };
    assert!((3.4..5.4).contains(&load_n), "{load_n} N");
    assert!((0.4..0.8).contains(&noise_n), "σ {noise_n} N");

    // Through the sensor's own filter the fixed thresholds fire on the noise.
    let mut fixed = Method::named("map").unwrap();
    fixed.config.localization.force_filter = ForceFilter::Sensor;
    let unadapted = run_method(&scene, &fixed);
    assert_ne!(unadapted.objects[0].outcome, Outcome::Placed);
}

/// One object of a campaign's run, exactly: its seed, kind and `[x_m, y_m, yaw_deg]` as the
/// run record gives them.
fn campaign_scene(seed: u64, kind: &str, [x_m, y_m, yaw_deg]: [f64; 3]) -> Scene {
    Scene::from_toml(
        &format!(
            "seed = {seed}\n[[object]]\nkind = \"{kind}\"\nx = {x_m}\ny = {y_m}\nyaw_deg = {yaw_deg}\n"
        ),
        &blindgrasp_model::geometry::Cell::default(),
    )
    .unwrap()
}

fn placed_without_a_force_limit_stop(result: &RunResult) {
    let object = &result.objects[0];
    assert_eq!(object.outcome, Outcome::Placed, "{object:?}");
    assert_eq!(result.force_limit_stops, 0);
}

/// A can in the row nearest the base: both lines touch it, but the sweep across its middle
/// needs the elbow past its limit. The map takes the lines' circle as the can and grasps it
/// coming along them; as if the sweep had found nothing, the can is never localized.
#[test]
fn a_can_whose_middle_the_probe_cannot_reach_is_placed_from_the_lines_that_touched_it() {
    use blindgrasp_experiments::judge::Cause;
    use blindgrasp_method::config::OrthogonalOutOfReach;
    // Repetition 1 of the position experiment at (−0.10, 0.30).
    let scene = campaign_scene(
        4937501225499789501,
        "chips_can",
        [-0.10279658114149953, 0.2985533822323644, 1.3865035677924724],
    );
    let placed = run(&scene, "map");
    placed_without_a_force_limit_stop(&placed);
    assert_eq!(placed.collision_stops, 0);

    let mut discarding = Method::named("map").unwrap();
    discarding.config.localization.orthogonal_out_of_reach = OrthogonalOutOfReach::AsNothingFound;
    let lost = run_method(&scene, &discarding);
    let can = &lost.objects[0];
    assert_eq!(
        can.problem.as_ref().map(|p| p.cause),
        Some(Cause::TouchedNotLocalized),
        "{can:?}"
    );
    // A line the arm could not drive far enough from its start is reported blocked, not as
    // a sweep that felt nothing (it once was, 4 cm long, and the map took it as probed).
    let min_m = discarding.config.localization.min_sweep_length_m;
    for result in [&placed, &lost] {
        assert!(count(result, |e| matches!(e, Event::SweepBlocked { .. })) > 0);
        let short = count(
            result,
            |e| matches!(e, Event::Sweep { sweep, .. } if (sweep.end - sweep.start).norm() < min_m),
        );
        assert_eq!(short, 0);
    }
}

#[test]
fn a_finger_backed_off_past_a_bottles_head_rises_without_lifting_it() {
    use blindgrasp_experiments::judge::Cause;
    use blindgrasp_method::config::RiseAfterContact;
    // Repetition 0 of the shape experiment's Windex bottle at −90°: the span-check sweep
    // grazes the body's flank, and 3 cm back the finger is under the trigger head.
    let scene = campaign_scene(
        8009857971780381460,
        "windex_bottle",
        [0.0025619117445841327, 0.6000492296776452, -91.8621643653275],
    );
    placed_without_a_force_limit_stop(&run_method(&scene, &map_stretched()));

    // Backed off 3 cm and risen blind, the finger lifts the head and tips the bottle over.
    let mut near = map_stretched();
    near.config.localization.back_off_m = 0.03;
    near.config.localization.rise_after_contact = RiseAfterContact::Blind;
    let tipped = run_method(&scene, &near);
    let bottle = &tipped.objects[0];
    assert_ne!(bottle.outcome, Outcome::Placed, "{bottle:?}");
    assert_eq!(
        bottle.problem.as_ref().map(|p| p.cause),
        Some(Cause::KnockedOverByItsOwnHandling),
        "{bottle:?}"
    );
}

#[test]
fn a_move_that_turns_the_tool_goes_above_the_objects_instead_of_through_them() {
    use blindgrasp_method::config::{FreeMoveWatch, TravelRoute, WayBack};
    // A Windex bottle at one of the position protocol's places, (−0.26, 0.50): from the end
    // of the orthogonal sweep to the grasp's start 20 cm along +x the tool turns from pointing
    // down to pointing along −x, and the joints' straight line swings the fingers down through
    // the bottle's head. (A tall uniform bottle: the stone-filled can no longer tips there.)
    let scene = campaign_scene(13074580196699416886, "windex_bottle", [-0.26, 0.50, 0.0]);
    placed_without_a_force_limit_stop(&run_method(&scene, &map_with_constant_pan()));

    // Direct, the watched travel stops on the bottle's head, too late for the bottle (the way
    // back over known ground needs the route's clear height: home it goes).
    let mut direct = map_with_constant_pan();
    direct.config.motion.travel_route = TravelRoute::Direct;
    direct.config.scan.as_mut().unwrap().way_back = WayBack::ViaHome;
    let stopped = run_method(&scene, &direct);
    assert_ne!(stopped.objects[0].outcome, Outcome::Placed);
    assert_eq!(stopped.force_limit_stops, 0);
    let on_force = |e: &Event| {
        matches!(
            e,
            Event::FreeMoveStopped {
                cause: blindgrasp_hardware::StopCause::Force { .. },
                ..
            }
        )
    };
    assert_eq!(count(&stopped, on_force), 1);

    // Direct and blind, the swing goes through the bottle's head and shoves the bottle away:
    // the first grasp, on an estimate 5 mm off, closes on nothing.
    direct.config.motion.free_move_watch = FreeMoveWatch::Blind;
    let through = run_method(&scene, &direct);
    let bottle = &through.objects[0];
    assert_ne!(bottle.outcome, Outcome::Placed, "{bottle:?}");
    assert!(
        bottle.localization_error_m.is_some_and(|e| e < 0.01),
        "{bottle:?}"
    );
    let first_grasp = through.timeline.iter().find_map(|e| match e.event {
        Event::GraspAttempt { width_m, .. } => Some(width_m),
        _ => None,
    });
    assert!(first_grasp.is_some_and(|w| w < 0.01), "{first_grasp:?}");
    assert_eq!(
        count(&through, |e| matches!(e, Event::FreeMoveStopped { .. })),
        0
    );
}

/// A straight move as the method commanded it and how it ended.
#[derive(Debug)]
struct LinearMove {
    from: nalgebra::Point3<f64>,
    to: nalgebra::Point3<f64>,
    detection: Option<blindgrasp_hardware::Detection>,
}

/// The simulator, with every straight move kept.
struct LinearMovesKept {
    robot: blindgrasp_sim::SimRobot,
    moves: Vec<LinearMove>,
}

impl blindgrasp_hardware::Robot for LinearMovesKept {
    fn workcell(&self) -> &blindgrasp_model::workcell::Workcell {
        self.robot.workcell()
    }
    fn time_s(&self) -> f64 {
        self.robot.time_s()
    }
    fn joints(&self) -> blindgrasp_model::Joints {
        self.robot.joints()
    }
    fn move_joints(
        &mut self,
        target: blindgrasp_model::Joints,
        settings: blindgrasp_hardware::JointMoveSettings,
        stop: blindgrasp_hardware::StopWhen,
    ) -> Result<blindgrasp_hardware::MotionOutcome, blindgrasp_hardware::HardwareError> {
        self.robot.move_joints(target, settings, stop)
    }
    fn move_linear(
        &mut self,
        target: nalgebra::Point3<f64>,
        settings: blindgrasp_hardware::LinearMoveSettings,
        stop: blindgrasp_hardware::StopWhen,
    ) -> Result<blindgrasp_hardware::MotionOutcome, blindgrasp_hardware::HardwareError> {
        let from = nalgebra::Point3::from(self.robot.tcp_pose().translation.vector);
        let result = self.robot.move_linear(target, settings, stop);
        if let Ok(outcome) = &result {
            self.moves.push(LinearMove {
                from,
                to: target,
                detection: outcome.detection.clone(),
            });
        }
        result
    }
    fn wait(&mut self, duration_s: f64) -> Result<(), blindgrasp_hardware::HardwareError> {
        self.robot.wait(duration_s)
    }
    fn skin(&self) -> blindgrasp_hardware::SkinReading {
        self.robot.skin()
    }
    fn wrench(&self) -> blindgrasp_hardware::Wrench {
        self.robot.wrench()
    }
    fn open_gripper(
        &mut self,
        width_m: f64,
    ) -> Result<blindgrasp_hardware::GripperState, blindgrasp_hardware::HardwareError> {
        self.robot.open_gripper(width_m)
    }
    fn close_gripper(
        &mut self,
        force_n: f64,
    ) -> Result<blindgrasp_hardware::GripperState, blindgrasp_hardware::HardwareError> {
        self.robot.close_gripper(force_n)
    }
    fn gripper(&self) -> blindgrasp_hardware::GripperState {
        self.robot.gripper()
    }
}

#[test]
fn a_grasp_approach_that_meets_the_object_stops_on_the_palms_touch() {
    use blindgrasp_hardware::StopCause;
    use blindgrasp_method::config::ApproachStop;
    use blindgrasp_method::geometry::GraspOffset;
    // The first grasp's approach, aimed 4 cm past the estimate of the can at (0, 0.6): the
    // palm meets the can before the approach's end. And whether the can was placed.
    let first_approach = |approach_stop: ApproachStop| {
        let mut method = Method::named("map").unwrap();
        method.config.grasp.approach_stop = approach_stop;
        method.config.grasp.offsets[0] = GraspOffset {
            behind_m: -0.04,
            ..GraspOffset::NONE
        };
        let workcell = std::sync::Arc::new(blindgrasp_model::workcell::Workcell::default());
        let robot = blindgrasp_sim::SimRobot::new(
            &Scene::default(),
            &workcell,
            &World::physical(),
            SimConfig::default(),
            blindgrasp_model::ur10e::Ur10e::HOME,
        )
        .unwrap();
        let mut kept = LinearMovesKept {
            robot,
            moves: Vec::new(),
        };
        blindgrasp_method::run(&mut kept, &method.config, &mut ());
        let placed = kept.robot.objects()[0].in_basket;
        // The first level move above the probe's 4 cm: the approach at the grasp height.
        let approach = kept
            .moves
            .into_iter()
            .find(|m| m.from.z > 0.06 && (m.to.z - m.from.z).abs() < 1e-6)
            .expect("an approach");
        (approach, placed)
    };
    let (approach, placed) = first_approach(ApproachStop::ForceAgainst { force_n: 3.0 });
    let stopped = approach.detection.as_ref().expect("the approach stopped");
    assert!(
        matches!(stopped.cause, StopCause::Force { .. }),
        "{stopped:?}"
    );
    assert!((stopped.tcp - approach.to).norm() > 0.01, "{approach:?}");
    assert!(placed);

    // Unwatched, the same approach runs to its end through the can.
    let (approach, _) = first_approach(ApproachStop::Never);
    assert!(approach.detection.is_none(), "{approach:?}");
}

#[test]
fn tuned_goes_on_from_its_own_force_limit_stop_without_retrying_the_move() {
    // Repetition 4 of the position protocol at (−0.02, 0.30): one of `tuned`'s moves
    // force-limit stops, and the can is placed all the same.
    let scene = campaign_scene(
        300261418307197290,
        "chips_can",
        [
            -0.017640427094995994,
            0.3017738012198612,
            -1.7943212277918694,
        ],
    );
    let result = run(&scene, "tuned");
    assert!(result.force_limit_stops > 0);
    assert_eq!(result.objects[0].outcome, Outcome::Placed);
    // Its free moves watch nothing, so no stop is theirs to react to.
    let watched_stops = count(&result, |e| matches!(e, Event::FreeMoveStopped { .. }));
    assert_eq!(watched_stops, 0);
}

/// Repetition 0 of the shape protocol's `wood_block@+90`: the block is grasped 10.8 cm wide,
/// across a corner. Turned by 30°, the grasp closes on two faces. Lifted as it closed, held on
/// two edges, the block once pivoted out on the carry; that was the simulator's stale contacts (the
/// jaws' normals frozen while they turned), and now it is carried to the basket too.
#[test]
fn a_block_grasped_across_its_corner_is_grasped_again_turned_and_held_either_way() {
    use blindgrasp_method::config::WideGrasp;
    let scene = campaign_scene(
        1919073316011640607,
        "wood_block",
        [-0.0007546880287670538, 0.59972895978651, 89.03714620180105],
    );
    let map = Method::named("map").unwrap();
    let turned = run_method(&scene, &map);
    let too_wide = count(&turned, |e| matches!(e, Event::GraspTooWide { .. }));
    let turned_widths_m = widths_m(&turned);
    assert!(
        too_wide == 1 && turned_widths_m[0] > 0.0975,
        "{turned_widths_m:?}"
    );
    // The grasp lifted closed across two faces (the block is 8.5 cm).
    assert!(
        turned_widths_m.last().is_some_and(|&w| w < 0.09),
        "{turned_widths_m:?}"
    );
    assert_eq!(turned.objects[0].outcome, Outcome::Placed);
    assert!(
        turned.objects[0].problem.is_none(),
        "{:?}",
        turned.objects[0]
    );

    let mut lifting = map;
    lifting.config.grasp.wide_grasp = WideGrasp::Lift;
    let lifted = run_method(&scene, &lifting);
    assert_eq!(widths_m(&lifted).len(), 1);
    assert!(widths_m(&lifted)[0] > 0.0975);
    let block = &lifted.objects[0];
    assert_eq!(
        (block.outcome, block.problem.is_none()),
        (Outcome::Placed, true),
        "{block:?}"
    );
}

#[test]
fn a_can_placed_lying_is_judged_where_its_middle_lies_and_not_as_knocked_over() {
    let can = PlacedObject::at(
        ObjectModel::ycb(ObjectKind::ChipsCan).expect("a YCB kind"),
        0.0,
        0.6,
        90f64.to_radians(),
    )
    .lying();
    let scene = Scene {
        objects: vec![can],
        ..Scene::default()
    };
    let result = run_method(&scene, &map_stretched());
    let object = &result.objects[0];
    assert!(object.lying);
    assert_eq!(object.outcome, Outcome::LyingOnTable);
    // It lay so from the start: nothing knocked it over; no pad met it (the stretched arm's
    // pan passed over).
    let cause = object.problem.as_ref().map(|p| p.cause);
    assert_eq!(cause, Some(Cause::NeverTouched));
    // Its middle, not its base's end 12.5 cm along its axis.
    let off_m = (object.final_x - 0.0).hypot(object.final_y - 0.6);
    assert!(off_m < 0.01, "judged {off_m} m from where it lies");
}

#[test]
fn a_lying_can_is_felt_by_the_dipped_arm_and_grasped_from_above_into_the_basket() {
    // Lying across the table's middle, 30° off x: the probe's sweeps leave it where it lay
    // (lying along y at (0, 0.6), it rolls 15 cm along −x under them).
    let can = PlacedObject::at(
        ObjectModel::ycb(ObjectKind::ChipsCan).expect("a YCB kind"),
        0.1,
        0.7,
        30f64.to_radians(),
    )
    .lying();
    let scene = Scene {
        objects: vec![can],
        ..Scene::default()
    };
    let result = run(&scene, "map");
    let touched = count(&result, |e| matches!(e, Event::SkinTouch { .. }));
    assert!(touched > 0, "the dipped arm's pads met it");
    let from_above: Vec<f64> = result
        .timeline
        .iter()
        .filter_map(|t| match t.event {
            Event::GraspFromAbove { top_m, .. } => Some(top_m),
            _ => None,
        })
        .collect();
    // The probe landed on its side, 7.5 cm up (the can's diameter).
    assert_eq!(from_above.len(), 1, "{from_above:?}");
    assert!((from_above[0] - 0.075).abs() < 0.01, "{from_above:?}");
    let object = &result.objects[0];
    assert_eq!(object.outcome, Outcome::Placed, "{object:?}");
    // The fingers that held it closed across it: about its 7.5 cm diameter.
    let held_m = widths_m(&result).last().copied().unwrap();
    assert!((held_m - 0.075).abs() < 0.01, "{held_m}");
}

/// A mustard bottle lying (repetition 0 of `experiment random --objects 1 --lying 1`, table
/// 085). Algorithm 1's circle fell near one end of it; grasped from above there, it stayed on
/// the table. Swept for its ends and grasped at its middle, it is placed.
#[test]
fn a_lying_bottle_grasped_at_the_middle_its_ends_give_is_placed_where_at_an_end_it_is_not() {
    use blindgrasp_method::config::{AlongAxis, GraspFrom};
    let mut scene = campaign_scene(
        4357317280375280294,
        "mustard_bottle",
        [0.2893210614582247, 0.47432169292110016, -84.348134528561],
    );
    scene.objects[0] = scene.objects[0].clone().lying();
    let run_along = |along_axis: Option<AlongAxis>| {
        let mut map = Method::named("map").unwrap();
        let GraspFrom::AboveWhenLow(above) = &mut map.config.grasp.from else {
            panic!("map grasps low objects from above");
        };
        above.along_axis = along_axis.unwrap_or(above.along_axis);
        let result = run_method(&scene, &map);
        let middles = count(&result, |e| matches!(e, Event::LyingMiddle { .. }));
        (result.objects[0].outcome, middles)
    };
    assert_eq!(run_along(None), (Outcome::Placed, 1));
    assert_eq!(
        run_along(Some(AlongAxis::AtEstimate)),
        (Outcome::LyingOnTable, 0)
    );
}

/// A can beside the base, touched by a pad on the way to the first scan pose, that the probe
/// cannot reach from that touch. Its search found nothing; the way on to the scan pose went
/// straight from where the search left the arm, unchecked, and the shoulder's pad came down
/// on the can (a touch behind the base, searched out of reach), and the can was never
/// localized. Left by the home pose, as every way the map does not know clear, the pan
/// meets it again and it is placed.
#[test]
fn after_a_search_that_found_nothing_the_way_to_the_scan_pose_is_checked_again() {
    // Repetition 0 of the position experiment at (−0.02, 0.30).
    let scene = campaign_scene(
        300257020260684446,
        "chips_can",
        [-0.018619221596536246, 0.3011227205121967, -0.39768],
    );
    let result = run(&scene, "map");
    placed_without_a_force_limit_stop(&result);
    let shoulder_touches = count(&result, |e| matches!(e, Event::SkinTouch { pad: 0, .. }));
    assert!(shoulder_touches <= 1, "{shoulder_touches}");
}

/// Five objects (table 000 of `experiment random`, 5 objects): the mustard bottle grasped
/// 0.35 m from the base's axis cannot be carried along the line to the basket; the joint move
/// instead dipped its base to 14 cm over the table, through the 19 cm bottle at (0.04, 0.72),
/// which fell. Carried above the objects (over where it stood, turned there), it passes over.
#[test]
fn a_bottle_carried_from_beside_the_base_passes_over_the_bottle_on_its_way() {
    use blindgrasp_method::config::CarryRoute;
    let objects = [
        (
            "mustard_bottle",
            -0.3358157797007753,
            0.08298408814765049,
            -13.993693961900705,
        ),
        (
            "chips_can",
            -0.2546196726519567,
            0.8542556918365168,
            -139.50772320023069,
        ),
        (
            "mustard_bottle",
            -0.012204715081541024,
            0.3463727374785725,
            -55.115158589530466,
        ),
        (
            "mustard_bottle",
            0.044681260642164065,
            0.7248648787004599,
            174.6271004587576,
        ),
        (
            "bleach_cleanser",
            -0.14230321541842714,
            1.0815165742463675,
            -18.032981606961076,
        ),
    ];
    let mut toml = "seed = 17138949821993672842\ntime_limit_s = 100\n".to_string();
    for (kind, x_m, y_m, yaw_deg) in objects {
        toml +=
            &format!("[[object]]\nkind = \"{kind}\"\nx = {x_m}\ny = {y_m}\nyaw_deg = {yaw_deg}\n");
    }
    let scene = Scene::from_toml(&toml, &blindgrasp_model::geometry::Cell::default()).unwrap();
    let on_its_way = |route: Option<CarryRoute>| {
        let mut map = Method::named("map").unwrap();
        map.config.motion.carry_route = route.unwrap_or(map.config.motion.carry_route);
        let result = run_method(&scene, &map);
        let first_placed = result.objects.iter().any(|o| o.outcome == Outcome::Placed);
        let bottle = &result.objects[3];
        let cause = bottle.problem.as_ref().map(|p| p.cause);
        (first_placed, bottle.outcome, cause)
    };
    // Within the 100 s the arm has not come to it yet: it stands.
    let (placed, outcome, cause) = on_its_way(None);
    assert!(placed);
    assert_eq!(outcome, Outcome::StandingOnTable, "{cause:?}");
    let (placed, _, cause) = on_its_way(Some(CarryRoute::Direct));
    assert!(placed);
    assert_eq!(cause, Some(Cause::KnockedOverDuringCarry));
}

/// Triples windex_bottle+bleach_cleanser+chips_can, repetition 9 (298feff): the spray bottle
/// in the far corner, lifted, could not go level to the basket; the tool turned where it rose
/// took the IK solution nearest in joints (pan and elbow flipped), looped up to 1.48 m and
/// back at 1.1 m/s, threw the bottle out and knocked the chips can over on the way. From
/// where it rose, the joints straight to over the basket carry it there.
#[test]
fn a_spray_bottle_from_the_far_corner_is_carried_to_the_basket_without_a_loop() {
    let toml = "seed = 502555230635560578\n\
        [[object]]\nkind = \"windex_bottle\"\nx = 0.24768227669096793\ny = 0.7487424043068893\nyaw_deg = -1.3804992467144839\n\
        [[object]]\nkind = \"bleach_cleanser\"\nx = -0.0011318195201331699\ny = 0.6022711273563316\nyaw_deg = 0.17059004373172204\n\
        [[object]]\nkind = \"chips_can\"\nx = -0.1998853271092979\ny = 0.5496794968299428\nyaw_deg = -1.9232097981967267\n";
    let scene = Scene::from_toml(toml, &blindgrasp_model::geometry::Cell::default()).unwrap();
    let result = run_method(&scene, &Method::named("map").unwrap());
    for object in &result.objects {
        assert_eq!(object.outcome, Outcome::Placed, "{:?}", object.problem);
    }
}

/// Triples windex_bottle+chips_can+mustard_bottle, repetition 8 (4fa54dd): let go upright at
/// the drop point, the spray bottle's trigger head fell onto the finger under it and the
/// bottle was thrown over the crate's near wall onto the floor. Leant towards the basket's
/// middle before the fingers open (`grasp.release_lean_rad`), it falls in.
#[test]
fn a_spray_bottle_leant_before_it_is_let_go_falls_into_the_basket() {
    let toml = "seed = 10720194904221550221\ntime_limit_s = 90\n\
        [[object]]\nkind = \"windex_bottle\"\nx = 0.2507866593271499\ny = 0.7489208867528094\nyaw_deg = 0.9250040200658544\n\
        [[object]]\nkind = \"chips_can\"\nx = 0.0004568946899502977\ny = 0.6018670425779191\nyaw_deg = 1.4803141566420903\n\
        [[object]]\nkind = \"mustard_bottle\"\nx = -0.19880498703877814\ny = 0.552309225953747\nyaw_deg = -1.995814204044302\n";
    let scene = Scene::from_toml(toml, &blindgrasp_model::geometry::Cell::default()).unwrap();
    let spray_bottle = |lean_rad: Option<f64>| {
        let mut map = Method::named("map").unwrap();
        map.config.grasp.release_lean_rad = lean_rad.unwrap_or(map.config.grasp.release_lean_rad);
        let result = run_method(&scene, &map);
        let bottle = result.objects[0].clone();
        (bottle.outcome, bottle.problem.map(|p| (p.cause, p.motion)))
    };
    assert_eq!(spray_bottle(None), (Outcome::Placed, None));
    let (outcome, problem) = spray_bottle(Some(0.0));
    assert_eq!(outcome, Outcome::OffTable);
    assert_eq!(
        problem,
        Some((Cause::LostFromGripper, Some(Motion::Gripper))),
    );
}

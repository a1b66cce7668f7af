//! The named methods — `paper`, `tuned`, `map`, `baseline` — as parameter sets, each value with the
//! paper's word or the reason for ours (docs/fidelity.md maps the paper's sentences to them),
//! and the TOML they are shown and overridden in.

use std::f64::consts::PI;

use nalgebra::{Point2, Point3, Vector2};
use serde::Serialize;

use blindgrasp_hardware::{JointMoveSettings, LinearMoveSettings};
use blindgrasp_model::params::{as_table, fingerprint, overlay, refuse_non_finite};
use blindgrasp_model::scene::MIN_REACH_M;
use blindgrasp_model::workcell::Workcell;

use crate::config::{
    AfterClearing, AfterFailedGrasp, AfterGivingUp, AlongAxis, ApproachSide, ApproachStop, Behind,
    CarryRoute, CentreEstimate, ConfigError, ForceFilter, FreeMoveWatch, FromAbove, GraspConfig,
    GraspFrom, GraspHeight, HoldCheck, KnownGround, LineSpacing, LocalizationConfig, MethodConfig,
    MotionConfig, OffTableTouches, OrthogonalOutOfReach, PadPoint, PanSpeed, ProbeHeight,
    ProbePoint, Release, RiseAfterContact, ScanConfig, ScanPattern, Search, SpanCheckStart,
    SpanFit, TopProbe, TravelRoute, WayBack, WideGrasp, WithoutSecondContact,
};
use crate::geometry::{GraspOffset, OrientedRect, grasp_offsets};

const DEG: f64 = PI / 180.0;

/// A method: a name and every parameter that makes it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Method {
    pub name: String,
    pub config: MethodConfig,
}

/// The names `Method::named` knows, in the order `--help` lists them.
pub const METHOD_NAMES: [&str; 4] = ["paper", "tuned", "map", "baseline"];

impl Method {
    pub fn named(name: &str) -> Option<Method> {
        let config = match name {
            "paper" => paper(),
            "tuned" => tuned(),
            "map" => map(),
            "baseline" => baseline(),
            _ => return None,
        };
        Some(Method {
            name: name.to_string(),
            config,
        })
    }

    /// This method with the parameters `text` (TOML, the shape `to_toml` prints) replaced. A
    /// table with a `kind` replaces the whole rule; any other table merges key by key.
    pub fn with_overrides(&self, text: &str, cell: &Workcell) -> Result<Method, ConfigError> {
        let method = Method {
            name: self.name.clone(),
            config: overlay(&self.config, text)?,
        };
        method.validate(cell)?;
        Ok(method)
    }

    /// Non-finite numbers anywhere, then the rules of [`MethodConfig::validate`] on `cell`.
    pub fn validate(&self, cell: &Workcell) -> Result<(), ConfigError> {
        refuse_non_finite(&toml::Value::Table(as_table(&self.config)?), "")?;
        self.config.validate(cell)
    }

    /// Every parameter, as the TOML `with_overrides` reads.
    pub fn to_toml(&self) -> String {
        toml::to_string(&self.config).expect("a method's parameters are plain TOML values")
    }

    /// A short stable fingerprint of the parameters (64-bit FNV-1a of `to_toml`, in hex): runs
    /// with the same hash ran the same parameters.
    pub fn parameters_hash(&self) -> String {
        fingerprint(&self.to_toml())
    }
}

/// The paper's method as published: wherever Section II states a rule, that rule; where it is
/// silent, the same choices as `tuned` (docs/fidelity.md).
pub fn paper() -> MethodConfig {
    let shared = tuned();
    MethodConfig {
        search: Search::Skin,
        localization: LocalizationConfig {
            // II-C: "points to the table in the height of the lowest point of the pad in
            // contact". Which point of the probe is not said; a robot program commands its
            // tool centre point, as the paper's commanded its end-effector's pose.
            probe_height: ProbeHeight::PadLowest {
                reference: ProbePoint::ToolCentre,
            },
            // II-C: "the effective width of the gripper side that faces the objects". How
            // tall the objects are is not said; the rule of the probe's height takes the
            // pad's lowest point for their top.
            line_spacing: LineSpacing::ProbeWidth {
                objects_top: PadPoint::Lowest,
            },
            // II-C: "p1 is discarded, and the process continues with the same starting and
            // ending position". Silent on how often: a second identical miss adds nothing the
            // first did not, so twice, then the next line.
            without_second_contact: WithoutSecondContact::RepeatLine { max_repeats: 2 },
            // II-D: c = r1 ∩ r2.
            centre_estimate: CentreEstimate::RayIntersection,
            ..shared.localization
        },
        grasp: GraspConfig {
            // II-D: "the grasp height is set to be the minimum height of the skin pad in
            // contact".
            height: GraspHeight::PadLowest,
            // II-D: the poses are tested in turn; nothing stops an approach early.
            approach_stop: ApproachStop::Never,
            // II-D: "distance behind the center (0 to 40 mm)", "from the point-of-view of the
            // gripper": beyond the centre as the gripper sees it, where the object's middle is
            // when the estimate falls short (the first line grazes the near flank).
            behind: Behind::AwayFromGripper,
            ..shared.grasp
        },
        ..shared
    }
}

/// Ours, going past the paper: `tuned` scanning with one low pan instead of descents, keeping
/// a map of the table (`crate::map`) that decides whether to look again, with detection that
/// follows the measured noise and a fresh localization after a grasp that did not hold; each
/// departure measured in BENCHMARKS.md ("The map method") and listed in docs/fidelity.md.
pub fn map() -> MethodConfig {
    let tuned = tuned();
    // tuned's scan.
    let tuned_scan = scan();
    MethodConfig {
        scan: Some(ScanConfig {
            // The map of an empty table's pan from 35° leaves the table's near right corner
            // (x > 0.1 m, y < 0.5 m) unswept, where the position grid has cans; from 14° the
            // pads sweep all of it from y = 0.2 m on, for 3 s more.
            pan_start_rad: 0.25,
            // Departure: the paper's objects stand at least 10 cm tall (assumption (iv)), the
            // stretched arm's pads 10.3 cm over the table; lying, the YCB objects stand 6.0
            // (the Windex's body) to 8.5 cm. Dipped 0.12 rad, the forearm's pads (0.75–1.2 m
            // out) sweep at 4.0 cm, the upper arm's at 5.4 cm 0.4 m out to 7.5 cm 0.25 m out,
            // the pads at the elbow at 2.0 cm, the robot's lowest over the table; 0.14 rad
            // takes the elbow's pads to 0.6 cm (`examples/scan_floors`).
            lowest_dip_rad: 0.12,
            // Departure: the paper descends at every pan step (Fig. 3), 15 descents of 4 s
            // each and most of an empty table's time. Lowered once, the arm pans over the
            // whole table at the descents' speed, so a pad's side meets an object as a pad's
            // underside met it, with the same stopping distance. It needs pads that sense
            // sideways: the paper's mounting did not (IV), the pads here, boxes bounding the
            // shells, do. A second pass, the other way, finds what the handling of an object
            // moved onto swept ground.
            pattern: ScanPattern::Pan {
                speed: tuned_scan.descent,
                max_passes: 2,
                // The objects' radii (3.3–5 cm) less the cushion's compression at the stop.
                side_depth_m: 0.03,
                // 1.3 cm at the nearest objects (0.25 m out), 6 cm at the forearm's end: past
                // the stop's overshoot and the cushion.
                resume_back_rad: 3.0 * DEG,
                // A surface point this near a localized object's centre is that object's: the
                // largest object's half diagonal, 7 cm, plus the estimate's error.
                explained_within_m: 0.10,
                // Departure: at 14–50° and 110–145° the table ends 0.5–0.85 m out along the
                // arm, and the pads beyond its edge meet nothing; there the pan turns up to
                // twice as fast, the farthest pad over the table no faster than the
                // forearm's end at the pattern's speed: 15.3 s instead of 19.0 s from 14° to
                // 145° at the moves' speeds. About 10° moves: the speed follows the table's
                // edge in ten moves, each start and stop under 0.1 s.
                speed_over_table: PanSpeed::FollowTable {
                    step_rad: 10.0 * DEG,
                },
            },
            // Departure: from the basket back to the pan by way of the home pose took two
            // joint moves (8.4 s of the one-object table's 92 s); one joint move takes 2.3 s,
            // taken where it passes no deeper under what the map allows than the way home.
            way_back: WayBack::DirectOverKnownGround(KnownGround {
                // As `explained_within_m`: the largest object's half diagonal (7 cm) and the
                // estimate's error.
                object_reach_m: 0.10,
                // No scene puts an object's centre nearer than 0.25 m (the grasps' least
                // reach), and none reaches farther from it than the 7 cm half diagonal.
                nothing_nearer_m: MIN_REACH_M - 0.07,
            }),
            ..tuned_scan
        }),
        grasp: GraspConfig {
            // Departure: the paper's refinements all approach from the orthogonal sweep's start
            // side. There, the approach start often lies on a neighbour or cannot be driven,
            // and the offsets that can be end in grasps on an edge that slip; approaching
            // from the other side, centred, comes second.
            offsets: {
                let mut offsets = grasp_offsets();
                offsets.insert(
                    1,
                    GraspOffset {
                        turn_rad: PI,
                        ..GraspOffset::NONE
                    },
                );
                offsets
            },
            // Departure: a grasp that failed has often pushed the object or turned it; the
            // offsets of the first estimate then aim at where it was. Probed again over a
            // square twice the largest object's half size (8 cm) the estimate is fresh.
            after_failure: AfterFailedGrasp::Relocalize {
                half_size_m: 0.08,
                max_times: 2,
            },
            // Departure: v2 runs from the side the pan has not reached yet, where a neighbour
            // may stand; the swept side is known clear of anything as tall as the pads' floor.
            approach_side: ApproachSide::Explored,
            // Departure: the width and the grip bit say the fingers stopped on something, not
            // that it comes along: fingers closed on an edge let it slip out as it is lifted.
            // The least load that counts is half the lightest object the cell handles (the
            // paper's are filled to 450–1000 g: 4.4 N), 4σ of the two means' difference at
            // the noise measured: at the UR10e's 3.6 N, 86 samples (a third of a second at
            // the control rate) each side; at twice that noise 343, capped at 1.5 s. 0.2 s
            // lets a stop's ringing die.
            hold_check: HoldCheck::Weigh {
                settle_s: 0.2,
                max_window_s: 1.5,
                min_weight_n: 2.2,
                sigmas: 4.0,
            },
            // Departure: across a box's corner the fingers hold two edges and the box pivots
            // between them. The two wood blocks `map` dropped on the way to the basket (its
            // campaign at f2882c3) closed at 9.9 and 11.1 cm and had tilted 8-16° in the
            // fingers before the carry began. Face-on, the block's 8.5 cm face closes at
            // 8.0-8.5 cm; every face-on grasp of the set stays below 9.75 cm but the bleach
            // bottle's widest (10.2 cm body: 10 of its 490 grasps, up to 9.9 cm), which are
            // tried turned too and come back to the first. 30° is the paper's largest turn
            // of the approach (II-D): from a corner grasp 15-45° off a face, one of the two
            // turns comes within 15° of one. (The pivot was found since to be the simulator's
            // stale contacts, eedee64: with them gone, a block held across a corner is carried
            // to the basket. Kept until an ablation says whether the turned grasp still pays.)
            wide_grasp: WideGrasp::TryTurned {
                wider_than_m: 0.0975,
                turn_rad: 30.0 * DEG,
            },
            // Departure: let go upright, the spray bottle's trigger head (1.75 cm over its
            // body's face) falls onto the finger under it: the RG6 opens 8 cm/s a finger, 1.3
            // cm in the 0.16 s the head takes to fall to the fingers, and the bottle, turned
            // over, is thrown over the crate's wall (28 of the 30 objects not placed in
            // triples at 4fa54dd). Leaning, the object falls away from the upper finger, onto
            // the lower one's face, and topples towards the basket's middle. 34°: turned 46°
            // the jaws no longer held the objects against the turn (triples table 8).
            release_lean_rad: 0.6,
            // Departure: an object given up on has most often been knocked over. Lying, every
            // YCB object's top is at most 9.5 cm up (the Windex on its side) and its middle
            // under 5 cm, below the lowest lateral grasp the arm reaches clear of the table
            // (7 cm); standing, the shortest is 19.1 cm (mustard). Midway between them, 14 cm,
            // tells the two apart; 1 cm keeps the fingertips off the mat.
            after_giving_up: AfterGivingUp::ProbeTop {
                lying_below_m: 0.14,
                fingertip_clearance_m: 0.01,
            },
            // Departure: the paper's objects stand (assumption (iv)); a lying one is below
            // every lateral grasp. The probe's landing on the estimate tells the two apart at
            // the same 14 cm, and the fingertips keep the same 1 cm off the mat. The fingers'
            // upper ends 1 cm over the top keep the RG6's body (wider than the stroke) off
            // it. Turned by 30°: an object lying up to 25 cm long and 7.5 cm across (the
            // chips can) fits the 15 cm stroke at 15° or less off square to it
            // (25 sin 15° + 7.5 cos 15° = 13.7 cm). Probed before the first grasp: probed
            // only after an empty close, five standing objects gain (68.4 against 65.7 %
            // placed), but with 30 % lying the lateral grasps then close on the lying ones and
            // lift nothing (132 against 66 weighings not held; 52.7 against 55.7 % placed,
            // BENCHMARKS.md).
            from: GraspFrom::AboveWhenLow(FromAbove {
                probe: TopProbe::BeforeFirstGrasp,
                side_from_top_m: 0.14,
                fingertip_clearance_m: 0.01,
                body_clearance_m: 0.01,
                turn_step_rad: 30.0 * DEG,
                // Departure: with 30 % lying, Algorithm 1's estimate on a lying object fell a
                // median 6–9 cm along its axis from its middle, 1–2 cm across (the 7145f46
                // campaign): near one end. The sweeps start the longest object (27 cm) and
                // the leading finger's 10.6 cm, and 2 cm more, from the estimate.
                // At its middle a 25 cm × 9.9 cm box 1 cm off fits the 15 cm stroke only
                // turned within 7° of its axis (25 sin θ + 9.9 cos θ ≤ 13); the first turn to
                // reach down by an end is within 15°. Steps of 5° come within 2.5°.
                // Ends farther apart than the tallest YCB object (the Windex bottle, 27 cm; the
                // random tables' boxes and cylinders stay within the YCB sizes) are two
                // objects' (19 of 131 middles with 30 % lying, most of them given up).
                along_axis: AlongAxis::EndsSwept {
                    reach_m: 0.40,
                    fine_turn_step_rad: 5.0 * DEG,
                    longest_object_m: 0.27,
                },
            }),
            ..tuned.grasp
        },
        localization: LocalizationConfig {
            // Departure: with the wrist's noise doubled every fixed threshold fires on noise
            // (single objects: 1 of 20 placed). 4σ of the filtered mean is what the 3 N
            // contact threshold is at the UR10e's noise through its 25-sample filter, so at
            // that noise nothing changes; half a second at rest gives σ to a few per cent.
            force_filter: ForceFilter::FromRestNoise {
                rest_s: 0.5,
                sigmas: 4.0,
            },
            // Departure: a finger that grazed a Windex bottle's flank and backed off ends
            // under its trigger head, and rising it tips the bottle over (all 10 shape runs
            // at yaw −90°). Watched, the rise stops before the bottle tips; a finger's
            // thickness further back it rises clear.
            rise_after_contact: RiseAfterContact::Watched {
                // Tipping the bottle by its head takes about 3.7 N (0.6 kg, its 3 cm
                // half base over the head's 4.75 cm reach): the contact threshold.
                force_n: tuned.localization.contact_force_n,
                retreat_m: 0.03,
                max_retreats: 3,
            },
            // Departure: 3 cm off a bottle's flank leaves the finger under its trigger head
            // (4.75 cm reach), and the rise lifts the bottle by it (44 of 210 shape runs
            // force-limit stopped, pushing it back down). Past the head, the rise meets
            // nothing; 0.6 s more per contact.
            back_off_m: 0.06,
            // Departure: a can in the row nearest the base (y = 0.3 m, x from −0.1 to 0.14 m)
            // has its middle out of the probe's reach (the elbow past its ±150° limit), and
            // the orthogonal sweep cannot run: 29 of the 31 position losses. The lines,
            // coming towards the base, did reach it; approached along them, so does the grasp.
            orthogonal_out_of_reach: OrthogonalOutOfReach::CentreFromLines,
            // Departure: in triples the two lines often touch two neighbours (fronts up to
            // 30 cm apart along the lines), and a 4 cm circle through them lies between the
            // two: the grasp then closes on an edge.
            span_fit: SpanFit::WithinDiameter,
            // Departure: the span check swept from the line's start, 0.3 m before the area's
            // middle, though only a contact within the diameter of the first counts: started
            // the diameter and the clearance before the first contact, it is shorter by what
            // the first line ran beyond that (the one-object table: from 5.4 s to 3.3 s).
            span_check_start: SpanCheckStart::NearFirstContact,
            ..tuned.localization
        },
        motion: MotionConfig {
            // Departure: rising, the empty tool has nothing above it; at the carry's speed
            // each rise to the travel height takes 0.8 s instead of 2.1 s.
            rise_speed_m_s: tuned.motion.carry.speed_m_s,
            // Departure: a joint move from the probe's tool-down pose to a grasp's lateral
            // start swings the gripper down through the space a 27 cm bottle fills (the
            // campaign at 081d1b5: 352 runs force-limit stopped, 328 with the Windex bottle).
            // The tallest object and 3 cm more must stay under the gripper; 5 cm steps find
            // the reorientation's height in a few tries.
            travel_route: TravelRoute::AboveObjects {
                clear_height_m: 0.30,
                raise_step_m: 0.05,
                max_height_m: 0.75,
            },
            // Departure: from beside the base the carry's line cannot be driven, and its
            // joint move dipped the held object's base to 11 cm over the table, through a
            // 19 cm bottle standing on the way (`experiment random --objects 5` at b34f13d:
            // 51 objects knocked over during another's carry, 37 of the carries from under
            // 0.46 m of the base's axis). The tallest object and 3 cm more stay under the held
            // object's base, as under the travel's gripper; held from the side, the object is
            // taken as tall as the tallest (27 cm), its top unknown where the probe cannot
            // reach: beside the base the forearm folds over the tool.
            carry_route: CarryRoute::HeldAboveObjects {
                clear_height_m: 0.30,
                held_height_m: 0.27,
                raise_step_m: 0.05,
                max_height_m: 0.75,
            },
            // Departure: no motion blind. 40 N is far over the wrist's noise and the tool's
            // inertia at travel speed, and over the heaviest object held (1.0 kg), and well
            // under the robot's 150 N protective stop; 20 cm up clears the tallest object
            // from a stop at the travel height.
            free_move_watch: FreeMoveWatch::SkinAndForce {
                force_n: 40.0,
                climb_m: 0.20,
            },
            ..tuned.motion
        },
        ..tuned
    }
}

/// Ours: the paper's pipeline with every departure measured (BENCHMARKS.md) and named here.
pub fn tuned() -> MethodConfig {
    MethodConfig {
        search: Search::Skin,
        scan: Some(scan()),
        localization: LocalizationConfig {
            // Departure: the paper probes at the pad's lowest point, near the object's top;
            // pushed that high, every object here topples before its resistance reaches a
            // detectable force (a 450 g can needs 0.7 N at its top, under the F/T noise).
            // Below r/μ ≈ 4.5 cm the objects slide instead and push back with μ·m·g ≥ 3.5 N.
            // The leading finger spans 0.5–7.7 cm.
            probe_height: ProbeHeight::Fixed { height_m: 0.04 },
            // The fingers open fully along the sweep so that one finger leads, alone, 10.6 cm
            // ahead of the tool centre and below the palm: what touches is thin and low.
            probe_opening_m: 0.15,
            // Departure: the leading finger is 2.5 cm wide and the narrowest object side 6 cm;
            // lines 8 cm apart cannot pass either side of an object, in a third of the lines.
            line_spacing: LineSpacing::Fixed { step_m: 0.08 },
            // Slow enough that the 50 ms force filter plus the stop push an object only
            // millimetres.
            sweep_speed_m_s: 0.05,
            // ~4σ of the filtered UR10e noise, above the tool's own inertia (1.2 N at
            // 1.2 m/s²), below the sliding resistance of the lightest object (3.5 N).
            contact_force_n: 3.0,
            // The area bounds where objects' centres can be, and an object reaches out by up
            // to 5 cm.
            sweep_clearance_m: 0.07,
            // A typical object radius past the finger's lead, to cross the object's middle.
            orthogonal_depth_beyond_lead_m: 0.04,
            // Departure: a p1 the orthogonal sweep cannot confirm was a graze on the object's
            // flank; the next line runs nearer its middle.
            without_second_contact: WithoutSecondContact::NextLine,
            // The paper has no other case: an orthogonal sweep it cannot drive is one that
            // found nothing.
            orthogonal_out_of_reach: OrthogonalOutOfReach::AsNothingFound,
            // Departure, measured on the five objects at (0, 0.6): the ray intersection was
            // 58–86 mm off and cleared 4 of 10 runs; this 8–27 mm, 40 of 40.
            centre_estimate: CentreEstimate::SurfacesPlusRadius {
                radius_m: 0.04,
                refinements: 1,
                // Past a centre that is off by up to the radius plus the finger's half width.
                refinement_overrun_m: 0.10,
            },
            // Measured on single objects, where two lines' contacts are one object's.
            span_fit: SpanFit::AnyTwo,
            // Every line alike.
            span_check_start: SpanCheckStart::LineStart,
            // Twice the contact force: coming down, the tool's own deceleration reads on the
            // same axis.
            landing_force_n: 6.0,
            // A landing means something stands under the start: a hand's width back, up to
            // three times.
            landing_retreat_m: 0.05,
            max_landing_retreat_m: 0.15,
            // Fine enough to find the edge of reach within a few tries.
            unreachable_start_step_m: 0.02,
            unreachable_end_step_m: 0.03,
            min_sweep_length_m: 0.05,
            // Off the object before rising, so the fingers do not drag it along.
            back_off_m: 0.03,
            back_off_speed_m_s: 0.05,
            // The thresholds above assume the UR10e's noise through the sensor's filter.
            force_filter: ForceFilter::Sensor,
            rise_after_contact: RiseAfterContact::Blind,
        },
        grasp: GraspConfig {
            // Departure: at the pad's lowest point, near the object's top, the RG6's 25 mm
            // finger pads find little to hold; 10 cm below it (below the bottles' necks and
            // the Windex head), never lower than 8 cm: lower than about 7 cm a lateral grasp
            // cannot be reached without a link in the table (IK over the workspace).
            height: GraspHeight::BelowPad {
                depth_m: 0.10,
                min_height_m: 0.08,
            },
            // RG6: up to 120 N; a third of it holds every object firmly.
            force_n: 40.0,
            approach_distance_m: 0.20,
            approach_speed_m_s: 0.1,
            // Departure: the palm meeting the object (an estimate past its centre) ends the
            // approach; pushed on, the object slides out of the jaws or turns across them.
            approach_stop: ApproachStop::ForceAgainst { force_n: 3.0 },
            min_grip_width_m: 0.02,
            // The paper gives only the ranges (0–40 mm behind, ±45 mm, ±30°).
            offsets: grasp_offsets(),
            // Ours: towards the gripper, as before the paper's direction was a parameter; the
            // palm's stop on contact (`approach_stop`) ends a deeper approach on the object
            // anyway. Both ways measured in BENCHMARKS.md ("The paper's unstated choices").
            behind: Behind::TowardsGripper,
            // II-D: "if the initial grasp fails, we test several grasp poses G_i".
            after_failure: AfterFailedGrasp::NextOffset,
            // II-D: "the initial approach vector is identical to v2".
            approach_side: ApproachSide::AlongV2,
            // II-D: the grasp "succeeds" on the width and the grip signal at the close.
            hold_check: HoldCheck::Trust,
            // II-D: the width at the close only says that something is between the fingers.
            wide_grasp: WideGrasp::Lift,
            // II-D is silent on an object every grasp failed on: the scan goes on.
            after_giving_up: AfterGivingUp::MoveOn,
            // II-D: from the side.
            from: GraspFrom::Side,
            lift_m: 0.15,
            // Over the basket, 0.45 m up, 5 cm short of its middle (y 0.90) towards the table:
            // the carry line keeps the tallest object (27 cm) held at 10 cm clear of the
            // robot's base and the other objects.
            drop_point: Point3::new(0.75, 0.85, 0.45),
            // II-D is silent on how: the gripper opens at the drop point, the object upright.
            release: Release::AtDropPoint,
            release_lean_rad: 0.0,
            // A dropped object falls the 0.45 m in 0.3 s.
            release_wait_s: 0.5,
        },
        motion: MotionConfig {
            // URScript defaults.
            travel: JointMoveSettings::default(),
            carry: LinearMoveSettings {
                speed_m_s: 0.5,
                accel_m_s2: 0.8,
            },
            travel_height_m: 0.36,
            descend_speed_m_s: 0.15,
            // As the descents, as before this was a parameter of its own.
            rise_speed_m_s: 0.15,
            // The clearance check of every planned motion keeps links off the table; this
            // only filters IK solutions.
            min_arm_clearance_m: 0.0,
            travel_route: TravelRoute::Direct,
            carry_route: CarryRoute::Direct,
            free_move_watch: FreeMoveWatch::Blind,
        },
    }
}

/// The rough scan is not described numerically by the paper; both skin methods use this.
fn scan() -> ScanConfig {
    ScanConfig {
        // Pan 90° points along +y; 35°…145° sweeps the arm over every reachable point of the
        // table (x ±0.43 m from y ≈ 0.25 m on), the forearm's pads reaching past its sides.
        pan_start_rad: 35.0 * DEG,
        pan_end_rad: 145.0 * DEG,
        // The pads near the elbow clear the tallest object (27 cm) by 4 cm at 0.6 m from the
        // base; sideways moves also stop on a touch.
        raise_rad: 0.5,
        // The arm horizontal: its pads 10.3 cm over the table (the paper's 10 cm safety
        // height, assumption (iv)).
        lowest_raise_rad: 0.0,
        lowest_dip_rad: 0.0,
        // The stop takes up to one skin period plus the latency (≈ 53 ms) and a deceleration;
        // 0.12 rad/s keeps the overshoot at the forearm's end (1.1 m out) under the 15–20 mm
        // of the air cushion.
        descent: JointMoveSettings {
            speed_rad_s: 0.12,
            accel_rad_s2: 2.8,
        },
        max_touches_per_move: 3,
        // II-C: "slightly inflated"; a typical object radius.
        pad_margin_m: 0.04,
        // Fig. 3: descents.
        pattern: ScanPattern::Descents {
            // The stretched arm's pads sense a strip 13–15 cm wide; an object at least 6 cm
            // across is under some descent if the strips' gaps at the farthest pad (1.24 m
            // from the base) stay below 13 + 6 cm: ≤ 8.8°.
            pan_step_rad: 8.0 * DEG,
            // Fig. 3: on to the next step.
            after_clearing: AfterClearing::NextStep,
        },
        // II-B: every touch is searched.
        off_table_touches: OffTableTouches::Searched,
        // The paper is silent: by way of the home pose, a safe pose between the stretched arm
        // and the tool's poses over the table.
        way_back: WayBack::ViaHome,
    }
}

/// The paper's baseline (II-E): "the same as the precise localization in II-C, but now the
/// explored area is the entire table", with the F/T sensitivity lowered.
pub fn baseline() -> MethodConfig {
    let paper = paper();
    MethodConfig {
        search: Search::WholeTable {
            // The table within reach: x ±0.40 m, y 0.25…1.05 m.
            area: OrientedRect {
                centre: Point2::new(0.0, 0.65),
                rear: Vector2::y(),
                half_length_m: 0.40,
                half_width_m: 0.40,
            },
            // After an object is cleared the same line runs again (another may stand on it).
            max_finds_per_line: 3,
            // Assumption (iv): the objects are taller than the 10 cm safety height.
            min_object_height_m: 0.10,
        },
        localization: LocalizationConfig {
            // No pad, no pad height: the height where every object slides instead of
            // toppling (see `tuned`).
            probe_height: ProbeHeight::Fixed { height_m: 0.04 },
            // III-A: "we needed to decrease the sensitivity of the F/T sensor to avoid false
            // detection during long Cartesian-linear movements".
            contact_force_n: 4.0,
            ..paper.localization
        },
        grasp: GraspConfig {
            // No pad height: below every neck and within every body (19–27 cm tall objects).
            height: GraspHeight::Fixed { height_m: 0.10 },
            ..paper.grasp
        },
        // No skin, no scan.
        scan: None,
        ..paper
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cell() -> Workcell {
        Workcell::default()
    }

    #[test]
    fn every_named_method_is_valid_and_round_trips_through_its_toml() {
        for name in METHOD_NAMES {
            let method = Method::named(name).unwrap();
            method.validate(&cell()).unwrap();
            let again = method.with_overrides(&method.to_toml(), &cell()).unwrap();
            assert_eq!(again, method, "{name}");
            assert_eq!(again.parameters_hash(), method.parameters_hash());
        }
        let hashes: std::collections::HashSet<_> = METHOD_NAMES
            .iter()
            .map(|n| Method::named(n).unwrap().parameters_hash())
            .collect();
        assert_eq!(hashes.len(), METHOD_NAMES.len());
    }

    #[test]
    fn an_override_replaces_one_value_or_a_whole_rule() {
        let paper = Method::named("paper").unwrap();
        let changed = paper
            .with_overrides(
                "[localization]\ncontact_force_n = 5.5\n\
                 [localization.probe_height]\nkind = \"fixed\"\nheight_m = 0.05\n",
                &cell(),
            )
            .unwrap();
        assert_eq!(changed.config.localization.contact_force_n, 5.5);
        assert_eq!(
            changed.config.localization.probe_height,
            ProbeHeight::Fixed { height_m: 0.05 }
        );
        assert_eq!(changed.config.grasp, paper.config.grasp);
        assert_ne!(changed.parameters_hash(), paper.parameters_hash());
    }

    #[test]
    fn bad_overrides_name_the_field() {
        let paper = Method::named("paper").unwrap();
        let error = |text: &str| paper.with_overrides(text, &cell()).unwrap_err().to_string();
        assert!(error("[grasp]\nforse_n = 3.0").starts_with("grasp.forse_n: unknown"));
        assert!(
            error("[localization]\nsweep_speed_m_s = \"fast\"")
                .starts_with("localization.sweep_speed_m_s: ")
        );
        assert!(
            error("[localization]\nsweep_speed_m_s = nan")
                .starts_with("localization.sweep_speed_m_s: must be a finite")
        );
        assert!(
            error("[localization.line_spacing]\nkind = \"fixed\"\nstep_m = 0.0")
                .starts_with("localization.line_spacing.step_m: must be positive")
        );
        assert!(
            error("[scan.pattern]\npan_step_rad = 0.0")
                .starts_with("scan.pattern.pan_step_rad: must be positive")
        );
        assert!(
            error("[scan.pattern]\npan_step_rad = 1e-9")
                .starts_with("scan.pattern.pan_step_rad: 1.000e-9 makes more")
        );
        let unknown_rule = error("[localization.probe_height]\nkind = \"high\"");
        assert!(
            unknown_rule.starts_with("localization.probe_height.kind: unknown variant `high`"),
            "{unknown_rule}"
        );
        assert!(error("[grasp\nforce_n = 1").starts_with("line 1: "));
        let map = Method::named("map").unwrap();
        let map_error = |text: &str| map.with_overrides(text, &cell()).unwrap_err().to_string();
        assert!(
            map_error("[grasp.hold_check]\nmax_window_s = 0.0")
                .starts_with("grasp.hold_check.max_window_s: must be positive")
        );
        assert!(
            map_error("[grasp.after_giving_up]\nlying_below_m = -0.1")
                .starts_with("grasp.after_giving_up.lying_below_m: must be positive")
        );
        let into_table = map_error("[scan]\nlowest_dip_rad = 0.2");
        assert!(
            into_table.starts_with("scan.lowest_dip_rad: puts the lowered arm 0.0"),
            "{into_table}"
        );
        let no_turn = map_error("[grasp.from]\nturn_step_rad = 0.0");
        assert!(
            no_turn.starts_with("grasp.from.turn_step_rad: must be positive"),
            "{no_turn}"
        );
        let swept = |reach_m: f64, fine_rad: f64| {
            map_error(&format!(
                "[grasp.from.along_axis]\nkind = \"ends_swept\"\nreach_m = {reach_m}\n\
                 fine_turn_step_rad = {fine_rad}\nlongest_object_m = 0.27"
            ))
        };
        let no_reach = swept(0.0, 0.1);
        assert!(
            no_reach.starts_with("grasp.from.along_axis.reach_m: must be positive"),
            "{no_reach}"
        );
        let coarse = swept(0.4, 1.0);
        assert!(
            coarse.starts_with("grasp.from.along_axis.fine_turn_step_rad: must be within 0.."),
            "{coarse}"
        );
        assert!(
            map_error("[motion.travel_route]\nkind = \"direct\"")
                .starts_with("scan.way_back: direct_over_known_ground needs motion.travel_route")
        );
        assert!(
            map_error("[scan.way_back]\nnothing_nearer_m = 0.3")
                .starts_with("scan.way_back.nothing_nearer_m: must be within 0..0.25")
        );
        assert!(
            map_error("[localization.span_fit]\nkind = \"any_two\"")
                .starts_with("localization.span_check_start: near_first_contact skips only")
        );
        assert!(
            error("[localization]\nspan_check_start = \"near_first_contact\"")
                .starts_with("localization.span_check_start: near_first_contact is read only by")
        );
        for message in [
            error("[grasp]\nforse_n = 3.0"),
            error("[grasp\nforce_n = 1"),
        ] {
            assert!(!message.contains('\n'), "{message}");
        }
        let baseline = Method::named("baseline").unwrap();
        let pad = baseline
            .with_overrides(
                "[localization.probe_height]\nkind = \"pad_lowest\"",
                &cell(),
            )
            .unwrap_err();
        assert_eq!(pad.field, "localization.probe_height");
    }
}

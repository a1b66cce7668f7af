//! Every parameter of a method, as data: the types, and what makes a set of them valid.
//!
//! The values of the named methods, with the paper's value or the reason for ours, are in
//! [`crate::presets`]; `blindgrasp method show NAME` prints them as TOML, and a TOML file of
//! the same shape overrides any of them ([`crate::presets::Method::with_overrides`]).

use nalgebra::Point3;
use serde::{Deserialize, Serialize};

use blindgrasp_hardware::{JointMoveSettings, LinearMoveSettings};
use blindgrasp_model::ur10e::ScanArm;
use blindgrasp_model::workcell::Workcell;

use crate::geometry::{GraspOffset, OrientedRect};

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MethodConfig {
    /// How objects are found before Algorithm 1 pins them down.
    pub search: Search,
    /// The skin's rough scan; a whole-table search has none.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub scan: Option<ScanConfig>,
    pub localization: LocalizationConfig,
    pub grasp: GraspConfig,
    pub motion: MotionConfig,
}

/// Where Algorithm 1 runs.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum Search {
    /// The paper's method (II-B, II-C): the skin's rough scan; Algorithm 1 in the touched
    /// pad's footprint.
    Skin,
    /// The paper's baseline (II-E): no skin; Algorithm 1 over `area`. After each object it
    /// clears, the same line is swept again, at most `max_finds_per_line` times. Without a
    /// touched pad to say how tall objects are, they are assumed at least
    /// `min_object_height_m` tall (the paper's assumption (iv)).
    WholeTable {
        area: OrientedRect,
        max_finds_per_line: usize,
        min_object_height_m: f64,
    },
}

/// The whole-body rough scan (paper II-B, Fig. 3).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScanConfig {
    /// First (rightmost, +x) and last pan angle of the stretched arm.
    pub pan_start_rad: f64,
    pub pan_end_rad: f64,
    /// Shoulder raise of the stretched arm between descents, and at the descent's bottom.
    pub raise_rad: f64,
    pub lowest_raise_rad: f64,
    /// At the descent's bottom the upper arm dips this much more and the elbow bends back as
    /// much (`ScanArm`): the forearm stays level, nearer the table (absent in older records:
    /// 0, the arm stretched).
    #[serde(default)]
    pub lowest_dip_rad: f64,
    pub descent: JointMoveSettings,
    /// Touches met while getting back to a scan pose before it is reached without watching.
    pub max_touches_per_move: usize,
    /// Inflation of the touched pad's footprint (II-C: "slightly inflated").
    pub pad_margin_m: f64,
    /// How the stretched arm moves over the table.
    pub pattern: ScanPattern,
    /// What a touch whose area lies wholly off the table is (absent in older records:
    /// searched).
    #[serde(default)]
    pub off_table_touches: OffTableTouches,
    /// How the arm gets back to a scan pose from the probe or the basket (absent in older
    /// records: by way of the home pose).
    #[serde(default)]
    pub way_back: WayBack,
}

impl ScanConfig {
    /// The arm between descents and passes.
    pub fn raised(&self) -> ScanArm {
        ScanArm::stretched(self.raise_rad)
    }

    /// The arm at the descent's bottom, as it pans.
    pub fn lowered(&self) -> ScanArm {
        ScanArm {
            raise_rad: self.lowest_raise_rad,
            dip_rad: self.lowest_dip_rad,
        }
    }
}

/// The way from where an object's handling left the arm (over the basket, or the probe at the
/// travel height) back to the stretched arm of the scan.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum WayBack {
    /// By way of the home pose, folded above the table (the paper is silent).
    #[default]
    ViaHome,
    /// Ours: one joint move where no part of the robot (its pads first) passes deeper under
    /// what the map allows over the table (`KnownGround`) than on the way by the home pose
    /// (`Session::depth_under_known_ground_m`; `motion.travel_route`'s clear height where the
    /// map knows nothing); by way of the home pose otherwise. Judged again from wherever a
    /// touch on the way, and its search, left the arm.
    DirectOverKnownGround(KnownGround),
}

/// What the map is taken to know of the ground a way passes over (`TableMap::known_top_at`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct KnownGround {
    /// Within this of an object localized and still on the table, nothing is known.
    pub object_reach_m: f64,
    /// Within this of the base's axis nothing stands.
    pub nothing_nearer_m: f64,
}

/// A pad's touch whose area to search lies wholly off the table.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum OffTableTouches {
    /// The paper: every touch is searched.
    #[default]
    Searched,
    /// Ours: it is what the basket holds (or the cell), not an object to clear; the scan goes
    /// on past it.
    Passed,
}

/// The motion that looks for objects with the skin.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum ScanPattern {
    /// The paper (Fig. 3): at every `pan_step_rad` from `pan_start_rad` to `pan_end_rad`, the
    /// arm descends from `raise_rad` to `lowest_raise_rad` at `descent`; `after_clearing`
    /// says what follows a descent that touched, once its object is handled.
    Descents {
        pan_step_rad: f64,
        after_clearing: AfterClearing,
    },
    /// Ours: the arm, lowered to `lowest_raise_rad`, pans from `pan_start_rad` to
    /// `pan_end_rad` at `speed` in one motion, watching every pad: an object taller than the
    /// pads' floor meets the side of a pad. Once a touch's object is handled the arm comes
    /// down again `resume_back_rad` back from where it stopped, on ground it has swept (the
    /// pads would come down on what stands beside them where they stopped), and pans on; if
    /// nothing was placed, it comes down at the first pan where no pad is over the touched
    /// area. While a pass touched more than once, or the table map holds what the method has
    /// not dealt with — an object left behind, or a surface felt farther than
    /// `explained_within_m` from every object it localized — another runs the other way, up to
    /// `max_passes` in all. An object met by a pad's leading side has its centre about
    /// `side_depth_m` beyond that side: the area searched is the pad's length, and
    /// `scan.pad_margin_m` either side of that line across.
    Pan {
        speed: JointMoveSettings,
        max_passes: usize,
        side_depth_m: f64,
        resume_back_rad: f64,
        explained_within_m: f64,
        speed_over_table: PanSpeed,
    },
}

/// How fast the lowered arm pans.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum PanSpeed {
    /// At the pattern's `speed` all the way.
    Constant,
    /// Ours: in moves of `step_rad`, each as fast as keeps the farthest pad over the table no
    /// faster than `speed` moves the farthest pad of all (the speed was chosen for that pad's
    /// stopping distance); never slower than `speed`. Where the table ends nearer the base
    /// than the arm reaches, the pads beyond its edge meet nothing, and the arm turns faster.
    /// The descent that lowers the arm for a pan, at `scan.descent`, follows the table the
    /// same way at the pan where it comes down.
    FollowTable { step_rad: f64 },
}

/// What the scan does at a pan where a descent touched, once that object was handled.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum AfterClearing {
    /// The paper (Fig. 3): "returns to the position before the downward movement and
    /// continues to the next step sideways".
    NextStep,
    /// Descends again at the same pan, up to `max_repeats` more times while descents there
    /// keep touching: an object the cleared one stood over (nearer the base, or taller) may
    /// have stopped the descent before the pads reached another one.
    DescendAgain { max_repeats: usize },
}

impl AfterClearing {
    /// Descents at one pan, at most.
    pub fn max_descents(self) -> usize {
        match self {
            AfterClearing::NextStep => 1,
            AfterClearing::DescendAgain { max_repeats } => 1 + max_repeats,
        }
    }
}

/// The height the probe sweeps at.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum ProbeHeight {
    /// The paper (II-C): the probe "points to the table in the height of the lowest point of
    /// the pad in contact", `reference` being the probe's point at that height (the paper
    /// does not say which).
    PadLowest {
        #[serde(default)]
        reference: ProbePoint,
    },
    /// The tool centre at this height above the table.
    Fixed { height_m: f64 },
}

/// Which point of the tool-down probe a height refers to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ProbePoint {
    /// The tool centre point, which a robot program commands (the RG6's finger pads'
    /// middle): the fingertips reach half a finger lower.
    #[default]
    ToolCentre,
    /// The fingertips: the tool centre half a finger higher.
    Fingertips,
}

/// A point of the touched pad at the detection, as the objects' top.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PadPoint {
    /// The pad's lowest point: what the pad came down on is at least that high.
    #[default]
    Lowest,
    /// The pad's highest point: a tilted pad may have met the object anywhere on its face.
    Highest,
}

/// The distance between neighbouring sweep lines.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum LineSpacing {
    /// The paper: "the effective width of the gripper side that faces the objects": the
    /// widest part of the probe, across the sweep, that reaches below the objects' tops, so
    /// that the lines tile the area. The paper does not say how tall it takes the objects to
    /// be: `objects_top` is the touched pad's point taken as their top (at its lowest point
    /// only the fingers reach below it).
    ProbeWidth {
        #[serde(default)]
        objects_top: PadPoint,
    },
    Fixed {
        step_m: f64,
    },
}

/// What Algorithm 1 does when the orthogonal sweep finds nothing.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum WithoutSecondContact {
    /// The paper: p1 is discarded "and the process continues with the same starting and
    /// ending position", here at most `max_repeats` times before the next line.
    RepeatLine { max_repeats: usize },
    /// The next line.
    NextLine,
}

/// What Algorithm 1 does when the arm cannot drive the orthogonal sweep at all (an object
/// near the base: the line through its middle needs the elbow past its limit).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum OrthogonalOutOfReach {
    /// As if it had found nothing (`without_second_contact`): the paper has no other case.
    AsNothingFound,
    /// Ours (with `SurfacesPlusRadius`; refused beside `RayIntersection`, which has no
    /// circle): the centre from the lines alone — the span's circle
    /// when both touched, else the touching line's front plus `radius_m` — and the grasp
    /// approaches along the lines, the way the probe could reach.
    CentreFromLines,
}

/// Which two contacts of neighbouring lines `SurfacesPlusRadius` fits one circle through
/// (`WithinDiameter` is refused beside `RayIntersection`, which never reads it).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum SpanFit {
    /// Any two (measured on single objects).
    AnyTwo,
    /// Ours: only two whose fronts lie within the circle's diameter along the lines; farther
    /// apart they are two objects, and the first line's contact goes on alone.
    WithinDiameter,
}

/// How the centre of an object follows from the contacts of Algorithm 1.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum CentreEstimate {
    /// The paper (II-D): the intersection of the rays p1 + s·v1 and p2 + s·v2, p the tool
    /// centre at each contact.
    RayIntersection,
    /// Ours: the next sweep line runs too; if it also touches, a circle of `radius_m` through
    /// the two contacts places the centre and the orthogonal sweep runs through it, and the
    /// centre is the surface it found plus `radius_m`. If only one line touches,
    /// `refinements` sweeps through the estimate, alternately along v1 and v2, each fix one
    /// coordinate from the surface found plus `radius_m`; they run `refinement_overrun_m` past
    /// the estimate.
    SurfacesPlusRadius {
        radius_m: f64,
        refinements: usize,
        refinement_overrun_m: f64,
    },
}

/// Precise localization with the wrist force sensor (Algorithm 1) and the probe sweeps it
/// runs.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LocalizationConfig {
    pub probe_height: ProbeHeight,
    /// Opening of the fingers along the sweep: one finger leads.
    pub probe_opening_m: f64,
    pub line_spacing: LineSpacing,
    pub sweep_speed_m_s: f64,
    /// Force against the motion that means contact.
    pub contact_force_n: f64,
    /// How far outside the area the sweeps start and end, beyond the finger's lead.
    pub sweep_clearance_m: f64,
    /// The orthogonal sweep runs this much more than the finger's lead nearer the base than
    /// p1's tool centre.
    pub orthogonal_depth_beyond_lead_m: f64,
    pub without_second_contact: WithoutSecondContact,
    pub orthogonal_out_of_reach: OrthogonalOutOfReach,
    pub centre_estimate: CentreEstimate,
    pub span_fit: SpanFit,
    /// A descent to a sweep's start stops on this force: the probe landed on something.
    pub landing_force_n: f64,
    /// After a landing the start moves this far back along the line, and at most
    /// `max_landing_retreat_m` behind the first landing.
    pub landing_retreat_m: f64,
    pub max_landing_retreat_m: f64,
    /// A start the arm cannot reach moves this far along the line; an end it cannot reach
    /// comes this much nearer the start.
    pub unreachable_start_step_m: f64,
    pub unreachable_end_step_m: f64,
    /// A sweep shorter than this is not run.
    pub min_sweep_length_m: f64,
    /// After a contact the probe backs off this far, at this speed, before it rises.
    pub back_off_m: f64,
    pub back_off_speed_m_s: f64,
    /// How the wrist force is averaged for every force stop of the method.
    pub force_filter: ForceFilter,
    /// What the probe's rise after a contact watches.
    pub rise_after_contact: RiseAfterContact,
    /// Where the span check's line starts (absent in older records: at the line's start).
    #[serde(default)]
    pub span_check_start: SpanCheckStart,
}

/// Where the line after the one that touched (`SweepRole::SpanCheck`) starts.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum SpanCheckStart {
    /// Where every line starts, beyond the area's far edge.
    #[default]
    LineStart,
    /// Ours (with `SpanFit::WithinDiameter`): the tool centre the circle's diameter and the
    /// sweeps' clearance before where the first line touched. A contact earlier than the
    /// diameter before it is another object's, which the check would not count; the way there
    /// is sweeping nothing the rule reads.
    NearFirstContact,
}

/// The probe's rise from beside an object it touched.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum RiseAfterContact {
    /// Straight up, watching nothing (the paper is silent).
    Blind,
    /// Ours: the rise, at `motion.descend_speed_m_s`, stops when the wrist feels `force_n`
    /// against it: the finger has caught an overhang (a bottle's head) and is lifting the
    /// object. The probe goes back down,
    /// `retreat_m` further back the way the sweep came, and rises again, at most
    /// `max_retreats` times.
    Watched {
        force_n: f64,
        retreat_m: f64,
        max_retreats: usize,
    },
}

/// The mean the force stops (sweep contacts, landings, the grasp's approach) compare with
/// their thresholds.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum ForceFilter {
    /// The sensor's own filter, whatever the noise: the paper's fixed thresholds.
    Sensor,
    /// Ours: before anything else the arm rests `rest_s` and the method measures the wrist's
    /// noise per sample, σ (the largest of the three axes). Every force stop then averages
    /// over the fewest samples n, at least the sensor's own, that keep the smallest force
    /// threshold `sigmas` times σ/√n.
    FromRestNoise { rest_s: f64, sigmas: f64 },
}

/// The grasp's height above the table.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum GraspHeight {
    /// The paper: "the minimum height of the skin pad in contact".
    PadLowest,
    /// `depth_m` below the pad's lowest point, but not below `min_height_m`.
    BelowPad {
        depth_m: f64,
        min_height_m: f64,
    },
    Fixed {
        height_m: f64,
    },
}

/// What ends the lateral approach before the grasp pose.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum ApproachStop {
    /// The approach runs to the grasp pose.
    Never,
    /// The force against the approach exceeds `force_n` (the palm met the object).
    ForceAgainst { force_n: f64 },
}

/// The side the lateral grasps approach from.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum ApproachSide {
    /// The paper (II-D): along v2, the orthogonal sweep's direction.
    AlongV2,
    /// Ours: along v2 or against it, whichever way in (the open gripper's width, from the
    /// approach's start to the estimate) the table map knows more of as swept.
    Explored,
}

/// The direction of the paper's "distance behind the center (0 to 40 mm)", "from the
/// point-of-view of the gripper" (II-D): the paper does not draw it in its text.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Behind {
    /// Back along the approach, towards the gripper: the jaws close nearer the side they came
    /// from.
    #[default]
    TowardsGripper,
    /// On along the approach, away from the gripper: what lies behind the centre as the
    /// gripper sees it.
    AwayFromGripper,
}

/// What follows a lateral grasp that reached its pose and did not hold.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum AfterFailedGrasp {
    /// The paper (II-D): the next pose of the list, offset from the first estimate.
    NextOffset,
    /// Ours: the object may have moved, so Algorithm 1 runs again at the probe height over a
    /// square `half_size_m` either side of the last estimate, and the list starts again at
    /// the new estimate; at most `max_times` per object. Finding nothing there ends the
    /// grasping: nothing stands at the probe's height.
    Relocalize { half_size_m: f64, max_times: usize },
}

/// Whether a grasp that closed on something is trusted, or weighed once lifted.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum HoldCheck {
    /// The paper (II-D): the width and the grip bit at the close decide.
    #[default]
    Trust,
    /// Ours: the wrist's mean vertical force at rest (after `settle_s`), at the approach's
    /// start and again after the lift, each over as many samples as put `min_weight_n` at
    /// `sigmas` times the noise of the two means' difference, at the noise measured at rest
    /// (at most `max_window_s`; all of it when the noise was not measured). Held if the load
    /// rose by at least `min_weight_n` (midway between nothing and the lightest object, so
    /// that both mistakes are equally far); otherwise the gripper opens where it is and the
    /// grasp counts as not held.
    Weigh {
        settle_s: f64,
        max_window_s: f64,
        min_weight_n: f64,
        sigmas: f64,
    },
}

/// What follows a grasp that closed wider than any object's face.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum WideGrasp {
    /// The paper (II-D): a grasp that closed on something is lifted, whatever its width.
    #[default]
    Lift,
    /// Ours: a grasp closed wider than `wider_than_m` is taken as across a box's corner
    /// (held on two edges, the box pivots between them and falls out on the carry). The grasp
    /// is tried again turned by `turn_rad` each way about the same centre; the first turned
    /// one at most `wider_than_m` wide is lifted, else the narrowest of the three (closed
    /// again if it was not the last).
    TryTurned { wider_than_m: f64, turn_rad: f64 },
}

/// What the method does where it gave up on an object.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum AfterGivingUp {
    /// The paper: nothing; the scan goes on.
    #[default]
    MoveOn,
    /// Ours: the probe, fingers closed and pointing down, comes down on the last estimate
    /// until it lands (or its fingertips are `fingertip_clearance_m` over the table), which
    /// gives the object's top; a top under `lying_below_m` is an object lying down, which no
    /// lateral grasp holds, and it is reported as such instead of looked for again.
    ProbeTop {
        lying_below_m: f64,
        fingertip_clearance_m: f64,
    },
}

/// Which way the grasps come at an object.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum GraspFrom {
    /// The paper (II-D): from the side, the jaws parallel to the table.
    #[default]
    Side,
    /// Ours: where `FromAbove::probe` says, the closed probe comes down on the estimate for
    /// the object's top (as `AfterGivingUp::ProbeTop`'s does); an object whose top it finds
    /// under `FromAbove::side_from_top_m` — lying, or too low for the lateral grasp — is
    /// grasped from above.
    AboveWhenLow(FromAbove),
}

/// When the top is probed for `GraspFrom::AboveWhenLow`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TopProbe {
    /// Before the first grasp, on every object.
    BeforeFirstGrasp,
    /// After the first lateral grasp that closed on nothing (fingers over a low object's top
    /// close so), once an object: one grasped at once is never probed.
    AfterEmptyClose,
}

/// The grasp from above: the tool pointing down over the estimate, the open fingers come
/// down across it; where they land on the object (it is longer than the stroke that way),
/// they rise and turn by `turn_step_rad`, up to half a turn; where they reach the grasp height,
/// they close, and the lift is weighed and carried as a lateral one is.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FromAbove {
    pub probe: TopProbe,
    /// A top under this is grasped from above.
    pub side_from_top_m: f64,
    /// The top probe, and the grasp's way down, keep the fingertips this far over the table.
    pub fingertip_clearance_m: f64,
    /// The fingers' upper ends this far over the top, so the gripper's body clears it.
    pub body_clearance_m: f64,
    pub turn_step_rad: f64,
    pub along_axis: AlongAxis,
}

/// Where along a low object's long axis the grasp from above closes. Algorithm 1 fits a
/// circle: on an object lying, its estimate falls on the axis but off its middle.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum AlongAxis {
    /// At the estimate.
    AtEstimate,
    /// Ours: the first turn whose fingers reach down beside the object gives its axis (across
    /// their stroke), to within a turn step. The probe rises and sweeps along the axis towards
    /// the estimate from `reach_m` either side of it, its fingertips at half the top's height;
    /// the grasps close midway between the two ends it touched (at the estimate where either
    /// sweep did not, or where the ends they touched lie farther apart than
    /// `longest_object_m`, or crossed: not one object's), that turn first, then turned either
    /// way by `fine_turn_step_rad` up to half a turn step (`grasp::middle_turns`), then the
    /// other turns.
    EndsSwept {
        reach_m: f64,
        fine_turn_step_rad: f64,
        longest_object_m: f64,
    },
}

/// Grasping with retries and placing in the basket (paper II-D).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GraspConfig {
    pub height: GraspHeight,
    /// Squeeze per finger.
    pub force_n: f64,
    /// The lateral approach starts this far before the grasp centre.
    pub approach_distance_m: f64,
    pub approach_speed_m_s: f64,
    pub approach_stop: ApproachStop,
    /// Below this width the fingers closed on nothing (the paper's width criterion).
    pub min_grip_width_m: f64,
    /// The initial grasp and its refinements, tried in order (the paper's G_i).
    pub offsets: Vec<GraspOffset>,
    /// Which way the offsets' "behind the center" runs (absent in older records: towards
    /// the gripper).
    #[serde(default)]
    pub behind: Behind,
    /// What follows a grasp that was driven and did not hold.
    pub after_failure: AfterFailedGrasp,
    /// Which way the grasps approach.
    pub approach_side: ApproachSide,
    /// Whether the lifted grasp is weighed before the carry (absent in older records:
    /// trusted).
    #[serde(default)]
    pub hold_check: HoldCheck,
    /// What follows a grasp that closed wider than a face (absent in older records: lifted).
    #[serde(default)]
    pub wide_grasp: WideGrasp,
    /// What follows giving up on an object (absent in older records: moving on).
    #[serde(default)]
    pub after_giving_up: AfterGivingUp,
    /// Which way the grasps come at an object (absent in older records: from the side).
    #[serde(default)]
    pub from: GraspFrom,
    /// Lift after a successful grasp (to the travel height at least); the held object is then
    /// carried in a straight line to `drop_point` and let go there (above the basket, tool
    /// horizontal along +x).
    pub lift_m: f64,
    pub drop_point: Point3<f64>,
    /// Where over the basket the gripper lets go (absent in older records: at `drop_point`).
    #[serde(default)]
    pub release: Release,
    /// Before a lateral grip opens over the basket, the tool turns about its approach so the
    /// held object leans this far from upright towards the basket's middle (absent in older
    /// records: upright).
    #[serde(default)]
    pub release_lean_rad: f64,
    /// Time the opened gripper waits over the basket for the object to fall clear.
    pub release_wait_s: f64,
}

/// Where the held object is let go over the basket.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum Release {
    /// The paper is silent: the gripper opens at `drop_point`.
    #[default]
    AtDropPoint,
    /// Ours: the n-th object goes to the n-th of four spots `spot_spacing_m` apart in a square
    /// about `drop_point` (the fifth to the first again), then straight down, watched as the
    /// carry is, until its base (where it stood when grasped) is `above_rim_m` over the
    /// basket's rim; the gripper opens there and rises straight back to `drop_point`'s height.
    Lowered {
        above_rim_m: f64,
        spot_spacing_m: f64,
    },
}

/// Free motions between the phases.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MotionConfig {
    pub travel: JointMoveSettings,
    /// The move to the basket with an object in hand, a straight line.
    pub carry: LinearMoveSettings,
    /// Height for moving the tool over the table between sweeps and grasps.
    pub travel_height_m: f64,
    /// Vertical moves down to the probe or grasp height, and the lift of a held object.
    pub descend_speed_m_s: f64,
    /// The empty tool's straight rise to the travel height: nothing is above it.
    pub rise_speed_m_s: f64,
    /// Arm configurations keep every link at least this far above the table top.
    pub min_arm_clearance_m: f64,
    /// The way a free joint move takes over the table.
    pub travel_route: TravelRoute,
    /// The way the carry takes a held object over the table to the basket.
    pub carry_route: CarryRoute,
    /// What the travels and the carry watch.
    pub free_move_watch: FreeMoveWatch,
}

/// What a free move (a travel between sweeps and grasps, the carry to the basket) watches.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum FreeMoveWatch {
    /// Nothing: the robot's own force limit alone stops it (the paper is silent).
    Blind,
    /// Ours: every arm pad (travels starting clear of any touch) and the wrist force above
    /// `force_n` (travels and the carry). A move that stops is an unexplained touch on the
    /// map; the tool climbs `climb_m` straight up and the move runs once more from there.
    /// Stopped again, it goes on unwatched, guarded by the robot's own force limit: the cans
    /// beside the base touch the stretched arm's way home wherever it climbs, and a run must
    /// not end for it.
    SkinAndForce { force_n: f64, climb_m: f64 },
}

/// The way a free joint move (to a sweep's or a grasp's start) goes.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum TravelRoute {
    /// One joint move, wherever the joints' interpolation takes the tool (the paper is
    /// silent).
    Direct,
    /// Ours: a joint move that would take the gripper below `clear_height_m` over the table
    /// goes instead to a pose above its end, raised by `raise_step_m` until the gripper
    /// stays clear (`max_height_m` at most), and comes down to the end in a straight line.
    /// Where no height clears, the move is direct.
    AboveObjects {
        clear_height_m: f64,
        raise_step_m: f64,
        max_height_m: f64,
    },
}

/// The way the carry takes a held object from the lift to the drop point.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum CarryRoute {
    /// A straight line from where the lift ended; a joint move where the line cannot be
    /// driven, wherever the joints' interpolation takes the object (the paper is silent).
    Direct,
    /// Ours: the held object's base kept `clear_height_m` over the table (no lower than
    /// where it starts), and the object (`held_height_m` tall where grasped from the side)
    /// out of the arm's own pads. At the lowest height, from where the base is that high (never
    /// below the lift's end) in steps of `raise_step_m` up to `max_height_m`, whose way keeps
    /// both: straight up and level to above the drop point; or where that line cannot be
    /// driven, a joint move to that height over where the object stood, the tool turned as
    /// over the basket, then level (or a joint move) to above the drop point. Then straight
    /// to it. Where no height has a way, as `Direct`.
    HeldAboveObjects {
        clear_height_m: f64,
        held_height_m: f64,
        raise_step_m: f64,
        max_height_m: f64,
    },
}

/// A parameter that is not valid, named by its path in the TOML (`grasp.force_n`).
pub use blindgrasp_model::params::ParamError as ConfigError;

impl MethodConfig {
    /// Every rule a usable parameter set keeps on `cell` ([`crate::validate`]).
    pub fn validate(&self, cell: &Workcell) -> Result<(), ConfigError> {
        crate::validate::check(self, cell)
    }

    /// The smallest force any of the method's force stops waits for.
    pub fn smallest_force_threshold_n(&self) -> f64 {
        let l = &self.localization;
        let approach = match self.grasp.approach_stop {
            ApproachStop::Never => f64::INFINITY,
            ApproachStop::ForceAgainst { force_n } => force_n,
        };
        l.contact_force_n.min(l.landing_force_n).min(approach)
    }

    /// How far the leading finger's front is ahead of the tool centre during sweeps.
    pub fn finger_lead_m(&self, finger_thickness_m: f64) -> f64 {
        self.localization.probe_opening_m / 2.0 + finger_thickness_m
    }
}

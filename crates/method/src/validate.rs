//! What makes a method's parameter set usable on a cell: every value within what the arm, the
//! gripper, the wrist sensor and the table allow ([`CellBounds`], each bound from the
//! workcell), and the rules between values. A non-finite number fails every range here;
//! `Method::validate` names it as such first (`model::params`).

use std::f64::consts::{FRAC_PI_2, PI};

use blindgrasp_hardware::{JointMoveSettings, LinearMoveSettings};
use blindgrasp_model::clearance::underside_over_table;
use blindgrasp_model::geometry::Rect;
use blindgrasp_model::params::{short, within};
use blindgrasp_model::scene::{MAX_TIME_LIMIT_S, MIN_REACH_M};
use blindgrasp_model::ur10e::Ur10e;
use blindgrasp_model::workcell::Workcell;
use nalgebra::Point3;

use crate::config::{
    AfterClearing, AfterFailedGrasp, AfterGivingUp, AlongAxis, ApproachStop, CarryRoute,
    CentreEstimate, ConfigError, ForceFilter, FreeMoveWatch, GraspFrom, GraspHeight, HoldCheck,
    LineSpacing, LocalizationConfig, MethodConfig, OrthogonalOutOfReach, PanSpeed, ProbeHeight,
    Release, RiseAfterContact, ScanConfig, ScanPattern, Search, SpanCheckStart, SpanFit,
    TravelRoute, WayBack, WideGrasp, WithoutSecondContact,
};
use crate::geometry::probe_face_width_m;

/// Sweep lines, scan steps and repeats a run may plan at most: a step of a micrometre or a
/// million repeats is a typo, not a plan, and would never end.
const MAX_STEPS: f64 = 10_000.0;

/// The pans at which the lowered arm is checked clear of the table: every degree (a pad's
/// floor changes by millimetres over one).
const PAN_CHECK_STEP_RAD: f64 = PI / 180.0;

/// The ranges the cell allows, each from its description (docs/workcell.md).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CellBounds {
    /// The fastest joint's limit (UR10e manual).
    joint_speed_rad_s: f64,
    /// The planner's largest joint acceleration.
    joint_accel_rad_s2: f64,
    /// The UR10e's typical tool speed (datasheet).
    tool_speed_m_s: f64,
    /// The tool's acceleration when the fastest-accelerating joint turns the whole reach.
    tool_accel_m_s2: f64,
    /// The tool centre's highest point above the table: the shoulder's height and the reach.
    height_m: f64,
    /// The longest line over the table: its diagonal.
    across_m: f64,
    /// The wrist sensor reads no more (datasheet range): a threshold above it never fires.
    wrist_n: f64,
    /// The RG6's rated grip force.
    squeeze_n: f64,
    /// The RG6's stroke.
    opening_m: f64,
    /// The pan joint's limits.
    pan_rad: (f64, f64),
    basket: Rect,
    basket_rim_z_m: f64,
}

impl CellBounds {
    pub fn of(cell: &Workcell) -> CellBounds {
        let limits = &cell.arm.limits;
        let largest = |values: &[f64; 6]| values.iter().copied().fold(0.0, f64::max);
        let reach_m = cell.arm.reach_from_shoulder_m() + cell.gripper.tcp_from_flange_m;
        let joint_accel_rad_s2 = largest(&limits.accel_rad_s2);
        CellBounds {
            joint_speed_rad_s: largest(&limits.speed_rad_s),
            joint_accel_rad_s2,
            tool_speed_m_s: Ur10e::TYPICAL_TOOL_SPEED_M_S,
            tool_accel_m_s2: joint_accel_rad_s2 * reach_m,
            height_m: cell.arm.shoulder_height_m() + reach_m,
            across_m: cell.cell.table.size().norm(),
            wrist_n: cell.ft.range_n,
            squeeze_n: cell.gripper.max_force_n,
            opening_m: cell.gripper.max_opening_m,
            pan_rad: (limits.min_rad[0], limits.max_rad[0]),
            basket: cell.cell.basket,
            basket_rim_z_m: cell.cell.basket_rim_z_m,
        }
    }

    fn joint_move(&self, field: &str, settings: JointMoveSettings) -> Result<(), ConfigError> {
        let speed = format!("{field}.speed_rad_s");
        up_to(
            &speed,
            settings.speed_rad_s,
            self.joint_speed_rad_s,
            "the fastest joint",
        )?;
        let accel = format!("{field}.accel_rad_s2");
        up_to(
            &accel,
            settings.accel_rad_s2,
            self.joint_accel_rad_s2,
            "the planner's joint limit",
        )?;
        let why = "a half turn in a scene's longest time limit";
        at_least(&speed, settings.speed_rad_s, PI / MAX_TIME_LIMIT_S, why)?;
        at_least(&accel, settings.accel_rad_s2, slowest_accel(PI), why)
    }

    fn linear_move(&self, field: &str, settings: LinearMoveSettings) -> Result<(), ConfigError> {
        let speed = format!("{field}.speed_m_s");
        self.tool_speed(&speed, settings.speed_m_s)?;
        let accel = format!("{field}.accel_m_s2");
        up_to(
            &accel,
            settings.accel_m_s2,
            self.tool_accel_m_s2,
            "the joints' at full reach",
        )?;
        let why = "the table's diagonal in a scene's longest time limit";
        at_least(
            &accel,
            settings.accel_m_s2,
            slowest_accel(self.across_m),
            why,
        )
    }

    fn tool_speed(&self, field: &str, value: f64) -> Result<(), ConfigError> {
        up_to(
            field,
            value,
            self.tool_speed_m_s,
            "the UR10e's typical tool speed",
        )?;
        let slowest = self.across_m / MAX_TIME_LIMIT_S;
        at_least(
            field,
            value,
            slowest,
            "the table's diagonal in a scene's longest time limit",
        )
    }

    /// A height of the tool centre above the table, or a vertical move.
    fn height(&self, field: &str, value: f64) -> Result<(), ConfigError> {
        up_to(
            field,
            value,
            self.height_m,
            "the arm's reach above the table",
        )
    }

    /// A route's steps up, `{route}.raise_step_m` each, to `{route}.max_height_m`.
    fn raised_steps(
        &self,
        route: &str,
        raise_step_m: f64,
        max_height_m: f64,
    ) -> Result<(), ConfigError> {
        step(
            &format!("{route}.raise_step_m"),
            raise_step_m,
            self.height_m,
        )?;
        self.height(&format!("{route}.max_height_m"), max_height_m)
    }

    /// A length over the table, more than nothing.
    fn length(&self, field: &str, value: f64) -> Result<(), ConfigError> {
        up_to(field, value, self.across_m, "the table's diagonal")
    }

    /// A distance over the table, zero allowed.
    fn distance(&self, field: &str, value: f64) -> Result<(), ConfigError> {
        at_most(field, value, self.across_m, "the table's diagonal")
    }

    fn wrist_force(&self, field: &str, value: f64) -> Result<(), ConfigError> {
        up_to(field, value, self.wrist_n, "the wrist sensor's range")
    }

    fn opening(&self, field: &str, value: f64) -> Result<(), ConfigError> {
        at_most(field, value, self.opening_m, "the RG6's stroke")
    }

    /// Spots `spacing_m` apart in a square about `drop_point` (zero: all at it), every one over
    /// the basket.
    fn spot_spacing(
        &self,
        field: &str,
        spacing_m: f64,
        drop_point: Point3<f64>,
    ) -> Result<(), ConfigError> {
        let b = self.basket;
        let room_m = [
            drop_point.x - b.min.x,
            b.max.x - drop_point.x,
            drop_point.y - b.min.y,
            b.max.y - drop_point.y,
        ]
        .into_iter()
        .fold(f64::INFINITY, f64::min);
        at_most(
            field,
            spacing_m,
            2.0 * room_m,
            "the basket round the drop point",
        )
    }

    fn drop_point(&self, field: &str, point: Point3<f64>) -> Result<(), ConfigError> {
        let b = self.basket;
        within(
            &format!("{field}[0]"),
            point.x,
            b.min.x,
            b.max.x,
            "over the basket",
        )?;
        within(
            &format!("{field}[1]"),
            point.y,
            b.min.y,
            b.max.y,
            "over the basket",
        )?;
        let z = format!("{field}[2]");
        within(
            &z,
            point.z,
            self.basket_rim_z_m,
            self.height_m,
            "above the basket's rim",
        )
    }
}

/// Every rule a usable parameter set keeps on `cell`.
pub fn check(config: &MethodConfig, cell: &Workcell) -> Result<(), ConfigError> {
    let bounds = CellBounds::of(cell);
    check_search(config, &bounds, cell)?;
    check_scan(config, &bounds, cell)?;
    check_localization(config, &bounds)?;
    check_grasp(config, &bounds)?;
    check_motion(config, &bounds)
}

fn check_search(
    config: &MethodConfig,
    bounds: &CellBounds,
    cell: &Workcell,
) -> Result<(), ConfigError> {
    let Search::WholeTable {
        area,
        max_finds_per_line,
        min_object_height_m,
    } = &config.search
    else {
        return Ok(());
    };
    bounds.height("search.min_object_height_m", *min_object_height_m)?;
    bounds.length("search.area.half_length_m", area.half_length_m)?;
    bounds.length("search.area.half_width_m", area.half_width_m)?;
    if (area.rear.norm() - 1.0).abs() > 1e-6 {
        return Err(ConfigError::new(
            "search.area.rear",
            "must be a unit vector",
        ));
    }
    count("search.max_finds_per_line", *max_finds_per_line, 1)?;
    if let Some(off) = cell.cell.table.off_table(&area.corners()) {
        return Err(ConfigError::new("search.area", off));
    }
    let l = &config.localization;
    if let (LineSpacing::ProbeWidth { .. }, ProbeHeight::Fixed { height_m }) =
        (l.line_spacing, l.probe_height)
    {
        let opening_m = l.probe_opening_m / 2.0;
        let width_m = probe_face_width_m(&cell.gripper, opening_m, height_m, *min_object_height_m);
        if width_m <= 0.0 {
            return Err(ConfigError::new(
                "localization.probe_height.height_m",
                format!(
                    "the probe at {} m reaches below no object {} m tall: its lines would be 0 m apart",
                    short(height_m),
                    short(*min_object_height_m)
                ),
            ));
        }
    }
    // Without a touched pad there is no pad height to probe or grasp at.
    if matches!(
        config.localization.probe_height,
        ProbeHeight::PadLowest { .. }
    ) {
        return Err(ConfigError::new(
            "localization.probe_height",
            "a whole-table search has no touched pad: use kind = \"fixed\"",
        ));
    }
    if !matches!(config.grasp.height, GraspHeight::Fixed { .. }) {
        return Err(ConfigError::new(
            "grasp.height",
            "a whole-table search has no touched pad: use kind = \"fixed\"",
        ));
    }
    Ok(())
}

fn check_scan(
    config: &MethodConfig,
    bounds: &CellBounds,
    cell: &Workcell,
) -> Result<(), ConfigError> {
    let scan = match (&config.search, &config.scan) {
        (Search::Skin, Some(scan)) => scan,
        (Search::Skin, None) => {
            return Err(ConfigError::new(
                "scan",
                "the skin search needs its rough scan: a [scan] table",
            ));
        }
        (Search::WholeTable { .. }, Some(_)) => {
            return Err(ConfigError::new(
                "scan",
                "a whole-table search never reads it: start from base = \"baseline\"",
            ));
        }
        (Search::WholeTable { .. }, None) => return Ok(()),
    };
    let (pan_min, pan_max) = bounds.pan_rad;
    let pan_why = "the pan joint's limits";
    within(
        "scan.pan_start_rad",
        scan.pan_start_rad,
        pan_min,
        pan_max,
        pan_why,
    )?;
    within(
        "scan.pan_end_rad",
        scan.pan_end_rad,
        pan_min,
        pan_max,
        pan_why,
    )?;
    if scan.pan_end_rad <= scan.pan_start_rad {
        return Err(ConfigError::new(
            "scan.pan_end_rad",
            "must be greater than scan.pan_start_rad",
        ));
    }
    // 0 is the stretched arm horizontal, its pads 10 cm over the table; a quarter turn up
    // points it at the ceiling.
    within(
        "scan.raise_rad",
        scan.raise_rad,
        0.0,
        FRAC_PI_2,
        "horizontal to upright",
    )?;
    within(
        "scan.lowest_raise_rad",
        scan.lowest_raise_rad,
        0.0,
        FRAC_PI_2,
        "horizontal to upright",
    )?;
    if scan.lowest_raise_rad >= scan.raise_rad {
        return Err(ConfigError::new(
            "scan.lowest_raise_rad",
            "must be below scan.raise_rad: the descent goes down",
        ));
    }
    check_lowered_arm(scan, cell)?;
    bounds.joint_move("scan.descent", scan.descent)?;
    count("scan.max_touches_per_move", scan.max_touches_per_move, 0)?;
    bounds.distance("scan.pad_margin_m", scan.pad_margin_m)?;
    check_known_ground_rules(config, scan)?;
    check_scan_pattern(scan, bounds)
}

/// The lowered arm's dip is a bend down, never so far that a pad over the table meets it at
/// some pan of the scan.
fn check_lowered_arm(scan: &ScanConfig, cell: &Workcell) -> Result<(), ConfigError> {
    const FIELD: &str = "scan.lowest_dip_rad";
    within(
        FIELD,
        scan.lowest_dip_rad,
        0.0,
        FRAC_PI_2,
        "level to hanging down",
    )?;
    let steps = ((scan.pan_end_rad - scan.pan_start_rad) / PAN_CHECK_STEP_RAD).ceil() as usize;
    for k in 0..=steps {
        let pan_rad =
            scan.pan_start_rad + (scan.pan_end_rad - scan.pan_start_rad) * k as f64 / steps as f64;
        let frames = cell.arm.link_frames(&scan.lowered().at(pan_rad));
        let lowest = underside_over_table(cell, &frames, 0.0)
            .into_iter()
            .map(|p| p.z)
            .fold(f64::INFINITY, f64::min);
        if lowest <= 0.0 {
            let why = format!(
                "puts the lowered arm {:.3} m into the table at pan {pan_rad:.3} rad",
                -lowest
            );
            return Err(ConfigError::new(FIELD, why));
        }
    }
    Ok(())
}

/// The way back over known ground needs a height to keep over ground the map does not know:
/// the travel route's over the objects.
fn check_known_ground_rules(config: &MethodConfig, scan: &ScanConfig) -> Result<(), ConfigError> {
    let WayBack::DirectOverKnownGround(known) = scan.way_back else {
        return Ok(());
    };
    if !matches!(config.motion.travel_route, TravelRoute::AboveObjects { .. }) {
        return Err(ConfigError::new(
            "scan.way_back",
            "direct_over_known_ground needs motion.travel_route = above_objects: its clear \
             height is kept where the map knows nothing",
        ));
    }
    positive("scan.way_back.object_reach_m", known.object_reach_m)?;
    within(
        "scan.way_back.nothing_nearer_m",
        known.nothing_nearer_m,
        0.0,
        MIN_REACH_M,
        "no object's centre is nearer the base's axis than the scene's least reach",
    )
}

fn check_scan_pattern(scan: &ScanConfig, bounds: &CellBounds) -> Result<(), ConfigError> {
    let pan_span = scan.pan_end_rad - scan.pan_start_rad;
    match scan.pattern {
        ScanPattern::Descents {
            pan_step_rad,
            after_clearing,
        } => {
            step("scan.pattern.pan_step_rad", pan_step_rad, pan_span)?;
            if let AfterClearing::DescendAgain { max_repeats } = after_clearing {
                count("scan.pattern.after_clearing.max_repeats", max_repeats, 0)?;
            }
        }
        ScanPattern::Pan {
            speed,
            max_passes,
            side_depth_m,
            resume_back_rad,
            explained_within_m,
            speed_over_table,
        } => {
            bounds.distance("scan.pattern.side_depth_m", side_depth_m)?;
            at_most(
                "scan.pattern.resume_back_rad",
                resume_back_rad,
                pan_span,
                "the pan's span",
            )?;
            bounds.joint_move("scan.pattern.speed", speed)?;
            count("scan.pattern.max_passes", max_passes, 1)?;
            bounds.length("scan.pattern.explained_within_m", explained_within_m)?;
            if let PanSpeed::FollowTable { step_rad } = speed_over_table {
                step("scan.pattern.speed_over_table.step_rad", step_rad, pan_span)?;
            }
        }
    }
    Ok(())
}

fn check_localization(config: &MethodConfig, bounds: &CellBounds) -> Result<(), ConfigError> {
    let l = &config.localization;
    if let ProbeHeight::Fixed { height_m } = l.probe_height {
        bounds.height("localization.probe_height.height_m", height_m)?;
    }
    if let LineSpacing::Fixed { step_m } = l.line_spacing {
        step("localization.line_spacing.step_m", step_m, bounds.across_m)?;
    }
    if let WithoutSecondContact::RepeatLine { max_repeats } = l.without_second_contact {
        count(
            "localization.without_second_contact.max_repeats",
            max_repeats,
            0,
        )?;
    }
    if let CentreEstimate::SurfacesPlusRadius {
        radius_m,
        refinements,
        refinement_overrun_m,
    } = l.centre_estimate
    {
        bounds.length("localization.centre_estimate.radius_m", radius_m)?;
        count("localization.centre_estimate.refinements", refinements, 0)?;
        bounds.distance(
            "localization.centre_estimate.refinement_overrun_m",
            refinement_overrun_m,
        )?;
    }
    check_circle_only_rules(l)?;
    if l.span_check_start == SpanCheckStart::NearFirstContact
        && l.span_fit != SpanFit::WithinDiameter
    {
        return Err(ConfigError::new(
            "localization.span_check_start",
            "near_first_contact skips only what span_fit.kind = \"within_diameter\" would not \
             count",
        ));
    }
    positive("localization.probe_opening_m", l.probe_opening_m)?;
    bounds.opening("localization.probe_opening_m", l.probe_opening_m)?;
    bounds.tool_speed("localization.sweep_speed_m_s", l.sweep_speed_m_s)?;
    bounds.wrist_force("localization.contact_force_n", l.contact_force_n)?;
    bounds.wrist_force("localization.landing_force_n", l.landing_force_n)?;
    bounds.distance("localization.sweep_clearance_m", l.sweep_clearance_m)?;
    bounds.distance(
        "localization.orthogonal_depth_beyond_lead_m",
        l.orthogonal_depth_beyond_lead_m,
    )?;
    step(
        "localization.landing_retreat_m",
        l.landing_retreat_m,
        bounds.across_m,
    )?;
    bounds.distance(
        "localization.max_landing_retreat_m",
        l.max_landing_retreat_m,
    )?;
    step(
        "localization.unreachable_start_step_m",
        l.unreachable_start_step_m,
        bounds.across_m,
    )?;
    step(
        "localization.unreachable_end_step_m",
        l.unreachable_end_step_m,
        bounds.across_m,
    )?;
    bounds.length("localization.min_sweep_length_m", l.min_sweep_length_m)?;
    bounds.distance("localization.back_off_m", l.back_off_m)?;
    bounds.tool_speed("localization.back_off_speed_m_s", l.back_off_speed_m_s)?;
    if let RiseAfterContact::Watched {
        force_n,
        retreat_m,
        max_retreats,
    } = l.rise_after_contact
    {
        bounds.wrist_force("localization.rise_after_contact.force_n", force_n)?;
        bounds.length("localization.rise_after_contact.retreat_m", retreat_m)?;
        count(
            "localization.rise_after_contact.max_retreats",
            max_retreats,
            0,
        )?;
    }
    if let ForceFilter::FromRestNoise { rest_s, sigmas } = l.force_filter {
        pause("localization.force_filter.rest_s", rest_s)?;
        positive("localization.force_filter.rest_s", rest_s)?;
        positive("localization.force_filter.sigmas", sigmas)?;
    }
    Ok(())
}

/// The paper's ray intersection has no circle: a rule that only a circle's estimate reads is
/// refused beside it, so that no configuration says what its runs do not do.
fn check_circle_only_rules(l: &LocalizationConfig) -> Result<(), ConfigError> {
    if l.centre_estimate != CentreEstimate::RayIntersection {
        return Ok(());
    }
    let unread = "is read only by centre_estimate.kind = \"surfaces_plus_radius\", not beside \
                  \"ray_intersection\"";
    if l.orthogonal_out_of_reach == OrthogonalOutOfReach::CentreFromLines {
        return Err(ConfigError::new(
            "localization.orthogonal_out_of_reach",
            format!("centre_from_lines {unread}: use as_nothing_found"),
        ));
    }
    if l.span_fit == SpanFit::WithinDiameter {
        return Err(ConfigError::new(
            "localization.span_fit",
            format!("within_diameter {unread}: use any_two"),
        ));
    }
    if l.span_check_start != SpanCheckStart::LineStart {
        return Err(ConfigError::new(
            "localization.span_check_start",
            format!("near_first_contact {unread}: use line_start"),
        ));
    }
    Ok(())
}

fn check_grasp(config: &MethodConfig, bounds: &CellBounds) -> Result<(), ConfigError> {
    let g = &config.grasp;
    match g.height {
        GraspHeight::PadLowest => {}
        GraspHeight::BelowPad {
            depth_m,
            min_height_m,
        } => {
            at_most(
                "grasp.height.depth_m",
                depth_m,
                bounds.height_m,
                "the arm's reach",
            )?;
            bounds.height("grasp.height.min_height_m", min_height_m)?;
        }
        GraspHeight::Fixed { height_m } => bounds.height("grasp.height.height_m", height_m)?,
    }
    if let ApproachStop::ForceAgainst { force_n } = g.approach_stop {
        bounds.wrist_force("grasp.approach_stop.force_n", force_n)?;
    }
    if let AfterFailedGrasp::Relocalize {
        half_size_m,
        max_times,
    } = g.after_failure
    {
        bounds.length("grasp.after_failure.half_size_m", half_size_m)?;
        count("grasp.after_failure.max_times", max_times, 0)?;
    }
    check_hold(g.hold_check, bounds)?;
    if let WideGrasp::TryTurned {
        wider_than_m,
        turn_rad,
    } = g.wide_grasp
    {
        positive("grasp.wide_grasp.wider_than_m", wider_than_m)?;
        bounds.opening("grasp.wide_grasp.wider_than_m", wider_than_m)?;
        up_to(
            "grasp.wide_grasp.turn_rad",
            turn_rad,
            FRAC_PI_2,
            "a quarter turn: the other face",
        )?;
    }
    if let AfterGivingUp::ProbeTop {
        lying_below_m,
        fingertip_clearance_m,
    } = g.after_giving_up
    {
        bounds.height("grasp.after_giving_up.lying_below_m", lying_below_m)?;
        bounds.height(
            "grasp.after_giving_up.fingertip_clearance_m",
            fingertip_clearance_m,
        )?;
    }
    if let GraspFrom::AboveWhenLow(above) = g.from {
        bounds.height("grasp.from.side_from_top_m", above.side_from_top_m)?;
        bounds.height(
            "grasp.from.fingertip_clearance_m",
            above.fingertip_clearance_m,
        )?;
        bounds.height("grasp.from.body_clearance_m", above.body_clearance_m)?;
        within(
            "grasp.from.turn_step_rad",
            above.turn_step_rad,
            0.0,
            FRAC_PI_2,
            "a quarter turn at most: the next try closes across the first",
        )?;
        positive("grasp.from.turn_step_rad", above.turn_step_rad)?;
        if let AlongAxis::EndsSwept {
            reach_m,
            fine_turn_step_rad,
            longest_object_m,
        } = above.along_axis
        {
            bounds.length("grasp.from.along_axis.reach_m", reach_m)?;
            bounds.length("grasp.from.along_axis.longest_object_m", longest_object_m)?;
            positive(
                "grasp.from.along_axis.fine_turn_step_rad",
                fine_turn_step_rad,
            )?;
            at_most(
                "grasp.from.along_axis.fine_turn_step_rad",
                fine_turn_step_rad,
                above.turn_step_rad,
                "grasp.from.turn_step_rad",
            )?;
        }
    }
    check_offsets(config, bounds)?;
    up_to(
        "grasp.force_n",
        g.force_n,
        bounds.squeeze_n,
        "the RG6's rated force",
    )?;
    bounds.length("grasp.approach_distance_m", g.approach_distance_m)?;
    bounds.tool_speed("grasp.approach_speed_m_s", g.approach_speed_m_s)?;
    bounds.opening("grasp.min_grip_width_m", g.min_grip_width_m)?;
    at_most(
        "grasp.lift_m",
        g.lift_m,
        bounds.height_m,
        "the arm's reach above the table",
    )?;
    bounds.drop_point("grasp.drop_point", g.drop_point)?;
    if let Release::Lowered {
        above_rim_m,
        spot_spacing_m,
    } = g.release
    {
        bounds.height("grasp.release.above_rim_m", above_rim_m)?;
        bounds.spot_spacing("grasp.release.spot_spacing_m", spot_spacing_m, g.drop_point)?;
    }
    at_most(
        "grasp.release_lean_rad",
        g.release_lean_rad,
        FRAC_PI_2,
        "lying on its side",
    )?;
    pause("grasp.release_wait_s", g.release_wait_s)
}

fn check_hold(hold: HoldCheck, bounds: &CellBounds) -> Result<(), ConfigError> {
    if let HoldCheck::Weigh {
        settle_s,
        max_window_s,
        min_weight_n,
        sigmas,
    } = hold
    {
        pause("grasp.hold_check.settle_s", settle_s)?;
        positive("grasp.hold_check.max_window_s", max_window_s)?;
        pause("grasp.hold_check.max_window_s", max_window_s)?;
        bounds.wrist_force("grasp.hold_check.min_weight_n", min_weight_n)?;
        // No margin over the noise is the noise: an empty grasp passes half the time.
        positive("grasp.hold_check.sigmas", sigmas)?;
    }
    Ok(())
}

fn check_offsets(config: &MethodConfig, bounds: &CellBounds) -> Result<(), ConfigError> {
    let offsets = &config.grasp.offsets;
    if offsets.is_empty() {
        return Err(ConfigError::new(
            "grasp.offsets",
            "needs at least the initial grasp",
        ));
    }
    count("grasp.offsets", offsets.len(), 1)?;
    for (i, offset) in offsets.iter().enumerate() {
        let field = |name: &str| format!("grasp.offsets[{i}].{name}");
        let across = bounds.across_m;
        within(
            &field("behind_m"),
            offset.behind_m,
            -across,
            across,
            "the table's diagonal",
        )?;
        within(
            &field("side_m"),
            offset.side_m,
            -across,
            across,
            "the table's diagonal",
        )?;
        within(
            &field("turn_rad"),
            offset.turn_rad,
            -PI,
            PI,
            "half a turn either way",
        )?;
    }
    Ok(())
}

fn check_motion(config: &MethodConfig, bounds: &CellBounds) -> Result<(), ConfigError> {
    let m = &config.motion;
    bounds.joint_move("motion.travel", m.travel)?;
    bounds.linear_move("motion.carry", m.carry)?;
    bounds.height("motion.travel_height_m", m.travel_height_m)?;
    bounds.tool_speed("motion.descend_speed_m_s", m.descend_speed_m_s)?;
    bounds.tool_speed("motion.rise_speed_m_s", m.rise_speed_m_s)?;
    at_most(
        "motion.min_arm_clearance_m",
        m.min_arm_clearance_m,
        bounds.height_m,
        "the arm's reach above the table",
    )?;
    if let TravelRoute::AboveObjects {
        clear_height_m,
        raise_step_m,
        max_height_m,
    } = m.travel_route
    {
        bounds.height("motion.travel_route.clear_height_m", clear_height_m)?;
        bounds.raised_steps("motion.travel_route", raise_step_m, max_height_m)?;
    }
    if let CarryRoute::HeldAboveObjects {
        clear_height_m,
        held_height_m,
        raise_step_m,
        max_height_m,
    } = m.carry_route
    {
        bounds.height("motion.carry_route.clear_height_m", clear_height_m)?;
        bounds.height("motion.carry_route.held_height_m", held_height_m)?;
        bounds.raised_steps("motion.carry_route", raise_step_m, max_height_m)?;
    }
    if let FreeMoveWatch::SkinAndForce { force_n, climb_m } = m.free_move_watch {
        bounds.wrist_force("motion.free_move_watch.force_n", force_n)?;
        at_most(
            "motion.free_move_watch.climb_m",
            climb_m,
            bounds.height_m,
            "the arm's reach",
        )?;
    }
    Ok(())
}

/// The least acceleration that covers `span` within a scene's longest time limit, speeding up
/// over half of it and slowing down over the other.
fn slowest_accel(span: f64) -> f64 {
    4.0 * span / MAX_TIME_LIMIT_S.powi(2)
}

fn at_least(field: &str, value: f64, min: f64, why: &str) -> Result<(), ConfigError> {
    if value >= min {
        return Ok(());
    }
    Err(ConfigError::new(
        field,
        format!(
            "{} is too slow: at least {} ({why})",
            short(value),
            short(min)
        ),
    ))
}

fn positive(field: &str, value: f64) -> Result<(), ConfigError> {
    if value > 0.0 {
        Ok(())
    } else {
        Err(ConfigError::new(
            field,
            format!("must be positive, is {}", short(value)),
        ))
    }
}

/// `value` in `0 < value <= max`.
fn up_to(field: &str, value: f64, max: f64, why: &str) -> Result<(), ConfigError> {
    positive(field, value)?;
    at_most(field, value, max, why)
}

/// `value` in `0 <= value <= max`.
fn at_most(field: &str, value: f64, max: f64, why: &str) -> Result<(), ConfigError> {
    within(field, value, 0.0, max, why)
}

/// A pause or a window of time: no longer than the longest run a scene may ask for.
fn pause(field: &str, value: f64) -> Result<(), ConfigError> {
    at_most(field, value, MAX_TIME_LIMIT_S, "the longest run")
}

/// A count from `min` to [`MAX_STEPS`].
fn count(field: &str, value: usize, min: usize) -> Result<(), ConfigError> {
    if value < min {
        return Err(ConfigError::new(
            field,
            format!("must be at least {min}, is {value}"),
        ));
    }
    if value as f64 > MAX_STEPS {
        return Err(ConfigError::new(
            field,
            format!("must be at most {MAX_STEPS} (a plan, not a typo), is {value}"),
        ));
    }
    Ok(())
}

/// A step that divides `span` into at most [`MAX_STEPS`] pieces.
fn step(field: &str, value: f64, span: f64) -> Result<(), ConfigError> {
    positive(field, value)?;
    at_most(field, value, span, "the span it steps over")?;
    if span / value > MAX_STEPS {
        return Err(ConfigError::new(
            field,
            format!(
                "{} makes more than {MAX_STEPS} steps of {}",
                short(value),
                short(span)
            ),
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use crate::presets::Method;
    use blindgrasp_model::workcell::Workcell;

    fn refused(method: &str, text: &str) -> String {
        let method = Method::named(method).unwrap();
        match method.with_overrides(text, &Workcell::default()) {
            Ok(_) => panic!("accepted: {text}"),
            Err(error) => error.to_string(),
        }
    }

    #[test]
    fn values_no_ur10e_or_rg6_can_do_are_refused_naming_the_field() {
        for (method, text, field) in [
            (
                "tuned",
                "[motion]\ntravel_height_m = 1e9",
                "motion.travel_height_m",
            ),
            ("tuned", "[scan]\npad_margin_m = 1e4", "scan.pad_margin_m"),
            (
                "tuned",
                "[motion]\nmin_arm_clearance_m = -0.1",
                "motion.min_arm_clearance_m",
            ),
            (
                "tuned",
                "[localization]\northogonal_depth_beyond_lead_m = -0.1",
                "localization.orthogonal_depth_beyond_lead_m",
            ),
            (
                "map",
                "[grasp.hold_check]\nsigmas = 0.0",
                "grasp.hold_check.sigmas",
            ),
            ("paper", "[scan]\nraise_rad = 10.0", "scan.raise_rad"),
            ("paper", "[scan]\nraise_rad = -0.5", "scan.raise_rad"),
            ("paper", "[grasp]\nforce_n = 1e300", "grasp.force_n"),
            ("paper", "[grasp]\nforce_n = 500.0", "grasp.force_n"),
            ("paper", "[grasp]\nlift_m = 1e6", "grasp.lift_m"),
            (
                "paper",
                "[grasp]\ndrop_point = [0.0, 0.6, 0.1]",
                "grasp.drop_point[0]",
            ),
            (
                "paper",
                "[grasp]\ndrop_point = [0.75, 0.85, -0.2]",
                "grasp.drop_point[2]",
            ),
            (
                "map",
                "[grasp.release]\nkind = \"lowered\"\nabove_rim_m = 0.02\nspot_spacing_m = 0.5",
                "grasp.release.spot_spacing_m",
            ),
            (
                "paper",
                "[localization]\nsweep_speed_m_s = 1e9",
                "localization.sweep_speed_m_s",
            ),
            (
                "paper",
                "[motion.carry]\nspeed_m_s = 1e9",
                "motion.carry.speed_m_s",
            ),
            (
                "paper",
                "[motion.travel]\nspeed_rad_s = 1e9",
                "motion.travel.speed_rad_s",
            ),
            (
                "paper",
                "[localization]\ncontact_force_n = 500.0",
                "localization.contact_force_n",
            ),
            (
                "paper",
                "[localization]\nprobe_opening_m = 0.5",
                "localization.probe_opening_m",
            ),
            ("paper", "[scan]\npan_end_rad = 100.0", "scan.pan_end_rad"),
            (
                "paper",
                "[grasp]\nrelease_wait_s = 1e9",
                "grasp.release_wait_s",
            ),
            (
                "map",
                "[grasp]\nrelease_lean_rad = 2.0",
                "grasp.release_lean_rad",
            ),
            (
                "paper",
                "[localization.without_second_contact]\nkind = \"repeat_line\"\nmax_repeats = 1000000000",
                "localization.without_second_contact.max_repeats",
            ),
            (
                "map",
                "[scan.pattern]\nmax_passes = 0",
                "scan.pattern.max_passes",
            ),
        ] {
            let message = refused(method, text);
            assert!(
                message.starts_with(&format!("{field}: ")),
                "{text}: {message}"
            );
            assert!(message.len() < 160, "{message}");
        }
    }

    #[test]
    fn a_rule_that_ray_intersection_never_reads_is_refused_beside_it() {
        for (text, field) in [
            (
                "[localization.orthogonal_out_of_reach]\nkind = \"centre_from_lines\"",
                "localization.orthogonal_out_of_reach",
            ),
            (
                "[localization.span_fit]\nkind = \"within_diameter\"",
                "localization.span_fit",
            ),
        ] {
            for method in ["paper", "baseline"] {
                let error = refused(method, text);
                assert!(error.starts_with(field), "{method}: {error}");
                assert!(error.contains("ray_intersection"), "{error}");
            }
            // Beside the circle's estimate it is read, and taken.
            let tuned = Method::named("tuned").unwrap();
            assert!(
                tuned.with_overrides(text, &Workcell::default()).is_ok(),
                "{text}"
            );
        }
    }

    #[test]
    fn a_rule_the_search_or_the_scan_pattern_never_reads_is_refused() {
        let whole_table = "[search]\nkind = \"whole_table\"\nmax_finds_per_line = 3\n\
                           min_object_height_m = 0.1\n[search.area]\ncentre = [0.0, 0.65]\n\
                           rear = [0.0, 1.0]\nhalf_length_m = 0.4\nhalf_width_m = 0.4\n\
                           [localization.probe_height]\nkind = \"fixed\"\nheight_m = 0.04\n\
                           [grasp.height]\nkind = \"fixed\"\nheight_m = 0.1";
        let error = refused("paper", whole_table);
        assert!(
            error.starts_with("scan: a whole-table search never reads it"),
            "{error}"
        );
        assert!(
            !Method::named("baseline")
                .unwrap()
                .to_toml()
                .contains("[scan")
        );
        let skin = "[search]\nkind = \"skin\"";
        assert!(refused("baseline", skin).starts_with("scan: the skin search needs"));
        // The pan has no step and nothing after a descent: both are the descents' own.
        for text in [
            "[scan.pattern]\npan_step_rad = 0.14",
            "[scan.pattern.after_clearing]\nkind = \"descend_again\"\nmax_repeats = 1",
        ] {
            let error = refused("map", text);
            assert!(error.starts_with("scan.pattern"), "{error}");
            assert!(error.contains("unknown"), "{error}");
        }
        let unexplained = refused("map", "[scan.pattern]\nexplained_within_m = 0.0");
        assert!(unexplained.starts_with("scan.pattern.explained_within_m: must be positive"));
        let again = "[scan.pattern.after_clearing]\nkind = \"descend_again\"\nmax_repeats = 1";
        let tuned = Method::named("tuned").unwrap();
        assert!(tuned.with_overrides(again, &Workcell::default()).is_ok());
    }

    #[test]
    fn a_whole_table_search_stays_on_the_table() {
        let error = refused("baseline", "[search.area]\nhalf_width_m = 0.45");
        assert!(
            error.starts_with("search.area: reaches off the table at (-0.45, "),
            "{error}"
        );
        let baseline = Method::named("baseline").unwrap();
        let narrower = "[search.area]\nhalf_width_m = 0.3";
        assert!(
            baseline
                .with_overrides(narrower, &Workcell::default())
                .is_ok()
        );
    }

    #[test]
    fn a_motion_too_slow_to_end_within_any_time_limit_is_refused() {
        for (text, field) in [
            (
                "[motion]\ndescend_speed_m_s = 5e-324",
                "motion.descend_speed_m_s",
            ),
            (
                "[motion.carry]\naccel_m_s2 = 1e-15",
                "motion.carry.accel_m_s2",
            ),
            (
                "[motion.travel]\nspeed_rad_s = 1e-9",
                "motion.travel.speed_rad_s",
            ),
            (
                "[scan.descent]\naccel_rad_s2 = 1e-15",
                "scan.descent.accel_rad_s2",
            ),
        ] {
            let error = refused("tuned", text);
            assert!(error.starts_with(&format!("{field}: ")), "{error}");
            assert!(error.contains("too slow"), "{error}");
        }
        // A crawl that still crosses the table within a day is a plan.
        let tuned = Method::named("tuned").unwrap();
        let crawl = "[motion]\ndescend_speed_m_s = 1e-3";
        assert!(tuned.with_overrides(crawl, &Workcell::default()).is_ok());
    }

    #[test]
    fn a_key_beside_a_rule_kind_without_fields_is_refused() {
        for (method, text, field) in [
            (
                "paper",
                "[scan.pattern.after_clearing]\nkind = \"next_step\"\nx = 1",
                "scan.pattern.after_clearing.x",
            ),
            (
                "paper",
                "[localization.force_filter]\nkind = \"sensor\"\nx = 1",
                "localization.force_filter.x",
            ),
            (
                "paper",
                "[motion.travel_route]\nkind = \"direct\"\nx = 1",
                "motion.travel_route.x",
            ),
            (
                "paper",
                "[localization.without_second_contact]\nkind = \"next_line\"\nx = 1",
                "localization.without_second_contact.x",
            ),
            (
                "paper",
                "[grasp.after_failure]\nkind = \"next_offset\"\nx = 1",
                "grasp.after_failure.x",
            ),
            (
                "paper",
                "[grasp.approach_side]\nkind = \"along_v2\"\nx = 1",
                "grasp.approach_side.x",
            ),
            (
                "paper",
                "[grasp.after_giving_up]\nkind = \"move_on\"\nx = 1",
                "grasp.after_giving_up.x",
            ),
            (
                "paper",
                "[grasp.hold_check]\nkind = \"trust\"\nx = 1",
                "grasp.hold_check.x",
            ),
        ] {
            let message = refused(method, text);
            assert_eq!(message, format!("{field}: unknown parameter"), "{text}");
        }
    }

    #[test]
    fn every_named_method_lies_within_the_cell() {
        for name in crate::METHOD_NAMES {
            let method = Method::named(name).unwrap();
            assert_eq!(method.validate(&Workcell::default()), Ok(()), "{name}");
        }
    }
}

//! Every parameter of the method, with the paper's value or the reason for ours.

use std::f64::consts::PI;

use nalgebra::{Point2, Point3, Vector2};

use crate::geometry::{GraspOffset, OrientedRect, grasp_offsets};

const DEG: f64 = PI / 180.0;

/// How the centre of an object follows from the two contacts of Algorithm 1.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum CentreEstimate {
    /// The paper: the intersection of the rays p1 + s·v1 and p2 + s·v2. Across the first sweep
    /// it only knows which sweep line hit: off by up to the object's radius plus half the
    /// finger (≈ 5 cm), and that error lies along the grasp's approach.
    RayIntersection,
    /// Ours: the first contact is often a graze on the object's flank, so the next sweep line
    /// runs too. If it also touches, the object spans both lines and a circle of `radius_m`
    /// through the two contacts (at least half a radius behind them: a flat face looks the
    /// same) places the centre; the orthogonal sweep then runs through it and meets the object
    /// head-on, and the centre is the surface it found plus `radius_m`. If only one line
    /// touches (an object narrower than the step), `refinements` sweeps through the estimate,
    /// alternately along v1 and v2, fix one coordinate each from the surface found plus
    /// `radius_m`.
    SurfacesPlusRadius { radius_m: f64, refinements: usize },
}

#[derive(Debug, Clone, PartialEq)]
pub struct MethodConfig {
    // --- Rough scan (paper II-B, Fig. 3) ---
    /// First (rightmost, +x) and last pan angle of the stretched arm. Pan 90° points along +y;
    /// 35°…145° sweeps the arm over every reachable point of the table (x ±0.43 m from
    /// y ≈ 0.25 m on), with the forearm's pads reaching past the table's sides.
    pub scan_pan_start_rad: f64,
    pub scan_pan_end_rad: f64,
    /// Sideways step. The stretched arm's pads sense a strip 13–15 cm wide; an object at least
    /// 6 cm across is under some descent if the strips' gaps at the farthest pad (1.24 m from
    /// the base) stay below 13 + 6 cm: ≤ 8.8°. 8°.
    pub scan_pan_step_rad: f64,
    /// How far the stretched arm is raised between descents: the pads near the elbow clear
    /// the tallest object (27 cm) by 4 cm at 0.6 m from the base. Sideways moves also stop on
    /// a touch, so an object nearer the base that the raised arm meets is found that way.
    pub scan_raise_rad: f64,
    /// Lowest point of the descent: the arm horizontal, its pads over the table 10.3 cm above
    /// it (the paper's 10 cm safety height).
    pub scan_lowest_raise_rad: f64,
    /// Descent speed of the shoulder. The stop takes up to one skin period plus the latency
    /// (≈ 53 ms) and a deceleration at `scan_descent.accel_rad_s2`; 0.12 rad/s keeps the
    /// overshoot at the forearm's end (1.1 m out) under the 15–20 mm of the air cushion.
    pub scan_descent: blindgrasp_hardware::JointMoveSettings,
    /// Free joint moves (URScript defaults).
    pub travel: blindgrasp_hardware::JointMoveSettings,
    /// The move to the basket with an object in hand, a straight line at `carry_height_m`.
    pub carry: blindgrasp_hardware::LinearMoveSettings,

    // --- Pad projection (II-C) ---
    /// Inflation of the touched pad's footprint, for objects that hit the pad's edge. The paper
    /// does not give its value; a typical object radius, 4 cm.
    pub pad_margin_m: f64,

    // --- Precise localization (Algorithm 1) ---
    /// Height of the probe's centre (tool pointing down). The paper probes at the touched
    /// pad's lowest point, near the object's top; pushed that high, every object here topples
    /// before its resistance reaches a detectable force (a 450 g can needs 0.7 N at its top,
    /// under the F/T noise). Below r/μ ≈ 4.5 cm the objects slide instead and push back with
    /// μ·m·g ≥ 3.5 N. The leading finger spans 0.5–7.7 cm.
    pub probe_height_m: f64,
    /// The fingers open fully along the sweep so that one finger leads, alone, 10.6 cm ahead of
    /// the tool centre and below the palm: what touches is thin and low.
    pub probe_opening_m: f64,
    /// Spacing of the sweep lines: the leading finger is 2.5 cm wide and the narrowest object
    /// side 6 cm; lines 8 cm apart cannot pass either side of an object.
    pub sweep_step_m: f64,
    /// Slow enough that the 50 ms force filter plus the stop push an object only millimetres.
    pub sweep_speed_m_s: f64,
    /// Force against the motion that means contact: ~4σ of the filtered UR10e noise, above the
    /// tool's own inertia (1.2 N at 1.2 m/s²), below the sliding resistance of the lightest
    /// object (3.5 N).
    pub contact_force_n: f64,
    /// How far outside the area the sweeps start and end, beyond the finger's lead: the area
    /// bounds where objects' centres can be, and an object reaches out by up to 5 cm.
    pub sweep_clearance_m: f64,
    /// The orthogonal sweep runs this far nearer the base than p1's tool centre: the finger's
    /// lead (10.6 cm) plus a typical object radius (4 cm), to cross the object's middle.
    pub orthogonal_depth_m: f64,
    /// How the two contacts become a centre.
    pub centre_estimate: CentreEstimate,
    /// Arm configurations must keep every link at least this far above the table top (IK's
    /// elbow-down solutions reach 0.3 m under it; a lateral grasp at 5 cm brings the flange
    /// within 4 mm of it).
    pub min_arm_clearance_m: f64,
    /// Height for moving the tool over the table between sweeps and grasps.
    pub travel_height_m: f64,
    /// Vertical moves down to the probe or grasp height.
    pub descend_speed_m_s: f64,

    // --- Grasping (II-D) ---
    /// The paper grasps at the touched pad's lowest point, near the object's top, where the
    /// RG6's 25 mm finger pads find little to hold; we grasp this far below it (below the
    /// bottles' necks and the Windex head), never lower than `min_grasp_height_m`. (Taking the
    /// pad's underside above the estimated centre instead was tried: it raised grasps into
    /// poses the arm could not reach and cleared fewer runs.)
    pub grasp_depth_below_pad_m: f64,
    pub min_grasp_height_m: f64,
    /// Squeeze per finger (RG6: up to 120 N); a third of it holds every object firmly.
    pub grasp_force_n: f64,
    /// The lateral approach starts this far before the grasp centre.
    pub approach_distance_m: f64,
    pub approach_speed_m_s: f64,
    /// Below this width the fingers closed on nothing (the paper's width criterion).
    pub min_grip_width_m: f64,
    /// The initial grasp and its refinements, tried in order (the paper's G_i).
    pub grasp_offsets: Vec<GraspOffset>,
    /// Lift after a successful grasp, and where the object is let go (above the basket's
    /// middle, tool horizontal along +x).
    pub lift_m: f64,
    /// The held object is lifted at least to this height before the transfer, clear of the
    /// robot's base and the other objects.
    pub carry_height_m: f64,
    pub drop_point: Point3<f64>,

    // --- Baseline (II-E) ---
    /// The whole table within reach, swept like Algorithm 1's rectangle.
    pub baseline_area: OrientedRect,
    /// The paper lowered the F/T sensitivity for the baseline's long sweeps.
    pub baseline_contact_force_n: f64,
    /// Without a pad touch there is no object height: grasp the bodies at 10 cm, below every
    /// neck and within every body (19–27 cm tall objects).
    pub baseline_grasp_height_m: f64,
}

impl Default for MethodConfig {
    fn default() -> Self {
        let finger_lead_m = 0.15 / 2.0 + 0.031;
        MethodConfig {
            scan_pan_start_rad: 35.0 * DEG,
            scan_pan_end_rad: 145.0 * DEG,
            scan_pan_step_rad: 8.0 * DEG,
            scan_raise_rad: 0.5,
            scan_lowest_raise_rad: 0.0,
            scan_descent: blindgrasp_hardware::JointMoveSettings {
                speed_rad_s: 0.12,
                accel_rad_s2: 2.8,
            },
            travel: blindgrasp_hardware::JointMoveSettings::default(),
            carry: blindgrasp_hardware::LinearMoveSettings {
                speed_m_s: 0.5,
                accel_m_s2: 0.8,
            },
            pad_margin_m: 0.04,
            probe_height_m: 0.04,
            probe_opening_m: 0.15,
            sweep_step_m: 0.08,
            sweep_speed_m_s: 0.05,
            contact_force_n: 3.0,
            sweep_clearance_m: 0.07,
            orthogonal_depth_m: finger_lead_m + 0.04,
            // Measured on the five objects at (0, 0.6): the paper's estimate was 58–86 mm off
            // and cleared 4 of 10 runs; this one 8–27 mm, 40 of 40 (BENCHMARKS.md).
            centre_estimate: CentreEstimate::SurfacesPlusRadius {
                radius_m: 0.04,
                refinements: 1,
            },
            min_arm_clearance_m: 0.0,
            travel_height_m: 0.36,
            descend_speed_m_s: 0.15,
            grasp_depth_below_pad_m: 0.10,
            // A lateral grasp lower than about 7 cm cannot be reached without a link in the
            // table (IK over the workspace); 8 cm.
            min_grasp_height_m: 0.08,
            grasp_force_n: 40.0,
            approach_distance_m: 0.20,
            approach_speed_m_s: 0.1,
            min_grip_width_m: 0.02,
            grasp_offsets: grasp_offsets(),
            lift_m: 0.15,
            carry_height_m: 0.45,
            drop_point: Point3::new(0.75, 0.85, 0.45),
            baseline_area: OrientedRect {
                centre: Point2::new(0.0, 0.65),
                rear: Vector2::y(),
                half_length_m: 0.40,
                half_width_m: 0.40,
            },
            baseline_contact_force_n: 4.0,
            baseline_grasp_height_m: 0.10,
        }
    }
}

impl MethodConfig {
    /// How far the leading finger's front is ahead of the tool centre during sweeps.
    pub fn finger_lead_m(&self, finger_thickness_m: f64) -> f64 {
        self.probe_opening_m / 2.0 + finger_thickness_m
    }
}

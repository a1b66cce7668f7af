//! What the method did, as a timeline: phases, touches, sweeps, estimates, grasps.

use nalgebra::{Point2, Point3, Vector2};

use blindgrasp_hardware::StopCause;
use blindgrasp_model::ur10e::ScanArm;
use serde::Serialize;

use crate::algorithm1::{Blocked, SweepRole};
use crate::geometry::{GraspPose, OrientedRect, Sweep};

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Phase {
    RoughScan,
    Localization,
    Grasping,
    Placing,
    BaselineSweeps,
    Done,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "event", rename_all = "snake_case")]
pub enum Event {
    Phase {
        phase: Phase,
    },
    /// The wrist's noise at rest, from this many samples, and the force mean chosen from it.
    ForceNoise {
        sigma_n: f64,
        samples: usize,
        window_samples: usize,
    },
    /// One descent of the rough scan at a pan angle, down to the arm's shape `arm` unless it
    /// touched.
    Descent {
        pan_rad: f64,
        touched: bool,
        #[serde(flatten)]
        arm: ScanArm,
    },
    /// One pan of the arm in the shape `arm`, from a pan angle to where it stopped.
    Pan {
        from_rad: f64,
        to_rad: f64,
        touched: bool,
        #[serde(flatten)]
        arm: ScanArm,
    },
    /// A pad fired; its footprint (inflated) is the area to search, its lowest and highest
    /// points at the detection how tall what it met can be.
    SkinTouch {
        pad: usize,
        area: OrientedRect,
        pad_lowest_m: f64,
        pad_highest_m: f64,
    },
    /// The last touch's area lies wholly off the table (`scan.off_table_touches = passed`):
    /// not searched.
    TouchOffTable,
    /// A probe sweep, why it ran, and where it felt something (the tool centre), if it did;
    /// the leading finger's front is `lead_m` ahead of the tool centre, `finger_width_m` wide.
    Sweep {
        role: SweepRole,
        sweep: Sweep,
        contact: Option<Point2<f64>>,
        lead_m: f64,
        finger_width_m: f64,
    },
    /// A sweep that could not start: every reachable start landed on something, or none was
    /// within reach.
    SweepBlocked {
        role: SweepRole,
        sweep: Sweep,
        blocked: Blocked,
    },
    /// Two contacts and the centre their rays give.
    CentreEstimate {
        p1: Point2<f64>,
        v1: Vector2<f64>,
        p2: Point2<f64>,
        v2: Vector2<f64>,
        centre: Point2<f64>,
        grasp_height_m: f64,
    },
    /// The area held nothing the probe could find.
    NothingFound,
    GraspAttempt {
        attempt: usize,
        pose: GraspPose,
        width_m: f64,
        success: bool,
    },
    /// The closed probe found the object's top at `top_m` under `GraspFrom::AboveWhenLow`'s
    /// height: the grasps come from above, the tool centre at `height_m`.
    GraspFromAbove {
        centre: Point2<f64>,
        top_m: f64,
        height_m: f64,
    },
    /// `AlongAxis::EndsSwept`: the probe touched the low object's two ends along its axis;
    /// the grasps from above close at their `middle` instead of the `estimate`.
    LyingMiddle {
        estimate: Point2<f64>,
        middle: Point2<f64>,
    },
    /// The grasp closed wider than a face, taken as across a corner: turned grasps follow.
    GraspTooWide {
        width_m: f64,
        wider_than_m: f64,
    },
    /// The lifted grasp weighed: the load the wrist gained since the approach's start, the
    /// noise (σ) of that difference, and the verdict.
    Weighed {
        load_n: f64,
        noise_n: f64,
        held: bool,
    },
    /// A grasp pose the arm cannot reach; skipped.
    GraspUnreachable {
        attempt: usize,
        pose: GraspPose,
    },
    Released,
    GaveUp,
    /// The probe came down on an object — where the method gave up on it, or before a grasp
    /// under `GraspFrom::AboveWhenLow` — : the top it landed on (`None`: nothing there), and
    /// whether that is an object lying down, which no lateral grasp holds (left there unless
    /// grasped from above).
    ObjectTop {
        centre: Point2<f64>,
        top_m: Option<f64>,
        lying: bool,
    },
    /// A watched free move stopped on something: the tool centre there, and what fired.
    FreeMoveStopped {
        motion: FreeMove,
        tcp: Point3<f64>,
        cause: StopCause,
    },
}

/// The free moves a method watches.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum FreeMove {
    Travel,
    Carry,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TimedEvent {
    pub time_s: f64,
    #[serde(flatten)]
    pub event: Event,
}

/// Sees every event as it happens, with the robot in the state it is then in (the simulator's
/// runner uses this to compare estimates with the truth).
pub trait Observer<R> {
    fn on_event(&mut self, robot: &R, event: &TimedEvent);
}

/// An observer that looks at nothing.
impl<R> Observer<R> for () {
    fn on_event(&mut self, _: &R, _: &TimedEvent) {}
}

/// Two observers, each seeing every event.
impl<R, A: Observer<R>, B: Observer<R>> Observer<R> for (A, B) {
    fn on_event(&mut self, robot: &R, event: &TimedEvent) {
        self.0.on_event(robot, event);
        self.1.on_event(robot, event);
    }
}

/// An observer that may not be there.
impl<R, O: Observer<R>> Observer<R> for Option<O> {
    fn on_event(&mut self, robot: &R, event: &TimedEvent) {
        if let Some(observer) = self {
            observer.on_event(robot, event);
        }
    }
}

impl<R, O: Observer<R> + ?Sized> Observer<R> for &mut O {
    fn on_event(&mut self, robot: &R, event: &TimedEvent) {
        (**self).on_event(robot, event);
    }
}

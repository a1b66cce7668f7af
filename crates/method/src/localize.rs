//! Precise localization with the wrist force sensor (the paper's Algorithm 1).

use nalgebra::{Point2, Point3, Vector2, Vector3};

use blindgrasp_hardware::{LinearMoveSettings, Robot, StopWhen};

use crate::config::CentreEstimate;
use crate::events::{Event, Observer};
use crate::geometry::{
    OrientedRect, Sweep, circle_through, orthogonal_sweep, ray_intersection, surfaces_plus_radius,
    sweep,
};
use crate::session::{Session, Step, is_unreachable};

/// How far a sweep's start moves back when the probe lands on something, and how far at most.
const LANDING_RETREAT_M: f64 = 0.05;
const MAX_LANDING_RETREAT_M: f64 = 0.15;

/// Two contacts with their directions, and the centre they give.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Localization {
    pub p1: Point2<f64>,
    pub v1: Vector2<f64>,
    pub p2: Point2<f64>,
    pub v2: Vector2<f64>,
    pub centre: Point2<f64>,
}

impl<R: Robot, O: Observer<R>> Session<'_, R, O> {
    fn finger_lead_m(&self) -> f64 {
        self.config
            .finger_lead_m(2.0 * self.robot.gripper_model().finger_half_m.y)
    }

    /// Runs one sweep; the tool centre where the force rose, if it did. A start the arm cannot
    /// reach, or where the probe lands on something, moves back along the sweep until it can
    /// be reached and is clear.
    pub fn probe_sweep(&mut self, line: Sweep, threshold_n: f64) -> Step<Option<Point2<f64>>> {
        let direction = line.direction();
        let rotation = Self::probe_rotation(direction);
        let height = self.config.probe_height_m;
        let length = (line.end - line.start).norm();
        let mut start = line.start;
        let mut placed = false;
        while (start - line.start).norm() < length - 0.05 {
            match self.place_tool(start, height, rotation) {
                Ok(outcome) if outcome.detection.is_none() => {
                    placed = true;
                    break;
                }
                // Landed on something: rise and start further back.
                Ok(_) => {
                    self.rise()?;
                    start -= direction * LANDING_RETREAT_M;
                    if (start - line.start).norm() > MAX_LANDING_RETREAT_M {
                        break;
                    }
                }
                Err(e) if is_unreachable(&e) => start += direction * 0.02,
                Err(e) => return Err(e),
            }
        }
        if !placed {
            self.emit(Event::Sweep {
                sweep: line,
                contact: None,
            });
            self.rise()?;
            return Ok(None);
        }
        // An end the arm cannot reach in a straight line (near the base, or past its reach)
        // comes nearer the start until it can; planning fails before anything moves.
        let stop =
            StopWhen::force_against(Vector3::new(direction.x, direction.y, 0.0), threshold_n);
        let speed = LinearMoveSettings::at_speed(self.config.sweep_speed_m_s);
        let mut end = line.end;
        let contact = loop {
            if (end - start).norm() < 0.05 {
                break None;
            }
            match self
                .robot
                .move_linear(Point3::new(end.x, end.y, height), speed, stop)
            {
                Ok(outcome) => break outcome.detection.map(|d| Point2::new(d.tcp.x, d.tcp.y)),
                Err(e) if is_unreachable(&e) => end -= direction * 0.03,
                Err(e) => return Err(e),
            }
        };
        self.emit(Event::Sweep {
            sweep: Sweep { start, end },
            contact,
        });
        // Back off the object before rising, so the fingers do not drag it along.
        if contact.is_some() {
            let tcp = self.robot.tcp_pose().translation.vector;
            let back = Point3::new(
                tcp.x - direction.x * 0.03,
                tcp.y - direction.y * 0.03,
                tcp.z,
            );
            match self
                .robot
                .move_linear(back, LinearMoveSettings::at_speed(0.05), StopWhen::NEVER)
            {
                Ok(_) => {}
                Err(e) if is_unreachable(&e) => {}
                Err(e) => return Err(e),
            }
        }
        self.rise()?;
        Ok(contact)
    }

    /// Algorithm 1 over `area`: sweeps towards the base from left to right; on a contact the
    /// orthogonal sweep; two contacts give the centre. A first contact the orthogonal sweep
    /// cannot confirm is discarded and the search goes on with the next sweep line.
    pub fn localize(
        &mut self,
        area: &OrientedRect,
        threshold_n: f64,
    ) -> Step<Option<Localization>> {
        let lead = self.finger_lead_m();
        let (step, clearance) = (self.config.sweep_step_m, self.config.sweep_clearance_m);
        for index in 0.. {
            let Some(line) = sweep(area, index, step, lead, clearance) else {
                break;
            };
            let Some(p1) = self.probe_sweep(line, threshold_n)? else {
                continue;
            };
            let v1 = line.direction();
            // Ours: the next line too. If it also touches, the object spans both, and a circle
            // of the assumed radius through the two contacts places its centre; the orthogonal
            // sweep then runs through that centre and meets the object head-on.
            let spanned = match self.config.centre_estimate {
                CentreEstimate::SurfacesPlusRadius { radius_m, .. } => {
                    match sweep(area, index + 1, step, lead, clearance) {
                        Some(next) => self.probe_sweep(next, threshold_n)?.map(|p1b| {
                            circle_through(p1 + v1 * lead, p1b + v1 * lead, radius_m, v1)
                        }),
                        None => None,
                    }
                }
                CentreEstimate::RayIntersection => None,
            };
            let depth = match spanned {
                Some(centre) => (centre - p1).dot(&v1),
                None => self.config.orthogonal_depth_m,
            };
            let orthogonal = orthogonal_sweep(area, p1, depth, lead, clearance);
            if let Some(p2) = self.probe_sweep(orthogonal, threshold_n)? {
                let v2 = orthogonal.direction();
                let centre = match (self.config.centre_estimate, spanned) {
                    (CentreEstimate::RayIntersection, _) => ray_intersection(p1, v1, p2, v2),
                    // Along v1 from the two-line fit, along v2 from the head-on contact.
                    (CentreEstimate::SurfacesPlusRadius { radius_m, .. }, Some(fit)) => {
                        let depth = lead + radius_m;
                        surfaces_plus_radius(fit - v1 * depth, v1, p2, v2, depth)
                    }
                    (
                        CentreEstimate::SurfacesPlusRadius {
                            radius_m,
                            refinements,
                        },
                        None,
                    ) => self.refine(p1, v1, p2, v2, lead + radius_m, refinements, threshold_n)?,
                };
                return Ok(Some(Localization {
                    p1,
                    v1,
                    p2,
                    v2,
                    centre,
                }));
            }
        }
        self.emit(Event::NothingFound);
        Ok(None)
    }

    /// Sweeps through the estimate, alternately along `v1` and `v2`; each contact replaces
    /// the one that fixed its coordinate. `depth_m`: from the tool centre at a contact to the
    /// object's assumed centre.
    #[allow(clippy::too_many_arguments)]
    fn refine(
        &mut self,
        p1: Point2<f64>,
        v1: Vector2<f64>,
        p2: Point2<f64>,
        v2: Vector2<f64>,
        depth_m: f64,
        refinements: usize,
        threshold_n: f64,
    ) -> Step<Point2<f64>> {
        let (mut along, mut across) = (p1, p2);
        let mut centre = surfaces_plus_radius(along, v1, across, v2, depth_m);
        let back = depth_m + self.config.sweep_clearance_m;
        for k in 0..refinements {
            let v = if k % 2 == 0 { v1 } else { v2 };
            let line = Sweep {
                start: centre - v * (depth_m + back),
                end: centre + v * 0.1,
            };
            let Some(contact) = self.probe_sweep(line, threshold_n)? else {
                break;
            };
            if k % 2 == 0 {
                along = contact;
            } else {
                across = contact;
            }
            centre = surfaces_plus_radius(along, v1, across, v2, depth_m);
        }
        Ok(centre)
    }
}

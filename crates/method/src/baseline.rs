//! The end-effector-only baseline (paper II-E): no skin; the whole table is explored with the
//! probe sweeps of Algorithm 1, and each object found is grasped as in the paper's method.

use nalgebra::Point2;

use blindgrasp_hardware::Robot;

use crate::events::{Event, Observer, Phase};
use crate::geometry::{GraspPose, OrientedRect, orthogonal_sweep, ray_intersection, sweep};
use crate::session::{Session, Step};

/// Objects cleared from one sweep line before moving on to the next.
const MAX_FINDS_PER_LINE: usize = 3;

impl<R: Robot, O: Observer<R>> Session<'_, R, O> {
    pub fn baseline(&mut self) -> Step<()> {
        self.emit(Event::Phase {
            phase: Phase::BaselineSweeps,
        });
        self.go_home()?;
        let config = self.config;
        let area = config.baseline_area;
        let lead = config.finger_lead_m(2.0 * self.robot.gripper_model().finger_half_m.y);
        let threshold = config.baseline_contact_force_n;
        for index in 0.. {
            let Some(line) = sweep(
                &area,
                index,
                config.sweep_step_m,
                lead,
                config.sweep_clearance_m,
            ) else {
                break;
            };
            for _ in 0..MAX_FINDS_PER_LINE {
                let Some(p1) = self.probe_sweep(line, threshold)? else {
                    break;
                };
                // Only the orthogonal part of Algorithm 1 is left: across this line, starting
                // from the previous line (swept clear) rather than the table's edge.
                let local = OrientedRect {
                    centre: line_point_nearest(&area, p1),
                    half_width_m: config.sweep_step_m,
                    ..area
                };
                let orthogonal = orthogonal_sweep(
                    &local,
                    p1,
                    config.orthogonal_depth_m,
                    lead,
                    config.sweep_clearance_m,
                );
                let Some(p2) = self.probe_sweep(orthogonal, threshold)? else {
                    continue;
                };
                let (v1, v2) = (line.direction(), orthogonal.direction());
                let centre = ray_intersection(p1, v1, p2, v2);
                let height = config.baseline_grasp_height_m;
                self.emit(Event::CentreEstimate {
                    p1,
                    v1,
                    p2,
                    v2,
                    centre,
                    grasp_height_m: height,
                });
                self.grasp_and_place(
                    GraspPose {
                        centre,
                        approach: v2,
                    },
                    height,
                )?;
                self.go_home()?;
            }
        }
        Ok(())
    }
}

/// The point of the area's centre line (along its length) level with `p`.
fn line_point_nearest(area: &OrientedRect, p: Point2<f64>) -> Point2<f64> {
    let across = (p - area.centre).dot(&area.left());
    area.centre + area.left() * across
}

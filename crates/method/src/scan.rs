//! The whole-body rough scan (paper II-B, Fig. 3): the stretched arm steps from right to left
//! and descends at every step, watching every pad.

use blindgrasp_hardware::{Detection, Robot, StopCause, StopWhen};
use blindgrasp_model::Joints;
use blindgrasp_model::ur10e::Ur10e;

use crate::events::{Event, Observer, Phase};
use crate::geometry::{GraspPose, pad_footprint};
use crate::session::{Session, Step};

/// Touches met while getting back to a scan pose before giving up on it.
const MAX_TOUCHES_PER_MOVE: usize = 3;

impl<R: Robot, O: Observer<R>> Session<'_, R, O> {
    pub fn rough_scan(&mut self) -> Step<()> {
        self.emit(Event::Phase {
            phase: Phase::RoughScan,
        });
        let config = self.config;
        let steps = ((config.scan_pan_end_rad - config.scan_pan_start_rad)
            / config.scan_pan_step_rad)
            .floor() as usize;
        for k in 0..=steps {
            let pan = config.scan_pan_start_rad + k as f64 * config.scan_pan_step_rad;
            let raised = Ur10e::stretched(pan, config.scan_raise_rad);
            self.reach_scan_pose(raised)?;
            let down = self.robot.move_joints(
                Ur10e::stretched(pan, config.scan_lowest_raise_rad),
                config.scan_descent,
                StopWhen::skin(),
            )?;
            self.emit(Event::Descent {
                pan_rad: pan,
                touched: down.detection.is_some(),
            });
            match down.detection {
                Some(detection) => {
                    self.robot
                        .move_joints(raised, config.scan_descent, StopWhen::NEVER)?;
                    self.search_and_clear(&detection)?;
                    self.emit(Event::Phase {
                        phase: Phase::RoughScan,
                    });
                }
                None => {
                    self.robot
                        .move_joints(raised, config.travel, StopWhen::NEVER)?;
                }
            }
        }
        Ok(())
    }

    /// Moves to a raised scan pose, handling any object the arm meets on the way.
    fn reach_scan_pose(&mut self, raised: Joints) -> Step<()> {
        for _ in 0..MAX_TOUCHES_PER_MOVE {
            let moved = self
                .robot
                .move_joints(raised, self.config.travel, StopWhen::skin())?;
            let Some(detection) = moved.detection else {
                return Ok(());
            };
            self.search_and_clear(&detection)?;
        }
        self.robot
            .move_joints(raised, self.config.travel, StopWhen::NEVER)?;
        Ok(())
    }

    /// A pad fired: search its footprint with the probe, grasp what is there, then go back
    /// over the table by way of the home pose.
    fn search_and_clear(&mut self, detection: &Detection) -> Step<()> {
        let StopCause::Skin { pads } = &detection.cause else {
            return Ok(());
        };
        let reading = self.robot.skin();
        let Some(&pad) = pads.iter().max_by(|a, b| {
            let value = |p: usize| reading.pads[p].value.unwrap_or(0.0);
            value(**a).total_cmp(&value(**b))
        }) else {
            return Ok(());
        };
        let pads = self.robot.workcell().pads;
        let Some(layout) = pads.into_iter().find(|p| p.index == pad) else {
            return Ok(());
        };
        let (footprint, pad_lowest_m) = pad_footprint(self.robot.arm(), &layout, &detection.joints);
        let area = footprint.inflated(self.config.pad_margin_m);
        self.emit(Event::SkinTouch {
            pad,
            area,
            pad_lowest_m,
        });
        self.go_home()?;
        self.emit(Event::Phase {
            phase: Phase::Localization,
        });
        if let Some(found) = self.localize(&area, self.config.contact_force_n)? {
            let height = (pad_lowest_m - self.config.grasp_depth_below_pad_m)
                .max(self.config.min_grasp_height_m);
            self.emit(Event::CentreEstimate {
                p1: found.p1,
                v1: found.v1,
                p2: found.p2,
                v2: found.v2,
                centre: found.centre,
                grasp_height_m: height,
            });
            self.grasp_and_place(
                GraspPose {
                    centre: found.centre,
                    approach: found.v2,
                },
                height,
            )?;
        }
        self.go_home()
    }

    /// Up, then to the home pose above the table: a safe way between the stretched scan
    /// poses and the tool-down probing poses.
    pub fn go_home(&mut self) -> Step<()> {
        self.rise()?;
        self.travel_to(Ur10e::HOME)?;
        Ok(())
    }
}

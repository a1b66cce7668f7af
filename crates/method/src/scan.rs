//! The whole-body rough scan (paper II-B, Fig. 3): the stretched arm steps from right to left
//! and descends at every step, watching every pad.

use serde::Serialize;

use blindgrasp_hardware::{Detection, Robot, StopCause, StopWhen};
use blindgrasp_model::Joints;
use blindgrasp_model::ur10e::Ur10e;

use crate::events::{Event, Observer, Phase};
use crate::geometry::{OrientedRect, pad_footprint};
use crate::grasp::GraspPlan;
use crate::session::{Session, Step};

/// A pad touched something: where to search, and the pad's lowest point at the touch.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Touch {
    pub pad: usize,
    /// The pad's footprint on the table, inflated (II-C).
    pub area: OrientedRect,
    pub pad_lowest_m: f64,
}

impl<R: Robot, O: Observer<R>> Session<'_, R, O> {
    pub fn rough_scan(&mut self) -> Step<()> {
        self.emit(Event::Phase {
            phase: Phase::RoughScan,
        });
        let config = self.config;
        let scan = &config.scan;
        let steps = ((scan.pan_end_rad - scan.pan_start_rad) / scan.pan_step_rad).floor() as usize;
        for k in 0..=steps {
            let pan = scan.pan_start_rad + k as f64 * scan.pan_step_rad;
            for _ in 0..scan.after_clearing.max_descents() {
                if !self.descend_and_clear(pan)? {
                    break;
                }
            }
        }
        Ok(())
    }

    /// One descent of the stretched arm at `pan`, and the search and grasp of what it
    /// touched; whether it touched.
    fn descend_and_clear(&mut self, pan: f64) -> Step<bool> {
        let config = self.config;
        let scan = &config.scan;
        let raised = Ur10e::stretched(pan, scan.raise_rad);
        let lowest = Ur10e::stretched(pan, scan.lowest_raise_rad);
        self.reach_scan_pose(raised)?;
        let down = self
            .robot
            .move_joints(lowest, scan.descent, StopWhen::skin())?;
        self.emit(Event::Descent {
            pan_rad: pan,
            touched: down.detection.is_some(),
        });
        match down.detection {
            Some(detection) => {
                self.robot
                    .move_joints(raised, scan.descent, StopWhen::NEVER)?;
                self.search_and_clear(&detection)?;
                self.emit(Event::Phase {
                    phase: Phase::RoughScan,
                });
                Ok(true)
            }
            None => {
                self.robot
                    .move_joints(raised, config.motion.travel, StopWhen::NEVER)?;
                Ok(false)
            }
        }
    }

    /// Moves to a raised scan pose, handling any object the arm meets on the way.
    fn reach_scan_pose(&mut self, raised: Joints) -> Step<()> {
        let travel = self.config.motion.travel;
        for _ in 0..self.config.scan.max_touches_per_move {
            let moved = self.robot.move_joints(raised, travel, StopWhen::skin())?;
            let Some(detection) = moved.detection else {
                return Ok(());
            };
            self.search_and_clear(&detection)?;
        }
        self.robot.move_joints(raised, travel, StopWhen::NEVER)?;
        Ok(())
    }

    /// The touch a detection means: the pad that read the most, its footprint and height.
    fn touch_of(&self, detection: &Detection) -> Option<Touch> {
        let StopCause::Skin { pads } = &detection.cause else {
            return None;
        };
        let reading = self.robot.skin();
        let value = |p: usize| reading.pads[p].value.unwrap_or(0.0);
        let &pad = pads
            .iter()
            .max_by(|a, b| value(**a).total_cmp(&value(**b)))?;
        let layout = self
            .robot
            .workcell()
            .pads
            .into_iter()
            .find(|p| p.index == pad)?;
        let (footprint, pad_lowest_m) = pad_footprint(self.robot.arm(), &layout, &detection.joints);
        Some(Touch {
            pad,
            area: footprint.inflated(self.config.scan.pad_margin_m),
            pad_lowest_m,
        })
    }

    /// A pad fired: search its footprint with the probe, grasp what is there, then go back
    /// over the table by way of the home pose.
    fn search_and_clear(&mut self, detection: &Detection) -> Step<()> {
        let Some(touch) = self.touch_of(detection) else {
            return Ok(());
        };
        self.emit(Event::SkinTouch {
            pad: touch.pad,
            area: touch.area,
            pad_lowest_m: touch.pad_lowest_m,
        });
        self.go_home()?;
        self.emit(Event::Phase {
            phase: Phase::Localization,
        });
        let config = self.config;
        let height = self.probe_height_m(Some(touch.pad_lowest_m));
        if let Some(height_m) = height
            && let Some(found) = self.localize(&touch.area, height_m, touch.pad_lowest_m)?
            && let Some(plan) = GraspPlan::new(&found, Some(touch.pad_lowest_m), &config.grasp)
        {
            self.emit_estimate(&found, &plan);
            self.grasp_and_place(plan)?;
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

//! The end-effector-only baseline (paper II-E): no skin; Algorithm 1 over the whole table,
//! each object found grasped as in the paper's method, until the table's last line.

use blindgrasp_hardware::Robot;

use crate::algorithm1::Algorithm1;
use crate::events::{Event, Observer, Phase};
use crate::geometry::OrientedRect;
use crate::grasp::{GraspPlan, Reprobe};
use crate::session::{Session, Step};

impl<R: Robot, O: Observer<R>> Session<'_, R, O> {
    pub fn clear_whole_table(
        &mut self,
        area: &OrientedRect,
        max_finds_per_line: usize,
        min_object_height_m: f64,
    ) -> Step<()> {
        self.emit(Event::Phase {
            phase: Phase::BaselineSweeps,
        });
        self.go_home()?;
        // Validation gives a whole-table search a fixed probe height.
        let Some(height_m) = self.probe_height_m(None) else {
            return Ok(());
        };
        let config = self.config;
        let mut planner = Algorithm1::new(
            *area,
            self.sweep_geometry(height_m, min_object_height_m),
            &config.localization,
        );
        while let Some(found) = self.localize_with(&mut planner, height_m)? {
            if let Some(plan) = GraspPlan::new(&found, None, &config.grasp) {
                self.emit_estimate(&found, &plan);
                let reprobe = Reprobe {
                    height_m,
                    objects_top_m: min_object_height_m,
                };
                self.grasp_and_place(plan, reprobe)?;
                self.go_home()?;
                self.emit(Event::Phase {
                    phase: Phase::BaselineSweeps,
                });
            }
            planner.resume_after_clearing(max_finds_per_line);
        }
        Ok(())
    }
}

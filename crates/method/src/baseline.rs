//! The end-effector-only baseline (paper II-E): no skin; Algorithm 1 over the whole table,
//! each object found grasped as in the paper's method, until the table's last line.

use blindgrasp_hardware::Robot;

use crate::algorithm1::Algorithm1;
use crate::events::{Event, Observer, Phase};
use crate::geometry::OrientedRect;
use crate::grasp::{GraspPlan, Grasper, Reprobe, estimate_event};
use crate::localize::{Localizer, probe_height_m, sweep_geometry};
use crate::session::{Session, Step};

/// The whole-table search over `area`: after each object it clears, the same line again, at
/// most `max_finds_per_line` times; objects at least `min_object_height_m` tall.
pub(crate) fn clear_whole_table<R: Robot, O: Observer<R>>(
    session: &mut Session<'_, R, O>,
    area: &OrientedRect,
    max_finds_per_line: usize,
    min_object_height_m: f64,
) -> Step<()> {
    session.emit(Event::Phase {
        phase: Phase::BaselineSweeps,
    });
    session.go_home()?;
    let config = session.config;
    let gripper = session.robot.gripper_model();
    // Validation gives a whole-table search a fixed probe height.
    let Some(height_m) = probe_height_m(&config.localization, gripper, None) else {
        return Ok(());
    };
    let geometry = sweep_geometry(config, gripper, height_m, min_object_height_m);
    let mut planner = Algorithm1::new(*area, geometry, &config.localization);
    while let Some(found) = Localizer::new(session).localize_with(&mut planner, height_m)? {
        if let Some(plan) = GraspPlan::new(&found, None, &config.grasp) {
            session.emit(estimate_event(&found, &plan));
            let reprobe = Reprobe {
                height_m,
                objects_top_m: min_object_height_m,
            };
            Grasper::new(session, reprobe).grasp_and_place(plan)?;
            session.go_home()?;
            session.emit(Event::Phase {
                phase: Phase::BaselineSweeps,
            });
        }
        planner.resume_after_clearing(max_finds_per_line);
    }
    Ok(())
}

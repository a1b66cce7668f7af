//! A cell's run rehearsed on its model before anything moves: the method's motions on an
//! empty table (the whole scan, since it finds nothing), planned from where the real arm
//! stands by the arm's own kinematics and limits (the fake robot's), and every planned
//! trajectory checked, a controller cycle apart, for a robot part in the table, the basket or
//! below the safety plane (`model::clearance`). The first motion that would strike ends the
//! rehearsal with a refusal naming what it would strike.

use nalgebra::Point3;

use blindgrasp_hardware::fake::FakeRobot;
use blindgrasp_hardware::{
    GripperState, HardwareError, JointMoveSettings, LinearMoveSettings, MotionOutcome, Robot,
    SkinReading, StopWhen, Wrench,
};
use blindgrasp_model::Joints;
use blindgrasp_model::clearance::collision;
use blindgrasp_model::trajectory::Trajectory;
use blindgrasp_model::workcell::Workcell;

/// How far apart in time a planned trajectory is checked: the controller's cycle.
const CHECK_STEP_S: f64 = 0.002;

/// The model of the cell a rehearsal moves.
pub struct DryRun {
    model: FakeRobot,
    /// The motions planned and checked.
    pub motions: usize,
}

impl DryRun {
    /// A rehearsal in `workcell` on an empty table, the arm at `start`.
    pub fn new(workcell: Workcell, start: Joints, time_limit_s: f64) -> DryRun {
        DryRun {
            model: FakeRobot::new(workcell, Vec::new(), time_limit_s).starting_at(start),
            motions: 0,
        }
    }

    /// `path` from where the arm stands, a cycle at a time, clear of the cell's fixed parts.
    fn check(&mut self, path: &Trajectory) -> Result<(), HardwareError> {
        self.motions += 1;
        let workcell = self.model.workcell();
        let opening_m = self.model.gripper().width_m / 2.0;
        let steps = (path.duration() / CHECK_STEP_S).ceil() as usize;
        for k in 0..=steps {
            let t = (k as f64 * CHECK_STEP_S).min(path.duration());
            let frames = workcell.arm.link_frames(&path.joints_at(t));
            if let Some(hit) = collision(workcell, &frames, opening_m) {
                return Err(HardwareError::Refused(format!(
                    "motion {} would put the {:?} into the {:?} {t:.2} s after it starts",
                    self.motions, hit.part, hit.obstacle
                )));
            }
        }
        Ok(())
    }
}

impl Robot for DryRun {
    fn workcell(&self) -> &Workcell {
        self.model.workcell()
    }

    fn time_s(&self) -> f64 {
        self.model.time_s()
    }

    fn joints(&self) -> Joints {
        self.model.joints()
    }

    fn move_joints(
        &mut self,
        target: Joints,
        settings: JointMoveSettings,
        stop: StopWhen,
    ) -> Result<MotionOutcome, HardwareError> {
        let path = self.joint_path(target, settings)?;
        self.check(&path)?;
        self.model.move_joints(target, settings, stop)
    }

    fn move_linear(
        &mut self,
        target: Point3<f64>,
        settings: LinearMoveSettings,
        stop: StopWhen,
    ) -> Result<MotionOutcome, HardwareError> {
        let path = self.linear_path(target, settings)?;
        self.check(&path)?;
        self.model.move_linear(target, settings, stop)
    }

    fn wait(&mut self, duration_s: f64) -> Result<(), HardwareError> {
        self.model.wait(duration_s)
    }

    fn skin(&self) -> SkinReading {
        self.model.skin()
    }

    fn wrench(&self) -> Wrench {
        self.model.wrench()
    }

    fn open_gripper(&mut self, width_m: f64) -> Result<GripperState, HardwareError> {
        self.model.open_gripper(width_m)
    }

    fn close_gripper(&mut self, force_n: f64) -> Result<GripperState, HardwareError> {
        self.model.close_gripper(force_n)
    }

    fn gripper(&self) -> GripperState {
        self.model.gripper()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use blindgrasp_model::ur10e::Ur10e;

    #[test]
    fn a_motion_into_the_table_is_refused_before_it_moves_and_a_clear_one_is_not() {
        let mut rehearsal = DryRun::new(Workcell::default(), Ur10e::HOME, 600.0);
        let tcp = rehearsal.tcp_pose().translation.vector;
        let above = Point3::new(tcp.x, tcp.y, 0.3);
        rehearsal
            .move_linear(above, LinearMoveSettings::at_speed(0.2), StopWhen::NEVER)
            .unwrap();
        assert_eq!(rehearsal.motions, 1);
        let into = Point3::new(tcp.x, tcp.y, -0.05);
        let refused =
            rehearsal.move_linear(into, LinearMoveSettings::at_speed(0.2), StopWhen::NEVER);
        let Err(HardwareError::Refused(why)) = refused else {
            panic!("{refused:?}");
        };
        assert!(why.contains("Table"), "{why}");
        // Refused before it moved: the arm is where the clear motion left it.
        assert!((rehearsal.tcp_pose().translation.vector.z - 0.3).abs() < 1e-6);
    }
}

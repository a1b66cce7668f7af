//! Grasping with retries and placing in the basket (paper II-D).

use nalgebra::{Point3, Vector2, Vector3};

use blindgrasp_hardware::{LinearMoveSettings, Robot, StopWhen};
use blindgrasp_model::trajectory::Trajectory;

use crate::events::{Event, Observer, Phase};
use crate::geometry::GraspPose;
use crate::session::{Session, Step, is_unreachable};

/// How a grasp ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GraspOutcome {
    /// Held, carried and let go over the basket.
    Placed,
    /// Every pose failed or was out of reach.
    GaveUp,
}

impl<R: Robot, O: Observer<R>> Session<'_, R, O> {
    /// The initial lateral grasp at `initial` (jaws centred, approaching along its
    /// direction), then the refinements in order until one holds.
    pub fn grasp_and_place(&mut self, initial: GraspPose, height_m: f64) -> Step<GraspOutcome> {
        self.emit(Event::Phase {
            phase: Phase::Grasping,
        });
        let offsets = self.config.grasp_offsets.clone();
        for (attempt, offset) in offsets.iter().enumerate() {
            let pose = offset.apply(&initial);
            match self.try_grasp(pose, height_m) {
                Ok(Some(width_m)) => {
                    let success = width_m >= self.config.min_grip_width_m
                        && self.robot.gripper().grip_detected;
                    self.emit(Event::GraspAttempt {
                        attempt,
                        pose,
                        width_m,
                        success,
                    });
                    if success {
                        self.place()?;
                        return Ok(GraspOutcome::Placed);
                    }
                    self.withdraw(pose)?;
                }
                Ok(None) => self.emit(Event::GraspUnreachable { attempt, pose }),
                Err(e) if is_unreachable(&e) => {
                    self.emit(Event::GraspUnreachable { attempt, pose });
                    self.rise()?;
                }
                Err(e) => return Err(e),
            }
        }
        self.emit(Event::GaveUp);
        Ok(GraspOutcome::GaveUp)
    }

    /// Approach and close; the width the fingers stopped at, or `None` if out of reach.
    fn try_grasp(&mut self, pose: GraspPose, height_m: f64) -> Step<Option<f64>> {
        let rotation = Self::grasp_rotation(pose.approach);
        let centre = Point3::new(pose.centre.x, pose.centre.y, height_m);
        let start = pose.centre - pose.approach * self.config.approach_distance_m;
        // The whole approach must be drivable before the arm goes anywhere near the object.
        let Ok(at_start) = self.reach(Point3::new(start.x, start.y, height_m), rotation) else {
            return Ok(None);
        };
        let approach = Trajectory::linear_move(
            self.robot.arm(),
            at_start,
            &self.robot.gripper_model().flange_from_tcp(),
            centre,
            LinearMoveSettings::at_speed(self.config.approach_speed_m_s),
        );
        match approach {
            Ok(path) if self.check_clearance(&path).is_ok() => {}
            _ => return Ok(None),
        }
        let max_opening = self.robot.gripper_model().max_opening_m;
        self.robot.open_gripper(max_opening)?;
        if self
            .place_tool(start, height_m, rotation)?
            .detection
            .is_some()
        {
            // Landed on something on the way down: not a place to grasp from.
            self.rise()?;
            return Ok(None);
        }
        // The palm meeting the object (an estimate past its centre) ends the approach: pushed
        // on, the object slides out of the jaws or turns across them.
        let along = Vector3::new(pose.approach.x, pose.approach.y, 0.0);
        self.robot.move_linear(
            centre,
            LinearMoveSettings::at_speed(self.config.approach_speed_m_s),
            StopWhen::force_against(along, self.config.contact_force_n),
        )?;
        Ok(Some(
            self.robot.close_gripper(self.config.grasp_force_n)?.width_m,
        ))
    }

    /// Open, back out along the approach and rise.
    fn withdraw(&mut self, pose: GraspPose) -> Step<()> {
        let max_opening = self.robot.gripper_model().max_opening_m;
        self.robot.open_gripper(max_opening)?;
        let tcp = self.robot.tcp_pose().translation.vector;
        let back = pose.approach * self.config.approach_distance_m;
        let out = Point3::new(tcp.x - back.x, tcp.y - back.y, tcp.z);
        match self.robot.move_linear(
            out,
            LinearMoveSettings::at_speed(self.config.approach_speed_m_s),
            StopWhen::NEVER,
        ) {
            Ok(_) => {}
            Err(e) if is_unreachable(&e) => {}
            Err(e) => return Err(e),
        }
        self.rise()
    }

    /// Lift, carry over the basket, let go.
    fn place(&mut self) -> Step<()> {
        self.emit(Event::Phase {
            phase: Phase::Placing,
        });
        let tcp = self.robot.tcp_pose().translation.vector;
        let lifted = Point3::new(
            tcp.x,
            tcp.y,
            (tcp.z + self.config.lift_m).max(self.config.travel_height_m),
        );
        self.robot.move_linear(
            lifted,
            LinearMoveSettings::at_speed(self.config.descend_speed_m_s),
            StopWhen::NEVER,
        )?;
        // A straight line at the carry height keeps the object level and high (a joint move
        // dips between its ends, and a wide object then clips the table's edge); a joint move
        // only where the line cannot be driven.
        let carried =
            self.robot
                .move_linear(self.config.drop_point, self.config.carry, StopWhen::NEVER);
        match carried {
            Ok(_) => {}
            Err(e) if is_unreachable(&e) => {
                let drop =
                    self.reach(self.config.drop_point, Self::grasp_rotation(Vector2::x()))?;
                self.robot
                    .move_joints(drop, self.config.travel, StopWhen::NEVER)?;
            }
            Err(e) => return Err(e),
        }
        let max_opening = self.robot.gripper_model().max_opening_m;
        self.robot.open_gripper(max_opening)?;
        self.robot.wait(0.5)?;
        self.emit(Event::Released);
        Ok(())
    }
}

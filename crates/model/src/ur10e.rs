//! UR10e kinematics: forward kinematics of every link frame and closed-form inverse kinematics.
//!
//! DH parameters are UR's published nominal values (`docs/workcell.md`, "Robot: UR10e"), not the
//! authors' calibrated set: the simulator needs a self-consistent arm, not one particular unit.
//!
//! Frames follow ROS `ur_description`: the world frame is `base_link`; the DH base frame
//! (`base_link_inertia`) is turned by π about z, so that pan = 90° with the arm stretched
//! points it along +y, over the table.

use std::f64::consts::PI;

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};

use serde::Serialize;

use crate::{Joints, Pose};

mod ik;

/// One standard-DH row.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DhRow {
    pub a_m: f64,
    pub d_m: f64,
    pub alpha_rad: f64,
}

/// Per-joint limits of the arm.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointLimits {
    pub min_rad: [f64; 6],
    pub max_rad: [f64; 6],
    pub speed_rad_s: [f64; 6],
    pub accel_rad_s2: [f64; 6],
}

impl JointLimits {
    pub fn contains(&self, q: &Joints) -> bool {
        (0..6).all(|i| q[i] >= self.min_rad[i] - 1e-9 && q[i] <= self.max_rad[i] + 1e-9)
    }
}

/// The links that carry geometry, in chain order.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Link {
    Shoulder,
    UpperArm,
    Forearm,
    Wrist1,
    Wrist2,
    /// The flange (`wrist_3_link` = `tool0` = DH frame 6).
    Wrist3,
}

impl Link {
    pub const ALL: [Link; 6] = [
        Link::Shoulder,
        Link::UpperArm,
        Link::Forearm,
        Link::Wrist1,
        Link::Wrist2,
        Link::Wrist3,
    ];
    pub fn index(self) -> usize {
        self as usize
    }
}

/// World poses of every moving link at one configuration.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinkFrames {
    pub poses: [Pose; 6],
}

impl LinkFrames {
    pub fn pose(&self, link: Link) -> &Pose {
        &self.poses[link.index()]
    }
    pub fn flange(&self) -> &Pose {
        self.pose(Link::Wrist3)
    }
}

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum IkError {
    #[error("pose out of reach of the arm")]
    OutOfReach,
    #[error("pose reachable only outside the joint limits")]
    OutsideJointLimits,
}

/// The UR10e: geometry and limits. Immutable; share it freely.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ur10e {
    dh: [DhRow; 6],
    /// Each DH row's joint-independent half, `Trans(a, 0, 0) · Rot(x, α)`, computed once:
    /// forward kinematics runs several times per control tick.
    dh_fixed: [Isometry3<f64>; 6],
    world_from_dh_base: Isometry3<f64>,
    dh_base_from_world: Isometry3<f64>,
    pub limits: JointLimits,
}

const DEG: f64 = PI / 180.0;

impl Default for Ur10e {
    fn default() -> Self {
        let row = |a_m, d_m, alpha_rad| DhRow {
            a_m,
            d_m,
            alpha_rad,
        };
        Ur10e::new(
            [
                row(0.0, 0.1807, PI / 2.0),
                row(-0.6127, 0.0, 0.0),
                row(-0.57155, 0.0, 0.0),
                row(0.0, 0.17415, PI / 2.0),
                row(0.0, 0.11985, -PI / 2.0),
                row(0.0, 0.11655, 0.0),
            ],
            JointLimits {
                // The authors' lab limits (pyUR).
                min_rad: [
                    -2.0 * PI,
                    -2.0 * PI,
                    -150.0 * DEG,
                    -215.0 * DEG,
                    -150.0 * DEG,
                    -2.0 * PI,
                ],
                max_rad: [
                    2.0 * PI,
                    2.0 * PI,
                    150.0 * DEG,
                    35.0 * DEG,
                    155.0 * DEG,
                    300.0 * DEG,
                ],
                // UR10e user manual: 120°/s base and shoulder, 180°/s elbow and wrists.
                speed_rad_s: [
                    120.0 * DEG,
                    120.0 * DEG,
                    180.0 * DEG,
                    180.0 * DEG,
                    180.0 * DEG,
                    180.0 * DEG,
                ],
                // Not published. URScript's default joint acceleration is 1.4 rad/s²; we allow
                // twice that for the big joints and four times for the wrists, which the UR10e's
                // motors reach comfortably at our payload (1 kg gripper + ≤ 1 kg object).
                accel_rad_s2: [2.8, 2.8, 2.8, 5.6, 5.6, 5.6],
            },
        )
    }
}

/// `Trans(0, 0, d) · Rot(z, θ) · fixed`, `fixed` being the row's [`dh_fixed_part`].
fn dh_transform(row: &DhRow, fixed: &Isometry3<f64>, theta: f64) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(0.0, 0.0, row.d_m),
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), theta),
    ) * fixed
}

fn dh_fixed_part(row: &DhRow) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(row.a_m, 0.0, 0.0),
        UnitQuaternion::from_axis_angle(&Vector3::x_axis(), row.alpha_rad),
    )
}

fn rot_x(angle: f64) -> Isometry3<f64> {
    Isometry3::rotation(Vector3::x() * angle)
}

fn rot_z(angle: f64) -> Isometry3<f64> {
    Isometry3::rotation(Vector3::z() * angle)
}

/// `base_link` → `base_link_inertia` (the DH base).
fn world_from_dh_base() -> Isometry3<f64> {
    rot_z(PI)
}

impl Ur10e {
    pub fn new(dh: [DhRow; 6], limits: JointLimits) -> Self {
        let base = world_from_dh_base();
        Ur10e {
            dh,
            dh_fixed: dh.map(|row| dh_fixed_part(&row)),
            world_from_dh_base: base,
            dh_base_from_world: base.inverse(),
            limits,
        }
    }

    /// The datasheet's typical tool speed: the fastest a tool move is planned at.
    pub const TYPICAL_TOOL_SPEED_M_S: f64 = 1.0;

    /// The flange's distance from the shoulder's axis point at most: every link length laid
    /// end to end.
    pub fn reach_from_shoulder_m(&self) -> f64 {
        self.dh[1..]
            .iter()
            .map(|row| row.a_m.abs() + row.d_m.abs())
            .sum()
    }

    /// The shoulder's axis above the table top (the world's z = 0).
    pub fn shoulder_height_m(&self) -> f64 {
        self.dh[0].d_m + self.base_z_m()
    }

    /// The same arm with its base's foot (`base_link`) at height `base_z_m` in the world: a
    /// cell whose table top is not at the base's height plans in the table's frame, the
    /// world's z = 0 on the table top.
    pub fn mounted_at(&self, base_z_m: f64) -> Ur10e {
        let base = Isometry3::translation(0.0, 0.0, base_z_m) * world_from_dh_base();
        Ur10e {
            world_from_dh_base: base,
            dh_base_from_world: base.inverse(),
            ..*self
        }
    }

    /// The height of the base's foot (`base_link`) in the world: 0 unless `mounted_at`.
    pub fn base_z_m(&self) -> f64 {
        self.world_from_dh_base.translation.z
    }

    /// Upper arm up, forearm forward, tool pointing down over the table (pyUR's start pose
    /// with the wrist turned down).
    pub const HOME: Joints = Joints([PI / 2.0, -PI / 2.0, PI / 2.0, -PI / 2.0, -PI / 2.0, 0.0]);

    /// The arm stretched forward at `pan_rad`, raised by `raise_rad` above horizontal (0 is
    /// horizontal: its pads over the table then hang 10.3 cm above it), the tool pointing up
    /// out of the way.
    pub fn stretched(pan_rad: f64, raise_rad: f64) -> Joints {
        ScanArm::stretched(raise_rad).at(pan_rad)
    }

    /// Poses of every link frame (`ur_description` conventions) in the world frame.
    pub fn link_frames(&self, q: &Joints) -> LinkFrames {
        let base = self.world_from_dh_base;
        let mut dh_frames = [base; 7];
        for i in 0..6 {
            dh_frames[i + 1] = dh_frames[i] * dh_transform(&self.dh[i], &self.dh_fixed[i], q[i]);
        }
        // Each ur_description link frame is a DH frame turned about its own x, or the previous
        // DH frame turned by the joint angle (see the derivation in ARCHITECTURE.md).
        let shoulder = dh_frames[1] * rot_x(-PI / 2.0);
        let upper_arm = dh_frames[1] * rot_z(q[1]);
        let forearm = dh_frames[2] * rot_z(q[2]);
        let wrist_1 = dh_frames[4] * rot_x(-PI / 2.0);
        let wrist_2 = dh_frames[5] * rot_x(PI / 2.0);
        let wrist_3 = dh_frames[6];
        LinkFrames {
            poses: [shoulder, upper_arm, forearm, wrist_1, wrist_2, wrist_3],
        }
    }

    /// World pose of the flange (`tool0`).
    pub fn flange_pose(&self, q: &Joints) -> Pose {
        let mut pose = self.world_from_dh_base;
        for i in 0..6 {
            pose *= dh_transform(&self.dh[i], &self.dh_fixed[i], q[i]);
        }
        pose
    }

    /// Every inverse-kinematics solution for a world flange pose that lies inside the joint
    /// limits, each joint taken at the 2π-equivalent nearest to `reference`; cheapest to reach
    /// from `reference` first ([`Joints::motion_cost`]).
    pub fn inverse_all(&self, flange: &Pose, reference: &Joints) -> Result<Vec<Joints>, IkError> {
        let mut solutions: Vec<Joints> = self
            .candidates_by_cost(flange, reference)?
            .into_iter()
            .filter(|q| self.reaches(q, flange))
            .collect();
        if solutions.is_empty() {
            return Err(IkError::OutsideJointLimits);
        }
        solutions.dedup_by(|a, b| a.distance(b) < 1e-9);
        Ok(solutions)
    }

    /// The inverse-kinematics solution cheapest to reach from `reference`: the first of
    /// [`Self::inverse_all`], found without solving the branches that cannot be it (a linear
    /// move solves this at every tick; see `ik.rs`).
    pub fn inverse_nearest(&self, flange: &Pose, reference: &Joints) -> Result<Joints, IkError> {
        let mut nearest = ik::Nearest {
            arm: self,
            flange,
            reference,
            best: None,
        };
        let t = self.dh_base_from_world * flange;
        if self.closed_form(&t, reference[5], &mut nearest).is_ok()
            && let Some((_, _, q)) = nearest.best
        {
            return Ok(q);
        }
        // No solution: the full enumeration says why.
        self.candidates_by_cost(flange, reference)?
            .into_iter()
            .find(|q| self.reaches(q, flange))
            .ok_or(IkError::OutsideJointLimits)
    }

    /// The closed-form solutions wrapped into the limits, cheapest from `reference` first
    /// (a stable sort: equal costs keep the closed form's order), not yet checked.
    fn candidates_by_cost(
        &self,
        flange: &Pose,
        reference: &Joints,
    ) -> Result<Vec<Joints>, IkError> {
        let mut all = ik::All::default();
        self.closed_form(&(self.dh_base_from_world * flange), reference[5], &mut all)?;
        if all.0.is_empty() {
            return Err(IkError::OutOfReach);
        }
        let mut candidates: Vec<(f64, Joints)> = all
            .0
            .into_iter()
            .filter_map(|q| self.wrap_into_limits(&q, reference))
            .map(|q| (q.motion_cost(reference), q))
            .collect();
        candidates.sort_by(|(a, _), (b, _)| a.partial_cmp(b).unwrap_or(std::cmp::Ordering::Equal));
        Ok(candidates.into_iter().map(|(_, q)| q).collect())
    }
}

/// Angle wrapped into (−π, π].
pub fn wrap_pi(angle: f64) -> f64 {
    let wrapped = (angle + PI).rem_euclid(2.0 * PI) - PI;
    if wrapped <= -PI {
        wrapped + 2.0 * PI
    } else {
        wrapped
    }
}

/// Position error plus rotation angle, for comparing poses.
pub fn pose_distance(a: &Pose, b: &Pose) -> f64 {
    (a.translation.vector - b.translation.vector).norm() + a.rotation.angle_to(&b.rotation)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A tiny deterministic generator so the test needs no RNG crate.
    struct Lcg(u64);
    impl Lcg {
        fn unit(&mut self) -> f64 {
            self.0 = self
                .0
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (self.0 >> 11) as f64 / (1u64 << 53) as f64
        }
    }

    #[test]
    fn a_tool_turned_about_its_approach_keeps_its_centre_and_its_approach() {
        let workcell = crate::workcell::Workcell::default();
        let tcp = |q: &Joints| workcell.arm.flange_pose(q) * workcell.gripper.flange_from_tcp();
        let q = Joints([0.6, -1.1, 1.6, -0.5, -0.4, -1.5]);
        let (before, after) = (tcp(&q), tcp(&q.with_tool_turned(0.6)));
        let moved_m = (after.translation.vector - before.translation.vector).norm();
        assert!(moved_m < 1e-9, "{moved_m}");
        let approach = |p: &crate::Pose| p * nalgebra::Vector3::z();
        assert!((approach(&after) - approach(&before)).norm() < 1e-9);
        let down = |p: &crate::Pose| p * nalgebra::Vector3::x();
        assert!((down(&after).angle(&down(&before)) - 0.6).abs() < 1e-9);
    }

    #[test]
    fn a_dipped_scan_arm_keeps_the_tool_s_direction_and_lowers_it_by_the_upper_arm_s_turn() {
        let arm = Ur10e::default();
        let stretched = ScanArm::stretched(0.1);
        let dipped = ScanArm {
            dip_rad: 0.12,
            ..stretched
        };
        let (a, b) = (
            arm.flange_pose(&stretched.at(1.0)),
            arm.flange_pose(&dipped.at(1.0)),
        );
        let drop_m = a.translation.z - b.translation.z;
        let expected_m = 0.6127 * (0.1f64.sin() - (0.1f64 - 0.12).sin());
        assert!((drop_m - expected_m).abs() < 1e-9, "{drop_m}");
        assert!(a.rotation.angle_to(&b.rotation) < 1e-9);
        assert_eq!(ScanArm::of(&dipped.at(1.0)), Some(dipped));
        assert_eq!(
            ScanArm::of(&Ur10e::stretched(0.3, 0.5)),
            Some(ScanArm::stretched(0.5))
        );
        assert_eq!(ScanArm::of(&Ur10e::HOME), None);
    }

    #[test]
    fn stretched_arm_at_pan_90_points_along_plus_y() {
        let arm = Ur10e::default();
        let flange = arm.flange_pose(&Joints([PI / 2.0, 0.0, 0.0, 0.0, 0.0, 0.0]));
        // Upper arm + forearm reach along +y; the wrist offsets add sideways and vertical bits.
        assert!(flange.translation.y > 1.1, "{flange}");
        let upper_arm = *arm
            .link_frames(&Joints([PI / 2.0, 0.0, 0.0, 0.0, 0.0, 0.0]))
            .pose(Link::UpperArm);
        // The upper arm extends along its link's −x: −x must be world +y.
        let along = upper_arm.rotation * -Vector3::x();
        assert!((along - Vector3::y()).norm() < 1e-9, "{along}");
        // Its −y side faces the table (pads 2 and 6 are the downward halves).
        let down = upper_arm.rotation * -Vector3::y();
        assert!((down + Vector3::z()).norm() < 1e-9, "{down}");
    }

    #[test]
    fn home_points_the_tool_down_over_the_table() {
        let arm = Ur10e::default();
        let flange = arm.flange_pose(&Ur10e::HOME);
        let tool_axis = flange.rotation * Vector3::z();
        assert!((tool_axis + Vector3::z()).norm() < 1e-9, "{tool_axis}");
        assert!(
            flange.translation.y > 0.3 && flange.translation.z > 0.3,
            "{flange}"
        );
    }

    #[test]
    fn link_frames_end_at_the_flange() {
        let arm = Ur10e::default();
        let q = Joints([0.3, -1.2, 1.1, -0.7, 1.4, 0.2]);
        assert!(pose_distance(arm.link_frames(&q).flange(), &arm.flange_pose(&q)) < 1e-12);
    }

    #[test]
    fn ik_round_trips_over_random_reachable_poses() {
        let arm = Ur10e::default();
        let mut rng = Lcg(7);
        let mut checked = 0;
        for _ in 0..2000 {
            let q = Joints(std::array::from_fn(|i| {
                let (lo, hi) = (
                    arm.limits.min_rad[i].max(-PI),
                    arm.limits.max_rad[i].min(PI),
                );
                lo + (hi - lo) * rng.unit()
            }));
            let target = arm.flange_pose(&q);
            let solutions = arm
                .inverse_all(&target, &q)
                .expect("FK pose must be reachable");
            for s in &solutions {
                let reached = arm.flange_pose(s);
                assert!((reached.translation.vector - target.translation.vector).norm() < 1e-6);
                assert!(reached.rotation.angle_to(&target.rotation) < 1e-6);
                assert!(arm.limits.contains(s), "{s:?} outside the limits");
            }
            // The configuration we started from is among the solutions, and nearest.
            if q[4].sin().abs() > 1e-3 {
                assert!(
                    solutions[0].distance(&q) < 1e-6,
                    "{q:?} vs {:?}",
                    solutions[0]
                );
            }
            checked += 1;
        }
        assert_eq!(checked, 2000);
    }

    /// The pruned search must pick exactly what sorting all eight branches picks, whatever the
    /// reference: near the answer (a linear move's tick), anywhere (a fresh plan), or at the
    /// wrist singularity, where q6 comes from the reference.
    #[test]
    fn the_nearest_solution_is_the_cheapest_of_all_eight_bit_for_bit() {
        let arm = Ur10e::default();
        let mut rng = Lcg(11);
        let random_joints = |rng: &mut Lcg| {
            Joints(std::array::from_fn(|i| {
                let (lo, hi) = (arm.limits.min_rad[i], arm.limits.max_rad[i]);
                lo + (hi - lo) * rng.unit()
            }))
        };
        for k in 0..3000 {
            let mut q = random_joints(&mut rng);
            if k % 10 == 0 {
                q[4] = 0.0;
            }
            let target = arm.flange_pose(&q);
            let reference = match k % 3 {
                0 => Joints(std::array::from_fn(|i| q[i] + 0.01 * (rng.unit() - 0.5))),
                1 => random_joints(&mut rng),
                _ => q,
            };
            let all = arm.inverse_all(&target, &reference);
            let nearest = arm.inverse_nearest(&target, &reference);
            match (&all, &nearest) {
                (Ok(all), Ok(nearest)) => {
                    assert_eq!(all[0].0.map(f64::to_bits), nearest.0.map(f64::to_bits))
                }
                _ => assert_eq!(all.map(|s| s[0]), nearest, "{q:?} from {reference:?}"),
            }
        }
    }

    #[test]
    fn unreachable_poses_are_errors() {
        let arm = Ur10e::default();
        let reference = Joints([PI / 2.0, -PI / 2.0, PI / 2.0, -PI / 2.0, -PI / 2.0, 0.0]);
        let far = Isometry3::translation(0.0, 2.5, 0.3);
        assert_eq!(arm.inverse_all(&far, &reference), Err(IkError::OutOfReach));
    }
}

/// The rough scan's pose family, at any pan: the arm stretched forward and raised `raise_rad`
/// above horizontal, then its upper arm dipped by `dip_rad` and its elbow bent back as much:
/// the forearm and the tool keep the stretched arm's direction, lower by what the upper arm's
/// turn from `raise_rad` to `raise_rad − dip_rad` takes off its end's height. A dip of 0 is
/// the stretched arm.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ScanArm {
    pub raise_rad: f64,
    pub dip_rad: f64,
}

impl ScanArm {
    pub fn stretched(raise_rad: f64) -> ScanArm {
        ScanArm {
            raise_rad,
            dip_rad: 0.0,
        }
    }

    pub fn at(self, pan_rad: f64) -> Joints {
        let ScanArm { raise_rad, dip_rad } = self;
        Joints([
            pan_rad,
            dip_rad - raise_rad,
            -dip_rad,
            -PI / 2.0,
            PI / 2.0,
            0.0,
        ])
    }

    /// The shape `q` stands in, if it is one of the family.
    pub fn of(q: &Joints) -> Option<ScanArm> {
        let dip_rad = -q[2];
        let shape = ScanArm {
            raise_rad: dip_rad - q[1],
            dip_rad,
        };
        let same = (0..6).all(|i| (q[i] - shape.at(q[0])[i]).abs() < 1e-6);
        same.then_some(shape)
    }
}

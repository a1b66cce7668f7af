//! The closed-form inverse kinematics, solved branch by branch so that a caller who wants only
//! the cheapest solution can skip the branches that cannot be it.
//!
//! The UR's closed form has three binary choices (shoulder, wrist, elbow: Hawkins, "Analytic
//! inverse kinematics for the Universal Robots UR-5/UR-10 arms", 2013), eight branches in all.
//! Each choice fixes some joints before the next is solved, and [`Joints::motion_cost`] is a
//! sum of one non-negative term per joint, so the joints solved so far bound the cost of every
//! branch below them. [`Nearest`] solves the branch nearest the reference first and prunes any
//! whose bound already exceeds the best solution found: the same answer as sorting all eight
//! (ties to the closed form's order), at about a third of the trigonometry — a linear move
//! solves it at every control tick.

use std::f64::consts::PI;

use super::{IkError, Ur10e, pose_distance, wrap_pi};
use crate::{Joints, Pose};

/// What the closed form asks of its caller as it solves.
pub(super) trait BranchChoice {
    /// Whether a branch whose solved joints are `q` (NaN where not yet solved) can still hold
    /// a wanted solution.
    fn worth_solving(&mut self, q: &[f64; 6]) -> bool;
    /// The order in which to solve the two options for `joint` (values in (−π, π]).
    fn order(&self, joint: usize, options: [f64; 2]) -> [usize; 2];
    /// A complete solution, `index` its place in the closed form's order.
    fn solution(&mut self, index: usize, q: [f64; 6]);
}

/// Every branch, in the closed form's order.
#[derive(Default)]
pub(super) struct All(pub Vec<[f64; 6]>);

impl BranchChoice for All {
    fn worth_solving(&mut self, _: &[f64; 6]) -> bool {
        true
    }
    fn order(&self, _: usize, _: [f64; 2]) -> [usize; 2] {
        [0, 1]
    }
    fn solution(&mut self, _: usize, q: [f64; 6]) {
        self.0.push(q);
    }
}

/// The solution cheapest to reach from `reference` that really reaches `flange`.
pub(super) struct Nearest<'a> {
    pub arm: &'a Ur10e,
    pub flange: &'a Pose,
    pub reference: &'a Joints,
    /// Cost, closed-form index and joints of the best solution so far.
    pub best: Option<(f64, usize, Joints)>,
}

impl BranchChoice for Nearest<'_> {
    fn worth_solving(&mut self, q: &[f64; 6]) -> bool {
        let mut bound = 0.0;
        for (i, &value) in q.iter().enumerate() {
            if value.is_nan() {
                continue;
            }
            let Some(wrapped) = self.arm.wrap_joint(i, value, self.reference[i]) else {
                return false;
            };
            bound += Joints::motion_cost_term(i, wrapped, self.reference[i]);
        }
        // Summed in joint order, a subset of the terms never exceeds the full sum.
        self.best.is_none_or(|(cost, _, _)| bound <= cost)
    }
    fn order(&self, joint: usize, options: [f64; 2]) -> [usize; 2] {
        let gap = |v: f64| wrap_pi(v - self.reference[joint]).abs();
        if gap(options[1]) < gap(options[0]) {
            [1, 0]
        } else {
            [0, 1]
        }
    }
    fn solution(&mut self, index: usize, q: [f64; 6]) {
        let Some(q) = self.arm.wrap_into_limits(&q, self.reference) else {
            return;
        };
        let cost = q.motion_cost(self.reference);
        let better = self.best.is_none_or(|(best, best_index, _)| {
            cost < best || (cost == best && index < best_index)
        });
        if better && self.arm.reaches(&q, self.flange) {
            self.best = Some((cost, index, q));
        }
    }
}

impl Ur10e {
    /// Solves the closed form for a flange pose `t` in the DH base frame, branch by branch as
    /// `choice` directs; every angle in (−π, π]. `Err` only when no branch exists (out of
    /// reach before any choice).
    pub(super) fn closed_form(
        &self,
        t: &Pose,
        q6_reference: f64,
        choice: &mut impl BranchChoice,
    ) -> Result<(), IkError> {
        let m = t.to_homogeneous();
        let (d1, a2, a3, d4, d5, d6) = (
            self.dh[0].d_m,
            self.dh[1].a_m,
            self.dh[2].a_m,
            self.dh[3].d_m,
            self.dh[4].d_m,
            self.dh[5].d_m,
        );
        let e = |r: usize, c: usize| m[(r, c)];
        // Wrist centre (origin of frame 5).
        let a = d6 * e(1, 2) - e(1, 3);
        let b = d6 * e(0, 2) - e(0, 3);
        let r = a * a + b * b;
        if r < d4 * d4 - 1e-12 {
            return Err(IkError::OutOfReach);
        }
        let acos_1 = clamped_acos(d4 / r.sqrt()).ok_or(IkError::OutOfReach)?;
        let atan_1 = (-b).atan2(a);
        let q1_options = [acos_1 + atan_1, -acos_1 + atan_1];
        for i1 in choice.order(0, q1_options.map(wrap_pi)) {
            let q1 = q1_options[i1];
            let mut q = [
                wrap_pi(q1),
                f64::NAN,
                f64::NAN,
                f64::NAN,
                f64::NAN,
                f64::NAN,
            ];
            if !choice.worth_solving(&q) {
                continue;
            }
            let (s1, c1) = q1.sin_cos();
            let cos5 = (e(0, 3) * s1 - e(1, 3) * c1 - d4) / d6;
            let Some(acos_5) = clamped_acos(cos5) else {
                continue;
            };
            let q5_options = [acos_5, -acos_5];
            for i5 in choice.order(4, q5_options.map(wrap_pi)) {
                let q5 = q5_options[i5];
                let (s5, c5) = q5.sin_cos();
                let q6 = if s5.abs() < 1e-10 {
                    // Wrist singularity: q6 is free; keep the caller's.
                    q6_reference
                } else {
                    (s5.signum() * -(e(0, 1) * s1 - e(1, 1) * c1))
                        .atan2(s5.signum() * (e(0, 0) * s1 - e(1, 0) * c1))
                };
                q[2] = f64::NAN;
                (q[4], q[5]) = (wrap_pi(q5), wrap_pi(q6));
                if !choice.worth_solving(&q) {
                    continue;
                }
                let (s6, c6) = q6.sin_cos();
                let x04x = -s5 * (e(0, 2) * c1 + e(1, 2) * s1)
                    - c5 * (s6 * (e(0, 1) * c1 + e(1, 1) * s1)
                        - c6 * (e(0, 0) * c1 + e(1, 0) * s1));
                let x04y = c5 * (e(2, 0) * c6 - e(2, 1) * s6) - e(2, 2) * s5;
                let p13x = d5
                    * (s6 * (e(0, 0) * c1 + e(1, 0) * s1) + c6 * (e(0, 1) * c1 + e(1, 1) * s1))
                    - d6 * (e(0, 2) * c1 + e(1, 2) * s1)
                    + e(0, 3) * c1
                    + e(1, 3) * s1;
                let p13y = e(2, 3) - d1 - d6 * e(2, 2) + d5 * (e(2, 1) * c6 + e(2, 0) * s6);
                let c3 = (p13x * p13x + p13y * p13y - a2 * a2 - a3 * a3) / (2.0 * a2 * a3);
                let Some(acos_3) = clamped_acos(c3) else {
                    continue;
                };
                let q3_options = [acos_3, -acos_3];
                for i3 in choice.order(2, q3_options.map(wrap_pi)) {
                    let q3 = q3_options[i3];
                    q[2] = wrap_pi(q3);
                    if !choice.worth_solving(&q) {
                        continue;
                    }
                    let s3 = q3.sin();
                    let big_a = a2 + a3 * c3;
                    let big_b = a3 * s3;
                    let q2 = (big_a * p13y - big_b * p13x).atan2(big_a * p13x + big_b * p13y);
                    let (s23, c23) = (q2 + q3).sin_cos();
                    let q4 = (c23 * x04y - s23 * x04x).atan2(x04x * c23 + x04y * s23);
                    let index = 4 * i1 + 2 * i5 + i3;
                    choice.solution(index, [q1, q2, q3, q4, q5, q6].map(wrap_pi));
                }
            }
        }
        Ok(())
    }

    /// Each joint moved by whole turns to the value nearest `reference` that lies inside the
    /// limits; `None` if some joint has no such value.
    pub(super) fn wrap_into_limits(&self, q: &[f64; 6], reference: &Joints) -> Option<Joints> {
        let mut out = [0.0; 6];
        for i in 0..6 {
            out[i] = self.wrap_joint(i, q[i], reference[i])?;
        }
        Some(Joints(out))
    }

    /// Joint `i` at `value` moved by whole turns to the value nearest `reference` inside its
    /// limits, if there is one.
    fn wrap_joint(&self, i: usize, value: f64, reference: f64) -> Option<f64> {
        let (lo, hi) = (self.limits.min_rad[i], self.limits.max_rad[i]);
        let base = value + (2.0 * PI) * ((reference - value) / (2.0 * PI)).round();
        let mut nearest: Option<f64> = None;
        for v in [
            base,
            base - 2.0 * PI,
            base + 2.0 * PI,
            base - 4.0 * PI,
            base + 4.0 * PI,
        ] {
            let inside = v >= lo - 1e-9 && v <= hi + 1e-9;
            // On a tie the earlier (fewer turns) stays.
            if inside && nearest.is_none_or(|n| (v - reference).abs() < (n - reference).abs()) {
                nearest = Some(v);
            }
        }
        nearest
    }

    /// Whether `q` really puts the flange at `flange` (a closed-form branch can be spurious
    /// at a singularity).
    pub(super) fn reaches(&self, q: &Joints, flange: &Pose) -> bool {
        pose_distance(&self.flange_pose(q), flange) < 1e-7
    }
}

fn clamped_acos(x: f64) -> Option<f64> {
    if !x.is_finite() || x.abs() > 1.0 + 1e-9 {
        None
    } else {
        Some(x.clamp(-1.0, 1.0).acos())
    }
}

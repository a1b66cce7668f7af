//! blindgrasp's model: pure math and data shared by every backend.
//!
//! UR10e kinematics and limits, time-parameterized trajectories, the skin-pad layout, arm and
//! gripper geometry, the objects, the scene file and the physical world as data. No physics,
//! no I/O.

pub mod clearance;
pub mod geometry;
pub mod gripper;
pub mod objects;
pub mod params;
pub mod scene;
pub mod skin;
pub mod trajectory;
pub mod ur10e;
pub mod workcell;
pub mod world;

use std::ops::{Index, IndexMut};

/// 64-bit FNV-1a of `bytes`: stable across platforms and releases, unlike std's hasher (run
/// seeds and parameter fingerprints are stored and compared across builds).
pub fn fnv1a_64(bytes: impl IntoIterator<Item = u8>) -> u64 {
    bytes.into_iter().fold(0xcbf2_9ce4_8422_2325, |hash, byte| {
        (hash ^ u64::from(byte)).wrapping_mul(0x0100_0000_01b3)
    })
}

/// A rigid transform in metres (world frame = robot base frame, z up).
pub type Pose = nalgebra::Isometry3<f64>;

/// A configuration of the six joints, radians, from base (shoulder pan) to wrist 3.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Joints(pub [f64; 6]);

impl Joints {
    /// Largest absolute per-joint difference.
    pub fn distance(&self, other: &Joints) -> f64 {
        (0..6)
            .map(|i| (self.0[i] - other.0[i]).abs())
            .fold(0.0, f64::max)
    }
    /// How much moving to `other` costs: squared differences weighted towards the big joints,
    /// so that among IK solutions the arm prefers turning its wrist to swinging its shoulder.
    pub fn motion_cost(&self, other: &Joints) -> f64 {
        (0..6)
            .map(|i| Self::motion_cost_term(i, self.0[i], other.0[i]))
            .sum()
    }
    /// Joint `i`'s share of [`Self::motion_cost`].
    pub fn motion_cost_term(i: usize, from_rad: f64, to_rad: f64) -> f64 {
        const WEIGHTS: [f64; 6] = [9.0, 9.0, 4.0, 1.0, 1.0, 1.0];
        WEIGHTS[i] * (from_rad - to_rad).powi(2)
    }
    pub fn is_finite(&self) -> bool {
        self.0.iter().all(|v| v.is_finite())
    }
    /// These joints with wrist 3 turned by `turn_rad`: the flange, and the tool with it,
    /// turned about the flange's own z axis, the tool's approach, on which the tool centre
    /// stays where it is.
    pub fn with_tool_turned(self, turn_rad: f64) -> Joints {
        let mut turned = self;
        turned.0[5] += turn_rad;
        turned
    }
}

impl Index<usize> for Joints {
    type Output = f64;
    fn index(&self, i: usize) -> &f64 {
        &self.0[i]
    }
}

impl IndexMut<usize> for Joints {
    fn index_mut(&mut self, i: usize) -> &mut f64 {
        &mut self.0[i]
    }
}

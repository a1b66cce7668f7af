//! The AIRSKIN pad layout (pyUR's `ur10e_rg6.urdf`, `docs/workcell.md`).
//!
//! Each pad is one air cushion with one pressure reading. We model pad i as the box that
//! bounds it in its parent link's frame; for the half-shells this adds the corners of the box
//! outside the shell, which only matters for touches far off the pad's axis.

use nalgebra::{Point3, Vector3};

use crate::ur10e::Link;

/// Ten pads on the arm plus the gripper channel.
pub const PAD_COUNT: usize = 11;
/// pyUR's dummy channel: any touch on the gripper.
pub const GRIPPER_PAD: usize = 10;

/// One pad as a box in its link's frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PadBox {
    pub index: usize,
    pub link: Link,
    pub min: Point3<f64>,
    pub max: Point3<f64>,
}

impl PadBox {
    pub fn centre(&self) -> Point3<f64> {
        nalgebra::center(&self.min, &self.max)
    }
    pub fn half_extents(&self) -> Vector3<f64> {
        (self.max - self.min) / 2.0
    }
    /// The eight corners, in the link frame.
    pub fn corners(&self) -> [Point3<f64>; 8] {
        std::array::from_fn(|k| {
            Point3::new(
                if k & 1 == 0 { self.min.x } else { self.max.x },
                if k & 2 == 0 { self.min.y } else { self.max.y },
                if k & 4 == 0 { self.min.z } else { self.max.z },
            )
        })
    }
}

/// The ten arm pads in the order of pyUR's channels.
pub fn arm_pads() -> [PadBox; 10] {
    let pad = |index, link, min: [f64; 3], max: [f64; 3]| PadBox {
        index,
        link,
        min: Point3::from(min),
        max: Point3::from(max),
    };
    [
        pad(
            0,
            Link::UpperArm,
            [-0.115, -0.093, 0.085],
            [0.094, 0.093, 0.285],
        ),
        pad(
            1,
            Link::UpperArm,
            [-0.518, 0.004, 0.099],
            [-0.125, 0.078, 0.251],
        ),
        pad(
            2,
            Link::UpperArm,
            [-0.518, -0.077, 0.099],
            [-0.124, -0.004, 0.251],
        ),
        pad(
            3,
            Link::UpperArm,
            [-0.698, -0.078, 0.111],
            [-0.527, 0.078, 0.259],
        ),
        pad(
            4,
            Link::Forearm,
            [-0.088, -0.076, -0.044],
            [0.083, 0.080, 0.105],
        ),
        pad(
            5,
            Link::Forearm,
            [-0.484, 0.004, -0.018],
            [-0.096, 0.067, 0.112],
        ),
        pad(
            6,
            Link::Forearm,
            [-0.484, -0.067, -0.018],
            [-0.094, -0.004, 0.112],
        ),
        pad(
            7,
            Link::Forearm,
            [-0.631, -0.065, -0.028],
            [-0.490, 0.065, 0.108],
        ),
        pad(
            8,
            Link::Wrist1,
            [-0.064, -0.058, -0.057],
            [0.064, 0.078, 0.057],
        ),
        pad(
            9,
            Link::Wrist2,
            [-0.064, -0.078, -0.047],
            [0.064, 0.058, 0.067],
        ),
    ]
}

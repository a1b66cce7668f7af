//! Fixed geometry of the workcell and the arm's collision proxies, in link frames.

use nalgebra::{Point2, Point3, Vector2};

use crate::params::short;
use crate::ur10e::Link;

/// A capsule between two points of a link frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinkCapsule {
    pub link: Link,
    pub a: Point3<f64>,
    pub b: Point3<f64>,
    pub radius_m: f64,
}

/// Collision proxies of the bare arm, radii from MuJoCo Menagerie's `ur10e.xml`.
///
/// Every capsule lies inside the pad that covers its part of the arm (pyUR's pad boxes, see
/// `skin.rs`), so the arm cannot touch an object anywhere but through its skin: the pads sense
/// but do not collide, and an object has pushed 15–30 mm into a pad's air cushion before it
/// meets the rigid arm underneath. Only the flange (`Wrist3`) has no pad; the gripper beyond it
/// has its own channel.
pub fn arm_capsules() -> [LinkCapsule; 9] {
    let cap = |link, a: [f64; 3], b: [f64; 3], radius_m| LinkCapsule {
        link,
        a: Point3::from(a),
        b: Point3::from(b),
        radius_m,
    };
    [
        // Shoulder joint housing, along the lift axis (upper-arm z), inside pad 0.
        cap(Link::UpperArm, [0.0, 0.0, 0.16], [0.0, 0.0, 0.21], 0.075),
        // Upper-arm tube, inside pads 1 and 2.
        cap(
            Link::UpperArm,
            [-0.184, 0.0, 0.175],
            [-0.458, 0.0, 0.175],
            0.06,
        ),
        // Elbow housing of the upper arm, inside pad 3.
        cap(
            Link::UpperArm,
            [-0.6127, 0.0, 0.169],
            [-0.6127, 0.0, 0.201],
            0.058,
        ),
        // Elbow housing of the forearm, inside pad 4.
        cap(Link::Forearm, [0.0, 0.0, 0.014], [0.0, 0.0, 0.047], 0.058),
        // Forearm tube, inside pads 5 and 6.
        cap(
            Link::Forearm,
            [-0.137, 0.0, 0.047],
            [-0.441, 0.0, 0.047],
            0.043,
        ),
        // Wrist end of the forearm, inside pad 7.
        cap(
            Link::Forearm,
            [-0.5716, 0.0, 0.017],
            [-0.5716, 0.0, 0.063],
            0.045,
        ),
        // Wrist 1 and wrist 2, inside pads 8 and 9.
        cap(Link::Wrist1, [0.0, 0.0, -0.009], [0.0, 0.0, 0.009], 0.048),
        cap(Link::Wrist2, [0.0, 0.0, -0.001], [0.0, 0.0, 0.021], 0.046),
        // The flange.
        cap(Link::Wrist3, [0.0, 0.0, -0.03], [0.0, 0.0, -0.005], 0.046),
    ]
}

/// Lowest point of the arm's collision `capsules` (the gripper not included) at `frames`.
pub fn lowest_arm_point(capsules: &[LinkCapsule], frames: &crate::ur10e::LinkFrames) -> f64 {
    capsules
        .iter()
        .map(|c| {
            let pose = frames.pose(c.link);
            (pose * c.a).z.min((pose * c.b).z) - c.radius_m
        })
        .fold(f64::INFINITY, f64::min)
}

/// The robot's fixed base column: a vertical cylinder at the origin.
pub const BASE_RADIUS_M: f64 = 0.095;
pub const BASE_HEIGHT_M: f64 = 0.17;

/// An axis-aligned rectangle on the table plane.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Rect {
    pub min: Point2<f64>,
    pub max: Point2<f64>,
}

impl Rect {
    pub fn contains(&self, p: Point2<f64>) -> bool {
        p.x >= self.min.x && p.x <= self.max.x && p.y >= self.min.y && p.y <= self.max.y
    }
    pub fn size(&self) -> Vector2<f64> {
        self.max - self.min
    }
    pub fn centre(&self) -> Point2<f64> {
        nalgebra::center(&self.min, &self.max)
    }

    /// The first of `points` outside the table this rectangle is, and the refusal that says
    /// so: "reaches off the table at (x, y); the table spans x …, y …".
    pub fn off_table(&self, points: &[Point2<f64>]) -> Option<String> {
        let off = points.iter().find(|p| !self.contains(**p))?;
        Some(format!(
            "reaches off the table at ({}, {}); the table spans x {}..{}, y {}..{}",
            short(off.x),
            short(off.y),
            short(self.min.x),
            short(self.max.x),
            short(self.min.y),
            short(self.max.y)
        ))
    }
}

/// Table and basket (pyUR's `ros_blag.yaml`, `crate.urdf`): table top at z = 0. How their
/// surfaces grip and resist rolling is the world's (`crate::world::Surfaces`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cell {
    pub table: Rect,
    pub table_thickness_m: f64,
    /// Inner opening of the crate.
    pub basket: Rect,
    pub basket_rim_z_m: f64,
    /// Not public; a typical 0.3 m crate.
    pub basket_floor_z_m: f64,
    pub basket_wall_m: f64,
    /// The lab floor under the table (pyUR's table stands 0.75 m high), fenced: the UR
    /// cell's guard, 3 m square around the robot, keeps whatever falls inside it.
    pub floor_z_m: f64,
    pub fence: Rect,
    pub fence_height_m: f64,
    /// The UR safety plane a lab sets at the table top: an arm link below it protective-stops
    /// the robot, beside the table as over it (the arm's capsules lie inside its pads).
    pub safety_plane_z_m: f64,
}

impl Default for Cell {
    fn default() -> Self {
        Cell {
            table: Rect {
                min: Point2::new(-0.4275, -0.1525),
                max: Point2::new(0.4275, 1.2325),
            },
            table_thickness_m: 0.10,
            basket: Rect {
                min: Point2::new(0.5, 0.65),
                max: Point2::new(1.0, 1.15),
            },
            basket_rim_z_m: -0.025,
            basket_floor_z_m: -0.325,
            basket_wall_m: 0.02,
            floor_z_m: -0.75,
            fence: Rect {
                min: Point2::new(-1.5, -1.0),
                max: Point2::new(1.5, 2.0),
            },
            fence_height_m: 1.2,
            safety_plane_z_m: 0.0,
        }
    }
}

/// Which of the cell's surfaces a fixed box carries (its friction and resistance to rolling
/// are the world's, `crate::world::Surfaces`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FixedSurface {
    Table,
    BasketFloor,
    BasketWall,
    LabFloor,
    Fence,
}

/// One box of the fixed cell: centre and half extents, m.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FixedBox {
    pub centre_m: [f64; 3],
    pub half_m: [f64; 3],
    pub surface: FixedSurface,
}

/// Half the thickness of the lab's floor slab and of the fence's walls, m.
const SLAB_HALF_M: f64 = 0.05;

impl Cell {
    /// The table top, the basket's floor and four walls, the lab's floor and the fence's four
    /// walls as boxes, in that order: what every physics engine builds the fixed cell from.
    pub fn fixed_boxes(&self) -> Vec<FixedBox> {
        let b = |centre_m, half_m, surface| FixedBox {
            centre_m,
            half_m,
            surface,
        };
        let (tc, ts, t) = (
            self.table.centre(),
            self.table.size(),
            self.table_thickness_m,
        );
        let mut boxes = vec![b(
            [tc.x, tc.y, -t / 2.0],
            [ts.x / 2.0, ts.y / 2.0, t / 2.0],
            FixedSurface::Table,
        )];
        let (bc, bs, wall) = (self.basket.centre(), self.basket.size(), self.basket_wall_m);
        let (floor, rim) = (self.basket_floor_z_m, self.basket_rim_z_m);
        let wall_half_z = (rim - floor) / 2.0;
        let wall_z = floor + wall_half_z;
        boxes.push(b(
            [bc.x, bc.y, floor - wall / 2.0],
            [bs.x / 2.0 + wall, bs.y / 2.0 + wall, wall / 2.0],
            FixedSurface::BasketFloor,
        ));
        for side in [-1.0, 1.0] {
            boxes.push(b(
                [bc.x + side * (bs.x / 2.0 + wall / 2.0), bc.y, wall_z],
                [wall / 2.0, bs.y / 2.0 + wall, wall_half_z],
                FixedSurface::BasketWall,
            ));
            boxes.push(b(
                [bc.x, bc.y + side * (bs.y / 2.0 + wall / 2.0), wall_z],
                [bs.x / 2.0, wall / 2.0, wall_half_z],
                FixedSurface::BasketWall,
            ));
        }
        let (fc, fs, z0) = (self.fence.centre(), self.fence.size(), self.floor_z_m);
        let slab = SLAB_HALF_M;
        boxes.push(b(
            [fc.x, fc.y, z0 - slab],
            [fs.x / 2.0, fs.y / 2.0, slab],
            FixedSurface::LabFloor,
        ));
        let fence_half_z = self.fence_height_m / 2.0;
        for side in [-1.0, 1.0] {
            boxes.push(b(
                [fc.x + side * (fs.x / 2.0 + slab), fc.y, z0 + fence_half_z],
                [slab, fs.y / 2.0 + 2.0 * slab, fence_half_z],
                FixedSurface::Fence,
            ));
            boxes.push(b(
                [fc.x, fc.y + side * (fs.y / 2.0 + slab), z0 + fence_half_z],
                [fs.x / 2.0, slab, fence_half_z],
                FixedSurface::Fence,
            ));
        }
        boxes
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::skin::arm_pads;

    #[test]
    fn every_padded_capsule_lies_inside_a_pad() {
        let pads = arm_pads();
        for capsule in arm_capsules().iter().filter(|c| c.link != Link::Wrist3) {
            let inside = pads.iter().any(|pad| {
                pad.link == capsule.link
                    && [capsule.a, capsule.b].iter().all(|end| {
                        (0..3).all(|i| {
                            end[i] - capsule.radius_m >= pad.min[i] - 1e-9
                                && end[i] + capsule.radius_m <= pad.max[i] + 1e-9
                        })
                    })
            });
            // The tubes span two half-shells: inside their union.
            let in_shells = pads.iter().filter(|p| p.link == capsule.link).any(|pad| {
                [capsule.a, capsule.b].iter().all(|end| {
                    end.x - capsule.radius_m >= pad.min.x - 1e-9
                        && end.x + capsule.radius_m <= pad.max.x + 1e-9
                        && end.z - capsule.radius_m >= pad.min.z - 1e-9
                        && end.z + capsule.radius_m <= pad.max.z + 1e-9
                })
            });
            assert!(inside || in_shells, "{capsule:?} sticks out of its pads");
        }
    }
}

//! Fixed geometry of the workcell and the arm's collision proxies, in link frames.

use nalgebra::{Point2, Point3, Vector2};

use crate::ur10e::Link;

/// A capsule between two points of a link frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinkCapsule {
    pub link: Link,
    pub a: Point3<f64>,
    pub b: Point3<f64>,
    pub radius_m: f64,
}

/// Collision proxies of the bare arm (the skin pads sense but do not collide; they sit 15–20 mm
/// outside these, which is the air cushion a touch compresses).
///
/// Radii from MuJoCo Menagerie's `ur10e.xml`; placement along the `ur_description` link
/// frames from the pad extents of `spec/workcell.md` (the tubes run along each link's −x at
/// the pads' axis height).
pub fn arm_capsules() -> Vec<LinkCapsule> {
    let cap = |link, a: [f64; 3], b: [f64; 3], radius_m| LinkCapsule {
        link,
        a: Point3::from(a),
        b: Point3::from(b),
        radius_m,
    };
    vec![
        // Shoulder joint housing, along the lift axis (upper-arm z).
        cap(Link::UpperArm, [0.0, 0.0, 0.0], [0.0, 0.0, 0.27], 0.075),
        // Upper-arm tube.
        cap(
            Link::UpperArm,
            [-0.10, 0.0, 0.175],
            [-0.53, 0.0, 0.175],
            0.06,
        ),
        // Elbow housing.
        cap(
            Link::UpperArm,
            [-0.6127, 0.0, 0.12],
            [-0.6127, 0.0, 0.24],
            0.058,
        ),
        cap(Link::Forearm, [0.0, 0.0, -0.03], [0.0, 0.0, 0.09], 0.058),
        // Forearm tube.
        cap(
            Link::Forearm,
            [-0.08, 0.0, 0.047],
            [-0.50, 0.0, 0.047],
            0.043,
        ),
        // Wrist-end cap of the forearm.
        cap(
            Link::Forearm,
            [-0.5716, 0.0, 0.0],
            [-0.5716, 0.0, 0.09],
            0.045,
        ),
        cap(Link::Wrist1, [0.0, 0.0, -0.045], [0.0, 0.0, 0.045], 0.048),
        cap(Link::Wrist2, [0.0, 0.0, -0.035], [0.0, 0.0, 0.055], 0.046),
        cap(Link::Wrist3, [0.0, 0.0, -0.03], [0.0, 0.0, -0.005], 0.046),
    ]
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
}

/// Table and basket (pyUR's `ros_blag.yaml`, `crate.urdf`): table top at z = 0.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Workcell {
    pub table: Rect,
    pub table_thickness_m: f64,
    /// Rubber mat on the table (the paper). Coefficients multiply in the simulator, so the
    /// mat is 1.0 and an object's own coefficient is its friction against rubber.
    pub table_friction: f64,
    /// Inner opening of the crate.
    pub basket: Rect,
    pub basket_rim_z_m: f64,
    /// Not public; a typical 0.3 m crate.
    pub basket_floor_z_m: f64,
    pub basket_wall_m: f64,
}

impl Default for Workcell {
    fn default() -> Self {
        Workcell {
            table: Rect {
                min: Point2::new(-0.4275, -0.1525),
                max: Point2::new(0.4275, 1.2325),
            },
            table_thickness_m: 0.10,
            table_friction: 1.0,
            basket: Rect {
                min: Point2::new(0.5, 0.65),
                max: Point2::new(1.0, 1.15),
            },
            basket_rim_z_m: -0.025,
            basket_floor_z_m: -0.325,
            basket_wall_m: 0.02,
        }
    }
}

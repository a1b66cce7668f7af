//! Table-plane geometry of the method: pad footprints, sweep lines, rays, grasp poses.

use nalgebra::{Point2, Rotation2, Vector2};
use serde::{Deserialize, Serialize};

use blindgrasp_model::Joints;
use blindgrasp_model::geometry::Rect;
use blindgrasp_model::gripper::Rg6;
use blindgrasp_model::skin::PadBox;
use blindgrasp_model::ur10e::{ScanArm, Ur10e};

/// A rectangle on the table, oriented: `rear` is the unit direction away from the robot base
/// along its length; "left" is `rear` turned 90° counter-clockwise (seen from above).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OrientedRect {
    pub centre: Point2<f64>,
    pub rear: Vector2<f64>,
    /// Half extent along `rear`.
    pub half_length_m: f64,
    /// Half extent across, along `left`.
    pub half_width_m: f64,
}

impl OrientedRect {
    /// An axis-aligned rectangle, its rear along +y.
    pub fn of_rect(rect: &Rect) -> OrientedRect {
        let size = rect.size();
        OrientedRect {
            centre: rect.centre(),
            rear: Vector2::y(),
            half_length_m: size.y / 2.0,
            half_width_m: size.x / 2.0,
        }
    }

    pub fn left(&self) -> Vector2<f64> {
        Vector2::new(-self.rear.y, self.rear.x)
    }

    pub fn inflated(&self, margin_m: f64) -> OrientedRect {
        OrientedRect {
            half_length_m: self.half_length_m + margin_m,
            half_width_m: self.half_width_m + margin_m,
            ..*self
        }
    }

    /// The point at `along` (towards the rear) and `across` (towards the left) from the centre.
    pub fn at(&self, along: f64, across: f64) -> Point2<f64> {
        self.centre + self.rear * along + self.left() * across
    }

    pub fn corners(&self) -> [Point2<f64>; 4] {
        [(1.0, 1.0), (1.0, -1.0), (-1.0, -1.0), (-1.0, 1.0)]
            .map(|(a, b)| self.at(a * self.half_length_m, b * self.half_width_m))
    }

    pub fn contains(&self, p: Point2<f64>) -> bool {
        let d = p - self.centre;
        d.dot(&self.rear).abs() <= self.half_length_m + 1e-12
            && d.dot(&self.left()).abs() <= self.half_width_m + 1e-12
    }

    /// Whether the two rectangles share any point (separating axes: the four edge normals).
    pub fn overlaps(&self, other: &OrientedRect) -> bool {
        let separated_along = |axis: Vector2<f64>| {
            let extent = |r: &OrientedRect| {
                let c = r.centre.coords.dot(&axis);
                let h = r.half_length_m * r.rear.dot(&axis).abs()
                    + r.half_width_m * r.left().dot(&axis).abs();
                (c - h, c + h)
            };
            let ((a_lo, a_hi), (b_lo, b_hi)) = (extent(self), extent(other));
            a_hi < b_lo || b_hi < a_lo
        };
        ![self.rear, self.left(), other.rear, other.left()]
            .into_iter()
            .any(separated_along)
    }
}

/// Pan angles are searched this finely for the arm to clear an area: 0.5° is 1 cm at the
/// forearm's end.
const PAN_CLEAR_STEP_RAD: f64 = 0.5 * std::f64::consts::PI / 180.0;

/// The first pan from `from_rad` towards `to_rad` at which no pad of the arm in the shape
/// `shape` lies over `area`; `to_rad` if the arm is over it all the way.
pub fn pan_clear_of(
    arm: &Ur10e,
    pads: &[PadBox],
    area: &OrientedRect,
    shape: ScanArm,
    from_rad: f64,
    to_rad: f64,
) -> f64 {
    let steps = ((to_rad - from_rad).abs() / PAN_CLEAR_STEP_RAD).ceil() as usize;
    let pan_at = |k: usize| from_rad + (to_rad - from_rad) * (k as f64 / steps.max(1) as f64);
    (0..=steps)
        .map(pan_at)
        .find(|&pan| {
            let q = shape.at(pan);
            pads.iter()
                .all(|pad| !pad_footprint(arm, pad, &q).0.overlaps(area))
        })
        .unwrap_or(to_rad)
}

/// A pad's footprint on the table at `joints`, and the heights of its lowest and highest
/// points.
///
/// The rectangle is aligned with the pad's link: its length along the link's direction
/// projected on the table (a stretched arm's pads lie radially), its rear away from the base.
pub fn pad_footprint(arm: &Ur10e, pad: &PadBox, joints: &Joints) -> (OrientedRect, [f64; 2]) {
    let frames = arm.link_frames(joints);
    let pose = frames.pose(pad.link);
    let corners: Vec<_> = pad.corners().iter().map(|c| pose * c).collect();
    let lowest = corners.iter().map(|c| c.z).fold(f64::INFINITY, f64::min);
    let highest = corners
        .iter()
        .map(|c| c.z)
        .fold(f64::NEG_INFINITY, f64::max);
    // The link's −x runs along the arm, away from the base.
    let along = pose.rotation * -nalgebra::Vector3::x();
    let mut rear = Vector2::new(along.x, along.y);
    if rear.norm() < 1e-6 {
        rear = Vector2::y();
    }
    rear.normalize_mut();
    let centre_3d = pose * pad.centre();
    let mut centre = Point2::new(centre_3d.x, centre_3d.y);
    if centre.coords.dot(&rear) < 0.0 {
        rear = -rear;
    }
    let left = Vector2::new(-rear.y, rear.x);
    let (mut lo_a, mut hi_a, mut lo_b, mut hi_b) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for c in &corners {
        let d = Vector2::new(c.x, c.y) - centre.coords;
        let (a, b) = (d.dot(&rear), d.dot(&left));
        lo_a = lo_a.min(a);
        hi_a = hi_a.max(a);
        lo_b = lo_b.min(b);
        hi_b = hi_b.max(b);
    }
    centre += rear * (lo_a + hi_a) / 2.0 + left * (lo_b + hi_b) / 2.0;
    (
        OrientedRect {
            centre,
            rear,
            half_length_m: (hi_a - lo_a) / 2.0,
            half_width_m: (hi_b - lo_b) / 2.0,
        },
        [lowest, highest],
    )
}

/// Where an object met by the side of a moving pad can stand: the pad's footprint shifted
/// across, to the side it moved towards (`towards_left`), so that its middle line lies
/// `depth_m` beyond that side; `margin_m` either side of that line, and along the pad's length
/// inflated by `margin_m`.
pub fn beside_footprint(
    footprint: &OrientedRect,
    towards_left: bool,
    depth_m: f64,
    margin_m: f64,
) -> OrientedRect {
    let side = if towards_left { 1.0 } else { -1.0 };
    OrientedRect {
        centre: footprint.centre + footprint.left() * (side * (footprint.half_width_m + depth_m)),
        rear: footprint.rear,
        half_length_m: footprint.half_length_m + margin_m,
        half_width_m: margin_m,
    }
}

/// The width across the sweep of the widest part of the tool-down probe (the RG6's body and
/// its fingers, each finger's inner face `finger_opening_m` off the centre) that reaches
/// below `objects_top_m` with the tool centre at `tcp_height_m`: the paper's "effective width
/// of the gripper side that faces the objects".
pub fn probe_face_width_m(
    gripper: &Rg6,
    finger_opening_m: f64,
    tcp_height_m: f64,
    objects_top_m: f64,
) -> f64 {
    gripper
        .boxes(finger_opening_m)
        .iter()
        // Tool down: flange-frame z runs downwards from the flange, tcp_from_flange above the
        // tool centre; x lies across the sweep.
        .filter(|(centre, half)| {
            tcp_height_m + gripper.tcp_from_flange_m - (centre.z + half.z) < objects_top_m
        })
        .map(|(_, half)| 2.0 * half.x)
        .fold(0.0, f64::max)
}

/// One straight sweep of the probe on the table plane.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Sweep {
    pub start: Point2<f64>,
    pub end: Point2<f64>,
}

impl Sweep {
    pub fn direction(&self) -> Vector2<f64> {
        (self.end - self.start).normalize()
    }
}

/// Algorithm 1's `GetStartEnd`: sweep `index` (0 = leftmost) across `area`, from beyond its
/// rear edge towards the base, `step_m` apart; `None` once the sweep line leaves the area
/// (`InsideArea`). `lead_m` is how far the probe's leading edge is ahead of its centre: the
/// start and end lie that far (plus `clearance_m`) outside the area. A step of nothing (a
/// probe that reaches below no object's top faces them with no width) gives one line: the
/// next would be the same.
pub fn sweep(
    area: &OrientedRect,
    index: usize,
    step_m: f64,
    lead_m: f64,
    clearance_m: f64,
) -> Option<Sweep> {
    if step_m <= 0.0 && index > 0 {
        return None;
    }
    let across = area.half_width_m - index as f64 * step_m;
    if across < -area.half_width_m - 1e-9 {
        return None;
    }
    let reach = area.half_length_m + lead_m + clearance_m;
    Some(Sweep {
        start: area.at(reach, across),
        end: area.at(-reach, across),
    })
}

/// Algorithm 1's `GetOrthStartEnd`: after a contact at `p1` on a sweep towards the base, the
/// orthogonal sweep from beyond the area's left edge towards the right, along a line
/// `depth_m` nearer the base than `p1` (through where the object's centre likely is).
pub fn orthogonal_sweep(
    area: &OrientedRect,
    p1: Point2<f64>,
    depth_m: f64,
    lead_m: f64,
    clearance_m: f64,
) -> Sweep {
    let along = (p1 - area.centre).dot(&area.rear) - depth_m;
    let reach = area.half_width_m + lead_m + clearance_m;
    Sweep {
        start: area.at(along, reach),
        end: area.at(along, -reach),
    }
}

/// The intersection of the rays `p1 + s·v1` and `p2 + s·v2`; for (near-)parallel rays, the
/// midpoint of the two contact points, which is all two parallel contacts tell.
pub fn ray_intersection(
    p1: Point2<f64>,
    v1: Vector2<f64>,
    p2: Point2<f64>,
    v2: Vector2<f64>,
) -> Point2<f64> {
    let cross = v1.x * v2.y - v1.y * v2.x;
    if cross.abs() < 1e-6 * v1.norm() * v2.norm() {
        return nalgebra::center(&p1, &p2);
    }
    let d = p2 - p1;
    let s = (d.x * v2.y - d.y * v2.x) / cross;
    p1 + v1 * s
}

/// The point `depth_m` past the first contact along `v1` and `depth_m` past the second along
/// `v2`, for perpendicular sweeps: each contact fixes the centre along its own direction.
pub fn surfaces_plus_radius(
    p1: Point2<f64>,
    v1: Vector2<f64>,
    p2: Point2<f64>,
    v2: Vector2<f64>,
    depth_m: f64,
) -> Point2<f64> {
    let (v1, v2) = (v1.normalize(), v2.normalize());
    let along_v1 = (p1 + v1 * depth_m).coords.dot(&v1);
    let along_v2 = (p2 + v2 * depth_m).coords.dot(&v2);
    // Solve c·v1 = along_v1, c·v2 = along_v2.
    let det = v1.x * v2.y - v1.y * v2.x;
    if det.abs() < 1e-9 {
        return nalgebra::center(&p1, &p2);
    }
    Point2::new(
        (along_v1 * v2.y - along_v2 * v1.y) / det,
        (v1.x * along_v2 - v2.x * along_v1) / det,
    )
}

/// The centre of a circle of radius `radius_m` through two surface points `a` and `b`, on the
/// side `into` points to (into the object), but at least half a radius behind their chord:
/// two contacts on a flat face look like two grazes on a circle's flanks, and the flat face's
/// centre lies a half-size behind it.
pub fn circle_through(
    a: Point2<f64>,
    b: Point2<f64>,
    radius_m: f64,
    into: Vector2<f64>,
) -> Point2<f64> {
    let mid = nalgebra::center(&a, &b);
    let chord = b - a;
    let half = chord.norm() / 2.0;
    if half < 1e-9 {
        return a + into.normalize() * radius_m;
    }
    let mut normal = Vector2::new(-chord.y, chord.x) / (2.0 * half);
    if normal.dot(&into) < 0.0 {
        normal = -normal;
    }
    mid + normal
        * (radius_m * radius_m - half * half)
            .max(0.0)
            .sqrt()
            .max(radius_m / 2.0)
}

/// A grasp pose on the table plane: where the jaws' centre goes and the direction the
/// gripper approaches along.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct GraspPose {
    pub centre: Point2<f64>,
    pub approach: Vector2<f64>,
}

/// One refinement of the initial grasp (the paper's G_i), in the gripper's view.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GraspOffset {
    /// Behind the centre, along the approach.
    pub behind_m: f64,
    /// To the gripper's left.
    pub side_m: f64,
    /// Turn of the approach about the centre, counter-clockwise.
    pub turn_rad: f64,
}

impl GraspOffset {
    pub const NONE: GraspOffset = GraspOffset {
        behind_m: 0.0,
        side_m: 0.0,
        turn_rad: 0.0,
    };

    /// This offset with its `behind_m` run the way `behind` says (`apply` runs it towards
    /// the gripper).
    pub fn seen_as(&self, behind: crate::config::Behind) -> GraspOffset {
        match behind {
            crate::config::Behind::TowardsGripper => *self,
            crate::config::Behind::AwayFromGripper => GraspOffset {
                behind_m: -self.behind_m,
                ..*self
            },
        }
    }

    pub fn apply(&self, initial: &GraspPose) -> GraspPose {
        let approach = Rotation2::new(self.turn_rad) * initial.approach;
        let left = Vector2::new(-initial.approach.y, initial.approach.x);
        GraspPose {
            centre: initial.centre - initial.approach * self.behind_m + left * self.side_m,
            approach,
        }
    }
}

/// The paper's refinement ranges (0–40 mm behind, −45…45 mm sideways, −30…30°) as a fixed
/// list: the initial grasp, then single offsets growing outwards, alternating sides, then
/// combinations. Sideways before rotations: the centre estimate is least certain across the
/// first sweep (it only knows which sweep line hit).
pub fn grasp_offsets() -> Vec<GraspOffset> {
    let mm = 1e-3;
    let deg = std::f64::consts::PI / 180.0;
    let o = |behind: f64, side: f64, turn: f64| GraspOffset {
        behind_m: behind * mm,
        side_m: side * mm,
        turn_rad: turn * deg,
    };
    vec![
        o(0.0, 0.0, 0.0),
        o(0.0, 25.0, 0.0),
        o(0.0, -25.0, 0.0),
        o(20.0, 0.0, 0.0),
        o(0.0, 45.0, 0.0),
        o(0.0, -45.0, 0.0),
        o(0.0, 0.0, 30.0),
        o(0.0, 0.0, -30.0),
        o(40.0, 0.0, 0.0),
        o(20.0, 25.0, 15.0),
        o(20.0, -25.0, -15.0),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::FRAC_PI_2;

    #[test]
    fn rays_meet_where_they_cross() {
        let c = ray_intersection(
            Point2::new(0.1, 0.8),
            -Vector2::y(),
            Point2::new(-0.2, 0.6),
            Vector2::x(),
        );
        assert!((c - Point2::new(0.1, 0.6)).norm() < 1e-12);
        // Oblique rays.
        let c = ray_intersection(
            Point2::new(0.0, 0.0),
            Vector2::new(1.0, 1.0),
            Point2::new(2.0, 0.0),
            Vector2::new(-1.0, 1.0),
        );
        assert!((c - Point2::new(1.0, 1.0)).norm() < 1e-12);
    }

    #[test]
    fn surfaces_plus_radius_puts_the_centre_behind_both_contacts() {
        // First contact moving −y at (0.03, 0.7): the surface is there, the centre 5 cm on.
        // Second contact moving +x at (−0.09, 0.62): the centre 5 cm further in x.
        let c = surfaces_plus_radius(
            Point2::new(0.03, 0.7),
            -Vector2::y(),
            Point2::new(-0.09, 0.62),
            Vector2::x(),
            0.05,
        );
        assert!((c - Point2::new(-0.04, 0.65)).norm() < 1e-12, "{c}");
    }

    #[test]
    fn a_circle_through_two_grazes_finds_the_can() {
        // A can of radius 0.04 at (0, 0.6), touched on its rear flank at ±30° by two sweeps
        // moving −y.
        let r = 0.04;
        let at =
            |deg: f64| Point2::new(r * deg.to_radians().sin(), 0.6 + r * deg.to_radians().cos());
        let c = circle_through(at(-30.0), at(30.0), r, -Vector2::y());
        assert!((c - Point2::new(0.0, 0.6)).norm() < 1e-12, "{c}");
        // Wider than the diameter (a flat face): half a radius behind the middle.
        let c = circle_through(
            Point2::new(-0.05, 0.64),
            Point2::new(0.05, 0.64),
            r,
            -Vector2::y(),
        );
        assert!((c - Point2::new(0.0, 0.62)).norm() < 1e-12, "{c}");
    }

    #[test]
    fn parallel_rays_give_the_midpoint_of_the_contacts() {
        let c = ray_intersection(
            Point2::new(0.0, 0.0),
            Vector2::x(),
            Point2::new(0.0, 0.1),
            Vector2::x() * 2.0,
        );
        assert!((c - Point2::new(0.0, 0.05)).norm() < 1e-12);
        let anti = ray_intersection(
            Point2::new(0.0, 0.0),
            Vector2::x(),
            Point2::new(1.0, 0.0),
            -Vector2::x(),
        );
        assert!((anti - Point2::new(0.5, 0.0)).norm() < 1e-12);
    }

    #[test]
    fn a_pad_of_the_stretched_arm_projects_to_its_box_on_the_table() {
        let arm = Ur10e::default();
        let pads = blindgrasp_model::skin::arm_pads();
        // Stretched horizontally along +y: the forearm's −y half-shell (pad 6) lies along y.
        let q = Joints([FRAC_PI_2, 0.0, 0.0, -FRAC_PI_2, FRAC_PI_2, 0.0]);
        let (rect, [lowest, highest]) = pad_footprint(&arm, &pads[6], &q);
        assert!((rect.rear - Vector2::y()).norm() < 1e-9, "{rect:?}");
        // Pad 6 spans forearm x −0.484..−0.094 (world y 0.6127 + 0.094..0.484) and forearm
        // z −0.018..0.112 (world x −0.112..0.018).
        assert!((rect.half_length_m - 0.195).abs() < 1e-6, "{rect:?}");
        assert!((rect.half_width_m - 0.065).abs() < 1e-6, "{rect:?}");
        assert!((rect.centre.y - (0.6127 + 0.289)).abs() < 1e-6, "{rect:?}");
        assert!((rect.centre.x - (-0.047)).abs() < 1e-6, "{rect:?}");
        // Its underside (forearm y = −0.067) is the lowest point: 0.1807 − 0.067.
        assert!((lowest - (0.1807 - 0.067)).abs() < 1e-6, "{lowest}");
        // Its inner face (forearm y = −0.004) is the highest.
        assert!((highest - (0.1807 - 0.004)).abs() < 1e-6, "{highest}");
        // Turned by the pan, the footprint turns with it and stays radial.
        let q = Joints([FRAC_PI_2 - 0.5, 0.0, 0.0, -FRAC_PI_2, FRAC_PI_2, 0.0]);
        let (turned, _) = pad_footprint(&arm, &pads[6], &q);
        let expected = Rotation2::new(-0.5) * Vector2::y();
        assert!((turned.rear - expected).norm() < 1e-9);
        assert!((turned.half_length_m - rect.half_length_m).abs() < 1e-9);
        assert!(turned.centre.coords.dot(&turned.rear) > 0.5);
    }

    #[test]
    fn rectangles_overlap_only_where_they_share_points() {
        let square = |x: f64, y: f64, turn: f64| OrientedRect {
            centre: Point2::new(x, y),
            rear: Rotation2::new(turn) * Vector2::y(),
            half_length_m: 0.1,
            half_width_m: 0.1,
        };
        let a = square(0.0, 0.0, 0.0);
        assert!(a.overlaps(&square(0.19, 0.0, 0.0)));
        assert!(!a.overlaps(&square(0.21, 0.0, 0.0)));
        // Turned 45°, its corner reaches 0.141 m: it touches at 0.24 and not at 0.25.
        assert!(a.overlaps(&square(0.24, 0.0, FRAC_PI_2 / 2.0)));
        assert!(!a.overlaps(&square(0.25, 0.0, FRAC_PI_2 / 2.0)));
        // Corner to corner diagonally, turned: the axes of both are needed.
        assert!(!a.overlaps(&square(0.22, 0.22, FRAC_PI_2 / 2.0)));
    }

    #[test]
    fn an_object_met_sideways_is_searched_beyond_the_side_the_pad_moved_towards() {
        let footprint = OrientedRect {
            centre: Point2::new(0.0, 0.6),
            rear: Vector2::y(),
            half_length_m: 0.2,
            half_width_m: 0.07,
        };
        // Facing +y, left is −x.
        let left = beside_footprint(&footprint, true, 0.03, 0.04);
        assert!(
            (left.centre - Point2::new(-0.10, 0.6)).norm() < 1e-12,
            "{left:?}"
        );
        assert!((left.half_length_m - 0.24).abs() < 1e-12 && left.half_width_m == 0.04);
        let right = beside_footprint(&footprint, false, 0.03, 0.04);
        assert!((right.centre - Point2::new(0.10, 0.6)).norm() < 1e-12);
        assert!(!right.contains(Point2::new(0.0, 0.6)) && right.contains(Point2::new(0.13, 0.8)));
    }

    #[test]
    fn the_pan_that_clears_an_area_leaves_every_pad_off_it() {
        let arm = Ur10e::default();
        let pads = blindgrasp_model::skin::arm_pads();
        let area = OrientedRect {
            centre: Point2::new(0.0, 0.8),
            rear: Vector2::y(),
            half_length_m: 0.08,
            half_width_m: 0.08,
        };
        let over = |pan: f64| {
            let q = Ur10e::stretched(pan, 0.0);
            pads.iter()
                .any(|pad| pad_footprint(&arm, pad, &q).0.overlaps(&area))
        };
        let from = 75f64.to_radians();
        assert!(over(from));
        let clear = pan_clear_of(
            &arm,
            &pads,
            &area,
            ScanArm::stretched(0.0),
            from,
            145f64.to_radians(),
        );
        assert!(clear > from && !over(clear), "{}", clear.to_degrees());
        assert!(over(clear - PAN_CLEAR_STEP_RAD), "{}", clear.to_degrees());
        // The other way round the arm clears it on the other side.
        let back = pan_clear_of(
            &arm,
            &pads,
            &area,
            ScanArm::stretched(0.0),
            from,
            35f64.to_radians(),
        );
        assert!(back < from && !over(back));
    }

    #[test]
    fn sweeps_cover_the_area_from_left_to_right_towards_the_base() {
        let area = OrientedRect {
            centre: Point2::new(0.0, 0.6),
            rear: Vector2::y(),
            half_length_m: 0.2,
            half_width_m: 0.1,
        };
        let lines: Vec<Sweep> = (0..)
            .map_while(|i| sweep(&area, i, 0.08, 0.1, 0.02))
            .collect();
        // Across 0.2 m at 0.08 m: lines at x = −0.1, −0.02, 0.06 (left is −x when facing +y).
        assert_eq!(lines.len(), 3);
        let xs: Vec<f64> = lines.iter().map(|s| s.start.x).collect();
        assert!(
            (xs[0] + 0.1).abs() < 1e-12 && (xs[2] - 0.06).abs() < 1e-12,
            "{xs:?}"
        );
        for line in &lines {
            assert!((line.direction() + Vector2::y()).norm() < 1e-12);
            // Start beyond the rear edge by lead + clearance, end as far beyond the front.
            assert!((line.start.y - (0.8 + 0.12)).abs() < 1e-12);
            assert!((line.end.y - (0.4 - 0.12)).abs() < 1e-12);
        }
        let orth = orthogonal_sweep(&area, Point2::new(-0.02, 0.7), 0.13, 0.1, 0.02);
        assert!((orth.direction() - Vector2::x()).norm() < 1e-12);
        assert!((orth.start.y - 0.57).abs() < 1e-12 && (orth.start.x + 0.22).abs() < 1e-12);
        assert!(area.contains(Point2::new(0.09, 0.79)) && !area.contains(Point2::new(0.11, 0.6)));
    }

    #[test]
    fn the_probe_face_is_the_finger_at_an_objects_top_and_the_body_lower_down() {
        let rg6 = Rg6::default();
        // At the pad's lowest point (the object's top) only the fingers reach into it.
        assert!((probe_face_width_m(&rg6, 0.075, 0.20, 0.20) - 0.025).abs() < 1e-12);
        // 4 cm up among objects at least 10 cm tall the 7 cm body sweeps them too.
        assert!((probe_face_width_m(&rg6, 0.075, 0.04, 0.10) - 0.07).abs() < 1e-12);
        // Above everything, nothing faces the objects.
        assert_eq!(probe_face_width_m(&rg6, 0.075, 0.30, 0.20), 0.0);
        // That width as a line step gives one line, not the same line for ever.
        let area = OrientedRect {
            centre: Point2::new(0.0, 0.6),
            rear: Vector2::y(),
            half_length_m: 0.1,
            half_width_m: 0.1,
        };
        assert!(sweep(&area, 0, 0.0, 0.05, 0.05).is_some());
        assert_eq!(sweep(&area, 1, 0.0, 0.05, 0.05), None);
    }

    #[test]
    fn grasp_offsets_stay_in_the_papers_ranges_and_start_with_the_initial_grasp() {
        let offsets = grasp_offsets();
        assert_eq!(offsets[0], GraspOffset::NONE);
        for o in &offsets {
            assert!((0.0..=0.040 + 1e-12).contains(&o.behind_m));
            assert!(o.side_m.abs() <= 0.045 + 1e-12);
            assert!(o.turn_rad.abs() <= 30f64.to_radians() + 1e-12);
        }
        let initial = GraspPose {
            centre: Point2::new(0.0, 0.6),
            approach: Vector2::x(),
        };
        let moved = GraspOffset {
            behind_m: 0.02,
            side_m: 0.03,
            turn_rad: FRAC_PI_2,
        }
        .apply(&initial);
        // Behind = against the approach; left of +x is +y.
        assert!((moved.centre - Point2::new(-0.02, 0.63)).norm() < 1e-12);
        assert!((moved.approach - Vector2::y()).norm() < 1e-12);
        // Seen from the gripper, behind the centre is on along the approach.
        let offset = GraspOffset {
            behind_m: 0.02,
            ..GraspOffset::NONE
        };
        let deeper = offset
            .seen_as(crate::config::Behind::AwayFromGripper)
            .apply(&initial);
        assert!((deeper.centre - Point2::new(0.02, 0.6)).norm() < 1e-12);
    }
}

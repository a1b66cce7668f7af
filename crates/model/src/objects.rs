//! The objects: the paper's five YCB objects and two generic primitives.
//!
//! Object frame: origin at the centre of the footprint on the table, z up, x along the larger
//! horizontal extent. At yaw 0 that axis lies along world x, the direction of the first grasp
//! approach, so the jaws close across the narrower side (the paper: 0° is the easiest
//! rotation).
//!
//! Approximations (rigid, like the paper's simulated objects):
//! - chips can: a cylinder Ø 75 × 250 mm;
//! - the bottles are flattened: a stadium-shaped body (a box between two half-cylinders) and a
//!   round neck. Convex hulls of elliptic bodies were tried first; rapier 0.36 does not keep
//!   them still on the table (drift of 1–5 cm over 2 s), while cylinders and boxes stand.
//!   - mustard bottle: body 97 × 67 mm up to 150 mm, a Ø 30 mm cap to 191 mm;
//!   - bleach cleanser: body 102 × 68 mm up to 200 mm, a Ø 40 mm neck to 250 mm (no handle);
//!   - Windex bottle: body 83 × 60 mm up to 190 mm, a Ø 30 mm neck to 210 mm, and the trigger
//!     head as a box reaching 95 mm along y, up to 270 mm;
//! - wood block: a box 85 × 85 × 200 mm.
//!
//! This is geometry only: how heavy an object is, where its mass sits and how it grips are the
//! world's (`crate::world`), so that the same shapes stand in our world and in the paper's
//! simulator's.

use serde::Serialize;

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ObjectKind {
    ChipsCan,
    MustardBottle,
    BleachCleanser,
    WindexBottle,
    WoodBlock,
    Box,
    Cylinder,
}

impl ObjectKind {
    pub const YCB: [ObjectKind; 5] = [
        ObjectKind::ChipsCan,
        ObjectKind::MustardBottle,
        ObjectKind::BleachCleanser,
        ObjectKind::WindexBottle,
        ObjectKind::WoodBlock,
    ];
    pub const ALL: [ObjectKind; 7] = [
        ObjectKind::ChipsCan,
        ObjectKind::MustardBottle,
        ObjectKind::BleachCleanser,
        ObjectKind::WindexBottle,
        ObjectKind::WoodBlock,
        ObjectKind::Box,
        ObjectKind::Cylinder,
    ];
    pub fn name(self) -> &'static str {
        match self {
            ObjectKind::ChipsCan => "chips_can",
            ObjectKind::MustardBottle => "mustard_bottle",
            ObjectKind::BleachCleanser => "bleach_cleanser",
            ObjectKind::WindexBottle => "windex_bottle",
            ObjectKind::WoodBlock => "wood_block",
            ObjectKind::Box => "box",
            ObjectKind::Cylinder => "cylinder",
        }
    }
    pub fn from_name(name: &str) -> Option<ObjectKind> {
        ObjectKind::ALL.into_iter().find(|k| k.name() == name)
    }
}

/// One convex piece of an object, in the object frame.
#[derive(Debug, Clone, PartialEq)]
pub enum Part {
    /// Upright cylinder whose bottom face is centred at `base_m`.
    Cylinder {
        radius_m: f64,
        height_m: f64,
        base_m: [f64; 3],
    },
    /// Box with the given half extents centred at `centre_m`.
    Cuboid {
        half_m: [f64; 3],
        centre_m: [f64; 3],
    },
}

/// The horizontal outline of an object, for placement checks.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Footprint {
    Circle {
        radius_m: f64,
    },
    /// Half extents along the object's x and y.
    Rect {
        half_x_m: f64,
        half_y_m: f64,
    },
}

impl Footprint {
    /// The radius of the circle about its centre that holds it.
    pub fn radius_m(&self) -> f64 {
        match *self {
            Footprint::Circle { radius_m } => radius_m,
            Footprint::Rect { half_x_m, half_y_m } => half_x_m.hypot(half_y_m),
        }
    }
}

/// The outline of a container's body seen from above, in the object frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Outline {
    Circle {
        radius_m: f64,
    },
    /// Half extents along the object's x and y.
    Rect {
        half_x_m: f64,
        half_y_m: f64,
    },
    /// A box between two half-cylinders: `length_m` along x, `width_m` along y.
    Stadium {
        length_m: f64,
        width_m: f64,
    },
}

impl Outline {
    /// Area inside a wall `wall_m` thick, m²; zero when the wall fills it.
    pub fn inner_area_m2(&self, wall_m: f64) -> f64 {
        match *self {
            Outline::Circle { radius_m } => {
                std::f64::consts::PI * (radius_m - wall_m).max(0.0).powi(2)
            }
            Outline::Rect { half_x_m, half_y_m } => {
                4.0 * (half_x_m - wall_m).max(0.0) * (half_y_m - wall_m).max(0.0)
            }
            Outline::Stadium { length_m, width_m } => {
                let width = (width_m - 2.0 * wall_m).max(0.0);
                let straight = (length_m - width_m).max(0.0);
                straight * width + std::f64::consts::PI * width * width / 4.0
            }
        }
    }

    /// Horizontal half extents inside the wall, m (a stadium's are its bounding box's).
    pub fn inner_half_extents_m(&self, wall_m: f64) -> [f64; 2] {
        let inner = |half: f64| (half - wall_m).max(0.0);
        match *self {
            Outline::Circle { radius_m } => [inner(radius_m); 2],
            Outline::Rect { half_x_m, half_y_m } => [inner(half_x_m), inner(half_y_m)],
            Outline::Stadium { length_m, width_m } => [inner(length_m / 2.0), inner(width_m / 2.0)],
        }
    }
}

/// A container's body from the table up: where a fill settles.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Body {
    pub outline: Outline,
    pub height_m: f64,
}

/// A rigid object's shape, ready to be put on the table.
#[derive(Debug, Clone, PartialEq)]
pub struct ObjectModel {
    pub kind: ObjectKind,
    pub parts: Vec<Part>,
    pub height_m: f64,
    pub footprint: Footprint,
    /// The body at its base (a bottle's below its neck).
    pub body: Body,
}

/// A flattened bottle: a stadium-shaped body `length` × `width` (a box between two
/// half-cylinders) up to `body_height`, and a round neck of `neck_radius` up to `top`.
fn bottle(length: f64, width: f64, body_height: f64, neck_radius: f64, top: f64) -> Vec<Part> {
    let r = width / 2.0;
    let straight = length / 2.0 - r;
    let end_cap = |side: f64| Part::Cylinder {
        radius_m: r,
        height_m: body_height,
        base_m: [side * straight, 0.0, 0.0],
    };
    vec![
        Part::Cuboid {
            half_m: [straight, r, body_height / 2.0],
            centre_m: [0.0, 0.0, body_height / 2.0],
        },
        end_cap(-1.0),
        end_cap(1.0),
        Part::Cylinder {
            radius_m: neck_radius,
            height_m: top - body_height,
            base_m: [0.0, 0.0, body_height],
        },
    ]
}

impl ObjectModel {
    /// The model of a YCB kind. `Box` and `Cylinder` need dimensions: use
    /// [`ObjectModel::cuboid`] and [`ObjectModel::cylinder`].
    pub fn ycb(kind: ObjectKind) -> Option<ObjectModel> {
        let bottle_model =
            |parts, length_m, width_m, body_height_m, height_m, half_y_m| ObjectModel {
                kind,
                parts,
                height_m,
                footprint: Footprint::Rect {
                    half_x_m: length_m / 2.0,
                    half_y_m,
                },
                body: Body {
                    outline: Outline::Stadium { length_m, width_m },
                    height_m: body_height_m,
                },
            };
        let model = match kind {
            ObjectKind::ChipsCan => ObjectModel {
                kind,
                ..ObjectModel::cylinder(0.0375, 0.25)
            },
            ObjectKind::MustardBottle => bottle_model(
                bottle(0.097, 0.067, 0.15, 0.015, 0.191),
                0.097,
                0.067,
                0.15,
                0.191,
                0.0335,
            ),
            ObjectKind::BleachCleanser => bottle_model(
                bottle(0.102, 0.068, 0.20, 0.02, 0.25),
                0.102,
                0.068,
                0.20,
                0.25,
                0.034,
            ),
            ObjectKind::WindexBottle => {
                let mut parts = bottle(0.083, 0.060, 0.19, 0.015, 0.21);
                parts.push(Part::Cuboid {
                    half_m: [0.015, 0.0325, 0.03],
                    centre_m: [0.0, 0.0150, 0.24],
                });
                bottle_model(parts, 0.083, 0.060, 0.19, 0.27, 0.0475)
            }
            ObjectKind::WoodBlock => ObjectModel {
                kind,
                ..ObjectModel::cuboid([0.085, 0.085, 0.20])
            },
            ObjectKind::Box | ObjectKind::Cylinder => return None,
        };
        Some(model)
    }

    pub fn cuboid(size_m: [f64; 3]) -> ObjectModel {
        let half_m = size_m.map(|v| v / 2.0);
        ObjectModel {
            kind: ObjectKind::Box,
            parts: vec![Part::Cuboid {
                half_m,
                centre_m: [0.0, 0.0, half_m[2]],
            }],
            height_m: size_m[2],
            footprint: Footprint::Rect {
                half_x_m: half_m[0],
                half_y_m: half_m[1],
            },
            body: Body {
                outline: Outline::Rect {
                    half_x_m: half_m[0],
                    half_y_m: half_m[1],
                },
                height_m: size_m[2],
            },
        }
    }

    pub fn cylinder(radius_m: f64, height_m: f64) -> ObjectModel {
        ObjectModel {
            kind: ObjectKind::Cylinder,
            parts: vec![Part::Cylinder {
                radius_m,
                height_m,
                base_m: [0.0; 3],
            }],
            height_m,
            footprint: Footprint::Circle { radius_m },
            body: Body {
                outline: Outline::Circle { radius_m },
                height_m,
            },
        }
    }

    /// Volume of the parts, m³ (overlaps counted twice: the bottles' end caps overlap their
    /// box by design, so this is for generic boxes and cylinders, which are one part).
    pub fn parts_volume_m3(&self) -> f64 {
        self.parts
            .iter()
            .map(|part| match part {
                Part::Cylinder {
                    radius_m, height_m, ..
                } => std::f64::consts::PI * radius_m * radius_m * height_m,
                Part::Cuboid { half_m, .. } => 8.0 * half_m[0] * half_m[1] * half_m[2],
            })
            .sum()
    }

    /// Half extents of the axis-aligned box round every part, and its centre, in the object
    /// frame.
    pub fn bounds_m(&self) -> ([f64; 3], [f64; 3]) {
        let mut low = [f64::INFINITY; 3];
        let mut high = [f64::NEG_INFINITY; 3];
        for part in &self.parts {
            let (centre, half) = match part {
                Part::Cylinder {
                    radius_m,
                    height_m,
                    base_m,
                } => (
                    [base_m[0], base_m[1], base_m[2] + height_m / 2.0],
                    [*radius_m, *radius_m, height_m / 2.0],
                ),
                Part::Cuboid { half_m, centre_m } => (*centre_m, *half_m),
            };
            for axis in 0..3 {
                low[axis] = low[axis].min(centre[axis] - half[axis]);
                high[axis] = high[axis].max(centre[axis] + half[axis]);
            }
        }
        let half = [0, 1, 2].map(|a| (high[a] - low[a]) / 2.0);
        let centre = [0, 1, 2].map(|a| (high[a] + low[a]) / 2.0);
        (half, centre)
    }

    /// Radius of the smallest circle about the origin that holds the footprint.
    pub fn footprint_radius_m(&self) -> f64 {
        self.footprint.radius_m()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ycb_objects_have_the_spec_sizes() {
        for kind in ObjectKind::YCB {
            let model = ObjectModel::ycb(kind).unwrap();
            assert!((0.19..=0.27).contains(&model.height_m), "{kind:?}");
            let (half, centre) = model.bounds_m();
            assert!((2.0 * half[2] - model.height_m).abs() < 1e-12, "{kind:?}");
            assert!((centre[2] - model.height_m / 2.0).abs() < 1e-12, "{kind:?}");
            assert!(model.body.height_m <= model.height_m, "{kind:?}");
            assert_eq!(model.kind, kind);
            assert_eq!(ObjectKind::from_name(kind.name()), Some(kind));
        }
        assert_eq!(ObjectModel::ycb(ObjectKind::Box), None);
    }

    #[test]
    fn inner_areas_are_the_outlines_less_their_walls() {
        let can = Outline::Circle { radius_m: 0.0375 };
        assert!((can.inner_area_m2(0.0) - std::f64::consts::PI * 0.0375 * 0.0375).abs() < 1e-15);
        let stadium = Outline::Stadium {
            length_m: 0.1,
            width_m: 0.06,
        };
        // A 4 cm box between two 3 cm half-discs, and with a 1 cm wall a 4 cm box between
        // two 2 cm half-discs.
        let pi = std::f64::consts::PI;
        assert!((stadium.inner_area_m2(0.0) - (0.04 * 0.06 + pi * 0.03 * 0.03)).abs() < 1e-15);
        assert!((stadium.inner_area_m2(0.01) - (0.04 * 0.04 + pi * 0.02 * 0.02)).abs() < 1e-15);
        let rect = Outline::Rect {
            half_x_m: 0.05,
            half_y_m: 0.02,
        };
        assert!((rect.inner_area_m2(0.01) - 0.08 * 0.02).abs() < 1e-15);
        assert_eq!(rect.inner_area_m2(0.03), 0.0);
    }
}

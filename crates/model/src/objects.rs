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
//! Masses are the paper's filled objects (450–1000 g).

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

/// A rigid object ready to be put on the table.
#[derive(Debug, Clone, PartialEq)]
pub struct ObjectModel {
    pub kind: ObjectKind,
    pub parts: Vec<Part>,
    pub mass_kg: f64,
    pub friction: f64,
    pub height_m: f64,
    pub footprint: Footprint,
}

/// Friction of cardboard, plastic and wood against rubber (the mat, the finger pads): 0.6–1.0.
pub const DEFAULT_OBJECT_FRICTION: f64 = 0.8;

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
    /// The model of a YCB kind with the paper's mass. `Box` and `Cylinder` need dimensions:
    /// use [`ObjectModel::cuboid`] and [`ObjectModel::cylinder`].
    pub fn ycb(kind: ObjectKind) -> Option<ObjectModel> {
        let friction = DEFAULT_OBJECT_FRICTION;
        let model = match kind {
            ObjectKind::ChipsCan => ObjectModel {
                kind,
                ..ObjectModel::cylinder(0.0375, 0.25, 0.45)
            },
            ObjectKind::MustardBottle => ObjectModel {
                kind,
                parts: bottle(0.097, 0.067, 0.15, 0.015, 0.191),
                mass_kg: 0.603,
                friction,
                height_m: 0.191,
                footprint: Footprint::Rect {
                    half_x_m: 0.0485,
                    half_y_m: 0.0335,
                },
            },
            ObjectKind::BleachCleanser => ObjectModel {
                kind,
                parts: bottle(0.102, 0.068, 0.20, 0.02, 0.25),
                mass_kg: 1.0,
                friction,
                height_m: 0.25,
                footprint: Footprint::Rect {
                    half_x_m: 0.051,
                    half_y_m: 0.034,
                },
            },
            ObjectKind::WindexBottle => ObjectModel {
                kind,
                parts: {
                    let mut parts = bottle(0.083, 0.060, 0.19, 0.015, 0.21);
                    parts.push(Part::Cuboid {
                        half_m: [0.015, 0.0325, 0.03],
                        centre_m: [0.0, 0.0150, 0.24],
                    });
                    parts
                },
                mass_kg: 1.0,
                friction,
                height_m: 0.27,
                footprint: Footprint::Rect {
                    half_x_m: 0.0415,
                    half_y_m: 0.0475,
                },
            },
            ObjectKind::WoodBlock => ObjectModel {
                kind,
                ..ObjectModel::cuboid([0.085, 0.085, 0.20], 0.729)
            },
            ObjectKind::Box | ObjectKind::Cylinder => return None,
        };
        Some(model)
    }

    pub fn cuboid(size_m: [f64; 3], mass_kg: f64) -> ObjectModel {
        let half_m = size_m.map(|v| v / 2.0);
        ObjectModel {
            kind: ObjectKind::Box,
            parts: vec![Part::Cuboid {
                half_m,
                centre_m: [0.0, 0.0, half_m[2]],
            }],
            mass_kg,
            friction: DEFAULT_OBJECT_FRICTION,
            height_m: size_m[2],
            footprint: Footprint::Rect {
                half_x_m: half_m[0],
                half_y_m: half_m[1],
            },
        }
    }

    pub fn cylinder(radius_m: f64, height_m: f64, mass_kg: f64) -> ObjectModel {
        ObjectModel {
            kind: ObjectKind::Cylinder,
            parts: vec![Part::Cylinder {
                radius_m,
                height_m,
                base_m: [0.0; 3],
            }],
            mass_kg,
            friction: DEFAULT_OBJECT_FRICTION,
            height_m,
            footprint: Footprint::Circle { radius_m },
        }
    }

    /// Radius of the smallest circle about the origin that holds the footprint.
    pub fn footprint_radius_m(&self) -> f64 {
        match self.footprint {
            Footprint::Circle { radius_m } => radius_m,
            Footprint::Rect { half_x_m, half_y_m } => half_x_m.hypot(half_y_m),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ycb_objects_have_the_spec_sizes_and_masses() {
        for kind in ObjectKind::YCB {
            let model = ObjectModel::ycb(kind).unwrap();
            assert!((0.19..=0.27).contains(&model.height_m), "{kind:?}");
            assert!((0.45..=1.0).contains(&model.mass_kg), "{kind:?}");
            assert_eq!(model.kind, kind);
            assert_eq!(ObjectKind::from_name(kind.name()), Some(kind));
        }
        assert_eq!(ObjectModel::ycb(ObjectKind::Box), None);
    }
}

//! The physical world as data: how heavy the objects are and where their mass sits, how they
//! grip the surfaces they touch and resist rolling on them, how soft the contacts are.
//! Everything a reviewer could question about the simulated physics is here, in one
//! description that is printed (`blindgrasp world show NAME`), overridden by a file of the
//! same shape, and recorded with every run by name and hash, as a method's parameters are.
//!
//! Two presets (`docs/workcell.md`, "The two worlds"):
//! - `physical`, the default: our measured or published values, with the paper's
//!   stone-filled hollow objects;
//! - `pyur`: the values of the paper's simulator (`Humanoids-CTU/pyUR`), each quoted with the
//!   file it comes from, combined by Bullet's rules.
//!
//! The geometry of the objects (`crate::objects`) and of the cell (`crate::geometry`) is the
//! same in both.

use serde::{Deserialize, Serialize};

use crate::geometry::FixedSurface;
use crate::objects::{ObjectKind, ObjectModel, Outline, Part};
use crate::params::{ParamError, as_table, fingerprint, overlay_table, within};
use crate::scene::PlacedObject;

/// A world: a name and every physical value that makes it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct World {
    pub name: String,
    pub config: WorldConfig,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WorldConfig {
    /// How the two sides' coefficients of a contact make the pair's.
    pub combine: CombineRule,
    pub objects: Objects,
    pub surfaces: Surfaces,
    pub contact: ContactSoftness,
}

/// How a contact's friction and its resistance to rolling and spinning follow from its two
/// sides' [`Surface`] values.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum CombineRule {
    /// Ours: the friction coefficients multiply (each object's is given against rubber, and
    /// the mat and the finger pads are rubber, 1.0); the levers against rolling and spinning
    /// add (each side's deformation adds to the lever).
    ProductAndSum,
    /// Bullet's (`src/BulletCollision/CollisionDispatch/btManifoldResult.cpp`,
    /// `calculateCombined*`): friction f0·f1; rolling r0·f1 + r1·f0; spinning s0·f1 + s1·f0;
    /// each at most `max` (Bullet's `MAX_FRICTION`, 10).
    Bullet { max: f64 },
}

/// What an object or a floor brings to a contact.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Surface {
    /// Coulomb friction coefficient (under `product_and_sum`, against rubber).
    pub friction: f64,
    /// Resistance to rolling: the lever b of the contact's normal force N (a torque up to
    /// b·N against rolling), m; under `bullet`, Bullet's rolling-friction coefficient.
    pub rolling_m: f64,
    /// Resistance to spinning about the contact's normal, likewise.
    pub spinning_m: f64,
}

/// What a wall, the gripper or the arm brings to a contact: they grip, and resist no rolling
/// (what rests, rests on a floor).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Grip {
    pub friction: f64,
}

/// An object's contact with a floor, combined.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PairContact {
    pub friction: f64,
    pub rolling_m: f64,
    pub spinning_m: f64,
}

impl CombineRule {
    /// A pair's friction from its two sides'.
    pub fn friction(&self, a: f64, b: f64) -> f64 {
        match *self {
            CombineRule::ProductAndSum => a * b,
            CombineRule::Bullet { max } => (a * b).min(max),
        }
    }

    /// An object (`a`) resting on a floor (`b`).
    pub fn on_floor(&self, a: &Surface, b: &Surface) -> PairContact {
        let friction = self.friction(a.friction, b.friction);
        match *self {
            CombineRule::ProductAndSum => PairContact {
                friction,
                rolling_m: a.rolling_m + b.rolling_m,
                spinning_m: a.spinning_m + b.spinning_m,
            },
            CombineRule::Bullet { max } => PairContact {
                friction,
                rolling_m: (a.rolling_m * b.friction + b.rolling_m * a.friction).min(max),
                spinning_m: (a.spinning_m * b.friction + b.spinning_m * a.friction).min(max),
            },
        }
    }

    /// The largest friction a pair can have (`bullet`'s ceiling), if any.
    pub fn friction_ceiling(&self) -> Option<f64> {
        match *self {
            CombineRule::ProductAndSum => None,
            CombineRule::Bullet { max } => Some(max),
        }
    }
}

/// The objects' physics, per kind.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Objects {
    pub chips_can: ObjectPhysics,
    pub mustard_bottle: ObjectPhysics,
    pub bleach_cleanser: ObjectPhysics,
    pub windex_bottle: ObjectPhysics,
    pub wood_block: ObjectPhysics,
    /// Boxes and cylinders of scene files.
    pub generic: GenericPhysics,
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObjectPhysics {
    pub mass_kg: f64,
    pub surface: Surface,
    pub distribution: MassDistribution,
}

/// Where an object's mass sits.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum MassDistribution {
    /// Spread evenly through the object's shape.
    Uniform,
    /// A hollow container filled with stones (the paper, III: "we filled the hollow objects
    /// with small stones"): the container at `shell_mass_kg`, spread through its shape, and
    /// the rest of the mass as a layer of stones on its bottom, as wide as the body inside a
    /// `wall_m` wall and as deep as their volume at `fill_density_kg_m3` (bulk) makes it.
    /// Stones that would overflow the body fill it.
    Filled {
        shell_mass_kg: f64,
        fill_density_kg_m3: f64,
        wall_m: f64,
    },
    /// Bullet's reading of a URDF whose inertia it recomputes (pyUR loads objects without
    /// `URDF_USE_INERTIA_FROM_FILE`): the centre of mass at the URDF's inertial origin, here
    /// `com_height_m` above the base on the object's axis, and the inertia of the object's
    /// bounding box at its mass (`btCompoundShape::calculateLocalInertia`).
    CentreAt { com_height_m: f64 },
}

/// Boxes and cylinders a scene file describes by their dimensions.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GenericPhysics {
    pub mass: GenericMass,
    pub surface: Surface,
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum GenericMass {
    /// The volume at this density, uniform.
    Density { kg_m3: f64 },
    /// This mass whatever the size, uniform (pyUR's template gives every mesh one mass).
    Fixed { mass_kg: f64 },
}

/// The surfaces objects meet. Rolling and spinning are resisted where an object rests: on the
/// table, the basket's floor (its walls grip alike) and the lab floor; the fence, the gripper
/// and the arm only grip.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Surfaces {
    /// The table's rubber mat (the paper, III).
    pub table: Surface,
    pub basket: Surface,
    pub floor: Surface,
    pub fence: Grip,
    /// The RG6's finger pads.
    pub finger: Grip,
    pub gripper_body: Grip,
    /// The arm's links and the robot's base column.
    pub arm: Grip,
}

impl Surfaces {
    /// What a box of the fixed cell brings to a contact: its friction, and its surface where
    /// objects rest on it (the basket's walls are its floor's material, and only grip).
    pub fn of_fixed(&self, fixed: FixedSurface) -> (f64, Option<Surface>) {
        match fixed {
            FixedSurface::Table => (self.table.friction, Some(self.table)),
            FixedSurface::BasketFloor => (self.basket.friction, Some(self.basket)),
            FixedSurface::LabFloor => (self.floor.friction, Some(self.floor)),
            FixedSurface::BasketWall => (self.basket.friction, None),
            FixedSurface::Fence => (self.fence.friction, None),
        }
    }
}

/// How far contacts give: the natural frequency and damping ratio of the solver's contact
/// spring, which acts on the contact's effective mass m as a spring m·ω² and a damper
/// 2·ζ·m·ω (ω = 2π·f).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ContactSoftness {
    /// Between two moving bodies: fingers and objects, objects and objects.
    pub moving: Spring,
    /// Against a fixed or driven body: the table, the basket, the floor, the arm's links.
    pub fixed: Spring,
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Spring {
    pub natural_frequency_hz: f64,
    pub damping_ratio: f64,
}

/// An object's resolved physics: its kind's (or the generic one's) with a scene's overrides.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ResolvedObject {
    pub mass_kg: f64,
    pub surface: Surface,
    pub distribution: MassDistribution,
}

/// How the engine lays an object's mass out: `spread_kg` through its parts (each by its
/// volume), and a lumped solid with its own centre and principal inertia (the fill, or
/// Bullet's whole reading).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MassLayout {
    pub total_kg: f64,
    pub spread_kg: f64,
    pub lumped: Option<LumpedMass>,
}

/// A solid in the object frame, its inertia about its own centre along the object's axes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LumpedMass {
    pub mass_kg: f64,
    pub centre_m: [f64; 3],
    pub principal_inertia_kg_m2: [f64; 3],
}

/// The names `World::named` knows, in the order `--help` lists them.
pub const WORLD_NAMES: [&str; 2] = ["physical", "pyur"];

impl World {
    pub fn named(name: &str) -> Option<World> {
        let config = match name {
            "physical" => physical(),
            "pyur" => pyur(),
            _ => return None,
        };
        Some(World {
            name: name.to_string(),
            config,
        })
    }

    /// The default world.
    pub fn physical() -> World {
        World::named("physical").expect("a preset")
    }

    /// A world file: an optional `preset` to start from (`physical` when absent), an
    /// optional `name` (`default_name` when absent), and any values of the preset's shape.
    pub fn from_toml(text: &str, default_name: &str) -> Result<World, ParamError> {
        let mut table: toml::Table = text.parse().map_err(|e: toml::de::Error| {
            let line = e
                .span()
                .map_or(0, |span| text[..span.start].matches('\n').count() + 1);
            ParamError::new(
                format!("line {line}"),
                e.message().trim().replace('\n', " "),
            )
        })?;
        let string_key = |table: &mut toml::Table, key: &str| match table.remove(key) {
            None => Ok(None),
            Some(toml::Value::String(s)) => Ok(Some(s)),
            Some(other) => Err(ParamError::new(
                key,
                format!("must be a string, is {}", other.type_str()),
            )),
        };
        let preset = string_key(&mut table, "preset")?.unwrap_or_else(|| "physical".into());
        let name = string_key(&mut table, "name")?.unwrap_or_else(|| default_name.to_string());
        let base = World::named(&preset).ok_or_else(|| {
            ParamError::new(
                "preset",
                format!(
                    "unknown world `{preset}`, expected one of {}",
                    WORLD_NAMES.join(", ")
                ),
            )
        })?;
        let config = overlay_table(&base.config, table)?;
        let world = World { name, config };
        world.validate()?;
        Ok(world)
    }

    /// Every value, as the TOML `from_toml` reads.
    pub fn to_toml(&self) -> String {
        toml::to_string(&self.config).expect("a world's values are plain TOML values")
    }

    /// A short stable fingerprint of the values: runs with the same hash ran the same world.
    pub fn parameters_hash(&self) -> String {
        fingerprint(&self.to_toml())
    }

    /// Every value within what the materials allow (ranges and their sources in
    /// `docs/workcell.md`, "The two worlds").
    pub fn validate(&self) -> Result<(), ParamError> {
        crate::params::refuse_non_finite(&toml::Value::Table(as_table(&self.config)?), "")?;
        let c = &self.config;
        if let CombineRule::Bullet { max } = c.combine {
            within("combine.max", max, 0.0, 100.0, "a friction ceiling")?;
        }
        for kind in ObjectKind::YCB {
            let field = format!("objects.{}", kind.name());
            let physics = c.objects.of(kind).expect("a YCB kind");
            within(
                &format!("{field}.mass_kg"),
                physics.mass_kg,
                0.01,
                5.0,
                "the RG6's 6 kg payload with its own 1 kg",
            )?;
            validate_surface(&format!("{field}.surface"), &physics.surface)?;
            let model = ObjectModel::ycb(kind).expect("a YCB kind");
            validate_distribution(
                &format!("{field}.distribution"),
                &physics.distribution,
                physics.mass_kg,
                &model,
            )?;
        }
        match c.objects.generic.mass {
            GenericMass::Density { kg_m3 } => within(
                "objects.generic.mass.kg_m3",
                kg_m3,
                10.0,
                20_000.0,
                "foam to lead",
            )?,
            GenericMass::Fixed { mass_kg } => within(
                "objects.generic.mass.mass_kg",
                mass_kg,
                0.01,
                5.0,
                "the RG6's payload",
            )?,
        }
        validate_surface("objects.generic.surface", &c.objects.generic.surface)?;
        let s = &c.surfaces;
        for (name, surface) in [
            ("table", &s.table),
            ("basket", &s.basket),
            ("floor", &s.floor),
        ] {
            validate_surface(&format!("surfaces.{name}"), surface)?;
        }
        for (name, grip) in [
            ("fence", &s.fence),
            ("finger", &s.finger),
            ("gripper_body", &s.gripper_body),
            ("arm", &s.arm),
        ] {
            validate_friction(&format!("surfaces.{name}.friction"), grip.friction)?;
        }
        for (name, spring) in [("moving", &c.contact.moving), ("fixed", &c.contact.fixed)] {
            within(
                &format!("contact.{name}.natural_frequency_hz"),
                spring.natural_frequency_hz,
                1.0,
                1000.0,
                "below the step's Nyquist rate of 120 Hz is a spring the solver resolves",
            )?;
            within(
                &format!("contact.{name}.damping_ratio"),
                spring.damping_ratio,
                0.0,
                100.0,
                "undamped to overdamped",
            )?;
        }
        Ok(())
    }

    /// `placed`'s physics: its kind's with the scene's mass and friction in their place. A
    /// scene's mass replaces the whole mass and keeps where it sits (a filled object's shell,
    /// the rest as its fill).
    pub fn object(&self, placed: &PlacedObject) -> ResolvedObject {
        let objects = &self.config.objects;
        let mut resolved = match objects.of(placed.model.kind) {
            Some(physics) => ResolvedObject {
                mass_kg: physics.mass_kg,
                surface: physics.surface,
                distribution: physics.distribution,
            },
            None => ResolvedObject {
                mass_kg: match objects.generic.mass {
                    GenericMass::Density { kg_m3 } => kg_m3 * placed.model.parts_volume_m3(),
                    GenericMass::Fixed { mass_kg } => mass_kg,
                },
                surface: objects.generic.surface,
                distribution: MassDistribution::Uniform,
            },
        };
        if let Some(mass_kg) = placed.mass_kg {
            resolved.mass_kg = mass_kg;
        }
        if let Some(friction) = placed.friction {
            resolved.surface.friction = friction;
        }
        resolved
    }
}

impl Objects {
    /// A YCB kind's physics; `None` for the generic kinds.
    pub fn of(&self, kind: ObjectKind) -> Option<&ObjectPhysics> {
        match kind {
            ObjectKind::ChipsCan => Some(&self.chips_can),
            ObjectKind::MustardBottle => Some(&self.mustard_bottle),
            ObjectKind::BleachCleanser => Some(&self.bleach_cleanser),
            ObjectKind::WindexBottle => Some(&self.windex_bottle),
            ObjectKind::WoodBlock => Some(&self.wood_block),
            ObjectKind::Box | ObjectKind::Cylinder => None,
        }
    }

    pub fn of_mut(&mut self, kind: ObjectKind) -> Option<&mut ObjectPhysics> {
        match kind {
            ObjectKind::ChipsCan => Some(&mut self.chips_can),
            ObjectKind::MustardBottle => Some(&mut self.mustard_bottle),
            ObjectKind::BleachCleanser => Some(&mut self.bleach_cleanser),
            ObjectKind::WindexBottle => Some(&mut self.windex_bottle),
            ObjectKind::WoodBlock => Some(&mut self.wood_block),
            ObjectKind::Box | ObjectKind::Cylinder => None,
        }
    }
}

/// A friction coefficient's range, shared with the scenes' own.
pub fn validate_friction(field: &str, friction: f64) -> Result<(), ParamError> {
    within(field, friction, 0.0, 10.0, "ice to glued rubber")
}

fn validate_surface(field: &str, surface: &Surface) -> Result<(), ParamError> {
    validate_friction(&format!("{field}.friction"), surface.friction)?;
    within(
        &format!("{field}.rolling_m"),
        surface.rolling_m,
        0.0,
        2.0,
        "no resistance to pyUR's 1.5 m",
    )?;
    within(
        &format!("{field}.spinning_m"),
        surface.spinning_m,
        0.0,
        2.0,
        "likewise",
    )
}

fn validate_distribution(
    field: &str,
    distribution: &MassDistribution,
    mass_kg: f64,
    model: &ObjectModel,
) -> Result<(), ParamError> {
    match *distribution {
        MassDistribution::Uniform => Ok(()),
        MassDistribution::Filled {
            shell_mass_kg,
            fill_density_kg_m3,
            wall_m,
        } => {
            within(
                &format!("{field}.shell_mass_kg"),
                shell_mass_kg,
                0.0,
                mass_kg,
                "no heavier than the whole object",
            )?;
            within(
                &format!("{field}.fill_density_kg_m3"),
                fill_density_kg_m3,
                500.0,
                3000.0,
                "sand, gravel and stones, loose to packed",
            )?;
            let [hx, hy] = model.body.outline.inner_half_extents_m(0.0);
            within(
                &format!("{field}.wall_m"),
                wall_m,
                0.0,
                hx.min(hy) / 2.0,
                "a wall thinner than half the body's half width",
            )?;
            let depth = fill_depth_m(model, mass_kg - shell_mass_kg, fill_density_kg_m3, wall_m);
            if depth > model.body.height_m {
                return Err(ParamError::new(
                    field,
                    format!(
                        "{:.3} kg of stones fill {:.3} m, more than the body's {:.3} m",
                        mass_kg - shell_mass_kg,
                        depth,
                        model.body.height_m
                    ),
                ));
            }
            Ok(())
        }
        MassDistribution::CentreAt { com_height_m } => within(
            &format!("{field}.com_height_m"),
            com_height_m,
            0.0,
            model.height_m,
            "inside the object",
        ),
    }
}

/// Depth of `fill_kg` of stones at `density_kg_m3` on the bottom of `model`'s body inside a
/// `wall_m` wall, m.
pub fn fill_depth_m(model: &ObjectModel, fill_kg: f64, density_kg_m3: f64, wall_m: f64) -> f64 {
    let area = model.body.outline.inner_area_m2(wall_m);
    if fill_kg <= 0.0 || area <= 0.0 {
        return 0.0;
    }
    fill_kg / (density_kg_m3 * area)
}

impl ResolvedObject {
    /// Where the engine puts this object's mass.
    pub fn layout(&self, model: &ObjectModel) -> MassLayout {
        let total_kg = self.mass_kg;
        match self.distribution {
            MassDistribution::Uniform => MassLayout {
                total_kg,
                spread_kg: total_kg,
                lumped: None,
            },
            MassDistribution::Filled {
                shell_mass_kg,
                fill_density_kg_m3,
                wall_m,
            } => {
                let shell = shell_mass_kg.min(total_kg);
                let fill_kg = total_kg - shell;
                let depth = fill_depth_m(model, fill_kg, fill_density_kg_m3, wall_m)
                    .min(model.body.height_m);
                let lumped = (fill_kg > 0.0 && depth > 0.0).then(|| {
                    let [a, b] = model.body.outline.inner_half_extents_m(wall_m);
                    LumpedMass {
                        mass_kg: fill_kg,
                        centre_m: [0.0, 0.0, depth / 2.0],
                        principal_inertia_kg_m2: solid_inertia(
                            &model.body.outline,
                            fill_kg,
                            [a, b],
                            depth,
                        ),
                    }
                });
                MassLayout {
                    total_kg,
                    spread_kg: if lumped.is_some() { shell } else { total_kg },
                    lumped,
                }
            }
            MassDistribution::CentreAt { com_height_m } => {
                let (half, _) = model.bounds_m();
                let [lx, ly, lz] = half.map(|h| 2.0 * h);
                let box_inertia = [
                    total_kg / 12.0 * (ly * ly + lz * lz),
                    total_kg / 12.0 * (lx * lx + lz * lz),
                    total_kg / 12.0 * (lx * lx + ly * ly),
                ];
                MassLayout {
                    total_kg,
                    spread_kg: 0.0,
                    lumped: Some(LumpedMass {
                        mass_kg: total_kg,
                        centre_m: [0.0, 0.0, com_height_m],
                        principal_inertia_kg_m2: box_inertia,
                    }),
                }
            }
        }
    }
}

impl MassLayout {
    /// The centre of mass of the whole object in its frame: the parts' volume-weighted
    /// centroid for the spread share (as the engine divides it), and the lumped solid's.
    pub fn centre_of_mass_m(&self, model: &ObjectModel) -> [f64; 3] {
        let spread = parts_centroid_m(model);
        let (lumped_kg, lumped_at) = self
            .lumped
            .map_or((0.0, [0.0; 3]), |l| (l.mass_kg, l.centre_m));
        [0, 1, 2].map(|a| (self.spread_kg * spread[a] + lumped_kg * lumped_at[a]) / self.total_kg)
    }
}

/// The volume-weighted centroid of `model`'s parts (overlaps counted twice, as the engine
/// spreads mass part by part).
pub fn parts_centroid_m(model: &ObjectModel) -> [f64; 3] {
    let mut weighted = [0.0; 3];
    let mut volume = 0.0;
    for part in &model.parts {
        let (v, centre) = match part {
            Part::Cylinder {
                radius_m,
                height_m,
                base_m,
            } => (
                std::f64::consts::PI * radius_m * radius_m * height_m,
                [base_m[0], base_m[1], base_m[2] + height_m / 2.0],
            ),
            Part::Cuboid { half_m, centre_m } => {
                (8.0 * half_m[0] * half_m[1] * half_m[2], *centre_m)
            }
        };
        volume += v;
        for axis in 0..3 {
            weighted[axis] += v * centre[axis];
        }
    }
    weighted.map(|w| w / volume)
}

/// Principal inertia of a solid layer `depth_m` deep: a cylinder for a round body, a box of
/// the inner half extents for the others (a stadium's corners counted in: a few per cent).
fn solid_inertia(outline: &Outline, mass_kg: f64, half: [f64; 2], depth_m: f64) -> [f64; 3] {
    let h2 = depth_m * depth_m;
    match outline {
        Outline::Circle { .. } => {
            let r2 = half[0] * half[0];
            let across = mass_kg * (3.0 * r2 + h2) / 12.0;
            [across, across, mass_kg * r2 / 2.0]
        }
        Outline::Rect { .. } | Outline::Stadium { .. } => {
            let (a2, b2) = ((2.0 * half[0]).powi(2), (2.0 * half[1]).powi(2));
            [
                mass_kg * (b2 + h2) / 12.0,
                mass_kg * (a2 + h2) / 12.0,
                mass_kg * (a2 + b2) / 12.0,
            ]
        }
    }
}

/// Bulk density of the stones the paper filled its hollow objects with: loose dry gravel,
/// 1400–1600 kg/m³ (stone aggregate in the loose state, IS 2386-3; "stone, crushed" 1602
/// kg/m³ in the common tables); the middle of the loose range's upper half.
pub const GRAVEL_BULK_DENSITY_KG_M3: f64 = 1600.0;
/// The container's wall: a cardboard tube or a blow-moulded bottle, 1–2 mm.
pub const CONTAINER_WALL_M: f64 = 0.0015;

/// Ours: the paper's objects as it describes them, our measured surfaces.
fn physical() -> WorldConfig {
    // Cardboard, plastic and wood against rubber (the mat, the finger pads): 0.6–1.0.
    let object_surface = Surface {
        friction: 0.8,
        rolling_m: 0.0,
        spinning_m: 0.0,
    };
    let filled = |shell_mass_kg| MassDistribution::Filled {
        shell_mass_kg,
        fill_density_kg_m3: GRAVEL_BULK_DENSITY_KG_M3,
        wall_m: CONTAINER_WALL_M,
    };
    let object = |mass_kg, distribution| ObjectPhysics {
        mass_kg,
        surface: object_surface,
        distribution,
    };
    let surface = |friction, rolling_m| Surface {
        friction,
        rolling_m,
        spinning_m: 0.0,
    };
    WorldConfig {
        combine: CombineRule::ProductAndSum,
        objects: Objects {
            // The paper's filled masses (III: "from 450 g to 1000 g"); the shells at YCB's
            // published masses (Calli et al. 2015). The can's shell, 205 g, leaves 245 g of
            // stones. YCB weighed the bottles full of their contents, at or above the filled
            // masses (mustard 603 g, bleach 1131 g, Windex 1022 g): they stand as their
            // contents filled them, evenly. What the real, emptied-and-stoned bottles
            // weighed empty is not published; the sensitivity study moves it.
            chips_can: object(0.45, filled(0.205)),
            mustard_bottle: object(0.603, MassDistribution::Uniform),
            bleach_cleanser: object(1.0, MassDistribution::Uniform),
            windex_bottle: object(1.0, MassDistribution::Uniform),
            // Solid wood (YCB 036, 729 g).
            wood_block: object(0.729, MassDistribution::Uniform),
            // Wood, 700 kg/m³: within the paper's 450–1000 g at the YCB sizes.
            generic: GenericPhysics {
                mass: GenericMass::Density { kg_m3: 700.0 },
                surface: object_surface,
            },
        },
        surfaces: Surfaces {
            // Rubber: 1.0, so that an object's coefficient is its friction against it. The
            // mat's rolling lever: no measurement of YCB cans on an anti-slip mat is public;
            // a rigid cylinder sinking into soft rubber has b of a few millimetres, and 3 mm
            // stops a filled chips can (r 3.75 cm) rolling at 0.2 m/s within 4 cm
            // (d = v²·1.5·r / (2·b·g)), as a can pushed over on a rubber mat does.
            table: surface(1.0, 0.003),
            // Plastic crate and hard floor (linoleum, concrete): b ≈ 0.5 mm.
            basket: surface(0.6, 0.0005),
            floor: surface(0.8, 0.0005),
            fence: Grip { friction: 0.6 },
            finger: Grip { friction: 1.0 },
            gripper_body: Grip { friction: 1.0 },
            // Painted aluminium and the base's cast housing.
            arm: Grip { friction: 0.5 },
        },
        // Chosen by the grasp and probe sweeps (`grasp_sweep`, `probe_push`, BENCHMARKS.md):
        // at 30 Hz (rapier's default) the fingers sink up to 7 mm into the block; at 60 Hz
        // every object slips under 1.5 mm. Against fixed bodies twice that, as rapier's
        // defaults are; rapier's damping ratio, 10.
        contact: ContactSoftness {
            moving: Spring {
                natural_frequency_hz: 60.0,
                damping_ratio: 10.0,
            },
            fixed: Spring {
                natural_frequency_hz: 120.0,
                damping_ratio: 10.0,
            },
        },
    }
}

/// The paper's simulator, pyUR (GitHub `Humanoids-CTU/pyUR`, `src/ur10e_simulator/`), as
/// Bullet reads it. Every object is `other_meshes/object_default.urdf`: its loader
/// (`pyUR/src/pyUR/pyur.py`, `create_urdf`) replaces placeholders (`MASS`,
/// `LATERALFRICTION`, …) the file does not contain, so the file's own values stand: mass 0.1
/// kg, lateral friction 5, rolling and spinning friction 1, the inertial origin at the
/// mesh's origin. The fingers and the table are `UR10e_meshes/ur10e_rg6.urdf`'s
/// `left_inner_finger`/`right_inner_finger` (5, 0.1, 0.1) and `table1` (1, 0.1, 0.1); the
/// crate, the gripper's body and the arm have no `<contact>`, so Bullet's defaults
/// (`btCollisionObject.cpp`: friction 0.5, rolling and spinning 0). Not reproduced: the
/// fingers' rolling and spinning friction (5.5 m against an object, held in rapier by motors
/// that shook light objects out of the grasp; held by friction 10 at the method's 40 N, the
/// objects pivot no more without it), and the objects' against each other and the arm.
fn pyur() -> WorldConfig {
    let template = Surface {
        friction: 5.0,
        rolling_m: 1.0,
        spinning_m: 1.0,
    };
    // The mesh origin's height above the mesh's lowest vertex, in `other_meshes/ycb/*.obj`.
    let object = |com_height_m| ObjectPhysics {
        mass_kg: 0.1,
        surface: template,
        distribution: MassDistribution::CentreAt { com_height_m },
    };
    let bullet_default = Surface {
        friction: 0.5,
        rolling_m: 0.0,
        spinning_m: 0.0,
    };
    let bullet_default_grip = Grip { friction: 0.5 };
    WorldConfig {
        combine: CombineRule::Bullet { max: 10.0 },
        objects: Objects {
            chips_can: object(0.1676),
            mustard_bottle: object(0.1227),
            bleach_cleanser: object(0.1553),
            windex_bottle: object(0.1710),
            wood_block: object(0.1221),
            generic: GenericPhysics {
                mass: GenericMass::Fixed { mass_kg: 0.1 },
                surface: template,
            },
        },
        surfaces: Surfaces {
            table: Surface {
                friction: 1.0,
                rolling_m: 0.1,
                spinning_m: 0.1,
            },
            basket: bullet_default,
            floor: bullet_default,
            fence: bullet_default_grip,
            finger: Grip { friction: 5.0 },
            gripper_body: bullet_default_grip,
            arm: bullet_default_grip,
        },
        contact: ContactSoftness {
            // Bullet's contact against the table: the template's stiffness 10⁴ N/m and
            // damping 100 N·s/m in series with `table1`'s 10⁶ and 1000 (Bullet: stiffness
            // 1/(1/k0 + 1/k1), damping d0 + d1): 9901 N/m and 1100 N·s/m, at the object's
            // 0.1 kg a spring of 50.1 Hz damped 17.5 times critically.
            fixed: Spring {
                natural_frequency_hz: 50.1,
                damping_ratio: 17.5,
            },
            // Between fingers and objects pyUR's values (909 N/m) would let our force-driven
            // fingers sink 4 cm into an object at the method's 40 N: pyUR's gripper is
            // position-controlled and stops on stall, ours squeezes with a force. Ours.
            moving: Spring {
                natural_frequency_hz: 60.0,
                damping_ratio: 10.0,
            },
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn placed(kind: ObjectKind) -> PlacedObject {
        PlacedObject::at(ObjectModel::ycb(kind).unwrap(), 0.0, 0.6, 0.0)
    }

    #[test]
    fn the_presets_are_valid_and_read_back_from_their_own_toml() {
        for name in WORLD_NAMES {
            let world = World::named(name).unwrap();
            assert_eq!(world.validate(), Ok(()), "{name}");
            let again = World::from_toml(&format!("preset = \"{name}\"\n"), name).unwrap();
            assert_eq!(again, world);
            let whole = World::from_toml(&world.to_toml(), name).unwrap();
            assert_eq!(whole.config, world.config, "{name}");
        }
        assert_ne!(
            World::physical().parameters_hash(),
            World::named("pyur").unwrap().parameters_hash()
        );
    }

    #[test]
    fn a_world_file_overrides_and_bad_values_are_named() {
        let text = "preset = \"pyur\"\nname = \"heavy\"\n[objects.chips_can]\nmass_kg = 0.45\n";
        let world = World::from_toml(text, "ignored").unwrap();
        assert_eq!(world.name, "heavy");
        assert_eq!(world.config.objects.chips_can.mass_kg, 0.45);
        assert_eq!(world.config.objects.chips_can.surface.friction, 5.0);
        let cases = [
            (
                "[objects.chips_can]\nmass_kg = 0.0\n",
                "objects.chips_can.mass_kg",
            ),
            (
                "[objects.chips_can]\nmass = 1.0\n",
                "objects.chips_can.mass",
            ),
            (
                "[surfaces.table]\nfriction = -1.0\n",
                "surfaces.table.friction",
            ),
            (
                "[contact.fixed]\nnatural_frequency_hz = nan\n",
                "contact.fixed.natural_frequency_hz",
            ),
            ("preset = \"bullet\"\n", "preset"),
            ("preset = 3\n", "preset"),
            (
                "[objects.chips_can.distribution]\nkind = \"filled\"\nshell_mass_kg = 0.5\nfill_density_kg_m3 = 1600.0\nwall_m = 0.001\n",
                "objects.chips_can.distribution.shell_mass_kg",
            ),
            (
                "[objects.chips_can]\nmass_kg = 4.0\n",
                "objects.chips_can.distribution",
            ),
        ];
        for (text, field) in cases {
            let error = World::from_toml(text, "test").unwrap_err();
            assert_eq!(error.field, field, "{text:?} gave {error}");
        }
    }

    #[test]
    fn the_fill_puts_the_centre_of_mass_where_the_formula_says() {
        let world = World::physical();
        let can = placed(ObjectKind::ChipsCan);
        let model = &can.model;
        let layout = world.object(&can).layout(model);
        // The shell (205 g, its centroid at mid-height 12.5 cm) and 245 g of gravel at
        // 1600 kg/m³ in the can's 37.5 mm radius less a 1.5 mm wall: a layer 3.75 cm deep.
        let area = std::f64::consts::PI * 0.036 * 0.036;
        let depth = 0.245 / (1600.0 * area);
        let expected = (0.205 * 0.125 + 0.245 * depth / 2.0) / 0.45;
        let com = layout.centre_of_mass_m(model);
        assert!((com[2] - expected).abs() < 1e-12, "{com:?} vs {expected}");
        assert!((0.065..0.070).contains(&com[2]), "{com:?}");
        assert_eq!(layout.spread_kg, 0.205);
        assert!((layout.lumped.unwrap().mass_kg - 0.245).abs() < 1e-12);
        // Uniform objects have their parts' centroid.
        let block = placed(ObjectKind::WoodBlock);
        let com = world
            .object(&block)
            .layout(&block.model)
            .centre_of_mass_m(&block.model);
        assert!((com[2] - 0.10).abs() < 1e-12);
        // A scene's mass replaces the fill's share; below the shell, it is all shell.
        let light = PlacedObject {
            mass_kg: Some(0.1),
            ..can.clone()
        };
        let layout = world.object(&light).layout(model);
        assert_eq!((layout.spread_kg, layout.lumped), (0.1, None));
    }

    #[test]
    fn pyur_puts_the_centre_of_mass_at_the_mesh_origin_with_the_box_inertia() {
        let world = World::named("pyur").unwrap();
        let can = placed(ObjectKind::ChipsCan);
        let layout = world.object(&can).layout(&can.model);
        assert_eq!(layout.spread_kg, 0.0);
        let lumped = layout.lumped.unwrap();
        assert_eq!(lumped.mass_kg, 0.1);
        assert_eq!(lumped.centre_m, [0.0, 0.0, 0.1676]);
        let expected = 0.1 / 12.0 * (0.075 * 0.075 + 0.25 * 0.25);
        assert!((lumped.principal_inertia_kg_m2[0] - expected).abs() < 1e-12);
    }

    #[test]
    fn bullet_combines_pyur_surfaces_as_btmanifoldresult_does() {
        let world = World::named("pyur").unwrap();
        let c = &world.config;
        let can = c.objects.chips_can.surface;
        let on_table = c.combine.on_floor(&can, &c.surfaces.table);
        assert_eq!(on_table.friction, 5.0);
        assert_eq!(on_table.rolling_m, 1.0 * 1.0 + 0.1 * 5.0);
        assert_eq!(on_table.spinning_m, 1.5);
        let in_fingers = c.combine.friction(can.friction, c.surfaces.finger.friction);
        assert_eq!(in_fingers, 10.0, "25, at Bullet's ceiling");
        let physical = World::physical();
        let p = &physical.config;
        let on_mat = p
            .combine
            .on_floor(&p.objects.chips_can.surface, &p.surfaces.table);
        assert_eq!((on_mat.friction, on_mat.rolling_m), (0.8, 0.003));
    }
}

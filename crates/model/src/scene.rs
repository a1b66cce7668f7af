//! Scene files (TOML, the README's "Scene files"): parsing and validation.
//!
//! A scene is an immutable input: what stands on the table and how noisy the sensors are.
//! Every rejection names the field it is about, in one line.

use std::f64::consts::PI;

use nalgebra::{Point2, Rotation2, Vector2, Vector3};
use serde::Deserialize;

use crate::Pose;
use crate::geometry::{BASE_RADIUS_M, Cell};
use crate::objects::{Footprint, ObjectKind, ObjectModel, Part};
use crate::params::short;

/// Horizontal reach of the method's grasps from the base axis: nearer than this the base and
/// the arm's own links are in the way; farther, the lateral grasp at object height runs out of
/// arm (UR10e reach 1.3 m to the flange, less the 0.195 m tool).
pub const MIN_REACH_M: f64 = 0.25;
pub const MAX_REACH_M: f64 = 1.1;
/// The longest run a scene may ask for: a day of the lab's robot; longer is a typo.
pub const MAX_TIME_LIMIT_S: f64 = 86_400.0;
/// The shortest: a second, less than any motion of the method takes.
pub const MIN_TIME_LIMIT_S: f64 = 1.0;
/// An object's smallest size across or up: the table map's 1 cm cell, and less than the
/// RG6's fingertip can hold.
pub const MIN_OBJECT_SIZE_M: f64 = 0.01;
/// An object's largest height: taller than the arm reaches from its base is no tabletop
/// object.
pub const MAX_OBJECT_HEIGHT_M: f64 = MAX_REACH_M;
/// An object's largest mass: the UR10e's rated payload (datasheet, 12.5 kg).
pub const MAX_OBJECT_MASS_KG: f64 = 12.5;

#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{field}: {message}")]
pub struct SceneError {
    pub field: String,
    pub message: String,
}

impl SceneError {
    fn new(field: impl Into<String>, message: impl Into<String>) -> Self {
        SceneError {
            field: field.into(),
            message: message.into(),
        }
    }
}

/// Sensor noise and faults. Every fault is off by default.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct SensorSettings {
    /// Amplitude of uniform noise on each pad value (pyUR: U(−1, 1)).
    pub skin_noise: f64,
    /// Probability that one pad reading is lost (the paper's temporal false negatives).
    pub skin_dropout: f64,
    /// Probability that one pad reading is a spurious rise above the touch threshold with
    /// nothing touching (a pressure spike in the air cushion).
    pub skin_false_positive: f64,
    /// Standard deviation of each wrist force component, N (a UR5 measurement: 3.6 N).
    pub ft_noise_n: f64,
    /// The wrist's bias drifts as a random walk: standard deviation of each force component's
    /// drift after one second, N/√s (a warming sensor; UR's manual tells to re-zero it).
    pub ft_drift_n_per_sqrt_s: f64,
    /// Force readings clip at the sensor's range (the UR10e datasheet: 100 N per axis).
    pub ft_saturates: bool,
}

impl SensorSettings {
    /// Our lab's sensors: the noise measured on a UR and pyUR's skin noise, no faults.
    pub const LAB: SensorSettings = SensorSettings {
        skin_noise: 1.0,
        skin_dropout: 0.0,
        skin_false_positive: 0.0,
        ft_noise_n: 3.6,
        ft_drift_n_per_sqrt_s: 0.0,
        ft_saturates: false,
    };
    /// The paper's simulator (PyBullet): a noise-free wrist sensor, pyUR's skin noise.
    pub const PAPER: SensorSettings = SensorSettings {
        ft_noise_n: 0.0,
        ..SensorSettings::LAB
    };

    /// The lab's sensors with the wrist's noise doubled (7.2 N): a worse sensor, or a
    /// vibrating cell; the robustness check of issue 10.
    pub const NOISY_FT: SensorSettings = SensorSettings {
        ft_noise_n: 7.2,
        ..SensorSettings::LAB
    };
    /// The lab's sensors losing one skin reading in ten.
    pub const SKIN_DROPOUT: SensorSettings = SensorSettings {
        skin_dropout: 0.1,
        ..SensorSettings::LAB
    };

    /// The named presets, in the order help texts list them.
    pub const PRESET_NAMES: [&str; 4] = ["lab", "paper", "noisy-ft", "skin-dropout"];

    pub fn preset(name: &str) -> Option<SensorSettings> {
        match name {
            "lab" => Some(SensorSettings::LAB),
            "paper" => Some(SensorSettings::PAPER),
            "noisy-ft" => Some(SensorSettings::NOISY_FT),
            "skin-dropout" => Some(SensorSettings::SKIN_DROPOUT),
            _ => None,
        }
    }
}

impl Default for SensorSettings {
    fn default() -> Self {
        SensorSettings::LAB
    }
}

/// One object as placed.
#[derive(Debug, Clone, PartialEq)]
pub struct PlacedObject {
    pub model: ObjectModel,
    pub x_m: f64,
    pub y_m: f64,
    pub yaw_rad: f64,
    /// The scene's own mass and friction (against rubber) for this object, in place of the
    /// world's for its kind (`crate::world::World::object`).
    pub mass_kg: Option<f64>,
    pub friction: Option<f64>,
    /// On its side, its long axis (the standing object's height) along `yaw_rad`, resting on
    /// the face it stands beside (a bottle's flat side, a box's side, a cylinder's curve).
    pub lying: bool,
}

impl PlacedObject {
    /// `model` standing at (`x_m`, `y_m`) turned by `yaw_rad`, with the world's physics.
    pub fn at(model: ObjectModel, x_m: f64, y_m: f64, yaw_rad: f64) -> PlacedObject {
        PlacedObject {
            model,
            x_m,
            y_m,
            yaw_rad,
            mass_kg: None,
            friction: None,
            lying: false,
        }
    }

    /// The same, lying.
    pub fn lying(self) -> PlacedObject {
        PlacedObject {
            lying: true,
            ..self
        }
    }

    pub fn centre(&self) -> Point2<f64> {
        Point2::new(self.x_m, self.y_m)
    }

    /// What it covers of the table, in its frame turned by `yaw_rad`: lying, its height along
    /// x and across it what was its footprint's x extent.
    pub fn footprint(&self) -> Footprint {
        if !self.lying {
            return self.model.footprint;
        }
        let across_m = match self.model.footprint {
            Footprint::Circle { radius_m } => radius_m,
            Footprint::Rect { half_x_m, .. } => half_x_m,
        };
        Footprint::Rect {
            half_x_m: self.model.height_m / 2.0,
            half_y_m: across_m,
        }
    }

    /// Where a simulator puts the object's frame at the start (its base's centre, z up the
    /// standing object): half a millimetre over the table, so that it settles onto it.
    pub fn start_pose(&self) -> Pose {
        const OVER_TABLE_M: f64 = 0.0005;
        if !self.lying {
            return Pose::new(
                Vector3::new(self.x_m, self.y_m, OVER_TABLE_M),
                Vector3::z() * self.yaw_rad,
            );
        }
        // Its height along the yaw, resting on its -y side (a spray bottle's trigger, on +y,
        // clear of the table): turned about x (z to -y, -y to -z), a quarter turn about z (-y to
        // x), then the yaw.
        let turn = |axis: Vector3<f64>, angle: f64| {
            nalgebra::UnitQuaternion::from_axis_angle(&nalgebra::Unit::new_normalize(axis), angle)
        };
        let rotation = turn(Vector3::z(), self.yaw_rad)
            * turn(Vector3::z(), std::f64::consts::FRAC_PI_2)
            * turn(Vector3::x(), std::f64::consts::FRAC_PI_2);
        let along = Vector3::new(self.yaw_rad.cos(), self.yaw_rad.sin(), 0.0);
        let base = Vector3::new(
            self.x_m,
            self.y_m,
            self.lying_rest_height_m() + OVER_TABLE_M,
        ) - along * (self.model.height_m / 2.0);
        Pose::from_parts(nalgebra::Translation3::from(base), rotation)
    }

    /// Lying on its -y side, the height of its frame's origin (the standing object's base
    /// centre) over the table: how far its parts reach along -y.
    pub fn lying_rest_height_m(&self) -> f64 {
        self.model
            .parts
            .iter()
            .map(|part| match *part {
                Part::Cylinder {
                    radius_m, base_m, ..
                } => radius_m - base_m[1],
                Part::Cuboid { half_m, centre_m } => half_m[1] - centre_m[1],
            })
            .fold(0.0, f64::max)
    }
}

#[derive(Debug, Clone, PartialEq)]
pub struct Scene {
    pub seed: u64,
    pub time_limit_s: f64,
    pub objects: Vec<PlacedObject>,
    pub sensors: SensorSettings,
}

impl Default for Scene {
    /// The default scene: one chips can at (0, 0.6).
    fn default() -> Self {
        Scene {
            seed: 0,
            time_limit_s: 600.0,
            objects: vec![PlacedObject::at(
                ObjectModel::ycb(ObjectKind::ChipsCan).expect("a YCB kind"),
                0.0,
                0.6,
                0.0,
            )],
            sensors: SensorSettings::default(),
        }
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct SceneFile {
    seed: Option<u64>,
    time_limit_s: Option<f64>,
    #[serde(default)]
    object: Vec<ObjectEntry>,
    sensors: Option<SensorsEntry>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ObjectEntry {
    kind: String,
    x: f64,
    y: f64,
    yaw_deg: Option<f64>,
    /// Exact, for files written by the program (`Scene::to_toml`): degrees cannot say every
    /// angle in radians.
    yaw_rad: Option<f64>,
    size: Option<[f64; 3]>,
    radius: Option<f64>,
    height: Option<f64>,
    mass_kg: Option<f64>,
    friction: Option<f64>,
    lying: Option<bool>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct SensorsEntry {
    preset: Option<String>,
    skin_noise: Option<f64>,
    skin_dropout: Option<f64>,
    skin_false_positive: Option<f64>,
    ft_noise_n: Option<f64>,
    ft_drift_n_per_sqrt_s: Option<f64>,
    ft_saturates: Option<bool>,
}

impl SensorsEntry {
    /// The preset's settings with the fields the file gives in their place.
    fn settings(&self) -> Result<SensorSettings, SceneError> {
        let base = match &self.preset {
            None => SensorSettings::LAB,
            Some(name) => SensorSettings::preset(name).ok_or_else(|| {
                SceneError::new(
                    "sensors.preset",
                    format!(
                        "unknown preset {name:?}; known: {}",
                        SensorSettings::PRESET_NAMES.join(", ")
                    ),
                )
            })?,
        };
        let value = |field: &str, given: Option<f64>, default: f64| {
            non_negative(&format!("sensors.{field}"), given.unwrap_or(default))
        };
        Ok(SensorSettings {
            skin_noise: value("skin_noise", self.skin_noise, base.skin_noise)?,
            skin_dropout: probability(
                "sensors.skin_dropout",
                self.skin_dropout.unwrap_or(base.skin_dropout),
            )?,
            skin_false_positive: probability(
                "sensors.skin_false_positive",
                self.skin_false_positive.unwrap_or(base.skin_false_positive),
            )?,
            ft_noise_n: value("ft_noise_n", self.ft_noise_n, base.ft_noise_n)?,
            ft_drift_n_per_sqrt_s: value(
                "ft_drift_n_per_sqrt_s",
                self.ft_drift_n_per_sqrt_s,
                base.ft_drift_n_per_sqrt_s,
            )?,
            ft_saturates: self.ft_saturates.unwrap_or(base.ft_saturates),
        })
    }
}

fn probability(field: &str, value: f64) -> Result<f64, SceneError> {
    if non_negative(field, value)? < 1.0 {
        Ok(value)
    } else {
        Err(SceneError::new(field, "must be a probability below 1"))
    }
}

fn finite(field: &str, value: f64) -> Result<f64, SceneError> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(SceneError::new(field, "must be a finite number"))
    }
}

fn positive(field: &str, value: f64) -> Result<f64, SceneError> {
    if finite(field, value)? > 0.0 {
        Ok(value)
    } else {
        Err(SceneError::new(field, "must be positive"))
    }
}

fn bounded(field: &str, value: f64, low: f64, high: f64, why: &str) -> Result<f64, SceneError> {
    crate::params::within(field, finite(field, value)?, low, high, why)
        .map(|()| value)
        .map_err(|e| SceneError::new(e.field, e.problem))
}

fn size(field: &str, value: f64, high: f64, why: &str) -> Result<f64, SceneError> {
    bounded(field, value, MIN_OBJECT_SIZE_M, high, why)
}

fn non_negative(field: &str, value: f64) -> Result<f64, SceneError> {
    if finite(field, value)? >= 0.0 {
        Ok(value)
    } else {
        Err(SceneError::new(field, "must not be negative"))
    }
}

impl Scene {
    /// Parses a scene file's text and validates it against the workcell's `cell`.
    pub fn from_toml(text: &str, cell: &Cell) -> Result<Scene, SceneError> {
        let file = parse_file(text)?;
        let time_limit_s = bounded(
            "time_limit_s",
            file.time_limit_s.unwrap_or(600.0),
            MIN_TIME_LIMIT_S,
            MAX_TIME_LIMIT_S,
            "a second to a day",
        )?;
        let sensors = match &file.sensors {
            None => SensorSettings::default(),
            Some(entry) => entry.settings()?,
        };
        let objects = file
            .object
            .iter()
            .enumerate()
            .map(|(i, entry)| placed_object(i, entry))
            .collect::<Result<Vec<_>, _>>()?;
        let scene = Scene {
            seed: file.seed.unwrap_or(0),
            time_limit_s,
            objects,
            sensors,
        };
        scene.validate_placement(cell)?;
        Ok(scene)
    }

    /// Objects on the table, within reach, clear of the base and of each other, and no more
    /// than the table can hold.
    pub fn validate_placement(&self, cell: &Cell) -> Result<(), SceneError> {
        let table = cell.table;
        let size = table.size();
        let capacity = (size.x * size.y / (MIN_OBJECT_SIZE_M * MIN_OBJECT_SIZE_M)) as usize;
        if self.objects.len() > capacity {
            return Err(SceneError::new(
                "object",
                format!(
                    "{} objects; the table holds {capacity} at most ({MIN_OBJECT_SIZE_M} m across each)",
                    self.objects.len()
                ),
            ));
        }
        for (i, object) in self.objects.iter().enumerate() {
            let field = format!("object[{i}]");
            let corners = footprint_outline(object);
            if let Some(off) = table.off_table(&corners) {
                let (kind, x, y) = (object.model.kind.name(), object.x_m, object.y_m);
                let at = format!("{kind} at ({}, {}) {off}", short(x), short(y));
                return Err(SceneError::new(field, at));
            }
            let reach = object.x_m.hypot(object.y_m);
            if !(MIN_REACH_M..=MAX_REACH_M).contains(&reach) {
                return Err(SceneError::new(
                    field,
                    format!(
                        "centre {} m from the robot base is out of reach (must be {MIN_REACH_M}..{MAX_REACH_M} m)",
                        short(reach)
                    ),
                ));
            }
            if reach - object.footprint().radius_m() < BASE_RADIUS_M {
                return Err(SceneError::new(field, "overlaps the robot base"));
            }
        }
        if let Some((later, earlier)) = first_overlap(&self.objects) {
            return Err(SceneError::new(
                format!("object[{later}]"),
                format!("overlaps object[{earlier}]"),
            ));
        }
        Ok(())
    }
}

fn placed_object(i: usize, entry: &ObjectEntry) -> Result<PlacedObject, SceneError> {
    let field = |name: &str| format!("object[{i}].{name}");
    let kind = ObjectKind::from_name(&entry.kind).ok_or_else(|| {
        let known: Vec<&str> = ObjectKind::ALL.iter().map(|k| k.name()).collect();
        SceneError::new(
            field("kind"),
            format!(
                "unknown kind `{}`, expected one of {}",
                entry.kind,
                known.join(", ")
            ),
        )
    })?;
    let x_m = finite(&field("x"), entry.x)?;
    let y_m = finite(&field("y"), entry.y)?;
    let yaw_rad = match (entry.yaw_deg, entry.yaw_rad) {
        (Some(_), Some(_)) => {
            return Err(SceneError::new(
                field("yaw_rad"),
                "give yaw_deg or yaw_rad, not both",
            ));
        }
        (_, Some(rad)) => finite(&field("yaw_rad"), rad)?,
        (deg, None) => finite(&field("yaw_deg"), deg.unwrap_or(0.0))? * PI / 180.0,
    };
    let only_for = |name: &str, present: bool, kinds: &str| {
        if present {
            Err(SceneError::new(field(name), format!("is only for {kinds}")))
        } else {
            Ok(())
        }
    };
    let model = match kind {
        ObjectKind::Box => {
            only_for("radius", entry.radius.is_some(), "cylinder")?;
            only_for("height", entry.height.is_some(), "cylinder")?;
            let size = entry
                .size
                .ok_or_else(|| SceneError::new(field("size"), "is required for a box"))?;
            for (axis, v) in size.iter().enumerate() {
                let (high, why) = if axis == 2 {
                    (MAX_OBJECT_HEIGHT_M, "the arm's reach")
                } else {
                    (MAX_REACH_M * 2.0, "the arm's reach across")
                };
                self::size(&format!("{}[{axis}]", field("size")), *v, high, why)?;
            }
            ObjectModel::cuboid(size)
        }
        ObjectKind::Cylinder => {
            only_for("size", entry.size.is_some(), "box")?;
            let radius = entry
                .radius
                .ok_or_else(|| SceneError::new(field("radius"), "is required for a cylinder"))?;
            let height = entry
                .height
                .ok_or_else(|| SceneError::new(field("height"), "is required for a cylinder"))?;
            let radius = size(&field("radius"), radius, MAX_REACH_M, "the arm's reach")?;
            let height = size(
                &field("height"),
                height,
                MAX_OBJECT_HEIGHT_M,
                "the arm's reach",
            )?;
            ObjectModel::cylinder(radius, height)
        }
        ycb => {
            only_for("size", entry.size.is_some(), "box")?;
            only_for("radius", entry.radius.is_some(), "cylinder")?;
            only_for("height", entry.height.is_some(), "cylinder")?;
            ObjectModel::ycb(ycb).expect("a YCB kind")
        }
    };
    let mass_kg = entry
        .mass_kg
        .map(|mass| {
            let mass = positive(&field("mass_kg"), mass)?;
            let why = "the UR10e's payload";
            bounded(&field("mass_kg"), mass, 0.0, MAX_OBJECT_MASS_KG, why)
        })
        .transpose()?;
    let friction = entry
        .friction
        .map(|friction| {
            let friction = positive(&field("friction"), friction)?;
            crate::world::validate_friction(&field("friction"), friction)
                .map(|()| friction)
                .map_err(|e| SceneError::new(e.field, e.problem))
        })
        .transpose()?;
    Ok(PlacedObject {
        model,
        x_m,
        y_m,
        yaw_rad,
        mass_kg,
        friction,
        lying: entry.lying.unwrap_or(false),
    })
}

impl Scene {
    /// The scene as a scene file that [`Scene::from_toml`] reads back to this very scene, bit
    /// for bit (recordings carry it, so a recorded run can be run again).
    pub fn to_toml(&self) -> String {
        let s = &self.sensors;
        let mut text = format!(
            "seed = {}\ntime_limit_s = {:?}\n\n[sensors]\nskin_noise = {:?}\nskin_dropout = {:?}\n\
             skin_false_positive = {:?}\nft_noise_n = {:?}\nft_drift_n_per_sqrt_s = {:?}\n\
             ft_saturates = {}\n",
            self.seed,
            self.time_limit_s,
            s.skin_noise,
            s.skin_dropout,
            s.skin_false_positive,
            s.ft_noise_n,
            s.ft_drift_n_per_sqrt_s,
            s.ft_saturates
        );
        for object in &self.objects {
            text.push_str(&object_entry(object));
        }
        text
    }
}

fn object_entry(object: &PlacedObject) -> String {
    let model = &object.model;
    let shape = match (model.kind, model.footprint) {
        (ObjectKind::Box, Footprint::Rect { half_x_m, half_y_m }) => format!(
            "size = [{:?}, {:?}, {:?}]\n",
            2.0 * half_x_m,
            2.0 * half_y_m,
            model.height_m
        ),
        (ObjectKind::Cylinder, Footprint::Circle { radius_m }) => {
            format!("radius = {radius_m:?}\nheight = {:?}\n", model.height_m)
        }
        _ => String::new(),
    };
    let mut overrides: String = [("mass_kg", object.mass_kg), ("friction", object.friction)]
        .iter()
        .filter_map(|(key, value)| value.map(|v| format!("{key} = {v:?}\n")))
        .collect();
    if object.lying {
        overrides.push_str("lying = true\n");
    }
    format!(
        "\n[[object]]\nkind = \"{}\"\nx = {:?}\ny = {:?}\nyaw_rad = {:?}\n{shape}{overrides}",
        model.kind.name(),
        object.x_m,
        object.y_m,
        object.yaw_rad,
    )
}

/// The footprint as table-plane points to test against the table: the corners of a rectangle,
/// or 16 points around a circle.
fn footprint_outline(object: &PlacedObject) -> Vec<Point2<f64>> {
    let rotation = Rotation2::new(object.yaw_rad);
    let local: Vec<Vector2<f64>> = match object.footprint() {
        Footprint::Circle { radius_m } => (0..16)
            .map(|k| {
                let a = 2.0 * PI * k as f64 / 16.0;
                Vector2::new(a.cos(), a.sin()) * radius_m
            })
            .collect(),
        Footprint::Rect { half_x_m, half_y_m } => {
            [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)]
                .iter()
                .map(|(sx, sy)| Vector2::new(sx * half_x_m, sy * half_y_m))
                .collect()
        }
    };
    local
        .into_iter()
        .map(|v| object.centre() + rotation * v)
        .collect()
}

/// The first pair of overlapping footprints (the later object's index first), swept along x
/// over their bounding circles: only objects whose x ranges meet are tested, so a table of
/// objects clear of each other takes O(n log n).
fn first_overlap(objects: &[PlacedObject]) -> Option<(usize, usize)> {
    let low = |i: usize| objects[i].x_m - objects[i].footprint().radius_m();
    let high = |i: usize| objects[i].x_m + objects[i].footprint().radius_m();
    let mut order: Vec<usize> = (0..objects.len()).collect();
    order.sort_by(|&a, &b| low(a).total_cmp(&low(b)).then(a.cmp(&b)));
    let mut open: Vec<usize> = Vec::new();
    for i in order {
        open.retain(|&j| high(j) >= low(i));
        if let Some(&j) = open
            .iter()
            .find(|&&j| footprints_overlap(&objects[i], &objects[j]))
        {
            return Some((i.max(j), i.min(j)));
        }
        open.push(i);
    }
    None
}

/// Separating-axis test on the footprints (a circle is tested as its outline polygon, which
/// lies inside it, plus its radius along each axis).
fn footprints_overlap(a: &PlacedObject, b: &PlacedObject) -> bool {
    if let (Footprint::Circle { radius_m: ra }, Footprint::Circle { radius_m: rb }) =
        (a.footprint(), b.footprint())
    {
        return (a.centre() - b.centre()).norm() < ra + rb;
    }
    let axes = |o: &PlacedObject| -> Vec<Vector2<f64>> {
        let r = Rotation2::new(o.yaw_rad);
        vec![r * Vector2::x(), r * Vector2::y()]
    };
    let mut candidate_axes = axes(a);
    candidate_axes.extend(axes(b));
    candidate_axes.push(
        (b.centre() - a.centre())
            .try_normalize(1e-12)
            .unwrap_or(Vector2::x()),
    );
    let extent = |o: &PlacedObject, axis: &Vector2<f64>| -> (f64, f64) {
        let centre = o.centre().coords.dot(axis);
        let half = match o.footprint() {
            Footprint::Circle { radius_m } => radius_m,
            Footprint::Rect { half_x_m, half_y_m } => {
                let r = Rotation2::new(o.yaw_rad);
                half_x_m * (r * Vector2::x()).dot(axis).abs()
                    + half_y_m * (r * Vector2::y()).dot(axis).abs()
            }
        };
        (centre - half, centre + half)
    };
    candidate_axes.iter().all(|axis| {
        let (a_lo, a_hi) = extent(a, axis);
        let (b_lo, b_hi) = extent(b, axis);
        a_hi > b_lo && b_hi > a_lo
    })
}

/// A TOML or schema error as one line: line number and the parser's own message, which names
/// the field.
/// The file's tables, a syntax error named by its line and a wrong value by its field too.
fn parse_file(text: &str) -> Result<SceneFile, SceneError> {
    let deserializer =
        toml::de::Deserializer::parse(text).map_err(|e| toml_error(text, &e, None))?;
    serde_path_to_error::deserialize(deserializer).map_err(|e| {
        let path = e.path().to_string();
        toml_error(text, e.inner(), Some(path).filter(|p| p != "."))
    })
}

fn toml_error(text: &str, error: &toml::de::Error, field: Option<String>) -> SceneError {
    let line = error
        .span()
        .map(|span| crate::params::line_of(text, span.start));
    let message = error.message().replace('\n', " ");
    let message = message.trim().to_string();
    match (field, line) {
        (Some(field), Some(line)) => SceneError::new(field, format!("{message} (line {line})")),
        (Some(field), None) => SceneError::new(field, message),
        (None, Some(line)) => SceneError::new(format!("line {line}"), message),
        (None, None) => SceneError::new("scene", message),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_scene_written_as_toml_reads_back_bit_for_bit() {
        let cell = Cell::default();
        let text = "seed = 7\ntime_limit_s = 900.5\n[sensors]\nskin_dropout = 0.1\nft_noise_n = 7.2\n\
            [[object]]\nkind = \"bleach_cleanser\"\nx = 0.1\ny = 0.6\nyaw_deg = 0.0\n\
            [[object]]\nkind = \"box\"\nx = -0.2\ny = 0.8\nsize = [0.05, 0.07, 0.2]\nfriction = 0.7\n\
            [[object]]\nkind = \"cylinder\"\nx = 0.25\ny = 0.9\nradius = 0.04\nheight = 0.19\nmass_kg = 0.5\n\
            [[object]]\nkind = \"chips_can\"\nx = -0.2\ny = 0.35\nyaw_deg = 10.0\nlying = true\n";
        let mut scene = Scene::from_toml(text, &cell).expect("a valid scene");
        assert!(scene.objects[3].lying && !scene.objects[2].lying);
        for k in 0..2000 {
            scene.objects[0].yaw_rad = -PI + k as f64 * 0.003_141_7;
            let again = Scene::from_toml(&scene.to_toml(), &cell).expect("its own file");
            assert_eq!(again, scene, "{}", scene.to_toml());
        }
        let both =
            "[[object]]\nkind = \"chips_can\"\nx = 0.0\ny = 0.6\nyaw_deg = 1.0\nyaw_rad = 0.1\n";
        assert_eq!(error_of(both).field, "object[0].yaw_rad");
    }

    #[test]
    fn a_lying_object_covers_its_length_along_its_yaw() {
        let can = |x: f64, yaw_deg: f64, lying: bool| {
            format!(
                "[[object]]\nkind = \"chips_can\"\nx = {x}\ny = 0.6\nyaw_deg = {yaw_deg}\nlying = {lying}\n"
            )
        };
        // 25 cm long along x: at x = 0.33 it reaches past the table's edge at 0.4275; standing,
        // or lying across x, it does not.
        assert_eq!(error_of(&can(0.33, 0.0, true)).field, "object[0]");
        for (yaw_deg, lying) in [(0.0, false), (90.0, true)] {
            Scene::from_toml(&can(0.33, yaw_deg, lying), &Cell::default()).unwrap();
        }
        // Two cans 20 cm apart along x: standing they are clear, lying end to end they overlap.
        let pair = |lying| format!("{}{}", can(-0.1, 0.0, lying), can(0.1, 0.0, lying));
        Scene::from_toml(&pair(false), &Cell::default()).unwrap();
        assert_eq!(error_of(&pair(true)).message, "overlaps object[0]");
        assert_eq!(
            error_of("[[object]]\nkind = \"chips_can\"\nx = 0.0\ny = 0.6\nlying = 1\n").field,
            "object[0].lying"
        );
    }

    fn error_of(text: &str) -> SceneError {
        Scene::from_toml(text, &Cell::default()).expect_err("the scene must be rejected")
    }

    #[test]
    fn a_full_scene_parses() {
        let scene = Scene::from_toml(
            r#"
seed = 7
time_limit_s = 120.0
[[object]]
kind = "chips_can"
x = 0.0
y = 0.6
[[object]]
kind = "box"
x = 0.25
y = 0.75
yaw_deg = 45.0
size = [0.05, 0.08, 0.2]
mass_kg = 0.5
[[object]]
kind = "cylinder"
x = -0.2
y = 0.55
radius = 0.04
height = 0.22
[sensors]
skin_dropout = 0.05
ft_noise_n = 1.0
"#,
            &Cell::default(),
        )
        .unwrap();
        assert_eq!(scene.seed, 7);
        assert_eq!(scene.objects.len(), 3);
        assert_eq!(scene.objects[1].mass_kg, Some(0.5));
        assert_eq!(scene.objects[0].mass_kg, None);
        assert!((scene.objects[1].yaw_rad - PI / 4.0).abs() < 1e-12);
        assert_eq!(scene.sensors.skin_noise, 1.0);
        assert_eq!(scene.sensors.skin_dropout, 0.05);
    }

    #[test]
    fn a_sensor_preset_gives_the_defaults_and_the_file_overrides_them() {
        let cell = Cell::default();
        let paper = Scene::from_toml("[sensors]\npreset = \"paper\"\n", &cell).unwrap();
        assert_eq!(paper.sensors, SensorSettings::PAPER);
        assert_eq!(paper.sensors.ft_noise_n, 0.0);
        let text =
            "[sensors]\npreset = \"paper\"\nskin_false_positive = 0.01\nft_saturates = true\n";
        let faulty = Scene::from_toml(text, &cell).unwrap();
        assert_eq!(faulty.sensors.ft_noise_n, 0.0);
        assert_eq!(faulty.sensors.skin_false_positive, 0.01);
        assert!(faulty.sensors.ft_saturates);
        let unknown = Scene::from_toml("[sensors]\npreset = \"pybullet\"\n", &cell).unwrap_err();
        assert_eq!(unknown.field, "sensors.preset");
        let bad = Scene::from_toml("[sensors]\nskin_false_positive = 1.5\n", &cell).unwrap_err();
        assert_eq!(bad.field, "sensors.skin_false_positive");
    }

    #[test]
    fn an_empty_table_is_a_scene() {
        let scene = Scene::from_toml("seed = 3\n", &Cell::default()).unwrap();
        assert!(scene.objects.is_empty());
        assert_eq!(scene.time_limit_s, 600.0);
    }

    #[test]
    fn every_bad_input_names_its_field_in_one_line() {
        let cases = [
            ("colour = 1\n", "colour"),
            (
                "[[object]]\nkind = \"teapot\"\nx = 0.0\ny = 0.6\n",
                "object[0].kind",
            ),
            (
                "[[object]]\nkind = \"chips_can\"\nx = nan\ny = 0.6\n",
                "object[0].x",
            ),
            (
                "[[object]]\nkind = \"chips_can\"\nx = 0.0\ny = inf\n",
                "object[0].y",
            ),
            (
                "[[object]]\nkind = \"chips_can\"\nx = 0.0\ny = 0.6\nyaw = 3.0\n",
                "yaw",
            ),
            (
                "[[object]]\nkind = \"chips_can\"\nx = 0.42\ny = 0.6\n",
                "off the table",
            ),
            (
                "[[object]]\nkind = \"chips_can\"\nx = 0.38\ny = 1.05\n",
                "out of reach",
            ),
            (
                "[[object]]\nkind = \"chips_can\"\nx = 0.0\ny = 0.12\n",
                "object[0]",
            ),
            (
                "[[object]]\nkind = \"chips_can\"\nx = 0.0\ny = 0.6\n[[object]]\nkind = \"wood_block\"\nx = 0.05\ny = 0.62\n",
                "overlaps object[0]",
            ),
            (
                "[[object]]\nkind = \"box\"\nx = 0.0\ny = 0.6\n",
                "object[0].size",
            ),
            (
                "[[object]]\nkind = \"box\"\nx = 0.0\ny = 0.6\nsize = [0.1, -0.1, 0.2]\n",
                "object[0].size[1]",
            ),
            (
                "[[object]]\nkind = \"cylinder\"\nx = 0.0\ny = 0.6\nradius = 0.04\n",
                "object[0].height",
            ),
            (
                "[[object]]\nkind = \"chips_can\"\nx = 0.0\ny = 0.6\nmass_kg = 0.0\n",
                "object[0].mass_kg",
            ),
            ("[[object]]\nkind = \"chips_can\"\ny = 0.6\n", "x"),
            ("time_limit_s = -1.0\n", "time_limit_s"),
            ("[sensors]\nskin_dropout = 1.5\n", "sensors.skin_dropout"),
            ("[sensors]\nft_noise_n = nan\n", "sensors.ft_noise_n"),
            ("[sensors]\nlidar = true\n", "lidar"),
            ("seed = \"zero\"\n", "seed: "),
            ("seed = 0\n[[object\n", "line"),
        ];
        for (text, names) in cases {
            let error = error_of(text).to_string();
            assert!(error.contains(names), "{text:?} gave {error:?}");
            assert!(!error.contains('\n'), "{error:?} is not one line");
        }
    }

    #[test]
    fn errors_say_their_line_and_field_and_values_stay_on_a_tabletop() {
        let starts = |text: &str, start: &str| {
            let error = error_of(text).to_string();
            assert!(error.starts_with(start), "{text:?} gave {error:?}");
            assert!(error.len() < 200, "{error}");
        };
        // An unknown key at the start of line 3 is on line 3, not 2.
        starts("seed = 1\n\ncolour = 1\n", "colour: unknown field");
        assert!(
            error_of("seed = 1\n\ncolour = 1\n")
                .to_string()
                .ends_with("(line 3)")
        );
        starts("seed = 1\n\n[[object]\n", "line 3: ");
        // A wrong type names the field, and says where it is.
        let text = "[[object]]\nkind = \"chips_can\"\nx = \"left\"\ny = 0.6\n";
        starts(text, "object[0].x: ");
        assert!(error_of(text).to_string().ends_with("(line 3)"));
        starts(
            "time_limit_s = 5e-324\n",
            "time_limit_s: must be within 1..86400",
        );
        starts("time_limit_s = 1e9\n", "time_limit_s: ");
        let can = "[[object]]\nkind = \"cylinder\"\nx = 0.0\ny = 0.6\nradius = 0.04\n";
        starts(
            &format!("{can}height = 5.0\n"),
            "object[0].height: must be within",
        );
        starts(
            &format!("{can}height = 0.2\nmass_kg = 1e300\n"),
            "object[0].mass_kg: ",
        );
        assert!(
            error_of(&format!("{can}height = 0.2\nmass_kg = 1e300\n"))
                .to_string()
                .contains("1.000e300")
        );
        starts(
            &format!("{can}height = 0.2\nfriction = 1e6\n"),
            "object[0].friction: ",
        );
        starts(
            "[[object]]\nkind = \"box\"\nx = 0.0\ny = 0.6\nsize = [0.001, 0.05, 0.1]\n",
            "object[0].size[0]: ",
        );
    }

    #[test]
    fn a_crowded_table_is_checked_in_a_sweep_and_capped() {
        let cell = Cell::default();
        let can = |x: f64, y: f64| {
            format!(
                "[[object]]\nkind = \"cylinder\"\nx = {x:?}\ny = {y:?}\nradius = 0.01\nheight = 0.05\n"
            )
        };
        // A grid of small cans 3 cm apart within reach, and one more on top of one of them.
        let mut text = String::new();
        let mut placed = Vec::new();
        for i in 0..27 {
            for j in 0..40 {
                let (x, y) = (-0.39 + 0.03 * i as f64, 0.27 + 0.0235 * j as f64);
                if (0.3..1.05).contains(&x.hypot(y)) {
                    text += &can(x, y);
                    placed.push((x, y));
                }
            }
        }
        assert!(placed.len() > 700, "{}", placed.len());
        let scene = Scene::from_toml(&text, &cell).expect("cans clear of each other");
        assert_eq!(scene.objects.len(), placed.len());
        let (x, y) = placed[placed.len() / 2];
        let error = error_of(&format!("{text}{}", can(x + 0.005, y))).to_string();
        assert_eq!(
            error,
            format!(
                "object[{}]: overlaps object[{}]",
                placed.len(),
                placed.len() / 2
            )
        );
        let too_many = Scene {
            objects: vec![scene.objects[0].clone(); 20_000],
            ..Scene::default()
        };
        let capped = too_many.validate_placement(&cell).unwrap_err();
        assert_eq!(capped.field, "object");
        assert!(
            capped
                .message
                .starts_with("20000 objects; the table holds "),
            "{capped}"
        );
    }

    #[test]
    fn the_paper_positions_are_valid_together() {
        let text = r#"
[[object]]
kind = "wood_block"
x = 0.0
y = 0.6
[[object]]
kind = "windex_bottle"
x = 0.25
y = 0.75
[[object]]
kind = "bleach_cleanser"
x = -0.2
y = 0.55
yaw_deg = 90.0
"#;
        assert_eq!(
            Scene::from_toml(text, &Cell::default())
                .unwrap()
                .objects
                .len(),
            3
        );
        // So is every cell of the paper's position grid for the chips can.
        for i in 0..16 {
            for j in 0..16 {
                let scene = Scene {
                    objects: vec![PlacedObject {
                        x_m: -0.30 + 0.04 * i as f64,
                        y_m: 0.30 + 0.04 * j as f64,
                        ..Scene::default().objects[0].clone()
                    }],
                    ..Scene::default()
                };
                assert_eq!(scene.validate_placement(&Cell::default()), Ok(()));
            }
        }
    }
}

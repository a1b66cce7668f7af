//! The paper's experiments (section III) as lists of settings, and the runs they make.
//!
//! A setting is one arrangement of objects for one method; a run is a setting at one
//! repetition. Repetitions differ by seed: the seed drives the sensor noise and a small
//! placement jitter (±3 mm in x and y, ±2° in yaw), so repetitions are not copies of each
//! other, as the paper's were not (its objects were placed by hand, or by a noisy simulator).

use serde::Serialize;

use blindgrasp_model::objects::{ObjectKind, ObjectModel};
use blindgrasp_model::scene::{PlacedObject, Scene};

/// Placement jitter of a repetition.
pub const JITTER_POSITION_M: f64 = 0.003;
pub const JITTER_YAW_DEG: f64 = 2.0;

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Experiment {
    /// Table I: the campaign's method and the baseline, empty table and one object, 5 runs
    /// each.
    Table1,
    /// Fig. 5: the chips can on a 16 × 16 grid, 4 cm step, 5 repetitions.
    Position,
    /// Fig. 6: the five objects at (0, 0.6) in five rotations (the can once), 10 repetitions.
    Shape,
    /// Fig. 7: all 20 ordered pairs at two positions, 10 repetitions.
    Pairs,
    /// Fig. 8: all 60 ordered triples at three positions, 10 repetitions.
    Triples,
    /// What the real robot ran (III): the shape experiment's 21 settings, 10 repetitions;
    /// the 20 pairs, 5 repetitions; 10 triples, every combination once in one order, 5
    /// repetitions. Its runs are those experiments' own (same settings, seeds and records):
    /// a campaign of `all` holds them, and `real` runs only them.
    Real,
    /// Ours: tables the paper never set, a number of objects of the known kinds and generated
    /// boxes and cylinders at random poses within reach (`random_tables`), one repetition of
    /// each of 200 tables.
    Random,
}

impl Experiment {
    pub const ALL: [Experiment; 5] = [
        Experiment::Table1,
        Experiment::Position,
        Experiment::Shape,
        Experiment::Pairs,
        Experiment::Triples,
    ];

    pub fn name(self) -> &'static str {
        match self {
            Experiment::Table1 => "table1",
            Experiment::Position => "position",
            Experiment::Shape => "shape",
            Experiment::Pairs => "pairs",
            Experiment::Triples => "triples",
            Experiment::Real => "real",
            Experiment::Random => "random",
        }
    }

    pub fn from_name(name: &str) -> Option<Experiment> {
        Experiment::ALL
            .into_iter()
            .chain([Experiment::Real, Experiment::Random])
            .find(|e| e.name() == name)
    }

    /// The paper's repetitions per setting, in simulation.
    pub fn repetitions(self) -> usize {
        match self {
            Experiment::Table1 | Experiment::Position => 5,
            Experiment::Shape | Experiment::Pairs | Experiment::Triples => 10,
            Experiment::Real => 5,
            Experiment::Random => 1,
        }
    }

    /// The repetitions of `setting` in this experiment: the real robot's for `real` (III:
    /// shapes 10, pairs 5 (Fig. 7's caption); the triples' are not given: 5, as the pairs').
    pub fn repetitions_of(self, setting: &Setting) -> usize {
        match (self, setting.experiment) {
            (Experiment::Real, Experiment::Shape) => 10,
            (Experiment::Real, _) => 5,
            (experiment, _) => experiment.repetitions(),
        }
    }

    /// Simulated time a run may take. III-B: "after the algorithm explored the entire
    /// workspace or after 10 minutes"; Table I's runs are timed to the end of the search
    /// (the paper's baseline took 1135–1198 s), so an hour there.
    pub fn time_limit_s(self) -> f64 {
        match self {
            Experiment::Table1 => 3600.0,
            _ => 600.0,
        }
    }
}

/// One object of a setting, as the protocol places it (before jitter).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Placement {
    pub kind: ObjectKind,
    pub x_m: f64,
    pub y_m: f64,
    pub yaw_deg: f64,
    /// A generated object's size: a box's sides, a cylinder's diameter (twice) and height;
    /// `None` for a YCB object.
    pub size_m: Option<[f64; 3]>,
    /// On its side (`PlacedObject::lying`); said only when so.
    #[serde(skip_serializing_if = "std::ops::Not::not")]
    pub lying: bool,
}

impl Placement {
    /// The object's shapes.
    pub fn model(&self) -> ObjectModel {
        match (self.kind, self.size_m) {
            (ObjectKind::Box, Some(size)) => ObjectModel::cuboid(size),
            (ObjectKind::Cylinder, Some([d, _, h])) => ObjectModel::cylinder(d / 2.0, h),
            (kind, _) => ObjectModel::ycb(kind).expect("a YCB kind, or a size given"),
        }
    }
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Setting {
    pub experiment: Experiment,
    /// Unique within the experiment, stable across versions: the key runs are stored under.
    pub id: String,
    pub method: MethodRole,
    pub objects: Vec<Placement>,
}

/// Which of a campaign's methods runs a setting.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum MethodRole {
    /// The method the campaign was started with.
    Chosen,
    /// The end-effector-only baseline, Table I's comparison.
    Baseline,
}

/// The paper's positions for one, two and three objects (section III-D).
pub const CENTRE: (f64, f64) = (0.0, 0.6);
pub const SECOND: (f64, f64) = (0.25, 0.75);
pub const THIRD: (f64, f64) = (-0.2, 0.55);

/// Every setting of `experiment` (Table I's run the baseline beside the chosen method).
pub fn settings(experiment: Experiment) -> Vec<Setting> {
    let chosen = MethodRole::Chosen;
    let setting = |id: String, method, objects| Setting {
        experiment,
        id,
        method,
        objects,
    };
    let at = |kind, (x_m, y_m): (f64, f64), yaw_deg| Placement {
        kind,
        x_m,
        y_m,
        yaw_deg,
        size_m: None,
        lying: false,
    };
    let short = |kind: ObjectKind| kind.name();
    match experiment {
        // Its tables are drawn on the cell's table: `random_tables::settings`.
        Experiment::Random => Vec::new(),
        Experiment::Real => [Experiment::Shape, Experiment::Pairs]
            .into_iter()
            .flat_map(settings)
            .chain(
                settings(Experiment::Triples)
                    .into_iter()
                    .filter(|s| REAL_TRIPLES.contains(&s.id.as_str())),
            )
            .collect(),
        Experiment::Table1 => [MethodRole::Baseline, MethodRole::Chosen]
            .into_iter()
            .flat_map(|method| {
                let name = match method {
                    MethodRole::Baseline => "baseline",
                    MethodRole::Chosen => "skin",
                };
                [
                    setting(format!("{name}/empty"), method, vec![]),
                    setting(
                        format!("{name}/object"),
                        method,
                        vec![at(ObjectKind::ChipsCan, CENTRE, 0.0)],
                    ),
                ]
            })
            .collect(),
        // The grid's placement is not in the paper; x −0.30…0.30, y 0.30…0.90 matches its
        // description (docs/workcell.md).
        Experiment::Position => (0..16)
            .flat_map(|i| (0..16).map(move |j| (i, j)))
            .map(|(i, j)| {
                let (x, y) = (-0.30 + 0.04 * i as f64, 0.30 + 0.04 * j as f64);
                setting(
                    format!("x{x:+.2}_y{y:.2}"),
                    chosen,
                    vec![at(ObjectKind::ChipsCan, (x, y), 0.0)],
                )
            })
            .collect(),
        Experiment::Shape => ObjectKind::YCB
            .into_iter()
            .flat_map(|kind| {
                let rotations: &[f64] = if kind == ObjectKind::ChipsCan {
                    &[0.0]
                } else {
                    &[90.0, 45.0, 0.0, -45.0, -90.0]
                };
                rotations
                    .iter()
                    .map(move |&yaw| (kind, yaw))
                    .collect::<Vec<_>>()
            })
            .map(|(kind, yaw)| {
                setting(
                    format!("{}@{yaw:+.0}", short(kind)),
                    chosen,
                    vec![at(kind, CENTRE, yaw)],
                )
            })
            .collect(),
        Experiment::Pairs => ordered(2)
            .into_iter()
            .map(|kinds| {
                setting(
                    joined(&kinds),
                    chosen,
                    vec![at(kinds[0], SECOND, 0.0), at(kinds[1], THIRD, 0.0)],
                )
            })
            .collect(),
        Experiment::Triples => ordered(3)
            .into_iter()
            .map(|kinds| {
                setting(
                    joined(&kinds),
                    chosen,
                    vec![
                        at(kinds[0], SECOND, 0.0),
                        at(kinds[1], CENTRE, 0.0),
                        at(kinds[2], THIRD, 0.0),
                    ],
                )
            })
            .collect(),
    }
}

/// The real robot's ten triples (III: "all triplets with random order of objects"): each
/// combination of three of the five objects once, in an order the paper does not give; ours
/// let each object be met first twice.
pub const REAL_TRIPLES: [&str; 10] = [
    "mustard_bottle+chips_can+bleach_cleanser",
    "windex_bottle+chips_can+mustard_bottle",
    "chips_can+wood_block+mustard_bottle",
    "bleach_cleanser+windex_bottle+chips_can",
    "wood_block+bleach_cleanser+chips_can",
    "chips_can+windex_bottle+wood_block",
    "mustard_bottle+windex_bottle+bleach_cleanser",
    "wood_block+mustard_bottle+bleach_cleanser",
    "windex_bottle+wood_block+mustard_bottle",
    "bleach_cleanser+wood_block+windex_bottle",
];

/// Whether the run of `setting` (of `experiment`) at `repetition` is one the real robot ran:
/// what a `real` campaign runs.
pub fn in_real_protocol(experiment: &str, setting: &str, repetition: usize) -> bool {
    match experiment {
        "shape" => repetition < 10,
        "pairs" => repetition < 5,
        "triples" => repetition < 5 && REAL_TRIPLES.contains(&setting),
        _ => false,
    }
}

/// A multi-object setting's id: its kinds in order, joined by `+`.
fn joined(kinds: &[ObjectKind]) -> String {
    kinds.iter().map(|k| k.name()).collect::<Vec<_>>().join("+")
}

/// All ordered selections of `n` different YCB objects, in a fixed order. The object placed
/// at the rightmost position comes first: the scan runs right to left, so it is the first the
/// robot meets (the paper's "first in contact").
fn ordered(n: usize) -> Vec<Vec<ObjectKind>> {
    let mut out: Vec<Vec<ObjectKind>> = vec![vec![]];
    for _ in 0..n {
        let mut longer = Vec::new();
        for prefix in &out {
            for kind in ObjectKind::YCB {
                if !prefix.contains(&kind) {
                    let mut next = prefix.clone();
                    next.push(kind);
                    longer.push(next);
                }
            }
        }
        out = longer;
    }
    out
}

/// The `index`-th of `count` deterministic slices of `settings` (0-based): every setting is
/// in exactly one slice.
pub fn shard(settings: Vec<Setting>, index: usize, count: usize) -> Vec<Setting> {
    settings
        .into_iter()
        .enumerate()
        .filter(|(i, _)| i % count.max(1) == index)
        .map(|(_, s)| s)
        .collect()
}

/// The seed of one repetition: a hash of the experiment, the setting and the repetition, so
/// that adding settings or changing the order never changes another run's seed.
pub fn seed_of(setting: &Setting, repetition: usize) -> u64 {
    let key = format!("{}/{}/{repetition}", setting.experiment.name(), setting.id);
    blindgrasp_model::fnv1a_64(key.bytes())
}

/// The scene of one repetition, with its placement jitter.
pub fn scene_of(setting: &Setting, repetition: usize) -> Scene {
    let seed = seed_of(setting, repetition);
    // A small generator of our own keeps the jitter independent of the simulator's noise.
    let mut state = seed ^ 0x5851_f42d_4c95_7f2d;
    let mut unit = move || {
        state = state
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        ((state >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    };
    Scene {
        seed,
        time_limit_s: setting.experiment.time_limit_s(),
        objects: setting
            .objects
            .iter()
            .map(|p| {
                let placed = PlacedObject::at(
                    p.model(),
                    p.x_m + JITTER_POSITION_M * unit(),
                    p.y_m + JITTER_POSITION_M * unit(),
                    (p.yaw_deg + JITTER_YAW_DEG * unit()).to_radians(),
                );
                if p.lying { placed.lying() } else { placed }
            })
            .collect(),
        ..Scene::default()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::HashSet;

    #[test]
    fn the_settings_are_the_papers_protocols() {
        let count = |e| settings(e).len();
        assert_eq!(count(Experiment::Table1), 4);
        assert_eq!(count(Experiment::Position), 256);
        assert_eq!(count(Experiment::Shape), 21);
        assert_eq!(count(Experiment::Pairs), 20);
        assert_eq!(count(Experiment::Triples), 60);
        let runs: usize = Experiment::ALL
            .iter()
            .map(|&e| count(e) * e.repetitions())
            .sum();
        // Table I 20, Fig. 5 1280, Fig. 6 210, Fig. 7 200, Fig. 8 600.
        assert_eq!(runs, 20 + 1280 + 210 + 200 + 600);
        let grid = settings(Experiment::Position);
        let xs: HashSet<i64> = grid
            .iter()
            .map(|s| (s.objects[0].x_m * 1000.0).round() as i64)
            .collect();
        assert_eq!(xs.len(), 16);
        assert!(xs.contains(&-300) && xs.contains(&300));
        let shapes = settings(Experiment::Shape);
        assert!(
            shapes
                .iter()
                .all(|s| (s.objects[0].x_m, s.objects[0].y_m) == CENTRE)
        );
        let triples = settings(Experiment::Triples);
        assert!(triples.iter().all(|s| {
            let kinds: HashSet<_> = s.objects.iter().map(|o| o.kind).collect();
            kinds.len() == 3
        }));
    }

    #[test]
    fn ids_are_unique_and_every_scene_is_valid() {
        let cell = blindgrasp_model::geometry::Cell::default();
        for experiment in Experiment::ALL {
            let all = settings(experiment);
            let ids: HashSet<&str> = all.iter().map(|s| s.id.as_str()).collect();
            assert_eq!(ids.len(), all.len(), "{experiment:?}");
            for setting in &all {
                for repetition in 0..2 {
                    let scene = scene_of(setting, repetition);
                    assert_eq!(scene.validate_placement(&cell), Ok(()), "{}", setting.id);
                }
            }
        }
    }

    #[test]
    fn the_real_protocol_is_the_real_robots_runs_within_the_simulated_ones() {
        let real = settings(Experiment::Real);
        let count = |e: Experiment| real.iter().filter(|s| s.experiment == e).count();
        assert_eq!(
            (count(Experiment::Shape), count(Experiment::Pairs)),
            (21, 20)
        );
        assert_eq!(count(Experiment::Triples), 10);
        let runs: usize = real
            .iter()
            .map(|s| Experiment::Real.repetitions_of(s))
            .sum();
        assert_eq!(runs, 210 + 100 + 50);
        // Every combination of three objects once.
        let combinations: HashSet<Vec<&str>> = REAL_TRIPLES
            .iter()
            .map(|id| {
                let mut kinds: Vec<&str> = id.split('+').collect();
                kinds.sort();
                kinds
            })
            .collect();
        assert_eq!(combinations.len(), 10);
        for kind in ObjectKind::YCB {
            let first = REAL_TRIPLES
                .iter()
                .filter(|id| id.starts_with(kind.name()))
                .count();
            assert_eq!(first, 2, "{kind:?}");
        }
        for setting in &real {
            let reps = Experiment::Real.repetitions_of(setting);
            for repetition in 0..reps {
                let name = setting.experiment.name();
                assert!(
                    in_real_protocol(name, &setting.id, repetition),
                    "{}",
                    setting.id
                );
            }
            assert!(!in_real_protocol(
                setting.experiment.name(),
                &setting.id,
                reps
            ));
        }
    }

    #[test]
    fn shards_partition_the_settings() {
        let all = settings(Experiment::Position);
        for count in [1, 3, 7] {
            let mut seen: Vec<String> = (0..count)
                .flat_map(|i| shard(all.clone(), i, count))
                .map(|s| s.id)
                .collect();
            assert_eq!(seen.len(), all.len());
            seen.sort();
            seen.dedup();
            assert_eq!(
                seen.len(),
                all.len(),
                "a setting repeated across {count} shards"
            );
        }
    }

    #[test]
    fn repetitions_differ_in_seed_and_jitter_but_repeat_exactly() {
        let setting = &settings(Experiment::Shape)[3];
        let (a, b) = (scene_of(setting, 0), scene_of(setting, 1));
        assert_ne!(a.seed, b.seed);
        assert_ne!(a.objects[0].x_m, b.objects[0].x_m);
        assert_eq!(scene_of(setting, 0), a);
        let placed = setting.objects[0];
        for scene in [&a, &b] {
            let o = &scene.objects[0];
            assert!((o.x_m - placed.x_m).abs() <= JITTER_POSITION_M);
            assert!((o.yaw_rad.to_degrees() - placed.yaw_deg).abs() <= JITTER_YAW_DEG + 1e-9);
        }
    }
}

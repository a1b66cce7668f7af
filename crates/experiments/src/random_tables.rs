//! `experiment random`: tables the paper never set. Each table is a number of objects — the
//! five YCB objects and boxes and cylinders of their sizes, drawn alike — at random poses on
//! the cell's table, within the scene's reach, their centres at least
//! [`MIN_CENTRE_DISTANCE_M`] apart. A table is drawn from its own seed (the object count and
//! its index), so a table never depends on another and the same command sets the same
//! tables.

use blindgrasp_model::geometry::Cell;
use blindgrasp_model::objects::{Footprint, ObjectKind, ObjectModel};
use blindgrasp_model::scene::{MAX_REACH_M, MIN_REACH_M, PlacedObject, Scene};

use crate::protocol::{
    Experiment, JITTER_POSITION_M, JITTER_YAW_DEG, MethodRole, Placement, Setting,
};

/// Tables per object count: 200 runs of one repetition, the fewest that put a 97 % success
/// rate's 95 % interval within ±2.5 points.
pub const TABLES: usize = 200;
/// Objects on a table by default, and at most: eight of the YCB objects' footprints fill
/// about a tenth of the reachable table, the most the clearance below still places by
/// chance in a few hundred draws.
pub const DEFAULT_OBJECTS: usize = 5;
pub const MAX_OBJECTS: usize = 8;
/// The nearest two objects' centres: 19 cm, a little closer than the paper's nearest pair of
/// positions ((0, 0.6) and (−0.2, 0.55), 20.6 cm apart).
pub const MIN_CENTRE_DISTANCE_M: f64 = 0.19;
/// The generated boxes' and cylinders' sizes: the YCB objects' range (docs/workcell.md): a
/// footprint side or diameter of 67–102 mm, a height of 191–270 mm.
const SIDE_M: (f64, f64) = (0.067, 0.102);
const HEIGHT_M: (f64, f64) = (0.191, 0.270);
/// Poses tried for one object before the table is drawn again from the start.
const TRIES_PER_OBJECT: usize = 1_000;

/// Which random tables: how many objects, each one's chance of lying on its side, and
/// whether they all stand beside the base.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tables {
    pub objects: usize,
    /// In whole percent, as the setting ids say it.
    pub lying_percent: u32,
    /// Every centre within [`MIN_REACH_M`]..[`NEAR_BASE_REACH_M`] of the base's axis.
    pub near_base: bool,
}

/// The farthest a near-base table's centre is from the base's axis: the ring where the
/// scene's reach begins, up to the paper's position grid's nearest row (y = 0.30 m).
pub const NEAR_BASE_REACH_M: f64 = 0.32;

impl Tables {
    pub const DEFAULT: Tables = Tables {
        objects: DEFAULT_OBJECTS,
        lying_percent: 0,
        near_base: false,
    };

    /// The tables' part of a setting id: `n5`; `n5-lying30` with lying objects; `n2-near`
    /// beside the base.
    pub fn name(&self) -> String {
        let mut name = format!("n{}", self.objects);
        if self.lying_percent > 0 {
            name.push_str(&format!("-lying{}", self.lying_percent));
        }
        if self.near_base {
            name.push_str("-near");
        }
        name
    }

    /// The reach its centres are drawn in, from the base's axis.
    fn reach_m(&self) -> (f64, f64) {
        let farthest_m = if self.near_base {
            NEAR_BASE_REACH_M
        } else {
            MAX_REACH_M
        };
        (MIN_REACH_M, farthest_m)
    }
}

/// The first `count` tables of `tables` on `cell`'s table.
pub fn settings(cell: &Cell, tables: Tables, count: usize) -> Vec<Setting> {
    (0..count)
        .map(|index| Setting {
            experiment: Experiment::Random,
            id: format!("{}/{index:03}", tables.name()),
            method: MethodRole::Chosen,
            objects: table(cell, tables, index),
        })
        .collect()
}

/// The tables of a setting id (`n5/017`: 5 objects; `n5-lying30/017`: 5, each lying with a
/// chance of 30 %).
pub fn tables_of(id: &str) -> Option<Tables> {
    let name = id.strip_prefix('n')?.split('/').next()?;
    let (name, near_base) = match name.strip_suffix("-near") {
        Some(rest) => (rest, true),
        None => (name, false),
    };
    let (objects, lying) = match name.split_once("-lying") {
        Some((objects, percent)) => (objects, percent.parse().ok()?),
        None => (name, 0),
    };
    Some(Tables {
        objects: objects.parse().ok()?,
        lying_percent: lying,
        near_base,
    })
}

/// The object count of a setting id.
pub fn object_count(id: &str) -> Option<usize> {
    tables_of(id).map(|t| t.objects)
}

/// Table `index` of `tables`: every pose valid on `cell` with the repetitions' jitter added,
/// clear of the base and of each other. Without lying objects, the same draws as before
/// lying ones existed.
fn table(cell: &Cell, tables: Tables, index: usize) -> Vec<Placement> {
    let key = format!("random/{}/{index}", tables.name());
    let mut draw = Draw(blindgrasp_model::fnv1a_64(key.bytes()));
    let objects = tables.objects;
    let lying = f64::from(tables.lying_percent) / 100.0;
    loop {
        let mut placed: Vec<Placement> = Vec::with_capacity(objects);
        while placed.len() < objects {
            let Some(next) = (0..TRIES_PER_OBJECT)
                .map(|_| draw.object(cell, lying))
                .find(|p| fits(cell, tables, &placed, p))
            else {
                break;
            };
            placed.push(next);
        }
        if placed.len() == objects {
            return placed;
        }
    }
}

/// Whether `candidate` joins `placed` clear of them, and stays valid wherever the jitter puts
/// it: checked a jitter's width inside the reach and the table.
fn fits(cell: &Cell, tables: Tables, placed: &[Placement], candidate: &Placement) -> bool {
    let apart = placed
        .iter()
        .all(|p| (p.x_m - candidate.x_m).hypot(p.y_m - candidate.y_m) >= MIN_CENTRE_DISTANCE_M);
    let reach = candidate.x_m.hypot(candidate.y_m);
    let margin = 2.0 * JITTER_POSITION_M;
    let (nearest_m, farthest_m) = tables.reach_m();
    let within = (nearest_m + margin..=farthest_m - margin).contains(&reach);
    if !(apart && within) {
        return false;
    }
    let inner = Cell {
        table: blindgrasp_model::geometry::Rect {
            min: cell.table.min + nalgebra::Vector2::repeat(margin),
            max: cell.table.max - nalgebra::Vector2::repeat(margin),
        },
        ..*cell
    };
    let as_placed = |p: &Placement| {
        let object = PlacedObject::at(p.model(), p.x_m, p.y_m, p.yaw_deg.to_radians());
        if p.lying { object.lying() } else { object }
    };
    let alone = Scene {
        objects: vec![as_placed(candidate)],
        ..Scene::default()
    };
    if alone.validate_placement(&inner).is_err() {
        return false;
    }
    // A lying object is longer than the centres' distance: its footprint is checked too,
    // grown by what the jitter may move it (the table's edge is checked above).
    let anywhere = Cell {
        table: blindgrasp_model::geometry::Rect {
            min: cell.table.min - nalgebra::Vector2::repeat(1.0),
            max: cell.table.max + nalgebra::Vector2::repeat(1.0),
        },
        ..*cell
    };
    placed
        .iter()
        .filter(|p| p.lying || candidate.lying)
        .all(|p| {
            let pair = Scene {
                objects: vec![
                    jitter_bound(&as_placed(p)),
                    jitter_bound(&as_placed(candidate)),
                ],
                ..Scene::default()
            };
            pair.validate_placement(&anywhere).is_ok()
        })
}

/// A box over `object`'s footprint, grown by the farthest the repetitions' jitter moves any
/// of its edges: the shift, and the yaw's turn at its farthest corner.
fn jitter_bound(object: &PlacedObject) -> PlacedObject {
    let (half_x_m, half_y_m) = match object.footprint() {
        Footprint::Circle { radius_m } => (radius_m, radius_m),
        Footprint::Rect { half_x_m, half_y_m } => (half_x_m, half_y_m),
    };
    let turn_m = half_x_m.hypot(half_y_m) * JITTER_YAW_DEG.to_radians();
    let grow_m = JITTER_POSITION_M * std::f64::consts::SQRT_2 + turn_m;
    let size = [
        2.0 * (half_x_m + grow_m),
        2.0 * (half_y_m + grow_m),
        object.model.height_m,
    ];
    PlacedObject::at(
        ObjectModel::cuboid(size),
        object.x_m,
        object.y_m,
        object.yaw_rad,
    )
}

/// A seeded stream of the tables' draws (64-bit LCG, the top 53 bits).
struct Draw(u64);

impl Draw {
    fn unit(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }

    fn between(&mut self, (low, high): (f64, f64)) -> f64 {
        low + (high - low) * self.unit()
    }

    /// An object of any kind anywhere over the table, at any yaw, lying with the chance
    /// `lying` (drawn only when there is one, so tables without keep their draws).
    fn object(&mut self, cell: &Cell, lying: f64) -> Placement {
        // Every kind alike: the five YCB objects, a box and a cylinder.
        let kinds = ObjectKind::ALL;
        let kind = kinds[((self.unit() * kinds.len() as f64) as usize).min(kinds.len() - 1)];
        let size_m = match kind {
            ObjectKind::Box => Some([
                self.between(SIDE_M),
                self.between(SIDE_M),
                self.between(HEIGHT_M),
            ]),
            ObjectKind::Cylinder => {
                let diameter = self.between(SIDE_M);
                Some([diameter, diameter, self.between(HEIGHT_M)])
            }
            _ => None,
        };
        Placement {
            kind,
            x_m: self.between((cell.table.min.x, cell.table.max.x)),
            y_m: self.between((cell.table.min.y, cell.table.max.y)),
            yaw_deg: self.between((-180.0, 180.0)),
            size_m,
            lying: lying > 0.0 && self.unit() < lying,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::protocol::scene_of;

    #[test]
    fn every_table_is_valid_with_its_jitter_and_drawn_the_same_every_time() {
        let cell = Cell::default();
        for objects in [1, DEFAULT_OBJECTS, MAX_OBJECTS] {
            let these = Tables {
                objects,
                ..Tables::DEFAULT
            };
            let tables = settings(&cell, these, 40);
            assert_eq!(tables, settings(&cell, these, 40));
            for setting in &tables {
                assert_eq!(setting.objects.len(), objects);
                assert_eq!(object_count(&setting.id), Some(objects));
                for repetition in 0..3 {
                    let scene = scene_of(setting, repetition);
                    assert_eq!(scene.validate_placement(&cell), Ok(()), "{}", setting.id);
                }
                for (i, a) in setting.objects.iter().enumerate() {
                    for b in &setting.objects[..i] {
                        let d = (a.x_m - b.x_m).hypot(a.y_m - b.y_m);
                        assert!(d >= MIN_CENTRE_DISTANCE_M, "{}: {d}", setting.id);
                    }
                }
            }
        }
    }

    #[test]
    fn the_tables_hold_every_kind_and_generated_sizes_of_the_ycb_range() {
        let cell = Cell::default();
        let tables = settings(&cell, Tables::DEFAULT, TABLES);
        let objects: Vec<&Placement> = tables.iter().flat_map(|s| &s.objects).collect();
        for kind in ObjectKind::ALL {
            let count = objects.iter().filter(|p| p.kind == kind).count();
            // 1000 draws of seven kinds alike: about 143 each.
            assert!((100..190).contains(&count), "{kind:?}: {count}");
        }
        for p in objects.iter().filter(|p| p.size_m.is_some()) {
            let [a, b, h] = p.size_m.unwrap();
            assert!([a, b].iter().all(|s| (SIDE_M.0..=SIDE_M.1).contains(s)));
            assert!((HEIGHT_M.0..=HEIGHT_M.1).contains(&h));
        }
        // Tables spread over the reachable table: both sides of the base, near and far.
        let xs: Vec<f64> = objects.iter().map(|p| p.x_m).collect();
        let reaches: Vec<f64> = objects.iter().map(|p| p.x_m.hypot(p.y_m)).collect();
        assert!(xs.iter().any(|&x| x < -0.3) && xs.iter().any(|&x| x > 0.3));
        assert!(reaches.iter().any(|&r| r < 0.35) && reaches.iter().any(|&r| r > 1.0));
    }

    #[test]
    fn lying_tables_hold_lying_objects_clear_of_each_other_and_leave_the_others_as_they_were() {
        let cell = Cell::default();
        let plain = settings(&cell, Tables::DEFAULT, 20);
        // The tables without lying objects are drawn as they were before there were any.
        assert_eq!(plain[17].id, "n5/017");
        let lying = Tables {
            objects: DEFAULT_OBJECTS,
            lying_percent: 30,
            near_base: false,
        };
        let tables = settings(&cell, lying, TABLES);
        assert_eq!(tables[17].id, "n5-lying30/017");
        assert_eq!(tables_of(&tables[17].id), Some(lying));
        assert_eq!(tables_of("n5/017"), Some(Tables::DEFAULT));
        let crowded = Tables {
            objects: MAX_OBJECTS,
            ..lying
        };
        let near = Tables {
            objects: 2,
            near_base: true,
            ..lying
        };
        let tables: Vec<Setting> = tables
            .into_iter()
            .chain(settings(&cell, crowded, TABLES))
            .chain(settings(&cell, near, TABLES))
            .collect();
        let (mut lying_count, mut all) = (0, 0);
        for setting in &tables {
            for repetition in 0..3 {
                let scene = scene_of(setting, repetition);
                assert_eq!(scene.validate_placement(&cell), Ok(()), "{}", setting.id);
            }
            lying_count += setting.objects.iter().filter(|p| p.lying).count();
            all += setting.objects.len();
        }
        let share = lying_count as f64 / all as f64;
        assert!((0.2..0.4).contains(&share), "{lying_count} of {all} lying");
    }

    #[test]
    fn near_base_tables_stand_their_objects_beside_the_base() {
        let cell = Cell::default();
        let near = Tables {
            objects: 3,
            near_base: true,
            ..Tables::DEFAULT
        };
        let tables = settings(&cell, near, TABLES);
        assert_eq!(tables[3].id, "n3-near/003");
        assert_eq!(tables_of(&tables[3].id), Some(near));
        for setting in &tables {
            for repetition in 0..3 {
                let scene = scene_of(setting, repetition);
                assert_eq!(scene.validate_placement(&cell), Ok(()), "{}", setting.id);
                for object in &scene.objects {
                    let reach = object.x_m.hypot(object.y_m);
                    assert!(
                        (MIN_REACH_M..=NEAR_BASE_REACH_M).contains(&reach),
                        "{reach}"
                    );
                }
            }
        }
    }
}

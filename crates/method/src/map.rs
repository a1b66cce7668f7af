//! The table as a run knows it from touch: a grid on the table plane holding where the pads
//! swept (nothing there stood as tall as their floor), where the probe's leading finger swept
//! (nothing stood at its height), the surface points felt, and every object the method
//! localized with what became of it. It is built from the method's own events alone, so the
//! method keeps it as it goes and the pictures rebuild the same map from a run's timeline.

use nalgebra::{Point2, Point3};

use blindgrasp_model::Joints;
use blindgrasp_model::geometry::Rect;
use blindgrasp_model::skin::PadBox;
use blindgrasp_model::ur10e::Ur10e;
use blindgrasp_model::workcell::Workcell;

use crate::algorithm1::{Blocked, SweepRole};
use crate::config::KnownGround;
use crate::events::Event;
use crate::geometry::{OrientedRect, pad_footprint};

/// Grid resolution: a tenth of the narrowest object.
pub const CELL_M: f64 = 0.01;
/// A pan is carved every degree: 2 cm at the forearm's end, inside any pad's 13 cm width.
const PAN_CARVE_STEP_RAD: f64 = std::f64::consts::PI / 180.0;

/// What became of an object the method localized.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ObjectState {
    Localized,
    Held,
    Placed,
    /// Every grasp failed: it is still there, an obstacle.
    LeftBehind,
    /// Every grasp failed, and the probe found it lying down: out of reach of a lateral
    /// grasp and under the pads' floor, nothing another look could change.
    Lying,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KnownObject {
    pub centre: Point2<f64>,
    pub state: ObjectState,
}

/// What the map knows of one cell.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct CellKnowledge {
    /// A silent pad passed over it at its lowest.
    pub swept_by_pads: bool,
    /// The probe's leading finger passed through it without a contact.
    pub probed: bool,
}

#[derive(Debug, Clone)]
pub struct TableMap {
    arm: Ur10e,
    pads: [PadBox; 10],
    table: Rect,
    nx: usize,
    ny: usize,
    cells: Vec<CellKnowledge>,
    /// Surface points the probe felt.
    pub contacts: Vec<Point2<f64>>,
    pub objects: Vec<KnownObject>,
    /// Touches whose search found nothing, sweeps that could not start for landing on
    /// something, and free moves that stopped on something: evidence of an object the map
    /// does not hold.
    pub unexplained_evidence: usize,
    /// Per cell, the lowest floor of the pads that swept it: nothing there reaches above it.
    swept_floor_m: Vec<f64>,
    /// Per cell, the lowest point of the robot standing over it with its skin silent
    /// (`note_silent_skin`): nothing there reaches above it.
    silent_under_m: Vec<f64>,
}

impl TableMap {
    pub fn new(workcell: &Workcell) -> Self {
        let table = workcell.cell.table;
        let nx = ((table.max.x - table.min.x) / CELL_M).ceil() as usize;
        let ny = ((table.max.y - table.min.y) / CELL_M).ceil() as usize;
        TableMap {
            arm: workcell.arm,
            pads: workcell.pads,
            table,
            nx,
            ny,
            cells: vec![CellKnowledge::default(); nx * ny],
            contacts: Vec::new(),
            objects: Vec::new(),
            unexplained_evidence: 0,
            swept_floor_m: vec![f64::INFINITY; nx * ny],
            silent_under_m: vec![f64::INFINITY; nx * ny],
        }
    }

    /// The map after every event of `events`, in order.
    pub fn from_events<'e>(
        workcell: &Workcell,
        events: impl IntoIterator<Item = &'e Event>,
    ) -> Self {
        let mut map = TableMap::new(workcell);
        events.into_iter().for_each(|e| map.observe(e));
        map
    }

    pub fn observe(&mut self, event: &Event) {
        match *event {
            Event::Pan {
                from_rad,
                to_rad,
                touched,
                arm,
            } => {
                // Where a pad touched, the object reaches into its footprint: carved to a
                // step short of the stop.
                let turn = to_rad - from_rad;
                let carved = if touched {
                    turn - turn.signum() * PAN_CARVE_STEP_RAD.min(turn.abs())
                } else {
                    turn
                };
                let steps = (carved.abs() / PAN_CARVE_STEP_RAD).ceil().max(1.0);
                for k in 0..=steps as usize {
                    self.carve_arm(arm.at(from_rad + carved * k as f64 / steps));
                }
            }
            Event::Descent {
                pan_rad,
                touched: false,
                arm,
            } => self.carve_arm(arm.at(pan_rad)),
            Event::Sweep {
                role,
                sweep,
                contact,
                lead_m,
                finger_width_m,
            } => {
                let direction = sweep.direction();
                let stop = contact.unwrap_or(sweep.end);
                let front = stop + direction * lead_m;
                let length_m = (front - sweep.start).norm();
                let path = OrientedRect {
                    centre: nalgebra::center(&sweep.start, &front),
                    rear: direction,
                    half_length_m: length_m / 2.0,
                    half_width_m: finger_width_m / 2.0,
                };
                self.carve(&path, |cell| cell.probed = true);
                // A lying object's ends are its own (`Event::LyingMiddle`), farther from its
                // middle than a standing object's surface is from its centre.
                if contact.is_some() && role != SweepRole::LyingEnd {
                    self.contacts.push(front);
                }
            }
            Event::SweepBlocked {
                blocked: Blocked::Landing,
                ..
            }
            | Event::NothingFound
            | Event::FreeMoveStopped { .. } => self.unexplained_evidence += 1,
            Event::CentreEstimate { centre, .. } => self.objects.push(KnownObject {
                centre,
                state: ObjectState::Localized,
            }),
            Event::LyingMiddle { middle, .. } => {
                if let Some(object) = self.objects.last_mut() {
                    object.centre = middle;
                }
            }
            Event::GraspAttempt { success: true, .. } => self.set_latest(ObjectState::Held),
            // Lifted without its weight: it stayed on the table.
            Event::Weighed { held: false, .. } => self.set_latest(ObjectState::Localized),
            Event::Released => self.set_latest(ObjectState::Placed),
            Event::GaveUp => self.set_latest(ObjectState::LeftBehind),
            Event::ObjectTop { lying: true, .. } => self.set_latest(ObjectState::Lying),
            _ => {}
        }
    }

    /// Whether the map holds something the method has not dealt with: an object left behind,
    /// evidence of an object it never localized, or a felt surface farther than
    /// `explained_within_m` from every object it localized.
    pub fn needs_another_look(&self, explained_within_m: f64) -> bool {
        self.unexplained_evidence > 0
            || self
                .objects
                .iter()
                .any(|o| o.state == ObjectState::LeftBehind)
            || self.contacts.iter().any(|c| {
                !self
                    .objects
                    .iter()
                    .any(|o| (o.centre - c).norm() <= explained_within_m)
            })
    }

    /// The share of the cells inside `rect` that the pads or the probe have swept.
    pub fn known_free_share(&self, rect: &OrientedRect) -> f64 {
        let (mut inside, mut known) = (0usize, 0usize);
        for (centre, cell) in self.cells() {
            if rect.contains(centre) {
                inside += 1;
                known += usize::from(cell.swept_by_pads || cell.probed);
            }
        }
        if inside == 0 {
            return 0.0;
        }
        known as f64 / inside as f64
    }

    /// Columns (along x) and rows (along y) of the grid, and its corner nearest the origin.
    pub fn grid(&self) -> (usize, usize, Point2<f64>) {
        (self.nx, self.ny, self.table.min)
    }

    /// Every cell's centre and what is known there, row by row from the table's near edge.
    pub fn cells(&self) -> impl Iterator<Item = (Point2<f64>, CellKnowledge)> + '_ {
        self.cells.iter().enumerate().map(|(i, cell)| {
            let (ix, iy) = (i % self.nx, i / self.nx);
            (self.cell_centre(ix, iy), *cell)
        })
    }

    fn cell_centre(&self, ix: usize, iy: usize) -> Point2<f64> {
        Point2::new(
            self.table.min.x + (ix as f64) * CELL_M + CELL_M / 2.0,
            self.table.min.y + (iy as f64) * CELL_M + CELL_M / 2.0,
        )
    }

    fn set_latest(&mut self, state: ObjectState) {
        if let Some(object) = self.objects.last_mut() {
            object.state = state;
        }
    }

    /// Every pad's footprint with the arm at `q`.
    fn carve_arm(&mut self, q: Joints) {
        for k in 0..self.pads.len() {
            let (footprint, [floor_m, _]) = pad_footprint(&self.arm, &self.pads[k], &q);
            for i in self.carve(&footprint, |cell| cell.swept_by_pads = true) {
                self.swept_floor_m[i] = self.swept_floor_m[i].min(floor_m);
            }
        }
    }

    /// How high something may stand at `p` on the table as far as the map knows: nothing
    /// where the probe's finger passed, nothing above the lowest floor of the pads that swept
    /// or above the robot where it stood with its skin silent, nothing beside the base;
    /// `None` where the map knows nothing, or near an object it localized and did not place
    /// (both as `known` says).
    pub fn known_top_at(&self, p: Point2<f64>, known: &KnownGround) -> Option<f64> {
        let near_an_object = self.objects.iter().any(|o| {
            o.state != ObjectState::Placed && (o.centre - p).norm() <= known.object_reach_m
        });
        if near_an_object || !self.table.contains(p) {
            return None;
        }
        let i = self.index_of(p);
        if self.cells[i].probed || p.coords.norm() < known.nothing_nearer_m {
            return Some(0.0);
        }
        let swept = self.cells[i].swept_by_pads.then_some(self.swept_floor_m[i]);
        let silent = Some(self.silent_under_m[i]).filter(|z| z.is_finite());
        swept.into_iter().chain(silent).reduce(f64::min)
    }

    /// The robot stands with its underside at `points` and its skin silent: under each, nothing
    /// reaches higher.
    pub fn note_silent_skin(&mut self, points: &[Point3<f64>]) {
        for p in points.iter().filter(|p| self.table.contains(p.xy())) {
            let i = self.index_of(p.xy());
            self.silent_under_m[i] = self.silent_under_m[i].min(p.z);
        }
    }

    /// The cell holding `p`, a point on the table.
    fn index_of(&self, p: Point2<f64>) -> usize {
        let (table, (nx, ny)) = (self.table, (self.nx, self.ny));
        axis_cell(p.y, table.min.y, ny) * nx + axis_cell(p.x, table.min.x, nx)
    }

    /// Marks every cell inside `rect`; which cells those were.
    fn carve(&mut self, rect: &OrientedRect, mark: impl Fn(&mut CellKnowledge)) -> Vec<usize> {
        let corners = rect.corners();
        let index = axis_cell;
        let lo_x = corners.iter().map(|c| c.x).fold(f64::INFINITY, f64::min);
        let hi_x = corners
            .iter()
            .map(|c| c.x)
            .fold(f64::NEG_INFINITY, f64::max);
        let lo_y = corners.iter().map(|c| c.y).fold(f64::INFINITY, f64::min);
        let hi_y = corners
            .iter()
            .map(|c| c.y)
            .fold(f64::NEG_INFINITY, f64::max);
        if hi_x < self.table.min.x
            || lo_x > self.table.max.x
            || hi_y < self.table.min.y
            || lo_y > self.table.max.y
        {
            return Vec::new();
        }
        let mut marked = Vec::new();
        for iy in index(lo_y, self.table.min.y, self.ny)..=index(hi_y, self.table.min.y, self.ny) {
            for ix in
                index(lo_x, self.table.min.x, self.nx)..=index(hi_x, self.table.min.x, self.nx)
            {
                if rect.contains(self.cell_centre(ix, iy)) {
                    mark(&mut self.cells[iy * self.nx + ix]);
                    marked.push(iy * self.nx + ix);
                }
            }
        }
        marked
    }
}

/// The grid's column (or row) of `v` along an axis starting at `min` with `n` cells, the
/// nearest one for a value off the grid.
fn axis_cell(v: f64, min: f64, n: usize) -> usize {
    ((v - min) / CELL_M).floor().clamp(0.0, n as f64 - 1.0) as usize
}

#[cfg(test)]
mod tests {
    use nalgebra::Vector2;

    use super::*;
    use crate::algorithm1::SweepRole;
    use crate::geometry::Sweep;

    fn known_at(map: &TableMap, p: Point2<f64>) -> CellKnowledge {
        map.cells()
            .min_by(|a, b| (a.0 - p).norm().total_cmp(&(b.0 - p).norm()))
            .unwrap()
            .1
    }

    fn sweep_to(end_y: f64, contact: Option<f64>) -> Event {
        Event::Sweep {
            role: SweepRole::Line { index: 0 },
            sweep: Sweep {
                start: Point2::new(0.0, 0.9),
                end: Point2::new(0.0, end_y),
            },
            contact: contact.map(|y| Point2::new(0.0, y)),
            lead_m: 0.1,
            finger_width_m: 0.025,
        }
    }

    /// An estimate whose centre is 5 cm behind the surface felt at (`x`, 0.6).
    fn estimate_at(x: f64) -> Event {
        Event::CentreEstimate {
            p1: Point2::new(x, 0.6),
            v1: -Vector2::y(),
            p2: Point2::new(x, 0.6),
            v2: Vector2::x(),
            centre: Point2::new(x, 0.55),
            grasp_height_m: 0.1,
        }
    }

    #[test]
    fn a_silent_pan_carves_the_pads_path_and_a_touched_one_stops_short_of_the_touch() {
        let workcell = Workcell::default();
        let pan = |to_deg: f64, touched| Event::Pan {
            from_rad: 35f64.to_radians(),
            to_rad: to_deg.to_radians(),
            touched,
            arm: blindgrasp_model::ur10e::ScanArm::stretched(0.0),
        };
        let map = TableMap::from_events(&workcell, [&pan(145.0, false)]);
        // Straight ahead, within the forearm's reach, and beside the base.
        assert!(known_at(&map, Point2::new(0.0, 0.7)).swept_by_pads);
        assert!(known_at(&map, Point2::new(-0.3, 0.5)).swept_by_pads);
        // Behind the base nothing was swept.
        assert!(!known_at(&map, Point2::new(0.0, -0.1)).swept_by_pads);

        let stopped = TableMap::from_events(&workcell, [&pan(90.0, true)]);
        assert!(!known_at(&stopped, Point2::new(-0.3, 0.5)).swept_by_pads);
        let coverage = |m: &TableMap| {
            m.known_free_share(&OrientedRect {
                centre: Point2::new(0.0, 0.65),
                rear: Vector2::y(),
                half_length_m: 0.35,
                half_width_m: 0.3,
            })
        };
        assert!(coverage(&map) > 0.95, "{}", coverage(&map));
        assert!(coverage(&stopped) < coverage(&map));
    }

    #[test]
    fn a_sweep_carves_its_finger_path_up_to_the_contact() {
        let map = TableMap::from_events(&Workcell::default(), [&sweep_to(0.4, Some(0.7))]);
        // The finger's front reached 0.1 m past the tool centre, and no further.
        assert!(known_at(&map, Point2::new(0.0, 0.62)).probed);
        assert!(!known_at(&map, Point2::new(0.0, 0.58)).probed);
        assert!(!known_at(&map, Point2::new(0.03, 0.8)).probed);
        assert_eq!(map.contacts, [Point2::new(0.0, 0.6)]);
    }

    #[test]
    fn a_lying_objects_ends_are_not_surfaces_and_its_middle_moves_the_estimate() {
        let estimate = estimate_at(0.0);
        let Event::Sweep {
            sweep,
            contact,
            lead_m,
            finger_width_m,
            ..
        } = sweep_to(0.4, Some(0.7))
        else {
            unreachable!()
        };
        let end = Event::Sweep {
            role: SweepRole::LyingEnd,
            sweep,
            contact,
            lead_m,
            finger_width_m,
        };
        let middle = Event::LyingMiddle {
            estimate: Point2::new(0.0, 0.55),
            middle: Point2::new(0.0, 0.45),
        };
        let map = TableMap::from_events(&Workcell::default(), [&estimate, &end, &middle]);
        assert!(map.contacts.is_empty());
        assert!(known_at(&map, Point2::new(0.0, 0.62)).probed);
        assert_eq!(map.objects[0].centre, Point2::new(0.0, 0.45));
    }

    #[test]
    fn the_map_wants_another_look_at_what_no_placed_object_explains() {
        let workcell = Workcell::default();
        let placed = [sweep_to(0.4, Some(0.7)), estimate_at(0.0), Event::Released];
        assert!(!TableMap::from_events(&workcell, &placed).needs_another_look(0.10));
        // A surface felt far from the object that was placed.
        let elsewhere = [sweep_to(0.4, Some(0.7)), estimate_at(0.3), Event::Released];
        assert!(TableMap::from_events(&workcell, &elsewhere).needs_another_look(0.10));
        let left = [sweep_to(0.4, Some(0.7)), estimate_at(0.0), Event::GaveUp];
        let map = TableMap::from_events(&workcell, &left);
        assert_eq!(map.objects[0].state, ObjectState::LeftBehind);
        assert!(map.needs_another_look(0.10));
        assert!(TableMap::from_events(&workcell, &[Event::NothingFound]).needs_another_look(0.10));
    }

    #[test]
    fn the_known_top_is_nothing_where_the_probe_passed_the_pads_floor_where_they_swept() {
        let workcell = Workcell::default();
        let pan = Event::Pan {
            from_rad: 35f64.to_radians(),
            to_rad: 145f64.to_radians(),
            touched: false,
            arm: blindgrasp_model::ur10e::ScanArm::stretched(0.0),
        };
        let estimate = estimate_at(0.2);
        let events = [pan, sweep_to(0.4, Some(0.7)), estimate];
        let map = TableMap::from_events(&workcell, &events);
        let known = KnownGround {
            object_reach_m: 0.10,
            nothing_nearer_m: 0.18,
        };
        // The forearm's pads swept 10-11 cm over the table.
        let floor = map.known_top_at(Point2::new(-0.3, 0.5), &known).unwrap();
        assert!((0.09..0.12).contains(&floor), "{floor}");
        assert_eq!(map.known_top_at(Point2::new(0.0, 0.65), &known), Some(0.0));
        // Behind the base nothing was swept; beside the base's axis nothing stands.
        assert_eq!(map.known_top_at(Point2::new(0.3, -0.1), &known), None);
        assert_eq!(map.known_top_at(Point2::new(0.0, -0.1), &known), Some(0.0));
        // Under the robot standing with its skin silent, nothing reaches above it.
        let mut stood = map.clone();
        stood.note_silent_skin(&[Point3::new(0.3, -0.1, 0.2)]);
        assert_eq!(
            stood.known_top_at(Point2::new(0.3, -0.1), &known),
            Some(0.2)
        );
        // Near an object localized and still there, nothing is known; once placed, the ground
        // is what the pads saw.
        assert_eq!(map.known_top_at(Point2::new(0.25, 0.55), &known), None);
        let placed = TableMap::from_events(&workcell, events.iter().chain([&Event::Released]));
        let swept = placed
            .known_top_at(Point2::new(0.25, 0.55), &known)
            .unwrap();
        assert!((0.09..0.12).contains(&swept), "{swept}");
    }
}

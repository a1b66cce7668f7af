//! The rules of the free moves — the travels between stages and the carry — as pure
//! functions: what they watch, where they go to get out of a stop, where they rise to, and the
//! heights a travel tries to keep above the objects. `Session` drives them.

use nalgebra::{Point3, Vector2};

use blindgrasp_hardware::StopWhen;

use crate::config::FreeMoveWatch;
use crate::events::FreeMove;

/// What a free move of kind `motion` watches under `rule`, when `pads_clear` says no pad is
/// touched as it starts. The pads only in travels that start clear of every touch: a move off
/// a touch would stop at once, and a held object can rest against the arm's own pads.
pub fn watch(rule: FreeMoveWatch, motion: FreeMove, pads_clear: bool) -> StopWhen {
    let FreeMoveWatch::SkinAndForce { force_n, .. } = rule else {
        return StopWhen::NEVER;
    };
    StopWhen {
        skin_touch: motion == FreeMove::Travel && pads_clear,
        ..StopWhen::force_above(force_n)
    }
}

/// Where the tool climbs from `tcp` out of whatever stopped a free move.
pub fn climb_target(tcp: Point3<f64>, climb_m: f64) -> Point3<f64> {
    Point3::new(tcp.x, tcp.y, tcp.z + climb_m)
}

/// Where a rise from `tcp` to `travel_height_m` ends; `None` when the tool is there already
/// (within a millimetre).
pub fn rise_target(tcp: Point3<f64>, travel_height_m: f64) -> Option<Point3<f64>> {
    (tcp.z < travel_height_m - 1e-3).then(|| Point3::new(tcp.x, tcp.y, travel_height_m))
}

/// `distance_m` behind `from` against `direction`, at its height.
pub fn behind(from: Point3<f64>, direction: Vector2<f64>, distance_m: f64) -> Point3<f64> {
    Point3::new(
        from.x - direction.x * distance_m,
        from.y - direction.y * distance_m,
        from.z,
    )
}

/// The tool heights above a travel's end at `end_z_m` that its way above the objects tries
/// (`TravelRoute::AboveObjects`): `raise_step_m` apart up to `max_height_m`, lowest first.
pub fn heights_above(
    end_z_m: f64,
    raise_step_m: f64,
    max_height_m: f64,
) -> impl Iterator<Item = f64> {
    (1..)
        .map(move |k| end_z_m + k as f64 * raise_step_m)
        .take_while(move |&z| z <= max_height_m)
}

#[cfg(test)]
mod tests {
    use super::*;

    const WATCHED: FreeMoveWatch = FreeMoveWatch::SkinAndForce {
        force_n: 20.0,
        climb_m: 0.05,
    };

    #[test]
    fn a_travel_watches_the_pads_only_when_it_starts_clear_of_every_touch() {
        let clear = watch(WATCHED, FreeMove::Travel, true);
        assert!(clear.skin_touch);
        assert_eq!(clear.force_above_n, Some(20.0));
        assert!(!watch(WATCHED, FreeMove::Travel, false).skin_touch);
        // A held object can rest against the arm's own pads: a carry feels force only.
        let carry = watch(WATCHED, FreeMove::Carry, true);
        assert!(!carry.skin_touch);
        assert_eq!(carry.force_above_n, Some(20.0));
        assert_eq!(
            watch(FreeMoveWatch::Blind, FreeMove::Travel, true),
            StopWhen::NEVER
        );
    }

    #[test]
    fn a_rise_ends_at_the_travel_height_and_is_skipped_from_there() {
        let low = Point3::new(0.1, 0.6, 0.05);
        assert_eq!(rise_target(low, 0.4), Some(Point3::new(0.1, 0.6, 0.4)));
        assert_eq!(rise_target(Point3::new(0.1, 0.6, 0.3995), 0.4), None);
        assert_eq!(climb_target(low, 0.05), Point3::new(0.1, 0.6, 0.10));
        let back = behind(low, Vector2::y(), 0.02);
        assert!((back - Point3::new(0.1, 0.58, 0.05)).norm() < 1e-12);
    }

    #[test]
    fn a_way_above_the_objects_tries_each_raise_step_up_to_its_ceiling() {
        let heights: Vec<f64> = heights_above(0.3, 0.1, 0.65).collect();
        assert_eq!(heights.len(), 3);
        assert!((heights[0] - 0.4).abs() < 1e-12 && (heights[2] - 0.6).abs() < 1e-12);
        // A ceiling under the first step: no way above.
        assert_eq!(heights_above(0.3, 0.1, 0.35).count(), 0);
    }
}

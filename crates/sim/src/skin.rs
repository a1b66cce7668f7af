//! The AIRSKIN model: each pad is a box on its link that senses but does not collide; its
//! value rises with how far an object has pushed into it (the air cushion's compression).
//! Objects only: the table never triggers a pad, as in pyUR.

use rapier3d::parry::bounding_volume::{Aabb, BoundingVolume};
use rapier3d::parry::query;
use rapier3d::parry::shape::Cuboid;

use blindgrasp_hardware::{GRIPPER_PAD, PAD_COUNT, PadReading, SkinReading};
use blindgrasp_model::Pose;
use blindgrasp_model::scene::SensorSettings;
use blindgrasp_model::skin::PadBox;
use blindgrasp_model::ur10e::LinkFrames;
use blindgrasp_model::workcell::Workcell;

use crate::convert::{to_engine_pose, to_engine_vector};
use crate::noise::Noise;
use crate::physics::{Physics, ShapeAt, ShapePose};

struct Pad {
    layout: PadBox,
    shape: Cuboid,
    /// Pad centre in its link frame.
    local: Pose,
}

pub(crate) struct SkinSensor {
    pads: Vec<Pad>,
    noise: Noise,
    settings: SensorSettings,
    gain_per_m: f64,
    threshold: f64,
    gripper_band_m: f64,
    latest: SkinReading,
}

impl SkinSensor {
    pub fn new(seed: u64, settings: SensorSettings, workcell: &Workcell) -> Self {
        let pads = workcell
            .pads
            .into_iter()
            .map(|layout| Pad {
                shape: Cuboid::new(to_engine_vector(&layout.half_extents())),
                local: Pose::translation(layout.centre().x, layout.centre().y, layout.centre().z),
                layout,
            })
            .collect();
        SkinSensor {
            pads,
            noise: Noise::new(seed, 1),
            settings,
            gain_per_m: workcell.skin.gain_per_m,
            threshold: workcell.skin.touch_threshold,
            gripper_band_m: workcell.skin.gripper_band_m,
            latest: SkinReading {
                time_s: 0.0,
                pads: [PadReading {
                    value: Some(0.0),
                    touched: false,
                }; PAD_COUNT],
            },
        }
    }

    pub fn latest(&self) -> SkinReading {
        self.latest
    }

    /// Reads every pad at `time_s`.
    pub fn sample(
        &mut self,
        time_s: f64,
        frames: &LinkFrames,
        engine: &dyn Physics,
    ) -> SkinReading {
        let compression = self.compression_m(frames, engine);
        let pads = compression.map(|depth| {
            if self.noise.chance(self.settings.skin_dropout) {
                return PadReading::LOST;
            }
            let mut value =
                self.gain_per_m * depth + self.noise.symmetric(self.settings.skin_noise);
            let p_false = self.settings.skin_false_positive;
            if p_false > 0.0 && self.noise.chance(p_false) {
                // A pressure spike in the cushion: twice the threshold, nothing touching.
                value = value.max(2.0 * self.threshold);
            }
            PadReading::judged(value, self.threshold)
        });
        self.latest = SkinReading { time_s, pads };
        self.latest
    }

    /// How far objects push into each pad, m (the gripper channel: into its contact band);
    /// zero where nothing touches.
    pub fn compression_m(&self, frames: &LinkFrames, engine: &dyn Physics) -> [f64; PAD_COUNT] {
        let mut compression = [0.0f64; PAD_COUNT];
        // Each object shape's bounds once per sample, not once per pad.
        let objects: Vec<(ShapeAt, Aabb)> = engine
            .object_shapes()
            .map(|object| {
                let bounds = object.shape.compute_aabb(&object.pose);
                (object, bounds)
            })
            .collect();
        for (pad, depth) in self.pads.iter().zip(compression.iter_mut()) {
            let pose = to_engine_pose(&(frames.pose(pad.layout.link) * pad.local));
            let bounds = pad.shape.aabb(&pose);
            for object in &objects {
                if let Some(d) = penetration(&pose, &pad.shape, &bounds, object, 0.0) {
                    *depth = depth.max(d);
                }
            }
        }
        // The gripper channel: contact within a thin band of the gripper's rigid surface.
        for part in engine.gripper_shapes() {
            let (pose, shape) = (part.pose, part.shape);
            let bounds = shape.compute_aabb(&pose);
            for object in &objects {
                if let Some(d) = penetration(&pose, shape, &bounds, object, self.gripper_band_m) {
                    let depth = &mut compression[GRIPPER_PAD];
                    *depth = depth.max(d + self.gripper_band_m);
                }
            }
        }
        compression
    }
}

/// How deep `object` (with its bounds) reaches into the shape at `pose` with `bounds`
/// (negative: a gap smaller than `prediction_m`); `None` if farther.
fn penetration(
    pose: &ShapePose,
    shape: &dyn rapier3d::parry::shape::Shape,
    bounds: &Aabb,
    (object, object_bounds): &(ShapeAt, Aabb),
    prediction_m: f64,
) -> Option<f64> {
    if !bounds
        .loosened(prediction_m as f32)
        .intersects(object_bounds)
    {
        return None;
    }
    // A boolean overlap test is far cheaper than a penetration depth; most near pairs miss.
    if prediction_m == 0.0
        && query::intersection_test(pose, shape, &object.pose, object.shape)
            .is_ok_and(|test| !test.intersecting)
    {
        return None;
    }
    query::contact(pose, shape, &object.pose, object.shape, prediction_m as f32)
        .ok()
        .flatten()
        .map(|contact| -(contact.dist as f64))
}

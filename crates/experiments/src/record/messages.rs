//! Foxglove messages from the run's values: transforms, joint states, the cell and its
//! objects, the pads coloured by value, and what the method believed (areas, sweeps,
//! contacts, rays, centres, grasps). Pure functions; the recorder writes what they return.

use foxglove::messages::{
    ArrowPrimitive, Color, CubePrimitive, CylinderPrimitive, FrameTransform, FrameTransforms, Grid,
    JointState, JointStates, LinePrimitive, PackedElementField, Point3, Pose as FoxPose,
    Quaternion, SceneEntity, SceneUpdate, SpherePrimitive, Timestamp, Vector2 as FoxVector2,
    Vector3 as FoxVector3, line_primitive,
};
use nalgebra::{Point2, UnitQuaternion, Vector3};

use blindgrasp_hardware::tap::ObjectTruth;
use blindgrasp_hardware::{PadReading, SkinReading};
use blindgrasp_method::Event;
use blindgrasp_method::map::{CELL_M, TableMap};
use blindgrasp_model::objects::{ObjectKind, ObjectModel, Part};
use blindgrasp_model::skin::GRIPPER_PAD;
use blindgrasp_model::workcell::Workcell;
use blindgrasp_model::{Joints, Pose};

use super::robot_model::{ARM_JOINTS, ARM_LINKS, BASE_FRAME, FINGER_JOINTS, GRIPPER_FRAME, frames};

/// Simulated seconds as a message stamp (the recording's clock starts at the epoch).
pub fn stamp(time_s: f64) -> Timestamp {
    let nanos = nanos(time_s);
    Timestamp::new(
        (nanos / 1_000_000_000) as u32,
        (nanos % 1_000_000_000) as u32,
    )
}

pub fn nanos(time_s: f64) -> u64 {
    (time_s.max(0.0) * 1e9).round() as u64
}

pub fn transforms(
    workcell: &Workcell,
    time_s: f64,
    joints: &Joints,
    finger_openings_m: [f64; 2],
) -> FrameTransforms {
    let transforms = frames(workcell, joints, finger_openings_m)
        .into_iter()
        .map(|frame| FrameTransform {
            timestamp: Some(stamp(time_s)),
            parent_frame_id: frame.parent.into(),
            child_frame_id: frame.child.into(),
            translation: Some(vector(&frame.transform.translation.vector)),
            rotation: Some(quaternion(&frame.transform.rotation)),
        })
        .collect();
    FrameTransforms { transforms }
}

pub fn joint_states(time_s: f64, joints: &Joints, finger_openings_m: [f64; 2]) -> JointStates {
    let arm = ARM_JOINTS.iter().zip(joints.0).map(|(name, q)| (*name, q));
    let fingers = FINGER_JOINTS
        .iter()
        .zip(finger_openings_m)
        .map(|(name, q)| (*name, q));
    JointStates {
        timestamp: Some(stamp(time_s)),
        joints: arm
            .chain(fingers)
            .map(|(name, position)| JointState {
                name: name.into(),
                position: Some(position),
                ..Default::default()
            })
            .collect(),
    }
}

/// The table, the basket, the floor and every object where it truly is.
pub fn cell_scene(
    workcell: &Workcell,
    time_s: f64,
    models: &[ObjectModel],
    objects: &[ObjectTruth],
) -> SceneUpdate {
    let cell = &workcell.cell;
    let slab = |min: Point2<f64>, max: Point2<f64>, z0: f64, z1: f64, colour: Color| {
        cube(
            &Pose::translation(
                (min.x + max.x) / 2.0,
                (min.y + max.y) / 2.0,
                (z0 + z1) / 2.0,
            ),
            &Vector3::new(max.x - min.x, max.y - min.y, z1 - z0),
            colour,
        )
    };
    let table = slab(
        cell.table.min,
        cell.table.max,
        -cell.table_thickness_m,
        0.0,
        rgba(0.92, 0.88, 0.80, 1.0),
    );
    let floor = slab(
        cell.fence.min,
        cell.fence.max,
        cell.floor_z_m - 0.01,
        cell.floor_z_m,
        rgba(0.6, 0.6, 0.6, 1.0),
    );
    let (b, w) = (&cell.basket, cell.basket_wall_m);
    let (z0, z1) = (cell.basket_floor_z_m, cell.basket_rim_z_m);
    let crate_grey = rgba(0.35, 0.35, 0.4, 0.6);
    let walls = [
        slab(
            Point2::new(b.min.x - w, b.min.y - w),
            Point2::new(b.max.x + w, b.min.y),
            z0,
            z1,
            crate_grey,
        ),
        slab(
            Point2::new(b.min.x - w, b.max.y),
            Point2::new(b.max.x + w, b.max.y + w),
            z0,
            z1,
            crate_grey,
        ),
        slab(
            Point2::new(b.min.x - w, b.min.y),
            Point2::new(b.min.x, b.max.y),
            z0,
            z1,
            crate_grey,
        ),
        slab(
            Point2::new(b.max.x, b.min.y),
            Point2::new(b.max.x + w, b.max.y),
            z0,
            z1,
            crate_grey,
        ),
        slab(b.min, b.max, z0 - w, z0, crate_grey),
    ];
    let mut entities = vec![
        entity(time_s, "table", vec![table], vec![]),
        entity(time_s, "floor", vec![floor], vec![]),
        entity(time_s, "basket", walls.to_vec(), vec![]),
    ];
    for (i, (model, object)) in models.iter().zip(objects).enumerate() {
        entities.push(object_entity(time_s, i, model, object));
    }
    SceneUpdate {
        entities,
        ..Default::default()
    }
}

fn object_entity(time_s: f64, i: usize, model: &ObjectModel, object: &ObjectTruth) -> SceneEntity {
    let colour = object_colour(model.kind);
    let mut cubes = Vec::new();
    let mut cylinders = Vec::new();
    for part in &model.parts {
        match part {
            Part::Cuboid { half_m, centre_m } => cubes.push(cube(
                &(object.pose * Pose::translation(centre_m[0], centre_m[1], centre_m[2])),
                &(2.0 * Vector3::from(*half_m)),
                colour,
            )),
            Part::Cylinder {
                radius_m,
                height_m,
                base_m,
            } => cylinders.push(CylinderPrimitive {
                pose: Some(pose(
                    &(object.pose
                        * Pose::translation(base_m[0], base_m[1], base_m[2] + height_m / 2.0)),
                )),
                size: Some(FoxVector3 {
                    x: 2.0 * radius_m,
                    y: 2.0 * radius_m,
                    z: *height_m,
                }),
                bottom_scale: 1.0,
                top_scale: 1.0,
                color: Some(colour),
            }),
        }
    }
    SceneEntity {
        cylinders,
        ..entity(time_s, &format!("object/{i}"), cubes, vec![])
    }
}

fn object_colour(kind: ObjectKind) -> Color {
    match kind {
        ObjectKind::ChipsCan => rgba(0.85, 0.2, 0.15, 1.0),
        ObjectKind::MustardBottle => rgba(0.95, 0.8, 0.1, 1.0),
        ObjectKind::BleachCleanser => rgba(0.95, 0.95, 0.95, 1.0),
        ObjectKind::WindexBottle => rgba(0.2, 0.5, 0.95, 1.0),
        ObjectKind::WoodBlock => rgba(0.75, 0.55, 0.3, 1.0),
        ObjectKind::Box | ObjectKind::Cylinder => rgba(0.5, 0.7, 0.4, 1.0),
    }
}

/// Every pad as a box in its link's frame, coloured from clear (nothing) through orange to
/// red (at twice the touch threshold); a touch outlined white, a lost reading grey.
pub fn skin_scene(workcell: &Workcell, reading: &SkinReading) -> SceneUpdate {
    let threshold = workcell.skin.touch_threshold;
    let mut entities: Vec<SceneEntity> = workcell
        .pads
        .iter()
        .map(|pad| {
            let c = pad.centre();
            let size = 2.0 * pad.half_extents() + Vector3::repeat(0.004);
            let cube = cube(
                &Pose::translation(c.x, c.y, c.z),
                &size,
                pad_colour(&reading.pads[pad.index], threshold),
            );
            SceneEntity {
                frame_id: ARM_LINKS[pad.link.index()].into(),
                ..entity(
                    reading.time_s,
                    &format!("pad/{}", pad.index),
                    vec![cube],
                    vec![],
                )
            }
        })
        .collect();
    // The gripper channel covers the whole gripper: drawn as its body.
    let [body, ..] = workcell.gripper.boxes(0.0);
    let gripper = cube(
        &Pose::translation(body.0.x, body.0.y, body.0.z),
        &(2.0 * body.1 + Vector3::repeat(0.004)),
        pad_colour(&reading.pads[GRIPPER_PAD], threshold),
    );
    entities.push(SceneEntity {
        frame_id: GRIPPER_FRAME.into(),
        ..entity(
            reading.time_s,
            &format!("pad/{GRIPPER_PAD}"),
            vec![gripper],
            vec![],
        )
    });
    SceneUpdate {
        entities,
        ..Default::default()
    }
}

fn pad_colour(reading: &PadReading, threshold: f64) -> Color {
    match reading.value {
        None => rgba(0.5, 0.5, 0.5, 0.5),
        Some(value) => {
            let level = (value / (2.0 * threshold)).clamp(0.0, 1.0);
            let alpha = if reading.touched {
                0.9
            } else {
                0.1 + 0.6 * level
            };
            rgba(1.0, 0.8 * (1.0 - level), 0.1 * (1.0 - level), alpha)
        }
    }
}

/// The table map as a grid on the table top, one RGBA cell each: green where the pads swept,
/// blue where the probe's finger did, clear where nothing is known.
pub fn map_grid(time_s: f64, map: &TableMap) -> Grid {
    use foxglove::messages::packed_element_field::NumericType;
    let (columns, _, corner) = map.grid();
    let data: Vec<u8> = map
        .cells()
        .flat_map(|(_, known)| match (known.probed, known.swept_by_pads) {
            (true, _) => [70, 140, 210, 170],
            (false, true) => [90, 190, 90, 110],
            (false, false) => [0, 0, 0, 0],
        })
        .collect();
    let field = |name: &str, offset| PackedElementField {
        name: name.into(),
        offset,
        r#type: NumericType::Uint8 as i32,
    };
    Grid {
        timestamp: Some(stamp(time_s)),
        frame_id: BASE_FRAME.into(),
        pose: Some(FoxPose {
            // Just above the mat, under the method's marks.
            position: Some(FoxVector3 {
                x: corner.x,
                y: corner.y,
                z: 0.002,
            }),
            orientation: Some(quaternion(&UnitQuaternion::identity())),
        }),
        column_count: columns as u32,
        cell_size: Some(FoxVector2 {
            x: CELL_M,
            y: CELL_M,
        }),
        row_stride: 4 * columns as u32,
        cell_stride: 4,
        fields: vec![
            field("red", 0),
            field("green", 1),
            field("blue", 2),
            field("alpha", 3),
        ],
        data: data.into(),
    }
}

/// What an event showed the method, as entities that stay for the rest of the run; `index`
/// keeps their ids apart. `None` for events with nothing to draw.
pub fn method_scene(time_s: f64, index: usize, event: &Event) -> Option<SceneUpdate> {
    // On the table plane, a little above the mat so it is not hidden in it.
    let z = 0.003;
    let orange = rgba(0.9, 0.5, 0.1, 1.0);
    let id = |what: &str| format!("{what}/{index}");
    let entity = match event {
        Event::SkinTouch { area, .. } => {
            let corners = area.corners();
            let mut points: Vec<Point3> = corners.iter().map(|c| point(c.x, c.y, z)).collect();
            points.push(points[0]);
            let outline = line(
                line_primitive::Type::LineStrip,
                points,
                rgba(0.2, 0.35, 0.85, 1.0),
            );
            entity(time_s, &id("search_area"), vec![], vec![outline])
        }
        Event::Sweep { sweep, contact, .. } => {
            let path = line(
                line_primitive::Type::LineList,
                vec![
                    point(sweep.start.x, sweep.start.y, z),
                    point(sweep.end.x, sweep.end.y, z),
                ],
                rgba(0.5, 0.5, 0.5, 0.8),
            );
            SceneEntity {
                spheres: contact
                    .iter()
                    .map(|p| sphere(p.x, p.y, z, 0.012, orange))
                    .collect(),
                ..entity(time_s, &id("sweep"), vec![], vec![path])
            }
        }
        Event::CentreEstimate {
            p1,
            v1,
            p2,
            v2,
            centre,
            grasp_height_m,
        } => {
            let h = *grasp_height_m;
            let rays = [(p1, v1), (p2, v2)]
                .map(|(p, v)| {
                    let far = p + v * 0.35;
                    line(
                        line_primitive::Type::LineList,
                        vec![point(p.x, p.y, h), point(far.x, far.y, h)],
                        orange,
                    )
                })
                .to_vec();
            SceneEntity {
                spheres: vec![
                    sphere(p1.x, p1.y, h, 0.012, orange),
                    sphere(p2.x, p2.y, h, 0.012, orange),
                    sphere(centre.x, centre.y, h, 0.02, rgba(0.85, 0.1, 0.1, 1.0)),
                ],
                ..entity(time_s, &id("centre_estimate"), vec![], rays)
            }
        }
        Event::GraspAttempt {
            pose: grasp,
            success,
            ..
        } => {
            let colour = if *success {
                rgba(0.1, 0.65, 0.25, 1.0)
            } else {
                rgba(0.85, 0.1, 0.1, 1.0)
            };
            let along = Vector3::new(grasp.approach.x, grasp.approach.y, 0.0);
            let rotation = UnitQuaternion::rotation_between(&Vector3::x(), &along)
                .unwrap_or_else(UnitQuaternion::identity);
            let tail = grasp.centre - grasp.approach * 0.1;
            let arrow = ArrowPrimitive {
                pose: Some(pose(&Pose::from_parts(
                    Vector3::new(tail.x, tail.y, 0.1).into(),
                    rotation,
                ))),
                shaft_length: 0.08,
                shaft_diameter: 0.008,
                head_length: 0.02,
                head_diameter: 0.02,
                color: Some(colour),
            };
            SceneEntity {
                arrows: vec![arrow],
                ..entity(time_s, &id("grasp"), vec![], vec![])
            }
        }
        _ => return None,
    };
    Some(SceneUpdate {
        entities: vec![entity],
        ..Default::default()
    })
}

fn entity(
    time_s: f64,
    id: &str,
    cubes: Vec<CubePrimitive>,
    lines: Vec<LinePrimitive>,
) -> SceneEntity {
    SceneEntity {
        timestamp: Some(stamp(time_s)),
        frame_id: BASE_FRAME.into(),
        id: id.into(),
        cubes,
        lines,
        ..Default::default()
    }
}

fn cube(at: &Pose, size: &Vector3<f64>, colour: Color) -> CubePrimitive {
    CubePrimitive {
        pose: Some(pose(at)),
        size: Some(vector(size)),
        color: Some(colour),
    }
}

fn sphere(x: f64, y: f64, z: f64, diameter_m: f64, colour: Color) -> SpherePrimitive {
    SpherePrimitive {
        pose: Some(pose(&Pose::translation(x, y, z))),
        size: Some(FoxVector3 {
            x: diameter_m,
            y: diameter_m,
            z: diameter_m,
        }),
        color: Some(colour),
    }
}

fn line(kind: line_primitive::Type, points: Vec<Point3>, colour: Color) -> LinePrimitive {
    LinePrimitive {
        r#type: kind as i32,
        pose: Some(pose(&Pose::identity())),
        thickness: 3.0,
        scale_invariant: true,
        points,
        color: Some(colour),
        ..Default::default()
    }
}

fn point(x: f64, y: f64, z: f64) -> Point3 {
    Point3 { x, y, z }
}

fn rgba(r: f64, g: f64, b: f64, a: f64) -> Color {
    Color { r, g, b, a }
}

fn pose(p: &Pose) -> FoxPose {
    FoxPose {
        position: Some(vector(&p.translation.vector)),
        orientation: Some(quaternion(&p.rotation)),
    }
}

pub fn vector(v: &Vector3<f64>) -> FoxVector3 {
    FoxVector3 {
        x: v.x,
        y: v.y,
        z: v.z,
    }
}

fn quaternion(q: &UnitQuaternion<f64>) -> Quaternion {
    Quaternion {
        x: q.i,
        y: q.j,
        z: q.k,
        w: q.w,
    }
}

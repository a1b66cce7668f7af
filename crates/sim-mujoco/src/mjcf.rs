//! The workcell as an MJCF document: the same model the rapier world is built from, laid out
//! the way MuJoCo takes it. Every contact is an explicit `<pair>` (every geom has contype and
//! conaffinity 0), so each pair gets the friction the world's combine rule gives it — MuJoCo's
//! own rule takes the larger of the two sides' — and the floors' pairs get the world's
//! resistance to rolling and spinning as MuJoCo's condim-6 frictions.

use std::fmt::Write;

use nalgebra::{Matrix3, Vector3};

use blindgrasp_model::Pose;
use blindgrasp_model::geometry::{BASE_HEIGHT_M, BASE_RADIUS_M};
use blindgrasp_model::objects::Part;
use blindgrasp_model::scene::Scene;
use blindgrasp_model::ur10e::{Link, LinkFrames};
use blindgrasp_model::workcell::Workcell;
use blindgrasp_model::world::{MassLayout, Surface, World};

/// How the MJCF is built: the engine's settings that are not the workcell's.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MujocoSettings {
    /// MuJoCo's step, s: the rapier world's tick over its solver substeps, so both engines
    /// integrate at the same rate near contact.
    pub timestep_s: f64,
    /// The fingers' velocity servo gain, N per m/s: rapier's motor damping (1e3).
    pub finger_servo_gain_n_s_m: f64,
}

/// What a fixed geom brings to a contact: a floor resists rolling and spinning, a wall grips.
#[derive(Clone, Copy)]
enum Contact {
    Floor(Surface),
    Wall(f64),
}

impl Contact {
    fn friction(self) -> f64 {
        match self {
            Contact::Floor(surface) => surface.friction,
            Contact::Wall(friction) => friction,
        }
    }
}

/// A geom's name and what it meets.
struct Geom {
    name: String,
    friction: f64,
}

/// The names the world reads back by.
pub const PALM: &str = "palm";
pub const WELD: &str = "weld";
pub fn link_body(link: Link) -> String {
    format!("link{}", link.index())
}
pub fn finger(index: usize) -> String {
    format!("finger{index}")
}
pub fn object_body(index: usize) -> String {
    format!("object{index}")
}
pub fn object_geom(object: usize, part: usize) -> String {
    format!("object{object}_{part}")
}
pub fn arm_geom(index: usize) -> String {
    format!("arm{index}")
}

pub fn document(
    scene: &Scene,
    workcell: &Workcell,
    world: &World,
    frames: &LinkFrames,
    settings: &MujocoSettings,
) -> String {
    let surfaces = &world.config.surfaces;
    let combine = &world.config.combine;
    // The stiffest contact MuJoCo keeps stable: a time constant of two steps, critically
    // damped (docs/workcell.md, "The second engine"). Friction cones elliptic: rapier caps each
    // contact's tangent impulse by its length, a round cone, where MuJoCo's default pyramid
    // caps each of its edges. Resting objects sleep, as rapier's do; the robot never does.
    let solref = format!("{} 1", 2.0 * settings.timestep_s);
    let mut xml = String::new();
    let _ = write!(
        xml,
        "<mujoco model=\"blindgrasp\">\n<compiler angle=\"radian\" autolimits=\"true\"/>\n\
         <option timestep=\"{}\" gravity=\"0 0 -9.81\" integrator=\"implicitfast\" \
         cone=\"elliptic\" jacobian=\"sparse\">\n<flag sleep=\"enable\"/></option>\n\
         <default><geom contype=\"0\" conaffinity=\"0\"/></default>\n<worldbody>\n",
        settings.timestep_s
    );
    let fixed = fixed_geoms(&mut xml, workcell, surfaces);
    let arm = arm_links(&mut xml, workcell, frames, surfaces.arm.friction);
    let gripper = gripper(&mut xml, workcell, frames, surfaces, &solref);
    let objects: Vec<(Surface, Vec<Geom>)> = scene
        .objects
        .iter()
        .enumerate()
        .map(|(i, placed)| {
            let physics = world.object(placed);
            let layout = physics.layout(&placed.model);
            let geoms = object(&mut xml, i, placed, &layout, physics.surface.friction);
            (physics.surface, geoms)
        })
        .collect();
    xml.push_str("</worldbody>\n");
    let _ = write!(
        xml,
        "<equality><weld name=\"{WELD}\" body1=\"{}\" body2=\"{PALM}\" solref=\"{solref}\"/>\
         </equality>\n<actuator>\n",
        link_body(Link::Wrist3)
    );
    // Motors whose force the world computes at every step (`MujocoWorld::step`).
    for index in 0..2 {
        let _ = writeln!(
            xml,
            "<motor name=\"{f}\" joint=\"{f}\"/>",
            f = finger(index)
        );
    }
    xml.push_str("</actuator>\n<contact>\n");
    let pair = |xml: &mut String, a: &str, b: &str, friction: f64, floor: Option<(f64, f64)>| {
        let (condim, spin, roll) = match floor {
            Some((rolling_m, spinning_m)) => (6, spinning_m, rolling_m),
            None => (3, 0.0, 0.0),
        };
        let _ = writeln!(
            xml,
            "<pair geom1=\"{a}\" geom2=\"{b}\" condim=\"{condim}\" \
             friction=\"{friction} {friction} {spin} {roll} {roll}\" solref=\"{solref}\"/>"
        );
    };
    for (i, (surface, geoms)) in objects.iter().enumerate() {
        for geom in geoms {
            for (name, fixed) in &fixed {
                match *fixed {
                    Contact::Floor(floor) => {
                        let c = combine.on_floor(surface, &floor);
                        pair(
                            &mut xml,
                            &geom.name,
                            name,
                            c.friction,
                            Some((c.rolling_m, c.spinning_m)),
                        );
                    }
                    Contact::Wall(f) => pair(
                        &mut xml,
                        &geom.name,
                        name,
                        combine.friction(geom.friction, f),
                        None,
                    ),
                }
            }
            for other in arm.iter().chain(&gripper) {
                let f = combine.friction(geom.friction, other.friction);
                pair(&mut xml, &geom.name, &other.name, f, None);
            }
            for (_, later) in &objects[i + 1..] {
                for other in later {
                    let f = combine.friction(geom.friction, other.friction);
                    pair(&mut xml, &geom.name, &other.name, f, None);
                }
            }
        }
    }
    for part in &gripper {
        for (name, fixed) in &fixed {
            let f = combine.friction(part.friction, fixed.friction());
            pair(&mut xml, &part.name, name, f, None);
        }
    }
    xml.push_str("</contact>\n</mujoco>\n");
    xml
}

fn pose_attributes(pose: &Pose) -> String {
    let t = pose.translation.vector;
    let q = pose.rotation.quaternion();
    format!(
        "pos=\"{} {} {}\" quat=\"{} {} {} {}\"",
        t.x, t.y, t.z, q.w, q.i, q.j, q.k
    )
}

/// The fixed cell (`Cell::fixed_boxes`) and the robot's base column, as the rapier world
/// builds them.
fn fixed_geoms(
    xml: &mut String,
    workcell: &Workcell,
    surfaces: &blindgrasp_model::world::Surfaces,
) -> Vec<(String, Contact)> {
    let mut geoms = Vec::new();
    for fixed in workcell.cell.fixed_boxes() {
        let name = format!("fixed{}", geoms.len());
        let ([x, y, z], [hx, hy, hz]) = (fixed.centre_m, fixed.half_m);
        let _ = writeln!(
            xml,
            "<geom name=\"{name}\" type=\"box\" pos=\"{x} {y} {z}\" size=\"{hx} {hy} {hz}\"/>"
        );
        let contact = match surfaces.of_fixed(fixed.surface) {
            (_, Some(floor)) => Contact::Floor(floor),
            (friction, None) => Contact::Wall(friction),
        };
        geoms.push((name, contact));
    }
    let name = format!("fixed{}", geoms.len());
    let _ = writeln!(
        xml,
        "<geom name=\"{name}\" type=\"cylinder\" pos=\"0 0 {}\" size=\"{} {}\"/>",
        BASE_HEIGHT_M / 2.0,
        BASE_RADIUS_M,
        BASE_HEIGHT_M / 2.0
    );
    geoms.push((name, Contact::Wall(surfaces.arm.friction)));
    geoms
}

/// The arm's links as driven bodies: free bodies the world puts on the commanded path at every
/// step, with its speed (`MujocoWorld::step`), so that the weld and the contacts see how fast
/// they move — MuJoCo's mocap bodies have no speed, and a weld to one drags the gripper with a
/// damping force that grows with the arm's speed (10 N at 5 cm/s). Their mass is so large that
/// nothing the solver applies moves them within a step, and gravity is compensated.
fn arm_links(
    xml: &mut String,
    workcell: &Workcell,
    frames: &LinkFrames,
    friction: f64,
) -> Vec<Geom> {
    let mut geoms = Vec::new();
    for link in Link::ALL {
        let _ = writeln!(
            xml,
            "<body name=\"{name}\" {} gravcomp=\"1\" sleep=\"never\"><freejoint name=\"{name}\"/>\n\
             <inertial pos=\"0 0 0\" mass=\"{DRIVEN_MASS_KG}\" diaginertia=\"{DRIVEN_MASS_KG} \
             {DRIVEN_MASS_KG} {DRIVEN_MASS_KG}\"/>",
            pose_attributes(frames.pose(link)),
            name = link_body(link),
        );
        for capsule in workcell.capsules.iter().filter(|c| c.link == link) {
            let name = arm_geom(geoms.len());
            let (a, b) = (capsule.a, capsule.b);
            let _ = writeln!(
                xml,
                "<geom name=\"{name}\" type=\"capsule\" fromto=\"{} {} {} {} {} {}\" size=\"{}\" mass=\"0\"/>",
                a.x, a.y, a.z, b.x, b.y, b.z, capsule.radius_m
            );
            geoms.push(Geom { name, friction });
        }
        xml.push_str("</body>\n");
    }
    geoms
}

/// A driven link's mass, kg (and inertia, kg·m²): beside it the heaviest thing it meets (a
/// 1 kg gripper welded on, a pushed object) is nothing.
const DRIVEN_MASS_KG: f64 = 1.0e6;

/// The RG6: its body a free body welded to the flange, each finger on a slide joint whose
/// coordinate is the finger's inner face from the centre plane (open half way at the start).
fn gripper(
    xml: &mut String,
    workcell: &Workcell,
    frames: &LinkFrames,
    surfaces: &blindgrasp_model::world::Surfaces,
    solref: &str,
) -> Vec<Geom> {
    let rg6 = &workcell.gripper;
    let (b, f) = (rg6.body_half_m, rg6.finger_half_m);
    let _ = writeln!(
        xml,
        "<body name=\"{PALM}\" {} sleep=\"never\"><freejoint name=\"{PALM}\"/>\n\
         <geom name=\"{PALM}\" type=\"box\" pos=\"0 0 {}\" size=\"{} {} {}\" mass=\"{}\"/>",
        pose_attributes(frames.flange()),
        rg6.body_centre_z_m,
        b.x,
        b.y,
        b.z,
        rg6.body_mass_kg
    );
    let mut geoms = vec![Geom {
        name: PALM.into(),
        friction: surfaces.gripper_body.friction,
    }];
    for (index, sign) in [(0, 1.0), (1, -1.0)] {
        let name = finger(index);
        let _ = writeln!(
            xml,
            "<body name=\"{name}\" pos=\"0 {} {}\"><joint name=\"{name}\" type=\"slide\" \
             axis=\"0 {sign} 0\" range=\"0 {}\" solreflimit=\"{solref}\"/>\n<geom name=\"{name}\" type=\"box\" \
             size=\"{} {} {}\" mass=\"{}\"/></body>",
            sign * f.y,
            rg6.finger_centre_z_m,
            rg6.max_opening_m / 2.0,
            f.x,
            f.y,
            f.z,
            rg6.finger_mass_kg
        );
        geoms.push(Geom {
            name,
            friction: surfaces.finger.friction,
        });
    }
    xml.push_str("</body>\n");
    geoms
}

/// One object: a free body at the scene's start pose, a geom per part, and its mass laid out
/// as the world says (the spread share through the parts by volume, the lumped solid where
/// it sits) as one explicit inertia.
fn object(
    xml: &mut String,
    index: usize,
    placed: &blindgrasp_model::scene::PlacedObject,
    layout: &MassLayout,
    friction: f64,
) -> Vec<Geom> {
    let (mass_kg, centre, inertia) = inertia(&placed.model.parts, layout);
    let _ = writeln!(
        xml,
        "<body name=\"{}\" {}><freejoint/>\n<inertial pos=\"{} {} {}\" mass=\"{mass_kg}\" \
         fullinertia=\"{} {} {} {} {} {}\"/>",
        object_body(index),
        pose_attributes(&placed.start_pose()),
        centre.x,
        centre.y,
        centre.z,
        inertia[(0, 0)],
        inertia[(1, 1)],
        inertia[(2, 2)],
        inertia[(0, 1)],
        inertia[(0, 2)],
        inertia[(1, 2)]
    );
    let geoms = placed
        .model
        .parts
        .iter()
        .enumerate()
        .map(|(p, part)| {
            let name = object_geom(index, p);
            let _ = match *part {
                Part::Cylinder {
                    radius_m,
                    height_m,
                    base_m,
                } => writeln!(
                    xml,
                    "<geom name=\"{name}\" type=\"cylinder\" pos=\"{} {} {}\" size=\"{radius_m} {}\"/>",
                    base_m[0],
                    base_m[1],
                    base_m[2] + height_m / 2.0,
                    height_m / 2.0
                ),
                Part::Cuboid { half_m, centre_m } => writeln!(
                    xml,
                    "<geom name=\"{name}\" type=\"box\" pos=\"{} {} {}\" size=\"{} {} {}\"/>",
                    centre_m[0], centre_m[1], centre_m[2], half_m[0], half_m[1], half_m[2]
                ),
            };
            Geom { name, friction }
        })
        .collect();
    xml.push_str("</body>\n");
    geoms
}

/// A part's volume, centre and inertia per unit mass about its centre, in the object frame.
fn part_solid(part: &Part) -> (f64, Vector3<f64>, Matrix3<f64>) {
    match *part {
        Part::Cylinder {
            radius_m: r,
            height_m: h,
            base_m,
        } => {
            let side = (3.0 * r * r + h * h) / 12.0;
            (
                std::f64::consts::PI * r * r * h,
                Vector3::new(base_m[0], base_m[1], base_m[2] + h / 2.0),
                Matrix3::from_diagonal(&Vector3::new(side, side, r * r / 2.0)),
            )
        }
        Part::Cuboid { half_m, centre_m } => {
            let [x, y, z] = half_m.map(|h| 4.0 * h * h);
            (
                8.0 * half_m[0] * half_m[1] * half_m[2],
                Vector3::from(centre_m),
                Matrix3::from_diagonal(&Vector3::new(y + z, x + z, x + y)) / 12.0,
            )
        }
    }
}

/// The whole object's mass, centre of mass and inertia about it (object frame).
fn inertia(parts: &[Part], layout: &MassLayout) -> (f64, Vector3<f64>, Matrix3<f64>) {
    let solids: Vec<_> = parts.iter().map(part_solid).collect();
    let volume: f64 = solids.iter().map(|(v, _, _)| v).sum();
    let mut masses: Vec<(f64, Vector3<f64>, Matrix3<f64>)> = solids
        .iter()
        .map(|(v, c, i)| {
            let m = layout.spread_kg * v / volume;
            (m, *c, i * m)
        })
        .collect();
    if let Some(lumped) = layout.lumped {
        masses.push((
            lumped.mass_kg,
            Vector3::from(lumped.centre_m),
            Matrix3::from_diagonal(&Vector3::from(lumped.principal_inertia_kg_m2)),
        ));
    }
    let mass: f64 = masses.iter().map(|(m, _, _)| m).sum();
    let centre = masses.iter().map(|(m, c, _)| c * *m).sum::<Vector3<f64>>() / mass;
    let inertia = masses
        .iter()
        .map(|(m, c, i)| {
            let d = c - centre;
            i + (Matrix3::identity() * d.norm_squared() - d * d.transpose()) * *m
        })
        .sum();
    (mass, centre, inertia)
}

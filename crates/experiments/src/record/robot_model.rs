//! The robot as ROS sees it: named frames in a tree rooted at `base_link` (REP 103/105; the
//! arm's names are `ur_description`'s), their transforms at any joint configuration, and a
//! URDF generated from the workcell model so a viewer draws the robot from `/tf`.

use std::fmt::Write as _;

use nalgebra::{UnitQuaternion, Vector3};

use blindgrasp_model::skin::PadBox;
use blindgrasp_model::ur10e::Link;
use blindgrasp_model::workcell::Workcell;
use blindgrasp_model::{Joints, Pose};

pub const BASE_FRAME: &str = "base_link";
pub const ARM_LINKS: [&str; 6] = [
    "shoulder_link",
    "upper_arm_link",
    "forearm_link",
    "wrist_1_link",
    "wrist_2_link",
    "wrist_3_link",
];
pub const ARM_JOINTS: [&str; 6] = [
    "shoulder_pan_joint",
    "shoulder_lift_joint",
    "elbow_joint",
    "wrist_1_joint",
    "wrist_2_joint",
    "wrist_3_joint",
];
/// The RG6 body, rigid on the flange (the flange frame itself: tool axis +z, fingers along y).
pub const GRIPPER_FRAME: &str = "rg6_base_link";
/// Each finger's frame sits at the finger box's centre; the +y finger first.
pub const FINGER_FRAMES: [&str; 2] = ["rg6_finger_pos_y", "rg6_finger_neg_y"];
pub const FINGER_JOINTS: [&str; 2] = ["rg6_finger_pos_y_joint", "rg6_finger_neg_y_joint"];
pub const TCP_FRAME: &str = "tcp";

/// The UR10e's maximum joint torques, N·m (Universal Robots, "Max. joint torques", as in
/// `ur_description`'s joint limits): a URDF's revolute joint must state one.
const MAX_JOINT_TORQUE_NM: [f64; 6] = [330.0, 330.0, 150.0, 56.0, 56.0, 56.0];

/// One edge of the frame tree.
#[derive(Debug, Clone, PartialEq)]
pub struct Frame {
    pub parent: &'static str,
    pub child: &'static str,
    /// The child's pose in the parent's frame.
    pub transform: Pose,
}

/// Every frame of the robot at `joints`, each finger's inner face `finger_openings_m` from
/// the gripper's centre plane; parents before children.
pub fn frames(workcell: &Workcell, joints: &Joints, finger_openings_m: [f64; 2]) -> Vec<Frame> {
    let links = workcell.arm.link_frames(joints);
    let mut frames = Vec::with_capacity(10);
    let mut parent_pose = Pose::identity();
    let mut parent = BASE_FRAME;
    for link in Link::ALL {
        let pose = links.pose(link);
        frames.push(Frame {
            parent,
            child: ARM_LINKS[link.index()],
            transform: parent_pose.inverse() * pose,
        });
        (parent, parent_pose) = (ARM_LINKS[link.index()], *pose);
    }
    let rg6 = &workcell.gripper;
    frames.push(Frame {
        parent,
        child: GRIPPER_FRAME,
        transform: Pose::identity(),
    });
    for (k, sign) in [1.0, -1.0].into_iter().enumerate() {
        let y = sign * (finger_openings_m[k] + rg6.finger_half_m.y);
        frames.push(Frame {
            parent: GRIPPER_FRAME,
            child: FINGER_FRAMES[k],
            transform: Pose::translation(0.0, y, rg6.finger_centre_z_m),
        });
    }
    frames.push(Frame {
        parent: GRIPPER_FRAME,
        child: TCP_FRAME,
        transform: rg6.flange_from_tcp(),
    });
    frames
}

/// The URDF of the arm, its pads and the gripper: the arm's collision capsules and the
/// gripper's boxes as visuals and collisions, the pads as visuals; joint origins, axes and
/// limits from the workcell model.
pub fn urdf(workcell: &Workcell) -> String {
    let zero = frames(workcell, &Joints([0.0; 6]), [0.0; 2]);
    let mut links: Vec<(&str, String)> = vec![(BASE_FRAME, String::new())];
    for (i, name) in ARM_LINKS.iter().enumerate() {
        links.push((name, arm_link_geometry(workcell, Link::ALL[i])));
    }
    let rg6 = &workcell.gripper;
    let [body, finger, _] = rg6.boxes(0.0);
    links.push((
        GRIPPER_FRAME,
        box_element(
            &Pose::translation(body.0.x, body.0.y, body.0.z),
            &body.1,
            "rg6",
            true,
        ),
    ));
    for name in FINGER_FRAMES {
        links.push((name, box_element(&Pose::identity(), &finger.1, "rg6", true)));
    }
    links.push((TCP_FRAME, String::new()));

    let mut text = String::from("<?xml version=\"1.0\"?>\n<robot name=\"ur10e_airskin_rg6\">\n");
    text.push_str("  <material name=\"arm\"><color rgba=\"0.75 0.75 0.78 1\"/></material>\n");
    text.push_str("  <material name=\"pad\"><color rgba=\"0.25 0.45 0.85 0.35\"/></material>\n");
    text.push_str("  <material name=\"rg6\"><color rgba=\"0.2 0.2 0.2 1\"/></material>\n");
    for (name, geometry) in &links {
        let _ = writeln!(text, "  <link name=\"{name}\">\n{geometry}  </link>");
    }
    for (i, frame) in zero.iter().enumerate().take(6) {
        let axis = joint_axis(workcell, i);
        let limits = &workcell.arm.limits;
        let _ = writeln!(
            text,
            "  <joint name=\"{}\" type=\"revolute\">\n    <parent link=\"{}\"/>\n    <child link=\"{}\"/>\n    {}\n    <axis xyz=\"{} {} {}\"/>\n    <limit lower=\"{}\" upper=\"{}\" effort=\"{}\" velocity=\"{}\"/>\n  </joint>",
            ARM_JOINTS[i],
            frame.parent,
            frame.child,
            origin(&frame.transform),
            axis.x,
            axis.y,
            axis.z,
            limits.min_rad[i],
            limits.max_rad[i],
            MAX_JOINT_TORQUE_NM[i],
            limits.speed_rad_s[i]
        );
    }
    let _ = writeln!(
        text,
        "  <joint name=\"rg6_mount\" type=\"fixed\">\n    <parent link=\"{}\"/>\n    <child link=\"{GRIPPER_FRAME}\"/>\n    {}\n  </joint>",
        ARM_LINKS[5],
        origin(&zero[6].transform)
    );
    for k in 0..2 {
        let sign = if k == 0 { 1.0 } else { -1.0 };
        let _ = writeln!(
            text,
            "  <joint name=\"{}\" type=\"prismatic\">\n    <parent link=\"{GRIPPER_FRAME}\"/>\n    <child link=\"{}\"/>\n    {}\n    <axis xyz=\"0 {sign} 0\"/>\n    <limit lower=\"0\" upper=\"{}\" effort=\"{}\" velocity=\"{}\"/>\n  </joint>",
            FINGER_JOINTS[k],
            FINGER_FRAMES[k],
            origin(&zero[7 + k].transform),
            rg6.max_opening_m / 2.0,
            rg6.max_force_n,
            rg6.finger_speed_m_s
        );
    }
    let _ = writeln!(
        text,
        "  <joint name=\"tcp_joint\" type=\"fixed\">\n    <parent link=\"{GRIPPER_FRAME}\"/>\n    <child link=\"{TCP_FRAME}\"/>\n    {}\n  </joint>",
        origin(&zero[9].transform)
    );
    text.push_str("</robot>\n");
    text
}

/// The unit axis joint `i` turns its child about, in the child's frame at zero: measured from
/// the model by turning that joint alone, so the URDF cannot disagree with the kinematics.
fn joint_axis(workcell: &Workcell, i: usize) -> Vector3<f64> {
    let step_rad = 1e-3;
    let mut q = Joints([0.0; 6]);
    let at_zero = frames(workcell, &q, [0.0; 2])[i].transform;
    q[i] = step_rad;
    let turned = frames(workcell, &q, [0.0; 2])[i].transform;
    let turn = (at_zero.inverse() * turned).rotation.scaled_axis() / step_rad;
    turn.map(|c| (c * 1e6).round() / 1e6)
}

fn arm_link_geometry(workcell: &Workcell, link: Link) -> String {
    let mut text = String::new();
    for capsule in workcell.capsules.iter().filter(|c| c.link == link) {
        let along = capsule.b - capsule.a;
        let rotation =
            UnitQuaternion::rotation_between(&Vector3::z(), &along).unwrap_or_else(|| {
                UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI)
            });
        let middle = nalgebra::center(&capsule.a, &capsule.b);
        let pose = Pose::from_parts(middle.coords.into(), rotation);
        let cylinder = format!(
            "<cylinder radius=\"{}\" length=\"{}\"/>",
            capsule.radius_m,
            along.norm()
        );
        text.push_str(&shape_element(&pose, &cylinder, "arm", true));
        for end in [capsule.a, capsule.b] {
            let sphere = format!("<sphere radius=\"{}\"/>", capsule.radius_m);
            text.push_str(&shape_element(
                &Pose::translation(end.x, end.y, end.z),
                &sphere,
                "arm",
                true,
            ));
        }
    }
    for pad in workcell.pads.iter().filter(|p| p.link == link) {
        text.push_str(&pad_element(pad));
    }
    text
}

fn pad_element(pad: &PadBox) -> String {
    let c = pad.centre();
    box_element(
        &Pose::translation(c.x, c.y, c.z),
        &pad.half_extents(),
        "pad",
        false,
    )
}

fn box_element(pose: &Pose, half: &Vector3<f64>, material: &str, collides: bool) -> String {
    let geometry = format!(
        "<box size=\"{} {} {}\"/>",
        2.0 * half.x,
        2.0 * half.y,
        2.0 * half.z
    );
    shape_element(pose, &geometry, material, collides)
}

fn shape_element(pose: &Pose, geometry: &str, material: &str, collides: bool) -> String {
    let origin = origin(pose);
    let mut text = format!(
        "    <visual>\n      {origin}\n      <geometry>{geometry}</geometry>\n      <material name=\"{material}\"/>\n    </visual>\n"
    );
    if collides {
        let _ = write!(
            text,
            "    <collision>\n      {origin}\n      <geometry>{geometry}</geometry>\n    </collision>\n"
        );
    }
    text
}

/// `<origin>` of a pose: URDF's roll-pitch-yaw is nalgebra's Euler angles (R = Rz·Ry·Rx).
fn origin(pose: &Pose) -> String {
    let t = pose.translation.vector;
    let (roll, pitch, yaw) = pose.rotation.euler_angles();
    let [x, y, z, roll, pitch, yaw] = [t.x, t.y, t.z, roll, pitch, yaw].map(picometres);
    format!("<origin xyz=\"{x} {y} {z}\" rpy=\"{roll} {pitch} {yaw}\"/>")
}

/// `value` to 12 decimals: the model's round-off (1e-17 m, -0) kept out of the file.
fn picometres(value: f64) -> f64 {
    let rounded = (value * 1e12).round() / 1e12;
    if rounded == 0.0 { 0.0 } else { rounded }
}

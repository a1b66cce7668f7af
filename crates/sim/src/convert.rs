//! Between the model's f64 nalgebra types and the engine's f32 glam types. Nothing of the
//! engine's leaves this crate.

use nalgebra::{Quaternion, UnitQuaternion, Vector3};
use rapier3d::math::{Pose as EnginePose, Rotation, Vector};

use blindgrasp_model::Pose;

pub fn to_engine_vector(v: &Vector3<f64>) -> Vector {
    Vector::new(v.x as f32, v.y as f32, v.z as f32)
}

pub fn to_engine_pose(pose: &Pose) -> EnginePose {
    let q = pose.rotation.quaternion();
    EnginePose::from_parts(
        to_engine_vector(&pose.translation.vector),
        Rotation::from_xyzw(q.i as f32, q.j as f32, q.k as f32, q.w as f32).normalize(),
    )
}

pub fn from_engine_vector(v: Vector) -> Vector3<f64> {
    Vector3::new(v.x as f64, v.y as f64, v.z as f64)
}

pub fn from_engine_pose(pose: &EnginePose) -> Pose {
    let r = pose.rotation;
    Pose::from_parts(
        nalgebra::Translation3::from(from_engine_vector(pose.translation)),
        UnitQuaternion::from_quaternion(Quaternion::new(
            r.w as f64, r.x as f64, r.y as f64, r.z as f64,
        )),
    )
}

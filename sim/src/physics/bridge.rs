//! The one module that touches rapier's math types (glamx, f32). Ground truth stays nalgebra f64;
//! only values handed to the physics engine and joint coordinates read back cross this bridge.

use handeye_solver::Pose;
use nalgebra::Vector3;
use rapier3d::math::{
    Pose as RapierPose, Real, Rotation as RapierRotation, Vector as RapierVector,
};

/// A nalgebra f64 vector as rapier's vector.
pub(crate) fn vector(v: &Vector3<f64>) -> RapierVector {
    RapierVector::new(v.x as Real, v.y as Real, v.z as Real)
}

/// A nalgebra f64 pose as rapier's pose.
pub(crate) fn pose(p: &Pose) -> RapierPose {
    let q = p.rotation.quaternion();
    let rotation =
        RapierRotation::from_xyzw(q.i as Real, q.j as Real, q.k as Real, q.w as Real).normalize();
    RapierPose::from_parts(vector(&p.translation.vector), rotation)
}

/// A rapier scalar (joint coordinate) as f64.
pub(crate) fn scalar(v: Real) -> f64 {
    f64::from(v)
}

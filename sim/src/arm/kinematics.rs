//! Forward kinematics and the geometric Jacobian of a six-axis serial arm described by
//! Denavit-Hartenberg parameters (standard or modified), with joint limits and a tool offset.

use handeye_solver::Pose;
use nalgebra::{Matrix6, SVector, Translation3, UnitQuaternion, Vector3};

use super::ArmError;

/// Joint angles of the six axes, radians.
pub type Joints = SVector<f64, 6>;

/// Which Denavit-Hartenberg convention the link parameters follow.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DhConvention {
    /// Standard (distal) DH: `T_i = Rz(theta_i) Tz(d_i) Tx(a_i) Rx(alpha_i)`.
    Standard,
    /// Modified (proximal, Craig) DH: `T_i = Rx(alpha_{i-1}) Tx(a_{i-1}) Rz(theta_i) Tz(d_i)`,
    /// with `a` and `alpha` of link i stored in link i.
    Modified,
}

/// One link's DH parameters and joint limits.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DhLink {
    /// Link length `a`, metres.
    pub a_m: f64,
    /// Link twist `alpha`, radians.
    pub alpha_rad: f64,
    /// Link offset `d`, metres.
    pub d_m: f64,
    /// Added to the joint angle: `theta = q + theta_offset`, radians.
    pub theta_offset_rad: f64,
    /// Lower joint limit on `q`, radians.
    pub min_rad: f64,
    /// Upper joint limit on `q`, radians.
    pub max_rad: f64,
}

impl DhLink {
    fn transform(&self, convention: DhConvention, q: f64) -> Pose {
        let theta = q + self.theta_offset_rad;
        let rz = Pose::from_parts(
            Translation3::new(0.0, 0.0, self.d_m),
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), theta),
        );
        let rx = Pose::from_parts(
            Translation3::new(self.a_m, 0.0, 0.0),
            UnitQuaternion::from_axis_angle(&Vector3::x_axis(), self.alpha_rad),
        );
        match convention {
            DhConvention::Standard => rz * rx,
            DhConvention::Modified => rx * rz,
        }
    }
}

/// A six-axis serial arm.
#[derive(Debug, Clone, PartialEq)]
pub struct Arm {
    /// Name of the model, e.g. `"ur5e"`.
    pub name: String,
    /// Convention of `links`.
    pub convention: DhConvention,
    /// The six links, from the base outwards.
    pub links: [DhLink; 6],
    /// Pose of the flange in the last DH frame (the tool offset).
    pub last_from_flange: Pose,
}

impl Arm {
    /// Checks that every parameter is finite and every joint range non-empty.
    pub fn validate(&self) -> Result<(), ArmError> {
        for (i, l) in self.links.iter().enumerate() {
            let values = [
                l.a_m,
                l.alpha_rad,
                l.d_m,
                l.theta_offset_rad,
                l.min_rad,
                l.max_rad,
            ];
            if values.iter().any(|v| !v.is_finite()) || l.min_rad > l.max_rad {
                return Err(ArmError::InvalidModel {
                    reason: format!(
                        "link {} of {} has non-finite parameters or empty limits",
                        i + 1,
                        self.name
                    ),
                });
            }
        }
        Ok(())
    }

    /// The pose of every joint frame in the base frame: entry i is the frame whose z axis is
    /// joint i+1's axis (entry 0 is the base for standard DH), and the last entry is the flange.
    pub fn frames(&self, q: &Joints) -> [Pose; 7] {
        let mut out = [Pose::identity(); 7];
        let mut t = Pose::identity();
        for (i, link) in self.links.iter().enumerate() {
            match self.convention {
                DhConvention::Standard => {
                    out[i] = t;
                    t *= link.transform(self.convention, q[i]);
                }
                DhConvention::Modified => {
                    t *= link.transform(self.convention, q[i]);
                    out[i] = t;
                }
            }
        }
        out[6] = t * self.last_from_flange;
        out
    }

    /// Forward kinematics: the flange pose in the base frame.
    pub fn forward(&self, q: &Joints) -> Pose {
        let mut t = Pose::identity();
        for (i, link) in self.links.iter().enumerate() {
            t *= link.transform(self.convention, q[i]);
        }
        t * self.last_from_flange
    }

    /// The geometric Jacobian at `q`: rows (angular velocity, linear velocity of the flange
    /// origin), both in the base frame, per unit joint rate.
    pub fn jacobian(&self, q: &Joints) -> Matrix6<f64> {
        let frames = self.frames(q);
        let p = frames[6].translation.vector;
        let mut j = Matrix6::zeros();
        for (i, frame) in frames.iter().take(6).enumerate() {
            let z: Vector3<f64> = frame.rotation * Vector3::z();
            let o = frame.translation.vector;
            j.fixed_view_mut::<3, 1>(0, i).copy_from(&z);
            j.fixed_view_mut::<3, 1>(3, i).copy_from(&z.cross(&(p - o)));
        }
        j
    }

    /// Whether every joint is within its limits (inclusive).
    pub fn within_limits(&self, q: &Joints) -> bool {
        self.links
            .iter()
            .zip(q.iter())
            .all(|(l, v)| *v >= l.min_rad && *v <= l.max_rad)
    }

    /// The first joint outside its limits, as (index, angle).
    pub fn limit_violation(&self, q: &Joints) -> Option<(usize, f64)> {
        self.links
            .iter()
            .zip(q.iter())
            .position(|(l, v)| *v < l.min_rad || *v > l.max_rad)
            .map(|i| (i, q[i]))
    }
}

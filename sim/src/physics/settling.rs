//! Dynamic settling: the arm as a rapier multibody with a force-based PD position motor on each
//! joint, link masses and the board as payload under gravity. The commanded joints are what the
//! controller reports; the joints after the settling time are the truth. The steady-state error
//! is the gravity torque over the motor stiffness, which [`static_deflection`] predicts from our
//! own kinematics as a cross-check.

use handeye_solver::Pose;
use nalgebra::{Point3, Translation3, UnitQuaternion, Vector3};
use rapier3d::prelude::{
    GenericJointBuilder, IntegrationParameters, JointAxesMask, JointAxis, MassProperties,
    MotorModel, MultibodyJointHandle, PhysicsWorld, RigidBodyBuilder,
};

use super::bridge;
use crate::arm::{Arm, Joints};

/// Masses, motors and gravity of the dynamic model.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Dynamics {
    /// Mass of each moving link, kg, centred between its joint and the next (link 6: at the
    /// flange). Default: a 6 kg-class arm, (9, 7, 3.5, 2.5, 1.2, 0.5).
    pub link_masses_kg: [f64; 6],
    /// Payload on the flange (the board and its mount), kg. Default: 1.0.
    pub payload_kg: f64,
    /// Payload centre of mass in the flange frame, metres. Default: 60 mm along flange z.
    pub payload_com_m: Vector3<f64>,
    /// Motor stiffness per joint, N m / rad. Default: (2e5, 2e5, 1e5, 3e4, 3e4, 1e4).
    pub stiffness_nm_per_rad: [f64; 6],
    /// Motor damping per joint, N m s / rad; `None` picks near-critical damping for each joint.
    /// Default: `None`.
    pub damping_nms_per_rad: Option<[f64; 6]>,
    /// Gravity in the base frame, m/s^2. Default: (0, 0, -9.81).
    pub gravity_m_s2: Vector3<f64>,
    /// Simulated time before the joints are read (over a further tenth of it), seconds.
    /// Default: 1.0.
    pub settle_time_s: f64,
    /// Time step, seconds. Default: 1/1000.
    pub dt_s: f64,
}

impl Default for Dynamics {
    fn default() -> Self {
        Self {
            link_masses_kg: [9.0, 7.0, 3.5, 2.5, 1.2, 0.5],
            payload_kg: 1.0,
            payload_com_m: Vector3::new(0.0, 0.0, 0.06),
            stiffness_nm_per_rad: [2e5, 2e5, 1e5, 3e4, 3e4, 1e4],
            damping_nms_per_rad: None,
            gravity_m_s2: Vector3::new(0.0, 0.0, -9.81),
            settle_time_s: 1.0,
            dt_s: 1e-3,
        }
    }
}

/// A dynamic model that cannot be simulated.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SettlingError {
    /// A parameter is out of range.
    #[error("invalid dynamics setting `{key}`: {reason}")]
    Invalid {
        /// The setting.
        key: &'static str,
        /// What was expected.
        reason: String,
    },
    /// The simulation did not come to rest (too little damping or too large a time step).
    #[error(
        "the arm did not settle within {time_s} s: a joint still moves by {spread_rad:.3e} rad"
    )]
    NotSettled {
        /// Simulated settling time.
        time_s: f64,
        /// Largest range of a joint coordinate over the reading window, radians.
        spread_rad: f64,
    },
}

impl Dynamics {
    fn validate(&self) -> Result<(), SettlingError> {
        let positive = |key, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(SettlingError::Invalid {
                    key,
                    reason: format!("must be a positive number, got {v}"),
                })
            }
        };
        for &m in &self.link_masses_kg {
            positive("link_masses_kg", m)?;
        }
        for &k in &self.stiffness_nm_per_rad {
            positive("stiffness_nm_per_rad", k)?;
        }
        positive("settle_time_s", self.settle_time_s)?;
        positive("dt_s", self.dt_s)?;
        if !(self.payload_kg >= 0.0 && self.payload_kg.is_finite()) {
            return Err(SettlingError::Invalid {
                key: "payload_kg",
                reason: format!("must be >= 0, got {}", self.payload_kg),
            });
        }
        Ok(())
    }
}

/// Point masses of the model at joints `q`: (base-frame position, mass, index of the last joint
/// that moves it).
fn point_masses(arm: &Arm, q: &Joints, dynamics: &Dynamics) -> Vec<(Point3<f64>, f64, usize)> {
    let frames = arm.frames(q);
    let mut masses = Vec::with_capacity(7);
    for k in 0..6 {
        let a = frames[k].translation.vector;
        let b = frames[k + 1].translation.vector;
        masses.push((Point3::from((a + b) * 0.5), dynamics.link_masses_kg[k], k));
    }
    if dynamics.payload_kg > 0.0 {
        masses.push((
            frames[6] * Point3::from(dynamics.payload_com_m),
            dynamics.payload_kg,
            5,
        ));
    }
    masses
}

/// The static steady-state joint error `-tau_gravity / stiffness` predicted by our own
/// kinematics (no rapier): the gravity torque of every point mass about each joint axis.
pub fn static_deflection(arm: &Arm, q: &Joints, dynamics: &Dynamics) -> Joints {
    let frames = arm.frames(q);
    let mut deflection = Joints::zeros();
    for (p, m, last) in point_masses(arm, q, dynamics) {
        let force = dynamics.gravity_m_s2 * m;
        for (j, frame) in frames.iter().take(last + 1).enumerate() {
            let axis: Vector3<f64> = frame.rotation * Vector3::z();
            let torque = axis.dot(&(p.coords - frame.translation.vector).cross(&force));
            deflection[j] += torque / dynamics.stiffness_nm_per_rad[j];
        }
    }
    deflection
}

/// Simulates the arm holding `commanded` under gravity and returns the settled joints.
pub fn settle(arm: &Arm, commanded: &Joints, dynamics: &Dynamics) -> Result<Joints, SettlingError> {
    dynamics.validate()?;
    let frames = arm.frames(commanded);
    let mut world = PhysicsWorld::new();
    world.gravity = bridge::vector(&dynamics.gravity_m_s2);
    world.integration_parameters = IntegrationParameters {
        dt: dynamics.dt_s as rapier3d::math::Real,
        ..IntegrationParameters::default()
    };
    // Body k (k = 1..6) sits at the frame of joint k (z along the joint axis), which joint k
    // rotates; the rapier joint frame has its x axis along that z axis.
    let x_along_z = Pose::from_parts(
        Translation3::identity(),
        UnitQuaternion::from_axis_angle(&Vector3::y_axis(), -std::f64::consts::FRAC_PI_2),
    );
    let base = world
        .bodies
        .insert(RigidBodyBuilder::fixed().pose(bridge::pose(&Pose::identity())));
    let mut parent = base;
    let mut parent_pose = Pose::identity();
    let masses = point_masses(arm, commanded, dynamics);
    let mut handles: Vec<MultibodyJointHandle> = Vec::with_capacity(6);
    for k in 0..6 {
        let body_pose = frames[k];
        let (mut com_sum, mut mass) = (Vector3::zeros(), 0.0);
        for (p, m, last) in &masses {
            // A mass belongs to the body of the last joint that moves it.
            if *last == k {
                com_sum += (body_pose.inverse() * p).coords * *m;
                mass += m;
            }
        }
        let com = com_sum / mass;
        let inertia = mass * 0.01;
        let body = world.bodies.insert(
            RigidBodyBuilder::dynamic()
                .pose(bridge::pose(&body_pose))
                .additional_mass_properties(MassProperties::new(
                    bridge::vector(&com),
                    mass as rapier3d::math::Real,
                    bridge::vector(&Vector3::repeat(inertia)),
                )),
        );
        let stiffness = dynamics.stiffness_nm_per_rad[k];
        let damping = dynamics
            .damping_nms_per_rad
            .map_or_else(|| 2.0 * (stiffness * 4.0).sqrt(), |d| d[k]);
        let mut joint = GenericJointBuilder::new(JointAxesMask::LOCKED_REVOLUTE_AXES)
            .local_frame1(bridge::pose(
                &(parent_pose.inverse() * body_pose * x_along_z),
            ))
            .local_frame2(bridge::pose(&x_along_z))
            .build();
        joint.set_motor_model(JointAxis::AngX, MotorModel::ForceBased);
        joint.set_motor_position(
            JointAxis::AngX,
            0.0,
            stiffness as rapier3d::math::Real,
            damping as rapier3d::math::Real,
        );
        let Some(handle) = world.multibody_joints.insert(parent, body, joint, true) else {
            return Err(SettlingError::Invalid {
                key: "arm",
                reason: format!("rapier rejected joint {}", k + 1),
            });
        };
        handles.push(handle);
        parent = body;
        parent_pose = body_pose;
    }
    // Read the joints over the last tenth of the settling time: their mean is the settled
    // state (it averages out single-precision jitter of very stiff motors), their spread tells
    // whether the arm is still moving.
    let steps = (dynamics.settle_time_s / dynamics.dt_s).ceil() as usize;
    let window = (steps / 10).max(10);
    let mut sum = Joints::zeros();
    let mut lo = Joints::repeat(f64::INFINITY);
    let mut hi = Joints::repeat(f64::NEG_INFINITY);
    for step in 0..steps + window {
        world.step();
        if step < steps {
            continue;
        }
        for (k, handle) in handles.iter().enumerate() {
            if let Some((multibody, link)) = world.multibody_joints.get(*handle)
                && let Some(l) = multibody.link(link)
            {
                let v = bridge::scalar(l.joint().coords()[3]);
                sum[k] += v;
                lo[k] = lo[k].min(v);
                hi[k] = hi[k].max(v);
            }
        }
    }
    let spread = (hi - lo).amax();
    if !(spread < 1e-5) {
        return Err(SettlingError::NotSettled {
            time_s: dynamics.settle_time_s,
            spread_rad: spread,
        });
    }
    let settled = commanded + sum / window as f64;
    Ok(settled)
}

/// A station whose real joints then settle under gravity: the true joints become the settled
/// ones, and the true flange pose follows from the real arm's kinematics (f64).
pub fn settle_station(
    station: &crate::noise::robot::RobotStation,
    real: &Arm,
    dynamics: &Dynamics,
) -> Result<crate::noise::robot::RobotStation, SettlingError> {
    let settled = settle(real, &station.true_joints, dynamics)?;
    Ok(crate::noise::robot::RobotStation {
        true_joints: settled,
        true_base_from_flange: real.forward(&settled),
        ..*station
    })
}

//! The serial chain of a URDF from one link to another: its moving joints in order, each
//! with the fixed transform before it (the joint's origin, the fixed joints before it folded
//! in), forward kinematics, the geometric Jacobian and inverse kinematics by damped least
//! squares with a pull towards the home configuration in a redundant arm's null space.

use std::collections::HashMap;
use std::path::Path;

use handeye_solver::Pose;
use nalgebra::{DMatrix, DVector, Matrix6, SVector, Translation3, Unit, UnitQuaternion, Vector3};

use super::UrdfError;
use super::parse::{JointKind, UrdfJoint, UrdfRobot};

/// One moving joint of a chain.
#[derive(Debug, Clone, PartialEq)]
pub struct ChainJoint {
    /// The URDF joint's name.
    pub name: String,
    /// Revolute, continuous or prismatic.
    pub kind: JointKind,
    /// The joint frame at zero motion in the previous moving joint's frame (the chain's base
    /// for the first): its origin with the fixed joints before it folded in.
    pub previous_from_joint: Pose,
    /// The axis, unit, in the joint frame.
    pub axis: Unit<Vector3<f64>>,
    /// Lower and upper limit: radians or metres (infinite for a continuous joint).
    pub limits: (f64, f64),
}

impl ChainJoint {
    /// The joint's motion by `q` (radians or metres), in its own frame.
    fn motion(&self, q: f64) -> Pose {
        match self.kind {
            JointKind::Prismatic => Pose::from_parts(
                Translation3::from(self.axis.into_inner() * q),
                UnitQuaternion::identity(),
            ),
            _ => Pose::from_parts(
                Translation3::identity(),
                UnitQuaternion::from_axis_angle(&self.axis, q),
            ),
        }
    }
}

/// A URDF arm's chain from `base` to `tip`.
#[derive(Debug, Clone, PartialEq)]
pub struct UrdfChain {
    /// The robot's name.
    pub name: String,
    /// The chain's first link.
    pub base: String,
    /// Its last link.
    pub tip: String,
    /// Its moving joints, from the base out.
    pub joints: Vec<ChainJoint>,
    /// The tip link's frame in the last moving joint's frame (the fixed joints after it).
    pub last_from_tip: Pose,
}

/// Settings of [`UrdfChain::inverse`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChainIkOptions {
    /// Iterations per start. Default: 200.
    pub max_iterations: usize,
    /// Converged when the rotation error (rad) plus the position error (m) is below this.
    /// Default: 1e-12.
    pub tolerance: f64,
    /// The null-space pull towards home, per iteration (0 to 1). Default: 0.1.
    pub home_gain: f64,
}

impl Default for ChainIkOptions {
    fn default() -> Self {
        Self {
            max_iterations: 200,
            tolerance: 1e-12,
            home_gain: 0.1,
        }
    }
}

impl UrdfChain {
    /// The chain of `robot` from link `base` to link `tip`.
    pub fn new(robot: &UrdfRobot, base: &str, tip: &str, file: &Path) -> Result<Self, UrdfError> {
        let fail = |line: u32, reason: String| UrdfError::at(file, line, reason);
        for link in [base, tip] {
            if !robot.links.iter().any(|l| l == link) {
                return Err(fail(
                    0,
                    format!("no link {link:?} (the links: {})", robot.links.join(", ")),
                ));
            }
        }
        let mut parent_joint: HashMap<&str, &UrdfJoint> = HashMap::new();
        for j in &robot.joints {
            for link in [&j.parent, &j.child] {
                if !robot.links.iter().any(|l| l == link) {
                    return Err(fail(
                        j.line,
                        format!(
                            "joint {:?} names the link {link:?}, which is not declared",
                            j.name
                        ),
                    ));
                }
            }
            if let Some(other) = parent_joint.insert(&j.child, j) {
                return Err(fail(
                    j.line,
                    format!(
                        "link {:?} is the child of two joints, {:?} (line {}) and {:?}: a URDF is \
                         a tree",
                        j.child, other.name, other.line, j.name
                    ),
                ));
            }
        }
        // Every link walks up to a root: a walk longer than the joints are many is a loop.
        for start in parent_joint.keys() {
            let mut at: &str = start;
            for _ in 0..=robot.joints.len() {
                match parent_joint.get(at) {
                    Some(j) => at = &j.parent,
                    None => break,
                }
            }
            if let Some(j) = parent_joint.get(at) {
                return Err(fail(
                    j.line,
                    format!(
                        "the joints form a loop through joint {:?}: a URDF is a tree",
                        j.name
                    ),
                ));
            }
        }
        // Walk up from the tip to the base.
        let mut path: Vec<&UrdfJoint> = Vec::new();
        let mut at = tip;
        while at != base {
            let Some(j) = parent_joint.get(at) else {
                return Err(fail(
                    0,
                    format!(
                        "link {tip:?} is not below link {base:?}: no chain of joints joins them"
                    ),
                ));
            };
            path.push(j);
            at = &j.parent;
        }
        path.reverse();
        let mut joints = Vec::new();
        let mut pending = Pose::identity();
        for j in path {
            pending *= j.parent_from_joint;
            if j.kind == JointKind::Fixed {
                continue;
            }
            joints.push(ChainJoint {
                name: j.name.clone(),
                kind: j.kind,
                previous_from_joint: pending,
                axis: Unit::new_normalize(j.axis),
                limits: j.limits,
            });
            pending = Pose::identity();
        }
        if joints.is_empty() {
            return Err(fail(
                0,
                format!("no moving joint between {base:?} and {tip:?}"),
            ));
        }
        Ok(Self {
            name: robot.name.clone(),
            base: base.to_owned(),
            tip: tip.to_owned(),
            joints,
            last_from_tip: pending,
        })
    }

    /// The URDF file `file`'s chain from `base` to `tip`.
    pub fn from_file(file: &Path, base: &str, tip: &str) -> Result<Self, UrdfError> {
        Self::new(&super::parse::read(file)?, base, tip, file)
    }

    /// The number of moving joints.
    pub fn dof(&self) -> usize {
        self.joints.len()
    }

    /// Each moving joint's frame in the base at `q` (after its motion), and the tip's last.
    pub fn frames(&self, q: &DVector<f64>) -> Vec<Pose> {
        let mut out = Vec::with_capacity(self.joints.len() + 1);
        let mut t = Pose::identity();
        for (joint, &v) in self.joints.iter().zip(q.iter()) {
            t *= joint.previous_from_joint * joint.motion(v);
            out.push(t);
        }
        out.push(t * self.last_from_tip);
        out
    }

    /// Forward kinematics: the tip link's frame in the base link's frame (`T_base_tip`) at
    /// joint values `q` (radians, metres).
    pub fn forward(&self, q: &DVector<f64>) -> Pose {
        let frames = self.frames(q);
        frames[frames.len() - 1]
    }

    /// The geometric Jacobian at `q`: rows the tip's angular velocity and the linear velocity
    /// of its origin, both in the base frame, per unit joint rate; one column per joint.
    pub fn jacobian(&self, q: &DVector<f64>) -> DMatrix<f64> {
        let frames = self.frames(q);
        let p = frames[frames.len() - 1].translation.vector;
        let mut j = DMatrix::zeros(6, self.joints.len());
        for (i, (joint, frame)) in self.joints.iter().zip(&frames).enumerate() {
            let z: Vector3<f64> = frame.rotation * joint.axis.into_inner();
            let (angular, linear) = match joint.kind {
                JointKind::Prismatic => (Vector3::zeros(), z),
                _ => (z, z.cross(&(p - frame.translation.vector))),
            };
            j.fixed_view_mut::<3, 1>(0, i).copy_from(&angular);
            j.fixed_view_mut::<3, 1>(3, i).copy_from(&linear);
        }
        j
    }

    /// The home configuration: each joint at zero, or at the middle of its range where zero is
    /// outside it.
    pub fn home(&self) -> DVector<f64> {
        DVector::from_iterator(
            self.joints.len(),
            self.joints.iter().map(|j| {
                let (lo, hi) = j.limits;
                if (lo..=hi).contains(&0.0) {
                    0.0
                } else {
                    0.5 * (lo + hi)
                }
            }),
        )
    }

    /// `q` with each joint clamped into its limits.
    fn clamp(&self, q: &mut DVector<f64>) {
        for (v, j) in q.iter_mut().zip(&self.joints) {
            *v = v.clamp(j.limits.0, j.limits.1);
        }
    }

    /// Joints that put the tip at `target` (`T_base_tip`) within the limits, from `start`:
    /// damped least squares on the Jacobian, with a redundant arm's spare motion pulled towards
    /// [`home`](Self::home) in the Jacobian's null space. `None` where it does not converge.
    pub fn inverse(
        &self,
        target: &Pose,
        start: &DVector<f64>,
        options: &ChainIkOptions,
    ) -> Option<DVector<f64>> {
        let home = self.home();
        let mut q = start.clone();
        self.clamp(&mut q);
        for _ in 0..options.max_iterations {
            let current = self.forward(&q);
            let w: Vector3<f64> = (target.rotation * current.rotation.inverse()).scaled_axis();
            let p = target.translation.vector - current.translation.vector;
            let err = SVector::<f64, 6>::new(w.x, w.y, w.z, p.x, p.y, p.z);
            if err.norm() < options.tolerance {
                return Some(q);
            }
            let j = self.jacobian(&q);
            let jt = j.transpose();
            let lambda2 = (0.01 * err.norm()).powi(2).max(1e-20_f64);
            let jjt: Matrix6<f64> =
                (&j * &jt).fixed_view::<6, 6>(0, 0) + Matrix6::identity() * lambda2;
            let chol = jjt.cholesky()?;
            let mut step = &jt * DVector::from_column_slice(chol.solve(&err).as_slice());
            // The pull towards home, projected onto the null space (I - J+ J).
            let pull = (&home - &q) * options.home_gain;
            let jp = &j * &pull;
            let back = &jt
                * DVector::from_column_slice(
                    chol.solve(&SVector::<f64, 6>::from_column_slice(jp.as_slice()))
                        .as_slice(),
                );
            step += pull - back;
            let largest = step.amax();
            if largest > 0.3 {
                step *= 0.3 / largest;
            }
            q += step;
            self.clamp(&mut q);
        }
        None
    }
}

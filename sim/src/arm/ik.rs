//! Inverse kinematics by damped least squares on the geometric Jacobian, from several starts,
//! keeping the solution nearest the current joints.

use std::f64::consts::PI;

use handeye_solver::Pose;
use nalgebra::{Matrix6, SVector, Vector3};

use super::error::describe;
use super::{Arm, ArmError, Joints};

/// Settings of [`Arm::inverse`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IkOptions {
    /// Iterations per start. Default: 100.
    pub max_iterations: usize,
    /// Convergence: rotation error (rad) plus position error (m) below this. Default: 1e-13.
    pub tolerance: f64,
    /// A solution whose Jacobian's smallest singular value falls below this is singular.
    /// Default: 1e-6.
    pub singular_tolerance: f64,
}

impl Default for IkOptions {
    fn default() -> Self {
        Self {
            max_iterations: 100,
            tolerance: 1e-13,
            singular_tolerance: 1e-6,
        }
    }
}

/// Pose error `(rotation vector, position)` of `target` relative to `current`, base frame.
fn pose_error(current: &Pose, target: &Pose) -> SVector<f64, 6> {
    let w: Vector3<f64> = (target.rotation * current.rotation.inverse()).scaled_axis();
    let p = target.translation.vector - current.translation.vector;
    SVector::<f64, 6>::new(w.x, w.y, w.z, p.x, p.y, p.z)
}

impl Arm {
    fn solve_from(&self, target: &Pose, start: &Joints, options: &IkOptions) -> (Joints, f64) {
        let mut q = *start;
        let mut err = pose_error(&self.forward(&q), target);
        for _ in 0..options.max_iterations {
            if err.norm() < options.tolerance {
                break;
            }
            let j = self.jacobian(&q);
            // Damping grows with the error so far-off starts take safe steps, and vanishes at
            // convergence so the fixed point is exact.
            let lambda2 = (0.01 * err.norm()).powi(2).max(1e-18_f64);
            let jjt = j * j.transpose() + Matrix6::identity() * lambda2;
            let Some(chol) = jjt.cholesky() else { break };
            let mut step = j.transpose() * chol.solve(&err);
            let largest = step.amax();
            if largest > 0.3 {
                step *= 0.3 / largest;
            }
            let candidate = q + step;
            let candidate_err = pose_error(&self.forward(&candidate), target);
            q = candidate;
            err = candidate_err;
        }
        (q, err.norm())
    }

    /// Brings each joint within 2 pi of `reference` (and within its limits where a turn does).
    fn wrap_near(&self, q: &Joints, reference: &Joints) -> Joints {
        let mut out = *q;
        for i in 0..6 {
            let turns = ((reference[i] - q[i]) / (2.0 * PI)).round();
            let mut v = q[i] + turns * 2.0 * PI;
            let l = &self.links[i];
            while v > l.max_rad && v - 2.0 * PI >= l.min_rad {
                v -= 2.0 * PI;
            }
            while v < l.min_rad && v + 2.0 * PI <= l.max_rad {
                v += 2.0 * PI;
            }
            out[i] = v;
        }
        out
    }

    /// Joints that put the flange at `target` (base frame), respecting the joint limits and
    /// choosing, among the solutions found from several starts, the one nearest `current`.
    pub fn inverse(
        &self,
        target: &Pose,
        current: &Joints,
        options: &IkOptions,
    ) -> Result<Joints, ArmError> {
        let mut starts = vec![*current];
        for (joint, delta) in [(2, PI), (4, PI), (0, PI), (1, 0.8), (2, -1.2), (4, -1.5)] {
            let mut s = *current;
            s[joint] += delta;
            starts.push(s);
            if joint == 4 {
                let mut flipped = *current;
                flipped[3] += PI;
                flipped[4] = -flipped[4];
                flipped[5] += PI;
                starts.push(flipped);
            }
        }
        let mut best: Option<(Joints, f64)> = None;
        let mut limit_hit: Option<(usize, f64)> = None;
        let mut singular = false;
        let mut best_residual = f64::INFINITY;
        for start in &starts {
            let (q, residual) = self.solve_from(target, start, options);
            best_residual = best_residual.min(residual);
            if residual > 1e-10 {
                continue;
            }
            let q = self.wrap_near(&q, current);
            if let Some(v) = self.limit_violation(&q) {
                limit_hit.get_or_insert(v);
                continue;
            }
            let s = self.jacobian(&q).singular_values().min();
            if s < options.singular_tolerance {
                singular = true;
                continue;
            }
            let distance = (q - current).norm();
            if best.as_ref().is_none_or(|(_, d)| distance < *d) {
                best = Some((q, distance));
            }
        }
        if let Some((q, _)) = best {
            return Ok(q);
        }
        let pose = describe(target);
        if let Some((joint, angle)) = limit_hit {
            let l = &self.links[joint];
            return Err(ArmError::JointLimit {
                pose,
                joint: joint + 1,
                angle_deg: angle.to_degrees(),
                min_deg: l.min_rad.to_degrees(),
                max_deg: l.max_rad.to_degrees(),
            });
        }
        let reach = self.reach_m();
        let distance = target.translation.vector.norm();
        if distance > reach {
            return Err(ArmError::OutOfReach {
                pose,
                distance_m: distance,
                reach_m: reach,
            });
        }
        Err(ArmError::Singular {
            pose,
            reason: if singular {
                "every solution found is at a singular configuration".into()
            } else {
                format!(
                    "no start converged (best residual {best_residual:.2e}); the pose is out of the workspace or at a singularity"
                )
            },
        })
    }

    /// An upper bound on the distance of the flange from the base origin: the sum of every
    /// link length and offset and the tool offset, metres.
    pub fn reach_m(&self) -> f64 {
        self.links
            .iter()
            .map(|l| l.a_m.abs() + l.d_m.abs())
            .sum::<f64>()
            + self.last_from_flange.translation.vector.norm()
    }
}

//! One clock's pose stream and the pose at any time between its samples.

use super::TimeError;
use crate::Pose;

/// Poses stamped by one clock: times in seconds, strictly increasing, each with its pose
/// (`base_from_flange` for a robot, `cam_from_target` for a camera, or any other one frame
/// pair throughout).
#[derive(Debug, Clone, PartialEq)]
pub struct PoseStream {
    times_s: Vec<f64>,
    poses: Vec<Pose>,
}

impl PoseStream {
    /// The stream of `poses` at `times_s`: at least two samples, as many times as poses,
    /// every time finite and later than the one before.
    pub fn new(times_s: Vec<f64>, poses: Vec<Pose>) -> Result<Self, TimeError> {
        let fail = |reason: String| Err(TimeError::Stream { reason });
        if times_s.len() != poses.len() {
            return fail(format!("{} times for {} poses", times_s.len(), poses.len()));
        }
        if times_s.len() < 2 {
            return fail(format!("{} samples; need at least 2", times_s.len()));
        }
        for (k, t) in times_s.iter().enumerate() {
            if !t.is_finite() {
                return fail(format!("sample {k}: time {t} is not finite"));
            }
            if k > 0 && *t <= times_s[k - 1] {
                return fail(format!(
                    "sample {k}: time {t} s is not after sample {}'s {} s",
                    k - 1,
                    times_s[k - 1]
                ));
            }
        }
        Ok(Self { times_s, poses })
    }

    /// The sample times, seconds.
    pub fn times_s(&self) -> &[f64] {
        &self.times_s
    }

    /// The poses, in time order.
    pub fn poses(&self) -> &[Pose] {
        &self.poses
    }

    /// The first and the last sample time, seconds.
    pub fn span_s(&self) -> (f64, f64) {
        (self.times_s[0], self.times_s[self.times_s.len() - 1])
    }

    /// The pose at time `t_s`: a sample's own pose at its time, between the samples about it
    /// the rotation by Slerp and the translation linearly; `None` outside the stream's span.
    pub fn at(&self, t_s: f64) -> Option<Pose> {
        let (first, last) = self.span_s();
        if !(first..=last).contains(&t_s) {
            return None;
        }
        // Slerp at 0 or 1 rounds; a sample's instant gives the sample exactly.
        if let Ok(k) = self.times_s.binary_search_by(|t| t.total_cmp(&t_s)) {
            return Some(self.poses[k]);
        }
        // The first sample later than t (the last sample itself at t = last).
        let k = self
            .times_s
            .partition_point(|&t| t <= t_s)
            .min(self.times_s.len() - 1);
        let (t0, t1) = (self.times_s[k - 1], self.times_s[k]);
        let (a, b) = (&self.poses[k - 1], &self.poses[k]);
        Some(interpolate(a, b, (t_s - t0) / (t1 - t0)))
    }
}

/// The pose the fraction `u` (0 to 1) of the way from `a` to `b`: the rotation by Slerp, the
/// translation linearly.
pub fn interpolate(a: &Pose, b: &Pose, u: f64) -> Pose {
    let rotation = a.rotation.slerp(&b.rotation, u);
    let translation = a.translation.vector.lerp(&b.translation.vector, u);
    Pose::from_parts(translation.into(), rotation)
}

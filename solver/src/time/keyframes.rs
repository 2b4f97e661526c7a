//! Keyframes: the poses of a dense stream far enough apart to calibrate from.

use crate::Pose;

/// When a pose is far enough from the last keyframe to be the next: it has turned or moved
/// by at least the given amounts (either), and at most `max_keyframes` are kept. The default
/// is KinHEC's protocol: 5 deg or 2 cm, at most 200.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KeyframeRule {
    /// Least rotation from the last keyframe, radians.
    pub min_rotation_rad: f64,
    /// Least translation from the last keyframe, metres.
    pub min_translation_m: f64,
    /// Most keyframes kept; beyond it the keyframes are thinned evenly.
    pub max_keyframes: usize,
}

impl Default for KeyframeRule {
    fn default() -> Self {
        Self {
            min_rotation_rad: 5f64.to_radians(),
            min_translation_m: 0.02,
            max_keyframes: 200,
        }
    }
}

/// The indices of `poses` (a robot's `base_from_flange` in time order) that `rule` keeps:
/// the first pose, then each pose that has turned or moved far enough from the last one
/// kept; where that keeps more than `rule.max_keyframes`, that many spread evenly over them
/// (the first and the last kept among them).
pub fn keyframes(poses: &[Pose], rule: &KeyframeRule) -> Vec<usize> {
    let mut kept: Vec<usize> = Vec::new();
    for (k, pose) in poses.iter().enumerate() {
        let far = kept.last().is_none_or(|&last| {
            let step = poses[last].inverse() * pose;
            step.rotation.angle() >= rule.min_rotation_rad
                || step.translation.vector.norm() >= rule.min_translation_m
        });
        if far {
            kept.push(k);
        }
    }
    let (n, max) = (kept.len(), rule.max_keyframes);
    if n <= max || max == 0 {
        return if max == 0 { Vec::new() } else { kept };
    }
    if max == 1 {
        return vec![kept[0]];
    }
    (0..max)
        .map(|j| kept[((j * (n - 1)) as f64 / (max - 1) as f64).round() as usize])
        .collect()
}

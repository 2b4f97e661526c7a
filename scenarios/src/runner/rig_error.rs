//! The rig as built (`[rig_error]`): the fixed calibration error of the told rig, and each
//! trial's own draw around it.

use handeye_sim::rig::{RadialDistortion, RigError, RigErrorInvalid, TrueRig};
use handeye_solver::StereoRig;
use nalgebra::Vector3;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

use crate::scenario::RigErrorSection;

/// Draws of one trial before it keeps the fixed error (a lens that folds over is drawn again).
const DRAWS: usize = 100;

/// Per-trial sigmas of the rig error, in metres and radians where they have units.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
struct RigErrorSigma {
    focal_px: f64,
    cx_px: f64,
    cy_px: f64,
    baseline_m: f64,
    rectification_rad: f64,
    k1: f64,
    k2: f64,
}

impl RigErrorSigma {
    fn is_zero(&self) -> bool {
        *self == Self::default()
    }
}

/// The rig error of a scenario: fixed, plus a per-trial draw.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct RigErrorModel {
    fixed: RigError,
    sigma: RigErrorSigma,
}

impl RigErrorModel {
    /// The model of `[rig_error]`.
    pub(super) fn of(section: &RigErrorSection) -> Self {
        Self {
            fixed: section.fixed(),
            sigma: RigErrorSigma {
                focal_px: section.focal_sigma_px,
                cx_px: section.cx_sigma_px,
                cy_px: section.cy_sigma_px,
                baseline_m: section.baseline_sigma_mm * 1e-3,
                rectification_rad: section.rectification_sigma_deg.to_radians(),
                k1: section.k1_sigma,
                k2: section.k2_sigma,
            },
        }
    }

    /// Whether every trial sees the same rig.
    pub(super) fn is_fixed(&self) -> bool {
        self.sigma.is_zero()
    }

    /// The rig `told` describes with the fixed error.
    pub(super) fn fixed_rig(&self, told: &StereoRig) -> Result<TrueRig, RigErrorInvalid> {
        TrueRig::new(told, &self.fixed)
    }

    /// A trial's rig: the fixed error plus one draw of the sigmas from `rng` (drawn again where
    /// a lens would fold over inside the image; `fixed` after [`DRAWS`] such draws).
    pub(super) fn trial_rig(
        &self,
        told: &StereoRig,
        fixed: TrueRig,
        rng: &mut ChaCha8Rng,
    ) -> TrueRig {
        let mut normal = |sigma: f64| -> f64 {
            let z: f64 = StandardNormal.sample(rng);
            sigma * z
        };
        let (f, s) = (&self.fixed, &self.sigma);
        for _ in 0..DRAWS {
            let mut lens = |base: RadialDistortion| RadialDistortion {
                k1: base.k1 + normal(s.k1),
                k2: base.k2 + normal(s.k2),
            };
            let (left_lens, right_lens) = (lens(f.left_lens), lens(f.right_lens));
            let error = RigError {
                focal_px: f.focal_px + normal(s.focal_px),
                left_cx_px: f.left_cx_px + normal(s.cx_px),
                right_cx_px: f.right_cx_px + normal(s.cx_px),
                cy_px: f.cy_px + normal(s.cy_px),
                baseline_m: f.baseline_m + normal(s.baseline_m),
                right_rotation_rad: f.right_rotation_rad
                    + Vector3::from_fn(|_, _| normal(s.rectification_rad)),
                left_lens,
                right_lens,
            };
            if let Ok(rig) = TrueRig::new(told, &error) {
                return rig;
            }
        }
        fixed
    }
}

#[cfg(test)]
mod tests {
    use rand::SeedableRng;

    use handeye_sim::rig::Camera;

    use super::*;

    #[test]
    fn trial_rigs_scatter_by_their_sigmas_and_never_fold_over() {
        let told = StereoRig::reference();
        let section = RigErrorSection {
            baseline_mm: 0.75,
            focal_sigma_px: 5.0,
            // Far beyond what a file may ask: some draws fold over and are drawn again.
            k1_sigma: 0.4,
            ..RigErrorSection::default()
        };
        let model = RigErrorModel::of(&section);
        assert!(!model.is_fixed());
        let fixed = model.fixed_rig(&told).unwrap();
        assert_eq!(fixed.pinhole.baseline_m, told.baseline_m + 0.00075);
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let rigs: Vec<TrueRig> = (0..400)
            .map(|_| model.trial_rig(&told, fixed, &mut rng))
            .collect();
        let focal: Vec<f64> = rigs
            .iter()
            .map(|r| r.pinhole.focal_px - told.focal_px)
            .collect();
        let mean = focal.iter().sum::<f64>() / focal.len() as f64;
        let sd = (focal.iter().map(|f| (f - mean).powi(2)).sum::<f64>() / 399.0).sqrt();
        assert!(
            mean.abs() < 0.75 && (sd / 5.0 - 1.0).abs() < 0.1,
            "{mean} {sd}"
        );
        for rig in &rigs {
            assert_eq!(rig.pinhole.baseline_m, fixed.pinhole.baseline_m);
            for camera in [Camera::Left, Camera::Right] {
                let r2 = 1.44 * rig.corner_radius2(camera);
                assert!(rig.lens(camera).is_monotonic_to(r2));
            }
        }
        // The two lenses are drawn apart.
        assert!(rigs.iter().all(|r| r.left_lens != r.right_lens));
        let mut again = ChaCha8Rng::seed_from_u64(7);
        assert_eq!(model.trial_rig(&told, fixed, &mut again), rigs[0]);
    }
}

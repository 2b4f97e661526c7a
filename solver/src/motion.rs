//! Relative motions for the AX=XB methods in the eye-to-hand pairing, formed as OpenCV's
//! `calibrateHandEye` forms them when it is given the inverted robot poses (its documented
//! eye-to-hand use).
//!
//! From `base_from_flange_i * flange_from_target = base_from_cam * cam_from_target_i` for two
//! stations i < j:
//!
//! ```text
//! (base_from_flange_j * flange_from_base_i) * base_from_cam = base_from_cam * (cam_from_target_j * target_from_cam_i)
//!                  A_ij (OpenCV's Hg_ij)    *       X       =       X       *       B_ij (OpenCV's Hc_ij)
//! ```
//!
//! so A is the flange's motion in the base, B the board's motion seen in the camera, and the
//! unknown is `X = base_from_cam` (OpenCV's `cam2gripper` output in the eye-to-hand use). The
//! pairs i < j come in OpenCV's order (i outer, j inner). (The eye-in-hand pairing `inv(A_i) A_j`
//! does not hold here and fails silently; this module never forms it.)

use nalgebra::{Matrix3, Rotation3, SymmetricEigen, Vector3};

use crate::{HandEyeError, Pose, PosePair, Result};

/// Which station pairs form motions.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum PairPolicy {
    /// Every pair i < j: N(N-1)/2 motions, in OpenCV's order (what `calibrateHandEye` forms).
    /// Default.
    #[default]
    All,
    /// Consecutive stations (i, i+1): N-1 motions. handeye's own option: OpenCV has no
    /// counterpart, so with it the OpenCV-faithful methods solve OpenCV's equations on fewer
    /// motions.
    Consecutive,
}

impl PairPolicy {
    /// The station index pairs this policy forms from `n` stations.
    pub fn pairs(self, n: usize) -> Vec<(usize, usize)> {
        match self {
            Self::All => (0..n)
                .flat_map(|i| (i + 1..n).map(move |j| (i, j)))
                .collect(),
            Self::Consecutive => (1..n).map(|j| (j - 1, j)).collect(),
        }
    }

    /// The policy's name as written in files and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Self::All => "all",
            Self::Consecutive => "consecutive",
        }
    }
}

/// One relative motion of stations i < j: `base * X = X * cam` with `X = base_from_cam`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Motion {
    /// The flange's motion in the base frame, `base_from_flange_j * flange_from_base_i`
    /// (OpenCV's `Hg_ij` in the eye-to-hand use).
    pub base: Pose,
    /// The board's motion in the camera frame, `cam_from_target_j * target_from_cam_i`
    /// (OpenCV's `Hc_ij`).
    pub cam: Pose,
}

/// Forms the eye-to-hand motions of `pairs` under `policy`.
pub fn eye_to_hand_motions(pairs: &[PosePair], policy: PairPolicy) -> Vec<Motion> {
    let inverses: Vec<(Pose, Pose)> = pairs
        .iter()
        .map(|p| (p.base_from_flange.inverse(), p.cam_from_target.inverse()))
        .collect();
    policy
        .pairs(pairs.len())
        .into_iter()
        .map(|(i, j)| Motion {
            base: pairs[j].base_from_flange * inverses[i].0,
            cam: pairs[j].cam_from_target * inverses[i].1,
        })
        .collect()
}

/// Translation of `X = base_from_cam` in `A X = X B` given its rotation: least squares on
/// `(R_A - I) t_X = R_X t_B - t_A` over all motions (OpenCV's translation step of Tsai, Park and
/// Horaud, solved through the normal equations). Fails when the stacked `R_A - I` is rank
/// deficient (rotations about fewer than two non-parallel axes).
pub fn axxb_translation(motions: &[Motion], rotation: &Rotation3<f64>) -> Result<Vector3<f64>> {
    let mut normal = Matrix3::zeros();
    let mut rhs = Vector3::zeros();
    for m in motions {
        let r = m.base.rotation.to_rotation_matrix().into_inner();
        let b = rotation * m.cam.translation.vector - m.base.translation.vector;
        // (R - I)^T (R - I) = 2 I - R - R^T.
        normal += Matrix3::identity() * 2.0 - r - r.transpose();
        rhs += r.tr_mul(&b) - b;
    }
    let what = "the stacked (R_A - I) of the translation step";
    solve_spd3(&normal, &rhs, motions.len(), what).map_err(|e| match e {
        HandEyeError::Degenerate { reason } => HandEyeError::TranslationUnobservable {
            base_from_cam_rotation: *rotation,
            reason,
        },
        other => other,
    })
}

/// Solves a symmetric positive semi-definite 3x3 system that sums `terms` dimensionless terms
/// of order one (rotation differences), failing when it is rank deficient: its smallest
/// eigenvalue below 1e-10 of the largest or below 1e-12 per term.
pub(crate) fn solve_spd3(
    a: &Matrix3<f64>,
    b: &Vector3<f64>,
    terms: usize,
    what: &str,
) -> Result<Vector3<f64>> {
    let eig = SymmetricEigen::new(*a);
    let max = eig.eigenvalues.max();
    let min = eig.eigenvalues.min();
    if !(max > 0.0) || min <= 1e-10 * max || min <= 1e-12 * terms as f64 {
        return Err(HandEyeError::Degenerate {
            reason: format!(
                "{what} is rank deficient (eigenvalue ratio {:.1e}); rotate about at least two \
                 non-parallel axes",
                if max > 0.0 { min / max } else { 0.0 }
            ),
        });
    }
    let mut x = Vector3::zeros();
    for k in 0..3 {
        let v = eig.eigenvectors.column(k);
        x += v * (v.dot(b) / eig.eigenvalues[k]);
    }
    Ok(x)
}

/// Given `base_from_cam`, the board mounting that fits every station best: the chordal mean of
/// `flange_from_base * base_from_cam * cam_from_target_i` over the stations.
pub fn flange_from_target_given(pairs: &[PosePair], base_from_cam: &Pose) -> Result<Pose> {
    let per_station: Vec<Pose> = pairs
        .iter()
        .map(|p| p.base_from_flange.inverse() * base_from_cam * p.cam_from_target)
        .collect();
    crate::geometry::mean_pose(&per_station)
}

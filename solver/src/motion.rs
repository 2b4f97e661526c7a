//! Relative motions for the AX=XB methods in the eye-to-hand pairing.
//!
//! From `base_from_flange_i * flange_from_target = base_from_cam * cam_from_target_i` for two
//! stations i and j:
//!
//! ```text
//! (cam_from_target_i * target_from_cam_j) * cam_from_base = cam_from_base * (base_from_flange_i * flange_from_base_j)
//!                    A_ij                 *      X        =      X        *                 B_ij
//! ```
//!
//! so A is the board's motion seen in the camera, B the flange's motion in the base, and the
//! unknown is `X = cam_from_base`. (The eye-in-hand pairing `inv(B_i) B_j` does not hold here and
//! fails silently; this module never forms it.)

use nalgebra::{Matrix3, Rotation3, SymmetricEigen, Vector3};

use crate::{HandEyeError, Pose, PosePair, Result};

/// Which station pairs form motions.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum PairPolicy {
    /// Every pair i < j: N(N-1)/2 motions (what OpenCV does). Default.
    #[default]
    All,
    /// Consecutive stations (i, i+1): N-1 motions.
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

/// One relative motion: `cam * X = X * base` with `X = cam_from_base`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Motion {
    /// The board's motion in the camera frame, `cam_from_target_i * target_from_cam_j`.
    pub cam: Pose,
    /// The flange's motion in the base frame, `base_from_flange_i * flange_from_base_j`.
    pub base: Pose,
}

/// Forms the eye-to-hand motions of `pairs` under `policy`.
pub fn eye_to_hand_motions(pairs: &[PosePair], policy: PairPolicy) -> Vec<Motion> {
    let inverses: Vec<(Pose, Pose)> = pairs
        .iter()
        .map(|p| (p.cam_from_target.inverse(), p.base_from_flange.inverse()))
        .collect();
    policy
        .pairs(pairs.len())
        .into_iter()
        .map(|(i, j)| Motion {
            cam: pairs[i].cam_from_target * inverses[j].0,
            base: pairs[i].base_from_flange * inverses[j].1,
        })
        .collect()
}

/// Translation of `X` in `A X = X B` given its rotation: least squares on
/// `(R_A - I) t_X = R_X t_B - t_A` over all motions. Fails when the stacked `R_A - I` is
/// rank deficient (rotations about fewer than two non-parallel axes).
pub fn axxb_translation(motions: &[Motion], rotation: &Rotation3<f64>) -> Result<Vector3<f64>> {
    let mut normal = Matrix3::zeros();
    let mut rhs = Vector3::zeros();
    for m in motions {
        let r = m.cam.rotation.to_rotation_matrix().into_inner();
        let b = rotation * m.base.translation.vector - m.cam.translation.vector;
        // (R - I)^T (R - I) = 2 I - R - R^T.
        normal += Matrix3::identity() * 2.0 - r - r.transpose();
        rhs += r.tr_mul(&b) - b;
    }
    let what = "the stacked (R_A - I) of the translation step";
    solve_spd3(&normal, &rhs, motions.len(), what).map_err(|e| match e {
        HandEyeError::Degenerate { reason } => HandEyeError::TranslationUnobservable {
            base_from_cam_rotation: rotation.inverse(),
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

/// Given `cam_from_base`, the board mounting that fits every station best: the chordal mean of
/// `flange_from_base * base_from_cam * cam_from_target_i` over the stations.
pub fn flange_from_target_given(pairs: &[PosePair], cam_from_base: &Pose) -> Result<Pose> {
    let base_from_cam = cam_from_base.inverse();
    let per_station: Vec<Pose> = pairs
        .iter()
        .map(|p| p.base_from_flange.inverse() * base_from_cam * p.cam_from_target)
        .collect();
    crate::geometry::mean_pose(&per_station)
}

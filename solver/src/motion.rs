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

use nalgebra::{Matrix3, Rotation3, Vector3};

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
    let mut rhs = Vector3::zeros();
    let mut normal = Matrix3::zeros();
    for m in motions {
        let b = rotation * m.cam.translation.vector - m.base.translation.vector;
        let v = m.base.rotation.imag();
        normal += stacked_rotation_differences(v.norm_squared(), &(v * v.transpose()));
        rhs += m.base.rotation.inverse_transform_vector(&b) - b;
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
    // For a positive semi-definite `a`, lambda_min >= det / lambda_max^2 >= det / trace^2: where
    // that bound passes both tests the eigenvalues need not be computed.
    let (trace, det) = (a.trace(), a.determinant());
    let lower = det / (trace * trace);
    let clearly_definite = trace > 0.0 && lower > 1e-10 * trace && lower > 1e-12 * terms as f64;
    if !clearly_definite {
        rank_check_spd3(a, terms, what)?;
    }
    // Conditioned to better than 1e10 here, so Cholesky solves it to rounding.
    nalgebra::Cholesky::new(*a)
        .map(|chol| chol.solve(b))
        .ok_or_else(|| HandEyeError::Degenerate {
            reason: format!("{what} is not positive definite"),
        })
}

/// The eigenvalue test of [`solve_spd3`]: fails unless the smallest eigenvalue of `a` is above
/// 1e-10 of the largest and above 1e-12 per term.
fn rank_check_spd3(a: &Matrix3<f64>, terms: usize, what: &str) -> Result<()> {
    let eigenvalues = crate::geometry::symmetric3_eigenvalues(a);
    let (min, max) = (eigenvalues[0], eigenvalues[2]);
    if !(max > 0.0) || min <= 1e-10 * max || min <= 1e-12 * terms as f64 {
        return Err(HandEyeError::Degenerate {
            reason: format!(
                "{what} is rank deficient (eigenvalue ratio {:.1e}); rotate about at least two \
                 non-parallel axes",
                if max > 0.0 { min / max } else { 0.0 }
            ),
        });
    }
    Ok(())
}

/// `sum (R_i - I)^T (R_i - I)` over rotations whose unit quaternions `(w_i, v_i)` have
/// `sum |v_i|^2 = norm_squared` and `sum v_i v_i^T = outer`: each term `2 I - R - R^T` is
/// `4 (|v|^2 I - v v^T)` (no cancellation for small rotations).
pub(crate) fn stacked_rotation_differences(
    norm_squared: f64,
    outer: &Matrix3<f64>,
) -> Matrix3<f64> {
    (Matrix3::from_diagonal_element(norm_squared) - outer) * 4.0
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

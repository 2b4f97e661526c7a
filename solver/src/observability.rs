//! Observability descriptors of a motion set, and the checks the AX=XB / AX=YB methods run
//! before solving.

use nalgebra::{Matrix3, UnitQuaternion};

use crate::geometry::symmetric3_eigenvalues;
use crate::motion::{Motion, PairPolicy, stacked_rotation_differences};
use crate::{HandEyeError, PosePair, Result};

/// How well a set of relative motions determines the hand-eye transform.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Observability {
    /// Number of motions.
    pub motions: usize,
    /// Motions whose flange rotation exceeds the minimum rotation angle.
    pub rotational_motions: usize,
    /// Smallest flange rotation angle among the motions, degrees.
    pub min_rotation_deg: f64,
    /// Largest flange rotation angle among the motions, degrees.
    pub max_rotation_deg: f64,
    /// Spread of the rotation axes of the rotational motions, degrees: `2 asin(sqrt(l2))` with
    /// `l2` the middle eigenvalue of the mean of `k k^T` weighted by `sin^2(theta/2)` (a small
    /// rotation says little about its axis); two equal rotations about axes at angle phi give
    /// phi, three orthogonal ones 70.5, a single axis 0.
    pub rotation_axis_spread_deg: f64,
    /// `sqrt(l_min / l_max)` of `sum (R_B - I)^T (R_B - I)`: the condition of the stacked
    /// translation system (0 = unobservable, 1 = ideal).
    pub translation_condition: f64,
}

impl Observability {
    /// Describes the motions between the stations of `pairs` that `policy` forms (as the AX=XB
    /// methods see them), counting as rotational those rotating by more than `min_rotation_rad`.
    /// Only the flange rotations `R_j R_i^-1` are formed (the motions' translations and camera
    /// sides do not enter), bit for bit as the AX=XB methods' motions carry them.
    pub fn of_pose_pairs(pairs: &[PosePair], policy: PairPolicy, min_rotation_rad: f64) -> Self {
        Self::of_flange_rotations(
            policy.pairs(pairs.len()).into_iter().map(|(i, j)| {
                pairs[j].base_from_flange.rotation * pairs[i].base_from_flange.rotation.inverse()
            }),
            min_rotation_rad,
        )
    }

    /// Describes `motions`, counting as rotational those rotating by more than
    /// `min_rotation_rad`.
    pub(crate) fn of(motions: &[Motion], min_rotation_rad: f64) -> Self {
        Self::of_flange_rotations(motions.iter().map(|m| m.base.rotation), min_rotation_rad)
    }

    /// Describes the motions whose flange rotations (`base_from_flange_i * flange_from_base_j`,
    /// base frame) are `rotations`; the camera side does not enter (its rotations are conjugate).
    pub fn of_flange_rotations(
        rotations: impl IntoIterator<Item = UnitQuaternion<f64>>,
        min_rotation_rad: f64,
    ) -> Self {
        let mut motions = 0usize;
        // Sums of v v^T and |v|^2 of the quaternions' vector parts v = sin(theta/2) k, over the
        // rotational motions (the weighted axes) and over all of them (for the stacked
        // (R - I)^T (R - I)).
        let (mut axes, mut all_axes) = (Matrix3::zeros(), Matrix3::zeros());
        let (mut weight, mut all_weight) = (0.0, 0.0);
        let mut rotational = 0usize;
        // The rotation angle 2 acos|w| falls as |w| grows: track |w| and convert once.
        let (mut max_w, mut min_w) = (0.0f64, 1.0f64);
        let w_threshold = (0.5 * min_rotation_rad).cos();
        for rotation in rotations {
            motions += 1;
            let q = rotation.quaternion();
            let w = q.w.abs().min(1.0);
            max_w = max_w.max(w);
            min_w = min_w.min(w);
            let v = q.imag();
            let outer = v * v.transpose();
            let norm_squared = v.norm_squared();
            all_axes += outer;
            all_weight += norm_squared;
            if w < w_threshold {
                axes += outer;
                weight += norm_squared;
                rotational += 1;
            }
        }
        let stacked = stacked_rotation_differences(all_weight, &all_axes);
        let (min_a, max_a) = (2.0 * max_w.acos(), 2.0 * min_w.acos());
        let spread = if rotational >= 2 {
            let l = symmetric3_eigenvalues(&(axes / weight));
            2.0 * l[1].clamp(0.0, 1.0).sqrt().asin()
        } else {
            0.0
        };
        let eig = symmetric3_eigenvalues(&stacked);
        let condition = if eig[2] > 0.0 {
            (eig[0].max(0.0) / eig[2]).sqrt()
        } else {
            0.0
        };
        Self {
            motions,
            rotational_motions: rotational,
            min_rotation_deg: if motions == 0 {
                0.0
            } else {
                min_a.to_degrees()
            },
            max_rotation_deg: max_a.to_degrees(),
            rotation_axis_spread_deg: spread.to_degrees(),
            translation_condition: condition,
        }
    }

    /// Fails unless at least two motions rotate and their axes spread by `min_axis_spread_deg`:
    /// the condition for every AX=XB and AX=YB method to determine the rotation.
    pub fn require_rotations(&self, min_axis_spread_deg: f64) -> Result<()> {
        if self.rotational_motions < 2 {
            return Err(if self.motions < 2 {
                HandEyeError::TooFewStations {
                    what: "motions (station pairs)",
                    got: self.motions,
                    need: 2,
                }
            } else {
                HandEyeError::Degenerate {
                    reason: format!(
                        "only {} of {} motions rotate the flange; AX=XB needs at least two \
                         rotations about non-parallel axes",
                        self.rotational_motions, self.motions
                    ),
                }
            });
        }
        if self.rotation_axis_spread_deg < min_axis_spread_deg {
            return Err(HandEyeError::Degenerate {
                reason: format!(
                    "all rotations are about one axis (axis spread {:.3} deg < {:.3} deg); the \
                     rotation about it and the translation along it are unobservable: add a \
                     rotation about a non-parallel axis",
                    self.rotation_axis_spread_deg, min_axis_spread_deg
                ),
            });
        }
        Ok(())
    }
}

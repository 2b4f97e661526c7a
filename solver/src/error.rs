//! The one error type of the solver crate.

use nalgebra::Rotation3;

/// Everything that can go wrong while calibrating. No method returns NaN, an identity or a
/// reflection in place of a result: it returns one of these.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum HandEyeError {
    /// Fewer stations (or motions, or points) than the method needs.
    #[error("too few {what}: got {got}, need at least {need}")]
    TooFewStations {
        /// What was counted (`"stations"`, `"translation stations"`, `"motions"`, ...).
        what: &'static str,
        /// How many were given.
        got: usize,
        /// How many the method needs.
        need: usize,
    },
    /// The data does not determine the unknowns (for example all rotations about one axis).
    #[error("degenerate input: {reason}")]
    Degenerate {
        /// What makes the input degenerate, in words a user can act on.
        reason: String,
    },
    /// The rotation of `base_from_cam` is determined by the data but its translation is not.
    #[error("translation unobservable ({reason}); the rotation was still estimated")]
    TranslationUnobservable {
        /// The estimated rotation of `base_from_cam` (maps camera directions into the base).
        base_from_cam_rotation: Rotation3<f64>,
        /// Why the translation cannot be determined.
        reason: String,
    },
    /// A linear step of the literal seed method is rank deficient (eq. 11 with one rotation).
    #[error(
        "{step} is rank deficient (singular values {singular_values:?}); the component of the \
         translation along the rotation axis is unobservable. Add a rotation about a second, \
         non-parallel axis (xie-peng-ls) or allow the minimum-norm solution"
    )]
    RankDeficient {
        /// Which equation of the method.
        step: &'static str,
        /// Singular values of the system matrix, largest first.
        singular_values: [f64; 3],
    },
    /// A station violates the motion protocol a method relies on.
    #[error("station {station} violates the protocol: {reason}")]
    Protocol {
        /// Index of the offending station.
        station: usize,
        /// What is wrong with it.
        reason: String,
    },
    /// Inputs that must agree in number do not.
    #[error("inputs do not agree: {what}")]
    Mismatch {
        /// Which inputs, and their sizes.
        what: String,
    },
    /// An input number is NaN or infinite.
    #[error("non-finite input: {what}")]
    NonFinite {
        /// Which input.
        what: String,
    },
    /// An input that must be a rotation is not (not orthonormal, or a reflection).
    #[error("{what} is not a rotation (orthonormality deviation {deviation:.3e}, det {det:.6})")]
    NotARotation {
        /// Which input.
        what: String,
        /// Largest absolute entry of `R^T R - I`.
        deviation: f64,
        /// Determinant of the matrix.
        det: f64,
    },
    /// A stereo rig description is unusable.
    #[error("invalid stereo rig: {reason}")]
    InvalidRig {
        /// What is wrong.
        reason: String,
    },
    /// A camera description is unusable: its intrinsics or its lens model.
    #[error("invalid camera: {reason}")]
    InvalidCamera {
        /// What is wrong.
        reason: String,
    },
    /// A point cannot be triangulated (non-positive disparity) or projected (behind the camera).
    #[error("cannot triangulate or project: {reason}")]
    Geometry {
        /// What is wrong.
        reason: String,
    },
    /// The iterative refinement did not reduce the cost to convergence.
    #[error("refinement did not converge in {iterations} iterations (rms {rms_px:.4} px)")]
    NoConvergence {
        /// Iterations run.
        iterations: usize,
        /// RMS reprojection error reached, in pixels.
        rms_px: f64,
    },
    /// The method needs data this input does not carry.
    #[error("{method} needs {needs}")]
    MissingInput {
        /// The method's name.
        method: &'static str,
        /// What is missing.
        needs: &'static str,
    },
}

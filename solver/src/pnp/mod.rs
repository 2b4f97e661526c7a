//! The pose of a planar board from one view (PnP): the homography's two infinitesimal-plane
//! solutions (IPPE, Collins & Bartoli 2014), each refined by Levenberg-Marquardt on the
//! reprojection error (whitened by each point's covariance where there is one), the better one
//! chosen and the other kept with its residual, so a flip of the board's pose (the planar
//! ambiguity at small tilts or long range) can be seen and counted.
//!
//! Frames: `cam_from_target` maps board points (the target frame, the board in its z = 0 plane,
//! metres) into the camera's optical frame (x right, y down, z forward); pixels as the rig's
//! ((0, 0) the centre of the top-left pixel).

mod ippe;
mod lm;

use nalgebra::{Matrix2, Point2, Point3};

use crate::camera::Camera;
use crate::{HandEyeError, Pose, Result};

/// A board's pose from one view: the better of the two refined IPPE solutions and the other.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlanarPose {
    /// The chosen pose (the smaller reprojection residual), `cam_from_target`.
    pub cam_from_target: Pose,
    /// Its RMS reprojection residual over the points and both coordinates, pixels (whitened,
    /// so in units of sigma, where covariances were given).
    pub rms_px: f64,
    /// The other solution, refined (where it stays in front of the camera).
    pub alternative: Option<Pose>,
    /// The other solution's RMS residual, in the units of `rms_px`.
    pub alternative_rms_px: Option<f64>,
}

impl PlanarPose {
    /// Whether the other solution explains the points nearly as well: its residual within
    /// [`AMBIGUITY_RATIO`] of the chosen one's (where both differ as poses), so noise could have
    /// picked either.
    pub fn ambiguous(&self) -> bool {
        match (self.alternative, self.alternative_rms_px) {
            (Some(_), Some(alt)) => alt <= AMBIGUITY_RATIO * self.rms_px,
            _ => false,
        }
    }

    /// Whether the chosen pose is the flipped one of the two planar solutions: the other is
    /// closer in rotation to `truth` (the true `cam_from_target`).
    pub fn flipped(&self, truth: &Pose) -> bool {
        let off = |pose: &Pose| (pose.rotation.inverse() * truth.rotation).angle();
        self.alternative
            .is_some_and(|alternative| off(&alternative) < off(&self.cam_from_target))
    }
}

/// The residual ratio under which a board pose is called ambiguous.
pub const AMBIGUITY_RATIO: f64 = 1.5;

/// Iterations of the refinement before it gives up.
const MAX_ITERATIONS: usize = 100;

/// Two refined solutions closer than this (rotation, radians; translation, metres) are one.
/// Where both IPPE starts refine to the same minimum, their stopping points differ by up to
/// 1e-6; distinct minima (the mirror pose) differ by a tenth or more.
const SAME_POSE: f64 = 1e-5;

/// The pose of a planar board from one view through `camera` (its lens included: the pixels
/// are undistorted for IPPE and the refinement reprojects through the lens): `board` the
/// board's points in the target frame (all with z = 0, metres), `image` their pixels in the
/// same order, `covariances` their 2 x 2 pixel covariances (px^2) where the detector gives
/// them. Needs four points, not all on one line.
///
/// # Errors
/// An invalid camera, too few points, inputs of different lengths, a non-finite number, a pixel
/// the lens cannot have made, a point off the board's plane, a degenerate (collinear) set, or a
/// refinement that does not converge.
///
/// # Example
/// ```
/// use handeye_solver::camera::{Camera, Intrinsics, Lens, PlumbBob};
/// use handeye_solver::pnp::board_pose;
/// use handeye_solver::Pose;
/// use nalgebra::{Point3, Translation3, UnitQuaternion};
///
/// let camera = Camera {
///     intrinsics: Intrinsics {
///         fx_px: 1200.0, fy_px: 1198.0, cx_px: 640.0, cy_px: 480.0,
///         width_px: 1280, height_px: 960,
///     },
///     lens: Lens::PlumbBob(PlumbBob::new([-0.25, 0.08, 0.001, -0.0005, 0.0])),
/// };
/// let truth = Pose::from_parts(
///     Translation3::new(0.05, -0.02, 0.8),
///     UnitQuaternion::from_euler_angles(2.9, 0.2, 0.1),
/// );
/// let board: Vec<Point3<f64>> = (0..30)
///     .map(|i| Point3::new(0.03 * (i % 6) as f64, 0.03 * (i / 6) as f64, 0.0))
///     .collect();
/// let image: Vec<_> = board.iter().map(|p| camera.project(&(truth * p)).unwrap()).collect();
/// let pose = board_pose(&camera, &board, &image, None).unwrap();
/// assert!((pose.cam_from_target.translation.vector - truth.translation.vector).norm() < 1e-9);
/// ```
pub fn board_pose(
    camera: &Camera,
    board: &[Point3<f64>],
    image: &[Point2<f64>],
    covariances: Option<&[Matrix2<f64>]>,
) -> Result<PlanarPose> {
    check(camera, board, image, covariances)?;
    let normalised = image
        .iter()
        .map(|p| camera.undistort(p))
        .collect::<Result<Vec<_>>>()?;
    let whitening = covariances.map(lm::whitening).transpose()?;
    let observations = lm::Observations {
        camera,
        board,
        image,
        whitening: whitening.as_deref(),
    };
    let mut refined = Vec::with_capacity(2);
    for start in ippe::solutions(board, &normalised)? {
        if let Ok(solution) = lm::refine(&observations, &start, MAX_ITERATIONS) {
            refined.push(solution);
        }
    }
    refined.sort_by(|a, b| a.1.total_cmp(&b.1));
    let mut solutions = refined.into_iter();
    let Some((best, rms_px)) = solutions.next() else {
        return Err(HandEyeError::Degenerate {
            reason: "no board pose in front of the camera explains the points".into(),
        });
    };
    let other = solutions.next().filter(|(pose, _)| {
        let turn = (pose.rotation.inverse() * best.rotation).angle();
        let shift = (pose.translation.vector - best.translation.vector).norm();
        turn > SAME_POSE || shift > SAME_POSE
    });
    Ok(PlanarPose {
        cam_from_target: best,
        rms_px,
        alternative: other.map(|(pose, _)| pose),
        alternative_rms_px: other.map(|(_, rms)| rms),
    })
}

/// The inputs' counts, finiteness and planarity.
fn check(
    camera: &Camera,
    board: &[Point3<f64>],
    image: &[Point2<f64>],
    covariances: Option<&[Matrix2<f64>]>,
) -> Result<()> {
    if board.len() != image.len() || covariances.is_some_and(|c| c.len() != board.len()) {
        return Err(HandEyeError::Mismatch {
            what: format!(
                "{} board points, {} image points{}",
                board.len(),
                image.len(),
                covariances.map_or(String::new(), |c| format!(", {} covariances", c.len()))
            ),
        });
    }
    if board.len() < 4 {
        return Err(HandEyeError::TooFewStations {
            what: "board points in view",
            got: board.len(),
            need: 4,
        });
    }
    camera.validate()?;
    let finite = board
        .iter()
        .flat_map(|p| p.coords.iter())
        .chain(image.iter().flat_map(|p| p.coords.iter()))
        .all(|v| v.is_finite());
    if !finite {
        return Err(HandEyeError::NonFinite {
            what: "a board point or an image point".into(),
        });
    }
    if let Some(p) = board.iter().find(|p| p.z.abs() > 1e-12) {
        return Err(HandEyeError::Degenerate {
            reason: format!(
                "a board point is off the board's plane (z = {} m); a planar board's points lie \
                 in its z = 0 plane",
                p.z
            ),
        });
    }
    Ok(())
}

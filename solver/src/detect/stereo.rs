//! A pair of cameras: both detections joined by id, the check that the two images see one
//! point per dot (a rectified pair's rows, any other pair's triangulation residuals),
//! triangulation with covariances (eq. 1 for a rectified pair), and the board pose.

use nalgebra::{Matrix3, Matrix4, Matrix6, Point3, SMatrix, UnitQuaternion, Vector3, Vector6};

use super::{BoardDetection, DetectError, DetectorOptions, GrayImage, detect_board_through};
use crate::data::{ObservedPoint, StationObservation};
use crate::geometry::{kabsch_pose, skew};
use crate::rig::CameraPair;
use crate::target::Target;
use crate::{Pose, StereoPixel, StereoPixelCovariance, StereoRig};

/// One dot found in both images and triangulated.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TriangulatedPoint {
    /// The dot's id on the board.
    pub id: usize,
    /// Its centre in both images, pixels.
    pub pixel: StereoPixel,
    /// The covariances of `pixel` the detector measured in each image, px^2.
    pub pixel_covariance: StereoPixelCovariance,
    /// Eq. (1) triangulation, left camera frame, metres.
    pub point: Point3<f64>,
    /// First-order covariance of `point` from the dot's pixel covariances (or the options'
    /// fixed sigma), m^2.
    pub covariance: Matrix3<f64>,
}

/// How well the two images agree, over the dots found in both: a rectified pair's row
/// disagreement `|y_l - y_r|`, any other pair's [`CameraPair::disagreement`].
#[derive(Debug, Clone, PartialEq)]
pub struct RectificationCheck {
    /// Median disagreement, pixels.
    pub median_px: f64,
    /// Largest disagreement, pixels.
    pub max_px: f64,
    /// Dots left out because they disagree by more than the per-point tolerance (or cannot be
    /// triangulated).
    pub dropped: Vec<usize>,
}

/// The board measured by a pair of cameras.
#[derive(Debug, Clone, PartialEq)]
pub struct StereoDetection {
    /// The left image's detection.
    pub left: BoardDetection,
    /// The right image's detection.
    pub right: BoardDetection,
    /// Dots found in both, by increasing id.
    pub points: Vec<TriangulatedPoint>,
    /// The row agreement of the pair.
    pub rectification: RectificationCheck,
    /// Kabsch fit of the board model to the triangulated dots: the board in the left camera.
    pub cam_from_target_kabsch: Pose,
    /// The same, refined on the stereo reprojection error (the estimate to use).
    pub cam_from_target: Pose,
    /// RMS stereo reprojection error of `cam_from_target` per image coordinate, pixels.
    pub reprojection_rms_px: f64,
}

impl StereoDetection {
    /// The pair as one station's observation, with the robot's reported flange pose.
    pub fn observation(&self, base_from_flange: Pose) -> StationObservation {
        StationObservation {
            base_from_flange,
            points: self
                .points
                .iter()
                .map(|d| ObservedPoint {
                    id: d.id,
                    pixel: d.pixel,
                    pixel_covariance: Some(d.pixel_covariance),
                })
                .collect(),
            pose_covariance: None,
        }
    }
}

/// Detects the board in both images of a rectified pair of `rig` ([`detect_pair`]).
pub fn detect_stereo(
    rig: &StereoRig,
    left: &GrayImage,
    right: &GrayImage,
    target: &Target,
    options: &DetectorOptions,
) -> Result<StereoDetection, DetectError> {
    rig.validate()?;
    detect_pair(&CameraPair::from(*rig), left, right, target, options)
}

/// Detects the board in both images of `pair` (each through its own lens), joins the dots by
/// id, checks that the two images agree (a rectified pair's rows, any other pair's
/// triangulation residuals), triangulates and fits the board pose.
pub fn detect_pair(
    pair: &CameraPair,
    left: &GrayImage,
    right: &GrayImage,
    target: &Target,
    options: &DetectorOptions,
) -> Result<StereoDetection, DetectError> {
    let size = |c: &crate::camera::Camera| {
        (
            c.intrinsics.width_px as usize,
            c.intrinsics.height_px as usize,
        )
    };
    for (image, camera, what) in [
        (left, pair.left(), "left image vs rig"),
        (right, pair.right(), "right image vs rig"),
    ] {
        let expected = size(camera);
        if (image.width, image.height) != expected {
            return Err(DetectError::SizeMismatch {
                what,
                got: (image.width, image.height),
                expected,
            });
        }
    }
    let tag = |image: &'static str| {
        move |e: DetectError| match e {
            DetectError::TooFewPoints { found, need, .. } => {
                DetectError::TooFewPoints { image, found, need }
            }
            other => other,
        }
    };
    let left =
        detect_board_through(left, pair.left(), target, options).map_err(tag("the left image"))?;
    let right = detect_board_through(right, pair.right(), target, options)
        .map_err(tag("the right image"))?;
    join_pair(pair, left, right, target, options)
}

/// The points of `left` and `right` (detections of `target` in the two images of `pair`, by
/// any detector) joined by id as [`detect_pair`] joins its own: the images' agreement checked,
/// the joined points triangulated and the board pose fitted.
pub fn join_pair(
    pair: &CameraPair,
    left: BoardDetection,
    right: BoardDetection,
    target: &Target,
    options: &DetectorOptions,
) -> Result<StereoDetection, DetectError> {
    let mut rows = Vec::new();
    let mut dropped = Vec::new();
    let mut joined = Vec::new();
    for l in &left.points {
        let Some(r) = right.dot(l.id) else { continue };
        let pixel = StereoPixel {
            left: l.pixel,
            right: r.pixel,
        };
        let dy = pair.disagreement(&pixel).unwrap_or(f64::INFINITY);
        rows.push(dy);
        if !(dy <= options.max_point_row_disagreement_px) {
            dropped.push(l.id);
        } else {
            // Pixel covariance in the order (x_l, x_r, y_l, y_r).
            let (cl, cr) = (l.covariance_px, r.covariance_px);
            let sigmas = options.pixel_sigma_px.map_or(
                Matrix4::new(
                    cl[(0, 0)],
                    0.0,
                    cl[(0, 1)],
                    0.0,
                    0.0,
                    cr[(0, 0)],
                    0.0,
                    cr[(0, 1)],
                    cl[(1, 0)],
                    0.0,
                    cl[(1, 1)],
                    0.0,
                    0.0,
                    cr[(1, 0)],
                    0.0,
                    cr[(1, 1)],
                ),
                |s| Matrix4::identity() * (s * s),
            );
            joined.push((
                l.id,
                pixel,
                StereoPixelCovariance {
                    left: cl,
                    right: cr,
                },
                sigmas,
            ));
        }
    }
    if rows.is_empty() {
        return Err(DetectError::TooFewPoints {
            image: "both images",
            found: 0,
            need: options.min_points,
        });
    }
    let mut sorted = rows.clone();
    sorted.sort_by(f64::total_cmp);
    let rectification = RectificationCheck {
        median_px: sorted[sorted.len() / 2],
        max_px: sorted[sorted.len() - 1],
        dropped,
    };
    if rectification.median_px > options.max_row_disagreement_px {
        let (median_px, max_px, points, tolerance_px) = (
            rectification.median_px,
            rectification.max_px,
            rows.len(),
            options.max_row_disagreement_px,
        );
        return Err(match pair.rectified() {
            Some(_) => DetectError::NotRectified {
                median_px,
                max_px,
                points,
                tolerance_px,
            },
            None => DetectError::ImagesDisagree {
                median_px,
                max_px,
                points,
                tolerance_px,
            },
        });
    }
    if joined.len() < options.min_points {
        return Err(DetectError::TooFewPoints {
            image: "both images",
            found: joined.len(),
            need: options.min_points,
        });
    }
    let dots = joined
        .into_iter()
        .map(|(id, pixel, pixel_covariance, sigmas)| {
            Ok(TriangulatedPoint {
                id,
                pixel,
                pixel_covariance,
                point: pair.triangulate(&pixel)?,
                covariance: pair.triangulation_covariance_of(&pixel, &sigmas)?,
            })
        })
        .collect::<Result<Vec<_>, crate::HandEyeError>>()?;
    let model = target.model();
    let board: Vec<Point3<f64>> = dots.iter().map(|d| model.points[d.id]).collect();
    let measured: Vec<Point3<f64>> = dots.iter().map(|d| d.point).collect();
    let kabsch = kabsch_pose(&board, &measured, "triangulated board dots")?;
    let pixels: Vec<StereoPixel> = dots.iter().map(|d| d.pixel).collect();
    let (refined, rms) = refine_board_pose(pair, &board, &pixels, kabsch);
    Ok(StereoDetection {
        left,
        right,
        points: dots,
        rectification,
        cam_from_target_kabsch: kabsch,
        cam_from_target: refined,
        reprojection_rms_px: rms,
    })
}

fn residuals(rig: &CameraPair, pose: &Pose, board: &[Point3<f64>], pixels: &[StereoPixel]) -> f64 {
    board
        .iter()
        .zip(pixels)
        .map(|(b, px)| {
            rig.project(&(pose * b)).map_or(f64::INFINITY, |p| {
                (p.left - px.left).norm_squared() + (p.right - px.right).norm_squared()
            })
        })
        .sum()
}

/// Gauss-Newton on the stereo reprojection error over a left perturbation `(omega, v)` of the
/// board pose (`P -> P + omega x P + v`); returns the pose and the RMS error per coordinate.
fn refine_board_pose(
    rig: &CameraPair,
    board: &[Point3<f64>],
    pixels: &[StereoPixel],
    start: Pose,
) -> (Pose, f64) {
    let mut pose = start;
    let mut cost = residuals(rig, &pose, board, pixels);
    for _ in 0..20 {
        let mut normal = Matrix6::zeros();
        let mut gradient = Vector6::zeros();
        for (b, px) in board.iter().zip(pixels) {
            let p = pose * b;
            let Ok(projected) = rig.project(&p) else {
                continue;
            };
            let r = nalgebra::Vector4::new(
                projected.left.x - px.left.x,
                projected.left.y - px.left.y,
                projected.right.x - px.right.x,
                projected.right.y - px.right.y,
            );
            let mut dp = SMatrix::<f64, 3, 6>::zeros();
            dp.fixed_view_mut::<3, 3>(0, 0)
                .copy_from(&(-skew(&p.coords)));
            dp.fixed_view_mut::<3, 3>(0, 3)
                .copy_from(&Matrix3::identity());
            let Ok(jp) = rig.projection_jacobian(&p) else {
                continue;
            };
            let j = jp * dp;
            normal += j.transpose() * j;
            gradient += j.transpose() * r;
        }
        let Some(step) = normal.cholesky().map(|c| -c.solve(&gradient)) else {
            break;
        };
        let rotation = UnitQuaternion::from_scaled_axis(Vector3::new(step[0], step[1], step[2]));
        let candidate = Pose::from_parts(
            (rotation * pose.translation.vector + Vector3::new(step[3], step[4], step[5])).into(),
            rotation * pose.rotation,
        );
        let next = residuals(rig, &candidate, board, pixels);
        if !(next <= cost) {
            break;
        }
        pose = candidate;
        let converged = cost - next <= 1e-14 * cost.max(1e-300);
        cost = next;
        if converged || step.norm() < 1e-13 {
            break;
        }
    }
    (pose, (cost / (4 * board.len()) as f64).sqrt())
}

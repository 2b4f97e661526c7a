//! `handeye detect`: the board (any kind, `--board`) in one image or a pair read from PNG files:
//! its points by id with their covariances and the board's pose in the left camera (a pair's
//! triangulation, one camera's PnP), printed and written as `detection.json`
//! (`docs/schemas/detection.v2.schema.json`).

use std::path::Path;
use std::time::Instant;

use anyhow::{Context, Result};
use handeye_solver::detect::io::read_png;
use handeye_solver::detect::{
    DetectorOptions, GrayImage, detect_board_through, detect_pair, detect_stereo,
};
use handeye_solver::pnp::board_pose;
use handeye_solver::target::Target;
use handeye_solver::{Pose, Rig, StereoRig, pose_rows};
use nalgebra::Matrix2;
use serde_json::{Value, json};

use crate::console::outln;
use crate::images::{read_board_file, read_rig_file};

/// The version of `detection.json`'s layout (`docs/schemas/detection.v2.schema.json`).
const DETECTION_SCHEMA_VERSION: u32 = 2;

/// Detects the board of the board file `board` (else the reference dot board) in `left` and,
/// for a pair, `right`, through the cameras of the rig file `rig` (`crate::images::read_rig_file`;
/// else the reference rig, or its left camera for one image); prints a summary and writes every
/// point and the board pose to `out` as JSON.
pub fn detect(
    left: &Path,
    right: Option<&Path>,
    rig: Option<&Path>,
    board: Option<&Path>,
    out: &Path,
) -> Result<()> {
    let target = read_board_file(board)?;
    let rig = match rig {
        Some(path) => read_rig_file(path)?,
        None => match right {
            Some(_) => StereoRig::reference().into(),
            None => Rig::one(Rig::from(StereoRig::reference()).left),
        },
    };
    let left_image = read_png(left)?;
    let report = match right {
        Some(right) => {
            let right_image = read_png(right)?;
            pair(&rig, &target, (left, &left_image), (right, &right_image))?
        }
        None => one(&rig, &target, left, &left_image)?,
    };
    if let Some(dir) = out.parent().filter(|p| !p.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    }
    std::fs::write(out, serde_json::to_string_pretty(&report)?)
        .with_context(|| format!("cannot write {}", out.display()))?;
    outln!("wrote {}", out.display());
    Ok(())
}

/// A covariance as rows.
fn rows2(m: &Matrix2<f64>) -> Value {
    json!([[m[(0, 0)], m[(0, 1)]], [m[(1, 0)], m[(1, 1)]]])
}

/// Prints the board pose.
fn print_pose(pose: &Pose, rms_px: f64, what: &str) {
    let (q, t) = (pose.rotation, pose.translation.vector);
    outln!(
        "cam_from_target: t = ({:.2}, {:.2}, {:.2}) mm, q (w, x, y, z) = ({:.6}, {:.6}, {:.6}, {:.6}); \
         {what} RMS {rms_px:.4} px",
        t.x * 1e3,
        t.y * 1e3,
        t.z * 1e3,
        q.w,
        q.i,
        q.j,
        q.k,
    );
}

/// One camera: the points of the left image and the board pose by PnP.
fn one(rig: &Rig, target: &Target, path: &Path, image: &GrayImage) -> Result<Value> {
    if rig.right.is_some() {
        anyhow::bail!(
            "{}: one image, but the rig has two cameras: give the right image too, or a rig \
             file of one camera",
            path.display()
        );
    }
    let options = DetectorOptions::default();
    let started = Instant::now();
    let found = detect_board_through(image, &rig.left, target, &options)
        .with_context(|| format!("no board found in {}", path.display()))?;
    let detect_ms = started.elapsed().as_secs_f64() * 1e3;
    let model = target.model();
    let board: Vec<_> = found.points.iter().map(|p| model.points[p.id]).collect();
    let pixels: Vec<_> = found.points.iter().map(|p| p.pixel).collect();
    let covariances: Vec<_> = found.points.iter().map(|p| p.covariance_px).collect();
    let pose = board_pose(&rig.left, &board, &pixels, Some(&covariances))
        .with_context(|| format!("no board pose from {}", path.display()))?;
    outln!(
        "{} points of the {} in the image",
        found.points.len(),
        target.kind()
    );
    print_pose(&pose.cam_from_target, pose.rms_px, "whitened reprojection");
    let points: Vec<Value> = found
        .points
        .iter()
        .map(|p| {
            json!({
                "id": p.id,
                "left_px": [p.pixel.x, p.pixel.y],
                "left_covariance_px2": rows2(&p.covariance_px),
            })
        })
        .collect();
    Ok(json!({
        "schema_version": DETECTION_SCHEMA_VERSION,
        "board": target.kind(),
        "cameras": 1,
        "left": path.display().to_string(),
        "cam_from_target": pose_rows(&pose.cam_from_target),
        "reprojection_rms_px": pose.rms_px,
        "ambiguous_pose": pose.ambiguous(),
        "detect_ms": detect_ms,
        "points": points,
    }))
}

/// A pair: both images' points joined by id, triangulated, the board pose and the pair's
/// agreement (a rectified pair's rows).
fn pair(
    rig: &Rig,
    target: &Target,
    (left_path, left): (&Path, &GrayImage),
    (right_path, right): (&Path, &GrayImage),
) -> Result<Value> {
    let options = DetectorOptions::default();
    let started = Instant::now();
    let found = match rig.rectified() {
        Some(stereo) => detect_stereo(&stereo, left, right, target, &options),
        None => detect_pair(&rig.camera_pair()?, left, right, target, &options),
    }
    .with_context(|| {
        format!(
            "no board measured in {} + {}",
            left_path.display(),
            right_path.display()
        )
    })?;
    let detect_ms = started.elapsed().as_secs_f64() * 1e3;
    outln!(
        "{} points in the left image, {} in the right, {} in both",
        found.left.points.len(),
        found.right.points.len(),
        found.points.len()
    );
    outln!(
        "the images agree to {:.4} px median, {:.4} px max ({} points dropped)",
        found.rectification.median_px,
        found.rectification.max_px,
        found.rectification.dropped.len()
    );
    print_pose(
        &found.cam_from_target,
        found.reprojection_rms_px,
        "stereo reprojection",
    );
    let points: Vec<Value> = found
        .points
        .iter()
        .map(|d| {
            json!({
                "id": d.id,
                "left_px": [d.pixel.left.x, d.pixel.left.y],
                "left_covariance_px2": rows2(&d.pixel_covariance.left),
                "right_px": [d.pixel.right.x, d.pixel.right.y],
                "right_covariance_px2": rows2(&d.pixel_covariance.right),
                "point_m": [d.point.x, d.point.y, d.point.z],
                "covariance_m2": d.covariance.row_iter().map(|r| r.iter().copied().collect::<Vec<f64>>()).collect::<Vec<_>>(),
            })
        })
        .collect();
    Ok(json!({
        "schema_version": DETECTION_SCHEMA_VERSION,
        "board": target.kind(),
        "cameras": 2,
        "left": left_path.display().to_string(),
        "right": right_path.display().to_string(),
        "cam_from_target": pose_rows(&found.cam_from_target),
        "cam_from_target_kabsch": pose_rows(&found.cam_from_target_kabsch),
        "reprojection_rms_px": found.reprojection_rms_px,
        "agreement_median_px": found.rectification.median_px,
        "agreement_max_px": found.rectification.max_px,
        "dropped_for_agreement": found.rectification.dropped,
        "detect_ms": detect_ms,
        "points": points,
    }))
}

//! `handeye detect`: the board in a rectified stereo pair read from PNG files.

use std::path::Path;

use anyhow::{Context, Result};
use handeye_solver::StereoRig;
use handeye_solver::detect::io::{read_png, read_rig};
use handeye_solver::detect::{DetectorOptions, DotGrid, detect_stereo};
use handeye_solver::pose_rows;
use serde_json::json;

use crate::console::outln;

/// The version of `detection.json`'s layout (`docs/schemas/detection.v1.schema.json`).
const DETECTION_SCHEMA_VERSION: u32 = 1;

/// Detects the reference board in `left` and `right` (rig from `rig`, else the reference rig),
/// prints a summary and writes every dot and the board pose to `out` as JSON.
pub fn detect(left: &Path, right: &Path, rig: Option<&Path>, out: &Path) -> Result<()> {
    let rig = match rig {
        Some(path) => read_rig(path)?,
        None => StereoRig::reference(),
    };
    let (left_image, right_image) = (read_png(left)?, read_png(right)?);
    let grid = DotGrid::reference();
    let found = detect_stereo(
        &rig,
        &left_image,
        &right_image,
        &grid,
        &DetectorOptions::default(),
    )
    .with_context(|| {
        format!(
            "no board measured in {} + {}",
            left.display(),
            right.display()
        )
    })?;
    let pose = found.cam_from_target;
    let q = pose.rotation;
    let t = pose.translation.vector;
    outln!(
        "{} dots in the left image, {} in the right, {} in both",
        found.left.dots.len(),
        found.right.dots.len(),
        found.dots.len()
    );
    outln!(
        "rows agree to {:.4} px median, {:.4} px max ({} dots dropped)",
        found.rectification.median_px,
        found.rectification.max_px,
        found.rectification.dropped.len()
    );
    outln!(
        "cam_from_target: t = ({:.2}, {:.2}, {:.2}) mm, q (w, x, y, z) = ({:.6}, {:.6}, {:.6}, {:.6}); \
         stereo reprojection RMS {:.4} px",
        t.x * 1e3,
        t.y * 1e3,
        t.z * 1e3,
        q.w,
        q.i,
        q.j,
        q.k,
        found.reprojection_rms_px
    );
    let dots: Vec<_> = found
        .dots
        .iter()
        .map(|d| {
            json!({
                "id": d.id,
                "left_px": [d.pixel.left.x, d.pixel.left.y],
                "right_px": [d.pixel.right.x, d.pixel.right.y],
                "point_m": [d.point.x, d.point.y, d.point.z],
                "covariance_m2": d.covariance.row_iter().map(|r| r.iter().copied().collect::<Vec<f64>>()).collect::<Vec<_>>(),
            })
        })
        .collect();
    let report = json!({
        "schema_version": DETECTION_SCHEMA_VERSION,
        "left": left.display().to_string(),
        "right": right.display().to_string(),
        "rig": rig,
        "cam_from_target": pose_rows(&pose),
        "cam_from_target_kabsch": pose_rows(&found.cam_from_target_kabsch),
        "reprojection_rms_px": found.reprojection_rms_px,
        "rows_median_px": found.rectification.median_px,
        "rows_max_px": found.rectification.max_px,
        "dropped_for_rows": found.rectification.dropped,
        "dots": dots,
    });
    if let Some(dir) = out.parent().filter(|p| !p.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    }
    std::fs::write(out, serde_json::to_string_pretty(&report)?)
        .with_context(|| format!("cannot write {}", out.display()))?;
    outln!("wrote {}", out.display());
    Ok(())
}

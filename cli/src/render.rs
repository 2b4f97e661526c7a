//! `handeye render`: one station of a scenario (default: the reference set-up) rendered with
//! wgpu, written as `left.png`, `right.png`, `truth.json`, `stereo.png` (both images at half
//! size with the detected dots marked) and the told cameras as ROS calibration files; or, with `--stations N`, a calibration set of the first
//! N stations in the layout `calibrate --images` reads.

use std::path::Path;

use std::fmt::Write as _;

use anyhow::{Context, Result};
use handeye_scenarios::runner::Experiment;
use handeye_scenarios::scenario::{KeyValue, Scenario};
use handeye_scenarios::station::RenderedStation;
use handeye_solver::camera::camera_info_yaml;
use handeye_solver::{Pose, Rig, SetUp, pose_rows};
use nalgebra::{Matrix3, Rotation3, Translation3, UnitQuaternion};

use crate::console::{Progress, outln};
use crate::output;

/// What to render.
pub struct Request<'a> {
    /// The scenario file; the reference set-up without one.
    pub scenario: Option<&'a Path>,
    /// The station (the seed protocol's, then trial 0's spread stations).
    pub station: usize,
    /// Render a calibration set of stations `0..N` instead of one station.
    pub stations: Option<usize>,
    /// The output folder.
    pub out: &'a Path,
    /// Read noise override, DN.
    pub read_noise_dn: Option<f64>,
    /// Gaussian blur override, pixels.
    pub blur_px: Option<f64>,
    /// Full-well override, electrons (shot noise).
    pub full_well_e: Option<f64>,
    /// Seed of the image noise.
    pub seed: u64,
    /// Bit depth override (8 or 16).
    pub bit_depth: Option<i64>,
}

/// Renders `request.station` and writes its files; the noise options go through the range
/// checks of the scenario keys they replace.
pub fn render(request: &Request<'_>) -> Result<()> {
    let source = match request.scenario {
        Some(path) => Scenario::load(path)?,
        None => Scenario::reference(),
    };
    for warning in source.unit_warnings() {
        eprintln!("warning: {warning}");
    }
    let overrides: Vec<(&str, &str, KeyValue)> = [
        (
            "--read-noise-dn",
            "image_noise.read_noise_dn",
            request.read_noise_dn,
        ),
        ("--blur-px", "image_noise.blur_sigma_px", request.blur_px),
        (
            "--full-well-e",
            "image_noise.full_well_e",
            request.full_well_e,
        ),
    ]
    .into_iter()
    .filter_map(|(option, key, v)| v.map(|v| (option, key, KeyValue::Float(v))))
    .chain(request.bit_depth.map(|bits| {
        (
            "--bit-depth",
            "image_noise.bit_depth",
            KeyValue::Integer(bits),
        )
    }))
    .collect();
    let experiment = Experiment::new(source.with_overrides(&overrides)?, None, None)?;
    match request.stations {
        Some(n) => render_set(&experiment, n, request),
        None => render_one(&experiment, request),
    }
}

/// Renders station `request.station` into `left.png`, `right.png`, `truth.json` and
/// `stereo.png`.
fn render_one(experiment: &Experiment, request: &Request<'_>) -> Result<()> {
    let (station, out) = (request.station, request.out);
    let rendered = experiment.render_station(station, &experiment.image_noise(), request.seed)?;
    write_station(&rendered, out, "")?;
    write_camera_infos(&experiment.scenario().rig, out)?;
    let (left, right) = output::write_thumbnail(experiment, &rendered, &out.join("stereo.png"))?;
    let visible = rendered.truth.points.iter().filter(|p| p.visible()).count();
    outln!(
        "station {station}: {visible} of {} board points visible in both images; rendered on {}",
        rendered.truth.points.len(),
        rendered.adapter
    );
    outln!(
        "detected {left} dots in the left image and {right} in the right; wrote \
         {}/{{left.png, right.png, truth.json, stereo.png, left_camera_info.yaml, \
         right_camera_info.yaml}}",
        out.display()
    );
    Ok(())
}

/// Writes a rendered station's images and truth into `out` as `{prefix}left.png`,
/// `{prefix}right.png` and `{prefix}truth.json`.
fn write_station(rendered: &RenderedStation, out: &Path, prefix: &str) -> Result<()> {
    std::fs::create_dir_all(out).with_context(|| format!("cannot create {}", out.display()))?;
    for (side, img) in [("left", &rendered.left), ("right", &rendered.right)] {
        let path = out.join(format!("{prefix}{side}.png"));
        rendered
            .save_png(img, &path)
            .with_context(|| format!("cannot write {}", path.display()))?;
    }
    let json = serde_json::to_string_pretty(&rendered.truth).context("truth to JSON")?;
    output::write_file(&out.join(format!("{prefix}truth.json")), json)
}

/// Writes the rig the methods are told (`[rig]`) as ROS calibration files,
/// `left_camera_info.yaml` and (for a pair) `right_camera_info.yaml`; a rectified pair's right
/// projection matrix carries `Tx = -fx * baseline`, as ROS's stereo tools write it.
fn write_camera_infos(rig: &Rig, out: &Path) -> Result<()> {
    let right = rig.right.map(|right| {
        let tx_px = rig
            .rectified()
            .map_or(0.0, |pair| -pair.focal_px * pair.baseline_m);
        ("right", right.camera, tx_px)
    });
    for (name, camera, tx_px) in [("left", rig.left, 0.0)].into_iter().chain(right) {
        output::write_file(
            &out.join(format!("{name}_camera_info.yaml")),
            camera_info_yaml(name, &camera, tx_px),
        )?;
    }
    Ok(())
}

/// Renders stations `0..count` into the layout of `calibrate --images`: `K_left.png`,
/// `K_right.png` and `K_truth.json` per station, `robot.csv` (`frame` and the true flange
/// poses as `base_ee_meas_*`, metres and a (w, x, y, z) quaternion), `rig.json`, and
/// `truth.json` in the form `calibrate --truth` reads, with KinHEC's `configuration` naming the
/// set-up: eye-to-hand `X_matrix` = `T_ee_target`, `Y_matrix` = `T_base_cam`; eye-in-hand
/// `X_matrix` = `T_ee_cam`, `Y_matrix` = `T_base_target`.
fn render_set(experiment: &Experiment, count: usize, request: &Request<'_>) -> Result<()> {
    let available = experiment.station_count();
    if count < 3 || count > available {
        anyhow::bail!(
            "--stations {count}: this set-up has {available} stations and a calibration needs \
             at least 3"
        );
    }
    let out = request.out;
    let mut robot = String::from(
        "frame,base_ee_meas_px,base_ee_meas_py,base_ee_meas_pz,base_ee_meas_qw,base_ee_meas_qx,\
         base_ee_meas_qy,base_ee_meas_qz\n",
    );
    let progress = Progress::new("rendering stations".into(), count as u64, "stations")?;
    let mut last = None;
    for k in 0..count {
        let rendered = experiment.render_station(k, &experiment.image_noise(), request.seed)?;
        write_station(&rendered, out, &format!("{k}_"))?;
        let pose = matrix_pose(&rendered.truth.base_from_flange);
        let (t, q) = (pose.translation.vector, pose.rotation.quaternion());
        let _ = writeln!(
            robot,
            "{k},{:?},{:?},{:?},{:?},{:?},{:?},{:?}",
            t.x, t.y, t.z, q.w, q.i, q.j, q.k
        );
        last = Some(rendered.truth);
        progress.inc();
    }
    progress.finish();
    let truth = last.context("no station rendered")?;
    output::write_file(&out.join("robot.csv"), robot)?;
    write_camera_infos(&experiment.scenario().rig, out)?;
    let rig = truth.rig.context(
        "an image set's rig.json is a rectified pair, which `calibrate --images` detects with: \
         render a set with the shorthand keys of [rig]",
    )?;
    output::write_file(
        &out.join("rig.json"),
        serde_json::to_string_pretty(&rig).context("rig to JSON")?,
    )?;
    // A station's truth holds this station's camera and board; eye-in-hand the constant
    // unknowns are the camera on the flange and the board in the base.
    let setup = experiment.scenario().file.setup;
    let (x, y) = match setup {
        SetUp::EyeToHand => (truth.flange_from_target, truth.base_from_cam),
        SetUp::EyeInHand => {
            let base_from_flange = matrix_pose(&truth.base_from_flange);
            (
                pose_rows(&(base_from_flange.inverse() * matrix_pose(&truth.base_from_cam))),
                pose_rows(&(base_from_flange * matrix_pose(&truth.flange_from_target))),
            )
        }
    };
    let hand_eye = serde_json::json!({
        "configuration": setup.configuration(),
        "X_matrix": x,
        "Y_matrix": y,
    });
    output::write_file(
        &out.join("truth.json"),
        serde_json::to_string_pretty(&hand_eye).context("truth to JSON")?,
    )?;
    outln!(
        "rendered stations 0-{} into {}: K_left.png, K_right.png, K_truth.json, robot.csv, \
         rig.json, left_camera_info.yaml, right_camera_info.yaml, truth.json (calibrate --images {dir} --robot {dir}/robot.csv --rig \
         {dir}/rig.json)",
        count - 1,
        out.display(),
        dir = out.display()
    );
    Ok(())
}

/// A row-major 4 x 4 rigid transform as a pose (it came from one, so no check is needed).
fn matrix_pose(m: &[[f64; 4]; 4]) -> Pose {
    let rotation = Matrix3::from_fn(|r, c| m[r][c]);
    Pose::from_parts(
        Translation3::new(m[0][3], m[1][3], m[2][3]),
        UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(rotation)),
    )
}

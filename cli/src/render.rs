//! `handeye render`: one station of a scenario (default: the reference set-up) rendered with
//! wgpu, written as `left.png`, `right.png` (a pair), `truth.json`, `stereo.png` (the images
//! at half size with the detected dots marked) and the told cameras as ROS calibration files;
//! or, with `--stations N`, a calibration set of N spread stations in the layout `calibrate
//! --images` reads.

use std::path::Path;

use std::fmt::Write as _;

use anyhow::{Context, Result};
use handeye_scenarios::runner::Experiment;
use handeye_scenarios::scenario::{BoardKind, BoardSection, KeyValue, Scenario};
use handeye_scenarios::station::RenderedStation;
use handeye_solver::camera::camera_info_yaml;
use handeye_solver::target::Target;
use handeye_solver::{Pose, Rig, SetUp, pose_rows};
use nalgebra::{Matrix3, Rotation3, Translation3, UnitQuaternion};

use crate::console::{Progress, outln};
use crate::output;
use crate::source::MIN_POSE_PAIRS;

/// The most stations `render --stations` renders (`[protocol] spread_stations`' limit).
const MAX_SET_STATIONS: usize = 1000;

/// What to render.
pub struct Request<'a> {
    /// The scenario (read from its file, or the Python package's dict); the reference set-up
    /// without one.
    pub scenario: Option<Scenario>,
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
    let source = scenario_of(request)?;
    match request.stations {
        Some(n) => render_set(source, n, request),
        None => render_one(&Experiment::new(source, None, None)?, request),
    }
}

/// The scenario `request` renders: its own (or the reference set-up) with the noise options in
/// place of its keys, checked as those keys are; its unit warnings printed.
pub fn scenario_of(request: &Request<'_>) -> Result<Scenario> {
    let source = match &request.scenario {
        Some(scenario) => scenario.clone(),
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
    Ok(source.with_overrides(&overrides)?)
}

/// Renders station `request.station` into `left.png`, `right.png` (a pair), `truth.json`,
/// `stereo.png` and the told cameras' ROS calibration files.
fn render_one(experiment: &Experiment, request: &Request<'_>) -> Result<()> {
    let (station, out) = (request.station, request.out);
    let rendered = experiment.render_station(station, &experiment.image_noise(), request.seed)?;
    let mut written = write_station(&rendered, out, "")?;
    let found = output::write_thumbnail(experiment, &rendered, &out.join("stereo.png"))?;
    written.push("stereo.png".into());
    written.extend(write_camera_infos(&told_cameras(experiment), out)?);
    let pair = rendered.right.is_some();
    let visible = rendered
        .truth
        .points
        .iter()
        .filter(|p| if pair { p.visible() } else { p.visible_left })
        .count();
    outln!(
        "station {station}: {visible} of {} board points visible in {}; rendered on {}",
        rendered.truth.points.len(),
        if pair { "both images" } else { "the image" },
        rendered.adapter
    );
    // The board's points by their name: a dot board's dots, the corners of a chessboard or a
    // ChArUco board.
    let points = match experiment.scenario().file.board.target() {
        Target::Dots(_) => "dots",
        Target::Chessboard(_) | Target::Charuco(_) => "corners",
    };
    let seen = match found.as_slice() {
        [left, right] => format!("{left} {points} in the left image and {right} in the right"),
        counts => format!("{} {points} in the image", counts.iter().sum::<usize>()),
    };
    outln!(
        "detected {seen}; wrote {}/{{{}}}",
        out.display(),
        written.join(", ")
    );
    Ok(())
}

/// Writes a rendered station's images and truth into `out` as `{prefix}left.png`,
/// `{prefix}right.png` (a pair) and `{prefix}truth.json`; returns the names written.
fn write_station(rendered: &RenderedStation, out: &Path, prefix: &str) -> Result<Vec<String>> {
    std::fs::create_dir_all(out).with_context(|| format!("cannot create {}", out.display()))?;
    let mut written = Vec::new();
    let right = rendered.right.as_ref().map(|image| ("right", image));
    for (side, img) in std::iter::once(("left", &rendered.left)).chain(right) {
        let name = format!("{prefix}{side}.png");
        let path = out.join(&name);
        rendered
            .save_png(img, &path)
            .with_context(|| format!("cannot write {}", path.display()))?;
        written.push(name);
    }
    let json = serde_json::to_string_pretty(&rendered.truth).context("truth to JSON")?;
    let name = format!("{prefix}truth.json");
    output::write_file(&out.join(&name), json)?;
    written.push(name);
    Ok(written)
}

/// Writes the rig the methods are told (`[rig]`) as ROS calibration files,
/// `left_camera_info.yaml` and (for a pair) `right_camera_info.yaml`, and returns their names; a
/// rectified pair's right projection matrix carries `Tx = -fx * baseline`, as ROS's stereo
/// tools write it.
fn write_camera_infos(rig: &Rig, out: &Path) -> Result<Vec<String>> {
    let right = rig.right.map(|right| {
        let tx_px = rig
            .rectified()
            .map_or(0.0, |pair| -pair.focal_px * pair.baseline_m);
        ("right", right.camera, tx_px)
    });
    let mut written = Vec::new();
    for (name, camera, tx_px) in [("left", rig.left, 0.0)].into_iter().chain(right) {
        let file = format!("{name}_camera_info.yaml");
        output::write_file(&out.join(&file), camera_info_yaml(name, &camera, tx_px))?;
        written.push(file);
    }
    Ok(written)
}

/// The cameras the methods are told: the scenario's rig, or its left camera alone where
/// `[rig] cameras = 1`.
fn told_cameras(experiment: &Experiment) -> Rig {
    let rig = experiment.scenario().rig;
    match experiment.cameras() {
        1 => Rig::one(rig.left),
        _ => rig,
    }
}

/// `rig.toml`: the told rig as a scenario's `[rig]` keys, its cameras the ROS calibration
/// files beside it and a pair's right camera placed by `right_from_left_mm` and
/// `right_from_left_rpy_deg` (roll, pitch, yaw), the rig file `calibrate --images` reads.
fn rig_toml(rig: &Rig) -> String {
    let mut text = String::from(
        "# The rig the methods are told, as a scenario file's [rig] keys: the cameras are the\n\
         # ROS calibration files beside this file (`handeye calibrate --images . --rig rig.toml`).\n\
         [rig]\n",
    );
    let _ = writeln!(text, "cameras = {}", 1 + usize::from(rig.right.is_some()));
    let _ = writeln!(text, "left = \"left_camera_info.yaml\"");
    if let Some(right) = &rig.right {
        let pose = right.right_from_left;
        let t = pose.translation.vector * 1e3;
        let (roll, pitch, yaw) = pose.rotation.euler_angles();
        let _ = writeln!(text, "right = \"right_camera_info.yaml\"");
        let _ = writeln!(
            text,
            "right_from_left_mm = [{:?}, {:?}, {:?}]",
            t.x, t.y, t.z
        );
        let _ = writeln!(
            text,
            "right_from_left_rpy_deg = [{:?}, {:?}, {:?}]",
            // + 0.0: no -0.0 in the file.
            roll.to_degrees() + 0.0,
            pitch.to_degrees() + 0.0,
            yaw.to_degrees() + 0.0
        );
    }
    text
}

/// The `[board]` table of a board file (`calibrate --board`): the pattern's keys of `board`.
fn board_toml(board: &BoardSection) -> String {
    let pattern = match board.kind {
        BoardKind::Dots => format!(
            "kind = \"dots\"\ncols = {}\nrows = {}\npitch_mm = {:?}\ndot_radius_mm = {:?}\n\
             marker_radius_mm = {:?}\n",
            board.cols, board.rows, board.pitch_mm, board.dot_radius_mm, board.marker_radius_mm
        ),
        BoardKind::Chessboard => format!(
            "kind = \"chessboard\"\ncols = {}\nrows = {}\nsquare_mm = {:?}\n",
            board.cols, board.rows, board.square_mm
        ),
        BoardKind::Charuco => format!(
            "kind = \"charuco\"\nsquares_x = {}\nsquares_y = {}\nsquare_mm = {:?}\n\
             marker_mm = {:?}\ndictionary = \"{}\"\n",
            board.squares_x,
            board.squares_y,
            board.square_mm,
            board.marker_mm,
            board.dictionary.name()
        ),
    };
    format!(
        "# The board of this image set (calibrate --images ... --board this-file), written by \
         handeye render --stations.\n[board]\n{pattern}"
    )
}

/// Renders a calibration set of `count` stations, trial 0's spread stations with
/// `[protocol] spread_stations = count` (spread over the arm's reach, each with the board in
/// view), into the layout of `calibrate --images`: `K_left.png` (and, for a pair,
/// `K_right.png`) and `K_truth.json` per station, `robot.csv` (`frame` and the true flange
/// poses as `base_ee_meas_*`, metres and a (w, x, y, z) quaternion), the told cameras'
/// `*_camera_info.yaml`, `rig.toml` (and, for a rectified pair, `rig.json`), `board.toml`
/// (the board's `[board]` table), and `truth.json`
/// in the form `calibrate --truth` reads, with KinHEC's `configuration` naming the set-up:
/// eye-to-hand `X_matrix` = `T_ee_target`, `Y_matrix` = `T_base_cam`; eye-in-hand `X_matrix` =
/// `T_ee_cam`, `Y_matrix` = `T_base_target`.
fn render_set(source: Scenario, count: usize, request: &Request<'_>) -> Result<()> {
    if !(MIN_POSE_PAIRS..=MAX_SET_STATIONS).contains(&count) {
        anyhow::bail!(
            "--stations {count}: a calibration set has {MIN_POSE_PAIRS} to {MAX_SET_STATIONS} \
             stations"
        );
    }
    let spread = [(
        "--stations",
        "protocol.spread_stations",
        KeyValue::Integer(count as i64),
    )];
    let experiment = Experiment::new(source.with_overrides(&spread)?, None, None)?;
    let first = experiment.seed_station_count();
    let out = request.out;
    let mut robot = String::from(
        "frame,base_ee_meas_px,base_ee_meas_py,base_ee_meas_pz,base_ee_meas_qw,base_ee_meas_qx,\
         base_ee_meas_qy,base_ee_meas_qz\n",
    );
    let progress = Progress::new("rendering stations".into(), count as u64, "stations")?;
    let mut last = None;
    let mut images = Vec::new();
    for k in 0..count {
        let rendered =
            experiment.render_station(first + k, &experiment.image_noise(), request.seed)?;
        images = write_station(&rendered, out, &format!("{k}_"))?;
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
    let rig = told_cameras(&experiment);
    let mut written = write_camera_infos(&rig, out)?;
    output::write_file(&out.join("rig.toml"), rig_toml(&rig))?;
    written.push("rig.toml".into());
    output::write_file(
        &out.join("board.toml"),
        board_toml(&experiment.scenario().file.board),
    )?;
    written.push("board.toml".into());
    if let (Some(pair), Some(_)) = (&truth.rig, rig.right) {
        output::write_file(
            &out.join("rig.json"),
            serde_json::to_string_pretty(pair).context("rig to JSON")?,
        )?;
        written.push("rig.json".into());
    }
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
    let per_station = images
        .iter()
        .map(|name| name.replacen(&format!("{}_", count - 1), "K_", 1))
        .collect::<Vec<_>>()
        .join(", ");
    outln!(
        "rendered {count} spread stations into {dir}: {per_station} (K = 0-{}), robot.csv, \
         {}, truth.json (calibrate --images {dir} --robot {dir}/robot.csv --rig {dir}/rig.toml \
         --board {dir}/board.toml --truth {dir}/truth.json{})",
        count - 1,
        written.join(", "),
        match setup {
            SetUp::EyeToHand => "",
            SetUp::EyeInHand => " --setup eye-in-hand",
        },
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

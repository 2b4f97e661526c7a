//! `handeye calibrate`: every requested method on real pose data, as a table, JSON, OpenCV
//! FileStorage YAML, or one method's camera pose as ROS takes it. Eye-in-hand data is solved in its eye-to-hand form (the robot poses
//! inverted, `handeye_solver::eye_in_hand`) and reported with its own unknowns.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Result, bail};
use handeye_solver::eye_in_hand::{self, calibrate_eye_in_hand};
use handeye_solver::scatter::{self, ResidualNoise};
use handeye_solver::{
    CalibrationData, HandEyeSolution, HandEyeTransforms, Method, PairPolicy, PosePair, SetUp,
    SolveOptions, View, calibrate_from_poses,
};
use handeye_solver::{RobustOptions, SolutionSigma, calibrate_robust};
use serde_json::{Value, json};

use crate::console::outln;
use crate::images::ImageData;
use crate::source::{MIN_POSE_PAIRS, Source, read};
use crate::streams::{TimeOffset, keyframe_pairs, read_in_time, time_lines};
use handeye_solver::poses;
use handeye_solver::time::KeyframeRule;

mod output;

use output::{ros, table, to_json, yaml_opencv};

/// The version of `calibrate --output json`'s layout (`docs/schemas/calibrate.v1.schema.json`).
const CALIBRATE_SCHEMA_VERSION: u32 = 1;

/// How long `--repeat` warms the solver up before timing it.
const WARM_UP: std::time::Duration = std::time::Duration::from_millis(50);

/// Output formats.
#[derive(Clone, PartialEq, Eq)]
pub enum Output {
    /// A table for people.
    Table,
    /// One JSON object on stdout.
    Json,
    /// OpenCV FileStorage YAML.
    YamlOpencv,
    /// One method's camera pose (`T_base_cam` eye-to-hand, `T_tool_cam` eye-in-hand) in a ROS
    /// format, with the frames' names.
    Ros(RosFormat, handeye_ros::SessionFrames),
}

pub use output::RosFormat;

/// Settings of one `calibrate` call.
pub struct Request {
    /// The poses.
    pub source: Source,
    /// Where the camera is.
    pub setup: SetUp,
    /// Ground truth to score against.
    pub truth: Option<PathBuf>,
    /// Methods; empty: every method that works on poses.
    pub methods: Vec<Method>,
    /// Motion pairs of the AX=XB methods.
    pub pairs: PairPolicy,
    /// Solver calls to time per method (the median is reported).
    pub repeat: usize,
    /// Output format.
    pub output: Output,
    /// Least-median-of-squares outlier rejection before each method.
    pub robust: bool,
    /// Bootstrap draws for each pose method's uncertainty from the data's scatter; 0: none.
    pub uncertainty_draws: usize,
    /// Pair two timestamped streams by instant at this offset of the camera clock; `None`:
    /// by equal time stamps.
    pub time_offset: Option<TimeOffset>,
    /// Calibrate from the keyframes this rule keeps (their consecutive motions) instead of
    /// every station.
    pub keyframes: Option<KeyframeRule>,
}

/// Bootstrap draws of each pose method's uncertainty where none are asked for (`calibrate`'s
/// and `doctor`'s `--uncertainty-draws`).
pub const DEFAULT_UNCERTAINTY_DRAWS: usize = 200;

/// The seed of the uncertainty's bootstrap draws: the same data give the same uncertainty.
pub(crate) const UNCERTAINTY_SEED: u64 = 2018;

/// A method's uncertainty: 1-sigma and the 95 % bound of the error's size per unknown, from the
/// data's scatter (pose methods) or the method's own covariance (`ml-refine`).
struct Uncertainty {
    /// `scatter` or `stated`.
    source: &'static str,
    sigma: SolutionSigma,
    bound_95: SolutionSigma,
    /// Bootstrap draws whose answer broke down (left out; the method is unstable here).
    broke_down: usize,
}

struct Outcome {
    method: Method,
    solution: Result<HandEyeSolution, String>,
    /// Stations (indices of the used pairs) the robust estimation rejected.
    rejected: Vec<usize>,
    /// Median station residual of the solution (rotation at a 0.5 m lever plus translation),
    /// millimetres: how well `T_base_ee_i T_ee_target = T_base_cam T_cam_target_i` holds.
    residual_mm: Option<f64>,
    runtime_us: f64,
    /// Its uncertainty, where one could be given.
    uncertainty: Option<Uncertainty>,
}

/// `doctor`'s consistency tests on the data a calibration is about to use, as warnings: the
/// usual mistakes (millimetres, quaternion order, inverted poses, a shifted pairing) and
/// degenerate motions. They do not stop the calibration.
/// `pairs` are the eye-to-hand form of `setup`'s data.
fn warnings(setup: SetUp, pairs: &[PosePair]) -> Vec<String> {
    if pairs.len() < 4 {
        return Vec::new();
    }
    // The form of the form is the data as given: the diagnosis undoes each mistake there.
    let d = handeye_solver::diagnose::diagnose_as(setup, &form(setup, pairs));
    let mut out = Vec::new();
    if let Some((mistake, after_m)) = d.mistake {
        out.push(format!(
            "the data looks wrong: {} (median station residual {} as given, {:.3} mm after \
             that fix; `handeye doctor` checks the data in detail)",
            mistake.in_set_up(setup),
            d.residual_m
                .map_or("-".into(), |r| format!("{:.3} mm", r * 1e3)),
            after_m * 1e3
        ));
    }
    if d.mistake.is_none() && !d.residual_explained() {
        out.push(format!(
            "the data looks inconsistent: median station residual {} as given, more than the \
             {:.3} mm its own scatter explains (`handeye doctor` checks the data in detail)",
            d.residual_m
                .map_or("-".into(), |r| format!("{:.3} mm", r * 1e3)),
            d.explained_m * 1e3
        ));
    }
    if let Some(g) = &d.degeneracy {
        out.push(format!(
            "the motions are degenerate: {} (`handeye doctor` names stations to add)",
            g.problem
        ));
    }
    out
}

/// The consistency residual of a solution on `pairs` (both in the eye-to-hand form),
/// millimetres (`handeye_solver::quality::consistency_residual_m`).
fn median_residual_mm(pairs: &[PosePair], solution: &HandEyeSolution) -> Option<f64> {
    handeye_solver::quality::consistency_residual_m(pairs, &solution.transforms).map(|m| m * 1e3)
}

/// What one `calibrate` call found.
pub struct Calibrated {
    /// The JSON object of `--output json` (`docs/schemas/calibrate.v1.schema.json`), where the
    /// request asked for JSON.
    pub json: Option<Value>,
    /// What `calibrate` prints, in the request's output format.
    pub text: String,
    /// The consistency tests' warnings on the data (`doctor`'s, in one line each).
    pub warnings: Vec<String>,
    /// Whether at least one method solved the data.
    pub solved: bool,
}

/// Runs `request`, printing its output and warnings; `Ok(true)` when at least one method solved
/// the data.
pub fn calibrate(request: &Request) -> Result<bool> {
    let calibrated = calibration(request)?;
    outln!("{}", calibrated.text);
    for w in &calibrated.warnings {
        eprintln!("warning: {w}");
    }
    Ok(calibrated.solved)
}

/// Runs `request`: every method on its data, in its output format.
pub fn calibration(request: &Request) -> Result<Calibrated> {
    let setup = request.setup;
    let (pairs, counts, data, paired) = match request.time_offset {
        None => {
            let (pairs, counts, data) = read(&request.source, MIN_POSE_PAIRS)?;
            (pairs, counts, data, None)
        }
        Some(offset) => {
            let (pairs, counts, paired) = read_in_time(&request.source, offset, MIN_POSE_PAIRS)?;
            (pairs, counts, None, Some(paired))
        }
    };
    let (pairs, kept) = match &request.keyframes {
        None => (pairs, None),
        Some(rule) => keyframe_pairs(pairs, rule, data.is_some())?,
    };
    // Everything below works on the eye-to-hand form: the data as it is eye-to-hand, with the
    // robot poses inverted eye-in-hand (its `base_from_cam` is then `flange_from_cam`).
    let pairs = form(setup, &pairs);
    let truth = match (&request.truth, setup) {
        (None, _) => None,
        (Some(file), SetUp::EyeToHand) => Some(poses::read_truth(file)?),
        (Some(file), SetUp::EyeInHand) => {
            Some(poses::read_eye_in_hand_truth(file)?.eye_to_hand_form())
        }
    };
    let methods: Vec<Method> = if request.methods.is_empty() {
        Method::ALL
            .into_iter()
            .filter(|m| data.is_some() || m.uses_poses_only())
            .collect()
    } else {
        request.methods.clone()
    };
    if let (None, Some(m)) = (&data, methods.iter().find(|m| !m.uses_poses_only())) {
        bail!(
            "--method {m} needs the board points of every station, which pose files do not \
             carry: give the images as --images DIR with --robot and --rig"
        );
    }
    // Keyframes are far apart by construction: their consecutive motions are the ones to use.
    let options = SolveOptions {
        pair_policy: kept.map_or(request.pairs, |_| PairPolicy::Consecutive),
        ..SolveOptions::default()
    };
    let mut outcomes: Vec<Outcome> = methods
        .iter()
        .map(|&method| {
            solve(
                method,
                (setup, &pairs, data.as_ref()),
                &options,
                request.repeat.max(1),
                request.robust,
            )
        })
        .collect();
    let noise = uncertainties(&mut outcomes, &pairs, &options, request.uncertainty_draws);
    let warnings = warnings(setup, &pairs);
    let mut json_out = None;
    let text = match &request.output {
        Output::Table => {
            time_lines(paired.as_ref(), kept.as_ref())
                + &table(setup, &outcomes, &counts, truth.as_ref(), noise.as_ref())
        }
        Output::Json => {
            let mut out = to_json(
                setup,
                &outcomes,
                (&counts, noise.as_ref()),
                truth.as_ref(),
                &warnings,
            );
            if let Some(p) = &paired {
                out["time_offset"] = json!({
                    "offset_ms": p.offset_ms,
                    "sigma_ms": p.sigma_ms,
                    "estimated": p.sigma_ms.is_some(),
                    "correlation": p.correlation,
                    "frames_paired": p.frames,
                    "frames_left_out": p.left_out,
                });
            }
            if let Some(k) = &kept {
                out["keyframes"] = json!({ "kept": k.kept, "of": k.of });
            }
            let text = serde_json::to_string_pretty(&out)?;
            json_out = Some(out);
            text
        }
        Output::YamlOpencv => yaml_opencv(setup, &outcomes),
        Output::Ros(format, frames) => ros(*format, setup, &outcomes, frames)?,
    };
    Ok(Calibrated {
        json: json_out,
        text,
        warnings,
        solved: outcomes.iter().any(|o| o.solution.is_ok()),
    })
}

/// Gives each solved outcome its uncertainty: `ml-refine` its own covariance's, each pose method
/// (with `draws` > 0) the bootstrap's under the data's noise (`handeye_solver::scatter`: the
/// residuals under the best-fitting answer, the stations a `--robust` method kept). Returns that
/// noise, where it could be estimated.
fn uncertainties(
    outcomes: &mut [Outcome],
    pairs: &[PosePair],
    options: &SolveOptions,
    draws: usize,
) -> Option<ResidualNoise> {
    for o in outcomes.iter_mut() {
        if let Ok(c) = o.solution.as_ref().map(|s| s.diagnostics.covariance) {
            o.uncertainty = c.map(|c| Uncertainty {
                source: "stated",
                sigma: SolutionSigma::from_covariance(&c),
                bound_95: handeye_solver::error_size::block_quantiles(&c, 0.95),
                broke_down: 0,
            });
        }
    }
    let answers: Vec<HandEyeTransforms> = outcomes
        .iter()
        .filter_map(|o| o.solution.as_ref().ok().map(|s| s.transforms))
        .collect();
    let noise = scatter::data_noise(pairs, &answers).ok()?;
    if draws == 0 {
        return Some(noise);
    }
    for o in outcomes.iter_mut() {
        let Ok(s) = &o.solution else { continue };
        if o.uncertainty.is_some() || !o.method.uses_poses_only() {
            continue;
        }
        let kept: Vec<PosePair> = pairs
            .iter()
            .enumerate()
            .filter(|(i, _)| !o.rejected.contains(i))
            .map(|(_, p)| *p)
            .collect();
        o.uncertainty = scatter::scatter_uncertainty(
            o.method,
            (&kept, &noise),
            &s.transforms,
            options,
            (draws, UNCERTAINTY_SEED),
        )
        .ok()
        .map(|u| Uncertainty {
            source: "scatter",
            sigma: u.sigma,
            bound_95: u.bound_95,
            broke_down: u.broke_down,
        });
    }
    Some(noise)
}

/// The pose pairs in the eye-to-hand form of `setup`'s data (`pairs` themselves eye-to-hand,
/// their robot poses inverted eye-in-hand).
pub(crate) fn form(setup: SetUp, pairs: &[PosePair]) -> Vec<PosePair> {
    match setup {
        SetUp::EyeToHand => pairs.to_vec(),
        SetUp::EyeInHand => eye_in_hand::eye_to_hand_form(pairs),
    }
}

/// `method` on the board points of `data` in `setup`, in the eye-to-hand form.
fn solve_points<const K: usize, P: View<K>>(
    method: Method,
    setup: SetUp,
    data: &CalibrationData<P>,
    options: &SolveOptions,
) -> handeye_solver::Result<HandEyeSolution> {
    match setup {
        SetUp::EyeToHand => handeye_solver::calibrate(method, data, options),
        SetUp::EyeInHand => calibrate_eye_in_hand(method, data, options).map(|s| HandEyeSolution {
            method,
            transforms: s.transforms.eye_to_hand_form(),
            diagnostics: s.diagnostics,
        }),
    }
}

/// `method` on the data: `pairs` in the eye-to-hand form, `data` (the board points, where
/// there are images) as read.
fn solve(
    method: Method,
    (setup, pairs, data): (SetUp, &[PosePair], Option<&ImageData>),
    options: &SolveOptions,
    repeat: usize,
    robust: bool,
) -> Outcome {
    // One solver call: the solution (in the eye-to-hand form) and, with --robust, the stations
    // it rejected.
    let call = || {
        if let (false, Some(data)) = (method.uses_poses_only(), data) {
            match data {
                ImageData::Pair(data) => solve_points(method, setup, data, options),
                ImageData::Left(data) => solve_points(method, setup, data, options),
            }
            .map(|s| (s, Vec::new()))
        } else if robust {
            calibrate_robust(method, pairs, options, &RobustOptions::default())
                .map(|r| (r.solution, r.rejected))
        } else {
            calibrate_from_poses(method, pairs, options).map(|s| (s, Vec::new()))
        }
    };
    // Timing runs warm up first, as criterion does (caches, branch predictors, clock speed):
    // untimed calls for up to WARM_UP, at most `repeat` of them.
    if repeat > 1 {
        let warm_up = Instant::now();
        for _ in 0..repeat {
            if warm_up.elapsed() > WARM_UP {
                break;
            }
            let _ = call();
        }
    }
    let timed = || {
        let started = Instant::now();
        let result = call();
        (result, started.elapsed().as_secs_f64() * 1e6)
    };
    let (mut result, first) = timed();
    let mut times = vec![first];
    for _ in 1..repeat {
        let (next, time) = timed();
        result = next;
        times.push(time);
    }
    let (solution, rejected) = match result {
        Ok((solution, rejected)) => (Ok(solution), rejected),
        Err(e) => (Err(e.to_string()), Vec::new()),
    };
    times.sort_by(f64::total_cmp);
    Outcome {
        method,
        residual_mm: solution
            .as_ref()
            .ok()
            .and_then(|s| median_residual_mm(pairs, s)),
        solution,
        rejected,
        runtime_us: times[times.len() / 2],
        uncertainty: None,
    }
}

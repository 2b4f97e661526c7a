//! `handeye export` and `handeye score`: a method that cannot run as a process gets every
//! trial's request (and the pose streams `calibrate` reads) as files, is solved offline, and its
//! answers are scored exactly as a live run would score them.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

use anyhow::{Context, Result, bail};
use handeye_scenarios::calibrator::{Answer, Calibrator, MethodError, StationSet, TrialData};
use handeye_scenarios::external::{RequestPoint, Response, board_poses, parse_response, request};
use handeye_scenarios::runner::Experiment;
use handeye_scenarios::scenario::Scenario;
use handeye_solver::pose_rows;
use handeye_solver::{CalibrationData, Pose, SeedProtocol, SetUp};
use serde_json::Value;

use crate::console::{Progress, outln};
use crate::output::write_file;

/// A trial's stations as the pose streams write them: each one's reported robot pose and its
/// board pose (`None` where it has none).
type Streams = Vec<(Pose, Option<Pose>)>;

/// Records each trial's request (of the run's `setup`) instead of solving it.
struct Recorder {
    name: String,
    stations: StationSet,
    setup: [SetUp; 1],
    recorded: Mutex<BTreeMap<usize, (Value, Streams)>>,
}

impl Recorder {
    /// Keeps trial `trial`'s request and streams; the method has no answer.
    fn record(
        &self,
        trial: usize,
        request: Value,
        streams: Streams,
    ) -> Result<Answer, MethodError> {
        if let Ok(mut recorded) = self.recorded.lock() {
            recorded.insert(trial, (request, streams));
        }
        Err(MethodError::Failed("exported for offline solving".into()))
    }

    /// Records trial `trial`'s request on `data` (the pair's points or one camera's) with its
    /// robot and board pose streams.
    fn record_data<P: RequestPoint>(
        &self,
        trial: usize,
        data: &CalibrationData<P>,
        seed_roles: Option<&SeedProtocol>,
    ) -> Result<Answer, MethodError> {
        let r = request(
            &self.name,
            trial,
            (data, self.setup[0]),
            self.stations,
            seed_roles,
        );
        let streams = data
            .stations
            .iter()
            .map(|s| s.base_from_flange)
            .zip(board_poses(data))
            .collect();
        self.record(trial, r, streams)
    }
}

impl Calibrator for Recorder {
    fn stations(&self) -> StationSet {
        self.stations
    }

    fn setups(&self) -> &[SetUp] {
        &self.setup
    }

    fn cameras(&self) -> &[u32] {
        &[1, 2]
    }

    fn calibrate(
        &self,
        trial: usize,
        data: TrialData<'_>,
        seed_roles: Option<&SeedProtocol>,
    ) -> Result<Answer, MethodError> {
        match data {
            TrialData::Pair(data) => self.record_data(trial, data, seed_roles),
            TrialData::Left(data) => self.record_data(trial, data, seed_roles),
        }
    }
}

/// A method's answers by trial: the transforms (with the covariance stated for them, where
/// the estimate gave one), or why there are none.
type Answers = BTreeMap<usize, Result<Answer, String>>;

/// Answers recorded offline, by trial, for a method that got `stations` in a run of `setup`.
struct Replay {
    answers: Answers,
    file: PathBuf,
    stations: StationSet,
    setup: [SetUp; 1],
}

impl Calibrator for Replay {
    fn stations(&self) -> StationSet {
        self.stations
    }

    fn setups(&self) -> &[SetUp] {
        &self.setup
    }

    fn cameras(&self) -> &[u32] {
        &[1, 2]
    }

    fn description(&self) -> String {
        format!(
            "answers computed offline, read from {}",
            self.file.display()
        )
    }

    fn calibrate(
        &self,
        trial: usize,
        _data: TrialData<'_>,
        _seed_roles: Option<&SeedProtocol>,
    ) -> Result<Answer, MethodError> {
        self.answer(trial)
    }
}

impl Replay {
    /// The recorded answer of trial `trial`, or why there is none.
    fn answer(&self, trial: usize) -> Result<Answer, MethodError> {
        match self.answers.get(&trial) {
            Some(Ok(answer)) => Ok(*answer),
            Some(Err(why)) => Err(MethodError::Failed(why.clone())),
            None => Err(MethodError::Failed(format!(
                "no estimate for trial {trial} in {}",
                self.file.display()
            ))),
        }
    }
}

/// `handeye export`: for the method `method` (the scenario's `[[external]]` entry of that name,
/// or a new name with `stations`), every trial's request as one line of
/// `OUT/<name>/requests.jsonl`, and per trial `trial-NNNN/` with the pose streams `calibrate`
/// reads (`robot.csv` + `camera.csv`, KinHEC's layout; `poses.csv`, merged) and `truth.json`.
pub fn export(
    file: &Path,
    out: &Path,
    trials: Option<usize>,
    (method, stations): (&str, StationSet),
    bag: Option<handeye_ros::Storage>,
) -> Result<()> {
    let scenario = Scenario::load(file)?;
    let declared = scenario.file.external.iter().find(|e| e.name == method);
    let stations = declared.map_or(stations, |e| e.stations);
    let setup = scenario.file.setup;
    let mut experiment = Experiment::new(scenario, None, trials)?;
    let recorder = Arc::new(Recorder {
        name: method.into(),
        stations,
        setup: [setup],
        recorded: Mutex::new(BTreeMap::new()),
    });
    if experiment.has_external(method) {
        experiment.replace_method(method, recorder.clone())?;
    } else {
        experiment.add_method(method, recorder.clone())?;
    }
    experiment
        .preflight()
        .map_err(|e| anyhow::anyhow!("{}: {e}", file.display()))?;
    let progress = Progress::new(
        format!("export {}", experiment.scenario().file.name),
        experiment.trials() as u64,
        "trials",
    )?;
    experiment.run(&|| progress.inc());
    progress.finish();
    let dir = out.join(&experiment.scenario().file.name);
    let recorded = recorder
        .recorded
        .lock()
        .map_err(|_| anyhow::anyhow!("a trial panicked"))?;
    let mut lines = String::new();
    for (trial, (r, streams)) in recorded.iter() {
        // Each trial's own truth: `[rig]` placement and `[board]` mount sigmas vary it.
        let truth = experiment.trial_truth(*trial);
        let _ = writeln!(lines, "{r}");
        let trial_dir = dir.join(format!("trial-{trial:04}"));
        write_streams(&trial_dir, streams)?;
        if let Some(storage) = bag {
            write_bag(&trial_dir.join("bag"), streams, storage)?;
        }
        // KinHEC's unknowns, as `calibrate --truth` reads them: eye-to-hand X = T_ee_target, Y =
        // T_base_cam; eye-in-hand X = T_ee_cam, Y = T_base_target (the form's base_from_cam
        // and flange_from_target).
        let (x, y) = match setup {
            SetUp::EyeToHand => (truth.flange_from_target, truth.base_from_cam),
            SetUp::EyeInHand => (truth.base_from_cam, truth.flange_from_target),
        };
        // KinHEC's `configuration` names the set-up, so that a truth read as the other one is
        // refused (`calibrate --truth` without the run's --setup).
        let truth_json = serde_json::json!({
            "configuration": setup.configuration(),
            "X_matrix": pose_rows(&x),
            "Y_matrix": pose_rows(&y),
        });
        write_file(&trial_dir.join("truth.json"), format!("{truth_json:#}\n"))?;
    }
    write_file(&dir.join("requests.jsonl"), lines)?;
    outln!(
        "{} requests for {method} in {}; per trial the pose streams and the truth in {}",
        recorded.len(),
        dir.join("requests.jsonl").display(),
        dir.join("trial-NNNN").display()
    );
    Ok(())
}

/// Translation (metres) and quaternion (w, x, y, z) of a pose as CSV cells.
fn cells(pose: &Pose) -> String {
    let (t, q) = (pose.translation.vector, pose.rotation.quaternion());
    format!("{},{},{},{},{},{},{}", t.x, t.y, t.z, q.w, q.i, q.j, q.k)
}

/// `robot.csv`, `camera.csv` (KinHEC's export layout) and `poses.csv` (merged) of one trial's
/// stations; a station without a board pose has empty camera cells (`calibrate` skips it).
fn write_streams(dir: &Path, streams: &Streams) -> Result<()> {
    let names = |prefix: &str| {
        ["px", "py", "pz", "qw", "qx", "qy", "qz"]
            .map(|c| format!("{prefix}_{c}"))
            .join(",")
    };
    let (robot_cols, camera_cols) = (names("base_ee_meas"), names("cam_target_meas"));
    let mut robot = format!("t,{robot_cols}\n");
    let mut camera = format!("t,{camera_cols}\n");
    let mut merged = format!("frame,t,{robot_cols},{camera_cols}\n");
    for (i, (base_from_flange, board)) in streams.iter().enumerate() {
        let r = cells(base_from_flange);
        let c = board.as_ref().map_or(",,,,,,".into(), cells);
        let _ = writeln!(robot, "{i}.0,{r}");
        let _ = writeln!(camera, "{i}.0,{c}");
        let _ = writeln!(merged, "{i},{i}.0,{r},{c}");
    }
    write_file(&dir.join("robot.csv"), robot)?;
    write_file(&dir.join("camera.csv"), camera)?;
    write_file(&dir.join("poses.csv"), merged)
}

/// The frames of an exported bag: the tool in the base, the target in the camera.
pub const BAG_FRAMES: [&str; 4] = ["base_link", "tool0", "camera", "target"];

/// One trial's streams as a ROS 2 bag in `dir` (replaced): station k's robot pose
/// (`base_link` -> `tool0`) and board pose (`camera` -> `target`, where the board was seen) on
/// `/tf` at k seconds.
fn write_bag(dir: &Path, streams: &Streams, storage: handeye_ros::Storage) -> Result<()> {
    use handeye_ros::{Stamp, Transform};
    let [base, tool, camera, target] = BAG_FRAMES;
    let mut transforms = Vec::new();
    for (k, (base_from_flange, board)) in streams.iter().enumerate() {
        let stamp = Stamp {
            sec: i32::try_from(k)?,
            nanosec: 0,
        };
        transforms.push((
            Transform::from_pose(stamp, base, tool, base_from_flange),
            false,
        ));
        if let Some(cam_from_target) = board {
            transforms.push((
                Transform::from_pose(stamp, camera, target, cam_from_target),
                false,
            ));
        }
    }
    // Re-exporting replaces a trial's bag as it replaces its CSV files.
    if dir.exists() {
        std::fs::remove_dir_all(dir)?;
    }
    handeye_ros::write_transforms(dir, storage, &transforms)?;
    Ok(())
}

/// Trial numbers as `0, 1, 2, 5` (the first ten, then how many more).
fn list_trials(trials: &[usize]) -> String {
    const SHOWN: usize = 10;
    let mut text = trials
        .iter()
        .take(SHOWN)
        .map(|t| format!("trial {t}"))
        .collect::<Vec<_>>()
        .join(", ");
    if trials.len() > SHOWN {
        let _ = write!(text, " and {} more", trials.len() - SHOWN);
    }
    text
}

/// Reads `handeye score`'s estimates for a run of `setup`: one response per line with its
/// `trial` and `method` (and the set-up's unknowns); per method the answers by trial. Bad lines
/// are errors naming the file and line.
pub fn read_estimates(file: &Path, setup: SetUp) -> Result<BTreeMap<String, Answers>> {
    let text =
        std::fs::read_to_string(file).with_context(|| format!("cannot read {}", file.display()))?;
    let mut out: BTreeMap<String, Answers> = BTreeMap::new();
    for (n, line) in text.lines().enumerate() {
        if line.trim().is_empty() {
            continue;
        }
        let at = || format!("{}:{}", file.display(), n + 1);
        let value: Value =
            serde_json::from_str(line).with_context(|| format!("{}: not JSON", at()))?;
        let trial = value
            .get("trial")
            .and_then(Value::as_u64)
            .with_context(|| format!("{}: no whole-number `trial`", at()))?;
        let method = value
            .get("method")
            .and_then(Value::as_str)
            .with_context(|| format!("{}: no `method` name", at()))?;
        let answers = out.entry(method.to_string()).or_default();
        if answers
            .insert(
                trial as usize,
                parse_response(line, setup).and_then(Response::into_result),
            )
            .is_some()
        {
            bail!("{}: a second estimate of trial {trial} for {method}", at());
        }
    }
    if out.is_empty() {
        bail!("{}: no estimates", file.display());
    }
    Ok(out)
}

/// Puts the estimates of `file` in place of their methods in `experiment`: a method the
/// scenario declares as `[[external]]` is replaced (its command is not run), any other new name
/// is added; a built-in name is an error, and so is a method without an answer for every trial
/// of the run unless `partial` (then those trials fail).
pub fn replay(experiment: &mut Experiment, file: &Path, partial: bool) -> Result<()> {
    let setup = experiment.scenario().file.setup;
    for (method, answers) in read_estimates(file, setup)? {
        let missing: Vec<usize> = (0..experiment.trials())
            .filter(|t| !answers.contains_key(t))
            .collect();
        if !missing.is_empty() && !partial {
            bail!(
                "{}: {method} has no estimate for {} of the run's {} trials ({}); answer every                  request of `handeye export`, or score with --partial (those trials then fail)",
                file.display(),
                missing.len(),
                experiment.trials(),
                list_trials(&missing)
            );
        }
        // A method the scenario declares gets the stations it declares; a new one the spread set.
        let stations = experiment
            .scenario()
            .file
            .external
            .iter()
            .find(|e| e.name == method)
            .map_or(StationSet::Spread, |e| e.stations);
        let replay = Arc::new(Replay {
            answers,
            file: file.to_path_buf(),
            stations,
            setup: [setup],
        });
        if method.parse::<handeye_solver::Method>().is_ok() {
            bail!(
                "{}: `{method}` is a built-in method; estimates are for methods outside handeye",
                file.display()
            );
        }
        if experiment.has_external(&method) {
            experiment.replace_method(&method, replay)?;
        } else {
            experiment.add_method(&method, replay)?;
        }
    }
    Ok(())
}

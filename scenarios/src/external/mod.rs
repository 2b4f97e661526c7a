//! External methods: a user's program, in any language, that calibrates over protocol version 1
//! (`docs/external.md`): one JSON request per line on its stdin, one JSON response per line on
//! its stdout.
//!
//! The method's processes are a pool: a worker thread takes an idle one (or starts one the first
//! time none is idle) for each request and gives it back, so there are at most as many as
//! worker threads, each kept for the run; requests to one process are strictly sequential.
//! Writing the request and reading the answer share one deadline (`timeout_s`). An answer
//! `{"error": ...}` fails that trial and keeps the process. A fault (a crash, a time-out, a line
//! that is not JSON, a response addressed to another trial, a line written while no request was
//! outstanding, a missing key, a non-finite number or a 3x3 block that is not a rotation) fails
//! that trial with the reason and kills the process's whole process group; the next request
//! starts a fresh process. Every process is killed when the run ends ([`process`]).

mod detector;
mod process;
mod protocol;

use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex, PoisonError};
use std::time::Duration;

use handeye_solver::{CalibrationData, SeedProtocol};
use serde_json::Value;

pub use detector::{DETECTOR_PROTOCOL, DetectorImage, ExternalDetector, UNSTATED_SIGMA_FLOOR_PX};
pub use process::end_all_processes;
pub use protocol::{
    PROTOCOL, RequestPoint, RequestStation, Response, TrialRequest, board_poses, check_addressed,
    parse_response, read_line, request, response,
};

use crate::calibrator::{Answer, Calibrator, MethodError, SetUp, StationSet, TrialData};
use crate::scenario::ExternalSection;
use process::{Pool, Process};

/// How much of a method's stderr its log keeps, bytes; the rest is counted, not written.
const LOG_CAP: usize = 1 << 20;

/// An external method of a run: its spec, the program resolved, and its idle processes.
pub struct ExternalMethod {
    /// The `[[external]]` entry.
    pub spec: ExternalSection,
    /// The set-up of the run's requests.
    setup: SetUp,
    program: PathBuf,
    /// The scenario file's folder: the processes' working directory.
    dir: PathBuf,
    idle: Pool,
    /// Where its processes' stderr goes (none: discarded).
    log: Mutex<Option<Arc<Mutex<Log>>>>,
}

impl Calibrator for ExternalMethod {
    fn stations(&self) -> StationSet {
        self.spec.stations
    }

    fn setups(&self) -> &[SetUp] {
        &self.spec.setups
    }

    fn cameras(&self) -> &[u32] {
        &self.spec.cameras
    }

    fn description(&self) -> String {
        format!("the program {:?}", self.spec.command)
    }

    /// Starts the command once and stops it: a command that cannot be started is bad input,
    /// found before any trial.
    fn preflight(&self) -> Result<(), String> {
        self.start().map(drop)
    }

    /// Sends the stderr of the processes started from now on to `path` (at most 1 MiB is
    /// kept).
    fn log_to(&self, path: &Path) -> std::io::Result<()> {
        if let Some(dir) = path.parent() {
            std::fs::create_dir_all(dir)?;
        }
        let file = std::fs::File::create(path)?;
        *self.log.lock().unwrap_or_else(PoisonError::into_inner) =
            Some(Arc::new(Mutex::new(Log { file, written: 0 })));
        Ok(())
    }

    /// One request to a process of the method (see [`ExternalMethod::solve`]): both cameras'
    /// points, or one camera's (its `[[external]]` entry lists `cameras = [1]`).
    fn calibrate(
        &self,
        trial: usize,
        data: TrialData<'_>,
        seed_roles: Option<&SeedProtocol>,
    ) -> Result<Answer, MethodError> {
        let request = match data {
            TrialData::Pair(data) => self.request(trial, data, seed_roles),
            TrialData::Left(data) => self.request(trial, data, seed_roles),
        };
        self.solve(&request)
    }
}

/// An external program `program` (a command's first word) resolved against `scenario_dir`
/// (an empty path is the current folder), and the absolute folder it runs in: a relative
/// path with a `/` joins the folder, a bare name is looked up on `PATH`.
fn resolve_program(program: &str, scenario_dir: &Path) -> (PathBuf, PathBuf) {
    let scenario_dir = if scenario_dir.as_os_str().is_empty() {
        Path::new(".")
    } else {
        scenario_dir
    };
    // Absolute, because the process runs in `scenario_dir` and a relative program path
    // would be looked up from there on some platforms and from here on others.
    let scenario_dir =
        std::path::absolute(scenario_dir).unwrap_or_else(|_| scenario_dir.to_path_buf());
    let path = PathBuf::from(program);
    let path = if path.is_relative() && program.contains('/') {
        scenario_dir.join(path)
    } else {
        path
    };
    (path, scenario_dir)
}

/// A capped stderr log shared by the method's processes.
struct Log {
    file: std::fs::File,
    written: usize,
}

impl Log {
    /// Appends what fits under [`LOG_CAP`].
    fn append(&mut self, bytes: &[u8]) {
        let take = LOG_CAP.saturating_sub(self.written).min(bytes.len());
        if take > 0 && self.file.write_all(&bytes[..take]).is_ok() {
            self.written += take;
        }
    }
}

impl ExternalMethod {
    /// The protocol's request of trial `trial` on `data` (the pair's points or one camera's).
    fn request<P: RequestPoint>(
        &self,
        trial: usize,
        data: &CalibrationData<P>,
        seed_roles: Option<&SeedProtocol>,
    ) -> Value {
        request(
            &self.spec.name,
            trial,
            (data, self.setup),
            self.spec.stations,
            seed_roles,
        )
    }

    /// The method of `spec` in a run of `setup`, its relative program path resolved against
    /// `scenario_dir` (an empty path is the current folder).
    pub fn new(spec: &ExternalSection, scenario_dir: &Path, setup: SetUp) -> Self {
        let (program, dir) = resolve_program(&spec.command[0], scenario_dir);
        Self {
            spec: spec.clone(),
            setup,
            program,
            dir,
            idle: Pool::default(),
            log: Mutex::new(None),
        }
    }

    fn start(&self) -> Result<Process, String> {
        let log = self
            .log
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
            .clone();
        Process::start(&self.program, &self.spec.command[1..], &self.dir, log).map_err(|e| {
            format!(
                "external method {}: cannot start {:?}: {e}",
                self.spec.name, self.spec.command
            )
        })
    }

    /// One request (its `trial` and `method` are those the answer must carry, where it carries
    /// them), answered by an idle process of this method or a new one. The method's own error
    /// keeps the process; a fault kills it (with its process group) and fails the request with
    /// the reason.
    pub fn solve(&self, request: &Value) -> Result<Answer, MethodError> {
        let trial = request
            .get("trial")
            .and_then(Value::as_u64)
            .map_or(0, |t| t as usize);
        let mut process = self
            .idle
            .take(|| self.start().map_err(MethodError::Fault))?;
        let mut line = request.to_string();
        line.push('\n');
        let timeout = Duration::from_secs_f64(self.spec.timeout_s);
        let answer = process
            .exchange(line.as_bytes(), trial, timeout)
            .and_then(|line| read_line(&line))
            .and_then(|value| {
                check_addressed(&value, trial, &self.spec.name)?;
                response(&value, self.setup)
            });
        match answer {
            Ok(answer) => {
                self.idle.give(process);
                answer.into_result().map_err(MethodError::Failed)
            }
            // Dropping the process kills its group.
            Err(fault) => Err(MethodError::Fault(fault)),
        }
    }
}

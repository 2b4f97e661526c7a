//! External methods: a user's program, in any language, that calibrates over protocol version 1
//! (`docs/external.md`): one JSON request per line on its stdin, one JSON response per line on
//! its stdout.
//!
//! The method's processes are a pool: a worker thread takes an idle one (or starts one the first
//! time none is idle) for each request and gives it back, so there are at most as many as
//! worker threads, each kept for the run; requests to one process are strictly sequential. A crash, a time-out
//! (the process is killed), a line that is not JSON, a missing key, a non-finite number or a
//! 3x3 block that is not a rotation fail that trial of that method with the reason, and the
//! next request starts a fresh process. Every process is killed when the run ends.

use std::io::{BufRead, BufReader, Read, Write};
use std::path::{Path, PathBuf};
use std::process::{Child, ChildStdin, Command, Stdio};
use std::sync::mpsc::{Receiver, RecvTimeoutError, channel};
use std::sync::{Arc, Mutex};
use std::time::Duration;

use handeye_solver::ObservedPoint;
use handeye_solver::pose_from_matrix;
use handeye_solver::{CalibrationData, HandEyeTransforms, Pose, SeedProtocol};
use nalgebra::{Matrix2, Matrix4};
use serde_json::{Value, json};

use crate::calibrator::Calibrator;
use crate::scenario::{ExternalSection, ExternalStations};

/// The protocol version this runner speaks.
pub const PROTOCOL: u32 = 1;

/// How much of a method's stderr its log keeps, bytes; the rest is counted, not written.
const LOG_CAP: usize = 1 << 20;

/// Tolerance of a returned 3x3 block's orthonormality and determinant.
const ROTATION_TOLERANCE: f64 = 1e-6;

/// One running process of the method.
struct Client {
    child: Child,
    stdin: ChildStdin,
    lines: Receiver<std::io::Result<String>>,
}

impl Drop for Client {
    fn drop(&mut self) {
        self.child.kill().ok();
        self.child.wait().ok();
    }
}

/// An external method of a run: its spec, the program resolved, and its idle processes.
pub struct ExternalMethod {
    /// The `[[external]]` entry.
    pub spec: ExternalSection,
    program: PathBuf,
    /// The scenario file's folder: the processes' working directory.
    dir: PathBuf,
    idle: Mutex<Vec<Client>>,
    log: Option<Arc<Mutex<Log>>>,
}

impl Calibrator for ExternalMethod {
    fn stations(&self) -> ExternalStations {
        self.spec.stations
    }

    /// One request to a process of the method (see [`ExternalMethod::solve`]).
    fn calibrate(
        &self,
        trial: usize,
        data: &CalibrationData,
        seed_roles: Option<&SeedProtocol>,
    ) -> Result<HandEyeTransforms, String> {
        self.solve(&request(
            &self.spec.name,
            trial,
            data,
            self.spec.stations,
            seed_roles,
        ))
    }
}

/// A capped stderr log shared by the method's processes.
struct Log {
    file: std::fs::File,
    written: usize,
}

impl ExternalMethod {
    /// The method of `spec`, its relative program path resolved against `scenario_dir`.
    pub fn new(spec: &ExternalSection, scenario_dir: &Path) -> Self {
        // Absolute, because the process runs in `scenario_dir` and a relative program path
        // would be looked up from there on some platforms and from here on others.
        let scenario_dir =
            std::path::absolute(scenario_dir).unwrap_or_else(|_| scenario_dir.to_path_buf());
        let scenario_dir = scenario_dir.as_path();
        let program = PathBuf::from(&spec.command[0]);
        let program = if program.is_relative() && spec.command[0].contains('/') {
            scenario_dir.join(program)
        } else {
            program
        };
        Self {
            spec: spec.clone(),
            program,
            dir: scenario_dir.to_path_buf(),
            idle: Mutex::new(Vec::new()),
            log: None,
        }
    }

    /// Sends the processes' stderr to `path` (at most 1 MiB is kept).
    pub fn log_to(&mut self, path: &Path) -> std::io::Result<()> {
        if let Some(dir) = path.parent() {
            std::fs::create_dir_all(dir)?;
        }
        let file = std::fs::File::create(path)?;
        self.log = Some(Arc::new(Mutex::new(Log { file, written: 0 })));
        Ok(())
    }

    /// Starts the command once and stops it: a command that cannot be started is bad input,
    /// found before any trial.
    pub fn check_starts(&self) -> Result<(), String> {
        self.spawn().map(drop)
    }

    fn spawn(&self) -> Result<Client, String> {
        let mut child = Command::new(&self.program)
            .args(&self.spec.command[1..])
            .current_dir(&self.dir)
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(if self.log.is_some() {
                Stdio::piped()
            } else {
                Stdio::null()
            })
            .spawn()
            .map_err(|e| {
                format!(
                    "external method {}: cannot start {:?}: {e}",
                    self.spec.name, self.spec.command
                )
            })?;
        let (Some(stdin), Some(stdout)) = (child.stdin.take(), child.stdout.take()) else {
            child.kill().ok();
            return Err(format!("external method {}: no pipes", self.spec.name));
        };
        let (send, lines) = channel();
        std::thread::spawn(move || {
            for line in BufReader::new(stdout).lines() {
                if send.send(line).is_err() {
                    break;
                }
            }
        });
        if let (Some(mut stderr), Some(log)) = (child.stderr.take(), self.log.clone()) {
            std::thread::spawn(move || {
                let mut buf = [0u8; 8192];
                while let Ok(n) = stderr.read(&mut buf) {
                    if n == 0 {
                        break;
                    }
                    if let Ok(mut log) = log.lock() {
                        log.append(&buf[..n]);
                    }
                }
            });
        }
        Ok(Client {
            child,
            stdin,
            lines,
        })
    }

    /// One request, answered by an idle process of this method or a new one. A fault kills the
    /// process and fails the request with the reason.
    pub fn solve(&self, request: &Value) -> Result<HandEyeTransforms, String> {
        let idle = self.idle.lock().ok().and_then(|mut v| v.pop());
        let mut client = match idle {
            Some(c) => c,
            None => self.spawn()?,
        };
        let answer = exchange(&mut client, request, self.spec.timeout_s);
        let answer = answer.and_then(|line| parse_response(&line));
        if answer.is_ok() {
            if let Ok(mut idle) = self.idle.lock() {
                idle.push(client);
            }
        }
        answer
    }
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

/// Writes `request` as one line and reads one line back within `timeout_s`.
fn exchange(client: &mut Client, request: &Value, timeout_s: f64) -> Result<String, String> {
    let mut line = request.to_string();
    line.push('\n');
    client
        .stdin
        .write_all(line.as_bytes())
        .and_then(|()| client.stdin.flush())
        .map_err(|e| format!("the process does not read its requests ({e}); did it exit?"))?;
    match client
        .lines
        .recv_timeout(Duration::from_secs_f64(timeout_s))
    {
        Ok(Ok(line)) => Ok(line),
        Ok(Err(e)) => Err(format!("cannot read the response: {e}")),
        Err(RecvTimeoutError::Timeout) => Err(format!(
            "no response within {timeout_s} s (timeout_s); the process was killed"
        )),
        Err(RecvTimeoutError::Disconnected) => {
            let status = client
                .child
                .wait()
                .map_or("unknown".into(), |s| s.to_string());
            Err(format!("the process exited without a response ({status})"))
        }
    }
}

/// A response line: the two transforms, or the method's own error, checked as a live response
/// is (keys, finite numbers, rotations to 1e-6). Keys it does not know are ignored.
pub fn parse_response(line: &str) -> Result<HandEyeTransforms, String> {
    let value: Value = serde_json::from_str(line).map_err(|e| {
        let shown: String = line.chars().take(80).collect();
        format!("the response is not JSON ({e}): {shown:?}")
    })?;
    if let Some(message) = value.get("error") {
        return Err(format!(
            "the method failed: {}",
            message.as_str().unwrap_or(&message.to_string())
        ));
    }
    let pose = |key: &str| -> Result<Pose, String> {
        let rows = value
            .get(key)
            .and_then(Value::as_array)
            .filter(|r| r.len() == 4)
            .ok_or_else(|| format!("the response has no 4x4 `{key}`"))?;
        let mut m = Matrix4::zeros();
        for (i, row) in rows.iter().enumerate() {
            let row = row
                .as_array()
                .filter(|r| r.len() == 4)
                .ok_or_else(|| format!("`{key}` row {i} is not 4 numbers"))?;
            for (j, v) in row.iter().enumerate() {
                let x = v
                    .as_f64()
                    .filter(|x| x.is_finite())
                    .ok_or_else(|| format!("`{key}`[{i}][{j}] is not a finite number: {v}"))?;
                m[(i, j)] = x;
            }
        }
        pose_from_matrix(&m, ROTATION_TOLERANCE, key).map_err(|e| e.to_string())
    };
    Ok(HandEyeTransforms {
        base_from_cam: pose("base_from_cam")?,
        flange_from_target: pose("flange_from_target")?,
    })
}

/// A 4x4 homogeneous matrix, row-major, metres.
pub type Matrix4RowMajor = [[f64; 4]; 4];

/// A pose as every JSON output of handeye writes it: the rows of its 4x4 matrix (metres).
pub fn rows(pose: &Pose) -> Matrix4RowMajor {
    let m = pose.to_homogeneous();
    std::array::from_fn(|r| std::array::from_fn(|c| m[(r, c)]))
}

/// A station's image point as the protocol writes it, with the detector's covariances where
/// there are some.
fn point(p: &ObservedPoint) -> Value {
    let mut point = json!({
        "id": p.id,
        "left_px": [p.pixel.left.x, p.pixel.left.y],
        "right_px": [p.pixel.right.x, p.pixel.right.y],
    });
    if let Some(c) = &p.pixel_covariance {
        let rows = |m: &Matrix2<f64>| [[m[(0, 0)], m[(0, 1)]], [m[(1, 0)], m[(1, 1)]]];
        point["left_cov_px"] = json!(rows(&c.left));
        point["right_cov_px"] = json!(rows(&c.right));
    }
    point
}

/// The request of trial `trial` for `method` on `data` (the station set it asked for; the seed
/// roles with the seed protocol).
pub fn request(
    method: &str,
    trial: usize,
    data: &CalibrationData,
    stations: ExternalStations,
    seed_roles: Option<&SeedProtocol>,
) -> Value {
    let rig = &data.rig;
    let board_poses: Vec<Option<Pose>> = match data.pose_pairs() {
        Ok(pairs) if pairs.len() == data.stations.len() => {
            pairs.into_iter().map(|p| Some(p.cam_from_target)).collect()
        }
        _ => vec![None; data.stations.len()],
    };
    let stations_json: Vec<Value> = data
        .stations
        .iter()
        .zip(&board_poses)
        .map(|(s, board)| {
            let mut station = json!({
                "base_from_flange": rows(&s.base_from_flange),
                "cam_from_target": board.as_ref().map(rows),
                "points": s.points.iter().map(point).collect::<Vec<_>>(),
            });
            if let Some(c) = &s.pose_covariance {
                let rows: [[f64; 6]; 6] =
                    std::array::from_fn(|r| std::array::from_fn(|k| c[(r, k)]));
                station["pose_covariance"] = json!(rows);
            }
            station
        })
        .collect();
    let mut request = json!({
        "protocol": PROTOCOL,
        "method": method,
        "trial": trial,
        "rig": {
            "focal_px": rig.focal_px,
            "left_cx_px": rig.left_cx_px,
            "right_cx_px": rig.right_cx_px,
            "cy_px": rig.cy_px,
            "baseline_m": rig.baseline_m,
            "width_px": rig.width_px,
            "height_px": rig.height_px,
        },
        "board": {
            "points_m": data.board.points.iter().map(|p| [p.x, p.y, p.z]).collect::<Vec<_>>(),
        },
        "stations": stations_json,
    });
    if let (ExternalStations::Seed, Some(roles)) = (stations, seed_roles) {
        request["seed_roles"] = json!({
            "home": roles.home,
            "translations": roles.translations,
            "rotations": roles.rotations,
        });
    }
    request
}

//! External detectors: a user's program, in any language, that finds the board in the rendered
//! observer's images over the detector protocol (`docs/external.md`, "Detectors under test"):
//! one JSON request per image on its stdin (the image's path, the board, the trial, the
//! station and the camera), one JSON line on its stdout with the points it found by id.
//!
//! Its processes are a pool, as an external method's are, under the same rules: one deadline
//! per image (`timeout_s`), an answer `{"error": ...}` loses that station and keeps the
//! process, a fault (a crash, a time-out, a line that is not JSON, an answer addressed to
//! another image, an id the board does not have or given twice, a pixel off the image) loses
//! the station with the reason and kills the process's group. The images are written as PNGs
//! (8 or 16 bits, the sensor's depth) into a folder of the run's, removed with the detector.

use std::path::{Path, PathBuf};
use std::time::Duration;

use handeye_solver::detect::{BoardDetection, DetectError, DetectedPoint};
use handeye_solver::target::Target;
use nalgebra::{Matrix2, Point2};
use serde_json::{Value, json};

use super::process::{Pool, Process};
use super::protocol::{read_line, shown};
use super::resolve_program;
use crate::scenario::ExternalDetectorSection;

/// The detector protocol's name and version, in every request.
pub const DETECTOR_PROTOCOL: &str = "handeye-detector/1";

/// The per-coordinate sigma of a point whose answer states none and whose detection's
/// homography fits too closely to tell (fewer than five points), pixels.
pub const UNSTATED_SIGMA_FLOOR_PX: f64 = 0.01;

/// A point of an answer: its id, pixel and stated sigma (pixels per coordinate), if any.
type AnsweredPoint = (usize, Point2<f64>, Option<f64>);

/// One image for the detector: where it is and which it is.
pub struct DetectorImage<'a> {
    /// The trial.
    pub trial: usize,
    /// The station (the index into the trial's stations).
    pub station: usize,
    /// `left` or `right`.
    pub camera: &'static str,
    /// The samples, 0 to `full_scale`.
    pub samples: &'a [u16],
    /// Width and height, pixels.
    pub size: (u32, u32),
    /// 8 or 16.
    pub bit_depth: u8,
}

/// An external detector of a run: its spec, the program resolved, its idle processes and the
/// folder its images are written to.
pub struct ExternalDetector {
    /// The `[[external_detector]]` entry.
    pub spec: ExternalDetectorSection,
    program: PathBuf,
    dir: PathBuf,
    images: PathBuf,
    idle: Pool,
}

impl Drop for ExternalDetector {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.images);
    }
}

impl ExternalDetector {
    /// The detector of `spec`, its relative program path resolved against `scenario_dir`; its
    /// images go into a fresh folder under the system's temporary folder.
    pub fn new(spec: &ExternalDetectorSection, scenario_dir: &Path) -> Self {
        let (program, dir) = resolve_program(&spec.command[0], scenario_dir);
        let unique = format!(
            "handeye-detector-{}-{}-{:p}",
            std::process::id(),
            spec.name,
            spec
        );
        Self {
            spec: spec.clone(),
            program,
            dir,
            images: std::env::temp_dir().join(unique),
            idle: Pool::default(),
        }
    }

    fn start(&self) -> Result<Process, String> {
        Process::start(&self.program, &self.spec.command[1..], &self.dir, None).map_err(|e| {
            format!(
                "external detector {}: cannot start {:?}: {e}",
                self.spec.name, self.spec.command
            )
        })
    }

    /// Starts the command once and stops it, and makes the images' folder: a command that
    /// cannot start is bad input, found before any trial.
    pub fn preflight(&self) -> Result<(), String> {
        std::fs::create_dir_all(&self.images).map_err(|e| {
            format!(
                "external detector {}: cannot make {}: {e}",
                self.spec.name,
                self.images.display()
            )
        })?;
        self.start().map(drop)
    }

    /// The points of `target` the program finds in `image`, as a detection: each point with
    /// its stated sigma (`sigma_px`) or, where the answer states none, the RMS of the points
    /// about their homography (at least [`UNSTATED_SIGMA_FLOOR_PX`]).
    pub fn detect(
        &self,
        image: &DetectorImage<'_>,
        target: &Target,
    ) -> Result<BoardDetection, DetectError> {
        let fail = |why: String| DetectError::External(format!("{}: {why}", self.spec.name));
        let path = self.write(image).map_err(fail)?;
        let request = json!({
            "protocol": DETECTOR_PROTOCOL,
            "detector": self.spec.name,
            "trial": image.trial,
            "station": image.station,
            "camera": image.camera,
            "image": path.display().to_string(),
            "width": image.size.0,
            "height": image.size.1,
            "bit_depth": image.bit_depth,
            "board": target,
        });
        let answer = self.exchange(&request, image.trial);
        let _ = std::fs::remove_file(&path);
        let points = answer
            .and_then(|value| points(&value, image, target))
            .map_err(fail)?;
        detection(points, target)
    }

    /// One request to an idle process (or a new one): the answer as JSON, the program's own
    /// `{"error": ...}` as an error that keeps the process, a fault as one that kills it.
    fn exchange(&self, request: &Value, trial: usize) -> Result<Value, String> {
        let mut process = self.idle.take(|| self.start())?;
        let mut line = request.to_string();
        line.push('\n');
        let timeout = Duration::from_secs_f64(self.spec.timeout_s);
        let value = process
            .exchange(line.as_bytes(), trial, timeout)
            .and_then(|line| read_line(&line))
            .and_then(|value| addressed(value, request))?;
        self.idle.give(process);
        match value.get("error") {
            Some(error) => Err(format!(
                "the detector failed: {}",
                error
                    .as_str()
                    .map_or_else(|| error.to_string(), str::to_owned)
            )),
            None => Ok(value),
        }
    }

    /// Writes `image` as a PNG of its bit depth into the images' folder.
    fn write(&self, image: &DetectorImage<'_>) -> Result<PathBuf, String> {
        std::fs::create_dir_all(&self.images).map_err(|e| e.to_string())?;
        let path = self.images.join(format!(
            "trial{}-station{}-{}.png",
            image.trial, image.station, image.camera
        ));
        let (w, h) = image.size;
        let written = if image.bit_depth == 8 {
            let bytes: Vec<u8> = image.samples.iter().map(|&v| v.min(255) as u8).collect();
            image::GrayImage::from_raw(w, h, bytes).map(|i| i.save(&path))
        } else {
            image::ImageBuffer::<image::Luma<u16>, Vec<u16>>::from_raw(w, h, image.samples.to_vec())
                .map(|i| i.save(&path))
        };
        match written {
            Some(Ok(())) => Ok(path),
            Some(Err(e)) => Err(format!("cannot write {}: {e}", path.display())),
            None => Err("the image's samples do not fill its size".into()),
        }
    }
}

/// `value` where it answers `request` (its `trial`, `station` and `camera`, where it carries
/// them), else the fault.
fn addressed(value: Value, request: &Value) -> Result<Value, String> {
    if !value.is_object() {
        return Err(format!(
            "the answer is not a JSON object: {}",
            shown(&value.to_string())
        ));
    }
    for key in ["trial", "station", "camera"] {
        if let Some(got) = value.get(key)
            && Some(got) != request.get(key)
        {
            return Err(format!(
                "the answer is addressed to {key} {got}, not {}",
                request[key]
            ));
        }
    }
    Ok(value)
}

/// The answer's points (`{"points": [{"id", "pixel": [x, y], "sigma_px"?}]}`), checked: ids of
/// the board, each once, finite pixels on the image, positive finite sigmas.
fn points(
    value: &Value,
    image: &DetectorImage<'_>,
    target: &Target,
) -> Result<Vec<AnsweredPoint>, String> {
    let list = value
        .get("points")
        .and_then(Value::as_array)
        .ok_or("the answer has no \"points\" array")?;
    let count = target.point_count();
    let (w, h) = (f64::from(image.size.0), f64::from(image.size.1));
    let mut out = Vec::with_capacity(list.len());
    let mut seen = vec![false; count];
    for (k, p) in list.iter().enumerate() {
        let id = p
            .get("id")
            .and_then(Value::as_u64)
            .map(|id| id as usize)
            .filter(|&id| id < count)
            .ok_or_else(|| {
                format!(
                    "points[{k}]: expected an \"id\" from 0 to {}, got {}",
                    count - 1,
                    p
                )
            })?;
        if std::mem::replace(&mut seen[id], true) {
            return Err(format!("points[{k}]: id {id} is given twice"));
        }
        let pixel = p
            .get("pixel")
            .and_then(Value::as_array)
            .filter(|a| a.len() == 2)
            .and_then(|a| Some(Point2::new(a[0].as_f64()?, a[1].as_f64()?)))
            .filter(|q| (-0.5..w - 0.5).contains(&q.x) && (-0.5..h - 0.5).contains(&q.y))
            .ok_or_else(|| {
                format!("points[{k}]: expected a \"pixel\" [x, y] on the {w} x {h} image, got {p}")
            })?;
        let sigma = match p.get("sigma_px") {
            None | Some(Value::Null) => None,
            Some(s) => Some(
                s.as_f64()
                    .filter(|s| s.is_finite() && *s > 0.0)
                    .ok_or_else(|| {
                        format!("points[{k}]: \"sigma_px\" must be a positive number, got {s}")
                    })?,
            ),
        };
        out.push((id, pixel, sigma));
    }
    Ok(out)
}

/// A detection of `points`: sorted by id, the homography fitted, each covariance its stated
/// sigma squared or the homography's RMS residual squared (at least the floor).
fn detection(
    mut points: Vec<AnsweredPoint>,
    target: &Target,
) -> Result<BoardDetection, DetectError> {
    points.sort_by_key(|p| p.0);
    let model = target.model();
    let board: Vec<Point2<f64>> = points
        .iter()
        .map(|(id, _, _)| Point2::new(model.points[*id].x, model.points[*id].y))
        .collect();
    let pixels: Vec<Point2<f64>> = points.iter().map(|p| p.1).collect();
    let too_few = DetectError::TooFewPoints {
        image: "the image",
        found: points.len(),
        need: 4,
    };
    let image_from_board =
        handeye_solver::detect::fit_homography(&board, &pixels).ok_or(too_few)?;
    let squared: f64 = board
        .iter()
        .zip(&pixels)
        .filter_map(|(b, p)| {
            let q = image_from_board * nalgebra::Vector3::new(b.x, b.y, 1.0);
            (q.z.abs() > 1e-12).then(|| (q.xy() / q.z - p.coords).norm_squared())
        })
        .sum();
    let homography_rms_px = (squared / points.len() as f64).sqrt();
    // Per coordinate, with the homography's 8 parameters taken out of the residual's degrees
    // of freedom (two per point).
    let dof = (2 * points.len()).saturating_sub(8).max(1) as f64;
    let unstated = (squared / dof).sqrt().max(UNSTATED_SIGMA_FLOOR_PX);
    Ok(BoardDetection {
        points: points
            .into_iter()
            .map(|(id, pixel, sigma)| DetectedPoint {
                id,
                pixel,
                covariance_px: Matrix2::identity() * sigma.unwrap_or(unstated).powi(2),
            })
            .collect(),
        image_from_board,
        homography_rms_px,
        unidentified: 0,
    })
}

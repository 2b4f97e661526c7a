//! Protocol version 1's messages (`docs/external.md`): the request of a trial (from two
//! cameras' points or one's), and the checks of a response line (JSON, addressed to its request, keys, finite numbers, rotations).

use handeye_solver::monocular::{MonoCalibrationData, MonoPoint};
use handeye_solver::{CalibrationData, HandEyeTransforms, Mat12, Pose, SeedProtocol, SetUp};
use handeye_solver::{ObservedPoint, Rig};
use handeye_solver::{pose_from_matrix, pose_rows};
use nalgebra::{Matrix2, Matrix4, Matrix6};
use serde_json::{Value, json};

use crate::calibrator::{Answer, StationSet};

/// The protocol version this runner speaks.
pub const PROTOCOL: u32 = 1;

/// Tolerance of a returned 3x3 block's orthonormality and determinant.
const ROTATION_TOLERANCE: f64 = 1e-6;

/// Characters of a faulty line quoted in its error.
const SHOWN_CHARS: usize = 80;

/// A well-formed response: the method's answer, or its own account of why it has none.
#[derive(Debug, Clone, PartialEq)]
pub enum Response {
    /// The two transforms, and the covariance the method states for them where it gave one
    /// (boxed: a covariance is 1 kB).
    Solved(Box<Answer>),
    /// The method's `{"error": ...}`: a normal answer that says this trial has no solution.
    Failed(String),
}

impl Response {
    /// The answer, or the method's error as the trial's failure message.
    pub fn into_result(self) -> Result<Answer, String> {
        match self {
            Response::Solved(a) => Ok(*a),
            Response::Failed(message) => Err(format!("the method failed: {message}")),
        }
    }
}

/// The first [`SHOWN_CHARS`] characters of `line`, quoted, for an error message.
pub(crate) fn shown(line: &str) -> String {
    let shown: String = line.chars().take(SHOWN_CHARS).collect();
    format!("{shown:?}")
}

/// A response line as JSON, or the protocol fault that it is not.
pub fn read_line(line: &str) -> Result<Value, String> {
    serde_json::from_str(line)
        .map_err(|e| format!("the response is not JSON ({e}): {}", shown(line)))
}

/// Checks that a response's optional `"trial"` and `"method"` name the request it answers
/// (`trial` of `method`); a response that names another is a protocol fault.
pub fn check_addressed(value: &Value, trial: usize, method: &str) -> Result<(), String> {
    if let Some(t) = value.get("trial")
        && t.as_u64() != Some(trial as u64)
    {
        return Err(format!(
            "protocol fault: the response is for trial {t}, but the request was trial {trial} \
             (a line left from an earlier request, or an answer out of order?)"
        ));
    }
    if let Some(m) = value.get("method")
        && m.as_str() != Some(method)
    {
        return Err(format!(
            "protocol fault: the response is for method {m}, but the request was for {method:?}"
        ));
    }
    Ok(())
}

/// A response's answer to a request of `setup`, checked as a live response is (keys, finite
/// numbers, rotations to 1e-6); keys it does not know are ignored. Eye-to-hand the answer is
/// `{"base_from_cam", "flange_from_target"}`, eye-in-hand `{"flange_from_cam",
/// "base_from_target"}`, returned in the eye-to-hand form (`base_from_cam` holds
/// `flange_from_cam`, `flange_from_target` holds `base_from_target`). `Err` is a protocol fault.
pub fn response(value: &Value, setup: SetUp) -> Result<Response, String> {
    if let Some(message) = value.get("error") {
        return Ok(Response::Failed(
            message
                .as_str()
                .map_or_else(|| message.to_string(), str::to_string),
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
    // Eye-in-hand answers name their unknowns; the runner keeps them in the eye-to-hand form.
    let [camera, board] = setup.unknowns();
    Ok(Response::Solved(Box::new(Answer {
        transforms: HandEyeTransforms {
            base_from_cam: pose(camera)?,
            flange_from_target: pose(board)?,
        },
        rank_deficient: false,
        covariance: value.get("covariance").map(covariance).transpose()?,
    })))
}

/// Relative tolerance of a stated covariance's symmetry (of its largest entry).
const SYMMETRY_TOLERANCE: f64 = 1e-9;

/// A response's `"covariance"`: 12 rows of 12 finite numbers, symmetric to
/// [`SYMMETRY_TOLERANCE`] of its largest entry, with a non-negative diagonal; the order of
/// `handeye_solver::uncertainty::parameter_error` (the camera's rotation, radians, and
/// translation, metres, then the board's; docs/external.md). `Err` is a protocol fault.
fn covariance(value: &Value) -> Result<Mat12, String> {
    let rows = value
        .as_array()
        .filter(|r| r.len() == 12)
        .ok_or_else(|| format!("`covariance` is not 12 rows: {}", shown(&value.to_string())))?;
    let mut c = Mat12::zeros();
    for (i, row) in rows.iter().enumerate() {
        let row = row
            .as_array()
            .filter(|r| r.len() == 12)
            .ok_or_else(|| format!("`covariance` row {i} is not 12 numbers"))?;
        for (j, v) in row.iter().enumerate() {
            c[(i, j)] = v
                .as_f64()
                .filter(|x| x.is_finite())
                .ok_or_else(|| format!("`covariance`[{i}][{j}] is not a finite number: {v}"))?;
        }
    }
    let largest = c.amax();
    let asymmetry = (c - c.transpose()).amax();
    if asymmetry > SYMMETRY_TOLERANCE * largest {
        return Err(format!(
            "`covariance` is not symmetric (entries differ from their transposes by up to \
             {asymmetry:e}, its largest entry is {largest:e})"
        ));
    }
    if let Some(i) = (0..12).find(|&i| c[(i, i)] < 0.0) {
        return Err(format!(
            "`covariance`[{i}][{i}] is negative ({:e}): a variance is not",
            c[(i, i)]
        ));
    }
    Ok(c)
}

/// A response line read and checked ([`read_line`], then [`response`]); `Err` is a protocol
/// fault.
pub fn parse_response(line: &str, setup: SetUp) -> Result<Response, String> {
    response(&read_line(line)?, setup)
}

/// A 2x2 covariance as the protocol writes it (row-major).
fn rows(m: &Matrix2<f64>) -> [[f64; 2]; 2] {
    [[m[(0, 0)], m[(0, 1)]], [m[(1, 0)], m[(1, 1)]]]
}

/// A board point as the protocol writes it, and what its kind of data says to a method: how
/// many cameras saw it and each station's board pose as handeye's own pose methods get it.
pub trait RequestPoint {
    /// The cameras that see this kind of point: 2 (the pair) or 1.
    const CAMERAS: u32;

    /// Its index into the board's points.
    fn id(&self) -> usize;

    /// Its position in the left image, pixels.
    fn left_px(&self) -> [f64; 2];

    /// Its position in the right image, pixels; `None` with one camera.
    fn right_px(&self) -> Option<[f64; 2]>;

    /// The detector's covariance of its left and right positions (pixels squared), where it
    /// stated them (the right one `None` with one camera).
    fn covariances_px(&self) -> Option<(Matrix2<f64>, Option<Matrix2<f64>>)>;

    /// Each station's board pose as handeye's own pose methods get it from `data`, `None`
    /// where there is none.
    fn board_poses(data: &CalibrationData<Self>) -> Vec<Option<Pose>>
    where
        Self: Sized;
}

/// A point as the protocol writes it: `id`, `left_px`, `right_px` (two cameras), then the
/// covariances `left_cov_px` and `right_cov_px` where the detector stated them.
fn point_json<P: RequestPoint>(point: &P) -> Value {
    let mut json = serde_json::Map::new();
    json.insert("id".into(), json!(point.id()));
    json.insert("left_px".into(), json!(point.left_px()));
    if let Some(right) = point.right_px() {
        json.insert("right_px".into(), json!(right));
    }
    if let Some((left, right)) = point.covariances_px() {
        json.insert("left_cov_px".into(), json!(rows(&left)));
        if let Some(right) = right {
            json.insert("right_cov_px".into(), json!(rows(&right)));
        }
    }
    Value::Object(json)
}

/// Both images of the pair; board poses fitted to the triangulated points, `None` for every
/// station where a station has none.
impl RequestPoint for ObservedPoint {
    const CAMERAS: u32 = 2;

    fn id(&self) -> usize {
        self.id
    }

    fn left_px(&self) -> [f64; 2] {
        [self.pixel.left.x, self.pixel.left.y]
    }

    fn right_px(&self) -> Option<[f64; 2]> {
        Some([self.pixel.right.x, self.pixel.right.y])
    }

    fn covariances_px(&self) -> Option<(Matrix2<f64>, Option<Matrix2<f64>>)> {
        self.pixel_covariance.map(|c| (c.left, Some(c.right)))
    }

    fn board_poses(data: &CalibrationData) -> Vec<Option<Pose>> {
        match data.pose_pairs() {
            Ok(pairs) if pairs.len() == data.stations.len() => {
                pairs.into_iter().map(|p| Some(p.cam_from_target)).collect()
            }
            _ => vec![None; data.stations.len()],
        }
    }
}

/// One camera (`[rig] cameras = 1`): `left_px` (and `left_cov_px`) alone; each station's PnP
/// board pose from its view, `None` where the view gives none.
impl RequestPoint for MonoPoint {
    const CAMERAS: u32 = 1;

    fn id(&self) -> usize {
        self.id
    }

    fn left_px(&self) -> [f64; 2] {
        [self.pixel.x, self.pixel.y]
    }

    fn right_px(&self) -> Option<[f64; 2]> {
        None
    }

    fn covariances_px(&self) -> Option<(Matrix2<f64>, Option<Matrix2<f64>>)> {
        self.covariance.map(|c| (c, None))
    }

    fn board_poses(data: &MonoCalibrationData) -> Vec<Option<Pose>> {
        (0..data.stations.len())
            .map(|i| data.station_board_pose(i).ok().map(|p| p.cam_from_target))
            .collect()
    }
}

/// The first `cameras` cameras of `rig` in OpenCV's form: each one's `name`, `camera_matrix`
/// (3x3 rows), `distortion_model` (ROS's name; `none` for an ideal pinhole),
/// `distortion_coefficients` (OpenCV's order), `width` and `height` (pixels), and the right
/// camera's `right_from_left` (4x4 rows, metres: the left camera frame in the right one's).
fn cameras_json(rig: &Rig, cameras: u32) -> Value {
    let mut list = vec![json!(rig.left.opencv_form("left"))];
    if let (2, Some(right)) = (cameras, &rig.right) {
        let mut json = json!(right.camera.opencv_form("right"));
        json["right_from_left"] = json!(pose_rows(&right.right_from_left));
        list.push(json);
    }
    Value::Array(list)
}

/// Each station's board pose as handeye's own pose methods get it from `data` (of the pair
/// or of one camera: [`RequestPoint::board_poses`]).
pub fn board_poses<P: RequestPoint>(data: &CalibrationData<P>) -> Vec<Option<Pose>> {
    P::board_poses(data)
}

/// One station of a request: the robot's reported pose (`T_base_flange`), the board pose
/// handeye's own pose methods get (`T_cam_target`; `None` where there is none), the image
/// points and the reported pose's covariance (flange frame, rotation then translation).
pub struct RequestStation<'a, P> {
    /// The flange pose the robot reported.
    pub base_from_flange: &'a Pose,
    /// The board pose from this station's view, where it has one.
    pub cam_from_target: Option<Pose>,
    /// The points the cameras saw.
    pub points: &'a [P],
    /// The robot pose's covariance, where the scenario states one.
    pub pose_covariance: Option<&'a Matrix6<f64>>,
}

impl<P: RequestPoint> RequestStation<'_, P> {
    fn json(&self) -> Value {
        let mut station = json!({
            "base_from_flange": pose_rows(self.base_from_flange),
            "cam_from_target": self.cam_from_target.as_ref().map(pose_rows),
            "points": self.points.iter().map(point_json).collect::<Vec<_>>(),
        });
        if let Some(c) = self.pose_covariance {
            let rows: [[f64; 6]; 6] = std::array::from_fn(|r| std::array::from_fn(|k| c[(r, k)]));
            station["pose_covariance"] = json!(rows);
        }
        station
    }
}

/// One trial's request of protocol version 1 for one method, typed: its stations, and the
/// rest of it as JSON around them. [`TrialRequest::to_json`] is what goes down the pipe to an
/// external program; an in-process method (the Python package's) reads the same parts.
pub struct TrialRequest<'a, P> {
    /// `protocol`, `method`, `trial`, `rig` (a rectified pair's parameters), `cameras` and
    /// `board`: the keys before the stations, in their order.
    pub head: serde_json::Map<String, Value>,
    /// The stations.
    pub stations: Vec<RequestStation<'a, P>>,
    /// `setup` (eye-in-hand only) and `seed_roles` (the seed protocol's stations only): the
    /// keys after them.
    pub tail: serde_json::Map<String, Value>,
}

impl<'a, P: RequestPoint> TrialRequest<'a, P> {
    /// The request of trial `trial` for `method` on `data` (the station set it asked for; the
    /// seed roles with the seed protocol), in `setup` (said as `"setup"` eye-in-hand;
    /// eye-to-hand requests are as before the key existed). From one camera's data (`[rig]
    /// cameras = 1`) the rig says `"cameras": 1`, each point has `left_px` (and `left_cov_px`)
    /// alone, and each station's `cam_from_target` is its PnP board pose from the view (`null`
    /// where the view gives none). Every request lists the cameras that see in OpenCV's form
    /// (`cameras`); a rectified pair's requests also describe it by its parameters (`rig`), as
    /// before that list existed.
    pub fn new(
        (method, trial): (&str, usize),
        (data, setup): (&'a CalibrationData<P>, SetUp),
        station_set: StationSet,
        seed_roles: Option<&SeedProtocol>,
    ) -> Self {
        let stations = data
            .stations
            .iter()
            .zip(board_poses(data))
            .map(|(s, cam_from_target)| RequestStation {
                base_from_flange: &s.base_from_flange,
                cam_from_target,
                points: &s.points,
                pose_covariance: s.pose_covariance.as_ref(),
            })
            .collect();
        let mut head = serde_json::Map::new();
        head.insert("protocol".into(), json!(PROTOCOL));
        head.insert("method".into(), json!(method));
        head.insert("trial".into(), json!(trial));
        if let Some(rig) = data.rig.rectified() {
            let mut parameters = json!({
                "focal_px": rig.focal_px,
                "left_cx_px": rig.left_cx_px,
                "right_cx_px": rig.right_cx_px,
                "cy_px": rig.cy_px,
                "baseline_m": rig.baseline_m,
                "width_px": rig.width_px,
                "height_px": rig.height_px,
            });
            if P::CAMERAS != 2 {
                parameters["cameras"] = json!(P::CAMERAS);
            }
            head.insert("rig".into(), parameters);
        }
        head.insert("cameras".into(), cameras_json(&data.rig, P::CAMERAS));
        head.insert(
            "board".into(),
            json!({
                "points_m": data.board.points.iter().map(|p| [p.x, p.y, p.z]).collect::<Vec<_>>(),
            }),
        );
        let mut tail = serde_json::Map::new();
        if setup != SetUp::EyeToHand {
            tail.insert("setup".into(), json!(setup.name()));
        }
        if let (StationSet::Seed, Some(roles)) = (station_set, seed_roles) {
            tail.insert(
                "seed_roles".into(),
                json!({
                    "home": roles.home,
                    "translations": roles.translations,
                    "rotations": roles.rotations,
                }),
            );
        }
        Self {
            head,
            stations,
            tail,
        }
    }

    /// The request as JSON, as it goes down the pipe.
    pub fn to_json(&self) -> Value {
        let mut request = self.head.clone();
        request.insert(
            "stations".into(),
            Value::Array(self.stations.iter().map(RequestStation::json).collect()),
        );
        request.extend(self.tail.clone());
        Value::Object(request)
    }
}

/// The request of trial `trial` for `method` on `data` as JSON ([`TrialRequest::new`], then
/// [`TrialRequest::to_json`]).
pub fn request<P: RequestPoint>(
    method: &str,
    trial: usize,
    (data, setup): (&CalibrationData<P>, SetUp),
    stations: StationSet,
    seed_roles: Option<&SeedProtocol>,
) -> Value {
    TrialRequest::new((method, trial), (data, setup), stations, seed_roles).to_json()
}

#[cfg(test)]
mod tests {
    use handeye_solver::camera::{Camera, Lens};
    use handeye_solver::reference::ReferenceSetup;
    use nalgebra::{Translation3, UnitQuaternion};

    use super::*;

    fn cameras_of(request: &Value) -> Vec<(String, Camera, Option<Pose>)> {
        request["cameras"]
            .as_array()
            .unwrap()
            .iter()
            .map(|c| {
                let k: Vec<Vec<f64>> = serde_json::from_value(c["camera_matrix"].clone()).unwrap();
                let coefficients: Vec<f64> =
                    serde_json::from_value(c["distortion_coefficients"].clone()).unwrap();
                let camera = Camera {
                    intrinsics: handeye_solver::camera::Intrinsics {
                        fx_px: k[0][0],
                        fy_px: k[1][1],
                        cx_px: k[0][2],
                        cy_px: k[1][2],
                        width_px: c["width"].as_u64().unwrap() as u32,
                        height_px: c["height"].as_u64().unwrap() as u32,
                    },
                    lens: Lens::from_coefficients(
                        c["distortion_model"].as_str().unwrap(),
                        &coefficients,
                    )
                    .unwrap(),
                };
                let pose = c.get("right_from_left").map(|m| {
                    let rows: [[f64; 4]; 4] = serde_json::from_value(m.clone()).unwrap();
                    pose_from_matrix(
                        &Matrix4::from_fn(|r, k| rows[r][k]),
                        1e-12,
                        "right_from_left",
                    )
                    .unwrap()
                });
                (c["name"].as_str().unwrap().to_owned(), camera, pose)
            })
            .collect()
    }

    #[test]
    fn every_request_lists_its_cameras_as_opencv_takes_them() {
        let setup = ReferenceSetup::seed_protocol();
        let mut data = setup.observe_exact().unwrap();
        let rectified = request("m", 0, (&data, SetUp::EyeToHand), StationSet::Spread, None);
        assert_eq!(rectified["rig"]["baseline_m"], json!(0.15));
        let listed = cameras_of(&rectified);
        assert_eq!(listed.len(), 2);
        assert_eq!(listed[0].1, setup.rig.left_camera());
        assert_eq!(listed[1].1, setup.rig.right_camera());
        assert_eq!(listed[1].2.unwrap().translation.vector.x, -0.15);

        // A verged pair with lenses: no rectified block, every parameter in the list.
        let right = data.rig.right.as_mut().unwrap();
        right.right_from_left = Pose::from_parts(
            Translation3::new(-0.15, 0.002, 0.01),
            UnitQuaternion::from_euler_angles(0.0, 0.17, 0.0),
        );
        right.camera.lens =
            Lens::from_coefficients("equidistant", &[0.1, -0.02, 0.003, 0.0]).unwrap();
        data.rig.left.lens = Lens::from_coefficients(
            "rational_polynomial",
            &[-0.3, 0.1, 1e-4, 2e-4, 0.0, 0.1, 0.0, 0.0],
        )
        .unwrap();
        let general = request("m", 0, (&data, SetUp::EyeToHand), StationSet::Spread, None);
        assert!(general.get("rig").is_none());
        let listed = cameras_of(&general);
        assert_eq!(listed[0], ("left".into(), data.rig.left, None));
        let right = data.rig.right.unwrap();
        assert_eq!((listed[1].0.as_str(), listed[1].1), ("right", right.camera));
        let pose = listed[1].2.unwrap();
        assert!((pose.to_homogeneous() - right.right_from_left.to_homogeneous()).norm() < 1e-15);

        // One camera: the left one alone.
        let left = MonoCalibrationData::left_view_of(&data);
        let one = request("m", 0, (&left, SetUp::EyeToHand), StationSet::Spread, None);
        assert_eq!(cameras_of(&one).len(), 1);
    }
}

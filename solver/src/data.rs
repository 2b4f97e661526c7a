//! What a calibration is computed from: robot poses, stereo observations of the board, the board
//! model, and (for the seed methods) which station plays which role in the protocol.

use nalgebra::{Point3, Vector3};

use crate::camera::Projection;
use crate::geometry::{kabsch_pose, validate_pose};
use crate::rig::CameraPair;
use crate::{HandEyeError, Pose, Result, Rig, StereoPixel, StereoPixelCovariance};

/// The calibration board: its feature points in the target frame (metres, on the plane z = 0),
/// indexed by point id.
#[derive(Debug, Clone, PartialEq)]
pub struct Board {
    /// Feature point `id` is `points[id]`, in the target frame, metres.
    pub points: Vec<Point3<f64>>,
}

impl Board {
    /// A planar grid of `cols x rows` points at `pitch_m` spacing, centred on the target origin.
    /// Point `id = row * cols + col` sits at `((col - (cols-1)/2) pitch, (row - (rows-1)/2) pitch, 0)`.
    pub fn grid(cols: usize, rows: usize, pitch_m: f64) -> Self {
        let cx = (cols as f64 - 1.0) / 2.0;
        let cy = (rows as f64 - 1.0) / 2.0;
        let points = (0..rows)
            .flat_map(|r| {
                (0..cols).map(move |c| {
                    Point3::new((c as f64 - cx) * pitch_m, (r as f64 - cy) * pitch_m, 0.0)
                })
            })
            .collect();
        Self { points }
    }

    /// The seed reference board: 11 x 8 points at 30 mm pitch.
    pub fn reference() -> Self {
        Self::grid(11, 8, 0.030)
    }
}

/// One board point seen in both images.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ObservedPoint {
    /// Index into [`Board::points`].
    pub id: usize,
    /// Its image positions, pixels.
    pub pixel: StereoPixel,
    /// The detector's covariances of `pixel` where an image detector measured it; `None` for
    /// observations without one (the analytic observer, pose files).
    pub pixel_covariance: Option<StereoPixelCovariance>,
}

/// A board point as a camera set-up saw it: [`ObservedPoint`] (both cameras of the pair) or
/// [`crate::monocular::MonoPoint`] (one camera).
pub trait BoardPoint {
    /// Its index into [`Board::points`].
    fn id(&self) -> usize;
}

/// What one board point's observation is to the methods: the projection of the rig that
/// predicts it (`K` pixel coordinates), and what a station's points give the closed forms.
/// [`ObservedPoint`] (the pair: triangulated, the board fitted by Kabsch) and
/// [`crate::monocular::MonoPoint`] (the left camera: the board's pose by PnP) implement it, so
/// [`crate::calibrate`], [`crate::ml_refine`] and the figures take `CalibrationData` of either.
pub trait View<const K: usize>: BoardPoint + Clone + Sized {
    /// The projection that predicts this observation.
    type Projection: Projection<K, Point = Self>;

    /// The projection of `rig` that sees this kind of observation. Fails for a rig without
    /// the cameras it needs (observations by both cameras of a one-camera rig).
    fn projection(rig: &Rig) -> Result<Self::Projection>;

    /// Each station's board points in the (left) camera frame, sorted by id: what the seed
    /// methods take.
    fn point_stations(data: &CalibrationData<Self>) -> Result<Vec<PointStation>>;

    /// Each station's robot pose with its board pose in the camera: what the pose methods take.
    fn pose_pairs(data: &CalibrationData<Self>) -> Result<Vec<PosePair>>;

    /// The exact observation of board point `id` at `p_cam` (the (left) camera frame, in front
    /// of it): its exact pixels, `None` where they fall outside the images.
    fn exact_point(
        projection: &Self::Projection,
        id: usize,
        p_cam: &Point3<f64>,
    ) -> Result<Option<Self>>;
}

impl View<4> for ObservedPoint {
    type Projection = CameraPair;

    fn projection(rig: &Rig) -> Result<CameraPair> {
        rig.camera_pair()
    }

    fn point_stations(data: &CalibrationData) -> Result<Vec<PointStation>> {
        data.point_stations()
    }

    fn pose_pairs(data: &CalibrationData) -> Result<Vec<PosePair>> {
        data.pose_pairs()
    }

    fn exact_point(pair: &CameraPair, id: usize, p_cam: &Point3<f64>) -> Result<Option<Self>> {
        if !pair.in_front(p_cam) {
            return Ok(None);
        }
        let pixel = pair.project(p_cam)?;
        Ok(pair.sees(&pixel).then_some(ObservedPoint {
            id,
            pixel,
            pixel_covariance: None,
        }))
    }
}

impl BoardPoint for ObservedPoint {
    fn id(&self) -> usize {
        self.id
    }
}

/// One station: the flange pose the robot reports and the board points the rig saw there
/// (`P`: [`ObservedPoint`] for the pair, [`crate::monocular::MonoPoint`] for one camera).
#[derive(Debug, Clone, PartialEq)]
pub struct Station<P> {
    /// Flange pose reported by the robot controller, in the base frame.
    pub base_from_flange: Pose,
    /// Board points identified in the images.
    pub points: Vec<P>,
    /// Covariance of `base_from_flange` where it is known, as a right perturbation in the
    /// flange frame (rotation, radians, then translation, metres): encoder noise through the
    /// arm's Jacobian, `J S_q J^T`. [`crate::ml_refine`] whitens the station by it in place of
    /// [`crate::RefineOptions::robot_pose_sigma`]; `None`: that option's (or an exact robot).
    pub pose_covariance: Option<nalgebra::Matrix6<f64>>,
}

/// A station of the stereo pair: the board points both cameras saw.
pub type StationObservation = Station<ObservedPoint>;

/// One station after triangulation: board points in the left camera frame.
#[derive(Debug, Clone, PartialEq)]
pub struct PointStation {
    /// Flange pose reported by the robot, in the base frame.
    pub base_from_flange: Pose,
    /// `(id, point in the left camera frame, metres)`, sorted by id.
    pub points: Vec<(usize, Point3<f64>)>,
}

/// A robot pose and the board pose measured at the same station: the input of every AX=XB and
/// AX=YB method.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PosePair {
    /// Flange pose in the base frame (`T_base_ee`).
    pub base_from_flange: Pose,
    /// Board pose in the left camera frame (`T_cam_target`).
    pub cam_from_target: Pose,
}

/// Roles of the stations in the seed protocol (indices into the station list).
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct SeedProtocol {
    /// The reference station (the seed's index 0).
    pub home: usize,
    /// Stations reached from home by a pure translation of the flange.
    pub translations: Vec<usize>,
    /// Stations reached from home by a rotation of the flange about its own origin.
    pub rotations: Vec<usize>,
}

impl SeedProtocol {
    /// Classifies stations against `home` by their reported flange poses: a station whose
    /// orientation equals home's within `angle_tol_rad` is a translation, one whose flange
    /// origin equals home's within `position_tol_m` is a rotation; others get no seed role.
    pub fn classify(
        robot: &[Pose],
        home: usize,
        angle_tol_rad: f64,
        position_tol_m: f64,
    ) -> Result<Self> {
        let Some(h) = robot.get(home) else {
            return Err(HandEyeError::TooFewStations {
                what: "stations",
                got: robot.len(),
                need: home + 1,
            });
        };
        let mut protocol = Self {
            home,
            ..Self::default()
        };
        for (i, p) in robot.iter().enumerate() {
            if i == home {
                continue;
            }
            let angle = h.rotation.angle_to(&p.rotation);
            let shift = (p.translation.vector - h.translation.vector).norm();
            if angle <= angle_tol_rad && shift > position_tol_m {
                protocol.translations.push(i);
            } else if shift <= position_tol_m && angle > angle_tol_rad {
                protocol.rotations.push(i);
            }
        }
        Ok(protocol)
    }
}

/// Everything the image-based methods consume: the rig, the board, the stations and optionally
/// the seed protocol roles. `P` is what one board point's observation is: both cameras of the
/// pair ([`ObservedPoint`], the default) or one camera ([`crate::monocular::MonoPoint`],
/// [`crate::monocular::MonoCalibrationData`]).
#[derive(Debug, Clone, PartialEq)]
pub struct CalibrationData<P = ObservedPoint> {
    /// The cameras: a pair for [`ObservedPoint`]s; for one camera's points the rig's left (or
    /// only) camera is the one.
    pub rig: Rig,
    /// The board model.
    pub board: Board,
    /// The stations, in the order they were visited.
    pub stations: Vec<Station<P>>,
    /// Roles for the seed methods; `None` lets them classify the stations themselves
    /// (home = station 0, tolerances 1e-6 rad and 1e-6 m).
    pub protocol: Option<SeedProtocol>,
}

impl<P: BoardPoint> CalibrationData<P> {
    /// Checks the rig, every robot pose and every observation's id (on the board).
    pub fn validate(&self) -> Result<()> {
        self.rig.validate()?;
        for (i, s) in self.stations.iter().enumerate() {
            validate_station(
                i,
                &s.base_from_flange,
                s.points.iter().map(BoardPoint::id),
                &self.board,
            )?;
        }
        Ok(())
    }

    /// The seed protocol roles: the given ones, or a classification of the robot poses.
    pub fn seed_protocol(&self) -> Result<SeedProtocol> {
        seed_roles(
            self.protocol.as_ref(),
            self.stations.iter().map(|s| s.base_from_flange),
        )
    }
}

impl CalibrationData {
    /// Triangulates every observed point of every station ([`CameraPair::triangulate`]: eq. (1)
    /// for a rectified pair).
    pub fn point_stations(&self) -> Result<Vec<PointStation>> {
        self.validate()?;
        let pair = self.rig.camera_pair()?;
        self.stations
            .iter()
            .map(|s| {
                let mut points = s
                    .points
                    .iter()
                    .map(|p| Ok((p.id, pair.triangulate(&p.pixel)?)))
                    .collect::<Result<Vec<_>>>()?;
                points.sort_by_key(|(id, _)| *id);
                Ok(PointStation {
                    base_from_flange: s.base_from_flange,
                    points,
                })
            })
            .collect()
    }

    /// The robot pose and the board pose in the camera for every station, the board pose fitted
    /// to the triangulated points by Kabsch.
    pub fn pose_pairs(&self) -> Result<Vec<PosePair>> {
        self.point_stations()?
            .iter()
            .enumerate()
            .map(|(i, s)| {
                Ok(PosePair {
                    base_from_flange: s.base_from_flange,
                    cam_from_target: fit_board_pose(&self.board, s, i)?,
                })
            })
            .collect()
    }
}

/// Checks station `i`: its robot pose, and that every point id is on `board`.
fn validate_station(
    i: usize,
    base_from_flange: &Pose,
    mut ids: impl Iterator<Item = usize>,
    board: &Board,
) -> Result<()> {
    validate_pose(base_from_flange, &format_args!("robot pose of station {i}"))?;
    match ids.find(|id| *id >= board.points.len()) {
        Some(id) => Err(HandEyeError::Protocol {
            station: i,
            reason: format!(
                "point id {id} is not on the board ({} points)",
                board.points.len()
            ),
        }),
        None => Ok(()),
    }
}

/// The seed protocol roles: `given`, or a classification of the reported flange poses `robot`
/// (home = station 0, tolerances 1e-6 rad and 1e-6 m).
fn seed_roles(
    given: Option<&SeedProtocol>,
    robot: impl Iterator<Item = Pose>,
) -> Result<SeedProtocol> {
    match given {
        Some(p) => Ok(p.clone()),
        None => SeedProtocol::classify(&robot.collect::<Vec<_>>(), 0, 1e-6, 1e-6),
    }
}

/// Fits the board model to one station's triangulated points (Kabsch with the determinant fix):
/// the board pose in the left camera frame.
pub fn fit_board_pose(board: &Board, station: &PointStation, index: usize) -> Result<Pose> {
    let model: Vec<Point3<f64>> = station
        .points
        .iter()
        .map(|(id, _)| board.points[*id])
        .collect();
    let measured: Vec<Point3<f64>> = station.points.iter().map(|(_, p)| *p).collect();
    kabsch_pose(
        &model,
        &measured,
        &format!("board points of station {index}"),
    )
}

/// Exact observations of the board at each flange pose, as `P` sees it (both cameras of the
/// pair or the left one): every board point in front of the camera, on the face of the board
/// turned towards it (the target's +z axis) and inside the images, at its exact pixels. The
/// reported robot poses equal the true ones.
pub fn exact_observations<const K: usize, P: View<K>>(
    rig: &Rig,
    board: &Board,
    base_from_flange: &[Pose],
    base_from_cam: &Pose,
    flange_from_target: &Pose,
) -> Result<Vec<Station<P>>> {
    let cam_from_base = base_from_cam.inverse();
    let projection = P::projection(rig)?;
    base_from_flange
        .iter()
        .map(|a| {
            let cam_from_target = cam_from_base * a * flange_from_target;
            let normal = cam_from_target.rotation * Vector3::z();
            let mut points = Vec::with_capacity(board.points.len());
            for (id, b) in board.points.iter().enumerate() {
                let p = cam_from_target * b;
                if p.z <= 0.0 || normal.dot(&p.coords) >= 0.0 {
                    continue;
                }
                points.extend(P::exact_point(&projection, id, &p)?);
            }
            Ok(Station {
                base_from_flange: *a,
                points,
                pose_covariance: None,
            })
        })
        .collect()
}

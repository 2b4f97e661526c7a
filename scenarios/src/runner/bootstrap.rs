//! The parametric bootstrap covariance of a method that states none (`[evaluation] bootstrap =
//! N`): N data sets drawn around the method's own answer from the analytic model of its
//! calibration set (the same stations, board points and reported robot poses; pixel noise at
//! the run's sigma on every coordinate, each reported pose moved by its station's pose
//! covariance), each solved by the method; the mean squared error matrix of their answers about
//! its answer, in `handeye_solver::ml_refine`'s parameters, is the method's covariance (their
//! spread and their bias together). Rendered runs draw from
//! the same analytic model at the noise table's sigma.

use handeye_solver::monocular::{MonoCalibrationData, MonoPoint};
use handeye_solver::uncertainty::parameter_error;
use handeye_solver::{
    CalibrationData, HandEyeTransforms, Mat12, ObservedPoint, Pose, SetUp, StereoPixel,
};
use nalgebra::{
    Matrix6, Point2, SVector, SymmetricEigen, Translation3, UnitQuaternion, Vector2, Vector3,
};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

use super::set_data::SetData;

/// The fewest draws a bootstrap covariance is made of (fewer give a covariance too noisy for its
/// regions to mean their probability).
pub const MIN_BOOTSTRAP_DRAWS: usize = 20;

/// The random stream of the bootstrap of method `method` in trial `trial` of a run seeded
/// `seed`: apart from every other stream and method, so adding a method or a draw elsewhere
/// moves none of its draws.
pub(super) fn bootstrap_stream(seed: u64, trial: usize, method: &str) -> ChaCha8Rng {
    // FNV-1a of the name: a fixed hash, the same on every platform and build.
    let hash = method.bytes().fold(0xcbf2_9ce4_8422_2325_u64, |h, b| {
        (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3)
    });
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ hash);
    rng.set_stream(trial as u64);
    rng
}

/// A zero-mean Gaussian draw with covariance `c` (6 x 6, positive semi-definite: a joint
/// without noise leaves a zero direction).
fn gaussian6(c: &Matrix6<f64>, rng: &mut ChaCha8Rng) -> SVector<f64, 6> {
    let eig = SymmetricEigen::new(*c);
    let z = SVector::<f64, 6>::from_fn(|_, _| StandardNormal.sample(rng));
    let scaled = SVector::<f64, 6>::from_fn(|k, _| eig.eigenvalues[k].max(0.0).sqrt() * z[k]);
    eig.eigenvectors * scaled
}

/// `base_from_flange` moved by a draw of its right-perturbation covariance.
fn moved(base_from_flange: &Pose, covariance: Option<&Matrix6<f64>>, rng: &mut ChaCha8Rng) -> Pose {
    let Some(c) = covariance else {
        return *base_from_flange;
    };
    let d = gaussian6(c, rng);
    base_from_flange
        * Pose::from_parts(
            Translation3::new(d[3], d[4], d[5]),
            UnitQuaternion::from_scaled_axis(Vector3::new(d[0], d[1], d[2])),
        )
}

/// Where the board stands in the camera at a station whose reported pose is `base_from_flange`,
/// if `about` (in `setup`'s eye-to-hand form) were the truth.
fn cam_from_target(about: &HandEyeTransforms, base_from_flange: &Pose, setup: SetUp) -> Pose {
    let robot = match setup {
        SetUp::EyeToHand => *base_from_flange,
        SetUp::EyeInHand => base_from_flange.inverse(),
    };
    about.base_from_cam.inverse() * robot * about.flange_from_target
}

impl SetData {
    /// A data set drawn around `about` (see the module docs), the same stations and points as
    /// this one; `None` where a point falls behind the camera.
    pub(super) fn resampled(
        &self,
        about: &HandEyeTransforms,
        setup: SetUp,
        sigma_px: f64,
        rng: &mut ChaCha8Rng,
    ) -> Option<Self> {
        let noise = |rng: &mut ChaCha8Rng| -> f64 {
            let z: f64 = StandardNormal.sample(rng);
            sigma_px * z
        };
        match self {
            Self::Pair(data) => {
                let pair = data.rig.camera_pair().ok()?;
                let mut out: CalibrationData = data.clone();
                for station in &mut out.stations {
                    let seen = cam_from_target(about, &station.base_from_flange, setup);
                    for p in &mut station.points {
                        let exact = pair.project(&(seen * data.board.points[p.id])).ok()?;
                        *p = ObservedPoint {
                            id: p.id,
                            pixel: StereoPixel {
                                left: exact.left + Vector2::new(noise(rng), noise(rng)),
                                right: exact.right + Vector2::new(noise(rng), noise(rng)),
                            },
                            pixel_covariance: None,
                        };
                    }
                    station.base_from_flange = moved(
                        &station.base_from_flange,
                        station.pose_covariance.as_ref(),
                        rng,
                    );
                }
                Some(Self::Pair(out))
            }
            Self::Left(mono) => {
                let mut out: MonoCalibrationData = mono.clone();
                for station in &mut out.stations {
                    let seen = cam_from_target(about, &station.base_from_flange, setup);
                    for p in &mut station.points {
                        let left = mono
                            .rig
                            .left
                            .project(&(seen * mono.board.points[p.id]))
                            .ok()?;
                        *p = MonoPoint {
                            id: p.id,
                            pixel: Point2::new(left.x + noise(rng), left.y + noise(rng)),
                            covariance: p
                                .covariance
                                .map(|_| nalgebra::Matrix2::identity() * (sigma_px * sigma_px)),
                        };
                    }
                    station.base_from_flange = moved(
                        &station.base_from_flange,
                        station.pose_covariance.as_ref(),
                        rng,
                    );
                }
                Some(Self::Left(out))
            }
        }
    }
}

/// The mean squared error matrix of `answers` about `about` (the answer they were drawn
/// around), in `handeye_solver::ml_refine`'s parameters: their covariance plus the square of
/// their mean offset, so that a method whose answers are biased (the mean of its answers on
/// data drawn around its answer is off that answer) states that bias too; `None` with fewer
/// than [`MIN_BOOTSTRAP_DRAWS`].
pub(super) fn mean_squared_error(
    answers: &[HandEyeTransforms],
    about: &HandEyeTransforms,
) -> Option<Mat12> {
    if answers.len() < MIN_BOOTSTRAP_DRAWS {
        return None;
    }
    let sum = answers.iter().fold(Mat12::zeros(), |c, a| {
        let e: SVector<f64, 12> = parameter_error(a, about);
        c + e * e.transpose()
    });
    Some(sum / answers.len() as f64)
}

//! One seeded trial (stations drawn and observed, every method on its fair protocol, every
//! metric) and the run over all trials, streamed in trial order.

use std::time::Instant;

use handeye_sim::arm::protocol::{self, Stations};
use handeye_sim::arm::{Arm, Joints};
use handeye_sim::noise::robot::{JointErrorModel, RobotStation};
use handeye_sim::physics::settling::settle_station;
use handeye_sim::render::{LinkBox, Views, arm_links};
use handeye_solver::diagnose::suspect_answer;
use handeye_solver::monocular::{MonoCalibrationData, MonoStation};
use handeye_solver::quality;
use handeye_solver::uncertainty::{block_nees, parameter_error};
use handeye_solver::{Board, ObservedPoint, Pose, PosePair, SeedProtocol, StationObservation};
use handeye_solver::{CalibrationData, HandEyeTransforms, SolveOptions};
use handeye_solver::{Mat12, Observability, SetUp, SolutionSigma, bound_from_information};
use nalgebra::{Translation3, Unit, UnitQuaternion, Vector3};
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use rayon::prelude::*;

use crate::calibrator::{Answer, MethodKind, StationSet, TrialData};
use crate::metric::Metric;
use crate::observer::{self, ObserveError, RendererPool, Seen, SeenPoints, View};
use crate::scenario::{MethodId, MethodRun, Observer};
use crate::sources::dynamics;

use super::observed::{self, Observed};
use super::outliers;
use super::planning;
use super::positioning::{positioning, table};
use super::set_data::SetData;
use super::stages;
use super::streams::{Stream, stream};
use super::summary::KeptValues;
use super::*;

/// A calibration set as the methods get it.
pub(super) struct CalibrationSet {
    /// The seen stations.
    data: SetData,
    /// Their pose pairs (each robot pose with the board pose the cameras saw) in the set-up's
    /// eye-to-hand form: what station rejection, the answer check and the quality figures fit.
    pairs: handeye_solver::Result<Vec<PosePair>>,
    /// Which of them (indices into the stations) carry a planted gross error.
    planted: Vec<usize>,
    /// How well they determine the calibration.
    geometry: Option<SetGeometry>,
}

/// What a trial's methods are scored against: its test stations, the board model the
/// positioning test measures with, and its true transforms.
pub(super) struct TestStations<'a> {
    /// The trial's true `base_from_cam` and `flange_from_target`.
    truth: &'a HandEyeTransforms,
    /// At the calibration orientation.
    fixed: &'a [Observed],
    /// At varied orientations.
    varied: &'a [Observed],
    /// The board model.
    board: &'a Board,
}

/// What a trial's stations are observed in: the rig as built, the real arm, the joint-error
/// model and the true transforms (the set-up's, varied per trial by `[rig]`/`[board]` sigmas).
struct TrialCell<'a> {
    /// The trial's index.
    trial: usize,
    /// The rig as built in this trial.
    rig: &'a TrueRig,
    /// The arm's dynamics, the payload where this trial's board mount puts it.
    dynamics: Option<&'a Dynamics>,
    real: &'a Arm,
    model: &'a JointErrorModel,
    truth: &'a HandEyeTransforms,
    /// The fixed boxes the rig sees (where this trial's workcell puts them).
    solids: &'a [SolidBox],
}

/// The mean distance of the true flange position from the reported one over `sets`,
/// millimetres (with dynamics alone: the sag); `None` without stations.
fn mean_flange_error_mm(sets: &[&[Observed]]) -> Option<f64> {
    let errors: Vec<f64> = sets
        .iter()
        .flat_map(|s| s.iter())
        .map(|o| {
            let (truth, reported) = (
                o.robot.true_base_from_flange.translation.vector,
                o.robot.reported_base_from_flange.translation.vector,
            );
            (truth - reported).norm() * 1e3
        })
        .collect();
    (!errors.is_empty()).then(|| errors.iter().sum::<f64>() / errors.len() as f64)
}

/// How the board poses the methods get from `set`'s one-camera views fared against the truth:
/// `observed` are the stations `set` was made from (those seen, in order, are its stations),
/// `truth` the trial's true transforms (in `setup`'s eye-to-hand form).
fn board_pose_counts(
    setup: SetUp,
    set: &CalibrationSet,
    observed: &[Observed],
    truth: &HandEyeTransforms,
) -> BoardPoseCounts {
    let SetData::Left(mono) = &set.data else {
        return BoardPoseCounts::default();
    };
    let seen = observed.iter().filter(|o| o.seen.is_ok());
    let mut counts = BoardPoseCounts::default();
    for (i, o) in seen.enumerate().take(mono.stations.len()) {
        let Ok(pose) = mono.station_board_pose(i) else {
            continue;
        };
        let (_, true_cam_from_target) =
            camera_and_board(setup, truth, &o.robot.true_base_from_flange);
        counts.stations += 1;
        counts.flipped += usize::from(pose.flipped(&true_cam_from_target));
        counts.ambiguous += usize::from(pose.ambiguous());
    }
    counts
}

/// How well a calibration set's reported flange motions (every pair of its stations' `poses`
/// in the set-up's eye-to-hand form, as the AX=XB methods form them) determine the
/// calibration; `None` for fewer than two stations.
fn geometry(poses: &[Pose]) -> Option<SetGeometry> {
    let inverses: Vec<_> = poses.iter().map(|p| p.inverse()).collect();
    let rotations = (0..poses.len())
        .flat_map(|i| (i + 1..poses.len()).map(move |j| (i, j)))
        .map(|(i, j)| (poses[j] * inverses[i]).rotation)
        .collect::<Vec<_>>();
    (!rotations.is_empty()).then(|| {
        let o = Observability::of_flange_rotations(
            rotations,
            SolveOptions::default().min_rotation_deg.to_radians(),
        );
        SetGeometry {
            rotation_axis_spread_deg: o.rotation_axis_spread_deg,
            translation_condition: o.translation_condition,
        }
    })
}

impl Experiment {
    fn observe(
        &self,
        renderers: &RendererPool,
        cell: &TrialCell<'_>,
        joints: &[Joints],
        robot_rng: &mut ChaCha8Rng,
        image_rng: &mut ChaCha8Rng,
    ) -> Vec<Observed> {
        let (real, model) = (cell.real, cell.model);
        // What the robot did at each station (robot stream, in station order); with dynamics
        // the real joints settle under gravity from where the joint errors put them.
        let robots: Vec<(RobotStation, Result<Vec<LinkBox>, String>)> = joints
            .iter()
            .enumerate()
            .map(|(i, q)| {
                let robot = model.station(&self.setup.arm, real, q, robot_rng);
                let (robot, settled) = match cell.dynamics {
                    Some(d) => match settle_station(&robot, real, d) {
                        Ok(settled) => (settled, Ok(())),
                        Err(e) => (robot, Err(format!("station {i}: cannot settle: {e}"))),
                    },
                    None => (robot, Ok(())),
                };
                let links =
                    settled.map(|()| arm_links(real, &robot.true_joints, LINK_HALF_WIDTH_M));
                (robot, links)
            })
            .collect();
        // The settled stations as the rig sees them (image stream, in station order).
        let (placed, views): (Vec<usize>, Vec<View<'_>>) = robots
            .iter()
            .enumerate()
            .filter_map(|(i, (robot, links))| {
                let links = links.as_ref().ok()?;
                let (cam_from_base, cam_from_target) =
                    camera_and_board(self.setup.setup, cell.truth, &robot.true_base_from_flange);
                Some((
                    i,
                    View {
                        rig: cell.rig,
                        cam_from_target,
                        cam_from_base,
                        links,
                        solids: cell.solids,
                        views: self.views(),
                    },
                ))
            })
            .unzip();
        let exact: Vec<Vec<ObservedPoint>> = views
            .iter()
            .map(|view| observer::exact(&self.setup.board, view))
            .collect();
        let seen: Vec<Result<Seen, String>> = match self.plan.observer {
            Observer::Analytic => exact
                .iter()
                .map(|e| {
                    Ok(observer::analytic(
                        e,
                        self.plan.pixel_noise,
                        self.views(),
                        image_rng,
                    ))
                })
                .collect(),
            Observer::Rendered => observer::rendered(
                renderers,
                &self.setup.rig,
                &self.setup.board,
                &views,
                &exact,
                &self.plan.image_noise,
                image_rng,
                &self.plan.detector_options,
                self.plan.detector.as_deref().map(|d| (d, cell.trial)),
            )
            .into_iter()
            .zip(&placed)
            .map(|(r, i)| {
                r.map_err(|e| match e {
                    ObserveError::Detect { source, .. } => format!("station {i}: {source}"),
                    other => other.to_string(),
                })
            })
            .collect(),
        };
        // Back in station order, the stations that could not settle with their reason.
        let mut observed = exact.into_iter().zip(seen);
        robots
            .into_iter()
            .enumerate()
            .map(|(i, (robot, links))| {
                let (exact, seen) = match links {
                    Err(why) => (Vec::new(), Err(why)),
                    Ok(_) => observed
                        .next()
                        .unwrap_or_else(|| (Vec::new(), Err(format!("station {i}: not observed")))),
                };
                let exact = SeenPoints::of(exact, self.views());
                Observed { robot, exact, seen }
            })
            .collect()
    }

    /// Random reachable test stations around home: at the calibration orientation (shifted
    /// only) or at a varied one (shifted and rotated by the evaluation angle).
    fn test_stations(
        &self,
        varied: bool,
        check: &BoardInView<'_>,
        rng: &mut ChaCha8Rng,
    ) -> Vec<Joints> {
        let e = &self.evaluation;
        let home = self.setup.arm.forward(&self.setup.home);
        let mut out = Vec::new();
        for _ in 0..e.groups {
            for _ in 0..TEST_STATION_ATTEMPTS {
                let shift: Vector3<f64> = Vector3::from_fn(|_, _| StandardNormal.sample(rng));
                let shift = shift.normalize() * (e.shift_m * rng.random::<f64>());
                let mut pose = Translation3::from(shift) * home;
                if varied {
                    let axis: Vector3<f64> = Vector3::from_fn(|_, _| StandardNormal.sample(rng));
                    let turn =
                        UnitQuaternion::from_axis_angle(&Unit::new_normalize(axis), e.rotation_rad);
                    pose = protocol::turned(&pose, &turn, &self.setup.pivot_in_flange_m);
                }
                if let Ok(q) = protocol::reach(&self.setup.arm, &[pose], &self.setup.home, check) {
                    out.push(q[0]);
                    break;
                }
            }
        }
        out
    }

    /// The workcell and the dynamics of a trial whose set-up is varied: the camera stand where
    /// `truth` puts the camera, the payload where it puts the board (`None` for the set-up's
    /// own truth, or where the file has neither).
    fn varied_cell(&self, truth: &HandEyeTransforms) -> (Option<Workcell>, Option<Dynamics>) {
        if *truth == self.setup.truth {
            return (None, None);
        }
        let f = &self.scenario.file;
        let c = &self.setup;
        (
            f.workcell
                .as_ref()
                .map(|w| stages::workcell_of(w, c.setup, &c.rig, &c.board, truth)),
            f.robot.dynamics.as_ref().map(|d| {
                let carried = stages::carried(c.setup, &c.rig, &c.board, truth);
                dynamics::model(d, c.setup, &c.board, &carried)
            }),
        )
    }

    fn trial(&self, renderers: &RendererPool, t: usize) -> TrialResult {
        let f = &self.scenario.file;
        let mut poses = stream(f.seed, t, Stream::Poses);
        let mut robot_rng = stream(f.seed, t, Stream::Robot);
        let mut image_rng = stream(f.seed, t, Stream::Images);
        let (model, real) = self.plan.robot_noise.trial(&self.setup.arm, &mut robot_rng);
        let truth = self.trial_truth(t);
        let rig = self.trial_rig(t);
        let (workcell, dynamics) = self.varied_cell(&truth);
        let workcell = workcell.as_ref().or(self.setup.workcell.as_ref());
        let solids = solids_of(self.setup.setup, workcell);
        let cell = TrialCell {
            trial: t,
            rig: &rig,
            dynamics: dynamics.as_ref().or(self.setup.dynamics.as_ref()),
            real: &real,
            model: &model,
            truth: &truth,
            solids: &solids,
        };
        // One check for the trial's drawn stations: it counts those turned down for collisions.
        let check = self.setup.check(&truth, workcell);
        let spread = match &self.plan.planned {
            Some(planned) => Ok(planned.clone()),
            None => protocol::spread(
                &self.setup.arm,
                &self.setup.home,
                self.plan.spread_count,
                &self.plan.spread_options,
                &check,
                &mut poses,
            ),
        };
        let cramer_rao_covariance = spread
            .as_ref()
            .ok()
            .and_then(|s| self.bound_covariance(s, &truth))
            .map(Box::new);
        let tests_fixed = self.test_stations(false, &check, &mut poses);
        let tests_varied = self.test_stations(true, &check, &mut poses);
        let collision_redraws = check.collisions.get();

        let mut lost = 0;
        let mut why_lost = Vec::new();
        // Only the station sets some method uses are observed (rendering is the cost).
        let seeded = |m: &MethodId| self.entry(*m).method.stations() == StationSet::Seed;
        let needs_seed = self.scenario.methods.iter().any(|r| seeded(&r.method));
        let needs_spread = self.scenario.methods.iter().any(|r| !seeded(&r.method));
        let mut seed_obs = if needs_seed {
            self.observe(
                renderers,
                &cell,
                &self.plan.seed.joints,
                &mut robot_rng,
                &mut image_rng,
            )
        } else {
            Vec::new()
        };
        let mut spread_obs = match &spread {
            Ok(s) if needs_spread => {
                self.observe(renderers, &cell, &s.joints, &mut robot_rng, &mut image_rng)
            }
            Ok(_) => Vec::new(),
            Err(e) => {
                lost += self.plan.spread_count;
                why_lost.push(format!("spread stations not placed: {e}"));
                Vec::new()
            }
        };
        let flange_error_mm = mean_flange_error_mm(&[&seed_obs, &spread_obs]);
        // Gross errors, from a stream of their own (the other streams draw as without them).
        let mut outlier_rng = stream(f.seed, t, Stream::Outliers);
        let board_points = self.setup.board.target.point_count();
        let seed_plan = self.plan.outliers.plan(seed_obs.len(), &mut outlier_rng);
        let seed_planted = observed::plant(&mut seed_obs, &seed_plan, board_points);
        let spread_plan = self.plan.outliers.plan(spread_obs.len(), &mut outlier_rng);
        let spread_planted = observed::plant(&mut spread_obs, &spread_plan, board_points);
        let fixed_obs = self.observe(
            renderers,
            &cell,
            &tests_fixed,
            &mut robot_rng,
            &mut image_rng,
        );
        let varied_obs = self.observe(
            renderers,
            &cell,
            &tests_varied,
            &mut robot_rng,
            &mut image_rng,
        );
        let groups = self.evaluation.groups;
        let unplaced = 2 * groups - tests_fixed.len() - tests_varied.len();
        if unplaced > 0 {
            lost += unplaced;
            why_lost.push(format!(
                "{unplaced} of {} test stations not placed",
                2 * groups
            ));
        }
        let mut calibration_loss = CalibrationLoss {
            seed: StationLoss {
                stations: if needs_seed { seed_obs.len() } else { 0 },
                ..StationLoss::default()
            },
            // Spread stations that could not be placed are lost before any is observed.
            spread: match (&spread, needs_spread) {
                (Err(_), true) => StationLoss {
                    stations: self.plan.spread_count,
                    lost: self.plan.spread_count,
                    first: why_lost.first().cloned(),
                },
                (Ok(_), true) => StationLoss {
                    stations: self.plan.spread_count,
                    ..StationLoss::default()
                },
                (_, false) => StationLoss::default(),
            },
        };
        let all = [&seed_obs, &spread_obs, &fixed_obs, &varied_obs];
        for (set, observed) in ["seed", "spread", "test", "varied test"].iter().zip(all) {
            for o in observed {
                if let Err(e) = &o.seen {
                    lost += 1;
                    // The observer's error names the station: `station 3: ...`.
                    let why = format!("{set} {e}");
                    let calibration = match *set {
                        "seed" => Some(&mut calibration_loss.seed),
                        "spread" => Some(&mut calibration_loss.spread),
                        _ => None,
                    };
                    if let Some(loss) = calibration {
                        loss.lost += 1;
                        loss.first.get_or_insert_with(|| why.clone());
                    }
                    why_lost.push(why);
                }
            }
        }
        let errors: Vec<f64> = all
            .iter()
            .flat_map(|s| s.iter())
            .filter_map(|o| o.seen.as_ref().ok())
            .flat_map(|s| s.pixel_errors.iter().copied())
            .collect();
        let pixel_error_px = (!errors.is_empty()).then(|| {
            (errors.iter().map(|e| e * e).sum::<f64>() / (2 * errors.len()) as f64).sqrt()
        });
        let model_board = self.setup.board.model();
        let seed_complete = seed_obs.iter().all(|o| o.seen.is_ok());
        let seed_set = self.calibration_set(
            &seed_obs,
            &seed_planted,
            seed_complete.then(|| self.plan.seed.protocol.clone()),
            &model_board,
        );
        let spread_set = self.calibration_set(&spread_obs, &spread_planted, None, &model_board);
        let board_poses = (self.cameras() == 1).then(|| {
            let mut counts = BoardPoseCounts::default();
            for (set, observed) in [(&seed_set, &seed_obs), (&spread_set, &spread_obs)] {
                counts += board_pose_counts(self.setup.setup, set, observed, &truth);
            }
            counts
        });
        let tests = TestStations {
            fixed: &fixed_obs,
            varied: &varied_obs,
            board: &model_board,
            truth: &truth,
        };
        let mut tables = Vec::new();
        let methods = self
            .scenario
            .methods
            .iter()
            .map(|&run| {
                let set = if seeded(&run.method) {
                    &seed_set
                } else {
                    &spread_set
                };
                self.evaluate(run, t, set, &tests, &mut tables)
            })
            .collect();
        TrialResult {
            trial: t,
            stations_lost: lost,
            stations_lost_why: why_lost,
            calibration_loss,
            pixel_error_px,
            methods,
            cramer_rao_covariance,
            collision_redraws,
            flange_error_mm,
            board_poses,
            tables,
        }
    }

    /// Trial `t`'s true transforms (the eye-to-hand form, as [`Experiment::truth`]): the
    /// set-up's, varied by `[rig]`'s placement and `[board]`'s mount sigmas from a stream of
    /// their own.
    pub fn trial_truth(&self, t: usize) -> HandEyeTransforms {
        self.plan
            .setup_variation
            .trial_truth(&self.setup.truth, || {
                stream(self.scenario.file.seed, t, Stream::Setup)
            })
    }

    /// Trial `t`'s rig as built: the fixed `[rig_error]`, plus a draw of its sigmas from a
    /// stream of its own where it has any (nothing drawn otherwise).
    fn trial_rig(&self, t: usize) -> TrueRig {
        if self.plan.rig_error.is_fixed() {
            return self.setup.true_rig;
        }
        let mut rng = stream(self.scenario.file.seed, t, Stream::RigError);
        self.plan
            .rig_error
            .trial_rig(&self.setup.rig, self.setup.true_rig, &mut rng)
    }

    /// The calibration set of `observed` as the methods get it: the seen stations with their
    /// reported poses and pose covariances, which of them carry a planted gross error, and
    /// how well they determine the calibration.
    fn calibration_set(
        &self,
        observed: &[Observed],
        planted: &[bool],
        protocol: Option<SeedProtocol>,
        board: &Board,
    ) -> CalibrationSet {
        let seen: Vec<(&Observed, &Seen, bool)> = observed
            .iter()
            .zip(planted)
            .filter_map(|(o, &p)| o.seen.as_ref().ok().map(|s| (o, s, p)))
            .collect();
        let pose_covariance = |o: &Observed| {
            self.plan
                .robot_noise
                .per_station()
                .pose_covariance(&self.setup.arm, &o.robot.commanded)
        };
        let reported: Vec<Pose> = seen
            .iter()
            .map(|(o, _, _)| o.robot.reported_base_from_flange)
            .collect();
        let eye_to_hand_poses: Vec<Pose> = match self.setup.setup {
            SetUp::EyeToHand => reported,
            SetUp::EyeInHand => reported.iter().map(Pose::inverse).collect(),
        };
        let data = match self.views() {
            Views::Pair => SetData::Pair(CalibrationData {
                rig: self.setup.rig,
                board: board.clone(),
                stations: seen
                    .iter()
                    .map(|(o, s, _)| StationObservation {
                        base_from_flange: o.robot.reported_base_from_flange,
                        points: s.points.pair().to_vec(),
                        pose_covariance: pose_covariance(o),
                    })
                    .collect(),
                protocol,
            }),
            Views::Left => SetData::Left(MonoCalibrationData {
                rig: self.setup.rig,
                board: board.clone(),
                stations: seen
                    .iter()
                    .map(|(o, s, _)| MonoStation {
                        base_from_flange: o.robot.reported_base_from_flange,
                        points: s.points.left(),
                        pose_covariance: pose_covariance(o),
                    })
                    .collect(),
                protocol,
            }),
        };
        CalibrationSet {
            geometry: geometry(&eye_to_hand_poses),
            pairs: data.eye_to_hand_pairs(self.setup.setup),
            planted: seen
                .iter()
                .enumerate()
                .filter_map(|(i, (_, _, p))| p.then_some(i))
                .collect(),
            data,
        }
    }

    /// One method of trial `t` on its calibration set (after station rejection for a `-robust`
    /// one): its metrics against the truth and on the test stations, or why it failed; trial
    /// 0's Table 1 goes to `tables`.
    fn evaluate(
        &self,
        run: MethodRun,
        t: usize,
        set: &CalibrationSet,
        tests: &TestStations<'_>,
        tables: &mut Vec<PositioningTable>,
    ) -> MethodTrial {
        let name = self.method_name(run);
        let started = Instant::now();
        // The set the method solves: after station rejection for a `-robust` one.
        let (rejected, solved) = if run.robust {
            match outliers::reject(run.method, set.pairs.clone(), &self.evaluation.robust) {
                Ok(rejected) => {
                    let inliers = set.data.without(&rejected);
                    (Some(rejected), Ok(std::borrow::Cow::Owned(inliers)))
                }
                Err(e) => (None, Err(e)),
            }
        } else {
            (None, Ok(std::borrow::Cow::Borrowed(&set.data)))
        };
        let outcome = match &solved {
            Ok(data) => self.solve_set(run.method, t, data),
            Err(e) => Err(e.clone()),
        };
        let runtime_ms = started.elapsed().as_secs_f64() * 1e3;
        let (metrics, error, rank_deficient, warning, uncertainty, quality) = match outcome {
            Ok(answer) => {
                let est = answer.transforms;
                // An answer from outside handeye is checked for the usual client mistakes.
                let warning = match self.entry(run.method).kind {
                    MethodKind::BuiltIn => None,
                    MethodKind::External | MethodKind::Library => set
                        .pairs
                        .as_ref()
                        .ok()
                        .and_then(|pairs| suspect_answer(pairs, &est))
                        .map(|s| s.to_string()),
                };
                let e = est.errors_against(tests.truth);
                let cell = (self.setup.setup, &self.setup.rig, tests.board);
                let measured = |obs: &[Observed]| positioning(cell, &est, tests.truth, obs, false);
                let exact = |obs: &[Observed]| positioning(cell, &est, tests.truth, obs, true);
                let (fixed, varied) = (measured(tests.fixed), measured(tests.varied));
                let mean_of =
                    |groups: &[Vec<f64>]| GroupStats::of(&groups.concat()).map(|g| g.mean_mm);
                let metrics = Metric::ALL.map(|metric| match metric {
                    Metric::Positioning => mean_of(&fixed),
                    Metric::PositioningVaried => mean_of(&varied),
                    Metric::CalibrationPositioning => mean_of(&exact(tests.fixed)),
                    Metric::CalibrationPositioningVaried => mean_of(&exact(tests.varied)),
                    transform => transform.of_errors(&e),
                });
                if t == 0 {
                    tables.push(table(&name, &fixed, &varied));
                }
                let stated = answer.covariance.map(|c| (c, None));
                let drawn = || {
                    let data = solved.as_ref().ok()?;
                    self.bootstrap_covariance(run, t, data, &est)
                        .map(|(c, draws)| (c, Some(draws)))
                };
                let uncertainty = stated.or_else(drawn).map(|(c, draws)| StatedUncertainty {
                    sigma: SolutionSigma::from_covariance(&c),
                    nees: block_nees(&parameter_error(&est, tests.truth), &c),
                    draws,
                });
                let rank_deficient = answer.rank_deficient;
                // The solved set's pairs: a `-robust` method's inliers.
                let solved_pairs: Option<Vec<PosePair>> = set.pairs.as_ref().ok().map(|pairs| {
                    let kept = |i: &usize| rejected.as_ref().is_none_or(|r| !r.contains(i));
                    (0..pairs.len()).filter(kept).map(|i| pairs[i]).collect()
                });
                let quality = solved.as_ref().ok().map(|data| {
                    self.quality_figures(run, t, (data, solved_pairs.as_deref()), &est)
                });
                (
                    Some(metrics),
                    None,
                    rank_deficient,
                    warning,
                    uncertainty,
                    quality,
                )
            }
            Err(error) => (None, Some(error), false, None, None, None),
        };
        MethodTrial {
            method: name,
            metrics,
            error,
            warning,
            rank_deficient,
            uncertainty,
            runtime_ms,
            planted_stations: set.planted.clone(),
            rejected_stations: rejected,
            geometry: set.geometry,
            quality,
        }
    }

    /// The quality figures a user without ground truth would compute of `answer` (eye-to-hand
    /// form) on the set `data` that `run` solved in trial `t`, `pairs` its pose pairs in that
    /// form: the consistency residual, the reprojection RMS and, with `[evaluation]
    /// leave_one_out`, the leave-one-station-out prediction error (the method solved once
    /// without each station).
    fn quality_figures(
        &self,
        run: MethodRun,
        t: usize,
        (data, pairs): (&SetData, Option<&[PosePair]>),
        answer: &HandEyeTransforms,
    ) -> QualityFigures {
        let setup = self.setup.setup;
        let mm = |m: f64| m * 1e3;
        let leave_one_out = |pairs: &[PosePair]| {
            quality::leave_one_out_m(pairs, |i| {
                let rest = data.without(&[i]);
                self.solve_set(run.method, t, &rest)
                    .ok()
                    .map(|a| a.transforms)
            })
        };
        QualityFigures {
            consistency_mm: pairs
                .and_then(|p| quality::consistency_residual_m(p, answer))
                .map(mm),
            reprojection_px: data.reprojection_rms_px(setup, answer).ok(),
            leave_one_out_mm: pairs
                .filter(|_| self.evaluation.leave_one_out)
                .and_then(leave_one_out)
                .map(mm),
        }
    }

    /// The Cramer-Rao bound of `stations` (a trial's spread set) under the scenario's pixel
    /// noise and per-station robot noise (encoder noise through the arm's Jacobian,
    /// reported-pose noise), as the inverse Fisher information; `None` where it is singular.
    fn bound_covariance(&self, stations: &Stations, truth: &HandEyeTransforms) -> Option<Mat12> {
        let information =
            planning::station_information(&self.setup, &self.plan, self.cameras(), stations, truth)
                .ok()?;
        bound_from_information(&information.iter().sum())
            .ok()
            .map(|b| b.covariance)
    }

    /// The parametric bootstrap covariance of `run`'s answer `about` from `data` in trial `t`
    /// (`[evaluation] bootstrap` draws; see [`super::bootstrap`]) and the draws that solved and
    /// went into it; `None` without draws or where fewer than [`super::MIN_BOOTSTRAP_DRAWS`]
    /// solved.
    fn bootstrap_covariance(
        &self,
        run: MethodRun,
        t: usize,
        data: &SetData,
        about: &HandEyeTransforms,
    ) -> Option<(Mat12, usize)> {
        let draws = self.evaluation.bootstrap;
        if draws == 0 {
            return None;
        }
        let seed = self.scenario.file.seed;
        let mut rng = super::bootstrap::bootstrap_stream(seed, t, &self.method_name(run));
        let sigma_px = self.plan.pixel_sigma_px;
        let answers: Vec<HandEyeTransforms> = (0..draws)
            .filter_map(|_| {
                let sample = data.resampled(about, self.setup.setup, sigma_px, &mut rng)?;
                self.solve_set(run.method, t, &sample)
                    .ok()
                    .map(|a| a.transforms)
            })
            .collect();
        super::bootstrap::mean_squared_error(&answers, about).map(|c| (c, answers.len()))
    }

    /// `method`'s answer from `data` in trial `t` (both cameras' points or the left one's, as
    /// the set was seen), or why there is none. Seed roles go to every method where `data` has
    /// them.
    fn solve_set(&self, method: MethodId, t: usize, data: &SetData) -> Result<Answer, String> {
        let (view, protocol) = match data {
            SetData::Pair(data) => (TrialData::Pair(data), data.protocol.as_ref()),
            SetData::Left(mono) => (TrialData::Left(mono), mono.protocol.as_ref()),
        };
        self.entry(method)
            .method
            .calibrate(t, view, protocol)
            .map_err(|e| e.to_string())
    }

    /// Cameras that see the board (`[rig] cameras`): 2, or 1 for the left camera alone.
    pub fn cameras(&self) -> u32 {
        self.scenario.file.rig.cameras()
    }

    /// The images each station gives: both cameras', or the left one's alone.
    pub fn views(&self) -> Views {
        match self.cameras() {
            1 => Views::Left,
            _ => Views::Pair,
        }
    }

    /// Runs every trial on the current rayon pool, calling `progress` after each. The result
    /// does not depend on the number of threads.
    pub fn run(&self, progress: &(dyn Fn() + Sync)) -> RunResult {
        let streamed =
            self.run_streaming(progress, &mut |_| Ok::<(), std::convert::Infallible>(()));
        match streamed {
            Ok(result) => result,
            Err(never) => match never {},
        }
    }

    /// [`Experiment::run`], handing each trial to `on_trial` as it finishes, in trial order
    /// (for `trials.csv`), and keeping of it only what the summaries, plots and timings need:
    /// memory grows by a few hundred bytes per trial, not by the trial. Trials run in chunks of
    /// [`TRIAL_CHUNK`] per worker thread; an error from `on_trial` stops the run.
    pub fn run_streaming<E>(
        &self,
        progress: &(dyn Fn() + Sync),
        on_trial: &mut dyn FnMut(&TrialResult) -> Result<(), E>,
    ) -> Result<RunResult, E> {
        let renderers = RendererPool::new();
        let mut kept = KeptValues::new(self.scenario.methods.len(), self.trials);
        let mut table1 = Vec::new();
        let chunk = TRIAL_CHUNK * rayon::current_num_threads().max(1);
        let mut start = 0;
        while start < self.trials {
            let end = (start + chunk).min(self.trials);
            let trials: Vec<TrialResult> = (start..end)
                .into_par_iter()
                .map(|t| {
                    let r = self.trial(&renderers, t);
                    progress();
                    r
                })
                .collect();
            for mut trial in trials {
                on_trial(&trial)?;
                if trial.trial == 0 {
                    table1 = std::mem::take(&mut trial.tables);
                }
                kept.add(&trial);
            }
            start = end;
        }
        let mut result = self.summarise(kept, table1);
        result.adapter = renderers.adapter();
        Ok(result)
    }
}

#[cfg(test)]
mod tests {
    use handeye_sim::physics::collision::Carried;

    use crate::scenario::KeyValue;

    use super::*;

    /// With the set-up varied per trial, the camera and its stand stand where the trial's
    /// truth puts the camera, and the payload sits where it puts the board.
    #[test]
    fn a_varied_set_up_moves_the_camera_stand_and_the_payload() {
        let text = "name = \"x\"\nobserver = \"analytic\"\n\n[rig]\nplacement_sigma_mm = 20.0\n\n\
                    [board]\nmount_sigma_mm = 5.0\n\n[robot.dynamics]\n\n[workcell]\n";
        let scenario = Scenario::parse(text, std::path::Path::new("inline.toml"))
            .unwrap()
            .with_overrides(&[("test", "trials", KeyValue::Integer(3))])
            .unwrap();
        let experiment = Experiment::new(scenario, None, None).unwrap();
        assert_eq!(experiment.varied_cell(experiment.truth()), (None, None));
        for t in 0..3 {
            let truth = experiment.trial_truth(t);
            assert_ne!(&truth, experiment.truth());
            let (Some(workcell), Some(dynamics)) = experiment.varied_cell(&truth) else {
                panic!("trial {t}: no workcell or dynamics of its own");
            };
            let camera = workcell
                .obstacles
                .iter()
                .find(|o| o.name == "camera")
                .unwrap();
            assert_eq!(camera.base_from_box, truth.base_from_cam);
            assert_eq!(workcell.carried.flange_from_box, truth.flange_from_target);
            assert_eq!(
                dynamics.payload_com_m,
                truth.flange_from_target.translation.vector
            );
        }
    }

    /// Eye-in-hand, `[rig]`'s `mount_sigma_*` move the rig on the flange (the form's first
    /// transform; its body and the payload with it) and `[board]`'s `placement_sigma_*` the
    /// board in the cell (the board obstacle with it), each by about its sigma.
    #[test]
    fn an_eye_in_hand_variation_moves_the_rig_mount_and_the_board_placement() {
        let text = "name = \"x\"\nsetup = \"eye-in-hand\"\nobserver = \"analytic\"\n\n[rig]\n\
                    mount_sigma_mm = 2.0\n\n[board]\nplacement_sigma_mm = 20.0\n\n\
                    [robot.dynamics]\n\n[workcell]\ntable_top_mm = -400.0\n";
        let scenario = Scenario::parse(text, std::path::Path::new("inline.toml"))
            .unwrap()
            .with_overrides(&[("test", "trials", KeyValue::Integer(20))])
            .unwrap();
        let experiment = Experiment::new(scenario, None, None).unwrap();
        let nominal = *experiment.truth();
        let moved = |t: usize| {
            let truth = experiment.trial_truth(t);
            // The rig's body and the payload ride the trial's mount; the board obstacle stands
            // where the trial puts the board.
            let (Some(workcell), Some(dynamics)) = experiment.varied_cell(&truth) else {
                panic!("trial {t}: no workcell or dynamics of its own");
            };
            let body = Carried::stereo_rig(
                &truth.base_from_cam,
                super::stages::rig_width_m(&experiment.setup.rig),
            );
            assert_eq!(workcell.carried, body);
            assert_eq!(
                dynamics.payload_com_m,
                body.flange_from_box.translation.vector
            );
            let board = workcell
                .obstacles
                .iter()
                .find(|o| o.name == "board")
                .unwrap();
            assert_eq!(board.base_from_box, truth.flange_from_target);
            let distance =
                |a: &Pose, b: &Pose| (a.translation.vector - b.translation.vector).norm();
            (
                distance(&truth.base_from_cam, &nominal.base_from_cam) * 1e3,
                distance(&truth.flange_from_target, &nominal.flange_from_target) * 1e3,
            )
        };
        let (rig, board): (Vec<f64>, Vec<f64>) = (0..20).map(moved).unzip();
        let rms = |v: &[f64]| (v.iter().map(|x| x * x).sum::<f64>() / v.len() as f64).sqrt();
        // Three axes of 1 sigma each: an RMS distance of sqrt(3) sigma.
        let (rig, board) = (rms(&rig) / 3f64.sqrt(), rms(&board) / 3f64.sqrt());
        assert!(
            (1.4..2.8).contains(&rig),
            "rig mount moved {rig} mm per axis"
        );
        assert!(
            (14.0..28.0).contains(&board),
            "board moved {board} mm per axis"
        );
    }
}

//! Planned stations (`[protocol] stations = "planned"`, `handeye plan`): candidates drawn as the
//! spread stations are (reachable, collision-free, the board in view), each candidate's Fisher
//! information under the scenario's pixel and robot noise at the nominal set-up, and the set of
//! N that minimises the bound's objective ([`handeye_solver::design`]: greedy, then exchange),
//! with the bound of the scenario's random spread sets of the same size to compare.

use handeye_sim::arm::protocol::{self, Stations};
use handeye_solver::design::{self, Objective};
use handeye_solver::{BoundProblem, Cameras};
use handeye_solver::{
    HandEyeError, Mat12, RobotPoseNoise, SeedProtocol, SolutionSigma, bound_from_information,
};
use nalgebra::Point3;
use rayon::prelude::*;

use crate::scenario::{PlanObjective, Scenario, ScenarioError};

use super::camera_and_board;
use super::stages::{Cell, TrialPlan};
use super::streams::{Stream, stream};

/// Candidates drawn per random stream (chunks are drawn in parallel, each from its own
/// stream, so the candidates do not depend on the thread count).
const CANDIDATE_CHUNK: usize = 50;

/// Random spread sets whose bounds give the comparison (the first trials' sets).
pub const RANDOM_SETS: usize = 50;

/// The Fisher information of each station of `stations` in `cell` at its nominal truth (the
/// trial's `truth` where given), under `plan`'s pixel noise and per-station robot noise, seen
/// by `cameras` (1 or 2).
pub(super) fn station_information(
    cell: &Cell,
    plan: &TrialPlan,
    cameras: u32,
    stations: &Stations,
    truth: &handeye_solver::HandEyeTransforms,
) -> Result<Vec<Mat12>, HandEyeError> {
    let covariances: Option<Vec<_>> = stations
        .joints
        .iter()
        .map(|q| plan.robot_noise.per_station().pose_covariance(&cell.arm, q))
        .collect();
    let robot = covariances
        .as_deref()
        .map_or(RobotPoseNoise::Exact, RobotPoseNoise::PerStation);
    let cameras = if cameras == 1 {
        Cameras::Left
    } else {
        Cameras::Stereo
    };
    let board = cell.board.model();
    BoundProblem {
        setup: cell.setup,
        cameras,
        rig: cell.rig,
        board: &board,
        true_base_from_flange: &stations.base_from_flange,
        truth: *truth,
        pixel_sigma_px: plan.pixel_sigma_px,
        robot,
    }
    .station_information()
}

/// One planned station.
#[derive(Debug, Clone, PartialEq)]
pub struct PlannedStation {
    /// Its index among the candidates (0 is home).
    pub candidate: usize,
    /// Commanded joints, radians.
    pub joints_rad: handeye_sim::arm::Joints,
    /// The flange pose by the nominal kinematics, base frame.
    pub base_from_flange: handeye_solver::Pose,
    /// The bound with this station and those before it (`None` while they do not determine
    /// the unknowns), 1-sigma RMS.
    pub prefix_bound: Option<SolutionSigma>,
}

/// A station plan and what it predicts.
#[derive(Debug, Clone, PartialEq)]
pub struct StationPlan {
    /// The chosen stations, in the order `handeye plan --order` keeps well conditioned at
    /// every prefix (else as chosen).
    pub stations: Vec<PlannedStation>,
    /// The objective minimised.
    pub objective: PlanObjective,
    /// Candidates drawn.
    pub candidates: usize,
    /// Swaps the exchange made after the greedy choice.
    pub exchanges: usize,
    /// The plan's Cramer-Rao bound, 1-sigma RMS.
    pub predicted: SolutionSigma,
    /// The median over [`RANDOM_SETS`] of the scenario's random spread sets of the same size
    /// (its first trials') of their bound, per figure.
    pub random_median: SolutionSigma,
    /// The random sets' bounds that were determined (of [`RANDOM_SETS`]).
    pub random_sets: usize,
    /// The board's four corners in the left image at each planned station (pixels, the order
    /// of `stations`), and its centre at every candidate: what the figure draws.
    pub view: PlanView,
}

/// The planned stations seen from the rig's left camera, pixels.
#[derive(Debug, Clone, PartialEq)]
pub struct PlanView {
    /// Image size, pixels.
    pub image_px: (u32, u32),
    /// The board's corners at each planned station (`None` where one is behind the camera).
    pub boards: Vec<Option<[(f64, f64); 4]>>,
    /// The board's centre at each candidate.
    pub candidates: Vec<(f64, f64)>,
}

impl StationPlan {
    /// The planned stations as a protocol's stations, in the plan's order.
    pub fn as_stations(&self) -> Stations {
        Stations {
            joints: self.stations.iter().map(|s| s.joints_rad).collect(),
            base_from_flange: self.stations.iter().map(|s| s.base_from_flange).collect(),
            protocol: SeedProtocol::default(),
        }
    }
}

/// The smallest plan that reaches a target bound of the camera's unknown.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlanTarget {
    /// Largest 1-sigma RMS of the camera's position, millimetres (`None`: any).
    pub translation_mm: Option<f64>,
    /// Largest 1-sigma RMS of the camera's rotation, degrees (`None`: any).
    pub rotation_deg: Option<f64>,
}

impl PlanTarget {
    /// The stations a plan of `stations` whose bound is `sigma` would need at least to meet the
    /// target: the bound falls at most as `1 / sqrt(stations)` (as fast as for more of the same
    /// stations; an optimal plan's next stations are worse than its first): an estimate from
    /// below, for a message.
    pub fn stations_needed(&self, sigma: &SolutionSigma, stations: usize) -> usize {
        let ratio = |bound: f64, target: Option<f64>| {
            target.map_or(1.0, |t| {
                if t > 0.0 {
                    (bound / t).max(1.0)
                } else {
                    f64::INFINITY
                }
            })
        };
        let worst = ratio(sigma.base_cam_trans_mm, self.translation_mm)
            .max(ratio(sigma.base_cam_rot_deg, self.rotation_deg));
        let needed = (stations as f64 * worst * worst).ceil();
        if needed.is_finite() && needed < usize::MAX as f64 {
            needed as usize
        } else {
            usize::MAX
        }
    }

    fn met_by(&self, sigma: &SolutionSigma) -> bool {
        self.translation_mm
            .is_none_or(|t| sigma.base_cam_trans_mm <= t)
            && self
                .rotation_deg
                .is_none_or(|r| sigma.base_cam_rot_deg <= r)
    }
}

/// What a search for the smallest plan that meets a target found.
#[derive(Debug, Clone, PartialEq)]
pub enum Targeted {
    /// The smallest plan that meets it.
    Met(StationPlan),
    /// No plan of the most stations allowed meets it: the plan of that many, and at least how
    /// many stations would ([`PlanTarget::stations_needed`], at most the candidates).
    Capped {
        /// The plan of the most stations allowed.
        plan: StationPlan,
        /// At least about how many stations would meet the target.
        needed: usize,
    },
    /// Not even all the candidates together meet it.
    Unreachable,
}

/// The candidates of a scenario and their information: plans of any size come from it.
pub struct Planner<'a> {
    cell: &'a Cell,
    plan: &'a TrialPlan,
    scenario: &'a Scenario,
    cameras: u32,
    candidates: Stations,
    information: Vec<Mat12>,
    objective: PlanObjective,
}

impl<'a> Planner<'a> {
    /// Draws `count` candidates (home first, then the scenario's spread draws, chunk by chunk
    /// from the master seed's plan streams) and computes their information; a failure is
    /// reported at `[protocol] plan_candidates`.
    pub(super) fn new(
        scenario: &'a Scenario,
        cell: &'a Cell,
        plan: &'a TrialPlan,
        count: usize,
        objective: PlanObjective,
    ) -> Result<Self, ScenarioError> {
        let f = &scenario.file;
        let chunks = (count.saturating_sub(1)).div_ceil(CANDIDATE_CHUNK);
        let drawn: Vec<Stations> = (0..chunks)
            .into_par_iter()
            .map(|k| {
                let check = cell.check(&cell.truth, cell.workcell.as_ref());
                let size = CANDIDATE_CHUNK.min(count - 1 - k * CANDIDATE_CHUNK);
                protocol::spread(
                    &cell.arm,
                    &cell.home,
                    size + 1,
                    &plan.spread_options,
                    &check,
                    &mut stream(f.seed, k, Stream::Plan),
                )
            })
            .collect::<Result<_, _>>()
            .map_err(|e| {
                scenario.error_at(
                    &["protocol", "plan_candidates"],
                    format!("cannot draw {count} candidate stations: {e}"),
                )
            })?;
        let mut candidates = Stations {
            joints: vec![cell.home],
            base_from_flange: vec![cell.arm.forward(&cell.home)],
            protocol: SeedProtocol::default(),
        };
        for chunk in drawn {
            // Each chunk's first station is home again.
            candidates.joints.extend(chunk.joints.into_iter().skip(1));
            candidates
                .base_from_flange
                .extend(chunk.base_from_flange.into_iter().skip(1));
        }
        let cameras = f.rig.cameras();
        let information = station_information(cell, plan, cameras, &candidates, &cell.truth)
            .map_err(|e| {
                scenario.error_at(
                    &["protocol", "plan_candidates"],
                    format!("the candidates' information: {e}"),
                )
            })?;
        Ok(Self {
            cell,
            plan,
            scenario,
            cameras,
            candidates,
            information,
            objective,
        })
    }

    /// The solver's objective of `objective` (`both` at the working distance).
    fn solver_objective(&self) -> Objective {
        match self.objective {
            PlanObjective::Translation => Objective::Translation,
            PlanObjective::Rotation => Objective::Rotation,
            PlanObjective::Both => Objective::Both {
                lever_m: nalgebra::Vector3::from(self.scenario.file.protocol.home_in_camera_mm)
                    .norm()
                    * 1e-3,
            },
        }
    }

    /// Candidates drawn.
    pub fn candidates(&self) -> usize {
        self.information.len()
    }

    /// The best `n` stations, ordered for good prefixes where `ordered`.
    pub fn plan(&self, n: usize, ordered: bool) -> Result<StationPlan, ScenarioError> {
        let objective = self.solver_objective();
        let fail = |e: HandEyeError| {
            self.scenario.error_at(
                &["protocol", "spread_stations"],
                format!("cannot plan {n} stations: {e}"),
            )
        };
        let chosen = design::design(&self.information, n, objective).map_err(fail)?;
        let indices = if ordered {
            design::order(&self.information, &chosen.chosen, objective)
        } else {
            chosen.chosen.clone()
        };
        let mut sum = Mat12::zeros();
        let stations: Vec<PlannedStation> = indices
            .iter()
            .map(|&c| {
                sum += self.information[c];
                PlannedStation {
                    candidate: c,
                    joints_rad: self.candidates.joints[c],
                    base_from_flange: self.candidates.base_from_flange[c],
                    prefix_bound: bound_from_information(&sum).ok().map(|b| b.sigma),
                }
            })
            .collect();
        let predicted = bound_from_information(&sum).map_err(fail)?.sigma;
        let (random_median, random_sets) = self.random_bound(n);
        Ok(StationPlan {
            view: self.view(&stations),
            stations,
            objective: self.objective,
            candidates: self.candidates(),
            exchanges: chosen.exchanges,
            predicted,
            random_median,
            random_sets,
        })
    }

    /// The smallest plan of at most `most` stations whose bound meets `target`: sizes doubled
    /// from 3 until one meets it, then bisected (a larger optimal set is never worse);
    /// [`Targeted::Capped`] with the plan of `most` where that does not, and
    /// [`Targeted::Unreachable`] where even all candidates together do not.
    pub fn smallest(
        &self,
        target: &PlanTarget,
        ordered: bool,
        most: usize,
    ) -> Result<Targeted, ScenarioError> {
        let meets = |n: usize| {
            design::design(&self.information, n, self.solver_objective())
                .ok()
                .and_then(|d| {
                    let sum: Mat12 = d.chosen.iter().map(|&c| self.information[c]).sum();
                    bound_from_information(&sum).ok()
                })
                .is_some_and(|b| target.met_by(&b.sigma))
        };
        let all = self.candidates();
        let together: Mat12 = self.information.iter().sum();
        if !bound_from_information(&together).is_ok_and(|b| target.met_by(&b.sigma)) {
            return Ok(Targeted::Unreachable);
        }
        let most = most.clamp(3, all);
        let (mut lo, mut hi) = (2, 3);
        while !meets(hi) {
            if hi == all {
                return Ok(Targeted::Unreachable);
            }
            if hi == most {
                let plan = self.plan(most, ordered)?;
                let needed = target.stations_needed(&plan.predicted, most).min(all);
                return Ok(Targeted::Capped { plan, needed });
            }
            (lo, hi) = (hi, (hi * 2).min(most));
        }
        // `lo` does not meet the target (or is below the smallest plan), `hi` does.
        while hi - lo > 1 {
            let mid = (lo + hi) / 2;
            if meets(mid) {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        self.plan(hi, ordered).map(Targeted::Met)
    }

    /// The median bound of the scenario's random spread sets of `n` stations (trials 0 to
    /// [`RANDOM_SETS`] - 1's draws at the nominal set-up), per figure, and how many were
    /// determined.
    fn random_bound(&self, n: usize) -> (SolutionSigma, usize) {
        let cell = self.cell;
        let sigmas: Vec<SolutionSigma> = (0..RANDOM_SETS)
            .into_par_iter()
            .filter_map(|t| {
                let check = cell.check(&cell.truth, cell.workcell.as_ref());
                let stations = protocol::spread(
                    &cell.arm,
                    &cell.home,
                    n,
                    &self.plan.spread_options,
                    &check,
                    &mut stream(self.scenario.file.seed, t, Stream::Poses),
                )
                .ok()?;
                let info =
                    station_information(cell, self.plan, self.cameras, &stations, &cell.truth)
                        .ok()?;
                bound_from_information(&info.iter().sum())
                    .ok()
                    .map(|b| b.sigma)
            })
            .collect();
        let median = |f: fn(&SolutionSigma) -> f64| {
            crate::stats::median(&sigmas.iter().map(f).collect::<Vec<_>>()).unwrap_or(f64::NAN)
        };
        (
            SolutionSigma {
                base_cam_rot_deg: median(|s| s.base_cam_rot_deg),
                base_cam_trans_mm: median(|s| s.base_cam_trans_mm),
                flange_target_rot_deg: median(|s| s.flange_target_rot_deg),
                flange_target_trans_mm: median(|s| s.flange_target_trans_mm),
            },
            sigmas.len(),
        )
    }

    /// The board in the left image at each planned station, and its centre at every candidate.
    fn view(&self, stations: &[PlannedStation]) -> PlanView {
        let cell = self.cell;
        let (hx, hy) = cell.board.half_extents_m();
        let left = |pose: &handeye_solver::Pose, p: Point3<f64>| {
            let (_, cam_from_target) = camera_and_board(cell.setup, &cell.truth, pose);
            cell.rig
                .left
                .project(&(cam_from_target * p))
                .ok()
                .map(|px| (px.x, px.y))
        };
        let corners = [(-hx, -hy), (hx, -hy), (hx, hy), (-hx, hy)];
        PlanView {
            image_px: (
                cell.rig.left.intrinsics.width_px,
                cell.rig.left.intrinsics.height_px,
            ),
            boards: stations
                .iter()
                .map(|s| {
                    let c: Option<Vec<_>> = corners
                        .iter()
                        .map(|&(x, y)| left(&s.base_from_flange, Point3::new(x, y, 0.0)))
                        .collect();
                    c.map(|c| [c[0], c[1], c[2], c[3]])
                })
                .collect(),
            candidates: self
                .candidates
                .base_from_flange
                .iter()
                .filter_map(|pose| left(pose, Point3::origin()))
                .collect(),
        }
    }
}

//! Building an experiment from a scenario (arm, rig, board, truth, stations, methods) and
//! what it offers before the trials: preflight, methods added from Rust, rendering one station.

use std::path::Path;
use std::sync::Arc;

use handeye_sim::arm::Joints;
use handeye_sim::arm::ik::IkOptions;
use handeye_sim::arm::protocol::{self, SpreadOptions, StationCheck};
use handeye_sim::noise::image::{ImageNoise, NoiseKey};
use handeye_sim::noise::pixel::PixelNoise;
use handeye_sim::noise::robot::{DhSigma, JointErrorModel};
use handeye_sim::physics::collision::{Obstacle, Workcell};
use handeye_sim::physics::settling::{Dynamics, settle};
use handeye_sim::render::arm_links;
use handeye_sim::render::pattern::DotBoard;
use handeye_sim::render::truth::board_truth;
use handeye_solver::detect::DotGrid;
use handeye_solver::{HandEyeTransforms, Method, Pose};
use handeye_solver::{PoseSigma, RobustOptions};
use nalgebra::{Translation3, UnitQuaternion, Vector3};

use crate::calibrator::{BuiltIn, Calibrator, Entry, MethodKind, Registry};
use crate::external::ExternalMethod;
use crate::observer::{self, RendererPool, View};
use crate::scenario::{
    DynamicsSection, KeyValue, MethodId, MethodRun, Observer, ROBUST_SUFFIX, Scenario,
    ScenarioError, WorkcellSection,
};

use super::trial::{Stream, stream};
use super::*;

/// The board as a 3 mm aluminium plate, kg per square metre.
const BOARD_AREAL_DENSITY_KG_M2: f64 = 8.1;

/// The board's mount on the flange, kg.
const BOARD_MOUNT_KG: f64 = 0.2;

/// The obstacles of `[workcell]`: the table, the camera and its stand, the boxes; the board
/// 5 mm thick at the target frame.
pub(super) fn workcell_of(
    section: &WorkcellSection,
    board: &DotBoard,
    truth: &HandEyeTransforms,
) -> Workcell {
    let (hx, hy) = board.half_extents_m();
    let mut workcell = Workcell::standard(
        section.table_top_mm * 1e-3,
        &truth.base_from_cam,
        truth.flange_from_target,
        Vector3::new(hx, hy, 0.0025),
    );
    workcell.link_radius_m = section.link_radius_mm * 1e-3;
    workcell.obstacles.extend(section.boxes.iter().map(|b| {
        let [roll, pitch, yaw] = b.rpy_deg.map(f64::to_radians);
        Obstacle {
            name: b.name.clone(),
            base_from_box: Pose::from_parts(
                Translation3::from(Vector3::from(b.center_mm) * 1e-3),
                UnitQuaternion::from_euler_angles(roll, pitch, yaw),
            ),
            half_extents_m: Vector3::from(b.half_extents_mm) * 1e-3,
        }
    }));
    workcell
}

/// The dynamic model of `[robot.dynamics]`; the payload (unless given) is the board plate and
/// its mount, centred at the board.
pub(super) fn dynamics_of(
    section: &DynamicsSection,
    board: &DotBoard,
    truth: &HandEyeTransforms,
) -> Dynamics {
    let (hx, hy) = board.half_extents_m();
    let board_kg = 4.0 * hx * hy * BOARD_AREAL_DENSITY_KG_M2 + BOARD_MOUNT_KG;
    Dynamics {
        link_masses_kg: section.link_masses_kg,
        payload_kg: section.payload_kg.unwrap_or(board_kg),
        payload_com_m: truth.flange_from_target.translation.vector,
        stiffness_nm_per_rad: section
            .stiffness_nm_per_rad
            .map(|k| k * section.stiffness_scale),
        damping_nms_per_rad: section.damping_nms_per_rad,
        settle_time_s: section.settle_time_s,
        ..Dynamics::default()
    }
}

impl Experiment {
    /// The reference set-up ([`Scenario::reference`]: the seed protocol on the KR 6 R900,
    /// rendered observer, the file's defaults).
    pub fn reference() -> Result<Self, ScenarioError> {
        Self::new(Scenario::reference(), None, None)
    }

    /// Builds the set-up of `scenario`, with optional overrides of the observer and trial
    /// count. Impossible set-ups (home out of reach, board out of view, unreachable protocol)
    /// are errors naming the key that causes them.
    pub fn new(
        scenario: Scenario,
        observer: Option<Observer>,
        trials: Option<usize>,
    ) -> Result<Self, ScenarioError> {
        let scenario = match trials {
            Some(n) => scenario.with_overrides(&[(
                "--trials",
                "trials",
                KeyValue::Integer(i64::try_from(n).unwrap_or(i64::MAX)),
            )])?,
            None => scenario,
        };
        let f = &scenario.file;
        let arm = f
            .robot
            .arm()
            .ok_or_else(|| scenario.error_at(&["robot", "preset"], "unknown preset".into()))?;
        let g = &f.rig;
        let rig = g.stereo_rig();
        let rig_error = RigErrorModel::of(&f.rig_error);
        let true_rig = rig_error
            .fixed_rig(&rig)
            .map_err(|e| scenario.error_at(&["rig_error"], e.to_string()))?;
        let position = Vector3::from(g.position_mm) * 1e-3;
        let view = Vector3::from(g.looks_at_mm) * 1e-3 - position;
        let base_from_cam = Pose::from_parts(
            Translation3::from(position),
            UnitQuaternion::face_towards(&view, &-Vector3::z()),
        );
        let b = &f.board;
        let grid = DotGrid {
            cols: b.cols,
            rows: b.rows,
            pitch_m: b.pitch_mm * 1e-3,
            dot_radius_m: b.dot_radius_mm * 1e-3,
            marker_radius_m: b.marker_radius_mm * 1e-3,
        };
        let board = DotBoard {
            grid,
            margin_m: grid.pitch_m,
            ..DotBoard::reference()
        };
        let [roll, pitch, yaw] = b.mount_rpy_deg.map(f64::to_radians);
        let flange_from_target = Pose::from_parts(
            Translation3::from(Vector3::from(b.mount_mm) * 1e-3),
            UnitQuaternion::from_euler_angles(roll, pitch, yaw),
        );
        let truth = HandEyeTransforms {
            base_from_cam,
            flange_from_target,
        };
        let p = &f.protocol;
        // Board facing the rig with the reference set-up's slight tilt.
        let cam_from_target_home = Pose::from_parts(
            Translation3::from(Vector3::from(p.home_in_camera_mm) * 1e-3),
            UnitQuaternion::from_euler_angles(std::f64::consts::PI + 0.05, 0.08, 0.02),
        );
        let home_pose = base_from_cam * cam_from_target_home * flange_from_target.inverse();
        let home_key = ["protocol", "home_in_camera_mm"];
        let home = arm
            .inverse(
                &home_pose,
                &Joints::from(f.robot.home_hint_rad()),
                &IkOptions::default(),
            )
            .map_err(|e| {
                scenario.error_at(
                    &home_key,
                    format!(
                        "the {} cannot reach the home pose: {e} (the home pose is this offset \
                         from the rig at rig.position_mm = {:?} looking at rig.looks_at_mm = \
                         {:?}, millimetres in the base frame)",
                        arm.name, g.position_mm, g.looks_at_mm
                    ),
                )
            })?;
        let workcell = f.workcell.as_ref().map(|w| workcell_of(w, &board, &truth));
        if let Some(Err(collision)) = workcell.as_ref().map(|w| w.check(&arm, &home)) {
            return Err(scenario.error_at(
                &["workcell"],
                format!(
                    "the home station collides: {collision} (move the table, the boxes or \
                     protocol.home_in_camera_mm)"
                ),
            ));
        }
        let check = BoardInView::new(&rig, &board, &truth, workcell.as_ref());
        check.check(&arm, &home).map_err(|e| {
            scenario.error_at(&home_key, format!("the board is not in view at home: {e}"))
        })?;
        let seed = protocol::seed(
            &arm,
            &home,
            p.seed_translation_mm * 1e-3,
            p.seed_rotation_deg.to_radians(),
            &check,
        )
        .map_err(|e| {
            scenario.error_at(
                &["protocol", "seed_translation_mm"],
                format!("the seed protocol is not feasible: {e}"),
            )
        })?;
        let spread_count = if p.spread_stations == 0 {
            seed.joints.len()
        } else {
            p.spread_stations
        };
        let spread_options = SpreadOptions {
            min_angle_rad: p.spread_min_angle_deg.to_radians(),
            max_angle_rad: p.spread_max_angle_deg.to_radians(),
            max_shift_m: p.spread_shift_mm * 1e-3,
            axis_cone_rad: p.spread_axis_cone_deg.to_radians(),
            ..SpreadOptions::default()
        };
        // A dry run of trial 0's spread stations: an impossible spread fails here, not in
        // every trial; its true poses give the Cramer-Rao bound.
        let spread0 = protocol::spread(
            &arm,
            &home,
            spread_count,
            &spread_options,
            &check,
            &mut stream(f.seed, 0, Stream::Poses),
        )
        .map_err(|e| {
            scenario.error_at(
                &["protocol", "spread_max_angle_deg"],
                format!("cannot place {spread_count} spread stations: {e}"),
            )
        })?;
        let r = &f.robot;
        let reported_pose_sigma = (r.reported_rotation_sigma_deg > 0.0
            || r.reported_translation_sigma_mm > 0.0)
            .then(|| PoseSigma {
                rotation_rad: r.reported_rotation_sigma_deg.to_radians(),
                translation_m: r.reported_translation_sigma_mm * 1e-3,
            });
        let joint_error = JointErrorModel {
            encoder_sigma_rad: [r.encoder_sigma_deg.to_radians(); 6],
            joint_offsets_rad: [0.0; 6],
            dh_sigma: DhSigma {
                length_m: r.dh_length_sigma_mm * 1e-3,
                angle_rad: r.dh_angle_sigma_deg.to_radians(),
            },
            reported_pose_sigma,
        };
        let observer = observer.unwrap_or(f.observer);
        let image_noise = crate::sources::image_noise::model(&f.image_noise);
        let pixel_sigma_px = match (observer, f.analytic.pixel_sigma_px) {
            (Observer::Analytic, Some(s)) => s,
            _ => observer::predicted_pixel_sigma(
                &image_noise,
                g.focal_px * grid.dot_radius_m / (p.home_in_camera_mm[2] * 1e-3),
            ),
        };
        let dynamics = r.dynamics.as_ref().map(|d| dynamics_of(d, &board, &truth));
        if let Some(d) = &dynamics {
            // Settles home once: a model rapier cannot simulate fails here, not in a trial.
            settle(&arm, &home, d).map_err(|e| {
                scenario.error_at(
                    &["robot", "dynamics"],
                    format!("cannot settle the arm: {e}"),
                )
            })?;
        }
        let pixel_noise = match f.outliers.pixel_t_dof {
            Some(dof) => PixelNoise::StudentT {
                sigma_px: pixel_sigma_px,
                dof,
            },
            None => PixelNoise::Gaussian {
                sigma_px: pixel_sigma_px,
            },
        };
        let robust = RobustOptions {
            samples: f.robust.samples,
            cutoff: f.robust.cutoff,
            lever_m: f.robust.lever_mm * 1e-3,
            ..RobustOptions::default()
        };
        let trials = f.trials;
        Ok(Self {
            observer,
            trials,
            arm,
            rig,
            true_rig,
            rig_error,
            board,
            truth,
            home,
            seed,
            spread0,
            spread_count,
            spread_options,
            joint_error,
            joint_offset_sigma_rad: r.joint_offset_sigma_deg.to_radians(),
            image_noise,
            setup_sigma: [
                PoseSigma {
                    rotation_rad: g.placement_sigma_deg.to_radians(),
                    translation_m: g.placement_sigma_mm * 1e-3,
                },
                PoseSigma {
                    rotation_rad: b.mount_sigma_deg.to_radians(),
                    translation_m: b.mount_sigma_mm * 1e-3,
                },
            ],
            pixel_noise,
            dynamics,
            workcell,
            outliers: OutlierModel::of(&f.outliers),
            robust,
            pixel_sigma_px,
            registry: registry(&scenario, pixel_sigma_px),
            scenario,
        })
    }
}

impl Experiment {
    /// Checks what the trials need from this machine before any of them runs: with the rendered
    /// observer, that a graphics adapter opens; for each external method, that its command
    /// starts. A failure here is a fault of the set-up, to be reported as such (exit 2) rather
    /// than as every method failing.
    pub fn preflight(&self) -> Result<(), String> {
        if self.observer == Observer::Rendered {
            observer::check_adapter().map_err(|e| {
                format!(
                    "the rendered observer needs a graphics adapter (install \
                     mesa-vulkan-drivers for the CPU one, check WGPU_BACKEND, or run with \
                     --observer analytic): {e}"
                )
            })?;
        }
        for entry in self.registry.iter() {
            entry.method.preflight()?;
        }
        Ok(())
    }

    /// Adds a method implemented in Rust under `name`, after the scenario's methods: it runs in
    /// every trial like them. Fails when `name` is not a method name (1-64 lowercase letters,
    /// digits or '-') or is already taken.
    pub fn add_method(
        &mut self,
        name: &str,
        method: Arc<dyn Calibrator>,
    ) -> Result<(), ScenarioError> {
        let valid = crate::scenario::is_method_name(name);
        let taken = self
            .scenario
            .methods
            .iter()
            .any(|&m| self.method_name(m) == name)
            || name.ends_with(ROBUST_SUFFIX);
        let index = if valid && !taken {
            self.registry.register(name, MethodKind::Library, method)
        } else {
            None
        };
        let Some(index) = index else {
            return Err(ScenarioError {
                file: "Experiment::add_method".into(),
                line: 0,
                column: 0,
                key: name.into(),
                message: if valid {
                    "the name is taken by another method of the experiment (or ends in \
                     `-robust`, which names a method run after station rejection)"
                        .into()
                } else {
                    "a method name is 1-64 lowercase letters, digits or '-'".into()
                },
            });
        };
        self.scenario
            .methods
            .push(MethodRun::plain(MethodId::Library(index)));
        Ok(())
    }

    /// Answers the requests of the scenario's external method `name` with `method` instead of
    /// its command (which is then never started): how `handeye export` records the requests
    /// and `handeye score` replays answers computed offline. Fails when the scenario has no
    /// external method of that name.
    pub fn replace_method(
        &mut self,
        name: &str,
        method: Arc<dyn Calibrator>,
    ) -> Result<(), ScenarioError> {
        let index = self
            .registry
            .find(name)
            .filter(|&i| self.registry.get(i).kind == MethodKind::External)
            .ok_or_else(|| ScenarioError {
                file: self.scenario.path.display().to_string(),
                line: 0,
                column: 0,
                key: name.into(),
                message: "the scenario has no [[external]] method of this name".into(),
            })?;
        self.registry.replace(index, method);
        Ok(())
    }

    /// Whether the scenario declares the external method `name`.
    pub fn has_external(&self, name: &str) -> bool {
        self.registry
            .find(name)
            .is_some_and(|i| self.registry.get(i).kind == MethodKind::External)
    }

    /// The scenario it runs, with the methods added from Rust in its `methods`.
    pub fn scenario(&self) -> &Scenario {
        &self.scenario
    }

    /// The observer it uses: the file's, or the override it was built with.
    pub fn observer(&self) -> Observer {
        self.observer
    }

    /// The trials it runs: the file's, or the override it was built with.
    pub fn trials(&self) -> usize {
        self.trials
    }

    /// Pixel sigma per coordinate, pixels: the analytic observer's, or the one the detector's
    /// noise table predicts for the rendered observer's image noise.
    pub fn pixel_sigma_px(&self) -> f64 {
        self.pixel_sigma_px
    }

    /// Every method this experiment can run, by name (the built-in ones, the scenario's
    /// external ones, those added from Rust), whether or not its `methods` name them.
    pub fn registry(&self) -> &Registry {
        &self.registry
    }

    /// The registered method that `method` names.
    pub(super) fn entry(&self, method: MethodId) -> &Entry {
        let index = match method {
            MethodId::Library(index) => Some(index),
            MethodId::BuiltIn(m) => self.registry.find(m.name()),
            MethodId::External(k) => self.registry.find(&self.scenario.file.external[k].name),
        };
        // Every MethodId is made from a registered method: built-ins and the scenario's
        // externals when the experiment is built, the rest by `add_method`.
        self.registry
            .get(index.expect("every MethodId names a registered method"))
    }

    /// The true `base_from_cam` and `flange_from_target` of the set-up.
    pub fn truth(&self) -> &HandEyeTransforms {
        &self.truth
    }

    /// The name of `run` in this experiment: its method's, with [`ROBUST_SUFFIX`] after it when
    /// it runs after station rejection.
    pub fn method_name(&self, run: MethodRun) -> String {
        let name = self.base_name(run.method);
        if run.robust {
            format!("{name}{ROBUST_SUFFIX}")
        } else {
            name.to_owned()
        }
    }

    /// The name of `method` itself.
    fn base_name(&self, method: MethodId) -> &str {
        &self.entry(method).name
    }

    /// Sends each external method's stderr to `dir/<method>.log` (capped at 1 MiB).
    pub fn log_externals_to(&mut self, dir: &Path) -> std::io::Result<()> {
        for entry in self.registry.iter() {
            if entry.kind == MethodKind::External {
                entry
                    .method
                    .log_to(&dir.join(format!("{}.log", entry.name)))?;
            }
        }
        Ok(())
    }

    /// The flange at home, base frame (the nominal arm at the seed protocol's first station).
    pub fn home_base_from_flange(&self) -> Pose {
        self.arm.forward(&self.home)
    }

    /// Stations `render_station` numbers: the seed protocol's, then trial 0's spread stations.
    pub fn station_count(&self) -> usize {
        self.seed.joints.len() + self.spread0.joints.len()
    }

    /// Renders station `index` (see [`Experiment::station_count`]) with an exact robot, image
    /// noise `noise` drawn from `seed` (one stream per image), and its ground truth.
    pub fn render_station(
        &self,
        index: usize,
        noise: &ImageNoise,
        seed: u64,
    ) -> Result<crate::station::RenderedStation, crate::station::StationError> {
        use crate::station::{RenderedStation, StationError, StationTruth, TRUTH_SCHEMA_VERSION};
        use handeye_solver::pose_rows;
        noise.validate()?;
        let count = self.station_count();
        let q = *self
            .seed
            .joints
            .iter()
            .chain(&self.spread0.joints)
            .nth(index)
            .ok_or(StationError::NoSuchStation { index, count })?;
        let base_from_flange = self.arm.forward(&q);
        let cam_from_base = self.truth.base_from_cam.inverse();
        let cam_from_target = cam_from_base * base_from_flange * self.truth.flange_from_target;
        let links = arm_links(&self.arm, &q, LINK_HALF_WIDTH_M);
        let renderers = RendererPool::new();
        let view = View {
            rig: &self.true_rig,
            cam_from_target,
            cam_from_base,
            links: &links,
        };
        let frame = observer::render_frame(&renderers, &self.board, &view)?;
        let key = |camera: u64| NoiseKey::new(seed, 2 * index as u64 + camera);
        let left = noise.apply_keyed(&frame.left, key(0))?;
        let right = noise.apply_keyed(&frame.right, key(1))?;
        Ok(RenderedStation {
            left,
            right,
            bit_depth: noise.bit_depth,
            truth: StationTruth {
                station: index,
                rig: self.rig,
                joints_rad: std::array::from_fn(|i| q[i]),
                schema_version: TRUTH_SCHEMA_VERSION,
                base_from_cam: pose_rows(&self.truth.base_from_cam),
                base_from_flange: pose_rows(&base_from_flange),
                flange_from_target: pose_rows(&self.truth.flange_from_target),
                cam_from_target: pose_rows(&cam_from_target),
                points: board_truth(
                    &self.true_rig,
                    &self.board,
                    &cam_from_target,
                    &cam_from_base,
                    &links,
                ),
            },
            adapter: renderers.adapter().unwrap_or_default(),
        })
    }

    /// Runs the detector on a station from [`Experiment::render_station`] with the scenario's
    /// rig and board, as the rendered observer does.
    pub fn detect_station(
        &self,
        station: &crate::station::RenderedStation,
    ) -> Result<handeye_solver::detect::StereoDetection, handeye_solver::detect::DetectError> {
        observer::detect_pair(
            &self.rig,
            &self.board,
            &station.left,
            &station.right,
            station.bit_depth.full_scale(),
        )
    }

    /// The sensor model of the file's `[image_noise]`.
    pub fn image_noise(&self) -> ImageNoise {
        self.image_noise
    }
}

/// The methods of `scenario`: every built-in one (weighing the robot's noise against
/// `pixel_sigma_px`), then its `[[external]]` programs, run in the scenario file's folder.
fn registry(scenario: &Scenario, pixel_sigma_px: f64) -> Registry {
    let mut registry = Registry::default();
    for method in Method::ALL {
        let built_in = BuiltIn {
            method,
            pixel_sigma_px,
        };
        registry.register(method.name(), MethodKind::BuiltIn, Arc::new(built_in));
    }
    let dir = scenario.path.parent().unwrap_or(Path::new("."));
    for spec in &scenario.file.external {
        // The checks keep external names apart from the built-in ones and from each other.
        let method = Arc::new(ExternalMethod::new(spec, dir));
        registry.register(&spec.name, MethodKind::External, method);
    }
    registry
}

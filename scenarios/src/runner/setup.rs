//! Building an experiment from a scenario (its stages, then its methods) and what it offers
//! before the trials: preflight, methods added from Rust, rendering one station.

use std::path::Path;
use std::sync::Arc;

use handeye_sim::noise::image::{ImageNoise, NoiseKey};
use handeye_sim::render::truth::board_truth;
use handeye_sim::render::{Views, arm_links};
use handeye_sim::rig::Camera;
use handeye_solver::detect::DetectorOptions;
use handeye_solver::target::Target;
use handeye_solver::{HandEyeTransforms, Method, Pose};

use crate::calibrator::{BuiltIn, Calibrator, Entry, MethodKind, Registry, StationSet};
use crate::external::ExternalMethod;
use crate::observer::{self, RendererPool, View};
use crate::scenario::{
    KeyValue, MethodId, MethodRun, Observer, ROBUST_SUFFIX, Scenario, ScenarioError, StationChoice,
};

use super::*;

/// Whether the rendered observer can draw `cell`'s rig (both images at one size).
fn renderable(scenario: &Scenario, cell: &Cell) -> Result<(), ScenarioError> {
    let g = &scenario.file.rig;
    let key = if g.left.is_some() {
        "left"
    } else if g.right_from_left_mm.is_some() {
        "right_from_left_mm"
    } else if g.right_from_left_rpy_deg.is_some() {
        "right_from_left_rpy_deg"
    } else {
        "cameras"
    };
    let fail = |message: String| {
        scenario.error_at(
            &["rig", key],
            format!("{message} (or run with observer = \"analytic\")"),
        )
    };
    let pair = g.cameras() == 2;
    let cameras: &[Camera] = if pair {
        &[Camera::Left, Camera::Right]
    } else {
        &[Camera::Left]
    };
    for &camera in cameras {
        cell.true_rig.drawn(camera).map_err(fail)?;
    }
    Ok(())
}

impl Experiment {
    /// The reference set-up ([`Scenario::reference`]: the seed protocol on the KR 6 R900,
    /// rendered observer, the file's defaults).
    pub fn reference() -> Result<Self, ScenarioError> {
        Self::new(Scenario::reference(), None, None)
    }

    /// Builds the experiment of `scenario` stage by stage (set-up, trial plan, evaluation, the
    /// methods), with optional overrides of the observer and trial count. Impossible set-ups
    /// (home out of reach, board out of view, unreachable protocol) are errors naming the key
    /// that causes them.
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
        let setup = Cell::new(&scenario)?;
        let observer = observer.unwrap_or(scenario.file.observer);
        if observer == Observer::Rendered {
            renderable(&scenario, &setup)?;
        }
        let mut plan = TrialPlan::new(&scenario, &setup, observer)?;
        let p = &scenario.file.protocol;
        if p.stations == StationChoice::Planned {
            let planned = Planner::new(
                &scenario,
                &setup,
                &plan,
                p.plan_candidates,
                p.plan_objective,
            )?
            .plan(plan.spread_count, true)?
            .as_stations();
            plan.spread0 = planned.clone();
            plan.planned = Some(planned);
        }
        Ok(Self {
            trials: scenario.file.trials,
            registry: registry(&scenario, plan.pixel_sigma_px),
            evaluation: Evaluation::of(&scenario),
            setup,
            plan,
            scenario,
        })
    }
}

impl Experiment {
    /// Checks what the trials need from this machine before any of them runs: with the rendered
    /// observer, that a graphics adapter opens; for the external detector and each external
    /// method, that its command starts. A failure here is a fault of the set-up, to be reported as such (exit 2) rather
    /// than as every method failing.
    pub fn preflight(&self) -> Result<(), String> {
        if self.plan.observer == Observer::Rendered {
            observer::check_adapter().map_err(|e| {
                format!(
                    "the rendered observer needs a graphics adapter (install \
                     mesa-vulkan-drivers for the CPU one, check WGPU_BACKEND, or run with \
                     --observer analytic): {e}"
                )
            })?;
        }
        if let Some(detector) = &self.plan.detector {
            detector.preflight()?;
        }
        for entry in self.registry.iter() {
            entry.method.preflight()?;
        }
        Ok(())
    }

    /// Adds a method implemented in Rust under `name`, after the scenario's methods: it runs in
    /// every trial like them, in its form for the scenario's set-up
    /// ([`Calibrator::for_setup`]). Fails when `name` is not a method name (1-64 lowercase
    /// letters, digits or '-') or is already taken.
    pub fn add_method(
        &mut self,
        name: &str,
        method: Arc<dyn Calibrator>,
    ) -> Result<(), ScenarioError> {
        let setup = self.scenario.file.setup;
        if !method.setups().contains(&setup) {
            return Err(ScenarioError {
                file: "Experiment::add_method".into(),
                line: 0,
                column: 0,
                key: name.into(),
                message: format!(
                    "the method does not calibrate {setup} (its `Calibrator::setups` are {})",
                    method
                        .setups()
                        .iter()
                        .map(|s| s.name())
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
            });
        }
        let method = method.for_setup(setup).unwrap_or(method);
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
        self.plan.observer
    }

    /// The trials it runs: the file's, or the override it was built with.
    pub fn trials(&self) -> usize {
        self.trials
    }

    /// Pixel sigma per coordinate, pixels: the analytic observer's, or the one the detector's
    /// noise table predicts for the rendered observer's image noise.
    pub fn pixel_sigma_px(&self) -> f64 {
        self.plan.pixel_sigma_px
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

    /// The true unknowns of the set-up in its eye-to-hand form: `base_from_cam` and
    /// `flange_from_target`, or eye-in-hand `flange_from_cam` and `base_from_target`
    /// ([`handeye_solver::eye_in_hand::EyeInHandTransforms::from_eye_to_hand_form`]).
    pub fn truth(&self) -> &HandEyeTransforms {
        &self.setup.truth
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

    /// A planner of this experiment's spread stations (`handeye plan`): the file's
    /// `[protocol] plan_candidates` drawn as the spread stations are, minimising `objective`
    /// (default: the file's `plan_objective`) at the nominal set-up.
    pub fn planner(
        &self,
        objective: Option<crate::scenario::PlanObjective>,
    ) -> Result<Planner<'_>, ScenarioError> {
        let p = &self.scenario.file.protocol;
        Planner::new(
            &self.scenario,
            &self.setup,
            &self.plan,
            p.plan_candidates,
            objective.unwrap_or(p.plan_objective),
        )
    }

    /// Spread stations per trial (the file's `spread_stations`, 0 meaning the seed protocol's
    /// count).
    pub fn spread_count(&self) -> usize {
        self.plan.spread_count
    }

    /// The flange at home, base frame (the nominal arm at the seed protocol's first station).
    pub fn home_base_from_flange(&self) -> Pose {
        self.setup.arm.forward(&self.setup.home)
    }

    /// Where the rendered observer will lose seed protocol stations of a method that uses them:
    /// stations whose view (the told rig, exact robot) puts one of the points the detector
    /// needs to identify the board (a dot board's three marker dots, every corner of a
    /// chessboard, the detector's minimum of a ChArUco board's corners) out of a camera's
    /// image, within its radius (half a square) of the edge or
    /// behind a link, so each such station is lost in every trial; the
    /// warning names the stations and the keys that move them. Empty for the analytic
    /// observer, which sees every point in view.
    pub fn view_warnings(&self) -> Vec<String> {
        let seeded = self
            .scenario
            .methods
            .iter()
            .any(|r| self.entry(r.method).method.stations() == StationSet::Seed);
        if self.plan.observer != Observer::Rendered || !seeded {
            return Vec::new();
        }
        // The points the detector needs, how many of them at least, and how far from the edge.
        let (needed, at_least, radius_m, what): (Vec<usize>, usize, f64, String) =
            match &self.setup.board.target {
                Target::Dots(grid) => (
                    grid.markers().to_vec(),
                    3,
                    grid.marker_radius_m,
                    format!("a marker dot of the board (ids {:?})", grid.markers()),
                ),
                Target::Chessboard(board) => (
                    (0..board.cols * board.rows).collect(),
                    board.cols * board.rows,
                    0.5 * board.square_m,
                    "a corner of the chessboard (it is identified only when whole)".into(),
                ),
                Target::Charuco(board) => {
                    let min = DetectorOptions::default().min_points;
                    (
                        (0..board.inner_cols() * board.inner_rows()).collect(),
                        min,
                        0.5 * board.square_m,
                        format!("so many corners of the ChArUco board (fewer than {min} clear)"),
                    )
                }
            };
        let rig = handeye_sim::rig::TrueRig::exact(self.setup.rig);
        let told = &self.setup.rig.left.intrinsics;
        let (width, height) = (f64::from(told.width_px), f64::from(told.height_px));
        let solids = solids_of(self.setup.setup, self.setup.workcell.as_ref());
        let model = self.setup.board.model();
        let mut hidden = Vec::new();
        for (k, q) in self.plan.seed.joints.iter().enumerate() {
            let (cam_from_base, cam_from_target) = camera_and_board(
                self.setup.setup,
                &self.setup.truth,
                &self.setup.arm.forward(q),
            );
            let links = arm_links(&self.setup.arm, q, LINK_HALF_WIDTH_M);
            let truth = board_truth(
                &rig,
                &self.setup.board,
                &cam_from_target,
                &cam_from_base,
                &links,
                &solids,
            );
            let clear = needed.iter().filter(|&&id| {
                let t = &truth[id];
                let depth = (cam_from_target * model.points[id]).z.max(1e-9);
                let margin = told.fx_px * radius_m / depth;
                let clear = |visible: bool, [x, y]: [f64; 2]| {
                    visible
                        && x >= margin
                        && y >= margin
                        && x <= width - 1.0 - margin
                        && y <= height - 1.0 - margin
                };
                clear(t.visible_left, t.left_px)
                    && (self.cameras() != 2 || clear(t.visible_right, t.right_px))
            });
            if clear.count() < at_least {
                hidden.push(k.to_string());
            }
        }
        if hidden.is_empty() {
            return Vec::new();
        }
        let p = &self.scenario.file.protocol;
        vec![format!(
            "{}: seed protocol station{} {} put{} {} at or \
             past the edge of {}: the rendered observer's detector cannot identify the board \
             there, so the seed methods lose {} in every trial; make [protocol] \
             seed_rotation_deg ({}) or seed_translation_mm ({}) smaller, or bring the board \
             nearer the middle of the image ([protocol] home_in_camera_mm)",
            self.scenario.path.display(),
            if hidden.len() == 1 { "" } else { "s" },
            hidden.join(", "),
            if hidden.len() == 1 { "s" } else { "" },
            what,
            if self.cameras() == 1 {
                "the image"
            } else {
                "an image"
            },
            if hidden.len() == 1 { "it" } else { "them" },
            p.seed_rotation_deg,
            p.seed_translation_mm
        )]
    }

    /// Stations `render_station` numbers: the seed protocol's, then trial 0's spread stations.
    pub fn station_count(&self) -> usize {
        self.seed_station_count() + self.plan.spread0.joints.len()
    }

    /// The seed protocol's stations, which `render_station` numbers first (trial 0's spread
    /// stations follow them).
    pub fn seed_station_count(&self) -> usize {
        self.plan.seed.joints.len()
    }

    /// Renders station `index` (see [`Experiment::station_count`]) with an exact robot, image
    /// noise `noise` drawn from `seed` (one stream per image), and its ground truth.
    pub fn render_station(
        &self,
        index: usize,
        noise: &ImageNoise,
        seed: u64,
    ) -> Result<crate::station::RenderedStation, crate::station::StationError> {
        use crate::station::{
            RenderedStation, StationError, StationTruth, TRUTH_SCHEMA_VERSION, TruthCamera,
        };
        use handeye_solver::pose_rows;
        noise.validate()?;
        let count = self.station_count();
        let q = *self
            .plan
            .seed
            .joints
            .iter()
            .chain(&self.plan.spread0.joints)
            .nth(index)
            .ok_or(StationError::NoSuchStation { index, count })?;
        let base_from_flange = self.setup.arm.forward(&q);
        let (cam_from_base, cam_from_target) =
            camera_and_board(self.setup.setup, &self.setup.truth, &base_from_flange);
        // Eye-in-hand the camera's pose in the base and the board's relative to the flange are
        // this station's.
        let (base_from_cam, flange_from_target) = match self.setup.setup {
            handeye_solver::SetUp::EyeToHand => (
                self.setup.truth.base_from_cam,
                self.setup.truth.flange_from_target,
            ),
            handeye_solver::SetUp::EyeInHand => (
                cam_from_base.inverse(),
                base_from_flange.inverse() * self.setup.truth.flange_from_target,
            ),
        };
        let links = arm_links(&self.setup.arm, &q, LINK_HALF_WIDTH_M);
        let solids = solids_of(self.setup.setup, self.setup.workcell.as_ref());
        let renderers = RendererPool::new();
        let view = View {
            rig: &self.setup.true_rig,
            cam_from_target,
            cam_from_base,
            links: &links,
            solids: &solids,
            views: self.views(),
        };
        let frame = observer::render_frame(&renderers, &self.setup.board, &view)?;
        let key = |camera: u64| NoiseKey::new(seed, 2 * index as u64 + camera);
        let left = noise.apply_keyed(&frame.left, key(0))?;
        let right = match view.views {
            Views::Pair => Some(noise.apply_keyed(&frame.right, key(1))?),
            Views::Left => None,
        };
        Ok(RenderedStation {
            left,
            right,
            bit_depth: noise.bit_depth,
            truth: StationTruth {
                station: index,
                rig: self.setup.rig.rectified(),
                cameras: TruthCamera::of_rig(&self.setup.true_rig.cameras(), &cam_from_target),
                joints_rad: std::array::from_fn(|i| q[i]),
                schema_version: TRUTH_SCHEMA_VERSION,
                base_from_cam: pose_rows(&base_from_cam),
                base_from_flange: pose_rows(&base_from_flange),
                flange_from_target: pose_rows(&flange_from_target),
                cam_from_target: pose_rows(&cam_from_target),
                points: board_truth(
                    &self.setup.true_rig,
                    &self.setup.board,
                    &cam_from_target,
                    &cam_from_base,
                    &links,
                    &solids,
                ),
            },
            adapter: renderers.adapter().unwrap_or_default(),
        })
    }

    /// Runs the detector on a station from [`Experiment::render_station`] with the scenario's
    /// rig and board, as the rendered observer does: what it found in each image (the left,
    /// then the right where there is one).
    pub fn detect_station(
        &self,
        station: &crate::station::RenderedStation,
    ) -> Result<Vec<handeye_solver::detect::BoardDetection>, handeye_solver::detect::DetectError>
    {
        observer::detect_rendered(
            &self.setup.rig,
            &self.setup.board,
            &station.left,
            station.right.as_ref(),
            station.bit_depth.full_scale(),
            &self.plan.detector_options,
        )
    }

    /// The sensor model of the file's `[image_noise]`.
    pub fn image_noise(&self) -> ImageNoise {
        self.plan.image_noise
    }
}

/// The methods of `scenario`: every built-in one (weighing the robot's noise against
/// `pixel_sigma_px`), then its `[[external]]` programs, run in the scenario file's folder (or
/// their `dir`).
fn registry(scenario: &Scenario, pixel_sigma_px: f64) -> Registry {
    let mut registry = Registry::default();
    for method in Method::ALL {
        let built_in = BuiltIn {
            method,
            setup: scenario.file.setup,
            pixel_sigma_px,
        };
        registry.register(method.name(), MethodKind::BuiltIn, Arc::new(built_in));
    }
    let dir = scenario.path.parent().unwrap_or(Path::new("."));
    for spec in &scenario.file.external {
        // The checks keep external names apart from the built-in ones and from each other.
        let dir = spec.dir.as_ref().map_or(dir.to_path_buf(), |d| dir.join(d));
        let method = Arc::new(ExternalMethod::new(spec, &dir, scenario.file.setup));
        registry.register(&spec.name, MethodKind::External, method);
    }
    registry
}

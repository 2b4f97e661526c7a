//! What the rig saw at one station: wgpu renders through the detector (rendered), or the exact
//! projections of the visible board points plus Gaussian pixel noise (analytic). Both see the
//! same points: those in both images, on the board's front face and not behind a link. With
//! one camera ([`Views::Left`]) the analytic observer keeps the left image of those points and
//! the rendered one renders and detects the left image alone (every dot it finds there).

use std::sync::Mutex;

use handeye_sim::noise::image::{Gray16, ImageNoise, NoiseKey, SensorScratch};
use handeye_sim::noise::pixel::PixelNoise;
use handeye_sim::render::pattern::PrintedBoard;
use handeye_sim::render::truth::board_truth;
use handeye_sim::render::{LinkBox, RenderError, Renderer, Scene, SolidBox, StereoFrame, Views};
use handeye_sim::rig::TrueRig;
use handeye_solver::ObservedPoint;
use handeye_solver::detect::{
    BoardDetection, DetectError, DetectorOptions, GrayImage, detect_board_through, detect_pair,
    join_pair,
};
use handeye_solver::monocular::MonoPoint;
use handeye_solver::{Pose, Rig, StereoPixel};
use nalgebra::{Matrix2, Point2};
use rand::Rng;

use crate::external::{DetectorImage, ExternalDetector};

mod noise_table;

pub use noise_table::{
    DETECTOR_FLOOR_PX, DETECTOR_PX_PER_DN, REFERENCE_DOT_RADIUS_PX, predicted_pixel_sigma,
};

/// The board points one station's images gave, by increasing id.
#[derive(Debug, Clone, PartialEq)]
pub enum SeenPoints {
    /// Each point in both images (two cameras).
    Pair(Vec<ObservedPoint>),
    /// Each point in the left image alone (one camera).
    Left(Vec<MonoPoint>),
}

impl SeenPoints {
    /// `points` (both images) as `views` see them: all of it for a pair, the left image
    /// positions and covariances alone for one camera.
    pub fn of(points: Vec<ObservedPoint>, views: Views) -> Self {
        match views {
            Views::Pair => Self::Pair(points),
            Views::Left => Self::Left(points.iter().map(MonoPoint::left_of).collect()),
        }
    }

    /// Both images' points; none where the left camera saw alone.
    pub fn pair(&self) -> &[ObservedPoint] {
        match self {
            Self::Pair(points) => points,
            Self::Left(_) => &[],
        }
    }

    /// The left image's points (of a pair, its left views).
    pub fn left(&self) -> Vec<MonoPoint> {
        match self {
            Self::Pair(points) => points.iter().map(MonoPoint::left_of).collect(),
            Self::Left(points) => points.clone(),
        }
    }

    /// Turns every point's label end for end on a board of `board_points` points (a planted
    /// board error: the board read upside down).
    pub fn reverse_labels(&mut self, board_points: usize) {
        let reversed = |id: &mut usize| *id = board_points - 1 - *id;
        match self {
            Self::Pair(points) => points.iter_mut().for_each(|p| reversed(&mut p.id)),
            Self::Left(points) => points.iter_mut().for_each(|p| reversed(&mut p.id)),
        }
    }
}

/// One station as the rig saw it, and how far its points are from the truth.
#[derive(Debug, Clone, PartialEq)]
pub struct Seen {
    /// The board points seen, by id: in both images, or in the left alone with one camera.
    pub points: SeenPoints,
    /// Distances of the observed from the true image positions, pixels (every image seen).
    pub pixel_errors: Vec<f64>,
}

/// Why a station was not seen.
#[derive(Debug, thiserror::Error)]
pub enum ObserveError {
    /// The renderer failed.
    #[error(transparent)]
    Render(#[from] RenderError),
    /// The detector found no board.
    #[error("station {station}: {source}")]
    Detect {
        /// Station index in its set.
        station: usize,
        /// The detector's error.
        source: handeye_solver::detect::DetectError,
    },
}

/// Opens (and closes) a renderer to check that this machine has a graphics adapter: what a
/// rendered run must know before its first trial, so that a missing adapter is reported as a
/// set-up fault instead of every method failing.
pub fn check_adapter() -> Result<(), RenderError> {
    Renderer::new().map(drop)
}

/// The renderer the worker threads share: one device, opened on first use, rendering one
/// frame at a time (noise and detection, most of the work, stay parallel), and closed by whoever
/// owns the pool. Mesa's software drivers have aborted at exit with one device per thread.
pub struct RendererPool {
    renderer: Mutex<Option<Renderer>>,
}

impl RendererPool {
    /// An empty pool; the renderer opens on first use.
    pub fn new() -> Self {
        Self {
            renderer: Mutex::new(None),
        }
    }

    /// The adapter's name, once the renderer is open.
    pub fn adapter(&self) -> Option<String> {
        self.renderer
            .lock()
            .ok()?
            .as_ref()
            .map(|r| r.adapter().to_owned())
    }

    /// Runs `f` with the renderer, holding it for the call.
    fn with<T>(
        &self,
        f: impl FnOnce(&mut Renderer) -> Result<T, RenderError>,
    ) -> Result<T, RenderError> {
        let mut slot = self
            .renderer
            .lock()
            .map_err(|_| RenderError::Device("a rendering worker panicked".into()))?;
        if slot.is_none() {
            *slot = Some(Renderer::new()?);
        }
        let renderer = slot
            .as_mut()
            .ok_or_else(|| RenderError::Device("renderer not opened".into()))?;
        f(renderer)
    }
}

impl Default for RendererPool {
    fn default() -> Self {
        Self::new()
    }
}

/// A station to observe: the rig as built, the board pose in the left camera and the
/// occluding links.
pub struct View<'a> {
    /// The rig as built (what the images and the exact observation come from).
    pub rig: &'a TrueRig,
    /// True board pose in the left camera.
    pub cam_from_target: Pose,
    /// The base in the left camera.
    pub cam_from_base: Pose,
    /// The arm's links (base frame).
    pub links: &'a [LinkBox],
    /// The cell's fixed boxes the rig sees (base frame): eye-in-hand the table, the board's
    /// stand and the boxes of `[workcell]`.
    pub solids: &'a [SolidBox],
    /// Which cameras see it: both, or the left alone (`[rig] cameras = 1`).
    pub views: Views,
}

/// Radiance of the background behind the board and the arm.
const BACKGROUND_RADIANCE: f64 = 0.3;

/// Reflectance of the arm's links.
const LINK_ALBEDO: f64 = 0.55;

/// The exact, noise-free observation of `view`: every board point both cameras of the rig as
/// built see (inside both images, front face, not behind a link) at its exact image positions,
/// by increasing id.
pub fn exact(board: &PrintedBoard, view: &View<'_>) -> Vec<ObservedPoint> {
    board_truth(
        view.rig,
        board,
        &view.cam_from_target,
        &view.cam_from_base,
        view.links,
        view.solids,
    )
    .into_iter()
    .filter(|t| t.seen_by(view.rig))
    .map(|t| ObservedPoint {
        id: t.id,
        pixel: StereoPixel {
            left: Point2::new(t.left_px[0], t.left_px[1]),
            right: Point2::new(t.right_px[0], t.right_px[1]),
        },
        pixel_covariance: None,
    })
    .collect()
}

/// The `exact` observation plus `noise` on each coordinate
/// ([`handeye_sim::noise::pixel::perturbed`]), as `views` see it. One camera keeps the left
/// image of the pair's draw, so that both rigs of one seed see the same left-image noise.
pub fn analytic(
    exact: &[ObservedPoint],
    noise: PixelNoise,
    views: Views,
    rng: &mut impl Rng,
) -> Seen {
    let points = handeye_sim::noise::pixel::perturbed(exact, noise, rng);
    let images = views.count();
    let pixel_errors = points
        .iter()
        .zip(exact)
        .flat_map(|(p, e)| {
            [
                (p.pixel.left - e.pixel.left).norm(),
                (p.pixel.right - e.pixel.right).norm(),
            ]
            .into_iter()
            .take(images)
        })
        .collect();
    Seen {
        points: SeenPoints::of(points, views),
        pixel_errors,
    }
}

/// The scene of `view`: the board, the links, the cell's fixed boxes and the background.
fn scene<'a>(board: &'a PrintedBoard, view: &View<'a>) -> Scene<'a> {
    Scene {
        rig: view.rig,
        pattern: board,
        cam_from_target: view.cam_from_target,
        cam_from_base: view.cam_from_base,
        links: view.links,
        solids: view.solids,
        background: BACKGROUND_RADIANCE,
        link_albedo: LINK_ALBEDO,
        views: view.views,
    }
}

/// Renders the images of `view` (radiance, no sensor noise; the right one empty where the left
/// camera sees alone).
pub fn render_frame(
    renderers: &RendererPool,
    board: &PrintedBoard,
    view: &View<'_>,
) -> Result<StereoFrame, RenderError> {
    renderers.with(|renderer| renderer.render(&scene(board, view)))
}

/// A worker thread's memory for rendered stations, reused from station to station: the
/// sensor's scratch and both images' samples.
struct Sensor {
    scratch: SensorScratch,
    left: Vec<u16>,
    right: Vec<u16>,
    /// Both images as the detector reads them.
    gray: [GrayImage; 2],
}

thread_local! {
    static SENSOR: std::cell::RefCell<Sensor> = std::cell::RefCell::new(Sensor {
        scratch: SensorScratch::default(),
        left: Vec::new(),
        right: Vec::new(),
        gray: [GrayImage::default(), GrayImage::default()],
    });
}

/// Detects `board` in a rendered station of `rig` whose samples run up to `full_scale` DN: in
/// the pair (`right` given) as one detection, else in the left image through the left camera;
/// what was found in each image (the left, then the right).
pub fn detect_rendered(
    rig: &Rig,
    board: &PrintedBoard,
    left: &Gray16,
    right: Option<&Gray16>,
    full_scale: f64,
    options: &DetectorOptions,
) -> Result<Vec<BoardDetection>, DetectError> {
    let gray = |image: &Gray16| {
        GrayImage::new(
            image.width() as usize,
            image.height() as usize,
            image.as_raw(),
            full_scale as f32,
        )
    };
    match right {
        Some(right) => {
            let found = detect_pair(
                &rig.camera_pair()?,
                &gray(left)?,
                &gray(right)?,
                &board.target,
                options,
            )?;
            Ok(vec![found.left, found.right])
        }
        None => Ok(vec![detect_board_through(
            &gray(left)?,
            &rig.left,
            &board.target,
            options,
        )?]),
    }
}

/// The board points of one camera's detection as a calibration takes them: each dot's pixel
/// with the covariance the image noise gives plus the detector's noise-free floor (a
/// noise-free render's covariance is zero, which PnP cannot weight by), or `options`' fixed
/// pixel sigma where it sets one.
pub fn left_points(found: &BoardDetection, options: &DetectorOptions) -> Vec<MonoPoint> {
    found
        .points
        .iter()
        .map(|d| MonoPoint {
            id: d.id,
            pixel: d.pixel,
            covariance: Some(options.pixel_sigma_px.map_or(
                d.covariance_px + Matrix2::identity() * DETECTOR_FLOOR_PX.powi(2),
                |s| Matrix2::identity() * (s * s),
            )),
        })
        .collect()
}

/// Renders `views` (with the rig as built), applies `noise` (two keys per view, drawn from
/// `rng` in view order, the right one unused where the left camera sees alone) and detects the
/// board in each with the `told` rig; the pixel errors are against each view's noise-free
/// observation in `exact`. On a CPU adapter the device
/// renders the next view while this thread senses and detects the current one; on a GPU the
/// sensor runs there too. Station `k` of the errors is `views[k]`. `external` (a detector and
/// the trial) detects in place of handeye's own detector.
#[allow(clippy::too_many_arguments)] // the rigs and board, the views, their truth, the noise
pub fn rendered(
    renderers: &RendererPool,
    told: &Rig,
    board: &PrintedBoard,
    views: &[View<'_>],
    exact: &[Vec<ObservedPoint>],
    noise: &ImageNoise,
    rng: &mut impl Rng,
    options: &DetectorOptions,
    external: Option<(&ExternalDetector, usize)>,
) -> Vec<Result<Seen, ObserveError>> {
    let keys: Vec<[NoiseKey; 2]> = views
        .iter()
        .map(|_| [NoiseKey::draw(rng), NoiseKey::draw(rng)])
        .collect();
    let on_device = match renderers.with(|renderer| Ok(renderer.sensor_on_device())) {
        Ok(on) => on,
        Err(e) => return views.iter().map(|_| Err(e.clone().into())).collect(),
    };
    SENSOR.with_borrow_mut(|sensor| {
        let Sensor {
            scratch,
            left,
            right,
            gray,
        } = sensor;
        let submit = |view: &View<'_>| renderers.with(|r| r.submit(&scene(board, view)));
        // On a CPU adapter one frame is always in flight ahead of the one being sensed.
        let mut next = if on_device {
            None
        } else {
            views.first().map(submit)
        };
        let mut out = Vec::with_capacity(views.len());
        for (station, view) in views.iter().enumerate() {
            let sensed = if on_device {
                renderers.with(|r| {
                    let scene = scene(board, view);
                    r.render_samples_into(&scene, noise, keys[station], [&mut *left, &mut *right])
                })
            } else {
                let current = next.take();
                next = views.get(station + 1).map(submit);
                current
                    .ok_or_else(|| RenderError::Device("no frame submitted".into()))
                    .and_then(|p| p)
                    .and_then(|pending| renderers.with(|r| r.wait(pending)))
                    .and_then(|mapped| {
                        // Sensed in place, outside the shared renderer's lock.
                        let sensed = mapped.sense_into(
                            noise,
                            keys[station],
                            scratch,
                            [&mut *left, &mut *right],
                        );
                        renderers
                            .with(|r| {
                                r.recycle(mapped);
                                Ok(())
                            })
                            .and(sensed)
                    })
            };
            out.push(sensed.map_err(ObserveError::from).and_then(|()| {
                let samples = [&mut *left, &mut *right];
                let images = Images {
                    samples,
                    gray,
                    station,
                    external,
                };
                detected(told, board, view, &exact[station], noise, options, images)
            }));
        }
        out
    })
}

/// One view's images as the detectors read them: the sensor's samples (left, right), the
/// buffers of their gray images, the station, and the external detector with the trial where
/// one detects in place of handeye's own.
struct Images<'a, 'd> {
    samples: [&'a mut Vec<u16>; 2],
    gray: &'a mut [GrayImage; 2],
    station: usize,
    external: Option<(&'d ExternalDetector, usize)>,
}

/// Detects the board in the samples of `view` (with handeye's detector or the external one),
/// and the detected points' distances from `exact`.
fn detected(
    told: &Rig,
    board: &PrintedBoard,
    view: &View<'_>,
    exact: &[ObservedPoint],
    noise: &ImageNoise,
    options: &DetectorOptions,
    images: Images<'_, '_>,
) -> Result<Seen, ObserveError> {
    let Images {
        samples,
        gray,
        station,
        external,
    } = images;
    let (w, h) = view.rig.image_size();
    let full_scale = noise.bit_depth.full_scale() as f32;
    let detect = |source| ObserveError::Detect { station, source };
    for (image, samples) in gray.iter_mut().zip(&samples).take(view.views.count()) {
        image
            .refill(w as usize, h as usize, samples, full_scale)
            .map_err(detect)?;
    }
    // The board in image k (0 left, 1 right) through its camera.
    let find = |k: usize, camera: &handeye_solver::camera::Camera| match external {
        Some((detector, trial)) => detector.detect(
            &DetectorImage {
                trial,
                station,
                camera: ["left", "right"][k],
                samples: samples[k],
                size: (w, h),
                bit_depth: if full_scale > 255.0 { 16 } else { 8 },
            },
            &board.target,
        ),
        None => detect_board_through(&gray[k], camera, &board.target, options),
    };
    if view.views == Views::Left {
        let found = find(0, &told.left).map_err(detect)?;
        let points = left_points(&found, options);
        let pixel_errors = points
            .iter()
            .filter_map(|p| {
                let k = exact.binary_search_by_key(&p.id, |e| e.id).ok()?;
                Some((p.pixel - exact[k].pixel.left).norm())
            })
            .collect();
        return Ok(Seen {
            points: SeenPoints::Left(points),
            pixel_errors,
        });
    }
    let pair = told.camera_pair().map_err(|e| detect(e.into()))?;
    let found = match external {
        None => detect_pair(&pair, &gray[0], &gray[1], &board.target, options),
        Some(_) => find(0, pair.left()).and_then(|left| {
            let right = find(1, pair.right())?;
            join_pair(&pair, left, right, &board.target, options)
        }),
    }
    .map_err(detect)?;
    let mut pixel_errors = Vec::new();
    for dot in &found.points {
        if let Ok(k) = exact.binary_search_by_key(&dot.id, |e| e.id) {
            pixel_errors.push((dot.pixel.left - exact[k].pixel.left).norm());
            pixel_errors.push((dot.pixel.right - exact[k].pixel.right).norm());
        }
    }
    Ok(Seen {
        points: SeenPoints::Pair(found.observation(Pose::identity()).points),
        pixel_errors,
    })
}

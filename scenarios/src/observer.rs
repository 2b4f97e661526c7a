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
    BoardDetection, DetectError, DetectorOptions, GrayImage, corner_sigma_px, detect_board_through,
    detect_pair, join_pair,
};
use handeye_solver::monocular::MonoPoint;
use handeye_solver::target::Target;
use handeye_solver::{Pose, Rig, StereoPixel};
use nalgebra::{Matrix2, Point2};
use rand::Rng;

use crate::external::{DetectorImage, ExternalDetector};

/// Detector error per image coordinate on noise-free 8-bit renders of the reference board,
/// pixels (README, detection: 0.0011 px RMS distance to the truth over 400 images).
pub const DETECTOR_FLOOR_PX: f64 = 0.0011;

/// Detector error per DN of Gaussian read noise at a dot contrast of 204 DN (plate 0.9, dots
/// 0.1 of 8-bit full scale) on the reference set-up's stations (dots of
/// [`REFERENCE_DOT_RADIUS_PX`]), pixels per DN (README, detection: the noise table's slope at
/// the reference stations).
pub const DETECTOR_PX_PER_DN: f64 = 0.00267;

/// Dot radius in the image at the reference home (7.5 mm at 0.8 m, f = 1200 px), pixels.
pub const REFERENCE_DOT_RADIUS_PX: f64 = 11.25;

/// The detector's centroid window reaches this far past a dot's edge, pixels.
const WINDOW_MARGIN_PX: f64 = 3.0;

/// The detector's pixel sigma per coordinate that the noise tables predict for `noise` and
/// `target` seen at `focal_over_depth_px_per_m` (the focal length over the board's distance,
/// pixels per metre): for dots, the README's table of dots of that image radius; for a
/// chessboard's or a ChArUco board's corners, [`corner_sigma_px`] (a corner's fit window does
/// not grow with the square), at the contrast and noise in 8-bit DN.
pub fn predicted_pixel_sigma(
    noise: &ImageNoise,
    target: &Target,
    focal_over_depth_px_per_m: f64,
) -> f64 {
    match target {
        Target::Dots(grid) => dot_pixel_sigma(noise, focal_over_depth_px_per_m * grid.dot_radius_m),
        Target::Chessboard(_) | Target::Charuco(_) => {
            let (contrast_dn, sigma_dn) = contrast_and_noise_dn(noise, 0.68);
            let to_8_bit = 255.0 / noise.bit_depth.full_scale();
            corner_sigma_px(sigma_dn * to_8_bit, contrast_dn * to_8_bit)
        }
    }
}

/// Sensor levels (0-1 of full scale) of the rendered board's plate and ink under `noise`:
/// `0.5 + contrast (I - 0.5)`, exposed.
fn board_levels(noise: &ImageNoise) -> (f64, f64) {
    let level = |albedo: f64| (0.5 + noise.contrast * (albedo - 0.5)) * noise.exposure;
    let board = PrintedBoard::reference();
    (level(board.plate_albedo), level(board.ink_albedo))
}

/// The rendered board's ink-to-plate contrast in DN, and the noise in DN where shot noise
/// counts as read noise at `shot_level` (0-1 of full scale).
fn contrast_and_noise_dn(noise: &ImageNoise, shot_level: f64) -> (f64, f64) {
    let full = noise.bit_depth.full_scale();
    let (plate, ink) = board_levels(noise);
    let shot_var_dn = noise
        .full_well_e
        .map_or(0.0, |e| shot_level * full * full / e);
    (
        (plate - ink) * full,
        (noise.read_noise_dn.powi(2) + shot_var_dn).sqrt(),
    )
}

/// The dot detector's pixel sigma per coordinate that the README's noise table predicts for
/// `noise` with dots of `dot_radius_px`: the noise-free floor and the read-noise slope scaled to
/// the dot contrast in DN and to the dot size (the centroid's first-order variance grows as
/// `((R + 3) / R)^4` with the 3 px window margin), with photon shot noise as extra read noise
/// at the level [`centroid_shot_level`] weighs the samples by. Blur is not modelled (it changes
/// the error little).
fn dot_pixel_sigma(noise: &ImageNoise, dot_radius_px: f64) -> f64 {
    let radius = dot_radius_px.max(1.0);
    let size = |r: f64| ((r + WINDOW_MARGIN_PX) / r).powi(2);
    let size_factor = size(radius) / size(REFERENCE_DOT_RADIUS_PX);
    let (plate, dot) = board_levels(noise);
    let (contrast_dn, sigma_dn) =
        contrast_and_noise_dn(noise, centroid_shot_level(radius, plate, dot));
    let slope = DETECTOR_PX_PER_DN * 204.0 / contrast_dn * size_factor;
    (DETECTOR_FLOOR_PX.powi(2) + (slope * sigma_dn).powi(2)).sqrt()
}

/// The sensor level (0-1 of full scale) at which uniform noise would move the detector's
/// centroid as much as shot noise does, whose variance is proportional to each sample's level:
/// the mean of the plate and dot levels weighed by each sample's share of the centroid's
/// first-order variance. That share is the squared distance from the centre over the window
/// (the dot of `radius_px` and its 3 px margin of plate), plus the plate ring whose fitted plane
/// the darkness is measured against (its slope moves the centroid by the window's second
/// moment of `I / B`). For the reference dots (11.25 px, plate 0.9, dots 0.1) it is 0.68: the
/// plate counts for more than the dot's dark core (the mean level, 0.5, understates the shot
/// noise's effect by a third).
fn centroid_shot_level(radius_px: f64, plate: f64, dot: f64) -> f64 {
    // Per-axis second moments of a disk of radius r, in units of pi / 4: r^4.
    let inner = radius_px + WINDOW_MARGIN_PX;
    let outer = inner + (2.5f64).max(0.25 * radius_px);
    let (dot4, window4) = (radius_px.powi(4), inner.powi(4));
    let margin4 = window4 - dot4;
    let ring4 = outer.powi(4) - window4;
    // The window's second moment of I / B, which the plane's slope error multiplies.
    let darkness_moment = margin4 + dot4 * dot / plate;
    let plane = darkness_moment * darkness_moment / ring4;
    (plate * (margin4 + plane) + dot * dot4) / (window4 + plane)
}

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
) -> Result<Vec<BoardDetection>, DetectError> {
    let gray = |image: &Gray16| {
        GrayImage::new(
            image.width() as usize,
            image.height() as usize,
            image.as_raw(),
            full_scale as f32,
        )
    };
    let options = DetectorOptions::default();
    match right {
        Some(right) => {
            let found = detect_pair(
                &rig.camera_pair()?,
                &gray(left)?,
                &gray(right)?,
                &board.target,
                &options,
            )?;
            Ok(vec![found.left, found.right])
        }
        None => Ok(vec![detect_board_through(
            &gray(left)?,
            &rig.left,
            &board.target,
            &options,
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
                detected(told, board, view, &exact[station], noise, images)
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
    let options = DetectorOptions::default();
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
        None => detect_board_through(&gray[k], camera, &board.target, &options),
    };
    if view.views == Views::Left {
        let found = find(0, &told.left).map_err(detect)?;
        let points = left_points(&found, &options);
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
        None => detect_pair(&pair, &gray[0], &gray[1], &board.target, &options),
        Some(_) => find(0, pair.left()).and_then(|left| {
            let right = find(1, pair.right())?;
            join_pair(&pair, left, right, &board.target, &options)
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

#[cfg(test)]
mod tests {
    use super::*;

    /// The shot level of the reference dots is the weighed mean the doc states, between the
    /// dot's and the plate's; read noise alone keeps the README noise table's 2 DN figure.
    #[test]
    fn shot_noise_weighs_the_plate_more_than_the_dark_core() {
        let level = centroid_shot_level(REFERENCE_DOT_RADIUS_PX, 0.9, 0.1);
        assert!((level - 0.679).abs() < 0.001, "{level}");
        let read_only = ImageNoise {
            read_noise_dn: 2.0,
            ..ImageNoise::default()
        };
        let sigma = dot_pixel_sigma(&read_only, REFERENCE_DOT_RADIUS_PX);
        assert!((sigma - 0.00545).abs() < 0.00001, "{sigma}");
        // Shot noise adds at the weighed level, not at the mean of plate and dot.
        let shot = ImageNoise {
            full_well_e: Some(1000.0),
            ..read_only
        };
        let with_shot = dot_pixel_sigma(&shot, REFERENCE_DOT_RADIUS_PX);
        let sigma_dn = (4.0 + level * 255.0 * 255.0 / 1000.0_f64).sqrt();
        let expected = (DETECTOR_FLOOR_PX.powi(2) + (DETECTOR_PX_PER_DN * sigma_dn).powi(2)).sqrt();
        assert!(
            (with_shot / expected - 1.0).abs() < 1e-12,
            "{with_shot} vs {expected}"
        );
    }
}

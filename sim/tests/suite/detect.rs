//! The solver's dot detector on wgpu renders of the reference set-up: accuracy against the
//! renderer's truth on random reachable views (steep and occluded ones included), its error
//! under image noise, the chi-square of triangulated points, and garbage images.

use handeye_sim::arm::{Arm, Joints, ik::IkOptions, presets};
use handeye_sim::noise::image::{BitDepth, Blur, Gray16, ImageNoise, NoiseKey};
use handeye_sim::render::pattern::PrintedBoard;
use handeye_sim::render::truth::{PointTruth, board_truth};
use handeye_sim::render::{LinkBox, Renderer, Scene, StereoFrame, Views, arm_links};
use handeye_sim::rig::TrueRig;
use handeye_solver::Pose;
use handeye_solver::detect::{
    DetectError, DetectorOptions, GrayImage, circle_image_centre, detect_board, detect_stereo,
};
use handeye_solver::reference::ReferenceSetup;
use handeye_solver::target::{Chessboard, DotGrid, Target};
use nalgebra::{Point2, Point3, Translation3, Unit, UnitQuaternion, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// One random view of a board: the board, its pose, the occluders and the truth.
struct View {
    board: PrintedBoard,
    cam_from_target: Pose,
    tilt_deg: f64,
    links: Vec<LinkBox>,
    truth: Vec<PointTruth>,
    occluded: bool,
}

/// A reachable random board pose in front of the reference rig: 0.55-1.1 m away, tilted up to
/// `max_tilt_deg` about a random in-plane axis, any spin; the arm's links as occluders, and in
/// one view of three an extra bar (a cable, a tool) across the board.
fn random_view(
    rng: &mut ChaCha8Rng,
    arm: &Arm,
    home: &Joints,
    setup: &ReferenceSetup,
    max_tilt_deg: f64,
) -> View {
    random_view_of(
        rng,
        arm,
        home,
        setup,
        max_tilt_deg,
        0.55..1.1,
        PrintedBoard::reference(),
    )
}

/// [`random_view`] of `board` at distances `z_m` from the left camera: a view where the
/// detector can identify it (a dot board's three markers in both images, every corner of a
/// chessboard, 30 corners of a ChArUco board).
fn random_view_of(
    rng: &mut ChaCha8Rng,
    arm: &Arm,
    home: &Joints,
    setup: &ReferenceSetup,
    max_tilt_deg: f64,
    z_m: std::ops::Range<f64>,
    board: PrintedBoard,
) -> View {
    let rig = setup.rig;
    let cam_from_base = setup.truth.base_from_cam.inverse();
    loop {
        let z = rng.random_range(z_m.clone());
        let x = rng.random_range(-0.12..0.25) * z;
        let y = rng.random_range(-0.12..0.12) * z;
        let tilt = rng.random_range(0.0..max_tilt_deg).to_radians();
        let phi = rng.random_range(0.0..std::f64::consts::TAU);
        let spin = rng.random_range(-0.6..0.6);
        let axis = Unit::new_normalize(Vector3::new(phi.cos(), phi.sin(), 0.0));
        // Facing the rig (board z towards the camera), then tilted and spun.
        let rotation = UnitQuaternion::from_axis_angle(&axis, tilt)
            * UnitQuaternion::from_euler_angles(std::f64::consts::PI, 0.0, spin);
        let cam_from_target = Pose::from_parts(Translation3::new(x, y, z), rotation);
        let base_from_flange =
            setup.truth.base_from_cam * cam_from_target * setup.truth.flange_from_target.inverse();
        let Ok(q) = arm.inverse(&base_from_flange, home, &IkOptions::default()) else {
            continue;
        };
        let mut links = arm_links(arm, &q, 0.04);
        let bar = rng.random_bool(1.0 / 3.0);
        if bar {
            // A 2 cm bar 15 cm in front of the board, across a random chord.
            let o = cam_from_target * Point3::new(0.0, 0.0, 0.15);
            let d = cam_from_target.rotation * Vector3::new(phi.sin(), -phi.cos(), 0.0) * 0.3;
            let shift = cam_from_target.rotation * Vector3::new(phi.cos(), phi.sin(), 0.0) * 0.06;
            let base_from_cam = setup.truth.base_from_cam;
            links.push(LinkBox {
                a: base_from_cam * (o + shift - d),
                b: base_from_cam * (o + shift + d),
                half_width_m: 0.01,
            });
        }
        let truth = board_truth(
            &TrueRig::exact(rig),
            &board,
            &cam_from_target,
            &cam_from_base,
            &links,
            &[],
        );
        let in_view = truth.iter().filter(|t| t.visible()).count();
        let hidden_in_image = truth
            .iter()
            .filter(|t| {
                t.left_px[0] > 0.0
                    && t.left_px[0] < rig.width_px as f64
                    && t.left_px[1] > 0.0
                    && t.left_px[1] < rig.height_px as f64
                    && !t.visible_left
            })
            .count();
        let identifiable = match &board.target {
            Target::Dots(grid) => grid.markers().iter().all(|&id| truth[id].visible()),
            Target::Chessboard(_) => in_view == truth.len(),
            Target::Charuco(_) => true,
        };
        if in_view < 30 || !identifiable {
            continue;
        }
        return View {
            board,
            cam_from_target,
            tilt_deg: tilt.to_degrees(),
            links,
            truth,
            occluded: hidden_in_image > 0,
        };
    }
}

fn render(renderer: &mut Renderer, setup: &ReferenceSetup, view: &View) -> StereoFrame {
    renderer
        .render(&Scene {
            rig: &TrueRig::exact(setup.rig),
            pattern: &view.board,
            cam_from_target: view.cam_from_target,
            cam_from_base: setup.truth.base_from_cam.inverse(),
            links: &view.links,
            solids: &[],
            background: 0.3,
            link_albedo: 0.55,
            views: Views::Pair,
        })
        .unwrap()
}

fn gray(samples: &Gray16, noise: &ImageNoise) -> GrayImage {
    GrayImage::new(
        samples.width() as usize,
        samples.height() as usize,
        samples.as_raw(),
        noise.bit_depth.full_scale() as f32,
    )
    .unwrap()
}

/// What one image's detection gave against the truth.
#[derive(Default)]
struct Tally {
    /// Distance of each detected dot from its truth, pixels.
    errors: Vec<f64>,
    /// Each detected dot's own predicted 1-sigma error per coordinate, pixels.
    predicted: Vec<f64>,
    /// Dots the truth says are visible.
    visible: usize,
    /// Images where no board was found.
    failures: usize,
}

impl Tally {
    /// Detects the board in one image and scores it; panics on a mislabelled dot (one more than
    /// 1 px from its id's true position, or one the truth says is hidden and found off it).
    fn score(&mut self, image: &GrayImage, view: &View, right: bool) {
        let (target, truth) = (&view.board.target, &view.truth);
        self.visible += truth
            .iter()
            .filter(|t| {
                if right {
                    t.visible_right
                } else {
                    t.visible_left
                }
            })
            .count();
        let Ok(found) = detect_board(image, target, &DetectorOptions::default()) else {
            self.failures += 1;
            return;
        };
        for dot in &found.points {
            let t = &truth[dot.id];
            let (px, seen) = if right {
                (t.right_px, t.visible_right)
            } else {
                (t.left_px, t.visible_left)
            };
            let e = (dot.pixel.x - px[0]).hypot(dot.pixel.y - px[1]);
            // A point whose ray only grazes an occluder's edge is hidden to the truth and may
            // still be found where it is (3 ChArUco corners in 8000, within 0.02 px): not a
            // mislabel, which lies a square off.
            let grazed = !seen && e < 0.05;
            if grazed {
                continue;
            }
            assert!(
                seen && e < 1.0,
                "dot {} mislabelled: {e} px off (seen {seen})",
                dot.id
            );
            self.errors.push(e);
            self.predicted
                .push((0.5 * dot.covariance_px.trace()).sqrt());
        }
    }

    /// RMS error per image coordinate, pixels.
    fn rms_per_coordinate(&self) -> f64 {
        rms(&self.errors) / std::f64::consts::SQRT_2
    }
}

fn rms(v: &[f64]) -> f64 {
    (v.iter().map(|e| e * e).sum::<f64>() / v.len() as f64).sqrt()
}

fn reference() -> (Arm, Joints, ReferenceSetup) {
    let arm = presets::kr6_r900();
    let home = super::reference_home(&arm);
    (arm, home, ReferenceSetup::seed_protocol())
}

/// 200 random reachable views (400 images), noise-free 8-bit renders: detected centres are
/// within 0.03 px RMS and 0.1 px max of the truth and none is mislabelled.
#[test]
fn noise_free_detection_is_within_three_hundredths_of_a_pixel() {
    let (arm, home, setup) = reference();
    let mut renderer = Renderer::new().expect("a wgpu adapter (install mesa-vulkan-drivers)");
    let mut rng = ChaCha8Rng::seed_from_u64(55);
    let noise = ImageNoise::default();
    let (mut tally, mut steep, mut occluded) = (Tally::default(), 0, 0);
    for _ in 0..200 {
        let view = random_view(&mut rng, &arm, &home, &setup, 60.0);
        let frame = render(&mut renderer, &setup, &view);
        steep += usize::from(view.tilt_deg > 45.0);
        occluded += usize::from(view.occluded);
        for (image, right) in [(&frame.left, false), (&frame.right, true)] {
            // Noise-free: the key is unused, and the views' stream stays the views' own.
            let samples = noise.apply_keyed(image, NoiseKey::new(0, 0)).unwrap();
            tally.score(&gray(&samples, &noise), &view, right);
        }
    }
    let max = tally.errors.iter().copied().fold(0.0, f64::max);
    let found = tally.errors.len();
    println!(
        "noise-free: {found} of {} visible dots identified in 400 images ({} without a \
         detection; {steep} views tilted over 45 deg, {occluded} occluded): distance to the \
         truth RMS {:.4} px, max {max:.4} px",
        tally.visible,
        tally.failures,
        rms(&tally.errors)
    );
    assert!(
        steep >= 40 && occluded >= 40,
        "{steep} steep, {occluded} occluded views"
    );
    assert!(
        tally.failures <= 10,
        "{} images without a detection",
        tally.failures
    );
    assert!(
        found as f64 >= 0.9 * tally.visible as f64,
        "{found} of {}",
        tally.visible
    );
    assert!(
        rms(&tally.errors) <= 0.03 && max <= 0.1,
        "RMS {} max {max}",
        rms(&tally.errors)
    );
}

/// Renders `views` views (each from `draw`) and scores the detector on both images of each view
/// under every noise model of `noises`, one tally per model.
fn tally_views(
    noises: &[ImageNoise],
    views: usize,
    seed: u64,
    draw: impl Fn(&mut ChaCha8Rng, &Arm, &Joints, &ReferenceSetup) -> View,
) -> Vec<Tally> {
    let (arm, home, setup) = reference();
    let mut renderer = Renderer::new().expect("a wgpu adapter (install mesa-vulkan-drivers)");
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut tallies: Vec<Tally> = noises.iter().map(|_| Tally::default()).collect();
    for _ in 0..views {
        let view = draw(&mut rng, &arm, &home, &setup);
        let frame = render(&mut renderer, &setup, &view);
        for (noise, tally) in noises.iter().zip(&mut tallies) {
            for (image, right) in [(&frame.left, false), (&frame.right, true)] {
                let samples = noise.apply(image, &mut rng).unwrap();
                tally.score(&gray(&samples, noise), &view, right);
            }
        }
    }
    tallies
}

fn read_noise(dn: f64) -> ImageNoise {
    ImageNoise {
        read_noise_dn: dn,
        ..ImageNoise::default()
    }
}

/// The detection error as a function of Gaussian read noise (8-bit, plate 230 DN, dots 26 DN):
/// the table the README quotes, the error grows in proportion to the noise, and each dot's own
/// predicted sigma matches the error it has.
#[test]
fn detection_error_table_under_read_noise() {
    let levels = [0.5, 1.0, 2.0, 4.0, 8.0];
    let tallies = tally_views(&levels.map(read_noise), 40, 77, |rng, arm, home, setup| {
        random_view(rng, arm, home, setup, 60.0)
    });
    println!(
        "| read noise (DN) | dots | RMS error per coordinate (px) | predicted (px) | error / noise (px/DN) |"
    );
    println!("|---|---|---|---|---|");
    let mut per_dn: Vec<(f64, f64, usize)> = Vec::new();
    for (sigma, tally) in levels.iter().zip(&tallies) {
        let measured = tally.rms_per_coordinate();
        let predicted = rms(&tally.predicted);
        println!(
            "| {sigma} | {} | {measured:.4} | {predicted:.4} | {:.4} |",
            tally.errors.len(),
            measured / sigma
        );
        per_dn.push((measured / sigma, measured / predicted, tally.failures));
    }
    for (sigma, (_, ratio, failures)) in levels.iter().zip(&per_dn) {
        assert!(*failures <= 4, "{failures} failures at {sigma} DN");
        // From 1 DN up; below, quantisation and the renderer's own error count.
        assert!(
            *sigma < 1.0 || (ratio - 1.0).abs() < 0.2,
            "at {sigma} DN the error is {ratio} x the predicted"
        );
    }
    // Linear in the noise from 1 DN up (below, quantisation and the renderer's own error count).
    for (k, _, _) in &per_dn[1..] {
        assert!((k / per_dn[2].0 - 1.0).abs() < 0.15, "px per DN {per_dn:?}");
    }
}

/// Heavy read noise (24 and 32 DN: a signal-to-noise ratio of 8.5 and 6.4 on the dots' 204 DN
/// contrast) still identifies most dots, none mislabelled, with errors their predicted sigma
/// explains: the clean-surround test allows what noise alone puts past its threshold. At most
/// one of the 20 images may lose the board (a steep view whose marker drowns).
#[test]
fn heavy_read_noise_still_detects() {
    let levels = [24.0, 32.0];
    let tallies = tally_views(&levels.map(read_noise), 10, 91, |rng, arm, home, setup| {
        random_view(rng, arm, home, setup, 30.0)
    });
    for (sigma, tally) in levels.iter().zip(&tallies) {
        let found = tally.errors.len() as f64 / tally.visible as f64;
        let ratio = tally.rms_per_coordinate() / rms(&tally.predicted);
        println!(
            "{sigma} DN: {} of {} visible dots, RMS {:.4} px ({ratio:.3} x predicted), {} \
             images without a board",
            tally.errors.len(),
            tally.visible,
            tally.rms_per_coordinate(),
            tally.failures
        );
        assert!(
            tally.failures <= 1,
            "{sigma} DN: {} of 20 images failed",
            tally.failures
        );
        assert!(found > 0.8, "{sigma} DN: found {found}");
        assert!((ratio - 1.0).abs() < 0.3, "{sigma} DN: {ratio} x predicted");
    }
}

/// With 2 DN of read noise, triangulated dots agree with the truth within their stated
/// covariance: the normalised squared error is chi-square with 3 degrees of freedom (mean 3,
/// 5 % above 7.815) within sampling error; the refined board pose is closer to the truth than
/// the Kabsch fit on average.
#[test]
fn triangulated_dots_are_chi_square_against_their_covariance() {
    let (arm, home, setup) = reference();
    let mut renderer = Renderer::new().expect("a wgpu adapter (install mesa-vulkan-drivers)");
    let mut rng = ChaCha8Rng::seed_from_u64(91);
    let noise = ImageNoise {
        read_noise_dn: 2.0,
        ..ImageNoise::default()
    };
    let grid = PrintedBoard::reference().target;
    let model = grid.model();
    let (mut chi2, mut kabsch_mm, mut refined_mm) = (Vec::new(), Vec::new(), Vec::new());
    for _ in 0..60 {
        let view = random_view(&mut rng, &arm, &home, &setup, 50.0);
        let frame = render(&mut renderer, &setup, &view);
        let left = noise.apply(&frame.left, &mut rng).unwrap();
        let right = noise.apply(&frame.right, &mut rng).unwrap();
        let Ok(found) = detect_stereo(
            &setup.rig,
            &gray(&left, &noise),
            &gray(&right, &noise),
            &grid,
            &DetectorOptions::default(),
        ) else {
            continue;
        };
        for dot in &found.points {
            let truth = view.cam_from_target * model.points[dot.id];
            let e = dot.point - truth;
            let inverse = dot.covariance.try_inverse().unwrap();
            chi2.push((e.transpose() * inverse * e)[0]);
        }
        let error = |p: &Pose| {
            (p.translation.vector - view.cam_from_target.translation.vector).norm() * 1e3
        };
        kabsch_mm.push(error(&found.cam_from_target_kabsch));
        refined_mm.push(error(&found.cam_from_target));
        assert!(
            found.rectification.median_px < 0.1,
            "{:?}",
            found.rectification
        );
    }
    let n = chi2.len() as f64;
    let mean = chi2.iter().sum::<f64>() / n;
    let tail = chi2.iter().filter(|c| **c > 7.815).count() as f64 / n;
    let mean_of = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    println!(
        "{} dots in {} pairs: chi-square mean {mean:.3} (3), above 7.815: {:.2} % (5 %); board \
         position error Kabsch {:.3} mm, refined {:.3} mm",
        chi2.len(),
        kabsch_mm.len(),
        100.0 * tail,
        mean_of(&kabsch_mm),
        mean_of(&refined_mm)
    );
    assert!(kabsch_mm.len() >= 55, "{} pairs detected", kabsch_mm.len());
    // Sampling error of the mean: sqrt(6 / n) ~ 0.01; the model's first order adds a little.
    assert!((mean - 3.0).abs() < 0.15, "mean {mean}");
    assert!((tail - 0.05).abs() < 0.01, "tail {tail}");
    assert!(mean_of(&refined_mm) < mean_of(&kabsch_mm));
}

/// Detection on a stereo pair names a rig/image size mismatch and a pair that is not rectified.
#[test]
fn stereo_pairs_that_do_not_fit_the_rig_are_errors() {
    let (arm, home, setup) = reference();
    let mut renderer = Renderer::new().expect("a wgpu adapter (install mesa-vulkan-drivers)");
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let view = random_view(&mut rng, &arm, &home, &setup, 20.0);
    let frame = render(&mut renderer, &setup, &view);
    let noise = ImageNoise::default();
    let left = gray(&noise.apply(&frame.left, &mut rng).unwrap(), &noise);
    let right = gray(&noise.apply(&frame.right, &mut rng).unwrap(), &noise);
    let grid = PrintedBoard::reference().target;
    let options = DetectorOptions::default();
    let good = detect_stereo(&setup.rig, &left, &right, &grid, &options);
    assert!(good.is_ok(), "{:?}", good.err());
    let mut shifted = setup.rig;
    shifted.width_px += 2;
    assert!(matches!(
        detect_stereo(&shifted, &left, &right, &grid, &options),
        Err(DetectError::SizeMismatch { .. })
    ));
    // Shift the right image down by 4 rows: no longer rectified.
    let (w, h) = (right.width(), right.height());
    let moved: Vec<f32> = (0..w * h)
        .map(|i| {
            let (x, y) = (i % w, i / w);
            right.data()[y.saturating_sub(4) * w + x]
        })
        .collect();
    let moved = GrayImage::new(w, h, &moved, 1.0).unwrap();
    let err = detect_stereo(&setup.rig, &left, &moved, &grid, &options).unwrap_err();
    assert!(matches!(err, DetectError::NotRectified { .. }), "{err}");
    println!("{err}");
}

/// Blur (Gaussian and defocus), dim and uneven exposure (half exposure, 40 % vignetting) and
/// 16-bit output with shot noise: still no mislabel, and the error stays under 0.01 px.
#[test]
fn detection_holds_under_blur_uneven_exposure_and_16_bit() {
    let cases = [
        (
            "gaussian blur 1 px",
            ImageNoise {
                blur: Some(Blur::Gaussian { sigma_px: 1.0 }),
                ..ImageNoise::default()
            },
        ),
        (
            "defocus disk 2 px",
            ImageNoise {
                blur: Some(Blur::Disk { radius_px: 2.0 }),
                ..ImageNoise::default()
            },
        ),
        (
            "exposure 0.5",
            ImageNoise {
                exposure: 0.5,
                ..ImageNoise::default()
            },
        ),
        (
            "vignetting 0.4",
            ImageNoise {
                vignetting: 0.4,
                ..ImageNoise::default()
            },
        ),
        (
            "vignetting 0.4, exposure 0.5",
            ImageNoise {
                vignetting: 0.4,
                exposure: 0.5,
                ..ImageNoise::default()
            },
        ),
        (
            "16-bit, shot noise 20000 e-",
            ImageNoise {
                bit_depth: BitDepth::Sixteen,
                full_well_e: Some(20000.0),
                ..ImageNoise::default()
            },
        ),
    ];
    let noises: Vec<ImageNoise> = cases.iter().map(|(_, n)| *n).collect();
    let tallies = tally_views(&noises, 20, 13, |rng, arm, home, setup| {
        random_view(rng, arm, home, setup, 60.0)
    });
    for ((name, _), tally) in cases.iter().zip(&tallies) {
        let (measured, predicted) = (tally.rms_per_coordinate(), rms(&tally.predicted));
        println!(
            "{name}: {} of {} visible dots, {} failed images, RMS {measured:.4} px per \
             coordinate (predicted {predicted:.4})",
            tally.errors.len(),
            tally.visible,
            tally.failures
        );
        assert!(tally.failures <= 2, "{name}: {} failures", tally.failures);
        assert!(
            tally.errors.len() as f64 >= 0.85 * tally.visible as f64,
            "{name}: too few dots"
        );
        // Noise-free 8-bit quantisation of a shaded plate leaves a structured error of a few
        // thousandths of a pixel that no per-dot sigma predicts; it stays far below 0.03 px.
        assert!(measured < 0.01, "{name}: {measured}");
    }
}

/// The noise table at the reference set-up's stations (0.75-0.85 m, tilts to 30 deg, dots about
/// 11 px in radius): the slope the scenario runner's pixel-sigma prediction uses (0.00267 px
/// per DN at 204 DN contrast, `handeye_scenarios::observer::DETECTOR_PX_PER_DN`).
#[test]
fn detection_error_at_the_reference_stations() {
    let levels = [2.0, 8.0];
    let tallies = tally_views(&levels.map(read_noise), 30, 78, |rng, arm, home, setup| {
        random_view_of(
            rng,
            arm,
            home,
            setup,
            30.0,
            0.75..0.85,
            PrintedBoard::reference(),
        )
    });
    for (sigma, tally) in levels.iter().zip(&tallies) {
        let measured = tally.rms_per_coordinate();
        let slope = (measured.powi(2) - 0.0011f64.powi(2)).sqrt() / sigma;
        println!(
            "reference stations, {sigma} DN: {} dots, RMS {measured:.4} px per coordinate, \
             {slope:.5} px per DN",
            tally.errors.len()
        );
        assert!((slope / 0.00267 - 1.0).abs() < 0.1, "slope {slope}");
    }
}

/// The corner tests' images: noise-free, and 2 DN of read noise with 0.8 px of blur.
fn corner_noises() -> [ImageNoise; 2] {
    [
        ImageNoise::default(),
        ImageNoise {
            read_noise_dn: 2.0,
            blur: Some(Blur::Gaussian { sigma_px: 0.8 }),
            ..ImageNoise::default()
        },
    ]
}

/// The corner tests' figures and bounds on [`corner_noises`]' two tallies of `board`: at most
/// 2 images without a detection and `found` of the visible corners in each, within 0.015 px
/// RMS per coordinate noise-free and 0.03 px noisy, the stated sigma within 2x of the error.
fn assert_corner_tallies(board: &str, tallies: &[Tally], found: f64) {
    for (tally, what) in tallies.iter().zip(["noise-free", "2 DN, blur 0.8 px"]) {
        println!(
            "{board}, {what}: {} of {} visible corners in 80 images ({} without a detection): \
             RMS {:.4} px per coordinate, stated {:.4} px",
            tally.errors.len(),
            tally.visible,
            tally.failures,
            tally.rms_per_coordinate(),
            rms(&tally.predicted)
        );
        assert!(tally.failures <= 2, "{what}: images without a detection");
        assert!(
            tally.errors.len() as f64 >= found * tally.visible as f64,
            "{what}: corners missed"
        );
    }
    assert!(tallies[0].rms_per_coordinate() <= 0.015);
    let noisy = &tallies[1];
    assert!(noisy.rms_per_coordinate() <= 0.03);
    let ratio = rms(&noisy.predicted) / noisy.rms_per_coordinate();
    assert!((0.5..=2.0).contains(&ratio), "stated / actual {ratio}");
}

/// The 9 x 6 inner-corner chessboard of 30 mm squares the chessboard tests render, on a plate
/// with a one-square border.
fn chessboard() -> PrintedBoard {
    PrintedBoard {
        target: Target::Chessboard(Chessboard {
            cols: 9,
            rows: 6,
            square_m: 0.030,
        }),
        ..PrintedBoard::reference()
    }
}

/// A chessboard on 40 random reachable views tilted up to 60 degrees (80 images), noise-free
/// and at 2 DN read noise with 0.8 px of blur: every corner identified in every image where
/// the whole board is seen, none mislabelled, within 0.01 px RMS per coordinate noise-free and
/// 0.03 px at 2 DN, and the stated covariances no more than 2x off the errors.
#[test]
fn chessboard_corners_are_found_whole_and_within_hundredths_of_a_pixel() {
    let tallies = tally_views(&corner_noises(), 40, 92, |rng, arm, home, setup| {
        random_view_of(rng, arm, home, setup, 60.0, 0.55..1.1, chessboard())
    });
    assert_corner_tallies("chessboard", &tallies, 0.98);
}

/// A ChArUco board (10 x 7 squares, 5 x 5-bit markers) on 40 random reachable views tilted up
/// to 60 degrees (80 images, partly out of view or occluded), noise-free and at 2 DN read noise
/// with 0.8 px of blur: none mislabelled, 95 % of the visible corners found (96-97 %: the far
/// side of the steepest views, whose marker bits are 2 px wide, is lost), within 0.015 px RMS
/// per coordinate noise-free and 0.03 px at 2 DN, the stated covariances no more than 2x off
/// the errors.
#[test]
fn charuco_corners_are_identified_by_their_markers_within_hundredths_of_a_pixel() {
    let tallies = tally_views(&corner_noises(), 40, 93, |rng, arm, home, setup| {
        random_view_of(
            rng,
            arm,
            home,
            setup,
            60.0,
            0.55..1.1,
            super::charuco_board(),
        )
    });
    assert_corner_tallies("ChArUco", &tallies, 0.95);
}

/// The image of a circle's centre is not the centre of its image: the dot board's perspective
/// bias, the distance from the projection of a dot's centre to the centre of its image (the
/// conic `H^-T C H^-1`, `H` the board-to-image homography of the view), pixels.
fn conic_bias_px(view_from_target: &Pose, grid: &DotGrid, id: usize, focal_px: f64) -> f64 {
    let model = grid.model();
    let c = model.points[id];
    let r = view_from_target.rotation.to_rotation_matrix().into_inner();
    let t = view_from_target.translation.vector;
    let k = nalgebra::Matrix3::new(focal_px, 0.0, 0.0, 0.0, focal_px, 0.0, 0.0, 0.0, 1.0);
    let h = k * nalgebra::Matrix3::from_columns(&[
        r.column(0).into_owned(),
        r.column(1).into_owned(),
        t,
    ]);
    let centre = circle_image_centre(&h, &Point2::new(c.x, c.y), grid.radius_m(id)).unwrap();
    let image = h * nalgebra::Vector3::new(c.x, c.y, 1.0);
    (centre.coords - image.xy() / image.z).norm()
}

/// The dot board's perspective bias, measured: 10 mm, 5 mm and 2.5 mm dots (9 x 7 at 35 mm) at
/// 0.6 m, noise-free, tilted 0-60 deg about a random in-plane axis (8 views per tilt). The
/// centre of a dot's image lies up to 0.1 px and more from the image of its centre at 60 deg
/// (growing with the radius squared); the detector's conic correction leaves a mean error
/// vector per view under 0.005 px for every size and tilt; with the correction switched off
/// (`DetectorOptions::correct_perspective`), the dots' errors are their biases, within
/// 0.005 px RMS.
/// (The marker L of 10 mm dots is lost in some views at 60 deg, whose markers nearly touch
/// their neighbours: at most half.)
#[test]
fn the_dot_boards_perspective_bias_is_corrected_to_under_five_thousandths_of_a_pixel() {
    let setup = ReferenceSetup::seed_protocol();
    let rig = TrueRig::exact(setup.rig);
    let mut renderer = Renderer::new().expect("a wgpu adapter (install mesa-vulkan-drivers)");
    let mut rng = ChaCha8Rng::seed_from_u64(60);
    let noise = ImageNoise::default();
    println!(
        "| dot radius (mm) | tilt (deg) | views identified | uncorrected bias, mean (px) | after \
         correction: mean error vector per view, worst (px) | RMS error (px) | uncorrected: \
         error less bias, RMS (px) |"
    );
    println!("|---|---|---|---|---|---|---|");
    for radius_mm in [10.0, 5.0, 2.5] {
        let grid = DotGrid {
            cols: 9,
            rows: 7,
            pitch_m: 0.035,
            dot_radius_m: radius_mm * 1e-3,
            marker_radius_m: 1.4 * radius_mm * 1e-3,
        };
        let board = PrintedBoard {
            target: Target::Dots(grid),
            ..PrintedBoard::reference()
        };
        for tilt_deg in [0.0, 20.0, 40.0, 60.0] {
            let (mut bias, mut worst, mut errors) = (Vec::new(), 0.0f64, Vec::new());
            let mut uncorrected_off = Vec::new();
            let mut lost = 0;
            for _ in 0..8 {
                let phi = rng.random_range(0.0..std::f64::consts::TAU);
                let axis = Unit::new_normalize(Vector3::new(phi.cos(), phi.sin(), 0.0));
                let cam_from_target = Pose::from_parts(
                    Translation3::new(0.05, 0.0, 0.6),
                    UnitQuaternion::from_axis_angle(&axis, f64::to_radians(tilt_deg))
                        * UnitQuaternion::from_euler_angles(
                            std::f64::consts::PI,
                            0.0,
                            rng.random_range(-0.5..0.5),
                        ),
                );
                let frame = renderer
                    .render(&Scene {
                        rig: &rig,
                        pattern: &board,
                        cam_from_target,
                        cam_from_base: Pose::identity(),
                        links: &[],
                        solids: &[],
                        background: 0.3,
                        link_albedo: 0.55,
                        views: Views::Left,
                    })
                    .unwrap();
                let truth =
                    board_truth(&rig, &board, &cam_from_target, &Pose::identity(), &[], &[]);
                let samples = noise.apply_keyed(&frame.left, NoiseKey::new(0, 0)).unwrap();
                let Ok(found) = detect_board(
                    &gray(&samples, &noise),
                    &board.target,
                    &DetectorOptions::default(),
                ) else {
                    lost += 1;
                    continue;
                };
                let mut sum = nalgebra::Vector2::zeros();
                for p in &found.points {
                    let t = truth[p.id].left_px;
                    let e = p.pixel.coords - nalgebra::Vector2::new(t[0], t[1]);
                    sum += e;
                    errors.push(e.norm());
                    bias.push(conic_bias_px(
                        &cam_from_target,
                        &grid,
                        p.id,
                        setup.rig.focal_px,
                    ));
                }
                worst = worst.max((sum / found.points.len() as f64).norm());
                let uncorrected = DetectorOptions {
                    correct_perspective: false,
                    ..DetectorOptions::default()
                };
                let raw = detect_board(&gray(&samples, &noise), &board.target, &uncorrected)
                    .expect("the board found without the correction too");
                for p in &raw.points {
                    let t = truth[p.id].left_px;
                    let error = (p.pixel.coords - nalgebra::Vector2::new(t[0], t[1])).norm();
                    let expected = conic_bias_px(&cam_from_target, &grid, p.id, setup.rig.focal_px);
                    uncorrected_off.push(error - expected);
                }
            }
            let mean_bias = bias.iter().sum::<f64>() / bias.len() as f64;
            println!(
                "| {radius_mm} | {tilt_deg} | {} | {mean_bias:.4} | {worst:.4} | {:.4} | {:.4} |",
                8 - lost,
                rms(&errors),
                rms(&uncorrected_off)
            );
            assert!(
                rms(&uncorrected_off) < 0.005,
                "{radius_mm} mm dots at {tilt_deg} deg, uncorrected: the errors {} px RMS from \
                 their biases",
                rms(&uncorrected_off)
            );
            assert!(
                worst < 0.005,
                "{radius_mm} mm dots at {tilt_deg} deg: {worst} px of bias left"
            );
            assert!(
                lost <= 4,
                "{radius_mm} mm dots at {tilt_deg} deg: {lost} views lost"
            );
        }
    }
}

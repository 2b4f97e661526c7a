//! The wgpu renderer against analytic references; image noise statistics; ground truth.

use handeye_sim::noise::image::{BitDepth, Blur, ImageNoise};
use handeye_sim::render::pattern::PrintedBoard;
use handeye_sim::render::truth::board_truth;
use handeye_sim::render::{LinkBox, RadianceImage, RenderError, Renderer, Scene, SolidBox, Views};
use handeye_sim::rig::{Camera, LensError, RigError, TrueRig};
use handeye_solver::{Pose, StereoRig};
use nalgebra::{Point3, Translation3, UnitQuaternion, Vector3};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// A small rig with an odd width (401 px: rows need padding to 256 bytes on readback).
fn small_rig() -> StereoRig {
    StereoRig {
        focal_px: 420.0,
        left_cx_px: 205.0,
        right_cx_px: 195.0,
        cy_px: 150.0,
        baseline_m: 0.15,
        width_px: 401,
        height_px: 300,
    }
}

fn tilted_board() -> Pose {
    Pose::from_parts(
        Translation3::new(0.06, 0.01, 0.85),
        UnitQuaternion::from_euler_angles(std::f64::consts::PI + 0.5, 0.35, 0.2),
    )
}

fn save_gray(path: &std::path::Path, values: &[f64], w: u32, h: u32, scale: f64) {
    let img = image::GrayImage::from_fn(w, h, |x, y| {
        image::Luma([(values[(y * w + x) as usize] * scale)
            .round()
            .clamp(0.0, 255.0) as u8])
    });
    img.save(path).unwrap();
}

/// A rendered board (left and right) matches the analytic reference (16 x 16 exact rays per
/// pixel, f64) within 0.5 DN RMS and 16 DN at worst (8-bit scale); on failure
/// `target/golden/board-{left,right}-actual.png` and `-difference.png` are written.
#[test]
fn rendered_board_matches_the_analytic_reference() {
    matches_the_analytic_reference(&TrueRig::exact(small_rig()), "board");
}

/// The small rig with a `plumb_bob` lens on its left camera (barrel, tangential terms, k3).
fn bent_small_rig() -> TrueRig {
    let mut rig = handeye_solver::Rig::from(small_rig());
    rig.left.lens = handeye_solver::camera::Lens::from_coefficients(
        "plumb_bob",
        &[-0.18, 0.06, 0.002, -0.0015, -0.01],
    )
    .unwrap();
    TrueRig::exact(rig)
}

/// A chessboard (9 x 6 inner corners of 30 mm squares, a one-square border) the same, through
/// an ideal pinhole pair and through the distorted lenses of the rig test below.
#[test]
fn rendered_chessboard_matches_the_analytic_reference() {
    use handeye_solver::target::{Chessboard, Target};
    let chessboard = PrintedBoard {
        target: Target::Chessboard(Chessboard {
            cols: 9,
            rows: 6,
            square_m: 0.030,
        }),
        ..PrintedBoard::reference()
    };
    matches_the_analytic_reference_of(&TrueRig::exact(small_rig()), "chessboard", &chessboard);
    matches_the_analytic_reference_of(&bent_small_rig(), "bent-chessboard", &chessboard);
}

/// A ChArUco board (6 x 4 squares of 50 mm, 40 mm markers of OpenCV's `DICT_4X4_50`: marker
/// cells of 3 px in these 400 x 300 images, as the coverage needs one cell edge per pixel and
/// axis) the same, through an ideal pinhole pair and through a distorted lens: the markers'
/// bits are drawn where the CPU reference inks them. The worst pixel may reach 20 DN (16.1
/// measured, a chessboard's 14.4): cells of 3 px put more cell corners, where the separable
/// weighing of the four cells about one approximates a sheared footprint, under the pixels.
#[test]
fn rendered_charuco_board_matches_the_analytic_reference() {
    use handeye_solver::target::{Charuco, MarkerDictionary, Target};
    let board = PrintedBoard {
        target: Target::Charuco(Charuco {
            squares_x: 6,
            squares_y: 4,
            square_m: 0.050,
            marker_m: 0.040,
            dictionary: MarkerDictionary::named("DICT_4X4_50").unwrap(),
        }),
        ..PrintedBoard::reference()
    };
    matches_the_analytic_reference_within(&TrueRig::exact(small_rig()), "charuco", &board, 20.0);
    matches_the_analytic_reference_within(&bent_small_rig(), "bent-charuco", &board, 20.0);
}

/// The same through distorted lenses (barrel left, pincushion right) and a right camera
/// turned from its rectified orientation: the renderer bends what the rays bend.
#[test]
fn a_miscalibrated_rig_renders_as_its_rays_see() {
    let rig = TrueRig::new(
        &small_rig().into(),
        &RigError {
            right_rotation_rad: Vector3::new(2e-3, -1e-3, 1.5e-3),
            left_lens: LensError {
                k1: -0.12,
                k2: 0.03,
                ..LensError::default()
            },
            right_lens: LensError {
                k1: 0.08,
                k2: -0.01,
                ..LensError::default()
            },
            ..RigError::default()
        },
    )
    .unwrap();
    matches_the_analytic_reference(&rig, "bent-board");
}

/// Every lens model the solver knows, drawn as its rays see: a `plumb_bob` lens with
/// tangential terms and k3 and fx != fy on the left beside a `rational_polynomial` one on the
/// right, then an `equidistant` (fisheye) pair, verged by 3 deg.
#[test]
fn every_lens_model_renders_as_its_rays_see() {
    use handeye_solver::Rig;
    use handeye_solver::camera::Lens;
    let lens =
        |model: &str, coefficients: &[f64]| Lens::from_coefficients(model, coefficients).unwrap();
    for (label, left, right) in [
        (
            "brown-rational",
            lens("plumb_bob", &[-0.18, 0.06, 0.002, -0.0015, -0.01]),
            lens(
                "rational_polynomial",
                &[0.3, -0.1, -0.001, 0.002, 0.01, 0.45, -0.08, 0.02],
            ),
        ),
        (
            "fisheye",
            lens("equidistant", &[-0.02, 0.01, -0.004, 0.001]),
            lens("equidistant", &[0.03, -0.01, 0.002, 0.0]),
        ),
    ] {
        let mut rig = Rig::from(small_rig());
        rig.left.lens = left;
        rig.left.intrinsics.fy_px = 431.0;
        let right_camera = rig.right.as_mut().unwrap();
        right_camera.camera.lens = right;
        right_camera.right_from_left = Pose::from_parts(
            Translation3::new(-0.15, 0.002, 0.004),
            UnitQuaternion::from_euler_angles(0.002, 3f64.to_radians(), -0.001),
        );
        matches_the_analytic_reference(&TrueRig::exact(rig), label);
    }
}

fn matches_the_analytic_reference(rig: &TrueRig, label: &str) {
    matches_the_analytic_reference_of(rig, label, &PrintedBoard::reference());
}

fn matches_the_analytic_reference_of(rig: &TrueRig, label: &str, pattern: &PrintedBoard) {
    matches_the_analytic_reference_within(rig, label, pattern, 16.0);
}

/// [`matches_the_analytic_reference_of`] with `max_dn` as the worst pixel's bound (0.5 DN RMS
/// still).
fn matches_the_analytic_reference_within(
    rig: &TrueRig,
    label: &str,
    pattern: &PrintedBoard,
    max_dn: f64,
) {
    let mut renderer = Renderer::new().expect("a wgpu adapter (install mesa-vulkan-drivers)");
    let scene = Scene {
        rig,
        pattern,
        cam_from_target: tilted_board(),
        cam_from_base: Pose::identity(),
        links: &[],
        solids: &[],
        background: 0.3,
        link_albedo: 0.5,
        views: Views::Pair,
    };
    let frame = renderer.render(&scene).unwrap();
    let (width_px, height_px) = rig.image_size();
    let views = [
        ("left", &frame.left, Camera::Left),
        ("right", &frame.right, Camera::Right),
    ];
    for (name, image, camera) in views {
        let reference = pattern.reference_image(rig, &scene.cam_from_target, camera, 16, 0.3);
        let diff: Vec<f64> = image
            .data
            .iter()
            .zip(&reference)
            .map(|(a, b)| (f64::from(*a) - b) * 255.0)
            .collect();
        let rms = (diff.iter().map(|d| d * d).sum::<f64>() / diff.len() as f64).sqrt();
        let max = diff.iter().fold(0.0f64, |m, d| m.max(d.abs()));
        println!("{label} {name}: {rms:.3} DN RMS, {max:.2} DN max against the analytic reference");
        if rms > 0.5 || max > max_dn {
            let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../target/golden");
            std::fs::create_dir_all(&dir).unwrap();
            let actual: Vec<f64> = image.data.iter().map(|v| f64::from(*v)).collect();
            save_gray(
                &dir.join(format!("{label}-{name}-actual.png")),
                &actual,
                width_px,
                height_px,
                255.0,
            );
            save_gray(
                &dir.join(format!("{label}-{name}-expected.png")),
                &reference,
                width_px,
                height_px,
                255.0,
            );
            let abs: Vec<f64> = diff.iter().map(|d| d.abs()).collect();
            save_gray(
                &dir.join(format!("{label}-{name}-difference.png")),
                &abs,
                width_px,
                height_px,
                8.0,
            );
            panic!(
                "{label} {name}: {rms:.3} DN RMS, {max:.1} DN max; images in {}",
                dir.display()
            );
        }
    }
}

/// A link box between the camera and the board hides the dots behind it, in the image and in
/// the ground truth alike; so does a fixed box of the cell (a `SolidBox`) of the same shape.
#[test]
fn links_and_fixed_boxes_occlude_the_board_consistently() {
    let rig = TrueRig::exact(small_rig());
    let pattern = PrintedBoard::reference();
    let cam_from_target = tilted_board();
    // A bar across the view, 0.3 m in front of the camera (camera frame = base frame here).
    let links = [LinkBox {
        a: Point3::new(-0.3, 0.0, 0.45),
        b: Point3::new(0.3, 0.0, 0.45),
        half_width_m: 0.02,
    }];
    let bar = [SolidBox {
        base_from_box: Pose::translation(0.0, 0.0, 0.45),
        half_extents_m: Vector3::new(0.32, 0.02, 0.02),
    }];
    let truth_of = |links: &[LinkBox], solids: &[SolidBox]| {
        board_truth(
            &rig,
            &pattern,
            &cam_from_target,
            &Pose::identity(),
            links,
            solids,
        )
    };
    let mut renderer = Renderer::new().unwrap();
    for (links, solids) in [(&links[..], &[][..]), (&[][..], &bar[..])] {
        let truth = truth_of(links, solids);
        let hidden: Vec<_> = truth.iter().filter(|t| !t.visible_left).collect();
        let seen: Vec<_> = truth.iter().filter(|t| t.visible_left).collect();
        assert!(
            !hidden.is_empty() && seen.len() > 40,
            "{} hidden",
            hidden.len()
        );
        let frame = renderer
            .render(&Scene {
                rig: &rig,
                pattern: &pattern,
                cam_from_target,
                cam_from_base: Pose::identity(),
                links,
                solids,
                background: 0.3,
                link_albedo: 0.5,
                views: Views::Pair,
            })
            .unwrap();
        // At a hidden dot's centre the image shows the bar (shaded box), at a seen one the dot.
        for t in &hidden {
            let v = frame
                .left
                .at(t.left_px[0].round() as u32, t.left_px[1].round() as u32);
            assert!((v - 0.5).abs() < 0.15, "hidden dot {} shows {v}", t.id);
        }
        for t in seen
            .iter()
            .filter(|t| t.left_px[1] < 100.0 || t.left_px[1] > 200.0)
        {
            let v = frame
                .left
                .at(t.left_px[0].round() as u32, t.left_px[1].round() as u32);
            assert!(v < 0.2, "visible dot {} shows {v}", t.id);
        }
    }
    // The same box as a link and as a fixed box hides the same dots.
    let visible = |links: &[LinkBox], solids: &[SolidBox]| -> Vec<bool> {
        truth_of(links, solids)
            .iter()
            .map(|t| t.visible_left)
            .collect()
    };
    assert_eq!(visible(&links, &[]), visible(&[], &bar));
}

fn flat(value: f32, w: u32, h: u32) -> RadianceImage {
    RadianceImage {
        width: w,
        height: h,
        data: vec![value; (w * h) as usize],
    }
}

fn stats(img: &handeye_sim::noise::image::Gray16) -> (f64, f64) {
    let v: Vec<f64> = img.pixels().map(|p| f64::from(p[0])).collect();
    let mean = v.iter().sum::<f64>() / v.len() as f64;
    let var = v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (v.len() - 1) as f64;
    (mean, var)
}

/// Flat patches have the mean and variance each noise model claims (quantisation adds 1/12 DN^2).
#[test]
fn noise_models_have_their_stated_statistics() {
    let mut rng = ChaCha8Rng::seed_from_u64(4);
    let patch = flat(0.5, 256, 256);
    let read = ImageNoise {
        read_noise_dn: 3.0,
        ..Default::default()
    };
    let (mean, var) = stats(&read.apply(&patch, &mut rng).unwrap());
    assert!(
        (mean - 127.5).abs() < 0.1 && (var / (9.0 + 1.0 / 12.0) - 1.0).abs() < 0.03,
        "read: {mean} {var}"
    );

    let shot = ImageNoise {
        full_well_e: Some(2000.0),
        bit_depth: BitDepth::Sixteen,
        ..Default::default()
    };
    let (mean, var) = stats(&shot.apply(&patch, &mut rng).unwrap());
    // Poisson: variance in DN^2 = full_scale^2 * radiance / full well.
    let expected = 65535f64.powi(2) * 0.5 / 2000.0;
    assert!(
        (mean / 32767.5 - 1.0).abs() < 1e-3 && (var / expected - 1.0).abs() < 0.03,
        "shot: {mean} {var} vs {expected}"
    );

    // Few electrons: the exact Poisson branch (mean 8 e at full well 16), variance = mean.
    let faint = ImageNoise {
        full_well_e: Some(16.0),
        bit_depth: BitDepth::Sixteen,
        ..Default::default()
    };
    let (mean, var) = stats(&faint.apply(&patch, &mut rng).unwrap());
    let (mean_e, var_e) = (mean / 65535.0 * 16.0, var * (16.0f64 / 65535.0).powi(2));
    assert!(
        (mean_e / 8.0 - 1.0).abs() < 0.01 && (var_e / 8.0 - 1.0).abs() < 0.03,
        "faint shot: {mean_e} e, variance {var_e} e^2"
    );

    let dim = ImageNoise {
        exposure: 0.5,
        contrast: 0.8,
        ..Default::default()
    };
    let (mean, var) = stats(&dim.apply(&flat(0.8, 64, 64), &mut rng).unwrap());
    let expected = ((0.5 + 0.8 * 0.3) * 0.5 * 255.0f64).round();
    assert!(mean == expected && var == 0.0, "exposure/contrast: {mean}");
    let clipped = ImageNoise {
        exposure: 3.0,
        ..Default::default()
    };
    assert_eq!(stats(&clipped.apply(&patch, &mut rng).unwrap()).0, 255.0);
    assert!(
        ImageNoise {
            read_noise_dn: -1.0,
            ..Default::default()
        }
        .validate()
        .is_err()
    );
}

/// A pixel's noise is a function of its key and position alone: the same key gives the same
/// image, a smaller image (of odd width) is the corner of a larger one, and neighbouring pixels
/// (also the two that share one hash without shot noise) and two keys' images are
/// uncorrelated; with shot noise and without.
#[test]
fn image_noise_is_keyed_per_pixel() {
    use handeye_sim::noise::image::NoiseKey;
    let with_shot_noise = ImageNoise {
        read_noise_dn: 4.0,
        full_well_e: Some(5000.0),
        bit_depth: BitDepth::Sixteen,
        ..Default::default()
    };
    let read_only = ImageNoise {
        read_noise_dn: 40.0,
        bit_depth: BitDepth::Sixteen,
        ..Default::default()
    };
    for noise in [with_shot_noise, read_only] {
        let key = NoiseKey::new(7, 3);
        let large = noise.apply_keyed(&flat(0.5, 256, 192), key).unwrap();
        let small = noise.apply_keyed(&flat(0.5, 101, 50), key).unwrap();
        assert_eq!(large, noise.apply_keyed(&flat(0.5, 256, 192), key).unwrap());
        for (x, y, p) in small.enumerate_pixels() {
            assert_eq!(p, large.get_pixel(x, y), "({x}, {y})");
        }
        let other = noise
            .apply_keyed(&flat(0.5, 256, 192), NoiseKey::new(7, 4))
            .unwrap();
        let centred = |img: &handeye_sim::noise::image::Gray16| -> Vec<f64> {
            let (mean, _) = stats(img);
            img.pixels().map(|p| f64::from(p[0]) - mean).collect()
        };
        let (a, b) = (centred(&large), centred(&other));
        let correlation = |u: &[f64], v: &[f64]| {
            let dot: f64 = u.iter().zip(v).map(|(x, y)| x * y).sum();
            dot / (u.iter().map(|x| x * x).sum::<f64>() * v.iter().map(|y| y * y).sum::<f64>())
                .sqrt()
        };
        // 49152 samples: a correlation's standard error is 0.0045 (0.0064 for the 24576
        // pairs).
        assert!(correlation(&a, &b).abs() < 0.02, "{}", correlation(&a, &b));
        assert!(correlation(&a[1..], &a[..a.len() - 1]).abs() < 0.02);
        assert!(correlation(&a[256..], &a[..a.len() - 256]).abs() < 0.02);
        let (even, odd): (Vec<f64>, Vec<f64>) =
            a.chunks_exact(2).map(|pair| (pair[0], pair[1])).unzip();
        let within_pairs = correlation(&even, &odd);
        assert!(within_pairs.abs() < 0.03, "within pairs: {within_pairs}");
        // Both pixels of a pair (both branches of Box-Muller) have the full spread.
        let spread = |v: &[f64]| (v.iter().map(|x| x * x).sum::<f64>() / v.len() as f64).sqrt();
        let ratio = spread(&odd) / spread(&even);
        assert!(
            (ratio - 1.0).abs() < 0.03,
            "odd / even pixels' spread {ratio}"
        );
    }
}

/// The device's sensor passes against the CPU reference, on the same render and keys: every
/// sample within 1 DN, and at most 1 in 10,000 off by that much (a rounding edge where the
/// device's `exp` or a fused multiply-add differs in the last bit), for each part of the model
/// (blur Gaussian and disk, exposure, contrast, vignetting, shot noise exact and approximate,
/// read noise, 8 and 16 bits), on an odd width (two samples a word, the last one alone).
#[test]
fn the_device_sensor_matches_the_cpu_reference() {
    use handeye_sim::noise::image::{Gray16, NoiseKey, SensorScratch};
    let rig = TrueRig::exact(small_rig());
    let pattern = PrintedBoard::reference();
    let links = [LinkBox {
        a: Point3::new(-0.3, 0.0, 0.45),
        b: Point3::new(0.3, 0.0, 0.45),
        half_width_m: 0.02,
    }];
    let scene = Scene {
        rig: &rig,
        pattern: &pattern,
        cam_from_target: tilted_board(),
        cam_from_base: Pose::identity(),
        links: &links,
        solids: &[],
        background: 0.3,
        link_albedo: 0.5,
        views: Views::Pair,
    };
    let mut renderer = Renderer::new().unwrap();
    renderer.set_sensor_on_device(true).unwrap();
    let frame = renderer.render(&scene).unwrap();
    let sensors = [
        ImageNoise::default(),
        ImageNoise {
            blur: Some(Blur::Gaussian { sigma_px: 0.7 }),
            read_noise_dn: 6.0,
            ..ImageNoise::default()
        },
        ImageNoise {
            blur: Some(Blur::Disk { radius_px: 1.5 }),
            exposure: 0.8,
            contrast: 0.9,
            vignetting: 0.3,
            full_well_e: Some(4000.0),
            read_noise_dn: 2.0,
            ..ImageNoise::default()
        },
        ImageNoise {
            // 20 electrons at full scale: the exact Poisson draws.
            full_well_e: Some(20.0),
            bit_depth: BitDepth::Sixteen,
            read_noise_dn: 30.0,
            ..ImageNoise::default()
        },
    ];
    let mut scratch = SensorScratch::default();
    for (k, noise) in sensors.iter().enumerate() {
        let keys = [
            NoiseKey::new(11, 2 * k as u64),
            NoiseKey::new(11, 2 * k as u64 + 1),
        ];
        let (mut left, mut right) = (Vec::new(), Vec::new());
        renderer
            .render_samples_into(&scene, noise, keys, [&mut left, &mut right])
            .unwrap();
        for (image, key, device) in [
            (&frame.left, keys[0], &left),
            (&frame.right, keys[1], &right),
        ] {
            let mut cpu = Vec::new();
            noise
                .apply_into(image, key, &mut scratch, &mut cpu)
                .unwrap();
            assert_eq!(cpu.len(), device.len(), "sensor {k}");
            let off: Vec<i32> = cpu
                .iter()
                .zip(device)
                .map(|(a, b)| i32::from(*a) - i32::from(*b))
                .filter(|d| *d != 0)
                .collect();
            let worst = off.iter().map(|d| d.abs()).max().unwrap_or(0);
            println!(
                "sensor {k}: {} of {} samples differ from the CPU reference, by at most {worst} DN",
                off.len(),
                cpu.len()
            );
            assert!(
                worst <= 1 && off.len() * 10_000 <= cpu.len(),
                "sensor {k}: {off:?}"
            );
            let _ = Gray16::from_raw(image.width, image.height, device.clone()).unwrap();
        }
    }
}

/// Sensing a frame in its mapped readback buffers, rows padded to 256 bytes (401 px wide),
/// gives the same samples bit for bit as sensing the copied-out radiance; and padded rows in
/// memory give what unpadded ones do, for every part of the model.
#[test]
fn sensing_in_place_matches_sensing_a_copy() {
    use handeye_sim::noise::image::{NoiseKey, SensorScratch};
    use handeye_sim::render::RadianceRows;
    let rig = TrueRig::exact(small_rig());
    let pattern = PrintedBoard::reference();
    let scene = Scene {
        rig: &rig,
        pattern: &pattern,
        cam_from_target: tilted_board(),
        cam_from_base: Pose::identity(),
        links: &[],
        solids: &[],
        background: 0.3,
        link_albedo: 0.5,
        views: Views::Pair,
    };
    let sensors = [
        ImageNoise {
            blur: Some(Blur::Gaussian { sigma_px: 0.7 }),
            read_noise_dn: 6.0,
            ..ImageNoise::default()
        },
        ImageNoise {
            blur: Some(Blur::Disk { radius_px: 1.5 }),
            vignetting: 0.3,
            full_well_e: Some(4000.0),
            read_noise_dn: 2.0,
            bit_depth: BitDepth::Sixteen,
            ..ImageNoise::default()
        },
        ImageNoise {
            read_noise_dn: 3.0,
            ..ImageNoise::default()
        },
    ];
    let mut renderer = Renderer::new().unwrap();
    let frame = renderer.render(&scene).unwrap();
    let mut scratch = SensorScratch::default();
    let keys = [NoiseKey::new(5, 0), NoiseKey::new(5, 1)];
    for (k, noise) in sensors.iter().enumerate() {
        let pending = renderer.submit(&scene).unwrap();
        let mapped = renderer.wait(pending).unwrap();
        let (mut left, mut right) = (Vec::new(), Vec::new());
        mapped
            .sense_into(noise, keys, &mut scratch, [&mut left, &mut right])
            .unwrap();
        renderer.recycle(mapped);
        let (mut copied_left, mut copied_right) = (Vec::new(), Vec::new());
        noise
            .apply_pair_into(
                &frame,
                keys,
                &mut scratch,
                [&mut copied_left, &mut copied_right],
            )
            .unwrap();
        assert!(left == copied_left && right == copied_right, "sensor {k}");
        // The left image laid out with 7 unused values after every row.
        let (w, h) = (frame.left.width as usize, frame.left.height as usize);
        let mut padded = vec![f32::NAN; h * (w + 7)];
        for (y, row) in frame.left.data.chunks_exact(w).enumerate() {
            padded[y * (w + 7)..][..w].copy_from_slice(row);
        }
        let rows = RadianceRows::new(&padded, w, h, w + 7).unwrap();
        let mut from_padded = Vec::new();
        noise
            .apply_rows_into(rows, keys[0], &mut scratch, &mut from_padded)
            .unwrap();
        assert!(from_padded == copied_left, "sensor {k}, padded rows");
    }
    // Rows that do not fit their buffer are refused, not read past its end.
    let data = vec![0.0f32; 100];
    assert!(RadianceRows::new(&data, 10, 10, 10).is_some());
    assert!(RadianceRows::new(&data, 10, 10, 11).is_none());
    assert!(RadianceRows::new(&data, 12, 2, 10).is_none());
    let short = handeye_sim::render::RadianceImage {
        width: 10,
        height: 11,
        data: data.clone(),
    };
    let error = ImageNoise::default()
        .apply_into(&short, keys[0], &mut scratch, &mut Vec::new())
        .unwrap_err();
    assert!(error.to_string().contains("10 x 11"), "{error}");
}

/// The blur kernels spread a point by their stated width: second moment sigma^2 (Gaussian) and
/// r^2 / 4 per axis (disk).
/// A left-only exposure ([`Views::Left`]) renders the pair's left image bit for bit and leaves
/// the right one empty, through every path: radiance, a submitted frame sensed in place, and
/// the sensor on the device (where the adapter runs it); then a pair renders whole again.
#[test]
fn a_left_only_exposure_is_the_pairs_left_image() {
    use handeye_sim::noise::image::{NoiseKey, SensorScratch};
    let rig = TrueRig::exact(small_rig());
    let pattern = PrintedBoard::reference();
    let pair = Scene {
        rig: &rig,
        pattern: &pattern,
        cam_from_target: tilted_board(),
        cam_from_base: Pose::identity(),
        links: &[],
        solids: &[],
        background: 0.3,
        link_albedo: 0.5,
        views: Views::Pair,
    };
    let left_only = Scene {
        views: Views::Left,
        ..pair
    };
    let mut renderer = Renderer::new().unwrap();
    let both = renderer.render(&pair).unwrap();
    let left = renderer.render(&left_only).unwrap();
    assert_eq!(left.left, both.left);
    assert_eq!((left.right.width, left.right.height), (0, 0));
    assert!(left.right.data.is_empty());
    let noise = ImageNoise {
        read_noise_dn: 4.0,
        ..ImageNoise::default()
    };
    let keys = [NoiseKey::new(3, 0), NoiseKey::new(3, 1)];
    let sense = |renderer: &mut Renderer, scene: &Scene<'_>| {
        let mapped = renderer
            .submit(scene)
            .and_then(|pending| renderer.wait(pending))
            .unwrap();
        let (mut l, mut r) = (Vec::new(), vec![7u16]);
        mapped
            .sense_into(
                &noise,
                keys,
                &mut SensorScratch::default(),
                [&mut l, &mut r],
            )
            .unwrap();
        renderer.recycle(mapped);
        (l, r)
    };
    let (pair_left, pair_right) = sense(&mut renderer, &pair);
    let (one_left, one_right) = sense(&mut renderer, &left_only);
    assert_eq!(one_left, pair_left);
    assert!(one_right.is_empty() && !pair_right.is_empty());
    if renderer.set_sensor_on_device(true).is_ok() {
        let (mut l, mut r) = (Vec::new(), vec![7u16]);
        renderer
            .render_samples_into(&left_only, &noise, keys, [&mut l, &mut r])
            .unwrap();
        assert_eq!(l.len(), pair_left.len());
        assert!(r.is_empty());
    }
    assert_eq!(renderer.render(&pair).unwrap(), both);
}

#[test]
fn blur_has_its_stated_width() {
    let (w, h) = (41u32, 41u32);
    let mut impulse = flat(0.0, w, h);
    impulse.data[(20 * w + 20) as usize] = 1.0;
    for (blur, expected) in [
        (Blur::Gaussian { sigma_px: 2.0 }, 4.0),
        (Blur::Disk { radius_px: 6.0 }, 9.0),
    ] {
        let noise = ImageNoise {
            blur: Some(blur),
            bit_depth: BitDepth::Sixteen,
            ..Default::default()
        };
        // Contrast 1 maps 0 to 0; exposure 1; no noise: the output is the kernel in DN.
        let out = noise
            .apply(&impulse, &mut ChaCha8Rng::seed_from_u64(1))
            .unwrap();
        let (mut total, mut m2) = (0.0, 0.0);
        for (x, _, p) in out.enumerate_pixels() {
            let v = f64::from(p[0]);
            total += v;
            m2 += v * (x as f64 - 20.0).powi(2);
        }
        let second = m2 / total;
        assert!(
            (second / expected - 1.0).abs() < 0.05,
            "{blur:?}: {second} vs {expected}"
        );
    }
}

#[test]
fn missing_adapter_says_what_to_install() {
    let e = RenderError::NoAdapter {
        tried: "VULKAN".into(),
    };
    let text = e.to_string();
    assert!(
        text.contains("mesa-vulkan-drivers") && text.contains("analytic observer"),
        "{text}"
    );
}

//! The camera model: every lens model against OpenCV 5.1 (`fixtures/opencv-camera`, written by
//! `peers/make_camera_fixtures.py`), and one harness run over every model, as Kalibr's
//! `CameraGeometryTestHarness` is over each camera geometry: projection and undistortion round
//! trips and each Jacobian (point, intrinsics, lens coefficients) against finite differences.

use handeye_solver::HandEyeError;
use handeye_solver::camera::{
    Camera, Equidistant, Intrinsics, Lens, PlumbBob, Projected, RationalPolynomial,
};
use nalgebra::{Matrix2xX, Point2, Point3, Vector3};
use rand::Rng;
use serde_json::Value;

use super::common::{fixture_dir, rng};

fn numbers(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

fn rows(v: &Value) -> Vec<Vec<f64>> {
    v.as_array().unwrap().iter().map(numbers).collect()
}

pub fn fixture_camera(c: &Value) -> Camera {
    let k = rows(&c["camera_matrix"]);
    let lens = Lens::from_coefficients(
        c["distortion_model"].as_str().unwrap(),
        &numbers(&c["distortion_coefficients"]),
    )
    .unwrap();
    Camera {
        intrinsics: Intrinsics {
            fx_px: k[0][0],
            fy_px: k[1][1],
            cx_px: k[0][2],
            cy_px: k[1][2],
            width_px: c["width"].as_u64().unwrap() as u32,
            height_px: c["height"].as_u64().unwrap() as u32,
        },
        lens,
    }
}

/// Each lens model's projection equals OpenCV's `projectPoints` (`cv2.fisheye.projectPoints`
/// for `equidistant`) to 1e-9 px on 1000 points over the image, its Jacobians OpenCV's to 1e-9
/// relative, and its undistortion OpenCV's `undistortPoints` (run to convergence) to 1e-9 px on
/// 1000 pixels over the image.
#[test]
fn opencv_projects_and_undistorts_every_lens() {
    let path = fixture_dir().join("../opencv-camera/camera.json");
    let json: Value = serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    let cameras = json["cameras"].as_array().unwrap();
    let models: Vec<_> = cameras
        .iter()
        .map(|c| c["distortion_model"].as_str().unwrap())
        .collect();
    for model in ["none", "plumb_bob", "rational_polynomial", "equidistant"] {
        assert!(models.contains(&model), "no {model} camera in {path:?}");
    }
    for c in cameras {
        let name = c["name"].as_str().unwrap();
        let camera = fixture_camera(c);
        let points = rows(&c["project"]["points_m"]);
        let pixels = rows(&c["project"]["pixels"]);
        assert_eq!(points.len(), 1000);
        let mut worst = 0.0f64;
        for (p, px) in points.iter().zip(&pixels) {
            let got = camera.project(&Point3::new(p[0], p[1], p[2])).unwrap();
            worst = worst.max((got - Point2::new(px[0], px[1])).abs().max());
        }
        assert!(
            worst < 1e-9,
            "{name}: projection {worst:e} px from OpenCV's"
        );
        println!("{name}: projection within {worst:.1e} px of OpenCV's");

        let d_point = c["project"]["jacobian_point"].as_array().unwrap();
        let d_camera = c["project"]["jacobian_camera"].as_array().unwrap();
        for ((p, jp), jc) in points.iter().zip(d_point).zip(d_camera) {
            let got = camera
                .project_with_jacobians(&Point3::new(p[0], p[1], p[2]))
                .unwrap();
            let mut ours: Vec<f64> = vec![];
            let mut theirs: Vec<f64> = vec![];
            for (row, (jp, jc)) in rows(jp).iter().zip(rows(jc)).enumerate() {
                ours.extend(got.d_point.row(row).iter());
                ours.extend(got.d_intrinsics.row(row).iter());
                ours.extend(got.d_lens.row(row).iter());
                theirs.extend(jp.iter().chain(&jc));
            }
            assert_eq!(ours.len(), theirs.len(), "{name}: Jacobian columns");
            let scale = theirs.iter().fold(1.0f64, |m, v| m.max(v.abs()));
            for (a, b) in ours.iter().zip(&theirs) {
                assert!(
                    (a - b).abs() <= 1e-9 * scale,
                    "{name}: Jacobian {ours:?} vs OpenCV's {theirs:?}"
                );
            }
        }

        let distorted = rows(&c["undistort"]["pixels"]);
        let normalised = rows(&c["undistort"]["normalised"]);
        assert_eq!(distorted.len(), 1000);
        let f = camera.intrinsics.fx_px.max(camera.intrinsics.fy_px);
        let mut worst = 0.0f64;
        for (px, n) in distorted.iter().zip(&normalised) {
            let got = camera.undistort(&Point2::new(px[0], px[1])).unwrap();
            worst = worst.max((got - Point2::new(n[0], n[1])).abs().max() * f);
        }
        assert!(
            worst < 1e-9,
            "{name}: undistortion {worst:e} px from OpenCV's"
        );
        println!("{name}: undistortion within {worst:.1e} px of OpenCV's");
    }
}

/// A random camera with each lens model: intrinsics of real cameras (640x480 to 1920x1200
/// images, 42-64 deg wide) and coefficients in the ranges calibrated lenses
/// show, small enough that each lens is one-to-one over its image.
fn random_cameras(r: &mut impl Rng) -> Vec<Camera> {
    let (width, height) = [(640, 480), (1280, 960), (1920, 1200)][r.random_range(0..3)];
    // Half the image width is 0.38-0.62 of the focal length (a 42-64 deg field of view).
    let fx = width as f64 * r.random_range(0.8..1.3);
    let intrinsics = Intrinsics {
        fx_px: fx,
        fy_px: fx * r.random_range(0.98..1.02),
        cx_px: width as f64 / 2.0 + r.random_range(-20.0..20.0),
        cy_px: height as f64 / 2.0 + r.random_range(-20.0..20.0),
        width_px: width,
        height_px: height,
    };
    let mut u = |lo: f64, hi: f64| r.random_range(lo..hi);
    let tangential = [u(-2e-3, 2e-3), u(-2e-3, 2e-3)];
    let lenses = [
        Lens::None,
        Lens::PlumbBob(PlumbBob::new([
            u(-0.3, 0.1),
            u(-0.05, 0.1),
            tangential[0],
            tangential[1],
            u(-0.01, 0.01),
        ])),
        // As calibrated rational lenses are: each denominator coefficient near its numerator's
        // (k1 = 2.5, k4 = 2.85 is typical), the two nearly cancelling.
        {
            let (k1, k2, k3) = (u(0.5, 3.0), u(0.0, 1.5), u(0.0, 0.1));
            Lens::RationalPolynomial(RationalPolynomial::new([
                k1,
                k2,
                tangential[0],
                tangential[1],
                k3,
                k1 + u(-0.2, 0.5),
                k2 + u(-0.2, 0.5),
                k3 + u(0.0, 0.2),
            ]))
        },
        Lens::Equidistant(Equidistant::new([
            u(-0.05, 0.05),
            u(-0.02, 0.02),
            u(-0.005, 0.005),
            u(-0.001, 0.001),
        ])),
    ];
    lenses
        .into_iter()
        .map(|lens| Camera { intrinsics, lens })
        .collect()
}

/// Central differences of a pixel-valued function of `n` parameters, step `h`.
fn finite_differences(n: usize, h: f64, f: impl Fn(usize, f64) -> Point2<f64>) -> Matrix2xX<f64> {
    let mut out = Matrix2xX::zeros(n);
    for k in 0..n {
        out.set_column(k, &((f(k, h) - f(k, -h)) / (2.0 * h)));
    }
    out
}

fn assert_close(name: &str, what: &str, ours: &Matrix2xX<f64>, numeric: &Matrix2xX<f64>) {
    let scale = numeric.abs().max().max(1.0);
    let diff = (ours - numeric).abs().max();
    assert!(
        diff <= 1e-6 * scale,
        "{name}: {what} Jacobian {ours} vs finite differences {numeric}"
    );
}

fn with_lens(lens: &Lens, k: usize, delta: f64) -> Lens {
    let mut c = lens.coefficients();
    c[k] += delta;
    Lens::from_coefficients(lens.name(), &c).unwrap()
}

fn with_intrinsic(i: &Intrinsics, k: usize, delta: f64) -> Intrinsics {
    let mut i = *i;
    *[&mut i.fx_px, &mut i.fy_px, &mut i.cx_px, &mut i.cy_px][k] += delta;
    i
}

/// Over 50 random cameras of each lens model and 40 pixels each, uniform over the image: the
/// pixel's ray projects back onto it (1e-9 px), the ray's point at any depth undistorts back
/// to the ray (1e-12), and each Jacobian of the projection equals central differences to 1e-6
/// relative.
#[test]
fn every_lens_model_round_trips_and_has_its_jacobians() {
    let mut r = rng(43);
    for _ in 0..50 {
        for camera in random_cameras(&mut r) {
            let name = camera.lens.name();
            camera.validate().unwrap();
            let i = camera.intrinsics;
            for _ in 0..40 {
                let pixel = Point2::new(
                    r.random_range(-0.5..i.width_px as f64 - 0.5),
                    r.random_range(-0.5..i.height_px as f64 - 0.5),
                );
                let ray = camera.undistort(&pixel).unwrap();
                let depth = r.random_range(0.2..5.0);
                let p = Point3::new(ray.x * depth, ray.y * depth, depth);
                let back = camera.project(&p).unwrap();
                assert!(
                    (back - pixel).norm() < 1e-9,
                    "{name}: {pixel} -> {ray} -> {back}"
                );
                let again = camera.undistort(&back).unwrap();
                assert!((again - ray).norm() < 1e-12 * (1.0 + ray.coords.norm()));

                let Projected {
                    pixel: projected,
                    d_point,
                    d_intrinsics,
                    d_lens,
                } = camera.project_with_jacobians(&p).unwrap();
                assert_eq!(projected, back);
                let point = finite_differences(3, 1e-6 * depth, |k, h| {
                    let mut q = p;
                    q[k] += h;
                    camera.project(&q).unwrap()
                });
                assert_close(
                    name,
                    "point",
                    &Matrix2xX::from(d_point.columns(0, 3)),
                    &point,
                );
                let intrinsic = finite_differences(4, 1e-4, |k, h| {
                    let moved = Camera {
                        intrinsics: with_intrinsic(&i, k, h),
                        ..camera
                    };
                    moved.project(&p).unwrap()
                });
                assert_close(
                    name,
                    "intrinsics",
                    &Matrix2xX::from(d_intrinsics.columns(0, 4)),
                    &intrinsic,
                );
                let lens = finite_differences(d_lens.ncols(), 1e-5, |k, h| {
                    let moved = Camera {
                        lens: with_lens(&camera.lens, k, h),
                        ..camera
                    };
                    moved.project(&p).unwrap()
                });
                assert_close(name, "lens", &d_lens, &lens);
            }
        }
    }
}

/// Bad input gets a typed error, never NaN: a point behind the camera, a pixel the lens cannot
/// have made (a fisheye's past 90 deg, a barrel lens's past its fold), non-finite pixels and
/// intrinsics.
#[test]
fn cameras_refuse_what_they_cannot_see() {
    let intrinsics = Intrinsics {
        fx_px: 500.0,
        fy_px: 500.0,
        cx_px: 320.0,
        cy_px: 240.0,
        width_px: 640,
        height_px: 480,
    };
    let fisheye = Camera {
        intrinsics,
        lens: Lens::Equidistant(Equidistant::new([0.0; 4])),
    };
    let barrel = Camera {
        intrinsics,
        lens: Lens::PlumbBob(PlumbBob::new([-0.3, 0.0, 0.0, 0.0, 0.0])),
    };
    for camera in [fisheye, barrel] {
        let behind = camera.project(&Point3::new(0.1, 0.0, -1.0));
        assert!(
            matches!(behind, Err(HandEyeError::Geometry { .. })),
            "{behind:?}"
        );
        // theta_d = 2 rad for the fisheye; past r_d's maximum (0.385 at r = 0.667) for the
        // barrel lens.
        let far = camera.undistort(&Point2::new(320.0 + 1000.0, 240.0));
        assert!(matches!(far, Err(HandEyeError::Geometry { .. })), "{far:?}");
        let nan = camera.undistort(&Point2::new(f64::NAN, 240.0));
        assert!(
            matches!(nan, Err(HandEyeError::NonFinite { .. })),
            "{nan:?}"
        );
        let inside = camera.undistort(&Point2::new(400.0, 300.0)).unwrap();
        let p = Point3::from(Vector3::new(inside.x, inside.y, 1.0));
        assert!((camera.project(&p).unwrap() - Point2::new(400.0, 300.0)).norm() < 1e-9);
    }
    for bad in [
        Intrinsics {
            fx_px: f64::NAN,
            ..intrinsics
        },
        Intrinsics {
            fy_px: -1.0,
            ..intrinsics
        },
        Intrinsics {
            width_px: 0,
            ..intrinsics
        },
    ] {
        let camera = Camera {
            intrinsics: bad,
            lens: Lens::None,
        };
        let err = camera.validate().unwrap_err();
        assert!(matches!(err, HandEyeError::InvalidCamera { .. }), "{err}");
    }
}

//! The equidistant fisheye model of `cv2.fisheye` (ROS's `equidistant`), coefficients k1-k4.
//! With `r = |(x, y)|` and `theta = atan(r)`:
//!
//! ```text
//! theta_d = theta (1 + k1 theta^2 + k2 theta^4 + k3 theta^6 + k4 theta^8)
//! (xd, yd) = (x, y) theta_d / r
//! ```

use nalgebra::{Matrix2, Matrix2xX, Vector2};

use super::LensModel;

/// Below this radius (normalised) the fisheye map is the identity, as in OpenCV.
const TINY_RADIUS: f64 = 1e-8;

/// Newton's iteration limit on the angle (OpenCV's default is 10; it takes 3-6).
const ANGLE_ITERATIONS: usize = 50;

/// ROS's `equidistant`: `cv2.fisheye`'s four coefficients k1, k2, k3, k4.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Equidistant {
    coefficients: [f64; 4],
}

impl Equidistant {
    /// The lens of coefficients (k1, k2, k3, k4).
    pub fn new(coefficients: [f64; 4]) -> Self {
        Self { coefficients }
    }

    /// `theta_d` of an angle `theta` and its derivative `d theta_d / d theta`.
    fn distorted_angle(&self, theta: f64) -> (f64, f64) {
        let [k1, k2, k3, k4] = self.coefficients;
        let t2 = theta * theta;
        let series = 1.0 + t2 * (k1 + t2 * (k2 + t2 * (k3 + t2 * k4)));
        let slope = 1.0 + t2 * (3.0 * k1 + t2 * (5.0 * k2 + t2 * (7.0 * k3 + t2 * 9.0 * k4)));
        (theta * series, slope)
    }
}

impl LensModel for Equidistant {
    fn name(&self) -> &'static str {
        "equidistant"
    }

    fn coefficients(&self) -> Vec<f64> {
        self.coefficients.to_vec()
    }

    fn distort(&self, p: &Vector2<f64>) -> (Vector2<f64>, Matrix2<f64>) {
        let r = p.norm();
        if r < TINY_RADIUS {
            return (*p, Matrix2::identity());
        }
        let theta = r.atan();
        let (theta_d, slope) = self.distorted_angle(theta);
        let scale = theta_d / r;
        // d scale / d r, with d theta / d r = 1 / (1 + r^2).
        let d_scale = (slope / (1.0 + r * r) - scale) / r;
        let jacobian = Matrix2::identity() * scale + (p * p.transpose()) * (d_scale / r);
        (p * scale, jacobian)
    }

    fn coefficient_jacobian(&self, p: &Vector2<f64>) -> Matrix2xX<f64> {
        let r = p.norm();
        if r < TINY_RADIUS {
            return Matrix2xX::zeros(4);
        }
        let theta = r.atan();
        let t2 = theta * theta;
        let mut power = theta * t2 / r;
        let mut columns = Vec::with_capacity(8);
        for _ in 0..4 {
            columns.extend([p.x * power, p.y * power]);
            power *= t2;
        }
        Matrix2xX::from_column_slice(&columns)
    }

    /// As `cv2.fisheye.undistortPoints`: Newton's method on the angle `theta` from `theta_d`,
    /// then the ray's radius `tan(theta)`. `None` for `theta_d` at or past 90 deg (OpenCV clamps
    /// it there and answers a point that does not reproject) and where the angle does not
    /// converge inside (0, 90 deg) on the monotone branch.
    fn undistort(&self, distorted: &Vector2<f64>) -> Option<Vector2<f64>> {
        let theta_d = distorted.norm();
        if theta_d < TINY_RADIUS {
            return Some(*distorted);
        }
        if theta_d >= std::f64::consts::FRAC_PI_2 {
            return None;
        }
        let mut theta = theta_d;
        for _ in 0..ANGLE_ITERATIONS {
            let (value, slope) = self.distorted_angle(theta);
            if !(slope > 0.0) {
                return None;
            }
            let fix = (value - theta_d) / slope;
            theta -= fix;
            if fix.abs() <= 2.0 * f64::EPSILON * theta.abs() {
                break;
            }
        }
        let (value, slope) = self.distorted_angle(theta);
        let converged = (value - theta_d).abs() <= 1e-12 * theta_d.max(1.0);
        let inside = theta > 0.0 && theta < std::f64::consts::FRAC_PI_2 && slope > 0.0;
        (converged && inside).then(|| distorted * (theta.tan() / theta_d))
    }
}

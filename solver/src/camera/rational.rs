//! OpenCV's radial-tangential distortion (`projectPoints` without the thin-prism and tilt
//! terms): ROS's `plumb_bob` (k1, k2, p1, p2, k3) and its rational extension
//! `rational_polynomial` (k1, k2, p1, p2, k3, k4, k5, k6). With `r^2 = x^2 + y^2`:
//!
//! ```text
//! c  = (1 + k1 r^2 + k2 r^4 + k3 r^6) / (1 + k4 r^2 + k5 r^4 + k6 r^6)
//! xd = x c + 2 p1 x y + p2 (r^2 + 2 x^2)
//! yd = y c + p1 (r^2 + 2 y^2) + 2 p2 x y
//! ```

use nalgebra::{Matrix2, Matrix2xX, Vector2};

use super::LensModel;

/// ROS's `plumb_bob`: OpenCV's five coefficients k1, k2, p1, p2, k3 (the rational model with
/// k4 = k5 = k6 = 0).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlumbBob {
    rational: RationalPolynomial,
}

impl PlumbBob {
    /// The lens of coefficients (k1, k2, p1, p2, k3).
    pub fn new([k1, k2, p1, p2, k3]: [f64; 5]) -> Self {
        Self {
            rational: RationalPolynomial::new([k1, k2, p1, p2, k3, 0.0, 0.0, 0.0]),
        }
    }
}

impl LensModel for PlumbBob {
    fn name(&self) -> &'static str {
        "plumb_bob"
    }

    fn coefficients(&self) -> Vec<f64> {
        self.rational.coefficients[..5].to_vec()
    }

    fn distort(&self, undistorted: &Vector2<f64>) -> (Vector2<f64>, Matrix2<f64>) {
        self.rational.distort(undistorted)
    }

    fn coefficient_jacobian(&self, undistorted: &Vector2<f64>) -> Matrix2xX<f64> {
        self.rational
            .coefficient_jacobian(undistorted)
            .columns(0, 5)
            .into_owned()
    }
}

/// ROS's `rational_polynomial`: OpenCV's eight coefficients k1, k2, p1, p2, k3, k4, k5, k6.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RationalPolynomial {
    coefficients: [f64; 8],
}

impl RationalPolynomial {
    /// The lens of coefficients (k1, k2, p1, p2, k3, k4, k5, k6).
    pub fn new(coefficients: [f64; 8]) -> Self {
        Self { coefficients }
    }

    /// The radial factor's numerator `a`, denominator `b` and their derivatives with respect
    /// to `r^2`.
    fn radial(&self, r2: f64) -> (f64, f64, f64, f64) {
        let [k1, k2, _, _, k3, k4, k5, k6] = self.coefficients;
        let a = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3));
        let b = 1.0 + r2 * (k4 + r2 * (k5 + r2 * k6));
        let da = k1 + r2 * (2.0 * k2 + 3.0 * r2 * k3);
        let db = k4 + r2 * (2.0 * k5 + 3.0 * r2 * k6);
        (a, b, da, db)
    }
}

impl LensModel for RationalPolynomial {
    fn name(&self) -> &'static str {
        "rational_polynomial"
    }

    fn coefficients(&self) -> Vec<f64> {
        self.coefficients.to_vec()
    }

    fn distort(&self, p: &Vector2<f64>) -> (Vector2<f64>, Matrix2<f64>) {
        let [_, _, p1, p2, ..] = self.coefficients;
        let (x, y) = (p.x, p.y);
        let r2 = x * x + y * y;
        let (a, b, da, db) = self.radial(r2);
        let c = a / b;
        // dc / d(r^2)
        let dc = (da * b - a * db) / (b * b);
        let distorted = Vector2::new(
            x * c + 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x),
            y * c + p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y,
        );
        let cross = 2.0 * x * y * dc;
        let jacobian = Matrix2::new(
            c + 2.0 * x * x * dc + 2.0 * p1 * y + 6.0 * p2 * x,
            cross + 2.0 * p1 * x + 2.0 * p2 * y,
            cross + 2.0 * p1 * x + 2.0 * p2 * y,
            c + 2.0 * y * y * dc + 6.0 * p1 * y + 2.0 * p2 * x,
        );
        (distorted, jacobian)
    }

    fn coefficient_jacobian(&self, p: &Vector2<f64>) -> Matrix2xX<f64> {
        let (x, y) = (p.x, p.y);
        let r2 = x * x + y * y;
        let (r4, r6) = (r2 * r2, r2 * r2 * r2);
        let (a, b, _, _) = self.radial(r2);
        let (num, den) = (1.0 / b, -a / (b * b));
        Matrix2xX::from_column_slice(&[
            x * r2 * num,
            y * r2 * num,
            x * r4 * num,
            y * r4 * num,
            2.0 * x * y,
            r2 + 2.0 * y * y,
            r2 + 2.0 * x * x,
            2.0 * x * y,
            x * r6 * num,
            y * r6 * num,
            x * r2 * den,
            y * r2 * den,
            x * r4 * den,
            y * r4 * den,
            x * r6 * den,
            y * r6 * den,
        ])
    }
}

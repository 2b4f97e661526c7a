//! A lens as built against the lens as told: the amounts a rig error adds to a lens's
//! coefficients ([`LensError`]), and whether a radial lens stays one to one over the image.

use handeye_solver::camera::Lens;

/// Residual lens distortion: amounts added to a lens's coefficients, in OpenCV's names. For
/// `plumb_bob` and `rational_polynomial` all five (k1, k2, p1, p2, k3: the first five of both in
/// OpenCV's order); for `equidistant` k1, k2 and k3 (it has no tangential terms); an ideal
/// pinhole becomes a `plumb_bob` lens of them. For a pinhole a point at normalised
/// (undistorted) image coordinates `x` then appears at `x (1 + k1 r^2 + k2 r^4 + k3 r^6)` plus
/// the tangential terms, `r = |x|`.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct LensError {
    /// Second-order radial coefficient, unitless.
    pub k1: f64,
    /// Fourth-order radial coefficient, unitless.
    pub k2: f64,
    /// First tangential coefficient, unitless.
    pub p1: f64,
    /// Second tangential coefficient, unitless.
    pub p2: f64,
    /// Sixth-order radial coefficient, unitless.
    pub k3: f64,
}

impl LensError {
    /// Whether every amount is zero.
    pub fn is_none(&self) -> bool {
        *self == Self::default()
    }

    /// `lens` with these amounts added to its coefficients. Fails for tangential terms on an
    /// `equidistant` lens.
    pub fn added_to(&self, lens: &Lens) -> Result<Lens, String> {
        if self.is_none() {
            return Ok(*lens);
        }
        let (model, mut coefficients) = match lens {
            Lens::None => ("plumb_bob", vec![0.0; 5]),
            Lens::PlumbBob(_) => ("plumb_bob", lens.coefficients()),
            Lens::RationalPolynomial(_) => ("rational_polynomial", lens.coefficients()),
            Lens::Equidistant(_) if self.p1 != 0.0 || self.p2 != 0.0 => {
                return Err(
                    "an equidistant (fisheye) lens has no tangential terms: p1 and p2 must be 0"
                        .into(),
                );
            }
            Lens::Equidistant(_) => {
                let mut c = lens.coefficients();
                c[0] += self.k1;
                c[1] += self.k2;
                c[2] += self.k3;
                return Lens::from_coefficients("equidistant", &c).map_err(|e| e.to_string());
            }
        };
        for (c, e) in coefficients
            .iter_mut()
            .zip([self.k1, self.k2, self.p1, self.p2, self.k3])
        {
            *c += e;
        }
        Lens::from_coefficients(model, &coefficients).map_err(|e| e.to_string())
    }
}

/// The radial coefficients (k1, k2, k3) of a lens that is radial alone: an ideal pinhole
/// (zeros) or a `plumb_bob` lens without tangential terms.
pub fn radial_coefficients(lens: &Lens) -> Option<[f64; 3]> {
    match lens {
        Lens::None => Some([0.0; 3]),
        Lens::PlumbBob(_) => match lens.coefficients()[..] {
            [k1, k2, 0.0, 0.0, k3] => Some([k1, k2, k3]),
            _ => None,
        },
        _ => None,
    }
}

/// Whether the radial lens `x (1 + k1 r^2 + k2 r^4 + k3 r^6)` is one to one up to squared
/// radius `r2_max`: its distorted radius grows with `r` (`1 + 3 k1 r^2 + 5 k2 r^4 + 7 k3 r^6 >
/// 0` there), so that every image point has one ray.
pub fn radial_is_monotonic_to([k1, k2, k3]: [f64; 3], r2_max: f64) -> bool {
    let slope = |r2: f64| 1.0 + 3.0 * k1 * r2 + 5.0 * k2 * r2 * r2 + 7.0 * k3 * r2 * r2 * r2;
    // Without k3 the slope is a quadratic in r^2: both ends and its extremum decide. With k3,
    // also 256 points between the ends.
    let vertex = if k2 != 0.0 {
        -3.0 * k1 / (10.0 * k2)
    } else {
        0.0
    };
    let samples = if k3 == 0.0 { 0 } else { 256 };
    [0.0, r2_max, vertex.clamp(0.0, r2_max)]
        .into_iter()
        .chain((1..samples).map(|k| r2_max * k as f64 / samples as f64))
        .all(|r2| slope(r2) > 0.0)
}

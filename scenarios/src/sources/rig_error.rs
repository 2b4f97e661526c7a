//! The rig as built (`[rig_error]`): its keys, their checks and documentation, the fixed
//! calibration error of the told rig, and each trial's own draw around it (stream 5). The rig
//! model itself, how a miscalibrated rig projects, is `handeye_sim::rig::TrueRig`.

use handeye_sim::rig::{LensError, RigError, RigErrorInvalid, TrueRig};
use handeye_solver::Rig;
use nalgebra::Vector3;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};

use crate::keys::{KeyDoc, KeyProblem, Unit, check_keys};

/// How the rig as built differs from the `[rig]` the methods are told (true minus told):
/// fixed errors, and per-trial sigmas drawn around them (a draw whose lens would fold over
/// inside the image is drawn again). The renderer and the analytic observer both see the rig as
/// built; the methods, the detector and the positioning test use `[rig]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RigErrorSection {
    /// Focal length error of both cameras, pixels. Default: 0.
    pub focal_px: f64,
    /// Principal column error of the left camera, pixels. Default: 0.
    pub left_cx_px: f64,
    /// Principal column error of the right camera, pixels. Default: 0.
    pub right_cx_px: f64,
    /// Principal row error of both cameras, pixels. Default: 0.
    pub cy_px: f64,
    /// Baseline error, millimetres. Default: 0.
    pub baseline_mm: f64,
    /// Rotation of the right camera from its told orientation about its x axis (the
    /// rotation vector's x component, right camera frame), degrees: a vertical disparity of
    /// about `f * angle` pixels. Default: 0.
    pub rectification_x_deg: f64,
    /// The same about the right camera's y axis: a horizontal disparity error (depth bias).
    /// Default: 0.
    pub rectification_y_deg: f64,
    /// The same about the right camera's optical axis: a vertical disparity growing across the
    /// image. Default: 0.
    pub rectification_z_deg: f64,
    /// Residual radial distortion of both lenses, second order, unitless: added to each lens's
    /// k1 (an ideal pinhole becomes a `plumb_bob` lens). Default: 0.
    pub k1: f64,
    /// The same, fourth order. Default: 0.
    pub k2: f64,
    /// Per-trial focal error (both cameras alike), 1 sigma, pixels. Default: 0.
    pub focal_sigma_px: f64,
    /// Per-trial principal column error, each camera its own, 1 sigma, pixels. Default: 0.
    pub cx_sigma_px: f64,
    /// Per-trial principal row error, 1 sigma, pixels. Default: 0.
    pub cy_sigma_px: f64,
    /// Per-trial baseline error, 1 sigma, millimetres. Default: 0.
    pub baseline_sigma_mm: f64,
    /// Per-trial rectification error per axis, 1 sigma, degrees. Default: 0.
    pub rectification_sigma_deg: f64,
    /// Per-trial k1, each lens its own, 1 sigma. Default: 0.
    pub k1_sigma: f64,
    /// Per-trial k2, each lens its own, 1 sigma. Default: 0.
    pub k2_sigma: f64,
    /// Error of both cameras' fy alone, on top of `focal_px` (a pixel aspect error), pixels.
    /// Default: 0.
    #[serde(skip_serializing_if = "is_zero")]
    pub fy_px: f64,
    /// Principal row error of the right camera alone, on top of `cy_px`, pixels. Default: 0.
    #[serde(skip_serializing_if = "is_zero")]
    pub right_cy_px: f64,
    /// The right camera's centre moved along the left camera's y axis (across a rectified
    /// baseline), millimetres. Default: 0.
    #[serde(skip_serializing_if = "is_zero")]
    pub right_y_mm: f64,
    /// The same along the left camera's optical axis, millimetres. Default: 0.
    #[serde(skip_serializing_if = "is_zero")]
    pub right_z_mm: f64,
    /// Residual tangential distortion of both lenses, first coefficient, unitless: added to
    /// each lens's p1 (`plumb_bob`, `rational_polynomial`; not for `equidistant`). Default: 0.
    #[serde(skip_serializing_if = "is_zero")]
    pub p1: f64,
    /// The same, second coefficient. Default: 0.
    #[serde(skip_serializing_if = "is_zero")]
    pub p2: f64,
    /// Residual radial distortion of both lenses, sixth order, unitless: added to each lens's
    /// k3. Default: 0.
    #[serde(skip_serializing_if = "is_zero")]
    pub k3: f64,
    /// Per-trial p1 and p2, each lens its own, 1 sigma. Default: 0.
    #[serde(skip_serializing_if = "is_zero")]
    pub p_sigma: f64,
    /// Per-trial k3, each lens its own, 1 sigma. Default: 0.
    #[serde(skip_serializing_if = "is_zero")]
    pub k3_sigma: f64,
    /// Per-trial move of the right camera's centre along the left camera's y and z axes, 1
    /// sigma, millimetres. Default: 0.
    #[serde(skip_serializing_if = "is_zero")]
    pub right_shift_sigma_mm: f64,
}

/// Whether a key is at its default, 0 (the keys added after the first are written only when
/// set).
fn is_zero(value: &f64) -> bool {
    *value == 0.0
}

impl RigErrorSection {
    /// The fixed error in metres and radians, both lenses alike.
    pub fn fixed(&self) -> RigError {
        let lens = LensError {
            k1: self.k1,
            k2: self.k2,
            p1: self.p1,
            p2: self.p2,
            k3: self.k3,
        };
        RigError {
            focal_px: self.focal_px,
            fy_px: self.fy_px,
            right_cy_px: self.right_cy_px,
            right_shift_m: Vector3::new(0.0, self.right_y_mm, self.right_z_mm) * 1e-3,
            left_cx_px: self.left_cx_px,
            right_cx_px: self.right_cx_px,
            cy_px: self.cy_px,
            baseline_m: self.baseline_mm * 1e-3,
            right_rotation_rad: Vector3::new(
                self.rectification_x_deg,
                self.rectification_y_deg,
                self.rectification_z_deg,
            )
            .map(f64::to_radians),
            left_lens: lens,
            right_lens: lens,
        }
    }
}

impl Default for RigErrorSection {
    fn default() -> Self {
        Self {
            focal_px: 0.0,
            left_cx_px: 0.0,
            right_cx_px: 0.0,
            cy_px: 0.0,
            baseline_mm: 0.0,
            rectification_x_deg: 0.0,
            rectification_y_deg: 0.0,
            rectification_z_deg: 0.0,
            k1: 0.0,
            k2: 0.0,
            fy_px: 0.0,
            right_cy_px: 0.0,
            right_y_mm: 0.0,
            right_z_mm: 0.0,
            p1: 0.0,
            p2: 0.0,
            k3: 0.0,
            p_sigma: 0.0,
            k3_sigma: 0.0,
            right_shift_sigma_mm: 0.0,
            focal_sigma_px: 0.0,
            cx_sigma_px: 0.0,
            cy_sigma_px: 0.0,
            baseline_sigma_mm: 0.0,
            rectification_sigma_deg: 0.0,
            k1_sigma: 0.0,
            k2_sigma: 0.0,
        }
    }
}

/// The keys of `[rig_error]`: every fixed error and per-trial sigma, its unit and range.
pub const KEYS: &[KeyDoc<RigErrorSection>] = &[
    error(
        "focal_px",
        Unit::Px,
        200.0,
        "focal length error of both cameras",
        |s| s.focal_px,
    ),
    error(
        "left_cx_px",
        Unit::Px,
        200.0,
        "principal column error of the left camera",
        |s| s.left_cx_px,
    ),
    error(
        "right_cx_px",
        Unit::Px,
        200.0,
        "principal column error of the right camera",
        |s| s.right_cx_px,
    ),
    error(
        "cy_px",
        Unit::Px,
        200.0,
        "principal row error of both cameras",
        |s| s.cy_px,
    ),
    error(
        "baseline_mm",
        Unit::Mm,
        100.0,
        "baseline error (the true baseline stays positive)",
        |s| s.baseline_mm,
    ),
    error(
        "rectification_x_deg",
        Unit::Deg,
        5.0,
        "right camera turned about its x axis: a vertical disparity of `f * angle` px",
        |s| s.rectification_x_deg,
    ),
    error(
        "rectification_y_deg",
        Unit::Deg,
        5.0,
        "the same about its y axis: a horizontal disparity error (depth bias)",
        |s| s.rectification_y_deg,
    ),
    error(
        "rectification_z_deg",
        Unit::Deg,
        5.0,
        "the same about its optical axis: a vertical disparity growing across the image",
        |s| s.rectification_z_deg,
    ),
    error(
        "k1",
        Unit::None,
        0.5,
        "residual radial distortion of both lenses, second order, added to each lens's k1 (an ideal pinhole becomes `plumb_bob`); a radial lens's `1 + 3 k1 r^2 + 5 k2 r^4` must stay positive to 1.2 times the image corner's radius (the lens must not fold over)",
        |s| s.k1,
    ),
    error("k2", Unit::None, 0.5, "the same, fourth order", |s| s.k2),
    error(
        "k3",
        Unit::None,
        0.5,
        "the same, sixth order (added to each lens's k3)",
        |s| s.k3,
    ),
    error(
        "p1",
        Unit::None,
        0.05,
        "residual tangential distortion of both lenses, added to each lens's p1 (not for `equidistant`)",
        |s| s.p1,
    ),
    error("p2", Unit::None, 0.05, "the same, p2", |s| s.p2),
    error(
        "fy_px",
        Unit::Px,
        200.0,
        "error of both cameras' fy alone, on top of `focal_px` (a pixel aspect error)",
        |s| s.fy_px,
    ),
    error(
        "right_cy_px",
        Unit::Px,
        200.0,
        "principal row error of the right camera alone, on top of `cy_px`",
        |s| s.right_cy_px,
    ),
    error(
        "right_y_mm",
        Unit::Mm,
        100.0,
        "the right camera's centre moved along the left camera's y axis (across a rectified baseline)",
        |s| s.right_y_mm,
    ),
    error(
        "right_z_mm",
        Unit::Mm,
        100.0,
        "the same along the left camera's optical axis",
        |s| s.right_z_mm,
    ),
    sigma(
        "focal_sigma_px",
        Unit::Px,
        20.0,
        "per-trial focal error, both cameras alike, 1 sigma",
        |s| s.focal_sigma_px,
    ),
    sigma(
        "cx_sigma_px",
        Unit::Px,
        20.0,
        "per-trial principal column error, each camera its own, 1 sigma",
        |s| s.cx_sigma_px,
    ),
    sigma(
        "cy_sigma_px",
        Unit::Px,
        20.0,
        "per-trial principal row error, 1 sigma",
        |s| s.cy_sigma_px,
    ),
    sigma(
        "baseline_sigma_mm",
        Unit::Mm,
        10.0,
        "per-trial baseline error, 1 sigma",
        |s| s.baseline_sigma_mm,
    ),
    sigma(
        "rectification_sigma_deg",
        Unit::Deg,
        1.0,
        "per-trial right-camera rotation per axis, 1 sigma",
        |s| s.rectification_sigma_deg,
    ),
    sigma(
        "k1_sigma",
        Unit::None,
        0.05,
        "per-trial k1, each lens its own, 1 sigma",
        |s| s.k1_sigma,
    ),
    sigma(
        "k2_sigma",
        Unit::None,
        0.05,
        "per-trial k2, each lens its own, 1 sigma",
        |s| s.k2_sigma,
    ),
    sigma(
        "k3_sigma",
        Unit::None,
        0.05,
        "per-trial k3, each lens its own, 1 sigma",
        |s| s.k3_sigma,
    ),
    sigma(
        "p_sigma",
        Unit::None,
        0.005,
        "per-trial p1 and p2, each lens its own, 1 sigma",
        |s| s.p_sigma,
    ),
    sigma(
        "right_shift_sigma_mm",
        Unit::Mm,
        10.0,
        "per-trial move of the right camera's centre along the left camera's y and z axes, 1 sigma",
        |s| s.right_shift_sigma_mm,
    ),
];

/// A fixed error of `[rig_error]`: either sign, up to `max`.
const fn error(
    name: &'static str,
    unit: Unit,
    max: f64,
    meaning: &'static str,
    value: fn(&RigErrorSection) -> f64,
) -> KeyDoc<RigErrorSection> {
    KeyDoc::closed(name, unit, "an error", (-max, max), meaning, value)
}

/// A per-trial sigma of `[rig_error]`: 0 to `max`.
const fn sigma(
    name: &'static str,
    unit: Unit,
    max: f64,
    meaning: &'static str,
    value: fn(&RigErrorSection) -> f64,
) -> KeyDoc<RigErrorSection> {
    KeyDoc::closed(name, unit, "a per-trial sigma", (0.0, max), meaning, value)
}

/// Checks `[rig_error]` against the rig `told` (`[rig]`): each key in its range, and a fixed
/// error that gives a valid rig (a positive baseline and focal length, lenses that do not fold
/// over inside the image).
pub fn check(section: &RigErrorSection, told: &Rig) -> Result<(), KeyProblem> {
    check_keys(KEYS, section)?;
    let error = section.fixed();
    TrueRig::new(told, &error).map(drop).map_err(|why| {
        let key = match why {
            RigErrorInvalid::FoldsOver { .. } => "k1",
            RigErrorInvalid::Lens { .. } => "p1",
            RigErrorInvalid::Pinhole(_) if error.baseline_m < 0.0 => "baseline_mm",
            _ => "focal_px",
        };
        KeyProblem {
            key,
            message: why.to_string(),
        }
    })
}

/// Draws of one trial before it keeps the fixed error (a lens that folds over is drawn again).
const DRAWS: usize = 100;

/// Per-trial sigmas of the rig error, in metres and radians where they have units.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
struct RigErrorSigma {
    focal_px: f64,
    cx_px: f64,
    cy_px: f64,
    baseline_m: f64,
    rectification_rad: f64,
    k1: f64,
    k2: f64,
    p: f64,
    k3: f64,
    right_shift_m: f64,
}

impl RigErrorSigma {
    fn is_zero(&self) -> bool {
        *self == Self::default()
    }
}

/// The rig error of a scenario: fixed, plus a per-trial draw.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct RigErrorModel {
    fixed: RigError,
    sigma: RigErrorSigma,
}

impl RigErrorModel {
    /// The model of `[rig_error]`.
    pub(crate) fn of(section: &RigErrorSection) -> Self {
        Self {
            fixed: section.fixed(),
            sigma: RigErrorSigma {
                focal_px: section.focal_sigma_px,
                cx_px: section.cx_sigma_px,
                cy_px: section.cy_sigma_px,
                baseline_m: section.baseline_sigma_mm * 1e-3,
                rectification_rad: section.rectification_sigma_deg.to_radians(),
                k1: section.k1_sigma,
                k2: section.k2_sigma,
                p: section.p_sigma,
                k3: section.k3_sigma,
                right_shift_m: section.right_shift_sigma_mm * 1e-3,
            },
        }
    }

    /// Whether every trial sees the same rig.
    pub(crate) fn is_fixed(&self) -> bool {
        self.sigma.is_zero()
    }

    /// The rig `told` describes with the fixed error.
    pub(crate) fn fixed_rig(&self, told: &Rig) -> Result<TrueRig, RigErrorInvalid> {
        TrueRig::new(told, &self.fixed)
    }

    /// A trial's rig: the fixed error plus one draw of the sigmas from `rng` (drawn again where
    /// a lens would fold over inside the image; `fixed` after [`DRAWS`] such draws).
    pub(crate) fn trial_rig(&self, told: &Rig, fixed: TrueRig, rng: &mut ChaCha8Rng) -> TrueRig {
        let mut normal = |sigma: f64| -> f64 {
            let z: f64 = StandardNormal.sample(rng);
            sigma * z
        };
        let (f, s) = (&self.fixed, &self.sigma);
        for _ in 0..DRAWS {
            let mut lens = |base: LensError| LensError {
                k1: base.k1 + normal(s.k1),
                k2: base.k2 + normal(s.k2),
                ..base
            };
            let (left_lens, right_lens) = (lens(f.left_lens), lens(f.right_lens));
            let mut error = RigError {
                focal_px: f.focal_px + normal(s.focal_px),
                fy_px: f.fy_px,
                right_cy_px: f.right_cy_px,
                right_shift_m: f.right_shift_m,
                left_cx_px: f.left_cx_px + normal(s.cx_px),
                right_cx_px: f.right_cx_px + normal(s.cx_px),
                cy_px: f.cy_px + normal(s.cy_px),
                baseline_m: f.baseline_m + normal(s.baseline_m),
                right_rotation_rad: f.right_rotation_rad
                    + Vector3::from_fn(|_, _| normal(s.rectification_rad)),
                left_lens,
                right_lens,
            };
            // The sources added later draw only where they have a sigma, so that a file
            // without them draws what it drew before they were.
            let mut optional = |sigma: f64| if sigma == 0.0 { 0.0 } else { normal(sigma) };
            for lens in [&mut error.left_lens, &mut error.right_lens] {
                lens.p1 += optional(s.p);
                lens.p2 += optional(s.p);
                lens.k3 += optional(s.k3);
            }
            error.right_shift_m +=
                Vector3::new(0.0, optional(s.right_shift_m), optional(s.right_shift_m));
            if let Ok(rig) = TrueRig::new(told, &error) {
                return rig;
            }
        }
        fixed
    }
}

#[cfg(test)]
mod tests {
    use rand::SeedableRng;

    use handeye_sim::rig::{Camera, radial_coefficients, radial_is_monotonic_to};

    use super::*;

    #[test]
    fn trial_rigs_scatter_by_their_sigmas_and_never_fold_over() {
        let stereo = handeye_solver::StereoRig::reference();
        let told = Rig::from(stereo);
        let section = RigErrorSection {
            baseline_mm: 0.75,
            focal_sigma_px: 5.0,
            // Far beyond what a file may ask: some draws fold over and are drawn again.
            k1_sigma: 0.4,
            ..RigErrorSection::default()
        };
        let model = RigErrorModel::of(&section);
        assert!(!model.is_fixed());
        let fixed = model.fixed_rig(&told).unwrap();
        assert_eq!(
            fixed.rectified().unwrap().baseline_m,
            stereo.baseline_m + 0.00075
        );
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let rigs: Vec<TrueRig> = (0..400)
            .map(|_| model.trial_rig(&told, fixed, &mut rng))
            .collect();
        let focal: Vec<f64> = rigs
            .iter()
            .map(|r| r.cameras().left.intrinsics.fx_px - stereo.focal_px)
            .collect();
        let mean = focal.iter().sum::<f64>() / focal.len() as f64;
        let sd = (focal.iter().map(|f| (f - mean).powi(2)).sum::<f64>() / 399.0).sqrt();
        assert!(
            mean.abs() < 0.75 && (sd / 5.0 - 1.0).abs() < 0.1,
            "{mean} {sd}"
        );
        for rig in &rigs {
            assert_eq!(rig.right_centre(), fixed.right_centre());
            for camera in [Camera::Left, Camera::Right] {
                let drawn = rig.drawn(camera).unwrap();
                let lens = radial_coefficients(&drawn.camera.lens).unwrap();
                assert!(radial_is_monotonic_to(lens, 1.44 * drawn.corner_radius2));
            }
        }
        // The two lenses are drawn apart.
        assert!(rigs.iter().all(|r| {
            let pair = r.cameras();
            pair.left.lens != pair.right.unwrap().camera.lens
        }));
        let mut again = ChaCha8Rng::seed_from_u64(7);
        assert_eq!(model.trial_rig(&told, fixed, &mut again), rigs[0]);
    }
}

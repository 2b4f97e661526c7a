//! Gross errors in the calibration stations (`[outliers]`): its keys, their checks and
//! documentation, and each trial's plan of which stations get which error (stream 3). The
//! runner applies the plan to what the stations reported; `[robust]`'s station rejection is
//! the runner's (`runner/outliers.rs`).

use handeye_solver::Pose;
use nalgebra::{Translation3, Unit as UnitVector, UnitQuaternion, Vector3};
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};

use crate::keys::{KeyDoc, KeyProblem, Unit, check_keys};

/// Gross errors planted in the calibration stations (the seed and the spread set alike), and
/// heavy-tailed pixel noise: what real logs hold and robust estimation is for.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct OutliersSection {
    /// Fraction of each calibration set whose reported flange pose carries a gross error
    /// (rounded to whole stations, drawn per trial). Default: 0.
    pub robot_fraction: f64,
    /// Rotation of that error about a random axis through the flange, degrees. Default: 2.
    pub robot_rotation_deg: f64,
    /// Translation of that error in a random direction, millimetres. Default: 20.
    pub robot_translation_mm: f64,
    /// Fraction of each calibration set whose board detection is mislabelled: every point takes
    /// the label of the point opposite it through the board centre, so the board pose the
    /// stereo points give is turned 180 degrees about the board normal. Other stations than
    /// the robot errors'. Default: 0.
    pub board_fraction: f64,
    /// Student-t pixel noise in the analytic observer with these degrees of freedom (> 2),
    /// scaled so that its standard deviation is the pixel sigma; absent: Gaussian.
    pub pixel_t_dof: Option<f64>,
}

impl Default for OutliersSection {
    fn default() -> Self {
        Self {
            robot_fraction: 0.0,
            robot_rotation_deg: 2.0,
            robot_translation_mm: 20.0,
            board_fraction: 0.0,
            pixel_t_dof: None,
        }
    }
}

/// The keys of `[outliers]` with a range (`pixel_t_dof` is checked apart: it may be absent).
pub const KEYS: &[KeyDoc<OutliersSection>] = &[
    KeyDoc::closed(
        "robot_fraction",
        Unit::Fraction,
        "a fraction",
        (0.0, 0.5),
        "fraction of each calibration set (rounded to whole stations) whose reported \
                  flange pose carries a gross error",
        |s| s.robot_fraction,
    ),
    KeyDoc::closed(
        "robot_rotation_deg",
        Unit::Deg,
        "an angle",
        (0.0, 180.0),
        "that error's rotation about a random axis through the flange",
        |s| s.robot_rotation_deg,
    ),
    KeyDoc::closed(
        "robot_translation_mm",
        Unit::Mm,
        "a distance",
        (0.0, 1000.0),
        "its translation in a random direction",
        |s| s.robot_translation_mm,
    ),
    KeyDoc::closed(
        "board_fraction",
        Unit::Fraction,
        "a fraction",
        (0.0, 0.5),
        "fraction of each calibration set, other stations than the robot errors', whose \
                  board is mislabelled end for end (point `k` of `n` reported as `n - 1 - k`: \
                  the board pose turned 180 deg about its normal, a flipped detection); with \
                  `robot_fraction` at most 0.5",
        |s| s.board_fraction,
    ),
];

/// The key table's row of the optional `pixel_t_dof`.
pub const PIXEL_T_DOF_ROW: &str = "| `pixel_t_dof` | - | over 2 to 1e6, or absent | absent \
    (Gaussian) | Student-t pixel noise with these degrees of freedom in the analytic observer, \
    scaled to the pixel sigma |\n";

/// Checks `[outliers]`: each key in its range, the two fractions at most half the stations
/// together (least median of squares breaks down at half), and `pixel_t_dof` over 2.
pub fn check(section: &OutliersSection) -> Result<(), KeyProblem> {
    check_keys(KEYS, section)?;
    let together = section.robot_fraction + section.board_fraction;
    if together > 0.5 {
        return Err(KeyProblem {
            key: "board_fraction",
            message: format!(
                "expected at most 0.5 together with robot_fraction (least median of squares \
                 breaks down at half the stations), got {together}"
            ),
        });
    }
    match section.pixel_t_dof {
        Some(dof) if !(dof > 2.0 && dof <= 1e6) => Err(KeyProblem {
            key: "pixel_t_dof",
            message: format!(
                "expected degrees of freedom in (2, 1e6] (the noise needs a finite variance), \
                 got {dof}"
            ),
        }),
        _ => Ok(()),
    }
}

/// A gross error planted in one calibration station.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Planted {
    /// The reported flange pose is off by this flange-frame error (applied on the right).
    Robot(Pose),
    /// The board's point labels are turned end for end.
    Board,
}

/// The gross errors of a scenario, in metres and radians.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct OutlierModel {
    robot_fraction: f64,
    robot_rotation_rad: f64,
    robot_translation_m: f64,
    board_fraction: f64,
}

impl OutlierModel {
    /// The model of `[outliers]`.
    pub(crate) fn of(section: &OutliersSection) -> Self {
        Self {
            robot_fraction: section.robot_fraction,
            robot_rotation_rad: section.robot_rotation_deg.to_radians(),
            robot_translation_m: section.robot_translation_mm * 1e-3,
            board_fraction: section.board_fraction,
        }
    }

    /// Which of `n` calibration stations get a gross error: a random `robot_fraction` of them
    /// (rounded) an error of the reported flange pose, a random `board_fraction` of the others
    /// a board whose labels are turned end for end. Draws nothing where both fractions round
    /// to no station.
    pub(crate) fn plan(&self, n: usize, rng: &mut ChaCha8Rng) -> Vec<Option<Planted>> {
        let robot = (self.robot_fraction * n as f64).round() as usize;
        let board = ((self.board_fraction * n as f64).round() as usize).min(n - robot.min(n));
        let mut planted = vec![None; n];
        if robot + board == 0 {
            return planted;
        }
        // The first `robot + board` of a partial Fisher-Yates shuffle.
        let mut order: Vec<usize> = (0..n).collect();
        for i in 0..robot + board {
            let j = rng.random_range(i..n);
            order.swap(i, j);
        }
        for (k, &i) in order[..robot + board].iter().enumerate() {
            planted[i] = Some(if k < robot {
                Planted::Robot(self.robot_error(rng))
            } else {
                Planted::Board
            });
        }
        planted
    }

    /// A flange-frame error of the configured size: a rotation about a random axis and a
    /// translation in a random direction.
    fn robot_error(&self, rng: &mut ChaCha8Rng) -> Pose {
        let mut direction = || -> UnitVector<Vector3<f64>> {
            loop {
                let v: Vector3<f64> = Vector3::from_fn(|_, _| StandardNormal.sample(rng));
                if let Some(unit) = UnitVector::try_new(v, 1e-9) {
                    return unit;
                }
            }
        };
        let axis = direction();
        let shift = direction().into_inner() * self.robot_translation_m;
        Pose::from_parts(
            Translation3::from(shift),
            UnitQuaternion::from_axis_angle(&axis, self.robot_rotation_rad),
        )
    }
}

#[cfg(test)]
mod tests {
    use rand::SeedableRng;

    use super::*;

    /// Each range, the fractions together and the degrees of freedom, located at their key.
    #[test]
    fn out_of_range_keys_are_named() {
        let with = |edit: fn(&mut OutliersSection)| {
            let mut s = OutliersSection::default();
            edit(&mut s);
            check(&s).err().map(|p| (p.key, p.message))
        };
        assert_eq!(with(|_| {}), None);
        let (key, message) = with(|s| s.robot_fraction = 0.6).unwrap();
        assert_eq!(key, "robot_fraction");
        assert_eq!(message, "expected a fraction from 0 to 0.5, got 0.6");
        let (key, message) = with(|s| s.robot_rotation_deg = 200.0).unwrap();
        assert_eq!(key, "robot_rotation_deg");
        assert_eq!(message, "expected an angle from 0 to 180 degrees, got 200");
        let (key, _) = with(|s| {
            s.robot_fraction = 0.3;
            s.board_fraction = 0.3;
        })
        .unwrap();
        assert_eq!(key, "board_fraction");
        let (key, _) = with(|s| s.pixel_t_dof = Some(2.0)).unwrap();
        assert_eq!(key, "pixel_t_dof");
    }

    /// The plan gives the configured counts, robot errors of the configured size, and draws
    /// nothing where both fractions round to no station.
    #[test]
    fn plans_plant_the_configured_counts() {
        let model = OutlierModel::of(&OutliersSection {
            robot_fraction: 0.2,
            board_fraction: 0.1,
            ..OutliersSection::default()
        });
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let plan = model.plan(20, &mut rng);
        let robots: Vec<Pose> = plan
            .iter()
            .filter_map(|p| match p {
                Some(Planted::Robot(e)) => Some(*e),
                _ => None,
            })
            .collect();
        assert_eq!(robots.len(), 4);
        assert_eq!(
            plan.iter().filter(|p| **p == Some(Planted::Board)).count(),
            2
        );
        for e in robots {
            assert!((e.rotation.angle().to_degrees() - 2.0).abs() < 1e-9);
            assert!((e.translation.vector.norm() - 0.020).abs() < 1e-12);
        }
        let none = OutlierModel::of(&OutliersSection::default());
        let mut untouched = ChaCha8Rng::seed_from_u64(3);
        assert!(none.plan(20, &mut untouched).iter().all(Option::is_none));
        assert_eq!(untouched, ChaCha8Rng::seed_from_u64(3));
    }
}

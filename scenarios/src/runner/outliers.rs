//! Gross errors planted in the calibration stations (`[outliers]`), and the station rejection
//! the `-robust` methods run first (`[robust]`).

use handeye_solver::{
    CalibrationData, Method, Pose, RobustOptions, SeedProtocol, SolveOptions, reject_outliers,
};
use nalgebra::{Translation3, Unit, UnitQuaternion, Vector3};
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

use crate::scenario::{MethodId, OutliersSection};

use super::observed::Observed;

/// The gross errors of a scenario, in metres and radians.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct OutlierModel {
    robot_fraction: f64,
    robot_rotation_rad: f64,
    robot_translation_m: f64,
    board_fraction: f64,
}

impl OutlierModel {
    /// The model of `[outliers]`.
    pub(super) fn of(section: &OutliersSection) -> Self {
        Self {
            robot_fraction: section.robot_fraction,
            robot_rotation_rad: section.robot_rotation_deg.to_radians(),
            robot_translation_m: section.robot_translation_mm * 1e-3,
            board_fraction: section.board_fraction,
        }
    }

    /// Corrupts a random `robot_fraction` of `observed` (rounded) with a gross error of the
    /// reported flange pose, and a random `board_fraction` of the others with a board whose
    /// `board_points` labels are turned end for end. Returns, per station, whether it was
    /// corrupted. Draws nothing where both fractions round to no station.
    pub(super) fn plant(
        &self,
        observed: &mut [Observed],
        board_points: usize,
        rng: &mut ChaCha8Rng,
    ) -> Vec<bool> {
        let n = observed.len();
        let robot = (self.robot_fraction * n as f64).round() as usize;
        let board = ((self.board_fraction * n as f64).round() as usize).min(n - robot.min(n));
        let mut planted = vec![false; n];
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
            planted[i] = true;
            if k < robot {
                let error = self.robot_error(rng);
                let reported = &mut observed[i].robot.reported_base_from_flange;
                *reported *= error;
            } else if let Ok(seen) = &mut observed[i].seen {
                for point in &mut seen.points {
                    point.id = board_points - 1 - point.id;
                }
            }
        }
        planted
    }

    /// A flange-frame error of the configured size: a rotation about a random axis and a
    /// translation in a random direction.
    fn robot_error(&self, rng: &mut ChaCha8Rng) -> Pose {
        let mut direction = || -> Unit<Vector3<f64>> {
            loop {
                let v: Vector3<f64> = Vector3::from_fn(|_, _| StandardNormal.sample(rng));
                if let Some(unit) = Unit::try_new(v, 1e-9) {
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

/// The stations of `data` (ascending indices) that a least-median-of-squares fit rejects:
/// a fit of `method` itself where it works on poses, else of `tsai-lenz` (methods that need
/// board points and methods outside handeye are run on what survives, not fitted here).
pub(super) fn reject(
    method: MethodId,
    data: &CalibrationData,
    options: &RobustOptions,
) -> Result<Vec<usize>, String> {
    let generator = match method {
        MethodId::BuiltIn(m) if m.uses_poses_only() => m,
        _ => Method::TsaiLenz,
    };
    let pairs = data.pose_pairs().map_err(|e| e.to_string())?;
    reject_outliers(generator, &pairs, &SolveOptions::default(), options)
        .map(|r| r.rejected)
        .map_err(|e| format!("station rejection: {e}"))
}

/// `data` without the `rejected` stations (ascending). Seed roles are renumbered; where the
/// home station was rejected there is no protocol left, and a seed method says so.
pub(super) fn without(data: &CalibrationData, rejected: &[usize]) -> CalibrationData {
    let kept = |i: usize| rejected.binary_search(&i).is_err();
    // New index of kept station `i`: `i` less the rejected stations before it.
    let renumber = |i: usize| i - rejected.partition_point(|&r| r < i);
    let roles = |stations: &[usize]| -> Vec<usize> {
        stations
            .iter()
            .filter(|&&i| kept(i))
            .map(|&i| renumber(i))
            .collect()
    };
    CalibrationData {
        rig: data.rig,
        board: data.board.clone(),
        stations: data
            .stations
            .iter()
            .enumerate()
            .filter(|(i, _)| kept(*i))
            .map(|(_, s)| s.clone())
            .collect(),
        protocol: data.protocol.as_ref().and_then(|p| {
            kept(p.home).then(|| SeedProtocol {
                home: renumber(p.home),
                translations: roles(&p.translations),
                rotations: roles(&p.rotations),
            })
        }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use handeye_solver::reference::ReferenceSetup;

    #[test]
    fn rejected_stations_leave_and_the_seed_roles_follow() {
        let data = ReferenceSetup::seed_protocol()
            .observe_exact()
            .expect("the reference set-up is observable");
        let protocol = data.protocol.clone().expect("the seed set-up has roles");
        let dropped = [protocol.translations[0], protocol.rotations[1]];
        let mut rejected = dropped.to_vec();
        rejected.sort_unstable();
        let out = without(&data, &rejected);
        assert_eq!(out.stations.len(), data.stations.len() - 2);
        let roles = out.protocol.expect("home was kept");
        assert_eq!(roles.translations.len(), protocol.translations.len() - 1);
        assert_eq!(roles.rotations.len(), protocol.rotations.len() - 1);
        // Every renumbered role points at the station it pointed at before.
        let old: Vec<usize> = protocol.translations[1..].to_vec();
        for (new, old) in roles.translations.iter().zip(&old) {
            assert_eq!(out.stations[*new], data.stations[*old]);
        }
        assert_eq!(out.stations[roles.home], data.stations[protocol.home]);
        assert!(without(&data, &[protocol.home]).protocol.is_none());
    }
}

//! The station rejection the `-robust` methods run first (`[robust]`); the gross errors it is
//! for are planted by `crate::sources::outliers`.

use handeye_solver::monocular::MonoCalibrationData;
use handeye_solver::{
    CalibrationData, Method, PosePair, RobustOptions, SeedProtocol, SolveOptions, reject_outliers,
};

use crate::scenario::MethodId;

/// The stations (ascending indices) whose `pairs` (each station's robot and board pose, in the
/// set-up's eye-to-hand form) a least-median-of-squares fit rejects: a fit of `method` itself
/// where it works on poses, else of `tsai-lenz` (methods that need board points and methods
/// outside handeye are run on what survives, not fitted here).
pub(super) fn reject(
    method: MethodId,
    pairs: handeye_solver::Result<Vec<PosePair>>,
    options: &RobustOptions,
) -> Result<Vec<usize>, String> {
    let generator = match method {
        MethodId::BuiltIn(m) if m.uses_poses_only() => m,
        _ => Method::TsaiLenz,
    };
    let pairs = pairs.map_err(|e| e.to_string())?;
    reject_outliers(generator, &pairs, &SolveOptions::default(), options)
        .map(|r| r.rejected)
        .map_err(|e| format!("station rejection: {e}"))
}

/// `data` without the `rejected` stations (ascending). Seed roles are renumbered; where the
/// home station was rejected there is no protocol left, and a seed method says so.
pub(super) fn without(data: &CalibrationData, rejected: &[usize]) -> CalibrationData {
    CalibrationData {
        rig: data.rig,
        board: data.board.clone(),
        stations: kept(&data.stations, rejected),
        protocol: kept_roles(data.protocol.as_ref(), rejected),
    }
}

/// [`without`] for one camera's `data`.
pub(super) fn without_monocular(
    data: &MonoCalibrationData,
    rejected: &[usize],
) -> MonoCalibrationData {
    MonoCalibrationData {
        rig: data.rig,
        board: data.board.clone(),
        stations: kept(&data.stations, rejected),
        protocol: kept_roles(data.protocol.as_ref(), rejected),
    }
}

/// `stations` without the `rejected` ones (ascending indices).
fn kept<T: Clone>(stations: &[T], rejected: &[usize]) -> Vec<T> {
    stations
        .iter()
        .enumerate()
        .filter(|(i, _)| rejected.binary_search(i).is_err())
        .map(|(_, s)| s.clone())
        .collect()
}

/// The seed roles of `protocol` renumbered for the stations left after the `rejected` ones;
/// `None` where the home station was rejected.
fn kept_roles(protocol: Option<&SeedProtocol>, rejected: &[usize]) -> Option<SeedProtocol> {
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
    protocol.and_then(|p| {
        kept(p.home).then(|| SeedProtocol {
            home: renumber(p.home),
            translations: roles(&p.translations),
            rotations: roles(&p.rotations),
        })
    })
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

//! A sweep's `cells.csv`: one row per finished cell and method, every metric's statistics with
//! the bound, coverage and quality figures, at fixed precision.

use std::fmt::Write as _;

use handeye_scenarios::metric::{Metric, Statistic};
use handeye_scenarios::sweep::{AxisValue, CellMethod, CellRecord};

/// The quality figures some method of `records` had, by name, in the order first met.
pub(super) fn quality_figures(records: &[CellRecord]) -> Vec<&str> {
    let mut figures: Vec<&str> = Vec::new();
    for q in records
        .iter()
        .flat_map(|r| &r.methods)
        .flat_map(|m| &m.quality)
    {
        if !figures.contains(&q.figure.as_str()) {
            figures.push(&q.figure);
        }
    }
    figures
}

/// `cells.csv` of finished cells (from one or many shard folders): one row per cell and
/// method, the axis values, median (with its 95 % interval, `_median_ci95_low`/`_high`), mean
/// and p90 of every metric, the Cramer-Rao bound (RMS)
/// and the median it implies; where methods stated covariances, each block's 68 % and 95 %
/// coverage (`<block>_coverage_68`/`_95`), and where trials had quality figures, each figure's
/// rank correlation with the camera's errors (`<figure>_rho_<metric>`); in
/// cell then method order with fixed precision.
pub fn cells_csv(records: &[CellRecord]) -> String {
    let mut out = String::new();
    let Some(first) = records.first() else {
        return out;
    };
    let setup = first.setup;
    let mut header: Vec<String> = vec!["cell".into()];
    header.extend(first.values.iter().map(|v| v.key.clone()));
    header.extend(["method".into(), "trials".into(), "pixel_sigma_px".into()]);
    for m in Metric::ALL {
        let name = m.name(setup);
        header.push(format!("{name}_median"));
        header.push(format!("{name}_median_ci95_low"));
        header.push(format!("{name}_median_ci95_high"));
        for s in [Statistic::Mean, Statistic::P90] {
            header.push(format!("{name}_{}", s.name()));
        }
    }
    for prefix in ["crb", "crb_median"] {
        for m in [Metric::BaseCamRot, Metric::BaseCamTrans] {
            header.push(format!("{prefix}_{}", m.name(setup)));
        }
    }
    // One-camera sweeps add the cells' board-pose counts.
    let board_poses = records.iter().any(|r| r.board_poses.is_some());
    if board_poses {
        header.extend(
            [
                "board_poses",
                "flipped_board_poses",
                "ambiguous_board_poses",
            ]
            .map(String::from),
        );
    }
    // Cells whose methods stated covariances or had quality figures add their coverage and
    // rank correlations, by the names `summary.json` gives them.
    let uncertainty: Vec<String> = records
        .iter()
        .flat_map(|r| &r.methods)
        .find_map(|m| m.uncertainty.as_ref())
        .map(|u| u.blocks.keys().cloned().collect())
        .unwrap_or_default();
    for block in &uncertainty {
        header.push(format!("{block}_coverage_68"));
        header.push(format!("{block}_coverage_95"));
    }
    let figures = quality_figures(records);
    let camera = [Metric::BaseCamRot, Metric::BaseCamTrans].map(|m| m.name(setup));
    for figure in &figures {
        header.extend(camera.map(|c| format!("{figure}_rho_{c}")));
    }
    let _ = writeln!(out, "{}", header.join(","));
    for r in records {
        for CellMethod {
            method,
            metrics,
            uncertainty: stated,
            quality,
        } in &r.methods
        {
            let mut row: Vec<String> = vec![r.cell.to_string()];
            row.extend(r.values.iter().map(AxisValue::text));
            row.extend([
                method.clone(),
                r.trials.to_string(),
                format!("{:.6}", r.pixel_sigma_px),
            ]);
            for m in metrics.values() {
                let [low, high] = match m.and_then(|v| v.median_ci95) {
                    Some(ci) => ci.map(|x| format!("{x:.9}")),
                    None => [String::new(), String::new()],
                };
                match m {
                    Some(v) => {
                        row.push(format!("{:.9}", v.median));
                        row.extend([low, high]);
                        row.extend([v.mean, v.p90].map(|x| format!("{x:.9}")));
                    }
                    None => row.extend(std::iter::repeat_n(String::new(), 5)),
                }
            }
            for bound in [r.cramer_rao, r.cramer_rao_median] {
                match bound {
                    Some(b) => row.extend(b.values().map(|x| format!("{x:.9}"))),
                    None => row.extend(["".into(), "".into()]),
                }
            }
            if board_poses {
                let c = r.board_poses;
                row.extend(
                    [
                        c.map(|c| c.stations),
                        c.map(|c| c.flipped),
                        c.map(|c| c.ambiguous),
                    ]
                    .map(|v| v.map_or(String::new(), |v| v.to_string())),
                );
            }
            for block in &uncertainty {
                let coverage = stated.as_ref().and_then(|u| u.blocks.get(block));
                row.extend(match coverage {
                    Some(c) => [c.coverage_68, c.coverage_95].map(|x| format!("{x:.4}")),
                    None => [String::new(), String::new()],
                });
            }
            for figure in &figures {
                let q = quality.iter().find(|q| q.figure == *figure);
                row.extend(camera.map(|c| {
                    q.and_then(|q| q.rank_correlation.get(c).copied().flatten())
                        .map_or(String::new(), |rho| format!("{rho:.4}"))
                }));
            }
            let _ = writeln!(out, "{}", row.join(","));
        }
    }
    out
}

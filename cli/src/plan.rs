//! `handeye plan`: choose a scenario's spread stations to minimise the Cramer-Rao bound of the
//! camera's unknown, and write `stations.csv`, `plan.json`, `plan.md` and
//! `stations.{svg,png,pdf}`.

use std::path::Path;
use std::process::ExitCode;
use std::time::Instant;

use anyhow::{Context, Result};
use handeye_reports::plan::{PlanContext, plan_json, plan_markdown, stations_csv, stations_svg};
use handeye_reports::{FigureWidth, significant};
use handeye_scenarios::runner::{Experiment, PlanTarget, Targeted};
use handeye_scenarios::scenario::{KeyValue, PlanObjective, Scenario};

use crate::console::outln;
use crate::output::{write_file, write_plot};

/// What to plan.
pub struct Request<'a> {
    /// The scenario (read from its file, or the Python package's dict); the reference set-up
    /// without one.
    pub scenario: Option<Scenario>,
    /// Stations to plan (default: the scenario's spread count); with a target, the most.
    pub stations: Option<usize>,
    /// Candidates to draw (default: the file's `plan_candidates`).
    pub candidates: Option<usize>,
    /// The objective (default: the file's `plan_objective`).
    pub objective: Option<PlanObjective>,
    /// Order the stations for good prefixes.
    pub order: bool,
    /// The smallest plan reaching these bounds instead of a given size.
    pub target: PlanTarget,
    /// The output folder.
    pub out: &'a Path,
    /// The figure's printed width.
    pub figure_width: Option<FigureWidth>,
}

/// With a target and no `--stations`, the most stations planned, as a multiple of the
/// scenario's spread count.
pub const TARGET_CAP_FACTOR: usize = 4;

/// Plans the stations and writes the plan's files: exit 0, or 1 where no plan from the
/// candidates reaches the target, or none of the most stations allowed does (the plan of that
/// many is written, with a warning that says about how many would).
pub fn plan(request: &Request<'_>) -> Result<ExitCode> {
    let started = Instant::now();
    let (scenario, name) = match &request.scenario {
        Some(scenario) => (scenario.clone(), scenario.path.display().to_string()),
        None => (Scenario::reference(), "the reference set-up".to_string()),
    };
    let to_key = |n: usize| KeyValue::Integer(i64::try_from(n).unwrap_or(i64::MAX));
    let overrides: Vec<(&str, &str, KeyValue)> = [
        ("--stations", "protocol.spread_stations", request.stations),
        (
            "--candidates",
            "protocol.plan_candidates",
            request.candidates,
        ),
    ]
    .into_iter()
    .filter_map(|(option, key, v)| v.map(|v| (option, key, to_key(v))))
    .collect();
    let setup = scenario.file.setup;
    let experiment = Experiment::new(scenario.with_overrides(&overrides)?, None, Some(1))?;
    let planner = experiment.planner(request.objective)?;
    let drawn = started.elapsed();
    let targeted = request.target.translation_mm.is_some() || request.target.rotation_deg.is_some();
    // With a target, at most --stations, else a few times the scenario's spread set.
    let most = request
        .stations
        .unwrap_or(TARGET_CAP_FACTOR * experiment.spread_count());
    let mut reached = true;
    let plan = if targeted {
        match planner.smallest(&request.target, request.order, most)? {
            Targeted::Met(p) => p,
            Targeted::Capped { plan, needed } => {
                eprintln!(
                    "warning: the target needs more than the {most} stations planned at most \
                     ({}): at least about {needed} (the bound falls no faster than 1 / \
                     sqrt(stations)); wrote the plan of {most}, which does not reach it; give a \
                     larger --stations, or relax the target",
                    if request.stations.is_some() {
                        "--stations".to_string()
                    } else {
                        format!("{TARGET_CAP_FACTOR}x the scenario's spread_stations")
                    }
                );
                reached = false;
                plan
            }
            Targeted::Unreachable => {
                eprintln!(
                    "no plan from the {} candidates reaches the target (all of them together \
                     do not): draw more (--candidates), widen the spread keys or relax it",
                    planner.candidates()
                );
                return Ok(ExitCode::from(1));
            }
        }
    } else {
        planner.plan(experiment.spread_count(), request.order)?
    };
    let target = targeted.then(|| {
        let mut parts = Vec::new();
        if let Some(mm) = request.target.translation_mm {
            parts.push(format!("{mm} mm"));
        }
        if let Some(deg) = request.target.rotation_deg {
            parts.push(format!("{deg} deg"));
        }
        format!(
            "a 1-sigma bound of the camera's unknown of {}",
            parts.join(" and ")
        )
    });
    let out = request.out;
    write_file(&out.join("stations.csv"), stations_csv(&plan))?;
    let context = PlanContext {
        scenario: &name,
        setup,
        ordered: request.order,
        target,
        reached,
        cameras: experiment.cameras(),
    };
    write_file(&out.join("plan.md"), plan_markdown(&plan, &context))?;
    write_file(
        &out.join("plan.json"),
        plan_json(&plan, &context).context("plan.json")?,
    )?;
    write_plot(
        out,
        "stations",
        &stations_svg(&plan.view, request.figure_width)?,
        request.figure_width,
    )?;
    let (p, r) = (&plan.predicted, &plan.random_median);
    outln!(
        "planned {} of {} candidates in {:.1} s ({:.1} s drawing them): the camera's 1-sigma \
         bound {} deg / {} mm, random stations {} deg / {} mm (median of {} sets)",
        plan.stations.len(),
        plan.candidates,
        started.elapsed().as_secs_f64(),
        drawn.as_secs_f64(),
        significant(p.base_cam_rot_deg),
        significant(p.base_cam_trans_mm),
        significant(r.base_cam_rot_deg),
        significant(r.base_cam_trans_mm),
        plan.random_sets
    );
    outln!(
        "wrote {}/{{stations.csv, plan.json, plan.md, stations.svg, stations.png, stations.pdf}}",
        out.display()
    );
    Ok(if reached {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    })
}

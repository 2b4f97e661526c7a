//! A station plan's files (`handeye plan`): `stations.csv` (joints in degrees and the flange
//! pose, the robot file `calibrate --images` reads), `plan.json` (everything, for programs),
//! `plan.md` (the predicted errors against random stations) and the figure of the planned
//! stations seen from the rig's left camera.

use std::fmt::Write as _;

use handeye_scenarios::runner::{PlanView, StationPlan};
use handeye_scenarios::scenario::PlanObjective;
use handeye_solver::{SetUp, SolutionSigma};
use plotters::prelude::*;

use crate::{FigureWidth, PlotError};

/// `stations.csv`: per planned station its frame name (`station_00`, ...), the commanded
/// joints in degrees, the flange pose by the nominal kinematics (`base_ee_meas_*`: metres and a
/// w, x, y, z quaternion, the columns `calibrate`'s robot files use) and the bound of the camera's
/// unknown with the stations so far (empty while they do not determine it).
pub fn stations_csv(plan: &StationPlan) -> String {
    let mut out = String::from(
        "frame,candidate,q1_deg,q2_deg,q3_deg,q4_deg,q5_deg,q6_deg,base_ee_meas_px,\
         base_ee_meas_py,base_ee_meas_pz,base_ee_meas_qw,base_ee_meas_qx,base_ee_meas_qy,\
         base_ee_meas_qz,prefix_cam_rot_deg,prefix_cam_trans_mm\n",
    );
    for (k, s) in plan.stations.iter().enumerate() {
        let _ = write!(out, "station_{k:02},{}", s.candidate);
        for q in s.joints_rad.iter() {
            let _ = write!(out, ",{:.6}", q.to_degrees());
        }
        let t = s.base_from_flange.translation.vector;
        let r = s.base_from_flange.rotation;
        let _ = write!(
            out,
            ",{:.9},{:.9},{:.9},{:.12},{:.12},{:.12},{:.12}",
            t.x, t.y, t.z, r.w, r.i, r.j, r.k
        );
        match &s.prefix_bound {
            Some(b) => {
                let _ = writeln!(out, ",{:.6},{:.6}", b.base_cam_rot_deg, b.base_cam_trans_mm);
            }
            None => out.push_str(",,\n"),
        }
    }
    out
}

/// What `plan.md` says besides the plan: where it came from.
pub struct PlanContext<'a> {
    /// The scenario file.
    pub scenario: &'a str,
    /// The set-up.
    pub setup: SetUp,
    /// Whether the stations were ordered for good prefixes.
    pub ordered: bool,
    /// The target the plan's size was chosen for, in words (`None`: the size was given).
    pub target: Option<String>,
    /// Whether the plan reaches that target (`false`: it is the plan of the most stations
    /// allowed, which does not).
    pub reached: bool,
    /// Cameras that see the board: 2, or 1 (the rig's left camera alone).
    pub cameras: u32,
}

/// The version of `plan.json`'s layout (`docs/schemas/plan.v1.schema.json`).
pub const PLAN_SCHEMA_VERSION: u32 = 1;

/// A bound's four figures as a JSON object in the set-up's names (`base_cam_rot_deg`, ...).
fn figures_json(setup: SetUp, s: &SolutionSigma) -> serde_json::Value {
    figures(setup, s)
        .into_iter()
        .map(|(name, v)| (name, serde_json::json!(v)))
        .collect::<serde_json::Map<_, _>>()
        .into()
}

/// `plan.json` (pretty JSON, `docs/schemas/plan.v1.schema.json`): the plan, what it predicts
/// against random stations, and each station's joints (degrees), flange pose (4x4 row-major,
/// metres) and bound so far.
pub fn plan_json(
    plan: &StationPlan,
    context: &PlanContext<'_>,
) -> Result<String, serde_json::Error> {
    let setup = context.setup;
    let stations: Vec<serde_json::Value> = plan
        .stations
        .iter()
        .enumerate()
        .map(|(k, s)| {
            serde_json::json!({
                "frame": format!("station_{k:02}"),
                "candidate": s.candidate,
                "joints_deg": s.joints_rad.iter().map(|q| q.to_degrees()).collect::<Vec<_>>(),
                "base_from_flange": handeye_solver::pose_rows(&s.base_from_flange),
                "prefix_bound": s.prefix_bound.as_ref().map(|b| figures_json(setup, b)),
            })
        })
        .collect();
    let json = serde_json::json!({
        "schema_version": PLAN_SCHEMA_VERSION,
        "scenario": context.scenario,
        "setup": setup.name(),
        "objective": plan.objective.name(),
        "candidates": plan.candidates,
        "exchanges": plan.exchanges,
        "ordered": context.ordered,
        "target": context.target,
        "predicted": figures_json(setup, &plan.predicted),
        "random_median": figures_json(setup, &plan.random_median),
        "random_sets": plan.random_sets,
        "stations": stations,
    });
    serde_json::to_string_pretty(&json).map(|text| text + "\n")
}

/// The four figures of a bound in the set-up's names, with units.
fn figures(setup: SetUp, s: &SolutionSigma) -> [(String, f64); 4] {
    let [cam, other] = setup.error_prefixes();
    [
        (format!("{cam}_rot_deg"), s.base_cam_rot_deg),
        (format!("{cam}_trans_mm"), s.base_cam_trans_mm),
        (format!("{other}_rot_deg"), s.flange_target_rot_deg),
        (format!("{other}_trans_mm"), s.flange_target_trans_mm),
    ]
}

/// `plan.md`: the plan's predicted 1-sigma errors (its Cramer-Rao bound) next to the median
/// bound of the scenario's random spread sets of the same size, and the stations.
pub fn plan_markdown(plan: &StationPlan, context: &PlanContext<'_>) -> String {
    let n = plan.stations.len();
    let cell = format!(
        "{}, {}",
        context.setup.name(),
        if context.cameras == 1 {
            "one camera: the rig's left camera alone, the monocular bound"
        } else {
            "two cameras"
        }
    );
    let mut md = format!(
        "# Station plan: {n} stations\n\n\
         Scenario `{}` ({}). {} candidate stations were drawn as the scenario draws its spread \
         stations (reachable, collision-free, the board in view of the rig); the {n} chosen \
         minimise the Cramer-Rao bound's mean squared error of the camera's {} under the \
         scenario's pixel and robot noise, greedily and then by exchange ({} swaps).{}\n\n",
        context.scenario,
        cell,
        plan.candidates,
        match plan.objective {
            PlanObjective::Both => "position and rotation (at the working distance)",
            PlanObjective::Translation => "translation",
            PlanObjective::Rotation => "rotation",
        },
        plan.exchanges,
        match &context.target {
            Some(t) if context.reached => format!(" {n} is the smallest plan that reaches {t}."),
            Some(t) => format!(
                " **{n} stations, the most allowed, do not reach {t}**: the plan of {n} is \
                 shown."
            ),
            None => String::new(),
        },
    );
    md.push_str(
        "## Predicted 1-sigma errors\n\n\
         The bound is the RMS error an efficient method (ml-refine) reaches at the nominal \
         set-up; model errors (rig, DH, dynamics) add bias it does not show.\n\n\
         | figure | planned | random (median) | planned / random |\n|---|---:|---:|---:|\n",
    );
    let (planned, random) = (
        figures(context.setup, &plan.predicted),
        figures(context.setup, &plan.random_median),
    );
    for ((name, p), (_, r)) in planned.iter().zip(&random) {
        let _ = writeln!(
            md,
            "| `{name}` | {} | {} | {:.3} |",
            crate::tick(*p),
            crate::tick(*r),
            p / r
        );
    }
    let _ = writeln!(
        md,
        "\nRandom: the median bound of the scenario's first {} spread sets of {n} stations \
         (the sets its trials draw).\n",
        plan.random_sets
    );
    let _ = writeln!(
        md,
        "## Stations\n\n{}\n\n| station | candidate | joints, deg | camera rotation, deg | camera \
         position, mm |\n|---|---:|---|---:|---:|",
        if context.ordered {
            "In an order that keeps every prefix well conditioned: the last two columns are the \
             bound with the stations up to that row, so a user who stops early knows what \
             they have."
        } else {
            "In the order chosen; the last two columns are the bound with the stations up to \
             that row (`--order` sorts them so that every prefix is good)."
        }
    );
    for (k, s) in plan.stations.iter().enumerate() {
        let joints: Vec<String> = s
            .joints_rad
            .iter()
            .map(|q| format!("{:.2}", q.to_degrees()))
            .collect();
        let (rot, trans) = s
            .prefix_bound
            .as_ref()
            .map_or(("-".into(), "-".into()), |b| {
                (
                    crate::tick(b.base_cam_rot_deg),
                    crate::tick(b.base_cam_trans_mm),
                )
            });
        let _ = writeln!(
            md,
            "| {k} | {} | {} | {rot} | {trans} |",
            s.candidate,
            joints.join(", ")
        );
    }
    md.push_str(
        "\n`stations.csv` has the joints and the flange poses (the columns `calibrate`'s robot \
         files use); `stations.svg` shows the board at each station in the left image.\n",
    );
    md
}

/// The planned stations seen from the left camera: the image frame, the board's centre at
/// every candidate (grey) and its outline at each planned station, numbered in the plan's
/// order.
pub fn stations_svg(view: &PlanView, width: Option<FigureWidth>) -> Result<String, PlotError> {
    let err = |e: &dyn std::fmt::Display| PlotError(e.to_string());
    let (w, h) = (f64::from(view.image_px.0), f64::from(view.image_px.1));
    // The smallest text, the labels, is 12 px.
    let canvas = width.map_or(900, |f| f.canvas_px(12.0));
    let size = (canvas, (f64::from(canvas) * h / w) as u32 + 60);
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, size).into_drawing_area();
        root.fill(&WHITE).map_err(|e| err(&e))?;
        let mut chart = ChartBuilder::on(&root)
            .caption(
                "planned stations in the left image (grey: candidates)",
                ("sans-serif", 14),
            )
            .margin(10)
            .x_label_area_size(30)
            .y_label_area_size(45)
            .build_cartesian_2d(0f64..w, h..0f64)
            .map_err(|e| err(&e))?;
        chart
            .configure_mesh()
            .x_label_formatter(&|v| format!("{v:.0}"))
            .y_label_formatter(&|v| format!("{v:.0}"))
            .x_desc("u, px")
            .y_desc("v, px")
            .label_style(("sans-serif", 12))
            .light_line_style(TRANSPARENT)
            .bold_line_style(BLACK.mix(0.08))
            .draw()
            .map_err(|e| err(&e))?;
        chart
            .draw_series(
                view.candidates
                    .iter()
                    .map(|&p| Circle::new(p, 2, BLACK.mix(0.25).filled())),
            )
            .map_err(|e| err(&e))?;
        for (k, board) in view.boards.iter().enumerate() {
            let Some(corners) = board else { continue };
            let colour = Palette99::pick(k).mix(0.9);
            let mut outline = corners.to_vec();
            outline.push(corners[0]);
            chart
                .draw_series(LineSeries::new(outline, colour.stroke_width(2)))
                .map_err(|e| err(&e))?;
            // The number just inside the outline's first corner, where outlines rarely meet.
            let centre = corners
                .iter()
                .fold((0.0, 0.0), |a, c| (a.0 + c.0 / 4.0, a.1 + c.1 / 4.0));
            let at = (
                0.9 * corners[0].0 + 0.1 * centre.0,
                0.9 * corners[0].1 + 0.1 * centre.1,
            );
            chart
                .draw_series(std::iter::once(Text::new(
                    k.to_string(),
                    at,
                    ("sans-serif", 12).into_font().color(&colour),
                )))
                .map_err(|e| err(&e))?;
        }
    }
    Ok(svg)
}

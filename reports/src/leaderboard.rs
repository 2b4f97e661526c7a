//! The suite's leaderboard as people read it: `leaderboard.md` (the ranking, each method's
//! relative error per track, efficiencies and biases, then every track in detail) and the heat
//! map of efficiency, methods x tracks. The figures are [`handeye_scenarios::suite::score`]'s;
//! nothing here computes a score.

use std::fmt::Write as _;

use handeye_scenarios::metric::Metric;
use handeye_scenarios::suite::Shows;
use handeye_scenarios::suite::score::{Blocks, Leaderboard, MethodScores, TrackScores};
use plotters::prelude::*;

use crate::{FigureWidth, PlotError};

/// The efficiency shown for a method in a track (the heat map's cell): the geometric mean of
/// its rotation and translation efficiencies.
fn shown_efficiency(m: &MethodScores) -> Option<f64> {
    m.efficiency.map(|e| (e.rotation * e.translation).sqrt())
}

/// Tracks that show efficiency.
fn efficiency_tracks(board: &Leaderboard) -> Vec<&TrackScores> {
    board
        .tracks
        .iter()
        .filter(|t| t.shows == Shows::Efficiency)
        .collect()
}

/// Viridis at `t` in [0, 1] (dark purple to yellow): a sequential scale that stays ordered in
/// grey and for colour-blind readers.
fn viridis(t: f64) -> RGBColor {
    const STOPS: [(u8, u8, u8); 9] = [
        (68, 1, 84),
        (71, 44, 122),
        (59, 81, 139),
        (44, 113, 142),
        (33, 144, 141),
        (39, 173, 129),
        (92, 200, 99),
        (170, 220, 50),
        (253, 231, 37),
    ];
    let x = t.clamp(0.0, 1.0) * (STOPS.len() - 1) as f64;
    let k = (x.floor() as usize).min(STOPS.len() - 2);
    let f = x - k as f64;
    let mix = |a: u8, b: u8| (f64::from(a) + f * (f64::from(b) - f64::from(a))).round() as u8;
    let (a, b) = (STOPS[k], STOPS[k + 1]);
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

/// The heat map's colour scale: logarithmic from the smallest efficiency shown (0) to the
/// largest or 1, whichever is more (1), so that it spans the data however far below the bound
/// a method lies.
#[derive(Debug, Clone, Copy, PartialEq)]
struct ColourScale {
    /// The efficiency at the scale's bottom.
    low: f64,
    /// The efficiency at its top.
    high: f64,
}

impl ColourScale {
    /// The scale of `values` (efficiencies; those not finite and positive are left out), from a
    /// little below the smallest to 1 or the largest.
    fn of(values: impl Iterator<Item = f64>) -> Self {
        let (low, high) = values
            .filter(|v| v.is_finite() && *v > 0.0)
            .fold((1.0f64, 1.0f64), |(lo, hi), v| (lo.min(v), hi.max(v)));
        // An order of magnitude at least, so that near-equal values keep their colours apart
        // from the bound's.
        Self {
            low: low.min(high / 10.0),
            high,
        }
    }

    /// The position of `efficiency` on the scale, 0 at `low` to 1 at `high`.
    fn position(self, efficiency: f64) -> f64 {
        ((efficiency / self.low).ln() / (self.high / self.low).ln()).clamp(0.0, 1.0)
    }

    /// The colour bar's labels: its two ends and the powers of ten between them (at most six,
    /// thinned evenly, none so near an end that the labels would touch), in one notation.
    fn labels(self) -> Vec<(String, f64)> {
        let ticks = crate::decade_ticks(self.low, self.high);
        let decades: Vec<f64> = ticks
            .into_iter()
            .filter(|v| (v.log10() - v.log10().round()).abs() < 1e-9)
            .filter(|&v| {
                let t = self.position(v);
                t > 0.08 && t < 0.92
            })
            .collect();
        let step = decades.len().div_ceil(6).max(1);
        let mut values = vec![self.high];
        values.extend(decades.into_iter().rev().step_by(step));
        values.push(self.low);
        let scientific = crate::scientific_axis(&values);
        values
            .into_iter()
            .map(|v| (crate::axis_tick(v, scientific), self.position(v)))
            .collect()
    }
}

/// Cells of the heat map from fewer trials than this are marked: their efficiency is uncertain
/// by 1 / sqrt(trials) of itself or more (14 % at 50).
pub const FEW_TRIALS: usize = 50;

/// The heat map of efficiency (the geometric mean of both blocks), methods in ranking order x
/// the tracks that show efficiency, each cell's value written in it where it fits; `None` when
/// no track shows efficiency.
pub fn efficiency_heat_map_svg(
    board: &Leaderboard,
    width: Option<FigureWidth>,
) -> Result<Option<String>, PlotError> {
    let tracks = efficiency_tracks(board);
    if tracks.is_empty() {
        return Ok(None);
    }
    let err = |e: &dyn std::fmt::Display| PlotError(e.to_string());
    let methods: Vec<&str> = board
        .ranking
        .iter()
        .map(|r| r.method.as_str())
        .filter(|m| {
            tracks
                .iter()
                .any(|t| t.methods.iter().any(|s| s.method == *m))
        })
        .collect();
    let scale = ColourScale::of(
        tracks
            .iter()
            .flat_map(|t| t.methods.iter().filter_map(shown_efficiency)),
    );
    // A track whose cells ran fewer than FEW_TRIALS trials has its cells marked.
    let few: Vec<bool> = tracks
        .iter()
        .map(|t| t.cells.iter().map(|c| c.trials).min().unwrap_or(0) < FEW_TRIALS)
        .collect();
    let (names_px, bar_px, top_px, row_px) = (150u32, 90u32, 150u32, 24u32);
    let cell_px = match width {
        Some(w) => {
            (w.canvas_px(12.0).saturating_sub(names_px + bar_px) / tracks.len() as u32).max(8)
        }
        None => 64,
    };
    let note_px = if few.contains(&true) { 22 } else { 0 };
    let canvas = (
        names_px + cell_px * tracks.len() as u32 + bar_px,
        (top_px + row_px * methods.len() as u32 + 20 + note_px).max(top_px + 180),
    );
    let font = ("sans-serif", 12).into_font().color(&BLACK);
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, canvas).into_drawing_area();
        root.fill(&WHITE).map_err(|e| err(&e))?;
        root.draw_text(
            "efficiency (bound RMS / method RMS)^2",
            &("sans-serif", 14).into_font().color(&BLACK),
            (8, 8),
        )
        .map_err(|e| err(&e))?;
        let vertical = font.clone().transform(FontTransform::Rotate270);
        for (k, track) in tracks.iter().enumerate() {
            let x = (names_px + cell_px * k as u32 + cell_px / 2 - 6) as i32;
            root.draw_text(&track.name, &vertical, (x, top_px as i32 - 6))
                .map_err(|e| err(&e))?;
        }
        for (row, method) in methods.iter().enumerate() {
            let y = (top_px + row_px * row as u32) as i32;
            root.draw_text(method, &font, (8, y + 6))
                .map_err(|e| err(&e))?;
            for (k, track) in tracks.iter().enumerate() {
                let x = (names_px + cell_px * k as u32) as i32;
                let value = track
                    .methods
                    .iter()
                    .find(|m| m.method == *method)
                    .and_then(shown_efficiency);
                let fill = value.map_or(RGBColor(225, 225, 225), |v| viridis(scale.position(v)));
                root.draw(&Rectangle::new(
                    [(x, y), (x + cell_px as i32 - 1, y + row_px as i32 - 1)],
                    fill.filled(),
                ))
                .map_err(|e| err(&e))?;
                if cell_px >= 34 {
                    let mark = if few[k] && value.is_some() { "*" } else { "" };
                    let text = value.map_or("-".to_string(), |v| efficiency_text(v) + mark);
                    let light = value.is_some_and(|v| scale.position(v) > 0.6);
                    let ink = if light || value.is_none() {
                        BLACK
                    } else {
                        WHITE
                    };
                    root.draw_text(
                        &text,
                        &font.clone().color(&ink),
                        (x + cell_px as i32 / 2 - 12, y + 6),
                    )
                    .map_err(|e| err(&e))?;
                }
            }
        }
        if note_px > 0 {
            let y = (top_px + row_px * methods.len() as u32 + 8) as i32;
            root.draw_text(
                &format!(
                    "*: from fewer than {FEW_TRIALS} trials a cell (uncertain by 1 / sqrt(trials) \
                     of itself or more)"
                ),
                &font,
                (8, y),
            )
            .map_err(|e| err(&e))?;
        }
        // The colour bar: the scale's bottom at the bottom, its top at the top.
        let (bar_x, bar_h) = ((names_px + cell_px * tracks.len() as u32 + 16) as i32, 160);
        for step in 0..bar_h {
            let t = 1.0 - f64::from(step) / f64::from(bar_h - 1);
            let y = top_px as i32 + step;
            root.draw(&Rectangle::new(
                [(bar_x, y), (bar_x + 14, y + 1)],
                viridis(t).filled(),
            ))
            .map_err(|e| err(&e))?;
        }
        for (label, t) in scale.labels() {
            let y = top_px as i32 + ((1.0 - t) * f64::from(bar_h - 1)) as i32;
            root.draw_text(&label, &font, (bar_x + 20, y - 6))
                .map_err(|e| err(&e))?;
        }
        root.present().map_err(|e| err(&e))?;
    }
    Ok(Some(svg))
}

/// An efficiency in two decimals, two significant digits below 0.1 (`0.0042`), scientific
/// below 0.001 (`9.0e-9`).
fn efficiency_text(v: f64) -> String {
    if v >= 0.095 || v <= 0.0 || !v.is_finite() {
        format!("{v:.2}")
    } else if v < 0.001 {
        format!("{v:.1e}")
    } else {
        let digits = (1.0 - v.log10().floor()) as usize;
        format!("{v:.digits$}")
    }
}

/// Both blocks as `rotation / translation`: efficiencies by [`efficiency_text`], else `digits`
/// decimals.
fn blocks_text(b: Option<Blocks>, digits: Option<usize>) -> String {
    let one = |v: f64| match digits {
        Some(d) => format!("{v:.d$}"),
        None => efficiency_text(v),
    };
    b.map_or("-".into(), |b| {
        format!("{} / {}", one(b.rotation), one(b.translation))
    })
}

/// An efficiency's 95 % interval per block, `[low, high] / [low, high]` by
/// [`efficiency_text`]; `-` without one.
fn interval_text(interval: Option<[Blocks; 2]>) -> String {
    interval.map_or("-".into(), |[low, high]| {
        format!(
            "[{}, {}] / [{}, {}]",
            efficiency_text(low.rotation),
            efficiency_text(high.rotation),
            efficiency_text(low.translation),
            efficiency_text(high.translation)
        )
    })
}

fn percent(rate: f64) -> String {
    if rate == 0.0 {
        "0".into()
    } else {
        format!("{:.1} %", 100.0 * rate)
    }
}

/// `leaderboard.md`: the ranking, the relative errors, the efficiencies (with the heat map
/// `heat_map`, a file beside it, where given) and biases, and every track's cells.
pub fn leaderboard_markdown(board: &Leaderboard, heat_map: Option<&str>) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "# handeye suite v{} leaderboard, {} tier\n",
        board.suite_version,
        board.tier.name()
    );
    let _ = writeln!(
        out,
        "{} tracks; handeye {}; every definition's SHA-256 is in `leaderboard.json`, and \
         `handeye suite --verify leaderboard.json` reruns them and checks every figure. \
         Definitions: `docs/suite.md`.{}{}\n",
        board.tracks.len(),
        board.handeye_version,
        if board.methods_filter.is_empty() {
            String::new()
        } else {
            format!(" Methods limited to {}.", board.methods_filter.join(", "))
        },
        if board.joined.is_empty() {
            String::new()
        } else {
            format!(
                " External methods from {}.",
                board
                    .joined
                    .iter()
                    .map(|j| format!("`{}`", j.path))
                    .collect::<Vec<_>>()
                    .join(", ")
            )
        }
    );
    out.push_str("## Ranking\n\n");
    out.push_str(
        "Score: the geometric mean over the tracks a method ran of its relative error (its \
         median error of the camera unknown over the best method's, per cell and block); 1 is \
         the best method on every track. Methods that ran fewer tracks rank after the rest.\n\n",
    );
    out.push_str("| rank | method | score | tracks | failed trials |\n|---:|---|---:|---:|---:|\n");
    for r in &board.ranking {
        let _ = writeln!(
            out,
            "| {} | {} | {:.3} | {} | {} |",
            r.rank,
            r.method,
            r.score,
            r.tracks,
            percent(r.failure_rate)
        );
    }
    failures_markdown(&mut out, board);
    out.push_str("\n## Relative error by track\n\n");
    let table = |value: &dyn Fn(&MethodScores) -> String, tracks: &[&TrackScores]| {
        let mut t = format!(
            "| method | {} |\n|---|{}\n",
            tracks
                .iter()
                .map(|t| t.name.as_str())
                .collect::<Vec<_>>()
                .join(" | "),
            "---:|".repeat(tracks.len())
        );
        for r in &board.ranking {
            let cells: Vec<String> = tracks
                .iter()
                .map(|t| {
                    t.methods
                        .iter()
                        .find(|m| m.method == r.method)
                        .map_or("".into(), value)
                })
                .collect();
            if cells.iter().any(|c| !c.is_empty()) {
                let _ = writeln!(t, "| {} | {} |", r.method, cells.join(" | "));
            }
        }
        t
    };
    let all: Vec<&TrackScores> = board.tracks.iter().collect();
    out.push_str(&table(&|m| format!("{:.2}", m.relative_error), &all));
    let efficiency = efficiency_tracks(board);
    if !efficiency.is_empty() {
        out.push_str(
            "\n## Efficiency\n\nPer track, `(bound RMS / method RMS)^2` of the camera unknown's \
             rotation / translation, the geometric mean over the track's cells: 1 is the \
             Cramer-Rao bound, the best any unbiased method can do (values a little above 1 are \
             sampling noise).\n\n",
        );
        if let Some(file) = heat_map {
            let _ = writeln!(
                out,
                "![efficiency of each method on each track]({file})\n\n*The efficiency \
                 (geometric mean of rotation and translation) per method and track; grey: no \
                 bound or no answer.*\n"
            );
        }
        out.push_str(&table(&|m| blocks_text(m.efficiency, None), &efficiency));
        out.push_str(
            "\nHow far to trust them: each efficiency's 95 % interval (the percentile bootstrap \
             of each cell's RMS over its trials, the geometric mean of the cells' ends). An \
             efficiency from n trials is uncertain by about 1 / sqrt(n) of itself, one trial's \
             squared error varying by about its mean: 22 % at 20 trials, 7 % at 200.\n\n",
        );
        out.push_str(&table(&|m| interval_text(m.efficiency_ci95), &efficiency));
    }
    let bias: Vec<&TrackScores> = board
        .tracks
        .iter()
        .filter(|t| t.shows == Shows::Bias)
        .collect();
    if !bias.is_empty() {
        out.push_str(
            "\n## Bias under model errors\n\nTracks with an error the methods are not told of \
             show no efficiency: per track, the RMS error the bound does not explain, \
             `sqrt(max(RMS^2 - bound^2, 0))`, of the camera unknown's rotation (deg) / \
             translation (mm), the mean over the track's cells.\n\n",
        );
        out.push_str(&table(&|m| blocks_text(m.bias, Some(4)), &bias));
    }
    if board
        .tracks
        .iter()
        .any(|t| t.methods.iter().any(|m| m.coverage_95.is_some()))
    {
        out.push_str(
            "\n## Stated uncertainty\n\nFor methods that state a covariance with their answer: \
             per track, the fraction of its trials whose camera rotation / translation error lay \
             inside the stated 95 % region (honest near 0.95; the model-error tracks show how \
             far a stated uncertainty is to be trusted when the model is wrong). It does not \
             enter the score.\n\n",
        );
        out.push_str(&table(
            &|m| {
                m.coverage_95.map_or(String::new(), |c| {
                    format!("{:.3} / {:.3}", c.rotation, c.translation)
                })
            },
            &all,
        ));
    }
    out.push_str("\n## Tracks\n");
    for track in &board.tracks {
        track_markdown(&mut out, track);
    }
    out
}

/// The failures section, where a method failed a trial: per track and method, the failed
/// trials and the first reason, so that a failing method says why where it is ranked.
fn failures_markdown(out: &mut String, board: &Leaderboard) {
    let rows: Vec<String> = board
        .tracks
        .iter()
        .flat_map(|t| {
            let trials: usize = t.cells.iter().map(|c| c.trials).sum();
            t.methods.iter().filter_map(move |m| {
                let failed = m.failed_trials();
                (failed > 0).then(|| {
                    format!(
                        "| {} | {} | {failed} of {trials} | {} |",
                        m.method,
                        t.name,
                        m.first_failure
                            .as_deref()
                            .unwrap_or("-")
                            .replace('|', "\\|")
                    )
                })
            })
        })
        .collect();
    if rows.is_empty() {
        return;
    }
    out.push_str(
        "\n## Failures\n\nEvery track where a method failed a trial, with the first reason \
         (`tracks/<track>/report.md` lists each cell's).\n\n| method | track | failed trials | \
         first reason |\n|---|---|---:|---|\n",
    );
    for row in rows {
        let _ = writeln!(out, "{row}");
    }
}

/// One track's section: what it measures, its cells and per method and cell the medians of
/// both unknowns, the efficiency or bias and the failures.
fn track_markdown(out: &mut String, track: &TrackScores) {
    let setup = track.setup;
    let _ = writeln!(out, "\n### {}\n\n{}\n", track.name, track.measures);
    let key = track
        .cells
        .first()
        .and_then(|c| c.values.first())
        .map_or("-", |v| v.key.as_str());
    let trials: Vec<String> = track.cells.iter().map(|c| c.trials.to_string()).collect();
    let _ = writeln!(
        out,
        "Cells: `{key}` = {}; {} trials a cell. Sweep file SHA-256 `{}`.\n",
        track
            .cells
            .iter()
            .map(|c| c.values.first().map_or("-".into(), |v| v.text()))
            .collect::<Vec<_>>()
            .join(", "),
        trials.first().map_or("0", String::as_str),
        &track.definition.sweep_sha256[..12.min(track.definition.sweep_sha256.len())]
    );
    for n in &track.not_joined {
        let _ = writeln!(out, "- `{}` did not join: {}", n.method, n.reason);
    }
    let figure = match track.shows {
        Shows::Efficiency => "efficiency rot / trans (95 % interval)",
        Shows::Bias => "bias rot (deg) / trans (mm)",
    };
    let names: Vec<String> = [
        Metric::BaseCamRot,
        Metric::BaseCamTrans,
        Metric::FlangeTargetRot,
        Metric::FlangeTargetTrans,
    ]
    .iter()
    .map(|m| m.name(setup).to_string())
    .collect();
    let _ = writeln!(
        out,
        "| method | {key} | {} | {figure} | failed | median solve (ms) |\n|---|---:|{}---:|---:|---:|",
        names.join(" | "),
        "---:|".repeat(names.len())
    );
    for m in &track.methods {
        for (c, cell) in m.cells.iter().zip(&track.cells) {
            let medians: Vec<String> = names
                .iter()
                .map(|n| {
                    m.cells
                        .iter()
                        .find(|x| x.cell == c.cell)
                        .and_then(|x| x.medians.get(n).copied().flatten())
                        .map_or("-".into(), |v| format!("{v:.5}"))
                })
                .collect();
            let shown = match track.shows {
                Shows::Efficiency => format!(
                    "{} ({})",
                    blocks_text(c.efficiency, None),
                    interval_text(c.efficiency_ci95)
                ),
                Shows::Bias => blocks_text(c.bias, Some(4)),
            };
            let _ = writeln!(
                out,
                "| {} | {} | {} | {} | {} | {} |",
                m.method,
                cell.values.first().map_or("-".into(), |v| v.text()),
                medians.join(" | "),
                shown,
                c.failed_trials,
                m.median_solve_ms
                    .map_or("-".into(), |ms| format!("{ms:.3}"))
            );
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The smoke tier's spread (daniilidis at 6.1e-11, one method at 1.87 from 3 trials): the
    /// scale spans both, so the closed forms near 0.006 no longer share the bottom colour.
    #[test]
    fn the_colour_scale_spans_the_data() {
        let scale = ColourScale::of([6.1e-11, 0.0059, 0.0068, 0.94, 1.87].into_iter());
        assert_eq!((scale.low, scale.high), (6.1e-11, 1.87));
        assert!((scale.position(1.87) - 1.0).abs() < 1e-12);
        assert!(scale.position(6.1e-11).abs() < 1e-12);
        assert!(scale.position(0.0068) - scale.position(0.0059) > 0.005);
        let labels = scale.labels();
        assert!(labels.len() >= 3 && labels.len() <= 8, "{labels:?}");
        assert!(labels.iter().all(|(l, _)| l.contains('e')), "{labels:?}");
        // Near the bound alone, a decade below it still shows.
        let near = ColourScale::of([0.9, 1.02].into_iter());
        assert!(
            (near.low - 0.102).abs() < 1e-12 && near.high == 1.02,
            "{near:?}"
        );
        assert_eq!(ColourScale::of(std::iter::empty()).high, 1.0);
    }
}

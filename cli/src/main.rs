//! `handeye`: the command-line front door of the handeye workspace. It owns the arguments and
//! the exit codes (0 pass, 1 a threshold failed, 2 bad input or a broken set-up); what each
//! command does is the `handeye_cli` library's.

use std::process::ExitCode;

use anyhow::Result;
use clap::Parser;
use handeye_scenarios::scenario::{Observer, PlanObjective};

use args::{Cli, Command, Depth, ObjectiveArg, ObserverArg, OutputArg, PairsArg, StationsArg};

mod args;

use calibrate::RosFormat;
use handeye_cli::{
    calibrate, console, detect, doctor, init, methods, offline, plan, process, render, run, suite,
    sweep,
};

fn main() -> ExitCode {
    let runtime_dir = process::private_runtime_dir();
    process::end_external_methods_with_the_run();
    let code = match dispatch(Cli::parse()) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::from(2)
        }
    };
    if let Some(dir) = runtime_dir {
        std::fs::remove_dir_all(dir).ok();
    }
    code
}

/// Runs the command; `Ok` carries the exit code (1: a threshold failed), `Err` is bad input or
/// a failure (exit code 2).
fn dispatch(cli: Cli) -> Result<ExitCode> {
    match cli.command {
        Command::Init {
            dir,
            force,
            setup,
            cameras,
        } => init::init(&dir, force, setup.into(), cameras).map(|()| ExitCode::SUCCESS),
        Command::Methods { scenario } => {
            methods::methods(scenario.as_deref()).map(|()| ExitCode::SUCCESS)
        }
        Command::Completions { shell } => {
            use clap::CommandFactory;
            let mut command = Cli::command();
            let mut script = Vec::new();
            clap_complete::generate(shell, &mut command, "handeye", &mut script);
            let script = String::from_utf8_lossy(&script);
            console::write_stdout(format_args!("{}\n", script.trim_end()));
            Ok(ExitCode::SUCCESS)
        }
        Command::Run {
            files,
            out,
            observer,
            trials,
            threads,
            junit,
            figures,
        } => {
            let options = run::RunOptions {
                files,
                out,
                observer: observer.map(|o| match o {
                    ObserverArg::Rendered => Observer::Rendered,
                    ObserverArg::Analytic => Observer::Analytic,
                }),
                trials,
                threads,
                junit,
                estimates: None,
                figure_width: figures.figure_width_mm,
            };
            Ok(match run::run(&options)? {
                run::Outcome::Passed => ExitCode::SUCCESS,
                run::Outcome::Failed => ExitCode::from(1),
            })
        }
        Command::Export {
            scenario,
            method,
            stations,
            out,
            trials,
            bag,
        } => {
            let stations = match stations {
                StationsArg::Spread => handeye_scenarios::calibrator::StationSet::Spread,
                StationsArg::Seed => handeye_scenarios::calibrator::StationSet::Seed,
            };
            offline::export(&scenario, &out, trials, (&method, stations), bag)
                .map(|()| ExitCode::SUCCESS)
        }
        Command::Score {
            scenario,
            estimates,
            out,
            trials,
            junit,
            partial,
            figures,
        } => {
            let options = run::RunOptions {
                files: vec![scenario],
                out,
                observer: None,
                trials,
                threads: None,
                junit,
                estimates: Some(run::Estimates {
                    file: estimates,
                    partial,
                }),
                figure_width: figures.figure_width_mm,
            };
            Ok(match run::run(&options)? {
                run::Outcome::Passed => ExitCode::SUCCESS,
                run::Outcome::Failed => ExitCode::from(1),
            })
        }
        Command::Plan {
            scenario,
            stations,
            candidates,
            objective,
            order,
            target_mm,
            target_deg,
            out,
            figures,
        } => plan::plan(&plan::Request {
            scenario: scenario
                .as_deref()
                .map(handeye_scenarios::scenario::Scenario::load)
                .transpose()?,
            stations,
            candidates,
            objective: objective.map(|o| match o {
                ObjectiveArg::Translation => PlanObjective::Translation,
                ObjectiveArg::Rotation => PlanObjective::Rotation,
                ObjectiveArg::Both => PlanObjective::Both,
            }),
            order,
            target: handeye_scenarios::runner::PlanTarget {
                translation_mm: target_mm,
                rotation_deg: target_deg,
            },
            out: &out,
            figure_width: figures.figure_width_mm,
        }),
        Command::Render {
            scenario,
            station,
            stations,
            out,
            read_noise_dn,
            blur_px,
            full_well_e,
            seed,
            bit_depth,
        } => render::render(&render::Request {
            scenario: scenario
                .as_deref()
                .map(handeye_scenarios::scenario::Scenario::load)
                .transpose()?,
            station,
            stations,
            out: &out,
            read_noise_dn,
            blur_px,
            full_well_e,
            seed,
            bit_depth: bit_depth.map(|d| match d {
                Depth::Eight => 8,
                Depth::Sixteen => 16,
            }),
        })
        .map(|()| ExitCode::SUCCESS),
        Command::Sweep {
            file,
            out,
            shard,
            resume,
            figures,
        } => {
            let shard = shard.as_deref().map(sweep::parse_shard).transpose()?;
            sweep::sweep(
                &file,
                &out,
                (shard, resume),
                (&[], &|| Ok(())),
                figures.figure_width_mm,
            )
            .map(|_| ExitCode::SUCCESS)
        }
        Command::Suite {
            files,
            tier,
            methods,
            out,
            suite_dir,
            verify,
            shard,
            figures,
        } => {
            let out = out.unwrap_or_else(|| {
                if verify.is_some() {
                    "out/suite-verify".into()
                } else {
                    "out/suite".into()
                }
            });
            // Held to the end of the run, which reads the definitions as it goes.
            let shipped = match suite_dir {
                Some(_) => None,
                None => Some(suite::ShippedSuite::write()?),
            };
            let suite_dir = suite_dir
                .or_else(|| shipped.as_ref().map(|s| s.dir().to_path_buf()))
                .unwrap_or_default();
            match verify {
                Some(board) => suite::verify(&board, &suite_dir, &out),
                None => suite::suite(&suite::SuiteRun {
                    suite: &suite_dir,
                    tier: tier.into(),
                    files: &files,
                    methods: &methods,
                    out: &out,
                    width: figures.figure_width_mm,
                    shard: shard.as_deref().map(sweep::parse_shard).transpose()?,
                    library: &[],
                    stop: &|| Ok(()),
                })
                .map(|()| ExitCode::SUCCESS),
            }
        }
        Command::Report {
            dirs,
            out,
            partial,
            figures,
        } => {
            sweep::report(&dirs, &out, partial, figures.figure_width_mm).map(|()| ExitCode::SUCCESS)
        }
        Command::Doctor {
            input,
            target_deg,
            target_mm,
            uncertainty_draws,
        } => Ok(
            if doctor::doctor(
                input.source().map(|(source, setup, _)| (source, setup))?,
                doctor::PrecisionTarget {
                    rot_deg: target_deg,
                    trans_mm: target_mm,
                    draws: uncertainty_draws,
                },
            )? {
                ExitCode::SUCCESS
            } else {
                ExitCode::from(1)
            },
        ),
        Command::Calibrate {
            input,
            truth,
            methods,
            pairs,
            keyframe_deg,
            keyframe_mm,
            keyframe_max,
            time_offset,
            repeat,
            output,
            robust,
            uncertainty_draws,
        } => {
            let (source, setup, frames) = input.source()?;
            let methods = methods
                .iter()
                .map(|m| {
                    m.parse::<handeye_solver::Method>()
                        .map_err(anyhow::Error::msg)
                })
                .collect::<Result<Vec<_>>>()?;
            let request = calibrate::Request {
                source,
                setup,
                truth,
                methods,
                pairs: match pairs {
                    PairsArg::All => handeye_solver::PairPolicy::All,
                    PairsArg::Consecutive | PairsArg::Keyframes => {
                        handeye_solver::PairPolicy::Consecutive
                    }
                },
                keyframes: matches!(pairs, PairsArg::Keyframes).then(|| {
                    handeye_solver::time::KeyframeRule {
                        min_rotation_rad: keyframe_deg.to_radians(),
                        min_translation_m: keyframe_mm * 1e-3,
                        max_keyframes: keyframe_max,
                    }
                }),
                time_offset,
                repeat,
                output: match output {
                    OutputArg::Table => calibrate::Output::Table,
                    OutputArg::Json => calibrate::Output::Json,
                    OutputArg::YamlOpencv => calibrate::Output::YamlOpencv,
                    OutputArg::Ros2StaticTf => calibrate::Output::Ros(RosFormat::StaticTf, frames),
                    OutputArg::UrdfJoint => calibrate::Output::Ros(RosFormat::UrdfJoint, frames),
                    OutputArg::EasyHandeye => {
                        calibrate::Output::Ros(RosFormat::EasyHandeye, frames)
                    }
                },
                robust,
                uncertainty_draws,
            };
            Ok(if calibrate::calibrate(&request)? {
                ExitCode::SUCCESS
            } else {
                ExitCode::from(2)
            })
        }
        Command::Detect {
            left,
            right,
            rig,
            board,
            out,
        } => detect::detect(
            &left,
            right.as_deref(),
            rig.as_deref(),
            board.as_deref(),
            &out,
        )
        .map(|()| ExitCode::SUCCESS),
    }
}

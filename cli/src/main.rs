//! `handeye`: the command-line front door of the handeye workspace.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use clap::{Parser, Subcommand};
use handeye_scenarios::study::{self, PixelNoiseStudy, StudyResult};
use indicatif::{ProgressBar, ProgressStyle};

mod detect;

/// Test harness and benchmark suite for eye-to-hand calibration with a fixed stereo rig.
#[derive(Parser)]
#[command(version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Compare every method on the seed's reference rig at 0.05-1 px of pixel noise (analytic
    /// observer) and write a report with tables, CSVs and a plot.
    Demo {
        /// Output folder; the report goes to DIR/<study name>/.
        #[arg(long, default_value = "out")]
        out: PathBuf,
        /// Trials per noise level.
        #[arg(long, default_value_t = 200)]
        trials: usize,
        /// Worker threads (results are identical for any count); default: all cores.
        #[arg(long)]
        threads: Option<usize>,
    },
    /// Render one station of the reference set-up (seed protocol on the KR 6 R900) with wgpu
    /// and write left.png, right.png and truth.json.
    Render {
        /// Station index in the 13-station seed protocol (0 = home).
        #[arg(long, default_value_t = 0)]
        station: usize,
        /// Output folder.
        #[arg(long, default_value = "out/render")]
        out: PathBuf,
        /// Gaussian read noise, DN (8-bit), 1 sigma.
        #[arg(long, default_value_t = 0.0)]
        read_noise_dn: f64,
        /// Gaussian blur, pixels (1 sigma); 0 = none.
        #[arg(long, default_value_t = 0.0)]
        blur_px: f64,
        /// Full-well capacity for photon shot noise, electrons; 0 = none.
        #[arg(long, default_value_t = 0.0)]
        full_well_e: f64,
        /// Seed of the image noise.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Bits per sample of the PNGs: 8 or 16.
        #[arg(long, value_enum, default_value_t = Depth::Eight)]
        bit_depth: Depth,
    },
    /// Find the reference dot board in a rectified stereo pair (8- or 16-bit PNGs): identified
    /// sub-pixel dots, the rectification check, triangulated points with covariances and the
    /// board pose, printed and written as JSON.
    Detect {
        /// Left image (PNG).
        left: PathBuf,
        /// Right image (PNG).
        right: PathBuf,
        /// Rig file (JSON: focal_px, left_cx_px, right_cx_px, cy_px, baseline_m, width_px,
        /// height_px); default: the reference rig.
        #[arg(long)]
        rig: Option<PathBuf>,
        /// Where to write the detection.
        #[arg(long, default_value = "out/detection.json")]
        out: PathBuf,
    },
}

/// Bits per PNG sample.
#[derive(Clone, Copy, clap::ValueEnum)]
enum Depth {
    /// 8-bit grayscale.
    #[value(name = "8")]
    Eight,
    /// 16-bit grayscale.
    #[value(name = "16")]
    Sixteen,
}

fn main() -> std::process::ExitCode {
    match run(Cli::parse()) {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            std::process::ExitCode::from(2)
        }
    }
}

fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Demo {
            out,
            trials,
            threads,
        } => demo(&out, trials, threads),
        Command::Render {
            station,
            out,
            read_noise_dn,
            blur_px,
            full_well_e,
            seed,
            bit_depth,
        } => {
            let noise = handeye_scenarios::station::ImageNoise {
                blur: (blur_px > 0.0)
                    .then_some(handeye_scenarios::station::Blur::Gaussian { sigma_px: blur_px }),
                full_well_e: (full_well_e > 0.0).then_some(full_well_e),
                read_noise_dn,
                bit_depth: match bit_depth {
                    Depth::Eight => handeye_scenarios::station::BitDepth::Eight,
                    Depth::Sixteen => handeye_scenarios::station::BitDepth::Sixteen,
                },
                ..Default::default()
            };
            render(station, &out, &noise, seed)
        }
        Command::Detect {
            left,
            right,
            rig,
            out,
        } => detect::detect(&left, &right, rig.as_deref(), &out),
    }
}

fn render(
    station: usize,
    out: &Path,
    noise: &handeye_scenarios::station::ImageNoise,
    seed: u64,
) -> Result<()> {
    let rendered = handeye_scenarios::station::render_reference_station(station, noise, seed)?;
    std::fs::create_dir_all(out).with_context(|| format!("cannot create {}", out.display()))?;
    for (name, img) in [("left.png", &rendered.left), ("right.png", &rendered.right)] {
        let path = out.join(name);
        rendered
            .save_png(img, &path)
            .with_context(|| format!("cannot write {}", path.display()))?;
    }
    let path = out.join("truth.json");
    let json = serde_json::to_string_pretty(&rendered.truth).context("truth to JSON")?;
    std::fs::write(&path, json).with_context(|| format!("cannot write {}", path.display()))?;
    let visible = rendered.truth.points.iter().filter(|p| p.visible()).count();
    println!(
        "station {station}: {visible} of {} board points visible in both images; rendered on {}",
        rendered.truth.points.len(),
        rendered.adapter
    );
    println!(
        "wrote {}/{{left.png, right.png, truth.json}}",
        out.display()
    );
    Ok(())
}

fn demo(out: &Path, trials: usize, threads: Option<usize>) -> Result<()> {
    let study = PixelNoiseStudy::demo(trials);
    let mut pool = rayon::ThreadPoolBuilder::new();
    if let Some(n) = threads {
        pool = pool.num_threads(n);
    }
    let pool = pool.build().context("cannot start the worker threads")?;
    let bar = ProgressBar::new((study.trials * study.pixel_sigmas_px.len()) as u64);
    bar.set_style(
        ProgressStyle::with_template("{msg} [{bar:40}] {pos}/{len} trials ({eta} left)")
            .context("progress bar template")?
            .progress_chars("=> "),
    );
    bar.set_message(study.name.clone());
    let result = pool.install(|| study::run(&study, &|| bar.inc(1)))?;
    bar.finish_and_clear();
    let dir = out.join(&study.name);
    write_reports(&result, &dir)?;
    print_table(&result);
    println!("\nreport: {}", dir.join("report.md").display());
    println!("plot:   {}", dir.join("pixel-noise.svg").display());
    Ok(())
}

fn write_reports(result: &StudyResult, dir: &Path) -> Result<()> {
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let files = [
        ("report.md", handeye_reports::markdown(result)),
        ("cells.csv", handeye_reports::cells_csv(result)),
        ("trials.csv", handeye_reports::trials_csv(result)),
        ("pixel-noise.svg", handeye_reports::pixel_noise_svg(result)?),
    ];
    for (name, text) in files {
        let path = dir.join(name);
        std::fs::write(&path, text).with_context(|| format!("cannot write {}", path.display()))?;
    }
    Ok(())
}

fn print_table(result: &StudyResult) {
    let sigmas = &result.study.pixel_sigmas_px;
    print!("{:<18}", "median rot (deg)");
    for s in sigmas {
        print!("{:>11}", format!("{s:.2} px"));
    }
    println!();
    for &method in &result.study.methods {
        print!("{:<18}", method.name());
        for cell in result.cells.iter().filter(|c| c.method == method) {
            match &cell.base_cam_rot_deg {
                Some(s) => print!("{:>11.5}", s.median),
                None => print!("{:>11}", "failed"),
            }
        }
        println!();
    }
    print!("{:<18}", "cramer-rao");
    for b in &result.bounds {
        print!("{:>11.5}", b.base_cam_rot_deg);
    }
    println!();
}

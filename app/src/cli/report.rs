//! `nyquist report`: runs scenes and writes the report.

use std::path::PathBuf;

use clap::Args;

use super::CliError;
use crate::report::{self, Scene};

/// Arguments of `nyquist report`.
#[derive(Debug, Args)]
#[command(
    after_help = "Writes OUTDIR/report.md, report.csv, convergence.csv, one plot-*.png per scene and the rendered images under images/.\n\nExamples:\n  nyquist report -o report\n  nyquist report --quick -o /tmp/quick\n  nyquist report --scenes assets/scenes/zoneplate.toml -o zp-report"
)]
pub struct ReportArgs {
    /// Scene files (TOML) to run instead of the bundled default set.
    #[arg(long, num_args = 1.., value_name = "FILE", conflicts_with = "quick")]
    pub scenes: Vec<PathBuf>,
    /// The reduced bundled set: under a minute on lavapipe.
    #[arg(long)]
    pub quick: bool,
    /// Output directory (created if missing).
    #[arg(short, long, value_name = "OUTDIR", default_value = "report")]
    pub output: PathBuf,
    /// No progress bar.
    #[arg(short, long)]
    pub quiet: bool,
}

pub(super) fn run(args: &ReportArgs) -> Result<(), CliError> {
    let usage = |e: report::ReportError| CliError::Usage(e.to_string());
    let scenes: Vec<Scene> = if !args.scenes.is_empty() {
        args.scenes.iter().map(|p| Scene::load(p)).collect::<Result<_, _>>().map_err(usage)?
    } else if args.quick {
        report::bundled(report::QUICK_SCENES).map_err(usage)?
    } else {
        report::bundled(report::DEFAULT_SCENES).map_err(usage)?
    };
    std::fs::create_dir_all(&args.output)
        .map_err(|e| CliError::Runtime(format!("cannot create {}: {e}", args.output.display())))?;
    let t = std::time::Instant::now();
    let runtime = |e: report::ReportError| CliError::Runtime(e.to_string());
    let rep = report::run(&scenes, &args.output, !args.quiet).map_err(runtime)?;
    let written = report::write(&rep, &args.output).map_err(runtime)?;
    if !args.quiet {
        eprintln!(
            "{} scenes, {} rows on {} in {:.1} s; wrote {}",
            rep.scenes.len(),
            rep.scenes.iter().map(|s| s.rows.len()).sum::<usize>(),
            rep.adapter,
            t.elapsed().as_secs_f64(),
            written.iter().map(|p| p.display().to_string()).collect::<Vec<_>>().join(", ")
        );
    }
    Ok(())
}

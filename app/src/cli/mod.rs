//! The `nyquist` command line.
//!
//! Exit codes: 0 on success, 2 for usage errors (bad options or values,
//! caught before any work), 1 for runtime errors (unreadable input, GPU
//! failure, write failure).

mod batch;
mod bench;
mod info;
mod report;
mod resize;
mod shaders;
mod size;
mod view;
pub(crate) mod zoneplate;

use clap::{Parser, Subcommand};

/// Errors that end a command, with their exit code.
#[derive(Debug, thiserror::Error)]
pub enum CliError {
    /// Bad options or values: exit code 2.
    #[error("{0}")]
    Usage(String),
    /// The work itself failed: exit code 1.
    #[error("{0}")]
    Runtime(String),
}

impl CliError {
    /// The process exit code.
    pub fn exit_code(&self) -> i32 {
        match self {
            CliError::Usage(_) => 2,
            CliError::Runtime(_) => 1,
        }
    }
}

/// Image sampling and reconstruction on the GPU.
#[derive(Debug, Parser)]
#[command(name = "nyquist", version, about, long_about = None, propagate_version = true)]
pub struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Resize, shift or crop one image with a chosen filter.
    Resize(Box<resize::ResizeArgs>),
    /// Resize many files on the GPU: resumable, atomic, never loses a file.
    Batch(Box<batch::BatchArgs>),
    /// Render the zone plate sin(k r²), supersampled or exact, and measure its error.
    Zoneplate(Box<zoneplate::ZonePlateArgs>),
    /// The interactive filter explorer: live B/C on the GPU, plots, zone plate or image.
    View(Box<view::ViewArgs>),
    /// Time the GPU path against fast_image_resize and the CPU reference on this machine.
    Bench(bench::BenchArgs),
    /// Measure error against run time, scene by scene: tables, CSV and plots.
    Report(report::ReportArgs),
    /// List, time the compilation of, or export the WGSL shaders (for engines).
    Shaders(shaders::ShadersArgs),
    /// Print the GPU adapter, backend, limits and features nyquist will use.
    Info,
    /// List every filter with its parameters and support.
    Filters,
}

/// Runs the command line and returns the process exit code.
/// clap's error in a line or two: the error with what it names (missing
/// arguments, allowed values) and its tip, without the usage block.
fn usage_error(text: &str) -> String {
    let lines: Vec<&str> =
        text.lines().take_while(|l| !l.starts_with("Usage:")).map(str::trim).filter(|l| !l.is_empty()).collect();
    let lines: Vec<&str> = lines.into_iter().filter(|l| !l.starts_with("For more information")).collect();
    let (head, rest) = lines.split_first().map_or(("error: invalid arguments", &[][..]), |(h, r)| (*h, r));
    let (tips, details): (Vec<&str>, Vec<&str>) = rest.iter().partition(|l| l.starts_with("tip:"));
    let mut out = head.to_string();
    if !details.is_empty() {
        out.push(' ');
        out.push_str(&details.join(", "));
    }
    out.push_str(" (see --help)");
    for tip in tips {
        out.push_str("\n  ");
        out.push_str(tip);
    }
    out
}

/// Runs the command line; returns the exit code (0 done, 1 failed, 2 usage).
pub fn main() -> i32 {
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            // --help and --version print to stdout and exit 0; errors exit 2
            // with one line (clap's tips and usage block are dropped).
            let code = e.exit_code();
            if code == 0 {
                let _ = e.print();
            } else if e.kind() == clap::error::ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand {
                // Bare `nyquist` (or a command group alone): the usage.
                eprint!("{}", e.render());
            } else {
                eprintln!("{}", usage_error(&e.render().to_string()));
            }
            return code;
        }
    };
    let result = match cli.command {
        Command::Resize(args) => resize::run(&args),
        Command::Zoneplate(args) => zoneplate::run(&args),
        Command::Batch(args) => batch::run(&args),
        Command::Shaders(args) => shaders::run(&args),
        Command::Report(args) => report::run(&args),
        Command::Bench(args) => bench::run(&args),
        Command::View(args) => view::run(&args),
        Command::Info => info::info(),
        Command::Filters => {
            info::filters();
            Ok(())
        }
    };
    match result {
        Ok(()) => 0,
        Err(e) => {
            // One line, whatever the cause (wgpu messages span several).
            let msg = e.to_string();
            let one: Vec<&str> = msg.lines().map(str::trim).filter(|l| !l.is_empty()).collect();
            eprintln!("error: {}", one.join("; "));
            e.exit_code()
        }
    }
}

/// Parses `A,B` (or `AxB`) into two numbers.
pub(crate) fn parse_pair<T: std::str::FromStr>(s: &str, what: &str, sep: &[char]) -> Result<(T, T), String> {
    let parts: Vec<&str> = s.split(sep).collect();
    if parts.len() != 2 {
        return Err(format!("expected {what}, got '{s}'"));
    }
    let p = |t: &str| t.trim().parse::<T>().map_err(|_| format!("expected {what}, got '{s}'"));
    Ok((p(parts[0])?, p(parts[1])?))
}

/// Fails early when an output's directory does not exist, or the output is
/// a directory itself, before any work.
pub(crate) fn check_output_dir(output: &std::path::Path) -> Result<(), CliError> {
    if output.is_dir() || output.as_os_str().to_string_lossy().ends_with(std::path::MAIN_SEPARATOR) {
        return Err(CliError::Usage(format!(
            "{}: is a directory; give a file name (such as out.png)",
            output.display()
        )));
    }
    if let Some(dir) = output.parent().filter(|d| !d.as_os_str().is_empty()) {
        if !dir.is_dir() {
            return Err(CliError::Runtime(format!(
                "{}: cannot write: directory {} does not exist",
                output.display(),
                dir.display()
            )));
        }
    }
    Ok(())
}

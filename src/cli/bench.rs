//! `shadelab bench`: run time against error for every scene family, with
//! progress on stderr, a table or JSON on stdout, and a log-log plot.

use super::CliError;
use clap::Args;
use shadelab::bench::{self, Family, Plan, Progress, Report};
use std::io::Write;
use std::path::{Path, PathBuf};

#[derive(Debug, Args)]
pub struct BenchArgs {
    /// A reduced set (smaller images, fewer cases and frames) that runs in
    /// seconds.
    #[arg(long)]
    pub quick: bool,

    /// Print the results as JSON (for scripts) instead of the table.
    #[arg(long)]
    pub json: bool,

    /// Also draw run time against max error (log-log, one panel a family,
    /// the Pareto front marked) to this PNG.
    #[arg(long, value_name = "FILE.png")]
    pub plot: Option<PathBuf>,

    /// Only this family (repeatable): lab-sphere, spot-plane, bump-sphere,
    /// mesh-gouraud, mesh-phong, cook-torrance.
    #[arg(long, value_name = "NAME")]
    pub family: Vec<Family>,

    /// Instead of the competitors, sweep the toolbox aa's refinement
    /// thresholds (spot-plane, bump-sphere, the meshes, cook-torrance): run
    /// time and error from refining every pixel that varies to never
    /// refining, the default among them, and the setting a stated rule
    /// picks (the fewest refinements that keep the finest setting's 8-bit
    /// quality).
    #[arg(long, conflicts_with = "plot")]
    pub sweep: bool,
}

/// The plot's size in pixels.
const PLOT_SIZE: (u32, u32) = (1200, 820);

/// The processor's model name, where Linux tells it.
fn cpu_name() -> Option<String> {
    let info = std::fs::read_to_string("/proc/cpuinfo").ok()?;
    info.lines()
        .find_map(|l| l.strip_prefix("model name"))
        .and_then(|l| l.split_once(':'))
        .map(|(_, name)| name.trim().to_string())
}

/// Refuses a plot path that could not be written, before minutes of work.
fn check_plot_path(path: &Path) -> Result<(), CliError> {
    let png = path
        .extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("png"));
    if !png {
        return Err(CliError::Usage(format!(
            "--plot: expected a .png file, got '{}'",
            path.display()
        )));
    }
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    if !dir.is_dir() {
        return Err(CliError::Io(format!(
            "--plot: cannot write '{}': no folder '{}'",
            path.display(),
            dir.display()
        )));
    }
    Ok(())
}

/// Prints what the bench is doing to stderr as it goes.
fn show(p: Progress<'_>) {
    let mut err = std::io::stderr().lock();
    let _ = match p {
        Progress::Case { index, total, case } => write!(
            err,
            "[{:>2}/{total}] {} {} {}×{}: reference",
            index + 1,
            case.family,
            case.label,
            case.width,
            case.height
        ),
        Progress::Reference { seconds } => write!(err, " {seconds:.1} s"),
        Progress::Sweep { point } => {
            let last = point.factor == bench::sweep::FACTORS[bench::sweep::FACTORS.len() - 1];
            write!(
                err,
                " · {} {:.3} ms{}",
                point.label,
                point.timing.median_ms,
                if last { "\n" } else { "" }
            )
        }
        Progress::Competitor { outcome } => {
            let last =
                outcome.competitor == bench::Competitor::ALL[bench::Competitor::ALL.len() - 1];
            write!(
                err,
                " · {} {:.3} ms{}",
                outcome.competitor.name(),
                outcome.timing.median_ms,
                if last { "\n" } else { "" }
            )
        }
    };
    let _ = err.flush();
}

/// Runs the bench; the text for stdout.
pub fn bench(args: &BenchArgs) -> Result<String, CliError> {
    if let Some(path) = &args.plot {
        check_plot_path(path)?;
    }
    let plan = Plan {
        quick: args.quick,
        families: args.family.clone(),
    };
    if args.sweep {
        let report = bench::sweep::sweep(&plan, cpu_name(), &mut show).map_err(|e| match e {
            bench::BenchError::Usage(what) => CliError::Usage(what),
            e => CliError::Io(e.to_string()),
        })?;
        return if args.json {
            serde_json::to_string_pretty(&report)
                .map_err(|e| CliError::Io(format!("--json: cannot encode the results: {e}")))
        } else {
            Ok(report.table().trim_end().to_string())
        };
    }
    let report =
        bench::run(&plan, cpu_name(), &mut show).map_err(|e| CliError::Io(e.to_string()))?;
    if let Some(path) = &args.plot {
        write_plot(&report, path)?;
    }
    if args.json {
        serde_json::to_string_pretty(&report)
            .map_err(|e| CliError::Io(format!("--json: cannot encode the results: {e}")))
    } else {
        let mut text = report.table();
        if let Some(path) = &args.plot {
            text.push_str(&format!("\nwrote {}\n", path.display()));
        }
        Ok(text.trim_end().to_string())
    }
}

fn write_plot(report: &Report, path: &Path) -> Result<(), CliError> {
    let (w, h) = PLOT_SIZE;
    let pixmap = bench::plot(report, w, h).map_err(|e| CliError::Io(format!("--plot: {e}")))?;
    pixmap
        .save_png(path)
        .map_err(|e| CliError::Io(format!("--plot: cannot write '{}': {e}", path.display())))
}

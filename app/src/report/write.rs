//! The report's files: `report.md`, `report.csv`, `convergence.csv` and the
//! plots.

use super::*;

/// The commit of the current directory's checkout, or "unknown".
pub(super) fn commit() -> String {
    let out = std::process::Command::new("git").args(["rev-parse", "--short", "HEAD"]).output();
    match out {
        Ok(o) if o.status.success() => {
            let id = String::from_utf8_lossy(&o.stdout).trim().to_string();
            let dirty = std::process::Command::new("git")
                .args(["status", "--porcelain", "--untracked-files=no"])
                .output()
                .is_ok_and(|o| !o.stdout.is_empty());
            if dirty {
                format!("{id} (with uncommitted changes)")
            } else {
                id
            }
        }
        _ => "unknown".into(),
    }
}

/// The current UTC time as `YYYY-MM-DD HH:MM UTC`.
pub(super) fn utc_now() -> String {
    let secs = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map_or(0, |d| d.as_secs()) as i64;
    let (days, rem) = (secs.div_euclid(86_400), secs.rem_euclid(86_400));
    // Days since 1970-01-01 to a civil date (Hinnant's algorithm).
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let day = doy - (153 * mp + 2) / 5 + 1;
    let month = if mp < 10 { mp + 3 } else { mp - 9 };
    let year = yoe + era * 400 + i64::from(month <= 2);
    format!("{year:04}-{month:02}-{day:02} {:02}:{:02} UTC", rem / 3600, rem % 3600 / 60)
}

/// A CSV field, quoted when it holds a comma or a quote.
pub(super) fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// The CSV header of `report.csv`.
pub const CSV_HEADER: &str =
    "scene,kind,method,engine,filter,pattern,setting,spp,work,rmse,psnr_db,max_abs,setup_ms,run_ms,timing";

/// Writes `report.md`, `report.csv`, `convergence.csv` and the plots.
pub fn write(report: &Report, out: &Path) -> Result<Vec<PathBuf>, ReportError> {
    let write_file = |path: PathBuf, text: String| -> Result<PathBuf, ReportError> {
        std::fs::write(&path, text).map_err(|e| ReportError::Write { path: path.clone(), message: e.to_string() })?;
        Ok(path)
    };
    let mut written = Vec::new();
    let mut csv = format!("{CSV_HEADER}\n");
    for r in report.scenes.iter().flat_map(|s| &s.rows) {
        let fields = [
            r.scene.clone(),
            r.kind.to_string(),
            r.method.clone(),
            r.engine.name().to_string(),
            r.filter.clone(),
            r.pattern.clone(),
            r.setting.clone(),
            r.spp.map_or(String::new(), |s| format!("{s:.4}")),
            r.work.to_string(),
            format!("{:.6e}", r.rmse),
            format!("{:.3}", r.psnr_db),
            format!("{:.6e}", r.max_abs),
            format!("{:.3}", r.setup_ms),
            format!("{:.4}", r.run_ms),
            r.timing.to_string(),
        ];
        csv.push_str(&fields.iter().map(|f| csv_field(f)).collect::<Vec<_>>().join(","));
        csv.push('\n');
    }
    written.push(write_file(out.join("report.csv"), csv)?);
    let mut conv = String::from("scene,b,c,predicted_order,measured_order,sizes,rmse\n");
    for c in report.scenes.iter().flat_map(|s| &s.convergence) {
        let sizes: Vec<String> = c.sizes.iter().map(|n| n.to_string()).collect();
        let errs: Vec<String> = c.errors.iter().map(|e| format!("{e:.6e}")).collect();
        conv.push_str(&format!(
            "{},{},{},{},{:.3},{},{}\n",
            csv_field(&c.scene),
            c.b,
            c.c,
            c.predicted,
            c.measured,
            sizes.join(";"),
            errs.join(";")
        ));
    }
    written.push(write_file(out.join("convergence.csv"), conv)?);
    let mut md = String::from("# nyquist report: error against run time\n\n");
    md.push_str(&format!(
        "- adapter: {}\n- driver: {}\n- date: {}\n- commit: {}\n- timing: GPU rows by {} (device-resident for resampling: the input is uploaded once; zone plate rows include their readback), CPU rows by wall clock; the median of N runs after one warm-up (N per scene, at most {CPU_MAX_RUNS} for the CPU). `setup ms` is pipeline creation, upload and the first dispatch, apart from the run time.\n\n",
        report.adapter, report.driver, report.date, report.commit, report.gpu_timing
    ));
    for sr in &report.scenes {
        let name = sr.scene.name();
        md.push_str(&format!("## {name} ({})\n\n", sr.scene.kind()));
        let plot_name = format!("plot-{}.png", slug(name));
        let points: Vec<plot::Point> = sr
            .rows
            .iter()
            .map(|r| plot::Point {
                panel: r.panel.clone(),
                series: r.series.clone(),
                gpu: r.engine == EngineName::Gpu,
                ms: r.run_ms,
                error: r.rmse,
            })
            .collect();
        let front = plot::pareto_front(&points);
        if points.iter().any(|p| p.ms > 0.0 && p.error > 0.0 && p.error.is_finite()) {
            let path = out.join(&plot_name);
            plot::error_vs_time(&path, name, &points)?;
            written.push(path);
            md.push_str(&format!("![{name}]({plot_name})\n\n"));
        } else {
            md.push_str("(no row with a positive time and a finite error to plot)\n\n");
        }
        md.push_str("| method | setting | work | RMSE | PSNR dB | max abs | setup ms | run ms | front |\n");
        md.push_str("|---|---|---|---|---|---|---|---|---|\n");
        for (i, r) in sr.rows.iter().enumerate() {
            md.push_str(&format!(
                "| {} | {} | {} | {:.3e} | {:.1} | {:.3e} | {:.1} | {:.3} | {} |\n",
                r.method,
                r.setting,
                r.work,
                r.rmse,
                r.psnr_db,
                r.max_abs,
                r.setup_ms,
                r.run_ms,
                if front.contains(&i) { "●" } else { "" }
            ));
        }
        md.push('\n');
        if !sr.convergence.is_empty() {
            md.push_str("Convergence orders (slope of log RMSE against log spacing over the last halving):\n\n");
            md.push_str("| cubic | B + 2C | predicted | measured | RMSE by grid side |\n|---|---|---|---|---|\n");
            for c in &sr.convergence {
                let by: Vec<String> = c.sizes.iter().zip(&c.errors).map(|(n, e)| format!("{n}: {e:.2e}")).collect();
                md.push_str(&format!(
                    "| {} | {:.3} | {} | {:.2} | {} |\n",
                    cubic_label(c.b, c.c),
                    c.b + 2.0 * c.c,
                    c.predicted,
                    c.measured,
                    by.join(", ")
                ));
            }
            md.push('\n');
        }
        md.push_str("Left out, and what it saved:\n\n");
        for l in &sr.left_out {
            md.push_str(&format!("- {l}\n"));
        }
        md.push_str("\nNotes:\n\n");
        for l in &sr.notes {
            md.push_str(&format!("- {l}\n"));
        }
        md.push_str(&format!("\nImages: `images/{}/`\n\n", slug(name)));
    }
    written.insert(0, write_file(out.join("report.md"), md)?);
    Ok(written)
}

//! Writing runs: the CSV time series, the JSON summary and the SVG plots.

use crate::output::FileError;
use crate::plots;
use dynsurf_runtime::RunResult;
use dynsurf_runtime::Study;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// The time series as CSV text: a header of column names, then one row per record.
pub fn csv_text(run: &RunResult) -> String {
    let mut s = run.columns.join(",");
    s.push('\n');
    for row in run.values.chunks(run.columns.len().max(1)) {
        for (k, v) in row.iter().enumerate() {
            if k > 0 {
                s.push(',');
            }
            push_number(&mut s, *v);
        }
        s.push('\n');
    }
    s
}

/// Appends `v` in the shortest form that reads back exactly: plain decimals for moderate
/// magnitudes, scientific notation for very small or large ones.
fn push_number(s: &mut String, v: f64) {
    let a = v.abs();
    let _ = if v == 0.0 || !v.is_finite() || (1e-4..1e15).contains(&a) {
        write!(s, "{v}")
    } else {
        write!(s, "{v:e}")
    };
}

/// The JSON summary of a study.
pub fn summary_json(study: &Study) -> serde_json::Value {
    serde_json::json!({
        "scenario": study.scenario.name,
        "controller": study.controller.name(),
        "run": study.main.summary,
        "disturbance_toggled": study.toggled.summary,
        "comparison": study.comparison.iter().map(|r| &r.summary).collect::<Vec<_>>(),
        "stability_conditions": crate::conditions::summary_json(&study.scenario.dsc),
        "settings": study.scenario,
    })
}

/// The files [`write_study`] writes.
#[derive(Debug, Clone)]
pub struct WrittenFiles {
    /// The time series of the chosen controller.
    pub csv: PathBuf,
    /// The time series of each of the three controllers, `timeseries-<controller>.csv`.
    pub controllers: Vec<PathBuf>,
    /// The summary.
    pub summary: PathBuf,
    /// The plots.
    pub plots: Vec<PathBuf>,
}

/// Writes `timeseries.csv` (the chosen controller), `timeseries-<controller>.csv` (each of
/// the three), `summary.json`, `responses.svg` (with and without disturbance),
/// `comparison.svg` (the three controllers) and `internals.svg` (their surface errors and
/// network weights) into `dir`, creating it.
pub fn write_study(dir: &Path, study: &Study) -> Result<WrittenFiles, FileError> {
    let io = |path: &Path| {
        let path = path.display().to_string();
        move |error| FileError::Io { path, error }
    };
    std::fs::create_dir_all(dir).map_err(io(dir))?;
    let csv = dir.join("timeseries.csv");
    std::fs::write(&csv, csv_text(&study.main)).map_err(io(&csv))?;
    let mut controllers = Vec::new();
    for run in &study.comparison {
        let file = dir.join(format!("timeseries-{}.csv", run.summary.controller));
        std::fs::write(&file, csv_text(run)).map_err(io(&file))?;
        controllers.push(file);
    }
    let summary = dir.join("summary.json");
    let json = serde_json::to_string_pretty(&summary_json(study)).unwrap_or_default();
    std::fs::write(&summary, json + "\n").map_err(io(&summary))?;

    let (with, without) = if study.scenario.disturbance.enabled {
        (&study.main, &study.toggled)
    } else {
        (&study.toggled, &study.main)
    };
    let responses = dir.join("responses.svg");
    // The runs carry no units of their own: the model's generated registry has them.
    let units = dynsurf_generated::model(&study.model)
        .map(plots::Units::of)
        .unwrap_or(plots::Units {
            units: Vec::new(),
            limits: Vec::new(),
        });
    let raw = raw_commands(study, &study.main);
    let disturbed = format!("{} disturbance", study.disturbance_name);
    plots::draw_runs(
        &responses,
        &format!(
            "{}: {} with and without disturbance",
            study.scenario.name,
            study.controller.name()
        ),
        // The disturbed run first: drawn widest underneath, its oscillation cannot hide the
        // undisturbed run drawn dashed on top of it.
        &[(with, &disturbed), (without, "no disturbance")],
        &units,
        &raw,
    )?;
    let comparison = dir.join("comparison.svg");
    let labelled: Vec<(&RunResult, &str)> = study
        .comparison
        .iter()
        .map(|r| (r, r.summary.controller.as_str()))
        .collect();
    plots::draw_runs(
        &comparison,
        &format!("{}: the three controllers", study.scenario.name),
        &labelled,
        &units,
        &raw,
    )?;
    let internals = dir.join("internals.svg");
    plots::draw_internals(
        &internals,
        &format!(
            "{}: surface errors and network weights of the three controllers",
            study.scenario.name
        ),
        &labelled,
        &units,
    )?;
    Ok(WrittenFiles {
        csv,
        controllers,
        summary,
        plots: vec![responses, comparison, internals],
    })
}

/// The raw step command of each tracked channel over `run`: the channel's value at the start
/// (its prefiltered command's first value) plus every step of the scenario's reference that
/// has been applied, as the corners of a step function from `t = 0` to the run's end.
fn raw_commands(study: &Study, run: &RunResult) -> Vec<plots::RawCommand> {
    let Some(end) = run.column("t").and_then(|t| t.last().copied()) else {
        return Vec::new();
    };
    let tracked = run
        .columns
        .iter()
        .filter_map(|c| c.strip_suffix("_cmd"))
        .filter(|c| run.columns.iter().any(|n| n == c));
    tracked
        .zip(&study.scenario.reference.steps)
        .filter_map(|(column, steps)| {
            let start = *run.column(&format!("{column}_cmd"))?.first()?;
            let steps: Vec<(f64, f64)> = steps.iter().map(|s| (s.time, s.amplitude)).collect();
            Some(plots::RawCommand {
                column: column.to_string(),
                points: step_corners(start, &steps, end),
            })
        })
        .collect()
}

/// The corners `(t, value)` from `t = 0` to `end` of the step function that starts at `start`
/// and adds each `(time, amplitude)` of `steps` at its time (those after `end` left out).
fn step_corners(start: f64, steps: &[(f64, f64)], end: f64) -> Vec<(f64, f64)> {
    let mut steps: Vec<(f64, f64)> = steps.iter().copied().filter(|s| s.0 <= end).collect();
    steps.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut value = start;
    let mut points = vec![(0.0, value)];
    for (time, amplitude) in steps {
        points.push((time, value));
        value += amplitude;
        points.push((time, value));
    }
    points.push((end, value));
    points
}

/// Writes a verification report as `verify_<model>.md` and `verify_<model>.json` into `dir`
/// (created if missing), each whole or not at all. Returns the two paths.
pub fn write_verification(
    dir: &Path,
    report: &dynsurf_verify::Report,
) -> Result<(PathBuf, PathBuf), crate::output::OutputError> {
    let stem = report.file_stem();
    let md_path = dir.join(format!("{stem}.md"));
    let json_path = dir.join(format!("{stem}.json"));
    let json = report
        .to_json()
        .map_err(|e| crate::output::OutputError::Io {
            path: json_path.clone(),
            cause: std::io::Error::other(e.to_string()),
        })?;
    std::fs::create_dir_all(dir).map_err(|cause| crate::output::OutputError::Io {
        path: dir.to_path_buf(),
        cause,
    })?;
    crate::output::write_atomic(&json_path, json.as_bytes())?;
    crate::output::write_atomic(&md_path, report.to_markdown().as_bytes())?;
    Ok((md_path, json_path))
}

#[cfg(test)]
mod tests {
    use super::step_corners;

    #[test]
    fn a_raw_command_steps_at_each_step_time_in_order() {
        assert_eq!(
            step_corners(100.0, &[(5.0, -2.0), (1.0, 10.0), (20.0, 1.0)], 10.0),
            [
                (0.0, 100.0),
                (1.0, 100.0),
                (1.0, 110.0),
                (5.0, 110.0),
                (5.0, 108.0),
                (10.0, 108.0)
            ]
        );
        assert_eq!(
            step_corners(0.0, &[(0.0, 3.0)], 2.0),
            [(0.0, 0.0), (0.0, 0.0), (0.0, 3.0), (2.0, 3.0)]
        );
    }
}

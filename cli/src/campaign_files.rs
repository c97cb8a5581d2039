//! Writing a campaign: the JSON summary, one CSV row per run, SVG histograms, and a scenario
//! file for each worst case that reruns it alone.

use crate::output::FileError;
use dynsurf_runtime::{Campaign, CampaignStatistics, RunRecord, Spread, Uncertainty};
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// The files [`write_campaign`] wrote.
#[derive(Debug, Clone)]
pub struct WrittenCampaign {
    /// `summary.json`.
    pub summary: PathBuf,
    /// `runs.csv`.
    pub runs: PathBuf,
    /// `histograms.svg`.
    pub histograms: PathBuf,
    /// `parameters.svg`.
    pub parameters: PathBuf,
    /// For each worst case: its run index, its scenario file and the command that reruns it.
    pub worst: Vec<(usize, PathBuf, String)>,
}

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> FileError + use<> {
    let path = path.display().to_string();
    move |error| FileError::Io { path, error }
}

/// The command that reruns a worst case from its scenario file.
pub fn rerun_command(campaign: &Campaign, file: &Path) -> String {
    // `--model` only where it is not the default, so the winged cone's command reads as before.
    let model = if campaign.model == dynsurf_runtime::DEFAULT_CONTROL_MODEL {
        String::new()
    } else {
        format!("--model {} ", campaign.model)
    };
    format!(
        "dynsurf simulate {model}--scenario {} --controller {}",
        file.display(),
        campaign.options.controller.name()
    )
}

/// The spread parameters' values in `u`, for a line of text: `k_L 0.812 k_D 1.104 ...`
/// (an offset as `NAME_offset`).
pub fn spread_values(spread: &Spread, u: &Uncertainty) -> String {
    let parts: Vec<String> = spread
        .parameters
        .iter()
        .map(|p| format!("{} {:.3}", p.column(), p.value_in(u)))
        .collect();
    parts.join(" ")
}

/// Every change of `u`, for a line of text: `k_D 1.200 k_L 0.800` (an entry with an offset as
/// `NAME x{scale} +{offset}`); `nominal` when empty.
pub fn uncertainty_line(u: &Uncertainty) -> String {
    uncertainty_line_to(u, 3)
}

/// [`uncertainty_line`] with `digits` decimals.
pub fn uncertainty_line_to(u: &Uncertainty, digits: usize) -> String {
    if u.changes.is_empty() {
        return "nominal".into();
    }
    let parts: Vec<String> = u
        .changes
        .iter()
        .map(|(k, c)| {
            let c = c.as_param_change();
            if c.offset == 0.0 {
                format!("{k} {:.digits$}", c.scale)
            } else {
                format!("{k} x{:.digits$} {:+e}", c.scale, c.offset)
            }
        })
        .collect();
    parts.join(" ")
}

/// One CSV row per finished run: index, verdict, severity, each spread parameter's change, the
/// per-channel errors, the saturated fractions, the simulated time and the failures.
pub fn runs_csv(campaign: &Campaign) -> String {
    let mut s = String::from("run,success,diverged,severity");
    for p in &campaign.spread.parameters {
        let _ = write!(s, ",{}", p.column());
    }
    if let Some(first) = campaign.records.first() {
        for c in &first.summary.channels {
            let _ = write!(
                s,
                ",{n}_rms_error,{n}_max_error,{n}_final_error",
                n = c.name
            );
        }
    }
    for i in &campaign.input_names {
        let _ = write!(s, ",{i}_saturated_fraction");
    }
    s.push_str(",simulated_time,failures\n");
    for r in &campaign.records {
        let _ = write!(
            s,
            "{},{},{},{}",
            r.index,
            r.success(),
            r.diverged(),
            r.severity
        );
        for p in &campaign.spread.parameters {
            let _ = write!(s, ",{}", p.value_in(&r.uncertainty));
        }
        for c in &r.summary.channels {
            let _ = write!(
                s,
                ",{},{},{}",
                c.rms_error, c.max_error, c.max_error_final_tenth
            );
        }
        for f in r.saturated_fraction {
            let _ = write!(s, ",{f}");
        }
        let _ = writeln!(
            s,
            ",{},\"{}\"",
            r.summary.simulated_time,
            r.failures_line().replace('"', "'")
        );
    }
    s
}

/// The JSON summary: the settings, the statistics, and the worst cases with their parameters
/// and rerun commands (`worst` as written by [`write_campaign`]); `timing` is added as is.
pub fn campaign_json(
    campaign: &Campaign,
    stats: &CampaignStatistics,
    worst: &[(usize, PathBuf, String)],
    timing: Option<serde_json::Value>,
) -> serde_json::Value {
    let by_index = |i: usize| campaign.records.iter().find(|r| r.index == i);
    let worst: Vec<serde_json::Value> = stats
        .worst
        .iter()
        .filter_map(|&i| by_index(i))
        .map(|r| {
            let rerun = worst.iter().find(|w| w.0 == r.index);
            serde_json::json!({
                "run": r.index,
                "success": r.success(),
                "severity": r.severity.is_finite().then_some(r.severity),
                "failures": r.failures,
                "drawn": r.drawn,
                "uncertainty": r.uncertainty,
                "summary": r.summary,
                "saturated_fraction": r.saturated_fraction,
                "scenario_file": rerun.map(|w| w.1.display().to_string()),
                "command": rerun.map(|w| w.2.clone()),
            })
        })
        .collect();
    serde_json::json!({
        "scenario": campaign.scenario.name,
        "controller": campaign.options.controller.name(),
        "seed": campaign.options.seed,
        "runs_requested": stats.requested,
        "runs_finished": stats.finished,
        "interrupted": campaign.interrupted,
        "success_rate": stats.success_rate,
        "successes": stats.successes,
        "failures": {
            "diverged": stats.diverged,
            "tracking": stats.tracking_failures,
            "saturation": stats.saturation_failures,
        },
        "channels": stats.channels,
        "worst": worst,
        "spread": campaign.spread,
        "timing": timing,
        "settings": campaign.scenario,
    })
}

/// Writes `summary.json`, `runs.csv`, `histograms.svg`, `parameters.svg` and `worst/run-NNNNN.toml` (one
/// scenario file per worst case) into `dir`, creating it.
pub fn write_campaign(
    dir: &Path,
    campaign: &Campaign,
    timing: Option<serde_json::Value>,
) -> Result<WrittenCampaign, FileError> {
    write_campaign_to(dir, dir, campaign, timing)
}

/// [`write_campaign`] into `dir`, for files that will be read from `shown` (a folder the
/// caller moves `dir` to): the rerun commands and the returned paths name `shown`.
pub fn write_campaign_to(
    dir: &Path,
    shown: &Path,
    campaign: &Campaign,
    timing: Option<serde_json::Value>,
) -> Result<WrittenCampaign, FileError> {
    std::fs::create_dir_all(dir).map_err(io(dir))?;
    let stats = campaign.statistics();
    let worst_dir = dir.join("worst");
    if !stats.worst.is_empty() {
        std::fs::create_dir_all(&worst_dir).map_err(io(&worst_dir))?;
    }
    let mut worst = Vec::new();
    for &i in &stats.worst {
        let Some(r) = campaign.records.iter().find(|r| r.index == i) else {
            continue;
        };
        let scenario = campaign.rerun_scenario(r);
        let name = format!("run-{i:05}.toml");
        let file = worst_dir.join(&name);
        let file_shown = shown.join("worst").join(&name);
        let text = toml::to_string(&scenario).map_err(|e| FileError::Io {
            path: file.display().to_string(),
            error: std::io::Error::other(e.to_string()),
        })?;
        let header = format!(
            "# Run {i} of the campaign on `{}` (seed {}): {}\n# Rerun alone: {}\n\n",
            campaign.scenario.name,
            campaign.options.seed,
            if r.success() {
                "succeeded".to_string()
            } else {
                r.failures_line()
            },
            rerun_command(campaign, &file_shown)
        );
        std::fs::write(&file, header + &text).map_err(io(&file))?;
        let command = rerun_command(campaign, &file_shown);
        worst.push((i, file_shown, command));
    }
    let runs = dir.join("runs.csv");
    std::fs::write(&runs, runs_csv(campaign)).map_err(io(&runs))?;
    let histograms = dir.join("histograms.svg");
    draw_histograms(&histograms, campaign, &stats)?;
    let parameters = dir.join("parameters.svg");
    draw_parameters(&parameters, campaign)?;
    let summary = dir.join("summary.json");
    let json = serde_json::to_string_pretty(&campaign_json(campaign, &stats, &worst, timing))
        .unwrap_or_default();
    std::fs::write(&summary, json + "\n").map_err(io(&summary))?;
    Ok(WrittenCampaign {
        summary: shown.join("summary.json"),
        runs: shown.join("runs.csv"),
        histograms: shown.join("histograms.svg"),
        parameters: shown.join("parameters.svg"),
        worst,
    })
}

/// Number of histogram bins.
const BINS: usize = 30;

/// A histogram panel: title, values, the criterion's limit if any.
type Panel = (String, Vec<f64>, Option<f64>);

/// Histograms of the RMS, max and final-tenth errors of each channel over the complete runs,
/// with the criterion's limit dashed in red where it falls inside the range.
fn draw_histograms(
    path: &Path,
    campaign: &Campaign,
    stats: &CampaignStatistics,
) -> Result<(), FileError> {
    let err = |e: String| FileError::Plot {
        path: path.display().to_string(),
        message: e,
    };
    let complete: Vec<&RunRecord> = campaign.records.iter().filter(|r| !r.diverged()).collect();
    let channels = campaign
        .records
        .first()
        .map_or(0, |r| r.summary.channels.len());
    let criteria = &campaign.spread.criteria;
    let mut panels: Vec<Panel> = Vec::new();
    for (metric, limit) in [
        ("RMS error", None),
        ("max error", Some(&criteria.max_error)),
        ("max error over the last 10 %", Some(&criteria.final_error)),
    ] {
        for j in 0..channels {
            let Some(first) = campaign.records.first() else {
                continue;
            };
            let c = &first.summary.channels[j];
            let values = complete
                .iter()
                .map(|r| {
                    let c = &r.summary.channels[j];
                    match metric {
                        "RMS error" => c.rms_error,
                        "max error" => c.max_error,
                        _ => c.max_error_final_tenth,
                    }
                })
                .collect();
            panels.push((
                format!("{} {metric} ({})", c.name, c.unit),
                values,
                limit.map(|l| l[j]),
            ));
        }
    }
    let cols = channels.max(1);
    let rows = panels.len().div_ceil(cols).max(1);
    let root =
        SVGBackend::new(path, (600 * cols as u32, 50 + 300 * rows as u32)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(e.to_string()))?;
    let title = format!(
        "{}: {} of {} runs{} (seed {}), success rate {:.1} %, {} diverged (not drawn)",
        campaign.scenario.name,
        stats.finished,
        stats.requested,
        if campaign.interrupted {
            ", INTERRUPTED"
        } else {
            ""
        },
        campaign.options.seed,
        100.0 * stats.success_rate,
        stats.diverged
    );
    let root = root
        .titled(&title, ("sans-serif", 18))
        .map_err(|e| err(e.to_string()))?;
    let areas = root.split_evenly((rows, cols));
    for ((title, values, limit), area) in panels.iter().zip(areas.iter()) {
        let finite: Vec<f64> = values.iter().copied().filter(|v| v.is_finite()).collect();
        if finite.is_empty() {
            continue;
        }
        let lo = finite.iter().copied().fold(f64::INFINITY, f64::min);
        let mut hi = finite.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        if hi <= lo {
            hi = lo + lo.abs().max(1e-12);
        }
        let width = (hi - lo) / BINS as f64;
        let mut counts = [0usize; BINS];
        for v in &finite {
            let b = (((v - lo) / width) as usize).min(BINS - 1);
            counts[b] += 1;
        }
        let top = counts.iter().copied().max().unwrap_or(1) as f64 * 1.1;
        let caption = match limit {
            Some(l) => format!("{title}, limit {l}"),
            None => title.clone(),
        };
        let mut chart = count_axes(path, area, &caption, lo..hi, top)?;
        let fill = RGBColor(31, 119, 180).mix(0.7).filled();
        chart
            .draw_series(counts.iter().enumerate().map(|(b, &n)| {
                let x0 = lo + b as f64 * width;
                Rectangle::new([(x0, 0.0), (x0 + width, n as f64)], fill)
            }))
            .map_err(|e| err(e.to_string()))?;
        if let Some(l) = limit
            && (lo..=hi).contains(l)
        {
            chart
                .draw_series(DashedLineSeries::new(
                    vec![(*l, 0.0), (*l, top)],
                    6,
                    4,
                    ShapeStyle::from(&RED).stroke_width(2),
                ))
                .map_err(|e| err(e.to_string()))?;
        }
    }
    root.present().map_err(|e| err(e.to_string()))?;
    Ok(())
}

/// For each parameter, the histogram of the plant's factor over the finished runs, successes
/// (blue) stacked under failures (red): where in the spread the failures lie.
/// Axes for counts of runs over `x`, with the campaign panels' caption, margins and mesh.
fn count_axes<'a, 'b>(
    path: &Path,
    area: &'a DrawingArea<SVGBackend<'b>, plotters::coord::Shift>,
    caption: &str,
    x: std::ops::Range<f64>,
    top: f64,
) -> Result<ChartContext<'a, SVGBackend<'b>, Cartesian2d<RangedCoordf64, RangedCoordf64>>, FileError>
{
    let err = |e: String| FileError::Plot {
        path: path.display().to_string(),
        message: e,
    };
    let mut chart = ChartBuilder::on(area)
        .caption(caption, ("sans-serif", 15))
        .margin(10)
        .x_label_area_size(30)
        .y_label_area_size(50)
        .build_cartesian_2d(x, 0.0..top)
        .map_err(|e| err(e.to_string()))?;
    chart
        .configure_mesh()
        .y_desc("runs")
        // Counts are whole: a tick between two whole numbers gets no label (it once read
        // 0, 1, 1, 2, 2, ...).
        .y_label_formatter(&|v| {
            if (v - v.round()).abs() < 1e-9 {
                format!("{}", v.round())
            } else {
                String::new()
            }
        })
        .light_line_style(WHITE)
        .draw()
        .map_err(|e| err(e.to_string()))?;
    Ok(chart)
}

fn draw_parameters(path: &Path, campaign: &Campaign) -> Result<(), FileError> {
    let err = |e: String| FileError::Plot {
        path: path.display().to_string(),
        message: e,
    };
    let parameters = &campaign.spread.parameters;
    let (cols, rows) = (3, parameters.len().div_ceil(3).max(1));
    let root =
        SVGBackend::new(path, (450 * cols as u32, 50 + 280 * rows as u32)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(e.to_string()))?;
    let root = root
        .titled(
            &format!(
                "{}: plant factors of the successful (blue) and failed (red) runs",
                campaign.scenario.name
            ),
            ("sans-serif", 18),
        )
        .map_err(|e| err(e.to_string()))?;
    let areas = root.split_evenly((rows, cols));
    for (parameter, area) in parameters.iter().zip(areas.iter()) {
        let name = parameter.column();
        let values: Vec<(f64, bool)> = campaign
            .records
            .iter()
            .map(|r| (parameter.value_in(&r.uncertainty), r.success()))
            .filter(|(v, _)| v.is_finite())
            .collect();
        if values.is_empty() {
            continue;
        }
        let lo = values.iter().map(|v| v.0).fold(f64::INFINITY, f64::min);
        let mut hi = values.iter().map(|v| v.0).fold(f64::NEG_INFINITY, f64::max);
        if hi <= lo {
            hi = lo + lo.abs().max(1e-12) * 1e-3;
        }
        let width = (hi - lo) / BINS as f64;
        let mut counts = [[0usize; 2]; BINS];
        for (v, ok) in &values {
            let b = (((v - lo) / width) as usize).min(BINS - 1);
            counts[b][usize::from(!ok)] += 1;
        }
        let top = counts.iter().map(|c| c[0] + c[1]).max().unwrap_or(1) as f64 * 1.1;
        let mut chart = count_axes(path, area, &format!("{name} factor"), lo..hi, top)?;
        let ok = RGBColor(31, 119, 180).mix(0.7).filled();
        let bad = RGBColor(214, 39, 40).mix(0.7).filled();
        chart
            .draw_series(counts.iter().enumerate().flat_map(|(b, c)| {
                let x0 = lo + b as f64 * width;
                let (s, f) = (c[0] as f64, c[1] as f64);
                [
                    Rectangle::new([(x0, 0.0), (x0 + width, s)], ok),
                    Rectangle::new([(x0, s), (x0 + width, s + f)], bad),
                ]
            }))
            .map_err(|e| err(e.to_string()))?;
    }
    root.present().map_err(|e| err(e.to_string()))?;
    Ok(())
}

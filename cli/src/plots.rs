//! SVG plots of the paper's kind: a grid of time histories, one line per run.
//!
//! Panels: the two tracked channels with their command (dashed), the tracking errors, and
//! every state and input of the model that is not already shown.

use crate::output::FileError;
use dynsurf_runtime::RunResult;
use plotters::prelude::*;
use std::path::Path;

const COLOURS: [RGBColor; 4] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
];

/// A line to draw: points, label, colour, dashed.
type Line = (Vec<(f64, f64)>, String, RGBColor, bool);

/// One panel: a title and the column it plots, with the command column drawn dashed if any.
struct Panel {
    title: String,
    column: String,
    command: Option<String>,
    /// A column subtracted from `column` (for tracking-error panels).
    minus: Option<String>,
}

fn panels(run: &RunResult) -> Vec<Panel> {
    let cols = &run.columns;
    let tracked: Vec<String> = cols
        .iter()
        .filter_map(|c| c.strip_suffix("_cmd").map(str::to_string))
        .filter(|c| cols.contains(c))
        .collect();
    let mut p: Vec<Panel> = Vec::new();
    for c in &tracked {
        p.push(Panel {
            title: c.clone(),
            column: c.clone(),
            command: Some(format!("{c}_cmd")),
            minus: None,
        });
        p.push(Panel {
            title: format!("tracking error {c} - {c}_cmd"),
            column: c.clone(),
            command: None,
            minus: Some(format!("{c}_cmd")),
        });
    }
    // States and applied inputs: the columns between `t` and the first `_demand` column.
    let end = cols
        .iter()
        .position(|c| c.ends_with("_demand"))
        .unwrap_or(cols.len());
    for c in cols.iter().take(end).skip(1) {
        if !tracked.contains(c) {
            p.push(Panel {
                title: c.clone(),
                column: c.clone(),
                command: None,
                minus: None,
            });
        }
    }
    p
}

/// Most points drawn per line; longer series are thinned to every k-th point (the last kept).
const MAX_POINTS: usize = 2000;

fn series(run: &RunResult, column: &str, minus: Option<&str>) -> Vec<(f64, f64)> {
    let values = match minus {
        None => run.column(column),
        Some(m) => run
            .column(column)
            .zip(run.column(m))
            .map(|(a, b)| a.iter().zip(b).map(|(a, b)| a - b).collect()),
    };
    match (run.column("t"), values) {
        (Some(t), Some(v)) => {
            let n = t.len();
            let every = n.div_ceil(MAX_POINTS).max(1);
            t.into_iter()
                .zip(v)
                .enumerate()
                .filter(|(k, _)| k % every == 0 || *k + 1 == n)
                .map(|(_, p)| p)
                .filter(|(_, v)| v.is_finite())
                .collect()
        }
        _ => Vec::new(),
    }
}

/// Draws the runs, labelled, into an SVG file at `path`.
pub fn draw_runs(path: &Path, title: &str, runs: &[(&RunResult, &str)]) -> Result<(), FileError> {
    let err = |e: String| FileError::Plot {
        path: path.display().to_string(),
        message: e,
    };
    let Some((first, _)) = runs.first() else {
        return Ok(());
    };
    let panels = panels(first);
    let cols = 3;
    let rows = panels.len().div_ceil(cols);
    let root = SVGBackend::new(path, (1200, 40 + 260 * rows as u32)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(e.to_string()))?;
    let root = root
        .titled(title, ("sans-serif", 20))
        .map_err(|e| err(e.to_string()))?;
    let areas = root.split_evenly((rows, cols));
    for (panel, area) in panels.iter().zip(areas.iter()) {
        let mut lines: Vec<Line> = Vec::new();
        for (k, (run, label)) in runs.iter().enumerate() {
            let colour = COLOURS[k % COLOURS.len()];
            lines.push((
                series(run, &panel.column, panel.minus.as_deref()),
                label.to_string(),
                colour,
                false,
            ));
            if let (0, Some(cmd)) = (k, &panel.command) {
                lines.push((
                    series(run, cmd, None),
                    "command".to_string(),
                    RGBColor(0, 0, 0),
                    true,
                ));
            }
        }
        let points = lines.iter().flat_map(|l| l.0.iter());
        let (mut t0, mut t1, mut y0, mut y1) = (
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
        );
        for &(t, y) in points {
            t0 = t0.min(t);
            t1 = t1.max(t);
            y0 = y0.min(y);
            y1 = y1.max(y);
        }
        if !(t0.is_finite() && y0.is_finite()) {
            continue;
        }
        if t1 <= t0 {
            t1 = t0 + 1.0;
        }
        let pad = ((y1 - y0) * 0.05).max(1e-9 * (1.0 + y1.abs()));
        let mut chart = ChartBuilder::on(area)
            .caption(&panel.title, ("sans-serif", 15))
            .margin(8)
            .x_label_area_size(28)
            .y_label_area_size(70)
            .build_cartesian_2d(t0..t1, (y0 - pad)..(y1 + pad))
            .map_err(|e| err(e.to_string()))?;
        chart
            .configure_mesh()
            .x_desc("t (s)")
            .light_line_style(WHITE)
            .draw()
            .map_err(|e| err(e.to_string()))?;
        for (data, label, colour, dashed) in lines {
            let style = ShapeStyle::from(&colour).stroke_width(if dashed { 1 } else { 2 });
            let drawn = if dashed {
                chart.draw_series(DashedLineSeries::new(data, 6, 4, style))
            } else {
                chart.draw_series(LineSeries::new(data, style))
            }
            .map_err(|e| err(e.to_string()))?;
            drawn
                .label(label)
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], colour));
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .draw()
            .map_err(|e| err(e.to_string()))?;
    }
    root.present().map_err(|e| err(e.to_string()))?;
    Ok(())
}

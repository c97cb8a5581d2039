//! SVG plots of the paper's kind: a grid of time histories, one line per run.
//!
//! Panels: the two tracked channels with their command (dashed), the tracking errors, and
//! every state and input of the model that is not already shown. Conventions: every axis
//! names its quantity and unit; angles are drawn in degrees (a column in `rad` or `rad/s`
//! becomes `deg` or `deg/s`); an input's limits are drawn dashed grey when they fall near the
//! data, and named in the panel's title otherwise; the runs share one legend above the
//! panels, off the data; the first run is drawn widest and the later ones narrower on top
//! of it, so traces that coincide stay visible.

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

/// A line to draw: points, label, colour, width, dashed.
type Line = (Vec<(f64, f64)>, String, RGBColor, u32, bool);

/// What the plots know of the model's columns: units, and the inputs' limits.
pub struct Units<'a> {
    /// `(column, unit)` of the states, inputs and outputs.
    pub units: Vec<(&'a str, &'a str)>,
    /// `(input, lo, hi)`.
    pub limits: Vec<(&'a str, f64, f64)>,
}

impl<'a> Units<'a> {
    /// The units and input limits of a registered model.
    pub fn of(m: &'a dynsurf_generated::RegisteredModel) -> Self {
        let mut units: Vec<(&str, &str)> = Vec::new();
        for (names, us) in [
            (m.state_names, m.state_units),
            (m.input_names, m.input_units),
            (m.output_names, m.output_units),
        ] {
            units.extend(names.iter().copied().zip(us.iter().copied()));
        }
        let limits = m
            .input_names
            .iter()
            .zip(m.u_min.iter().zip(m.u_max))
            .map(|(n, (lo, hi))| (*n, *lo, *hi))
            .collect();
        Units { units, limits }
    }

    /// The unit of a column (a command or an error has its channel's unit).
    fn unit(&self, column: &str) -> Option<&'a str> {
        let base = column.strip_suffix("_cmd").unwrap_or(column);
        self.units.iter().find(|(n, _)| *n == base).map(|(_, u)| *u)
    }

    /// The factor to draw a column with and the unit drawn: degrees for angles.
    fn scale(&self, column: &str) -> (f64, String) {
        match self.unit(column) {
            Some("rad") => (180.0 / std::f64::consts::PI, "deg".into()),
            Some("rad/s") => (180.0 / std::f64::consts::PI, "deg/s".into()),
            // Dimensionless: no unit to name.
            Some("1") | None => (1.0, String::new()),
            Some(u) => (1.0, u.to_string()),
        }
    }
}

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

fn series(run: &RunResult, column: &str, minus: Option<&str>, scale: f64) -> Vec<(f64, f64)> {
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
                .map(|(_, (t, v))| (t, v * scale))
                .filter(|(_, v)| v.is_finite())
                .collect()
        }
        _ => Vec::new(),
    }
}

/// Draws the runs, labelled, into an SVG file at `path`.
pub fn draw_runs(
    path: &Path,
    title: &str,
    runs: &[(&RunResult, &str)],
    units: &Units,
) -> Result<(), FileError> {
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
    let root = SVGBackend::new(path, (1200, 70 + 260 * rows as u32)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(e.to_string()))?;
    let root = root
        .titled(title, ("sans-serif", 20))
        .map_err(|e| err(e.to_string()))?;
    // One legend for every panel, above them.
    let (legend, grid) = root.split_vertically(30);
    let mut x = 20;
    for (k, (_, label)) in runs.iter().enumerate() {
        let colour = COLOURS[k % COLOURS.len()];
        legend
            .draw(&PathElement::new(
                vec![(x, 15), (x + 28, 15)],
                ShapeStyle::from(&colour).stroke_width(width(k)),
            ))
            .map_err(|e| err(e.to_string()))?;
        legend
            .draw(&Text::new(
                label.to_string(),
                (x + 34, 8),
                ("sans-serif", 14),
            ))
            .map_err(|e| err(e.to_string()))?;
        x += 48 + 8 * label.len() as i32;
    }
    if panels.iter().any(|p| p.command.is_some()) {
        for dash in [x, x + 10, x + 20] {
            legend
                .draw(&PathElement::new(
                    vec![(dash, 15), (dash + 6, 15)],
                    ShapeStyle::from(&BLACK).stroke_width(1),
                ))
                .map_err(|e| err(e.to_string()))?;
        }
        legend
            .draw(&Text::new("command", (x + 34, 8), ("sans-serif", 14)))
            .map_err(|e| err(e.to_string()))?;
    }
    let areas = grid.split_evenly((rows, cols));
    for (panel, area) in panels.iter().zip(areas.iter()) {
        let (scale, unit) = units.scale(&panel.column);
        let mut lines: Vec<Line> = Vec::new();
        for (k, (run, label)) in runs.iter().enumerate() {
            let colour = COLOURS[k % COLOURS.len()];
            lines.push((
                series(run, &panel.column, panel.minus.as_deref(), scale),
                label.to_string(),
                colour,
                width(k),
                false,
            ));
            if let (0, Some(cmd)) = (k, &panel.command) {
                lines.push((
                    series(run, cmd, None, scale),
                    "command".to_string(),
                    RGBColor(0, 0, 0),
                    1,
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
        // An input's limits: drawn when they lie within half the data's range of it, else
        // named in the title.
        let mut title = panel.title.clone();
        let mut limit_lines = Vec::new();
        if panel.minus.is_none()
            && let Some(&(_, lo, hi)) = units.limits.iter().find(|l| l.0 == panel.column)
        {
            let (lo, hi) = (lo * scale, hi * scale);
            let span = (y1 - y0).max(1e-12);
            let (near_lo, near_hi) = (y0 - 0.5 * span, y1 + 0.5 * span);
            for v in [lo, hi] {
                if v >= near_lo && v <= near_hi {
                    y0 = y0.min(v);
                    y1 = y1.max(v);
                    limit_lines.push(v);
                }
            }
            if limit_lines.len() < 2 {
                title = format!("{title} (limits {} to {} {unit})", num(lo), num(hi))
                    .replace(" )", ")");
            }
        }
        let pad = ((y1 - y0) * 0.05).max(1e-9 * (1.0 + y1.abs()));
        let y_desc = if unit.is_empty() {
            panel.column.clone()
        } else {
            format!("{} ({unit})", quantity(panel))
        };
        let mut chart = ChartBuilder::on(area)
            .caption(&title, ("sans-serif", 15))
            .margin(8)
            .margin_right(24)
            .x_label_area_size(32)
            .y_label_area_size(78)
            .build_cartesian_2d(t0..t1, (y0 - pad)..(y1 + pad))
            .map_err(|e| err(e.to_string()))?;
        chart
            .configure_mesh()
            .x_desc("t (s)")
            .y_desc(y_desc)
            .x_labels(6)
            .y_labels(6)
            .light_line_style(WHITE)
            .draw()
            .map_err(|e| err(e.to_string()))?;
        for v in limit_lines {
            chart
                .draw_series(DashedLineSeries::new(
                    vec![(t0, v), (t1, v)],
                    4,
                    4,
                    ShapeStyle::from(&RGBColor(128, 128, 128)).stroke_width(1),
                ))
                .map_err(|e| err(e.to_string()))?;
        }
        for (data, _, colour, w, dashed) in lines {
            let style = ShapeStyle::from(&colour).stroke_width(w);
            if dashed {
                chart.draw_series(DashedLineSeries::new(data, 6, 4, style))
            } else {
                chart.draw_series(LineSeries::new(data, style))
            }
            .map_err(|e| err(e.to_string()))?;
        }
    }
    root.present().map_err(|e| err(e.to_string()))?;
    Ok(())
}

/// The stroke width of run `k`: the first widest, so later runs drawn on top stay visible.
fn width(k: usize) -> u32 {
    3u32.saturating_sub(k as u32).max(1)
}

/// The quantity a panel's y axis shows.
fn quantity(panel: &Panel) -> String {
    match &panel.minus {
        Some(_) => format!("{} error", panel.column),
        None => panel.column.clone(),
    }
}

/// A limit for a title: four significant digits.
fn num(v: f64) -> String {
    format!("{v:.4}")
        .trim_end_matches('0')
        .trim_end_matches('.')
        .to_string()
}

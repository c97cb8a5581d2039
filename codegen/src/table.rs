//! Table declarations: `table cl = spline([knots], [values], natural, clamp);` and
//! `table cm = spline2([x knots], [y knots], [[z at x_0], [z at x_1], ...], not_a_knot,
//! extrapolate);`, read into the data of [`crate::spline`].

use crate::error::Diag;
use crate::spline::{Column, End, Outside, Piece};
use proc_macro2::Span;
use std::path::Path;
use syn::Expr;

/// A table's data, checked.
#[derive(Clone, Debug)]
pub(crate) struct Table {
    /// The knots in the first argument.
    pub xs: Vec<f64>,
    /// The knots in the second, for a 2-D table.
    pub ys: Option<Vec<f64>>,
    /// The pieces of a 1-D table.
    pub pieces: Vec<Piece>,
    /// The pieces of a 2-D table (see [`crate::spline::pieces_2d`]).
    pub columns: Vec<Column>,
    /// What it does outside its knots.
    pub outside: Outside,
}

impl Table {
    /// How many arguments a call takes.
    pub(crate) fn arity(&self) -> usize {
        if self.ys.is_some() { 2 } else { 1 }
    }
}

const FORM: &str = "a table is `spline([knots], [values], natural or not_a_knot, clamp or extrapolate)` or `spline2([x knots], [y knots], [[values at x_0], ...], natural or not_a_knot, clamp or extrapolate)`, the data inline or `csv(\"file.csv\")` beside the model";

/// The data of a table before it is checked: knots, the second knots of a 2-D table, and
/// the values (one row for 1-D).
type Data = (Vec<f64>, Option<Vec<f64>>, Vec<Vec<f64>>);

/// Reads the declaration of table `name`; `dir` is the model file's folder (for CSV
/// files), `constant` evaluates one inline entry (a constant expression).
pub(crate) fn read(
    name: &str,
    expr: &Expr,
    dir: &Path,
    start: impl Fn(&Expr) -> Span,
    mut constant: impl FnMut(&Expr) -> Result<f64, Diag>,
) -> Result<Table, Diag> {
    let Expr::Call(call) = expr else {
        return Err(Diag::at(start(expr), FORM));
    };
    let kind = match &*call.func {
        Expr::Path(p) if p.path.is_ident("spline") => 1,
        Expr::Path(p) if p.path.is_ident("spline2") => 2,
        other => return Err(Diag::at(start(other), FORM)),
    };
    let fname = if kind == 1 { "spline" } else { "spline2" };
    let args: Vec<&Expr> = call.args.iter().collect();
    let file = args.first().and_then(|a| csv_file(a));
    let data_args = if file.is_some() { 1 } else { kind + 1 };
    if args.len() != data_args + 2 {
        return Err(Diag::at(
            start(&call.func),
            format!(
                "`{fname}` takes {} arguments, got {}: {FORM}",
                data_args + 2,
                args.len()
            ),
        ));
    }
    let word = |e: &Expr, words: [&str; 2]| -> Result<usize, Diag> {
        match e {
            Expr::Path(p) => words.iter().position(|w| p.path.is_ident(w)),
            _ => None,
        }
        .ok_or_else(|| {
            Diag::at(
                start(e),
                format!("expected `{}` or `{}`", words[0], words[1]),
            )
        })
    };
    let end = [End::Natural, End::NotAKnot][word(args[data_args], ["natural", "not_a_knot"])?];
    let outside = [Outside::Clamp, Outside::Extrapolate]
        [word(args[data_args + 1], ["clamp", "extrapolate"])?];
    let (xs, ys, z) = match &file {
        Some(file) => {
            let at = start(args[0]);
            let path = dir.join(file);
            let text = std::fs::read_to_string(&path).map_err(|e| {
                Diag::at(
                    at,
                    format!("table `{name}`: cannot read {}: {e}", path.display()),
                )
            })?;
            csv_data(&text, kind)
                .map_err(|m| Diag::at(at, format!("table `{name}`: {file} {m}")))?
        }
        None => inline_data(name, &args, kind, &start, &mut constant)?,
    };
    // Where to blame the knots and values: the data's first argument.
    let blame = |k: usize| start(args[if file.is_some() { 0 } else { k }]);
    let knots = |xs: &[f64], at: Span| -> Result<(), Diag> {
        let least = if end == End::Natural { 2 } else { 4 };
        if xs.len() < least {
            return Err(Diag::at(
                at,
                format!(
                    "table `{name}`: a {} spline needs {least} knots or more, got {}",
                    if end == End::Natural {
                        "natural"
                    } else {
                        "not-a-knot"
                    },
                    xs.len()
                ),
            ));
        }
        if let Some(w) = xs.windows(2).find(|w| w[0] >= w[1]) {
            return Err(Diag::at(
                at,
                format!(
                    "table `{name}`: the knots must increase strictly, and {:?} follows {:?}",
                    w[1], w[0]
                ),
            ));
        }
        Ok(())
    };
    knots(&xs, blame(0))?;
    match ys {
        None => {
            let pieces = crate::spline::pieces(&xs, &z[0], end);
            Ok(Table {
                xs,
                ys: None,
                pieces,
                columns: Vec::new(),
                outside,
            })
        }
        Some(ys) => {
            knots(&ys, blame(1))?;
            let columns = crate::spline::pieces_2d(&xs, &ys, &z, end);
            Ok(Table {
                xs,
                ys: Some(ys),
                pieces: Vec::new(),
                columns,
                outside,
            })
        }
    }
}

/// `csv("file.csv")`: the file's name.
fn csv_file(e: &Expr) -> Option<String> {
    let Expr::Call(c) = e else {
        return None;
    };
    let is_csv = matches!(&*c.func, Expr::Path(p) if p.path.is_ident("csv"));
    match c.args.iter().collect::<Vec<_>>().as_slice() {
        [
            Expr::Lit(syn::ExprLit {
                lit: syn::Lit::Str(s),
                ..
            }),
        ] if is_csv => Some(s.value()),
        _ => None,
    }
}

/// The inline data of a table, its lengths checked.
fn inline_data(
    name: &str,
    args: &[&Expr],
    kind: usize,
    start: &impl Fn(&Expr) -> Span,
    constant: &mut impl FnMut(&Expr) -> Result<f64, Diag>,
) -> Result<Data, Diag> {
    let mut list = |e: &Expr| -> Result<Vec<f64>, Diag> {
        let Expr::Array(a) = e else {
            return Err(Diag::at(
                start(e),
                "expected a list of numbers, like [0.0, 0.5, 1.0]",
            ));
        };
        a.elems.iter().map(&mut *constant).collect()
    };
    let xs = list(args[0])?;
    if kind == 1 {
        let values = list(args[1])?;
        if values.len() != xs.len() {
            return Err(Diag::at(
                start(args[1]),
                format!(
                    "table `{name}` has {} knots and {} values",
                    xs.len(),
                    values.len()
                ),
            ));
        }
        return Ok((xs, None, vec![values]));
    }
    let ys = list(args[1])?;
    let Expr::Array(rows) = args[2] else {
        return Err(Diag::at(
            start(args[2]),
            "expected the values as rows, one per x knot: [[z00, z01, ...], [z10, ...], ...]",
        ));
    };
    let mut z = Vec::new();
    for row in &rows.elems {
        let values = list(row)?;
        if values.len() != ys.len() {
            return Err(Diag::at(
                start(row),
                format!(
                    "table `{name}`: a row has {} value{} for {} y knots",
                    values.len(),
                    if values.len() == 1 { "" } else { "s" },
                    ys.len()
                ),
            ));
        }
        z.push(values);
    }
    if z.len() != xs.len() {
        return Err(Diag::at(
            rows.bracket_token.span.open(),
            format!(
                "table `{name}` has {} x knots and {} rows",
                xs.len(),
                z.len()
            ),
        ));
    }
    Ok((xs, Some(ys), z))
}

/// The data of a CSV file: for a 1-D table, one `x, y` pair a line; for a 2-D table, a first
/// line `label, y_0, y_1, ...` and then one line `x_i, z_i0, z_i1, ...` per x knot. Blank
/// lines and lines starting with `#` are skipped, and so is a first line of a 1-D table
/// that is not numbers (a header). The error names the line.
fn csv_data(text: &str, kind: usize) -> Result<Data, String> {
    let mut lines = text
        .lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l.trim()))
        .filter(|(_, l)| !l.is_empty() && !l.starts_with('#'))
        .peekable();
    let numbers = |line: usize, cells: &[&str]| -> Result<Vec<f64>, String> {
        cells
            .iter()
            .map(|c| match c.trim().parse::<f64>() {
                Ok(v) if v.is_finite() => Ok(v),
                _ => Err(format!(
                    "line {line}: `{}` is not a finite number",
                    c.trim()
                )),
            })
            .collect()
    };
    if kind == 2 {
        let Some((line, head)) = lines.next() else {
            return Err("is empty".into());
        };
        let cells: Vec<&str> = head.split(',').collect();
        let ys = numbers(line, &cells[1..])?;
        let (mut xs, mut z) = (Vec::new(), Vec::new());
        for (line, l) in lines {
            let cells: Vec<&str> = l.split(',').collect();
            let v = numbers(line, &cells)?;
            if v.len() != ys.len() + 1 {
                return Err(format!(
                    "line {line}: {} values for {} y knots",
                    v.len() - 1,
                    ys.len()
                ));
            }
            xs.push(v[0]);
            z.push(v[1..].to_vec());
        }
        return Ok((xs, Some(ys), z));
    }
    if let Some(&(_, first)) = lines.peek()
        && first.split(',').any(|c| c.trim().parse::<f64>().is_err())
    {
        lines.next();
    }
    let (mut xs, mut values) = (Vec::new(), Vec::new());
    for (line, l) in lines {
        let cells: Vec<&str> = l.split(',').collect();
        let v = numbers(line, &cells)?;
        if v.len() != 2 {
            return Err(format!(
                "line {line}: expected `x, y`, got {} values",
                v.len()
            ));
        }
        xs.push(v[0]);
        values.push(v[1]);
    }
    Ok((xs, None, vec![values]))
}

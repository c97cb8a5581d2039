//! Table declarations: `table cl = spline([knots], [values], natural, clamp);` and
//! `table cm = spline2([x knots], [y knots], [[z at x_0], [z at x_1], ...], not_a_knot,
//! extrapolate);`, read into the data of [`crate::spline`].

use crate::error::Diag;
use crate::spline::{Column, End, Outside, Piece};
use proc_macro2::Span;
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

const FORM: &str = "a table is `spline([knots], [values], natural or not_a_knot, clamp or extrapolate)` or `spline2([x knots], [y knots], [[values at x_0], ...], natural or not_a_knot, clamp or extrapolate)`";

/// Reads the declaration of table `name`; `constant` evaluates one entry (a constant
/// expression).
pub(crate) fn read(
    name: &str,
    expr: &Expr,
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
    let args: Vec<&Expr> = call.args.iter().collect();
    if args.len() != kind + 3 {
        return Err(Diag::at(
            start(&call.func),
            format!(
                "`{}` takes {} arguments, got {}: {FORM}",
                if kind == 1 { "spline" } else { "spline2" },
                kind + 3,
                args.len()
            ),
        ));
    }
    let mut list = |e: &Expr| -> Result<Vec<f64>, Diag> {
        let Expr::Array(a) = e else {
            return Err(Diag::at(
                start(e),
                "expected a list of numbers, like [0.0, 0.5, 1.0]",
            ));
        };
        a.elems.iter().map(&mut constant).collect()
    };
    let xs = list(args[0])?;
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
    let end = [End::Natural, End::NotAKnot][word(args[kind + 1], ["natural", "not_a_knot"])?];
    let outside =
        [Outside::Clamp, Outside::Extrapolate][word(args[kind + 2], ["clamp", "extrapolate"])?];
    let knots = |xs: &[f64], e: &Expr| -> Result<(), Diag> {
        let least = if end == End::Natural { 2 } else { 4 };
        if xs.len() < least {
            return Err(Diag::at(
                start(e),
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
                start(e),
                format!(
                    "table `{name}`: the knots must increase strictly, and {:?} follows {:?}",
                    w[1], w[0]
                ),
            ));
        }
        Ok(())
    };
    knots(&xs, args[0])?;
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
        let pieces = crate::spline::pieces(&xs, &values, end);
        return Ok(Table {
            xs,
            ys: None,
            pieces,
            columns: Vec::new(),
            outside,
        });
    }
    let ys = list(args[1])?;
    knots(&ys, args[1])?;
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
    let columns = crate::spline::pieces_2d(&xs, &ys, &z, end);
    Ok(Table {
        xs,
        ys: Some(ys),
        pieces: Vec::new(),
        columns,
        outside,
    })
}

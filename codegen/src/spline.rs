//! Tables: cubic splines through data, built as expressions of the DAG.
//!
//! A 1-D table is the C2 cubic spline through `(x_i, y_i)` with a declared end condition,
//! natural (second derivative 0 at both ends) or not-a-knot (third derivative continuous
//! at the second and the last-but-one knot). It becomes a chain of piecewise nodes, `if x <
//! x_1 { p_0 } else if x < x_2 { p_1 } ...`, each segment's cubic in Horner form in the local
//! `t = x - x_i`: the breakpoint search and the segment's polynomial, flat, with no table in
//! memory (the subexpressions the segments share with their derivatives are computed
//! before the search, so the cost of a call grows with the number of knots). Every
//! derivative the generator takes is that of the segment in force, exact for
//! the spline. Outside `[x_0, x_n]` a table either holds its end values (clamp: derivatives
//! 0 outside, one-sided at the ends) or continues its end cubics (extrapolate: C2
//! everywhere).
//!
//! A 2-D table `z[i][j]` at `(x_i, y_j)` is the tensor-product spline: `f(x, y) = sum_j
//! w_j(y) r_j(x)`, with `r_j` the spline in x through column j and `w_j` the cardinal spline
//! in y (through 1 at `y_j` and 0 at the other knots), since a spline is linear in its
//! values. It interpolates every entry and is C2 in each variable.

use crate::expr::{Cmp, Graph, NodeId};

/// The end condition of a spline.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum End {
    /// Second derivative 0 at both ends (2 knots or more).
    Natural,
    /// Third derivative continuous at the second and last-but-one knots (4 knots or more).
    NotAKnot,
}

/// What a table does outside its knots.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Outside {
    /// Holds the end values.
    Clamp,
    /// Continues the end cubics.
    Extrapolate,
}

/// One cubic piece: `[a, b, c, d]` for `a + b t + c t^2 + d t^3`.
pub type Piece = [f64; 4];

/// The pieces of one term of a 2-D table (see [`pieces_2d`]): the spline in x through a
/// column, and the cardinal spline in y of that column's knot.
pub type Column = (Vec<Piece>, Vec<Piece>);

/// The cubic pieces of a spline: `pieces[i] = [a, b, c, d]` with `p_i(t) = a + b t + c t^2
/// + d t^3` for `t = x - x_i` on `[x_i, x_(i+1)]`.
pub fn pieces(xs: &[f64], ys: &[f64], end: End) -> Vec<Piece> {
    let n = xs.len();
    let h: Vec<f64> = xs.windows(2).map(|w| w[1] - w[0]).collect();
    // The second derivatives m at the knots: A m = r.
    let mut a = vec![vec![0.0; n]; n];
    let mut r = vec![0.0; n];
    for i in 1..n - 1 {
        a[i][i - 1] = h[i - 1];
        a[i][i] = 2.0 * (h[i - 1] + h[i]);
        a[i][i + 1] = h[i];
        r[i] = 6.0 * ((ys[i + 1] - ys[i]) / h[i] - (ys[i] - ys[i - 1]) / h[i - 1]);
    }
    match end {
        End::Natural => {
            a[0][0] = 1.0;
            a[n - 1][n - 1] = 1.0;
        }
        End::NotAKnot => {
            a[0][0] = h[1];
            a[0][1] = -(h[0] + h[1]);
            a[0][2] = h[0];
            let k = n - 1;
            a[k][k - 2] = h[k - 1];
            a[k][k - 1] = -(h[k - 2] + h[k - 1]);
            a[k][k] = h[k - 2];
        }
    }
    let m = solve(a, r);
    (0..n - 1)
        .map(|i| {
            let d = (m[i + 1] - m[i]) / (6.0 * h[i]);
            let b = (ys[i + 1] - ys[i]) / h[i] - h[i] * (2.0 * m[i] + m[i + 1]) / 6.0;
            [ys[i], b, m[i] / 2.0, d]
        })
        .collect()
}

/// Solves `a x = r` by Gaussian elimination with partial pivoting (the systems of splines
/// are nonsingular and small).
fn solve(mut a: Vec<Vec<f64>>, mut r: Vec<f64>) -> Vec<f64> {
    let n = r.len();
    for col in 0..n {
        let pivot = (col..n)
            .max_by(|&i, &j| a[i][col].abs().total_cmp(&a[j][col].abs()))
            .unwrap_or(col);
        a.swap(col, pivot);
        r.swap(col, pivot);
        for row in col + 1..n {
            let f = a[row][col] / a[col][col];
            if f != 0.0 {
                let (top, bottom) = a.split_at_mut(row);
                for (v, p) in bottom[0][col..].iter_mut().zip(&top[col][col..]) {
                    *v -= f * p;
                }
                r[row] -= f * r[col];
            }
        }
    }
    let mut x = vec![0.0; n];
    for row in (0..n).rev() {
        let s: f64 = (row + 1..n).map(|k| a[row][k] * x[k]).sum();
        x[row] = (r[row] - s) / a[row][row];
    }
    x
}

/// The value of the spline of `pieces` over `xs` at `x`, as an expression.
pub fn build(g: &mut Graph, x: NodeId, xs: &[f64], pieces: &[Piece], outside: Outside) -> NodeId {
    let n = xs.len();
    let piece = |g: &mut Graph, i: usize| {
        // x - x_i, written x + |x_i| for a negative knot.
        let t = if xs[i] < 0.0 {
            let c = g.constant(-xs[i]);
            g.add(x, c)
        } else {
            let c = g.constant(xs[i]);
            g.sub(x, c)
        };
        let [a, b, c, d] = pieces[i];
        let mut acc = g.constant(d);
        for k in [c, b, a] {
            let m = g.mul(acc, t);
            let k = g.constant(k);
            acc = g.add(m, k);
        }
        acc
    };
    // From the last segment down: if x < x_(i+1) { p_i } else { what follows }.
    let mut tail = match outside {
        Outside::Clamp => {
            let [a, b, c, d] = pieces[n - 2];
            let h = xs[n - 1] - xs[n - 2];
            g.constant(a + h * (b + h * (c + h * d)))
        }
        Outside::Extrapolate => piece(g, n - 2),
    };
    let last = match outside {
        Outside::Clamp => n - 1,
        Outside::Extrapolate => n - 2,
    };
    for i in (0..last).rev() {
        let p = piece(g, i);
        let knot = g.constant(xs[i + 1]);
        tail = g.select(Cmp::Lt, x, knot, p, tail);
    }
    if outside == Outside::Clamp {
        let first = g.constant(pieces[0][0]);
        let knot = g.constant(xs[0]);
        tail = g.select(Cmp::Lt, x, knot, first, tail);
    }
    tail
}

/// The pieces of a 2-D table `z[i][j]` at `(x_i, y_j)`: for each y knot j, the spline in
/// x through column j, and the cardinal spline in y through 1 at `y_j` and 0 elsewhere.
pub fn pieces_2d(xs: &[f64], ys: &[f64], z: &[Vec<f64>], end: End) -> Vec<Column> {
    (0..ys.len())
        .map(|j| {
            let column: Vec<f64> = z.iter().map(|row| row[j]).collect();
            let unit: Vec<f64> = (0..ys.len()).map(|k| f64::from(u8::from(k == j))).collect();
            (pieces(xs, &column, end), pieces(ys, &unit, end))
        })
        .collect()
}

/// The value of a 2-D table at `(x, y)`, `sum_j w_j(y) r_j(x)` over the pieces of
/// [`pieces_2d`], as an expression.
pub fn build_2d(
    g: &mut Graph,
    (x, y): (NodeId, NodeId),
    (xs, ys): (&[f64], &[f64]),
    columns: &[Column],
    outside: Outside,
) -> NodeId {
    let mut acc = g.constant(0.0);
    for (r, w) in columns {
        let rj = build(g, x, xs, r, outside);
        let wj = build(g, y, ys, w, outside);
        let term = g.mul(wj, rj);
        acc = g.add(acc, term);
    }
    acc
}

#[cfg(test)]
mod tests {
    use super::*;

    fn value(p: &[[f64; 4]], xs: &[f64], x: f64) -> [f64; 4] {
        let i = (0..p.len()).rev().find(|&i| x >= xs[i]).unwrap_or(0);
        let t = x - xs[i];
        let [a, b, c, d] = p[i];
        [
            a + t * (b + t * (c + t * d)),
            b + t * (2.0 * c + 3.0 * t * d),
            2.0 * c + 6.0 * t * d,
            6.0 * d,
        ]
    }

    /// Interpolation at every knot, continuity of the value and the first two derivatives
    /// across the inner knots, and each end condition.
    #[test]
    fn splines_interpolate_are_c2_and_meet_their_end_conditions() {
        let xs = [0.0, 0.5, 1.5, 2.0, 3.5];
        let ys = [1.0, -0.5, 0.25, 2.0, 1.0];
        for end in [End::Natural, End::NotAKnot] {
            let p = pieces(&xs, &ys, end);
            for i in 0..xs.len() - 1 {
                let h = xs[i + 1] - xs[i];
                let [a, b, c, d] = p[i];
                assert_eq!(a, ys[i]);
                let right = [
                    a + h * (b + h * (c + h * d)),
                    b + h * (2.0 * c + 3.0 * h * d),
                    2.0 * c + 6.0 * h * d,
                ];
                assert!(
                    (right[0] - ys[i + 1]).abs() < 1e-14,
                    "{end:?} value at {}",
                    i + 1
                );
                if i + 1 < xs.len() - 1 {
                    let next = value(&p, &xs, xs[i + 1]);
                    for k in 0..3 {
                        assert!(
                            (right[k] - next[k]).abs() < 1e-13,
                            "{end:?} C2 at {}",
                            i + 1
                        );
                    }
                }
            }
            let n = p.len();
            match end {
                End::Natural => {
                    assert_eq!(p[0][2], 0.0);
                    let h = xs[n] - xs[n - 1];
                    assert!((2.0 * p[n - 1][2] + 6.0 * h * p[n - 1][3]).abs() < 1e-13);
                }
                End::NotAKnot => {
                    assert!((p[0][3] - p[1][3]).abs() < 1e-13);
                    assert!((p[n - 2][3] - p[n - 1][3]).abs() < 1e-13);
                }
            }
        }
    }

    /// A not-a-knot spline reproduces a cubic, a natural one a straight line.
    #[test]
    fn splines_reproduce_what_they_can() {
        let xs = [-1.0, 0.0, 0.5, 2.0, 3.0];
        let cubic = |x: f64| 1.0 - 2.0 * x + 0.5 * x * x - 0.25 * x * x * x;
        let ys: Vec<f64> = xs.iter().map(|&x| cubic(x)).collect();
        let p = pieces(&xs, &ys, End::NotAKnot);
        for x in [-0.7, 0.2, 1.3, 2.9] {
            assert!((value(&p, &xs, x)[0] - cubic(x)).abs() < 1e-13, "at {x}");
        }
        let ys: Vec<f64> = xs.iter().map(|&x| 3.0 * x - 1.0).collect();
        let p = pieces(&xs, &ys, End::Natural);
        for x in [-0.7, 0.2, 1.3, 2.9] {
            assert!(
                (value(&p, &xs, x)[0] - (3.0 * x - 1.0)).abs() < 1e-13,
                "at {x}"
            );
        }
    }
}

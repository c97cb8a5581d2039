//! Central finite differences with Richardson extrapolation, and their error estimates.
//!
//! With `D(h) = (f(x + h) - f(x - h)) / 2h = f' + f''' h^2 / 6 + O(h^4)`, the verifier takes
//! three steps `h, h/2, h/4` and the two Richardson values `R1 = (4 D(h/2) - D(h)) / 3`,
//! `R2 = (4 D(h/4) - D(h/2)) / 3`, both `f' + O(h^4)`. The estimate is `R2`;
//! - its **truncation error** is stated as `|R2 - R1|` (the asymptotic error of `R2` is
//!   `|R2 - R1| / 15`; the full difference leaves room for the next term);
//! - its **rounding error** is `(4 r(h/4) + r(h/2)) / 3` with `r(s) = (e(x+s) + e(x-s)) / |2s|`,
//!   `e` the running rounding bound of the differenced function (see [`crate::tape`]).
//!
//! Steps are chosen per variable from its declared scale (the width of its envelope, or its
//! nominal magnitude): `h = STEP * scale`.

/// The largest step, as a fraction of the variable's scale. Balances the truncation error
/// `(h/scale)^4` against the rounding error `n u / (h/scale)` for `n u` about 1e-14.
pub const STEP: f64 = 4e-3;

/// A derivative estimated by finite differences, with its error estimates.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Estimate {
    /// The extrapolated derivative.
    pub value: f64,
    /// Truncation error estimate.
    pub trunc: f64,
    /// Rounding error bound.
    pub round: f64,
}

/// Values and rounding bounds of the differenced function at one stencil point.
pub struct Sample {
    /// Function values.
    pub values: Vec<f64>,
    /// Their rounding bounds.
    pub errors: Vec<f64>,
}

/// First derivatives of every output of `f` at `s = 0` by central differences in `s`:
/// `f(s)` evaluates the function at the stencil point `s` (a signed step) and returns `None`
/// when the stencil leaves the region where the function is smooth. `step(s)` is the step
/// actually taken for a requested `s` (for a coordinate step, `(x + s) - x` rounded).
pub fn first_derivative(
    h: f64,
    mut f: impl FnMut(f64) -> Option<Sample>,
    step: impl Fn(f64) -> f64,
) -> Option<Vec<Estimate>> {
    let mut d: Vec<Vec<f64>> = Vec::with_capacity(3);
    let mut r: Vec<Vec<f64>> = Vec::with_capacity(3);
    for level in 0..3 {
        let s = h / f64::from(1u32 << level);
        let plus = f(s)?;
        let minus = f(-s)?;
        let width = step(s) - step(-s);
        d.push(
            plus.values
                .iter()
                .zip(&minus.values)
                .map(|(a, b)| (a - b) / width)
                .collect(),
        );
        r.push(
            plus.errors
                .iter()
                .zip(&minus.errors)
                .map(|(a, b)| (a + b) / width.abs())
                .collect(),
        );
    }
    Some(combine(&d, &r))
}

/// The second derivative at `s = 0` from three levels of central second differences
/// `(f(s) - 2 f(0) + f(-s)) / s^2` (also `f'' + O(s^2)`), combined as above; the rounding
/// bound of one level is `(e(s) + 2 e(0) + e(-s)) / s^2`. `f(s)` returns the value and its
/// rounding bound at offset `s`.
pub fn second_derivative(h: f64, mut f: impl FnMut(f64) -> (f64, f64)) -> Estimate {
    let (f0, e0) = f(0.0);
    let mut d = Vec::with_capacity(3);
    let mut r = Vec::with_capacity(3);
    for level in 0..3 {
        let s = h / f64::from(1u32 << level);
        let (fp, ep) = f(s);
        let (fm, em) = f(-s);
        d.push(vec![(fp - 2.0 * f0 + fm) / (s * s)]);
        r.push(vec![(ep + 2.0 * e0 + em) / (s * s)]);
    }
    combine(&d, &r)[0]
}

fn combine(d: &[Vec<f64>], r: &[Vec<f64>]) -> Vec<Estimate> {
    (0..d[0].len())
        .map(|i| {
            let r1 = (4.0 * d[1][i] - d[0][i]) / 3.0;
            let r2 = (4.0 * d[2][i] - d[1][i]) / 3.0;
            Estimate {
                value: r2,
                trunc: (r2 - r1).abs(),
                round: (4.0 * r[2][i] + r[1][i]) / 3.0,
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn richardson_is_fourth_order_and_its_estimate_bounds_the_error() {
        let x0: f64 = 0.7;
        let est = first_derivative(
            0.1,
            |s| {
                Some(Sample {
                    values: vec![(x0 + s).exp()],
                    errors: vec![f64::EPSILON * (x0 + s).exp()],
                })
            },
            |s| s,
        )
        .expect("smooth");
        let err = (est[0].value - x0.exp()).abs();
        assert!(err < 1e-7, "{err}");
        assert!(err <= est[0].trunc + est[0].round, "{err} vs {:?}", est[0]);
        let second = second_derivative(0.1, |s| ((x0 + s).sin(), f64::EPSILON));
        let err2 = (second.value + x0.sin()).abs();
        assert!(err2 <= second.trunc + second.round, "{err2} vs {second:?}");
    }
}

//! Exact derivatives by forward-mode dual numbers over tapes of the model-written nodes.
//!
//! The tapes given here hold the vector field, the outputs or an expression the model file
//! wrote, never a derivative node of the generator, so these references are independent of
//! the symbolic differentiation:
//! - first derivatives with `Dual64` (one seeded variable per evaluation);
//! - second derivatives with `HyperDual64` (one pair of variables per evaluation);
//! - time derivatives of an output along the flow `x' = F(x, u)` with constant `u`
//!   (which are the Lie derivatives `L_F^k h`) with `Dual3` numbers in `t`: the Taylor
//!   coefficients of `x(t)` come from Picard iteration, `x <- x0 + integral F(x)`, each
//!   iteration making one more derivative exact; nested over `Dual64` in an input, they also
//!   give `d y^(k) / d u_j` exactly.

use crate::tape::Tape;
use dynsurf_codegen::Var;
use dynsurf_codegen::eval::Point;
use num_dual::{Dual3, Dual64, DualNum, HyperDual64};

fn seeded<T: DualNum<Primitive = f64> + Copy>(
    at: &Point,
    seed: impl Fn(Var, f64) -> T,
) -> (Vec<T>, Vec<T>, Vec<T>) {
    (
        at.x.iter()
            .enumerate()
            .map(|(i, &v)| seed(Var::State(i), v))
            .collect(),
        at.u.iter()
            .enumerate()
            .map(|(i, &v)| seed(Var::Input(i), v))
            .collect(),
        at.p.iter()
            .enumerate()
            .map(|(i, &v)| seed(Var::Param(i), v))
            .collect(),
    )
}

/// `J[i][j] = d tape_i / d wrt_j`, row-major.
pub fn jacobian(tape: &Tape, at: &Point, wrt: &[Var]) -> Vec<f64> {
    let m = tape.len();
    let n = wrt.len();
    let mut out = vec![0.0; m * n];
    for (j, &w) in wrt.iter().enumerate() {
        let (x, u, p) = seeded(at, |v, val| {
            Dual64::new(val, if v == w { 1.0 } else { 0.0 })
        });
        for (i, y) in tape.eval(&x, &u, &p).iter().enumerate() {
            out[i * n + j] = y.eps;
        }
    }
    out
}

/// `H[i][j] = d2 tape_0 / d wrt_i d wrt_j`, row-major, symmetric.
pub fn hessian(tape: &Tape, at: &Point, wrt: &[Var]) -> Vec<f64> {
    let n = wrt.len();
    let mut out = vec![0.0; n * n];
    for i in 0..n {
        for j in i..n {
            let (x, u, p) = seeded(at, |v, val| {
                HyperDual64::new(
                    val,
                    if v == wrt[i] { 1.0 } else { 0.0 },
                    if v == wrt[j] { 1.0 } else { 0.0 },
                    0.0,
                )
            });
            let y = tape.eval(&x, &u, &p)[0];
            out[i * n + j] = y.eps1eps2;
            out[j * n + i] = y.eps1eps2;
        }
    }
    out
}

/// Time derivatives `y^(0..=order)` of every output of `outputs` along the flow of `field`
/// from `at` (inputs held at `u`), for `order <= 3`, over the number type `D` of the inputs.
fn taylor<D: DualNum<Primitive = f64> + Copy>(
    field: &Tape,
    outputs: &Tape,
    at: &Point,
    u: &[D],
    order: usize,
) -> Vec<Dual3<D>> {
    let lift = |v: f64| Dual3::from_re(D::from(v));
    let x0: Vec<D> = at.x.iter().map(|&v| D::from(v)).collect();
    let ut: Vec<Dual3<D>> = u.iter().map(|&v| Dual3::from_re(v)).collect();
    let p: Vec<Dual3<D>> = at.p.iter().map(|&v| lift(v)).collect();
    let mut xt: Vec<Dual3<D>> = x0.iter().map(|&v| Dual3::from_re(v)).collect();
    for _ in 0..order {
        let fx = field.eval(&xt, &ut, &p);
        xt = x0
            .iter()
            .zip(&fx)
            .map(|(&x, f)| Dual3::new(x, f.re, f.v1, f.v2))
            .collect();
    }
    outputs.eval(&xt, &ut, &p)
}

/// The largest order [`lie_derivatives`] supports (third-order dual numbers).
pub const MAX_LIE_ORDER: usize = 3;

/// `out[i][k] = y_i^(k)` for `k = 0..=order` (`order <= 3`) along the flow with inputs `at.u`.
pub fn lie_derivatives(field: &Tape, outputs: &Tape, at: &Point, order: usize) -> Vec<[f64; 4]> {
    taylor::<f64>(field, outputs, at, &at.u, order.min(MAX_LIE_ORDER))
        .iter()
        .map(|y| [y.re, y.v1, y.v2, y.v3])
        .collect()
}

/// The input-output linearization `y^(r) = f + G u` at `at.x` for outputs of relative
/// degree `r <= 3` (0 for an output with an input term): `f` (at `u = 0`) and `G[i][j] = d y_i^(r) / d u_j` from dual numbers in
/// each input. Returns `f` then `G` row-major.
pub fn io_linearization(field: &Tape, outputs: &Tape, at: &Point, degree: usize) -> Vec<f64> {
    let nu = at.u.len();
    let ny = outputs.len();
    let r = degree.min(MAX_LIE_ORDER);
    let pick = |y: &Dual3<Dual64>| match r {
        0 => y.re,
        1 => y.v1,
        2 => y.v2,
        _ => y.v3,
    };
    let mut f = vec![0.0; ny];
    let mut g = vec![0.0; ny * nu];
    let zero: Vec<Dual64> = vec![Dual64::from(0.0); nu];
    if nu == 0 {
        for (i, y) in taylor(field, outputs, at, &zero, r).iter().enumerate() {
            f[i] = pick(y).re;
        }
    }
    for j in 0..nu {
        let mut u = zero.clone();
        u[j] = Dual64::new(0.0, 1.0);
        for (i, y) in taylor(field, outputs, at, &u, r).iter().enumerate() {
            let d = pick(y);
            f[i] = d.re;
            g[i * nu + j] = d.eps;
        }
    }
    f.extend(g);
    f
}

//! `let [a, b] = solve([[m11, m12], [m21, m22]], [b1, b2]);`: small linear systems written
//! in a model (mass matrices), solved in closed form by Cramer's rule, `x_i = det(M_i) /
//! det(M)` with `M_i` the matrix with column i replaced by `b`, so that every derivative
//! the generator takes is that of the closed form.
//!
//! A closed form is only as good as its determinant: the generator evaluates `det(M)` at
//! the nominal point and at every corner of the envelope of the states and inputs it
//! depends on (parameters nominal), and refuses the model where it vanishes or changes sign
//! there.

use crate::eval::{Point, evaluate};
use crate::expr::{Graph, NodeId, Var};
use crate::model::Symbol;

/// The determinant of a 2x2 or 3x3 matrix.
fn det(g: &mut Graph, m: &[Vec<NodeId>]) -> NodeId {
    fn d2(g: &mut Graph, a: NodeId, b: NodeId, c: NodeId, d: NodeId) -> NodeId {
        let ad = g.mul(a, d);
        let bc = g.mul(b, c);
        g.sub(ad, bc)
    }
    if m.len() == 2 {
        return d2(g, m[0][0], m[0][1], m[1][0], m[1][1]);
    }
    // Expansion along the first row.
    let c0 = d2(g, m[1][1], m[1][2], m[2][1], m[2][2]);
    let c1 = d2(g, m[1][0], m[1][2], m[2][0], m[2][2]);
    let c2 = d2(g, m[1][0], m[1][1], m[2][0], m[2][1]);
    let t0 = g.mul(m[0][0], c0);
    let t1 = g.mul(m[0][1], c1);
    let t2 = g.mul(m[0][2], c2);
    let s = g.sub(t0, t1);
    g.add(s, t2)
}

/// `(det M, x)` with `M x = b`, for `M` 2x2 or 3x3.
pub(crate) fn cramer(g: &mut Graph, m: &[Vec<NodeId>], b: &[NodeId]) -> (NodeId, Vec<NodeId>) {
    let d = det(g, m);
    let x = (0..b.len())
        .map(|i| {
            let mi: Vec<Vec<NodeId>> = m
                .iter()
                .zip(b)
                .map(|(row, &bi)| {
                    let mut row = row.clone();
                    row[i] = bi;
                    row
                })
                .collect();
            let di = det(g, &mi);
            g.div(di, d)
        })
        .collect();
    (d, x)
}

/// The most variables whose envelope corners are all visited (2^12 points); past it, the
/// corners of the first 12 with the others nominal.
const MAX_CORNER_VARS: usize = 12;

/// `None` when `det` keeps the sign it has at the nominal point, nonzero, at every corner of
/// the envelopes of the states and inputs it depends on; else the first point where it does
/// not, described.
pub(crate) fn determinant_problem(
    g: &Graph,
    det: NodeId,
    states: &[Symbol],
    inputs: &[Symbol],
    params: &[Symbol],
) -> Option<String> {
    let nominal = Point {
        x: states.iter().map(|s| s.nominal).collect(),
        u: inputs.iter().map(|s| s.nominal).collect(),
        p: params.iter().map(|s| s.nominal).collect(),
    };
    let at_nominal = evaluate(g, &[det], &nominal)[0];
    if !(at_nominal != 0.0 && at_nominal.is_finite()) {
        return Some(format!("it is {at_nominal} at the nominal point"));
    }
    let corners: Vec<(Var, &Symbol, (f64, f64))> = states
        .iter()
        .enumerate()
        .map(|(i, s)| (Var::State(i), s))
        .chain(inputs.iter().enumerate().map(|(i, s)| (Var::Input(i), s)))
        .filter_map(|(v, s)| s.range.map(|r| (v, s, r)))
        .filter(|(v, ..)| g.depends_on(det, *v))
        .take(MAX_CORNER_VARS)
        .collect();
    for mask in 0u32..(1 << corners.len()) {
        let mut at = nominal.clone();
        let mut described = Vec::new();
        for (k, (v, s, (lo, hi))) in corners.iter().enumerate() {
            let value = if mask & (1 << k) == 0 { *lo } else { *hi };
            match v {
                Var::State(i) => at.x[*i] = value,
                Var::Input(i) => at.u[*i] = value,
                Var::Param(_) => {}
            }
            described.push(format!("{} = {value}", s.name));
        }
        let d = evaluate(g, &[det], &at)[0];
        if !(d.is_finite() && d != 0.0 && d.signum() == at_nominal.signum()) {
            return Some(format!(
                "it is {at_nominal} at the nominal point and {d} at {}",
                described.join(", ")
            ));
        }
    }
    None
}

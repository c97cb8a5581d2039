//! What the graph knows of a node's value for every finite value of the variables: whether
//! it is defined (finite, ignoring overflow) and which signs it can take. The simplifying
//! constructors of [`crate::expr::Graph`] use it to apply a rewrite only where its condition
//! is proven: `x - x = 0` and `0 x = 0` only for a defined `x`, `x / x = 1` and `0 / x = 0`
//! only for a defined `x` that cannot be 0. So `ln(b) - ln(b)` stays (NaN for `b < 0`), and
//! so does `0.0 / 0.0`.
//!
//! Overflow is not modelled: `x * y` of defined operands counts as defined, although it can
//! round to infinity.

use crate::expr::{Func, Func2, Node};

/// Can be negative.
pub(crate) const NEG: u8 = 1;
/// Can be zero.
pub(crate) const ZERO: u8 = 2;
/// Can be positive.
pub(crate) const POS: u8 = 4;
/// Any sign.
const ANY: u8 = NEG | ZERO | POS;

/// The facts of one node.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct Facts {
    /// The signs the value can take (a set of [`NEG`], [`ZERO`], [`POS`]).
    pub sign: u8,
    /// Finite for every finite value of the variables (overflow aside).
    pub defined: bool,
}

impl Facts {
    /// Defined and nonzero: a divisor that is safe.
    pub(crate) fn nonzero(self) -> bool {
        self.defined && self.sign & ZERO == 0
    }
}

fn sign_of(v: f64) -> u8 {
    if v > 0.0 {
        POS
    } else if v < 0.0 {
        NEG
    } else {
        ZERO
    }
}

/// The pairwise combination of two sign sets by `op` on single signs.
fn combine(a: u8, b: u8, op: impl Fn(u8, u8) -> u8) -> u8 {
    let mut out = 0;
    for sa in [NEG, ZERO, POS] {
        for sb in [NEG, ZERO, POS] {
            if a & sa != 0 && b & sb != 0 {
                out |= op(sa, sb);
            }
        }
    }
    out
}

fn add_sign(a: u8, b: u8) -> u8 {
    match (a, b) {
        (ZERO, s) | (s, ZERO) => s,
        (s, t) if s == t => s,
        _ => ANY,
    }
}

fn mul_sign(a: u8, b: u8) -> u8 {
    match (a, b) {
        (ZERO, _) | (_, ZERO) => ZERO,
        (s, t) if s == t => POS,
        _ => NEG,
    }
}

fn negate(s: u8) -> u8 {
    (s & ZERO) | if s & NEG != 0 { POS } else { 0 } | if s & POS != 0 { NEG } else { 0 }
}

/// The facts of `node`, given those of its children.
pub(crate) fn facts(node: &Node, child: impl Fn(usize) -> Facts) -> Facts {
    let mut kids = [Facts {
        sign: ANY,
        defined: true,
    }; 4];
    let mut all = true;
    for (k, c) in node.children().enumerate() {
        kids[k] = child(c.index());
        all &= kids[k].defined;
    }
    let (sign, defined) = match *node {
        Node::Const(bits) => (sign_of(f64::from_bits(bits)), true),
        Node::Var(_) => (ANY, true),
        Node::Add(..) => (combine(kids[0].sign, kids[1].sign, add_sign), all),
        Node::Sub(..) => (combine(kids[0].sign, negate(kids[1].sign), add_sign), all),
        Node::Mul(..) => (combine(kids[0].sign, kids[1].sign, mul_sign), all),
        Node::Div(..) => (
            combine(kids[0].sign, kids[1].sign & !ZERO, mul_sign),
            all && kids[1].sign & ZERO == 0,
        ),
        Node::Neg(_) => (negate(kids[0].sign), all),
        Node::Powi(_, n) => {
            let a = kids[0].sign;
            let sign = if n % 2 == 0 {
                (a & ZERO) | if a & (NEG | POS) != 0 { POS } else { 0 }
            } else {
                a
            };
            (sign, all && (n > 0 || a & ZERO == 0))
        }
        Node::Unary(f, _) => {
            let a = kids[0].sign;
            match f {
                Func::Sqrt => (a & (ZERO | POS), all && a & NEG == 0),
                Func::Exp => (POS, all),
                Func::Ln => (ANY, all && a == POS),
                Func::Sin | Func::Cos | Func::Tan => (ANY, all),
                Func::Tanh => (a, all),
                Func::Abs => ((a & ZERO) | if a & (NEG | POS) != 0 { POS } else { 0 }, all),
                // Defined on [-1, 1] only, which the signs cannot show.
                Func::Asin => (a, false),
                Func::Acos => (ZERO | POS, false),
                Func::Atan | Func::Sinh | Func::Cbrt => (a, all),
                Func::Cosh => (POS, all),
            }
        }
        Node::Binary(f, ..) => match f {
            Func2::Powf => (POS, all && kids[0].sign == POS),
            Func2::Atan2 => (ANY, all),
            Func2::Min | Func2::Max => (kids[0].sign | kids[1].sign, all),
            Func2::Hypot => {
                let nonzero = (kids[0].sign | kids[1].sign) & (NEG | POS) != 0;
                let zero = kids[0].sign & kids[1].sign & ZERO != 0;
                (
                    if nonzero { POS } else { 0 } | if zero { ZERO } else { 0 },
                    all,
                )
            }
        },
        Node::Select(..) => (kids[2].sign | kids[3].sign, all),
    };
    Facts { sign, defined }
}

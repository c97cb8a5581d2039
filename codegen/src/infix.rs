//! Infix text of a lowered expression, shared by the emitters that print text (the C
//! source, and the Rust statements that fit on one line): precedence, parentheses and
//! operators, with the spelling of leaves and functions left to each language.
//!
//! Precedence levels: 0 conditional, 1 additive, 2 multiplicative, 3 unary minus, 4
//! postfix and primary. A left operand needs at least its operator's level, a right
//! operand one more, so `a - (b - c)` keeps its parentheses and `(a - b) - c` loses them.

use crate::Error;
use crate::expr::{Cmp, Func, Func2, Var};
use crate::program::Ex;

/// How a language writes the parts of an expression that are not operators.
pub(crate) trait Spelling {
    /// How a conditional reads.
    const CONDITIONAL: Conditional;

    /// Writes a non-negative finite constant.
    fn constant(&self, v: f64, out: &mut String) -> Result<(), Error>;

    /// What comes between the parameters' struct `p` and a parameter's name (`.`, `->`).
    const FIELD: &'static str;

    /// The name of parameter `i`.
    fn param(&self, i: usize) -> &str;

    /// Writes the name of a one-argument function, up to its `(`.
    fn func(&self, f: Func, out: &mut String);

    /// Writes the name of a two-argument function, up to its `(`.
    fn func2(&self, f: Func2, out: &mut String);
}

/// The two ways a conditional is written.
pub(crate) enum Conditional {
    /// `a < b ? t : e`, every part at least additive (C).
    Ternary,
    /// `if a < b { t } else { e }`, the compared values at least multiplicative (Rust).
    IfElse,
}

/// The precedence level of `e`'s text.
pub(crate) fn level(e: &Ex) -> u8 {
    match e {
        Ex::Select(..) => 0,
        Ex::Add(..) | Ex::Sub(..) => 1,
        Ex::Mul(..) | Ex::Div(..) => 2,
        Ex::Neg(_) => 3,
        Ex::Const(v) if v.is_sign_negative() => 3,
        Ex::Const(_) | Ex::Var(_) | Ex::Tmp(_) | Ex::Call(..) | Ex::Call2(..) => 4,
    }
}

/// Writes `e`, in parentheses if its level is below `min`.
pub(crate) fn write_at_least<S: Spelling>(
    sp: &S,
    e: &Ex,
    min: u8,
    out: &mut String,
) -> Result<(), Error> {
    if level(e) < min {
        out.push('(');
        write(sp, e, out)?;
        out.push(')');
        Ok(())
    } else {
        write(sp, e, out)
    }
}

/// Writes `tN`.
pub(crate) fn write_tmp(t: usize, out: &mut String) {
    use std::fmt::Write;
    let _ = write!(out, "t{t}");
}

/// Writes `e`.
pub(crate) fn write<S: Spelling>(sp: &S, e: &Ex, out: &mut String) -> Result<(), Error> {
    let binary = |a: &Ex, b: &Ex, op: &str, lvl: u8, out: &mut String| {
        write_at_least(sp, a, lvl, out)?;
        out.push_str(op);
        write_at_least(sp, b, lvl + 1, out)
    };
    match e {
        Ex::Const(v) => {
            if v.is_sign_negative() {
                out.push('-');
            }
            sp.constant(v.abs(), out)
        }
        Ex::Var(v) => {
            use std::fmt::Write;
            let _ = match v {
                Var::State(i) => write!(out, "x[{i}]"),
                Var::Input(i) => write!(out, "u[{i}]"),
                Var::Param(i) => write!(out, "p{}{}", S::FIELD, sp.param(*i)),
            };
            Ok(())
        }
        Ex::Tmp(t) => {
            write_tmp(*t, out);
            Ok(())
        }
        Ex::Add(a, b) => binary(a, b, " + ", 1, out),
        Ex::Sub(a, b) => binary(a, b, " - ", 1, out),
        Ex::Mul(a, b) => binary(a, b, " * ", 2, out),
        Ex::Div(a, b) => binary(a, b, " / ", 2, out),
        Ex::Neg(a) => {
            out.push('-');
            write_at_least(sp, a, 4, out)
        }
        Ex::Call(f, a) => {
            sp.func(*f, out);
            out.push('(');
            write(sp, a, out)?;
            out.push(')');
            Ok(())
        }
        Ex::Call2(f, a, b) => {
            sp.func2(*f, out);
            out.push('(');
            write(sp, a, out)?;
            out.push_str(", ");
            write(sp, b, out)?;
            out.push(')');
            Ok(())
        }
        Ex::Select(c, parts) => {
            let [a, b, t, e] = &**parts;
            let op = match c {
                Cmp::Lt => " < ",
                Cmp::Le => " <= ",
                Cmp::Gt => " > ",
                Cmp::Ge => " >= ",
            };
            match S::CONDITIONAL {
                Conditional::Ternary => {
                    write_at_least(sp, a, 1, out)?;
                    out.push_str(op);
                    write_at_least(sp, b, 1, out)?;
                    out.push_str(" ? ");
                    write_at_least(sp, t, 1, out)?;
                    out.push_str(" : ");
                    write_at_least(sp, e, 1, out)
                }
                Conditional::IfElse => {
                    out.push_str("if ");
                    write_at_least(sp, a, 2, out)?;
                    out.push_str(op);
                    write_at_least(sp, b, 2, out)?;
                    out.push_str(" { ");
                    write(sp, t, out)?;
                    out.push_str(" } else { ");
                    write(sp, e, out)?;
                    out.push_str(" }");
                    Ok(())
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Plain spellings: parameters `p.k<i>`, functions by their Rust method names.
    struct Plain;

    impl Spelling for Plain {
        const CONDITIONAL: Conditional = Conditional::Ternary;
        const FIELD: &'static str = ".";

        fn constant(&self, v: f64, out: &mut String) -> Result<(), Error> {
            out.push_str(&format!("{v:?}"));
            Ok(())
        }

        fn param(&self, _: usize) -> &str {
            "k"
        }

        fn func(&self, _: Func, out: &mut String) {
            out.push('f');
        }

        fn func2(&self, _: Func2, out: &mut String) {
            out.push('g');
        }
    }

    fn text(e: &Ex) -> String {
        let mut out = String::new();
        write(&Plain, e, &mut out).map(|()| out).unwrap_or_default()
    }

    fn b(e: Ex) -> Box<Ex> {
        Box::new(e)
    }

    #[test]
    fn parentheses_go_exactly_where_precedence_and_association_need_them() {
        let (x, y, z) = (
            || Ex::Var(Var::State(0)),
            || Ex::Var(Var::Input(1)),
            || Ex::Var(Var::Param(0)),
        );
        let cases = [
            (
                Ex::Sub(b(Ex::Sub(b(x()), b(y()))), b(z())),
                "x[0] - u[1] - p.k",
            ),
            (
                Ex::Sub(b(x()), b(Ex::Sub(b(y()), b(z())))),
                "x[0] - (u[1] - p.k)",
            ),
            (
                Ex::Mul(b(Ex::Add(b(x()), b(y()))), b(z())),
                "(x[0] + u[1]) * p.k",
            ),
            (
                Ex::Div(b(x()), b(Ex::Mul(b(y()), b(z())))),
                "x[0] / (u[1] * p.k)",
            ),
            (Ex::Mul(b(x()), b(Ex::Const(-2.0))), "x[0] * -2.0"),
            (Ex::Neg(b(Ex::Mul(b(x()), b(y())))), "-(x[0] * u[1])"),
            (Ex::Neg(b(Ex::Const(-0.5))), "-(-0.5)"),
            (
                Ex::Call(Func::Exp, b(Ex::Add(b(x()), b(Ex::Tmp(7))))),
                "f(x[0] + t7)",
            ),
            (
                Ex::Call2(Func2::Powf, b(x()), b(Ex::Neg(b(y())))),
                "g(x[0], -u[1])",
            ),
            (
                Ex::Add(
                    b(Ex::Select(
                        Cmp::Lt,
                        Box::new([x(), y(), z(), Ex::Const(1.0)]),
                    )),
                    b(x()),
                ),
                "(x[0] < u[1] ? p.k : 1.0) + x[0]",
            ),
        ];
        for (e, expected) in cases {
            assert_eq!(text(&e), expected);
        }
    }
}

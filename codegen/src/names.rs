//! The identifiers the emitters print, which a model's names may not be, in either output.
//!
//! A model's names reach the emitted code in three places: the functions to generate (Rust
//! items `pub fn <name>`, C functions `<model>_<name>` and macros `<MODEL>_<NAME>_<BLOCK>_LEN`),
//! the parameters (fields of `Params` and of `<model>_params`, read as `p.<name>` and
//! `p-><name>`), and the model's name (the prefix of every C identifier). States, inputs and
//! outputs appear only inside strings. Every check here runs when the model is read, for
//! both outputs, so a name either works in Rust and C alike or is an error at its position.

use crate::error::{Diag, Pos};
use crate::model::{FunctionKind, FunctionSpec};

/// The items of the emitted Rust file at module level, and the arguments of the closures of
/// its function table (`eval: |x, u, p, out| ...`, which call every function by its name).
pub const RUST_ITEMS: [&str; 32] = [
    "MODEL_NAME",
    "NX",
    "NU",
    "NY",
    "NP",
    "STATE_NAMES",
    "STATE_UNITS",
    "STATE_DOCS",
    "INPUT_NAMES",
    "INPUT_UNITS",
    "INPUT_DOCS",
    "OUTPUT_NAMES",
    "OUTPUT_UNITS",
    "OUTPUT_DOCS",
    "PARAM_NAMES",
    "PARAM_UNITS",
    "PARAM_DOCS",
    "X_NOMINAL",
    "U_NOMINAL",
    "X_MIN",
    "X_MAX",
    "U_MIN",
    "U_MAX",
    "Params",
    "math",
    "BlockInfo",
    "FunctionInfo",
    "FUNCTIONS",
    "x",
    "u",
    "p",
    "out",
];

/// Words syn reads as identifiers that Rust 2024 reserves (the emitted code is edition 2024).
const RUST_KEYWORDS: [&str; 1] = ["gen"];

/// The C functions and tables the C output defines besides the generated functions, as the
/// part after `<model>_`.
pub const C_ITEMS: [&str; 20] = [
    "params",
    "params_default",
    "state_names",
    "state_units",
    "state_docs",
    "input_names",
    "input_units",
    "input_docs",
    "output_names",
    "output_units",
    "output_docs",
    "param_names",
    "param_units",
    "param_docs",
    "x_nominal",
    "u_nominal",
    "x_min",
    "x_max",
    "u_min",
    "u_max",
];

/// C keywords (C99, and those of C11 and C23 a C++ or newer C compiler would also reject) and
/// the object-like macros of `<math.h>`, which no struct field may be named.
pub const C_RESERVED: [&str; 66] = [
    "auto",
    "break",
    "case",
    "char",
    "const",
    "continue",
    "default",
    "do",
    "double",
    "else",
    "enum",
    "extern",
    "float",
    "for",
    "goto",
    "if",
    "inline",
    "int",
    "long",
    "register",
    "restrict",
    "return",
    "short",
    "signed",
    "sizeof",
    "static",
    "struct",
    "switch",
    "typedef",
    "union",
    "unsigned",
    "void",
    "volatile",
    "while",
    "asm",
    "bool",
    "true",
    "false",
    "alignas",
    "alignof",
    "constexpr",
    "nullptr",
    "static_assert",
    "thread_local",
    "typeof",
    "typeof_unqual",
    "HUGE_VAL",
    "HUGE_VALF",
    "HUGE_VALL",
    "INFINITY",
    "NAN",
    "FP_INFINITE",
    "FP_NAN",
    "FP_NORMAL",
    "FP_SUBNORMAL",
    "FP_ZERO",
    "FP_FAST_FMA",
    "FP_FAST_FMAF",
    "FP_FAST_FMAL",
    "FP_ILOGB0",
    "FP_ILOGBNAN",
    "MATH_ERRNO",
    "MATH_ERREXCEPT",
    "math_errhandling",
    "isnan",
    "isinf",
];

/// A name both outputs can print: ASCII letters, digits and `_`, not a raw identifier
/// (`r#type`), and not reserved to the C implementation (`__x`, `_X`).
fn check_spelling(name: &str, at: Pos, what: &str) -> Result<(), Diag> {
    if name.starts_with("r#") {
        return Err(raw(name, at, what));
    }
    let ascii = name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_');
    if !ascii {
        return Err(Diag::at(
            at,
            format!("the {what} `{name}` is not an ASCII identifier, which the C output needs"),
        ));
    }
    if name.starts_with("__")
        || name.starts_with("_") && name[1..].starts_with(|c: char| c.is_ascii_uppercase())
    {
        return Err(Diag::at(
            at,
            format!(
                "the {what} `{name}` is reserved to the C implementation (`__` or `_` and a capital)"
            ),
        ));
    }
    if RUST_KEYWORDS.contains(&name) {
        return Err(Diag::at(
            at,
            format!("the {what} `{name}` is a keyword of Rust 2024"),
        ));
    }
    Ok(())
}

/// Any declared name: a raw identifier (`r#type`) is refused even where the name is only
/// printed inside strings (states, inputs, outputs, intermediates).
pub(crate) fn check_declared(name: &str, at: Pos) -> Result<(), Diag> {
    if name.starts_with("r#") {
        return Err(raw(name, at, "name"));
    }
    Ok(())
}

fn raw(name: &str, at: Pos, what: &str) -> Diag {
    Diag::at(
        at,
        format!("the {what} `{name}` is a raw identifier, which the generated code cannot use"),
    )
}

/// The model's name, the prefix of every C identifier.
pub(crate) fn check_model_name(name: &str, at: Pos) -> Result<(), Diag> {
    check_spelling(name, at, "model name")
}

/// A parameter: a field of `Params` and of the C struct, printed after `p.` and `p->`.
pub(crate) fn check_param(name: &str, at: Pos, model: &str) -> Result<(), Diag> {
    check_spelling(name, at, "parameter name")?;
    if C_RESERVED.contains(&name) {
        return Err(Diag::at(
            at,
            format!("the parameter name `{name}` is a C keyword or a macro of <math.h>"),
        ));
    }
    let prefix = format!("{}_", model.to_uppercase());
    if name.starts_with(&prefix) {
        return Err(Diag::at(
            at,
            format!(
                "the parameter name `{name}` starts with `{prefix}`, the prefix of the C output's macros"
            ),
        ));
    }
    Ok(())
}

/// The names of the functions to generate, their companions (`<name>_transform`,
/// `<name>_sparse`) included: none is an item either emitter defines, and no two are equal
/// ignoring case (the C output's macros are upper case).
pub(crate) fn check_functions(model: &str, functions: &[FunctionSpec]) -> Result<(), Diag> {
    // (name, the function it belongs to, what companion of it this is)
    let mut emitted: Vec<(String, &FunctionSpec, Option<&str>)> = Vec::new();
    for f in functions {
        emitted.push((f.name.clone(), f, None));
        match f.kind {
            FunctionKind::IoLinearization { .. } => {
                emitted.push((format!("{}_transform", f.name), f, Some("the transform")));
            }
            FunctionKind::Jacobian { .. } | FunctionKind::Hessian { .. } => {
                emitted.push((
                    crate::sparse::sparse_name(&f.name),
                    f,
                    Some("the sparse form"),
                ));
            }
            _ => {}
        }
    }
    for (k, (name, f, companion)) in emitted.iter().enumerate() {
        check_spelling(name, f.span, "function name")?;
        let what = if let Some(which) = companion {
            format!("`{name}`, {which} of `{}`,", f.name)
        } else {
            format!("the name `{name}`")
        };
        let taken = if RUST_ITEMS.contains(&name.as_str()) {
            Some(format!("{what} is taken by an item the generator emits"))
        } else if C_ITEMS.contains(&name.as_str()) {
            Some(format!(
                "{what} is taken by an item the generator emits (`{model}_{name}` in C)"
            ))
        } else {
            emitted[..k]
                .iter()
                .find(|(other, ..)| other.eq_ignore_ascii_case(name))
                .map(|(other, g, other_companion)| {
                    let by = if let Some(which) = other_companion {
                        format!("`{other}`, {which} of `{}` (line {})", g.name, g.span.line)
                    } else {
                        format!("the function `{other}` (line {})", g.span.line)
                    };
                    if other == name {
                        format!("{what} is taken by {by}")
                    } else {
                        format!(
                            "{what} differs from {by} only in case, which the C output's upper-case macros cannot tell apart"
                        )
                    }
                })
        };
        if let Some(message) = taken {
            return Err(Diag::at(f.span, message));
        }
    }
    // The pattern constants of a Jacobian or Hessian (`JAC_ROWS` in Rust, `M_JAC_ROWS` in
    // C): upper case, so only a function spelled in capitals can take one.
    for f in functions {
        if !matches!(
            f.kind,
            FunctionKind::Jacobian { .. } | FunctionKind::Hessian { .. }
        ) {
            continue;
        }
        for table in PATTERN_TABLES {
            let constant = format!("{}_{table}", f.name.to_uppercase());
            let by = emitted
                .iter()
                .find(|(other, ..)| *other == constant)
                .map(|(_, g, _)| format!("the function `{constant}` (line {})", g.span.line))
                .or_else(|| {
                    RUST_ITEMS
                        .contains(&constant.as_str())
                        .then(|| "an item the generator emits".to_string())
                });
            if let Some(by) = by {
                return Err(Diag::at(
                    f.span,
                    format!(
                        "`{constant}`, a pattern constant of `{}`, is taken by {by}",
                        f.name
                    ),
                ));
            }
        }
    }
    Ok(())
}

/// The suffixes of the pattern constants of a Jacobian or Hessian `name`: `<NAME>_NNZ` and
/// the tables `<NAME>_COLPTR`, `_ROWIND`, `_ROWS`, `_COLS` (in C after `<MODEL>_`).
pub const PATTERN_TABLES: [&str; 5] = ["NNZ", "COLPTR", "ROWIND", "ROWS", "COLS"];

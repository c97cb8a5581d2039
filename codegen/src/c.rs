//! The C emitter: a C99 header and source pair printing the same [`Program`](crate::Program)s as the Rust
//! emitter, so the bodies and operation counts are the same.
//!
//! Conventions of the emitted code:
//! - every function is `void <model>_<name>(const double *x, [const double *u,] const
//!   <model>_params *p, double *<block>...)`: inputs through `const` pointers, one
//!   caller-owned output array per block, matrices row-major (`G[i * cols + j]`); the
//!   outputs must not overlap the inputs or each other, and the definitions declare them
//!   `restrict` (the header's declarations do not, so that C++ can include it);
//! - an output block with eight or more zero entries is cleared by a `for` loop first, then
//!   its other entries are stored (gcc stores each `= 0.0;` statement on its own);
//! - no allocation, no global state (the name and nominal tables are `const` data), no
//!   dependency beyond `<math.h>`: link with `-lm`;
//! - a `sin_cos` pair of the program is a `sin` and a `cos` call (plain C99 has no `sincos`);
//!   a piecewise node is a `? :` expression;
//! - constants are printed with the shortest representation that reads back to the same
//!   value (Rust's `{:?}`, which is valid C for finite values), `f`-suffixed in single
//!   precision, so the code is exact and byte-for-byte deterministic;
//! - the parameters are a struct with its nominal values as an initializer macro
//!   (`<MODEL>_PARAMS_DEFAULT`) and a function (`<model>_params_default()`).
//!
//! In single precision ([`CFloat::F32`]) the API is the same with `float` for `double` and
//! the `f`-suffixed math functions (`sinf`, `expf`, ...).

use crate::compile::Compiled;
use crate::derive::Block;
use crate::expr::{Func, Func2, Var};
use crate::infix::{self, Conditional, Spelling};
use crate::math;
use crate::model::{ModelSpec, Symbol};
use crate::program::{Ex, OpCount, Stmt};
use crate::sparse::{Sparsity, Triangle, companion, sparse_name};
use crate::{Error, GeneratedFunction};
use std::fmt::Write as _;

/// The floating-point type of the emitted C.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum CFloat {
    /// `double`, with `sin`, `exp`, ... (the same arithmetic as the Rust output).
    #[default]
    F64,
    /// `float`, with `sinf`, `expf`, ... and `f`-suffixed literals.
    F32,
}

impl CFloat {
    fn ty(self) -> &'static str {
        match self {
            CFloat::F64 => "double",
            CFloat::F32 => "float",
        }
    }
}

/// Options of the C output.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct COptions {
    /// `double` or `float`.
    pub float: CFloat,
    /// The file name the source includes (`#include "<header_name>"`); `<model>.h` when
    /// `None`.
    pub header_name: Option<String>,
    /// Limits of the generation.
    pub limits: crate::Options,
}

/// The result of generating the C code of one model.
#[derive(Debug)]
pub struct GeneratedC {
    /// The header: types, metadata macros and the declarations, with the layouts documented.
    pub header: String,
    /// The source: the function bodies and the `const` tables.
    pub source: String,
    /// The file name the source includes for its header.
    pub header_name: String,
    /// The resolved model; its graph holds every derived node.
    pub model: ModelSpec,
    /// The derived functions, in emission order.
    pub functions: Vec<GeneratedFunction>,
    /// Operation count of each function, in the same order (the same as the Rust output).
    pub operations: Vec<OpCount>,
}

/// Text safe inside a `/* */` comment, continued lines starting with ` * `.
fn comment(text: &str) -> String {
    text.replace("*/", "* /").replace('\n', "\n * ")
}

/// A C string literal: printable ASCII as is, everything else as octal escapes of its UTF-8
/// bytes (octal escapes end after three digits, so no following character is swallowed).
fn string_literal(text: &str) -> String {
    let mut out = String::from("\"");
    for b in text.bytes() {
        match b {
            b'"' => out.push_str("\\\""),
            b'\\' => out.push_str("\\\\"),
            b'?' => out.push_str("\\?"), // no trigraphs
            0x20..=0x7e => out.push(b as char),
            _ => {
                let _ = write!(out, "\\{b:03o}");
            }
        }
    }
    out.push('"');
    out
}

struct Printer<'a> {
    spec: &'a ModelSpec,
    float: CFloat,
}

impl Printer<'_> {
    /// A non-negative finite constant as a C literal that reads back to the same value.
    fn literal(&self, v: f64) -> Result<String, Error> {
        match self.float {
            CFloat::F64 if v.is_finite() => Ok(format!("{v:?}")),
            CFloat::F32 if (v as f32).is_finite() => Ok(format!("{:?}f", v as f32)),
            _ => Err(Error::Unsupported(format!(
                "the constant {v:?} has no finite {} value",
                self.float.ty()
            ))),
        }
    }

    /// A constant, with `INFINITY` for the open ends of ranges.
    fn value(&self, v: f64) -> Result<String, Error> {
        if v == f64::INFINITY {
            return Ok("INFINITY".into());
        }
        if v == f64::NEG_INFINITY {
            return Ok("-INFINITY".into());
        }
        let lit = self.literal(v.abs())?;
        Ok(if v.is_sign_negative() {
            format!("-{lit}")
        } else {
            lit
        })
    }

    fn math(&self, name: &str) -> String {
        match self.float {
            CFloat::F64 => name.to_string(),
            CFloat::F32 => format!("{name}f"),
        }
    }

    /// The text of `e`.
    fn code(&self, e: &Ex) -> Result<String, Error> {
        let mut out = String::new();
        infix::write(self, e, &mut out)?;
        Ok(out)
    }

    /// The declaration of a function, without the final `;` or body. In a definition
    /// (`restrict`) the output pointers are `restrict`: the compiler may then keep what it
    /// read of `x`, `u` and `p` across the stores to the outputs (the header's declarations
    /// leave the qualifier out, which C allows and C++, which has no `restrict`, needs).
    fn signature(&self, f: &GeneratedFunction, restrict: bool) -> String {
        let ty = self.float.ty();
        let model = &self.spec.name;
        let mut args = vec![format!("const {ty} *x")];
        if f.uses_input {
            args.push(format!("const {ty} *u"));
        }
        args.push(format!("const {model}_params *p"));
        let out = if restrict { "*restrict " } else { "*" };
        for b in &f.blocks {
            args.push(format!("{ty} {out}{}", b.name));
        }
        format!("void {model}_{}({})", f.name, args.join(", "))
    }

    fn block_doc(b: &Block) -> String {
        let n = b.nodes.len();
        match b.shape.as_slice() {
            [r, c] => format!(
                "{}[{n}], row-major {r} x {c} (`{}[i][j]` is `{}[i * {c} + j]`): {}.",
                b.name,
                b.name,
                b.name,
                comment(&b.layout)
            ),
            [_] => format!("{}[{n}]: {}.", b.name, comment(&b.layout)),
            _ => format!("{}[1]: {}.", b.name, comment(&b.layout)),
        }
    }

    fn declaration(&self, l: &Compiled, out: &mut String) {
        let f = l.function;
        let upper = format!("{}_{}", self.spec.name, f.name).to_uppercase();
        out.push_str("/*\n");
        let _ = writeln!(out, " * {}_{}", self.spec.name, f.name);
        for d in &f.doc {
            let _ = writeln!(out, " * {}", comment(d));
        }
        out.push_str(" *\n * Writes:\n");
        for b in &f.blocks {
            let _ = writeln!(out, " * - {}", Self::block_doc(b));
        }
        let _ = writeln!(
            out,
            " *\n * {} operations ({}).\n */",
            l.program.ops.total(),
            l.program.ops
        );
        for b in &f.blocks {
            let _ = writeln!(
                out,
                "#define {upper}_{}_LEN {}",
                b.name.to_uppercase(),
                b.nodes.len()
            );
        }
        let _ = writeln!(out, "{};\n", self.signature(f, false));
    }

    fn definition(&self, l: &Compiled, out: &mut String) -> Result<(), Error> {
        let f = l.function;
        let ty = self.float.ty();
        let _ = writeln!(out, "{}\n{{", self.signature(f, true));
        let (mut reads_x, mut reads_u, mut reads_p) = (false, false, false);
        let mut mark = |e: &Ex| {
            visit_vars(e, &mut |v| match v {
                Var::State(_) => reads_x = true,
                Var::Input(_) => reads_u = true,
                Var::Param(_) => reads_p = true,
            })
        };
        for s in &l.program.stmts {
            match s {
                Stmt::Let(_, e) | Stmt::SinCos(_, _, e) => mark(e),
            }
        }
        l.program.outputs.iter().for_each(&mut mark);
        for (name, used, present) in [
            ("x", reads_x, true),
            ("u", reads_u, f.uses_input),
            ("p", reads_p, true),
        ] {
            if present && !used {
                let _ = writeln!(out, "    (void){name};");
            }
        }
        for s in &l.program.stmts {
            match s {
                Stmt::Let(t, e) => {
                    let _ = writeln!(out, "    const {ty} t{t} = {};", self.code(e)?);
                }
                Stmt::SinCos(ts, tc, e) => {
                    let arg = self.code(e)?;
                    let (sin, cos) = (self.math("sin"), self.math("cos"));
                    let _ = writeln!(out, "    const {ty} t{ts} = {sin}({arg});");
                    let _ = writeln!(out, "    const {ty} t{tc} = {cos}({arg});");
                }
            }
        }
        let mut outputs = l.program.outputs.iter();
        for b in &f.blocks {
            let values: Vec<&Ex> = outputs.by_ref().take(b.nodes.len()).collect();
            let zeros = values.iter().filter(|e| is_zero(e)).count();
            let cleared = zeros >= ZEROS_CLEARED;
            if cleared {
                let _ = writeln!(
                    out,
                    "    for (int k = 0; k < {}; ++k) {{\n        {}[k] = {};\n    }}",
                    values.len(),
                    b.name,
                    self.literal(0.0)?
                );
            }
            for (k, e) in values.iter().enumerate() {
                if !(cleared && is_zero(e)) {
                    let _ = writeln!(out, "    {}[{k}] = {};", b.name, self.code(e)?);
                }
            }
        }
        out.push_str("}\n\n");
        Ok(())
    }
}

impl Printer<'_> {
    /// A Jacobian or Hessian with its pattern and its sparse companion: in the header the
    /// pattern's declarations and the companion's after the dense function's; in the source
    /// the dense function (as any: a block of [`ZEROS_CLEARED`] or more zeros is cleared by
    /// one loop, then its other entries are stored), the pattern's tables and the companion.
    fn sparse_pair(
        &self,
        l: &Compiled,
        s: &Sparsity,
        h: &mut String,
        c: &mut String,
    ) -> Result<(), Error> {
        let f = l.function;
        let model = &self.spec.name;
        let name = format!("{model}_{}", f.name);
        let upper = name.to_uppercase();
        let block = &f.blocks[0].name;
        let sparse = format!("{model}_{}", sparse_name(&f.name));
        let nnz = s.nnz();
        let which = match s.triangle {
            Triangle::Full => "",
            Triangle::Upper => {
                ",\n * its upper triangle (row <= col; the lower triangle is its mirror)"
            }
        };
        let _ = writeln!(
            h,
            "/*\n * The pattern of {name}: {nnz} structural nonzeros of {block} ({} x {}, {} entries){which},\n \
             * in the order {sparse} writes their values.\n \
             * Compressed column (CasADi's convention): the nonzeros of column j are the values\n \
             * {upper}_COLPTR[j] to {upper}_COLPTR[j + 1] - 1, in the rows {upper}_ROWIND lists there,\n \
             * increasing. Coordinates: value k is {block}[{upper}_ROWS[k] * {} + {upper}_COLS[k]].\n */",
            s.rows,
            s.cols,
            s.rows * s.cols,
            s.cols
        );
        let _ = writeln!(h, "#define {upper}_NNZ {nnz}");
        let tables = [
            ("COLPTR", format!("{}", s.cols + 1), &s.colptr),
            ("ROWIND", format!("{upper}_NNZ"), &s.rowind),
            ("ROWS", format!("{upper}_NNZ"), &s.row),
            ("COLS", format!("{upper}_NNZ"), &s.col),
        ];
        for (what, len, values) in &tables {
            if !values.is_empty() {
                let _ = writeln!(h, "extern const int {upper}_{what}[{len}];");
            }
        }
        h.push('\n');
        let (function, program) = companion(f, s, &l.program);
        let sparse_l = Compiled {
            function: &function,
            program,
        };
        self.declaration(&sparse_l, h);
        self.definition(l, c)?;
        for (what, len, values) in &tables {
            if values.is_empty() {
                // ISO C has no arrays of size zero: an all-zero matrix has no table but
                // its column pointers.
                continue;
            }
            let _ = write!(c, "const int {upper}_{what}[{len}] = {{");
            for (k, v) in values.iter().enumerate() {
                let sep = if k == 0 {
                    "\n    "
                } else if k % 16 == 0 {
                    ",\n    "
                } else {
                    ", "
                };
                let _ = write!(c, "{sep}{v}");
            }
            c.push_str("\n};\n");
        }
        c.push('\n');
        self.definition(&sparse_l, c)
    }
}

impl Spelling for Printer<'_> {
    const CONDITIONAL: Conditional = Conditional::Ternary;
    const FIELD: &'static str = "->";

    fn constant(&self, v: f64, out: &mut String) -> Result<(), Error> {
        out.push_str(&self.literal(v)?);
        Ok(())
    }

    fn param(&self, i: usize) -> &str {
        &self.spec.params[i].name
    }

    fn func(&self, f: Func, out: &mut String) {
        out.push_str(&self.math(math::unary(f).libm));
    }

    fn func2(&self, f: Func2, out: &mut String) {
        out.push_str(&self.math(math::binary(f).libm));
    }
}

/// The fewest zero entries of an output block for which the block is cleared by a loop
/// first and only its other entries are stored: gcc writes every `J[k] = 0.0;` as its own
/// 8-byte store of 12 bytes of code, and a run of them in a loop as a `rep stos` with its
/// start-up cost, where rustc merges the zeros of the same array into wide stores. On the
/// dense Jacobian of the 64-pendulum chain (12 288 zeros of 16 640 entries, `cc -O2`) the
/// C took 1.53x the time of the Rust with a store each, 1.18x with a loop for each run of
/// eight or more zeros, and 1.01x cleared first (the Hessian 1.41x, 1.46x, 0.96x).
const ZEROS_CLEARED: usize = 8;

/// `+0.0` exactly (a `-0.0` keeps its own store, so the values stay bit for bit).
fn is_zero(e: &Ex) -> bool {
    matches!(e, Ex::Const(v) if v.to_bits() == 0)
}

fn visit_vars(e: &Ex, f: &mut impl FnMut(Var)) {
    match e {
        Ex::Const(_) | Ex::Tmp(_) => {}
        Ex::Var(v) => f(*v),
        Ex::Add(a, b) | Ex::Sub(a, b) | Ex::Mul(a, b) | Ex::Div(a, b) | Ex::Call2(_, a, b) => {
            visit_vars(a, f);
            visit_vars(b, f);
        }
        Ex::Neg(a) | Ex::Call(_, a) => visit_vars(a, f),
        Ex::Select(_, parts) => parts.iter().for_each(|p| visit_vars(p, f)),
    }
}

/// The `const` tables of one kind of symbol: names, units, doc lines.
fn symbol_tables(
    model: &str,
    kind: &str,
    len: &str,
    names: &[(&str, &str, &str)],
    header: &mut String,
    source: &mut String,
) {
    if names.is_empty() {
        // ISO C has no arrays of size zero.
        return;
    }
    for (what, pick) in [("names", 0), ("units", 1), ("docs", 2)] {
        let decl = format!("const char *const {model}_{kind}_{what}[{len}]");
        let _ = writeln!(header, "extern {decl};");
        let items: Vec<String> = names
            .iter()
            .map(|n| string_literal([n.0, n.1, n.2][pick]))
            .collect();
        let _ = writeln!(source, "{decl} = {{{}}};", items.join(", "));
    }
}

/// The header and the source of a model.
pub fn emit(
    spec: &ModelSpec,
    functions: &[Compiled],
    options: &COptions,
) -> Result<(String, String, String), Error> {
    let model = spec.name.as_str();
    // Every name was checked for both outputs when the model was read (see `names`).
    let p = Printer {
        spec,
        float: options.float,
    };
    let ty = options.float.ty();
    let upper = model.to_uppercase();
    let header_name = options
        .header_name
        .clone()
        .unwrap_or_else(|| format!("{model}.h"));

    let mut banner = String::new();
    let _ = writeln!(
        banner,
        "/*\n * Generated by dynsurf-codegen from the model `{model}`. Do not edit: edit the model.\n *"
    );
    let _ = writeln!(banner, " * {}\n *", comment(&spec.doc));
    let _ = writeln!(
        banner,
        " * C99, `{ty}` throughout. No allocation and no global state: every function reads\n \
         * `const {ty} *` inputs and a parameter struct and writes caller-owned output arrays\n \
         * (matrices row-major), which must not overlap the inputs or each other (the\n \
         * definitions declare them `restrict`). Link with -lm.\n *"
    );
    let _ = writeln!(
        banner,
        " * Operation counts after common-subexpression elimination (the same program as the\n \
         * Rust output; a sin/cos pair counts as one call there and is two calls here):"
    );
    for l in functions {
        let _ = writeln!(
            banner,
            " *   {:<24} {:>5}  ({})",
            l.function.name,
            l.program.ops.total(),
            l.program.ops
        );
    }
    banner.push_str(" */\n\n");

    let mut h = banner.clone();
    let _ = writeln!(h, "#ifndef {upper}_H\n#define {upper}_H\n");
    h.push_str("#ifdef __cplusplus\nextern \"C\" {\n#endif\n\n");
    let counts = [
        ("NX", "states", spec.states.len()),
        ("NU", "inputs", spec.inputs.len()),
        ("NY", "outputs", spec.outputs.len()),
        ("NP", "parameters", spec.params.len()),
    ];
    for (n, what, v) in counts {
        let _ = writeln!(h, "/* Number of {what}. */\n#define {upper}_{n} {v}");
    }
    let list = |h: &mut String, what: &str, syms: &[Symbol]| {
        let _ = writeln!(h, "/*\n * The {what}, in order:");
        for (i, s) in syms.iter().enumerate() {
            let range = match s.range {
                Some((a, b)) => format!(", in {a:?}..{b:?}"),
                None => String::new(),
            };
            let _ = writeln!(
                h,
                " *   {i:>2}  {} [{}]: {}{range}",
                s.name,
                comment(&s.unit),
                comment(&s.doc)
            );
        }
        h.push_str(" */\n");
    };
    h.push('\n');
    list(&mut h, "states x", &spec.states);
    list(&mut h, "inputs u", &spec.inputs);
    let _ = writeln!(h, "/*\n * The outputs y, in order:");
    for (i, o) in spec.outputs.iter().enumerate() {
        let _ = writeln!(
            h,
            " *   {i:>2}  {} [{}]: {}",
            o.name,
            comment(&o.unit),
            comment(&o.doc)
        );
    }
    h.push_str(" */\n\n");

    // The parameters.
    let _ = writeln!(
        h,
        "/* Model parameters; the nominal values are {upper}_PARAMS_DEFAULT. */"
    );
    let _ = writeln!(h, "typedef struct {model}_params {{");
    for s in &spec.params {
        let _ = writeln!(
            h,
            "    {ty} {}; /* {} [{}] */",
            s.name,
            comment(&s.doc),
            comment(&s.unit)
        );
    }
    let mut nominal = spec
        .params
        .iter()
        .map(|s| p.value(s.nominal))
        .collect::<Result<Vec<_>, _>>()?;
    if spec.params.is_empty() {
        // ISO C has no empty structs.
        h.push_str("    int none; /* the model has no parameters */\n");
        nominal.push("0".into());
    }
    let _ = writeln!(h, "}} {model}_params;\n");
    let _ = writeln!(
        h,
        "/* The nominal parameters as an initializer: `{model}_params p = {upper}_PARAMS_DEFAULT;`. */"
    );
    let _ = writeln!(
        h,
        "#define {upper}_PARAMS_DEFAULT {{{}}}\n",
        nominal.join(", ")
    );
    let _ = writeln!(h, "/* The nominal parameters. */");
    let _ = writeln!(h, "{model}_params {model}_params_default(void);\n");

    let mut c = banner;
    let _ = writeln!(c, "#include \"{header_name}\"\n\n#include <math.h>\n");
    let _ = writeln!(
        c,
        "{model}_params {model}_params_default(void)\n{{\n    const {model}_params p = {upper}_PARAMS_DEFAULT;\n    return p;\n}}\n"
    );

    // Metadata tables.
    let _ = writeln!(
        h,
        "/* Names, units and doc lines of the states, inputs, outputs and parameters. */"
    );
    let syms = |s: &[Symbol]| -> Vec<(String, String, String)> {
        s.iter()
            .map(|s| (s.name.clone(), s.unit.clone(), s.doc.clone()))
            .collect()
    };
    let outs: Vec<(String, String, String)> = spec
        .outputs
        .iter()
        .map(|o| (o.name.clone(), o.unit.clone(), o.doc.clone()))
        .collect();
    for (kind, len, rows) in [
        ("state", format!("{upper}_NX"), syms(&spec.states)),
        ("input", format!("{upper}_NU"), syms(&spec.inputs)),
        ("output", format!("{upper}_NY"), outs),
        ("param", format!("{upper}_NP"), syms(&spec.params)),
    ] {
        let rows: Vec<(&str, &str, &str)> = rows
            .iter()
            .map(|(a, b, c)| (a.as_str(), b.as_str(), c.as_str()))
            .collect();
        symbol_tables(model, kind, &len, &rows, &mut h, &mut c);
    }
    h.push('\n');
    c.push('\n');
    let _ = writeln!(
        h,
        "/* The nominal state and input (the trim point) and the envelope (+-INFINITY where none is declared). */"
    );
    let range = |syms: &[Symbol], lo: bool| -> Vec<f64> {
        syms.iter()
            .map(|s| match s.range {
                Some((a, b)) => {
                    if lo {
                        a
                    } else {
                        b
                    }
                }
                None if lo => f64::NEG_INFINITY,
                None => f64::INFINITY,
            })
            .collect()
    };
    let nominal = |syms: &[Symbol]| syms.iter().map(|s| s.nominal).collect::<Vec<f64>>();
    for (name, len, values) in [
        ("x_nominal", "NX", nominal(&spec.states)),
        ("u_nominal", "NU", nominal(&spec.inputs)),
        ("x_min", "NX", range(&spec.states, true)),
        ("x_max", "NX", range(&spec.states, false)),
        ("u_min", "NU", range(&spec.inputs, true)),
        ("u_max", "NU", range(&spec.inputs, false)),
    ] {
        if values.is_empty() {
            continue; // ISO C has no arrays of size zero
        }
        let decl = format!("const {ty} {model}_{name}[{upper}_{len}]");
        let _ = writeln!(h, "extern {decl};");
        let values = values
            .iter()
            .map(|&v| p.value(v))
            .collect::<Result<Vec<_>, _>>()?;
        let _ = writeln!(c, "{decl} = {{{}}};", values.join(", "));
    }
    h.push('\n');
    c.push('\n');

    for l in functions {
        p.declaration(l, &mut h);
        match &l.function.sparsity {
            None => p.definition(l, &mut c)?,
            Some(s) => p.sparse_pair(l, s, &mut h, &mut c)?,
        }
    }
    h.push_str("#ifdef __cplusplus\n}\n#endif\n\n");
    let _ = writeln!(h, "#endif /* {upper}_H */");
    while c.ends_with("\n\n") {
        c.pop();
    }
    Ok((h, c, header_name))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn emit_c(src: &str, float: CFloat) -> Result<GeneratedC, Error> {
        let options = COptions {
            float,
            ..COptions::default()
        };
        crate::generate_c_str(src, "m.rs", &options)
    }

    fn model(param: &str, value: &str) -> String {
        format!(
            "model! {{ name = m; state a: \"1\" = 0.0; param {param}: \"1\" = {value};
             der a = {param} * a + 0.1; fn field = vector_field(); }}"
        )
    }

    #[test]
    fn constants_read_back_exactly() {
        for (value, f64_text, f32_text) in [
            ("1e16", "1e16", "1e16f"),
            ("2.0", "2.0", "2.0f"),
            ("5.3261e-6", "5.3261e-6", "5.3261e-6f"),
            ("20903500.0", "20903500.0", "20903500.0f"),
            ("0.1", "0.1", "0.1f"),
        ] {
            let src = model("k", value);
            let c = emit_c(&src, CFloat::F64).map(|g| g.header);
            assert_eq!(
                c.ok()
                    .as_deref()
                    .map(|h| h.contains(&format!("DEFAULT {{{f64_text}}}"))),
                Some(true),
                "{value}"
            );
            let c = emit_c(&src, CFloat::F32).map(|g| g.header);
            assert_eq!(
                c.ok()
                    .as_deref()
                    .map(|h| h.contains(&format!("DEFAULT {{{f32_text}}}"))),
                Some(true),
                "{value} in f32"
            );
        }
        let p = Printer {
            spec: &crate::parse_str(&model("k", "1.0"), "m.rs").expect("parses"),
            float: CFloat::F64,
        };
        for v in [0.1, 1.0 / 3.0, 6.02214076e23, 5e-324, f64::MAX, 123456789.0] {
            let text = p.value(v).expect("finite");
            assert_eq!(text.parse::<f64>().ok(), Some(v), "{text}");
        }
        assert_eq!(p.value(-2.5).ok().as_deref(), Some("-2.5"));
        assert_eq!(
            p.value(f64::NEG_INFINITY).ok().as_deref(),
            Some("-INFINITY")
        );
    }

    #[test]
    fn a_constant_past_the_range_of_float_is_an_error() {
        let src = model("k", "1e300");
        assert!(emit_c(&src, CFloat::F64).is_ok());
        let err = emit_c(&src, CFloat::F32)
            .map(|_| ())
            .err()
            .map(|e| e.to_string());
        assert_eq!(
            err.as_deref(),
            Some("the constant 1e300 has no finite float value")
        );
    }

    #[test]
    fn names_that_c_cannot_take_are_errors_at_their_position() {
        for name in ["int", "restrict", "INFINITY", "_Bool", "__x"] {
            let err = emit_c(&model(name, "1.0"), CFloat::F64).map(|_| ()).err();
            let why = if name.starts_with('_') {
                "is reserved to the C implementation (`__` or `_` and a capital)"
            } else {
                "is a C keyword or a macro of <math.h>"
            };
            assert_eq!(
                err.map(|e| e.to_string()),
                Some(format!("m.rs:1:46: the parameter name `{name}` {why}"))
            );
        }
        assert!(emit_c(&model("_k", "1.0"), CFloat::F64).is_ok());
    }

    #[test]
    fn strings_and_comments_are_escaped() {
        assert_eq!(string_literal("a\"b\\c"), "\"a\\\"b\\\\c\"");
        assert_eq!(string_literal("??="), "\"\\?\\?=\"");
        assert_eq!(string_literal("µ1"), "\"\\302\\2651\"");
        assert_eq!(comment("a */ b\nc"), "a * / b\n * c");
    }

    #[test]
    fn a_model_without_parameters_still_has_a_params_struct() {
        let src =
            "model! { name = m; state a: \"1\" = 0.0; der a = -a; fn field = vector_field(); }";
        let c = emit_c(src, CFloat::F64).expect("generates");
        assert!(
            c.header
                .contains("    int none; /* the model has no parameters */\n")
        );
        assert!(c.header.contains("#define M_PARAMS_DEFAULT {0}"));
        assert!(!c.source.contains("m_param_names"));
        assert!(c.source.contains("    (void)p;\n"));
    }
}

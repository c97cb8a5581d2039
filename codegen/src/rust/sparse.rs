//! The sparse output of a Jacobian or Hessian in Rust: its pattern as constants
//! (`<NAME>_NNZ`, `<NAME>_COLPTR`, `<NAME>_ROWIND`, `<NAME>_ROWS`, `<NAME>_COLS`), and, past
//! [`crate::sparse::SPARSE_ONLY_ENTRIES`] entries, the dense function as a wrapper that
//! scatters the values of `<name>_sparse` into a zeroed array. The companion itself is
//! printed as any function (see [`crate::sparse::companion`]).

use super::*;
use crate::sparse::{Sparsity, Triangle, sparse_name};

/// The prefix of a function's pattern constants: its name in upper case.
pub(crate) fn const_prefix(function: &str) -> String {
    function.to_uppercase()
}

impl Printer<'_> {
    /// The pattern constants of `f`, formatted.
    pub(super) fn pattern_items(&self, f: &GeneratedFunction, s: &Sparsity) -> String {
        let up = const_prefix(&f.name);
        let sparse = sparse_name(&f.name);
        let block = &f.blocks[0].name;
        let nnz_name = format!("{up}_NNZ");
        let which = match s.triangle {
            Triangle::Full => String::new(),
            Triangle::Upper => {
                " in its upper triangle (row <= col; the lower triangle is its mirror)".into()
            }
        };
        let table = |doc_lines: &[String], name: &str, len: syn::Expr, values: &[usize]| {
            syntax::const_item(
                doc_lines.iter().map(|d| doc(&format!(" {d}"))).collect(),
                name,
                array_ty(ty("usize"), len),
                array_expr(values.iter().map(|&v| usize_expr(v))),
            )
        };
        let nnz = || path_expr(&[&nnz_name]);
        let items =
            vec![
            syntax::const_item(
                vec![doc(&format!(
                    " Structural nonzeros of `{}` (`{block}`, {} x {}){which}: {} of {} entries; \
                     `{sparse}` returns their values in the order of the pattern below.",
                    f.name,
                    s.rows,
                    s.cols,
                    s.nnz(),
                    s.rows * s.cols
                ))],
                &nnz_name,
                ty("usize"),
                usize_expr(s.nnz()),
            ),
            table(
                &[format!(
                    "Compressed-column pattern of `{block}` (CasADi's convention): the nonzeros of \
                     column `j` are values `{up}_COLPTR[j]..{up}_COLPTR[j + 1]` of `{sparse}`, in \
                     the rows `{up}_ROWIND` lists there."
                )],
                &format!("{up}_COLPTR"),
                usize_expr(s.cols + 1),
                &s.colptr,
            ),
            table(
                &["The row of each nonzero (compressed column), rows increasing within a column."
                    .into()],
                &format!("{up}_ROWIND"),
                nnz(),
                &s.rowind,
            ),
            table(
                &[format!(
                    "The row of each value of `{sparse}` (coordinates, the same order: value `k` \
                     is `{block}[{up}_ROWS[k]][{up}_COLS[k]]`)."
                )],
                &format!("{up}_ROWS"),
                nnz(),
                &s.row,
            ),
            table(
                &[format!("The column of each value of `{sparse}`.")],
                &format!("{up}_COLS"),
                nnz(),
                &s.col,
            ),
        ];
        unparse(items)
    }

    /// The dense function of `l` as a call of its sparse companion and a scatter into a
    /// zeroed array (mirrored, for a Hessian), formatted.
    pub(super) fn scatter_wrapper(&self, l: &Compiled, s: &Sparsity) -> String {
        let f = l.function;
        let up = const_prefix(&f.name);
        let mut attrs = self.function_attrs(l);
        attrs.push(doc(&format!(
            " Past {} entries the dense form is the nonzeros of `{}` scattered into a zeroed array.",
            crate::sparse::SPARSE_ONLY_ENTRIES,
            sparse_name(&f.name)
        )));
        attrs.push(attr_list(
            "allow",
            quote!(non_snake_case, unused_variables, clippy::all),
        ));
        attrs.push(syntax::attr_path("inline"));
        let sig = self.function_sig(f);
        let sparse = ident(&sparse_name(&f.name));
        let (rows, cols, nnz) = (
            ident(&format!("{up}_ROWS")),
            ident(&format!("{up}_COLS")),
            ident(&format!("{up}_NNZ")),
        );
        let (r, c) = (
            Literal::usize_unsuffixed(s.rows),
            Literal::usize_unsuffixed(s.cols),
        );
        let call: syn::Expr = if f.uses_input {
            syn::parse_quote!(#sparse(x, u, p))
        } else {
            syn::parse_quote!(#sparse(x, p))
        };
        let mirror: Vec<syn::Stmt> = match s.triangle {
            Triangle::Full => Vec::new(),
            Triangle::Upper => vec![syn::parse_quote!(m[#cols[k]][#rows[k]] = v[k];)],
        };
        let stmts: Vec<syn::Stmt> = vec![
            syn::parse_quote!(let v = #call;),
            syn::parse_quote!(let mut m = [[0.0; #c]; #r];),
            syn::parse_quote!(for k in 0..#nnz {
                m[#rows[k]][#cols[k]] = v[k];
                #(#mirror)*
            }),
            syn::Stmt::Expr(path_expr(&["m"]), None),
        ];
        unparse(vec![syntax::fn_item(attrs, syntax::public(), sig, stmts)])
    }
}

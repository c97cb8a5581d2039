//! The sparse output of a Jacobian or Hessian in Rust: its pattern as constants
//! (`<NAME>_NNZ`, `<NAME>_COLPTR`, `<NAME>_ROWIND`, `<NAME>_ROWS`, `<NAME>_COLS`). The
//! companion `<name>_sparse` is printed as any function (see [`crate::sparse::companion`]);
//! past [`crate::Options::dense_limit`] entries the dense function assigns only the
//! nonzeros of a zeroed array (`Printer::zero_fill`).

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
}

//! Sparse output: the structural nonzeros of a Jacobian or a Hessian and their pattern.
//!
//! An entry is a structural nonzero when its node is not the constant 0 after derivation
//! (the differentiator drops a zero tangent, so an entry that does not depend on a variable
//! is that constant). The pattern is kept in two forms over the same order of the nonzeros:
//! - compressed column (CasADi's convention, what sparse solvers take): `colptr` of
//!   `cols + 1` offsets and `rowind` of one row index a nonzero, column after column, rows
//!   increasing within a column, so the nonzeros of column `j` are
//!   `rowind[colptr[j]..colptr[j + 1]]`;
//! - coordinates: `row[k]` and `col[k]` of the `k`-th nonzero.
//!
//! A Hessian's pattern is its upper triangle (`row <= col`, the diagonal included); the lower
//! triangle is its mirror (`H[j][i] = H[i][j]`). In compressed column that is the form
//! clarabel and OSQP take for a quadratic cost, and CHOLMOD with `stype > 0`.
//!
//! Each emitted Jacobian and Hessian `name` gets `name_sparse`, which returns the values of
//! the nonzeros in that order, with the pattern as constants beside it. The values are those
//! of the dense function, bit for bit: both print the same compiled program, the sparse one
//! without the outputs that are the constant 0. Past [`SPARSE_ONLY_ENTRIES`] entries (by
//! default; [`crate::Options::dense_limit`]) the dense Rust function is no longer printed entry
//! by entry: it zeroes its array and assigns the nonzeros only (see [`sparse_only`]); the C
//! emitter clears any block of 8 or more zeros first, whatever its size.

use crate::derive::{Block, GeneratedFunction};
use crate::program::Program;

/// Which entries of the matrix a pattern lists.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Triangle {
    /// Every structural nonzero (a Jacobian).
    Full,
    /// The upper triangle, `row <= col` (a symmetric Hessian; the lower triangle is its
    /// mirror).
    Upper,
}

/// The structural nonzeros of a `rows x cols` matrix, in compressed-column order.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Sparsity {
    /// Rows of the matrix.
    pub rows: usize,
    /// Columns of the matrix.
    pub cols: usize,
    /// Which entries are listed.
    pub triangle: Triangle,
    /// `cols + 1` offsets: the nonzeros of column `j` are `colptr[j]..colptr[j + 1]`.
    pub colptr: Vec<usize>,
    /// The row of each nonzero (compressed column).
    pub rowind: Vec<usize>,
    /// The row of each nonzero, in the same order (coordinates; equal to `rowind`).
    pub row: Vec<usize>,
    /// The column of each nonzero, in the same order.
    pub col: Vec<usize>,
}

/// The most entries (`rows * cols`) of a Jacobian or Hessian whose dense function is still
/// printed entry by entry; past it the dense function zeroes its array and assigns only the
/// structural nonzeros, so its text grows with the nonzeros and not with the entries (the
/// chain of 64 pendulums: 4,352 assignments instead of 16,640).
///
/// The choice is one of code size, not speed: on the pendulum chain
/// (`tests/benches/sparse_jacobian.rs`) the zero-filled dense function runs within noise of
/// the one printed entry by entry at N = 32 and 64 (4,224 and 16,640 entries), and the sparse
/// values alone, which a sparse solver wants, take 0.8x the time. The winged cone's largest
/// matrix (its 7 x 9 Jacobian) stays below the limit, so its controller and trim read the
/// same dense functions as before.
pub const SPARSE_ONLY_ENTRIES: usize = 1024;

/// Whether the dense form of `s` is a wrapper over the sparse one, past `limit` entries
/// ([`SPARSE_ONLY_ENTRIES`] by default, [`crate::Options::dense_limit`]); never for a
/// matrix without nonzeros.
pub fn sparse_only(s: &Sparsity, limit: usize) -> bool {
    s.rows.saturating_mul(s.cols) > limit && s.nnz() > 0
}

impl Sparsity {
    /// The pattern of the entries of a row-major `rows x cols` matrix for which `nonzero`
    /// holds (of the upper triangle only, for [`Triangle::Upper`]).
    pub fn of(
        rows: usize,
        cols: usize,
        triangle: Triangle,
        nonzero: impl Fn(usize, usize) -> bool,
    ) -> Sparsity {
        let mut s = Sparsity {
            rows,
            cols,
            triangle,
            colptr: Vec::with_capacity(cols + 1),
            rowind: Vec::new(),
            row: Vec::new(),
            col: Vec::new(),
        };
        s.colptr.push(0);
        for j in 0..cols {
            let last = match triangle {
                Triangle::Full => rows,
                Triangle::Upper => (j + 1).min(rows),
            };
            for i in 0..last {
                if nonzero(i, j) {
                    s.rowind.push(i);
                    s.row.push(i);
                    s.col.push(j);
                }
            }
            s.colptr.push(s.rowind.len());
        }
        s
    }

    /// Number of structural nonzeros listed.
    pub fn nnz(&self) -> usize {
        self.rowind.len()
    }

    /// The row-major index in the dense matrix of the `k`-th nonzero.
    pub fn dense_index(&self, k: usize) -> usize {
        self.row[k] * self.cols + self.col[k]
    }

    /// The row-major index of the mirror of the `k`-th nonzero (itself off an upper
    /// triangle, and on the diagonal).
    pub fn mirror_index(&self, k: usize) -> usize {
        match self.triangle {
            Triangle::Full => self.dense_index(k),
            Triangle::Upper => self.col[k] * self.cols + self.row[k],
        }
    }
}

/// The name of the sparse companion of the function `name`.
pub fn sparse_name(name: &str) -> String {
    format!("{name}_sparse")
}

/// The sparse companion of `f`, whose one block has the pattern `s`, and its program:
/// `program`'s statements, and its outputs at the nonzeros in the pattern's order (the zero
/// outputs are constants, so the operations are the same).
pub(crate) fn companion(
    f: &GeneratedFunction,
    s: &Sparsity,
    program: &Program,
) -> (GeneratedFunction, Program) {
    let b = &f.blocks[0];
    let nnz = s.nnz();
    let entries = s.rows * s.cols;
    let which = match s.triangle {
        Triangle::Full => "structural nonzeros",
        Triangle::Upper => {
            "structural nonzeros of the upper triangle (row <= col; the lower triangle is its mirror)"
        }
    };
    let labels: Vec<String> = (0..nnz)
        .map(|k| {
            let (i, j) = (s.row[k], s.col[k]);
            match (b.axes.first(), b.axes.get(1)) {
                (Some(r), Some(c)) if i < r.len() && j < c.len() => format!("{} / {}", r[i], c[j]),
                _ => format!("{i}, {j}"),
            }
        })
        .collect();
    let function = GeneratedFunction {
        name: sparse_name(&f.name),
        doc: vec![format!(
            "The {which} of `{}`: {nnz} of its {entries} entries, in compressed-column order, \
             bit for bit the values `{}` returns there.",
            f.name, f.name
        )],
        uses_input: f.uses_input,
        blocks: vec![Block {
            name: format!("{}_nz", b.name),
            shape: vec![nnz],
            nodes: (0..nnz).map(|k| b.nodes[s.dense_index(k)]).collect(),
            layout: format!(
                "`{}_nz[k] = {}[rows[k]][cols[k]]` of the pattern's coordinates, {}",
                b.name, b.name, b.layout
            ),
            axes: vec![labels],
        }],
        sparsity: None,
    };
    let program = Program {
        stmts: program.stmts.clone(),
        outputs: (0..nnz)
            .map(|k| program.outputs[s.dense_index(k)].clone())
            .collect(),
        ops: program.ops,
    };
    (function, program)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn compressed_column_and_coordinates_list_the_same_entries() {
        // [[1 0 2], [0 0 3]]
        let m = [[1.0, 0.0, 2.0], [0.0, 0.0, 3.0]];
        let s = Sparsity::of(2, 3, Triangle::Full, |i, j| m[i][j] != 0.0);
        assert_eq!(s.colptr, [0, 1, 1, 3]);
        assert_eq!(s.rowind, [0, 0, 1]);
        assert_eq!(
            (s.row.clone(), s.col.clone()),
            (vec![0, 0, 1], vec![0, 2, 2])
        );
        assert_eq!(
            (0..s.nnz()).map(|k| s.dense_index(k)).collect::<Vec<_>>(),
            [0, 2, 5]
        );
        // The upper triangle of [[1 4 0], [4 0 5], [0 5 6]].
        let h = [[1.0, 4.0, 0.0], [4.0, 0.0, 5.0], [0.0, 5.0, 6.0]];
        let s = Sparsity::of(3, 3, Triangle::Upper, |i, j| h[i][j] != 0.0);
        assert_eq!(s.colptr, [0, 1, 2, 4]);
        assert_eq!(s.rowind, [0, 0, 1, 2]);
        assert_eq!(s.col, [0, 1, 2, 2]);
        assert_eq!(
            (0..s.nnz()).map(|k| s.mirror_index(k)).collect::<Vec<_>>(),
            [0, 3, 7, 8]
        );
    }
}

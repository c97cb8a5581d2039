//! The cross-term certificate as one linear matrix inequality, for 2x2 matrix gains `K_i`.
//!
//! With `xi = (w1, y2, w2, y3, w3)` (five 2-vectors), the bound on `L'` is `-xi^T Q xi + ...`
//! with the symmetric 10x10
//!
//! ```text
//!        w1          y2              w2          y3              w3
//! w1 [ sym K1       -I/2            0           0               0      ]
//! y2 [ -I/2         (1/tau2 - 1) I  0           0               0      ]
//! w2 [ 0            0               sym K2      -I/2            0      ]
//! y3 [ 0            0               -I/2        (1/tau3 - 1) I  0      ]
//! w3 [ 0            0               0           0               sym K3 ]
//! ```
//!
//! and the certificate is `Q - alpha0 I >= 0`, affine in `(K_i, 1/tau_i, alpha0)`: one
//! PSD-cone constraint of size 10 for clarabel. Solving it needs the `lmi` feature (clarabel's
//! `sdp-openblas` against the system OpenBLAS); building it does not.

use super::program::{Affine, Constraint, Label, Program, Role, Var};

/// The order of the blocks of `xi`.
#[derive(Clone, Copy, PartialEq)]
enum Block {
    W(usize),
    Y(usize),
}

const BLOCKS: [Block; 5] = [
    Block::W(0),
    Block::Y(0),
    Block::W(1),
    Block::Y(1),
    Block::W(2),
];

/// Entry `(r, c)` of `Q - (alpha0 + margin) I`, with `r, c` in `0..10`.
fn entry(r: usize, c: usize, margin: f64) -> Affine {
    let (br, cr) = (BLOCKS[r / 2], r % 2);
    let (bc, cc) = (BLOCKS[c / 2], c % 2);
    let a = Var::Alpha0;
    match (br, bc) {
        (Block::W(i), Block::W(j)) if i == j => {
            if cr == cc {
                Affine::var(Var::KDiag(i, cr)).plus(-1.0, a).add(-margin)
            } else {
                Affine::var(Var::KOff(i))
            }
        }
        (Block::Y(i), Block::Y(j)) if i == j && cr == cc => Affine::var(Var::Bandwidth(i))
            .plus(-1.0, a)
            .add(-1.0 - margin),
        // The filter coupling |w_i||y_{i+1}|: w_i^T y_{i+1} appears once in L', so -1/2 here.
        (Block::W(i), Block::Y(j)) | (Block::Y(j), Block::W(i)) if i == j && cr == cc => {
            Affine::constant(-0.5)
        }
        _ => Affine::constant(0.0),
    }
}

/// Adds `Q(K, tau) - (alpha0 + margin) I >= 0` to `p`.
pub(crate) fn push_lmi(p: &mut Program, margin: f64) {
    let n = 10;
    let entries = (0..n * n).map(|k| entry(k / n, k % n, margin)).collect();
    p.push(
        Constraint::Psd(n, entries),
        Label::new(
            Role::Condition,
            "Q(K, tau) - alpha0 I >= 0 (the cross-term form, 10x10)",
        ),
    );
}

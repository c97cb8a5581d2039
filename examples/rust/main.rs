//! Embedding the generated Rust: prints f and G of the winged-cone model at trim.
//!
//! Copy this file and the generated code into your crate:
//!
//! ```sh
//! dynsurf generate generated/models/winged_cone.rs -o src/winged_cone.rs
//! ```
//!
//! then declare the module with `mod winged_cone;`. The generated file needs nothing but
//! `std`; in a `no_std` crate, add `libm = "0.2"` to the dependencies and a feature `libm`
//! (`[features] libm = ["dep:libm"]`, or always on) and the math goes through `libm`.
//!
//! Here the module is the committed copy of the emitted code, which the test
//! `generated/tests/golden.rs` keeps equal to what `cargo build` generates.

#[allow(dead_code)] // the example uses a few of the generated items
mod winged_cone {
    // In your crate: `mod winged_cone;` beside the generated `winged_cone.rs`.
    include!("../../generated/golden/winged_cone.rs");
}

use winged_cone as wc;

fn main() {
    // Parameters: nominal values, or any perturbed plant.
    let p = wc::Params::NOMINAL;
    // The state at trim (V = 15060 ft/s, h = 110000 ft).
    let x = wc::X_NOMINAL;
    // y''' = f(x) + G(x) u for y = [V, h_dot]; G is row-major, G[i][j] = d y_i''' / d u_j.
    let (f, g) = wc::f_g(&x, &p);
    println!("f = {f:?}");
    println!("G = {g:?}");
}

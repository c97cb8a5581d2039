//! Benchmarks of the controller step and a closed-loop run (filled in with the winged cone).

fn main() {}

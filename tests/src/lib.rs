//! End-to-end tests across the dynsurf crates live in `tests/`.

//! dynsurf-generated: flat derivative code generated from `models/*.rs`.

//! Prints the paper-versus-cross-terms comparison tables of `docs/gains.md`:
//! `cargo run -p dynsurf-verify --example gains_table`.

fn main() -> Result<(), dynsurf_verify::GainError> {
    print!("{}", dynsurf_verify::gains::comparison_tables()?);
    Ok(())
}

//! Prints the operation count of each generated function of a model (default: the winged
//! cone), as the emitted header gives it; `-- MODEL NAME` also prints function `NAME`.
fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let default = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../generated/models/winged_cone.rs"
    );
    let path = args.next().unwrap_or_else(|| default.into());
    let g = dynsurf_codegen::generate_file(&path)?;
    for (f, ops) in g.functions.iter().zip(&g.operations) {
        println!("{:<20} {:>5}  {ops:?}", f.name, ops.total());
    }
    if let Some(name) = args.next() {
        let start = g
            .code
            .find(&format!("pub fn {name}("))
            .ok_or("no such function")?;
        let end = g.code[start..]
            .find("\n}\n")
            .map_or(g.code.len(), |e| start + e + 3);
        print!("{}", &g.code[start..end]);
    }
    Ok(())
}

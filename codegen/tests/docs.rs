//! The example of `docs/model-language.md` generates, so the page stays true.

const PAGE: &str = include_str!("../../docs/model-language.md");

#[test]
fn the_model_language_example_generates() {
    let start = PAGE.find("```rust\n").expect("a rust block") + "```rust\n".len();
    let end = start + PAGE[start..].find("```").expect("its end");
    let g = dynsurf_codegen::generate_str(&PAGE[start..end], "model-language.md")
        .expect("the documented example is a valid model");
    assert_eq!(g.model.name, "pendulum");
    let names: Vec<&str> = g.functions.iter().map(|f| f.name.as_str()).collect();
    assert_eq!(names, ["f_g", "f_g_transform"]);
}

//! `dynsurf report` end to end: every section written and linked, nothing left on failure.

mod schemas;

use std::path::Path;
use std::process::Command;

fn dynsurf() -> Command {
    Command::new(env!("CARGO_BIN_EXE_dynsurf"))
}

fn scratch(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("dynsurf-report-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("scratch folder");
    dir
}

/// The targets of the Markdown links `](target)` of a page.
fn links(md: &str) -> Vec<String> {
    md.split("](")
        .skip(1)
        .filter_map(|rest| rest.split(')').next().map(str::to_string))
        .collect()
}

#[test]
fn report_writes_every_section_and_links_only_files_it_wrote() {
    let dir = scratch("full");
    let out = dir.join("report");
    let run = dynsurf()
        .args([
            "report",
            "--points",
            "20",
            "--robustness-runs",
            "4",
            "--out",
        ])
        .arg(&out)
        .output()
        .expect("dynsurf runs");
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert!(run.status.success(), "report failed: {stderr}");
    assert!(
        stderr.contains("[1/8]") && stderr.contains("[8/8]"),
        "progress: {stderr}"
    );
    assert!(
        stderr.contains(&out.join("index.md").display().to_string()),
        "{stderr}"
    );
    let index = std::fs::read_to_string(out.join("index.md")).expect("index.md");
    for section in [
        "Generated derivatives",
        "Derivative verification",
        "Gain feasibility",
        "Scenario `xu2004`",
        "Scenario `paper`",
        "Scenario `xu2004-dist-unc`",
        "Controller comparison",
        "## Robustness",
        "Model `two_link_arm` (relative degree 2)",
        "Model `quadruple_tank` (relative degree 1): trim, `step-dist`",
        "How to read this report",
    ] {
        assert!(index.contains(section), "index lacks {section}");
    }
    assert!(
        index.contains("| pass (21 checks) |"),
        "verification verdict:\n{index}"
    );
    // Provenance: the version, the command, and the model file with its hash.
    use sha2::Digest as _;
    let model = std::fs::read(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../generated/models/winged_cone.rs"
    ))
    .expect("model file");
    let hash: String = sha2::Sha256::digest(&model)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect();
    assert!(
        index.contains(&format!(
            "| model file | `generated/models/winged_cone.rs`, SHA-256 `{hash}` |"
        )),
        "{index}"
    );
    assert!(
        index.contains(&format!("| dynsurf | {}", env!("CARGO_PKG_VERSION"))),
        "{index}"
    );
    assert!(index.contains("report --points 20 "), "{index}");
    let targets = links(&index);
    assert!(targets.len() >= 15, "{targets:?}");
    for t in targets {
        assert!(
            Path::new(&out).join(&t).is_file(),
            "index links {t}, which is not there"
        );
    }
    // The arm's page: its trim, the three controllers, a campaign each, every link
    // there; and its verdict in the index holds (no run stopped or diverged).
    let arm = std::fs::read_to_string(out.join("two_link_arm/two_link_arm.md")).expect("arm page");
    for part in [
        "## Trim",
        "| tau1 | 17.106773",
        "## Scenario `arm-step-dist-unc`",
        "## Campaign",
    ] {
        assert!(arm.contains(part), "the arm page lacks {part}:\n{arm}");
    }
    for kind in ["dsc", "dsc-plain", "feedback-linearization"] {
        assert!(arm.contains(&format!("| {kind} | q1 |")), "{kind}:\n{arm}");
        assert!(
            arm.contains(&format!("| {kind} | 30 of 30 |")) || kind != "dsc",
            "{arm}"
        );
    }
    for t in links(&arm) {
        assert!(
            out.join("two_link_arm").join(&t).is_file(),
            "the arm page links {t}, which is not there"
        );
    }
    // The quadruple tank, a model file with no Rust, has its section from its `step-dist`.
    let tank =
        std::fs::read_to_string(out.join("quadruple_tank/quadruple_tank.md")).expect("tank page");
    for part in [
        "| v1 | 3.048629",
        "## Scenario `step-dist`",
        "| dsc | 30 of 30 |",
    ] {
        assert!(tank.contains(part), "the tank page lacks {part}:\n{tank}");
    }
    for t in links(&tank) {
        assert!(
            out.join("quadruple_tank").join(&t).is_file(),
            "the tank page links {t}, which is not there"
        );
    }
    let arm_row = index
        .lines()
        .find(|l| l.contains("Model `two_link_arm`"))
        .expect("the arm's row");
    assert!(
        arm_row.contains("| dsc on arm-step-dist-unc: q1 rms"),
        "{arm_row}"
    );
    // Every JSON file of the report follows its schema (docs/schemas/).
    let mut json_files = Vec::new();
    let mut folders = vec![out.clone()];
    while let Some(folder) = folders.pop() {
        for entry in std::fs::read_dir(&folder).expect("list") {
            let path = entry.expect("entry").path();
            if path.is_dir() {
                folders.push(path);
            } else if path.extension().is_some_and(|e| e == "json") {
                json_files.push(path);
            }
        }
    }
    json_files.sort();
    let mut validated = std::collections::BTreeMap::new();
    for file in &json_files {
        let relative = file.strip_prefix(&out).expect("inside the report");
        let mut components = relative.components();
        let mut top = components.next().expect("a component");
        // The other models' folders hold scenarios and campaigns as the report's do.
        if ["two_link_arm", "quadruple_tank"].contains(&top.as_os_str().to_str().unwrap_or("")) {
            top = components.next().expect("a component");
        }
        let schema = match (
            top.as_os_str().to_str(),
            file.file_name().and_then(|n| n.to_str()),
        ) {
            (Some("verification"), _) => "verification",
            (Some("gains"), Some("gains.json")) => "report-gains",
            (Some("scenarios"), Some("summary.json")) => "simulate",
            (Some("robustness" | "campaign"), Some("summary.json")) => "campaign",
            _ => panic!("{}: a JSON file without a schema", relative.display()),
        };
        let text = std::fs::read_to_string(file).expect("read");
        let value: serde_json::Value = serde_json::from_str(&text).expect("JSON");
        schemas::assert_valid(schema, &value, &relative.display().to_string());
        *validated.entry(schema).or_insert(0) += 1;
    }
    assert_eq!(
        validated.into_iter().collect::<Vec<_>>(),
        [
            ("campaign", 9),
            ("report-gains", 1),
            ("simulate", 5),
            ("verification", 1)
        ],
        "{json_files:?}"
    );
    // A second run replaces the report but keeps what other commands and the user wrote
    // into its folder, at any depth; and it removes what older versions left when killed.
    let mine = [
        out.join("simulate").join("mine.txt"),
        out.join("scenarios").join("mine").join("x.txt"),
        out.join("verification").join("extra.txt"),
        out.join("gains").join("gains.md.bak"),
    ];
    for file in &mine {
        std::fs::create_dir_all(file.parent().expect("parent")).expect("folder");
        std::fs::write(file, "kept").expect("write");
    }
    std::fs::write(out.join("index.md"), "stale").expect("write");
    let legacy = dir.join(".report.partial-4999999");
    std::fs::create_dir_all(&legacy).expect("folder");
    std::fs::write(legacy.join("index.md"), "old staging").expect("write");
    let again = dynsurf()
        .args([
            "report",
            "--points",
            "20",
            "--robustness-runs",
            "4",
            "--out",
        ])
        .arg(&out)
        .output()
        .expect("dynsurf runs");
    assert!(
        again.status.success(),
        "{}",
        String::from_utf8_lossy(&again.stderr)
    );
    for file in &mine {
        assert_eq!(
            std::fs::read_to_string(file).expect("kept"),
            "kept",
            "{file:?}"
        );
    }
    let index = std::fs::read_to_string(out.join("index.md")).expect("index.md");
    assert!(
        index.contains("How to read this report"),
        "the index was replaced"
    );
    // Nothing of the staging folder is left beside the report.
    let leftovers: Vec<_> = std::fs::read_dir(&dir)
        .expect("list")
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n != "report")
        .collect();
    assert!(leftovers.is_empty(), "{leftovers:?}");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn bad_arguments_fail_clearly_and_write_nothing() {
    let dir = scratch("bad");
    std::fs::write(dir.join("notes.txt"), "mine").expect("write");
    let under_a_file = dir.join("notes.txt").join("report");
    let run = dynsurf()
        .args(["report", "--out"])
        .arg(&under_a_file)
        .output()
        .expect("dynsurf runs");
    assert_eq!(run.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert!(stderr.contains("is not a folder"), "{stderr}");
    std::fs::remove_file(dir.join("notes.txt")).expect("remove");

    let out = dir.join("report");
    let run = dynsurf()
        .args(["report", "--points", "0", "--out"])
        .arg(&out)
        .output()
        .expect("dynsurf runs");
    assert!(!run.status.success());
    assert!(String::from_utf8_lossy(&run.stderr).contains("--points must be at least 1"));
    assert_eq!(
        std::fs::read_dir(&dir).expect("list").count(),
        0,
        "something was written"
    );
    std::fs::remove_dir_all(&dir).ok();
}

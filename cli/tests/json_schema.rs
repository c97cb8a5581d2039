//! The JSON Schemas of `docs/schemas/` against the real output of the binary: every `--json`
//! output and JSON file validates (finished and diverged runs, feasible and infeasible
//! queries), an extra, missing or retyped field is refused, and every property the schemas
//! allow is described.

mod schemas;

use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::Command;

fn scratch(name: &str) -> PathBuf {
    let d = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("json-schema-{name}"));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("scratch folder");
    d
}

/// Runs `dynsurf ARGS` in `dir`; returns the exit code and standard output.
fn dynsurf(dir: &Path, args: &[&str]) -> (i32, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_dynsurf"))
        .args(args)
        .current_dir(dir)
        .env("RUST_BACKTRACE", "0")
        .output()
        .expect("run dynsurf");
    let stderr = String::from_utf8_lossy(&out.stderr);
    let code = out.status.code().unwrap_or(-1);
    assert!(
        code == 0 || code == 1,
        "dynsurf {args:?}: exit {code}: {stderr}"
    );
    (code, String::from_utf8_lossy(&out.stdout).into_owned())
}

/// Runs `dynsurf ARGS` and parses its standard output as JSON, asserting the exit code.
fn json_of(dir: &Path, args: &[&str], code: i32) -> Value {
    let (got, stdout) = dynsurf(dir, args);
    assert_eq!(got, code, "dynsurf {args:?}:\n{stdout}");
    serde_json::from_str(&stdout).unwrap_or_else(|e| panic!("dynsurf {args:?}: {e}\n{stdout}"))
}

fn read_json(path: &Path) -> Value {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

fn write(dir: &Path, name: &str, text: &str) -> String {
    std::fs::write(dir.join(name), text).expect("write");
    name.to_string()
}

/// 0.5 s of `xu2004`: completes.
const SHORT: &str = "duration = 0.5\n";
/// `xu2004` with a fifth of the elevator's effectiveness: `q` leaves the envelope at t = 3 s.
const DIVERGING: &str = "duration = 10.0\ninput_gain = [1.0, 0.2]\n";
/// The paper's gains with generous estimates: admissible, and confirmed by a short run.
const CHECK: &str = "certificate = \"paper\"\nk1 = 3\nk2 = 3\nk3 = 3\ntau2 = 0.04\ntau3 = 0.04\n\
[network1]\neta = 0.02\neps = 0.1\ngamma = 10\n[network2]\neta = 0.02\neps = 0.1\ngamma = 10\n\
[network3]\neta = 0.02\neps = 0.1\ngamma = 8\n[estimates]\nw_star = [1.0, 1.0, 1.0]\nb = [1.0, 1.0]\n";

/// Where a subschema sits, for the messages.
fn describe_walk(schema: &Value, at: &str, problems: &mut Vec<String>) {
    let Some(map) = schema.as_object() else {
        return;
    };
    let described = |s: &Value| {
        s.get("description")
            .and_then(Value::as_str)
            .is_some_and(|d| !d.trim().is_empty())
    };
    if let Some(props) = map.get("properties").and_then(Value::as_object) {
        for (name, sub) in props {
            if !described(sub) {
                problems.push(format!("{at}.properties.{name} has no description"));
            }
            describe_walk(sub, &format!("{at}.{name}"), problems);
        }
        let required: Vec<&str> = map
            .get("required")
            .and_then(Value::as_array)
            .map(|r| r.iter().filter_map(Value::as_str).collect())
            .unwrap_or_default();
        for name in props.keys() {
            if !required.contains(&name.as_str()) {
                problems.push(format!("{at}: `{name}` is not required"));
            }
        }
        if map.get("additionalProperties") != Some(&Value::Bool(false)) {
            problems.push(format!(
                "{at}: an object with properties must refuse others"
            ));
        }
    }
    if map.get("type").is_some_and(|t| {
        t == "object" || t.as_array().is_some_and(|a| a.contains(&"object".into()))
    }) && !map.contains_key("properties")
        && !map
            .get("additionalProperties")
            .is_some_and(Value::is_object)
    {
        problems.push(format!(
            "{at}: an object without properties must describe its values"
        ));
    }
    if let Some(extra) = map.get("additionalProperties").filter(|v| v.is_object()) {
        if !described(extra) {
            problems.push(format!("{at}.additionalProperties has no description"));
        }
        describe_walk(extra, &format!("{at}.*"), problems);
    }
    for key in ["oneOf", "anyOf", "prefixItems"] {
        for (i, sub) in map
            .get(key)
            .and_then(Value::as_array)
            .into_iter()
            .flatten()
            .enumerate()
        {
            if key != "prefixItems" && !described(sub) {
                problems.push(format!("{at}.{key}[{i}] has no description"));
            }
            describe_walk(sub, &format!("{at}.{key}[{i}]"), problems);
        }
    }
    if let Some(items) = map.get("items") {
        describe_walk(items, &format!("{at}[]"), problems);
    }
    for (name, sub) in map
        .get("$defs")
        .and_then(Value::as_object)
        .into_iter()
        .flatten()
    {
        if !described(sub) {
            problems.push(format!("{at}.$defs.{name} has no description"));
        }
        describe_walk(sub, &format!("{at}.$defs.{name}"), problems);
    }
}

#[test]
fn every_schema_is_draft_2020_12_closed_and_describes_every_property() {
    let docs = std::fs::read_to_string(schemas::folder().join("../results.md")).expect("docs");
    assert!(schemas::all().len() >= 12, "{:?}", schemas::all().len());
    let mut problems = Vec::new();
    for (name, schema) in schemas::all() {
        assert_eq!(
            schema["$schema"], "https://json-schema.org/draft/2020-12/schema",
            "{name}"
        );
        assert_eq!(schema["$id"], format!("{}{name}", schemas::BASE), "{name}");
        if let Err(e) = jsonschema::meta::validate(schema) {
            problems.push(format!("{name} is not a valid schema: {e}"));
        }
        if !schema.get("description").is_some_and(Value::is_string) {
            problems.push(format!("{name} has no description"));
        }
        describe_walk(schema, name, &mut problems);
        // Each schema compiles, its references resolved.
        let _ = schemas::validator(name.trim_end_matches(".schema.json"));
        if !docs.contains(&format!("schemas/{name}")) {
            problems.push(format!("docs/results.md does not name {name}"));
        }
    }
    assert!(problems.is_empty(), "{}", problems.join("\n"));
}

#[test]
fn the_walk_finds_an_undescribed_or_open_property() {
    let mut problems = Vec::new();
    let schema = serde_json::json!({
        "description": "x",
        "type": "object",
        "properties": {"a": {"type": "number"}, "b": {"type": "object", "description": "b"}},
        "required": ["a"],
    });
    describe_walk(&schema, "t", &mut problems);
    assert_eq!(
        problems,
        [
            "t.properties.a has no description",
            "t.b: an object without properties must describe its values",
            "t: `b` is not required",
            "t: an object with properties must refuse others",
        ]
    );
}

#[test]
fn finished_and_diverged_runs_follow_the_simulate_schema() {
    let d = scratch("simulate");
    let short = write(&d, "short.toml", SHORT);
    let diverging = write(&d, "diverging.toml", DIVERGING);
    let done = json_of(
        &d,
        &["simulate", "--scenario", &short, "-o", "short", "--json"],
        0,
    );
    assert_eq!(done["run"]["complete"], true);
    schemas::assert_valid("simulate", &done, "simulate --json (complete)");
    schemas::assert_valid(
        "simulate",
        &read_json(&d.join("short/summary.json")),
        "summary.json",
    );
    let diverged = json_of(
        &d,
        &["simulate", "--scenario", &diverging, "-o", "div", "--json"],
        1,
    );
    // Diverged: stopped at a flight limit, or ended and failed the divergence test.
    let run = &diverged["run"];
    let stopped = run["complete"] == false && run["stop_reason"].is_string();
    let failed = run["complete"] == true && run["divergence"].is_string();
    assert!(stopped || failed, "{diverged}");
    schemas::assert_valid("simulate", &diverged, "simulate --json (diverged)");
}

#[test]
fn campaigns_shards_and_merges_follow_their_schemas() {
    let d = scratch("campaign");
    let short = write(&d, "short.toml", SHORT);
    let diverging = write(&d, "diverging.toml", DIVERGING);
    let base = [
        "campaign",
        "--scenario",
        &short,
        "--runs",
        "4",
        "--seed",
        "3",
    ];
    let whole = json_of(&d, &[&base[..], &["-o", "whole", "--json"]].concat(), 0);
    schemas::assert_valid("campaign", &whole, "campaign --json");
    schemas::assert_valid(
        "campaign",
        &read_json(&d.join("whole/summary.json")),
        "summary.json",
    );
    for k in ["0/2", "1/2"] {
        let out = format!("shard-{}", &k[..1]);
        let shard = json_of(
            &d,
            &[&base[..], &["--shard", k, "-o", &out, "--json"]].concat(),
            0,
        );
        schemas::assert_valid("campaign", &shard, "campaign --shard --json");
        schemas::assert_valid(
            "shard",
            &read_json(&d.join(&out).join("shard.json")),
            "shard.json",
        );
    }
    let merged = json_of(
        &d,
        &[
            "campaign", "merge", "merged", "shard-0", "shard-1", "--json",
        ],
        0,
    );
    assert!(merged["timing"]["merged_shards"].is_number(), "{merged}");
    schemas::assert_valid("campaign", &merged, "campaign merge --json");
    // Every run diverges: worst cases with a null severity and `diverged` failures.
    let failed = json_of(
        &d,
        &[
            "campaign",
            "--scenario",
            &diverging,
            "--runs",
            "2",
            "-o",
            "div",
            "--json",
        ],
        0,
    );
    assert_eq!(failed["failures"]["diverged"], 2, "{failed}");
    assert!(failed["worst"][0]["severity"].is_null(), "{failed}");
    schemas::assert_valid("campaign", &failed, "campaign --json (diverged runs)");
}

#[test]
fn trim_and_eval_follow_their_schemas() {
    let d = scratch("trim-eval");
    let trim = json_of(&d, &["trim", "--x", "V=15060,h=110000", "--json"], 0);
    schemas::assert_valid("trim", &trim, "trim --json");
    // The schema takes any model's entries by name; the winged cone's are all there.
    for key in [
        "V", "gamma", "h", "q", "beta_dot", "alpha", "beta", "beta_c", "delta_e",
    ] {
        assert!(trim[key].is_number(), "{key}: {trim}");
    }
    assert_eq!(trim["model"], "winged_cone");
    let arm = json_of(
        &d,
        &[
            "trim",
            "--model",
            "two_link_arm",
            "--x",
            "q1=0.3,q2=0.6",
            "--json",
        ],
        0,
    );
    schemas::assert_valid("trim", &arm, "trim --model two_link_arm --json");
    let tank = json_of(
        &d,
        &[
            "trim",
            "--model",
            "quadruple_tank",
            "--x",
            "h1=12.4,h2=12.7",
            "--json",
        ],
        0,
    );
    schemas::assert_valid("trim", &tank, "trim --model quadruple_tank --json");
    assert!(tank["v1"].is_number() && tank["h3"].is_number(), "{tank}");
    let eval = json_of(&d, &["eval", "--json"], 0);
    schemas::assert_valid("eval", &eval, "eval --json");
}

#[test]
fn stability_follows_its_schemas() {
    let d = scratch("stability");
    let nominal = json_of(&d, &["stability", "--json"], 0);
    assert_eq!(nominal.as_array().map(Vec::len), Some(3));
    schemas::assert_valid("stability", &nominal, "stability --json");
    let spread = Path::new(env!("CARGO_MANIFEST_DIR")).join("../runtime/scenarios/spread.toml");
    let corners = json_of(
        &d,
        &[
            "stability",
            "--controller",
            "dsc",
            "--spread",
            spread.to_str().expect("UTF-8 path"),
            "--json",
        ],
        0,
    );
    schemas::assert_valid("stability-corners", &corners, "stability --spread --json");
}

#[test]
fn feasible_and_infeasible_gain_answers_follow_their_schemas() {
    let d = scratch("gains");
    let short = write(
        &d,
        "short.toml",
        "duration = 2.0\n[disturbance]\nenabled = true\n",
    );
    let check = write(&d, "check.toml", CHECK);
    let partial: String = CHECK
        .lines()
        .filter(|l| !l.starts_with("tau") && !l.starts_with("eta"))
        .map(|l| format!("{l}\n"))
        .collect();
    let partial = write(&d, "partial.toml", &partial);
    let refused = write(&d, "refused.toml", &CHECK.replace("k1 = 3", "k1 = 1"));

    let feasible = json_of(&d, &["gains", "--json"], 0);
    assert_eq!(feasible["status"], "feasible");
    schemas::assert_valid("gains-query", &feasible, "gains --json (feasible)");
    let infeasible = json_of(&d, &["gains", "--alpha0-min", "100", "--json"], 1);
    assert_eq!(infeasible["status"], "infeasible");
    schemas::assert_valid("gains-query", &infeasible, "gains --json (infeasible)");
    let simulated = json_of(
        &d,
        &[
            "gains",
            "--alpha0-min",
            "0.05",
            "--w-star",
            "1,1,1",
            "--b",
            "1,1",
            "--simulate",
            &short,
            "--json",
        ],
        0,
    );
    schemas::assert_valid("gains-query", &simulated, "gains --simulate --json");

    let admitted = json_of(&d, &["gains", "--check", &check, "--json"], 0);
    schemas::assert_valid(
        "gains-check",
        &admitted,
        "gains --check --json (admissible)",
    );
    let not = json_of(&d, &["gains", "--check", &refused, "--json"], 1);
    assert_eq!(not[0]["admissible"], false, "{not}");
    schemas::assert_valid("gains-check", &not, "gains --check --json (not admissible)");
    let confirmed = json_of(
        &d,
        &["gains", "--check", &check, "--simulate", &short, "--json"],
        0,
    );
    schemas::assert_valid("gains-check", &confirmed, "gains --check --simulate --json");
    let region = json_of(&d, &["gains", "--check", &partial, "--json"], 0);
    schemas::assert_valid("gains-region", &region, "gains --check --json (partial)");

    // With a spread (four corners): the linear analysis; the exit code follows its verdict.
    let spread = write(
        &d,
        "pitch.toml",
        "lift = { distribution = \"fixed\", value = 1.0 }\n\
         drag = { distribution = \"fixed\", value = 1.0 }\n\
         thrust = { distribution = \"fixed\", value = 1.0 }\n\
         mass = { distribution = \"fixed\", value = 1.0 }\n",
    );
    for (args, schema) in [
        (
            vec!["gains", "--check", &check, "--spread", &spread, "--json"],
            "gains-check",
        ),
        (vec!["gains", "--spread", &spread, "--json"], "gains-query"),
    ] {
        let (code, stdout) = dynsurf(&d, &args);
        let v: Value = serde_json::from_str(&stdout).unwrap_or_else(|e| panic!("{e}\n{stdout}"));
        let refuted = !v["linear"]["refuted_at"].is_null();
        assert_eq!(code, i32::from(refuted), "{args:?}: {v}");
        assert_eq!(v["linear"]["corners"], 4, "{v}");
        schemas::assert_valid(schema, &v, &format!("{args:?}"));
    }
}

#[test]
fn the_verification_report_follows_its_schema() {
    let d = scratch("verify");
    let (code, _) = dynsurf(&d, &["verify", "--points", "5", "--out", "out"]);
    assert_eq!(code, 0);
    let report = read_json(&d.join("out/verify_winged_cone.json"));
    schemas::assert_valid("verification", &report, "verify_winged_cone.json");
}

/// `f` applied to a copy of `v`.
fn edited(v: &Value, f: impl FnOnce(&mut Value)) -> Value {
    let mut v = v.clone();
    f(&mut v);
    v
}

#[test]
fn an_extra_missing_or_retyped_field_is_refused() {
    let d = scratch("refused");
    let short = write(&d, "short.toml", SHORT);
    let run = json_of(
        &d,
        &["simulate", "--scenario", &short, "-o", "out", "--json"],
        0,
    );
    let answer = json_of(&d, &["gains", "--json"], 0);
    schemas::assert_valid("simulate", &run, "the run");
    schemas::assert_valid("gains-query", &answer, "the answer");
    let cases: Vec<(&str, &str, Value)> = vec![
        (
            "simulate",
            "an extra top-level field",
            edited(&run, |v| v["extra"] = 1.into()),
        ),
        (
            "simulate",
            "an extra field of a channel",
            edited(&run, |v| v["run"]["channels"][0]["rms"] = 0.1.into()),
        ),
        (
            "simulate",
            "an extra field of the scenario's networks",
            edited(&run, |v| {
                v["settings"]["dsc"]["networks"][1]["bias"] = 0.0.into()
            }),
        ),
        (
            "simulate",
            "a missing field",
            edited(&run, |v| {
                v["run"].as_object_mut().map(|o| o.remove("complete"));
            }),
        ),
        (
            "simulate",
            "a missing comparison run",
            edited(&run, |v| {
                v["comparison"].as_array_mut().map(Vec::pop);
            }),
        ),
        (
            "simulate",
            "a number as a string",
            edited(&run, |v| v["run"]["control_steps"] = "501".into()),
        ),
        (
            "simulate",
            "a null number",
            edited(&run, |v| v["run"]["channels"][1]["rms_error"] = Value::Null),
        ),
        (
            "simulate",
            "an unknown controller",
            edited(&run, |v| v["controller"] = "pid".into()),
        ),
        (
            "gains-query",
            "an extra field of an answer",
            edited(&answer, |v| v["margin"] = 1.0.into()),
        ),
        (
            "gains-query",
            "a retyped field of its check",
            edited(&answer, |v| v["check"]["admissible"] = "yes".into()),
        ),
        (
            "gains-query",
            "an unknown status",
            edited(&answer, |v| v["status"] = "maybe".into()),
        ),
    ];
    for (schema, what, value) in cases {
        assert!(
            !schemas::errors(schema, &value).is_empty(),
            "{schema} accepts {what}"
        );
    }
}

//! `dynsurf report [--out DIR]`: the main job. Verification of the derivatives, the gain
//! query for the paper's settings, the `paper` and `xu2004` scenarios with and without the
//! disturbance, the controller comparison, the robustness campaigns, and a section on every
//! other controlled model (the two-link arm, the quadruple tank; `report_model.rs`), into one
//! folder with an `index.md`.
//!
//! The report is built in a staging folder and moved into place at the end
//! (`dynsurf::output::OutputDir`), so an interrupted or failed run leaves the
//! previous report as it was and no partial one, and nothing of the user's is touched.

use super::Status;
use anyhow::{Result, bail};
use dynsurf::output::{OutputDir, write_atomic};
use dynsurf::results::write_study;
use dynsurf_generated::winged_cone as model;
use dynsurf_runtime::WINGED_CONE_NX;
use dynsurf_runtime::{ControllerKind, Study, WingedCone, run_study};
use dynsurf_verify::gains::{self, GainOutcome, GainQuery};
use dynsurf_verify::{Model, Verification, VerifyOptions};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Arguments of `dynsurf report`.
#[derive(clap::Args)]
#[command(allow_negative_numbers = true)]
pub struct Args {
    /// Folder of the report: new, empty, or one dynsurf wrote; its files are replaced when
    /// the run succeeds, and files of the user's in it are kept.
    #[arg(short, long, default_value = "report")]
    pub out: PathBuf,
    /// Random points of the envelope for the derivative verification.
    #[arg(long, default_value_t = 1000)]
    pub points: usize,
    /// Runs per controller of the robustness campaigns.
    #[arg(long, default_value_t = super::robustness::RUNS)]
    pub robustness_runs: usize,
}

/// The scenarios of the report: each runs all three controllers, and the DSC again with the
/// disturbance switched the other way.
const SCENARIOS: [&str; 3] = ["xu2004", "paper", "xu2004-dist-unc"];

/// Steps, for the progress lines.
const STEPS: usize = 5 + SCENARIOS.len();

/// One line of the index: what was produced and whether it holds.
struct Entry {
    section: String,
    link: String,
    verdict: String,
}

/// Prints a progress line on standard error.
fn progress(step: usize, what: &str) {
    eprintln!("[{step}/{STEPS}] {what}");
}

/// Runs the whole report.
pub fn run(args: Args) -> Result<Status> {
    if args.points == 0 {
        bail!("--points must be at least 1");
    }
    remove_legacy_staging(&args.out);
    // Before any work: the folder can take the report, and no other run writes there.
    let folder = OutputDir::open(&args.out)?;
    let started = Instant::now();
    let failures = build(folder.staging(), &args)?;
    folder.commit()?;
    eprintln!(
        "report written in {:.1} s: {}",
        started.elapsed().as_secs_f64(),
        args.out.join("index.md").display()
    );
    if failures > 0 {
        return Ok(Status::Negative(format!(
            "{failures} section(s) of the report do not hold; see the index"
        )));
    }
    Ok(Status::Success)
}

/// Removes the hidden `.NAME.partial-PID` and `.NAME.old-PID` folders that versions before
/// the output manifest left beside `out` when interrupted, once their process is gone.
fn remove_legacy_staging(out: &Path) {
    let Some(name) = out.file_name() else {
        return;
    };
    let parent = dynsurf::output::parent_of(out);
    let name = name.to_string_lossy();
    let Ok(entries) = std::fs::read_dir(parent) else {
        return;
    };
    for entry in entries.filter_map(Result::ok) {
        let file = entry.file_name().to_string_lossy().into_owned();
        let pid = [".partial-", ".old-"].iter().find_map(|tag| {
            file.strip_prefix(&format!(".{name}{tag}"))
                .and_then(|pid| pid.parse::<u32>().ok())
        });
        let is_dir = entry.file_type().is_ok_and(|t| t.is_dir());
        if let Some(pid) = pid
            && is_dir
            && !Path::new(&format!("/proc/{pid}")).exists()
        {
            let _ = std::fs::remove_dir_all(entry.path());
        }
    }
}

/// Builds every section into `dir`; returns how many sections fail.
fn build(dir: &Path, args: &Args) -> Result<usize> {
    let mut entries = Vec::new();

    progress(1, "generating the winged-cone derivatives");
    entries.push(derivatives(dir)?);

    progress(
        2,
        &format!("verifying the derivatives at {} random points", args.points),
    );
    entries.push(verification(dir, args.points)?);

    progress(3, "gain-feasibility query for the paper's settings");
    entries.push(gain_query(dir)?);

    let mut studies = Vec::new();
    for (k, name) in SCENARIOS.iter().enumerate() {
        progress(
            4 + k,
            &format!("simulating scenario `{name}` (three controllers)"),
        );
        let (entry, study) = scenario(dir, name)?;
        entries.push(entry);
        studies.push(study);
    }
    progress(
        4 + SCENARIOS.len(),
        "robustness: campaigns and linear analysis of the three controllers",
    );
    let robust = super::robustness::robustness(dir, &args.out, args.robustness_runs)?;
    let models = super::report_model::models();
    progress(
        5 + SCENARIOS.len(),
        &format!(
            "the other controlled models ({}): trim, three controllers, campaigns",
            models.join(", ")
        ),
    );
    for model in models {
        let s = super::report_model::section(model, dir, &args.out)?;
        entries.push(Entry {
            section: s.title,
            link: s.link,
            verdict: s.verdict,
        });
    }
    let failures = entries
        .iter()
        .filter(|e| e.verdict.starts_with("FAIL"))
        .count();
    let mut text = index(&entries, &studies);
    text.push_str(&super::robustness::markdown(&args.out, &robust));
    text.push_str(GUIDE);
    write_atomic(&dir.join("index.md"), text.as_bytes())?;
    Ok(failures)
}

fn derivatives(dir: &Path) -> Result<Entry> {
    let started = Instant::now();
    let generated = dynsurf_codegen::generate_str(model::MODEL_SOURCE, model::MODEL_PATH)?;
    let elapsed = started.elapsed();
    let mut md = String::from("# Generated derivatives of `winged_cone`\n\n");
    let _ = writeln!(
        md,
        "Generated from `{}` in {:.1} ms (this run); the same code `cargo build` compiles into \
         `dynsurf-generated`. Operation counts are after common-subexpression elimination.\n",
        model::MODEL_PATH,
        elapsed.as_secs_f64() * 1e3
    );
    md.push_str("| function | returns | operations | doc |\n| --- | --- | ---: | --- |\n");
    for (f, ops) in generated.functions.iter().zip(&generated.operations) {
        let shapes: Vec<String> = f
            .blocks
            .iter()
            .map(|b| format!("`{}` {:?}", b.name, b.shape))
            .collect();
        let _ = writeln!(
            md,
            "| `{}` | {} | {} | {} |",
            f.name,
            shapes.join(", "),
            ops.total(),
            f.doc.first().map(String::as_str).unwrap_or("")
        );
    }
    let p = model::Params::default();
    let (f, g) = model::f_g(&model::X_NOMINAL, &p);
    let _ = writeln!(
        md,
        "\nAt the trim point (V = 15060 ft/s, h = 110000 ft): f = [{:.12e}, {:.12e}], \
         G = [[{:.12e}, {:.12e}], [{:.12e}, {:.12e}]] (rows V''', H''''; columns beta_c, delta_e).",
        f[0], f[1], g[0][0], g[0][1], g[1][0], g[1][1]
    );
    write_atomic(&dir.join("derivatives.md"), md.as_bytes())?;
    Ok(Entry {
        section: "Generated derivatives: functions, shapes, operation counts".into(),
        link: "derivatives.md".into(),
        verdict: format!("{} functions", generated.functions.len()),
    })
}

fn verification(dir: &Path, points: usize) -> Result<Entry> {
    let model = Model::builtin("winged_cone")?;
    let options = VerifyOptions {
        points,
        ..VerifyOptions::default()
    };
    let report = Verification::new(model, options)?.run();
    let sub = dir.join("verification");
    std::fs::create_dir_all(&sub)?;
    let (md, _json) = dynsurf::results::write_verification(&sub, &report)?;
    let failures = report.failures().len();
    let name = md
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    Ok(Entry {
        section: format!(
            "Derivative verification: finite differences, dual numbers, the two routes, a trajectory ({points} random points)"
        ),
        link: format!("verification/{name}"),
        verdict: if report.passed {
            format!("pass ({} checks)", report.checks.len())
        } else {
            format!("FAIL ({failures} entries out of tolerance)")
        },
    })
}

/// The paper's `k = 3`, `Gamma = 10 I, 10 I, 8 I`, with `tau_i` and `eta_i` free: the largest
/// decay rate each certificate admits, and the gains that reach it.
fn gain_query(dir: &Path) -> Result<Entry> {
    let query = |certificate: &str| {
        format!(
            "objective = \"max-alpha0\"\ncertificate = \"{certificate}\"\n\
             [gains]\nk1 = [3, 3]\nk2 = [3, 3]\nk3 = [3, 3]\ntau2 = [0, 1]\ntau3 = [0, 1]\n\
             [network1]\ngamma = [10, 10]\n[network2]\ngamma = [10, 10]\n[network3]\ngamma = [8, 8]\n"
        )
    };
    let mut md = String::from("# Gains for the paper's settings\n\n");
    md.push_str(
        "The paper fixes k1 = k2 = k3 = 3 and Gamma = 10 I, 10 I, 8 I and leaves out eta_i and \
         tau_i. The query below leaves tau_i in [floor, 1] s (floor 10 samples of 1 ms) and \
         eta_i in [0.001, 1], and maximises the certified decay rate alpha0, first under the \
         paper's conditions, then keeping the cross terms (see docs/gains.md for the \
         derivation).\n\n",
    );
    md.push_str("| certificate | alpha0 (1/s) | tau2, tau3 (s) | eta_1..3 | binding condition |\n");
    md.push_str("| --- | ---: | --- | --- | --- |\n");
    let mut json = Vec::new();
    let mut verdict = String::new();
    for cert in ["paper", "cross-terms"] {
        let q = GainQuery::from_toml(&query(cert))?;
        let outcome = gains::solve(&q)?;
        match &outcome {
            GainOutcome::Feasible(a) => {
                let _ = writeln!(
                    md,
                    "| {cert} | {:.4} | {:.4}, {:.4} | {:.4}, {:.4}, {:.4} | {} |",
                    a.check.alpha0,
                    a.tau[0],
                    a.tau[1],
                    a.eta[0],
                    a.eta[1],
                    a.eta[2],
                    a.check.binding
                );
                let _ = write!(verdict, "{cert}: alpha0 = {:.3}; ", a.check.alpha0);
            }
            GainOutcome::Infeasible(inf) => {
                let _ = writeln!(md, "| {cert} | infeasible | | | {} |", inf.explanation);
                let _ = write!(verdict, "{cert}: infeasible; ");
            }
        }
        json.push(serde_json::json!({ "certificate": cert, "outcome": outcome }));
    }
    md.push_str("\n## How much wider the cross-term certificate is\n\n");
    md.push_str(&gains::comparison_tables()?);
    let sub = dir.join("gains");
    std::fs::create_dir_all(&sub)?;
    write_atomic(&sub.join("gains.md"), md.as_bytes())?;
    write_atomic(
        &sub.join("gains.json"),
        serde_json::to_string_pretty(&json)?.as_bytes(),
    )?;
    Ok(Entry {
        section: "Gain feasibility: the paper's gains, largest certified decay rate, comparison of certificates".into(),
        link: "gains/gains.md".into(),
        verdict: verdict.trim_end_matches("; ").to_string(),
    })
}

fn scenario(dir: &Path, name: &str) -> Result<(Entry, Study)> {
    let scenario = dynsurf::inputs::scenario::<WingedCone, WINGED_CONE_NX>(name)?;
    let study = run_study::<WingedCone, WINGED_CONE_NX>(&scenario, ControllerKind::Dsc)?;
    let sub = dir.join("scenarios").join(name);
    let files = write_study(&sub, &study)?;
    let rel = |p: &Path| {
        p.strip_prefix(dir)
            .unwrap_or(p)
            .to_string_lossy()
            .into_owned()
    };
    let incomplete: Vec<String> = std::iter::once(&study.toggled)
        .chain(&study.comparison)
        .filter_map(|r| {
            r.summary
                .stop_reason
                .as_ref()
                .map(|why| format!("{}: {why}", r.summary.controller))
        })
        .collect();
    let main = &study.main.summary;
    let verdict = if main.stop_reason.is_some() {
        format!("FAIL: the DSC run stopped ({})", incomplete.join("; "))
    } else {
        let mut v: Vec<String> = main
            .channels
            .iter()
            .map(|c| format!("{} rms {:.4} {}", c.name, c.rms_error, c.unit))
            .collect();
        if !incomplete.is_empty() {
            v.push(format!("incomplete: {}", incomplete.join("; ")));
        }
        v.join(", ")
    };
    let mut links = vec![format!("[summary]({})", rel(&files.summary))];
    links.push(format!("[time series]({})", rel(&files.csv)));
    for p in &files.plots {
        let stem = p
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default();
        links.push(format!("[{stem}]({})", rel(p)));
    }
    Ok((
        Entry {
            section: format!("Scenario `{name}`: DSC, plain DSC, feedback linearization"),
            link: links.join(", "),
            verdict,
        },
        study,
    ))
}

/// Which dynsurf, when, how, and from which model: the report's first lines.
fn provenance() -> String {
    use sha2::Digest as _;
    let commit = option_env!("DYNSURF_COMMIT").filter(|c| !c.is_empty());
    let hash = sha2::Sha256::digest(model::MODEL_SOURCE.as_bytes());
    let hash: String = hash.iter().map(|b| format!("{b:02x}")).collect();
    let command: Vec<String> = std::env::args()
        .map(|a| {
            if a.is_empty() || a.contains(|c: char| c.is_whitespace() || c == '\'') {
                format!("'{}'", a.replace('\'', "'\\''"))
            } else {
                a
            }
        })
        .collect();
    format!(
        "| | |\n| --- | --- |\n| dynsurf | {}{} |\n| date | {} |\n| command | `{}` |\n\
         | model file | `{}`, SHA-256 `{hash}` |\n\n",
        env!("CARGO_PKG_VERSION"),
        commit.map_or(String::new(), |c| format!(", commit {c}")),
        humantime::format_rfc3339_seconds(std::time::SystemTime::now()),
        command.join(" "),
        model::MODEL_PATH,
    )
}

fn index(entries: &[Entry], studies: &[Study]) -> String {
    let mut md = String::from("# dynsurf report: winged cone\n\n");
    md.push_str(
        "Everything below was produced by `dynsurf report` in one run, from the model file \
         `generated/models/winged_cone.rs`.\n\n",
    );
    md.push_str(&provenance());
    md.push_str("| section | files | result |\n| --- | --- | --- |\n");
    for e in entries {
        let link = if e.link.starts_with('[') {
            e.link.clone()
        } else {
            format!("[{}]({})", e.link, e.link)
        };
        let _ = writeln!(md, "| {} | {} | {} |", e.section, link, e.verdict);
    }
    md.push_str("\n## Controller comparison\n\n");
    md.push_str("RMS tracking errors over the whole run (V in ft/s, h in ft); `-` when a run stopped early.\n\n");
    md.push_str(
        "| scenario | controller | V rms | h rms | V max | h max | saturated steps | complete |\n",
    );
    md.push_str("| --- | --- | ---: | ---: | ---: | ---: | --- | --- |\n");
    for s in studies {
        for r in &s.comparison {
            let sm = &r.summary;
            let cell = |i: usize, max: bool| {
                sm.channels.get(i).map_or("-".to_string(), |c| {
                    format!("{:.4}", if max { c.max_error } else { c.rms_error })
                })
            };
            let _ = writeln!(
                md,
                "| {} | {} | {} | {} | {} | {} | {:?} | {} |",
                s.scenario.name,
                sm.controller,
                cell(0, false),
                cell(1, false),
                cell(0, true),
                cell(1, true),
                sm.saturated_steps,
                if sm.stop_reason.is_none() {
                    "yes"
                } else {
                    "no"
                }
            );
        }
    }
    md
}

const GUIDE: &str = "
## How to read this report

- **Generated derivatives** lists every function the generator emitted for the model's spec,
  with its operation count. These are the functions the controller and the checks call.
- **Derivative verification** compares each generated derivative with finite differences
  (Richardson-extrapolated central differences, with the truncation and rounding error stated
  beside each figure) and with dual numbers evaluated through the model's own equations, never
  the symbolic derivatives. A check passes when the error is within its stated tolerance at
  every point; `worst error / tolerance` below 1 is a pass. Points where a derivative is not
  defined (the throttle's piecewise thrust at beta = 1) are listed as such.
- **Gain feasibility** answers which gains the paper's stability proof admits for its
  settings and the decay rate alpha0 they certify, under the paper's conditions and under the
  less conservative cross-term certificate.
- **Scenarios**: each folder holds the JSON summary (RMS and largest tracking errors,
  settling times, saturation and singularity counts), the CSV time series of each of the
  three controllers (columns and units in `docs/results.md`), and SVG plots: the DSC's
  responses with and without the disturbance; the three controllers side by side (outputs
  against the prefiltered and the raw step command, tracking errors, alpha and q in degrees,
  inputs with their limits); and their internals (surface errors `w1..w3`, network weight
  norms, a controller without networks named as such). `xu2004-dist-unc` adds -20 % lift, +20 % drag and the pitch-torque disturbance.
- **Other models**: every other model the controllers run, through the same trim, controllers
  and campaigns: the two-link arm (`generated/models/two_link_arm.rs`, relative degree 2) on a
  step with a disturbance and an unknown payload (`docs/arm.md`), the quadruple tank
  (`generated/models/quadruple_tank.rs`, relative degree 1, a model file with no Rust) on its
  `step-dist`; each page lists the trim, the three controllers and a small campaign per
  controller over the model's default spread. A page fails on the DSC only; the comparison
  controllers are shown, not judged.
- **Robustness** compares the controllers over many perturbed plants; its sentences are
  written from its own figures, so which controller it favours follows the numbers.
";

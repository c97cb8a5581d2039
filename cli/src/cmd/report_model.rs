//! The sections of `dynsurf report` on the controlled models other than the winged cone (the
//! two-link arm, the quadruple tank, any model of `generated/models/` the controllers can
//! run): each model's trim, a scenario with each of the three controllers, and a small
//! campaign per controller, into `DIR/MODEL/` with a page `DIR/MODEL/MODEL.md`. Generic over
//! the model: the report reaches it through `dynsurf_runtime::with_control_model`, as `trim`,
//! `simulate` and `campaign` do.
//!
//! The scenario is the model's built-in `<base>-dist-unc` (the arm's `arm-step-dist-unc`),
//! else its `step-dist`; the campaign's is `<base>-dist`, else `step-dist`. A section fails
//! when the DSC's run stops or diverges, or a DSC campaign run diverges; the comparison
//! controllers' runs are shown, not judged (they have no robust terms, and a persistent
//! disturbance can keep their error oscillating).

use anyhow::Result;
use dynsurf::campaign_files::write_campaign_to;
use dynsurf::output::write_atomic;
use dynsurf::results::write_study;
use dynsurf_runtime::{
    CONTROL_MODELS, CampaignOptions, ControlModel, ControllerKind, DEFAULT_CONTROL_MODEL, ModelJob,
    STEP_SCENARIOS, Scenario, Spread, run_campaign, run_study, setup, with_control_model,
};
use std::fmt::Write as _;
use std::path::Path;
use std::sync::atomic::AtomicBool;

/// Runs per controller of the campaign.
pub const CAMPAIGN_RUNS: usize = 30;
/// Seed of its draws.
pub const CAMPAIGN_SEED: u64 = 5;

/// One line of the report's index: the section's title, its link and its verdict.
pub struct Section {
    /// The title.
    pub title: String,
    /// The page, relative to the report.
    pub link: String,
    /// The verdict (`FAIL: ...` when a run stopped early or diverged).
    pub verdict: String,
}

/// The models of these sections: every controlled model but the winged cone, in the order
/// of `CONTROL_MODELS`.
pub fn models() -> Vec<&'static str> {
    CONTROL_MODELS
        .iter()
        .copied()
        .filter(|m| *m != DEFAULT_CONTROL_MODEL)
        .collect()
}

/// The scenario and the campaign scenario of `model`'s section (see the module docs).
fn scenarios(model: &str) -> (String, String) {
    let builtins = Scenario::builtins_of(model);
    let pick = |suffix: &str| {
        builtins
            .first()
            .map(|base| format!("{base}{suffix}"))
            .filter(|name| builtins.contains(&name.as_str()))
            .unwrap_or_else(|| STEP_SCENARIOS[1].to_string())
    };
    (pick("-dist-unc"), pick("-dist"))
}

/// Builds the section of `model` into `dir/MODEL/`; `shown` is where the report will be read
/// from.
pub fn section(model: &str, dir: &Path, shown: &Path) -> Result<Section> {
    let (scenario, campaign) = scenarios(model);
    with_control_model(
        model,
        Job {
            dir,
            shown,
            scenario: &scenario,
            campaign: &campaign,
        },
    )?
}

struct Job<'a> {
    dir: &'a Path,
    shown: &'a Path,
    scenario: &'a str,
    campaign: &'a str,
}

impl ModelJob for Job<'_> {
    type Output = Result<Section>;
    fn run<M: ControlModel<NX>, const NX: usize>(self) -> Result<Section> {
        build::<M, NX>(&self)
    }
}

fn build<M: ControlModel<NX>, const NX: usize>(job: &Job) -> Result<Section> {
    let words = M::parameter_words();
    let sub = Path::new(M::NAME);
    let dir = job.dir.join(sub);
    std::fs::create_dir_all(&dir)?;
    let mut md = format!("# Model `{}`\n\n", M::NAME);
    let path = dynsurf_generated::model(M::NAME).map_or("", |m| m.path);
    let _ = writeln!(
        md,
        "The same runtime and controllers on a model of relative degree {} (the winged cone's \
         is 3); its control facts are the `control` lines of `{path}`. The section fails when \
         the DSC's run stops or diverges or a DSC campaign run diverges; the plain DSC and \
         feedback linearization are shown for comparison, not judged.\n",
        M::RELATIVE_DEGREE
    );
    let mut failures = Vec::new();

    // The trim of the scenario's starting point.
    let scenario = dynsurf::inputs::scenario::<M, NX>(job.scenario)?;
    let (_, t) = setup::<M, NX>(&scenario)?;
    md.push_str("## Trim\n\n| entry | value | unit |\n| --- | ---: | --- |\n");
    for ((name, unit), v) in M::STATE_NAMES.iter().zip(M::STATE_UNITS).zip(t.x) {
        let _ = writeln!(md, "| {name} | {v:.9} | {unit} |");
    }
    let input_units = dynsurf_generated::model(M::NAME).map_or(&[][..], |m| m.input_units);
    for (k, (name, v)) in M::INPUT_NAMES.iter().zip(t.u).enumerate() {
        let unit = input_units.get(k).copied().unwrap_or("");
        let _ = writeln!(md, "| {name} | {v:.9} | {unit} |");
    }
    let _ = writeln!(
        md,
        "\nThe nominal model's trim at `{}`'s `[trim]`; residual {:.3e}, {} Newton iterations.\n",
        scenario.name, t.residual, t.iterations
    );

    // The scenario with each controller.
    let study = run_study::<M, NX>(&scenario, ControllerKind::Dsc)?;
    let files = write_study(&dir.join("scenarios").join(&scenario.name), &study)?;
    let _ = writeln!(
        md,
        "## Scenario `{}`: the three controllers\n\n[summary](scenarios/{0}/summary.json), \
         [comparison](scenarios/{0}/comparison.svg), [responses](scenarios/{0}/responses.svg), \
         [internals](scenarios/{0}/internals.svg) ({} files)\n",
        scenario.name,
        files.controllers.len() + files.plots.len() + 2
    );
    md.push_str("| controller | channel | rms | max | final offset | settling | complete |\n");
    md.push_str("| --- | --- | ---: | ---: | ---: | ---: | --- |\n");
    for r in &study.comparison {
        let s = &r.summary;
        if let Some(why) = s.stop_reason.as_ref().or(s.divergence.as_ref())
            && s.controller == ControllerKind::Dsc.name()
        {
            failures.push(format!("{} on {}: {why}", s.controller, scenario.name));
        }
        for c in &s.channels {
            let _ = writeln!(
                md,
                "| {} | {} | {:.3e} {u} | {:.3e} {u} | {:+.3e} {u} | {} | {} |",
                s.controller,
                c.name,
                c.rms_error,
                c.max_error,
                c.final_offset,
                c.settling_time
                    .map_or("not settled".to_string(), |t| format!("{t:.2} s")),
                if s.complete && s.divergence.is_none() {
                    "yes"
                } else {
                    "no"
                },
                u = c.unit
            );
        }
    }

    // A small campaign per controller.
    let campaign_scenario = dynsurf::inputs::scenario::<M, NX>(job.campaign)?;
    let spread = Spread::defaults_for(&campaign_scenario, &words);
    let _ = writeln!(
        md,
        "\n## Campaign: {CAMPAIGN_RUNS} runs of `{}` per controller\n\nThe model's default \
         spread, seed {CAMPAIGN_SEED}, the default success criteria.\n",
        campaign_scenario.name
    );
    md.push_str("| controller | success | diverged | rms p95 per channel | files |\n");
    md.push_str("| --- | ---: | ---: | --- | --- |\n");
    let stop = AtomicBool::new(false);
    let mut rates = Vec::new();
    for kind in ControllerKind::ALL {
        let options = CampaignOptions {
            runs: CAMPAIGN_RUNS,
            seed: CAMPAIGN_SEED,
            controller: kind,
            worst: 3,
            shard: None,
        };
        let campaign =
            run_campaign::<M, NX>(&campaign_scenario, &spread, &options, &stop, &|_| {})?;
        let rel = Path::new("campaign").join(kind.name());
        write_campaign_to(
            &dir.join(&rel),
            &job.shown.join(sub).join(&rel),
            &campaign,
            None,
        )?;
        let stats = campaign.statistics();
        if stats.diverged > 0 && kind == ControllerKind::Dsc {
            failures.push(format!(
                "{} of {} {} campaign runs diverged",
                stats.diverged,
                stats.finished,
                kind.name()
            ));
        }
        let p95: Vec<String> = stats
            .channels
            .iter()
            .map(|c| {
                c.rms_error.as_ref().map_or(format!("{} -", c.name), |s| {
                    format!("{} {:.3e} {}", c.name, s.p95, c.unit)
                })
            })
            .collect();
        let _ = writeln!(
            md,
            "| {} | {} of {} | {} | {} | [summary]({rel}/summary.json), [runs]({rel}/runs.csv) |",
            kind.name(),
            stats.successes,
            stats.finished,
            stats.diverged,
            p95.join(", "),
            rel = rel.display()
        );
        rates.push(format!(
            "{} {}/{}",
            kind.name(),
            stats.successes,
            stats.finished
        ));
    }
    let page = format!("{}.md", M::NAME);
    write_atomic(&dir.join(&page), md.as_bytes())?;
    let verdict = if failures.is_empty() {
        let dsc = &study.comparison[0].summary;
        let rms: Vec<String> = dsc
            .channels
            .iter()
            .map(|c| format!("{} rms {:.2e} {}", c.name, c.rms_error, c.unit))
            .collect();
        format!(
            "dsc on {}: {}; campaign successes {}",
            scenario.name,
            rms.join(", "),
            rates.join(", ")
        )
    } else {
        format!("FAIL: {}", failures.join("; "))
    };
    Ok(Section {
        title: format!(
            "Model `{}` (relative degree {}): trim, `{}` with the three controllers, \
             campaigns",
            M::NAME,
            M::RELATIVE_DEGREE,
            scenario.name
        ),
        link: format!("{}/{page}", M::NAME),
        verdict,
    })
}

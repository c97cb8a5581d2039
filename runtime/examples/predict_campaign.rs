//! Does the closed-loop linear analysis predict a campaign? For each draw of a spread, the
//! DSC's loop linearised at that draw's equilibrium (stable or not) against the simulated
//! run (complete or diverged), as a confusion matrix, with every disagreement listed.
//!
//! Two cases: the paper's gains (Gamma = 10, 10, 8, tau = 0.05 s, network 3's centres on the
//! 10x scale) on the default spread of `xu2004`, where many draws diverge, and the defaults
//! on `xu2004-dist` with the stress spread (`runtime/scenarios/stress.toml`).
//!
//! ```text
//! cargo run --release -p dynsurf-runtime --example predict_campaign -- [RUNS] [SEED]
//! ```
//!
//! (300 runs and seed 11 by default; each run is the first 30 s of `xu2004`.)

use dynsurf_runtime::WINGED_CONE_NX;
use dynsurf_runtime::{
    CampaignOptions, ChangeKind, ControlModel, ControllerKind, Scenario, Spread, WingedCone,
    analyse, run_campaign,
};
use std::sync::atomic::AtomicBool;

fn confusion(name: &str, s: &Scenario, spread: &Spread, runs: usize, seed: u64) {
    let options = CampaignOptions {
        runs,
        seed,
        controller: ControllerKind::Dsc,
        worst: 0,
        shard: None,
    };
    let stop = AtomicBool::new(false);
    let campaign =
        match run_campaign::<WingedCone, WINGED_CONE_NX>(s, spread, &options, &stop, &|_| {}) {
            Ok(c) => c,
            Err(e) => {
                eprintln!("{name}: campaign failed: {e}");
                return;
            }
        };
    // [diverged & unstable, diverged & stable, complete & unstable, complete & stable]
    let mut m = [0usize; 4];
    let mut disagree = Vec::new();
    for r in &campaign.records {
        let a = match analyse::<WingedCone, WINGED_CONE_NX>(s, ControllerKind::Dsc, &r.uncertainty)
        {
            Ok(a) => a,
            Err(e) => {
                eprintln!("{name}: draw {}: no analysis: {e}", r.index);
                continue;
            }
        };
        let k = 2 * usize::from(!r.diverged()) + usize::from(a.stable());
        m[k] += 1;
        if k == 1 || k == 2 {
            disagree.push(format!(
                "  draw {}: {}, abscissa {:+.4} 1/s, k_M {:.3}, I_yy {:.3}{}",
                r.index,
                if r.diverged() { "diverged" } else { "complete" },
                a.spectral_abscissa,
                r.uncertainty.value("k_M", ChangeKind::Scale),
                r.uncertainty.value("I_yy", ChangeKind::Scale),
                r.summary
                    .stop_reason
                    .as_ref()
                    .map_or(String::new(), |s| format!(" ({s})"))
            ));
        }
    }
    println!("{name}: {runs} draws, seed {seed}");
    println!("                    linear unstable   linear stable");
    println!("  run diverged      {:>15}   {:>13}", m[0], m[1]);
    println!("  run complete      {:>15}   {:>13}", m[2], m[3]);
    let agree = m[0] + m[3];
    println!(
        "  agreement {agree} of {} ({:.1} %)",
        m.iter().sum::<usize>(),
        100.0 * agree as f64 / m.iter().sum::<usize>().max(1) as f64
    );
    for d in &disagree {
        println!("{d}");
    }
}

fn main() {
    let mut args = std::env::args().skip(1);
    let runs = args.next().and_then(|a| a.parse().ok()).unwrap_or(300);
    let seed = args.next().and_then(|a| a.parse().ok()).unwrap_or(11);
    let Some(mut base) = Scenario::builtin("xu2004") else {
        eprintln!("xu2004 is not built in");
        return;
    };
    base.duration = 30.0;

    let mut paper = base.clone();
    paper.dsc.tau = vec![0.05; 2];
    for (n, g) in paper.dsc.networks.iter_mut().zip([10.0, 10.0, 8.0]) {
        n.gamma = g;
    }
    paper.dsc.networks[2].centre = [2.1, 3.0, 2.1, 3.0, 0.1, 0.1];
    let spread = Spread::defaults_for(&paper, &WingedCone::parameter_words());
    confusion("paper's gains, default spread", &paper, &spread, runs, seed);

    let Some(mut dist) = Scenario::builtin("xu2004-dist") else {
        eprintln!("xu2004-dist is not built in");
        return;
    };
    dist.duration = 30.0;
    let stress = include_str!("../scenarios/stress.toml");
    match Spread::from_toml(
        stress,
        "runtime/scenarios/stress.toml",
        &dist,
        &WingedCone::parameter_words(),
    ) {
        Ok(spread) => confusion(
            "defaults, stress spread, disturbance on (not in the linearisation)",
            &dist,
            &spread,
            runs,
            seed,
        ),
        Err(e) => eprintln!("stress spread: {e}"),
    }
}

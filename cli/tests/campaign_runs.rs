//! Campaigns on the winged cone, on short horizons: determinism across thread counts,
//! interruption, an impossible criterion, and the worst-case rerun files.

use dynsurf::campaign_files::write_campaign;
use dynsurf_runtime::WINGED_CONE_NX;
use dynsurf_runtime::{
    Campaign, CampaignOptions, ControlModel, ControllerKind, Failure, RunRecord, Scenario, Spread,
    WingedCone, run_campaign, run_scenario,
};
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

fn tmp(name: &str) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("campaign-{name}"));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("temporary folder");
    dir
}

/// A short `xu2004-dist` through a scenario file: 0.5 s at dt = 1 ms.
fn short_scenario(dir: &std::path::Path) -> Scenario {
    let file = dir.join("short.toml");
    std::fs::write(&file, "duration = 0.5\n[disturbance]\nenabled = true\n").expect("write");
    dynsurf::inputs::scenario::<WingedCone, WINGED_CONE_NX>(file.to_str().expect("utf-8 path"))
        .expect("scenario")
}

fn options(runs: usize, seed: u64) -> CampaignOptions {
    CampaignOptions {
        shard: None,
        runs,
        seed,
        controller: ControllerKind::Dsc,
        worst: 3,
    }
}

fn campaign_on(
    threads: usize,
    scenario: &Scenario,
    spread: &Spread,
    options: &CampaignOptions,
    on_done: &(dyn Fn(&RunRecord) + Sync),
    stop: &AtomicBool,
) -> Campaign {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("pool")
        .install(|| {
            run_campaign::<WingedCone, WINGED_CONE_NX>(scenario, spread, options, stop, on_done)
        })
        .expect("campaign")
}

#[test]
fn a_seed_gives_the_same_campaign_on_any_number_of_threads() {
    let dir = tmp("determinism");
    let scenario = short_scenario(&dir);
    let spread = Spread::defaults_for(&scenario, &WingedCone::parameter_words());
    let stop = AtomicBool::new(false);
    let one = campaign_on(1, &scenario, &spread, &options(6, 42), &|_| {}, &stop);
    let three = campaign_on(3, &scenario, &spread, &options(6, 42), &|_| {}, &stop);
    assert!(!one.interrupted);
    assert_eq!(one.records.len(), 6);
    assert_eq!(one, three);
    assert_eq!(one.statistics(), three.statistics());
    assert_eq!(
        dynsurf::campaign_files::runs_csv(&one),
        dynsurf::campaign_files::runs_csv(&three)
    );
    // The draws differ from run to run and from seed to seed.
    assert_ne!(one.records[0].drawn, one.records[1].drawn);
    let other = campaign_on(2, &scenario, &spread, &options(6, 43), &|_| {}, &stop);
    assert_ne!(one.records[0].drawn, other.records[0].drawn);
    // The plant ran with the scenario's factors (here nominal) times the draw.
    assert_eq!(one.records[2].uncertainty, one.records[2].drawn);
}

#[test]
fn a_stopped_campaign_keeps_its_finished_runs() {
    let dir = tmp("interrupted");
    let scenario = short_scenario(&dir);
    let spread = Spread::defaults_for(&scenario, &WingedCone::parameter_words());
    let stop = AtomicBool::new(false);
    let done = AtomicUsize::new(0);
    // The test hook: set the stop flag once three runs have finished.
    let hook = |_: &RunRecord| {
        if done.fetch_add(1, Ordering::SeqCst) + 1 >= 3 {
            stop.store(true, Ordering::SeqCst);
        }
    };
    let c = campaign_on(1, &scenario, &spread, &options(10, 1), &hook, &stop);
    assert!(c.interrupted);
    assert_eq!(
        c.records.iter().map(|r| r.index).collect::<Vec<_>>(),
        [0, 1, 2]
    );
    let stats = c.statistics();
    assert_eq!((stats.requested, stats.finished), (10, 3));
    let written = write_campaign(&dir.join("out"), &c, None).expect("write");
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&written.summary).expect("read"))
            .expect("json");
    assert_eq!(json["interrupted"], true);
    assert_eq!(json["runs_finished"], 3);
    assert_eq!(json["runs_requested"], 10);
    let csv = std::fs::read_to_string(&written.runs).expect("csv");
    assert_eq!(csv.lines().count(), 4);

    // On two threads the runs in flight finish too: at least three, fewer than ten.
    let stop = AtomicBool::new(false);
    let done = AtomicUsize::new(0);
    let hook = |_: &RunRecord| {
        if done.fetch_add(1, Ordering::SeqCst) + 1 >= 3 {
            stop.store(true, Ordering::SeqCst);
        }
    };
    let c = campaign_on(2, &scenario, &spread, &options(10, 1), &hook, &stop);
    assert!(c.interrupted);
    assert!((3..10).contains(&c.records.len()), "{}", c.records.len());
}

#[test]
fn an_impossible_tolerance_fails_every_run_on_tracking() {
    let dir = tmp("impossible");
    let scenario = short_scenario(&dir);
    let spread = Spread::from_toml(
        "[criteria]\nfinal_error = [1e-9, 1e-9]\n",
        "impossible.toml",
        &scenario,
        &WingedCone::parameter_words(),
    )
    .expect("spread");
    let stop = AtomicBool::new(false);
    let c = campaign_on(2, &scenario, &spread, &options(4, 5), &|_| {}, &stop);
    let stats = c.statistics();
    assert_eq!(stats.finished, 4);
    assert_eq!(stats.success_rate, 0.0);
    assert_eq!(stats.tracking_failures, 4);
    assert_eq!(stats.diverged, 0);
    for r in &c.records {
        assert!(!r.failures.is_empty());
        for f in &r.failures {
            match f {
                Failure::Tracking { metric, limit, .. } => {
                    assert_eq!(metric, "final_error");
                    assert_eq!(*limit, 1e-9);
                }
                other => panic!("run {}: unexpected failure {other}", r.index),
            }
        }
    }
    // With the default criteria the same runs succeed: the failure above is the tolerance's.
    let c = campaign_on(
        2,
        &scenario,
        &Spread::defaults_for(&scenario, &WingedCone::parameter_words()),
        &options(4, 5),
        &|_| {},
        &stop,
    );
    assert_eq!(c.statistics().success_rate, 1.0);
}

#[test]
fn a_worst_case_file_reruns_the_same_run() {
    let dir = tmp("rerun");
    let scenario = short_scenario(&dir);
    let spread = Spread::defaults_for(&scenario, &WingedCone::parameter_words());
    let stop = AtomicBool::new(false);
    let c = campaign_on(2, &scenario, &spread, &options(5, 9), &|_| {}, &stop);
    let written = write_campaign(&dir.join("out"), &c, None).expect("write");
    assert_eq!(written.worst.len(), 3);
    assert!(written.histograms.is_file());
    assert!(written.parameters.is_file());
    for (index, file, command) in &written.worst {
        assert!(
            command.starts_with("dynsurf simulate --scenario "),
            "{command}"
        );
        assert!(command.contains(&file.display().to_string()));
        let path = file.to_str().expect("utf-8 path");
        let alone = dynsurf::inputs::scenario::<WingedCone, WINGED_CONE_NX>(path)
            .expect("worst-case scenario");
        let record = c
            .records
            .iter()
            .find(|r| r.index == *index)
            .expect("record");
        assert_eq!(alone.uncertainty, record.uncertainty);
        let rerun =
            run_scenario::<WingedCone, WINGED_CONE_NX>(&alone, ControllerKind::Dsc).expect("rerun");
        let mut summary = rerun.summary;
        summary.scenario = record.summary.scenario.clone();
        assert_eq!(summary, record.summary, "run {index}");
    }
}

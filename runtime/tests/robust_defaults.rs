//! The DSC's defaults hold the winged cone over the stress spread (issue 12): a short
//! 50-run campaign in which every run must succeed. The full-length 1000-run figures are
//! measured with `dynsurf campaign` (see `DscConfig`).

use dynsurf_runtime::{
    CampaignOptions, ControllerKind, Scenario, Spread, WingedCone, run_campaign,
};
use std::sync::atomic::AtomicBool;

#[test]
fn fifty_stress_runs_of_the_defaults_all_succeed() {
    let mut scenario = Scenario::builtin("xu2004-dist").expect("built-in");
    // 20 s instead of 100 s keeps the test fast in debug builds; it covers the start, where
    // the plant's mismatch is largest, and the steepest part of the commanded climb.
    scenario.duration = 20.0;
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/scenarios/stress.toml");
    let spread = Spread::load(std::path::Path::new(path), &scenario).expect("stress spread");
    let options = CampaignOptions {
        runs: 50,
        seed: 12,
        controller: ControllerKind::Dsc,
        worst: 3,
    };
    let stop = AtomicBool::new(false);
    let campaign =
        run_campaign::<WingedCone, 7>(&scenario, &spread, &options, &stop, &|_| {}).expect("runs");
    let failed: Vec<String> = campaign
        .records
        .iter()
        .filter(|r| !r.success())
        .map(|r| {
            format!(
                "run {}: {:?}: {}",
                r.index,
                r.uncertainty,
                r.failures_line()
            )
        })
        .collect();
    assert_eq!(campaign.records.len(), 50);
    assert!(failed.is_empty(), "{failed:#?}");
}

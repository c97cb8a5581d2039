//! The DSC's defaults against the paper's stability conditions, which live once in
//! `dynsurf_verify::gains`; the summary of a run reports them from there.

use approx::assert_relative_eq;
use dynsurf::conditions::{gain_set, paper_check};
use dynsurf_runtime::DscConfig;
use dynsurf_verify::gains::{PAPER_BANDWIDTH_FLOOR, PAPER_K_FLOOR, rates};

#[test]
fn the_defaults_satisfy_the_paper_conditions() {
    let c = paper_check(&DscConfig::default()).expect("three steps");
    assert!(c.admissible, "{c:?}");
    // alpha0 = min(3 - 2, 3 - 2.25, 3 - 0.25, 50 - 1.25, 0.02 * 3 / 2) = 0.03, set by leakage.
    assert_relative_eq!(c.alpha0, 0.03, max_relative = 1e-12);
    assert_eq!(c.binding, "alpha0 <= eta1 lambda_min(Gamma1) / 2");
}

#[test]
fn a_violated_condition_binds_and_is_refused() {
    let mut dsc = DscConfig::default();
    dsc.k[1] = 2.0;
    let c = paper_check(&dsc).expect("three steps");
    assert!(!c.admissible);
    assert_eq!(c.binding, "k2 >= 2.25 + alpha0");
    assert_relative_eq!(c.alpha0, -0.25, max_relative = 1e-12);
}

#[test]
fn the_rates_are_the_gains_less_the_paper_floors() {
    let dsc = DscConfig {
        k: vec![3.5, 4.0, 1.0],
        tau: vec![0.1, 0.2],
        ..DscConfig::default()
    };
    let r = rates(
        &gain_set(&dsc).expect("three steps"),
        dynsurf_verify::gains::Certificate::Paper,
    );
    for i in 0..3 {
        assert_relative_eq!(r[i].1, dsc.k[i] - PAPER_K_FLOOR[i], max_relative = 1e-12);
    }
    for i in 0..2 {
        assert_relative_eq!(
            r[3 + i].1,
            1.0 / dsc.tau[i] - PAPER_BANDWIDTH_FLOOR,
            max_relative = 1e-12
        );
    }
}

//! The two-link arm (relative degree 2) carried through trim, the three controllers and a
//! campaign: the DSC's `r`-step construction on a model other than the paper's.

use dynsurf_runtime::{
    CampaignOptions, ControlModel, ControllerKind, Scenario, Spread, analyse_corners, analyse_with,
    run_campaign, run_scenario, setup,
};
use std::sync::atomic::AtomicBool;

/// The arm as the build made it a controlled model, from its model file alone.
type TwoLinkArm = dynsurf_generated::two_link_arm::control::Model;
const NX: usize = dynsurf_generated::two_link_arm::NX;

/// Each controller on each built-in arm scenario: complete, within the flight limits, and the
/// step tracked. The bounds are the measured figures with a margin (printed with
/// `--nocapture`): the largest error against the prefiltered command and the final offset,
/// both in rad.
#[test]
fn every_controller_tracks_the_arm_steps() {
    for name in Scenario::builtins_of("two_link_arm") {
        let s = Scenario::builtin(name).expect("built-in");
        for kind in ControllerKind::ALL {
            let run = run_scenario::<TwoLinkArm, NX>(&s, kind).expect("runs");
            let sum = &run.summary;
            assert!(!sum.diverged(), "{name} {}: {sum:?}", kind.name());
            for c in &sum.channels {
                println!(
                    "{name:<18} {:<22} {:<2} rms {:.2e} max {:.2e} final {:+.2e} settle {:?}",
                    kind.name(),
                    c.name,
                    c.rms_error,
                    c.max_error,
                    c.final_offset,
                    c.settling_time
                );
                // Within 0.015 rad (0.86 deg) of the prefiltered command throughout, and the
                // final offset within the settling tolerance (0.01 rad).
                let what = format!("{name} {} {}: {c:?}", kind.name(), c.name);
                assert!(c.max_error < 0.015, "{what}");
                assert!(c.final_offset.abs() < c.settle_tolerance, "{what}");
                // Settled within 4.5 s of the step; the controllers without networks on the
                // payload with the ripple only by the end of the run (their offset and the
                // ripple together reach the tolerance).
                let settle = if kind != ControllerKind::Dsc
                    && s.disturbance.enabled
                    && !s.uncertainty.is_nominal()
                {
                    s.duration
                } else {
                    4.5
                };
                assert!(c.settling_time.is_some_and(|t| t < settle), "{what}");
                // The networks learn the payload's gravity torque, which the nominal model
                // of the plain DSC and of feedback linearization leaves as an offset.
                if s.uncertainty.is_nominal() || s.disturbance.enabled {
                    continue;
                }
                if kind == ControllerKind::Dsc {
                    assert!(c.final_offset.abs() < 1e-3, "{what}");
                } else {
                    assert!(c.final_offset.abs() > 2e-3, "{what}");
                }
            }
        }
    }
}

/// The closed loop linearised at the arm's equilibrium (the check the DSC defaults of
/// `arm-step` were chosen by, docs/arm.md): stable for each controller at nominal and at every
/// corner of the default spread, with the networks' integrator gains `K_i` well below the
/// surface gains `k_i = 15` 1/s.
#[test]
fn the_linearised_arm_loop_is_stable_over_the_default_spread() {
    let s = Scenario::builtin("arm-step").expect("built-in");
    let spread = Spread::defaults_for(&s, &TwoLinkArm::parameter_words());
    for kind in ControllerKind::ALL {
        let a = analyse_with::<TwoLinkArm, NX>(&s, kind, &s.uncertainty, true).expect("analysis");
        let corners = analyse_corners::<TwoLinkArm, NX>(&s, kind, &spread);
        let worst = corners.worst.map(|w| &corners.corners[w]);
        println!(
            "{:<22} abscissa {:+.3} least damped {:?} networks K {:?} margins {:?} {:?}; \
             corners {} unstable of {}, worst abscissa {:?}",
            kind.name(),
            a.spectral_abscissa,
            a.least_damped.as_ref().map(|m| (m.re, m.im, m.damping)),
            a.networks.iter().map(|n| n.gain).collect::<Vec<_>>(),
            a.gain_margins
                .iter()
                .map(|g| (g.lower, g.upper))
                .collect::<Vec<_>>(),
            a.delay_margins.iter().map(|d| d.delay).collect::<Vec<_>>(),
            corners.unstable(),
            corners.corners.len(),
            worst.and_then(|c| c.analysis.as_ref().map(|a| a.spectral_abscissa)),
        );
        assert!(a.stable(), "{}: {}", kind.name(), a.spectral_abscissa);
        assert_eq!(corners.corners.len(), 64);
        assert_eq!(corners.unstable(), 0, "{}", kind.name());
        for n in &a.networks {
            assert!(n.gain < 5.0, "{n:?}");
        }
    }
}

/// 50-run campaigns of `arm-step-dist` over the arm's default spread (+-10 % link masses and
/// inertias, +-20 % forearm mass, +-5 % centre-of-mass distances), seed 5, with the default
/// success criteria (largest error within 10 settling tolerances, final error within one,
/// inputs at a limit for at most 5 % of the run): every DSC run succeeds; no run of any
/// controller diverges.
#[test]
fn a_campaign_over_the_default_spread_succeeds() {
    let s = Scenario::builtin("arm-step-dist").expect("built-in");
    let spread = Spread::defaults_for(&s, &TwoLinkArm::parameter_words());
    for kind in ControllerKind::ALL {
        let options = CampaignOptions {
            runs: 50,
            seed: 5,
            controller: kind,
            worst: 3,
            shard: None,
        };
        let stop = AtomicBool::new(false);
        let campaign = run_campaign::<TwoLinkArm, NX>(&s, &spread, &options, &stop, &|_| {})
            .expect("campaign");
        let stats = campaign.statistics();
        println!(
            "{:<22} success {:.1} % ({} of {}); q1 rms p95 {:?}, q2 rms p95 {:?}",
            kind.name(),
            100.0 * stats.success_rate,
            stats.successes,
            stats.finished,
            stats.channels[0].rms_error.as_ref().map(|s| s.p95),
            stats.channels[1].rms_error.as_ref().map(|s| s.p95),
        );
        assert_eq!(stats.finished, 50);
        assert_eq!(stats.diverged, 0, "{}", kind.name());
        if kind == ControllerKind::Dsc {
            assert_eq!(stats.successes, 50);
        } else {
            // Without networks the payload's gravity torque stays an offset, which with the
            // ripple exceeds the final-error criterion on the heavier draws.
            assert!((20..50).contains(&stats.successes), "{}", kind.name());
        }
    }
}

#[test]
fn the_arm_trims_at_its_scenario_pose() {
    let s = Scenario::builtin("arm-step").expect("built-in");
    let (_, t) = setup::<TwoLinkArm, NX>(&s).expect("setup");
    // The torques balance gravity: dq1' = dq2' = 0 to rounding.
    assert!(t.residual < 1e-12, "{t:?}");
    assert_eq!(t.x, [0.3, 0.6, 0.0, 0.0]);
}

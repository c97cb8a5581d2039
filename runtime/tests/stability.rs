//! The closed-loop linear analysis against hand-derived characteristic polynomials (toy chain)
//! and against the simulated loop (winged cone).

use dynsurf_runtime::ControlModel;
use dynsurf_runtime::WINGED_CONE_NX;
use dynsurf_runtime::{
    ClosedLoop, ControllerKind, DscConfig, Scenario, ToyChain, WingedCone, eigenvalues, setup,
};
use nalgebra::{Complex, DMatrix};

/// A toy scenario at the origin with the given DSC gains.
fn toy_scenario(k: [f64; 3], tau: f64) -> Scenario {
    Scenario {
        name: "toy".into(),
        trim: [("a1".to_string(), 0.0), ("b1".to_string(), 0.0)].into(),
        dsc: DscConfig {
            k: k.to_vec(),
            tau: vec![tau; 2],
            ..DscConfig::default()
        },
        ..Scenario::default()
    }
}

/// Polynomial product, coefficients lowest degree first.
fn mul(a: &[f64], b: &[f64]) -> Vec<f64> {
    let mut out = vec![0.0; a.len() + b.len() - 1];
    for (i, x) in a.iter().enumerate() {
        for (j, y) in b.iter().enumerate() {
            out[i + j] += x * y;
        }
    }
    out
}

fn add(a: &[f64], b: &[f64]) -> Vec<f64> {
    (0..a.len().max(b.len()))
        .map(|i| a.get(i).unwrap_or(&0.0) + b.get(i).unwrap_or(&0.0))
        .collect()
}

/// The monic characteristic polynomial of `jac` from its eigenvalues, lowest degree first.
fn char_poly(jac: &DMatrix<f64>) -> Vec<f64> {
    let mut p = vec![Complex::new(1.0, 0.0)];
    for l in eigenvalues(jac).expect("eigenvalues").iter() {
        let mut next = vec![Complex::new(0.0, 0.0); p.len() + 1];
        for (i, c) in p.iter().enumerate() {
            next[i + 1] += c;
            next[i] -= c * l;
        }
        p = next;
    }
    assert!(p.iter().all(|c| c.im.abs() < 1e-9 * (1.0 + c.re.abs())));
    p.iter().map(|c| c.re).collect()
}

fn toy_jacobian(s: &Scenario, kind: ControllerKind) -> DMatrix<f64> {
    let (run_setup, trim) = setup::<ToyChain, 6>(s).expect("setup");
    let mut c = kind.build::<ToyChain, 6>(s);
    let mut lp = ClosedLoop::new(&run_setup, c.as_mut());
    let mut start = trim.x.to_vec();
    start.resize(lp.dim(), 0.0);
    let (eq, jac, _) = lp.equilibrium(&start).expect("equilibrium");
    assert!(eq.iter().all(|v| v.abs() < 1e-12), "{eq:?}");
    jac
}

fn assert_same_poly(got: &[f64], want: &[f64]) {
    assert_eq!(got.len(), want.len());
    for (i, (g, w)) in got.iter().zip(want).enumerate() {
        assert!(
            (g - w).abs() <= 1e-7 * w.abs().max(1.0),
            "coefficient {i}: {g} vs {w}\n{got:?}\n{want:?}"
        );
    }
}

#[test]
fn plain_dsc_on_the_toy_chain_has_the_hand_derived_polynomial() {
    // Exact model, constant reference, per channel in the errors w1, w2, w3 and the filter
    // errors y_i = z_i - x_id, with D = tau s + 1 (Laplace):
    //   y2 = k1 tau s / D w1,   (s + k1 / D) w1 = w2,   (s + k3) w3 = -w2,
    //   (s + k2 / D) w2 = -(1 - tau k1 s^2 / D) / D w1 + w3,
    // whose determinant times D^2 is
    //   P(s) = (s D + k1) ((s D + k2) (s + k3) + D) + (D - tau k1 s^2) (s + k3),
    // degree 5 (three errors and two filters); the two channels give P^2.
    for (k, tau) in [([3.0, 3.0, 3.0], 0.05), ([1.5, 2.5, 4.0], 0.2)] {
        let s = toy_scenario(k, tau);
        let jac = toy_jacobian(&s, ControllerKind::DscPlain);
        assert_eq!(jac.nrows(), 10);
        let [k1, k2, k3] = k;
        let d = [1.0, tau];
        let sd = [0.0, 1.0, tau];
        let s_k3 = [k3, 1.0];
        let first = mul(&add(&sd, &[k1]), &add(&mul(&add(&sd, &[k2]), &s_k3), &d));
        let second = mul(&add(&d, &[0.0, 0.0, -tau * k1]), &s_k3);
        let p = add(&first, &second);
        let lead = p[5];
        let monic: Vec<f64> = p.iter().map(|c| c / lead).collect();
        assert_same_poly(&char_poly(&jac), &mul(&monic, &monic));
    }
}

#[test]
fn feedback_linearization_on_the_toy_chain_puts_every_pole_at_minus_lambda() {
    // e''' + 3 l e'' + 3 l^2 e' + l^3 e = 0 per channel: (s + l)^6 over both.
    let mut s = toy_scenario([3.0; 3], 0.05);
    s.feedback.lambda = 2.0;
    let jac = toy_jacobian(&s, ControllerKind::FeedbackLinearization);
    assert_eq!(jac.nrows(), 6);
    let mut want = vec![1.0];
    for _ in 0..6 {
        want = mul(&want, &[2.0, 1.0]);
    }
    assert_same_poly(&char_poly(&jac), &want);
}

/// The eigenvalues of `a` in clusters (single linkage within `1e-3 |lambda|`), each with the
/// mean of as many eigenvalues of `b`, the nearest to it. A cluster is a (nearly) defective
/// eigenvalue, such as feedback linearization's triple pole: its members move by the cube
/// root of a perturbation, their mean (a trace over the invariant subspace) only linearly.
fn matched(a: &DMatrix<f64>, b: &DMatrix<f64>) -> Vec<(Complex<f64>, Complex<f64>)> {
    let mut ea = eigenvalues(a).expect("eigenvalues");
    let mut eb = eigenvalues(b).expect("eigenvalues");
    ea.sort_by(|x, y| x.re.total_cmp(&y.re).then(x.im.total_cmp(&y.im)));
    let mut clusters: Vec<Vec<Complex<f64>>> = Vec::new();
    for l in ea {
        match clusters
            .iter_mut()
            .find(|c| c.iter().any(|m| (m - l).norm() <= 1e-3 * l.norm()))
        {
            Some(c) => c.push(l),
            None => clusters.push(vec![l]),
        }
    }
    clusters
        .into_iter()
        .map(|c| {
            let mean_a = c.iter().sum::<Complex<f64>>() / c.len() as f64;
            let mut mean_b = Complex::new(0.0, 0.0);
            for _ in 0..c.len() {
                let k = (0..eb.len())
                    .min_by(|&i, &j| (eb[i] - mean_a).norm().total_cmp(&(eb[j] - mean_a).norm()))
                    .expect("same size");
                mean_b += eb.swap_remove(k);
            }
            (mean_a, mean_b / c.len() as f64)
        })
        .collect()
}

#[test]
fn winged_cone_analysis_matches_a_finite_difference_linearisation_of_the_loop() {
    // The analysis takes the plant part from the generated Jacobian and composes it with the
    // differenced controller (A + B dkappa/dx); here the whole closed-loop field, plant
    // included, is differenced centrally as one function.
    let s = Scenario::builtin("xu2004").expect("built-in");
    let (run_setup, trim) = setup::<WingedCone, WINGED_CONE_NX>(&s).expect("setup");
    for kind in ControllerKind::ALL {
        let mut c = kind.build::<WingedCone, WINGED_CONE_NX>(&s);
        let mut lp = ClosedLoop::new(&run_setup, c.as_mut());
        let mut start = trim.x.to_vec();
        start.resize(lp.dim(), 0.0);
        let (eq, jac, _) = lp.equilibrium(&start).expect("equilibrium");
        let n = lp.dim();
        let mut fd = DMatrix::zeros(n, n);
        for j in 0..n {
            // The analysis's own step rule (a tenth of the envelope's width for a state at zero):
            // the robust terms' |w| has a kink at w = 0, where central differences are only
            // first-order accurate, so a different step would measure that, not the assembly.
            let scale = if j < 7 {
                0.1 * (WingedCone::X_MAX[j] - WingedCone::X_MIN[j])
            } else {
                1.0
            };
            let h = 1e-6 * eq[j].abs().max(scale);
            let mut p = eq.clone();
            p[j] += h;
            let fp = lp.field(&p);
            p[j] -= 2.0 * h;
            let fm = lp.field(&p);
            for i in 0..n {
                fd[(i, j)] = (fp[i] - fm[i]) / (2.0 * h);
            }
        }
        let scale = eigenvalues(&jac)
            .expect("eigenvalues")
            .iter()
            .map(|l| l.norm())
            .fold(0.0, f64::max);
        for (a, b) in matched(&jac, &fd) {
            assert!(
                (a - b).norm() <= 1e-6 * a.norm().max(1e-3 * scale),
                "{}: {a} vs {b}",
                kind.name()
            );
        }
    }
}

#[test]
fn the_linearisation_predicts_which_campaign_runs_diverge() {
    // The paper's gains (Gamma = 10, 10, 8, tau = 0.05 s, network 3 on the 10x scale): many
    // draws of the default spread diverge. Each draw's closed loop, linearised at its
    // equilibrium: every run that fails must be unstable, and every run predicted stable
    // must succeed. A failed run diverges or, with the flight limits wider than the old
    // sampling box, saturates its elevator into a bounded limit cycle (the saturation
    // criterion fails it). The converse does not hold exactly, for two measured reasons: a mode
    // growing at a few hundredths per second needs longer than the 30 s run to reach the
    // envelope, and the simulator's 1 ms input hold damps the 6.6 rad/s mode by about
    // 0.055 1/s more than the continuous-time analysis (-0.057 against -0.0017 at nominal).
    // Measured (seed 11, 40 runs): 15 failed & unstable, 0 failed & stable, 12 succeeded
    // & unstable (abscissa 0.005 - 0.084 1/s), 13 succeeded & stable.
    use dynsurf_runtime::{CampaignOptions, Spread, analyse, run_campaign};
    let mut s = Scenario::builtin("xu2004").expect("built-in");
    s.duration = 30.0;
    s.dsc.tau = vec![0.05; 2];
    for (n, g) in s.dsc.networks.iter_mut().zip([10.0, 10.0, 8.0]) {
        n.gamma = g;
    }
    s.dsc.networks[2].centre = [2.1, 3.0, 2.1, 3.0, 0.1, 0.1];
    // The linearisation's loop has ideal actuators (no lag, rate limit or delay): so has the
    // simulated one, and it starts from the nominal trim, as the measurement above did.
    s.actuators.enabled = false;
    s.start_from_plant_trim = false;
    let spread = Spread::defaults_for(&s, &WingedCone::parameter_words());
    let options = CampaignOptions {
        runs: 40,
        seed: 11,
        controller: ControllerKind::Dsc,
        worst: 0,
        shard: None,
    };
    let stop = std::sync::atomic::AtomicBool::new(false);
    let campaign =
        run_campaign::<WingedCone, WINGED_CONE_NX>(&s, &spread, &options, &stop, &|_| {})
            .expect("campaign");
    // [diverged & unstable, diverged & stable, complete & unstable, complete & stable]
    let mut confusion = [0usize; 4];
    let mut disagree = Vec::new();
    for r in &campaign.records {
        let a = analyse::<WingedCone, WINGED_CONE_NX>(&s, ControllerKind::Dsc, &r.uncertainty)
            .expect("analysis");
        let k = 2 * usize::from(r.success()) + usize::from(a.stable());
        confusion[k] += 1;
        if k == 1 || k == 2 {
            disagree.push((r.index, a.spectral_abscissa, r.failures_line()));
        }
    }
    eprintln!(
        "confusion [fail&unst, fail&stab, succ&unst, succ&stab] = {confusion:?}; {disagree:?}"
    );
    assert!(confusion[0] > 0 && confusion[3] > 0, "{confusion:?}");
    assert_eq!(
        confusion[1], 0,
        "diverged runs predicted stable: {disagree:?}"
    );
    assert!(
        disagree.iter().all(|(_, abscissa, _)| *abscissa < 0.1),
        "successful runs predicted to grow faster than 0.1 1/s: {disagree:?}"
    );
}

#[test]
fn the_elevator_gain_margin_is_confirmed_by_closed_loop_runs() {
    // xu2004 at nominal: the linearised DSC loop stays stable while the elevator keeps more
    // than about 0.55 of its effectiveness. A run with 0.6 tracks; one with 0.45 diverges.
    // (Measured between them: 0.56 completes and settles; 0.53, predicted to grow at
    // 0.06 1/s, completes 60 s with larger errors; 0.5, growing at 0.18 1/s, leaves the
    // envelope at t = 22.5 s.)
    use dynsurf_runtime::{analyse_with, run_scenario};
    let mut s = Scenario::builtin("xu2004").expect("built-in");
    s.duration = 60.0;
    let nominal =
        analyse_with::<WingedCone, WINGED_CONE_NX>(&s, ControllerKind::Dsc, &s.uncertainty, true)
            .expect("a");
    let elevator = nominal
        .gain_margins
        .iter()
        .find(|g| g.input == "delta_e")
        .expect("elevator margin");
    let lower = elevator.lower.expect("a lower margin");
    assert!((0.45..0.6).contains(&lower), "{lower}");
    for (gain, stable) in [(0.6, true), (0.45, false)] {
        s.input_gain = [1.0, gain];
        let a = analyse_with::<WingedCone, WINGED_CONE_NX>(
            &s,
            ControllerKind::Dsc,
            &s.uncertainty,
            false,
        )
        .expect("analysis");
        assert_eq!(a.stable(), stable, "gain {gain}: {}", a.spectral_abscissa);
        let run = run_scenario::<WingedCone, WINGED_CONE_NX>(&s, ControllerKind::Dsc).expect("run");
        assert_eq!(
            run.summary.complete, stable,
            "gain {gain}: {:?}",
            run.summary.stop_reason
        );
    }
}

#[test]
fn winged_cone_delay_margins_agree_with_pade_loops() {
    // The delay margin per input from the crossovers of the broken loop, against an
    // independent check: the eigenvalues of the loop with a 12-section Pade delay on that
    // input are stable at 0.98 T and unstable at 1.02 T.
    use dynsurf_runtime::{delay_margins, with_pade_delay};
    let s = Scenario::builtin("xu2004").expect("built-in");
    let (run_setup, trim) = setup::<WingedCone, WINGED_CONE_NX>(&s).expect("setup");
    let abscissa = |m: &DMatrix<f64>| {
        eigenvalues(m)
            .expect("eigenvalues")
            .iter()
            .map(|l| l.re)
            .fold(f64::NEG_INFINITY, f64::max)
    };
    for kind in ControllerKind::ALL {
        let mut c = kind.build::<WingedCone, WINGED_CONE_NX>(&s);
        let mut lp = ClosedLoop::new(&run_setup, c.as_mut());
        let mut start = trim.x.to_vec();
        start.resize(lp.dim(), 0.0);
        let (eq, _, _) = lp.equilibrium(&start).expect("equilibrium");
        let (jac, b, k, _) = lp.jacobian_parts(&eq);
        let margins = delay_margins(&jac, &b, &k, &WingedCone::INPUT_NAMES);
        assert_eq!(margins.len(), 2, "{}", kind.name());
        for (i, m) in margins.iter().enumerate() {
            let t = m.delay.unwrap_or_else(|| panic!("{}: {m:?}", kind.name()));
            let below = abscissa(&with_pade_delay(&jac, &b, &k, i, 0.98 * t, 12));
            let above = abscissa(&with_pade_delay(&jac, &b, &k, i, 1.02 * t, 12));
            eprintln!(
                "{} {}: T = {t:.5} s at {:.4} rad/s; abscissa {below:+.5} at 0.98 T, {above:+.5} at 1.02 T",
                kind.name(),
                m.input,
                m.crossover.unwrap_or(f64::NAN)
            );
            assert!(
                below < 0.0 && above > 0.0,
                "{} {}: {below} {above}",
                kind.name(),
                m.input
            );
        }
    }
}

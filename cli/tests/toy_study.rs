//! The whole study path on the toy chain: runs, files, divergence handling.

use dynsurf::results::write_study;
use dynsurf_runtime::{ControllerKind, Scenario, Step, ToyChain, run_scenario, run_study};

fn toy_scenario() -> Scenario {
    let mut s = Scenario {
        name: "toy".into(),
        duration: 10.0,
        dt: 0.01,
        trim: [("a1".to_string(), 0.0), ("b1".to_string(), 0.0)].into(),
        ..Scenario::default()
    };
    s.reference.steps = [
        vec![Step {
            time: 0.0,
            amplitude: 1.0,
        }],
        vec![Step {
            time: 1.0,
            amplitude: -0.5,
        }],
    ];
    for f in &mut s.reference.prefilter {
        f.bandwidth = 1.0;
    }
    s.disturbance.amplitude = 0.5;
    s
}

#[test]
fn a_study_writes_its_files() {
    let study = run_study::<ToyChain, 6>(&toy_scenario(), ControllerKind::Dsc).expect("study");
    assert_eq!(study.comparison.len(), 3);
    assert!(study.toggled.summary.scenario.contains("disturbance on"));
    let dir = std::env::temp_dir().join(format!("dynsurf-toy-study-{}", std::process::id()));
    let files = write_study(&dir, &study).expect("write");
    let csv = std::fs::read_to_string(&files.csv).expect("csv");
    let header = csv.lines().next().unwrap_or_default();
    for col in [
        "t",
        "a1",
        "u1_demand",
        "a1_cmd",
        "w1_a1",
        "w3_b1",
        "z2_a1",
        "net3_weight_norm",
        "pitch_torque",
    ] {
        assert!(
            header.split(',').any(|c| c == col),
            "missing {col} in {header}"
        );
    }
    assert_eq!(csv.lines().count(), study.main.rows() + 1);
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&files.summary).expect("json"))
            .expect("parse");
    assert_eq!(summary["comparison"].as_array().map(Vec::len), Some(3));
    assert_eq!(summary["run"]["complete"], true);
    assert_eq!(summary["stability_conditions"]["satisfied"], true);
    for plot in &files.plots {
        let svg = std::fs::read_to_string(plot).expect("svg");
        assert!(
            svg.contains("<svg") && svg.contains("polyline"),
            "{}",
            plot.display()
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn divergence_stops_the_run_and_keeps_what_was_simulated() {
    // A huge step drives the chain out of its flight limits (the toy's: its envelope, +-10).
    let mut s = toy_scenario();
    s.reference.steps[0] = vec![Step {
        time: 0.0,
        amplitude: 40.0,
    }];
    let run = run_scenario::<ToyChain, 6>(&s, ControllerKind::FeedbackLinearization).expect("run");
    let summary = &run.summary;
    assert!(!summary.complete);
    let reason = summary.stop_reason.as_deref().unwrap_or_default();
    assert!(
        reason.starts_with("state `") && reason.contains("left the flight limits"),
        "{reason}"
    );
    assert!(summary.simulated_time > 0.0 && summary.simulated_time < s.duration);
    assert!(run.rows() > 1);
    assert!(summary.channels.iter().all(|c| c.settling_time.is_none()));
}

#[test]
fn a_slower_controller_holds_its_input_between_steps() {
    let mut s = toy_scenario();
    s.control_every = 5;
    s.record_every = 1;
    // A 0.05 s controller period: the default 0.02 s filters would be faster than the
    // controller samples them (the sampled loop is then unstable), so slow them to 0.05 s.
    s.dsc.tau = vec![0.05; 2];
    let run = run_scenario::<ToyChain, 6>(&s, ControllerKind::Dsc).expect("run");
    assert!(run.summary.complete, "{:?}", run.summary.stop_reason);
    assert_eq!(run.summary.control_steps, 1000 / 5 + 1);
    let u1 = run.column("u1").expect("u1");
    // Row 0 is the start; a later row records the input the plant received over the step
    // that ended there (the actuator's output), so rows 1..5 repeat the input decided at
    // t = 0, rows 6..10 the next (and so on), and the input does change.
    assert!(u1[1..].chunks(5).all(|c| c.iter().all(|v| *v == c[0])));
    assert!(u1.iter().any(|v| *v != u1[0]));
}

#[test]
fn actuator_limits_clip_and_count() {
    let mut s = toy_scenario();
    s.reference.steps[0] = vec![Step {
        time: 0.0,
        amplitude: 5.0,
    }];
    for f in &mut s.reference.prefilter {
        f.bandwidth = 5.0;
    }
    let run = run_scenario::<ToyChain, 6>(&s, ControllerKind::FeedbackLinearization).expect("run");
    let demand = run.column("u1_demand").expect("demand");
    let applied = run.column("u1").expect("u1");
    assert!(run.summary.saturated_steps[0] > 0, "{:?}", run.summary);
    assert!(applied.iter().all(|u| u.abs() <= 50.0));
    assert!(demand.iter().any(|u| u.abs() > 50.0));
}

//! `dynsurf export-fmu`: the archive it writes, what it refuses, how it writes, and the FMU
//! checked by FMPy against dynsurf's own open-loop trajectory.
//!
//! The FMPy test needs a Python with `fmpy`: `DYNSURF_PYTHON`, else the venv `.ci/run`
//! makes (`target/venv`, where it installs fmpy). Without one it says so and skips, unless
//! `DYNSURF_REQUIRE_FMPY=1` (set by `.ci/run`), where it fails.

use std::io::Read as _;
mod common;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use common::{dynsurf, scratch as dir};

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[track_caller]
fn export(model: &str, out: &Path) {
    let o = dynsurf(&["export-fmu", model, "-o", &out.to_string_lossy()]);
    assert!(o.status.success(), "{}", stderr(&o));
}

/// The entries of an archive, by name, in order.
fn entries(bytes: &[u8]) -> Vec<(String, Vec<u8>)> {
    let mut zip = zip::ZipArchive::new(std::io::Cursor::new(bytes)).expect("a zip archive");
    (0..zip.len())
        .map(|i| {
            let mut f = zip.by_index(i).expect("entry");
            let mut data = Vec::new();
            f.read_to_end(&mut data).expect("read entry");
            (f.name().expect("a UTF-8 name").to_string(), data)
        })
        .collect()
}

/// Checks that the C sources of an FMU's `files` compile without a warning under
/// `-std=c99 -Wall -Wextra -pedantic` (written into `dir`).
#[track_caller]
fn sources_compile_cleanly(files: &[(String, Vec<u8>)], dir: &Path) {
    let src = dir.join("sources");
    std::fs::create_dir_all(&src).expect("mkdir");
    for (name, bytes) in files {
        if let Some(file) = name.strip_prefix("sources/") {
            std::fs::write(src.join(file), bytes).expect("write a source");
        }
    }
    let cc = std::env::var("CC").unwrap_or_else(|_| "cc".into());
    let o = Command::new(&cc)
        .current_dir(&src)
        .args(["-std=c99", "-Wall", "-Wextra", "-pedantic", "-Werror"])
        .args(["-fsyntax-only", "fmu.c", "model.c"])
        .output()
        .expect("the C compiler runs");
    assert!(o.status.success(), "{}", stderr(&o));
}

#[test]
fn the_archive_holds_the_description_sources_and_binary_and_is_deterministic() {
    let d = dir("fmu_archive");
    let (a, b) = (d.join("winged_cone.fmu"), d.join("again.fmu"));
    export("winged_cone", &a);
    let first = std::fs::read(&a).expect("read");
    // Again over its own file, and under another name: the same bytes but the identifier.
    export("winged_cone", &a);
    assert_eq!(std::fs::read(&a).expect("read"), first, "byte-identical");
    export("winged_cone", &b);
    let names: Vec<String> = entries(&first).into_iter().map(|(n, _)| n).collect();
    assert_eq!(
        names,
        [
            "modelDescription.xml",
            "binaries/linux64/winged_cone.so",
            "sources/model.c",
            "sources/model.h",
            "sources/fmu_model.h",
            "sources/fmu.c",
            "sources/fmi2Functions.h",
            "sources/fmi2FunctionTypes.h",
            "sources/fmi2TypesPlatform.h",
        ]
    );
    let other: Vec<String> = entries(&std::fs::read(&b).expect("read"))
        .into_iter()
        .map(|(n, _)| n)
        .collect();
    assert_eq!(other[1], "binaries/linux64/again.so");
    sources_compile_cleanly(&entries(&first), &d);
    let xml = String::from_utf8(entries(&first)[0].1.clone()).expect("utf-8");
    for want in [
        "modelIdentifier=\"winged_cone\"",
        "providesDirectionalDerivative=\"true\"",
        // The state V is the output V; h_dot is an output of its own.
        "<ScalarVariable name=\"V\" valueReference=\"0\" description=\"Airspeed\" causality=\"output\" variability=\"continuous\" initial=\"exact\">\n      <Real unit=\"ft/s\" start=\"15060.0\" nominal=\"15060.0\"/>",
        "<ScalarVariable name=\"der(V)\" valueReference=\"7\" description=\"time derivative of V\" causality=\"local\" variability=\"continuous\">\n      <Real unit=\"ft/s/s\" derivative=\"1\"/>",
        "<ScalarVariable name=\"delta_e\" valueReference=\"15\" description=\"Elevator deflection\" causality=\"input\" variability=\"continuous\">\n      <Real unit=\"rad\" start=\"-0.0069454\"/>",
        "<ScalarVariable name=\"h_dot\" valueReference=\"16\" description=\"Climb rate\" causality=\"output\" variability=\"continuous\" initial=\"calculated\">\n      <Real unit=\"ft/s\"/>",
        "<ScalarVariable name=\"I_yy\" valueReference=\"18\" description=\"Pitch moment of inertia\" causality=\"parameter\" variability=\"fixed\" initial=\"exact\">\n      <Real unit=\"slug ft^2\" start=\"7000000.0\"/>",
        "<Unit name=\"slug ft^2\"/>",
        // h_dot = V sin(gamma) depends on V and gamma alone; der(h) likewise.
        "<Unknown index=\"17\" dependencies=\"1 2\"/>",
        "<Unknown index=\"10\" dependencies=\"1 2\"/>",
        // beta_dot' depends on beta, beta_dot and beta_c.
        "<Unknown index=\"14\" dependencies=\"6 7 15\"/>",
    ] {
        assert!(
            xml.contains(want),
            "modelDescription.xml lacks {want}:\n{xml}"
        );
    }
}

/// The functions of FMI 2.0 Model Exchange (the common ones and those of Model Exchange),
/// which an importing tool looks up in the binary.
const FMI2_MODEL_EXCHANGE: [&str; 35] = [
    "fmi2GetTypesPlatform",
    "fmi2GetVersion",
    "fmi2SetDebugLogging",
    "fmi2Instantiate",
    "fmi2FreeInstance",
    "fmi2SetupExperiment",
    "fmi2EnterInitializationMode",
    "fmi2ExitInitializationMode",
    "fmi2Terminate",
    "fmi2Reset",
    "fmi2GetReal",
    "fmi2GetInteger",
    "fmi2GetBoolean",
    "fmi2GetString",
    "fmi2SetReal",
    "fmi2SetInteger",
    "fmi2SetBoolean",
    "fmi2SetString",
    "fmi2GetFMUstate",
    "fmi2SetFMUstate",
    "fmi2FreeFMUstate",
    "fmi2SerializedFMUstateSize",
    "fmi2SerializeFMUstate",
    "fmi2DeSerializeFMUstate",
    "fmi2GetDirectionalDerivative",
    "fmi2EnterEventMode",
    "fmi2NewDiscreteStates",
    "fmi2EnterContinuousTimeMode",
    "fmi2CompletedIntegratorStep",
    "fmi2SetTime",
    "fmi2SetContinuousStates",
    "fmi2GetDerivatives",
    "fmi2GetEventIndicators",
    "fmi2GetContinuousStates",
    "fmi2GetNominalsOfContinuousStates",
];

#[test]
fn the_arms_fmu_has_its_units_parameters_structure_and_every_fmi_function() {
    let d = dir("fmu_arm");
    let fmu = d.join("arm.fmu");
    export("two_link_arm", &fmu);
    let files = entries(&std::fs::read(&fmu).expect("read"));
    let (_, binary) = files
        .iter()
        .find(|(n, _)| n == "binaries/linux64/arm.so")
        .expect("the binary, named after the identifier");
    assert!(binary.starts_with(b"\x7fELF"), "a shared library");
    // The binary defines every function of the standard, and nothing else.
    let so = d.join("arm.so");
    std::fs::write(&so, binary).expect("write the binary");
    let nm = Command::new("nm")
        .args(["-D", "--defined-only"])
        .arg(&so)
        .output()
        .expect("nm runs");
    assert!(nm.status.success(), "{}", stderr(&nm));
    let mut exported: Vec<String> = String::from_utf8_lossy(&nm.stdout)
        .lines()
        .filter(|l| l.contains(" T "))
        .filter_map(|l| l.split_whitespace().last().map(str::to_string))
        .collect();
    exported.sort();
    let mut want: Vec<String> = FMI2_MODEL_EXCHANGE.iter().map(|s| s.to_string()).collect();
    want.sort();
    assert_eq!(exported, want);
    sources_compile_cleanly(&files, &d);
    let xml = String::from_utf8(files[0].1.clone()).expect("utf-8");
    for want in [
        "modelName=\"two_link_arm\"",
        "modelIdentifier=\"arm\"",
        // q1 and q2 are the outputs of the same names.
        "<ScalarVariable name=\"q1\" valueReference=\"0\" description=\"Shoulder angle from the horizontal\" causality=\"output\" variability=\"continuous\" initial=\"exact\">\n      <Real unit=\"rad\" start=\"0.3\" nominal=\"0.3\"/>",
        // A nominal 0 takes the envelope's end as the scale.
        "<ScalarVariable name=\"dq1\" valueReference=\"2\" description=\"Shoulder rate\" causality=\"local\" variability=\"continuous\" initial=\"exact\">\n      <Real unit=\"rad/s\" start=\"0.0\" nominal=\"3.0\"/>",
        "<ScalarVariable name=\"der(dq1)\" valueReference=\"6\" description=\"time derivative of dq1\" causality=\"local\" variability=\"continuous\">\n      <Real unit=\"rad/s/s\" derivative=\"3\"/>",
        "<ScalarVariable name=\"tau1\" valueReference=\"8\" description=\"Shoulder torque\" causality=\"input\" variability=\"continuous\">\n      <Real unit=\"N m\" start=\"17.106773331850903\"/>",
        "<ScalarVariable name=\"g0\" valueReference=\"17\" description=\"Gravitational acceleration\" causality=\"parameter\" variability=\"fixed\" initial=\"exact\">\n      <Real unit=\"m/s^2\" start=\"9.81\"/>",
        "<Unit name=\"kg m^2\"/>",
        "<Outputs>\n      <Unknown index=\"1\" dependencies=\"1\"/>\n      <Unknown index=\"2\" dependencies=\"2\"/>\n    </Outputs>",
        // der(q1) = dq1; der(dq1) depends on every state and both torques.
        "<Unknown index=\"5\" dependencies=\"3\"/>",
        "<Unknown index=\"7\" dependencies=\"1 2 3 4 9 10\"/>",
    ] {
        assert!(
            xml.contains(want),
            "modelDescription.xml lacks {want}:\n{xml}"
        );
    }
    assert_eq!(xml.matches("<ScalarVariable ").count(), 4 + 4 + 2 + 8);
    assert_eq!(xml.matches("causality=\"output\"").count(), 2);
}

/// A model file without units, with a parameter derived from another.
const BARE: &str = "model! {\n    name = bare;\n    /// a\n    state a: \"\" = 0.5;\n    /// k\n    \
                    param k: \"\" = 2.0;\n    /// twice k\n    param k2: \"\" = 2.0 * k;\n    \
                    der a = -k2 * a;\n}\n";

#[test]
fn a_variable_without_a_unit_has_no_unit_attribute() {
    let d = dir("fmu_bare");
    let model = d.join("bare.rs");
    std::fs::write(&model, BARE).expect("write the model");
    let fmu = d.join("bare.fmu");
    export(&model.to_string_lossy(), &fmu);
    let files = entries(&std::fs::read(&fmu).expect("read"));
    // No input and no output: the C has empty arrays to avoid and loops to skip.
    sources_compile_cleanly(&files, &d);
    let xml = String::from_utf8(files[0].1.clone()).expect("utf-8");
    // FMI wants every unit defined, and "" is no unit's name (nor "/s" one).
    assert!(!xml.contains("unit="), "{xml}");
    assert!(!xml.contains("UnitDefinitions"), "{xml}");
    // The derived parameter is no variable: it follows k.
    assert!(xml.contains("<ScalarVariable name=\"k\" "), "{xml}");
    assert!(!xml.contains("name=\"k2\""), "{xml}");
}

#[test]
fn it_refuses_what_fmi_cannot_express_with_the_reason() {
    let d = dir("fmu_refusals");
    let model = |name: &str, output: &str| {
        let path = d.join(format!("{name}.rs"));
        let text = format!(
            "model! {{\n    name = m;\n    /// a\n    state a: \"1\" = 0.5;\n    /// w\n    \
             input w: \"1\" = 0.0;\n    /// k\n    param k: \"1\" = 2.0;\n    der a = -k * a + w;\n    \
             /// y\n    {output}\n}}\n"
        );
        std::fs::write(&path, text).expect("write the model");
        path.to_string_lossy().into_owned()
    };
    let cases = [
        (
            model("state_clash", "output a: \"1\" = 2.0 * a;"),
            "m.fmu",
            "error: output `a` has the name of the state `a` but another value: the variables \
             of an FMU have names of their own, so rename the output in the model file\n",
        ),
        (
            model("input_clash", "output w: \"1\" = w;"),
            "m.fmu",
            "error: output `w` has the name of the input `w` but another value: the variables \
             of an FMU have names of their own, so rename the output in the model file\n",
        ),
        (
            model("param_clash", "output k: \"1\" = a;"),
            "m.fmu",
            "error: output `k` has the name of the parameter `k` but another value: the \
             variables of an FMU have names of their own, so rename the output in the model file\n",
        ),
        (
            "winged_cone".to_string(),
            "winged-cone.fmu",
            "error: -o FOLDER/winged-cone.fmu: the FMU's name `winged-cone` is not a C \
             identifier (letters, digits and _, not starting with a digit): FMI 2.0 names the \
             binary and its functions after it\n",
        ),
        (
            "winged_cone".to_string(),
            "wc.zip",
            "error: -o FOLDER/wc.zip: an FMU is a file NAME.fmu (FMI 2.0 tools look for the \
             extension)\n",
        ),
    ];
    for (model, out, expect) in cases {
        let target = d.join(out);
        let o = dynsurf(&["export-fmu", &model, "-o", &target.to_string_lossy()]);
        assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
        assert_eq!(
            stderr(&o).replace(&d.to_string_lossy().into_owned(), "FOLDER"),
            expect
        );
        assert!(!target.exists(), "nothing is written");
    }
    // The same model with the output renamed is accepted.
    let fine = model("renamed", "output y: \"1\" = 2.0 * a;");
    export(&fine, &d.join("m.fmu"));
}

#[test]
fn it_writes_only_over_an_fmu_of_its_own_and_never_over_the_model() {
    let d = dir("fmu_writing");
    let target = d.join("mine.fmu");
    std::fs::write(&target, b"PK\x03\x04 somebody else's archive").expect("write");
    let o = dynsurf(&[
        "export-fmu",
        "two_link_arm",
        "-o",
        &target.to_string_lossy(),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert_eq!(
        stderr(&o),
        format!(
            "error: refusing to write {}: it exists and was not written by dynsurf; remove it or \
             choose another path\n",
            target.display()
        )
    );
    assert_eq!(
        std::fs::read(&target).expect("read"),
        b"PK\x03\x04 somebody else's archive",
        "left as it was"
    );
    // A model file named like an FMU is not overwritten by its own export.
    let model = d.join("m.fmu");
    let source = dynsurf_generated::model("two_link_arm")
        .expect("built in")
        .source;
    std::fs::write(&model, source).expect("write");
    let o = dynsurf(&[
        "export-fmu",
        &model.to_string_lossy(),
        "-o",
        &model.to_string_lossy(),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("it is the input"), "{}", stderr(&o));
    assert_eq!(std::fs::read_to_string(&model).expect("read"), source);
    // A folder in the way.
    let folder = d.join("folder.fmu");
    std::fs::create_dir_all(&folder).expect("mkdir");
    let o = dynsurf(&[
        "export-fmu",
        "two_link_arm",
        "-o",
        &folder.to_string_lossy(),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("it is a folder"), "{}", stderr(&o));
    // No temporary file is left beside the outputs.
    let left: Vec<String> = std::fs::read_dir(&d)
        .expect("list")
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".tmp"))
        .collect();
    assert!(left.is_empty(), "{left:?}");
}

#[test]
fn without_a_c_compiler_it_says_so_and_writes_nothing() {
    let d = dir("fmu_no_cc");
    let target = d.join("wc.fmu");
    let o = Command::new(env!("CARGO_BIN_EXE_dynsurf"))
        .args(["export-fmu", "winged_cone", "-o", &target.to_string_lossy()])
        .env("CC", d.join("no-such-cc"))
        .output()
        .expect("dynsurf runs");
    assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
    let e = stderr(&o).replace(&d.to_string_lossy().into_owned(), "FOLDER");
    assert!(
        e.starts_with("error: cannot run the C compiler `FOLDER/no-such-cc`: ")
            && e.ends_with(
                "(an FMU holds a binary compiled from its C source; set CC to a C99 compiler)\n"
            ),
        "{e}"
    );
    assert_eq!(
        std::fs::read_dir(&d).expect("list").count(),
        0,
        "nothing written"
    );
}

/// A Python with FMPy, or `None` after saying why (a failure when `DYNSURF_REQUIRE_FMPY=1`).
fn python_with_fmpy() -> Option<PathBuf> {
    let python = std::env::var_os("DYNSURF_PYTHON")
        .map(PathBuf::from)
        .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("../target/venv/bin/python"));
    let found = Command::new(&python)
        .args(["-c", "import fmpy"])
        .output()
        .is_ok_and(|o| o.status.success());
    if found {
        return Some(python);
    }
    let why = format!(
        "no Python with fmpy at {} (set DYNSURF_PYTHON, or `python3 -m venv target/venv && \
         target/venv/bin/pip install fmpy`)",
        python.display()
    );
    if std::env::var("DYNSURF_REQUIRE_FMPY").is_ok_and(|v| v == "1") {
        panic!("DYNSURF_REQUIRE_FMPY=1 but {why}");
    }
    eprintln!("skipped: {why}");
    None
}

/// `(t, x, dt)` to the state one step later.
type Step = Box<dyn Fn(f64, &[f64], f64) -> Vec<f64>>;

/// One step of length `dt` of dynsurf's own integrator for built-in model `name` with the
/// nominal input held: for the winged cone the simulator's plant (`dynsurf_runtime::Plant`,
/// classical RK4, nominal parameters, no disturbance), for another model the same RK4 over
/// its generated `dynamics`.
fn stepper(name: &str) -> Step {
    use dynsurf_generated::winged_cone as wc;
    use dynsurf_runtime::{PitchTorque, Plant, WINGED_CONE_NX, WingedCone};
    if name == "winged_cone" {
        let plant =
            Plant::<WingedCone, WINGED_CONE_NX>::new(wc::Params::default(), PitchTorque::default());
        return Box::new(move |t, x, dt| {
            let x: [f64; WINGED_CONE_NX] = x.try_into().expect("the winged cone's states");
            plant.step(t, &x, &wc::U_NOMINAL, dt).to_vec()
        });
    }
    let m = dynsurf_generated::model(name).expect("built in");
    let f = m.function("dynamics").expect("dynamics");
    let rate = move |x: &[f64]| {
        let mut dx = vec![0.0; x.len()];
        (f.eval)(x, m.u_nominal, m.params_nominal, &mut dx);
        dx
    };
    Box::new(move |_, x, dt| {
        let axpy =
            |s: f64, k: &[f64]| -> Vec<f64> { x.iter().zip(k).map(|(a, k)| a + s * k).collect() };
        let k1 = rate(x);
        let k2 = rate(&axpy(0.5 * dt, &k1));
        let k3 = rate(&axpy(0.5 * dt, &k2));
        let k4 = rate(&axpy(dt, &k3));
        (0..x.len())
            .map(|i| x[i] + dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]))
            .collect()
    })
}

/// dynsurf's open-loop trajectory of built-in model `name` from `x0` (see [`stepper`]) at
/// `dt`, sampled every `every` steps, as CSV (`time` and one column per state).
fn reference(name: &str, x0: &[f64], stop: f64, dt: f64, every: usize) -> String {
    let m = dynsurf_generated::model(name).expect("built in");
    let step = stepper(name);
    let mut csv = format!("time,{}\n", m.state_names.join(","));
    let mut x = x0.to_vec();
    let steps = (stop / dt).round() as usize;
    for n in 0..=steps {
        let t = n as f64 * dt;
        if n % every == 0 {
            let row: Vec<String> = x.iter().map(|v| format!("{v:e}")).collect();
            csv.push_str(&format!("{t:e},{}\n", row.join(",")));
        }
        if n < steps {
            x = step(t, &x, dt);
        }
    }
    csv
}

/// Exports `name`, checks it with FMPy against [`reference`] at CVode's relative
/// tolerance `rtol` and returns FMPy's report.
fn fmpy_check(
    python: &Path,
    name: &str,
    start: &[(&str, f64)],
    stop: f64,
    rtol: f64,
) -> serde_json::Value {
    let d = dir(&format!("fmu_fmpy_{name}_{rtol:e}"));
    let fmu = d.join(format!("{name}.fmu"));
    export(name, &fmu);
    let m = dynsurf_generated::model(name).expect("built in");
    let mut x0 = m.x_nominal.to_vec();
    for (state, value) in start {
        let i = m
            .state_names
            .iter()
            .position(|n| n == state)
            .expect("a state");
        x0[i] = *value;
    }
    let csv = d.join("reference.csv");
    std::fs::write(&csv, reference(name, &x0, stop, 1e-4, 100)).expect("write the reference");
    let starts: serde_json::Map<String, serde_json::Value> = start
        .iter()
        .map(|(n, v)| (n.to_string(), (*v).into()))
        .collect();
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fmu_fmpy.py");
    let o = Command::new(python)
        .arg(&script)
        .arg(&fmu)
        .arg(&csv)
        .arg(stop.to_string())
        .arg(rtol.to_string())
        .arg(serde_json::Value::Object(starts).to_string())
        .output()
        .expect("python runs");
    let report: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap_or_else(|e| {
        panic!(
            "FMPy's check gave no report ({e}):\n{}\n{}",
            String::from_utf8_lossy(&o.stdout),
            stderr(&o)
        )
    });
    eprintln!("{name}, rtol {rtol:e}: {report}");
    assert!(o.status.success(), "{report}\n{}", stderr(&o));
    assert_eq!(report["problems"], serde_json::json!([]), "{report}");
    assert_eq!(report["simulated_to"].as_f64(), Some(stop), "{report}");
    // The trajectory moves: a state that stayed at its start would be off by the excursion.
    let excursion = report["excursion_over_nominal"]
        .as_object()
        .expect("an object")
        .values()
        .filter_map(|v| v.as_f64())
        .fold(0.0, f64::max);
    assert!(
        excursion > 1e3 * worst(&report),
        "{name}: the run moves too little to tell ({excursion:e} of the nominal): {report}"
    );
    let dd = report["directional_vs_central_differences"]
        .as_f64()
        .expect("a number");
    assert!(dd < 1e-6, "{name}: {report}");
    report
}

fn worst(report: &serde_json::Value) -> f64 {
    report["worst_error_over_nominal"]
        .as_f64()
        .expect("a number")
}

#[test]
fn fmpy_takes_a_model_file_without_units_and_a_parameter_set_before_initialization() {
    let Some(python) = python_with_fmpy() else {
        return;
    };
    let d = dir("fmu_fmpy_bare");
    let model = d.join("bare.rs");
    std::fs::write(&model, BARE).expect("write the model");
    let fmu = d.join("bare.fmu");
    export(&model.to_string_lossy(), &fmu);
    // a' = -2 k a from a = 0.5: a(1) = 0.5 exp(-2 k), with k = 2 (nominal) and k = 1 (set);
    // the derived k2 follows k.
    let script = "import json, sys\n\
        from fmpy import simulate_fmu\n\
        from fmpy.validation import validate_fmu\n\
        f = sys.argv[1]\n\
        run = lambda sv: float(simulate_fmu(f, relative_tolerance=1e-10, stop_time=1.0, \
        start_values=sv)['a'][-1])\n\
        print(json.dumps({'problems': validate_fmu(f), 'nominal': run({}), 'k1': run({'k': 1.0})}))\n";
    let o = Command::new(&python)
        .args(["-c", script])
        .arg(&fmu)
        .output()
        .expect("python runs");
    assert!(o.status.success(), "{}", stderr(&o));
    let report: serde_json::Value = serde_json::from_slice(&o.stdout).expect("a report");
    assert_eq!(report["problems"], serde_json::json!([]), "{report}");
    for (key, k) in [("nominal", 2.0), ("k1", 1.0)] {
        let a = report[key].as_f64().expect("a number");
        let exact = 0.5 * (-2.0_f64 * k).exp();
        assert!(
            ((a - exact) / exact).abs() < 1e-7,
            "a(1) = {a} with k = {k}, exactly {exact}: {report}"
        );
    }
}

#[test]
fn the_fmu_reports_a_value_outside_the_domain_and_a_misplaced_call_as_errors() {
    let Some(python) = python_with_fmpy() else {
        return;
    };
    let d = dir("fmu_fmpy_errors");
    let fmu = d.join("wc.fmu");
    export("winged_cone", &fmu);
    // Through FMPy's bindings, whose logger prints `[ERROR] message`: setting der(V)
    // (value reference 7), then the derivatives at V = 0, where der(gamma) divides by V.
    let script = "import ctypes, sys\n\
        import numpy as np\n\
        from fmpy import extract, read_model_description\n\
        from fmpy.fmi2 import FMU2Model\n\
        f = sys.argv[1]\n\
        md = read_model_description(f)\n\
        fmu = FMU2Model(guid=md.guid, unzipDirectory=extract(f), \
        modelIdentifier=md.modelExchange.modelIdentifier, instanceName='edge')\n\
        fmu.instantiate()\n\
        fmu.setupExperiment(startTime=0.0)\n\
        try:\n    fmu.setReal([7], [1.0])\n    print('set')\n\
        except Exception as e:\n    print('refused:', e)\n\
        fmu.setReal([0], [0.0])\n\
        fmu.enterInitializationMode()\n\
        fmu.exitInitializationMode()\n\
        fmu.enterContinuousTimeMode()\n\
        dx = np.zeros(7)\n\
        try:\n    fmu.getDerivatives(dx.ctypes.data_as(ctypes.POINTER(ctypes.c_double)), 7)\n    \
        print('derivatives', dx)\n\
        except Exception as e:\n    print('refused:', e)\n";
    let o = Command::new(&python)
        .args(["-c", script])
        .arg(&fmu)
        .output()
        .expect("python runs");
    assert!(o.status.success(), "{}", stderr(&o));
    let out = String::from_utf8_lossy(&o.stdout).into_owned();
    let lines: Vec<&str> = out.lines().collect();
    assert_eq!(lines.len(), 4, "{out}");
    assert_eq!(
        lines[0],
        "[ERROR] fmi2SetReal: der(V) is calculated, it cannot be set"
    );
    assert_eq!(
        lines[1],
        "refused: fmi2SetReal failed with status 3 (error)."
    );
    // printf writes NaN as `nan` or `-nan`.
    assert!(
        lines[2].starts_with("[ERROR] der(gamma) is ")
            && lines[2].ends_with("nan at t = 0: the state is outside the model's domain"),
        "{out}"
    );
    assert_eq!(
        lines[3],
        "refused: fmi2GetDerivatives failed with status 3 (error)."
    );
}

#[test]
fn fmpy_validates_the_fmus_and_cvode_reproduces_dynsurfs_open_loop() {
    let Some(python) = python_with_fmpy() else {
        return;
    };
    // The winged cone for 7 s from alpha 0.002 rad above trim and the throttle at 0.2
    // (trim 0.176), the trim inputs held: open loop it pitches up, alpha reaching 0.138 rad
    // (envelope 0.15), V, gamma, q, beta and beta_dot moving with it. The arm for 1 s from a
    // pose away from its equilibrium, so that it swings.
    for (name, start, stop) in [
        (
            "winged_cone",
            vec![("alpha", 0.0332267), ("beta", 0.2)],
            7.0,
        ),
        ("two_link_arm", vec![("q1", 0.9), ("dq2", 1.0)], 1.0),
    ] {
        // FMPy's CVode takes absolute tolerances rtol times each state's nominal, so the
        // errors are measured on that scale. They are the integrator's: they shrink with its
        // tolerance (measured: winged cone 2.58e-8 at 1e-10, 9.09e-10 at 1e-12; arm 2.04e-7
        // and 4.33e-9), to well below 1e-7 at 1e-12.
        let coarse = worst(&fmpy_check(&python, name, &start, stop, 1e-10));
        let fine = worst(&fmpy_check(&python, name, &start, stop, 1e-12));
        assert!(fine < 1e-7, "{name}: {fine:e} of the nominal at rtol 1e-12");
        assert!(
            coarse > 10.0 * fine,
            "{name}: the gap does not shrink with the tolerance ({coarse:e} at 1e-10, {fine:e} at 1e-12)"
        );
    }
}

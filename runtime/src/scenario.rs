//! Scenarios: the built-in ones and users' TOML files, as data. The built-in scenarios are
//! the TOML files of `runtime/scenarios/builtin/`, compiled in; a user's file is read by the
//! caller (the `dynsurf` crate) and handed over as text ([`Scenario::from_file_text`]).
//!
//! A scenario file may give any subset of the fields below; every missing field takes the
//! value of its model's base scenario ([`Scenario::model_base`]: `xu2004` for the winged cone,
//! US customary units; `arm-step` for the two-link arm, SI), and an unknown field is an error
//! that names it. `runtime/scenarios/example.toml` spells out every field (it is the
//! built-in `xu2004-dist-unc`); in short:
//!
//! ```toml
//! name = "my-run"
//! duration = 100.0          # s
//! dt = 0.001                # plant RK4 step (s)
//! control_every = 1         # controller period in plant steps
//! record_every = 10         # a time-series row every this many plant steps
//!
//! [trim]                    # states held by the trim (name = value); the rest are solved
//! V = 15060.0
//! h = 110000.0
//! gamma = 0.0
//!
//! [reference]
//! hold_gain = 0.5           # k_H of H_dot_r = H_dot_d + k_H (H_d - h), 1/s
//! prefilter = [{ order = 3, bandwidth = 0.3 }, { order = 4, bandwidth = 0.3 }]
//! steps = [[{ time = 0.0, amplitude = 100.0 }], [{ time = 0.0, amplitude = 2000.0 }]]
//! settle_tolerance = [1.0, 10.0]
//!
//! [disturbance]             # pitch torque amplitude sin(frequency t), lbf ft
//! enabled = true
//!
//! [uncertainty]             # plant changes by the model's parameter names (controller: nominal)
//! k_L = 0.8                 # a bare number scales the parameter
//! k_D = 1.2
//! I_yy = { scale = 1.0, offset = 1.0e5 }   # scale, then add (in the parameter's unit)
//!
//! [envelope]                # per-state [lo, hi] replacing the model's envelope
//! V = [5000.0, 16000.0]
//!
//! [dsc]                     # see DscConfig
//! k = [3.0, 3.0, 3.0]
//!
//! [feedback]                # see FeedbackConfig
//! lambda = 3.0
//! ```

use crate::actuator::ActuatorSettings;
use crate::dsc::DscConfig;
use crate::feedback::FeedbackConfig;
use crate::model::{ControlModel, NU, NY, Uncertainty};
use crate::plant::PitchTorque;
use crate::rbf::{InputNormalisation, NetworkConfig};
use crate::reference::{Prefilter, Step};
use crate::sensors::SensorSettings;
use crate::validate::{self, BadValue};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::Path;

/// Why a scenario could not be loaded.
#[derive(Debug, thiserror::Error)]
pub enum ScenarioError {
    /// The file is not a valid scenario (the message names an unknown field).
    #[error("invalid scenario file {path}: {message}")]
    Parse {
        /// The file.
        path: String,
        /// The parser's message.
        message: String,
    },
    /// A field has a value the run cannot use.
    #[error("invalid scenario `{scenario}`: {message}")]
    Invalid {
        /// The scenario.
        scenario: String,
        /// What is wrong.
        message: String,
    },
    /// A key of a scenario file has a value the run cannot use (see [`crate::validate`]).
    #[error("invalid scenario file {path}: {bad}")]
    InvalidValue {
        /// The file.
        path: String,
        /// The key, its value and its rule.
        bad: BadValue,
    },
}

/// The reference part of a scenario.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ReferenceSpec {
    /// `k_H` of the climb-rate law (1/s).
    pub hold_gain: f64,
    /// Prefilter of each channel.
    pub prefilter: [Prefilter; NY],
    /// Steps of each channel.
    pub steps: [Vec<Step>; NY],
    /// Settling tolerance of each channel.
    pub settle_tolerance: [f64; NY],
}

impl Default for ReferenceSpec {
    /// `xu2004`: +100 ft/s and +2000 ft at t = 0 through `(0.3/(s+0.3))^3` and `(0.3/(s+0.3))^4`
    /// (DESIGN.md section 8: the orders are the least that keep `y_r'` and the next derivative,
    /// which `z2'` carries, continuous), and `k_H = 0.5` 1/s. With the climb rate tracked,
    /// the altitude error obeys `e_h' = -k_H e_h + (climb-rate error)`: a 2 s time constant,
    /// six times slower than the inner loop's poles near -3 1/s (k_i = 3) and faster than the
    /// prefilter, so the altitude loop neither fights the DSC nor lags the command.
    fn default() -> Self {
        Self {
            hold_gain: 0.5,
            prefilter: [
                Prefilter {
                    order: 3,
                    bandwidth: 0.3,
                },
                Prefilter {
                    order: 4,
                    bandwidth: 0.3,
                },
            ],
            steps: [
                vec![Step {
                    time: 0.0,
                    amplitude: 100.0,
                }],
                vec![Step {
                    time: 0.0,
                    amplitude: 2000.0,
                }],
            ],
            settle_tolerance: [1.0, 10.0],
        }
    }
}

/// A scenario (see the module docs for the file format).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Scenario {
    /// Name, for reports.
    pub name: String,
    /// Length of the run (s).
    pub duration: f64,
    /// Plant step (s).
    pub dt: f64,
    /// Controller period, in plant steps.
    pub control_every: usize,
    /// Time-series row interval, in plant steps.
    pub record_every: usize,
    /// States held by the trim.
    pub trim: BTreeMap<String, f64>,
    /// The reference.
    pub reference: ReferenceSpec,
    /// The pitch torque.
    pub disturbance: PitchTorque,
    /// Plant parameter changes, keyed by the model's parameter names (or its aliases);
    /// checked against the model when the run is set up.
    pub uncertainty: Uncertainty,
    /// A gain on each input's deviation from the trim input, applied by the plant (1 is
    /// nominal): a loss of actuator effectiveness, as a gain margin measures it.
    pub input_gain: [f64; NY],
    /// Envelope overrides, per state name: the verification envelope the trim must lie in.
    pub envelope: BTreeMap<String, [f64; 2]>,
    /// Flight-limit overrides, per state name: leaving the flight limits stops a run (the
    /// model's are [`crate::ControlModel::flight_limits`]).
    pub flight_limits: BTreeMap<String, [f64; 2]>,
    /// The actuators: the model's, changed per input, or switched off.
    pub actuators: ActuatorSettings,
    /// Sensor noise and bias on the measured states.
    pub sensors: SensorSettings,
    /// Start an uncertain run (any `[uncertainty]` factor off nominal) from the perturbed
    /// plant's own trim at the scenario's trim values, not from the nominal model's trim
    /// (default true). From its own trim the plant starts in equilibrium, so the run measures
    /// the response to the command under the uncertainty, as the paper's uncertain cases do;
    /// from the nominal trim it starts with the trim error as an upset on top (set false to
    /// study that). When the perturbed plant has no trim inside the envelope and the declared
    /// input range, the run starts from the nominal trim and its summary says so.
    pub start_from_plant_trim: bool,
    /// DSC gains and networks.
    pub dsc: DscConfig,
    /// Feedback-linearization gains.
    pub feedback: FeedbackConfig,
}

impl Default for Scenario {
    fn default() -> Self {
        Self {
            name: "xu2004".into(),
            duration: 100.0,
            dt: 0.001,
            control_every: 1,
            record_every: 10,
            trim: BTreeMap::from([
                ("V".into(), 15060.0),
                ("h".into(), 110_000.0),
                ("gamma".into(), 0.0),
            ]),
            reference: ReferenceSpec::default(),
            disturbance: PitchTorque::default(),
            uncertainty: Uncertainty::default(),
            input_gain: [1.0; NY],
            envelope: BTreeMap::new(),
            flight_limits: BTreeMap::new(),
            actuators: ActuatorSettings::default(),
            sensors: SensorSettings::default(),
            start_from_plant_trim: true,
            dsc: DscConfig::default(),
            feedback: FeedbackConfig::default(),
        }
    }
}

/// A built-in scenario: its name, the model it is written for, the built-in scenario its
/// file starts from (`None`: the defaults, `xu2004`), and its file of
/// `runtime/scenarios/builtin/`.
struct Builtin {
    name: &'static str,
    model: &'static str,
    base: Option<&'static str>,
    text: &'static str,
}

const fn cone(name: &'static str, text: &'static str) -> Builtin {
    Builtin {
        name,
        model: "winged_cone",
        base: None,
        text,
    }
}

/// A scenario of the two-link arm; every file but `arm-step` starts from `arm-step`.
const fn arm(name: &'static str, base: Option<&'static str>, text: &'static str) -> Builtin {
    Builtin {
        name,
        model: "two_link_arm",
        base,
        text,
    }
}

/// The built-in scenarios, in the order `--help` lists them. The first of a model without a
/// base is that model's base: a scenario file for the model starts from it
/// ([`Scenario::model_base`]).
const BUILTIN_FILES: [Builtin; 12] = [
    cone("xu2004", include_str!("../scenarios/builtin/xu2004.toml")),
    cone(
        "xu2004-dist",
        include_str!("../scenarios/builtin/xu2004-dist.toml"),
    ),
    cone(
        "xu2004-unc",
        include_str!("../scenarios/builtin/xu2004-unc.toml"),
    ),
    cone(
        "xu2004-dist-unc",
        include_str!("../scenarios/builtin/xu2004-dist-unc.toml"),
    ),
    cone("paper", include_str!("../scenarios/builtin/paper.toml")),
    cone(
        "paper-dist",
        include_str!("../scenarios/builtin/paper-dist.toml"),
    ),
    cone(
        "paper-unc",
        include_str!("../scenarios/builtin/paper-unc.toml"),
    ),
    cone(
        "paper-dist-unc",
        include_str!("../scenarios/builtin/paper-dist-unc.toml"),
    ),
    arm(
        "arm-step",
        None,
        include_str!("../scenarios/builtin/arm-step.toml"),
    ),
    arm(
        "arm-step-dist",
        Some("arm-step"),
        include_str!("../scenarios/builtin/arm-step-dist.toml"),
    ),
    arm(
        "arm-step-unc",
        Some("arm-step"),
        include_str!("../scenarios/builtin/arm-step-unc.toml"),
    ),
    arm(
        "arm-step-dist-unc",
        Some("arm-step"),
        include_str!("../scenarios/builtin/arm-step-dist-unc.toml"),
    ),
];

/// The built-in scenario names.
pub const BUILTIN_SCENARIOS: [&str; 12] = {
    let mut names = [""; 12];
    let mut i = 0;
    while i < names.len() {
        names[i] = BUILTIN_FILES[i].name;
        i += 1;
    }
    names
};

/// `own`'s values laid over `base` (both a scenario as JSON) at the keys the TOML table
/// `given` names: a table the text gives merges key by key, every other value (a number, a
/// string, an array) replaces the base's. JSON, not `toml::Value`, carries the values, since
/// it holds every `u64` (a worst-case file's drawn sensor seed is above `i64::MAX`).
fn overlay(base: &mut serde_json::Value, own: &serde_json::Value, given: &toml::de::DeTable) {
    for (key, value) in given {
        let key = key.get_ref().as_ref();
        let Some(own) = own.get(key) else { continue };
        match (value.get_ref(), base.get_mut(key)) {
            (toml::de::DeValue::Table(sub), Some(b @ serde_json::Value::Object(_))) => {
                overlay(b, own, sub);
            }
            _ => {
                if let Some(map) = base.as_object_mut() {
                    map.insert(key.to_string(), own.clone());
                }
            }
        }
    }
}

/// The `step` scenario's adaptation gain per rad/s of its bandwidth, chosen on the quadruple
/// tank's closed loop linearised at its trim: at 4 the least-damped mode has damping 0.41 and
/// the phase margin is 44 deg (1 gives 0.80 and 71 deg, 10 gives 0.27 and 30 deg), and below
/// about 4 the DSC no longer holds `step-dist`'s disturbance within its tolerance.
const GAMMA_PER_BANDWIDTH: f64 = 4.0;

/// The scenario every model controlled from its model file has ([`Scenario::step_for`]);
/// with the suffix `-dist`, the same with its disturbance on.
pub const STEP_SCENARIOS: [&str; 2] = ["step", "step-dist"];

impl Scenario {
    /// The scenario `step` (`step-dist` with `disturbance`) of a model controlled from its
    /// model file, made from its control facts ([`ControlModel::STEP`]): from the trim at the
    /// nominal state, a step of each output by `STEP` at `t = 1/w` through prefilters of order
    /// `r + 1` and bandwidth `w`, for `20/w`. Every time scale follows `w`: the DSC's
    /// `k = 7.5 w`, `tau = 0.02 / w` and `eps = 0.1`, feedback linearization's `lambda = 7.5 w`,
    /// the RK4 step `0.002 / w` (a tenth of `tau`), the disturbance (0.25 % of the range of
    /// the input it adds to, at `w` rad/s); these are the arm's tuned `arm-step` values at its
    /// `w = 2` rad/s (its disturbance, 0.3 N m, is at 2 pi rad/s: at `pi w` the derived arm
    /// scenario kept an elbow oscillation just above its tolerance with every controller). The networks see their input scaled so that each output's move runs from
    /// 0 to 1 (and its rate by `step w`), with three nodes along it and adaptation gain
    /// `Gamma = 4 w`. `None` for a model with scenarios of its own only.
    pub fn step_for<M: ControlModel<NX>, const NX: usize>(disturbance: bool) -> Option<Self> {
        let (step, w) = M::STEP?;
        let r = M::RELATIVE_DEGREE;
        let held = (0..NX).filter(|i| !M::TRIM_FREE.contains(i));
        let trim = held
            .map(|i| (M::STATE_NAMES[i].to_string(), M::X_NOMINAL[i]))
            .collect();
        // The outputs at the nominal state, where the move starts.
        let y0 = M::transform(&M::X_NOMINAL, &M::Params::default())[0];
        let unit = |k: usize| if step[k] == 0.0 { 1.0 } else { step[k] };
        // The last two entries: declared states about their nominal value over their envelope
        // width (1 without an envelope), else the outputs' rates over `step w`.
        let [(o4, s4), (o5, s5)] = match M::NETWORK_STATES {
            Some(states) => states.map(|i| {
                let width = M::X_MAX[i] - M::X_MIN[i];
                let width = if width.is_finite() { width } else { 1.0 };
                (M::X_NOMINAL[i], 1.0 / width)
            }),
            None => [(0.0, 1.0 / (unit(0) * w)), (0.0, 1.0 / (unit(1) * w))],
        };
        let normalisation = InputNormalisation {
            offset: [y0[0], y0[1], y0[0], y0[1], o4, o5],
            scale: [
                1.0 / unit(0),
                1.0 / unit(1),
                1.0 / unit(0),
                1.0 / unit(1),
                s4,
                s5,
            ],
        };
        let network = NetworkConfig {
            nodes: 3,
            centre: [0.5, 0.5, 0.5, 0.5, 0.0, 0.0],
            spread: [0.5, 0.5, 0.5, 0.5, 0.0, 0.0],
            centres: None,
            width: 2.0,
            gamma: GAMMA_PER_BANDWIDTH * w,
            eta: 0.05,
            max_weight_norm: crate::rbf::DEFAULT_MAX_WEIGHT_NORM,
        };
        // The range of the input the disturbance adds to, else the narrowest (the disturbance's
        // amplitude is 1/400 of it: the arm's 0.3 N m of its 120 N m).
        let width = |i: usize| M::U_MAX[i] - M::U_MIN[i];
        let range = match M::DISTURBANCE_INPUT {
            Some(k) => width(k),
            None => (0..NU).map(width).fold(f64::INFINITY, f64::min),
        };
        let prefilter = Prefilter {
            order: r as u32 + 1,
            bandwidth: w,
        };
        let name = if disturbance {
            STEP_SCENARIOS[1]
        } else {
            STEP_SCENARIOS[0]
        };
        Some(Self {
            name: name.to_string(),
            duration: 20.0 / w,
            dt: 0.002 / w,
            control_every: 1,
            record_every: 10,
            trim,
            reference: ReferenceSpec {
                hold_gain: 0.5,
                prefilter: [prefilter; NY],
                steps: std::array::from_fn(|k| {
                    vec![Step {
                        time: 1.0 / w,
                        amplitude: step[k],
                    }]
                }),
                settle_tolerance: std::array::from_fn(|k| unit(k).abs() / 50.0),
            },
            disturbance: PitchTorque {
                enabled: disturbance,
                amplitude: if range.is_finite() {
                    0.0025 * range
                } else {
                    0.0
                },
                frequency: w,
            },
            dsc: DscConfig {
                k: vec![7.5 * w; r],
                tau: vec![0.02 / w; r.saturating_sub(1)],
                eps: vec![0.1; r],
                networks: vec![network; r],
                normalisation,
                ..DscConfig::default()
            },
            feedback: FeedbackConfig {
                lambda: 7.5 * w,
                ..FeedbackConfig::default()
            },
            // No uncertainty, input gain, envelope or limit override; the model's actuators.
            ..Self::default()
        })
    }

    /// A built-in scenario by name, from its TOML file in `runtime/scenarios/builtin/`
    /// (compiled in):
    /// - `xu2004`: trim at 15060 ft/s and 110000 ft, steps of +100 ft/s and +2000 ft at t = 0;
    /// - `paper`: the paper's Section 5 in ft: trim at 2100 m/s = 6889.8 ft/s and
    ///   27 km = 88582.7 ft, steps of 30 m/s = 98.43 ft/s and 60 m = 196.85 ft; the velocity
    ///   envelope is widened to [5000, 16000] ft/s because this trim lies below the model's
    ///   verification envelope;
    /// - suffix `-dist`: the paper's pitch torque on; `-unc`: -20 % lift (`k_L`), +20 % drag (`k_D`);
    ///   `-dist-unc`: both.
    /// - `arm-step` (two-link arm): joint-angle steps of +0.5 rad (shoulder) and -0.4 rad
    ///   (elbow) at t = 0.5 s from the pose q = (0.3, 0.6) rad; suffix `-dist`: a shoulder
    ///   torque of 0.3 sin(2 pi t) N m; `-unc`: a payload, +30 % forearm mass `m2` and +10 % `lc2`.
    pub fn builtin(name: &str) -> Option<Self> {
        let b = BUILTIN_FILES.iter().find(|b| b.name == name)?;
        let base = match b.base {
            Some(base) => Self::builtin(base)?,
            None => Self::default(),
        };
        // Every built-in file parses and validates (tested in `every_builtin_loads`).
        Self::from_toml_over(b.text, name, &base).ok()
    }

    /// The TOML text of a built-in scenario, as compiled in.
    pub fn builtin_text(name: &str) -> Option<&'static str> {
        BUILTIN_FILES
            .iter()
            .find(|b| b.name == name)
            .map(|b| b.text)
    }

    /// The model a built-in scenario is written for (`winged_cone`, `two_link_arm`).
    pub fn builtin_model(name: &str) -> Option<&'static str> {
        BUILTIN_FILES
            .iter()
            .find(|b| b.name == name)
            .map(|b| b.model)
    }

    /// The built-in scenarios of `model`, in order.
    pub fn builtins_of(model: &str) -> Vec<&'static str> {
        BUILTIN_FILES
            .iter()
            .filter(|b| b.model == model)
            .map(|b| b.name)
            .collect()
    }

    /// The scenario a file for `model` starts from: its first built-in scenario without a
    /// base (`xu2004` for the winged cone, `arm-step` for the arm); the defaults (`xu2004`)
    /// for a model without built-in scenarios.
    pub fn model_base(model: &str) -> Self {
        BUILTIN_FILES
            .iter()
            .find(|b| b.model == model && b.base.is_none())
            .and_then(|b| Self::builtin(b.name))
            .unwrap_or_default()
    }

    /// Parses a scenario from TOML text over `base`: every key the text leaves out keeps
    /// `base`'s value (tables merge key by key, any other value replaces). The text is
    /// parsed over the defaults first, so that its errors point into it.
    pub fn from_toml_over(
        text: &str,
        origin: &str,
        base: &Scenario,
    ) -> Result<Self, ScenarioError> {
        let own = Self::from_toml(text, origin)?;
        if *base == Self::default() {
            return Ok(own);
        }
        let internal = |message: String| ScenarioError::Parse {
            path: origin.to_string(),
            message,
        };
        let given = toml::de::DeTable::parse(text).map_err(|e| internal(e.to_string()))?;
        let json = |s: &Scenario| {
            serde_json::to_value(s).map_err(|e| internal(format!("the scenario as data: {e}")))
        };
        let mut merged = json(base)?;
        overlay(&mut merged, &json(&own)?, given.get_ref());
        // A number that JSON cannot carry (an infinite one) fails here; the defaults' parse
        // above already holds every other rule of the file.
        serde_json::from_value(merged).map_err(|e| {
            internal(format!(
                "{e} (a scenario over a model's base scenario takes finite numbers only)"
            ))
        })
    }

    /// Parses a scenario from TOML text; `origin` names the source in errors.
    pub fn from_toml(text: &str, origin: &str) -> Result<Self, ScenarioError> {
        toml::from_str(text).map_err(|e| ScenarioError::Parse {
            path: origin.to_string(),
            message: validate::toml_message(text, &e),
        })
    }

    /// A scenario from the text of the user's file at `path` (read by the caller; the runtime
    /// reads no file). Its name defaults to the file stem, made a safe name by
    /// [`validate::sanitise_name`]. Every number of the file is checked
    /// ([`validate::check_scenario`]), and a `name` it gives must be a safe name
    /// ([`validate::check_name`]); errors name `path`.
    pub fn from_file_text(text: &str, path: &Path) -> Result<Self, ScenarioError> {
        Self::from_file_text_over(text, path, &Self::default())
    }

    /// [`Scenario::from_file_text`] for a file whose missing keys take the values of `base`
    /// (a model's [`Scenario::model_base`]) instead of the defaults.
    pub fn from_file_text_over(
        text: &str,
        path: &Path,
        base: &Scenario,
    ) -> Result<Self, ScenarioError> {
        let origin = path.display().to_string();
        let mut s = Self::from_toml_over(text, &origin, base)?;
        let invalid = |bad| ScenarioError::InvalidValue {
            path: origin.clone(),
            bad,
        };
        let names_itself = text
            .parse::<toml::Table>()
            .is_ok_and(|t| t.contains_key("name"));
        if names_itself {
            validate::check_name(&s.name)
                .map_err(|rule| invalid(BadValue::new("name", format!("{:?}", s.name), rule)))?;
        } else {
            s.name = validate::sanitise_name(
                &path
                    .file_stem()
                    .map(|f| f.to_string_lossy().into_owned())
                    .unwrap_or_default(),
            );
        }
        validate::check_scenario(&s).map_err(invalid)?;
        Ok(s)
    }

    /// Checks the values a run cannot use: every number finite and in its range, and the
    /// sizes within the limits of [`crate::validate`].
    pub fn validate(&self) -> Result<(), ScenarioError> {
        validate::check_scenario(self).map_err(|bad| ScenarioError::Invalid {
            scenario: self.name.clone(),
            message: bad.to_string(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::ChangeKind;

    #[test]
    fn a_file_over_a_base_keeps_what_it_leaves_out() {
        let base = Scenario::builtin("arm-step").expect("arm-step");
        let text = "duration = 2.0\n[sensors]\nseed = 11867511765133525639\n\
                    [dsc]\nk = [10.0, 12.0]\n[uncertainty]\nm2 = 1.2\n";
        let s = Scenario::from_toml_over(text, "t.toml", &base).expect("parses");
        assert_eq!(s.duration, 2.0);
        assert_eq!(s.sensors.seed, 11_867_511_765_133_525_639);
        assert_eq!(s.dsc.k, [10.0, 12.0]);
        assert_eq!(s.dsc.tau, base.dsc.tau);
        assert_eq!(s.dsc.networks, base.dsc.networks);
        assert_eq!(s.trim, base.trim);
        assert_eq!(s.reference, base.reference);
        assert_eq!(s.feedback, base.feedback);
        assert_eq!(s.uncertainty, Uncertainty::scales([("m2", 1.2)]));
        // Over the defaults, the same text is the winged cone's xu2004 with those keys.
        let cone = Scenario::from_toml_over(text, "t.toml", &Scenario::default()).expect("parses");
        assert_eq!(cone.trim, Scenario::default().trim);
    }

    #[test]
    fn every_builtin_loads() {
        for name in BUILTIN_SCENARIOS {
            let text = Scenario::builtin_text(name).expect(name);
            Scenario::from_toml(text, name).expect(name);
            let s = Scenario::builtin(name).expect(name);
            assert_eq!(s.name, name);
            s.validate().expect(name);
        }
        assert!(Scenario::builtin("xu2004-foo").is_none());
        let s = Scenario::builtin("paper-dist-unc").expect("paper");
        assert!(s.disturbance.enabled);
        assert_eq!(s.uncertainty.value("k_D", ChangeKind::Scale), 1.2);
        assert_eq!(s.trim["V"], 2100.0 / 0.3048);
    }

    /// The built-in scenarios as they were written in Rust before they became TOML files.
    fn builtin_in_rust(name: &str) -> Option<Scenario> {
        const FT: f64 = 0.3048;
        let (base, variant) = match name.split_once('-') {
            Some((b, v)) => (b, v),
            None => (name, ""),
        };
        let mut s = match base {
            "xu2004" => Scenario::default(),
            "paper" => Scenario {
                trim: BTreeMap::from([
                    ("V".into(), 2100.0 / FT),
                    ("h".into(), 27_000.0 / FT),
                    ("gamma".into(), 0.0),
                ]),
                reference: ReferenceSpec {
                    steps: [
                        vec![Step {
                            time: 0.0,
                            amplitude: 30.0 / FT,
                        }],
                        vec![Step {
                            time: 0.0,
                            amplitude: 60.0 / FT,
                        }],
                    ],
                    // Slower in V than xu2004, so that the throttle can follow (paper.toml).
                    prefilter: [
                        Prefilter {
                            order: 3,
                            bandwidth: 0.15,
                        },
                        Prefilter {
                            order: 4,
                            bandwidth: 0.3,
                        },
                    ],
                    ..ReferenceSpec::default()
                },
                envelope: BTreeMap::from([("V".into(), [5000.0, 16000.0])]),
                ..Scenario::default()
            },
            _ => return None,
        };
        let unc = Uncertainty::scales([("k_L", 0.8), ("k_D", 1.2)]);
        match variant {
            "" => {}
            "dist" => s.disturbance.enabled = true,
            "unc" => s.uncertainty = unc,
            "dist-unc" => {
                s.disturbance.enabled = true;
                s.uncertainty = unc.clone();
            }
            _ => return None,
        }
        s.name = name.to_string();
        Some(s)
    }

    #[test]
    fn the_builtin_files_equal_the_scenarios_they_replace() {
        for name in Scenario::builtins_of("winged_cone") {
            assert_eq!(Scenario::builtin(name), builtin_in_rust(name), "{name}");
        }
    }

    #[test]
    fn an_empty_file_is_xu2004() {
        let s = Scenario::from_toml("", "empty.toml").expect("parse");
        assert_eq!(s, Scenario::default());
    }

    #[test]
    fn partial_tables_keep_their_defaults() {
        let s = Scenario::from_toml(
            "[uncertainty]\nlift = 0.8\n[dsc]\nk = [4.0, 4.0, 4.0]\n",
            "f.toml",
        )
        .expect("parse");
        assert_eq!(s.uncertainty.value("lift", ChangeKind::Scale), 0.8);
        assert_eq!(s.uncertainty.value("drag", ChangeKind::Scale), 1.0);
        assert_eq!(s.dsc.k, [4.0; 3]);
        assert_eq!(s.dsc.tau, [0.02; 2]);
    }

    #[test]
    fn unknown_fields_are_named() {
        for (text, field) in [
            ("durration = 3.0", "durration"),
            ("[uncertainty]\nk_L = { scael = 0.8 }", "scael"),
            ("[dsc]\nkk = 1", "kk"),
        ] {
            let err = Scenario::from_toml(text, "f.toml")
                .expect_err("must fail")
                .to_string();
            assert!(err.contains(field), "{err}");
        }
    }

    #[test]
    fn the_example_file_spells_out_xu2004_dist_unc() {
        let text = include_str!("../scenarios/example.toml");
        let mut s =
            Scenario::from_file_text(text, Path::new("scenarios/example.toml")).expect("example");
        assert_eq!(s.name, "example");
        s.name = "xu2004-dist-unc".into();
        let mut builtin = Scenario::builtin("xu2004-dist-unc").expect("built-in");
        // The file's decimal scale factors and torque amplitude differ from the defaults'
        // products in the last bits only.
        for (a, b) in s
            .dsc
            .normalisation
            .scale
            .iter()
            .zip(&builtin.dsc.normalisation.scale)
        {
            assert!((a - b).abs() <= 1e-15 * b.abs(), "{a} vs {b}");
        }
        assert!((s.disturbance.amplitude - builtin.disturbance.amplitude).abs() < 1e-9);
        builtin.dsc.normalisation.scale = s.dsc.normalisation.scale;
        builtin.disturbance.amplitude = s.disturbance.amplitude;
        assert_eq!(s, builtin);
    }

    #[test]
    fn a_file_without_a_name_is_named_after_its_stem() {
        let s = Scenario::from_file_text("duration = 1.0\n", Path::new("dir/my run.toml"))
            .expect("loads");
        assert_eq!(s.name, "my_run");
    }
}

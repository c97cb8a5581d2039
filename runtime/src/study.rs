//! From a scenario to runs: trim, plant, reference, controllers, and the set of runs that
//! `dynsurf simulate` reports.

use crate::control::Controller;
use crate::divergence::DivergenceTest;
use crate::dsc::{Dsc, GainLengthError};
use crate::feedback::FeedbackLinearization;
use crate::model::{ControlModel, NY, Uncertainty, UncertaintyError, perturbed};
use crate::plant::Plant;
use crate::reference::{CommandSignal, Reference};
use crate::scenario::{Scenario, ScenarioError};
use crate::simulate::{RunResult, RunSetup, Timing, run};
use crate::trim::{TrimError, TrimPoint, check_limits, trim};
use crate::validate::{self, BadValue};
use serde::Serialize;

/// The controllers on the common interface.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, serde::Deserialize)]
pub enum ControllerKind {
    /// The robust adaptive DSC (networks and robust terms).
    Dsc,
    /// The DSC without networks and robust terms.
    DscPlain,
    /// Exact feedback linearization with the nominal model.
    FeedbackLinearization,
}

impl ControllerKind {
    /// All three, in report order.
    pub const ALL: [Self; 3] = [Self::Dsc, Self::DscPlain, Self::FeedbackLinearization];

    /// The command-line name.
    pub fn name(self) -> &'static str {
        match self {
            Self::Dsc => "dsc",
            Self::DscPlain => "dsc-plain",
            Self::FeedbackLinearization => "feedback-linearization",
        }
    }

    /// The controller for a scenario's settings on model `M` (whose relative degree sets the
    /// number of steps; [`setup`] checks the DSC's lists against it).
    pub fn build<M: ControlModel<NX>, const NX: usize>(
        self,
        scenario: &Scenario,
    ) -> Box<dyn Controller<NX>> {
        match self {
            Self::Dsc => Box::new(Dsc::new(&scenario.dsc)),
            Self::DscPlain => Box::new(Dsc::plain(&scenario.dsc)),
            Self::FeedbackLinearization => Box::new(FeedbackLinearization::new(
                &scenario.feedback,
                M::RELATIVE_DEGREE,
            )),
        }
    }
}

impl std::str::FromStr for ControllerKind {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        Self::ALL.into_iter().find(|k| k.name() == s).ok_or_else(|| {
            format!("unknown controller `{s}` (expected one of dsc, dsc-plain, feedback-linearization)")
        })
    }
}

/// Why a scenario could not be run.
#[derive(Debug, thiserror::Error)]
pub enum SimulationError {
    /// The scenario is invalid.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// Its trim failed or lies outside the envelope or the actuator limits.
    #[error("trim failed: {0}")]
    Trim(TrimError),
    /// An envelope override names no state.
    #[error("envelope override names unknown state `{name}` (the states are {states})")]
    UnknownEnvelopeState {
        /// The name given.
        name: String,
        /// The model's state names.
        states: String,
    },
    /// A `[flight_limits]`, `[sensors]` or `[actuators]` key names no state or input.
    #[error("`{table}.{name}` names no {kind} (the {kind}s are {names})")]
    UnknownName {
        /// The scenario table.
        table: &'static str,
        /// The name given.
        name: String,
        /// `state` or `input`.
        kind: &'static str,
        /// The model's names of that kind.
        names: String,
    },
    /// A key of `[uncertainty]` names no parameter of the model.
    #[error("invalid scenario `{scenario}`: uncertainty: {error}")]
    Uncertainty {
        /// The scenario.
        scenario: String,
        /// The key and the valid ones.
        error: UncertaintyError,
    },
    /// A list of `[dsc]` has the wrong length for the model's relative degree.
    #[error("invalid scenario `{scenario}`: {error}")]
    GainLength {
        /// The scenario.
        scenario: String,
        /// The key, its length and the expected one.
        error: GainLengthError,
    },
    /// The time series of a recorded run would exceed its size limit.
    #[error("invalid scenario `{scenario}`: {bad}")]
    TooLong {
        /// The scenario.
        scenario: String,
        /// The key, its value and the limit.
        bad: BadValue,
    },
}

impl SimulationError {
    /// True when the scenario is at fault (see [`TrimError::is_bad_input`] for its trim),
    /// false for a failure of the trim's solver.
    pub fn is_bad_input(&self) -> bool {
        match self {
            SimulationError::Scenario(_)
            | SimulationError::UnknownEnvelopeState { .. }
            | SimulationError::UnknownName { .. }
            | SimulationError::Uncertainty { .. }
            | SimulationError::GainLength { .. }
            | SimulationError::TooLong { .. } => true,
            SimulationError::Trim(e) => e.is_bad_input(),
        }
    }
}

impl From<TrimError> for SimulationError {
    fn from(e: TrimError) -> Self {
        SimulationError::Trim(e)
    }
}

/// The run setup of `scenario` for model `M`, and the nominal model's trim, which must lie
/// within the scenario's envelope and the declared input range. The plant runs with the
/// scenario's `[uncertainty]` and starts as [`Scenario::start_from_plant_trim`] says.
pub fn setup<M: ControlModel<NX>, const NX: usize>(
    scenario: &Scenario,
) -> Result<(RunSetup<M, NX>, TrimPoint<NX>), SimulationError> {
    scenario.validate()?;
    scenario
        .dsc
        .check_lengths(M::RELATIVE_DEGREE, M::NAME)
        .map_err(|error| SimulationError::GainLength {
            scenario: scenario.name.clone(),
            error,
        })?;
    let nominal = M::Params::default();
    let envelope = validate::envelope_of::<M, NX>(scenario).map_err(|name| {
        SimulationError::UnknownEnvelopeState {
            name,
            states: M::STATE_NAMES.join(", "),
        }
    })?;
    let unknown = |table, kind, names: &[&str]| {
        let names = names.join(", ");
        move |name| SimulationError::UnknownName {
            table,
            name,
            kind,
            names,
        }
    };
    let flight_limits = validate::flight_limits_of::<M, NX>(scenario).map_err(unknown(
        "flight_limits",
        "state",
        &M::STATE_NAMES,
    ))?;
    let sensors = scenario.sensors.resolve(&M::STATE_NAMES).map_err(unknown(
        "sensors",
        "state",
        &M::STATE_NAMES,
    ))?;
    let actuators = scenario
        .actuators
        .resolve(
            &M::INPUT_NAMES,
            M::actuators(),
            std::array::from_fn(|i| [M::U_MIN[i], M::U_MAX[i]]),
        )
        .map_err(unknown("actuators", "input", &M::INPUT_NAMES))?;
    let trim = trim::<M, NX>(&trim_values(scenario), &nominal)?;
    check_limits::<M, NX>(&trim, &envelope)?;
    let xs0 = M::transform(&trim.x, &nominal);
    let spec = &scenario.reference;
    let channels: [CommandSignal; NY] = std::array::from_fn(|i| CommandSignal {
        initial: match M::OUTPUT_INTEGRAL[i] {
            Some(s) => trim.x[s],
            None => xs0[0][i],
        },
        steps: spec.steps[i].clone(),
        prefilter: spec.prefilter[i],
    });
    let base = RunSetup {
        scenario: scenario.name.clone(),
        x0: trim.x,
        u0: trim.u,
        nominal: nominal.clone(),
        plant: Plant::new(nominal, scenario.disturbance),
        reference: Reference {
            channels,
            integral: M::OUTPUT_INTEGRAL,
            hold_gain: spec.hold_gain,
        },
        timing: Timing {
            dt: scenario.dt,
            control_every: scenario.control_every,
            duration: scenario.duration,
            record_every: scenario.record_every,
        },
        flight_limits,
        actuators,
        sensors,
        divergence: DivergenceTest::default(),
        notes: Vec::new(),
        settle_tolerance: spec.settle_tolerance,
    };
    let setup = with_uncertainty(&base, &trim, scenario, &scenario.uncertainty)?;
    Ok((setup, trim))
}

/// The trim values a scenario holds (`[trim]`).
fn trim_values(scenario: &Scenario) -> Vec<(&str, f64)> {
    scenario
        .trim
        .iter()
        .map(|(k, v)| (k.as_str(), *v))
        .collect()
}

/// `base` (a setup at the nominal trim `nominal_trim`) with the plant's factors
/// `uncertainty`: the plant's parameters, its input gain, and its start, which is the
/// perturbed plant's own trim when the scenario asks for it
/// ([`Scenario::start_from_plant_trim`]) and a factor is off nominal. Where the perturbed
/// plant has no trim inside the envelope and the declared input range, the start stays at the
/// nominal trim and a note says so.
pub fn with_uncertainty<M: ControlModel<NX>, const NX: usize>(
    base: &RunSetup<M, NX>,
    nominal_trim: &TrimPoint<NX>,
    scenario: &Scenario,
    uncertainty: &Uncertainty,
) -> Result<RunSetup<M, NX>, SimulationError> {
    let params = perturbed::<M, NX>(&base.nominal, uncertainty).map_err(|error| {
        SimulationError::Uncertainty {
            scenario: scenario.name.clone(),
            error,
        }
    })?;
    let mut notes = base.notes.clone();
    let (x0, u0) = if scenario.start_from_plant_trim && !uncertainty.is_nominal() {
        let envelope = validate::envelope_of::<M, NX>(scenario)
            .unwrap_or_else(|_| std::array::from_fn(|i| [M::X_MIN[i], M::X_MAX[i]]));
        match trim::<M, NX>(&trim_values(scenario), &params)
            .and_then(|t| check_limits::<M, NX>(&t, &envelope).map(|()| t))
        {
            Ok(t) => (t.x, t.u),
            Err(e) => {
                notes.push(format!(
                    "the perturbed plant has no trim ({e}); the run starts from the nominal trim"
                ));
                (nominal_trim.x, nominal_trim.u)
            }
        }
    } else {
        (nominal_trim.x, nominal_trim.u)
    };
    Ok(RunSetup {
        scenario: base.scenario.clone(),
        x0,
        u0,
        nominal: base.nominal.clone(),
        plant: Plant::new(params, scenario.disturbance).with_input_gain(u0, scenario.input_gain),
        reference: base.reference.clone(),
        timing: base.timing,
        flight_limits: base.flight_limits,
        actuators: base.actuators,
        sensors: base.sensors,
        divergence: base.divergence,
        notes,
        settle_tolerance: base.settle_tolerance,
    })
}

/// Runs one controller on a scenario.
pub fn run_scenario<M: ControlModel<NX>, const NX: usize>(
    scenario: &Scenario,
    kind: ControllerKind,
) -> Result<RunResult, SimulationError> {
    validate::check_rows(scenario).map_err(|bad| SimulationError::TooLong {
        scenario: scenario.name.clone(),
        bad,
    })?;
    let (setup, _) = setup::<M, NX>(scenario)?;
    let mut controller = kind.build::<M, NX>(scenario);

    Ok(run(&setup, controller.as_mut()))
}

/// The runs `dynsurf simulate` reports: the chosen controller on the scenario, the same with
/// the disturbance switched the other way, and all three controllers on the scenario.
#[derive(Debug, Clone)]
pub struct Study {
    /// The model's name ([`ControlModel::NAME`]).
    pub model: String,
    /// What its disturbance is ([`ControlModel::DISTURBANCE_NAME`]).
    pub disturbance_name: String,
    /// The scenario.
    pub scenario: Scenario,
    /// The chosen controller.
    pub controller: ControllerKind,
    /// The chosen controller on the scenario.
    pub main: RunResult,
    /// The chosen controller with the disturbance toggled.
    pub toggled: RunResult,
    /// The three controllers on the scenario, in [`ControllerKind::ALL`] order.
    pub comparison: Vec<RunResult>,
}

/// Runs the study of `scenario` for `controller`.
pub fn run_study<M: ControlModel<NX>, const NX: usize>(
    scenario: &Scenario,
    controller: ControllerKind,
) -> Result<Study, SimulationError> {
    let mut comparison = Vec::with_capacity(3);
    for kind in ControllerKind::ALL {
        comparison.push(run_scenario::<M, NX>(scenario, kind)?);
    }
    let main_index = ControllerKind::ALL
        .iter()
        .position(|k| *k == controller)
        .unwrap_or(0);
    let main = comparison[main_index].clone();
    let mut other = scenario.clone();
    other.disturbance.enabled = !scenario.disturbance.enabled;
    other.name = format!(
        "{} (disturbance {})",
        scenario.name,
        if other.disturbance.enabled {
            "on"
        } else {
            "off"
        }
    );
    let toggled = run_scenario::<M, NX>(&other, controller)?;
    Ok(Study {
        model: M::NAME.to_string(),
        disturbance_name: M::DISTURBANCE_NAME.to_string(),
        scenario: scenario.clone(),
        controller,
        main,
        toggled,
        comparison,
    })
}

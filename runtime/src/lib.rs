//! dynsurf-runtime: the robust adaptive dynamic surface controller (DSC) of the paper, driving a
//! model's plant, with trim, references, scenarios and results.
//!
//! The crate is generic over any model with a square input-output linearization of one
//! relative degree `r` for both outputs (up to [`MAX_RELATIVE_DEGREE`]): [`ControlModel`].
//! Every model of `generated/models/` that has one is controlled from its model file alone
//! (`dynsurf_generated::<model>::control::Model`, made a [`ControlModel`] from the file's
//! `control` lines), for example the two-link planar arm (`r = 2`); the paper's winged cone
//! has its own impl ([`WingedCone`], `r = 3`). It holds
//! - the controllers on one interface ([`Controller`]): the DSC of paper eqs. (16)-(36),
//!   `r` steps for a model of relative degree `r` ([`Dsc::new`]), the same without networks
//!   and robust terms ([`Dsc::plain`]), and exact
//!   feedback linearization with the nominal model ([`FeedbackLinearization`]);
//! - the plant ([`Plant`]: RK4 on the vector field with perturbed parameters and the model's torque
//!   disturbance), [`trim`] by Newton's method on the model's Jacobian, prefiltered references
//!   ([`Reference`]);
//! - scenarios ([`Scenario`], built in or from TOML), closed-loop runs ([`run_scenario`],
//!   [`run_study`]) as values;
//! - Monte Carlo campaigns over the plant's parameters, in the model file's own words
//!   ([`run_campaign`], [`Spread`], [`Uncertainty`]), as values, shardable over an array job
//!   ([`Shard`]).
//!
//! It writes no file: the `dynsurf` crate turns runs and campaigns into CSV, JSON and SVG.
//!
//! A closed-loop run on the crate's own test model, [`ToyChain`] (two outputs, each of relative
//! degree 3):
//!
//! ```
//! use dynsurf_runtime::{ControllerKind, Scenario, Step, ToyChain, run_scenario};
//!
//! // The scenario defaults are the winged cone's `xu2004`; this sets a toy run instead.
//!
//! let mut s = Scenario::default();
//! s.name = "toy".into();
//! s.duration = 20.0;
//! s.dt = 0.01;
//! s.trim = [("a1".to_string(), 0.0), ("b1".to_string(), 0.0)].into();
//! s.reference.steps = [vec![Step { time: 0.0, amplitude: 1.0 }], vec![Step { time: 0.0, amplitude: -0.5 }]];
//! for f in &mut s.reference.prefilter {
//!     f.bandwidth = 1.0;
//! }
//! s.reference.settle_tolerance = [0.01, 0.01];
//!
//! let run = run_scenario::<ToyChain, 6>(&s, ControllerKind::Dsc)?;
//! assert!(run.summary.complete);
//! let settle = run.summary.channels[0].settling_time.expect("settles");
//! assert!(settle < 20.0);
//! # Ok::<(), dynsurf_runtime::SimulationError>(())
//! ```

pub mod actuator;
mod campaign;
mod control;
mod declared;
pub mod divergence;
mod dsc;
mod feedback;
mod filter;
mod model;
mod plant;
mod rbf;
mod reference;
mod registry;
mod scenario;
mod sensors;
mod simulate;
mod stability;
mod study;
mod toy;
mod trim;
pub mod validate;
mod winged_cone;

pub use actuator::{Actuator, ActuatorOverride, ActuatorSettings};
pub use campaign::{
    Campaign, CampaignError, CampaignOptions, CampaignStatistics, ChannelStatistics, Criteria,
    Distribution, Failure, MAX_RUNS, MAX_TOTAL_RUNS, RunRecord, Shard, ShardError, Spread,
    SpreadError, SpreadParameter, Stats, compose, judge, run_campaign, run_rng, worker_threads,
};
pub use control::{ControlLaw, Controller, DEFAULT_SINGULAR_THRESHOLD, Measurement, solve_input};
pub use divergence::DivergenceTest;
pub use dsc::{Dsc, DscConfig, GainLengthError};
pub use feedback::{FeedbackConfig, FeedbackLinearization};
pub use filter::FirstOrderFilter;
pub use model::{
    Alias, Change, ChangeKind, ControlModel, MAX_RELATIVE_DEGREE, NETWORK_INPUTS, NU, NY,
    ParamChange, ParameterWords, Transform, Uncertainty, UncertaintyError, perturbed,
};
pub use plant::{InputGain, PAPER_TORQUE_AMPLITUDE_LBF_FT, PitchTorque, Plant};
pub use rbf::{InputNormalisation, NetworkConfig, RbfNetwork};
pub use reference::{CommandSignal, Prefilter, Reference, ReferenceSample, Step};
pub use registry::{
    CONTROL_MODELS, DEFAULT_CONTROL_MODEL, ModelJob, UnknownModel, with_control_model,
};
pub use scenario::{BUILTIN_SCENARIOS, ReferenceSpec, STEP_SCENARIOS, Scenario, ScenarioError};
pub use sensors::{SensorSettings, Sensors};
pub use simulate::{
    ChannelSummary, INFEASIBLE_FRACTION, RunResult, RunSetup, Summary, Timing, run,
};
pub use stability::{
    ClosedLoop, ConfirmedMargins, Corner, CornerAnalysis, DelayMargin, Delayed, GainMargin,
    LinearAnalysis, Mode, NetworkGain, PERTURBATION, Participation, Probe, ProbeOptions,
    SimulatedMargin, StabilityError, analyse, analyse_corners, analyse_with, confirm_margins,
    corners, delay_margins, eigenvalues, gain_margins, modes, network_gains, probe,
    with_pade_delay, worst_corner_margins,
};
pub use study::{
    ControllerKind, SimulationError, Study, run_scenario, run_study, setup, with_uncertainty,
};
pub use toy::{ToyChain, ToyParams};
pub use trim::{Limit, TrimError, TrimPoint, check_limits, trim};
pub use winged_cone::{
    WINGED_CONE_ACTUATORS, WINGED_CONE_FLIGHT_LIMITS, WINGED_CONE_NX, WingedCone,
};

//! What the controller and the simulator need from a model: the [`ControlModel`] trait.
//!
//! The trait describes a square input-output linearization with two inputs and two outputs of
//! one relative degree `r` ([`ControlModel::RELATIVE_DEGREE`], at most
//! [`MAX_RELATIVE_DEGREE`]), the structure of the paper's `r`-step design (the paper's is
//! `r = 3`, the two-link arm's `r = 2`):
//!
//! ```text
//! x1 = y,  x2 = y',  ...,  xr = y^(r-1),   xr' = y^(r) = f(x) + G(x) u   (2-vectors, G 2x2)
//! ```
//!
//! The generated code of a model (for example `dynsurf_generated::winged_cone`) provides the
//! vector field, its Jacobian, `f`, `G` and the transform `[y, ..., y^(r-1)]`; an implementation of this
//! trait only forwards to those functions and adds the few facts the runtime needs besides
//! (actuator limits, how to trim, the parameter names uncertainty is written in, how the
//! pitch-torque disturbance enters).

use crate::actuator::Actuator;

/// Number of outputs, equal to the number of inputs (the linearization is square).
pub const NY: usize = 2;
/// Number of inputs.
pub const NU: usize = NY;
/// The largest relative degree a [`ControlModel`] may have. The per-step quantities of the
/// controllers (the transform, the surface errors, the filters, the reference's derivatives)
/// are fixed-size arrays of this many rows, of which a model of relative degree `r` uses the
/// first `r`, so that a control step allocates nothing. 3 is the paper's design; a larger one
/// needs these arrays widened and the prefilter's derivatives
/// ([`crate::reference::COMMAND_DERIVATIVES`]) extended to `MAX_RELATIVE_DEGREE + 2`.
pub const MAX_RELATIVE_DEGREE: usize = 3;

/// `[y, y', ..., y^(r-1)]` of a model, one row per derivative (rows from `r` on are 0).
pub type Transform = [[f64; NY]; MAX_RELATIVE_DEGREE];

/// Number of entries of the raw network input vector (the paper's six: two states, two commands
/// and two angles); see [`ControlModel::network_input`].
pub const NETWORK_INPUTS: usize = 6;

/// Whether a spread draws a scale factor or an offset of its parameter.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ChangeKind {
    /// A factor on the nominal value (1 is nominal).
    #[default]
    Scale,
    /// An amount added to the nominal value, in the parameter's unit (0 is nominal).
    Offset,
}

/// A second name for a parameter in uncertainty and spread files (the winged cone's `lift`
/// for `k_L`, kept from before uncertainty spoke the model's own words).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Alias {
    /// The key as written in a file.
    pub key: &'static str,
    /// The parameter it names (one of [`ControlModel::PARAM_NAMES`]).
    pub param: &'static str,
}

/// The words a model's uncertainty is written in: its parameter names, their aliases, and
/// the spread a campaign draws when its spread file leaves a parameter out.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ParameterWords {
    /// The model's name, for messages.
    pub model: &'static str,
    /// The parameter names, in declaration order.
    pub names: &'static [&'static str],
    /// The aliases.
    pub aliases: &'static [Alias],
    /// The default spread: `(parameter, w)` draws a scale factor uniform on `[1 - w, 1 + w]`,
    /// in this order ([`ControlModel::DEFAULT_SPREAD`]).
    pub default_spread: &'static [(&'static str, f64)],
}

impl ParameterWords {
    /// The index of the parameter a key names (a parameter name or an alias); `None` for a
    /// key that is neither.
    pub fn lookup(&self, key: &str) -> Option<usize> {
        let name = self
            .aliases
            .iter()
            .find(|a| a.key == key)
            .map_or(key, |a| a.param);
        self.names.iter().position(|n| *n == name)
    }

    /// Every key a file may use: the parameter names, then the aliases with their meaning.
    pub fn valid_keys(&self) -> String {
        let mut s = self.names.join(", ");
        if !self.aliases.is_empty() {
            let aliases: Vec<String> = self
                .aliases
                .iter()
                .map(|a| format!("{} for {}", a.key, a.param))
                .collect();
            s.push_str("; aliases: ");
            s.push_str(&aliases.join(", "));
        }
        s
    }

    /// The error for a key that names no parameter.
    pub fn unknown(&self, key: &str) -> UncertaintyError {
        UncertaintyError::UnknownKey {
            key: key.to_string(),
            model: self.model.to_string(),
            valid: self.valid_keys(),
        }
    }
}

/// A change of one parameter: `value = nominal * scale + offset`.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ParamChange {
    /// Factor on the nominal value (1 is nominal).
    #[serde(default = "one")]
    pub scale: f64,
    /// Added after scaling, in the parameter's unit (0 is nominal).
    #[serde(default)]
    pub offset: f64,
}

fn one() -> f64 {
    1.0
}

impl Default for ParamChange {
    fn default() -> Self {
        Self {
            scale: 1.0,
            offset: 0.0,
        }
    }
}

impl ParamChange {
    /// A change of `kind` by `x`.
    pub fn of(kind: ChangeKind, x: f64) -> Self {
        match kind {
            ChangeKind::Scale => Self {
                scale: x,
                offset: 0.0,
            },
            ChangeKind::Offset => Self {
                scale: 1.0,
                offset: x,
            },
        }
    }

    /// `self` applied first, then `then`: `(x scale + offset) then.scale + then.offset`.
    pub fn then(self, then: ParamChange) -> ParamChange {
        ParamChange {
            scale: self.scale * then.scale,
            offset: self.offset * then.scale + then.offset,
        }
    }

    /// The changed value of `nominal` (bit for bit `nominal * scale` without an offset).
    pub fn apply(self, nominal: f64) -> f64 {
        if self.offset == 0.0 {
            nominal * self.scale
        } else {
            nominal * self.scale + self.offset
        }
    }

    /// The entry of a file that writes this change: a bare number for a pure scale factor.
    pub fn to_change(self) -> Change {
        if self.offset == 0.0 {
            Change::Number(self.scale)
        } else {
            Change::Table(self)
        }
    }
}

/// One entry of `[uncertainty]`: a bare number (a scale factor), or `{ scale, offset }`
/// (either may be left out).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(untagged)]
pub enum Change {
    /// A bare number: a scale factor.
    Number(f64),
    /// `{ scale = .., offset = .. }`.
    Table(ParamChange),
}

impl Change {
    /// The change this entry makes.
    pub fn as_param_change(self) -> ParamChange {
        match self {
            Change::Number(x) => ParamChange::of(ChangeKind::Scale, x),
            Change::Table(c) => c,
        }
    }

    /// The numbers a file gave, with their key suffix (`""` for a bare number).
    pub fn numbers(&self) -> Vec<(&'static str, f64)> {
        match self {
            Change::Number(x) => vec![("", *x)],
            Change::Table(c) => vec![(".scale", c.scale), (".offset", c.offset)],
        }
    }
}

/// A key of `[uncertainty]` (or of a spread file) that the model does not know, or a
/// parameter given twice.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum UncertaintyError {
    /// Neither a parameter name nor an alias.
    #[error("`{key}` is not a parameter of model {model} (valid keys: {valid})")]
    UnknownKey {
        /// The key as written.
        key: String,
        /// The model.
        model: String,
        /// Every valid key ([`ParameterWords::valid_keys`]).
        valid: String,
    },
    /// A scale factor on a parameter whose nominal value is 0, which would change nothing.
    #[error(
        "`{key}` scales parameter {param}, whose nominal value is 0, so it changes nothing; write an offset: {key} = {{ offset = .. }}"
    )]
    ScaleOfZero {
        /// The key as written.
        key: String,
        /// The parameter.
        param: String,
    },
    /// Two keys name the same parameter.
    #[error("`{key}` and `{other}` both change parameter {param}; give one")]
    Twice {
        /// The later key.
        key: String,
        /// The earlier key.
        other: String,
        /// The parameter.
        param: String,
    },
}

/// Parametric uncertainty: a change per parameter, keyed by the model's own parameter names
/// (`k_L = 0.8` scales the winged cone's lift-coefficient factor by 0.8;
/// `I_yy = { offset = 1.0e5 }` adds to the pitch inertia) or by an alias the model declares
/// ([`ControlModel::UNCERTAINTY_ALIASES`]: the winged cone still reads `lift`, `drag`,
/// `thrust`, `moment`, `mass` and `inertia`). Empty is nominal. The plant runs with the
/// changed parameters; the controller keeps the nominal ones.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(transparent)]
pub struct Uncertainty {
    /// The changes, by key as written.
    pub changes: std::collections::BTreeMap<String, Change>,
}

impl Uncertainty {
    /// Scale factors by key (bare numbers).
    pub fn scales<'a>(entries: impl IntoIterator<Item = (&'a str, f64)>) -> Self {
        Self {
            changes: entries
                .into_iter()
                .map(|(k, v)| (k.to_string(), Change::Number(v)))
                .collect(),
        }
    }

    /// True when no parameter changes.
    pub fn is_nominal(&self) -> bool {
        self.changes
            .values()
            .all(|c| c.as_param_change() == ParamChange::default())
    }

    /// The number a table of results shows for `key` as a change of `kind`: the scale (or
    /// the offset) of its entry, nominal (1 or 0) where the key is not given.
    pub fn value(&self, key: &str, kind: ChangeKind) -> f64 {
        let c = self.changes.get(key).map(|c| c.as_param_change());
        let c = c.unwrap_or_default();
        match kind {
            ChangeKind::Scale => c.scale,
            ChangeKind::Offset => c.offset,
        }
    }

    /// The change of every parameter of `words`, in declaration order (nominal where no key
    /// names it); an unknown key or a parameter named twice is an error.
    pub fn resolve(&self, words: &ParameterWords) -> Result<Vec<ParamChange>, UncertaintyError> {
        let mut out = vec![ParamChange::default(); words.names.len()];
        let mut by: Vec<Option<&str>> = vec![None; words.names.len()];
        for (key, change) in &self.changes {
            let i = words.lookup(key).ok_or_else(|| words.unknown(key))?;
            if let Some(other) = by[i] {
                return Err(UncertaintyError::Twice {
                    key: key.clone(),
                    other: other.to_string(),
                    param: words.names[i].to_string(),
                });
            }
            by[i] = Some(key);
            out[i] = change.as_param_change();
        }
        Ok(out)
    }

    /// `self` (a scenario's uncertainty) followed by `draw` (a campaign's draw), in the
    /// model's own words: one entry per parameter that either names, keyed by the parameter
    /// name (an alias becomes the name it stands for). A key that names no parameter, or a
    /// parameter named twice in one of them, is kept as written, so that applying the result
    /// reports it ([`perturbed`]).
    pub fn then(&self, draw: &Uncertainty, words: &ParameterWords) -> Self {
        let n = words.names.len();
        let mut changes = std::collections::BTreeMap::new();
        let mut per: [Vec<Option<ParamChange>>; 2] = [vec![None; n], vec![None; n]];
        for (side, u) in [self, draw].into_iter().enumerate() {
            for (key, change) in &u.changes {
                match words.lookup(key) {
                    Some(i) if per[side][i].is_none() => {
                        per[side][i] = Some(change.as_param_change());
                    }
                    _ => {
                        changes.insert(key.clone(), *change);
                    }
                }
            }
        }
        for (i, name) in words.names.iter().enumerate() {
            let (a, b) = (per[0][i], per[1][i]);
            if a.is_some() || b.is_some() {
                let c = a.unwrap_or_default().then(b.unwrap_or_default());
                changes.insert(name.to_string(), c.to_change());
            }
        }
        Self { changes }
    }
}

/// The parameters of model `M` with `uncertainty` applied to `nominal`, through the
/// generated `Params` values.
pub fn perturbed<M: ControlModel<NX>, const NX: usize>(
    nominal: &M::Params,
    uncertainty: &Uncertainty,
) -> Result<M::Params, UncertaintyError> {
    let words = M::parameter_words();
    let changes = uncertainty.resolve(&words)?;
    let mut values = M::param_values(nominal);
    for (i, (v, c)) in values.iter_mut().zip(changes).enumerate() {
        if c == ParamChange::default() {
            continue;
        }
        if *v == 0.0 && c.offset == 0.0 {
            let key = uncertainty
                .changes
                .keys()
                .find(|k| words.lookup(k) == Some(i))
                .map_or(words.names[i], |k| k.as_str());
            return Err(UncertaintyError::ScaleOfZero {
                key: key.to_string(),
                param: words.names[i].to_string(),
            });
        }
        *v = c.apply(*v);
    }
    Ok(M::params_from_values(&values))
}

/// A model with a square (2 x 2) input-output linearization of one relative degree `r` for
/// both outputs (`RELATIVE_DEGREE`).
///
/// `NX` is the state dimension. Every function is a pure function of its arguments; the
/// parameters are passed explicitly so that the plant can run a perturbed copy while the
/// controller uses the nominal one.
pub trait ControlModel<const NX: usize> {
    /// The model's parameters (`Default` is nominal).
    type Params: Clone + Default + std::fmt::Debug + Send + Sync;

    /// Short model name, for reports.
    const NAME: &'static str;
    /// The relative degree `r` of both outputs (1 to [`MAX_RELATIVE_DEGREE`]): the DSC has
    /// `r` surfaces, `r - 1` filters and `r` networks; feedback linearization `r` error gains.
    const RELATIVE_DEGREE: usize;
    /// State names, in state order.
    const STATE_NAMES: [&'static str; NX];
    /// State units, in state order.
    const STATE_UNITS: [&'static str; NX];
    /// Input names, in input order.
    const INPUT_NAMES: [&'static str; NU];
    /// Output names, in output order.
    const OUTPUT_NAMES: [&'static str; NY];
    /// A nominal state (the trim point the model is written around); also the starting guess of
    /// [`crate::trim`].
    const X_NOMINAL: [f64; NX];
    /// The nominal input.
    const U_NOMINAL: [f64; NU];
    /// Lower corner of the state envelope (where the derivatives are verified; a trim must lie
    /// in it).
    const X_MIN: [f64; NX];
    /// Upper corner of the state envelope.
    const X_MAX: [f64; NX];
    /// Lower end of the declared input range (verification; a trim input must lie in it). The
    /// limits a simulation clips commands to are [`ControlModel::actuators`].
    const U_MIN: [f64; NU];
    /// Upper end of the declared input range.
    const U_MAX: [f64; NU];
    /// For each output, the state whose rate it is, if the output is tracked through a held
    /// integral (the winged cone's climb rate `h_dot` is the rate of `h`); `None` for an output
    /// that is commanded directly.
    const OUTPUT_INTEGRAL: [Option<usize>; NY];
    /// Trim unknowns, as indices into the concatenation `[x, u]` (length `NX + NU`).
    const TRIM_FREE: &'static [usize];
    /// Trim equations: indices of the state derivatives driven to zero (as many as unknowns).
    const TRIM_BALANCE: &'static [usize];

    /// The vector field `x' = F(x, u)` with parameters `p`.
    fn dynamics(x: &[f64; NX], u: &[f64; NU], p: &Self::Params) -> [f64; NX];
    /// Jacobians `(dF/dx, dF/du)`: row `i` is the gradient of `x_i'`.
    fn jacobian(
        x: &[f64; NX],
        u: &[f64; NU],
        p: &Self::Params,
    ) -> ([[f64; NX]; NX], [[f64; NU]; NX]);
    /// `y^(r) = f + G u`: returns `(f, G)` with `G[i][j] = d y_i^(r) / d u_j`.
    fn f_g(x: &[f64; NX], p: &Self::Params) -> ([f64; NY], [[f64; NU]; NY]);
    /// The transform `[y, y', ..., y^(r-1)]`, the paper's `x1, x2, x3` (rows from `r` on 0).
    fn transform(x: &[f64; NX], p: &Self::Params) -> Transform;

    /// The two states the default [`ControlModel::network_input`] gives the networks besides
    /// the outputs and the commands; `None` (the default) gives the outputs' first
    /// derivatives instead.
    const NETWORK_STATES: Option<[usize; 2]> = None;

    /// The raw network input before normalisation, from the state, its transform `xs` and the
    /// two commands (the prefiltered command of each output channel, or of its held
    /// integral). By default the outputs, the commands and two more: the states
    /// [`ControlModel::NETWORK_STATES`], else the outputs' first derivatives,
    /// `[y1, y2, c1, c2, y1', y2']` (`y'` is 0 for a model of relative degree 1).
    fn network_input(x: &[f64; NX], xs: &Transform, commands: &[f64; NY]) -> [f64; NETWORK_INPUTS] {
        let [a, b] = match Self::NETWORK_STATES {
            Some([i, j]) => [x[i], x[j]],
            None => xs[1],
        };
        [xs[0][0], xs[0][1], commands[0], commands[1], a, b]
    }
    /// The parameter names, in declaration order (the generated `PARAM_NAMES`).
    const PARAM_NAMES: &'static [&'static str];
    /// Other names of parameters that uncertainty and spread files may use.
    const UNCERTAINTY_ALIASES: &'static [Alias] = &[];
    /// The spread a campaign draws for a parameter its spread file leaves out: `(parameter,
    /// w)` draws a scale factor uniform on `[1 - w, 1 + w]`, in this order. Empty (the
    /// default) draws nothing the file does not name.
    const DEFAULT_SPREAD: &'static [(&'static str, f64)] = &[];
    /// The parameter values in the order of [`ControlModel::PARAM_NAMES`] (the generated
    /// `Params::values`).
    fn param_values(p: &Self::Params) -> Vec<f64>;
    /// The parameters from their values in that order (the generated `Params::from_values`).
    fn params_from_values(values: &[f64]) -> Self::Params;

    /// The model's words for uncertainty: its parameter names, aliases and default spread.
    fn parameter_words() -> ParameterWords {
        ParameterWords {
            model: Self::NAME,
            names: Self::PARAM_NAMES,
            aliases: Self::UNCERTAINTY_ALIASES,
            default_spread: Self::DEFAULT_SPREAD,
        }
    }
    /// The vector field at `(x, u)` with the scenario's disturbance torque `torque`
    /// (`[disturbance]`, in the model's moment unit: the winged cone's pitch torque in lbf ft,
    /// the arm's shoulder torque in N m) acting; the plant calls it in place of
    /// [`ControlModel::dynamics`] while the disturbance is on.
    fn disturbed_dynamics(x: &[f64; NX], u: &[f64; NU], p: &Self::Params, torque: f64)
    -> [f64; NX];
    /// What the disturbance torque is, for legends: `pitch torque`, `shoulder torque`.
    const DISTURBANCE_NAME: &'static str = "disturbance torque";
    /// The input the disturbance adds to, where it is one (a model controlled from its file,
    /// `control disturbance`); `None` (the default) where it enters otherwise (the winged
    /// cone's pitch torque).
    const DISTURBANCE_INPUT: Option<usize> = None;

    /// The actuators between the controller's demand and the plant (see [`crate::actuator`]);
    /// by default ideal ones with the declared input range `[U_MIN, U_MAX]`.
    fn actuators() -> [Actuator; NU] {
        std::array::from_fn(|i| Actuator::ideal(Self::U_MIN[i], Self::U_MAX[i]))
    }

    /// The flight limits `[lo, hi]` per state: leaving them stops a simulation. They are
    /// physical limits, apart from the verification envelope `[X_MIN, X_MAX]` (which is the
    /// default).
    fn flight_limits() -> [[f64; 2]; NX] {
        std::array::from_fn(|i| [Self::X_MIN[i], Self::X_MAX[i]])
    }

    /// The model's `step` scenario ([`crate::Scenario::step_for`]): the step of each output
    /// (in its unit) and the prefilter bandwidth (rad/s) that sets its gains and time scale;
    /// `None` for a model that has scenarios of its own only (the winged cone).
    const STEP: Option<([f64; NY], f64)> = None;

    /// Index of a state by name.
    fn state_index(name: &str) -> Option<usize> {
        Self::STATE_NAMES.iter().position(|n| *n == name)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{WINGED_CONE_NX, WingedCone};
    use dynsurf_generated::winged_cone::Params;

    fn words() -> ParameterWords {
        <WingedCone as ControlModel<WINGED_CONE_NX>>::parameter_words()
    }

    fn apply(u: &Uncertainty) -> Result<Params, UncertaintyError> {
        perturbed::<WingedCone, WINGED_CONE_NX>(&Params::default(), u)
    }

    #[test]
    fn parameter_names_and_aliases_change_the_same_parameter() {
        let nominal = Params::default();
        let by_name = apply(&Uncertainty::scales([("k_L", 0.8), ("I_yy", 1.1)])).expect("names");
        let by_alias =
            apply(&Uncertainty::scales([("lift", 0.8), ("inertia", 1.1)])).expect("aliases");
        assert_eq!(by_name.values(), by_alias.values());
        assert_eq!(by_name.k_L, nominal.k_L * 0.8);
        assert_eq!(by_name.I_yy, nominal.I_yy * 1.1);
        // Every other parameter keeps its nominal value, bit for bit.
        for (i, (a, b)) in by_name.values().iter().zip(nominal.values()).enumerate() {
            if !["k_L", "I_yy"].contains(&words().names[i]) {
                assert_eq!(a.to_bits(), b.to_bits(), "{}", words().names[i]);
            }
        }
        assert_eq!(
            apply(&Uncertainty::default()).expect("nominal").values(),
            nominal.values()
        );
    }

    #[test]
    fn an_offset_adds_after_the_scale() {
        let text = "c_e = { offset = 0.01 }\nm = { scale = 2.0, offset = -1.0 }\n";
        let u: Uncertainty = toml::from_str(text).expect("parse");
        let p = apply(&u).expect("apply");
        let nominal = Params::default();
        assert_eq!(p.c_e, nominal.c_e + 0.01);
        assert_eq!(p.m, nominal.m * 2.0 - 1.0);
        assert!(!u.is_nominal());
        assert!(Uncertainty::scales([("k_L", 1.0)]).is_nominal());
    }

    #[test]
    fn unknown_and_doubled_keys_are_refused_with_the_valid_ones() {
        let e = apply(&Uncertainty::scales([("lfit", 0.8)])).expect_err("unknown");
        let text = e.to_string();
        assert!(
            text.starts_with(
                "`lfit` is not a parameter of model winged_cone (valid keys: m, I_yy,"
            ),
            "{text}"
        );
        assert!(
            text.contains("k_L") && text.contains("lift for k_L"),
            "{text}"
        );
        let e = apply(&Uncertainty::scales([("lift", 0.8), ("k_L", 0.9)])).expect_err("twice");
        assert_eq!(
            e.to_string(),
            "`lift` and `k_L` both change parameter k_L; give one"
        );
    }

    #[test]
    fn a_draw_follows_the_scenario_in_the_model_words() {
        let base = Uncertainty::scales([("lift", 0.8), ("drag", 1.2)]);
        let draw = Uncertainty::scales([("k_L", 1.1), ("m", 0.9)]);
        let c = base.then(&draw, &words());
        let keys: Vec<&str> = c.changes.keys().map(String::as_str).collect();
        assert_eq!(keys, ["k_D", "k_L", "m"]);
        assert_eq!(c.value("k_L", ChangeKind::Scale), 0.8 * 1.1);
        assert_eq!(c.value("k_D", ChangeKind::Scale), 1.2);
        assert_eq!(c.value("m", ChangeKind::Scale), 0.9);
        // An unknown key survives the composition, so applying the result still names it.
        let bad = Uncertainty::scales([("lfit", 0.8)]).then(&draw, &words());
        assert!(apply(&bad).is_err());
        let offset =
            ParamChange::of(ChangeKind::Scale, 2.0).then(ParamChange::of(ChangeKind::Offset, 3.0));
        assert_eq!(offset.apply(1.0), 5.0);
    }
}

//! What every controller sees and returns, and the solve `G u = -r` they share.

use crate::model::{ControlModel, MAX_RELATIVE_DEGREE, NETWORK_INPUTS, NU, NY, Transform};
use crate::reference::ReferenceSample;

/// The model quantities at the measured state, computed once per control step with the
/// controller's (nominal) parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Measurement<const NX: usize> {
    /// The measured state.
    pub x: [f64; NX],
    /// `[x1, ..., xr] = [y, y', ..., y^(r-1)]` of the nominal model (rows from `r` on 0).
    pub xs: Transform,
    /// `f` of `y^(r) = f + G u`.
    pub f: [f64; NY],
    /// `G` of `y^(r) = f + G u`.
    pub g: [[f64; NU]; NY],
    /// The raw network input (before normalisation).
    pub network_input: [f64; NETWORK_INPUTS],
}

impl<const NX: usize> Measurement<NX> {
    /// Evaluates the model at `x` with parameters `p`; `xs` is `M::transform(x, p)` (computed
    /// by the caller, who needs it for the reference first) and `commands` the reference's
    /// prefiltered commands.
    pub fn new<M: ControlModel<NX>>(
        x: &[f64; NX],
        xs: Transform,
        p: &M::Params,
        commands: &[f64; NY],
    ) -> Self {
        let (f, g) = M::f_g(x, p);
        Self {
            x: *x,
            xs,
            f,
            g,
            network_input: M::network_input(x, &xs, commands),
        }
    }
}

/// A controller's demand and what it tracked, for one control step. The per-step arrays have
/// [`MAX_RELATIVE_DEGREE`] rows, of which a model of relative degree `r` fills the first `r`
/// (`r - 1` filters); the rest stay 0 (NaN for filters).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ControlLaw {
    /// The input demanded, before the actuator limits.
    pub u: [f64; NU],
    /// True when `G` was near-singular and the damped least-squares solve was used.
    pub singular: bool,
    /// The errors `w1, ..., wr` (for feedback linearization: `x_k - y_r^(k-1)`).
    pub errors: [[f64; NY]; MAX_RELATIVE_DEGREE],
    /// The filter states `z2, ..., zr` (NaN for a controller without filters).
    pub filters: [[f64; NY]; MAX_RELATIVE_DEGREE - 1],
    /// Frobenius norms of the weight estimates of the `r` networks (0 without networks).
    pub weight_norms: [f64; MAX_RELATIVE_DEGREE],
}

impl ControlLaw {
    /// The law before the first control step: the input `u`, no errors, no filters.
    pub fn initial(u: [f64; NU]) -> Self {
        Self {
            u,
            singular: false,
            errors: [[0.0; NY]; MAX_RELATIVE_DEGREE],
            filters: [[f64::NAN; NY]; MAX_RELATIVE_DEGREE - 1],
            weight_norms: [0.0; MAX_RELATIVE_DEGREE],
        }
    }
}

/// A controller on the common interface.
pub trait Controller<const NX: usize> {
    /// Short name (`dsc`, `dsc-plain`, `feedback-linearization`).
    fn name(&self) -> &'static str;
    /// The control at the current instant; then advances the controller's own states by `dt`
    /// (its period) with the inputs held.
    fn control(&mut self, m: &Measurement<NX>, r: &ReferenceSample, dt: f64) -> ControlLaw;

    /// The continuous-time form of the controller, for linear analysis: the input it demands
    /// now and the time derivative of its internal state ([`internal_state`](Self::internal_state)
    /// order), without advancing anything.
    fn rates(&mut self, m: &Measurement<NX>, r: &ReferenceSample) -> ([f64; NU], Vec<f64>);

    /// The controller's internal state (filters, weight estimates), flattened; empty for a
    /// static law.
    fn internal_state(&self) -> Vec<f64> {
        Vec::new()
    }

    /// Replaces the internal state (as [`internal_state`](Self::internal_state) returns it).
    fn set_internal_state(&mut self, _state: &[f64]) {}

    /// A name per entry of the internal state, with the model's output names.
    fn internal_state_names(&self, _outputs: &[&str; NY]) -> Vec<String> {
        Vec::new()
    }

    /// Tells the controller the actuator limits the simulator clips its demand to, so that
    /// it can stop adapting while an input saturates (anti-windup).
    fn set_input_limits(&mut self, _lo: [f64; NU], _hi: [f64; NU]) {}

    /// Tells the controller the actuators' rate limits (unit/s, 0 for none), so that it can
    /// stop adapting while its demand moves faster than an actuator can follow.
    fn set_input_rates(&mut self, _rates: [f64; NU]) {}
}

/// Default threshold of [`solve_input`]: `G` counts as near-singular when
/// `|det G| < threshold * |G|_F^2` (the ratio is 1/2 for a multiple of a rotation and 0 for a
/// singular matrix).
pub const DEFAULT_SINGULAR_THRESHOLD: f64 = 1e-6;

/// Solves `G u = -r`: exactly by the 2x2 inverse when `G` is well conditioned, otherwise by
/// damped least squares `u = -G^T (G G^T + lambda^2 I)^-1 r` with
/// `lambda^2 = threshold * |G|_F^2`. Returns the input and whether `G` was near-singular.
pub fn solve_input(g: &[[f64; NU]; NY], r: &[f64; NY], threshold: f64) -> ([f64; NU], bool) {
    let [[a, b], [c, d]] = *g;
    let det = a * d - b * c;
    let norm2 = a * a + b * b + c * c + d * d;
    if det.abs() >= threshold * norm2 && det != 0.0 {
        let u = [-(d * r[0] - b * r[1]) / det, -(-c * r[0] + a * r[1]) / det];
        return (u, false);
    }
    if norm2.is_nan() || norm2 <= 0.0 || norm2.is_infinite() {
        // No control authority at all (or a non-finite G): demand nothing.
        return ([0.0; NU], true);
    }
    // (G G^T + l2 I) s = r, u = -G^T s.
    let l2 = threshold * norm2;
    let (p, q, s) = (a * a + b * b + l2, a * c + b * d, c * c + d * d + l2);
    let det_m = p * s - q * q;
    let sol = [
        (s * r[0] - q * r[1]) / det_m,
        (-q * r[0] + p * r[1]) / det_m,
    ];
    (
        [-(a * sol[0] + c * sol[1]), -(b * sol[0] + d * sol[1])],
        true,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exact_inverse_for_a_regular_matrix() {
        let g = [
            [682.413495083, -157.399033194],
            [21.3164505426, 2197.14854888],
        ];
        let r = [3.0, -4.0];
        let (u, singular) = solve_input(&g, &r, DEFAULT_SINGULAR_THRESHOLD);
        assert!(!singular);
        for i in 0..2 {
            let gu = g[i][0] * u[0] + g[i][1] * u[1];
            assert!((gu + r[i]).abs() < 1e-12);
        }
    }

    #[test]
    fn damped_least_squares_for_a_singular_matrix() {
        let g = [[1.0, 2.0], [2.0, 4.0]];
        let (u, singular) = solve_input(&g, &[1.0, 2.0], DEFAULT_SINGULAR_THRESHOLD);
        assert!(singular);
        assert!(u.iter().all(|v| v.is_finite()));
        // The least-squares solution of a consistent system: G u = -r up to the damping.
        let gu = [u[0] + 2.0 * u[1], 2.0 * u[0] + 4.0 * u[1]];
        assert!((gu[0] + 1.0).abs() < 1e-5 && (gu[1] + 2.0).abs() < 1e-5);
        let (u0, s0) = solve_input(&[[0.0; 2]; 2], &[1.0, 1.0], DEFAULT_SINGULAR_THRESHOLD);
        assert!(s0 && u0 == [0.0, 0.0]);
    }
}

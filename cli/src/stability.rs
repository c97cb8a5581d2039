//! The closed-loop analyses `dynsurf stability` reports, once for the command and the Python
//! package: each controller's loop linearised at the scenario's own plant (with margins), or
//! at every corner of a spread with the worst corner's margins.

use dynsurf_runtime::{
    ControlModel, ControllerKind, CornerAnalysis, LinearAnalysis, Scenario, Spread, StabilityError,
    analyse_corners, analyse_with, worst_corner_margins,
};

/// Each of `kinds` linearised at the scenario's own plant, with gain and delay margins.
pub fn at_scenario<M: ControlModel<NX>, const NX: usize>(
    scenario: &Scenario,
    kinds: &[ControllerKind],
) -> Result<Vec<LinearAnalysis>, StabilityError> {
    kinds
        .iter()
        .map(|k| analyse_with::<M, NX>(scenario, *k, &scenario.uncertainty, true))
        .collect()
}

/// Each of `kinds` at every corner of `spread`, the worst corner with its margins.
pub fn over_spread<M: ControlModel<NX>, const NX: usize>(
    scenario: &Scenario,
    kinds: &[ControllerKind],
    spread: &Spread,
) -> Vec<CornerAnalysis> {
    kinds
        .iter()
        .map(|k| {
            let mut c = analyse_corners::<M, NX>(scenario, *k, spread);
            worst_corner_margins::<M, NX>(scenario, *k, &mut c);
            c
        })
        .collect()
}

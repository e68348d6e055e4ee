//! TD(λ) with accumulating traces, and its importance-sampled off-policy variant.
//!
//! On-policy (Sutton 1988; thesis §2.4):
//! `δ = Z' + γ' wᵀx' − wᵀx`, `e ← γ_t λ e + x`, `w ← w + α δ e`.
//!
//! Off-policy TD(λ) weights the trace by the importance-sampling ratio:
//! `e ← ρ_t (γ_t λ e + x)`, `w ← w + α δ e`. It is a baseline: on Baird's counterexample it
//! diverges (thesis §7.2).

use super::{CheckedParams, Learner, StepSize, Transition, axpy, scale};

/// TD(λ) with accumulating traces; with `OFF_POLICY` the trace is weighted by `rho_t`. Use it as
/// [`Td`] or [`OffPolicyTd`].
#[derive(Clone, Debug)]
pub struct TdLambda<const OFF_POLICY: bool> {
    alpha: StepSize,
    lambda: f64,
    w: Vec<f64>,
    e: Vec<f64>,
}

/// On-policy TD(λ) with accumulating traces. It ignores `rho_t`.
pub type Td = TdLambda<false>;

/// Importance-sampled off-policy TD(λ).
pub type OffPolicyTd = TdLambda<true>;

impl<const OFF_POLICY: bool> TdLambda<OFF_POLICY> {
    /// TD(λ) over `n` features, all weights zero.
    pub fn new(n: usize, params: &CheckedParams) -> Self {
        Self {
            alpha: params.alpha(),
            lambda: params.lambda(),
            w: vec![0.0; n],
            e: vec![0.0; n],
        }
    }
}

impl<const OFF_POLICY: bool> Learner for TdLambda<OFF_POLICY> {
    fn update(&mut self, tr: &Transition<'_>) -> f64 {
        let alpha = self.alpha.at(tr.x_t);
        let delta = tr.z_tp1 + tr.gamma_tp1 * tr.x_tp1.dot(&self.w) - tr.x_t.dot(&self.w);
        scale(&mut self.e, tr.gamma_t * self.lambda);
        tr.x_t.add_scaled_to(1.0, &mut self.e);
        if OFF_POLICY {
            scale(&mut self.e, tr.rho_t);
        }
        axpy(&mut self.w, alpha * delta, &self.e);
        delta
    }

    learner_accessors!(
        if OFF_POLICY { "off-policy TD(λ)" } else { "TD(λ)" },
        off_policy: OFF_POLICY
    );
}

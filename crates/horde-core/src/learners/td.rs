//! TD(λ) with accumulating traces, and its importance-sampled off-policy variant.
//!
//! On-policy (Sutton 1988; thesis §2.4):
//! `δ = Z' + γ' wᵀx' − wᵀx`, `e ← γ_t λ e + x`, `w ← w + α δ e`.
//!
//! Off-policy TD(λ) weights the trace by the importance-sampling ratio:
//! `e ← ρ_t (γ_t λ e + x)`, `w ← w + α δ e`. It is a baseline: on Baird's counterexample it
//! diverges (thesis §7.2).

use super::{CheckedParams, Learner, StepSize, Transition, axpy, scale};

/// On-policy TD(λ) with accumulating traces. It ignores `rho_t`.
#[derive(Clone, Debug)]
pub struct Td {
    alpha: StepSize,
    lambda: f64,
    w: Vec<f64>,
    e: Vec<f64>,
}

impl Td {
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

impl Learner for Td {
    fn update(&mut self, tr: &Transition<'_>) -> f64 {
        let alpha = self.alpha.at(tr.x_t);
        let delta = tr.z_tp1 + tr.gamma_tp1 * tr.x_tp1.dot(&self.w) - tr.x_t.dot(&self.w);
        scale(&mut self.e, tr.gamma_t * self.lambda);
        tr.x_t.add_scaled_to(1.0, &mut self.e);
        axpy(&mut self.w, alpha * delta, &self.e);
        delta
    }

    fn weights(&self) -> &[f64] {
        &self.w
    }
    fn weights_mut(&mut self) -> &mut [f64] {
        &mut self.w
    }
    fn trace(&self) -> Option<&[f64]> {
        Some(&self.e)
    }
    fn name(&self) -> &'static str {
        "TD(λ)"
    }
    fn is_off_policy(&self) -> bool {
        false
    }
}

/// Importance-sampled off-policy TD(λ).
#[derive(Clone, Debug)]
pub struct OffPolicyTd {
    alpha: StepSize,
    lambda: f64,
    w: Vec<f64>,
    e: Vec<f64>,
}

impl OffPolicyTd {
    /// Off-policy TD(λ) over `n` features, all weights zero.
    pub fn new(n: usize, params: &CheckedParams) -> Self {
        Self {
            alpha: params.alpha(),
            lambda: params.lambda(),
            w: vec![0.0; n],
            e: vec![0.0; n],
        }
    }
}

impl Learner for OffPolicyTd {
    fn update(&mut self, tr: &Transition<'_>) -> f64 {
        let alpha = self.alpha.at(tr.x_t);
        let delta = tr.z_tp1 + tr.gamma_tp1 * tr.x_tp1.dot(&self.w) - tr.x_t.dot(&self.w);
        scale(&mut self.e, tr.gamma_t * self.lambda);
        tr.x_t.add_scaled_to(1.0, &mut self.e);
        scale(&mut self.e, tr.rho_t);
        axpy(&mut self.w, alpha * delta, &self.e);
        delta
    }

    fn weights(&self) -> &[f64] {
        &self.w
    }
    fn weights_mut(&mut self) -> &mut [f64] {
        &mut self.w
    }
    fn trace(&self) -> Option<&[f64]> {
        Some(&self.e)
    }
    fn name(&self) -> &'static str {
        "off-policy TD(λ)"
    }
    fn is_off_policy(&self) -> bool {
        true
    }
}

//! HTD(λ), hybrid temporal-difference learning (thesis Appendix A; White & White 2016).
//!
//! ```text
//! δ   = Z' + γ' wᵀx' − wᵀx
//! e   ← ρ_t (γ_t λ e + x)
//! e^μ ← γ_t λ e^μ + x
//! w   ← w + α [δ e + (x − γ'x') (e − e^μ)ᵀh]
//! h   ← h + α_h [δ e − (x − γ'x') (e^μ)ᵀh]
//! ```
//!
//! On-policy (`ρ = 1`) the two traces coincide and the `w` update is exactly TD(λ)'s.

use super::{CheckedParams, Learner, StepSize, Transition, axpy, dot, scale};

/// HTD(λ) with state-dependent γ and off-policy ρ.
#[derive(Clone, Debug)]
pub struct Htd {
    alpha: StepSize,
    alpha_h: StepSize,
    lambda: f64,
    w: Vec<f64>,
    h: Vec<f64>,
    e: Vec<f64>,
    e_mu: Vec<f64>,
}

impl Htd {
    /// HTD(λ) over `n` features, `w = h = 0`.
    pub fn new(n: usize, params: &CheckedParams) -> Self {
        Self {
            alpha: params.alpha(),
            alpha_h: params.alpha_h(),
            lambda: params.lambda(),
            w: vec![0.0; n],
            h: vec![0.0; n],
            e: vec![0.0; n],
            e_mu: vec![0.0; n],
        }
    }

    /// The secondary weights `h`.
    pub fn secondary_weights(&self) -> &[f64] {
        &self.h
    }
}

impl Learner for Htd {
    fn update(&mut self, tr: &Transition<'_>) -> f64 {
        let alpha = self.alpha.at(tr.x_t);
        let alpha_h = self.alpha_h.at(tr.x_t);
        let delta = tr.z_tp1 + tr.gamma_tp1 * tr.x_tp1.dot(&self.w) - tr.x_t.dot(&self.w);
        let decay = tr.gamma_t * self.lambda;
        scale(&mut self.e, decay);
        tr.x_t.add_scaled_to(1.0, &mut self.e);
        scale(&mut self.e, tr.rho_t);
        scale(&mut self.e_mu, decay);
        tr.x_t.add_scaled_to(1.0, &mut self.e_mu);
        let e_mu_dot_h = dot(&self.e_mu, &self.h);
        let diff_dot_h = dot(&self.e, &self.h) - e_mu_dot_h;
        // w ← w + α[δe + (x − γ'x')(e − e^μ)ᵀh]
        axpy(&mut self.w, alpha * delta, &self.e);
        tr.x_t.add_scaled_to(alpha * diff_dot_h, &mut self.w);
        tr.x_tp1
            .add_scaled_to(-alpha * tr.gamma_tp1 * diff_dot_h, &mut self.w);
        // h ← h + α_h[δe − (x − γ'x')(e^μ)ᵀh]
        if alpha_h != 0.0 {
            axpy(&mut self.h, alpha_h * delta, &self.e);
            tr.x_t.add_scaled_to(-alpha_h * e_mu_dot_h, &mut self.h);
            tr.x_tp1
                .add_scaled_to(alpha_h * tr.gamma_tp1 * e_mu_dot_h, &mut self.h);
        }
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
        "HTD(λ)"
    }
    fn is_off_policy(&self) -> bool {
        true
    }
}

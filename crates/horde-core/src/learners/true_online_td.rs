//! True online TD(λ) (van Seijen, Mahmood, Pilarski, Machado & Sutton 2016, Algorithm 1), with a
//! state-dependent termination.
//!
//! ```text
//! V = wᵀx,  V' = wᵀx'
//! δ = Z' + γ' V' − V
//! e ← γ_t λ e + α x − α γ_t λ (eᵀx) x          (dutch trace, with α_t inside)
//! w ← w + (δ + V − V_old) e − α (V − V_old) x
//! V_old ← V'
//! ```
//! Keeping α inside the trace makes it exact for a time-varying step size (`α₀/‖x_t‖₁` with
//! a varying number of active features); [`Learner::trace`] therefore returns a trace that
//! includes α.
//!
//! It equals the online λ-return algorithm exactly: after the last step of an episode its weights
//! are those of the forward view computed with the λ-returns of the whole episode
//! (`tests/learners.rs` checks this by brute force).

use super::{CheckedParams, Learner, StepSize, Transition, axpy, scale};

/// True online TD(λ) (on-policy; it ignores `rho_t`).
#[derive(Clone, Debug)]
pub struct TrueOnlineTd {
    alpha: StepSize,
    lambda: f64,
    w: Vec<f64>,
    e: Vec<f64>,
    v_old: f64,
}

impl TrueOnlineTd {
    /// True online TD(λ) over `n` features, all weights zero.
    pub fn new(n: usize, params: &CheckedParams) -> Self {
        Self {
            alpha: params.alpha(),
            lambda: params.lambda(),
            w: vec![0.0; n],
            e: vec![0.0; n],
            v_old: 0.0,
        }
    }
}

impl Learner for TrueOnlineTd {
    fn update(&mut self, tr: &Transition<'_>) -> f64 {
        let alpha = self.alpha.at(tr.x_t);
        let v = tr.x_t.dot(&self.w);
        let v_tp1 = tr.x_tp1.dot(&self.w);
        let delta = tr.z_tp1 + tr.gamma_tp1 * v_tp1 - v;
        let decay = tr.gamma_t * self.lambda;
        let e_dot_x = tr.x_t.dot(&self.e);
        scale(&mut self.e, decay);
        tr.x_t
            .add_scaled_to(alpha - alpha * decay * e_dot_x, &mut self.e);
        axpy(&mut self.w, delta + v - self.v_old, &self.e);
        tr.x_t.add_scaled_to(-alpha * (v - self.v_old), &mut self.w);
        self.v_old = v_tp1;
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
        "true online TD(λ)"
    }
    fn is_off_policy(&self) -> bool {
        false
    }
}

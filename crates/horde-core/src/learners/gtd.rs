//! Gradient-TD learners of state values: GTD(λ) (Maei 2011) and GTD2 (Sutton et al. 2009).
//!
//! GTD(λ), TDC when λ = 0:
//! ```text
//! δ = Z' + γ' wᵀx' − wᵀx
//! e ← ρ_t (γ_t λ e + x)
//! w ← w + α (δ e − γ' (1 − λ) (eᵀh) x')
//! h ← h + α_h (δ e − (hᵀx) x)
//! ```
//!
//! GTD2 (λ = 0; the thesis prints `x − γx`, corrected here to `x − γ'x'`), off-policy with
//! `e = ρ_t x`:
//! ```text
//! w ← w + α (x − γ'x') (eᵀh)      i.e. α ρ_t (x − γ'x') (xᵀh)
//! h ← h + α_h (δ e − (hᵀx) x)     i.e. α_h (ρ_t δ − hᵀx) x
//! ```

use super::{CheckedParams, Learner, StepSize, Transition, axpy, dot, scale};

/// GTD(λ) with state-dependent γ and off-policy ρ.
#[derive(Clone, Debug)]
pub struct Gtd {
    alpha: StepSize,
    alpha_h: StepSize,
    lambda: f64,
    w: Vec<f64>,
    h: Vec<f64>,
    e: Vec<f64>,
}

impl Gtd {
    /// GTD(λ) over `n` features, `w = h = 0`.
    pub fn new(n: usize, params: &CheckedParams) -> Self {
        Self {
            alpha: params.alpha(),
            alpha_h: params.alpha_h(),
            lambda: params.lambda(),
            w: vec![0.0; n],
            h: vec![0.0; n],
            e: vec![0.0; n],
        }
    }

    /// The secondary weights `h`.
    pub fn secondary_weights(&self) -> &[f64] {
        &self.h
    }

    /// The secondary weights, for experiments that fix them (e.g. `h = h*`, thesis Fig. 7.4).
    pub fn secondary_weights_mut(&mut self) -> &mut [f64] {
        &mut self.h
    }
}

impl Learner for Gtd {
    fn update(&mut self, tr: &Transition<'_>) -> f64 {
        let alpha = self.alpha.at(tr.x_t);
        let alpha_h = self.alpha_h.at(tr.x_t);
        let delta = tr.z_tp1 + tr.gamma_tp1 * tr.x_tp1.dot(&self.w) - tr.x_t.dot(&self.w);
        scale(&mut self.e, tr.gamma_t * self.lambda);
        tr.x_t.add_scaled_to(1.0, &mut self.e);
        scale(&mut self.e, tr.rho_t);
        let e_dot_h = dot(&self.e, &self.h);
        let h_dot_x = tr.x_t.dot(&self.h);
        // w ← w + α(δe − γ'(1−λ)(eᵀh)x')
        axpy(&mut self.w, alpha * delta, &self.e);
        tr.x_tp1.add_scaled_to(
            -alpha * tr.gamma_tp1 * (1.0 - self.lambda) * e_dot_h,
            &mut self.w,
        );
        // h ← h + α_h(δe − (hᵀx)x)
        if alpha_h != 0.0 {
            axpy(&mut self.h, alpha_h * delta, &self.e);
            tr.x_t.add_scaled_to(-alpha_h * h_dot_x, &mut self.h);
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
        "GTD(λ)"
    }
    fn is_off_policy(&self) -> bool {
        true
    }
}

/// GTD2 (λ = 0) with state-dependent γ and off-policy ρ. The `lambda` parameter is not used.
#[derive(Clone, Debug)]
pub struct Gtd2 {
    alpha: StepSize,
    alpha_h: StepSize,
    w: Vec<f64>,
    h: Vec<f64>,
    /// `e = ρ_t x_t`, kept dense so that RUPEE can read it like any other trace.
    e: Vec<f64>,
}

impl Gtd2 {
    /// GTD2 over `n` features, `w = h = 0`.
    pub fn new(n: usize, params: &CheckedParams) -> Self {
        Self {
            alpha: params.alpha(),
            alpha_h: params.alpha_h(),
            w: vec![0.0; n],
            h: vec![0.0; n],
            e: vec![0.0; n],
        }
    }

    /// The secondary weights `h`.
    pub fn secondary_weights(&self) -> &[f64] {
        &self.h
    }
}

impl Learner for Gtd2 {
    fn update(&mut self, tr: &Transition<'_>) -> f64 {
        let alpha = self.alpha.at(tr.x_t);
        let alpha_h = self.alpha_h.at(tr.x_t);
        let delta = tr.z_tp1 + tr.gamma_tp1 * tr.x_tp1.dot(&self.w) - tr.x_t.dot(&self.w);
        self.e.fill(0.0);
        tr.x_t.add_scaled_to(tr.rho_t, &mut self.e);
        let h_dot_x = tr.x_t.dot(&self.h);
        let e_dot_h = tr.rho_t * h_dot_x;
        // w ← w + α(x − γ'x')(eᵀh)
        tr.x_t.add_scaled_to(alpha * e_dot_h, &mut self.w);
        tr.x_tp1
            .add_scaled_to(-alpha * tr.gamma_tp1 * e_dot_h, &mut self.w);
        // h ← h + α_h(δe − (hᵀx)x)
        tr.x_t
            .add_scaled_to(alpha_h * (tr.rho_t * delta - h_dot_x), &mut self.h);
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
        "GTD2"
    }
    fn is_off_policy(&self) -> bool {
        true
    }
}

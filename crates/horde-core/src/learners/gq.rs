//! GQ(λ) (Maei & Sutton 2010) and Greedy-GQ(λ) on state-action features.
//!
//! With `x_a = x(S_t, A_t)` and the expected next features
//! `x̄' = Σ_a π(a|S_{t+1}) x(S_{t+1}, a)` (the thesis prints `x(S_t)` inside the sum: a typo):
//! ```text
//! δ = Z' + γ' wᵀx̄' − wᵀx_a
//! e ← x_a + ρ_t γ_t λ e
//! w ← w + α (δ e − γ' (1 − λ) (eᵀh) x̄')
//! h ← h + α_h (δ e − (hᵀx_a) x_a)
//! ```
//! With `trace_max = m` every component of `e` is clipped to `[−m, m]` after its update (RLPark's
//! bounded traces).
//!
//! Greedy-GQ(λ) is GQ(λ) whose target policy is greedy in its own `q̂ = wᵀx(s, ·)`, ties broken
//! uniformly; `rho_t` and `x̄'` are computed from the current weights before the update.

use super::{CheckedParams, Learner, StepSize, Transition, axpy, dot, scale};
use crate::{SparseVec, SparseVecRef};

/// GQ(λ) with a fixed target policy (the caller supplies `x_a`, `x̄'` and `rho_t`).
#[derive(Clone, Debug)]
pub struct Gq {
    alpha: StepSize,
    alpha_h: StepSize,
    lambda: f64,
    trace_max: Option<f64>,
    w: Vec<f64>,
    h: Vec<f64>,
    e: Vec<f64>,
}

impl Gq {
    /// GQ(λ) over `n` state-action features, `w = h = 0`.
    pub fn new(n: usize, params: &CheckedParams) -> Self {
        Self {
            alpha: params.alpha(),
            alpha_h: params.alpha_h(),
            lambda: params.lambda(),
            trace_max: params.trace_max(),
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

impl Learner for Gq {
    /// `tr.x_t` is `x(S_t, A_t)`, `tr.x_tp1` is `x̄_{t+1}`.
    fn update(&mut self, tr: &Transition<'_>) -> f64 {
        let alpha = self.alpha.at(tr.x_t);
        let alpha_h = self.alpha_h.at(tr.x_t);
        let x_a = tr.x_t;
        let x_bar_tp1 = tr.x_tp1;
        let delta = tr.z_tp1 + tr.gamma_tp1 * x_bar_tp1.dot(&self.w) - x_a.dot(&self.w);
        scale(&mut self.e, tr.rho_t * tr.gamma_t * self.lambda);
        x_a.add_scaled_to(1.0, &mut self.e);
        if let Some(m) = self.trace_max {
            for e_i in &mut self.e {
                *e_i = e_i.clamp(-m, m);
            }
        }
        let e_dot_h = dot(&self.e, &self.h);
        let h_dot_x = x_a.dot(&self.h);
        axpy(&mut self.w, alpha * delta, &self.e);
        x_bar_tp1.add_scaled_to(
            -alpha * tr.gamma_tp1 * (1.0 - self.lambda) * e_dot_h,
            &mut self.w,
        );
        if alpha_h != 0.0 {
            axpy(&mut self.h, alpha_h * delta, &self.e);
            x_a.add_scaled_to(-alpha_h * h_dot_x, &mut self.h);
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
        "GQ(λ)"
    }
    fn is_off_policy(&self) -> bool {
        true
    }
}

/// The greedy policy in `q̂(s, a) = wᵀx(s, a)`: probability `1/k` on each of the `k` maximising
/// actions, 0 elsewhere. `x_actions[a]` is `x(s, a)`.
pub fn greedy_probabilities(w: &[f64], x_actions: &[SparseVec]) -> Vec<f64> {
    let q: Vec<f64> = x_actions.iter().map(|x| x.dot(w)).collect();
    let best = q.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let ties = q.iter().filter(|&&v| v == best).count().max(1);
    q.iter()
        .map(|&v| if v == best { 1.0 / ties as f64 } else { 0.0 })
        .collect()
}

/// One control transition for [`GreedyGq`]: the state-action features of every action in `S_t`
/// and in `S_{t+1}`, the action taken and its behaviour probability.
#[derive(Clone, Copy, Debug)]
pub struct ControlTransition<'a> {
    /// `x(S_t, a)` for every action `a`.
    pub x_t_actions: &'a [SparseVec],
    pub a_t: usize,
    /// `μ(A_t|S_t)`.
    pub mu_t: f64,
    pub z_tp1: f64,
    pub gamma_t: f64,
    pub gamma_tp1: f64,
    /// `x(S_{t+1}, a)` for every action `a`.
    pub x_tp1_actions: &'a [SparseVec],
}

/// Greedy-GQ(λ): a control demon whose target policy is greedy in its own `q̂`.
#[derive(Clone, Debug)]
pub struct GreedyGq {
    gq: Gq,
}

impl GreedyGq {
    /// Greedy-GQ(λ) over `n` state-action features.
    pub fn new(n: usize, params: &CheckedParams) -> Self {
        Self {
            gq: Gq::new(n, params),
        }
    }

    /// The greedy target policy `π(·|s)` for the state whose action features are `x_actions`.
    pub fn policy(&self, x_actions: &[SparseVec]) -> Vec<f64> {
        greedy_probabilities(&self.gq.w, x_actions)
    }

    /// Learns from one control transition; returns `delta`.
    pub fn update_control(&mut self, tr: &ControlTransition<'_>) -> f64 {
        let pi_t = self.policy(tr.x_t_actions);
        let pi_tp1 = self.policy(tr.x_tp1_actions);
        let n = self.gq.w.len();
        let x_bar_tp1 = SparseVec::weighted_sum(
            n,
            pi_tp1
                .iter()
                .zip(tr.x_tp1_actions)
                .map(|(&p, x)| (p, SparseVecRef(x))),
        );
        let rho_t = pi_t[tr.a_t] / tr.mu_t;
        self.gq.update(&Transition {
            x_t: &tr.x_t_actions[tr.a_t],
            x_tp1: &x_bar_tp1,
            rho_t,
            z_tp1: tr.z_tp1,
            gamma_t: tr.gamma_t,
            gamma_tp1: tr.gamma_tp1,
        })
    }

    /// The greedy action in `S` (the lowest index among ties; use [`policy`](Self::policy) for
    /// the uniform tie-breaking distribution).
    pub fn greedy_action(&self, x_actions: &[SparseVec]) -> usize {
        let p = self.policy(x_actions);
        p.iter().position(|&v| v > 0.0).unwrap_or(0)
    }

    /// The GQ(λ) learner inside.
    pub fn learner(&self) -> &Gq {
        &self.gq
    }

    /// The GQ(λ) learner inside, mutably (for scripted weight changes).
    pub fn learner_mut(&mut self) -> &mut Gq {
        &mut self.gq
    }
}

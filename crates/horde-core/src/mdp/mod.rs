//! Small finite MDPs with known dynamics, for exact learning-quality checks (thesis
//! §2.6, §7).
//!
//! # Representation: γ lives on transitions, terminals are not states
//!
//! A [`FiniteMdp`] has `S` real states, each with a feature vector `x(s)` (row `s` of `X`, an
//! `S × n` matrix), and in each state a set of actions with target and behaviour probabilities
//! `π(a|s)`, `μ(a|s)`. Taking action `a` in `s` yields one of several [`Outcome`]s with
//! probability `p(o|s,a)`: a next state `s'_o`, a cumulant `Z_{t+1} = z_o` and a termination
//! `γ_{t+1} = γ_o`. The termination is the γ of the next state in the thesis's sense (§4.1), but
//! it is stored on the transition: entering a terminal state is modelled as a transition *into
//! the restart state* with `γ_{t+1} = 0` and the terminal cumulant on it. The terminal itself is
//! no state of the model (its value is 0 and it passes straight on to the restart), so every
//! state has a feature vector and the learners see exactly the stream they would see on the
//! robot: `γ_{t+1} = 0` ends an episode, and the `γ_t = 0` of the next transition clears the
//! trace.
//!
//! # Exact MSPBE (thesis §2.6, with state-dependent γ)
//!
//! From the model,
//! ```text
//! P_π(s, s')     = Σ_a π(a|s) Σ_o p(o|s,a) 1[s'_o = s']           (restarts included)
//! (P_πΓ)(s, s')  = Σ_a π(a|s) Σ_o p(o|s,a) γ_o 1[s'_o = s']       (P_π ∘ Γ: discounted)
//! R_π(s)         = Σ_a π(a|s) Σ_o p(o|s,a) z_o                    (expected Z_{t+1})
//! P_μ likewise, and d_μ its stationary distribution (d_μᵀ P_μ = d_μᵀ), B = diag(d_μ).
//! ```
//! The true values solve the Bellman equation `v = R_π + P_πΓ v`: `v = (I − P_πΓ)⁻¹ R_π`.
//!
//! GTD(λ)'s expected update is `E_μ[δ_t e_t]` with `δ_t = Z_{t+1} + γ_{t+1} wᵀx_{t+1} − wᵀx_t`
//! and `e_t = ρ_t (γ_t λ e_{t−1} + x_t) = ρ_t ẽ_t`. Given `S_t = s`, `ẽ_t` depends only on the
//! past and `ρ_t δ_t` only on `(A_t, S_{t+1})`, so by the Markov property
//! `E_μ[δ_t e_t | S_t = s] = E_μ[ẽ_t | S_t = s] · E_π[δ_t | S_t = s]`, and
//! `E_π[δ_t | S_t = s] = (R_π + P_πΓ X w − X w)(s)` (the importance ratio turns μ's action
//! probabilities into π's). For the trace, let `f(s) = d_μ(s) E_μ[ẽ_t | S_t = s]`. In the
//! stationary process,
//! ```text
//! f(s) = d_μ(s) x(s) + λ Σ_s̄ E_μ[ρ_{t−1} γ_t 1[S_t = s] | S_{t−1} = s̄] f(s̄)
//!      = d_μ(s) x(s) + λ Σ_s̄ (P_πΓ)(s̄, s) f(s̄),
//! ```
//! so the rows `f(s)ᵀ` form `F = (I − λ (P_πΓ)ᵀ)⁻¹ B X` and
//! ```text
//! E_μ[δ e] = Fᵀ (R_π + P_πΓ X w − X w) = b − A w,
//! A = Xᵀ B (I − λ P_πΓ)⁻¹ (I − P_πΓ) X,      b = Xᵀ B (I − λ P_πΓ)⁻¹ R_π.
//! ```
//! With `C = E_μ[x xᵀ] = Xᵀ B X`, the MSPBE (thesis eq. 2.18) is
//! `MSPBE(w) = (b − Aw)ᵀ C⁻¹ (b − Aw)`, and GTD(λ)'s secondary weights aim at
//! `h*(w) = C⁻¹ (b − Aw)` (thesis eq. 7.1). With a constant γ, `P_πΓ = γ P_π` and these are the
//! thesis's `A` and `b`. Where `C` is singular (Baird's `X` is 7 × 8, rank 7)
//! its pseudo-inverse is used: `b − Aw` lies in the range of `Xᵀ`, which is the range of `C`.
//!
//! The γ in the trace decay is `γ_t`, the termination of the transition that *entered* `S_t`: a
//! learner fed from [`FiniteMdp::step`] must get as `gamma_t` the previous sample's `gamma_tp1`
//! (0 on the very first step), which [`FiniteMdp::transition`] makes explicit.
//!
//! The instances are the Markov chain of thesis §7.1 ([`chain`]) and Baird's counterexample
//! ([`baird`]); the MSPBE is computed by [`MspbeModel`].

mod baird;
mod chain;
mod mspbe;

pub use baird::{BAIRD_GAMMA, BAIRD_INITIAL_WEIGHTS, BAIRD_STATES, BairdAction, baird};
pub use chain::{
    CHAIN_INSTANCES, CHAIN_STATES, ChainAction, ChainInstance, chain, chain_instances,
    chain_with_features, dependent_features,
};
pub use mspbe::{MspbeModel, exact_mspbe, h_star, rmspbe};

use nalgebra::{DMatrix, DVector};
use rand::Rng;

use super::learners::Transition;
use super::{HordeError, SparseVec};

/// Tolerance on probability sums.
const PROBABILITY_TOLERANCE: f64 = 1e-9;

/// One possible result of taking an action: next state, cumulant `Z_{t+1}`, termination
/// `γ_{t+1}`, with its probability.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Outcome {
    pub next_state: usize,
    pub probability: f64,
    pub z_tp1: f64,
    pub gamma_tp1: f64,
}

/// One action of one state: its target and behaviour probabilities and its outcomes.
#[derive(Clone, Debug, PartialEq)]
pub struct ActionModel {
    /// `π(a|s)`.
    pub pi: f64,
    /// `μ(a|s)`.
    pub mu: f64,
    pub outcomes: Vec<Outcome>,
}

/// One sampled transition from state `S_t` under the behaviour policy μ.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sample {
    /// `A_t`, drawn from `μ(·|S_t)`.
    pub action: usize,
    /// `S_{t+1}` (the restart state after a termination).
    pub next_state: usize,
    pub z_tp1: f64,
    pub gamma_tp1: f64,
    /// `ρ_t = π(A_t|S_t) / μ(A_t|S_t)`.
    pub rho_t: f64,
}

/// A finite MDP with features, target and behaviour policies (see the module doc).
#[derive(Clone, Debug)]
pub struct FiniteMdp {
    features: DMatrix<f64>,
    rows: Vec<SparseVec>,
    actions: Vec<Vec<ActionModel>>,
    start: Vec<f64>,
    d_mu: DVector<f64>,
}

fn invalid(name: &'static str, value: f64, allowed: &'static str) -> HordeError {
    HordeError::InvalidParameter {
        name,
        value,
        allowed,
    }
}

fn check_distribution(
    name: &'static str,
    probabilities: impl Iterator<Item = f64>,
) -> Result<(), HordeError> {
    let mut sum = 0.0;
    for p in probabilities {
        if !(p.is_finite() && p >= 0.0) {
            return Err(invalid(name, p, "a probability must be finite and ≥ 0"));
        }
        sum += p;
    }
    if (sum - 1.0).abs() > PROBABILITY_TOLERANCE {
        return Err(invalid(name, sum, "probabilities must sum to 1"));
    }
    Ok(())
}

/// Draws an index from a discrete distribution given by `weights` (summing to 1).
fn draw<R: Rng + ?Sized>(rng: &mut R, weights: impl Iterator<Item = f64>) -> usize {
    let u: f64 = rng.random();
    let mut cumulative = 0.0;
    let mut last_positive = 0;
    for (i, p) in weights.enumerate() {
        if p > 0.0 {
            cumulative += p;
            last_positive = i;
            if u < cumulative {
                return i;
            }
        }
    }
    // Rounding left the sum a hair below 1 and u above it.
    last_positive
}

impl FiniteMdp {
    /// Builds and checks an MDP: `features` is `S × n`; `actions[s]` lists the actions of state
    /// `s`; `start` is the distribution of the first state.
    ///
    /// Checks: consistent sizes; π, μ, the outcome probabilities and `start` are distributions;
    /// `μ(a|s) > 0` wherever `π(a|s) > 0` (coverage); next states in range; `γ ∈ [0, 1]`;
    /// finite cumulants and features; and that `P_μ` has a unique stationary distribution.
    pub fn new(
        features: DMatrix<f64>,
        actions: Vec<Vec<ActionModel>>,
        start: Vec<f64>,
    ) -> Result<Self, HordeError> {
        let n_states = features.nrows();
        if n_states == 0 || actions.len() != n_states || start.len() != n_states {
            return Err(HordeError::DimensionMismatch(format!(
                "an MDP needs one feature row, action list and start probability per state: \
                 {n_states} rows, {} action lists, {} start probabilities",
                actions.len(),
                start.len()
            )));
        }
        if features.iter().any(|x| !x.is_finite()) {
            return Err(invalid("features", f64::NAN, "features must be finite"));
        }
        check_distribution("start", start.iter().copied())?;
        for state_actions in &actions {
            if state_actions.is_empty() {
                return Err(HordeError::DimensionMismatch(
                    "every state needs at least one action".into(),
                ));
            }
            check_distribution("pi", state_actions.iter().map(|a| a.pi))?;
            check_distribution("mu", state_actions.iter().map(|a| a.mu))?;
            for action in state_actions {
                if action.pi > 0.0 && action.mu <= 0.0 {
                    return Err(invalid(
                        "mu",
                        action.mu,
                        "μ(a|s) must be > 0 wherever π(a|s) > 0 (coverage)",
                    ));
                }
                check_distribution(
                    "outcome probability",
                    action.outcomes.iter().map(|o| o.probability),
                )?;
                for o in &action.outcomes {
                    if o.next_state >= n_states {
                        return Err(HordeError::IndexOutOfRange {
                            index: o.next_state,
                            n: n_states,
                        });
                    }
                    if !(0.0..=1.0).contains(&o.gamma_tp1) {
                        return Err(HordeError::InvalidGamma(o.gamma_tp1));
                    }
                    if !o.z_tp1.is_finite() {
                        return Err(invalid("z_tp1", o.z_tp1, "cumulants must be finite"));
                    }
                }
            }
        }
        let rows = features
            .row_iter()
            .map(|row| SparseVec::from_dense(&row.iter().copied().collect::<Vec<_>>()))
            .collect();
        let mut mdp = Self {
            features,
            rows,
            actions,
            start,
            d_mu: DVector::zeros(n_states),
        };
        mdp.d_mu = stationary_distribution(&mdp.p_mu())?;
        Ok(mdp)
    }

    /// Number of states `S`.
    pub fn n_states(&self) -> usize {
        self.features.nrows()
    }

    /// Number of features `n`.
    pub fn n_features(&self) -> usize {
        self.features.ncols()
    }

    /// The feature matrix `X` (`S × n`, row `s` is `x(s)ᵀ`).
    pub fn features(&self) -> &DMatrix<f64> {
        &self.features
    }

    /// `x(s)` as a sparse vector.
    pub fn x(&self, state: usize) -> &SparseVec {
        &self.rows[state]
    }

    /// The actions of state `s`.
    pub fn actions(&self, state: usize) -> &[ActionModel] {
        &self.actions[state]
    }

    /// The start distribution.
    pub fn start(&self) -> &[f64] {
        &self.start
    }

    /// `Σ_a p(a|s) Σ_o p(o|s,a) weight(o)` into the matrix entry `(s, s'_o)`, for policy `p`.
    fn transition_matrix(
        &self,
        policy: impl Fn(&ActionModel) -> f64,
        weight: impl Fn(&Outcome) -> f64,
    ) -> DMatrix<f64> {
        let n = self.n_states();
        let mut p = DMatrix::zeros(n, n);
        for (s, state_actions) in self.actions.iter().enumerate() {
            for a in state_actions {
                for o in &a.outcomes {
                    p[(s, o.next_state)] += policy(a) * o.probability * weight(o);
                }
            }
        }
        p
    }

    /// `P_π`, the state-to-state transition matrix under the target policy (restarts
    /// included).
    pub fn p_pi(&self) -> DMatrix<f64> {
        self.transition_matrix(|a| a.pi, |_| 1.0)
    }

    /// `P_μ`, the state-to-state transition matrix under the behaviour policy.
    pub fn p_mu(&self) -> DMatrix<f64> {
        self.transition_matrix(|a| a.mu, |_| 1.0)
    }

    /// `P_π ∘ Γ`: `(s, s') ↦ E_π[γ_{t+1} 1[S_{t+1} = s'] | S_t = s]`, the transition
    /// probabilities weighted by the termination of each transition.
    pub fn p_pi_gamma(&self) -> DMatrix<f64> {
        self.transition_matrix(|a| a.pi, |o| o.gamma_tp1)
    }

    /// `R_π(s) = E_π[Z_{t+1} | S_t = s]`.
    pub fn r_pi(&self) -> DVector<f64> {
        DVector::from_iterator(
            self.n_states(),
            self.actions.iter().map(|state_actions| {
                state_actions
                    .iter()
                    .map(|a| {
                        a.pi * a
                            .outcomes
                            .iter()
                            .map(|o| o.probability * o.z_tp1)
                            .sum::<f64>()
                    })
                    .sum::<f64>()
            }),
        )
    }

    /// `d_μ`, the stationary distribution of `P_μ`.
    pub fn d_mu(&self) -> &DVector<f64> {
        &self.d_mu
    }

    /// The true values `v_π = (I − P_πΓ)⁻¹ R_π`, `None` when `I − P_πΓ` is singular (π never
    /// terminates and γ = 1).
    pub fn true_values(&self) -> Option<DVector<f64>> {
        let n = self.n_states();
        (DMatrix::identity(n, n) - self.p_pi_gamma())
            .lu()
            .solve(&self.r_pi())
    }

    /// Draws the first state from the start distribution.
    pub fn reset<R: Rng + ?Sized>(&self, rng: &mut R) -> usize {
        draw(rng, self.start.iter().copied())
    }

    /// Draws `A_t ~ μ(·|state)` and an outcome, and returns the transition with its importance
    /// ratio `ρ_t = π(A_t|S_t)/μ(A_t|S_t)`.
    ///
    /// # Panics
    /// If `state` is out of range.
    pub fn step<R: Rng + ?Sized>(&self, state: usize, rng: &mut R) -> Sample {
        let state_actions = &self.actions[state];
        let action = draw(rng, state_actions.iter().map(|a| a.mu));
        let a = &state_actions[action];
        let o = a.outcomes[draw(rng, a.outcomes.iter().map(|o| o.probability))];
        Sample {
            action,
            next_state: o.next_state,
            z_tp1: o.z_tp1,
            gamma_tp1: o.gamma_tp1,
            rho_t: a.pi / a.mu,
        }
    }

    /// The learner's view of a sample drawn in `state`: `x_t = x(state)`,
    /// `x_tp1 = x(next_state)`, and `gamma_t` the termination of the transition that entered
    /// `state` (the previous sample's `gamma_tp1`; 0 on the first step).
    pub fn transition(&self, state: usize, sample: &Sample, gamma_t: f64) -> Transition<'_> {
        Transition {
            x_t: &self.rows[state],
            x_tp1: &self.rows[sample.next_state],
            rho_t: sample.rho_t,
            z_tp1: sample.z_tp1,
            gamma_t,
            gamma_tp1: sample.gamma_tp1,
        }
    }
}

/// The stationary distribution `d` of a stochastic matrix `P` (`dᵀP = dᵀ`, `Σ d = 1`), by a
/// linear solve of `(Pᵀ − I) d = 0` with one equation replaced by the normalisation. An error
/// when it is not unique (several closed classes).
fn stationary_distribution(p: &DMatrix<f64>) -> Result<DVector<f64>, HordeError> {
    let n = p.nrows();
    let mut m = p.transpose() - DMatrix::identity(n, n);
    m.row_mut(n - 1).fill(1.0);
    let mut rhs = DVector::zeros(n);
    rhs[n - 1] = 1.0;
    let not_unique = || {
        invalid(
            "P_mu",
            f64::NAN,
            "the behaviour chain must have a unique stationary distribution",
        )
    };
    let d = m.lu().solve(&rhs).ok_or_else(not_unique)?;
    let residual = (p.transpose() * &d - &d).amax();
    if !(residual < 1e-9 && d.iter().all(|&x| x > -1e-12)) {
        return Err(not_unique());
    }
    Ok(d.map(|x| x.max(0.0)))
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn stationary_distribution_of_a_two_state_chain() {
        let p = DMatrix::from_row_slice(2, 2, &[0.9, 0.1, 0.5, 0.5]);
        let d = stationary_distribution(&p).unwrap();
        assert!((d[0] - 5.0 / 6.0).abs() < 1e-12 && (d[1] - 1.0 / 6.0).abs() < 1e-12);
        // Two closed classes: not unique.
        assert!(stationary_distribution(&DMatrix::identity(2, 2)).is_err());
    }

    #[test]
    fn new_rejects_inconsistent_models() {
        let x = DMatrix::identity(1, 1);
        let stay = |pi: f64, mu: f64, p: f64| ActionModel {
            pi,
            mu,
            outcomes: vec![Outcome {
                next_state: 0,
                probability: p,
                z_tp1: 0.0,
                gamma_tp1: 0.5,
            }],
        };
        assert!(FiniteMdp::new(x.clone(), vec![vec![stay(1.0, 1.0, 1.0)]], vec![1.0]).is_ok());
        assert!(FiniteMdp::new(x.clone(), vec![vec![stay(1.0, 1.0, 0.5)]], vec![1.0]).is_err());
        assert!(FiniteMdp::new(x.clone(), vec![vec![stay(0.9, 1.0, 1.0)]], vec![1.0]).is_err());
        assert!(FiniteMdp::new(x.clone(), vec![vec![stay(1.0, 1.0, 1.0)]], vec![0.5]).is_err());
        assert!(FiniteMdp::new(x.clone(), vec![], vec![1.0]).is_err());
        let no_coverage = vec![vec![stay(1.0, 0.0, 1.0), stay(0.0, 1.0, 1.0)]];
        assert!(FiniteMdp::new(x, no_coverage, vec![1.0]).is_err());
    }

    /// The sampler's frequencies match the model: on the off-policy chain, the empirical
    /// `E_μ[ρ 1[S'=s'] | S=s]` tends to `P_π` and state visits to `d_μ`.
    #[test]
    fn sampler_matches_the_model() {
        let mdp = chain(0.6, 0.4).unwrap();
        let n = mdp.n_states();
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let mut visits = vec![0.0; n];
        let mut weighted = DMatrix::<f64>::zeros(n, n);
        let mut s = mdp.reset(&mut rng);
        let steps = 200_000;
        for _ in 0..steps {
            let sample = mdp.step(s, &mut rng);
            visits[s] += 1.0;
            weighted[(s, sample.next_state)] += sample.rho_t;
            s = sample.next_state;
        }
        let p_pi = mdp.p_pi();
        for i in 0..n {
            let d = visits[i] / steps as f64;
            assert!(
                (d - mdp.d_mu()[i]).abs() < 0.01,
                "d_mu[{i}]: {d} vs {}",
                mdp.d_mu()[i]
            );
            for j in 0..n {
                let p = weighted[(i, j)] / visits[i];
                assert!((p - p_pi[(i, j)]).abs() < 0.02, "P_pi[{i},{j}]: {p}");
            }
        }
    }
}

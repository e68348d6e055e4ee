//! Linear learners of general value functions.
//!
//! Each learner here is a *reference* implementation: it follows its paper's equations literally,
//! with dense weight and trace vectors and sparse features, so that it can be read against the
//! maths and used to check faster code. All of them take one [`Transition`] at a time, in the
//! notation of the papers: `x_t`, `x_tp1`, `rho_t`, `z_tp1`, `gamma_t`, `gamma_tp1`.
//!
//! State-dependent termination is handled the same way everywhere: the eligibility trace decays
//! with `gamma_t` (so `gamma_t = 0` starts a new episode and clears the trace) and the TD target
//! bootstraps with `gamma_tp1` (so `gamma_tp1 = 0` ends one; `x_tp1` is then not used by the
//! target). There is no hidden "episode start" flag.

/// The [`Learner`] methods every learner here shares, for one whose primary weights and trace
/// are its fields `w` and `e`: `learner_accessors!("TD(λ)", off_policy: false)` inside its
/// `impl Learner` writes `weights`, `weights_mut`, `trace`, `name` and `is_off_policy`.
macro_rules! learner_accessors {
    ($name:expr, off_policy: $off_policy:expr) => {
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
            $name
        }
        fn is_off_policy(&self) -> bool {
            $off_policy
        }
    };
}

mod gq;
mod gtd;
mod htd;
mod lstd;
mod td;
mod true_online_td;

pub use gq::{ControlTransition, Gq, GreedyGq, greedy_probabilities};
pub use gtd::{Gtd, Gtd2};
pub use htd::Htd;
pub use lstd::Lstd;
pub use td::{OffPolicyTd, Td, TdLambda};
pub use true_online_td::TrueOnlineTd;

use serde::{Deserialize, Serialize};

use super::{HordeError, SparseVec};

/// One transition `(x_t, A_t, Z_{t+1}, x_{t+1})` as a learner sees it.
///
/// For state-action learners (GQ(λ)), `x_t` is `x(S_t, A_t)` and `x_tp1` is the expected next
/// feature vector `x̄_{t+1} = Σ_a π(a|S_{t+1}) x(S_{t+1}, a)`.
#[derive(Clone, Copy, Debug)]
pub struct Transition<'a> {
    pub x_t: &'a SparseVec,
    pub x_tp1: &'a SparseVec,
    /// Importance-sampling ratio `π(A_t|S_t) / μ(A_t|S_t)`; 1 on-policy.
    pub rho_t: f64,
    pub z_tp1: f64,
    pub gamma_t: f64,
    pub gamma_tp1: f64,
}

/// An online linear learner of one value function.
pub trait Learner: Send + Sync + std::fmt::Debug {
    /// Learns from one transition and returns the TD error `delta` it used.
    fn update(&mut self, tr: &Transition<'_>) -> f64;

    /// The prediction `wᵀx` for a feature vector.
    fn predict(&self, x: &SparseVec) -> f64 {
        x.dot(self.weights())
    }

    /// The primary weights `w`.
    fn weights(&self) -> &[f64];

    /// The primary weights, for scripted changes such as negating them.
    fn weights_mut(&mut self) -> &mut [f64];

    /// The eligibility trace `e` after the last update (used by RUPEE), if the learner has one.
    fn trace(&self) -> Option<&[f64]>;

    /// The learner's name as the papers write it, e.g. `"GTD(λ)"`.
    fn name(&self) -> &'static str;

    /// True when this learner corrects for off-policy sampling (uses `rho_t`).
    fn is_off_policy(&self) -> bool;
}

/// A step size, constant or normalised by the number of active features: `α = α₀ / ‖x_t‖₁`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StepSize {
    /// A constant `α`.
    Constant(f64),
    /// `α₀ / ‖x_t‖₁`, the thesis's normalisation (e.g. 0.1/457 with 457 active binary features).
    PerActiveFeature(f64),
}

impl StepSize {
    /// The step size for feature vector `x_t`. A zero vector gets `α₀` (its update is zero anyway).
    #[inline]
    pub fn at(&self, x_t: &SparseVec) -> f64 {
        match self {
            StepSize::Constant(alpha) => *alpha,
            StepSize::PerActiveFeature(_) => self.for_norm(x_t.l1_norm()),
        }
    }

    /// The step size for a feature vector whose `‖x_t‖₁` is `norm` (computed once for many
    /// demons).
    #[inline]
    pub fn for_norm(&self, norm: f64) -> f64 {
        match *self {
            StepSize::Constant(alpha) => alpha,
            StepSize::PerActiveFeature(alpha_0) if norm > 0.0 => alpha_0 / norm,
            StepSize::PerActiveFeature(alpha_0) => alpha_0,
        }
    }

    fn raw(&self) -> f64 {
        match *self {
            StepSize::Constant(a) | StepSize::PerActiveFeature(a) => a,
        }
    }

    /// The same kind of step size with its base value multiplied by `factor`.
    pub fn scaled(&self, factor: f64) -> Self {
        match *self {
            StepSize::Constant(a) => StepSize::Constant(a * factor),
            StepSize::PerActiveFeature(a) => StepSize::PerActiveFeature(a * factor),
        }
    }
}

impl Default for StepSize {
    fn default() -> Self {
        StepSize::Constant(0.0)
    }
}

/// Hyper-parameters as a user writes them (unchecked). [`LearnerParams::check`] validates them
/// once; learners are built only from [`CheckedParams`], so the hot loop never re-checks.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LearnerParams {
    /// Primary step size `α`.
    pub alpha: StepSize,
    /// Secondary step size `α_h` (gradient-TD learners; 0 ignores the correction).
    #[serde(default)]
    pub alpha_h: StepSize,
    /// Trace decay `λ`.
    #[serde(default)]
    pub lambda: f64,
    /// LSTD(λ): the initial `A = ε I` (so `A⁻¹ = I/ε`).
    #[serde(default = "default_lstd_epsilon")]
    pub lstd_epsilon: f64,
    /// GQ(λ) and Greedy-GQ(λ): each component of the trace is clipped to `[−m, m]` after every
    /// update (RLPark's bounded accumulating traces, `AMaxTraces`); `None` keeps plain
    /// accumulating traces. With a greedy target and a uniform behaviour over k actions, `ρ` is
    /// 0 or k and an unbounded trace grows by `ρ·γ·λ` on each greedy action.
    #[serde(default)]
    pub trace_max: Option<f64>,
}

fn default_lstd_epsilon() -> f64 {
    1e-3
}

impl LearnerParams {
    /// Step size `alpha`, trace decay `lambda`, no secondary weights.
    pub fn new(alpha: StepSize, lambda: f64) -> Self {
        Self {
            alpha,
            alpha_h: StepSize::Constant(0.0),
            lambda,
            lstd_epsilon: default_lstd_epsilon(),
            trace_max: None,
        }
    }

    /// The same parameters with secondary step size `alpha_h`.
    pub fn with_alpha_h(mut self, alpha_h: StepSize) -> Self {
        self.alpha_h = alpha_h;
        self
    }

    /// Validates the parameters: `α` finite and > 0, `α_h` finite and ≥ 0, `λ ∈ [0, 1]`,
    /// `ε` finite and > 0.
    pub fn check(&self) -> Result<CheckedParams, HordeError> {
        let alpha = self.alpha.raw();
        if !(alpha.is_finite() && alpha > 0.0) {
            return Err(HordeError::InvalidStepSize(alpha));
        }
        let alpha_h = self.alpha_h.raw();
        if !(alpha_h.is_finite() && alpha_h >= 0.0) {
            return Err(HordeError::InvalidSecondaryStepSize(alpha_h));
        }
        check_lambda(self.lambda)?;
        if !(self.lstd_epsilon.is_finite() && self.lstd_epsilon > 0.0) {
            return Err(HordeError::InvalidParameter {
                name: "lstd_epsilon",
                value: self.lstd_epsilon,
                allowed: "it must be finite and > 0",
            });
        }
        if let Some(m) = self.trace_max
            && !(m.is_finite() && m > 0.0)
        {
            return Err(HordeError::InvalidParameter {
                name: "trace_max",
                value: m,
                allowed: "it must be finite and > 0",
            });
        }
        Ok(CheckedParams(*self))
    }
}

/// Validated hyper-parameters (see [`LearnerParams::check`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CheckedParams(LearnerParams);

impl CheckedParams {
    pub fn alpha(&self) -> StepSize {
        self.0.alpha
    }
    pub fn alpha_h(&self) -> StepSize {
        self.0.alpha_h
    }
    pub fn lambda(&self) -> f64 {
        self.0.lambda
    }
    pub fn lstd_epsilon(&self) -> f64 {
        self.0.lstd_epsilon
    }
    pub fn trace_max(&self) -> Option<f64> {
        self.0.trace_max
    }
    pub fn params(&self) -> &LearnerParams {
        &self.0
    }
}

/// Checks that `λ ∈ [0, 1]`.
pub fn check_lambda(lambda: f64) -> Result<f64, HordeError> {
    if (0.0..=1.0).contains(&lambda) {
        Ok(lambda)
    } else {
        Err(HordeError::InvalidLambda(lambda))
    }
}

/// Checks that `γ ∈ [0, 1]`.
pub fn check_gamma(gamma: f64) -> Result<f64, HordeError> {
    if (0.0..=1.0).contains(&gamma) {
        Ok(gamma)
    } else {
        Err(HordeError::InvalidGamma(gamma))
    }
}

/// The state-value learners a demon can use, by name.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LearnerKind {
    /// TD(λ) with accumulating traces (on-policy).
    Td,
    /// True online TD(λ) with dutch traces (on-policy).
    TrueOnlineTd,
    /// GTD(λ); TDC when λ = 0.
    Gtd,
    /// GTD2 (λ = 0).
    Gtd2,
    /// GQ(λ) on state-action features.
    Gq,
    /// Greedy-GQ(λ): GQ(λ) whose target policy is greedy in its own q̂.
    GreedyGq,
    /// HTD(λ), hybrid TD: TD(λ) on-policy, gradient-corrected off-policy.
    Htd,
    /// Importance-sampled off-policy TD(λ) (a baseline: it can diverge).
    OffPolicyTd,
    /// LSTD(λ) by Sherman–Morrison (a baseline: O(n²)).
    Lstd,
}

impl LearnerKind {
    /// All kinds, in the order the crate documents them.
    pub const ALL: [LearnerKind; 9] = [
        LearnerKind::Td,
        LearnerKind::TrueOnlineTd,
        LearnerKind::Gtd,
        LearnerKind::Gtd2,
        LearnerKind::Gq,
        LearnerKind::GreedyGq,
        LearnerKind::Htd,
        LearnerKind::OffPolicyTd,
        LearnerKind::Lstd,
    ];

    /// True for the learners that use state-action features (GQ(λ), Greedy-GQ(λ)).
    pub fn uses_state_action_features(self) -> bool {
        matches!(self, LearnerKind::Gq | LearnerKind::GreedyGq)
    }

    /// Builds a learner over `n` features. Greedy-GQ(λ) is built as its GQ(λ) core: the greedy
    /// target policy is supplied by whoever computes `x̄'` and `rho_t` (see [`GreedyGq`]).
    pub fn build(self, n: usize, params: &CheckedParams) -> Box<dyn Learner> {
        match self {
            LearnerKind::Td => Box::new(Td::new(n, params)),
            LearnerKind::TrueOnlineTd => Box::new(TrueOnlineTd::new(n, params)),
            LearnerKind::Gtd => Box::new(Gtd::new(n, params)),
            LearnerKind::Gtd2 => Box::new(Gtd2::new(n, params)),
            LearnerKind::Gq | LearnerKind::GreedyGq => Box::new(Gq::new(n, params)),
            LearnerKind::Htd => Box::new(Htd::new(n, params)),
            LearnerKind::OffPolicyTd => Box::new(OffPolicyTd::new(n, params)),
            LearnerKind::Lstd => Box::new(Lstd::new(n, params)),
        }
    }
}

impl LearnerKind {
    /// The learner's name as the papers write it.
    pub fn paper_name(self) -> &'static str {
        match self {
            LearnerKind::Td => "TD(λ), accumulating traces",
            LearnerKind::TrueOnlineTd => "true online TD(λ)",
            LearnerKind::Gtd => "GTD(λ) (TDC at λ = 0)",
            LearnerKind::Gtd2 => "GTD2",
            LearnerKind::Gq => "GQ(λ)",
            LearnerKind::GreedyGq => "Greedy-GQ(λ)",
            LearnerKind::Htd => "HTD(λ)",
            LearnerKind::OffPolicyTd => "off-policy TD(λ), importance sampled (baseline)",
            LearnerKind::Lstd => "LSTD(λ), Sherman–Morrison (baseline)",
        }
    }
}

impl std::fmt::Display for LearnerKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            LearnerKind::Td => "td",
            LearnerKind::TrueOnlineTd => "true_online_td",
            LearnerKind::Gtd => "gtd",
            LearnerKind::Gtd2 => "gtd2",
            LearnerKind::Gq => "gq",
            LearnerKind::GreedyGq => "greedy_gq",
            LearnerKind::Htd => "htd",
            LearnerKind::OffPolicyTd => "off_policy_td",
            LearnerKind::Lstd => "lstd",
        })
    }
}

/// `e ← scale · e` over a dense trace.
#[inline]
pub(crate) fn scale(e: &mut [f64], scale: f64) {
    if scale == 0.0 {
        e.fill(0.0);
    } else {
        e.iter_mut().for_each(|v| *v *= scale);
    }
}

/// `a ← a + c · b` over dense vectors.
#[inline]
pub(crate) fn axpy(a: &mut [f64], c: f64, b: &[f64]) {
    a.iter_mut().zip(b).for_each(|(a, b)| *a += c * b);
}

/// `aᵀ b` over dense vectors.
#[inline]
pub(crate) fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(a, b)| a * b).sum()
}

//! GVF questions (thesis §4.1–4.7): a cumulant, a termination and a target policy, each a
//! pure function of the observation (and, where declared, of other demons' predictions and
//! action values). No question function keeps state between calls.

use super::{Expression, HordeError, SparseVec, learners::check_gamma};

/// Index of a demon in its [`DemonSet`](super::DemonSet).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct DemonId(pub usize);

/// What a question function may look at for one observation `S`.
#[derive(Clone, Copy, Debug)]
pub struct Signals<'a> {
    /// The channel readings of the observation, in legend order.
    pub channels: &'a [f64],
    /// The feature vector `x(S)` of the observation.
    pub features: &'a SparseVec,
    /// Every demon's prediction at `S` (made with the weights before this tick's update), indexed
    /// by [`DemonId`]. Only demons that some question refers to are guaranteed to be filled in.
    pub predictions: &'a [f64],
}

/// The cumulant `Z` of a question: the signal whose discounted sum is predicted.
#[derive(Clone, Debug, PartialEq)]
pub enum Cumulant {
    /// A channel reading, by index in the legend.
    Channel(usize),
    /// The value of one feature of `x(S)`.
    Feature(usize),
    /// A constant, e.g. `Z = 1` for time-to-event questions.
    Constant(f64),
    /// An expression of channels, e.g. `Σ |MotorVoltage_i · MotorCurrent_i|`.
    Expression(Expression),
    /// The outcome form `Z = (1 − γ(S)) · O(S)`: with γ = 1 before an event and 0 during it this
    /// predicts the value of `O` when the event first happens (thesis §6.1).
    Outcome(Box<Cumulant>),
    /// Another demon's prediction at `S` (compositional questions, thesis §4.7).
    Prediction(DemonId),
}

impl Cumulant {
    /// `Z(S)`; `gamma` is the question's own `γ(S)` (used by the outcome form).
    #[inline]
    pub fn value(&self, s: &Signals<'_>, gamma: f64) -> f64 {
        match self {
            Cumulant::Channel(i) => s.channels[*i],
            Cumulant::Feature(i) => feature_value(s.features, *i),
            Cumulant::Constant(c) => *c,
            Cumulant::Expression(e) => e.eval(s.channels),
            Cumulant::Outcome(o) => (1.0 - gamma) * o.value(s, gamma),
            Cumulant::Prediction(id) => s.predictions[id.0],
        }
    }

    /// The largest channel index this cumulant reads, if any.
    pub fn max_channel(&self) -> Option<usize> {
        match self {
            Cumulant::Channel(i) => Some(*i),
            Cumulant::Expression(e) => e.channels().last().copied(),
            Cumulant::Outcome(o) => o.max_channel(),
            _ => None,
        }
    }

    /// The demons whose predictions this cumulant reads.
    pub fn referenced_demons(&self) -> Vec<DemonId> {
        match self {
            Cumulant::Prediction(id) => vec![*id],
            Cumulant::Outcome(o) => o.referenced_demons(),
            _ => Vec::new(),
        }
    }
}

fn feature_value(x: &SparseVec, index: usize) -> f64 {
    match x.indices().binary_search(&(index as u32)) {
        Ok(k) => x.values()[k],
        Err(_) => 0.0,
    }
}

/// The termination (discount) `γ(S) ∈ [0, 1]` of a question.
#[derive(Clone, Debug, PartialEq)]
pub enum Termination {
    /// A constant γ (nexting: 0, 0.8, 0.95, 0.9875 ↔ 0.1, 0.5, 2, 8 s at 10 Hz).
    Constant(f64),
    /// `γ = during` while the event holds (its expression is non-zero), else `otherwise`.
    /// With `during = 0` this is an event-triggered termination; with `during > 0` a soft one
    /// (thesis §6.1: γ drops to 0.3 while rounding a corner).
    Event {
        when: Expression,
        during: f64,
        otherwise: f64,
    },
    /// `γ` given directly by an expression of the observation; a value outside [0, 1] is a fault
    /// of the demon (reported, see [`DemonStatus`](super::DemonStatus)), never clamped silently.
    Function(Expression),
}

impl Termination {
    /// A constant termination, validated.
    pub fn constant(gamma: f64) -> Result<Self, HordeError> {
        Ok(Termination::Constant(check_gamma(gamma)?))
    }

    /// An event-triggered (`during = 0`) or soft termination, validated.
    pub fn event(when: Expression, during: f64, otherwise: f64) -> Result<Self, HordeError> {
        Ok(Termination::Event {
            when,
            during: check_gamma(during)?,
            otherwise: check_gamma(otherwise)?,
        })
    }

    /// The largest channel index this termination reads, if any.
    pub fn max_channel(&self) -> Option<usize> {
        match self {
            Termination::Constant(_) => None,
            Termination::Event { when, .. } => when.channels().last().copied(),
            Termination::Function(e) => e.channels().last().copied(),
        }
    }

    /// `γ(S)`.
    #[inline]
    pub fn gamma(&self, s: &Signals<'_>) -> f64 {
        match self {
            Termination::Constant(g) => *g,
            Termination::Event {
                when,
                during,
                otherwise,
            } => {
                let event = when.eval(s.channels);
                if event.is_nan() {
                    // An unknown event is an unknown γ: the demon is faulted, not guessed for.
                    f64::NAN
                } else if event != 0.0 {
                    *during
                } else {
                    *otherwise
                }
            }
            Termination::Function(e) => e.eval(s.channels),
        }
    }
}

/// How state-action features are laid out: `x(s, a)` is `x(s)` placed in block `a` of
/// `n_actions` blocks of `n_state` features.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct StateActionLayout {
    pub n_state: usize,
    pub n_actions: usize,
}

impl StateActionLayout {
    /// `n_state` state features in each of `n_actions` blocks (at least one: a stream without
    /// actions still has the one block of its state features).
    pub fn new(n_state: usize, n_actions: usize) -> Self {
        Self {
            n_state,
            n_actions: n_actions.max(1),
        }
    }

    /// Number of state-action features.
    pub fn n(&self) -> usize {
        self.n_state * self.n_actions
    }

    /// `x(s, a)` from `x(s)`.
    pub fn x_sa(&self, x: &SparseVec, a: usize) -> SparseVec {
        x.shifted(a * self.n_state, self.n())
    }

    /// `x(s, a)` for every action.
    pub fn all_actions(&self, x: &SparseVec) -> Vec<SparseVec> {
        (0..self.n_actions).map(|a| self.x_sa(x, a)).collect()
    }
}

/// A linear Gibbs (softmax) policy over state-action features:
/// `π(a|s) ∝ exp(θᵀ x(s, a))` (thesis §8.4.3 uses 300 of them with 50 random N(0,1) parameters).
#[derive(Clone, Debug, PartialEq)]
pub struct GibbsPolicy {
    /// `θ`, sparse over the state-action features.
    pub theta: SparseVec,
}

impl GibbsPolicy {
    /// `π(·|s)` given the state features `x(s)`.
    pub fn probabilities(&self, x: &SparseVec, layout: StateActionLayout) -> Vec<f64> {
        let theta_idx = self.theta.indices();
        let prefs: Vec<f64> = (0..layout.n_actions)
            .map(|a| {
                let offset = (a * layout.n_state) as u32;
                x.iter()
                    .map(
                        |(i, v)| match theta_idx.binary_search(&(offset + i as u32)) {
                            Ok(k) => self.theta.values()[k] * v,
                            Err(_) => 0.0,
                        },
                    )
                    .sum()
            })
            .collect();
        softmax(&prefs)
    }
}

/// A numerically stable softmax.
pub fn softmax(prefs: &[f64]) -> Vec<f64> {
    let max = prefs.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let exp: Vec<f64> = prefs.iter().map(|p| (p - max).exp()).collect();
    let total: f64 = exp.iter().sum();
    exp.iter().map(|e| e / total).collect()
}

/// The target policy `π` of a question.
#[derive(Clone, Debug, PartialEq)]
pub enum TargetPolicy {
    /// The behaviour itself: an on-policy question, `ρ = 1` exactly.
    Behaviour,
    /// Always the same action (`FORWARD`, `STOP`: thesis §6.2.1, §8.4.1).
    Constant(usize),
    /// A linear Gibbs policy.
    Gibbs(GibbsPolicy),
    /// Greedy in a control demon's `q̂` (ties broken uniformly).
    Greedy(DemonId),
}

impl TargetPolicy {
    /// True for the behaviour (on-policy) target.
    pub fn is_behaviour(&self) -> bool {
        matches!(self, TargetPolicy::Behaviour)
    }
}

/// A whole question: what to predict (cumulant), over what horizon (termination), under which
/// way of behaving (target policy).
#[derive(Clone, Debug, PartialEq)]
pub struct Question {
    pub cumulant: Cumulant,
    pub termination: Termination,
    pub policy: TargetPolicy,
}

impl Question {
    /// An on-policy question.
    pub fn on_policy(cumulant: Cumulant, termination: Termination) -> Self {
        Self {
            cumulant,
            termination,
            policy: TargetPolicy::Behaviour,
        }
    }

    /// A bound on the magnitude of every return `G = Σₖ (Πⱼ γⱼ) Z_{t+k}` this question can have,
    /// under any policy: `max|Z| / (1 − max γ)`, where `z_bound(i)` bounds `|Z|` of channel `i`
    /// (its legend's range). `None` when the question does not bound it: a cumulant that is an
    /// expression, a feature (which pass-through may make any number) or another demon's
    /// prediction, a γ given by an expression, or a γ that can be 1.
    pub fn return_bound(&self, z_bound: &dyn Fn(usize) -> Option<f64>) -> Option<f64> {
        fn cumulant(c: &Cumulant, z_bound: &dyn Fn(usize) -> Option<f64>) -> Option<f64> {
            match c {
                Cumulant::Channel(i) => z_bound(*i),
                Cumulant::Constant(c) => Some(c.abs()),
                // (1 − γ)·O: |Z| ≤ |O|.
                Cumulant::Outcome(o) => cumulant(o, z_bound),
                Cumulant::Feature(_) | Cumulant::Expression(_) | Cumulant::Prediction(_) => None,
            }
        }
        let gamma_max = match &self.termination {
            Termination::Constant(g) => *g,
            Termination::Event {
                during, otherwise, ..
            } => during.max(*otherwise),
            Termination::Function(_) => return None,
        };
        let z_max = cumulant(&self.cumulant, z_bound)?;
        (gamma_max < 1.0 && z_max.is_finite()).then(|| z_max / (1.0 - gamma_max))
    }
}

#[cfg(test)]
mod bound_tests {
    use super::*;

    fn x0_above_1() -> Expression {
        Expression::parse("x0 > 1", &|n| (n == "x0").then_some(0), &|| "x0".into()).unwrap()
    }

    #[test]
    fn returns_are_bounded_by_the_largest_cumulant_over_one_minus_the_largest_gamma() {
        let range = |i: usize| Some([1023.0, 5.0][i]);
        let light = Question::on_policy(Cumulant::Channel(0), Termination::Constant(0.9));
        assert!((light.return_bound(&range).unwrap() - 10230.0).abs() < 1e-6);
        let soon = Question::on_policy(
            Cumulant::Constant(-2.0),
            Termination::event(x0_above_1(), 0.0, 0.75).unwrap(),
        );
        assert_eq!(soon.return_bound(&range), Some(8.0));
        let outcome = Question::on_policy(
            Cumulant::Outcome(Box::new(Cumulant::Channel(1))),
            Termination::Constant(0.5),
        );
        assert_eq!(outcome.return_bound(&range), Some(10.0));
        // Undiscounted until an event, or a channel without a range: no bound.
        let until = Question::on_policy(
            Cumulant::Constant(1.0),
            Termination::event(x0_above_1(), 0.0, 1.0).unwrap(),
        );
        assert_eq!(until.return_bound(&range), None);
        assert_eq!(light.return_bound(&|_| None), None);
    }
}

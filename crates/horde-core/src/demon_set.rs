//! The Horde: a [`DemonSet`] of demons sharing one feature vector and one behaviour stream,
//! updated in parallel (thesis §4.3; ARCHITECTURE.md, "One lockstep tick").
//!
//! A tick has three phases, as in RLPark's Horde:
//! 1. compute the shared signals once, reading every demon but changing none: each demon's
//!    cumulant `Z_{t+1}`, terminations `γ_t` and `γ_{t+1}`, importance ratio
//!    `ρ_t = π(A_t|S_t)/μ(A_t|S_t)` and, for state-action demons, `x̄_{t+1}`; predictions that
//!    other questions refer to, and greedy policies, use the weights from before this tick;
//! 2. update every demon with its own transition (the parallel part, with rayon);
//! 3. record the new predictions and check each demon for faults.
//!
//! Each demon's update depends only on the shared signals and its own state, so the parallel
//! update is bit-identical to updating the demons one by one. A demon whose signals or weights
//! become non-finite (or whose γ leaves [0, 1]) is marked diverged, with the tick, and frozen;
//! the others go on.

use std::collections::HashMap;

use rayon::prelude::*;

use super::learners::greedy_probabilities;
use super::{
    CheckedParams, Cumulant, DemonId, HordeError, Learner, LearnerKind, LearnerParams, Question,
    RupeeScalar, RupeeVec, Signals, SparseVec, SparseVecRef, StateActionLayout, TargetPolicy,
    Transition, Ude,
};

/// Why a demon stopped learning.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum Fault {
    /// Its weights (or TD error, or prediction) became NaN or infinite.
    NonFiniteWeights,
    /// One of its signals (`what`: cumulant, γ, ρ) was NaN or infinite.
    NonFiniteSignal { what: &'static str, value: f64 },
    /// Its termination function returned a γ outside [0, 1].
    GammaOutOfRange(f64),
    /// Its prediction ran away while staying finite: `|prediction|` exceeded `bound`, far beyond
    /// the largest return its question allows (see [`Question::return_bound`]).
    Runaway { prediction: f64, bound: f64 },
}

impl std::fmt::Display for Fault {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Fault::NonFiniteWeights => f.write_str("its weights became non-finite"),
            Fault::NonFiniteSignal { what, value } => write!(f, "its {what} was {value}"),
            Fault::GammaOutOfRange(g) => write!(f, "its termination gave γ = {g}, outside [0, 1]"),
            Fault::Runaway { prediction, bound } => write!(
                f,
                "its prediction ran away to {prediction:.3e}, beyond {bound:.3e}, far outside \
                 the returns its question allows"
            ),
        }
    }
}

/// Whether a demon is learning.
#[derive(Clone, Debug, PartialEq)]
pub enum DemonStatus {
    Learning,
    /// Frozen since `tick` (the number of the update that failed, counting from 1).
    Diverged {
        tick: u64,
        fault: Fault,
    },
}

/// One demon: a question and the learner that answers it.
#[derive(Debug)]
pub struct Demon {
    name: String,
    question: Question,
    kind: LearnerKind,
    learner: Box<dyn Learner>,
    status: DemonStatus,
    prediction: f64,
    delta: f64,
    rupee: Option<RupeeVec>,
    ude: Option<Ude>,
    rupee_scalar: Option<RupeeScalar>,
}

impl Demon {
    pub fn name(&self) -> &str {
        &self.name
    }
    pub fn question(&self) -> &Question {
        &self.question
    }
    pub fn kind(&self) -> LearnerKind {
        self.kind
    }
    pub fn learner(&self) -> &dyn Learner {
        self.learner.as_ref()
    }
    pub fn status(&self) -> &DemonStatus {
        &self.status
    }
    /// The prediction at the latest observation (NaN once diverged, 0 before the first update).
    pub fn prediction(&self) -> f64 {
        self.prediction
    }
    /// The TD error of the latest update.
    pub fn delta(&self) -> f64 {
        self.delta
    }
    /// The RUPEE estimate of its RMSPBE (RUPEE_vec, or RUPEE_scalar when monitored by that),
    /// when monitored.
    pub fn rupee(&self) -> Option<f64> {
        match &self.rupee_scalar {
            Some(r) => Some(r.value()),
            None => self.rupee.as_ref().map(RupeeVec::value),
        }
    }
    /// Its UDE, when monitored.
    pub fn ude(&self) -> Option<f64> {
        self.ude.as_ref().map(Ude::value)
    }
    /// Whether it is still learning (it has not diverged or been frozen).
    pub fn is_learning(&self) -> bool {
        self.status == DemonStatus::Learning
    }
}

/// One tick of the shared stream: the transition from `S_t` to `S_{t+1}` under action `A_t`.
#[derive(Clone, Copy, Debug)]
pub struct Step<'a> {
    /// `x(S_t)`, state features.
    pub x_t: &'a SparseVec,
    /// `x(S_{t+1})`.
    pub x_tp1: &'a SparseVec,
    /// Channel readings of `S_t`.
    pub obs_t: &'a [f64],
    /// Channel readings of `S_{t+1}`.
    pub obs_tp1: &'a [f64],
    /// The action taken, `A_t`.
    pub a_t: usize,
    /// Its behaviour probability `μ(A_t|S_t)`.
    pub mu_t: f64,
}

/// What phase 1 computes for one demon.
#[derive(Clone, Debug)]
struct Shared {
    z_tp1: f64,
    gamma_t: f64,
    gamma_tp1: f64,
    rho_t: f64,
    /// `x̄_{t+1}` for state-action demons.
    x_bar_tp1: Option<SparseVec>,
}

/// Writes `add_control` inside the `impl` of a demon set whose `add` is [`DemonSet::add`]'s and
/// whose next demon's id is the length of its field `$demons`.
macro_rules! add_control {
    ($demons:ident) => {
        /// Adds a control demon learned by Greedy-GQ(λ): its target policy is greedy in its own
        /// q̂.
        pub fn add_control(
            &mut self,
            name: impl Into<String>,
            cumulant: Cumulant,
            termination: super::Termination,
            params: &LearnerParams,
        ) -> Result<DemonId, HordeError> {
            let id = DemonId(self.$demons.len());
            self.add(
                name,
                Question {
                    cumulant,
                    termination,
                    policy: TargetPolicy::Greedy(id),
                },
                LearnerKind::GreedyGq,
                params,
            )
        }
    };
}
pub(crate) use add_control;

/// The Horde: demons over one state feature space of `n_state` features and `n_actions` actions.
#[derive(Debug)]
pub struct DemonSet {
    layout: StateActionLayout,
    demons: Vec<Demon>,
    by_name: HashMap<String, DemonId>,
    /// Demons whose predictions some cumulant reads.
    referenced: Vec<bool>,
    tick: u64,
    parallel: bool,
    /// One more than the largest channel index any question reads.
    channels_needed: usize,
    /// The next step starts a new episode: every demon's `γ_t` is 0.
    episode_start: bool,
}

impl DemonSet {
    /// An empty set over `n_state` state features and `n_actions` discrete actions.
    pub fn new(n_state: usize, n_actions: usize) -> Self {
        Self {
            layout: StateActionLayout::new(n_state, n_actions),
            demons: Vec::new(),
            by_name: HashMap::new(),
            referenced: Vec::new(),
            tick: 0,
            parallel: true,
            channels_needed: 0,
            episode_start: false,
        }
    }

    /// Starts a new episode: the next [`step`](Self::step)'s `x_t` begins a stream unrelated
    /// to the last one (another pass over a training set, a robot put down elsewhere). That
    /// step uses `γ_t = 0` for every demon, which is how the learners start an episode: each
    /// trace restarts at `e = ρ_t x_t` and nothing learned before is credited to the new
    /// stream (see [`learners`](super::learners)). The weights are kept.
    pub fn start_episode(&mut self) {
        self.episode_start = true;
    }

    /// Learning skips to the state with features `x`, which need not follow the last step's
    /// `x_tp1`: a gap in the stream from which nothing is learned (thesis §8.4.1: no learning
    /// during test excursions and recovery). The next [`step`](Self::step), from `x`, starts
    /// a new episode ([`start_episode`](Self::start_episode)); every learning demon's
    /// prediction becomes its prediction at `x` (for a state-action demon, the expectation of
    /// `q̂(x, ·)` under its target policy); no weight changes.
    pub fn restart_at(&mut self, x: &SparseVec) {
        self.episode_start = true;
        let x_actions = self.layout.all_actions(x);
        let predictions: Vec<Option<f64>> = self.map_demons(|_, d| {
            if !d.is_learning() {
                return None;
            }
            Some(if d.kind.uses_state_action_features() {
                let pi = self
                    .target_probabilities(&d.question.policy, x, &x_actions)
                    .expect("state-action demons have a target policy");
                pi.iter()
                    .zip(&x_actions)
                    .map(|(p, x)| p * d.learner.predict(x))
                    .sum()
            } else {
                d.learner.predict(x)
            })
        });
        for (d, p) in self.demons.iter_mut().zip(predictions) {
            if let Some(p) = p {
                d.prediction = p;
            }
        }
    }

    /// Updates demons one by one instead of in parallel (same results, bit for bit).
    pub fn set_parallel(&mut self, parallel: bool) {
        self.parallel = parallel;
    }

    /// Adds a prediction demon. Checks the parameters, the names it refers to, and that the
    /// question suits the learner (GQ(λ) needs a non-behaviour target policy; Greedy-GQ(λ) is
    /// added with [`add_control`](Self::add_control)).
    pub fn add(
        &mut self,
        name: impl Into<String>,
        question: Question,
        kind: LearnerKind,
        params: &LearnerParams,
    ) -> Result<DemonId, HordeError> {
        let name = name.into();
        let id = DemonId(self.demons.len());
        let checked = check_demon(
            self.layout,
            id,
            &name,
            self.by_name.contains_key(&name),
            &question,
            kind,
            params,
            |j| self.demons.get(j.0).map(|d| d.kind),
        )?;
        let n = if kind.uses_state_action_features() {
            self.layout.n()
        } else {
            self.layout.n_state
        };
        for r in question.cumulant.referenced_demons() {
            self.referenced[r.0] = true;
        }
        self.channels_needed = self.channels_needed.max(channels_needed(&question));
        self.demons.push(Demon {
            name: name.clone(),
            question,
            kind,
            learner: kind.build(n, &checked),
            status: DemonStatus::Learning,
            prediction: 0.0,
            delta: 0.0,
            rupee: None,
            ude: None,
            rupee_scalar: None,
        });
        self.referenced.push(false);
        self.by_name.insert(name, id);
        Ok(id)
    }

    add_control!(demons);

    /// Monitors a demon's learning progress with RUPEE_vec, updated from its own δ,
    /// trace and features after every learning step. Its length must match the demon's weights.
    pub fn monitor_rupee(&mut self, id: DemonId, rupee: RupeeVec) -> Result<(), HordeError> {
        let d = &mut self.demons[id.0];
        rupee_fits(d, rupee.h_hat().len())?;
        d.rupee = Some(rupee);
        Ok(())
    }

    /// Monitors a demon's learning progress with RUPEE_scalar (thesis eq. 8.2) instead of
    /// RUPEE_vec. Its length must match the demon's weights.
    pub fn monitor_rupee_scalar(
        &mut self,
        id: DemonId,
        rupee: RupeeScalar,
    ) -> Result<(), HordeError> {
        let d = &mut self.demons[id.0];
        rupee_fits(d, rupee.h_hat().len())?;
        d.rupee = None;
        d.rupee_scalar = Some(rupee);
        Ok(())
    }

    /// Monitors a demon's surprise with UDE (thesis §9.1).
    pub fn monitor_ude(&mut self, id: DemonId, ude: Ude) {
        self.demons[id.0].ude = Some(ude);
    }

    /// Number of demons.
    pub fn len(&self) -> usize {
        self.demons.len()
    }

    /// True when there are no demons.
    pub fn is_empty(&self) -> bool {
        self.demons.is_empty()
    }

    /// Number of updates done.
    pub fn tick(&self) -> u64 {
        self.tick
    }

    /// The state-action layout of the set.
    pub fn layout(&self) -> StateActionLayout {
        self.layout
    }

    /// A demon's id by name.
    pub fn id(&self, name: &str) -> Option<DemonId> {
        self.by_name.get(name).copied()
    }

    /// A demon by id.
    pub fn demon(&self, id: DemonId) -> &Demon {
        &self.demons[id.0]
    }

    /// Stops a learning demon for `fault` found outside the learner (a runaway prediction): it
    /// is frozen from `tick` on and predicts NaN, as a demon that diverged inside.
    pub fn freeze(&mut self, id: DemonId, tick: u64, fault: Fault) {
        let d = &mut self.demons[id.0];
        if d.status == DemonStatus::Learning {
            d.status = DemonStatus::Diverged { tick, fault };
            d.prediction = f64::NAN;
        }
    }

    /// A demon by name.
    pub fn by_name(&self, name: &str) -> Result<&Demon, HordeError> {
        self.id(name)
            .map(|id| self.demon(id))
            .ok_or_else(|| HordeError::UnknownDemon(name.to_owned()))
    }

    /// All demons, in id order.
    pub fn demons(&self) -> &[Demon] {
        &self.demons
    }

    /// Every demon's latest prediction, in id order.
    pub fn predictions(&self) -> Vec<f64> {
        self.demons.iter().map(|d| d.prediction).collect()
    }

    /// The demons that have diverged, with their faults.
    pub fn diverged(&self) -> impl Iterator<Item = (DemonId, &Demon)> {
        self.demons
            .iter()
            .enumerate()
            .filter(|(_, d)| !d.is_learning())
            .map(|(i, d)| (DemonId(i), d))
    }

    /// Negates every learning demon's primary weights (the scripted change of thesis §8.4.3),
    /// and with them its latest prediction.
    pub fn negate_weights(&mut self) {
        for d in self.demons.iter_mut().filter(|d| d.is_learning()) {
            d.learner.weights_mut().iter_mut().for_each(|w| *w = -*w);
            d.prediction = -d.prediction;
        }
    }

    /// The greedy action of a control demon in state `x(S)` (lowest index among ties).
    pub fn greedy_action(&self, control: DemonId, x: &SparseVec) -> usize {
        let p = self.target_probabilities(
            &self.demons[control.0].question.policy,
            x,
            &self.layout.all_actions(x),
        );
        p.and_then(|p| p.iter().position(|&v| v > 0.0)).unwrap_or(0)
    }

    /// `π(·|S)` for a target policy, `None` for the behaviour.
    fn target_probabilities(
        &self,
        policy: &TargetPolicy,
        x: &SparseVec,
        x_actions: &[SparseVec],
    ) -> Option<Vec<f64>> {
        let n_actions = self.layout.n_actions;
        match policy {
            TargetPolicy::Behaviour => None,
            TargetPolicy::Constant(a) => {
                let mut p = vec![0.0; n_actions];
                p[*a] = 1.0;
                Some(p)
            }
            TargetPolicy::Gibbs(g) => Some(g.probabilities(x, self.layout)),
            TargetPolicy::Greedy(j) => {
                let control = &self.demons[j.0];
                let pi = greedy_probabilities(control.learner.weights(), x_actions);
                // A diverged control demon has no greedy policy: NaN faults the demons that
                // follow it instead of handing them a policy of all zeros.
                Some(if control.is_learning() && pi.iter().sum::<f64>() > 0.0 {
                    pi
                } else {
                    vec![f64::NAN; n_actions]
                })
            }
        }
    }

    /// Learns from one tick of the stream.
    pub fn step(&mut self, step: &Step<'_>) -> Result<(), HordeError> {
        let n_state = self.layout.n_state;
        if step.x_t.len() != n_state || step.x_tp1.len() != n_state {
            return Err(HordeError::DimensionMismatch(format!(
                "feature vectors of length {} and {}, the demon set expects {n_state}",
                step.x_t.len(),
                step.x_tp1.len()
            )));
        }
        check_step(step, self.layout, self.channels_needed)?;
        self.tick += 1;
        let needs_actions = self.demons.iter().any(|d| {
            d.kind.uses_state_action_features()
                || matches!(d.question.policy, TargetPolicy::Greedy(_))
        });
        let (x_t_actions, x_tp1_actions) = if needs_actions {
            (
                self.layout.all_actions(step.x_t),
                self.layout.all_actions(step.x_tp1),
            )
        } else {
            (Vec::new(), Vec::new())
        };

        // Phase 1: shared signals, from the weights before this tick.
        let predictions_tp1: Vec<f64> = self.map_demons(|j, d| {
            if !self.referenced[j] {
                return 0.0;
            }
            if !d.is_learning() {
                return f64::NAN;
            }
            if d.kind.uses_state_action_features() {
                let pi = self
                    .target_probabilities(&d.question.policy, step.x_tp1, &x_tp1_actions)
                    .expect("state-action demons have a target policy");
                pi.iter()
                    .zip(&x_tp1_actions)
                    .map(|(p, x)| p * d.learner.predict(x))
                    .sum()
            } else {
                d.learner.predict(step.x_tp1)
            }
        });
        let signals_t = Signals {
            channels: step.obs_t,
            features: step.x_t,
            predictions: &[],
        };
        let signals_tp1 = Signals {
            channels: step.obs_tp1,
            features: step.x_tp1,
            predictions: &predictions_tp1,
        };
        let episode_start = std::mem::take(&mut self.episode_start);
        let shared: Vec<Shared> = self.map_demons(|_, d| {
            let q = &d.question;
            let gamma_t = if episode_start {
                0.0
            } else {
                q.termination.gamma(&signals_t)
            };
            let gamma_tp1 = q.termination.gamma(&signals_tp1);
            let z_tp1 = q.cumulant.value(&signals_tp1, gamma_tp1);
            let pi_t = self.target_probabilities(&q.policy, step.x_t, &x_t_actions);
            let rho_t = pi_t.map_or(1.0, |p| p[step.a_t] / step.mu_t);
            let x_bar_tp1 = d.kind.uses_state_action_features().then(|| {
                let pi = self
                    .target_probabilities(&q.policy, step.x_tp1, &x_tp1_actions)
                    .expect("state-action demons have a target policy");
                SparseVec::weighted_sum(
                    self.layout.n(),
                    pi.iter()
                        .zip(&x_tp1_actions)
                        .map(|(&p, x)| (p, SparseVecRef(x))),
                )
            });
            Shared {
                z_tp1,
                gamma_t,
                gamma_tp1,
                rho_t,
                x_bar_tp1,
            }
        });

        // Phases 2 and 3: update each demon with its own transition, then check it.
        let tick = self.tick;
        let layout = self.layout;
        let update = |(d, s): (&mut Demon, &Shared)| {
            if d.is_learning() {
                update_demon(d, s, step, layout, tick);
            }
        };
        if self.parallel {
            self.demons
                .par_iter_mut()
                .zip(shared.par_iter())
                .for_each(update);
        } else {
            self.demons.iter_mut().zip(shared.iter()).for_each(update);
        }
        Ok(())
    }

    /// Maps every demon (in parallel when enabled) without changing any.
    fn map_demons<T: Send>(&self, f: impl Fn(usize, &Demon) -> T + Sync + Send) -> Vec<T> {
        if self.parallel {
            self.demons
                .par_iter()
                .enumerate()
                .map(|(j, d)| f(j, d))
                .collect()
        } else {
            self.demons
                .iter()
                .enumerate()
                .map(|(j, d)| f(j, d))
                .collect()
        }
    }
}

/// One more than the largest channel index a question reads.
pub(crate) fn channels_needed(question: &Question) -> usize {
    [
        question.cumulant.max_channel(),
        question.termination.max_channel(),
    ]
    .into_iter()
    .flatten()
    .max()
    .map_or(0, |i| i + 1)
}

/// Checks what every Horde needs of a step: the action in range, `μ ∈ (0, 1]`, and readings
/// for every channel the questions read.
pub(crate) fn check_step(
    step: &Step<'_>,
    layout: StateActionLayout,
    channels_needed: usize,
) -> Result<(), HordeError> {
    if step.a_t >= layout.n_actions {
        return Err(HordeError::InvalidAction {
            action: step.a_t,
            n_actions: layout.n_actions,
        });
    }
    if !(step.mu_t > 0.0 && step.mu_t <= 1.0) {
        return Err(HordeError::InvalidBehaviourProbability(step.mu_t));
    }
    let shortest = step.obs_t.len().min(step.obs_tp1.len());
    if shortest < channels_needed {
        return Err(HordeError::DimensionMismatch(format!(
            "the questions read {channels_needed} channels, the observation has {shortest}"
        )));
    }
    Ok(())
}

/// Checks one demon before it joins a Horde: a fresh name, valid parameters, references to
/// demons that exist, and a target policy that suits the learner (GQ(λ) needs a non-behaviour
/// target; Greedy-GQ(λ), and only it, is greedy in its own q̂; other greedy targets name a
/// control demon). `kind_of` tells the kind of an existing demon.
#[allow(clippy::too_many_arguments)]
pub(crate) fn check_demon(
    layout: StateActionLayout,
    id: DemonId,
    name: &str,
    name_taken: bool,
    question: &Question,
    kind: LearnerKind,
    params: &LearnerParams,
    kind_of: impl Fn(DemonId) -> Option<LearnerKind>,
) -> Result<CheckedParams, HordeError> {
    let invalid = |message: String| HordeError::InvalidDemon {
        name: name.to_owned(),
        message,
    };
    if name_taken {
        return Err(invalid("a demon of this name already exists".into()));
    }
    let checked = params.check()?;
    if let Some(i) = feature_read(&question.cumulant)
        && i >= layout.n_state
    {
        return Err(invalid(format!(
            "its cumulant reads feature {i}, but there are {} features",
            layout.n_state
        )));
    }
    for r in question.cumulant.referenced_demons() {
        if r.0 >= id.0 {
            return Err(invalid(format!(
                "its cumulant reads demon #{} which does not exist (yet)",
                r.0
            )));
        }
    }
    match &question.policy {
        TargetPolicy::Constant(a) if *a >= layout.n_actions => {
            return Err(HordeError::InvalidAction {
                action: *a,
                n_actions: layout.n_actions,
            });
        }
        TargetPolicy::Gibbs(g) if g.theta.len() != layout.n() => {
            return Err(invalid(format!(
                "its Gibbs policy has {} parameters, the state-action space {}",
                g.theta.len(),
                layout.n()
            )));
        }
        TargetPolicy::Greedy(target) => {
            let own = *target == id;
            if own != (kind == LearnerKind::GreedyGq) {
                return Err(invalid(
                    "a Greedy-GQ(λ) demon, and only it, is greedy in its own q̂".into(),
                ));
            }
            if !own && kind_of(*target).is_none_or(|k| !k.uses_state_action_features()) {
                return Err(invalid(format!(
                    "its target policy is greedy in demon #{}, which is not a control demon",
                    target.0
                )));
            }
        }
        TargetPolicy::Behaviour if kind.uses_state_action_features() => {
            return Err(invalid(format!(
                "{kind} needs a target policy other than the behaviour"
            )));
        }
        _ => {}
    }
    Ok(checked)
}

fn feature_read(cumulant: &Cumulant) -> Option<usize> {
    match cumulant {
        Cumulant::Feature(i) => Some(*i),
        Cumulant::Outcome(o) => feature_read(o),
        _ => None,
    }
}

fn update_demon(d: &mut Demon, s: &Shared, step: &Step<'_>, layout: StateActionLayout, tick: u64) {
    let fault = if !s.z_tp1.is_finite() {
        Some(Fault::NonFiniteSignal {
            what: "cumulant",
            value: s.z_tp1,
        })
    } else if !s.rho_t.is_finite() {
        Some(Fault::NonFiniteSignal {
            what: "importance ratio ρ",
            value: s.rho_t,
        })
    } else {
        [s.gamma_t, s.gamma_tp1]
            .into_iter()
            .find(|g| !(0.0..=1.0).contains(g))
            .map(|g| {
                if g.is_finite() {
                    Fault::GammaOutOfRange(g)
                } else {
                    Fault::NonFiniteSignal {
                        what: "termination γ",
                        value: g,
                    }
                }
            })
    };
    if let Some(fault) = fault {
        d.status = DemonStatus::Diverged { tick, fault };
        d.prediction = f64::NAN;
        return;
    }
    let x_a;
    let (x_t, x_tp1) = match &s.x_bar_tp1 {
        Some(x_bar) => {
            x_a = layout.x_sa(step.x_t, step.a_t);
            (&x_a, x_bar)
        }
        None => (step.x_t, step.x_tp1),
    };
    d.delta = d.learner.update(&Transition {
        x_t,
        x_tp1,
        rho_t: s.rho_t,
        z_tp1: s.z_tp1,
        gamma_t: s.gamma_t,
        gamma_tp1: s.gamma_tp1,
    });
    if let (Some(rupee), Some(e)) = (&mut d.rupee, d.learner.trace()) {
        rupee.update(d.delta, e, x_t);
    }
    if let (Some(rupee), Some(e)) = (&mut d.rupee_scalar, d.learner.trace()) {
        rupee.update(d.delta, e, x_t);
    }
    if let Some(ude) = &mut d.ude {
        // The importance-weighted TD error ρδ: for an off-policy demon, the errors of the
        // transitions its target policy would make (E_μ[ρδ] = E_π[δ]), not those of the
        // behaviour's other actions, which its prediction is not about; ρ = 1 on-policy.
        ude.update(s.rho_t * d.delta);
    }
    d.prediction = d.learner.predict(x_tp1);
    let finite = d.delta.is_finite()
        && d.prediction.is_finite()
        && d.learner.weights().iter().all(|w| w.is_finite());
    if !finite {
        d.status = DemonStatus::Diverged {
            tick,
            fault: Fault::NonFiniteWeights,
        };
        d.prediction = f64::NAN;
    }
}

/// Checks that a RUPEE monitor over `features` features can watch demon `d`: as many features as
/// its weights, and a learner with a trace.
fn rupee_fits(d: &Demon, features: usize) -> Result<(), HordeError> {
    let n = d.learner.weights().len();
    if features != n || d.learner.trace().is_none() {
        return Err(HordeError::InvalidDemon {
            name: d.name.clone(),
            message: format!(
                "RUPEE over {features} features cannot monitor a learner of {n} (or one without a \
                 trace)"
            ),
        });
    }
    Ok(())
}

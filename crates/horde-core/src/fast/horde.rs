//! [`FastHorde`]: the demons the fast path can learn, grouped by what they share.

use std::collections::HashMap;

use rayon::prelude::*;

use super::Kernel;
use super::gq::{GqDemon, GqGroup, GqKey};
use super::gtd::{GtdDemon, GtdGroup, GtdKey};
use super::td::TdGroup;
use crate::demon_set::{channels_needed, check_demon};
use crate::{
    DemonId, DemonStatus, HordeError, LearnerKind, LearnerParams, Question, RupeeVec, Signals,
    SparseVec, SparseVecRef, StateActionLayout, Step, StepSize, TargetPolicy,
};

/// Where a demon lives.
#[derive(Clone, Copy, Debug)]
enum Place {
    Td { group: usize, column: usize },
    Gtd { group: usize, column: usize },
    Gq { group: usize, column: usize },
}

#[derive(Clone, Debug)]
struct Slot {
    name: String,
    place: Place,
}

/// A Horde on the fast path: on-policy TD(λ) demons, GTD(λ) demons (optionally monitored by
/// RUPEE_vec) on constant-action, Gibbs or behaviour target policies, and GQ(λ) demons on
/// constant-action or Gibbs target policies. Demons with the same
/// features, termination, λ and target policy share one trace; weights are lazy `f32` rows, so
/// a tick costs in proportion to the active features.
///
/// Its interface follows [`DemonSet`](crate::DemonSet); it accepts only the demons it can
/// make fast (see [`FastHorde::supports`]), and expects a contiguous stream: each step's `x_t`
/// is the previous step's `x_tp1`.
#[derive(Clone, Debug)]
pub struct FastHorde {
    layout: StateActionLayout,
    td: Vec<TdGroup>,
    gtd: Vec<GtdGroup>,
    gq: Vec<GqGroup>,
    /// The distinct target policies of the GTD(λ) and GQ(λ) groups, so that each ρ (and each
    /// `π(·|S_{t+1})` that GQ(λ) needs) is computed once a tick.
    policies: Vec<TargetPolicy>,
    policy_needs_next: Vec<bool>,
    gtd_policy: Vec<usize>,
    gq_policy: Vec<usize>,
    slots: Vec<Slot>,
    by_name: HashMap<String, DemonId>,
    /// The previous step's `x_tp1` and `obs_tp1`, to check that the stream is contiguous.
    last: Option<(SparseVec, Vec<f64>)>,
    tick: u64,
    parallel: bool,
    kernel: Kernel,
    /// One more than the largest channel index any question reads.
    channels_needed: usize,
}

const _: () = {
    const fn send_sync<T: Send + Sync>() {}
    send_sync::<FastHorde>();
};

impl FastHorde {
    /// An empty fast Horde over `n_state` features and `n_actions` actions.
    pub fn new(n_state: usize, n_actions: usize) -> Self {
        Self {
            layout: StateActionLayout {
                n_state,
                n_actions: n_actions.max(1),
            },
            td: Vec::new(),
            gtd: Vec::new(),
            gq: Vec::new(),
            policies: Vec::new(),
            policy_needs_next: Vec::new(),
            gtd_policy: Vec::new(),
            gq_policy: Vec::new(),
            slots: Vec::new(),
            by_name: HashMap::new(),
            last: None,
            tick: 0,
            parallel: true,
            kernel: Kernel::Auto.resolve(),
            channels_needed: 0,
        }
    }

    /// Runs the block kernels compiled for `kernel` (or `Generic` where the CPU lacks it). All
    /// give the same results bit for bit; this exists to test that.
    pub fn set_kernel(&mut self, kernel: Kernel) {
        self.kernel = kernel.resolve();
    }

    /// Updates blocks one by one instead of in parallel (the same results, bit for bit).
    pub fn set_parallel(&mut self, parallel: bool) {
        self.parallel = parallel;
    }

    /// True when the fast path can learn this demon: on-policy TD(λ); GTD(λ) on a behaviour,
    /// constant-action or Gibbs target policy; GQ(λ) on a constant-action or Gibbs target
    /// policy; with a cumulant that reads no other demon.
    pub fn supports(question: &Question, kind: LearnerKind) -> bool {
        let own_signals = question.cumulant.referenced_demons().is_empty();
        own_signals
            && match (kind, &question.policy) {
                (LearnerKind::Td, TargetPolicy::Behaviour) => true,
                (LearnerKind::Gtd, p) => !matches!(p, TargetPolicy::Greedy(_)),
                (LearnerKind::Gq, p) => {
                    matches!(p, TargetPolicy::Constant(_) | TargetPolicy::Gibbs(_))
                }
                _ => false,
            }
    }

    /// The index of a target policy among the distinct ones.
    fn policy_index(&mut self, policy: &TargetPolicy, needs_next: bool) -> usize {
        let p = match self.policies.iter().position(|p| p == policy) {
            Some(p) => p,
            None => {
                self.policies.push(policy.clone());
                self.policy_needs_next.push(false);
                self.policies.len() - 1
            }
        };
        self.policy_needs_next[p] |= needs_next;
        p
    }

    /// Adds a demon (see [`supports`](Self::supports)).
    pub fn add(
        &mut self,
        name: impl Into<String>,
        question: Question,
        kind: LearnerKind,
        params: &LearnerParams,
    ) -> Result<DemonId, HordeError> {
        self.add_monitored(name, question, kind, params, None, false)
    }

    /// Adds a GTD(λ) demon monitored by RUPEE_scalar (thesis eq. 8.2) with LMS step size
    /// `alpha_hat` and averaging constant `beta_0`, as [`RupeeScalar`](crate::RupeeScalar)
    /// computes it.
    pub fn add_with_rupee_scalar(
        &mut self,
        name: impl Into<String>,
        question: Question,
        params: &LearnerParams,
        alpha_hat: StepSize,
        beta_0: f64,
    ) -> Result<DemonId, HordeError> {
        self.add_gtd_with_rupee(name, question, params, (alpha_hat, beta_0), true)
    }

    /// Adds a GTD(λ) demon monitored by RUPEE_vec with LMS step size `alpha_hat` and averaging
    /// constant `beta_0` (demons share an EMA weight, so `beta_0` joins the trace-sharing key).
    pub fn add_with_rupee(
        &mut self,
        name: impl Into<String>,
        question: Question,
        params: &LearnerParams,
        alpha_hat: StepSize,
        beta_0: f64,
    ) -> Result<DemonId, HordeError> {
        self.add_gtd_with_rupee(name, question, params, (alpha_hat, beta_0), false)
    }

    /// A GTD(λ) demon with RUPEE_scalar (`scalar`) or RUPEE_vec, its parameters checked first.
    fn add_gtd_with_rupee(
        &mut self,
        name: impl Into<String>,
        question: Question,
        params: &LearnerParams,
        (alpha_hat, beta_0): (StepSize, f64),
        scalar: bool,
    ) -> Result<DemonId, HordeError> {
        RupeeVec::new(0, alpha_hat, beta_0)?;
        let monitor = Some((alpha_hat, beta_0));
        self.add_monitored(name, question, LearnerKind::Gtd, params, monitor, scalar)
    }

    fn add_monitored(
        &mut self,
        name: impl Into<String>,
        question: Question,
        kind: LearnerKind,
        params: &LearnerParams,
        rupee: Option<(StepSize, f64)>,
        scalar: bool,
    ) -> Result<DemonId, HordeError> {
        let name = name.into();
        let invalid = |message: &str| HordeError::InvalidDemon {
            name: name.clone(),
            message: message.to_owned(),
        };
        if params.trace_max.is_some() {
            return Err(invalid(
                "the fast path keeps plain accumulating traces: a bounded trace (`trace_max`) \
                 is learned on the reference path",
            ));
        }
        if !Self::supports(&question, kind) || (rupee.is_some() && kind != LearnerKind::Gtd) {
            return Err(invalid(
                "the fast path learns on-policy TD(λ), GTD(λ) on behaviour, constant or Gibbs \
                 targets and GQ(λ) on constant or Gibbs targets, whose cumulants read no other \
                 demon",
            ));
        }
        if self.tick > 0 {
            return Err(invalid("demons must be added before the first step"));
        }
        // The fast path takes no demon that reads another, so no kinds need looking up.
        let checked = check_demon(
            self.layout,
            DemonId(self.slots.len()),
            &name,
            self.by_name.contains_key(&name),
            &question,
            kind,
            params,
            |_| None,
        )?;
        self.channels_needed = self.channels_needed.max(channels_needed(&question));
        let n = self.layout.n_state;
        let place = match kind {
            LearnerKind::Td => {
                let group = match self.td.iter().position(|g| {
                    g.termination == question.termination && g.lambda == checked.lambda()
                }) {
                    Some(g) => g,
                    None => {
                        self.td.push(TdGroup::new(
                            n,
                            question.termination.clone(),
                            checked.lambda(),
                        ));
                        self.td.len() - 1
                    }
                };
                let column = self.td[group].push(question.cumulant, checked.alpha());
                Place::Td { group, column }
            }
            LearnerKind::Gq => {
                let key = GqKey {
                    termination: question.termination,
                    lambda: checked.lambda(),
                    policy: question.policy,
                };
                let group = match self.gq.iter().position(|g| g.key == key) {
                    Some(g) => g,
                    None => {
                        let policy = self.policy_index(&key.policy, true);
                        self.gq.push(GqGroup::new(self.layout, key));
                        self.gq_policy.push(policy);
                        self.gq.len() - 1
                    }
                };
                let column = self.gq[group].push(GqDemon {
                    cumulant: question.cumulant,
                    alpha: checked.alpha(),
                    alpha_h: checked.alpha_h(),
                });
                Place::Gq { group, column }
            }
            _ => {
                let key = GtdKey {
                    termination: question.termination,
                    lambda: checked.lambda(),
                    policy: question.policy,
                    beta_0: rupee.map(|(_, beta_0)| beta_0),
                    scalar: rupee.is_some() && scalar,
                };
                let group = match self.gtd.iter().position(|g| g.key == key) {
                    Some(g) => g,
                    None => {
                        let policy = self.policy_index(&key.policy, false);
                        self.gtd.push(GtdGroup::new(n, key));
                        self.gtd_policy.push(policy);
                        self.gtd.len() - 1
                    }
                };
                let column = self.gtd[group].push(GtdDemon {
                    cumulant: question.cumulant,
                    alpha: checked.alpha(),
                    alpha_h: checked.alpha_h(),
                    alpha_hat: rupee.map(|(alpha_hat, _)| alpha_hat),
                });
                Place::Gtd { group, column }
            }
        };
        let id = DemonId(self.slots.len());
        self.slots.push(Slot {
            name: name.clone(),
            place,
        });
        self.by_name.insert(name, id);
        Ok(id)
    }

    /// Learns from one tick of the stream.
    pub fn step(&mut self, step: &Step<'_>) -> Result<(), HordeError> {
        let n_state = self.layout.n_state;
        if step.x_t.len() != n_state || step.x_tp1.len() != n_state {
            return Err(HordeError::DimensionMismatch(format!(
                "feature vectors of length {} and {}, the fast Horde expects {n_state}",
                step.x_t.len(),
                step.x_tp1.len(),
            )));
        }
        crate::demon_set::check_step(step, self.layout, self.channels_needed)?;
        let same_bits = |a: &[f64], b: &[f64]| {
            a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits())
        };
        if let Some((x, obs)) = &self.last
            && (x != step.x_t || !same_bits(obs, step.obs_t))
        {
            return Err(HordeError::DiscontiguousStream);
        }
        self.tick += 1;
        let signals_tp1 = Signals {
            channels: step.obs_tp1,
            features: step.x_tp1,
            predictions: &[],
        };
        let signals_t = Signals {
            channels: step.obs_t,
            features: step.x_t,
            predictions: &[],
        };
        let (tick, parallel, layout, kernel) = (self.tick, self.parallel, self.layout, self.kernel);
        // ρ_t, and x̄' where GQ(λ) needs it, once per distinct target policy.
        let probabilities = |p: &TargetPolicy, x: &SparseVec| match p {
            TargetPolicy::Behaviour => None,
            TargetPolicy::Constant(a) => {
                let mut pi = vec![0.0; layout.n_actions];
                pi[*a] = 1.0;
                Some(pi)
            }
            TargetPolicy::Gibbs(g) => Some(g.probabilities(x, layout)),
            TargetPolicy::Greedy(_) => unreachable!("the fast path takes no greedy targets"),
        };
        let x_tp1_actions = if self.gq.is_empty() {
            Vec::new()
        } else {
            layout.all_actions(step.x_tp1)
        };
        let per_policy = |(p, &needs_next): (&TargetPolicy, &bool)| {
            let rho = probabilities(p, step.x_t).map_or(1.0, |pi| pi[step.a_t] / step.mu_t);
            let x_bar = needs_next.then(|| {
                let pi = probabilities(p, step.x_tp1).expect("GQ(λ) targets are not the behaviour");
                SparseVec::weighted_sum(
                    layout.n(),
                    pi.iter()
                        .zip(&x_tp1_actions)
                        .map(|(&p, x)| (p, SparseVecRef(x))),
                )
            });
            (rho, x_bar)
        };
        let (rho, x_bar): (Vec<f64>, Vec<Option<SparseVec>>) = if parallel {
            self.policies
                .par_iter()
                .zip(&self.policy_needs_next)
                .map(per_policy)
                .unzip()
        } else {
            self.policies
                .iter()
                .zip(&self.policy_needs_next)
                .map(per_policy)
                .unzip()
        };
        let (gtd_policy, gq_policy) = (&self.gtd_policy, &self.gq_policy);
        let td = |g: &mut TdGroup| g.tick(step, &signals_tp1, tick, parallel, kernel);
        let gtd = |(k, g): (usize, &mut GtdGroup)| {
            g.tick(
                step,
                &signals_tp1,
                rho[gtd_policy[k]],
                tick,
                parallel,
                kernel,
            )
        };
        let gq = |(k, g): (usize, &mut GqGroup)| {
            let p = gq_policy[k];
            let x_bar = x_bar[p].as_ref().expect("computed for GQ(λ) policies");
            g.tick(
                step,
                &signals_t,
                &signals_tp1,
                rho[p],
                x_bar,
                tick,
                parallel,
                kernel,
            )
        };
        if parallel {
            self.td.par_iter_mut().for_each(td);
            self.gtd.par_iter_mut().enumerate().for_each(gtd);
            self.gq.par_iter_mut().enumerate().for_each(gq);
        } else {
            self.td.iter_mut().for_each(td);
            self.gtd.iter_mut().enumerate().for_each(gtd);
            self.gq.iter_mut().enumerate().for_each(gq);
        }
        match &mut self.last {
            Some((x, obs)) => {
                x.clone_from(step.x_tp1);
                obs.clear();
                obs.extend_from_slice(step.obs_tp1);
            }
            None => self.last = Some((step.x_tp1.clone(), step.obs_tp1.to_vec())),
        }
        Ok(())
    }

    /// Learning skips to the state `x_t` (features) with readings `obs_t`, which need not
    /// follow the last step's `x_tp1`: a gap in the stream from which nothing is learned
    /// (thesis §8.4.1: no learning during test excursions and recovery). Every trace restarts,
    /// so the next [`step`](Self::step), from `x_t`, begins a new episode; the predictions
    /// become those at `x_t`; no weight changes. Only GTD(λ) groups can restart: with TD(λ) or
    /// GQ(λ) demons on the fast path this is an error and nothing changes.
    pub fn restart_at(&mut self, x_t: &SparseVec, obs_t: &[f64]) -> Result<(), HordeError> {
        let n_state = self.layout.n_state;
        if x_t.len() != n_state {
            return Err(HordeError::DimensionMismatch(format!(
                "a feature vector of length {}, the fast Horde expects {n_state}",
                x_t.len(),
            )));
        }
        if let Some(slot) = self
            .slots
            .iter()
            .find(|s| !matches!(s.place, Place::Gtd { .. }))
        {
            return Err(HordeError::InvalidDemon {
                name: slot.name.clone(),
                message: "only GTD(λ) demons on the fast path can restart their traces after a                           gap in the stream"
                    .into(),
            });
        }
        let parallel = self.parallel;
        if parallel {
            self.gtd
                .par_iter_mut()
                .for_each(|g| g.restart_at(x_t, parallel));
        } else {
            self.gtd
                .iter_mut()
                .for_each(|g| g.restart_at(x_t, parallel));
        }
        match &mut self.last {
            Some((x, obs)) => {
                x.clone_from(x_t);
                obs.clear();
                obs.extend_from_slice(obs_t);
            }
            None => self.last = Some((x_t.clone(), obs_t.to_vec())),
        }
        Ok(())
    }

    /// Number of demons.
    pub fn len(&self) -> usize {
        self.slots.len()
    }

    /// True when there are no demons.
    pub fn is_empty(&self) -> bool {
        self.slots.is_empty()
    }

    /// Number of trace groups.
    pub fn groups(&self) -> usize {
        self.td.len() + self.gtd.len() + self.gq.len()
    }

    /// A demon's id by name.
    pub fn id(&self, name: &str) -> Option<DemonId> {
        self.by_name.get(name).copied()
    }

    /// A demon's name.
    pub fn name(&self, id: DemonId) -> &str {
        &self.slots[id.0].name
    }

    /// A demon's prediction at the latest observation (NaN once diverged).
    pub fn prediction(&self, id: DemonId) -> f64 {
        match self.slots[id.0].place {
            Place::Td { group, column } => self.td[group].prediction(column),
            Place::Gtd { group, column } => self.gtd[group].prediction(column),
            Place::Gq { group, column } => self.gq[group].prediction(column),
        }
    }

    /// Every demon's prediction, in id order.
    pub fn predictions(&self) -> Vec<f64> {
        (0..self.len())
            .map(|i| self.prediction(DemonId(i)))
            .collect()
    }

    /// A demon's RUPEE estimate (RUPEE_vec or RUPEE_scalar, as it was added), when monitored.
    pub fn rupee(&self, id: DemonId) -> Option<f64> {
        match self.slots[id.0].place {
            Place::Td { .. } | Place::Gq { .. } => None,
            Place::Gtd { group, column } => self.gtd[group].rupee(column),
        }
    }

    /// A demon's status.
    pub fn status(&self, id: DemonId) -> &DemonStatus {
        match self.slots[id.0].place {
            Place::Td { group, column } => self.td[group].status(column),
            Place::Gtd { group, column } => self.gtd[group].status(column),
            Place::Gq { group, column } => self.gq[group].status(column),
        }
    }

    /// Stops a learning demon for `fault` found outside the learners (a runaway prediction): it
    /// is frozen from `tick` on and predicts NaN, as a demon that diverged inside.
    pub fn freeze(&mut self, id: DemonId, tick: u64, fault: crate::Fault) {
        match self.slots[id.0].place {
            Place::Td { group, column } => self.td[group].freeze(column, tick, fault),
            Place::Gtd { group, column } => self.gtd[group].freeze(column, tick, fault),
            Place::Gq { group, column } => self.gq[group].freeze(column, tick, fault),
        }
    }

    /// The demons that have diverged.
    pub fn diverged(&self) -> impl Iterator<Item = DemonId> + '_ {
        (0..self.len())
            .map(DemonId)
            .filter(|&id| *self.status(id) != DemonStatus::Learning)
    }

    /// A demon's weights, made explicit (O(n)).
    pub fn weights(&self, id: DemonId) -> Vec<f64> {
        match self.slots[id.0].place {
            Place::Td { group, column } => self.td[group].weights(column),
            Place::Gtd { group, column } => self.gtd[group].weights(column),
            Place::Gq { group, column } => self.gq[group].weights(column),
        }
    }

    /// Negates every demon's primary weights.
    pub fn negate_weights(&mut self) {
        self.td.iter_mut().for_each(TdGroup::negate_weights);
        self.gtd.iter_mut().for_each(GtdGroup::negate_weights);
        self.gq.iter_mut().for_each(GqGroup::negate_weights);
    }

    /// Bytes of learning state held (weights, traces, per-demon scalars).
    pub fn state_bytes(&self) -> usize {
        self.td.iter().map(TdGroup::state_bytes).sum::<usize>()
            + self.gtd.iter().map(GtdGroup::state_bytes).sum::<usize>()
    }
}

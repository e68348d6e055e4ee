//! [`Horde`]: the demon set a runner uses. Each demon goes to the fast path when it can
//! ([`FastHorde::supports`]), and to the reference [`DemonSet`] otherwise — a demon whose
//! prediction another question reads, a control demon, a true online TD(λ), HTD(λ), GTD2,
//! LSTD(λ) or off-policy TD(λ) demon, a UDE-monitored demon, a RUPEE-monitored demon that is not
//! GTD(λ). The placement is made at the first step, when every question is
//! known; until then demons are only described and checked.

use std::collections::HashMap;

use super::demon_set::check_demon;
use super::fast::FastHorde;
use super::{
    Cumulant, DemonId, DemonSet, DemonStatus, HordeError, LearnerKind, LearnerParams, Question,
    RupeeKind, RupeeScalar, RupeeVec, SparseVec, StateActionLayout, Step, StepSize, TargetPolicy,
    Ude,
};

// The Horde and the two sets it places demons in are shared across rayon's threads.
const _: () = {
    const fn send_sync<T: Send + Sync>() {}
    send_sync::<Horde>();
    send_sync::<DemonSet>();
    send_sync::<FastHorde>();
};

/// A demon as added, before placement.
#[derive(Clone, Debug)]
struct Spec {
    name: String,
    question: Question,
    kind: LearnerKind,
    params: LearnerParams,
    rupee: Option<(RupeeKind, StepSize, f64)>,
    ude: Option<(f64, f64)>,
}

/// Where a placed demon lives, by its id there.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Place {
    Fast(DemonId),
    Reference(DemonId),
}

/// A Horde that learns each demon on the fastest path that can learn it exactly.
#[derive(Debug)]
pub struct Horde {
    layout: StateActionLayout,
    specs: Vec<Spec>,
    by_name: HashMap<String, DemonId>,
    places: Vec<Place>,
    fast: FastHorde,
    reference: DemonSet,
    use_fast: bool,
    parallel: bool,
    started: bool,
    /// The stream will have gaps ([`restart_at`](Self::restart_at)).
    gaps: bool,
}

impl Horde {
    /// An empty Horde over `n_state` features and `n_actions` actions.
    pub fn new(n_state: usize, n_actions: usize) -> Self {
        Self {
            layout: StateActionLayout::new(n_state, n_actions),
            specs: Vec::new(),
            by_name: HashMap::new(),
            places: Vec::new(),
            fast: FastHorde::new(n_state, n_actions),
            reference: DemonSet::new(n_state, n_actions),
            use_fast: true,
            parallel: true,
            started: false,
            gaps: false,
        }
    }

    /// Prepares for a stream with gaps ([`restart_at`](Self::restart_at)), before the first
    /// step: of the demons the fast path supports, only GTD(λ) ones are placed there (its
    /// TD(λ) and GQ(λ) groups cannot restart their traces); the others learn on the reference
    /// path.
    pub fn set_gaps(&mut self, gaps: bool) {
        self.gaps = gaps;
    }

    /// Learns every demon with the reference learners (for checking and benchmarking).
    pub fn set_fast(&mut self, use_fast: bool) {
        self.use_fast = use_fast;
    }

    /// Updates demons one by one instead of in parallel (the same results, bit for bit).
    pub fn set_parallel(&mut self, parallel: bool) {
        self.parallel = parallel;
        self.fast.set_parallel(parallel);
        self.reference.set_parallel(parallel);
    }

    /// Adds a prediction demon (checked now: name, parameters, references, target policy).
    pub fn add(
        &mut self,
        name: impl Into<String>,
        question: Question,
        kind: LearnerKind,
        params: &LearnerParams,
    ) -> Result<DemonId, HordeError> {
        let name = name.into();
        if self.started {
            return Err(HordeError::InvalidDemon {
                name,
                message: "demons must be added before the first step".into(),
            });
        }
        let id = DemonId(self.specs.len());
        check_demon(
            self.layout,
            id,
            &name,
            self.by_name.contains_key(&name),
            &question,
            kind,
            params,
            |j| self.specs.get(j.0).map(|s| s.kind),
        )?;
        self.by_name.insert(name.clone(), id);
        self.specs.push(Spec {
            name,
            question,
            kind,
            params: *params,
            rupee: None,
            ude: None,
        });
        Ok(id)
    }

    super::demon_set::add_control!(specs);

    /// Monitors a demon with RUPEE_vec (`α_ĥ`, `β₀`).
    pub fn monitor_rupee(
        &mut self,
        id: DemonId,
        alpha_hat: StepSize,
        beta_0: f64,
    ) -> Result<(), HordeError> {
        RupeeVec::new(0, alpha_hat, beta_0)?;
        self.specs[id.0].rupee = Some((RupeeKind::Vec, alpha_hat, beta_0));
        Ok(())
    }

    /// Monitors a demon with RUPEE_scalar (`α_ĥ`, `β₀`) instead of RUPEE_vec.
    pub fn monitor_rupee_scalar(
        &mut self,
        id: DemonId,
        alpha_hat: StepSize,
        beta_0: f64,
    ) -> Result<(), HordeError> {
        RupeeScalar::new(0, alpha_hat, beta_0)?;
        self.specs[id.0].rupee = Some((RupeeKind::Scalar, alpha_hat, beta_0));
        Ok(())
    }

    /// Monitors a demon with UDE (`β₀`, `ε`).
    pub fn monitor_ude(
        &mut self,
        id: DemonId,
        beta_0: f64,
        epsilon: f64,
    ) -> Result<(), HordeError> {
        Ude::new(beta_0, epsilon)?;
        self.specs[id.0].ude = Some((beta_0, epsilon));
        Ok(())
    }

    /// Places every demon: fast where it can be learned fast, the reference set otherwise.
    fn place(&mut self) -> Result<(), HordeError> {
        let mut referenced = vec![false; self.specs.len()];
        for s in &self.specs {
            for r in s.question.cumulant.referenced_demons() {
                referenced[r.0] = true;
            }
            if let TargetPolicy::Greedy(r) = s.question.policy {
                referenced[r.0] = true;
            }
        }
        // Reference ids of the demons placed there, to rewrite the references between them.
        let mut reference_id = vec![None; self.specs.len()];
        let mut places = Vec::with_capacity(self.specs.len());
        for (k, s) in self.specs.iter().enumerate() {
            let fast_ok = self.use_fast
                && !referenced[k]
                && FastHorde::supports(&s.question, s.kind)
                && s.params.trace_max.is_none()
                && s.ude.is_none()
                && (s.rupee.is_none() || s.kind == LearnerKind::Gtd)
                && (!self.gaps || s.kind == LearnerKind::Gtd);
            if fast_ok {
                let id = match s.rupee {
                    Some((rupee, alpha_hat, beta_0)) => self.fast.add_with_rupee(
                        s.name.clone(),
                        s.question.clone(),
                        &s.params,
                        rupee,
                        alpha_hat,
                        beta_0,
                    )?,
                    None => self
                        .fast
                        .add(s.name.clone(), s.question.clone(), s.kind, &s.params)?,
                };
                places.push(Place::Fast(id));
                continue;
            }
            let local = DemonId(self.reference.len());
            reference_id[k] = Some(local);
            let mut question = s.question.clone();
            let remap = |id: DemonId| {
                reference_id[id.0].expect("referenced demons are placed in the reference set")
            };
            question.cumulant = remap_cumulant(question.cumulant, &remap);
            if let TargetPolicy::Greedy(r) = question.policy {
                question.policy = TargetPolicy::Greedy(if r.0 == k { local } else { remap(r) });
            }
            let id = self
                .reference
                .add(s.name.clone(), question, s.kind, &s.params)?;
            let n = self.reference.demon(id).learner().weights().len();
            match s.rupee {
                Some((RupeeKind::Scalar, alpha_hat, beta_0)) => self
                    .reference
                    .monitor_rupee_scalar(id, RupeeScalar::new(n, alpha_hat, beta_0)?)?,
                Some((RupeeKind::Vec, alpha_hat, beta_0)) => self
                    .reference
                    .monitor_rupee(id, RupeeVec::new(n, alpha_hat, beta_0)?)?,
                None => {}
            }
            if let Some((beta_0, epsilon)) = s.ude {
                self.reference.monitor_ude(id, Ude::new(beta_0, epsilon)?);
            }
            places.push(Place::Reference(id));
        }
        self.places = places;
        Ok(())
    }

    /// Places the demons now, if the first step has not yet done it.
    fn ensure_placed(&mut self) -> Result<(), HordeError> {
        if !self.started {
            self.place()?;
            self.started = true;
        }
        Ok(())
    }

    /// Learns from one tick of the stream (contiguous: each `x_t` is the previous `x_tp1`,
    /// unless [`start_episode`](Self::start_episode) came in between).
    pub fn step(&mut self, step: &Step<'_>) -> Result<(), HordeError> {
        self.ensure_placed()?;
        if !self.fast.is_empty() {
            self.fast.step(step)?;
        }
        if !self.reference.is_empty() {
            self.reference.step(step)?;
        }
        Ok(())
    }

    /// Starts a new episode: the next step's `x_t` need not follow the last step's `x_tp1`
    /// (another pass over a training set), and every demon starts it with `γ_t = 0`
    /// ([`DemonSet::start_episode`]). Only the reference path has episodes: call
    /// [`set_fast(false)`](Self::set_fast) before the first step of a Horde that needs them;
    /// with demons on the fast path this is an error and nothing changes.
    pub fn start_episode(&mut self) -> Result<(), HordeError> {
        self.ensure_placed()?;
        if !self.fast.is_empty() {
            return Err(HordeError::InvalidDemon {
                name: self.fast.name(DemonId(0)).to_owned(),
                message: "demons on the fast path learn one contiguous stream: a Horde that \
                          starts episodes must be built with `set_fast(false)`"
                    .into(),
            });
        }
        self.reference.start_episode();
        Ok(())
    }

    /// Learning skips to the state `x_t` with readings `obs_t`, which need not follow the last
    /// step's `x_tp1`: a gap in the stream from which nothing is learned (thesis §8.4.1, whose
    /// Algorithm 1 learns nothing during test excursions and recovery). A runner calls it on
    /// every state of the gap and then steps on from the last: every trace restarts there (a
    /// new episode), the predictions are those of the current weights at `x_t`, and no weight
    /// or RUPEE estimate changes. Needs [`set_gaps(true)`](Self::set_gaps) before the first
    /// step when TD(λ) or GQ(λ) demons could go to the fast path.
    pub fn restart_at(&mut self, x_t: &SparseVec, obs_t: &[f64]) -> Result<(), HordeError> {
        if x_t.len() != self.layout.n_state {
            return Err(HordeError::DimensionMismatch(format!(
                "a feature vector of length {}, the Horde expects {}",
                x_t.len(),
                self.layout.n_state
            )));
        }
        self.ensure_placed()?;
        if !self.fast.is_empty() {
            self.fast.restart_at(x_t, obs_t)?;
        }
        if !self.reference.is_empty() {
            self.reference.restart_at(x_t);
        }
        Ok(())
    }

    /// The greedy action of control demon `id` (learned by Greedy-GQ(λ)) in the state with
    /// features `x`: `argmax_a q̂(x, a)`, the lowest index among ties. Errors: `id` is not a
    /// control demon, or it has diverged (it has no greedy policy then).
    pub fn greedy_action(&mut self, id: DemonId, x: &SparseVec) -> Result<usize, HordeError> {
        self.ensure_placed()?;
        let spec = self
            .specs
            .get(id.0)
            .ok_or_else(|| HordeError::UnknownDemon(format!("#{}", id.0)))?;
        if spec.kind != LearnerKind::GreedyGq {
            return Err(HordeError::InvalidDemon {
                name: spec.name.clone(),
                message: format!(
                    "only a control demon (Greedy-GQ(λ)) has a greedy policy; this one is learned \
                     by {}",
                    spec.kind.paper_name()
                ),
            });
        }
        let Some(Place::Reference(local)) = self.places.get(id.0).copied() else {
            unreachable!("control demons are placed in the reference set")
        };
        if !self.reference.demon(local).is_learning() {
            return Err(HordeError::InvalidDemon {
                name: spec.name.clone(),
                message: "the control demon has diverged: it has no greedy policy".into(),
            });
        }
        Ok(self.reference.greedy_action(local, x))
    }

    /// Number of demons.
    pub fn len(&self) -> usize {
        self.specs.len()
    }

    /// True when there are no demons.
    pub fn is_empty(&self) -> bool {
        self.specs.is_empty()
    }

    /// A demon's id by name.
    pub fn id(&self, name: &str) -> Option<DemonId> {
        self.by_name.get(name).copied()
    }

    /// A demon's name.
    pub fn name(&self, id: DemonId) -> &str {
        &self.specs[id.0].name
    }

    /// True when the demon is learned on the fast path (known after the first step).
    pub fn is_fast(&self, id: DemonId) -> bool {
        matches!(self.places.get(id.0), Some(Place::Fast(_)))
    }

    /// A demon's latest prediction (0 before the first step, NaN once diverged).
    pub fn prediction(&self, id: DemonId) -> f64 {
        match self.places.get(id.0) {
            None => 0.0,
            Some(Place::Fast(f)) => self.fast.prediction(*f),
            Some(Place::Reference(r)) => self.reference.demon(*r).prediction(),
        }
    }

    /// Every demon's latest prediction, in id order.
    pub fn predictions(&self) -> Vec<f64> {
        (0..self.len())
            .map(|k| self.prediction(DemonId(k)))
            .collect()
    }

    /// A demon's RUPEE estimate (RUPEE_vec or RUPEE_scalar), when monitored.
    pub fn rupee(&self, id: DemonId) -> Option<f64> {
        match self.places.get(id.0) {
            None => self.specs[id.0].rupee.map(|_| 0.0),
            Some(Place::Fast(f)) => self.fast.rupee(*f),
            Some(Place::Reference(r)) => self.reference.demon(*r).rupee(),
        }
    }

    /// A demon's UDE, when monitored.
    pub fn ude(&self, id: DemonId) -> Option<f64> {
        match self.places.get(id.0) {
            None => self.specs[id.0].ude.map(|_| 0.0),
            Some(Place::Fast(_)) => None,
            Some(Place::Reference(r)) => self.reference.demon(*r).ude(),
        }
    }

    /// A demon's status.
    pub fn status(&self, id: DemonId) -> DemonStatus {
        match self.places.get(id.0) {
            None => DemonStatus::Learning,
            Some(Place::Fast(f)) => self.fast.status(*f).clone(),
            Some(Place::Reference(r)) => self.reference.demon(*r).status().clone(),
        }
    }

    /// Stops a learning demon for `fault` found outside the learners (a runaway prediction, see
    /// [`Question::return_bound`](super::Question::return_bound)): it is frozen from `tick` on,
    /// predicts NaN and reports `fault` as its status.
    pub fn freeze(&mut self, id: DemonId, tick: u64, fault: super::Fault) {
        match self.places.get(id.0) {
            None => {}
            Some(Place::Fast(f)) => self.fast.freeze(*f, tick, fault),
            Some(Place::Reference(r)) => self.reference.freeze(*r, tick, fault),
        }
    }

    /// The demons that have diverged.
    pub fn diverged(&self) -> Vec<DemonId> {
        (0..self.len())
            .map(DemonId)
            .filter(|&id| self.status(id) != DemonStatus::Learning)
            .collect()
    }

    /// Negates every demon's primary weights (the scripted change of thesis §8.4.3).
    pub fn negate_weights(&mut self) {
        self.fast.negate_weights();
        self.reference.negate_weights();
    }
}

fn remap_cumulant(cumulant: Cumulant, remap: &dyn Fn(DemonId) -> DemonId) -> Cumulant {
    match cumulant {
        Cumulant::Prediction(id) => Cumulant::Prediction(remap(id)),
        Cumulant::Outcome(o) => Cumulant::Outcome(Box::new(remap_cumulant(*o, remap))),
        other => other,
    }
}

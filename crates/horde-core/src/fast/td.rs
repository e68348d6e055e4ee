//! The TD(λ) groups of the fast Horde (see the module doc of [`super`] for the derivation).

use rayon::prelude::*;

use crate::{Cumulant, DemonStatus, Fault, Signals, SparseVec, Step, StepSize, Termination};

/// Demons per block: a block's `U` is `n × BLOCK` numbers, row `j` holding the weights of
/// feature `j` for the block's demons, contiguous (256 bytes: four cache lines, SIMD-friendly).
pub const BLOCK: usize = 64;

/// The smallest trace scale `c` before the trace is renormalised (folded).
pub const C_MIN: f64 = 1e-2;

/// A fold happens at least this often, even when `γλ` is close to 1.
pub const MAX_TICKS_BETWEEN_FOLDS: u64 = 1000;

/// Up to [`BLOCK`] demons of one group.
#[derive(Clone, Debug)]
struct Block {
    /// `U`, feature-major: `u[j * BLOCK + i]`.
    u: Vec<f32>,
    /// `D_i`.
    d: [f64; BLOCK],
    /// `w_iᵀx_t` for the next tick's δ.
    v: [f64; BLOCK],
    /// Base step size `α_i` (or `α₀` when normalised by `‖x_t‖₁`).
    alpha: [f64; BLOCK],
    normalised: [bool; BLOCK],
    cumulants: Vec<Cumulant>,
    status: Vec<DemonStatus>,
    delta: [f64; BLOCK],
}

/// What every block of a group needs for one tick.
struct Shared<'a> {
    x_tp1: &'a SparseVec,
    e_hat: &'a [f64],
    c: f64,
    gamma_tp1: f64,
    norm_x_t: f64,
    fold: Option<&'a [u32]>,
    /// Per active feature of `x_tp1`: the change `Δ_j` of `ê_j`, and its new value.
    delta_e_hat: &'a [f64],
    e_hat_new: &'a [f64],
    signals_tp1: Signals<'a>,
    tick: u64,
    kernel: super::Kernel,
}

impl Block {
    fn new(n: usize) -> Self {
        Self {
            u: vec![0.0; n * BLOCK],
            d: [0.0; BLOCK],
            v: [0.0; BLOCK],
            alpha: [0.0; BLOCK],
            normalised: [false; BLOCK],
            cumulants: Vec::with_capacity(BLOCK),
            status: Vec::with_capacity(BLOCK),
            delta: [0.0; BLOCK],
        }
    }

    fn len(&self) -> usize {
        self.cumulants.len()
    }

    // One tick of this block, compiled for the kernel the Horde runs (see `Kernel`).
    super::block_kernels!();

    #[inline(always)]
    fn tick_kernel(&mut self, s: &Shared<'_>) {
        let len = self.len();
        // Pass 1: w_tᵀx_{t+1}.
        let mut v_tp1 = [0.0f64; BLOCK];
        for (j, x_j) in s.x_tp1.iter() {
            let row = &self.u[j * BLOCK..(j + 1) * BLOCK];
            let e_hat_j = s.e_hat[j];
            for ((acc, &u), &d) in v_tp1.iter_mut().zip(row).zip(&self.d) {
                *acc += x_j * (f64::from(u) + e_hat_j * d);
            }
        }
        // δ_i and D_i ← D_i + α_i δ_i c (one demon's scalars across several arrays).
        #[allow(clippy::needless_range_loop)]
        for i in 0..len {
            if self.status[i] != DemonStatus::Learning {
                continue;
            }
            let Some(z_tp1) = super::cumulant_or_fault(
                &self.cumulants[i],
                &s.signals_tp1,
                s.gamma_tp1,
                &mut self.status[i],
                s.tick,
            ) else {
                continue;
            };
            let delta = z_tp1 + s.gamma_tp1 * v_tp1[i] - self.v[i];
            let alpha = if self.normalised[i] && s.norm_x_t > 0.0 {
                self.alpha[i] / s.norm_x_t
            } else {
                self.alpha[i]
            };
            self.delta[i] = delta;
            self.d[i] += alpha * delta * s.c;
            // Checked before a fold can spread a non-finite D into U and zero it.
            if !self.d[i].is_finite() {
                self.status[i] = DemonStatus::Diverged {
                    tick: s.tick,
                    fault: Fault::NonFiniteWeights,
                };
            }
        }
        // Fold: make every weight in the trace's support explicit.
        if let Some(support) = s.fold {
            for &j in support {
                let j = j as usize;
                let row = &mut self.u[j * BLOCK..(j + 1) * BLOCK];
                let e_hat_j = s.e_hat[j];
                for (u, &d) in row.iter_mut().zip(&self.d) {
                    *u = (f64::from(*u) + e_hat_j * d) as f32;
                }
            }
            self.d = [0.0; BLOCK];
        }
        // Pass 2: x_{t+1} joins the trace (U ← U − Δ D), and w_{t+1}ᵀx_{t+1} exactly.
        let mut v = [0.0f64; BLOCK];
        for (k, (j, x_j)) in s.x_tp1.iter().enumerate() {
            let row = &mut self.u[j * BLOCK..(j + 1) * BLOCK];
            let (delta_j, e_hat_new) = (s.delta_e_hat[k], s.e_hat_new[k]);
            for ((u, acc), &d) in row.iter_mut().zip(v.iter_mut()).zip(&self.d) {
                *u = (f64::from(*u) - delta_j * d) as f32;
                *acc += x_j * (f64::from(*u) + e_hat_new * d);
            }
        }
        self.v = v;
        #[allow(clippy::needless_range_loop)]
        for i in 0..len {
            if self.status[i] == DemonStatus::Learning
                && !(self.v[i].is_finite() && self.delta[i].is_finite() && self.d[i].is_finite())
            {
                self.status[i] = DemonStatus::Diverged {
                    tick: s.tick,
                    fault: Fault::NonFiniteWeights,
                };
            }
        }
    }
}

/// Demons sharing one trace: same termination and λ, on-policy TD(λ).
#[derive(Clone, Debug)]
pub(super) struct TdGroup {
    pub termination: Termination,
    pub lambda: f64,
    blocks: Vec<Block>,
    /// The trace is `c · ê`.
    e_hat: Vec<f64>,
    c: f64,
    /// Features with `ê_j ≠ 0`, and a membership mask.
    support: Vec<u32>,
    in_support: Vec<bool>,
    ticks_since_fold: u64,
    started: bool,
    /// Set when the termination failed: every demon of the group is frozen.
    faulted: bool,
}

impl TdGroup {
    pub fn new(n: usize, termination: Termination, lambda: f64) -> Self {
        Self {
            termination,
            lambda,
            blocks: Vec::new(),
            e_hat: vec![0.0; n],
            c: 1.0,
            support: Vec::new(),
            in_support: vec![false; n],
            ticks_since_fold: 0,
            started: false,
            faulted: false,
        }
    }

    fn add_to_support(&mut self, x: &SparseVec) {
        for &j in x.indices() {
            if !self.in_support[j as usize] {
                self.in_support[j as usize] = true;
                self.support.push(j);
            }
        }
    }

    /// `e_0 = x_0`, with all weights still zero.
    fn start(&mut self, x_t: &SparseVec) {
        for (j, x_j) in x_t.iter() {
            self.e_hat[j] = x_j;
        }
        self.add_to_support(x_t);
        self.c = 1.0;
        self.started = true;
    }

    pub fn tick(
        &mut self,
        step: &Step<'_>,
        signals_tp1: &Signals<'_>,
        tick: u64,
        parallel: bool,
        kernel: super::Kernel,
    ) {
        if self.faulted {
            return;
        }
        if !self.started {
            self.start(step.x_t);
        }
        let gamma_tp1 = self.termination.gamma(signals_tp1);
        if let Some(fault) = super::gamma_fault(gamma_tp1) {
            for b in &mut self.blocks {
                super::fault_all(&mut b.status, tick, &fault);
            }
            self.faulted = true;
            return;
        }
        // The decay of the next trace, e_{t+1} = γ_{t+1} λ e_t + x_{t+1}.
        let decay = gamma_tp1 * self.lambda;
        let c_new = self.c * decay;
        self.ticks_since_fold += 1;
        let fold =
            decay == 0.0 || c_new < C_MIN || self.ticks_since_fold >= MAX_TICKS_BETWEEN_FOLDS;
        let mut delta_e_hat = Vec::with_capacity(step.x_tp1.nnz());
        let mut e_hat_new = Vec::with_capacity(step.x_tp1.nnz());
        for (j, x_j) in step.x_tp1.iter() {
            if fold {
                // After the fold D = 0 (so Δ does not matter) and c = 1.
                delta_e_hat.push(0.0);
                e_hat_new.push(self.e_hat[j] * c_new + x_j);
            } else {
                let delta = x_j / c_new;
                delta_e_hat.push(delta);
                e_hat_new.push(self.e_hat[j] + delta);
            }
        }
        {
            let shared = Shared {
                x_tp1: step.x_tp1,
                e_hat: &self.e_hat,
                c: self.c,
                gamma_tp1,
                norm_x_t: step.x_t.l1_norm(),
                fold: fold.then_some(self.support.as_slice()),
                delta_e_hat: &delta_e_hat,
                e_hat_new: &e_hat_new,
                signals_tp1: *signals_tp1,
                tick,
                kernel,
            };
            if parallel {
                self.blocks.par_iter_mut().for_each(|b| b.tick(&shared));
            } else {
                self.blocks.iter_mut().for_each(|b| b.tick(&shared));
            }
        }
        if fold {
            if decay == 0.0 {
                for &j in &self.support {
                    self.e_hat[j as usize] = 0.0;
                    self.in_support[j as usize] = false;
                }
                self.support.clear();
            } else {
                for &j in &self.support {
                    self.e_hat[j as usize] *= c_new;
                }
                // Features whose trace has decayed to exactly zero leave the support: their
                // weights are explicit now, so this is exact and keeps later folds small.
                let (e_hat, in_support) = (&self.e_hat, &mut self.in_support);
                self.support.retain(|&j| {
                    let keep = e_hat[j as usize] != 0.0;
                    in_support[j as usize] = keep;
                    keep
                });
            }
            self.c = 1.0;
            self.ticks_since_fold = 0;
        } else {
            self.c = c_new;
        }
        for (k, &j) in step.x_tp1.indices().iter().enumerate() {
            self.e_hat[j as usize] = e_hat_new[k];
        }
        self.add_to_support(step.x_tp1);
    }

    pub fn weights(&self, column: usize) -> Vec<f64> {
        let block = &self.blocks[column / BLOCK];
        let i = column % BLOCK;
        (0..self.e_hat.len())
            .map(|j| f64::from(block.u[j * BLOCK + i]) + self.e_hat[j] * block.d[i])
            .collect()
    }

    /// Adds a demon (before the first tick); returns its column in the group.
    pub fn push(&mut self, cumulant: Cumulant, alpha: StepSize) -> usize {
        debug_assert!(!self.started, "demons join a group before its first tick");
        let n = self.e_hat.len();
        if self.blocks.last().is_none_or(|b| b.len() == BLOCK) {
            self.blocks.push(Block::new(n));
        }
        let block_index = self.blocks.len() - 1;
        let block = self.blocks.last_mut().expect("pushed above");
        let i = block.len();
        let (alpha, normalised) = match alpha {
            StepSize::Constant(a) => (a, false),
            StepSize::PerActiveFeature(a) => (a, true),
        };
        block.alpha[i] = alpha;
        block.normalised[i] = normalised;
        block.cumulants.push(cumulant);
        block.status.push(DemonStatus::Learning);
        block_index * BLOCK + i
    }

    fn locate(&self, column: usize) -> (&Block, usize) {
        (&self.blocks[column / BLOCK], column % BLOCK)
    }

    pub fn prediction(&self, column: usize) -> f64 {
        let (b, i) = self.locate(column);
        match b.status[i] {
            DemonStatus::Learning => b.v[i],
            DemonStatus::Diverged { .. } => f64::NAN,
        }
    }

    /// Marks a learning column diverged from outside (see [`FastHorde::freeze`](super::FastHorde::freeze)).
    pub fn freeze(&mut self, column: usize, tick: u64, fault: crate::Fault) {
        let b = &mut self.blocks[column / BLOCK];
        let i = column % BLOCK;
        if b.status[i] == DemonStatus::Learning {
            b.status[i] = DemonStatus::Diverged { tick, fault };
        }
    }

    pub fn status(&self, column: usize) -> &DemonStatus {
        let (b, i) = self.locate(column);
        &b.status[i]
    }

    /// `U ← −U`, `D ← −D` negates (1) exactly.
    pub fn negate_weights(&mut self) {
        for b in &mut self.blocks {
            b.u.iter_mut().for_each(|u| *u = -*u);
            b.d.iter_mut().for_each(|d| *d = -*d);
            b.v.iter_mut().for_each(|v| *v = -*v);
        }
    }

    pub fn state_bytes(&self) -> usize {
        let n = self.e_hat.len();
        n * 9 + self.support.capacity() * 4 + self.blocks.len() * (n * BLOCK * 4 + BLOCK * 8 * 4)
    }
}

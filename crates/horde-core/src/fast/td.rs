//! The TD(λ) groups of the fast Horde (see the module doc of [`super`] for the derivation).

use super::group::{self, Columns, LazyTrace, Schedule, TickContext};
use crate::{Cumulant, DemonStatus, Signals, SparseVec, Step, StepSize, Termination};

/// Demons per block: a block's `U` is `n × BLOCK` numbers, row `j` holding the weights of
/// feature `j` for the block's demons, contiguous (256 bytes: four cache lines, SIMD-friendly).
pub const BLOCK: usize = 64;

/// The smallest trace scale `c` before the trace is renormalised (folded).
pub const C_MIN: f64 = 1e-2;

/// A fold happens at least this often, even when `γλ` is close to 1.
pub const MAX_TICKS_BETWEEN_FOLDS: u64 = 1000;

/// Up to [`BLOCK`] demons of one group.
#[derive(Clone, Debug)]
pub(super) struct Block {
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
    norm_x_t: f64,
    fold: Option<&'a [u32]>,
    /// Per active feature of `x_tp1`: the change `Δ_j` of `ê_j`, and its new value.
    delta_e_hat: &'a [f64],
    e_hat_new: &'a [f64],
    /// The signals at `t+1`, `γ_{t+1}`, the tick and the kernel.
    now: TickContext<'a>,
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

    fn row(&self, j: usize) -> std::ops::Range<usize> {
        j * BLOCK..(j + 1) * BLOCK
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
            let Some(z_tp1) = s.now.cumulant(&self.cumulants[i], &mut self.status[i]) else {
                continue;
            };
            let delta = z_tp1 + s.now.gamma_tp1 * v_tp1[i] - self.v[i];
            let alpha = if self.normalised[i] && s.norm_x_t > 0.0 {
                self.alpha[i] / s.norm_x_t
            } else {
                self.alpha[i]
            };
            self.delta[i] = delta;
            self.d[i] += alpha * delta * s.c;
            // Checked before a fold can spread a non-finite D into U and zero it.
            super::check_finite(&mut self.status[i], s.now.tick, [self.d[i]]);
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
        s.now
            .check_all_finite(&mut self.status, |i| [self.v[i], self.delta[i], self.d[i]]);
    }
}

group::demon_block!(Block, width: BLOCK, rows: u, predictions: v);

/// Demons sharing one trace: same termination and λ, on-policy TD(λ).
#[derive(Clone, Debug)]
pub(super) struct TdGroup {
    pub termination: Termination,
    pub lambda: f64,
    pub columns: Columns<Block>,
    pub trace: LazyTrace,
    started: bool,
    /// Set when the termination failed: every demon of the group is frozen.
    faulted: bool,
}

impl TdGroup {
    pub fn new(n: usize, termination: Termination, lambda: f64) -> Self {
        Self {
            termination,
            lambda,
            columns: Columns::new(),
            trace: LazyTrace::new(n),
            started: false,
            faulted: false,
        }
    }

    pub fn tick(&mut self, step: &Step<'_>, signals_tp1: &Signals<'_>, schedule: &Schedule) {
        if self.faulted {
            return;
        }
        if !self.started {
            // e_0 = x_0, with all weights still zero.
            self.trace.set(step.x_t, step.x_t.values());
            self.started = true;
        }
        let gamma_tp1 = self.termination.gamma(signals_tp1);
        if let Some(fault) = super::gamma_fault(gamma_tp1) {
            self.columns.fault_all(schedule.tick, &fault);
            self.faulted = true;
            return;
        }
        // The decay of the next trace, e_{t+1} = γ_{t+1} λ e_t + x_{t+1}.
        let decay = gamma_tp1 * self.lambda;
        let c_new = self.trace.c * decay;
        let fold_due = self.trace.count_tick();
        let fold = decay == 0.0 || c_new < C_MIN || fold_due;
        let mut delta_e_hat = Vec::with_capacity(step.x_tp1.nnz());
        let mut e_hat_new = Vec::with_capacity(step.x_tp1.nnz());
        for (j, x_j) in step.x_tp1.iter() {
            if fold {
                // After the fold D = 0 (so Δ does not matter) and c = 1.
                delta_e_hat.push(0.0);
                e_hat_new.push(self.trace.e_hat[j] * c_new + x_j);
            } else {
                let delta = x_j / c_new;
                delta_e_hat.push(delta);
                e_hat_new.push(self.trace.e_hat[j] + delta);
            }
        }
        let shared = Shared {
            x_tp1: step.x_tp1,
            e_hat: &self.trace.e_hat,
            c: self.trace.c,
            norm_x_t: step.x_t.l1_norm(),
            fold: fold.then_some(self.trace.support.as_slice()),
            delta_e_hat: &delta_e_hat,
            e_hat_new: &e_hat_new,
            now: schedule.context(signals_tp1, gamma_tp1),
        };
        schedule.for_each(&mut self.columns.blocks, |b| b.tick(&shared));
        if !fold {
            self.trace.c = c_new;
        } else if decay == 0.0 {
            self.trace.reset();
        } else {
            self.trace.fold(c_new);
        }
        self.trace.set(step.x_tp1, &e_hat_new);
    }

    /// Adds a demon (before the first tick); returns its column in the group.
    pub fn push(&mut self, cumulant: Cumulant, alpha: StepSize) -> usize {
        debug_assert!(!self.started, "demons join a group before its first tick");
        let n = self.trace.n();
        if self.columns.blocks.last().is_none_or(|b| b.len() == BLOCK) {
            self.columns.blocks.push(Block::new(n));
        }
        let block_index = self.columns.blocks.len() - 1;
        let block = self.columns.blocks.last_mut().expect("pushed above");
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

    /// `U ← −U`, `D ← −D` negates (1) exactly.
    pub fn negate_weights(&mut self) {
        for b in &mut self.columns.blocks {
            b.u.iter_mut().for_each(|u| *u = -*u);
            b.d.iter_mut().for_each(|d| *d = -*d);
            b.v.iter_mut().for_each(|v| *v = -*v);
        }
    }

    pub fn state_bytes(&self) -> usize {
        let n = self.trace.n();
        n * 9
            + self.trace.support.capacity() * 4
            + self.columns.blocks.len() * (n * BLOCK * 4 + BLOCK * 8 * 4)
    }
}

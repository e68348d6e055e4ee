//! What the TD(λ), GTD(λ) and GQ(λ) groups of the fast Horde share: the lazily scaled trace
//! `e = c ê` and its support (the module doc of [`super`] derives them), the accessors of a
//! demon's column in a group's blocks, and how a tick runs over the blocks.

use rayon::prelude::*;

use super::Kernel;
use super::td::MAX_TICKS_BETWEEN_FOLDS;
use crate::{Cumulant, DemonStatus, Fault, Signals, SparseVec};

/// One group's eligibility trace, `e = c ê`, with the features on which `ê` is not zero.
#[derive(Clone, Debug)]
pub(super) struct LazyTrace {
    /// `ê`, one number per feature.
    pub e_hat: Vec<f64>,
    /// The scale `c`.
    pub c: f64,
    /// The features with `ê_j ≠ 0`, in the order they joined.
    pub support: Vec<u32>,
    in_support: Vec<bool>,
    ticks_since_fold: u64,
}

impl LazyTrace {
    /// The zero trace over `n` features, `c = 1`.
    pub fn new(n: usize) -> Self {
        Self {
            e_hat: vec![0.0; n],
            c: 1.0,
            support: Vec::new(),
            in_support: vec![false; n],
            ticks_since_fold: 0,
        }
    }

    /// The number of features.
    pub fn n(&self) -> usize {
        self.e_hat.len()
    }

    /// True when `ê_j` may be non-zero.
    pub fn in_support(&self, j: usize) -> bool {
        self.in_support[j]
    }

    /// Counts one more tick since the last fold; true when a fold is due however large `c`
    /// still is (every [`MAX_TICKS_BETWEEN_FOLDS`] ticks).
    pub fn count_tick(&mut self) -> bool {
        self.ticks_since_fold += 1;
        self.ticks_since_fold >= MAX_TICKS_BETWEEN_FOLDS
    }

    /// `ê_j ← values[k]` for the `k`-th active feature `j` of `x`; those features join the
    /// support.
    pub fn set(&mut self, x: &SparseVec, values: &[f64]) {
        for (&j, &value) in x.indices().iter().zip(values) {
            self.e_hat[j as usize] = value;
        }
        for &j in x.indices() {
            if !self.in_support[j as usize] {
                self.in_support[j as usize] = true;
                self.support.push(j);
            }
        }
    }

    /// A fold (the weights are explicit now): `ê ← scale · ê` on the support, `c ← 1`. Features
    /// whose `ê` is then exactly zero leave the support (so `scale = 0` empties it), which is
    /// exact and keeps later folds small.
    pub fn fold(&mut self, scale: f64) {
        for &j in &self.support {
            self.e_hat[j as usize] *= scale;
        }
        let (e_hat, in_support) = (&self.e_hat, &mut self.in_support);
        self.support.retain(|&j| {
            let keep = e_hat[j as usize] != 0.0;
            in_support[j as usize] = keep;
            keep
        });
        self.c = 1.0;
        self.ticks_since_fold = 0;
    }

    /// The trace restarts: `ê ← 0` and the support empties, `c ← 1`.
    pub fn reset(&mut self) {
        for &j in &self.support {
            self.e_hat[j as usize] = 0.0;
            self.in_support[j as usize] = false;
        }
        self.support.clear();
        self.c = 1.0;
        self.ticks_since_fold = 0;
    }
}

/// How one tick runs: its number, whether the blocks of a group update in parallel, and the
/// compiled kernel they run.
#[derive(Clone, Copy, Debug)]
pub(super) struct Schedule {
    pub tick: u64,
    pub parallel: bool,
    pub kernel: Kernel,
}

impl Schedule {
    /// What a group's blocks read of this tick, for a group whose termination gives
    /// `gamma_tp1`.
    pub fn context<'a>(&self, signals_tp1: &Signals<'a>, gamma_tp1: f64) -> TickContext<'a> {
        TickContext {
            signals_tp1: *signals_tp1,
            gamma_tp1,
            tick: self.tick,
            kernel: self.kernel,
        }
    }

    /// Runs `update` on every block, in parallel or one by one.
    pub fn for_each<B: Send>(&self, blocks: &mut [B], update: impl Fn(&mut B) + Send + Sync) {
        if self.parallel {
            blocks.par_iter_mut().for_each(update);
        } else {
            blocks.iter_mut().for_each(update);
        }
    }
}

/// What every block of a group reads of the tick besides its algorithm's own numbers: the
/// signals at `t+1`, the group's `γ_{t+1}`, the tick's number and the kernel it runs.
#[derive(Clone, Copy)]
pub(super) struct TickContext<'a> {
    pub signals_tp1: Signals<'a>,
    pub gamma_tp1: f64,
    pub tick: u64,
    pub kernel: Kernel,
}

impl TickContext<'_> {
    /// The cumulant `Z_{t+1}` of a demon whose status is `status`: `None` when the demon no
    /// longer learns, and when the cumulant is not a finite number (the demon is then marked
    /// diverged: a NaN reading must not reach its weights).
    #[inline(always)]
    pub fn cumulant(&self, cumulant: &Cumulant, status: &mut DemonStatus) -> Option<f64> {
        if *status != DemonStatus::Learning {
            return None;
        }
        super::cumulant_or_fault(
            cumulant,
            &self.signals_tp1,
            self.gamma_tp1,
            status,
            self.tick,
        )
    }

    /// Marks diverged every learning demon `i` of `status` one of whose `numbers(i)` (its
    /// prediction, δ, …, after the tick) is not finite.
    #[inline(always)]
    pub fn check_all_finite<const N: usize>(
        &self,
        status: &mut [DemonStatus],
        numbers: impl Fn(usize) -> [f64; N],
    ) {
        for (i, status) in status.iter_mut().enumerate() {
            super::check_finite(status, self.tick, numbers(i));
        }
    }
}

/// A block of up to [`WIDTH`](Self::WIDTH) demons of a group, as the group's accessors see it:
/// column `c` of the group is demon `c % WIDTH` of block `c / WIDTH`.
pub(super) trait DemonBlock {
    /// Demons per block at most.
    const WIDTH: usize;

    fn status(&self) -> &[DemonStatus];
    fn status_mut(&mut self) -> &mut [DemonStatus];
    /// Demon `i`'s prediction while it learns.
    fn prediction(&self, i: usize) -> f64;
    /// Demon `i`'s stored weight `U_{j,i}` of feature `j` and its lazy coefficient `D_i`, so
    /// that `w_{i,j} = U_{j,i} + ê_j D_i`.
    fn stored_weight(&self, j: usize, i: usize) -> f32;
    fn lazy_coefficient(&self, i: usize) -> f64;
}

/// Implements [`DemonBlock`] for a block type with fields `status`, `d` (the lazy coefficients
/// `D_i`), `$rows` (row `j` at `self.row(j)` starting with its `U_{j,·}`) and `$predictions`.
macro_rules! demon_block {
    ($block:ty, width: $width:expr, rows: $rows:ident, predictions: $predictions:ident) => {
        impl super::group::DemonBlock for $block {
            const WIDTH: usize = $width;

            fn status(&self) -> &[DemonStatus] {
                &self.status
            }
            fn status_mut(&mut self) -> &mut [DemonStatus] {
                &mut self.status
            }
            fn prediction(&self, i: usize) -> f64 {
                self.$predictions[i]
            }
            fn stored_weight(&self, j: usize, i: usize) -> f32 {
                self.$rows[self.row(j)][i]
            }
            fn lazy_coefficient(&self, i: usize) -> f64 {
                self.d[i]
            }
        }
    };
}
pub(super) use demon_block;

/// A group's demons, in blocks of [`DemonBlock::WIDTH`]: column `c` of the group is demon
/// `c % WIDTH` of block `c / WIDTH`. A GTD(λ) or GQ(λ) group lays its demons out at its first
/// tick; until then a column has no block, and its demon learns, predicts 0 and has zero weights.
#[derive(Clone, Debug)]
pub(super) struct Columns<B> {
    pub blocks: Vec<B>,
}

impl<B: DemonBlock> Columns<B> {
    pub fn new() -> Self {
        Self { blocks: Vec::new() }
    }

    /// The block of `column` and the demon's place in it, once laid out.
    fn locate(&self, column: usize) -> Option<(&B, usize)> {
        let block = self.blocks.get(column / B::WIDTH)?;
        Some((block, column % B::WIDTH))
    }

    /// The prediction of `column` (NaN once it diverged).
    pub fn prediction(&self, column: usize) -> f64 {
        match self.locate(column) {
            None => 0.0,
            Some((b, i)) => match b.status()[i] {
                DemonStatus::Learning => b.prediction(i),
                DemonStatus::Diverged { .. } => f64::NAN,
            },
        }
    }

    /// The status of `column`.
    pub fn status(&self, column: usize) -> &DemonStatus {
        static LEARNING: DemonStatus = DemonStatus::Learning;
        match self.locate(column) {
            None => &LEARNING,
            Some((b, i)) => &b.status()[i],
        }
    }

    /// Marks a learning `column` diverged from outside (see
    /// [`FastHorde::freeze`](super::FastHorde::freeze)).
    pub fn freeze(&mut self, column: usize, tick: u64, fault: Fault) {
        let Some(block) = self.blocks.get_mut(column / B::WIDTH) else {
            return;
        };
        let status = &mut block.status_mut()[column % B::WIDTH];
        if *status == DemonStatus::Learning {
            *status = DemonStatus::Diverged { tick, fault };
        }
    }

    /// Marks every learning demon diverged with `fault` at `tick`.
    pub fn fault_all(&mut self, tick: u64, fault: &Fault) {
        for b in &mut self.blocks {
            super::fault_all(b.status_mut(), tick, fault);
        }
    }

    /// The weights of `column` over a trace `ê`, made explicit (O(n)).
    pub fn weights(&self, column: usize, e_hat: &[f64]) -> Vec<f64> {
        match self.locate(column) {
            None => vec![0.0; e_hat.len()],
            Some((b, i)) => {
                let d = b.lazy_coefficient(i);
                (0..e_hat.len())
                    .map(|j| f64::from(b.stored_weight(j, i)) + e_hat[j] * d)
                    .collect()
            }
        }
    }
}

/// `stored ← stored + ê_j · coefficient` on row `j` (making a lazily stored vector explicit
/// there), adding `ê_j · value` to `dot` when given.
#[inline(always)]
pub(super) fn fold_part(
    stored: &mut [f32],
    e_hat_j: f64,
    coefficient: &[f64],
    dot: Option<&mut [f64]>,
) {
    match dot {
        Some(dot) => {
            for ((s, &c), acc) in stored.iter_mut().zip(coefficient).zip(dot.iter_mut()) {
                let value = (f64::from(*s) + e_hat_j * c) as f32;
                *s = value;
                *acc += e_hat_j * f64::from(value);
            }
        }
        None => {
            for (s, &c) in stored.iter_mut().zip(coefficient) {
                *s = (f64::from(*s) + e_hat_j * c) as f32;
            }
        }
    }
}

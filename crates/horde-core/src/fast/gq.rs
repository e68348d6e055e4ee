//! The GQ(λ) groups of the fast Horde: the lazy scheme of [`super`] on state-action features.
//!
//! GQ(λ)'s trace takes the new features *after* the decay, `e_t = x(S_t, A_t) + ρ_t γ_t λ e_{t−1}`,
//! and `ρ_t` and `A_t` are only known at tick `t`, so here the trace is advanced at the start of
//! each tick (on the rows of `x_a = x(S_t, A_t)`), and `wᵀx_a`, `hᵀx_a` are computed in that same
//! pass. With `x̄' = Σ_a π(a|S_{t+1}) x(S_{t+1}, a)` a tick is, per block of demons:
//! ```text
//! A  rows of x_a:  ê_j += Δ_j (U −= Δ D, H −= Δ G, r += Δ h_j); wᵀx_a, hᵀx_a
//! B  rows of x̄':   wᵀx̄'
//!    scalars:      δ = Z' + γ' wᵀx̄' − wᵀx_a;  D += αδc;  G += α_h δc;  r += α_h δ c q − k (êᵀx_a)
//! C  rows of x_a:  H −= k x_a          (k = α_h hᵀx_a)
//! D  rows of x̄':   U −= κ x̄'           (κ = α γ'(1−λ) c r), and the new wᵀx̄' (the prediction)
//! ```

use super::group::{self, Columns, LazyTrace, Schedule, TickContext, fold_part};
use super::td::C_MIN;
use crate::{
    Cumulant, DemonStatus, Signals, SparseVec, StateActionLayout, Step, StepSize, TargetPolicy,
    Termination,
};

/// Demons per block at most.
pub const GQ_BLOCK: usize = 32;

/// What a GQ(λ) demon brings to its group.
#[derive(Clone, Debug)]
pub(super) struct GqDemon {
    pub cumulant: Cumulant,
    pub alpha: StepSize,
    pub alpha_h: StepSize,
}

/// The trace-sharing key of a GQ(λ) group.
#[derive(Clone, Debug, PartialEq)]
pub(super) struct GqKey {
    pub termination: Termination,
    pub lambda: f64,
    pub policy: TargetPolicy,
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Advance {
    Normal,
    Fold,
    Reset,
}

struct Shared<'a> {
    x_a: &'a SparseVec,
    x_bar_tp1: &'a SparseVec,
    /// `ê` before this tick's advance (read by the fold).
    e_hat_old: &'a [f64],
    advance: Advance,
    /// The scale of the running `êᵀh` before `x_a` joins (`c_new` after a fold, 0 on a reset).
    rescale: f64,
    support: &'a [u32],
    /// Per active feature of `x_a`: the compensation `Δ_j` (0 after a fold) and the increment of
    /// `ê_j` in the new frame.
    compensation: &'a [f64],
    increment: &'a [f64],
    /// Per active feature of `x_a`: `ê_j` before and after the advance.
    e_old_a: &'a [f64],
    e_new_a: &'a [f64],
    /// Per active feature of `x̄'`: `ê_j` after the advance.
    e_new_bar: &'a [f64],
    /// `c_t` (after the advance), `q = ‖ê‖²`, `êᵀx_a`.
    c: f64,
    q: f64,
    ex_a: f64,
    lambda: f64,
    norm_x_a: f64,
    /// The signals at `t+1`, `γ_{t+1}`, the tick and the kernel.
    now: TickContext<'a>,
}

#[derive(Clone, Debug)]
pub(super) struct GqBlock {
    width: usize,
    /// Row `j`: the block's `U` then `H`, `width` numbers each.
    rows: Vec<f32>,
    demons: Vec<GqDemon>,
    status: Vec<DemonStatus>,
    d: Vec<f64>,
    g: Vec<f64>,
    /// `êᵀh`.
    r: Vec<f64>,
    /// The latest `wᵀx̄'`.
    prediction: Vec<f64>,
    delta: Vec<f64>,
}

impl GqBlock {
    fn new(n: usize, width: usize) -> Self {
        Self {
            width,
            rows: vec![0.0; n * 2 * width],
            demons: Vec::with_capacity(width),
            status: Vec::with_capacity(width),
            d: vec![0.0; width],
            g: vec![0.0; width],
            r: vec![0.0; width],
            prediction: vec![0.0; width],
            delta: vec![0.0; width],
        }
    }

    fn row(&self, j: usize) -> std::ops::Range<usize> {
        j * 2 * self.width..(j + 1) * 2 * self.width
    }

    super::block_kernels!();

    #[inline(always)]
    fn tick_kernel(&mut self, s: &Shared<'_>) {
        let w = self.width;
        // Fold: make w and h explicit on the support, resynchronising êᵀh exactly.
        if s.advance != Advance::Normal {
            let mut r = [0.0f64; GQ_BLOCK];
            for &j in s.support {
                let j = j as usize;
                let e_hat_j = s.e_hat_old[j];
                let range = self.row(j);
                let (u, h) = self.rows[range].split_at_mut(w);
                fold_part(u, e_hat_j, &self.d, None);
                fold_part(h, e_hat_j, &self.g, Some(&mut r[..]));
            }
            self.d.fill(0.0);
            self.g.fill(0.0);
            self.r.copy_from_slice(&r[..w]);
        }
        self.r.iter_mut().for_each(|r| *r *= s.rescale);
        // A: x_a joins the trace; wᵀx_a and hᵀx_a.
        let mut v_a = [0.0f64; GQ_BLOCK];
        let mut hx = [0.0f64; GQ_BLOCK];
        for (k, (j, x_j)) in s.x_a.iter().enumerate() {
            let (comp, inc) = (s.compensation[k], s.increment[k]);
            let (e_old, e_new) = (s.e_old_a[k], s.e_new_a[k]);
            let range = self.row(j);
            let (u, h) = self.rows[range].split_at_mut(w);
            for ((u, &d), acc) in u.iter_mut().zip(&self.d).zip(v_a.iter_mut()) {
                let new = (f64::from(*u) - comp * d) as f32;
                *u = new;
                *acc += x_j * (f64::from(new) + e_new * d);
            }
            for (((h, &g), r), acc) in h
                .iter_mut()
                .zip(&self.g)
                .zip(self.r.iter_mut())
                .zip(hx.iter_mut())
            {
                *r += inc * (f64::from(*h) + e_old * g);
                let new = (f64::from(*h) - comp * g) as f32;
                *h = new;
                *acc += x_j * (f64::from(new) + e_new * g);
            }
        }
        // B: wᵀx̄'.
        let mut v_bar = [0.0f64; GQ_BLOCK];
        for (k, (j, x_j)) in s.x_bar_tp1.iter().enumerate() {
            let range = self.row(j);
            let e_hat_j = s.e_new_bar[k];
            for ((acc, &u), &d) in v_bar.iter_mut().zip(&self.rows[range][..w]).zip(&self.d) {
                *acc += x_j * (f64::from(u) + e_hat_j * d);
            }
        }
        // The scalars.
        let mut kappa_w = [0.0f64; GQ_BLOCK];
        let mut kappa_h = [0.0f64; GQ_BLOCK];
        for i in 0..self.demons.len() {
            let demon = &self.demons[i];
            let Some(z_tp1) = s.now.cumulant(&demon.cumulant, &mut self.status[i]) else {
                continue;
            };
            let at = |step: StepSize| step.for_norm(s.norm_x_a);
            let (alpha, alpha_h) = (at(demon.alpha), at(demon.alpha_h));
            let delta = z_tp1 + s.now.gamma_tp1 * v_bar[i] - v_a[i];
            self.delta[i] = delta;
            let e_dot_h = s.c * self.r[i];
            self.d[i] += alpha * delta * s.c;
            kappa_w[i] = alpha * s.now.gamma_tp1 * (1.0 - s.lambda) * e_dot_h;
            let a_h = alpha_h * delta * s.c;
            self.g[i] += a_h;
            kappa_h[i] = alpha_h * hx[i];
            self.r[i] += a_h * s.q - kappa_h[i] * s.ex_a;
            super::check_finite(&mut self.status[i], s.now.tick, [self.d[i], self.g[i]]);
        }
        // C: h ← h − α_h (hᵀx_a) x_a on the rows of x_a.
        for (j, x_j) in s.x_a.iter() {
            let range = self.row(j);
            for (h, &k) in self.rows[range][w..].iter_mut().zip(&kappa_h) {
                *h = (f64::from(*h) - k * x_j) as f32;
            }
        }
        // D: w ← w − α γ'(1−λ)(eᵀh) x̄' on the rows of x̄', and the new wᵀx̄'.
        let mut prediction = [0.0f64; GQ_BLOCK];
        for (k, (j, x_j)) in s.x_bar_tp1.iter().enumerate() {
            let range = self.row(j);
            let e_hat_j = s.e_new_bar[k];
            for (((u, &d), &kw), acc) in self.rows[range][..w]
                .iter_mut()
                .zip(&self.d)
                .zip(&kappa_w)
                .zip(prediction.iter_mut())
            {
                let new = (f64::from(*u) - kw * x_j) as f32;
                *u = new;
                *acc += x_j * (f64::from(new) + e_hat_j * d);
            }
        }
        self.prediction.copy_from_slice(&prediction[..w]);
        s.now.check_all_finite(&mut self.status, |i| {
            [self.prediction[i], self.delta[i], self.r[i]]
        });
    }
}

group::demon_block!(GqBlock, width: GQ_BLOCK, rows: rows, predictions: prediction);

/// GQ(λ) demons sharing one state-action trace: same termination, λ and target policy.
#[derive(Clone, Debug)]
pub(super) struct GqGroup {
    pub key: GqKey,
    layout: StateActionLayout,
    pub columns: Columns<GqBlock>,
    pending: Vec<GqDemon>,
    pub trace: LazyTrace,
    /// `q = ‖ê‖²`.
    q: f64,
    started: bool,
    /// Set when the termination failed: every demon of the group is frozen.
    faulted: bool,
}

impl GqGroup {
    pub fn new(layout: StateActionLayout, key: GqKey) -> Self {
        let n = layout.n();
        Self {
            key,
            layout,
            columns: Columns::new(),
            pending: Vec::new(),
            trace: LazyTrace::new(n),
            q: 0.0,
            started: false,
            faulted: false,
        }
    }

    /// Queues a demon (before the first tick); returns its column in the group.
    pub fn push(&mut self, demon: GqDemon) -> usize {
        debug_assert!(!self.started, "demons join a group before its first tick");
        self.pending.push(demon);
        self.pending.len() - 1
    }

    fn lay_out(&mut self) {
        let n = self.layout.n();
        for chunk in std::mem::take(&mut self.pending).chunks(GQ_BLOCK) {
            let mut block = GqBlock::new(n, chunk.len());
            block.demons = chunk.to_vec();
            block.status = vec![DemonStatus::Learning; chunk.len()];
            self.columns.blocks.push(block);
        }
    }

    /// One tick: `rho_t = π(A_t|S_t)/μ(A_t|S_t)`, `x_bar_tp1 = Σ_a π(a|S_{t+1}) x(S_{t+1}, a)`.
    pub fn tick(
        &mut self,
        step: &Step<'_>,
        signals_t: &Signals<'_>,
        signals_tp1: &Signals<'_>,
        rho_t: f64,
        x_bar_tp1: &SparseVec,
        schedule: &Schedule,
    ) {
        if self.faulted {
            return;
        }
        if !self.started {
            self.lay_out();
            self.started = true;
        }
        let x_a = self.layout.x_sa(step.x_t, step.a_t);
        let gamma_t = self.key.termination.gamma(signals_t);
        let gamma_tp1 = self.key.termination.gamma(signals_tp1);
        if let Some(fault) = super::gamma_fault(gamma_t).or(super::gamma_fault(gamma_tp1)) {
            self.columns.fault_all(schedule.tick, &fault);
            self.faulted = true;
            return;
        }
        let c_new = self.trace.c * rho_t * gamma_t * self.key.lambda;
        let fold_due = self.trace.count_tick();
        let advance = if c_new == 0.0 {
            Advance::Reset
        } else if !(C_MIN..=1.0 / C_MIN).contains(&c_new) || fold_due {
            Advance::Fold
        } else {
            Advance::Normal
        };
        let rescale = match advance {
            Advance::Normal => 1.0,
            Advance::Fold => c_new,
            Advance::Reset => 0.0,
        };
        let c = if advance == Advance::Normal {
            c_new
        } else {
            1.0
        };
        // ê after the advance, on the rows of x_a and of x̄' (ê itself changes after the blocks).
        let nnz = x_a.nnz();
        let (mut compensation, mut increment) = (Vec::with_capacity(nnz), Vec::with_capacity(nnz));
        let (mut e_old_a, mut e_new_a) = (Vec::with_capacity(nnz), Vec::with_capacity(nnz));
        for (j, x_j) in x_a.iter() {
            let old = self.trace.e_hat[j];
            let inc = if advance == Advance::Normal {
                x_j / c
            } else {
                x_j
            };
            compensation.push(if advance == Advance::Normal { inc } else { 0.0 });
            increment.push(inc);
            e_old_a.push(if advance == Advance::Normal { old } else { 0.0 });
            e_new_a.push(old * rescale + inc);
        }
        let e_new = |j: usize| match x_a.indices().binary_search(&(j as u32)) {
            Ok(k) => e_new_a[k],
            Err(_) => self.trace.e_hat[j] * rescale,
        };
        let e_new_bar: Vec<f64> = x_bar_tp1
            .indices()
            .iter()
            .map(|&j| e_new(j as usize))
            .collect();
        // q = ‖ê‖² and êᵀx_a after the advance.
        let q = match advance {
            Advance::Normal => {
                self.q
                    + e_old_a
                        .iter()
                        .zip(&e_new_a)
                        .map(|(o, n)| n * n - o * o)
                        .sum::<f64>()
            }
            Advance::Fold => {
                self.trace
                    .support
                    .iter()
                    .map(|&j| e_new(j as usize).powi(2))
                    .sum::<f64>()
                    + x_a
                        .indices()
                        .iter()
                        .zip(&e_new_a)
                        .filter(|&(&j, _)| !self.trace.in_support(j as usize))
                        .map(|(_, e)| e * e)
                        .sum::<f64>()
            }
            Advance::Reset => e_new_a.iter().map(|e| e * e).sum(),
        };
        let ex_a: f64 = x_a.values().iter().zip(&e_new_a).map(|(x, e)| x * e).sum();
        let shared = Shared {
            x_a: &x_a,
            x_bar_tp1,
            e_hat_old: &self.trace.e_hat,
            advance,
            rescale,
            support: &self.trace.support,
            compensation: &compensation,
            increment: &increment,
            e_old_a: &e_old_a,
            e_new_a: &e_new_a,
            e_new_bar: &e_new_bar,
            c,
            q,
            ex_a,
            lambda: self.key.lambda,
            norm_x_a: x_a.l1_norm(),
            now: schedule.context(signals_tp1, gamma_tp1),
        };
        schedule.for_each(&mut self.columns.blocks, |b| b.tick(&shared));
        if advance != Advance::Normal {
            // ê ← 0 on a reset (the support empties), ê ← c_new ê after a fold.
            self.trace.fold(rescale);
        }
        self.trace.set(&x_a, &e_new_a);
        self.trace.c = c;
        self.q = q;
    }

    pub fn negate_weights(&mut self) {
        for b in &mut self.columns.blocks {
            let w = b.width;
            for row in b.rows.chunks_mut(2 * w) {
                row[..w].iter_mut().for_each(|u| *u = -*u);
            }
            b.d.iter_mut().for_each(|d| *d = -*d);
            b.prediction.iter_mut().for_each(|v| *v = -*v);
        }
    }
}

//! The GTD(λ) groups of the fast Horde, with optional RUPEE_vec or RUPEE_scalar (see the module
//! doc of [`super`] for the derivation). RUPEE_scalar keeps `ĥ` lazily as RUPEE_vec does, and
//! its average of the scalar `ĥᵀ(δe) = δ c (ĥᵀê)` from the running product `êᵀĥ`: no `d̃`.

use super::group::{self, Columns, LazyTrace, Schedule, TickContext, fold_part};
use super::td::C_MIN;
use crate::{Cumulant, DemonStatus, Signals, SparseVec, Step, StepSize, TargetPolicy, Termination};

/// Demons per block at most. Blocks are as wide as their group needs, up to this.
pub const GTD_BLOCK: usize = 32;

/// RUPEE's scale `σ` of `d̄ = σ d̃` is folded back into `d̃` before it falls below this, so
/// that `d̃` (stored in `f32`) cannot overflow.
const SIGMA_MIN: f64 = 1e-6;

/// What a GTD(λ) demon brings to its group.
#[derive(Clone, Debug)]
pub(super) struct GtdDemon {
    pub cumulant: Cumulant,
    pub alpha: StepSize,
    pub alpha_h: StepSize,
    /// RUPEE_vec's `α_ĥ`, when monitored.
    pub alpha_hat: Option<StepSize>,
}

/// The trace-sharing key of a GTD(λ) group.
#[derive(Clone, Debug, PartialEq)]
pub(super) struct GtdKey {
    pub termination: Termination,
    pub lambda: f64,
    pub policy: TargetPolicy,
    /// RUPEE's `β₀` (its EMA weight is shared by the group), when monitored.
    pub beta_0: Option<f64>,
    /// RUPEE_scalar rather than RUPEE_vec.
    pub scalar: bool,
}

/// How the trace moves to `e_{t+1}` this tick.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Advance {
    /// `c ← c γλ`, `ê_j += x_j / c` on the active features.
    Normal,
    /// Renormalise (`ê ← c ê`, `c ← 1`) first.
    Fold,
    /// The trace restarts (`γλ = 0` or `ρ = 0`).
    Reset,
}

struct Shared<'a> {
    x_t: &'a SparseVec,
    x_tp1: &'a SparseVec,
    e_hat: &'a [f64],
    /// `c_t` (after multiplying by `ρ_t`).
    c: f64,
    q: f64,
    /// `êᵀx_t`.
    ex_t: f64,
    lambda: f64,
    norm_x_t: f64,
    advance: Advance,
    /// The factor the running `ê`-dot products are scaled by before `x_{t+1}` joins.
    rescale: f64,
    support: &'a [u32],
    /// Per active feature of `x_{t+1}`: the compensation `Δ_j` (0 after a fold), the increment
    /// of `ê_j` in the new frame, and the new `ê_j`.
    compensation: &'a [f64],
    increment: &'a [f64],
    e_hat_new: &'a [f64],
    /// RUPEE: `β_t` and the new scale `σ_t` of `d̄ = σ d̃`; whether `d̃` restarts (β = 1), and
    /// the rows it may be non-zero on.
    beta: f64,
    sigma_new: f64,
    restart_average: bool,
    touched: &'a [u32],
    /// The signals at `t+1`, `γ_{t+1}`, the tick and the kernel.
    now: TickContext<'a>,
}

/// Up to [`GTD_BLOCK`] demons of a group. Row `j` of `rows` holds, for feature `j`, the block's
/// `U` (weights), `H` (secondary weights) and, with RUPEE, `Ĥ` and `P` (the lazy `ĥ` and `d̃`),
/// each `width` numbers, contiguous.
#[derive(Clone, Debug)]
pub(super) struct GtdBlock {
    width: usize,
    /// Number of vectors per row: 2 without RUPEE, 4 with.
    parts: usize,
    rows: Vec<f32>,
    demons: Vec<GtdDemon>,
    status: Vec<DemonStatus>,
    /// Lazy coefficients of `w`, `h`, `ĥ`, `d̃` along `ê`.
    d: Vec<f64>,
    g: Vec<f64>,
    g_hat: Vec<f64>,
    f: Vec<f64>,
    /// `wᵀx_t`, `hᵀx_t`, `ĥᵀx_t`, `d̃ᵀx_t`.
    v: Vec<f64>,
    hx: Vec<f64>,
    h_hat_x: Vec<f64>,
    dx: Vec<f64>,
    /// `êᵀh`, `êᵀĥ`, `êᵀd̃`, `ĥᵀd̃`.
    r: Vec<f64>,
    rh: Vec<f64>,
    ed: Vec<f64>,
    kt: Vec<f64>,
    delta: Vec<f64>,
    rupee: Vec<f64>,
    /// RUPEE_scalar's average of `ĥᵀ(δe)`.
    scalar_average: Vec<f64>,
}

impl GtdBlock {
    /// A block of `parts` vectors per row: 2 (no RUPEE), 3 (RUPEE_scalar: `Ĥ`) or 4
    /// (RUPEE_vec: `Ĥ` and `P`).
    fn new(n: usize, width: usize, parts: usize) -> Self {
        let zeros = || vec![0.0; width];
        Self {
            width,
            parts,
            rows: vec![0.0; n * parts * width],
            demons: Vec::with_capacity(width),
            status: Vec::with_capacity(width),
            d: zeros(),
            g: zeros(),
            g_hat: zeros(),
            f: zeros(),
            v: zeros(),
            hx: zeros(),
            h_hat_x: zeros(),
            dx: zeros(),
            r: zeros(),
            rh: zeros(),
            ed: zeros(),
            kt: zeros(),
            delta: zeros(),
            rupee: zeros(),
            scalar_average: zeros(),
        }
    }

    fn row(&self, j: usize) -> std::ops::Range<usize> {
        let stride = self.parts * self.width;
        j * stride..(j + 1) * stride
    }

    super::block_kernels!();

    #[inline(always)]
    fn tick_kernel(&mut self, s: &Shared<'_>) {
        let w = self.width;
        // RUPEE_vec keeps `Ĥ` and `P`; RUPEE_scalar only `Ĥ`.
        let rupee = self.parts == 4;
        let h_hat_kept = self.parts >= 3;
        // Pass 1: w_tᵀx_{t+1}.
        let mut v_tp1 = [0.0f64; GTD_BLOCK];
        for (j, x_j) in s.x_tp1.iter() {
            let range = self.row(j);
            let u = &self.rows[range][..w];
            let e_hat_j = s.e_hat[j];
            for ((acc, &u), &d) in v_tp1.iter_mut().zip(u).zip(&self.d) {
                *acc += x_j * (f64::from(u) + e_hat_j * d);
            }
        }
        if rupee && s.restart_average {
            for &j in s.touched {
                let range = self.row(j as usize);
                self.rows[range][3 * w..4 * w].fill(0.0);
            }
            for x in [&mut self.f, &mut self.ed, &mut self.kt, &mut self.dx] {
                x.fill(0.0);
            }
        }
        // The scalars of each demon: δ, the lazy coefficients, the running dot products.
        let mut kappa_w = [0.0f64; GTD_BLOCK];
        let mut kappa_h = [0.0f64; GTD_BLOCK];
        let mut kappa_h_hat = [0.0f64; GTD_BLOCK];
        for i in 0..self.demons.len() {
            let demon = &self.demons[i];
            let Some(z_tp1) = s.now.cumulant(&demon.cumulant, &mut self.status[i]) else {
                continue;
            };
            let at = |step: StepSize| step.for_norm(s.norm_x_t);
            let (alpha, alpha_h) = (at(demon.alpha), at(demon.alpha_h));
            let delta = z_tp1 + s.now.gamma_tp1 * v_tp1[i] - self.v[i];
            self.delta[i] = delta;
            let e_dot_h = s.c * self.r[i];
            // w ← w + α(δe − γ'(1−λ)(eᵀh)x'): the δe part lazily, the x' part on its rows.
            self.d[i] += alpha * delta * s.c;
            kappa_w[i] = alpha * s.now.gamma_tp1 * (1.0 - s.lambda) * e_dot_h;
            // h ← h + α_h(δe − (hᵀx)x).
            let a_h = alpha_h * delta * s.c;
            self.g[i] += a_h;
            kappa_h[i] = alpha_h * self.hx[i];
            self.r[i] += a_h * s.q - kappa_h[i] * s.ex_t;
            if let Some(alpha_hat) = demon.alpha_hat {
                // ĥ ← ĥ + α_ĥ(δe − (ĥᵀx)x);  d̄ ← (1−β)d̄ + βδe, with d̄ = σ d̃.
                let alpha_hat = at(alpha_hat);
                let a = alpha_hat * delta * s.c;
                let k = alpha_hat * self.h_hat_x[i];
                if rupee {
                    let b = s.beta * delta * s.c / s.sigma_new;
                    self.kt[i] += b * self.rh[i] + a * self.ed[i] + a * b * s.q
                        - k * self.dx[i]
                        - k * b * s.ex_t;
                    self.rh[i] += a * s.q - k * s.ex_t;
                    self.ed[i] += b * s.q;
                    self.f[i] += b;
                    self.rupee[i] = (s.sigma_new * self.kt[i]).abs().sqrt();
                } else {
                    // ĥ_{t+1}ᵀ e_t = c (ĥ_{t+1}ᵀ ê), then its unbiased EMA with δ.
                    self.rh[i] += a * s.q - k * s.ex_t;
                    let sample = delta * s.c * self.rh[i];
                    let avg = &mut self.scalar_average[i];
                    *avg = (1.0 - s.beta) * *avg + s.beta * sample;
                    self.rupee[i] = avg.abs().sqrt();
                }
                self.g_hat[i] += a;
                kappa_h_hat[i] = k;
            }
            // Checked before a fold can spread a non-finite coefficient into the rows.
            let coefficients = [
                self.d[i],
                self.g[i],
                self.g_hat[i],
                self.f[i],
                self.kt[i],
                self.scalar_average[i],
            ];
            super::check_finite(&mut self.status[i], s.now.tick, coefficients);
        }
        // Pass 3: the sparse part of the h (and ĥ) updates, on the rows of x_t.
        for (j, x_j) in s.x_t.iter() {
            let range = self.row(j);
            let row = &mut self.rows[range];
            for (h, &k) in row[w..2 * w].iter_mut().zip(&kappa_h) {
                *h = (f64::from(*h) - k * x_j) as f32;
            }
            if h_hat_kept {
                for (h, &k) in row[2 * w..3 * w].iter_mut().zip(&kappa_h_hat) {
                    *h = (f64::from(*h) - k * x_j) as f32;
                }
            }
        }
        // Fold: make every stored vector explicit on the trace's support, and resynchronise the
        // running dot products with ê exactly.
        if s.advance != Advance::Normal {
            let mut r = [0.0f64; GTD_BLOCK];
            let mut rh = [0.0f64; GTD_BLOCK];
            let mut ed = [0.0f64; GTD_BLOCK];
            for &j in s.support {
                let j = j as usize;
                let e_hat_j = s.e_hat[j];
                let range = self.row(j);
                let row = &mut self.rows[range];
                let (u, rest) = row.split_at_mut(w);
                fold_part(u, e_hat_j, &self.d, None);
                let (h, rest) = rest.split_at_mut(w);
                fold_part(h, e_hat_j, &self.g, Some(&mut r[..]));
                if h_hat_kept {
                    let (h_hat, p) = rest.split_at_mut(w);
                    fold_part(h_hat, e_hat_j, &self.g_hat, Some(&mut rh[..]));
                    if rupee {
                        fold_part(p, e_hat_j, &self.f, Some(&mut ed[..]));
                    }
                }
            }
            for c in [&mut self.d, &mut self.g, &mut self.g_hat, &mut self.f] {
                c.fill(0.0);
            }
            self.r.copy_from_slice(&r[..w]);
            self.rh.copy_from_slice(&rh[..w]);
            self.ed.copy_from_slice(&ed[..w]);
        }
        for x in [&mut self.r, &mut self.rh, &mut self.ed] {
            x.iter_mut().for_each(|v| *v *= s.rescale);
        }
        // Pass 2: the sparse part of the w update, x_{t+1} joins the trace, and the dot
        // products with x_{t+1} for the next tick, exactly.
        let mut v = [0.0f64; GTD_BLOCK];
        let mut hx = [0.0f64; GTD_BLOCK];
        let mut h_hat_x = [0.0f64; GTD_BLOCK];
        let mut dx = [0.0f64; GTD_BLOCK];
        for (k, (j, x_j)) in s.x_tp1.iter().enumerate() {
            let (comp, e_new) = (s.compensation[k], s.e_hat_new[k]);
            let join = Join {
                compensation: comp,
                increment: s.increment[k],
                e_old: if s.advance == Advance::Normal {
                    s.e_hat[j]
                } else {
                    0.0
                },
                e_new,
                x_j,
            };
            let range = self.row(j);
            let row = &mut self.rows[range];
            let (u, rest) = row.split_at_mut(w);
            for (((u, acc), &d), &kw) in u.iter_mut().zip(&mut v).zip(&self.d).zip(&kappa_w) {
                let new = (f64::from(*u) - kw * x_j - comp * d) as f32;
                *u = new;
                *acc += x_j * (f64::from(new) + e_new * d);
            }
            let (h, rest) = rest.split_at_mut(w);
            join_part(h, &self.g, join, &mut self.r, &mut hx);
            if h_hat_kept {
                let (h_hat, p) = rest.split_at_mut(w);
                join_part(h_hat, &self.g_hat, join, &mut self.rh, &mut h_hat_x[..]);
                if rupee {
                    join_part(p, &self.f, join, &mut self.ed, &mut dx);
                }
            }
        }
        self.v.copy_from_slice(&v[..w]);
        self.hx.copy_from_slice(&hx[..w]);
        self.h_hat_x.copy_from_slice(&h_hat_x[..w]);
        self.dx.copy_from_slice(&dx[..w]);
        s.now
            .check_all_finite(&mut self.status, |i| [self.v[i], self.delta[i], self.r[i]]);
    }
}

/// What row `j` of every lazily stored vector needs when feature `j` of `x_{t+1}` joins the
/// trace: the compensation `Δ_j` (0 after a fold), the increment of `ê_j` in the new frame, `ê_j`
/// before (in the old frame; 0 after a fold) and after, and `x_j`.
#[derive(Clone, Copy, Debug)]
struct Join {
    compensation: f64,
    increment: f64,
    e_old: f64,
    e_new: f64,
    x_j: f64,
}

/// Feature `j` joins the trace for one lazily stored vector `y = S + ê G`: the running dot
/// product `êᵀy` grows by `increment · y_j`, `S_j` is compensated by `−Δ_j G`, and `x_jᵀy` is
/// accumulated for the next tick.
#[inline(always)]
fn join_part(
    stored: &mut [f32],
    coefficient: &[f64],
    join: Join,
    e_dot: &mut [f64],
    x_dot: &mut [f64],
) {
    for (((s, &c), ed), xd) in stored
        .iter_mut()
        .zip(coefficient)
        .zip(e_dot.iter_mut())
        .zip(x_dot.iter_mut())
    {
        let y_j = f64::from(*s) + join.e_old * c;
        *ed += join.increment * y_j;
        let new = (f64::from(*s) - join.compensation * c) as f32;
        *s = new;
        *xd += join.x_j * (f64::from(new) + join.e_new * c);
    }
}

group::demon_block!(GtdBlock, width: GTD_BLOCK, rows: rows, predictions: v);

/// GTD(λ) demons sharing one trace: same termination, λ, target policy (so the same ρ) and,
/// with RUPEE, the same `β₀`.
#[derive(Clone, Debug)]
pub(super) struct GtdGroup {
    pub key: GtdKey,
    pub columns: Columns<GtdBlock>,
    pending: Vec<GtdDemon>,
    pub trace: LazyTrace,
    /// `q = ‖ê‖²`.
    q: f64,
    /// Rows that ever held a non-zero (for the renormalisation of `d̃`).
    touched: Vec<u32>,
    was_touched: Vec<bool>,
    started: bool,
    /// RUPEE's shared EMA weight `τ` and the scale `σ` of `d̄ = σ d̃`.
    tau: f64,
    sigma: f64,
    /// Set when the termination failed: every demon of the group is frozen.
    faulted: bool,
    /// A [`restart_at`](Self::restart_at) left the running products other than `wᵀx` to the
    /// next tick.
    restarted: bool,
}

impl GtdGroup {
    pub fn new(n: usize, key: GtdKey) -> Self {
        Self {
            key,
            columns: Columns::new(),
            pending: Vec::new(),
            trace: LazyTrace::new(n),
            q: 0.0,
            touched: Vec::new(),
            was_touched: vec![false; n],
            started: false,
            tau: 0.0,
            sigma: 1.0,
            faulted: false,
            restarted: false,
        }
    }

    /// Queues a demon (before the first tick); returns its column in the group.
    pub fn push(&mut self, demon: GtdDemon) -> usize {
        debug_assert!(!self.started, "demons join a group before its first tick");
        self.pending.push(demon);
        self.pending.len() - 1
    }

    /// Lays the queued demons out in blocks (before the first tick).
    fn lay_out(&mut self) {
        let n = self.trace.n();
        let parts = match (self.key.beta_0, self.key.scalar) {
            (None, _) => 2,
            (Some(_), true) => 3,
            (Some(_), false) => 4,
        };
        for chunk in std::mem::take(&mut self.pending).chunks(GTD_BLOCK) {
            let mut block = GtdBlock::new(n, chunk.len(), parts);
            block.demons = chunk.to_vec();
            block.status = vec![DemonStatus::Learning; chunk.len()];
            self.columns.blocks.push(block);
        }
    }

    /// `ê_j ← values[k]` for the `k`-th active feature `j` of `x`, whose rows are then touched.
    fn set_trace(&mut self, x: &SparseVec, values: &[f64]) {
        self.trace.set(x, values);
        for &j in x.indices() {
            if !self.was_touched[j as usize] {
                self.was_touched[j as usize] = true;
                self.touched.push(j);
            }
        }
    }

    pub fn tick(
        &mut self,
        step: &Step<'_>,
        signals_tp1: &Signals<'_>,
        rho_t: f64,
        schedule: &Schedule,
    ) {
        if self.faulted {
            return;
        }
        if !self.started {
            self.lay_out();
            // ẽ_0 = x_0 (the trace before ρ_0), all weights zero.
            self.set_trace(step.x_t, step.x_t.values());
            self.q = step.x_t.values().iter().map(|x| x * x).sum();
            self.started = true;
        }
        if self.restarted {
            self.finish_restart(step.x_t, schedule);
        }
        let c = self.trace.c * rho_t;
        let ex_t: f64 = step
            .x_t
            .iter()
            .map(|(j, x_j)| self.trace.e_hat[j] * x_j)
            .sum();
        let gamma_tp1 = self.key.termination.gamma(signals_tp1);
        if let Some(fault) = super::gamma_fault(gamma_tp1) {
            self.columns.fault_all(schedule.tick, &fault);
            self.faulted = true;
            return;
        }
        let (beta, sigma_new, restart_average) = match self.key.beta_0 {
            Some(beta_0) => {
                self.tau = (1.0 - beta_0) * self.tau + beta_0;
                let beta = beta_0 / self.tau;
                // β = 1 (the first average, or β₀ = 1) takes the sample whole: d̄ = δe, so
                // d̃ restarts from zero with σ = 1. RUPEE_scalar has no d̃ (σ stays 1).
                if self.key.scalar {
                    (beta, 1.0, false)
                } else if beta >= 1.0 {
                    (beta, 1.0, true)
                } else {
                    (beta, (1.0 - beta) * self.sigma, false)
                }
            }
            None => (0.0, 1.0, false),
        };
        let c_new = c * gamma_tp1 * self.key.lambda;
        let fold_due = self.trace.count_tick();
        let advance = if c_new == 0.0 {
            Advance::Reset
        } else if !(C_MIN..=1.0 / C_MIN).contains(&c_new) || fold_due || sigma_new < SIGMA_MIN {
            Advance::Fold
        } else {
            Advance::Normal
        };
        let nnz = step.x_tp1.nnz();
        let (mut compensation, mut increment, mut e_hat_new) = (
            Vec::with_capacity(nnz),
            Vec::with_capacity(nnz),
            Vec::with_capacity(nnz),
        );
        for (j, x_j) in step.x_tp1.iter() {
            match advance {
                Advance::Normal => {
                    let delta = x_j / c_new;
                    compensation.push(delta);
                    increment.push(delta);
                    e_hat_new.push(self.trace.e_hat[j] + delta);
                }
                Advance::Fold => {
                    compensation.push(0.0);
                    increment.push(x_j);
                    e_hat_new.push(self.trace.e_hat[j] * c_new + x_j);
                }
                Advance::Reset => {
                    compensation.push(0.0);
                    increment.push(x_j);
                    e_hat_new.push(x_j);
                }
            }
        }
        let rescale = match advance {
            Advance::Normal => 1.0,
            Advance::Fold => c_new,
            Advance::Reset => 0.0,
        };
        let shared = Shared {
            x_t: step.x_t,
            x_tp1: step.x_tp1,
            e_hat: &self.trace.e_hat,
            c,
            q: self.q,
            ex_t,
            lambda: self.key.lambda,
            norm_x_t: step.x_t.l1_norm(),
            advance,
            rescale,
            support: &self.trace.support,
            compensation: &compensation,
            increment: &increment,
            e_hat_new: &e_hat_new,
            beta,
            sigma_new,
            restart_average,
            touched: &self.touched,
            now: schedule.context(signals_tp1, gamma_tp1),
        };
        schedule.for_each(&mut self.columns.blocks, |b| b.tick(&shared));
        self.sigma = sigma_new;
        match advance {
            Advance::Normal => {
                self.trace.c = c_new;
                for (k, &j) in step.x_tp1.indices().iter().enumerate() {
                    let old = self.trace.e_hat[j as usize];
                    self.q += e_hat_new[k] * e_hat_new[k] - old * old;
                }
            }
            Advance::Fold => self.trace.fold(c_new),
            Advance::Reset => self.trace.reset(),
        }
        self.set_trace(step.x_tp1, &e_hat_new);
        if advance != Advance::Normal {
            self.q = self
                .trace
                .support
                .iter()
                .map(|&j| self.trace.e_hat[j as usize].powi(2))
                .sum();
            if self.sigma < SIGMA_MIN {
                self.renormalise_sigma();
            }
        }
    }

    /// Learning skips to the state with features `x`, which need not follow the last one (a
    /// gap in the stream in which nothing is learned): every lazily stored vector is made
    /// explicit, the trace restarts at `ẽ = x` with `c = 1` (as at the first tick, so the next
    /// tick's trace is `e = ρ x`), and the predictions become `wᵀx`. No weight, secondary
    /// weight or RUPEE average changes. The other running products at `x` are computed by the
    /// next tick (a gap is usually many restarts in a row, and only the last one's are used).
    pub fn restart_at(&mut self, x: &SparseVec, schedule: &Schedule) {
        if self.faulted {
            return;
        }
        if !self.started {
            self.lay_out();
            self.started = true;
        }
        let (support, e_hat) = (&self.trace.support, &self.trace.e_hat);
        let restart = |b: &mut GtdBlock| {
            let w = b.width;
            let rupee = b.parts == 4;
            // After the first restart of a gap nothing is lazy any more.
            let lazy = [&b.d, &b.g, &b.g_hat, &b.f]
                .iter()
                .any(|c| c.iter().any(|&v| v != 0.0));
            if lazy {
                for &j in support {
                    let e_hat_j = e_hat[j as usize];
                    let range = b.row(j as usize);
                    let row = &mut b.rows[range];
                    let (u, rest) = row.split_at_mut(w);
                    fold_part(u, e_hat_j, &b.d, None);
                    let (h, rest) = rest.split_at_mut(w);
                    fold_part(h, e_hat_j, &b.g, None);
                    if rupee {
                        let (h_hat, p) = rest.split_at_mut(w);
                        fold_part(h_hat, e_hat_j, &b.g_hat, None);
                        fold_part(p, e_hat_j, &b.f, None);
                    }
                }
                for c in [&mut b.d, &mut b.g, &mut b.g_hat, &mut b.f] {
                    c.fill(0.0);
                }
            }
            let mut v = [0.0f64; GTD_BLOCK];
            for (j, x_j) in x.iter() {
                let range = b.row(j);
                for (acc, &u) in v.iter_mut().zip(&b.rows[range][..w]) {
                    *acc += x_j * f64::from(u);
                }
            }
            b.v.copy_from_slice(&v[..w]);
        };
        schedule.for_each(&mut self.columns.blocks, restart);
        self.trace.reset();
        self.set_trace(x, x.values());
        self.q = x.values().iter().map(|x| x * x).sum();
        self.restarted = true;
        if self.sigma < SIGMA_MIN {
            self.renormalise_sigma();
        }
    }

    /// After a restart at `x` (the next tick's `x_t`): the running products `hᵀx`, `ĥᵀx`,
    /// `d̃ᵀx` and, with `ẽ = x`, `êᵀh`, `êᵀĥ`, `êᵀd̃`.
    fn finish_restart(&mut self, x: &SparseVec, schedule: &Schedule) {
        let finish = |b: &mut GtdBlock| {
            let w = b.width;
            let rupee = b.parts == 4;
            let mut hx = [0.0f64; GTD_BLOCK];
            let mut h_hat_x = [0.0f64; GTD_BLOCK];
            let mut dx = [0.0f64; GTD_BLOCK];
            for (j, x_j) in x.iter() {
                let range = b.row(j);
                let row = &b.rows[range];
                for (acc, &h) in hx.iter_mut().zip(&row[w..2 * w]) {
                    *acc += x_j * f64::from(h);
                }
                if rupee {
                    for (acc, &h) in h_hat_x.iter_mut().zip(&row[2 * w..3 * w]) {
                        *acc += x_j * f64::from(h);
                    }
                    for (acc, &p) in dx.iter_mut().zip(&row[3 * w..4 * w]) {
                        *acc += x_j * f64::from(p);
                    }
                }
            }
            b.hx.copy_from_slice(&hx[..w]);
            b.h_hat_x.copy_from_slice(&h_hat_x[..w]);
            b.dx.copy_from_slice(&dx[..w]);
            b.r.copy_from_slice(&hx[..w]);
            b.rh.copy_from_slice(&h_hat_x[..w]);
            b.ed.copy_from_slice(&dx[..w]);
        };
        schedule.for_each(&mut self.columns.blocks, finish);
        self.restarted = false;
    }

    /// `d̃ ← σ d̃`, `σ ← 1` (only after a fold, when the lazy `F` is zero).
    fn renormalise_sigma(&mut self) {
        let sigma = self.sigma;
        for b in &mut self.columns.blocks {
            let w = b.width;
            for &j in &self.touched {
                let range = b.row(j as usize);
                for p in &mut b.rows[range][3 * w..4 * w] {
                    *p = (f64::from(*p) * sigma) as f32;
                }
            }
            for x in [&mut b.kt, &mut b.ed, &mut b.dx] {
                x.iter_mut().for_each(|v| *v *= sigma);
            }
        }
        self.sigma = 1.0;
    }

    pub fn rupee(&self, column: usize) -> Option<f64> {
        self.key.beta_0?;
        if !self.started {
            return Some(0.0);
        }
        Some(self.columns.blocks[column / GTD_BLOCK].rupee[column % GTD_BLOCK])
    }

    pub fn negate_weights(&mut self) {
        for b in &mut self.columns.blocks {
            let w = b.width;
            let stride = b.parts * w;
            for row in b.rows.chunks_mut(stride) {
                row[..w].iter_mut().for_each(|u| *u = -*u);
            }
            b.d.iter_mut().for_each(|d| *d = -*d);
            b.v.iter_mut().for_each(|v| *v = -*v);
        }
    }

    pub fn state_bytes(&self) -> usize {
        let n = self.trace.n();
        n * 10
            + self
                .columns
                .blocks
                .iter()
                .map(|b| b.rows.len() * 4 + b.width * 8 * 15)
                .sum::<usize>()
    }
}

//! The fast Horde: TD(λ), GTD(λ) (with RUPEE_vec) and GQ(λ) demons grouped by what they can
//! share, with weights stored feature-major in `f32`, and exact accumulating traces whose cost
//! per tick is proportional to the number of *active* features, not to `n`. GQ(λ)'s variant of
//! the scheme is described in its own file (`gq.rs`).
//!
//! # Sharing one trace
//!
//! On-policy TD(λ) demons that see the same features and have the same termination `γ(·)` and
//! trace decay `λ` have the same eligibility trace `e` — only their cumulants (and step sizes)
//! differ. A [`FastHorde`] therefore keeps one trace per *group* and, per demon `i`, only its
//! weights `w_i`. A tick is then a handful of long loops over the demons of a group.
//!
//! # Lazy weights (the derivation)
//!
//! Reference TD(λ), per demon `i`, with `e_t = γ_t λ e_{t−1} + x_t`:
//! ```text
//! δ_i = Z_i' + γ' w_iᵀx_{t+1} − w_iᵀx_t,      w_i ← w_i + α_i δ_i e_t.
//! ```
//! Every weight whose trace is non-zero changes every tick, so a literal update costs O(n). Write
//! the trace as a scale times a vector, `e_t = c_t ê` (`c` a scalar), and every weight as
//! ```text
//! w_{i,j} = U_{i,j} + ê_j · D_i                                              (1)
//! ```
//! with `U` stored per weight and `D_i` one scalar per demon. Then:
//!
//! * **Weight update.** `w_i ← w_i + α_i δ_i c ê` is `D_i ← D_i + α_i δ_i c`: O(1) per demon.
//! * **Trace decay.** `e ← γλ e` is `c ← γλ c`: O(1) for the whole group.
//! * **Adding `x`.** `e ← e + x` changes `ê_j` by `Δ_j = x_j / c` for the active `j` only. To keep
//!   (1) true for every demon we compensate, `U_{i,j} ← U_{i,j} − Δ_j D_i`, which costs one
//!   multiply-add per active feature per demon.
//! * **Predictions.** `w_iᵀx = Σ_{j active} x_j (U_{i,j} + ê_j D_i)`: active features only.
//!
//! So a tick touches only the rows `j` of the active features: it reads them to predict
//! `w_iᵀx_{t+1}`, and updates the same rows when `x_{t+1}` joins the trace. Within a block of
//! demons both passes run back to back, so the second pass finds the rows in cache; it also
//! recomputes `w_iᵀx_{t+1}` with the new weights *exactly*, for the next tick's `δ`, so nothing
//! is carried forward that could drift.
//!
//! **Renormalisation ("fold").** `c` shrinks geometrically, and `ê = e/c` grows, so (1) would
//! end up as a difference of large numbers. Whenever `c` falls below [`C_MIN`] (and at least
//! every [`MAX_TICKS_BETWEEN_FOLDS`] ticks), every weight in the support of the trace is made
//! explicit, `U_{i,j} ← U_{i,j} + ê_j D_i`, then `D_i ← 0`, `ê ← c ê`, `c ← 1`. This is an exact
//! resynchronisation of (1); it costs O(support × demons) but happens at most once every
//! `log C_MIN / log γλ` ticks, so it adds a bounded fraction to the per-tick cost.
//!
//! **State-dependent γ and resets.** The decay at each tick is `γ_t λ` with `γ_t` the group's
//! termination at the new observation. `γ_t λ = 0` (an event termination, or γ = 0 demons) is a
//! fold followed by `ê ← 0` over the old support: the trace restarts from `x_t` exactly, with no
//! division by zero.
//!
//! # GTD(λ), and RUPEE_vec, the same way
//!
//! GTD(λ) demons that share features, termination, λ *and target policy* also share their
//! importance ratio `ρ_t`, hence their trace `e_t = ρ_t (γ_t λ e_{t−1} + x_t)`. Each demon has
//! `w`, `h` and, with RUPEE_vec, `ĥ` and `d̄`; each is stored lazily as in (1), `y = S + ê·Y`:
//! ```text
//! δ   = Z' + γ' wᵀx' − wᵀx
//! w  ← w + α δ e − α γ'(1−λ)(eᵀh) x'     D ← D + αδc;    S_w −= αγ'(1−λ)(eᵀh)·x' on rows of x'
//! h  ← h + α_h δ e − α_h (hᵀx) x         G ← G + α_hδc;  S_h −= α_h(hᵀx)·x on rows of x
//! ĥ  ← ĥ + α_ĥ δ e − α_ĥ (ĥᵀx) x          (the same, with α_ĥ)
//! d̄  ← (1−β) d̄ + β δ e                   d̄ = σ d̃, σ ← (1−β)σ, F ← F + βδc/σ
//! ```
//! The correction needs `eᵀh = c · êᵀh`, a dense dot product — unless it is kept as a running
//! scalar `r = êᵀh` per demon, with the shared `q = ‖ê‖²` and `êᵀx_t`:
//! * `h ← h + a ê` (the lazy part, `a = α_h δ c`) adds `a q` to `r`;
//! * `h_j ← h_j − k x_j` on the rows of `x_t` subtracts `k (êᵀx_t)`;
//! * `ê_j ← ê_j + Δ_j` (a feature joins the trace) adds `Δ_j h_j`, read on the row being
//!   updated anyway;
//! * a decay of `c` leaves `r` alone; a renormalisation `ê ← cê` scales it by `c`.
//!
//! RUPEE_vec's estimate `sqrt(|ĥᵀd̄|)` is kept the same way: with `K̃ = ĥᵀd̃`, `r̂ = êᵀĥ`,
//! `ẽ = êᵀd̃` and the sparse products `ĥᵀx_t`, `d̃ᵀx_t` (carried from the previous tick), the
//! update `ĥ' = ĥ + aê − kx`, `d̃' = d̃ + bê` gives exactly
//! `K̃' = K̃ + b r̂ + a ẽ + a b q − k (d̃ᵀx) − k b (êᵀx)`, and RUPEE = `sqrt(|σ K̃|)`.
//!
//! **ρ, including ρ = 0.** The trace is advanced to `γ_{t+1}λ e_t + x_{t+1}` at the end of tick
//! `t` (when `x_{t+1}` and `γ_{t+1}` are known) and multiplied by `ρ_{t+1}` — only a change of
//! `c` — when the action is known. `ρ = 0` makes `c = 0`: nothing divides by it, the lazy
//! updates of that tick are zero, and the advance is a reset.
//!
//! **Resynchronisation.** Every fold recomputes `r`, `r̂` and `ẽ` exactly from the rows it
//! touches; `wᵀx`, `hᵀx`, `ĥᵀx`, `d̃ᵀx` are recomputed exactly every tick; `σ` is renormalised
//! into `d̃` when it falls below 10⁻⁶. `K̃` alone is only ever updated incrementally (an exact
//! recomputation would be a dense pass); its rounding is that of a sum of a few terms a tick.
//!
//! # Why `f32` for `U` is enough
//!
//! `U` holds the bulk of the state (`n × demons` numbers: 2.2 GB for 90 000 nexting demons in
//! `f32`, 4.4 GB in `f64`) and the bandwidth of a tick is the bytes of the active rows, so `f32`
//! halves both. All arithmetic is done in `f64`; `U` is rounded to `f32` only when a row is
//! written — on every tick its feature is active (the passes that add it to the trace and apply
//! the sparse corrections) and at folds — with a relative error of about
//! `2⁻²⁴ ≈ 6·10⁻⁸` of the stored value. The stored value is `w − ê D`, and between folds `ê`
//! can reach `1/C_MIN` times the number of times the feature joined the trace, so each write
//! rounds a number up to that many times larger than the weight: `C_MIN` trades the cost of
//! folds against that amplification. With `C_MIN = 10⁻²` the measured agreement with the `f64`
//! reference learners is a few `10⁻⁷`–`10⁻⁶` of the prediction's scale on thousands of ticks
//! (`tests/fast_horde.rs` prints it; the tests hold it to `10⁻⁴`), even on streams whose
//! features change every tick (`tests/horde.rs`); with `10⁻³` it was 5–7 times worse. `ê`, `c`
//! and `D` stay in `f64` (they are `n` and `demons` numbers, not `n × demons`).

mod fast_horde;
mod gq;
mod group;
mod gtd;
mod td;

/// Which compiled version of the block kernels a [`FastHorde`] runs. They are the same code
/// compiled for different vector instruction sets; with no fused multiply-adds written out the
/// compiler may not contract `a * b + c`, so all of them give the same results, bit for bit
/// (`tests/fast_horde.rs` checks it).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Kernel {
    /// The widest the CPU supports.
    #[default]
    Auto,
    /// Baseline x86-64 (SSE2) or whatever the target has.
    Generic,
    /// AVX2.
    Avx2,
    /// AVX-512F.
    Avx512,
}

impl Kernel {
    /// True when this CPU can run the kernel.
    pub fn available(self) -> bool {
        match self {
            Kernel::Auto | Kernel::Generic => true,
            #[cfg(target_arch = "x86_64")]
            Kernel::Avx2 => std::is_x86_feature_detected!("avx2"),
            #[cfg(target_arch = "x86_64")]
            Kernel::Avx512 => std::is_x86_feature_detected!("avx512f"),
            #[cfg(not(target_arch = "x86_64"))]
            _ => false,
        }
    }

    /// The concrete kernel to run: `Auto` becomes the widest available one, and a kernel the CPU
    /// cannot run becomes `Generic`.
    pub(crate) fn resolve(self) -> Kernel {
        match self {
            Kernel::Auto if Kernel::Avx512.available() => Kernel::Avx512,
            Kernel::Auto if Kernel::Avx2.available() => Kernel::Avx2,
            Kernel::Auto => Kernel::Generic,
            k if k.available() => k,
            _ => Kernel::Generic,
        }
    }
}

/// Runs `$kernel` (a method of `$block` taking `$shared`) compiled for the resolved kernel.
macro_rules! dispatch {
    ($block:expr, $shared:expr) => {
        match $shared.now.kernel {
            #[cfg(target_arch = "x86_64")]
            $crate::fast::Kernel::Avx512 => {
                // SAFETY: `Kernel::resolve` picks AVX-512 only when the CPU supports it.
                unsafe { $block.tick_avx512($shared) }
            }
            #[cfg(target_arch = "x86_64")]
            $crate::fast::Kernel::Avx2 => {
                // SAFETY: `Kernel::resolve` picks AVX2 only when the CPU supports it.
                unsafe { $block.tick_avx2($shared) }
            }
            _ => $block.tick_kernel($shared),
        }
    };
}
pub(crate) use dispatch;

/// Defines a block's `tick` (dispatching on [`Kernel`]) and its AVX2 and AVX-512 compilations of
/// `tick_kernel`, which must be `#[inline(always)]` so that each copy is compiled for its
/// instruction set.
macro_rules! block_kernels {
    () => {
        fn tick(&mut self, s: &Shared<'_>) {
            super::dispatch!(self, s)
        }

        #[cfg(target_arch = "x86_64")]
        #[target_feature(enable = "avx512f")]
        fn tick_avx512(&mut self, s: &Shared<'_>) {
            self.tick_kernel(s);
        }

        #[cfg(target_arch = "x86_64")]
        #[target_feature(enable = "avx2")]
        fn tick_avx2(&mut self, s: &Shared<'_>) {
            self.tick_kernel(s);
        }
    };
}
pub(crate) use block_kernels;

/// The fault of a group whose termination gave `gamma` (outside [0, 1] or not a number), as
/// the reference `DemonSet` reports it.
pub(crate) fn gamma_fault(gamma: f64) -> Option<crate::Fault> {
    use crate::Fault;
    if (0.0..=1.0).contains(&gamma) {
        None
    } else if gamma.is_finite() {
        Some(Fault::GammaOutOfRange(gamma))
    } else {
        Some(Fault::NonFiniteSignal {
            what: "termination γ",
            value: gamma,
        })
    }
}

/// A learning demon's cumulant `Z_{t+1}`, or `None` after marking the demon diverged when the
/// cumulant is not a finite number (a NaN reading must not reach its weights).
pub(crate) fn cumulant_or_fault(
    cumulant: &crate::Cumulant,
    signals_tp1: &crate::Signals<'_>,
    gamma_tp1: f64,
    status: &mut crate::DemonStatus,
    tick: u64,
) -> Option<f64> {
    let z_tp1 = cumulant.value(signals_tp1, gamma_tp1);
    if z_tp1.is_finite() {
        Some(z_tp1)
    } else {
        *status = crate::DemonStatus::Diverged {
            tick,
            fault: crate::Fault::NonFiniteSignal {
                what: "cumulant",
                value: z_tp1,
            },
        };
        None
    }
}

/// Marks a learning demon diverged at `tick` when one of `numbers` (its lazy coefficients,
/// prediction, δ, …) is not finite: its weights are then no longer numbers.
#[inline(always)]
pub(crate) fn check_finite<const N: usize>(
    status: &mut crate::DemonStatus,
    tick: u64,
    numbers: [f64; N],
) {
    use crate::{DemonStatus, Fault};
    if *status == DemonStatus::Learning && !numbers.iter().all(|v| v.is_finite()) {
        *status = DemonStatus::Diverged {
            tick,
            fault: Fault::NonFiniteWeights,
        };
    }
}

/// Marks every learning demon of `status` as diverged with `fault` at `tick`.
pub(crate) fn fault_all(status: &mut [crate::DemonStatus], tick: u64, fault: &crate::Fault) {
    use crate::DemonStatus;
    for s in status.iter_mut().filter(|s| **s == DemonStatus::Learning) {
        *s = DemonStatus::Diverged {
            tick,
            fault: fault.clone(),
        };
    }
}

pub use fast_horde::FastHorde;
pub use gq::GQ_BLOCK;
pub use gtd::GTD_BLOCK;
pub use td::{BLOCK, C_MIN, MAX_TICKS_BETWEEN_FOLDS};

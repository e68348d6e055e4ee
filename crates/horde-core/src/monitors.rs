//! Online monitors of learning progress and of surprise (thesis §8.2, §9.1): RUPEE and UDE.
//!
//! Every moving average here is the *unbiased* exponential moving average of thesis §8.2:
//! ```text
//! τ ← (1 − β₀) τ + β₀        (τ₀ = 0)
//! β = β₀ / τ
//! m ← (1 − β) m + β · sample
//! ```
//! The first sample has `β = 1` and is taken whole; early on the average is a sample mean, later
//! an ordinary exponential average with rate `β₀`. There is no bias towards the zero start.
//!
//! - **RUPEE_vec** (thesis eq. 8.1): `RMSPBE(w_t) ≈ sqrt(|ĥ_tᵀ d̄|)`, with `ĥ` learned by the LMS
//!   rule of GTD(λ)'s secondary weights, `ĥ ← ĥ + α_ĥ (δ e − (ĥᵀx) x)`, so that
//!   `ĥ ≈ E_μ[x xᵀ]⁻¹ E_μ[δ e]`, and `d̄ = EMA(δ e) ≈ E_μ[δ e]`. Since
//!   `MSPBE(w) = E_μ[δe]ᵀ E_μ[xxᵀ]⁻¹ E_μ[δe]` (thesis eq. 2.18), the product estimates the MSPBE.
//! - **RUPEE_scalar** (thesis eq. 8.2): the same `ĥ`, but an EMA of the scalar `ĥᵀ(δ e)`.
//! - **UDE**, unexpected demon error (thesis eq. 9.1): `|EMA_β(δ) / (sqrt(var δ) + ε)|`, with the
//!   variance a long-run sample estimate over every δ seen so far.
//!
//! RUPEE needs the learner's own `δ_t`, trace `e_t` (after the update of step t) and `x_t`; it
//! does not change the learner. Its cost is O(n) per step (dense trace), UDE's O(1).

use super::{HordeError, SparseVec, StepSize};

/// Checks that an averaging constant `β₀` lies in (0, 1].
fn check_beta_0(beta_0: f64) -> Result<f64, HordeError> {
    if beta_0 > 0.0 && beta_0 <= 1.0 {
        Ok(beta_0)
    } else {
        Err(HordeError::InvalidParameter {
            name: "beta_0",
            value: beta_0,
            allowed: "it must lie in (0, 1]",
        })
    }
}

/// Checks that a RUPEE step size `α_ĥ` has a finite base value > 0.
fn check_alpha_hat(alpha_hat: StepSize) -> Result<StepSize, HordeError> {
    let base = base_value(alpha_hat);
    if base.is_finite() && base > 0.0 {
        Ok(alpha_hat)
    } else {
        Err(HordeError::InvalidParameter {
            name: "alpha_hat",
            value: base,
            allowed: "it must be finite and > 0",
        })
    }
}

/// The base value of a step size: `α` for a constant one, `α₀` for `α₀ / ‖x‖₁`.
fn base_value(step: StepSize) -> f64 {
    match step {
        StepSize::Constant(a) | StepSize::PerActiveFeature(a) => a,
    }
}

/// Which RUPEE estimate monitors a GTD(λ) demon: RUPEE_vec (thesis eq. 8.1, [`RupeeVec`]) or
/// RUPEE_scalar (eq. 8.2, [`RupeeScalar`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RupeeKind {
    Vec,
    Scalar,
}

/// The unbiased exponential moving average of thesis §8.2, on scalars.
#[derive(Clone, Debug, PartialEq)]
pub struct UnbiasedEma {
    beta_0: f64,
    tau: f64,
    mean: f64,
}

impl UnbiasedEma {
    /// An empty average with rate `beta_0 ∈ (0, 1]`; its value is 0 until the first sample.
    pub fn new(beta_0: f64) -> Result<Self, HordeError> {
        Ok(Self {
            beta_0: check_beta_0(beta_0)?,
            tau: 0.0,
            mean: 0.0,
        })
    }

    /// Takes one sample and returns the new average.
    #[inline]
    pub fn update(&mut self, sample: f64) -> f64 {
        let beta = self.next_beta();
        self.mean = (1.0 - beta) * self.mean + beta * sample;
        self.mean
    }

    /// Advances `τ ← (1 − β₀)τ + β₀` and returns the step `β = β₀/τ` of this sample.
    #[inline]
    fn next_beta(&mut self) -> f64 {
        self.tau = (1.0 - self.beta_0) * self.tau + self.beta_0;
        self.beta_0 / self.tau
    }

    /// The current average (0 before any sample).
    #[inline]
    pub fn value(&self) -> f64 {
        self.mean
    }

    /// The averaging constant `β₀`.
    pub fn beta_0(&self) -> f64 {
        self.beta_0
    }
}

/// The LMS estimate `ĥ ≈ E_μ[xxᵀ]⁻¹ E_μ[δe]` shared by both RUPEE monitors:
/// `ĥ ← ĥ + α_ĥ (δ e − (ĥᵀx) x)`.
#[derive(Clone, Debug, PartialEq)]
struct LmsH {
    alpha_hat: StepSize,
    h_hat: Vec<f64>,
}

impl LmsH {
    fn new(n: usize, alpha_hat: StepSize) -> Result<Self, HordeError> {
        Ok(Self {
            alpha_hat: check_alpha_hat(alpha_hat)?,
            h_hat: vec![0.0; n],
        })
    }

    /// One LMS step on `δ e` with input `x_t`.
    fn update(&mut self, delta: f64, e: &[f64], x_t: &SparseVec) {
        let alpha_hat = self.alpha_hat.at(x_t);
        let h_hat_dot_x = x_t.dot(&self.h_hat);
        self.h_hat
            .iter_mut()
            .zip(e)
            .for_each(|(h, e_i)| *h += alpha_hat * delta * e_i);
        x_t.add_scaled_to(-alpha_hat * h_hat_dot_x, &mut self.h_hat);
    }
}

fn check_lengths(n: usize, e: &[f64], x_t: &SparseVec) {
    assert_eq!(
        e.len(),
        n,
        "RUPEE: the trace has length {}, not {n}",
        e.len()
    );
    assert_eq!(x_t.len(), n, "RUPEE: x_t has length {}, not {n}", x_t.len());
}

/// RUPEE_vec (thesis eq. 8.1): `sqrt(|ĥᵀ d̄|)` with `d̄` the unbiased EMA of the vector `δ e`.
///
/// Storage 2n, O(n) per step. The thesis's robot settings (§8.4.2) are `α_ĥ = 5α` and
/// `β₀ = (1 − λ) α₀ / 30`, with `α = α₀/‖x‖₁` the demon's step size; see
/// [`RupeeVec::with_robot_settings`]. On the Markov chain (§8.3) `α_ĥ` and `β₀` were swept.
#[derive(Clone, Debug, PartialEq)]
pub struct RupeeVec {
    lms: LmsH,
    /// The shared `τ` of the unbiased EMA (one `τ` for every component of `d̄`).
    ema_weight: UnbiasedEma,
    /// `d̄ = EMA(δ e)`.
    delta_e_bar: Vec<f64>,
    value: f64,
}

impl RupeeVec {
    /// RUPEE_vec over `n` features with LMS step size `alpha_hat` and averaging constant
    /// `beta_0 ∈ (0, 1]`.
    pub fn new(n: usize, alpha_hat: StepSize, beta_0: f64) -> Result<Self, HordeError> {
        Ok(Self {
            lms: LmsH::new(n, alpha_hat)?,
            ema_weight: UnbiasedEma::new(beta_0)?,
            delta_e_bar: vec![0.0; n],
            value: 0.0,
        })
    }

    /// The robot settings of thesis §8.4.2 for a demon with step size `alpha` (e.g.
    /// `PerActiveFeature(0.1)` for `α = 0.1/‖x‖₁`) and trace decay `lambda`:
    /// `α_ĥ = 5α` (same kind of step size) and `β₀ = (1 − λ) α₀ / 30`, `α₀` the base value of
    /// `alpha`. Fails for `λ = 1` (β₀ = 0).
    pub fn with_robot_settings(n: usize, alpha: StepSize, lambda: f64) -> Result<Self, HordeError> {
        Self::new(
            n,
            alpha.scaled(5.0),
            (1.0 - lambda) * base_value(alpha) / 30.0,
        )
    }

    /// Learns from the learner's `delta` (δ_t), trace `e` (e_t, after the learner's update) and
    /// features `x_t`, and returns the new estimate of the RMSPBE.
    ///
    /// # Panics
    /// If `e` or `x_t` does not have length `n`.
    pub fn update(&mut self, delta: f64, e: &[f64], x_t: &SparseVec) -> f64 {
        check_lengths(self.delta_e_bar.len(), e, x_t);
        self.lms.update(delta, e, x_t);
        let beta = self.ema_weight.next_beta();
        let mut h_hat_dot_bar = 0.0;
        for ((bar, e_i), h) in self.delta_e_bar.iter_mut().zip(e).zip(&self.lms.h_hat) {
            *bar = (1.0 - beta) * *bar + beta * delta * e_i;
            h_hat_dot_bar += h * *bar;
        }
        self.value = h_hat_dot_bar.abs().sqrt();
        self.value
    }

    /// The current estimate `sqrt(|ĥᵀ d̄|)` (0 before any update).
    #[inline]
    pub fn value(&self) -> f64 {
        self.value
    }

    /// The LMS weights `ĥ`.
    pub fn h_hat(&self) -> &[f64] {
        &self.lms.h_hat
    }

    /// The moving average `d̄` of `δ e`.
    pub fn delta_e_bar(&self) -> &[f64] {
        &self.delta_e_bar
    }
}

/// RUPEE_scalar (thesis eq. 8.2): `sqrt(|EMA(ĥᵀ δ e)|)`; storage n + O(1), O(n) per step.
///
/// The thesis's robot settings (§8.4.2) are `α_ĥ = 5α` and `β₀ = (1 − λ) α₀ / 20`; see
/// [`RupeeScalar::with_robot_settings`].
#[derive(Clone, Debug, PartialEq)]
pub struct RupeeScalar {
    lms: LmsH,
    ema: UnbiasedEma,
}

impl RupeeScalar {
    /// RUPEE_scalar over `n` features with LMS step size `alpha_hat` and averaging constant
    /// `beta_0 ∈ (0, 1]`.
    pub fn new(n: usize, alpha_hat: StepSize, beta_0: f64) -> Result<Self, HordeError> {
        Ok(Self {
            lms: LmsH::new(n, alpha_hat)?,
            ema: UnbiasedEma::new(beta_0)?,
        })
    }

    /// The robot settings of thesis §8.4.2: `α_ĥ = 5α`, `β₀ = (1 − λ) α₀ / 20`.
    pub fn with_robot_settings(n: usize, alpha: StepSize, lambda: f64) -> Result<Self, HordeError> {
        Self::new(
            n,
            alpha.scaled(5.0),
            (1.0 - lambda) * base_value(alpha) / 20.0,
        )
    }

    /// Learns from `delta`, trace `e` and `x_t` (as [`RupeeVec::update`]) and returns the new
    /// estimate. The sample `ĥᵀ(δe)` uses `ĥ` after its LMS step, as RUPEE_vec does.
    ///
    /// # Panics
    /// If `e` or `x_t` does not have length `n`.
    pub fn update(&mut self, delta: f64, e: &[f64], x_t: &SparseVec) -> f64 {
        check_lengths(self.lms.h_hat.len(), e, x_t);
        self.lms.update(delta, e, x_t);
        let h_hat_dot_e: f64 = self.lms.h_hat.iter().zip(e).map(|(h, e_i)| h * e_i).sum();
        self.ema.update(delta * h_hat_dot_e);
        self.value()
    }

    /// The current estimate `sqrt(|EMA(ĥᵀδe)|)` (0 before any update).
    #[inline]
    pub fn value(&self) -> f64 {
        self.ema.value().abs().sqrt()
    }

    /// The LMS weights `ĥ`.
    pub fn h_hat(&self) -> &[f64] {
        &self.lms.h_hat
    }
}

/// Unexpected demon error (thesis eq. 9.1): `|EMA_β(δ) / (sqrt(var δ) + ε)|`.
///
/// The numerator is the unbiased EMA of δ with rate `β₀` (the thesis used `β₀ = 10α`, see
/// [`Ude::with_thesis_settings`]); the variance is the long-run sample variance (Welford, with
/// the `n − 1` denominator; 0 until the second sample) of every δ so far. The first samples
/// therefore give large values (`|δ| / ε` on the first): a consumer that triggers on UDE should
/// wait for a warm-up.
#[derive(Clone, Debug, PartialEq)]
pub struct Ude {
    ema: UnbiasedEma,
    epsilon: f64,
    count: u64,
    mean: f64,
    m2: f64,
    value: f64,
}

impl Ude {
    /// UDE with averaging constant `beta_0 ∈ (0, 1]` and `epsilon > 0` (finite).
    pub fn new(beta_0: f64, epsilon: f64) -> Result<Self, HordeError> {
        if !(epsilon.is_finite() && epsilon > 0.0) {
            return Err(HordeError::InvalidParameter {
                name: "epsilon",
                value: epsilon,
                allowed: "it must be finite and > 0",
            });
        }
        Ok(Self {
            ema: UnbiasedEma::new(beta_0)?,
            epsilon,
            count: 0,
            mean: 0.0,
            m2: 0.0,
            value: 0.0,
        })
    }

    /// The thesis's setting (§9.1): `β₀ = 10α` for a demon with constant step size `alpha`.
    pub fn with_thesis_settings(alpha: f64, epsilon: f64) -> Result<Self, HordeError> {
        Self::new(10.0 * alpha, epsilon)
    }

    /// Takes one TD error and returns the new UDE. (A [`DemonSet`](super::DemonSet) feeds an
    /// off-policy demon's UDE its importance-weighted TD error `ρδ`.)
    pub fn update(&mut self, delta: f64) -> f64 {
        let delta_bar = self.ema.update(delta);
        // Welford's long-run mean and sum of squared deviations.
        self.count += 1;
        let diff = delta - self.mean;
        self.mean += diff / self.count as f64;
        self.m2 += diff * (delta - self.mean);
        self.value = (delta_bar / (self.std_dev() + self.epsilon)).abs();
        self.value
    }

    /// The long-run sample standard deviation of δ (0 before two samples).
    pub fn std_dev(&self) -> f64 {
        if self.count < 2 {
            0.0
        } else {
            (self.m2 / (self.count - 1) as f64).sqrt()
        }
    }

    /// The current UDE (0 before any sample).
    #[inline]
    pub fn value(&self) -> f64 {
        self.value
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn assert_send_sync<T: Send + Sync + Clone + std::fmt::Debug>() {}

    #[test]
    fn monitors_are_plain_data() {
        assert_send_sync::<UnbiasedEma>();
        assert_send_sync::<RupeeVec>();
        assert_send_sync::<RupeeScalar>();
        assert_send_sync::<Ude>();
    }

    #[test]
    fn unbiased_ema_takes_the_first_sample_whole_then_averages() {
        let mut ema = UnbiasedEma::new(0.1).unwrap();
        assert_eq!(ema.value(), 0.0);
        assert_eq!(ema.update(5.0), 5.0);
        // Second sample: τ = 0.9·0.1 + 0.1 = 0.19, β = 0.1/0.19.
        let beta = 0.1 / 0.19;
        let expected = (1.0 - beta) * 5.0 + beta * 1.0;
        assert!((ema.update(1.0) - expected).abs() < 1e-12);
        // With β₀ = 1 it is the last sample.
        let mut last = UnbiasedEma::new(1.0).unwrap();
        last.update(3.0);
        assert_eq!(last.update(-2.0), -2.0);
    }

    #[test]
    fn unbiased_ema_of_a_constant_is_that_constant() {
        let mut ema = UnbiasedEma::new(0.001).unwrap();
        for _ in 0..100 {
            assert!((ema.update(2.5) - 2.5).abs() < 1e-12);
        }
    }

    #[test]
    fn unbiased_ema_tends_to_an_ordinary_ema() {
        let beta_0 = 0.2;
        let mut ema = UnbiasedEma::new(beta_0).unwrap();
        for _ in 0..200 {
            ema.update(0.0);
        }
        // τ → 1, so β → β₀.
        let before = ema.update(10.0);
        assert!((before - beta_0 * 10.0).abs() < 1e-9);
    }

    #[test]
    fn invalid_parameters_are_rejected() {
        assert!(UnbiasedEma::new(0.0).is_err());
        assert!(UnbiasedEma::new(1.5).is_err());
        assert!(UnbiasedEma::new(f64::NAN).is_err());
        assert!(RupeeVec::new(3, StepSize::Constant(0.0), 0.1).is_err());
        assert!(RupeeVec::new(3, StepSize::Constant(0.1), 0.0).is_err());
        assert!(RupeeScalar::new(3, StepSize::Constant(f64::INFINITY), 0.1).is_err());
        assert!(Ude::new(0.1, 0.0).is_err());
        assert!(RupeeVec::with_robot_settings(3, StepSize::PerActiveFeature(0.1), 1.0).is_err());
    }

    #[test]
    fn robot_settings_follow_the_thesis() {
        let r = RupeeVec::with_robot_settings(4, StepSize::PerActiveFeature(0.1), 0.9).unwrap();
        assert_eq!(r.lms.alpha_hat, StepSize::PerActiveFeature(0.5));
        assert!((r.ema_weight.beta_0() - 0.1 * 0.1 / 30.0).abs() < 1e-15);
        let s = RupeeScalar::with_robot_settings(4, StepSize::Constant(0.01), 0.0).unwrap();
        assert_eq!(s.lms.alpha_hat, StepSize::Constant(0.05));
        assert!((s.ema.beta_0() - 0.01 / 20.0).abs() < 1e-15);
        let u = Ude::with_thesis_settings(0.01, 1e-3).unwrap();
        assert!((u.ema.beta_0() - 0.1).abs() < 1e-15);
    }

    /// With a fixed stream `δe = c` on one feature that is always on, ĥ → c and d̄ = c, so both
    /// RUPEE monitors tend to `|c|`.
    #[test]
    fn rupee_estimates_a_stationary_projected_error() {
        let x = SparseVec::binary(2, [0]).unwrap();
        let (delta, e) = (-0.3, [1.0, 0.0]);
        let mut vec = RupeeVec::new(2, StepSize::Constant(0.1), 0.05).unwrap();
        let mut scalar = RupeeScalar::new(2, StepSize::Constant(0.1), 0.05).unwrap();
        for _ in 0..2000 {
            vec.update(delta, &e, &x);
            scalar.update(delta, &e, &x);
        }
        assert!((vec.h_hat()[0] - delta).abs() < 1e-9);
        assert!((vec.delta_e_bar()[0] - delta).abs() < 1e-12);
        assert!((vec.value() - 0.3).abs() < 1e-9, "{}", vec.value());
        assert!((scalar.value() - 0.3).abs() < 1e-6, "{}", scalar.value());
    }

    #[test]
    fn rupee_vec_matches_its_definition_step_by_step() {
        let x0 = SparseVec::from_pairs(3, [(0, 1.0), (2, 0.5)]).unwrap();
        let x1 = SparseVec::binary(3, [1]).unwrap();
        let (a, b0) = (0.2, 0.3);
        let mut r = RupeeVec::new(3, StepSize::Constant(a), b0).unwrap();
        let mut h = [0.0; 3];
        let mut bar = [0.0; 3];
        let mut tau = 0.0;
        for (t, (delta, e, x)) in [
            (1.0, [1.0, 0.0, 0.5], &x0),
            (-0.5, [0.9, 1.0, 0.45], &x1),
            (0.25, [0.81, 0.9, 0.405], &x0),
        ]
        .into_iter()
        .enumerate()
        {
            let hx = x.dot(&h);
            for i in 0..3 {
                h[i] += a * (delta * e[i] - hx * x.to_dense()[i]);
            }
            tau = (1.0 - b0) * tau + b0;
            let beta = b0 / tau;
            for i in 0..3 {
                bar[i] = (1.0 - beta) * bar[i] + beta * delta * e[i];
            }
            let expected = h
                .iter()
                .zip(&bar)
                .map(|(h, d)| h * d)
                .sum::<f64>()
                .abs()
                .sqrt();
            let got = r.update(delta, &e, x);
            assert!(
                (got - expected).abs() < 1e-12,
                "step {t}: {got} vs {expected}"
            );
        }
    }

    #[test]
    fn ude_spikes_on_an_unexpected_shift_and_subsides() {
        let mut ude = Ude::new(0.1, 1e-6).unwrap();
        // Zero-mean alternating errors: the EMA stays small against the standard deviation.
        let mut calm = 0.0_f64;
        for t in 0..2000 {
            let delta = if t % 2 == 0 { 1.0 } else { -1.0 };
            let u = ude.update(delta);
            if t > 100 {
                calm = calm.max(u);
            }
        }
        assert!(calm < 0.2, "calm UDE {calm}");
        // A sustained shift of the errors makes the EMA large against the long-run deviation.
        let mut peak = 0.0_f64;
        for _ in 0..30 {
            peak = peak.max(ude.update(3.0));
        }
        assert!(peak > 1.0, "peak UDE {peak}");
        assert!(ude.std_dev() > 1.0);
    }
}

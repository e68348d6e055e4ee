//! The exact MSPBE of a weight vector on a known MDP (thesis §2.6, eq. 2.18 and 2.20; eq. 7.1
//! for `h*`), with state-dependent γ through `P_πΓ` (derivation in the [parent module](super)):
//! ```text
//! MSPBE(w) = (b − Aw)ᵀ C⁻¹ (b − Aw),   C = XᵀBX,
//! A = XᵀB(I − λP_πΓ)⁻¹(I − P_πΓ)X,     b = XᵀB(I − λP_πΓ)⁻¹R_π,
//! h*(w) = C⁻¹(b − Aw).
//! ```

use nalgebra::{DMatrix, DVector};

use super::FiniteMdp;
use crate::HordeError;
use crate::eval::symmetric_pseudo_inverse;
use crate::learners::check_lambda;

/// Eigenvalues of `C` below this fraction of the largest are taken as zero.
const C_PSEUDO_INVERSE_TOLERANCE: f64 = 1e-10;

/// `A`, `b` and `C⁺` of one MDP and one λ, computed once, so that the MSPBE of many weight
/// vectors costs O(n²) each.
#[derive(Clone, Debug)]
pub struct MspbeModel {
    lambda: f64,
    a: DMatrix<f64>,
    b: DVector<f64>,
    c: DMatrix<f64>,
    c_pinv: DMatrix<f64>,
}

impl MspbeModel {
    /// Computes `A`, `b`, `C` and the pseudo-inverse of `C` for trace decay `lambda`.
    ///
    /// Errors: `λ ∉ [0, 1]`, or `I − λP_πΓ` singular (λ = 1 with an episode under π that never
    /// terminates and γ = 1).
    pub fn new(mdp: &FiniteMdp, lambda: f64) -> Result<Self, HordeError> {
        check_lambda(lambda)?;
        let n_states = mdp.n_states();
        let identity = DMatrix::<f64>::identity(n_states, n_states);
        let p_pi_gamma = mdp.p_pi_gamma();
        let x = mdp.features();
        // Xᵀ B, with B = diag(d_μ): column s of Xᵀ scaled by d_μ(s).
        let mut xt_b = x.transpose();
        for (s, mut column) in xt_b.column_iter_mut().enumerate() {
            column *= mdp.d_mu()[s];
        }
        let lu = (&identity - lambda * &p_pi_gamma).lu();
        let singular = || HordeError::InvalidParameter {
            name: "lambda",
            value: lambda,
            allowed: "I − λ P_πΓ must be invertible (π must terminate when λ·γ = 1)",
        };
        let k_one_step = lu
            .solve(&((&identity - &p_pi_gamma) * x))
            .ok_or_else(singular)?;
        let k_r = lu.solve(&mdp.r_pi()).ok_or_else(singular)?;
        let a = &xt_b * k_one_step;
        let b = &xt_b * k_r;
        let c = &xt_b * x;
        let c_pinv = symmetric_pseudo_inverse(&c, C_PSEUDO_INVERSE_TOLERANCE);
        Ok(Self {
            lambda,
            a,
            b,
            c,
            c_pinv,
        })
    }

    /// The trace decay λ of this model.
    pub fn lambda(&self) -> f64 {
        self.lambda
    }

    /// `A = XᵀB(I − λP_πΓ)⁻¹(I − P_πΓ)X`.
    pub fn a(&self) -> &DMatrix<f64> {
        &self.a
    }

    /// `b = XᵀB(I − λP_πΓ)⁻¹R_π`.
    pub fn b(&self) -> &DVector<f64> {
        &self.b
    }

    /// `C = XᵀBX = E_μ[x xᵀ]`.
    pub fn c(&self) -> &DMatrix<f64> {
        &self.c
    }

    /// `C⁺`, the pseudo-inverse of `C` (its inverse where `C` is invertible).
    pub fn c_pinv(&self) -> &DMatrix<f64> {
        &self.c_pinv
    }

    /// `E_μ[δ e] = b − A w`, the expected GTD(λ) / TD(λ) update direction.
    ///
    /// # Panics
    /// If `w` does not have one weight per feature.
    pub fn expected_delta_e(&self, w: &[f64]) -> DVector<f64> {
        assert_eq!(w.len(), self.a.ncols(), "w has the wrong length");
        &self.b - &self.a * DVector::from_column_slice(w)
    }

    /// `MSPBE(w) = (b − Aw)ᵀ C⁺ (b − Aw)` (never negative).
    ///
    /// # Panics
    /// If `w` does not have one weight per feature.
    pub fn mspbe(&self, w: &[f64]) -> f64 {
        let g = self.expected_delta_e(w);
        (g.transpose() * &self.c_pinv * &g)[(0, 0)].max(0.0)
    }

    /// `sqrt(MSPBE(w))`.
    pub fn rmspbe(&self, w: &[f64]) -> f64 {
        self.mspbe(w).sqrt()
    }

    /// `h*(w) = C⁺(b − Aw)` (thesis eq. 7.1), the secondary weights GTD(λ) aims at.
    pub fn h_star(&self, w: &[f64]) -> Vec<f64> {
        (&self.c_pinv * self.expected_delta_e(w))
            .iter()
            .copied()
            .collect()
    }

    /// The TD(λ) fixed point, the solution of `A w = b`, where `A` is invertible.
    pub fn td_fixed_point(&self) -> Option<Vec<f64>> {
        self.a
            .clone()
            .lu()
            .solve(&self.b)
            .map(|w| w.iter().copied().collect())
    }
}

/// `MSPBE(w)` for trace decay `lambda` (builds an [`MspbeModel`]; keep one to evaluate many `w`).
pub fn exact_mspbe(mdp: &FiniteMdp, w: &[f64], lambda: f64) -> Result<f64, HordeError> {
    Ok(MspbeModel::new(mdp, lambda)?.mspbe(w))
}

/// `sqrt(MSPBE(w))`.
pub fn rmspbe(mdp: &FiniteMdp, w: &[f64], lambda: f64) -> Result<f64, HordeError> {
    Ok(MspbeModel::new(mdp, lambda)?.rmspbe(w))
}

/// `h*(w) = C⁻¹(b − Aw)` (thesis eq. 7.1).
pub fn h_star(mdp: &FiniteMdp, w: &[f64], lambda: f64) -> Result<Vec<f64>, HordeError> {
    Ok(MspbeModel::new(mdp, lambda)?.h_star(w))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mdp::{BAIRD_INITIAL_WEIGHTS, baird, chain, chain_with_features};
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    /// On an on-policy tabular chain (X = I) the TD fixed point is the true value function
    /// `(I − P_πΓ)⁻¹R` and its MSPBE is 0, for any λ.
    #[test]
    fn tabular_on_policy_fixed_point_is_the_true_value() {
        for &(p, lambda) in &[(0.5, 0.0), (0.5, 0.9), (0.7, 0.5), (0.3, 1.0)] {
            let mdp = chain_with_features(DMatrix::identity(5, 5), p, p).unwrap();
            let model = MspbeModel::new(&mdp, lambda).unwrap();
            let w = model.td_fixed_point().unwrap();
            let v = mdp.true_values().unwrap();
            for s in 0..5 {
                assert!(
                    (w[s] - v[s]).abs() < 1e-10,
                    "p={p} λ={lambda} s={s}: {w:?} vs {v}"
                );
            }
            assert!(model.mspbe(&w) < 1e-20);
            assert!(model.h_star(&w).iter().all(|h| h.abs() < 1e-10));
            // Away from it the MSPBE is positive.
            assert!(model.mspbe(&[0.0; 5]) > 1e-3);
        }
        // The symmetric walk's values are linear: −2/3, −1/3, 0, 1/3, 2/3.
        let v = chain_with_features(DMatrix::identity(5, 5), 0.5, 0.5)
            .unwrap()
            .true_values()
            .unwrap();
        for (s, want) in [-2.0, -1.0, 0.0, 1.0, 2.0].iter().enumerate() {
            assert!((v[s] - want / 3.0).abs() < 1e-12);
        }
    }

    /// Off-policy and tabular, the fixed point is still `v_π`: the importance ratios make the
    /// expected update π's, whatever d_μ weights it.
    #[test]
    fn tabular_off_policy_fixed_point_is_the_target_value() {
        let mdp = chain_with_features(DMatrix::identity(5, 5), 0.5, 0.25).unwrap();
        let v = mdp.true_values().unwrap();
        for lambda in [0.0, 0.9] {
            let w = MspbeModel::new(&mdp, lambda)
                .unwrap()
                .td_fixed_point()
                .unwrap();
            for s in 0..5 {
                assert!((w[s] - v[s]).abs() < 1e-10);
            }
        }
    }

    /// The closed form `b − Aw` equals the sample average of `δ_t e_t` along a long behaviour
    /// run, with the trace `e_t = ρ_t(γ_t λ e_{t−1} + x_t)` and `γ_t` the previous transition's
    /// `γ_{t+1}`. This checks the derivation with terminals, restarts and off-policy ratios.
    #[test]
    fn expected_update_matches_sampled_delta_e() {
        let mdp = chain(0.6, 0.4).unwrap();
        let lambda = 0.9;
        let model = MspbeModel::new(&mdp, lambda).unwrap();
        let w = [0.3, -0.2, 0.5];
        let n = w.len();
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let mut s = mdp.reset(&mut rng);
        let (mut gamma_t, mut e, mut sum) = (0.0, vec![0.0; n], vec![0.0; n]);
        let (burn_in, steps) = (1_000, 400_000);
        for t in 0..burn_in + steps {
            let sample = mdp.step(s, &mut rng);
            let tr = mdp.transition(s, &sample, gamma_t);
            let delta = tr.z_tp1 + tr.gamma_tp1 * tr.x_tp1.dot(&w) - tr.x_t.dot(&w);
            for (i, e_i) in e.iter_mut().enumerate() {
                *e_i *= gamma_t * lambda;
                *e_i += tr.x_t.to_dense()[i];
                *e_i *= tr.rho_t;
            }
            if t >= burn_in {
                sum.iter_mut()
                    .zip(&e)
                    .for_each(|(acc, e_i)| *acc += delta * e_i);
            }
            gamma_t = sample.gamma_tp1;
            s = sample.next_state;
        }
        let expected = model.expected_delta_e(&w);
        for i in 0..n {
            let sampled = sum[i] / steps as f64;
            assert!(
                (sampled - expected[i]).abs() < 0.01,
                "component {i}: sampled {sampled} vs exact {}",
                expected[i]
            );
        }
    }

    /// Baird: X is 7 × 8 of rank 7, so C is singular and the pseudo-inverse is needed. Every
    /// zero-valued w (w = 0, or along the null space of X) has MSPBE 0; the initial weights do
    /// not.
    #[test]
    fn baird_mspbe_uses_a_pseudo_inverse() {
        let mdp = baird();
        for lambda in [0.0, 0.9] {
            let model = MspbeModel::new(&mdp, lambda).unwrap();
            let eigenvalues = model.c().clone().symmetric_eigenvalues();
            let (min, max) = (eigenvalues.min(), eigenvalues.max());
            assert!(min.abs() < 1e-12 * max, "C is singular: {eigenvalues}");
            assert_eq!(model.mspbe(&[0.0; 8]), 0.0);
            // The null space of X: 2w_i + w_8 = 0 (i ≤ 6) and w_7 + 2w_8 = 0; with w_8 = −2,
            // w_i = 1 and w_7 = 4.
            let null = [1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 4.0, -2.0];
            assert!(model.mspbe(&null) < 1e-20);
            let initial = model.rmspbe(&BAIRD_INITIAL_WEIGHTS);
            assert!(initial.is_finite() && initial > 0.1, "{initial}");
        }
        assert!(exact_mspbe(&mdp, &[0.0; 8], 2.0).is_err());
    }
}

//! LSTD(λ) (Boyan 2002) with Sherman–Morrison updates of `A⁻¹`: a baseline with O(n²) cost per
//! step (thesis §5.6 compares its cost with TD(λ)'s).
//!
//! ```text
//! e ← ρ_t (γ_t λ e + x)
//! A ← A + e (x − γ'x')ᵀ,   b ← b + e Z'
//! A⁻¹ ← A⁻¹ − (A⁻¹ e)(vᵀ A⁻¹) / (1 + vᵀ A⁻¹ e),   v = x − γ'x'
//! w = A⁻¹ b
//! ```
//! with `A₀ = ε I`.

use nalgebra::{DMatrix, DVector};

use super::{CheckedParams, Learner, Transition, scale};

/// LSTD(λ) by Sherman–Morrison.
#[derive(Clone, Debug)]
pub struct Lstd {
    lambda: f64,
    a_inv: DMatrix<f64>,
    b: DVector<f64>,
    e: Vec<f64>,
    w: Vec<f64>,
}

impl Lstd {
    /// LSTD(λ) over `n` features with `A₀ = ε I` (`ε` from the parameters).
    pub fn new(n: usize, params: &CheckedParams) -> Self {
        Self {
            lambda: params.lambda(),
            a_inv: DMatrix::identity(n, n) / params.lstd_epsilon(),
            b: DVector::zeros(n),
            e: vec![0.0; n],
            w: vec![0.0; n],
        }
    }
}

impl Learner for Lstd {
    fn update(&mut self, tr: &Transition<'_>) -> f64 {
        let n = self.w.len();
        let delta = tr.z_tp1 + tr.gamma_tp1 * tr.x_tp1.dot(&self.w) - tr.x_t.dot(&self.w);
        scale(&mut self.e, tr.gamma_t * self.lambda);
        tr.x_t.add_scaled_to(1.0, &mut self.e);
        scale(&mut self.e, tr.rho_t);
        let e = DVector::from_column_slice(&self.e);
        let mut v = vec![0.0; n];
        tr.x_t.add_scaled_to(1.0, &mut v);
        tr.x_tp1.add_scaled_to(-tr.gamma_tp1, &mut v);
        let v = DVector::from_vec(v);
        let a_inv_e = &self.a_inv * &e;
        let v_t_a_inv = v.transpose() * &self.a_inv;
        let denominator = 1.0 + (v_t_a_inv.clone() * &e)[(0, 0)];
        if denominator.abs() > f64::EPSILON {
            self.a_inv -= (&a_inv_e * &v_t_a_inv) / denominator;
        }
        self.b += &e * tr.z_tp1;
        let w = &self.a_inv * &self.b;
        self.w.copy_from_slice(w.as_slice());
        delta
    }

    fn weights(&self) -> &[f64] {
        &self.w
    }
    fn weights_mut(&mut self) -> &mut [f64] {
        &mut self.w
    }
    fn trace(&self) -> Option<&[f64]> {
        Some(&self.e)
    }
    fn name(&self) -> &'static str {
        "LSTD(λ)"
    }
    fn is_off_policy(&self) -> bool {
        true
    }
}

//! The exact MSPBE, `h*` and the similarity measures of thesis Table 7.2, evaluated without
//! allocating, once per step of every run of a sweep.
//!
//! From an [`MspbeModel`] (`A`, `b`, `C`, `C⁺` of one MDP and one λ; thesis eq. 2.18, 7.1):
//! ```text
//! g(w)     = b − A w                      (E_μ[δ e], the expected update)
//! MSPBE(w) = g(w)ᵀ C⁺ g(w)
//! h*(w)    = C⁺ g(w)
//! ```
//! and, for secondary weights `a`, `b` with `x = Xa`, `y = Xb` and `B = diag(d_μ)` (so that
//! `xᵀBy = aᵀCb`):
//! ```text
//! cosine-similarity(a, b)   = aᵀCb / √(aᵀCa · bᵀCb)      (0 when a or b is 0)
//! weighted-difference(a, b) = √((a − b)ᵀ C (a − b))
//! total-difference(a, b)    = weighted-difference(a, b) / exp(cosine-similarity(a, b))   (7.3)
//! ```

use horde_core::mdp::MspbeModel;

/// `A`, `b`, `C` and `C⁺` of one [`MspbeModel`], row-major, with a scratch vector.
#[derive(Clone, Debug)]
pub(crate) struct Objective {
    n: usize,
    a: Vec<f64>,
    b: Vec<f64>,
    c: Vec<f64>,
    c_pinv: Vec<f64>,
    g: Vec<f64>,
}

fn row_major(m: &nalgebra::DMatrix<f64>) -> Vec<f64> {
    m.transpose().as_slice().to_vec()
}

/// `m v` for a row-major `n × n` matrix `m`, into `out`.
fn mat_vec(m: &[f64], v: &[f64], out: &mut [f64]) {
    let n = v.len();
    for (i, o) in out.iter_mut().enumerate() {
        *o = m[i * n..(i + 1) * n]
            .iter()
            .zip(v)
            .map(|(m, v)| m * v)
            .sum();
    }
}

/// `uᵀ m v` for a row-major `n × n` matrix `m`.
fn bilinear(m: &[f64], u: &[f64], v: &[f64]) -> f64 {
    let n = v.len();
    u.iter()
        .enumerate()
        .map(|(i, u_i)| {
            u_i * m[i * n..(i + 1) * n]
                .iter()
                .zip(v)
                .map(|(m, v)| m * v)
                .sum::<f64>()
        })
        .sum()
}

impl Objective {
    pub(crate) fn new(model: &MspbeModel) -> Self {
        let n = model.b().len();
        Self {
            n,
            a: row_major(model.a()),
            b: model.b().iter().copied().collect(),
            c: row_major(model.c()),
            c_pinv: row_major(model.c_pinv()),
            g: vec![0.0; n],
        }
    }

    /// `g = b − A w` into the scratch vector.
    fn expected_update(&mut self, w: &[f64]) {
        let n = self.n;
        for (i, g_i) in self.g.iter_mut().enumerate() {
            let aw: f64 = self.a[i * n..(i + 1) * n]
                .iter()
                .zip(w)
                .map(|(a, w)| a * w)
                .sum();
            *g_i = self.b[i] - aw;
        }
    }

    /// `√MSPBE(w)`; not finite when `w` is not.
    pub(crate) fn rmspbe(&mut self, w: &[f64]) -> f64 {
        self.expected_update(w);
        let mspbe = bilinear(&self.c_pinv, &self.g, &self.g);
        if mspbe.is_finite() {
            mspbe.max(0.0).sqrt()
        } else {
            f64::INFINITY
        }
    }

    /// `h*(w) = C⁺(b − Aw)` into `h`.
    pub(crate) fn h_star(&mut self, w: &[f64], h: &mut [f64]) {
        self.expected_update(w);
        mat_vec(&self.c_pinv, &self.g, h);
    }

    /// The cosine-similarity of Table 7.2, 0 when `a` or `b` has zero length under `C`.
    pub(crate) fn cosine_similarity(&self, a: &[f64], b: &[f64]) -> f64 {
        let (ab, aa, bb) = (
            bilinear(&self.c, a, b),
            bilinear(&self.c, a, a),
            bilinear(&self.c, b, b),
        );
        let norms = (aa * bb).sqrt();
        if norms > 0.0 { ab / norms } else { 0.0 }
    }

    /// The weighted-difference of Table 7.2.
    pub(crate) fn weighted_difference(&self, a: &[f64], b: &[f64]) -> f64 {
        let d: Vec<f64> = a.iter().zip(b).map(|(a, b)| a - b).collect();
        bilinear(&self.c, &d, &d).max(0.0).sqrt()
    }

    /// The total-difference of eq. 7.3.
    pub(crate) fn total_difference(&self, a: &[f64], b: &[f64]) -> f64 {
        self.weighted_difference(a, b) / self.cosine_similarity(a, b).exp()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use horde_core::mdp::{BAIRD_INITIAL_WEIGHTS, baird, chain};

    #[test]
    fn agrees_with_the_mspbe_model() {
        for (mdp, lambda, w) in [
            (chain(0.6, 0.4).unwrap(), 0.9, vec![0.3, -0.2, 0.5]),
            (baird(), 0.0, BAIRD_INITIAL_WEIGHTS.to_vec()),
            (baird(), 0.9, BAIRD_INITIAL_WEIGHTS.to_vec()),
        ] {
            let model = MspbeModel::new(&mdp, lambda).unwrap();
            let mut objective = Objective::new(&model);
            let (fast, exact) = (objective.rmspbe(&w), model.rmspbe(&w));
            assert!(
                (fast - exact).abs() <= 1e-12 * exact.max(1.0),
                "{fast} {exact}"
            );
            let mut h = vec![0.0; w.len()];
            objective.h_star(&w, &mut h);
            for (fast, exact) in h.iter().zip(model.h_star(&w)) {
                assert!((fast - exact).abs() <= 1e-12 * exact.abs().max(1.0));
            }
            // h* is as similar to itself as can be; its negation is the opposite direction.
            assert!((objective.cosine_similarity(&h, &h) - 1.0).abs() < 1e-12);
            assert_eq!(objective.weighted_difference(&h, &h), 0.0);
            let minus: Vec<f64> = h.iter().map(|x| -x).collect();
            assert!((objective.cosine_similarity(&h, &minus) + 1.0).abs() < 1e-12);
            assert_eq!(objective.cosine_similarity(&h, &vec![0.0; w.len()]), 0.0);
        }
        let mut objective = Objective::new(&MspbeModel::new(&baird(), 0.0).unwrap());
        assert_eq!(objective.rmspbe(&[f64::NAN; 8]), f64::INFINITY);
    }
}

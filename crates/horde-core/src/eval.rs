//! Offline evaluation of a recorded stream (thesis §5.4, §6.1).
//!
//! **Indexing convention.** A log of `N` transitions is stored as slices indexed by `t = 0..N`;
//! element `t` of `z_tp1` and `gamma_tp1` is the cumulant `Z_{t+1}` and termination `γ_{t+1}` of
//! the transition from time `t` to `t+1`, and element `t` of a prediction slice `v` is `V_t`, the
//! prediction made at time `t` (before that transition). The return is then
//! ```text
//! G_t = Σ_{k≥0} (Π_{j=1..k} γ_{t+j}) Z_{t+k+1}  =  Z_{t+1} + γ_{t+1} G_{t+1},
//! ```
//! computed backwards with `G = 0` beyond the end of the log. The last returns are truncated:
//! the weight of the missing tail of `G_t` is `Π_{j=t..N−1} γ_{j+1}`, and [`reliable_len`] gives
//! the prefix of the log whose tail weight is below a tolerance (the thesis's
//! `ln(tol)/ln(γ)` rule, §8.4.1, for state-dependent γ).
//!
//! Measures (all over the same prefix of `V` and `G`):
//! - `RMSE(T) = sqrt(mean_{t<T} (V_t − G_t)²)`;
//! - `NMSE(T) = RMSE(T)² / var(G_{0..T})`, the fraction of variance not explained (§5.4), with the
//!   population variance of the same returns;
//! - SMAPE, the unbiased EMA (thesis §8.2) of `|V − G| / (|V| + |G|)`, taken as 0 when both are 0;
//! - the best static weights `w* = argmin_w Σ_t (x_tᵀw − G_t)²` (§5.4), by eigen-decomposition of
//!   `XᵀX` with eigenvalues below `rel_tolerance · λ_max` dropped (a pseudo-inverse), so that
//!   redundant features (e.g. a bias duplicated by tilings) do not make the problem singular;
//! - mean-subtracted cumulants (§5.4): each reading minus the running sample mean of the readings
//!   up to and including it.

use nalgebra::{DMatrix, DVector, SymmetricEigen};

use super::monitors::UnbiasedEma;
use super::{HordeError, SparseVec};

/// The returns `G_t = Z_{t+1} + γ_{t+1} G_{t+1}` of a log, backwards, with `G = 0` beyond the end
/// (element `t` of the inputs belongs to the transition from `t` to `t+1`; see the module doc).
///
/// # Panics
/// If the slices have different lengths.
pub fn returns(z_tp1: &[f64], gamma_tp1: &[f64]) -> Vec<f64> {
    assert_eq!(
        z_tp1.len(),
        gamma_tp1.len(),
        "returns: cumulants and terminations differ in length"
    );
    let mut g = vec![0.0; z_tp1.len()];
    let mut g_tp1 = 0.0;
    for t in (0..z_tp1.len()).rev() {
        g_tp1 = z_tp1[t] + gamma_tp1[t] * g_tp1;
        g[t] = g_tp1;
    }
    g
}

/// The length `T` of the prefix of a log whose returns are reliable: for every `t < T` the
/// weight `Π_{j=t..N−1} γ_{j+1}` of the tail cut off by the end of the log is `≤ tolerance`.
///
/// With `γ ∈ [0, 1]` the tail weight only grows towards the end of the log, so the reliable
/// returns form a prefix. With a constant γ this drops the last `⌈ln(tol)/ln(γ)⌉ − 1` returns
/// or so (thesis §8.4.1); with γ = 0 somewhere, every return before it is exact.
pub fn reliable_len(gamma_tp1: &[f64], tolerance: f64) -> usize {
    let mut tail_weight = 1.0;
    for t in (0..gamma_tp1.len()).rev() {
        tail_weight *= gamma_tp1[t];
        if tail_weight <= tolerance {
            return t + 1;
        }
    }
    0
}

fn check_same_len(v: &[f64], g: &[f64]) {
    assert_eq!(v.len(), g.len(), "predictions and returns differ in length");
}

/// `RMSE = sqrt(mean_t (V_t − G_t)²)`; NaN for empty slices.
///
/// # Panics
/// If the slices have different lengths.
pub fn rmse(v: &[f64], g: &[f64]) -> f64 {
    check_same_len(v, g);
    let sq: f64 = v.iter().zip(g).map(|(v, g)| (v - g) * (v - g)).sum();
    (sq / v.len() as f64).sqrt()
}

/// The mean and population variance of a slice (Welford), `None` when it is empty.
fn mean_and_variance(values: &[f64]) -> Option<(f64, f64)> {
    let mut welford = Welford::default();
    values.iter().for_each(|&x| welford.push(x));
    welford.mean_and_variance()
}

/// Running mean and sum of squared deviations (Welford 1962).
#[derive(Clone, Copy, Debug, Default)]
struct Welford {
    count: usize,
    mean: f64,
    m2: f64,
}

impl Welford {
    fn push(&mut self, x: f64) {
        self.count += 1;
        let diff = x - self.mean;
        self.mean += diff / self.count as f64;
        self.m2 += diff * (x - self.mean);
    }

    /// Mean and population variance, `None` when empty.
    fn mean_and_variance(&self) -> Option<(f64, f64)> {
        (self.count > 0).then(|| (self.mean, self.m2 / self.count as f64))
    }
}

/// `NMSE = RMSE² / var(G)`, the fraction of the variance of the returns not explained by the
/// predictions (population variance of the same `G`). `None` when the slices are empty or when
/// `var(G) = 0` (a constant target: every prediction error is "unexplained", the ratio
/// undefined).
///
/// # Panics
/// If the slices have different lengths.
pub fn nmse(v: &[f64], g: &[f64]) -> Option<f64> {
    check_same_len(v, g);
    let (_, var_g) = mean_and_variance(g)?;
    if var_g > 0.0 {
        let mse = v.iter().zip(g).map(|(v, g)| (v - g) * (v - g)).sum::<f64>() / v.len() as f64;
        Some(mse / var_g)
    } else {
        None
    }
}

/// The learning curve of [`nmse`]: for each checkpoint `T`, the NMSE over the prefix `t < T`
/// (the first `T` predictions and returns), variance of `G` over the same prefix. Checkpoints may
/// come in any order; `None` where the prefix is empty or its returns are constant.
///
/// # Panics
/// If the slices have different lengths or a checkpoint exceeds their length.
pub fn nmse_curve(v: &[f64], g: &[f64], checkpoints: &[usize]) -> Vec<Option<f64>> {
    check_same_len(v, g);
    let mut order: Vec<usize> = (0..checkpoints.len()).collect();
    order.sort_by_key(|&k| checkpoints[k]);
    let mut out = vec![None; checkpoints.len()];
    let (mut t, mut sq, mut welford) = (0, 0.0, Welford::default());
    for k in order {
        let end = checkpoints[k];
        assert!(
            end <= v.len(),
            "checkpoint {end} is beyond the {} samples",
            v.len()
        );
        while t < end {
            sq += (v[t] - g[t]) * (v[t] - g[t]);
            welford.push(g[t]);
            t += 1;
        }
        out[k] = welford
            .mean_and_variance()
            .and_then(|(_, var_g)| (var_g > 0.0).then(|| sq / end as f64 / var_g));
    }
    out
}

/// The curve of SMAPE: the unbiased EMA (rate `beta_0`) of `|V_t − G_t| / (|V_t| + |G_t|)`, the
/// term taken as 0 when `V_t = G_t = 0`. Element `t` is the average after sample `t`.
///
/// # Panics
/// If the slices have different lengths.
pub fn smape_ema(v: &[f64], g: &[f64], beta_0: f64) -> Result<Vec<f64>, HordeError> {
    check_same_len(v, g);
    let mut ema = UnbiasedEma::new(beta_0)?;
    Ok(v.iter()
        .zip(g)
        .map(|(&v, &g)| {
            let denom = v.abs() + g.abs();
            ema.update(if denom > 0.0 {
                (v - g).abs() / denom
            } else {
                0.0
            })
        })
        .collect())
}

/// The best static weights `w* = argmin_w Σ_t (x_tᵀw − G_t)²`: `w* = (XᵀX)⁺ Xᵀg`, with the
/// pseudo-inverse from the eigen-decomposition of `XᵀX` dropping eigenvalues below
/// `rel_tolerance · λ_max` (among solutions it is the one of least norm).
///
/// Cost: O(Σ_t nnz(x_t)²) to accumulate `XᵀX` and O(n³) for the decomposition, with `n²` dense
/// storage: meant for one demon at a time, offline.
///
/// Errors: no rows, rows of different lengths, `g` of another length than `rows`, or a tolerance
/// outside `[0, 1)`.
pub fn best_static_weights(
    rows: &[SparseVec],
    g: &[f64],
    rel_tolerance: f64,
) -> Result<Vec<f64>, HordeError> {
    let n = rows
        .first()
        .ok_or_else(|| HordeError::DimensionMismatch("best_static_weights: no rows".into()))?
        .len();
    if rows.len() != g.len() {
        return Err(HordeError::DimensionMismatch(format!(
            "best_static_weights: {} rows but {} returns",
            rows.len(),
            g.len()
        )));
    }
    if let Some(bad) = rows.iter().find(|x| x.len() != n) {
        return Err(HordeError::DimensionMismatch(format!(
            "best_static_weights: a row of length {} among rows of length {n}",
            bad.len()
        )));
    }
    check_rel_tolerance(rel_tolerance)?;
    let mut xtx = DMatrix::<f64>::zeros(n, n);
    let mut xtg = DVector::<f64>::zeros(n);
    for (x, &g_t) in rows.iter().zip(g) {
        for (i, x_i) in x.iter() {
            xtg[i] += x_i * g_t;
            for (j, x_j) in x.iter() {
                xtx[(i, j)] += x_i * x_j;
            }
        }
    }
    let w = symmetric_pseudo_inverse(&xtx, rel_tolerance) * xtg;
    Ok(w.iter().copied().collect())
}

/// Feature vectors of a long stream stored compactly, row after row (compressed sparse rows),
/// for offline least squares over runs too long to keep as [`SparseVec`]s: 4 bytes per active
/// binary feature, 8 for a real-valued one.
#[derive(Clone, Debug, Default)]
pub struct FeatureRows {
    n: usize,
    offsets: Vec<usize>,
    indices: Vec<u32>,
    /// The values, once some row holds a feature other than 1.
    values: Option<Vec<f32>>,
}

impl FeatureRows {
    /// No rows yet, of `n` features each.
    pub fn new(n: usize) -> Self {
        Self {
            n,
            offsets: vec![0],
            ..Self::default()
        }
    }

    /// Appends `x` as the next row. Errors: `x` has another length.
    pub fn push(&mut self, x: &SparseVec) -> Result<(), HordeError> {
        if x.len() != self.n {
            return Err(HordeError::DimensionMismatch(format!(
                "feature rows of length {} cannot take a row of length {}",
                self.n,
                x.len()
            )));
        }
        if self.values.is_none() && x.values().iter().any(|&v| v != 1.0) {
            self.values = Some(vec![1.0; self.indices.len()]);
        }
        self.indices.extend_from_slice(x.indices());
        if let Some(values) = &mut self.values {
            values.extend(x.values().iter().map(|&v| v as f32));
        }
        self.offsets.push(self.indices.len());
        Ok(())
    }

    /// The number of rows.
    pub fn len(&self) -> usize {
        self.offsets.len() - 1
    }

    /// True when there are no rows.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The number of features of each row.
    pub fn n(&self) -> usize {
        self.n
    }

    fn row(&self, t: usize) -> impl Iterator<Item = (usize, f64)> + '_ {
        let range = self.offsets[t]..self.offsets[t + 1];
        let values = self.values.as_ref().map(|v| &v[range.clone()]);
        self.indices[range]
            .iter()
            .enumerate()
            .map(move |(k, &j)| (j as usize, values.map_or(1.0, |v| f64::from(v[k]))))
    }

    /// `x_tᵀw`.
    pub fn dot(&self, t: usize, w: &[f64]) -> f64 {
        self.row(t).map(|(j, x_j)| x_j * w[j]).sum()
    }
}

/// The best static weights `w* = argmin_w Σ_{t<T} (x_tᵀw − G_t)² + ridge·‖w‖²` of the first
/// `T = g.len()` rows, by conjugate gradients on the normal equations (CGLS: `Xᵀ(Xw − g) +
/// ridge·w = 0`, never forming `XᵀX`), for problems too large for [`best_static_weights`]:
/// each iteration costs two passes over the active features. Stops when the gradient's norm has
/// fallen by `tolerance` relative to its start, or after `max_iterations`; returns the weights
/// and the iterations used. From `w = 0` CGLS converges to the least-norm solution as `ridge → 0`.
///
/// Errors: more returns than rows, a negative or non-finite ridge or tolerance.
pub fn best_static_weights_cg(
    rows: &FeatureRows,
    g: &[f64],
    ridge: f64,
    tolerance: f64,
    max_iterations: usize,
) -> Result<(Vec<f64>, usize), HordeError> {
    if g.len() > rows.len() {
        return Err(HordeError::DimensionMismatch(format!(
            "best_static_weights_cg: {} returns but {} rows",
            g.len(),
            rows.len()
        )));
    }
    for (name, v) in [("ridge", ridge), ("tolerance", tolerance)] {
        if !(v.is_finite() && v >= 0.0) {
            return Err(HordeError::InvalidParameter {
                name: if name == "ridge" {
                    "ridge"
                } else {
                    "tolerance"
                },
                value: v,
                allowed: "it must be finite and ≥ 0",
            });
        }
    }
    let n = rows.n();
    let t_max = g.len();
    // X v for the first T rows, and Xᵀ r.
    let x_times = |v: &[f64]| -> Vec<f64> { (0..t_max).map(|t| rows.dot(t, v)).collect() };
    let x_transpose_times = |r: &[f64]| -> Vec<f64> {
        let mut out = vec![0.0; n];
        for (t, &r_t) in r.iter().enumerate() {
            for (j, x_j) in rows.row(t) {
                out[j] += x_j * r_t;
            }
        }
        out
    };
    let norm2 = |v: &[f64]| v.iter().map(|x| x * x).sum::<f64>();
    let mut w = vec![0.0; n];
    let mut r = g.to_vec();
    let mut s = x_transpose_times(&r);
    let mut p = s.clone();
    let mut gamma = norm2(&s);
    let gamma_0 = gamma;
    let mut iterations = 0;
    while iterations < max_iterations && gamma > (tolerance * tolerance) * gamma_0 && gamma > 0.0 {
        iterations += 1;
        let q = x_times(&p);
        let delta = norm2(&q) + ridge * norm2(&p);
        if delta <= 0.0 {
            break;
        }
        let alpha = gamma / delta;
        for (w_j, p_j) in w.iter_mut().zip(&p) {
            *w_j += alpha * p_j;
        }
        for (r_t, q_t) in r.iter_mut().zip(&q) {
            *r_t -= alpha * q_t;
        }
        s = x_transpose_times(&r);
        for (s_j, w_j) in s.iter_mut().zip(&w) {
            *s_j -= ridge * w_j;
        }
        let gamma_new = norm2(&s);
        let beta = gamma_new / gamma;
        for (p_j, s_j) in p.iter_mut().zip(&s) {
            *p_j = s_j + beta * *p_j;
        }
        gamma = gamma_new;
    }
    Ok((w, iterations))
}

fn check_rel_tolerance(rel_tolerance: f64) -> Result<(), HordeError> {
    if (0.0..1.0).contains(&rel_tolerance) {
        Ok(())
    } else {
        Err(HordeError::InvalidParameter {
            name: "rel_tolerance",
            value: rel_tolerance,
            allowed: "it must lie in [0, 1)",
        })
    }
}

/// The pseudo-inverse `Σ_{λ_i > tol·λ_max} u_i u_iᵀ / λ_i` of a symmetric positive
/// semi-definite matrix, from its eigen-decomposition. Eigenvalues at or below
/// `rel_tolerance · λ_max` (and every non-positive one) are treated as zero.
pub(crate) fn symmetric_pseudo_inverse(m: &DMatrix<f64>, rel_tolerance: f64) -> DMatrix<f64> {
    let n = m.nrows();
    let eigen = SymmetricEigen::new(m.clone());
    let lambda_max = eigen.eigenvalues.iter().copied().fold(0.0_f64, f64::max);
    let cutoff = rel_tolerance * lambda_max;
    let mut pinv = DMatrix::<f64>::zeros(n, n);
    for (k, &lambda_k) in eigen.eigenvalues.iter().enumerate() {
        if lambda_k > cutoff && lambda_k > 0.0 {
            let u_k = eigen.eigenvectors.column(k);
            pinv += (u_k * u_k.transpose()) / lambda_k;
        }
    }
    pinv
}

/// Mean-subtracted cumulants (thesis §5.4): `z_t − (1/(t+1)) Σ_{k≤t} z_k`, each reading minus the
/// running sample mean of the readings up to and including it (so the first becomes 0). Only
/// past and present readings are used, as a demon on the robot would.
pub fn mean_subtracted(z: &[f64]) -> Vec<f64> {
    let mut mean = 0.0;
    z.iter()
        .enumerate()
        .map(|(t, &z_t)| {
            mean += (z_t - mean) / (t + 1) as f64;
            z_t - mean
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// CGLS on compact rows finds the same least-squares weights as the exact pseudo-inverse,
    /// with binary and with real-valued rows.
    #[test]
    fn conjugate_gradients_agree_with_the_exact_best_static_weights() {
        let n = 12;
        let mut seed = 7u64;
        let mut next = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 33) as usize
        };
        for real in [false, true] {
            let mut rows = Vec::new();
            let mut g = Vec::new();
            for t in 0..300 {
                let mut pairs: Vec<(usize, f64)> = vec![(0, 1.0)];
                for _ in 0..3 {
                    let j = 1 + next() % (n - 1);
                    if pairs.iter().all(|p| p.0 != j) {
                        let v = if real {
                            0.5 + (next() % 100) as f64 / 50.0
                        } else {
                            1.0
                        };
                        pairs.push((j, v));
                    }
                }
                pairs.sort_by_key(|p| p.0);
                let x = SparseVec::from_pairs(n, pairs).unwrap();
                g.push(
                    x.iter().map(|(j, v)| v * (j as f64 - 4.0)).sum::<f64>() + (t % 5) as f64 * 0.1,
                );
                rows.push(x);
            }
            let exact = best_static_weights(&rows, &g, 1e-12).unwrap();
            let mut compact = FeatureRows::new(n);
            for x in &rows {
                compact.push(x).unwrap();
            }
            let (w, iterations) = best_static_weights_cg(&compact, &g, 0.0, 1e-12, 500).unwrap();
            assert!(iterations <= 500);
            let err = |w: &[f64]| -> f64 {
                rows.iter()
                    .zip(&g)
                    .map(|(x, g)| (x.dot(w) - g).powi(2))
                    .sum()
            };
            assert!(
                (err(&w) - err(&exact)).abs() <= 1e-6 * err(&exact).max(1.0),
                "{real}"
            );
            for (t, x) in rows.iter().enumerate() {
                assert!((compact.dot(t, &w) - x.dot(&w)).abs() < 1e-4);
            }
        }
    }

    #[test]
    fn returns_follow_the_recursion_backwards() {
        let z = [1.0, 0.0, 2.0, -1.0];
        let gamma = [0.5, 0.5, 0.0, 0.9];
        let g = returns(&z, &gamma);
        // G_3 = -1; G_2 = 2 + 0·G_3 = 2; G_1 = 0 + 0.5·2 = 1; G_0 = 1 + 0.5·1 = 1.5.
        assert_eq!(g, vec![1.5, 1.0, 2.0, -1.0]);
        assert!(returns(&[], &[]).is_empty());
    }

    #[test]
    fn reliable_len_drops_the_truncated_tail() {
        // Constant γ = 0.5, tolerance 0.1: the tail weight 0.5^(N−t) ≤ 0.1 needs N − t ≥ 4.
        let gamma = [0.5; 10];
        assert_eq!(reliable_len(&gamma, 0.1), 7);
        // A termination makes every return up to it exact.
        let mut gamma = [1.0; 10];
        gamma[4] = 0.0;
        assert_eq!(reliable_len(&gamma, 1e-6), 5);
        assert_eq!(reliable_len(&[1.0; 5], 1e-6), 0);
        assert_eq!(reliable_len(&[], 0.1), 0);
    }

    #[test]
    fn rmse_and_nmse() {
        let g = [1.0, 2.0, 3.0, 4.0];
        let v = [1.0, 2.0, 3.0, 2.0];
        assert!((rmse(&v, &g) - 1.0).abs() < 1e-12);
        // var(G) = 1.25, MSE = 1.
        assert!((nmse(&v, &g).unwrap() - 0.8).abs() < 1e-12);
        assert_eq!(nmse(&g, &g), Some(0.0));
        assert_eq!(nmse(&v, &[2.0; 4]), None);
        assert_eq!(nmse(&[], &[]), None);
        // The mean prediction explains nothing.
        assert!((nmse(&[2.5; 4], &g).unwrap() - 1.0).abs() < 1e-12);
    }

    #[test]
    fn nmse_curve_matches_nmse_on_each_prefix() {
        let g: Vec<f64> = (0..50).map(|t| ((t * 7) % 11) as f64 * 0.3).collect();
        let v: Vec<f64> = g
            .iter()
            .enumerate()
            .map(|(t, g)| g + (t % 3) as f64 - 1.0)
            .collect();
        let checkpoints = [50, 0, 1, 10, 25];
        let curve = nmse_curve(&v, &g, &checkpoints);
        for (&end, got) in checkpoints.iter().zip(&curve) {
            let want = nmse(&v[..end], &g[..end]);
            match (got, want) {
                (Some(a), Some(b)) => assert!((a - b).abs() < 1e-12, "T={end}: {a} vs {b}"),
                (a, b) => assert_eq!(*a, b, "T={end}"),
            }
        }
    }

    #[test]
    fn smape_is_an_unbiased_average_of_relative_errors() {
        let s = smape_ema(&[1.0, 0.0, 3.0], &[1.0, 0.0, 1.0], 1.0).unwrap();
        assert_eq!(s, vec![0.0, 0.0, 0.5]);
        let s = smape_ema(&[2.0, 0.0], &[0.0, 0.0], 0.5).unwrap();
        // First sample whole (1.0); then τ = 0.75, β = 2/3: (1/3)·1 + (2/3)·0.
        assert!((s[1] - 1.0 / 3.0).abs() < 1e-12);
        assert!(smape_ema(&[1.0], &[1.0], 0.0).is_err());
    }

    /// Overdetermined, full rank: 4 observations of `g = 1 + 2·x` with noise whose least-squares
    /// solution is known in closed form.
    #[test]
    fn best_static_weights_solve_least_squares() {
        let xs = [0.0, 1.0, 2.0, 3.0];
        let noise = [0.1, -0.1, -0.1, 0.1];
        let rows: Vec<SparseVec> = xs
            .iter()
            .map(|&x| SparseVec::from_dense(&[1.0, x]))
            .collect();
        let g: Vec<f64> = xs
            .iter()
            .zip(&noise)
            .map(|(x, e)| 1.0 + 2.0 * x + e)
            .collect();
        let w = best_static_weights(&rows, &g, 1e-12).unwrap();
        // The noise is orthogonal to (1, x), so the fit is exact: w = (1, 2).
        assert!(
            (w[0] - 1.0).abs() < 1e-10 && (w[1] - 2.0).abs() < 1e-10,
            "{w:?}"
        );
        // And it agrees with the normal equations solved directly.
        let x = DMatrix::from_row_slice(4, 2, &[1.0, 0.0, 1.0, 1.0, 1.0, 2.0, 1.0, 3.0]);
        let gv = DVector::from_column_slice(&g);
        let direct = (x.transpose() * &x)
            .lu()
            .solve(&(x.transpose() * gv))
            .unwrap();
        assert!((direct[0] - w[0]).abs() < 1e-10 && (direct[1] - w[1]).abs() < 1e-10);
    }

    /// Rank deficient: feature 2 duplicates feature 0. The pseudo-inverse gives the minimum-norm
    /// solution, which splits the weight evenly between the two copies.
    #[test]
    fn best_static_weights_handle_redundant_features() {
        let data = [(0.0, 1.0), (1.0, 3.0), (2.0, 5.0), (3.0, 7.0)];
        let rows: Vec<SparseVec> = data
            .iter()
            .map(|&(x, _)| SparseVec::from_dense(&[1.0, x, 1.0]))
            .collect();
        let g: Vec<f64> = data.iter().map(|&(_, g)| g).collect();
        let w = best_static_weights(&rows, &g, 1e-10).unwrap();
        assert!(w.iter().all(|w| w.is_finite()));
        assert!(
            (w[0] - 0.5).abs() < 1e-9 && (w[2] - 0.5).abs() < 1e-9,
            "{w:?}"
        );
        assert!((w[1] - 2.0).abs() < 1e-9, "{w:?}");
        for (x, g) in rows.iter().zip(&g) {
            assert!((x.dot(&w) - g).abs() < 1e-9);
        }
    }

    #[test]
    fn best_static_weights_reject_bad_input() {
        assert!(best_static_weights(&[], &[], 1e-9).is_err());
        let rows = [SparseVec::zeros(2), SparseVec::zeros(3)];
        assert!(best_static_weights(&rows, &[0.0, 0.0], 1e-9).is_err());
        assert!(best_static_weights(&rows[..1], &[0.0, 0.0], 1e-9).is_err());
        assert!(best_static_weights(&rows[..1], &[0.0], 1.0).is_err());
        // All-zero features: no eigenvalue survives, w = 0.
        assert_eq!(
            best_static_weights(&rows[..1], &[1.0], 1e-9).unwrap(),
            vec![0.0, 0.0]
        );
    }

    #[test]
    fn mean_subtracted_uses_the_mean_up_to_and_including_each_reading() {
        let out = mean_subtracted(&[2.0, 4.0, 0.0, 6.0]);
        // Means: 2, 3, 2, 3.
        assert_eq!(out, vec![0.0, 1.0, -2.0, 3.0]);
    }

    proptest! {
        #[test]
        fn returns_equal_the_discounted_sum(
            z in prop::collection::vec(-10.0..10.0_f64, 0..40),
            gamma in 0.0..1.0_f64,
        ) {
            let g = returns(&z, &vec![gamma; z.len()]);
            for (t, g_t) in g.iter().enumerate() {
                let direct: f64 = z[t..]
                    .iter()
                    .enumerate()
                    .map(|(k, z_k)| gamma.powi(k as i32) * z_k)
                    .sum();
                prop_assert!((g_t - direct).abs() < 1e-9);
            }
        }

        #[test]
        fn nmse_of_the_returns_themselves_is_zero(
            g in prop::collection::vec(-10.0..10.0_f64, 2..40),
        ) {
            if let Some(value) = nmse(&g, &g) {
                prop_assert!(value.abs() < 1e-15);
            }
        }
    }
}

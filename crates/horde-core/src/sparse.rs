//! Sparse feature vectors.
//!
//! Every feature vector in the learning core is sparse: a length `n`, the sorted indices of the
//! non-zero components and their values. A binary tile-coded vector stores `1.0` for each active
//! tile. Indices are kept sorted and unique so that two sparse vectors can be merged in one pass.

use serde::{Deserialize, Serialize};

use super::HordeError;

/// A sparse vector of length `n` with sorted, unique indices.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct SparseVec {
    n: usize,
    indices: Vec<u32>,
    values: Vec<f64>,
}

impl SparseVec {
    /// The zero vector of length `n`.
    pub fn zeros(n: usize) -> Self {
        Self {
            n,
            indices: Vec::new(),
            values: Vec::new(),
        }
    }

    /// A vector with `value` at each of `indices` (sorted or not, but unique).
    pub fn from_pairs(
        n: usize,
        pairs: impl IntoIterator<Item = (usize, f64)>,
    ) -> Result<Self, HordeError> {
        let mut pairs: Vec<(usize, f64)> = pairs.into_iter().collect();
        pairs.sort_by_key(|&(i, _)| i);
        for w in pairs.windows(2) {
            if w[0].0 == w[1].0 {
                return Err(HordeError::DuplicateIndex(w[0].0));
            }
        }
        if let Some(&(i, _)) = pairs.last()
            && i >= n
        {
            return Err(HordeError::IndexOutOfRange { index: i, n });
        }
        Ok(Self {
            n,
            indices: pairs.iter().map(|&(i, _)| i as u32).collect(),
            values: pairs.iter().map(|&(_, v)| v).collect(),
        })
    }

    /// A binary vector: `1.0` at each active index.
    pub fn binary(n: usize, active: impl IntoIterator<Item = usize>) -> Result<Self, HordeError> {
        Self::from_pairs(n, active.into_iter().map(|i| (i, 1.0)))
    }

    /// A sparse copy of a dense vector (zeros dropped).
    pub fn from_dense(dense: &[f64]) -> Self {
        let mut v = Self::zeros(dense.len());
        for (i, &x) in dense.iter().enumerate() {
            if x != 0.0 {
                v.indices.push(i as u32);
                v.values.push(x);
            }
        }
        v
    }

    /// Empties the vector and sets its length, keeping its allocation.
    pub fn clear(&mut self, n: usize) {
        self.n = n;
        self.indices.clear();
        self.values.clear();
    }

    /// Appends a component. Indices must be pushed in increasing order.
    ///
    /// # Panics
    /// In debug builds, if `index` is not above the last index or not below `n`.
    #[inline]
    pub fn push(&mut self, index: usize, value: f64) {
        debug_assert!(index < self.n, "index {index} out of range {}", self.n);
        debug_assert!(
            self.indices
                .last()
                .is_none_or(|&last| (last as usize) < index),
            "indices must increase"
        );
        self.indices.push(index as u32);
        self.values.push(value);
    }

    /// Length of the vector (number of features, active or not).
    #[inline]
    pub fn len(&self) -> usize {
        self.n
    }

    /// True when the vector has length zero.
    #[inline]
    pub fn is_empty(&self) -> bool {
        self.n == 0
    }

    /// Number of stored (non-zero) components.
    #[inline]
    pub fn nnz(&self) -> usize {
        self.indices.len()
    }

    /// The stored indices, sorted.
    #[inline]
    pub fn indices(&self) -> &[u32] {
        &self.indices
    }

    /// The stored values, aligned with [`indices`](Self::indices).
    #[inline]
    pub fn values(&self) -> &[f64] {
        &self.values
    }

    /// Iterates over `(index, value)` pairs.
    #[inline]
    pub fn iter(&self) -> impl Iterator<Item = (usize, f64)> + '_ {
        self.indices
            .iter()
            .zip(&self.values)
            .map(|(&i, &v)| (i as usize, v))
    }

    /// `selfᵀ w` for a dense `w`.
    #[inline]
    pub fn dot(&self, w: &[f64]) -> f64 {
        debug_assert_eq!(w.len(), self.n);
        self.iter().map(|(i, v)| v * w[i]).sum()
    }

    /// `selfᵀ other` for two sparse vectors of the same length.
    pub fn dot_sparse(&self, other: &SparseVec) -> f64 {
        let (mut a, mut b, mut sum) = (0, 0, 0.0);
        while a < self.indices.len() && b < other.indices.len() {
            match self.indices[a].cmp(&other.indices[b]) {
                std::cmp::Ordering::Less => a += 1,
                std::cmp::Ordering::Greater => b += 1,
                std::cmp::Ordering::Equal => {
                    sum += self.values[a] * other.values[b];
                    a += 1;
                    b += 1;
                }
            }
        }
        sum
    }

    /// `w ← w + scale · self` for a dense `w`.
    #[inline]
    pub fn add_scaled_to(&self, scale: f64, w: &mut [f64]) {
        debug_assert_eq!(w.len(), self.n);
        for (i, v) in self.iter() {
            w[i] += scale * v;
        }
    }

    /// `‖self‖₁`, the sum of absolute values (the number of active features when binary).
    #[inline]
    pub fn l1_norm(&self) -> f64 {
        self.values.iter().map(|v| v.abs()).sum()
    }

    /// A dense copy.
    pub fn to_dense(&self) -> Vec<f64> {
        let mut d = vec![0.0; self.n];
        self.add_scaled_to(1.0, &mut d);
        d
    }

    /// True when every stored value is finite.
    pub fn is_finite(&self) -> bool {
        self.values.iter().all(|v| v.is_finite())
    }

    /// The weighted sum `Σ_k c_k · v_k` of sparse vectors of the same length (used for the
    /// expected next state-action features `x̄' = Σ_a π(a|S') x(S', a)`); zero weights are skipped.
    pub fn weighted_sum<'a>(
        n: usize,
        terms: impl IntoIterator<Item = (f64, SparseVecRef<'a>)>,
    ) -> Self {
        let mut dense: Vec<(usize, f64)> = Vec::new();
        for (c, v) in terms {
            if c == 0.0 {
                continue;
            }
            dense.extend(v.0.iter().map(|(i, x)| (i, c * x)));
        }
        dense.sort_by_key(|&(i, _)| i);
        let mut out = Self::zeros(n);
        for (i, x) in dense {
            if out.indices.last().is_some_and(|&last| last as usize == i) {
                *out.values.last_mut().expect("pushed above") += x;
            } else {
                out.push(i, x);
            }
        }
        out
    }

    /// This vector with every index shifted by `offset` into a space of length `n` (the block
    /// of one action in a state-action feature vector).
    pub fn shifted(&self, offset: usize, n: usize) -> Self {
        debug_assert!(offset + self.n <= n);
        Self {
            n,
            indices: self.indices.iter().map(|&i| i + offset as u32).collect(),
            values: self.values.clone(),
        }
    }
}

/// A borrowed sparse vector, for [`SparseVec::weighted_sum`].
#[derive(Clone, Copy, Debug)]
pub struct SparseVecRef<'a>(pub &'a SparseVec);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dot_and_axpy_match_dense() {
        let x = SparseVec::from_pairs(5, [(3, 2.0), (0, 1.0)]).unwrap();
        assert_eq!(x.indices(), &[0, 3]);
        let w = [1.0, 2.0, 3.0, 4.0, 5.0];
        assert_eq!(x.dot(&w), 1.0 + 8.0);
        let mut w2 = w;
        x.add_scaled_to(0.5, &mut w2);
        assert_eq!(w2, [1.5, 2.0, 3.0, 5.0, 5.0]);
        assert_eq!(x.l1_norm(), 3.0);
        let y = SparseVec::from_pairs(5, [(3, 1.0), (4, 1.0)]).unwrap();
        assert_eq!(x.dot_sparse(&y), 2.0);
    }

    #[test]
    fn rejects_bad_indices() {
        assert!(SparseVec::from_pairs(3, [(1, 1.0), (1, 2.0)]).is_err());
        assert!(SparseVec::binary(3, [3]).is_err());
    }

    #[test]
    fn weighted_sum_merges_indices() {
        let a = SparseVec::binary(4, [0, 2]).unwrap();
        let b = SparseVec::binary(4, [2, 3]).unwrap();
        let s = SparseVec::weighted_sum(4, [(0.25, SparseVecRef(&a)), (0.75, SparseVecRef(&b))]);
        assert_eq!(s.to_dense(), vec![0.25, 0.0, 1.0, 0.75]);
    }
}

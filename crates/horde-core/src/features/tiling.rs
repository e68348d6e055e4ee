//! One group of tilings over the space of a few inputs, and its compiled (index-resolved) form.

use serde::{Deserialize, Serialize};

use super::{Readings, Source};
use crate::{HordeError, SparseVec};

/// One group of `tilings` tilings over the space of the named `inputs` (1-D for one input, 2-D
/// for two, any number in general).
///
/// Each tiling cuts every input's range into `intervals` equal intervals, so it has exactly
/// `intervals^dims` tiles, and exactly one of them is active for any reading. The tilings are
/// offset evenly across one tile width: with the reading clamped into `[min, max]` and rescaled
/// to `u ∈ [0, 1]`, tiling `k` (`0 ≤ k < tilings`) puts it in interval
/// `min(floor(u · intervals + k / tilings), intervals − 1)` along that input.
///
/// *Edge handling.* No extra tile is added for the offset. Instead, along each input, tiling
/// `k`'s first interval is narrower than the others (it ends `k / tilings` of a tile width
/// early) and its last interval is wider (it absorbs the part that the offset pushed past
/// `max`). Readings at or beyond `max` are in the last interval of every tiling; readings at or
/// below `min` are in the first.
///
/// An input name is either a channel name (`"Light3"`) or
/// [`PREDICTION_PREFIX`](super::PREDICTION_PREFIX) followed by a demon's name
/// (`"prediction:light-soon"`): that demon's prediction from the previous time step.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TilingGroup {
    /// The channels (or `prediction:NAME`s) tiled together, one dimension each.
    pub inputs: Vec<String>,
    /// Intervals along each input, per tiling (≥ 1).
    pub intervals: usize,
    /// Number of tilings in the group (≥ 1), one active tile each.
    pub tilings: usize,
}

impl TilingGroup {
    /// A group of `tilings` tilings of `intervals` intervals per input over `inputs`.
    pub fn new<S: Into<String>>(
        inputs: impl IntoIterator<Item = S>,
        intervals: usize,
        tilings: usize,
    ) -> Self {
        Self {
            inputs: inputs.into_iter().map(Into::into).collect(),
            intervals,
            tilings,
        }
    }

    /// `intervals^dims`, the number of tiles in each tiling, or `None` on overflow.
    pub(super) fn tiles_per_tiling(&self) -> Option<usize> {
        u32::try_from(self.inputs.len())
            .ok()
            .and_then(|dims| self.intervals.checked_pow(dims))
    }

    /// The inputs joined by `×`, to name the group in messages.
    pub(super) fn label(&self) -> String {
        self.inputs.join("×")
    }

    /// Checks the shape (not the inputs' names or ranges) and returns the number of features.
    pub(super) fn check_shape(&self) -> Result<usize, HordeError> {
        let label = self.label();
        if self.inputs.is_empty() {
            return Err(HordeError::InvalidTiling(
                "a tiling group has no inputs (`inputs` is empty)".into(),
            ));
        }
        if self.intervals == 0 {
            return Err(HordeError::InvalidTiling(format!(
                "group {label}: intervals = 0, it must be at least 1"
            )));
        }
        if self.tilings == 0 {
            return Err(HordeError::InvalidTiling(format!(
                "group {label}: tilings = 0, it must be at least 1"
            )));
        }
        self.tiles_per_tiling()
            .and_then(|tiles| tiles.checked_mul(self.tilings))
            .filter(|&size| size <= u32::MAX as usize)
            .ok_or_else(|| {
                HordeError::InvalidTiling(format!(
                    "group {label}: {}^{} tiles × {} tilings do not fit in u32",
                    self.intervals,
                    self.inputs.len(),
                    self.tilings
                ))
            })
    }
}

/// One input of a compiled group: where its reading comes from and its range.
#[derive(Clone, Debug)]
struct Axis {
    source: Source,
    min: f64,
    max: f64,
    width: f64,
}

/// A [`TilingGroup`] with its inputs resolved and its block of feature indices placed.
#[derive(Clone, Debug)]
pub(super) struct CompiledGroup {
    axes: Vec<Axis>,
    intervals: usize,
    tilings: usize,
    /// `intervals · tilings`, the number of fine cells along each axis.
    cells: f64,
    tiles_per_tiling: usize,
    /// Index of the first tile of the first tiling.
    first: usize,
    label: String,
}

impl CompiledGroup {
    /// Compiles a group whose shape has been checked; `inputs` are the resolved sources with
    /// their `(min, max)` ranges (already checked finite with `min < max`).
    pub(super) fn new(
        group: &TilingGroup,
        inputs: Vec<(Source, f64, f64)>,
        first: usize,
    ) -> CompiledGroup {
        let axes = inputs
            .into_iter()
            .map(|(source, min, max)| Axis {
                source,
                min,
                max,
                width: max - min,
            })
            .collect();
        CompiledGroup {
            axes,
            intervals: group.intervals,
            tilings: group.tilings,
            cells: (group.intervals * group.tilings) as f64,
            tiles_per_tiling: group.tiles_per_tiling().expect("shape checked"),
            first,
            label: group.label(),
        }
    }

    pub(super) fn tilings(&self) -> usize {
        self.tilings
    }

    pub(super) fn first(&self) -> usize {
        self.first
    }

    /// Index of the fine cell `floor(u · intervals · tilings)` holding the reading along `axis`.
    ///
    /// Interval `floor(u · intervals + k / tilings)` of tiling `k` equals
    /// `(cell + k) div tilings` exactly, which avoids rounding `k / tilings`.
    #[inline]
    fn cell(&self, axis: &Axis, readings: &Readings<'_>) -> usize {
        let x = readings.get(axis.source).clamp(axis.min, axis.max);
        // `x − min ≤ max − min` holds in floating point too, so `u ≤ 1` and the cell is at most
        // `intervals · tilings`, which the `min(…, intervals − 1)` in `encode` absorbs.
        let u = (x - axis.min) / axis.width;
        (u * self.cells) as usize
    }

    /// Pushes the active tile of each tiling, in increasing index order. Readings must be finite.
    #[inline]
    pub(super) fn encode(&self, readings: &Readings<'_>, out: &mut SparseVec) {
        let last = self.intervals - 1;
        for k in 0..self.tilings {
            let mut tile = 0;
            for axis in &self.axes {
                let interval = ((self.cell(axis, readings) + k) / self.tilings).min(last);
                tile = tile * self.intervals + interval;
            }
            out.push(self.first + k * self.tiles_per_tiling + tile, 1.0);
        }
    }

    /// Describes feature `index` (which must lie in this group's block).
    pub(super) fn describe(&self, group: usize, index: usize) -> String {
        let offset = index - self.first;
        let tiling = offset / self.tiles_per_tiling;
        let mut tile = offset % self.tiles_per_tiling;
        let mut intervals = vec![0; self.axes.len()];
        for slot in intervals.iter_mut().rev() {
            *slot = tile % self.intervals;
            tile /= self.intervals;
        }
        format!(
            "group {group} ({}, {} intervals × {} tilings): tiling {tiling}, tile {intervals:?}",
            self.label, self.intervals, self.tilings
        )
    }
}

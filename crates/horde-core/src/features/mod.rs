//! Feature functions: from one time step's channel readings to the sparse binary feature vector
//! `x` that every demon of a Horde shares (thesis §2.3, Table 5.1).
//!
//! A [`FeatureSpec`] says what to compute: groups of tilings over one or more inputs (tile
//! coding), features passed through directly from given channels, and an optional always-on bias
//! feature. [`FeatureSpec::build`] resolves its input names against a list of [`ChannelRange`]s
//! (what a robot's legend says about each channel: a name and a range) and returns a
//! [`FeatureFunction`], which [`encode`](FeatureFunction::encode)s a slice of readings into a
//! [`SparseVec`] without allocating. An input may also be another demon's prediction from the
//! previous time step (`"prediction:NAME"`: predictive features, thesis §4.7, §6.2.2). Nothing
//! here knows what a channel measures: channels are just names with ranges. The preset
//! [`critterbot_nexting`] is the tile coding of the nexting experiment (457 active features out
//! of 6065).
//!
//! # Layout of the feature vector
//!
//! Indices are laid out block after block, so that [`encode`](FeatureFunction::encode) pushes
//! them in increasing order:
//!
//! 1. the tiling groups, in the order of [`FeatureSpec::groups`]; within a group, tiling `0`'s
//!    `intervals^dims` tiles, then tiling `1`'s, and so on; within a tiling, the tile with
//!    interval `i_j` along input `j` has number `Σ_j i_j · intervals^(dims−1−j)` (the first
//!    input varies slowest);
//! 2. the pass-through features, one per channel, in the order of [`FeatureSpec::pass_through`];
//! 3. the bias feature, last, when [`FeatureSpec::bias`] is set.

mod presets;
mod tiling;

use std::collections::HashMap;

use serde::{Deserialize, Serialize};

pub use presets::{PRESETS, critterbot_nexting, preset, ring_pairs};
pub use tiling::TilingGroup;

use super::{HordeError, SparseVec};
use tiling::CompiledGroup;

/// The prefix that makes an input name refer to a demon's prediction rather than a channel:
/// `"prediction:NAME"` is the previous prediction of the demon (or prediction input) `NAME`.
pub const PREDICTION_PREFIX: &str = "prediction:";

/// What a robot's legend says about one channel: its name and the range of its readings.
///
/// Tile coding clamps readings into `[min, max]`; only the channels that are tile-coded need a
/// meaningful range.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ChannelRange {
    pub name: String,
    pub min: f64,
    pub max: f64,
}

impl ChannelRange {
    /// A channel called `name` whose readings lie in `[min, max]`.
    pub fn new(name: impl Into<String>, min: f64, max: f64) -> Self {
        Self {
            name: name.into(),
            min,
            max,
        }
    }
}

/// How a pass-through channel becomes a feature.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum PassThroughKind {
    /// Value `1.0` when the reading is non-zero; absent (zero) otherwise.
    Binary,
    /// Value equal to the reading; stored only when non-zero.
    Real,
}

/// Features taken directly from given channels (or predictions), one per channel, so that a log
/// can bring its own feature columns.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PassThrough {
    pub channels: Vec<String>,
    pub kind: PassThroughKind,
}

/// What a feature function computes; see the [module documentation](self) for the layout.
///
/// In a scenario file, `groups` and `pass_through` default to empty and `bias` to `true`.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FeatureSpec {
    #[serde(default)]
    pub groups: Vec<TilingGroup>,
    #[serde(default)]
    pub pass_through: Vec<PassThrough>,
    /// Adds one always-active feature, last.
    #[serde(default = "bias_by_default")]
    pub bias: bool,
}

fn bias_by_default() -> bool {
    true
}

/// Where a reading comes from: an index into the channel readings or into the predictions.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
enum Source {
    Channel(usize),
    Prediction(usize),
}

/// One time step's readings, as given to [`FeatureFunction::encode`].
struct Readings<'a> {
    channels: &'a [f64],
    predictions: &'a [f64],
}

impl Readings<'_> {
    #[inline]
    fn get(&self, source: Source) -> f64 {
        match source {
            Source::Channel(i) => self.channels[i],
            Source::Prediction(i) => self.predictions[i],
        }
    }
}

/// Input names resolved to sources, with the ranges they were given.
struct Resolver<'a> {
    channels: &'a [ChannelRange],
    predictions: &'a [ChannelRange],
    channel_index: HashMap<&'a str, usize>,
    prediction_index: HashMap<&'a str, usize>,
}

impl<'a> Resolver<'a> {
    fn new(
        channels: &'a [ChannelRange],
        predictions: &'a [ChannelRange],
    ) -> Result<Self, HordeError> {
        fn index<'l>(
            list: &'l [ChannelRange],
            what: &str,
        ) -> Result<HashMap<&'l str, usize>, HordeError> {
            let mut map = HashMap::with_capacity(list.len());
            for (i, c) in list.iter().enumerate() {
                if map.insert(c.name.as_str(), i).is_some() {
                    return Err(HordeError::InvalidTiling(format!(
                        "{what} `{}` is listed twice, so its name is ambiguous",
                        c.name
                    )));
                }
            }
            Ok(map)
        }
        Ok(Self {
            channels,
            predictions,
            channel_index: index(channels, "channel")?,
            prediction_index: index(predictions, "prediction")?,
        })
    }

    fn known(&self) -> String {
        let names: Vec<String> = self
            .channels
            .iter()
            .map(|c| c.name.clone())
            .chain(
                self.predictions
                    .iter()
                    .map(|p| format!("{PREDICTION_PREFIX}{}", p.name)),
            )
            .collect();
        if names.is_empty() {
            "none".into()
        } else {
            names.join(", ")
        }
    }

    fn resolve(&self, name: &str) -> Result<(Source, &'a ChannelRange), HordeError> {
        let found = match name.strip_prefix(PREDICTION_PREFIX) {
            Some(demon) => self
                .prediction_index
                .get(demon)
                .map(|&i| (Source::Prediction(i), &self.predictions[i])),
            None => self
                .channel_index
                .get(name)
                .map(|&i| (Source::Channel(i), &self.channels[i])),
        };
        found.ok_or_else(|| HordeError::UnknownChannel {
            name: name.to_string(),
            known: self.known(),
        })
    }

    /// Resolves a tile-coded input and checks its range.
    fn resolve_ranged(&self, name: &str) -> Result<(Source, f64, f64), HordeError> {
        let (source, range) = self.resolve(name)?;
        let (min, max) = (range.min, range.max);
        if !(min.is_finite() && max.is_finite() && min < max && (max - min).is_finite()) {
            return Err(HordeError::InvalidTiling(format!(
                "input `{name}` has range [{min}, {max}]: min and max must be finite with min < max"
            )));
        }
        Ok((source, min, max))
    }
}

/// A pass-through feature with its input resolved.
#[derive(Clone, Debug)]
struct CompiledPassThrough {
    source: Source,
    kind: PassThroughKind,
}

/// A compiled [`FeatureSpec`]: encodes readings into sparse feature vectors of length
/// [`n`](Self::n).
#[derive(Clone, Debug)]
pub struct FeatureFunction {
    groups: Vec<CompiledGroup>,
    pass_through: Vec<CompiledPassThrough>,
    /// Index of the first pass-through feature.
    pass_through_first: usize,
    bias: Option<usize>,
    n: usize,
    /// Every source read by [`encode`](Self::encode), sorted and unique, to check finiteness.
    used: Vec<Source>,
    channel_names: Vec<String>,
    prediction_names: Vec<String>,
}

// The Horde encodes once per step and shares the result across threads.
const _: fn() = || {
    fn send_sync<T: Send + Sync>() {}
    send_sync::<FeatureFunction>();
};

impl FeatureSpec {
    /// Resolves the spec against the channels a robot reports and the demon predictions that may
    /// be fed back as inputs.
    ///
    /// `channels` and `predictions` fix the order of the slices later given to
    /// [`FeatureFunction::encode`]. An input `"NAME"` names a channel, `"prediction:NAME"` an
    /// entry of `predictions`; tile-coded inputs take their range from there.
    ///
    /// # Errors
    /// [`HordeError::UnknownChannel`] for a name found in neither list;
    /// [`HordeError::InvalidTiling`] for a group with no inputs, zero intervals or tilings, a
    /// tile-coded input whose range is not finite with `min < max`, a name listed twice, a spec
    /// with no features, or more than `u32::MAX` features in all.
    pub fn build(
        &self,
        channels: &[ChannelRange],
        predictions: &[ChannelRange],
    ) -> Result<FeatureFunction, HordeError> {
        let resolver = Resolver::new(channels, predictions)?;
        let too_many = || {
            HordeError::InvalidTiling(format!(
                "the spec defines more than u32::MAX = {} features",
                u32::MAX
            ))
        };
        let mut used = Vec::new();
        let mut n: usize = 0;

        let mut groups = Vec::with_capacity(self.groups.len());
        for group in &self.groups {
            let size = group.check_shape()?;
            let inputs = group
                .inputs
                .iter()
                .map(|name| resolver.resolve_ranged(name))
                .collect::<Result<Vec<_>, _>>()?;
            used.extend(inputs.iter().map(|&(source, _, _)| source));
            groups.push(CompiledGroup::new(group, inputs, n));
            n = n.checked_add(size).ok_or_else(too_many)?;
        }

        let pass_through_first = n;
        let mut pass_through = Vec::new();
        for block in &self.pass_through {
            for name in &block.channels {
                let (source, _) = resolver.resolve(name)?;
                used.push(source);
                pass_through.push(CompiledPassThrough {
                    source,
                    kind: block.kind,
                });
            }
        }
        n = n.checked_add(pass_through.len()).ok_or_else(too_many)?;

        let bias = self.bias.then_some(n);
        n += usize::from(self.bias);
        if n == 0 {
            return Err(HordeError::InvalidTiling(
                "the spec defines no features (no groups, no pass-through, no bias)".into(),
            ));
        }
        if n > u32::MAX as usize {
            return Err(too_many());
        }

        used.sort_unstable();
        used.dedup();
        Ok(FeatureFunction {
            groups,
            pass_through,
            pass_through_first,
            bias,
            n,
            used,
            channel_names: channels.iter().map(|c| c.name.clone()).collect(),
            prediction_names: predictions.iter().map(|p| p.name.clone()).collect(),
        })
    }

    /// The demon names that inputs refer to as `"prediction:NAME"`, each once, in order of first
    /// use: the predictions that [`build`](Self::build) needs ranges for.
    pub fn prediction_inputs(&self) -> Vec<&str> {
        let names = self
            .groups
            .iter()
            .flat_map(|g| &g.inputs)
            .chain(self.pass_through.iter().flat_map(|p| &p.channels));
        let mut found: Vec<&str> = Vec::new();
        for name in names {
            if let Some(demon) = name.strip_prefix(PREDICTION_PREFIX)
                && !found.contains(&demon)
            {
                found.push(demon);
            }
        }
        found
    }
}

impl FeatureFunction {
    /// Length of the feature vectors: the total number of features.
    pub fn n(&self) -> usize {
        self.n
    }

    /// The number of active features in every vector, when it is fixed: the number of tilings
    /// (one active tile each) plus one for the bias. `None` when the spec has pass-through
    /// features, whose number of non-zeros depends on the readings.
    pub fn active_count(&self) -> Option<usize> {
        self.pass_through.is_empty().then(|| {
            self.groups
                .iter()
                .map(CompiledGroup::tilings)
                .sum::<usize>()
                + usize::from(self.bias.is_some())
        })
    }

    /// Encodes one time step into `out`, which is cleared to length [`n`](Self::n) and filled
    /// with sorted, unique indices. `channels` and `predictions` are aligned with the lists
    /// given to [`FeatureSpec::build`]. Tile-coded readings outside their range are clamped into
    /// it. No allocation happens once `out` has grown to its working size.
    ///
    /// # Errors
    /// [`HordeError::DimensionMismatch`] when a slice has the wrong length;
    /// [`HordeError::NonFiniteReading`] when an input the spec uses reads NaN or ±∞ (inputs the
    /// spec does not use are not looked at). On error `out` is left empty.
    pub fn encode(
        &self,
        channels: &[f64],
        predictions: &[f64],
        out: &mut SparseVec,
    ) -> Result<(), HordeError> {
        out.clear(self.n);
        for (given, names, what) in [
            (channels.len(), &self.channel_names, "channel readings"),
            (predictions.len(), &self.prediction_names, "predictions"),
        ] {
            if given != names.len() {
                return Err(HordeError::DimensionMismatch(format!(
                    "{given} {what} given to a feature function built for {}",
                    names.len()
                )));
            }
        }
        let readings = Readings {
            channels,
            predictions,
        };
        for &source in &self.used {
            let value = readings.get(source);
            if !value.is_finite() {
                return Err(HordeError::NonFiniteReading {
                    channel: self.source_name(source),
                    value,
                });
            }
        }

        for group in &self.groups {
            group.encode(&readings, out);
        }
        for (i, feature) in self.pass_through.iter().enumerate() {
            let value = readings.get(feature.source);
            if value != 0.0 {
                let stored = match feature.kind {
                    PassThroughKind::Binary => 1.0,
                    PassThroughKind::Real => value,
                };
                out.push(self.pass_through_first + i, stored);
            }
        }
        if let Some(bias) = self.bias {
            out.push(bias, 1.0);
        }
        Ok(())
    }

    /// What feature `index` is, in words (for inspecting learned weights), e.g.
    /// `"group 3 (IRDistance0×IRDistance1, 4 intervals × 4 tilings): tiling 2, tile [1, 3]"`,
    /// where the tile lists the interval along each input. `None` when `index ≥ n`.
    pub fn describe(&self, index: usize) -> Option<String> {
        if index >= self.n {
            return None;
        }
        if index < self.pass_through_first {
            let g = self.groups.partition_point(|g| g.first() <= index) - 1;
            return Some(self.groups[g].describe(g, index));
        }
        if Some(index) == self.bias {
            return Some("bias".into());
        }
        let feature = &self.pass_through[index - self.pass_through_first];
        let kind = match feature.kind {
            PassThroughKind::Binary => "binary",
            PassThroughKind::Real => "real",
        };
        Some(format!(
            "pass-through {kind} `{}`",
            self.source_name(feature.source)
        ))
    }

    fn source_name(&self, source: Source) -> String {
        match source {
            Source::Channel(i) => self.channel_names[i].clone(),
            Source::Prediction(i) => format!("{PREDICTION_PREFIX}{}", self.prediction_names[i]),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn unit(names: &[&str]) -> Vec<ChannelRange> {
        names
            .iter()
            .map(|&n| ChannelRange::new(n, 0.0, 1.0))
            .collect()
    }

    fn spec(groups: Vec<TilingGroup>, bias: bool) -> FeatureSpec {
        FeatureSpec {
            groups,
            pass_through: vec![],
            bias,
        }
    }

    fn indices(f: &FeatureFunction, channels: &[f64], predictions: &[f64]) -> Vec<u32> {
        let mut out = SparseVec::zeros(0);
        f.encode(channels, predictions, &mut out).unwrap();
        assert_eq!(out.len(), f.n());
        out.indices().to_vec()
    }

    #[test]
    fn one_dimension_four_intervals_two_tilings() {
        // cells = 4 · 2 = 8, cell q = floor(8u); tiling k: interval min((q + k) div 2, 3);
        // tiling 0 holds indices 0..4, tiling 1 holds 4..8.
        let f = spec(vec![TilingGroup::new(["x"], 4, 2)], false)
            .build(&unit(&["x"]), &[])
            .unwrap();
        assert_eq!(f.n(), 8);
        assert_eq!(f.active_count(), Some(2));
        let cases = [
            (0.0, [0, 4]),  // u·4 = 0.0; +0.5 → 0
            (0.2, [0, 5]),  // 0.8 → 0; 1.3 → 1
            (0.3, [1, 5]),  // 1.2 → 1; 1.7 → 1
            (0.7, [2, 7]),  // 2.8 → 2; 3.3 → 3
            (0.75, [3, 7]), // 3.0 → 3; 3.5 → 3
            (0.9, [3, 7]),  // 3.6 → 3; 4.1 → clamped to 3
            (1.0, [3, 7]),
        ];
        for (x, want) in cases {
            assert_eq!(indices(&f, &[x], &[]), want, "reading {x}");
        }
    }

    #[test]
    fn readings_are_clamped_into_the_range() {
        let legend = [ChannelRange::new("x", -1.0, 1.0)];
        let f = spec(vec![TilingGroup::new(["x"], 4, 2)], true)
            .build(&legend, &[])
            .unwrap();
        assert_eq!(f.n(), 9);
        assert_eq!(indices(&f, &[-1.0], &[]), [0, 4, 8]);
        assert_eq!(indices(&f, &[-50.0], &[]), [0, 4, 8]);
        assert_eq!(indices(&f, &[1.0], &[]), [3, 7, 8]);
        assert_eq!(indices(&f, &[1e300], &[]), [3, 7, 8]);
        // The middle of [-1, 1]: u = 0.5, cell 4 → intervals 2 and (4 + 1) div 2 = 2.
        assert_eq!(indices(&f, &[0.0], &[]), [2, 6, 8]);
    }

    #[test]
    fn two_dimensions() {
        // 2 intervals × 2 tilings per input: cells = 4; tile = 2·i_a + i_b; tilings at 0 and 4.
        let f = spec(vec![TilingGroup::new(["a", "b"], 2, 2)], false)
            .build(&unit(&["a", "b"]), &[])
            .unwrap();
        assert_eq!(f.n(), 8);
        // q = (0, 2): tiling 0 → (0, 1) = 1; tiling 1 → (0, 1) = 1.
        assert_eq!(indices(&f, &[0.1, 0.6], &[]), [1, 5]);
        // q = (1, 3): tiling 0 → (0, 1) = 1; tiling 1 → (1, min(2, 1)) = 3.
        assert_eq!(indices(&f, &[0.4, 0.9], &[]), [1, 7]);
        // q = (3, 0): tiling 0 → (1, 0) = 2; tiling 1 → (1, 0) = 2.
        assert_eq!(indices(&f, &[0.9, 0.1], &[]), [2, 6]);
        assert_eq!(
            f.describe(7).unwrap(),
            "group 0 (a×b, 2 intervals × 2 tilings): tiling 1, tile [1, 1]"
        );
    }

    #[test]
    fn blocks_follow_each_other() {
        let f = FeatureSpec {
            groups: vec![
                TilingGroup::new(["x"], 4, 2),
                TilingGroup::new(["a", "b"], 2, 2),
            ],
            pass_through: vec![PassThrough {
                channels: vec!["flag".into()],
                kind: PassThroughKind::Binary,
            }],
            bias: true,
        }
        .build(&unit(&["x", "a", "b", "flag"]), &[])
        .unwrap();
        assert_eq!(f.n(), 8 + 8 + 1 + 1);
        assert_eq!(f.active_count(), None);
        assert_eq!(
            indices(&f, &[0.2, 0.1, 0.6, 1.0], &[]),
            [0, 5, 8 + 1, 8 + 5, 16, 17]
        );
        assert_eq!(
            indices(&f, &[0.2, 0.1, 0.6, 0.0], &[]),
            [0, 5, 8 + 1, 8 + 5, 17]
        );
        assert_eq!(f.describe(16).unwrap(), "pass-through binary `flag`");
        assert_eq!(f.describe(17).unwrap(), "bias");
        assert_eq!(f.describe(18), None);
        assert!(f.describe(9).unwrap().starts_with("group 1 (a×b"));
    }

    #[test]
    fn pass_through_binary_and_real() {
        let f = FeatureSpec {
            groups: vec![],
            pass_through: vec![
                PassThrough {
                    channels: vec!["p".into(), "q".into()],
                    kind: PassThroughKind::Binary,
                },
                PassThrough {
                    channels: vec!["p".into(), "q".into()],
                    kind: PassThroughKind::Real,
                },
            ],
            bias: false,
        }
        .build(&unit(&["p", "q"]), &[])
        .unwrap();
        assert_eq!(f.n(), 4);
        let mut out = SparseVec::zeros(0);
        f.encode(&[0.0, -2.5], &[], &mut out).unwrap();
        assert_eq!(out.indices(), [1, 3]);
        assert_eq!(out.values(), [1.0, -2.5]);
        f.encode(&[-0.0, 0.0], &[], &mut out).unwrap();
        assert_eq!(out.nnz(), 0);
        assert_eq!(out.len(), 4);
    }

    #[test]
    fn predictions_can_be_tile_coded() {
        let spec = FeatureSpec {
            groups: vec![
                TilingGroup::new(["prediction:light-soon"], 5, 1),
                TilingGroup::new(["x", "prediction:light-soon"], 2, 1),
            ],
            pass_through: vec![],
            bias: true,
        };
        assert_eq!(spec.prediction_inputs(), ["light-soon"]);
        let predictions = [
            ChannelRange::new("unused", 0.0, 1.0),
            ChannelRange::new("light-soon", 0.0, 10.0),
        ];
        let f = spec.build(&unit(&["x"]), &predictions).unwrap();
        assert_eq!(f.n(), 5 + 4 + 1);
        // 4.9 / 10 · 5 = 2.45 → interval 2; then (x = 0.9 → 1, p → 0): tile 2.
        assert_eq!(indices(&f, &[0.9], &[f64::NAN, 4.9]), [2, 5 + 2, 9]);
        let err = f.encode(&[0.9], &[0.0, f64::INFINITY], &mut SparseVec::zeros(0));
        assert_eq!(
            err,
            Err(HordeError::NonFiniteReading {
                channel: "prediction:light-soon".into(),
                value: f64::INFINITY
            })
        );
    }

    #[test]
    fn unknown_names_list_what_is_known() {
        let spec = spec(vec![TilingGroup::new(["Light9"], 4, 1)], true);
        let err = spec
            .build(
                &unit(&["Light0", "Light1"]),
                &[ChannelRange::new("d", 0.0, 1.0)],
            )
            .unwrap_err();
        assert_eq!(
            err,
            HordeError::UnknownChannel {
                name: "Light9".into(),
                known: "Light0, Light1, prediction:d".into()
            }
        );
        // A prediction is not a channel, and the other way round.
        let p = FeatureSpec {
            groups: vec![TilingGroup::new(["prediction:Light0"], 4, 1)],
            pass_through: vec![],
            bias: false,
        };
        assert!(matches!(
            p.build(&unit(&["Light0"]), &[]),
            Err(HordeError::UnknownChannel { name,.. }) if name == "prediction:Light0"
        ));
    }

    #[test]
    fn non_finite_readings_are_errors() {
        let f = spec(vec![TilingGroup::new(["x"], 4, 2)], true)
            .build(&unit(&["unused", "x"]), &[])
            .unwrap();
        let mut out = SparseVec::zeros(0);
        // A channel the spec does not use may read anything.
        f.encode(&[f64::NAN, 0.5], &[], &mut out).unwrap();
        let err = f.encode(&[0.0, f64::NAN], &[], &mut out).unwrap_err();
        assert!(
            matches!(&err, HordeError::NonFiniteReading { channel, value }
                if channel == "x" && value.is_nan())
        );
        assert_eq!(out.nnz(), 0);
        assert_eq!(
            f.encode(&[0.0, f64::NEG_INFINITY], &[], &mut out),
            Err(HordeError::NonFiniteReading {
                channel: "x".into(),
                value: f64::NEG_INFINITY
            })
        );
        assert!(matches!(
            f.encode(&[0.5], &[], &mut out),
            Err(HordeError::DimensionMismatch(_))
        ));
    }

    #[test]
    fn bad_shapes_and_ranges_are_errors() {
        let legend = unit(&["x", "y"]);
        let invalid = |group: TilingGroup| match spec(vec![group], true).build(&legend, &[]) {
            Err(HordeError::InvalidTiling(message)) => message,
            other => panic!("expected InvalidTiling, got {other:?}"),
        };
        assert!(invalid(TilingGroup::new(["x"], 0, 4)).contains("intervals = 0"));
        assert!(invalid(TilingGroup::new(["x"], 4, 0)).contains("tilings = 0"));
        assert!(invalid(TilingGroup::new(Vec::<String>::new(), 4, 4)).contains("no inputs"));
        assert!(invalid(TilingGroup::new(["x", "y"], 1 << 16, 2)).contains("65536^2"));

        for (min, max) in [
            (1.0, 1.0),
            (2.0, 1.0),
            (f64::NAN, 1.0),
            (0.0, f64::INFINITY),
        ] {
            let legend = [ChannelRange::new("x", min, max)];
            let err = spec(vec![TilingGroup::new(["x"], 4, 1)], true)
                .build(&legend, &[])
                .unwrap_err();
            assert!(
                matches!(&err, HordeError::InvalidTiling(m) if m.contains("range")),
                "{err}"
            );
        }
        // A pass-through channel needs no range.
        let legend = [ChannelRange::new("x", f64::NAN, f64::NAN)];
        let pass = FeatureSpec {
            groups: vec![],
            pass_through: vec![PassThrough {
                channels: vec!["x".into()],
                kind: PassThroughKind::Real,
            }],
            bias: false,
        };
        assert_eq!(pass.build(&legend, &[]).unwrap().n(), 1);

        assert!(matches!(
            spec(vec![], false).build(&legend, &[]),
            Err(HordeError::InvalidTiling(m)) if m.contains("no features")
        ));
        let twice = [
            ChannelRange::new("x", 0.0, 1.0),
            ChannelRange::new("x", 0.0, 2.0),
        ];
        assert!(matches!(
            spec(vec![TilingGroup::new(["x"], 4, 1)], true).build(&twice, &[]),
            Err(HordeError::InvalidTiling(m)) if m.contains("`x` is listed twice")
        ));
    }

    #[test]
    fn too_many_features_in_all_is_an_error() {
        // Each group fits in u32 on its own; together they do not.
        let big = TilingGroup::new(["x", "x"], 1 << 15, 2);
        assert!(matches!(
            spec(vec![big.clone(), big], true).build(&unit(&["x"]), &[]),
            Err(HordeError::InvalidTiling(m)) if m.contains("u32::MAX")
        ));
    }
}

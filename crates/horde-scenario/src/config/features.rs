//! `[features]`: a preset or an explicit feature spec (tile-coded groups, pass-through channels,
//! a bias, camera bins), with other demons' predictions as inputs (`prediction:NAME`).

use std::collections::HashMap;
use std::ops::Range;

use serde::Deserialize;
use toml::Spanned;

use super::super::error::Problem;
use super::{DemonSpec, channel_ranges};
use super::{Result2, Validator};
use horde_core::features::{
    self, ChannelRange, FeatureSpec, PREDICTION_PREFIX, PassThrough, TilingGroup,
};
use horde_core::{DemonId, HordeError};
use horde_robot::Legend;

/// A demon's prediction fed back as a feature input (`prediction:NAME`).
#[derive(Clone, Debug)]
pub struct PredictionInput {
    pub demon: DemonId,
    pub range: ChannelRange,
}

/// A feature input name waiting for the demons to be known.
pub(super) struct PendingPrediction {
    pub demon: String,
    pub span: Range<usize>,
}

impl Validator<'_> {
    /// The feature spec, the `prediction:NAME` inputs to resolve once the demons are known, and
    /// the ranges given for them.
    #[allow(clippy::type_complexity)]
    pub(super) fn features(
        &self,
        raw: &Spanned<RawFeatures>,
        legend: &Legend,
    ) -> Result2<(FeatureSpec, Vec<PendingPrediction>, Vec<(String, f64, f64)>)> {
        let f = raw.get_ref();
        let mut pending = Vec::new();
        let mut check_input = |name: &Spanned<String>| -> Result2<()> {
            if let Some(demon) = name.get_ref().strip_prefix(PREDICTION_PREFIX) {
                pending.push(PendingPrediction {
                    demon: demon.to_owned(),
                    span: name.span(),
                });
                Ok(())
            } else {
                self.channel(name, legend).map(|_| ())
            }
        };
        let mut spec = if let Some(preset) = &f.preset {
            self.preset(f, preset, legend)?
        } else {
            let mut groups = Vec::new();
            for g in f.groups.iter().flatten() {
                let g = g.get_ref();
                for input in &g.inputs {
                    check_input(input)?;
                }
                let positive =
                    |key: &str, v: &Spanned<i64>| self.at_least_one(key, v).map(|n| n as usize);
                groups.push(TilingGroup::new(
                    g.inputs.iter().map(|i| i.get_ref().clone()),
                    positive("intervals", &g.intervals)?,
                    positive("tilings", &g.tilings)?,
                ));
            }
            let mut pass_through = Vec::new();
            for p in f.pass_through.iter().flatten() {
                let p = p.get_ref();
                for c in &p.channels {
                    check_input(c)?;
                }
                pass_through.push(PassThrough {
                    channels: p.channels.iter().map(|c| c.get_ref().clone()).collect(),
                    kind: p.kind,
                });
            }
            FeatureSpec {
                groups,
                pass_through,
                bias: f.bias.unwrap_or(true),
            }
        };
        if let Some(bins) = &f.camera_bins {
            self.camera_bins(bins, legend, &mut spec)?;
        }
        let mut ranges = Vec::new();
        for r in f.prediction_ranges.iter().flatten() {
            let r = r.get_ref();
            let (lo, hi) = (*r.min.get_ref(), *r.max.get_ref());
            if !(lo.is_finite() && hi.is_finite() && lo < hi) {
                return Err(self.err(
                    r.min.span(),
                    format!("range [{lo}, {hi}] is not allowed: min and max must be finite with min < max"),
                ));
            }
            ranges.push((r.demon.get_ref().clone(), lo, hi));
        }
        Ok((spec, pending, ranges))
    }

    /// A feature preset, which stands for the whole spec and reads channels of the robot.
    fn preset(
        &self,
        f: &RawFeatures,
        preset: &Spanned<String>,
        legend: &Legend,
    ) -> Result2<FeatureSpec> {
        let explicit = f.groups.is_some() || f.pass_through.is_some() || f.bias.is_some();
        if explicit {
            return Err(self.err(
                preset.span(),
                "`preset` stands for a whole feature spec: give either `preset` or \
                 `groups`/`pass_through`/`bias`, not both",
            ));
        }
        let spec = features::preset(preset.get_ref()).ok_or_else(|| {
            self.err(
                preset.span(),
                format!(
                    "unknown feature preset `{}`: allowed: {}",
                    preset.get_ref(),
                    features::PRESETS.join(", ")
                ),
            )
        })?;
        if let Err(HordeError::UnknownChannel { name, .. }) =
            spec.build(&channel_ranges(legend), &[])
        {
            return Err(self.err(
                preset.span(),
                format!(
                    "preset `{}` reads channel `{name}`, which this robot does not have (its \
                     channels: {})",
                    preset.get_ref(),
                    legend.names().collect::<Vec<_>>().join(", ")
                ),
            ));
        }
        Ok(spec)
    }

    /// `camera_bins`: one tiling of `bins` intervals per camera pixel channel.
    fn camera_bins(
        &self,
        bins: &Spanned<i64>,
        legend: &Legend,
        spec: &mut FeatureSpec,
    ) -> Result2<()> {
        let b = usize::try_from(*bins.get_ref())
            .ok()
            .filter(|b| (2..=256).contains(b))
            .ok_or_else(|| {
                self.err(
                    bins.span(),
                    Problem::not_allowed(
                        "camera_bins",
                        bins.get_ref(),
                        "it must lie in 2..=256 (the thesis \
                         uses 16)",
                    ),
                )
            })?;
        let pixels: Vec<&str> = legend
            .names()
            .filter(|n| n.starts_with("Camera."))
            .collect();
        if pixels.is_empty() {
            return Err(self.err(
                bins.span(),
                "`camera_bins` bins the camera's pixel channels, and this robot has none: add \
                 `[robot.camera]` with `pixels = N`",
            ));
        }
        for name in pixels {
            spec.groups.push(TilingGroup::new([name.to_owned()], b, 1));
        }
        Ok(())
    }
}

impl Validator<'_> {
    /// The `prediction:NAME` inputs of the features, now that the demons are known, each with
    /// the range `[[features.prediction_ranges]]` gives it.
    pub(super) fn prediction_inputs(
        &self,
        pending: &[PendingPrediction],
        ranges: &[(String, f64, f64)],
        demons: &[DemonSpec],
    ) -> Result2<Vec<PredictionInput>> {
        let by_name: HashMap<&str, usize> = demons
            .iter()
            .enumerate()
            .map(|(i, d)| (d.name.as_str(), i))
            .collect();
        let mut inputs: Vec<PredictionInput> = Vec::new();
        for p in pending {
            let Some(&id) = by_name.get(p.demon.as_str()) else {
                return Err(self.err(
                    p.span.clone(),
                    format!(
                        "feature input `{PREDICTION_PREFIX}{}` names no demon of this scenario",
                        p.demon
                    ),
                ));
            };
            if inputs.iter().any(|q| q.demon.0 == id) {
                continue;
            }
            let Some(&(_, min, max)) = ranges.iter().find(|r| r.0 == p.demon) else {
                return Err(self.err(
                    p.span.clone(),
                    format!(
                        "feature input `{PREDICTION_PREFIX}{}` needs a range: add \
                         `[[features.prediction_ranges]]` with `demon = \"{}\"`, `min` and `max`",
                        p.demon, p.demon
                    ),
                ));
            };
            inputs.push(PredictionInput {
                demon: DemonId(id),
                range: ChannelRange::new(p.demon.clone(), min, max),
            });
        }
        Ok(inputs)
    }
}

/// `[features]`: a preset, or an explicit feature spec.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawFeatures {
    pub preset: Option<Spanned<String>>,
    pub groups: Option<Vec<Spanned<RawGroup>>>,
    pub pass_through: Option<Vec<Spanned<RawPassThrough>>>,
    pub bias: Option<bool>,
    /// The range of every `prediction:NAME` input, by demon name.
    pub prediction_ranges: Option<Vec<Spanned<RawPredictionRange>>>,
    /// Bin each camera pixel channel (`[robot.camera]`) into this many one-hot tiles: one
    /// tiling of this many intervals per channel (thesis §9.2: 16).
    pub camera_bins: Option<Spanned<i64>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawGroup {
    pub inputs: Vec<Spanned<String>>,
    pub intervals: Spanned<i64>,
    pub tilings: Spanned<i64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawPassThrough {
    pub channels: Vec<Spanned<String>>,
    pub kind: horde_core::features::PassThroughKind,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawPredictionRange {
    pub demon: Spanned<String>,
    pub min: Spanned<f64>,
    pub max: Spanned<f64>,
}

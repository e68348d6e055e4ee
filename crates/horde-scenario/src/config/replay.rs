//! `kind = "replay"`: a recorded log as the robot, with its legend (a `robot.json`, an inline
//! one, or inferred from the log), its actions and its recorded behaviour probabilities.

use std::ops::Range;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use serde::Deserialize;
use toml::Spanned;

use super::super::log::{LogData, ReadOptions};
use super::super::robots::{LegendSource, Replay, RobotSpec, SimulatedKind};
use super::robot::{RawRobot, ResolvedRobot};
use super::{Result2, Validator};
use horde_robot::{
    ActionSet, ChannelKind, ChannelSpec, Command, Legend, create_actions, create_legend,
    critterbot_actions, critterbot_legend,
};

impl Validator<'_> {
    /// `kind = "replay"`: the log at `path` (`log_span`: where the scenario names it) as the
    /// robot, with `simulated`'s legend and actions when it is a simulated robot's log.
    pub(super) fn replay(
        &self,
        raw: &Spanned<RawRobot>,
        path: PathBuf,
        log_span: Option<Range<usize>>,
        control_period: Option<&Spanned<f64>>,
        simulated: Option<SimulatedKind>,
    ) -> Result2<ResolvedRobot> {
        let r = raw.get_ref();
        let at = log_span.clone().unwrap_or(r.kind.span());
        let (log, period) = self.replay_log(r, &path, &at, control_period)?;
        let (legend, file_actions, source) =
            self.replay_legend(r, &path, &at, &log, period, simulated)?;
        let mut columns = Vec::with_capacity(legend.len());
        for name in legend.names() {
            columns.push(log.channel_index(name).ok_or_else(|| {
                self.err(
                    at.clone(),
                    format!(
                        "log `{}` has no column `{name}`, which its legend lists",
                        path.display()
                    ),
                )
            })?);
        }
        let actions = self.replay_actions(r, &at, file_actions, &log, simulated)?;
        let recorded_actions = self.recorded_actions(&path, &at, &log, &actions)?;
        let recorded_mu = log.mu.clone();
        let replay = Replay {
            log,
            legend: legend.clone(),
            actions: actions.clone(),
            legend_source: source,
            columns,
            recorded_actions,
            recorded_mu,
        };
        Ok((RobotSpec::Replay(Arc::new(replay)), legend, actions, period))
    }

    /// The log, read and checked, and its period (the median step of its time column).
    fn replay_log(
        &self,
        r: &RawRobot,
        path: &Path,
        at: &Range<usize>,
        control_period: Option<&Spanned<f64>>,
    ) -> Result2<(LogData, f64)> {
        let options = ReadOptions {
            time_column: r
                .time_column
                .as_ref()
                .map_or(super::log::TIME_COLUMN.to_owned(), |t| t.get_ref().clone()),
            action_column: r.action_column.as_ref().map(|a| a.get_ref().clone()),
            mu_column: r.mu_column.as_ref().map(|a| a.get_ref().clone()),
            keep_predictions: false,
        };
        let log = LogData::read(path, &options).map_err(|e| {
            self.err(
                at.clone(),
                format!(
                    "{e} (`log` must name a readable CSV with a header line, relative to the \
                     scenario's folder)"
                ),
            )
        })?;
        if log.len() < 2 {
            return Err(self.err(
                at.clone(),
                format!(
                    "log `{}` has {} full rows: a replay needs at least 2",
                    path.display(),
                    log.len()
                ),
            ));
        }
        if let Some(t) = &log.truncated {
            tracing::warn!(
                "{}:{}: the last line is cut short ({} bytes, no line end: a killed run?); it is \
                 left out, and the {} full rows before it are replayed",
                path.display(),
                t.line,
                t.bytes,
                log.len()
            );
        }
        if let Some(first) = log.non_finite.first() {
            tracing::warn!(
                "{}:{}: channel `{}` reads {} ({} non-finite readings in the log); a run stops \
                 there if a feature or a question reads it",
                path.display(),
                first.line,
                first.column,
                first.value,
                log.non_finite_count
            );
        }
        let period = log.median_period().unwrap_or(0.0);
        if !(period.is_finite() && period > 0.0) {
            return Err(self.err(
                at.clone(),
                format!(
                    "log `{}`: the time column does not advance (median step {period} s): each row \
                     is one tick, with its time in seconds",
                    path.display()
                ),
            ));
        }
        if let Some(p) = control_period {
            let v = *p.get_ref();
            if v.is_nan() || (v - period).abs() > 1e-6 * period.max(v.abs()) {
                return Err(self.err(
                    p.span(),
                    format!(
                        "`control_period` = {v} s does not match the log, whose rows are {period} \
                         s apart: a replay runs at its log's period (leave `control_period` out)"
                    ),
                ));
            }
        }
        Ok((log, period))
    }

    /// The legend and actions: a legend file's (a `robot.json`, or one beside the log), the
    /// simulated robot's, the scenario's inline channels, or inferred from the log.
    fn replay_legend(
        &self,
        r: &RawRobot,
        path: &Path,
        at: &Range<usize>,
        log: &LogData,
        period: f64,
        simulated: Option<SimulatedKind>,
    ) -> Result2<(Legend, Option<ActionSet>, LegendSource)> {
        let beside = path.parent().map(|d| d.join("robot.json"));
        let file: Option<(PathBuf, Option<Range<usize>>)> = match &r.legend {
            Some(l) if self.overrides.replay_log.is_none() => {
                Some((self.base_dir.join(l.get_ref()), Some(l.span())))
            }
            _ => beside.filter(|b| b.is_file()).map(|b| (b, None)),
        };
        if let (Some((file, span)), true) = (
            &file,
            self.overrides.replay_log.is_some() || r.channels.is_none(),
        ) {
            let at = span.clone().unwrap_or(at.clone());
            return self.legend_file(file, &at);
        }
        if let Some(kind) = simulated {
            let legend = match kind {
                SimulatedKind::Critterbot => critterbot_legend(),
                SimulatedKind::Create => create_legend(),
            };
            return Ok((legend, None, LegendSource::Robot(kind.name().to_owned())));
        }
        if let Some(channels) = &r.channels {
            let legend = self.inline_legend(channels, log, period)?;
            return Ok((legend, None, LegendSource::Scenario));
        }
        let mut specs = Vec::with_capacity(log.channel_names.len());
        for (i, name) in log.channel_names.iter().enumerate() {
            let (lo, hi) = log.observed_range(i).unwrap_or((0.0, 1.0));
            let (lo, hi) = if lo < hi {
                (lo, hi)
            } else {
                (lo - 0.5, hi + 0.5)
            };
            specs.push(ChannelSpec::continuous(name.clone(), "", lo, hi));
        }
        let legend = Legend::new(
            simulated.map_or("replay", SimulatedKind::name),
            specs,
            period,
        )
        .map_err(|e| {
            self.err(
                at.clone(),
                format!("cannot infer a legend from log `{}`: {e}", path.display()),
            )
        })?;
        Ok((legend, None, LegendSource::Inferred))
    }

    /// A legend file: a `robot.json` (`{"legend": …, "actions": …}`) or a bare legend.
    fn legend_file(
        &self,
        file: &Path,
        at: &Range<usize>,
    ) -> Result2<(Legend, Option<ActionSet>, LegendSource)> {
        let text = std::fs::read_to_string(file).map_err(|e| {
            self.err(
                at.clone(),
                format!("cannot read legend `{}`: {e}", file.display()),
            )
        })?;
        let robot: RobotFile = serde_json::from_str::<RobotFile>(&text)
            .or_else(|_| {
                serde_json::from_str::<Legend>(&text).map(|legend| RobotFile {
                    legend,
                    actions: None,
                })
            })
            .map_err(|e| {
                self.err(
                    at.clone(),
                    format!(
                        "legend `{}` is neither a robot.json (`{{\"legend\": …, \"actions\": …}}`) \
                         nor a legend: {e}",
                        file.display()
                    ),
                )
            })?;
        Ok((
            robot.legend,
            robot.actions,
            LegendSource::File(file.to_owned()),
        ))
    }

    /// The scenario's inline `channels`, each a column of the log.
    fn inline_legend(
        &self,
        channels: &[Spanned<RawChannel>],
        log: &LogData,
        period: f64,
    ) -> Result2<Legend> {
        let mut specs = Vec::with_capacity(channels.len());
        for c in channels {
            let c = c.get_ref();
            let kind = c
                .kind
                .as_ref()
                .map_or(ChannelKind::Continuous, |k| *k.get_ref());
            let spec = ChannelSpec::new(
                c.name.get_ref().clone(),
                c.unit.clone(),
                *c.min.get_ref(),
                *c.max.get_ref(),
                kind,
            );
            let reserved = [
                super::log::TIME_COLUMN,
                super::log::ACTION_COLUMN,
                super::log::MU_COLUMN,
            ];
            if reserved.contains(&spec.name.as_str())
                || spec.name.starts_with(super::log::PREDICTION_COLUMN_PREFIX)
            {
                return Err(self.err(
                    c.name.span(),
                    format!(
                        "channel name `{}` is reserved for a run log's own columns (`time`, \
                         `action`, `mu`, `pred:NAME`)",
                        spec.name
                    ),
                ));
            }
            if log.channel_index(&spec.name).is_none() {
                return Err(self.err(
                    c.name.span(),
                    format!(
                        "the log has no column `{}` (its channel columns: {})",
                        spec.name,
                        log.channel_names.join(", ")
                    ),
                ));
            }
            if let Err(e) = Legend::new("replay", vec![spec.clone()], period) {
                return Err(self.err(c.min.span(), format!("invalid channel: {e}")));
            }
            specs.push(spec);
        }
        let legend = Legend::new("replay", specs, period)
            .map_err(|e| self.err(channels[0].span(), format!("invalid channels: {e}")))?;
        Ok(legend)
    }

    /// The actions: the scenario's list, a robot.json's (which wins for a run's log given on
    /// the command line), a simulated robot's own, or else the log's action column.
    fn replay_actions(
        &self,
        r: &RawRobot,
        at: &Range<usize>,
        file_actions: Option<ActionSet>,
        log: &LogData,
        simulated: Option<SimulatedKind>,
    ) -> Result2<ActionSet> {
        let placeholder = || Command::Voltages(Vec::new());
        let listed = match &r.actions {
            Some(list) => {
                let names: Vec<String> = list.iter().map(|a| a.get_ref().clone()).collect();
                Some(
                    ActionSet::new(names.clone(), names.iter().map(|_| placeholder()).collect())
                        .map_err(|e| self.err(list[0].span(), format!("invalid `actions`: {e}")))?,
                )
            }
            None => None,
        };
        let own = simulated.map(|k| match k {
            SimulatedKind::Critterbot => critterbot_actions(),
            SimulatedKind::Create => create_actions(),
        });
        let chosen = if self.overrides.replay_log.is_some() {
            file_actions.or(listed).or(own)
        } else {
            listed.or(file_actions).or(own)
        };
        Ok(if let Some(actions) = chosen {
            actions
        } else if let Some(recorded) = &log.actions {
            let mut names: Vec<String> = Vec::new();
            for a in recorded.iter().filter(|a| !a.is_empty()) {
                if !names.contains(a) {
                    names.push(a.clone());
                }
            }
            ActionSet::new(names.clone(), names.iter().map(|_| placeholder()).collect())
                .map_err(|e| self.err(at.clone(), format!("invalid actions in the log: {e}")))?
        } else {
            ActionSet::from_pairs([("none", placeholder())]).expect("a valid action set")
        })
    }

    /// The index of each row's recorded action (0 where a row records none), once the log's
    /// behaviour probabilities are checked.
    fn recorded_actions(
        &self,
        path: &Path,
        at: &Range<usize>,
        log: &LogData,
        actions: &ActionSet,
    ) -> Result2<Vec<usize>> {
        let recorded_actions = match &log.actions {
            Some(recorded) => {
                let mut indices = Vec::with_capacity(recorded.len());
                for (row, a) in recorded.iter().enumerate() {
                    if a.is_empty() {
                        indices.push(0);
                        continue;
                    }
                    indices.push(actions.index_of(a).ok_or_else(|| {
                        self.err(
                            at.clone(),
                            format!(
                                "{}:{}: the log records action `{a}`, which is not one of the \
                                 robot's actions ({})",
                                path.display(),
                                log.line(row),
                                actions.names().join(", ")
                            ),
                        )
                    })?);
                }
                indices
            }
            None => vec![0; log.len()],
        };
        if let Some(mu) = &log.mu
            && let Some(row) = (0..log.len() - 1).find(|&t| !(mu[t] > 0.0 && mu[t] <= 1.0))
        {
            return Err(self.err(
                at.clone(),
                format!(
                    "{}:{}: mu = {} is not a probability in (0, 1]",
                    path.display(),
                    log.line(row),
                    mu[row]
                ),
            ));
        }
        Ok(recorded_actions)
    }
}

/// A run directory's `robot.json`: the legend and actions a log was recorded with.
#[derive(Debug, serde::Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotFile {
    pub legend: Legend,
    pub actions: Option<ActionSet>,
}

/// One channel of an inline legend.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawChannel {
    pub name: Spanned<String>,
    #[serde(default)]
    pub unit: String,
    pub min: Spanned<f64>,
    pub max: Spanned<f64>,
    pub kind: Option<Spanned<horde_robot::ChannelKind>>,
}

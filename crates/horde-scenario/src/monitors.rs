//! The demons' own monitors over a run: RUPEE (thesis §8, an online estimate of each demon's
//! RMSPBE) and UDE (§9.1, its unexpected error), recorded every `[record] monitors_every` ticks
//! into `monitors.csv`, drawn as `rupee.png` and `ude.png`, summarised in `summary.json`
//! (`"monitors"`), and judged by `[checks.monitor_event]`: a monitor that falls, jumps at an
//! event and falls again (§8.4.2–8.4.3: RUPEE when every weight is negated; §9.2: the rotation
//! demon's UDE when a load is put on the Create). `[checks.action_after_event]` compares how often
//! the behaviour chose an action just after an event and just before it (§9.2, Fig. 9.6).

use std::io::{BufWriter, Write};
use std::path::Path;

use plotters::style::RGBColor;
use serde::{Deserialize, Serialize};

use super::config::{EventKind, Scenario, WorldEvent};
use super::error::RunError;
use super::log::format_number;
use super::plot::{Curve, PALETTE, Panel, draw};
use super::report::{CheckResult, median};
use horde_core::{DemonId, Horde};

/// `[record] monitors_every`, resolved.
#[derive(Clone, Debug, PartialEq)]
pub struct MonitorRecord {
    /// A row every this many ticks.
    pub every: u64,
    /// At most this many monitored demons (evenly spaced) get their own columns.
    pub shown: usize,
}

/// Which monitor.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MonitorKind {
    /// RUPEE_vec (`rupee = true` on a demon).
    Rupee,
    /// UDE (`ude = true`).
    Ude,
}

impl MonitorKind {
    /// Its name in scenario files and reports.
    pub fn name(self) -> &'static str {
        match self {
            MonitorKind::Rupee => "rupee",
            MonitorKind::Ude => "ude",
        }
    }
}

/// What a monitor check follows: a statistic over the monitored demons, or one demon.
#[derive(Clone, Debug, PartialEq)]
pub enum MonitorOf {
    Median,
    Mean,
    /// A demon, by its index in the scenario.
    Demon(usize),
}

/// `[checks.monitor_event]`, resolved.
#[derive(Clone, Debug, PartialEq)]
pub struct MonitorEventCheck {
    pub monitor: MonitorKind,
    pub of: MonitorOf,
    /// `median`, `mean` or the demon's name.
    pub of_name: String,
    /// The event's name and its tick.
    pub event: String,
    pub event_tick: u64,
    /// Ticks compared on each side of the event.
    pub window: u64,
    pub falls_by_at_least: Option<f64>,
    pub jumps_by_at_least: Option<f64>,
}

/// `[checks.action_after_event]`, resolved.
#[derive(Clone, Debug, PartialEq)]
pub struct ActionEventCheck {
    pub action: usize,
    pub action_name: String,
    pub event: String,
    pub event_tick: u64,
    /// Ticks compared after the event, and before it.
    pub window: u64,
    pub window_before: u64,
    pub ratio_at_least: Option<f64>,
    /// The stretch after the event while a demon's UDE is high.
    pub while_above: Option<WhileAboveCheck>,
}

/// `[checks.action_after_event]`'s `while_ude_of`, resolved.
#[derive(Clone, Debug, PartialEq)]
pub struct WhileAboveCheck {
    /// The demon (its index in the scenario) and its name.
    pub demon: usize,
    pub demon_name: String,
    pub above: f64,
    /// Ticks the run of the action must last.
    pub run_at_least: u64,
}

/// The name of an event in scenario files.
pub fn event_name(kind: &EventKind) -> &'static str {
    match kind {
        EventKind::NegateWeights => "negate_weights",
        EventKind::World(w) => match w {
            WorldEvent::LampOff => "lamp_off",
            WorldEvent::LampOn => "lamp_on",
            WorldEvent::AddLoad => "add_load",
            WorldEvent::RemoveLoad => "remove_load",
            WorldEvent::ChangeFloor(_) => "change_floor",
            WorldEvent::ReplaceBattery => "replace_battery",
        },
    }
}

/// A monitor around an event, as measured on the run (`summary.json`, `"monitors"."event"`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MonitorEvent {
    pub monitor: MonitorKind,
    /// `median`, `mean` or a demon's name.
    pub of: String,
    pub event: String,
    pub event_tick: u64,
    pub window: u64,
    /// The largest value recorded before the last window before the event.
    pub peak_before: Option<f64>,
    /// The mean over the window just before the event.
    pub before: Option<f64>,
    /// The largest value in the window just after the event.
    pub peak_after: Option<f64>,
    /// The mean over the last window of the run.
    pub end: Option<f64>,
    /// `before / peak_before`, `peak_after / before`, `end / peak_after`.
    pub before_over_peak: Option<f64>,
    pub jump: Option<f64>,
    pub end_over_peak: Option<f64>,
}

/// The median and mean of each monitor at one recorded tick.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MonitorLevels {
    pub tick: u64,
    pub rupee_median: Option<f64>,
    pub rupee_mean: Option<f64>,
    pub ude_median: Option<f64>,
    pub ude_mean: Option<f64>,
}

/// `summary.json`'s `"monitors"`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MonitorSummary {
    /// A row of `monitors.csv` every this many ticks.
    pub every: u64,
    /// How many demons are monitored by RUPEE_vec and by UDE.
    pub rupee_demons: usize,
    pub ude_demons: usize,
    /// Wall-clock milliseconds per tick of the whole run (learning, monitors, simulation).
    pub ms_per_tick: f64,
    /// The medians and means over the monitored demons in the first and the last row.
    pub first: Option<MonitorLevels>,
    pub last: Option<MonitorLevels>,
    /// `[checks.monitor_event]`'s measurements.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub event: Option<MonitorEvent>,
}

/// `summary.json`'s `"action_event"`: how often an action was chosen around an event.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ActionEvent {
    pub action: String,
    pub event: String,
    pub event_tick: u64,
    pub window: u64,
    pub window_before: u64,
    /// The fraction of the `window_before` ticks before the event, and of the `window` ticks
    /// after it, that chose `action`.
    pub fraction_before: f64,
    pub fraction_after: f64,
    /// `fraction_after / fraction_before` (with at least one tick counted before).
    pub ratio: f64,
    /// The longest runs of consecutive ticks choosing `action` in each window (thesis §9.2:
    /// "an extended counter-clockwise rotation").
    pub longest_run_before: usize,
    pub longest_run_after: usize,
    /// With `while_ude_of`: the stretch after the event while that demon's UDE is high.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub while_above: Option<WhileAbove>,
}

/// `summary.json`'s `"action_event"."while_above"`: the first tick at or after the event on
/// which the demon's UDE reached `above` (`reached`, in ticks after the event; `null` if it never
/// did), the unbroken run of the action around that tick (`run_ticks`: its length, 0 if the
/// action was not being taken; `run_from`: its first tick, after the event), and the demon's UDE
/// on the tick after the run ended (`ude_after_run`; `null` if the run lasted to the end).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct WhileAbove {
    pub demon: String,
    pub above: f64,
    pub reached: Option<u64>,
    pub run_from: Option<u64>,
    pub run_ticks: u64,
    pub ude_after_run: Option<f64>,
}

/// Picks one monitor's values of the shown demons out of a row.
type RowValues = fn(&Row) -> &[f64];

/// One row of `monitors.csv`.
#[derive(Clone, Debug)]
struct Row {
    tick: u64,
    levels: MonitorLevels,
    /// The shown demons' RUPEE, then their UDE.
    rupee: Vec<f64>,
    ude: Vec<f64>,
}

/// Records the monitors while the run goes.
pub(crate) struct MonitorRecorder {
    every: u64,
    rupee_ids: Vec<usize>,
    ude_ids: Vec<usize>,
    shown_rupee: Vec<usize>,
    shown_ude: Vec<usize>,
    writer: BufWriter<std::fs::File>,
    path: std::path::PathBuf,
    rows: Vec<Row>,
    scratch: Vec<f64>,
}

/// At most `k` of `ids`, evenly spaced, and `always` among them when it is one of `ids`.
fn evenly(ids: &[usize], k: usize, always: Option<usize>) -> Vec<usize> {
    let n = ids.len();
    let mut out: Vec<usize> = if k >= n {
        ids.to_vec()
    } else {
        (0..k).map(|i| ids[i * n / k]).collect()
    };
    if let Some(a) = always
        && ids.contains(&a)
        && !out.contains(&a)
    {
        out.push(a);
    }
    out.sort_unstable();
    out.dedup();
    out
}

fn write_error(path: &Path, source: std::io::Error) -> RunError {
    RunError::Write {
        path: path.to_owned(),
        source,
    }
}

impl MonitorRecorder {
    /// A recorder for `scenario` (which has `[record] monitors_every`) writing
    /// `out/monitors.csv`.
    pub fn new(scenario: &Scenario, spec: &MonitorRecord, out: &Path) -> Result<Self, RunError> {
        let rupee_ids: Vec<usize> = (0..scenario.demons.len())
            .filter(|&k| scenario.demons[k].rupee || scenario.demons[k].rupee_scalar)
            .collect();
        let ude_ids: Vec<usize> = (0..scenario.demons.len())
            .filter(|&k| scenario.demons[k].ude)
            .collect();
        let followed = match &scenario.checks.monitor_event {
            Some(MonitorEventCheck {
                of: MonitorOf::Demon(k),
                ..
            }) => Some(*k),
            _ => None,
        };
        let shown_rupee = evenly(&rupee_ids, spec.shown, followed);
        let shown_ude = evenly(&ude_ids, spec.shown, followed);
        let path = out.join("monitors.csv");
        let file = std::fs::File::create(&path).map_err(|e| write_error(&path, e))?;
        let mut writer = BufWriter::new(file);
        let mut header = String::from("tick,time,rupee_median,rupee_mean,ude_median,ude_mean");
        for &k in &shown_rupee {
            header += &format!(",rupee:{}", scenario.demons[k].name);
        }
        for &k in &shown_ude {
            header += &format!(",ude:{}", scenario.demons[k].name);
        }
        writeln!(writer, "{header}").map_err(|e| write_error(&path, e))?;
        Ok(Self {
            every: spec.every,
            rupee_ids,
            ude_ids,
            shown_rupee,
            shown_ude,
            writer,
            path,
            rows: Vec::new(),
            scratch: Vec::new(),
        })
    }

    fn levels(&mut self, ids: &[usize], value: impl Fn(usize) -> Option<f64>) -> [Option<f64>; 2] {
        self.scratch.clear();
        self.scratch.extend(
            ids.iter()
                .filter_map(|&k| value(k))
                .filter(|v| v.is_finite()),
        );
        let mean = (!self.scratch.is_empty())
            .then(|| self.scratch.iter().sum::<f64>() / self.scratch.len() as f64);
        [median(&mut self.scratch), mean]
    }

    /// After the update of tick `tick − 1`: a row when `tick` is a multiple of `every`.
    pub fn record(&mut self, tick: u64, period: f64, horde: &Horde) -> Result<(), RunError> {
        if !tick.is_multiple_of(self.every) {
            return Ok(());
        }
        let rupee = |k: usize| horde.rupee(DemonId(k));
        let ude = |k: usize| horde.ude(DemonId(k));
        let rupee_ids = std::mem::take(&mut self.rupee_ids);
        let ude_ids = std::mem::take(&mut self.ude_ids);
        let [rupee_median, rupee_mean] = self.levels(&rupee_ids, rupee);
        let [ude_median, ude_mean] = self.levels(&ude_ids, ude);
        self.rupee_ids = rupee_ids;
        self.ude_ids = ude_ids;
        let row = Row {
            tick,
            levels: MonitorLevels {
                tick,
                rupee_median,
                rupee_mean,
                ude_median,
                ude_mean,
            },
            rupee: self
                .shown_rupee
                .iter()
                .map(|&k| rupee(k).unwrap_or(f64::NAN))
                .collect(),
            ude: self
                .shown_ude
                .iter()
                .map(|&k| ude(k).unwrap_or(f64::NAN))
                .collect(),
        };
        let cell = |v: Option<f64>| v.map_or(String::new(), format_number);
        let mut line = format!(
            "{tick},{},{},{},{},{}",
            format_number(tick as f64 * period),
            cell(row.levels.rupee_median),
            cell(row.levels.rupee_mean),
            cell(row.levels.ude_median),
            cell(row.levels.ude_mean),
        );
        for &v in row.rupee.iter().chain(&row.ude) {
            line.push(',');
            line += &cell(v.is_finite().then_some(v));
        }
        writeln!(self.writer, "{line}").map_err(|e| write_error(&self.path, e))?;
        self.rows.push(row);
        Ok(())
    }

    /// The value `check` follows in each row, with the row's tick.
    fn series(&self, monitor: MonitorKind, of: &MonitorOf) -> Vec<(u64, f64)> {
        let (shown, pick): (&[usize], RowValues) = match monitor {
            MonitorKind::Rupee => (&self.shown_rupee, |r| &r.rupee),
            MonitorKind::Ude => (&self.shown_ude, |r| &r.ude),
        };
        self.rows
            .iter()
            .filter_map(|r| {
                let l = &r.levels;
                let v = match (monitor, of) {
                    (MonitorKind::Rupee, MonitorOf::Median) => l.rupee_median,
                    (MonitorKind::Rupee, MonitorOf::Mean) => l.rupee_mean,
                    (MonitorKind::Ude, MonitorOf::Median) => l.ude_median,
                    (MonitorKind::Ude, MonitorOf::Mean) => l.ude_mean,
                    (_, MonitorOf::Demon(k)) => shown
                        .iter()
                        .position(|s| s == k)
                        .map(|i| pick(r)[i])
                        .filter(|v| v.is_finite()),
                };
                v.map(|v| (r.tick, v))
            })
            .collect()
    }

    /// Finishes `monitors.csv`, draws the plots (with `plots`), and returns the summary and the
    /// results of `[checks.monitor_event]`.
    pub fn finish(
        mut self,
        scenario: &Scenario,
        ms_per_tick: f64,
        actions: &[usize],
        out: &Path,
    ) -> Result<(MonitorSummary, Vec<CheckResult>), RunError> {
        self.writer
            .flush()
            .map_err(|e| write_error(&self.path, e))?;
        let mut checks = Vec::new();
        let event = scenario.checks.monitor_event.as_ref().map(|c| {
            let m = measure_event(&self.series(c.monitor, &c.of), c, scenario.ticks);
            judge_event(c, &m, &mut checks);
            m
        });
        let summary = MonitorSummary {
            every: self.every,
            rupee_demons: self.rupee_ids.len(),
            ude_demons: self.ude_ids.len(),
            ms_per_tick,
            first: self.rows.first().map(|r| r.levels.clone()),
            last: self.rows.last().map(|r| r.levels.clone()),
            event,
        };
        if scenario.record.plots {
            self.plot(scenario, actions, out)?;
        }
        Ok((summary, checks))
    }

    fn plot(&self, scenario: &Scenario, actions: &[usize], out: &Path) -> Result<(), RunError> {
        let period = scenario.control_period;
        let seconds = |tick: u64| tick as f64 * period;
        let events: Vec<(f64, &str)> = scenario
            .events
            .iter()
            .map(|e| (seconds(e.tick), event_name(&e.kind)))
            .collect();
        let markers = |top: f64| -> Vec<Curve> {
            events
                .iter()
                .map(|&(s, name)| Curve {
                    points: vec![(s, 0.0), (s, top)],
                    color: RGBColor(150, 150, 150),
                    width: 1,
                    label: name.to_owned(),
                })
                .collect()
        };
        let top_of = |curves: &[Curve]| {
            curves
                .iter()
                .flat_map(|c| c.points.iter().map(|p| p.1))
                .filter(|v| v.is_finite())
                .fold(0.0_f64, f64::max)
                .max(1e-9)
                * 1.05
        };
        let aggregate = |pick: fn(&MonitorLevels) -> (Option<f64>, Option<f64>)| {
            let mut median = Vec::new();
            let mut mean = Vec::new();
            for r in &self.rows {
                let (m, a) = pick(&r.levels);
                if let Some(m) = m {
                    median.push((seconds(r.tick), m));
                }
                if let Some(a) = a {
                    mean.push((seconds(r.tick), a));
                }
            }
            vec![
                Curve {
                    points: mean,
                    color: PALETTE[1],
                    width: 2,
                    label: "mean over demons".into(),
                },
                Curve {
                    points: median,
                    color: RGBColor(0, 0, 0),
                    width: 3,
                    label: "median over demons".into(),
                },
            ]
        };
        let per_demon = |shown: &[usize], pick: fn(&Row) -> &[f64], label: bool| -> Vec<Curve> {
            shown
                .iter()
                .enumerate()
                .map(|(i, &k)| Curve {
                    points: self
                        .rows
                        .iter()
                        .filter_map(|r| {
                            let v = pick(r)[i];
                            v.is_finite().then(|| (seconds(r.tick), v))
                        })
                        .collect(),
                    color: PALETTE[i % PALETTE.len()],
                    width: 1,
                    label: if label {
                        scenario.demons[k].name.clone()
                    } else {
                        String::new()
                    },
                })
                .collect()
        };
        let x_range = Some((0.0, seconds(scenario.ticks)));
        if !self.rupee_ids.is_empty() {
            let mut top = aggregate(|l| (l.rupee_median, l.rupee_mean));
            let top_max = top_of(&top);
            top.extend(markers(top_max));
            let mut bottom = per_demon(&self.shown_rupee, |r| &r.rupee, false);
            let bottom_max = top_of(&bottom);
            bottom.extend(markers(bottom_max));
            draw(
                &[
                    Panel {
                        title: format!(
                            "{}: estimated RMSPBE (RUPEE) over {} demons",
                            scenario.name,
                            self.rupee_ids.len()
                        ),
                        x_label: "time (s)",
                        y_label: "RUPEE",
                        curves: top,
                        y_range: (0.0, top_max),
                        x_from_zero: true,
                        x_range,
                    },
                    Panel {
                        title: format!("RUPEE of {} of the demons", self.shown_rupee.len()),
                        x_label: "time (s)",
                        y_label: "RUPEE",
                        curves: bottom,
                        y_range: (0.0, bottom_max),
                        x_from_zero: true,
                        x_range,
                    },
                ],
                &out.join("rupee.png"),
            )?;
        }
        if !self.ude_ids.is_empty() {
            let few = self.shown_ude.len() <= PALETTE.len();
            let mut curves = per_demon(&self.shown_ude, |r| &r.ude, few);
            if !few {
                curves.extend(aggregate(|l| (l.ude_median, l.ude_mean)));
            }
            if let super::behaviour::BehaviourSpec::UdeAdaptive(a) = &scenario.behaviour {
                curves.push(Curve {
                    points: vec![(0.0, a.threshold), (seconds(scenario.ticks), a.threshold)],
                    color: RGBColor(120, 120, 120),
                    width: 1,
                    label: format!("threshold {}", a.threshold),
                });
            }
            // UDE starts huge (|δ| / ε before the variance is known): the axis is scaled to
            // what follows the first tenth of the run.
            let warm = 0.1 * seconds(scenario.ticks);
            let top = curves
                .iter()
                .flat_map(|c| c.points.iter().filter(|p| p.0 >= warm).map(|p| p.1))
                .filter(|v| v.is_finite())
                .fold(0.0_f64, f64::max)
                .max(1e-9)
                * 1.1;
            curves.extend(markers(top));
            let mut panels = vec![Panel {
                title: format!(
                    "{}: each demon's UDE (after a tenth of the run)",
                    scenario.name
                ),
                x_label: "time (s)",
                y_label: "UDE",
                curves,
                y_range: (0.0, top),
                x_from_zero: true,
                x_range,
            }];
            if let Some(c) = &scenario.checks.action_after_event {
                // The fraction of each recorded interval's ticks that chose the action.
                let every = self.every as usize;
                let points: Vec<(f64, f64)> = actions
                    .chunks(every)
                    .enumerate()
                    .map(|(i, chunk)| {
                        let n = chunk.iter().filter(|&&a| a == c.action).count();
                        (
                            seconds(((i + 1) * every) as u64),
                            n as f64 / chunk.len() as f64,
                        )
                    })
                    .collect();
                let mut curves = vec![Curve {
                    points,
                    color: PALETTE[0],
                    width: 2,
                    label: c.action_name.clone(),
                }];
                curves.extend(markers(1.0));
                panels.push(Panel {
                    title: format!(
                        "the fraction of each {}-tick interval that chose {}",
                        self.every, c.action_name
                    ),
                    x_label: "time (s)",
                    y_label: "fraction",
                    curves,
                    y_range: (0.0, 1.05),
                    x_from_zero: true,
                    x_range,
                });
            }
            draw(&panels, &out.join("ude.png"))?;
        }
        Ok(())
    }
}

fn ratio(a: Option<f64>, b: Option<f64>) -> Option<f64> {
    match (a, b) {
        (Some(a), Some(b)) if b > 0.0 => Some(a / b),
        _ => None,
    }
}

/// A monitor's levels around `c`'s event, from its `(tick, value)` series.
fn measure_event(series: &[(u64, f64)], c: &MonitorEventCheck, ticks: u64) -> MonitorEvent {
    let e = c.event_tick;
    let w = c.window;
    let mean_of = |f: &dyn Fn(u64) -> bool| {
        let v: Vec<f64> = series.iter().filter(|(t, _)| f(*t)).map(|p| p.1).collect();
        (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64)
    };
    let max_of = |f: &dyn Fn(u64) -> bool| {
        series
            .iter()
            .filter(|(t, _)| f(*t))
            .map(|p| p.1)
            .reduce(f64::max)
    };
    // Row `t` is recorded after the update of tick t − 1, before the event of tick t.
    let peak_before = max_of(&|t| t + w <= e);
    let before = mean_of(&|t| t <= e && t + w > e);
    let peak_after = max_of(&|t| t > e && t <= e + w);
    let end = mean_of(&|t| t + w > ticks);
    MonitorEvent {
        monitor: c.monitor,
        of: c.of_name.clone(),
        event: c.event.clone(),
        event_tick: e,
        window: w,
        peak_before,
        before,
        peak_after,
        end,
        before_over_peak: ratio(before, peak_before),
        jump: ratio(peak_after, before),
        end_over_peak: ratio(end, peak_after),
    }
}

fn judge_event(c: &MonitorEventCheck, m: &MonitorEvent, out: &mut Vec<CheckResult>) {
    let name = |what: &str| format!("monitor_event: {} {} {what}", c.of_name, c.monitor.name());
    if let Some(f) = c.falls_by_at_least {
        let limit = 1.0 - f;
        out.push(CheckResult {
            check: name(&format!(
                "just before {} ≤ (1 − {f}) × its peak before",
                c.event
            )),
            limit,
            value: m.before_over_peak,
            passed: m.before_over_peak.is_some_and(|v| v <= limit),
        });
        out.push(CheckResult {
            check: name(&format!(
                "at the end ≤ (1 − {f}) × its peak after {}",
                c.event
            )),
            limit,
            value: m.end_over_peak,
            passed: m.end_over_peak.is_some_and(|v| v <= limit),
        });
    }
    if let Some(k) = c.jumps_by_at_least {
        out.push(CheckResult {
            check: name(&format!("just after {} ≥ {k} × just before", c.event)),
            limit: k,
            value: m.jump,
            passed: m.jump.is_some_and(|v| v >= k),
        });
    }
}

/// Measures and judges `[checks.action_after_event]` on the actions of the run and, with
/// `while_ude_of`, that demon's UDE on each tick (as the behaviour saw it when it chose).
pub(crate) fn action_event(
    c: &ActionEventCheck,
    actions: &[usize],
    ude: &[f64],
) -> (ActionEvent, Vec<CheckResult>) {
    let e = c.event_tick as usize;
    let w = c.window as usize;
    let slice = |range: std::ops::Range<usize>| {
        &actions[range.start.min(actions.len())..range.end.min(actions.len())]
    };
    let count = |s: &[usize]| (s.iter().filter(|&&a| a == c.action).count(), s.len());
    let longest = |s: &[usize]| {
        s.split(|&a| a != c.action)
            .map(<[usize]>::len)
            .max()
            .unwrap_or(0)
    };
    let before = slice(e.saturating_sub(c.window_before as usize)..e);
    let after = slice(e..e + w);
    let (n_before, len_before) = count(before);
    let (n_after, len_after) = count(after);
    let f = |n: usize, len: usize| if len == 0 { 0.0 } else { n as f64 / len as f64 };
    let fraction_before = f(n_before, len_before);
    let fraction_after = f(n_after, len_after);
    // With no tick of the action before, count one: the ratio stays finite and conservative.
    let ratio = fraction_after / f(n_before.max(1), len_before.max(1));
    let while_above = c.while_above.as_ref().map(|w| {
        let n = ude.len().min(actions.len());
        let reached = (e..n).find(|&t| ude[t].is_finite() && ude[t] >= w.above);
        let (run_from, run_ticks, ude_after_run) = match reached {
            Some(t) if actions[t] == c.action => {
                let start = (0..t)
                    .rev()
                    .find(|&s| actions[s] != c.action)
                    .map_or(0, |s| s + 1);
                let end = (t..n).find(|&s| actions[s] != c.action).unwrap_or(n);
                (
                    Some(start.saturating_sub(e) as u64),
                    (end - start) as u64,
                    ude.get(end).copied().filter(|_| end < n),
                )
            }
            _ => (None, 0, None),
        };
        WhileAbove {
            demon: w.demon_name.clone(),
            above: w.above,
            reached: reached.map(|t| (t - e) as u64),
            run_from,
            run_ticks,
            ude_after_run,
        }
    });
    let mut checks = Vec::new();
    if let Some(k) = c.ratio_at_least {
        checks.push(CheckResult {
            check: format!(
                "action_after_event: {} chosen ≥ {k} × as often in the {} ticks after {} as in \
                 the {} before",
                c.action_name, c.window, c.event, c.window_before
            ),
            limit: k,
            value: Some(ratio),
            passed: ratio >= k,
        });
    }
    if let (Some(w), Some(m)) = (&c.while_above, &while_above) {
        let subsided = m.ude_after_run.is_some_and(|u| u < w.above);
        checks.push(CheckResult {
            check: format!(
                "action_after_event: when {}'s UDE first reaches {} after {}, {} is being chosen \
                 and goes on for ≥ {} ticks in all, until the UDE is below {} again",
                w.demon_name, w.above, c.event, c.action_name, w.run_at_least, w.above
            ),
            limit: w.run_at_least as f64,
            // The run's length, or none when the UDE never reached the level.
            value: m.reached.map(|_| m.run_ticks as f64),
            passed: m.reached.is_some() && m.run_ticks >= w.run_at_least && subsided,
        });
    }
    let measured = ActionEvent {
        action: c.action_name.clone(),
        event: c.event.clone(),
        event_tick: c.event_tick,
        window: c.window,
        window_before: c.window_before,
        fraction_before,
        fraction_after,
        ratio,
        longest_run_before: longest(before),
        longest_run_after: longest(after),
        while_above,
    };
    (measured, checks)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn check(window: u64) -> MonitorEventCheck {
        MonitorEventCheck {
            monitor: MonitorKind::Rupee,
            of: MonitorOf::Median,
            of_name: "median".into(),
            event: "negate_weights".into(),
            event_tick: 100,
            window,
            falls_by_at_least: Some(0.3),
            jumps_by_at_least: Some(2.0),
        }
    }

    #[test]
    fn an_event_is_measured_on_its_windows() {
        // Rises to 1 by tick 20, falls to 0.2 by the event at 100, jumps to 2, falls to 0.5.
        let series: Vec<(u64, f64)> = (1..=200)
            .map(|t| {
                let v = match t {
                    0..=20 => t as f64 / 20.0,
                    21..=100 => 1.0 - 0.8 * (t - 20) as f64 / 80.0,
                    101..=110 => 2.0,
                    _ => 0.5,
                };
                (t, v)
            })
            .collect();
        let m = measure_event(&series, &check(10), 200);
        assert_eq!(m.peak_before, Some(1.0));
        assert!((m.before.unwrap() - 0.245).abs() < 1e-9, "{:?}", m.before);
        assert_eq!(m.peak_after, Some(2.0));
        assert_eq!(m.end, Some(0.5));
        let mut out = Vec::new();
        judge_event(&check(10), &m, &mut out);
        assert_eq!(out.len(), 3);
        assert!(out.iter().all(|c| c.passed), "{out:?}");
        // A flat series passes none of them.
        let flat: Vec<(u64, f64)> = (1..=200).map(|t| (t, 1.0)).collect();
        let m = measure_event(&flat, &check(10), 200);
        let mut out = Vec::new();
        judge_event(&check(10), &m, &mut out);
        assert!(out.iter().all(|c| !c.passed), "{out:?}");
    }

    #[test]
    fn action_fractions_compare_the_windows() {
        let c = ActionEventCheck {
            action: 2,
            action_name: "rotate_left".into(),
            event: "add_load".into(),
            event_tick: 10,
            window: 5,
            window_before: 5,
            ratio_at_least: Some(2.0),
            while_above: None,
        };
        let actions = [0, 0, 0, 0, 0, 2, 0, 0, 0, 0, 2, 2, 2, 2, 0, 0];
        let (m, result) = action_event(&c, &actions, &[]);
        assert_eq!(m.fraction_before, 0.2);
        assert_eq!(m.fraction_after, 0.8);
        assert_eq!(m.ratio, 4.0);
        assert_eq!((m.longest_run_before, m.longest_run_after), (1, 4));
        assert_eq!(result.len(), 1);
        assert!(result[0].passed);
    }

    #[test]
    fn the_action_is_judged_while_the_ude_is_high_after_the_event() {
        let c = ActionEventCheck {
            action: 2,
            action_name: "rotate_left".into(),
            event: "add_load".into(),
            event_tick: 4,
            window: 4,
            window_before: 4,
            ratio_at_least: None,
            while_above: Some(WhileAboveCheck {
                demon: 1,
                demon_name: "rotate".into(),
                above: 0.2,
                run_at_least: 4,
            }),
        };
        // High before the event (ignored); after it the rotation starts at tick 6, the UDE
        // reaches 0.2 on tick 7 and has fallen below it when the rotation ends after tick 10.
        let ude = [
            0.5, 0.5, 0.0, 0.0, 0.0, 0.1, 0.1, 0.3, 0.4, 0.3, 0.25, 0.1, 0.0, 0.0,
        ];
        let actions = [2, 2, 0, 0, 0, 0, 2, 2, 2, 2, 2, 0, 0, 0];
        let (m, result) = action_event(&c, &actions, &ude);
        let w = m.while_above.unwrap();
        assert_eq!(
            (w.reached, w.run_from, w.run_ticks, w.ude_after_run),
            (Some(3), Some(2), 5, Some(0.1))
        );
        assert_eq!(result.len(), 1);
        assert!(result[0].passed, "{result:?}");
        // A rotation that stops while the UDE is still high fails, and so does one too short,
        // or a UDE that never reaches the level.
        let stops = [2, 2, 0, 0, 0, 0, 2, 2, 2, 2, 0, 0, 0, 0];
        assert!(!action_event(&c, &stops, &ude).1[0].passed);
        let short = [2, 2, 0, 0, 0, 0, 0, 2, 2, 0, 0, 0, 0, 0];
        assert!(!action_event(&c, &short, &ude).1[0].passed);
        let low = [0.0; 14];
        let (m, result) = action_event(&c, &actions, &low);
        assert_eq!(m.while_above.unwrap().reached, None);
        assert!(!result[0].passed);
    }
}

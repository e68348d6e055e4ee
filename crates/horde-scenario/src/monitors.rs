//! The demons' own monitors over a run: RUPEE (thesis §8, an online estimate of each demon's
//! RMSPBE) and UDE (§9.1, its unexpected error), recorded every `[record] monitors_every` ticks
//! into `monitors.csv`, drawn as `rupee.png` and `ude.png`, summarised in `summary.json`
//! (`"monitors"`), and judged by `[checks.monitor_event]`: a monitor that falls, jumps at an
//! event and falls again (§8.4.2–8.4.3: RUPEE when every weight is negated; §9.2: the rotation
//! demon's UDE when a load is put on the Create). `[checks.action_after_event]` is judged in
//! [`super::action_event`].

use std::io::{BufWriter, Write};
use std::path::Path;

use plotters::style::RGBColor;
use serde::{Deserialize, Serialize};

use super::config::{EventKind, Scenario, WorldEvent};
use super::error::RunError;
use super::log::format_number;
use super::plot::{Curve, PALETTE, Panel, draw};
use super::report::{CheckResult, median};

pub(crate) use super::action_event::action_event;
pub use super::action_event::{ActionEvent, ActionEventCheck, WhileAbove, WhileAboveCheck};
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
        &mut self,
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
        let p = Plotting {
            rows: &self.rows,
            scenario,
        };
        if !self.rupee_ids.is_empty() {
            self.rupee_plot(&p, out)?;
        }
        if !self.ude_ids.is_empty() {
            self.ude_plot(&p, actions, out)?;
        }
        Ok(())
    }

    /// `rupee.png`: the median and mean RUPEE over the demons, and that of the shown demons.
    fn rupee_plot(&self, p: &Plotting<'_>, out: &Path) -> Result<(), RunError> {
        let scenario = p.scenario;
        let x_range = Some((0.0, p.seconds(scenario.ticks)));
        let mut top = p.aggregate(|l| (l.rupee_median, l.rupee_mean));
        let top_max = top_of(&top);
        top.extend(p.markers(top_max));
        let mut bottom = p.per_demon(&self.shown_rupee, |r| &r.rupee, false);
        let bottom_max = top_of(&bottom);
        bottom.extend(p.markers(bottom_max));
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
        )
    }

    /// `ude.png`: each shown demon's UDE (or their median and mean), the adaptive behaviour's
    /// threshold, and with `[checks.action_after_event]` how often its action was chosen.
    fn ude_plot(&self, p: &Plotting<'_>, actions: &[usize], out: &Path) -> Result<(), RunError> {
        let scenario = p.scenario;
        let x_range = Some((0.0, p.seconds(scenario.ticks)));
        let few = self.shown_ude.len() <= PALETTE.len();
        let mut curves = p.per_demon(&self.shown_ude, |r| &r.ude, few);
        if !few {
            curves.extend(p.aggregate(|l| (l.ude_median, l.ude_mean)));
        }
        if let super::policies::BehaviourSpec::UdeAdaptive(a) = &scenario.behaviour {
            curves.push(Curve {
                points: vec![(0.0, a.threshold), (p.seconds(scenario.ticks), a.threshold)],
                color: RGBColor(120, 120, 120),
                width: 1,
                label: format!("threshold {}", a.threshold),
            });
        }
        // UDE starts huge (|δ| / ε before the variance is known): the axis is scaled to
        // what follows the first tenth of the run.
        let warm = 0.1 * p.seconds(scenario.ticks);
        let top = curves
            .iter()
            .flat_map(|c| c.points.iter().filter(|p| p.0 >= warm).map(|p| p.1))
            .filter(|v| v.is_finite())
            .fold(0.0_f64, f64::max)
            .max(1e-9)
            * 1.1;
        curves.extend(p.markers(top));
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
                        p.seconds(((i + 1) * every) as u64),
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
            curves.extend(p.markers(1.0));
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
        draw(&panels, &out.join("ude.png"))
    }
}

/// The recorded rows of a run, turned into curves.
struct Plotting<'a> {
    rows: &'a [Row],
    scenario: &'a Scenario,
}

impl Plotting<'_> {
    fn seconds(&self, tick: u64) -> f64 {
        tick as f64 * self.scenario.control_period
    }

    /// A vertical line at each event, up to `top`.
    fn markers(&self, top: f64) -> Vec<Curve> {
        self.scenario
            .events
            .iter()
            .map(|e| {
                let s = self.seconds(e.tick);
                Curve {
                    points: vec![(s, 0.0), (s, top)],
                    color: RGBColor(150, 150, 150),
                    width: 1,
                    label: event_name(&e.kind).to_owned(),
                }
            })
            .collect()
    }

    /// The median and mean over the demons that `pick` reads from each row.
    fn aggregate(&self, pick: fn(&MonitorLevels) -> (Option<f64>, Option<f64>)) -> Vec<Curve> {
        let mut median = Vec::new();
        let mut mean = Vec::new();
        for r in self.rows {
            let (m, a) = pick(&r.levels);
            if let Some(m) = m {
                median.push((self.seconds(r.tick), m));
            }
            if let Some(a) = a {
                mean.push((self.seconds(r.tick), a));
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
    }

    /// One curve per shown demon, of the values `pick` reads from each row.
    fn per_demon(&self, shown: &[usize], pick: RowValues, label: bool) -> Vec<Curve> {
        shown
            .iter()
            .enumerate()
            .map(|(i, &k)| Curve {
                points: self
                    .rows
                    .iter()
                    .filter_map(|r| {
                        let v = pick(r)[i];
                        v.is_finite().then(|| (self.seconds(r.tick), v))
                    })
                    .collect(),
                color: PALETTE[i % PALETTE.len()],
                width: 1,
                label: if label {
                    self.scenario.demons[k].name.clone()
                } else {
                    String::new()
                },
            })
            .collect()
    }
}

/// A little above the highest finite value of `curves`.
fn top_of(curves: &[Curve]) -> f64 {
    curves
        .iter()
        .flat_map(|c| c.points.iter().map(|p| p.1))
        .filter(|v| v.is_finite())
        .fold(0.0_f64, f64::max)
        .max(1e-9)
        * 1.05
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
}

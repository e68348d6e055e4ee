//! The `nmse` and `condition` measures (thesis Figs. 6.1–6.3, 6.6–6.7), with the scored ticks
//! of a measured demon that every measure reads.

use std::ops::Range;

use serde::Serialize;

use super::super::config::Scenario;
use super::super::plot::{Curve, PALETTE, Panel};
use super::super::report::{RETURN_TOLERANCE, Series};
use super::{GREY, Measure};
use horde_core::eval;

/// A measured demon's scored ticks.
pub(super) struct Data<'a> {
    pub v: &'a [f64],
    pub g: Vec<f64>,
    /// Ticks whose returns are reliable.
    pub scored: usize,
    pub when: &'a [bool],
    pub versus: &'a [bool],
}

impl<'a> Data<'a> {
    pub fn new(s: &'a Series, when: &'a [bool], versus: &'a [bool]) -> Self {
        let gammas = s.gammas();
        let g = eval::returns(&s.z, &gammas);
        let scored = eval::reliable_len(&gammas, RETURN_TOLERANCE)
            .min(s.v.len())
            .min(when.len());
        Self {
            v: &s.v,
            g,
            scored,
            when,
            versus,
        }
    }

    /// The scored ticks in `range` where `when` holds and the prediction is finite.
    pub fn selected(&self, range: Range<usize>) -> Vec<usize> {
        range
            .filter(|&t| t < self.scored && self.when[t] && self.v[t].is_finite())
            .collect()
    }
}

pub(super) fn mean_of(ticks: &[usize], x: impl Fn(usize) -> f64) -> Option<f64> {
    (!ticks.is_empty()).then(|| ticks.iter().map(|&t| x(t)).sum::<f64>() / ticks.len() as f64)
}

/// `Σ(V − G)² / n` over `ticks`, divided by `var`.
fn nmse_over(d: &Data<'_>, ticks: &[usize], var: Option<f64>) -> Option<f64> {
    let var = var.filter(|&v| v > 0.0)?;
    mean_of(ticks, |t| (d.v[t] - d.g[t]).powi(2)).map(|mse| mse / var)
}

fn variance_over(d: &Data<'_>, ticks: &[usize]) -> Option<f64> {
    let m = mean_of(ticks, |t| d.g[t])?;
    mean_of(ticks, |t| (d.g[t] - m).powi(2))
}

/// `measures.NAME` of a `nmse` measure.
#[derive(Debug, Serialize)]
struct NmseReport {
    demon: String,
    when: Option<String>,
    /// Selected scored ticks.
    ticks: usize,
    /// Over every selected tick.
    nmse: Option<f64>,
    /// `1 − nmse`.
    variance_explained: Option<f64>,
    /// Over the selected ticks of the second half of the run (normalised by the variance of
    /// the returns over every selected tick).
    nmse_second_half: Option<f64>,
    mean_prediction: Option<f64>,
    mean_return: Option<f64>,
}

pub(super) fn nmse(
    scenario: &Scenario,
    m: &Measure,
    d: &Data<'_>,
) -> (serde_json::Value, Panel<'static>) {
    let ticks = d.selected(0..d.scored);
    let var = variance_over(d, &ticks);
    let half = d.v.len() / 2;
    let second: Vec<usize> = ticks.iter().copied().filter(|&t| t >= half).collect();
    let nmse = nmse_over(d, &ticks, var);
    let report = NmseReport {
        demon: scenario.demons[m.demon].name.clone(),
        when: m.when.as_ref().map(|e| e.text().to_owned()),
        ticks: ticks.len(),
        nmse,
        variance_explained: nmse.map(|n| 1.0 - n),
        nmse_second_half: nmse_over(d, &second, var),
        mean_prediction: mean_of(&ticks, |t| d.v[t]),
        mean_return: mean_of(&ticks, |t| d.g[t]),
    };
    let title = format!(
        "{}: {}, NMSE {} over the run",
        m.name,
        report.demon,
        percent(report.nmse)
    );
    let panel = time_panel(scenario, m, d, title, None);
    (
        serde_json::to_value(&report).expect("a report serialises"),
        panel,
    )
}

fn percent(x: Option<f64>) -> String {
    x.map_or("undefined".to_owned(), |x| format!("{:.0} %", 100.0 * x))
}

/// `measures.NAME` of a `condition` measure.
#[derive(Debug, Serialize)]
struct ConditionReport {
    demon: String,
    when: String,
    versus: String,
    ticks_when: usize,
    ticks_versus: usize,
    prediction_when: Option<f64>,
    prediction_versus: Option<f64>,
    return_when: Option<f64>,
    return_versus: Option<f64>,
    /// `prediction_when − prediction_versus`.
    difference: Option<f64>,
}

pub(super) fn condition(
    scenario: &Scenario,
    m: &Measure,
    d: &Data<'_>,
) -> (serde_json::Value, Panel<'static>) {
    let when = d.selected(0..d.scored);
    let versus: Vec<usize> = (0..d.scored)
        .filter(|&t| d.versus[t] && d.v[t].is_finite())
        .collect();
    let p_when = mean_of(&when, |t| d.v[t]);
    let p_versus = mean_of(&versus, |t| d.v[t]);
    let report = ConditionReport {
        demon: scenario.demons[m.demon].name.clone(),
        when: m
            .when
            .as_ref()
            .map_or(String::new(), |e| e.text().to_owned()),
        versus: m
            .versus
            .as_ref()
            .map_or(String::new(), |e| e.text().to_owned()),
        ticks_when: when.len(),
        ticks_versus: versus.len(),
        prediction_when: p_when,
        prediction_versus: p_versus,
        return_when: mean_of(&when, |t| d.g[t]),
        return_versus: mean_of(&versus, |t| d.g[t]),
        difference: p_when.zip(p_versus).map(|(a, b)| a - b),
    };
    let fmt = |x: Option<f64>| x.map_or("-".to_owned(), |x| format!("{x:.3}"));
    let title = format!(
        "{}: mean {} {} when, {} versus",
        m.name,
        report.demon,
        fmt(p_when),
        fmt(p_versus),
    );
    let panel = time_panel(scenario, m, d, title, Some(d.versus));
    (
        serde_json::to_value(&report).expect("a report serialises"),
        panel,
    )
}

/// The last `plot_seconds` of the scored run: the return (thin), the prediction (bold), and
/// where `when` (and `versus`) hold, as bands at the bottom (thesis Figs. 6.1–6.3).
fn time_panel(
    scenario: &Scenario,
    m: &Measure,
    d: &Data<'_>,
    title: String,
    versus: Option<&[bool]>,
) -> Panel<'static> {
    let dt = scenario.control_period;
    let span = ((m.plot_seconds / dt) as usize).clamp(2, d.scored.max(2));
    let start = d.scored.saturating_sub(span);
    let range = start..d.scored;
    let finite = |x: f64| if x.is_finite() { x } else { 0.0 };
    let (lo, hi) = range
        .clone()
        .flat_map(|t| [finite(d.v[t]), d.g[t]])
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), x| {
            (lo.min(x), hi.max(x))
        });
    let (lo, hi) = if lo < hi { (lo, hi) } else { (0.0, 1.0) };
    let pad = 0.08 * (hi - lo);
    let band = |mask: &[bool], level: f64| -> Vec<(f64, f64)> {
        range
            .clone()
            .map(|t| {
                let y = if mask.get(t).copied().unwrap_or(false) {
                    level
                } else {
                    lo - pad
                };
                (t as f64 * dt, y)
            })
            .collect()
    };
    let mut curves = vec![
        Curve {
            points: range.clone().map(|t| (t as f64 * dt, d.g[t])).collect(),
            color: GREY,
            width: 1,
            label: "return G".into(),
        },
        Curve {
            points: range.clone().map(|t| (t as f64 * dt, d.v[t])).collect(),
            color: PALETTE[0],
            width: 2,
            label: "prediction V".into(),
        },
    ];
    if m.when.is_some() {
        curves.push(Curve {
            points: band(d.when, lo - pad * 0.5),
            color: PALETTE[2],
            width: 1,
            label: "when".into(),
        });
    }
    if let Some(versus) = versus {
        curves.push(Curve {
            points: band(versus, lo - pad * 0.75),
            color: PALETTE[1],
            width: 1,
            label: "versus".into(),
        });
    }
    Panel {
        title,
        x_label: "time (s)",
        y_label: "V and G",
        curves,
        y_range: (lo - pad, hi + pad),
        x_from_zero: false,
        x_range: None,
    }
}

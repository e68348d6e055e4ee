//! The `segments` measure (thesis Fig. 6.5): the run cut at its world events, and in each
//! segment the prediction and the return early and late in it.

use serde::Serialize;

use super::super::config::{EventKind, Scenario, ScheduledEvent, WorldEvent};
use super::super::plot::{Curve, PALETTE, Panel};
use super::scores::{Data, mean_of};
use super::{GREY, Measure};

/// One segment of a `segments` measure.
#[derive(Debug, Serialize)]
struct SegmentReport {
    /// The first tick of the segment.
    start_tick: u64,
    /// The world event that began it (`start` for the first), e.g. `change_floor carpet`.
    after: String,
    /// Selected scored ticks in the segment.
    ticks: usize,
    /// Mean prediction, return and `|V − G|` over the first `early` fraction of those ticks.
    prediction_early: Option<f64>,
    return_early: Option<f64>,
    error_early: Option<f64>,
    /// The same over the last `early` fraction.
    prediction_late: Option<f64>,
    return_late: Option<f64>,
    error_late: Option<f64>,
}

/// `measures.NAME` of a `segments` measure.
#[derive(Debug, Serialize)]
struct SegmentsReport {
    demon: String,
    when: Option<String>,
    early: f64,
    segments: Vec<SegmentReport>,
    segments_count: usize,
    /// The largest, over segments, of `|prediction_late − return_late| / |return_late|`: how far
    /// the prediction is, at the end of each segment, from that segment's true level.
    worst_late_level_error: Option<f64>,
    /// The smallest, over the changes, of `Δprediction_late / Δreturn_late` between a segment and
    /// the one before: 1 when the prediction moved as far as the truth did.
    min_adaptation: Option<f64>,
    /// The smallest, over the segments after a change, of `error_early / error_late`: above 1
    /// when the prediction was worse just after the change than at the end of the segment.
    min_early_over_late_error: Option<f64>,
}

fn event_name(e: &ScheduledEvent) -> String {
    match &e.kind {
        EventKind::NegateWeights => "negate_weights".into(),
        EventKind::World(WorldEvent::ChangeFloor(f)) => format!("change_floor {f}"),
        EventKind::World(w) => format!("{w:?}"),
    }
}

/// A `segments` measure: its report and its plot.
pub(super) fn segments(
    scenario: &Scenario,
    m: &Measure,
    d: &Data<'_>,
) -> (serde_json::Value, Panel<'static>) {
    let (reports, visits) = segment_reports(m, d, &segment_bounds(scenario));
    let report = SegmentsReport {
        demon: scenario.demons[m.demon].name.clone(),
        when: m.when.as_ref().map(|e| e.text().to_owned()),
        early: m.early,
        segments_count: reports.len(),
        worst_late_level_error: worst_late_level_error(&reports),
        min_adaptation: min_adaptation(&reports),
        min_early_over_late_error: min_early_over_late_error(&reports),
        segments: reports,
    };
    let panel = visits_panel(m, d, &report, &visits);
    (
        serde_json::to_value(&report).expect("a report serialises"),
        panel,
    )
}

/// Where the segments start: tick 0, then each tick with world events, with what began each
/// (the events of one tick joined by commas).
fn segment_bounds(scenario: &Scenario) -> Vec<(usize, String)> {
    let mut bounds: Vec<(usize, String)> = vec![(0, "start".into())];
    for e in &scenario.events {
        if matches!(e.kind, EventKind::World(_)) {
            let tick = e.tick as usize;
            let last = bounds.len() - 1;
            if bounds[last].0 == tick {
                bounds[last].1 = if bounds[last].1 == "start" {
                    event_name(e)
                } else {
                    format!("{}, {}", bounds[last].1, event_name(e))
                };
            } else {
                bounds.push((tick, event_name(e)));
            }
        }
    }
    bounds
}

/// Each segment's report, and the selected ticks of every segment one after the other with
/// where each segment after the first begins among them.
fn segment_reports(
    m: &Measure,
    d: &Data<'_>,
    bounds: &[(usize, String)],
) -> (Vec<SegmentReport>, Visits) {
    let n = d.v.len();
    let mut reports = Vec::new();
    let mut visits = Visits::default();
    for (k, (start, after)) in bounds.iter().enumerate() {
        let end = bounds.get(k + 1).map_or(n, |b| b.0);
        let ticks = d.selected(*start..end);
        let part = ((ticks.len() as f64 * m.early).ceil() as usize).min(ticks.len());
        let early = &ticks[..part];
        let late = &ticks[ticks.len() - part..];
        reports.push(SegmentReport {
            start_tick: *start as u64,
            after: after.clone(),
            ticks: ticks.len(),
            prediction_early: mean_of(early, |t| d.v[t]),
            return_early: mean_of(early, |t| d.g[t]),
            error_early: mean_of(early, |t| (d.v[t] - d.g[t]).abs()),
            prediction_late: mean_of(late, |t| d.v[t]),
            return_late: mean_of(late, |t| d.g[t]),
            error_late: mean_of(late, |t| (d.v[t] - d.g[t]).abs()),
        });
        if k > 0 {
            visits.bounds.push(visits.ticks.len());
        }
        visits.ticks.extend(ticks);
    }
    (reports, visits)
}

/// The selected ticks of every segment, one after the other, and where each segment after the
/// first begins among them.
#[derive(Default)]
struct Visits {
    ticks: Vec<usize>,
    bounds: Vec<usize>,
}

fn fold_max(a: Option<f64>, b: Option<f64>) -> Option<f64> {
    match (a, b) {
        (Some(a), Some(b)) => Some(a.max(b)),
        (a, None) => a,
        (None, b) => b,
    }
}

fn fold_min(a: Option<f64>, b: Option<f64>) -> Option<f64> {
    match (a, b) {
        (Some(a), Some(b)) => Some(a.min(b)),
        (a, None) => a,
        (None, b) => b,
    }
}

/// [`SegmentsReport::worst_late_level_error`].
fn worst_late_level_error(reports: &[SegmentReport]) -> Option<f64> {
    reports
        .iter()
        .map(|s| {
            let (p, g) = (s.prediction_late?, s.return_late?);
            (g.abs() > 1e-12).then(|| (p - g).abs() / g.abs())
        })
        .fold(None, fold_max)
}

/// [`SegmentsReport::min_adaptation`].
fn min_adaptation(reports: &[SegmentReport]) -> Option<f64> {
    reports
        .windows(2)
        .map(|w| {
            let dp = w[1].prediction_late? - w[0].prediction_late?;
            let dg = w[1].return_late? - w[0].return_late?;
            (dg.abs() > 1e-12).then(|| dp / dg)
        })
        .fold(None, fold_min)
}

/// [`SegmentsReport::min_early_over_late_error`].
fn min_early_over_late_error(reports: &[SegmentReport]) -> Option<f64> {
    reports
        .iter()
        .skip(1)
        .map(|s| {
            let (e, l) = (s.error_early?, s.error_late?);
            (l > 1e-12).then(|| e / l)
        })
        .fold(None, fold_min)
}

/// Thesis Fig. 6.5: the prediction (bold) and the return (thin) on each visit, the changes
/// marked by vertical lines.
fn visits_panel(
    m: &Measure,
    d: &Data<'_>,
    report: &SegmentsReport,
    visits: &Visits,
) -> Panel<'static> {
    let (lo, hi) = visits
        .ticks
        .iter()
        .flat_map(|&t| [d.v[t], d.g[t]])
        .fold((0.0f64, f64::NEG_INFINITY), |(lo, hi), x| {
            (lo.min(x), hi.max(x))
        });
    let hi = if hi > lo { hi } else { lo + 1.0 };
    let pad = 0.08 * (hi - lo);
    let on_visits = |x: &[f64]| -> Vec<(f64, f64)> {
        visits
            .ticks
            .iter()
            .enumerate()
            .map(|(i, &t)| (i as f64, x[t]))
            .collect()
    };
    let mut curves = vec![
        Curve {
            points: on_visits(&d.g),
            color: GREY,
            width: 1,
            label: "return G (from that visit)".into(),
        },
        Curve {
            points: on_visits(d.v),
            color: PALETTE[0],
            width: 2,
            label: "prediction".into(),
        },
    ];
    for (k, &b) in visits.bounds.iter().enumerate() {
        curves.push(Curve {
            points: vec![(b as f64, lo - pad), (b as f64, hi + pad)],
            color: PALETTE[1],
            width: 1,
            label: if k == 0 {
                "world changed".into()
            } else {
                String::new()
            },
        });
    }
    let title = format!(
        "{}: {} on each visit ({})",
        m.name,
        report.demon,
        report
            .segments
            .iter()
            .map(|s| s.after.trim_start_matches("change_floor "))
            .collect::<Vec<_>>()
            .join(" | ")
    );
    Panel {
        title,
        x_label: "visit",
        y_label: "V and G",
        curves,
        y_range: (lo - pad, hi + pad),
        x_from_zero: true,
        x_range: None,
    }
}

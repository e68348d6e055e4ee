//! Off-policy demons measured on on-policy test excursions (thesis §8.4.1, its Algorithm 1).
//!
//! Behaviour `kind = "excursions"` is a random behaviour (a uniformly random action, repeated
//! with probability `persistence`) interrupted by tests. After a tick of the random behaviour a
//! test starts with probability `probability`: one of the test policies (constant actions) is
//! picked uniformly and followed for `ticks` ticks, then a hand-coded recovery moves the robot
//! away from the walls for at most `recovery_seconds` ([`RecoverToCentre`](horde_sim::RecoverToCentre)). As in the thesis:
//!
//! - **No learning during tests and recovery.** Only the random behaviour's transitions are
//!   learned from; at every test or recovery tick the Horde is told the new state
//!   ([`Horde::restart_at`](horde_core::Horde::restart_at)): its traces restart there, so the
//!   first learned transition after a test starts a new episode, and the logged predictions
//!   are those of the frozen weights. RUPEE is updated on the learned ticks only.
//! - **μ.** On the learned ticks μ is the random behaviour's probability of the action it took
//!   (given its previous action); test and recovery actions are deterministic and logged with
//!   μ = 1, but no demon divides by them.
//! - **The measurement.** At a test's first tick every demon whose target policy is the test's
//!   constant action records its prediction `V = wᵀx`; over the test it accumulates the
//!   truncated return `Ĝ = Σ_{j<ticks} (Π_{i≤j} γ_{t+i}) Z_{t+j+1}` (with a constant γ,
//!   `Σ γʲ Z_{t+j+1}`; 50 ticks leave 0.8⁵⁰ ≈ 10⁻⁵ of a γ = 0.8 return out). A test cut short by
//!   the end of the run is dropped. Per demon: the RMSE is the square root of an unbiased
//!   moving average (β₀ = 0.001) of the squared errors `(V − Ĝ)²` over its tests, the NMSE is
//!   that average divided by the sample variance of its `Ĝ` over all its tests (demons whose
//!   returns never vary are left out), and the SMAPE is the same moving average of
//!   `|V − Ĝ| / (|V| + |Ĝ|)` (samples where both are zero are left out).
//!
//! The run writes `excursions.csv` (one row per tested demon), `excursions.png` (the median
//! NMSE over the run, all demons and external and internal sensors apart, thesis Fig. 8.3),
//! and with RUPEE-monitored demons `rupee-rmse.png` (each demon's final RUPEE_vec against its
//! excursion RMSE, thesis §8.4.2), and gives the `"excursions"` object of `summary.json`.
//!
//! The policy itself (the phase machine) is [`ExcursionPolicy`](super::policies::ExcursionPolicy);
//! this module validates its table and scores the tests.

use std::fmt::Write as _;
use std::path::Path;

use serde::Serialize;

use super::config::Scenario;
use super::error::RunError;
use super::plot::{Curve, Panel, draw};
use super::report::median;
use super::runner::write_file;
use horde_core::{Cumulant, DemonId, Horde, TargetPolicy, Termination, UnbiasedEma};
use horde_sim::RecoveryParams;

/// The moving average of the errors over tests (§8.4.1: β₀ = 0.001).
pub const ERROR_BETA_0: f64 = 0.001;

/// A validated excursions behaviour.
#[derive(Clone, Debug, PartialEq)]
pub struct ExcursionSpec {
    /// The random behaviour's actions and its probability of repeating the last one.
    pub actions: Vec<usize>,
    pub persistence: f64,
    /// The test policies (constant actions).
    pub policies: Vec<usize>,
    pub ticks: u64,
    pub probability: f64,
    /// The recovery, or `None` (`recovery_seconds = 0`).
    pub recovery: Option<RecoveryParams>,
    /// Name prefixes of the external sensors.
    pub external: Vec<String>,
}

/// One test's measurement in progress.
#[derive(Debug)]
struct Active {
    start: u64,
    /// Indices into [`ExcursionScoring::tested`].
    demons: Vec<usize>,
    v: Vec<f64>,
    g: Vec<f64>,
    discount: Vec<f64>,
    steps: u64,
}

/// A tested demon: its samples `(tick, V, Ĝ)` and the range of its cumulant over the run.
#[derive(Debug)]
struct Tested {
    demon: usize,
    action: usize,
    samples: Vec<(u64, f64, f64)>,
    z_min: f64,
    z_max: f64,
}

/// The measurement of the tested demons on the excursions of a run (the excursions policy,
/// [`ExcursionPolicy`](super::policies::ExcursionPolicy), tells it when a test starts).
#[derive(Debug)]
pub struct ExcursionScoring {
    spec: ExcursionSpec,
    tested: Vec<Tested>,
    /// Per action: the indices into `tested` of the demons whose target policy it is.
    by_action: Vec<Vec<usize>>,
    active: Option<Active>,
    tests: u64,
    /// Ticks of tests, of recoveries and of the random behaviour (learned from).
    pub(crate) test_ticks: u64,
    pub(crate) recovery_ticks: u64,
    pub(crate) learned_ticks: u64,
}

impl ExcursionScoring {
    /// The tested demons of `scenario`, whose behaviour is `spec`.
    pub fn new(scenario: &Scenario, spec: &ExcursionSpec) -> Self {
        let mut by_action = vec![Vec::new(); scenario.actions.len()];
        let mut tested = Vec::new();
        for (k, d) in scenario.demons.iter().enumerate() {
            if let TargetPolicy::Constant(a) = d.question.policy
                && spec.policies.contains(&a)
                && !d.kind.uses_state_action_features()
            {
                by_action[a].push(tested.len());
                tested.push(Tested {
                    demon: k,
                    action: a,
                    samples: Vec::new(),
                    z_min: f64::INFINITY,
                    z_max: f64::NEG_INFINITY,
                });
            }
        }
        Self {
            spec: spec.clone(),
            tested,
            by_action,
            active: None,
            tests: 0,
            test_ticks: 0,
            recovery_ticks: 0,
            learned_ticks: 0,
        }
    }

    /// Whether demon `k`'s cumulant is one of the external sensors (thesis §8.4.1).
    fn is_external(&self, scenario: &Scenario, k: usize) -> bool {
        match &scenario.demons[k].question.cumulant {
            Cumulant::Channel(c) => scenario.legend.get(*c).is_some_and(|spec| {
                self.spec
                    .external
                    .iter()
                    .any(|p| spec.name.starts_with(p.as_str()))
            }),
            _ => false,
        }
    }

    /// A test of constant action `action` starts at tick `tick`: it records the predictions
    /// `V_t` of the demons it tests.
    pub fn start(&mut self, tick: u64, action: usize, predictions: &[f64]) {
        let demons = self.by_action[action].clone();
        self.active = Some(Active {
            start: tick,
            v: demons
                .iter()
                .map(|&i| predictions[self.tested[i].demon])
                .collect(),
            g: vec![0.0; demons.len()],
            discount: vec![1.0; demons.len()],
            demons,
            steps: 0,
        });
        self.tests += 1;
    }

    /// After tick `tick`: `z_gamma(k)` gives `(Z_{t+1}, γ_{t+1})` of demon `k`. Tracks each
    /// tested cumulant's range and the returns of the test in progress.
    pub fn observe(&mut self, tick: u64, z_gamma: impl Fn(usize) -> (f64, f64)) {
        for t in &mut self.tested {
            let (z, _) = z_gamma(t.demon);
            if z.is_finite() {
                t.z_min = t.z_min.min(z);
                t.z_max = t.z_max.max(z);
            }
        }
        let Some(active) = &mut self.active else {
            return;
        };
        for (k, &i) in active.demons.iter().enumerate() {
            let (z, gamma) = z_gamma(self.tested[i].demon);
            active.g[k] += active.discount[k] * z;
            active.discount[k] *= gamma;
        }
        active.steps += 1;
        if active.steps == self.spec.ticks {
            let active = self.active.take().expect("a test in progress");
            debug_assert_eq!(active.start + self.spec.ticks, tick + 1);
            for (k, &i) in active.demons.iter().enumerate() {
                self.tested[i]
                    .samples
                    .push((active.start, active.v[k], active.g[k]));
            }
        }
    }

    /// Writes `excursions.csv` and the plots into `out`, and returns the `"excursions"` object
    /// of `summary.json`.
    pub fn finish(
        &self,
        scenario: &Scenario,
        horde: &Horde,
        out: &Path,
    ) -> Result<serde_json::Value, RunError> {
        let external = |k: usize| self.is_external(scenario, k);
        let reports: Vec<DemonExcursions> = self
            .tested
            .iter()
            .map(|t| {
                let d = &scenario.demons[t.demon];
                let id = DemonId(t.demon);
                let (nmse, smape, rmse) = errors(&t.samples, u64::MAX);
                DemonExcursions {
                    demon: d.name.clone(),
                    sensor: match &d.question.cumulant {
                        Cumulant::Channel(c) => scenario.legend.get(*c).map(|s| s.name.clone()),
                        _ => None,
                    },
                    policy: scenario.actions.name(t.action).unwrap_or("?").to_owned(),
                    gamma: match d.question.termination {
                        Termination::Constant(g) => Some(g),
                        _ => None,
                    },
                    external: external(t.demon),
                    returns: t.samples.len(),
                    nmse,
                    smape,
                    rmse,
                    rupee: horde.rupee(id).filter(|r| r.is_finite()),
                    cumulant_range: (t.z_max > t.z_min).then_some(t.z_max - t.z_min),
                }
            })
            .collect();
        write_csv(&reports, &out.join("excursions.csv"))?;

        let medians = |keep: &dyn Fn(&DemonExcursions) -> bool| {
            let mut nmse: Vec<f64> = reports
                .iter()
                .filter(|r| keep(r))
                .filter_map(|r| r.nmse)
                .collect();
            let mut smape: Vec<f64> = reports
                .iter()
                .filter(|r| keep(r))
                .filter_map(|r| r.smape)
                .collect();
            let mean_smape =
                (!smape.is_empty()).then(|| smape.iter().sum::<f64>() / smape.len() as f64);
            let scored = nmse.len();
            let median_nmse = median(&mut nmse);
            serde_json::json!({
                "scored_demons": scored,
                "median_nmse": median_nmse,
                "explained": median_nmse.map(|m| 1.0 - m),
                "median_smape": median(&mut smape),
                "mean_smape": mean_smape,
            })
        };
        let mut returns: Vec<f64> = reports.iter().map(|r| r.returns as f64).collect();
        let rupee = rupee_against_rmse(&reports);
        let mut curve = self.median_curve(scenario);
        let headline = serde_json::json!({
            "tests": self.tests,
            "test_ticks": self.test_ticks,
            "recovery_ticks": self.recovery_ticks,
            "learned_ticks": self.learned_ticks,
            "ticks_per_test": self.spec.ticks,
            "tested_demons": reports.len(),
            "constant_returns": reports.iter().filter(|r| r.returns > 1 && r.nmse.is_none()).count(),
            "median_returns_per_demon": median(&mut returns),
            "all": medians(&|_| true),
            "external": medians(&|r| r.external),
            "internal": medians(&|r| !r.external),
            "rupee_vs_rmse": rupee.as_ref().map(|r| r.json()),
            "median_nmse_over_time": curve.iter().map(|p| serde_json::json!({
                "tick": p.0, "all": p.1, "external": p.2, "internal": p.3,
            })).collect::<Vec<_>>(),
        });
        if scenario.record.plots {
            curve.retain(|p| p.1.is_some());
            if !curve.is_empty() {
                nmse_plot(scenario, &curve, &out.join("excursions.png"))?;
            }
            if let Some(r) = &rupee {
                scatter_plot(r, &out.join("rupee-rmse.png"))?;
            }
        }
        Ok(headline)
    }

    /// The median NMSE (all, external, internal) at each checkpoint of the run, from the tests
    /// done by then; each demon's NMSE divides by the variance of all its returns (§8.4.1).
    #[allow(clippy::type_complexity)]
    fn median_curve(
        &self,
        scenario: &Scenario,
    ) -> Vec<(u64, Option<f64>, Option<f64>, Option<f64>)> {
        let external: Vec<bool> = self
            .tested
            .iter()
            .map(|t| self.is_external(scenario, t.demon))
            .collect();
        let variances: Vec<Option<f64>> =
            self.tested.iter().map(|t| variance(&t.samples)).collect();
        super::report::checkpoint_ticks(scenario.ticks, scenario.record.checkpoints.max(2) * 5)
            .into_iter()
            .map(|end| {
                let (mut all, mut ext, mut int) = (Vec::new(), Vec::new(), Vec::new());
                for (k, t) in self.tested.iter().enumerate() {
                    let Some(var) = variances[k] else { continue };
                    let mut mse = UnbiasedEma::new(ERROR_BETA_0).expect("a valid rate");
                    let mut n = 0;
                    for &(_, v, g) in t.samples.iter().take_while(|s| s.0 < end) {
                        mse.update((v - g).powi(2));
                        n += 1;
                    }
                    if n == 0 {
                        continue;
                    }
                    let nmse = mse.value() / var;
                    all.push(nmse);
                    if external[k] {
                        ext.push(nmse);
                    } else {
                        int.push(nmse);
                    }
                }
                (end, median(&mut all), median(&mut ext), median(&mut int))
            })
            .collect()
    }
}

/// One tested demon's row of `excursions.csv`.
#[derive(Clone, Debug, Serialize)]
struct DemonExcursions {
    demon: String,
    sensor: Option<String>,
    policy: String,
    gamma: Option<f64>,
    external: bool,
    returns: usize,
    nmse: Option<f64>,
    smape: Option<f64>,
    rmse: Option<f64>,
    rupee: Option<f64>,
    cumulant_range: Option<f64>,
}

/// The sample variance of the returns, when they vary.
fn variance(samples: &[(u64, f64, f64)]) -> Option<f64> {
    let n = samples.len();
    if n < 2 {
        return None;
    }
    let mean = samples.iter().map(|s| s.2).sum::<f64>() / n as f64;
    let var = samples.iter().map(|s| (s.2 - mean).powi(2)).sum::<f64>() / (n - 1) as f64;
    // Returns that never change (a sensor that stays put) leave nothing to explain.
    (var > 1e-12 * (1.0 + mean * mean)).then_some(var)
}

/// NMSE, SMAPE and RMSE of the samples before tick `end` (§8.4.1's moving averages).
fn errors(samples: &[(u64, f64, f64)], end: u64) -> (Option<f64>, Option<f64>, Option<f64>) {
    let mut mse = UnbiasedEma::new(ERROR_BETA_0).expect("a valid rate");
    let mut smape = UnbiasedEma::new(ERROR_BETA_0).expect("a valid rate");
    let (mut n, mut n_smape) = (0, 0);
    for &(_, v, g) in samples.iter().take_while(|s| s.0 < end) {
        if !(v.is_finite() && g.is_finite()) {
            continue;
        }
        mse.update((v - g).powi(2));
        n += 1;
        let denominator = v.abs() + g.abs();
        if denominator > 0.0 {
            smape.update((v - g).abs() / denominator);
            n_smape += 1;
        }
    }
    if n == 0 {
        return (None, None, None);
    }
    let nmse = variance(samples).map(|var| mse.value() / var);
    (
        nmse,
        (n_smape > 0).then(|| smape.value()),
        Some(mse.value().sqrt()),
    )
}

fn write_csv(reports: &[DemonExcursions], path: &Path) -> Result<(), RunError> {
    let mut text = String::from(
        "demon,sensor,policy,gamma,group,returns,nmse,smape,rmse,rupee,cumulant_range\n",
    );
    let num = |v: Option<f64>| v.map_or(String::new(), |v| format!("{v}"));
    for r in reports {
        let _ = writeln!(
            text,
            "{},{},{},{},{},{},{},{},{},{},{}",
            r.demon,
            r.sensor.as_deref().unwrap_or(""),
            r.policy,
            num(r.gamma),
            if r.external { "external" } else { "internal" },
            r.returns,
            num(r.nmse),
            num(r.smape),
            num(r.rmse),
            num(r.rupee),
            num(r.cumulant_range),
        );
    }
    write_file(path, text.as_bytes())
}

/// Final RUPEE_vec against excursion RMSE, over the RUPEE-monitored tested demons whose
/// cumulant varied. Both scale with the cumulant, so the comparison divides both by the
/// range of the demon's cumulant over the run (the thesis scaled the cumulants to [0, 1]).
#[derive(Clone, Debug)]
struct RupeeComparison {
    /// `(RMSE / range, RUPEE / range)`.
    points: Vec<(f64, f64)>,
    pearson: Option<f64>,
    spearman: Option<f64>,
    pearson_unscaled: Option<f64>,
}

impl RupeeComparison {
    fn json(&self) -> serde_json::Value {
        serde_json::json!({
            "demons": self.points.len(),
            "pearson": self.pearson,
            "spearman": self.spearman,
            "pearson_unscaled": self.pearson_unscaled,
        })
    }
}

fn rupee_against_rmse(reports: &[DemonExcursions]) -> Option<RupeeComparison> {
    let pairs: Vec<((f64, f64), (f64, f64))> = reports
        .iter()
        .filter_map(|r| {
            let (rmse, rupee, range) = (r.rmse?, r.rupee?, r.cumulant_range?);
            Some(((rmse / range, rupee / range), (rmse, rupee)))
        })
        .collect();
    if pairs.is_empty() {
        return None;
    }
    let points: Vec<(f64, f64)> = pairs.iter().map(|p| p.0).collect();
    let raw: Vec<(f64, f64)> = pairs.iter().map(|p| p.1).collect();
    Some(RupeeComparison {
        pearson: pearson(&points),
        spearman: pearson(&ranks(&points)),
        pearson_unscaled: pearson(&raw),
        points,
    })
}

/// The Pearson correlation of the pairs (`None` for fewer than 3 or no spread).
fn pearson(points: &[(f64, f64)]) -> Option<f64> {
    let n = points.len() as f64;
    if points.len() < 3 {
        return None;
    }
    let (mx, my) = (
        points.iter().map(|p| p.0).sum::<f64>() / n,
        points.iter().map(|p| p.1).sum::<f64>() / n,
    );
    let (mut sxy, mut sxx, mut syy) = (0.0, 0.0, 0.0);
    for &(x, y) in points {
        sxy += (x - mx) * (y - my);
        sxx += (x - mx).powi(2);
        syy += (y - my).powi(2);
    }
    (sxx > 0.0 && syy > 0.0).then(|| sxy / (sxx * syy).sqrt())
}

/// Each coordinate replaced by its rank (ties share their mean rank): Spearman's ρ is the
/// Pearson correlation of the ranks.
fn ranks(points: &[(f64, f64)]) -> Vec<(f64, f64)> {
    let rank = |values: Vec<f64>| -> Vec<f64> {
        let mut order: Vec<usize> = (0..values.len()).collect();
        order.sort_by(|&a, &b| values[a].total_cmp(&values[b]));
        let mut r = vec![0.0; values.len()];
        let mut i = 0;
        while i < order.len() {
            let mut j = i;
            while j + 1 < order.len() && values[order[j + 1]] == values[order[i]] {
                j += 1;
            }
            for &k in &order[i..=j] {
                r[k] = (i + j) as f64 / 2.0;
            }
            i = j + 1;
        }
        r
    };
    let xs = rank(points.iter().map(|p| p.0).collect());
    let ys = rank(points.iter().map(|p| p.1).collect());
    xs.into_iter().zip(ys).collect()
}

/// `excursions.png`: the median NMSE from the tests over the run (thesis Fig. 8.3, top left).
#[allow(clippy::type_complexity)]
fn nmse_plot(
    scenario: &Scenario,
    curve: &[(u64, Option<f64>, Option<f64>, Option<f64>)],
    path: &Path,
) -> Result<(), RunError> {
    let minutes = |t: u64| t as f64 * scenario.control_period / 60.0;
    let line = |pick: &dyn Fn(&(u64, Option<f64>, Option<f64>, Option<f64>)) -> Option<f64>| {
        curve
            .iter()
            .filter_map(|p| pick(p).map(|v| (minutes(p.0), v)))
            .collect::<Vec<_>>()
    };
    let curves = vec![
        Curve {
            points: line(&|p| p.1),
            color: plotters::style::BLACK,
            width: 2,
            label: "all tested demons".into(),
        },
        Curve {
            points: line(&|p| p.2),
            color: plotters::style::RGBColor(31, 119, 180),
            width: 2,
            label: "external sensors".into(),
        },
        Curve {
            points: line(&|p| p.3),
            color: plotters::style::RGBColor(214, 39, 40),
            width: 2,
            label: "internal sensors".into(),
        },
    ];
    let hi = curves
        .iter()
        .flat_map(|c| c.points.iter().map(|p| p.1))
        .fold(1.0f64, f64::max)
        .min(2.0);
    draw(
        &[Panel {
            title: format!("{}: median NMSE on the test excursions", scenario.name),
            x_label: "time (simulated minutes)",
            y_label: "median NMSE",
            curves,
            y_range: (0.0, hi),
            x_from_zero: true,
            x_range: None,
        }],
        path,
    )
}

/// `rupee-rmse.png`: one cross per demon, its final RUPEE_vec against its excursion RMSE,
/// both divided by its cumulant's range.
fn scatter_plot(r: &RupeeComparison, path: &Path) -> Result<(), RunError> {
    let x_max = r.points.iter().map(|p| p.0).fold(0.0f64, f64::max) * 1.05;
    let y_max = r.points.iter().map(|p| p.1).fold(0.0f64, f64::max) * 1.05;
    if !(x_max > 0.0 && y_max > 0.0 && x_max.is_finite() && y_max.is_finite()) {
        return Ok(());
    }
    let (dx, dy) = (x_max / 150.0, y_max / 100.0);
    let color = plotters::style::RGBColor(31, 119, 180);
    let mut curves = Vec::with_capacity(2 * r.points.len());
    for &(x, y) in &r.points {
        for points in [
            vec![(x - dx, y), (x + dx, y)],
            vec![(x, y - dy), (x, y + dy)],
        ] {
            curves.push(Curve {
                points,
                color,
                width: 1,
                label: String::new(),
            });
        }
    }
    let fmt = |v: Option<f64>| v.map_or("-".to_owned(), |v| format!("{v:.2}"));
    draw(
        &[Panel {
            title: format!(
                "{} demons: final RUPEE_vec vs RMSE (Pearson {}, Spearman {})",
                r.points.len(),
                fmt(r.pearson),
                fmt(r.spearman)
            ),
            x_label: "excursion RMSE / cumulant range",
            y_label: "RUPEE / range",
            curves,
            y_range: (0.0, y_max),
            x_from_zero: true,
            x_range: Some((0.0, x_max)),
        }],
        path,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn errors_follow_the_thesis_definitions() {
        // V = 1 against returns 0, 2, 0, 2: squared errors 1, the returns' variance 4/3.
        let samples: Vec<(u64, f64, f64)> = (0..4)
            .map(|k| (k, 1.0, if k % 2 == 0 { 0.0 } else { 2.0 }))
            .collect();
        let (nmse, smape, rmse) = errors(&samples, u64::MAX);
        assert!((rmse.unwrap() - 1.0).abs() < 1e-12);
        assert!((nmse.unwrap() - 0.75).abs() < 1e-12, "{nmse:?}");
        // |1 − 0| / 1 = 1 and |1 − 2| / 3.
        let s = smape.unwrap();
        assert!(s > 1.0 / 3.0 && s < 1.0, "{s}");
        // Constant returns have nothing to explain.
        let flat: Vec<(u64, f64, f64)> = (0..4).map(|k| (k, 0.5, 3.0)).collect();
        assert_eq!(errors(&flat, u64::MAX).0, None);
    }

    #[test]
    fn rank_correlation_sees_a_monotone_relation() {
        let points: Vec<(f64, f64)> = (1..20).map(|k| (k as f64, (k as f64).powi(3))).collect();
        assert!((pearson(&ranks(&points)).unwrap() - 1.0).abs() < 1e-12);
        assert!(pearson(&points).unwrap() < 1.0);
        let anti: Vec<(f64, f64)> = points.iter().map(|p| (p.0, -p.1)).collect();
        assert!((pearson(&ranks(&anti)).unwrap() + 1.0).abs() < 1e-12);
    }
}

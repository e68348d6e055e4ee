//! Off-policy demons measured on on-policy test excursions (thesis §8.4.1, its Algorithm 1).
//!
//! Behaviour `kind = "excursions"` is a random behaviour (a uniformly random action, repeated
//! with probability `persistence`) interrupted by tests. After a tick of the random behaviour a
//! test starts with probability `probability`: one of the test policies (constant actions) is
//! picked uniformly and followed for `ticks` ticks, then a hand-coded recovery moves the robot
//! away from the walls for at most `recovery_seconds` ([`RecoverToCentre`]). As in the thesis:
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
//! excursion RMSE, thesis §8.4.2), and adds an `"excursions"` object to `summary.json`.

use std::fmt::Write as _;
use std::path::Path;

use rand::Rng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use toml::Spanned;

use super::behaviour::BehaviourSpec;
use super::config::Scenario;
use super::error::{RunError, ScenarioError, SourceText};
use super::plot::{Curve, Panel, draw};
use super::report::median;
use super::runner::write_file;
use horde_core::{Cumulant, DemonId, Horde, TargetPolicy, Termination, UnbiasedEma};
use horde_robot::{ActionSet, Legend, Observation};
use horde_sim::{RecoverToCentre, RecoveryParams};

/// The thesis's test length (§8.4.1: `ln(10⁻⁵) / ln(0.8)`, rounded up).
pub const DEFAULT_TEST_TICKS: u64 = 50;
/// About 2000 tests in 103 200 learned ticks (§8.4.1: 400 tests of each of 5 policies).
pub const DEFAULT_PROBABILITY: f64 = 0.02;
/// The longest recovery, s (§8.4.1: "did not last longer than two seconds").
pub const DEFAULT_RECOVERY_SECONDS: f64 = 2.0;
/// The thesis's external sensors (§8.4.1): cumulant channels whose names start so.
pub const DEFAULT_EXTERNAL: [&str; 5] = ["Thermal", "IRLight", "IRDistance", "Mag", "Light"];
/// The moving average of the errors over tests (§8.4.1: β₀ = 0.001).
pub const ERROR_BETA_0: f64 = 0.001;

/// `[behaviour.excursions]` as written.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawExcursions {
    /// The test policies, constant actions (default: the behaviour's actions).
    pub policies: Option<Vec<Spanned<String>>>,
    /// Ticks per test (default 50).
    pub ticks: Option<Spanned<i64>>,
    /// The probability that a test starts after a learned tick (default 0.02).
    pub probability: Option<Spanned<f64>>,
    /// The longest recovery after a test, s (default 2; 0: no recovery).
    pub recovery_seconds: Option<Spanned<f64>>,
    /// The recovery's (distance channel, action away from it) pairs (default: the simulated
    /// Critterbot's front, left, right and back IR distance sensors).
    pub recovery: Option<Vec<Spanned<RawSide>>>,
    /// The recovery is over when every side reads below this (default 30).
    pub clear_below: Option<Spanned<f64>>,
    /// Name prefixes of the external sensors, reported apart (default: the thesis's).
    pub external: Option<Vec<Spanned<String>>>,
}

/// `{ channel = "IRDistance0", action = "backward" }`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawSide {
    pub channel: Spanned<String>,
    pub action: Spanned<String>,
}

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

/// Validates `[behaviour.excursions]` (or its absence: every default) of a behaviour whose
/// random part is `actions` and `persistence`.
pub(crate) fn spec(
    src: &SourceText<'_>,
    kind_span: std::ops::Range<usize>,
    raw: Option<&Spanned<RawExcursions>>,
    legend: &Legend,
    action_set: &ActionSet,
    actions: Vec<usize>,
    persistence: f64,
) -> Result<ExcursionSpec, ScenarioError> {
    let empty = RawExcursions {
        policies: None,
        ticks: None,
        probability: None,
        recovery_seconds: None,
        recovery: None,
        clear_below: None,
        external: None,
    };
    let (e, span) = match raw {
        Some(r) => (r.get_ref(), r.span()),
        None => (&empty, kind_span.clone()),
    };
    let action = |name: &Spanned<String>| {
        action_set.index_of(name.get_ref()).ok_or_else(|| {
            src.error(
                name.span(),
                format!(
                    "unknown action `{}`: the robot's actions are {}",
                    name.get_ref(),
                    action_set.names().join(", ")
                ),
            )
        })
    };
    let policies = match &e.policies {
        Some(list) => list.iter().map(action).collect::<Result<Vec<_>, _>>()?,
        None => actions.clone(),
    };
    if policies.is_empty() {
        return Err(src.error(span, "`policies` must name at least one test policy"));
    }
    let ticks = match &e.ticks {
        Some(t) if *t.get_ref() >= 1 => *t.get_ref() as u64,
        Some(t) => {
            return Err(src.error(
                t.span(),
                format!(
                    "`ticks` = {} is not allowed: a test lasts at least 1 tick (the thesis: 50)",
                    t.get_ref()
                ),
            ));
        }
        None => DEFAULT_TEST_TICKS,
    };
    let probability = match &e.probability {
        Some(p) if *p.get_ref() > 0.0 && *p.get_ref() <= 1.0 => *p.get_ref(),
        Some(p) => {
            return Err(src.error(
                p.span(),
                format!(
                    "`probability` = {} is not allowed: the chance that a test starts after a \
                     learned tick is in (0, 1] (the thesis: about 0.02)",
                    p.get_ref()
                ),
            ));
        }
        None => DEFAULT_PROBABILITY,
    };
    let seconds = match &e.recovery_seconds {
        Some(s) if s.get_ref().is_finite() && *s.get_ref() >= 0.0 => *s.get_ref(),
        Some(s) => {
            return Err(src.error(
                s.span(),
                format!(
                    "`recovery_seconds` = {} is not allowed: it is ≥ 0 s (0: no recovery; the \
                     thesis: 2)",
                    s.get_ref()
                ),
            ));
        }
        None => DEFAULT_RECOVERY_SECONDS,
    };
    let mut params = RecoveryParams {
        max_seconds: seconds,
        ..RecoveryParams::default()
    };
    if let Some(sides) = &e.recovery {
        params.sides = Vec::with_capacity(sides.len());
        for side in sides {
            let s = side.get_ref();
            if legend.index_of(s.channel.get_ref()).is_none() {
                return Err(src.error(
                    s.channel.span(),
                    format!(
                        "unknown channel `{}`: the robot's channels are {}",
                        s.channel.get_ref(),
                        legend.names().collect::<Vec<_>>().join(", ")
                    ),
                ));
            }
            action(&s.action)?;
            params
                .sides
                .push((s.channel.get_ref().clone(), s.action.get_ref().clone()));
        }
    }
    if let Some(c) = &e.clear_below {
        if !c.get_ref().is_finite() {
            return Err(src.error(c.span(), "`clear_below` must be a finite number"));
        }
        params.clear_below = *c.get_ref();
    }
    let recovery = if seconds > 0.0 {
        // The defaults name the Critterbot's sensors and actions: another robot names its own.
        RecoverToCentre::new(legend, action_set, &params, 0.1).map_err(|err| {
            let at = e
                .recovery
                .as_ref()
                .and_then(|s| s.first())
                .map_or(span.clone(), Spanned::span);
            src.error(
                at,
                format!(
                    "the recovery after each test cannot be built: {err}; give `recovery = \
                     [{{ channel = \"…\", action = \"…\" }}, …]` (a distance channel that grows \
                     near a wall and the action away from it) or `recovery_seconds = 0`"
                ),
            )
        })?;
        Some(params)
    } else {
        None
    };
    let external = match &e.external {
        Some(list) => list.iter().map(|s| s.get_ref().clone()).collect(),
        None => DEFAULT_EXTERNAL.iter().map(|s| (*s).to_owned()).collect(),
    };
    Ok(ExcursionSpec {
        actions,
        persistence,
        policies,
        ticks,
        probability,
        recovery,
        external,
    })
}

/// What the driver is doing.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Phase {
    /// The random behaviour, learned from; `learned` once it has taken a tick since the last
    /// test (a test starts only after a learned tick, as in Algorithm 1).
    Behaviour {
        learned: bool,
    },
    /// Test policy `action`, `left` more ticks after this one.
    Test {
        action: usize,
        left: u64,
    },
    Recovery,
}

/// One test's measurement in progress.
#[derive(Debug)]
struct Active {
    start: u64,
    /// Indices into [`Excursions::tested`].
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

/// The excursions of a run: the phase machine that picks test and recovery actions, and the
/// measurement of the tested demons.
#[derive(Debug)]
pub struct Excursions {
    spec: ExcursionSpec,
    recovery: Option<RecoverToCentre>,
    phase: Phase,
    /// Whether the action of the current tick is learned from.
    learning: bool,
    tested: Vec<Tested>,
    /// Per action: the indices into `tested` of the demons whose target policy it is.
    by_action: Vec<Vec<usize>>,
    active: Option<Active>,
    tests: u64,
    test_ticks: u64,
    recovery_ticks: u64,
    learned_ticks: u64,
}

impl Excursions {
    /// The excursions of `scenario`, when its behaviour has them.
    pub fn new(scenario: &Scenario) -> Option<Self> {
        let BehaviourSpec::Excursions(spec) = &scenario.behaviour else {
            return None;
        };
        let recovery = spec.recovery.as_ref().map(|params| {
            RecoverToCentre::new(
                &scenario.legend,
                &scenario.actions,
                params,
                scenario.control_period,
            )
            .expect("the recovery was built during validation")
        });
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
        Some(Self {
            spec: spec.clone(),
            recovery,
            phase: Phase::Behaviour { learned: false },
            learning: true,
            tested,
            by_action,
            active: None,
            tests: 0,
            test_ticks: 0,
            recovery_ticks: 0,
            learned_ticks: 0,
        })
    }

    /// The action of tick `tick` when a test or the recovery picks it (with μ = 1), or `None`
    /// when the random behaviour does (the runner asks it). A test starting now records the
    /// predictions `predictions` (`V_t`) of the demons it tests.
    pub fn choose(
        &mut self,
        tick: u64,
        obs: &Observation,
        predictions: &[f64],
        rng: &mut ChaCha8Rng,
    ) -> Option<(usize, f64)> {
        if self.phase == Phase::Recovery {
            match self.recovery.as_mut().and_then(|r| r.act(obs)) {
                Some(a) => {
                    self.learning = false;
                    self.recovery_ticks += 1;
                    return Some((a, 1.0));
                }
                None => self.phase = Phase::Behaviour { learned: false },
            }
        }
        if self.phase == (Phase::Behaviour { learned: true })
            && rng.random::<f64>() < self.spec.probability
        {
            let action = self.spec.policies[rng.random_range(0..self.spec.policies.len())];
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
            self.phase = Phase::Test {
                action,
                left: self.spec.ticks,
            };
        }
        if let Phase::Test { action, left } = self.phase {
            self.phase = if left > 1 {
                Phase::Test {
                    action,
                    left: left - 1,
                }
            } else {
                if let Some(r) = &mut self.recovery {
                    r.start();
                }
                Phase::Recovery
            };
            self.learning = false;
            self.test_ticks += 1;
            return Some((action, 1.0));
        }
        self.phase = Phase::Behaviour { learned: true };
        self.learning = true;
        self.learned_ticks += 1;
        None
    }

    /// Whether this tick's transition is learned from (its action was the random behaviour's).
    pub fn learning(&self) -> bool {
        self.learning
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
        let external = |k: usize| match &scenario.demons[k].question.cumulant {
            Cumulant::Channel(c) => scenario.legend.get(*c).is_some_and(|spec| {
                self.spec
                    .external
                    .iter()
                    .any(|p| spec.name.starts_with(p.as_str()))
            }),
            _ => false,
        };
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
            .map(|t| match &scenario.demons[t.demon].question.cumulant {
                Cumulant::Channel(c) => scenario.legend.get(*c).is_some_and(|spec| {
                    self.spec
                        .external
                        .iter()
                        .any(|p| spec.name.starts_with(p.as_str()))
                }),
                _ => false,
            })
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

/// Adds the `"excursions"` object to the `summary.json` in `out`.
pub fn add_to_summary(out: &Path, excursions: serde_json::Value) -> Result<(), RunError> {
    let path = out.join("summary.json");
    let text = std::fs::read_to_string(&path).map_err(|source| RunError::Write {
        path: path.clone(),
        source,
    })?;
    let mut summary: serde_json::Value = serde_json::from_str(&text)
        .map_err(|e| RunError::Other(format!("{} is not JSON: {e}", path.display())))?;
    if let Some(map) = summary.as_object_mut() {
        map.insert("excursions".into(), excursions);
    }
    let text = serde_json::to_string_pretty(&summary).expect("a summary serialises");
    write_file(&path, text.as_bytes())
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

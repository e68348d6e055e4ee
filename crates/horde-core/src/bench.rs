//! Nexting-shaped workloads for `horde bench` and the criterion benchmarks (thesis §5.3, the
//! scaling experiment: 2160 demons updated in 55 ms a step): the `critterbot-nexting` tile coding (6065 features, 457 active) of 53
//! channels that follow smooth random walks, and `demons` TD(λ) demons with λ = 0.9,
//! α = 0.1/457 and γ ∈ {0, 0.8, 0.95, 0.9875}, whose cumulants are the 53 channels and then
//! random non-bias features (the thesis's 2160 = (53 + 487) × 4).
//!
//! The stream is synthetic but shaped like the robot's: readings drift, so most tiles stay
//! active from one tick to the next, as they do when a robot moves at 10 Hz. Actions are drawn
//! uniformly from the Critterbot's 7 (so `μ = 1/7`).
//!
//! The off-policy workload is thesis §8.4.3's: 300 random Gibbs target policies (50 random
//! N(0,1) parameters each, over the 7 × 6065 state-action features), and demons that combine a
//! policy, a sensor and γ ∈ {0, 0.5, 0.8, 0.95} at random, each combination once, learned by
//! GTD(λ) with λ = 0.9, α = (1 − λ)·0.05/‖x‖₁, α_h = 0.001 α, and monitored by RUPEE_vec with
//! α_ĥ = 5α and β₀ = (1 − λ)·0.05/100.
//!
//! `horde bench` measures each [`Configuration`] in a process of its own
//! ([`Configuration::measure_in_process`]), so that each one's peak memory is its own.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::fast::FastHorde;
use crate::features::{self, ChannelRange, FeatureFunction};
use crate::{
    Cumulant, DemonSet, GibbsPolicy, HordeError, LearnerKind, LearnerParams, Question, RupeeKind,
    RupeeScalar, RupeeVec, SparseVec, Step, StepSize, TargetPolicy, Termination,
};

/// The four nexting time scales (0.1, 0.5, 2 and 8 s at 10 Hz).
pub const NEXTING_GAMMAS: [f64; 4] = [0.0, 0.8, 0.95, 0.9875];

/// Which work to measure.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Workload {
    /// On-policy TD(λ) nexting demons.
    NextingTd,
    /// Off-policy GTD(λ) demons on 300 Gibbs policies, with RUPEE_vec.
    GibbsGtdRupee,
    /// Thesis §8.4.1's "off-policy many": GTD(λ) demons on 5 constant-action target policies ×
    /// 49 sensors × γ ∈ {0, 0.5, 0.8} (735), the γ = 0.8 ones monitored by RUPEE_vec.
    ConstantGtd,
    /// The same with RUPEE_scalar (thesis §8.4.3, Appendix E: 3000 demons).
    GibbsGtdRupeeScalar,
}

/// Which implementation to measure.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Implementation {
    /// [`DemonSet`] with the literal reference learners.
    Reference,
    /// [`FastHorde`].
    Fast,
}

impl Workload {
    /// Every workload, in the order `horde bench` reports them.
    pub const ALL: [Workload; 4] = [
        Workload::NextingTd,
        Workload::GibbsGtdRupee,
        Workload::ConstantGtd,
        Workload::GibbsGtdRupeeScalar,
    ];

    /// Its short name: `td`, `gtd`, `opm` or `gtd-scalar`.
    pub fn name(self) -> &'static str {
        match self {
            Workload::NextingTd => "td",
            Workload::GibbsGtdRupee => "gtd",
            Workload::ConstantGtd => "opm",
            Workload::GibbsGtdRupeeScalar => "gtd-scalar",
        }
    }

    /// The workload of a short name.
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|w| w.name() == name)
    }

    /// What its demons are, a line heading its part of a report.
    pub fn title(self) -> &'static str {
        match self {
            Workload::NextingTd => {
                "nexting-shaped TD(λ): 6065 features, 457 active, λ = 0.9, γ ∈ {0, 0.8, 0.95, 0.9875}"
            }
            Workload::GibbsGtdRupee => {
                "GTD(λ) + RUPEE_vec, 300 Gibbs target policies, γ ∈ {0, 0.5, 0.8, 0.95}, μ = 1/7"
            }
            Workload::ConstantGtd => {
                "off-policy many (thesis §8.4.1; 2.2 ms for 749 demons): GTD(λ), 5 constant-action \
                 policies × 49 sensors × γ ∈ {0, 0.5, 0.8}, RUPEE_vec on γ = 0.8, μ = 1/7"
            }
            Workload::GibbsGtdRupeeScalar => {
                "GTD(λ) + RUPEE_scalar, 300 Gibbs target policies, γ ∈ {0, 0.5, 0.8, 0.95}, μ = 1/7"
            }
        }
    }
}

impl Implementation {
    /// Its name: `reference` or `fast`.
    pub fn name(self) -> &'static str {
        match self {
            Implementation::Reference => "reference",
            Implementation::Fast => "fast",
        }
    }

    /// The implementation of a name.
    pub fn from_name(name: &str) -> Option<Self> {
        [Implementation::Reference, Implementation::Fast]
            .into_iter()
            .find(|i| i.name() == name)
    }

    /// Warm-up ticks, and the fewest and most ticks measured: the reference's ticks are slow.
    fn ticks(self) -> (usize, usize, usize) {
        match self {
            Implementation::Reference => (3, 5, 200),
            Implementation::Fast => (1000, 30, 5000),
        }
    }
}

/// Why a benchmark could not be measured.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum BenchError {
    #[error(transparent)]
    Horde(#[from] HordeError),
    #[error("cannot start `{program}` to measure: {source}")]
    Start {
        program: PathBuf,
        source: std::io::Error,
    },
    #[error("the {} measurement of {} {} demons failed: {stderr}",
        .configuration.implementation.name(), .configuration.demons,
        .configuration.workload.name())]
    Failed {
        configuration: Configuration,
        stderr: String,
    },
    #[error("the {} measurement of {} {} demons printed no measurement: {source}",
        .configuration.implementation.name(), .configuration.demons,
        .configuration.workload.name())]
    Unreadable {
        configuration: Configuration,
        source: serde_json::Error,
    },
}

/// One thing to measure: an implementation on a number of demons of a workload, for at least
/// `seconds`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Configuration {
    pub workload: Workload,
    pub implementation: Implementation,
    pub demons: usize,
    pub seconds: f64,
}

impl Configuration {
    /// Measures it in this process, with the warm-up and tick counts of its implementation.
    pub fn measure(&self) -> Result<Measurement, HordeError> {
        let (warmup, min_ticks, max_ticks) = self.implementation.ticks();
        measure(
            self.workload,
            self.implementation,
            self.demons,
            warmup,
            min_ticks,
            max_ticks,
            self.seconds,
        )
    }

    /// The arguments of `horde` that measure it and print the [`Measurement`] as JSON.
    pub fn worker_arguments(&self) -> Vec<String> {
        vec![
            "bench".into(),
            "--worker".into(),
            format!("{}/{}", self.workload.name(), self.implementation.name()),
            "--demons".into(),
            self.demons.to_string(),
            "--seconds".into(),
            self.seconds.to_string(),
        ]
    }

    /// Measures it in a new process of `horde` (the program `horde`), so that the peak memory
    /// it reports is this configuration's alone.
    pub fn measure_in_process(&self, horde: &Path) -> Result<Measurement, BenchError> {
        let out = Command::new(horde)
            .args(self.worker_arguments())
            .output()
            .map_err(|source| BenchError::Start {
                program: horde.to_owned(),
                source,
            })?;
        if !out.status.success() {
            return Err(BenchError::Failed {
                configuration: *self,
                stderr: String::from_utf8_lossy(&out.stderr).into_owned(),
            });
        }
        serde_json::from_slice(&out.stdout).map_err(|source| BenchError::Unreadable {
            configuration: *self,
            source,
        })
    }
}

/// One recorded tick of the synthetic stream.
#[derive(Clone, Debug)]
pub struct Tick {
    pub obs: Vec<f64>,
    pub x: SparseVec,
    /// The action taken from this observation, uniformly random.
    pub action: usize,
}

/// Number of Critterbot actions in the benchmarks (`μ = 1/7`).
pub const ACTIONS: usize = 7;

/// The channels of the synthetic stream: the 53 of the Critterbot's nexting experiment (thesis
/// Table 5.1), named and ordered as the robot's legend has them (the learning core cannot read
/// the legend itself; `tests/robot.rs` checks that the two agree).
pub const NEXTING_CHANNELS: [&str; 53] = [
    "IRDistance0",
    "IRDistance1",
    "IRDistance2",
    "IRDistance3",
    "IRDistance4",
    "IRDistance5",
    "IRDistance6",
    "IRDistance7",
    "IRDistance8",
    "IRDistance9",
    "Light0",
    "Light1",
    "Light2",
    "Light3",
    "IRLight0",
    "IRLight1",
    "IRLight2",
    "IRLight3",
    "IRLight4",
    "IRLight5",
    "IRLight6",
    "IRLight7",
    "Thermal0",
    "Thermal1",
    "Thermal2",
    "Thermal3",
    "Thermal4",
    "Thermal5",
    "Thermal6",
    "Thermal7",
    "RotationalVelocity",
    "MagneticX",
    "MagneticY",
    "MagneticZ",
    "AccelerationX",
    "AccelerationY",
    "AccelerationZ",
    "MotorSpeed0",
    "MotorSpeed1",
    "MotorSpeed2",
    "MotorVoltage0",
    "MotorVoltage1",
    "MotorVoltage2",
    "MotorCurrent0",
    "MotorCurrent1",
    "MotorCurrent2",
    "MotorTemperature0",
    "MotorTemperature1",
    "MotorTemperature2",
    "LastMotorRequest0",
    "LastMotorRequest1",
    "LastMotorRequest2",
    "OverheatingFlag",
];

/// A synthetic nexting stream of `len` ticks.
pub fn nexting_stream(seed: u64, len: usize) -> Result<(FeatureFunction, Vec<Tick>), HordeError> {
    let channels: Vec<ChannelRange> = NEXTING_CHANNELS
        .iter()
        .map(|&c| ChannelRange::new(c, 0.0, 1.0))
        .collect();
    let tiles = features::critterbot_nexting().build(&channels, &[])?;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut obs: Vec<f64> = (0..channels.len())
        .map(|_| rng.random_range(0.0..1.0))
        .collect();
    let mut ticks = Vec::with_capacity(len);
    for _ in 0..len {
        for o in obs.iter_mut() {
            *o = (*o + rng.random_range(-0.02..0.02)).clamp(0.0, 1.0);
        }
        let mut x = SparseVec::zeros(tiles.n());
        tiles.encode(&obs, &[], &mut x)?;
        ticks.push(Tick {
            obs: obs.clone(),
            x,
            action: rng.random_range(0..ACTIONS),
        });
    }
    Ok((tiles, ticks))
}

/// The nexting questions for `demons` demons (`demons / 4` cumulants × 4 γ).
pub fn nexting_questions(
    demons: usize,
    n: usize,
    channels: usize,
    seed: u64,
) -> Vec<(String, Question)> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut out = Vec::with_capacity(demons);
    let mut k = 0;
    while out.len() < demons {
        let (name, cumulant) = if k < channels {
            (NEXTING_CHANNELS[k].to_owned(), Cumulant::Channel(k))
        } else {
            // Random non-bias features (the bias is the last feature of the preset).
            let j = rng.random_range(0..n - 1);
            (format!("feature{j}"), Cumulant::Feature(j))
        };
        for gamma in NEXTING_GAMMAS {
            if out.len() == demons {
                break;
            }
            out.push((
                format!("{name}#{k} γ={gamma}"),
                Question::on_policy(
                    cumulant.clone(),
                    Termination::constant(gamma).expect("nexting γs are valid"),
                ),
            ));
        }
        k += 1;
    }
    out
}

/// `demons` distinct (Gibbs policy, sensor, γ) questions over `policies` random policies with 50
/// N(0,1) parameters each (thesis §8.4.3). Panics if more demons are asked for than there are
/// combinations (`policies × 53 × 4`).
pub fn gibbs_questions(
    demons: usize,
    n: usize,
    policies: usize,
    seed: u64,
) -> Vec<(String, Question)> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let normal = rand_distr::StandardNormal;
    let thetas: Vec<TargetPolicy> = (0..policies)
        .map(|_| {
            let mut theta: Vec<(usize, f64)> = Vec::with_capacity(50);
            while theta.len() < 50 {
                let i = rng.random_range(0..n * ACTIONS);
                if theta.iter().all(|&(j, _)| j != i) {
                    theta.push((i, rng.sample::<f64, _>(normal)));
                }
            }
            TargetPolicy::Gibbs(GibbsPolicy {
                theta: SparseVec::from_pairs(n * ACTIONS, theta).expect("distinct indices below n"),
            })
        })
        .collect();
    let gammas = [0.0, 0.5, 0.8, 0.95];
    let sensors = NEXTING_CHANNELS.len();
    assert!(
        demons <= policies * sensors * gammas.len(),
        "not that many distinct demons"
    );
    let mut seen = std::collections::HashSet::new();
    let mut out = Vec::with_capacity(demons);
    while out.len() < demons {
        let (p, c, g) = (
            rng.random_range(0..policies),
            rng.random_range(0..sensors),
            rng.random_range(0..gammas.len()),
        );
        if seen.insert((p, c, g)) {
            out.push((
                format!("π{p} {} γ={}", NEXTING_CHANNELS[c], gammas[g]),
                Question {
                    cumulant: Cumulant::Channel(c),
                    termination: Termination::constant(gammas[g]).expect("valid γ"),
                    policy: thetas[p].clone(),
                },
            ));
        }
    }
    out
}

/// The first `demons` of thesis §8.4.1's questions (and whether each is monitored by RUPEE):
/// constant-action policy × sensor × γ ∈ {0, 0.5, 0.8}, over the first 5 actions and the 49
/// sensors of the preset's 53 without the stall flag and the previous wheel commands, repeated
/// (with the next 5 actions' policies) beyond 735.
pub fn off_policy_many_questions(demons: usize) -> Vec<(String, Question, bool)> {
    let sensors: Vec<usize> = NEXTING_CHANNELS
        .iter()
        .enumerate()
        .filter(|(_, c)| !(c.starts_with("LastMotorRequest") || **c == "OverheatingFlag"))
        .map(|(k, _)| k)
        .collect();
    let mut out = Vec::with_capacity(demons);
    'all: for round in 0.. {
        for a in 0..5 {
            let action = (a + 5 * round) % ACTIONS;
            for &c in &sensors {
                for gamma in [0.0, 0.5, 0.8] {
                    if out.len() == demons {
                        break 'all;
                    }
                    out.push((
                        format!("a{action}:{}@{gamma} #{}", NEXTING_CHANNELS[c], out.len()),
                        Question {
                            cumulant: Cumulant::Channel(c),
                            termination: Termination::constant(gamma).expect("valid γ"),
                            policy: TargetPolicy::Constant(action),
                        },
                        gamma == 0.8,
                    ));
                }
            }
        }
    }
    out
}

/// The thesis's nexting learner parameters: λ = 0.9, α = 0.1/‖x‖₁.
pub fn nexting_params() -> LearnerParams {
    LearnerParams::new(StepSize::PerActiveFeature(0.1), 0.9)
}

/// Either implementation behind one interface, for measuring.
pub enum BenchHorde {
    Reference(DemonSet),
    Fast(Box<FastHorde>),
}

impl BenchHorde {
    /// `demons` demons of `workload` over `n` features.
    pub fn build(
        workload: Workload,
        implementation: Implementation,
        demons: usize,
        n: usize,
    ) -> Result<Self, HordeError> {
        match workload {
            Workload::NextingTd => Self::nexting(implementation, demons, n),
            Workload::ConstantGtd => Self::off_policy_many(implementation, demons, n),
            Workload::GibbsGtdRupee => Self::gibbs_monitored(implementation, demons, n, false),
            Workload::GibbsGtdRupeeScalar => Self::gibbs_monitored(implementation, demons, n, true),
        }
    }

    /// `demons` off-policy GTD(λ) demons of thesis §8.4.1 (`scenarios/off-policy-many.toml`):
    /// λ = 0.9, α = (1 − λ)·0.1/‖x‖₁, α_h = 0.01 α; the γ = 0.8 ones with RUPEE_vec (α_ĥ = 5α,
    /// β₀ = (1 − λ)α₀/30).
    pub fn off_policy_many(
        implementation: Implementation,
        demons: usize,
        n: usize,
    ) -> Result<Self, HordeError> {
        let lambda = 0.9;
        let alpha_0 = (1.0 - lambda) * 0.1;
        let alpha = StepSize::PerActiveFeature(alpha_0);
        let params = LearnerParams::new(alpha, lambda)
            .with_alpha_h(StepSize::PerActiveFeature(0.01 * alpha_0));
        let (alpha_hat, beta_0) = (alpha.scaled(5.0), (1.0 - lambda) * alpha_0 / 30.0);
        let questions = off_policy_many_questions(demons);
        Ok(match implementation {
            Implementation::Reference => {
                let mut set = DemonSet::new(n, ACTIONS);
                for (name, q, rupee) in questions {
                    let id = set.add(name, q, LearnerKind::Gtd, &params)?;
                    if rupee {
                        set.monitor_rupee(id, RupeeVec::new(n, alpha_hat, beta_0)?)?;
                    }
                }
                BenchHorde::Reference(set)
            }
            Implementation::Fast => {
                let mut set = FastHorde::new(n, ACTIONS);
                for (name, q, rupee) in questions {
                    if rupee {
                        set.add_with_rupee(name, q, &params, RupeeKind::Vec, alpha_hat, beta_0)?;
                    } else {
                        set.add(name, q, LearnerKind::Gtd, &params)?;
                    }
                }
                BenchHorde::Fast(Box::new(set))
            }
        })
    }

    /// `demons` off-policy GTD(λ) demons with RUPEE_vec on 300 Gibbs policies.
    pub fn gibbs(
        implementation: Implementation,
        demons: usize,
        n: usize,
    ) -> Result<Self, HordeError> {
        Self::gibbs_monitored(implementation, demons, n, false)
    }

    /// `demons` off-policy GTD(λ) demons on 300 Gibbs policies, with RUPEE_scalar when
    /// `scalar`, else RUPEE_vec (the same `α_ĥ` and `β₀`).
    pub fn gibbs_monitored(
        implementation: Implementation,
        demons: usize,
        n: usize,
        scalar: bool,
    ) -> Result<Self, HordeError> {
        let lambda = 0.9;
        let alpha = StepSize::PerActiveFeature((1.0 - lambda) * 0.05);
        let params = LearnerParams::new(alpha, lambda)
            .with_alpha_h(StepSize::PerActiveFeature((1.0 - lambda) * 0.05 * 0.001));
        let (alpha_hat, beta_0) = (alpha.scaled(5.0), (1.0 - lambda) * 0.05 / 100.0);
        let questions = gibbs_questions(demons, n, 300, 11);
        Ok(match implementation {
            Implementation::Reference => {
                let mut set = DemonSet::new(n, ACTIONS);
                for (name, q) in questions {
                    let id = set.add(name, q, LearnerKind::Gtd, &params)?;
                    if scalar {
                        set.monitor_rupee_scalar(id, RupeeScalar::new(n, alpha_hat, beta_0)?)?;
                    } else {
                        set.monitor_rupee(id, RupeeVec::new(n, alpha_hat, beta_0)?)?;
                    }
                }
                BenchHorde::Reference(set)
            }
            Implementation::Fast => {
                let mut set = FastHorde::new(n, ACTIONS);
                for (name, q) in questions {
                    let rupee = if scalar {
                        RupeeKind::Scalar
                    } else {
                        RupeeKind::Vec
                    };
                    set.add_with_rupee(name, q, &params, rupee, alpha_hat, beta_0)?;
                }
                BenchHorde::Fast(Box::new(set))
            }
        })
    }

    /// `demons` nexting demons over `n` features.
    pub fn nexting(
        implementation: Implementation,
        demons: usize,
        n: usize,
    ) -> Result<Self, HordeError> {
        let params = nexting_params();
        let questions = nexting_questions(demons, n, NEXTING_CHANNELS.len(), 7);
        Ok(match implementation {
            Implementation::Reference => {
                let mut set = DemonSet::new(n, 7);
                for (name, q) in questions {
                    set.add(name, q, LearnerKind::Td, &params)?;
                }
                BenchHorde::Reference(set)
            }
            Implementation::Fast => {
                let mut set = FastHorde::new(n, 7);
                for (name, q) in questions {
                    set.add(name, q, LearnerKind::Td, &params)?;
                }
                BenchHorde::Fast(Box::new(set))
            }
        })
    }

    /// One tick.
    pub fn step(&mut self, step: &Step<'_>) -> Result<(), HordeError> {
        match self {
            BenchHorde::Reference(set) => set.step(step),
            BenchHorde::Fast(set) => set.step(step),
        }
    }

    /// The latest predictions.
    pub fn predictions(&self) -> Vec<f64> {
        match self {
            BenchHorde::Reference(set) => set.predictions(),
            BenchHorde::Fast(set) => set.predictions(),
        }
    }
}

/// What one measurement found.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Measurement {
    pub workload: Workload,
    pub implementation: Implementation,
    pub demons: usize,
    pub ticks_measured: usize,
    /// Median wall time of one tick, in milliseconds.
    pub median_ms_per_tick: f64,
    /// Mean and 99th-percentile tick time (the fast path's folds make its ticks uneven).
    pub mean_ms_per_tick: f64,
    pub p99_ms_per_tick: f64,
    /// `demons / median tick time`.
    pub demon_updates_per_second: f64,
    /// The process's peak resident memory (`VmHWM`), when the platform reports it. Pages of
    /// weights no feature has touched yet are not resident, so for the fast path this can be
    /// less than [`state_bytes`](Self::state_bytes).
    pub peak_rss_bytes: Option<u64>,
    /// Bytes of learning state allocated (the fast path's; `None` for the reference).
    pub state_bytes: Option<usize>,
}

/// Measures `implementation` on `demons` demons of `workload`: `warmup` ticks, then ticks until at
/// least `min_ticks` and `min_seconds` are done (at most `max_ticks`); reports the median.
pub fn measure(
    workload: Workload,
    implementation: Implementation,
    demons: usize,
    warmup: usize,
    min_ticks: usize,
    max_ticks: usize,
    min_seconds: f64,
) -> Result<Measurement, HordeError> {
    let stream_len = warmup + max_ticks + 1;
    let (tiles, ticks) = nexting_stream(3, stream_len)?;
    let mut horde = BenchHorde::build(workload, implementation, demons, tiles.n())?;
    let step = |t: usize| Step {
        x_t: &ticks[t].x,
        x_tp1: &ticks[t + 1].x,
        obs_t: &ticks[t].obs,
        obs_tp1: &ticks[t + 1].obs,
        a_t: ticks[t].action,
        mu_t: 1.0 / ACTIONS as f64,
    };
    // Warm up for `warmup` ticks, or 20 s, whichever comes first: the fast path's folds grow
    // with the trace's support, which needs a few hundred ticks to reach its steady size.
    let warmup_started = Instant::now();
    let mut warmed = 0;
    while warmed < warmup && warmup_started.elapsed().as_secs_f64() < 20.0 {
        horde.step(&step(warmed))?;
        warmed += 1;
    }
    let warmup = warmed;
    let mut times = Vec::new();
    let started = Instant::now();
    let mut t = warmup;
    while t < warmup + max_ticks
        && (times.len() < min_ticks || started.elapsed().as_secs_f64() < min_seconds)
    {
        let tick_start = Instant::now();
        horde.step(&step(t))?;
        times.push(tick_start.elapsed().as_secs_f64());
        t += 1;
    }
    let mean = times.iter().sum::<f64>() / times.len() as f64;
    let median = median(&mut times);
    let p99 = times[((times.len() as f64 * 0.99).ceil() as usize).clamp(1, times.len()) - 1];
    Ok(Measurement {
        workload,
        implementation,
        demons,
        ticks_measured: times.len(),
        median_ms_per_tick: median * 1e3,
        mean_ms_per_tick: mean * 1e3,
        p99_ms_per_tick: p99 * 1e3,
        demon_updates_per_second: demons as f64 / median,
        state_bytes: match &horde {
            BenchHorde::Reference(_) => None,
            BenchHorde::Fast(h) => Some(h.state_bytes()),
        },
        peak_rss_bytes: peak_rss_bytes(),
    })
}

/// The median of `values` (sorted in place; they stay sorted).
pub fn median(values: &mut [f64]) -> f64 {
    values.sort_by(f64::total_cmp);
    let n = values.len();
    if n == 0 {
        f64::NAN
    } else if n % 2 == 1 {
        values[n / 2]
    } else {
        0.5 * (values[n / 2 - 1] + values[n / 2])
    }
}

/// Peak resident memory of this process (Linux `VmHWM`), in bytes.
pub fn peak_rss_bytes() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib * 1024)
}

/// Measured memory bandwidth, in bytes per second, of the access pattern of a fast-Horde tick:
/// every thread reads and writes back rows of 256 bytes at random places of a large `f32`
/// array (`bytes` in all; much larger than the caches). Reports read + write bytes.
pub fn memory_bandwidth(bytes: usize, seconds: f64) -> f64 {
    use rayon::prelude::*;
    const ROW: usize = 64;
    let rows = (bytes / 4 / ROW).max(1);
    let mut data = vec![1.0f32; rows * ROW];
    let threads = rayon::current_num_threads();
    let chunk = rows.div_ceil(threads) * ROW;
    let started = Instant::now();
    let mut moved = 0usize;
    while started.elapsed().as_secs_f64() < seconds {
        moved += data
            .par_chunks_mut(chunk)
            .enumerate()
            .map(|(k, part)| {
                let mut rng = ChaCha8Rng::seed_from_u64(k as u64);
                let part_rows = part.len() / ROW;
                let touches = part_rows / 4;
                for _ in 0..touches {
                    let r = rng.random_range(0..part_rows);
                    for v in &mut part[r * ROW..(r + 1) * ROW] {
                        *v = *v * 0.999 + 0.001;
                    }
                }
                touches * ROW * 4 * 2
            })
            .sum::<usize>();
    }
    moved as f64 / started.elapsed().as_secs_f64()
}

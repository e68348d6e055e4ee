//! The GTD(λ) study of thesis chapter 7, as one [`Sweep`].
//!
//! **The chain (§7.1).** On each of the five instances of [`CHAIN_INSTANCES`], GTD(λ = 0.9) runs
//! from `w = h = 0` for 200 episodes, 100 runs, recording the exact RMSPBE at the end of each
//! episode, for every `α ∈ {0.0025, …, 0.32}` (8 values) and
//!
//! * learned `h`, every `α_h ∈ {10⁻⁵, …, 1}` (9 values): the cells of Table 7.1 (best mean RMSPBE
//!   over the last 50 episodes) and Table 7.3 (best mean total-difference, eq. 7.3, between `h`
//!   and `h*(w)` over the first 100 episodes);
//! * `α_h = 0` (the correction never learned);
//! * `h = h*(w_t)` before every update, `h*` computed from the MDP (eq. 7.1).
//!
//! Fig. 7.4's four variants are the best cell of each: MSPBE-tuned (Table 7.1's), similarity-tuned
//! (Table 7.3's), `α_h = 0` and `h*` with the α of lowest RMSPBE over the last 50 episodes. The
//! thesis ran fresh 1000-run curves with the chosen parameters; here a curve is the chosen cell's
//! own run average (100 runs in the full study), so selection and curve share their runs.
//!
//! **Baird's counterexample (§7.2).** From `w₀ = (1,1,1,1,1,1,10,1)` and `h = 0`, 5000 steps,
//! 200 runs, the exact RMSPBE (of the learner's own λ) after every step, for every
//! `α ∈ 0.1·2^{−1…−20}` and
//!
//! * GTD(λ), `λ ∈ {0, 0.5, 0.9}`, learned `h` with `α_h = ηα`, `η ∈ 1.5^{−2…12}`: the heat maps of
//!   Fig. 7.7 (mean RMSPBE over the 5000 steps) and, at λ = 0, the best GTD(0) of Fig. 7.6;
//! * GTD(0) with `α_h = 0`, GTD(0) with `h = h*(w_t)`, and off-policy TD(0).
//!
//! Fig. 7.6 shows GTD(0) with learned `h` at its best (α, η), GTD(0) with `h*` at its best α,
//! GTD(0) with `α_h = 0` and off-policy TD(0) at the learned-`h` variant's α (as the thesis did:
//! every α diverged for `α_h = 0`), and GTD(λ = 0.9) at GTD(0)'s best (α, η). A run whose weights
//! stop being finite is stopped and counts as diverged; its RMSPBE is infinite from there on.
//!
//! **Seeds.** Run `r` of a problem instance draws its transitions from one ChaCha8 stream,
//! the same for every parameter cell (the thesis reset its seed "to the same value for all
//! algorithm instances"), so cells differ by their parameters only and any cell can run alone.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use super::StudyError;
use super::objective::Objective;
use super::sweep::Sweep;
use horde_core::learners::{Gtd, OffPolicyTd};
use horde_core::mdp::{
    BAIRD_INITIAL_WEIGHTS, CHAIN_INSTANCES, ChainInstance, FiniteMdp, MspbeModel, baird,
};
use horde_core::{Learner, LearnerParams, StepSize};

/// Thesis Table 7.1: `(α, α_h)` of lowest RMSPBE, in the order of [`CHAIN_INSTANCES`].
pub const THESIS_TABLE_7_1: [(f64, f64); 5] = [
    (0.01, 0.01),
    (0.01, 0.1),
    (0.01, 0.0001),
    (0.01, 0.01),
    (0.08, 0.01),
];

/// Thesis Table 7.3: `(α, α_h)` of lowest total-difference, in the order of [`CHAIN_INSTANCES`].
pub const THESIS_TABLE_7_3: [(f64, f64); 5] = [
    (0.0025, 0.01),
    (0.005, 0.01),
    (0.005, 0.01),
    (0.0025, 0.01),
    (0.04, 0.1),
];

/// Thesis §7.2.2: GTD(0) with learned `h` was best at `α = 0.0125`, `η = α_h/α = 3.375`.
pub const THESIS_BAIRD_LEARNED_H: (f64, f64) = (0.0125, 3.375);

/// Thesis §7.2.2: GTD(0) with `h = h*` was best at `α = 0.025`.
pub const THESIS_BAIRD_H_STAR_ALPHA: f64 = 0.025;

/// The chain part of the study.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ChainConfig {
    /// GTD(λ)'s trace decay (0.9 in the thesis).
    pub lambda: f64,
    pub alphas: Vec<f64>,
    /// The learned-`h` cells' secondary step sizes.
    pub alpha_hs: Vec<f64>,
    pub episodes: usize,
    pub runs: usize,
    /// Table 7.1's criterion: the mean RMSPBE over the last this many episodes.
    pub last_episodes: usize,
    /// Table 7.3's criterion: the mean total-difference over the first this many episodes.
    pub similarity_episodes: usize,
}

/// The Baird part of the study.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BairdConfig {
    /// The heat maps' trace decays; 0 must be among them (the GTD(0) variants).
    pub lambdas: Vec<f64>,
    pub alphas: Vec<f64>,
    /// `η = α_h / α` of the learned-`h` cells.
    pub etas: Vec<f64>,
    pub steps: usize,
    pub runs: usize,
    /// How many log-spaced steps of the learning curves are kept.
    pub curve_points: usize,
}

/// The whole study: which cells, how long, and the seed of every run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GtdStudyConfig {
    /// `"full"`, `"quick"` or a name of one's own.
    pub name: String,
    pub seed: u64,
    pub chain: ChainConfig,
    pub baird: BairdConfig,
}

/// `0.1 · 2^{−k}`, `k = 1…20` (thesis §7.2.2).
fn baird_alphas(ks: impl Iterator<Item = i32>) -> Vec<f64> {
    ks.map(|k| 0.1 * 2f64.powi(-k)).collect()
}

/// `1.5^k`, `k = −2…12` (thesis §7.2.2).
fn baird_etas(ks: impl Iterator<Item = i32>) -> Vec<f64> {
    ks.map(|k| 1.5f64.powi(k)).collect()
}

impl GtdStudyConfig {
    /// The thesis's grids, runs and lengths (§7.1.2, §7.2.2).
    pub fn full() -> Self {
        Self {
            name: "full".into(),
            seed: 7,
            chain: ChainConfig {
                lambda: 0.9,
                alphas: vec![0.0025, 0.005, 0.01, 0.02, 0.04, 0.08, 0.16, 0.32],
                alpha_hs: vec![1e-5, 1e-4, 1e-3, 1e-2, 1e-1, 0.25, 0.5, 0.75, 1.0],
                episodes: 200,
                runs: 100,
                last_episodes: 50,
                similarity_episodes: 100,
            },
            baird: BairdConfig {
                lambdas: vec![0.0, 0.5, 0.9],
                alphas: baird_alphas(1..=20),
                etas: baird_etas(-2..=12),
                steps: 5000,
                runs: 200,
                curve_points: 60,
            },
        }
    }

    /// The same grids, thinned, with fewer runs: a few seconds of work that still shows the
    /// qualitative results.
    pub fn quick() -> Self {
        Self {
            name: "quick".into(),
            seed: 7,
            chain: ChainConfig {
                lambda: 0.9,
                alphas: vec![0.0025, 0.01, 0.04, 0.08],
                alpha_hs: vec![1e-4, 1e-2, 1e-1, 1.0],
                episodes: 200,
                runs: 30,
                last_episodes: 50,
                similarity_episodes: 100,
            },
            baird: BairdConfig {
                lambdas: vec![0.0, 0.5, 0.9],
                alphas: baird_alphas([2, 3, 4, 6, 8, 11, 14].into_iter()),
                etas: baird_etas([0, 3, 6].into_iter()),
                steps: 5000,
                runs: 10,
                curve_points: 40,
            },
        }
    }

    /// Checks the grids and lengths; the cells are built from a checked configuration only.
    pub fn check(&self) -> Result<(), StudyError> {
        let bad = |m: String| Err(StudyError::InvalidConfig(m));
        let c = &self.chain;
        let b = &self.baird;
        for (name, grid) in [
            ("chain.alphas", &c.alphas),
            ("chain.alpha_hs", &c.alpha_hs),
            ("baird.alphas", &b.alphas),
            ("baird.etas", &b.etas),
            ("baird.lambdas", &b.lambdas),
        ] {
            if grid.is_empty() {
                return bad(format!("{name} is empty"));
            }
            if let Some(v) = grid.iter().find(|v| !v.is_finite() || **v < 0.0) {
                return bad(format!("{name} holds {v}: values must be finite and ≥ 0"));
            }
        }
        for (name, grid) in [("chain.alphas", &c.alphas), ("baird.alphas", &b.alphas)] {
            if grid.contains(&0.0) {
                return bad(format!("{name} holds 0: a step size must be > 0"));
            }
        }
        for lambda in b.lambdas.iter().chain([&c.lambda]) {
            horde_core::learners::check_lambda(*lambda)?;
        }
        if !b.lambdas.contains(&0.0) {
            return bad("baird.lambdas must hold 0 (the GTD(0) variants of Fig. 7.6)".into());
        }
        if c.runs == 0 || b.runs == 0 {
            return bad("runs must be ≥ 1".into());
        }
        if c.episodes == 0 || c.last_episodes == 0 || c.last_episodes > c.episodes {
            return bad(format!(
                "chain.last_episodes = {} must lie in 1..=episodes ({})",
                c.last_episodes, c.episodes
            ));
        }
        if c.similarity_episodes == 0 || c.similarity_episodes > c.episodes {
            return bad(format!(
                "chain.similarity_episodes = {} must lie in 1..=episodes ({})",
                c.similarity_episodes, c.episodes
            ));
        }
        if b.steps == 0 || b.curve_points < 2 {
            return bad("baird.steps must be ≥ 1 and baird.curve_points ≥ 2".into());
        }
        Ok(())
    }
}

/// How GTD(λ)'s secondary weights `h` are obtained.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Secondary {
    /// Learned with step size `α_h > 0` (`h` starts at 0).
    Learned,
    /// `α_h = 0`: `h` stays 0 and the correction vanishes.
    Zero,
    /// `h = h*(w_t) = C⁺(b − Aw_t)` before every update (thesis eq. 7.1).
    HStar,
}

impl Secondary {
    pub fn label(self) -> &'static str {
        match self {
            Secondary::Learned => "learned h",
            Secondary::Zero => "α_h = 0",
            Secondary::HStar => "h = h*",
        }
    }
}

/// The learner of a Baird cell.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BairdLearner {
    /// GTD(λ), with its [`Secondary`] variant.
    Gtd,
    /// Importance-sampled off-policy TD(λ) (no secondary weights).
    OffPolicyTd,
}

/// One cell of the study.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum GtdCell {
    Chain {
        /// Index into [`CHAIN_INSTANCES`].
        instance: usize,
        alpha: f64,
        alpha_h: f64,
        secondary: Secondary,
    },
    Baird {
        learner: BairdLearner,
        lambda: f64,
        alpha: f64,
        /// `α_h / α` (0 unless learned).
        eta: f64,
        secondary: Secondary,
    },
}

/// What a chain cell gives: run averages (over the cell's runs) at the end of each episode.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ChainRow {
    pub instance: usize,
    pub p_mu: f64,
    pub p_pi: f64,
    pub secondary: Secondary,
    pub alpha: f64,
    pub alpha_h: f64,
    /// RMSPBE of `w = 0`.
    pub initial_rmspbe: f64,
    /// Table 7.1's criterion: mean RMSPBE over the last `last_episodes` episodes.
    pub rmspbe_last: Option<f64>,
    /// Table 7.3's criterion: mean total-difference of `h` and `h*(w)` over the first
    /// `similarity_episodes` episodes (learned `h` only).
    pub total_difference_first: Option<f64>,
    /// Mean RMSPBE at the end of episode `k` (`k = 0`: before learning); `None` where a run's
    /// weights were not finite.
    pub curve: Vec<Option<f64>>,
}

/// What a Baird cell gives, over the cell's runs.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BairdRow {
    pub learner: BairdLearner,
    pub secondary: Secondary,
    pub lambda: f64,
    pub alpha: f64,
    pub eta: f64,
    /// RMSPBE of `w₀`.
    pub initial_rmspbe: f64,
    /// Fig. 7.7's measure: the mean over runs of each run's mean RMSPBE over all steps; `None`
    /// when a run diverged.
    pub mean_rmspbe: Option<f64>,
    /// Mean over runs of the mean RMSPBE over the last 10 % of the steps.
    pub final_rmspbe: Option<f64>,
    /// Runs whose weights stopped being finite.
    pub diverged_runs: usize,
    /// Runs that ended (last 10 % of the steps) with a higher RMSPBE than `w₀`'s.
    pub worse_runs: usize,
    /// The largest `‖w_t‖ / ‖w₀‖` of any step of any run; `None` when a run diverged.
    pub max_weight_growth: Option<f64>,
    /// Mean RMSPBE after each step of [`curve_steps`]; `None` where a run had diverged.
    pub curve: Vec<Option<f64>>,
}

/// One row of the study.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "problem", rename_all = "snake_case")]
pub enum GtdRow {
    Chain(ChainRow),
    Baird(BairdRow),
}

/// About `points` log-spaced steps in `1..=steps`, increasing, with 1 and `steps`.
pub fn curve_steps(steps: usize, points: usize) -> Vec<usize> {
    let mut out: Vec<usize> = (0..points)
        .map(|j| {
            let t = (steps as f64).powf(j as f64 / (points - 1).max(1) as f64);
            (t.round() as usize).clamp(1, steps)
        })
        .collect();
    out.dedup();
    if out.last() != Some(&steps) {
        out.push(steps);
    }
    out
}

fn finite(x: f64) -> Option<f64> {
    x.is_finite().then_some(x)
}

fn norm(w: &[f64]) -> f64 {
    w.iter().map(|x| x * x).sum::<f64>().sqrt()
}

/// Stream tags of the ChaCha8 runs, so that the problems never share a stream.
const CHAIN_STREAM: u64 = 1 << 40;
const BAIRD_STREAM: u64 = 2 << 40;

/// The GTD(λ) study (see the module doc).
#[derive(Clone, Debug)]
pub struct GtdStudy {
    config: GtdStudyConfig,
    chains: Vec<FiniteMdp>,
    baird: FiniteMdp,
}

impl GtdStudy {
    /// Checks the configuration and builds the MDPs.
    pub fn new(config: GtdStudyConfig) -> Result<Self, StudyError> {
        config.check()?;
        let chains = CHAIN_INSTANCES
            .iter()
            .map(ChainInstance::mdp)
            .collect::<Result<_, _>>()?;
        Ok(Self {
            config,
            chains,
            baird: baird(),
        })
    }

    pub fn config(&self) -> &GtdStudyConfig {
        &self.config
    }

    fn rng(&self, stream: u64) -> ChaCha8Rng {
        let mut rng = ChaCha8Rng::seed_from_u64(self.config.seed);
        rng.set_stream(stream);
        rng
    }

    fn params(alpha: f64, alpha_h: f64, lambda: f64) -> horde_core::CheckedParams {
        LearnerParams::new(StepSize::Constant(alpha), lambda)
            .with_alpha_h(StepSize::Constant(alpha_h))
            .check()
            .expect("the configuration was checked")
    }

    fn run_chain(
        &self,
        instance: usize,
        alpha: f64,
        alpha_h: f64,
        secondary: Secondary,
    ) -> ChainRow {
        let c = &self.config.chain;
        let mdp = &self.chains[instance];
        let model = MspbeModel::new(mdp, c.lambda).expect("the chain's λ-model exists");
        let mut objective = Objective::new(&model);
        let params = Self::params(alpha, alpha_h, c.lambda);
        let n = mdp.n_features();
        let initial_rmspbe = objective.rmspbe(&vec![0.0; n]);
        let mut curve = vec![0.0; c.episodes + 1];
        let (mut last_sum, mut similarity_sum) = (0.0, 0.0);
        let (mut h_star, mut w_t) = (vec![0.0; n], vec![0.0; n]);
        for run in 0..c.runs {
            let mut rng = self.rng(CHAIN_STREAM + ((instance as u64) << 32) + run as u64);
            let mut gtd = Gtd::new(n, &params);
            let mut s = mdp.reset(&mut rng);
            let mut gamma_t = 0.0;
            let mut episode = 0;
            curve[0] += initial_rmspbe;
            while episode < c.episodes {
                let sample = mdp.step(s, &mut rng);
                if secondary == Secondary::HStar {
                    w_t.copy_from_slice(gtd.weights());
                    objective.h_star(&w_t, gtd.secondary_weights_mut());
                }
                gtd.update(&mdp.transition(s, &sample, gamma_t));
                gamma_t = sample.gamma_tp1;
                s = sample.next_state;
                if sample.gamma_tp1 == 0.0 {
                    episode += 1;
                    let r = objective.rmspbe(gtd.weights());
                    curve[episode] += r;
                    if episode > c.episodes - c.last_episodes {
                        last_sum += r;
                    }
                    if secondary == Secondary::Learned && episode <= c.similarity_episodes {
                        w_t.copy_from_slice(gtd.weights());
                        objective.h_star(&w_t, &mut h_star);
                        similarity_sum +=
                            objective.total_difference(gtd.secondary_weights(), &h_star);
                    }
                }
            }
        }
        let runs = c.runs as f64;
        let p = CHAIN_INSTANCES[instance];
        ChainRow {
            instance,
            p_mu: p.p_mu,
            p_pi: p.p_pi,
            secondary,
            alpha,
            alpha_h,
            initial_rmspbe,
            rmspbe_last: finite(last_sum / (runs * c.last_episodes as f64)),
            total_difference_first: (secondary == Secondary::Learned)
                .then(|| finite(similarity_sum / (runs * c.similarity_episodes as f64)))
                .flatten(),
            curve: curve.iter().map(|v| finite(v / runs)).collect(),
        }
    }

    fn run_baird(
        &self,
        learner: BairdLearner,
        lambda: f64,
        alpha: f64,
        eta: f64,
        secondary: Secondary,
    ) -> BairdRow {
        let b = &self.config.baird;
        let mdp = &self.baird;
        let model = MspbeModel::new(mdp, lambda).expect("Baird's λ-model exists");
        let mut objective = Objective::new(&model);
        let alpha_h = if secondary == Secondary::Learned {
            eta * alpha
        } else {
            0.0
        };
        let params = Self::params(alpha, alpha_h, lambda);
        let w0 = BAIRD_INITIAL_WEIGHTS;
        let initial_rmspbe = objective.rmspbe(&w0);
        let checkpoints = curve_steps(b.steps, b.curve_points);
        let tail = (b.steps / 10).max(1);
        let mut curve = vec![0.0; checkpoints.len()];
        let mut w_t = vec![0.0; w0.len()];
        let (mut mean_sum, mut final_sum, mut max_growth) = (0.0, 0.0, 1.0_f64);
        let (mut diverged_runs, mut worse_runs) = (0, 0);
        for run in 0..b.runs {
            let mut rng = self.rng(BAIRD_STREAM + run as u64);
            let mut gtd = Gtd::new(w0.len(), &params);
            let mut td = OffPolicyTd::new(w0.len(), &params);
            let l: &mut dyn Learner = match learner {
                BairdLearner::Gtd => &mut gtd,
                BairdLearner::OffPolicyTd => &mut td,
            };
            l.weights_mut().copy_from_slice(&w0);
            let mut s = mdp.reset(&mut rng);
            let (mut gamma_t, mut run_sum, mut tail_sum) = (0.0, 0.0, 0.0);
            let mut next_checkpoint = 0;
            let mut diverged = false;
            for t in 1..=b.steps {
                let sample = mdp.step(s, &mut rng);
                if secondary == Secondary::HStar {
                    w_t.copy_from_slice(gtd.weights());
                    objective.h_star(&w_t, gtd.secondary_weights_mut());
                }
                let l: &mut dyn Learner = match learner {
                    BairdLearner::Gtd => &mut gtd,
                    BairdLearner::OffPolicyTd => &mut td,
                };
                l.update(&mdp.transition(s, &sample, gamma_t));
                gamma_t = sample.gamma_tp1;
                s = sample.next_state;
                let r = objective.rmspbe(l.weights());
                if !r.is_finite() {
                    diverged = true;
                    break;
                }
                max_growth = max_growth.max(norm(l.weights()) / norm(&w0));
                run_sum += r;
                if t > b.steps - tail {
                    tail_sum += r;
                }
                if checkpoints[next_checkpoint] == t {
                    curve[next_checkpoint] += r;
                    next_checkpoint += 1;
                }
            }
            if diverged {
                diverged_runs += 1;
                worse_runs += 1;
                curve[next_checkpoint..]
                    .iter_mut()
                    .for_each(|v| *v = f64::INFINITY);
                mean_sum = f64::INFINITY;
                final_sum = f64::INFINITY;
                max_growth = f64::INFINITY;
            } else {
                mean_sum += run_sum / b.steps as f64;
                let run_final = tail_sum / tail as f64;
                final_sum += run_final;
                worse_runs += usize::from(run_final > initial_rmspbe);
            }
        }
        let runs = b.runs as f64;
        BairdRow {
            learner,
            secondary,
            lambda,
            alpha,
            eta,
            initial_rmspbe,
            mean_rmspbe: finite(mean_sum / runs),
            final_rmspbe: finite(final_sum / runs),
            diverged_runs,
            worse_runs,
            max_weight_growth: finite(max_growth),
            curve: curve.iter().map(|v| finite(v / runs)).collect(),
        }
    }
}

impl Sweep for GtdStudy {
    type Cell = GtdCell;
    type Row = GtdRow;

    fn name(&self) -> &'static str {
        "gtd"
    }

    fn config(&self) -> serde_json::Value {
        serde_json::to_value(&self.config).expect("the configuration serialises")
    }

    /// Chain cells first (per instance: learned `h` over α × α_h, then `α_h = 0` and `h*` over
    /// α), then Baird cells (per λ: learned `h` over α × η; then, at λ = 0, `α_h = 0`, `h*` and
    /// off-policy TD(0) over α).
    fn cells(&self) -> Vec<GtdCell> {
        let c = &self.config.chain;
        let b = &self.config.baird;
        let mut cells = Vec::new();
        for instance in 0..CHAIN_INSTANCES.len() {
            for &alpha in &c.alphas {
                for &alpha_h in &c.alpha_hs {
                    cells.push(GtdCell::Chain {
                        instance,
                        alpha,
                        alpha_h,
                        secondary: Secondary::Learned,
                    });
                }
            }
            for secondary in [Secondary::Zero, Secondary::HStar] {
                for &alpha in &c.alphas {
                    cells.push(GtdCell::Chain {
                        instance,
                        alpha,
                        alpha_h: 0.0,
                        secondary,
                    });
                }
            }
        }
        for &lambda in &b.lambdas {
            for &alpha in &b.alphas {
                for &eta in &b.etas {
                    cells.push(GtdCell::Baird {
                        learner: BairdLearner::Gtd,
                        lambda,
                        alpha,
                        eta,
                        secondary: Secondary::Learned,
                    });
                }
            }
        }
        for (learner, secondary) in [
            (BairdLearner::Gtd, Secondary::Zero),
            (BairdLearner::Gtd, Secondary::HStar),
            (BairdLearner::OffPolicyTd, Secondary::Zero),
        ] {
            for &alpha in &b.alphas {
                cells.push(GtdCell::Baird {
                    learner,
                    lambda: 0.0,
                    alpha,
                    eta: 0.0,
                    secondary,
                });
            }
        }
        cells
    }

    fn run_cell(&self, cell: &GtdCell) -> GtdRow {
        match *cell {
            GtdCell::Chain {
                instance,
                alpha,
                alpha_h,
                secondary,
            } => GtdRow::Chain(self.run_chain(instance, alpha, alpha_h, secondary)),
            GtdCell::Baird {
                learner,
                lambda,
                alpha,
                eta,
                secondary,
            } => GtdRow::Baird(self.run_baird(learner, lambda, alpha, eta, secondary)),
        }
    }
}

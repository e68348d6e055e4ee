//! The Markov chain of thesis §7.1 and RUPEE on it (§8.3).
//!
//! Five non-terminal states with the dependent features of Sutton et al. (2009) (3 features),
//! terminations −1 / +1 at the ends, restart in the middle, the five `p_μ/p_π` instances of the
//! thesis, λ = 0.9, and the exact RMSPBE of `horde::mdp` recorded at the end of each episode.
//!
//! Parameters (GTD(λ)): the thesis's Table 7.1, `α = 0.01` (0.08 on.95/.95) and
//! `α_h = 0.01, 0.1, 0.0001, 0.01, 0.01`. The sweep in [`sweep_gtd_step_sizes`] (thesis grid,
//! best mean RMSPBE over the last 50 of 200 episodes, 20 runs) picked the same α in every
//! instance; its best α_h differ from Table 7.1 where the RMSPBE hardly depends on α_h (the
//! sweep's best is 0 to 4 % lower on the first three instances, 9 % on.6/.4 with α_h = 1e-5,
//! 5 % on.95/.95 with α_h = 0.75), so the thesis's values are kept.
//!
//! Parameters (RUPEE_vec): one setting for all instances, `α_ĥ = 0.05`, `β₀ = 0.001`, the best
//! mean per-run correlation over the thesis's grids (§8.3.1) in [`sweep_rupee_parameters`]
//! (seeds 0–19; the tests below use other seeds). A small β₀ makes `d̄` nearly a sample average
//! of δe over the 200 episodes (about 1800 steps), which the sweep preferred to faster averages.
//!
//! Every number asserted is measured on the runs the test has just made (seeded ChaCha8).

use horde_twin::horde::learners::Gtd;
use horde_twin::horde::mdp::{CHAIN_INSTANCES, ChainInstance, MspbeModel};
use horde_twin::horde::{Learner, LearnerParams, RupeeScalar, RupeeVec, StepSize};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

const LAMBDA: f64 = 0.9;
const EPISODES: usize = 200;
const RUNS: u64 = 30;
/// Seeds of the tests; the sweeps use seeds 0..20.
const FIRST_SEED: u64 = 1000;

/// GTD(λ) step sizes `(α, α_h)` of thesis Table 7.1, in the order of [`CHAIN_INSTANCES`].
const TABLE_7_1: [(f64, f64); 5] = [
    (0.01, 0.01),
    (0.01, 0.1),
    (0.01, 0.0001),
    (0.01, 0.01),
    (0.08, 0.01),
];

/// RUPEE's `(α_ĥ, β₀)`.
const RUPEE: (f64, f64) = (0.05, 0.001);

/// A negation of `w` at the start of an episode (thesis §8.3.2).
#[derive(Clone, Copy)]
struct Negate(usize);

/// What one run records at the end of each episode (index 0: before learning).
struct Record {
    rmspbe: Vec<f64>,
    rupee_vec: Vec<f64>,
    rupee_scalar: Vec<f64>,
}

fn run(
    instance: ChainInstance,
    (alpha, alpha_h): (f64, f64),
    (alpha_hat, beta_0): (f64, f64),
    episodes: usize,
    seed: u64,
    negate: Option<Negate>,
) -> Record {
    let mdp = instance.mdp().unwrap();
    let model = MspbeModel::new(&mdp, LAMBDA).unwrap();
    let params = LearnerParams::new(StepSize::Constant(alpha), LAMBDA)
        .with_alpha_h(StepSize::Constant(alpha_h))
        .check()
        .unwrap();
    let n = mdp.n_features();
    let mut gtd = Gtd::new(n, &params);
    let mut rupee_vec = RupeeVec::new(n, StepSize::Constant(alpha_hat), beta_0).unwrap();
    let mut rupee_scalar = RupeeScalar::new(n, StepSize::Constant(alpha_hat), beta_0).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut s = mdp.reset(&mut rng);
    let mut gamma_t = 0.0;
    let mut record = Record {
        rmspbe: vec![model.rmspbe(gtd.weights())],
        rupee_vec: vec![0.0],
        rupee_scalar: vec![0.0],
    };
    let mut episode = 0;
    while episode < episodes {
        let sample = mdp.step(s, &mut rng);
        let tr = mdp.transition(s, &sample, gamma_t);
        let delta = gtd.update(&tr);
        let e = gtd.trace().expect("GTD(λ) has a trace");
        rupee_vec.update(delta, e, tr.x_t);
        rupee_scalar.update(delta, e, tr.x_t);
        gamma_t = sample.gamma_tp1;
        s = sample.next_state;
        if sample.gamma_tp1 == 0.0 {
            episode += 1;
            if negate.is_some_and(|Negate(at)| at == episode) {
                gtd.weights_mut().iter_mut().for_each(|w| *w = -*w);
            }
            record.rmspbe.push(model.rmspbe(gtd.weights()));
            record.rupee_vec.push(rupee_vec.value());
            record.rupee_scalar.push(rupee_scalar.value());
        }
    }
    record
}

/// Pearson's correlation coefficient (NaN when one series is constant).
fn pearson(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len() as f64;
    let (mean_a, mean_b) = (a.iter().sum::<f64>() / n, b.iter().sum::<f64>() / n);
    let (mut s_ab, mut s_aa, mut s_bb) = (0.0, 0.0, 0.0);
    for (x, y) in a.iter().zip(b) {
        s_ab += (x - mean_a) * (y - mean_b);
        s_aa += (x - mean_a) * (x - mean_a);
        s_bb += (y - mean_b) * (y - mean_b);
    }
    s_ab / (s_aa * s_bb).sqrt()
}

fn mean(values: &[f64]) -> f64 {
    values.iter().sum::<f64>() / values.len() as f64
}

/// GTD(λ = 0.9) lowers the exact RMSPBE on all five chain instances (thesis §7.1.4, Fig. 7.4,
/// "MSPBE-tuned" curves). Over 30 runs of 200 episodes from `w = h = 0`, the RMSPBE averaged
/// over the last 50 episodes and over runs is below the initial RMSPBE by more than a factor 3
/// in every instance (measured: ÷4.9, ÷17, ÷17, ÷4.7, ÷82), and in every single run the mean
/// RMSPBE over its last 50 episodes is below its initial RMSPBE by more than a factor 1.5
/// (measured: the worst run of each instance ÷1.9, ÷8.8, ÷8.4, ÷2.2, ÷45).
#[test]
fn gtd_lambda_lowers_the_rmspbe_on_every_chain_instance() {
    for (instance, &step_sizes) in CHAIN_INSTANCES.iter().zip(&TABLE_7_1) {
        let (mut initial, mut last_50, mut worst_run) = (0.0, 0.0, f64::INFINITY);
        for seed in FIRST_SEED..FIRST_SEED + RUNS {
            let r = run(*instance, step_sizes, RUPEE, EPISODES, seed, None);
            let run_last_50 = mean(&r.rmspbe[EPISODES - 49..]);
            worst_run = worst_run.min(r.rmspbe[0] / run_last_50);
            initial += r.rmspbe[0];
            last_50 += run_last_50;
        }
        let (initial, last_50) = (initial / RUNS as f64, last_50 / RUNS as f64);
        let factor = initial / last_50;
        println!(
            "GTD(0.9) {instance} (α, α_h) = {step_sizes:?}: RMSPBE {initial:.4} → {last_50:.4} \
             (last 50 episodes, mean of {RUNS} runs): ÷{factor:.1}; worst run ÷{worst_run:.1}"
        );
        assert!(factor > 3.0, "{instance}: RMSPBE fell only ÷{factor}");
        assert!(
            worst_run > 1.5,
            "{instance}: a run's RMSPBE fell only ÷{worst_run}"
        );
    }
}

/// RUPEE_vec, computed from GTD(λ)'s own δ_t, e_t and x_t on every step, correlates with the
/// exact RMSPBE over a learning run (thesis §8.3.1, Fig. 8.1, "correlation" column). For each
/// instance: 30 runs of 200 episodes; in each run, the Pearson correlation of the 200 pairs
/// (RUPEE_vec, RMSPBE) recorded at the end of each episode; then its mean over runs. Measured:
/// 0.75, 0.78, 0.77, 0.55, 0.78; asserted > 0.6, and > 0.4 on.6/.4.
///
/// The.6/.4 instance is weaker, as in the thesis (§8.3.1: there every estimator but RMSPBE1
/// and RMSPBE2 kept a bias). In our runs RUPEE_vec starts below the RMSPBE (ĥ = 0) and stays
/// flat over the first 10 episodes (mean 0.29 → 0.29) while the RMSPBE falls (0.37 → 0.33),
/// and its per-run noise is large against the RMSPBE's range; we have not pinned down more.
/// The run-averaged curves correlate better (0.96–0.99 on the first four instances; 0.78 on
///.95/.95, where α = 0.08 makes the RMSPBE drop within a few episodes, faster than ĥ follows).
/// RUPEE_scalar is printed for comparison: lower than RUPEE_vec in every instance (0.27 on
///.6/.4), as the thesis found.
#[test]
fn rupee_vec_correlates_with_the_rmspbe() {
    for (instance, &step_sizes) in CHAIN_INSTANCES.iter().zip(&TABLE_7_1) {
        let (mut per_run_vec, mut per_run_scalar) = (Vec::new(), Vec::new());
        let mut mean_rupee = vec![0.0; EPISODES];
        let mut mean_rmspbe = vec![0.0; EPISODES];
        for seed in FIRST_SEED..FIRST_SEED + RUNS {
            let r = run(*instance, step_sizes, RUPEE, EPISODES, seed, None);
            per_run_vec.push(pearson(&r.rupee_vec[1..], &r.rmspbe[1..]));
            per_run_scalar.push(pearson(&r.rupee_scalar[1..], &r.rmspbe[1..]));
            for k in 0..EPISODES {
                mean_rupee[k] += r.rupee_vec[k + 1] / RUNS as f64;
                mean_rmspbe[k] += r.rmspbe[k + 1] / RUNS as f64;
            }
        }
        let correlation = mean(&per_run_vec);
        let lowest = per_run_vec.iter().copied().fold(f64::INFINITY, f64::min);
        println!(
            "RUPEE_vec {instance}: mean per-run correlation with the RMSPBE {correlation:.3} \
             (lowest run {lowest:.3}); correlation of the mean curves {:.3}; RUPEE_scalar {:.3}; \
             final mean RUPEE_vec {:.4} vs RMSPBE {:.4}",
            pearson(&mean_rupee, &mean_rmspbe),
            mean(&per_run_scalar),
            mean_rupee[EPISODES - 1],
            mean_rmspbe[EPISODES - 1],
        );
        let threshold = if instance.p_mu == 0.6 { 0.4 } else { 0.6 };
        assert!(
            correlation > threshold,
            "{instance}: correlation {correlation} ≤ {threshold}"
        );
    }
}

/// RUPEE_vec reacts to a sudden change (thesis §8.3.2, Fig. 8.2): negating `w` at the end of
/// episode 200 makes the RMSPBE jump, and RUPEE_vec, averaged over runs, rises over the next 20
/// episodes while GTD(λ) relearns: asserted ×1.5 (measured ×3.8 to ×12; the RMSPBE jumps ×9 to
/// ×160).
#[test]
fn rupee_vec_tracks_a_negation_of_the_weights() {
    let at = EPISODES;
    for (instance, &step_sizes) in CHAIN_INSTANCES.iter().zip(&TABLE_7_1) {
        let (mut before, mut after, mut rmspbe_before, mut rmspbe_after) = (0.0, 0.0, 0.0, 0.0);
        for seed in FIRST_SEED..FIRST_SEED + RUNS {
            let r = run(
                *instance,
                step_sizes,
                RUPEE,
                at + 20,
                seed,
                Some(Negate(at)),
            );
            before += r.rupee_vec[at - 1] / RUNS as f64;
            after += r.rupee_vec[at + 20] / RUNS as f64;
            rmspbe_before += r.rmspbe[at - 1] / RUNS as f64;
            rmspbe_after += r.rmspbe[at] / RUNS as f64;
        }
        println!(
            "negation {instance}: RMSPBE {rmspbe_before:.4} → {rmspbe_after:.4} at the negation; \
             RUPEE_vec {before:.4} before → {after:.4} 20 episodes later"
        );
        assert!(rmspbe_after > 2.0 * rmspbe_before);
        assert!(
            after > 1.5 * before,
            "{instance}: RUPEE_vec {before} → {after}"
        );
    }
}

/// The GTD(λ) step-size sweep behind [`TABLE_7_1`] (thesis §7.1.2 grid), run once by hand:
/// `cargo test --test chain -- --ignored --nocapture sweep_gtd`.
#[test]
#[ignore = "parameter sweep, run by hand"]
fn sweep_gtd_step_sizes() {
    let alphas = [0.0025, 0.005, 0.01, 0.02, 0.04, 0.08, 0.16, 0.32];
    let alpha_hs = [1e-5, 1e-4, 1e-3, 1e-2, 1e-1, 0.25, 0.5, 0.75, 1.0];
    for (instance, &table) in CHAIN_INSTANCES.iter().zip(&TABLE_7_1) {
        let mut results = Vec::new();
        for &alpha in &alphas {
            for &alpha_h in &alpha_hs {
                let last_50 = (0..20)
                    .map(|seed| {
                        let r = run(*instance, (alpha, alpha_h), RUPEE, EPISODES, seed, None);
                        mean(&r.rmspbe[EPISODES - 49..])
                    })
                    .sum::<f64>()
                    / 20.0;
                results.push((last_50, alpha, alpha_h));
            }
        }
        results.sort_by(|a, b| a.0.total_cmp(&b.0));
        let at_table = results
            .iter()
            .find(|r| (r.1, r.2) == table)
            .expect("Table 7.1 is in the grid");
        println!(
            "{instance}: best RMSPBE (last 50) {:.4} at α = {}, α_h = {}; Table 7.1 {table:?}: {:.4}",
            results[0].0, results[0].1, results[0].2, at_table.0
        );
    }
}

/// The RUPEE_vec sweep behind [`RUPEE`] (thesis §8.3.1 grids), run once by hand:
/// `cargo test --test chain -- --ignored --nocapture sweep_rupee`. Prints the mean per-run
/// correlation averaged over the five instances for each `(α_ĥ, β₀)`.
#[test]
#[ignore = "parameter sweep, run by hand"]
fn sweep_rupee_parameters() {
    let alpha_hats = [1e-5, 1e-4, 1e-3, 1e-2, 0.05, 0.1, 0.25, 0.5, 0.75, 1.0];
    let beta_0s = [
        0.001, 0.012, 0.023, 0.034, 0.045, 0.056, 0.067, 0.078, 0.089, 0.1, 0.25, 0.5, 0.75, 1.0,
    ];
    let mut best = (f64::NEG_INFINITY, 0.0, 0.0);
    for &alpha_hat in &alpha_hats {
        let mut row = Vec::new();
        for &beta_0 in &beta_0s {
            let mut correlation = 0.0;
            for (instance, &step_sizes) in CHAIN_INSTANCES.iter().zip(&TABLE_7_1) {
                for seed in 0..20 {
                    let r = run(
                        *instance,
                        step_sizes,
                        (alpha_hat, beta_0),
                        EPISODES,
                        seed,
                        None,
                    );
                    let c = pearson(&r.rupee_vec[1..], &r.rmspbe[1..]);
                    correlation += if c.is_finite() { c } else { 0.0 } / 100.0;
                }
            }
            if correlation > best.0 {
                best = (correlation, alpha_hat, beta_0);
            }
            row.push(format!("{correlation:.2}"));
        }
        println!("α_ĥ = {alpha_hat:<7} {}", row.join(" "));
    }
    println!(
        "best mean correlation {:.3} at α_ĥ = {}, β₀ = {} (β₀ columns: {beta_0s:?})",
        best.0, best.1, best.2
    );
}

//! Baird's counterexample (thesis §7.2; Sutton & Barto 2nd ed. §11.2,
//! §11.7): off-policy TD(0) and GTD(0) without its secondary weights diverge, GTD(0) with
//! learned secondary weights drives the exact RMSPBE down, and GTD(λ = 0.9) is unstable.
//!
//! Every number asserted here is measured on the run the test just made; seeds are fixed
//! (ChaCha8), so the runs are reproducible. The MSPBE is the exact one of `horde::mdp`, with
//! `d_μ` uniform over the 7 states.

use horde_twin::horde::learners::{Gtd, OffPolicyTd};
use horde_twin::horde::mdp::{BAIRD_INITIAL_WEIGHTS, FiniteMdp, MspbeModel, baird};
use horde_twin::horde::{Learner, LearnerParams, StepSize};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

const SEEDS: [u64; 5] = [1, 2, 3, 4, 5];

fn norm(w: &[f64]) -> f64 {
    w.iter().map(|x| x * x).sum::<f64>().sqrt()
}

/// Runs `learner` from the initial weights on the behaviour stream of `mdp` for `steps`
/// transitions, calling `before_update` before and `after_update` after each learner update.
fn run<L: Learner>(
    learner: &mut L,
    mdp: &FiniteMdp,
    steps: usize,
    seed: u64,
    mut before_update: impl FnMut(&mut L),
    mut after_update: impl FnMut(usize, &L),
) {
    learner
        .weights_mut()
        .copy_from_slice(&BAIRD_INITIAL_WEIGHTS);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut s = mdp.reset(&mut rng);
    let mut gamma_t = 0.0;
    for t in 0..steps {
        let sample = mdp.step(s, &mut rng);
        before_update(learner);
        learner.update(&mdp.transition(s, &sample, gamma_t));
        gamma_t = sample.gamma_tp1;
        s = sample.next_state;
        after_update(t, learner);
    }
}

fn gtd(alpha: f64, alpha_h: f64, lambda: f64) -> Gtd {
    let params = LearnerParams::new(StepSize::Constant(alpha), lambda)
        .with_alpha_h(StepSize::Constant(alpha_h))
        .check()
        .unwrap();
    Gtd::new(8, &params)
}

/// ‖w‖ after `steps` steps divided by ‖w_0‖ (infinite when the weights are no longer finite).
fn growth<L: Learner>(mut learner: L, steps: usize, seed: u64) -> f64 {
    let mdp = baird();
    run(&mut learner, &mdp, steps, seed, |_| {}, |_, _| {});
    let w = learner.weights();
    if w.iter().all(|x| x.is_finite()) {
        norm(w) / norm(&BAIRD_INITIAL_WEIGHTS)
    } else {
        f64::INFINITY
    }
}

/// Off-policy TD(0) diverges from w_0 = (1,1,1,1,1,1,10,1) (Baird 1995; S&B Fig. 11.2; thesis
/// §7.2.1): with α = 0.01, ‖w‖ grows by more than three orders of magnitude within 5000 steps,
/// on every seed; with α = 0.005 it takes 10 000 steps (measured: ×2.3e5 to ×8.6e5 in both).
#[test]
fn off_policy_td0_diverges() {
    for (alpha, steps) in [(0.01, 5_000), (0.005, 10_000)] {
        let params = LearnerParams::new(StepSize::Constant(alpha), 0.0)
            .check()
            .unwrap();
        for seed in SEEDS {
            let factor = growth(OffPolicyTd::new(8, &params), steps, seed);
            println!(
                "off-policy TD(0), α = {alpha}, seed {seed}: ‖w‖ grew ×{factor:.3e} in {steps} steps"
            );
            assert!(factor > 1e3, "seed {seed}: ‖w‖ grew only ×{factor}");
        }
    }
}

/// GTD(0) with α_h = 0 never learns h, its correction term vanishes and it is off-policy TD(0):
/// it diverges likewise (thesis §7.2.2, Fig. 7.6: "all values of α tested caused divergence").
/// Its weights are checked to equal off-policy TD(0)'s step for step while finite.
#[test]
fn gtd0_without_secondary_weights_diverges() {
    let mdp = baird();
    for (alpha, steps) in [(0.01, 5_000), (0.005, 10_000)] {
        for seed in SEEDS {
            let factor = growth(gtd(alpha, 0.0, 0.0), steps, seed);
            println!(
                "GTD(0), α = {alpha}, α_h = 0, seed {seed}: ‖w‖ grew ×{factor:.3e} in {steps} steps"
            );
            assert!(factor > 1e3, "seed {seed}: ‖w‖ grew only ×{factor}");
        }
        let params = LearnerParams::new(StepSize::Constant(alpha), 0.0)
            .check()
            .unwrap();
        let mut td = OffPolicyTd::new(8, &params);
        let mut td_weights = Vec::new();
        run(
            &mut td,
            &mdp,
            2_000,
            SEEDS[0],
            |_| {},
            |_, l| td_weights.push(l.weights().to_vec()),
        );
        let mut g = gtd(alpha, 0.0, 0.0);
        run(
            &mut g,
            &mdp,
            2_000,
            SEEDS[0],
            |_| {},
            |t, l| {
                assert_eq!(l.weights(), td_weights[t].as_slice(), "step {t}");
            },
        );
    }
}

/// What GTD(0) with learned h reaches on one seed: initial and final RMSPBE (the final one
/// averaged over the last 1000 steps) and the largest ‖w‖ seen.
struct Outcome {
    initial: f64,
    final_rmspbe: f64,
    max_norm: f64,
}

fn gtd0_outcome(mut learner: Gtd, seed: u64, use_h_star: bool) -> Outcome {
    let (mdp, steps, tail) = (baird(), 5_000, 1_000);
    let model = MspbeModel::new(&mdp, 0.0).unwrap();
    let (mut tail_sum, mut max_norm) = (0.0, norm(&BAIRD_INITIAL_WEIGHTS));
    run(
        &mut learner,
        &mdp,
        steps,
        seed,
        |g| {
            if use_h_star {
                let h = model.h_star(g.weights());
                g.secondary_weights_mut().copy_from_slice(&h);
            }
        },
        |t, g| {
            max_norm = max_norm.max(norm(g.weights()));
            if t >= steps - tail {
                tail_sum += model.rmspbe(g.weights());
            }
        },
    );
    Outcome {
        initial: model.rmspbe(&BAIRD_INITIAL_WEIGHTS),
        final_rmspbe: tail_sum / tail as f64,
        max_norm,
    }
}

/// GTD(0) (TDC) with learned secondary weights, α = 0.005 and α_h = 0.05 (the setting of Sutton
/// & Barto's Fig. 11.5; α_h/α = 10, in line with the thesis's α_h = 3.375α at α = 0.0125 and its
/// finding that Baird needs α_h ≫ α), does not diverge and drives the exact RMSPBE from 8.22
/// down by more than a factor 100 within the thesis's 5000 steps on every seed (measured:
/// ÷375 to ÷1040, final RMSPBE 0.008–0.022), while ‖w‖ never exceeds 1.5 ‖w_0‖ (measured: at
/// most 10.62 against ‖w_0‖ = 10.34). This mirrors thesis Fig. 7.6 ("GTD(0) with
/// learned h did not diverge"). The weights do not go to 0: the MSPBE vanishes on a whole
/// affine set of weights (A is singular), and TDC stops on it where it first meets it.
/// On every seed, GTD(0) `learner` (with h = h* when `use_h_star`) brings the RMSPBE down by
/// more than a factor 100 while ‖w‖ stays below 1.5 ‖w_0‖; `label` names it in the printout.
fn assert_gtd0_minimises(label: &str, learner: fn() -> Gtd, use_h_star: bool) {
    for seed in SEEDS {
        let out = gtd0_outcome(learner(), seed, use_h_star);
        let factor = out.initial / out.final_rmspbe;
        println!(
            "{label}, seed {seed}: RMSPBE {:.3} → {:.3e} (÷{factor:.0}), max ‖w‖ = {:.2}",
            out.initial, out.final_rmspbe, out.max_norm
        );
        assert!(factor > 100.0, "seed {seed}: RMSPBE fell only ÷{factor}");
        assert!(
            out.max_norm < 1.5 * norm(&BAIRD_INITIAL_WEIGHTS),
            "seed {seed}"
        );
    }
}

#[test]
fn gtd0_with_learned_h_minimises_the_mspbe() {
    assert_gtd0_minimises(
        "GTD(0), α = 0.005, α_h = 0.05",
        || gtd(0.005, 0.05, 0.0),
        false,
    );
}

/// GTD(0) with its secondary weights replaced by their exact value h*(w_t) = C⁺(b − Aw_t) before
/// each update (thesis §7.2.2, Fig. 7.6, best α = 0.025): stable too, and it brings the RMSPBE
/// down by more than a factor 100 within 5000 steps on every seed (measured: ÷1117, RMSPBE
/// 0.0074, on all five seeds; ‖w‖ never rises above ‖w_0‖).
#[test]
fn gtd0_with_exact_h_star_minimises_the_mspbe() {
    assert_gtd0_minimises(
        "GTD(0) with h = h*, α = 0.025",
        || gtd(0.025, 0.0, 0.0),
        true,
    );
}

/// GTD(λ = 0.9) is unstable on Baird (thesis §7.2.2, Fig. 7.7: "highly erratic performance"):
/// with the α = 0.005, α_h = 0.05 that make GTD(0) converge, runs of ρ = 7 self-transitions in
/// state 7 blow the trace up. On every seed the RMSPBE (its own, for λ = 0.9) climbs above five
/// times its initial value at some point of the 5000 steps, and its mean over the last 1000
/// steps is above the initial value: it got worse, where GTD(0) improved ×100 (measured: worst
/// ×8 to ×842, final 15 to 2330 against the initial 7.3).
#[test]
fn gtd_lambda_0_9_is_unstable() {
    let mdp = baird();
    let model = MspbeModel::new(&mdp, 0.9).unwrap();
    let initial = model.rmspbe(&BAIRD_INITIAL_WEIGHTS);
    let (steps, tail) = (5_000, 1_000);
    for seed in SEEDS {
        let mut g = gtd(0.005, 0.05, 0.9);
        let (mut worst, mut tail_sum) = (initial, 0.0);
        run(
            &mut g,
            &mdp,
            steps,
            seed,
            |_| {},
            |t, l| {
                let r = model.rmspbe(l.weights());
                let r = if r.is_finite() { r } else { f64::INFINITY };
                worst = worst.max(r);
                if t >= steps - tail {
                    tail_sum += r;
                }
            },
        );
        let final_rmspbe = tail_sum / tail as f64;
        println!(
            "GTD(0.9), α = 0.005, α_h = 0.05, seed {seed}: RMSPBE {initial:.3} → {final_rmspbe:.3e}, worst {worst:.3e} (×{:.0})",
            worst / initial
        );
        assert!(worst > 5.0 * initial, "seed {seed}: worst RMSPBE {worst}");
        assert!(
            final_rmspbe > initial,
            "seed {seed}: final RMSPBE {final_rmspbe}"
        );
    }
}

//! The reference learners against short hand-computed trajectories, and their defining
//! properties: TD(λ=0) is TD(0); HTD(λ) on-policy is TD(λ); GTD(λ) with α_h = 0 and
//! ρ = 1 is TD(λ); off-policy learners really use ρ; true online TD(λ) equals the online
//! λ-return algorithm at the end of an episode.

use horde_twin::horde::learners::{
    ControlTransition, Gq, GreedyGq, Gtd, Gtd2, Htd, Lstd, OffPolicyTd, Td, TrueOnlineTd,
};
use horde_twin::horde::{
    CheckedParams, HordeError, Learner, LearnerParams, SparseVec, StepSize, Transition,
};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn v(values: &[f64]) -> SparseVec {
    SparseVec::from_dense(values)
}

fn params(alpha: f64, alpha_h: f64, lambda: f64) -> CheckedParams {
    LearnerParams::new(StepSize::Constant(alpha), lambda)
        .with_alpha_h(StepSize::Constant(alpha_h))
        .check()
        .unwrap()
}

/// One owned transition.
#[derive(Clone, Debug)]
struct Step {
    x_t: SparseVec,
    x_tp1: SparseVec,
    rho_t: f64,
    z_tp1: f64,
    gamma_t: f64,
    gamma_tp1: f64,
}

impl Step {
    fn as_transition(&self) -> Transition<'_> {
        Transition {
            x_t: &self.x_t,
            x_tp1: &self.x_tp1,
            rho_t: self.rho_t,
            z_tp1: self.z_tp1,
            gamma_t: self.gamma_t,
            gamma_tp1: self.gamma_tp1,
        }
    }
}

/// The shared hand trajectory: two features, α = 0.5, α_h = 0.25, λ = 0.5.
/// T1: x = (1,0) → x' = (0,1), Z' = 1, γ_t = 0 (episode start), γ' = 0.5, ρ = 2.
/// T2: x = (0,1) → x' = (1,1), Z' = 0, γ_t = 0.5, γ' = 0.5, ρ = 0.5.
fn hand_trajectory() -> Vec<Step> {
    vec![
        Step {
            x_t: v(&[1.0, 0.0]),
            x_tp1: v(&[0.0, 1.0]),
            rho_t: 2.0,
            z_tp1: 1.0,
            gamma_t: 0.0,
            gamma_tp1: 0.5,
        },
        Step {
            x_t: v(&[0.0, 1.0]),
            x_tp1: v(&[1.0, 1.0]),
            rho_t: 0.5,
            z_tp1: 0.0,
            gamma_t: 0.5,
            gamma_tp1: 0.5,
        },
    ]
}

/// Builds a learner from checked parameters.
type MakeLearner = fn(&CheckedParams) -> Box<dyn Learner>;

fn run(learner: &mut dyn Learner, steps: &[Step]) -> Vec<f64> {
    steps
        .iter()
        .map(|s| learner.update(&s.as_transition()))
        .collect()
}

fn assert_close(actual: &[f64], expected: &[f64]) {
    assert_eq!(actual.len(), expected.len());
    for (a, e) in actual.iter().zip(expected) {
        assert!(
            (a - e).abs() < 1e-12,
            "got {actual:?}, expected {expected:?}"
        );
    }
}

#[test]
fn td_lambda_hand_trajectory() {
    // T1: δ = 1; e = (1,0); w = 0.5·1·(1,0) = (0.5, 0).
    // T2: δ = 0 + 0.5·(0.5) − 0 = 0.25; e = 0.25·(1,0) + (0,1) = (0.25, 1);
    //     w = (0.5,0) + 0.5·0.25·(0.25,1) = (0.53125, 0.125).
    let mut td = Td::new(2, &params(0.5, 0.0, 0.5));
    let deltas = run(&mut td, &hand_trajectory());
    assert_close(&deltas, &[1.0, 0.25]);
    assert_close(td.weights(), &[0.53125, 0.125]);
    assert_close(td.trace().unwrap(), &[0.25, 1.0]);
}

#[test]
fn off_policy_td_hand_trajectory() {
    // T1: δ = 1; e = 2·(1,0) = (2,0); w = (1, 0).
    // T2: δ = 0.5·1 − 0 = 0.5; e = 0.5·(0.25·(2,0) + (0,1)) = (0.25, 0.5);
    //     w = (1,0) + 0.5·0.5·(0.25,0.5) = (1.0625, 0.125).
    let mut td = OffPolicyTd::new(2, &params(0.5, 0.0, 0.5));
    let deltas = run(&mut td, &hand_trajectory());
    assert_close(&deltas, &[1.0, 0.5]);
    assert_close(td.weights(), &[1.0625, 0.125]);
}

#[test]
fn gtd_lambda_hand_trajectory() {
    // T1: δ = 1; e = (2,0); h = 0 so w = (1,0); h = 0.25·(1·(2,0) − 0) = (0.5, 0).
    // T2: δ = 0.5; e = (0.25, 0.5); eᵀh = 0.125; hᵀx = 0;
    //     w = (1,0) + 0.5·(0.5·(0.25,0.5) − 0.5·0.5·0.125·(1,1)) = (1.046875, 0.109375);
    //     h = (0.5,0) + 0.25·(0.5·(0.25,0.5) − 0) = (0.53125, 0.0625).
    let mut gtd = Gtd::new(2, &params(0.5, 0.25, 0.5));
    let deltas = run(&mut gtd, &hand_trajectory());
    assert_close(&deltas, &[1.0, 0.5]);
    assert_close(gtd.weights(), &[1.046875, 0.109375]);
    assert_close(gtd.secondary_weights(), &[0.53125, 0.0625]);
}

#[test]
fn htd_lambda_hand_trajectory() {
    // T1: δ = 1; e = (2,0); e^μ = (1,0); h = 0: w = (1,0); h = 0.25·(2,0) = (0.5, 0).
    // T2: δ = 0.5; e = (0.25,0.5); e^μ = (0.25,1); (e^μ)ᵀh = 0.125 = eᵀh so (e − e^μ)ᵀh = 0;
    //     x − γ'x' = (−0.5, 0.5);
    //     w = (1,0) + 0.5·0.5·(0.25,0.5) = (1.0625, 0.125);
    //     h = (0.5,0) + 0.25·(0.5·(0.25,0.5) − 0.125·(−0.5,0.5)) = (0.546875, 0.046875).
    let mut htd = Htd::new(2, &params(0.5, 0.25, 0.5));
    let deltas = run(&mut htd, &hand_trajectory());
    assert_close(&deltas, &[1.0, 0.5]);
    assert_close(htd.weights(), &[1.0625, 0.125]);
    assert_close(htd.secondary_weights(), &[0.546875, 0.046875]);
}

#[test]
fn gtd2_hand_trajectory() {
    // T1 as above: δ = 1; hᵀx = 0 so w = 0; h = 0.25·(2·1 − 0)·(1,0) = (0.5, 0).
    // T2': x = (1,0) → x' = (0,1), Z' = 1, γ_t = γ' = 0.5, ρ = 1: δ = 1; hᵀx = 0.5;
    //     w = 0.5·((1,0) − 0.5·(0,1))·(1·0.5) = (0.25, −0.125);
    //     h = (0.5,0) + 0.25·(1·1 − 0.5)·(1,0) = (0.625, 0).
    let mut steps = hand_trajectory();
    steps[1] = Step {
        x_t: v(&[1.0, 0.0]),
        x_tp1: v(&[0.0, 1.0]),
        rho_t: 1.0,
        z_tp1: 1.0,
        gamma_t: 0.5,
        gamma_tp1: 0.5,
    };
    let mut gtd2 = Gtd2::new(2, &params(0.5, 0.25, 0.0));
    let deltas = run(&mut gtd2, &steps);
    assert_close(&deltas, &[1.0, 1.0]);
    assert_close(gtd2.weights(), &[0.25, -0.125]);
    assert_close(gtd2.secondary_weights(), &[0.625, 0.0]);
}

#[test]
fn gq_lambda_hand_trajectory() {
    // x_t is x(S_t, A_t) and x_tp1 is x̄' here.
    // T1: δ = 1; e = (1,0) (γ_t = 0); w = (0.5,0); h = 0.25·(1,0) = (0.25, 0).
    // T2: δ = 0.5·0.5 − 0 = 0.25; e = (0,1) + ρ γ_t λ e = (0,1) + 0.5·0.5·0.5·(1,0) = (0.125, 1);
    //     eᵀh = 0.03125; hᵀx_a = 0;
    //     w = (0.5,0) + 0.5·(0.25·(0.125,1) − 0.5·0.5·0.03125·(1,1)) = (0.51171875, 0.12109375);
    //     h = (0.25,0) + 0.25·0.25·(0.125,1) = (0.2578125, 0.0625).
    let mut gq = Gq::new(2, &params(0.5, 0.25, 0.5));
    let deltas = run(&mut gq, &hand_trajectory());
    assert_close(&deltas, &[1.0, 0.25]);
    assert_close(gq.weights(), &[0.51171875, 0.12109375]);
    assert_close(gq.secondary_weights(), &[0.2578125, 0.0625]);
}

#[test]
fn greedy_gq_hand_trajectory() {
    // One state feature (a bias), two actions: x(s,0) = (1,0), x(s,1) = (0,1); α = 0.5, λ = 0.
    // T1: A = 0, μ = 0.5; q ties so π = (½,½), ρ = 1, x̄' = (½,½); Z' = 1, γ_t = 0, γ' = 0.9:
    //     δ = 1; w = (0.5, 0).
    // T2: A = 1, μ = 0.5; q = (0.5, 0) so π = (1, 0), ρ = 0, x̄' = (1,0); Z' = 0, γ = 0.9:
    //     δ = 0.9·0.5 − 0 = 0.45; e = (0,1) (the old trace is cut by ρ = 0);
    //     w = (0.5, 0.225).
    let actions = [v(&[1.0, 0.0]), v(&[0.0, 1.0])];
    let mut ggq = GreedyGq::new(2, &params(0.5, 0.0, 0.0));
    let tr = |a_t, z_tp1, gamma_t| ControlTransition {
        x_t_actions: &actions,
        a_t,
        mu_t: 0.5,
        z_tp1,
        gamma_t,
        gamma_tp1: 0.9,
        x_tp1_actions: &actions,
    };
    assert_close(&ggq.policy(&actions), &[0.5, 0.5]);
    assert!((ggq.update_control(&tr(0, 1.0, 0.0)) - 1.0).abs() < 1e-12);
    assert_close(&ggq.policy(&actions), &[1.0, 0.0]);
    assert!((ggq.update_control(&tr(1, 0.0, 0.9)) - 0.45).abs() < 1e-12);
    assert_close(ggq.learner().weights(), &[0.5, 0.225]);
    assert_eq!(ggq.greedy_action(&actions), 0);
}

/// Bounded traces (`trace_max`, RLPark's bounded accumulating traces): with a greedy target and
/// a uniform behaviour over 27 actions, ρ = 27 on each greedy action and a plain trace grows by
/// ρ·γ·λ = 21.87 a step; the bounded one stays within [−1, 1], and both agree while the trace
/// is below the bound.
#[test]
fn gq_bounded_trace_stays_within_its_bound() {
    let bounded = LearnerParams {
        trace_max: Some(1.0),
        ..LearnerParams::new(StepSize::Constant(0.01), 0.9)
    }
    .check()
    .unwrap();
    let mut plain = Gq::new(2, &params(0.01, 0.0, 0.9));
    let mut clipped = Gq::new(2, &bounded);
    fn step<'a>(rho_t: f64, x_t: &'a SparseVec, x_bar: &'a SparseVec) -> Transition<'a> {
        Transition {
            x_t,
            x_tp1: x_bar,
            rho_t,
            z_tp1: 1.0,
            gamma_t: 0.9,
            gamma_tp1: 0.9,
        }
    }
    let (a, b) = (v(&[1.0, 0.0]), v(&[0.0, 1.0]));
    // The first step: both traces are x_a.
    plain.update(&step(27.0, &a, &b));
    clipped.update(&step(27.0, &a, &b));
    assert_close(plain.trace().unwrap(), clipped.trace().unwrap());
    for _ in 0..3 {
        plain.update(&step(27.0, &b, &a));
        clipped.update(&step(27.0, &b, &a));
    }
    let e_plain = plain.trace().unwrap();
    assert!(e_plain[0] > 21.87f64.powi(3) * 0.99, "{e_plain:?}");
    assert!(
        clipped.trace().unwrap().iter().all(|e| e.abs() <= 1.0),
        "{:?}",
        clipped.trace()
    );
    assert_eq!(clipped.trace().unwrap(), &[1.0, 1.0]);
    // ρ = 0 still cuts the bounded trace.
    clipped.update(&step(0.0, &a, &b));
    assert_eq!(clipped.trace().unwrap(), &[1.0, 0.0]);
    assert!(
        LearnerParams {
            trace_max: Some(0.0),
            ..LearnerParams::new(StepSize::Constant(0.01), 0.9)
        }
        .check()
        .is_err()
    );
}

#[test]
fn true_online_td_hand_trajectory() {
    // T1: V = V' = 0, δ = 1; e = (1,0); w = (0.5,0); V_old = 0.
    // T2: V = 0, V' = 0.5, δ = 0.25; eᵀx = 0; e = (0.25, 1); w = (0.53125, 0.125); V_old = 0.5.
    // T3: x = (1,1) → x' = (1,0), Z' = 1, γ_t = 0.5, γ' = 0 (the episode ends):
    //     V = 0.65625, δ = 1 − 0.65625 = 0.34375; eᵀx = 1.25;
    //     e = 0.25·(0.25,1) + (1 − 0.5·0.25·1.25)·(1,1) = (0.90625, 1.09375);
    //     w += 0.5·(0.34375 + 0.65625 − 0.5)·e − 0.5·(0.65625 − 0.5)·(1,1)
    //        = (0.6796875, 0.3203125).
    let mut steps = hand_trajectory();
    steps.push(Step {
        x_t: v(&[1.0, 1.0]),
        x_tp1: v(&[1.0, 0.0]),
        rho_t: 1.0,
        z_tp1: 1.0,
        gamma_t: 0.5,
        gamma_tp1: 0.0,
    });
    let mut to = TrueOnlineTd::new(2, &params(0.5, 0.0, 0.5));
    let deltas = run(&mut to, &steps);
    assert_close(&deltas, &[1.0, 0.25, 0.34375]);
    assert_close(to.weights(), &[0.6796875, 0.3203125]);
    // Accumulating TD(λ) differs on the third step: w = (0.7138671875, 0.33984375).
    let mut td = Td::new(2, &params(0.5, 0.0, 0.5));
    run(&mut td, &steps);
    assert_close(td.weights(), &[0.7138671875, 0.33984375]);
}

#[test]
fn lstd_hand_step() {
    // ε = 1, one step of T1: e = ρx = (2,0), v = x − γ'x' = (1, −0.5);
    // A = I + e vᵀ = [[3, −1], [0, 1]], A⁻¹ = [[1/3, 1/3], [0, 1]], b = (2, 0), w = (2/3, 0).
    let p = LearnerParams {
        lstd_epsilon: 1.0,
        ..LearnerParams::new(StepSize::Constant(1.0), 0.5)
    }
    .check()
    .unwrap();
    let mut lstd = Lstd::new(2, &p);
    run(&mut lstd, &hand_trajectory()[..1]);
    assert_close(lstd.weights(), &[2.0 / 3.0, 0.0]);
}

/// A random sparse stream over `n` features with episode boundaries (γ = 0 events), random
/// cumulants and (when `off_policy`) random ρ including zeros.
fn random_stream(seed: u64, n: usize, len: usize, off_policy: bool) -> Vec<Step> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let features = |rng: &mut ChaCha8Rng| {
        let active: Vec<usize> = (0..n).filter(|_| rng.random_bool(0.3)).collect();
        SparseVec::binary(n, active).unwrap()
    };
    let mut x = features(&mut rng);
    let mut gamma = 0.0;
    (0..len)
        .map(|_| {
            let x_tp1 = features(&mut rng);
            let gamma_tp1 = if rng.random_bool(0.1) { 0.0 } else { 0.9 };
            let rho_t = if off_policy {
                [0.0, 0.5, 1.0, 2.0][rng.random_range(0..4)]
            } else {
                1.0
            };
            let step = Step {
                x_t: x.clone(),
                x_tp1: x_tp1.clone(),
                rho_t,
                z_tp1: rng.random_range(-1.0..1.0),
                gamma_t: gamma,
                gamma_tp1,
            };
            x = x_tp1;
            gamma = gamma_tp1;
            step
        })
        .collect()
}

/// TD(0) written out on its own: `w ← w + α δ x`.
fn td0(steps: &[Step], n: usize, alpha: f64) -> Vec<f64> {
    let mut w = vec![0.0; n];
    for s in steps {
        let delta = s.z_tp1 + s.gamma_tp1 * s.x_tp1.dot(&w) - s.x_t.dot(&w);
        s.x_t.add_scaled_to(alpha * delta, &mut w);
    }
    w
}

#[test]
fn td_lambda_zero_is_td_zero() {
    let steps = random_stream(1, 8, 2000, false);
    let mut td = Td::new(8, &params(0.05, 0.0, 0.0));
    run(&mut td, &steps);
    assert_close(td.weights(), &td0(&steps, 8, 0.05));
}

#[test]
fn htd_on_policy_is_td_lambda() {
    let steps = random_stream(2, 8, 2000, false);
    let mut td = Td::new(8, &params(0.05, 0.0, 0.9));
    let mut htd = Htd::new(8, &params(0.05, 0.1, 0.9));
    let d_td = run(&mut td, &steps);
    let d_htd = run(&mut htd, &steps);
    assert_eq!(d_td, d_htd, "TD errors must agree exactly");
    assert_eq!(td.weights(), htd.weights());
    assert!(td.weights().iter().any(|&w| w != 0.0));
}

#[test]
fn gtd_without_correction_on_policy_is_td_lambda() {
    let steps = random_stream(3, 8, 2000, false);
    let mut td = Td::new(8, &params(0.05, 0.0, 0.9));
    let mut gtd = Gtd::new(8, &params(0.05, 0.0, 0.9));
    run(&mut td, &steps);
    run(&mut gtd, &steps);
    assert_eq!(td.weights(), gtd.weights());
}

#[test]
fn off_policy_learners_use_rho() {
    let with_rho = random_stream(4, 8, 500, true);
    let mut without_rho = with_rho.clone();
    without_rho.iter_mut().for_each(|s| s.rho_t = 1.0);
    let p = params(0.05, 0.05, 0.5);
    let learners: Vec<MakeLearner> = vec![
        |p| Box::new(OffPolicyTd::new(8, p)),
        |p| Box::new(Gtd::new(8, p)),
        |p| Box::new(Gtd2::new(8, p)),
        |p| Box::new(Htd::new(8, p)),
        |p| Box::new(Gq::new(8, p)),
        |p| Box::new(Lstd::new(8, p)),
    ];
    for make in learners {
        let (mut a, mut b) = (make(&p), make(&p));
        run(a.as_mut(), &with_rho);
        run(b.as_mut(), &without_rho);
        assert!(a.is_off_policy(), "{} must say it is off-policy", a.name());
        let gap: f64 = a
            .weights()
            .iter()
            .zip(b.weights())
            .map(|(x, y)| (x - y).abs())
            .sum();
        assert!(
            gap > 1e-6,
            "{} ignores ρ (weights differ by {gap})",
            a.name()
        );
    }
}

#[test]
fn on_policy_learners_ignore_rho() {
    let with_rho = random_stream(5, 8, 500, true);
    let mut without_rho = with_rho.clone();
    without_rho.iter_mut().for_each(|s| s.rho_t = 1.0);
    let p = params(0.05, 0.0, 0.5);
    for make in [(|p| Box::new(Td::new(8, p))) as MakeLearner, |p| {
        Box::new(TrueOnlineTd::new(8, p))
    }] {
        let (mut a, mut b) = (make(&p), make(&p));
        run(a.as_mut(), &with_rho);
        run(b.as_mut(), &without_rho);
        assert!(!a.is_off_policy());
        assert_eq!(a.weights(), b.weights(), "{}", a.name());
    }
}

/// The online λ-return algorithm (van Seijen et al. 2016), computed by brute force over every
/// horizon h: `w^h_{k+1} = w^h_k + α (G^{λ|h}_k − w^h_kᵀ x_k) x_k`, where the interim λ-return
/// bootstraps its n-step returns with `w_{k+n−1} = w^{k+n−1}_{k+n−1}`.
fn online_lambda_return(steps: &[Step], n: usize, alpha: StepSize, lambda: f64) -> Vec<f64> {
    let big_t = steps.len();
    let mut w_final: Vec<Vec<f64>> = vec![vec![0.0; n]];
    for h in 1..=big_t {
        let mut w = vec![0.0; n];
        for k in 0..h {
            // n-step return G_{k:k+m} for m = 1..=h−k.
            let n_step = |m: usize| {
                let (mut g, mut discount) = (0.0, 1.0);
                for i in 0..m {
                    g += discount * steps[k + i].z_tp1;
                    discount *= steps[k + i].gamma_tp1;
                }
                g + discount * steps[k + m - 1].x_tp1.dot(&w_final[k + m - 1])
            };
            let horizon = h - k;
            let mut g_lambda = 0.0;
            for m in 1..horizon {
                g_lambda += (1.0 - lambda) * lambda.powi(m as i32 - 1) * n_step(m);
            }
            g_lambda += lambda.powi(horizon as i32 - 1) * n_step(horizon);
            let error = g_lambda - steps[k].x_t.dot(&w);
            steps[k]
                .x_t
                .add_scaled_to(alpha.at(&steps[k].x_t) * error, &mut w);
        }
        w_final.push(w);
    }
    w_final.pop().unwrap()
}

#[test]
fn true_online_td_matches_the_online_lambda_return_at_episode_end() {
    check_true_online(StepSize::Constant(0.1));
}

/// With `α = α₀/‖x_t‖₁` and features whose ‖x‖₁ varies, α changes every step: the dutch trace
/// must carry it for the equivalence to stay exact.
#[test]
fn true_online_td_stays_exact_with_a_varying_step_size() {
    check_true_online(StepSize::PerActiveFeature(0.3));
}

fn check_true_online(alpha: StepSize) {
    let n = 5;
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let len = 12;
    let xs: Vec<SparseVec> = (0..=len)
        .map(|_| {
            let dense: Vec<f64> = (0..n).map(|_| rng.random_range(0.0..1.0)).collect();
            SparseVec::from_dense(&dense)
        })
        .collect();
    let steps: Vec<Step> = (0..len)
        .map(|t| Step {
            x_t: xs[t].clone(),
            x_tp1: xs[t + 1].clone(),
            rho_t: 1.0,
            z_tp1: rng.random_range(-1.0..1.0),
            gamma_t: if t == 0 { 0.0 } else { 0.9 },
            gamma_tp1: if t == len - 1 { 0.0 } else { 0.9 },
        })
        .collect();
    let lambda = 0.8;
    let p = LearnerParams::new(alpha, lambda).check().unwrap();
    let mut to = TrueOnlineTd::new(n, &p);
    run(&mut to, &steps);
    let forward = online_lambda_return(&steps, n, alpha, lambda);
    for (a, b) in to.weights().iter().zip(&forward) {
        assert!((a - b).abs() < 1e-10, "true online {a} vs forward view {b}");
    }
    // Accumulating TD(λ) only approximates the λ-return: it must not match as closely.
    let mut td = Td::new(n, &p);
    run(&mut td, &steps);
    let gap: f64 = td
        .weights()
        .iter()
        .zip(&forward)
        .map(|(a, b)| (a - b).abs())
        .sum();
    assert!(
        gap > 1e-6,
        "TD(λ) should differ from the λ-return, gap {gap}"
    );
}

#[test]
fn lstd_solves_the_batch_equations() {
    // LSTD(λ) after a stream equals the batch solution of (εI + Σ e (x − γ'x')ᵀ) w = Σ e Z'.
    let n = 4;
    let steps = random_stream(8, n, 300, false);
    let p = LearnerParams {
        lstd_epsilon: 0.5,
        ..LearnerParams::new(StepSize::Constant(1.0), 0.7)
    }
    .check()
    .unwrap();
    let mut lstd = Lstd::new(n, &p);
    run(&mut lstd, &steps);
    let mut a = nalgebra::DMatrix::<f64>::identity(n, n) * 0.5;
    let mut b = nalgebra::DVector::<f64>::zeros(n);
    let mut e = nalgebra::DVector::<f64>::zeros(n);
    for s in &steps {
        e *= s.gamma_t * 0.7;
        e += nalgebra::DVector::from_vec(s.x_t.to_dense());
        let diff = nalgebra::DVector::from_vec(s.x_t.to_dense())
            - nalgebra::DVector::from_vec(s.x_tp1.to_dense()) * s.gamma_tp1;
        a += &e * diff.transpose();
        b += &e * s.z_tp1;
    }
    let w = a.lu().solve(&b).unwrap();
    for (x, y) in lstd.weights().iter().zip(w.iter()) {
        assert!((x - y).abs() < 1e-6, "LSTD {x} vs batch {y}");
    }
}

#[test]
fn step_size_can_be_normalised_by_active_features() {
    let x = SparseVec::binary(10, [1, 4, 7, 9]).unwrap();
    assert_eq!(StepSize::PerActiveFeature(0.1).at(&x), 0.1 / 4.0);
    assert_eq!(StepSize::Constant(0.1).at(&x), 0.1);
}

#[test]
fn invalid_parameters_are_errors_naming_the_value() {
    let bad_alpha = LearnerParams::new(StepSize::Constant(-0.1), 0.5).check();
    assert_eq!(bad_alpha, Err(HordeError::InvalidStepSize(-0.1)));
    assert!(bad_alpha.unwrap_err().to_string().contains("-0.1"));
    let bad_lambda = LearnerParams::new(StepSize::Constant(0.1), 1.5).check();
    assert_eq!(bad_lambda, Err(HordeError::InvalidLambda(1.5)));
    assert!(bad_lambda.unwrap_err().to_string().contains("1.5"));
    let nan_alpha = LearnerParams::new(StepSize::PerActiveFeature(f64::NAN), 0.5).check();
    assert!(matches!(nan_alpha, Err(HordeError::InvalidStepSize(a)) if a.is_nan()));
    let bad_alpha_h = LearnerParams::new(StepSize::Constant(0.1), 0.5)
        .with_alpha_h(StepSize::Constant(-1.0))
        .check();
    assert_eq!(bad_alpha_h, Err(HordeError::InvalidSecondaryStepSize(-1.0)));
    assert_eq!(
        horde_twin::horde::learners::check_gamma(1.2),
        Err(HordeError::InvalidGamma(1.2))
    );
}

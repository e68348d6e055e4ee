//! The fast Horde against the reference TD(λ) learners (issue: the fastest Horde).
//!
//! On random sparse streams with constant, event-triggered (γ = 0 resets) and soft terminations
//! and several λ, every fast demon's prediction must stay within a stated tolerance of the
//! reference `DemonSet` running the literal `f64` equations, for thousands of ticks.

use horde_twin::horde::fast::FastHorde;
use horde_twin::horde::{
    Cumulant, DemonId, DemonSet, DemonStatus, Expression, LearnerKind, LearnerParams, Question,
    RupeeKind, SparseVec, Step, StepSize, Termination,
};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

const N: usize = 300;
const CHANNELS: [&str; 3] = ["Light0", "IRDistance0", "MotorCurrent0"];

/// Tolerance on predictions: `|fast − reference| ≤ TOL · (1 + max |reference|)` over the run.
/// The fast path stores weights in `f32` (relative rounding 6·10⁻⁸ per write, see the module
/// doc of `horde::fast`); 10⁻⁴ leaves room for thousands of accumulated roundings.
const TOL: f64 = 1e-4;

struct Tick {
    obs: Vec<f64>,
    x: SparseVec,
}

/// Channels follow smooth random walks (so tile-like features persist for a while, as on a
/// robot); features are a bias plus 30 active features drawn from a slowly moving window.
fn stream(seed: u64, len: usize) -> Vec<Tick> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut obs = vec![0.5f64; CHANNELS.len()];
    let mut centre = 100.0f64;
    (0..len)
        .map(|_| {
            for o in obs.iter_mut() {
                *o = (*o + rng.random_range(-0.05f64..0.05)).clamp(0.0, 1.0);
            }
            centre = (centre + rng.random_range(-3.0..3.0)).clamp(40.0, N as f64 - 41.0);
            let mut active = vec![N - 1];
            while active.len() < 31 {
                let j = (centre + rng.random_range(-40.0..40.0)) as usize;
                if !active.contains(&j) {
                    active.push(j);
                }
            }
            let pairs = active
                .into_iter()
                .map(|j| (j, if j % 7 == 0 { 0.5 } else { 1.0 }));
            Tick {
                obs: obs.clone(),
                x: SparseVec::from_pairs(N, pairs).unwrap(),
            }
        })
        .collect()
}

/// `(name, question, λ, α₀)`; `α = α₀/‖x‖₁`.
fn questions() -> Vec<(String, Question, f64, f64)> {
    let expr = |t: &str| Expression::over_channels(t, &CHANNELS).unwrap();
    let cumulants = [
        ("light", Cumulant::Channel(0)),
        ("ir", Cumulant::Channel(1)),
        ("feature 5", Cumulant::Feature(150)),
        (
            "power",
            Cumulant::Expression(expr("abs(Light0 * MotorCurrent0) * 10")),
        ),
    ];
    let terminations = [
        ("γ0", Termination::constant(0.0).unwrap()),
        ("γ0.8", Termination::constant(0.8).unwrap()),
        ("γ0.95", Termination::constant(0.95).unwrap()),
        ("γ0.9875", Termination::constant(0.9875).unwrap()),
        (
            "γ1 until an event",
            Termination::event(expr("IRDistance0 > 0.6"), 0.0, 1.0).unwrap(),
        ),
        (
            "event",
            Termination::event(expr("IRDistance0 > 0.7"), 0.0, 0.95).unwrap(),
        ),
        (
            "soft",
            Termination::event(expr("MotorCurrent0 > 0.6"), 0.3, 0.99).unwrap(),
        ),
    ];
    // γλ = 0.9999 decays so slowly that only the forced fold every 1000 ticks renormalises the
    // trace; a small α keeps TD(1) on such a long trace stable.
    let mut out = vec![(
        "light γ0.9999 λ1".to_owned(),
        Question::on_policy(Cumulant::Channel(0), Termination::constant(0.9999).unwrap()),
        1.0,
        0.0005,
    )];
    for (c_name, c) in &cumulants {
        for (t_name, t) in &terminations {
            for lambda in [0.0, 0.5, 0.9] {
                out.push((
                    format!("{c_name} {t_name} λ{lambda}"),
                    Question::on_policy(c.clone(), t.clone()),
                    lambda,
                    0.05,
                ));
            }
        }
    }
    out
}

fn step<'a>(a: &'a Tick, b: &'a Tick) -> Step<'a> {
    Step {
        x_t: &a.x,
        x_tp1: &b.x,
        obs_t: &a.obs,
        obs_tp1: &b.obs,
        a_t: 0,
        mu_t: 1.0,
    }
}

/// The largest gap between fast and reference predictions, per demon, relative to the largest
/// reference prediction of that demon: `|fast − reference| / (1 + max |reference|)`.
#[derive(Default)]
struct Agreement {
    worst: Vec<f64>,
    scale: Vec<f64>,
}

impl Agreement {
    fn record(&mut self, fast: &[f64], reference: &[f64]) {
        self.worst.resize(fast.len(), 0.0);
        self.scale.resize(fast.len(), 0.0);
        for (k, (f, r)) in fast.iter().zip(reference).enumerate() {
            self.worst[k] = self.worst[k].max((f - r).abs());
            self.scale[k] = self.scale[k].max(r.abs());
        }
    }

    fn relative(&self, k: usize) -> f64 {
        self.worst[k] / (1.0 + self.scale[k])
    }

    /// Prints the largest relative gap and asserts every demon is within [`TOL`].
    fn check(&self, what: &str, fast: &FastHorde) {
        let demons = self.worst.len();
        let k = (0..demons)
            .max_by(|&a, &b| self.relative(a).total_cmp(&self.relative(b)))
            .expect("some demons");
        println!(
            "{what}: largest |fast − reference| / (1 + max |prediction|) = {:.2e} ({})",
            self.relative(k),
            fast.name(DemonId(k))
        );
        for k in 0..demons {
            assert!(
                self.relative(k) <= TOL,
                "{}: off by {} (predictions up to {})",
                fast.name(DemonId(k)),
                self.worst[k],
                self.scale[k]
            );
        }
    }
}

/// `len` behaviour actions drawn uniformly from `n_actions`.
fn random_actions(rng: &mut ChaCha8Rng, len: usize, n_actions: usize) -> Vec<usize> {
    (0..len).map(|_| rng.random_range(0..n_actions)).collect()
}

/// A Gibbs target policy over `n_actions` with 50 random parameters in [−1, 1) (fewer where an
/// index repeats).
fn random_gibbs(rng: &mut ChaCha8Rng, n_actions: usize) -> horde_twin::horde::TargetPolicy {
    use horde_twin::horde::{GibbsPolicy, TargetPolicy};
    let mut theta: Vec<(usize, f64)> = (0..50)
        .map(|_| {
            (
                rng.random_range(0..N * n_actions),
                rng.random_range(-1.0..1.0),
            )
        })
        .collect();
    theta.sort_by_key(|p| p.0);
    theta.dedup_by_key(|p| p.0);
    TargetPolicy::Gibbs(GibbsPolicy {
        theta: SparseVec::from_pairs(N * n_actions, theta).unwrap(),
    })
}

/// The [`questions`] on the target policies `policies` in turn, with gradient-TD parameters
/// (`α_h = α/10`), and each one's `α₀`.
fn off_policy_questions(
    policies: &[horde_twin::horde::TargetPolicy],
) -> Vec<(String, Question, LearnerParams, f64)> {
    questions()
        .into_iter()
        .enumerate()
        .map(|(k, (name, q, lambda, alpha_0))| {
            let q = Question {
                policy: policies[k % policies.len()].clone(),
                ..q
            };
            let params = LearnerParams::new(StepSize::PerActiveFeature(alpha_0), lambda)
                .with_alpha_h(StepSize::PerActiveFeature(alpha_0 / 10.0));
            (name, q, params, alpha_0)
        })
        .collect()
}

/// Steps both Hordes through `ticks` taking `actions` (μ uniform over `n_actions`), and returns
/// the agreement of their predictions and, from tick 100 on, of their RUPEE estimates compared
/// as MSPBE estimates (RUPEE²: the square root amplifies any rounding without bound where the
/// estimate nears zero).
fn run_off_policy(
    fast: &mut FastHorde,
    reference: &mut DemonSet,
    ticks: &[Tick],
    actions: &[usize],
    n_actions: usize,
) -> (Agreement, Agreement) {
    let (mut agreement, mut rupee) = (Agreement::default(), Agreement::default());
    for (t, w) in ticks.windows(2).enumerate() {
        let s = Step {
            a_t: actions[t],
            mu_t: 1.0 / n_actions as f64,
            ..step(&w[0], &w[1])
        };
        fast.step(&s).unwrap();
        reference.step(&s).unwrap();
        agreement.record(&fast.predictions(), &reference.predictions());
        if t > 100 {
            let squares = |r: Option<f64>| r.map_or(0.0, |r| r * r);
            let f: Vec<f64> = (0..fast.len())
                .map(|k| squares(fast.rupee(DemonId(k))))
                .collect();
            let r: Vec<f64> = (0..fast.len())
                .map(|k| squares(reference.demon(DemonId(k)).rupee()))
                .collect();
            rupee.record(&f, &r);
        }
    }
    (agreement, rupee)
}

/// Asserts that neither Horde has a diverged demon.
fn assert_none_diverged(fast: &FastHorde, reference: &DemonSet) {
    let diverged: Vec<_> = reference
        .diverged()
        .map(|(_, d)| d.name().to_owned())
        .collect();
    assert!(
        diverged.is_empty(),
        "reference demons diverged: {diverged:?}"
    );
    assert_eq!(fast.diverged().count(), 0);
}

#[test]
fn fast_td_matches_the_reference_learners() {
    let ticks = stream(11, 5000);
    let mut fast = FastHorde::new(N, 1);
    let mut reference = DemonSet::new(N, 1);
    for (name, q, lambda, alpha_0) in questions() {
        let params = LearnerParams::new(StepSize::PerActiveFeature(alpha_0), lambda);
        fast.add(name.clone(), q.clone(), LearnerKind::Td, &params)
            .unwrap();
        reference.add(name, q, LearnerKind::Td, &params).unwrap();
    }
    assert!(fast.groups() >= 7 * 3);
    let mut agreement = Agreement::default();
    for w in ticks.windows(2) {
        let s = step(&w[0], &w[1]);
        fast.step(&s).unwrap();
        reference.step(&s).unwrap();
        agreement.record(&fast.predictions(), &reference.predictions());
    }
    assert_none_diverged(&fast, &reference);
    agreement.check(&format!("{} TD(λ) demons, 5000 ticks", fast.len()), &fast);
    // And the weights themselves, made explicit, agree too.
    for (id, demon_scale) in agreement.scale.iter().enumerate() {
        let fw = fast.weights(DemonId(id));
        let rw = reference.demon(DemonId(id)).learner().weights();
        let gap = fw
            .iter()
            .zip(rw)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(
            gap <= TOL * (1.0 + demon_scale),
            "{}: weights off by {gap}",
            fast.name(DemonId(id))
        );
    }
}

#[test]
fn fast_parallel_is_bit_identical_to_serial() {
    let ticks = stream(12, 1500);
    let build = || {
        let mut h = FastHorde::new(N, 1);
        for (name, q, lambda, alpha_0) in questions() {
            let params = LearnerParams::new(StepSize::PerActiveFeature(alpha_0), lambda);
            h.add(name, q, LearnerKind::Td, &params).unwrap();
        }
        h
    };
    let (mut p, mut s) = (build(), build());
    s.set_parallel(false);
    for w in ticks.windows(2) {
        p.step(&step(&w[0], &w[1])).unwrap();
        s.step(&step(&w[0], &w[1])).unwrap();
        let bits = |h: &FastHorde| {
            h.predictions()
                .iter()
                .map(|v| v.to_bits())
                .collect::<Vec<_>>()
        };
        assert_eq!(bits(&p), bits(&s));
    }
}

#[test]
fn negating_weights_negates_predictions() {
    let ticks = stream(13, 600);
    let mut fast = FastHorde::new(N, 1);
    let mut reference = DemonSet::new(N, 1);
    for (name, q, lambda, alpha_0) in questions().into_iter().step_by(5) {
        let params = LearnerParams::new(StepSize::PerActiveFeature(alpha_0), lambda);
        fast.add(name.clone(), q.clone(), LearnerKind::Td, &params)
            .unwrap();
        reference.add(name, q, LearnerKind::Td, &params).unwrap();
    }
    for (t, w) in ticks.windows(2).enumerate() {
        if t == 300 {
            let before = fast.predictions();
            fast.negate_weights();
            reference.negate_weights();
            // Right after, every prediction is exactly the negative of the one before.
            for (b, a) in before.iter().zip(fast.predictions()) {
                assert_eq!((-b).to_bits(), a.to_bits());
            }
        }
        fast.step(&step(&w[0], &w[1])).unwrap();
        reference.step(&step(&w[0], &w[1])).unwrap();
    }
    for (f, r) in fast.predictions().iter().zip(reference.predictions()) {
        assert!((f - r).abs() <= TOL * (1.0 + r.abs()), "{f} vs {r}");
    }
}

#[test]
fn a_diverging_fast_demon_is_frozen_and_reported() {
    let mut ticks = stream(14, 400);
    ticks[200].obs[1] = f64::NAN;
    let mut fast = FastHorde::new(N, 1);
    let mut add = |name, channel, alpha| {
        let q = Question::on_policy(
            Cumulant::Channel(channel),
            Termination::constant(0.9).unwrap(),
        );
        let params = LearnerParams::new(alpha, 0.9);
        fast.add(name, q, LearnerKind::Td, &params).unwrap()
    };
    let light = add("light", 0, StepSize::PerActiveFeature(0.1));
    let ir = add("ir", 1, StepSize::PerActiveFeature(0.1));
    let wild = add("wild", 0, StepSize::Constant(10.0));
    for w in ticks.windows(2) {
        fast.step(&step(&w[0], &w[1])).unwrap();
    }
    assert_eq!(fast.status(light), &DemonStatus::Learning);
    assert!(fast.prediction(light).is_finite());
    assert!(matches!(
        fast.status(ir),
        DemonStatus::Diverged { tick: 200, .. }
    ));
    assert!(matches!(fast.status(wild), DemonStatus::Diverged { .. }));
    assert!(fast.prediction(wild).is_nan());
}

#[test]
fn the_fast_path_refuses_what_it_cannot_do_and_a_broken_stream() {
    let mut fast = FastHorde::new(N, 1);
    let q = Question::on_policy(Cumulant::Channel(0), Termination::constant(0.9).unwrap());
    let p = LearnerParams::new(StepSize::PerActiveFeature(0.1), 0.9);
    assert!(fast.add("gq", q.clone(), LearnerKind::Gq, &p).is_err());
    assert!(fast.add("htd", q.clone(), LearnerKind::Htd, &p).is_err());
    let greedy = Question {
        policy: horde_twin::horde::TargetPolicy::Greedy(DemonId(0)),
        ..q.clone()
    };
    assert!(fast.add("greedy", greedy, LearnerKind::Gtd, &p).is_err());
    fast.add("td", q, LearnerKind::Td, &p).unwrap();
    let ticks = stream(15, 4);
    fast.step(&step(&ticks[0], &ticks[1])).unwrap();
    assert!(
        fast.step(&step(&ticks[2], &ticks[3])).is_err(),
        "x_t must follow x_tp1"
    );
}

/// GTD(λ) demons, off-policy (constant-action and Gibbs targets: ρ ∈ {0, 1/μ, …}), with event
/// and soft terminations, half of them monitored by RUPEE_vec.
#[test]
fn fast_gtd_and_rupee_match_the_reference_learners() {
    use horde_twin::horde::{RupeeVec, TargetPolicy};
    const ACTIONS: usize = 3;
    let ticks = stream(21, 4000);
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let actions = random_actions(&mut rng, ticks.len(), ACTIONS);
    let gibbs = random_gibbs(&mut rng, ACTIONS);
    let policies = [
        TargetPolicy::Behaviour,
        TargetPolicy::Constant(0),
        TargetPolicy::Constant(2),
        gibbs,
    ];
    let mut fast = FastHorde::new(N, ACTIONS);
    let mut reference = DemonSet::new(N, ACTIONS);
    let mut monitored = Vec::new();
    let questions = off_policy_questions(&policies);
    for (k, (name, q, params, alpha_0)) in questions.into_iter().enumerate() {
        if k % 2 == 0 {
            let (alpha_hat, beta_0) = (StepSize::PerActiveFeature(5.0 * alpha_0), 0.01);
            let id = fast
                .add_with_rupee(
                    name.clone(),
                    q.clone(),
                    &params,
                    RupeeKind::Vec,
                    alpha_hat,
                    beta_0,
                )
                .unwrap();
            let r = reference.add(name, q, LearnerKind::Gtd, &params).unwrap();
            reference
                .monitor_rupee(r, RupeeVec::new(N, alpha_hat, beta_0).unwrap())
                .unwrap();
            monitored.push(id);
        } else {
            fast.add(name.clone(), q.clone(), LearnerKind::Gtd, &params)
                .unwrap();
            reference.add(name, q, LearnerKind::Gtd, &params).unwrap();
        }
    }
    let (agreement, rupee) = run_off_policy(&mut fast, &mut reference, &ticks, &actions, ACTIONS);
    assert_none_diverged(&fast, &reference);
    agreement.check(&format!("{} GTD(λ) demons, 4000 ticks", fast.len()), &fast);
    rupee.check("their RUPEE_vec², ticks 100 on", &fast);
    assert!(monitored.iter().all(|id| rupee.scale[id.0] > 0.0));
}

/// RUPEE_scalar (thesis eq. 8.2) on the fast path, against [`RupeeScalar`] on the reference
/// learners: GTD(λ) demons on constant and Gibbs targets, with constant, event and soft
/// terminations, every one monitored.
#[test]
fn fast_rupee_scalar_matches_the_reference() {
    use horde_twin::horde::{RupeeScalar, TargetPolicy};
    const ACTIONS: usize = 3;
    let ticks = stream(22, 4000);
    let mut rng = ChaCha8Rng::seed_from_u64(6);
    let actions = random_actions(&mut rng, ticks.len(), ACTIONS);
    let gibbs = random_gibbs(&mut rng, ACTIONS);
    let policies = [TargetPolicy::Constant(1), gibbs, TargetPolicy::Behaviour];
    let mut fast = FastHorde::new(N, ACTIONS);
    let mut reference = DemonSet::new(N, ACTIONS);
    let questions = off_policy_questions(&policies);
    for (k, (name, q, params, alpha_0)) in questions.into_iter().enumerate() {
        // β₀ = 1 on some: the first average takes its sample whole every tick.
        let beta_0 = if k % 5 == 4 { 1.0 } else { 0.01 };
        let alpha_hat = StepSize::PerActiveFeature(5.0 * alpha_0);
        fast.add_with_rupee(
            name.clone(),
            q.clone(),
            &params,
            RupeeKind::Scalar,
            alpha_hat,
            beta_0,
        )
        .unwrap();
        let r = reference.add(name, q, LearnerKind::Gtd, &params).unwrap();
        reference
            .monitor_rupee_scalar(r, RupeeScalar::new(N, alpha_hat, beta_0).unwrap())
            .unwrap();
    }
    let (agreement, rupee) = run_off_policy(&mut fast, &mut reference, &ticks, &actions, ACTIONS);
    assert_none_diverged(&fast, &reference);
    agreement.check(&format!("{} GTD(λ) demons, 4000 ticks", fast.len()), &fast);
    rupee.check("their RUPEE_scalar², ticks 100 on", &fast);
    assert!((0..fast.len()).all(|k| rupee.scale[k] > 0.0));
}

/// GQ(λ) demons on state-action features: constant-action targets (ρ = 0 whenever another action
/// is taken, so the trace restarts often) and a Gibbs target, with event and soft terminations.
#[test]
fn fast_gq_matches_the_reference_learners() {
    use horde_twin::horde::TargetPolicy;
    const ACTIONS: usize = 3;
    let ticks = stream(31, 3000);
    let mut rng = ChaCha8Rng::seed_from_u64(6);
    // A behaviour that repeats its action with probability 0.5, so constant-action traces live
    // for a few ticks; μ(A_t|S_t) is then 0.5 + 0.5/3 for a repeat, 0.5/3 otherwise.
    let mut actions = vec![0usize];
    let mut mu = vec![1.0 / ACTIONS as f64];
    for _ in 1..ticks.len() {
        let last = *actions.last().unwrap();
        let a = if rng.random_bool(0.5) {
            last
        } else {
            rng.random_range(0..ACTIONS)
        };
        mu.push(if a == last {
            0.5 + 0.5 / 3.0
        } else {
            0.5 / 3.0
        });
        actions.push(a);
    }
    let gibbs = random_gibbs(&mut rng, ACTIONS);
    let policies = [TargetPolicy::Constant(0), TargetPolicy::Constant(2), gibbs];
    let mut fast = FastHorde::new(N, ACTIONS);
    let mut reference = DemonSet::new(N, ACTIONS);
    for (name, q, params, _) in off_policy_questions(&policies) {
        fast.add(name.clone(), q.clone(), LearnerKind::Gq, &params)
            .unwrap();
        reference.add(name, q, LearnerKind::Gq, &params).unwrap();
    }
    let mut agreement = Agreement::default();
    for (t, w) in ticks.windows(2).enumerate() {
        let s = Step {
            a_t: actions[t],
            mu_t: mu[t],
            ..step(&w[0], &w[1])
        };
        fast.step(&s).unwrap();
        reference.step(&s).unwrap();
        agreement.record(&fast.predictions(), &reference.predictions());
    }
    assert_none_diverged(&fast, &reference);
    agreement.check(&format!("{} GQ(λ) demons, 3000 ticks", fast.len()), &fast);
    let learned = agreement.scale.iter().filter(|&&s| s > 1e-3).count();
    assert!(learned > fast.len() / 2, "they learned little");
}

/// Groups large enough to fill several blocks (70 TD(λ) demons: 64 + 6; 40 GTD(λ) and 40
/// GQ(λ): 32 + 8), checked against the reference, and run with every kernel this CPU has and
/// serially: all must give the same bits.
#[test]
fn full_blocks_every_kernel_and_serial_runs_agree() {
    use horde_twin::horde::TargetPolicy;
    use horde_twin::horde::fast::Kernel;
    const ACTIONS: usize = 3;
    let ticks = stream(41, 1500);
    let mut rng = ChaCha8Rng::seed_from_u64(8);
    let actions: Vec<usize> = (0..ticks.len())
        .map(|_| rng.random_range(0..ACTIONS))
        .collect();
    let populate = |h: &mut dyn FnMut(String, Question, LearnerKind, LearnerParams)| {
        let gamma = Termination::constant(0.9).unwrap();
        for k in 0..70 {
            let q = Question::on_policy(Cumulant::Feature(3 * k), gamma.clone());
            let p = LearnerParams::new(StepSize::PerActiveFeature(0.1), 0.9);
            h(format!("td {k}"), q, LearnerKind::Td, p);
        }
        for k in 0..40 {
            let q = Question {
                cumulant: Cumulant::Feature(5 * k),
                termination: gamma.clone(),
                policy: TargetPolicy::Constant(1),
            };
            let p = LearnerParams::new(StepSize::PerActiveFeature(0.1), 0.9)
                .with_alpha_h(StepSize::PerActiveFeature(0.01));
            h(format!("gtd {k}"), q.clone(), LearnerKind::Gtd, p);
            h(format!("gq {k}"), q, LearnerKind::Gq, p);
        }
    };
    let fast_with = |kernel: Kernel, parallel: bool| {
        let mut h = FastHorde::new(N, ACTIONS);
        h.set_kernel(kernel);
        h.set_parallel(parallel);
        populate(&mut |name, q, kind, p| {
            h.add(name, q, kind, &p).unwrap();
        });
        h
    };
    let mut reference = DemonSet::new(N, ACTIONS);
    populate(&mut |name, q, kind, p| {
        reference.add(name, q, kind, &p).unwrap();
    });
    let mut runs: Vec<(String, FastHorde)> = vec![("auto".into(), fast_with(Kernel::Auto, true))];
    runs.push(("serial".into(), fast_with(Kernel::Auto, false)));
    for kernel in [Kernel::Generic, Kernel::Avx2, Kernel::Avx512] {
        if kernel.available() {
            runs.push((format!("{kernel:?}"), fast_with(kernel, true)));
        }
    }
    assert_eq!(runs[0].1.groups(), 3);
    let mut worst: f64 = 0.0;
    for (t, w) in ticks.windows(2).enumerate() {
        let s = Step {
            a_t: actions[t],
            mu_t: 1.0 / ACTIONS as f64,
            ..step(&w[0], &w[1])
        };
        reference.step(&s).unwrap();
        for (_, h) in runs.iter_mut() {
            h.step(&s).unwrap();
        }
        let bits = |h: &FastHorde| {
            h.predictions()
                .iter()
                .map(|v| v.to_bits())
                .collect::<Vec<_>>()
        };
        let first = bits(&runs[0].1);
        for (name, h) in &runs[1..] {
            assert_eq!(bits(h), first, "{name} differs from auto at tick {t}");
        }
        for (f, r) in runs[0].1.predictions().iter().zip(reference.predictions()) {
            worst = worst.max((f - r).abs() / (1.0 + r.abs()));
        }
    }
    println!(
        "{} runs ({}) agree bit for bit; largest relative gap to the reference {worst:.2e}",
        runs.len(),
        runs.iter()
            .map(|(n, _)| n.as_str())
            .collect::<Vec<_>>()
            .join(", ")
    );
    assert!(worst <= TOL);
    assert_eq!(runs[0].1.diverged().count(), 0);
}

/// RUPEE's average with β₀ = 1 (the instantaneous δe) and 0.5 (σ shrinks fast, so it must be
/// folded back often), on slowly decaying traces (γλ = 0.99).
#[test]
fn rupee_with_large_beta_0_matches_the_reference() {
    use horde_twin::horde::RupeeVec;
    let ticks = stream(51, 1500);
    let mut fast = FastHorde::new(N, 1);
    let mut reference = DemonSet::new(N, 1);
    let mut ids = Vec::new();
    for (k, beta_0) in [1.0, 0.5, 0.05].into_iter().enumerate() {
        let q = Question::on_policy(Cumulant::Channel(k), Termination::constant(0.99).unwrap());
        let p = LearnerParams::new(StepSize::PerActiveFeature(0.02), 1.0)
            .with_alpha_h(StepSize::PerActiveFeature(0.002));
        let alpha_hat = StepSize::PerActiveFeature(0.1);
        let name = format!("β₀ = {beta_0}");
        ids.push(
            fast.add_with_rupee(
                name.clone(),
                q.clone(),
                &p,
                RupeeKind::Vec,
                alpha_hat,
                beta_0,
            )
            .unwrap(),
        );
        let r = reference.add(name, q, LearnerKind::Gtd, &p).unwrap();
        reference
            .monitor_rupee(r, RupeeVec::new(N, alpha_hat, beta_0).unwrap())
            .unwrap();
    }
    let (mut worst, mut scale) = (vec![0.0f64; 3], vec![0.0f64; 3]);
    for w in ticks.windows(2) {
        let s = step(&w[0], &w[1]);
        fast.step(&s).unwrap();
        reference.step(&s).unwrap();
        for &id in &ids {
            let (f, r) = (
                fast.rupee(id).unwrap(),
                reference.demon(id).rupee().unwrap(),
            );
            worst[id.0] = worst[id.0].max((f * f - r * r).abs());
            scale[id.0] = scale[id.0].max(r * r);
        }
    }
    for &id in &ids {
        let relative = worst[id.0] / scale[id.0];
        println!(
            "{}: RUPEE² off by {relative:.2e} of its largest value",
            fast.name(id)
        );
        assert!(fast.rupee(id).unwrap().is_finite());
        assert!(relative <= 1e-3, "{}: {relative}", fast.name(id));
    }
}

#[test]
fn a_bad_termination_freezes_only_its_group() {
    let ticks = stream(61, 300);
    let mut fast = FastHorde::new(N, 1);
    let bad = Termination::Function(Expression::over_channels("Light0 * 3", &CHANNELS).unwrap());
    let p = LearnerParams::new(StepSize::PerActiveFeature(0.1), 0.9);
    let broken = fast
        .add(
            "broken",
            Question::on_policy(Cumulant::Channel(1), bad),
            LearnerKind::Td,
            &p,
        )
        .unwrap();
    let fine = fast
        .add(
            "fine",
            Question::on_policy(Cumulant::Channel(1), Termination::constant(0.9).unwrap()),
            LearnerKind::Td,
            &p,
        )
        .unwrap();
    for w in ticks.windows(2) {
        fast.step(&step(&w[0], &w[1])).unwrap();
    }
    assert!(matches!(
        fast.status(broken),
        DemonStatus::Diverged {
            fault: horde_twin::horde::Fault::GammaOutOfRange(_),
            ..
        }
    ));
    assert_eq!(fast.status(fine), &DemonStatus::Learning);
    assert!(fast.prediction(fine).is_finite());
}

#[test]
fn bad_steps_are_errors() {
    let ticks = stream(71, 4);
    let mut fast = FastHorde::new(N, 2);
    let q = Question::on_policy(Cumulant::Channel(2), Termination::constant(0.9).unwrap());
    fast.add(
        "td",
        q,
        LearnerKind::Td,
        &LearnerParams::new(StepSize::Constant(0.01), 0.9),
    )
    .unwrap();
    let zero_mu = Step {
        mu_t: 0.0,
        ..step(&ticks[0], &ticks[1])
    };
    assert!(fast.step(&zero_mu).unwrap_err().to_string().contains("μ"));
    fast.step(&step(&ticks[0], &ticks[1])).unwrap();
    // Same features, other readings: not the stream the Horde saw.
    let mut other = ticks[1].obs.clone();
    other[0] += 0.25;
    let wrong = Step {
        obs_t: &other,
        ..step(&ticks[1], &ticks[2])
    };
    assert!(matches!(
        fast.step(&wrong),
        Err(horde_twin::horde::HordeError::DiscontiguousStream)
    ));
    let short = [0.5];
    let too_short = Step {
        obs_tp1: &short,
        ..step(&ticks[1], &ticks[2])
    };
    assert!(
        fast.step(&too_short).is_err(),
        "the demon reads channel 2 of 1"
    );
}

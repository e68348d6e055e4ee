//! The Horde: many demons on one stream. Parallel updates are bit-identical to one-by-one
//! updates and to the reference learners run alone; a diverging demon or a NaN reading is
//! reported and frozen without touching the others.

use horde_twin::horde::learners::{Gtd, Td};
use horde_twin::horde::{
    Cumulant, DemonId, DemonSet, DemonStatus, Expression, Fault, GibbsPolicy, Horde, Learner,
    LearnerKind, LearnerParams, Question, SparseVec, Step, StepSize, TargetPolicy, Termination,
    Transition,
};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

const N: usize = 24;
const ACTIONS: usize = 3;
const CHANNELS: [&str; 3] = ["Light0", "IRDistance0", "MotorCurrent0"];

struct Tick {
    obs: Vec<f64>,
    x: SparseVec,
    action: usize,
}

fn stream(seed: u64, len: usize) -> Vec<Tick> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..len)
        .map(|_| {
            let obs: Vec<f64> = (0..CHANNELS.len())
                .map(|_| rng.random_range(0.0..1.0))
                .collect();
            // A bias plus a few random active features.
            let mut active = vec![0];
            active.extend((1..N).filter(|_| rng.random_bool(0.2)));
            Tick {
                obs,
                x: SparseVec::binary(N, active).unwrap(),
                action: rng.random_range(0..ACTIONS),
            }
        })
        .collect()
}

/// The Horde's step from tick `w[0]` to `w[1]`, under the uniformly random behaviour.
fn step_of(w: &[Tick]) -> Step<'_> {
    Step {
        x_t: &w[0].x,
        x_tp1: &w[1].x,
        obs_t: &w[0].obs,
        obs_tp1: &w[1].obs,
        a_t: w[0].action,
        mu_t: 1.0 / ACTIONS as f64,
    }
}

/// A reference learner's transition from tick `w[0]` to `w[1]`: cumulant channel `channel`,
/// γ = 0.8 throughout, importance-sampling ratio `rho_t`.
fn transition(w: &[Tick], channel: usize, rho_t: f64) -> Transition<'_> {
    Transition {
        x_t: &w[0].x,
        x_tp1: &w[1].x,
        rho_t,
        z_tp1: w[1].obs[channel],
        gamma_t: 0.8,
        gamma_tp1: 0.8,
    }
}

/// `ρ_t` of the target policy that always takes `action`, under the uniform behaviour.
fn rho_of_constant(w: &[Tick], action: usize) -> f64 {
    if w[0].action == action {
        ACTIONS as f64
    } else {
        0.0
    }
}

fn td_params(alpha: f64) -> LearnerParams {
    LearnerParams::new(StepSize::PerActiveFeature(alpha), 0.9)
}

fn gtd_params() -> LearnerParams {
    td_params(0.1).with_alpha_h(StepSize::PerActiveFeature(0.01))
}

/// A mixed Horde: on-policy TD(λ) nexting demons, off-policy GTD(λ) demons on constant and Gibbs
/// policies, an event termination, an outcome cumulant, a compositional cumulant, GQ(λ) and a
/// Greedy-GQ(λ) control demon with a prediction demon about its greedy policy.
fn mixed_horde() -> DemonSet {
    let mut set = DemonSet::new(N, ACTIONS);
    populate(Set::Reference(&mut set));
    set
}

/// What both `DemonSet` and `Horde` can be filled with, their `add` and `add_control`
/// unwrapped.
enum Set<'a> {
    Reference(&'a mut DemonSet),
    Horde(&'a mut Horde),
}

impl Set<'_> {
    fn add(&mut self, name: String, q: Question, kind: LearnerKind, p: &LearnerParams) -> DemonId {
        match self {
            Set::Reference(set) => set.add(name, q, kind, p),
            Set::Horde(horde) => horde.add(name, q, kind, p),
        }
        .unwrap()
    }

    fn add_control(
        &mut self,
        name: &str,
        c: Cumulant,
        t: Termination,
        p: &LearnerParams,
    ) -> DemonId {
        match self {
            Set::Reference(set) => set.add_control(name, c, t, p),
            Set::Horde(horde) => horde.add_control(name, c, t, p),
        }
        .unwrap()
    }
}

fn populate(mut set: Set<'_>) {
    let expr = |text: &str| Expression::over_channels(text, &CHANNELS).unwrap();
    for (c, name) in CHANNELS.iter().enumerate() {
        for gamma in [0.0, 0.8, 0.95] {
            set.add(
                format!("{name}/γ{gamma}"),
                Question::on_policy(Cumulant::Channel(c), Termination::constant(gamma).unwrap()),
                LearnerKind::Td,
                &td_params(0.1),
            );
        }
    }
    for a in 0..ACTIONS {
        set.add(
            format!("light under action {a}"),
            Question {
                cumulant: Cumulant::Channel(0),
                termination: Termination::constant(0.8).unwrap(),
                policy: TargetPolicy::Constant(a),
            },
            LearnerKind::Gtd,
            &gtd_params(),
        );
    }
    let mut rng = ChaCha8Rng::seed_from_u64(99);
    let mut pairs = Vec::new();
    for i in 0..N * ACTIONS {
        if rng.random_bool(0.3) {
            pairs.push((i, rng.random_range(-1.0..1.0)));
        }
    }
    let theta = SparseVec::from_pairs(N * ACTIONS, pairs).unwrap();
    set.add(
        "gibbs".into(),
        Question {
            cumulant: Cumulant::Expression(expr("abs(Light0 * MotorCurrent0)")),
            termination: Termination::constant(0.5).unwrap(),
            policy: TargetPolicy::Gibbs(GibbsPolicy { theta }),
        },
        LearnerKind::Htd,
        &gtd_params(),
    );
    set.add(
        "imminence".into(),
        Question::on_policy(
            Cumulant::Outcome(Box::new(Cumulant::Constant(1.0))),
            Termination::event(expr("IRDistance0 > 0.9"), 0.0, 0.8).unwrap(),
        ),
        LearnerKind::TrueOnlineTd,
        &td_params(0.1),
    );
    set.add(
        "compositional".into(),
        Question::on_policy(
            Cumulant::Prediction(DemonId(1)),
            Termination::constant(0.5).unwrap(),
        ),
        LearnerKind::Td,
        &td_params(0.1),
    );
    set.add(
        "gq forward".into(),
        Question {
            cumulant: Cumulant::Constant(1.0),
            termination: Termination::event(expr("Light0 > 0.7"), 0.0, 0.9).unwrap(),
            policy: TargetPolicy::Constant(0),
        },
        LearnerKind::Gq,
        &gtd_params(),
    );
    let control = set.add_control(
        "seek light",
        Cumulant::Channel(0),
        Termination::constant(0.9).unwrap(),
        &LearnerParams::new(StepSize::PerActiveFeature(0.1), 0.5),
    );
    set.add(
        "current under the greedy policy".into(),
        Question {
            cumulant: Cumulant::Channel(2),
            termination: Termination::constant(0.8).unwrap(),
            policy: TargetPolicy::Greedy(control),
        },
        LearnerKind::Gtd,
        &gtd_params(),
    );
}

fn run(set: &mut DemonSet, ticks: &[Tick]) -> Vec<Vec<f64>> {
    ticks
        .windows(2)
        .map(|w| {
            set.step(&step_of(w)).unwrap();
            set.predictions()
        })
        .collect()
}

#[test]
fn parallel_horde_is_bit_identical_to_one_by_one() {
    let ticks = stream(1, 3000);
    let mut parallel = mixed_horde();
    let mut serial = mixed_horde();
    serial.set_parallel(false);
    let p = run(&mut parallel, &ticks);
    let s = run(&mut serial, &ticks);
    for (t, (a, b)) in p.iter().zip(&s).enumerate() {
        let (a, b): (Vec<u64>, Vec<u64>) = (
            a.iter().map(|v| v.to_bits()).collect(),
            b.iter().map(|v| v.to_bits()).collect(),
        );
        assert_eq!(a, b, "tick {t}");
    }
    assert_eq!(parallel.diverged().count(), 0);
    // The demons learned something: predictions are not all still zero.
    assert!(p.last().unwrap().iter().filter(|v| v.abs() > 1e-3).count() > 10);
}

#[test]
fn horde_demons_equal_the_reference_learners_alone() {
    let ticks = stream(2, 2000);
    let mut set = mixed_horde();
    run(&mut set, &ticks);
    let p = td_params(0.1).check().unwrap();
    let mut td = Td::new(N, &p);
    let mut gtd = Gtd::new(N, &gtd_params().check().unwrap());
    for w in ticks.windows(2) {
        td.update(&transition(w, 1, 1.0));
        let rho_t = rho_of_constant(w, 2);
        gtd.update(&transition(w, 0, rho_t));
    }
    let td_demon = set.by_name("IRDistance0/γ0.8").unwrap();
    assert_eq!(td_demon.learner().weights(), td.weights());
    assert_eq!(td_demon.prediction(), td.predict(&ticks.last().unwrap().x));
    let gtd_demon = set.by_name("light under action 2").unwrap();
    assert_eq!(gtd_demon.learner().weights(), gtd.weights());
}

#[test]
fn a_diverging_demon_is_frozen_and_the_others_go_on() {
    let ticks = stream(3, 400);
    let mut set = DemonSet::new(N, ACTIONS);
    let question =
        || Question::on_policy(Cumulant::Channel(0), Termination::constant(0.99).unwrap());
    let steady = set
        .add("steady", question(), LearnerKind::Td, &td_params(0.1))
        .unwrap();
    // α far above 2/‖x‖ makes TD(λ) blow up exponentially.
    let wild = set
        .add(
            "wild",
            question(),
            LearnerKind::Td,
            &LearnerParams::new(StepSize::Constant(50.0), 0.9),
        )
        .unwrap();
    run(&mut set, &ticks);
    let DemonStatus::Diverged { tick, fault } = set.demon(wild).status().clone() else {
        panic!("the wild demon should have diverged");
    };
    assert_eq!(fault, Fault::NonFiniteWeights);
    assert!(tick > 1 && tick < 399, "diverged at tick {tick}");
    assert!(set.demon(wild).prediction().is_nan());
    assert_eq!(
        set.diverged().map(|(id, _)| id).collect::<Vec<_>>(),
        vec![wild]
    );
    // The steady demon is exactly what it would be alone.
    let mut alone = DemonSet::new(N, ACTIONS);
    alone
        .add("steady", question(), LearnerKind::Td, &td_params(0.1))
        .unwrap();
    run(&mut alone, &ticks);
    assert_eq!(
        set.demon(steady).learner().weights(),
        alone.demon(DemonId(0)).learner().weights()
    );
}

#[test]
fn a_nan_reading_faults_only_the_demons_that_read_it() {
    let mut ticks = stream(4, 200);
    ticks[100].obs[1] = f64::NAN;
    let mut set = DemonSet::new(N, ACTIONS);
    let light = set
        .add(
            "light",
            Question::on_policy(Cumulant::Channel(0), Termination::constant(0.8).unwrap()),
            LearnerKind::Td,
            &td_params(0.1),
        )
        .unwrap();
    let ir = set
        .add(
            "ir",
            Question::on_policy(Cumulant::Channel(1), Termination::constant(0.8).unwrap()),
            LearnerKind::Td,
            &td_params(0.1),
        )
        .unwrap();
    run(&mut set, &ticks);
    assert_eq!(set.demon(light).status(), &DemonStatus::Learning);
    match set.demon(ir).status() {
        DemonStatus::Diverged {
            tick: 100,
            fault:
                Fault::NonFiniteSignal {
                    what: "cumulant",
                    value,
                },
        } => assert!(value.is_nan()),
        other => panic!("unexpected status {other:?}"),
    }
    // Its weights were not poisoned: they stayed finite, frozen at the tick before.
    assert!(
        set.demon(ir)
            .learner()
            .weights()
            .iter()
            .all(|w| w.is_finite())
    );
}

#[test]
fn demons_are_addressable_and_questions_are_checked() {
    let set = mixed_horde();
    let id = set.id("gibbs").unwrap();
    assert_eq!(set.demon(id).name(), "gibbs");
    assert!(set.by_name("nobody").is_err());
    let mut set = DemonSet::new(N, ACTIONS);
    let q = || Question::on_policy(Cumulant::Channel(0), Termination::constant(0.5).unwrap());
    set.add("a", q(), LearnerKind::Td, &td_params(0.1)).unwrap();
    assert!(
        set.add("a", q(), LearnerKind::Td, &td_params(0.1)).is_err(),
        "duplicate name"
    );
    assert!(
        set.add("b", q(), LearnerKind::Gq, &td_params(0.1)).is_err(),
        "GQ on-policy"
    );
    let bad_alpha = set
        .add("c", q(), LearnerKind::Td, &td_params(-1.0))
        .unwrap_err();
    assert!(bad_alpha.to_string().contains("-1"), "{bad_alpha}");
    let bad_action = Question {
        policy: TargetPolicy::Constant(7),
        ..q()
    };
    assert!(
        set.add("d", bad_action, LearnerKind::Gtd, &gtd_params())
            .is_err()
    );
    assert!(Termination::constant(1.5).is_err());
    let greedy_in_td = Question {
        policy: TargetPolicy::Greedy(DemonId(0)),
        ..q()
    };
    assert!(
        set.add("e", greedy_in_td, LearnerKind::Gtd, &gtd_params())
            .is_err()
    );
}

#[test]
fn monitors_follow_their_demon() {
    use horde_twin::horde::{RupeeVec, Ude};
    let ticks = stream(5, 800);
    let mut set = DemonSet::new(N, ACTIONS);
    let q = Question {
        cumulant: Cumulant::Channel(0),
        termination: Termination::constant(0.8).unwrap(),
        policy: TargetPolicy::Constant(1),
    };
    let id = set
        .add("light", q, LearnerKind::Gtd, &gtd_params())
        .unwrap();
    let rupee = || RupeeVec::with_robot_settings(N, StepSize::PerActiveFeature(0.1), 0.9).unwrap();
    set.monitor_rupee(id, rupee()).unwrap();
    set.monitor_ude(id, Ude::with_thesis_settings(0.1 / 5.0, 1e-3).unwrap());
    assert!(
        set.monitor_rupee(
            id,
            RupeeVec::new(N + 1, StepSize::Constant(0.1), 0.1).unwrap()
        )
        .is_err()
    );
    run(&mut set, &ticks);
    // The same by hand: a GTD(λ) learner and RUPEE_vec fed its δ and trace.
    let mut gtd = Gtd::new(N, &gtd_params().check().unwrap());
    let mut by_hand = rupee();
    for w in ticks.windows(2) {
        let rho_t = rho_of_constant(w, 1);
        let delta = gtd.update(&transition(w, 0, rho_t));
        by_hand.update(delta, gtd.trace().unwrap(), &w[0].x);
    }
    let demon = set.demon(id);
    assert_eq!(demon.rupee(), Some(by_hand.value()));
    assert!(demon.rupee().unwrap() > 0.0);
    assert!(demon.ude().unwrap().is_finite());
}

#[test]
fn the_horde_puts_what_it_can_on_the_fast_path_and_agrees_with_the_reference() {
    let ticks = stream(6, 2000);
    let mut fast = Horde::new(N, ACTIONS);
    let mut reference = Horde::new(N, ACTIONS);
    reference.set_fast(false);
    populate(Set::Horde(&mut fast));
    populate(Set::Horde(&mut reference));
    for w in ticks.windows(2) {
        let step = step_of(w);
        fast.step(&step).unwrap();
        reference.step(&step).unwrap();
    }
    let by_name = |name: &str| fast.id(name).unwrap();
    // On-policy TD(λ), off-policy GTD(λ) and GQ(λ) go fast; the demon another one reads, the
    // HTD(λ), true online TD(λ) and control demons stay on the reference learners.
    assert!(fast.is_fast(by_name("Light0/γ0")));
    assert!(fast.is_fast(by_name("light under action 2")));
    assert!(fast.is_fast(by_name("gq forward")));
    assert!(
        !fast.is_fast(DemonId(1)),
        "demon #1 is read by the compositional demon"
    );
    for name in ["gibbs", "imminence", "seek light", "compositional"] {
        assert!(!fast.is_fast(by_name(name)), "{name}");
    }
    assert!(!reference.is_fast(by_name("Light0/γ0")));
    assert!(fast.diverged().is_empty() && reference.diverged().is_empty());
    let worst = fast
        .predictions()
        .iter()
        .zip(reference.predictions())
        .map(|(f, r)| (f - r).abs() / (1.0 + r.abs()))
        .fold(0.0, f64::max);
    println!("largest |fast − reference| / (1 + |reference|) = {worst:.2e}");
    for (k, (f, r)) in fast
        .predictions()
        .iter()
        .zip(reference.predictions())
        .enumerate()
    {
        assert!(
            (f - r).abs() <= 1e-4 * (1.0 + r.abs()),
            "{}: fast {f} vs reference {r}",
            fast.name(DemonId(k))
        );
    }
    assert!(
        Horde::add(
            &mut fast,
            "late",
            Question::on_policy(Cumulant::Channel(0), Termination::constant(0.5).unwrap()),
            LearnerKind::Td,
            &td_params(0.1)
        )
        .is_err()
    );
}

#[test]
fn followers_of_a_diverged_control_demon_are_faulted_not_misled() {
    let ticks = stream(7, 300);
    let mut set = DemonSet::new(N, ACTIONS);
    // A control demon with an enormous step size diverges quickly.
    let control = set
        .add_control(
            "wild control",
            Cumulant::Channel(0),
            Termination::constant(0.99).unwrap(),
            &LearnerParams::new(StepSize::Constant(100.0), 0.9),
        )
        .unwrap();
    let follower = set
        .add(
            "follower",
            Question {
                cumulant: Cumulant::Channel(1),
                termination: Termination::constant(0.5).unwrap(),
                policy: TargetPolicy::Greedy(control),
            },
            LearnerKind::Gtd,
            &gtd_params(),
        )
        .unwrap();
    run(&mut set, &ticks);
    assert!(matches!(
        set.demon(control).status(),
        DemonStatus::Diverged { .. }
    ));
    match set.demon(follower).status() {
        DemonStatus::Diverged {
            fault: Fault::NonFiniteSignal { what, .. },
            ..
        } => assert!(what.contains('ρ'), "{what}"),
        other => panic!("the follower should be faulted on ρ, not {other:?}"),
    }
}

#[test]
fn a_zero_behaviour_probability_is_an_error() {
    let ticks = stream(8, 3);
    let mut set = mixed_horde();
    let err = set
        .step(&horde_twin::horde::Step {
            x_t: &ticks[0].x,
            x_tp1: &ticks[1].x,
            obs_t: &ticks[0].obs,
            obs_tp1: &ticks[1].obs,
            a_t: 0,
            mu_t: 0.0,
        })
        .unwrap_err();
    assert!(err.to_string().contains("μ"), "{err}");
}

//! Behaviour policies μ: how the runner picks the action `A_t` of each tick, with its
//! probability `μ(A_t|S_t)` (which off-policy demons divide by, thesis §4.4).
//!
//! Each policy is a small state machine over the observation and a seeded random stream, so a
//! seed reproduces its choices exactly. A replay robot's behaviour is the recorded one: the
//! actions and probabilities of its log.

use rand::Rng;
use rand_chacha::ChaCha8Rng;

use super::robots::Replay;
use horde_robot::Observation;

/// A wall follower over channel names (thesis §5.3, written over any robot's channels): back
/// off when `front` reads at least `front_blocked`; else slide away when `side` reads at least
/// `too_close`; else slide towards the wall when `side` reads below `too_far`; else go forward.
/// With probability `epsilon` the action is uniformly random instead.
#[derive(Clone, Debug, PartialEq)]
pub struct WallFollower {
    pub front: usize,
    pub side: usize,
    pub front_blocked: f64,
    pub too_close: f64,
    pub too_far: f64,
    pub forward: usize,
    pub back_off: usize,
    pub toward: usize,
    pub away: usize,
    pub epsilon: f64,
}

/// A validated behaviour.
#[derive(Clone, Debug, PartialEq)]
pub enum BehaviourSpec {
    /// The actions and probabilities recorded in a replayed log.
    Recorded,
    /// Always the same action (μ = 1).
    Constant(usize),
    /// A uniformly random action among `actions`, except that with probability `persistence`
    /// the previous action is repeated (thesis §8.4.1 uses 0.5).
    Random {
        actions: Vec<usize>,
        persistence: f64,
    },
    /// Phases of `(action, ticks)`, in order, then again from the first when `repeat` (else
    /// the last action holds). μ = 1.
    Scripted {
        phases: Vec<(usize, u64)>,
        repeat: bool,
    },
    WallFollower(WallFollower),
    /// The greedy policy of control demon `demon` (its index in the scenario), with a uniformly
    /// random action instead with probability `epsilon`.
    Greedy {
        demon: usize,
        epsilon: f64,
    },
    /// A random behaviour with persistence interrupted by on-policy test excursions and a
    /// recovery, learned from only while it is random (thesis §8.4.1, Algorithm 1; see
    /// [`super::excursions`]). This policy picks the random actions; the runner's
    /// [`Excursions`](super::Excursions) picks the test and recovery actions.
    Excursions(super::excursions::ExcursionSpec),
    /// Thesis §9.2's adaptive behaviour (Algorithm 2): the target policy of the demon with the
    /// largest UDE, when it is large enough ([`UdeAdaptive`](super::adaptive::UdeAdaptive)).
    UdeAdaptive(super::adaptive::UdeAdaptive),
}

/// A behaviour while it runs.
#[derive(Debug)]
pub struct Behaviour<'a> {
    spec: BehaviourSpec,
    n_actions: usize,
    previous: Option<usize>,
    replay: Option<&'a Replay>,
    /// The state of a [`BehaviourSpec::UdeAdaptive`] behaviour.
    adaptive: super::adaptive::AdaptiveState,
}

impl<'a> Behaviour<'a> {
    /// The behaviour `spec` over `n_actions` actions; `replay` is the log of a replay robot.
    pub fn new(spec: &BehaviourSpec, n_actions: usize, replay: Option<&'a Replay>) -> Self {
        Self {
            spec: spec.clone(),
            n_actions: n_actions.max(1),
            previous: None,
            replay,
            adaptive: Default::default(),
        }
    }

    /// Tells a [`BehaviourSpec::UdeAdaptive`] behaviour the latest UDE of each of its demons
    /// (the others ignore it).
    pub fn set_ude(&mut self, ude: &[f64]) {
        self.adaptive.set_ude(ude);
    }

    /// The demon whose target policy a [`BehaviourSpec::UdeAdaptive`] behaviour follows now (an
    /// index into its `demons`; `None` while it recovers from a bump, and for the others).
    pub fn following(&self) -> Option<usize> {
        self.adaptive.following()
    }

    /// The action for tick `tick` from observation `obs`, and its probability under μ. A
    /// [`BehaviourSpec::Greedy`] behaviour is told its control demon's greedy action in
    /// `greedy` (the others ignore it).
    pub fn choose(
        &mut self,
        tick: u64,
        obs: &Observation,
        greedy: Option<usize>,
        rng: &mut ChaCha8Rng,
    ) -> (usize, f64) {
        let chosen = match &self.spec {
            BehaviourSpec::Recorded => {
                let replay = self
                    .replay
                    .expect("a recorded behaviour has a replay robot");
                let t = tick as usize;
                let mu = replay.recorded_mu.as_ref().map_or(1.0, |m| m[t]);
                (replay.recorded_actions[t], mu)
            }
            BehaviourSpec::Constant(a) => (*a, 1.0),
            BehaviourSpec::Random {
                actions,
                persistence,
            } => random_with_persistence(actions, *persistence, self.previous, rng),
            BehaviourSpec::Excursions(e) => {
                random_with_persistence(&e.actions, e.persistence, self.previous, rng)
            }
            BehaviourSpec::Scripted { phases, repeat } => {
                let total: u64 = phases.iter().map(|p| p.1).sum();
                let mut t = if *repeat { tick % total } else { tick };
                let mut action = phases.last().expect("at least one phase").0;
                for &(a, ticks) in phases {
                    if t < ticks {
                        action = a;
                        break;
                    }
                    t -= ticks;
                }
                (action, 1.0)
            }
            BehaviourSpec::WallFollower(w) => {
                let v = &obs.values;
                let rule = if v[w.front] >= w.front_blocked {
                    w.back_off
                } else if v[w.side] >= w.too_close {
                    w.away
                } else if v[w.side] < w.too_far {
                    w.toward
                } else {
                    w.forward
                };
                epsilon_greedy(rule, w.epsilon, self.n_actions, rng)
            }
            BehaviourSpec::Greedy { epsilon, .. } => {
                let rule = greedy.expect("a greedy behaviour is told its demon's greedy action");
                epsilon_greedy(rule, *epsilon, self.n_actions, rng)
            }
            BehaviourSpec::UdeAdaptive(spec) => self.adaptive.choose(spec, tick, obs, rng),
        };
        self.previous = Some(chosen.0);
        chosen
    }
}

/// A uniformly random one of `actions`, except that with probability `persistence` the
/// `previous` action is repeated (when it is one of them), and the probability of the action
/// picked.
fn random_with_persistence(
    actions: &[usize],
    persistence: f64,
    previous: Option<usize>,
    rng: &mut ChaCha8Rng,
) -> (usize, f64) {
    let k = actions.len() as f64;
    let repeat = previous
        .filter(|p| actions.contains(p))
        .filter(|_| rng.random::<f64>() < persistence);
    let a = repeat.unwrap_or_else(|| actions[rng.random_range(0..actions.len())]);
    // An action listed more than once is drawn as often as it is listed.
    let copies = actions.iter().filter(|&&b| b == a).count() as f64;
    let fresh = (1.0 - persistence) * copies / k;
    let mu = match previous.filter(|p| actions.contains(p)) {
        Some(p) if p == a => persistence + fresh,
        Some(_) => fresh,
        None => copies / k,
    };
    (a, mu)
}

/// `rule`, or with probability `epsilon` a uniformly random one of `n_actions` actions, and
/// the probability of the action picked.
fn epsilon_greedy(
    rule: usize,
    epsilon: f64,
    n_actions: usize,
    rng: &mut ChaCha8Rng,
) -> (usize, f64) {
    let uniform = epsilon / n_actions as f64;
    let a = if rng.random::<f64>() < epsilon {
        rng.random_range(0..n_actions)
    } else {
        rule
    };
    let mu = if a == rule {
        1.0 - epsilon + uniform
    } else {
        uniform
    };
    (a, mu)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    fn obs(values: Vec<f64>) -> Observation {
        Observation::new(0.0, values)
    }

    #[test]
    fn random_with_persistence_reports_its_probabilities() {
        let spec = BehaviourSpec::Random {
            actions: vec![0, 1, 2],
            persistence: 0.5,
        };
        let mut b = Behaviour::new(&spec, 3, None);
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let (first, mu) = b.choose(0, &obs(vec![]), None, &mut rng);
        assert!(first < 3);
        assert_eq!(mu, 1.0 / 3.0);
        let mut previous = first;
        let mut repeats = 0;
        for t in 1..3000 {
            let (a, mu) = b.choose(t, &obs(vec![]), None, &mut rng);
            if a == previous {
                repeats += 1;
                assert!((mu - (0.5 + 0.5 / 3.0)).abs() < 1e-12);
            } else {
                assert!((mu - 0.5 / 3.0).abs() < 1e-12);
            }
            previous = a;
        }
        // P(repeat) = 0.5 + 0.5/3 = 2/3.
        let rate = repeats as f64 / 2999.0;
        assert!((rate - 2.0 / 3.0).abs() < 0.03, "{rate}");
    }

    #[test]
    fn scripted_phases_repeat_or_hold() {
        let spec = BehaviourSpec::Scripted {
            phases: vec![(2, 2), (0, 1)],
            repeat: true,
        };
        let mut b = Behaviour::new(&spec, 3, None);
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let got: Vec<usize> = (0..6)
            .map(|t| b.choose(t, &obs(vec![]), None, &mut rng).0)
            .collect();
        assert_eq!(got, [2, 2, 0, 2, 2, 0]);
        let spec = BehaviourSpec::Scripted {
            phases: vec![(2, 2), (0, 1)],
            repeat: false,
        };
        let mut b = Behaviour::new(&spec, 3, None);
        let got: Vec<usize> = (0..6)
            .map(|t| b.choose(t, &obs(vec![]), None, &mut rng).0)
            .collect();
        assert_eq!(got, [2, 2, 0, 0, 0, 0]);
    }

    #[test]
    fn wall_follower_follows_its_rule() {
        let w = WallFollower {
            front: 0,
            side: 1,
            front_blocked: 200.0,
            too_close: 150.0,
            too_far: 50.0,
            forward: 0,
            back_off: 1,
            toward: 2,
            away: 3,
            epsilon: 0.0,
        };
        let mut b = Behaviour::new(&BehaviourSpec::WallFollower(w), 4, None);
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let mut pick = |f: f64, s: f64| b.choose(0, &obs(vec![f, s]), None, &mut rng);
        assert_eq!(pick(250.0, 100.0), (1, 1.0));
        assert_eq!(pick(10.0, 160.0), (3, 1.0));
        assert_eq!(pick(10.0, 10.0), (2, 1.0));
        assert_eq!(pick(10.0, 100.0), (0, 1.0));
    }

    #[test]
    fn an_action_listed_twice_is_drawn_and_reported_twice_as_often() {
        let spec = BehaviourSpec::Random {
            actions: vec![0, 0, 1],
            persistence: 0.5,
        };
        let mut b = Behaviour::new(&spec, 2, None);
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let (a, mu) = b.choose(0, &obs(vec![]), None, &mut rng);
        assert_eq!(mu, if a == 0 { 2.0 / 3.0 } else { 1.0 / 3.0 });
        let mut previous = a;
        for t in 1..200 {
            let (a, mu) = b.choose(t, &obs(vec![]), None, &mut rng);
            let fresh = 0.5 * if a == 0 { 2.0 } else { 1.0 } / 3.0;
            let expected = if a == previous { 0.5 + fresh } else { fresh };
            assert!((mu - expected).abs() < 1e-12, "tick {t}: μ = {mu}");
            previous = a;
        }
    }
}

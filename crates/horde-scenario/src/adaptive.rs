//! The adaptive behaviour of thesis §9.2 (Algorithm 2): follow, for `steps` consecutive ticks,
//! the target policy of the demon whose unexpected demon error (UDE) is the largest, when that
//! UDE is at least `threshold`, else the target policy of a demon picked at random. A bump
//! interrupts the policy followed: a recovery sequence (stop, reverse, turn away) plays, each of
//! its phases for a fixed or a uniformly random number of ticks, and a policy is picked again. For the first `non_reactive_ticks` ticks the behaviour is the
//! thesis's non-reactive one instead: the same, except that every pick is random and lasts a
//! random number of ticks, 1 to `steps` (the thesis's probabilistic interruptions of forward
//! driving by rotations of random length).
//!
//! Each demon followed has a constant target policy (one action), so the behaviour is a rule over
//! the observation and the demons' UDE; it reports `μ(A_t|S_t) = 1` for the action it takes, as
//! the other rule-based behaviours do: a demon's ρ is 1 on the ticks its action is taken and 0
//! on the others.

use rand::Rng;
use rand_chacha::ChaCha8Rng;

use horde_robot::Observation;

/// `kind = "ude_adaptive"`, resolved.
#[derive(Clone, Debug, PartialEq)]
pub struct UdeAdaptive {
    /// The demons followed (their indices in the scenario), each monitored by UDE.
    pub demons: Vec<usize>,
    /// The action of each one's constant target policy.
    pub actions: Vec<usize>,
    /// Follow the demon with the largest UDE when it is at least this (thesis: 0.2).
    pub threshold: f64,
    /// Ticks one pick lasts, unless a bump interrupts it (thesis: 120).
    pub steps: u64,
    /// Ticks of the non-reactive behaviour at the start (thesis §9.2's first phase).
    pub non_reactive_ticks: u64,
    /// Channels that read ≥ 1 on a bump.
    pub bump: Vec<usize>,
    /// `(action, min ticks, max ticks)` played after a bump (thesis: stop, reverse 5 steps,
    /// turn clockwise for a random duration); each phase's length is drawn uniformly from
    /// `min..=max` when it starts.
    pub recover: Vec<(usize, u64, u64)>,
}

/// What the behaviour is doing.
#[derive(Clone, Debug, Default)]
pub(crate) struct AdaptiveState {
    /// The demon whose policy is followed (an index into [`UdeAdaptive::demons`]), and the
    /// ticks it has left.
    following: Option<(usize, u64)>,
    /// The recovery phase playing, and the ticks it has left.
    recovering: Option<(usize, u64)>,
    /// The latest UDE of each followed demon.
    ude: Vec<f64>,
}

impl AdaptiveState {
    /// The latest UDE of each of [`UdeAdaptive::demons`] (missing ones count as 0).
    pub fn set_ude(&mut self, ude: &[f64]) {
        self.ude.clear();
        self.ude.extend_from_slice(ude);
    }

    /// The demon whose policy is followed now (an index into [`UdeAdaptive::demons`]).
    pub fn following(&self) -> Option<usize> {
        self.following.map(|f| f.0)
    }

    /// Algorithm 2: the demon with the largest UDE when it reaches the threshold, else one at
    /// random; and how long to follow it.
    fn pick(&self, spec: &UdeAdaptive, tick: u64, rng: &mut ChaCha8Rng) -> (usize, u64) {
        let n = spec.demons.len();
        if tick < spec.non_reactive_ticks {
            return (rng.random_range(0..n), rng.random_range(1..=spec.steps));
        }
        let ude = |j: usize| {
            self.ude
                .get(j)
                .copied()
                .filter(|u| u.is_finite())
                .unwrap_or(0.0)
        };
        let best = (0..n)
            .reduce(|a, b| if ude(b) > ude(a) { b } else { a })
            .expect("at least one demon");
        if ude(best) >= spec.threshold {
            (best, spec.steps)
        } else {
            (rng.random_range(0..n), spec.steps)
        }
    }

    /// The action of tick `tick` from `obs`, and its probability (1: see the module docs).
    pub fn choose(
        &mut self,
        spec: &UdeAdaptive,
        tick: u64,
        obs: &Observation,
        rng: &mut ChaCha8Rng,
    ) -> (usize, f64) {
        let bumped = spec.bump.iter().any(|&c| obs.values[c] >= 1.0);
        let length = |phase: usize, rng: &mut ChaCha8Rng| {
            let (_, min, max) = spec.recover[phase];
            if max > min {
                rng.random_range(min..=max)
            } else {
                min
            }
        };
        if self.recovering.is_none() && bumped && !spec.recover.is_empty() {
            self.following = None;
            self.recovering = Some((0, length(0, rng)));
        }
        if let Some((phase, left)) = self.recovering {
            let action = spec.recover[phase].0;
            self.recovering = if left > 1 {
                Some((phase, left - 1))
            } else if phase + 1 < spec.recover.len() {
                Some((phase + 1, length(phase + 1, rng)))
            } else {
                None
            };
            return (action, 1.0);
        }
        let (j, left) = match self.following {
            Some((j, left)) if left > 0 => (j, left),
            _ => self.pick(spec, tick, rng),
        };
        self.following = Some((j, left - 1));
        (spec.actions[j], 1.0)
    }
}

#[cfg(test)]
mod tests {
    use rand::SeedableRng;

    use super::*;

    fn spec() -> UdeAdaptive {
        UdeAdaptive {
            demons: vec![0, 1],
            actions: vec![10, 20],
            threshold: 0.2,
            steps: 4,
            non_reactive_ticks: 0,
            bump: vec![0],
            recover: vec![(30, 1, 1), (31, 2, 2)],
        }
    }

    #[test]
    fn follows_the_largest_ude_above_the_threshold_and_recovers_from_bumps() {
        let s = spec();
        let mut state = AdaptiveState::default();
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let free = Observation::new(0.0, vec![0.0]);
        let bump = Observation::new(0.0, vec![1.0]);
        state.set_ude(&[0.1, 0.5]);
        let got: Vec<usize> = (0..4)
            .map(|t| state.choose(&s, t, &free, &mut rng).0)
            .collect();
        assert_eq!(got, [20; 4]);
        state.set_ude(&[0.9, 0.5]);
        assert_eq!(state.choose(&s, 4, &free, &mut rng).0, 10);
        assert_eq!(state.following(), Some(0));
        // A bump interrupts it: the recovery plays, whatever the sensors say meanwhile.
        let got: Vec<usize> = (5..8)
            .map(|t| state.choose(&s, t, &bump, &mut rng).0)
            .collect();
        assert_eq!(got, [30, 31, 31]);
        state.set_ude(&[0.0, 0.3]);
        assert_eq!(state.choose(&s, 8, &free, &mut rng), (20, 1.0));
    }

    #[test]
    fn a_recovery_phase_with_a_range_lasts_a_random_length_within_it() {
        let mut s = spec();
        s.recover = vec![(30, 1, 1), (31, 3, 6)];
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let free = Observation::new(0.0, vec![0.0]);
        let bump = Observation::new(0.0, vec![1.0]);
        let mut lengths = std::collections::BTreeSet::new();
        for _ in 0..50 {
            let mut state = AdaptiveState::default();
            state.set_ude(&[0.0, 0.0]);
            assert_eq!(state.choose(&s, 0, &bump, &mut rng).0, 30);
            let turned = (1..)
                .take_while(|&t| state.choose(&s, t, &free, &mut rng).0 == 31)
                .count();
            lengths.insert(turned);
        }
        assert_eq!(lengths.into_iter().collect::<Vec<_>>(), [3, 4, 5, 6]);
    }

    #[test]
    fn below_the_threshold_it_picks_at_random() {
        let s = spec();
        let mut state = AdaptiveState::default();
        let mut rng = ChaCha8Rng::seed_from_u64(2);
        let free = Observation::new(0.0, vec![0.0]);
        state.set_ude(&[0.1, 0.1]);
        let picks: Vec<usize> = (0..400)
            .map(|t| state.choose(&s, t, &free, &mut rng).0)
            .collect();
        let first = picks.iter().filter(|&&a| a == 10).count();
        assert!((100..300).contains(&first), "{first}");
    }
}

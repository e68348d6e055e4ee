//! `kind = "excursions"`: thesis §8.4.1's Algorithm 1. A random behaviour with persistence,
//! learned from, interrupted by on-policy test excursions and a recovery, not learned from:
//! after a learned tick a test starts with probability `probability`, follows one of the test
//! policies (constant actions, picked uniformly) for `ticks` ticks, then the recovery
//! ([`RecoverToCentre`]) moves the robot away from the walls. The tests are scored by
//! [`ExcursionScoring`] (see [`crate::scenario::excursions`] for the measurement).

use std::path::Path;

use rand::Rng;

use super::{Choice, Policy, PolicyContext, RandomWithPersistence};
use crate::horde::{Horde, HordeError};
use crate::scenario::config::Scenario;
use crate::scenario::engine::Transition;
use crate::scenario::error::RunError;
use crate::scenario::excursions::{ExcursionScoring, ExcursionSpec};
use crate::scenario::report::RunReport;
use crate::sim::RecoverToCentre;

/// What the policy is doing.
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

/// The excursions behaviour while it runs.
#[derive(Debug)]
pub struct ExcursionPolicy<'s> {
    scenario: &'s Scenario,
    spec: ExcursionSpec,
    random: RandomWithPersistence,
    recovery: Option<RecoverToCentre>,
    phase: Phase,
    scoring: ExcursionScoring,
}

impl<'s> ExcursionPolicy<'s> {
    pub fn new(scenario: &'s Scenario, spec: &ExcursionSpec) -> Self {
        let recovery = spec.recovery.as_ref().map(|params| {
            RecoverToCentre::new(
                &scenario.legend,
                &scenario.actions,
                params,
                scenario.control_period,
            )
            .expect("the recovery was built during validation")
        });
        Self {
            scenario,
            spec: spec.clone(),
            random: RandomWithPersistence::new(spec.actions.clone(), spec.persistence),
            recovery,
            phase: Phase::Behaviour { learned: false },
            scoring: ExcursionScoring::new(scenario, spec),
        }
    }

    /// A test or recovery action (μ = 1, not learned from).
    fn excursion(action: usize) -> Choice {
        Choice {
            action,
            mu: 1.0,
            learn: false,
        }
    }
}

impl Policy for ExcursionPolicy<'_> {
    fn choose(&mut self, cx: &mut PolicyContext<'_>) -> Result<Choice, HordeError> {
        if self.phase == Phase::Recovery {
            match self.recovery.as_mut().and_then(|r| r.act(cx.obs)) {
                Some(a) => {
                    self.scoring.recovery_ticks += 1;
                    return Ok(Self::excursion(a));
                }
                None => self.phase = Phase::Behaviour { learned: false },
            }
        }
        if self.phase == (Phase::Behaviour { learned: true })
            && cx.rng.random::<f64>() < self.spec.probability
        {
            let action = self.spec.policies[cx.rng.random_range(0..self.spec.policies.len())];
            self.scoring.start(cx.tick, action, cx.predictions);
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
            self.scoring.test_ticks += 1;
            return Ok(Self::excursion(action));
        }
        self.phase = Phase::Behaviour { learned: true };
        self.scoring.learned_ticks += 1;
        Ok(Choice::learned(self.random.next(cx.rng)))
    }

    fn observe(&mut self, transition: &Transition<'_>) {
        self.scoring
            .observe(transition.t, |k| transition.z_gamma(k));
    }

    fn skips_learning(&self) -> bool {
        true
    }

    fn finish(
        &mut self,
        horde: &Horde,
        out: &Path,
        report: &mut RunReport,
    ) -> Result<(), RunError> {
        report.excursions = Some(self.scoring.finish(self.scenario, horde, out)?);
        Ok(())
    }
}

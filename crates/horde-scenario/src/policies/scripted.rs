//! `kind = "scripted"`: phases of `(action, ticks)`, in order, then again from the first when
//! `repeat` (else the last action holds). μ = 1.

use super::{Choice, Policy, PolicyContext};
use horde_core::HordeError;

/// A script of phases.
#[derive(Clone, Debug, PartialEq)]
pub struct Scripted {
    phases: Vec<(usize, u64)>,
    repeat: bool,
}

impl Scripted {
    /// At least one phase.
    pub fn new(phases: &[(usize, u64)], repeat: bool) -> Self {
        assert!(!phases.is_empty(), "a script has at least one phase");
        Self {
            phases: phases.to_vec(),
            repeat,
        }
    }

    /// The action of tick `tick`.
    pub fn action(&self, tick: u64) -> usize {
        let total: u64 = self.phases.iter().map(|p| p.1).sum();
        let mut t = if self.repeat { tick % total } else { tick };
        for &(a, ticks) in &self.phases {
            if t < ticks {
                return a;
            }
            t -= ticks;
        }
        self.phases.last().expect("at least one phase").0
    }
}

impl Policy for Scripted {
    fn choose(&mut self, cx: &mut PolicyContext<'_>) -> Result<Choice, HordeError> {
        Ok(Choice::learned((self.action(cx.tick), 1.0)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scripted_phases_repeat_or_hold() {
        let s = Scripted::new(&[(2, 2), (0, 1)], true);
        let got: Vec<usize> = (0..6).map(|t| s.action(t)).collect();
        assert_eq!(got, [2, 2, 0, 2, 2, 0]);
        let s = Scripted::new(&[(2, 2), (0, 1)], false);
        let got: Vec<usize> = (0..6).map(|t| s.action(t)).collect();
        assert_eq!(got, [2, 2, 0, 0, 0, 0]);
    }
}

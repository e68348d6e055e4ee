//! `kind = "constant"`: always the same action (μ = 1; thesis §8.4.1's target policies).

use super::{Choice, Policy, PolicyContext};
use horde_core::HordeError;

/// Always action `.0`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Constant(pub usize);

impl Policy for Constant {
    fn choose(&mut self, _cx: &mut PolicyContext<'_>) -> Result<Choice, HordeError> {
        Ok(Choice::learned((self.0, 1.0)))
    }
}

//! Builds the Horde of a scenario's demons, with their RUPEE and UDE monitors.

use super::DemonSpec;
use horde_core::{Horde, HordeError, LearnerParams, StepSize};

/// Builds a Horde with `demons` over feature vectors with `active` active features (when that
/// is fixed); on error, the index of the demon at fault.
pub(super) fn build_horde(
    demons: &[DemonSpec],
    n_features: usize,
    n_actions: usize,
    active: Option<usize>,
) -> Result<Horde, (usize, HordeError)> {
    let mut horde = Horde::new(n_features, n_actions);
    for (k, d) in demons.iter().enumerate() {
        let id = horde
            .add(d.name.clone(), d.question.clone(), d.kind, &d.params)
            .map_err(|e| (k, e))?;
        if d.rupee_scalar {
            let beta_0 = (1.0 - d.params.lambda) * alpha_0(&d.params) / 20.0;
            horde
                .monitor_rupee_scalar(id, d.params.alpha.scaled(5.0), beta_0)
                .map_err(|e| (k, e))?;
        } else if d.rupee {
            let beta_0 = (1.0 - d.params.lambda) * alpha_0(&d.params) / 30.0;
            horde
                .monitor_rupee(id, d.params.alpha.scaled(5.0), beta_0)
                .map_err(|e| (k, e))?;
        }
        if d.ude {
            horde
                .monitor_ude(id, ude_beta_0(&d.params, active), 1e-3)
                .map_err(|e| (k, e))?;
        }
    }
    Ok(horde)
}

/// UDE's averaging constant, `β₀ = 10α` (thesis §9.1) with `α` the demon's step size: `α₀`
/// divided by the number of active features when the step size is normalised by it (and that
/// number is fixed), else `α₀`; at most 1.
fn ude_beta_0(p: &LearnerParams, active: Option<usize>) -> f64 {
    let alpha = match (p.alpha, active) {
        (StepSize::PerActiveFeature(a), Some(n)) if n > 0 => a / n as f64,
        (StepSize::Constant(a) | StepSize::PerActiveFeature(a), _) => a,
    };
    (10.0 * alpha).min(1.0)
}

fn alpha_0(p: &LearnerParams) -> f64 {
    match p.alpha {
        StepSize::Constant(a) | StepSize::PerActiveFeature(a) => a,
    }
}

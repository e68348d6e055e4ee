//! PNG plots of a run's learning curves (thesis Fig. 5.6): not drawn yet.

use std::path::Path;

use super::config::Scenario;
use super::error::RunError;
use super::report::{Evaluation, Series};

/// Writes the plots of a run into `out` (none yet).
pub fn write_plots(
    evaluation: &Evaluation,
    series: &[Series],
    scenario: &Scenario,
    out: &Path,
) -> Result<(), RunError> {
    let _ = (evaluation, series, scenario, out);
    Ok(())
}

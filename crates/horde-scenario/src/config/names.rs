//! The names every table resolves: the robot's actions and channels, and probabilities.

use toml::Spanned;

use super::super::error::Problem;
use super::DemonSpec;
use super::{Result2, Validator};
use horde_robot::{ActionSet, Legend};

impl Validator<'_> {
    pub(super) fn action(&self, name: &Spanned<String>, actions: &ActionSet) -> Result2<usize> {
        actions.index_of(name.get_ref()).ok_or_else(|| {
            self.err(
                name.span(),
                format!(
                    "unknown action `{}`: the robot's actions are {}",
                    name.get_ref(),
                    actions.names().join(", ")
                ),
            )
        })
    }

    pub(super) fn channel(&self, name: &Spanned<String>, legend: &Legend) -> Result2<usize> {
        legend.index_of(name.get_ref()).ok_or_else(|| {
            self.err(
                name.span(),
                format!(
                    "unknown channel `{}`: the robot's channels are {}",
                    name.get_ref(),
                    legend.names().collect::<Vec<_>>().join(", ")
                ),
            )
        })
    }

    pub(super) fn probability(
        &self,
        key: &str,
        v: &Spanned<f64>,
        strict_upper: bool,
    ) -> Result2<f64> {
        let x = *v.get_ref();
        let ok = if strict_upper {
            (0.0..1.0).contains(&x)
        } else {
            (0.0..=1.0).contains(&x)
        };
        if ok {
            Ok(x)
        } else {
            Err(self.err(
                v.span(),
                Problem::not_allowed(
                    key,
                    x,
                    format!(
                        "it is a probability in [0, 1{}",
                        if strict_upper { ")" } else { "]" }
                    ),
                ),
            ))
        }
    }

    /// The index of the demon called `name`.
    pub(super) fn demon_named(
        &self,
        name: &Spanned<String>,
        demons: &[DemonSpec],
    ) -> Result2<usize> {
        demons
            .iter()
            .position(|d| &d.name == name.get_ref())
            .ok_or_else(|| {
                self.err(
                    name.span(),
                    format!("`{}` names no demon of this scenario", name.get_ref()),
                )
            })
    }

    /// A count of at least 1.
    pub(super) fn at_least_one(&self, key: &str, v: &Spanned<i64>) -> Result2<u64> {
        match u64::try_from(*v.get_ref()) {
            Ok(n) if n >= 1 => Ok(n),
            _ => Err(self.err(
                v.span(),
                Problem::not_allowed(key, v.get_ref(), "it must be ≥ 1"),
            )),
        }
    }
}

//! `[[demons]]`: each demon's question (cumulant, termination, target policy) and learner.

use std::ops::Range;

use rand::seq::index::sample;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;
use serde::Deserialize;
use toml::Spanned;

use super::super::error::Problem;
use super::learner::{LearnerLayer, ResolvedLearner, with_learner_keys};
use super::{Result2, Validator};
use horde_core::{
    Cumulant, DemonId, Expression, GibbsPolicy, HordeError, LearnerKind, LearnerParams, Question,
    SparseVec, TargetPolicy, Termination,
};
use horde_robot::ActionSet;

/// One demon, resolved.
#[derive(Clone, Debug)]
pub struct DemonSpec {
    pub name: String,
    pub question: Question,
    pub kind: LearnerKind,
    pub params: LearnerParams,
    /// Monitored by RUPEE_vec with the thesis's robot settings (α_ĥ = 5α, β₀ = (1−λ)α₀/30).
    pub rupee: bool,
    /// Monitored by RUPEE_scalar instead (α_ĥ = 5α, β₀ = (1−λ)α₀/20).
    pub rupee_scalar: bool,
    /// Monitored by UDE with the thesis's settings (β₀ = 10α, ε = 10⁻³; α the step size per
    /// feature, α₀/‖x‖₁ for a normalised step size).
    pub ude: bool,
}

/// What a demon's names resolve against.
pub(super) struct DemonContext<'a> {
    pub names: &'a [&'a str],
    pub actions: &'a ActionSet,
    pub n_features: usize,
    pub seed: u64,
    /// Whether the behaviour's probabilities are known (a replayed log may lack them).
    pub has_mu: bool,
}

impl Validator<'_> {
    pub(super) fn gamma(&self, key: &str, v: &Spanned<f64>) -> Result2<f64> {
        let g = *v.get_ref();
        if (0.0..=1.0).contains(&g) {
            Ok(g)
        } else {
            Err(self.err(
                v.span(),
                Problem::not_allowed(key, g, "γ must lie in [0, 1]"),
            ))
        }
    }

    pub(super) fn expression(&self, text: &Spanned<String>, names: &[&str]) -> Result2<Expression> {
        Expression::over_channels(text.get_ref(), names).map_err(|e| match e {
            HordeError::InvalidExpression {
                column, message, ..
            } => {
                // The span starts at the opening quote.
                let at = text.span().start + 1 + column.saturating_sub(1);
                self.err(at..at, format!("invalid expression: {message}"))
            }
            other => self.err(text.span(), format!("invalid expression: {other}")),
        })
    }

    pub(super) fn cumulant(
        &self,
        raw: &Spanned<RawCumulant>,
        ctx: &DemonContext<'_>,
        earlier: &[DemonSpec],
    ) -> Result2<Cumulant> {
        Ok(match raw.get_ref() {
            RawCumulant::Channel(name) => Cumulant::Channel(
                ctx.names
                    .iter()
                    .position(|n| n == name.get_ref())
                    .ok_or_else(|| {
                        self.err(
                            name.span(),
                            format!(
                                "unknown channel `{}`: the robot's channels are {}",
                                name.get_ref(),
                                ctx.names.join(", ")
                            ),
                        )
                    })?,
            ),
            RawCumulant::Feature(i) => {
                let v = *i.get_ref();
                match usize::try_from(v).ok().filter(|&k| k < ctx.n_features) {
                    Some(k) => Cumulant::Feature(k),
                    None => {
                        return Err(self.err(
                            i.span(),
                            format!(
                                "feature {v} does not exist: features are numbered 0 to {}",
                                ctx.n_features - 1
                            ),
                        ));
                    }
                }
            }
            RawCumulant::Constant(c) => {
                if !c.get_ref().is_finite() {
                    return Err(self.err(c.span(), "a constant cumulant must be finite"));
                }
                Cumulant::Constant(*c.get_ref())
            }
            RawCumulant::Expression(e) => Cumulant::Expression(self.expression(e, ctx.names)?),
            RawCumulant::Outcome(inner) => {
                Cumulant::Outcome(Box::new(self.cumulant(inner, ctx, earlier)?))
            }
            RawCumulant::Prediction(name) => {
                let id = earlier
                    .iter()
                    .position(|d| &d.name == name.get_ref())
                    .ok_or_else(|| {
                        self.err(
                            name.span(),
                            format!(
                                "no demon `{}` is declared before this one: a prediction cumulant \
                                 reads an earlier demon",
                                name.get_ref()
                            ),
                        )
                    })?;
                Cumulant::Prediction(DemonId(id))
            }
        })
    }

    pub(super) fn termination(
        &self,
        raw: &Spanned<RawTermination>,
        names: &[&str],
    ) -> Result2<Termination> {
        Ok(match raw.get_ref() {
            RawTermination::Constant(g) => Termination::Constant(self.gamma("constant", g)?),
            RawTermination::Event {
                when,
                during,
                otherwise,
            } => Termination::Event {
                when: self.expression(when, names)?,
                during: during
                    .as_ref()
                    .map_or(Ok(0.0), |d| self.gamma("during", d))?,
                otherwise: self.gamma("otherwise", otherwise)?,
            },
            RawTermination::Soft {
                when,
                during,
                otherwise,
            } => Termination::Event {
                when: self.expression(when, names)?,
                during: self.gamma("during", during)?,
                otherwise: self.gamma("otherwise", otherwise)?,
            },
            RawTermination::Function(e) => Termination::Function(self.expression(e, names)?),
        })
    }

    pub(super) fn demon(
        &self,
        raw: &Spanned<RawDemon>,
        defaults: &LearnerLayer<'_>,
        ctx: &DemonContext<'_>,
        earlier: &[DemonSpec],
    ) -> Result2<DemonSpec> {
        let d = raw.get_ref();
        let name = d.name.get_ref();
        if name.is_empty() || name.contains(|c: char| c.is_whitespace() || c == ',' || c == '"') {
            return Err(self.err(
                d.name.span(),
                format!(
                    "demon name `{name}` is not allowed: a name is non-empty, with no whitespace, \
                     commas or quotes (it becomes the log column `pred:{name}`)"
                ),
            ));
        }
        if earlier.iter().any(|e| &e.name == name) {
            return Err(self.err(
                d.name.span(),
                format!("a demon called `{name}` is already declared: names are unique"),
            ));
        }
        let ResolvedLearner {
            kind,
            params,
            rupee,
            ude,
            rupee_scalar,
            kind_span,
        } = self.learner(&d.learner_layer(), defaults)?;
        let cumulant = self.cumulant(&d.cumulant, ctx, earlier)?;
        let termination = match (&d.gamma, &d.termination) {
            (Some(g), None) => Termination::Constant(self.gamma("gamma", g)?),
            (None, Some(t)) => self.termination(t, ctx.names)?,
            (Some(g), Some(_)) => {
                return Err(self.err(
                    g.span(),
                    "give either `gamma` (a constant) or `termination`, not both",
                ));
            }
            (None, None) => {
                return Err(self.err(
                    d.name.span(),
                    format!("demon `{name}` needs `gamma = γ` or a `termination`"),
                ));
            }
        };
        let own_id = DemonId(earlier.len());
        let policy = match &d.policy {
            None if kind == LearnerKind::GreedyGq => TargetPolicy::Greedy(own_id),
            None => TargetPolicy::Behaviour,
            Some(p) => self.policy(p, ctx, earlier, own_id, kind)?,
        };
        self.check_policy_fits(
            &policy,
            kind,
            kind_span.unwrap_or(d.name.span()),
            d.policy.as_ref().map(Spanned::span),
            ctx,
        )?;
        Ok(DemonSpec {
            name: name.clone(),
            question: Question {
                cumulant,
                termination,
                policy,
            },
            kind,
            params,
            rupee,
            ude,
            rupee_scalar,
        })
    }

    pub(super) fn check_policy_fits(
        &self,
        policy: &TargetPolicy,
        kind: LearnerKind,
        kind_span: Range<usize>,
        policy_span: Option<Range<usize>>,
        ctx: &DemonContext<'_>,
    ) -> Result2<()> {
        let on_policy_only = matches!(kind, LearnerKind::Td | LearnerKind::TrueOnlineTd);
        if on_policy_only && !policy.is_behaviour() {
            return Err(self.err(
                kind_span,
                format!(
                    "learner `{kind}` is on-policy only: with a target policy other than the \
                     behaviour use `gtd`, `htd`, `gq` or `off_policy_td`"
                ),
            ));
        }
        if !policy.is_behaviour() && !ctx.has_mu {
            return Err(self.err(
                policy_span.unwrap_or(kind_span),
                "an off-policy demon needs the behaviour's probabilities, and the replayed log has \
                 no `mu` column: only `policy = \"behaviour\"` demons can learn from it",
            ));
        }
        Ok(())
    }

    pub(super) fn policy(
        &self,
        raw: &Spanned<RawPolicy>,
        ctx: &DemonContext<'_>,
        earlier: &[DemonSpec],
        own_id: DemonId,
        kind: LearnerKind,
    ) -> Result2<TargetPolicy> {
        Ok(match raw.get_ref() {
            RawPolicy::Behaviour => TargetPolicy::Behaviour,
            RawPolicy::Constant(a) => TargetPolicy::Constant(self.action(a, ctx.actions)?),
            RawPolicy::Gibbs { seed, parameters } => {
                let n = ctx.n_features * ctx.actions.len().max(1);
                let k = usize::try_from(*parameters.get_ref())
                    .ok()
                    .filter(|&k| k >= 1 && k <= n)
                    .ok_or_else(|| {
                        self.err(
                            parameters.span(),
                            Problem::not_allowed(
                                "parameters",
                                parameters.get_ref(),
                                format!(
                                    "a Gibbs policy has 1 to {n} \
                                 parameters (features × actions)"
                                ),
                            ),
                        )
                    })?;
                let seed = seed.map_or(ctx.seed.wrapping_add(own_id.0 as u64), |s| s as u64);
                TargetPolicy::Gibbs(random_gibbs(n, k, seed))
            }
            RawPolicy::Greedy(name) => {
                if kind == LearnerKind::GreedyGq && name.get_ref().is_empty() {
                    TargetPolicy::Greedy(own_id)
                } else {
                    let id = earlier
                        .iter()
                        .position(|d| &d.name == name.get_ref())
                        .filter(|&i| earlier[i].kind == LearnerKind::GreedyGq)
                        .ok_or_else(|| {
                            self.err(
                                name.span(),
                                format!(
                                    "no control demon (`learner = \"greedy_gq\"`) `{}` is declared \
                                     before this one",
                                    name.get_ref()
                                ),
                            )
                        })?;
                    TargetPolicy::Greedy(DemonId(id))
                }
            }
        })
    }

    /// The index of control demon `name` (one learned by Greedy-GQ(λ)).
    pub(super) fn control_demon(
        &self,
        name: &Spanned<String>,
        demons: &[DemonSpec],
    ) -> Result2<usize> {
        let controls: Vec<&str> = demons
            .iter()
            .filter(|d| d.kind == LearnerKind::GreedyGq)
            .map(|d| d.name.as_str())
            .collect();
        let allowed = if controls.is_empty() {
            "this scenario declares none (a control demon has `learner = \"greedy_gq\"`)".to_owned()
        } else {
            format!("its control demons are `{}`", controls.join("`, `"))
        };
        match demons.iter().position(|d| &d.name == name.get_ref()) {
            Some(k) if demons[k].kind == LearnerKind::GreedyGq => Ok(k),
            Some(_) => Err(self.err(
                name.span(),
                format!(
                    "demon `{}` is not a control demon (learned by Greedy-GQ(λ)): {allowed}",
                    name.get_ref()
                ),
            )),
            None => Err(self.err(
                name.span(),
                format!("no demon `{}` is declared: {allowed}", name.get_ref()),
            )),
        }
    }
}

/// A random Gibbs policy with `k` N(0, 1) parameters over `n` state-action features.
pub(super) fn random_gibbs(n: usize, k: usize, seed: u64) -> GibbsPolicy {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut idx = sample(&mut rng, n, k).into_vec();
    idx.sort_unstable();
    let pairs: Vec<(usize, f64)> = idx
        .into_iter()
        .map(|i| (i, rng.sample::<f64, _>(StandardNormal)))
        .collect();
    GibbsPolicy {
        theta: SparseVec::from_pairs(n, pairs).expect("distinct indices below n"),
    }
}

with_learner_keys! {
    /// One `[[demons]]` entry.
    #[derive(Debug, Deserialize)]
    #[serde(deny_unknown_fields)]
    pub(super) struct RawDemon {
        pub name: Spanned<String>,
        pub cumulant: Spanned<RawCumulant>,
        /// Shorthand for `termination = { constant = γ }`.
        pub gamma: Option<Spanned<f64>>,
        pub termination: Option<Spanned<RawTermination>>,
        pub policy: Option<Spanned<RawPolicy>>,
    }
}

#[derive(Debug, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub(super) enum RawCumulant {
    Channel(Spanned<String>),
    Feature(Spanned<i64>),
    Constant(Spanned<f64>),
    Expression(Spanned<String>),
    Outcome(Box<Spanned<RawCumulant>>),
    Prediction(Spanned<String>),
}

#[derive(Debug, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub(super) enum RawTermination {
    Constant(Spanned<f64>),
    /// γ = `during` (default 0) while `when` holds, else `otherwise`.
    Event {
        when: Spanned<String>,
        #[serde(default)]
        during: Option<Spanned<f64>>,
        otherwise: Spanned<f64>,
    },
    /// An event termination whose `during` is above 0 (thesis §6.1: 0.3 while turning).
    Soft {
        when: Spanned<String>,
        during: Spanned<f64>,
        otherwise: Spanned<f64>,
    },
    Function(Spanned<String>),
}

#[derive(Debug, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub(super) enum RawPolicy {
    Behaviour,
    Constant(Spanned<String>),
    Gibbs {
        seed: Option<i64>,
        parameters: Spanned<i64>,
    },
    Greedy(Spanned<String>),
}

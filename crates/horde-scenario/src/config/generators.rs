//! `[[generate]]`: rules that make many demons at once (every sensor × γ, random features, every
//! constant-action policy, random Gibbs policies: thesis §5.2, §8.4.3).

use rand::seq::index::sample;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Deserialize;
use toml::Spanned;

use super::super::error::Problem;
use super::DemonSpec;
use super::demons::{DemonContext, random_gibbs};
use super::kinds::{Kind, Kinds};
use super::learner::{LearnerLayer, ResolvedLearner, with_learner_keys};
use super::{Result2, Validator};
use horde_core::{Cumulant, LearnerKind, Question, TargetPolicy, Termination};
use horde_robot::Legend;

/// The kinds of `[[generate]]` and the keys each takes besides `gammas` and the learner keys.
pub(super) const GENERATOR_KINDS: Kinds = Kinds {
    table: "generator",
    what: "generator",
    tag: "kind",
    kinds: &[
        Kind {
            name: "every_sensor",
            about: "each channel × γ",
            keys: &["channels"],
        },
        Kind {
            name: "random_features",
            about: "N random features × γ",
            keys: &["count", "seed", "include_bias"],
        },
        Kind {
            name: "every_policy",
            about: "each constant-action policy × channel × γ",
            keys: &["channels", "policies"],
        },
        Kind {
            name: "gibbs_policies",
            about: "N unique random combinations of a random Gibbs policy, a channel and a γ",
            keys: &["channels", "count", "seed", "policy_count", "parameters"],
        },
    ],
};

/// A generated demon's name and question, before its learner joins it.
type GeneratedQuestion = (String, Cumulant, f64, TargetPolicy);

impl Validator<'_> {
    /// The demons of the `index`-th `[[generate]]` rule.
    pub(super) fn generate(
        &self,
        raw: &Spanned<RawGenerator>,
        index: usize,
        defaults: &LearnerLayer<'_>,
        ctx: &DemonContext<'_>,
        legend: &Legend,
    ) -> Result2<Vec<DemonSpec>> {
        let g = raw.get_ref();
        let kind = GENERATOR_KINDS
            .get(g.kind.get_ref())
            .map_err(|p| self.err(g.kind.span(), p))?;
        self.check_kind_keys(&GENERATOR_KINDS, kind, ("generate", Some(index)))?;
        let gammas = g
            .gammas
            .get_ref()
            .iter()
            .map(|v| self.gamma("gammas", v))
            .collect::<Result2<Vec<f64>>>()?;
        if gammas.is_empty() {
            return Err(self.err(g.gammas.span(), "`gammas` needs at least one γ"));
        }
        let learner = self.generator_learner(g, kind.name, defaults)?;
        let channels: Vec<usize> = match &g.channels {
            Some(list) => list
                .iter()
                .map(|c| self.channel(c, legend))
                .collect::<Result2<_>>()?,
            None => (0..legend.len()).collect(),
        };
        let off_policy = |ctx: &DemonContext<'_>| {
            self.check_policy_fits(
                &TargetPolicy::Constant(0),
                learner.kind,
                learner.kind_span.clone().unwrap_or(g.kind.span()),
                Some(g.kind.span()),
                ctx,
            )
        };
        let questions = match kind.name {
            "every_sensor" => every_sensor(&channels, &gammas, ctx),
            "random_features" => self.random_features(g, &gammas, ctx)?,
            "every_policy" => {
                let policies: Vec<usize> = match &g.policies {
                    Some(list) => list
                        .iter()
                        .map(|a| self.action(a, ctx.actions))
                        .collect::<Result2<_>>()?,
                    None => (0..ctx.actions.len()).collect(),
                };
                off_policy(ctx)?;
                every_policy(&policies, &channels, &gammas, ctx)
            }
            "gibbs_policies" => {
                off_policy(ctx)?;
                self.gibbs_demons(raw, &channels, &gammas, ctx)?
            }
            _ => unreachable!("the kinds are those of GENERATOR_KINDS"),
        };
        Ok(questions
            .into_iter()
            .map(|(name, cumulant, gamma, policy)| DemonSpec {
                name,
                question: Question {
                    cumulant,
                    termination: Termination::Constant(gamma),
                    policy,
                },
                kind: learner.kind,
                params: learner.params,
                rupee: learner.rupee,
                ude: learner.ude,
                rupee_scalar: learner.rupee_scalar,
            })
            .collect())
    }

    /// The generator's learner: off-policy questions need an off-policy learner, GTD(λ) unless
    /// one is named in the generator itself.
    fn generator_learner(
        &self,
        g: &RawGenerator,
        kind: &str,
        defaults: &LearnerLayer<'_>,
    ) -> Result2<ResolvedLearner> {
        let mut learner = self.learner(&g.learner_layer(), defaults)?;
        if matches!(kind, "every_policy" | "gibbs_policies")
            && g.learner.is_none()
            && matches!(learner.kind, LearnerKind::Td | LearnerKind::TrueOnlineTd)
        {
            learner.kind = LearnerKind::Gtd;
        }
        Ok(learner)
    }

    /// `random_features`: `count` distinct features drawn with the generator's seed, × γ.
    fn random_features(
        &self,
        g: &RawGenerator,
        gammas: &[f64],
        ctx: &DemonContext<'_>,
    ) -> Result2<Vec<GeneratedQuestion>> {
        let count = g
            .count
            .as_ref()
            .ok_or_else(|| self.err(g.kind.span(), "generator `random_features` needs `count`"))?;
        let pool = if g.include_bias.unwrap_or(false) {
            ctx.n_features
        } else {
            // The bias, when there is one, is the last feature.
            ctx.n_features.saturating_sub(1).max(1)
        };
        let k = usize::try_from(*count.get_ref())
            .ok()
            .filter(|&k| k >= 1 && k <= pool)
            .ok_or_else(|| {
                self.err(
                    count.span(),
                    Problem::NotAllowed {
                        key: "count".to_owned(),
                        value: count.get_ref().to_string(),
                        allowed: format!("draw 1 to {pool} distinct features"),
                    },
                )
            })?;
        let seed = g.seed.map_or(ctx.seed, |s| s as u64);
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut picked = sample(&mut rng, pool, k).into_vec();
        picked.sort_unstable();
        Ok(picked
            .iter()
            .flat_map(|&f| {
                gammas.iter().map(move |&gamma| {
                    (
                        format!("x{f}@{gamma:?}"),
                        Cumulant::Feature(f),
                        gamma,
                        TargetPolicy::Behaviour,
                    )
                })
            })
            .collect())
    }

    /// The demons of a `gibbs_policies` generator (thesis §8.4.3): `policy_count` random Gibbs
    /// policies of `parameters` N(0, 1) parameters each, and `count` distinct combinations of
    /// one of them, a channel and a γ, drawn at random with the generator's seed. Each is named
    /// `gibbsP:CHANNEL@γ`, P the policy's index.
    pub(super) fn gibbs_demons(
        &self,
        raw: &Spanned<RawGenerator>,
        channels: &[usize],
        gammas: &[f64],
        ctx: &DemonContext<'_>,
    ) -> Result2<Vec<GeneratedQuestion>> {
        let g = raw.get_ref();
        let needs = |key: &str| {
            self.err(
                g.kind.span(),
                format!("generator `gibbs_policies` needs `{key}`"),
            )
        };
        let within = |key: &str, v: &Spanned<i64>, max: usize, what: &str| -> Result2<usize> {
            usize::try_from(*v.get_ref())
                .ok()
                .filter(|&k| k >= 1 && k <= max)
                .ok_or_else(|| {
                    self.err(
                        v.span(),
                        Problem::not_allowed(
                            key,
                            v.get_ref(),
                            format!("it must lie in 1..={max} ({what})"),
                        ),
                    )
                })
        };
        let n = ctx.n_features * ctx.actions.len().max(1);
        let policy_count = within(
            "policy_count",
            g.policy_count
                .as_ref()
                .ok_or_else(|| needs("policy_count"))?,
            100_000,
            "random policies",
        )?;
        let parameters = within(
            "parameters",
            g.parameters.as_ref().ok_or_else(|| needs("parameters"))?,
            n,
            "features × actions",
        )?;
        let combinations = policy_count * channels.len() * gammas.len();
        let count = within(
            "count",
            g.count.as_ref().ok_or_else(|| needs("count"))?,
            combinations,
            "the distinct combinations of policy, channel and γ",
        )?;
        let seed = g.seed.map_or(ctx.seed, |s| s as u64);
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let policies: Vec<TargetPolicy> = (0..policy_count)
            .map(|_| TargetPolicy::Gibbs(random_gibbs(n, parameters, rng.random::<u64>())))
            .collect();
        // Distinct combinations, in the order drawn (the thesis's "unique demons").
        let picked = sample(&mut rng, combinations, count).into_vec();
        Ok(picked
            .into_iter()
            .map(|i| {
                let p = i / (channels.len() * gammas.len());
                let c = channels[(i / gammas.len()) % channels.len()];
                let gamma = gammas[i % gammas.len()];
                (
                    format!("gibbs{p}:{}@{gamma:?}", ctx.names[c]),
                    Cumulant::Channel(c),
                    gamma,
                    policies[p].clone(),
                )
            })
            .collect())
    }
}

/// `every_sensor`: each channel × γ, on-policy.
fn every_sensor(
    channels: &[usize],
    gammas: &[f64],
    ctx: &DemonContext<'_>,
) -> Vec<GeneratedQuestion> {
    channels
        .iter()
        .flat_map(|&c| {
            gammas.iter().map(move |&gamma| {
                (
                    format!("{}@{gamma:?}", ctx.names[c]),
                    Cumulant::Channel(c),
                    gamma,
                    TargetPolicy::Behaviour,
                )
            })
        })
        .collect()
}

/// `every_policy`: each constant-action target policy × channel × γ.
fn every_policy(
    policies: &[usize],
    channels: &[usize],
    gammas: &[f64],
    ctx: &DemonContext<'_>,
) -> Vec<GeneratedQuestion> {
    let mut out = Vec::new();
    for &a in policies {
        for &c in channels {
            for &gamma in gammas {
                out.push((
                    format!(
                        "{}:{}@{gamma:?}",
                        ctx.actions.name(a).unwrap_or("?"),
                        ctx.names[c]
                    ),
                    Cumulant::Channel(c),
                    gamma,
                    TargetPolicy::Constant(a),
                ));
            }
        }
    }
    out
}

with_learner_keys! {
    /// One `[[generate]]` entry.
    #[derive(Debug, Deserialize)]
    #[serde(deny_unknown_fields)]
    pub(super) struct RawGenerator {
        /// `every_sensor`, `random_features` or `every_policy`.
        pub kind: Spanned<String>,
        pub gammas: Spanned<Vec<Spanned<f64>>>,
        /// `every_sensor`, `every_policy`: the channels (default: every channel).
        pub channels: Option<Vec<Spanned<String>>>,
        /// `random_features`: how many features.
        pub count: Option<Spanned<i64>>,
        /// `random_features`: the seed of the draw (default: the scenario's).
        pub seed: Option<i64>,
        /// `random_features`: whether the bias feature may be drawn (default false).
        pub include_bias: Option<bool>,
        /// `every_policy`: the constant-action target policies (default: every action).
        pub policies: Option<Vec<Spanned<String>>>,
        /// `gibbs_policies`: how many random Gibbs target policies to draw.
        pub policy_count: Option<Spanned<i64>>,
        /// `gibbs_policies`: the N(0, 1) parameters of each policy (thesis §8.4.3: 50).
        pub parameters: Option<Spanned<i64>>,
    }
}

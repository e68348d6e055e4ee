//! The learner keys (`learner`, `alpha`, `lambda`, ...) of `[defaults]`, a demon or a generator:
//! each falls back to the next level, demon → `[defaults]` → built-in.

use std::ops::Range;

use serde::Deserialize;
use toml::Spanned;

use super::super::error::Problem;
use super::{Result2, Validator};
use horde_core::{LearnerKind, LearnerParams, StepSize};

/// The learner keys of one level (a demon, a generator, `[defaults]`).
#[derive(Clone, Copy, Default)]
pub(super) struct LearnerLayer<'r> {
    pub learner: Option<&'r Spanned<LearnerKind>>,
    pub alpha: Option<&'r Spanned<f64>>,
    pub alpha_h: Option<&'r Spanned<f64>>,
    pub lambda: Option<&'r Spanned<f64>>,
    pub normalise: Option<bool>,
    pub lstd_epsilon: Option<&'r Spanned<f64>>,
    pub rupee: Option<bool>,
    pub ude: Option<bool>,
    pub trace_max: Option<&'r Spanned<f64>>,
    pub rupee_scalar: Option<bool>,
}

/// Declares a raw table whose own keys are followed by the learner keys, written here once for
/// `[defaults]`, `[[demons]]` and `[[generate]]`, with `learner_layer()` to read them. The
/// keys are fields of the table itself (not a `flatten`ed struct, which would lose the spans).
macro_rules! with_learner_keys {
    (
        $(#[$meta:meta])*
        $vis:vis struct $name:ident {
            $($(#[$field_meta:meta])* $field_vis:vis $field:ident: $ty:ty,)*
        }
    ) => {
        $(#[$meta])*
        $vis struct $name {
            $($(#[$field_meta])* $field_vis $field: $ty,)*
            pub learner: Option<Spanned<LearnerKind>>,
            pub alpha: Option<Spanned<f64>>,
            pub alpha_h: Option<Spanned<f64>>,
            pub lambda: Option<Spanned<f64>>,
            /// Divide α and α_h by the number of active features ‖x‖₁ (default true, as the
            /// thesis).
            pub normalise: Option<bool>,
            pub lstd_epsilon: Option<Spanned<f64>>,
            pub rupee: Option<bool>,
            pub ude: Option<bool>,
            /// GQ(λ), Greedy-GQ(λ): clip each trace component to `[−m, m]` (bounded traces).
            pub trace_max: Option<Spanned<f64>>,
            /// Monitor with RUPEE_scalar instead of RUPEE_vec.
            pub rupee_scalar: Option<bool>,
        }

        impl $name {
            /// The learner keys of this level.
            pub(super) fn learner_layer(&self) -> LearnerLayer<'_> {
                LearnerLayer {
                    learner: self.learner.as_ref(),
                    alpha: self.alpha.as_ref(),
                    alpha_h: self.alpha_h.as_ref(),
                    lambda: self.lambda.as_ref(),
                    normalise: self.normalise,
                    lstd_epsilon: self.lstd_epsilon.as_ref(),
                    rupee: self.rupee,
                    ude: self.ude,
                    trace_max: self.trace_max.as_ref(),
                    rupee_scalar: self.rupee_scalar,
                }
            }
        }
    };
}
pub(super) use with_learner_keys;

/// A demon's learner with every key resolved; `kind_span` is where the kind was named.
pub(super) struct ResolvedLearner {
    pub kind: LearnerKind,
    pub params: LearnerParams,
    pub rupee: bool,
    pub ude: bool,
    pub rupee_scalar: bool,
    pub kind_span: Option<Range<usize>>,
}

/// The built-in learner: TD(λ), α₀ = 0.1 per active feature, λ = 0.9 (the nexting settings).
const DEFAULT_ALPHA: f64 = 0.1;
const DEFAULT_LAMBDA: f64 = 0.9;

impl Validator<'_> {
    pub(super) fn learner(
        &self,
        item: &LearnerLayer<'_>,
        defaults: &LearnerLayer<'_>,
    ) -> Result2<ResolvedLearner> {
        let kind_span = item.learner.or(defaults.learner).map(Spanned::span);
        let kind = item
            .learner
            .or(defaults.learner)
            .map_or(LearnerKind::Td, |k| *k.get_ref());
        let normalise = item.normalise.or(defaults.normalise).unwrap_or(true);
        let step = |v: f64| {
            if normalise {
                StepSize::PerActiveFeature(v)
            } else {
                StepSize::Constant(v)
            }
        };
        let alpha = match item.alpha.or(defaults.alpha) {
            Some(a) => {
                let v = *a.get_ref();
                if !(v.is_finite() && v > 0.0) {
                    return Err(self.err(
                        a.span(),
                        Problem::not_allowed("alpha", v, "a step size must be finite and > 0"),
                    ));
                }
                v
            }
            None => DEFAULT_ALPHA,
        };
        let alpha_h = match item.alpha_h.or(defaults.alpha_h) {
            Some(a) => {
                let v = *a.get_ref();
                if !(v.is_finite() && v >= 0.0) {
                    return Err(self.err(
                        a.span(),
                        Problem::not_allowed(
                            "alpha_h",
                            v,
                            "a secondary step size must be finite \
                             and ≥ 0",
                        ),
                    ));
                }
                v
            }
            None => 0.0,
        };
        let lambda = match item.lambda.or(defaults.lambda) {
            Some(l) => {
                let v = *l.get_ref();
                if !(0.0..=1.0).contains(&v) {
                    return Err(self.err(
                        l.span(),
                        Problem::not_allowed("lambda", v, "λ must lie in [0, 1]"),
                    ));
                }
                v
            }
            None => DEFAULT_LAMBDA,
        };
        let mut params = LearnerParams::new(step(alpha), lambda).with_alpha_h(step(alpha_h));
        if let Some(e) = item.lstd_epsilon.or(defaults.lstd_epsilon) {
            let v = *e.get_ref();
            if !(v.is_finite() && v > 0.0) {
                return Err(self.err(
                    e.span(),
                    Problem::not_allowed("lstd_epsilon", v, "it must be finite and > 0"),
                ));
            }
            params.lstd_epsilon = v;
        }
        if let Some(m) = item.trace_max.or(defaults.trace_max) {
            let v = *m.get_ref();
            if !matches!(kind, LearnerKind::Gq | LearnerKind::GreedyGq) {
                return Err(self.err(
                    m.span(),
                    "`trace_max` applies to `gq` and `greedy_gq` (bounded traces)",
                ));
            }
            if !(v.is_finite() && v > 0.0) {
                return Err(self.err(
                    m.span(),
                    Problem::not_allowed("trace_max", v, "it must be finite and > 0"),
                ));
            }
            params.trace_max = Some(v);
        }
        Ok(ResolvedLearner {
            kind,
            params,
            rupee: item.rupee.or(defaults.rupee).unwrap_or(false),
            ude: item.ude.or(defaults.ude).unwrap_or(false),
            rupee_scalar: item.rupee_scalar.or(defaults.rupee_scalar).unwrap_or(false),
            kind_span,
        })
    }
}

with_learner_keys! {
    /// Learner settings: in `[defaults]`, in a demon, in a generator. Each key falls back to the
    /// next level: demon → `[defaults]` → built-in (TD(λ), α₀ = 0.1 per active feature, λ = 0.9).
    #[derive(Debug, Default, Deserialize)]
    #[serde(deny_unknown_fields)]
    pub(super) struct RawLearner {}
}

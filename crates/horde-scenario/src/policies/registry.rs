//! The registry of behaviour kinds: `behaviours!` turns one line per kind
//! into the variant of [`BehaviourSpec`](super::BehaviourSpec), the
//! table of kind names and keys that `[behaviour]` is checked against, and the dispatch of
//! validation and start to the kind's [`Behaviour`](super::Behaviour) implementation.

/// `Variant(module::Spec),` for each kind: `module.rs` in this folder (declared with `mod`,
/// so that rustfmt and rustdoc see it) holds `Spec`, which implements
/// [`Behaviour`](super::Behaviour).
macro_rules! behaviours {
    ($($(#[$doc:meta])* $variant:ident($module:ident::$spec:ident),)+) => {
        /// A validated `[behaviour]`: which policy μ drives the robot, with its parameters
        /// resolved (channel, action and demon names to indices). [`BehaviourSpec::start`]
        /// turns it into the running [`Policy`].
        #[derive(Clone, Debug, PartialEq)]
        pub enum BehaviourSpec {
            $($(#[$doc])* $variant($module::$spec),)+
        }

        /// The kinds of `[behaviour]` and the keys of each, in the order registered.
        pub(crate) const BEHAVIOUR_KINDS: $crate::config::Kinds = $crate::config::Kinds {
            table: "behaviour",
            what: "behaviour kind",
            tag: "kind",
            kinds: &[$($crate::config::Kind {
                name: <$module::$spec as Behaviour>::KIND,
                about: "",
                keys: <$module::$spec as Behaviour>::KEYS,
            },)+],
        };

        impl BehaviourSpec {
            /// Validates `[behaviour]` as the kind `cx` names.
            pub(crate) fn validate(
                cx: &BehaviourContext<'_>,
            ) -> Result<Self, $crate::error::ScenarioError> {
                $(if cx.kind == <$module::$spec as Behaviour>::KIND {
                    return cx.read::<$module::$spec>().map(Self::$variant);
                })+
                unreachable!("`{}` is one of BEHAVIOUR_KINDS", cx.kind)
            }

            /// `kind = "…"`.
            pub fn kind(&self) -> &'static str {
                match self {
                    $(Self::$variant(_) => <$module::$spec as Behaviour>::KIND,)+
                }
            }

            /// The policy that drives the robot from the first tick of a run of `scenario`.
            pub fn start<'s>(&'s self, scenario: &'s Scenario) -> Box<dyn Policy + 's> {
                match self {
                    $(Self::$variant(spec) => spec.start(scenario),)+
                }
            }
        }
    };
}

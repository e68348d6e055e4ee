use thiserror::Error;

/// Everything that can go wrong in the learning core. Messages carry the offending value.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum HordeError {
    #[error("invalid step size α = {0}: it must be finite and > 0")]
    InvalidStepSize(f64),
    #[error("invalid secondary step size α_h = {0}: it must be finite and ≥ 0")]
    InvalidSecondaryStepSize(f64),
    #[error("invalid trace decay λ = {0}: it must lie in [0, 1]")]
    InvalidLambda(f64),
    #[error("invalid termination γ = {0}: it must lie in [0, 1]")]
    InvalidGamma(f64),
    #[error("invalid {name} = {value}: {allowed}")]
    InvalidParameter {
        name: &'static str,
        value: f64,
        allowed: &'static str,
    },
    #[error("feature index {index} is out of range for a vector of length {n}")]
    IndexOutOfRange { index: usize, n: usize },
    #[error("feature index {0} appears twice in a sparse vector")]
    DuplicateIndex(usize),
    #[error("unknown channel `{name}` (known channels: {known})")]
    UnknownChannel { name: String, known: String },
    #[error("channel `{channel}` reads {value}, which is not a finite number")]
    NonFiniteReading { channel: String, value: f64 },
    #[error("invalid tiling: {0}")]
    InvalidTiling(String),
    #[error("invalid expression `{expr}` at column {column}: {message}")]
    InvalidExpression {
        expr: String,
        column: usize,
        message: String,
    },
    #[error("unknown demon `{0}`")]
    UnknownDemon(String),
    #[error("demon `{name}`: {message}")]
    InvalidDemon { name: String, message: String },
    #[error("action {action} is out of range: the action set has {n_actions} actions")]
    InvalidAction { action: usize, n_actions: usize },
    #[error("dimension mismatch: {0}")]
    DimensionMismatch(String),
    #[error(
        "the stream is not contiguous: this step's x_t and obs_t must be the previous step's x_tp1 and obs_tp1"
    )]
    DiscontiguousStream,
    #[error("invalid behaviour probability μ(A_t|S_t) = {0}: it must lie in (0, 1]")]
    InvalidBehaviourProbability(f64),
}

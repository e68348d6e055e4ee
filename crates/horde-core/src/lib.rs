//! The learning core: general value functions ("demons") learned online, in parallel, from one
//! stream of sparse feature vectors.
//!
//! This module knows nothing of physics, rendering or serial ports. It sees a stream of named
//! channel readings (plain `f64`s), encodes them into sparse features, and updates a
//! [`DemonSet`] of demons, each a question (cumulant, termination, target policy) paired with a
//! learner (thesis §2, §4).

mod demon_set;
mod error;
mod expr;
mod horde;
mod question;
mod sparse;

pub mod bench;
pub mod eval;
pub mod fast;
pub mod features;
pub mod learners;
pub mod mdp;
pub mod monitors;

pub use demon_set::{Demon, DemonSet, DemonStatus, Fault, Step};
pub use error::HordeError;
pub use expr::Expression;
pub use horde::Horde;
pub use learners::{CheckedParams, Learner, LearnerKind, LearnerParams, StepSize, Transition};
pub use monitors::{RupeeKind, RupeeScalar, RupeeVec, Ude, UnbiasedEma};
pub use question::{
    Cumulant, DemonId, GibbsPolicy, Question, Signals, StateActionLayout, TargetPolicy,
    Termination, softmax,
};
pub use sparse::{SparseVec, SparseVecRef};

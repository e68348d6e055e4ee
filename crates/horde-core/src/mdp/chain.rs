//! The Markov chain of thesis §7.1 (after Sutton et al. 2009 and Maei 2011).
//!
//! [`CHAIN_STATES`] = 5 non-terminal states in a row, actions *left* and *right*. Leaving the
//! chain on the left gives cumulant −1, on the right +1, every other transition 0; γ = 1 except
//! `γ_{t+1} = 0` on termination, and a termination restarts the chain in the middle state
//! (modelled, as in the [module doc](super), by a transition into the middle state with
//! `γ_{t+1} = 0`). The target policy takes *right* with probability `p_π`, the behaviour with
//! `p_μ`; the five instances of the thesis are [`CHAIN_INSTANCES`].
//!
//! Features ([`dependent_features`]): the "dependent" features of Sutton et al. (2009) for a
//! 5-state walk, 3 features normalised to unit length,
//! `(1,0,0), (1/√2,1/√2,0), (1/√3,1/√3,1/√3), (0,1/√2,1/√2), (0,0,1)`. The thesis states its
//! features are of lower dimension than the number of states and cannot represent the value
//! function exactly; these do just that (even the symmetric walk's linear values
//! −2/3, −1/3, 0, 1/3, 2/3 are out of their span), so the MSPBE minimum differs from the true
//! values and the projection matters, while `X` has full column rank and `C = XᵀBX` is
//! invertible. Five states keep episodes short (about 9 steps on the symmetric walk), so the
//! thesis's 200 episodes are a quick test.

use nalgebra::DMatrix;

use super::{ActionModel, FiniteMdp, Outcome};
use crate::HordeError;

/// Number of non-terminal states of the chain of thesis §7.1 as built by [`chain`].
pub const CHAIN_STATES: usize = 5;

/// The chain's actions, as indices into [`FiniteMdp::actions`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ChainAction {
    Left = 0,
    Right = 1,
}

/// One instance of the chain problem: probabilities of *right* under μ and π.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ChainInstance {
    pub p_mu: f64,
    pub p_pi: f64,
}

impl ChainInstance {
    /// The instance's MDP with the dependent features.
    pub fn mdp(&self) -> Result<FiniteMdp, HordeError> {
        chain(self.p_mu, self.p_pi)
    }

    /// True when π = μ.
    pub fn is_on_policy(&self) -> bool {
        self.p_mu == self.p_pi
    }
}

impl std::fmt::Display for ChainInstance {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "p_mu={}/p_pi={}", self.p_mu, self.p_pi)
    }
}

/// The five instances of thesis §7.1 (Table 7.1): `p_μ / p_π` = .5/.5, .5/.25, .5/.75, .6/.4,
/// .95/.95.
pub const CHAIN_INSTANCES: [ChainInstance; 5] = [
    ChainInstance {
        p_mu: 0.5,
        p_pi: 0.5,
    },
    ChainInstance {
        p_mu: 0.5,
        p_pi: 0.25,
    },
    ChainInstance {
        p_mu: 0.5,
        p_pi: 0.75,
    },
    ChainInstance {
        p_mu: 0.6,
        p_pi: 0.4,
    },
    ChainInstance {
        p_mu: 0.95,
        p_pi: 0.95,
    },
];

/// [`CHAIN_INSTANCES`], as a function.
pub fn chain_instances() -> [ChainInstance; 5] {
    CHAIN_INSTANCES
}

/// The 5 × 3 dependent features of Sutton et al. (2009) (see the module doc).
pub fn dependent_features() -> DMatrix<f64> {
    let (a, b) = (1.0 / 2.0_f64.sqrt(), 1.0 / 3.0_f64.sqrt());
    DMatrix::from_row_slice(
        CHAIN_STATES,
        3,
        &[
            1.0, 0.0, 0.0, //
            a, a, 0.0, //
            b, b, b, //
            0.0, a, a, //
            0.0, 0.0, 1.0,
        ],
    )
}

/// The chain of thesis §7.1 with [`CHAIN_STATES`] states and the dependent features.
pub fn chain(p_mu: f64, p_pi: f64) -> Result<FiniteMdp, HordeError> {
    chain_with_features(dependent_features(), p_mu, p_pi)
}

/// A chain with one state per row of `features`, restarting in state `S/2` (the middle when
/// `S` is odd), with the thesis's cumulants and terminations.
pub fn chain_with_features(
    features: DMatrix<f64>,
    p_mu: f64,
    p_pi: f64,
) -> Result<FiniteMdp, HordeError> {
    let n_states = features.nrows();
    let middle = n_states / 2;
    let step = |s: usize, right: bool| -> Outcome {
        let (next_state, z_tp1, gamma_tp1) = match (right, s) {
            (false, 0) => (middle, -1.0, 0.0),
            (false, s) => (s - 1, 0.0, 1.0),
            (true, s) if s + 1 == n_states => (middle, 1.0, 0.0),
            (true, s) => (s + 1, 0.0, 1.0),
        };
        Outcome {
            next_state,
            probability: 1.0,
            z_tp1,
            gamma_tp1,
        }
    };
    let actions = (0..n_states)
        .map(|s| {
            vec![
                ActionModel {
                    pi: 1.0 - p_pi,
                    mu: 1.0 - p_mu,
                    outcomes: vec![step(s, false)],
                },
                ActionModel {
                    pi: p_pi,
                    mu: p_mu,
                    outcomes: vec![step(s, true)],
                },
            ]
        })
        .collect();
    let mut start = vec![0.0; n_states];
    if n_states > 0 {
        start[middle] = 1.0;
    }
    FiniteMdp::new(features, actions, start)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn chain_dynamics() {
        let mdp = chain(0.5, 0.25).unwrap();
        assert_eq!(mdp.n_states(), 5);
        assert_eq!(mdp.n_features(), 3);
        let p_pi = mdp.p_pi();
        let p_pi_gamma = mdp.p_pi_gamma();
        // From the left end: left (prob .75) restarts in the middle with γ = 0.
        assert!((p_pi[(0, 2)] - 0.75).abs() < 1e-15 && p_pi_gamma[(0, 2)] == 0.0);
        assert!((p_pi_gamma[(0, 1)] - 0.25).abs() < 1e-15);
        let r = mdp.r_pi();
        assert!((r[0] + 0.75).abs() < 1e-15 && (r[4] - 0.25).abs() < 1e-15 && r[2] == 0.0);
        // The symmetric behaviour visits the middle most.
        let d = mdp.d_mu();
        assert!((d.sum() - 1.0).abs() < 1e-12);
        assert!(d[2] > d[1] && d[1] > d[0] && (d[0] - d[4]).abs() < 1e-12);
        // ρ = 0.25/0.5 on right, 0.75/0.5 on left.
        let a = mdp.actions(2);
        assert_eq!(
            a[ChainAction::Right as usize].pi / a[ChainAction::Right as usize].mu,
            0.5
        );
        assert_eq!(
            a[ChainAction::Left as usize].pi / a[ChainAction::Left as usize].mu,
            1.5
        );
    }

    #[test]
    fn dependent_features_are_unit_length_and_full_rank() {
        let x = dependent_features();
        for row in x.row_iter() {
            assert!((row.norm() - 1.0).abs() < 1e-12);
        }
        assert_eq!(x.rank(1e-10), 3);
    }

    #[test]
    fn instances_match_the_thesis() {
        let on_policy: Vec<bool> = chain_instances().iter().map(|c| c.is_on_policy()).collect();
        assert_eq!(on_policy, [true, false, false, false, true]);
        for c in chain_instances() {
            assert!(c.mdp().is_ok(), "{c}");
        }
    }
}

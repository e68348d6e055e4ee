//! Baird's counterexample in the form of Sutton & Barto (2nd ed., 2018, §11.2, Example 11.1;
//! thesis §7.2 uses Maei's 2011 variant of the same star problem).
//!
//! Seven states and eight weights: state `i ∈ 1..=6` has value `2w_i + w_8`, state 7 has
//! `w_7 + 2w_8` (indices here start at 0: state `i−1`, weight `i−1`). The *dashed* action goes to
//! one of states 1–6 uniformly, the *solid* action to state 7. The cumulant is 0 and γ = 0.99
//! on every transition (a continuing problem), so `v_π = 0`, which `w = 0` represents. The
//! behaviour takes solid with probability 1/7 (so `d_μ` is uniform), the target policy always
//! takes solid: `ρ = 7` on solid, 0 on dashed. From the initial weights
//! [`BAIRD_INITIAL_WEIGHTS`] = (1,1,1,1,1,1,10,1), off-policy semi-gradient TD(0) diverges;
//! the start state is drawn uniformly.

use nalgebra::DMatrix;

use super::{ActionModel, FiniteMdp, Outcome};

/// Number of states.
pub const BAIRD_STATES: usize = 7;

/// The constant termination γ.
pub const BAIRD_GAMMA: f64 = 0.99;

/// The initial weights of Sutton & Barto's Figure 11.2.
pub const BAIRD_INITIAL_WEIGHTS: [f64; 8] = [1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 10.0, 1.0];

/// The two actions, as indices into [`FiniteMdp::actions`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BairdAction {
    /// To one of states 1–6, uniformly; μ = 6/7, π = 0.
    Dashed = 0,
    /// To state 7; μ = 1/7, π = 1.
    Solid = 1,
}

/// Baird's counterexample (see the module doc).
pub fn baird() -> FiniteMdp {
    let n_features = 8;
    let mut x = DMatrix::zeros(BAIRD_STATES, n_features);
    for i in 0..6 {
        x[(i, i)] = 2.0;
        x[(i, 7)] = 1.0;
    }
    x[(6, 6)] = 1.0;
    x[(6, 7)] = 2.0;
    let to = |next_state: usize, probability: f64| Outcome {
        next_state,
        probability,
        z_tp1: 0.0,
        gamma_tp1: BAIRD_GAMMA,
    };
    let actions = (0..BAIRD_STATES)
        .map(|_| {
            vec![
                ActionModel {
                    pi: 0.0,
                    mu: 6.0 / 7.0,
                    outcomes: (0..6).map(|s| to(s, 1.0 / 6.0)).collect(),
                },
                ActionModel {
                    pi: 1.0,
                    mu: 1.0 / 7.0,
                    outcomes: vec![to(6, 1.0)],
                },
            ]
        })
        .collect();
    FiniteMdp::new(x, actions, vec![1.0 / 7.0; BAIRD_STATES])
        .expect("Baird's counterexample is a valid MDP")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn baird_dynamics() {
        let mdp = baird();
        assert_eq!((mdp.n_states(), mdp.n_features()), (7, 8));
        for s in 0..7 {
            assert!((mdp.d_mu()[s] - 1.0 / 7.0).abs() < 1e-12);
            assert!((mdp.p_pi()[(s, 6)] - 1.0).abs() < 1e-15);
            assert!((mdp.p_pi_gamma()[(s, 6)] - BAIRD_GAMMA).abs() < 1e-15);
        }
        assert_eq!(mdp.r_pi().amax(), 0.0);
        assert_eq!(mdp.features().rank(1e-10), 7);
        let solid = &mdp.actions(0)[BairdAction::Solid as usize];
        assert!((solid.pi / solid.mu - 7.0).abs() < 1e-12);
        let values = mdp.features() * nalgebra::DVector::from_column_slice(&BAIRD_INITIAL_WEIGHTS);
        assert_eq!(values.as_slice(), &[3.0, 3.0, 3.0, 3.0, 3.0, 3.0, 12.0]);
    }
}

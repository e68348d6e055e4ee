//! The validated `[behaviour]` of a scenario: which policy μ drives the robot, with its
//! parameters resolved (channel and action names to indices). [`super::policies::build`] turns
//! it into the running [`Policy`](super::policies::Policy). A replay robot's behaviour is the
//! recorded one: the actions and probabilities of its log.

use horde_robot::{ActionSet, Legend};

/// A wall follower over channel names (thesis §5.3, written over any robot's channels): back
/// off when `front` reads at least `front_blocked`; else slide away when `side` reads at least
/// `too_close`; else slide towards the wall when `side` reads below `too_far`; else go forward.
/// With probability `epsilon` the action is uniformly random instead.
#[derive(Clone, Debug, PartialEq)]
pub struct WallFollower {
    pub front: usize,
    pub side: usize,
    pub front_blocked: f64,
    pub too_close: f64,
    pub too_far: f64,
    pub forward: usize,
    pub back_off: usize,
    pub toward: usize,
    pub away: usize,
    pub epsilon: f64,
}

/// A validated behaviour.
#[derive(Clone, Debug, PartialEq)]
pub enum BehaviourSpec {
    /// The actions and probabilities recorded in a replayed log.
    Recorded,
    /// Always the same action (μ = 1).
    Constant(usize),
    /// A uniformly random action among `actions`, except that with probability `persistence`
    /// the previous action is repeated (thesis §8.4.1 uses 0.5).
    Random {
        actions: Vec<usize>,
        persistence: f64,
    },
    /// Phases of `(action, ticks)`, in order, then again from the first when `repeat` (else
    /// the last action holds). μ = 1.
    Scripted {
        phases: Vec<(usize, u64)>,
        repeat: bool,
    },
    WallFollower(WallFollower),
    /// The greedy policy of control demon `demon` (its index in the scenario), with a uniformly
    /// random action instead with probability `epsilon`.
    Greedy {
        demon: usize,
        epsilon: f64,
    },
    /// A random behaviour with persistence interrupted by on-policy test excursions and a
    /// recovery, learned from only while it is random (thesis §8.4.1, Algorithm 1; see
    /// [`ExcursionPolicy`](super::policies::ExcursionPolicy)).
    Excursions(super::excursions::ExcursionSpec),
    /// Thesis §9.2's adaptive behaviour (Algorithm 2): the target policy of the demon with the
    /// largest UDE, when it is large enough ([`UdeAdaptive`](super::adaptive::UdeAdaptive)).
    UdeAdaptive(super::adaptive::UdeAdaptive),
}

impl WallFollower {
    /// The nexting experiment's right-hand wall follower on the Critterbot (thesis §5.3): back
    /// off (`backward`, which also turns slightly left) when the front IR distance `IRDistance0`
    /// reads above 60 counts (about 17 cm), slide left when the right-looking `IRDistance7`
    /// reads above 80 (about 15 cm from the wall), slide right when it reads below 40 (27 cm),
    /// else forward; 5 % of the actions uniformly random. Chosen by scanning: circuits of about a
    /// minute in the RLAI pen, no wall contact. `None` when the robot lacks one of the channels
    /// or actions.
    pub fn critterbot_right_hand(legend: &Legend, actions: &ActionSet) -> Option<Self> {
        // The rule reads "at least": the next float above a threshold makes it "above".
        Some(Self {
            front: legend.index_of("IRDistance0")?,
            side: legend.index_of("IRDistance7")?,
            front_blocked: 60f64.next_up(),
            too_close: 80f64.next_up(),
            too_far: 40.0,
            forward: actions.index_of("forward")?,
            back_off: actions.index_of("backward")?,
            toward: actions.index_of("slide_right")?,
            away: actions.index_of("slide_left")?,
            epsilon: 0.05,
        })
    }
}

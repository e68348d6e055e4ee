//! The scenario file as written: serde structs that mirror the TOML one to one, with
//! `deny_unknown_fields` everywhere and [`Spanned`] around every value that is checked after
//! parsing, so that a semantic error (an unknown channel, γ = 1.5, a negative α) points at the
//! offending value. Nothing here is validated: [`super::config`] turns a [`RawScenario`] into a
//! [`Scenario`](super::Scenario).
//!
//! Enums are externally tagged (`cumulant = { channel = "Light3" }`) and never `untagged` or
//! `flatten`ed: those buffer the input and lose both the spans and serde's "expected one of"
//! messages.

use serde::Deserialize;
use toml::Spanned;

use horde_core::LearnerKind;

/// The whole file.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawScenario {
    pub name: Option<Spanned<String>>,
    pub description: Option<String>,
    pub seed: Option<Spanned<i64>>,
    pub length: Option<Spanned<RawLength>>,
    pub control_period: Option<Spanned<f64>>,
    pub robot: Spanned<RawRobot>,
    pub behaviour: Option<Spanned<RawBehaviour>>,
    pub features: Spanned<RawFeatures>,
    #[serde(default)]
    pub defaults: RawLearner,
    #[serde(default)]
    pub demons: Vec<Spanned<RawDemon>>,
    #[serde(default)]
    pub generate: Vec<Spanned<RawGenerator>>,
    #[serde(default)]
    pub record: RawRecord,
    #[serde(default)]
    pub events: Vec<Spanned<RawEvent>>,
    #[serde(default)]
    pub checks: RawChecks,
    pub render: Option<Spanned<RawRender>>,
    pub training: Option<Spanned<RawTraining>>,
    pub control_test: Option<Spanned<RawControlTest>>,
    pub world: Option<Spanned<RawWorld>>,
    /// `[[measures]]`: numbers about a demon computed after the run.
    #[serde(default)]
    pub measures: Vec<Spanned<super::measures::RawMeasure>>,
}

/// `[training]`: how the demons learn from the run's stream.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawTraining {
    /// Passes over the recorded stream: the live run is the first; each further pass learns
    /// from the same transitions again, as a new episode (thesis §6.3: two passes).
    pub passes: Option<Spanned<i64>>,
}

/// `[control_test]`: after training, episodes under a control demon's greedy policy, and the
/// same episodes under the behaviour for comparison (thesis §6.3, Fig. 6.8).
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawControlTest {
    /// The control demon (`learner = "greedy_gq"`) whose greedy policy drives.
    pub demon: Spanned<String>,
    /// How many episodes of each policy.
    pub episodes: Spanned<i64>,
    /// Ticks per episode.
    pub ticks: Spanned<i64>,
    /// A landmark of the simulated world that the policy should reach (`lamp`, `dock`).
    pub goal: Spanned<String>,
    /// An episode succeeds when the robot is within this distance of the goal, m, for the
    /// whole last quarter of the episode.
    pub radius: Spanned<f64>,
    /// Where each episode starts, m (default: the centre of the pen).
    pub start: Option<Spanned<[f64; 2]>>,
    /// The spread of the start headings, degrees, centred on facing away from the goal
    /// (default 60: from 30° left of "away" to 30° right of it).
    pub heading_spread_deg: Option<Spanned<f64>>,
    /// Also run the episodes under the scenario's behaviour (default true).
    pub compare_behaviour: Option<bool>,
    /// Before each episode the robot rests at the start under this action for this many
    /// ticks, unrecorded (motors that overheated in the last episode cool down, as a robot
    /// carried back to the centre by hand does).
    pub rest: Option<Spanned<RawRest>>,
}

/// `rest = { action = "000", ticks = 1200 }`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawRest {
    pub action: Spanned<String>,
    pub ticks: Spanned<i64>,
}

/// `length = { ticks = 3000 }` or `length = { seconds = 300.0 }`.
#[derive(Debug, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub(crate) enum RawLength {
    Ticks(Spanned<i64>),
    Seconds(Spanned<f64>),
}

/// `[robot]`: `kind` picks the robot; the other keys belong to one kind or another.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawRobot {
    pub kind: Spanned<String>,
    /// Replay: the CSV log, relative to the scenario file.
    pub log: Option<Spanned<String>>,
    /// Replay: the name of the time column (default `time`).
    pub time_column: Option<Spanned<String>>,
    /// Replay: the action column (default `action`, when the log has one).
    pub action_column: Option<Spanned<String>>,
    /// Replay: the behaviour-probability column (default `mu`, when the log has one).
    pub mu_column: Option<Spanned<String>>,
    /// Replay: a JSON legend (a `robot.json` written by `horde run`, or a bare legend).
    pub legend: Option<Spanned<String>>,
    /// Replay: the channels, inline (a legend given in the scenario).
    pub channels: Option<Vec<Spanned<RawChannel>>>,
    /// Replay: the names of the discrete actions, in index order.
    pub actions: Option<Vec<Spanned<String>>>,
    /// Simulated Critterbot: which built-in action set (`nexting`, `light-seeking`,
    /// `xytheta`; default `nexting`).
    pub action_set: Option<Spanned<String>>,
    /// `create-serial`: the serial port (`/dev/ttyUSB0`, or the twin's pseudo-terminal).
    pub port: Option<Spanned<String>>,
    /// `create-serial`: the port's baud rate (default 57600).
    pub baud: Option<Spanned<i64>>,
    /// `create-serial`: a TCP address instead of a port (`127.0.0.1:5000`).
    pub tcp: Option<Spanned<String>>,
    /// `create-serial`: the OI mode, `safe` (default) or `full`.
    pub mode: Option<Spanned<String>>,
    /// Simulated: the front camera's pixels as observation channels.
    pub camera: Option<Spanned<RawCamera>>,
}

/// `[robot.camera]`: `pixels` random pixels of the front camera (drawn with `seed`, default the
/// scenario's) join the observation as channels `Camera.rRRRcCCC.R`/`.G`/`.B`, 0–255.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawCamera {
    pub pixels: Spanned<i64>,
    pub seed: Option<i64>,
}

/// One channel of an inline legend.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawChannel {
    pub name: Spanned<String>,
    #[serde(default)]
    pub unit: String,
    pub min: Spanned<f64>,
    pub max: Spanned<f64>,
    pub kind: Option<Spanned<horde_robot::ChannelKind>>,
}

/// `[behaviour]`: `kind` picks the policy; the other keys belong to one kind or another.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawBehaviour {
    pub kind: Spanned<String>,
    /// `constant`: the action.
    pub action: Option<Spanned<String>>,
    /// `random`: the probability of repeating the previous action.
    pub persistence: Option<Spanned<f64>>,
    /// `random`: the actions drawn from (default: all).
    pub actions: Option<Vec<Spanned<String>>>,
    /// `scripted`: the phases, played in order.
    pub phases: Option<Vec<Spanned<RawPhase>>>,
    /// `scripted`: start again after the last phase (default true).
    pub repeat: Option<bool>,
    /// `wall_follower`, `greedy`: the probability of a uniformly random action instead.
    pub epsilon: Option<Spanned<f64>>,
    /// `wall_follower`: the rule, over channel names given here.
    pub wall_follower: Option<Spanned<RawWallFollower>>,
    /// `greedy`: the control demon.
    pub demon: Option<Spanned<String>>,
    /// `excursions`: the tests and the recovery (`[behaviour.excursions]`).
    pub excursions: Option<Spanned<super::excursions::RawExcursions>>,
    /// `ude_adaptive`: the demons whose target policies it follows (thesis §9.2, Algorithm 2).
    pub demons: Option<Vec<Spanned<String>>>,
    /// `ude_adaptive`: follow the demon with the largest UDE when it is at least this.
    pub threshold: Option<Spanned<f64>>,
    /// `ude_adaptive`: how many consecutive steps one target policy is followed.
    pub steps: Option<Spanned<i64>>,
    /// `ude_adaptive`: for this many ticks first, the non-reactive behaviour (no UDE).
    pub non_reactive_ticks: Option<Spanned<i64>>,
    /// `ude_adaptive`: the bump channels: a reading ≥ 1 on any interrupts the policy followed.
    pub bump: Option<Vec<Spanned<String>>>,
    /// `ude_adaptive`: the sequence after a bump (stop, reverse, turn away).
    pub recover: Option<Vec<Spanned<RawPhase>>>,
}

/// One phase of a scripted behaviour.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawPhase {
    pub action: Spanned<String>,
    pub ticks: Spanned<i64>,
    /// `ude_adaptive`'s `recover` only: the phase lasts a uniformly random number of ticks from
    /// `ticks` to this, drawn each time it plays (thesis §9.2: "rotating clockwise
    /// (probabilistic duration)").
    pub ticks_max: Option<Spanned<i64>>,
}

/// A wall follower written over channel names (thesis §5.3, generalised).
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawWallFollower {
    /// The channel that grows as an obstacle ahead comes near.
    pub front: Spanned<String>,
    /// The channel that grows as the followed wall comes near.
    pub side: Spanned<String>,
    /// Back off when `front` reads at least this.
    pub front_blocked: Spanned<f64>,
    /// Slide away when `side` reads at least this.
    pub too_close: Spanned<f64>,
    /// Slide towards the wall when `side` reads less than this.
    pub too_far: Spanned<f64>,
    pub forward: Spanned<String>,
    pub back_off: Spanned<String>,
    pub toward: Spanned<String>,
    pub away: Spanned<String>,
}

/// `[features]`: a preset, or an explicit feature spec.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawFeatures {
    pub preset: Option<Spanned<String>>,
    pub groups: Option<Vec<Spanned<RawGroup>>>,
    pub pass_through: Option<Vec<Spanned<RawPassThrough>>>,
    pub bias: Option<bool>,
    /// The range of every `prediction:NAME` input, by demon name.
    pub prediction_ranges: Option<Vec<Spanned<RawPredictionRange>>>,
    /// Bin each camera pixel channel (`[robot.camera]`) into this many one-hot tiles: one
    /// tiling of this many intervals per channel (thesis §9.2: 16).
    pub camera_bins: Option<Spanned<i64>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawGroup {
    pub inputs: Vec<Spanned<String>>,
    pub intervals: Spanned<i64>,
    pub tilings: Spanned<i64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawPassThrough {
    pub channels: Vec<Spanned<String>>,
    pub kind: horde_core::features::PassThroughKind,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawPredictionRange {
    pub demon: Spanned<String>,
    pub min: Spanned<f64>,
    pub max: Spanned<f64>,
}

/// Learner settings: in `[defaults]`, in a demon, in a generator. Each key falls back to the
/// next level: demon → `[defaults]` → built-in (TD(λ), α₀ = 0.1 per active feature, λ = 0.9).
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawLearner {
    pub learner: Option<Spanned<LearnerKind>>,
    pub alpha: Option<Spanned<f64>>,
    pub alpha_h: Option<Spanned<f64>>,
    pub lambda: Option<Spanned<f64>>,
    /// Divide α and α_h by the number of active features ‖x‖₁ (default true, as the thesis).
    pub normalise: Option<bool>,
    pub lstd_epsilon: Option<Spanned<f64>>,
    pub rupee: Option<bool>,
    pub ude: Option<bool>,
    /// GQ(λ), Greedy-GQ(λ): clip each trace component to `[−m, m]` (bounded traces).
    pub trace_max: Option<Spanned<f64>>,
    /// Monitor with RUPEE_scalar instead of RUPEE_vec.
    pub rupee_scalar: Option<bool>,
}

/// One `[[demons]]` entry.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawDemon {
    pub name: Spanned<String>,
    pub cumulant: Spanned<RawCumulant>,
    /// Shorthand for `termination = { constant = γ }`.
    pub gamma: Option<Spanned<f64>>,
    pub termination: Option<Spanned<RawTermination>>,
    pub policy: Option<Spanned<RawPolicy>>,
    pub learner: Option<Spanned<LearnerKind>>,
    pub alpha: Option<Spanned<f64>>,
    pub alpha_h: Option<Spanned<f64>>,
    pub lambda: Option<Spanned<f64>>,
    pub normalise: Option<bool>,
    pub lstd_epsilon: Option<Spanned<f64>>,
    pub rupee: Option<bool>,
    pub ude: Option<bool>,
    /// GQ(λ), Greedy-GQ(λ): clip each trace component to `[−m, m]` (bounded traces).
    pub trace_max: Option<Spanned<f64>>,
    /// Monitor with RUPEE_scalar instead of RUPEE_vec.
    pub rupee_scalar: Option<bool>,
}

#[derive(Debug, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub(crate) enum RawCumulant {
    Channel(Spanned<String>),
    Feature(Spanned<i64>),
    Constant(Spanned<f64>),
    Expression(Spanned<String>),
    Outcome(Box<Spanned<RawCumulant>>),
    Prediction(Spanned<String>),
}

#[derive(Debug, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub(crate) enum RawTermination {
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
pub(crate) enum RawPolicy {
    Behaviour,
    Constant(Spanned<String>),
    Gibbs {
        seed: Option<i64>,
        parameters: Spanned<i64>,
    },
    Greedy(Spanned<String>),
}

/// One `[[generate]]` entry.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawGenerator {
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
    pub learner: Option<Spanned<LearnerKind>>,
    pub alpha: Option<Spanned<f64>>,
    pub alpha_h: Option<Spanned<f64>>,
    pub lambda: Option<Spanned<f64>>,
    pub normalise: Option<bool>,
    pub lstd_epsilon: Option<Spanned<f64>>,
    pub rupee: Option<bool>,
    pub ude: Option<bool>,
    /// GQ(λ), Greedy-GQ(λ): clip each trace component to `[−m, m]` (bounded traces).
    pub trace_max: Option<Spanned<f64>>,
    /// Monitor with RUPEE_scalar instead of RUPEE_vec.
    pub rupee_scalar: Option<bool>,
}

/// `[record]`.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawRecord {
    /// Write every demon's prediction into the log (`pred:NAME` columns; default true).
    pub predictions: Option<bool>,
    /// Whose predictions: `"all"` demons (the default) or only the `"evaluated"` ones, which is
    /// all that `horde eval` needs and keeps the log of a large Horde small.
    pub predictions_of: Option<Spanned<String>>,
    /// Flush the log every this many rows (default 1: every row).
    pub flush_every: Option<Spanned<i64>>,
    /// Evaluation checkpoints, evenly spaced over the run (default 10).
    pub checkpoints: Option<Spanned<i64>>,
    /// Evaluate at most this many demons, evenly spaced by declaration order (default 256).
    pub evaluate_at_most: Option<Spanned<i64>>,
    /// Write PNG plots into the output directory (default true).
    pub plots: Option<bool>,
    /// A demon whose predictions are compared, after the run, with those of the best static
    /// weights for its returns (thesis Fig. 5.3): `best_static.png` and `summary.json`.
    pub best_static: Option<Spanned<String>>,
    /// Record the demons' RUPEE and UDE every this many ticks into `monitors.csv`.
    pub monitors_every: Option<Spanned<i64>>,
    /// How many monitored demons get their own columns in `monitors.csv` (default 30).
    pub monitors_shown: Option<Spanned<i64>>,
}

/// One `[[events]]` entry.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawEvent {
    pub tick: Option<Spanned<i64>>,
    pub seconds: Option<Spanned<f64>>,
    /// `negate_weights`, `lamp_off`, `lamp_on`, `add_load`, `remove_load`, `change_floor`.
    pub event: Spanned<String>,
    /// `change_floor`: the new floor.
    pub floor: Option<Spanned<String>>,
}

/// `[checks]`, judged at the end of the run (the last checkpoint).
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawChecks {
    pub median_nmse_at_most: Option<Spanned<f64>>,
    pub mean_nmse_at_most: Option<Spanned<f64>>,
    pub diverged_at_most: Option<Spanned<i64>>,
    pub ticks_per_second_at_least: Option<Spanned<f64>>,
    /// `[control_test]`: episodes of the greedy policy that reach the goal.
    pub control_successes_at_least: Option<Spanned<i64>>,
    /// `[control_test]`: episodes of the behaviour that reach the goal.
    pub behaviour_successes_at_most: Option<Spanned<i64>>,
    /// `[[measures]]`: `"MEASURE.FIELD" = limit`, the number at least the limit.
    pub measure_at_least: Option<std::collections::BTreeMap<String, Spanned<f64>>>,
    /// `[[measures]]`: `"MEASURE.FIELD" = limit`, the number at most the limit.
    pub measure_at_most: Option<std::collections::BTreeMap<String, Spanned<f64>>>,
    /// A monitor (RUPEE or UDE) falls, jumps at an event and falls again.
    pub monitor_event: Option<Spanned<RawMonitorEvent>>,
    /// An action is chosen more often just after an event than just before it.
    pub action_after_event: Option<Spanned<RawActionEvent>>,
}

/// `[checks.monitor_event]`: how a recorded monitor behaves around an event (thesis §8.4.3:
/// RUPEE falls, jumps when the weights are negated, and falls again).
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawMonitorEvent {
    /// `rupee` or `ude`.
    pub monitor: Spanned<String>,
    /// `median` (default) or `mean` over the monitored demons, or one demon's name.
    pub of: Option<Spanned<String>>,
    /// The first event of this kind (default: the first event of the scenario).
    pub event: Option<Spanned<String>>,
    /// Ticks compared on each side of the event.
    pub window: Spanned<i64>,
    /// The level before the event is at most `1 − f` of the peak before it, and the level at
    /// the end at most `1 − f` of the peak after it.
    pub falls_by_at_least: Option<Spanned<f64>>,
    /// The peak just after the event is at least `k` times the level just before it.
    pub jumps_by_at_least: Option<Spanned<f64>>,
}

/// `[checks.action_after_event]`: the fraction of ticks choosing `action` in the `window`
/// ticks after the event against the `window_before` ticks before it.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawActionEvent {
    pub action: Spanned<String>,
    /// The first event of this kind (default: the first event of the scenario).
    pub event: Option<Spanned<String>>,
    pub window: Spanned<i64>,
    /// Ticks before the event compared (default `window`).
    pub window_before: Option<Spanned<i64>>,
    /// The fraction after is at least `k` times the fraction before.
    pub ratio_at_least: Option<Spanned<f64>>,
    /// A demon monitored by UDE: the unbroken run of the action during which its UDE first
    /// reaches `above` at or after the event lasts at least `run_at_least` ticks and ends with
    /// the UDE below `above` again (thesis §9.2: the adaptive behaviour rotates until the
    /// rotation demon's UDE subsides).
    pub while_ude_of: Option<Spanned<String>>,
    /// The UDE level (default: the `ude_adaptive` behaviour's `threshold`).
    pub above: Option<Spanned<f64>>,
    pub run_at_least: Option<Spanned<i64>>,
}

/// `[render]`: pictures of a simulated run (snapshots, a video, camera frames).
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawRender {
    /// `top` (default), `chase` or `camera`.
    pub view: Option<Spanned<String>>,
    /// `[width, height]` in pixels (default `[480, 480]`).
    pub size: Option<Spanned<Vec<Spanned<i64>>>>,
    /// A video frame every this many ticks (default: none).
    pub every: Option<Spanned<i64>>,
    /// Write the video as `run.gif` (default true when `every` is given).
    pub gif: Option<bool>,
    /// Write each video frame as `frames/frame-TICK.png` (default false).
    pub frames: Option<bool>,
    /// How long each GIF frame shows, ms (default 100).
    pub delay_ms: Option<Spanned<i64>>,
    /// Single pictures at these ticks, `snapshot-VIEW-TICK.png`.
    pub at: Option<Vec<Spanned<i64>>>,
    /// Write the robot's camera frame every this many ticks, `camera/camera-TICK.png`.
    pub camera_every: Option<Spanned<i64>>,
    /// Draw the robot's path (default true).
    pub trail: Option<bool>,
    /// Colour the trail by this demon's prediction.
    pub trail_demon: Option<Spanned<String>>,
    /// Draw these demons' predictions as bars.
    pub bars: Option<Vec<Spanned<String>>>,
}

/// `[world]`: the simulated pen, and changes to it for this scenario.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawWorld {
    /// A pen file (the format of the bundled `assets/pen.toml`), relative to the scenario.
    pub pen: Option<Spanned<String>>,
    /// The surface of the whole floor at the start (a surface the pen defines).
    pub floor: Option<Spanned<String>>,
    /// The ambient light every light sensor adds, Light counts.
    pub room_light: Option<Spanned<f64>>,
    /// Changes to the pen's lamps, by name.
    #[serde(default)]
    pub lamp: Vec<Spanned<RawLamp>>,
}

/// One `[[world.lamp]]` entry: the named lamp with these values replaced.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawLamp {
    /// The lamp's name in the pen (the bundled pen has one, `lamp`).
    pub name: Spanned<String>,
    /// Light counts a sensor facing it head-on reads at 1 m.
    pub intensity: Option<Spanned<f64>>,
    /// Where it stands, m: x, y (the height is kept).
    pub position: Option<Spanned<[f64; 2]>>,
    /// Whether it is lit at the start.
    pub on: Option<bool>,
}

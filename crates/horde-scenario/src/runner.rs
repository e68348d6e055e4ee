//! Runs a scenario: prepares the run directory, drives the [lockstep engine](super::engine)
//! tick by tick with the scenario's policy and observers (pacing each tick to the control
//! period with `realtime`, and counting the ticks that overrun it), plays the further passes of
//! `[training]` and the control test, and writes the reports from the run's typed
//! [`RunReport`], once.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use super::config::{RobotFile, Scenario};
use super::engine::{Engine, Parts, Start, StoredStream};
use super::error::RunError;
use super::observers::{RunEnd, RunObservers};
use super::policies::{self, Recorded};
use super::report::{self, RunReport, Summary};
use super::robots::{RobotSpec, ScenarioRobot, build_robot};
use horde_core::features::FeatureFunction;
use horde_core::{DemonId, Horde};

pub(crate) use super::engine::{cumulant_and_gamma, prediction_inputs};

/// A run directory's `run.json`: the seed and length the run was started with (the command line
/// may have changed those of its `scenario.toml`), and where the scenario's relative paths (a
/// `[world] pen` file, a replay's `log`) start.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct RunFile {
    pub scenario: String,
    pub seed: u64,
    pub ticks: u64,
    /// The directory of the scenario file the run was started from (absolute; absent for a
    /// scenario read from elsewhere, and in run directories written before it was recorded).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub scenario_dir: Option<PathBuf>,
}

impl RunFile {
    /// Reads `run_dir/run.json`.
    pub fn read(run_dir: &Path) -> std::io::Result<Self> {
        let bytes = std::fs::read(run_dir.join("run.json"))?;
        serde_json::from_slice(&bytes).map_err(std::io::Error::other)
    }

    /// Parses `run_dir/scenario.toml` with its relative paths taken from the scenario's own
    /// directory when that still exists (else from the run directory).
    pub fn parse_scenario(
        &self,
        run_dir: &Path,
        overrides: &super::Overrides,
    ) -> Result<super::Scenario, super::ScenarioError> {
        let path = run_dir.join("scenario.toml");
        match self.scenario_dir.as_deref().filter(|d| d.is_dir()) {
            Some(base) => super::config::parse_from(&path, base, overrides),
            None => super::parse(&path, overrides),
        }
    }
}

/// How a run reports its progress while it runs (the binary draws a progress bar with it).
pub trait Progress {
    /// The run starts; it will take `ticks` ticks.
    fn start(&mut self, ticks: u64) {
        let _ = ticks;
    }
    /// Every few ticks.
    fn update(&mut self, status: &ProgressStatus) {
        let _ = status;
    }
    /// The loop is over (the reports are being written).
    fn finish(&mut self) {}
}

/// What [`Progress::update`] is told.
#[derive(Clone, Debug)]
pub struct ProgressStatus {
    pub tick: u64,
    pub ticks: u64,
    pub simulated_seconds: f64,
    /// Seconds of wall-clock time since the loop started.
    pub wall_seconds: f64,
    /// The median, over the evaluated demons, of a moving average of `|Z' + γ'V' − V|` (a TD
    /// error of the recorded predictions: the returns themselves are only known at the end).
    pub median_td_error: Option<f64>,
}

/// A [`Progress`] that reports nothing.
#[derive(Debug, Default)]
pub struct NoProgress;

impl Progress for NoProgress {}

/// How to run.
#[derive(Clone, Debug)]
pub struct RunOptions {
    /// The output directory: created, and must not already hold files.
    pub out: PathBuf,
    /// Pace each tick to the control period.
    pub realtime: bool,
}

/// What a run produced.
#[derive(Clone, Debug)]
pub struct RunOutcome {
    pub summary: Summary,
    pub out: PathBuf,
}

impl RunOutcome {
    /// Whether every declared check passed.
    pub fn passed(&self) -> bool {
        self.summary.passed
    }
}

/// Runs a validated scenario on the robot it names, writing the log and reports into
/// `options.out`.
pub fn run(
    scenario: &Scenario,
    options: &RunOptions,
    progress: &mut dyn Progress,
) -> Result<RunOutcome, RunError> {
    let mut robot = build_robot(&scenario.robot, scenario.seed)
        .map_err(|source| RunError::Robot { tick: 0, source })?;
    run_with_robot(scenario, robot.as_mut(), options, progress)
}

/// Creates `out` (and its parents), refusing a directory that already holds files.
fn prepare_out(out: &Path) -> Result<(), RunError> {
    if out.is_dir()
        && std::fs::read_dir(out)
            .map(|mut d| d.next().is_some())
            .unwrap_or(true)
    {
        return Err(RunError::OutputExists(out.to_owned()));
    }
    std::fs::create_dir_all(out).map_err(|source| RunError::Write {
        path: out.to_owned(),
        source,
    })
}

pub(crate) fn write_file(path: &Path, bytes: &[u8]) -> Result<(), RunError> {
    std::fs::File::create(path)
        .and_then(|mut f| f.write_all(bytes))
        .map_err(|source| RunError::Write {
            path: path.to_owned(),
            source,
        })
}

/// Runs a validated scenario on `robot` (the robot [`run`] builds, or any other: tests drive a
/// [`ScriptedRobot`](horde_robot::ScriptedRobot)).
pub fn run_with_robot(
    scenario: &Scenario,
    robot: &mut dyn ScenarioRobot,
    options: &RunOptions,
    progress: &mut dyn Progress,
) -> Result<RunOutcome, RunError> {
    let out = &options.out;
    check_robot(scenario, robot)?;
    write_run_files(scenario, robot, out)?;

    let features: FeatureFunction = scenario.feature_function();
    let mut horde: Horde = scenario.fresh_horde();
    let policy = policies::build(scenario);
    if policy.skips_learning() {
        horde.set_gaps(true);
    }
    let mut rng = ChaCha8Rng::seed_from_u64(scenario.seed);
    let mut report = RunReport::default();
    let started;
    let (mut policy, overruns) = {
        let parts = Parts {
            scenario,
            robot,
            features: &features,
            horde: &mut horde,
            policy,
            rng: &mut rng,
        };
        let mut engine = Engine::start(parts, Start::run(scenario))?;
        let mut observers = RunObservers::new(scenario, features.n(), out)?;
        started = Instant::now();
        let overruns = run_loop(scenario, &mut engine, &mut observers, options, progress)?;
        let ms_per_tick = 1000.0 * started.elapsed().as_secs_f64() / scenario.ticks.max(1) as f64;
        let end = RunEnd {
            scenario,
            t: engine.t(),
            obs: engine.observation(),
            v: engine.predictions(),
            robot: engine.robot(),
            horde: engine.horde(),
            out,
            ms_per_tick,
        };
        observers.finish(&end, &mut report)?;
        (engine.into_policy(), overruns)
    };
    if let Some(stream) = report.stream.take() {
        train_again(scenario, &features, &mut horde, stream)?;
    }
    if let Some(test) = &scenario.control_test {
        let summary = super::control::run_control_test(
            scenario, test, robot, &mut horde, &features, &mut rng, out,
        )?;
        tracing::info!(
            "control test: the greedy policy reached the {} in {} of {} episodes{}",
            summary.goal,
            summary.greedy_successes,
            summary.episodes,
            summary
                .behaviour_successes
                .map_or(String::new(), |b| format!(", the behaviour in {b}"))
        );
        report.control = Some(summary);
    }
    policy.finish(&horde, out, &mut report)?;
    progress.finish();

    report.ticks = scenario.ticks;
    report.wall_seconds = started.elapsed().as_secs_f64();
    report.overruns = overruns;
    report.missed_cycles = robot.missed_cycles();
    report.robot = match &scenario.robot {
        RobotSpec::Simulated { kind, .. } => kind.name().to_owned(),
        RobotSpec::Replay(r) => format!("replay of {}", r.log.path.display()),
        RobotSpec::Serial(spec) => format!("create on {}", spec.target.describe()),
    };
    report.fast_demons = (0..horde.len())
        .filter(|&k| horde.is_fast(DemonId(k)))
        .count();
    report.diverged = horde
        .diverged()
        .into_iter()
        .map(|id| (horde.name(id).to_owned(), horde.status(id)))
        .collect();
    let summary = report::write_reports(scenario, &report, out)?;
    Ok(RunOutcome {
        summary,
        out: out.clone(),
    })
}

/// The robot must be the one the scenario was validated against.
fn check_robot(scenario: &Scenario, robot: &dyn ScenarioRobot) -> Result<(), RunError> {
    if !robot.legend().names().eq(scenario.legend.names())
        || robot.actions().names() != scenario.actions.names()
    {
        return Err(RunError::RobotMismatch {
            robot: robot.legend().robot().to_owned(),
        });
    }
    Ok(())
}

/// Creates `out` and writes `scenario.toml`, `run.json` and `robot.json` into it.
fn write_run_files(
    scenario: &Scenario,
    robot: &dyn ScenarioRobot,
    out: &Path,
) -> Result<(), RunError> {
    prepare_out(out)?;
    write_file(&out.join("scenario.toml"), scenario.source.as_bytes())?;
    // What the command line changed (`--seed`, `--ticks`), for `horde eval` of this directory.
    let run_file = RunFile {
        scenario: scenario.name.clone(),
        seed: scenario.seed,
        ticks: scenario.ticks,
        scenario_dir: Path::new(&scenario.origin)
            .parent()
            .map(|d| {
                if d.as_os_str().is_empty() {
                    Path::new(".")
                } else {
                    d
                }
            })
            .and_then(|d| d.canonicalize().ok()),
    };
    write_file(
        &out.join("run.json"),
        serde_json::to_string_pretty(&run_file)
            .expect("a run file serialises")
            .as_bytes(),
    )?;
    let robot_file = RobotFile {
        legend: robot.legend().clone(),
        actions: Some(robot.actions().clone()),
    };
    write_file(
        &out.join("robot.json"),
        serde_json::to_string_pretty(&robot_file)
            .expect("a legend serialises")
            .as_bytes(),
    )
}

/// The run's ticks, paced to the control period with `realtime`; returns how many overran it.
fn run_loop(
    scenario: &Scenario,
    engine: &mut Engine<'_, '_>,
    observers: &mut RunObservers<'_>,
    options: &RunOptions,
    progress: &mut dyn Progress,
) -> Result<u64, RunError> {
    let ticks = scenario.ticks;
    let started = Instant::now();
    let period = Duration::from_secs_f64(scenario.control_period);
    let mut overruns = 0u64;
    progress.start(ticks);
    let update_every = 64u64;
    for t in 0..ticks {
        engine.tick(&mut [&mut *observers])?;
        if options.realtime {
            let deadline = period.mul_f64((t + 1) as f64);
            let elapsed = started.elapsed();
            if elapsed < deadline {
                std::thread::sleep(deadline - elapsed);
            } else {
                overruns += 1;
            }
        }
        if (t + 1) % update_every == 0 || t + 1 == ticks {
            progress.update(&ProgressStatus {
                tick: t + 1,
                ticks,
                simulated_seconds: (t + 1) as f64 * scenario.control_period,
                wall_seconds: started.elapsed().as_secs_f64(),
                median_td_error: observers.evaluation.median_td_error(),
            });
        }
    }
    Ok(overruns)
}

/// Passes 2… of `[training]`: the demons learn from the recorded transitions of the run again,
/// each pass a new episode (thesis §6.3: "two passes over the training set"); the engine plays
/// the stored stream back as its robot, with the recorded actions as its policy.
fn train_again(
    scenario: &Scenario,
    features: &FeatureFunction,
    horde: &mut Horde,
    rows: Vec<(Vec<f64>, usize, f64)>,
) -> Result<(), RunError> {
    let mut stream = StoredStream::new(scenario.legend.clone(), scenario.actions.clone(), rows);
    let (actions, mu) = stream.recorded();
    // The recorded policy draws nothing.
    let mut rng = ChaCha8Rng::seed_from_u64(scenario.seed);
    for pass in 2..=scenario.training_passes {
        tracing::info!("training pass {pass} of {}", scenario.training_passes);
        let at = move |t: u64| format!(" (training pass {pass}, row {t} of the stream)");
        horde.start_episode().map_err(|source| RunError::Horde {
            tick: 0,
            at: at(0),
            source,
        })?;
        stream.rewind();
        let transitions = stream.transitions();
        let policy = Box::new(Recorded::new(actions.clone(), Some(mu.clone())));
        let parts = Parts {
            scenario,
            robot: &mut stream,
            features,
            horde,
            policy,
            rng: &mut rng,
        };
        let mut engine = Engine::start(parts, Start::pass(at))?;
        for _ in 0..transitions {
            engine.tick(&mut [])?;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Overrides, parse_str};
    use horde_robot::{ActionSet, ChannelSpec, Legend, Observation, ScriptedRobot};

    /// A replay scenario over a small log, whose behaviour is then swapped for a random one, to
    /// drive a scripted robot.
    fn scenario(dir: &Path) -> Scenario {
        let log = dir.join("tiny.csv");
        let mut text = String::from("time,a,b,action,mu\n");
        for t in 0..50 {
            let a = (t % 7) as f64 / 7.0;
            text += &format!("{},{a},{},go,1\n", t as f64 / 10.0, 1.0 - a);
        }
        std::fs::write(&log, text).unwrap();
        let toml = r#"
seed = 3
[robot]
kind = "replay"
log = "tiny.csv"
actions = ["go", "stop"]
[features]
groups = [{ inputs = ["a"], intervals = 4, tilings = 2 }, { inputs = ["b"], intervals = 4, tilings = 2 }]
[[generate]]
kind = "every_sensor"
gammas = [0.0, 0.5]
[[generate]]
kind = "every_policy"
gammas = [0.5]
alpha_h = 0.01
"#;
        let mut s = parse_str(toml, "t.toml", dir, &Overrides::default()).unwrap();
        s.behaviour = crate::BehaviourSpec::Random(crate::policies::RandomWithPersistence::new(
            vec![0, 1],
            0.5,
        ));
        s.robot = RobotSpec::Simulated {
            kind: crate::SimulatedKind::Critterbot,
            control_period: 0.1,
            actions: s.actions.clone(),
            camera: None,
            pen: None,
        };
        s
    }

    fn scripted(s: &Scenario) -> ScriptedRobot {
        let legend = Legend::new(
            "toy",
            vec![
                ChannelSpec::continuous("a", "", 0.0, 1.0),
                ChannelSpec::continuous("b", "", 0.0, 1.0),
            ],
            0.1,
        )
        .unwrap();
        let actions: ActionSet = s.actions.clone();
        let obs = (0..=s.ticks)
            .map(|t| {
                let a = (t % 5) as f64 / 5.0;
                Observation::new(t as f64 / 10.0, vec![a, 1.0 - a])
            })
            .collect();
        ScriptedRobot::new(legend, actions, obs)
    }

    #[test]
    fn a_random_behaviour_is_reproduced_by_its_seed() {
        let dir = std::env::temp_dir().join(format!("horde-runner-unit-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let s = scenario(&dir);
        let run = |name: &str, seed: u64| {
            let mut s = s.clone();
            s.seed = seed;
            let mut robot = scripted(&s);
            let options = RunOptions {
                out: dir.join(name),
                realtime: false,
            };
            run_with_robot(&s, &mut robot, &options, &mut NoProgress).unwrap();
            let commands = robot.commands().to_vec();
            (
                std::fs::read(dir.join(name).join("log.csv")).unwrap(),
                commands,
            )
        };
        let (a, ca) = run("a", 1);
        let (b, cb) = run("b", 1);
        let (c, _) = run("c", 2);
        assert_eq!(a, b);
        assert_eq!(ca, cb);
        assert_ne!(a, c, "another seed picks other actions");
        assert_eq!(ca.len(), s.ticks as usize);
        // Both actions are used, and the rows record μ of a persistent random choice.
        let text = String::from_utf8(a).unwrap();
        assert!(text.contains(",go,") && text.contains(",stop,"));
        assert!(text.contains(",0.25,") || text.contains(",0.75,"));
        std::fs::remove_dir_all(&dir).unwrap();
    }
}

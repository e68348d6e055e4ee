//! Pictures of runs: snapshots (`horde render`) and run videos (a scenario's `[render]` table),
//! drawn by [`horde_render`] from a simulated robot's world and pose.
//!
//! **Where a picture of a past tick comes from.** A simulated run is deterministic: the same
//! scenario, seed and actions give the same world, bit for bit. So `horde render` re-simulates
//! instead of recording poses: for a run directory it replays the actions its `log.csv`
//! recorded into a fresh robot built from its `scenario.toml` and `run.json` seed (and checks
//! the re-simulated readings against the log's row, warning when the simulator has changed
//! since), and for a scenario file it runs the scenario's behaviour with the runner's seeded
//! random numbers. Learning is not needed for either (no behaviour reads a prediction), so a
//! snapshot of tick 100 000 of the nexting run takes seconds, not the run's minutes.

use std::path::{Path, PathBuf};

use image::RgbImage;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use super::config::{Overrides, Scenario};
use super::engine::{Engine, Observer, Parts, Start, Transition};
use super::error::RunError;
use super::log::{LogData, ReadOptions};
use super::policies::{self, Policy, Recorded};
use super::robots::{RobotSpec, ScenarioRobot, SimView, SimulatedKind, build_robot};
use super::runner::RunFile;
use horde_render::{
    Bar, CameraPose, Overlay, RenderError, Renderer, RobotVisual, Scene, TrailPoint, View,
};
use horde_robot::Observation;

/// Which view a picture is taken from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ViewKind {
    /// The whole pen from above (orthographic).
    Top,
    /// Behind and above the robot (perspective).
    Chase,
    /// The robot's front camera (the Create's 160 × 120 camera; on the Critterbot a stand-in
    /// at the front of its body).
    Camera,
}

impl ViewKind {
    /// `top`, `chase` or `camera`.
    pub fn parse(name: &str) -> Option<Self> {
        match name {
            "top" => Some(Self::Top),
            "chase" => Some(Self::Chase),
            "camera" => Some(Self::Camera),
            _ => None,
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Self::Top => "top",
            Self::Chase => "chase",
            Self::Camera => "camera",
        }
    }
}

/// The front camera of the simulated robot in `sim`.
pub fn camera_of(sim: &SimView<'_>) -> CameraPose {
    sim.camera
        .unwrap_or_else(|| CameraPose::critterbot_front(sim.pose))
}

/// A renderer with the robots' looks, ready to draw a simulated robot's world.
#[derive(Debug)]
pub struct Painter {
    renderer: Renderer,
    critterbot: RobotVisual,
    create: RobotVisual,
}

impl Painter {
    /// Starts the renderer. Errors: no graphics adapter (the message says what to install).
    pub fn new() -> Result<Self, RenderError> {
        Ok(Self {
            renderer: Renderer::new()?,
            critterbot: RobotVisual::critterbot(),
            create: RobotVisual::create(),
        })
    }

    /// The renderer's adapter.
    pub fn adapter(&self) -> &str {
        self.renderer.adapter()
    }

    /// The scene of `sim`: its pen with the lamps as they are now, and the robot at its pose.
    pub fn scene(&self, sim: &SimView<'_>) -> Scene {
        let robot = match sim.kind {
            SimulatedKind::Critterbot => &self.critterbot,
            SimulatedKind::Create => &self.create,
        };
        Scene::pen(&sim.world.scene()).with_robot(robot, sim.pose)
    }

    /// Draws `sim` from `view` into `width` × `height` pixels (a camera view: the camera's own
    /// size), with `overlay` on top.
    pub fn paint(
        &mut self,
        sim: &SimView<'_>,
        view: ViewKind,
        width: u32,
        height: u32,
        overlay: &Overlay,
    ) -> Result<RgbImage, RenderError> {
        let scene = self.scene(sim);
        let (view, width, height) = match view {
            ViewKind::Top => (
                View::TopDown {
                    size: sim.world.pen().size(),
                    margin: 0.08,
                },
                width,
                height,
            ),
            ViewKind::Chase => (View::Chase { pose: sim.pose }, width, height),
            ViewKind::Camera => {
                let camera = camera_of(sim);
                (View::Camera(camera), camera.width, camera.height)
            }
        };
        let mut image = self.renderer.render(&scene, &view, width, height)?;
        overlay.draw(&mut image, &view.matrix(width, height)?);
        Ok(image)
    }

    /// The camera frame of `sim`.
    pub fn camera(&mut self, sim: &SimView<'_>) -> Result<RgbImage, RenderError> {
        self.paint(sim, ViewKind::Camera, 0, 0, &Overlay::default())
    }
}

/// What `horde render` draws.
#[derive(Clone, Debug)]
pub struct SnapshotOptions {
    /// The ticks to draw (the observation `S_t` of each: row `t` of the log).
    pub at: Vec<u64>,
    pub views: Vec<ViewKind>,
    pub width: u32,
    pub height: u32,
    /// Draw the robot's path from tick 0.
    pub trail: bool,
    /// Colour the trail by this demon's logged prediction (a run directory whose log has it).
    pub demon: Option<String>,
    /// A directory, or a `.png` file when one picture is drawn. Default: `RUN_DIR/snapshots`
    /// for a run directory, `snapshots/` for a scenario file.
    pub out: Option<PathBuf>,
}

/// The log of the run a snapshot re-simulates: its actions (as indices) and the column of the
/// demon that colours the trail.
struct Logged {
    log: LogData,
    indices: Vec<usize>,
    demon: Option<usize>,
}

/// Draws the pictures `options` asks for, from a run directory or a scenario file; returns the
/// paths written, in order. The engine re-simulates the run with a frozen Horde, taking the
/// log's actions (a run directory) or the behaviour's (a scenario file).
pub fn snapshot(source: &Path, options: &SnapshotOptions) -> Result<Vec<PathBuf>, RunError> {
    if options.at.is_empty() || options.views.is_empty() {
        return Err(RunError::NothingToDraw);
    }
    let is_run = source.is_dir();
    let (scenario, default_out) = snapshot_source(source)?;
    let last = *options.at.iter().max().expect("checked non-empty");
    if last > scenario.ticks {
        return Err(RunError::TickPastEnd {
            path: source.to_owned(),
            tick: last,
            ticks: scenario.ticks,
        });
    }
    if options.demon.is_some() && !is_run {
        return Err(RunError::DemonNeedsRun);
    }
    let logged = if is_run {
        Some(logged_actions(source, &scenario, options, last)?)
    } else {
        if matches!(
            scenario.behaviour,
            super::policies::BehaviourSpec::Greedy(_)
        ) {
            return Err(RunError::GreedyNotReplayable {
                scenario: scenario.name.clone(),
            });
        }
        None
    };

    let out = options.out.clone().unwrap_or(default_out);
    let single_file = out.extension().is_some_and(|e| e == "png");
    if single_file && options.at.len() * options.views.len() > 1 {
        return Err(RunError::OneFileForMany {
            out: out.to_owned(),
            count: options.at.len() * options.views.len(),
        });
    }
    let dir = if single_file {
        out.parent().map(Path::to_owned).unwrap_or_default()
    } else {
        out.clone()
    };
    if !dir.as_os_str().is_empty() {
        std::fs::create_dir_all(&dir).map_err(|source| RunError::Write {
            path: dir.clone(),
            source,
        })?;
    }
    let mut shots = Snapshots {
        scenario: &scenario,
        options,
        logged: logged.as_ref(),
        painter: Painter::new()?,
        file: single_file.then_some(out),
        dir,
        trail: Vec::new(),
        written: Vec::new(),
    };
    resimulate(&scenario, logged.as_ref(), last, &mut shots)?;
    Ok(shots.written)
}

/// The scenario of a run directory (with the seed and length it ran with) or of a scenario
/// file, and where its snapshots go by default.
fn snapshot_source(source: &Path) -> Result<(Scenario, PathBuf), RunError> {
    let (scenario, default_out) = if source.is_dir() {
        let run = RunFile::read(source).map_err(|e| RunError::NotARunDirectory {
            dir: source.to_owned(),
            message: e.to_string(),
        })?;
        let overrides = Overrides {
            seed: Some(run.seed),
            ticks: Some(run.ticks),
            replay_log: None,
        };
        let s = run.parse_scenario(source, &overrides)?;
        (s, source.join("snapshots"))
    } else {
        let s = super::parse(source, &Overrides::default())?;
        (s, PathBuf::from("snapshots"))
    };
    if !matches!(scenario.robot, RobotSpec::Simulated { .. }) {
        return Err(RunError::NoWorldToDraw {
            path: source.to_owned(),
        });
    }
    Ok((scenario, default_out))
}

/// The actions of the first `last` rows of a run directory's log, and the logged prediction
/// column of `options.demon`.
fn logged_actions(
    source: &Path,
    scenario: &Scenario,
    options: &SnapshotOptions,
    last: u64,
) -> Result<Logged, RunError> {
    let log = LogData::read(
        &source.join("log.csv"),
        &ReadOptions {
            keep_predictions: options.demon.is_some(),
            ..ReadOptions::default()
        },
    )?;
    let names = log
        .actions
        .as_ref()
        .ok_or_else(|| RunError::NoActionsLogged {
            log: log.path.clone(),
        })?;
    if (log.len() as u64) <= last {
        return Err(RunError::LogTooShort {
            log: log.path.clone(),
            rows: log.len(),
            tick: last,
        });
    }
    let indices = names
        .iter()
        .take(last as usize)
        .map(|n| {
            scenario
                .actions
                .index_of(n)
                .ok_or_else(|| RunError::UnknownLoggedAction {
                    log: log.path.clone(),
                    action: n.clone(),
                })
        })
        .collect::<Result<Vec<_>, _>>()?;
    let demon = match &options.demon {
        None => None,
        Some(d) => Some(
            log.prediction_names
                .iter()
                .position(|p| p == d)
                .ok_or_else(|| RunError::PredictionNotLogged {
                    log: log.path.clone(),
                    demon: d.clone(),
                    logged: if log.prediction_names.is_empty() {
                        "none".to_owned()
                    } else {
                        log.prediction_names.join(", ")
                    },
                })?,
        ),
    };
    Ok(Logged {
        log,
        indices,
        demon,
    })
}

/// Plays ticks `0..last` of `scenario` on a fresh robot with the engine (the Horde frozen, the
/// world events played), showing `shots` each tick and the state at `last`.
fn resimulate(
    scenario: &Scenario,
    logged: Option<&Logged>,
    last: u64,
    shots: &mut Snapshots<'_>,
) -> Result<(), RunError> {
    let mut robot = build_robot(&scenario.robot, scenario.seed)
        .map_err(|source| RunError::Robot { tick: 0, source })?;
    let features = scenario.feature_function();
    let mut horde = scenario.fresh_horde();
    let policy: Box<dyn Policy> = match logged {
        Some(l) => Box::new(Recorded::new(l.indices.clone(), None)),
        None => policies::build(scenario),
    };
    let mut rng = ChaCha8Rng::seed_from_u64(scenario.seed);
    let parts = Parts {
        scenario,
        robot: robot.as_mut(),
        features: &features,
        horde: &mut horde,
        policy,
        rng: &mut rng,
    };
    let mut engine = Engine::start(parts, Start::frozen(true, |_| String::new()))?;
    shots.draw(0, engine.robot(), engine.observation())?;
    for _ in 0..last {
        engine.tick(&mut [&mut *shots])?;
    }
    Ok(())
}

/// Draws a re-simulation's pictures at the ticks asked for.
struct Snapshots<'a> {
    scenario: &'a Scenario,
    options: &'a SnapshotOptions,
    logged: Option<&'a Logged>,
    painter: Painter,
    /// The one PNG file to write, or `None`: files in `dir`.
    file: Option<PathBuf>,
    dir: PathBuf,
    trail: Vec<TrailPoint>,
    written: Vec<PathBuf>,
}

impl Snapshots<'_> {
    /// Tick `t`: the robot at `S_t`, before the events of the tick.
    fn draw(
        &mut self,
        t: u64,
        robot: &dyn ScenarioRobot,
        obs: &Observation,
    ) -> Result<(), RunError> {
        let sim = robot
            .sim_view()
            .ok_or(RunError::NotSimulated { what: "a picture" })?;
        let value = self
            .logged
            .and_then(|l| Some(l.log.predictions(t as usize)[l.demon?]));
        self.trail.push(TrailPoint {
            position: [sim.pose.x, sim.pose.y],
            value,
        });
        if !self.options.at.contains(&t) {
            return Ok(());
        }
        if let Some(l) = self.logged {
            check_against_log(self.scenario, obs, &l.log, t);
        }
        let options = self.options;
        for &view in &options.views {
            let overlay = Overlay {
                trail: if options.trail {
                    self.trail.clone()
                } else {
                    Vec::new()
                },
                caption: Some(format!("{} t={t}", self.scenario.name)),
                ..Overlay::default()
            };
            let image = self
                .painter
                .paint(&sim, view, options.width, options.height, &overlay)?;
            let path = match &self.file {
                Some(file) => file.clone(),
                None => self
                    .dir
                    .join(format!("{}-{}-{t:06}.png", self.scenario.name, view.name())),
            };
            horde_render::save_png(&image, &path)?;
            self.written.push(path);
        }
        Ok(())
    }
}

impl Observer for Snapshots<'_> {
    /// `S_{t+1}`, before the events of tick `t + 1`.
    fn transition(&mut self, tr: &Transition<'_>) -> Result<(), RunError> {
        self.draw(tr.t + 1, tr.robot, tr.obs_tp1)
    }
}

/// Warns when the re-simulated observation of tick `t` is not the one the log recorded (the
/// simulator changed since the run, or the run was not simulated with this build).
fn check_against_log(scenario: &Scenario, obs: &Observation, log: &LogData, t: u64) {
    let row = log.row(t as usize);
    for (k, name) in scenario.legend.names().enumerate() {
        let Some(c) = log.channel_index(name) else {
            continue;
        };
        let (a, b) = (obs.values[k], row[c]);
        if (a - b).abs() > 1e-6 * (1.0 + a.abs().max(b.abs())) {
            tracing::warn!(
                "tick {t}: the re-simulated {name} reads {a} but the log recorded {b}: the \
                 simulator has changed since this run, so the picture may not show where the \
                 robot was"
            );
            return;
        }
    }
}

/// The scenario's `[render]` table, resolved: frames every `every` ticks (a video), pictures at
/// given ticks, camera frames, and their overlays.
#[derive(Clone, Debug, PartialEq)]
pub struct RenderSpec {
    pub view: ViewKind,
    pub width: u32,
    pub height: u32,
    /// A video frame every this many ticks (0: no video).
    pub every: u64,
    /// Write the video as `run.gif`.
    pub gif: bool,
    /// Write each video frame as `frames/frame-TICK.png`.
    pub frames: bool,
    /// How long a GIF frame shows, ms.
    pub delay_ms: u32,
    /// Single pictures, `snapshot-VIEW-TICK.png`.
    pub at: Vec<u64>,
    /// Write the camera frame every this many ticks, `camera/camera-TICK.png` (0: never).
    pub camera_every: u64,
    /// Draw the robot's path.
    pub trail: bool,
    /// The demon whose prediction colours the trail.
    pub trail_demon: Option<usize>,
    /// The demons whose predictions are drawn as bars.
    pub bars: Vec<usize>,
}

/// Draws a run's pictures as it runs.
pub(crate) struct Recorder {
    spec: RenderSpec,
    painter: Painter,
    frames: Option<horde_render::FrameWriter>,
    out: PathBuf,
    trail: Vec<TrailPoint>,
    /// The lowest and highest prediction seen of each bar's demon.
    ranges: Vec<(f64, f64)>,
    names: Vec<String>,
    written: Vec<PathBuf>,
}

impl Recorder {
    /// Starts the renderer and the video files in `out`.
    pub fn new(scenario: &Scenario, spec: &RenderSpec, out: &Path) -> Result<Self, RunError> {
        let painter = Painter::new()?;
        tracing::info!("rendering on {}", painter.adapter());
        let mkdir = |dir: &Path| {
            std::fs::create_dir_all(dir).map_err(|source| RunError::Write {
                path: dir.to_owned(),
                source,
            })
        };
        let frames = if spec.every > 0 && (spec.gif || spec.frames) {
            let dir = out.join("frames");
            if spec.frames {
                mkdir(&dir)?;
            }
            let mut writer = horde_render::FrameWriter::new(
                if spec.frames { &dir } else { out },
                spec.frames,
                spec.delay_ms,
            );
            if spec.gif {
                writer = writer.with_gif(&out.join("run.gif"))?;
            }
            Some(writer)
        } else {
            None
        };
        if spec.camera_every > 0 {
            mkdir(&out.join("camera"))?;
        }
        Ok(Self {
            spec: spec.clone(),
            painter,
            frames,
            out: out.to_owned(),
            trail: Vec::new(),
            ranges: vec![(f64::INFINITY, f64::NEG_INFINITY); spec.bars.len()],
            names: scenario.demons.iter().map(|d| d.name.clone()).collect(),
            written: Vec::new(),
        })
    }

    /// Tick `t`: the robot as it is before acting, and the predictions `V_t`.
    pub fn tick(
        &mut self,
        t: u64,
        last: bool,
        robot: &dyn ScenarioRobot,
        predictions: &[f64],
    ) -> Result<(), RunError> {
        let Some(sim) = robot.sim_view() else {
            return Ok(());
        };
        let spec = &self.spec;
        let value = |k: usize| predictions.get(k).copied().filter(|v| v.is_finite());
        if spec.trail {
            self.trail.push(TrailPoint {
                position: [sim.pose.x, sim.pose.y],
                value: spec.trail_demon.and_then(value),
            });
        }
        for (range, &k) in self.ranges.iter_mut().zip(&spec.bars) {
            if let Some(v) = value(k) {
                *range = (range.0.min(v), range.1.max(v));
            }
        }
        let video =
            spec.every > 0 && (t.is_multiple_of(spec.every) || last) && self.frames.is_some();
        let picture = spec.at.contains(&t);
        if video || picture {
            let overlay = Overlay {
                trail: self.trail.clone(),
                trail_range: None,
                bars: spec
                    .bars
                    .iter()
                    .zip(&self.ranges)
                    .map(|(&k, &(lo, hi))| Bar {
                        label: self.names[k].clone(),
                        value: value(k).unwrap_or(f64::NAN),
                        min: lo.min(0.0),
                        max: if hi > lo { hi } else { lo + 1.0 },
                    })
                    .collect(),
                caption: Some(format!("t={t}")),
            };
            let image = self
                .painter
                .paint(&sim, spec.view, spec.width, spec.height, &overlay)?;
            if video && let Some(frames) = &mut self.frames {
                frames.push(t, &image)?;
            }
            if picture {
                let path = self
                    .out
                    .join(format!("snapshot-{}-{t:06}.png", spec.view.name()));
                horde_render::save_png(&image, &path)?;
                self.written.push(path);
            }
        }
        if spec.camera_every > 0 && t.is_multiple_of(spec.camera_every) {
            let image = self.painter.camera(&sim)?;
            let path = self.out.join("camera").join(format!("camera-{t:06}.png"));
            horde_render::save_png(&image, &path)?;
        }
        Ok(())
    }

    /// Finishes the video; returns the files written (the GIF, frames and snapshots).
    pub fn finish(&mut self) -> Vec<PathBuf> {
        if let Some(frames) = self.frames.take() {
            self.written.extend(frames.finish());
        }
        std::mem::take(&mut self.written)
    }
}

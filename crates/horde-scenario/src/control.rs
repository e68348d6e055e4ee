//! Control tests (thesis §6.3, Fig. 6.8): after training, a control demon's greedy policy
//! drives the simulated robot in a few episodes from a fixed start, and the behaviour it was
//! trained from drives the same episodes for comparison.
//!
//! Each episode puts the robot down at the start, facing away from the goal (the headings of
//! the episodes spread evenly over `heading_spread_deg` around "away"), and runs `ticks`
//! ticks. Learning is off: the test measures the policy that was learned. An episode
//! *succeeds* when the robot's centre stays within `radius` of the goal for the whole last
//! quarter of the episode — it drove there and stayed, as the thesis's robot did in eight runs
//! out of eight. The robot's position is ground truth from the simulator; the policy never sees
//! it, only the features of its sensors.
//!
//! Written into the run directory: `episodes.csv` (one row per tick of every episode: policy,
//! episode, tick, time, x, y, heading, the distance to the goal, the control demon's cumulant
//! and the action), `control.json` (this module's [`ControlSummary`], also in `summary.json`),
//! and with plots on, `control.png`: the trajectories of both policies over the pen and the
//! cumulant averaged over the episodes (thesis Fig. 6.8, left, middle and right).

use std::io::Write;
use std::path::Path;

use plotters::style::RGBColor;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use super::config::{ControlTest, Scenario};
use super::engine::{Engine, Observer, Parts, Start, Transition, cumulant_and_gamma};
use super::error::RunError;
use super::plot::{Curve, PALETTE, Panel, draw};
use super::policies::BehaviourSpec;
use super::policies::{self, Greedy, Policy};
use super::robots::ScenarioRobot;
use super::runner::write_file;
use horde_core::Horde;
use horde_core::features::FeatureFunction;
use horde_sim::Pose2;

/// One test episode, as `control.json` lists it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EpisodeReport {
    /// `greedy` (the control demon's policy) or `behaviour`.
    pub policy: String,
    pub episode: usize,
    /// The start heading, degrees counter-clockwise from +x.
    pub start_heading_deg: f64,
    pub success: bool,
    /// The distance to the goal at the end, m.
    pub final_distance: f64,
    /// The closest the robot came to the goal, m.
    pub min_distance: f64,
    /// The tick at which the robot first came within `radius` of the goal.
    pub reached_at_tick: Option<u64>,
    /// The mean of the control demon's cumulant over the episode.
    pub mean_cumulant: f64,
}

/// The outcome of a `[control_test]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ControlSummary {
    pub demon: String,
    pub goal: String,
    pub goal_position: [f64; 2],
    pub radius: f64,
    pub start: [f64; 2],
    pub ticks: u64,
    pub episodes: usize,
    pub greedy_successes: usize,
    /// `None` when the behaviour was not run for comparison.
    pub behaviour_successes: Option<usize>,
    pub greedy_mean_cumulant: f64,
    pub behaviour_mean_cumulant: Option<f64>,
    pub runs: Vec<EpisodeReport>,
}

/// One tick of an episode.
struct Sample {
    time: f64,
    pose: Pose2,
    distance: f64,
    cumulant: f64,
}

/// Runs the test episodes on `robot` with the trained `horde` (which does not learn here) and
/// writes `episodes.csv`, `control.json` and (with plots) `control.png` into `out`.
pub fn run_control_test(
    scenario: &Scenario,
    test: &ControlTest,
    robot: &mut dyn ScenarioRobot,
    horde: &mut Horde,
    features: &FeatureFunction,
    rng: &mut ChaCha8Rng,
    out: &Path,
) -> Result<ControlSummary, RunError> {
    let robot_error = |source| RunError::Robot { tick: 0, source };
    let (goal, start) = goal_and_start(robot, test)?;
    let away = (start[1] - goal[1]).atan2(start[0] - goal[0]);
    let heading = |i: usize| {
        let spread = test.heading_spread_deg.to_radians();
        if test.episodes == 1 {
            away
        } else {
            away + spread * (i as f64 / (test.episodes - 1) as f64 - 0.5)
        }
    };
    let compare = test.compare_behaviour
        && !matches!(
            scenario.behaviour,
            BehaviourSpec::Greedy(_) | BehaviourSpec::Recorded(_)
        );
    let policies: &[&str] = if compare {
        &["greedy", "behaviour"]
    } else {
        &["greedy"]
    };
    let csv_path = out.join("episodes.csv");
    let mut csv = episodes_csv(&csv_path)?;
    let write_error = |source| RunError::Write {
        path: csv_path.clone(),
        source,
    };

    let mut runs = Vec::new();
    let mut trajectories: Vec<(String, Vec<Sample>)> = Vec::new();
    for &policy in policies {
        for i in 0..test.episodes {
            let theta = heading(i);
            let start_pose = Pose2::new(start[0], start[1], theta);
            robot.place(start_pose).map_err(robot_error)?;
            if let Some((action, ticks)) = test.rest {
                Engine::hold(robot, action, ticks)?;
                // Resting may have nudged it: put it back exactly.
                robot.place(start_pose).map_err(robot_error)?;
            }
            let driver: Box<dyn Policy> = if policy == "greedy" {
                Box::new(Greedy::without_exploration(test.demon))
            } else {
                policies::build(scenario)
            };
            let at = move |_| format!(" (control test, {policy} episode {i})");
            let parts = Parts {
                scenario,
                robot,
                features,
                horde,
                policy: driver,
                rng,
            };
            let mut engine = Engine::start(parts, Start::frozen(false, at))?;
            let mut episode = Episode {
                scenario,
                demon: test.demon,
                goal,
                label: (policy, i),
                csv: &mut csv,
                csv_path: &csv_path,
                samples: Vec::with_capacity(test.ticks as usize),
            };
            for _ in 0..test.ticks {
                engine.tick(&mut [&mut episode])?;
            }
            let samples = episode.samples;
            runs.push(judge_episode(policy, i, theta, &samples, test));
            trajectories.push((policy.to_owned(), samples));
        }
    }
    csv.flush().map_err(write_error)?;

    let successes = |p: &str| runs.iter().filter(|r| r.policy == p && r.success).count();
    let mean_cumulant = |p: &str| {
        let v: Vec<f64> = runs
            .iter()
            .filter(|r| r.policy == p)
            .map(|r| r.mean_cumulant)
            .collect();
        v.iter().sum::<f64>() / v.len().max(1) as f64
    };
    let summary = ControlSummary {
        demon: scenario.demons[test.demon].name.clone(),
        goal: test.goal.clone(),
        goal_position: goal,
        radius: test.radius,
        start,
        ticks: test.ticks,
        episodes: test.episodes,
        greedy_successes: successes("greedy"),
        behaviour_successes: compare.then(|| successes("behaviour")),
        greedy_mean_cumulant: mean_cumulant("greedy"),
        behaviour_mean_cumulant: compare.then(|| mean_cumulant("behaviour")),
        runs,
    };
    write_file(
        &out.join("control.json"),
        serde_json::to_string_pretty(&summary)
            .expect("a control summary serialises")
            .as_bytes(),
    )?;
    if scenario.record.plots {
        control_plot(scenario, &summary, &trajectories, &out.join("control.png"))?;
    }
    Ok(summary)
}

/// The control test's goal and start, from the robot's world.
fn goal_and_start(
    robot: &dyn ScenarioRobot,
    test: &ControlTest,
) -> Result<([f64; 2], [f64; 2]), RunError> {
    let goal = robot
        .landmark(&test.goal)
        .ok_or_else(|| RunError::NoLandmark {
            landmark: test.goal.clone(),
        })?;
    let start = match test.start {
        Some(s) => s,
        None => robot
            .landmark("centre")
            .ok_or_else(|| RunError::NoLandmark {
                landmark: "centre".to_owned(),
            })?,
    };
    Ok((goal, start))
}

/// Creates `episodes.csv` with its header.
fn episodes_csv(path: &Path) -> Result<std::io::BufWriter<std::fs::File>, RunError> {
    let write_error = |source| RunError::Write {
        path: path.to_owned(),
        source,
    };
    let mut csv = std::io::BufWriter::new(std::fs::File::create(path).map_err(write_error)?);
    writeln!(
        csv,
        "policy,episode,tick,time,x,y,heading,distance,cumulant,action"
    )
    .map_err(write_error)?;
    Ok(csv)
}

/// Records an episode, tick by tick: its rows of `episodes.csv` and its samples.
struct Episode<'a> {
    scenario: &'a Scenario,
    demon: usize,
    goal: [f64; 2],
    /// The policy's name and the episode's number.
    label: (&'a str, usize),
    csv: &'a mut std::io::BufWriter<std::fs::File>,
    csv_path: &'a Path,
    samples: Vec<Sample>,
}

impl Observer for Episode<'_> {
    fn transition(&mut self, tr: &Transition<'_>) -> Result<(), RunError> {
        let pose = tr.robot.pose().ok_or(RunError::NotSimulated {
            what: "the control test",
        })?;
        // The cumulant at `S_{t+1}`, with the features of `S_t` as the test always read it.
        let (cumulant, _) = cumulant_and_gamma(
            self.scenario,
            self.demon,
            &tr.obs_tp1.values,
            tr.x_t,
            tr.v_tp1,
        );
        let distance = (pose.x - self.goal[0]).hypot(pose.y - self.goal[1]);
        let (policy, i) = self.label;
        writeln!(
            self.csv,
            "{policy},{i},{},{},{},{},{},{},{},{}",
            tr.t,
            tr.obs_tp1.time,
            pose.x,
            pose.y,
            pose.theta,
            distance,
            cumulant,
            self.scenario.actions.name(tr.a_t).unwrap_or("?")
        )
        .map_err(|source| RunError::Write {
            path: self.csv_path.to_owned(),
            source,
        })?;
        self.samples.push(Sample {
            time: tr.obs_tp1.time,
            pose,
            distance,
            cumulant,
        });
        Ok(())
    }
}

/// Whether an episode reached the goal and stayed for its last quarter, and its figures.
fn judge_episode(
    policy: &str,
    episode: usize,
    theta: f64,
    samples: &[Sample],
    test: &ControlTest,
) -> EpisodeReport {
    let n = samples.len();
    let last_quarter = n.div_ceil(4).max(1);
    let success = n > 0
        && samples[n - last_quarter..]
            .iter()
            .all(|s| s.distance <= test.radius);
    EpisodeReport {
        policy: policy.to_owned(),
        episode,
        start_heading_deg: theta.to_degrees(),
        success,
        final_distance: samples.last().map_or(f64::NAN, |s| s.distance),
        min_distance: samples
            .iter()
            .map(|s| s.distance)
            .fold(f64::INFINITY, f64::min),
        reached_at_tick: samples
            .iter()
            .position(|s| s.distance <= test.radius)
            .map(|t| t as u64),
        mean_cumulant: samples.iter().map(|s| s.cumulant).sum::<f64>() / n.max(1) as f64,
    }
}

/// `control.png`: the trajectories of each policy over the pen, and the cumulant averaged over
/// each policy's episodes against time (thesis Fig. 6.8).
fn control_plot(
    scenario: &Scenario,
    summary: &ControlSummary,
    trajectories: &[(String, Vec<Sample>)],
    path: &Path,
) -> Result<(), RunError> {
    let goal = summary.goal_position;
    let circle = |r: f64| -> Vec<(f64, f64)> {
        (0..=48)
            .map(|k| {
                let a = k as f64 / 48.0 * std::f64::consts::TAU;
                (goal[0] + r * a.cos(), goal[1] + r * a.sin())
            })
            .collect()
    };
    let (x_max, y_max) = trajectories
        .iter()
        .flat_map(|(_, s)| s.iter().map(|s| (s.pose.x, s.pose.y)))
        .fold(
            (goal[0].max(summary.start[0]), goal[1].max(summary.start[1])),
            |a, p| (a.0.max(p.0), a.1.max(p.1)),
        );
    let extent = x_max.max(y_max).max(2.0).ceil();
    let mut panels = Vec::new();
    let mut means = Vec::new();
    for (k, policy) in ["greedy", "behaviour"].iter().enumerate() {
        let runs: Vec<&Vec<Sample>> = trajectories
            .iter()
            .filter(|(p, _)| p == policy)
            .map(|(_, s)| s)
            .collect();
        if runs.is_empty() {
            continue;
        }
        let successes = summary
            .runs
            .iter()
            .filter(|r| r.policy == *policy && r.success)
            .count();
        let mut curves = vec![Curve {
            points: circle(summary.radius),
            color: RGBColor(160, 160, 160),
            width: 1,
            label: format!("within {} m of the {}", summary.radius, summary.goal),
        }];
        for (i, s) in runs.iter().enumerate() {
            curves.push(Curve {
                points: s.iter().map(|s| (s.pose.x, s.pose.y)).collect(),
                color: PALETTE[i % PALETTE.len()],
                width: 2,
                label: String::new(),
            });
        }
        let name = if *policy == "greedy" {
            format!("greedy policy of `{}`", summary.demon)
        } else {
            "the behaviour it learned from".to_owned()
        };
        panels.push(Panel {
            title: format!(
                "{}: {name}, {successes} of {} episodes reach the {} and stay",
                scenario.name,
                runs.len(),
                summary.goal
            ),
            x_label: "x (m)",
            y_label: "y (m)",
            curves,
            y_range: (0.0, extent),
            x_from_zero: true,
            x_range: Some((0.0, extent)),
        });
        let n = runs.iter().map(|s| s.len()).min().unwrap_or(0);
        let mean: Vec<(f64, f64)> = (0..n)
            .map(|t| {
                let v = runs.iter().map(|s| s[t].cumulant).sum::<f64>() / runs.len() as f64;
                let time = runs[0][t].time - runs[0][0].time;
                (time, v)
            })
            .collect();
        means.push(Curve {
            points: mean,
            color: if k == 0 { PALETTE[0] } else { PALETTE[1] },
            width: 2,
            label: name,
        });
    }
    let (lo, hi) = means
        .iter()
        .flat_map(|c| c.points.iter().map(|p| p.1))
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        });
    if lo.is_finite() && hi.is_finite() {
        let pad = ((hi - lo) * 0.05).max(1e-9);
        panels.push(Panel {
            title: format!(
                "cumulant of `{}`, averaged over the episodes",
                summary.demon
            ),
            x_label: "time in the episode (s)",
            y_label: "cumulant",
            curves: means,
            y_range: (lo - pad, hi + pad),
            x_from_zero: true,
            x_range: None,
        });
    }
    draw(&panels, path)
}

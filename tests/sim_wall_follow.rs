//! The thesis's right-hand wall follower (§5.3, nexting) drives the simulated
//! Critterbot, noise, wheel spread and the overheating cut-out all on, around the pen for 30
//! simulated minutes (18 000 steps of 100 ms) without getting stuck. On the robot a circuit
//! took about 40 s, longer when the motors overheated (about every 8 min, for about 7 min).

use std::f64::consts::{PI, TAU};
use std::time::Instant;

use horde_twin::robot::{Command, Robot};
use horde_twin::scenario::WallFollower;
use horde_twin::scenario::policies::WallFollowerPolicy;
use horde_twin::sim::{SimConfig, SimCritterbot};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

#[test]
fn the_wall_follower_circles_the_pen_for_30_minutes_without_getting_stuck() {
    let mut bot = SimCritterbot::in_rlai_pen(SimConfig::with_seed(2015)).unwrap();
    let follower = WallFollowerPolicy::new(
        WallFollower::critterbot_right_hand(bot.legend(), bot.actions()).unwrap(),
        bot.actions().len(),
    );
    let mut rng = ChaCha8Rng::seed_from_u64(2015);
    let steps = 18_000;

    // Progress around the pen: the unwrapped angle of the robot about the pen's centre
    // (counter-clockwise, as a right-hand wall follower goes).
    let around = |bot: &SimCritterbot| {
        let p = bot.pose();
        (p.y - 1.0).atan2(p.x - 1.0)
    };
    let mut last_angle = around(&bot);
    let mut progress = 0.0;
    let mut circuits: Vec<(f64, bool)> = Vec::new(); // (end time, overheated during it)
    let mut circuit_start = 0.0;
    let mut overheated_in_circuit = false;
    let mut shutdowns: Vec<(f64, f64)> = Vec::new();
    // The longest stretch with the drives on and less than a quarter circuit of progress.
    let mut stall_from = (0.0, 0.0);
    let mut longest_stall: f64 = 0.0;
    let mut far_from_walls = 0;

    let started = Instant::now();
    let mut obs = bot.observe().unwrap();
    for _ in 0..steps {
        let (a, _) = follower.act(&obs, &mut rng);
        obs = bot.step(&Command::Discrete(a)).unwrap();
        let t = obs.time;

        let angle = around(&bot);
        progress += (angle - last_angle + PI).rem_euclid(TAU) - PI;
        last_angle = angle;

        if bot.overheated() {
            overheated_in_circuit = true;
            match shutdowns.last_mut() {
                Some((_, end)) if *end >= t - 0.15 => *end = t,
                _ => shutdowns.push((t, t)),
            }
            stall_from = (t, progress);
        } else if progress - stall_from.1 >= PI / 2.0 {
            stall_from = (t, progress);
        } else {
            longest_stall = longest_stall.max(t - stall_from.0);
        }
        if progress >= TAU * (circuits.len() + 1) as f64 {
            circuits.push((t - circuit_start, overheated_in_circuit));
            circuit_start = t;
            overheated_in_circuit = bot.overheated();
        }
        let p = bot.pose();
        if p.x.min(p.y).min(2.0 - p.x).min(2.0 - p.y) > 0.16 + 0.5 {
            far_from_walls += 1;
        }
    }
    let wall_clock = started.elapsed();

    let mean = |c: &[f64]| c.iter().sum::<f64>() / c.len() as f64;
    let clean: Vec<f64> = circuits.iter().filter(|c| !c.1).map(|c| c.0).collect();
    let all: Vec<f64> = circuits.iter().map(|c| c.0).collect();
    println!(
        "30 simulated minutes in {:.2} s of wall time ({:.0}× real time)",
        wall_clock.as_secs_f64(),
        1800.0 / wall_clock.as_secs_f64()
    );
    println!(
        "{} circuits; mean circuit {:.1} s without a shutdown ({} of them; the robot: ~40 s), {:.1} s over all",
        circuits.len(),
        mean(&clean),
        clean.len(),
        mean(&all)
    );
    println!(
        "overheating shutdowns (start, length): {:?}",
        shutdowns
            .iter()
            .map(|(a, b)| (
                format!("{:.1} min", a / 60.0),
                format!("{:.1} min", (b - a) / 60.0)
            ))
            .collect::<Vec<_>>()
    );
    println!(
        "longest stretch with the drives on and under a quarter circuit of progress: {longest_stall:.1} s; \
         {:.1} % of the time more than 0.5 m from every wall",
        100.0 * far_from_walls as f64 / steps as f64
    );

    assert!(circuits.len() >= 12, "{} circuits", circuits.len());
    assert!(clean.len() >= 10);
    let m = mean(&clean);
    assert!((25.0..90.0).contains(&m), "mean circuit {m} s");
    assert!(longest_stall < 60.0, "stuck for {longest_stall} s");
    assert!(far_from_walls * 20 < steps, "strays from the wall");
    // The motors overheat under the wall follower's load, and come back.
    assert!(!shutdowns.is_empty(), "no overheating in 30 min");
    for &(start, end) in &shutdowns {
        if end < 1799.0 {
            let minutes = (end - start) / 60.0;
            assert!((5.0..9.0).contains(&minutes), "a shutdown of {minutes} min");
        }
    }
}

//! The demo log of `scenarios/data/replay-demo.csv`: a small, deterministic recording of a toy
//! robot, so that a replay scenario runs without a simulator and every number it gives can be
//! reproduced (`horde demo-log`, and the test that checks the committed file against it).
//!
//! The toy robot drives back and forth in a 2 m corridor with a lamp at the far end
//! (`forward`, `backward`, `stop`; a random behaviour that repeats its last action with
//! probability 0.9, as the thesis's §8.4.1 behaviour with a longer persistence). It never sees
//! its position, only sensors that depend on it: two light sensors (towards and away from the
//! lamp, raw 10-bit counts), two IR distance sensors (front and back, raw bytes), its wheel
//! speed, motor current and temperature, and a bump flag. Readings are rounded like a robot's
//! raw counts, which keeps the file small.

use std::fmt::Write as _;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;

/// The seed and length of the committed demo log.
pub const DEMO_SEED: u64 = 2015;
pub const DEMO_TICKS: usize = 6000;

/// The control period of the demo robot, s.
pub const DEMO_PERIOD: f64 = 0.1;

/// The demo log's CSV text: `ticks + 1` rows (the last is the final observation, no action).
pub fn demo_log(ticks: usize, seed: u64) -> String {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let noise = |sd: f64, rng: &mut ChaCha8Rng| sd * rng.sample::<f64, _>(StandardNormal);
    let actions = ["forward", "backward", "stop"];
    let targets = [0.25, -0.25, 0.0];
    let persistence = 0.9;
    let length = 2.0;
    let (mut p, mut v, mut temp) = (0.3_f64, 0.0_f64, 25.0_f64);
    let mut previous: Option<usize> = None;
    let mut out = String::from(
        "time,Light0,Light1,IRDistance0,IRDistance1,MotorSpeed0,MotorCurrent0,MotorTemperature0,\
         Bump,action,mu\n",
    );
    let mut action = 0;
    for t in 0..=ticks {
        // The readings of the current state.
        let front = length - p;
        let pushing =
            (front <= 1e-9 && targets[action] > 0.0) || (p <= 1e-9 && targets[action] < 0.0);
        let light0 = 1023.0 / (1.0 + (front / 0.5).powi(2)) + 20.0 + noise(4.0, &mut rng);
        let light1 = 60.0 + 30.0 * (-front / 0.8).exp() + noise(3.0, &mut rng);
        let ir0 = 255.0 * (-front / 0.25).exp() + noise(2.0, &mut rng);
        let ir1 = 255.0 * (-p / 0.25).exp() + noise(2.0, &mut rng);
        let speed = v + noise(0.005, &mut rng);
        let current = 60.0
            + 900.0 * (targets[action] - v).abs()
            + if pushing { 700.0 } else { 0.0 }
            + 300.0 * v.abs()
            + noise(10.0, &mut rng);
        let clamp = |x: f64, lo: f64, hi: f64| x.clamp(lo, hi).round();
        let _ = write!(
            out,
            "{:.1},{},{},{},{},{:.3},{},{:.2},{}",
            t as f64 * DEMO_PERIOD,
            clamp(light0, 0.0, 1023.0),
            clamp(light1, 0.0, 1023.0),
            clamp(ir0, 0.0, 255.0),
            clamp(ir1, 0.0, 255.0),
            speed,
            clamp(current, 0.0, 2000.0),
            temp,
            u8::from(pushing),
        );
        if t == ticks {
            out.push_str(",,\n");
            break;
        }
        // The behaviour: repeat with probability `persistence`, else uniform.
        let k = actions.len() as f64;
        let repeat = previous.filter(|_| rng.random::<f64>() < persistence);
        action = repeat.unwrap_or_else(|| rng.random_range(0..actions.len()));
        let mu = match previous {
            Some(prev) if prev == action => persistence + (1.0 - persistence) / k,
            Some(_) => (1.0 - persistence) / k,
            None => 1.0 / k,
        };
        previous = Some(action);
        let _ = writeln!(out, ",{},{mu:?}", actions[action]);
        // The world: the wheel speed follows its target with a lag; the walls stop it.
        v += 0.4 * (targets[action] - v);
        p += v * DEMO_PERIOD;
        if p >= length {
            p = length;
            v = 0.0;
        } else if p <= 0.0 {
            p = 0.0;
            v = 0.0;
        }
        let load = 60.0 + 900.0 * (targets[action] - v).abs() + 300.0 * v.abs();
        temp += DEMO_PERIOD * (0.002 * load - 0.02 * (temp - 25.0));
    }
    out
}

//! Simulated seconds per wall-clock second for the Critterbot in its pen with every sensor on
//! (noise, wheel spread, thermal and battery models included), driven by the right-hand wall
//! follower: at the nexting experiment's 100 ms control period (20 physics steps and one full
//! observation per step) and at the 10 ms sensor cycle (an observation every 2 physics steps).
//! And the same for the Create, every sensor and its noise on, driven at random with
//! persistence 0.9 (it bumps into the walls now and then): at the UDE experiment's 30 ms control
//! period and at the 15 ms packet cycle.
//!
//! Run with `cargo bench --bench sim`; criterion's throughput, in "elements" per second, is
//! simulated seconds per wall second (the target is at least 500× real time on one core).

use std::hint::black_box;

use criterion::measurement::WallTime;
use criterion::{BenchmarkGroup, Criterion, Throughput, criterion_group, criterion_main};
use horde_twin::robot::{Command, Observation, Robot};
use horde_twin::scenario::WallFollower;
use horde_twin::scenario::policies::{RandomWithPersistence, WallFollowerPolicy};
use horde_twin::sim::{SimConfig, SimCreate, SimCritterbot};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// Simulated seconds per measured iteration.
const SIM_SECONDS: u64 = 10;

/// The simulated robots' configuration at control period `period`.
fn config(period: f64) -> SimConfig {
    SimConfig {
        control_period: period,
        ..SimConfig::with_seed(1)
    }
}

/// Measures `SIM_SECONDS` of `bot` at control period `period`, `policy` choosing each action.
fn simulated_seconds<R: Robot>(
    group: &mut BenchmarkGroup<'_, WallTime>,
    label: &str,
    period: f64,
    mut bot: R,
    mut policy: impl FnMut(&Observation, &mut ChaCha8Rng) -> usize,
) {
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let mut obs = bot.observe().expect("observes");
    let steps = (SIM_SECONDS as f64 / period).round() as usize;
    group.bench_function(label, |b| {
        b.iter(|| {
            for _ in 0..steps {
                let a = policy(&obs, &mut rng);
                obs = bot.step(&Command::Discrete(a)).expect("steps");
            }
            black_box(&obs);
        });
    });
}

fn bench(c: &mut Criterion) {
    let mut group = c.benchmark_group("critterbot, all sensors, simulated seconds");
    group.sample_size(20);
    group.throughput(Throughput::Elements(SIM_SECONDS));
    for (label, period) in [("100 ms control", 0.1), ("10 ms control", 0.01)] {
        let bot = SimCritterbot::in_rlai_pen(config(period)).expect("the bundled robot builds");
        let follower = WallFollowerPolicy::new(
            WallFollower::critterbot_right_hand(bot.legend(), bot.actions())
                .expect("the wall follower fits the Critterbot"),
            bot.actions().len(),
        );
        simulated_seconds(&mut group, label, period, bot, |obs, rng| {
            follower.act(obs, rng).0
        });
    }
    group.finish();

    let mut group = c.benchmark_group("create, all sensors, simulated seconds");
    group.sample_size(20);
    group.throughput(Throughput::Elements(SIM_SECONDS));
    for (label, period) in [("30 ms control", 0.03), ("15 ms control", 0.015)] {
        let bot = SimCreate::in_rlai_pen(config(period)).expect("the bundled robot builds");
        let mut behaviour = RandomWithPersistence::new((0..bot.actions().len()).collect(), 0.9);
        simulated_seconds(&mut group, label, period, bot, |_, rng| {
            behaviour.next(rng).0
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);

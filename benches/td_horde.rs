//! 2160 reference TD(λ) demons on nexting-shaped features (6065 features, 457 active, λ = 0.9,
//! α = 0.1/457, γ ∈ {0, 0.8, 0.95, 0.9875}): the thesis's 55 ms-per-step workload (SPEC §7).
//!
//! Run with `cargo bench --bench td_horde`; criterion prints the time per tick.

use criterion::{Criterion, criterion_group, criterion_main};
use horde_twin::horde::{
    Cumulant, DemonSet, LearnerKind, LearnerParams, Question, SparseVec, Step, StepSize,
    Termination,
};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

const N: usize = 6065;
const ACTIVE: usize = 457;
const DEMONS: usize = 2160;
const CHANNELS: usize = 53;

/// A bias plus 456 distinct random active features, as the Critterbot tile coder gives.
fn features(rng: &mut ChaCha8Rng) -> SparseVec {
    let mut active = vec![N - 1];
    while active.len() < ACTIVE {
        let i = rng.random_range(0..N - 1);
        if !active.contains(&i) {
            active.push(i);
        }
    }
    SparseVec::binary(N, active).unwrap()
}

fn nexting_horde() -> DemonSet {
    let mut set = DemonSet::new(N, 7);
    let params = LearnerParams::new(StepSize::PerActiveFeature(0.1), 0.9);
    let mut rng = ChaCha8Rng::seed_from_u64(0);
    for k in 0..DEMONS / 4 {
        for gamma in [0.0, 0.8, 0.95, 0.9875] {
            // 53 sensor cumulants, the rest random non-bias features (SPEC §6, nexting).
            let cumulant = if k < CHANNELS {
                Cumulant::Channel(k)
            } else {
                Cumulant::Feature(rng.random_range(0..N - 1))
            };
            set.add(
                format!("demon {k} γ={gamma}"),
                Question::on_policy(cumulant, Termination::constant(gamma).unwrap()),
                LearnerKind::Td,
                &params,
            )
            .unwrap();
        }
    }
    set
}

fn bench(c: &mut Criterion) {
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let xs: Vec<SparseVec> = (0..32).map(|_| features(&mut rng)).collect();
    let obs: Vec<Vec<f64>> = (0..32)
        .map(|_| (0..CHANNELS).map(|_| rng.random_range(0.0..1.0)).collect())
        .collect();
    let mut set = nexting_horde();
    let mut t = 0;
    let mut group = c.benchmark_group("reference horde");
    group.sample_size(20);
    group.bench_function(
        "2160 TD(λ) demons, 6065 features, 457 active: one tick",
        |b| {
            b.iter(|| {
                let (now, next) = (t % 32, (t + 1) % 32);
                set.step(&Step {
                    x_t: &xs[now],
                    x_tp1: &xs[next],
                    obs_t: &obs[now],
                    obs_tp1: &obs[next],
                    a_t: 0,
                    mu_t: 1.0,
                })
                .unwrap();
                t += 1;
            })
        },
    );
    group.finish();
    assert_eq!(set.diverged().count(), 0);
}

criterion_group!(benches, bench);
criterion_main!(benches);

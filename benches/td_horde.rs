//! 2160 TD(λ) demons on nexting-shaped work (6065 features, 457 active, λ = 0.9,
//! α = 0.1/457, γ ∈ {0, 0.8, 0.95, 0.9875}): the thesis's 55 ms-per-step workload,
//! for the reference `DemonSet` and the fast Horde. The workload is `horde_twin::bench`'s, the
//! same as `horde bench` measures.
//!
//! Run with `cargo bench --bench td_horde`; criterion prints the time per tick.

use criterion::{Criterion, criterion_group, criterion_main};
use horde_twin::bench::{BenchHorde, Implementation, nexting_stream};
use horde_twin::horde::Step;

const DEMONS: usize = 2160;

fn bench(c: &mut Criterion) {
    let (tiles, ticks) = nexting_stream(3, 20001).expect("the nexting stream builds");
    let mut group = c.benchmark_group("nexting, 2160 TD(λ) demons, one tick");
    group.sample_size(20);
    for (label, implementation) in [
        ("reference", Implementation::Reference),
        ("fast", Implementation::Fast),
    ] {
        let mut horde =
            BenchHorde::nexting(implementation, DEMONS, tiles.n()).expect("demons build");
        let mut t = 0;
        group.bench_function(label, |b| {
            b.iter(|| {
                // The fast Horde needs a contiguous stream: wrap around by restarting it.
                if t + 1 == ticks.len() {
                    horde = BenchHorde::nexting(implementation, DEMONS, tiles.n())
                        .expect("demons build");
                    t = 0;
                }
                horde
                    .step(&Step {
                        x_t: &ticks[t].x,
                        x_tp1: &ticks[t + 1].x,
                        obs_t: &ticks[t].obs,
                        obs_tp1: &ticks[t + 1].obs,
                        a_t: ticks[t].action,
                        mu_t: 1.0 / 7.0,
                    })
                    .expect("a valid step");
                t += 1;
            })
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);

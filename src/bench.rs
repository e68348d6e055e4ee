//! Nexting-shaped workloads for `horde bench` and the criterion benchmarks (SPEC §6 nexting,
//! §7 figures to beat): the `critterbot-nexting` tile coding (6065 features, 457 active) of 53
//! channels that follow smooth random walks, and `demons` TD(λ) demons with λ = 0.9,
//! α = 0.1/457 and γ ∈ {0, 0.8, 0.95, 0.9875}, whose cumulants are the 53 channels and then
//! random non-bias features (the thesis's 2160 = (53 + 487) × 4).
//!
//! The stream is synthetic but shaped like the robot's: readings drift, so most tiles stay
//! active from one tick to the next, as they do when a robot moves at 10 Hz.

use std::time::Instant;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::horde::fast::FastHorde;
use crate::horde::features::{self, ChannelRange, FeatureFunction};
use crate::horde::{
    Cumulant, DemonSet, HordeError, LearnerKind, LearnerParams, Question, SparseVec, Step,
    StepSize, Termination,
};

/// The four nexting time scales (0.1, 0.5, 2 and 8 s at 10 Hz).
pub const NEXTING_GAMMAS: [f64; 4] = [0.0, 0.8, 0.95, 0.9875];

/// Which implementation to measure.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Implementation {
    /// [`DemonSet`] with the literal reference learners.
    Reference,
    /// [`FastHorde`].
    Fast,
}

/// One recorded tick of the synthetic stream.
#[derive(Clone, Debug)]
pub struct Tick {
    pub obs: Vec<f64>,
    pub x: SparseVec,
}

/// A synthetic nexting stream of `len` ticks.
pub fn nexting_stream(seed: u64, len: usize) -> Result<(FeatureFunction, Vec<Tick>), HordeError> {
    let channels: Vec<ChannelRange> = features::CRITTERBOT_CHANNELS
        .iter()
        .map(|c| ChannelRange::new(*c, 0.0, 1.0))
        .collect();
    let tiles = features::critterbot_nexting().build(&channels, &[])?;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut obs: Vec<f64> = (0..channels.len())
        .map(|_| rng.random_range(0.0..1.0))
        .collect();
    let mut ticks = Vec::with_capacity(len);
    for _ in 0..len {
        for o in obs.iter_mut() {
            *o = (*o + rng.random_range(-0.02..0.02)).clamp(0.0, 1.0);
        }
        let mut x = SparseVec::zeros(tiles.n());
        tiles.encode(&obs, &[], &mut x)?;
        ticks.push(Tick {
            obs: obs.clone(),
            x,
        });
    }
    Ok((tiles, ticks))
}

/// The nexting questions for `demons` demons (`demons / 4` cumulants × 4 γ).
pub fn nexting_questions(
    demons: usize,
    n: usize,
    channels: usize,
    seed: u64,
) -> Vec<(String, Question)> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut out = Vec::with_capacity(demons);
    let mut k = 0;
    while out.len() < demons {
        let (name, cumulant) = if k < channels {
            (
                features::CRITTERBOT_CHANNELS[k].to_owned(),
                Cumulant::Channel(k),
            )
        } else {
            // Random non-bias features (the bias is the last feature of the preset).
            let j = rng.random_range(0..n - 1);
            (format!("feature{j}"), Cumulant::Feature(j))
        };
        for gamma in NEXTING_GAMMAS {
            if out.len() == demons {
                break;
            }
            out.push((
                format!("{name}#{k} γ={gamma}"),
                Question::on_policy(
                    cumulant.clone(),
                    Termination::constant(gamma).expect("nexting γs are valid"),
                ),
            ));
        }
        k += 1;
    }
    out
}

/// The thesis's nexting learner parameters: λ = 0.9, α = 0.1/‖x‖₁.
pub fn nexting_params() -> LearnerParams {
    LearnerParams::new(StepSize::PerActiveFeature(0.1), 0.9)
}

/// Either implementation behind one interface, for measuring.
pub enum Horde {
    Reference(DemonSet),
    Fast(FastHorde),
}

impl Horde {
    /// `demons` nexting demons over `n` features.
    pub fn nexting(
        implementation: Implementation,
        demons: usize,
        n: usize,
    ) -> Result<Self, HordeError> {
        let params = nexting_params();
        let questions = nexting_questions(demons, n, features::CRITTERBOT_CHANNELS.len(), 7);
        Ok(match implementation {
            Implementation::Reference => {
                let mut set = DemonSet::new(n, 7);
                for (name, q) in questions {
                    set.add(name, q, LearnerKind::Td, &params)?;
                }
                Horde::Reference(set)
            }
            Implementation::Fast => {
                let mut set = FastHorde::new(n, 7);
                for (name, q) in questions {
                    set.add(name, q, LearnerKind::Td, &params)?;
                }
                Horde::Fast(set)
            }
        })
    }

    /// One tick.
    pub fn step(&mut self, step: &Step<'_>) -> Result<(), HordeError> {
        match self {
            Horde::Reference(set) => set.step(step),
            Horde::Fast(set) => set.step(step),
        }
    }

    /// The latest predictions.
    pub fn predictions(&self) -> Vec<f64> {
        match self {
            Horde::Reference(set) => set.predictions(),
            Horde::Fast(set) => set.predictions(),
        }
    }
}

/// What one measurement found.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Measurement {
    pub implementation: Implementation,
    pub demons: usize,
    pub ticks_measured: usize,
    /// Median wall time of one tick, in milliseconds.
    pub median_ms_per_tick: f64,
    /// `demons / median tick time`.
    pub demon_updates_per_second: f64,
    /// The process's peak resident memory (`VmHWM`), when the platform reports it.
    pub peak_rss_bytes: Option<u64>,
}

/// Measures `implementation` on `demons` nexting demons: `warmup` ticks, then ticks until at
/// least `min_ticks` and `min_seconds` are done (at most `max_ticks`); reports the median.
pub fn measure(
    implementation: Implementation,
    demons: usize,
    warmup: usize,
    min_ticks: usize,
    max_ticks: usize,
    min_seconds: f64,
) -> Result<Measurement, HordeError> {
    let stream_len = warmup + max_ticks + 1;
    let (tiles, ticks) = nexting_stream(3, stream_len)?;
    let mut horde = Horde::nexting(implementation, demons, tiles.n())?;
    let step = |t: usize| Step {
        x_t: &ticks[t].x,
        x_tp1: &ticks[t + 1].x,
        obs_t: &ticks[t].obs,
        obs_tp1: &ticks[t + 1].obs,
        a_t: 0,
        mu_t: 1.0,
    };
    for t in 0..warmup {
        horde.step(&step(t))?;
    }
    let mut times = Vec::new();
    let started = Instant::now();
    let mut t = warmup;
    while t < warmup + max_ticks
        && (times.len() < min_ticks || started.elapsed().as_secs_f64() < min_seconds)
    {
        let tick_start = Instant::now();
        horde.step(&step(t))?;
        times.push(tick_start.elapsed().as_secs_f64());
        t += 1;
    }
    let median = median(&mut times);
    Ok(Measurement {
        implementation,
        demons,
        ticks_measured: times.len(),
        median_ms_per_tick: median * 1e3,
        demon_updates_per_second: demons as f64 / median,
        peak_rss_bytes: peak_rss_bytes(),
    })
}

/// The median of `values` (sorted in place).
pub fn median(values: &mut [f64]) -> f64 {
    values.sort_by(f64::total_cmp);
    let n = values.len();
    if n == 0 {
        f64::NAN
    } else if n % 2 == 1 {
        values[n / 2]
    } else {
        0.5 * (values[n / 2 - 1] + values[n / 2])
    }
}

/// Peak resident memory of this process (Linux `VmHWM`), in bytes.
pub fn peak_rss_bytes() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib * 1024)
}

/// Measured memory bandwidth, in bytes per second, of the access pattern of a fast-Horde tick:
/// every thread reads and writes back rows of 256 bytes at random places of a large `f32`
/// array (`bytes` in all; much larger than the caches). Reports read + write bytes.
pub fn memory_bandwidth(bytes: usize, seconds: f64) -> f64 {
    use rayon::prelude::*;
    const ROW: usize = 64;
    let rows = (bytes / 4 / ROW).max(1);
    let mut data = vec![1.0f32; rows * ROW];
    let threads = rayon::current_num_threads();
    let chunk = rows.div_ceil(threads) * ROW;
    let started = Instant::now();
    let mut moved = 0usize;
    while started.elapsed().as_secs_f64() < seconds {
        moved += data
            .par_chunks_mut(chunk)
            .enumerate()
            .map(|(k, part)| {
                let mut rng = ChaCha8Rng::seed_from_u64(k as u64);
                let part_rows = part.len() / ROW;
                let touches = part_rows / 4;
                for _ in 0..touches {
                    let r = rng.random_range(0..part_rows);
                    for v in &mut part[r * ROW..(r + 1) * ROW] {
                        *v = *v * 0.999 + 0.001;
                    }
                }
                touches * ROW * 4 * 2
            })
            .sum::<usize>();
    }
    moved as f64 / started.elapsed().as_secs_f64()
}

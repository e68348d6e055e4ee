//! Property tests of the tile coder (`horde::features`) over random specs and readings.

use horde_twin::horde::SparseVec;
use horde_twin::horde::features::{
    ChannelRange, FeatureFunction, FeatureSpec, TilingGroup, critterbot_nexting,
};
use horde_twin::robot::critterbot_legend;
use proptest::prelude::*;

/// The names of the Critterbot's channels, as its legend gives them.
fn critterbot_names() -> Vec<String> {
    critterbot_legend().names().map(String::from).collect()
}

/// A random legend: 1–5 channels with ranges of widths from 10⁻³ to 10³ anywhere in ±100.
fn legend() -> impl Strategy<Value = Vec<ChannelRange>> {
    prop::collection::vec((-100.0f64..100.0, -3.0f64..3.0), 1..=5).prop_map(|ranges| {
        ranges
            .into_iter()
            .enumerate()
            .map(|(i, (min, log_width))| {
                ChannelRange::new(format!("c{i}"), min, min + 10f64.powf(log_width))
            })
            .collect()
    })
}

/// A random spec of tile-coded groups over `channels` channels: 1–5 groups of 1–3 inputs (an
/// input may repeat), 1–10 intervals, 1–8 tilings, with or without a bias.
fn spec(channels: usize) -> impl Strategy<Value = FeatureSpec> {
    let group = (
        prop::collection::vec(0..channels, 1..=3),
        1usize..=10,
        1usize..=8,
    )
        .prop_map(|(inputs, intervals, tilings)| {
            TilingGroup::new(inputs.iter().map(|i| format!("c{i}")), intervals, tilings)
        });
    (prop::collection::vec(group, 1..=5), any::<bool>()).prop_map(|(groups, bias)| FeatureSpec {
        groups,
        pass_through: vec![],
        bias,
    })
}

/// A legend, a spec over it, and readings as fractions `u` of each channel's range (some far
/// outside `[0, 1]`, some exactly on the ends).
fn case() -> impl Strategy<Value = (Vec<ChannelRange>, FeatureSpec, Vec<f64>)> {
    legend().prop_flat_map(|legend| {
        let n = legend.len();
        let fraction = prop_oneof![
            6 => -0.25f64..1.25,
            1 => Just(0.0),
            1 => Just(1.0),
            1 => -1e6f64..1e6,
        ];
        (
            Just(legend),
            spec(n),
            prop::collection::vec(fraction, n..=n),
        )
    })
}

fn reading(range: &ChannelRange, fraction: f64) -> f64 {
    range.min + fraction * (range.max - range.min)
}

fn encode(f: &FeatureFunction, readings: &[f64]) -> SparseVec {
    let mut out = SparseVec::zeros(0);
    f.encode(readings, &[], &mut out).expect("finite readings");
    out
}

/// One group's block, computed from the spec by the documented layout.
struct Block {
    first: usize,
    tiles_per_tiling: usize,
    tilings: usize,
    dims: usize,
}

fn blocks(spec: &FeatureSpec) -> Vec<Block> {
    let mut first = 0;
    spec.groups
        .iter()
        .map(|g| {
            let tiles_per_tiling = g.intervals.pow(g.inputs.len() as u32);
            let block = Block {
                first,
                tiles_per_tiling,
                tilings: g.tilings,
                dims: g.inputs.len(),
            };
            first += tiles_per_tiling * g.tilings;
            block
        })
        .collect()
}

/// The active index of each tiling of `block`, checking that each tiling has exactly one.
fn active_tiles(x: &SparseVec, block: &Block) -> Result<Vec<u32>, TestCaseError> {
    (0..block.tilings)
        .map(|k| {
            let start = block.first + k * block.tiles_per_tiling;
            let end = start + block.tiles_per_tiling;
            let inside: Vec<u32> = x
                .indices()
                .iter()
                .copied()
                .filter(|&i| (start..end).contains(&(i as usize)))
                .collect();
            prop_assert_eq!(inside.len(), 1, "tiling {} holds {:?}", k, inside);
            Ok(inside[0])
        })
        .collect()
}

fn check_sorted_below_n(x: &SparseVec, n: usize) -> Result<(), TestCaseError> {
    prop_assert_eq!(x.len(), n);
    prop_assert!(
        x.indices().windows(2).all(|w| w[0] < w[1]),
        "{:?}",
        x.indices()
    );
    prop_assert!(x.indices().iter().all(|&i| (i as usize) < n));
    Ok(())
}

proptest! {
    /// Layout, one active tile per tiling, sorted unique indices below n, nnz = active_count.
    #[test]
    fn one_active_tile_per_tiling((legend, spec, fractions) in case()) {
        let f = spec.build(&legend, &[]).unwrap();
        let blocks = blocks(&spec);
        let tiles: usize = blocks.iter().map(|b| b.tiles_per_tiling * b.tilings).sum();
        prop_assert_eq!(f.n(), tiles + usize::from(spec.bias));
        let tilings: usize = blocks.iter().map(|b| b.tilings).sum();
        prop_assert_eq!(f.active_count(), Some(tilings + usize::from(spec.bias)));

        let readings: Vec<f64> =
            legend.iter().zip(&fractions).map(|(r, &u)| reading(r, u)).collect();
        let x = encode(&f, &readings);
        check_sorted_below_n(&x, f.n())?;
        prop_assert_eq!(Some(x.nnz()), f.active_count());
        prop_assert!(x.values().iter().all(|&v| v == 1.0));
        for block in &blocks {
            active_tiles(&x, block)?;
        }
        if spec.bias {
            prop_assert_eq!(x.indices().last().copied(), Some(f.n() as u32 - 1));
        }
        for &i in x.indices() {
            prop_assert!(f.describe(i as usize).is_some());
        }
        prop_assert!(f.describe(f.n()).is_none());
    }

    /// Nearby readings share tiles. Let a *cell* of a channel be `1 / (intervals · tilings)` of
    /// its range for the finest group that reads it (the distance between the tile boundaries of
    /// successive tilings). If two readings differ by less than half a cell on every channel,
    /// then in each group of `tilings` tilings over `dims` inputs, at most `dims` tilings have
    /// different active tiles: the two share at least `tilings − dims` of the group's tiles
    /// (`tilings − 1` for a 1-D group), because along each input they cross at most one tile
    /// boundary, which belongs to one tiling.
    #[test]
    fn nearby_readings_share_tiles(
        (legend, spec, fractions) in case(),
        nudges in prop::collection::vec(-0.49f64..0.49, 5),
    ) {
        let f = spec.build(&legend, &[]).unwrap();
        let mut finest = vec![1usize; legend.len()];
        for g in &spec.groups {
            for name in &g.inputs {
                let c: usize = name[1..].parse().unwrap();
                finest[c] = finest[c].max(g.intervals * g.tilings);
            }
        }
        let a: Vec<f64> = legend.iter().zip(&fractions).map(|(r, &u)| reading(r, u)).collect();
        let b: Vec<f64> = a
            .iter()
            .zip(&legend)
            .zip(&finest)
            .zip(&nudges)
            .map(|(((&x, r), &cells), &nudge)| x + nudge * (r.max - r.min) / cells as f64)
            .collect();
        let (xa, xb) = (encode(&f, &a), encode(&f, &b));
        for (g, block) in blocks(&spec).iter().enumerate() {
            let (ta, tb) = (active_tiles(&xa, block)?, active_tiles(&xb, block)?);
            let differing = ta.iter().zip(&tb).filter(|(p, q)| p != q).count();
            prop_assert!(
                differing <= block.dims,
                "group {} ({} dims): {} of {} tilings differ between {:?} and {:?}",
                g, block.dims, differing, block.tilings, a, b
            );
        }
    }

    /// Readings outside a channel's range encode like the nearest end of the range.
    #[test]
    fn readings_are_clamped((legend, spec, fractions) in case()) {
        let f = spec.build(&legend, &[]).unwrap();
        let readings: Vec<f64> =
            legend.iter().zip(&fractions).map(|(r, &u)| reading(r, u)).collect();
        let clamped: Vec<f64> =
            readings.iter().zip(&legend).map(|(&x, r)| x.clamp(r.min, r.max)).collect();
        prop_assert_eq!(encode(&f, &readings), encode(&f, &clamped));
        let far_above: Vec<f64> = legend.iter().map(|r| r.max + 1e9 * (r.max - r.min)).collect();
        let maxima: Vec<f64> = legend.iter().map(|r| r.max).collect();
        prop_assert_eq!(encode(&f, &far_above), encode(&f, &maxima));
        let far_below: Vec<f64> = legend.iter().map(|r| r.min - 1e9).collect();
        let minima: Vec<f64> = legend.iter().map(|r| r.min).collect();
        prop_assert_eq!(encode(&f, &far_below), encode(&f, &minima));
    }

    /// The nexting preset over the Critterbot's 56 channels, with any ranges and any readings
    /// (in range or not): n = 6065 with exactly 457 active features.
    #[test]
    fn nexting_preset_has_457_active_of_6065(
        ranges in prop::collection::vec((-1e4f64..1e4, -3.0f64..4.0), 56),
        fractions in prop::collection::vec(
            prop_oneof![4 => -0.5f64..1.5, 1 => Just(1.0), 1 => -1e8f64..1e8],
            56,
        ),
    ) {
        let legend: Vec<ChannelRange> = critterbot_names()
            .into_iter()
            .zip(&ranges)
            .map(|(name, &(min, log_width))| {
                ChannelRange::new(name, min, min + 10f64.powf(log_width))
            })
            .collect();
        let f = critterbot_nexting().build(&legend, &[]).unwrap();
        prop_assert_eq!(f.n(), 6065);
        prop_assert_eq!(f.active_count(), Some(457));
        let readings: Vec<f64> =
            legend.iter().zip(&fractions).map(|(r, &u)| reading(r, u)).collect();
        let x = encode(&f, &readings);
        check_sorted_below_n(&x, 6065)?;
        prop_assert_eq!(x.nnz(), 457);
        prop_assert_eq!(x.l1_norm(), 457.0);
    }
}

/// The preset finds its channels by name, wherever they sit in the robot's legend.
#[test]
fn nexting_preset_resolves_names_in_any_order() {
    let mut names = critterbot_names();
    names.reverse();
    names.insert(7, "Microphone".to_owned());
    let legend: Vec<ChannelRange> = names
        .iter()
        .map(|n| ChannelRange::new(n.as_str(), 0.0, 100.0))
        .collect();
    let f = critterbot_nexting().build(&legend, &[]).unwrap();
    let mut readings = vec![50.0; legend.len()];
    readings[7] = f64::NAN; // not read by the preset
    let x = encode(&f, &readings);
    assert_eq!((x.len(), x.nnz()), (6065, 457));
}

/// Every channel the nexting preset reads is one of the Critterbot's; of the legend's first 53
/// (the nexting experiment's, thesis Table 5.1) only `Thermal4`–`Thermal7` are not tile-coded.
#[test]
fn nexting_preset_reads_the_critterbots_channels() {
    let names = critterbot_names();
    let mut unused: Vec<&str> = names[..53].iter().map(String::as_str).collect();
    for name in critterbot_nexting().groups.iter().flat_map(|g| &g.inputs) {
        assert!(names.contains(name), "{name}");
        unused.retain(|c| c != name);
    }
    assert_eq!(unused, ["Thermal4", "Thermal5", "Thermal6", "Thermal7"]);
}

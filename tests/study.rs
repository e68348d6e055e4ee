//! The sweep engine and the GTD(λ) study of thesis chapter 7.
//!
//! * Sharding: shards 1/3, 2/3 and 3/3 merged give the files of the unsharded run byte for
//!   byte, and a merge refuses missing, repeated or foreign cells.
//! * The quick study (the thesis's grids thinned, fewer runs) reproduces the thesis's qualitative
//!   results, each asserted on the numbers of the run the test has just made.

mod common;

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use horde_twin::study::{self, ChainChoice, GtdStudyConfig, Shard, Silent, StudyError, Summary};

use common::{code, horde, stderr};

/// A study small enough to run four times in a second or two: every kind of cell, two values
/// of each parameter, two runs.
fn tiny() -> GtdStudyConfig {
    let mut c = GtdStudyConfig::quick();
    c.name = "tiny".into();
    c.chain.alphas = vec![0.01, 0.04];
    c.chain.alpha_hs = vec![0.01, 0.1];
    c.chain.runs = 2;
    c.chain.episodes = 20;
    c.chain.last_episodes = 5;
    c.chain.similarity_episodes = 10;
    c.baird.lambdas = vec![0.0, 0.9];
    c.baird.alphas = vec![0.0125, 0.05];
    c.baird.etas = vec![1.0, 3.375];
    c.baird.steps = 300;
    c.baird.runs = 2;
    c.baird.curve_points = 10;
    c
}

/// The names and bytes of the files of `dir`, sorted by name.
fn files(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut out: Vec<(String, Vec<u8>)> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| {
            let e = e.unwrap();
            (
                e.file_name().to_string_lossy().into_owned(),
                std::fs::read(e.path()).unwrap(),
            )
        })
        .collect();
    out.sort();
    out
}

#[test]
fn shards_merged_give_the_unsharded_results_byte_for_byte() {
    let tmp = tempfile::tempdir().unwrap();
    let whole = tmp.path().join("whole");
    let summary = study::run_gtd(tiny(), Shard::WHOLE, &whole, &Silent)
        .unwrap()
        .expect("the whole study has results");
    let shards: Vec<PathBuf> = (1..=3)
        .map(|i| {
            let dir = tmp.path().join(format!("shard-{i}"));
            let shard = Shard::new(i, 3).unwrap();
            assert!(
                study::run_gtd(tiny(), shard, &dir, &Silent)
                    .unwrap()
                    .is_none()
            );
            dir
        })
        .collect();
    // A shard holds its own cells only, and no results.
    let sizes: Vec<usize> = shards
        .iter()
        .map(|d| study::ShardRows::read(d).unwrap().len())
        .collect();
    let total = study::ShardRows::read(&whole).unwrap().len();
    assert_eq!(sizes.iter().sum::<usize>(), total);
    assert!(
        sizes.iter().all(|&n| n >= total / 3 && n <= total / 3 + 1),
        "{sizes:?}"
    );
    assert!(!shards[0].join(study::SUMMARY_FILE).exists());

    let merged = tmp.path().join("merged");
    // The order of the directories does not matter.
    let reversed: Vec<PathBuf> = shards.iter().rev().cloned().collect();
    let merged_summary = study::merge_gtd(&reversed, &merged).unwrap();
    assert_eq!(merged_summary, summary);
    let (a, b) = (files(&whole), files(&merged));
    let names: Vec<&str> = a.iter().map(|f| f.0.as_str()).collect();
    for expected in [
        "cells.jsonl",
        "manifest.json",
        "summary.json",
        "table_7_1.csv",
        "table_7_3.csv",
        "fig_7_4.png",
        "fig_7_6.png",
        "fig_7_7.png",
        "fig_7_7.csv",
    ] {
        assert!(
            names.contains(&expected),
            "{expected} missing from {names:?}"
        );
    }
    assert_eq!(names, b.iter().map(|f| f.0.as_str()).collect::<Vec<_>>());
    for (x, y) in a.iter().zip(&b) {
        assert!(
            x.1 == y.1,
            "{} differs between the whole and the merged run",
            x.0
        );
    }

    // Missing, repeated and foreign cells are refused, and so is a used output directory.
    let err = study::merge_gtd(&shards[..2], &tmp.path().join("m2")).unwrap_err();
    let StudyError::MissingCells {
        missing, total: t, ..
    } = err
    else {
        panic!("{err}")
    };
    assert_eq!((missing, t), (sizes[2], total));
    let twice = [shards.clone(), vec![shards[0].clone()]].concat();
    let err = study::merge_gtd(&twice, &tmp.path().join("m3")).unwrap_err();
    assert!(matches!(err, StudyError::DuplicateCell { .. }), "{err}");
    let mut other = tiny();
    other.seed += 1;
    let foreign = tmp.path().join("foreign");
    study::run_gtd(other, Shard::new(3, 3).unwrap(), &foreign, &Silent).unwrap();
    let mixed = [shards[0].clone(), shards[1].clone(), foreign];
    let err = study::merge_gtd(&mixed, &tmp.path().join("m4")).unwrap_err();
    assert!(matches!(err, StudyError::Mismatch { .. }), "{err}");
    let err = study::merge_gtd(&shards, &merged).unwrap_err();
    assert!(matches!(err, StudyError::OutputNotEmpty(_)), "{err}");
}

#[test]
fn bad_arguments_exit_2_with_the_reason() {
    let tmp = tempfile::tempdir().unwrap();
    let never = tmp.path().join("never");
    for shard in ["0/3", "4/3", "x"] {
        let o = horde(&[
            "study",
            "gtd",
            "--quick",
            "--shard",
            shard,
            "--out",
            never.to_str().unwrap(),
        ]);
        assert_eq!(code(&o), 2, "--shard {shard}");
        let stderr = stderr(&o);
        assert!(stderr.contains("i/N"), "{stderr}");
        assert!(!never.exists());
    }
    let merged = tmp.path().join("merged");
    let missing = tmp.path().join("no-such-shard");
    let o = horde(&[
        "study",
        "merge",
        "--out",
        merged.to_str().unwrap(),
        missing.to_str().unwrap(),
    ]);
    assert_eq!(code(&o), 2);
    let stderr = stderr(&o);
    assert!(
        stderr.contains("no-such-shard") && stderr.contains("manifest.json"),
        "{stderr}"
    );
    let mut bad = tiny();
    bad.chain.last_episodes = 0;
    assert!(matches!(
        study::GtdStudy::new(bad),
        Err(StudyError::InvalidConfig(_))
    ));
}

/// The quick study, run once for the tests below.
fn quick() -> &'static Summary {
    static SUMMARY: OnceLock<Summary> = OnceLock::new();
    SUMMARY.get_or_init(|| {
        let tmp = tempfile::tempdir().unwrap();
        let s = study::run_gtd(
            GtdStudyConfig::quick(),
            Shard::WHOLE,
            &tmp.path().join("q"),
            &Silent,
        )
        .unwrap()
        .unwrap();
        println!("{}", study::table(&s));
        s
    })
}

fn area(c: &Option<ChainChoice>) -> f64 {
    c.as_ref()
        .and_then(|c| c.rmspbe_mean_over_episodes)
        .expect("the variant has a finite learning curve")
}

fn last(c: &Option<ChainChoice>) -> f64 {
    c.as_ref()
        .and_then(|c| c.rmspbe_last_episodes)
        .expect("the variant has a finite RMSPBE")
}

/// The chain (thesis §7.1, Tables 7.1 and 7.3, Fig. 7.4), on the quick study's 30 runs of 200
/// episodes per cell:
///
/// * GTD(λ = 0.9) at its best (α, α_h) brings the exact RMSPBE over the last 50 episodes far
///   below that of `w = 0`: asserted ÷3 in every instance (measured ÷5.0, ÷15, ÷17, ÷5.5, ÷87).
/// * Thesis §7.1.4: "GTD(λ) with α_h = 0 produced the best learning curve in each of the five
///   problem instances", and the MSPBE-tuned variant "was at least as good … as the variant
///   that used h*". Asserted: the `α_h = 0` curve's mean over the 200 episodes is within 5 % of
///   the best of the four variants, and below the `h*` curve's in at least four instances;
///   the MSPBE-tuned RMSPBE over the last 50 episodes is within 5 % of the `h*` variant's or
///   below. So `h = h*` is *not* better than `α_h = 0` here: the correction term slows the
///   chain down even with the exact `h*`, as the thesis conjectured.
/// * Table 7.3: "In all problem instances tested, α_h > α produced the lowest
///   total-difference"; asserted α_h ≥ α (in two instances the quick grid's best has α_h = α).
/// * "The variant … tuned to optimize similarity was the slowest to learn in all five problem
///   instances": asserted its curve's mean is at least the `α_h = 0` curve's in every instance
///   and at least 1.2 times it in two or more.
#[test]
fn the_chain_reproduces_the_thesis_qualitatively() {
    let s = quick();
    let (mut zero_below_h_star, mut clearly_slower) = (0, 0);
    for c in &s.chain {
        let best = last(&c.mspbe_tuned);
        println!(
            "{}: RMSPBE {:.4} → {best:.4} (÷{:.1}); curve means: MSPBE-tuned {:.4}, similarity-tuned {:.4}, α_h = 0 {:.4}, h* {:.4}",
            c.instance,
            c.initial_rmspbe,
            c.initial_rmspbe / best,
            area(&c.mspbe_tuned),
            area(&c.similarity_tuned),
            area(&c.alpha_h_zero),
            area(&c.h_star)
        );
        assert!(best < c.initial_rmspbe / 3.0, "{}: {best}", c.instance);
        let areas = [
            area(&c.mspbe_tuned),
            area(&c.similarity_tuned),
            area(&c.alpha_h_zero),
            area(&c.h_star),
        ];
        let lowest = areas.iter().copied().fold(f64::INFINITY, f64::min);
        assert!(
            area(&c.alpha_h_zero) <= 1.05 * lowest,
            "{}: {areas:?}",
            c.instance
        );
        zero_below_h_star += usize::from(area(&c.alpha_h_zero) < area(&c.h_star));
        assert!(
            last(&c.mspbe_tuned) <= 1.05 * last(&c.h_star),
            "{}: MSPBE-tuned {} vs h* {}",
            c.instance,
            last(&c.mspbe_tuned),
            last(&c.h_star)
        );
        let sim = c.similarity_tuned.as_ref().unwrap();
        assert!(sim.alpha_h >= sim.alpha, "{}: {sim:?}", c.instance);
        assert!(
            area(&c.similarity_tuned) >= area(&c.alpha_h_zero),
            "{}",
            c.instance
        );
        clearly_slower += usize::from(area(&c.similarity_tuned) >= 1.2 * area(&c.alpha_h_zero));
    }
    assert!(zero_below_h_star >= 4, "{zero_below_h_star}");
    assert!(clearly_slower >= 2, "{clearly_slower}");
}

/// Baird's counterexample (thesis §7.2, Figs. 7.6 and 7.7), on the quick study's 10 runs of
/// 5000 steps per cell from `w₀ = (1,1,1,1,1,1,10,1)` (RMSPBE 8.22):
///
/// * "GTD(0) with α_h = 0 diverged, GTD(0) with learned h did not diverge, and GTD(0) with h*
///   performed best": GTD(0) with learned `h` at its best (α, η) ends every run below the
///   initial RMSPBE and on average below 1/100 of it (measured 0.010), its weights never grow
///   past 1.5 ‖w₀‖; with `h*` likewise, and a lower mean RMSPBE over the steps (measured 0.074
///   against 0.21); GTD(0) with `α_h = 0` and off-policy TD(0), the same steps, end every run
///   above the initial RMSPBE, on average more than 100 times (measured ×1400), and no α of the
///   sweep improves every run ("all values of α tested caused divergence").
/// * GTD(λ = 0.9) is unstable: at GTD(0)'s best (α, η) at least half its runs end worse than
///   they started (measured 7 of 10). Fig. 7.7: "the average RMSPBE … were worse for the two
///   values of λ larger than zero" and "the range of α and η values that did not cause
///   divergence appeared to become smaller": the best mean RMSPBE of the λ = 0.9 map is above
///   five times the λ = 0 map's (measured 2.55 against 0.21), and fewer of its cells improve
///   every run (measured 6 against 17 of 21).
#[test]
fn baird_reproduces_the_thesis_qualitatively() {
    let b = &quick().baird;
    let initial = b.initial_rmspbe;
    let learned = b.gtd0_learned_h.as_ref().unwrap();
    let h_star = b.gtd0_h_star.as_ref().unwrap();
    let zero = b.gtd0_alpha_h_zero.as_ref().unwrap();
    let td = b.off_policy_td0.as_ref().unwrap();
    let lambda_0_9 = b.gtd_lambda_0_9.as_ref().unwrap();
    for (name, v) in [("learned h", learned), ("h*", h_star)] {
        assert_eq!((v.diverged_runs, v.worse_runs), (0, 0), "{name}: {v:?}");
        assert!(v.final_rmspbe.unwrap() < initial / 100.0, "{name}: {v:?}");
        assert!(v.max_weight_growth.unwrap() < 1.5, "{name}: {v:?}");
    }
    assert!(h_star.mean_rmspbe.unwrap() < learned.mean_rmspbe.unwrap());
    for (name, v) in [("α_h = 0", zero), ("off-policy TD(0)", td)] {
        assert_eq!(v.worse_runs, b.runs, "{name}: {v:?}");
        assert!(
            v.final_rmspbe.is_none_or(|f| f > 100.0 * initial),
            "{name}: {v:?}"
        );
    }
    assert_eq!(zero.final_rmspbe, td.final_rmspbe);
    assert_eq!(b.alpha_h_zero_alphas_improved, 0);
    assert_eq!(b.off_policy_td0_alphas_improved, 0);
    assert!(2 * lambda_0_9.worse_runs >= b.runs, "{lambda_0_9:?}");
    let map = |lambda: f64| b.heat_maps.iter().find(|h| h.lambda == lambda).unwrap();
    let best = |lambda: f64| map(lambda).best.as_ref().unwrap().mean_rmspbe.unwrap();
    println!(
        "heat maps: best mean RMSPBE λ = 0 {:.4}, λ = 0.9 {:.4}; cells improved {} and {}",
        best(0.0),
        best(0.9),
        map(0.0).cells_improved,
        map(0.9).cells_improved
    );
    assert!(best(0.9) > 5.0 * best(0.0));
    assert!(map(0.9).cells_improved < map(0.0).cells_improved);
}

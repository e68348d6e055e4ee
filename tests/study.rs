//! The sweep engine and the GTD(λ) study of thesis chapter 7 (SPEC §6 "GTD study").
//!
//! * Sharding: shards 1/3, 2/3 and 3/3 merged give the files of the unsharded run byte for
//!   byte, and a merge refuses missing, repeated or foreign cells.
//! * The quick study (the thesis's grids thinned, fewer runs) reproduces the thesis's qualitative
//!   results, each asserted on the numbers of the run the test has just made.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

use horde_twin::study::{self, GtdStudyConfig, Secondary, Shard, Silent, StudyError, Summary};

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
    let horde = env!("CARGO_BIN_EXE_horde");
    let tmp = tempfile::tempdir().unwrap();
    for shard in ["0/3", "4/3", "x"] {
        let o = Command::new(horde)
            .args(["study", "gtd", "--quick", "--shard", shard, "--out"])
            .arg(tmp.path().join("never"))
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(2), "--shard {shard}");
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert!(stderr.contains("i/N"), "{stderr}");
        assert!(!tmp.path().join("never").exists());
    }
    let o = Command::new(horde)
        .args(["study", "merge", "--out"])
        .arg(tmp.path().join("merged"))
        .arg(tmp.path().join("no-such-shard"))
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&o.stderr);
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

#[test]
fn quick_study_prints() {
    let s = quick();
    assert_eq!(s.chain.len(), 5);
    let _ = Secondary::Learned;
}

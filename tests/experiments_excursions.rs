//! Thesis §8.4.1–8.4.2 ("off-policy many"): off-policy GTD(λ) demons on the simulated
//! Critterbot, measured on interspersed on-policy test excursions (the thesis's Algorithm 1),
//! and their RUPEE against the excursion error. Runs `scenarios/off-policy-many-ci.toml` as a
//! user does and checks what the run measured.

mod common;

use horde_twin::horde::features::{self, ChannelRange};
use horde_twin::horde::{
    Cumulant, Horde, LearnerKind, LearnerParams, Question, SparseVec, Step, StepSize, TargetPolicy,
    Termination,
};

use common::{code, horde, read_summary, root, run_into, stderr, stdout};

/// The CI run: 735 demons (5 constant-action policies × 49 sensors × γ ∈ {0, 0.5, 0.8}), random
/// behaviour with persistence 0.5 and test excursions. Checks the mechanics of Algorithm 1 on
/// the run (tests of 50 ticks, no learning outside the random behaviour, a score for every
/// demon tested), that the median demon explains a meaningful share of its returns' variance
/// on the excursions (the thesis's robot: 40 % after 6.7 h; the threshold is justified at
/// [`MEDIAN_NMSE_AT_MOST`]), and that each γ = 0.8 demon's final RUPEE_vec correlates
/// positively with its excursion RMSE across demons (§8.4.2).
#[test]
fn off_policy_many_ci_measures_off_policy_demons_on_test_excursions() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("off-policy-many-ci");
    let o = run_into("scenarios/off-policy-many-ci.toml", &out);
    println!("{}", stdout(&o));
    assert_eq!(code(&o), 0, "{}", stderr(&o));
    let summary = read_summary(&out);
    assert_eq!(summary["demons"], 735);
    assert_eq!(
        summary["fast_demons"], 735,
        "GTD(λ) demons stay on the fast path"
    );
    assert_eq!(summary["diverged"], 0);
    let e = &summary["excursions"];
    println!("{}", serde_json::to_string_pretty(e).unwrap());
    let ticks = summary["ticks"].as_u64().unwrap();
    let tests = e["tests"].as_u64().unwrap();
    let test_ticks = e["test_ticks"].as_u64().unwrap();
    let learned = e["learned_ticks"].as_u64().unwrap();
    let recovery = e["recovery_ticks"].as_u64().unwrap();
    assert_eq!(
        learned + test_ticks + recovery,
        ticks,
        "every tick is in one phase"
    );
    assert!(
        test_ticks <= 50 * tests && test_ticks > 50 * (tests - 1),
        "{tests} tests of 50 ticks, {test_ticks} test ticks"
    );
    assert!(recovery <= 20 * tests, "recoveries last at most 2 s");
    assert!(tests >= 40, "{tests} tests");
    assert_eq!(e["tested_demons"], 735);

    // The CSV has a row per demon, its returns counted.
    let csv = std::fs::read_to_string(out.join("excursions.csv")).unwrap();
    let rows: Vec<&str> = csv.lines().skip(1).collect();
    assert_eq!(rows.len(), 735);
    let returns: u64 = rows
        .iter()
        .map(|r| r.split(',').nth(5).unwrap().parse::<u64>().unwrap())
        .sum();
    assert!(returns >= 147 * (tests - 1), "147 demons scored per test");

    let all = &e["all"];
    let median = all["median_nmse"].as_f64().unwrap();
    let scored = all["scored_demons"].as_u64().unwrap();
    assert!(scored >= 600, "{scored} demons whose returns vary");
    assert!(
        median <= MEDIAN_NMSE_AT_MOST,
        "the median demon explains {:.0} % of its returns' variance on the excursions (at least \
         {:.0} % expected; the thesis: 40 %)",
        100.0 * (1.0 - median),
        100.0 * (1.0 - MEDIAN_NMSE_AT_MOST)
    );
    // The thesis found external sensors easier (52 % against 24 %); reported, not required.
    println!(
        "median NMSE: external sensors {}, internal {}",
        e["external"]["median_nmse"], e["internal"]["median_nmse"]
    );

    let rupee = &e["rupee_vs_rmse"];
    assert!(rupee["demons"].as_u64().unwrap() > 200, "{rupee}");
    let pearson = rupee["pearson"].as_f64().unwrap();
    let spearman = rupee["spearman"].as_f64().unwrap();
    assert!(
        pearson > RUPEE_CORRELATION_AT_LEAST && spearman > RUPEE_CORRELATION_AT_LEAST,
        "RUPEE against excursion RMSE: Pearson {pearson:.2}, Spearman {spearman:.2}"
    );
    for png in ["excursions.png", "rupee-rmse.png"] {
        assert!(out.join(png).metadata().unwrap().len() > 1000, "{png}");
    }
}

/// The CI run's median NMSE must be at most this: the median demon explains at least 15 % of
/// its returns' variance on the excursions. A demon that learned nothing scores 1 or more (1 for
/// the mean of its returns, more for anything else), and the thesis's robot reached 0.60 (40 %
/// explained) after 6.7 h. The CI run measured 0.74 (26 %) after 13 simulated minutes; the full
/// `off-policy-many.toml` measured 0.28 (72 %) after 6.6 h, and 0.55 after its first 4 minutes.
const MEDIAN_NMSE_AT_MOST: f64 = 0.85;
/// RUPEE against excursion RMSE, both divided by the cumulant's range, across the γ = 0.8
/// demons: the CI run measured Pearson 0.94 and Spearman 0.89, the full run 0.89 and 0.85. A
/// RUPEE that told nothing of a demon's accuracy would correlate about 0.
const RUPEE_CORRELATION_AT_LEAST: f64 = 0.5;

/// Learning with gaps (Algorithm 1's tests and recovery): the fast path restarts its traces
/// where the reference does, so after a gap both learn the same from the same transitions, and
/// during the gap neither learns while both predict with their frozen weights.
#[test]
fn a_gap_in_the_stream_is_learned_alike_on_both_paths() {
    let channels: Vec<ChannelRange> = (0..3)
        .map(|k| ChannelRange::new(format!("c{k}"), 0.0, 1.0))
        .collect();
    let spec = features::FeatureSpec {
        groups: (0..3)
            .map(|k| features::TilingGroup::new(vec![format!("c{k}")], 8, 4))
            .collect(),
        pass_through: Vec::new(),
        bias: true,
    };
    let tiles = spec.build(&channels, &[]).unwrap();
    let n = tiles.n();
    let params = LearnerParams::new(StepSize::PerActiveFeature(0.1), 0.9)
        .with_alpha_h(StepSize::PerActiveFeature(0.001));
    let build = |fast: bool| {
        let mut h = Horde::new(n, 3);
        h.set_fast(fast);
        h.set_gaps(true);
        for a in 0..3 {
            for gamma in [0.0, 0.8] {
                let id = h
                    .add(
                        format!("a{a}@{gamma}"),
                        Question {
                            cumulant: Cumulant::Channel(a),
                            termination: Termination::constant(gamma).unwrap(),
                            policy: TargetPolicy::Constant(a),
                        },
                        LearnerKind::Gtd,
                        &params,
                    )
                    .unwrap();
                h.monitor_rupee(id, StepSize::PerActiveFeature(0.5), 0.001)
                    .unwrap();
            }
        }
        h
    };
    let (mut fast, mut reference) = (build(true), build(false));
    let obs = |t: usize| -> Vec<f64> {
        (0..3)
            .map(|k| (0.5 + 0.45 * ((t as f64) * 0.07 * (k + 1) as f64).sin()).clamp(0.0, 1.0))
            .collect()
    };
    let x = |t: usize| {
        let mut x = SparseVec::zeros(n);
        tiles.encode(&obs(t), &[], &mut x).unwrap();
        x
    };
    // Learned ticks, except 120..170 (a "test") and 170..185 (a "recovery").
    let gap = |t: usize| (120..185).contains(&t);
    for t in 0..400 {
        let (x_t, x_tp1, o_t, o_tp1) = (x(t), x(t + 1), obs(t), obs(t + 1));
        let a_t = t * 7 % 3;
        for h in [&mut fast, &mut reference] {
            if gap(t) {
                let before = h.predictions();
                h.restart_at(&x_tp1, &o_tp1).unwrap();
                if t == 150 {
                    let rupee: Vec<_> = (0..h.len())
                        .map(|k| h.rupee(horde_twin::horde::DemonId(k)))
                        .collect();
                    h.restart_at(&x_tp1, &o_tp1).unwrap();
                    let again: Vec<_> = (0..h.len())
                        .map(|k| h.rupee(horde_twin::horde::DemonId(k)))
                        .collect();
                    assert_eq!(rupee, again, "RUPEE is not updated in a gap");
                }
                assert_eq!(before.len(), h.len());
            } else {
                h.step(&Step {
                    x_t: &x_t,
                    x_tp1: &x_tp1,
                    obs_t: &o_t,
                    obs_tp1: &o_tp1,
                    a_t,
                    mu_t: 1.0 / 3.0,
                })
                .unwrap();
            }
        }
        let (pf, pr) = (fast.predictions(), reference.predictions());
        for (k, (f, r)) in pf.iter().zip(&pr).enumerate() {
            assert!(
                (f - r).abs() <= 1e-4 * (1.0 + r.abs()),
                "tick {t}, demon {k}: fast {f}, reference {r}"
            );
        }
        for k in 0..fast.len() {
            let id = horde_twin::horde::DemonId(k);
            let (f, r) = (fast.rupee(id).unwrap(), reference.rupee(id).unwrap());
            assert!(
                (f - r).abs() <= 1e-3 * (1.0 + r.abs()),
                "tick {t}, demon {k}: RUPEE fast {f}, reference {r}"
            );
        }
    }
    assert!(fast.is_fast(horde_twin::horde::DemonId(0)));
    // The predictions are not all zero: something was learned.
    assert!(fast.predictions().iter().any(|p| p.abs() > 0.05));
}

/// Bad `[behaviour.excursions]` values are refused before anything runs: exit code 2 and a
/// `file:line:col` message that names the key and what is allowed.
#[test]
fn bad_excursion_settings_are_refused_with_their_position() {
    let good = std::fs::read_to_string(root().join("scenarios/off-policy-many-ci.toml")).unwrap();
    let tmp = tempfile::tempdir().unwrap();
    let cases = [
        (
            "probability = 0.04",
            "probability = 1.5",
            "`probability` = 1.5",
            "(0, 1]",
        ),
        (
            "ticks = 50 ",
            "ticks = 0 ",
            "`ticks` = 0",
            "at least 1 tick",
        ),
        (
            "recovery_seconds = 2.0",
            "recovery = [{ channel = \"IRDistance99\", action = \"backward\" }]",
            "IRDistance99",
            "channels are",
        ),
        (
            "probability = 0.04",
            "probabilty = 0.04",
            "probabilty",
            "expected one of",
        ),
        (
            "kind = \"excursions\"",
            "kind = \"random\"",
            "`excursions` does not apply",
            "`persistence`, `actions`",
        ),
    ];
    for (k, (from, to, names, allowed)) in cases.into_iter().enumerate() {
        assert!(good.contains(from), "{from}");
        let text = good.replacen(from, to, 1);
        // The last case's error points at the table it refuses.
        let at = if k == 4 {
            "[behaviour.excursions]"
        } else {
            to.trim()
        };
        let line = text.lines().position(|l| l.contains(at)).unwrap() + 1;
        let path = tmp.path().join(format!("bad-{k}.toml"));
        std::fs::write(&path, &text).unwrap();
        let o = horde(&["check", path.to_str().unwrap()]);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{to}: {err}");
        assert!(
            err.contains(&format!("bad-{k}.toml:{line}:")),
            "{to}: line {line} expected: {err}"
        );
        assert!(err.contains(names) && err.contains(allowed), "{to}: {err}");
    }
}

//! Parameter studies on the small MDPs of [`horde::mdp`](horde_core::mdp): a sweep engine
//! ([`sweep`]) and the GTD(λ) study of thesis chapter 7 built on it.
//!
//! A study is a grid of cells, each run independently (rayon runs them in parallel) and
//! reproducibly (every run's seed is fixed by the configuration). `--shard i/N` runs one part of
//! the grid, so that a cluster scheduler can spread a study over many machines; [`merge_gtd`]
//! checks that the parts cover every cell once and gives the results an unsharded run gives,
//! byte for byte.
//!
//! A finished study directory holds:
//!
//! | file | what |
//! |---|---|
//! | `manifest.json`, `cells.jsonl` | the configuration and one row per cell (the merge's input) |
//! | `sweep_chain.csv`, `sweep_baird.csv` | every cell's numbers, one line each |
//! | `table_7_1.csv`, `table_7_3.csv` | the best `(α, α_h)` per chain instance, by RMSPBE and by similarity |
//! | `fig_7_4.csv`, `fig_7_4.png` | chain learning curves of the four `h` variants |
//! | `fig_7_6.csv`, `fig_7_6.png` | Baird learning curves |
//! | `fig_7_7.csv`, `fig_7_7.png` | Baird heat maps of the mean RMSPBE over α × η, per λ |
//! | `summary.json` | the headline numbers by name ([`Summary`]) |
//!
//! This module uses the learning core as a library; the core knows nothing of it.

mod error;
mod figures;
mod gtd;
mod objective;
mod report;
pub mod sweep;

use std::fs;
use std::path::{Path, PathBuf};

use serde::Serialize;

pub use error::StudyError;
pub use gtd::{
    BairdConfig, BairdLearner, BairdRow, ChainConfig, ChainRow, GtdCell, GtdRow, GtdStudy,
    GtdStudyConfig, Secondary, THESIS_BAIRD_H_STAR_ALPHA, THESIS_BAIRD_LEARNED_H, THESIS_TABLE_7_1,
    THESIS_TABLE_7_3, curve_steps,
};
pub use report::{
    Analysis, BairdChoice, BairdSummary, ChainChoice, ChainInstanceSummary, Curve, HeatMap,
    HeatMapSummary, Summary, ThesisBairdStepSizes, ThesisStepSizes, analyse, table,
};
pub use sweep::{Shard, ShardRows, Silent, Sweep, SweepProgress};

/// The file of the headline numbers.
pub const SUMMARY_FILE: &str = "summary.json";

/// Refuses an output directory that already holds files, and creates it.
fn prepare_out(out: &Path) -> Result<(), StudyError> {
    if let Ok(mut entries) = fs::read_dir(out)
        && entries.next().is_some()
    {
        return Err(StudyError::OutputNotEmpty(out.to_owned()));
    }
    fs::create_dir_all(out).map_err(|e| StudyError::io(out, e))
}

/// Runs `shard` of the GTD(λ) study into `out` (which must be empty or absent): always the
/// shard's `manifest.json` and `cells.jsonl`; for the whole study (`1/1`) also the tables,
/// figures and `summary.json`, whose summary it returns.
pub fn run_gtd(
    config: GtdStudyConfig,
    shard: Shard,
    out: &Path,
    progress: &dyn SweepProgress,
) -> Result<Option<Summary>, StudyError> {
    let study = GtdStudy::new(config)?;
    prepare_out(out)?;
    let rows = sweep::run(&study, shard, progress);
    rows.write(out)?;
    if shard.is_whole() {
        write_results(study.config(), &rows, out).map(Some)
    } else {
        Ok(None)
    }
}

/// Merges the shard directories `dirs` of one GTD(λ) study into `out` (empty or absent), and
/// writes the results there as [`run_gtd`] does for an unsharded study.
pub fn merge_gtd(dirs: &[PathBuf], out: &Path) -> Result<Summary, StudyError> {
    let rows = sweep::merge(dirs)?;
    if rows.manifest.sweep != "gtd" {
        return Err(StudyError::Mismatch {
            path: dirs[0].join(sweep::MANIFEST_FILE),
            message: format!("sweep `{}` is not the GTD(λ) study", rows.manifest.sweep),
        });
    }
    let config: GtdStudyConfig =
        serde_json::from_value(rows.manifest.config.clone()).map_err(|e| StudyError::Corrupt {
            path: dirs[0].join(sweep::MANIFEST_FILE),
            line: 0,
            message: format!("its configuration: {e}"),
        })?;
    let study = GtdStudy::new(config)?;
    if rows.manifest.cells != study.cells().len() {
        return Err(StudyError::Mismatch {
            path: dirs[0].join(sweep::MANIFEST_FILE),
            message: format!(
                "it lists {} cells where its configuration makes {}",
                rows.manifest.cells,
                study.cells().len()
            ),
        });
    }
    prepare_out(out)?;
    rows.write(out)?;
    write_results(study.config(), &rows, out)
}

fn write_csv<T: Serialize>(
    path: &Path,
    records: impl IntoIterator<Item = T>,
) -> Result<(), StudyError> {
    let csv_error = |e: csv::Error| StudyError::io(path, std::io::Error::other(e.to_string()));
    let mut w = csv::Writer::from_path(path).map_err(csv_error)?;
    for r in records {
        w.serialize(r).map_err(csv_error)?;
    }
    w.flush().map_err(|e| StudyError::io(path, e))
}

#[derive(Serialize)]
struct ChoiceRecord<'a> {
    instance: &'a str,
    p_mu: f64,
    p_pi: f64,
    alpha: Option<f64>,
    alpha_h: Option<f64>,
    rmspbe_last_episodes: Option<f64>,
    total_difference_first_episodes: Option<f64>,
    thesis_alpha: f64,
    thesis_alpha_h: f64,
}

fn choice_record<'a>(
    c: &'a ChainInstanceSummary,
    choice: &Option<ChainChoice>,
    thesis: report::ThesisStepSizes,
) -> ChoiceRecord<'a> {
    ChoiceRecord {
        instance: &c.instance,
        p_mu: c.p_mu,
        p_pi: c.p_pi,
        alpha: choice.as_ref().map(|x| x.alpha),
        alpha_h: choice.as_ref().map(|x| x.alpha_h),
        rmspbe_last_episodes: choice.as_ref().and_then(|x| x.rmspbe_last_episodes),
        total_difference_first_episodes: choice
            .as_ref()
            .and_then(|x| x.total_difference_first_episodes),
        thesis_alpha: thesis.alpha,
        thesis_alpha_h: thesis.alpha_h,
    }
}

/// Works out and writes the results of a complete set of rows into `out`.
fn write_results(
    config: &GtdStudyConfig,
    rows: &ShardRows,
    out: &Path,
) -> Result<Summary, StudyError> {
    let parsed: Vec<GtdRow> = rows.rows()?;
    let a = analyse(config, &parsed);
    #[derive(Serialize)]
    struct ChainCsv {
        instance: usize,
        p_mu: f64,
        p_pi: f64,
        secondary: Secondary,
        alpha: f64,
        alpha_h: f64,
        initial_rmspbe: f64,
        rmspbe_last_episodes: Option<f64>,
        total_difference_first_episodes: Option<f64>,
    }
    write_csv(
        &out.join("sweep_chain.csv"),
        a.chain_rows.iter().map(|r| ChainCsv {
            instance: r.instance,
            p_mu: r.p_mu,
            p_pi: r.p_pi,
            secondary: r.secondary,
            alpha: r.alpha,
            alpha_h: r.alpha_h,
            initial_rmspbe: r.initial_rmspbe,
            rmspbe_last_episodes: r.rmspbe_last,
            total_difference_first_episodes: r.total_difference_first,
        }),
    )?;
    #[derive(Serialize)]
    struct BairdCsv {
        learner: BairdLearner,
        secondary: Secondary,
        lambda: f64,
        alpha: f64,
        eta: f64,
        initial_rmspbe: f64,
        mean_rmspbe: Option<f64>,
        final_rmspbe: Option<f64>,
        diverged_runs: usize,
        worse_runs: usize,
        max_weight_growth: Option<f64>,
    }
    write_csv(
        &out.join("sweep_baird.csv"),
        a.baird_rows.iter().map(|r| BairdCsv {
            learner: r.learner,
            secondary: r.secondary,
            lambda: r.lambda,
            alpha: r.alpha,
            eta: r.eta,
            initial_rmspbe: r.initial_rmspbe,
            mean_rmspbe: r.mean_rmspbe,
            final_rmspbe: r.final_rmspbe,
            diverged_runs: r.diverged_runs,
            worse_runs: r.worse_runs,
            max_weight_growth: r.max_weight_growth,
        }),
    )?;
    let s = &a.summary;
    write_csv(
        &out.join("table_7_1.csv"),
        s.chain
            .iter()
            .map(|c| choice_record(c, &c.mspbe_tuned, c.thesis_table_7_1)),
    )?;
    write_csv(
        &out.join("table_7_3.csv"),
        s.chain
            .iter()
            .map(|c| choice_record(c, &c.similarity_tuned, c.thesis_table_7_3)),
    )?;
    #[derive(Serialize)]
    struct Point<'a> {
        panel: &'a str,
        curve: &'a str,
        x: f64,
        rmspbe: Option<f64>,
    }
    write_csv(
        &out.join("fig_7_4.csv"),
        a.fig_7_4.iter().flat_map(|(panel, curves)| {
            curves.iter().flat_map(move |c| {
                c.points.iter().map(move |&(x, rmspbe)| Point {
                    panel,
                    curve: &c.label,
                    x,
                    rmspbe,
                })
            })
        }),
    )?;
    write_csv(
        &out.join("fig_7_6.csv"),
        a.fig_7_6.iter().flat_map(|c| {
            c.points.iter().map(move |&(x, rmspbe)| Point {
                panel: "baird",
                curve: &c.label,
                x,
                rmspbe,
            })
        }),
    )?;
    #[derive(Serialize)]
    struct HeatCell {
        lambda: f64,
        alpha: f64,
        eta: f64,
        mean_rmspbe: Option<f64>,
    }
    write_csv(
        &out.join("fig_7_7.csv"),
        a.fig_7_7.iter().flat_map(|m| {
            m.alphas.iter().enumerate().flat_map(move |(i, &alpha)| {
                m.etas.iter().enumerate().map(move |(j, &eta)| HeatCell {
                    lambda: m.lambda,
                    alpha,
                    eta,
                    mean_rmspbe: m.values[i][j],
                })
            })
        }),
    )?;
    figures::fig_7_4(&a.fig_7_4, &out.join("fig_7_4.png"))?;
    let wide: Vec<usize> = a
        .fig_7_6
        .iter()
        .position(|c| c.label.starts_with(report::ALPHA_H_ZERO_LABEL))
        .into_iter()
        .collect();
    figures::fig_7_6(&a.fig_7_6, &wide, &out.join("fig_7_6.png"))?;
    figures::fig_7_7(&a.fig_7_7, &out.join("fig_7_7.png"))?;
    let path = out.join(SUMMARY_FILE);
    let json = serde_json::to_string_pretty(&a.summary).expect("the summary serialises") + "\n";
    fs::write(&path, json).map_err(|e| StudyError::io(&path, e))?;
    Ok(a.summary)
}

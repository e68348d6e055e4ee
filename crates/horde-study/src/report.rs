//! The GTD(λ) study's results from its rows: Tables 7.1 and 7.3, the variants of Fig. 7.4 and
//! Fig. 7.6, the heat maps of Fig. 7.7, and `summary.json`, the headline numbers by name.
//!
//! "Best" is the lowest value of a criterion among the cells whose value is defined (no run
//! diverged), the first such cell in the sweep's order on a tie.

use serde::Serialize;

use super::gtd::{
    BairdLearner, BairdRow, ChainRow, GtdRow, GtdStudyConfig, Secondary, THESIS_BAIRD_H_STAR_ALPHA,
    THESIS_BAIRD_LEARNED_H, THESIS_TABLE_7_1, THESIS_TABLE_7_3, curve_steps,
};
use horde_core::mdp::CHAIN_INSTANCES;

/// The label of Fig. 7.6's GTD(0) with `α_h = 0` (off-policy TD(0) step for step).
pub(crate) const ALPHA_H_ZERO_LABEL: &str = "GTD(0), α_h = 0 (wide)";

/// One chosen chain cell.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ChainChoice {
    pub alpha: f64,
    pub alpha_h: f64,
    /// Mean RMSPBE over the last `last_episodes` episodes.
    pub rmspbe_last_episodes: Option<f64>,
    /// Mean RMSPBE at the end of the last episode.
    pub rmspbe_final: Option<f64>,
    /// Mean RMSPBE over the ends of all episodes (the area under the learning curve, per
    /// episode): lower is faster learning.
    pub rmspbe_mean_over_episodes: Option<f64>,
    /// Mean total-difference over the first `similarity_episodes` episodes (learned `h` only).
    pub total_difference_first_episodes: Option<f64>,
}

/// Step sizes the thesis reports.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct ThesisStepSizes {
    pub alpha: f64,
    pub alpha_h: f64,
}

/// Baird step sizes the thesis reports (`η = α_h / α`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct ThesisBairdStepSizes {
    pub alpha: f64,
    pub eta: f64,
}

fn thesis((alpha, alpha_h): (f64, f64)) -> ThesisStepSizes {
    ThesisStepSizes { alpha, alpha_h }
}

/// One instance's row of Table 7.1 / 7.3 and its Fig. 7.4 variants.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ChainInstanceSummary {
    pub instance: String,
    pub p_mu: f64,
    pub p_pi: f64,
    pub initial_rmspbe: f64,
    /// Table 7.1: learned `h`, lowest RMSPBE over the last episodes.
    pub mspbe_tuned: Option<ChainChoice>,
    pub thesis_table_7_1: ThesisStepSizes,
    /// The RMSPBE of the cell at Table 7.1's `(α, α_h)`, where the grid holds it.
    pub rmspbe_last_episodes_at_thesis_table_7_1: Option<f64>,
    /// Table 7.3: learned `h`, lowest total-difference over the first episodes.
    pub similarity_tuned: Option<ChainChoice>,
    pub thesis_table_7_3: ThesisStepSizes,
    /// Fig. 7.4: `α_h = 0`, the α of lowest RMSPBE over the last episodes.
    pub alpha_h_zero: Option<ChainChoice>,
    /// Fig. 7.4: `h = h*`, the α of lowest RMSPBE over the last episodes.
    pub h_star: Option<ChainChoice>,
}

/// One chosen Baird cell.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct BairdChoice {
    pub learner: BairdLearner,
    pub secondary: Secondary,
    pub lambda: f64,
    pub alpha: f64,
    pub eta: f64,
    pub mean_rmspbe: Option<f64>,
    pub final_rmspbe: Option<f64>,
    pub diverged_runs: usize,
    pub worse_runs: usize,
    pub max_weight_growth: Option<f64>,
}

/// One heat map of Fig. 7.7.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct HeatMapSummary {
    pub lambda: f64,
    pub cells: usize,
    /// Cells in which some run diverged (weights no longer finite).
    pub cells_diverged: usize,
    /// Cells in which no run diverged and every run ended below the initial RMSPBE.
    pub cells_improved: usize,
    /// The lowest mean RMSPBE of the map and where it is.
    pub best: Option<BairdChoice>,
}

/// The Baird part of the summary.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct BairdSummary {
    pub runs: usize,
    pub steps: usize,
    pub initial_rmspbe: f64,
    /// Fig. 7.6: GTD(0), learned `h`, lowest mean RMSPBE over α × η.
    pub gtd0_learned_h: Option<BairdChoice>,
    /// Fig. 7.6: GTD(0) with `h = h*`, lowest mean RMSPBE over α.
    pub gtd0_h_star: Option<BairdChoice>,
    /// Fig. 7.6: GTD(0), `α_h = 0`, at the learned-`h` variant's α.
    pub gtd0_alpha_h_zero: Option<BairdChoice>,
    /// Fig. 7.6: off-policy TD(0) at the learned-`h` variant's α.
    pub off_policy_td0: Option<BairdChoice>,
    /// Fig. 7.6: GTD(λ = 0.9) at the learned-`h` GTD(0)'s (α, η), where λ = 0.9 was swept.
    pub gtd_lambda_0_9: Option<BairdChoice>,
    /// How many α of the sweep left GTD(0) with `α_h = 0` without a diverged or worse run.
    pub alpha_h_zero_alphas_improved: usize,
    /// The same for off-policy TD(0).
    pub off_policy_td0_alphas_improved: usize,
    pub alphas: usize,
    pub thesis_gtd0_learned_h: ThesisBairdStepSizes,
    pub thesis_gtd0_h_star_alpha: f64,
    pub heat_maps: Vec<HeatMapSummary>,
}

/// `summary.json`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Summary {
    pub study: &'static str,
    pub config_name: String,
    pub cells: usize,
    pub chain_runs: usize,
    pub chain_episodes: usize,
    pub chain_lambda: f64,
    pub chain: Vec<ChainInstanceSummary>,
    pub baird: BairdSummary,
}

/// A learning curve of a figure.
#[derive(Clone, Debug, PartialEq)]
pub struct Curve {
    pub label: String,
    /// `(x, mean RMSPBE)`; `None` where a run had diverged.
    pub points: Vec<(f64, Option<f64>)>,
}

/// One heat map: mean RMSPBE over `alphas × etas`.
#[derive(Clone, Debug, PartialEq)]
pub struct HeatMap {
    pub lambda: f64,
    pub alphas: Vec<f64>,
    pub etas: Vec<f64>,
    /// `values[i][j]` at `alphas[i]`, `etas[j]`.
    pub values: Vec<Vec<Option<f64>>>,
    pub initial_rmspbe: f64,
}

/// Everything the study's files and figures are made of.
#[derive(Clone, Debug)]
pub struct Analysis {
    pub summary: Summary,
    /// Fig. 7.4: per instance, its title and four curves.
    pub fig_7_4: Vec<(String, Vec<Curve>)>,
    pub fig_7_6: Vec<Curve>,
    pub fig_7_7: Vec<HeatMap>,
    pub chain_rows: Vec<ChainRow>,
    pub baird_rows: Vec<BairdRow>,
}

fn lowest<'a, T>(
    items: impl Iterator<Item = &'a T>,
    key: impl Fn(&T) -> Option<f64>,
) -> Option<&'a T>
where
    T: 'a,
{
    let mut best: Option<(&T, f64)> = None;
    for item in items {
        if let Some(v) = key(item)
            && best.is_none_or(|(_, b)| v < b)
        {
            best = Some((item, v));
        }
    }
    best.map(|(item, _)| item)
}

fn chain_choice(r: &ChainRow) -> ChainChoice {
    ChainChoice {
        alpha: r.alpha,
        alpha_h: r.alpha_h,
        rmspbe_last_episodes: r.rmspbe_last,
        rmspbe_final: r.curve.last().copied().flatten(),
        rmspbe_mean_over_episodes: r.curve[1..]
            .iter()
            .copied()
            .sum::<Option<f64>>()
            .map(|s| s / (r.curve.len() - 1) as f64),
        total_difference_first_episodes: r.total_difference_first,
    }
}

fn baird_choice(r: &BairdRow) -> BairdChoice {
    BairdChoice {
        learner: r.learner,
        secondary: r.secondary,
        lambda: r.lambda,
        alpha: r.alpha,
        eta: r.eta,
        mean_rmspbe: r.mean_rmspbe,
        final_rmspbe: r.final_rmspbe,
        diverged_runs: r.diverged_runs,
        worse_runs: r.worse_runs,
        max_weight_growth: r.max_weight_growth,
    }
}

fn chain_curve(label: String, r: &ChainRow) -> Curve {
    Curve {
        label,
        points: r
            .curve
            .iter()
            .enumerate()
            .map(|(k, v)| (k as f64, *v))
            .collect(),
    }
}

/// Works out the study's results from its rows (all cells, in the sweep's order).
pub fn analyse(config: &GtdStudyConfig, rows: &[GtdRow]) -> Analysis {
    let chain_rows: Vec<ChainRow> = rows
        .iter()
        .filter_map(|r| match r {
            GtdRow::Chain(c) => Some(c.clone()),
            GtdRow::Baird(_) => None,
        })
        .collect();
    let baird_rows: Vec<BairdRow> = rows
        .iter()
        .filter_map(|r| match r {
            GtdRow::Baird(b) => Some(b.clone()),
            GtdRow::Chain(_) => None,
        })
        .collect();

    let mut chain = Vec::new();
    let mut fig_7_4 = Vec::new();
    for (k, instance) in CHAIN_INSTANCES.iter().enumerate() {
        let of = |s: Secondary| {
            chain_rows
                .iter()
                .filter(move |r| r.instance == k && r.secondary == s)
        };
        let mspbe_tuned = lowest(of(Secondary::Learned), |r| r.rmspbe_last);
        let similarity_tuned = lowest(of(Secondary::Learned), |r| r.total_difference_first);
        let alpha_h_zero = lowest(of(Secondary::Zero), |r| r.rmspbe_last);
        let h_star = lowest(of(Secondary::HStar), |r| r.rmspbe_last);
        let at_thesis = of(Secondary::Learned)
            .find(|r| (r.alpha, r.alpha_h) == THESIS_TABLE_7_1[k])
            .and_then(|r| r.rmspbe_last);
        let initial_rmspbe = chain_rows
            .iter()
            .find(|r| r.instance == k)
            .map_or(f64::NAN, |r| r.initial_rmspbe);
        chain.push(ChainInstanceSummary {
            instance: instance.to_string(),
            p_mu: instance.p_mu,
            p_pi: instance.p_pi,
            initial_rmspbe,
            mspbe_tuned: mspbe_tuned.map(chain_choice),
            thesis_table_7_1: thesis(THESIS_TABLE_7_1[k]),
            rmspbe_last_episodes_at_thesis_table_7_1: at_thesis,
            similarity_tuned: similarity_tuned.map(chain_choice),
            thesis_table_7_3: thesis(THESIS_TABLE_7_3[k]),
            alpha_h_zero: alpha_h_zero.map(chain_choice),
            h_star: h_star.map(chain_choice),
        });
        let mut curves = Vec::new();
        for (name, row) in [
            ("MSPBE-tuned", mspbe_tuned),
            ("similarity-tuned", similarity_tuned),
            ("α_h = 0", alpha_h_zero),
            ("h = h*", h_star),
        ] {
            if let Some(r) = row {
                curves.push(chain_curve(
                    format!("{name} (α {}, α_h {})", r.alpha, r.alpha_h),
                    r,
                ));
            }
        }
        fig_7_4.push((
            format!("p_μ = {}, p_π = {}", instance.p_mu, instance.p_pi),
            curves,
        ));
    }

    let b = &config.baird;
    let of = |learner: BairdLearner, secondary: Secondary, lambda: f64| {
        baird_rows
            .iter()
            .filter(move |r| r.learner == learner && r.secondary == secondary && r.lambda == lambda)
    };
    let learned = lowest(of(BairdLearner::Gtd, Secondary::Learned, 0.0), |r| {
        r.mean_rmspbe
    });
    let h_star = lowest(of(BairdLearner::Gtd, Secondary::HStar, 0.0), |r| {
        r.mean_rmspbe
    });
    let at_alpha = |learner, secondary| {
        learned.and_then(|l| of(learner, secondary, 0.0).find(|r| r.alpha == l.alpha))
    };
    let zero = at_alpha(BairdLearner::Gtd, Secondary::Zero);
    let td = at_alpha(BairdLearner::OffPolicyTd, Secondary::Zero);
    let lambda_0_9 = learned.and_then(|l| {
        of(BairdLearner::Gtd, Secondary::Learned, 0.9)
            .find(|r| r.alpha == l.alpha && r.eta == l.eta)
    });
    let improved = |learner, secondary| {
        of(learner, secondary, 0.0)
            .filter(|r| r.diverged_runs == 0 && r.worse_runs == 0)
            .count()
    };
    let initial_rmspbe = baird_rows.first().map_or(f64::NAN, |r| r.initial_rmspbe);
    let steps = curve_steps(b.steps, b.curve_points);
    let mut fig_7_6 = Vec::new();
    for (name, row) in [
        ("GTD(0), learned h", learned),
        ("GTD(0), h = h*", h_star),
        (ALPHA_H_ZERO_LABEL, zero),
        ("off-policy TD(0)", td),
        ("GTD(0.9), learned h", lambda_0_9),
    ] {
        if let Some(r) = row {
            let eta = if r.secondary == Secondary::Learned {
                format!(", η {:.3}", r.eta)
            } else {
                String::new()
            };
            let mut points = vec![(0.0, Some(r.initial_rmspbe))];
            points.extend(steps.iter().zip(&r.curve).map(|(&t, v)| (t as f64, *v)));
            fig_7_6.push(Curve {
                label: format!("{name} (α {:.2e}{eta})", r.alpha),
                points,
            });
        }
    }
    let mut heat_maps = Vec::new();
    let mut fig_7_7 = Vec::new();
    for &lambda in &b.lambdas {
        let cells: Vec<&BairdRow> = of(BairdLearner::Gtd, Secondary::Learned, lambda).collect();
        heat_maps.push(HeatMapSummary {
            lambda,
            cells: cells.len(),
            cells_diverged: cells.iter().filter(|r| r.diverged_runs > 0).count(),
            cells_improved: cells
                .iter()
                .filter(|r| r.diverged_runs == 0 && r.worse_runs == 0)
                .count(),
            best: lowest(cells.iter().copied(), |r| r.mean_rmspbe).map(baird_choice),
        });
        let values = b
            .alphas
            .iter()
            .map(|&alpha| {
                b.etas
                    .iter()
                    .map(|&eta| {
                        cells
                            .iter()
                            .find(|r| r.alpha == alpha && r.eta == eta)
                            .and_then(|r| r.mean_rmspbe)
                    })
                    .collect()
            })
            .collect();
        fig_7_7.push(HeatMap {
            lambda,
            alphas: b.alphas.clone(),
            etas: b.etas.clone(),
            values,
            initial_rmspbe,
        });
    }
    let summary = Summary {
        study: "gtd",
        config_name: config.name.clone(),
        cells: rows.len(),
        chain_runs: config.chain.runs,
        chain_episodes: config.chain.episodes,
        chain_lambda: config.chain.lambda,
        chain,
        baird: BairdSummary {
            runs: b.runs,
            steps: b.steps,
            initial_rmspbe,
            gtd0_learned_h: learned.map(baird_choice),
            gtd0_h_star: h_star.map(baird_choice),
            gtd0_alpha_h_zero: zero.map(baird_choice),
            off_policy_td0: td.map(baird_choice),
            gtd_lambda_0_9: lambda_0_9.map(baird_choice),
            alpha_h_zero_alphas_improved: improved(BairdLearner::Gtd, Secondary::Zero),
            off_policy_td0_alphas_improved: improved(BairdLearner::OffPolicyTd, Secondary::Zero),
            alphas: b.alphas.len(),
            thesis_gtd0_learned_h: ThesisBairdStepSizes {
                alpha: THESIS_BAIRD_LEARNED_H.0,
                eta: THESIS_BAIRD_LEARNED_H.1,
            },
            thesis_gtd0_h_star_alpha: THESIS_BAIRD_H_STAR_ALPHA,
            heat_maps,
        },
    };
    Analysis {
        summary,
        fig_7_4,
        fig_7_6,
        fig_7_7,
        chain_rows,
        baird_rows,
    }
}

fn show(v: Option<f64>) -> String {
    v.map_or("diverged".to_owned(), |v| format!("{v:.4}"))
}

fn show_choice(c: &Option<ChainChoice>) -> String {
    c.as_ref().map_or("-".to_owned(), |c| {
        format!(
            "α {:<6} α_h {:<6} {}",
            c.alpha,
            c.alpha_h,
            show(c.rmspbe_last_episodes)
        )
    })
}

fn show_baird(c: &Option<BairdChoice>) -> String {
    c.as_ref().map_or("-".to_owned(), |c| {
        format!(
            "α {:.3e} η {:<7.4} mean RMSPBE {} final {} ({} of the runs diverged, {} ended worse)",
            c.alpha,
            c.eta,
            show(c.mean_rmspbe),
            show(c.final_rmspbe),
            c.diverged_runs,
            c.worse_runs
        )
    })
}

/// The short table the command prints.
pub fn table(s: &Summary) -> String {
    let mut out = String::new();
    out.push_str(&format!(
        "Chain, GTD(λ = {}), {} runs of {} episodes: RMSPBE over the last episodes\n",
        s.chain_lambda, s.chain_runs, s.chain_episodes
    ));
    for c in &s.chain {
        out.push_str(&format!(
            "  {:<16} initial {:.4}\n    Table 7.1 MSPBE-tuned   {}  (thesis α {} α_h {})\n    Table 7.3 similarity    {}  total-difference {}  (thesis α {} α_h {})\n    α_h = 0                 {}\n    h = h*                  {}\n",
            c.instance,
            c.initial_rmspbe,
            show_choice(&c.mspbe_tuned),
            c.thesis_table_7_1.alpha,
            c.thesis_table_7_1.alpha_h,
            show_choice(&c.similarity_tuned),
            show(c.similarity_tuned.as_ref().and_then(|t| t.total_difference_first_episodes)),
            c.thesis_table_7_3.alpha,
            c.thesis_table_7_3.alpha_h,
            show_choice(&c.alpha_h_zero),
            show_choice(&c.h_star),
        ));
    }
    let b = &s.baird;
    out.push_str(&format!(
        "Baird, {} runs of {} steps from w₀ (RMSPBE {:.4}):\n  GTD(0) learned h   {}\n  GTD(0) h = h*      {}\n  GTD(0) α_h = 0     {}\n  off-policy TD(0)   {}\n  GTD(0.9) learned h {}\n",
        b.runs,
        b.steps,
        b.initial_rmspbe,
        show_baird(&b.gtd0_learned_h),
        show_baird(&b.gtd0_h_star),
        show_baird(&b.gtd0_alpha_h_zero),
        show_baird(&b.off_policy_td0),
        show_baird(&b.gtd_lambda_0_9),
    ));
    out.push_str(&format!(
        "  α of the sweep that improved in every run: GTD(0) α_h = 0 {} of {}, off-policy TD(0) {} of {}\n",
        b.alpha_h_zero_alphas_improved, b.alphas, b.off_policy_td0_alphas_improved, b.alphas
    ));
    for h in &b.heat_maps {
        out.push_str(&format!(
            "  heat map λ = {}: {} cells, {} with a diverged run, {} improved in every run; best {}\n",
            h.lambda,
            h.cells,
            h.cells_diverged,
            h.cells_improved,
            show_baird(&h.best)
        ));
    }
    out
}

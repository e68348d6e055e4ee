//! `horde study gtd` and `horde study merge`: the GTD(λ) study of thesis chapter 7, whole or
//! one shard of it, and the merge of its shards.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Result;
use horde_twin::study::{self, GtdStudyConfig, Shard};

use super::progress::CellBar;

#[derive(Debug, clap::Subcommand)]
pub enum StudyCommand {
    /// The GTD(λ) study of thesis chapter 7: the chain sweeps (Tables 7.1 and 7.3, Fig. 7.4) and
    /// Baird's counterexample (Figs. 7.6 and 7.7). Writes CSV, JSON and PNG files and prints
    /// the headline numbers.
    Gtd(StudyGtdArgs),
    /// Merge the shard directories of one study, checking that every cell is present exactly
    /// once, and write its results as an unsharded run does.
    Merge(StudyMergeArgs),
}

#[derive(Debug, clap::Args)]
pub struct StudyGtdArgs {
    /// The quick version: thinned grids and fewer runs, the same qualitative results.
    #[arg(long)]
    pub quick: bool,
    /// The output directory (default `runs/study-gtd`, `runs/study-gtd-quick` with `--quick`,
    /// and `-shard-I-of-N` after it for a shard); it must not already hold files.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Run only shard I of N, the cells k with k mod N = I − 1 (e.g. `--shard 3/8`, or
    /// `--shard $SLURM_ARRAY_TASK_ID/8` in a Slurm job array `--array=1-8`); join the shards
    /// with `horde study merge`. The cells of a shard run on all cores (`RAYON_NUM_THREADS`
    /// sets how many).
    #[arg(long, default_value = "1/1")]
    pub shard: Shard,
}

#[derive(Debug, clap::Args)]
pub struct StudyMergeArgs {
    /// The shard directories (`horde study gtd --shard i/N --out DIR`).
    #[arg(required = true)]
    pub dirs: Vec<PathBuf>,
    /// The output directory (default `runs/study-gtd`); it must not already hold files.
    #[arg(long)]
    pub out: Option<PathBuf>,
}

pub fn run(command: &StudyCommand, quiet: bool) -> Result<ExitCode> {
    match command {
        StudyCommand::Gtd(args) => gtd(args, quiet),
        StudyCommand::Merge(args) => merge(args, quiet),
    }
}

fn gtd(args: &StudyGtdArgs, quiet: bool) -> Result<ExitCode> {
    let config = if args.quick {
        GtdStudyConfig::quick()
    } else {
        GtdStudyConfig::full()
    };
    let out = args.out.clone().unwrap_or_else(|| {
        let mut name = format!("study-gtd{}", if args.quick { "-quick" } else { "" });
        if !args.shard.is_whole() {
            name += &format!("-shard-{}-of-{}", args.shard.index(), args.shard.count());
        }
        PathBuf::from("runs").join(name)
    });
    let started = std::time::Instant::now();
    let summary = study::run_gtd(config, args.shard, &out, &CellBar::new(quiet))?;
    let seconds = started.elapsed().as_secs_f64();
    if !quiet {
        match summary {
            Some(s) => print!("{}", study::table(&s)),
            None => println!(
                "shard {} done; merge all {} shards with `horde study merge DIR...`",
                args.shard,
                args.shard.count()
            ),
        }
        println!(
            "{:.1} s on {} threads; wrote {}",
            seconds,
            rayon::current_num_threads(),
            out.display()
        );
    }
    Ok(ExitCode::SUCCESS)
}

fn merge(args: &StudyMergeArgs, quiet: bool) -> Result<ExitCode> {
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("runs").join("study-gtd"));
    let summary = study::merge_gtd(&args.dirs, &out)?;
    if !quiet {
        print!("{}", study::table(&summary));
        println!(
            "merged {} shard directories into {}",
            args.dirs.len(),
            out.display()
        );
    }
    Ok(ExitCode::SUCCESS)
}

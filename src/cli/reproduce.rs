//! `horde reproduce`: the experiments of `reproduction.toml` run (all or some) and
//! `REPRODUCTION.md` written from their runs, by [`reproduce`].

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::{Context, Result};
use horde_twin::reproduce::{ReproduceOptions, Table, markdown, reproduce};

#[derive(Debug, clap::Args)]
pub struct ReproduceArgs {
    /// The table of experiments.
    #[arg(long, default_value = "reproduction.toml")]
    pub table: PathBuf,
    /// Run the short versions (minutes instead of hours); the Markdown says so.
    #[arg(long)]
    pub quick: bool,
    /// Where each experiment's run directory goes (default `runs/reproduce`, or
    /// `runs/reproduce-quick` with `--quick`); an experiment's directory is replaced.
    #[arg(long)]
    pub runs: Option<PathBuf>,
    /// The Markdown file to write (default `REPRODUCTION.md`, or `REPRODUCTION-quick.md` with
    /// `--quick`).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Only these experiments (by directory name, e.g. `nexting`; repeatable). Rows of the
    /// others are filled from their earlier runs if those exist.
    #[arg(long)]
    pub only: Vec<String>,
    /// Run nothing: fill the table from the runs already in `--runs`.
    #[arg(long)]
    pub no_run: bool,
    /// Write the rows of experiments that have no run yet as "not run yet" instead of stopping.
    #[arg(long)]
    pub partial: bool,
}

pub fn run(args: &ReproduceArgs, quiet: bool) -> Result<ExitCode> {
    let table = Table::from_file(&args.table)?;
    let suffix = if args.quick { "-quick" } else { "" };
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from(format!("REPRODUCTION{suffix}.md")));
    let options = ReproduceOptions {
        table_file: args.table.clone(),
        quick: args.quick,
        runs: args
            .runs
            .clone()
            .unwrap_or_else(|| PathBuf::from(format!("runs/reproduce{suffix}"))),
        markdown_dir: out.parent().unwrap_or(Path::new("")).to_path_buf(),
        only: args.only.clone(),
        no_run: args.no_run,
        partial: args.partial,
        quiet,
    };
    let horde = std::env::current_exe().context("cannot find this program to run experiments")?;
    let done = reproduce(&table, &options, &horde, &mut |e, command| {
        if !quiet {
            eprintln!("== {}: {command}", e.name);
        }
    })?;
    let md = markdown(&table, &done.rows, args.quick);
    std::fs::write(&out, md).with_context(|| format!("cannot write `{}`", out.display()))?;
    println!("wrote {} ({} experiments)", out.display(), done.rows.len());
    if done.failed_checks.is_empty() {
        Ok(ExitCode::SUCCESS)
    } else {
        eprintln!(
            "horde: these experiments ran but failed a check they declare: {}",
            done.failed_checks.join(", ")
        );
        Ok(ExitCode::from(1))
    }
}

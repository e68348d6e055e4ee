//! `REPRODUCTION.md`: one row per experiment of the thesis, each with the thesis's result, the
//! twin's, a plot and the command that reproduced it.
//!
//! The rows are data, in `reproduction.toml` at the repository's root:
//!
//! ```toml
//! [[experiment]]
//! name = "Nexting"
//! section = "§5.3–5.4, Fig. 5.6"
//! thesis = "the median demon explains 71 % of its target's variance after 30 min, 80 % at the end"
//! run = ["run", "scenarios/nexting.toml"]        # `horde` arguments; `--out DIR` is appended
//! quick = ["run", "scenarios/nexting-ci.toml"]   # the short version (`horde reproduce --quick`)
//! twin = "median {checkpoints[tick=18000].median_nmse:explained} after 30 min"
//! plot = "nmse.png"                              # in the run's output directory
//! ```
//!
//! `twin` is a template over the run's `summary.json`: `{PATH}` or `{PATH:FORMAT}`, where
//! `PATH` is dotted keys and indices (`checkpoints[-1].median_nmse`; a negative index counts
//! from the end; `[key=value]` picks the first element of an array whose `key` is `value`) and
//! `FORMAT` is `explained` (a fraction not explained, shown as the percentage explained),
//! `percent`, `int`, `sci` or a number of significant digits (`3`, the default for numbers).
//! A value the summary does not have is an error naming the experiment and the path: a row is
//! never written with a number its command did not produce.
//!
//! [`reproduce`] runs each selected row's command (the `horde` program, so that the row's
//! command is exactly what ran), then fills the table from each run's `summary.json`.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::{Command, ExitStatus};
use std::time::Instant;

use serde::Deserialize;
use serde_json::Value;

/// Why a reproduction table could not be made.
#[derive(Debug, thiserror::Error)]
pub enum ReproduceError {
    #[error("{file}: {message}")]
    Table { file: String, message: String },
    #[error("experiment `{experiment}`: {message}")]
    Experiment { experiment: String, message: String },
    #[error("`--only {name}`: no such experiment in `{table}`; allowed: {allowed}")]
    UnknownExperiment {
        name: String,
        table: PathBuf,
        allowed: String,
    },
    #[error("cannot {action} `{path}`")]
    Io {
        action: &'static str,
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("cannot start `{command}`")]
    Start {
        command: String,
        source: std::io::Error,
    },
    #[error("experiment `{experiment}`: `{command}` failed ({status})")]
    RunFailed {
        experiment: String,
        command: String,
        status: ExitStatus,
    },
    #[error("experiment `{experiment}`: no `{summary}`: run it ({hint})")]
    NotRun {
        experiment: String,
        summary: PathBuf,
        hint: String,
    },
    #[error("`{path}` is not JSON")]
    NotJson {
        path: PathBuf,
        source: serde_json::Error,
    },
    #[error("experiment `{experiment}`: its run wrote no `{plot}`")]
    NoPlot { experiment: String, plot: PathBuf },
}

impl ReproduceError {
    fn io(action: &'static str, path: &Path) -> impl FnOnce(std::io::Error) -> Self {
        let path = path.to_owned();
        move |source| ReproduceError::Io {
            action,
            path,
            source,
        }
    }
}

/// The whole `reproduction.toml`.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Table {
    /// Text above the table (Markdown).
    #[serde(default)]
    pub preamble: String,
    pub experiment: Vec<Experiment>,
}

/// One row.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Experiment {
    /// A short name, also the run's directory under the output folder (made file-safe).
    pub name: String,
    /// Where in the thesis (section, figure or table).
    pub section: String,
    /// The thesis's result, in words and numbers.
    pub thesis: String,
    /// `horde` arguments of the full experiment; `--out DIR` is appended.
    #[serde(default)]
    pub run: Vec<String>,
    /// Instead of a run of its own: read the run of this earlier row (its directory name).
    pub from: Option<String>,
    /// `horde` arguments of the short version.
    pub quick: Option<Vec<String>>,
    /// The twin's result: a template over the run's `summary.json`.
    pub twin: String,
    /// A plot in the run's output directory.
    pub plot: Option<String>,
}

impl Table {
    /// Parses `text` (the contents of `file`).
    pub fn parse(text: &str, file: &str) -> Result<Self, ReproduceError> {
        let table: Table = toml::from_str(text).map_err(|e| ReproduceError::Table {
            file: file.to_owned(),
            message: e.to_string().trim_end().to_owned(),
        })?;
        let mut seen = BTreeMap::new();
        for e in &table.experiment {
            if let Some(()) = seen.insert(e.dir_name(), ()) {
                return Err(ReproduceError::Table {
                    file: file.to_owned(),
                    message: format!("two experiments share the directory `{}`", e.dir_name()),
                });
            }
            match (&e.from, e.run.is_empty()) {
                (None, true) => {
                    return Err(ReproduceError::Table {
                        file: file.to_owned(),
                        message: format!("experiment `{}` needs `run` or `from`", e.name),
                    });
                }
                (Some(_), false) => {
                    return Err(ReproduceError::Table {
                        file: file.to_owned(),
                        message: format!("experiment `{}` has both `run` and `from`", e.name),
                    });
                }
                (Some(from), true) if !seen.contains_key(from) => {
                    return Err(ReproduceError::Table {
                        file: file.to_owned(),
                        message: format!(
                            "experiment `{}`: `from = \"{from}\"` names no earlier experiment",
                            e.name
                        ),
                    });
                }
                _ => {}
            }
            // A template that cannot be parsed is caught before anything runs.
            placeholders(&e.twin).map_err(|message| ReproduceError::Experiment {
                experiment: e.name.clone(),
                message,
            })?;
        }
        Ok(table)
    }

    /// Reads and parses `path`.
    pub fn from_file(path: &Path) -> Result<Self, ReproduceError> {
        let text = std::fs::read_to_string(path).map_err(|e| ReproduceError::Table {
            file: path.display().to_string(),
            message: e.to_string(),
        })?;
        Self::parse(&text, &path.display().to_string())
    }
}

impl Experiment {
    /// The run's directory name: the name in lower case, other characters as `-`.
    pub fn dir_name(&self) -> String {
        let s: String = self
            .name
            .chars()
            .map(|c| {
                if c.is_ascii_alphanumeric() {
                    c.to_ascii_lowercase()
                } else {
                    '-'
                }
            })
            .collect();
        s.split('-')
            .filter(|p| !p.is_empty())
            .collect::<Vec<_>>()
            .join("-")
    }

    /// The arguments of the full or the short version, with `--out dir`.
    pub fn arguments(&self, quick: bool, dir: &Path) -> Vec<String> {
        let mut args = if quick {
            self.quick.clone().unwrap_or_else(|| self.run.clone())
        } else {
            self.run.clone()
        };
        args.push("--out".into());
        args.push(dir.display().to_string());
        args
    }
}

/// A template's pieces: literal text and `{path:format}` placeholders.
fn placeholders(template: &str) -> Result<Vec<Piece>, String> {
    let mut pieces = Vec::new();
    let mut rest = template;
    while let Some(open) = rest.find('{') {
        pieces.push(Piece::Text(rest[..open].to_owned()));
        let after = &rest[open + 1..];
        let close = after
            .find('}')
            .ok_or_else(|| format!("`{{` without `}}` in `{template}`"))?;
        let inner = &after[..close];
        let (path, format) = match inner.rsplit_once(':') {
            Some((p, f)) => (p, Format::parse(f)?),
            None => (inner, Format::Digits(3)),
        };
        pieces.push(Piece::Value {
            path: parse_path(path)?,
            text: path.to_owned(),
            format,
        });
        rest = &after[close + 1..];
    }
    pieces.push(Piece::Text(rest.to_owned()));
    Ok(pieces)
}

#[derive(Clone, Debug)]
enum Piece {
    Text(String),
    Value {
        path: Vec<Step>,
        text: String,
        format: Format,
    },
}

#[derive(Clone, Copy, Debug)]
enum Format {
    Explained,
    Percent,
    Int,
    Sci,
    Digits(usize),
}

impl Format {
    fn parse(s: &str) -> Result<Self, String> {
        Ok(match s {
            "explained" => Self::Explained,
            "percent" => Self::Percent,
            "int" => Self::Int,
            "sci" => Self::Sci,
            d => match d.parse::<usize>() {
                Ok(n) if (1..=12).contains(&n) => Self::Digits(n),
                _ => {
                    return Err(format!(
                        "unknown format `{s}`: allowed: explained, percent, int, sci, or 1–12 \
                         significant digits"
                    ));
                }
            },
        })
    }

    fn show(self, v: &Value) -> Option<String> {
        if let Some(s) = v.as_str() {
            return Some(s.to_owned());
        }
        if let Some(b) = v.as_bool() {
            return Some(if b { "yes" } else { "no" }.to_owned());
        }
        let x = v.as_f64()?;
        Some(match self {
            Self::Explained => format!("{:.0} %", 100.0 * (1.0 - x)),
            Self::Percent => format!("{:.0} %", 100.0 * x),
            Self::Int => format!("{}", x.round() as i64),
            Self::Sci => format!("{x:.2e}"),
            Self::Digits(n) => significant(x, n),
        })
    }
}

/// `x` with `n` significant digits, without an exponent for ordinary magnitudes.
fn significant(x: f64, n: usize) -> String {
    if x == 0.0 || !x.is_finite() {
        return format!("{x}");
    }
    let magnitude = x.abs().log10().floor() as i32;
    if !(-4..=6).contains(&magnitude) {
        return format!("{:.*e}", n.saturating_sub(1), x);
    }
    let decimals = (n as i32 - 1 - magnitude).max(0) as usize;
    format!("{x:.decimals$}")
}

#[derive(Clone, Debug, PartialEq)]
enum Step {
    Key(String),
    Index(i64),
    Select(String, String),
}

fn parse_path(path: &str) -> Result<Vec<Step>, String> {
    let mut steps = Vec::new();
    for part in path.split('.') {
        let (key, mut brackets) = match part.find('[') {
            Some(i) => (&part[..i], &part[i..]),
            None => (part, ""),
        };
        if !key.is_empty() {
            steps.push(Step::Key(key.to_owned()));
        }
        while let Some(stripped) = brackets.strip_prefix('[') {
            let close = stripped
                .find(']')
                .ok_or_else(|| format!("`[` without `]` in `{path}`"))?;
            let inside = &stripped[..close];
            steps.push(match inside.split_once('=') {
                Some((k, v)) => Step::Select(k.to_owned(), v.to_owned()),
                None => Step::Index(
                    inside
                        .parse()
                        .map_err(|_| format!("`[{inside}]` in `{path}` is not an index"))?,
                ),
            });
            brackets = &stripped[close + 1..];
        }
        if !brackets.is_empty() || (key.is_empty() && steps.is_empty()) {
            return Err(format!("cannot read the path `{path}`"));
        }
    }
    Ok(steps)
}

fn lookup<'a>(mut v: &'a Value, path: &[Step]) -> Option<&'a Value> {
    for step in path {
        v = match step {
            Step::Key(k) => v.get(k)?,
            Step::Index(i) => {
                let a = v.as_array()?;
                let i = if *i < 0 { a.len() as i64 + i } else { *i };
                a.get(usize::try_from(i).ok()?)?
            }
            Step::Select(k, want) => v.as_array()?.iter().find(|e| {
                e.get(k).is_some_and(|x| match x {
                    Value::String(s) => s == want,
                    Value::Number(n) => want.parse::<f64>().ok() == n.as_f64(),
                    Value::Bool(b) => want.parse::<bool>().ok() == Some(*b),
                    _ => false,
                })
            })?,
        };
    }
    Some(v)
}

/// `template` filled from `summary`.
pub fn fill(experiment: &str, template: &str, summary: &Value) -> Result<String, ReproduceError> {
    let err = |message: String| ReproduceError::Experiment {
        experiment: experiment.to_owned(),
        message,
    };
    let mut out = String::new();
    for piece in placeholders(template).map_err(err)? {
        match piece {
            Piece::Text(t) => out.push_str(&t),
            Piece::Value { path, text, format } => {
                let v = lookup(summary, &path)
                    .ok_or_else(|| err(format!("its summary.json has no `{text}`")))?;
                let shown = format
                    .show(v)
                    .ok_or_else(|| err(format!("`{text}` is {v}, not a number or text")))?;
                out.push_str(&shown);
            }
        }
    }
    Ok(out)
}

/// A finished experiment: its row's cells.
#[derive(Clone, Debug)]
pub struct Row {
    pub experiment: Experiment,
    pub twin: String,
    /// The plot, relative to the Markdown file.
    pub plot: Option<PathBuf>,
    pub command: String,
    pub wall_seconds: f64,
}

/// Escapes a table cell.
fn cell(s: &str) -> String {
    s.replace('|', "\\|").replace('\n', " ")
}

/// The Markdown of the whole table.
pub fn markdown(table: &Table, rows: &[Row], quick: bool) -> String {
    let mut md = String::new();
    md.push_str("# Reproduction\n\n");
    md.push_str(table.preamble.trim());
    md.push_str("\n\n");
    if quick {
        md.push_str(
            "These are the **short** versions (`horde reproduce --quick`): they check that each \
             result appears, not its size; `horde reproduce` runs the full ones.\n\n",
        );
    }
    md.push_str("| Experiment | Thesis | Thesis result | Twin result | Plot | Command |\n");
    md.push_str("|---|---|---|---|---|---|\n");
    for r in rows {
        let seconds = if r.wall_seconds.is_finite() {
            format!(" ({:.0} s)", r.wall_seconds)
        } else {
            String::new()
        };
        let plot = r.plot.as_ref().map_or(String::new(), |p| {
            let p = p.display().to_string().replace('\\', "/");
            format!(
                "[{}]({p})",
                Path::new(&p)
                    .file_name()
                    .map_or(p.clone(), |f| f.to_string_lossy().into_owned())
            )
        });
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {} | `{}`{seconds} |",
            cell(&r.experiment.name),
            cell(&r.experiment.section),
            cell(&r.experiment.thesis),
            cell(&r.twin),
            plot,
            cell(&r.command),
        );
    }
    md
}

/// What [`reproduce`] is asked to do.
#[derive(Clone, Debug)]
pub struct ReproduceOptions {
    /// The table's file, for messages.
    pub table_file: PathBuf,
    /// Run the short versions.
    pub quick: bool,
    /// Where each experiment's run directory goes; a directory that is run is replaced.
    pub runs: PathBuf,
    /// The directory of the Markdown file, where the plots are copied.
    pub markdown_dir: PathBuf,
    /// Only these experiments (by directory name); all when empty.
    pub only: Vec<String>,
    /// Run nothing: fill the table from the runs already there.
    pub no_run: bool,
    /// Rows without a run yet say so instead of stopping the table.
    pub partial: bool,
    /// The runs print errors only (`horde -q`).
    pub quiet: bool,
}

/// What [`reproduce`] made.
#[derive(Clone, Debug)]
pub struct Reproduction {
    pub rows: Vec<Row>,
    /// The experiments that ran but failed a check they declare.
    pub failed_checks: Vec<String>,
}

/// Runs the selected experiments of `table` with the program `horde` (telling `starting`
/// each one's name and command first), then fills every row from its run's `summary.json`.
pub fn reproduce(
    table: &Table,
    options: &ReproduceOptions,
    horde: &Path,
    starting: &mut dyn FnMut(&Experiment, &str),
) -> Result<Reproduction, ReproduceError> {
    let known: Vec<String> = table.experiment.iter().map(Experiment::dir_name).collect();
    if let Some(name) = options.only.iter().find(|name| !known.contains(name)) {
        return Err(ReproduceError::UnknownExperiment {
            name: name.clone(),
            table: options.table_file.clone(),
            allowed: known.join(", "),
        });
    }
    let mut done = Reproduction {
        rows: Vec::new(),
        failed_checks: Vec::new(),
    };
    for e in &table.experiment {
        // A row that reads another row's run (`from`) runs nothing itself.
        let owner = e
            .from
            .as_ref()
            .and_then(|f| table.experiment.iter().find(|o| &o.dir_name() == f));
        let run = Run::of(owner.unwrap_or(e), options);
        let selected =
            owner.is_none() && (options.only.is_empty() || options.only.contains(&e.dir_name()));
        if selected && !options.no_run {
            starting(e, &run.command);
            if !run.execute(e, horde, options.quiet)? {
                done.failed_checks.push(e.name.clone());
            }
        }
        done.rows.push(run.row(e, options)?);
    }
    Ok(done)
}

/// The run of one experiment: its directory and its command.
struct Run<'a> {
    /// The experiment whose run it is.
    owner: &'a Experiment,
    dir: PathBuf,
    arguments: Vec<String>,
    /// `horde ARGUMENTS`, as the table shows it.
    command: String,
    quick: bool,
}

impl<'a> Run<'a> {
    fn of(owner: &'a Experiment, options: &ReproduceOptions) -> Self {
        let dir = options.runs.join(owner.dir_name());
        let arguments = owner.arguments(options.quick, &dir);
        let command = format!("horde {}", arguments.join(" "));
        Run {
            owner,
            dir,
            arguments,
            command,
            quick: options.quick,
        }
    }

    /// Where its wall time and exit code are kept.
    fn timing_path(&self) -> PathBuf {
        self.dir.join("reproduce.json")
    }

    /// `horde reproduce --only NAME`, the command that runs it.
    fn hint(&self) -> String {
        format!(
            "`horde reproduce --only {}`{}",
            self.owner.dir_name(),
            if self.quick { " --quick" } else { "" }
        )
    }

    /// Runs it into a fresh directory and keeps its timing; `false` when it failed a check it
    /// declares (exit code 1).
    fn execute(&self, e: &Experiment, horde: &Path, quiet: bool) -> Result<bool, ReproduceError> {
        if self.dir.exists() {
            std::fs::remove_dir_all(&self.dir).map_err(ReproduceError::io("clear", &self.dir))?;
        }
        if let Some(parent) = self.dir.parent() {
            std::fs::create_dir_all(parent).map_err(ReproduceError::io("create", parent))?;
        }
        let started = Instant::now();
        let mut child = Command::new(horde);
        child.args(&self.arguments);
        if quiet {
            child.arg("-q");
        }
        let status = child.status().map_err(|source| ReproduceError::Start {
            command: self.command.clone(),
            source,
        })?;
        let seconds = started.elapsed().as_secs_f64();
        let passed = match status.code() {
            Some(0) => true,
            Some(1) => false,
            _ => {
                return Err(ReproduceError::RunFailed {
                    experiment: e.name.clone(),
                    command: self.command.clone(),
                    status,
                });
            }
        };
        let timing = serde_json::json!({
            "command": self.command,
            "wall_seconds": seconds,
            "exit_code": status.code(),
        });
        let path = self.timing_path();
        std::fs::write(&path, format!("{timing:#}")).map_err(ReproduceError::io("write", &path))?;
        Ok(passed)
    }

    /// Experiment `e`'s row from this run's summary; when it has not run, with `partial`, a row
    /// saying so.
    fn row(&self, e: &Experiment, options: &ReproduceOptions) -> Result<Row, ReproduceError> {
        let summary_path = self.dir.join("summary.json");
        let Ok(text) = std::fs::read_to_string(&summary_path) else {
            if !options.partial {
                return Err(ReproduceError::NotRun {
                    experiment: e.name.clone(),
                    summary: summary_path,
                    hint: Run::of(e, options).hint(),
                });
            }
            return Ok(Row {
                experiment: e.clone(),
                twin: format!("not run yet ({})", self.hint()),
                plot: None,
                command: self.command.clone(),
                wall_seconds: f64::NAN,
            });
        };
        let summary: Value =
            serde_json::from_str(&text).map_err(|source| ReproduceError::NotJson {
                path: summary_path,
                source,
            })?;
        let timing: Value = std::fs::read_to_string(self.timing_path())
            .ok()
            .and_then(|t| serde_json::from_str(&t).ok())
            .unwrap_or_default();
        let twin = twin_cell(e, &summary)?;
        let plot = match &e.plot {
            None => None,
            Some(p) => Some(self.copy_plot(e, p, options)?),
        };
        Ok(Row {
            experiment: e.clone(),
            twin,
            plot,
            command: timing["command"]
                .as_str()
                .unwrap_or(&self.command)
                .to_owned(),
            wall_seconds: timing["wall_seconds"].as_f64().unwrap_or(f64::NAN),
        })
    }

    /// Copies the run's `plot` beside the Markdown, so that the table and its pictures can be
    /// committed together (run directories are not); its path relative to the Markdown.
    fn copy_plot(
        &self,
        e: &Experiment,
        plot: &str,
        options: &ReproduceOptions,
    ) -> Result<PathBuf, ReproduceError> {
        let path = self.dir.join(plot);
        if !path.exists() {
            return Err(ReproduceError::NoPlot {
                experiment: e.name.clone(),
                plot: path,
            });
        }
        let folder = format!("reproduction{}", if options.quick { "-quick" } else { "" });
        let name = format!(
            "{}-{}",
            e.dir_name(),
            path.file_name()
                .map_or_else(|| "plot.png".into(), |f| f.to_string_lossy().into_owned())
        );
        let copy_dir = options.markdown_dir.join(&folder);
        std::fs::create_dir_all(&copy_dir).map_err(ReproduceError::io("create", &copy_dir))?;
        std::fs::copy(&path, copy_dir.join(&name)).map_err(ReproduceError::io("copy", &path))?;
        Ok(PathBuf::from(folder).join(name))
    }
}

/// The twin's cell: the row's template filled from the summary, and the checks the run failed.
fn twin_cell(e: &Experiment, summary: &Value) -> Result<String, ReproduceError> {
    let mut twin = fill(&e.name, &e.twin, summary)?;
    if summary["passed"] == Value::Bool(false) {
        let failed: Vec<&str> = summary["checks"]
            .as_array()
            .into_iter()
            .flatten()
            .filter(|c| c["passed"] == Value::Bool(false))
            .filter_map(|c| c["check"].as_str())
            .collect();
        twin.push_str(&format!(
            " — **the run failed its check{} {}**",
            if failed.len() == 1 { "" } else { "s" },
            failed.join(", ")
        ));
    }
    Ok(twin)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn summary() -> Value {
        serde_json::json!({
            "ticks": 120000,
            "checkpoints": [
                {"tick": 6000, "median_nmse": 0.5},
                {"tick": 18000, "median_nmse": 0.29},
                {"tick": 120000, "median_nmse": 0.2}
            ],
            "control": {"greedy_successes": 8, "name": "light"}
        })
    }

    #[test]
    fn templates_read_paths_selections_and_formats() {
        let s = summary();
        let t = "{checkpoints[tick=18000].median_nmse:explained} then \
                 {checkpoints[-1].median_nmse:explained}; {control.greedy_successes:int} of 8, \
                 {ticks:sci}, {control.name}, {checkpoints[0].median_nmse}";
        assert_eq!(
            fill("x", t, &s).unwrap(),
            "71 % then 80 %; 8 of 8, 1.20e5, light, 0.500"
        );
    }

    #[test]
    fn a_missing_value_is_an_error_naming_the_path() {
        let e = fill("nexting", "{checkpoints[7].median_nmse}", &summary()).unwrap_err();
        assert!(e.to_string().contains("nexting"), "{e}");
        assert!(e.to_string().contains("checkpoints[7].median_nmse"), "{e}");
        assert!(fill("x", "{control}", &summary()).is_err());
        assert!(fill("x", "{ticks:percentage}", &summary()).is_err());
        assert!(fill("x", "{ticks", &summary()).is_err());
    }

    #[test]
    fn the_table_parses_and_names_directories() {
        let t = Table::parse(
            r#"
            [[experiment]]
            name = "Light seeking (control)"
            section = "§6.3"
            thesis = "8 of 8"
            run = ["run", "scenarios/light-seeking.toml"]
            twin = "{control.greedy_successes:int} of 8"
            "#,
            "r.toml",
        )
        .unwrap();
        let e = &t.experiment[0];
        assert_eq!(e.dir_name(), "light-seeking-control");
        assert_eq!(
            e.arguments(true, Path::new("runs/x")),
            ["run", "scenarios/light-seeking.toml", "--out", "runs/x"]
        );
        assert!(Table::parse("[[experiment]]\nname = 1", "r.toml").is_err());
    }

    #[test]
    fn significant_digits() {
        assert_eq!(significant(0.012345, 3), "0.0123");
        assert_eq!(significant(244.4, 3), "244");
        assert_eq!(significant(1.5e9, 2), "1.5e9");
    }
}

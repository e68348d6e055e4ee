//! The sweep engine: a grid of independent cells run in parallel with rayon, split into shards
//! for a cluster scheduler, and merged back.
//!
//! A [`Sweep`] lists its cells in a fixed order; cell `k` is run by [`Sweep::run_cell`], which
//! must depend on nothing but the cell (its seeds included), so a cell gives the same row
//! wherever and whenever it runs. Shard `i/N` runs the cells with `k mod N = i − 1`: `N`
//! machines, or the tasks of a Slurm job array (`--shard $((SLURM_ARRAY_TASK_ID+1))/N`), or GNU
//! parallel, each run one shard into its own directory, and [`merge`] checks that every cell is
//! present exactly once and gives back the rows of the unsharded run, byte for byte.
//!
//! A shard directory holds `manifest.json` (the sweep's name, its configuration, its number of
//! cells and the shard) and `cells.jsonl`, one JSON object `{"cell": k, "row": …}` per line in
//! the order of `k`.

use std::fmt;
use std::fs;
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::str::FromStr;

use rayon::prelude::*;
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};

use super::StudyError;

/// The file listing a shard's sweep, configuration and cells.
pub const MANIFEST_FILE: &str = "manifest.json";
/// The file of a shard's rows, one JSON object per line.
pub const CELLS_FILE: &str = "cells.jsonl";

/// A grid of independent cells.
pub trait Sweep: Sync {
    /// The parameters of one cell.
    type Cell: Sync;
    /// What running one cell gives.
    type Row: Serialize + DeserializeOwned + Send;

    /// The sweep's name, written into the manifest (e.g. `"gtd"`).
    fn name(&self) -> &'static str;

    /// The configuration the cells derive from, written into the manifest: shards merge only
    /// when their configurations are equal.
    fn config(&self) -> serde_json::Value;

    /// Every cell, in a fixed order: cell `k` is `cells()[k]`.
    fn cells(&self) -> Vec<Self::Cell>;

    /// Runs one cell. It must depend on the cell alone (seeds included).
    fn run_cell(&self, cell: &Self::Cell) -> Self::Row;
}

/// How a long sweep reports progress; the binary shows a progress bar.
pub trait SweepProgress: Sync {
    /// The shard has this many cells to run.
    fn start(&self, _cells: usize) {}
    /// One more cell is done.
    fn cell_done(&self) {}
    /// All cells are done.
    fn finish(&self) {}
}

/// No progress reports.
#[derive(Clone, Copy, Debug, Default)]
pub struct Silent;

impl SweepProgress for Silent {}

/// Shard `index` of `count` (1-based): the cells `k` with `k mod count = index − 1`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(try_from = "String", into = "String")]
pub struct Shard {
    index: usize,
    count: usize,
}

impl Shard {
    /// The whole sweep as one shard.
    pub const WHOLE: Shard = Shard { index: 1, count: 1 };

    /// Shard `index` of `count`; an error unless `1 ≤ index ≤ count`.
    pub fn new(index: usize, count: usize) -> Result<Self, StudyError> {
        if index == 0 || index > count {
            return Err(StudyError::InvalidShard(format!("{index}/{count}")));
        }
        Ok(Self { index, count })
    }

    /// The 1-based index `i` of `i/N`.
    pub fn index(&self) -> usize {
        self.index
    }

    /// The number of shards `N` of `i/N`.
    pub fn count(&self) -> usize {
        self.count
    }

    /// True when cell `cell` belongs to this shard.
    pub fn contains(&self, cell: usize) -> bool {
        cell % self.count == self.index - 1
    }

    /// True for `1/1`.
    pub fn is_whole(&self) -> bool {
        self.count == 1
    }
}

impl FromStr for Shard {
    type Err = StudyError;

    fn from_str(s: &str) -> Result<Self, StudyError> {
        let bad = || StudyError::InvalidShard(s.to_owned());
        let (i, n) = s.split_once('/').ok_or_else(bad)?;
        let i = i.trim().parse().map_err(|_| bad())?;
        let n = n.trim().parse().map_err(|_| bad())?;
        Shard::new(i, n).map_err(|_| bad())
    }
}

impl TryFrom<String> for Shard {
    type Error = StudyError;
    fn try_from(s: String) -> Result<Self, StudyError> {
        s.parse()
    }
}

impl From<Shard> for String {
    fn from(s: Shard) -> String {
        s.to_string()
    }
}

impl fmt::Display for Shard {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

/// What a shard directory's `manifest.json` says.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Manifest {
    /// [`Sweep::name`].
    pub sweep: String,
    /// The number of cells of the whole sweep.
    pub cells: usize,
    /// Which cells this directory holds.
    pub shard: Shard,
    /// [`Sweep::config`].
    pub config: serde_json::Value,
}

/// The rows of one shard (or of the whole sweep), each as the JSON line it is stored as.
#[derive(Clone, Debug, PartialEq)]
pub struct ShardRows {
    pub manifest: Manifest,
    /// `(cell, line)` in increasing order of `cell`; `line` is the `{"cell": k, "row": …}`
    /// object without its newline.
    lines: Vec<(usize, String)>,
}

#[derive(Serialize)]
struct RecordOut<'a, R> {
    cell: usize,
    row: &'a R,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RecordIn<R> {
    cell: usize,
    row: R,
}

/// Runs the cells of `shard` in parallel (rayon) and returns their rows in cell order.
pub fn run<S: Sweep>(sweep: &S, shard: Shard, progress: &dyn SweepProgress) -> ShardRows {
    let cells = sweep.cells();
    let mine: Vec<usize> = (0..cells.len()).filter(|&k| shard.contains(k)).collect();
    progress.start(mine.len());
    let lines = mine
        .par_iter()
        .map(|&k| {
            let row = sweep.run_cell(&cells[k]);
            let line = serde_json::to_string(&RecordOut { cell: k, row: &row })
                .expect("a row serialises to JSON");
            progress.cell_done();
            (k, line)
        })
        .collect();
    progress.finish();
    ShardRows {
        manifest: Manifest {
            sweep: sweep.name().to_owned(),
            cells: cells.len(),
            shard,
            config: sweep.config(),
        },
        lines,
    }
}

impl ShardRows {
    /// True when every cell of the sweep is here.
    pub fn is_complete(&self) -> bool {
        self.lines.len() == self.manifest.cells
    }

    /// The number of cells held.
    pub fn len(&self) -> usize {
        self.lines.len()
    }

    /// True when no cell is held.
    pub fn is_empty(&self) -> bool {
        self.lines.is_empty()
    }

    /// The rows, parsed, in cell order.
    pub fn rows<R: DeserializeOwned>(&self) -> Result<Vec<R>, StudyError> {
        self.lines
            .iter()
            .enumerate()
            .map(|(i, (_, line))| {
                serde_json::from_str::<RecordIn<R>>(line)
                    .map(|r| r.row)
                    .map_err(|e| StudyError::Corrupt {
                        path: PathBuf::from(CELLS_FILE),
                        line: i + 1,
                        message: e.to_string(),
                    })
            })
            .collect()
    }

    /// Writes `manifest.json` and `cells.jsonl` into `dir` (created if needed).
    pub fn write(&self, dir: &Path) -> Result<(), StudyError> {
        fs::create_dir_all(dir).map_err(|e| StudyError::io(dir, e))?;
        let manifest = serde_json::to_string_pretty(&self.manifest).expect("JSON") + "\n";
        let path = dir.join(MANIFEST_FILE);
        fs::write(&path, manifest).map_err(|e| StudyError::io(&path, e))?;
        let path = dir.join(CELLS_FILE);
        let mut out =
            std::io::BufWriter::new(fs::File::create(&path).map_err(|e| StudyError::io(&path, e))?);
        for (_, line) in &self.lines {
            writeln!(out, "{line}").map_err(|e| StudyError::io(&path, e))?;
        }
        out.flush().map_err(|e| StudyError::io(&path, e))
    }

    /// Reads a directory written by [`ShardRows::write`], checking that each line is a record
    /// of a cell of this shard, in order.
    pub fn read(dir: &Path) -> Result<Self, StudyError> {
        let path = dir.join(MANIFEST_FILE);
        let text = fs::read_to_string(&path).map_err(|e| StudyError::io(&path, e))?;
        let manifest: Manifest = serde_json::from_str(&text).map_err(|e| StudyError::Corrupt {
            path: path.clone(),
            line: e.line(),
            message: e.to_string(),
        })?;
        let path = dir.join(CELLS_FILE);
        let text = fs::read_to_string(&path).map_err(|e| StudyError::io(&path, e))?;
        let mut lines: Vec<(usize, String)> = Vec::new();
        for (i, line) in text.lines().enumerate() {
            let corrupt = |message: String| StudyError::Corrupt {
                path: path.clone(),
                line: i + 1,
                message,
            };
            let record: RecordIn<serde::de::IgnoredAny> =
                serde_json::from_str(line).map_err(|e| corrupt(e.to_string()))?;
            let k = record.cell;
            if k >= manifest.cells || !manifest.shard.contains(k) {
                return Err(corrupt(format!(
                    "cell {k} is not a cell of shard {} of a {}-cell sweep",
                    manifest.shard, manifest.cells
                )));
            }
            if lines.last().is_some_and(|&(last, _)| last >= k) {
                return Err(corrupt(format!("cell {k} is out of order or repeated")));
            }
            lines.push((k, line.to_owned()));
        }
        Ok(Self { manifest, lines })
    }
}

/// Merges shard directories into the rows of the whole sweep: every directory must hold the
/// same sweep with the same configuration, and together they must hold every cell exactly
/// once. The result is what an unsharded [`run`] gives, line for line.
pub fn merge(dirs: &[PathBuf]) -> Result<ShardRows, StudyError> {
    let Some(first_dir) = dirs.first() else {
        return Err(StudyError::InvalidConfig(
            "merge needs at least one shard directory".into(),
        ));
    };
    let parts: Vec<ShardRows> = dirs
        .iter()
        .map(|d| ShardRows::read(d))
        .collect::<Result<_, _>>()?;
    let reference = &parts[0].manifest;
    let mut slots: Vec<Option<(usize, String)>> = vec![None; reference.cells];
    for (owner, (part, dir)) in parts.iter().zip(dirs).enumerate() {
        let m = &part.manifest;
        let mismatch = |message: String| StudyError::Mismatch {
            path: dir.join(MANIFEST_FILE),
            message,
        };
        if m.sweep != reference.sweep {
            return Err(mismatch(format!(
                "sweep `{}`, but `{}` holds sweep `{}`",
                m.sweep,
                first_dir.display(),
                reference.sweep
            )));
        }
        if m.cells != reference.cells || m.config != reference.config {
            return Err(mismatch(format!(
                "its configuration ({} cells) differs from that of `{}` ({} cells)",
                m.cells,
                first_dir.display(),
                reference.cells
            )));
        }
        for (k, line) in &part.lines {
            if let Some((earlier, _)) = &slots[*k] {
                return Err(StudyError::DuplicateCell {
                    cell: *k,
                    first: dirs[*earlier].clone(),
                    second: dir.clone(),
                });
            }
            slots[*k] = Some((owner, line.clone()));
        }
    }
    let missing: Vec<usize> = slots
        .iter()
        .enumerate()
        .filter(|(_, s)| s.is_none())
        .map(|(k, _)| k)
        .collect();
    if !missing.is_empty() {
        return Err(StudyError::MissingCells {
            missing: missing.len(),
            total: reference.cells,
            first: missing.into_iter().take(8).collect(),
        });
    }
    Ok(ShardRows {
        manifest: Manifest {
            shard: Shard::WHOLE,
            ..reference.clone()
        },
        lines: slots
            .into_iter()
            .enumerate()
            .map(|(k, s)| (k, s.expect("no cell is missing").1))
            .collect(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shards_parse_and_partition_the_cells() {
        let s: Shard = "2/3".parse().unwrap();
        assert_eq!((s.index(), s.count()), (2, 3));
        assert_eq!(s.to_string(), "2/3");
        let owned: Vec<usize> = (0..10).filter(|&k| s.contains(k)).collect();
        assert_eq!(owned, [1, 4, 7]);
        for bad in ["0/3", "4/3", "1/0", "3", "a/b", "1/2/3", ""] {
            assert!(bad.parse::<Shard>().is_err(), "{bad}");
        }
        for k in 0..30 {
            let owners = (1..=4)
                .filter(|&i| Shard::new(i, 4).unwrap().contains(k))
                .count();
            assert_eq!(owners, 1);
        }
    }
}

//! Run logs: one CSV row per tick — `time`, every channel of the legend, `action`, `mu`, and
//! optionally every demon's prediction as `pred:NAME` — written by [`LogWriter`] and read back
//! by [`LogData::read`], which also reads a user's own CSV (a time column and named channels).
//!
//! **Why CSV.** A data scientist opens it directly (`pandas.read_csv`, `polars.read_csv`, a
//! spreadsheet) with no schema and no extra library, and it is *append-only line by line*: each
//! row is complete once its line end is written, so a run that is killed leaves a readable prefix.
//! Parquet would compress better but holds nothing readable until its footer is written at the
//! end. Numbers are written with Rust's shortest round-trip formatting (`{:?}` of `f64`: `0.1`,
//! `1e-7`, `NaN`, `inf`), so reading a log back gives the very same `f64`s, bit for bit: that is
//! what lets a replay reproduce a run exactly.
//!
//! **Flushing.** The writer flushes the file every `flush_every` rows (default 1, every row, set
//! by `[record] flush_every`); a killed run loses at most the rows since the last flush, and a
//! row cut in the middle.
//!
//! **Row `t`** holds the observation `S_t` at its time, the action `A_t` taken from it with its
//! behaviour probability `μ(A_t|S_t)`, and each prediction `V_t` made at `S_t`. The last row of a
//! finished run is the final observation, from which no action was taken: its `action` and `mu`
//! cells are empty. So a run of `T` ticks writes `T + 1` rows, and replaying them gives the same
//! `T` transitions.
//!
//! **Reading.** A last line without a line end is a row cut by a killed run: it is left out and
//! reported in [`LogData::truncated`] with its line number (a file written by a tool that omits
//! the final line end loses its last row, reported the same way). A malformed line elsewhere is
//! an error naming its line. An empty or `NaN` reading is kept as NaN and reported in
//! [`LogData::non_finite`]; whether it matters depends on whether a feature or a question reads
//! that channel.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use thiserror::Error;

/// The default name of the time column.
pub const TIME_COLUMN: &str = "time";
/// The default name of the action column.
pub const ACTION_COLUMN: &str = "action";
/// The default name of the behaviour-probability column.
pub const MU_COLUMN: &str = "mu";
/// The prefix of prediction columns.
pub const PREDICTION_COLUMN_PREFIX: &str = "pred:";

/// What can go wrong reading or writing a log.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum LogError {
    #[error("cannot {action} log `{path}`: {source}")]
    Io {
        action: &'static str,
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("{path}:{line}: {message}")]
    Malformed {
        path: PathBuf,
        line: u64,
        message: String,
    },
    #[error("{path}: {message}")]
    Header { path: PathBuf, message: String },
}

/// Writes a run log row by row (see the [module documentation](self)).
pub struct LogWriter<W: Write> {
    out: csv::Writer<W>,
    n_channels: usize,
    n_predictions: usize,
    flush_every: u64,
    rows: u64,
    fields: Vec<String>,
    path: PathBuf,
}

impl LogWriter<BufWriter<File>> {
    /// Creates `path` and writes the header.
    pub fn create(
        path: &Path,
        channels: &[&str],
        predictions: &[&str],
        flush_every: u64,
    ) -> Result<Self, LogError> {
        let file = File::create(path).map_err(|source| LogError::Io {
            action: "create",
            path: path.to_owned(),
            source,
        })?;
        Self::new(
            BufWriter::new(file),
            path.to_owned(),
            channels,
            predictions,
            flush_every,
        )
    }
}

impl<W: Write> LogWriter<W> {
    /// A writer over `out` (named `path` in messages); writes the header now.
    pub fn new(
        out: W,
        path: PathBuf,
        channels: &[&str],
        predictions: &[&str],
        flush_every: u64,
    ) -> Result<Self, LogError> {
        let mut writer = Self {
            out: csv::WriterBuilder::new()
                .buffer_capacity(1 << 16)
                .from_writer(out),
            n_channels: channels.len(),
            n_predictions: predictions.len(),
            flush_every: flush_every.max(1),
            rows: 0,
            fields: Vec::new(),
            path,
        };
        let mut header = vec![TIME_COLUMN.to_owned()];
        header.extend(channels.iter().map(|c| (*c).to_owned()));
        header.push(ACTION_COLUMN.to_owned());
        header.push(MU_COLUMN.to_owned());
        header.extend(
            predictions
                .iter()
                .map(|p| format!("{PREDICTION_COLUMN_PREFIX}{p}")),
        );
        writer.write_fields(header)?;
        writer.flush()?;
        Ok(writer)
    }

    /// Writes one row; `action` and `mu` are `None` on the final observation.
    ///
    /// # Panics
    /// If `values` or `predictions` do not have the lengths given to [`new`](Self::new).
    pub fn write_row(
        &mut self,
        time: f64,
        values: &[f64],
        action: Option<(&str, f64)>,
        predictions: &[f64],
    ) -> Result<(), LogError> {
        assert_eq!(values.len(), self.n_channels, "one value per channel");
        assert!(
            predictions.is_empty() || predictions.len() == self.n_predictions,
            "one prediction per prediction column"
        );
        let mut fields = std::mem::take(&mut self.fields);
        fields.clear();
        fields.push(format_number(time));
        fields.extend(values.iter().map(|&v| format_number(v)));
        match action {
            Some((name, mu)) => {
                fields.push(name.to_owned());
                fields.push(format_number(mu));
            }
            None => {
                fields.push(String::new());
                fields.push(String::new());
            }
        }
        if self.n_predictions > 0 {
            fields.extend(predictions.iter().map(|&v| format_number(v)));
        }
        let result = self.write_fields(fields.iter().map(String::as_str));
        self.fields = fields;
        result?;
        self.rows += 1;
        if self.rows.is_multiple_of(self.flush_every) {
            self.flush()?;
        }
        Ok(())
    }

    /// Flushes what has been written so far to the file.
    pub fn flush(&mut self) -> Result<(), LogError> {
        self.out.flush().map_err(|source| self.io("write", source))
    }

    /// Flushes and returns the inner writer.
    pub fn finish(mut self) -> Result<W, LogError> {
        self.flush()?;
        let path = self.path.clone();
        self.out.into_inner().map_err(|e| LogError::Io {
            action: "write",
            path,
            source: std::io::Error::other(e.to_string()),
        })
    }

    fn write_fields<I, S>(&mut self, fields: I) -> Result<(), LogError>
    where
        I: IntoIterator<Item = S>,
        S: AsRef<[u8]>,
    {
        self.out.write_record(fields).map_err(|e| {
            let source = match e.into_kind() {
                csv::ErrorKind::Io(io) => io,
                other => std::io::Error::other(format!("{other:?}")),
            };
            LogError::Io {
                action: "write",
                path: self.path.clone(),
                source,
            }
        })
    }

    fn io(&self, action: &'static str, source: std::io::Error) -> LogError {
        LogError::Io {
            action,
            path: self.path.clone(),
            source,
        }
    }
}

/// A number as the log writes it: the shortest text that parses back to the same `f64`.
pub fn format_number(v: f64) -> String {
    format!("{v:?}")
}

/// Which columns of a CSV play which part.
#[derive(Clone, Debug)]
pub struct ReadOptions {
    /// The time column (required).
    pub time_column: String,
    /// The action column: `Some(name)` requires it, `None` uses [`ACTION_COLUMN`] when present.
    pub action_column: Option<String>,
    /// The behaviour-probability column, likewise with [`MU_COLUMN`].
    pub mu_column: Option<String>,
    /// Keep the `pred:NAME` columns (for evaluation); otherwise they are skipped.
    pub keep_predictions: bool,
}

impl Default for ReadOptions {
    fn default() -> Self {
        Self {
            time_column: TIME_COLUMN.to_owned(),
            action_column: None,
            mu_column: None,
            keep_predictions: false,
        }
    }
}

/// A last line cut short (a killed run): left out of the data.
#[derive(Clone, Debug, PartialEq)]
pub struct Truncation {
    /// Its line number (1-based, the header is line 1).
    pub line: u64,
    /// How many bytes it had.
    pub bytes: usize,
}

/// A reading that is not a finite number.
#[derive(Clone, Debug, PartialEq)]
pub struct NonFiniteCell {
    pub line: u64,
    pub column: String,
    pub value: f64,
}

/// A log read into memory: rows of readings, and the action and predictions of each.
#[derive(Clone, Debug)]
pub struct LogData {
    pub path: PathBuf,
    pub time: Vec<f64>,
    /// The channel columns, in file order.
    pub channel_names: Vec<String>,
    values: Vec<f64>,
    /// The action of each row, by name; empty on the final observation.
    pub actions: Option<Vec<String>>,
    /// `μ(A_t|S_t)` of each row; NaN on the final observation.
    pub mu: Option<Vec<f64>>,
    /// The demons of the `pred:NAME` columns (kept only with `keep_predictions`).
    pub prediction_names: Vec<String>,
    predictions: Vec<f64>,
    /// The line number of each row.
    lines: Vec<u64>,
    /// The last line, when it was cut short.
    pub truncated: Option<Truncation>,
    /// The first few non-finite readings (of channels, not predictions).
    pub non_finite: Vec<NonFiniteCell>,
    /// How many non-finite readings there are in all.
    pub non_finite_count: usize,
}

/// How many non-finite readings [`LogData`] lists.
const NON_FINITE_LISTED: usize = 20;

impl LogData {
    /// Reads the CSV file at `path`.
    pub fn read(path: &Path, options: &ReadOptions) -> Result<Self, LogError> {
        let bytes = std::fs::read(path).map_err(|source| LogError::Io {
            action: "read",
            path: path.to_owned(),
            source,
        })?;
        Self::from_bytes(&bytes, path, options)
    }

    /// Reads a CSV held in memory (named `path` in messages).
    pub fn from_bytes(bytes: &[u8], path: &Path, options: &ReadOptions) -> Result<Self, LogError> {
        let malformed = |line: u64, message: String| LogError::Malformed {
            path: path.to_owned(),
            line,
            message,
        };
        let header_error = |message: String| LogError::Header {
            path: path.to_owned(),
            message,
        };
        // Everything after the last line end is a row cut short.
        let complete_len = bytes.iter().rposition(|&b| b == b'\n').map_or(0, |i| i + 1);
        let (complete, tail) = bytes.split_at(complete_len);
        let mut reader = csv::ReaderBuilder::new()
            .has_headers(true)
            .flexible(false)
            .from_reader(complete);
        let header: Vec<String> = reader
            .headers()
            .map_err(|e| header_error(format!("cannot read the header: {e}")))?
            .iter()
            .map(|h| h.trim().to_owned())
            .collect();
        if header.is_empty() || (header.len() == 1 && header[0].is_empty()) {
            return Err(header_error(
                "the file is empty or its header is cut short: a log starts with a header line \
                 (`time,CHANNEL,...`)"
                    .into(),
            ));
        }
        let find = |name: &str| header.iter().position(|h| h == name);
        let time_index = find(&options.time_column).ok_or_else(|| {
            header_error(format!(
                "no time column `{}` (columns: {})",
                options.time_column,
                header.join(", ")
            ))
        })?;
        let optional = |given: &Option<String>, default: &str, what: &str| match given {
            Some(name) => find(name).map(Some).ok_or_else(|| {
                header_error(format!(
                    "no {what} column `{name}` (columns: {})",
                    header.join(", ")
                ))
            }),
            None => Ok(find(default)),
        };
        let action_index = optional(&options.action_column, ACTION_COLUMN, "action")?;
        let mu_index = optional(&options.mu_column, MU_COLUMN, "mu")?;
        let mut seen = std::collections::HashSet::new();
        for name in &header {
            if !seen.insert(name.as_str()) {
                return Err(header_error(format!(
                    "column `{name}` appears twice, so its name is ambiguous"
                )));
            }
        }

        #[derive(Clone, Copy)]
        enum Role {
            Time,
            Action,
            Mu,
            Channel(usize),
            Prediction(usize),
            Skip,
        }
        let mut roles = Vec::with_capacity(header.len());
        let mut channel_names = Vec::new();
        let mut prediction_names = Vec::new();
        for (i, name) in header.iter().enumerate() {
            let role = if i == time_index {
                Role::Time
            } else if Some(i) == action_index {
                Role::Action
            } else if Some(i) == mu_index {
                Role::Mu
            } else if let Some(demon) = name.strip_prefix(PREDICTION_COLUMN_PREFIX) {
                if options.keep_predictions {
                    prediction_names.push(demon.to_owned());
                    Role::Prediction(prediction_names.len() - 1)
                } else {
                    Role::Skip
                }
            } else {
                channel_names.push(name.clone());
                Role::Channel(channel_names.len() - 1)
            };
            roles.push(role);
        }

        let mut data = LogData {
            path: path.to_owned(),
            time: Vec::new(),
            values: Vec::new(),
            actions: action_index.map(|_| Vec::new()),
            mu: mu_index.map(|_| Vec::new()),
            predictions: Vec::new(),
            lines: Vec::new(),
            truncated: None,
            non_finite: Vec::new(),
            non_finite_count: 0,
            channel_names,
            prediction_names,
        };
        let n_channels = data.channel_names.len();
        let n_predictions = data.prediction_names.len();
        let mut record = csv::StringRecord::new();
        let mut row_values = vec![0.0; n_channels];
        let mut row_predictions = vec![0.0; n_predictions];
        let mut last_line = 1;
        loop {
            match reader.read_record(&mut record) {
                Ok(false) => break,
                Ok(true) => {}
                Err(e) => {
                    let line = e.position().map_or(last_line + 1, |p| p.line());
                    let message = match e.kind() {
                        csv::ErrorKind::UnequalLengths {
                            len, expected_len, ..
                        } => format!(
                            "the row has {len} fields but the header has {expected_len}: the \
                             line is corrupt"
                        ),
                        other => format!("cannot read the row: {other:?}"),
                    };
                    return Err(malformed(line, message));
                }
            }
            let line = record.position().map_or(last_line + 1, |p| p.line());
            last_line = line;
            let mut action = None;
            let mut mu = f64::NAN;
            let mut time = f64::NAN;
            for (field, role) in record.iter().zip(&roles) {
                let number = || parse_number(field);
                match *role {
                    Role::Time => {
                        time = number().ok_or_else(|| {
                            malformed(line, format!("the time `{field}` is not a number"))
                        })?;
                        if !time.is_finite() {
                            return Err(malformed(line, format!("the time is {field}")));
                        }
                    }
                    Role::Action => action = Some(field.trim().to_owned()),
                    Role::Mu => {
                        mu = if field.trim().is_empty() {
                            f64::NAN
                        } else {
                            number().ok_or_else(|| {
                                malformed(line, format!("mu `{field}` is not a number"))
                            })?
                        }
                    }
                    Role::Channel(c) => {
                        let v = if field.trim().is_empty() {
                            f64::NAN
                        } else {
                            number().ok_or_else(|| {
                                malformed(
                                    line,
                                    format!(
                                        "column `{}` reads `{field}`, which is not a number",
                                        data.channel_names[c]
                                    ),
                                )
                            })?
                        };
                        if !v.is_finite() {
                            data.non_finite_count += 1;
                            if data.non_finite.len() < NON_FINITE_LISTED {
                                data.non_finite.push(NonFiniteCell {
                                    line,
                                    column: data.channel_names[c].clone(),
                                    value: v,
                                });
                            }
                        }
                        row_values[c] = v;
                    }
                    Role::Prediction(p) => {
                        row_predictions[p] = if field.trim().is_empty() {
                            f64::NAN
                        } else {
                            number().ok_or_else(|| {
                                malformed(
                                    line,
                                    format!(
                                        "column `{PREDICTION_COLUMN_PREFIX}{}` reads `{field}`, \
                                         which is not a number",
                                        data.prediction_names[p]
                                    ),
                                )
                            })?
                        };
                    }
                    Role::Skip => {}
                }
            }
            if let Some(&previous) = data.time.last()
                && time < previous
            {
                return Err(malformed(
                    line,
                    format!("the time goes backwards, from {previous} to {time}"),
                ));
            }
            data.time.push(time);
            data.values.extend_from_slice(&row_values);
            data.predictions.extend_from_slice(&row_predictions);
            if let Some(actions) = &mut data.actions {
                actions.push(action.unwrap_or_default());
            }
            if let Some(m) = &mut data.mu {
                m.push(mu);
            }
            data.lines.push(line);
        }
        if !tail.iter().all(u8::is_ascii_whitespace) {
            data.truncated = Some(Truncation {
                line: complete.iter().filter(|&&b| b == b'\n').count() as u64 + 1,
                bytes: tail.len(),
            });
        }
        // An action cell may be empty only on the final observation.
        if let Some(actions) = &data.actions
            && let Some(k) = actions
                .iter()
                .take(actions.len().saturating_sub(1))
                .position(String::is_empty)
        {
            return Err(malformed(
                data.lines[k],
                "the action is empty: only the last row (the final observation) may have no action"
                    .into(),
            ));
        }
        Ok(data)
    }

    /// The number of rows.
    pub fn len(&self) -> usize {
        self.time.len()
    }

    /// Whether there are no rows.
    pub fn is_empty(&self) -> bool {
        self.time.is_empty()
    }

    /// The readings of row `row`, one per channel column.
    pub fn row(&self, row: usize) -> &[f64] {
        let n = self.channel_names.len();
        &self.values[row * n..(row + 1) * n]
    }

    /// The predictions of row `row`, one per `pred:` column (empty unless kept).
    pub fn predictions(&self, row: usize) -> &[f64] {
        let n = self.prediction_names.len();
        &self.predictions[row * n..(row + 1) * n]
    }

    /// The line number of row `row` in the file.
    pub fn line(&self, row: usize) -> u64 {
        self.lines[row]
    }

    /// The column of channel `name` among [`channel_names`](Self::channel_names).
    pub fn channel_index(&self, name: &str) -> Option<usize> {
        self.channel_names.iter().position(|c| c == name)
    }

    /// The observed `[min, max]` of a channel column over its finite readings (`None` when it has
    /// none).
    pub fn observed_range(&self, column: usize) -> Option<(f64, f64)> {
        let n = self.channel_names.len();
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for r in 0..self.len() {
            let v = self.values[r * n + column];
            if v.is_finite() {
                lo = lo.min(v);
                hi = hi.max(v);
            }
        }
        (lo <= hi).then_some((lo, hi))
    }

    /// The median time step between rows, rounded to the nanosecond (times written as decimals
    /// differ by a few ulps); `None` with fewer than two rows.
    pub fn median_period(&self) -> Option<f64> {
        let mut steps: Vec<f64> = self.time.windows(2).map(|w| w[1] - w[0]).collect();
        if steps.is_empty() {
            return None;
        }
        steps.sort_by(f64::total_cmp);
        Some((steps[steps.len() / 2] * 1e9).round() / 1e9)
    }
}

/// Parses a reading: a decimal number, `NaN`, `inf` or `-inf` (any case).
fn parse_number(field: &str) -> Option<f64> {
    let field = field.trim();
    field
        .parse::<f64>()
        .ok()
        .or_else(|| match field.to_ascii_lowercase().as_str() {
            "nan" => Some(f64::NAN),
            "inf" | "+inf" | "infinity" => Some(f64::INFINITY),
            "-inf" | "-infinity" => Some(f64::NEG_INFINITY),
            _ => None,
        })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A row: time, readings, action and μ, predictions.
    type Row<'a> = (f64, Vec<f64>, Option<(&'a str, f64)>, Vec<f64>);

    fn write(rows: &[Row<'_>]) -> Vec<u8> {
        let mut w = LogWriter::new(Vec::new(), "mem.csv".into(), &["A", "B"], &["d1"], 1).unwrap();
        for (t, v, a, p) in rows {
            w.write_row(*t, v, *a, p).unwrap();
        }
        w.finish().unwrap()
    }

    fn sample() -> Vec<u8> {
        write(&[
            (0.0, vec![0.1, 1e-7], Some(("go", 0.5)), vec![0.0]),
            (
                0.1,
                vec![1.0 / 3.0, -2.5e300],
                Some(("stop", 0.25)),
                vec![0.123_456_789_012_345_67],
            ),
            (0.2, vec![f64::NAN, 3.0], None, vec![f64::NAN]),
        ])
    }

    #[test]
    fn round_trip_is_bit_exact() {
        let bytes = sample();
        let text = String::from_utf8(bytes.clone()).unwrap();
        assert!(text.starts_with("time,A,B,action,mu,pred:d1\n0.0,0.1,1e-7,go,0.5,0.0\n"));
        let options = ReadOptions {
            keep_predictions: true,
            ..Default::default()
        };
        let log = LogData::from_bytes(&bytes, Path::new("mem.csv"), &options).unwrap();
        assert_eq!(log.len(), 3);
        assert_eq!(log.channel_names, ["A", "B"]);
        assert_eq!(log.row(1)[0].to_bits(), (1.0f64 / 3.0).to_bits());
        assert_eq!(log.row(1)[1], -2.5e300);
        assert_eq!(log.predictions(1)[0], 0.123_456_789_012_345_67);
        assert_eq!(log.actions.as_ref().unwrap()[2], "");
        assert!(log.mu.as_ref().unwrap()[2].is_nan());
        assert_eq!(log.truncated, None);
        assert_eq!(log.non_finite_count, 1);
        assert_eq!(log.non_finite[0].line, 4);
        assert_eq!(log.non_finite[0].column, "A");
        assert_eq!(log.median_period(), Some(0.1));
    }

    #[test]
    fn a_row_cut_short_is_left_out_and_reported() {
        let bytes = sample();
        // Cut the last line in the middle of a number.
        let end = bytes.len() - 1;
        let cut = &bytes[..end - 3];
        let log = LogData::from_bytes(cut, Path::new("mem.csv"), &ReadOptions::default()).unwrap();
        assert_eq!(log.len(), 2);
        assert_eq!(log.truncated.as_ref().unwrap().line, 4);
        // Cut right after a line end: nothing is truncated.
        let at_line = bytes.iter().rposition(|&b| b == b'\n').unwrap();
        let whole = &bytes[..at_line];
        let whole_end = whole.iter().rposition(|&b| b == b'\n').unwrap() + 1;
        let log = LogData::from_bytes(
            &bytes[..whole_end],
            Path::new("mem.csv"),
            &ReadOptions::default(),
        )
        .unwrap();
        assert_eq!((log.len(), log.truncated.clone()), (2, None));
    }

    #[test]
    fn a_corrupt_line_in_the_middle_is_an_error_with_its_line() {
        let text = "time,A,action\n0,1,go\n0.1,2\n0.2,3,go\n";
        let err = LogData::from_bytes(text.as_bytes(), Path::new("x.csv"), &ReadOptions::default())
            .unwrap_err();
        assert!(
            err.to_string().starts_with("x.csv:3: the row has 2 fields"),
            "{err}"
        );
        let text = "time,A\n0,1\n0.1,abc\n";
        let err = LogData::from_bytes(text.as_bytes(), Path::new("x.csv"), &ReadOptions::default())
            .unwrap_err();
        assert!(
            err.to_string().contains("x.csv:3: column `A` reads `abc`"),
            "{err}"
        );
        let err =
            LogData::from_bytes(b"", Path::new("x.csv"), &ReadOptions::default()).unwrap_err();
        assert!(err.to_string().contains("empty"), "{err}");
        let err = LogData::from_bytes(b"A,B\n1,2\n", Path::new("x.csv"), &ReadOptions::default())
            .unwrap_err();
        assert!(err.to_string().contains("no time column `time`"), "{err}");
    }
}

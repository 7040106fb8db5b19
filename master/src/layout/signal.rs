//! Input signals: functions of time the master sets on element inputs.

use std::path::{Path, PathBuf};

/// The shape of an input signal. Times in s, values in the input's unit.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum Shape {
    /// `value` for all t.
    Constant { value: f64 },
    /// `v0` before `t0`, `v1` from `t0` on.
    Step { t0: f64, v0: f64, v1: f64 },
    /// `v0` before `t0`, linear to `v1` at `t1`, `v1` after.
    Ramp { t0: f64, t1: f64, v0: f64, v1: f64 },
    /// `offset + amplitude * sin(2 pi frequency (t - t0) + phase)` from `t0`
    /// on (frequency in Hz, phase in rad), `offset + amplitude * sin(phase)`
    /// before.
    Sine {
        amplitude: f64,
        frequency: f64,
        phase: f64,
        offset: f64,
        t0: f64,
    },
    /// Linear interpolation in a table read from a CSV file; held constant
    /// before the first and after the last time.
    Table { file: PathBuf, table: Table },
}

/// A time table: strictly increasing times and their values.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Table {
    pub times: Vec<f64>,
    pub values: Vec<f64>,
}

impl Table {
    /// Linear interpolation, held constant outside the table.
    pub fn at(&self, t: f64) -> f64 {
        let n = self.times.len();
        if t <= self.times[0] {
            return self.values[0];
        }
        if t >= self.times[n - 1] {
            return self.values[n - 1];
        }
        // first index with times[i] > t
        let i = self.times.partition_point(|&x| x <= t);
        let (t0, t1) = (self.times[i - 1], self.times[i]);
        let (v0, v1) = (self.values[i - 1], self.values[i]);
        v0 + (v1 - v0) * (t - t0) / (t1 - t0)
    }

    /// Read `file`: a header row, then rows of numbers. The first column is
    /// time; the value column is `column` (by header name) or the second.
    /// Only regular files of at most [`MAX_TABLE_BYTES`] are read (not
    /// `/dev/zero`, a pipe or a file that grows while it is read), and no
    /// error quotes the file's contents (it may be any file).
    pub fn from_csv(file: &Path, column: Option<&str>) -> Result<Table, TableError> {
        let at = |line| TableError::at(file, line);
        let meta = std::fs::metadata(file).map_err(|source| TableError::Open {
            file: file.to_path_buf(),
            source,
        })?;
        if !meta.is_file() {
            return Err(at(None).problem("not a regular file".into()));
        }
        if meta.len() > MAX_TABLE_BYTES {
            return Err(at(None).problem(format!(
                "{} bytes: a table may have at most {MAX_TABLE_BYTES}",
                meta.len()
            )));
        }
        let handle = std::fs::File::open(file).map_err(|source| TableError::Open {
            file: file.to_path_buf(),
            source,
        })?;
        let mut reader = csv::ReaderBuilder::new()
            .has_headers(true)
            .trim(csv::Trim::All)
            .comment(Some(b'#'))
            .from_reader(std::io::Read::take(handle, MAX_TABLE_BYTES));
        let csv_error = |source| TableError::Csv {
            file: file.to_path_buf(),
            source,
        };
        let headers = reader.headers().map_err(csv_error)?.clone();
        let col = match column {
            None => 1,
            Some(name) => headers.iter().position(|h| h == name).ok_or_else(|| {
                // the header's names only when they look like names: the
                // first line of an arbitrary file is not echoed
                let names = headers.iter().all(|h| {
                    h.len() <= 64
                        && h.chars()
                            .all(|c| c.is_ascii_alphanumeric() || "_.[]-+/ ()".contains(c))
                });
                let known = if names {
                    format!("columns: {}", headers.iter().collect::<Vec<_>>().join(", "))
                } else {
                    format!("the header has {} fields", headers.len())
                };
                at(None).problem(format!("no column '{name}' ({known})"))
            })?,
        };
        if col == 0 {
            return Err(at(None).problem(format!(
                "column '{}' is the time column",
                column.unwrap_or_default()
            )));
        }
        let mut times = Vec::new();
        let mut values = Vec::new();
        for record in reader.records() {
            let record = record.map_err(csv_error)?;
            let line = record.position().map(|p| p.line()).unwrap_or(0);
            let num = |i: usize| -> Result<f64, TableError> {
                let s = record
                    .get(i)
                    .ok_or_else(|| at(Some(line)).problem(format!("missing column {}", i + 1)))?;
                s.parse::<f64>()
                    .ok()
                    .filter(|v| v.is_finite())
                    .ok_or_else(|| {
                        at(Some(line)).problem(format!("field {} is not a finite number", i + 1))
                    })
            };
            let t = num(0)?;
            let v = num(col)?;
            if let Some(&last) = times.last()
                && t <= last
            {
                return Err(
                    at(Some(line)).problem(format!("times must increase ({t} after {last})"))
                );
            }
            times.push(t);
            values.push(v);
        }
        if times.is_empty() {
            return Err(at(None).problem("the table has no rows".into()));
        }
        Ok(Table { times, values })
    }
}

/// The largest table file read, bytes.
pub const MAX_TABLE_BYTES: u64 = 64 << 20;

/// A signal table that cannot be used; each names the file (and the line).
#[derive(Debug, thiserror::Error)]
pub enum TableError {
    #[error("cannot read table {}: {source}", .file.display())]
    Open {
        file: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("{}: {source}", .file.display())]
    Csv {
        file: PathBuf,
        #[source]
        source: csv::Error,
    },
    #[error("{}{}: {message}", .file.display(), .line.map(|l| format!(":{l}")).unwrap_or_default())]
    Content {
        file: PathBuf,
        line: Option<u64>,
        message: String,
    },
}

/// Where in a table file a content problem is.
struct TableAt<'a> {
    file: &'a Path,
    line: Option<u64>,
}

impl TableError {
    fn at(file: &Path, line: Option<u64>) -> TableAt<'_> {
        TableAt { file, line }
    }
}

impl TableAt<'_> {
    fn problem(&self, message: String) -> TableError {
        TableError::Content {
            file: self.file.to_path_buf(),
            line: self.line,
            message,
        }
    }
}

impl Shape {
    /// The signal's value at time `t`.
    pub fn at(&self, t: f64) -> f64 {
        match self {
            Shape::Constant { value } => *value,
            Shape::Step { t0, v0, v1 } => {
                if t < *t0 {
                    *v0
                } else {
                    *v1
                }
            }
            Shape::Ramp { t0, t1, v0, v1 } => {
                if t <= *t0 {
                    *v0
                } else if t >= *t1 {
                    *v1
                } else {
                    v0 + (v1 - v0) * (t - t0) / (t1 - t0)
                }
            }
            Shape::Sine {
                amplitude,
                frequency,
                phase,
                offset,
                t0,
            } => {
                let tau = (t - t0).max(0.0);
                offset + amplitude * (2.0 * std::f64::consts::PI * frequency * tau + phase).sin()
            }
            Shape::Table { table, .. } => table.at(t),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn shapes() {
        let s = Shape::Step {
            t0: 1.0,
            v0: 0.0,
            v1: 2.0,
        };
        assert_eq!(s.at(0.99), 0.0);
        assert_eq!(s.at(1.0), 2.0);
        let r = Shape::Ramp {
            t0: 1.0,
            t1: 3.0,
            v0: 0.0,
            v1: 4.0,
        };
        assert_eq!(r.at(0.0), 0.0);
        assert_relative_eq!(r.at(2.0), 2.0);
        assert_eq!(r.at(5.0), 4.0);
        let sine = Shape::Sine {
            amplitude: 2.0,
            frequency: 0.5,
            phase: 0.0,
            offset: 1.0,
            t0: 0.0,
        };
        assert_relative_eq!(sine.at(0.5), 3.0, epsilon = 1e-12);
        assert_relative_eq!(sine.at(1.0), 1.0, epsilon = 1e-12);
        let t = Table {
            times: vec![0.0, 1.0, 3.0],
            values: vec![0.0, 10.0, 30.0],
        };
        assert_eq!(t.at(-1.0), 0.0);
        assert_relative_eq!(t.at(0.5), 5.0);
        assert_relative_eq!(t.at(2.0), 20.0);
        assert_eq!(t.at(1.0), 10.0);
        assert_eq!(t.at(9.0), 30.0);
    }
}

//! Recording of a run: named columns (t, states, inputs, diagnostics, extras) in one flat,
//! preallocated row-major buffer, written to CSV.

use crate::SimError;
use std::path::Path;

/// A table of samples with fixed column names. `push_row` copies a row without allocating
/// while the capacity given at construction lasts.
#[derive(Debug, Clone)]
pub struct Recorder {
    names: Vec<String>,
    data: Vec<f64>,
}

impl Recorder {
    /// Empty table with these columns, room for `rows` samples.
    pub fn new(names: Vec<String>, rows: usize) -> Self {
        let width = names.len();
        Recorder {
            names,
            data: Vec::with_capacity(width * rows),
        }
    }

    /// Column names.
    pub fn names(&self) -> &[String] {
        &self.names
    }

    /// Number of columns.
    pub fn width(&self) -> usize {
        self.names.len()
    }

    /// Number of recorded rows.
    pub fn rows(&self) -> usize {
        if self.names.is_empty() {
            0
        } else {
            self.data.len() / self.names.len()
        }
    }

    /// Appends one row (`row.len()` must equal the width; extra values are ignored, missing are NaN).
    pub fn push_row(&mut self, row: &[f64]) {
        let w = self.width();
        for i in 0..w {
            self.data.push(row.get(i).copied().unwrap_or(f64::NAN));
        }
    }

    /// Row `i`.
    pub fn row(&self, i: usize) -> &[f64] {
        let w = self.width();
        &self.data[i * w..(i + 1) * w]
    }

    /// Last row, if any.
    pub fn last(&self) -> Option<&[f64]> {
        let r = self.rows();
        (r > 0).then(|| self.row(r - 1))
    }

    /// Index of a column by name.
    pub fn index(&self, name: &str) -> Option<usize> {
        self.names.iter().position(|n| n == name)
    }

    /// A copy of one column (for plotting and summaries, outside the hot loop).
    pub fn column(&self, j: usize) -> Vec<f64> {
        (0..self.rows()).map(|i| self.row(i)[j]).collect()
    }

    /// A copy of a column by name (empty if absent).
    pub fn column_by_name(&self, name: &str) -> Vec<f64> {
        self.index(name).map(|j| self.column(j)).unwrap_or_default()
    }

    /// Writes the table as CSV with a header line (full round-trip precision).
    pub fn write_csv(&self, path: &Path) -> Result<(), SimError> {
        let io = |e: std::io::Error| SimError::Io {
            path: path.to_path_buf(),
            source: e,
        };
        let mut w = csv::Writer::from_path(path).map_err(|e| SimError::Csv {
            path: path.to_path_buf(),
            reason: e.to_string(),
        })?;
        let csv_err = |e: csv::Error| SimError::Csv {
            path: path.to_path_buf(),
            reason: e.to_string(),
        };
        w.write_record(&self.names).map_err(csv_err)?;
        let mut buf = Vec::with_capacity(self.width());
        for i in 0..self.rows() {
            buf.clear();
            buf.extend(self.row(i).iter().map(|v| format!("{v}")));
            w.write_record(&buf).map_err(csv_err)?;
        }
        w.flush().map_err(io)?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_columns_and_csv_round_trip() {
        let mut r = Recorder::new(vec!["t".into(), "x0".into()], 4);
        r.push_row(&[0.0, 1.5]);
        r.push_row(&[0.1, 0.1 + 0.2]);
        assert_eq!(r.rows(), 2);
        assert_eq!(r.column_by_name("x0"), vec![1.5, 0.1 + 0.2]);
        let dir = std::env::temp_dir().join(format!("ballast-rec-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("r.csv");
        r.write_csv(&p).unwrap();
        let text = std::fs::read_to_string(&p).unwrap();
        let mut lines = text.lines();
        assert_eq!(lines.next(), Some("t,x0"));
        assert_eq!(lines.next(), Some("0,1.5"));
        // Shortest round-trip representation keeps 0.30000000000000004 exactly.
        let v: f64 = lines
            .next()
            .unwrap()
            .split(',')
            .nth(1)
            .unwrap()
            .parse()
            .unwrap();
        assert_eq!(v, 0.1 + 0.2);
        std::fs::remove_dir_all(&dir).ok();
    }
}

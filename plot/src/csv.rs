//! Reader of the run's CSV files (`history.csv`, `gauges.csv`, ...): a header row of
//! column names, then rows of numbers separated by commas.

use std::path::{Path, PathBuf};

use crate::PlotError;

/// A CSV file read column by column.
#[derive(Clone, Debug, PartialEq)]
pub struct Table {
    /// The file read.
    pub path: PathBuf,
    /// Column names from the header row, trimmed.
    pub columns: Vec<String>,
    /// `data[c][r]`: column `c`, row `r`; a cell that is not a number is NaN.
    pub data: Vec<Vec<f64>>,
    /// Rows left out because their number of fields differs from the header's (e.g. the
    /// last row of an interrupted run).
    pub skipped_rows: usize,
}

impl Table {
    /// The values of the column named `name`.
    pub fn column(&self, name: &str) -> Option<&[f64]> {
        self.columns
            .iter()
            .position(|c| c == name)
            .map(|i| self.data[i].as_slice())
    }

    /// Number of rows read.
    pub fn rows(&self) -> usize {
        self.data.first().map_or(0, Vec::len)
    }
}

/// Reads the CSV file `path`. A file without a header row is an error; blank lines are
/// skipped.
pub fn read_csv(path: &Path) -> Result<Table, PlotError> {
    let text = std::fs::read_to_string(path).map_err(|e| PlotError::io(path, e))?;
    parse_csv(path, &text)
}

fn parse_csv(path: &Path, text: &str) -> Result<Table, PlotError> {
    let mut lines = text.lines().filter(|l| !l.trim().is_empty());
    let header = lines
        .next()
        .ok_or_else(|| PlotError::parse(path, "empty file: no header row"))?;
    let columns: Vec<String> = header.split(',').map(|c| c.trim().to_owned()).collect();
    let mut data = vec![Vec::new(); columns.len()];
    let mut skipped_rows = 0;
    let mut row = Vec::with_capacity(columns.len());
    for line in lines {
        row.clear();
        row.extend(
            line.split(',')
                .map(|v| v.trim().parse::<f64>().unwrap_or(f64::NAN)),
        );
        if row.len() != columns.len() {
            skipped_rows += 1;
            continue;
        }
        for (column, &v) in data.iter_mut().zip(&row) {
            column.push(v);
        }
    }
    Ok(Table {
        path: path.to_owned(),
        columns,
        data,
        skipped_rows,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn history_parses_by_column() {
        let text =
            "t,dt,kinetic_j,total_j\n0e0,1e-9,6.2e3,6.2e3\n1e-7,1e-9,6.1e3,NaN\n\n2e-7,1e-9\n";
        let t = parse_csv(Path::new("history.csv"), text).unwrap();
        assert_eq!(t.columns, ["t", "dt", "kinetic_j", "total_j"]);
        assert_eq!(t.rows(), 2);
        assert_eq!(t.skipped_rows, 1);
        assert_eq!(t.column("kinetic_j").unwrap(), [6.2e3, 6.1e3]);
        assert!(t.column("total_j").unwrap()[1].is_nan());
        assert!(t.column("missing").is_none());
    }

    #[test]
    fn empty_file_is_an_error_naming_it() {
        let e = parse_csv(Path::new("runs/x/gauges.csv"), "\n").unwrap_err();
        assert!(e.to_string().contains("gauges.csv"), "{e}");
        let t = parse_csv(Path::new("h.csv"), "t,a").unwrap();
        assert_eq!(t.rows(), 0);
    }
}

//! A small reader for the numeric CSV tables of the deck aerodynamics (static coefficients,
//! flutter derivatives, admittance): a header of column names, then rows of numbers. Blank
//! lines and lines starting with `#` are skipped; errors name the file, the line and the column.

use std::path::Path;

use anyhow::{bail, Context, Result};

/// A numeric table read from CSV.
#[derive(Debug, Clone, PartialEq)]
pub struct NumericTable {
    /// The file, for messages.
    pub origin: String,
    /// Column names as written (trimmed).
    pub columns: Vec<String>,
    /// Rows of values, one per data line.
    pub rows: Vec<Vec<f64>>,
    /// 1-based line number of each row.
    pub lines: Vec<usize>,
}

impl NumericTable {
    /// Reads `path`; every field must be a finite number.
    pub fn read(path: &Path) -> Result<Self> {
        let text = std::fs::read_to_string(path)
            .with_context(|| format!("cannot read {}", path.display()))?;
        Self::parse(&text, &path.display().to_string())
    }

    /// Parses CSV text; `origin` names it in messages.
    pub fn parse(text: &str, origin: &str) -> Result<Self> {
        let mut lines = text
            .lines()
            .enumerate()
            .filter(|(_, l)| !l.trim().is_empty() && !l.trim_start().starts_with('#'));
        let Some((_, head)) = lines.next() else {
            bail!("{origin}: the file is empty (expected a header line of column names)");
        };
        let columns: Vec<String> = head.split(',').map(|s| s.trim().to_string()).collect();
        let mut rows = Vec::new();
        let mut numbers = Vec::new();
        for (i, l) in lines {
            let fields: Vec<&str> = l.split(',').map(str::trim).collect();
            if fields.len() != columns.len() {
                bail!(
                    "{origin}:{}: {} fields, but the header has {} columns",
                    i + 1,
                    fields.len(),
                    columns.len()
                );
            }
            let mut row = Vec::with_capacity(fields.len());
            for (f, c) in fields.iter().zip(&columns) {
                match f.parse::<f64>() {
                    Ok(v) if v.is_finite() => row.push(v),
                    _ => bail!(
                        "{origin}:{}: column `{c}`: `{f}` is not a finite number",
                        i + 1
                    ),
                }
            }
            rows.push(row);
            numbers.push(i + 1);
        }
        if rows.is_empty() {
            bail!("{origin}: no data rows below the header");
        }
        Ok(Self {
            origin: origin.to_string(),
            columns,
            rows,
            lines: numbers,
        })
    }

    /// Index of the column whose name matches `name` (case-insensitive).
    pub fn find(&self, name: &str) -> Option<usize> {
        self.columns
            .iter()
            .position(|c| c.eq_ignore_ascii_case(name))
    }

    /// The values of column `i`.
    pub fn column(&self, i: usize) -> Vec<f64> {
        self.rows.iter().map(|r| r[i]).collect()
    }

    /// The values of the column named `name`, or an error naming the file and the columns.
    pub fn required(&self, name: &str) -> Result<Vec<f64>> {
        match self.find(name) {
            Some(i) => Ok(self.column(i)),
            None => bail!(
                "{}: no column `{name}` (the header has {:?})",
                self.origin,
                self.columns
            ),
        }
    }

    /// Checks that column `i` is strictly increasing; names the first offending line.
    pub fn check_increasing(&self, i: usize) -> Result<()> {
        for r in 1..self.rows.len() {
            if self.rows[r][i] <= self.rows[r - 1][i] {
                bail!(
                    "{}:{}: column `{}` must be strictly increasing ({} after {})",
                    self.origin,
                    self.lines[r],
                    self.columns[i],
                    self.rows[r][i],
                    self.rows[r - 1][i]
                );
            }
        }
        Ok(())
    }
}

/// Linear interpolation of `y(x)` on increasing `x`; outside the table the end values hold.
/// Returns (segment index k, weight of point k + 1) for reuse across columns.
pub fn bracket(x: &[f64], v: f64) -> (usize, f64) {
    let n = x.len();
    if n == 1 || v <= x[0] {
        return (0, 0.0);
    }
    if v >= x[n - 1] {
        return (n - 2, 1.0);
    }
    let k = x.partition_point(|&xi| xi <= v) - 1;
    (k, (v - x[k]) / (x[k + 1] - x[k]))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_and_names_bad_fields() {
        let t = NumericTable::parse("# c\nK, h1\n0.1, 2\n\n0.2, 3\n", "t.csv").unwrap();
        assert_eq!(t.columns, ["K", "h1"]);
        assert_eq!(t.rows, vec![vec![0.1, 2.0], vec![0.2, 3.0]]);
        assert_eq!(t.lines, vec![3, 5]);
        assert_eq!(t.find("H1"), Some(1));
        let e = NumericTable::parse("K,h1\n0.1,x\n", "t.csv").unwrap_err();
        assert!(e.to_string().contains("t.csv:2: column `h1`"), "{e}");
        let e = NumericTable::parse("K,h1\n0.1\n", "t.csv").unwrap_err();
        assert!(e.to_string().contains("t.csv:2: 1 fields"), "{e}");
        let t = NumericTable::parse("K\n0.2\n0.1\n", "t.csv").unwrap();
        assert!(t
            .check_increasing(0)
            .unwrap_err()
            .to_string()
            .contains("t.csv:3"));
        assert_eq!(bracket(&[0.0, 1.0, 3.0], 2.0), (1, 0.5));
        assert_eq!(bracket(&[0.0, 1.0, 3.0], -1.0), (0, 0.0));
        assert_eq!(bracket(&[0.0, 1.0, 3.0], 5.0), (1, 1.0));
    }
}

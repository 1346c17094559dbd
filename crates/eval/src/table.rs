//! A small plain-text table formatter with aligned columns.

use crate::paper_tables::MeanRmse;
use crate::stats::Stats;

/// A plain-text table: a header row and data rows, rendered with aligned columns.
/// Cells that parse as numbers (or are a placeholder such as `-`) are right-aligned,
/// other cells left-aligned.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Table {
    headers: Vec<String>,
    rows: Vec<Vec<String>>,
}

impl Table {
    /// A table with the given column headers.
    pub fn new<I, S>(headers: I) -> Self
    where
        I: IntoIterator<Item = S>,
        S: Into<String>,
    {
        Self {
            headers: headers.into_iter().map(Into::into).collect(),
            rows: Vec::new(),
        }
    }

    /// Appends a row. Missing cells are left empty; extra cells widen the table.
    pub fn add_row<I, S>(&mut self, cells: I) -> &mut Self
    where
        I: IntoIterator<Item = S>,
        S: Into<String>,
    {
        self.rows.push(cells.into_iter().map(Into::into).collect());
        self
    }

    /// Number of data rows.
    pub fn len(&self) -> usize {
        self.rows.len()
    }

    /// Whether the table has no data rows.
    pub fn is_empty(&self) -> bool {
        self.rows.is_empty()
    }

    /// Renders the table: header, a dashed separator, then the rows; columns separated by
    /// two spaces, every line ends with `\n`, no trailing spaces.
    pub fn render(&self) -> String {
        let ncol = self
            .rows
            .iter()
            .map(Vec::len)
            .chain(std::iter::once(self.headers.len()))
            .max()
            .unwrap_or(0);
        let width = |c: usize| {
            std::iter::once(&self.headers)
                .chain(&self.rows)
                .filter_map(|r| r.get(c))
                .map(|s| s.chars().count())
                .max()
                .unwrap_or(0)
        };
        let widths: Vec<usize> = (0..ncol).map(width).collect();
        let mut out = String::new();
        let mut line = |cells: &[String], is_header: bool| {
            let mut l = String::new();
            for (c, w) in widths.iter().enumerate() {
                let cell = cells.get(c).map(String::as_str).unwrap_or("");
                let pad = w - cell.chars().count();
                if c > 0 {
                    l.push_str("  ");
                }
                if !is_header && looks_numeric(cell) {
                    l.extend(std::iter::repeat(' ').take(pad));
                    l.push_str(cell);
                } else {
                    l.push_str(cell);
                    l.extend(std::iter::repeat(' ').take(pad));
                }
            }
            out.push_str(l.trim_end());
            out.push('\n');
        };
        line(&self.headers, true);
        let sep: Vec<String> = widths.iter().map(|w| "-".repeat(*w)).collect();
        line(&sep, true);
        for r in &self.rows {
            line(r, false);
        }
        out
    }
}

impl std::fmt::Display for Table {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.render())
    }
}

fn looks_numeric(s: &str) -> bool {
    let t = s.trim();
    t == "-" || t == "n/a" || t.replace('\u{2212}', "-").parse::<f64>().is_ok()
}

/// Formats `x` with `decimals` decimals; `-` for NaN.
pub fn fmt_f64(x: f64, decimals: usize) -> String {
    if x.is_nan() {
        "-".to_string()
    } else {
        format!("{x:.decimals$}")
    }
}

/// Formats an optional value with `decimals` decimals; `-` for `None` or NaN.
pub fn fmt_opt(x: Option<f64>, decimals: usize) -> String {
    x.map_or_else(|| "-".to_string(), |v| fmt_f64(v, decimals))
}

/// One row of a paper-versus-ours comparison (see [`comparison_table`]).
#[derive(Debug, Clone, PartialEq)]
pub struct ComparisonRow {
    /// Quantity name, e.g. `"roll [deg]"`.
    pub label: String,
    /// The paper's mean and RMSE, if the paper reports this quantity.
    pub paper: Option<MeanRmse>,
    /// Our statistics, if available.
    pub ours: Option<Stats>,
}

/// A table with columns `quantity | paper mean | paper RMSE | mean | RMSE | σ | max |abs|`
/// (values with 4 decimals, `-` where missing), to print the paper's tables beside ours.
pub fn comparison_table(rows: &[ComparisonRow]) -> Table {
    let mut t = Table::new([
        "quantity",
        "paper mean",
        "paper RMSE",
        "mean",
        "RMSE",
        "std",
        "max |err|",
    ]);
    for r in rows {
        let o = r.ours;
        t.add_row([
            r.label.clone(),
            fmt_opt(r.paper.map(|p| p.mean), 4),
            fmt_opt(r.paper.map(|p| p.rmse), 4),
            fmt_opt(o.map(|s| s.mean), 4),
            fmt_opt(o.map(|s| s.rmse), 4),
            fmt_opt(o.map(|s| s.std), 4),
            fmt_opt(o.map(|s| s.max_abs), 4),
        ]);
    }
    t
}

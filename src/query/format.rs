//! Rendering of query answers: an aligned text table (with a units row), CSV with
//! flattened list columns and unit-carrying headers, or JSON records.
use std::io::{self, Write};
use std::str::FromStr;

use polars::prelude::*;

use super::{QueryError, Table, columns};

/// How `cdpr query` prints its answer.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum OutputFormat {
    /// Aligned columns with a units row, for people.
    #[default]
    Table,
    /// CSV: lists flattened to `anchor1_x_m, …`, headers carry units.
    Csv,
    /// A JSON array of objects, lists as arrays, NaN/inf as null.
    Json,
}

impl FromStr for OutputFormat {
    type Err = QueryError;
    fn from_str(s: &str) -> Result<Self, QueryError> {
        match s {
            "table" => Ok(OutputFormat::Table),
            "csv" => Ok(OutputFormat::Csv),
            "json" => Ok(OutputFormat::Json),
            o => Err(QueryError::Invalid(format!(
                "unknown --format `{o}`; use table, csv or json"
            ))),
        }
    }
}

/// One cell of an answer.
#[derive(Debug, Clone, PartialEq)]
pub enum Cell {
    Null,
    Bool(bool),
    Int(i64),
    UInt(u64),
    Float(f64),
    Str(String),
    List(Vec<Cell>),
}

impl Cell {
    /// Converts a polars value.
    pub fn from_any(v: &AnyValue) -> Cell {
        match v {
            AnyValue::Null => Cell::Null,
            AnyValue::Boolean(b) => Cell::Bool(*b),
            AnyValue::UInt8(x) => Cell::UInt(*x as u64),
            AnyValue::UInt16(x) => Cell::UInt(*x as u64),
            AnyValue::UInt32(x) => Cell::UInt(*x as u64),
            AnyValue::UInt64(x) => Cell::UInt(*x),
            AnyValue::Int8(x) => Cell::Int(*x as i64),
            AnyValue::Int16(x) => Cell::Int(*x as i64),
            AnyValue::Int32(x) => Cell::Int(*x as i64),
            AnyValue::Int64(x) => Cell::Int(*x),
            AnyValue::Float32(x) => Cell::Float(*x as f64),
            AnyValue::Float64(x) => Cell::Float(*x),
            AnyValue::String(s) => Cell::Str(s.to_string()),
            AnyValue::StringOwned(s) => Cell::Str(s.to_string()),
            AnyValue::List(s) => Cell::List(
                (0..s.len())
                    .map(|i| s.get(i).map(|v| Cell::from_any(&v)).unwrap_or(Cell::Null))
                    .collect(),
            ),
            other => Cell::Str(other.to_string()),
        }
    }

    fn is_numeric(&self) -> bool {
        matches!(self, Cell::Int(_) | Cell::UInt(_) | Cell::Float(_))
    }

    /// Short human form: floats to 6 significant digits.
    pub fn human(&self) -> String {
        match self {
            Cell::Null => "-".into(),
            Cell::Bool(b) => b.to_string(),
            Cell::Int(x) => x.to_string(),
            Cell::UInt(x) => x.to_string(),
            Cell::Float(x) => human_f64(*x),
            Cell::Str(s) => s.clone(),
            Cell::List(v) => format!(
                "[{}]",
                v.iter().map(Cell::human).collect::<Vec<_>>().join(", ")
            ),
        }
    }

    /// Exact form for CSV: floats in Rust's shortest round-trip notation, null empty.
    pub fn exact(&self) -> String {
        match self {
            Cell::Null => String::new(),
            Cell::Float(x) => exact_f64(*x),
            Cell::Str(s) => csv_quote(s),
            Cell::List(_) => csv_quote(&self.human()),
            other => other.human(),
        }
    }

    fn json(&self) -> serde_json::Value {
        use serde_json::Value;
        match self {
            Cell::Null => Value::Null,
            Cell::Bool(b) => Value::Bool(*b),
            Cell::Int(x) => Value::from(*x),
            Cell::UInt(x) => Value::from(*x),
            Cell::Float(x) => serde_json::Number::from_f64(*x)
                .map(Value::Number)
                .unwrap_or(Value::Null),
            Cell::Str(s) => Value::String(s.clone()),
            Cell::List(v) => Value::Array(v.iter().map(Cell::json).collect()),
        }
    }
}

/// A float to 6 significant digits, scientific outside [1e-3, 1e6).
pub fn human_f64(x: f64) -> String {
    if x == 0.0 {
        return "0".into();
    }
    if !x.is_finite() {
        return x.to_string();
    }
    let a = x.abs();
    if !(1e-3..1e6).contains(&a) {
        let s = format!("{x:.4e}");
        // 1.2300e5 -> 1.23e5
        if let Some((m, e)) = s.split_once('e') {
            let m = if m.contains('.') {
                m.trim_end_matches('0').trim_end_matches('.')
            } else {
                m
            };
            return format!("{m}e{e}");
        }
        return s;
    }
    let decimals = (5 - a.log10().floor() as i32).clamp(0, 8) as usize;
    let s = format!("{x:.decimals$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

/// A float exactly (shortest representation that parses back to the same bits).
pub fn exact_f64(x: f64) -> String {
    if x.is_nan() {
        "NaN".into()
    } else if x.is_infinite() {
        if x > 0.0 { "inf".into() } else { "-inf".into() }
    } else {
        format!("{x:?}")
    }
}

/// Quotes a CSV field when it holds a comma, a quote or a line break.
pub fn csv_quote(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

fn cells(df: &DataFrame) -> Result<Vec<Vec<Cell>>, QueryError> {
    let mut out = Vec::with_capacity(df.width());
    for c in df.columns() {
        let c = c.as_materialized_series();
        let mut v = Vec::with_capacity(c.len());
        for i in 0..c.len() {
            v.push(Cell::from_any(&c.get(i)?));
        }
        out.push(v);
    }
    Ok(out)
}

/// Writes a frame in `format`. `table` supplies units for headers (None: no units).
pub fn write_frame(
    df: &DataFrame,
    table: Option<Table>,
    format: OutputFormat,
    w: &mut dyn Write,
) -> Result<(), QueryError> {
    let f = Cells {
        names: df
            .get_column_names()
            .iter()
            .map(|s| s.to_string())
            .collect(),
        cols: cells(df)?,
        rows: df.height(),
        table,
    };
    match format {
        OutputFormat::Table => f.write_table(w),
        OutputFormat::Csv => f.write_csv(w),
        OutputFormat::Json => f.write_json(w),
    }
    .map_err(|source| QueryError::Io {
        path: "<output>".into(),
        source,
    })
}

/// A frame as cells, column by column, ready to print.
struct Cells {
    names: Vec<String>,
    cols: Vec<Vec<Cell>>,
    rows: usize,
    /// Where units and flat CSV names come from (None: no units).
    table: Option<Table>,
}

impl Cells {
    /// The unit of column `n` (`""` for none or dimensionless); list elements such as
    /// `tau3` take their list's unit.
    fn unit_of(&self, n: &str) -> String {
        let Some(t) = self.table else {
            return String::new();
        };
        let u = match columns::list_element(n) {
            Some((base, _)) if columns::doc(t, n).is_none() => columns::unit(t, &base),
            _ => columns::unit(t, n),
        };
        if u == "1" {
            String::new()
        } else {
            u.to_string()
        }
    }

    /// Aligned columns: names, a `[unit]` line when any column has one, a rule, the rows.
    fn write_table(&self, w: &mut dyn Write) -> io::Result<()> {
        let text: Vec<Vec<String>> = self
            .cols
            .iter()
            .map(|c| c.iter().map(Cell::human).collect())
            .collect();
        let units: Vec<String> = self
            .names
            .iter()
            .map(|n| match self.unit_of(n) {
                u if u.is_empty() => u,
                u => format!("[{}]", columns::pretty_unit(&u)),
            })
            .collect();
        let widths: Vec<usize> = (0..self.names.len())
            .map(|j| {
                text[j]
                    .iter()
                    .map(|s| s.chars().count())
                    .chain([self.names[j].chars().count(), units[j].chars().count()])
                    .max()
                    .unwrap_or(0)
            })
            .collect();
        let numeric: Vec<bool> = self
            .cols
            .iter()
            .map(|c| c.iter().any(Cell::is_numeric))
            .collect();
        let line = |vals: &[String]| aligned_line(vals, &widths, &numeric);
        writeln!(w, "{}", line(&self.names))?;
        if units.iter().any(|u| !u.is_empty()) {
            writeln!(w, "{}", line(&units))?;
        }
        let rule: Vec<String> = widths.iter().map(|&n| "-".repeat(n)).collect();
        writeln!(w, "{}", rule.join("  "))?;
        for i in 0..self.rows {
            let vals: Vec<String> = text.iter().map(|c| c[i].clone()).collect();
            writeln!(w, "{}", line(&vals))?;
        }
        Ok(())
    }

    /// Per column, the length of its longest list (None: not a list column).
    fn list_widths(&self) -> Vec<Option<usize>> {
        self.cols
            .iter()
            .map(|c| {
                c.iter()
                    .filter_map(|v| match v {
                        Cell::List(l) => Some(l.len()),
                        _ => None,
                    })
                    .max()
            })
            .collect()
    }

    /// CSV header: flat names with units; a list column becomes one column per element.
    fn csv_header(&self, widths: &[Option<usize>]) -> Vec<String> {
        let mut header = Vec::new();
        for (n, width) in self.names.iter().zip(widths) {
            match (*width, self.table) {
                (Some(k), Some(t)) => {
                    header.extend((1..=k).map(|i| columns::flat_list_name(t, n, i)))
                }
                (Some(k), None) => header.extend((1..=k).map(|i| format!("{n}{i}"))),
                (None, Some(t)) if columns::doc(t, n).is_some() => {
                    header.push(columns::flat_scalar_name(t, n))
                }
                (None, _) => header.push(n.clone()),
            }
        }
        header
    }

    /// CSV with exact numbers; lists are flattened to one column per element, as wide as
    /// the longest list (shorter lists leave empty fields).
    fn write_csv(&self, w: &mut dyn Write) -> io::Result<()> {
        let widths = self.list_widths();
        let header = self.csv_header(&widths);
        let quoted: Vec<String> = header.iter().map(|h| csv_quote(h)).collect();
        writeln!(w, "{}", quoted.join(","))?;
        for i in 0..self.rows {
            let mut fields = Vec::with_capacity(header.len());
            for (c, width) in self.cols.iter().zip(&widths) {
                match (*width, &c[i]) {
                    (Some(k), Cell::List(l)) => {
                        fields.extend((0..k).map(|e| l.get(e).map(Cell::exact).unwrap_or_default()))
                    }
                    (Some(k), _) => fields.extend(std::iter::repeat_n(String::new(), k)),
                    (None, v) => fields.push(v.exact()),
                }
            }
            writeln!(w, "{}", fields.join(","))?;
        }
        Ok(())
    }

    /// A JSON array of one object per row.
    fn write_json(&self, w: &mut dyn Write) -> io::Result<()> {
        let records: Vec<serde_json::Value> = (0..self.rows)
            .map(|i| {
                let m: serde_json::Map<String, serde_json::Value> = self
                    .names
                    .iter()
                    .zip(&self.cols)
                    .map(|(n, c)| (n.clone(), c[i].json()))
                    .collect();
                serde_json::Value::Object(m)
            })
            .collect();
        serde_json::to_writer_pretty(&mut *w, &records)?;
        writeln!(w)
    }
}

/// One line of an aligned table: numeric columns right-aligned, others left-aligned (the
/// last one unpadded), two spaces between columns.
fn aligned_line(vals: &[String], widths: &[usize], numeric: &[bool]) -> String {
    let mut s = String::new();
    for (j, v) in vals.iter().enumerate() {
        if j > 0 {
            s.push_str("  ");
        }
        let pad = widths[j].saturating_sub(v.chars().count());
        if numeric[j] {
            s.extend(std::iter::repeat_n(' ', pad));
            s.push_str(v);
        } else {
            s.push_str(v);
            if j + 1 < vals.len() {
                s.extend(std::iter::repeat_n(' ', pad));
            }
        }
    }
    s.trim_end().to_string()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn human_numbers_are_short() {
        assert_eq!(human_f64(0.123456789), "0.123457");
        assert_eq!(human_f64(1.75), "1.75");
        assert_eq!(human_f64(123456.7), "123457");
        assert_eq!(human_f64(2.5e6), "2.5e6");
        assert_eq!(human_f64(-1.0e-5), "-1e-5");
        assert_eq!(human_f64(150000.0), "150000");
    }

    #[test]
    fn exact_numbers_round_trip() {
        for x in [0.1, 1.0 / 3.0, 1e-300, 6.02e23, -0.0, 123.456] {
            assert_eq!(exact_f64(x).parse::<f64>().unwrap().to_bits(), x.to_bits());
        }
    }

    #[test]
    fn csv_flattens_lists_with_units() {
        let ax = Series::new("anchor_x".into(), [Series::new("".into(), [1.0f64, -1.0])]);
        let df = DataFrame::new(
            1,
            vec![
                Column::new("job_id".into(), [7u64]),
                ax.into(),
                Column::new("area".into(), [0.25f64]),
                Column::new("failure".into(), ["motor:1@1.75"]),
            ],
        )
        .unwrap();
        let mut out = Vec::new();
        write_frame(&df, Some(Table::Jobs), OutputFormat::Csv, &mut out).unwrap();
        let s = String::from_utf8(out).unwrap();
        assert_eq!(
            s,
            "job_id,anchor1_x_m,anchor2_x_m,area_m2,failure\n7,1.0,-1.0,0.25,motor:1@1.75\n"
        );
        let mut out = Vec::new();
        write_frame(&df, Some(Table::Jobs), OutputFormat::Table, &mut out).unwrap();
        let s = String::from_utf8(out).unwrap();
        assert!(s.contains("[m²]"), "{s}");
        assert!(s.contains("[1, -1]"), "{s}");
        let mut out = Vec::new();
        write_frame(&df, Some(Table::Jobs), OutputFormat::Json, &mut out).unwrap();
        let v: serde_json::Value = serde_json::from_slice(&out).unwrap();
        assert_eq!(v[0]["anchor_x"][1], -1.0);
    }
}

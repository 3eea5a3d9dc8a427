//! The spec layer shared by sweep, trajectory, optimisation and plot specs: one error type
//! that names `file:line: field`, the line lookup, typed readers of numbers and swept
//! values, and the validated building blocks of [`blocks`] (name, robot kind, `[cable]`,
//! points, rails, grid axes, failure modes, tension policies).
//!
//! Two ways to locate an error: a serde-derived raw spec keeps [`toml::Spanned`] values and
//! reports with [`Source::err`] (span → line); a reader of an uninterpreted table (read
//! through serde by [`table`]'s blocks) returns a [`FieldError`] (field path + message)
//! that [`Source::locate`] turns into a [`SpecError`] by looking the path up in the text.
pub mod blocks;
pub mod dynamics;
pub mod interference;
mod locate;
mod swept;
pub mod table;
pub mod words;
pub mod wrench_set;

pub use locate::{key_path_at, line_of, line_of_path, numbered};
pub use swept::{DecimalSteps, MAX_DECIMALS, Swept, decimals, range_len};

use std::ops::Range;
use thiserror::Error;
use toml::Spanned;

/// Why a spec was rejected: the file, the field path (e.g. `grid.x.step`), the line.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum SpecError {
    #[error("{file}: cannot read the spec: {message}")]
    Read { file: String, message: String },
    #[error("{file}{}: {}: {message}", line.map(|l| format!(":{l}")).unwrap_or_default(), numbered(field))]
    Invalid {
        file: String,
        field: String,
        line: Option<usize>,
        message: String,
    },
}

impl SpecError {
    /// The field path the error is about (empty for read errors).
    pub fn field(&self) -> &str {
        match self {
            SpecError::Read { .. } => "",
            SpecError::Invalid { field, .. } => field,
        }
    }
    /// The 1-based TOML line, where known.
    pub fn line(&self) -> Option<usize> {
        match self {
            SpecError::Read { .. } => None,
            SpecError::Invalid { line, .. } => *line,
        }
    }
    /// The message without file, line and field.
    pub fn message(&self) -> &str {
        match self {
            SpecError::Read { message, .. } | SpecError::Invalid { message, .. } => message,
        }
    }
}

/// A complaint about one field (a dotted path like `plots[2].jobs`), not yet placed in a
/// file: [`Source::locate`] adds the file and line.
#[derive(Debug, Clone, PartialEq)]
pub struct FieldError {
    pub field: String,
    pub message: String,
}

impl FieldError {
    pub fn new(field: impl Into<String>, message: impl Into<String>) -> FieldError {
        FieldError {
            field: field.into(),
            message: message.into(),
        }
    }
    /// The same complaint about `prefix.field` (e.g. an `[optimize]` reader's `population`
    /// becomes `optimize.population`).
    pub fn under(self, prefix: &str) -> FieldError {
        FieldError {
            field: format!("{prefix}.{}", self.field),
            ..self
        }
    }
}

impl std::error::Error for FieldError {}

impl std::fmt::Display for FieldError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}: {}", numbered(&self.field), self.message)
    }
}

/// Reads a spec file; the error names the file.
pub fn read_text(path: &std::path::Path) -> Result<String, SpecError> {
    std::fs::read_to_string(path).map_err(|e| SpecError::Read {
        file: path.display().to_string(),
        message: e.to_string(),
    })
}

/// A spec's text and the file it came from: turns spans, field paths and TOML errors
/// into [`SpecError`]s.
#[derive(Clone, Copy, Debug)]
pub struct Source<'a> {
    pub file: &'a str,
    pub text: &'a str,
}

impl<'a> Source<'a> {
    pub fn new(file: &'a str, text: &'a str) -> Source<'a> {
        Source { file, text }
    }

    /// An error at a known span (or none).
    pub fn err(
        &self,
        field: impl Into<String>,
        span: Option<Range<usize>>,
        msg: impl Into<String>,
    ) -> SpecError {
        SpecError::Invalid {
            file: self.file.to_string(),
            field: field.into(),
            line: span.map(|s| line_of(self.text, s.start)),
            message: msg.into(),
        }
    }

    /// An error about the field at dotted `field`, its line looked up in the text.
    pub fn at(&self, field: impl Into<String>, msg: impl Into<String>) -> SpecError {
        let field = field.into();
        SpecError::Invalid {
            file: self.file.to_string(),
            line: line_of_path(self.text, &field),
            field,
            message: msg.into(),
        }
    }

    /// [`Source::at`] for a [`FieldError`].
    pub fn locate(&self, e: FieldError) -> SpecError {
        self.at(e.field, e.message)
    }

    /// A TOML syntax or type error, with the key path at its position.
    pub fn toml(&self, e: &toml::de::Error) -> SpecError {
        let span = e.span();
        let field = span
            .clone()
            .map(|s| key_path_at(self.text, s.start))
            .unwrap_or_default();
        self.err(field, span, words::plain(e.message()))
    }

    /// Deserializes the whole text into `T` (a raw spec), errors located.
    pub fn parse<T: serde::de::DeserializeOwned>(&self) -> Result<T, SpecError> {
        toml::from_str(self.text).map_err(|e| self.toml(&e))
    }

    /// A spanned number that must be finite.
    pub fn finite(&self, field: &str, v: &Spanned<f64>) -> Result<f64, SpecError> {
        finite(field, *v.get_ref()).map_err(|e| self.err(e.field, Some(v.span()), e.message))
    }

    /// A spanned number that must be finite and > 0.
    pub fn positive(&self, field: &str, v: &Spanned<f64>) -> Result<f64, SpecError> {
        positive(field, *v.get_ref()).map_err(|e| self.err(e.field, Some(v.span()), e.message))
    }

    /// A spanned number that must be finite and >= 0.
    pub fn non_negative(&self, field: &str, v: &Spanned<f64>) -> Result<f64, SpecError> {
        non_negative(field, *v.get_ref()).map_err(|e| self.err(e.field, Some(v.span()), e.message))
    }

    /// The values of a swept field: each finite; a list non-empty; a range by [`range`].
    pub fn swept(&self, field: &str, v: &Spanned<Swept<f64>>) -> Result<Vec<f64>, SpecError> {
        swept_values(field, v.get_ref()).map_err(|e| self.err(e.field, Some(v.span()), e.message))
    }
}

/// `v` if finite.
pub fn finite(field: &str, v: f64) -> Result<f64, FieldError> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(FieldError::new(
            field,
            format!("{v} is not a finite number"),
        ))
    }
}

/// `v` if finite and > 0.
pub fn positive(field: &str, v: f64) -> Result<f64, FieldError> {
    if finite(field, v)? > 0.0 {
        Ok(v)
    } else {
        Err(FieldError::new(field, format!("{v} must be > 0")))
    }
}

/// `v` if finite and >= 0.
pub fn non_negative(field: &str, v: f64) -> Result<f64, FieldError> {
    if finite(field, v)? >= 0.0 {
        Ok(v)
    } else {
        Err(FieldError::new(field, format!("{v} must be >= 0")))
    }
}

/// Each coordinate of a point finite.
pub fn finite_point<const D: usize>(field: &str, p: [f64; D]) -> Result<[f64; D], FieldError> {
    for (i, x) in p.iter().enumerate() {
        finite(&format!("{field}[{i}]"), *x)?;
    }
    Ok(p)
}

/// The values of a swept field (see [`Swept`]).
pub fn swept_values(field: &str, v: &Swept<f64>) -> Result<Vec<f64>, FieldError> {
    let fin = |x: f64, what: &str| -> Result<f64, FieldError> {
        if x.is_finite() {
            Ok(x)
        } else {
            Err(FieldError::new(
                field,
                format!("{what} is {x}: it must be a finite number"),
            ))
        }
    };
    match v {
        Swept::Value(x) => Ok(vec![fin(*x, "the value")?]),
        Swept::List(l) => {
            if l.is_empty() {
                return Err(FieldError::new(
                    field,
                    "the list is empty: give at least one value",
                ));
            }
            l.iter().map(|x| fin(*x, "a list value")).collect()
        }
        Swept::Range { start, stop, step } => range(
            field,
            fin(*start, "start")?,
            fin(*stop, "stop")?,
            fin(*step, "step")?,
        ),
    }
}

/// The values `start + i*step` up to `stop` (within step/1000), as decimals
/// ([`DecimalSteps`]); the step must be > 0, the range non-empty and at most 1e8 values long.
pub fn range(field: &str, start: f64, stop: f64, step: f64) -> Result<Vec<f64>, FieldError> {
    if step <= 0.0 {
        return Err(FieldError::new(
            format!("{field}.step"),
            format!("step is {step}: it must be > 0 (ranges run upwards from start to stop)"),
        ));
    }
    if stop < start - step * 1e-3 {
        return Err(FieldError::new(
            field,
            format!("empty range: stop = {stop} is below start = {start}; swap them"),
        ));
    }
    let n = range_len(start, stop, step);
    if n > 100_000_000 {
        return Err(FieldError::new(
            field,
            format!("the range has {n} values; use a larger step"),
        ));
    }
    let steps = DecimalSteps::new(start, step);
    Ok((0..n).map(|i| steps.at(i as u32)).collect())
}

/// The one spelling from `choices` (`(name, value)`) that `given` is, or an error that
/// lists them: `'x' is not a {what}: use "a", "b" or "c"`.
pub fn one_of<T: Copy>(
    field: &str,
    what: &str,
    given: &str,
    choices: &[(&str, T)],
) -> Result<T, FieldError> {
    if let Some((_, v)) = choices.iter().find(|(n, _)| *n == given) {
        return Ok(*v);
    }
    let names: Vec<String> = choices.iter().map(|(n, _)| format!("\"{n}\"")).collect();
    let list = match names.len() {
        0 => String::new(),
        1 => names[0].clone(),
        n => format!("{} or {}", names[..n - 1].join(", "), names[n - 1]),
    };
    Err(FieldError::new(
        field,
        format!("'{given}' is not a {what}: use {list}"),
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn readers_name_the_field() {
        assert_eq!(positive("dt", 0.5), Ok(0.5));
        assert_eq!(
            positive("dt", 0.0).unwrap_err().to_string(),
            "dt: 0 must be > 0"
        );
        assert_eq!(
            finite("robot.mass", f64::NAN).unwrap_err().to_string(),
            "robot.mass: NaN is not a finite number"
        );
        assert_eq!(
            range("grid.x", 0.0, 1.0, 0.0).unwrap_err().field,
            "grid.x.step"
        );
        assert_eq!(
            range("a", 0.0, 1.0, 0.25).unwrap(),
            vec![0.0, 0.25, 0.5, 0.75, 1.0]
        );
        assert_eq!(
            one_of("k", "kind", "3d", &[("2t", 1), ("1r2t", 2)])
                .unwrap_err()
                .message,
            "'3d' is not a kind: use \"2t\" or \"1r2t\""
        );
    }

    #[test]
    fn located_errors_carry_file_and_line() {
        let text = "name = \"x\"\n[optimize]\npopulation = 1\n";
        let s = Source::new("a.toml", text);
        let e = s.locate(FieldError::new("population", "is 1").under("optimize"));
        assert_eq!(e.to_string(), "a.toml:3: optimize.population: is 1");
        let e = s.at("grid", "missing");
        assert_eq!(e.to_string(), "a.toml: grid: missing");
    }
}

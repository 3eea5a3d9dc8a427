//! serde's and toml's type errors (`invalid type: string "a", expected f64`) in the
//! spec layer's words (`expected a number, found the text "a"`).

/// `msg` with serde's wording replaced: `invalid type`, `invalid length`, `invalid value`
/// and `unknown variant` become "expected …, found …" sentences, and Rust type names
/// (`f64`, `u32`, `struct RawAxis`) become what a spec writer types. Other messages are
/// returned unchanged.
pub fn plain(msg: &str) -> String {
    let msg = msg.trim();
    if let Some(rest) = msg.strip_prefix("invalid type: ") {
        let (found, expected) = split_expected(rest);
        return sentence(expected, &found_words(found));
    }
    if let Some(rest) = msg.strip_prefix("invalid length ") {
        let (n, expected) = split_expected(rest);
        let n = n.trim();
        let found = if n == "1" {
            "1 value".to_string()
        } else {
            format!("{n} values")
        };
        return sentence(expected, &found);
    }
    if let Some(rest) = msg.strip_prefix("invalid value: ") {
        let (found, expected) = split_expected(rest);
        return sentence(expected, &found_words(found));
    }
    if let Some(rest) = msg.strip_prefix("unknown variant ") {
        let (found, expected) = split_expected(rest);
        let expected = expected.map(|e| e.replace('`', "\""));
        let found = found.replace('`', "\"");
        return match expected {
            Some(e) => format!("unknown value {found}; expected {e}"),
            None => format!("unknown value {found}"),
        };
    }
    msg.to_string()
}

/// `"string \"a\", expected f64"` → (`string "a"`, Some(`f64`)).
fn split_expected(s: &str) -> (&str, Option<&str>) {
    match s.split_once(", expected ") {
        Some((found, exp)) => (found, Some(exp)),
        None => (s, None),
    }
}

fn sentence(expected: Option<&str>, found: &str) -> String {
    match expected {
        Some(e) => format!("expected {}, found {found}", expected_words(e)),
        None => format!("found {found}, which does not fit here"),
    }
}

/// What serde found, as a spec writer sees it.
fn found_words(found: &str) -> String {
    let found = found.trim();
    let quoted = |s: &str| s.trim_matches('`').to_string();
    if let Some(v) = found.strip_prefix("string ") {
        format!("the text {v}")
    } else if let Some(v) = found.strip_prefix("integer ") {
        format!("the whole number {}", quoted(v))
    } else if let Some(v) = found.strip_prefix("floating point ") {
        format!("the number {}", quoted(v))
    } else if let Some(v) = found.strip_prefix("boolean ") {
        quoted(v)
    } else {
        match found {
            "sequence" => "a list".into(),
            "map" => "a table".into(),
            "unit value" => "nothing".into(),
            other => other.replace('`', "\""),
        }
    }
}

/// What serde expected, in spec words.
fn expected_words(e: &str) -> String {
    let e = e.trim();
    match e {
        "f64" | "f32" => "a number".into(),
        "u8" | "u16" | "u32" | "u64" | "usize" => "a whole number ≥ 0".into(),
        "i8" | "i16" | "i32" | "i64" | "isize" => "a whole number".into(),
        "a boolean" | "bool" => "true or false".into(),
        "a string" | "a borrowed string" => "a text in quotes".into(),
        "a sequence" => "a list".into(),
        "a map" => "a table".into(),
        "a character" => "one character".into(),
        _ if e.starts_with("struct ") || e.starts_with("enum ") => "a table".into(),
        _ if e.starts_with("a sequence of length ") || e.starts_with("an array of length ") => {
            let n = e.rsplit(' ').next().unwrap_or("");
            format!("a list of {n} values")
        }
        _ if e.starts_with("a tuple of size ") => {
            let n = e.rsplit(' ').next().unwrap_or("");
            format!("a list of {n} values")
        }
        _ => e.replace('`', "\""),
    }
}

#[cfg(test)]
mod tests {
    use super::plain;

    #[test]
    fn serde_type_errors_read_as_spec_words() {
        let cases = [
            (
                r#"invalid type: string "heavy", expected f64"#,
                r#"expected a number, found the text "heavy""#,
            ),
            (
                "invalid type: boolean `true`, expected f64",
                "expected a number, found true",
            ),
            (
                "invalid type: integer `3`, expected a string",
                "expected a text in quotes, found the whole number 3",
            ),
            (
                "invalid type: floating point `1.5`, expected u32",
                "expected a whole number ≥ 0, found the number 1.5",
            ),
            (
                "invalid type: sequence, expected struct RawAxis",
                "expected a table, found a list",
            ),
            (
                "invalid length 2, expected a sequence of length 3",
                "expected a list of 3 values, found 2 values",
            ),
            (
                "unknown variant `maxstiffness`, expected one of `max-stiffness`, `centroid`",
                r#"unknown value "maxstiffness"; expected one of "max-stiffness", "centroid""#,
            ),
            (
                "invalid type: boolean `true`, expected a height, a list of heights (m) or a column name",
                "expected a height, a list of heights (m) or a column name, found true",
            ),
            ("missing field `kind`", "missing field `kind`"),
        ];
        for (serde, ours) in cases {
            assert_eq!(plain(serde), ours, "{serde}");
        }
    }
}

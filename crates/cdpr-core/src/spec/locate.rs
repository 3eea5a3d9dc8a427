//! Where a field is in spec text: byte offset -> line, offset -> dotted key path, and
//! dotted key path -> line (through the spanned TOML document).
use toml::Spanned;
use toml::de::{DeTable, DeValue};

/// 1-based line of byte offset `pos` in `text`.
pub fn line_of(text: &str, pos: usize) -> usize {
    text[..pos.min(text.len())]
        .bytes()
        .filter(|b| *b == b'\n')
        .count()
        + 1
}

/// A field path as a user reads it: each `cables[i]` (counted from 0, as TOML arrays are)
/// gains the cable number counted from 1, `cables[1].anchor` -> `cables[1] (cable 2).anchor`.
pub fn numbered(field: &str) -> String {
    const KEY: &str = "cables[";
    let mut out = String::with_capacity(field.len() + 12);
    let mut rest = field;
    while let Some(k) = rest.find(KEY) {
        let after = &rest[k + KEY.len()..];
        let digits = after.bytes().take_while(u8::is_ascii_digit).count();
        let index = after[..digits].parse::<usize>().ok();
        match (index, after[digits..].starts_with(']')) {
            (Some(i), true) => {
                let end = k + KEY.len() + digits + 1;
                out.push_str(&rest[..end]);
                rest = &rest[end..];
                // Already numbered (a path made with this function): once is enough.
                if !rest.starts_with(" (cable ") {
                    out.push_str(&format!(" (cable {})", i + 1));
                }
            }
            _ => {
                out.push_str(&rest[..k + KEY.len()]);
                rest = after;
            }
        }
    }
    out.push_str(rest);
    out
}

/// Best-effort dotted key path (e.g. `cables[2].at.step`) of the key or value at byte `pos`.
pub fn key_path_at(text: &str, pos: usize) -> String {
    let pos = pos.min(text.len());
    let mut header = String::new();
    let mut counts: std::collections::HashMap<String, usize> = Default::default();
    let mut line_start = 0;
    for line in text[..pos].split_inclusive('\n') {
        let end = line_start + line.len();
        if end > pos || (end == pos && !line.ends_with('\n')) {
            break;
        }
        let t = line.trim();
        if let Some(name) = t.strip_prefix("[[").and_then(|r| r.split("]]").next()) {
            let name = name.trim().to_string();
            let c = counts.entry(name.clone()).or_insert(0);
            header = format!("{name}[{c}]");
            *c += 1;
        } else if let Some(name) = t.strip_prefix('[').and_then(|r| r.split(']').next()) {
            header = name.trim().to_string();
        }
        line_start = end;
    }
    let line = &text[line_start..];
    let line = line.split('\n').next().unwrap_or("");
    let t = line.trim();
    if t.starts_with('[') {
        // The error is about a table header.
        let name = t
            .trim_start_matches('[')
            .split(']')
            .next()
            .unwrap_or("")
            .trim();
        return name.to_string();
    }
    // Extend to the end of the token at pos, then walk keys and braces.
    let mut upto = pos - line_start;
    let bytes = line.as_bytes();
    while upto < bytes.len() && (bytes[upto].is_ascii_alphanumeric() || bytes[upto] == b'_') {
        upto += 1;
    }
    let prefix = &line[..upto.min(line.len())];
    let mut stack: Vec<String> = Vec::new();
    let mut current: Option<String> = None;
    let mut token = String::new();
    let mut in_str = false;
    let mut depth_list = 0;
    for ch in prefix.chars() {
        if in_str {
            if ch == '"' {
                in_str = false;
            }
            continue;
        }
        match ch {
            '"' => in_str = true,
            '#' => break,
            '=' => {
                current = Some(token.trim().to_string());
                token.clear();
            }
            '{' => {
                if let Some(c) = current.take() {
                    stack.push(c);
                }
                token.clear();
            }
            '}' => {
                stack.pop();
                current = None;
                token.clear();
            }
            '[' => depth_list += 1,
            ']' => depth_list -= 1,
            ',' if depth_list == 0 => {
                current = None;
                token.clear();
            }
            c if c.is_alphanumeric() || c == '_' || c == '-' => token.push(c),
            _ => {
                if !token.is_empty() && current.is_some() {
                    token.clear();
                }
            }
        }
    }
    let last = current.or_else(|| {
        let t = token.trim();
        (!t.is_empty()).then(|| t.to_string())
    });
    let mut parts: Vec<String> = Vec::new();
    if !header.is_empty() {
        parts.push(header);
    }
    parts.extend(stack);
    if let Some(l) = last {
        parts.push(l);
    }
    parts.join(".")
}

/// One step of a field path: a key, or an index into an array.
enum Step<'a> {
    Key(&'a str),
    Index(usize),
}

/// `plots[2].jobs` -> [Key(plots), Index(2), Key(jobs)].
fn steps(path: &str) -> Vec<Step<'_>> {
    let mut out = Vec::new();
    for part in path.split('.') {
        let (key, mut rest) = match part.find('[') {
            Some(i) => (&part[..i], &part[i..]),
            None => (part, ""),
        };
        if !key.is_empty() {
            out.push(Step::Key(key));
        }
        while let Some(r) = rest.strip_prefix('[') {
            let Some(end) = r.find(']') else { break };
            if let Ok(i) = r[..end].trim().parse() {
                out.push(Step::Index(i));
            }
            rest = &r[end + 1..];
        }
    }
    out
}

/// 1-based line of the field at dotted `path` (e.g. `optimize.polish.tol`, `plots[2].jobs`),
/// or of its nearest ancestor present in the text when the field itself is missing; None
/// when the text is not TOML or nothing of the path is there.
pub fn line_of_path(text: &str, path: &str) -> Option<usize> {
    let doc = DeTable::parse(text).ok()?;
    let mut table = doc.get_ref();
    let mut value: Option<&Spanned<DeValue>> = None;
    let mut best: Option<usize> = None;
    for step in steps(path) {
        match step {
            Step::Key(k) => {
                if let Some(v) = value {
                    match v.get_ref() {
                        DeValue::Table(t) => table = t,
                        _ => break,
                    }
                }
                let Some((key, v)) = table.iter().find(|(key, _)| key.get_ref().as_ref() == k)
                else {
                    break;
                };
                best = Some(key.span().start);
                value = Some(v);
            }
            Step::Index(i) => {
                let Some(DeValue::Array(a)) = value.map(|v| v.get_ref()) else {
                    break;
                };
                let Some(v) = a.get(i) else { break };
                if v.span().end > v.span().start {
                    best = Some(v.span().start);
                }
                value = Some(v);
            }
        }
    }
    best.map(|pos| line_of(text, pos))
}

#[cfg(test)]
mod tests {
    use super::*;

    const TEXT: &str = "name = \"x\"\n[optimize]\npopulation = 20\npolish = { tol = 0 }\n[[plots]]\nkind = \"map\"\n[[plots]]\nkind = \"curve\"\nx = \"a\"\n";

    #[test]
    fn cable_paths_gain_the_number_from_one() {
        assert_eq!(numbered("cables[1].anchor"), "cables[1] (cable 2).anchor");
        assert_eq!(numbered("cables[0]"), "cables[0] (cable 1)");
        assert_eq!(
            numbered("cables[11].rail.circle"),
            "cables[11] (cable 12).rail.circle"
        );
        assert_eq!(numbered("cables"), "cables");
        let once = numbered("cables[1].at");
        assert_eq!(numbered(&once), once);
        assert_eq!(numbered("plots[1].x"), "plots[1].x");
        assert_eq!(numbered("cables[x].at"), "cables[x].at");
        assert_eq!(
            numbered("a.cables[2].b.cables[0]"),
            "a.cables[2] (cable 3).b.cables[0] (cable 1)"
        );
    }

    #[test]
    fn lines_of_paths() {
        assert_eq!(line_of_path(TEXT, "name"), Some(1));
        assert_eq!(line_of_path(TEXT, "optimize.population"), Some(3));
        assert_eq!(line_of_path(TEXT, "optimize.polish.tol"), Some(4));
        assert_eq!(line_of_path(TEXT, "plots[1].x"), Some(9));
        assert_eq!(line_of_path(TEXT, "plots[0].kind"), Some(6));
        // A missing field: its nearest ancestor.
        assert_eq!(line_of_path(TEXT, "optimize.seed"), Some(2));
        assert_eq!(line_of_path(TEXT, "grid.x"), None);
    }

    #[test]
    fn key_paths_of_offsets() {
        let t = "[grid]\nx = { start = 0, stp = 1 }\n";
        let pos = t.find("stp").unwrap();
        assert_eq!(key_path_at(t, pos), "grid.x.stp");
        assert_eq!(line_of(t, pos), 2);
    }
}

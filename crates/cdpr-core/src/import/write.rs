//! The sweep spec of an [`Imported`] robot: a header comment (source files, units, where p
//! is, what was taken, guessed and ignored), then `name`, `[robot]`, `[cable]` (the rope and
//! the tension bounds most cables share), one `[[cables]]` entry per cable (overriding the
//! bounds where they differ) and `[grid]`. Numbers are written in Rust's shortest
//! round-trip form, so the spec holds the file's values exactly.
use super::{AxisRange, Imported};
use std::fmt::Write;

/// A point of the robot's dimension.
fn point(p: [f64; 3], spatial: bool) -> String {
    if spatial {
        format!("[{:?}, {:?}, {:?}]", p[0], p[1], p[2])
    } else {
        format!("[{:?}, {:?}]", p[0], p[1])
    }
}

fn axis(a: AxisRange) -> String {
    if a.step == 0.0 {
        format!("{:?}", a.start)
    } else {
        format!(
            "{{ start = {:?}, stop = {:?}, step = {:?} }}",
            a.start, a.stop, a.step
        )
    }
}

/// The most common value (the first of equally common ones).
fn most_common(v: impl Iterator<Item = f64> + Clone) -> f64 {
    let mut best = (0, f64::NAN);
    for x in v.clone() {
        let n = v.clone().filter(|y| *y == x).count();
        if n > best.0 {
            best = (n, x);
        }
    }
    best.1
}

/// Comment lines `# <label>: <text>` wrapped at about 92 columns.
fn notes(out: &mut String, label: &str, items: &[String]) {
    for item in items {
        let mut line = format!("# {label}:");
        for word in item.split(' ') {
            if line.len() + word.len() + 1 > 92 {
                writeln!(out, "{line}").unwrap();
                line = "#  ".to_string();
            }
            line.push(' ');
            line.push_str(word);
        }
        writeln!(out, "{line}").unwrap();
    }
}

/// The spec text of `r`.
pub fn spec_text(r: &Imported) -> String {
    let spatial = r.kind.is_spatial();
    let mut s = String::new();
    let files: Vec<String> = r
        .sources
        .iter()
        .map(|p| {
            p.file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_default()
        })
        .collect();
    writeln!(
        s,
        "# {} imported by `cdpr import` from {} ({}).",
        r.name,
        r.format.as_str(),
        files.join(", ")
    )
    .unwrap();
    writeln!(
        s,
        "# Units: SI as in the file (m, kg, N, Pa). The platform point p (the grid's x, y, z) is"
    )
    .unwrap();
    writeln!(
        s,
        "# where the weight acts, as the statics assume (MODEL-DYNAMICS sec. 1): see below."
    )
    .unwrap();
    notes(&mut s, "Took", &r.took);
    notes(&mut s, "Guessed", &r.guessed);
    notes(&mut s, "Ignored", &r.ignored);
    writeln!(s, "name = \"{}\"", r.name).unwrap();
    writeln!(s, "\n[robot]\nkind = \"{}\"\nmass = {:?}", r.kind, r.mass).unwrap();
    writeln!(s, "g = {:?}", r.g).unwrap();
    let tau_min = most_common(r.cables.iter().map(|c| c.tau_min));
    let tau_max = most_common(r.cables.iter().map(|c| c.tau_max));
    writeln!(
        s,
        "\n[cable]\nE = {:?}\ndiameter = {:?}\nlc = {:?}\ntau_min = {tau_min:?}\ntau_max = {tau_max:?}",
        r.rope.e, r.rope.diameter, r.rope.lc
    )
    .unwrap();
    for c in &r.cables {
        writeln!(s, "\n[[cables]]   # {}", c.label).unwrap();
        writeln!(s, "anchor = {}", point(c.anchor, spatial)).unwrap();
        if !r.kind.is_point_mass() {
            writeln!(s, "attach = {}", point(c.attach, spatial)).unwrap();
        }
        if c.tau_min != tau_min {
            writeln!(s, "tau_min = {:?}", c.tau_min).unwrap();
        }
        if c.tau_max != tau_max {
            writeln!(s, "tau_max = {:?}", c.tau_max).unwrap();
        }
    }
    writeln!(s, "\n[grid]").unwrap();
    writeln!(s, "x = {}", axis(r.grid[0])).unwrap();
    writeln!(s, "y = {}", axis(r.grid[1])).unwrap();
    if spatial {
        writeln!(s, "z = {}", axis(r.grid[2])).unwrap();
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_common_value_goes_to_the_cable_table() {
        assert_eq!(most_common([720.0, 200.0, 720.0].into_iter()), 720.0);
        assert_eq!(most_common([1.0, 2.0].into_iter()), 1.0);
    }

    #[test]
    fn long_notes_wrap_as_comments() {
        let mut s = String::new();
        notes(&mut s, "Took", &["word ".repeat(40)]);
        assert!(
            s.lines().all(|l| l.starts_with('#') && l.len() <= 100),
            "{s}"
        );
        assert!(s.lines().count() > 1);
    }
}

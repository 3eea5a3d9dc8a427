//! The `[[plots]]` entries against the sweep they belong to: job ids in its plan, a poses
//! table for maps, index names and z values of its robot, and columns of its jobs table.
use super::super::index;
use super::super::slices::{Pick, count_problem};
use super::super::zgrid::ZGrid;
use super::{Check, Entry, JobSel, Kind, Maps, err, read_entries};
use crate::lake::TableSchema;
use crate::query::Table;
use crate::query::columns::{documented, list_element};
use crate::spec::{Source, SpecError};
use crate::sweep::Spec;

/// Why `name` is not a column of the jobs table this spec writes (None if it is): a
/// documented column, or one element of a per-cable list (`anchor3_x`, `rail3_at`, ...)
/// of a cable that exists and, for `rail_at`, rides a rail.
fn job_column_problem(spec: &Spec, name: &str) -> Option<String> {
    // The table this sweep writes: jobs.v1 for planar robots, jobs.v2 for spatial ones,
    // jobs.v3 with interference or frequencies.
    let docs = &TableSchema::jobs_of(spec.kind.is_spatial(), spec.v3_tables()).columns;
    if docs.iter().any(|c| c.name == name) {
        return None;
    }
    if documented(Table::Jobs).iter().any(|c| c.name == name) {
        return Some(format!(
            "`{name}` is a column of spatial lakes only (jobs.v2), and this sweep's robot is {} (planar, jobs.v1); plot a jobs.v1 column (schemas/jobs.v1.json lists them)",
            spec.kind.as_str().to_uppercase()
        ));
    }
    let n = spec.cables.len();
    let rails = spec.rail_cables();
    let rail_names = || {
        let r: Vec<String> = rails.iter().map(|i| format!("rail{}_at", i + 1)).collect();
        if r.is_empty() {
            "none: no cable is on a rail".to_string()
        } else {
            r.join(", ")
        }
    };
    if let Some((base, i)) = list_element(name)
        && docs
            .iter()
            .any(|c| c.name == base && c.ty.starts_with("list"))
    {
        if i >= n {
            return Some(format!(
                "`{name}` names cable {}, but the robot has cables 1..={n}",
                i + 1
            ));
        }
        if base == "rail_at" && !rails.contains(&i) {
            return Some(format!(
                "`{name}`: cable {} has a fixed anchor, so it has no rail position; the rail columns are {}",
                i + 1,
                rail_names()
            ));
        }
        return None;
    }
    let scalars: Vec<&str> = docs
        .iter()
        .filter(|c| !c.ty.starts_with("list"))
        .map(|c| c.name.as_str())
        .collect();
    Some(format!(
        "`{name}` is not a column of the jobs table; use one of {}, anchorN_x, anchorN_y (N = 1..={n}) or {}",
        scalars.join(", "),
        rail_names()
    ))
}

/// The columns an entry reads, by field.
fn entry_columns(k: &Kind) -> Vec<(&'static str, &str)> {
    match k {
        Kind::Map(Maps { jobs, .. }) => match jobs {
            JobSel::Best(c) => vec![("best", c.as_str())],
            _ => Vec::new(),
        },
        Kind::Curve { x, y, series, .. } => {
            let mut v = vec![("x", x.as_str()), ("y", y.as_str())];
            if let Some(s) = series {
                v.push(("series", s.as_str()));
            }
            v
        }
        Kind::Surface { x, y, z, .. } => {
            vec![("x", x.as_str()), ("y", y.as_str()), ("z", z.as_str())]
        }
    }
}

/// Checks an entry against the sweep it belongs to: job ids in the plan, a poses table
/// for maps, and columns that the jobs table has.
fn check_against(e: &Entry, spec: &Spec, jobs: u64) -> Check<()> {
    if let Kind::Map(Maps {
        jobs: sel,
        indices,
        slices,
        z,
        ..
    }) = &e.kind
    {
        let what = if slices.is_some() { "slices" } else { "map" };
        if !spec.poses {
            return Err(err(
                e.n,
                "kind",
                format!(
                    "kind = \"{what}\" needs the value at every pose, and this sweep writes no poses table: set [output] poses = true, or drop this entry"
                ),
            ));
        }
        check_slices(e.n, spec, indices, slices.as_ref(), *z)?;
        if let JobSel::Ids { field, ids } = sel
            && let Some(bad) = ids.iter().find(|&&j| j >= jobs)
        {
            return Err(err(
                e.n,
                field,
                format!(
                    "job {bad} is outside the plan: the sweep has jobs 0..={} (`cdpr plan` lists them)",
                    jobs.saturating_sub(1)
                ),
            ));
        }
    }
    for (f, c) in entry_columns(&e.kind) {
        if let Some(m) = job_column_problem(spec, c) {
            return Err(err(e.n, f, m));
        }
    }
    Ok(())
}

/// A map's or slices entry's indices, `z` and `count` against the robot kind and the
/// grid's z values.
fn check_slices(
    n: usize,
    spec: &Spec,
    indices: &[String],
    slices: Option<&Pick>,
    z: Option<f64>,
) -> Check<()> {
    let kind = spec.kind.as_str();
    if let Some(p) = indices.iter().find_map(|i| index::problem(i, kind)) {
        return Err(err(n, "index", p));
    }
    if indices.iter().any(|i| i == "f1") && !spec.analysis.frequencies {
        return Err(err(
            n,
            "index",
            "index `f1` needs the natural frequencies: set [analysis] frequencies = true in the sweep",
        ));
    }
    let planar = |f: &str, what: &str| {
        err(
            n,
            f,
            format!(
                "{what} is for spatial robots (3t, 3r3t), and this sweep's robot is {} (planar): its map is one plane",
                kind.to_uppercase()
            ),
        )
    };
    let grid = spec.grid_z.map(|a| ZGrid::from_axis(a.start, a.step, a.n));
    match (slices, &grid) {
        (Some(_), None) => Err(planar("kind", "kind = \"slices\"")),
        (None, None) if z.is_some() => Err(planar("z", "z (a horizontal slice)")),
        (None, Some(g)) => match z.map(|z| g.pick(z)) {
            Some(Err(m)) => Err(err(n, "z", m)),
            _ => Ok(()),
        },
        (Some(Pick::Count(k)), Some(_)) => match count_problem(*k) {
            Some(m) => Err(err(n, "count", m)),
            None => Ok(()),
        },
        (Some(Pick::Values(v)), Some(g)) => {
            if let Some(m) = count_problem(v.len()) {
                return Err(err(n, "z", m));
            }
            g.pick_all(v).map(|_| ()).map_err(|m| err(n, "z", m))
        }
        _ => Ok(()),
    }
}

/// Checks the `[[plots]]` of `spec` before anything is computed: fields, kinds, index
/// names, filters, and against the sweep (`jobs` in its plan): job ids in the plan, a
/// poses table for maps and existing columns. Errors name `file:line: plots[i].field`.
pub fn check_plots(spec: &Spec, jobs: u64) -> Result<(), SpecError> {
    let file = spec.file.display().to_string();
    let src = Source::new(&file, &spec.text);
    for e in read_entries(&src)? {
        check_against(&e, spec, jobs).map_err(|e| src.locate(e))?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn checks_against_the_sweep() {
        const SPEC: &str = r#"name = "p"
[robot]
kind = "2t"
mass = 0
[cable]
E = 57.3e9
diameter = 0.0015
tau_min = 5.0
tau_max = 500.0
[[cables]]
anchor = [0.0, 1.0]
[[cables]]
rail = { circle = { center = [0.0, 0.0], radius = 1.0 } }
at = [150, 200]
[[cables]]
anchor = [0.5, -0.8]
[grid]
x = { start = -0.5, stop = 0.5, step = 0.5 }
y = { start = -0.5, stop = 0.5, step = 0.5 }
[output]
poses = true
[[plots]]
kind = "map"
index = "kx"
job = 1
[[plots]]
kind = "curve"
x = "rail2_at"
y = "area"
"#;
        let check = |text: &str| {
            let s = Spec::from_str_at(text, std::path::Path::new("p.toml")).unwrap();
            check_plots(&s, 2).map_err(|e| e.to_string())
        };
        check(SPEC).unwrap();
        let cases = [
            (
                "job = 1",
                "job = 2",
                "p.toml:25: plots[0].job: job 2 is outside the plan: the sweep has jobs 0..=1",
            ),
            (
                "job = 1",
                "jobs = [0, 7]",
                "p.toml:25: plots[0].jobs: job 7 is outside the plan",
            ),
            (
                "poses = true",
                "poses = false",
                "p.toml:23: plots[0].kind: kind = \"map\" needs the value at every pose",
            ),
            (
                "x = \"rail2_at\"",
                "x = \"rail1_at\"",
                "p.toml:28: plots[1].x: `rail1_at`: cable 1 has a fixed anchor, so it has no rail position; the rail columns are rail2_at",
            ),
            (
                "x = \"rail2_at\"",
                "x = \"rail4_at\"",
                "p.toml:28: plots[1].x: `rail4_at` names cable 4, but the robot has cables 1..=3",
            ),
            (
                "y = \"area\"",
                "y = \"areas\"",
                "p.toml:29: plots[1].y: `areas` is not a column of the jobs table",
            ),
            (
                "y = \"area\"",
                "y = \"volume\"",
                "p.toml:29: plots[1].y: `volume` is a column of spatial lakes only (jobs.v2), and this sweep's robot is 2T (planar, jobs.v1)",
            ),
            (
                "y = \"area\"",
                "y = \"area\"\nseries = \"colour\"",
                "p.toml:30: plots[1].series: `colour` is not a column",
            ),
        ];
        for (from, to, want) in cases {
            let e = check(&SPEC.replace(from, to)).unwrap_err();
            assert!(e.starts_with(want), "{to}: {e}");
        }
        // Every element form of a list column of an existing cable is accepted.
        for x in ["anchor3_x", "anchor1_y_m", "rail_at[2]", "phi_deg"] {
            check(&SPEC.replace("x = \"rail2_at\"", &format!("x = \"{x}\""))).unwrap();
        }
    }
}

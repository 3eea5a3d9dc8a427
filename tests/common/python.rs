//! DuckDB, through Python, for the `*duckdb*` tests: an independent reader of the lake.
//! `.ci/run` installs duckdb into a virtual environment and sets `CDPR_PYTHON` to its
//! interpreter; without it, `python3`. The tests are `#[ignore]`d so that a plain
//! `cargo test` does not need Python; `.ci/run` runs them (`--include-ignored`).
use std::process::Command;

/// The Python interpreter that has duckdb: `$CDPR_PYTHON`, else `python3`.
pub fn python() -> String {
    std::env::var("CDPR_PYTHON").unwrap_or_else(|_| "python3".to_string())
}

/// Runs `sql` in DuckDB and returns its rows as JSON arrays. Panics (the test fails)
/// when Python or duckdb is missing.
pub fn duckdb(sql: &str) -> Vec<Vec<serde_json::Value>> {
    let script = format!(
        "import duckdb, json\nrows = duckdb.sql({sql:?}).fetchall()\nprint(json.dumps([list(r) for r in rows]))"
    );
    let py = python();
    let o = Command::new(&py)
        .args(["-c", &script])
        .output()
        .unwrap_or_else(|e| {
            panic!("{py}: {e} (set CDPR_PYTHON to a Python with duckdb, or run .ci/run)")
        });
    assert!(
        o.status.success(),
        "DuckDB query failed with {py} (set CDPR_PYTHON to a Python with duckdb; .ci/run \
         makes one): {}\nSQL: {sql}",
        String::from_utf8_lossy(&o.stderr)
    );
    serde_json::from_slice(&o.stdout).unwrap_or_else(|e| {
        panic!(
            "DuckDB output is not JSON ({e}): {}",
            String::from_utf8_lossy(&o.stdout)
        )
    })
}

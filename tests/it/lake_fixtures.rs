//! Byte identity of the lake: `tests/fixtures/lakes/` holds four small sweeps (2T on four
//! cables with a rail and every failure kind, the 1R2T rectangle, a 3T crane with a
//! failure, IPAnema 1 with a swept roll and a failure), each spec beside the lake that
//! cdpr wrote for it at commit a8cd2fa, before the workspace split, re-pinned when grid
//! coordinates became the spec's decimals (issue 22: coordinates moved by an ulp or two,
//! and what is computed from them by rounding). Today's binary must
//! write the same files: every byte of every data page, and the same footer but for the
//! one value that is a wall-clock reading (`cdpr.elapsed_s`).
//!
//! A change that is meant to change a lake (issue 22's decimal grid coordinates, say)
//! re-pins the fixture: `cdpr sweep tests/fixtures/lakes/<name>.toml --out
//! tests/fixtures/lakes`, and the commit says why.

use crate::common::*;
use parquet::file::metadata::ParquetMetaDataReader;
use std::path::{Path, PathBuf};

const FIXTURES: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fixtures/lakes");
/// The only footer entry that may differ between two runs of the same sweep.
const CLOCK_KEY: &str = "cdpr.elapsed_s";

/// Every file under `dir`, relative to it, sorted.
fn tree(dir: &Path) -> Vec<PathBuf> {
    fn walk(root: &Path, d: &Path, out: &mut Vec<PathBuf>) {
        for e in std::fs::read_dir(d).unwrap().flatten() {
            let p = e.path();
            if p.is_dir() {
                walk(root, &p, out);
            } else {
                out.push(p.strip_prefix(root).unwrap().to_path_buf());
            }
        }
    }
    let mut out = Vec::new();
    walk(dir, dir, &mut out);
    out.sort();
    out
}

/// The footer of a Parquet file as text, without the wall-clock entry, and where the
/// footer starts.
fn footer(path: &Path, bytes: &[u8]) -> (String, usize) {
    let n = bytes.len();
    assert!(n > 12 && &bytes[n - 4..] == b"PAR1", "not a Parquet file");
    let len = u32::from_le_bytes(bytes[n - 8..n - 4].try_into().unwrap()) as usize;
    let start = n - 8 - len;
    let meta = ParquetMetaDataReader::new()
        .parse_and_finish(&std::fs::File::open(path).unwrap())
        .unwrap();
    let fm = meta.file_metadata();
    let kv: Vec<String> = fm
        .key_value_metadata()
        .into_iter()
        .flatten()
        .filter(|kv| kv.key != CLOCK_KEY)
        .map(|kv| format!("{}={:?}", kv.key, kv.value))
        .collect();
    let text = format!(
        "version {} rows {} created_by {:?}\nschema {:?}\nkv {kv:?}\nrow groups {:?}",
        fm.version(),
        fm.num_rows(),
        fm.created_by(),
        fm.schema_descr(),
        meta.row_groups()
    );
    (text, start)
}

/// Panics unless `new` equals `old` byte for byte (Parquet: data pages byte for byte,
/// footers equal but for [`CLOCK_KEY`]).
fn assert_same_file(old: &Path, new: &Path) {
    let a = std::fs::read(old).unwrap();
    let b = std::fs::read(new).unwrap();
    if old.extension().is_some_and(|e| e == "parquet") {
        let (fa, sa) = footer(old, &a);
        let (fb, sb) = footer(new, &b);
        assert!(
            sa == sb && a[..sa] == b[..sb],
            "{}: data pages differ from the fixture's",
            new.display()
        );
        assert_eq!(
            fa,
            fb,
            "{}: footer differs from the fixture's",
            new.display()
        );
    } else {
        assert!(a == b, "{}: differs from the fixture's", new.display());
    }
}

fn check_fixture(name: &str) {
    let fixtures = Path::new(FIXTURES);
    let t = tempfile::tempdir().unwrap();
    let spec = fixtures.join(format!("{name}.toml"));
    ok(&[
        "sweep",
        spec.to_str().unwrap(),
        "--out",
        t.path().to_str().unwrap(),
    ]);
    let (old, new) = (fixtures.join(name), t.path().join(name));
    let files = tree(&old);
    assert!(
        files.len() >= 3,
        "{name}: fixture has {} files",
        files.len()
    );
    assert_eq!(files, tree(&new), "{name}: the lake's files");
    for f in &files {
        assert_same_file(&old.join(f), &new.join(f));
    }
}

#[test]
fn planar_2t_lake_is_byte_identical() {
    check_fixture("planar_2t");
}

#[test]
fn planar_1r2t_lake_is_byte_identical() {
    check_fixture("planar_1r2t");
}

#[test]
fn spatial_3t_lake_is_byte_identical() {
    check_fixture("spatial_3t");
}

#[test]
fn spatial_3r3t_lake_is_byte_identical() {
    check_fixture("spatial_3r3t");
}

/// The comparison itself: one flipped bit in a data page is caught.
#[test]
fn the_comparison_sees_one_byte() {
    let fixtures = Path::new(FIXTURES);
    let old = fixtures.join("spatial_3t/poses/part-b00000000.parquet");
    let t = tempfile::tempdir().unwrap();
    let bytes = std::fs::read(&old).unwrap();
    let (_, start) = footer(&old, &bytes);
    let mut flipped = bytes.clone();
    flipped[start / 2] ^= 1;
    let f = t.path().join("flipped.parquet");
    std::fs::write(&f, &flipped).unwrap();
    let r = std::panic::catch_unwind(|| assert_same_file(&old, &f));
    assert!(r.is_err(), "a flipped data byte must fail");
    assert_same_file(&old, &old);
}

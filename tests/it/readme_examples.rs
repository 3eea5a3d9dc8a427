//! README's spec reference is a spec that `cdpr plan` accepts, as written.
use crate::common::{ok, write_spec};

/// The first ```toml block after `heading` in README.md.
fn toml_block_after(heading: &str) -> String {
    let readme = include_str!("../../README.md");
    let at = readme
        .find(heading)
        .unwrap_or_else(|| panic!("README has no {heading:?}"));
    let rest = &readme[at..];
    let start = rest.find("```toml\n").expect("a ```toml block") + "```toml\n".len();
    let len = rest[start..].find("```").expect("the block's end");
    rest[start..start + len].to_string()
}

#[test]
fn spec_reference_plans() {
    let dir = tempfile::tempdir().unwrap();
    let spec = write_spec(
        dir.path(),
        "reference.toml",
        &toml_block_after("### Spec reference"),
    );
    let out = ok(&["plan", spec.to_str().unwrap()]);
    // 72 circle positions x 3 segment fractions x 2 fy values x 3 failure modes.
    assert!(
        out.contains(
            "jobs     1,296 = cables[1] (cable 2).at 72 x cables[2] (cable 3).at 3 x wrench.fy 2 x failure.modes 3"
        ),
        "plan output does not report the 1296 jobs of the reference spec:\n{out}"
    );
}

#[test]
fn spatial_spec_reference_plans() {
    let dir = tempfile::tempdir().unwrap();
    let spec = write_spec(
        dir.path(),
        "spatial.toml",
        &toml_block_after("### Spatial sweeps"),
    );
    let out = ok(&["plan", spec.to_str().unwrap()]);
    // 5 post positions x 2 ring positions x 2 fz values; 21 x 21 x 21 poses.
    assert!(
        out.contains(
            "jobs     20 = cables[1] (cable 2).at 5 x cables[2] (cable 3).at 2 x wrench.fz 2"
        ),
        "{out}"
    );
    assert!(
        out.contains("x 21 z values from 0.5 step 0.1 = 9,261 poses per job"),
        "{out}"
    );
    assert!(out.contains("21 x 21 = 441 poses per z slice"), "{out}");
}

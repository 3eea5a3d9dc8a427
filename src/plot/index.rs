//! The indices a map can show, which robot kinds have each, and how each is read from
//! the poses table.
//!
//! Most indices are poses columns. The deflections come from the compliance columns
//! `c_<row><col>` (MODEL.md §5, MODEL-SPATIAL §5: "deflection under a unit wrench along j:
//! column j of C"); a map shows the length of that column's translational part:
//! - planar (2t, 1r2t; C symmetric, the lake keeps its upper triangle):
//!   `defl_x = |(c_xx, c_xy)|`, `defl_y = |(c_xy, c_yy)|` [m/N],
//!   `defl_rz = |(c_xrz, c_yrz)|` [m/(N·m)];
//! - spatial (3t, 3r3t; C = K⁻¹ of the complete K, not symmetric for 3r3t):
//!   `defl_j = |(c_xj, c_yj, c_zj)|` for j = x, y, z [m/N] and, for 3r3t, j = rx, ry, rz
//!   [m/(N·m)], e.g. `defl_x = |(c_xx, c_yx, c_zx)|`.
use polars::prelude::*;

/// One map index: its name, what it is, its unit and the kinds that have it.
pub struct IndexDef {
    /// The `--index` name.
    pub name: &'static str,
    /// What it is, for titles.
    pub label: &'static str,
    /// Its unit (schema spelling).
    pub unit: &'static str,
    /// The robot kinds whose poses have it.
    pub kinds: &'static [&'static str],
}

const ALL: &[&str] = &["2t", "1r2t", "3t", "3r3t"];
const PLANAR: &[&str] = &["2t", "1r2t"];
const SPATIAL: &[&str] = &["3t", "3r3t"];
const ROT_Z: &[&str] = &["1r2t", "3r3t"];
const RIGID3: &[&str] = &["3r3t"];

const fn def(
    name: &'static str,
    label: &'static str,
    unit: &'static str,
    kinds: &'static [&'static str],
) -> IndexDef {
    IndexDef {
        name,
        label,
        unit,
        kinds,
    }
}

/// Every map index.
pub const DEFS: &[IndexDef] = &[
    def("kx", "directional stiffness along X", "N/m", ALL),
    def("ky", "directional stiffness along Y", "N/m", ALL),
    def("kz", "directional stiffness along Z", "N/m", SPATIAL),
    def("krx", "rotational stiffness about X", "N*m/rad", RIGID3),
    def("kry", "rotational stiffness about Y", "N*m/rad", RIGID3),
    def("krz", "rotational stiffness about Z", "N*m/rad", ROT_Z),
    def("ke_x", "single-dimensional stiffness along X", "N/m", ALL),
    def("ke_y", "single-dimensional stiffness along Y", "N/m", ALL),
    def(
        "ke_z",
        "single-dimensional stiffness along Z",
        "N/m",
        SPATIAL,
    ),
    def("kappa", "inverse condition number λmin/λmax", "1", ALL),
    def("f1", "lowest natural frequency f_1", "Hz", ALL),
    def("ellipse_area", "stiffness-ellipse area", "N^2/m^2", PLANAR),
    def(
        "ellipsoid_volume",
        "stiffness-ellipsoid volume",
        "N^3/m^3",
        SPATIAL,
    ),
    def(
        "energy_x",
        "energy of a unit deflection along X (½K_xx)",
        "J",
        ALL,
    ),
    def(
        "energy_y",
        "energy of a unit deflection along Y (½K_yy)",
        "J",
        ALL,
    ),
    def(
        "energy_z",
        "energy of a unit deflection along Z (½K_zz)",
        "J",
        SPATIAL,
    ),
    def(
        "energy_rx",
        "energy of a unit rotation about X (½K_rxrx)",
        "J",
        RIGID3,
    ),
    def(
        "energy_ry",
        "energy of a unit rotation about Y (½K_ryry)",
        "J",
        RIGID3,
    ),
    def(
        "energy_rz",
        "energy of a unit rotation about Z (½K_rzrz)",
        "J",
        ROT_Z,
    ),
    def(
        "defl_x",
        "deflection under a unit force along X, |C e_x|",
        "m/N",
        ALL,
    ),
    def(
        "defl_y",
        "deflection under a unit force along Y, |C e_y|",
        "m/N",
        ALL,
    ),
    def(
        "defl_z",
        "deflection under a unit force along Z, |C e_z|",
        "m/N",
        SPATIAL,
    ),
    def(
        "defl_rx",
        "deflection under a unit moment about X, |C e_rx|",
        "m/(N*m)",
        RIGID3,
    ),
    def(
        "defl_ry",
        "deflection under a unit moment about Y, |C e_ry|",
        "m/(N*m)",
        RIGID3,
    ),
    def(
        "defl_rz",
        "deflection under a unit moment about Z, |C e_rz|",
        "m/(N*m)",
        ROT_Z,
    ),
];

/// The definition of `name`, if it is a map index.
pub fn find(name: &str) -> Option<&'static IndexDef> {
    DEFS.iter().find(|d| d.name == name)
}

/// Every index name, comma-separated.
pub fn all_names() -> String {
    DEFS.iter().map(|d| d.name).collect::<Vec<_>>().join(", ")
}

/// The indices a robot kind has, comma-separated.
pub fn names_for(kind: &str) -> String {
    DEFS.iter()
        .filter(|d| d.kinds.contains(&kind))
        .map(|d| d.name)
        .collect::<Vec<_>>()
        .join(", ")
}

/// Why `name` cannot be drawn for a `kind` robot (None if it can): unknown, or not an
/// index of that kind; the message lists the valid ones.
pub fn problem(name: &str, kind: &str) -> Option<String> {
    let Some(d) = find(name) else {
        return Some(format!(
            "unknown map index `{name}`; choose one of: {}",
            all_names()
        ));
    };
    if d.kinds.contains(&kind) {
        return None;
    }
    let why = match kind {
        "2t" => "a planar point mass: no rotation and no z",
        "1r2t" => "a planar robot: no z and no rotation about X or Y",
        "3t" => "a point mass in space: no rotation",
        _ => "its poses table has no such column",
    };
    Some(format!(
        "index `{name}` is not defined for a {} robot ({why}); the {} indices are: {}",
        kind.to_uppercase(),
        kind.to_uppercase(),
        names_for(kind)
    ))
}

/// Spatial kinds (3t, 3r3t): poses have z and the 6×6 compliance.
pub fn is_spatial(kind: &str) -> bool {
    SPATIAL.contains(&kind)
}

/// The compliance column of row `r`, column `j` (axis names x y z rx ry rz): planar lakes
/// keep C's upper triangle in the order x, y, rz; spatial lakes every entry.
fn c_name(r: &str, j: &str, spatial: bool) -> String {
    if spatial {
        return format!("c_{r}{j}");
    }
    let order = |a: &str| ["x", "y", "rz"].iter().position(|&o| o == a);
    if order(r) <= order(j) {
        format!("c_{r}{j}")
    } else {
        format!("c_{j}{r}")
    }
}

/// The poses columns an index reads (see the module doc).
pub fn columns(index: &str, spatial: bool) -> Vec<String> {
    match index.strip_prefix("defl_") {
        Some(j) => {
            let rows: &[&str] = if spatial {
                &["x", "y", "z"]
            } else {
                &["x", "y"]
            };
            rows.iter().map(|r| c_name(r, j, spatial)).collect()
        }
        None => vec![index.to_string()],
    }
}

/// The value of an index at each pose, as a polars expression over the poses table.
pub fn expr(index: &str, spatial: bool) -> Expr {
    let cols = columns(index, spatial);
    if index.starts_with("defl_") {
        let sq = |c: &String| col(c.as_str()) * col(c.as_str());
        let mut e = sq(&cols[0]);
        for c in &cols[1..] {
            e = e + sq(c);
        }
        e.sqrt()
    } else {
        col(cols[0].as_str())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn deflections_read_column_j_of_c() {
        assert_eq!(columns("defl_x", false), ["c_xx", "c_xy"]);
        assert_eq!(columns("defl_y", false), ["c_xy", "c_yy"]);
        assert_eq!(columns("defl_rz", false), ["c_xrz", "c_yrz"]);
        assert_eq!(columns("defl_x", true), ["c_xx", "c_yx", "c_zx"]);
        assert_eq!(columns("defl_ry", true), ["c_xry", "c_yry", "c_zry"]);
        assert_eq!(columns("kz", true), ["kz"]);
    }

    #[test]
    fn kinds_have_their_indices() {
        assert!(problem("krx", "3r3t").is_none());
        let e = problem("krx", "3t").unwrap();
        assert!(
            e.contains("`krx`") && e.contains("3T") && e.contains("kz"),
            "{e}"
        );
        assert!(!e.contains("krx,"), "3T list has no krx: {e}");
        let e = problem("kz", "2t").unwrap();
        assert!(e.contains("`kz`") && e.contains("2T"), "{e}");
        assert!(problem("ellipse_area", "3t").is_some());
        assert!(problem("ellipsoid_volume", "1r2t").is_some());
        assert!(
            problem("kq", "3t")
                .unwrap()
                .starts_with("unknown map index `kq`")
        );
        for d in DEFS {
            assert!(!d.kinds.is_empty(), "{}", d.name);
        }
    }
}

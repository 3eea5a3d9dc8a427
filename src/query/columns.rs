//! Column documentation from `schemas/*.json`: units, descriptions, and the flat
//! (CSV) names that carry units, e.g. `area` → `area_m2`, `anchor_x[2]` → `anchor2_x_m`.
use super::Table;
use crate::lake::TableSchema;

/// One documented column of a lake table: name, schema type, unit and description, as
/// `lake::schema` parsed them from `schemas/*.json`.
pub type ColumnDoc = crate::lake::ColumnDef;

/// The schema documenting `table`: v3, a superset of v2 and so of v1 (every earlier
/// column at the same place with the same name, type and unit; `lake::schema` tests it),
/// so it documents planar (v1), spatial (v2) and v3 lakes (interference, dynamics) alike.
fn schema(table: Table) -> &'static TableSchema {
    match table {
        Table::Jobs => TableSchema::jobs_v3(),
        Table::Poses => TableSchema::poses_v3(),
    }
}

/// The documented columns of `table`, in schema order.
pub fn documented(table: Table) -> &'static [ColumnDoc] {
    &schema(table).columns
}

/// The documentation of one column, if the schema has it.
pub fn doc(table: Table, name: &str) -> Option<&'static ColumnDoc> {
    let s = schema(table);
    s.index_of(name).map(|i| &s.columns[i])
}

/// The unit of a column (`""` when unitless or undocumented).
pub fn unit(table: Table, name: &str) -> &'static str {
    doc(table, name).map(|d| d.unit.as_str()).unwrap_or("")
}

/// The identifier-safe suffix for a unit: `m^2` → `m2`, `N/m` → `N_per_m`,
/// `N*m/rad` → `Nm_per_rad`; empty for unitless columns and for `deg | fraction`.
pub fn unit_suffix(unit: &str) -> String {
    match unit {
        "" | "1" | "deg | fraction" => String::new(),
        u => u
            .replace("(", "")
            .replace(")", "")
            .replace("^", "")
            .replace("*", "")
            .replace("/", "_per_"),
    }
}

fn with_suffix(base: &str, unit: &str) -> String {
    let s = unit_suffix(unit);
    if s.is_empty() || base.ends_with(&format!("_{s}")) {
        base.to_string()
    } else {
        format!("{base}_{s}")
    }
}

/// The CSV header name of a scalar column: its name plus its unit suffix
/// (`area` → `area_m2`, `max_kx` → `max_kx_N_per_m`, `phi_deg` stays).
pub fn flat_scalar_name(table: Table, name: &str) -> String {
    with_suffix(name, unit(table, name))
}

/// The CSV header name of element `i` (1-based) of a list column:
/// `anchor_x` → `anchor{i}_x_m`, `anchor_y` → `anchor{i}_y_m`, `rail_at` → `rail{i}_at`,
/// `tau` → `tau{i}_N`; any other list `foo` → `foo{i}` plus its unit suffix.
pub fn flat_list_name(table: Table, name: &str, i: usize) -> String {
    let u = unit(table, name);
    match name {
        "anchor_x" => with_suffix(&format!("anchor{i}_x"), u),
        "anchor_y" => with_suffix(&format!("anchor{i}_y"), u),
        "anchor_z" => with_suffix(&format!("anchor{i}_z"), u),
        "rail_at" => format!("rail{i}_at"),
        "tau" => with_suffix(&format!("tau{i}"), u),
        _ => with_suffix(&format!("{name}{i}"), u),
    }
}

/// Recognises a reference to one element of a list column and returns
/// `(list column, 0-based index)`. Accepted forms (cables numbered from 1):
/// `anchor3_x`, `anchor3_x_m`, `anchor3_y`, `rail3_at`, `tau3`, `tau3_N` and `name[3]`.
pub fn list_element(name: &str) -> Option<(String, usize)> {
    fn num(s: &str) -> Option<usize> {
        if s.is_empty() || !s.bytes().all(|b| b.is_ascii_digit()) {
            return None;
        }
        s.parse().ok().filter(|&i| i >= 1)
    }
    if let Some(open) = name.find('[')
        && let Some(inner) = name[open + 1..].strip_suffix(']')
    {
        let i = num(inner)?;
        return Some((name[..open].to_string(), i - 1));
    }
    let n = name.strip_suffix("_m").unwrap_or(name);
    if let Some(rest) = n.strip_prefix("anchor") {
        if let Some(d) = rest.strip_suffix("_x") {
            return num(d).map(|i| ("anchor_x".to_string(), i - 1));
        }
        if let Some(d) = rest.strip_suffix("_y") {
            return num(d).map(|i| ("anchor_y".to_string(), i - 1));
        }
        if let Some(d) = rest.strip_suffix("_z") {
            return num(d).map(|i| ("anchor_z".to_string(), i - 1));
        }
    }
    if let Some(rest) = name.strip_prefix("rail")
        && let Some(d) = rest.strip_suffix("_at")
    {
        return num(d).map(|i| ("rail_at".to_string(), i - 1));
    }
    if let Some(rest) = name.strip_prefix("tau") {
        let d = rest.strip_suffix("_N").unwrap_or(rest);
        return num(d).map(|i| ("tau".to_string(), i - 1));
    }
    None
}

/// A human label for a column in plots: `area` → `map area [m²]`,
/// `phi_deg` → `φ [deg]`, `rail4_at` → `rail position of anchor 4`.
pub fn pretty_label(table: Table, name: &str) -> String {
    if let Some((base, i)) = list_element(name) {
        let u = unit(table, &base);
        return match base.as_str() {
            "anchor_x" => format!("anchor {} x [m]", i + 1),
            "anchor_y" => format!("anchor {} y [m]", i + 1),
            "anchor_z" => format!("anchor {} z [m]", i + 1),
            "rail_at" => format!("anchor {} position on its rail", i + 1),
            "tau" => format!("tension of cable {} [N]", i + 1),
            _ => bracket_unit(&format!("{base}[{}]", i + 1), u),
        };
    }
    let u = unit(table, name);
    let base = match name {
        "area" => "map area",
        "area_req" => "map area meeting min. stiffness",
        "phi_deg" => return "φ [deg]".to_string(),
        "fx" => "external force fx",
        "fy" => "external force fy",
        "mz" => "external moment mz",
        "x" => "x",
        "y" => "y",
        other => other,
    };
    bracket_unit(base, u)
}

fn bracket_unit(base: &str, unit: &str) -> String {
    if unit.is_empty() || unit == "1" || unit == "deg | fraction" {
        base.to_string()
    } else {
        format!("{base} [{}]", pretty_unit(unit))
    }
}

/// A unit written for display: `m^2` → `m²`, `m^3` → `m³`, `N*m` → `N·m`, `N^2/m^2` → `N²/m²`.
pub fn pretty_unit(unit: &str) -> String {
    unit.replace("^2", "²").replace("^3", "³").replace('*', "·")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn units_display_with_superscripts() {
        assert_eq!(pretty_unit("m^3"), "m³");
        assert_eq!(pretty_unit("N^2/m^2"), "N²/m²");
        assert_eq!(pretty_unit("N*m/rad"), "N·m/rad");
    }

    #[test]
    fn flat_names_carry_units() {
        assert_eq!(flat_scalar_name(Table::Jobs, "area"), "area_m2");
        assert_eq!(flat_scalar_name(Table::Jobs, "max_kx"), "max_kx_N_per_m");
        assert_eq!(flat_scalar_name(Table::Jobs, "phi_deg"), "phi_deg");
        assert_eq!(flat_scalar_name(Table::Jobs, "mz"), "mz_Nm");
        assert_eq!(flat_scalar_name(Table::Jobs, "job_id"), "job_id");
        assert_eq!(flat_scalar_name(Table::Jobs, "max_kappa"), "max_kappa");
        assert_eq!(
            flat_scalar_name(Table::Jobs, "max_ellipse_area"),
            "max_ellipse_area_N2_per_m2"
        );
        assert_eq!(flat_scalar_name(Table::Poses, "c_xrz"), "c_xrz_m_per_Nm");
        assert_eq!(flat_scalar_name(Table::Poses, "krz"), "krz_Nm_per_rad");
        assert_eq!(flat_list_name(Table::Jobs, "anchor_x", 2), "anchor2_x_m");
        assert_eq!(flat_list_name(Table::Jobs, "rail_at", 4), "rail4_at");
        assert_eq!(flat_list_name(Table::Poses, "tau", 1), "tau1_N");
        // Spatial (v2) columns.
        assert_eq!(flat_list_name(Table::Jobs, "anchor_z", 3), "anchor3_z_m");
        assert_eq!(flat_scalar_name(Table::Jobs, "volume"), "volume_m3");
        assert_eq!(flat_scalar_name(Table::Jobs, "fz"), "fz_N");
        assert_eq!(
            flat_scalar_name(Table::Jobs, "min_krx"),
            "min_krx_Nm_per_rad"
        );
        assert_eq!(flat_scalar_name(Table::Poses, "k_rxx"), "k_rxx_Nm_per_m");
        assert_eq!(flat_scalar_name(Table::Poses, "c_ryz"), "c_ryz_rad_per_N");
        assert_eq!(flat_scalar_name(Table::Poses, "z"), "z_m");
    }

    #[test]
    fn list_elements_parse() {
        assert_eq!(list_element("rail4_at"), Some(("rail_at".into(), 3)));
        assert_eq!(list_element("anchor2_y_m"), Some(("anchor_y".into(), 1)));
        assert_eq!(list_element("anchor8_z_m"), Some(("anchor_z".into(), 7)));
        assert_eq!(list_element("tau3_N"), Some(("tau".into(), 2)));
        assert_eq!(list_element("rail_at[1]"), Some(("rail_at".into(), 0)));
        assert!(list_element("tau0").is_none());
        assert!(list_element("area").is_none());
        assert!(list_element("anchor_x").is_none());
    }
}

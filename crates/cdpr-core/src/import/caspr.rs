//! CASPR's XML robot models: `<name>_bodies.xml` (one `link_rigid`: joint type, q range,
//! mass, centre of mass, inertia) and `<name>_cables.xml` (cable sets; per cable the force
//! range and two attachments, link 0 = base, link 1 = platform).
//!
//! Frames: CASPR places link 1's frame at its joint; `com_location` is the centre of mass
//! in that frame, and a cable with `attachment_reference="com"` gives its platform
//! location relative to the centre of mass (`joint`: relative to the joint). cdpr's
//! platform point p is the centre of mass (MODEL-DYNAMICS §1), so every attachment is
//! taken relative to the centre of mass: `b = r − com` for a joint-frame location r, and
//! the location itself for `com` (in the body frame it is at r = com + location). The joint's q bounds are bounds of the joint frame's origin; p of
//! the level platform is `parent location + q + com`, and the grid is shifted by that.
use super::{
    Format, GUESSED_ROPE, ImportError, Imported, ImportedCable, Options, XmlFile, axis_over,
    check_cable_count, check_shared_anchors, grid_from_anchors, spec_name,
};
use crate::model::SpatialKind;
use crate::spec::blocks::RobotKind;
use roxmltree::Node;
use std::path::{Path, PathBuf};

/// The two files of a model from either of them.
fn paths(path: &Path) -> (PathBuf, PathBuf, String) {
    let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("");
    let stem = name
        .strip_suffix("_cables.xml")
        .or_else(|| name.strip_suffix("_bodies.xml"))
        .unwrap_or(name)
        .to_string();
    let dir = path.parent().unwrap_or(Path::new(""));
    (
        dir.join(format!("{stem}_cables.xml")),
        dir.join(format!("{stem}_bodies.xml")),
        stem,
    )
}

/// The joint types cdpr evaluates.
fn kind_of(joint: &str) -> Option<RobotKind> {
    match joint {
        "SPATIAL_EULER_XYZ" | "SPATIAL_QUATERNION" => Some(RobotKind::Spatial(SpatialKind::R3T3)),
        "TRANSLATIONAL_XYZ" => Some(RobotKind::Spatial(SpatialKind::T3)),
        _ => None,
    }
}

/// What the bodies file says about the one platform.
struct Body {
    kind: RobotKind,
    joint_type: String,
    mass: f64,
    com: [f64; 3],
    /// The joint's base location in the base frame (`<parent><location>`).
    origin: [f64; 3],
    /// Translational q bounds, if given.
    bounds: Option<([f64; 3], [f64; 3])>,
    /// `Ixx Iyy Izz Ixy Ixz Iyz` and the reference point.
    inertia: Option<([f64; 6], String)>,
}

fn vec3(v: &[f64]) -> [f64; 3] {
    [v[0], v[1], v[2]]
}

fn read_body(xml: &XmlFile) -> Result<Body, ImportError> {
    let doc = xml.parse()?;
    let root = doc.root_element();
    let links = xml.child(root, "links")?;
    let bodies: Vec<Node> = links.children().filter(|c| c.is_element()).collect();
    let link = match bodies.as_slice() {
        [l] if l.has_tag_name("link_rigid") => *l,
        [] => return Err(xml.err(links, "has no <link_rigid>: no platform to import")),
        [l] => {
            return Err(xml.err(
                *l,
                "only a rigid platform (<link_rigid>) is imported: cdpr models one rigid body",
            ));
        }
        [_, second, ..] => {
            return Err(xml.err(
                *second,
                format!(
                    "a multi-link body ({} links): cdpr models one rigid platform, not a chain of links",
                    bodies.len()
                ),
            ));
        }
    };
    let joint = xml.child(link, "joint")?;
    let joint_type = joint.attribute("type").unwrap_or("").to_string();
    let kind = kind_of(&joint_type).ok_or_else(|| {
        xml.err(
            joint,
            format!(
                "joint type \"{joint_type}\": cdpr's motion patterns are SPATIAL_EULER_XYZ or \
                 SPATIAL_QUATERNION (3r3t) and TRANSLATIONAL_XYZ (3t)"
            ),
        )
    })?;
    let nq = if kind.is_point_mass() { 3 } else { 6 };
    let bounds = match (joint.attribute("q_min"), joint.attribute("q_max")) {
        (Some(lo), Some(hi)) => Some((
            vec3(&xml.numbers(joint, "q_min", lo, nq)?),
            vec3(&xml.numbers(joint, "q_max", hi, nq)?),
        )),
        _ => None,
    };
    let physical = xml.child(link, "physical")?;
    let mass = xml.child_f64(physical, "mass")?;
    let com_node = xml.child(physical, "com_location")?;
    let com = vec3(&xml.numbers(com_node, "com_location", com_node.text().unwrap_or(""), 3)?);
    let inertia = match physical.children().find(|c| c.has_tag_name("inertia")) {
        Some(i) => {
            let mut v = [0.0; 6];
            for (k, n) in ["Ixx", "Iyy", "Izz", "Ixy", "Ixz", "Iyz"]
                .iter()
                .enumerate()
            {
                v[k] = xml.child_f64(i, n)?;
            }
            Some((v, i.attribute("ref").unwrap_or("com").to_string()))
        }
        None => None,
    };
    let parent = xml.child(link, "parent")?;
    let num = xml.child(parent, "num")?;
    if num.text().map(str::trim) != Some("0") {
        return Err(xml.err(num, "the platform's parent must be the base (link 0)"));
    }
    let loc = xml.child(parent, "location")?;
    let origin = vec3(&xml.numbers(loc, "location", loc.text().unwrap_or(""), 3)?);
    Ok(Body {
        kind,
        joint_type,
        mass,
        com,
        origin,
        bounds,
        inertia,
    })
}

/// Reads the model of `path` (either of its two files).
pub fn read(path: &Path, opts: &Options) -> Result<Imported, ImportError> {
    let (cables_path, bodies_path, stem) = paths(path);
    let bodies = XmlFile::read(&bodies_path)?;
    let body = read_body(&bodies)?;
    let xml = XmlFile::read(&cables_path)?;
    let doc = xml.parse()?;
    let root = doc.root_element();
    let default_set = root.attribute("default_cable_set");
    let set_id = opts
        .cable_set
        .as_deref()
        .or(default_set)
        .ok_or_else(|| xml.err(root, "has no default_cable_set: name one with --cable-set"))?;
    let sets: Vec<Node> = root
        .children()
        .filter(|c| c.has_tag_name("cable_set"))
        .collect();
    let set = sets
        .iter()
        .find(|s| s.attribute("id") == Some(set_id))
        .copied()
        .ok_or_else(|| {
            let ids: Vec<&str> = sets.iter().filter_map(|s| s.attribute("id")).collect();
            xml.err(
                root,
                format!(
                    "no <cable_set id=\"{set_id}\">; the file has: {}",
                    ids.join(", ")
                ),
            )
        })?;

    let mut took = vec![format!(
        "cable set \"{set_id}\" ({})",
        if opts.cable_set.is_some() {
            "--cable-set"
        } else {
            "the file's default_cable_set"
        }
    )];
    let mut ignored = Vec::new();
    let mut pulleys = 0;
    let mut cables = Vec::new();
    for c in set.children().filter(|c| c.is_element()) {
        if !c.has_tag_name("cable_ideal") {
            return Err(xml.err(
                c,
                "only ideal cables (<cable_ideal>) are imported: this cable model has no \
                 counterpart in cdpr",
            ));
        }
        let label = c.attribute("name").unwrap_or("").to_string();
        let reference = c.attribute("attachment_reference").unwrap_or("joint");
        if reference != "joint" && reference != "com" {
            return Err(xml.err(
                c,
                format!("attachment_reference=\"{reference}\": expected \"joint\" or \"com\""),
            ));
        }
        let props = xml.child(c, "properties")?;
        let tau_min = xml.child_f64(props, "force_min")?;
        let tau_max = xml.child_f64(props, "force_max")?;
        let atts = xml.child(c, "attachments")?;
        let points: Vec<Node> = atts.children().filter(|a| a.is_element()).collect();
        if points.len() != 2 {
            return Err(xml.err(
                atts,
                format!(
                    "cable \"{label}\" has {} attachments: cdpr models a cable from one \
                     anchor to one platform point (exactly two attachments)",
                    points.len()
                ),
            ));
        }
        let (mut anchor, mut on_platform) = (None, None);
        for a in points {
            match a.tag_name().name() {
                "attachment" => {
                    let link = xml.child(a, "link")?;
                    let loc = xml.child(a, "location")?;
                    let p = vec3(&xml.numbers(loc, "location", loc.text().unwrap_or(""), 3)?);
                    match link.text().map(str::trim) {
                        Some("0") => anchor = Some(p),
                        Some("1") => on_platform = Some(p),
                        other => {
                            return Err(xml.err(
                                link,
                                format!(
                                    "link {}: a cable attaches to the base (0) or the platform (1)",
                                    other.unwrap_or("")
                                ),
                            ));
                        }
                    }
                }
                "base_rotating_pulley" => {
                    let loc = xml.child(a, "fixed_location")?;
                    anchor = Some(vec3(&xml.numbers(
                        loc,
                        "fixed_location",
                        loc.text().unwrap_or(""),
                        3,
                    )?));
                    pulleys += 1;
                }
                _ => {
                    return Err(xml.err(a, "an attachment cdpr has no counterpart for"));
                }
            }
        }
        let (Some(anchor), Some(r)) = (anchor, on_platform) else {
            return Err(xml.err(
                atts,
                format!(
                    "cable \"{label}\" needs one base (link 0) and one platform (link 1) attachment"
                ),
            ));
        };
        // Relative to the centre of mass: a `com` location already is (in the body frame,
        // r = com + location); a `joint` one is r, so b = r - com.
        let attach = if body.kind.is_point_mass() {
            [0.0; 3]
        } else if reference == "com" {
            r
        } else {
            [r[0] - body.com[0], r[1] - body.com[1], r[2] - body.com[2]]
        };
        cables.push(ImportedCable {
            label,
            anchor,
            attach,
            tau_min,
            tau_max,
        });
    }
    check_cable_count(&xml, set, body.kind, cables.len())?;
    check_shared_anchors(&xml, set, &cables)?;

    let [cx, cy, cz] = body.com;
    let [ox, oy, oz] = body.origin;
    took.push(format!(
        "platform point p = the centre of mass, com_location = [{cx:?}, {cy:?}, {cz:?}] in \
         the joint frame of <joint type=\"{}\">; attachments are b = r - com for a location r in \
         the joint frame (attachment_reference=\"joint\"); attachment_reference=\"com\" \
         locations are b already (the body-frame point r = com + location)",
        body.joint_type
    ));
    took.push(format!(
        "mass {:?} kg (<mass>); anchors (link 0 locations), attachments and tension bounds \
         (force_min, force_max) per cable",
        body.mass
    ));
    let grid = match body.bounds {
        Some((lo, hi)) => {
            let shift = |i: usize| body.origin[i] + body.com[i];
            took.push(format!(
                "grid: the joint's q_min/q_max translations, shifted to p by parent location + \
                 com = [{:?}, {:?}, {:?}] (p of the level platform)",
                shift(0),
                shift(1),
                shift(2)
            ));
            let ax = |i: usize| axis_over(lo[i] + shift(i), hi[i] + shift(i));
            [ax(0), ax(1), ax(2)]
        }
        None => {
            took.push("grid: the anchors' box (the joint has no q_min/q_max)".into());
            grid_from_anchors(&cables, true)
        }
    };
    if !body.kind.is_point_mass() {
        ignored.push(
            "the q range of the orientation: the grid is of the level platform (roll = pitch = \
             yaw = 0); sweep [platform] roll_deg, pitch_deg, yaw_deg to explore others (cdpr's \
             R = Rz(yaw) Ry(pitch) Rx(roll))"
                .into(),
        );
    }
    if [ox, oy, oz] != [0.0; 3] {
        took.push(format!(
            "the joint's base location [{ox:?}, {oy:?}, {oz:?}] (<parent><location>)"
        ));
    }
    match body.inertia {
        Some((i, r)) => took.push(format!(
            "inertia (kg m^2, about the {r}; not used by the stiffness map, and the spec has \
             no field for it): Ixx {:?}, Iyy {:?}, Izz {:?}, Ixy {:?}, Ixz {:?}, Iyz {:?}",
            i[0], i[1], i[2], i[3], i[4], i[5]
        )),
        None => ignored.push("inertia: the bodies file gives none".into()),
    }
    if pulleys > 0 {
        ignored.push(format!(
            "{pulleys} base rotating pulleys: the cable leaves from their fixed_location \
             (pulley radius and entry vector ignored)"
        ));
    }
    ignored.push(format!(
        "display_range, view_angle, q_initial, end_location; the other cable sets ({})",
        sets.iter()
            .filter_map(|s| s.attribute("id"))
            .filter(|id| *id != set_id)
            .collect::<Vec<_>>()
            .join(", ")
    ));
    Ok(Imported {
        format: Format::Caspr,
        sources: vec![cables_path, bodies_path],
        name: spec_name(opts, &stem),
        kind: body.kind,
        mass: body.mass,
        g: 9.81,
        rope: GUESSED_ROPE,
        cables,
        grid,
        took,
        guessed: vec![
            "the rope: CASPR's <cable_ideal> has no stiffness; the thesis rope of MODEL.md \
             (E = 57.3 GPa, diameter 1.5 mm, lc = 0): put your rope in [cable]"
                .into(),
            "g = 9.81 m/s^2 along -Z (CASPR's gravity)".into(),
        ],
        ignored,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const BODIES: &str = r#"<bodies_system><links>
      <link_rigid num="1" name="p">
        <joint type="SPATIAL_EULER_XYZ" q_min="-1 -1 0 -3 -3 -3" q_max="1 1 2 3 3 3"/>
        <physical><mass>2.5</mass><com_location>0.5 0 0.25</com_location>
          <inertia ref="com"><Ixx>1</Ixx><Iyy>2</Iyy><Izz>3</Izz><Ixy>0</Ixy><Ixz>0</Ixz><Iyz>0</Iyz></inertia>
        </physical>
        <parent><num>0</num><location>0 0 0</location></parent>
      </link_rigid>
    </links></bodies_system>"#;

    /// A cable entry: `reference`, base point, platform point.
    fn cable(reference: &str, a: [f64; 3], b: [f64; 3]) -> String {
        format!(
            r#"<cable_ideal name="c" attachment_reference="{reference}">
            <properties><force_min>1</force_min><force_max>100</force_max></properties>
            <attachments>
              <attachment><link>0</link><location>{} {} {}</location></attachment>
              <attachment><link>1</link><location>{} {} {}</location></attachment>
            </attachments></cable_ideal>"#,
            a[0], a[1], a[2], b[0], b[1], b[2]
        )
    }

    /// Writes a model of seven cables (the first with `first`) and imports it.
    fn import_with(bodies: &str, first: &str) -> Result<Imported, ImportError> {
        let dir = tempfile::tempdir().unwrap();
        let mut cables = first.to_string();
        for k in 1..7 {
            cables.push_str(&cable("joint", [k as f64, 3.0, 4.0], [0.5, 0.1, 0.0]));
        }
        let text = format!(
            r#"<cables default_cable_set="s"><cable_set id="s">{cables}</cable_set></cables>"#
        );
        std::fs::write(dir.path().join("r_cables.xml"), text).unwrap();
        std::fs::write(dir.path().join("r_bodies.xml"), bodies).unwrap();
        read(&dir.path().join("r_cables.xml"), &Options::default())
    }

    #[test]
    fn attachments_are_taken_relative_to_the_centre_of_mass() {
        let r = import_with(BODIES, &cable("com", [0.0, 3.0, 4.0], [0.1, 0.2, 0.3])).unwrap();
        // `com`: the location is already relative to the centre of mass.
        assert_eq!(r.cables[0].attach, [0.1, 0.2, 0.3]);
        // `joint`: r - com.
        assert_eq!(r.cables[1].attach, [0.0, 0.1, -0.25]);
        assert_eq!(r.cables[1].anchor, [1.0, 3.0, 4.0]);
        assert_eq!((r.cables[0].tau_min, r.cables[0].tau_max), (1.0, 100.0));
        assert_eq!(r.mass, 2.5);
        // The grid is of p: the joint's q bounds shifted by com.
        assert_eq!((r.grid[0].start, r.grid[0].stop), (-0.5, 1.5));
        assert_eq!((r.grid[2].start, r.grid[2].stop), (0.25, 2.25));
        assert!(
            r.took
                .iter()
                .any(|t| t.contains("Ixx 1.0, Iyy 2.0, Izz 3.0"))
        );
    }

    #[test]
    fn what_cdpr_lacks_is_refused_naming_the_element() {
        let two_links = BODIES.replace("</links>", r#"<link_rigid num="2"/></links>"#);
        let e = import_with(&two_links, "").unwrap_err().to_string();
        assert!(
            e.contains(":9: <link_rigid num=\"2\">: a multi-link body (2 links)"),
            "{e}"
        );

        let planar = BODIES.replace("SPATIAL_EULER_XYZ", "PLANAR_XY");
        let e = import_with(&planar, "").unwrap_err().to_string();
        assert!(e.contains("<joint type=\"PLANAR_XY\">: joint type"), "{e}");

        let three = cable("joint", [0.0, 3.0, 4.0], [0.0; 3]).replace(
            "</attachments>",
            "<attachment><link>1</link><location>0 0 1</location></attachment></attachments>",
        );
        let e = import_with(BODIES, &three).unwrap_err().to_string();
        assert!(
            e.contains("<attachments>: cable \"c\" has 3 attachments"),
            "{e}"
        );

        // Six cables cannot hold a 3r3t platform.
        let e = import_with(BODIES, "").unwrap_err().to_string();
        assert!(
            e.contains("<cable_set id=\"s\">: 6 cables cannot hold a 3r3t"),
            "{e}"
        );

        let spring =
            cable("joint", [0.0, 3.0, 4.0], [0.0; 3]).replace("cable_ideal", "cable_linear_spring");
        let e = import_with(BODIES, &spring).unwrap_err().to_string();
        assert!(
            e.contains("<cable_linear_spring name=\"c\">: only ideal cables"),
            "{e}"
        );
    }
}

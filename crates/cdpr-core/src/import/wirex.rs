//! WireX's `.wcrfx` robot files (written by WireLib): `<robot motionpattern>` with one
//! `<chain>` per cable (`<base>`: anchor and pulley; `<platform>`: attachment in the
//! platform frame), the robot's `<platform mass>` with `<inertiatensor>` and
//! `<centerofgravity>`, an optional `<application min_cable_load max_cable_load>`, and at
//! the top level the `<cable>` (rope) and the `<winch>` types (`f_max`).
//!
//! The platform point p is the centre of gravity when it lies within the box of the
//! attachments; WireLib's template value (0, 1, 0.2), a metre off most platforms, is
//! taken for a placeholder and p stays at the platform frame's origin.
use super::{
    Format, GUESSED_ROPE, ImportError, Imported, ImportedCable, Options, Rope, XmlFile,
    check_cable_count, check_shared_anchors, grid_from_anchors, spec_name,
};
use crate::model::{Kind, SpatialKind};
use crate::spec::blocks::RobotKind;
use roxmltree::Node;
use std::path::Path;

/// WireX's motion patterns that cdpr has.
fn kind_of(pattern: &str) -> Option<RobotKind> {
    match pattern {
        "3R3T" => Some(RobotKind::Spatial(SpatialKind::R3T3)),
        "3T" => Some(RobotKind::Spatial(SpatialKind::T3)),
        "1R2T" => Some(RobotKind::Planar(Kind::R1T2)),
        "2T" => Some(RobotKind::Planar(Kind::T2)),
        _ => None,
    }
}

fn point(xml: &XmlFile, n: Node) -> Result<[f64; 3], ImportError> {
    Ok([
        xml.attr_f64(n, "x")?,
        xml.attr_f64(n, "y")?,
        xml.attr_f64(n, "z")?,
    ])
}

/// Reads a `.wcrfx` file.
pub fn read(path: &Path, opts: &Options) -> Result<Imported, ImportError> {
    let xml = XmlFile::read(path)?;
    let doc = xml.parse()?;
    let models = doc.root_element();
    let robot = xml.child(models, "robot")?;
    let pattern = robot.attribute("motionpattern").unwrap_or("");
    let mut kind = kind_of(pattern).ok_or_else(|| {
        xml.err(
            robot,
            format!(
                "motion pattern \"{pattern}\": cdpr has 2T, 1R2T (planar), 3T and 3R3T (spatial)"
            ),
        )
    })?;
    let geometry = xml.child(robot, "geometry")?;
    let chains: Vec<Node> = geometry
        .children()
        .filter(|c| c.has_tag_name("chain"))
        .collect();
    let mut took = Vec::new();
    let mut guessed = Vec::new();
    let mut ignored = vec![
        "the pulleys (<base radius>) and the base orientations (a11 ... a33): each cable \
         leaves from its <base> point"
            .to_string(),
        "the winch types (drum, motor, gear) except their cable f_max; <controller>; the \
         rope's weight, damping and breaking load"
            .to_string(),
    ];

    // Raw points, in the platform frame for attachments.
    let mut raw = Vec::new();
    for c in &chains {
        let base = xml.child(*c, "base")?;
        let plat = xml.child(*c, "platform")?;
        raw.push((*c, point(&xml, base)?, point(&xml, plat)?));
    }
    // A "3R3T" file whose every point lies in one plane z = c is a planar robot.
    let z0 = raw.first().map(|r| r.1[2]).unwrap_or(0.0);
    let flat = !raw.is_empty() && raw.iter().all(|r| r.1[2] == z0 && r.2[2] == z0);
    if flat && kind == RobotKind::Spatial(SpatialKind::R3T3) {
        kind = RobotKind::Planar(Kind::R1T2);
        took.push(format!(
            "kind 1r2t: motionpattern=\"3R3T\" but every anchor and attachment lies in the \
             plane z = {z0:?}; cdpr evaluates the in-plane motion (x, y, rotation about Z)"
        ));
    } else {
        took.push(format!("kind {kind} (motionpattern=\"{pattern}\")"));
    }
    if !kind.is_spatial() && !flat {
        return Err(xml.err(
            geometry,
            format!(
                "a {pattern} robot whose points do not all lie in one plane z = const: cdpr \
                 cannot place it in its plane"
            ),
        ));
    }

    // The platform: mass, centre of gravity, inertia.
    let platform = xml.child(robot, "platform")?;
    let mass = xml.attr_f64(platform, "mass")?;
    let g = if kind.is_spatial() {
        9.81
    } else {
        took.push(format!(
            "g = 0: the robot's plane is horizontal (gravity along -Z is normal to it); the \
             mass {mass:?} kg is kept"
        ));
        0.0
    };
    took.push(format!("mass {mass:?} kg (<platform mass>)"));
    let lo = |i: usize| raw.iter().map(|r| r.2[i]).fold(f64::INFINITY, f64::min);
    let hi = |i: usize| raw.iter().map(|r| r.2[i]).fold(f64::NEG_INFINITY, f64::max);
    let p = match platform
        .children()
        .find(|c| c.has_tag_name("centerofgravity"))
    {
        Some(cog) => {
            let c = point(&xml, cog)?;
            let inside = (0..3).all(|i| lo(i) <= c[i] && c[i] <= hi(i));
            if inside && !kind.is_point_mass() {
                took.push(format!(
                    "platform point p = the centre of gravity {c:?} (<centerofgravity>, inside \
                     the attachments' box); attachments are b = <platform> - cog"
                ));
                c
            } else {
                let why = if kind.is_point_mass() {
                    "a point mass has no attachments"
                } else {
                    "it lies outside the box of the attachments: a placeholder (WireLib's \
                     template writes (0, 1, 0.2))"
                };
                ignored.push(format!(
                    "<centerofgravity> {c:?}: {why}; p is the platform frame's origin, so the \
                     weight acts there"
                ));
                [0.0; 3]
            }
        }
        None => {
            guessed.push(
                "p = the platform frame's origin: the file gives no <centerofgravity>".into(),
            );
            [0.0; 3]
        }
    };
    match platform
        .children()
        .find(|c| c.has_tag_name("inertiatensor"))
    {
        Some(t) => {
            let names = ["Ixx", "Iyy", "Izz", "Ixy", "Ixz", "Iyz"];
            let given: Vec<String> = names
                .iter()
                .filter_map(|n| t.attribute(*n).map(|v| format!("{n} {v}")))
                .collect();
            if names[..3].iter().all(|n| t.attribute(*n).is_some()) {
                took.push(format!(
                    "inertia (kg m^2; not used by the stiffness map, and the spec has no field \
                     for it): {}",
                    given.join(", ")
                ));
            } else {
                ignored.push(format!(
                    "<inertiatensor {}>: incomplete, a placeholder (WireLib's template writes \
                     Ixx=\"14\" alone); no inertia taken",
                    given.join(", ")
                ));
            }
        }
        None => ignored.push("inertia: the file gives none".into()),
    }

    // Tension bounds: the application's, else the rope's minimum load and the winch's f_max.
    let application = robot.children().find(|c| c.has_tag_name("application"));
    let rope_node = models.children().find(|c| c.has_tag_name("cable"));
    let bounds_of = |chain: Node| -> Result<(f64, f64), ImportError> {
        if let Some(a) = application {
            return Ok((
                xml.attr_f64(a, "min_cable_load")?,
                xml.attr_f64(a, "max_cable_load")?,
            ));
        }
        let winch_type = chain.attribute("winchtype").unwrap_or("");
        let winch = models
            .children()
            .find(|w| w.has_tag_name("winch") && w.attribute("name") == Some(winch_type))
            .ok_or_else(|| {
                xml.err(
                    chain,
                    format!(
                        "no maximum tension: the file has neither <application \
                         max_cable_load> nor a <winch name=\"{winch_type}\">"
                    ),
                )
            })?;
        let wc = xml.child(winch, "cable")?;
        let f_max = xml.attr_f64(wc, "f_max")?;
        if f_max <= 0.0 {
            return Err(xml.err(wc, format!("f_max = {f_max:?}: no maximum tension")));
        }
        let f_min = match rope_node {
            Some(r) => xml.attr_f64(r, "minimum_load")?,
            None => 0.0,
        };
        Ok((f_min, f_max))
    };
    let mut cables = Vec::new();
    for (chain, anchor, attach) in &raw {
        let (tau_min, tau_max) = bounds_of(*chain)?;
        let attach = if kind.is_point_mass() {
            [0.0; 3]
        } else {
            [attach[0] - p[0], attach[1] - p[1], attach[2] - p[2]]
        };
        cables.push(ImportedCable {
            label: format!("chain {}", chain.attribute("id").unwrap_or("?")),
            anchor: *anchor,
            attach,
            tau_min,
            tau_max,
        });
    }
    check_cable_count(&xml, geometry, kind, cables.len())?;
    check_shared_anchors(&xml, geometry, &cables)?;
    if kind.is_point_mass() && raw.iter().any(|r| r.2 != [0.0; 3]) {
        ignored.push("the chains' <platform> points: a 3T point mass has one point p".into());
    }
    took.push(match application {
        Some(_) => "tension bounds: <application min_cable_load max_cable_load>".into(),
        None => "tension bounds: the rope's minimum_load and each chain's winch f_max".into(),
    });
    took.push("anchors: each chain's <base> x y z; attachments: its <platform> x y z".into());

    let rope = match rope_node {
        Some(r) => {
            let e = xml.attr_f64(r, "elasticity")?;
            let radius = xml.attr_f64(r, "radius")?;
            took.push(format!(
                "the rope: <cable elasticity=\"{e:?}\" radius=\"{radius:?}\">: E = {e:?} Pa, \
                 diameter = 2 radius, lc = 0"
            ));
            Rope {
                e,
                diameter: 2.0 * radius,
                lc: 0.0,
            }
        }
        None => {
            guessed.push(
                "the rope: the file has no <cable>; the thesis rope of MODEL.md (E = 57.3 GPa, \
                 diameter 1.5 mm, lc = 0): put your rope in [cable]"
                    .into(),
            );
            GUESSED_ROPE
        }
    };
    guessed.push(
        "the grid: the anchors' box inset by a tenth of each extent (the file gives no \
         workspace bounds; anchors near one height: z from h below the lowest to h/10 below \
         it, h half the larger horizontal extent), level platform"
            .into(),
    );
    let stem = path.file_stem().and_then(|s| s.to_str()).unwrap_or("robot");
    Ok(Imported {
        format: Format::Wirex,
        sources: vec![path.to_path_buf()],
        name: spec_name(opts, stem),
        kind,
        mass,
        g,
        rope,
        grid: grid_from_anchors(&cables, kind.is_spatial()),
        cables,
        took,
        guessed,
        ignored,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A file of `n` chains around a 0.2 m platform, centre of gravity `cog`.
    fn file(pattern: &str, n: usize, cog: &str) -> String {
        let mut chains = String::new();
        for k in 0..n {
            let t = k as f64 * std::f64::consts::TAU / n as f64;
            let z = if k % 2 == 0 { 0.0 } else { 2.0 };
            chains.push_str(&format!(
                r#"<chain id="{k}" winchtype="w"><base x="{}" y="{}" z="{z}" radius="0.1"/>
                <platform x="{}" y="{}" z="0.1"/></chain>"#,
                2.0 * t.cos(),
                2.0 * t.sin(),
                0.1 * t.cos(),
                0.1 * t.sin()
            ));
        }
        format!(
            r#"<models><robot name="r" motionpattern="{pattern}"><geometry>{chains}</geometry>
            <platform mass="3.0"><centerofgravity {cog}/></platform></robot>
            <cable elasticity="1e9" radius="0.002" minimum_load="5"/>
            <winch name="w"><cable f_max="300"/></winch></models>"#
        )
    }

    fn import_text(text: &str) -> Result<Imported, ImportError> {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("r.wcrfx");
        std::fs::write(&path, text).unwrap();
        read(&path, &Options::default())
    }

    #[test]
    fn chains_rope_and_winch_become_cables() {
        let r = import_text(&file("3R3T", 8, r#"x="0" y="0" z="0.1""#)).unwrap();
        assert_eq!(r.kind, RobotKind::Spatial(SpatialKind::R3T3));
        assert_eq!(r.cables.len(), 8);
        // p at the centre of gravity (inside the attachments' box): b = platform - cog.
        assert_eq!(r.cables[0].attach, [0.1, 0.0, 0.0]);
        assert_eq!(r.cables[1].anchor[2], 2.0);
        assert_eq!((r.cables[3].tau_min, r.cables[3].tau_max), (5.0, 300.0));
        assert_eq!((r.rope.e, r.rope.diameter), (1e9, 0.004));
        assert_eq!(r.mass, 3.0);
        // A placeholder centre of gravity (outside the box) is ignored.
        let r = import_text(&file("3R3T", 8, r#"x="0" y="1" z="0.2""#)).unwrap();
        assert_eq!(r.cables[0].attach, [0.1, 0.0, 0.1]);
        assert!(r.ignored.iter().any(|i| i.contains("placeholder")));
    }

    #[test]
    fn what_cdpr_lacks_is_refused_naming_the_element() {
        let e = import_text(&file("2R3T", 8, "")).unwrap_err().to_string();
        assert!(
            e.contains(":1: <robot name=\"r\" motionpattern=\"2R3T\">: motion pattern"),
            "{e}"
        );
        let e = import_text(&file("3R3T", 5, r#"x="0" y="0" z="0""#))
            .unwrap_err()
            .to_string();
        assert!(e.contains("<geometry>: 5 cables cannot hold a 3r3t"), "{e}");
        let no_winch = file("3R3T", 8, r#"x="0" y="0" z="0""#).replace("name=\"w\"", "name=\"v\"");
        let e = import_text(&no_winch).unwrap_err().to_string();
        assert!(e.contains("<chain id=\"0\">: no maximum tension"), "{e}");
    }
}

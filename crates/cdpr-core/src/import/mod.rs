//! Import of robots modelled in other tools into a sweep spec: CASPR's XML models
//! ([`caspr`]: a `*_cables.xml` with its `*_bodies.xml`) and WireX's `.wcrfx` ([`wirex`]).
//! A reader fills one [`Imported`] robot (SI units as in the files, the platform point p
//! at the centre of mass, where the file gives one that is not a placeholder) and notes
//! what it took, guessed and ignored; [`write`] turns it into spec text with those notes
//! in its header, and [`import`] checks that text with the sweep spec's own parser, so a
//! robot cdpr cannot evaluate is refused here, naming the element.
pub mod caspr;
pub mod wirex;
pub mod write;

use crate::spec::blocks::RobotKind;
use crate::sweep::Spec;
use std::path::{Path, PathBuf};
use thiserror::Error;

/// Why a file could not be imported. Nothing is written on any of them.
#[derive(Debug, Error)]
pub enum ImportError {
    #[error("{file}: cannot read: {source}")]
    Read {
        file: String,
        source: std::io::Error,
    },
    #[error("{file}: not an XML file: {message}")]
    Xml { file: String, message: String },
    #[error(
        "{file}: not a robot file cdpr imports: give a CASPR `*_cables.xml` (with its `*_bodies.xml` beside it) or a WireX `.wcrfx`"
    )]
    Format { file: String },
    /// An element that has no counterpart in cdpr, or a value that is missing or wrong.
    #[error("{file}:{line}: <{element}>: {message}")]
    Element {
        file: String,
        line: u32,
        element: String,
        message: String,
    },
    #[error("the spec imported from {file} is refused by the spec layer: {source}")]
    Spec {
        file: String,
        source: crate::spec::SpecError,
    },
}

/// What `cdpr import` may be told.
#[derive(Clone, Debug, Default)]
pub struct Options {
    /// The spec's `name` (default: the file's stem).
    pub name: Option<String>,
    /// CASPR: the cable set to import (default: the file's `default_cable_set`).
    pub cable_set: Option<String>,
}

/// The formats [`import`] reads.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    Caspr,
    Wirex,
}

impl Format {
    pub fn as_str(self) -> &'static str {
        match self {
            Format::Caspr => "CASPR",
            Format::Wirex => "WireX",
        }
    }
}

/// The rope of every cable: E (Pa), diameter (m), extra length lc (m).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rope {
    pub e: f64,
    pub diameter: f64,
    pub lc: f64,
}

/// The rope used when a file gives none: the thesis rope of MODEL.md (7×7 stainless,
/// 1.5 mm), without its test rig's extra length.
pub const GUESSED_ROPE: Rope = Rope {
    e: 57.3e9,
    diameter: 0.0015,
    lc: 0.0,
};

/// One imported cable: anchor in the base frame, attachment relative to p in the platform
/// frame (zero for point masses), tension bounds (N).
#[derive(Clone, Debug, PartialEq)]
pub struct ImportedCable {
    /// The cable's name or id in the file.
    pub label: String,
    pub anchor: [f64; 3],
    pub attach: [f64; 3],
    pub tau_min: f64,
    pub tau_max: f64,
}

/// One grid axis `{start, stop, step}`; `step = 0` is one value (a slice).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AxisRange {
    pub start: f64,
    pub stop: f64,
    pub step: f64,
}

/// A robot read from a file, in the terms of a sweep spec.
#[derive(Clone, Debug)]
pub struct Imported {
    pub format: Format,
    /// The files read.
    pub sources: Vec<PathBuf>,
    pub name: String,
    pub kind: RobotKind,
    pub mass: f64,
    pub g: f64,
    pub rope: Rope,
    pub cables: Vec<ImportedCable>,
    /// x, y and (spatial kinds) z of p.
    pub grid: [AxisRange; 3],
    /// Header notes: where p sits, where each value came from ...
    pub took: Vec<String>,
    /// ... what was guessed ...
    pub guessed: Vec<String>,
    /// ... and what was ignored.
    pub ignored: Vec<String>,
}

/// A robot and its spec text, checked by the sweep spec parser.
#[derive(Clone, Debug)]
pub struct ImportedSpec {
    pub robot: Imported,
    pub text: String,
}

/// Reads `path` (its format from its name), writes the spec text and checks it with
/// [`Spec::from_str_at`] (as `cdpr plan` would read it).
pub fn import(path: &Path, opts: &Options) -> Result<ImportedSpec, ImportError> {
    let robot = match detect(path)? {
        Format::Caspr => caspr::read(path, opts)?,
        Format::Wirex => wirex::read(path, opts)?,
    };
    let text = write::spec_text(&robot);
    let file = path.display().to_string();
    Spec::from_str_at(&text, Path::new(&format!("{}.toml", robot.name)))
        .map_err(|source| ImportError::Spec { file, source })?;
    Ok(ImportedSpec { robot, text })
}

/// The format of `path`: `.wcrfx` is WireX, `*_cables.xml` or `*_bodies.xml` CASPR.
pub fn detect(path: &Path) -> Result<Format, ImportError> {
    let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("");
    if name.ends_with(".wcrfx") {
        Ok(Format::Wirex)
    } else if name.ends_with("_cables.xml") || name.ends_with("_bodies.xml") {
        Ok(Format::Caspr)
    } else {
        Err(ImportError::Format {
            file: path.display().to_string(),
        })
    }
}

/// The spec name from `--name` or the file stem (characters outside letters, digits and
/// `- _ .` become `_`).
pub(crate) fn spec_name(opts: &Options, stem: &str) -> String {
    if let Some(n) = &opts.name {
        return n.clone();
    }
    stem.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || "-_.".contains(c) {
                c
            } else {
                '_'
            }
        })
        .collect()
}

/// An XML file read into text (roxmltree borrows it).
pub(crate) struct XmlFile {
    pub file: String,
    pub text: String,
}

impl XmlFile {
    pub fn read(path: &Path) -> Result<XmlFile, ImportError> {
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|source| ImportError::Read {
            file: file.clone(),
            source,
        })?;
        Ok(XmlFile { file, text })
    }

    pub fn parse(&self) -> Result<roxmltree::Document<'_>, ImportError> {
        let opts = roxmltree::ParsingOptions {
            allow_dtd: true,
            ..Default::default()
        };
        roxmltree::Document::parse_with_options(&self.text, opts).map_err(|e| ImportError::Xml {
            file: self.file.clone(),
            message: e.to_string(),
        })
    }

    /// An [`ImportError::Element`] at `node`.
    pub fn err(&self, node: roxmltree::Node, message: impl Into<String>) -> ImportError {
        let pos = node.document().text_pos_at(node.range().start);
        ImportError::Element {
            file: self.file.clone(),
            line: pos.row,
            element: tag_of(node),
            message: message.into(),
        }
    }

    /// The one child element `name` of `node`.
    pub fn child<'a, 'i>(
        &self,
        node: roxmltree::Node<'a, 'i>,
        name: &str,
    ) -> Result<roxmltree::Node<'a, 'i>, ImportError> {
        node.children()
            .find(|c| c.has_tag_name(name))
            .ok_or_else(|| self.err(node, format!("has no <{name}> element")))
    }

    /// A finite number in attribute `attr` of `node`.
    pub fn attr_f64(&self, node: roxmltree::Node, attr: &str) -> Result<f64, ImportError> {
        let v = node
            .attribute(attr)
            .ok_or_else(|| self.err(node, format!("has no {attr}=\"...\" attribute")))?;
        self.number(node, attr, v)
    }

    /// A finite number in the text of `node`'s child `name`.
    pub fn child_f64(&self, node: roxmltree::Node, name: &str) -> Result<f64, ImportError> {
        let c = self.child(node, name)?;
        self.number(c, name, c.text().unwrap_or("").trim())
    }

    /// `n` whitespace-separated finite numbers in `text` (of `node`, field `what`).
    pub fn numbers(
        &self,
        node: roxmltree::Node,
        what: &str,
        text: &str,
        n: usize,
    ) -> Result<Vec<f64>, ImportError> {
        let v = text
            .split_whitespace()
            .map(|t| self.number(node, what, t))
            .collect::<Result<Vec<f64>, _>>()?;
        if v.len() != n {
            return Err(self.err(
                node,
                format!(
                    "{what} has {} numbers, expected {n}: \"{}\"",
                    v.len(),
                    text.trim()
                ),
            ));
        }
        Ok(v)
    }

    fn number(&self, node: roxmltree::Node, what: &str, v: &str) -> Result<f64, ImportError> {
        match v.trim().parse::<f64>() {
            Ok(x) if x.is_finite() => Ok(x),
            _ => Err(self.err(node, format!("{what} = \"{v}\" is not a finite number"))),
        }
    }
}

/// `<name a="v" ...>` of an element, for messages (the attributes that identify it).
fn tag_of(node: roxmltree::Node) -> String {
    let mut s = node.tag_name().name().to_string();
    for a in node.attributes() {
        if ["name", "id", "type", "motionpattern", "num"].contains(&a.name()) {
            s.push_str(&format!(" {}=\"{}\"", a.name(), a.value()));
        }
    }
    s
}

/// `n` cables must hold `kind` (M + 1 at least, the model's maximum at most).
pub(crate) fn check_cable_count(
    xml: &XmlFile,
    node: roxmltree::Node,
    kind: RobotKind,
    n: usize,
) -> Result<(), ImportError> {
    let need = kind.dof() + 1;
    if n < need {
        return Err(xml.err(
            node,
            format!(
                "{n} cables cannot hold a {kind} platform in cdpr: it needs at least {need} \
                 (M + 1, tensions in the cables only; a robot that relies on gravity as its \
                 last cable is not modelled)"
            ),
        ));
    }
    if n > crate::model::MAX_CABLES {
        return Err(xml.err(
            node,
            format!(
                "{n} cables: cdpr models at most {}",
                crate::model::MAX_CABLES
            ),
        ));
    }
    Ok(())
}

/// Two cables on one fixed anchor: the spec layer refuses them; say which, in the file.
pub(crate) fn check_shared_anchors(
    xml: &XmlFile,
    node: roxmltree::Node,
    cables: &[ImportedCable],
) -> Result<(), ImportError> {
    for (j, b) in cables.iter().enumerate() {
        if let Some(a) = cables[..j].iter().find(|a| a.anchor == b.anchor) {
            return Err(xml.err(
                node,
                format!(
                    "cables \"{}\" and \"{}\" leave from the same anchor {:?}: cdpr models \
                     each cable with its own anchor point (two cables over one pulley are \
                     not modelled)",
                    a.label, b.label, b.anchor
                ),
            ));
        }
    }
    Ok(())
}

/// Number of grid intervals over an axis taken from a box.
const GRID_INTERVALS: f64 = 16.0;

/// `{start, stop, step}` over `[lo, hi]` with about [`GRID_INTERVALS`] steps of a round
/// length (1, 2, 2.5 or 5 × 10^k); one value when `lo == hi`.
pub(crate) fn axis_over(lo: f64, hi: f64) -> AxisRange {
    let ext = hi - lo;
    if ext <= 0.0 {
        return AxisRange {
            start: lo,
            stop: lo,
            step: 0.0,
        };
    }
    let raw = ext / GRID_INTERVALS;
    let p = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 2.5, 5.0, 10.0]
        .iter()
        .map(|m| m * p)
        .find(|s| *s >= raw * (1.0 - 1e-12))
        .unwrap_or(10.0 * p);
    AxisRange {
        start: lo,
        stop: hi,
        step,
    }
}

/// The grid from the anchors' box (files without workspace bounds): each axis inset by a
/// tenth of its extent; when the anchors' heights span less than `h = max(x, y extent)/2`
/// (a suspended robot, anchors near one height), z runs from `h` below the lowest anchor
/// to `h/10` below it.
pub(crate) fn grid_from_anchors(cables: &[ImportedCable], spatial: bool) -> [AxisRange; 3] {
    let lo = |i: usize| {
        cables
            .iter()
            .map(|c| c.anchor[i])
            .fold(f64::INFINITY, f64::min)
    };
    let hi = |i: usize| {
        cables
            .iter()
            .map(|c| c.anchor[i])
            .fold(f64::NEG_INFINITY, f64::max)
    };
    let inset = |i: usize| {
        let e = hi(i) - lo(i);
        axis_over(lo(i) + 0.1 * e, hi(i) - 0.1 * e)
    };
    let (x, y) = (inset(0), inset(1));
    let z = if !spatial {
        axis_over(0.0, 0.0)
    } else {
        let h = (hi(0) - lo(0)).max(hi(1) - lo(1)) / 2.0;
        if hi(2) - lo(2) < h {
            axis_over(lo(2) - h, lo(2) - 0.1 * h)
        } else {
            inset(2)
        }
    };
    [x, y, z]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn axes_take_round_steps_over_their_box() {
        let a = axis_over(-4.5, 4.5);
        assert_eq!((a.start, a.stop, a.step), (-4.5, 4.5, 1.0));
        assert_eq!(axis_over(0.0, 3.5).step, 0.25);
        assert_eq!(axis_over(0.0, 600.0).step, 50.0);
        assert_eq!(axis_over(0.0, 1.6).step, 0.1);
        assert_eq!(axis_over(2.0, 2.0).step, 0.0);
        // About 16 steps, never more.
        for ext in [0.37, 1.0, 2.34, 9.0, 14.6, 520.0] {
            let n = ext / axis_over(0.0, ext).step;
            assert!((6.4..=16.0 + 1e-9).contains(&n), "{ext}: {n}");
        }
    }

    #[test]
    fn names_keep_spec_characters() {
        let o = Options::default();
        assert_eq!(spec_name(&o, "IPAnema_1"), "IPAnema_1");
        assert_eq!(spec_name(&o, "NIST RoboCrane (v2)"), "NIST_RoboCrane__v2_");
        let o = Options {
            name: Some("x".into()),
            ..Options::default()
        };
        assert_eq!(spec_name(&o, "IPAnema_1"), "x");
    }

    #[test]
    fn formats_come_from_the_file_name() {
        assert_eq!(detect(Path::new("a/IPAnema.wcrfx")).unwrap(), Format::Wirex);
        assert_eq!(detect(Path::new("FAST_cables.xml")).unwrap(), Format::Caspr);
        assert_eq!(detect(Path::new("FAST_bodies.xml")).unwrap(), Format::Caspr);
        let e = detect(Path::new("robot.xml")).unwrap_err().to_string();
        assert!(e.contains("robot.xml") && e.contains("_cables.xml"), "{e}");
    }
}

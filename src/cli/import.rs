//! `cdpr import`: a CASPR or WireX robot model → a sweep spec (stdout, or `--out`).
use anyhow::{Context, Result};
use cdpr_core::import::{Options, import};
use clap::Args;
use std::io::Write;
use std::path::PathBuf;

/// Arguments of `cdpr import`.
#[derive(Debug, Args)]
pub struct ImportArgs {
    /// A CASPR `*_cables.xml` (its `*_bodies.xml` beside it) or a WireX `.wcrfx`.
    pub file: PathBuf,
    /// Write the spec here (default: stdout). Nothing is written when the import fails.
    #[arg(long, value_name = "SPEC.toml")]
    pub out: Option<PathBuf>,
    /// The spec's name (default: the file's stem).
    #[arg(long)]
    pub name: Option<String>,
    /// CASPR: the cable set to import (default: the file's default_cable_set).
    #[arg(long, value_name = "ID")]
    pub cable_set: Option<String>,
}

/// Runs `cdpr import`.
pub fn run(a: ImportArgs) -> Result<()> {
    let opts = Options {
        name: a.name,
        cable_set: a.cable_set,
    };
    let spec = import(&a.file, &opts)?;
    match a.out {
        None => std::io::stdout().write_all(spec.text.as_bytes())?,
        Some(out) => {
            // Whole file or none: a temp file beside it, renamed into place.
            let dir = out.parent().filter(|d| !d.as_os_str().is_empty());
            let name = out.file_name().context("--out names no file")?;
            let tmp = dir
                .map(|d| d.to_path_buf())
                .unwrap_or_default()
                .join(format!(".{}.tmp", name.to_string_lossy()));
            std::fs::write(&tmp, &spec.text)
                .with_context(|| format!("writing {}", tmp.display()))?;
            std::fs::rename(&tmp, &out).with_context(|| format!("writing {}", out.display()))?;
            eprintln!(
                "{}: {} robot, {} cables -> {} (check the header for what was guessed)",
                a.file.display(),
                spec.robot.kind,
                spec.robot.cables.len(),
                out.display()
            );
        }
    }
    Ok(())
}

//! The report as files in one folder: `report.md` (the ladder, drift and smoothing tables),
//! `ladder.csv`, `error_vs_time.svg` and, where a setting has one, `flip_worst.png`.

use std::path::Path;

use super::{LadderPlan, drift_markdown, error_ladder, ladder_csv, ladder_markdown, plot_ladder};
use crate::assets::LoadedScene;
use crate::render::RenderError;

/// Why a report was not written.
#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    #[error(transparent)]
    Render(#[from] RenderError),
    /// A file of the report could not be written: the folder is the user's to fix.
    #[error("{0}")]
    Unwritable(String),
}

/// The files each report writes, as `phong report` lists them.
pub const REPORT_FILES: &str = "report.md, ladder.csv, error_vs_time.svg, flip_worst.png";

/// Measures `scene` by `plan` and writes the report's files into the folder `out`, which must
/// exist; returns the Markdown, as `report.md` holds it.
pub fn write_report(
    scene: &LoadedScene,
    plan: &LadderPlan,
    out: &Path,
) -> Result<String, ReportError> {
    let ladder = error_ladder(scene, plan)?;
    let rungs = &ladder.rungs;
    let worst = ladder
        .worst_flip_map
        .as_ref()
        .map_or(String::new(), |(label, _)| {
            format!("The ꟻLIP error map of the worst setting, {label}: flip_worst.png.\n\n")
        });
    let markdown = format!(
        "# phong report: {}\n\n{}\n{worst}{}\n{}",
        scene.path.display(),
        ladder_markdown(rungs, plan.truth_samples_per_axis),
        drift_markdown(scene),
        super::smoothing_markdown()
    );
    let unwritable = |path: &Path, e: &dyn std::fmt::Display| {
        ReportError::Unwritable(format!("cannot write {}: {e}", path.display()))
    };
    let write = |name: &str, text: &str| {
        let path = out.join(name);
        std::fs::write(&path, text).map_err(|e| unwritable(&path, &e))
    };
    write("report.md", &markdown)?;
    write("ladder.csv", &ladder_csv(rungs))?;
    plot_ladder(rungs, &out.join("error_vs_time.svg")).map_err(ReportError::Unwritable)?;
    if let Some((_, map)) = &ladder.worst_flip_map {
        let path = out.join("flip_worst.png");
        map.save(&path).map_err(|e| unwritable(&path, &e))?;
    }
    Ok(markdown)
}

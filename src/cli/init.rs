//! `phong init`: the scene a bare model opens in, written as an editable RON file beside
//! where the user asked.

use std::path::{Path, PathBuf};

use super::{Failure, bad_argument, load_without_drawing};
use crate::assets::{self, source};
use crate::core::terminal;
use crate::output;

pub(super) fn init_command(
    model: &Path,
    output: Option<PathBuf>,
    force: bool,
    up: assets::model::UpAxis,
) -> Result<(), Failure> {
    if !assets::model::is_model(model) {
        return Err(bad_argument(
            "init",
            format!(
                "{}: name a model (.obj) to make a scene for",
                model.display()
            ),
        ));
    }
    let output = output.unwrap_or_else(|| {
        let mut name = model.file_stem().unwrap_or_default().to_os_string();
        name.push(".ron");
        PathBuf::from(name)
    });
    // Also what keeps `-o MODEL.obj --force` from writing the scene over the model.
    if !assets::model::is_scene_file(&output) {
        return Err(bad_argument(
            "init",
            format!(
                "{}: a scene file is named .ron (`phong view` opens it by that)",
                output.display()
            ),
        ));
    }
    if output.exists() && !force {
        return Err(bad_argument(
            "init",
            format!("{} exists already: --force replaces it", output.display()),
        ));
    }
    let overrides = assets::Overrides {
        up,
        ..Default::default()
    };
    let loaded = load_without_drawing(model, &overrides)?;
    let folder = match output.parent() {
        Some(parent) if !parent.as_os_str().is_empty() => parent,
        _ => Path::new("."),
    };
    std::fs::create_dir_all(folder)
        .map_err(|e| bad_argument("init", format!("cannot create {}: {e}", folder.display())))?;
    let obj = source::relative_to(folder, model);
    let Some(obj) = obj.to_str() else {
        return Err(bad_argument(
            "init",
            format!(
                "{}: the name is not UTF-8, and a RON scene names its model in UTF-8 text: rename the model, or link it under a UTF-8 name",
                model.display()
            ),
        ));
    };
    let text = assets::model::scene_ron(&loaded.desc, obj);
    output::write_file(&output, text.as_bytes()).map_err(|e| bad_argument("init", e))?;
    terminal::print(&format!(
        "wrote {}: open it with `phong view {}`",
        output.display(),
        output.display()
    ));
    Ok(())
}

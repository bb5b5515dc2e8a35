//! Which part each face belongs to: the rules that turn `g`, `o` and `usemtl` lines into named
//! runs of faces. Only names and materials live here; the faces themselves stay with the reader.
//!
//! Two conventions for `g NAME` meet in real files, so a `g` line is read as follows:
//! 1. faces read with no group at all (at the start of the file, or after a closing `g`) are
//!    **closed** by the next `g NAME`: they are named NAME (the seed's convention: "`g` names the
//!    faces read before it");
//! 2. faces that follow a `usemtl` switch inside a group that already had faces are closed by a
//!    `g NAME` directly after them when their material is called NAME too (McGuire's Cornell box:
//!    `usemtl shortBox`, the box's faces, then `g shortBox`);
//! 3. any other `g NAME`, and every `o NAME`, **opens** a group for the faces that follow (the
//!    standard reading).
//!
//! After a closing `g`, the faces that follow have no group until the next `g`. A
//! `material PRESET` line gives its preset to the faces read just before it.

use super::PresetLine;

/// What a run of consecutive faces is called and drawn with, once the file is read.
#[derive(Clone, Debug, PartialEq)]
pub(super) struct RunLabel {
    /// `None` for faces no group ever named: the file's stem names them.
    pub group: Option<String>,
    /// The `usemtl` material name and the line that set it.
    pub usemtl: Option<(String, usize)>,
    pub preset: Option<PresetLine>,
}

#[derive(Debug)]
struct Run {
    label: RunLabel,
    /// A following `g` may still name these faces (rules 1 and 2).
    awaiting_name: bool,
    /// The run started with a `usemtl` switch inside a group that had faces (rule 2).
    after_material_switch: bool,
    /// Faces may still join the run.
    open: bool,
}

/// The naming state while a file is read, statement by statement.
#[derive(Debug, Default)]
pub(super) struct GroupNaming {
    group: Option<String>,
    group_has_faces: bool,
    usemtl: Option<(String, usize)>,
    runs: Vec<Run>,
}

impl GroupNaming {
    pub fn use_material(&mut self, name: &str, line: usize) {
        self.usemtl = Some((name.to_string(), line));
    }

    /// A `g NAME` line: it closes the faces before it (rules 1 and 2) or opens a group.
    pub fn group(&mut self, name: String) {
        let closes = self.runs.last().is_some_and(|run| {
            run.open
                && run.awaiting_name
                && (!run.after_material_switch
                    || run
                        .label
                        .usemtl
                        .as_ref()
                        .is_some_and(|(mtl, _)| *mtl == name))
        });
        if closes {
            let run = self.runs.last_mut().expect("checked above");
            run.label.group = Some(name);
            run.open = false;
            self.group = None;
            self.group_has_faces = false;
        } else {
            self.open_group(name);
        }
    }

    /// An `o NAME` line, which always opens.
    pub fn object(&mut self, name: String) {
        self.open_group(name);
    }

    /// A face: the index of the run it joins.
    pub fn face(&mut self) -> usize {
        let continues_run = self.runs.last().is_some_and(|run| {
            run.open
                && run.label.group == self.group
                && run.label.usemtl.as_ref().map(|m| &m.0) == self.usemtl.as_ref().map(|m| &m.0)
        });
        if !continues_run {
            let after_material_switch = self.group.is_some() && self.group_has_faces;
            self.runs.push(Run {
                label: RunLabel {
                    group: self.group.clone(),
                    usemtl: self.usemtl.clone(),
                    preset: None,
                },
                awaiting_name: self.group.is_none() || after_material_switch,
                after_material_switch,
                open: true,
            });
        }
        self.group_has_faces = true;
        self.runs.len() - 1
    }

    /// A `material PRESET` line, for the faces read just before it.
    pub fn preset(&mut self, preset: PresetLine) -> Result<(), String> {
        let run = self.runs.last_mut().ok_or(
            "material line before any face: it names the preset of the faces read before it",
        )?;
        run.label.preset = Some(preset);
        Ok(())
    }

    /// Every run's label, in the order the runs began.
    pub fn finish(self) -> Vec<RunLabel> {
        self.runs.into_iter().map(|run| run.label).collect()
    }

    fn open_group(&mut self, name: String) {
        if let Some(run) = self.runs.last_mut() {
            run.open = false;
        }
        self.group = Some(name);
        self.group_has_faces = false;
    }
}

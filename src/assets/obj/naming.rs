//! Which part each face belongs to: the `g`, `o`, `usemtl` and `material` lines of a file, as a
//! list of events between runs of faces, read under one of two conventions.
//!
//! **Standard** (what tobj, tinyobjloader and Blender do): `g NAME` and `o NAME` open a group
//! for the faces that follow; faces before any group have none (the file's stem names them).
//!
//! **Closing** (the original program's reading, and McGuire's Cornell box):
//! 1. faces read with no group at all (at the start of the file, or after a closing `g`) are
//!    **closed** by the next `g NAME`: they are named NAME ("`g` names the faces read before
//!    it");
//! 2. faces that follow a `usemtl` switch inside a group that already had faces are closed by a
//!    `g NAME` directly after them when their material is called NAME too (McGuire's box:
//!    `usemtl shortBox`, the box's faces, then `g shortBox`);
//! 3. any other `g NAME`, and every `o NAME`, **opens** a group for the faces that follow.
//!
//! After a closing `g`, the faces that follow have no group until the next `g`. In both, a
//! `material PRESET` line gives its preset to the faces read just before it.
//!
//! Files written the closing way carry a sign no standard file needs: a `g` right after faces
//! that, read the standard way, gets no faces of its own (both Cornell box copies end their
//! tall box so). [`closing_signature`] finds it, for objects that leave the choice to phong.

use super::PresetLine;
use crate::scene::Groups;

/// What a file says between runs of faces, in order.
#[derive(Clone, Debug, PartialEq)]
pub(super) enum Event {
    /// One or more faces in a row, which the reader builds into run `run`.
    Faces {
        run: usize,
    },
    Group {
        name: String,
        line: usize,
    },
    Object {
        name: String,
    },
    UseMtl {
        name: String,
        line: usize,
    },
    Preset(PresetLine),
}

/// What a run of faces is called and drawn with.
#[derive(Clone, Debug, PartialEq)]
pub(super) struct RunLabel {
    /// `None` for faces no group ever named: the file's stem names them.
    pub group: Option<String>,
    /// The `usemtl` material name and the line that set it.
    pub usemtl: Option<(String, usize)>,
    pub preset: Option<PresetLine>,
}

/// The reading a file gets, and why.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Reading {
    Standard,
    Closing,
    /// Closing, chosen by phong: the `g` on this line closes faces and gets none of its own.
    ClosingDetected {
        line: usize,
    },
}

/// The reading `choice` asks for, or for [`Groups::Auto`] the one the file's events show.
pub(super) fn reading(choice: Groups, events: &[Event]) -> Reading {
    match choice {
        Groups::Standard => Reading::Standard,
        Groups::Closing => Reading::Closing,
        Groups::Auto => closing_signature(events)
            .map_or(Reading::Standard, |line| Reading::ClosingDetected { line }),
    }
}

/// One label per run the reader built, under `reading`.
pub(super) fn label_runs(events: &[Event], runs: usize, reading: Reading) -> Vec<RunLabel> {
    match reading {
        Reading::Standard => standard(events, runs),
        Reading::Closing | Reading::ClosingDetected { .. } => closing(events, runs),
    }
}

/// The line of a `g` that follows faces (with at most `material` lines between) and, read the
/// standard way, gets no faces before the next `g`, `o` or the end of the file.
pub(super) fn closing_signature(events: &[Event]) -> Option<usize> {
    events.iter().enumerate().find_map(|(i, event)| {
        let Event::Group { line, .. } = event else {
            return None;
        };
        let after_faces = events[..i]
            .iter()
            .rev()
            .find(|e| !matches!(e, Event::Preset(_)))
            .is_some_and(|e| matches!(e, Event::Faces { .. }));
        let gets_no_faces = events[i + 1..]
            .iter()
            .take_while(|e| !matches!(e, Event::Group { .. } | Event::Object { .. }))
            .all(|e| !matches!(e, Event::Faces { .. }));
        (after_faces && gets_no_faces).then_some(*line)
    })
}

fn standard(events: &[Event], runs: usize) -> Vec<RunLabel> {
    let mut labels = vec![None; runs];
    let mut group: Option<&str> = None;
    let mut usemtl: Option<(String, usize)> = None;
    let mut last_run = None;
    for event in events {
        match event {
            Event::Faces { run } => {
                labels[*run] = Some(RunLabel {
                    group: group.map(str::to_string),
                    usemtl: usemtl.clone(),
                    preset: None,
                });
                last_run = Some(*run);
            }
            Event::Group { name, .. } | Event::Object { name } => group = Some(name),
            Event::UseMtl { name, line } => usemtl = Some((name.clone(), *line)),
            Event::Preset(preset) => {
                if let Some(label) = last_run.and_then(|run| labels[run].as_mut()) {
                    label.preset = Some(preset.clone());
                }
            }
        }
    }
    labels
        .into_iter()
        .map(|label| label.expect("every run has a Faces event"))
        .collect()
}

fn closing(events: &[Event], runs: usize) -> Vec<RunLabel> {
    let mut naming = ClosingNaming::default();
    let mut run_of = vec![0; runs];
    for event in events {
        match event {
            Event::Faces { run } => run_of[*run] = naming.face(),
            Event::Group { name, .. } => naming.group(name),
            Event::Object { name } => naming.open_group(name),
            Event::UseMtl { name, line } => naming.usemtl = Some((name.clone(), *line)),
            Event::Preset(preset) => {
                if let Some(run) = naming.runs.last_mut() {
                    run.label.preset = Some(preset.clone());
                }
            }
        }
    }
    run_of
        .into_iter()
        .map(|run| naming.runs[run].label.clone())
        .collect()
}

#[derive(Debug)]
struct ClosingRun {
    label: RunLabel,
    /// A following `g` may still name these faces (rules 1 and 2).
    awaiting_name: bool,
    /// The run started with a `usemtl` switch inside a group that had faces (rule 2).
    after_material_switch: bool,
    /// Faces may still join the run.
    open: bool,
}

/// The closing reading's state, event by event.
#[derive(Debug, Default)]
struct ClosingNaming {
    group: Option<String>,
    group_has_faces: bool,
    usemtl: Option<(String, usize)>,
    runs: Vec<ClosingRun>,
}

impl ClosingNaming {
    /// A `g NAME` line: it closes the faces before it (rules 1 and 2) or opens a group.
    fn group(&mut self, name: &str) {
        let closes = self.runs.last().is_some_and(|run| {
            run.open
                && run.awaiting_name
                && (!run.after_material_switch
                    || run
                        .label
                        .usemtl
                        .as_ref()
                        .is_some_and(|(mtl, _)| mtl == name))
        });
        if closes {
            let run = self.runs.last_mut().expect("checked above");
            run.label.group = Some(name.to_string());
            run.open = false;
            self.group = None;
            self.group_has_faces = false;
        } else {
            self.open_group(name);
        }
    }

    /// Faces: the index of the run they join.
    fn face(&mut self) -> usize {
        let continues_run = self.runs.last().is_some_and(|run| {
            run.open
                && run.label.group == self.group
                && run.label.usemtl.as_ref().map(|m| &m.0) == self.usemtl.as_ref().map(|m| &m.0)
        });
        if !continues_run {
            let after_material_switch = self.group.is_some() && self.group_has_faces;
            self.runs.push(ClosingRun {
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

    fn open_group(&mut self, name: &str) {
        if let Some(run) = self.runs.last_mut() {
            run.open = false;
        }
        self.group = Some(name.to_string());
        self.group_has_faces = false;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn group(name: &str, line: usize) -> Event {
        Event::Group {
            name: name.into(),
            line,
        }
    }

    #[test]
    fn the_signature_is_a_group_after_faces_that_gets_none() {
        // The seed's tall box: faces, `material gold`, `g tallBox`, then the light's group.
        let seed = [
            Event::Faces { run: 0 },
            Event::Preset(PresetLine {
                name: "gold".into(),
                line: 3,
            }),
            group("tallBox", 4),
            group("light", 9),
            Event::Faces { run: 1 },
        ];
        assert_eq!(closing_signature(&seed), Some(4));
        // A standard file: every group gets the faces after it.
        let standard = [
            group("a", 1),
            Event::Faces { run: 0 },
            group("b", 5),
            Event::Faces { run: 1 },
        ];
        assert_eq!(closing_signature(&standard), None);
        // An empty group before any face is not the sign (exporters write `g default` so).
        let leading = [group("default", 1), group("a", 2), Event::Faces { run: 0 }];
        assert_eq!(closing_signature(&leading), None);
    }
}

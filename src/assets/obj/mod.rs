//! Wavefront OBJ → named parts of triangles, segments and points: `lexer` reads each line into
//! a statement, `naming` decides which part every run of elements belongs to, and `builder`
//! turns them into meshes as they are read; `stream` cuts the file into pieces as it is read,
//! so that the cores share the reading (`pieces` holds the two passes over a piece).
//!
//! The statements are read here rather than through `tobj` because parts depend on *where* each
//! `g` line sits among the faces (two conventions meet in real files, see `naming`), the original
//! program's `material PRESET` line is not OBJ, errors must name their line and byte, and one
//! byte that is not UTF-8 (in a comment, say) must not cost the whole file: `tobj` does none of
//! these.
//!
//! # Parts
//! A part is a run of elements (faces, `l` polylines, `p` points) with one name and one
//! material; it becomes one entity. Faces that
//! never get a name take the file's stem. Runs with the same name, material and preset are
//! merged into one part.
//!
//! # Geometry
//! A polygon becomes the fan from its first corner where every fan triangle winds its way, and is
//! ear-clipped in its plane where one would not (`builder`). A position may carry a colour
//! (`v x y z r g b`); a mesh keeps one per vertex only where its file has them. A face without
//! normals in the file gets its polygon normal by Newell's method, which follows the winding and
//! stays right for concave and slightly non-planar polygons; zero, NaN and infinite normals in the
//! file are replaced by it too. Faces with no area (the Newell normal vanishes) are dropped with a
//! warning: they cover no pixel and have no direction to light.
//!
//! # Memory
//! A file is read as a stream and never held whole. Faces go straight into their run's mesh as
//! they are read; beside the meshes a file costs its vertex attributes while its faces are
//! built, and the few pieces in flight, with 24 bytes for each of their lines that is not an
//! attribute (where the second pass finds it). A part's pieces are joined into the first one's
//! mesh, each freed once copied.

mod builder;
mod lexer;
mod naming;
mod pieces;
mod smooth;
mod stream;

use std::collections::HashMap;
use std::io::Read;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use glam::Vec3;

use crate::assets::LoadProgress;
use crate::assets::lines::LineError;
use crate::core::error::InputError;
use crate::core::mesh::MeshData;
use crate::scene::{Groups, Normals};
use builder::{FaceOutcome, MeshBuilder, NormalRule};
use lexer::{Element, RawCorner, Statement};
use naming::Event;
pub use naming::Reading;
use pieces::Counts;
pub(in crate::assets) use pieces::in_parallel;
use stream::{AttributeLookup, PieceStart};

/// What one OBJ file holds.
#[derive(Clone, Debug)]
pub struct ObjFile {
    pub parts: Vec<ObjPart>,
    /// Each `mtllib` line: the files it lists, resolved against the OBJ's folder.
    pub material_libraries: Vec<MaterialLibrary>,
    /// Things worth telling the user that do not stop the load.
    pub warnings: Vec<InputError>,
    /// How its `g` lines were read.
    pub reading: Reading,
}

#[derive(Clone, Debug, PartialEq)]
pub struct MaterialLibrary {
    pub line: usize,
    pub files: Vec<PathBuf>,
}

/// A `material PRESET` line.
#[derive(Clone, Debug, PartialEq)]
pub struct PresetLine {
    pub name: String,
    pub line: usize,
}

#[derive(Clone, Debug)]
pub struct ObjPart {
    pub name: String,
    /// The `usemtl` material name and the line that set it.
    pub usemtl: Option<(String, usize)>,
    pub preset: Option<PresetLine>,
    /// Polygons as written in the file (before they are split), not counting dropped ones.
    pub face_count: usize,
    /// Shared, so a reload that finds the file unchanged hands the renderer the same mesh.
    pub mesh: Arc<MeshData>,
}

/// Parses OBJ bytes; `path` names the file in errors, gives unnamed faces its stem and is the
/// folder `mtllib` paths are resolved against; `groups` chooses how `g` lines are read.
pub fn parse_obj(bytes: &[u8], path: &Path, groups: Groups) -> Result<ObjFile, InputError> {
    let reading = ReadOptions {
        groups,
        normals: Normals::File,
        unlit: false,
    };
    read_obj(bytes, bytes.len() as u64, path, reading, None)
}

/// How an object's OBJ file is read: the parts its `g` lines make, and its normals.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct ReadOptions {
    pub groups: Groups,
    pub normals: Normals,
    /// Nothing will light the meshes: corners the file does not give a normal share one vertex
    /// wherever position and texture coordinate agree, with the normal of the first face that
    /// made it. For a load that only counts, bounds and frames what it reads.
    pub unlit: bool,
}

/// Reads an OBJ from `source` as a stream, as `options` say, telling `progress` how far it has
/// read of the `size` bytes the source holds. `path` names the file in errors and places its
/// `mtllib` files.
///
/// The file is cut into pieces as it is read, and each piece read in two passes over the cores
/// (see `stream`): its attributes, then its faces against every attribute before them. Beside
/// what it yields and its vertex attributes, a file costs a few megabytes however large it is.
/// Pieces are cut by their bytes alone, so what a file yields, errors included, depends neither
/// on how the stream delivers it nor on how many cores there are.
pub fn read_obj(
    source: impl Read,
    size: u64,
    path: &Path,
    options: ReadOptions,
    progress: Option<&LoadProgress>,
) -> Result<ObjFile, InputError> {
    if let Some(progress) = progress {
        // Each byte is read twice: once for attributes, once for faces.
        progress.start(path, 2 * size as usize);
    }
    let mut file = FileSoFar::new(path, options);
    let mut faces = ReadSoFar::default();
    stream::read_pieces(
        &mut stream::Cutter::new(source, size),
        &|bytes, statements, start, attributes| {
            read_faces(bytes, statements, path, options, attributes, start)
        },
        progress,
        |piece| file.next_piece(piece),
        |piece| piece.map(|piece| faces.join(piece)),
        |e| InputError::new(path, format!("cannot read OBJ file: {e}")),
    )?;
    file.finish(faces)
}

/// What the pieces' first passes have told so far, and where the next piece starts.
struct FileSoFar<'a> {
    path: &'a Path,
    options: ReadOptions,
    next: PieceStart,
    /// The first attribute line that could not be read, which stopped the reading.
    attribute_error: Option<(usize, LineError)>,
    /// The file's first line that is not blank or a comment, and its keyword.
    first_line: Option<(usize, String)>,
    saw_an_attribute: bool,
}

impl<'a> FileSoFar<'a> {
    fn new(path: &'a Path, options: ReadOptions) -> Self {
        Self {
            path,
            options,
            next: PieceStart {
                first_line: 1,
                defined: Counts::default(),
                smoothing_group: 1,
                faces_before: false,
            },
            attribute_error: None,
            first_line: None,
            saw_an_attribute: false,
        }
    }

    /// Takes in the next piece's first pass: where the piece starts, and whether the reading
    /// goes on after it.
    fn next_piece(&mut self, piece: &mut pieces::PieceAttributes) -> (PieceStart, bool) {
        let start = self.next;
        let in_file = |line: usize| start.first_line + line - 1;
        if let Some((line, error)) = piece.error.take() {
            self.attribute_error = Some((in_file(line), error));
        }
        if self.first_line.is_none() {
            self.first_line = piece
                .first_line
                .take()
                .map(|(line, keyword)| (in_file(line), keyword));
        }
        self.saw_an_attribute |= piece.has_attributes;
        self.next = PieceStart {
            first_line: start.first_line + piece.line_ends,
            defined: start.defined.plus(Counts::of(&piece.attributes)),
            smoothing_group: piece.last_smoothing_group.unwrap_or(start.smoothing_group),
            faces_before: start.faces_before || piece.has_faces,
        };
        (start, self.attribute_error.is_none())
    }

    fn finish(self, faces: ReadSoFar) -> Result<ObjFile, InputError> {
        let path = self.path;
        if let Some((line, error)) = self.attribute_error {
            return Err(InputError {
                column: error.byte,
                ..InputError::at_line(path, line, error.message)
            });
        }
        let no_statement = !self.saw_an_attribute && !faces.saw_a_statement;
        if let Some((line, keyword)) = self.first_line.filter(|_| no_statement) {
            return Err(InputError::at_line(
                path,
                line,
                format!(
                    "'{keyword}' is not an OBJ statement, and no line of the file is one: this is not an OBJ file"
                ),
            ));
        }
        Ok(faces.finish(path, self.options))
    }
}

/// The second pass over one piece: its faces, naming lines and warnings, from the lines the
/// first pass left to it.
fn read_faces(
    piece: &[u8],
    statements: &[pieces::StatementLine],
    path: &Path,
    options: ReadOptions,
    attributes: &AttributeLookup<'_>,
    start: PieceStart,
) -> Result<ReadSoFar, InputError> {
    let mut reader = Reader::new(path, options, attributes, start);
    for statement in statements {
        let line = start.first_line + statement.line as usize - 1;
        reader.defined = start.defined.at(statement);
        let content = &piece[statement.start as usize..statement.end as usize];
        lexer::statement(content)
            .and_then(|read| reader.statement(read, line))
            .map_err(|e| InputError {
                column: e.byte,
                ..InputError::at_line(path, line, e.message)
            })?;
    }
    Ok(reader.finish())
}

/// One corner of a face: its attributes, each with its 0-based index in the file's list of
/// them (which tells vertices apart).
#[derive(Clone, Copy, Debug)]
struct Corner {
    position: (u32, Vec3),
    /// The position's colour, where the file gives positions colours.
    color: Option<[f32; 3]>,
    uv: Option<(u32, [f32; 2])>,
    normal: Option<(u32, Vec3)>,
}

/// One piece's vertex attributes, which faces index into (through `stream::AttributeLookup`,
/// over every piece read so far).
#[derive(Default)]
struct Attributes {
    positions: Vec<Vec3>,
    /// Empty until a position of the piece has a colour; from then on one per position, white
    /// for those written without.
    colors: Vec<[f32; 3]>,
    uvs: Vec<[f32; 2]>,
    normals: Vec<Vec3>,
}

impl Attributes {
    fn push_position(&mut self, position: Vec3, color: Option<[f32; 3]>) {
        if color.is_some() || !self.colors.is_empty() {
            self.colors.resize(self.positions.len(), WHITE);
            self.colors.push(color.unwrap_or(WHITE));
        }
        self.positions.push(position);
    }
}

/// The colour of a position written without one, in a file whose other positions have them.
const WHITE: [f32; 3] = [1.0; 3];

/// Consecutive faces with no naming statement between them, built as they are read.
#[derive(Default)]
struct Run {
    builder: MeshBuilder,
    face_count: usize,
}

/// What the second pass has made of the file so far: one piece's, or the pieces' joined.
#[derive(Default)]
struct ReadSoFar {
    events: Vec<Event>,
    /// Each run's faces, in a segment for each piece it spans.
    runs: Vec<Vec<Segment>>,
    material_libraries: Vec<MaterialLibrary>,
    warnings: Vec<InputError>,
    /// Some line was an OBJ statement, known or read past.
    saw_a_statement: bool,
}

/// The faces of one run that lie in one piece, built.
struct Segment {
    mesh: MeshData,
    flat_corners: Vec<smooth::FlatCorner>,
    face_count: usize,
}

impl ReadSoFar {
    /// Adds the next piece; a run of faces cut between the two becomes one again.
    fn join(&mut self, piece: ReadSoFar) {
        let mut events = piece.events.into_iter().peekable();
        let mut runs = piece.runs.into_iter();
        let cut_run = matches!(self.events.last(), Some(Event::Faces { .. }))
            && matches!(events.peek(), Some(Event::Faces { .. }));
        let first_new_run = self.runs.len();
        if cut_run {
            events.next();
            if let (Some(before), Some(after)) = (self.runs.last_mut(), runs.next()) {
                before.extend(after);
            }
        }
        self.events.extend(events.map(|event| match event {
            Event::Faces { run } => Event::Faces {
                run: first_new_run + run - usize::from(cut_run),
            },
            other => other,
        }));
        self.runs.extend(runs);
        self.material_libraries.extend(piece.material_libraries);
        self.warnings.extend(piece.warnings);
        self.saw_a_statement |= piece.saw_a_statement;
    }

    /// Names the runs and merges those of one name and material into parts.
    fn finish(mut self, path: &Path, options: ReadOptions) -> ObjFile {
        if let Normals::Smooth(crease) = options.normals {
            let mut meshes: Vec<(&mut MeshData, &[smooth::FlatCorner])> = self
                .runs
                .iter_mut()
                .flatten()
                .map(|segment| (&mut segment.mesh, segment.flat_corners.as_slice()))
                .collect();
            smooth::smooth(&mut meshes, crease);
        }
        let stem = path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "unnamed".into());
        let reading = naming::reading(options.groups, &self.events);
        let labels = naming::label_runs(&self.events, self.runs.len(), reading);
        let mut parts: Vec<ObjPart> = Vec::new();
        let mut segments_of_part: Vec<Vec<MeshData>> = Vec::new();
        let mut part_of_key: HashMap<(String, Option<String>, Option<String>), usize> =
            HashMap::new();
        for (label, run) in labels.into_iter().zip(self.runs) {
            let name = label.group.unwrap_or_else(|| stem.clone());
            let key = (
                name.clone(),
                label.usemtl.as_ref().map(|m| m.0.clone()),
                label.preset.as_ref().map(|p| p.name.clone()),
            );
            let index = *part_of_key.entry(key).or_insert_with(|| {
                parts.push(ObjPart {
                    name,
                    usemtl: label.usemtl,
                    preset: label.preset,
                    face_count: 0,
                    mesh: Arc::default(),
                });
                segments_of_part.push(Vec::new());
                parts.len() - 1
            });
            parts[index].face_count += run.iter().map(|s| s.face_count).sum::<usize>();
            segments_of_part[index].extend(run.into_iter().map(|s| s.mesh));
        }
        let smoothed = matches!(options.normals, Normals::Smooth(_));
        for (part, mut mesh) in parts.iter_mut().zip(pieces::concatenated(segments_of_part)) {
            if smoothed {
                mesh.weld();
            }
            part.mesh = Arc::new(mesh);
        }
        parts.retain(|part| !part.mesh.draws_nothing());
        ObjFile {
            parts,
            material_libraries: self.material_libraries,
            warnings: self.warnings,
            reading,
        }
    }
}

/// The second pass's reader of one piece.
struct Reader<'a> {
    path: &'a Path,
    /// The whole file's; `defined` says how many of each a line may use.
    attributes: &'a AttributeLookup<'a>,
    defined: Counts,
    normals: Normals,
    unlit: bool,
    /// The `s` group of the faces being read: 1 until a file says otherwise, 0 for `s off`.
    smoothing_group: u32,
    /// Some piece before this one has faces.
    faces_before: bool,
    runs: Vec<Run>,
    /// The corners of the face being read, kept to spare an allocation per face.
    corners: Vec<Corner>,
    read: ReadSoFar,
}

impl<'a> Reader<'a> {
    fn new(
        path: &'a Path,
        options: ReadOptions,
        attributes: &'a AttributeLookup<'a>,
        start: PieceStart,
    ) -> Self {
        Self {
            path,
            attributes,
            defined: start.defined,
            normals: options.normals,
            unlit: options.unlit,
            smoothing_group: start.smoothing_group,
            faces_before: start.faces_before,
            runs: Vec::new(),
            corners: Vec::new(),
            read: ReadSoFar::default(),
        }
    }

    fn statement(&mut self, statement: Statement<'_>, line: usize) -> Result<(), LineError> {
        if !matches!(statement, Statement::Other(keyword) if !lexer::is_read_past(keyword)) {
            self.read.saw_a_statement = true;
        }
        if let Statement::Group(name)
        | Statement::Object(name)
        | Statement::UseMtl(name)
        | Statement::Preset(name) = &statement
            && let Some(not_utf8) = &name.not_utf8
        {
            self.read.warnings.push(InputError {
                column: not_utf8.byte,
                ..InputError::at_line(self.path, line, not_utf8.message.clone())
            });
        }
        let events = &mut self.read.events;
        match statement {
            Statement::Position(..) | Statement::TexCoord(_) | Statement::Normal(_) => {}
            Statement::Face(rest) => self.face(rest, line)?,
            Statement::Line(rest) => self.line_or_points(Element::Line, rest, line)?,
            Statement::Points(rest) => self.line_or_points(Element::Points, rest, line)?,
            Statement::Group(name) => events.push(Event::Group {
                name: name.text.into_owned(),
                line,
            }),
            Statement::Object(name) => events.push(Event::Object {
                name: name.text.into_owned(),
            }),
            // Blender and tobj read the faces after it as having no material.
            Statement::UseMtl(name) if name.text.is_empty() => {
                self.read.warnings.push(InputError::at_line(
                    self.path,
                    line,
                    "usemtl names no material; the faces after it get the default material",
                ));
                events.push(Event::UseMtl {
                    name: String::new(),
                    line,
                });
            }
            Statement::UseMtl(name) => events.push(Event::UseMtl {
                name: name.text.into_owned(),
                line,
            }),
            Statement::MtlLib(files) => {
                let folder = self.path.parent().unwrap_or(Path::new(""));
                self.read.material_libraries.push(MaterialLibrary {
                    line,
                    files: files.iter().map(|f| folder.join(f)).collect(),
                });
            }
            Statement::Preset(name) => {
                if self.runs.is_empty() && !self.faces_before {
                    return Err(
                        "material line before any face: it names the preset of the faces read before it"
                            .into(),
                    );
                }
                events.push(Event::Preset(PresetLine {
                    name: name.text.into_owned(),
                    line,
                }));
            }
            Statement::Smoothing(Some(group)) => self.smoothing_group = group,
            Statement::Smoothing(None) => self.read.warnings.push(InputError::at_line(
                self.path,
                line,
                "s takes a smoothing group number or off; the faces after it keep the group before",
            )),
            Statement::Other(_) => {}
        }
        Ok(())
    }

    /// The corners of an element's `rest`, resolved: an index into attributes the file has
    /// none of (before this line) leaves that attribute out, with a warning, as trimesh leaves
    /// it out; indices past those it has are errors.
    fn corners(
        &mut self,
        element: Element,
        rest: &[u8],
        line: usize,
    ) -> Result<Vec<Corner>, LineError> {
        let mut corners = std::mem::take(&mut self.corners);
        corners.clear();
        let mut lacking: Vec<&str> = Vec::new();
        for corner in lexer::corners(rest, element) {
            let mut corner = corner?;
            let mut lacks = |what| {
                if !lacking.contains(&what) {
                    lacking.push(what);
                }
            };
            if corner.uv.is_some() && self.defined.uvs == 0 {
                corner.uv = None;
                lacks("texture coordinates");
            }
            if corner.normal.is_some() && self.defined.normals == 0 {
                corner.normal = None;
                lacks("normals");
            }
            corners.push(self.resolve(corner, element)?);
        }
        if !lacking.is_empty() {
            self.read.warnings.push(InputError::at_line(
                self.path,
                line,
                format!(
                    "the {} names {}, which the file has none of before it; read without them",
                    element.noun(),
                    lacking.join(" and ")
                ),
            ));
        }
        Ok(corners)
    }

    /// Whether an element with `count` corners has enough of them; warns that it is dropped
    /// where it has not, as tobj and Blender drop a face of two among good ones.
    fn enough_corners(&mut self, element: Element, count: usize, line: usize) -> bool {
        let needed = element.fewest_corners();
        if count < needed {
            self.read.warnings.push(InputError::at_line(
                self.path,
                line,
                format!(
                    "a {} needs at least {needed} {}, this one has {count}; dropped",
                    element.noun(),
                    if needed == 1 { "vertex" } else { "vertices" },
                ),
            ));
        }
        count >= needed
    }

    /// The run the element being read joins: the one before it, unless a naming line came
    /// between, which starts one.
    fn current_run(&mut self) -> &mut Run {
        if !matches!(self.read.events.last(), Some(Event::Faces { .. })) {
            self.read.events.push(Event::Faces {
                run: self.runs.len(),
            });
            self.runs.push(Run::default());
        }
        self.runs.last_mut().expect("a run was just ensured")
    }

    /// An `l` or `p` element: its corners join the current run's mesh as segments or points.
    fn line_or_points(
        &mut self,
        element: Element,
        rest: &[u8],
        line: usize,
    ) -> Result<(), LineError> {
        let corners = self.corners(element, rest, line)?;
        if self.enough_corners(element, corners.len(), line) {
            let builder = &mut self.current_run().builder;
            match element {
                Element::Line => builder.add_polyline(&corners),
                _ => builder.add_points(&corners),
            }
        }
        self.corners = corners;
        Ok(())
    }

    fn face(&mut self, rest: &[u8], line: usize) -> Result<(), LineError> {
        let corners = self.corners(Element::Face, rest, line)?;
        if !self.enough_corners(Element::Face, corners.len(), line) {
            self.corners = corners;
            return Ok(());
        }
        let rule = NormalRule {
            use_file: self.normals != Normals::Flat,
            smoothing_group: matches!(self.normals, Normals::Smooth(_))
                .then_some(self.smoothing_group),
            unlit: self.unlit,
        };
        let run = self.current_run();
        let outcome = run.builder.add_face(&corners, rule);
        if !matches!(outcome, FaceOutcome::NoArea) {
            run.face_count += 1;
        }
        let warning = match outcome {
            FaceOutcome::Added => None,
            FaceOutcome::NormalRepaired => {
                Some("zero or non-finite normal replaced by the face normal")
            }
            FaceOutcome::NoArea => Some("face has no area; dropped"),
        };
        if let Some(warning) = warning {
            self.read
                .warnings
                .push(InputError::at_line(self.path, line, warning));
        }
        self.corners = corners;
        Ok(())
    }

    fn resolve(&self, corner: RawCorner<'_>, element: Element) -> Result<Corner, String> {
        let defined = &self.defined;
        let resolve = |index: i64, count: usize, what: &str| {
            resolve_index(index, count, what).map_err(|problem| {
                format!(
                    "{} vertex '{}': {problem}",
                    element.noun(),
                    String::from_utf8_lossy(corner.token)
                )
            })
        };
        let attributes = self.attributes;
        let position = resolve(corner.position, defined.positions, "vertex")?;
        let (at, color) = attributes.position(position);
        Ok(Corner {
            position: (position, at),
            color,
            uv: corner
                .uv
                .map(|i| resolve(i, defined.uvs, "texture coordinate"))
                .transpose()?
                .map(|i| (i, attributes.uv(i))),
            normal: corner
                .normal
                .map(|i| resolve(i, defined.normals, "normal"))
                .transpose()?
                .map(|i| (i, attributes.normal(i))),
        })
    }

    fn finish(mut self) -> ReadSoFar {
        self.read.runs = self
            .runs
            .into_iter()
            .map(|run| {
                let (mut mesh, mut flat_corners) = (run.builder.mesh, run.builder.flat_corners);
                // Segments wait for the whole file: none keeps the spare room it grew with.
                mesh.vertices.shrink_to_fit();
                mesh.indices.shrink_to_fit();
                flat_corners.shrink_to_fit();
                vec![Segment {
                    mesh,
                    flat_corners,
                    face_count: run.face_count,
                }]
            })
            .collect();
        self.read
    }
}

/// OBJ indices are 1-based, or negative to count back from the latest element.
fn resolve_index(index: i64, count: usize, what: &str) -> Result<u32, String> {
    let resolved = match index {
        0 => {
            return Err(format!(
                "{what} index 0 is invalid (OBJ indices start at 1)"
            ));
        }
        i if i > 0 => i - 1,
        i => count as i64 + i,
    };
    if resolved < 0 || resolved >= count as i64 {
        return Err(format!(
            "{what} index {index} is out of range ({count} defined so far)"
        ));
    }
    Ok(resolved as u32)
}

#[cfg(test)]
mod tests;

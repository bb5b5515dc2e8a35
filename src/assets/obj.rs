//! Wavefront OBJ → named parts of triangles.
//!
//! The statements are read here rather than through `tobj` because the part rule below depends
//! on *where* each `g` line sits among the faces, the original program's `material PRESET` line
//! is not OBJ, and errors must name their line: `tobj` keeps none of the three. MTL files, which
//! need none of that, go through `tobj` (see [`super::mtl`]).
//!
//! # Parts
//! A part is a run of faces with one name and one material; it becomes one entity. Two
//! conventions for `g NAME` meet in real files, so a `g` line is read as follows:
//! 1. faces read with no group at all (at the start of the file, or after a closing `g`) are
//!    **closed** by the next `g NAME`: they are named NAME (the seed's convention: "`g` names the
//!    faces read before it");
//! 2. faces that follow a `usemtl` switch inside a group that already had faces are closed by a
//!    `g NAME` directly after them when their material is called NAME too (McGuire's Cornell box:
//!    `usemtl shortBox`, the box's faces, then `g shortBox`);
//! 3. any other `g NAME`, and every `o NAME`, **opens** a group for the faces that follow (the
//!    standard reading).
//!
//! After a closing `g`, the faces that follow have no group until the next `g`. Faces that never
//! get a name take the file's stem. A `material PRESET` line gives its preset to the faces read
//! just before it. Runs with the same name, material and preset are merged into one part.
//!
//! # Geometry
//! Polygons become triangle fans (first vertex with each following pair). A face without normals
//! in the file gets its polygon normal by Newell's method, which follows the winding and stays
//! right for concave and slightly non-planar polygons; zero, NaN and infinite normals in the file
//! are replaced by it too. Faces with no area (the Newell normal vanishes) are dropped with a
//! warning: they cover no pixel and have no direction to light.

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use glam::{DVec3, Vec3};

use super::mesh::{MeshData, Vertex};
use crate::error::InputError;

/// What one OBJ file holds.
#[derive(Clone, Debug, Default)]
pub struct ObjFile {
    pub parts: Vec<ObjPart>,
    /// Each `mtllib` line: the files it lists, resolved against the OBJ's folder.
    pub material_libraries: Vec<MaterialLibrary>,
    /// Things worth telling the user that do not stop the load.
    pub warnings: Vec<InputError>,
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
    /// Polygons as written in the file (before the fan split), not counting dropped ones.
    pub face_count: usize,
    /// Shared, so a reload that finds the file unchanged hands the renderer the same mesh.
    pub mesh: Arc<MeshData>,
}

/// Parses OBJ text; `path` names the file in errors, gives unnamed faces its stem and is the
/// folder `mtllib` paths are resolved against.
pub fn parse_obj(text: &str, path: &Path) -> Result<ObjFile, InputError> {
    let mut reader = Reader::new(path);
    for (index, raw_line) in text.lines().enumerate() {
        let line = index + 1;
        let content = raw_line.split('#').next().unwrap_or("").trim();
        let Some((keyword, rest)) = split_keyword(content) else {
            continue;
        };
        reader
            .statement(keyword, rest, line)
            .map_err(|message| InputError::at_line(path, line, message))?;
    }
    Ok(reader.finish())
}

fn split_keyword(content: &str) -> Option<(&str, &str)> {
    if content.is_empty() {
        return None;
    }
    Some(match content.split_once(char::is_whitespace) {
        Some((keyword, rest)) => (keyword, rest.trim()),
        None => (content, ""),
    })
}

/// One corner of a face: indices into the file's attribute lists, already resolved to 0-based.
#[derive(Clone, Copy, Debug)]
struct Corner {
    position: u32,
    uv: Option<u32>,
    normal: Option<u32>,
}

/// Consecutive faces that share group and material.
#[derive(Debug)]
struct Run {
    group: Option<String>,
    usemtl: Option<(String, usize)>,
    preset: Option<PresetLine>,
    /// True when a following `g` may name these faces (rules 1 and 2 of the module doc).
    awaiting_name: bool,
    /// Whether the run started with a `usemtl` switch inside a group (rule 2).
    after_material_switch: bool,
    corners: Vec<Corner>,
    /// Start of each face in `corners`, plus the line it was read on.
    faces: Vec<(usize, usize)>,
    open: bool,
}

/// The vertex attributes read so far, which faces index into.
#[derive(Default)]
struct Attributes {
    positions: Vec<Vec3>,
    uvs: Vec<[f32; 2]>,
    normals: Vec<Vec3>,
}

struct Reader<'a> {
    path: &'a Path,
    attributes: Attributes,
    group: Option<String>,
    group_has_faces: bool,
    usemtl: Option<(String, usize)>,
    runs: Vec<Run>,
    material_libraries: Vec<MaterialLibrary>,
    warnings: Vec<InputError>,
}

impl<'a> Reader<'a> {
    fn new(path: &'a Path) -> Self {
        Self {
            path,
            attributes: Attributes::default(),
            group: None,
            group_has_faces: false,
            usemtl: None,
            runs: Vec::new(),
            material_libraries: Vec::new(),
            warnings: Vec::new(),
        }
    }

    fn statement(&mut self, keyword: &str, rest: &str, line: usize) -> Result<(), String> {
        match keyword {
            "v" => {
                let [x, y, z] = parse_floats::<3>(rest, "vertex")?;
                self.attributes.positions.push(Vec3::new(x, y, z));
            }
            "vt" => {
                let [u, v] = parse_floats::<2>(rest, "texture coordinate").or_else(|_| {
                    parse_floats::<1>(rest, "texture coordinate").map(|[u]| [u, 0.0])
                })?;
                self.attributes.uvs.push([u, v]);
            }
            "vn" => {
                // Bad normals are repaired when a face uses them, so NaN is allowed to parse.
                let [x, y, z] = parse_numbers::<3>(rest, "normal")?;
                self.attributes.normals.push(Vec3::new(x, y, z));
            }
            "f" => self.face(rest, line)?,
            "g" => self.group_line(group_name(rest)),
            "o" => self.open_group(group_name(rest)),
            "usemtl" => {
                if rest.is_empty() {
                    return Err("usemtl needs a material name".into());
                }
                self.usemtl = Some((rest.to_string(), line));
            }
            "mtllib" => {
                let folder = self.path.parent().unwrap_or(Path::new(""));
                let files: Vec<PathBuf> = split_escaped(rest).map(|f| folder.join(f)).collect();
                if files.is_empty() {
                    return Err("mtllib needs a file name".into());
                }
                self.material_libraries
                    .push(MaterialLibrary { line, files });
            }
            "material" => {
                if rest.is_empty() {
                    return Err("material needs a preset name".into());
                }
                let run = self
                    .runs
                    .last_mut()
                    .ok_or("material line before any face: it names the preset of the faces read before it")?;
                run.preset = Some(PresetLine {
                    name: rest.to_string(),
                    line,
                });
            }
            // Smoothing groups, lines, points, free-form geometry and vendor extensions do not
            // affect the triangles drawn.
            _ => {}
        }
        Ok(())
    }

    fn face(&mut self, rest: &str, line: usize) -> Result<(), String> {
        let corners: Vec<Corner> = rest
            .split_whitespace()
            .map(|token| self.corner(token))
            .collect::<Result<_, _>>()?;
        if corners.len() < 3 {
            return Err(format!(
                "a face needs at least 3 vertices, this one has {}",
                corners.len()
            ));
        }
        let continues_run = self.runs.last().is_some_and(|run| {
            run.open
                && run.group == self.group
                && run.usemtl.as_ref().map(|m| &m.0) == self.usemtl.as_ref().map(|m| &m.0)
        });
        if !continues_run {
            let after_material_switch = self.group.is_some() && self.group_has_faces;
            self.runs.push(Run {
                group: self.group.clone(),
                usemtl: self.usemtl.clone(),
                preset: None,
                awaiting_name: self.group.is_none() || after_material_switch,
                after_material_switch,
                corners: Vec::new(),
                faces: Vec::new(),
                open: true,
            });
        }
        self.group_has_faces = true;
        let run = self.runs.last_mut().expect("a run was just ensured");
        run.faces.push((run.corners.len(), line));
        run.corners.extend(corners);
        Ok(())
    }

    fn corner(&self, token: &str) -> Result<Corner, String> {
        let mut fields = token.split('/');
        let position = fields.next().unwrap_or("");
        let uv = fields.next().filter(|s| !s.is_empty());
        let normal = fields.next().filter(|s| !s.is_empty());
        if fields.next().is_some() {
            return Err(format!("face vertex '{token}' has more than 3 indices"));
        }
        Ok(Corner {
            position: resolve_index(position, self.attributes.positions.len(), "vertex", token)?,
            uv: uv
                .map(|s| resolve_index(s, self.attributes.uvs.len(), "texture coordinate", token))
                .transpose()?,
            normal: normal
                .map(|s| resolve_index(s, self.attributes.normals.len(), "normal", token))
                .transpose()?,
        })
    }

    fn group_line(&mut self, name: String) {
        let closes = self.runs.last().is_some_and(|run| {
            run.open
                && run.awaiting_name
                && (!run.after_material_switch
                    || run.usemtl.as_ref().is_some_and(|(mtl, _)| *mtl == name))
        });
        if closes {
            let run = self.runs.last_mut().expect("checked above");
            run.group = Some(name);
            run.open = false;
            self.group = None;
            self.group_has_faces = false;
        } else {
            self.open_group(name);
        }
    }

    fn open_group(&mut self, name: String) {
        if let Some(run) = self.runs.last_mut() {
            run.open = false;
        }
        self.group = Some(name);
        self.group_has_faces = false;
    }

    fn finish(mut self) -> ObjFile {
        let stem = self
            .path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "unnamed".into());
        let mut parts: Vec<ObjPart> = Vec::new();
        let mut part_of_key: HashMap<(String, Option<String>, Option<String>), usize> =
            HashMap::new();
        let mut builders: Vec<MeshBuilder> = Vec::new();
        for run in std::mem::take(&mut self.runs) {
            let name = run.group.clone().unwrap_or_else(|| stem.clone());
            let key = (
                name.clone(),
                run.usemtl.as_ref().map(|m| m.0.clone()),
                run.preset.as_ref().map(|p| p.name.clone()),
            );
            let index = *part_of_key.entry(key).or_insert_with(|| {
                parts.push(ObjPart {
                    name,
                    usemtl: run.usemtl.clone(),
                    preset: run.preset.clone(),
                    face_count: 0,
                    mesh: Arc::default(),
                });
                builders.push(MeshBuilder::default());
                parts.len() - 1
            });
            for (face_index, &(start, line)) in run.faces.iter().enumerate() {
                let end = run
                    .faces
                    .get(face_index + 1)
                    .map_or(run.corners.len(), |next| next.0);
                match builders[index].add_face(&self.attributes, &run.corners[start..end]) {
                    FaceOutcome::Added => {}
                    FaceOutcome::NormalRepaired => self.warnings.push(InputError::at_line(
                        self.path,
                        line,
                        "zero or non-finite normal replaced by the face normal",
                    )),
                    FaceOutcome::NoArea => {
                        self.warnings.push(InputError::at_line(
                            self.path,
                            line,
                            "face has no area; dropped",
                        ));
                        continue;
                    }
                }
                parts[index].face_count += 1;
            }
        }
        for (part, builder) in parts.iter_mut().zip(builders) {
            part.mesh = Arc::new(builder.mesh);
        }
        parts.retain(|part| part.face_count > 0);
        ObjFile {
            parts,
            material_libraries: self.material_libraries,
            warnings: self.warnings,
        }
    }
}

/// Fan-splits faces into one part's mesh, sharing vertices that agree in every attribute.
#[derive(Default)]
struct MeshBuilder {
    mesh: MeshData,
    /// (position, uv, normal source) → vertex index. The normal source is a file normal's index,
    /// or the face number with bit 32 set where the face normal is used.
    vertex_of: HashMap<(u32, u32, u64), u32>,
    faces_seen: u64,
}

const NO_UV: u32 = u32::MAX;
const FACE_NORMAL_TAG: u64 = 1 << 32;

enum FaceOutcome {
    Added,
    NormalRepaired,
    NoArea,
}

impl MeshBuilder {
    fn add_face(&mut self, attributes: &Attributes, corners: &[Corner]) -> FaceOutcome {
        self.faces_seen += 1;
        let positions: Vec<Vec3> = corners
            .iter()
            .map(|c| attributes.positions[c.position as usize])
            .collect();
        let Some(face_normal) = newell_normal(&positions) else {
            return FaceOutcome::NoArea;
        };
        let mut repaired_normal = false;
        let indices: Vec<u32> = corners
            .iter()
            .map(|corner| {
                let file_normal = corner
                    .normal
                    .map(|n| attributes.normals[n as usize])
                    .filter(|n| n.is_finite() && n.length_squared() > 0.0);
                if corner.normal.is_some() && file_normal.is_none() {
                    repaired_normal = true;
                }
                let (normal, normal_key) = match file_normal {
                    Some(n) => (n.normalize(), u64::from(corner.normal.unwrap_or_default())),
                    None => (face_normal, FACE_NORMAL_TAG | self.faces_seen),
                };
                let uv_index = corner.uv.unwrap_or(NO_UV);
                let key = (corner.position, uv_index, normal_key);
                *self.vertex_of.entry(key).or_insert_with(|| {
                    let uv = corner.uv.map_or([0.0, 0.0], |i| {
                        let [u, v] = attributes.uvs[i as usize];
                        [u, 1.0 - v]
                    });
                    self.mesh.has_uvs |= corner.uv.is_some();
                    self.mesh.vertices.push(Vertex {
                        position: attributes.positions[corner.position as usize].to_array(),
                        normal: normal.to_array(),
                        uv,
                    });
                    (self.mesh.vertices.len() - 1) as u32
                })
            })
            .collect();
        for i in 1..indices.len() - 1 {
            self.mesh
                .indices
                .extend([indices[0], indices[i], indices[i + 1]]);
        }
        if repaired_normal {
            FaceOutcome::NormalRepaired
        } else {
            FaceOutcome::Added
        }
    }
}

/// The polygon's unit normal by Newell's method, in f64 about the first vertex so huge
/// coordinates do not cancel; `None` when the polygon has no area.
pub fn newell_normal(polygon: &[Vec3]) -> Option<Vec3> {
    let origin = polygon.first()?.as_dvec3();
    let mut sum = DVec3::ZERO;
    for (i, current) in polygon.iter().enumerate() {
        let a = current.as_dvec3() - origin;
        let b = polygon[(i + 1) % polygon.len()].as_dvec3() - origin;
        sum += DVec3::new(
            (a.y - b.y) * (a.z + b.z),
            (a.z - b.z) * (a.x + b.x),
            (a.x - b.x) * (a.y + b.y),
        );
    }
    let length = sum.length();
    (length.is_finite() && length > 0.0).then(|| (sum / length).as_vec3())
}

fn group_name(rest: &str) -> String {
    if rest.is_empty() {
        "default".into()
    } else {
        rest.split_whitespace().collect::<Vec<_>>().join(" ")
    }
}

/// File names in an `mtllib` line, where `\ ` escapes a space inside a name.
fn split_escaped(rest: &str) -> impl Iterator<Item = String> + '_ {
    let mut names = Vec::new();
    let mut current = String::new();
    let mut chars = rest.chars().peekable();
    while let Some(c) = chars.next() {
        match c {
            '\\' if chars.peek() == Some(&' ') => {
                current.push(' ');
                chars.next();
            }
            c if c.is_whitespace() => {
                if !current.is_empty() {
                    names.push(std::mem::take(&mut current));
                }
            }
            c => current.push(c),
        }
    }
    if !current.is_empty() {
        names.push(current);
    }
    names.into_iter()
}

/// Parses the first N numbers of a statement, which may carry more (`v x y z w`, vertex colours).
fn parse_numbers<const N: usize>(rest: &str, what: &str) -> Result<[f32; N], String> {
    let mut values = [0.0; N];
    let mut tokens = rest.split_whitespace();
    for (i, value) in values.iter_mut().enumerate() {
        let token = tokens
            .next()
            .ok_or_else(|| format!("{what} needs {N} numbers, found {i}"))?;
        *value = token
            .parse()
            .map_err(|_| format!("{what} component '{token}' is not a number"))?;
    }
    Ok(values)
}

/// Like [`parse_numbers`], and refuses NaN and infinity.
fn parse_floats<const N: usize>(rest: &str, what: &str) -> Result<[f32; N], String> {
    let values = parse_numbers::<N>(rest, what)?;
    match values.iter().find(|v| !v.is_finite()) {
        Some(bad) => Err(format!("{what} component {bad} is not finite")),
        None => Ok(values),
    }
}

/// OBJ indices are 1-based, or negative to count back from the latest element.
fn resolve_index(text: &str, count: usize, what: &str, token: &str) -> Result<u32, String> {
    let index: i64 = text
        .parse()
        .map_err(|_| format!("face vertex '{token}': {what} index '{text}' is not an integer"))?;
    let resolved = match index {
        0 => {
            return Err(format!(
                "face vertex '{token}': {what} index 0 is invalid (OBJ indices start at 1)"
            ));
        }
        i if i > 0 => i - 1,
        i => count as i64 + i,
    };
    if resolved < 0 || resolved >= count as i64 {
        return Err(format!(
            "face vertex '{token}': {what} index {index} is out of range ({count} defined so far)"
        ));
    }
    Ok(resolved as u32)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> ObjFile {
        parse_obj(text, Path::new("test.obj")).expect("parses")
    }

    fn names(obj: &ObjFile) -> Vec<&str> {
        obj.parts.iter().map(|p| p.name.as_str()).collect()
    }

    const QUAD: &str = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n";

    #[test]
    fn trailing_group_names_the_faces_before_it() {
        let obj = parse(&format!("{QUAD}f 1 2 3\ng first\nf 1 3 4\ng second\n"));
        assert_eq!(names(&obj), ["first", "second"]);
    }

    #[test]
    fn leading_group_names_the_faces_after_it() {
        let obj = parse(&format!("{QUAD}g first\nf 1 2 3\ng second\nf 1 3 4\n"));
        assert_eq!(names(&obj), ["first", "second"]);
    }

    #[test]
    fn multi_material_group_keeps_its_name_unless_the_next_group_matches_the_material() {
        let standard = parse(&format!(
            "{QUAD}g a\nusemtl m1\nf 1 2 3\nusemtl m2\nf 1 3 4\ng b\nf 1 2 4\n"
        ));
        assert_eq!(names(&standard), ["a", "a", "b"]);
        let mcguire = parse(&format!(
            "{QUAD}g a\nusemtl a\nf 1 2 3\nusemtl box\nf 1 3 4\ng box\nusemtl tall\nf 1 2 4\ng tall\n"
        ));
        assert_eq!(names(&mcguire), ["a", "box", "tall"]);
    }

    #[test]
    fn unnamed_faces_take_the_file_stem_and_material_lines_attach_presets() {
        let obj = parse(&format!("{QUAD}f 1 2 3 4\nmaterial red plastic\n"));
        assert_eq!(names(&obj), ["test"]);
        assert_eq!(
            obj.parts[0].preset,
            Some(PresetLine {
                name: "red plastic".into(),
                line: 6
            })
        );
    }

    #[test]
    fn polygons_split_as_fans_with_newell_normals() {
        let obj = parse("v 0 0 0\nv 2 0 0\nv 2 1 0\nv 1 2 0\nv 0 1 0\nf 1 2 3 4 5\n");
        let mesh = &obj.parts[0].mesh;
        assert_eq!(mesh.indices, [0, 1, 2, 0, 2, 3, 0, 3, 4]);
        for v in &mesh.vertices {
            assert_eq!(v.normal, [0.0, 0.0, 1.0]);
        }
        // Clockwise winding gives the opposite normal.
        let flipped = parse("v 0 0 0\nv 0 1 0\nv 1 0 0\nf 1 2 3\n");
        assert_eq!(flipped.parts[0].mesh.vertices[0].normal, [0.0, 0.0, -1.0]);
    }

    #[test]
    fn newell_normal_handles_concave_and_huge_polygons() {
        let concave = [
            Vec3::new(0.0, 0.0, 0.0),
            Vec3::new(2.0, 0.0, 0.0),
            Vec3::new(1.0, 0.5, 0.0),
            Vec3::new(2.0, 2.0, 0.0),
            Vec3::new(0.0, 2.0, 0.0),
        ];
        assert_eq!(newell_normal(&concave), Some(Vec3::Z));
        let huge = [
            Vec3::new(1e7, 1e7, 0.0),
            Vec3::new(1e7 + 1.0, 1e7, 0.0),
            Vec3::new(1e7, 1e7 + 1.0, 0.0),
        ];
        assert_eq!(newell_normal(&huge), Some(Vec3::Z));
        let collinear = [Vec3::ZERO, Vec3::X, Vec3::X * 2.0];
        assert_eq!(newell_normal(&collinear), None);
    }

    #[test]
    fn negative_indices_count_back_and_file_normals_are_used() {
        let obj = parse(&format!(
            "{QUAD}vn 0 0 2\nvt 0 0\nvt 1 0\nvt 1 1\nf -4/-3/-1 -3/-2/-1 -2/-1/-1\n"
        ));
        let mesh = &obj.parts[0].mesh;
        assert!(mesh.has_uvs);
        assert_eq!(mesh.vertices[0].normal, [0.0, 0.0, 1.0]);
        assert_eq!(mesh.vertices[2].position, [1.0, 1.0, 0.0]);
        assert_eq!(mesh.vertices[2].uv, [1.0, 0.0], "v is flipped for the GPU");
    }

    #[test]
    fn bad_normals_and_degenerate_faces_are_repaired_or_dropped() {
        let obj = parse(&format!(
            "{QUAD}vn nan 0 0\nvn 0 0 0\nf 1//1 2//2 3//1\nf 1 2 2\n"
        ));
        assert_eq!(obj.parts[0].face_count, 1);
        for v in &obj.parts[0].mesh.vertices {
            assert_eq!(v.normal, [0.0, 0.0, 1.0]);
        }
        let warnings: Vec<String> = obj.warnings.iter().map(|w| w.to_string()).collect();
        assert_eq!(
            warnings,
            [
                "test.obj:7: zero or non-finite normal replaced by the face normal",
                "test.obj:8: face has no area; dropped"
            ]
        );
    }

    #[test]
    fn errors_name_the_line_and_the_problem() {
        let cases = [
            (
                "v 0 0 0\nf 1 2 3\n",
                2,
                "vertex index 2 is out of range (1 defined so far)",
            ),
            ("v 0 0\n", 1, "vertex needs 3 numbers, found 2"),
            ("v 0 0 x\n", 1, "vertex component 'x' is not a number"),
            ("v 0 0 inf\n", 1, "vertex component inf is not finite"),
            ("v 0 0 0\n\nf 0 1 1\n", 3, "index 0 is invalid"),
            (
                "v 0 0 0\nf 1 1\n",
                2,
                "a face needs at least 3 vertices, this one has 2",
            ),
            ("material gold\n", 1, "material line before any face"),
        ];
        for (text, line, message) in cases {
            let err = parse_obj(text, Path::new("bad.obj")).unwrap_err();
            assert_eq!(err.line, Some(line), "{text:?}");
            assert!(err.message.contains(message), "{text:?}: {}", err.message);
            assert!(err.to_string().starts_with(&format!("bad.obj:{line}: ")));
        }
    }

    #[test]
    fn mtllib_names_may_hold_escaped_spaces() {
        let obj = parse("mtllib a.mtl my\\ file.mtl\n");
        assert_eq!(
            obj.material_libraries[0].files,
            [PathBuf::from("a.mtl"), PathBuf::from("my file.mtl")]
        );
    }
}

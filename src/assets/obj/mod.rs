//! Wavefront OBJ → named parts of triangles, in three steps: `lexer` reads each line into a
//! statement, `naming` decides which part every face belongs to, and `builder` turns each
//! part's faces into a mesh.
//!
//! The statements are read here rather than through `tobj` because the part rule depends on
//! *where* each `g` line sits among the faces, the original program's `material PRESET` line is
//! not OBJ, and errors must name their line: `tobj` keeps none of the three. MTL files, which
//! need none of that, go through `tobj` (see [`super::mtl`]).
//!
//! # Parts
//! A part is a run of faces with one name and one material; it becomes one entity. The naming
//! rules are in `naming`. Faces that never get a name take the file's stem. Runs with the same
//! name, material and preset are merged into one part.
//!
//! # Geometry
//! Polygons become triangle fans (first vertex with each following pair). A face without normals
//! in the file gets its polygon normal by Newell's method, which follows the winding and stays
//! right for concave and slightly non-planar polygons; zero, NaN and infinite normals in the file
//! are replaced by it too. Faces with no area (the Newell normal vanishes) are dropped with a
//! warning: they cover no pixel and have no direction to light.

mod builder;
mod lexer;
mod naming;

use std::collections::HashMap;
use std::ops::Range;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use glam::Vec3;

use crate::core::error::InputError;
use crate::core::mesh::MeshData;
use builder::{FaceOutcome, MeshBuilder};
use lexer::{RawCorner, Statement};
use naming::GroupNaming;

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
    for (line, content) in lexer::lines(text) {
        lexer::statement(content)
            .and_then(|statement| match statement {
                Some(statement) => reader.statement(statement, line),
                None => Ok(()),
            })
            .map_err(|message| InputError::at_line(path, line, message))?;
    }
    Ok(reader.finish())
}

/// One corner of a face: indices into the file's attribute lists, already resolved to 0-based.
#[derive(Clone, Copy, Debug)]
struct Corner {
    position: u32,
    uv: Option<u32>,
    normal: Option<u32>,
}

/// The vertex attributes read so far, which faces index into.
#[derive(Default)]
struct Attributes {
    positions: Vec<Vec3>,
    uvs: Vec<[f32; 2]>,
    normals: Vec<Vec3>,
}

/// A face as read: the run it belongs to, its corners in [`Reader::corners`], its line.
struct FaceRecord {
    run: usize,
    corners: Range<usize>,
    line: usize,
}

struct Reader<'a> {
    path: &'a Path,
    attributes: Attributes,
    naming: GroupNaming,
    faces: Vec<FaceRecord>,
    corners: Vec<Corner>,
    material_libraries: Vec<MaterialLibrary>,
}

impl<'a> Reader<'a> {
    fn new(path: &'a Path) -> Self {
        Self {
            path,
            attributes: Attributes::default(),
            naming: GroupNaming::default(),
            faces: Vec::new(),
            corners: Vec::new(),
            material_libraries: Vec::new(),
        }
    }

    fn statement(&mut self, statement: Statement<'_>, line: usize) -> Result<(), String> {
        match statement {
            Statement::Position(p) => self.attributes.positions.push(p),
            Statement::TexCoord(uv) => self.attributes.uvs.push(uv),
            Statement::Normal(n) => self.attributes.normals.push(n),
            Statement::Face(corners) => self.face(&corners, line)?,
            Statement::Group(name) => self.naming.group(name),
            Statement::Object(name) => self.naming.object(name),
            Statement::UseMtl(name) => self.naming.use_material(name, line),
            Statement::MtlLib(files) => {
                let folder = self.path.parent().unwrap_or(Path::new(""));
                self.material_libraries.push(MaterialLibrary {
                    line,
                    files: files.iter().map(|f| folder.join(f)).collect(),
                });
            }
            Statement::Preset(name) => self.naming.preset(PresetLine {
                name: name.to_string(),
                line,
            })?,
        }
        Ok(())
    }

    fn face(&mut self, corners: &[RawCorner<'_>], line: usize) -> Result<(), String> {
        if corners.len() < 3 {
            return Err(format!(
                "a face needs at least 3 vertices, this one has {}",
                corners.len()
            ));
        }
        let start = self.corners.len();
        for corner in corners {
            let resolved = self.resolve(corner)?;
            self.corners.push(resolved);
        }
        self.faces.push(FaceRecord {
            run: self.naming.face(),
            corners: start..self.corners.len(),
            line,
        });
        Ok(())
    }

    fn resolve(&self, corner: &RawCorner<'_>) -> Result<Corner, String> {
        let counts = &self.attributes;
        let token = corner.token;
        Ok(Corner {
            position: resolve_index(corner.position, counts.positions.len(), "vertex", token)?,
            uv: corner
                .uv
                .map(|s| resolve_index(s, counts.uvs.len(), "texture coordinate", token))
                .transpose()?,
            normal: corner
                .normal
                .map(|s| resolve_index(s, counts.normals.len(), "normal", token))
                .transpose()?,
        })
    }

    fn finish(self) -> ObjFile {
        let stem = self
            .path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "unnamed".into());
        let mut parts: Vec<ObjPart> = Vec::new();
        let mut part_of_key: HashMap<(String, Option<String>, Option<String>), usize> =
            HashMap::new();
        let part_of_run: Vec<usize> = self
            .naming
            .finish()
            .into_iter()
            .map(|label| {
                let name = label.group.unwrap_or_else(|| stem.clone());
                let key = (
                    name.clone(),
                    label.usemtl.as_ref().map(|m| m.0.clone()),
                    label.preset.as_ref().map(|p| p.name.clone()),
                );
                *part_of_key.entry(key).or_insert_with(|| {
                    parts.push(ObjPart {
                        name,
                        usemtl: label.usemtl,
                        preset: label.preset,
                        face_count: 0,
                        mesh: Arc::default(),
                    });
                    parts.len() - 1
                })
            })
            .collect();
        let mut builders: Vec<MeshBuilder> = std::iter::repeat_with(MeshBuilder::default)
            .take(parts.len())
            .collect();
        let mut warnings = Vec::new();
        for face in &self.faces {
            let part = part_of_run[face.run];
            let corners = &self.corners[face.corners.clone()];
            match builders[part].add_face(&self.attributes, corners) {
                FaceOutcome::Added => {}
                FaceOutcome::NormalRepaired => warnings.push(InputError::at_line(
                    self.path,
                    face.line,
                    "zero or non-finite normal replaced by the face normal",
                )),
                FaceOutcome::NoArea => {
                    warnings.push(InputError::at_line(
                        self.path,
                        face.line,
                        "face has no area; dropped",
                    ));
                    continue;
                }
            }
            parts[part].face_count += 1;
        }
        for (part, builder) in parts.iter_mut().zip(builders) {
            part.mesh = Arc::new(builder.mesh);
        }
        parts.retain(|part| part.face_count > 0);
        ObjFile {
            parts,
            material_libraries: self.material_libraries,
            warnings,
        }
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

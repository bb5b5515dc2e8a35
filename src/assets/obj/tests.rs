//! The OBJ reader as a whole: text in, parts and diagnostics out.

use super::*;

fn parse_as(text: &str, groups: Groups) -> ObjFile {
    parse_obj(text.as_bytes(), Path::new("test.obj"), groups).expect("parses")
}

fn parse(text: &str) -> ObjFile {
    parse_as(text, Groups::Auto)
}

/// Reads `bytes` as the stream of the file `path`, as `options` say.
fn read_as(bytes: &[u8], path: &Path, options: ReadOptions) -> Result<ObjFile, InputError> {
    read_obj(bytes, bytes.len() as u64, path, options, None)
}

fn names(obj: &ObjFile) -> Vec<&str> {
    obj.parts.iter().map(|p| p.name.as_str()).collect()
}

/// Part name, material and face count, as tobj's models give them.
fn summary(obj: &ObjFile) -> Vec<(&str, Option<&str>, usize)> {
    obj.parts
        .iter()
        .map(|p| {
            let material = p.usemtl.as_ref().map(|(m, _)| m.as_str());
            (p.name.as_str(), material, p.face_count)
        })
        .collect()
}

const QUAD: &str = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n";

#[test]
fn standard_files_read_as_tobj_reads_them() {
    // Faces before any group, then groups that name the faces after them.
    let obj = parse(&format!(
        "{QUAD}f 1 2 3\ng body\nf 1 3 4\nf 1 2 4\ng head\nf 1 2 3\nf 1 3 4\nf 2 3 4\n"
    ));
    assert_eq!(obj.reading, Reading::Standard);
    assert_eq!(
        summary(&obj),
        [("test", None, 1), ("body", None, 2), ("head", None, 3)]
    );
    // A material switch inside a group, then a group named like the material.
    let house = parse(&format!(
        "{QUAD}g house\nusemtl walls\nf 1 2 3\nusemtl roof\nf 1 3 4\ng roof\nusemtl roof\nf 1 2 4\nf 2 3 4\n"
    ));
    assert_eq!(
        summary(&house),
        [
            ("house", Some("walls"), 1),
            ("house", Some("roof"), 1),
            ("roof", Some("roof"), 2)
        ]
    );
}

#[test]
fn trailing_groups_name_the_faces_before_them_when_asked_or_signed() {
    let text = format!("{QUAD}f 1 2 3\ng first\nf 1 3 4\ng second\n");
    assert_eq!(
        names(&parse_as(&text, Groups::Closing)),
        ["first", "second"]
    );
    // `g second` follows faces and gets none: the closing sign.
    let detected = parse(&text);
    assert_eq!(detected.reading, Reading::ClosingDetected { line: 8 });
    assert_eq!(names(&detected), ["first", "second"]);
    assert_eq!(names(&parse_as(&text, Groups::Standard)), ["test", "first"]);
}

#[test]
fn leading_group_names_the_faces_after_it_in_both_readings() {
    let text = format!("{QUAD}g first\nf 1 2 3\ng second\nf 1 3 4\n");
    for groups in [Groups::Auto, Groups::Standard, Groups::Closing] {
        assert_eq!(names(&parse_as(&text, groups)), ["first", "second"]);
    }
}

#[test]
fn closing_groups_take_their_name_from_a_matching_material() {
    let standard = parse_as(
        &format!("{QUAD}g a\nusemtl m1\nf 1 2 3\nusemtl m2\nf 1 3 4\ng b\nf 1 2 4\n"),
        Groups::Closing,
    );
    assert_eq!(names(&standard), ["a", "a", "b"]);
    let mcguire = parse_as(
        &format!(
            "{QUAD}g a\nusemtl a\nf 1 2 3\nusemtl box\nf 1 3 4\ng box\nusemtl tall\nf 1 2 4\ng tall\n"
        ),
        Groups::Closing,
    );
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
fn vertex_colours_reach_their_vertices_and_files_without_them_hold_none() {
    let plain = parse(&format!("{QUAD}f 1 2 3\n"));
    assert!(plain.parts[0].mesh.colors.is_empty());
    // The first position has no colour: white, beside the others' (0..=255 read as such).
    let obj = "v 0 0 0\nv 1 0 0 1 0 0\nv 1 1 0 0 255 0\nv 0 1 0 0 0 0.5\nf 1 2 3 4\n";
    let mesh = &parse(obj).parts[0].mesh;
    assert_eq!(mesh.colors.len(), mesh.vertices.len());
    let by_position: Vec<([f32; 3], [f32; 3])> = (0..mesh.vertices.len())
        .map(|k| (mesh.vertices[k].position, mesh.colors[k]))
        .collect();
    for (position, color) in [
        ([0.0, 0.0, 0.0], [1.0, 1.0, 1.0]),
        ([1.0, 0.0, 0.0], [1.0, 0.0, 0.0]),
        ([1.0, 1.0, 0.0], [0.0, 1.0, 0.0]),
        ([0.0, 1.0, 0.0], [0.0, 0.0, 0.5]),
    ] {
        assert!(
            by_position.contains(&(position, color)),
            "{position:?}: {by_position:?}"
        );
    }
    // Smoothed and welded, every vertex keeps its position's colour.
    let options = ReadOptions {
        groups: Groups::Auto,
        normals: Normals::Smooth(60.0),
        unlit: false,
    };
    let cube_path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures/assimp/cube_with_vertexcolors.obj");
    let bytes = std::fs::read(&cube_path).unwrap();
    let written: Vec<([f32; 3], [f32; 3])> = String::from_utf8_lossy(&bytes)
        .lines()
        .filter_map(|line| line.strip_prefix("v "))
        .map(|rest| {
            let n: Vec<f32> = rest
                .split_whitespace()
                .map(|x| x.parse().unwrap())
                .collect();
            ([n[0], n[1], n[2]], [n[3], n[4], n[5]])
        })
        .collect();
    for normals in [Normals::default(), options.normals] {
        let file = read_as(&bytes, &cube_path, ReadOptions { normals, ..options }).unwrap();
        let mesh = &file.parts[0].mesh;
        assert_eq!(mesh.colors.len(), mesh.vertices.len());
        for (k, vertex) in mesh.vertices.iter().enumerate() {
            assert!(
                written.contains(&(vertex.position, mesh.colors[k])),
                "{normals:?}: vertex {k} at {:?} has {:?}",
                vertex.position,
                mesh.colors[k]
            );
        }
    }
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
        (
            "v 0 -1e39 0\n",
            1,
            "vertex component -1e39 is beyond the range of a 32-bit float",
        ),
        (
            "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 99999999999999999999\n",
            4,
            "vertex index '99999999999999999999' is too large",
        ),
        ("v 0 0 0\n\nf 0 1 1\n", 3, "index 0 is invalid"),
        ("material gold\n", 1, "material line before any face"),
    ];
    for (text, line, message) in cases {
        let err = parse_obj(text.as_bytes(), Path::new("bad.obj"), Groups::Auto).unwrap_err();
        assert_eq!(err.line, Some(line), "{text:?}");
        assert!(err.message.contains(message), "{text:?}: {}", err.message);
        assert!(err.to_string().starts_with(&format!("bad.obj:{line}: ")));
    }
}

#[test]
fn soft_problems_read_on_with_a_warning_each() {
    let text = b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2\ng caf\xE9\nusemtl\nf 1/1/1 2/2/2 3/3/3\n";
    let standard = ReadOptions {
        groups: Groups::Standard,
        normals: Normals::File,
        unlit: false,
    };
    let file =
        read_as(text, Path::new("soft.obj"), standard).expect("soft problems are not errors");
    let warnings: Vec<String> = file.warnings.iter().map(ToString::to_string).collect();
    assert_eq!(
        warnings,
        [
            "soft.obj:4: a face needs at least 3 vertices, this one has 2; dropped",
            "soft.obj:5:6: the name is not UTF-8 text (byte 0xE9); read as 'caf\u{FFFD}'",
            "soft.obj:6: usemtl names no material; the faces after it get the default material",
            "soft.obj:7: the face names texture coordinates and normals, which the file has none of before it; read without them",
        ]
    );
    assert_eq!(file.parts.len(), 1);
    assert_eq!(file.parts[0].name, "caf\u{FFFD}");
    assert_eq!(file.parts[0].mesh.triangle_count(), 1);
    assert!(!file.parts[0].mesh.has_uvs);
    // What is there but out of range is still an error: the file is broken, not short.
    let broken = b"v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nf 1/1 2/2 3/3\n";
    let error = read_as(broken, Path::new("broken.obj"), standard).unwrap_err();
    assert!(error.to_string().starts_with("broken.obj:5: "), "{error}");
}

/// The positions of `indices`' vertices in `mesh`.
fn positions_of(mesh: &MeshData, indices: &[u32]) -> Vec<[f32; 3]> {
    (indices.iter())
        .map(|&i| mesh.vertices[i as usize].position)
        .collect()
}

#[test]
fn lines_and_points_join_their_parts_mesh_as_segments_and_points() {
    // A triangle, a closed polyline round it by negative indices and with texture coordinates
    // (read past: nothing textures a line), and two points, in one group; then a group of a
    // point alone.
    let obj = parse(
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0.5 0.5\nv 0 0 9 1 0 0\n\
         g shape\nf 1 2 3\nl -4/1 -3/1 -2/1 -4/1\np 1 3\ng marker\np 4\n",
    );
    assert_eq!(names(&obj), ["shape", "marker"]);
    let shape = &obj.parts[0].mesh;
    assert_eq!((shape.triangle_count(), shape.line_count()), (1, 3));
    assert_eq!(
        positions_of(shape, &shape.lines),
        [
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, 0.0, 0.0]
        ]
    );
    assert_eq!(
        positions_of(shape, &shape.points),
        [[0.0, 0.0, 0.0], [0.0, 1.0, 0.0]]
    );
    let marker = &obj.parts[1].mesh;
    assert_eq!(obj.parts[1].face_count, 0);
    assert!(!marker.draws_nothing() && marker.triangle_count() == 0);
    assert_eq!(positions_of(marker, &marker.points), [[0.0, 0.0, 9.0]]);
    assert_eq!(
        marker.colors,
        [[1.0, 0.0, 0.0]],
        "a point keeps its vertex colour"
    );
    assert!(obj.warnings.is_empty(), "{:?}", obj.warnings);
}

#[test]
fn short_lines_are_dropped_with_a_warning_and_bad_indices_are_errors() {
    let obj = parse("v 0 0 0\nv 1 0 0\nl 1\np\nl 1 2\n");
    let warnings: Vec<String> = obj.warnings.iter().map(ToString::to_string).collect();
    assert_eq!(
        warnings,
        [
            "test.obj:3: a line needs at least 2 vertices, this one has 1; dropped",
            "test.obj:4: a point element needs at least 1 vertex, this one has 0; dropped",
        ]
    );
    assert_eq!(obj.parts[0].mesh.line_count(), 1);
    for (text, message) in [
        (
            "v 0 0 0\nl 1 2\n",
            "line vertex '2': vertex index 2 is out of range",
        ),
        (
            "v 0 0 0\np 1 x\n",
            "point element vertex 'x': vertex index 'x' is not an integer",
        ),
    ] {
        let err = parse_obj(text.as_bytes(), Path::new("bad.obj"), Groups::Auto).unwrap_err();
        assert_eq!(err.line, Some(2), "{text:?}");
        assert!(err.message.contains(message), "{text:?}: {}", err.message);
    }
}

#[test]
fn welding_a_smoothed_part_keeps_its_segments_on_their_positions() {
    let smooth = ReadOptions {
        groups: Groups::Auto,
        normals: Normals::Smooth(60.0),
        unlit: false,
    };
    let text = format!("{QUAD}f 1 2 3\nf 1 3 4\nl 1 2 3 4\np 2\n");
    let obj = read_as(text.as_bytes(), Path::new("test.obj"), smooth).unwrap();
    let mesh = &obj.parts[0].mesh;
    let corners: Vec<[f32; 3]> = [1, 2, 3, 4, 2]
        .map(|k| {
            let v = QUAD.lines().nth(k - 1).unwrap();
            let n: Vec<f32> = v[2..].split(' ').map(|x| x.parse().unwrap()).collect();
            [n[0], n[1], n[2]]
        })
        .to_vec();
    let expected_lines: Vec<[f32; 3]> = [0, 1, 1, 2, 2, 3].iter().map(|&k| corners[k]).collect();
    assert_eq!(positions_of(mesh, &mesh.lines), expected_lines);
    assert_eq!(positions_of(mesh, &mesh.points), [corners[4]]);
}

#[test]
fn a_stream_that_fails_part_way_is_an_error_naming_the_file() {
    // Several pieces in flight on the workers when the read fails: the reading stops, and
    // nothing waits for pieces that will never come.
    struct FailsAfter(std::io::Cursor<Vec<u8>>);
    impl Read for FailsAfter {
        fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
            match self.0.read(buf)? {
                0 => Err(std::io::Error::other("the disk went away")),
                n => Ok(n),
            }
        }
    }
    let text = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n".repeat(100_000);
    let size = text.len() as u64;
    let source = FailsAfter(std::io::Cursor::new(text.into_bytes()));
    let options = ReadOptions::default();
    let err = read_obj(source, size, Path::new("gone.obj"), options, None).unwrap_err();
    assert_eq!(
        err.to_string(),
        "gone.obj: cannot read OBJ file: the disk went away"
    );
}

#[test]
fn mtllib_names_may_hold_escaped_spaces() {
    let obj = parse("mtllib a.mtl my\\ file.mtl\n");
    assert_eq!(
        obj.material_libraries[0].files,
        [PathBuf::from("a.mtl"), PathBuf::from("my file.mtl")]
    );
}

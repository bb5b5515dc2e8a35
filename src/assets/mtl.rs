//! MTL material libraries → [`Material`]s, read by the line rules OBJ shares (`assets::lines`).
//!
//! Read here rather than through tobj, which panics on a legal one-value colour (`Kd 0.5`, grey),
//! names no line in its errors, and refuses a whole file for one byte that is not UTF-8.
//! Statements that do not change the Phong surface (dissolve, illumination models, PBR
//! extensions, maps other than `map_Kd`, `map_Ks` and `map_Ke`) are read past.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use glam::Vec3;

use super::lines::{self, LineError, name, split_keyword, tokens};
use crate::core::error::InputError;
use crate::core::material::{MapRole, Maps, Material};

/// The MTL defaults for what a material leaves out (those of the MTL specification, except
/// Ks, which is 0 so a material without `Ks` has no highlight rather than a white one).
const DEFAULT_AMBIENT: Vec3 = Vec3::splat(0.2);
const DEFAULT_DIFFUSE: Vec3 = Vec3::splat(0.8);
const DEFAULT_SHININESS: f32 = 1.0;

/// What one MTL file defines.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MtlFile {
    /// By name; a name defined twice keeps its last definition.
    pub materials: HashMap<String, Material>,
    pub warnings: Vec<InputError>,
}

/// Parses MTL bytes; `path` names the file in errors. Texture file names stay as written: they
/// are relative to the OBJ that uses the library, which the caller resolves (one MTL may serve
/// OBJs in several folders, and is parsed once for all of them).
pub fn parse_mtl(bytes: &[u8], path: &Path) -> Result<MtlFile, InputError> {
    let mut file = MtlFile::default();
    let mut current: Option<Material> = None;
    for (line, content) in lines::lines(bytes) {
        let outcome = statement(content, &mut current, &mut file.materials);
        match outcome {
            Ok(None) => {}
            Ok(Some(warning)) => file.warnings.push(InputError::at_line(path, line, warning)),
            Err(e) => {
                return Err(InputError {
                    column: e.byte,
                    ..InputError::at_line(path, line, e.message)
                });
            }
        }
    }
    if let Some(material) = current {
        file.materials.insert(material.name.clone(), material);
    }
    Ok(file)
}

/// Reads one line into `current` (or starts a new material); returns a warning for a line that
/// is read past.
fn statement(
    line: &[u8],
    current: &mut Option<Material>,
    done: &mut HashMap<String, Material>,
) -> Result<Option<String>, LineError> {
    let (keyword, rest) = split_keyword(line);
    if keyword == b"newmtl" {
        if rest.is_empty() {
            return Err("newmtl needs a material name".into());
        }
        let name = name(line, rest)?;
        if let Some(finished) = current.replace(new_material(name)) {
            done.insert(finished.name.clone(), finished);
        }
        return Ok(None);
    }
    let keyword_text = String::from_utf8_lossy(keyword);
    let Some(material) = current.as_mut() else {
        return Ok(Some(format!(
            "'{keyword_text}' before any newmtl belongs to no material; read past"
        )));
    };
    match keyword {
        b"Ka" | b"Kd" | b"Ks" | b"Ke" => {
            let Some(colour) = colour(rest, &keyword_text)? else {
                return Ok(Some(format!(
                    "{keyword_text}: spectral and CIE XYZ colours are not supported; the default is kept"
                )));
            };
            let slot = match keyword {
                b"Ka" => &mut material.ambient,
                b"Kd" => &mut material.diffuse,
                b"Ks" => &mut material.specular,
                _ => &mut material.emission,
            };
            *slot = colour;
        }
        b"Ns" => {
            let [shininess] = lines::numbers::<1>(rest, "Ns")?;
            if !(shininess.is_finite() && shininess >= 0.0) {
                return Err(format!("Ns {shininess} must be finite and non-negative").into());
            }
            material.shininess = shininess;
        }
        b"map_Kd" | b"map_Ks" | b"map_Ke" => {
            let value = name(line, rest)?;
            let keyword = String::from_utf8_lossy(keyword);
            let file = texture_file_name(value)
                .ok_or_else(|| format!("{keyword} '{value}' names options but no image file"))?;
            let role = match keyword.as_ref() {
                "map_Kd" => MapRole::Diffuse,
                "map_Ks" => MapRole::Specular,
                _ => MapRole::Emission,
            };
            *material.maps.get_mut(role) = Some(PathBuf::from(file));
        }
        _ => {}
    }
    Ok(None)
}

fn new_material(name: &str) -> Material {
    Material {
        name: name.to_string(),
        ambient: DEFAULT_AMBIENT,
        diffuse: DEFAULT_DIFFUSE,
        specular: Vec3::ZERO,
        shininess: DEFAULT_SHININESS,
        emission: Vec3::ZERO,
        maps: Maps::default(),
    }
}

/// An RGB colour: three numbers, or one meaning grey. `None` for the spectral and CIE XYZ forms.
fn colour(rest: &[u8], keyword: &str) -> Result<Option<Vec3>, String> {
    let words: Vec<&[u8]> = tokens(rest).collect();
    if matches!(words.first(), Some(&b"spectral" | &b"xyz")) {
        return Ok(None);
    }
    let values: Vec<f32> = words
        .iter()
        .take(3)
        .map(|w| lines::component(w, keyword))
        .collect::<Result<_, _>>()?;
    let colour = match values[..] {
        [grey] => Vec3::splat(grey),
        [r, g, b] => Vec3::new(r, g, b),
        _ => {
            return Err(format!(
                "{keyword} needs 3 numbers (or 1 for grey), found {}",
                values.len()
            ));
        }
    };
    if !colour.is_finite() || colour.min_element() < 0.0 {
        return Err(format!(
            "{keyword} {} {} {} must be finite and non-negative",
            colour.x, colour.y, colour.z
        ));
    }
    Ok(Some(colour))
}

/// `map_Kd` may carry options before (or, in some exporters, after) the file name:
/// `-o 1 1 1 -clamp on wood.png`. The name is the first word that is neither an option nor one
/// of its arguments, with the rest of the line kept so names may hold spaces.
fn texture_file_name(value: &str) -> Option<String> {
    let words: Vec<&str> = value.split_whitespace().collect();
    let mut i = 0;
    while i < words.len() && words[i].starts_with('-') {
        let (at_least, at_most) = option_arguments(words[i]);
        i += 1;
        let mut taken = 0;
        while taken < at_most
            && i < words.len()
            && (taken < at_least || words[i].parse::<f32>().is_ok())
        {
            i += 1;
            taken += 1;
        }
    }
    let name: Vec<&str> = words
        .get(i..)?
        .iter()
        .take_while(|w| !w.starts_with('-'))
        .copied()
        .collect();
    (!name.is_empty()).then(|| name.join(" "))
}

/// How many words an option takes: `-o`, `-s` and `-t` one to three numbers, `-mm` one or two,
/// every other option (`-clamp on`, `-bm 2`, `-type sphere`) exactly one.
fn option_arguments(option: &str) -> (usize, usize) {
    match option {
        "-o" | "-s" | "-t" => (1, 3),
        "-mm" => (1, 2),
        _ => (1, 1),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<MtlFile, InputError> {
        parse_mtl(text.as_bytes(), Path::new("m.mtl"))
    }

    #[test]
    fn colours_take_three_numbers_or_one_for_grey() {
        let file = parse("newmtl a\nKd 0.5\nKa 0.1 0.2 0.3\nKs 1 1 1 # white\nNs 20\n").unwrap();
        let a = &file.materials["a"];
        assert_eq!(a.diffuse, Vec3::splat(0.5));
        assert_eq!(a.ambient, Vec3::new(0.1, 0.2, 0.3));
        assert_eq!(a.specular, Vec3::ONE);
        assert_eq!(a.shininess, 20.0);
        assert_eq!(a.emission, Vec3::ZERO);
    }

    #[test]
    fn bad_lines_are_errors_that_name_them() {
        for (text, expected) in [
            (
                "newmtl a\nKa 0.1 0.2\n",
                "m.mtl:2: Ka needs 3 numbers (or 1 for grey), found 2",
            ),
            (
                "newmtl a\nKd 1 zero 0\n",
                "m.mtl:2: Kd component 'zero' is not a number",
            ),
            (
                "newmtl a\n\nKd -1 0 0\n",
                "m.mtl:3: Kd -1 0 0 must be finite and non-negative",
            ),
            (
                "newmtl a\nNs nan\n",
                "m.mtl:2: Ns NaN must be finite and non-negative",
            ),
            ("newmtl\n", "m.mtl:1: newmtl needs a material name"),
            (
                "newmtl a\nmap_Kd -clamp on\n",
                "m.mtl:2: map_Kd '-clamp on' names options but no image file",
            ),
            (
                "newmtl caf\u{e9}\nKd x\n",
                "m.mtl:2: Kd component 'x' is not a number",
            ),
        ] {
            assert_eq!(parse(text).unwrap_err().to_string(), expected, "{text:?}");
        }
        let latin1 = parse_mtl(b"newmtl caf\xE9\n", Path::new("m.mtl")).unwrap_err();
        assert_eq!(
            latin1.to_string(),
            "m.mtl:1:11: the name is not UTF-8 text (byte 0xE9)"
        );
    }

    #[test]
    fn names_keep_hashes_and_statements_outside_materials_warn() {
        let file = parse("Kd 1 1 1\nnewmtl Material #25\nKd 0 1 0\n").unwrap();
        assert_eq!(file.materials["Material #25"].diffuse, Vec3::Y);
        assert_eq!(
            file.warnings[0].to_string(),
            "m.mtl:1: 'Kd' before any newmtl belongs to no material; read past"
        );
        let spectral = parse("newmtl a\nKd spectral d.rfl\n").unwrap();
        assert_eq!(spectral.materials["a"].diffuse, DEFAULT_DIFFUSE);
        assert_eq!(spectral.warnings.len(), 1);
    }

    #[test]
    fn texture_names_skip_options_and_keep_spaces() {
        for (value, expected) in [
            ("wood.png", Some("wood.png")),
            ("-o 1 1 1 -clamp on wood.png", Some("wood.png")),
            ("-o 0.1 diffuse.jpg", Some("diffuse.jpg")),
            ("-mm 0.1 0.3 spec.jpg", Some("spec.jpg")),
            ("-type sphere diffuse.jpg", Some("diffuse.jpg")),
            ("texture 01.png", Some("texture 01.png")),
            ("bump.png -bm 2", Some("bump.png")),
            ("-clamp on", None),
        ] {
            assert_eq!(texture_file_name(value).as_deref(), expected, "{value}");
        }
    }
}

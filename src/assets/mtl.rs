//! MTL material libraries → [`Material`]s, read by the line rules OBJ shares (`assets::lines`).
//!
//! Read here rather than through tobj, which panics on a legal one-value colour (`Kd 0.5`, grey),
//! names no line in its errors, and refuses a whole file for one byte that is not UTF-8.
//! Read: `newmtl`, `Ka`, `Kd`, `Ks`, `Ke`, `Ns`, `illum` (0 and 1 have no highlight) and the
//! maps `map_Kd`, `map_Ks`, `map_Ke`. Every other statement that changes a surface's look
//! elsewhere (transparency, bump and normal maps, PBR extensions, words no MTL reader knows) is
//! read past with a warning, once a file for each keyword; those that mean nothing to an opaque
//! Phong surface (`Ni`, `Tf`, `Kt`, `sharpness`, `d 1`, `Tr 0`) without one.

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
    let mut reading = Reading::default();
    for (line, content) in lines::lines(bytes) {
        let outcome = reading.statement(content, &mut file.materials);
        for warning in reading.warnings.drain(..) {
            file.warnings.push(InputError {
                column: warning.byte,
                ..InputError::at_line(path, line, warning.message)
            });
        }
        if let Err(e) = outcome {
            return Err(InputError {
                column: e.byte,
                ..InputError::at_line(path, line, e.message)
            });
        }
    }
    if let Some(material) = reading.finish() {
        file.materials.insert(material.name.clone(), material);
    }
    Ok(file)
}

/// What phong reads past that changes how a surface looks in other renderers, by keyword: said
/// once a file, at its first line. Statements that mean nothing to a Phong surface without
/// transparency (`Ni`, `Tf`, `Kt`, `sharpness`) are read past without a word, and so are `d 1`
/// and `Tr 0`, which say the surface is opaque.
const NOT_DRAWN: &[(&[u8], &str)] = &[
    (b"d", "dissolve (transparency)"),
    (b"Tr", "transparency"),
    (b"map_d", "an alpha map"),
    (b"map_Bump", "a bump map"),
    (b"map_bump", "a bump map"),
    (b"bump", "a bump map"),
    (b"norm", "a normal map"),
    (b"disp", "a displacement map"),
    (b"decal", "a decal map"),
    (b"map_Ka", "an ambient map"),
    (b"map_Ns", "a shininess map"),
    (b"refl", "a reflection map"),
];

/// Read past without a word: nothing a Phong surface shows.
const NOTHING_TO_DRAW: &[&[u8]] = &[b"Ni", b"Tf", b"Kt", b"sharpness"];

/// Whether a `d` or `Tr` line says the surface is fully opaque.
fn opaque(keyword: &[u8], rest: &[u8]) -> bool {
    let Ok([value]) = lines::numbers::<1>(rest, "value") else {
        return false;
    };
    match keyword {
        b"d" => value >= 1.0,
        b"Tr" => value <= 0.0,
        _ => false,
    }
}

/// The state of one file's reading: the material being defined, and what to warn of.
#[derive(Default)]
struct Reading {
    current: Option<Material>,
    /// The current material's `illum`, applied when it is finished (it may come before `Ks`).
    illum: Option<f32>,
    warnings: Vec<LineError>,
    /// Keywords read past and warned of already.
    said: Vec<Vec<u8>>,
}

impl Reading {
    /// The material being defined, done: `illum 0` and `1` mean no highlight, as does `Ns 0`,
    /// which exporters write for none (read as an exponent, pow(x, 0) = 1 would wash the whole
    /// surface in Ks).
    fn finish(&mut self) -> Option<Material> {
        let mut material = self.current.take()?;
        let illum = self.illum.take();
        if illum.is_some_and(|model| model < 2.0) || material.shininess == 0.0 {
            material.specular = Vec3::ZERO;
        }
        Some(material)
    }

    /// Reads one line into the current material (or starts a new one); what is read past goes to
    /// `warnings`.
    fn statement(
        &mut self,
        line: &[u8],
        done: &mut HashMap<String, Material>,
    ) -> Result<(), LineError> {
        let (keyword, rest) = split_keyword(line);
        if keyword == b"newmtl" {
            if rest.is_empty() {
                return Err("newmtl needs a material name".into());
            }
            let name = name(line, rest);
            self.warnings.extend(name.not_utf8);
            if let Some(finished) = self.finish() {
                done.insert(finished.name.clone(), finished);
            }
            self.current = Some(new_material(&name.text));
            return Ok(());
        }
        let keyword_text = String::from_utf8_lossy(keyword);
        let Some(material) = self.current.as_mut() else {
            self.warnings.push(
                format!("'{keyword_text}' before any newmtl belongs to no material; read past")
                    .into(),
            );
            return Ok(());
        };
        match keyword {
            b"Ka" | b"Kd" | b"Ks" | b"Ke" => {
                let Some(colour) = colour(rest, &keyword_text)? else {
                    self.warnings.push(
                        format!(
                            "{keyword_text}: spectral and CIE XYZ colours are not supported; the default is kept"
                        )
                        .into(),
                    );
                    return Ok(());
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
            b"illum" => {
                let [model] = lines::numbers::<1>(rest, "illum")?;
                self.illum = Some(model);
            }
            b"map_Kd" | b"map_Ks" | b"map_Ke" => {
                let value = name(line, rest);
                self.warnings.extend(value.not_utf8);
                let value = value.text;
                let keyword = String::from_utf8_lossy(keyword);
                let mut file = texture_file_name(&value).ok_or_else(|| {
                    format!("{keyword} '{value}' names options but no image file")
                })?;
                if let Some(separated) =
                    crate::assets::source::with_backslashes_as_separators(&file)
                {
                    self.warnings.push(
                        format!("{keyword} '{file}': read with its backslashes as folder separators, as '{separated}'")
                            .into(),
                    );
                    file = separated;
                }
                let role = match keyword.as_ref() {
                    "map_Kd" => MapRole::Diffuse,
                    "map_Ks" => MapRole::Specular,
                    _ => MapRole::Emission,
                };
                *material.maps.get_mut(role) = Some(PathBuf::from(file));
            }
            other if NOTHING_TO_DRAW.contains(&other) || opaque(other, rest) => {}
            other => {
                if !self.said.iter().any(|k| k == other) {
                    self.said.push(other.to_vec());
                    let what = NOT_DRAWN
                        .iter()
                        .find(|(k, _)| *k == other)
                        .map_or(String::new(), |(_, what)| format!(" ({what})"));
                    self.warnings.push(
                        format!(
                            "'{keyword_text}'{what}: not drawn by phong, here or further in this file"
                        )
                        .into(),
                    );
                }
            }
        }
        Ok(())
    }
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
        // A name that is not UTF-8 is read lossily, with a warning placing the byte.
        let latin1 = parse_mtl(b"newmtl caf\xE9\n", Path::new("m.mtl")).unwrap();
        assert!(latin1.materials.contains_key("caf\u{FFFD}"));
        assert_eq!(
            latin1.warnings[0].to_string(),
            "m.mtl:1:11: the name is not UTF-8 text (byte 0xE9); read as 'caf\u{FFFD}'"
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

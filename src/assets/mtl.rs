//! MTL material libraries → [`Material`]s, read by the line rules OBJ shares (`assets::lines`).
//!
//! Read here rather than through tobj, which panics on a legal one-value colour (`Kd 0.5`, grey),
//! names no line in its errors, and refuses a whole file for one byte that is not UTF-8.
//! Read: `newmtl`, `Ka`, `Kd`, `Ks`, `Ke`, `Ns`, `illum` (0 and 1 have no highlight), the
//! opacity `d` (or `Tr`, its complement, where no `d` is given) and the maps `map_Kd`, `map_Ks`,
//! `map_Ke`, `map_d` (a cut-out mask), `norm` (a tangent-space normal map) and `bump` or
//! `map_Bump` (a height map, with its `-bm` multiplier; `norm` is taken where a material has
//! both). Every other statement that changes a surface's look elsewhere (displacement,
//! reflection and PBR maps, words no MTL reader knows) is read past with a warning, once a file
//! for each keyword; those that mean nothing to a Phong surface (`Ni`, `Tf`, `Kt`,
//! `sharpness`) without one.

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
/// once a file, at its first line.
const NOT_DRAWN: &[(&[u8], &str)] = &[
    (b"disp", "a displacement map"),
    (b"decal", "a decal map"),
    (b"map_Ka", "an ambient map"),
    (b"map_Ns", "a shininess map"),
    (b"refl", "a reflection map"),
];

/// Read past without a word: nothing a Phong surface shows (refraction, transmission filters).
const NOTHING_TO_DRAW: &[&[u8]] = &[b"Ni", b"Tf", b"Kt", b"sharpness"];

/// The state of one file's reading: the material being defined, and what to warn of.
#[derive(Default)]
struct Reading {
    current: Option<Material>,
    /// The current material's `illum`, applied when it is finished (it may come before `Ks`).
    illum: Option<f32>,
    /// The current material's `d` and `Tr`, as read: `d` wins where both are given.
    dissolve: Option<f32>,
    transparency: Option<f32>,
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
        let (dissolve, transparency) = (self.dissolve.take(), self.transparency.take());
        if let Some(opacity) = dissolve.or(transparency.map(|tr| 1.0 - tr)) {
            material.opacity = opacity;
        }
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
            (self.dissolve, self.transparency) = (None, None);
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
            b"d" | b"Tr" => self.opacity(keyword == b"d", rest)?,
            b"map_Kd" | b"map_Ks" | b"map_Ke" | b"map_d" => {
                let role = match keyword {
                    b"map_Kd" => MapRole::Diffuse,
                    b"map_Ks" => MapRole::Specular,
                    b"map_Ke" => MapRole::Emission,
                    _ => MapRole::Alpha,
                };
                let file = map_file(line, rest, &keyword_text, &mut self.warnings)?;
                *material.maps.get_mut(role) = Some(file);
            }
            b"norm" | b"bump" | b"map_Bump" | b"map_bump" => {
                let height_scale = (keyword != b"norm")
                    .then(|| bump_multiplier(rest))
                    .transpose()?;
                let file = map_file(line, rest, &keyword_text, &mut self.warnings)?;
                let said = normal_map(material, file, height_scale, &keyword_text);
                self.warnings.extend(said);
            }
            other if NOTHING_TO_DRAW.contains(&other) => {}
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

    /// Reads a `d` (`dissolve`) or `Tr` line: one number in 0..=1, after `-halo` where a `d`
    /// has it (a halo is not drawn). Where a material gives both, `d` is taken, as
    /// tinyobjloader takes it: some exporters (3ds Max's) write `Tr` meaning `d`, and `d` is
    /// the one the format defines; they are warned of where they disagree.
    fn opacity(&mut self, dissolve: bool, rest: &[u8]) -> Result<(), LineError> {
        let keyword = if dissolve { "d" } else { "Tr" };
        let rest = match rest.strip_prefix(b"-halo") {
            Some(after) if dissolve => after,
            _ => rest,
        };
        let [written] = lines::floats::<1>(rest, keyword)?;
        let value = written.clamp(0.0, 1.0);
        if value != written {
            self.warnings
                .push(format!("{keyword} {written} is outside 0..=1; read as {value}").into());
        }
        let opacity = if dissolve { value } else { 1.0 - value };
        let other = if dissolve {
            self.transparency.map(|tr| 1.0 - tr)
        } else {
            self.dissolve
        };
        if other.is_some_and(|other| other != opacity) {
            let other_keyword = if dissolve { "Tr" } else { "d" };
            self.warnings.push(
                format!("{keyword} {written}: this material's {other_keyword} says otherwise; d is taken, as tinyobjloader takes it").into(),
            );
        }
        // A Tr after a d changes nothing.
        let taken = dissolve || self.dissolve.is_none();
        if opacity == 0.0 && taken {
            let hint = if dissolve {
                ""
            } else {
                " (some exporters write Tr meaning d; a d line overrides it)"
            };
            self.warnings.push(
                format!("{keyword} {written} makes the surface wholly transparent, so it is not seen{hint}").into(),
            );
        }
        if dissolve {
            self.dissolve = Some(value);
        } else {
            self.transparency = Some(value);
        }
        Ok(())
    }
}

/// The image file a map line (`rest`, of `line`, after `keyword`) names, its options skipped and
/// backslashes read as separators, each what was read past warned of in `warnings`.
fn map_file(
    line: &[u8],
    rest: &[u8],
    keyword: &str,
    warnings: &mut Vec<LineError>,
) -> Result<PathBuf, LineError> {
    let value = name(line, rest);
    warnings.extend(value.not_utf8);
    let value = value.text;
    let mut file = texture_file_name(&value)
        .ok_or_else(|| format!("{keyword} '{value}' names options but no image file"))?;
    if let Some(separated) = crate::assets::source::with_backslashes_as_separators(&file) {
        warnings.push(
            format!("{keyword} '{file}': read with its backslashes as folder separators, as '{separated}'")
                .into(),
        );
        file = separated;
    }
    Ok(PathBuf::from(file))
}

/// Gives `material` the normal map `file` (a height map where it has a `height_scale`),
/// unless it has a `norm` map already and this is a height map: a map made to be one beats one
/// made from heights. What is not taken is warned of.
fn normal_map(
    material: &mut Material,
    file: PathBuf,
    height_scale: Option<f32>,
    keyword: &str,
) -> Option<LineError> {
    let had = material.maps.normal.is_some();
    let had_norm = had && material.height_scale.is_none();
    if had_norm && height_scale.is_some() {
        return Some(
            format!("{keyword}: this material has a norm map, which is taken over a bump map")
                .into(),
        );
    }
    material.maps.normal = Some(file);
    material.height_scale = height_scale;
    (had && height_scale.is_none()).then(|| "norm: taken over this material's bump map".into())
}

/// A bump map's `-bm` multiplier, 1 where it has none.
fn bump_multiplier(rest: &[u8]) -> Result<f32, LineError> {
    let mut words = tokens(rest);
    if words.by_ref().any(|word| word == b"-bm") {
        let after = words.next().unwrap_or_default();
        let [multiplier] = lines::floats::<1>(after, "-bm")?;
        return Ok(multiplier);
    }
    Ok(1.0)
}

fn new_material(name: &str) -> Material {
    Material {
        name: name.to_string(),
        ambient: DEFAULT_AMBIENT,
        diffuse: DEFAULT_DIFFUSE,
        specular: Vec3::ZERO,
        shininess: DEFAULT_SHININESS,
        emission: Vec3::ZERO,
        opacity: 1.0,
        maps: Maps::default(),
        height_scale: None,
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
    fn norm_is_a_normal_map_and_bump_a_height_map_with_its_multiplier() {
        let file = parse(
            "newmtl n\nnorm -clamp on n.png\nnewmtl b\nbump -bm 0.5 -clamp on h.png\n\
             newmtl plain_bump\nmap_Bump h.png\nnewmtl norm_first\nnorm n.png\nmap_bump h.png\n\
             newmtl bump_first\nbump -bm 2 h.png\nnorm n.png\n",
        )
        .unwrap();
        let map = |name: &str| {
            let m = &file.materials[name];
            (m.maps.normal.clone(), m.height_scale)
        };
        let (normals, heights) = (Some(PathBuf::from("n.png")), Some(PathBuf::from("h.png")));
        assert_eq!(map("n"), (normals.clone(), None));
        assert_eq!(map("b"), (heights.clone(), Some(0.5)));
        assert_eq!(map("plain_bump"), (heights, Some(1.0)));
        // Where a material has both, the normal map is taken, in either order, with a warning.
        assert_eq!(map("norm_first"), (normals.clone(), None));
        assert_eq!(map("bump_first"), (normals, None));
        let said: Vec<String> = file.warnings.iter().map(|w| w.to_string()).collect();
        assert_eq!(
            said,
            [
                "m.mtl:9: map_bump: this material has a norm map, which is taken over a bump map",
                "m.mtl:12: norm: taken over this material's bump map",
            ]
        );
    }

    #[test]
    fn opacity_is_d_or_one_less_tr_and_d_wins_where_both_are_given() {
        let file = parse(
            "newmtl d\nd 0.25\nnewmtl tr\nTr 0.25\nnewmtl halo\nd -halo 0.6\n\
             newmtl tr_then_d\nTr 0.9\nd 0.8\nnewmtl d_then_tr\nd 0.8\nTr 0.9\n\
             newmtl plain\nKd 1 1 1\nnewmtl cut\nmap_d -clamp on leaf mask.png\n",
        )
        .unwrap();
        let opacity = |name: &str| file.materials[name].opacity;
        assert_eq!(opacity("d"), 0.25);
        assert_eq!(opacity("tr"), 0.75);
        assert_eq!(opacity("halo"), 0.6);
        assert_eq!(opacity("tr_then_d"), 0.8);
        assert_eq!(opacity("d_then_tr"), 0.8);
        assert_eq!(opacity("plain"), 1.0);
        assert!(!file.materials["plain"].is_blended() && file.materials["d"].is_blended());
        let cut = &file.materials["cut"];
        assert_eq!(cut.maps.alpha, Some(PathBuf::from("leaf mask.png")));
        assert_eq!((cut.opacity, cut.maps.diffuse.as_ref()), (1.0, None));
        let warned: Vec<String> = file.warnings.iter().map(|w| w.to_string()).collect();
        assert_eq!(
            warned,
            [
                "m.mtl:9: d 0.8: this material's Tr says otherwise; d is taken, as tinyobjloader takes it",
                "m.mtl:12: Tr 0.9: this material's d says otherwise; d is taken, as tinyobjloader takes it",
            ]
        );
        for (text, expected) in [
            (
                "newmtl a\nd 1.5\n",
                "m.mtl:2: d 1.5 is outside 0..=1; read as 1",
            ),
            (
                "newmtl a\nd 0\n",
                "m.mtl:2: d 0 makes the surface wholly transparent, so it is not seen",
            ),
        ] {
            let file = parse(text).unwrap();
            assert_eq!(file.warnings[0].to_string(), expected, "{text:?}");
        }
        assert_eq!(
            parse("newmtl a\nTr x\n").unwrap_err().to_string(),
            "m.mtl:2: Tr component 'x' is not a number"
        );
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

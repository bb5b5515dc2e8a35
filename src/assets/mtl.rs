//! MTL material libraries, parsed by `tobj`, turned into [`Material`]s.

use std::collections::HashMap;
use std::path::Path;

use glam::Vec3;

use crate::core::error::InputError;
use crate::core::material::Material;

/// The MTL defaults for what a material leaves out (those of the MTL specification, except
/// Ks, which is 0 so a material without `Ks` has no highlight rather than a white one).
const DEFAULT_AMBIENT: Vec3 = Vec3::splat(0.2);
const DEFAULT_DIFFUSE: Vec3 = Vec3::splat(0.8);
const DEFAULT_SHININESS: f32 = 1.0;

/// Materials by name from MTL bytes; `path` names the file in errors. Texture file names stay
/// as written: they are relative to the OBJ that uses the library, which the caller resolves
/// (one MTL may serve OBJs in several folders, and is parsed once for all of them).
pub fn parse_mtl(bytes: &[u8], path: &Path) -> Result<HashMap<String, Material>, InputError> {
    let (materials, _) = tobj::load_mtl_buf(&mut &bytes[..]).map_err(|e| {
        // tobj does not say where; the usual culprit is a colour or number that does not parse.
        match bad_number_line(&String::from_utf8_lossy(bytes)) {
            Some((line, statement)) => InputError::at_line(
                path,
                line,
                format!("malformed MTL file: '{statement}' needs numbers"),
            ),
            None => InputError::new(path, format!("malformed MTL file: {e}")),
        }
    })?;
    materials
        .into_iter()
        .map(|m| {
            let rgb = |v: Option<[f32; 3]>| v.map(Vec3::from);
            let material = Material {
                ambient: rgb(m.ambient).unwrap_or(DEFAULT_AMBIENT),
                diffuse: rgb(m.diffuse).unwrap_or(DEFAULT_DIFFUSE),
                specular: rgb(m.specular).unwrap_or(Vec3::ZERO),
                shininess: m.shininess.unwrap_or(DEFAULT_SHININESS),
                emission: rgb(m.emissive).unwrap_or(Vec3::ZERO),
                diffuse_texture: m
                    .diffuse_texture
                    .as_deref()
                    .and_then(texture_file_name)
                    .map(std::path::PathBuf::from),
                name: m.name.trim().to_string(),
            };
            let values = [
                material.ambient,
                material.diffuse,
                material.specular,
                material.emission,
            ];
            if values
                .iter()
                .any(|v| !v.is_finite() || v.min_element() < 0.0)
                || !(material.shininess.is_finite() && material.shininess >= 0.0)
            {
                return Err(InputError::new(
                    path,
                    format!(
                        "material '{}' has a negative or non-finite colour or shininess",
                        material.name
                    ),
                ));
            }
            Ok((material.name.clone(), material))
        })
        .collect()
}

/// The first numeric statement whose arguments are not all numbers, with its 1-based line.
fn bad_number_line(text: &str) -> Option<(usize, String)> {
    const NUMERIC: [&str; 10] = ["Ka", "Kd", "Ks", "Ke", "Kt", "Tf", "Ns", "Ni", "d", "Tr"];
    text.lines().enumerate().find_map(|(i, line)| {
        let statement = line.split('#').next().unwrap_or("").trim();
        let mut tokens = statement.split_whitespace();
        let keyword = tokens.next()?;
        let numeric = NUMERIC.contains(&keyword);
        let bad =
            numeric && tokens.any(|t| t.parse::<f32>().is_err() && t != "spectral" && t != "xyz");
        bad.then(|| (i + 1, statement.to_string()))
    })
}

/// `map_Kd` may carry options before (or, in some exporters, after) the file name:
/// `-o 1 1 1 -clamp on wood.png`. The name is the first token that is neither an option nor one
/// of its arguments, with the rest of the line kept so names may hold spaces.
fn texture_file_name(value: &str) -> Option<String> {
    let tokens: Vec<&str> = value.split_whitespace().collect();
    let mut i = 0;
    while i < tokens.len() && tokens[i].starts_with('-') {
        i += 1 + option_argument_count(tokens[i]);
    }
    let name: Vec<&str> = tokens
        .get(i..)?
        .iter()
        .take_while(|t| !t.starts_with('-'))
        .copied()
        .collect();
    (!name.is_empty()).then(|| name.join(" "))
}

fn option_argument_count(option: &str) -> usize {
    match option {
        "-o" | "-s" | "-t" => 3,
        "-mm" => 2,
        _ => 1,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn texture_names_skip_options_and_keep_spaces() {
        assert_eq!(texture_file_name("wood.png").as_deref(), Some("wood.png"));
        assert_eq!(
            texture_file_name("-o 1 1 1 -clamp on wood.png").as_deref(),
            Some("wood.png")
        );
        assert_eq!(
            texture_file_name("texture 01.png").as_deref(),
            Some("texture 01.png")
        );
        assert_eq!(
            texture_file_name("bump.png -bm 2").as_deref(),
            Some("bump.png")
        );
        assert_eq!(texture_file_name("-clamp on"), None);
    }
}

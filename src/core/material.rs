//! The Phong material and the 24 classic OpenGL presets.
//!
//! Owns the numbers of a surface (Ka, Kd, Ks, shininess, Ke, opacity, their texture maps), where
//! a part's material was decided, and the preset table, which is `assets/materials.tsv` (the
//! original program's table) compiled in.

use std::collections::HashMap;
use std::fmt;
use std::path::PathBuf;
use std::sync::{Arc, OnceLock};

use glam::Vec3;

use super::color::ColorMode;

/// The preset table exactly as the original program shipped it: name, Ka, Kd, Ks, shininess as
/// a fraction of 128.
const PRESET_TABLE: &str = include_str!("../../assets/materials.tsv");

/// The classic table stores shininess as a fraction; the Phong exponent is that times 128.
pub const SHININESS_SCALE: f32 = 128.0;

/// A Phong surface. Colours are linear factors in 0..=1 (emission may exceed 1).
#[derive(Clone, Debug, PartialEq)]
pub struct Material {
    pub name: String,
    pub ambient: Vec3,
    pub diffuse: Vec3,
    pub specular: Vec3,
    /// The Phong exponent (already multiplied by 128 for presets).
    pub shininess: f32,
    pub emission: Vec3,
    /// How much of what lies behind it the surface hides, 0..=1 (MTL `d`, or 1 − `Tr`): below 1
    /// it is blended over what is behind it.
    pub opacity: f32,
    /// Images multiplying its terms, resolved to paths by the loader.
    pub maps: Maps<PathBuf>,
    /// Where its normal map is a height map (MTL `bump`), what the heights are multiplied by
    /// (`-bm`, in texels of relief per unit of height): the loader makes it a normal map.
    /// `None` for a normal map proper (`norm`).
    pub height_scale: Option<f32>,
}

/// The images a surface's terms are multiplied by, each by what names it: a file, a loaded
/// image's index, an uploaded texture.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Maps<T> {
    /// Multiplies Ka and Kd (`map_Kd`).
    pub diffuse: Option<T>,
    /// Multiplies Ks (`map_Ks`).
    pub specular: Option<T>,
    /// Multiplies Ke (`map_Ke`).
    pub emission: Option<T>,
    /// Cuts the surface out where it is below one half (`map_d`): read as a mask whose red
    /// channel is the coverage (see `TextureImage::coverage_mask`).
    pub alpha: Option<T>,
    /// Turns the shading normal (`norm`, or `bump` made one at load): a tangent-space normal
    /// map, its red, green and blue the tangent, bitangent and normal parts from 0 (−1) to 1.
    pub normal: Option<T>,
}

/// Which term a map multiplies.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum MapRole {
    Diffuse,
    Specular,
    Emission,
    Alpha,
    Normal,
}

impl MapRole {
    pub const ALL: [MapRole; 5] = [
        MapRole::Diffuse,
        MapRole::Specular,
        MapRole::Emission,
        MapRole::Alpha,
        MapRole::Normal,
    ];

    /// Whether the map holds colours, stored sRGB-encoded like any image, or data: a specular
    /// map's values are strengths, an alpha map's coverage and a normal map's directions, which
    /// only Srgb mode could misread.
    pub fn is_colour(self) -> bool {
        matches!(self, MapRole::Diffuse | MapRole::Emission)
    }
}

impl fmt::Display for MapRole {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            MapRole::Diffuse => "diffuse",
            MapRole::Specular => "specular",
            MapRole::Emission => "emission",
            MapRole::Alpha => "alpha",
            MapRole::Normal => "normal",
        })
    }
}

impl<T> Default for Maps<T> {
    fn default() -> Self {
        Self {
            diffuse: None,
            specular: None,
            emission: None,
            alpha: None,
            normal: None,
        }
    }
}

impl<T> Maps<T> {
    pub fn get(&self, role: MapRole) -> Option<&T> {
        match role {
            MapRole::Diffuse => self.diffuse.as_ref(),
            MapRole::Specular => self.specular.as_ref(),
            MapRole::Emission => self.emission.as_ref(),
            MapRole::Alpha => self.alpha.as_ref(),
            MapRole::Normal => self.normal.as_ref(),
        }
    }

    pub fn get_mut(&mut self, role: MapRole) -> &mut Option<T> {
        match role {
            MapRole::Diffuse => &mut self.diffuse,
            MapRole::Specular => &mut self.specular,
            MapRole::Emission => &mut self.emission,
            MapRole::Alpha => &mut self.alpha,
            MapRole::Normal => &mut self.normal,
        }
    }

    pub fn is_empty(&self) -> bool {
        MapRole::ALL.iter().all(|&role| self.get(role).is_none())
    }

    /// Each map turned into something else; `None` where `f` says so.
    pub fn map<U>(&self, mut f: impl FnMut(MapRole, &T) -> Option<U>) -> Maps<U> {
        let mut out = Maps::default();
        for role in MapRole::ALL {
            *out.get_mut(role) = self.get(role).and_then(|value| f(role, value));
        }
        out
    }
}

impl Material {
    /// Whether what lies behind the surface shows through it: it is then drawn after every
    /// opaque part, blended.
    pub fn is_blended(&self) -> bool {
        self.opacity < 1.0
    }

    /// The material with its colours read in `mode` (see [`ColorMode::linear`]); the exponent
    /// is not a colour.
    pub fn in_linear(&self, mode: ColorMode) -> Self {
        Self {
            ambient: mode.linear(self.ambient),
            diffuse: mode.linear(self.diffuse),
            specular: mode.linear(self.specular),
            emission: mode.linear(self.emission),
            ..self.clone()
        }
    }

    /// What a part gets when nothing names a material: a plain mid grey, like a missing `usemtl`
    /// in most viewers.
    pub fn fallback() -> Self {
        Self {
            name: "default".into(),
            ambient: Vec3::splat(0.2),
            diffuse: Vec3::splat(0.8),
            specular: Vec3::ZERO,
            shininess: 1.0,
            emission: Vec3::ZERO,
            opacity: 1.0,
            maps: Maps::default(),
            height_scale: None,
        }
    }

    /// A surface that shows only `colour`, whatever the lights: used for the light markers.
    pub fn unlit(name: &str, colour: Vec3) -> Self {
        Self {
            name: name.into(),
            ambient: Vec3::ZERO,
            diffuse: Vec3::ZERO,
            specular: Vec3::ZERO,
            shininess: 1.0,
            emission: colour,
            opacity: 1.0,
            maps: Maps::default(),
            height_scale: None,
        }
    }
}

/// One `Arc` for every equal material, found by a hash of its fields: a scene of a million parts
/// in a few presets holds a few materials, not a million.
#[derive(Default)]
pub struct SharedMaterials {
    hashing: std::collections::hash_map::RandomState,
    by_hash: HashMap<u64, Vec<Arc<Material>>>,
}

impl SharedMaterials {
    pub fn share(&mut self, material: Material) -> Arc<Material> {
        let equal = self.by_hash.entry(self.hash_of(&material)).or_default();
        if let Some(shared) = equal.iter().find(|m| ***m == material) {
            return shared.clone();
        }
        let shared = Arc::new(material);
        equal.push(shared.clone());
        shared
    }

    /// Hashes what [`Material`]'s equality compares: the name, the numbers by their bits (equal
    /// numbers have equal bits but for ±0, which costs only a second copy) and the maps.
    fn hash_of(&self, material: &Material) -> u64 {
        use std::hash::{BuildHasher, Hash, Hasher};
        let Material {
            name,
            ambient,
            diffuse,
            specular,
            shininess,
            emission,
            opacity,
            maps,
            height_scale,
        } = material;
        let mut hasher = self.hashing.build_hasher();
        name.hash(&mut hasher);
        for colour in [ambient, diffuse, specular, emission] {
            colour.to_array().map(f32::to_bits).hash(&mut hasher);
        }
        shininess.to_bits().hash(&mut hasher);
        opacity.to_bits().hash(&mut hasher);
        maps.hash(&mut hasher);
        height_scale.map(f32::to_bits).hash(&mut hasher);
        hasher.finish()
    }
}

/// Where a part's material was decided, as `inspect` reports it.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub enum MaterialSource {
    /// `usemtl` naming a material of an MTL file.
    Mtl(PathBuf),
    /// A `material PRESET` line in the OBJ file.
    ObjPresetLine { obj: PathBuf, line: usize },
    /// `Preset(..)` in the scene file.
    ScenePreset,
    /// `Inline(..)` in the scene file.
    Inline,
    /// Nothing named a material.
    Fallback,
    /// `usemtl` named a material none of the OBJ's MTL files holds.
    UnknownName(String),
}

impl fmt::Display for MaterialSource {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Mtl(path) => write!(f, "MTL {}", path.display()),
            Self::ObjPresetLine { obj, line } => {
                write!(f, "preset, `material` line {}:{line}", obj.display())
            }
            Self::ScenePreset => write!(f, "preset, scene file"),
            Self::Inline => write!(f, "inline, scene file"),
            Self::Fallback => write!(f, "default (none named)"),
            Self::UnknownName(name) => write!(f, "default (no MTL holds '{name}')"),
        }
    }
}

/// The 24 presets in table order.
pub fn presets() -> &'static [Material] {
    static PRESETS: OnceLock<Vec<Material>> = OnceLock::new();
    PRESETS.get_or_init(|| parse_preset_table(PRESET_TABLE))
}

fn parse_preset_table(table: &str) -> Vec<Material> {
    table
        .lines()
        .filter(|line| !line.trim().is_empty())
        .map(|line| {
            let mut columns = line.split('\t');
            let name = columns.next().expect("preset row has a name").trim();
            let numbers: Vec<f32> = columns
                .map(|c| c.trim().parse().expect("preset table holds numbers"))
                .collect();
            assert_eq!(numbers.len(), 10, "preset {name} needs 10 numbers");
            let rgb = |i: usize| Vec3::new(numbers[i], numbers[i + 1], numbers[i + 2]);
            Material {
                name: name.to_string(),
                ambient: rgb(0),
                diffuse: rgb(3),
                specular: rgb(6),
                shininess: numbers[9] * SHININESS_SCALE,
                emission: Vec3::ZERO,
                opacity: 1.0,
                maps: Maps::default(),
                height_scale: None,
            }
        })
        .collect()
}

/// Names compare with case, spaces, underscores and hyphens ignored: `Red_Plastic` is
/// `red plastic`.
fn canonical(name: &str) -> String {
    name.chars()
        .filter(|c| !matches!(c, ' ' | '_' | '-' | '\t'))
        .flat_map(char::to_lowercase)
        .collect()
}

/// An unknown preset name, with the nearest known one.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("unknown material preset '{name}' (did you mean {suggestion}?)")]
pub struct UnknownPreset {
    pub name: String,
    pub suggestion: String,
}

/// Looks a preset up by name, forgiving case, spaces and underscores.
pub fn preset(name: &str) -> Result<&'static Material, UnknownPreset> {
    let wanted = canonical(name);
    presets()
        .iter()
        .find(|m| canonical(&m.name) == wanted)
        .ok_or_else(|| UnknownPreset {
            name: name.to_string(),
            suggestion: presets()
                .iter()
                .min_by_key(|m| strsim::levenshtein(&canonical(&m.name), &wanted))
                .map(|m| m.name.clone())
                .unwrap_or_default(),
        })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_has_the_24_classic_presets() {
        let names: Vec<&str> = presets().iter().map(|m| m.name.as_str()).collect();
        assert_eq!(names.len(), 24);
        for expected in [
            "emerald",
            "jade",
            "obsidian",
            "pearl",
            "ruby",
            "turquoise",
            "brass",
            "bronze",
            "chrome",
            "copper",
            "gold",
            "silver",
            "black plastic",
            "cyan plastic",
            "green plastic",
            "red plastic",
            "white plastic",
            "yellow plastic",
            "black rubber",
            "cyan rubber",
            "green rubber",
            "red rubber",
            "white rubber",
            "yellow rubber",
        ] {
            assert!(names.contains(&expected), "missing {expected}");
        }
    }

    #[test]
    fn shininess_is_the_table_fraction_times_128() {
        assert_eq!(preset("gold").unwrap().shininess, 0.4 * 128.0);
        assert_eq!(preset("black plastic").unwrap().shininess, 32.0);
        assert_eq!(preset("yellow rubber").unwrap().shininess, 10.0);
        let ruby = preset("ruby").unwrap();
        assert_eq!(ruby.ambient, Vec3::new(0.1745, 0.01175, 0.01175));
        assert_eq!(ruby.diffuse, Vec3::new(0.61424, 0.04136, 0.04136));
        assert_eq!(ruby.specular, Vec3::new(0.727811, 0.626959, 0.626959));
    }

    #[test]
    fn names_match_ignoring_case_spaces_and_underscores() {
        let expected = preset("red plastic").unwrap();
        for spelling in ["red_plastic", "Red Plastic", "REDPLASTIC", "red-plastic"] {
            assert_eq!(preset(spelling).unwrap(), expected, "{spelling}");
        }
    }

    #[test]
    fn unknown_names_suggest_the_nearest_preset() {
        let err = preset("rubi").unwrap_err();
        assert_eq!(err.suggestion, "ruby");
        assert_eq!(
            err.to_string(),
            "unknown material preset 'rubi' (did you mean ruby?)"
        );
        assert_eq!(preset("gould").unwrap_err().suggestion, "gold");
    }
}

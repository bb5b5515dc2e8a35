//! The tables phong prints: `inspect`'s objects, entities, textures and lights, and the
//! presets of `phong materials`. Every name from a file is escaped here: one holding a newline
//! would start a row of its own.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

use bevy_ecs::prelude::*;

use crate::assets::{LoadedScene, Reading};
use crate::core::material;
use crate::core::terminal;
use crate::ecs::components::{LightMarker, MeshId, Meshes, PartOf, Surface};
use crate::scene::LightDesc;

fn write_textures(out: &mut String, scene: &LoadedScene) {
    if scene.textures.is_empty() {
        return;
    }
    // By image index: its file, and "diffuse map of crate/wood" for each use, in first-use order.
    let mut images: BTreeMap<usize, (&Path, Vec<String>)> = BTreeMap::new();
    for object in &scene.objects {
        for part in &object.parts {
            for role in material::MapRole::ALL {
                let (Some(&index), Some(path)) =
                    (part.maps.get(role), part.material.maps.get(role))
                else {
                    continue;
                };
                let (_, uses) = images.entry(index).or_insert((path, Vec::new()));
                let used = match (role, part.material.height_scale) {
                    (material::MapRole::Normal, Some(scale)) => format!(
                        "height map (bump, times {}) made the normal map of {}",
                        significant(f64::from(scale)),
                        part.material.name
                    ),
                    _ => format!("{role} map of {}", part.material.name),
                };
                if !uses.contains(&used) {
                    uses.push(used);
                }
            }
        }
    }
    let _ = writeln!(out, "textures");
    for (index, (file, uses)) in images {
        let image = &scene.textures[index];
        let _ = writeln!(
            out,
            "  {}: {}x{}, {}",
            terminal::visible(&file.display().to_string()),
            image.width,
            image.height,
            terminal::visible(&uses.join(", "))
        );
    }
}

/// "1 object", "2 objects".
pub(super) fn count(n: usize, thing: &str) -> String {
    if n == 1 {
        format!("1 {thing}")
    } else {
        format!("{n} {thing}s")
    }
}

/// ", 7 line segments, 8 points" after a triangle count, each where there are any: nothing for
/// a mesh of triangles alone.
pub(super) fn lines_and_points(lines: usize, points: usize) -> String {
    [(lines, "line segment"), (points, "point")]
        .into_iter()
        .filter(|&(n, _)| n > 0)
        .map(|(n, thing)| format!(", {}", count(n, thing)))
        .collect()
}

/// The scene's objects, one line per drawn entity (read from the World the scene spawns), the
/// textures and their uses, then the lights as the scene file writes them. Numbers are shown to six
/// significant digits: what the scene said, not its f32 rounding.
pub(super) fn inspect(scene: &LoadedScene) -> String {
    let mut out = format!("scene {}\n", shown(&scene.path.display()));
    write_objects(&mut out, scene);
    write_entities(&mut out, scene);
    write_textures(&mut out, scene);
    write_lights(&mut out, scene);
    out
}

/// `text` as a terminal may show it.
fn shown(text: &dyn std::fmt::Display) -> String {
    terminal::visible(&text.to_string()).into_owned()
}

/// One line per object: its model, parts, how its groups were read and its bounds in the scene.
fn write_objects(out: &mut String, scene: &LoadedScene) {
    let _ = writeln!(out, "objects");
    for object in &scene.objects {
        let groups = match object.reading {
            Reading::Standard => "standard".to_string(),
            Reading::Closing => "closing (the scene says so)".to_string(),
            Reading::ClosingDetected { line } => format!(
                "closing (detected: the `g` on line {line} follows faces and gets none of its own; `groups: Standard` reads it as tobj does)"
            ),
        };
        let model = object.transform.transform().matrix();
        let bounds = object
            .parts
            .iter()
            .filter_map(|part| part.mesh.bounds_under(model))
            .reduce(|(l1, h1), (l2, h2)| (l1.min(l2), h1.max(h2)))
            .map_or("no vertices".to_string(), |(lo, hi)| {
                format!(
                    "bounds {} to {}",
                    vector(lo.to_array()),
                    vector(hi.to_array())
                )
            });
        let _ = writeln!(
            out,
            "  {}: {}, {}, groups read {groups}, {bounds}",
            shown(&object.name),
            shown(&object.obj.display()),
            count(object.parts.len(), "part"),
        );
    }
}

/// One row per drawn entity of the World the scene spawns.
fn write_entities(out: &mut String, scene: &LoadedScene) {
    let mut world = crate::ecs::scene_world(scene);
    let meshes = world.resource::<Meshes>().0.clone();
    let _ = writeln!(
        out,
        "{:<22} {:<16} {:>9}  {:<18} source",
        "entity", "object", "triangles", "material"
    );
    let mut parts =
        world.query_filtered::<(&Name, Option<&PartOf>, &MeshId, &Surface), Without<LightMarker>>();
    for (name, object, mesh, surface) in parts.iter(&world) {
        let mesh = &meshes[mesh.0 as usize];
        let colored = if mesh.colors.is_empty() {
            ""
        } else {
            ", vertex colours"
        };
        let unlit = lines_and_points(mesh.line_count(), mesh.point_count());
        let mut coverage = String::new();
        if surface.material.is_blended() {
            let opacity = significant(f64::from(surface.material.opacity));
            let _ = write!(coverage, ", blended (opacity {opacity})");
        }
        if surface.maps.alpha.is_some() {
            coverage.push_str(", cut out by its alpha map");
        }
        if surface.maps.normal.is_some() {
            coverage.push_str(", normal-mapped");
        }
        let _ = writeln!(
            out,
            "{:<22} {:<16} {:>9}  {:<18} {}{colored}{unlit}{coverage}",
            shown(&name.as_str()),
            shown(&object.map_or("", |o| o.0.as_str())),
            mesh.triangle_count(),
            shown(&surface.material.name),
            shown(&surface.source)
        );
    }
}

/// The lights as the scene file writes them (their colours before any sRGB decoding).
fn write_lights(out: &mut String, scene: &LoadedScene) {
    let _ = writeln!(out, "lights");
    let rgb = |v: [f32; 3]| vector(v.map(f64::from));
    let falloff = |a: Option<[f32; 3]>| a.map_or("none".to_string(), rgb);
    let shadows = |on: bool| if on { ", shadows" } else { "" };
    for (i, light) in scene.desc.lights.iter().enumerate() {
        let (place, [ambient, diffuse, specular]) = match light {
            LightDesc::Point(p) => (
                format!(
                    "point at {}, attenuation {}{}",
                    vector(p.position),
                    falloff(p.attenuation),
                    shadows(p.shadows)
                ),
                [p.ambient, p.diffuse, p.specular],
            ),
            LightDesc::Spot(s) => (
                format!(
                    "spot at {} along {}, cone {}° to {}°, attenuation {}{}",
                    vector(s.position),
                    vector(s.direction),
                    significant(f64::from(s.inner_degrees)),
                    significant(f64::from(s.outer_degrees)),
                    falloff(s.attenuation),
                    shadows(s.shadows)
                ),
                [s.ambient, s.diffuse, s.specular],
            ),
            LightDesc::Directional(d) => (
                format!(
                    "directional along {}{}",
                    vector(d.direction),
                    shadows(d.shadows)
                ),
                [d.ambient, d.diffuse, d.specular],
            ),
            LightDesc::Headlight(h) => (
                "headlight, along the view".to_string(),
                [h.ambient, h.diffuse, h.specular],
            ),
        };
        let _ = writeln!(
            out,
            "  light {i}: {place}, ambient {}, diffuse {}, specular {}",
            rgb(ambient),
            rgb(diffuse),
            rgb(specular)
        );
    }
}

/// `(x, y, z)` to six significant digits.
fn vector(v: [f64; 3]) -> String {
    format!(
        "({}, {}, {})",
        significant(v[0]),
        significant(v[1]),
        significant(v[2])
    )
}

/// `x` to six significant digits, trailing zeros left out: -0.40000004 (an f32 0.4) is -0.4.
fn significant(x: f64) -> String {
    if x == 0.0 || !x.is_finite() {
        return format!("{}", if x == 0.0 { 0.0 } else { x });
    }
    let decimals = (6 - x.abs().log10().floor() as i32 - 1).clamp(0, 17) as usize;
    let text = format!("{x:.decimals$}");
    if text.contains('.') {
        text.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        text
    }
}

pub(super) fn materials_table() -> String {
    // Shortest exact form, so the table's own digits come back (0.01175, not 0.0117).
    let rgb = |v: glam::Vec3| format!("{} {} {}", v.x, v.y, v.z);
    let header = ["preset", "ambient", "diffuse", "specular", "shininess"];
    let rows: Vec<[String; 5]> = material::presets()
        .iter()
        .map(|m| {
            [
                m.name.clone(),
                rgb(m.ambient),
                rgb(m.diffuse),
                rgb(m.specular),
                format!("{:.3}", m.shininess),
            ]
        })
        .collect();
    let mut widths = header.map(str::len);
    for row in &rows {
        for (width, cell) in widths.iter_mut().zip(row) {
            *width = (*width).max(cell.len());
        }
    }
    let line = |cells: [&str; 5]| {
        let [name, ambient, diffuse, specular, shininess] = cells;
        let [w0, w1, w2, w3, w4] = widths;
        format!("{name:<w0$}  {ambient:<w1$}  {diffuse:<w2$}  {specular:<w3$}  {shininess:>w4$}\n")
    };
    let mut out = line(header);
    for row in &rows {
        out.push_str(&line(row.each_ref().map(String::as_str)));
    }
    out
}

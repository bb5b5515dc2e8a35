//! The layering of `src/lib.rs` holds in the code: every module uses only modules of lower
//! layers (siblings in one layer stay apart), and the layers that must not touch the GPU, the
//! window or the disk do not name the crates that would.
//!
//! The paths a file names are read from its code (comments left out): `crate::x` and, in nested
//! files, `super::` chains that climb to the crate root.

mod common;

use std::path::Path;

/// Lowest first; a module may use the modules of the layers before its own.
const LAYERS: &[&[&str]] = &[
    &["core"],
    &["scene"],
    &["assets"],
    &["ecs"],
    &["render", "reference", "reload", "output"],
    &["report", "bench"],
    &["viewer"],
    &["cli"],
];

/// Outside crates, and the standard library's file access, that a layer must not name.
const FORBIDDEN: &[(&str, &[&str])] = &[
    (
        "core",
        &["std::fs", "wgpu::", "winit::", "tobj::", "notify::"],
    ),
    (
        "scene",
        &["std::fs", "wgpu::", "winit::", "tobj::", "notify::"],
    ),
    ("assets", &["wgpu::", "winit::", "notify::"]),
    (
        "ecs",
        &["std::fs", "wgpu::", "winit::", "tobj::", "notify::"],
    ),
    ("render", &["std::fs", "winit::", "tobj::", "notify::"]),
    (
        "reference",
        &["std::fs", "wgpu::", "winit::", "tobj::", "notify::"],
    ),
    ("reload", &["wgpu::", "winit::", "tobj::"]),
    (
        "output",
        &["wgpu::", "winit::", "tobj::", "notify::", "bevy_ecs::"],
    ),
];

fn layer_of(module: &str) -> Option<usize> {
    LAYERS.iter().position(|layer| layer.contains(&module))
}

/// The module path of a file under `src/` (`render/phong/uploads.rs` → render, phong, uploads).
fn module_path(relative: &Path) -> Vec<String> {
    let mut parts: Vec<String> = relative
        .with_extension("")
        .components()
        .map(|c| c.as_os_str().to_string_lossy().into_owned())
        .collect();
    if parts.last().is_some_and(|p| p == "mod") {
        parts.pop();
    }
    parts
}

/// The line without its `//` comment (a `//` inside a string is rare enough in this crate to
/// count as code; doc comments are comments).
fn code_of(line: &str) -> &str {
    line.split("//").next().unwrap_or("")
}

/// The top-level modules a line of code names; `depth` is how many modules deep the file is
/// (`render/phong/uploads.rs` is three).
fn named_modules(code: &str, depth: usize) -> Vec<String> {
    let mut named = Vec::new();
    let ident = |s: &str| -> String {
        s.chars()
            .take_while(|c| c.is_alphanumeric() || *c == '_')
            .collect()
    };
    for (at, _) in code.match_indices("crate::") {
        let before = code[..at].chars().last();
        if before.is_some_and(|c| c.is_alphanumeric() || c == '_' || c == ':') {
            continue;
        }
        named.push(ident(&code[at + "crate::".len()..]));
    }
    // `super::` repeated `depth` times from a file at that depth reaches the crate root.
    let climb = "super::".repeat(depth);
    if depth > 0 {
        for (at, _) in code.match_indices(&climb) {
            let rest = &code[at + climb.len()..];
            if !rest.starts_with("super::") && !code[..at].ends_with("super::") {
                named.push(ident(rest));
            }
        }
    }
    named.retain(|m| !m.is_empty());
    named
}

#[test]
fn every_module_uses_only_the_layers_below_it() {
    let src = common::repo().join("src");
    let mut violations = Vec::new();
    let mut unplaced = Vec::new();
    for file in common::files_under(&src, "rs") {
        let relative = file.strip_prefix(&src).unwrap().to_path_buf();
        let path = module_path(&relative);
        let Some(top) = path.first().cloned() else {
            continue;
        };
        if top == "lib" || top == "main" {
            continue;
        }
        let Some(own_layer) = layer_of(&top) else {
            unplaced.push(top);
            continue;
        };
        let text = std::fs::read_to_string(&file).unwrap();
        for (number, line) in text.lines().enumerate() {
            let code = code_of(line);
            for named in named_modules(code, path.len()) {
                if named == top {
                    continue;
                }
                let allowed = layer_of(&named).is_some_and(|layer| layer < own_layer);
                if !allowed {
                    violations.push(format!(
                        "src/{}:{}: `{top}` uses `{named}`, which is not below it: {}",
                        relative.display(),
                        number + 1,
                        line.trim()
                    ));
                }
            }
            for (layer, crates) in FORBIDDEN {
                if *layer != top {
                    continue;
                }
                for forbidden in crates.iter().filter(|c| code.contains(*c)) {
                    violations.push(format!(
                        "src/{}:{}: `{top}` must not use {forbidden}: {}",
                        relative.display(),
                        number + 1,
                        line.trim()
                    ));
                }
            }
        }
    }
    unplaced.dedup();
    assert!(
        unplaced.is_empty(),
        "modules with no layer in tests/layers.rs: {unplaced:?}"
    );
    assert!(violations.is_empty(), "{}", violations.join("\n"));
}

#[test]
fn lib_declares_the_modules_in_layer_order() {
    let lib = std::fs::read_to_string(common::repo().join("src/lib.rs")).unwrap();
    let declared: Vec<&str> = lib
        .lines()
        .filter_map(|line| line.trim().strip_prefix("pub mod "))
        .map(|rest| rest.trim_end_matches(';'))
        .collect();
    let layered: Vec<&str> = LAYERS
        .iter()
        .flat_map(|layer| layer.iter().copied())
        .collect();
    let mut sorted = declared.clone();
    sorted.sort_by_key(|m| layer_of(m).unwrap_or(usize::MAX));
    assert_eq!(
        declared, sorted,
        "src/lib.rs lists modules out of layer order"
    );
    let mut missing: Vec<&str> = layered
        .iter()
        .copied()
        .filter(|m| !declared.contains(m))
        .collect();
    missing.extend(declared.iter().copied().filter(|m| !layered.contains(m)));
    assert!(
        missing.is_empty(),
        "lib.rs and LAYERS disagree on {missing:?}"
    );
}

#[test]
fn the_path_reader_sees_crate_paths_and_super_chains_to_the_root() {
    assert_eq!(named_modules("use crate::render::Gpu;", 1), ["render"]);
    assert_eq!(
        named_modules("let x = crate::ecs::sync::sync_scene(w, s);", 0),
        ["ecs"]
    );
    // From render/phong/uploads.rs (three deep), `super::super::super::` is the crate root.
    assert_eq!(
        named_modules("use super::super::super::assets::x;", 3),
        ["assets"]
    );
    assert!(named_modules("use super::super::target::x;", 3).is_empty());
    assert!(named_modules("use super::PhongRenderer;", 3).is_empty());
    assert!(named_modules("use phong::render;", 0).is_empty());
    assert!(code_of("let a = 1; // crate::render").trim().ends_with(';'));
}

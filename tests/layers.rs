//! The layering of `src/lib.rs` holds in the code: every module uses only modules of lower
//! layers (siblings in one layer stay apart), and the layers that must not touch the GPU, the
//! window or the disk do not name the crates that would.
//!
//! The paths a file names are read from its syntax tree (syn): `use` trees however grouped,
//! paths in code and types, `a::b` runs in macro calls; `super::` chains counted from the
//! module they are written in, inline `mod` blocks included, and a glob at the crate root taken
//! as naming every module.

mod common;

use std::collections::{BTreeMap, BTreeSet};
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
    // The renderer reads components, never the file format.
    (
        "render",
        &["std::fs", "winit::", "tobj::", "notify::", "crate::scene::"],
    ),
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

/// One path a file names, as the compiler would resolve its start: `crate::…`, `super::…` and
/// `self::…` made absolute (`["crate", "render", "Gpu"]`; a glob ends in `*`), any other path as
/// written (`["wgpu", "Device"]`), with the line it is on.
#[derive(Debug, PartialEq)]
struct Named {
    path: Vec<String>,
    line: usize,
}

/// Every path a file's code names: `use` trees taken apart (groups, renames, globs), paths in
/// expressions, types and patterns, and `a::b` runs inside macro calls; `super` counted from
/// the module it is written in, inline `mod` blocks included. Comments are no code to syn.
fn named_paths(source: &str, module: &[String]) -> Vec<Named> {
    let file = syn::parse_file(source).unwrap_or_else(|e| panic!("{module:?}: {e}"));
    let mut reader = PathReader {
        module: module.to_vec(),
        found: Vec::new(),
    };
    syn::visit::Visit::visit_file(&mut reader, &file);
    reader.found
}

struct PathReader {
    module: Vec<String>,
    found: Vec<Named>,
}

impl PathReader {
    /// `segments` from the module being read: its start resolved, or `None` where a `super`
    /// climbs past the crate root (which the compiler refuses anyway).
    fn resolve(&self, segments: &[String]) -> Option<Vec<String>> {
        let (mut absolute, rest) = match segments.first().map(String::as_str) {
            Some("crate") => (Vec::new(), &segments[1..]),
            Some("self") => (self.module.clone(), &segments[1..]),
            Some("super") => (self.module.clone(), segments),
            _ => return Some(segments.to_vec()),
        };
        let mut rest = rest.iter().peekable();
        while rest.peek().is_some_and(|s| *s == "super") {
            absolute.pop()?;
            rest.next();
        }
        Some(
            std::iter::once("crate".to_string())
                .chain(absolute)
                .chain(rest.cloned())
                .collect(),
        )
    }

    fn note(&mut self, segments: &[String], line: usize) {
        if let Some(path) = self.resolve(segments) {
            self.found.push(Named { path, line });
        }
    }

    fn use_tree(&mut self, tree: &syn::UseTree, prefix: &mut Vec<String>) {
        match tree {
            syn::UseTree::Path(p) => {
                prefix.push(p.ident.to_string());
                self.use_tree(&p.tree, prefix);
                prefix.pop();
            }
            syn::UseTree::Name(n) => self.leaf(prefix, n.ident.to_string(), &n.ident),
            syn::UseTree::Rename(r) => self.leaf(prefix, r.ident.to_string(), &r.ident),
            syn::UseTree::Glob(g) => {
                prefix.push("*".to_string());
                self.note(prefix, g.star_token.span.start().line);
                prefix.pop();
            }
            syn::UseTree::Group(g) => {
                for tree in &g.items {
                    self.use_tree(tree, prefix);
                }
            }
        }
    }

    fn leaf(&mut self, prefix: &mut Vec<String>, name: String, at: &syn::Ident) {
        let line = at.span().start().line;
        // `use a::b::{self}` names `a::b`.
        if name == "self" {
            self.note(prefix, line);
        } else {
            prefix.push(name);
            self.note(prefix, line);
            prefix.pop();
        }
    }

    /// `a :: b :: c` runs in a macro's tokens, which syn leaves unparsed.
    fn macro_tokens(&mut self, tokens: proc_macro2::TokenStream) {
        let mut run: Vec<String> = Vec::new();
        let mut line = 0;
        let mut colons = 0;
        let tokens: Vec<_> = tokens.into_iter().collect();
        for token in tokens
            .iter()
            .chain([&proc_macro2::TokenTree::Punct(proc_macro2::Punct::new(
                ';',
                proc_macro2::Spacing::Alone,
            ))])
        {
            match token {
                proc_macro2::TokenTree::Ident(ident) if run.is_empty() || colons == 2 => {
                    if run.is_empty() {
                        line = ident.span().start().line;
                    }
                    run.push(ident.to_string());
                    colons = 0;
                    continue;
                }
                proc_macro2::TokenTree::Punct(p) if p.as_char() == ':' && !run.is_empty() => {
                    colons += 1;
                    if colons <= 2 {
                        continue;
                    }
                }
                proc_macro2::TokenTree::Group(group) => self.macro_tokens(group.stream()),
                _ => {}
            }
            if run.len() > 1 {
                self.note(&run, line);
            }
            run.clear();
            colons = 0;
            if let proc_macro2::TokenTree::Ident(ident) = token {
                line = ident.span().start().line;
                run.push(ident.to_string());
            }
        }
    }
}

impl<'ast> syn::visit::Visit<'ast> for PathReader {
    fn visit_item_mod(&mut self, item: &'ast syn::ItemMod) {
        self.module.push(item.ident.to_string());
        syn::visit::visit_item_mod(self, item);
        self.module.pop();
    }

    fn visit_item_use(&mut self, item: &'ast syn::ItemUse) {
        self.use_tree(&item.tree, &mut Vec::new());
    }

    fn visit_path(&mut self, path: &'ast syn::Path) {
        let segments: Vec<String> = path.segments.iter().map(|s| s.ident.to_string()).collect();
        if segments.len() > 1 {
            let line = path.segments[0].ident.span().start().line;
            self.note(&segments, line);
        }
        syn::visit::visit_path(self, path);
    }

    fn visit_macro(&mut self, mac: &'ast syn::Macro) {
        self.macro_tokens(mac.tokens.clone());
        syn::visit::visit_macro(self, mac);
    }
}

/// The top-level module a crate path names: `render` for `crate::render::Gpu`, `*` for a glob
/// at the crate root (which names every module), `None` for a path outside the crate.
fn top_module(path: &[String]) -> Option<&str> {
    match path {
        [first, top, ..] if first == "crate" => Some(top),
        _ => None,
    }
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
        let lines: Vec<&str> = text.lines().collect();
        let at = |line: usize| {
            format!(
                "src/{}:{line}: {}",
                relative.display(),
                lines.get(line.saturating_sub(1)).map_or("", |l| l.trim())
            )
        };
        for named in named_paths(&text, &path) {
            if let Some(used) = top_module(&named.path)
                && used != top
                && layer_of(used).is_none_or(|layer| layer >= own_layer)
            {
                violations.push(format!(
                    "{}: `{top}` uses `{used}`, which is not below it",
                    at(named.line)
                ));
            }
            let written = named.path.join("::") + "::";
            for (layer, crates) in FORBIDDEN {
                if *layer != top {
                    continue;
                }
                for forbidden in crates.iter().filter(|c| written.starts_with(*c)) {
                    violations.push(format!(
                        "{}: `{top}` must not use {forbidden}",
                        at(named.line)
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

/// The top-level modules `source` names from the file of module path `module`.
fn tops(source: &str, module: &[&str]) -> Vec<String> {
    let module: Vec<String> = module.iter().map(|m| m.to_string()).collect();
    named_paths(source, &module)
        .iter()
        .filter_map(|n| top_module(&n.path).map(str::to_string))
        .collect()
}

#[test]
fn the_path_reader_sees_crate_paths_however_they_are_spelled() {
    assert_eq!(tops("use crate::render::Gpu;", &["assets"]), ["render"]);
    assert_eq!(
        tops("fn f() { crate::ecs::sync::sync_scene(w, s); }", &["cli"]),
        ["ecs"]
    );
    // Grouped, nested and renamed.
    assert_eq!(
        tops(
            "use crate::{core::mesh, render::{Gpu as G, self}};",
            &["assets"]
        ),
        ["core", "render", "render"]
    );
    // From render/phong/uploads.rs, `super::super::super::` is the crate root.
    assert_eq!(
        tops(
            "use super::super::super::assets::x;",
            &["render", "phong", "uploads"]
        ),
        ["assets"]
    );
    assert_eq!(
        tops(
            "use super::super::target::x;",
            &["render", "phong", "uploads"]
        ),
        ["render"]
    );
    // A glob that reaches the crate root names every module.
    assert_eq!(tops("use super::super::*;", &["assets", "obj"]), ["*"]);
    assert_eq!(tops("use super::*;", &["assets", "obj"]), ["assets"]);
    // `super` counts inline modules too.
    assert_eq!(
        tops(
            "mod tests { use super::super::super::render::Gpu; }",
            &["assets", "obj"]
        ),
        ["render"]
    );
    // Inside macro calls, and as types.
    assert_eq!(
        tops(
            "fn f() { log::warn!(\"{}\", crate::viewer::CONTROLS); }",
            &["render"]
        ),
        ["viewer"]
    );
    assert_eq!(
        tops("fn f(g: &crate::render::Gpu) {}", &["assets"]),
        ["render"]
    );
    assert!(tops("use phong::render; // crate::render", &["cli"]).is_empty());
}

#[test]
fn outside_crates_are_seen_grouped_too() {
    let written: Vec<String> = named_paths("use std::{fs, io};", &[])
        .iter()
        .map(|n| n.path.join("::"))
        .collect();
    assert_eq!(written, ["std::fs", "std::io"]);
}

/// Modules that use each other, at any depth: for each path a file names, the child of the
/// deepest module the file and the path share, on the file's side, uses the child on the path's
/// side (`render::gpu_types` naming `render::phong::ShadowSlot` is `gpu_types` → `phong` within
/// `render`). A parent using its children, and a child the items of its parent, is no edge.
fn sibling_uses() -> BTreeMap<Vec<String>, BTreeSet<Vec<String>>> {
    let src = common::repo().join("src");
    let mut uses: BTreeMap<Vec<String>, BTreeSet<Vec<String>>> = BTreeMap::new();
    for file in common::files_under(&src, "rs") {
        let module = module_path(file.strip_prefix(&src).unwrap());
        if matches!(module.first().map(String::as_str), Some("lib" | "main")) {
            continue;
        }
        let text = std::fs::read_to_string(&file).unwrap();
        for named in named_paths(&text, &module) {
            let Some(target) = named.path.strip_prefix(&["crate".to_string()]) else {
                continue;
            };
            let shared = module
                .iter()
                .zip(target)
                .take_while(|(a, b)| a == b)
                .count();
            let (Some(from), Some(to)) = (module.get(shared), target.get(shared)) else {
                continue;
            };
            if to == "*" {
                continue;
            }
            let parent = &module[..shared];
            uses.entry([parent, std::slice::from_ref(from)].concat())
                .or_default()
                .insert([parent, std::slice::from_ref(to)].concat());
        }
    }
    uses
}

/// Each circle of modules that use each other, as `a → b → a`.
fn circles(uses: &BTreeMap<Vec<String>, BTreeSet<Vec<String>>>) -> Vec<String> {
    fn walk(
        at: &Vec<String>,
        uses: &BTreeMap<Vec<String>, BTreeSet<Vec<String>>>,
        trail: &mut Vec<Vec<String>>,
        done: &mut BTreeSet<Vec<String>>,
        found: &mut Vec<String>,
    ) {
        if let Some(start) = trail.iter().position(|m| m == at) {
            let names: Vec<String> = trail[start..]
                .iter()
                .chain([at])
                .map(|m| m.join("::"))
                .collect();
            found.push(names.join(" → "));
            return;
        }
        if !done.insert(at.clone()) {
            return;
        }
        trail.push(at.clone());
        for next in uses.get(at).into_iter().flatten() {
            walk(next, uses, trail, done, found);
        }
        trail.pop();
    }
    let mut found = Vec::new();
    let mut done = BTreeSet::new();
    for module in uses.keys() {
        walk(module, uses, &mut Vec::new(), &mut done, &mut found);
    }
    found
}

#[test]
fn no_modules_use_each_other_at_any_depth() {
    let found = circles(&sibling_uses());
    assert!(
        found.is_empty(),
        "modules in a circle:\n{}",
        found.join("\n")
    );
}

#[test]
fn a_circle_of_siblings_is_found() {
    let module = |m: &str| m.split("::").map(str::to_string).collect::<Vec<_>>();
    let uses = BTreeMap::from([
        (
            module("render::gpu_types"),
            BTreeSet::from([module("render::phong")]),
        ),
        (
            module("render::phong"),
            BTreeSet::from([module("render::gpu_types")]),
        ),
        (
            module("render::offscreen"),
            BTreeSet::from([module("render::phong")]),
        ),
    ]);
    assert_eq!(
        circles(&uses),
        ["render::gpu_types → render::phong → render::gpu_types"]
    );
}

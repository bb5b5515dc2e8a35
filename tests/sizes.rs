//! Every file and function in `src/` stays small enough for a reader to hold: a file at most
//! [`MAX_FILE_CODE_LINES`] lines of code (blank lines and comment lines not counted, tests
//! inside the file counted), a function at most [`MAX_FUNCTION_LINES`] lines from its
//! signature to its closing brace. Functions are found in the syntax tree (syn), methods and
//! functions nested in modules, impls and other functions included.

use std::path::{Path, PathBuf};

use syn::visit::Visit;

const MAX_FILE_CODE_LINES: usize = 600;
const MAX_FUNCTION_LINES: usize = 100;

fn source_files(folder: &Path, found: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(folder).expect("src is readable") {
        let path = entry.expect("src entry").path();
        if path.is_dir() {
            source_files(&path, found);
        } else if path.extension().is_some_and(|extension| extension == "rs") {
            found.push(path);
        }
    }
}

fn sources() -> Vec<(String, String)> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut files = Vec::new();
    source_files(&root.join("src"), &mut files);
    files.sort();
    files
        .into_iter()
        .map(|path| {
            let text = std::fs::read_to_string(&path).expect("source is UTF-8");
            let shown = path.strip_prefix(root).unwrap().display().to_string();
            (shown, text)
        })
        .collect()
}

/// Lines that hold code: not blank, not only a `//` comment (doc comments included).
fn code_lines(source: &str) -> usize {
    source
        .lines()
        .map(str::trim)
        .filter(|line| !line.is_empty() && !line.starts_with("//"))
        .count()
}

/// Each function's name and its length in lines, signature to closing brace.
struct FunctionLengths(Vec<(String, usize)>);

impl FunctionLengths {
    fn record(&mut self, signature: &syn::Signature, body: &syn::Block) {
        let first = signature.fn_token.span.start().line;
        let last = body.brace_token.span.close().end().line;
        let name = &signature.ident;
        self.0
            .push((format!("{name} (line {first})"), last - first + 1));
    }
}

impl<'ast> Visit<'ast> for FunctionLengths {
    fn visit_item_fn(&mut self, function: &'ast syn::ItemFn) {
        self.record(&function.sig, &function.block);
        syn::visit::visit_item_fn(self, function);
    }

    fn visit_impl_item_fn(&mut self, function: &'ast syn::ImplItemFn) {
        self.record(&function.sig, &function.block);
        syn::visit::visit_impl_item_fn(self, function);
    }

    fn visit_trait_item_fn(&mut self, function: &'ast syn::TraitItemFn) {
        if let Some(body) = &function.default {
            self.record(&function.sig, body);
        }
        syn::visit::visit_trait_item_fn(self, function);
    }
}

fn function_lengths(source: &str) -> Vec<(String, usize)> {
    let file = syn::parse_file(source).expect("source parses");
    let mut lengths = FunctionLengths(Vec::new());
    lengths.visit_file(&file);
    lengths.0
}

#[test]
fn no_source_file_holds_more_than_600_lines_of_code() {
    let long: Vec<String> = sources()
        .iter()
        .map(|(path, text)| (path, code_lines(text)))
        .filter(|(_, lines)| *lines > MAX_FILE_CODE_LINES)
        .map(|(path, lines)| format!("{path}: {lines} lines of code"))
        .collect();
    assert!(long.is_empty(), "files too long:\n{}", long.join("\n"));
}

#[test]
fn no_function_is_longer_than_100_lines() {
    let long: Vec<String> = sources()
        .iter()
        .flat_map(|(path, text)| {
            function_lengths(text)
                .into_iter()
                .filter(|(_, lines)| *lines > MAX_FUNCTION_LINES)
                .map(move |(function, lines)| format!("{path}: {function}: {lines} lines"))
        })
        .collect();
    assert!(long.is_empty(), "functions too long:\n{}", long.join("\n"));
}

#[test]
fn the_counters_count_what_they_say() {
    let source = "//! doc\n\nfn short() {\n    // why\n    let x = 1;\n}\n\nimpl T {\n    fn method(&self) {\n\n    }\n}\n";
    assert_eq!(code_lines(source), 7);
    assert_eq!(
        function_lengths(source),
        vec![
            ("short (line 3)".to_string(), 4),
            ("method (line 9)".to_string(), 3)
        ]
    );
}

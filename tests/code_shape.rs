//! The shape the scenario layer and the command line keep, so that a reader can hold each piece
//! at once: no function over 120 lines and no file over 900 in `crates/horde-scenario` and the
//! `horde` command (`src/`). Functions are found by parsing each file (with `syn`), not by
//! counting braces, so the test names each offender with its file and line.

mod common;

use std::path::{Path, PathBuf};

use common::root;
use syn::spanned::Spanned;
use syn::visit::Visit;

const MAX_FUNCTION_LINES: usize = 120;
const MAX_FILE_LINES: usize = 900;

/// The folders held to the shape.
const FOLDERS: [&str; 2] = ["crates/horde-scenario/src", "src"];

fn rust_files(dir: &Path, files: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            rust_files(&path, files);
        } else if path.extension().is_some_and(|e| e == "rs") {
            files.push(path);
        }
    }
}

/// Every function (free, in an `impl` or a trait's default body) longer than the limit.
struct LongFunctions {
    found: Vec<(String, usize, usize)>,
}

impl LongFunctions {
    fn check(&mut self, name: String, span: proc_macro2::Span) {
        let lines = span.end().line - span.start().line + 1;
        if lines > MAX_FUNCTION_LINES {
            self.found.push((name, span.start().line, lines));
        }
    }
}

impl<'ast> Visit<'ast> for LongFunctions {
    fn visit_item_fn(&mut self, f: &'ast syn::ItemFn) {
        self.check(f.sig.ident.to_string(), f.span());
        syn::visit::visit_item_fn(self, f);
    }

    fn visit_impl_item_fn(&mut self, f: &'ast syn::ImplItemFn) {
        self.check(f.sig.ident.to_string(), f.span());
        syn::visit::visit_impl_item_fn(self, f);
    }

    fn visit_trait_item_fn(&mut self, f: &'ast syn::TraitItemFn) {
        if f.default.is_some() {
            self.check(f.sig.ident.to_string(), f.span());
        }
        syn::visit::visit_trait_item_fn(self, f);
    }
}

fn files() -> Vec<PathBuf> {
    let mut files = Vec::new();
    for folder in FOLDERS {
        rust_files(&root().join(folder), &mut files);
    }
    files.sort();
    assert!(
        files.len() > 10,
        "the folders hold the scenario crate and the command"
    );
    files
}

#[test]
fn no_function_in_the_scenario_crate_or_the_command_is_over_120_lines() {
    let mut offenders = Vec::new();
    for path in files() {
        let text = std::fs::read_to_string(&path).unwrap();
        let file = syn::parse_file(&text)
            .unwrap_or_else(|e| panic!("{}: does not parse: {e}", path.display()));
        let mut long = LongFunctions { found: Vec::new() };
        long.visit_file(&file);
        let rel = path.strip_prefix(root()).unwrap().display().to_string();
        offenders.extend(
            long.found
                .into_iter()
                .map(|(name, line, lines)| format!("{rel}:{line}: `{name}` is {lines} lines")),
        );
    }
    assert!(
        offenders.is_empty(),
        "functions over {MAX_FUNCTION_LINES} lines:\n{}",
        offenders.join("\n")
    );
}

#[test]
fn no_file_in_the_scenario_crate_or_the_command_is_over_900_lines() {
    let offenders: Vec<String> = files()
        .into_iter()
        .filter_map(|path| {
            let lines = std::fs::read_to_string(&path).unwrap().lines().count();
            (lines > MAX_FILE_LINES).then(|| {
                let rel = path.strip_prefix(root()).unwrap().display().to_string();
                format!("{rel}: {lines} lines")
            })
        })
        .collect();
    assert!(
        offenders.is_empty(),
        "files over {MAX_FILE_LINES} lines:\n{}",
        offenders.join("\n")
    );
}

/// The visitor sees what it must: a long function in an `impl` is found, a short one is not.
#[test]
fn the_visitor_finds_a_long_method() {
    let body = "let x = 1;\n".repeat(MAX_FUNCTION_LINES);
    let text = format!("struct S;\nimpl S {{\n fn long() {{\n{body}}}\n fn short() {{}}\n}}\n");
    let mut long = LongFunctions { found: Vec::new() };
    long.visit_file(&syn::parse_file(&text).unwrap());
    assert_eq!(long.found.len(), 1);
    assert_eq!(long.found[0].0, "long");
    assert_eq!(long.found[0].1, 3);
}

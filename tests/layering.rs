//! The top-level modules of src/ import each other without a cycle: the
//! graph of `crate::NAME` paths (and `use crate::{A, B}` groups) between
//! src/NAME.rs / src/NAME/ is acyclic. Comments do not count as imports.

use std::collections::{BTreeMap, BTreeSet};
use std::fs;
use std::path::{Path, PathBuf};

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            rust_files(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

fn strip_comments(text: &str) -> String {
    text.lines()
        .map(|l| l.split("//").next().unwrap_or(""))
        .collect::<Vec<_>>()
        .join("\n")
}

/// Names that follow `crate::`, and the first names of each `use crate::{…}` group.
fn imported(text: &str) -> BTreeSet<String> {
    let mut names = BTreeSet::new();
    let ident = |s: &str| -> String {
        s.chars()
            .take_while(|c| c.is_alphanumeric() || *c == '_')
            .collect()
    };
    for (i, _) in text.match_indices("crate::") {
        let rest = &text[i + 7..];
        if let Some(group) = rest.strip_prefix('{') {
            let end = group.find(';').unwrap_or(group.len());
            let mut depth = 0;
            let mut start = true;
            for (k, c) in group[..end].char_indices() {
                match c {
                    '{' => depth += 1,
                    '}' => depth -= 1,
                    ',' if depth == 0 => start = true,
                    c if start && (c.is_alphanumeric() || c == '_') => {
                        names.insert(ident(&group[k..]));
                        start = false;
                    }
                    _ => {}
                }
            }
        } else {
            names.insert(ident(rest));
        }
    }
    names
}

fn graph() -> BTreeMap<String, BTreeSet<String>> {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut modules: BTreeMap<String, Vec<PathBuf>> = BTreeMap::new();
    for entry in fs::read_dir(&src).unwrap() {
        let path = entry.unwrap().path();
        let name = path.file_stem().unwrap().to_string_lossy().to_string();
        if name == "lib" || name == "main" || name == "bin" {
            continue;
        }
        let mut files = Vec::new();
        if path.is_dir() {
            rust_files(&path, &mut files);
        } else if path.extension().is_some_and(|e| e == "rs") {
            files.push(path);
        }
        modules.insert(name, files);
    }
    let names: BTreeSet<String> = modules.keys().cloned().collect();
    modules
        .iter()
        .map(|(m, files)| {
            let mut edges = BTreeSet::new();
            for f in files {
                let text = strip_comments(&fs::read_to_string(f).unwrap());
                for n in imported(&text) {
                    if n != *m && names.contains(&n) {
                        edges.insert(n);
                    }
                }
            }
            (m.clone(), edges)
        })
        .collect()
}

/// A cycle through `start`, if there is one (depth-first search).
fn cycle(graph: &BTreeMap<String, BTreeSet<String>>, start: &str) -> Option<Vec<String>> {
    fn visit(
        graph: &BTreeMap<String, BTreeSet<String>>,
        node: &str,
        start: &str,
        path: &mut Vec<String>,
        seen: &mut BTreeSet<String>,
    ) -> bool {
        for next in &graph[node] {
            if next == start {
                return true;
            }
            if seen.insert(next.clone()) {
                path.push(next.clone());
                if visit(graph, next, start, path, seen) {
                    return true;
                }
                path.pop();
            }
        }
        false
    }
    let mut path = vec![start.to_string()];
    let mut seen = BTreeSet::new();
    visit(graph, start, start, &mut path, &mut seen).then_some(path)
}

#[test]
fn top_level_modules_import_without_a_cycle() {
    let g = graph();
    assert!(g.len() > 10, "read the modules of src/: {:?}", g.keys());
    for m in g.keys() {
        if let Some(c) = cycle(&g, m) {
            panic!("import cycle: {} -> {m}", c.join(" -> "));
        }
    }
}

#[test]
fn the_reader_sees_imports_and_groups() {
    let text = "use crate::optim::{self, Settings};\nuse crate::{error::Result, shape::Shape};\nlet x = crate::io::read(p);";
    let names = imported(text);
    for n in ["optim", "error", "shape", "io"] {
        assert!(names.contains(n), "{n} in {names:?}");
    }
    // A cycle is found when one exists.
    let mut g = BTreeMap::new();
    g.insert("a".to_string(), BTreeSet::from(["b".to_string()]));
    g.insert("b".to_string(), BTreeSet::from(["a".to_string()]));
    assert!(cycle(&g, "a").is_some());
}

/// The layers of src/, lowest first: a module may import only modules of a
/// lower layer. Reading top-down: the command line, the batch and the
/// designer's server, the applications, the report, runs and channels, the
/// validated problem, the simulation, the models, and below them the
/// solver, the schema and the numerical pieces.
const LAYERS: [&[&str]; 15] = [
    &["scalar", "error", "optim", "signal", "cancel"],
    &[
        "io",
        "output",
        "expr",
        "numeric",
        "integrate",
        "gait",
        "friction",
    ],
    // Force-plate files (C3D, .mot) read for loads and the batch.
    &["recording"],
    &["load", "shape"],
    &["geometry", "spec"],
    &["plate"],
    &["model", "inspect", "export"],
    // The uncertain inputs sit beside the simulation: they change a run's
    // setup, plate and shape, and the validated problem holds them.
    &["simulate", "uncertainty"],
    &["problem"],
    &["trajectory"],
    &["report"],
    &["design", "fit", "ride", "examples"],
    // The reproduction's cross-validation calibrates with `fit`.
    &["reproduce"],
    // The batch and the designer's server are front ends the command line starts.
    &["batch", "serve"],
    &["cli"],
];

#[test]
fn every_module_imports_only_modules_below_it() {
    let g = graph();
    let layer = |m: &str| LAYERS.iter().position(|l| l.contains(&m));
    for (m, edges) in &g {
        let Some(own) = layer(m) else {
            panic!("module {m} is in no layer of tests/layering.rs: place it");
        };
        for n in edges {
            let other = layer(n).unwrap_or(usize::MAX);
            assert!(
                other < own,
                "{m} (layer {own}) imports {n} (layer {other}): imports must point down"
            );
        }
    }
}

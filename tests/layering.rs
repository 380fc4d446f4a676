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

// Files inside a module: the same rule one level down. Inside each folder
// of src/ (a module with files), the files import each other one way:
// `super::…`, `self::…`, `crate::module::file::…` and, in a module's root
// file, `child::…` paths, resolved to the file that defines what they
// name, draw a graph between the folder's files (a subfolder counts as one
// node; its root file as `mod.rs`) that has no circle.
//
// The root file counts like any other. It is the module's face: it
// declares the files, re-exports what they define (a re-export the root
// does not use itself draws no arrow) and may hold code that uses them.
// What the files use lives in a file of its own that they import, not in
// the root: a root that both defines what a file uses and uses that file
// (a `pub use child::X` it uses, a `child::f()` call) is a circle.

/// Rust source as tokens: identifiers, `::` and single punctuation
/// characters, with comments, string and character literals and lifetimes
/// left out, so a path in a string or a doc comment is no import.
fn tokens(text: &str) -> Vec<String> {
    let c: Vec<char> = text.chars().collect();
    let ident = |ch: char| ch.is_alphanumeric() || ch == '_';
    let mut out = Vec::new();
    let mut i = 0;
    while i < c.len() {
        let next = c.get(i + 1).copied();
        match c[i] {
            '/' if next == Some('/') => {
                while i < c.len() && c[i] != '\n' {
                    i += 1;
                }
            }
            '/' if next == Some('*') => {
                let mut depth = 0;
                while i < c.len() {
                    if c[i] == '/' && c.get(i + 1) == Some(&'*') {
                        depth += 1;
                        i += 2;
                    } else if c[i] == '*' && c.get(i + 1) == Some(&'/') {
                        depth -= 1;
                        i += 2;
                        if depth == 0 {
                            break;
                        }
                    } else {
                        i += 1;
                    }
                }
            }
            '"' => {
                i += 1;
                while i < c.len() && c[i] != '"' {
                    i += if c[i] == '\\' { 2 } else { 1 };
                }
                i += 1;
            }
            '\'' if next == Some('\\') => {
                i += 3;
                while i < c.len() && c[i] != '\'' {
                    i += 1;
                }
                i += 1;
            }
            '\'' if c.get(i + 2) == Some(&'\'') => i += 3,
            // A lifetime or a label: the quote and its name.
            '\'' => {
                i += 1;
                while i < c.len() && ident(c[i]) {
                    i += 1;
                }
            }
            ':' if next == Some(':') => {
                out.push("::".to_string());
                i += 2;
            }
            ch if ident(ch) => {
                let start = i;
                while i < c.len() && ident(c[i]) {
                    i += 1;
                }
                let word: String = c[start..i].iter().collect();
                if (word == "r" || word == "br") && matches!(c.get(i), Some('#' | '"')) {
                    i = after_raw_string(&c, i).unwrap_or(i);
                    if c.get(i) == Some(&'#') {
                        i += 1; // a raw identifier, r#name: the name follows
                    }
                    continue;
                }
                out.push(word);
            }
            ch if ch.is_whitespace() => i += 1,
            ch => {
                out.push(ch.to_string());
                i += 1;
            }
        }
    }
    out
}

/// Past the end of the raw string whose hashes start at `i`, if one does.
fn after_raw_string(c: &[char], mut i: usize) -> Option<usize> {
    let hashes = c[i..].iter().take_while(|&&ch| ch == '#').count();
    i += hashes;
    if c.get(i) != Some(&'"') {
        return None;
    }
    i += 1;
    while i < c.len() {
        if c[i] == '"'
            && c[i + 1..]
                .iter()
                .take(hashes)
                .filter(|&&h| h == '#')
                .count()
                == hashes
        {
            return Some(i + 1 + hashes);
        }
        i += 1;
    }
    Some(i)
}

fn is_ident(s: &str) -> bool {
    s.chars()
        .next()
        .is_some_and(|c| c.is_alphabetic() || c == '_')
}

/// The paths of a (possibly grouped) path that starts at `t[j]`, each as its
/// segments; the index past it.
fn path_tree(
    t: &[String],
    mut j: usize,
    mut prefix: Vec<String>,
    out: &mut Vec<Vec<String>>,
) -> usize {
    loop {
        match t.get(j).map(String::as_str) {
            Some("{") => {
                j += 1;
                loop {
                    match t.get(j).map(String::as_str) {
                        None => return j,
                        Some("}") => return j + 1,
                        Some(s) if is_ident(s) || s == "{" || s == "*" => {
                            j = path_tree(t, j, prefix.clone(), out)
                        }
                        Some(_) => j += 1,
                    }
                }
            }
            Some("*") => {
                prefix.push("*".to_string());
                out.push(prefix);
                return j + 1;
            }
            Some(s) if is_ident(s) => {
                prefix.push(s.to_string());
                j += 1;
                if t.get(j).map(String::as_str) == Some("::") {
                    j += 1;
                    continue;
                }
                if t.get(j).map(String::as_str) == Some("as") {
                    j += 2;
                }
                out.push(prefix);
                return j;
            }
            _ => {
                out.push(prefix);
                return j;
            }
        }
    }
}

/// One Rust file as the graph sees it: its module path (src/design/problem.rs
/// is `design::problem`, src/design/mod.rs is `design`), the names it
/// defines at its top level, and the paths it names.
struct SourceFile {
    module: Vec<String>,
    defines: BTreeSet<String>,
    /// What its `pub use` items hand on: each name, with the path it names.
    hands_on: BTreeMap<String, Vec<String>>,
    /// Each named path as absolute segments (from the crate root).
    paths: Vec<Vec<String>>,
}

const ITEM_KEYWORDS: [&str; 8] = [
    "fn", "struct", "enum", "const", "static", "type", "trait", "union",
];

fn source_file(module: Vec<String>, text: &str) -> SourceFile {
    let t = tokens(text);
    let tok = |k: usize| t.get(k).map(String::as_str).unwrap_or("");
    let children: BTreeSet<&str> = (0..t.len())
        .filter(|&k| tok(k) == "mod" && tok(k + 2) == ";")
        .map(|k| tok(k + 1))
        .collect();
    let mut defines = BTreeSet::new();
    let mut paths = Vec::new();
    let mut depth = 0usize;
    // Inline modules (`mod tests { … }`) open at a brace depth.
    let mut inline: Vec<(String, usize)> = Vec::new();
    // A `pub use` re-export: its leaves, kept only if the file uses them.
    let mut reexports: Vec<Vec<String>> = Vec::new();
    let mut in_pub_use = false;
    let mut k = 0;
    while k < t.len() {
        match tok(k) {
            "{" => {
                if tok(k.wrapping_sub(2)) == "mod" && is_ident(tok(k - 1)) {
                    inline.push((tok(k - 1).to_string(), depth));
                }
                depth += 1;
            }
            "}" => {
                depth = depth.saturating_sub(1);
                if inline.last().is_some_and(|(_, d)| *d == depth) {
                    inline.pop();
                }
            }
            ";" => in_pub_use = false,
            "use" => in_pub_use = tok(k.wrapping_sub(1)) == "pub" || tok(k.wrapping_sub(1)) == ")",
            s if depth == 0 && ITEM_KEYWORDS.contains(&s) && is_ident(tok(k + 1)) => {
                defines.insert(tok(k + 1).to_string());
            }
            _ => {}
        }
        let first = tok(k);
        let starts_path = tok(k + 1) == "::"
            && tok(k.wrapping_sub(1)) != "::"
            && (["crate", "super", "self"].contains(&first)
                || (inline.is_empty() && children.contains(first)));
        if !starts_path {
            k += 1;
            continue;
        }
        let mut here = module.clone();
        here.extend(inline.iter().map(|(name, _)| name.clone()));
        let mut found = Vec::new();
        k = path_tree(&t, k, Vec::new(), &mut found);
        for path in found {
            let Some(abs) = absolute(&here, &path) else {
                continue;
            };
            if in_pub_use {
                reexports.push(abs);
            } else {
                paths.push(abs);
            }
        }
    }
    // A re-export the file itself does not use is the module's face, not
    // a dependency of the file.
    let used = |name: &str| {
        let in_uses = reexports
            .iter()
            .filter(|p| p.last().is_some_and(|l| l == name))
            .count();
        t.iter().filter(|w| *w == name).count() > in_uses
    };
    paths.extend(
        reexports
            .iter()
            .filter(|p| p.last().is_some_and(|l| used(l)))
            .cloned(),
    );
    let hands_on = reexports
        .into_iter()
        .filter_map(|p| Some((p.last()?.clone(), p)))
        .collect();
    SourceFile {
        module,
        defines,
        hands_on,
        paths,
    }
}

/// A path's segments from the crate root, seen from the module `here`.
fn absolute(here: &[String], path: &[String]) -> Option<Vec<String>> {
    let supers = path.iter().take_while(|s| *s == "super").count();
    let mut abs = match path.first()?.as_str() {
        "crate" => return Some(path[1..].to_vec()),
        "self" => here.to_vec(),
        "super" => here.get(..here.len().checked_sub(supers)?)?.to_vec(),
        _ => {
            let mut abs = here.to_vec();
            abs.extend(path.iter().cloned());
            return Some(abs);
        }
    };
    let skip = if supers > 0 { supers } else { 1 };
    abs.extend(path[skip..].iter().cloned());
    Some(abs)
}

/// The module of the file that `abs` names: the longest run of its segments
/// that is a module, then, when the next segment is an item that module
/// hands on (`pub use`), the file of what it hands on; when it is an item
/// the module does not define, the child file that defines it (a glob).
fn file_of(abs: &[String], files: &BTreeMap<Vec<String>, &SourceFile>) -> Vec<String> {
    file_within(abs, files, 8)
}

fn file_within(
    abs: &[String],
    files: &BTreeMap<Vec<String>, &SourceFile>,
    hops: usize,
) -> Vec<String> {
    let mut module: Vec<String> = Vec::new();
    let mut item = None;
    for segment in abs {
        let mut longer = module.clone();
        longer.push(segment.clone());
        if files.keys().any(|m| m.starts_with(&longer)) {
            module = longer;
        } else {
            item = Some(segment);
            break;
        }
    }
    let Some(name) = item else { return module };
    let file = files.get(&module);
    if let Some(handed) = file.and_then(|f| f.hands_on.get(name)) {
        if hops > 0 && handed != abs {
            return file_within(handed, files, hops - 1);
        }
    }
    if file.is_some_and(|f| f.defines.contains(name)) {
        return module;
    }
    files
        .iter()
        .find(|(m, f)| {
            m.len() == module.len() + 1 && m.starts_with(&module) && f.defines.contains(name)
        })
        .map(|(m, _)| m.clone())
        .unwrap_or(module)
}

/// Per module with files (`design`, `design::tolerance`, …), the graph
/// between its nodes: each child file or subfolder by its name, its root
/// file as `mod.rs`.
fn file_graphs(sources: &[SourceFile]) -> BTreeMap<String, BTreeMap<String, BTreeSet<String>>> {
    let files: BTreeMap<Vec<String>, &SourceFile> =
        sources.iter().map(|s| (s.module.clone(), s)).collect();
    let node = |module: &[String], depth: usize| {
        module
            .get(depth)
            .cloned()
            .unwrap_or_else(|| "mod.rs".to_string())
    };
    let mut graphs: BTreeMap<String, BTreeMap<String, BTreeSet<String>>> = BTreeMap::new();
    // Every module with files, and every one of its nodes, has an entry.
    for s in sources {
        for depth in 1..s.module.len() {
            let graph = graphs.entry(s.module[..depth].join("::")).or_default();
            graph.entry(node(&s.module, depth)).or_default();
            graph.entry("mod.rs".to_string()).or_default();
        }
    }
    for s in sources {
        for abs in &s.paths {
            let target = file_of(abs, &files);
            let common = s
                .module
                .iter()
                .zip(&target)
                .take_while(|(a, b)| a == b)
                .count();
            if common == 0 || target == s.module {
                continue; // between top-level modules, or within one file
            }
            let (from, to) = (node(&s.module, common), node(&target, common));
            if from != to {
                let graph = graphs.entry(s.module[..common].join("::")).or_default();
                graph.entry(to.clone()).or_default();
                graph.entry(from).or_default().insert(to);
            }
        }
    }
    graphs
}

fn crate_sources() -> Vec<SourceFile> {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = Vec::new();
    rust_files(&src, &mut files);
    files
        .iter()
        .filter_map(|path| {
            let relative = path.strip_prefix(&src).unwrap().with_extension("");
            let mut module: Vec<String> = relative
                .components()
                .map(|c| c.as_os_str().to_string_lossy().to_string())
                .collect();
            if module == ["lib"] || module.first().is_some_and(|m| m == "bin") {
                return None;
            }
            if module.last().is_some_and(|m| m == "mod") {
                module.pop();
            }
            Some(source_file(module, &fs::read_to_string(path).unwrap()))
        })
        .collect()
}

/// The circles of a graph: each set of nodes that reach each other (a
/// strongly connected component of more than one node), with its arrows.
fn circles(graph: &BTreeMap<String, BTreeSet<String>>) -> Vec<String> {
    let reach = |from: &str| {
        let mut seen = BTreeSet::new();
        let mut todo = vec![from.to_string()];
        while let Some(n) = todo.pop() {
            for next in &graph[&n] {
                if seen.insert(next.clone()) {
                    todo.push(next.clone());
                }
            }
        }
        seen
    };
    let reached: BTreeMap<&String, BTreeSet<String>> =
        graph.keys().map(|n| (n, reach(n))).collect();
    let mut placed = BTreeSet::new();
    let mut found = Vec::new();
    for (node, from_node) in &reached {
        if placed.contains(*node) || !from_node.contains(*node) {
            continue;
        }
        let members: BTreeSet<&String> = from_node
            .iter()
            .filter(|m| reached[m].contains(*node))
            .collect();
        let arrows: Vec<String> = members
            .iter()
            .flat_map(|m| {
                graph[*m]
                    .iter()
                    .filter(|n| members.contains(n))
                    .map(move |n| format!("{m} -> {n}"))
            })
            .collect();
        placed.extend(members.iter().map(|m| (*m).clone()));
        found.push(arrows.join(", "));
    }
    found
}

#[test]
fn files_inside_each_module_import_one_way() {
    let graphs = file_graphs(&crate_sources());
    for module in [
        "batch",
        "design",
        "design::tolerance",
        "report",
        "serve",
        "optim",
        "shape",
    ] {
        assert!(
            graphs.contains_key(module),
            "read the files of {module}: {:?}",
            graphs.keys()
        );
    }
    let failures: Vec<String> = graphs
        .iter()
        .flat_map(|(module, graph)| {
            circles(graph)
                .into_iter()
                .map(move |c| format!("{module}: {c}"))
        })
        .collect();
    assert!(
        failures.is_empty(),
        "import circles between files (a root file's arrows count: move what its \
         files use out of mod.rs into a file they import):\n{}",
        failures.join("\n")
    );
}

#[test]
fn the_file_reader_resolves_paths_to_files() {
    let root = "mod b; mod c; mod d;\npub use b::B;\npub use d::Face;\n\
        fn f() -> B { c::g(); B }\n";
    let b = "use super::c::{self, G as H};\n// use super::d::X;\n\
        const S: &str = \"super::d::X\"; const R: &str = r#\"super::d::Y\"#;\n\
        pub struct B<'a>(&'a str);\n";
    let c = "pub fn g() {}\npub struct G;\n#[cfg(test)]\nmod tests {\n    use super::*;\n}\n";
    let d = "pub struct Face; fn h() { let _ = crate::a::G; }\n";
    let sources = vec![
        source_file(vec!["a".into()], root),
        source_file(vec!["a".into(), "b".into()], b),
        source_file(vec!["a".into(), "c".into()], c),
        source_file(vec!["a".into(), "d".into()], d),
    ];
    let graphs = file_graphs(&sources);
    let a = &graphs["a"];
    let edges = |n: &str| a[n].iter().map(String::as_str).collect::<Vec<_>>();
    // mod.rs uses B (re-exported and used) and calls c; Face it only re-exports.
    assert_eq!(edges("mod.rs"), ["b", "c"]);
    // b takes c (in a group with an alias); the comment and strings name no d.
    assert_eq!(edges("b"), ["c"]);
    // c's test module's `super::*` is c itself.
    assert!(edges("c").is_empty());
    // crate::a::G is defined by c, not by the root that does not define it.
    assert_eq!(edges("d"), ["c"]);
    assert!(circles(a).is_empty());
    // A circle is found when one exists.
    let e = "use super::b::B;\npub fn e() {}\n";
    let back = "pub struct B; fn k() { super::e::e(); }\n";
    let sources = vec![
        source_file(vec!["x".into(), "e".into()], e),
        source_file(vec!["x".into(), "b".into()], back),
    ];
    assert_eq!(circles(&file_graphs(&sources)["x"]).len(), 1);
    // A root that defines what a file uses and uses that file is a circle
    // too; a root that only re-exports the file is its face, no circle.
    let file = "use super::Shared;\npub fn g() -> Shared { Shared }\n";
    let graph = |root: &str| {
        let sources = vec![
            source_file(vec!["y".into()], root),
            source_file(vec!["y".into(), "f".into()], file),
        ];
        circles(&file_graphs(&sources)["y"])
    };
    let uses = "mod f;\npub struct Shared;\npub fn run() { f::g(); }\n";
    assert_eq!(graph(uses), ["f -> mod.rs, mod.rs -> f"]);
    let face = "mod f;\npub use f::g;\npub struct Shared;\n";
    assert!(graph(face).is_empty());
}

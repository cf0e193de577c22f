//! The crate's modules depend on each other one way: among the modules of each parent (the
//! crate's top-level modules, `io`'s readers, `metrics`' measures, …) no two reach each other
//! through `crate::` or `super::` paths. Read from the sources: every `use` tree and every path
//! in code, re-exports followed to the module that defines the item, test-only code
//! (`#[cfg(test)]` items and modules) left out, since tests may reach anything.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

type ModPath = Vec<String>;

/// A source file of the crate: its module path and its text without comments or test code.
struct Source {
    module: ModPath,
    file: PathBuf,
    code: String,
}

fn module_of(src: &Path, file: &Path) -> ModPath {
    let rel = file.strip_prefix(src).unwrap();
    let mut parts: Vec<String> = rel.iter().map(|s| s.to_string_lossy().into_owned()).collect();
    let last = parts.pop().unwrap();
    let stem = last.trim_end_matches(".rs");
    if stem != "mod" && stem != "lib" {
        parts.push(stem.to_owned());
    }
    parts
}

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            rust_files(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

/// The text of `text` without comments, string literals, and the items under `#[cfg(test)]`;
/// the names of the file modules declared under `#[cfg(test)]` go to `test_mods`.
fn production_code(text: &str, test_mods: &mut Vec<String>) -> String {
    // Comments and strings first, so that braces in them do not count.
    let mut clean = String::with_capacity(text.len());
    let b = text.as_bytes();
    let mut i = 0;
    while i < b.len() {
        if b[i..].starts_with(b"//") {
            while i < b.len() && b[i] != b'\n' {
                i += 1;
            }
        } else if b[i..].starts_with(b"/*") {
            i += 2;
            while i < b.len() && !b[i..].starts_with(b"*/") {
                i += 1;
            }
            i += 2;
        } else if b[i] == b'"' {
            i += 1;
            while i < b.len() && b[i] != b'"' {
                i += if b[i] == b'\\' { 2 } else { 1 };
            }
            i += 1;
            clean.push_str("\"\"");
        } else if b[i] == b'\'' && i + 2 < b.len() && (b[i + 2] == b'\'' || b[i + 1] == b'\\') {
            // A char literal ('{', '\n'); lifetimes ('a) have no closing quote.
            let end = b[i + 1..].iter().position(|&c| c == b'\'').map_or(b.len(), |p| i + 2 + p);
            i = end;
            clean.push_str("' '");
        } else {
            clean.push(b[i] as char);
            i += 1;
        }
    }
    let mut out = String::with_capacity(clean.len());
    let mut rest = clean.as_str();
    while let Some(at) = rest.find("#[cfg(test)]") {
        out.push_str(&rest[..at]);
        let mut item = &rest[at + "#[cfg(test)]".len()..];
        // Further attributes of the same item.
        loop {
            let t = item.trim_start();
            if t.starts_with("#[") {
                item = &t[t.find(']').unwrap() + 1..];
            } else {
                item = t;
                break;
            }
        }
        if let Some(decl) = item.strip_prefix("mod ").or_else(|| item.strip_prefix("pub(crate) mod "))
            && let Some(semi) = decl.find(';')
            && !decl[..semi].contains('{')
        {
            test_mods.push(decl[..semi].trim().to_owned());
            rest = &decl[semi + 1..];
            continue;
        }
        // Skip the item: to its `;` when it has no body, else to the brace closing its body.
        let mut depth = 0usize;
        let mut end = item.len();
        for (k, c) in item.char_indices() {
            match c {
                '{' => depth += 1,
                '}' => {
                    depth -= 1;
                    if depth == 0 {
                        end = k + 1;
                        break;
                    }
                }
                ';' if depth == 0 => {
                    end = k + 1;
                    break;
                }
                _ => {}
            }
        }
        rest = &item[end..];
    }
    out.push_str(rest);
    out
}

fn sources() -> Vec<Source> {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = Vec::new();
    rust_files(&src, &mut files);
    files.sort();
    let mut all = Vec::new();
    let mut test_mods: BTreeSet<ModPath> = BTreeSet::new();
    for file in files {
        let module = module_of(&src, &file);
        let mut tests = Vec::new();
        let code = production_code(&std::fs::read_to_string(&file).unwrap(), &mut tests);
        for t in tests {
            let mut m = module.clone();
            m.push(t);
            test_mods.insert(m);
        }
        all.push(Source { module, file, code });
    }
    // Files inside test modules are test code too.
    all.retain(|s| !test_mods.iter().any(|t| s.module.starts_with(t)));
    all
}

fn is_ident(c: char) -> bool {
    c.is_ascii_alphanumeric() || c == '_'
}

/// The paths of a `use` tree or a code path starting at `s` (just after `crate::`, `super::`
/// or `self::`), as segment lists.
fn paths_at(s: &str, prefix: &[String], out: &mut Vec<ModPath>) -> usize {
    let mut path = prefix.to_vec();
    let mut i = 0;
    let b = s.as_bytes();
    loop {
        while i < b.len() && (b[i] as char).is_whitespace() {
            i += 1;
        }
        if i < b.len() && b[i] == b'{' {
            i += 1;
            loop {
                while i < b.len() && (b[i] as char).is_whitespace() || i < b.len() && b[i] == b',' {
                    i += 1;
                }
                if i >= b.len() || b[i] == b'}' {
                    return i + 1;
                }
                i += paths_at(&s[i..], &path, out);
            }
        }
        let start = i;
        while i < b.len() && is_ident(b[i] as char) {
            i += 1;
        }
        if i > start {
            path.push(s[start..i].to_owned());
        }
        if s[i..].starts_with("::") {
            i += 2;
            continue;
        }
        // ` as alias` and the rest of the expression do not matter.
        while s[i..].starts_with(" as ") {
            i += 4;
            while i < b.len() && is_ident(b[i] as char) {
                i += 1;
            }
        }
        out.push(path);
        return i;
    }
}

/// Every path a source names through `crate::`, `super::` or `self::`, made absolute.
fn named_paths(source: &Source) -> Vec<ModPath> {
    let mut out = Vec::new();
    let code = &source.code;
    for (at, _) in code.match_indices("crate::") {
        if at > 0 && is_ident(code[..at].chars().last().unwrap()) {
            continue; // `$crate::` or an identifier ending in `crate`
        }
        paths_at(&code[at + "crate::".len()..], &[], &mut out);
    }
    // `super::` and `self::` relative to the file's module.
    let here = &source.module;
    let mut at = 0;
    while let Some(k) = code[at..].find('s') {
        let i = at + k;
        at = i + 1;
        if i > 0 && is_ident(code[..i].chars().last().unwrap()) {
            continue;
        }
        let mut base = here.clone();
        let mut j = i;
        let mut relative = false;
        loop {
            if code[j..].starts_with("super::") {
                base.pop();
                j += "super::".len();
                relative = true;
            } else if code[j..].starts_with("self::") {
                j += "self::".len();
                relative = true;
            } else {
                break;
            }
        }
        if relative {
            paths_at(&code[j..], &base, &mut out);
            at = j;
        }
    }
    out
}

/// The re-exports of each module: (module, name) → the path it stands for.
fn re_exports(sources: &[Source]) -> BTreeMap<(ModPath, String), ModPath> {
    let mut map = BTreeMap::new();
    for s in sources {
        for line_start in s
            .code
            .match_indices("pub use ")
            .map(|(i, _)| i + "pub use ".len())
            .chain(s.code.match_indices("pub(crate) use ").map(|(i, _)| i + "pub(crate) use ".len()))
        {
            let rest = &s.code[line_start..];
            let mut paths = Vec::new();
            let (base, skip) = if let Some(r) = rest.strip_prefix("crate::") {
                (Vec::new(), rest.len() - r.len())
            } else if rest.starts_with("super::") || rest.starts_with("self::") {
                let mut base = s.module.clone();
                let mut r = rest;
                loop {
                    if let Some(x) = r.strip_prefix("super::") {
                        base.pop();
                        r = x;
                    } else if let Some(x) = r.strip_prefix("self::") {
                        r = x;
                    } else {
                        break;
                    }
                }
                (base, rest.len() - r.len())
            } else {
                // A child module's item: `pub use child::Name`.
                (s.module.clone(), 0)
            };
            paths_at(&rest[skip..], &base, &mut paths);
            for p in paths {
                if let Some(name) = p.last() {
                    map.insert((s.module.clone(), name.clone()), p.clone());
                }
            }
        }
    }
    map
}

/// The module a path lives in: its longest prefix that is a module, with re-exports followed.
fn resolve(
    path: &ModPath,
    modules: &BTreeSet<ModPath>,
    exports: &BTreeMap<(ModPath, String), ModPath>,
) -> ModPath {
    let mut path = path.clone();
    for _ in 0..8 {
        let k = (0..=path.len()).rev().find(|&k| modules.contains(&path[..k].to_vec())).unwrap_or(0);
        let module = path[..k].to_vec();
        match path.get(k).and_then(|name| exports.get(&(module.clone(), name.clone()))) {
            Some(target) if *target != path[..=k] => {
                let mut next = target.clone();
                next.extend_from_slice(&path[k + 1..]);
                path = next;
            }
            _ => return module,
        }
    }
    path
}

/// Module dependencies between siblings: `a → b` when code in `a` (or below it) names an item
/// of `b` (or below it), `a` and `b` children of the same module. Each edge keeps the files
/// that make it.
fn sibling_edges() -> BTreeMap<(ModPath, ModPath), BTreeSet<String>> {
    let sources = sources();
    let mut modules: BTreeSet<ModPath> = sources.iter().map(|s| s.module.clone()).collect();
    // Inline modules (`mod name {`) of production code.
    for s in &sources {
        for (i, _) in s.code.match_indices("mod ") {
            let name: String = s.code[i + 4..].chars().take_while(|&c| is_ident(c)).collect();
            if s.code[i + 4 + name.len()..].trim_start().starts_with('{') {
                let mut m = s.module.clone();
                m.push(name);
                modules.insert(m);
            }
        }
    }
    let exports = re_exports(&sources);
    let mut edges: BTreeMap<(ModPath, ModPath), BTreeSet<String>> = BTreeMap::new();
    for s in &sources {
        for p in named_paths(s) {
            let target = resolve(&p, &modules, &exports);
            let from = &s.module;
            let common = from.iter().zip(&target).take_while(|(a, b)| a == b).count();
            if common == from.len() || common == target.len() {
                continue; // a module and its own ancestors or descendants
            }
            let a = from[..=common].to_vec();
            let b = target[..=common].to_vec();
            let file = s.file.file_name().unwrap().to_string_lossy().into_owned();
            edges.entry((a, b)).or_default().insert(format!("{} ({file})", p.join("::")));
        }
    }
    edges
}

/// Strongly connected groups of more than one module.
fn cycles(edges: &BTreeMap<(ModPath, ModPath), BTreeSet<String>>) -> Vec<Vec<ModPath>> {
    let nodes: BTreeSet<&ModPath> = edges.keys().flat_map(|(a, b)| [a, b]).collect();
    let reach = |from: &ModPath| {
        let mut seen = BTreeSet::new();
        let mut stack = vec![from.clone()];
        while let Some(m) = stack.pop() {
            for (a, b) in edges.keys() {
                if *a == m && seen.insert(b.clone()) {
                    stack.push(b.clone());
                }
            }
        }
        seen
    };
    let reaches: BTreeMap<&ModPath, BTreeSet<ModPath>> = nodes.iter().map(|&n| (n, reach(n))).collect();
    let mut groups: Vec<Vec<ModPath>> = Vec::new();
    for &n in &nodes {
        if groups.iter().any(|g| g.contains(n)) || !reaches[n].contains(n) {
            continue;
        }
        let group: Vec<ModPath> = nodes
            .iter()
            .filter(|&&m| reaches[n].contains(m) && reaches[m].contains(n))
            .map(|&m| m.clone())
            .collect();
        groups.push(group);
    }
    groups
}

#[test]
fn no_two_modules_depend_on_each_other() {
    let edges = sibling_edges();
    let groups = cycles(&edges);
    let mut report = String::new();
    for g in &groups {
        report.push_str(&format!(
            "cycle: {}\n",
            g.iter().map(|m| m.join("::")).collect::<Vec<_>>().join(" ⇄ ")
        ));
        for ((a, b), why) in &edges {
            if g.contains(a) && g.contains(b) {
                report.push_str(&format!(
                    "  {} → {}: {}\n",
                    a.join("::"),
                    b.join("::"),
                    why.iter().take(3).cloned().collect::<Vec<_>>().join(", ")
                ));
            }
        }
    }
    assert!(groups.is_empty(), "{} module cycles:\n{report}", groups.len());
}

#[test]
fn the_checker_sees_dependencies() {
    // The reader must find the edges it is there to check, or the test above passes on nothing.
    let edges = sibling_edges();
    let has = |a: &str, b: &str| edges.keys().any(|(x, y)| x.join("::") == a && y.join("::") == b);
    assert!(has("graph", "skeleton"), "graph → skeleton not found");
    assert!(has("runtime", "search"), "runtime → search not found");
    assert!(
        has("io::acclaim", "io::bvh")
            || has("io::folder", "io::bvh")
            || has("runtime::character", "runtime::cursor"),
        "no edge inside io or runtime found"
    );
    assert!(has("runtime::character", "runtime::steps"), "runtime::character → runtime::steps not found");
    assert!(!has("skeleton", "runtime"));
    // A made-up cycle is found.
    let mut fake = BTreeMap::new();
    fake.insert((vec!["a".to_owned()], vec!["b".to_owned()]), BTreeSet::new());
    fake.insert((vec!["b".to_owned()], vec!["a".to_owned()]), BTreeSet::new());
    fake.insert((vec!["b".to_owned()], vec!["c".to_owned()]), BTreeSet::new());
    assert_eq!(cycles(&fake), vec![vec![vec!["a".to_owned()], vec!["b".to_owned()]]]);
}

#[test]
fn the_reader_follows_use_trees_and_skips_tests() {
    let code = "use crate::{clip::Clip, graph::{GraphSet, file::{self, read}}};\n\
                #[cfg(test)]\nmod tests { use crate::runtime::Character; }\n\
                fn f() { let _ = crate::search::run_ends(x); } // crate::metrics::x\n";
    let mut tests = Vec::new();
    let clean = production_code(code, &mut tests);
    let source = Source { module: vec!["a".into()], file: "a.rs".into(), code: clean };
    let paths: Vec<String> = named_paths(&source).iter().map(|p| p.join("::")).collect();
    assert_eq!(
        paths,
        ["clip::Clip", "graph::GraphSet", "graph::file::self", "graph::file::read", "search::run_ends"]
    );
}

//! The workspace's structure, as ../shared/ARCHITECTURE.md draws it: proto (the wire) pulls in
//! no candle, and within every crate the modules import each other one way only (no cycle in
//! the graph of `use crate::…`/`super::…`/`self::…` paths, re-exports followed to the module
//! that defines the item; a child using its parent's items is not an edge).

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

const CRATES: [&str; 6] = ["proto/src", "nets/src", "actor/src", "learner/src", "discriminator/src", "src"];

#[test]
fn proto_pulls_in_no_candle() {
    let out = std::process::Command::new(env!("CARGO"))
        .args(["tree", "-p", "trgail-proto", "-e", "normal", "--prefix", "none", "--offline"])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let tree = String::from_utf8_lossy(&out.stdout);
    assert!(tree.contains("trgail-proto") && tree.contains("bincode"), "{tree}");
    assert!(!tree.contains("candle") && !tree.contains("zenoh"), "proto depends on:\n{tree}");
}

#[test]
fn no_module_imports_cycle_in_any_crate() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    for krate in CRATES {
        let graph = ModuleGraph::of(&root.join(krate));
        assert!(graph.modules.len() > 3, "{krate}: {:?}", graph.modules.keys());
        if let Some(cycle) = graph.cycle() {
            panic!("{krate}: the modules {} import each other in a cycle", cycle.join(" → "));
        }
    }
}

/// Modules of one crate (`a::b` → file) and their `pub use` re-exports.
struct ModuleGraph {
    modules: BTreeMap<String, PathBuf>,
    reexports: BTreeMap<String, BTreeMap<String, String>>,
    edges: BTreeMap<String, BTreeSet<String>>,
}

/// A file's text without comments and without its `#[cfg(test)] mod tests`.
fn code(path: &Path) -> String {
    let text = std::fs::read_to_string(path).unwrap();
    let text = text.split("#[cfg(test)]\nmod tests").next().unwrap_or_default();
    text.lines().map(|l| l.split("//").next().unwrap_or_default()).collect::<Vec<_>>().join("\n")
}

/// `a::{b, c::{d, e}}` → `a::b`, `a::c::d`, `a::c::e` (renames dropped).
fn expand(tree: &str) -> Vec<String> {
    let tree = tree.trim();
    let Some(open) = tree.find('{') else {
        return vec![tree.split(" as ").next().unwrap_or_default().trim().to_string()];
    };
    let (prefix, inner) = (&tree[..open], &tree[open + 1..tree.rfind('}').unwrap_or(tree.len())]);
    let (mut parts, mut depth, mut cur) = (Vec::new(), 0, String::new());
    for ch in inner.chars() {
        match ch {
            '{' => depth += 1,
            '}' => depth -= 1,
            _ => {}
        }
        if ch == ',' && depth == 0 {
            parts.push(std::mem::take(&mut cur));
        } else {
            cur.push(ch);
        }
    }
    parts.push(cur);
    parts.iter().filter(|p| !p.trim().is_empty()).flat_map(|p| expand(p)).map(|p| format!("{prefix}{p}")).collect()
}

/// Every path of the `use` (or, with `pub_only`, `pub use`) statements of `code`: those
/// starting a line, read up to their `;`.
fn use_trees(code: &str, pub_only: bool) -> Vec<String> {
    let mut out = Vec::new();
    let lines: Vec<&str> = code.lines().collect();
    let mut i = 0;
    while i < lines.len() {
        let line = lines[i].trim_start();
        let body = if let Some(b) = line.strip_prefix("pub use ").or_else(|| line.strip_prefix("pub(crate) use ")) {
            Some(b)
        } else if pub_only {
            None
        } else {
            line.strip_prefix("use ")
        };
        i += 1;
        let Some(body) = body else { continue };
        let mut stmt = body.to_string();
        while !stmt.contains(';') && i < lines.len() {
            stmt.push(' ');
            stmt.push_str(lines[i]);
            i += 1;
        }
        out.extend(expand(stmt.split(';').next().unwrap_or_default()));
    }
    out
}

impl ModuleGraph {
    fn of(src: &Path) -> ModuleGraph {
        let mut modules = BTreeMap::new();
        let mut stack = vec![src.to_path_buf()];
        while let Some(dir) = stack.pop() {
            for entry in std::fs::read_dir(&dir).unwrap() {
                let p = entry.unwrap().path();
                if p.is_dir() {
                    stack.push(p);
                } else if p.extension().is_some_and(|e| e == "rs") {
                    let rel = p.strip_prefix(src).unwrap().with_extension("");
                    let mut parts: Vec<String> = rel.iter().map(|s| s.to_string_lossy().into_owned()).collect();
                    if matches!(parts.last().map(String::as_str), Some("mod" | "lib" | "main")) {
                        parts.pop();
                    }
                    modules.insert(parts.join("::"), p);
                }
            }
        }
        let mut g = ModuleGraph { modules, reexports: BTreeMap::new(), edges: BTreeMap::new() };
        for (m, p) in &g.modules {
            let mut re = BTreeMap::new();
            for path in use_trees(&code(p), true) {
                if let Some((from, name)) = path.rsplit_once("::") {
                    re.insert(name.trim().to_string(), absolute(m, from));
                }
            }
            g.reexports.insert(m.clone(), re);
        }
        for (m, p) in g.modules.clone() {
            let text = code(&p);
            let mut paths: Vec<String> = use_trees(&text, false);
            // Paths written out in the code: `crate::a::b`, `super::x`.
            for start in ["crate::", "super::", "self::"] {
                let mut rest = text.as_str();
                while let Some(i) = rest.find(start) {
                    let tail: String = rest[i..].chars().take_while(|c| c.is_alphanumeric() || *c == '_' || *c == ':').collect();
                    paths.push(tail);
                    rest = &rest[i + start.len()..];
                }
            }
            let mut targets = BTreeSet::new();
            for path in paths {
                let first = path.split("::").next().unwrap_or_default();
                if !matches!(first, "crate" | "super" | "self") {
                    continue;
                }
                let path = path.trim_end_matches("::self").trim_end_matches("::");
                if let Some(t) = g.resolve(&absolute(&m, path), 0) {
                    let ancestor = t.is_empty() || m.starts_with(&format!("{t}::"));
                    if t != m && !ancestor {
                        targets.insert(t);
                    }
                }
            }
            g.edges.insert(m, targets);
        }
        g
    }

    /// The module that defines what `path` (absolute, without `crate::`) names.
    fn resolve(&self, path: &str, depth: usize) -> Option<String> {
        let parts: Vec<&str> = path.split("::").filter(|s| !s.is_empty()).collect();
        for i in (0..=parts.len()).rev() {
            let m = parts[..i].join("::");
            if !self.modules.contains_key(&m) {
                continue;
            }
            if let Some(from) = parts.get(i).and_then(|name| self.reexports.get(&m)?.get(*name)) {
                if depth < 8 {
                    if let Some(t) = self.resolve(&format!("{from}::{}", parts[i]), depth + 1) {
                        return Some(t);
                    }
                }
            }
            return Some(m);
        }
        None
    }

    /// A cycle of the import graph, if there is one (depth-first search).
    fn cycle(&self) -> Option<Vec<String>> {
        fn visit(g: &ModuleGraph, m: &str, stack: &mut Vec<String>, done: &mut BTreeSet<String>) -> Option<Vec<String>> {
            if let Some(i) = stack.iter().position(|s| s == m) {
                let mut c = stack[i..].to_vec();
                c.push(m.to_string());
                return Some(c);
            }
            if done.contains(m) {
                return None;
            }
            stack.push(m.to_string());
            for t in g.edges.get(m).into_iter().flatten() {
                if let Some(c) = visit(g, t, stack, done) {
                    return Some(c);
                }
            }
            stack.pop();
            done.insert(m.to_string());
            None
        }
        let mut done = BTreeSet::new();
        self.modules.keys().find_map(|m| visit(self, m, &mut Vec::new(), &mut done))
    }
}

/// `path` (from a `use` in module `m`: `crate::…`, `super::…`, `self::…` or a child's name)
/// as an absolute module path without `crate::`.
fn absolute(m: &str, path: &str) -> String {
    let me: Vec<&str> = if m.is_empty() { vec![] } else { m.split("::").collect() };
    let (first, rest) = path.split_once("::").unwrap_or((path, ""));
    let base: Vec<&str> = match first {
        "crate" => vec![],
        "self" => me.clone(),
        "super" => me[..me.len().saturating_sub(1)].to_vec(),
        _ => {
            let mut b = me.clone();
            b.push(first);
            b
        }
    };
    let mut all: Vec<&str> = base;
    all.extend(rest.split("::").filter(|s| !s.is_empty()));
    all.join("::")
}

#[test]
fn the_checker_sees_a_cycle() {
    let dir = std::env::temp_dir().join(format!("trgail-structure-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(dir.join("run")).unwrap();
    std::fs::write(dir.join("lib.rs"), "mod a;\nmod run;\n").unwrap();
    std::fs::write(dir.join("a.rs"), "use crate::run::Thing;\n").unwrap();
    std::fs::write(dir.join("run/mod.rs"), "mod b;\npub use b::Thing;\n").unwrap();
    std::fs::write(dir.join("run/b.rs"), "use crate::{a::X, run::c};\npub struct Thing;\n").unwrap();
    std::fs::write(dir.join("run/c.rs"), "").unwrap();
    let g = ModuleGraph::of(&dir);
    let cycle = g.cycle().expect("a → run::b (through the re-export) → a");
    assert!(cycle.contains(&"a".to_string()) && cycle.contains(&"run::b".to_string()), "{cycle:?}");
    std::fs::write(dir.join("run/b.rs"), "use super::c;\npub struct Thing;\n").unwrap();
    assert_eq!(ModuleGraph::of(&dir).cycle(), None);
    let _ = std::fs::remove_dir_all(&dir);
}

//! House rule (issue 14): no import circle inside any crate.
//!
//! The graph: one node per source file under `crates/<crate>/src`, one tree per crate root
//! (`lib.rs`, `main.rs`, `bin/*.rs`). An edge `a.rs → b.rs` means code in `a.rs` names an item
//! that `b.rs` defines: a `use` path (any visibility) or a path written in code, attributes'
//! `serde(with/deserialize_with/default = "…")` strings and macro arguments included, that
//! starts with `crate::`, `super::`, `self::`, a child module of the file, or a name the file
//! imported. Paths are resolved the way rustc resolves them: through `mod` declarations
//! (`x.rs`/`x/mod.rs`, inline `mod x { … }` blocks belong to their file) and through
//! re-exports, so `crate::SimError` is an edge to `error.rs` (the defining file), not to
//! `lib.rs`. External crates (`std::`, `nalgebra::`, `ballast_control::`) are not nodes.
//!
//! Parents and children: a `mod child;` declaration and a re-export of a descendant's item
//! (`pub use child::Item;`, any `pub(…)` visibility) are containment, not edges. A parent that
//! *uses* a child's items (`use child::x;`, `child::f()`) depends on it, as any file does.
//! A child may use its parent's own items (`super::Item` defined in `mod.rs`) only when the
//! parent uses nothing of that child — otherwise the two form a circle like any other pair.
//! Shared items go down into a file both use (or the dependency is inverted).
//!
//! The test fails on every strongly connected set of files, naming one circle in it with the
//! path that makes each edge.

use proc_macro2::{Delimiter, Spacing, TokenStream, TokenTree};
use std::collections::{BTreeMap, BTreeSet, HashMap};
use std::path::{Path, PathBuf};

/// A module: its file, parent, children, and the names its `use` declarations bind.
#[derive(Default)]
struct Module {
    file: usize,
    parent: Option<usize>,
    children: BTreeMap<String, usize>,
    /// local name → (path as written, whether the `use` is `pub`/`pub(…)`); `*` for globs.
    bindings: Vec<(String, Vec<String>, bool)>,
    /// Paths written in code (not in `use` declarations), each as its segments.
    paths: Vec<Vec<String>>,
}

/// One crate's module tree over its files (relative names for messages).
struct Tree {
    files: Vec<String>,
    modules: Vec<Module>,
}

/// What a path resolves to.
#[derive(Clone, Copy, PartialEq, Debug)]
enum Target {
    /// The module itself (a `use super::value;`).
    Module(usize),
    /// An item defined in the module's file.
    Item(usize),
}

fn is_path_sep(tokens: &[TokenTree], i: usize) -> bool {
    matches!((tokens.get(i), tokens.get(i + 1)),
        (Some(TokenTree::Punct(a)), Some(TokenTree::Punct(b)))
            if a.as_char() == ':' && a.spacing() == Spacing::Joint && b.as_char() == ':')
}

/// The flattened entries of a `use` tree: `(local name, full path)`; a glob's name is `*`.
fn use_tree(tokens: &[TokenTree], prefix: &[String], out: &mut Vec<(String, Vec<String>)>) {
    let mut path = prefix.to_vec();
    let mut i = 0;
    while i < tokens.len() {
        match &tokens[i] {
            TokenTree::Ident(id) if id == "as" => {
                if let Some(TokenTree::Ident(alias)) = tokens.get(i + 1) {
                    if let Some(last) = out.last_mut() {
                        last.0 = alias.to_string();
                    }
                }
                i += 2;
                continue;
            }
            TokenTree::Ident(id) => {
                path.push(id.to_string().trim_start_matches("r#").to_string());
                let name = if id == "self" {
                    path.pop();
                    path.last().cloned().unwrap_or_default()
                } else {
                    id.to_string()
                };
                if !is_path_sep(tokens, i + 1) {
                    out.push((name, path.clone()));
                }
            }
            TokenTree::Punct(p) if p.as_char() == '*' => out.push(("*".into(), path.clone())),
            TokenTree::Punct(p) if p.as_char() == ',' => path = prefix.to_vec(),
            TokenTree::Group(g) if g.delimiter() == Delimiter::Brace => {
                let inner: Vec<TokenTree> = g.stream().into_iter().collect();
                use_tree(&inner, &path, out);
            }
            _ => {}
        }
        i += 1;
    }
}

/// A path written in a string attribute value (`deserialize_with = "crate::x::f"`).
fn string_path(lit: &str) -> Option<Vec<String>> {
    let s = lit.strip_prefix('"')?.strip_suffix('"')?;
    let segs: Vec<String> = s.split("::").map(str::to_string).collect();
    let ident = |x: &String| !x.is_empty() && x.chars().all(|c| c.is_alphanumeric() || c == '_');
    (segs.len() > 1 && segs.iter().all(ident)).then_some(segs)
}

impl Tree {
    /// The module tree of the crate rooted at `root` (`files` reads a file; `None`: absent).
    fn load(root: &Path, base: &Path, files: &dyn Fn(&Path) -> Option<String>) -> Tree {
        let mut t = Tree {
            files: Vec::new(),
            modules: Vec::new(),
        };
        t.add_file(root, None, base, files);
        t
    }

    fn add_file(
        &mut self,
        path: &Path,
        parent: Option<usize>,
        base: &Path,
        files: &dyn Fn(&Path) -> Option<String>,
    ) -> Option<usize> {
        let text = files(path)?;
        let rel = path.strip_prefix(base).unwrap_or(path);
        self.files.push(rel.to_string_lossy().replace('\\', "/"));
        let stream: TokenStream = text
            .parse()
            .unwrap_or_else(|e| panic!("{}: does not lex: {e:?}", path.display()));
        let id = self.modules.len();
        self.modules.push(Module {
            file: self.files.len() - 1,
            parent,
            ..Module::default()
        });
        // Children of `x.rs` live in `x/`, of `mod.rs`/`lib.rs`/`main.rs` beside it.
        let stem = path.file_stem().unwrap_or_default().to_string_lossy();
        let dir = if matches!(&*stem, "mod" | "lib" | "main") || parent.is_none() {
            path.parent().unwrap_or(Path::new("")).to_path_buf()
        } else {
            path.with_extension("")
        };
        let tokens: Vec<TokenTree> = stream.into_iter().collect();
        self.scan(&tokens, id, &dir, base, files);
        Some(id)
    }

    /// Records the `mod`s, `use`s and paths of `tokens` in module `m` (children of the file
    /// in `dir`).
    fn scan(
        &mut self,
        tokens: &[TokenTree],
        m: usize,
        dir: &Path,
        base: &Path,
        files: &dyn Fn(&Path) -> Option<String>,
    ) {
        let mut i = 0;
        while i < tokens.len() {
            match &tokens[i] {
                TokenTree::Ident(id) if id == "mod" => {
                    if let Some(TokenTree::Ident(name)) = tokens.get(i + 1) {
                        let name = name.to_string();
                        match tokens.get(i + 2) {
                            Some(TokenTree::Group(g)) if g.delimiter() == Delimiter::Brace => {
                                let file = self.modules[m].file;
                                let child = self.modules.len();
                                self.modules.push(Module {
                                    file,
                                    parent: Some(m),
                                    ..Module::default()
                                });
                                self.modules[m].children.insert(name.clone(), child);
                                let inner: Vec<TokenTree> = g.stream().into_iter().collect();
                                self.scan(&inner, child, &dir.join(&name), base, files);
                                i += 3;
                                continue;
                            }
                            Some(TokenTree::Punct(p)) if p.as_char() == ';' => {
                                let a = dir.join(format!("{name}.rs"));
                                let b = dir.join(&name).join("mod.rs");
                                let child = self
                                    .add_file(&a, Some(m), base, files)
                                    .or_else(|| self.add_file(&b, Some(m), base, files));
                                if let Some(c) = child {
                                    self.modules[m].children.insert(name, c);
                                }
                                i += 3;
                                continue;
                            }
                            _ => {}
                        }
                    }
                }
                TokenTree::Ident(id) if id == "use" => {
                    let public = match (i.checked_sub(1).map(|j| &tokens[j]), i.checked_sub(2)) {
                        (Some(TokenTree::Ident(p)), _) if p == "pub" => true,
                        (Some(TokenTree::Group(g)), Some(j)) => {
                            g.delimiter() == Delimiter::Parenthesis
                                && matches!(&tokens[j], TokenTree::Ident(p) if p == "pub")
                        }
                        _ => false,
                    };
                    let end = (i..tokens.len())
                        .find(|&j| matches!(&tokens[j], TokenTree::Punct(p) if p.as_char() == ';'))
                        .unwrap_or(tokens.len());
                    let mut entries = Vec::new();
                    use_tree(&tokens[i + 1..end], &[], &mut entries);
                    for (name, path) in entries {
                        self.modules[m].bindings.push((name, path, public));
                    }
                    i = end + 1;
                    continue;
                }
                TokenTree::Ident(id) => {
                    let after_sep = i >= 2 && is_path_sep(tokens, i - 2);
                    let after_dollar = matches!(i.checked_sub(1).map(|j| &tokens[j]), Some(TokenTree::Punct(p)) if p.as_char() == '$');
                    if !after_sep && !after_dollar && is_path_sep(tokens, i + 1) {
                        let mut path = vec![id.to_string()];
                        let mut j = i + 1;
                        while is_path_sep(tokens, j) {
                            match tokens.get(j + 2) {
                                Some(TokenTree::Ident(s)) => path.push(s.to_string()),
                                _ => break,
                            }
                            j += 3;
                        }
                        self.modules[m].paths.push(path);
                        i = j;
                        continue;
                    }
                }
                // `deserialize_with = "crate::x::f"` and its siblings in serde attributes.
                TokenTree::Literal(l) if i >= 2 => {
                    let eq = matches!(&tokens[i - 1], TokenTree::Punct(p) if p.as_char() == '=');
                    let key = matches!(&tokens[i - 2], TokenTree::Ident(k)
                        if ["with", "deserialize_with", "serialize_with", "default"].contains(&k.to_string().as_str()));
                    if let (true, true, Some(p)) = (eq, key, string_path(&l.to_string())) {
                        self.modules[m].paths.push(p);
                    }
                }
                TokenTree::Group(g) => {
                    let inner: Vec<TokenTree> = g.stream().into_iter().collect();
                    self.scan(&inner, m, dir, base, files);
                }
                _ => {}
            }
            i += 1;
        }
    }

    fn root(&self) -> usize {
        0
    }

    /// The module in which a path written in `m` starts, and the segments left; `None` for
    /// an external crate or a name `m` does not bind.
    fn start<'p>(
        &self,
        m: usize,
        path: &'p [String],
        depth: usize,
    ) -> Option<(Target, &'p [String])> {
        let (first, rest) = path.split_first()?;
        let module = &self.modules[m];
        match first.as_str() {
            "crate" => Some((Target::Module(self.root()), rest)),
            "self" => Some((Target::Module(m), rest)),
            "super" => {
                let mut p = module.parent?;
                let mut rest = rest;
                while rest.first().map(String::as_str) == Some("super") {
                    p = self.modules[p].parent?;
                    rest = &rest[1..];
                }
                Some((Target::Module(p), rest))
            }
            name => {
                if let Some(&c) = module.children.get(name) {
                    return Some((Target::Module(c), rest));
                }
                let t = self.lookup(m, name, depth)?;
                Some((t, rest))
            }
        }
    }

    /// What the name `name` means inside module `m` through its `use` bindings.
    fn lookup(&self, m: usize, name: &str, depth: usize) -> Option<Target> {
        let (_, path, _) = self.modules[m]
            .bindings
            .iter()
            .find(|(n, _, _)| n == name)?;
        self.resolve(m, path, depth + 1)
    }

    /// The module or item that `path`, written in module `m`, names.
    fn resolve(&self, m: usize, path: &[String], depth: usize) -> Option<Target> {
        if depth > 32 {
            return None;
        }
        let (mut at, mut rest) = self.start(m, path, depth)?;
        while let Some((seg, tail)) = rest.split_first() {
            let Target::Module(n) = at else {
                break; // `Type::method`, `Enum::Variant`: the item's file.
            };
            if seg == "*" {
                return Some(Target::Item(n));
            }
            at = match self.modules[n].children.get(seg.as_str()) {
                Some(&c) => Target::Module(c),
                None => self.lookup(n, seg, depth).unwrap_or(Target::Item(n)),
            };
            rest = tail;
        }
        Some(at)
    }

    fn file_of(&self, t: Target) -> usize {
        match t {
            Target::Module(n) | Target::Item(n) => self.modules[n].file,
        }
    }

    /// Whether module `d` is `a` or below it.
    fn within(&self, mut d: usize, a: usize) -> bool {
        loop {
            if d == a {
                return true;
            }
            match self.modules[d].parent {
                Some(p) => d = p,
                None => return false,
            }
        }
    }

    fn module_of(&self, t: Target) -> usize {
        match t {
            Target::Module(n) | Target::Item(n) => n,
        }
    }

    /// Edges between files: `(from, to) → the first path that makes it`.
    fn edges(&self) -> BTreeMap<(usize, usize), String> {
        let mut out = BTreeMap::new();
        for (m, module) in self.modules.iter().enumerate() {
            let uses = module.bindings.iter().filter_map(|(_, path, public)| {
                let t = self.resolve(m, path, 0)?;
                // A re-export of a descendant's item is containment, not use.
                let containment = *public && self.within(self.module_of(t), m);
                let module_only =
                    matches!(t, Target::Module(_)) && path.last().is_some_and(|s| s != "*");
                (!containment && !module_only).then(|| (t, format!("use {}", path.join("::"))))
            });
            let written = module
                .paths
                .iter()
                .filter_map(|path| Some((self.resolve(m, path, 0)?, path.join("::"))));
            for (t, why) in uses.chain(written) {
                let (a, b) = (module.file, self.file_of(t));
                if a != b {
                    out.entry((a, b)).or_insert(why);
                }
            }
        }
        out
    }
}

/// Every circle of `tree`, each as `a.rs → b.rs (path) → … → a.rs (path)`.
fn circles(tree: &Tree) -> Vec<String> {
    let edges = tree.edges();
    let n = tree.files.len();
    let mut next: Vec<Vec<usize>> = vec![Vec::new(); n];
    for &(a, b) in edges.keys() {
        next[a].push(b);
    }
    // Strongly connected components (Kosaraju: finish order, then the reversed graph).
    let mut order = Vec::new();
    let mut seen = vec![false; n];
    for s in 0..n {
        let mut stack = vec![(s, 0usize)];
        if seen[s] {
            continue;
        }
        seen[s] = true;
        while let Some((v, k)) = stack.pop() {
            if let Some(&w) = next[v].get(k) {
                stack.push((v, k + 1));
                if !seen[w] {
                    seen[w] = true;
                    stack.push((w, 0));
                }
            } else {
                order.push(v);
            }
        }
    }
    let mut prev: Vec<Vec<usize>> = vec![Vec::new(); n];
    for &(a, b) in edges.keys() {
        prev[b].push(a);
    }
    let mut comp = vec![usize::MAX; n];
    let mut comps: Vec<Vec<usize>> = Vec::new();
    for &s in order.iter().rev() {
        if comp[s] != usize::MAX {
            continue;
        }
        let c = comps.len();
        comps.push(Vec::new());
        let mut stack = vec![s];
        comp[s] = c;
        while let Some(v) = stack.pop() {
            comps[c].push(v);
            for &w in &prev[v] {
                if comp[w] == usize::MAX {
                    comp[w] = c;
                    stack.push(w);
                }
            }
        }
    }
    let mut out = Vec::new();
    for members in comps.iter().filter(|c| c.len() > 1) {
        // One circle through the component's first file: breadth-first back to it.
        let start = *members.iter().min().unwrap();
        let inside: BTreeSet<usize> = members.iter().copied().collect();
        let mut from: HashMap<usize, usize> = HashMap::new();
        let mut queue = std::collections::VecDeque::from([start]);
        'bfs: while let Some(v) = queue.pop_front() {
            for &w in &next[v] {
                if !inside.contains(&w) || from.contains_key(&w) {
                    continue;
                }
                from.insert(w, v);
                if w == start {
                    break 'bfs;
                }
                queue.push_back(w);
            }
        }
        let mut back = Vec::new();
        let mut v = from[&start];
        while v != start {
            back.push(v);
            v = from[&v];
        }
        back.reverse();
        let cycle: Vec<usize> = std::iter::once(start).chain(back).collect();
        let mut text = tree.files[start].clone();
        for (k, &a) in cycle.iter().enumerate() {
            let b = cycle.get(k + 1).copied().unwrap_or(start);
            text.push_str(&format!(" → {} ({})", tree.files[b], edges[&(a, b)]));
        }
        let others: Vec<&str> = members.iter().map(|&f| tree.files[f].as_str()).collect();
        out.push(format!("{text}  [component: {}]", others.join(", ")));
    }
    out
}

/// The crate roots under `crates/*/src`.
fn crate_roots(root: &Path) -> Vec<PathBuf> {
    let mut roots = Vec::new();
    for krate in std::fs::read_dir(root.join("crates")).unwrap().flatten() {
        let src = krate.path().join("src");
        for r in ["lib.rs", "main.rs"] {
            if src.join(r).is_file() {
                roots.push(src.join(r));
            }
        }
        if let Ok(bins) = std::fs::read_dir(src.join("bin")) {
            roots.extend(
                bins.flatten()
                    .map(|b| b.path())
                    .filter(|p| p.extension().is_some_and(|x| x == "rs")),
            );
        }
    }
    roots.sort();
    roots
}

#[test]
fn no_import_circle_inside_any_crate() {
    let root = ballast_integration_tests::repo_root();
    let read = |p: &Path| std::fs::read_to_string(p).ok();
    let mut reached = BTreeSet::new();
    let mut problems = Vec::new();
    let roots = crate_roots(&root);
    assert!(roots.len() >= 8, "found only {} crate roots", roots.len());
    for r in &roots {
        let tree = Tree::load(r, &root, &read);
        reached.extend(tree.files.iter().cloned());
        problems.extend(circles(&tree));
    }
    // Every source file is part of some crate's tree (else it was not checked).
    let all: BTreeSet<String> = ballast_integration_tests::crate_sources(&[])
        .into_iter()
        .map(|(rel, _)| rel)
        .collect();
    let unreached: Vec<&String> = all.difference(&reached).collect();
    assert!(
        unreached.is_empty(),
        "files no crate root reaches: {unreached:?}"
    );
    assert!(
        problems.is_empty(),
        "import circles (move the shared item down into a file both use, or invert the \
         dependency):\n{}",
        problems.join("\n")
    );
}

/// A crate in memory: `(path, text)`.
fn tree_of(files: &[(&str, &str)]) -> Tree {
    let map: HashMap<PathBuf, String> = files
        .iter()
        .map(|(p, t)| (PathBuf::from(p), t.to_string()))
        .collect();
    Tree::load(Path::new("src/lib.rs"), Path::new(""), &|p: &Path| {
        map.get(p).cloned()
    })
}

#[test]
fn the_checker_sees_circles_through_re_exports_and_written_paths() {
    // a uses b's item through the root's re-export; b names a's item in code.
    let t = tree_of(&[
        ("src/lib.rs", "mod a; mod b; pub use b::Thing;"),
        ("src/a.rs", "use crate::Thing; pub fn f() {}"),
        ("src/b.rs", "pub struct Thing; fn g() { crate::a::f(); }"),
    ]);
    let c = circles(&t);
    assert_eq!(c.len(), 1, "{c:?}");
    assert!(
        c[0].starts_with("src/a.rs → src/b.rs (use crate::Thing) → src/a.rs (crate::a::f)"),
        "{}",
        c[0]
    );
    // Paths inside macros and serde attribute strings count too.
    let t = tree_of(&[
        ("src/lib.rs", "mod a; mod b;"),
        (
            "src/a.rs",
            "#[serde(deserialize_with = \"crate::b::num\")] struct S;",
        ),
        ("src/b.rs", "pub fn num() { format!(\"{}\", super::a::X); }"),
    ]);
    assert_eq!(circles(&t).len(), 1);
}

#[test]
fn the_checker_allows_containment_and_one_way_parent_child_use() {
    // The parent re-exports its child and the child uses the parent's item: containment.
    let ok = tree_of(&[
        ("src/lib.rs", "mod p;"),
        (
            "src/p/mod.rs",
            "mod c; pub use c::Item; pub struct Own; #[cfg(test)] mod tests { use super::*; }",
        ),
        ("src/p/c.rs", "use super::Own; pub struct Item(Own);"),
    ]);
    assert!(circles(&ok).is_empty(), "{:?}", circles(&ok));
    // ... but not when the parent uses that child's items back.
    let bad = tree_of(&[
        ("src/lib.rs", "mod p;"),
        ("src/p/mod.rs", "mod c; pub struct Own; fn f() { c::g(); }"),
        ("src/p/c.rs", "use super::Own; pub fn g() {}"),
    ]);
    let c = circles(&bad);
    assert_eq!(c.len(), 1, "{c:?}");
    assert!(
        c[0].contains("src/p/c.rs") && c[0].contains("src/p/mod.rs"),
        "{}",
        c[0]
    );
}

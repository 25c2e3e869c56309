//! No module of a workspace crate imports, directly or through others, a sibling module that
//! imports it back: in every folder of every crate's `src`, the graph of "a file below module
//! A names a path into sibling module B" has no cycle, except the cycles listed in [`KNOWN`].
//!
//! The paths are read from the source text (comments and string literals removed): `use`
//! trees (braces expanded, aliases dropped), and `crate::`, `super::` and `self::` paths in
//! code, resolved against the file's module and its inline modules (`mod tests { .. }`), with
//! `pub use` re-exports followed to the module that defines the item. A parent module and its
//! children may name each other (a folder's `mod.rs` declares its children, which use its
//! items); siblings may not both ways. Written by hand because no maintained crate builds a
//! module graph from source without compiling it (cargo-modules needs rust-analyzer's whole
//! analysis, minutes per crate here).

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// Cycles that existed when this check was written and are being taken apart: (crate folder,
/// parent module (`""`: the crate root), the sibling modules of the cycle, sorted). A cycle
/// broken must be removed from here, so that it cannot come back unnoticed.
const KNOWN: &[(&str, &str, &[&str])] = &[];

/// A module path inside a crate (`[]`: the crate root).
type ModPath = Vec<String>;

/// The source with comments, string and character literals blanked (lengths kept, newlines
/// kept), so that only code is scanned.
fn code_only(text: &str) -> String {
    let chars: Vec<char> = text.chars().collect();
    let mut out = String::with_capacity(text.len());
    let mut i = 0;
    let at = |i: usize, s: &str| {
        s.chars()
            .enumerate()
            .all(|(k, c)| chars.get(i + k) == Some(&c))
    };
    let ident = |c: char| c.is_alphanumeric() || c == '_';
    while i < chars.len() {
        let c = chars[i];
        if at(i, "//") {
            while i < chars.len() && chars[i] != '\n' {
                i += 1;
            }
        } else if at(i, "/*") {
            i += 2;
            while i < chars.len() && !at(i, "*/") {
                i += 1;
            }
            i += 2;
            out.push(' ');
        } else if c == 'r'
            && (i == 0 || !ident(chars[i - 1]))
            && matches!(chars.get(i + 1), Some('"') | Some('#'))
        {
            let hashes = chars[i + 1..].iter().take_while(|&&h| h == '#').count();
            if chars.get(i + 1 + hashes) != Some(&'"') {
                out.push(c);
                i += 1;
                continue;
            }
            i += 2 + hashes;
            let close: String = std::iter::once('"')
                .chain("#".repeat(hashes).chars())
                .collect();
            while i < chars.len() && !at(i, &close) {
                i += 1;
            }
            i += close.len();
            out.push_str("\"\"");
        } else if c == '"' {
            i += 1;
            while i < chars.len() && chars[i] != '"' {
                i += if chars[i] == '\\' { 2 } else { 1 };
            }
            i += 1;
            out.push_str("\"\"");
        } else if c == '\'' && chars.get(i + 1) == Some(&'\\') {
            i += 2;
            while i < chars.len() && chars[i] != '\'' {
                i += 1;
            }
            i += 1;
            out.push_str("' '");
        } else if c == '\'' && chars.get(i + 2) == Some(&'\'') {
            i += 3;
            out.push_str("' '");
        } else {
            out.push(c);
            i += 1;
        }
    }
    out
}

/// `a::{b, c::{d, e as f}}` -> `a::b`, `a::c::d`, `a::c::e`.
fn expand(tree: &str) -> Vec<String> {
    let tree = tree.trim();
    let Some(open) = tree.find('{') else {
        let path = tree.split(" as ").next().unwrap_or(tree);
        return vec![path.split_whitespace().collect()];
    };
    let prefix: String = tree[..open].split_whitespace().collect();
    let inner = &tree[open + 1..tree.rfind('}').unwrap_or(tree.len())];
    let mut parts = Vec::new();
    let (mut depth, mut start) = (0, 0);
    for (k, c) in inner.char_indices() {
        match c {
            '{' => depth += 1,
            '}' => depth -= 1,
            ',' if depth == 0 => {
                parts.push(&inner[start..k]);
                start = k + 1;
            }
            _ => {}
        }
    }
    parts.push(&inner[start..]);
    parts
        .into_iter()
        .filter(|p| !p.trim().is_empty())
        .flat_map(expand)
        .map(|p| format!("{prefix}{p}"))
        .collect()
}

/// One path named in a file: the module it is named in, the path as written, and whether it is
/// a `pub use` (a re-export).
struct Named {
    module: ModPath,
    path: String,
    reexport: bool,
}

/// Every path `text` (code only) names, each with the module (the file's `module` and the
/// inline modules around it) it is named in.
fn named_paths(text: &str, module: &ModPath) -> Vec<Named> {
    let bytes = text.as_bytes();
    let word_at = |i: usize, w: &str| {
        bytes[i..].starts_with(w.as_bytes())
            && (i == 0 || !(bytes[i - 1].is_ascii_alphanumeric() || bytes[i - 1] == b'_'))
            && bytes
                .get(i + w.len())
                .is_none_or(|b| !(b.is_ascii_alphanumeric() || *b == b'_'))
    };
    let mut found = Vec::new();
    let mut inline: Vec<(String, usize)> = Vec::new();
    let mut depth = 0usize;
    let mut i = 0;
    let here = |inline: &[(String, usize)]| {
        let mut m = module.clone();
        m.extend(inline.iter().map(|(name, _)| name.clone()));
        m
    };
    while i < bytes.len() {
        match bytes[i] {
            b'{' => depth += 1,
            b'}' => {
                depth = depth.saturating_sub(1);
                if inline.last().is_some_and(|(_, d)| *d == depth) {
                    inline.pop();
                }
            }
            _ => {}
        }
        if word_at(i, "mod") {
            let rest = &text[i + 3..];
            let name: String = rest
                .trim_start()
                .chars()
                .take_while(|c| c.is_alphanumeric() || *c == '_')
                .collect();
            let after = rest.trim_start()[name.len()..].trim_start();
            if !name.is_empty() && after.starts_with('{') {
                let brace = i + 3 + rest.len() - after.len();
                inline.push((name, depth));
                depth += 1;
                i = brace + 1;
                continue;
            }
        }
        if word_at(i, "use") {
            let end = text[i..].find(';').map_or(text.len(), |e| i + e);
            let before = text[..i].trim_end();
            let reexport = before.ends_with("pub") || before.ends_with(')');
            for path in expand(&text[i + 3..end]) {
                found.push(Named {
                    module: here(&inline),
                    path,
                    reexport,
                });
            }
            i = end;
            continue;
        }
        if ["crate", "super", "self"].iter().any(|w| word_at(i, w))
            && (i < 2 || &bytes[i - 2..i] != b"::")
        {
            let end = text[i..]
                .find(|c: char| !(c.is_alphanumeric() || c == '_' || c == ':'))
                .map_or(text.len(), |e| i + e);
            if text[i..end].contains("::") {
                found.push(Named {
                    module: here(&inline),
                    path: text[i..end].trim_end_matches(':').to_string(),
                    reexport: false,
                });
            }
            i = end;
            continue;
        }
        i += 1;
    }
    found
}

/// The module path `path` (named in `module`) reaches, or `None` for a path outside the crate
/// (another crate, `std`, a local item).
fn resolve(
    path: &str,
    module: &ModPath,
    children: &BTreeMap<ModPath, BTreeSet<String>>,
) -> Option<ModPath> {
    let mut segments: Vec<&str> = path.split("::").filter(|s| !s.is_empty()).collect();
    let mut base = module.clone();
    match segments.first().copied() {
        Some("crate") => {
            base.clear();
            segments.remove(0);
        }
        Some("super") | Some("self") => {
            while let Some(&first) = segments.first() {
                match first {
                    "super" => {
                        base.pop();
                    }
                    "self" => {}
                    _ => break,
                }
                segments.remove(0);
            }
        }
        Some(first) if children.get(module).is_some_and(|c| c.contains(first)) => {}
        _ => return None,
    }
    base.extend(segments.iter().map(|s| s.to_string()));
    Some(base)
}

/// Every `.rs` file below `src`, with its module path.
fn files(src: &Path) -> Vec<(PathBuf, ModPath)> {
    let mut out = Vec::new();
    let mut folders = vec![src.to_path_buf()];
    while let Some(folder) = folders.pop() {
        for entry in std::fs::read_dir(&folder)
            .expect("read src folder")
            .flatten()
        {
            let path = entry.path();
            if path.is_dir() {
                folders.push(path);
            } else if path.extension().is_some_and(|e| e == "rs") {
                let relative = path
                    .strip_prefix(src)
                    .expect("below src")
                    .with_extension("");
                let mut module: ModPath = relative
                    .iter()
                    .map(|s| s.to_string_lossy().into_owned())
                    .collect();
                if matches!(
                    module.last().map(String::as_str),
                    Some("mod" | "lib" | "main")
                ) {
                    module.pop();
                }
                out.push((path, module));
            }
        }
    }
    out.sort();
    out
}

/// The cycles among sibling modules of the crate at `src`: (parent module, the members of
/// each cycle, sorted).
fn cycles(src: &Path) -> BTreeSet<(String, Vec<String>)> {
    let files = files(src);
    let mut children: BTreeMap<ModPath, BTreeSet<String>> = BTreeMap::new();
    for (_, module) in &files {
        for k in 0..module.len() {
            children
                .entry(module[..k].to_vec())
                .or_default()
                .insert(module[k].clone());
        }
    }
    let named: Vec<Named> = files
        .iter()
        .flat_map(|(path, module)| {
            let text = std::fs::read_to_string(path).expect("read source");
            named_paths(&code_only(&text), module)
        })
        .collect();
    let mut reexports: BTreeMap<ModPath, ModPath> = BTreeMap::new();
    for n in named.iter().filter(|n| n.reexport) {
        if let (Some(target), Some(name)) = (
            resolve(&n.path, &n.module, &children),
            n.path.rsplit("::").next(),
        ) {
            let mut key = n.module.clone();
            key.push(name.to_string());
            if key != target && name != "*" {
                reexports.insert(key, target);
            }
        }
    }
    let follow = |mut target: ModPath| {
        for _ in 0..8 {
            let Some(k) = (1..=target.len())
                .rev()
                .find(|&k| reexports.contains_key(&target[..k]))
            else {
                break;
            };
            let mut next = reexports[&target[..k]].clone();
            next.extend_from_slice(&target[k..]);
            target = next;
        }
        target
    };
    // (parent, from) -> to: sibling edges at the deepest common parent.
    let mut edges: BTreeMap<(ModPath, String), BTreeSet<String>> = BTreeMap::new();
    for n in &named {
        let Some(target) = resolve(&n.path, &n.module, &children).map(&follow) else {
            continue;
        };
        let k = n
            .module
            .iter()
            .zip(&target)
            .take_while(|(a, b)| a == b)
            .count();
        let (Some(from), Some(to)) = (n.module.get(k), target.get(k)) else {
            continue;
        };
        let parent = n.module[..k].to_vec();
        if children.get(&parent).is_some_and(|c| c.contains(to)) {
            edges
                .entry((parent, from.clone()))
                .or_default()
                .insert(to.clone());
        }
    }
    let reach = |parent: &ModPath, start: &str| {
        let mut seen = BTreeSet::new();
        let mut stack = vec![start.to_string()];
        while let Some(node) = stack.pop() {
            for next in edges.get(&(parent.clone(), node)).into_iter().flatten() {
                if seen.insert(next.clone()) {
                    stack.push(next.clone());
                }
            }
        }
        seen
    };
    let mut found = BTreeSet::new();
    for (parent, from) in edges.keys() {
        let ahead = reach(parent, from);
        if !ahead.contains(from) {
            continue;
        }
        let members: Vec<String> = ahead
            .into_iter()
            .filter(|m| reach(parent, m).contains(from))
            .collect();
        found.insert((parent.join("::"), members));
    }
    found
}

#[test]
fn no_crate_has_a_module_cycle_beyond_the_known_ones() {
    let crates = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let mut found = BTreeSet::new();
    for entry in std::fs::read_dir(&crates).expect("crates folder").flatten() {
        let src = entry.path().join("src");
        if src.is_dir() {
            let name = entry.file_name().to_string_lossy().into_owned();
            for (parent, members) in cycles(&src) {
                found.insert((name.clone(), parent, members));
            }
        }
    }
    let known: BTreeSet<(String, String, Vec<String>)> = KNOWN
        .iter()
        .map(|(krate, parent, members)| {
            let members = members.iter().map(|m| m.to_string()).collect();
            (krate.to_string(), parent.to_string(), members)
        })
        .collect();
    let new: Vec<_> = found.difference(&known).collect();
    assert!(
        new.is_empty(),
        "module cycles (crate, parent, members): {new:?}"
    );
    let gone: Vec<_> = known.difference(&found).collect();
    assert!(
        gone.is_empty(),
        "these known cycles are gone: remove them from KNOWN: {gone:?}"
    );
}

#[test]
fn the_check_sees_a_cycle_through_use_trees_re_exports_and_inline_modules() {
    let dir = tempfile::tempdir().expect("temp dir");
    let src = dir.path();
    let write = |file: &str, text: &str| {
        let path = src.join(file);
        std::fs::create_dir_all(path.parent().unwrap()).unwrap();
        std::fs::write(path, text).unwrap();
    };
    write(
        "lib.rs",
        "pub mod a;\npub mod b;\npub mod c;\npub use c::deep::Thing;\n",
    );
    write("a.rs", "use crate::{b::{One, Two as Three}};\n");
    write(
        "b.rs",
        "// use crate::a; (a comment)\nconst S: &str = \"crate::a::X\";\n",
    );
    write("c/mod.rs", "pub mod deep;\n");
    write("c/deep.rs", "pub struct Thing;\n");
    assert!(cycles(src).is_empty());
    write("b.rs", "mod tests {\n    use super::super::a::Thing;\n}\n");
    assert_eq!(
        cycles(src),
        BTreeSet::from([(String::new(), vec!["a".to_string(), "b".to_string()])])
    );
    write("b.rs", "fn f() -> crate::Thing { crate::Thing }\n");
    write("c/deep.rs", "pub struct Thing(crate::a::Missing);\n");
    let abc = ["a", "b", "c"].map(String::from).to_vec();
    assert_eq!(cycles(src), BTreeSet::from([(String::new(), abc)]));
    write("a.rs", "fn g() { let _ = crate::Thing; }\n");
    let ac = ["a", "c"].map(String::from).to_vec();
    assert_eq!(cycles(src), BTreeSet::from([(String::new(), ac)]));
}

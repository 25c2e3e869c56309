//! The README's drawing of the code layout matches the Cargo files: every crate that another
//! depends on is drawn once, every drawn name is a workspace crate, and every line drawn under
//! another is a crate the one above lists in its `[dependencies]`. A crate left out of the
//! drawing may only be a dev-dependency (the README says so in the text under it).

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// The workspace root (two folders above this crate).
fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn read(path: &Path) -> String {
    std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// The workspace members' folder names (`crates/NAME`), from the root `Cargo.toml`.
fn members() -> Vec<String> {
    let text = read(&root().join("Cargo.toml"));
    let start = text
        .find("members = [")
        .expect("the root Cargo.toml lists its members");
    let list = &text[start..start + text[start..].find(']').expect("a closed members list")];
    list.split('"')
        .skip(1)
        .step_by(2)
        .map(|path| path.trim_start_matches("crates/").to_string())
        .collect()
}

/// The keys of a `Cargo.toml`'s `[dependencies]` table (`data.workspace = true` -> `data`).
fn dependencies(manifest: &str) -> BTreeSet<String> {
    let mut inside = false;
    let mut names = BTreeSet::new();
    for line in manifest.lines().map(str::trim) {
        if line.starts_with('[') {
            inside = line == "[dependencies]";
        } else if inside && !line.is_empty() && !line.starts_with('#') {
            let key = line.split(['=', '.']).next().unwrap_or("").trim();
            names.insert(key.to_string());
        }
    }
    names
}

/// The drawing under `## Layout of the code`: (depth, crate name) per line, depth being the
/// column of the name.
fn drawing(readme: &str) -> Vec<(usize, String)> {
    let section = readme
        .find("## Layout of the code")
        .expect("the README has a section `## Layout of the code`");
    let after = &readme[section..];
    let open = after.find("```").expect("the section opens a code block") + 3;
    let body = &after[open..];
    let body = &body[body.find('\n').unwrap_or(0)..body.find("```").expect("a closed block")];
    body.lines()
        .filter(|line| !line.trim().is_empty())
        .map(|line| {
            let chars: Vec<char> = line.chars().collect();
            let depth = chars
                .iter()
                .position(|c| c.is_ascii_alphanumeric())
                .unwrap_or_else(|| panic!("a drawing line without a name: {line:?}"));
            let name: String = chars[depth..]
                .iter()
                .take_while(|c| c.is_ascii_alphanumeric() || **c == '_')
                .collect();
            (depth, name)
        })
        .collect()
}

#[test]
fn the_readme_layout_drawing_matches_the_cargo_files() {
    let members = members();
    let deps: BTreeMap<String, BTreeSet<String>> = members
        .iter()
        .map(|m| {
            let manifest = read(&root().join("crates").join(m).join("Cargo.toml"));
            (m.clone(), dependencies(&manifest))
        })
        .collect();
    let lines = drawing(&read(&root().join("README.md")));
    assert!(!lines.is_empty(), "the layout drawing is empty");

    let mut drawn = BTreeSet::new();
    for (i, (depth, name)) in lines.iter().enumerate() {
        assert!(
            members.contains(name),
            "the README draws `{name}`, which is no workspace crate (members: {members:?})"
        );
        assert!(
            drawn.insert(name.clone()),
            "the README draws `{name}` twice"
        );
        if let Some((_, parent)) = lines[..i].iter().rev().find(|(d, _)| d < depth) {
            assert!(
                deps[parent].contains(name),
                "the README draws `{name}` under `{parent}`, which does not depend on it \
                 ({parent}'s dependencies: {:?})",
                deps[parent]
            );
        } else {
            assert_eq!(
                i, 0,
                "`{name}` is drawn at the top level beside the first line"
            );
        }
    }
    for member in &members {
        if drawn.contains(member) {
            continue;
        }
        let users: Vec<&String> = deps
            .iter()
            .filter(|(_, d)| d.contains(member))
            .map(|(user, _)| user)
            .collect();
        assert!(
            users.is_empty(),
            "`{member}` is missing from the README's layout drawing, and {users:?} depend on it"
        );
    }
}

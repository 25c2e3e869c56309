//! Checks of the documents against the binary's own argument definitions: `docs/cli.md` is
//! every command's `--help` as they make it, and every `bkind3d` command in a shell block of
//! the README or of `docs/` parses, so that a renamed or removed flag fails the tests.
//! `BKIND3D_WRITE_REFERENCE=1 cargo test -p bkind3d reference` rewrites `docs/cli.md`.

use crate::Cli;
use clap::error::ErrorKind;
use clap::{CommandFactory, Parser};
use std::path::{Path, PathBuf};

/// The workspace root (two folders above this crate).
fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn read(path: &Path) -> String {
    std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// `docs/cli.md` as the argument definitions make it: one section per command, subcommands
/// after their parent.
fn reference() -> String {
    let mut cli = Cli::command();
    cli.build();
    let mut text = String::from(
        "# Command reference\n\nEvery command's `--help`, made from the binary's argument \
         definitions:\n`cargo test -p bkind3d reference` fails when this file is not current, \
         and\n`BKIND3D_WRITE_REFERENCE=1 cargo test -p bkind3d reference` rewrites it.\n",
    );
    add_sections(&mut cli, &mut text);
    text
}

fn add_sections(command: &mut clap::Command, text: &mut String) {
    let name = command
        .get_bin_name()
        .unwrap_or(command.get_name())
        .to_string();
    let help = command.render_long_help().to_string();
    let help: Vec<&str> = help.lines().map(str::trim_end).collect();
    text.push_str(&format!(
        "\n## `{name}`\n\n```text\n{}\n```\n",
        help.join("\n").trim_end()
    ));
    for sub in command.get_subcommands_mut() {
        if sub.get_name() != "help" {
            add_sections(sub, text);
        }
    }
}

/// The logical lines of the shell blocks (```` ```sh ````, `bash`, `shell`, `console`) of a
/// Markdown text, continuation lines (`\` at the end) joined: (1-based line of the first,
/// text).
fn shell_lines(markdown: &str) -> Vec<(usize, String)> {
    let mut lines = Vec::new();
    let mut inside = false;
    let mut pending: Option<(usize, String)> = None;
    for (index, line) in markdown.lines().enumerate() {
        let trimmed = line.trim_start();
        if let Some(info) = trimmed.strip_prefix("```") {
            inside = !inside && matches!(info.trim(), "sh" | "bash" | "shell" | "console");
            continue;
        }
        if !inside {
            continue;
        }
        let line = line.strip_prefix("$ ").unwrap_or(line);
        let (start, mut joined) = pending.take().unwrap_or((index + 1, String::new()));
        match line.strip_suffix('\\') {
            Some(head) => {
                joined.push_str(head);
                joined.push(' ');
                pending = Some((start, joined));
            }
            None => {
                joined.push_str(line);
                lines.push((start, joined));
            }
        }
    }
    lines
}

/// The `bkind3d` invocations of one shell line (comments dropped, split at `&&`, `||`, `;`
/// and `|`, leading `VAR=value` assignments skipped), each as its words.
fn invocations(line: &str) -> Vec<Vec<String>> {
    let words = shlex::split(line).unwrap_or_default();
    words
        .split(|w| matches!(w.as_str(), "&&" | "||" | ";" | "|"))
        .filter_map(|command| {
            let start = command.iter().position(|w| !is_assignment(w))?;
            let program = &command[start];
            (program == "bkind3d" || program.ends_with("/bkind3d"))
                .then(|| command[start..].to_vec())
        })
        .collect()
}

fn is_assignment(word: &str) -> bool {
    word.split_once('=').is_some_and(|(name, _)| {
        !name.is_empty()
            && name
                .chars()
                .all(|c| c.is_ascii_uppercase() || c.is_ascii_digit() || c == '_')
    })
}

/// Why `words` does not parse as a `bkind3d` command line (`None` when it does, or asks for
/// help or the version).
fn parse_problem(words: &[String]) -> Option<String> {
    match Cli::try_parse_from(words) {
        Ok(_) => None,
        Err(e) if matches!(e.kind(), ErrorKind::DisplayHelp | ErrorKind::DisplayVersion) => None,
        Err(e) => Some(e.to_string().lines().next().unwrap_or("").to_string()),
    }
}

/// The Markdown files whose shell blocks are a contract: the README and every file of docs/
/// but the research log (a record of commands run at the time, some since renamed).
fn documents() -> Vec<PathBuf> {
    let mut files = vec![root().join("README.md")];
    let mut docs: Vec<PathBuf> = std::fs::read_dir(root().join("docs"))
        .expect("docs/ exists")
        .map(|entry| entry.expect("a readable docs/ entry").path())
        .filter(|p| p.extension().is_some_and(|e| e == "md"))
        .filter(|p| p.file_name().is_some_and(|n| n != "results-log.md"))
        .collect();
    docs.sort();
    files.extend(docs);
    files
}

#[test]
fn the_command_reference_is_current() {
    let path = root().join("docs/cli.md");
    let made = reference();
    if std::env::var_os("BKIND3D_WRITE_REFERENCE").is_some() {
        std::fs::write(&path, &made).unwrap();
    }
    let written = std::fs::read_to_string(&path).unwrap_or_default();
    assert!(
        written == made,
        "docs/cli.md is not the binary's --help: rewrite it with \
         `BKIND3D_WRITE_REFERENCE=1 cargo test -p bkind3d reference` and commit it"
    );
}

#[test]
fn every_command_in_the_readme_and_the_docs_parses() {
    let mut checked = 0;
    let mut wrong = Vec::new();
    let mut readme = 0;
    for file in documents() {
        for (line, text) in shell_lines(&read(&file)) {
            for words in invocations(&text) {
                checked += 1;
                readme += usize::from(file.ends_with("README.md"));
                if let Some(problem) = parse_problem(&words) {
                    let name = file.strip_prefix(root()).unwrap_or(&file).display();
                    wrong.push(format!("{name}:{line}: `{}`: {problem}", words.join(" ")));
                }
            }
        }
    }
    assert!(
        wrong.is_empty(),
        "commands that do not parse:\n{}",
        wrong.join("\n")
    );
    assert!(
        readme >= 8,
        "only {readme} bkind3d commands found in the README"
    );
    assert!(
        checked >= 20,
        "only {checked} bkind3d commands found in all"
    );
}

#[test]
fn a_renamed_flag_in_a_shell_block_is_found() {
    let markdown = "text\n```sh\nbkind3d train --data d \\\n  --dataset x --out r  # old\n```\n\
                    ```text\nbkind3d train --nonsense\n```\n\
                    ```sh\nsource scripts/env.sh && BKIND3D_X=1 target/release/bkind3d data \
                    info d | head; ls\n```\n";
    let lines = shell_lines(markdown);
    assert_eq!(lines.len(), 2, "{lines:?}");
    assert_eq!(lines[0].0, 3);
    let first = invocations(&lines[0].1);
    assert_eq!(
        first,
        [[
            "bkind3d",
            "train",
            "--data",
            "d",
            "--dataset",
            "x",
            "--out",
            "r"
        ]
        .map(String::from)]
    );
    assert!(parse_problem(&first[0]).is_some_and(|p| p.contains("unexpected argument '--dataset'")));
    let second = invocations(&lines[1].1);
    assert_eq!(second.len(), 1, "{second:?}");
    assert_eq!(second[0][0], "target/release/bkind3d");
    assert_eq!(parse_problem(&second[0]), None);
    assert_eq!(
        parse_problem(&["bkind3d", "train", "--help"].map(String::from)),
        None
    );
}

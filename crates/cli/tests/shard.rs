//! `predict --shard I/N` and `merge`: shards run as concurrent processes, each predicting
//! its chunks into `OUT.shards`, and the merge writes a predictions folder byte-identical to
//! one `predict`'s; a merge with chunks missing is refused and names them, a shard that was
//! already done is skipped, and a shard cutting the work otherwise is refused. The same for
//! `locate --shard I/N` and `locate --merge`.

mod common;

use common::{bkind3d, fail, succeed, synth_of, train_args};
use std::collections::BTreeMap;
use std::path::Path;

/// Every file under `dir` by its path relative to `dir`, with its bytes.
fn files_of(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    let mut found = BTreeMap::new();
    let mut pending = vec![dir.to_path_buf()];
    while let Some(folder) = pending.pop() {
        for entry in std::fs::read_dir(&folder).unwrap() {
            let path = entry.unwrap().path();
            if path.is_dir() {
                pending.push(path);
            } else {
                let name = path.strip_prefix(dir).unwrap().display().to_string();
                found.insert(name, std::fs::read(&path).unwrap());
            }
        }
    }
    found
}

/// Runs `bkind3d` with each of `commands` in `root` as concurrent processes; checks each
/// succeeded and returns their standard errors.
fn run_side_by_side(commands: &[Vec<&str>], root: &Path) -> Vec<String> {
    let children: Vec<_> = commands
        .iter()
        .map(|args| {
            common::command(args, &root.join("frame-store"), Some(root))
                .stderr(std::process::Stdio::piped())
                .spawn()
                .unwrap()
        })
        .collect();
    children
        .into_iter()
        .map(|child| {
            let output = child.wait_with_output().unwrap();
            let stderr = String::from_utf8_lossy(&output.stderr).into_owned();
            assert!(output.status.success(), "{stderr}");
            stderr
        })
        .collect()
}

/// Checks the folders `one` and `other` hold the same files with the same bytes; returns
/// both listings.
fn assert_same_files(
    one: &Path,
    other: &Path,
) -> (BTreeMap<String, Vec<u8>>, BTreeMap<String, Vec<u8>>) {
    let (a, b) = (files_of(one), files_of(other));
    assert_eq!(a.keys().collect::<Vec<_>>(), b.keys().collect::<Vec<_>>());
    for (name, bytes) in &a {
        assert!(b[name] == *bytes, "{name} differs");
    }
    (a, b)
}

fn shard_args<'a>(shard: &'a str, chunk: &'a str) -> Vec<&'a str> {
    vec![
        "predict",
        "--run",
        "run",
        "--out",
        "parts",
        "--device",
        "cpu",
        "--shard",
        shard,
        "--chunk-frames",
        chunk,
    ]
}

#[test]
fn shards_merge_into_the_folder_one_predict_writes() {
    let dir = tempfile::tempdir().unwrap();
    let root = dir.path();
    succeed(&synth_of("synth", "40", "2", "32x32"), root);
    let train = train_args(&root.join("synth"), &root.join("run"), 2, &[]);
    succeed(&train.iter().map(String::as_str).collect::<Vec<_>>(), root);
    let whole = [
        "predict", "--run", "run", "--out", "whole", "--device", "cpu",
    ];
    succeed(&whole, root);

    let at = |step: &'static str| {
        let mut args = whole.to_vec();
        args[4] = "early";
        args.extend(["--step", step]);
        args
    };
    succeed(&at("2"), root);
    let npz = |dir: &str| std::fs::read(root.join(dir).join("s01-d1.npz")).unwrap();
    assert!(
        npz("early") == npz("whole"),
        "the last checkpoint holds the final weights"
    );
    let message = fail(&at("5"), root);
    assert!(
        message.contains("no checkpoint of step 5") && message.contains("steps: 2"),
        "{message}"
    );

    let merge = ["merge", "--run", "run", "--out", "parts", "--device", "cpu"];
    let message = fail(&merge, root);
    assert!(message.contains("no shard has run"), "{message}");
    // Two sessions of 40 frames in chunks of 16: 3 chunks each, 6 in all; shard 0 of 3 takes
    // chunks 0 and 3.
    let first = succeed(&shard_args("0/3", "16"), root);
    assert!(!root.join("parts").exists(), "{first}");
    let message = fail(&merge, root);
    assert!(
        message.contains("4 of 6 chunks are not predicted yet") && message.contains("frames 16-32"),
        "{message}"
    );

    let shards: Vec<Vec<&str>> = ["0/3", "1/3", "2/3"]
        .iter()
        .map(|shard| shard_args(shard, "16"))
        .collect();
    for stderr in run_side_by_side(&shards, root) {
        assert!(stderr.contains("chunk(s) predicted"), "{stderr}");
    }
    let again = bkind3d(&shard_args("0/3", "16"), root);
    let stderr = String::from_utf8_lossy(&again.stderr);
    assert!(
        stderr.contains("0 chunk(s) predicted, 2 already there"),
        "{stderr}"
    );

    succeed(&merge, root);
    let (one, _) = assert_same_files(&root.join("whole"), &root.join("parts"));
    assert!(one.keys().any(|name| name.ends_with(".npz")));

    let message = fail(&shard_args("1/3", "32"), root);
    assert!(message.contains("chunks of 16 frames, not 32"), "{message}");
    let message = fail(&shard_args("3/3", "16"), root);
    assert!(message.contains("0 <= I < N"), "{message}");
    let message = fail(&shard_args("0/3", "24"), root);
    assert!(message.contains("multiple of the batch"), "{message}");
    let chunks = files_of(&root.join("parts.shards"));
    let count = chunks
        .keys()
        .filter(|name| name.starts_with("chunk-"))
        .count();
    assert_eq!(count, 6, "{:?}", chunks.keys().collect::<Vec<_>>());
}

fn locate_args<'a>(out: &'a str, extra: &[&'a str]) -> Vec<&'a str> {
    let mut args = vec!["locate", "--data", "synth", "--out", out];
    args.extend_from_slice(extra);
    args
}

#[test]
fn located_shards_merge_into_the_tracks_one_locate_writes() {
    let dir = tempfile::tempdir().unwrap();
    let root = dir.path();
    succeed(&synth_of("synth", "40", "3", "48x48"), root);
    succeed(&locate_args("whole", &[]), root);

    let merge = locate_args("parts", &["--merge"]);
    let message = fail(&merge, root);
    assert!(message.contains("no shard has run"), "{message}");
    // Two sessions of 40 measured frames in chunks of 16: 6 chunks; shard 0 of 3 takes 0 and 3.
    let shard = |i: &'static str| locate_args("parts", &["--shard", i, "--chunk-frames", "16"]);
    succeed(&shard("0/3"), root);
    assert!(!root.join("parts").exists());
    let message = fail(&merge, root);
    assert!(
        message.contains("4 of 6 chunks are not located yet")
            && message.contains("measured frames 16-32"),
        "{message}"
    );
    let shards: Vec<Vec<&str>> = ["0/3", "1/3", "2/3"].into_iter().map(shard).collect();
    for stderr in run_side_by_side(&shards, root) {
        assert!(stderr.contains("chunk(s) located"), "{stderr}");
    }
    let again = bkind3d(&shard("1/3"), root);
    let stderr = String::from_utf8_lossy(&again.stderr);
    assert!(
        stderr.contains("0 chunk(s) located, 2 already there"),
        "{stderr}"
    );

    let message = fail(
        &locate_args("parts", &["--merge", "--frame-step", "2"]),
        root,
    );
    assert!(message.contains("other options"), "{message}");
    let message = fail(
        &locate_args("parts", &["--shard", "0/3", "--chunk-frames", "8"]),
        root,
    );
    assert!(
        message.contains("chunks of 16 measured frames, not 8"),
        "{message}"
    );
    succeed(&merge, root);
    let (one, merged) = assert_same_files(&root.join("whole"), &root.join("parts"));
    assert_eq!(one.keys().filter(|n| n.ends_with(".csv")).count(), 2);

    let chunks = files_of(&root.join("parts.shards"));
    let first = chunks.keys().find(|n| n.starts_with("chunk-")).unwrap();
    std::fs::write(root.join("parts.shards").join(first), "{\"session\": 3").unwrap();
    let message = fail(&merge, root);
    assert!(
        message.contains(first.as_str()) && message.contains("not a chunk of subject measurements"),
        "{message}"
    );
    assert!(
        files_of(&root.join("parts")) == merged,
        "a failed merge leaves the tracks"
    );
}

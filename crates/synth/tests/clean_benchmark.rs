//! The clean benchmark is the generator as it was before the realism options came: the same
//! seed writes the same bytes (ground truth, frames, calibration, config) as that generator
//! did. The digests were recorded from it; the README, the split and the skeleton file, which
//! describe the newer options, the validation sessions and the newer behaviour channels, are
//! left out, and so is the output marker (`.bkind3d-output`, the list of the files `synth`
//! wrote, which the output rule added after the digests were recorded).

use sha2::{Digest, Sha256};
use std::path::Path;
use synth::{Realism, SynthConfig};

fn digest_of(root: &Path) -> String {
    let mut files = Vec::new();
    let mut stack = vec![root.to_path_buf()];
    while let Some(dir) = stack.pop() {
        for entry in std::fs::read_dir(&dir).unwrap() {
            let path = entry.unwrap().path();
            if path.is_dir() {
                stack.push(path);
            } else {
                let name = path.strip_prefix(root).unwrap().display().to_string();
                if ![
                    "README.md",
                    "split.toml",
                    "skeleton.toml",
                    ".bkind3d-output",
                ]
                .contains(&name.as_str())
                {
                    files.push((name, std::fs::read(&path).unwrap()));
                }
            }
        }
    }
    files.sort();
    let mut hasher = Sha256::new();
    for (name, bytes) in &files {
        hasher.update(name.as_bytes());
        hasher.update((bytes.len() as u64).to_le_bytes());
        hasher.update(bytes);
    }
    format!("{:x}", hasher.finalize())
}

fn clean(skeleton: &str, frames: usize) -> SynthConfig {
    SynthConfig {
        skeleton: skeleton.into(),
        sessions: 3,
        test_sessions: Some(1),
        frames: Some(frames),
        cameras: 2,
        size: [40, 32],
        seed: 11,
        distortion: true,
        realism: Realism::clean(),
        ..SynthConfig::default()
    }
}

#[test]
fn the_clean_benchmark_writes_what_the_generator_wrote_before_realism() {
    let dir = tempfile::tempdir().unwrap();
    for (skeleton, frames, expected) in [
        (
            "rodent",
            240,
            "d4bb3f1eb7da9d99187c128c0660e293ad5ee5b39e485a49701c7a32273c955d",
        ),
        (
            "human",
            120,
            "396f47f5aca5312383d56b81c8da8e39f3ee1398e60f6ebd525b1cb53c0c7d2d",
        ),
    ] {
        let root = dir.path().join(skeleton);
        synth::generate(&clean(skeleton, frames), &root, false, &|_, _| {}).unwrap();
        assert_eq!(digest_of(&root), expected, "{skeleton}");
    }
}

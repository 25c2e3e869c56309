//! The clean benchmark is the generator as it was before the realism options came: the same
//! seed writes the same bytes (ground truth, frames, calibration, config, skeleton) as that
//! generator did. The digests were recorded from it; the README and the split, which
//! describe the newer options and the validation sessions, are left out.

use sha2::{Digest, Sha256};
use std::path::Path;
use synth::SynthConfig;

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
                if name != "README.md" && name != "split.toml" {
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
            "dd7df5754049fd9475177ee2360c0977becfea4261fa97ed8ee7b956eed2ab7a",
        ),
        (
            "human",
            120,
            "a1f8dc4aaf01723fcaeb349d229a292ce2c46f72acf63cd663b40d45599dbcb2",
        ),
    ] {
        let root = dir.path().join(skeleton);
        synth::generate(&clean(skeleton, frames), &root, false, &|_, _| {}).unwrap();
        assert_eq!(digest_of(&root), expected, "{skeleton}");
    }
}

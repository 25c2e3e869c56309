//! The fixed predictions folders that `examples/write_predictions_samples.rs` wrote once for
//! `tools/check_predictions_exports.py` (anipose, keypoint-MoSeq, nwbinspector, dandi,
//! movement), and the tests write again to compare with what those tools read then. Shared
//! through `#[path]` by the tests and the example; not every user uses every item.
#![allow(dead_code)]

use geometry::nalgebra::{Point3, Vector3};
use geometry::Camera;
use predictions::{Format, Metadata, PredictionsWriter, SessionInput};
use std::path::{Path, PathBuf};

/// Where the committed fixtures are.
pub fn fixtures() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures")
}

/// A committed JSON fixture.
pub fn fixture(name: &str) -> serde_json::Value {
    let path = fixtures().join(name);
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path:?}: {e}"));
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{path:?}: {e}"))
}

/// Keypoints of the samples, as a BKinD-3D run on mice finds them.
pub const KEYPOINTS: usize = 10;

/// The sessions: a flat name and one in a subfolder (as Human3.6M names them), frames.
pub const SESSIONS: [(&str, usize); 2] = [("s01-d1", 120), ("S9/Walking-1", 60)];

/// Three cameras around the arena, 350 mm above its floor, looking at its centre.
pub fn cameras() -> Vec<Camera> {
    [("cam_1", 0.0), ("cam_2", 2.1), ("cam_3", 4.2)]
        .into_iter()
        .map(|(name, angle): (&str, f64)| {
            Camera::look_at(
                name,
                [320, 240],
                geometry::intrinsics(400.0, 400.0, 159.5, 119.5),
                Point3::new(600.0 * angle.cos(), 600.0 * angle.sin(), 350.0),
                Point3::new(0.0, 0.0, 30.0),
                Vector3::z(),
            )
        })
        .collect()
}

/// Every pair of keypoints with a learned weight: a chain 0-1-...-9 strong, the rest weak.
pub fn edges() -> (Vec<[usize; 2]>, Vec<f64>) {
    let edges: Vec<[usize; 2]> = (0..KEYPOINTS)
        .flat_map(|a| (a + 1..KEYPOINTS).map(move |b| [a, b]))
        .collect();
    let weights = edges
        .iter()
        .map(|&[a, b]| {
            let base = if b == a + 1 {
                2.0
            } else {
                0.5 / (b - a) as f64
            };
            base + 0.01 * ((7 * a + 3 * b) % 5) as f64
        })
        .collect();
    (edges, weights)
}

/// One session's keypoints: a body walking round the arena, keypoints along it with a
/// wiggle, keypoint 3 unknown for 4 frames of the first session; confidences in (0, 1].
pub fn session(index: usize) -> SessionInput {
    let (name, frames) = SESSIONS[index];
    let mut positions = Vec::with_capacity(frames * KEYPOINTS);
    let mut confidence = Vec::with_capacity(frames * KEYPOINTS);
    for t in 0..frames {
        let phase = t as f64 / 30.0 + index as f64;
        let (cx, cy) = (150.0 * phase.cos(), 150.0 * phase.sin());
        for k in 0..KEYPOINTS {
            let along = k as f64 * 12.0;
            let wiggle = 4.0 * (phase * 3.0 + k as f64).sin();
            let missing = index == 0 && k == 3 && (40..44).contains(&t);
            positions.push(if missing {
                [f64::NAN; 3]
            } else {
                [
                    cx - along * phase.sin() + wiggle,
                    cy + along * phase.cos(),
                    20.0 + 2.0 * k as f64 + wiggle / 2.0,
                ]
            });
            confidence.push(if missing {
                f64::NAN
            } else {
                0.25 + 0.5 * (0.5 + 0.5 * (phase + k as f64).sin())
            });
        }
    }
    SessionInput {
        session: name.into(),
        frames,
        positions,
        confidence,
        cameras: cameras(),
        subject: if index == 0 { "mouse-7" } else { "S9" }.into(),
    }
}

/// The folder spec of the samples: every format, 30 fps, millimetres, `metadata`.
pub fn spec(metadata: Metadata) -> predictions::FolderSpec {
    let (edges, edge_weights) = edges();
    predictions::FolderSpec {
        formats: Format::ALL.to_vec(),
        run: "run".into(),
        weights: "run/final.json".into(),
        step: 3000,
        data: "data".into(),
        cameras: cameras(),
        keypoints: KEYPOINTS,
        edges,
        edge_weights,
        fps: 30.0,
        unit: Some("mm".into()),
        metadata,
        smoothing: Default::default(),
    }
}

/// The metadata of the described sample: `tests/fixtures/metadata.toml`, read as `predict`
/// reads a dataset's.
pub fn described() -> Metadata {
    let names: Vec<&str> = SESSIONS.iter().map(|(name, _)| *name).collect();
    Metadata::read(&fixtures(), &names).unwrap()
}

/// Writes the sample predictions folder `out` (and `out-dlc3d` beside it) with `metadata`.
pub fn write_sample(out: &Path, metadata: Metadata) {
    let mut writer = PredictionsWriter::create(out, spec(metadata)).unwrap();
    for index in 0..SESSIONS.len() {
        writer.add(session(index)).unwrap();
    }
    writer.finish().unwrap();
}

/// The SHA-256 of a file, in hex.
pub fn sha256(path: &Path) -> String {
    use sha2::Digest;
    let bytes = std::fs::read(path).unwrap_or_else(|e| panic!("{path:?}: {e}"));
    sha2::Sha256::digest(bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

/// Every file below `folder`, relative to it, sorted, `/`-separated, except the folder's
/// output marker (`files::output::MARKER`): the field's tools were run on folders written
/// before folders carried one, and they read files by extension, which the marker has none
/// of.
pub fn listing(folder: &Path) -> Vec<String> {
    fn walk(root: &Path, folder: &Path, found: &mut Vec<String>) {
        for entry in std::fs::read_dir(folder).unwrap() {
            let path = entry.unwrap().path();
            if path.is_dir() {
                walk(root, &path, found);
            } else if path.file_name() != Some(std::ffi::OsStr::new(files::output::MARKER)) {
                let relative = path.strip_prefix(root).unwrap();
                let parts: Vec<String> = relative
                    .components()
                    .map(|c| c.as_os_str().to_string_lossy().into_owned())
                    .collect();
                found.push(parts.join("/"));
            }
        }
    }
    let mut found = Vec::new();
    walk(folder, folder, &mut found);
    found.sort();
    found
}

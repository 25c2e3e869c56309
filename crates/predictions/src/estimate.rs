//! The bytes a predictions folder will take, estimated before its first frame is predicted
//! (so that `predict` refuses a full disk before any work): per format, bytes per keypoint
//! and frame, per frame and per file, from the longest text a number takes in the CSVs
//! (26 characters: a coordinate or a tiny confidence with every digit) and the arrays of
//! the binary files.

use crate::{FolderSpec, Format};
use std::path::Path;

/// Bytes of one format: per keypoint per frame, per frame, per keypoint per file (headers,
/// series), per file.
struct Cost {
    keypoint_frame: u128,
    frame: u128,
    keypoint: u128,
    file: u128,
}

/// What each format costs (upper-ish, see the tests for what real files take).
fn cost(format: Format) -> Cost {
    match format {
        // x, y, z and score of up to 26 characters, error and ncams, with their commas; the
        // identity matrix, centre and frame number; six named columns per keypoint.
        Format::Anipose => Cost {
            keypoint_frame: 4 * 27 + 10,
            frame: 48,
            keypoint: 6 * 24,
            file: 256,
        },
        // float64 positions and confidence, int64 frames; names, edges, cameras, headers.
        Format::Npz => Cost {
            keypoint_frame: 4 * 8,
            frame: 8,
            keypoint: 256,
            file: 16 << 10,
        },
        // float64 positions, confidence and timestamps per series; HDF5's tables and the
        // NWB attributes, per series and per file.
        Format::Nwb => Cost {
            keypoint_frame: 5 * 8,
            frame: 8,
            keypoint: 8 << 10,
            file: 256 << 10,
        },
        // x, y, z of up to 26 characters, the frame number; three header rows.
        Format::Dlc3d => Cost {
            keypoint_frame: 3 * 27,
            frame: 12,
            keypoint: 3 * 40,
            file: 128,
        },
    }
}

impl FolderSpec {
    /// Bytes the folder (and the DeepLabCut-3D one beside it) takes with one session of each
    /// of `frames` frames, in this spec's formats: every session's files, the skeleton and
    /// the manifest.
    pub fn disk_bytes(&self, frames: &[usize]) -> u128 {
        let keypoints = self.keypoints as u128;
        let sessions = frames.len() as u128;
        let all_frames: u128 = frames.iter().map(|&t| t as u128).sum();
        let mut formats = self.formats.clone();
        formats.sort();
        formats.dedup();
        let files: u128 = formats
            .into_iter()
            .map(cost)
            .map(|c| {
                all_frames * (keypoints * c.keypoint_frame + c.frame)
                    + sessions * (keypoints * c.keypoint + c.file)
            })
            .sum();
        // skeleton.toml (an edge a line), manifest.toml (a session a line), the marker.
        files + 4096 + 96 * self.edges.len() as u128 + 128 * sessions
    }

    /// What writing the folder `out` with sessions of `frames` frames needs on disk.
    pub fn disk_need(&self, out: &Path, frames: &[usize]) -> files::DiskNeed {
        let names: Vec<&str> = Format::ALL
            .iter()
            .filter(|f| self.formats.contains(f))
            .map(|f| f.name())
            .collect();
        files::DiskNeed {
            path: out.to_path_buf(),
            bytes: self.disk_bytes(frames),
            what: format!(
                "the keypoints of {} session(s), {} frames, as {}",
                frames.len(),
                frames.iter().sum::<usize>(),
                names.join(", ")
            ),
            advice: "write fewer --format".into(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::metadata::Metadata;
    use crate::write::tests::camera;
    use crate::{PredictionsWriter, SessionInput};

    fn spec(formats: Vec<Format>, keypoints: usize) -> FolderSpec {
        FolderSpec {
            formats,
            run: "run".into(),
            weights: "run/final.json".into(),
            step: 7,
            data: "data".into(),
            cameras: vec![camera("cam_1", -100.0), camera("cam_2", 100.0)],
            keypoints,
            edges: (1..keypoints).map(|k| [k - 1, k]).collect(),
            edge_weights: vec![0.5; keypoints - 1],
            fps: 30.0,
            unit: Some("mm".into()),
            metadata: Metadata::default(),
            smoothing: Default::default(),
        }
    }

    #[test]
    fn an_anipose_session_is_counted_by_hand() {
        // 10 frames of 2 keypoints: 10 x (2 x 118 + 48) + (2 x 144 + 256), + 4096 + one edge
        // + one session.
        let bytes = spec(vec![Format::Anipose, Format::Anipose], 2).disk_bytes(&[10]);
        assert_eq!(
            bytes,
            10 * (2 * 118 + 48) + (2 * 144 + 256) + 4096 + 96 + 128
        );
        let need = spec(vec![Format::Anipose, Format::Npz], 2).disk_need(Path::new("p"), &[4, 6]);
        assert_eq!(
            need.what,
            "the keypoints of 2 session(s), 10 frames, as anipose, npz"
        );
    }

    /// Bytes of every file below `dir`.
    fn bytes_below(dir: &Path) -> u128 {
        std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().path())
            .map(|p| match p.is_dir() {
                true => bytes_below(&p),
                false => u128::from(p.metadata().unwrap().len()),
            })
            .sum()
    }

    #[test]
    fn each_format_takes_less_than_its_estimate_and_more_than_a_third_of_it() {
        let (frames, keypoints) = (300, 6);
        for format in Format::ALL {
            let dir = tempfile::tempdir().unwrap();
            let out = dir.path().join("predictions");
            let spec = spec(vec![format], keypoints);
            let mut writer = PredictionsWriter::create(&out, spec.clone()).unwrap();
            // Numbers with every digit: the longest text the CSVs hold.
            let positions = (0..frames * keypoints)
                .map(|i| [-1_234.567_890_123_4 - i as f64 / 7.0, 0.1 / 3.0, 1e3 / 7.0])
                .collect();
            writer
                .add(SessionInput {
                    session: "s01".into(),
                    frames,
                    positions,
                    confidence: (0..frames * keypoints)
                        .map(|i| 1.0 / (3.0 + i as f64))
                        .collect(),
                    cameras: spec.cameras.clone(),
                    subject: "s01".into(),
                })
                .unwrap();
            writer.finish().unwrap();
            let written = bytes_below(dir.path());
            let estimate = spec.disk_bytes(&[frames]);
            eprintln!("{format:?}: {written} bytes written, {estimate} estimated");
            assert!(
                written <= estimate && 3 * written >= estimate,
                "{format:?}: {written} bytes written, {estimate} estimated"
            );
        }
    }
}

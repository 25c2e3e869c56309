//! Writing a predictions folder: staged under a temporary name beside its final one, each
//! session's files written as the session is predicted, then the skeleton and the manifest,
//! then swapped into place whole (an old folder is replaced only then), so that a failed or
//! interrupted prediction never leaves a mix of old and new sessions. The DeepLabCut-3D
//! folder beside it ([`crate::format::dlc3d_folder`]) is staged and swapped the same way,
//! right after.

use crate::nwb::{write_session_nwb, Seen};
use crate::spec::FolderSpec;
use crate::{Format, Manifest, PredictionsError, MANIFEST, SCORER, SKELETON};
use geometry::Camera;
use pose::{KeypointArchive, LearnedSkeleton, PoseSequence};
use std::path::{Path, PathBuf};

/// One session's keypoints as predicted, and what the files record of the session.
#[derive(Clone, Debug)]
pub struct SessionInput {
    /// Session name.
    pub session: String,
    /// Frames T of the session.
    pub frames: usize,
    /// `[T * J]` world points, row-major (frame, then keypoint).
    pub positions: Vec<[f64; 3]>,
    /// `[T * J]` peak voxel probability of each keypoint's 3D heatmap.
    pub confidence: Vec<f64>,
    /// The session's own calibration of the cameras used, in the order of
    /// [`FolderSpec::cameras`] (the NWB file records it).
    pub cameras: Vec<Camera>,
    /// The session's subject (the NWB file records it).
    pub subject: String,
}

/// The predictions of one session.
#[derive(Clone, Debug, PartialEq)]
pub struct SessionPrediction {
    /// Session name.
    pub session: String,
    /// Keypoints of every frame (`kp00`, `kp01`, ...), world units.
    pub poses: PoseSequence,
    /// `[T * J]` peak voxel probability per keypoint.
    pub confidence: Vec<f64>,
}

/// A predictions folder being written: nothing is seen under its final name before
/// [`PredictionsWriter::finish`]; dropped before that, it leaves the old folder as it was.
pub struct PredictionsWriter {
    spec: FolderSpec,
    staged: files::StagedDir,
    /// The DeepLabCut-3D folder, when that format is asked for.
    dlc3d: Option<files::StagedDir>,
    names: Vec<String>,
    sessions: Vec<SessionPrediction>,
}

impl PredictionsWriter {
    /// Starts the folder `out` described by `spec` (its formats in the order of
    /// [`Format::ALL`]).
    pub fn create(out: &Path, mut spec: FolderSpec) -> Result<Self, PredictionsError> {
        spec.formats = Format::ALL
            .into_iter()
            .filter(|f| spec.formats.contains(f))
            .collect();
        if spec.formats.is_empty() {
            return Err(PredictionsError::NoFormat);
        }
        spec.smoothing.check(spec.fps)?;
        adopt_unmarked(out)?;
        let staged = files::StagedDir::new(out, crate::PREDICT)?;
        let dlc3d = match spec.formats.contains(&Format::Dlc3d) {
            true => Some(files::StagedDir::new(
                &crate::format::dlc3d_folder(out),
                crate::PREDICT,
            )?),
            false => None,
        };
        Ok(PredictionsWriter {
            names: PoseSequence::keypoint_names(spec.keypoints),
            spec,
            staged,
            dlc3d,
            sessions: Vec::new(),
        })
    }

    /// Writes one session's file in every format.
    pub fn add(&mut self, input: SessionInput) -> Result<(), PredictionsError> {
        let SessionInput {
            session,
            frames,
            positions,
            confidence,
            cameras,
            subject,
        } = input;
        let mut positions = positions;
        self.spec
            .smoothing
            .apply(&mut positions, self.spec.keypoints, self.spec.fps)?;
        let poses = PoseSequence::new(self.names.clone(), (0..frames).collect(), positions)
            .map_err(|source| PredictionsError::Poses {
                what: format!("session {session}"),
                source,
            })?;
        let spec = &self.spec;
        for &format in &spec.formats {
            let folder = match (format, &self.dlc3d) {
                (Format::Dlc3d, Some(dlc3d)) => dlc3d.path(),
                _ => self.staged.path(),
            };
            let path = folder.join(format.file(&session));
            if let Some(parent) = path.parent() {
                std::fs::create_dir_all(parent).map_err(|source| PredictionsError::Io {
                    path: parent.to_path_buf(),
                    source,
                })?;
            }
            match format {
                Format::Anipose => {
                    let table =
                        crate::anipose::pose3d_table(&poses, &confidence, spec.cameras.len());
                    pose::write_pose3d_csv(&path, &table)?;
                }
                Format::Npz => {
                    let archive = KeypointArchive {
                        keypoints: poses.clone(),
                        edges: spec.edges.clone(),
                        edge_weights: spec.edge_weights.clone(),
                        cameras: spec.cameras.clone(),
                    };
                    pose::npz::write_scored_keypoint_archive(&path, &archive, &confidence)?;
                }
                Format::Nwb => {
                    let seen = Seen {
                        session: &session,
                        cameras: &cameras,
                        subject: &subject,
                    };
                    write_session_nwb(&path, spec, &seen, &poses, &confidence)?
                }
                Format::Dlc3d => export::write_dlc3d_csv(&path, &poses, SCORER)
                    .map_err(PredictionsError::Export)?,
            }
        }
        self.sessions.push(SessionPrediction {
            session,
            poses,
            confidence,
        });
        Ok(())
    }

    /// Writes the skeleton measured over every session and the manifest, then puts the
    /// folder in place (replacing an old one), then the DeepLabCut-3D folder beside it;
    /// returns every session's predictions.
    pub fn finish(self) -> Result<Vec<SessionPrediction>, PredictionsError> {
        let spec = &self.spec;
        let pooled: Vec<[f64; 3]> = self
            .sessions
            .iter()
            .flat_map(|p| p.poses.positions.iter().copied())
            .collect();
        let frames = pooled.len() / self.names.len();
        let pooled = PoseSequence::new(self.names.clone(), (0..frames).collect(), pooled).map_err(
            |source| PredictionsError::Poses {
                what: "pooled keypoints".into(),
                source,
            },
        )?;
        let learned = LearnedSkeleton::measure(&pooled, &spec.edges, &spec.edge_weights)
            .ok_or(PredictionsError::SkeletonEdges)?;
        pose::write_skeleton(&self.staged.path().join(SKELETON), &learned)?;
        let manifest = Manifest {
            run: spec.run.clone(),
            weights: spec.weights.clone(),
            step: spec.step,
            data: spec.data.clone(),
            cameras: spec.cameras.iter().map(|c| c.name.clone()).collect(),
            sessions: self.sessions.iter().map(|p| p.session.clone()).collect(),
            keypoints: spec.keypoints,
            formats: spec.formats.clone(),
            smoothing: spec.smoothing,
        };
        let text = toml::to_string_pretty(&manifest).map_err(PredictionsError::ManifestText)?;
        files::write_atomic(&self.staged.path().join(MANIFEST), text.as_bytes())?;
        self.staged.commit()?;
        if let Some(dlc3d) = self.dlc3d {
            dlc3d.commit()?;
        }
        Ok(self.sessions)
    }
}

/// Marks a predictions folder written before folders carried markers as `predict`'s, when its
/// manifest reads and every file in it is one the manifest names (its sessions in its formats,
/// the skeleton, the manifest); any other folder is left for the rule to refuse.
fn adopt_unmarked(out: &Path) -> Result<(), PredictionsError> {
    let Ok(manifest) = Manifest::read(out) else {
        return Ok(());
    };
    let mut own: std::collections::BTreeSet<PathBuf> = manifest
        .sessions
        .iter()
        .flat_map(|s| manifest.formats.iter().map(|f| f.file(s)))
        .collect();
    own.extend([PathBuf::from(MANIFEST), PathBuf::from(SKELETON)]);
    files::output::adopt_unmarked(out, crate::PREDICT, |f| own.contains(f))?;
    Ok(())
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::metadata::Metadata;
    use crate::{read_poses, read_session, Smoothing};
    use geometry::nalgebra::{Point3, Vector3};

    /// The folder of a 7-step run predicting two keypoints joined by one edge, 30 fps, no
    /// unit, no metadata, no smoothing, npz files, from `cameras`.
    fn two_keypoints(cameras: &[Camera]) -> FolderSpec {
        FolderSpec {
            formats: vec![Format::Npz],
            run: "run".into(),
            weights: "run/final.json".into(),
            step: 7,
            data: "data".into(),
            cameras: cameras.to_vec(),
            keypoints: 2,
            edges: vec![[0, 1]],
            edge_weights: vec![0.5],
            fps: 30.0,
            unit: None,
            metadata: Metadata::default(),
            smoothing: Smoothing::None,
        }
    }

    /// A 64x64 camera at `x` looking at the origin (the folder tests' rig).
    pub(crate) fn camera(name: &str, x: f64) -> Camera {
        Camera::look_at(
            name,
            [64, 64],
            geometry::intrinsics(50.0, 50.0, 31.5, 31.5),
            Point3::new(x, -500.0, 200.0),
            Point3::origin(),
            Vector3::z(),
        )
    }

    #[test]
    fn a_folder_reads_back_as_written_and_replaces_the_old_one_only_when_finished() {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("predictions");
        std::fs::create_dir_all(&out).unwrap();
        std::fs::write(out.join("old.csv"), "old").unwrap();
        // An earlier folder of `predict` (its marker lists what it wrote).
        files::output::Marker::listing(&out, crate::PREDICT)
            .unwrap()
            .write(&out)
            .unwrap();
        let cameras = vec![camera("cam_1", -100.0), camera("cam_2", 100.0)];
        let spec = FolderSpec {
            formats: vec![Format::Npz, Format::Anipose, Format::Npz],
            unit: Some("mm".into()),
            ..two_keypoints(&cameras)
        };
        let input = SessionInput {
            session: "s01".into(),
            frames: 3,
            positions: (0..6).map(|i| [i as f64, 1.0, 2.0]).collect(),
            confidence: vec![0.25, 0.5, 0.75, 1.0, 0.125, 0.375],
            cameras,
            subject: "rat1".into(),
        };
        let mut unfinished = PredictionsWriter::create(&out, spec.clone()).unwrap();
        unfinished.add(input.clone()).unwrap();
        drop(unfinished);
        assert!(out.join("old.csv").is_file() && !out.join("s01.npz").exists());

        let mut writer = PredictionsWriter::create(&out, spec.clone()).unwrap();
        writer.add(input.clone()).unwrap();
        let written = writer.finish().unwrap();
        assert!(!out.join("old.csv").exists());
        let manifest = Manifest::read(&out).unwrap();
        assert_eq!(manifest.formats, [Format::Anipose, Format::Npz]);
        assert_eq!(manifest.cameras, ["cam_1", "cam_2"]);
        assert_eq!(
            (manifest.sessions, manifest.keypoints),
            (vec!["s01".into()], 2)
        );
        assert_eq!((manifest.step, manifest.data), (7, "data".into()));

        let archive = read_session(&out, "s01").unwrap().unwrap();
        assert_eq!(archive.source, out.join("s01.npz"));
        assert_eq!(archive.poses, written[0].poses);
        assert_eq!(archive.poses.joint_names, ["kp00", "kp01"]);
        assert_eq!(archive.confidence.as_deref(), Some(&input.confidence[..]));
        assert_eq!(
            (archive.edges.clone(), archive.edge_weights.clone()),
            (vec![[0, 1]], vec![0.5])
        );
        assert_eq!(archive.drawn_edges(), [([0, 1], 1.0)]);
        assert_eq!(read_poses(&out.join("s01.npz")).unwrap(), archive.poses);
        assert_eq!(read_poses(&out.join("s01.csv")).unwrap(), archive.poses);

        std::fs::remove_file(out.join("s01.npz")).unwrap();
        let csv = read_session(&out, "s01").unwrap().unwrap();
        assert_eq!(csv.source, out.join("s01.csv"));
        assert_eq!(
            (&csv.poses, &csv.confidence),
            (&archive.poses, &archive.confidence)
        );
        assert_eq!(
            (csv.edges, csv.edge_weights),
            (archive.edges, archive.edge_weights)
        );
        assert!(read_session(&out, "s02").unwrap().is_none());

        // A folder of an earlier version (no marker) is taken over when all of it is the
        // manifest's; one holding anything else is refused whole.
        std::fs::remove_file(out.join(files::output::MARKER)).unwrap();
        PredictionsWriter::create(&out, spec.clone()).unwrap();
        std::fs::remove_file(out.join(files::output::MARKER)).unwrap();
        std::fs::write(out.join("notes.txt"), "the user's").unwrap();
        let refused = PredictionsWriter::create(&out, spec.clone()).err().unwrap();
        assert!(
            refused.to_string().contains("folder of other files"),
            "{refused}"
        );
        std::fs::remove_file(out.join("notes.txt")).unwrap();

        let none = FolderSpec {
            formats: Vec::new(),
            ..spec
        };
        let refused = PredictionsWriter::create(&out, none).err().unwrap();
        assert!(matches!(refused, PredictionsError::NoFormat), "{refused}");
    }

    #[test]
    fn a_smoothed_folder_holds_the_smoothed_tracks_and_says_how_they_were_smoothed() {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("predictions");
        let cameras = vec![camera("cam_1", -100.0), camera("cam_2", 100.0)];
        let smoothing = Smoothing::butterworth();
        let spec = FolderSpec {
            formats: vec![Format::Npz],
            smoothing,
            ..two_keypoints(&cameras)
        };
        let frames = 40;
        let zigzag: Vec<[f64; 3]> = (0..frames * 2)
            .map(|i| [i as f64, if i % 4 < 2 { 5.0 } else { -5.0 }, 1.0])
            .collect();
        let mut writer = PredictionsWriter::create(&out, spec.clone()).unwrap();
        writer
            .add(SessionInput {
                session: "s01".into(),
                frames,
                positions: zigzag.clone(),
                confidence: vec![1.0; frames * 2],
                cameras: cameras.clone(),
                subject: "s01".into(),
            })
            .unwrap();
        let written = writer.finish().unwrap();
        let mut expected = zigzag.clone();
        smoothing.apply(&mut expected, 2, 30.0).unwrap();
        assert_ne!(expected, zigzag);
        assert_eq!(written[0].poses.positions, expected);
        let read = read_session(&out, "s01").unwrap().unwrap();
        assert_eq!(read.poses.positions, expected);
        let manifest = Manifest::read(&out).unwrap();
        assert_eq!(manifest.smoothing, smoothing);
        let text = std::fs::read_to_string(out.join(MANIFEST)).unwrap();
        assert!(text.contains("method = \"butterworth\""), "{text}");
        // A cut-off the frame rate cannot carry is refused before anything is written.
        let too_high = FolderSpec {
            smoothing: Smoothing::Butterworth {
                cutoff_hz: 15.0,
                order: 4,
            },
            ..spec
        };
        let elsewhere = dir.path().join("other");
        let refused = PredictionsWriter::create(&elsewhere, too_high)
            .err()
            .unwrap();
        assert!(refused.to_string().contains("below 15 Hz"), "{refused}");
        assert!(!elsewhere.exists());
    }

    #[test]
    fn deeplabcut_csvs_go_beside_the_folder_and_only_when_finished() {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("predictions");
        let cameras = vec![camera("cam_1", -100.0), camera("cam_2", 100.0)];
        let spec = FolderSpec {
            formats: vec![Format::Dlc3d],
            keypoints: 1,
            edges: Vec::new(),
            edge_weights: Vec::new(),
            ..two_keypoints(&cameras)
        };
        let input = SessionInput {
            session: "s01".into(),
            frames: 2,
            positions: vec![[1.0, 2.0, 3.0], [4.0, 5.0, 6.0]],
            confidence: vec![0.5, 0.5],
            cameras,
            subject: "s01".into(),
        };
        let mut unfinished = PredictionsWriter::create(&out, spec.clone()).unwrap();
        unfinished.add(input.clone()).unwrap();
        drop(unfinished);
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);

        let mut writer = PredictionsWriter::create(&out, spec).unwrap();
        writer.add(input).unwrap();
        writer.finish().unwrap();
        let beside = crate::format::dlc3d_folder(&out);
        assert_eq!(beside, dir.path().join("predictions-dlc3d"));
        let csv = std::fs::read_to_string(beside.join("s01.csv")).unwrap();
        assert!(csv.starts_with("scorer,bkind3d"), "{csv}");
        assert!(out.join(MANIFEST).is_file() && !out.join("s01.csv").exists());
        assert_eq!(Manifest::read(&out).unwrap().formats, [Format::Dlc3d]);
    }
}

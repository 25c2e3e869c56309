//! Writing a predictions folder: staged under a temporary name beside its final one, each
//! session's files written as the session is predicted, then the skeleton and the manifest,
//! then swapped into place whole (an old folder is replaced only then), so that a failed or
//! interrupted prediction never leaves a mix of old and new sessions.

use crate::{Format, Manifest, PredictionsError, MANIFEST, SCORER, SKELETON};
use geometry::{Camera, Rig};
use pose::{KeypointArchive, LearnedSkeleton, Pose3d, PoseSequence};
use std::path::{Path, PathBuf};

/// What every file of a predictions folder shares: the formats, which weights predicted which
/// data from which cameras, and the learned skeleton.
#[derive(Clone, Debug)]
pub struct FolderSpec {
    /// The per-session files (at least one; repeats ignored).
    pub formats: Vec<Format>,
    /// The run folder whose weights predicted.
    pub run: PathBuf,
    /// The weights' sidecar file.
    pub weights: PathBuf,
    /// Training steps of those weights.
    pub step: u64,
    /// The dataset predicted.
    pub data: PathBuf,
    /// The cameras the keypoints were inferred from, in rig order, as the dataset calibrates
    /// them (each `.npz` holds them, the manifest names them).
    pub cameras: Vec<Camera>,
    /// Keypoints per frame J.
    pub keypoints: usize,
    /// The learned skeleton's keypoint pairs.
    pub edges: Vec<[usize; 2]>,
    /// The weight of each of [`FolderSpec::edges`].
    pub edge_weights: Vec<f64>,
    /// Frames per second of the recording (the NWB timestamps).
    pub fps: f64,
    /// Symbol of the world length unit; `None` where the calibration's unit is not known.
    pub unit: Option<String>,
}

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
        adopt_unmarked(out)?;
        let staged = files::StagedDir::new(out, crate::PREDICT)?;
        Ok(PredictionsWriter {
            names: PoseSequence::keypoint_names(spec.keypoints),
            spec,
            staged,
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
        let poses = PoseSequence::new(self.names.clone(), (0..frames).collect(), positions)
            .map_err(|source| PredictionsError::Poses {
                what: format!("session {session}"),
                source,
            })?;
        let spec = &self.spec;
        for &format in &spec.formats {
            let path = self.staged.path().join(format.file(&session));
            if let Some(parent) = path.parent() {
                std::fs::create_dir_all(parent).map_err(|source| PredictionsError::Io {
                    path: parent.to_path_buf(),
                    source,
                })?;
            }
            match format {
                Format::Anipose => {
                    let cells = poses.positions.len();
                    let table = Pose3d {
                        poses: poses.clone(),
                        error: vec![f64::NAN; cells],
                        ncams: vec![spec.cameras.len() as u32; cells],
                        score: confidence.clone(),
                    };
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
    /// folder in place (replacing an old one); returns every session's predictions.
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
        };
        let text = toml::to_string_pretty(&manifest).map_err(PredictionsError::ManifestText)?;
        files::write_atomic(&self.staged.path().join(MANIFEST), text.as_bytes())?;
        self.staged.commit()?;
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

/// What an NWB file records of how a session was seen.
struct Seen<'a> {
    session: &'a str,
    cameras: &'a [Camera],
    subject: &'a str,
}

/// Writes one session's keypoints as an NWB file: timestamps from the frame rate, the length
/// unit, the session's calibrated cameras, the learned skeleton and its weights, the
/// confidence of every keypoint.
fn write_session_nwb(
    path: &Path,
    spec: &FolderSpec,
    seen: &Seen,
    poses: &PoseSequence,
    confidence: &[f64],
) -> Result<(), PredictionsError> {
    let rig = Rig::new(seen.cameras.to_vec()).map_err(PredictionsError::Cameras)?;
    let description = format!("session {} of {}", seen.session, spec.data.display());
    let mut nwb = export::NwbInput::new(
        &description,
        seen.subject,
        poses,
        confidence,
        export::Timing::Fps(spec.fps),
    );
    nwb.unit = match &spec.unit {
        Some(symbol) => symbol.clone(),
        None => "unknown (the calibration's length unit)".to_string(),
    };
    // nwbinspector and DANDI ask for the subject's sex; "U" is NWB's "unknown".
    nwb.sex = Some("U".into());
    nwb.edges = &spec.edges;
    nwb.edge_weights = Some(&spec.edge_weights);
    nwb.rig = Some(&rig);
    nwb.scorer = SCORER.into();
    nwb.software_version = env!("CARGO_PKG_VERSION").into();
    export::write_nwb(path, &nwb).map_err(PredictionsError::Export)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{read_poses, read_session};
    use geometry::nalgebra::{Point3, Vector3};

    fn camera(name: &str, x: f64) -> Camera {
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
            run: "run".into(),
            weights: "run/final.json".into(),
            step: 7,
            data: "data".into(),
            cameras: cameras.clone(),
            keypoints: 2,
            edges: vec![[0, 1]],
            edge_weights: vec![0.5],
            fps: 30.0,
            unit: Some("mm".into()),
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
}

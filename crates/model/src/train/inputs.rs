//! The data side of a training run: the dataset opened (the run's scene kept) and checked,
//! the pairs planned on the recording's clock, the frames they use stored on disk, and the
//! cameras of each batch (one rig per calibration for the room cube, or a cube on the
//! subject's track per pair).

use super::sampling::Pair;
use super::TrainError;
use crate::frames::{frame_set_tensor, FrameKey, FrameRequest, FrameStore, StoreSpec, StoreStatus};
use crate::tracked_cube::{TrackedCube, TrackedCubes};
use crate::volume::cameras::CameraTensors;
use data::Dataset;
use run::RunData;
use std::path::{Path, PathBuf};
use tch::Device;

/// Per training session, the frames `t` that start a pair: those whose partner, `gap` frames
/// of the recording's own clock later, was recorded in every view (the recording may hold
/// frames the session's subsampling did not keep; the partner is read from those).
pub fn plan_pairs(dataset: &Dataset, sessions: &[usize], gap: usize) -> Vec<Vec<usize>> {
    sessions
        .iter()
        .map(|&s| {
            let session = &dataset.sessions[s];
            (0..session.frame_count)
                .filter(|&t| session.has_frame_after(t, gap))
                .collect()
        })
        .collect()
}

/// Opens (or builds) the store of every frame the pairs use, under `dir`; with subject
/// volumes, each pair's two frame sets are cut to the windows of the cube on the subject's
/// track at the pair's first frame.
#[allow(clippy::too_many_arguments)]
pub fn open_frames(
    dataset: &Dataset,
    sessions: &[usize],
    planned: &[Vec<usize>],
    gap: usize,
    size: u32,
    subject: Option<&TrackedCubes>,
    dir: &Path,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<(FrameStore, StoreStatus), TrainError> {
    let views: Vec<usize> = (0..dataset.sessions[sessions[0]].rig.len()).collect();
    let requests: Vec<FrameRequest> = sessions
        .iter()
        .zip(planned)
        .map(|(&s, pairs)| FrameRequest {
            session: dataset.sessions[s].name.clone(),
            frames: pairs.iter().flat_map(|&t| [(t, 0), (t, gap)]).collect(),
        })
        .collect();
    let volume = subject.map_or("room cube".to_string(), |v| {
        format!("subject cube of side {}", v.side())
    });
    let mut fingerprint = source_fingerprint(dataset, sessions)?;
    if let Some(subject) = subject {
        fingerprint.push_str(&crate::frames::store::short_hash(&subject.fingerprint()));
    }
    let spec = StoreSpec {
        dir: dir.to_path_buf(),
        identity: format!(
            "{} | {size} px | views {} | {volume}",
            dataset
                .root
                .canonicalize()
                .unwrap_or_else(|_| dataset.root.clone())
                .display(),
            dataset.sessions[sessions[0]].rig.names().join(",")
        ),
        fingerprint,
        views: views.len(),
        size,
    };
    let load = |r: usize, key: FrameKey| {
        let windows = match subject {
            Some(volumes) => Some(
                volumes
                    .cube(r, key.0)
                    .map_err(|e| crate::frames::BatchError::Window {
                        session: dataset.sessions[sessions[r]].name.clone(),
                        frame: key.0,
                        source: Box::new(e),
                    })?
                    .windows,
            ),
            None => None,
        };
        frame_set_tensor(dataset, sessions[r], key, &views, windows.as_deref(), size)
    };
    Ok(FrameStore::open_or_build(
        &spec, &requests, &load, progress,
    )?)
}

/// What the stored frames were decoded from: every source file of the sessions (named by
/// [`source_name`]) with its size and modification time, the sessions' frame sizes, and the
/// resize rule's version.
fn source_fingerprint(dataset: &Dataset, sessions: &[usize]) -> Result<String, TrainError> {
    let mut text = format!("resize rule {RESIZE_RULE}\n");
    for &s in sessions {
        let session = &dataset.sessions[s];
        let sizes: Vec<String> = session
            .rig
            .cameras()
            .iter()
            .map(|c| format!("{}x{}", c.size[0], c.size[1]))
            .collect();
        text.push_str(&format!("session {} {}\n", session.name, sizes.join(",")));
        for path in session.source_files() {
            let meta = std::fs::metadata(&path).map_err(|source| TrainError::Io {
                path: path.clone(),
                source,
            })?;
            let modified = meta
                .modified()
                .ok()
                .and_then(|t| t.duration_since(std::time::UNIX_EPOCH).ok())
                .map_or(0, |d| d.as_nanos());
            let name = source_name(&dataset.root, &path);
            text.push_str(&format!("{} {} {modified}\n", name.display(), meta.len()));
        }
    }
    Ok(crate::frames::store::short_hash(&text))
}

/// How a source file is named in the fingerprint: relative to the dataset's folder, or
/// canonical when it lies outside it, so that every spelling of the dataset's path (relative
/// on the command line, absolute in a run's config) gives the same fingerprint.
fn source_name(root: &Path, path: &Path) -> PathBuf {
    match path.strip_prefix(root) {
        Ok(inside) => inside.to_path_buf(),
        Err(_) => path.canonicalize().unwrap_or_else(|_| path.to_path_buf()),
    }
}

/// Version of the decode-and-resize rule of the stored frames (a change rebuilds stores).
const RESIZE_RULE: u32 = 1;

/// Cameras a dataset needs for 3D keypoint discovery.
pub const MIN_VIEWS: usize = 2;

/// Opens the dataset of `source` (the run's scene kept) and checks that its training sessions
/// ([`Dataset::train_indices`]: the split's, or all) can train together: at least
/// [`MIN_VIEWS`] cameras, the same number in every session, and a training session. Returns
/// the dataset and the indices of its training sessions.
pub fn open_checked(source: &RunData) -> Result<(Dataset, Vec<usize>), TrainError> {
    let data = source.path;
    let input = |problem: String| TrainError::Unfit {
        dataset: data.to_path_buf(),
        problem,
    };
    let dataset = source.open().map_err(|error| TrainError::Data {
        dataset: data.to_path_buf(),
        source: Box::new(error),
    })?;
    let sessions = dataset.train_indices();
    let Some(&first) = sessions.first() else {
        return Err(input(
            "the split names no training session that exists".into(),
        ));
    };
    let views = dataset.sessions[first].rig.len();
    if views < MIN_VIEWS {
        return Err(input(format!(
            "{views} camera(s); 3D keypoint discovery needs at least {MIN_VIEWS}"
        )));
    }
    if let Some(&other) = sessions
        .iter()
        .find(|&&s| dataset.sessions[s].rig.len() != views)
    {
        return Err(input(format!(
            "session {} has {} cameras, session {} has {views}: the sessions of one training run \
             need the same number of cameras (choose them with the layout's options)",
            dataset.sessions[other].name,
            dataset.sessions[other].rig.len(),
            dataset.sessions[first].name
        )));
    }
    Ok((dataset, sessions))
}

/// The camera tensors of `sessions` at `input_size` with the dataset's cube (each rig
/// checked, and that some camera sees the cube): the distinct sets, and each session's index
/// into them.
pub fn session_cameras(
    dataset: &Dataset,
    sessions: &[usize],
    input_size: u32,
    device: Device,
) -> Result<(Vec<CameraTensors>, Vec<usize>), TrainError> {
    let scene = &dataset.scene;
    let mut rigs: Vec<&geometry::Rig> = Vec::new();
    let mut cameras = Vec::new();
    let mut index = Vec::with_capacity(sessions.len());
    for &s in sessions {
        let session = &dataset.sessions[s];
        if let Some(known) = rigs.iter().position(|r| **r == session.rig) {
            index.push(known);
            continue;
        }
        let tensors = CameraTensors::from_rig(
            &session.rig,
            input_size,
            scene.cube_centre,
            scene.cube_side,
            device,
        )
        .map_err(|source| TrainError::Cameras {
            dataset: dataset.root.clone(),
            session: session.name.clone(),
            source,
        })?;
        index.push(cameras.len());
        rigs.push(&session.rig);
        cameras.push(tensors);
    }
    Ok((cameras, index))
}

/// Where each batch's cubes and cameras come from.
pub enum Volumes {
    /// The scene's room cube: one camera set per distinct calibration.
    Room {
        /// The distinct camera sets.
        cameras: Vec<CameraTensors>,
        /// Index into `cameras` of each stored session.
        session_cameras: Vec<usize>,
    },
    /// A cube on the subject's track at each pair's first frame.
    Subject(TrackedCubes),
}

impl Volumes {
    /// The subject cube of each pair of `batch`, its side divided by `zoom` (1: the cube the
    /// stored frames were cut to); `None` with the room cube.
    pub fn subject_cubes(
        &self,
        batch: &[Pair],
        zoom: f64,
    ) -> Result<Option<Vec<TrackedCube>>, TrainError> {
        match self {
            Volumes::Room { .. } => Ok(None),
            Volumes::Subject(volumes) => batch
                .iter()
                .map(|p| Ok(volumes.shrunk_cube(p.session, p.frame, zoom)?))
                .collect::<Result<Vec<_>, TrainError>>()
                .map(Some),
        }
    }

    /// The cameras of `batch` (one sample per pair, or one for all when they share them) at
    /// `input_size`: the room cube's, or those of the pairs' `cubes` (subject-centred volumes,
    /// from [`Self::subject_cubes`]).
    pub fn cameras(
        &self,
        batch: &[Pair],
        cubes: Option<&[TrackedCube]>,
        input_size: u32,
        device: Device,
    ) -> Result<BatchCameras<'_>, TrainError> {
        match (self, cubes) {
            (
                Volumes::Room {
                    cameras,
                    session_cameras,
                },
                _,
            ) => {
                let sets: Vec<usize> = batch.iter().map(|p| session_cameras[p.session]).collect();
                if sets.iter().all(|&c| c == sets[0]) {
                    return Ok(BatchCameras::Shared(&cameras[sets[0]]));
                }
                let parts: Vec<&CameraTensors> = sets.iter().map(|&c| &cameras[c]).collect();
                Ok(BatchCameras::Joined(CameraTensors::cat(&parts)?))
            }
            (Volumes::Subject(_), Some(cubes)) => {
                let samples = cubes
                    .iter()
                    .map(|cube| cube.cameras(input_size, device))
                    .collect::<Result<Vec<_>, _>>()?;
                let parts: Vec<&CameraTensors> = samples.iter().collect();
                Ok(BatchCameras::Joined(CameraTensors::cat(&parts)?))
            }
            (Volumes::Subject(_), None) => Err(TrainError::NoCubes),
        }
    }
}

/// A batch's cameras: a set the whole batch shares, or one joined for it.
pub enum BatchCameras<'a> {
    /// Every sample shares these (S = 1).
    Shared(&'a CameraTensors),
    /// One sample per pair (S = N).
    Joined(CameraTensors),
}

impl std::ops::Deref for BatchCameras<'_> {
    type Target = CameraTensors;

    fn deref(&self) -> &CameraTensors {
        match self {
            BatchCameras::Shared(cameras) => cameras,
            BatchCameras::Joined(cameras) => cameras,
        }
    }
}

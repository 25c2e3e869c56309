//! Subject-centred volumes (`model.cube = "subject"`), for training and inference alike: at
//! every frame a cube of the scene's subject side centred on the label-free localiser's track
//! ([`TrackedCubes`]: where the cubes of some sessions go; [`TrackedCube`]: one), each view
//! cut to the square
//! window around the cube's projection (`data::window`) and resized to the network input,
//! with the cameras cropped and resized the same way. Keypoints come out in world
//! coordinates, as with the room cube.

use crate::volume::cameras::CameraTensors;
use crate::ModelError;
use data::track::SubjectTrack;
use data::window::Window;
use data::{Dataset, Scene};
use geometry::Rig;
use tch::Device;

/// The cube of one frame, and the windows of its views.
#[derive(Clone, Debug)]
pub struct TrackedCube {
    /// Cube centre, world units (the track's centre at the frame).
    pub centre: [f64; 3],
    /// Cube side, world units.
    pub side: f64,
    /// One window per view, rig order.
    pub windows: Vec<Window>,
    /// The cameras cropped to their windows (square, window-sized), rig order.
    pub rig: Rig,
}

impl TrackedCube {
    /// The cube (`centre`, `side`) seen by `rig`; an error naming the camera when the cube is
    /// behind it (`what` says which frame, for the message).
    pub fn new(rig: &Rig, centre: [f64; 3], side: f64, what: &str) -> Result<Self, ModelError> {
        let mut windows = Vec::with_capacity(rig.len());
        let mut cropped = Vec::with_capacity(rig.len());
        for camera in rig.cameras() {
            let window = Window::around(camera, centre, side).ok_or_else(|| ModelError::Camera {
                camera: camera.name.clone(),
                problem: format!(
                    "{what}: the subject's cube (centre {centre:?}, side {side}) is behind the camera"
                ),
            })?;
            cropped.push(window.camera(camera));
            windows.push(window);
        }
        Ok(TrackedCube {
            centre,
            side,
            windows,
            rig: Rig::new(cropped)?,
        })
    }

    /// The camera tensors of this cube at `input_size` (one sample).
    pub fn cameras(&self, input_size: u32, device: Device) -> Result<CameraTensors, ModelError> {
        CameraTensors::from_rig(&self.rig, input_size, self.centre, self.side, device)
    }
}

/// What placing the subject's cube needs for some sessions of a dataset: their rigs and
/// tracks, and the cube side.
#[derive(Clone, Debug)]
pub struct TrackedCubes {
    side: f64,
    /// Per session: its name, rig and track.
    sessions: Vec<(String, Rig, SubjectTrack)>,
}

impl TrackedCubes {
    /// The volumes of `sessions` (indices into `dataset.sessions`) with the side `scene`
    /// states; an error when a session has no track or the scene no subject side.
    pub fn new(dataset: &Dataset, sessions: &[usize], scene: &Scene) -> Result<Self, ModelError> {
        let side = scene
            .subject_side
            .ok_or_else(|| ModelError::NoSubjectSide {
                dataset: dataset.root.clone(),
            })?;
        let sessions = sessions
            .iter()
            .map(|&s| {
                let session = &dataset.sessions[s];
                let track = session.track.as_ref().ok_or_else(|| ModelError::NoTrack {
                    session: session.name.clone(),
                    dataset: dataset.root.clone(),
                })?;
                Ok((session.name.clone(), session.rig.clone(), track.clone()))
            })
            .collect::<Result<_, ModelError>>()?;
        Ok(TrackedCubes { side, sessions })
    }

    /// The cube side, world units.
    pub fn side(&self) -> f64 {
        self.side
    }

    /// The cube at frame `t` of the `i`-th session.
    pub fn cube(&self, i: usize, t: usize) -> Result<TrackedCube, ModelError> {
        self.shrunk_cube(i, t, 1.0)
    }

    /// The cube at frame `t` of the `i`-th session with its side divided by `zoom` (>= 1: the
    /// zoom augmentation), on the same centre.
    pub fn shrunk_cube(&self, i: usize, t: usize, zoom: f64) -> Result<TrackedCube, ModelError> {
        self.cube_seen_by(&self.sessions[i].1, i, t, zoom)
    }

    /// The cube at frame `t` of the `i`-th session, its side divided by `zoom`, seen by `rig`
    /// (some of the session's cameras: those inference runs on).
    pub fn cube_seen_by(
        &self,
        rig: &Rig,
        i: usize,
        t: usize,
        zoom: f64,
    ) -> Result<TrackedCube, ModelError> {
        let (name, _, track) = &self.sessions[i];
        let centre = track.centre_at(t).ok_or_else(|| ModelError::NoTrackFrame {
            session: name.clone(),
            frame: t,
        })?;
        let what = format!("session {name} frame {t}");
        TrackedCube::new(rig, centre, self.side / zoom, &what)
    }

    /// Text that changes when a track or the side does (for the frame store's fingerprint).
    pub fn fingerprint(&self) -> String {
        let mut text = format!("subject side {}\n", self.side);
        for (name, _, track) in &self.sessions {
            text.push_str(&format!("{name} {:?}\n", track.centres));
        }
        text
    }
}

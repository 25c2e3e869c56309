//! Writing a generated dataset: staging folder, calibration, ground truth, frames (PNG and/or
//! video), contact sheet, config, split, skeleton and README, then the rename into place.

use super::readme::{readme, Description};
use super::{session_name, sheet_frames, Generator, SynthSummary};
use crate::contact_sheet::{contact_sheet, Overlay};
use crate::motion::Motion;
use data::project::{self, Split};
use data::video::{OddSize, VideoWriter};
use data::DataError;
use pose::{write_pose_csv, PoseSequence};
use rayon::prelude::*;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};

/// The command whose marker a generated dataset carries (it replaces only its own datasets).
pub const SYNTH: &str = "synth";

/// Frames rendered in parallel before they are handed to the video encoders.
pub(super) const CHUNK: usize = 64;

impl Generator {
    /// Writes the dataset to `out` (which must not exist unless `overwrite`); `progress` gets
    /// (frame sets done, total) as rendering goes.
    pub fn write(
        &self,
        out: &Path,
        overwrite: bool,
        progress: &(dyn Fn(u64, u64) + Sync),
    ) -> Result<SynthSummary, DataError> {
        self.write_until(out, overwrite, progress, &AtomicBool::new(false))
    }

    /// [`Generator::write`] that gives up when `stop` is set (checked between batches of
    /// frames): the staging folder is removed and `out` is left as it was; the error is an
    /// I/O error of kind `Interrupted` naming `out`.
    pub fn write_until(
        &self,
        out: &Path,
        overwrite: bool,
        progress: &(dyn Fn(u64, u64) + Sync),
        stop: &AtomicBool,
    ) -> Result<SynthSummary, DataError> {
        if out.is_dir() && !overwrite {
            return Err(DataError::OutputExists(out.to_path_buf()));
        }
        files::output::check_replaceable(out, SYNTH)?;
        let staging = files::StagedDir::new(out, SYNTH)?;
        let written = self.write_into(staging.path(), progress, stop);
        if stop.load(Ordering::SeqCst) {
            return Err(interrupted(out));
        }
        let summary = written?;
        staging.commit()?;
        Ok(SynthSummary {
            root: out.to_path_buf(),
            ..summary
        })
    }

    fn write_into(
        &self,
        root: &Path,
        progress: &(dyn Fn(u64, u64) + Sync),
        stop: &AtomicBool,
    ) -> Result<SynthSummary, DataError> {
        let mkdir = |p: &Path| std::fs::create_dir_all(p).map_err(|e| DataError::io(p, e));
        mkdir(&root.join("calibration"))?;
        mkdir(&root.join(project::GROUND_TRUTH))?;
        let calibration = root.join(project::CALIBRATION);
        geometry::calib::anipose::write(&self.written_rig, &calibration)
            .map_err(|e| DataError::calibration(&calibration, e))?;
        if self.config.miscalibration.is_some() {
            let truth = root
                .join(project::GROUND_TRUTH)
                .join(super::miscalibration::TRUE_CALIBRATION);
            geometry::calib::anipose::write(&self.rig, &truth)
                .map_err(|e| DataError::calibration(&truth, e))?;
        }
        let split = self.split();
        let total = (self.config.sessions * self.frames) as u64;
        let done = AtomicU64::new(0);
        let mut subjects = BTreeMap::new();
        let mut sheet_rows = Vec::new();
        let mut overlay = None;
        for index in 0..self.config.sessions {
            let name = session_name(index);
            let recording = self.recording(index);
            subjects.insert(name.clone(), recording.subject.name.clone());
            write_pose_csv(
                &project::ground_truth_path(root, &name),
                &self.ground_truth(&recording.motion),
            )?;
            let frames = SessionFrames {
                root,
                session: &name,
                recording: &recording,
            };
            self.write_session_frames(&frames, &done, total, progress, stop)?;
            if index == 0 {
                for t in sheet_frames(self.frames) {
                    sheet_rows.push(self.render_frame(&recording, t));
                }
                let joints: Vec<[f64; 3]> = recording.motion.poses[0]
                    .positions
                    .iter()
                    .map(|p| [p.x, p.y, p.z])
                    .collect();
                overlay = Some(joints);
            }
        }
        let bones: Vec<(usize, usize)> = self
            .skeleton
            .parents
            .iter()
            .enumerate()
            .filter_map(|(j, p)| p.map(|p| (p, j)))
            .collect();
        let overlay = overlay.as_ref().map(|joints| Overlay {
            views: &sheet_rows[0],
            joints,
            bones: &bones,
            rig: &self.rig,
        });
        let sheet = contact_sheet(&sheet_rows, overlay);
        let sheet_path = root.join(project::CONTACT_SHEET);
        draw::save_png(&sheet, &sheet_path)?;
        let scene = self.scene_section();
        project::write_config(
            root,
            &format!("bkind3d-synth-{}", self.skeleton.name),
            &scene,
        )?;
        project::write_split(root, &split, &subjects)?;
        let skeleton_path = root.join(project::SKELETON);
        std::fs::write(&skeleton_path, &self.skeleton.source)
            .map_err(|e| DataError::io(&skeleton_path, e))?;
        let readme_path = root.join(project::README);
        std::fs::write(&readme_path, readme(&self.description(&split)))
            .map_err(|e| DataError::io(&readme_path, e))?;
        Ok(SynthSummary {
            root: root.to_path_buf(),
            skeleton: self.skeleton.name.clone(),
            joints: self.skeleton.len(),
            frames_per_session: self.frames,
            split,
            scene,
        })
    }

    /// What the README says about this dataset.
    fn description<'a>(&'a self, split: &'a Split) -> Description<'a> {
        Description {
            skeleton: &self.skeleton.name,
            joints: self.skeleton.len(),
            units: self.skeleton.units,
            seed: self.config.seed,
            arena_side: self.arena.side,
            wall_height: self.arena.wall_height,
            cameras: self.rig.names(),
            size: self.config.size,
            distortion: self.config.distortion,
            sessions: self.config.sessions,
            frames: self.frames,
            fps: self.fps,
            split,
            png: self.config.png,
            video: self.config.video,
            realism: self.config.realism.describe(),
            miscalibrated: self
                .config
                .miscalibration
                .as_ref()
                .map(|m| (m.camera.as_str(), m.rotation_deg, m.shift)),
        }
    }

    fn ground_truth(&self, motion: &Motion) -> PoseSequence {
        PoseSequence {
            joint_names: self.skeleton.joint_names(),
            frames: (0..self.frames).collect(),
            positions: motion
                .poses
                .iter()
                .flat_map(|p| p.positions.iter().map(|v| [v.x, v.y, v.z]))
                .collect(),
        }
    }

    fn write_session_frames(
        &self,
        frames: &SessionFrames,
        done: &AtomicU64,
        total: u64,
        progress: &(dyn Fn(u64, u64) + Sync),
        stop: &AtomicBool,
    ) -> Result<(), DataError> {
        let SessionFrames {
            root,
            session,
            recording,
        } = *frames;
        let names = self.rig.names();
        let dirs: Vec<PathBuf> = names
            .iter()
            .map(|c| project::frame_dir(root, session, c))
            .collect();
        if self.config.png {
            dirs.iter()
                .try_for_each(|d| std::fs::create_dir_all(d).map_err(|e| DataError::io(d, e)))?;
        }
        let mut videos = Vec::new();
        if self.config.video {
            let dir = root.join(project::VIDEOS).join(session);
            std::fs::create_dir_all(&dir).map_err(|e| DataError::io(&dir, e))?;
            for camera in &names {
                videos.push(VideoWriter::spawn_with_crf(
                    &dir.join(format!("{camera}.mp4")),
                    self.config.size,
                    self.fps,
                    OddSize::FullChroma,
                    self.config.realism.imaging.crf,
                )?);
            }
        }
        for start in (0..self.frames).step_by(CHUNK) {
            if stop.load(Ordering::SeqCst) {
                return Err(interrupted(root));
            }
            let end = (start + CHUNK).min(self.frames);
            let sets = (start..end)
                .into_par_iter()
                .map(|t| {
                    let images = self.render_frame(recording, t);
                    if self.config.png {
                        for (image, dir) in images.iter().zip(&dirs) {
                            project::write_png(image, &dir.join(project::frame_file_name(t)))?;
                        }
                    }
                    progress(done.fetch_add(1, Ordering::Relaxed) + 1, total);
                    Ok(if self.config.video {
                        images
                    } else {
                        Vec::new()
                    })
                })
                .collect::<Result<Vec<_>, DataError>>()?;
            for set in &sets {
                for (writer, image) in videos.iter_mut().zip(set) {
                    writer.push(image)?;
                }
            }
        }
        videos
            .into_iter()
            .try_for_each(|video| video.finish().map(drop))
    }
}

/// One session's frames to write.
#[derive(Clone, Copy)]
struct SessionFrames<'a> {
    root: &'a Path,
    session: &'a str,
    recording: &'a super::Recording,
}

/// The error of a generation stopped by its caller.
fn interrupted(out: &Path) -> DataError {
    DataError::io(
        out,
        std::io::Error::new(
            std::io::ErrorKind::Interrupted,
            "stopped before the dataset was complete; nothing was written",
        ),
    )
}

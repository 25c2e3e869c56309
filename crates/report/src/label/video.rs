//! Writing the videos: every session, the encoder and the output folder checked first (the
//! folder then locked), then each session's videos streamed in
//! parallel threads (one per camera, and the 3D view), frame by frame, each into a temporary
//! renamed into place when complete; an interrupt or an error in one video stops the others
//! and leaves no partial video.

use super::frame::{enlargement, label_frame, marks, pixel_of, radius_for};
use super::plan::{plan, Plan};
use super::{turn, LabelError, LabelOptions, LabelledVideo, LABEL, MAX_VIDEO_SIDE, SKELETON_3D};
use crate::page::overlay::EDGE_COLOUR;
use data::video::{OddSize, VideoWriter};
use data::Dataset;
use std::path::Path;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::time::Duration;

/// Checks that every camera's video, enlarged to the style's `min_width`, fits an encoder.
fn check_sizes(plan: &Plan, options: &LabelOptions) -> Result<(), LabelError> {
    for &view in &plan.views {
        let size = video_size(plan, Job::Camera(view), options);
        if size.iter().any(|&s| s > MAX_VIDEO_SIDE) {
            return Err(LabelError::TooLarge {
                session: plan.session.name.clone(),
                camera: plan.session.rig.cameras()[view].name.clone(),
                size,
            });
        }
    }
    Ok(())
}

/// The sessions of `options` (all of `dataset`'s by default; of those, its shard's), each
/// checked ([`plan`]) with its videos' sizes.
fn plans<'a>(dataset: &'a Dataset, options: &LabelOptions) -> Result<Vec<Plan<'a>>, LabelError> {
    let names: Vec<String> = match &options.sessions {
        Some(names) => {
            let mut unique: Vec<String> = Vec::new();
            for name in names {
                if !unique.contains(name) {
                    unique.push(name.clone());
                }
            }
            unique
        }
        None => dataset.sessions.iter().map(|s| s.name.clone()).collect(),
    };
    if names.is_empty() {
        return Err(LabelError::NoSession);
    }
    let names: Vec<String> = match options.shard {
        Some(shard) => shard
            .mine(&names)
            .into_iter()
            .map(|(_, name)| name.clone())
            .collect(),
        None => names,
    };
    let plans = names
        .iter()
        .map(|name| plan(dataset, name, options))
        .collect::<Result<Vec<_>, _>>()?;
    for plan in &plans {
        check_sizes(plan, options)?;
    }
    Ok(plans)
}

/// What the labelled videos of `options` take on disk, estimated before any frame is drawn:
/// every video's frames at its size ([`data::video::encoded_bytes`]). The sessions and
/// cameras are checked as [`write_labelled_videos`] checks them.
pub fn disk_need(dataset: &Dataset, options: &LabelOptions) -> Result<files::DiskNeed, LabelError> {
    Ok(need_of(&plans(dataset, options)?, options))
}

fn need_of(plans: &[Plan], options: &LabelOptions) -> files::DiskNeed {
    let (mut bytes, mut videos, mut frames) = (0u128, 0usize, 0usize);
    for plan in plans {
        for job in jobs(plan, options) {
            let size = video_size(plan, job, options);
            bytes += data::video::encoded_bytes(size, plan.session.frame_count);
            videos += 1;
            frames += plan.session.frame_count;
        }
    }
    files::DiskNeed {
        path: options.out.clone(),
        bytes,
        what: format!("{videos} labelled video(s) of {frames} frames in all"),
        advice: "label fewer --session or --cameras, or give a smaller --min-width".into(),
    }
}

/// Writes the labelled videos of `dataset`'s sessions (all, or `options.sessions`) into
/// `options.out`; `progress(done, total)` counts frames written over all videos. `stop`, when
/// set (a Ctrl-C handler's flag), ends the work at the next frame, removing the unfinished
/// videos ([`LabelError::Interrupted`]). Videos that would not fit on the disk
/// ([`disk_need`]) are refused before the first frame.
pub fn write_labelled_videos(
    dataset: &Dataset,
    options: &LabelOptions,
    stop: Option<&AtomicBool>,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<Vec<LabelledVideo>, LabelError> {
    let plans = plans(dataset, options)?;
    if !data::video::ffmpeg_available() {
        return Err(LabelError::NoEncoder {
            out: options.out.clone(),
        });
    }
    files::output::check_folder_kind(&options.out, LABEL)?;
    need_of(&plans, options)
        .check()
        .map_err(files::OutputError::from)?;
    {
        // Held while the folder is made and marked; each session's videos then hold their
        // own folder's lock, so that shards of one labelling run side by side.
        let _lock = files::OutputLock::acquire(
            &options.out,
            LABEL,
            files::Contended::Wait(&mut |busy| eprintln!("waiting: {busy}")),
        )
        .map_err(files::OutputError::from)?;
        files::output::claim_folder(&options.out, LABEL)?;
    }
    let total: usize = plans
        .iter()
        .map(|p| p.session.frame_count * jobs(p, options).len())
        .sum();
    let counter = AtomicUsize::new(0);
    let never = AtomicBool::new(false);
    let stop = stop.unwrap_or(&never);
    let mut written = Vec::new();
    progress(0, total);
    for plan in &plans {
        written.extend(label_session(
            dataset, plan, options, stop, &counter, total, progress,
        )?);
    }
    progress(total, total);
    Ok(written)
}

/// What one thread writes: a camera's video, or the 3D one.
#[derive(Clone, Copy)]
enum Job {
    Camera(usize),
    Skeleton3d,
}

/// The videos of a session: its cameras', and the 3D one when asked for.
fn jobs(plan: &Plan, options: &LabelOptions) -> Vec<Job> {
    let mut jobs: Vec<Job> = plan.views.iter().map(|&v| Job::Camera(v)).collect();
    if options.skeleton_3d {
        jobs.push(Job::Skeleton3d);
    }
    jobs
}

/// The size of a job's video: its camera's frames enlarged to the style's `min_width`, or the
/// 3D view's square (even sides, at least 16).
fn video_size(plan: &Plan, job: Job, options: &LabelOptions) -> [u32; 2] {
    match job {
        Job::Camera(view) => {
            let camera = &plan.session.rig.cameras()[view];
            let factor = enlargement(camera.size[0], options.style.min_width);
            // Saturating: a size past any encoder's is refused by `check_sizes`, not wrapped.
            camera.size.map(|s| s.saturating_mul(factor))
        }
        Job::Skeleton3d => [options.style.size_3d.max(16).div_ceil(2) * 2; 2],
    }
}

/// Writes one session's videos, one thread per video; the calling thread reports progress.
fn label_session(
    dataset: &Dataset,
    plan: &Plan,
    options: &LabelOptions,
    stop: &AtomicBool,
    counter: &AtomicUsize,
    total: usize,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<Vec<LabelledVideo>, LabelError> {
    let folder = options.out.join(&plan.session.name);
    let _lock = files::OutputLock::acquire(
        &folder,
        LABEL,
        files::Contended::Wait(&mut |busy| eprintln!("waiting: {busy}")),
    )
    .map_err(files::OutputError::from)?;
    std::fs::create_dir_all(&folder).map_err(|e| files::WriteError::new(&folder, e))?;
    files::remove_stale(&folder)?;
    let jobs = jobs(plan, options);
    let failed = AtomicBool::new(false);
    let done = AtomicUsize::new(0);
    let results: Vec<Result<LabelledVideo, LabelError>> = std::thread::scope(|scope| {
        let handles: Vec<_> = jobs
            .iter()
            .map(|&job| {
                let (failed, folder) = (&failed, &folder);
                scope.spawn(move || {
                    let halt = || stop.load(Ordering::SeqCst) || failed.load(Ordering::SeqCst);
                    let result = write_video(dataset, plan, options, job, folder, &halt, counter);
                    if result.is_err() {
                        failed.store(true, Ordering::SeqCst);
                    }
                    result
                })
            })
            .collect();
        while done.load(Ordering::SeqCst) < handles.len() {
            progress(counter.load(Ordering::SeqCst).min(total), total);
            let finished = handles.iter().filter(|h| h.is_finished()).count();
            done.store(finished, Ordering::SeqCst);
            if finished < handles.len() {
                std::thread::sleep(Duration::from_millis(100));
            }
        }
        handles
            .into_iter()
            .map(|h| {
                h.join().unwrap_or_else(|_| {
                    Err(LabelError::Panicked {
                        session: plan.session.name.clone(),
                    })
                })
            })
            .collect()
    });
    // The first real error, rather than the "interrupted" of the threads it stopped.
    let mut videos = Vec::new();
    let mut interrupted = false;
    let mut first_error = None;
    for result in results {
        match result {
            Ok(video) => videos.push(video),
            Err(LabelError::Interrupted) => interrupted = true,
            Err(error) => {
                first_error.get_or_insert(error);
            }
        }
    }
    match (first_error, interrupted) {
        (Some(error), _) => Err(error),
        (None, true) => Err(LabelError::Interrupted),
        (None, false) => Ok(videos),
    }
}

/// Streams one video of a session: a camera's frames with labels, or the 3D view; stops
/// (removing the unfinished video) once `halt()` says so: an interrupt, or another video of
/// the session failed.
fn write_video(
    dataset: &Dataset,
    plan: &Plan,
    options: &LabelOptions,
    job: Job,
    folder: &Path,
    halt: &dyn Fn() -> bool,
    counter: &AtomicUsize,
) -> Result<LabelledVideo, LabelError> {
    let session = plan.session;
    let fps = dataset.scene.fps;
    let edges = &plan.keypoints.drawn_edges()[..];
    let frames = session.frame_count;
    let size = video_size(plan, job, options);
    let (camera_name, path) = match job {
        Job::Camera(view) => {
            let name = session.rig.cameras()[view].name.clone();
            let path = folder.join(format!("{name}.mp4"));
            (Some(name), path)
        }
        Job::Skeleton3d => (None, folder.join(format!("{SKELETON_3D}.mp4"))),
    };
    let mut writer = VideoWriter::spawn(&path, size, fps, OddSize::PadWhite)?;
    match job {
        Job::Camera(view) => {
            let camera = &session.rig.cameras()[view];
            let factor = size[0] / camera.size[0].max(1);
            for t in 0..frames {
                if halt() {
                    return Err(LabelError::Interrupted);
                }
                let frame = session
                    .load_frame(view, t)
                    .map_err(|source| LabelError::Frame {
                        session: session.name.clone(),
                        camera: camera.name.clone(),
                        frame: t,
                        source: Box::new(source),
                    })?;
                if [frame.width(), frame.height()] != camera.size {
                    return Err(LabelError::FrameSize {
                        session: session.name.clone(),
                        camera: camera.name.clone(),
                        frame: t,
                        size: [frame.width(), frame.height()],
                        calibration: camera.size,
                    });
                }
                let marks = match plan.rows[t] {
                    Some(row) => marks(plan, row, |p| pixel_of(camera, p, factor)),
                    None => Vec::new(),
                };
                writer.push(&label_frame(&frame, factor, &marks, edges))?;
                counter.fetch_add(1, Ordering::SeqCst);
            }
        }
        Job::Skeleton3d => {
            let up = turn::up_direction(session.rig.cameras());
            let table = turn::Turntable::new(
                &plan.keypoints.poses,
                up,
                size[0],
                options.style.turn_seconds * fps,
            );
            let radius = radius_for(size[0]) * 1.2;
            for t in 0..frames {
                if halt() {
                    return Err(LabelError::Interrupted);
                }
                let image = match plan.rows[t] {
                    Some(row) => table.render(
                        t,
                        plan.keypoints.poses.pose(row),
                        &marks(plan, row, |_| None),
                        edges,
                        radius,
                        EDGE_COLOUR,
                    ),
                    None => table.render(t, &[], &[], &[], radius, EDGE_COLOUR),
                };
                writer.push(&image)?;
                counter.fetch_add(1, Ordering::SeqCst);
            }
        }
    }
    let path = writer.finish()?;
    Ok(LabelledVideo {
        session: session.name.clone(),
        camera: camera_name,
        path,
        frames,
        size,
    })
}

//! `bkind3d data info`: what a dataset folder holds (layout, sessions, cameras, frame counts,
//! resolution, frame rate, ground truth) and every problem found while reading it.

use crate::dataset::{Dataset, Scene};
use crate::frame_source::FrameSource;
use crate::options::Layout;
use crate::options::OpenOptions;
use crate::project::Split;
use std::fmt;
use std::path::{Path, PathBuf};

/// One camera of one session as recorded.
#[derive(Clone, Debug, PartialEq)]
pub struct CameraInfo {
    /// The camera's name.
    pub name: String,
    /// Size `[width, height]` of the frames delivered.
    pub size: [u32; 2],
    /// Frames per second of its video (`None` for image folders).
    pub fps: Option<f64>,
    /// Frames on disk (before cutting to the session's common range).
    pub recorded_frames: usize,
    /// Codec of its video, or the image file extension (`png`, `jpg`) for image folders.
    pub codec: String,
    /// The video files or the first image, relative to the dataset root where possible.
    pub files: Vec<PathBuf>,
}

/// One session.
#[derive(Clone, Debug, PartialEq)]
pub struct SessionInfo {
    /// The session's name.
    pub name: String,
    /// Frame sets of the session (after cutting views to their common range).
    pub frame_count: usize,
    /// Its cameras, in rig order.
    pub cameras: Vec<CameraInfo>,
    /// `(joints, frames)` of the ground truth, `None` without.
    pub ground_truth: Option<(usize, usize)>,
}

/// The report of [`inspect`].
#[derive(Clone, Debug, PartialEq)]
pub struct DataInfo {
    /// The folder inspected.
    pub root: PathBuf,
    /// The layout read (`None` when the folder could not be read at all).
    pub layout: Option<Layout>,
    /// The scene read or derived (`None` when the folder could not be read).
    pub scene: Option<Scene>,
    /// The train / test split, if the dataset has one.
    pub split: Option<Split>,
    /// The sessions read.
    pub sessions: Vec<SessionInfo>,
    /// Every problem found: the error that stopped reading, or the problems of a read that
    /// went through, errors first. Empty when all is well.
    pub problems: Vec<String>,
    /// How many of the first `problems` are errors: what `bkind3d train` would refuse (a
    /// session that cannot be read, a damaged or wrongly sized frame, a split naming a
    /// session the dataset does not have); the others are warnings.
    pub errors: usize,
}

impl DataInfo {
    /// True when the dataset was read without any problem.
    pub fn is_clean(&self) -> bool {
        self.layout.is_some() && self.problems.is_empty()
    }

    /// The problems that are errors (what training would refuse).
    pub fn errors(&self) -> &[String] {
        &self.problems[..self.errors.min(self.problems.len())]
    }

    /// The problems that are only warnings.
    pub fn warnings(&self) -> &[String] {
        &self.problems[self.errors.min(self.problems.len())..]
    }
}

/// Reads `root` as `options` say, leaving out sessions that cannot be read, and reports on
/// it; never fails: problems (sessions left out, warnings, or the error that stopped
/// reading) are listed in the report. Beyond what opening checks, every image frame's
/// header (its size, the same for all frames) and structure (a PNG's chunks and their
/// checksums up to `IEND`, a JPEG's start and end markers) are checked, every video frame is
/// decoded on ffmpeg's fast path, and the split is checked against the sessions found.
pub fn inspect(root: &Path, options: &OpenOptions) -> DataInfo {
    let options = OpenOptions {
        skip_bad_sessions: true,
        ..options.clone()
    };
    match Dataset::open_with(root, &options) {
        Ok(dataset) => {
            let mut info = describe(&dataset);
            let mut errors = frame_problems(&dataset);
            errors.extend(split_problems(&dataset, &mut info.problems));
            let (left_out, warnings): (Vec<String>, Vec<String>) =
                info.problems.drain(..).partition(|p| stops_training(p));
            info.errors = errors.len() + left_out.len();
            info.problems = left_out.into_iter().chain(errors).chain(warnings).collect();
            info
        }
        Err(error) => DataInfo {
            root: root.to_path_buf(),
            layout: None,
            scene: None,
            split: None,
            sessions: Vec::new(),
            problems: vec![error.to_string()],
            errors: 1,
        },
    }
}

/// True for a problem of a lenient read that a strict read (training's) fails on: a
/// session left out, or a split entry dropped with it.
fn stops_training(problem: &str) -> bool {
    (problem.starts_with("session ") && problem.contains(" left out: "))
        || problem.ends_with(" left out of the split")
}

/// Replaces the warnings of split entries naming a session the dataset does not have at all
/// (not one left out because it could not be read) by errors saying so; returns them.
fn split_problems(dataset: &Dataset, problems: &mut Vec<String>) -> Vec<String> {
    let path = dataset.root.join(crate::project::SPLIT);
    let Ok(Some(split)) = crate::project::read_split(&dataset.root) else {
        return Vec::new();
    };
    let known: Vec<&str> = dataset.sessions.iter().map(|s| s.name.as_str()).collect();
    let mut errors = Vec::new();
    for (list, names) in split.lists() {
        for name in names {
            let left_out = problems
                .iter()
                .any(|p| p.starts_with(&format!("session {name} left out: ")));
            if known.contains(&name.as_str()) || left_out {
                continue;
            }
            let dropped = format!("{}: session {name} left out of the split", path.display());
            problems.retain(|p| p != &dropped);
            errors.push(format!(
                "{}: {list} names session {name}, which is not in the dataset (it has {})",
                path.display(),
                known.join(", ")
            ));
        }
    }
    errors
}

/// At most this many damaged frames are listed one by one; the rest are counted.
const LISTED_FRAMES: usize = 5;

/// The damaged, unreadable or wrongly sized frames of every session read: each image file's
/// header and structure ([`check_image_file`]), every frame of each video decoded on
/// ffmpeg's fast path ([`video_problems`]).
fn frame_problems(dataset: &Dataset) -> Vec<String> {
    use rayon::prelude::*;
    let mut bad = video_problems(dataset);
    let mut expected: Option<([u32; 2], PathBuf)> = None;
    for session in &dataset.sessions {
        let FrameSource::ImageFolders { files, .. } = &session.source else {
            continue;
        };
        for view in files {
            let Some(first) = view.first() else { continue };
            let checked: Vec<(usize, Result<[u32; 2], String>)> = view
                .par_iter()
                .enumerate()
                .map(|(i, path)| (i, check_image_file(path)))
                .collect();
            for (i, result) in checked {
                let path = &view[i];
                match result {
                    Err(problem) => bad.push(format!("{}: {problem}", path.display())),
                    Ok(size) => match &expected {
                        None => expected = Some((size, first.clone())),
                        Some((want, reference)) if *want != size => bad.push(format!(
                            "{}: is {}x{}, but {} is {}x{} (every frame must have one size)",
                            path.display(),
                            size[0],
                            size[1],
                            reference.display(),
                            want[0],
                            want[1]
                        )),
                        Some(_) => {}
                    },
                }
            }
        }
    }
    if bad.len() > LISTED_FRAMES {
        let more = bad.len() - LISTED_FRAMES;
        bad.truncate(LISTED_FRAMES);
        bad.push(format!(
            "... and {more} more damaged or wrongly sized frames"
        ));
    }
    bad
}

/// What decoding reports of each video file of every session read
/// ([`crate::video::check_decodes`]), one line per damaged file.
fn video_problems(dataset: &Dataset) -> Vec<String> {
    use rayon::prelude::*;
    let videos: Vec<&Path> = dataset
        .sessions
        .iter()
        .filter_map(|s| match &s.source {
            FrameSource::Video(video) => Some(video),
            FrameSource::ImageFolders { .. } => None,
        })
        .flat_map(|v| v.views.iter().flat_map(|view| view.stream.chunks()))
        .map(|chunk| chunk.path.as_path())
        .collect();
    videos
        .par_iter()
        .filter_map(|path| {
            crate::video::check_decodes(path)
                .err()
                .map(|problem| format!("{}: {problem}", path.display()))
        })
        .collect()
}

/// The size `[width, height]` of an image file from its header, once its structure is
/// checked without decoding the pixels: a PNG's signature, `IHDR`, every chunk's length and
/// CRC-32 up to `IEND` (a cut or empty file fails); a JPEG's start and end markers; other
/// formats by their header only.
pub fn check_image_file(path: &Path) -> Result<[u32; 2], String> {
    let bytes = std::fs::read(path).map_err(|e| format!("cannot read: {e}"))?;
    if bytes.is_empty() {
        return Err("empty file (0 bytes)".into());
    }
    let extension = path
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase());
    match extension.as_deref() {
        Some("png") => png_size(&bytes),
        Some("jpg" | "jpeg") => {
            if !bytes.starts_with(&[0xff, 0xd8]) {
                return Err("not a JPEG (no start-of-image marker)".into());
            }
            let end = bytes.iter().rposition(|&b| b != 0).unwrap_or(0);
            if end < 1 || bytes[end - 1..=end] != [0xff, 0xd9] {
                return Err("truncated JPEG (no end-of-image marker)".into());
            }
            header_size(&bytes)
        }
        _ => header_size(&bytes),
    }
}

fn header_size(bytes: &[u8]) -> Result<[u32; 2], String> {
    let reader = image::ImageReader::new(std::io::Cursor::new(bytes))
        .with_guessed_format()
        .map_err(|e| e.to_string())?;
    let (w, h) = reader
        .into_dimensions()
        .map_err(|e| format!("not a readable image: {e}"))?;
    Ok([w, h])
}

/// A PNG's size after walking its chunks (see [`check_image_file`]).
fn png_size(bytes: &[u8]) -> Result<[u32; 2], String> {
    const SIGNATURE: [u8; 8] = [0x89, b'P', b'N', b'G', 0x0d, 0x0a, 0x1a, 0x0a];
    if !bytes.starts_with(&SIGNATURE) {
        return Err("not a PNG (no PNG signature)".into());
    }
    let mut pos = SIGNATURE.len();
    let mut size = None;
    let mut image_data = false;
    loop {
        let Some(header) = bytes.get(pos..pos + 8) else {
            return Err(format!(
                "truncated PNG: cut at byte {}, before its IEND chunk",
                bytes.len()
            ));
        };
        let length = u32::from_be_bytes([header[0], header[1], header[2], header[3]]) as usize;
        let kind = [header[4], header[5], header[6], header[7]];
        let end = pos + 8 + length + 4;
        let Some(chunk) = bytes.get(pos + 4..end) else {
            return Err(format!(
                "truncated PNG: cut at byte {}, inside its {} chunk (bytes {pos} to {end})",
                bytes.len(),
                String::from_utf8_lossy(&kind)
            ));
        };
        let (body, crc) = chunk.split_at(4 + length);
        if crc32(body) != u32::from_be_bytes([crc[0], crc[1], crc[2], crc[3]]) {
            return Err(format!(
                "damaged PNG: the {} chunk at byte {pos} fails its CRC check",
                String::from_utf8_lossy(&kind)
            ));
        }
        match &kind {
            b"IHDR" if length >= 8 && size.is_none() => {
                let w = u32::from_be_bytes([body[4], body[5], body[6], body[7]]);
                let h = u32::from_be_bytes([body[8], body[9], body[10], body[11]]);
                if w == 0 || h == 0 {
                    return Err(format!("PNG of size {w}x{h}"));
                }
                size = Some([w, h]);
            }
            b"IDAT" => image_data = true,
            b"IEND" => break,
            _ => {}
        }
        if size.is_none() {
            return Err("damaged PNG: the first chunk is not IHDR".into());
        }
        pos = end;
    }
    match size {
        Some(size) if image_data => Ok(size),
        Some(_) => Err("damaged PNG: no image data (IDAT chunk)".into()),
        None => Err("damaged PNG: no IHDR chunk".into()),
    }
}

/// CRC-32 (ISO-HDLC, PNG's) of `bytes`.
fn crc32(bytes: &[u8]) -> u32 {
    static TABLE: std::sync::OnceLock<[u32; 256]> = std::sync::OnceLock::new();
    let table = TABLE.get_or_init(|| {
        let mut table = [0u32; 256];
        for (n, entry) in table.iter_mut().enumerate() {
            let mut c = n as u32;
            for _ in 0..8 {
                c = if c & 1 != 0 {
                    0xedb8_8320 ^ (c >> 1)
                } else {
                    c >> 1
                };
            }
            *entry = c;
        }
        table
    });
    !bytes.iter().fold(!0u32, |c, &b| {
        table[((c ^ u32::from(b)) & 0xff) as usize] ^ (c >> 8)
    })
}

/// The report of an opened dataset.
pub fn describe(dataset: &Dataset) -> DataInfo {
    let relative = |p: &Path| p.strip_prefix(&dataset.root).unwrap_or(p).to_path_buf();
    let truths: Vec<_> = dataset
        .sessions
        .iter()
        .map(|s| s.truth.load_with_warning(&s.name))
        .collect();
    let sessions = dataset
        .sessions
        .iter()
        .enumerate()
        .map(|(index, session)| {
            let cameras = session
                .rig
                .cameras()
                .iter()
                .enumerate()
                .map(|(view, camera)| {
                    let (fps, recorded_frames, codec, files) = match &session.source {
                        FrameSource::ImageFolders { files, .. } => {
                            let view_files = &files[view];
                            (
                                None,
                                view_files.len(),
                                view_files
                                    .first()
                                    .and_then(|p| p.extension())
                                    .map_or("images".into(), |e| {
                                        e.to_string_lossy().to_lowercase()
                                    }),
                                view_files.iter().take(1).map(|p| relative(p)).collect(),
                            )
                        }
                        FrameSource::Video(video) => {
                            let stream = &video.views[view].stream;
                            let files = stream.chunks().iter().map(|c| relative(&c.path)).collect();
                            (
                                Some(stream.fps()),
                                stream.frame_count(),
                                stream.chunks()[0].codec.clone(),
                                files,
                            )
                        }
                    };
                    CameraInfo {
                        name: camera.name.clone(),
                        size: camera.size,
                        fps,
                        recorded_frames,
                        codec,
                        files,
                    }
                })
                .collect();
            SessionInfo {
                name: session.name.clone(),
                frame_count: session.frame_count,
                cameras,
                ground_truth: truths[index]
                    .as_ref()
                    .ok()
                    .and_then(|(t, _)| t.as_ref())
                    .map(|t| (t.joint_names.len(), t.frames.len())),
            }
        })
        .collect();
    let mut problems: Vec<String> = dataset.warnings.iter().map(|w| plain_warning(w)).collect();
    // Ground truth is read here only to warn: locating, training and predicting never read it.
    for (session, truth) in dataset.sessions.iter().zip(&truths) {
        match truth {
            Err(error) => problems.push(format!(
                "the ground truth of session {} cannot be read (evaluation will fail; \
                 training does not read it): {error}",
                session.name
            )),
            Ok((_, warning)) => problems.extend(warning.clone()),
        }
    }
    problems.extend(crate::cube::outside_warning(dataset, &dataset.scene));
    let errors = problems.iter().filter(|p| stops_training(p)).count();
    problems.sort_by_key(|p| !stops_training(p));
    DataInfo {
        root: dataset.root.clone(),
        layout: Some(dataset.layout),
        scene: Some(dataset.scene.clone()),
        split: dataset.split.clone(),
        sessions,
        problems,
        errors,
    }
}

/// A warning of the readers said for the user (the dataset-wide rig note names an API).
fn plain_warning(warning: &str) -> String {
    match warning.strip_prefix("sessions have different calibrations; Dataset::rig is session ") {
        Some(rest) => format!(
            "sessions do not share one calibration (their cameras differ once fitted to the frame sizes; see the warnings above): each session uses its own, the dataset's is session {}",
            rest.split("'s").next().unwrap_or(rest)
        ),
        None => warning.to_string(),
    }
}

impl fmt::Display for DataInfo {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let layout = self
            .layout
            .map_or("unreadable".to_string(), |l| l.to_string());
        writeln!(f, "{}: {layout}", self.root.display())?;
        if let Some(s) = &self.scene {
            writeln!(
                f,
                "scene: {} fps, units {}, cube centre [{:.1}, {:.1}, {:.1}] side {:.1}, frame gap {:.3} s ({} frames)",
                s.fps,
                s.units.map_or("calibration units".to_string(), |u| u.to_string()),
                s.cube_centre[0],
                s.cube_centre[1],
                s.cube_centre[2],
                s.cube_side,
                s.frame_gap_s,
                s.frame_gap_frames()
            )?;
        }
        match &self.split {
            Some(split) => writeln!(
                f,
                "split: train {:?}, validation {:?}, test {:?}",
                split.train, split.validation, split.test
            )?,
            None if self.layout.is_some() => writeln!(f, "split: none (all sessions train)")?,
            None => {}
        }
        if self.layout.is_some() {
            writeln!(f, "{} sessions", self.sessions.len())?;
        }
        for session in &self.sessions {
            let truth = match session.ground_truth {
                Some((joints, frames)) => {
                    format!("ground truth: {joints} joints x {frames} frames")
                }
                None => "no ground truth".to_string(),
            };
            writeln!(
                f,
                "  {}: {} frames, {} cameras, {truth}",
                session.name,
                session.frame_count,
                session.cameras.len()
            )?;
            for c in &session.cameras {
                let fps = c.fps.map_or(String::new(), |r| format!(", {r} fps"));
                let files: Vec<String> = c.files.iter().map(|p| p.display().to_string()).collect();
                writeln!(
                    f,
                    "    {}: {}x{}{fps}, {} frames recorded, {}: {}",
                    c.name,
                    c.size[0],
                    c.size[1],
                    c.recorded_frames,
                    c.codec,
                    files.join(" + ")
                )?;
            }
        }
        if self.problems.is_empty() {
            writeln!(f, "problems: none")
        } else {
            writeln!(f, "problems ({}):", self.problems.len())?;
            let kinds = self.errors().iter().map(|p| ("error", p));
            kinds
                .chain(self.warnings().iter().map(|p| ("warning", p)))
                .try_for_each(|(kind, p)| writeln!(f, "  - {kind}: {p}"))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn png(dir: &Path, name: &str, w: u32, h: u32) -> PathBuf {
        let path = dir.join(name);
        crate::project::write_png(&image::RgbImage::new(w, h), &path).unwrap();
        path
    }

    #[test]
    fn crc32_is_pngs() {
        assert_eq!(crc32(b"IEND"), 0xae42_6082);
        assert_eq!(crc32(b"123456789"), 0xcbf4_3926);
    }

    #[test]
    fn whole_frames_give_their_size_and_damaged_ones_say_how() {
        let dir = tempfile::tempdir().unwrap();
        let good = png(dir.path(), "a.png", 40, 30);
        assert_eq!(check_image_file(&good), Ok([40, 30]));
        let bytes = std::fs::read(&good).unwrap();
        let cut = dir.path().join("cut.png");
        for length in [0, 7, 20, 40, bytes.len() - 1] {
            std::fs::write(&cut, &bytes[..length]).unwrap();
            let problem = check_image_file(&cut).unwrap_err();
            assert!(
                problem.contains("truncated")
                    || problem.contains("empty")
                    || problem.contains("not a PNG"),
                "{length}: {problem}"
            );
        }
        let mut flipped = bytes.clone();
        let middle = flipped.len() / 2;
        flipped[middle] ^= 0x40;
        std::fs::write(&cut, &flipped).unwrap();
        assert!(check_image_file(&cut).unwrap_err().contains("CRC"));
        let text = dir.path().join("text.png");
        std::fs::write(&text, "not an image").unwrap();
        assert!(check_image_file(&text).unwrap_err().contains("not a PNG"));
    }
}

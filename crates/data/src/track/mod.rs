//! The localiser's output, [`SubjectTrack`]: the subject's centre in every frame of a
//! session, its confidence, size and suggested cube, with an atomic CSV writer and reader.
//!
//! The file is `frame,x,y,z,confidence` rows after `# key = value` comment lines that hold
//! the session-level values:
//!
//! ```text
//! # bkind3d subject track
//! # session = s01-d1
//! # size = 250.5
//! # suggested_side = 410.2
//! # extent_min = -301.2 -280.4 20.5
//! # extent_max = 310.7 295.1 61.0
//! # measured = 118
//! # processed = 120
//! # frame_step = 1
//! frame,x,y,z,confidence
//! 0,12.5,-40.25,38.0,0.91
//! ```
//!
//! Where track files live and what a dataset's tracks say about the room: [`extent`].

pub mod extent;

pub use extent::{motion_extent, track_path};

use crate::error::DataError;
use std::io::Write;
use std::path::Path;

/// First line of every track file.
pub const MAGIC: &str = "# bkind3d subject track";
/// The column header.
const HEADER: &str = "frame,x,y,z,confidence";

/// The subject's centre over a session.
#[derive(Clone, Debug, PartialEq)]
pub struct SubjectTrack {
    /// Session name.
    pub session: String,
    /// Every frame of the session, `0..frame_count`.
    pub frames: Vec<usize>,
    /// World centre at each frame (smoothed; filled frames interpolated).
    pub centres: Vec<[f64; 3]>,
    /// Per frame in [0, 1]: the measurement's confidence (the used views' confidences
    /// summed over the number of views); 0 where the centre was filled in (no usable
    /// measurement, or a frame skipped by `frame_step`).
    pub confidence: Vec<f64>,
    /// Median subject size, world units (see `locate::triangulation::Triangulated::size`).
    pub size: f64,
    /// Side of a cube centred on the subject that holds its whole body, world units
    /// (see `locate::LocateOptions::side_factor`).
    pub suggested_side: f64,
    /// Lower corner of the box the centre moves in.
    pub extent_min: [f64; 3],
    /// Upper corner of that box.
    pub extent_max: [f64; 3],
    /// Frames with a measurement.
    pub measured: usize,
    /// Frames looked at (every `frame_step`-th).
    pub processed: usize,
    /// The `frame_step` the track was made with.
    pub frame_step: usize,
}

impl SubjectTrack {
    /// Number of frames.
    pub fn len(&self) -> usize {
        self.frames.len()
    }

    /// True for a track without frames.
    pub fn is_empty(&self) -> bool {
        self.frames.is_empty()
    }

    /// The centre at session frame `frame`.
    pub fn centre_at(&self, frame: usize) -> Option<[f64; 3]> {
        let row = self.frames.binary_search(&frame).ok()?;
        self.centres.get(row).copied()
    }

    /// Writes the track to `path` as CSV, atomically (a temporary in the same folder,
    /// renamed into place when complete).
    pub fn write_csv(&self, path: &Path) -> Result<(), DataError> {
        if self.session.contains(['\n', '\r']) {
            return Err(DataError::Unwritable {
                path: path.to_path_buf(),
                problem: format!(
                    "a session name with a line break cannot be written: {:?}",
                    self.session
                ),
            });
        }
        if self.centres.len() != self.frames.len() || self.confidence.len() != self.frames.len() {
            return Err(DataError::Unwritable {
                path: path.to_path_buf(),
                problem: format!(
                    "track of session {} has {} frames, {} centres, {} confidences",
                    self.session,
                    self.frames.len(),
                    self.centres.len(),
                    self.confidence.len()
                ),
            });
        }
        let triple = |v: [f64; 3]| format!("{} {} {}", v[0], v[1], v[2]);
        files::write_atomic_with(path, |out| {
            writeln!(out, "{MAGIC}")?;
            writeln!(out, "# session = {}", self.session)?;
            writeln!(out, "# size = {}", self.size)?;
            writeln!(out, "# suggested_side = {}", self.suggested_side)?;
            writeln!(out, "# extent_min = {}", triple(self.extent_min))?;
            writeln!(out, "# extent_max = {}", triple(self.extent_max))?;
            writeln!(out, "# measured = {}", self.measured)?;
            writeln!(out, "# processed = {}", self.processed)?;
            writeln!(out, "# frame_step = {}", self.frame_step)?;
            writeln!(out, "{HEADER}")?;
            for ((frame, c), confidence) in
                self.frames.iter().zip(&self.centres).zip(&self.confidence)
            {
                writeln!(out, "{frame},{},{},{},{confidence}", c[0], c[1], c[2])?;
            }
            Ok(())
        })?;
        Ok(())
    }

    /// Reads a track written by [`SubjectTrack::write_csv`]; errors name the file and line.
    pub fn read_csv(path: &Path) -> Result<SubjectTrack, DataError> {
        let text = std::fs::read_to_string(path).map_err(|e| DataError::io(path, e))?;
        let bad = |line: usize, message: String| {
            DataError::layout(path, format!("line {line}: {message}"))
        };
        let mut lines = text.lines().enumerate().map(|(i, l)| (i + 1, l.trim_end()));
        match lines.next() {
            Some((_, MAGIC)) => {}
            _ => {
                return Err(DataError::layout(
                    path,
                    format!("not a subject track: the first line must be `{MAGIC}`"),
                ))
            }
        }
        let mut meta = Meta::default();
        let mut header_seen = false;
        let mut track_rows = Rows::default();
        for (n, line) in lines {
            if line.is_empty() {
                continue;
            }
            if !header_seen {
                if let Some(entry) = line.strip_prefix('#') {
                    if let Some((key, value)) = entry.split_once('=') {
                        meta.set(key.trim(), value.trim()).map_err(|m| bad(n, m))?;
                    }
                    continue;
                }
                if line != HEADER {
                    return Err(bad(
                        n,
                        format!("expected the header `{HEADER}`, got `{line}`"),
                    ));
                }
                header_seen = true;
                continue;
            }
            track_rows.push(line).map_err(|m| bad(n, m))?;
        }
        if !header_seen {
            return Err(DataError::layout(path, format!("no `{HEADER}` header")));
        }
        meta.into_track(track_rows)
            .map_err(|m| DataError::layout(path, m))
    }
}

/// How far (in rig spans: the largest distance between two cameras) a track's centre may be
/// from the cameras' centroid before it is taken for a track of another rig or unit.
pub const PLAUSIBLE_SPANS: f64 = 10.0;

/// Checks that a track read from a file can place cubes for `rig`: frames numbered 0, 1, 2 ...
/// (one row per frame of the session), finite centres and sizes, confidences in [0, 1], and
/// every centre and the suggested side within [`PLAUSIBLE_SPANS`] rig spans of the cameras.
/// The message says which frame or value is wrong, and by how much.
pub fn check_track(track: &SubjectTrack, rig: &geometry::Rig) -> Result<(), String> {
    if let Some((row, &frame)) = track.frames.iter().enumerate().find(|(i, f)| *i != **f) {
        return Err(format!(
            "row {} is frame {frame}: a track has one row per frame of its session, numbered \
             from 0 (run `bkind3d locate` again)",
            row + 1
        ));
    }
    for (name, value) in [
        ("size", track.size),
        ("suggested_side", track.suggested_side),
    ] {
        if !(value.is_finite() && value >= 0.0) {
            return Err(format!(
                "# {name} = {value}: must be a finite length of 0 or more"
            ));
        }
    }
    if let Some((t, c)) = track
        .confidence
        .iter()
        .enumerate()
        .find(|(_, c)| !(0.0..=1.0).contains(*c))
    {
        return Err(format!("frame {t}: confidence {c} is not in [0, 1]"));
    }
    let centres: Vec<geometry::nalgebra::Point3<f64>> =
        rig.cameras().iter().map(|c| c.centre()).collect();
    if centres.is_empty() {
        return Ok(());
    }
    let centroid = centres
        .iter()
        .fold(geometry::nalgebra::Vector3::zeros(), |s, p| s + p.coords)
        / centres.len() as f64;
    let span = centres
        .iter()
        .flat_map(|a| centres.iter().map(move |b| (a - b).norm()))
        .fold(0.0, f64::max)
        .max(
            centres
                .iter()
                .map(|p| (p.coords - centroid).norm())
                .fold(0.0, f64::max),
        );
    if span <= 0.0 {
        return Ok(());
    }
    let limit = PLAUSIBLE_SPANS * span;
    for (t, c) in track.centres.iter().enumerate() {
        if c.iter().any(|v| !v.is_finite()) {
            return Err(format!("frame {t}: the centre {c:?} is not a finite point"));
        }
        let distance = (geometry::nalgebra::Vector3::from(*c) - centroid).norm();
        if distance > limit {
            return Err(format!(
                "frame {t}: the centre {c:?} is {distance:.4e} world units from the cameras' \
                 centroid, {:.0} times the rig's span of {span:.4e} (over the {PLAUSIBLE_SPANS} \
                 accepted): a track of another rig, or in another unit?",
                distance / span
            ));
        }
    }
    if track.suggested_side > limit {
        return Err(format!(
            "# suggested_side = {:.4e}: {:.0} times the rig's span of {span:.4e} (over the \
             {PLAUSIBLE_SPANS} accepted): a track of another rig, or in another unit?",
            track.suggested_side,
            track.suggested_side / span
        ));
    }
    Ok(())
}

/// The session-level values of a track file, as they are read.
#[derive(Default)]
struct Meta {
    session: Option<String>,
    size: Option<f64>,
    suggested_side: Option<f64>,
    extent_min: Option<[f64; 3]>,
    extent_max: Option<[f64; 3]>,
    measured: Option<usize>,
    processed: Option<usize>,
    frame_step: Option<usize>,
}

impl Meta {
    /// Records `key = value`; unknown keys are ignored (newer files may add some).
    fn set(&mut self, key: &str, value: &str) -> Result<(), String> {
        let number = |v: &str| {
            v.parse::<f64>()
                .map_err(|_| format!("{key}: `{v}` is not a number"))
        };
        let count = |v: &str| {
            v.parse::<usize>()
                .map_err(|_| format!("{key}: `{v}` is not a count"))
        };
        let triple = |v: &str| -> Result<[f64; 3], String> {
            let parts: Vec<&str> = v.split_whitespace().collect();
            let [x, y, z] = parts[..] else {
                return Err(format!("{key}: expected three numbers, got `{v}`"));
            };
            Ok([number(x)?, number(y)?, number(z)?])
        };
        match key {
            "session" => self.session = Some(value.to_string()),
            "size" => self.size = Some(number(value)?),
            "suggested_side" => self.suggested_side = Some(number(value)?),
            "extent_min" => self.extent_min = Some(triple(value)?),
            "extent_max" => self.extent_max = Some(triple(value)?),
            "measured" => self.measured = Some(count(value)?),
            "processed" => self.processed = Some(count(value)?),
            "frame_step" => self.frame_step = Some(count(value)?),
            _ => {}
        }
        Ok(())
    }

    fn into_track(self, rows: Rows) -> Result<SubjectTrack, String> {
        let missing = |key: &str| format!("the header comments lack `# {key} = ...`");
        Ok(SubjectTrack {
            session: self.session.ok_or_else(|| missing("session"))?,
            frames: rows.frames,
            centres: rows.centres,
            confidence: rows.confidence,
            size: self.size.ok_or_else(|| missing("size"))?,
            suggested_side: self
                .suggested_side
                .ok_or_else(|| missing("suggested_side"))?,
            extent_min: self.extent_min.ok_or_else(|| missing("extent_min"))?,
            extent_max: self.extent_max.ok_or_else(|| missing("extent_max"))?,
            measured: self.measured.ok_or_else(|| missing("measured"))?,
            processed: self.processed.ok_or_else(|| missing("processed"))?,
            frame_step: self.frame_step.ok_or_else(|| missing("frame_step"))?,
        })
    }
}

/// The rows of a track file, as they are read.
#[derive(Default)]
struct Rows {
    frames: Vec<usize>,
    centres: Vec<[f64; 3]>,
    confidence: Vec<f64>,
}

impl Rows {
    fn push(&mut self, line: &str) -> Result<(), String> {
        let fields: Vec<&str> = line.split(',').map(str::trim).collect();
        let [frame, x, y, z, confidence] = fields[..] else {
            return Err(format!(
                "expected 5 fields ({HEADER}), got {}",
                fields.len()
            ));
        };
        let number = |name: &str, v: &str| {
            v.parse::<f64>()
                .map_err(|_| format!("{name}: `{v}` is not a number"))
        };
        let frame: usize = frame
            .parse()
            .map_err(|_| format!("frame: `{frame}` is not a frame index"))?;
        if let Some(&last) = self.frames.last() {
            if frame <= last {
                return Err(format!(
                    "frame {frame} after frame {last} (frames must increase)"
                ));
            }
        }
        self.frames.push(frame);
        self.centres
            .push([number("x", x)?, number("y", y)?, number("z", z)?]);
        self.confidence.push(number("confidence", confidence)?);
        Ok(())
    }
}

//! NumPy `.npz` archives (a zip of `.npy` arrays, as `numpy.savez` writes and `numpy.load`
//! reads) and the keypoint archive `predict` writes: keypoints, frames, skeleton, cameras.

use crate::error::{write_atomically, FormatError};
use crate::npy::{NpyArray, NpyData};
use crate::sequence::PoseSequence;
use geometry::nalgebra::{Matrix3, Vector3};
use geometry::{Camera, Distortion};
use std::collections::BTreeMap;
use std::fs;
use std::io::{Read, Write};
use std::path::Path;
use zip::write::FileOptions;
use zip::{CompressionMethod, ZipArchive, ZipWriter};

/// Writes named arrays as an uncompressed `.npz` (entries `<name>.npy`, like `numpy.savez`).
pub fn write_npz(path: &Path, arrays: &BTreeMap<String, NpyArray>) -> Result<(), FormatError> {
    write_atomically(path, |out| {
        let mut zip = ZipWriter::new(std::io::Cursor::new(Vec::new()));
        // A fixed date (the zip epoch, as numpy writes) keeps the bytes reproducible, also
        // when another crate of the build turns on zip's clock.
        let options = FileOptions::default()
            .compression_method(CompressionMethod::Stored)
            .last_modified_time(zip::DateTime::default())
            .large_file(true);
        for (name, array) in arrays {
            zip.start_file(format!("{name}.npy"), options)?;
            zip.write_all(&array.to_bytes())?;
        }
        out.write_all(&zip.finish()?.into_inner())
    })
}

/// Reads every array of an `.npz` (stored or deflated entries), keyed by name without `.npy`.
pub fn read_npz(path: &Path) -> Result<BTreeMap<String, NpyArray>, FormatError> {
    let file = fs::File::open(path).map_err(|e| FormatError::io(path, e))?;
    let archive = |what: String| {
        move |source| FormatError::Archive {
            path: path.to_path_buf(),
            what,
            source,
        }
    };
    let mut zip = ZipArchive::new(file).map_err(archive("not a .npz (zip) archive".into()))?;
    let mut arrays = BTreeMap::new();
    for i in 0..zip.len() {
        let mut entry = zip.by_index(i).map_err(archive(format!("zip entry {i}")))?;
        let name = entry.name().to_string();
        let mut bytes = Vec::with_capacity(entry.size() as usize);
        entry
            .read_to_end(&mut bytes)
            .map_err(|e| archive(format!("entry {name}"))(e.into()))?;
        let array = NpyArray::from_bytes(&bytes)
            .map_err(|problem| FormatError::invalid(path, format!("entry {name}: {problem}")))?;
        arrays.insert(name.trim_end_matches(".npy").to_string(), array);
    }
    Ok(arrays)
}

/// What `predict` stores per session in `<session>.npz`.
///
/// Arrays: `keypoints` `[T, J, 3]` f8 (world units), `frames` `[T]` i8, `keypoint_names` `[J]`
/// unicode, `edges` `[E, 2]` i8 (the active pairs), `edge_weights` `[E]` f8 (their learned
/// weights), and the cameras: `camera_names` `[C]`, `camera_sizes` `[C, 2]` i8 (width, height),
/// `camera_matrices` `[C, 3, 3]`, `camera_distortions` `[C, 5]` (OpenCV order; a fisheye's 4
/// coefficients padded with 0), `camera_fisheye` `[C]` bool, `camera_rotations` `[C, 3, 3]` and
/// `camera_translations` `[C, 3]` (world -> camera, OpenCV).
///
/// [`write_scored_keypoint_archive`] adds `confidence` `[T, J]` f8, each keypoint's confidence
/// (for `predict`: the peak voxel probability of its 3D heatmap); archives without it still
/// load ([`read_scored_keypoint_archive`] then gives `None`).
#[derive(Clone, Debug, PartialEq)]
pub struct KeypointArchive {
    /// Keypoints and frame numbers.
    pub keypoints: PoseSequence,
    /// Active pairs of keypoint indices, `[E]`.
    pub edges: Vec<[usize; 2]>,
    /// Weight of each edge, `[E]`.
    pub edge_weights: Vec<f64>,
    /// The cameras the keypoints were inferred from, `[C]`.
    pub cameras: Vec<Camera>,
}

fn float(shape: Vec<usize>, values: Vec<f64>) -> NpyArray {
    NpyArray {
        shape,
        data: NpyData::Float(values),
    }
}

fn int(shape: Vec<usize>, values: Vec<i64>) -> NpyArray {
    NpyArray {
        shape,
        data: NpyData::Int(values),
    }
}

/// Writes a [`KeypointArchive`] as `.npz`.
pub fn write_keypoint_archive(path: &Path, archive: &KeypointArchive) -> Result<(), FormatError> {
    write_npz(path, &archive_arrays(path, archive)?)
}

/// Name of the per-keypoint confidence array, `[T, J]` f8.
pub const CONFIDENCE: &str = "confidence";

/// Writes a [`KeypointArchive`] as `.npz` with each keypoint's `confidence` (`[T * J]`,
/// row-major like the keypoints; NaN where unknown) as the array `confidence` `[T, J]`.
///
/// ```
/// let dir = tempfile::tempdir().unwrap();
/// let path = dir.path().join("s1.npz");
/// let archive = pose::KeypointArchive {
///     keypoints: pose::PoseSequence::new(vec!["kp00".into()], vec![0, 1],
///         vec![[1.0, 2.0, 3.0], [4.0, 5.0, 6.0]]).unwrap(),
///     edges: vec![],
///     edge_weights: vec![],
///     cameras: vec![],
/// };
/// pose::npz::write_scored_keypoint_archive(&path, &archive, &[0.5, 0.25]).unwrap();
/// let (back, confidence) = pose::npz::read_scored_keypoint_archive(&path).unwrap();
/// assert_eq!((back, confidence), (archive, Some(vec![0.5, 0.25])));
/// ```
pub fn write_scored_keypoint_archive(
    path: &Path,
    archive: &KeypointArchive,
    confidence: &[f64],
) -> Result<(), FormatError> {
    let k = &archive.keypoints;
    let (t, j) = (k.num_frames(), k.num_joints());
    if confidence.len() != t * j {
        return Err(FormatError::invalid(
            path,
            format!(
                "{} confidences for {t} frames of {j} keypoints (T * J = {})",
                confidence.len(),
                t * j
            ),
        ));
    }
    let mut arrays = archive_arrays(path, archive)?;
    arrays.insert(CONFIDENCE.into(), float(vec![t, j], confidence.to_vec()));
    write_npz(path, &arrays)
}

/// The arrays of a [`KeypointArchive`] (without confidence).
fn archive_arrays(
    path: &Path,
    archive: &KeypointArchive,
) -> Result<BTreeMap<String, NpyArray>, FormatError> {
    let k = &archive.keypoints;
    if archive.edges.len() != archive.edge_weights.len() {
        return Err(FormatError::invalid(
            path,
            "edges and edge_weights differ in length",
        ));
    }
    let c = archive.cameras.len();
    let row_major = |m: &Matrix3<f64>| m.transpose().as_slice().to_vec();
    let cams = &archive.cameras;
    let mut arrays = BTreeMap::new();
    let mut put = |name: &str, array: NpyArray| arrays.insert(name.to_string(), array);
    put(
        "keypoints",
        float(
            vec![k.num_frames(), k.num_joints(), 3],
            k.positions.as_flattened().to_vec(),
        ),
    );
    put(
        "frames",
        int(
            vec![k.num_frames()],
            k.frames.iter().map(|&f| f as i64).collect(),
        ),
    );
    put(
        "keypoint_names",
        NpyArray {
            shape: vec![k.num_joints()],
            data: NpyData::Str(k.joint_names.clone()),
        },
    );
    put(
        "edges",
        int(
            vec![archive.edges.len(), 2],
            archive.edges.iter().flatten().map(|&i| i as i64).collect(),
        ),
    );
    put(
        "edge_weights",
        float(
            vec![archive.edge_weights.len()],
            archive.edge_weights.clone(),
        ),
    );
    put(
        "camera_names",
        NpyArray {
            shape: vec![c],
            data: NpyData::Str(cams.iter().map(|cam| cam.name.clone()).collect()),
        },
    );
    put(
        "camera_sizes",
        int(
            vec![c, 2],
            cams.iter()
                .flat_map(|cam| cam.size.map(i64::from))
                .collect(),
        ),
    );
    put(
        "camera_matrices",
        float(
            vec![c, 3, 3],
            cams.iter().flat_map(|cam| row_major(&cam.k)).collect(),
        ),
    );
    let mut distortions = Vec::with_capacity(5 * c);
    for cam in cams {
        let mut coefficients = cam.distortion.coefficients();
        coefficients.resize(5, 0.0);
        distortions.extend(coefficients);
    }
    put("camera_distortions", float(vec![c, 5], distortions));
    put(
        "camera_fisheye",
        NpyArray {
            shape: vec![c],
            data: NpyData::Bool(
                cams.iter()
                    .map(|cam| matches!(cam.distortion, Distortion::Fisheye(_)))
                    .collect(),
            ),
        },
    );
    put(
        "camera_rotations",
        float(
            vec![c, 3, 3],
            cams.iter().flat_map(|cam| row_major(&cam.r)).collect(),
        ),
    );
    put(
        "camera_translations",
        float(
            vec![c, 3],
            cams.iter()
                .flat_map(|cam| cam.t.as_slice().to_vec())
                .collect(),
        ),
    );
    Ok(arrays)
}

/// Reads a keypoint archive. Only `keypoints` `[T, J, 3]` is required, so that other tools'
/// `.npz` files can be scored: `frames` defaults to `0..T`, `keypoint_names` to `kp00, ...`,
/// the skeleton and the cameras to empty.
pub fn read_keypoint_archive(path: &Path) -> Result<KeypointArchive, FormatError> {
    Ok(read_scored_keypoint_archive(path)?.0)
}

/// Reads a keypoint archive (as [`read_keypoint_archive`]) and its per-keypoint confidence
/// `[T * J]` (row-major like the keypoints), `None` when the archive has no `confidence`
/// array (archives written before it was stored, other tools' files).
pub fn read_scored_keypoint_archive(
    path: &Path,
) -> Result<(KeypointArchive, Option<Vec<f64>>), FormatError> {
    let arrays = read_npz(path)?;
    let bad = |problem: String| FormatError::invalid(path, problem);
    let floats = |name: &str, shape: &[Option<usize>]| -> Result<Option<Vec<f64>>, FormatError> {
        let Some(array) = arrays.get(name) else {
            return Ok(None);
        };
        let fits = array.shape.len() == shape.len()
            && array
                .shape
                .iter()
                .zip(shape)
                .all(|(&d, s)| s.is_none_or(|s| s == d));
        if !fits {
            let expected: Vec<String> = shape
                .iter()
                .map(|s| s.map_or("any".to_string(), |d| d.to_string()))
                .collect();
            return Err(bad(format!(
                "array {name:?} has shape {:?}, expected [{}]",
                array.shape,
                expected.join(", ")
            )));
        }
        array
            .to_f64()
            .map(Some)
            .ok_or_else(|| bad(format!("array {name:?} is not numeric")))
    };
    let positions = floats("keypoints", &[None, None, Some(3)])?
        .ok_or_else(|| bad("no \"keypoints\" array (expected shape [T, J, 3])".into()))?;
    let shape = &arrays["keypoints"].shape;
    let (t, j) = (shape[0], shape[1]);
    let frames = match floats("frames", &[Some(t)])? {
        Some(values) => values
            .iter()
            .map(|&f| {
                frame_number(f)
                    .ok_or_else(|| bad(format!("frame number {f} is not a non-negative integer")))
            })
            .collect::<Result<_, _>>()?,
        None => (0..t).collect(),
    };
    let joint_names = match arrays.get("keypoint_names") {
        Some(NpyArray {
            shape,
            data: NpyData::Str(names),
        }) if shape == &[j] => names.clone(),
        Some(_) => return Err(bad(format!("\"keypoint_names\" must be {j} strings"))),
        None => PoseSequence::keypoint_names(j),
    };
    let keypoints = PoseSequence::new(
        joint_names,
        frames,
        positions
            .chunks_exact(3)
            .map(|c| [c[0], c[1], c[2]])
            .collect(),
    )
    .map_err(|source| FormatError::Shape {
        path: path.to_path_buf(),
        source,
    })?;
    let edges: Vec<[usize; 2]> = floats("edges", &[None, Some(2)])?
        .unwrap_or_default()
        .chunks_exact(2)
        .map(|e| match (frame_number(e[0]), frame_number(e[1])) {
            (Some(a), Some(b)) if a < j && b < j => Ok([a, b]),
            _ => Err(bad(format!(
                "edge {e:?} is not a pair of keypoint indices below {j}"
            ))),
        })
        .collect::<Result<_, _>>()?;
    let edge_weights = floats("edge_weights", &[Some(edges.len())])?
        .unwrap_or_else(|| vec![f64::NAN; edges.len()]);
    let cameras = read_cameras(&arrays, path)?;
    let confidence = floats(CONFIDENCE, &[Some(t), Some(j)])?;
    Ok((
        KeypointArchive {
            keypoints,
            edges,
            edge_weights,
            cameras,
        },
        confidence,
    ))
}

/// A float holding a non-negative integer, as an index.
fn frame_number(value: f64) -> Option<usize> {
    (value >= 0.0 && value.fract() == 0.0 && value < 2f64.powi(53)).then_some(value as usize)
}

/// The cameras of an archive: all of the `camera_*` arrays, or none.
fn read_cameras(
    arrays: &BTreeMap<String, NpyArray>,
    path: &Path,
) -> Result<Vec<Camera>, FormatError> {
    let Some(names) = arrays.get("camera_names") else {
        return Ok(Vec::new());
    };
    let NpyData::Str(names) = &names.data else {
        return Err(FormatError::invalid(
            path,
            "\"camera_names\" must be strings",
        ));
    };
    let c = names.len();
    let get = |name: &str, shape: &[usize]| -> Result<Vec<f64>, FormatError> {
        arrays
            .get(name)
            .filter(|a| a.shape == shape)
            .and_then(NpyArray::to_f64)
            .ok_or_else(|| {
                FormatError::invalid(
                    path,
                    format!("camera array {name:?} missing or not of shape {shape:?}"),
                )
            })
    };
    let sizes = get("camera_sizes", &[c, 2])?;
    let matrices = get("camera_matrices", &[c, 3, 3])?;
    let distortions = get("camera_distortions", &[c, 5])?;
    let fisheye = get("camera_fisheye", &[c])?;
    let rotations = get("camera_rotations", &[c, 3, 3])?;
    let translations = get("camera_translations", &[c, 3])?;
    (0..c)
        .map(|i| {
            let d = &distortions[5 * i..5 * i + 5];
            let distortion = if fisheye[i] != 0.0 {
                Distortion::Fisheye([d[0], d[1], d[2], d[3]])
            } else {
                Distortion::Pinhole([d[0], d[1], d[2], d[3], d[4]])
            };
            let size = [sizes[2 * i], sizes[2 * i + 1]];
            if size
                .iter()
                .any(|&s| frame_number(s).is_none() || s > f64::from(u32::MAX))
            {
                return Err(FormatError::invalid(
                    path,
                    format!("camera {} has size {size:?}", names[i]),
                ));
            }
            Ok(Camera {
                name: names[i].clone(),
                size: [size[0] as u32, size[1] as u32],
                k: Matrix3::from_row_slice(&matrices[9 * i..9 * i + 9]),
                distortion,
                r: Matrix3::from_row_slice(&rotations[9 * i..9 * i + 9]),
                t: Vector3::from_row_slice(&translations[3 * i..3 * i + 3]),
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn archive() -> KeypointArchive {
        KeypointArchive {
            keypoints: PoseSequence::new(
                vec!["a".into(), "b".into()],
                vec![3, 4, 5],
                (0..6).map(|i| [i as f64, 0.5, -1.0]).collect(),
            )
            .unwrap(),
            edges: vec![[0, 1]],
            edge_weights: vec![0.75],
            cameras: Vec::new(),
        }
    }

    #[test]
    fn confidence_is_stored_beside_the_keypoints_and_optional_on_read() {
        let dir = tempfile::tempdir().unwrap();
        let scored = dir.path().join("scored.npz");
        let confidence = [0.9, 0.1, f64::NAN, 0.5, 0.25, 1.0];
        write_scored_keypoint_archive(&scored, &archive(), &confidence).unwrap();
        let arrays = read_npz(&scored).unwrap();
        assert_eq!(arrays[CONFIDENCE].shape, [3, 2]);
        let (back, read) = read_scored_keypoint_archive(&scored).unwrap();
        assert_eq!(back, archive());
        let read = read.unwrap();
        assert_eq!(read.len(), 6);
        assert!(read[2].is_nan());
        assert_eq!([read[0], read[5]], [0.9, 1.0]);
        assert_eq!(read_keypoint_archive(&scored).unwrap(), archive());

        let plain = dir.path().join("plain.npz");
        write_keypoint_archive(&plain, &archive()).unwrap();
        assert_eq!(
            read_scored_keypoint_archive(&plain).unwrap(),
            (archive(), None),
            "an archive without confidence still loads"
        );
    }

    #[test]
    fn confidence_of_the_wrong_size_is_refused() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("bad.npz");
        let error = write_scored_keypoint_archive(&path, &archive(), &[0.5; 5]).unwrap_err();
        assert!(error.to_string().contains("5 confidences"), "{error}");
        assert!(!path.exists(), "nothing written");
        let mut arrays = archive_arrays(&path, &archive()).unwrap();
        arrays.insert(CONFIDENCE.into(), float(vec![2, 3], vec![0.5; 6]));
        write_npz(&path, &arrays).unwrap();
        let error = read_scored_keypoint_archive(&path).unwrap_err();
        assert!(error.to_string().contains("\"confidence\""), "{error}");
    }
}

//! One session's NWB file: the keypoints with their confidence, the session's own calibrated
//! cameras, the skeleton (the learned weights' spanning tree, every weight listed), and what
//! DANDI asks for: a stable identifier, the session id, the start of the recording and the
//! subject's details where the dataset's `metadata.toml` or `predict`'s options give them.

use crate::spec::FolderSpec;
use crate::tree::{spanning_tree, TREE_RULE};
use crate::{PredictionsError, SCORER};
use geometry::{Camera, Rig};
use pose::PoseSequence;
use std::path::Path;

/// What an NWB file records of how a session was seen.
pub(crate) struct Seen<'a> {
    /// The session's name.
    pub session: &'a str,
    /// The session's own calibration of the cameras used.
    pub cameras: &'a [Camera],
    /// The session's subject.
    pub subject: &'a str,
}

/// A name DANDI takes as an id: `/` (a session `S9/Walking-1`) becomes `-`.
pub fn dandi_id(name: &str) -> String {
    name.replace('/', "-")
}

/// The `identifier` of a session's NWB file: the subject and the session (`rat1_s01-d1`; the
/// session alone when it names its own subject), the same on every export, so that DANDI
/// and movement (which names the individual after it) see the same file again.
///
/// ```
/// assert_eq!(predictions::nwb::identifier("rat1", "s01-d1"), "rat1_s01-d1");
/// assert_eq!(predictions::nwb::identifier("S9/Walking-1", "S9/Walking-1"), "S9-Walking-1");
/// ```
pub fn identifier(subject: &str, session: &str) -> String {
    if subject == session {
        dandi_id(session)
    } else {
        format!("{}_{}", dandi_id(subject), dandi_id(session))
    }
}

/// Writes one session's keypoints as an NWB file: times from the frame rate, the length
/// unit, the session's calibrated cameras, the skeleton and every learned weight, the
/// confidence of every keypoint, the metadata of `spec`.
pub(crate) fn write_session_nwb(
    path: &Path,
    spec: &FolderSpec,
    seen: &Seen,
    poses: &PoseSequence,
    confidence: &[f64],
) -> Result<(), PredictionsError> {
    let rig = Rig::new(seen.cameras.to_vec()).map_err(PredictionsError::Cameras)?;
    let description = format!("session {} of {}", seen.session, spec.data.display());
    let subject_id = dandi_id(seen.subject);
    let mut nwb = export::NwbInput::new(
        &description,
        &subject_id,
        poses,
        confidence,
        export::Timing::Fps(spec.fps),
    );
    let metadata = &spec.metadata;
    nwb.identifier = Some(identifier(seen.subject, seen.session));
    nwb.session_id = Some(dandi_id(seen.session));
    nwb.session_start_time = metadata.start_time(seen.session).map(str::to_string);
    nwb.experimenter = metadata.experimenter.clone();
    nwb.experiment_description = metadata.experiment_description.clone();
    nwb.keywords = metadata.keywords.clone();
    nwb.institution = metadata.institution.clone();
    nwb.lab = metadata.lab.clone();
    let details = metadata.subject_details(seen.subject);
    nwb.species = details.species;
    // nwbinspector and DANDI ask for the subject's sex; "U" is NWB's "unknown".
    nwb.sex = Some(details.sex.unwrap_or_else(|| "U".into()));
    nwb.age = details.age;
    nwb.subject_description = details.description;
    nwb.unit = match &spec.unit {
        Some(symbol) => symbol.clone(),
        None => "unknown (the calibration's length unit)".to_string(),
    };
    let tree = spanning_tree(spec.keypoints, &spec.edges, &spec.edge_weights);
    let weights: Vec<([usize; 2], f64)> = spec
        .edges
        .iter()
        .copied()
        .zip(spec.edge_weights.iter().copied())
        .collect();
    nwb.edges = &tree;
    nwb.edge_rule = Some(TREE_RULE.into());
    nwb.edge_weights = Some(&weights);
    nwb.rig = Some(&rig);
    nwb.scorer = SCORER.into();
    nwb.software_version = env!("CARGO_PKG_VERSION").into();
    export::write_nwb(path, &nwb).map_err(PredictionsError::Export)
}

//! What an NWB file of bkind3d's keypoints holds: [`NwbInput`], its [`Timing`], and the
//! default texts.

use geometry::Rig;
use pose::PoseSequence;

/// When the frames were taken.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Timing<'a> {
    /// A constant frame rate (frames per second): frame number `f` is at `f / fps` seconds
    /// after the session start. Consecutive frame numbers are written as NWB's regular
    /// sampling (`starting_time` and `rate`), others as one timestamp per frame.
    Fps(f64),
    /// One time per pose row, in seconds after the session start, strictly increasing.
    Timestamps(&'a [f64]),
}

/// Everything an NWB file of bkind3d's keypoints holds. [`NwbInput::new`] fills the optional
/// fields with defaults; set the public fields to change them.
#[derive(Clone, Debug)]
pub struct NwbInput<'a> {
    /// The file's `identifier`; `None`: a fresh random UUID. Give a stable one (the same
    /// for every export of the same session) so that DANDI recognises the file again.
    pub identifier: Option<String>,
    /// The `session_description`: the session's name or a sentence about it.
    pub session_description: String,
    /// `/general/session_id`: the session's name (DANDI names the file's session after it);
    /// no `/` (DANDI refuses it).
    pub session_id: Option<String>,
    /// `session_start_time` (and `timestamps_reference_time`) as RFC 3339 text with a UTC
    /// offset (`2024-03-01T09:30:00+01:00`, `...Z`); `None`: unknown, written as
    /// [`UNKNOWN_SESSION_START`] with a note saying so in `/general/notes` (never the time
    /// of writing, so that the file is the same on every export).
    pub session_start_time: Option<String>,
    /// `/general/experimenter`: who recorded the session (`Last, First`), if known.
    pub experimenter: Vec<String>,
    /// `/general/experiment_description`: what the experiment was, if given.
    pub experiment_description: Option<String>,
    /// `/general/keywords`, if any.
    pub keywords: Vec<String>,
    /// `/general/institution`, if known.
    pub institution: Option<String>,
    /// `/general/lab`, if known.
    pub lab: Option<String>,
    /// The subject's `subject_id` (one subject per file, as ndx-pose and keypoint-MoSeq
    /// expect); no `/` (DANDI refuses it).
    pub subject_id: String,
    /// The subject's `species` (the Latin binomial, e.g. `Mus musculus`, or an NCBI taxonomy
    /// URL), if known. DANDI requires it.
    pub species: Option<String>,
    /// The subject's `sex` (`M`, `F`, `U` for unknown, `O` for other), if known. DANDI
    /// requires it.
    pub sex: Option<String>,
    /// The subject's `age` as an ISO 8601 duration (`P90D`, or a range `P90D/P120D`), with
    /// respect to birth, if known. DANDI requires it.
    pub age: Option<String>,
    /// The subject's `description`, if any.
    pub subject_description: Option<String>,
    /// The keypoints, in world units: one PoseEstimationSeries per joint, named after it.
    pub poses: &'a PoseSequence,
    /// Confidence of each position, `[T * J]` row-major like the positions (in [0, 1]; NaN
    /// where unknown).
    pub confidence: &'a [f64],
    /// How the confidence was computed (the `definition` of every `confidence` dataset).
    pub confidence_definition: String,
    /// The time of each pose row.
    pub timing: Timing<'a>,
    /// The positions' unit (`unit` of every `data`): NWB's names (`millimeters`,
    /// `centimeters`, `meters`, `micrometers`); `mm`, `cm`, `m`, `um` and the British
    /// spellings are written as those (see [`super::nwb_unit`]), anything else as given.
    pub unit: String,
    /// What the coordinates are relative to (every series' `reference_frame`).
    pub reference_frame: String,
    /// Skeleton edges as joint index pairs (the Skeleton's `edges`).
    pub edges: &'a [[usize; 2]],
    /// How [`NwbInput::edges`] were chosen, appended to the PoseEstimation's description.
    pub edge_rule: Option<String>,
    /// Learned weights of every learned edge (`pair`, weight), listed in the
    /// PoseEstimation's description: ndx-pose's Skeleton has no field for them.
    pub edge_weights: Option<&'a [([usize; 2], f64)]>,
    /// The calibrated cameras, written as CalibratedCamera devices.
    pub rig: Option<&'a Rig>,
    /// The PoseEstimation's `scorer`.
    pub scorer: String,
    /// The PoseEstimation's `description` (the cameras and edge weights are appended).
    pub description: String,
    /// The `version` of `source_software` ("bkind3d").
    pub software_version: String,
}

/// Default `confidence_definition`.
pub const CONFIDENCE_DEFINITION: &str = "Peak voxel probability of the keypoint's 3D heatmap \
    in bkind3d's volumetric bottleneck, in [0, 1]; NaN where unknown.";
/// Default `reference_frame`.
pub const REFERENCE_FRAME: &str = "The world frame of the camera calibration (OpenCV \
    convention: a camera maps a world point X to R X + t, see the CalibratedCamera devices in \
    /general/devices); origin and axes as calibrated.";
/// Default PoseEstimation `description`.
pub const DESCRIPTION: &str = "3D keypoints discovered by bkind3d (BKinD-3D, self-supervised \
    3D keypoint discovery from calibrated multi-view video), one PoseEstimationSeries per \
    keypoint, fused from all cameras in a 3D volume.";
/// The `source_software` of every file.
pub const SOURCE_SOFTWARE: &str = "bkind3d";
/// The `session_start_time` written when the start of the recording is not known: a fixed
/// date (not the time of writing, so that exports of the same session are the same file;
/// after 1980, which nwbinspector takes for a forgotten default), named as a placeholder in
/// `/general/notes`.
pub const UNKNOWN_SESSION_START: &str = "2000-01-01T00:00:00+00:00";
/// The `/general/notes` of a file whose session start is [`UNKNOWN_SESSION_START`].
pub const UNKNOWN_SESSION_START_NOTE: &str = "session_start_time is a placeholder \
    (2000-01-01T00:00:00+00:00): the start of the recording was not given; all times are \
    seconds from the first frame of the recording.";

impl<'a> NwbInput<'a> {
    /// The input for `poses` with their `confidence` (`[T * J]`) and `timing`, of the session
    /// `session_description` and the subject `subject_id`; the rest defaults: a random
    /// identifier, no session id, an unknown session start ([`UNKNOWN_SESSION_START`]), unit
    /// `millimeters`, [`CONFIDENCE_DEFINITION`], [`REFERENCE_FRAME`], [`DESCRIPTION`],
    /// scorer `bkind3d`, this crate's version, no subject details, no experimenter, no edges,
    /// no cameras.
    pub fn new(
        session_description: &str,
        subject_id: &str,
        poses: &'a PoseSequence,
        confidence: &'a [f64],
        timing: Timing<'a>,
    ) -> NwbInput<'a> {
        NwbInput {
            identifier: None,
            session_description: session_description.into(),
            session_id: None,
            session_start_time: None,
            experimenter: Vec::new(),
            experiment_description: None,
            keywords: Vec::new(),
            institution: None,
            lab: None,
            subject_id: subject_id.into(),
            species: None,
            sex: None,
            age: None,
            subject_description: None,
            poses,
            confidence,
            confidence_definition: CONFIDENCE_DEFINITION.into(),
            timing,
            unit: "millimeters".into(),
            reference_frame: REFERENCE_FRAME.into(),
            edges: &[],
            edge_rule: None,
            edge_weights: None,
            rig: None,
            scorer: SOURCE_SOFTWARE.into(),
            description: DESCRIPTION.into(),
            software_version: env!("CARGO_PKG_VERSION").into(),
        }
    }
}

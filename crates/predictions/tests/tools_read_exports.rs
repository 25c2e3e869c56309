//! A predictions folder with every format, as the field's own tools took it (fixtures by
//! `tools/check_predictions_exports.py` from the folders of `examples/write_predictions_samples`,
//! which this writer still writes): anipose 1.1.24's `filter-3d`, `label-3d` and
//! `label-2d-proj` under their defaults, keypoint-MoSeq 0.8.1's default (recursive) loaders,
//! nwbinspector 0.7.2 with DANDI's configuration, `dandi organize`, movement 0.15.

mod common;

use common::{fixture, SESSIONS};
use hdf5::types::VarLenUnicode;
use serde_json::json;

/// The sample folder `predictions` (with `predictions-dlc3d` beside it) in a fresh folder.
fn written(metadata: predictions::Metadata) -> (tempfile::TempDir, std::path::PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("predictions");
    common::write_sample(&out, metadata);
    (dir, out)
}

fn text(file: &hdf5::File, name: &str) -> Option<String> {
    let dataset = file.dataset(name).ok()?;
    Some(
        dataset
            .read_scalar::<VarLenUnicode>()
            .unwrap()
            .as_str()
            .to_string(),
    )
}

#[test]
fn anipose_keeps_every_known_point_under_its_defaults() {
    let checked = fixture("anipose_checked.json");
    assert_eq!(checked["versions"]["anipose"], "1.1.24");
    // anipose's own defaults: filter-3d drops errors over 15 px; no optimisation, so the
    // label commands take a NaN error for 10000.
    assert_eq!(checked["config"]["filter3d"]["offset_threshold"], 15);
    assert_eq!(checked["config"]["triangulation_optim"], false);
    let (_dir, out) = written(predictions::Metadata::default());
    for (session, frames) in SESSIONS {
        let found = &checked["sessions"][session];
        // The file anipose read is the one this writer writes.
        let csv = out.join(format!("{session}.csv"));
        assert_eq!(found["csv_sha256"], common::sha256(&csv), "{session}");
        let now = &found["as_written"];
        let known = now["known"].as_u64().unwrap();
        assert_eq!(now["points"], (frames * common::KEYPOINTS) as u64);
        assert!(known > 0);
        assert!(
            now["filter_3d_kept_share"].as_f64().unwrap() > 0.95,
            "{session}: {now}"
        );
        assert_eq!(now["label_3d_points"], known, "{session}");
        assert!(now["label_2d_proj_share"].as_f64().unwrap() > 0.95);
        // As written before (error NaN), anipose kept nothing.
        let before = &found["with_error_nan_as_before"];
        assert_eq!(
            (&before["filter_3d_kept"], &before["label_3d_points"]),
            (&json!(0), &json!(0))
        );
        // Known points have error 0, unknown ones NaN, as the CSV says.
        let table = pose::read_pose3d_csv(&csv).unwrap();
        let unknown = table
            .poses
            .positions
            .iter()
            .filter(|p| p.iter().any(|v| !v.is_finite()))
            .count() as u64;
        assert_eq!(unknown + known, now["points"].as_u64().unwrap());
        assert!(table.error.iter().all(|e| *e == 0.0 || e.is_nan()));
    }
}

#[test]
fn keypoint_moseq_loads_the_folder_with_every_format_with_its_defaults() {
    let checked = fixture("moseq_checked.json");
    assert_eq!(checked["versions"]["keypoint-moseq"], "0.8.1");
    let (dir, out) = written(predictions::Metadata::default());
    // The folder it loaded is the one written now; the DeepLabCut-3D CSVs are beside it.
    assert_eq!(checked["listing"], json!(common::listing(&out)));
    assert_eq!(
        common::listing(&dir.path().join("predictions-dlc3d")),
        ["S9/Walking-1.csv", "s01-d1.csv"]
    );
    let names: Vec<String> = (0..common::KEYPOINTS)
        .map(|k| format!("kp{k:02}"))
        .collect();
    for loader in ["anipose", "nwb"] {
        let loaded = &checked[loader];
        assert_eq!(
            loaded["call"],
            format!("kpms.load_keypoints(predictions, '{loader}')")
        );
        assert_eq!(loaded["bodyparts"], json!(names), "{loader}");
        for (session, frames) in SESSIONS {
            // keypoint-MoSeq names a recording after its file, without the folders.
            let name = session.rsplit('/').next().unwrap();
            assert_eq!(
                loaded["coordinates_shape"][name],
                json!([frames, common::KEYPOINTS, 3]),
                "{loader} {name}"
            );
            assert_eq!(
                loaded["confidences_shape"][name],
                json!([frames, common::KEYPOINTS])
            );
        }
        assert_eq!(loaded["nan_coordinates"]["s01-d1"], 4, "{loader}");
    }
    // With the DeepLabCut-3D CSVs inside the folder, as written before, the same call failed.
    assert_eq!(checked["before_dlc3d_inside"]["ok"], false);
}

#[test]
fn nwbinspector_with_dandis_config_asks_only_for_what_the_user_did_not_give() {
    let checked = fixture("nwbinspector_checked.json");
    assert_eq!(checked["versions"]["nwbinspector"], "0.7.2");
    for session in SESSIONS.map(|(s, _)| s) {
        let described = &checked["files"][format!("described/{session}.nwb")];
        assert_eq!(described, &json!([]), "{session}");
        let mut plain: Vec<&str> = checked["files"][format!("plain/{session}.nwb")]
            .as_array()
            .unwrap()
            .iter()
            .map(|f| f.as_str().unwrap().split(' ').nth(1).unwrap())
            .collect();
        plain.sort();
        // Each of these is a field of metadata.toml (or an option of predict).
        assert_eq!(
            plain,
            [
                "check_description",
                "check_experiment_description",
                "check_experimenter_exists",
                "check_institution",
                "check_keywords",
                "check_subject_age",
                "check_subject_species_exists",
            ],
            "{session}"
        );
    }
    // DANDI names the files after the subject and the session id.
    for label in ["plain", "described"] {
        assert_eq!(
            checked["dandi_organize"][label]["files"],
            json!([
                "sub-S9/sub-S9_ses-S9-Walking-1.nwb",
                "sub-mouse-7/sub-mouse-7_ses-s01-d1.nwb"
            ])
        );
    }
}

#[test]
fn the_nwb_files_hold_the_metadata_given_and_stable_names() {
    let (_dir, out) = written(common::described());
    let file = hdf5::File::open(out.join("s01-d1.nwb")).unwrap();
    assert_eq!(text(&file, "identifier").unwrap(), "mouse-7_s01-d1");
    assert_eq!(text(&file, "general/session_id").unwrap(), "s01-d1");
    assert_eq!(
        text(&file, "general/subject/subject_id").unwrap(),
        "mouse-7"
    );
    assert_eq!(
        text(&file, "general/subject/species").unwrap(),
        "Mus musculus"
    );
    assert_eq!(text(&file, "general/subject/age").unwrap(), "P90D");
    assert_eq!(text(&file, "general/subject/sex").unwrap(), "F");
    let start = file
        .dataset("session_start_time")
        .unwrap()
        .read_scalar::<hdf5::types::VarLenAscii>()
        .unwrap();
    assert_eq!(start.as_str(), "2024-03-01T09:30:00+01:00");
    // The subject's own entry over the common one; no start given: the placeholder.
    let file = hdf5::File::open(out.join("S9/Walking-1.nwb")).unwrap();
    assert_eq!(text(&file, "identifier").unwrap(), "S9_S9-Walking-1");
    assert_eq!(text(&file, "general/session_id").unwrap(), "S9-Walking-1");
    assert_eq!(text(&file, "general/subject/age").unwrap(), "P12W");
    assert_eq!(text(&file, "general/subject/sex").unwrap(), "M");
    assert_eq!(
        text(&file, "general/notes").unwrap(),
        export::nwb::UNKNOWN_SESSION_START_NOTE
    );
    // The skeleton is the weights' spanning tree: the strong chain; every weight is listed.
    let edges = file
        .dataset("processing/behavior/Skeletons/skeleton/edges")
        .unwrap()
        .read_raw::<u8>()
        .unwrap();
    let chain: Vec<u8> = (0..9u8).flat_map(|a| [a, a + 1]).collect();
    assert_eq!(edges, chain);
    let description = text(&file, "processing/behavior/PoseEstimation/description").unwrap();
    assert!(
        description.contains(predictions::tree::TREE_RULE),
        "{description}"
    );
    assert_eq!(description.matches("kp0").count(), 2 * 45);
}

#[test]
fn movement_names_the_individual_after_the_stable_identifier() {
    let checked = fixture("movement_checked.json");
    assert_eq!(checked["versions"]["movement"], "0.15.0");
    for (session, frames) in SESSIONS {
        let loaded = &checked["sessions"][session];
        let nwb = &loaded["from_nwb_file"];
        let subject = if session == "s01-d1" { "mouse-7" } else { "S9" };
        assert_eq!(
            nwb["individuals"],
            json!([predictions::nwb::identifier(subject, session)])
        );
        assert_eq!(nwb["fps"], 30.0);
        for reader in ["from_nwb_file", "from_anipose_file", "from_dlc_file"] {
            assert_eq!(loaded[reader]["dims"]["time"], frames, "{reader}");
            assert_eq!(loaded[reader]["dims"]["space"], 3, "{reader}");
            assert_eq!(
                loaded[reader]["dims"]["keypoints"],
                common::KEYPOINTS,
                "{reader}"
            );
        }
    }
}

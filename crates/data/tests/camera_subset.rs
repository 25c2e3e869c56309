//! A dataset opened with some of its cameras (`OpenOptions::cameras`): the kept cameras'
//! calibrations and frames, the same pixels as with every camera, in rig order, from image
//! folders and from videos; clear errors for an unknown camera, one given twice, and fewer
//! than two.

mod common;

use common::synth;
use data::{Dataset, Layout, OpenOptions};
use std::path::Path;

fn open(root: &Path, layout: Layout, cameras: Option<&[&str]>) -> Result<Dataset, data::DataError> {
    Dataset::open_with(
        root,
        &OpenOptions {
            layout,
            cameras: cameras.map(|c| c.iter().map(|n| n.to_string()).collect()),
            ..OpenOptions::default()
        },
    )
}

#[test]
fn the_kept_cameras_have_the_same_calibration_and_frames_as_with_every_camera() {
    let dir = tempfile::tempdir().unwrap();
    let root = dir.path().join("synth");
    synth(&root, 6, true, true);
    for layout in [Layout::Synthetic, Layout::Anipose] {
        let all = open(&root, layout, None).unwrap();
        assert_eq!(all.rig.names(), ["cam_1", "cam_2", "cam_3"]);
        // Given out of order: kept in rig order.
        let some = open(&root, layout, Some(&["cam_3", "cam_1"])).unwrap();
        assert_eq!(some.rig.names(), ["cam_1", "cam_3"], "{layout:?}");
        assert_eq!(some.sessions.len(), all.sessions.len());
        for (kept, whole) in some.sessions.iter().zip(&all.sessions) {
            assert_eq!(kept.view_count(), 2);
            assert_eq!(kept.rig.names(), ["cam_1", "cam_3"]);
            for (view, original) in [(0, 0), (1, 2)] {
                assert_eq!(kept.rig.cameras()[view], whole.rig.cameras()[original]);
                for t in [0, 5] {
                    assert_eq!(
                        kept.load_frame(view, t).unwrap(),
                        whole.load_frame(original, t).unwrap(),
                        "{layout:?} {} view {view} frame {t}",
                        kept.name
                    );
                }
            }
            assert!(kept.load_frame(2, 0).is_err(), "no third view");
        }
    }
}

#[test]
fn unknown_repeated_or_too_few_cameras_are_refused_with_the_cameras_there_are() {
    let dir = tempfile::tempdir().unwrap();
    let root = dir.path().join("synth");
    synth(&root, 4, true, false);
    for (cameras, expected) in [
        (
            &["cam_1", "cam_9"][..],
            "no camera called cam_9 (the cameras: cam_1, cam_2, cam_3)",
        ),
        (
            &["cam_2", "cam_1", "cam_2"][..],
            "camera cam_2 is given twice (at 1 and 3)",
        ),
        (&["cam_2"][..], "at least 2 cameras are needed"),
    ] {
        let message = open(&root, Layout::Auto, Some(cameras))
            .unwrap_err()
            .to_string();
        assert!(message.contains(expected), "{message}");
    }
}

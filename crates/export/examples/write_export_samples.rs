//! Writes the fixed sample (tests/common) in every export format into a folder, with the
//! values each file should hold, for the one-off Python checks:
//!
//! ```sh
//! cargo run -p bkind3d-export --example write_export_samples -- /work/scratch/export/samples
//! python tools/check_exports.py /work/scratch/export/samples
//! python tools/check_exports_moseq.py /work/scratch/export/samples
//! ```
//!
//! Files: `sample.nwb` (fps with a frame missing, two cameras, edge weights, every field),
//! `sample_one_camera.nwb` (given timestamps, one camera linked as `device`),
//! `sample_regular.nwb` (consecutive frames: `starting_time` and `rate`; no session start),
//! `sample_many_keypoints.nwb` (300 keypoints:
//! uint16 edges), `sample_pose3d.csv` (anipose pose-3d, by
//! `pose::write_pose3d_csv`), `sample_dlc3d.csv` (DeepLabCut 3D), `expected.json`.

#[path = "../tests/common/mod.rs"]
mod common;

use serde_json::json;
use std::path::PathBuf;

fn main() {
    let folder = PathBuf::from(
        std::env::args()
            .nth(1)
            .expect("usage: write_export_samples FOLDER"),
    );
    std::fs::create_dir_all(&folder).unwrap();
    let sample = common::sample();
    let full = common::full_input(&sample);
    export::write_nwb(&folder.join("sample.nwb"), &full).unwrap();
    let rig = common::one_camera_rig(&sample);
    let one = common::one_camera_input(&sample, &rig);
    export::write_nwb(&folder.join("sample_one_camera.nwb"), &one).unwrap();
    let regular_poses = common::regular_poses(&sample);
    let regular = common::regular_input(&sample, &regular_poses);
    export::write_nwb(&folder.join("sample_regular.nwb"), &regular).unwrap();
    let (many, many_confidence, many_edges) = common::many_keypoints();
    let many_input = common::many_keypoints_input(&many, &many_confidence, &many_edges);
    export::write_nwb(&folder.join("sample_many_keypoints.nwb"), &many_input).unwrap();
    pose::write_pose3d_csv(&folder.join("sample_pose3d.csv"), &common::pose3d(&sample)).unwrap();
    export::write_dlc3d_csv(&folder.join("sample_dlc3d.csv"), &sample.poses, "bkind3d").unwrap();
    let poses = &sample.poses;
    let joints = poses.num_joints();
    let expected = json!({
        "nwb": {
            "sample.nwb": common::expected_nwb(&full),
            "sample_one_camera.nwb": common::expected_nwb(&one),
            "sample_regular.nwb": common::expected_nwb(&regular),
        },
        "keypoints": poses.joint_names,
        "frames": poses.frames,
        "positions": (0..poses.num_frames()).map(|t| (0..joints).map(|j| {
            let p = poses.positions[t * joints + j];
            json!([common::number(p[0]), common::number(p[1]), common::number(p[2])])
        }).collect::<Vec<_>>()).collect::<Vec<_>>(),
        "confidence": sample.confidence.chunks(joints).map(|row| row.iter().map(|&c| common::number(c)).collect::<Vec<_>>()).collect::<Vec<_>>(),
        "dlc_scorer": "bkind3d",
        "many_keypoints": {
            "keypoints": many.num_joints(),
            "edges": many_edges,
        },
    });
    std::fs::write(
        folder.join("expected.json"),
        serde_json::to_string_pretty(&expected).unwrap(),
    )
    .unwrap();
    println!("wrote the samples to {}", folder.display());
}

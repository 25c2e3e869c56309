//! The keypoints in the NWB file: `/processing/behavior` with the ndx-pose Skeleton and the
//! PoseEstimation of one PoseEstimationSeries per keypoint.

use super::check::{Plan, Sampling};
use super::describe::RIG_DEVICE;
use super::h5::{array, number_attr, text_attr, text_dataset, typed, unicode};
use super::input::{NwbInput, Timing, SOURCE_SOFTWARE};
use geometry::Rig;
use hdf5::plist::group_create::LinkCreationOrder;
use hdf5::Group;

/// `/processing/behavior`: the Skeletons and the PoseEstimation linking the skeleton and the
/// device.
pub(crate) fn write_behavior(root: &Group, input: &NwbInput, plan: &Plan) -> hdf5::Result<()> {
    let behavior = root.create_group("processing")?.create_group("behavior")?;
    typed(&behavior, "core", "ProcessingModule")?;
    text_attr(
        &behavior,
        "description",
        "Behavioural data: 3D keypoints discovered by bkind3d",
    )?;
    let skeletons = behavior.create_group("Skeletons")?;
    typed(&skeletons, "ndx-pose", "Skeletons")?;
    let skeleton = skeletons.create_group("skeleton")?;
    typed(&skeleton, "ndx-pose", "Skeleton")?;
    write_skeleton(&skeleton, input)?;
    skeleton.link_soft("/general/subject", "subject")?;

    // Links kept in creation order, so that readers (h5py, pynwb) list the series in the
    // keypoints' order rather than by name.
    let estimation = behavior
        .create_group_builder()
        .with_create_plist(|p| p.link_creation_order(LinkCreationOrder::Indexed))
        .create("PoseEstimation")?;
    typed(&estimation, "ndx-pose", "PoseEstimation")?;
    text_dataset(&estimation, "description", &plan.description)?;
    text_dataset(&estimation, "scorer", &input.scorer)?;
    let software = text_dataset(&estimation, "source_software", SOURCE_SOFTWARE)?;
    text_attr(&software, "version", &input.software_version)?;
    estimation.link_soft("/processing/behavior/Skeletons/skeleton", "skeleton")?;
    if let Some(device) = linked_device(input.rig) {
        estimation.link_soft(&device, "device")?;
    }
    write_series(&estimation, input, plan)
}

/// The skeleton's `nodes` (the keypoint names) and `edges` (index pairs, the narrowest
/// unsigned type that holds the indices: uint8 as the spec names it for up to 256 keypoints).
fn write_skeleton(skeleton: &Group, input: &NwbInput) -> hdf5::Result<()> {
    let names = &input.poses.joint_names;
    let nodes = names
        .iter()
        .map(|n| unicode(n))
        .collect::<hdf5::Result<Vec<_>>>()?;
    array(skeleton, "nodes", &[names.len()], &nodes)?;
    let flat: Vec<usize> = input.edges.iter().flatten().copied().collect();
    let shape = [input.edges.len(), 2];
    if names.len() <= 1 << 8 {
        let edges: Vec<u8> = flat.iter().map(|&i| i as u8).collect();
        array(skeleton, "edges", &shape, &edges)?;
    } else if names.len() <= 1 << 16 {
        let edges: Vec<u16> = flat.iter().map(|&i| i as u16).collect();
        array(skeleton, "edges", &shape, &edges)?;
    } else {
        let edges: Vec<u32> = flat.iter().map(|&i| i as u32).collect();
        array(skeleton, "edges", &shape, &edges)?;
    }
    Ok(())
}

/// One PoseEstimationSeries per keypoint, each with its own `starting_time` and `rate` when
/// the frames are regular (as pynwb writes them), else one timestamp per frame stored in the
/// first series and linked from the others (as pynwb shares timestamps).
fn write_series(estimation: &Group, input: &NwbInput, plan: &Plan) -> hdf5::Result<()> {
    let poses = input.poses;
    let (frames, joints) = (poses.num_frames(), poses.num_joints());
    let first = &poses.joint_names[0];
    let (first_frame, last_frame) = (poses.frames[0], poses.frames[frames - 1]);
    let timing = match (&plan.sampling, input.timing) {
        (Sampling::Regular { rate, .. }, _) => format!("sampled regularly at {rate} Hz"),
        (Sampling::Timestamps(_), Timing::Fps(fps)) => {
            format!("timestamps frame number / {fps} fps")
        }
        (Sampling::Timestamps(_), Timing::Timestamps(_)) => "timestamps as given".to_string(),
    };
    for (j, name) in poses.joint_names.iter().enumerate() {
        let series = estimation.create_group(name)?;
        typed(&series, "ndx-pose", "PoseEstimationSeries")?;
        text_attr(
            &series,
            "description",
            &format!(
                "3D position of keypoint {name} ({}), frames {first_frame} to {last_frame}; \
                 {timing}.",
                plan.unit
            ),
        )?;
        text_attr(&series, "comments", "no comments")?;
        let data: Vec<f64> = (0..frames)
            .flat_map(|t| poses.positions[t * joints + j])
            .collect();
        let data = array(&series, "data", &[frames, 3], &data)?;
        number_attr(&data, "conversion", 1.0)?;
        number_attr(&data, "offset", 0.0)?;
        number_attr(&data, "resolution", -1.0)?;
        text_attr(&data, "unit", &plan.unit)?;
        text_dataset(&series, "reference_frame", &input.reference_frame)?;
        let confidence: Vec<f64> = (0..frames)
            .map(|t| input.confidence[t * joints + j])
            .collect();
        let confidence = array(&series, "confidence", &[frames], &confidence)?;
        text_attr(&confidence, "definition", &input.confidence_definition)?;
        match &plan.sampling {
            Sampling::Regular { start, rate } => {
                let starting = series
                    .new_dataset::<f64>()
                    .shape(())
                    .create("starting_time")?;
                starting.write_scalar(start)?;
                number_attr(&starting, "rate", *rate)?;
                text_attr(&starting, "unit", "seconds")?;
            }
            Sampling::Timestamps(times) if j == 0 => {
                let timestamps = array(&series, "timestamps", &[frames], times)?;
                timestamps
                    .new_attr::<i32>()
                    .shape(())
                    .create("interval")?
                    .write_scalar(&1)?;
                text_attr(&timestamps, "unit", "seconds")?;
            }
            Sampling::Timestamps(_) => series.link_soft(
                &format!("/processing/behavior/PoseEstimation/{first}/timestamps"),
                "timestamps",
            )?,
        }
    }
    Ok(())
}

/// The path of the device a PoseEstimation of keypoints seen by `rig` links: the camera of
/// a one-camera rig, else the rig's own Device; `None` without cameras.
pub(crate) fn linked_device(rig: Option<&Rig>) -> Option<String> {
    match rig.map(Rig::cameras).unwrap_or_default() {
        [] => None,
        [camera] => Some(format!("/general/devices/{}", camera.name)),
        _ => Some(format!("/general/devices/{RIG_DEVICE}")),
    }
}

//! The NWB file around the keypoints: the root datasets, `/general` (session, people,
//! subject, cameras as CalibratedCamera devices) and the embedded specifications.

use super::check::Plan;
use super::describe::{camera_summary, rig_summary, RIG_DEVICE};
use super::h5::{array, ascii, text_attr, text_dataset, typed, unicode};
use super::input::NwbInput;
use super::pose::write_behavior;
use crate::specs::{NWB_VERSION, SPECS};
use geometry::{Camera, Rig};
use hdf5::types::{VarLenAscii, VarLenUnicode};
use hdf5::{File, Group, ObjectReference1};

/// Writes the whole layout into an open, empty file.
pub(crate) fn write_file(file: &File, input: &NwbInput, plan: &Plan) -> hdf5::Result<()> {
    let root: &Group = file;
    typed(root, "core", "NWBFile")?;
    text_attr(root, "nwb_version", NWB_VERSION)?;
    let created = ascii(&plan.created)?;
    root.new_dataset::<VarLenAscii>()
        .shape([1])
        .create("file_create_date")?
        .write_raw(&[created])?;
    text_dataset(root, "identifier", &plan.identifier)?;
    text_dataset(root, "session_description", &input.session_description)?;
    for name in ["session_start_time", "timestamps_reference_time"] {
        root.new_dataset::<VarLenAscii>()
            .shape(())
            .create(name)?
            .write_scalar(&ascii(&plan.start)?)?;
    }
    root.create_group("acquisition")?;
    root.create_group("analysis")?;
    let stimulus = root.create_group("stimulus")?;
    stimulus.create_group("presentation")?;
    stimulus.create_group("templates")?;
    write_general(&root.create_group("general")?, input, plan)?;
    write_behavior(root, input, plan)?;
    write_specifications(root)
}

/// `/general`: the session and the people, the subject, the cameras.
fn write_general(general: &Group, input: &NwbInput, plan: &Plan) -> hdf5::Result<()> {
    for (name, list) in [
        ("experimenter", &input.experimenter),
        ("keywords", &input.keywords),
    ] {
        if !list.is_empty() {
            let texts = list
                .iter()
                .map(|n| unicode(n))
                .collect::<hdf5::Result<Vec<VarLenUnicode>>>()?;
            array(general, name, &[texts.len()], &texts)?;
        }
    }
    for (name, value) in [
        ("experiment_description", &input.experiment_description),
        ("institution", &input.institution),
        ("lab", &input.lab),
        ("notes", &plan.notes.map(str::to_string)),
        ("session_id", &input.session_id),
    ] {
        if let Some(value) = value {
            text_dataset(general, name, value)?;
        }
    }
    let subject = general.create_group("subject")?;
    typed(&subject, "core", "Subject")?;
    if let Some(age) = &input.age {
        let age = text_dataset(&subject, "age", age)?;
        text_attr(&age, "reference", "birth")?;
    }
    for (name, value) in [
        ("description", &input.subject_description),
        ("sex", &input.sex),
        ("species", &input.species),
    ] {
        if let Some(value) = value {
            text_dataset(&subject, name, value)?;
        }
    }
    text_dataset(&subject, "subject_id", &input.subject_id)?;
    let cameras = input.rig.map(Rig::cameras).unwrap_or_default();
    if !cameras.is_empty() {
        let devices = general.create_group("devices")?;
        for camera in cameras {
            write_camera(&devices, camera, &plan.unit)?;
        }
        if cameras.len() > 1 {
            let rig = devices.create_group(RIG_DEVICE)?;
            typed(&rig, "core", "Device")?;
            let names: Vec<&str> = cameras.iter().map(|c| c.name.as_str()).collect();
            text_attr(&rig, "description", &rig_summary(&names))?;
        }
    }
    Ok(())
}

/// A camera as an ndx-pose CalibratedCamera, its calibration also in words.
fn write_camera(devices: &Group, camera: &Camera, unit: &str) -> hdf5::Result<()> {
    let group = devices.create_group(&camera.name)?;
    typed(&group, "ndx-pose", "CalibratedCamera")?;
    text_attr(&group, "description", &camera_summary(camera, unit))?;
    let rows = |m: &geometry::nalgebra::Matrix3<f64>| -> Vec<f64> {
        (0..3)
            .flat_map(|i| (0..3).map(move |j| m[(i, j)]))
            .collect()
    };
    array(&group, "intrinsic_matrix", &[3, 3], &rows(&camera.k))?;
    array(&group, "rotation_matrix", &[3, 3], &rows(&camera.r))?;
    array(&group, "translation_vector", &[3], camera.t.as_slice())?;
    let coefficients = camera.distortion.coefficients();
    array(
        &group,
        "distortion_coefficients",
        &[coefficients.len()],
        &coefficients,
    )?;
    Ok(())
}

/// `/specifications/<namespace>/<version>/<source>` and the root's `.specloc` pointing there.
fn write_specifications(root: &Group) -> hdf5::Result<()> {
    let specifications = root.create_group("specifications")?;
    let mut version_group: Option<(&str, &str, Group)> = None;
    for spec in SPECS {
        let group = match &version_group {
            Some((namespace, version, group))
                if *namespace == spec.namespace && *version == spec.version =>
            {
                group.clone()
            }
            _ => {
                let namespace = match specifications.group(spec.namespace) {
                    Ok(group) => group,
                    Err(_) => specifications.create_group(spec.namespace)?,
                };
                let group = namespace.create_group(spec.version)?;
                version_group = Some((spec.namespace, spec.version, group.clone()));
                group
            }
        };
        text_dataset(&group, spec.name, spec.text)?;
    }
    let location = root.reference::<ObjectReference1>("specifications")?;
    root.new_attr::<ObjectReference1>()
        .shape(())
        .create(".specloc")?
        .write_scalar(&location)?;
    Ok(())
}

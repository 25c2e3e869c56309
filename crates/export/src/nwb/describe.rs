//! The texts an NWB file says about its contents: the unit's NWB name, the PoseEstimation's
//! description (cameras, skeleton rule, learned weights) and each camera's calibration in
//! words.

use super::input::NwbInput;
use geometry::{Camera, Distortion};

/// The name of the Device standing for the whole rig, which the PoseEstimation links as its
/// `device` when the keypoints are fused from several cameras (ndx-pose 0.4.0 links one).
pub const RIG_DEVICE: &str = "camera_rig";

/// The NWB name of a length unit: `mm` (or `millimetre(s)`, `millimeter`) is
/// `millimeters`, likewise `cm`, `m` and `um` / `µm`; anything else is kept as given.
/// nwbinspector accepts only NWB's names for a SpatialSeries.
///
/// ```
/// assert_eq!(export::nwb::nwb_unit("mm"), "millimeters");
/// assert_eq!(export::nwb::nwb_unit("metres"), "meters");
/// assert_eq!(export::nwb::nwb_unit("pixels"), "pixels");
/// ```
pub fn nwb_unit(unit: &str) -> String {
    match unit.trim().to_lowercase().as_str() {
        "mm" | "millimetre" | "millimetres" | "millimeter" | "millimeters" => "millimeters",
        "cm" | "centimetre" | "centimetres" | "centimeter" | "centimeters" => "centimeters",
        "m" | "metre" | "metres" | "meter" | "meters" => "meters",
        "um" | "µm" | "μm" | "micrometre" | "micrometres" | "micrometer" | "micrometers" => {
            "micrometers"
        }
        _ => return unit.to_string(),
    }
    .to_string()
}

/// The PoseEstimation `description` written for `input`: the caller's description, then a
/// line naming the cameras, then the rule that chose the skeleton's edges, then one listing
/// the learned edge weights (when given).
pub fn description_of(input: &NwbInput) -> String {
    let mut text = input.description.clone();
    if let Some(rig) = input.rig.filter(|r| !r.is_empty()) {
        text.push_str(&format!(
            "\nCameras: {} (CalibratedCamera devices in /general/devices{}).",
            rig.names().join(", "),
            if rig.len() == 1 {
                ", linked as `device`".to_string()
            } else {
                format!(
                    "; the keypoints are fused from all of them: `device` links the Device \
                     {RIG_DEVICE}, which stands for the rig, as an ndx-pose PoseEstimation \
                     links one device"
                )
            }
        ));
    }
    if let Some(rule) = &input.edge_rule {
        text.push_str(&format!("\nSkeleton edges: {rule}"));
    }
    if let Some(weights) = input.edge_weights {
        let names = &input.poses.joint_names;
        let list: Vec<String> = weights
            .iter()
            .map(|([a, b], w)| format!("{}-{}: {w}", names[*a], names[*b]))
            .collect();
        text.push_str(&format!(
            "\nLearned skeleton edge weights: {}.",
            if list.is_empty() {
                "none".to_string()
            } else {
                list.join(", ")
            }
        ));
    }
    text
}

/// The description of the rig's Device: the cameras it stands for.
pub fn rig_summary(names: &[&str]) -> String {
    format!(
        "The {} calibrated cameras whose views bkind3d fused into these 3D keypoints: {} \
         (CalibratedCamera devices beside this one).",
        names.len(),
        names.join(", ")
    )
}

/// The calibration of `camera` in one paragraph (numbers with round-trip precision).
pub fn camera_summary(camera: &Camera, unit: &str) -> String {
    let list = |values: &[f64]| -> String {
        let items: Vec<String> = values.iter().map(|v| v.to_string()).collect();
        format!("[{}]", items.join(", "))
    };
    let (model, names) = match camera.distortion {
        Distortion::Pinhole(_) => ("OpenCV pinhole", "k1, k2, p1, p2, k3"),
        Distortion::Fisheye(_) => ("OpenCV fisheye (cv::fisheye)", "k1, k2, k3, k4"),
    };
    let k = &camera.k;
    let rodrigues = geometry::rotation::matrix_to_rodrigues(&camera.r);
    let centre = camera.centre();
    format!(
        "Camera {} of the calibrated rig: image {} x {} px; {model} model, distortion \
         [{names}] = {}; intrinsics fx = {}, fy = {}, cx = {}, cy = {}, skew = {}; world -> \
         camera x_c = R X + t with R the Rodrigues rotation {} (radians) and t = {} {unit}; \
         camera centre in the world {} {unit}; pixel centres at integer coordinates.",
        camera.name,
        camera.size[0],
        camera.size[1],
        list(&camera.distortion.coefficients()),
        k[(0, 0)],
        k[(1, 1)],
        k[(0, 2)],
        k[(1, 2)],
        k[(0, 1)],
        list(rodrigues.as_slice()),
        list(camera.t.as_slice()),
        list(&[centre.x, centre.y, centre.z]),
    )
}

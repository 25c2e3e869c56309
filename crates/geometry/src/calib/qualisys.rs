//! Qualisys `*.qca.txt` calibrations (XML), as QTM exports them and as Pose2Sim's demos ship
//! them. Read as Pose2Sim's converter reads them (its `calib_qca_fun`), which is what those
//! files were checked with: per `<camera>` whose `model` is a video camera (`none` or a name
//! holding `video`), the image is `fov_video` (`right - left + 1` by `bottom - top + 1`);
//! `intrinsic` holds sub-pixel values (1/64 px): focal lengths and the principal point are
//! divided by 64, the principal point moved by the video window's `left` / `top`, and the
//! radial and tangential coefficients `radialDistortion1`, `2` and `tangentalDistortion1`, `2`
//! are divided by 64 as well (OpenCV's `[k1, k2, p1, p2]`); `transform` is the camera's
//! position `x, y, z` (millimetres) and its orientation `r11 .. r33`, whose rows take world
//! vectors into a camera frame turned half a turn about its x axis from OpenCV's, so that
//! world -> camera is `R = Rx(pi) M`, `t = -R c`. `bkind3d calib check` on the Pose2Sim demo
//! measures whether the views agree under this reading. The XML is parsed with `roxmltree`.

use crate::calib::CalibError;
use crate::units::LengthUnit;
use crate::{Camera, Distortion, Rig};
use nalgebra::{Matrix3, Vector3};
use std::path::Path;

/// Qualisys calibrations are in millimetres.
pub const UNIT: LengthUnit = LengthUnit::Millimetre;
/// Qualisys stores intrinsics in sub-pixels: this many to a pixel.
const SUBPIXELS: f64 = 64.0;

/// True when `text` looks like a Qualisys calibration (an XML `<calibration>` root).
pub fn looks_like_qualisys(text: &str) -> bool {
    let start = text.trim_start();
    (start.starts_with("<?xml") || start.starts_with("<calibration")) && text.contains("<cameras")
}

/// The rig of the Qualisys calibration `text` (read from `path`, which names errors).
pub fn from_xml(text: &str, path: &Path) -> Result<Rig, CalibError> {
    let document = roxmltree::Document::parse(text).map_err(|e| CalibError::Syntax {
        path: path.to_path_buf(),
        problem: format!("not Qualisys XML: {e}"),
        source: None,
    })?;
    let cameras: Vec<Camera> = document
        .descendants()
        .filter(|n| {
            n.has_tag_name("camera") && n.parent().is_some_and(|p| p.has_tag_name("cameras"))
        })
        .filter(|n| is_video_camera(n))
        .map(|node| camera(&node, path))
        .collect::<Result<_, _>>()?;
    if cameras.is_empty() {
        return Err(CalibError::NoCameras {
            path: path.to_path_buf(),
            hint: "no <camera> of model \"none\" or a video model under <cameras>".into(),
        });
    }
    Rig::new(cameras).map_err(|e| CalibError::DuplicateCamera {
        path: path.to_path_buf(),
        name: e.0,
    })
}

fn is_video_camera(node: &roxmltree::Node) -> bool {
    let model = node.attribute("model").unwrap_or("").to_ascii_lowercase();
    model.contains("none") || model.contains("video")
}

fn camera(node: &roxmltree::Node, path: &Path) -> Result<Camera, CalibError> {
    let name = node.attribute("serial").unwrap_or("").to_string();
    let section = if name.is_empty() {
        "camera".to_string()
    } else {
        name.clone()
    };
    let child = |tag: &str| {
        node.children()
            .find(|c| c.has_tag_name(tag))
            .ok_or_else(|| field_error(path, &section, tag, "missing"))
    };
    let number = |element: &roxmltree::Node, attribute: &str| -> Result<f64, CalibError> {
        let field = format!("{}.{attribute}", element.tag_name().name());
        let text = element
            .attribute(attribute)
            .ok_or_else(|| field_error(path, &section, &field, "missing"))?;
        text.trim()
            .parse::<f64>()
            .ok()
            .filter(|v| v.is_finite())
            .ok_or_else(|| {
                field_error(
                    path,
                    &section,
                    &field,
                    &format!("{text:?} is not a finite number"),
                )
            })
    };
    let window = child("fov_video")?;
    let [left, top, right, bottom] = ["left", "top", "right", "bottom"].map(|a| number(&window, a));
    let (left, top) = (left?, top?);
    let (width, height) = (right? - left + 1.0, bottom? - top + 1.0);
    if !(width >= 1.0 && height >= 1.0 && width <= u32::MAX as f64 && height <= u32::MAX as f64) {
        return Err(field_error(
            path,
            &section,
            "fov_video",
            &format!("a window of {width} x {height} pixels"),
        ));
    }
    let intrinsic = child("intrinsic")?;
    let sub = |a: &str| number(&intrinsic, a).map(|v| v / SUBPIXELS);
    let k = Matrix3::new(
        sub("focalLengthU")?,
        0.0,
        sub("centerPointU")? - left,
        0.0,
        sub("focalLengthV")?,
        sub("centerPointV")? - top,
        0.0,
        0.0,
        1.0,
    );
    let distortion = Distortion::Pinhole([
        sub("radialDistortion1")?,
        sub("radialDistortion2")?,
        sub("tangentalDistortion1")?,
        sub("tangentalDistortion2")?,
        0.0,
    ]);
    let transform = child("transform")?;
    let mut m = Matrix3::zeros();
    for row in 0..3 {
        for column in 0..3 {
            m[(row, column)] = number(&transform, &format!("r{}{}", row + 1, column + 1))?;
        }
    }
    let centre = Vector3::new(
        number(&transform, "x")?,
        number(&transform, "y")?,
        number(&transform, "z")?,
    );
    let half_turn_x = Matrix3::new(1.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, -1.0);
    let r = half_turn_x * m;
    let camera = Camera {
        name,
        size: [width as u32, height as u32],
        k,
        distortion,
        r,
        t: -(r * centre),
    };
    camera.validate().map_err(|e| CalibError::Field {
        path: path.to_path_buf(),
        section: section.clone(),
        field: "camera".into(),
        problem: e.to_string(),
    })?;
    Ok(camera)
}

fn field_error(path: &Path, section: &str, field: &str, problem: &str) -> CalibError {
    CalibError::Field {
        path: path.to_path_buf(),
        section: section.to_string(),
        field: field.to_string(),
        problem: problem.to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// One camera of Pose2Sim's `Demo_SinglePerson/calibration/Calib.qca.txt` (BSD-3-Clause,
    /// Pose2Sim 0.10.49), and a marker camera that is left out.
    const QCA: &str = r#"<?xml version='1.0' encoding='ASCII'?>
<calibration created="sometimes ago" type="regular">
  <cameras>
    <camera active="1" model="none" serial="cam01" viewrotation="0">
      <fov_video bottom="1919" left="0" right="1087" top="0"/>
      <transform r11="0.5536380477336265" r12="0.8046719867383512" r13="0.2144479094331626" r21="-0.4345300743838753" r22="0.05946489349975602" r23="0.8986921279821063" r31="0.7104002579937896" r32="-0.5907342212870501" r33="0.3825762057979294" x="1460.2323709212087" y="-1909.1590482454608" z="1896.5058524092062"/>
      <intrinsic centerPointU="34110.316406" centerPointV="60680.792969" focalLengthU="107599.671875" focalLengthV="107588.828125" radialDistortion1="-0.046183" radialDistortion2="0.139983" radialDistortion3="0.000000" skew="0.000000" tangentalDistortion1="0.000608" tangentalDistortion2="0.00069"/>
    </camera>
    <camera active="1" model="Oqus 700+" serial="marker1">
      <fov_video bottom="1023" left="0" right="1279" top="0"/>
      <transform r11="1" r12="0" r13="0" r21="0" r22="1" r23="0" r31="0" r32="0" r33="1" x="0" y="0" z="0"/>
      <intrinsic centerPointU="0" centerPointV="0" focalLengthU="64000" focalLengthV="64000" radialDistortion1="0" radialDistortion2="0" tangentalDistortion1="0" tangentalDistortion2="0"/>
    </camera>
  </cameras>
</calibration>
"#;

    #[test]
    fn a_video_camera_is_read_as_pose2sim_reads_it() {
        assert!(looks_like_qualisys(QCA));
        let rig = from_xml(QCA, Path::new("Calib.qca.txt")).unwrap();
        assert_eq!(rig.names(), ["cam01"]);
        let camera = &rig.cameras()[0];
        assert_eq!(camera.size, [1088, 1920]);
        assert!((camera.k[(0, 0)] - 107599.671875 / 64.0).abs() < 1e-9);
        assert!((camera.k[(1, 2)] - 60680.792969 / 64.0).abs() < 1e-9);
        let Distortion::Pinhole(d) = camera.distortion else {
            panic!("{:?}", camera.distortion)
        };
        assert!((d[0] + 0.046183 / 64.0).abs() < 1e-12 && (d[3] - 0.00069 / 64.0).abs() < 1e-12);
        // The camera sits at the transform's position, and the first row of its rotation is
        // the first row of r (the x axis is kept by the half turn), the others negated.
        let centre = camera.centre();
        assert!(
            (centre
                - nalgebra::Point3::new(
                    1460.2323709212087,
                    -1909.1590482454608,
                    1896.5058524092062
                ))
            .norm()
                < 1e-6
        );
        assert!((camera.r[(0, 0)] - 0.5536380477336265).abs() < 1e-12);
        assert!((camera.r[(1, 1)] + 0.05946489349975602).abs() < 1e-12);
        assert!((camera.r[(2, 2)] + 0.3825762057979294).abs() < 1e-12);
    }

    #[test]
    fn bad_files_name_the_camera_and_the_field() {
        let broken = QCA.replace("focalLengthU=\"107599.671875\"", "focalLengthU=\"wide\"");
        let error = from_xml(&broken, Path::new("Calib.qca.txt"))
            .unwrap_err()
            .to_string();
        assert!(
            error.contains("[cam01] intrinsic.focalLengthU") && error.contains("wide"),
            "{error}"
        );
        let error = from_xml("<calibration><cameras/>", Path::new("c.qca.txt"))
            .unwrap_err()
            .to_string();
        assert!(error.contains("not Qualisys XML"), "{error}");
        let none = QCA.replace("model=\"none\"", "model=\"Miqus M3\"");
        let error = from_xml(&none, Path::new("c.qca.txt"))
            .unwrap_err()
            .to_string();
        assert!(error.contains("no camera found"), "{error}");
    }
}

//! What `bkind3d calib info` and `calib project` show: a calibration summarized camera by
//! camera (as text or, through serde, JSON), and 3D points from a CSV projected into every
//! camera.

use crate::calib::{CalibError, Calibration};
use crate::nalgebra::Point3;
use crate::pixel::inside_image;
use crate::units::centre_spread;
use crate::{Camera, Distortion};
use serde::Serialize;
use std::fmt;
use std::path::Path;

/// One camera's intrinsics, distortion and centre.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct CameraSummary {
    /// Camera name.
    pub name: String,
    /// Image size `[width, height]`.
    pub size: [u32; 2],
    /// Focal lengths and principal point, pixels.
    pub fx: f64,
    /// See `fx`.
    pub fy: f64,
    /// See `fx`.
    pub cx: f64,
    /// See `fx`.
    pub cy: f64,
    /// Skew entry `K[0][1]`.
    pub skew: f64,
    /// `pinhole` or `fisheye`.
    pub model: &'static str,
    /// Distortion coefficients of the model.
    pub distortion: Vec<f64>,
    /// Camera centre, world units.
    pub centre: [f64; 3],
}

impl CameraSummary {
    /// The summary of `camera`.
    pub fn of(camera: &Camera) -> CameraSummary {
        let centre = camera.centre();
        CameraSummary {
            name: camera.name.clone(),
            size: camera.size,
            fx: camera.k[(0, 0)],
            fy: camera.k[(1, 1)],
            cx: camera.k[(0, 2)],
            cy: camera.k[(1, 2)],
            skew: camera.k[(0, 1)],
            model: match camera.distortion {
                Distortion::Pinhole(_) => "pinhole",
                Distortion::Fisheye(_) => "fisheye",
            },
            distortion: camera.distortion.coefficients().to_vec(),
            centre: [centre.x, centre.y, centre.z],
        }
    }
}

impl fmt::Display for CameraSummary {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let coefficients: Vec<String> = self.distortion.iter().map(|v| format!("{v:.6}")).collect();
        let [x, y, z] = self.centre;
        write!(
            f,
            "{}  {}x{}  fx {:.3}  fy {:.3}  cx {:.3}  cy {:.3}  {} [{}]  centre ({x:.4}, {y:.4}, {z:.4})",
            self.name,
            self.size[0],
            self.size[1],
            self.fx,
            self.fy,
            self.cx,
            self.cy,
            self.model,
            coefficients.join(", ")
        )
    }
}

/// A whole calibration, summarized.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct CalibrationSummary {
    /// The file read.
    pub file: String,
    /// Its format's name.
    pub format: &'static str,
    /// The unit of length the format states, if it states one.
    pub unit: Option<&'static str>,
    /// Largest distance between two camera centres, world units.
    pub centre_spread: f64,
    /// Every camera, rig order.
    pub cameras: Vec<CameraSummary>,
}

impl CalibrationSummary {
    /// The summary of `calibration`, read from `file`.
    pub fn of(calibration: &Calibration, file: &Path) -> CalibrationSummary {
        CalibrationSummary {
            file: file.display().to_string(),
            format: calibration.format.name(),
            unit: calibration.unit.map(|u| u.symbol()),
            centre_spread: centre_spread(&calibration.rig),
            cameras: calibration
                .rig
                .cameras()
                .iter()
                .map(CameraSummary::of)
                .collect(),
        }
    }
}

impl fmt::Display for CalibrationSummary {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "{}: {} calibration, {} cameras, world unit {}; camera centres span {:.4} units",
            self.file,
            self.format,
            self.cameras.len(),
            self.unit.unwrap_or("not stated by the format"),
            self.centre_spread
        )?;
        self.cameras.iter().try_for_each(|c| writeln!(f, "{c}"))
    }
}

/// Where one point lands in one camera.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PixelOf {
    /// The camera.
    pub camera: String,
    /// Distorted pixel, `None` behind the camera.
    pub u: Option<f64>,
    /// See `u`.
    pub v: Option<f64>,
    /// True when the pixel falls on the image ([`inside_image`]).
    pub in_image: bool,
}

/// One point projected into every camera.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PointProjection {
    /// Row of the point in its file (0-based).
    pub index: usize,
    /// The point, world units.
    pub x: f64,
    /// See `x`.
    pub y: f64,
    /// See `x`.
    pub z: f64,
    /// One entry per camera, rig order.
    pub pixels: Vec<PixelOf>,
}

/// Projects `points` into every camera of `calibration`.
pub fn project_points(calibration: &Calibration, points: &[Point3<f64>]) -> Vec<PointProjection> {
    points
        .iter()
        .enumerate()
        .map(|(index, p)| PointProjection {
            index,
            x: p.x,
            y: p.y,
            z: p.z,
            pixels: calibration
                .rig
                .cameras()
                .iter()
                .map(|camera| {
                    let pixel = camera.project(p);
                    PixelOf {
                        camera: camera.name.clone(),
                        u: pixel.map(|q| q.x),
                        v: pixel.map(|q| q.y),
                        in_image: pixel.is_some_and(|q| inside_image(q.x, q.y, camera.size)),
                    }
                })
                .collect(),
        })
        .collect()
}

/// The projections as CSV: `point,camera,u,v,in_image` (`null` behind a camera).
pub fn projections_csv(projections: &[PointProjection]) -> String {
    let mut out = String::from("point,camera,u,v,in_image\n");
    for p in projections {
        for pixel in &p.pixels {
            match (pixel.u, pixel.v) {
                (Some(u), Some(v)) => out.push_str(&format!(
                    "{},{},{u:.6},{v:.6},{}\n",
                    p.index, pixel.camera, pixel.in_image
                )),
                _ => out.push_str(&format!("{},{},null,null,false\n", p.index, pixel.camera)),
            }
        }
    }
    out
}

/// Reads the `x`, `y`, `z` columns (found by header name, any case) of a CSV file of points.
pub fn read_points_csv(path: &Path) -> Result<Vec<Point3<f64>>, CalibError> {
    let text = std::fs::read_to_string(path).map_err(|source| CalibError::Read {
        path: path.to_path_buf(),
        source,
    })?;
    let problem = |problem: String| CalibError::Syntax {
        path: path.to_path_buf(),
        problem,
        source: None,
    };
    let mut lines = text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty());
    let (_, header) = lines
        .next()
        .ok_or_else(|| problem("empty file (expected a header with columns x,y,z)".into()))?;
    let names: Vec<String> = header
        .split(',')
        .map(|h| h.trim().to_ascii_lowercase())
        .collect();
    let column = |name: &str| {
        names
            .iter()
            .position(|n| n == name)
            .ok_or_else(|| problem(format!("the header {header:?} has no column {name:?}")))
    };
    let columns = [column("x")?, column("y")?, column("z")?];
    lines
        .map(|(index, line)| {
            let fields: Vec<&str> = line.split(',').map(str::trim).collect();
            let mut xyz = [0.0; 3];
            for (value, &c) in xyz.iter_mut().zip(&columns) {
                let field = fields.get(c).copied().unwrap_or("");
                *value = field
                    .parse::<f64>()
                    .ok()
                    .filter(|v| v.is_finite())
                    .ok_or_else(|| {
                        problem(format!(
                            "line {}: {field:?} is not a finite number (column {})",
                            index + 1,
                            names[c]
                        ))
                    })?;
            }
            Ok(Point3::from(xyz))
        })
        .collect()
}

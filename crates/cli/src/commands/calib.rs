//! `bkind3d calib info|project|convert`: user tools for checking a rig's calibration
//! (any format `geometry::calib::load` reads) and converting it to anipose calibration.toml.

use anyhow::{bail, Context, Result};
use geometry::calib::{self, anipose, Calibration, LoadOptions};
use geometry::nalgebra::Point3;
use geometry::units::centre_spread;
use geometry::{Camera, Distortion};
use serde_json::{json, Value};
use std::path::{Path, PathBuf};

/// Calibration subcommands.
#[derive(clap::Subcommand)]
pub enum Command {
    /// Print every camera: name, image size, fx, fy, cx, cy, distortion, centre (world units).
    Info {
        #[command(flatten)]
        source: Source,
        /// Print JSON instead of a table.
        #[arg(long)]
        json: bool,
    },
    /// Project 3D points into every camera (distorted pixels; null when behind the camera).
    Project {
        #[command(flatten)]
        source: Source,
        /// CSV file with a header naming columns x, y, z (world units of the calibration).
        #[arg(long)]
        points: PathBuf,
        /// Print JSON instead of CSV.
        #[arg(long)]
        json: bool,
    },
    /// Write any readable calibration as an anipose calibration.toml.
    Convert {
        #[command(flatten)]
        source: Source,
        /// The anipose calibration.toml to write.
        output: PathBuf,
    },
}

/// The calibration file to read.
#[derive(clap::Args)]
pub struct Source {
    /// Calibration file: anipose / Pose2Sim .toml, DANNCE *dannce.mat, Rat7M mocap-*.mat.
    file: PathBuf,
    /// Image size WIDTHxHEIGHT for formats that do not store it (DANNCE, Rat7M).
    #[arg(long, value_parser = parse_size)]
    size: Option<[u32; 2]>,
}

impl Source {
    fn load(&self) -> Result<Calibration> {
        let options = LoadOptions {
            image_size: self.size,
        };
        Ok(calib::load_with(&self.file, &options)?)
    }
}

fn parse_size(text: &str) -> Result<[u32; 2], String> {
    let parse = |s: &str| s.trim().parse::<u32>().ok().filter(|&v| v > 0);
    match text.split_once(['x', 'X']) {
        Some((w, h)) => match (parse(w), parse(h)) {
            (Some(w), Some(h)) => Ok([w, h]),
            _ => Err(format!(
                "{text:?} is not WIDTHxHEIGHT with positive integers"
            )),
        },
        None => Err(format!("{text:?} is not WIDTHxHEIGHT (e.g. 1328x1048)")),
    }
}

/// Runs a calibration subcommand.
pub fn run(command: Command) -> Result<()> {
    match command {
        Command::Info { source, json } => info(&source, json),
        Command::Project {
            source,
            points,
            json,
        } => project(&source, &points, json),
        Command::Convert { source, output } => convert(&source, &output),
    }
}

fn unit_text(calibration: &Calibration) -> String {
    calibration
        .unit
        .map_or("not stated by the format".into(), |u| {
            u.plural().to_string()
        })
}

fn model_name(distortion: &Distortion) -> &'static str {
    match distortion {
        Distortion::Pinhole(_) => "pinhole",
        Distortion::Fisheye(_) => "fisheye",
    }
}

fn camera_json(camera: &Camera) -> Value {
    let centre = camera.centre();
    json!({
        "name": camera.name,
        "size": camera.size,
        "fx": camera.k[(0, 0)],
        "fy": camera.k[(1, 1)],
        "cx": camera.k[(0, 2)],
        "cy": camera.k[(1, 2)],
        "skew": camera.k[(0, 1)],
        "model": model_name(&camera.distortion),
        "distortion": camera.distortion.coefficients(),
        "centre": [centre.x, centre.y, centre.z],
    })
}

fn info(source: &Source, as_json: bool) -> Result<()> {
    let calibration = source.load()?;
    let rig = &calibration.rig;
    if as_json {
        let report = json!({
            "file": source.file.display().to_string(),
            "format": calibration.format.name(),
            "unit": calibration.unit.map(|u| u.symbol()),
            "centre_spread": centre_spread(rig),
            "cameras": rig.cameras().iter().map(camera_json).collect::<Vec<_>>(),
        });
        println!("{}", serde_json::to_string_pretty(&report)?);
        return Ok(());
    }
    println!(
        "{}: {} calibration, {} cameras, world unit {}; camera centres span {:.4} units",
        source.file.display(),
        calibration.format,
        rig.len(),
        unit_text(&calibration),
        centre_spread(rig)
    );
    for camera in rig.cameras() {
        let c = camera.centre();
        let coefficients: Vec<String> = camera
            .distortion
            .coefficients()
            .iter()
            .map(|v| format!("{v:.6}"))
            .collect();
        println!(
            "{}  {}x{}  fx {:.3}  fy {:.3}  cx {:.3}  cy {:.3}  {} [{}]  centre ({:.4}, {:.4}, {:.4})",
            camera.name,
            camera.size[0],
            camera.size[1],
            camera.k[(0, 0)],
            camera.k[(1, 1)],
            camera.k[(0, 2)],
            camera.k[(1, 2)],
            model_name(&camera.distortion),
            coefficients.join(", "),
            c.x,
            c.y,
            c.z
        );
    }
    Ok(())
}

/// Reads the x, y, z columns (found by header name) of a CSV file of points.
fn read_points(path: &Path) -> Result<Vec<Point3<f64>>> {
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("{}: cannot read", path.display()))?;
    let mut lines = text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty());
    let Some((_, header)) = lines.next() else {
        bail!(
            "{}: empty file (expected a header with columns x,y,z)",
            path.display()
        );
    };
    let names: Vec<String> = header
        .split(',')
        .map(|h| h.trim().to_ascii_lowercase())
        .collect();
    let column = |name: &str| {
        names.iter().position(|n| n == name).with_context(|| {
            format!(
                "{}: the header {header:?} has no column {name:?}",
                path.display()
            )
        })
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
                    .with_context(|| {
                        format!(
                            "{}: line {}: {:?} is not a finite number (column {})",
                            path.display(),
                            index + 1,
                            field,
                            names[c]
                        )
                    })?;
            }
            Ok(Point3::from(xyz))
        })
        .collect()
}

fn project(source: &Source, points_path: &Path, as_json: bool) -> Result<()> {
    let calibration = source.load()?;
    let points = read_points(points_path)?;
    let cameras = calibration.rig.cameras();
    let inside = |camera: &Camera, u: f64, v: f64| {
        (-0.5..camera.size[0] as f64 - 0.5).contains(&u)
            && (-0.5..camera.size[1] as f64 - 0.5).contains(&v)
    };
    if as_json {
        let rows: Vec<Value> = points
            .iter()
            .enumerate()
            .map(|(i, p)| {
                let pixels: Vec<Value> = cameras
                    .iter()
                    .map(|camera| match camera.project(p) {
                        Some(q) => json!({"camera": camera.name, "u": q.x, "v": q.y, "in_image": inside(camera, q.x, q.y)}),
                        None => json!({"camera": camera.name, "u": null, "v": null, "in_image": false}),
                    })
                    .collect();
                json!({"index": i, "x": p.x, "y": p.y, "z": p.z, "pixels": pixels})
            })
            .collect();
        let report = json!({
            "cameras": calibration.rig.names(),
            "points": rows,
        });
        println!("{}", serde_json::to_string_pretty(&report)?);
        return Ok(());
    }
    println!("point,camera,u,v,in_image");
    for (i, p) in points.iter().enumerate() {
        for camera in cameras {
            match camera.project(p) {
                Some(q) => println!(
                    "{i},{},{:.6},{:.6},{}",
                    camera.name,
                    q.x,
                    q.y,
                    inside(camera, q.x, q.y)
                ),
                None => println!("{i},{},null,null,false", camera.name),
            }
        }
    }
    Ok(())
}

fn convert(source: &Source, output: &Path) -> Result<()> {
    let calibration = source.load()?;
    anipose::write(&calibration.rig, output)?;
    eprintln!(
        "wrote {} cameras ({} calibration, world unit {}) to {}",
        calibration.rig.len(),
        calibration.format,
        unit_text(&calibration),
        output.display()
    );
    if let Some(unit) = calibration.unit {
        eprintln!(
            "note: {} is in {}; anipose calibration.toml does not record units, the values are unchanged",
            source.file.display(),
            unit.plural()
        );
    }
    Ok(())
}

//! `bkind3d calib check --data DIR`: does each camera's calibration agree with the others?
//! Without labels: in frames spread over every session, the label-free localiser's subject
//! centre in each view against the projection of the centre triangulated from the other
//! views (`locate::residuals`). Prints per camera the residuals' median and 90th percentile
//! and their constant offset, names the cameras that are off, and with `--picture` draws the
//! residuals over the views. Exit status 0 unless `--strict` and a camera is off.

use crate::args::DataArgs;
use crate::progress;
use anyhow::{bail, Result};
use data::{Dataset, OpenOptions};
use locate::residuals::{check_rig, observe_session, Observations, OffLimits, RigCheck};
use locate::LocateOptions;
use std::path::{Path, PathBuf};

/// A camera is off when its offset is at least this many times the others' median offset
/// (and at least `--min-offset` pixels).
pub const FACTOR: f64 = 2.0;
/// The default of `--min-offset`, pixels.
pub const MIN_OFFSET_PX: f64 = 2.0;
/// The default of `--frames`: frames measured per session.
pub const FRAMES: u64 = 300;

/// Arguments of `bkind3d calib check`.
#[derive(clap::Args)]
pub struct Args {
    #[command(flatten)]
    observe: Observe,
    /// Smallest constant offset, pixels, that makes a camera off (beside standing out
    /// from the others: twice their median offset).
    #[arg(long, value_name = "PX", default_value_t = MIN_OFFSET_PX, value_parser = parse_pixels, allow_hyphen_values = true)]
    min_offset: f64,
    /// Exit with an error when a camera is off.
    #[arg(long)]
    strict: bool,
    /// Also draw the residuals over the first frame of every view (PNG).
    #[arg(long, value_name = "FILE.png")]
    picture: Option<PathBuf>,
    /// Print JSON instead of a table.
    #[arg(long)]
    json: bool,
}

/// A number of pixels from 0 to 10000.
pub fn parse_pixels(text: &str) -> Result<f64, String> {
    match text.parse::<f64>() {
        Ok(px) if px.is_finite() && (0.0..=10_000.0).contains(&px) => Ok(px),
        _ => Err(format!(
            "'{text}' is not a number of pixels from 0 to 10000"
        )),
    }
}

/// How `calib check` and `calib refine` read the localiser's view of a dataset.
#[derive(clap::Args)]
pub struct Observe {
    /// The dataset folder (its calibration and videos; nothing else is read).
    #[arg(long)]
    pub data: PathBuf,
    /// Frames measured per session, spread evenly over it (10 to 100000).
    #[arg(long, default_value_t = FRAMES, value_parser = clap::value_parser!(u64).range(10..=100_000))]
    pub frames: u64,
    #[command(flatten)]
    pub data_args: DataArgs,
}

impl Observe {
    /// The dataset and, per session, the localiser's detections in the frames measured. Every
    /// session must have the first one's cameras.
    pub fn observe(&self, locate: &LocateOptions) -> Result<(Dataset, Vec<Observations>)> {
        let options = self.data_args.apply(&OpenOptions::default());
        let dataset = Dataset::open_with(&self.data, &options)?;
        let names = dataset.rig.names();
        if names.len() < 3 {
            bail!(
                "{}: {} camera(s) ({}): a camera is checked against the point the others \
                 triangulate, which needs 3 or more cameras",
                self.data.display(),
                names.len(),
                names.join(", ")
            );
        }
        let mut sessions = Vec::with_capacity(dataset.sessions.len());
        for session in &dataset.sessions {
            if session.rig.names() != names {
                bail!(
                    "{}: session {} has cameras {} where the first has {}: check each rig \
                     alone (a dataset of one of them)",
                    self.data.display(),
                    session.name,
                    session.rig.names().join(", "),
                    names.join(", ")
                );
            }
            let backgrounds = locate::estimate_backgrounds(session, locate)?;
            let frames =
                locate::background::sample_frames(session.frame_count, self.frames as usize);
            let mut bar = progress::callback("measuring the subject in every view", "frames");
            sessions.push(observe_session(
                session,
                &backgrounds,
                &frames,
                locate,
                &mut bar,
            )?);
        }
        let seen = sessions
            .iter()
            .flat_map(|s| &s.frames)
            .filter(|views| {
                views
                    .iter()
                    .flatten()
                    .filter(|d| d.confidence > 0.0)
                    .count()
                    >= 3
            })
            .count();
        if seen == 0 {
            bail!(
                "{}: in none of the {} frames measured did 3 or more cameras see a moving \
                 subject (the localiser's foreground against each view's background): is \
                 anything moving in these recordings?",
                self.data.display(),
                sessions.iter().map(|s| s.frames.len()).sum::<usize>()
            );
        }
        Ok((dataset, sessions))
    }
}

/// When a camera is off, with `min_offset` pixels at least.
pub fn limits(min_offset: f64) -> OffLimits {
    OffLimits {
        min_px: min_offset,
        factor: FACTOR,
    }
}

/// The check of the cameras of the dataset `observe` names, as a table (what `data info
/// --cameras` prints).
pub fn check_table(observe: &Observe) -> Result<String> {
    let locate = LocateOptions::default();
    let (_, sessions) = observe.observe(&locate)?;
    let check = check_rig(&sessions, &locate, limits(MIN_OFFSET_PX));
    Ok(table(&observe.data, MIN_OFFSET_PX, &sessions, &check))
}

/// Runs `bkind3d calib check`.
pub fn run(args: Args) -> Result<()> {
    let locate = LocateOptions::default();
    let (dataset, sessions) = args.observe.observe(&locate)?;
    let check = check_rig(&sessions, &locate, limits(args.min_offset));
    if args.json {
        println!(
            "{}",
            serde_json::to_string_pretty(&json(&check, args.min_offset))?
        );
    } else {
        print!(
            "{}",
            table(&args.observe.data, args.min_offset, &sessions, &check)
        );
    }
    if let Some(path) = &args.picture {
        let picture = locate::residual_picture::residual_picture(&dataset.sessions[0], &check)?;
        draw::save_png(&picture, path)?;
        eprintln!(
            "wrote {}: residuals {}x their length (green: agrees, red: off), each camera's \
             offset {}x as a thick line from its view's centre",
            path.display(),
            locate::residual_picture::MAGNIFICATION,
            locate::residual_picture::OFFSET_MAGNIFICATION
        );
    }
    if args.strict && !check.off.is_empty() {
        bail!("{} camera(s) off (--strict)", check.off.len());
    }
    Ok(())
}

/// The check as a table for people, with the rule for off (`min_offset` pixels).
pub fn table(data: &Path, min_offset: f64, sessions: &[Observations], check: &RigCheck) -> String {
    let measured: usize = sessions.iter().map(|s| s.frames.len()).sum();
    let mut out = format!(
        "calibration check of {} ({} sessions, {measured} frame sets): each view's subject \
         centre against the other views' triangulation, pixels\n",
        data.display(),
        sessions.len()
    );
    out.push_str("camera      frames  median     p90   offset x   offset y      +-   verdict\n");
    for (i, c) in check.cameras.iter().enumerate() {
        let verdict = if check.off.contains(&i) {
            format!("OFF by {:.1} px", c.offset_length_px)
        } else if c.frames == 0 {
            "not seen with two others".to_string()
        } else if c.is_significant(min_offset) {
            "offset beyond the scatter, as others' (localiser or calibration?)".to_string()
        } else if c.is_inconclusive(min_offset) {
            "cannot tell (the centres scatter too much)".to_string()
        } else {
            "agrees".to_string()
        };
        out.push_str(&format!(
            "{:<10} {:>7} {:>7.2} {:>7.2} {:>+10.2} {:>+10.2} {:>7.2}   {verdict}\n",
            c.camera,
            c.frames,
            c.median_px,
            c.p90_px,
            c.offset_px[0],
            c.offset_px[1],
            c.uncertainty_px
        ));
    }
    let unsure: Vec<&str> = check
        .cameras
        .iter()
        .filter(|c| c.frames > 0 && c.is_inconclusive(min_offset) && !c.is_significant(min_offset))
        .map(|c| c.camera.as_str())
        .collect();
    let alike: Vec<&str> = check
        .cameras
        .iter()
        .enumerate()
        .filter(|(i, c)| !check.off.contains(i) && c.is_significant(min_offset))
        .map(|(_, c)| c.camera.as_str())
        .collect();
    if !alike.is_empty() {
        out.push_str(&format!(
            "offsets beyond the scatter in {}, alike enough that none stands out: either \
             several cameras are off, or the localiser's centre is not the subject's in some \
             views (other people or moving things in them: see --picture)\n",
            alike.join(", ")
        ));
    }
    if !unsure.is_empty() {
        out.push_str(&format!(
            "cannot tell for {}: the localiser's centres scatter so much that an offset of \
             {min_offset} px is within {} uncertainties (+-) of none; more --frames, or a \
             recording with one subject and a still background, give a sharper check\n",
            unsure.join(", "),
            locate::residuals::SURE
        ));
    }
    if check.off.is_empty() && unsure.len() + alike.len() == check.cameras.len() {
        out.push_str("no camera is found off, but the check cannot clear them\n");
    } else if check.off.is_empty() {
        out.push_str(&format!(
            "no camera is off (off: a constant offset of at least {} px and {FACTOR} times the \
             others' median)\n",
            min_offset
        ));
    } else {
        let named: Vec<String> = check
            .off
            .iter()
            .map(|&i| {
                let c = &check.cameras[i];
                format!(
                    "{} by ({:+.1}, {:+.1}) px",
                    c.camera, c.offset_px[0], c.offset_px[1]
                )
            })
            .collect();
        out.push_str(&format!(
            "off: {}: its calibration disagrees with the other cameras' (a principal point, \
             rotation or position that moved since calibrating?)\n",
            named.join("; ")
        ));
    }
    out
}

fn json(check: &RigCheck, check_min_offset: f64) -> serde_json::Value {
    let cameras: Vec<serde_json::Value> = check
        .cameras
        .iter()
        .enumerate()
        .map(|(i, c)| {
            serde_json::json!({
                "camera": c.camera,
                "frames": c.frames,
                "median_px": finite(c.median_px),
                "p90_px": finite(c.p90_px),
                "offset_px": c.offset_px.map(finite),
                "uncertainty_px": finite(c.uncertainty_px),
                "inconclusive": c.is_inconclusive(check_min_offset) && !c.is_significant(check_min_offset),
                "significant": c.is_significant(check_min_offset),
                "off": check.off.contains(&i),
            })
        })
        .collect();
    serde_json::json!({ "cameras": cameras })
}

/// `NaN` as JSON null.
fn finite(value: f64) -> Option<f64> {
    value.is_finite().then_some(value)
}

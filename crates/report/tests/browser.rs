//! The report page in a real browser: headless Chromium (Debian's `chromium` package) renders
//! a written `index.html` holding every section (metrics, loss curves, overlays of a synthetic
//! recording, 3D views, edge weights, per-joint errors, the label-free quality figures, the
//! overlay video). Checked: no
//! broken image and a playable video (read from the page's own DOM by a harness page that
//! loads it in an iframe, since the page itself has no script), no console message, and a
//! screenshot that shows pictures (not one flat colour; coloured pixels where the figures
//! are). A copy of the page with a missing and a corrupt PNG and a script error proves the
//! checks catch each. Skipped, saying so, where Chromium is not installed. Set
//! `BKIND3D_CHROMIUM` to use another browser binary, `BKIND3D_BROWSER_SCREENSHOT=FILE.png` to
//! keep the screenshot.

use eval::EvaluationOptions;
use image::RgbImage;
use pose::PoseSequence;
use report::page::overlay::ViewOverlay;
use report::page::plots::{Curve, Pose3dView};
use report::page::{frame_strip, write_report, FrameSet, ReportInput};
use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};
use synth::SynthConfig;

/// Where Chromium may be: `$BKIND3D_CHROMIUM`, else Debian's and the usual names.
fn chromium() -> Option<PathBuf> {
    if let Some(path) = std::env::var_os("BKIND3D_CHROMIUM").filter(|p| !p.is_empty()) {
        return Some(PathBuf::from(path));
    }
    let names = [
        "chromium",
        "chromium-browser",
        "google-chrome",
        "google-chrome-stable",
    ];
    let dirs: Vec<PathBuf> = std::env::var_os("PATH")
        .map(|p| std::env::split_paths(&p).collect())
        .unwrap_or_default();
    names
        .iter()
        .flat_map(|name| {
            std::iter::once(Path::new("/usr/bin").join(name))
                .chain(dirs.iter().map(move |d| d.join(name)))
        })
        .find(|p| p.is_file())
}

/// What a Chromium run printed.
struct Run {
    stdout: String,
    stderr: String,
}

/// Runs headless Chromium on `url` with `extra` flags (a fresh profile in `profile`), killed
/// after 90 s.
fn headless(browser: &Path, profile: &Path, extra: &[String], url: &str) -> Run {
    let mut child = Command::new(browser)
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-quic",
            "--no-first-run",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--hide-scrollbars",
            "--enable-logging=stderr",
            "--v=0",
        ])
        .arg(format!("--user-data-dir={}", profile.display()))
        .args(extra)
        .arg(url)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap_or_else(|e| panic!("{browser:?} does not start: {e}"));
    let pipe = |mut stream: Box<dyn Read + Send>| {
        std::thread::spawn(move || {
            let mut text = String::new();
            let _ = stream.read_to_string(&mut text);
            text
        })
    };
    let stdout = pipe(Box::new(child.stdout.take().unwrap()));
    let stderr = pipe(Box::new(child.stderr.take().unwrap()));
    let deadline = Instant::now() + Duration::from_secs(90);
    loop {
        if child.try_wait().unwrap().is_some() {
            break;
        }
        if Instant::now() > deadline {
            let _ = child.kill();
            let _ = child.wait();
            panic!("{browser:?} did not finish within 90 s on {url}");
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    Run {
        stdout: stdout.join().unwrap(),
        stderr: stderr.join().unwrap(),
    }
}

/// A page loading `page` in an iframe (same file origin: `--allow-file-access-from-files`)
/// that lists, once it has loaded, each image (`ok` or `broken`, with its size) and each
/// video (`ok-video` once it has data, or `broken-video` with the error code) in a
/// `<pre id="result">`.
fn harness(page: &Path) -> String {
    format!(
        r#"<!DOCTYPE html><html><body>
<iframe id="page" src="file://{}" style="width:1200px;height:2000px"></iframe>
<script>
document.getElementById("page").addEventListener("load", async () => {{
  const doc = document.getElementById("page").contentDocument;
  const lines = [];
  if (!doc) {{ lines.push("no-access"); }} else {{
    for (const i of doc.images) {{
      const ok = i.complete && i.naturalWidth > 0;
      lines.push((ok ? "ok " : "broken ") + i.getAttribute("src") + " " + i.naturalWidth + "x" + i.naturalHeight);
    }}
    for (const v of doc.querySelectorAll("video")) {{
      await new Promise(done => {{
        if (v.readyState >= 2 || v.error) return done();
        v.addEventListener("loadeddata", done);
        v.addEventListener("error", done);
        v.preload = "auto";
        v.load();
      }});
      lines.push((v.error ? "broken-video " + v.error.code : "ok-video " + v.videoWidth + "x" + v.videoHeight) + " " + v.getAttribute("src"));
    }}
  }}
  const result = document.createElement("pre");
  result.id = "result";
  result.textContent = lines.join("\n");
  document.body.appendChild(result);
}});
</script></body></html>"#,
        page.display()
    )
}

/// What the harness found in `page`, one line per image and video, and the console messages
/// Chromium logged.
fn inspect(browser: &Path, work: &Path, page: &Path) -> (Vec<String>, Vec<String>) {
    let harness_path = work.join("check.html");
    std::fs::write(&harness_path, harness(page)).unwrap();
    let run = headless(
        browser,
        &work.join("profile-check"),
        &[
            "--allow-file-access-from-files".into(),
            "--virtual-time-budget=15000".into(),
            "--dump-dom".into(),
        ],
        &format!("file://{}", harness_path.display()),
    );
    let start = run.stdout.find("<pre id=\"result\">").unwrap_or_else(|| {
        panic!(
            "the harness wrote no result; DOM:\n{}\nstderr:\n{}",
            run.stdout, run.stderr
        )
    });
    let body = &run.stdout[start + "<pre id=\"result\">".len()..];
    let body = &body[..body.find("</pre>").unwrap()];
    let found = body.lines().map(str::to_string).collect();
    // Chromium logs page console messages as `...:CONSOLE:<line>] "message", source: ...`.
    let console = run
        .stderr
        .lines()
        .filter(|l| l.contains(":CONSOLE"))
        .map(str::to_string)
        .collect();
    (found, console)
}

/// A report page with every section, from a tiny synthetic recording whose true joints stand
/// in for keypoints.
fn demo_like_report(out: &Path) -> PathBuf {
    let root = out.parent().unwrap().join("data");
    let config = SynthConfig {
        realism: synth::Realism::clean(),
        sessions: 2,
        test_sessions: Some(1),
        frames: Some(24),
        cameras: 3,
        size: [96, 96],
        arena: Some(500.0),
        ..SynthConfig::default()
    };
    synth::generate(&config, &root, false, &|_, _| {}).unwrap();
    let dataset = data::Dataset::open(&root).unwrap();
    let keypoints = [0usize, 2, 4, 7, 9, 12];
    let poses: Vec<(String, PoseSequence)> = dataset
        .sessions
        .iter()
        .map(|s| {
            let truth = s.ground_truth().unwrap().unwrap();
            let positions = (0..truth.num_frames())
                .flat_map(|t| keypoints.map(|j| truth.pose(t)[j]))
                .collect();
            let names = PoseSequence::keypoint_names(keypoints.len());
            let sequence = PoseSequence::new(names, truth.frames.clone(), positions).unwrap();
            (s.name.clone(), sequence)
        })
        .collect();
    let evaluation =
        report::score_dataset(&dataset, &poses, &EvaluationOptions::default()).unwrap();
    let edges: Vec<([usize; 2], f64)> = vec![
        ([0, 1], 1.0),
        ([1, 2], 0.8),
        ([2, 3], 0.5),
        ([3, 4], 0.3),
        ([4, 5], 0.9),
    ];
    let mut weights = vec![vec![0.0; keypoints.len()]; keypoints.len()];
    for &([a, b], w) in &edges {
        weights[a][b] = w;
        weights[b][a] = w;
    }
    let (index, session) = (1, &dataset.sessions[1]);
    let project = |t: usize, view: usize, points: &[[f64; 3]]| -> Vec<Option<[f64; 2]>> {
        let camera = &session.rig.cameras()[view];
        let _ = t;
        points
            .iter()
            .map(|p| {
                let px = camera.project(&geometry::nalgebra::Point3::from(*p))?;
                Some([px.x, px.y])
            })
            .collect()
    };
    let frame_set = |t: usize| {
        let truth = session.ground_truth().unwrap().unwrap();
        let kp = poses[index].1.pose(t).to_vec();
        FrameSet {
            caption: format!("session {}, frame {t}", session.name),
            views: (0..session.view_count())
                .map(|view| ViewOverlay {
                    camera: session.rig.cameras()[view].name.clone(),
                    frame: session.load_frame(view, t).unwrap(),
                    keypoints: project(t, view, &kp),
                    truth: project(t, view, truth.pose(t)),
                })
                .collect(),
        }
    };
    let shown = [4, 12, 20];
    let mut video = None;
    if data::video::ffmpeg_available() {
        let path = out.parent().unwrap().join("overlay.mp4");
        let first = frame_strip(&frame_set(0), &edges);
        let mut writer = data::video::VideoWriter::spawn(
            &path,
            [first.width(), first.height()],
            dataset.scene.fps,
            data::video::OddSize::PadWhite,
        )
        .unwrap();
        for t in 0..session.frame_count {
            writer.push(&frame_strip(&frame_set(t), &edges)).unwrap();
        }
        video = Some(writer.finish().unwrap());
    }
    let input = ReportInput {
        title: "bkind3d report: a synthetic run".into(),
        facts: vec![("dataset".into(), root.display().to_string())],
        notes: vec!["the keypoints are true joints (a browser check, not a run)".into()],
        curves: ["total", "reconstruction", "separation"]
            .iter()
            .enumerate()
            .map(|(i, name)| Curve {
                name: name.to_string(),
                points: (0..200)
                    .map(|s| {
                        (
                            s as f64,
                            (3.0 + i as f64) * (-(s as f64) / 60.0).exp() + 0.1,
                        )
                    })
                    .collect(),
            })
            .collect(),
        edge_weights: Some(weights),
        edges: edges.clone(),
        frames: shown.iter().map(|&t| frame_set(t)).collect(),
        poses: shown
            .iter()
            .map(|&t| {
                (
                    format!("session {}, frame {t}", session.name),
                    Pose3dView {
                        keypoints: poses[index].1.pose(t).to_vec(),
                        edges: edges.clone(),
                        truth: session.ground_truth().unwrap().unwrap().pose(t).to_vec(),
                    },
                )
            })
            .collect(),
        evaluation: Some(evaluation),
        quality: Some(truth_quality(session, &poses[index].1)),
        video,
    };
    write_report(out, &input).unwrap().index
}

/// The label-free quality figures of `poses` in `session`, 20 frames sampled.
fn truth_quality(session: &data::Session, poses: &PoseSequence) -> quality::Quality {
    let options = quality::QualityOptions {
        frames: 20,
        ..quality::QualityOptions::default()
    };
    let figures =
        quality::assess_session(session, poses, Path::new("truth"), &options, &mut |_, _| {})
            .unwrap();
    quality::Quality::new(&[figures], &options).unwrap()
}

/// Share of the pixels that are coloured (channels more than 20 apart: not the white page,
/// not grey text), and the number of distinct colours.
fn colour_content(image: &RgbImage) -> (f64, usize) {
    let coloured = image
        .pixels()
        .filter(|p| {
            let (lo, hi) = (p.0.iter().min().unwrap(), p.0.iter().max().unwrap());
            hi - lo > 20
        })
        .count();
    let distinct: std::collections::HashSet<[u8; 3]> = image.pixels().map(|p| p.0).collect();
    (
        coloured as f64 / (image.width() as f64 * image.height() as f64),
        distinct.len(),
    )
}

#[test]
fn the_report_renders_in_chromium_with_every_picture_and_no_console_message() {
    let Some(browser) = chromium() else {
        eprintln!(
            "skipped: no Chromium (looked for $BKIND3D_CHROMIUM, /usr/bin/chromium and \
             chromium, chromium-browser, google-chrome on PATH); install Debian's package \
             with `apt-get install -y chromium` to run this test"
        );
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let work = dir.path();
    let index = demo_like_report(&work.join("report"));
    let html = std::fs::read_to_string(&index).unwrap();
    let images_in_page = html.matches("<img ").count();
    let videos_in_page = html.matches("<video ").count();
    assert!(images_in_page >= 9, "a page with every section:\n{html}");

    let (found, console) = inspect(&browser, work, &index);
    assert!(
        console.is_empty(),
        "console messages:\n{}",
        console.join("\n")
    );
    assert_eq!(
        found.iter().filter(|l| l.starts_with("ok ")).count(),
        images_in_page,
        "every image loads: {found:#?}"
    );
    assert_eq!(
        found.iter().filter(|l| l.starts_with("ok-video ")).count(),
        videos_in_page,
        "the video plays: {found:#?}"
    );
    assert!(!found.iter().any(|l| l.starts_with("broken")), "{found:#?}");

    // The screenshot: pictures visible, not a blank page.
    let shot = work.join("screenshot.png");
    headless(
        &browser,
        &work.join("profile-shot"),
        &[
            "--window-size=1280,2400".into(),
            format!("--screenshot={}", shot.display()),
        ],
        &format!("file://{}", index.display()),
    );
    if let Some(keep) = std::env::var_os("BKIND3D_BROWSER_SCREENSHOT") {
        std::fs::copy(&shot, &keep).unwrap();
    }
    let picture = image::open(&shot)
        .unwrap_or_else(|e| panic!("no screenshot {shot:?}: {e}"))
        .into_rgb8();
    assert_eq!([picture.width(), picture.height()], [1280, 2400]);
    let first = *picture.get_pixel(0, 0);
    assert!(
        picture.pixels().any(|p| *p != first),
        "the screenshot is one flat colour"
    );
    let (share, distinct) = colour_content(&picture);
    eprintln!(
        "screenshot: {:.1} % coloured pixels, {distinct} distinct colours",
        100.0 * share
    );
    assert!(
        share > 0.03 && distinct > 1000,
        "{:.1} % coloured pixels and {distinct} colours: the pictures do not show",
        100.0 * share
    );

    // The checks catch what they are for: a missing and a corrupt PNG, a script error.
    let broken = work.join("broken");
    std::fs::create_dir_all(&broken).unwrap();
    for entry in std::fs::read_dir(index.parent().unwrap()).unwrap() {
        let path = entry.unwrap().path();
        std::fs::copy(&path, broken.join(path.file_name().unwrap())).unwrap();
    }
    std::fs::remove_file(broken.join("loss-curves.png")).unwrap();
    std::fs::write(broken.join("edge-weights.png"), b"not a PNG").unwrap();
    let page = html.replace("</body>", "<script>undefinedFunction();</script></body>");
    std::fs::write(broken.join("index.html"), page).unwrap();
    let (found, console) = inspect(&browser, work, &broken.join("index.html"));
    let broken_images: Vec<&String> = found.iter().filter(|l| l.starts_with("broken ")).collect();
    assert_eq!(broken_images.len(), 2, "{found:#?}");
    assert!(broken_images.iter().any(|l| l.contains("loss-curves.png")));
    assert!(broken_images.iter().any(|l| l.contains("edge-weights.png")));
    assert!(
        console.iter().any(|l| l.contains("undefinedFunction")),
        "the script error is logged: {console:#?}"
    );
}

//! The fault suite: bad inputs (files, folders, options) run through the real `bkind3d`
//! binary, one table row each. For every row the command must exit with a non-zero status
//! of its own (not a panic's 101, nor an abort or a crash: 134, 139, killed by a signal),
//! print no "panicked", say what is wrong and where (every expected substring, the file's
//! name among them where a file is at fault), finish within a time limit, and leave every
//! output that existed before untouched (the case's folder, the shared dataset and run are
//! hashed before and after) with no temporary file left behind.
//!
//! One small synthetic dataset (2 sessions x 24 frames, 2 cameras, 32x32) and one `smoke`
//! run trained 2 steps on it are made once and shared; cases that need to damage them work
//! on copies in their own folder. Training uses `--device cpu` and a frame store in the
//! shared folder (`BKIND3D_FRAME_STORE`). `BKIND3D_FAULTS_VERBOSE=1` prints each case's
//! error line.

mod common;

use common::s;
use std::collections::BTreeMap;
use std::hash::{DefaultHasher, Hash, Hasher};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::{Duration, Instant};

/// A command running longer than this is a hang.
const LIMIT: Duration = Duration::from_secs(120);

/// A calibration of two 640x480 cameras that reads (the calibration cases edit it).
const CALIBRATION: &str = r#"[cam_0]
name = "cam_1"
size = [640, 480]
matrix = [[500.0, 0.0, 319.5], [0.0, 500.0, 239.5], [0.0, 0.0, 1.0]]
distortions = [-0.1, 0.01, 0.0, 0.0, 0.0]
rotation = [0.1, 0.2, 0.3]
translation = [10.0, 20.0, 1000.0]

[cam_1]
name = "cam_2"
size = [640, 480]
matrix = [[510.0, 0.0, 320.5], [0.0, 510.0, 240.5], [0.0, 0.0, 1.0]]
distortions = [0.0, 0.0, 0.0, 0.0, 0.0]
rotation = [0.0, 1.0, 0.0]
translation = [0.0, 0.0, 1200.0]

[metadata]
"#;

/// What every case shares: a dataset, a trained run (and a video dataset when ffmpeg is
/// there), made once.
struct Shared {
    /// `bkind3d synth` output, PNG frames.
    dataset: PathBuf,
    /// A `smoke` run trained on it, with predictions.
    run: PathBuf,
    /// The same benchmark as videos (`None` without ffmpeg).
    videos: Option<PathBuf>,
    /// The frame store of every training.
    frames: PathBuf,
}

/// The folder of one case, and the shared inputs.
struct Ctx<'a> {
    dir: PathBuf,
    shared: &'a Shared,
}

impl Ctx<'_> {
    /// `path` inside the case's folder, as a string argument.
    fn at(&self, name: &str) -> String {
        self.dir.join(name).display().to_string()
    }

    /// Writes `bytes` to `name` in the case's folder; its path.
    fn write(&self, name: &str, bytes: impl AsRef<[u8]>) -> String {
        let path = self.dir.join(name);
        std::fs::create_dir_all(path.parent().unwrap()).unwrap();
        std::fs::write(&path, bytes).unwrap();
        path.display().to_string()
    }

    /// A copy of the shared dataset in the case's folder (`ds`).
    fn dataset(&self) -> PathBuf {
        let copy = self.dir.join("ds");
        copy_dir(&self.shared.dataset, &copy);
        copy
    }

    /// A copy of the shared video dataset (`None` without ffmpeg).
    fn videos(&self) -> Option<PathBuf> {
        let videos = self.shared.videos.as_ref()?;
        let copy = self.dir.join("videos");
        copy_dir(videos, &copy);
        Some(copy)
    }

    /// A copy of the shared run in the case's folder (`run`).
    fn run(&self) -> PathBuf {
        let copy = self.dir.join("run");
        copy_dir(&self.shared.run, &copy);
        copy
    }

    /// Runs the binary on the case's inputs before the case (it must succeed).
    fn ok(&self, arguments: &[&str]) {
        common::ok(arguments, &self.shared.frames, Some(&self.dir));
    }

    /// A copy of the run whose `config.toml` names the dataset copy `ds` (made too).
    fn run_on_copy(&self) -> (PathBuf, PathBuf) {
        let ds = self.dataset();
        let run = self.run();
        let from = format!("data = {:?}", s(&self.shared.dataset));
        edit_file(&run.join("config.toml"), |t| {
            edit(&t, &from, &format!("data = {:?}", s(&ds)))
        });
        (ds, run)
    }

    fn geometry_fixture(&self, name: &str) -> String {
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../geometry/tests/fixtures")
            .join(name)
            .display()
            .to_string()
    }
}

/// Makes a case's input and returns the command's arguments (None: skipped here).
type MakeArgs = Box<dyn Fn(&Ctx) -> Option<Vec<String>> + Sync>;

/// One bad input: how to make it (returning the arguments), and what the message must say.
struct Case {
    name: &'static str,
    expect: &'static [&'static str],
    make: MakeArgs,
}

fn case(
    name: &'static str,
    expect: &'static [&'static str],
    make: impl Fn(&Ctx) -> Vec<String> + Sync + 'static,
) -> Case {
    Case {
        name,
        expect,
        make: Box::new(move |c| Some(make(c))),
    }
}

/// A case that only applies when `make` can build it (e.g. needs ffmpeg).
fn case_if(
    name: &'static str,
    expect: &'static [&'static str],
    make: impl Fn(&Ctx) -> Option<Vec<String>> + Sync + 'static,
) -> Case {
    Case {
        name,
        expect,
        make: Box::new(make),
    }
}

fn args(list: &[&str]) -> Vec<String> {
    list.iter().map(|s| s.to_string()).collect()
}

/// `train --resume run --steps steps` on the CPU.
fn resume_args(run: &Path, steps: &str) -> Vec<String> {
    args(&[
        "train",
        "--resume",
        &s(run),
        "--steps",
        steps,
        "--device",
        "cpu",
    ])
}

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for entry in std::fs::read_dir(from).unwrap() {
        let entry = entry.unwrap();
        let target = to.join(entry.file_name());
        if entry.file_type().unwrap().is_dir() {
            copy_dir(&entry.path(), &target);
        } else {
            std::fs::copy(entry.path(), &target).unwrap();
        }
    }
}

/// Every file under `dir` (relative path -> hash of its bytes, or of a link's target).
fn hash_tree(dir: &Path) -> BTreeMap<PathBuf, u64> {
    fn walk(root: &Path, dir: &Path, out: &mut BTreeMap<PathBuf, u64>) {
        let Ok(entries) = std::fs::read_dir(dir) else {
            return;
        };
        for entry in entries.flatten() {
            let path = entry.path();
            let kind = entry.file_type().unwrap();
            let mut hasher = DefaultHasher::new();
            if kind.is_dir() {
                walk(root, &path, out);
                continue;
            } else if kind.is_symlink() {
                std::fs::read_link(&path).unwrap().hash(&mut hasher);
            } else if !kind.is_file() {
                // A FIFO or a device: its kind is what must survive (reading one would block).
                format!("{kind:?}").hash(&mut hasher);
            } else {
                std::fs::read(&path).unwrap_or_default().hash(&mut hasher);
            }
            out.insert(
                path.strip_prefix(root).unwrap().to_path_buf(),
                hasher.finish(),
            );
        }
    }
    let mut out = BTreeMap::new();
    walk(dir, dir, &mut out);
    out
}

/// What changed between two hashes of a tree.
fn changes(before: &BTreeMap<PathBuf, u64>, after: &BTreeMap<PathBuf, u64>) -> Vec<String> {
    let mut changed = Vec::new();
    for (path, hash) in before {
        match after.get(path) {
            None => changed.push(format!("removed {}", path.display())),
            Some(h) if h != hash => changed.push(format!("changed {}", path.display())),
            _ => {}
        }
    }
    for path in after.keys().filter(|p| !before.contains_key(*p)) {
        changed.push(format!("created {}", path.display()));
    }
    changed
}

/// Runs the binary in `dir` with the suite's environment; (status code or signal, output,
/// seconds), or a hang.
fn run(dir: &Path, shared: &Shared, arguments: &[String]) -> Result<(Option<i32>, String), String> {
    let stdout = dir.join(".stdout");
    let stderr = dir.join(".stderr");
    let started = Instant::now();
    let mut child = common::command(arguments, &shared.frames, Some(dir))
        .env("RUST_BACKTRACE", "0")
        .stdout(std::fs::File::create(&stdout).unwrap())
        .stderr(std::fs::File::create(&stderr).unwrap())
        .spawn()
        .expect("the binary starts");
    let status = loop {
        if let Some(status) = child.try_wait().unwrap() {
            break status;
        }
        if started.elapsed() > LIMIT {
            let _ = child.kill();
            let _ = child.wait();
            return Err(format!("hang: still running after {LIMIT:?}"));
        }
        std::thread::sleep(Duration::from_millis(10));
    };
    let text = format!(
        "{}{}",
        std::fs::read_to_string(&stdout).unwrap_or_default(),
        std::fs::read_to_string(&stderr).unwrap_or_default()
    );
    std::fs::remove_file(stdout).unwrap();
    std::fs::remove_file(stderr).unwrap();
    Ok((status.code(), text))
}

/// The shared dataset and run.
fn make_shared(root: &Path) -> Shared {
    let frames = root.join("frame-store");
    let dataset = root.join("dataset");
    let run_dir = root.join("run");
    let ok = |arguments: &[&str]| common::ok(arguments, &frames, None);
    let synth = |out: &Path, extra: &[&str]| {
        let out = out.display().to_string();
        let mut arguments = vec![
            "synth",
            "--sessions",
            "2",
            "--frames",
            "24",
            "--cameras",
            "2",
            "--size",
            "32x32",
            "--clean",
            "--out",
            &out,
        ];
        if !extra.contains(&"--output") {
            arguments.extend(["--output", "png"]);
        }
        arguments.extend(extra);
        ok(&arguments);
    };
    synth(&dataset, &[]);
    common::ok(
        &common::train_args(&dataset, &run_dir, 2, &[]),
        &frames,
        None,
    );
    ok(&["predict", "--run", &s(&run_dir), "--device", "cpu"]);
    let ffmpeg = Command::new("ffmpeg")
        .arg("-version")
        .output()
        .is_ok_and(|o| o.status.success());
    let videos = ffmpeg.then(|| {
        let videos = root.join("videos");
        synth(&videos, &["--output", "mp4"]);
        videos
    });
    Shared {
        dataset,
        run: run_dir,
        videos,
        frames,
    }
}

/// `text` with `from` replaced by `to` once (which must be there).
fn edit(text: &str, from: &str, to: &str) -> String {
    assert!(text.contains(from), "{from:?} not in the text");
    text.replacen(from, to, 1)
}

/// Edits file `path` in place with `change`.
fn edit_file(path: &Path, change: impl FnOnce(String) -> String) {
    let text = std::fs::read_to_string(path).unwrap();
    std::fs::write(path, change(text)).unwrap();
}

/// A ground-truth CSV without the column `column` (and its cells).
fn drop_column(text: &str, column: &str) -> String {
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let index = header.iter().position(|c| *c == column).unwrap();
    let mut out = Vec::new();
    for line in std::iter::once(header.join(",")).chain(lines.map(str::to_string)) {
        let mut cells: Vec<&str> = line.split(',').collect();
        cells.remove(index);
        out.push(cells.join(","));
    }
    out.join("\n") + "\n"
}

/// The calibration with every translation multiplied by `factor`.
fn scale_translations(text: &str, factor: f64) -> String {
    text.lines()
        .map(|line| match line.strip_prefix("translation = [") {
            Some(rest) => {
                let values: Vec<String> = rest
                    .trim_end_matches(']')
                    .split(',')
                    .map(|v| (v.trim().parse::<f64>().unwrap() * factor).to_string())
                    .collect();
                format!("translation = [{}]", values.join(", "))
            }
            None => line.to_string(),
        })
        .collect::<Vec<_>>()
        .join("\n")
}

fn frame(ds: &Path, session: &str, camera: &str, index: usize) -> PathBuf {
    ds.join("frames")
        .join(session)
        .join(camera)
        .join(format!("{index:06}.png"))
}

/// Overwrites 200 bytes a third of the way into `path` (its container still reads).
fn damage_mid_file(path: &Path) {
    let mut bytes = std::fs::read(path).unwrap();
    let from = bytes.len() / 3;
    let to = (from + 200).min(bytes.len());
    bytes[from..to].fill(0x5a);
    std::fs::write(path, bytes).unwrap();
}

/// Re-encodes the video `path` with every frame kept at half its frame rate (15 fps).
fn half_frame_rate(path: &Path) {
    let slow = path.with_extension("slow.mp4");
    let done = Command::new("ffmpeg")
        .args(["-v", "error", "-y", "-r", "15", "-i"])
        .arg(path)
        .args(["-c:v", "libx264"])
        .arg(&slow)
        .status()
        .unwrap();
    assert!(done.success());
    std::fs::rename(&slow, path).unwrap();
}

/// A named pipe at `path`.
fn mkfifo(path: &Path) {
    let name = std::ffi::CString::new(path.to_str().unwrap()).unwrap();
    // SAFETY: mkfifo reads only the NUL-terminated name.
    assert_eq!(unsafe { libc::mkfifo(name.as_ptr(), 0o600) }, 0);
}

/// Writes a subject track of session `s01-d1` (24 frames) into `ds/bkind3d-locate`, row `t`
/// at frame `first + t` and centre `centre(t)`.
fn write_track(ds: &Path, first: usize, centre: impl Fn(usize) -> String) {
    let mut text = String::from(
        "# bkind3d subject track\n# session = s01-d1\n# size = 60\n# suggested_side = 150\n\
         # extent_min = -10 -10 20\n# extent_max = 10 10 40\n# measured = 24\n\
         # processed = 24\n# frame_step = 1\nframe,x,y,z,confidence\n",
    );
    for t in 0..24 {
        text.push_str(&format!("{},{},0.9\n", first + t, centre(t)));
    }
    let dir = ds.join("bkind3d-locate");
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("s01-d1.csv"), text).unwrap();
}

/// The table.
fn cases() -> Vec<Case> {
    let calib = |edited: fn(&str) -> String| {
        move |c: &Ctx| {
            let path = c.write("rig/calibration.toml", edited(CALIBRATION));
            args(&["calib", "info", &path])
        }
    };
    let data_info = |damage: fn(&Path)| {
        move |c: &Ctx| {
            let ds = c.dataset();
            damage(&ds);
            args(&["data", "info", &s(&ds)])
        }
    };
    // Ground truth is read by `data info` only to warn; --strict makes a warning an error.
    let data_info_strict = |damage: fn(&Path)| {
        move |c: &Ctx| {
            let ds = c.dataset();
            damage(&ds);
            args(&["data", "info", "--strict", &s(&ds)])
        }
    };
    let train_on = |damage: fn(&Path)| {
        move |c: &Ctx| {
            let ds = c.dataset();
            damage(&ds);
            args(&[
                "train",
                "--data",
                &s(&ds),
                "--preset",
                "smoke",
                "--steps",
                "2",
                "--out",
                &c.at("new-run"),
                "--device",
                "cpu",
            ])
        }
    };
    let resume = |damage: fn(&Path)| {
        move |c: &Ctx| {
            let run = c.run();
            damage(&run);
            args(&[
                "train",
                "--resume",
                &s(&run),
                "--steps",
                "4",
                "--device",
                "cpu",
            ])
        }
    };
    let predict = |damage: fn(&Path)| {
        move |c: &Ctx| {
            let run = c.run();
            damage(&run);
            args(&["predict", "--run", &s(&run), "--device", "cpu"])
        }
    };
    let synth = |extra: &'static [&'static str]| {
        move |c: &Ctx| {
            let mut a = args(&["synth", "--out", &c.at("synth-out")]);
            a.extend(args(extra));
            a
        }
    };
    vec![
        // --- calibration files (`calib info`) ---
        case(
            "calib: missing file",
            &["nowhere.toml", "cannot read"],
            |c| args(&["calib", "info", &c.at("nowhere.toml")]),
        ),
        case("calib: empty file", &["calibration.toml", "empty"], |c| {
            args(&["calib", "info", &c.write("calibration.toml", "")])
        }),
        case(
            "calib: binary garbage",
            &["junk.toml", "neither a MATLAB"],
            |c| {
                args(&[
                    "calib",
                    "info",
                    &c.write("junk.toml", [0xff, 0xfe, 0x00, 0x81, 0x12]),
                ])
            },
        ),
        case(
            "calib: TOML syntax error",
            &["calibration.toml", "line 4, column 1"],
            calib(|t| edit(t, "size = [640, 480]", "size = [640, 480")),
        ),
        case(
            "calib: missing matrix",
            &["calibration.toml", "[cam_0] matrix", "missing key"],
            calib(|t| {
                edit(
                    t,
                    "matrix = [[500.0, 0.0, 319.5], [0.0, 500.0, 239.5], [0.0, 0.0, 1.0]]\n",
                    "",
                )
            }),
        ),
        case(
            "calib: k1 = 1e30",
            &[
                "calibration.toml",
                "[cam_0] distortions",
                "k1 = 1e30",
                "implausible",
            ],
            calib(|t| edit(t, "[-0.1, 0.01,", "[1e30, 0.01,")),
        ),
        case(
            "calib: tangential p2 = 5",
            &["calibration.toml", "p2 = 5e0"],
            calib(|t| edit(t, "[-0.1, 0.01, 0.0, 0.0,", "[-0.1, 0.01, 0.0, 5.0,")),
        ),
        case(
            "calib: focal length 1e20",
            &["calibration.toml", "matrix", "focal length"],
            calib(|t| {
                edit(
                    t,
                    "[[500.0, 0.0, 319.5], [0.0, 500.0,",
                    "[[1e20, 0.0, 319.5], [0.0, 1e20,",
                )
            }),
        ),
        case(
            "calib: rotation matrix not orthonormal",
            &["calibration.toml", "rotation", "orthonormal"],
            calib(|t| {
                edit(
                    t,
                    "rotation = [0.1, 0.2, 0.3]",
                    "rotation = [[1.0, 0.0, 0.0], [0.0, 2.0, 0.0], [0.0, 0.0, 1.0]]",
                )
            }),
        ),
        case(
            "calib: negative image size",
            &["calibration.toml", "size", "positive whole"],
            calib(|t| edit(t, "size = [640, 480]", "size = [-640, 480]")),
        ),
        case(
            "calib: NaN translation",
            &["calibration.toml", "translation", "non-finite"],
            calib(|t| edit(t, "[10.0, 20.0, 1000.0]", "[nan, 20.0, 1000.0]")),
        ),
        case(
            "calib: duplicate camera name",
            &["calibration.toml", "duplicate camera", "cam_1"],
            calib(|t| edit(t, "name = \"cam_2\"", "name = \"cam_1\"")),
        ),
        case(
            "calib: no camera",
            &["calibration.toml", "no camera found"],
            calib(|_| "[metadata]\nadjusted = false\n".into()),
        ),
        case(
            "calib: transposed K",
            &["calibration.toml", "transposed"],
            calib(|t| {
                edit(
                    t,
                    "[[500.0, 0.0, 319.5], [0.0, 500.0, 239.5], [0.0, 0.0, 1.0]]",
                    "[[500.0, 0.0, 0.0], [0.0, 500.0, 0.0], [319.5, 239.5, 1.0]]",
                )
            }),
        ),
        case(
            "calib: fisheye with 5 distortions",
            &["calibration.toml", "distortions", "expected 0 to 4"],
            calib(|t| {
                edit(
                    t,
                    "translation = [10.0, 20.0, 1000.0]",
                    "translation = [10.0, 20.0, 1000.0]\nfisheye = true",
                )
            }),
        ),
        case(
            "calib: a folder given as the file",
            &["rig", "cannot read"],
            |c| {
                std::fs::create_dir_all(c.dir.join("rig")).unwrap();
                args(&["calib", "info", &c.at("rig")])
            },
        ),
        case(
            "calib: MAT file cut short",
            &["cut.mat", "truncated"],
            |c| {
                let bytes = std::fs::read(c.geometry_fixture("rat7m_like.mat")).unwrap();
                let path = c.write("cut.mat", &bytes[..3184]);
                args(&["calib", "info", &path, "--size", "1328x1048"])
            },
        ),
        case(
            "calib: compressed MAT cut short",
            &["cutz.mat", "truncated"],
            |c| {
                let bytes = std::fs::read(c.geometry_fixture("rat7m_like_compressed.mat")).unwrap();
                let path = c.write("cutz.mat", &bytes[..bytes.len() - 40]);
                args(&["calib", "info", &path, "--size", "1328x1048"])
            },
        ),
        case("calib: MATLAB v7.3 file", &["v73.mat", "v7.3"], |c| {
            let mut header = b"MATLAB 7.3 MAT-file".to_vec();
            header.resize(124, b' ');
            header.extend([0x00, 0x02, b'I', b'M']);
            args(&["calib", "info", &c.write("v73.mat", header)])
        }),
        case(
            "calib: MAT without cameras",
            &["matv5_types.mat", "neither `params`"],
            |c| args(&["calib", "info", &c.geometry_fixture("matv5_types.mat")]),
        ),
        case(
            "calib: Rat7M without --size",
            &["rat7m_like.mat", "--size"],
            |c| args(&["calib", "info", &c.geometry_fixture("rat7m_like.mat")]),
        ),
        case(
            "calib: DANNCE K of the wrong shape",
            &["bad_dannce_k_shape.mat", "K"],
            |c| {
                args(&[
                    "calib",
                    "info",
                    &c.geometry_fixture("bad_dannce_k_shape.mat"),
                    "--size",
                    "640x480",
                ])
            },
        ),
        case(
            "calib: Rat7M camera missing a field",
            &["bad_rat7m_missing_field.mat", "cameras."],
            |c| {
                args(&[
                    "calib",
                    "info",
                    &c.geometry_fixture("bad_rat7m_missing_field.mat"),
                    "--size",
                    "640x480",
                ])
            },
        ),
        case("calib: --size 0x5", &["0x5", "positive"], |c| {
            args(&[
                "calib",
                "info",
                &c.write("calibration.toml", CALIBRATION),
                "--size",
                "0x5",
            ])
        }),
        case("calib project: missing points file", &["points.csv"], |c| {
            let path = c.write("calibration.toml", CALIBRATION);
            args(&["calib", "project", &path, "--points", &c.at("points.csv")])
        }),
        case(
            "calib project: points without z",
            &["points.csv", "z"],
            |c| {
                let path = c.write("calibration.toml", CALIBRATION);
                let points = c.write("points.csv", "x,y\n1,2\n");
                args(&["calib", "project", &path, "--points", &points])
            },
        ),
        case(
            "calib convert: a bad input leaves the old output as it was",
            &["calibration.toml", "line"],
            |c| {
                let path = c.write("calibration.toml", "[cam_0\n");
                let output = c.write("converted.toml", "old output\n");
                args(&["calib", "convert", &path, &output])
            },
        ),
        // --- datasets (`data info`) ---
        case(
            "data info: missing folder",
            &["nowhere", "does not exist"],
            |c| args(&["data", "info", &c.at("nowhere")]),
        ),
        case(
            "data info: a file, not a folder",
            &["file.txt", "is a file"],
            |c| args(&["data", "info", &c.write("file.txt", "x")]),
        ),
        case(
            "data info: empty folder",
            &["empty", "layout not recognized"],
            |c| {
                std::fs::create_dir_all(c.dir.join("empty")).unwrap();
                args(&["data", "info", &c.at("empty")])
            },
        ),
        case(
            "data info: truncated PNG",
            &["s01-d1/cam_1/000005.png", "truncated PNG"],
            data_info(|ds| {
                let path = frame(ds, "s01-d1", "cam_1", 5);
                let bytes = std::fs::read(&path).unwrap();
                std::fs::write(&path, &bytes[..bytes.len() / 2]).unwrap();
            }),
        ),
        case(
            "data info: empty PNG",
            &["s02-d1/cam_2/000007.png", "empty file"],
            data_info(|ds| std::fs::write(frame(ds, "s02-d1", "cam_2", 7), "").unwrap()),
        ),
        case(
            "data info: PNG of another size",
            &[
                "s01-d1/cam_2/000003.png",
                "is ",
                "every frame must have one size",
            ],
            data_info(|ds| {
                std::fs::copy(
                    ds.join("contact-sheet.png"),
                    frame(ds, "s01-d1", "cam_2", 3),
                )
                .unwrap();
            }),
        ),
        case(
            "data info: text under a .png name",
            &["000004.png", "not a PNG"],
            data_info(|ds| std::fs::write(frame(ds, "s01-d1", "cam_1", 4), "hello").unwrap()),
        ),
        case(
            "data info: PNG with a damaged byte",
            &["000009.png", "CRC"],
            data_info(|ds| {
                let path = frame(ds, "s02-d1", "cam_1", 9);
                let mut bytes = std::fs::read(&path).unwrap();
                let middle = bytes.len() / 2;
                bytes[middle] ^= 0x10;
                std::fs::write(&path, bytes).unwrap();
            }),
        ),
        case(
            "data info --strict: ground truth missing a coordinate column",
            &["s01-d1.csv", "line 1", "spine_mid_y"],
            data_info_strict(|ds| {
                edit_file(&ds.join("ground-truth/s01-d1.csv"), |t| {
                    drop_column(&t, "spine_mid_y")
                })
            }),
        ),
        case(
            "data info --strict: ground truth with a repeated column",
            &["s01-d1.csv", "appears twice"],
            data_info_strict(|ds| {
                edit_file(&ds.join("ground-truth/s01-d1.csv"), |t| {
                    edit(&t, "neck_y", "neck_x")
                })
            }),
        ),
        case(
            "data info --strict: ground truth with a word for a number",
            &["s02-d1.csv", "line 3", "not a number"],
            data_info_strict(|ds| {
                edit_file(&ds.join("ground-truth/s02-d1.csv"), |t| {
                    let mut lines: Vec<String> = t.lines().map(str::to_string).collect();
                    let mut cells: Vec<&str> = lines[2].split(',').collect();
                    cells[1] = "oops";
                    lines[2] = cells.join(",");
                    lines.join("\n") + "\n"
                })
            }),
        ),
        case(
            "data info --strict: ground truth beyond the frames",
            &["s01-d1.csv", "has frame 99"],
            data_info_strict(|ds| {
                edit_file(&ds.join("ground-truth/s01-d1.csv"), |t| {
                    let last = t.lines().last().unwrap().to_string();
                    let (_, rest) = last.split_once(',').unwrap();
                    format!("{t}99,{rest}\n")
                })
            }),
        ),
        case(
            "data info --strict: empty ground truth",
            &["s02-d1.csv", "empty file"],
            data_info_strict(|ds| std::fs::write(ds.join("ground-truth/s02-d1.csv"), "").unwrap()),
        ),
        case(
            "data info: split naming a missing session",
            &["split.toml", "s09-d1", "not in the dataset"],
            data_info(|ds| {
                edit_file(&ds.join("split.toml"), |t| {
                    edit(&t, "test = [\"s02-d1\"]", "test = [\"s09-d1\"]")
                })
            }),
        ),
        case(
            "data info: split syntax error",
            &["split.toml", "line"],
            data_info(|ds| {
                edit_file(&ds.join("split.toml"), |t| {
                    edit(&t, "test = [\"s02-d1\"]", "test = [\"s02-d1\"")
                })
            }),
        ),
        case(
            "data info: a session in both train and test",
            &["split.toml", "both train and test"],
            data_info(|ds| {
                edit_file(&ds.join("split.toml"), |t| {
                    edit(&t, "test = [\"s02-d1\"]", "test = [\"s01-d1\"]")
                })
            }),
        ),
        case(
            "data info: no frames folder",
            &["frames", "missing", "videos-raw"],
            data_info(|ds| std::fs::remove_dir_all(ds.join("frames")).unwrap()),
        ),
        case(
            "data info: no calibration",
            &["calibration/calibration.toml", "missing"],
            data_info(|ds| std::fs::remove_dir_all(ds.join("calibration")).unwrap()),
        ),
        case(
            "data info: calibration with a syntax error",
            &["calibration.toml", "line", "column"],
            data_info(|ds| {
                edit_file(&ds.join("calibration/calibration.toml"), |t| {
                    edit(&t, "[cam_1]", "[cam_1")
                })
            }),
        ),
        case(
            "data info: calibration with one camera",
            &["calibration.toml", "at least 2 cameras"],
            data_info(|ds| {
                edit_file(&ds.join("calibration/calibration.toml"), |t| {
                    let second = t.find("[cam_1]").unwrap();
                    let metadata = t.find("[metadata]").unwrap();
                    format!("{}{}", &t[..second], &t[metadata..])
                })
            }),
        ),
        case(
            "data info: calibration in metres against a scene in mm",
            &["calibration.toml", "looks like metres"],
            data_info(|ds| {
                edit_file(&ds.join("calibration/calibration.toml"), |t| {
                    scale_translations(&t, 0.001)
                })
            }),
        ),
        case(
            "data info: config.toml syntax error",
            &["config.toml", "invalid TOML"],
            data_info(|ds| {
                edit_file(&ds.join("config.toml"), |t| {
                    edit(&t, "[bkind3d]", "[bkind3d")
                })
            }),
        ),
        case(
            "data info: unknown unit in config.toml",
            &["config.toml", "furlong"],
            data_info(|ds| {
                edit_file(&ds.join("config.toml"), |t| {
                    edit(&t, "units = \"mm\"", "units = \"furlong\"")
                })
            }),
        ),
        case(
            "data info: a camera's frames missing",
            &["s02-d1", "cam_2"],
            data_info(|ds| std::fs::remove_dir_all(ds.join("frames/s02-d1/cam_2")).unwrap()),
        ),
        case(
            "data info: cameras with different frame counts",
            &["s01-d1", "cam_2", "frames"],
            data_info(|ds| std::fs::remove_file(frame(ds, "s01-d1", "cam_2", 23)).unwrap()),
        ),
        case(
            "data info: --layout rat7m on a synthetic dataset",
            &["ds", "no mocap-sX-dY.mat"],
            |c| {
                let ds = c.dataset();
                args(&["data", "info", &s(&ds), "--layout", "rat7m"])
            },
        ),
        case_if(
            "data info --strict: a video of another size than its calibration",
            &[
                "cam_1.mp4",
                "the video is 64x64",
                "calibrates camera cam_1 at 32x32",
            ],
            |c| {
                let videos = c.videos()?;
                // The same picture at twice the size: the calibration's aspect, another size.
                let video = videos.join("videos-raw/s01-d1/cam_1.mp4");
                let bigger = c.dir.join("bigger.mp4");
                let status = Command::new("ffmpeg")
                    .args(["-v", "error", "-y", "-i"])
                    .arg(&video)
                    .args(["-vf", "scale=64:64"])
                    .arg(&bigger)
                    .status()
                    .unwrap();
                assert!(status.success());
                std::fs::rename(&bigger, &video).unwrap();
                Some(args(&["data", "info", &s(&videos), "--strict"]))
            },
        ),
        case_if("data info: truncated video", &["cam_2.mp4"], |c| {
            let videos = c.videos()?;
            let video = videos.join("videos-raw/s02-d1/cam_2.mp4");
            let bytes = std::fs::read(&video).unwrap();
            std::fs::write(&video, &bytes[..bytes.len() / 3]).unwrap();
            Some(args(&["data", "info", &s(&videos)]))
        }),
        case_if(
            "data info: a video damaged mid-file (probing passes it)",
            &["cam_1.mp4", "decoding reports"],
            |c| {
                let videos = c.videos()?;
                damage_mid_file(&videos.join("videos-raw/s02-d1/cam_1.mp4"));
                Some(args(&["data", "info", &s(&videos)]))
            },
        ),
        case_if(
            "data info: a 15 fps camera among 30 fps cameras",
            &["cam_2.mp4", "runs at 15 fps", "one frame rate"],
            |c| {
                let videos = c.videos()?;
                half_frame_rate(&videos.join("videos-raw/s01-d1/cam_2.mp4"));
                Some(args(&["data", "info", &s(&videos)]))
            },
        ),
        case_if(
            "train: a 15 fps camera among 30 fps cameras",
            &["cam_2.mp4", "runs at 15 fps", "one frame rate"],
            |c| {
                let videos = c.videos()?;
                half_frame_rate(&videos.join("videos-raw/s01-d1/cam_2.mp4"));
                Some(args(&[
                    "train",
                    "--data",
                    &s(&videos),
                    "--preset",
                    "smoke",
                    "--steps",
                    "2",
                    "--out",
                    &c.at("new-run"),
                    "--device",
                    "cpu",
                ]))
            },
        ),
        // --- the synthetic generator (`synth`) ---
        case(
            "synth: 4e9 frames",
            &["4000000000 frames", "about", "PiB on disk"],
            synth(&["--frames", "4000000000", "--output", "png"]),
        ),
        case(
            "synth: 100000 cameras",
            &["100000 cameras", "about", "TiB on disk"],
            synth(&["--cameras", "100000"]),
        ),
        case(
            "synth: a million sessions",
            &["1000000 sessions", "about", "TiB on disk"],
            synth(&["--sessions", "1000000"]),
        ),
        case(
            "synth: frames that cannot fit in memory",
            &["need about", "of memory", "available"],
            synth(&["--cameras", "1024", "--size", "8192x8192", "--frames", "2"]),
        ),
        case(
            "synth: frames that cannot fit on disk",
            &["synth-out", "need about", "of disk", "free"],
            synth(&[
                "--size",
                "256x256",
                "--frames",
                "10000",
                "--sessions",
                "100000",
            ]),
        ),
        case(
            "synth: --frames -1",
            &["--frames", "negative"],
            synth(&["--frames", "-1"]),
        ),
        case(
            "synth: --frames 2.5",
            &["--frames", "not a whole number"],
            synth(&["--frames", "2.5"]),
        ),
        case(
            "synth: --frames 1",
            &["at least 2 frames"],
            synth(&["--frames", "1"]),
        ),
        case(
            "synth: --size 10x10",
            &["10x10", "out of range"],
            synth(&["--size", "10x10"]),
        ),
        case(
            "synth: --size 99999x99999",
            &["99999x99999", "out of range"],
            synth(&["--size", "99999x99999"]),
        ),
        case(
            "synth: --size abc",
            &["abc", "WIDTHxHEIGHT"],
            synth(&["--size", "abc"]),
        ),
        case(
            "synth: --size -64x64",
            &["-64x64", "positive"],
            synth(&["--size", "-64x64"]),
        ),
        case(
            "synth: one camera",
            &["at least 2 cameras"],
            synth(&["--cameras", "1"]),
        ),
        case(
            "synth: one session",
            &["at least 2 sessions"],
            synth(&["--sessions", "1"]),
        ),
        case(
            "synth: every session tested",
            &["test sessions"],
            synth(&["--test-sessions", "8"]),
        ),
        case(
            "synth: negative arena",
            &["arena"],
            synth(&["--arena", "-5", "--frames", "2", "--size", "16x16"]),
        ),
        case(
            "synth: unknown skeleton",
            &["gorilla", "unknown skeleton"],
            synth(&["--skeleton", "gorilla"]),
        ),
        case(
            "synth: skeleton file with a syntax error",
            &["bad-skeleton.toml", "invalid TOML"],
            |c| {
                let path = c.write("bad-skeleton.toml", "name = \"x\"\n[[joints]\n");
                args(&["synth", "--skeleton", &path, "--out", &c.at("synth-out")])
            },
        ),
        case(
            "synth: --seed -1",
            &["--seed", "-1"],
            synth(&["--seed", "-1"]),
        ),
        case(
            "synth: the output folder exists",
            &["existing", "already exists"],
            |c| {
                c.write("existing/keep.txt", "keep me");
                args(&[
                    "synth",
                    "--frames",
                    "2",
                    "--size",
                    "16x16",
                    "--out",
                    &c.at("existing"),
                ])
            },
        ),
        case(
            "synth: the output is a file",
            &["out.txt", "is a regular file"],
            |c| {
                let path = c.write("out.txt", "keep me");
                args(&[
                    "synth", "--frames", "2", "--size", "16x16", "--force", "--out", &path,
                ])
            },
        ),
        // --- training (`train`) ---
        case(
            "train: missing dataset",
            &["nowhere", "does not exist"],
            |c| {
                args(&[
                    "train",
                    "--data",
                    &c.at("nowhere"),
                    "--out",
                    &c.at("new-run"),
                    "--preset",
                    "smoke",
                    "--device",
                    "cpu",
                ])
            },
        ),
        case("train: --steps -1", &["-1"], |c| {
            args(&[
                "train",
                "--data",
                &s(&c.shared.dataset),
                "--out",
                &c.at("new-run"),
                "--steps",
                "-1",
            ])
        }),
        case("train: unknown preset", &["nope", "cpu-small"], |c| {
            args(&[
                "train",
                "--data",
                &s(&c.shared.dataset),
                "--out",
                &c.at("new-run"),
                "--preset",
                "nope",
            ])
        }),
        case("train: unknown --set key", &["nosuch"], |c| {
            args(&[
                "train",
                "--data",
                &s(&c.shared.dataset),
                "--out",
                &c.at("new-run"),
                "--preset",
                "smoke",
                "--set",
                "nosuch.key=1",
            ])
        }),
        case(
            "train: a volume that cannot fit",
            &["volume_side", "GiB"],
            |c| {
                args(&[
                    "train",
                    "--data",
                    &s(&c.shared.dataset),
                    "--out",
                    &c.at("new-run"),
                    "--preset",
                    "smoke",
                    "--set",
                    "model.volume_side=2048",
                    "--device",
                    "cpu",
                ])
            },
        ),
        case(
            "train: checkpoints that cannot fit on disk",
            &[
                "new-run",
                "checkpoints of",
                "need about",
                "of disk",
                "free",
                "checkpoint_every",
            ],
            |c| {
                common::train_args(
                    &c.shared.dataset,
                    &c.dir.join("new-run"),
                    1_000_000_000_000,
                    &[],
                )
            },
        ),
        case(
            "train --resume: more steps than their checkpoints can fit on disk",
            &[
                "run",
                "checkpoints of",
                "need about",
                "of disk",
                "free",
                "--steps",
            ],
            |c| resume_args(&c.run(), "1000000000000"),
        ),
        case("train: missing --config file", &["missing.toml"], |c| {
            args(&[
                "train",
                "--data",
                &s(&c.shared.dataset),
                "--out",
                &c.at("new-run"),
                "--config",
                &c.at("missing.toml"),
            ])
        }),
        case("train: --config with a syntax error", &["bad.toml"], |c| {
            let path = c.write("bad.toml", "[model\nkeypoints = 3\n");
            args(&[
                "train",
                "--data",
                &s(&c.shared.dataset),
                "--out",
                &c.at("new-run"),
                "--config",
                &path,
            ])
        }),
        case(
            "train: --out holds a run",
            &["run", "already holds a run"],
            |c| {
                let run = c.run();
                args(&[
                    "train",
                    "--data",
                    &s(&c.shared.dataset),
                    "--out",
                    &s(&run),
                    "--preset",
                    "smoke",
                    "--device",
                    "cpu",
                ])
            },
        ),
        case(
            "train: a dataset with a truncated frame",
            &["000002.png"],
            train_on(|ds| {
                let path = frame(ds, "s01-d1", "cam_2", 2);
                let bytes = std::fs::read(&path).unwrap();
                std::fs::write(&path, &bytes[..bytes.len() / 3]).unwrap();
            }),
        ),
        case(
            "train: a dataset with k1 = 1e30",
            &["calibration.toml", "k1 = 1e30"],
            train_on(|ds| {
                edit_file(&ds.join("calibration/calibration.toml"), |t| {
                    edit(&t, "distortions = [0.0,", "distortions = [1e30,")
                })
            }),
        ),
        case(
            "train: --device cuda without a GPU",
            &["--device cuda"],
            |c| {
                args(&[
                    "train",
                    "--data",
                    &s(&c.shared.dataset),
                    "--out",
                    &c.at("new-run"),
                    "--preset",
                    "smoke",
                    "--device",
                    "cuda",
                ])
            },
        ),
        case("train --resume: missing run", &["nowhere"], |c| {
            args(&["train", "--resume", &c.at("nowhere")])
        }),
        case(
            "train --resume: --steps below the steps done",
            &["--steps 1", "at least 2"],
            |c| resume_args(&c.run(), "1"),
        ),
        case(
            "train --resume: truncated tensor file",
            &["step-000002.safetensors", "damaged or truncated"],
            resume(|run| {
                let path = run.join("checkpoints/step-000002.safetensors");
                let bytes = std::fs::read(&path).unwrap();
                std::fs::write(&path, &bytes[..bytes.len() - 100]).unwrap();
            }),
        ),
        case(
            "train --resume: sidecar edited to another network",
            &["step-000002.json", "another network"],
            resume(|run| {
                edit_file(&run.join("checkpoints/step-000002.json"), |t| {
                    edit(&t, "\"keypoints\": 4", "\"keypoints\": 5")
                })
            }),
        ),
        case(
            "train --resume: sidecar pointing outside its folder",
            &["step-000002.json", "tensors.file"],
            resume(|run| {
                edit_file(&run.join("checkpoints/step-000002.json"), |t| {
                    edit(
                        &t,
                        "\"step-000002.safetensors\"",
                        "\"../../final.safetensors\"",
                    )
                })
            }),
        ),
        case(
            "train --resume: sidecar cut short",
            &["step-000002.json", "invalid checkpoint sidecar"],
            resume(|run| {
                let path = run.join("checkpoints/step-000002.json");
                let bytes = std::fs::read(&path).unwrap();
                std::fs::write(&path, &bytes[..bytes.len() / 2]).unwrap();
            }),
        ),
        case(
            "train --resume: latest names a missing checkpoint",
            &["step-000099.json"],
            resume(|run| {
                std::fs::write(run.join("checkpoints/latest"), "step-000099.json\n").unwrap()
            }),
        ),
        case(
            "train --resume: config.toml missing",
            &["config.toml"],
            resume(|run| std::fs::remove_file(run.join("config.toml")).unwrap()),
        ),
        case(
            "train --resume: --config does not apply",
            &["--config"],
            |c| {
                let run = c.run();
                let config = c.write("over.toml", "[train]\nsteps = 3\n");
                args(&["train", "--resume", &s(&run), "--config", &config])
            },
        ),
        // --- prediction (`predict`), over a run's existing predictions ---
        case("predict: missing run", &["nowhere", "config.toml"], |c| {
            args(&["predict", "--run", &c.at("nowhere")])
        }),
        case("predict: a camera named twice", &["cam_1", "twice"], |c| {
            let run = c.run();
            args(&[
                "predict",
                "--run",
                &s(&run),
                "--cameras",
                "cam_1,cam_1",
                "--device",
                "cpu",
            ])
        }),
        case("predict: an unknown camera", &["cam_9"], |c| {
            let run = c.run();
            args(&[
                "predict",
                "--run",
                &s(&run),
                "--cameras",
                "cam_9",
                "--device",
                "cpu",
            ])
        }),
        case(
            "predict: missing dataset",
            &["nowhere", "does not exist"],
            |c| {
                let run = c.run();
                args(&[
                    "predict",
                    "--run",
                    &s(&run),
                    "--data",
                    &c.at("nowhere"),
                    "--device",
                    "cpu",
                ])
            },
        ),
        case(
            "predict: damaged final weights",
            &["final.safetensors", "damaged or truncated"],
            predict(|run| {
                let path = run.join("final.safetensors");
                let mut bytes = std::fs::read(&path).unwrap();
                let last = bytes.len() - 1;
                bytes[last] ^= 0x01;
                std::fs::write(&path, bytes).unwrap();
            }),
        ),
        case(
            "predict: final sidecar that is not JSON",
            &["final.json", "invalid checkpoint sidecar"],
            predict(|run| std::fs::write(run.join("final.json"), "{ not json").unwrap()),
        ),
        case(
            "predict: run config.toml with a syntax error",
            &["config.toml"],
            predict(|run| edit_file(&run.join("config.toml"), |t| format!("[[[\n{t}"))),
        ),
        // --- scoring (`evaluate`) and the report ---
        case("evaluate: missing predictions", &["nowhere"], |c| {
            args(&[
                "evaluate",
                "--pred",
                &c.at("nowhere"),
                "--gt",
                &s(&c.shared.dataset.join("ground-truth")),
                "--split",
                &s(&c.shared.dataset.join("split.toml")),
            ])
        }),
        case("evaluate: missing split", &["nosplit.toml"], |c| {
            args(&[
                "evaluate",
                "--pred",
                &s(&c.shared.run.join("predictions")),
                "--gt",
                &s(&c.shared.dataset.join("ground-truth")),
                "--split",
                &c.at("nosplit.toml"),
            ])
        }),
        case(
            "evaluate: ground truth with a broken header",
            &["s01-d1.csv", "spine_mid_x"],
            |c| {
                let gt = c.dir.join("gt");
                copy_dir(&c.shared.dataset.join("ground-truth"), &gt);
                edit_file(&gt.join("s01-d1.csv"), |t| drop_column(&t, "spine_mid_x"));
                args(&[
                    "evaluate",
                    "--pred",
                    &s(&c.shared.run.join("predictions")),
                    "--gt",
                    &s(&gt),
                    "--split",
                    &s(&c.shared.dataset.join("split.toml")),
                ])
            },
        ),
        case(
            "evaluate: unknown regressor",
            &["--regressor", "forest"],
            |c| {
                args(&[
                    "evaluate",
                    "--pred",
                    &s(&c.shared.run.join("predictions")),
                    "--gt",
                    &s(&c.shared.dataset.join("ground-truth")),
                    "--split",
                    &s(&c.shared.dataset.join("split.toml")),
                    "--regressor",
                    "forest",
                ])
            },
        ),
        case("report: missing run", &["nowhere"], |c| {
            args(&["report", "--run", &c.at("nowhere")])
        }),
        // --- outputs that are not the command's own: refused, left byte for byte ---
        case(
            "predict: --out the dataset",
            &[
                "ds",
                "output of `bkind3d synth`",
                "not of `bkind3d predict`",
            ],
            |c| {
                let ds = c.dataset();
                let run = s(&c.shared.run);
                args(&[
                    "predict",
                    "--run",
                    &run,
                    "--out",
                    &s(&ds),
                    "--device",
                    "cpu",
                ])
            },
        ),
        case(
            "predict: --out the run folder itself",
            &["run", "output of `bkind3d train`"],
            |c| {
                let run = s(&c.run());
                args(&["predict", "--run", &run, "--out", &run, "--device", "cpu"])
            },
        ),
        case(
            "predict: --out a user's file",
            &["notes.txt", "is a regular file, not a folder"],
            |c| {
                let notes = c.write("notes.txt", "the user's notes");
                let run = s(&c.shared.run);
                args(&["predict", "--run", &run, "--out", &notes, "--device", "cpu"])
            },
        ),
        case(
            "predict: --out a symbolic link",
            &["link", "is a symbolic link"],
            |c| {
                let target = c.write("elsewhere/keep.txt", "keep");
                let link = c.dir.join("link");
                std::os::unix::fs::symlink(Path::new(&target).parent().unwrap(), &link).unwrap();
                let run = s(&c.shared.run);
                args(&[
                    "predict",
                    "--run",
                    &run,
                    "--out",
                    &s(&link),
                    "--device",
                    "cpu",
                ])
            },
        ),
        case(
            "predict: --out a named pipe",
            &["pipe", "named pipe"],
            |c| {
                let pipe = c.dir.join("pipe");
                mkfifo(&pipe);
                let run = s(&c.shared.run);
                args(&[
                    "predict",
                    "--run",
                    &run,
                    "--out",
                    &s(&pipe),
                    "--device",
                    "cpu",
                ])
            },
        ),
        case(
            "predict: --out a device node",
            &["/dev/null", "device node"],
            |c| {
                let run = s(&c.shared.run);
                args(&[
                    "predict",
                    "--run",
                    &run,
                    "--out",
                    "/dev/null",
                    "--device",
                    "cpu",
                ])
            },
        ),
        case(
            "predict: a user's file inside RUN/predictions",
            &["predictions", "mine.txt", "did not write"],
            |c| {
                let run = c.run();
                std::fs::write(run.join("predictions/mine.txt"), "the user's").unwrap();
                args(&["predict", "--run", &s(&run), "--device", "cpu"])
            },
        ),
        case(
            "predict: --subject-side 1e308",
            &["--subject-side", "out of range"],
            |c| {
                let run = s(&c.run());
                args(&["predict", "--run", &run, "--subject-side", "1e308"])
            },
        ),
        case(
            "report: --out a folder with an index.html beside the user's files",
            &["site", "folder of other files"],
            |c| {
                c.write("site/index.html", "<p>the user's page</p>");
                c.write("site/notes.txt", "the user's");
                args(&["report", "--run", &s(&c.run()), "--out", &c.at("site")])
            },
        ),
        case(
            "report: a user's file inside RUN/report",
            &["report", "notes.txt", "did not write"],
            |c| {
                let run = c.run();
                c.ok(&["report", "--run", &s(&run)]);
                std::fs::write(run.join("report/notes.txt"), "the user's").unwrap();
                args(&["report", "--run", &s(&run)])
            },
        ),
        case("report: --frames 1000000", &["--frames", "0..=100"], |c| {
            args(&["report", "--run", &s(&c.run()), "--frames", "1000000"])
        }),
        case(
            "evaluate --run: a test session without ground truth",
            &["ds", "no ground truth"],
            |c| {
                let (ds, run) = c.run_on_copy();
                c.ok(&[
                    "predict",
                    "--run",
                    &s(&run),
                    "--format",
                    "npz,nwb,dlc3d",
                    "--device",
                    "cpu",
                ]);
                // Without any ground truth evaluate prints the label-free figures instead
                // (tests/check.rs); one session without it cannot be scored.
                std::fs::remove_file(ds.join("ground-truth/s02-d1.csv")).unwrap();
                args(&[
                    "evaluate",
                    "--run",
                    &s(&run),
                    "--data",
                    &s(&ds),
                    "--device",
                    "cpu",
                ])
            },
        ),
        case("evaluate --run: no split", &["ds", "split"], |c| {
            let (ds, run) = c.run_on_copy();
            std::fs::remove_file(ds.join("split.toml")).unwrap();
            args(&[
                "evaluate",
                "--run",
                &s(&run),
                "--data",
                &s(&ds),
                "--device",
                "cpu",
            ])
        }),
        case(
            "evaluate --run: a split without test sessions",
            &["ds", "names no test session"],
            |c| {
                let (ds, run) = c.run_on_copy();
                edit_file(&ds.join("split.toml"), |t| {
                    edit(&t, "test = [\"s02-d1\"]", "test = []")
                });
                args(&[
                    "evaluate",
                    "--run",
                    &s(&run),
                    "--data",
                    &s(&ds),
                    "--device",
                    "cpu",
                ])
            },
        ),
        case(
            "train: --out the dataset",
            &["ds", "output of `bkind3d synth`"],
            |c| {
                let ds = s(&c.dataset());
                args(&[
                    "train", "--data", &ds, "--preset", "smoke", "--steps", "2", "--out", &ds,
                    "--device", "cpu",
                ])
            },
        ),
        case(
            "train: --out a folder of the user's files",
            &["mine", "folder of other files"],
            |c| {
                c.write("mine/thesis.tex", "the user's");
                args(&[
                    "train",
                    "--data",
                    &s(&c.shared.dataset),
                    "--preset",
                    "smoke",
                    "--steps",
                    "2",
                    "--out",
                    &c.at("mine"),
                    "--device",
                    "cpu",
                ])
            },
        ),
        case(
            "train: --subject-side 1e30",
            &["--subject-side", "1e30", "out of range"],
            |c| {
                args(&[
                    "train",
                    "--data",
                    &s(&c.shared.dataset),
                    "--preset",
                    "smoke",
                    "--out",
                    &c.at("new-run"),
                    "--subject-side",
                    "1e30",
                ])
            },
        ),
        case(
            "train: --cube-side 1e30",
            &["--cube-side", "1e30", "out of range"],
            |c| {
                args(&[
                    "train",
                    "--data",
                    &s(&c.shared.dataset),
                    "--preset",
                    "smoke",
                    "--out",
                    &c.at("new-run"),
                    "--cube-side",
                    "1e30",
                ])
            },
        ),
        case(
            "train: --cube-centre 1e30,0,0",
            &["--cube-centre", "1e30,0,0"],
            |c| {
                args(&[
                    "train",
                    "--data",
                    &s(&c.shared.dataset),
                    "--preset",
                    "smoke",
                    "--out",
                    &c.at("new-run"),
                    "--cube-centre",
                    "1e30,0,0",
                ])
            },
        ),
        case(
            "train: --rat7m-frame-step 0",
            &["--rat7m-frame-step", "out of range"],
            |c| {
                args(&[
                    "train",
                    "--data",
                    &s(&c.shared.dataset),
                    "--out",
                    &c.at("new-run"),
                    "--rat7m-frame-step",
                    "0",
                ])
            },
        ),
        case(
            "train: a dataset too short for a training pair (no folder is left)",
            &["no training pair"],
            |c| {
                c.ok(&common::small_synth(&c.at("short"), "3"));
                args(&[
                    "train",
                    "--data",
                    &c.at("short"),
                    "--preset",
                    "smoke",
                    "--out",
                    &c.at("new-run"),
                    "--device",
                    "cpu",
                ])
            },
        ),
        case(
            "train: a track numbered from frame 100",
            &["s01-d1.csv", "row 1 is frame 100", "numbered from 0"],
            train_on(|ds| write_track(ds, 100, |_| "0,0,30".into())),
        ),
        case(
            "data info: a track numbered from frame 100",
            &["s01-d1.csv", "row 1 is frame 100"],
            data_info(|ds| write_track(ds, 100, |_| "0,0,30".into())),
        ),
        case(
            "train: a track 100 m below the floor",
            &["s01-d1.csv", "frame 0", "times the rig's span"],
            train_on(|ds| write_track(ds, 0, |_| "0,0,-100000".into())),
        ),
        case(
            "data info: a track 100 m below the floor",
            &["s01-d1.csv", "times the rig's span"],
            data_info(|ds| write_track(ds, 0, |_| "0,0,-100000".into())),
        ),
        case(
            "train: a NaN track centre",
            &["s01-d1.csv", "frame 5", "not a finite point"],
            train_on(|ds| {
                write_track(ds, 0, |t| if t == 5 { "NaN,0,30" } else { "0,0,30" }.into())
            }),
        ),
        case(
            "train --resume: the tracks changed since the run started",
            &["run", "tracks changed", "s01-d1.csv is new"],
            |c| {
                let (ds, run) = c.run_on_copy();
                write_track(&ds, 0, |_| "0,0,30".into());
                args(&[
                    "train",
                    "--resume",
                    &s(&run),
                    "--steps",
                    "4",
                    "--device",
                    "cpu",
                ])
            },
        ),
        case(
            "label: --min-width 2147483648 (once a capacity overflow)",
            &["--min-width", "0..=4096"],
            |c| args(&["label", "--run", &s(&c.run()), "--min-width", "2147483648"]),
        ),
        case(
            "label: --min-width 70000 (once 14.7 GB a frame)",
            &["--min-width", "0..=4096"],
            |c| args(&["label", "--run", &s(&c.run()), "--min-width", "70000"]),
        ),
        case("label: --confident 2", &["--confident", "(0, 1]"], |c| {
            args(&["label", "--run", &s(&c.run()), "--confident", "2"])
        }),
        case(
            "label: --out a user's file",
            &["clip.mp4", "is a regular file, not a folder"],
            |c| {
                let clip = c.write("clip.mp4", "the user's video");
                args(&["label", "--run", &s(&c.run()), "--out", &clip])
            },
        ),
        case(
            "locate: a dataset where nothing moves",
            &["s01-d1", "no moving subject", "no track was written"],
            |c| args(&["locate", "--data", &s(&c.dataset())]),
        ),
        case(
            "locate: --out a user's file",
            &["tracks.csv", "is a regular file, not a folder"],
            |c| {
                let out = c.write("tracks.csv", "the user's");
                args(&["locate", "--data", &s(&c.dataset()), "--out", &out])
            },
        ),
        case(
            "locate: the tracks folder holds the user's files",
            &["bkind3d-locate", "folder of other files"],
            |c| {
                let ds = c.dataset();
                c.write("ds/bkind3d-locate/notes.txt", "the user's");
                args(&["locate", "--data", &s(&ds)])
            },
        ),
        case(
            "locate: --frame-step 0",
            &["--frame-step", "1..=10000"],
            |c| {
                args(&[
                    "locate",
                    "--data",
                    &s(&c.shared.dataset),
                    "--frame-step",
                    "0",
                ])
            },
        ),
        case(
            "synth --force: a folder of the user's files",
            &["mine", "folder of other files"],
            |c| {
                c.write("mine/thesis.tex", "the user's");
                args(&[
                    "synth",
                    "--frames",
                    "2",
                    "--size",
                    "16x16",
                    "--force",
                    "--out",
                    &c.at("mine"),
                ])
            },
        ),
        case(
            "synth --force: a dataset holding the subject tracks",
            &["ds", "did not write", "bkind3d-locate/s01-d1.csv"],
            |c| {
                let ds = c.dataset();
                write_track(&ds, 0, |_| "0,0,30".into());
                args(&[
                    "synth",
                    "--frames",
                    "2",
                    "--size",
                    "16x16",
                    "--force",
                    "--out",
                    &s(&ds),
                ])
            },
        ),
        case(
            "calib convert: the output is a symbolic link",
            &["converted.toml", "symbolic link"],
            |c| {
                let input = c.write("rig/calibration.toml", CALIBRATION);
                let mine = c.write("mine.toml", "the user's");
                let link = c.dir.join("converted.toml");
                std::os::unix::fs::symlink(&mine, &link).unwrap();
                args(&["calib", "convert", &input, &s(&link)])
            },
        ),
    ]
}

#[test]
fn every_bad_input_is_refused_cleanly_and_changes_nothing() {
    let scratch = tempfile::tempdir().unwrap();
    let shared = make_shared(&scratch.path().join("shared"));
    let cases = cases();
    let shared_before = (hash_tree(&shared.dataset), hash_tree(&shared.run));
    let next = AtomicUsize::new(0);
    let failures = Mutex::new(Vec::new());
    let skipped = Mutex::new(Vec::new());
    let started = Instant::now();
    std::thread::scope(|scope| {
        for _ in 0..3 {
            scope.spawn(|| loop {
                let index = next.fetch_add(1, Ordering::SeqCst);
                let Some(case) = cases.get(index) else { break };
                let dir = scratch.path().join(format!("case-{index:03}"));
                std::fs::create_dir_all(&dir).unwrap();
                let ctx = Ctx {
                    dir: dir.clone(),
                    shared: &shared,
                };
                let Some(arguments) = (case.make)(&ctx) else {
                    skipped.lock().unwrap().push(case.name);
                    continue;
                };
                let before = hash_tree(&dir);
                let problems = check(case, &dir, &shared, &arguments, &before);
                if !problems.is_empty() {
                    failures.lock().unwrap().push(format!(
                        "{} ({:?}):\n    {}",
                        case.name,
                        arguments,
                        problems.join("\n    ")
                    ));
                }
            });
        }
    });
    let mut failures = failures.into_inner().unwrap();
    let shared_after = (hash_tree(&shared.dataset), hash_tree(&shared.run));
    for (what, before, after) in [
        ("the shared dataset", &shared_before.0, &shared_after.0),
        ("the shared run", &shared_before.1, &shared_after.1),
    ] {
        let changed = changes(before, after);
        if !changed.is_empty() {
            failures.push(format!("{what} changed: {changed:?}"));
        }
    }
    let skipped = skipped.into_inner().unwrap();
    eprintln!(
        "{} bad inputs tried ({} skipped: {skipped:?}) in {:.1} s, {} failed",
        cases.len() - skipped.len(),
        skipped.len(),
        started.elapsed().as_secs_f64(),
        failures.len()
    );
    assert!(
        cases.len() - skipped.len() >= 60,
        "the suite must try at least 60 inputs"
    );
    assert!(
        failures.is_empty(),
        "{} of {} cases failed:\n{}",
        failures.len(),
        cases.len(),
        failures.join("\n")
    );
}

/// Runs one case; what is wrong with how it ended (empty when all is well).
fn check(
    case: &Case,
    dir: &Path,
    shared: &Shared,
    arguments: &[String],
    before: &BTreeMap<PathBuf, u64>,
) -> Vec<String> {
    let mut problems = Vec::new();
    let (code, text) = match run(dir, shared, arguments) {
        Ok(result) => result,
        Err(hang) => return vec![hang],
    };
    match code {
        None => problems.push("killed by a signal (a crash)".into()),
        Some(0) => problems.push("exit status 0 for a bad input".into()),
        Some(code @ (101 | 134 | 139)) => {
            problems.push(format!("exit status {code}: a panic or crash"))
        }
        Some(_) => {}
    }
    if text.contains("panicked") || text.contains("RUST_BACKTRACE") {
        problems.push("a panic message".into());
    }
    for expected in case.expect {
        if !text.contains(expected) {
            problems.push(format!("the message does not say {expected:?}"));
        }
    }
    if std::env::var_os("BKIND3D_FAULTS_VERBOSE").is_some() {
        let last = text.lines().rfind(|l| l.contains("error")).unwrap_or("");
        eprintln!("[{}] exit {code:?}: {last}", case.name);
    }
    let after = hash_tree(dir);
    let changed = changes(before, &after);
    if !changed.is_empty() {
        problems.push(format!("outputs changed: {changed:?}"));
    }
    if !problems.is_empty() {
        problems.push(format!("output:\n{}", text.trim_end()));
    }
    problems
}

//! Shared by the command-line tests that run the real binary in a folder of their own.

#![allow(dead_code)]

use std::ffi::OsStr;
use std::path::Path;
use std::process::{Command, Output, Stdio};

/// The command `bkind3d arguments` with its frame store in `frames`, run from `dir` (else
/// from the test's folder), reading nothing from standard input.
pub fn command(arguments: &[impl AsRef<OsStr>], frames: &Path, dir: Option<&Path>) -> Command {
    let mut command = Command::new(env!("CARGO_BIN_EXE_bkind3d"));
    command
        .args(arguments)
        .env("BKIND3D_FRAME_STORE", frames)
        .stdin(Stdio::null());
    if let Some(dir) = dir {
        command.current_dir(dir);
    }
    command
}

/// Runs `bkind3d arguments` as [`command`] makes it; it must succeed.
pub fn ok(arguments: &[impl AsRef<OsStr>], frames: &Path, dir: Option<&Path>) {
    let output = command(arguments, frames, dir)
        .output()
        .expect("run bkind3d");
    let shown: Vec<_> = arguments.iter().map(|a| a.as_ref()).collect();
    assert!(
        output.status.success(),
        "{shown:?}: {}{}",
        String::from_utf8_lossy(&output.stdout),
        String::from_utf8_lossy(&output.stderr)
    );
}

/// Runs `bkind3d args` in `dir`, with its frame store inside `dir`.
pub fn bkind3d(args: &[&str], dir: &Path) -> Output {
    command(args, &dir.join("frame-store"), Some(dir))
        .output()
        .expect("run bkind3d")
}

/// `path` as a command-line argument.
pub fn s(path: &Path) -> String {
    path.display().to_string()
}

/// The arguments of a `smoke` training of `steps` steps on `data` into the new run `out`, on
/// the CPU, then `extra`.
pub fn train_args(data: &Path, out: &Path, steps: u64, extra: &[&str]) -> Vec<String> {
    let mut arguments: Vec<String> = [
        "train",
        "--data",
        &s(data),
        "--preset",
        "smoke",
        "--steps",
        &steps.to_string(),
        "--out",
        &s(out),
        "--device",
        "cpu",
    ]
    .map(String::from)
    .to_vec();
    arguments.extend(extra.iter().map(|a| a.to_string()));
    arguments
}

/// The standard output of a command that must succeed.
pub fn succeed(args: &[&str], dir: &Path) -> String {
    let output = bkind3d(args, dir);
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(output.status.success(), "{args:?} failed:\n{stderr}");
    String::from_utf8_lossy(&output.stdout).into_owned()
}

/// The error message of a command that must fail.
pub fn fail(args: &[&str], dir: &Path) -> String {
    let output = bkind3d(args, dir);
    let stderr = String::from_utf8_lossy(&output.stderr).into_owned();
    assert!(!output.status.success(), "{args:?} should fail:\n{stderr}");
    stderr
}

/// The `synth` arguments of a small clean dataset at `out`: 2 sessions of `frames` frames
/// from 2 cameras, 32x32 PNGs.
pub fn small_synth<'a>(out: &'a str, frames: &'a str) -> [&'a str; 14] {
    synth_sized(out, frames, "32x32")
}

/// [`small_synth`] with frames of `size` (`WxH`).
pub fn synth_sized<'a>(out: &'a str, frames: &'a str, size: &'a str) -> [&'a str; 14] {
    synth_of(out, frames, "2", size)
}

/// [`synth_sized`] with `cameras` cameras.
pub fn synth_of<'a>(
    out: &'a str,
    frames: &'a str,
    cameras: &'a str,
    size: &'a str,
) -> [&'a str; 14] {
    [
        "synth",
        "--sessions",
        "2",
        "--frames",
        frames,
        "--cameras",
        cameras,
        "--size",
        size,
        "--output",
        "png",
        "--clean",
        "--out",
        out,
    ]
}

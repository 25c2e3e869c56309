//! Shared by the command-line tests that run the real binary in a folder of their own.

#![allow(dead_code)]

use std::path::Path;
use std::process::{Command, Output};

/// Runs `bkind3d args` in `dir`, with its frame store inside `dir`.
pub fn bkind3d(args: &[&str], dir: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_bkind3d"))
        .args(args)
        .current_dir(dir)
        .env("BKIND3D_FRAME_STORE", dir.join("frame-store"))
        .output()
        .expect("run bkind3d")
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
    [
        "synth",
        "--sessions",
        "2",
        "--frames",
        frames,
        "--cameras",
        "2",
        "--size",
        "32x32",
        "--output",
        "png",
        "--clean",
        "--out",
        out,
    ]
}

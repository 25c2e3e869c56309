//! With the `cuda` feature, force-links libtorch_cuda: the linker's --as-needed would drop it
//! (no symbol is referenced directly) and `tch::Cuda::is_available()` would then be false.
//! Records libtorch's folder (`$LIBTORCH/lib`, as `scripts/env.sh` sets it) as the binary's
//! run-time search path, so that an installed `bkind3d` finds libtorch without
//! `LD_LIBRARY_PATH`. In a git checkout, records the commit the binary is built from (`BKIND3D_COMMIT`, which
//! `bkind3d experiment` writes into its results), marked `-dirty` when tracked files differ
//! from it.
fn main() {
    println!("cargo:rerun-if-env-changed=CARGO_FEATURE_CUDA");
    if std::env::var_os("CARGO_FEATURE_CUDA").is_some() {
        println!("cargo:rustc-link-arg-bins=-Wl,--no-as-needed,-ltorch_cuda,--as-needed");
    }
    println!("cargo:rerun-if-env-changed=LIBTORCH");
    if let Some(libtorch) = std::env::var_os("LIBTORCH") {
        let lib = std::path::Path::new(&libtorch).join("lib");
        println!("cargo:rustc-link-arg-bins=-Wl,-rpath,{}", lib.display());
    }
    record_commit();
}

/// Sets `BKIND3D_COMMIT` to the checkout's HEAD, with `-dirty` appended when a tracked file
/// differs from it, and has the build script run again when HEAD or the branch it names
/// moves or a file of the workspace changes (nothing outside a git checkout).
fn record_commit() {
    let git = |args: &[&str]| -> Option<String> {
        let output = std::process::Command::new("git").args(args).output().ok()?;
        let text = String::from_utf8_lossy(&output.stdout).trim().to_string();
        (output.status.success() && !text.is_empty()).then_some(text)
    };
    let Some(head) = git(&["rev-parse", "HEAD"]) else {
        return;
    };
    // Empty output (a clean tree) and a failed call both read as clean.
    let dirty = git(&["status", "--porcelain", "--untracked-files=no"]).is_some();
    let suffix = if dirty { "-dirty" } else { "" };
    println!("cargo:rustc-env=BKIND3D_COMMIT={head}{suffix}");
    if let Some(top) = git(&["rev-parse", "--show-toplevel"]) {
        for tracked in ["crates", "Cargo.toml", "Cargo.lock"] {
            println!("cargo:rerun-if-changed={top}/{tracked}");
        }
    }
    let branch = git(&["symbolic-ref", "-q", "HEAD"]);
    for name in ["HEAD", "packed-refs"].into_iter().chain(branch.as_deref()) {
        // Only files that exist: a missing one would make cargo run this script every build.
        if let Some(path) = git(&["rev-parse", "--git-path", name]) {
            if std::path::Path::new(&path).exists() {
                println!("cargo:rerun-if-changed={path}");
            }
        }
    }
}

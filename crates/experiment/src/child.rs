//! The runner's child processes: each started with its log as standard output and error, in
//! a process group of its own (on Linux, sent SIGTERM should the runner die first), and sent
//! one SIGTERM when the stop flag is raised.

use std::ffi::OsString;
use std::fs::File;
use std::path::Path;
use std::process::{Command, ExitStatus, Stdio};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

/// How often a running child is checked on.
const POLL: Duration = Duration::from_millis(50);

/// The log file at `path` (truncated unless `append`), opened twice (standard output and
/// error), its first line the command.
pub fn open_log(path: &Path, append: bool, command: &str) -> std::io::Result<(File, File)> {
    use std::io::Write;
    let mut file = std::fs::OpenOptions::new()
        .create(true)
        .append(append)
        .write(true)
        .truncate(!append)
        .open(path)?;
    writeln!(file, "$ {command}")?;
    Ok((file.try_clone()?, file))
}

/// How a child process ended.
pub enum ChildEnd {
    /// Status 0.
    Success,
    /// It was sent SIGTERM on the stop flag and did not end well.
    Stopped,
    /// Another status.
    Failed(ExitStatus),
}

/// Runs `program args` to its end, its intra-op threads held to `threads` when given; on the
/// stop flag, sends it one SIGTERM.
pub fn run_child(
    program: &Path,
    args: &[OsString],
    threads: Option<usize>,
    stdout: File,
    stderr: File,
    stop: &AtomicBool,
) -> std::io::Result<ChildEnd> {
    let mut command = Command::new(program);
    command
        .args(args)
        .stdin(Stdio::null())
        .stdout(stdout)
        .stderr(stderr);
    if let Some(threads) = threads {
        // libtorch (OpenMP) and rayon read these when they start; `train --threads` sets
        // libtorch's count again itself.
        command
            .env("OMP_NUM_THREADS", threads.to_string())
            .env("RAYON_NUM_THREADS", threads.to_string());
    }
    isolate(&mut command);
    let mut child = command.spawn()?;
    let mut signalled = false;
    loop {
        if let Some(status) = child.try_wait()? {
            return Ok(match (status.success(), signalled) {
                (true, _) => ChildEnd::Success,
                (false, true) => ChildEnd::Stopped,
                (false, false) => ChildEnd::Failed(status),
            });
        }
        if !signalled && stop.load(Ordering::SeqCst) {
            terminate(child.id());
            signalled = true;
        }
        std::thread::sleep(POLL);
    }
}

/// Puts the child in a process group of its own and, on Linux, asks for SIGTERM should the
/// runner die first.
#[cfg(unix)]
fn isolate(command: &mut Command) {
    use std::os::unix::process::CommandExt;
    command.process_group(0);
    #[cfg(target_os = "linux")]
    // SAFETY: the hook runs in the child between fork and exec and only calls prctl, which
    // is async-signal-safe and touches the child's own state.
    unsafe {
        command.pre_exec(|| {
            libc::prctl(libc::PR_SET_PDEATHSIG, libc::SIGTERM);
            Ok(())
        });
    }
}

#[cfg(not(unix))]
fn isolate(_command: &mut Command) {}

/// Sends SIGTERM to the child `pid` (not yet reaped, so the id is still its own).
#[cfg(unix)]
fn terminate(pid: u32) {
    if let Ok(pid) = libc::pid_t::try_from(pid) {
        // SAFETY: kill only sends a signal, to a child of this process.
        unsafe { libc::kill(pid, libc::SIGTERM) };
    }
}

#[cfg(not(unix))]
fn terminate(_pid: u32) {}

//! Facts about this process for the benchmarks: resident memory (now and peak, with a
//! reset) and CPU time, from Linux `/proc/self`; giving freed tensor memory back; and the
//! OpenMP wait policy that keeps a shared machine from slowing libtorch down 5x.

/// Set in the environment of a process [`use_passive_openmp_wait`] re-executed.
pub const PASSIVE_OPENMP_MARKER: &str = "BKIND3D_OPENMP_PASSIVE";

/// The environment that [`use_passive_openmp_wait`] adds, or `None` when the process must
/// run as it is: the user chose a policy (`OMP_WAIT_POLICY`, `GOMP_SPINCOUNT`), or this is
/// already the re-executed process.
pub fn passive_openmp_environment(
    get: impl Fn(&str) -> Option<std::ffi::OsString>,
) -> Option<[(&'static str, &'static str); 2]> {
    let chosen = ["OMP_WAIT_POLICY", "GOMP_SPINCOUNT", PASSIVE_OPENMP_MARKER]
        .iter()
        .any(|key| get(key).is_some());
    (!chosen).then_some([("OMP_WAIT_POLICY", "PASSIVE"), (PASSIVE_OPENMP_MARKER, "1")])
}

/// libtorch's OpenMP runtime (GNU libgomp, bundled with the PyPI wheel, also driving MKL
/// and oneDNN) lets a thread that has finished its share of a parallel region spin for
/// 300,000 iterations before sleeping. On a machine where another job runs, the spinning
/// threads take the cores the other job's threads (and this process's own late thread, which
/// the region waits for) need: measured on this 2-core machine with two other 2-thread
/// trainings running, `bkind3d bench --preset cpu-small` took 6.7-8.9 s per step by default
/// and 1.5-2.0 s with `OMP_WAIT_POLICY=PASSIVE` (threads sleep at once), inference 2-9
/// against 42-89 frame sets per second. libgomp reads its environment when the library
/// loads, before `main`, so the policy cannot be set from inside the process: this
/// re-executes the current program with `OMP_WAIT_POLICY=PASSIVE` (and a marker) when
/// neither it nor `GOMP_SPINCOUNT` is set, and returns when it did not re-execute (already
/// done, the user chose a policy, or the re-execution failed: then it runs unchanged).
/// Call it first in `main`, before anything reads the arguments.
pub fn use_passive_openmp_wait() {
    #[cfg(unix)]
    {
        use std::os::unix::process::CommandExt;
        let Some(environment) = passive_openmp_environment(|key| std::env::var_os(key)) else {
            return;
        };
        let Ok(program) = std::env::current_exe() else {
            return;
        };
        let mut args = std::env::args_os();
        let mut command = std::process::Command::new(program);
        if let Some(name) = args.next() {
            command.arg0(name);
        }
        // `exec` only returns on failure; the process then goes on as it is.
        let _ = command.args(args).envs(environment).exec();
    }
}

/// glibc serves blocks below its mmap threshold from heaps it seldom shrinks, and raises
/// that threshold (up to 32 MiB) whenever a large block is freed, so one step's freed
/// activations stay resident into the next and fragment. A fixed threshold maps every
/// activation-sized block on its own and returns it on free. Measured on CPU: the paper
/// preset's step (then with a 32-channel V2V front) peaked at 6.1 GiB by default and at
/// 5.0 GiB with a 256 KiB threshold, but 256 KiB made cpu-small's steps 1.7x slower from
/// the page faults of re-mapping its many mid-sized blocks; 4 MiB keeps cpu-small at its
/// default speed (0.21 s/step) and the paper preset (16-channel front, no recompute) at
/// 5.2 GiB.
pub fn return_freed_memory_to_os() {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    // SAFETY: mallopt only changes an allocator parameter.
    unsafe {
        libc::mallopt(libc::M_MMAP_THRESHOLD, 4 << 20);
    }
}

/// Peak resident memory of the process in MiB since start or the last [`reset_peak`].
pub fn peak_resident_mib() -> Option<f64> {
    status_mib("VmHWM")
}

/// Current resident memory of the process in MiB.
pub fn resident_mib() -> Option<f64> {
    status_mib("VmRSS")
}

/// Starts a new peak measurement (Linux `clear_refs` 5); false where unsupported.
pub fn reset_peak() -> bool {
    std::fs::write("/proc/self/clear_refs", "5").is_ok()
}

/// User + system CPU seconds of the process so far (all threads).
pub fn cpu_seconds() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/self/stat").ok()?;
    // After the ")" that closes the command name, fields start at 3 (state); utime and
    // stime are fields 14 and 15, in clock ticks of 1/100 s.
    let fields: Vec<&str> = stat.rsplit(')').next()?.split_whitespace().collect();
    let ticks = |i: usize| fields.get(i)?.parse::<f64>().ok();
    Some((ticks(11)? + ticks(12)?) / 100.0)
}

fn status_mib(key: &str) -> Option<f64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with(key))?;
    let kib: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib / 1024.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn passive_openmp_is_added_only_where_nobody_chose_a_policy() {
        let none = |_: &str| None;
        let added = passive_openmp_environment(none).unwrap();
        assert!(added.contains(&("OMP_WAIT_POLICY", "PASSIVE")));
        for key in ["OMP_WAIT_POLICY", "GOMP_SPINCOUNT", PASSIVE_OPENMP_MARKER] {
            let set = |k: &str| (k == key).then(|| std::ffi::OsString::from("1"));
            assert!(passive_openmp_environment(set).is_none(), "{key}");
        }
    }

    #[test]
    fn peak_follows_a_large_allocation_and_resets() {
        if !reset_peak() {
            return;
        }
        let before = peak_resident_mib().unwrap();
        let block = vec![1u8; 256 << 20];
        let peak = peak_resident_mib().unwrap();
        assert!(peak - before > 200.0, "{before} -> {peak}");
        drop(block);
        assert!(reset_peak());
        assert!(peak_resident_mib().unwrap() < peak - 200.0);
        assert!(resident_mib().unwrap() <= peak_resident_mib().unwrap() + 1.0);
    }

    #[test]
    fn cpu_time_grows_with_work() {
        let Some(start) = cpu_seconds() else {
            return;
        };
        // Work until the process has used 0.05 s of CPU: on a busy machine that takes more
        // wall time, never forever (the clock only bounds a broken counter).
        let mut x = 0u64;
        let began = std::time::Instant::now();
        let mut used = 0.0;
        while used < 0.05 && began.elapsed().as_secs() < 60 {
            for _ in 0..100_000 {
                x = x.wrapping_mul(6364136223846793005).wrapping_add(1);
            }
            used = cpu_seconds().unwrap() - start;
        }
        std::hint::black_box(x);
        assert!(used >= 0.05, "{used} s of CPU after a minute of work");
    }
}

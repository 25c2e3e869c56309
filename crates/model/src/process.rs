//! The process that runs libtorch: the runtime settings that keep a training step out of the
//! kernel, which every program linking this crate applies first in `main` (the OpenMP wait
//! policy that keeps a shared machine from slowing libtorch down 5x, huge pages and heap
//! trimming for glibc's allocator); and facts the benchmarks measure: resident memory (now
//! and peak, with a reset) and CPU time, from Linux `/proc/self`.

/// Set in the environment of a process [`reexecute_with_runtime_settings`] re-executed.
pub const REEXECUTED_MARKER: &str = "BKIND3D_RUNTIME_SETTINGS";

/// The glibc tunable that makes malloc ask for transparent huge pages.
const HUGE_PAGES_TUNABLE: &str = "glibc.malloc.hugetlb=1";

/// The environment that [`reexecute_with_runtime_settings`] adds, or `None` when the process
/// must run as it is: this is already the re-executed process, or the user chose both
/// settings (an OpenMP policy with `OMP_WAIT_POLICY` or `GOMP_SPINCOUNT`, and malloc's huge
/// pages in `GLIBC_TUNABLES`, whose other tunables are kept).
pub fn runtime_environment(
    get: impl Fn(&str) -> Option<std::ffi::OsString>,
) -> Option<Vec<(&'static str, std::ffi::OsString)>> {
    if get(REEXECUTED_MARKER).is_some() {
        return None;
    }
    let mut added = Vec::new();
    if get("OMP_WAIT_POLICY").is_none() && get("GOMP_SPINCOUNT").is_none() {
        added.push(("OMP_WAIT_POLICY", "PASSIVE".into()));
    }
    let tunables = get("GLIBC_TUNABLES").unwrap_or_default();
    if !tunables.to_string_lossy().contains("glibc.malloc.hugetlb") {
        let mut value = tunables;
        if !value.is_empty() {
            value.push(":");
        }
        value.push(HUGE_PAGES_TUNABLE);
        added.push(("GLIBC_TUNABLES", value));
    }
    if added.is_empty() {
        return None;
    }
    added.push((REEXECUTED_MARKER, "1".into()));
    Some(added)
}

/// Two settings that libraries read from the environment when they load, before `main`, so
/// that they cannot be set from inside the process: this re-executes the current program
/// with them (and a marker) where the user has not chosen them, and returns when it did not
/// re-execute (already done, the user chose both, or the re-execution failed: then it runs
/// unchanged). Call it first in `main`, before anything reads the arguments.
///
/// - `OMP_WAIT_POLICY=PASSIVE`. libtorch's OpenMP runtime (GNU libgomp, bundled with the
///   PyPI wheel, also driving MKL and oneDNN) lets a thread that has finished its share of a
///   parallel region spin for 300,000 iterations before sleeping. On a machine where another
///   job runs, the spinning threads take the cores the other job's threads (and this
///   process's own late thread, which the region waits for) need: measured on this 2-core
///   machine with two other 2-thread trainings running, `bkind3d bench --preset cpu-small`
///   took 6.7-8.9 s per step by default and 1.5-2.0 s with `OMP_WAIT_POLICY=PASSIVE`
///   (threads sleep at once), inference 2-9 against 42-89 frame sets per second.
/// - `GLIBC_TUNABLES=glibc.malloc.hugetlb=1`: malloc asks for transparent huge pages
///   (`madvise`; where the kernel's THP mode is `madvise`, as on this machine, nothing else
///   gets them), so the activations that every step maps afresh fault in 2 MiB pages
///   instead of 4 KiB ones. Measured with `bkind3d bench --threads 2` on this machine on
///   2026-12-24: the `paper` preset at 128 px took 12.2 M page faults and 47 s of system
///   time over its run by default, 1.9 M and 17 s with huge pages; see the README for the
///   step times.
pub fn reexecute_with_runtime_settings() {
    #[cfg(unix)]
    {
        use std::os::unix::process::CommandExt;
        let Some(environment) = runtime_environment(|key| std::env::var_os(key)) else {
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
/// default speed and the paper preset (16-channel front, no recompute) at 5.2 GiB.
///
/// Fixing the mmap threshold also leaves glibc's trim threshold at 128 KiB: whatever a step
/// freed at the top of a heap went back to the kernel and was faulted in again by the next
/// step (cpu-small: 2.2 M page faults and 7.5 s of system time in 22 steps; 0.63 M and
/// 4.2 s with malloc's huge pages on). Keeping up to 256 MiB free at a heap's top (and
/// growing it 32 MiB at a time), with huge pages on, took that to 0.1 M faults and 0.7 s,
/// for 35 MiB more resident memory than huge pages alone (`bkind3d bench --preset cpu-small
/// --threads 2`, 2026-12-24).
pub fn set_allocator_thresholds() {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    // SAFETY: mallopt only changes allocator parameters.
    unsafe {
        libc::mallopt(libc::M_MMAP_THRESHOLD, 4 << 20);
        libc::mallopt(libc::M_TRIM_THRESHOLD, 256 << 20);
        libc::mallopt(libc::M_TOP_PAD, 32 << 20);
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

    /// The environment `runtime_environment` adds, given the variables that are set.
    fn added(set: &[(&str, &str)]) -> Option<Vec<(&'static str, String)>> {
        let get = |key: &str| {
            set.iter()
                .find(|(k, _)| *k == key)
                .map(|(_, v)| std::ffi::OsString::from(v))
        };
        runtime_environment(get).map(|vars| {
            vars.into_iter()
                .map(|(k, v)| (k, v.to_string_lossy().into_owned()))
                .collect()
        })
    }

    #[test]
    fn each_setting_is_added_only_where_nobody_chose_it() {
        let all = added(&[]).unwrap();
        assert!(all.contains(&("OMP_WAIT_POLICY", "PASSIVE".into())));
        assert!(all.contains(&("GLIBC_TUNABLES", HUGE_PAGES_TUNABLE.into())));
        assert!(all.contains(&(REEXECUTED_MARKER, "1".into())));
        for policy in ["OMP_WAIT_POLICY", "GOMP_SPINCOUNT"] {
            let vars = added(&[(policy, "ACTIVE")]).unwrap();
            assert!(
                vars.iter().all(|(k, _)| *k != "OMP_WAIT_POLICY"),
                "{policy}"
            );
            assert!(vars.iter().any(|(k, _)| *k == "GLIBC_TUNABLES"), "{policy}");
        }
        let kept = added(&[("GLIBC_TUNABLES", "glibc.malloc.arena_max=2")]).unwrap();
        assert!(kept.contains(&(
            "GLIBC_TUNABLES",
            format!("glibc.malloc.arena_max=2:{HUGE_PAGES_TUNABLE}")
        )));
        let chosen = [
            ("OMP_WAIT_POLICY", "ACTIVE"),
            ("GLIBC_TUNABLES", "glibc.malloc.hugetlb=0"),
        ];
        assert_eq!(added(&chosen), None);
        assert_eq!(added(&[(REEXECUTED_MARKER, "1")]), None);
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

//! Facts about this process for the benchmarks: resident memory (now and peak, with a
//! reset) and CPU time, from Linux `/proc/self`; and giving freed tensor memory back.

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
        let mut x = 0u64;
        let began = std::time::Instant::now();
        while began.elapsed().as_secs_f64() < 0.3 {
            x = x.wrapping_mul(6364136223846793005).wrapping_add(1);
        }
        std::hint::black_box(x);
        assert!(cpu_seconds().unwrap() - start >= 0.2);
    }
}

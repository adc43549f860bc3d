//! The CPU time of the calling thread (`CLOCK_THREAD_CPUTIME_ID`): what a run costs on a
//! machine shared with other jobs, where wall time also counts the time the thread waited for a
//! core. Both libraries run single-threaded, so this is all of their work.

/// A started thread-CPU-time clock, used like [`std::time::Instant`].
#[derive(Clone, Copy, Debug)]
pub struct CpuClock(f64);

fn thread_cpu_seconds() -> f64 {
    let mut ts = libc::timespec { tv_sec: 0, tv_nsec: 0 };
    // SAFETY: `ts` is a valid, writable timespec; the clock id is a constant POSIX clock.
    let rc = unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut ts) };
    assert_eq!(rc, 0, "CLOCK_THREAD_CPUTIME_ID is supported on Linux");
    ts.tv_sec as f64 + 1e-9 * ts.tv_nsec as f64
}

impl CpuClock {
    /// Starts the clock.
    pub fn now() -> Self {
        Self(thread_cpu_seconds())
    }

    /// CPU seconds of this thread since [`CpuClock::now`].
    pub fn elapsed(&self) -> f64 {
        thread_cpu_seconds() - self.0
    }
}

//! The clocks every figure is read from: the calling thread's and the process's CPU time, the
//! minimum over repeats, and the fixed reference computation that every time-like figure is
//! divided by.

use std::time::{Duration, Instant};

use super::Effort;

/// The fixed reference computation: a scalar loop of the same kind of work as the line model
/// (square root, division, multiply-add over a small array), 2^16 element-updates. Its time
/// tracks the machine's speed and current load; the figures are divided by it.
pub fn reference_kernel() -> f64 {
    let mut a = [0.0f64; 64];
    for (i, v) in a.iter_mut().enumerate() {
        *v = 1.0 + i as f64 * 0.01;
    }
    let a = std::hint::black_box(a);
    let mut acc = 0.0;
    let mut x = a;
    for _ in 0..1024 {
        for v in x.iter_mut() {
            let r = (*v * *v + 1.0).sqrt();
            *v = 1.0 + (*v - 1.0) * 0.5 + 0.25 / r;
            acc += *v;
        }
        x = std::hint::black_box(x);
    }
    acc
}

/// CPU time consumed so far by the calling thread (wall time where there is no such clock).
pub fn thread_cpu_time() -> Duration {
    #[cfg(unix)]
    {
        let mut ts = libc::timespec {
            tv_sec: 0,
            tv_nsec: 0,
        };
        // SAFETY: clock_gettime writes one timespec through a valid pointer.
        if unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut ts) } == 0 {
            return Duration::new(ts.tv_sec as u64, ts.tv_nsec as u32);
        }
    }
    static START: std::sync::OnceLock<Instant> = std::sync::OnceLock::new();
    START.get_or_init(Instant::now).elapsed()
}

/// Minimum thread-CPU time of `f` over `repeats` calls.
pub(crate) fn min_time<F: FnMut()>(repeats: usize, mut f: F) -> Duration {
    let mut best = Duration::MAX;
    for _ in 0..repeats.max(1) {
        let t0 = thread_cpu_time();
        f();
        best = best.min(thread_cpu_time().saturating_sub(t0));
    }
    best
}

/// Seconds of one reference computation (minimum over repeats).
pub fn reference_s(e: Effort) -> f64 {
    min_time(e.repeats(200, 1000), || {
        std::hint::black_box(reference_kernel());
    })
    .as_secs_f64()
}
/// CPU seconds used so far by the whole process (all threads).
pub fn process_cpu_s() -> f64 {
    #[cfg(unix)]
    {
        let mut ts = libc::timespec {
            tv_sec: 0,
            tv_nsec: 0,
        };
        // SAFETY: clock_gettime writes one timespec through a valid pointer.
        if unsafe { libc::clock_gettime(libc::CLOCK_PROCESS_CPUTIME_ID, &mut ts) } == 0 {
            return ts.tv_sec as f64 + ts.tv_nsec as f64 * 1e-9;
        }
    }
    f64::NAN
}

//! CPU seconds of the calling thread and of the whole process (Linux clocks): what each role
//! of a run burned, beside its wall time, in summary.json and `trgail bench train`.

/// CPU seconds the calling thread has used so far (NaN if the clock is unavailable).
pub fn thread_cpu_s() -> f64 {
    clock_s(libc::CLOCK_THREAD_CPUTIME_ID)
}

/// CPU seconds every thread of this process has used so far (NaN if unavailable).
pub fn process_cpu_s() -> f64 {
    clock_s(libc::CLOCK_PROCESS_CPUTIME_ID)
}

fn clock_s(id: libc::clockid_t) -> f64 {
    let mut ts = libc::timespec { tv_sec: 0, tv_nsec: 0 };
    // SAFETY: `ts` is a valid, writable timespec for the duration of the call.
    let rc = unsafe { libc::clock_gettime(id, &mut ts) };
    if rc != 0 {
        return f64::NAN;
    }
    ts.tv_sec as f64 + ts.tv_nsec as f64 * 1e-9
}

/// A thread's CPU clock and [counters](super::counters) from one point on: what a role's
/// summary reports of its own thread.
#[derive(Debug)]
pub struct ThreadStart {
    cpu_s: f64,
    counters: super::counters::ThreadCounters,
}

impl ThreadStart {
    /// Starts measuring the calling thread.
    pub fn now() -> Self {
        Self { cpu_s: thread_cpu_s(), counters: super::counters::ThreadCounters::start() }
    }

    /// CPU seconds and counts since [`ThreadStart::now`] (call it on the same thread).
    pub fn elapsed(&self) -> (f64, super::counters::ThreadCounts) {
        (thread_cpu_s() - self.cpu_s, self.counters.read())
    }

    /// Adds `cpu_s` and `counters` (since [`ThreadStart::now`], on this thread) to a summary
    /// when it is a JSON object.
    pub fn annotate(&self, mut summary: serde_json::Value) -> serde_json::Value {
        let (cpu_s, counts) = self.elapsed();
        if let Some(o) = summary.as_object_mut() {
            o.insert("cpu_s".into(), serde_json::json!(cpu_s));
            o.insert("counters".into(), counts.to_json());
        }
        summary
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_busy_thread_counts_its_own_cpu_and_the_process_counts_all() {
        let (t0, p0) = (thread_cpu_s(), process_cpu_s());
        // Spin until this thread's own clock shows 50 ms (not 50 ms of wall time: on a
        // loaded machine the thread gets only part of each core, and the count must not
        // depend on that); the wall-clock cap only stops a clock that never advances.
        let mut x = 0u64;
        let start = std::time::Instant::now();
        while thread_cpu_s() - t0 < 0.05 && start.elapsed().as_secs() < 30 {
            for _ in 0..10_000 {
                x = x.wrapping_mul(6364136223846793005).wrapping_add(1);
            }
        }
        std::hint::black_box(x);
        let (t, p) = (thread_cpu_s() - t0, process_cpu_s() - p0);
        assert!((0.05..1.0).contains(&t), "thread CPU {t} s after spinning for 50 ms of it");
        assert!(p >= t * 0.99, "{p} < {t}");
        // Sleeping costs no CPU.
        let t1 = thread_cpu_s();
        std::thread::sleep(std::time::Duration::from_millis(30));
        assert!(thread_cpu_s() - t1 < 0.01);
        let start = ThreadStart::now();
        let v = start.annotate(serde_json::json!({"a": 1}));
        assert!(v["cpu_s"].as_f64().unwrap() >= 0.0);
        assert!(v["counters"]["involuntary_switches"].is_u64(), "{v}");
        assert_eq!(start.annotate(serde_json::json!(3)), serde_json::json!(3));
    }
}

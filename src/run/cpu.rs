//! CPU seconds of the calling thread and of the whole process (Linux clocks): what each role
//! of a run burned, beside its wall time, in summary.json and `trgail bench train`; and the
//! machine's stolen CPU time (`/proc/stat`), which a benchmark on a shared VM must report.

pub use trgail_learner::{process_cpu_s, thread_cpu_s};

/// The whole machine's CPU time by state since boot, from the `cpu` line of `/proc/stat`
/// (clock ticks; `None` where it cannot be read).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MachineTicks {
    /// Every state together (user, nice, system, idle, iowait, irq, softirq, steal).
    pub total: u64,
    /// Time the hypervisor ran something else while this VM's CPUs wanted to run.
    pub steal: u64,
}

impl MachineTicks {
    /// Now.
    pub fn now() -> Option<MachineTicks> {
        Self::parse(&std::fs::read_to_string("/proc/stat").ok()?)
    }

    /// The `cpu` line of a `/proc/stat` text.
    pub fn parse(stat: &str) -> Option<MachineTicks> {
        let line = stat.lines().find(|l| l.starts_with("cpu "))?;
        let v: Vec<u64> = line.split_whitespace().skip(1).take(8).map(|x| x.parse().ok()).collect::<Option<_>>()?;
        (v.len() == 8).then(|| MachineTicks { total: v.iter().sum(), steal: v[7] })
    }

    /// The share of the machine's CPU time stolen between `self` and `later` (0–1; NaN if
    /// no time passed).
    pub fn steal_share(&self, later: &MachineTicks) -> f64 {
        let total = later.total.saturating_sub(self.total);
        if total == 0 {
            return f64::NAN;
        }
        later.steal.saturating_sub(self.steal) as f64 / total as f64
    }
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
    fn steal_is_the_eighth_state_of_the_cpu_line() {
        let before = MachineTicks::parse("cpu  100 0 20 500 1 0 2 7 0 0\ncpu0 50 0 10 250 0 0 1 3 0 0\n").unwrap();
        let after = MachineTicks::parse("cpu  160 0 30 520 1 0 2 17 0 0\n").unwrap();
        assert_eq!((before.total, before.steal), (630, 7));
        assert!((before.steal_share(&after) - 10.0 / 100.0).abs() < 1e-12);
        assert!(before.steal_share(&before).is_nan());
        assert_eq!(MachineTicks::parse("cpu0 1 2 3\n"), None);
        assert_eq!(MachineTicks::parse("cpu  1 2 x 4 5 6 7 8\n"), None);
        // This machine's, where there is one.
        if let Some(now) = MachineTicks::now() {
            assert!(now.total >= now.steal);
        }
    }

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

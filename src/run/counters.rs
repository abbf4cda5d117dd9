//! What one thread did between two points, beyond its CPU seconds: user-space instructions
//! and cycles from the CPU's hardware counters (Linux `perf_event_open`, counting mode, this
//! thread only, so it costs nothing per event), how often the scheduler switched it out and
//! how its CPU time split between user space and the kernel (`getrusage(RUSAGE_THREAD)`).
//! `trgail bench train` sets the actors' figures per env step against the pure-env loop's:
//! the same instructions in more cycles is the machine (cores shared with the learner,
//! caches refilled after a switch), more instructions is the code.
//!
//! Counters are optional: a VM without a virtual PMU, or `perf_event_paranoid` at 3, gives
//! `None` (the JSON says `null`), never an error.

use serde::{Deserialize, Serialize};
use serde_json::Value;

/// One thread's counts from [`ThreadCounters::start`] to now.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct ThreadCounts {
    /// Instructions retired in user space (`None`: no hardware counter here).
    pub instructions: Option<u64>,
    /// Core cycles in user space (`None`: no hardware counter here).
    pub cycles: Option<u64>,
    /// Times the scheduler took the CPU from the thread while it could still run.
    pub involuntary_switches: u64,
    /// Times the thread gave the CPU up itself (waiting on a lock, a channel, I/O).
    pub voluntary_switches: u64,
    /// CPU seconds in user space.
    pub user_s: f64,
    /// CPU seconds in the kernel on the thread's behalf (system calls, page faults, wake-ups).
    pub system_s: f64,
}

impl ThreadCounts {
    /// The counts as a JSON object (`null` for a counter that is not there).
    pub fn to_json(&self) -> Value {
        serde_json::to_value(self).unwrap_or(Value::Null)
    }

    /// The element-wise sum (a counter is `None` if it is missing from either side).
    pub fn plus(&self, other: &ThreadCounts) -> ThreadCounts {
        let add = |a: Option<u64>, b: Option<u64>| Some(a? + b?);
        ThreadCounts {
            instructions: add(self.instructions, other.instructions),
            cycles: add(self.cycles, other.cycles),
            involuntary_switches: self.involuntary_switches + other.involuntary_switches,
            voluntary_switches: self.voluntary_switches + other.voluntary_switches,
            user_s: self.user_s + other.user_s,
            system_s: self.system_s + other.system_s,
        }
    }

    /// The counts a role's summary carries (see [`ThreadCounts::to_json`]), read back;
    /// missing fields count 0 switches and no counters, and so does anything unreadable.
    pub fn from_json(v: &Value) -> ThreadCounts {
        ThreadCounts::deserialize(v).unwrap_or_default()
    }
}

/// The calling thread's counters, opened by [`ThreadCounters::start`]. Read them on the same
/// thread ([`ThreadCounters::read`]); the file descriptors close on drop.
#[derive(Debug)]
pub struct ThreadCounters {
    instructions: Option<Counter>,
    cycles: Option<Counter>,
    usage: Usage,
}

impl ThreadCounters {
    /// Starts counting on the calling thread.
    pub fn start() -> Self {
        Self { instructions: Counter::open(HW_INSTRUCTIONS), cycles: Counter::open(HW_CPU_CYCLES), usage: Usage::now() }
    }

    /// The counts since [`ThreadCounters::start`]. Call it on the thread that started them
    /// (the switch counts are the calling thread's).
    pub fn read(&self) -> ThreadCounts {
        let (now, then) = (Usage::now(), &self.usage);
        ThreadCounts {
            instructions: self.instructions.as_ref().and_then(Counter::read),
            cycles: self.cycles.as_ref().and_then(Counter::read),
            involuntary_switches: now.involuntary.saturating_sub(then.involuntary),
            voluntary_switches: now.voluntary.saturating_sub(then.voluntary),
            user_s: now.user_s - then.user_s,
            system_s: now.system_s - then.system_s,
        }
    }
}

/// The calling thread's resource usage so far (all zero if it cannot be read).
#[derive(Debug, Clone, Copy, Default)]
struct Usage {
    involuntary: u64,
    voluntary: u64,
    user_s: f64,
    system_s: f64,
}

impl Usage {
    fn now() -> Usage {
        // SAFETY: an all-zero rusage is a valid value of the plain C struct.
        let mut ru: libc::rusage = unsafe { std::mem::zeroed() };
        // SAFETY: `ru` is a valid, writable rusage for the duration of the call.
        if unsafe { libc::getrusage(libc::RUSAGE_THREAD, &mut ru) } != 0 {
            return Usage::default();
        }
        let s = |t: libc::timeval| t.tv_sec as f64 + t.tv_usec as f64 * 1e-6;
        Usage {
            involuntary: ru.ru_nivcsw.max(0) as u64,
            voluntary: ru.ru_nvcsw.max(0) as u64,
            user_s: s(ru.ru_utime),
            system_s: s(ru.ru_stime),
        }
    }
}

/// `PERF_COUNT_HW_CPU_CYCLES` and `PERF_COUNT_HW_INSTRUCTIONS` of `PERF_TYPE_HARDWARE`.
const HW_CPU_CYCLES: u64 = 0;
const HW_INSTRUCTIONS: u64 = 1;

/// The first 64 bytes of `struct perf_event_attr` (`PERF_ATTR_SIZE_VER0`: the kernel takes
/// the older, shorter layout and zero-fills the rest).
#[repr(C)]
struct PerfEventAttr {
    kind: u32,
    size: u32,
    config: u64,
    sample_period: u64,
    sample_type: u64,
    read_format: u64,
    /// Bit flags: 5 `exclude_kernel`, 6 `exclude_hv` (user space only, which an unprivileged
    /// process may count on its own threads).
    flags: u64,
    wakeup_events: u32,
    bp_type: u32,
    config1: u64,
}

/// One open hardware counter of the calling thread.
#[derive(Debug)]
struct Counter(libc::c_int);

impl Counter {
    fn open(config: u64) -> Option<Counter> {
        let attr = PerfEventAttr {
            kind: 0,
            size: std::mem::size_of::<PerfEventAttr>() as u32,
            config,
            sample_period: 0,
            sample_type: 0,
            read_format: 0,
            flags: (1 << 5) | (1 << 6),
            wakeup_events: 0,
            bp_type: 0,
            config1: 0,
        };
        const PERF_FLAG_FD_CLOEXEC: libc::c_ulong = 8;
        // SAFETY: `attr` is a valid perf_event_attr of the size it states, alive for the call;
        // pid 0 and cpu -1 mean this thread on any CPU; no group.
        let fd = unsafe { libc::syscall(libc::SYS_perf_event_open, &attr as *const PerfEventAttr, 0, -1, -1, PERF_FLAG_FD_CLOEXEC) };
        (fd >= 0).then(|| Counter(fd as libc::c_int))
    }

    fn read(&self) -> Option<u64> {
        let mut value = 0u64;
        // SAFETY: reading 8 bytes into a u64 owned here from a counter's open descriptor.
        let n = unsafe { libc::read(self.0, (&mut value as *mut u64).cast(), 8) };
        (n == 8).then_some(value)
    }
}

impl Drop for Counter {
    fn drop(&mut self) {
        // SAFETY: the descriptor is this counter's own and is closed once.
        unsafe { libc::close(self.0) };
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spin(n: u64) -> u64 {
        let mut x = 1u64;
        for _ in 0..n {
            x = std::hint::black_box(x.wrapping_mul(6364136223846793005).wrapping_add(1));
        }
        x
    }

    /// Where the CPU has counters, a loop of N iterations retires at least N instructions,
    /// and ten times the loop about ten times as many; a sleep is a voluntary switch.
    #[test]
    fn counts_this_threads_work_and_its_sleeps() {
        let c = ThreadCounters::start();
        std::hint::black_box(spin(1_000_000));
        let small = c.read();
        std::hint::black_box(spin(10_000_000));
        std::thread::sleep(std::time::Duration::from_millis(5));
        let big = c.read();
        assert!(big.voluntary_switches >= 1, "{big:?}");
        assert!(big.user_s > small.user_s && big.system_s >= 0.0, "{big:?}");
        match (small.instructions, big.instructions) {
            (Some(a), Some(b)) => {
                assert!(a >= 1_000_000, "{small:?}");
                let ratio = (b - a) as f64 / a as f64;
                assert!((8.0..12.0).contains(&ratio), "10× the loop took {ratio}× the instructions");
                assert!(big.cycles.is_some_and(|c| c > 0), "{big:?}");
            }
            (None, None) => eprintln!("no hardware counters on this machine: only the switch counts are checked"),
            other => panic!("one read gave a counter, the other none: {other:?}"),
        }
    }

    #[test]
    fn sums_and_the_json_round_trip() {
        let a = ThreadCounts { instructions: Some(5), cycles: None, involuntary_switches: 2, voluntary_switches: 3, user_s: 0.5, system_s: 0.25 };
        let b = ThreadCounts { instructions: Some(7), cycles: Some(1), involuntary_switches: 1, voluntary_switches: 0, user_s: 1.0, system_s: 0.5 };
        let s = a.plus(&b);
        assert_eq!(s, ThreadCounts { instructions: Some(12), cycles: None, involuntary_switches: 3, voluntary_switches: 3, user_s: 1.5, system_s: 0.75 });
        assert_eq!(ThreadCounts::from_json(&s.to_json()), s);
        assert_eq!(ThreadCounts::from_json(&serde_json::json!({})), ThreadCounts::default());
    }
}

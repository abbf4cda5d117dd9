//! The Linux CPU clocks a learner's profile (and a run's summary) reports beside wall time:
//! on a machine whose cores the actors share, a phase's wall seconds include the time the
//! scheduler gave the core to another thread; its CPU seconds do not.

use std::time::Instant;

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

/// A stopwatch on both clocks of the calling thread: each [`Lap::lap`] gives the wall and the
/// CPU seconds since the previous one (or the start).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Lap {
    wall: Instant,
    cpu: f64,
}

impl Lap {
    /// Starts both clocks now.
    pub(crate) fn start() -> Lap {
        Lap { wall: Instant::now(), cpu: thread_cpu_s() }
    }

    /// `(wall, cpu)` seconds since the last lap, and a new lap from now.
    pub(crate) fn lap(&mut self) -> (f64, f64) {
        let cpu = self.cpu_lap();
        (self.wall_lap(), cpu)
    }

    /// Wall seconds since the last wall lap, and a new one from now. Cheap (the vDSO
    /// clock); the thread's CPU clock is a system call (~0.3 µs here), too dear for every
    /// phase of every minibatch.
    pub(crate) fn wall_lap(&mut self) -> f64 {
        let now = Instant::now();
        let d = now.duration_since(self.wall).as_secs_f64();
        self.wall = now;
        d
    }

    /// CPU seconds since the last CPU lap, and a new one from now.
    pub(crate) fn cpu_lap(&mut self) -> f64 {
        let now = thread_cpu_s();
        let d = now - self.cpu;
        self.cpu = now;
        d
    }
}

/// Spins until the calling thread has used `seconds` of CPU, however loaded the machine (at
/// most 10 s of wall time): a lap's known CPU content in the tests.
#[cfg(test)]
pub(crate) fn busy_for_cpu_s(seconds: f64) {
    let (t, cpu0) = (Instant::now(), thread_cpu_s());
    let mut x = 0u64;
    while thread_cpu_s() - cpu0 < seconds && t.elapsed().as_secs() < 10 {
        x = std::hint::black_box(x.wrapping_mul(6364136223846793005).wrapping_add(1));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_busy_lap_counts_cpu_and_a_sleeping_one_only_wall() {
        let mut lap = Lap::start();
        busy_for_cpu_s(0.02);
        let (wall, cpu) = lap.lap();
        assert!(cpu >= 0.02 && cpu <= wall + 1e-3, "busy: wall {wall}, cpu {cpu}");
        std::thread::sleep(std::time::Duration::from_millis(30));
        assert!(lap.cpu_lap() < 0.01 && lap.wall_lap() >= 0.03, "asleep: the CPU clock ran");
    }
}

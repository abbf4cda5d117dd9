//! `Mailbox`: a one-item hand-off between two threads that spins briefly
//! before parking.
//!
//! A lockstep step of a small batch takes ~100–300 µs, and waking a parked
//! thread through the kernel costs tens of µs on a VM, so channel hand-offs
//! ate ~30% of the 2-thread rate. The waiter here spins for up to
//! [`SPIN`] (the peer is usually about to deliver) and only then parks, so an
//! idle worker costs no CPU.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Mutex, PoisonError};
use std::thread::Thread;
use std::time::{Duration, Instant};

/// How long a waiter spins before parking.
pub const SPIN: Duration = Duration::from_micros(200);

/// A single-slot mailbox. `put` never blocks; `take` waits for an item or
/// for the mailbox to be closed.
#[derive(Debug)]
pub struct Mailbox<T> {
    item: Mutex<Option<T>>,
    full: AtomicBool,
    closed: AtomicBool,
    waiter: Mutex<Option<Thread>>,
}

impl<T> Default for Mailbox<T> {
    fn default() -> Self {
        Mailbox {
            item: Mutex::new(None),
            full: AtomicBool::new(false),
            closed: AtomicBool::new(false),
            waiter: Mutex::new(None),
        }
    }
}

impl<T> Mailbox<T> {
    /// Deposits an item (replacing none: callers alternate put and take).
    pub fn put(&self, v: T) {
        *self.item.lock().unwrap_or_else(PoisonError::into_inner) = Some(v);
        self.full.store(true, Ordering::Release);
        self.wake();
    }

    /// Marks the mailbox closed: a waiting or later `take` on an empty box returns `None`.
    pub fn close(&self) {
        self.closed.store(true, Ordering::Release);
        self.wake();
    }

    /// Waits for the next item; `None` once closed and empty.
    pub fn take(&self) -> Option<T> {
        *self.waiter.lock().unwrap_or_else(PoisonError::into_inner) = Some(std::thread::current());
        let start = Instant::now();
        let mut spins = 0u32;
        loop {
            if self.full.load(Ordering::Acquire) {
                self.full.store(false, Ordering::Relaxed);
                return self.item.lock().unwrap_or_else(PoisonError::into_inner).take();
            }
            if self.closed.load(Ordering::Acquire) {
                return None;
            }
            spins = spins.wrapping_add(1);
            if !spins.is_multiple_of(64) || start.elapsed() < SPIN {
                std::hint::spin_loop();
            } else {
                // A put/close between the checks above and this park unparks
                // us (park tokens are sticky), so no wake-up is lost; the
                // timeout only bounds the cost of a missed edge case.
                std::thread::park_timeout(Duration::from_millis(5));
            }
        }
    }

    fn wake(&self) {
        if let Some(t) = self.waiter.lock().unwrap_or_else(PoisonError::into_inner).as_ref() {
            t.unpark();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::Arc;

    #[test]
    fn ping_pong_and_close() {
        let (a, b) = (Arc::new(Mailbox::<u32>::default()), Arc::new(Mailbox::<u32>::default()));
        let (a2, b2) = (a.clone(), b.clone());
        let h = std::thread::spawn(move || {
            while let Some(v) = a2.take() {
                b2.put(v + 1);
            }
        });
        for i in 0..1000 {
            a.put(i);
            assert_eq!(b.take(), Some(i + 1));
        }
        a.close();
        h.join().unwrap();
        b.close();
        assert_eq!(b.take(), None);
    }
}

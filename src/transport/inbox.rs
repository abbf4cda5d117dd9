//! [`SnapshotInbox`]: the newest versioned snapshot of a key, from its subscription and, until
//! the first one arrives, from its publisher's queryable (a late joiner does not wait for the
//! next publish). Used for policy snapshots (actors) and discriminator snapshots (learner).

use super::bus::{Bus, Incoming};
use std::sync::mpsc::Receiver;
use std::sync::Arc;
use std::time::{Duration, Instant};
use trgail_proto::{DiscriminatorSnapshot, Message, PolicySnapshot, RejectLog};
use zenoh::pubsub::Subscriber;

/// A snapshot with a version that only grows.
pub trait Versioned {
    /// The snapshot's version.
    fn version(&self) -> u64;
}

impl Versioned for PolicySnapshot {
    fn version(&self) -> u64 {
        self.version
    }
}

impl Versioned for DiscriminatorSnapshot {
    fn version(&self) -> u64 {
        self.version
    }
}

/// How often to ask the queryable, and how long to wait for its answer.
#[derive(Debug, Clone, Copy)]
pub struct FetchPolicy {
    /// At most one query per this interval.
    pub every: Duration,
    /// How long one query waits.
    pub timeout: Duration,
}

/// The subscription to one snapshot key, handing out only snapshots newer than any before.
pub struct SnapshotInbox<M> {
    bus: Arc<Bus>,
    key: String,
    rx: Receiver<Incoming<M>>,
    _sub: Subscriber<()>,
    fetch: FetchPolicy,
    newest: Option<u64>,
    last_fetch: Option<Instant>,
    /// Ask the queryable at the next poll even though a snapshot is held.
    refetch: bool,
    bad: RejectLog,
}

impl<M: Message + Versioned + Send + 'static> SnapshotInbox<M> {
    /// Subscribes to `key`.
    pub fn new(bus: Arc<Bus>, key: String, fetch: FetchPolicy) -> anyhow::Result<SnapshotInbox<M>> {
        let (sub, rx) = bus.subscribe::<M>(&key)?;
        Ok(SnapshotInbox { bus, key, rx, _sub: sub, fetch, newest: None, last_fetch: None, refetch: false, bad: RejectLog::new(M::NAME) })
    }

    fn accept(&mut self, snap: M) -> Option<M> {
        if self.newest.is_some_and(|v| snap.version() <= v) {
            return None;
        }
        self.newest = Some(snap.version());
        Some(snap)
    }

    /// Makes the next [`Self::poll`] ask the queryable even though a snapshot is held (one
    /// published while this subscriber's link was down never arrives otherwise).
    pub fn refresh(&mut self) {
        self.refetch = true;
    }

    /// The newest snapshot that arrived since the last call and is newer than every earlier
    /// one; before any arrived, asks the queryable (at most once per `fetch.every`).
    pub fn poll(&mut self) -> Option<M> {
        let mut best = None;
        while let Ok(item) = self.rx.try_recv() {
            match item {
                Incoming::Message(s) => best = self.accept(s).or(best),
                Incoming::Rejected { key, error } => self.bad.reject(&key, &error),
            }
        }
        let due = self.last_fetch.is_none_or(|t| t.elapsed() > self.fetch.every);
        if due && best.is_none() && (self.newest.is_none() || std::mem::take(&mut self.refetch)) {
            self.last_fetch = Some(Instant::now());
            match self.bus.fetch_latest::<M>(&self.key, self.fetch.timeout) {
                Some(Ok(s)) => best = self.accept(s),
                Some(Err(e)) => self.bad.reject(&format!("{} (query)", self.key), &e),
                None => {}
            }
        }
        best
    }
}

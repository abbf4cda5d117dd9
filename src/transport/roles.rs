//! The actor's and the learner's transport, implemented over a [`Bus`].

use super::bus::{Bus, Incoming, LatestPublisher};
use std::sync::mpsc::{Receiver, RecvTimeoutError};
use std::sync::Arc;
use std::time::{Duration, Instant};
use trgail_actor::{PolicySource, RolloutSink};
use trgail_learner::{LearnerIo, UpdateReport};
use trgail_proto::{DiscriminatorSnapshot, EpisodeSummary, Header, PolicySnapshot, RolloutFragment};
use zenoh::liveliness::LivelinessToken;
use zenoh::pubsub::{Publisher, Subscriber};

/// How often a waiting actor asks for the current snapshot.
const FETCH_EVERY: Duration = Duration::from_millis(250);

/// An actor's inbound link: policy snapshots, from the subscription and,
/// for a late joiner, from the learner's queryable.
pub struct PolicyInbox {
    bus: Arc<Bus>,
    policy_rx: Receiver<Incoming<PolicySnapshot>>,
    _policy_sub: Subscriber<()>,
    newest: Option<u64>,
    last_fetch: Option<Instant>,
}

/// An actor's outbound link: fragments and episode summaries, plus its liveliness token.
pub struct RolloutOutbox {
    bus: Arc<Bus>,
    fragments: Publisher<'static>,
    episodes: Publisher<'static>,
    _alive: LivelinessToken,
}

/// Declares an actor's subscriptions, publishers and liveliness.
pub fn actor_links(bus: Arc<Bus>) -> anyhow::Result<(PolicyInbox, RolloutOutbox)> {
    let keys = bus.keys().clone();
    let (sub, policy_rx) = bus.subscribe::<PolicySnapshot>(&keys.policy())?;
    let outbox = RolloutOutbox {
        fragments: bus.publisher(&keys.rollout(bus.sender())?)?,
        episodes: bus.publisher(&keys.episodes(bus.sender())?)?,
        _alive: bus.alive_token("actor")?,
        bus: bus.clone(),
    };
    let inbox = PolicyInbox {
        _policy_sub: sub,
        policy_rx,
        bus,
        newest: None,
        last_fetch: None,
    };
    Ok((inbox, outbox))
}

impl PolicyInbox {
    fn accept(&mut self, snap: PolicySnapshot) -> Option<PolicySnapshot> {
        if self.newest.is_some_and(|v| snap.version <= v) {
            return None;
        }
        self.newest = Some(snap.version);
        Some(snap)
    }
}

impl PolicySource for PolicyInbox {
    fn poll(&mut self) -> Option<PolicySnapshot> {
        let mut best = None;
        while let Ok(item) = self.policy_rx.try_recv() {
            match item {
                Incoming::Message(s) => {
                    if let Some(s) = self.accept(s) {
                        best = Some(s);
                    }
                }
                Incoming::Rejected { key, error } => tracing::warn!("bad policy snapshot on {key}: {error}"),
            }
        }
        if best.is_none() && self.newest.is_none() && self.last_fetch.is_none_or(|t| t.elapsed() > FETCH_EVERY) {
            // Late joiner: ask the learner's queryable for the current snapshot.
            self.last_fetch = Some(Instant::now());
            let key = self.bus.keys().policy();
            match self.bus.fetch_latest::<PolicySnapshot>(&key, Duration::from_millis(500)) {
                Some(Ok(s)) => best = self.accept(s),
                Some(Err(e)) => tracing::warn!("bad policy snapshot from {key}: {e}"),
                None => {}
            }
        }
        best
    }
}

impl RolloutSink for RolloutOutbox {
    fn header(&mut self) -> Header {
        self.bus.header()
    }

    fn fragment(&mut self, fragment: RolloutFragment) -> Result<(), String> {
        self.bus.put(&self.fragments, &fragment).map(drop).map_err(|e| format!("{e:#}"))
    }

    fn episode(&mut self, summary: EpisodeSummary) -> Result<(), String> {
        self.bus.put(&self.episodes, &summary).map(drop).map_err(|e| format!("{e:#}"))
    }
}

/// The learner's links: fragments in from every actor, snapshots out (and
/// served to late joiners), metrics out.
pub struct LearnerLink {
    bus: Arc<Bus>,
    frag_rx: Receiver<Incoming<RolloutFragment>>,
    _frag_sub: Subscriber<()>,
    policy: LatestPublisher,
    _alive: LivelinessToken,
    metrics_key: String,
    on_report: ReportHook,
    disc: DiscInbox,
}

/// The learner's inbound discriminator snapshots: the subscription, and the
/// discriminator's queryable for a learner that joins (or resumes) late.
struct DiscInbox {
    rx: Receiver<Incoming<DiscriminatorSnapshot>>,
    _sub: Subscriber<()>,
    got_one: bool,
    last_fetch: Option<Instant>,
}

impl DiscInbox {
    fn poll(&mut self, bus: &Bus) -> Option<DiscriminatorSnapshot> {
        let mut newest: Option<DiscriminatorSnapshot> = None;
        while let Ok(item) = self.rx.try_recv() {
            match item {
                Incoming::Message(s) if newest.as_ref().is_none_or(|n| s.version > n.version) => newest = Some(s),
                Incoming::Message(_) => {}
                Incoming::Rejected { key, error } => tracing::warn!("bad discriminator snapshot on {key}: {error}"),
            }
        }
        if newest.is_none() && !self.got_one && self.last_fetch.is_none_or(|t| t.elapsed() > FETCH_EVERY * 4) {
            self.last_fetch = Some(Instant::now());
            let key = bus.keys().disc();
            match bus.fetch_latest::<DiscriminatorSnapshot>(&key, Duration::from_millis(200)) {
                Some(Ok(s)) => newest = Some(s),
                Some(Err(e)) => tracing::warn!("bad discriminator snapshot from {key}: {e}"),
                None => {}
            }
        }
        self.got_one |= newest.is_some();
        newest
    }
}

/// Called after every update with its report and the new snapshot's encoded bytes.
pub type ReportHook = Box<dyn FnMut(&UpdateReport, &Arc<Vec<u8>>) + Send>;

impl LearnerLink {
    /// Declares the learner's subscription, publisher, queryable and liveliness.
    /// `on_report` sees every update report (progress bar, CSV, ...).
    pub fn new(bus: Arc<Bus>, on_report: ReportHook) -> anyhow::Result<LearnerLink> {
        let keys = bus.keys().clone();
        let (sub, frag_rx) = bus.subscribe::<RolloutFragment>(&keys.rollout_all())?;
        let (disc_sub, disc_rx) = bus.subscribe::<DiscriminatorSnapshot>(&keys.disc())?;
        Ok(LearnerLink {
            disc: DiscInbox { rx: disc_rx, _sub: disc_sub, got_one: false, last_fetch: None },
            policy: LatestPublisher::new(&bus, &keys.policy())?,
            _alive: bus.alive_token("learner")?,
            metrics_key: keys.metrics("learner")?,
            _frag_sub: sub,
            frag_rx,
            bus,
            on_report,
        })
    }
}

impl LearnerIo for LearnerLink {
    fn recv(&mut self, timeout: Duration) -> Option<trgail_learner::Incoming> {
        match self.frag_rx.recv_timeout(timeout) {
            Ok(Incoming::Message(f)) => Some(trgail_learner::Incoming::Fragment(f)),
            Ok(Incoming::Rejected { key, error }) => Some(trgail_learner::Incoming::Rejected {
                source: key,
                reason: error.to_string(),
            }),
            Err(RecvTimeoutError::Timeout | RecvTimeoutError::Disconnected) => None,
        }
    }

    fn header(&mut self) -> Header {
        self.bus.header()
    }

    fn publish_snapshot(&mut self, snapshot: PolicySnapshot) -> Result<(), String> {
        self.policy.put(&self.bus, &snapshot).map(drop)
    }

    fn poll_disc(&mut self) -> Option<DiscriminatorSnapshot> {
        self.disc.poll(&self.bus)
    }

    fn report(&mut self, report: &UpdateReport) {
        if let Ok(v) = serde_json::to_value(report) {
            self.bus.put_json(&self.metrics_key, &v);
        }
        if let Some(bytes) = self.policy.latest() {
            (self.on_report)(report, &bytes);
        }
    }
}

//! The actor's and the learner's transport, implemented over a [`Bus`].

use super::bus::{Bus, Incoming, LatestPublisher};
use super::inbox::{FetchPolicy, SnapshotInbox};
use std::sync::mpsc::{Receiver, RecvTimeoutError};
use std::sync::Arc;
use std::time::Duration;
use trgail_actor::{PolicySource, RolloutSink};
use trgail_learner::{LearnerIo, UpdateReport};
use trgail_proto::{DiscriminatorSnapshot, EpisodeSummary, Header, PolicySnapshot, RolloutFragment, SendError};
use zenoh::liveliness::LivelinessToken;
use zenoh::pubsub::{Publisher, Subscriber};

/// A waiting actor asks the learner for the current snapshot every 250 ms.
const POLICY_FETCH: FetchPolicy = FetchPolicy { every: Duration::from_millis(250), timeout: Duration::from_millis(500) };
/// A learner without a discriminator snapshot asks for one every second.
const DISC_FETCH: FetchPolicy = FetchPolicy { every: Duration::from_secs(1), timeout: Duration::from_millis(200) };

/// An actor's inbound link: policy snapshots, from the subscription and,
/// for a late joiner, from the learner's queryable.
pub struct PolicyInbox(SnapshotInbox<PolicySnapshot>);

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
    let inbox = PolicyInbox(SnapshotInbox::new(bus.clone(), keys.policy(), POLICY_FETCH)?);
    let outbox = RolloutOutbox {
        fragments: bus.publisher(&keys.rollout(bus.sender())?)?,
        episodes: bus.publisher(&keys.episodes(bus.sender())?)?,
        _alive: bus.alive_token("actor")?,
        bus,
    };
    Ok((inbox, outbox))
}

impl PolicySource for PolicyInbox {
    fn poll(&mut self) -> Option<PolicySnapshot> {
        self.0.poll()
    }

    fn refresh(&mut self) {
        self.0.refresh();
    }
}

impl RolloutSink for RolloutOutbox {
    fn header(&mut self) -> Header {
        self.bus.header()
    }

    fn fragment(&mut self, fragment: RolloutFragment) -> Result<(), SendError> {
        self.bus.put(&self.fragments, &fragment).map(drop)
    }

    fn episode(&mut self, summary: EpisodeSummary) -> Result<(), SendError> {
        self.bus.put(&self.episodes, &summary).map(drop)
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
    /// Discriminator snapshots, including the discriminator's queryable for a learner that
    /// joins (or resumes) late.
    disc: SnapshotInbox<DiscriminatorSnapshot>,
}

/// Called after every update with its report and the new snapshot's encoded bytes.
pub type ReportHook = Box<dyn FnMut(&UpdateReport, &Arc<Vec<u8>>) + Send>;

impl LearnerLink {
    /// Declares the learner's subscription, publisher, queryable and liveliness.
    /// `on_report` sees every update report (progress bar, CSV, ...).
    pub fn new(bus: Arc<Bus>, on_report: ReportHook) -> anyhow::Result<LearnerLink> {
        let keys = bus.keys().clone();
        let (sub, frag_rx) = bus.subscribe::<RolloutFragment>(&keys.rollout_all())?;
        Ok(LearnerLink {
            disc: SnapshotInbox::new(bus.clone(), keys.disc(), DISC_FETCH)?,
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

    fn publish_snapshot(&mut self, snapshot: PolicySnapshot) -> Result<(), SendError> {
        self.policy.put(&self.bus, &snapshot).map(drop)
    }

    fn poll_disc(&mut self) -> Option<DiscriminatorSnapshot> {
        self.disc.poll()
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

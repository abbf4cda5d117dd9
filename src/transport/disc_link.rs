//! [`DiscLink`]: the discriminator's transport over a [`Bus`]: agent fragments and expert
//! batches merged into one channel, snapshots out (and served to a late-joining learner),
//! metrics out.

use super::bus::{Bus, Incoming, LatestPublisher};
use std::sync::mpsc::{channel, Receiver, RecvTimeoutError};
use std::sync::Arc;
use std::time::{Duration, Instant};
use trgail_discriminator::{DiscIncoming, DiscIo};
use trgail_proto::{DiscMetrics, DiscriminatorSnapshot, ExpertBatch, Header, RolloutFragment, SendError};
use zenoh::liveliness::LivelinessToken;
use zenoh::pubsub::Subscriber;

/// How long the discriminator waits for the expert stream's replies to one query.
const EXPERT_QUERY_TIMEOUT: Duration = Duration::from_millis(500);
/// How often a discriminator without expert data asks for it again.
const EXPERT_QUERY_EVERY: Duration = Duration::from_secs(1);

/// The discriminator's links.
pub struct DiscLink {
    bus: Arc<Bus>,
    rx: Receiver<DiscIncoming>,
    _subs: [Subscriber<()>; 2],
    snapshots: LatestPublisher,
    _alive: LivelinessToken,
    metrics_key: String,
    /// Expert batches fetched by query (and replies refused), handed out before the channel.
    fetched: Vec<DiscIncoming>,
    expert_seen: bool,
    last_query: Option<Instant>,
}

fn refused<M>(item: Incoming<M>, wrap: fn(M) -> DiscIncoming) -> DiscIncoming {
    match item {
        Incoming::Message(m) => wrap(m),
        Incoming::Rejected { key, error } => DiscIncoming::Rejected { source: key, reason: error.to_string() },
    }
}

impl DiscLink {
    /// Subscribes to every actor's fragments and to the expert stream; declares the snapshot
    /// publisher, its queryable and the discriminator's liveliness.
    pub fn new(bus: Arc<Bus>) -> anyhow::Result<DiscLink> {
        let keys = bus.keys().clone();
        let (tx, rx) = channel();
        let tx2 = tx.clone();
        let agent = bus.subscribe_with::<RolloutFragment, _>(&keys.rollout_all(), move |i| {
            let _ = tx.send(refused(i, DiscIncoming::Agent));
        })?;
        let expert = bus.subscribe_with::<ExpertBatch, _>(&keys.expert(), move |i| {
            let _ = tx2.send(refused(i, DiscIncoming::Expert));
        })?;
        Ok(DiscLink {
            snapshots: LatestPublisher::new(&bus, &keys.disc())?,
            _alive: bus.alive_token("discriminator")?,
            metrics_key: keys.metrics("discriminator")?,
            _subs: [agent, expert],
            rx,
            bus,
            fetched: Vec::new(),
            expert_seen: false,
            last_query: None,
        })
    }

    /// Until some expert data arrived: asks the expert stream's queryable for all of it.
    fn query_experts(&mut self) {
        if self.expert_seen || self.last_query.is_some_and(|t| t.elapsed() < EXPERT_QUERY_EVERY) {
            return;
        }
        self.last_query = Some(Instant::now());
        let key = self.bus.keys().expert();
        for r in self.bus.fetch_all::<ExpertBatch>(&key, EXPERT_QUERY_TIMEOUT) {
            match r {
                Ok(b) => self.fetched.push(DiscIncoming::Expert(b)),
                Err(e) => self.fetched.push(DiscIncoming::Rejected { source: format!("{key} (query)"), reason: e.to_string() }),
            }
        }
        if self.fetched.iter().any(|i| matches!(i, DiscIncoming::Expert(_))) {
            tracing::info!("{} expert batches fetched from the expert stream", self.fetched.len());
        }
    }
}

impl DiscIo for DiscLink {
    fn recv(&mut self, timeout: Duration) -> Option<DiscIncoming> {
        self.query_experts();
        if let Some(item) = self.fetched.pop() {
            self.expert_seen |= matches!(item, DiscIncoming::Expert(_));
            return Some(item);
        }
        match self.rx.recv_timeout(timeout) {
            Ok(item) => {
                self.expert_seen |= matches!(item, DiscIncoming::Expert(_));
                Some(item)
            }
            Err(RecvTimeoutError::Timeout | RecvTimeoutError::Disconnected) => None,
        }
    }

    fn header(&mut self) -> Header {
        self.bus.header()
    }

    fn publish(&mut self, snap: DiscriminatorSnapshot) -> Result<(), SendError> {
        self.snapshots.put(&self.bus, &snap).map(drop)
    }

    fn report(&mut self, m: &DiscMetrics) {
        if let Ok(v) = serde_json::to_value(m) {
            self.bus.put_json(&self.metrics_key, &v);
        }
    }
}

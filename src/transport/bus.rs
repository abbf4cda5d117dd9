//! `Bus`: one role's zenoh session on the run's key prefix, with typed
//! publish/subscribe of trgail messages.

use super::ZenohArgs;
use anyhow::Context;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::mpsc::{channel, Receiver};
use std::sync::{Arc, Mutex, PoisonError};
use std::time::Duration;
use trgail_proto::{decode, encode, DecodeError, Header, Keys, Message, SendError};
use zenoh::liveliness::LivelinessToken;
use zenoh::pubsub::{Publisher, Subscriber};
use zenoh::qos::CongestionControl;
use zenoh::handlers::FifoChannelHandler;
use zenoh::query::{Queryable, Reply};
use zenoh::Wait;

/// What a typed subscription delivers: a valid message, or the reason the
/// bytes on `key` were refused (bad version, shape, NaN, garbage, ...).
#[derive(Debug)]
pub enum Incoming<M> {
    /// A decoded, validated message.
    Message(M),
    /// Bytes that failed to decode or validate.
    Rejected {
        /// The key expression they arrived on (names the sender).
        key: String,
        /// Why they were refused.
        error: DecodeError,
    },
}

/// Liveliness changes of a role: `(instance, alive)`.
pub type AliveEvents = Receiver<(String, bool)>;

/// The latest encoded message of a key, served to late joiners by a queryable.
pub type LatestSlot = Arc<Mutex<Option<Arc<Vec<u8>>>>>;

/// A publisher whose latest message is also served to late joiners by a queryable on the
/// same key (policy and discriminator snapshots).
pub struct LatestPublisher {
    publisher: Publisher<'static>,
    latest: LatestSlot,
    _queryable: Queryable<()>,
}

impl LatestPublisher {
    /// Declares the publisher and the queryable on `key`.
    pub fn new(bus: &Bus, key: &str) -> anyhow::Result<LatestPublisher> {
        let latest = LatestSlot::default();
        Ok(LatestPublisher { publisher: bus.publisher(key)?, _queryable: bus.serve_latest(key, latest.clone())?, latest })
    }

    /// Publishes `msg` and keeps its bytes for late joiners; returns them.
    pub fn put<M: Message>(&self, bus: &Bus, msg: &M) -> Result<Arc<Vec<u8>>, SendError> {
        let bytes = bus.put(&self.publisher, msg)?;
        *self.latest.lock().unwrap_or_else(PoisonError::into_inner) = Some(bytes.clone());
        Ok(bytes)
    }

    /// The bytes of the last message published, if any.
    pub fn latest(&self) -> Option<Arc<Vec<u8>>> {
        self.latest.lock().unwrap_or_else(PoisonError::into_inner).clone()
    }
}

/// A set of encoded messages served to every query (see [`Bus::serve_all`]).
pub type SharedSet = Arc<Mutex<Vec<Arc<Vec<u8>>>>>;

/// Every successful reply of a query until it ends, mapped by `f`, in arrival order.
fn samples<T>(replies: &FifoChannelHandler<Reply>, f: impl Fn(&zenoh::sample::Sample) -> T) -> Vec<T> {
    let mut out = Vec::new();
    while let Ok(reply) = replies.recv() {
        if let Ok(sample) = reply.result() {
            out.push(f(sample));
        }
    }
    out
}

/// One role's session: its own, or one it shares with the other roles of its process.
pub struct Bus {
    session: zenoh::Session,
    /// Whether the session is this bus's own (closed by [`Bus::close`]) rather than shared.
    owned: bool,
    keys: Keys,
    sender: String,
    seq: AtomicU64,
}

impl Bus {
    /// Opens a session with `args`, as role instance `sender` (e.g. `learner`), presenting
    /// the certificate named `sender` when `args` asks for TLS.
    pub fn open(args: &ZenohArgs, sender: &str) -> anyhow::Result<Bus> {
        Bus::open_as(args, sender, sender)
    }

    /// As [`Bus::open`], presenting the certificate of `identity` (e.g. `actor` for `actor-3`).
    /// With a shared session in `args` ([`ZenohArgs::shared`]) the bus uses that one.
    pub fn open_as(args: &ZenohArgs, identity: &str, sender: &str) -> anyhow::Result<Bus> {
        match &args.session {
            Some(session) => Bus::on_session(args, session.clone(), false, sender),
            None => Bus::with_config(args, args.config(identity)?, sender),
        }
    }

    /// Opens a session with a zenoh configuration made from `args` and then changed (e.g. the
    /// router's access control); `args` gives the run id.
    pub fn with_config(args: &ZenohArgs, config: zenoh::Config, sender: &str) -> anyhow::Result<Bus> {
        Bus::on_session(args, args.open_session(config)?, true, sender)
    }

    /// A bus on `session` for the run of `args`; `owned`: whether [`Bus::close`] closes it.
    fn on_session(args: &ZenohArgs, session: zenoh::Session, owned: bool, sender: &str) -> anyhow::Result<Bus> {
        let keys = Keys::new(&args.run).with_context(|| format!("invalid --run {:?}", args.run))?;
        trgail_proto::validate_segment("sender", sender)?;
        Ok(Bus {
            session,
            owned,
            keys,
            sender: sender.to_string(),
            seq: AtomicU64::new(0),
        })
    }

    /// The run's key builder.
    pub fn keys(&self) -> &Keys {
        &self.keys
    }

    /// This role instance's name.
    pub fn sender(&self) -> &str {
        &self.sender
    }

    /// A fresh header: this run, this sender, the next sequence number, now.
    pub fn header(&self) -> Header {
        Header::new(self.keys.run(), self.sender.clone(), self.seq.fetch_add(1, Ordering::Relaxed))
    }

    /// A reliable publisher on `key`: congestion control Block, so large
    /// messages are never dropped (zenoh's default Drop loses them under load).
    pub fn publisher(&self, key: &str) -> anyhow::Result<Publisher<'static>> {
        self.session
            .declare_publisher(key.to_string())
            .congestion_control(CongestionControl::Block)
            .wait()
            .map_err(|e| anyhow::anyhow!("cannot declare a publisher on {key}: {e}"))
    }

    /// Encodes (validating) and publishes `msg`; returns the bytes sent.
    pub fn put<M: Message>(&self, publisher: &Publisher<'_>, msg: &M) -> Result<Arc<Vec<u8>>, SendError> {
        let bytes = Arc::new(encode(msg)?);
        publisher.put(bytes.as_ref().clone()).wait().map_err(|e| SendError::Transport {
            message: M::NAME,
            key: publisher.key_expr().to_string(),
            reason: e.to_string(),
        })?;
        Ok(bytes)
    }

    /// Publishes raw bytes on `key` once (for tools and tests).
    pub fn put_raw(&self, key: &str, bytes: Vec<u8>) -> anyhow::Result<()> {
        self.session
            .put(key.to_string(), bytes)
            .congestion_control(CongestionControl::Block)
            .wait()
            .map_err(|e| anyhow::anyhow!("publish on {key}: {e}"))
    }

    /// Subscribes to `key` (may contain wildcards), decoding every sample as `M`.
    /// Keep the returned subscriber alive for as long as messages are wanted.
    pub fn subscribe<M: Message + Send + 'static>(
        &self,
        key: &str,
    ) -> anyhow::Result<(Subscriber<()>, Receiver<Incoming<M>>)> {
        let (tx, rx) = channel();
        let sub = self.subscribe_with::<M, _>(key, move |item| {
            let _ = tx.send(item);
        })?;
        Ok((sub, rx))
    }

    /// Subscribes to `key`, handing every decoded (or refused) sample to `cb`, e.g. to merge
    /// several subscriptions into one channel.
    pub fn subscribe_with<M, F>(&self, key: &str, cb: F) -> anyhow::Result<Subscriber<()>>
    where
        M: Message + Send + 'static,
        F: Fn(Incoming<M>) + Send + Sync + 'static,
    {
        self.session
            .declare_subscriber(key.to_string())
            .callback(move |sample| {
                let bytes = sample.payload().to_bytes();
                cb(match decode::<M>(&bytes) {
                    Ok(m) => Incoming::Message(m),
                    Err(error) => Incoming::Rejected {
                        key: sample.key_expr().to_string(),
                        error,
                    },
                });
            })
            .wait()
            .map_err(|e| anyhow::anyhow!("cannot subscribe to {key}: {e}"))
    }

    /// Subscribes to `key` (may contain wildcards) without decoding: `cb` gets
    /// every sample's key expression, payload bytes and zenoh timestamp (ns
    /// since the UNIX epoch, when the sample carries one). For recorders.
    pub fn subscribe_raw<F>(&self, key: &str, cb: F) -> anyhow::Result<Subscriber<()>>
    where
        F: Fn(&str, Vec<u8>, Option<u64>) + Send + Sync + 'static,
    {
        self.session
            .declare_subscriber(key.to_string())
            .callback(move |sample| {
                let ts = sample.timestamp().map(|t| t.get_time().as_nanos());
                cb(sample.key_expr().as_str(), sample.payload().to_bytes().into_owned(), ts);
            })
            .wait()
            .map_err(|e| anyhow::anyhow!("cannot subscribe to {key}: {e}"))
    }

    /// Answers queries on `key` with the bytes in `slot` (if any): late
    /// joiners fetch the current snapshot at once instead of waiting for the next.
    pub fn serve_latest(&self, key: &str, slot: LatestSlot) -> anyhow::Result<Queryable<()>> {
        self.serve(key, move || slot.lock().unwrap_or_else(PoisonError::into_inner).iter().cloned().collect())
    }

    /// Answers queries on `key` with every message in `set`, in order (the expert stream's
    /// demonstrations, so a late joiner gets all of them).
    pub fn serve_all(&self, key: &str, set: SharedSet) -> anyhow::Result<Queryable<()>> {
        self.serve(key, move || set.lock().unwrap_or_else(PoisonError::into_inner).clone())
    }

    /// A queryable on `key` replying with what `replies` returns at query time.
    fn serve<F>(&self, key: &str, replies: F) -> anyhow::Result<Queryable<()>>
    where
        F: Fn() -> Vec<Arc<Vec<u8>>> + Send + Sync + 'static,
    {
        let reply_key = key.to_string();
        self.session
            .declare_queryable(key.to_string())
            .callback(move |query| {
                for bytes in replies() {
                    if let Err(e) = query.reply(reply_key.clone(), bytes.as_ref().clone()).wait() {
                        tracing::debug!("reply on {reply_key} failed: {e}");
                    }
                }
            })
            .wait()
            .map_err(|e| anyhow::anyhow!("cannot declare a queryable on {key}: {e}"))
    }

    /// Asks the queryable on `key` for its latest message; `None` if nobody
    /// answered within `timeout`.
    pub fn fetch_latest<M: Message>(&self, key: &str, timeout: Duration) -> Option<Result<M, DecodeError>> {
        self.fetch_all(key, timeout).pop()
    }

    /// Every reply of the queryables on `key` within `timeout`, in arrival order, decoded.
    /// Replies are not consolidated: several replies on one key all arrive.
    pub fn fetch_all<M: Message>(&self, key: &str, timeout: Duration) -> Vec<Result<M, DecodeError>> {
        self.fetch_raw(key, timeout).iter().map(|(_, bytes)| decode::<M>(bytes)).collect()
    }

    /// Every reply of the queryables on `key` within `timeout` as `(key, bytes)`, in arrival
    /// order, undecoded.
    pub fn fetch_raw(&self, key: &str, timeout: Duration) -> Vec<(String, Vec<u8>)> {
        let Ok(replies) = self
            .session
            .get(key.to_string())
            .consolidation(zenoh::query::ConsolidationMode::None)
            .timeout(timeout)
            .wait()
        else {
            return Vec::new();
        };
        samples(&replies, |s| (s.key_expr().to_string(), s.payload().to_bytes().into_owned()))
    }

    /// Declares this role instance alive under `alive/<role>/<id>` until dropped.
    pub fn alive_token(&self, role: &str) -> anyhow::Result<LivelinessToken> {
        let key = self.keys.alive(role, &self.sender)?;
        self.session
            .liveliness()
            .declare_token(key.clone())
            .wait()
            .map_err(|e| anyhow::anyhow!("cannot declare liveliness {key}: {e}"))
    }

    /// The liveliness tokens alive now under `key` (may contain wildcards), as keys; empty if
    /// none answered within `timeout`. Any run's keys, not only this bus's.
    pub fn alive_now(&self, key: &str, timeout: Duration) -> Vec<String> {
        let Ok(replies) = self.session.liveliness().get(key.to_string()).timeout(timeout).wait() else {
            return Vec::new();
        };
        samples(&replies, |s| s.key_expr().to_string())
    }

    /// Watches the liveliness of every instance of `role`: the channel gets
    /// `(instance, alive)` for those present now and for every later change.
    pub fn watch_alive(&self, role: &str) -> anyhow::Result<(Subscriber<()>, AliveEvents)> {
        let key = self.keys.alive_role(role)?;
        let (tx, rx) = channel();
        let sub = self
            .session
            .liveliness()
            .declare_subscriber(key.clone())
            .history(true)
            .callback(move |sample| {
                let k = sample.key_expr().to_string();
                let id = k.rsplit('/').next().unwrap_or_default().to_string();
                let alive = sample.kind() == zenoh::sample::SampleKind::Put;
                let _ = tx.send((id, alive));
            })
            .wait()
            .map_err(|e| anyhow::anyhow!("cannot watch liveliness {key}: {e}"))?;
        Ok((sub, rx))
    }

    /// Publishes a JSON value (metrics) on `key`, best effort.
    pub fn put_json(&self, key: &str, value: &serde_json::Value) {
        if let Err(e) = self.session.put(key.to_string(), value.to_string()).wait() {
            tracing::debug!("metrics on {key}: {e}");
        }
    }

    /// Closes the session, flushing what is queued; a shared session is only let go of (it
    /// closes when its last user drops it).
    pub fn close(self) {
        if !self.owned {
            return;
        }
        if let Err(e) = self.session.close().wait() {
            tracing::debug!("closing zenoh session: {e}");
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use trgail_proto::EpisodeSummary;

    fn episode(bus: &Bus, score: u32) -> EpisodeSummary {
        EpisodeSummary {
            header: bus.header(),
            policy_version: 1,
            env: 0,
            score,
            ret: 1.0,
            task_return: score as f32,
            length: 100,
            success: score > 0,
        }
    }

    /// Two roles on one shared session reach each other in-process: publications, liveliness
    /// (a token and its end) and queries; one closing leaves the other's session open.
    #[test]
    fn roles_sharing_a_session_reach_each_other() {
        let args = ZenohArgs::loopback("shared-test", None, None).shared("learner").unwrap();
        let a = Bus::open(&args, "learner").unwrap();
        let b = Bus::open_as(&args, "actor", "actor-0").unwrap();
        let (_watch, alive) = b.watch_alive("learner").unwrap();
        let token = a.alive_token("learner").unwrap();
        assert_eq!(alive.recv_timeout(Duration::from_secs(5)).unwrap(), ("learner".to_string(), true));

        let key = a.keys().episodes("actor-0").unwrap();
        let (_sub, rx) = a.subscribe::<EpisodeSummary>(&key).unwrap();
        let publisher = b.publisher(&key).unwrap();
        let sent = episode(&b, 42);
        b.put(&publisher, &sent).unwrap();
        match rx.recv_timeout(Duration::from_secs(5)).unwrap() {
            Incoming::Message(m) => assert_eq!(m, sent),
            Incoming::Rejected { error, .. } => panic!("refused: {error}"),
        }

        let latest = LatestPublisher::new(&a, &a.keys().policy()).unwrap();
        let served = episode(&a, 7);
        latest.put(&a, &served).unwrap();
        let fetched = b.fetch_latest::<EpisodeSummary>(&a.keys().policy(), Duration::from_secs(2));
        assert_eq!(fetched.unwrap().unwrap(), served);

        drop(token);
        assert_eq!(alive.recv_timeout(Duration::from_secs(5)).unwrap(), ("learner".to_string(), false));
        drop((latest, _sub));
        a.close();
        b.put(&publisher, &episode(&b, 1)).expect("the shared session outlives one role's close");
    }
}

//! The recorder role: every sample under the run's key prefix (`trgail/<run>/**`) into one
//! MCAP log ([`LogWriter`]), a chunk flushed at least every [`FLUSH_EVERY`] so a killed
//! recorder loses at most that much.
//!
//! The demonstrations are published once, when the expert stream starts, possibly before
//! this recorder's link to it is up (or before this recorder started): whenever an expert
//! stream appears (its liveliness token), the recorder also asks its queryable for every batch
//! and records those it has not seen.

use super::watch::{outcome, LearnerWatch};
use super::Role;
use anyhow::Context;
use crate::config::TrainConfig;
use crate::record::LogWriter;
use crate::transport::{Bus, ZenohArgs};
use serde::Serialize;
use std::collections::HashSet;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{sync_channel, Receiver, RecvTimeoutError};
use std::sync::Arc;
use std::time::{Duration, Instant};
use trgail_proto::now_ns;

/// Longest time between two chunk flushes of the recorder.
pub const FLUSH_EVERY: Duration = Duration::from_millis(500);

/// How long the recorder waits for an expert stream's replies.
const EXPERT_FETCH: Duration = Duration::from_millis(500);

fn hash(bytes: &[u8]) -> u64 {
    use std::hash::{Hash, Hasher};
    let mut h = std::collections::hash_map::DefaultHasher::new();
    bytes.hash(&mut h);
    h.finish()
}

/// What a recording did.
#[derive(Debug, Clone, Default, Serialize)]
pub struct RecordStats {
    /// The log file's name (relative to the run directory when recorded by `train`).
    pub file: String,
    /// Samples written (not counting JSON mirrors).
    pub messages: u64,
    /// JSON mirror messages written.
    pub mirrors: u64,
    /// Payload bytes written (uncompressed).
    pub bytes: u64,
    /// Channels created.
    pub channels: u64,
    /// Chunk flushes.
    pub flushes: u64,
    /// Seconds recorded.
    pub seconds: f64,
}

/// A sample as the subscription hands it over: key, payload, receive time (ns).
type Sample = (String, Vec<u8>, u64);

/// A started recorder: file created, subscription declared (it sees everything published
/// from now on).
pub struct RecorderRole {
    writer: LogWriter,
    bus: Bus,
    sub: zenoh::pubsub::Subscriber<()>,
    rx: Receiver<Sample>,
    experts: (zenoh::pubsub::Subscriber<()>, crate::transport::AliveEvents),
    file: PathBuf,
    /// Stop by itself after this long (`trgail record --seconds`).
    pub deadline: Option<Duration>,
    /// Stop when the run's learner finishes, or (an error) has been gone this long
    /// (`trgail record --learner-timeout`); `None`: record until stopped.
    pub learner_timeout: Option<Duration>,
}

/// `out`, or if that file exists (a recorder restarted into its run directory), the first
/// free `<stem>-<n>.<ext>` beside it: a log is never overwritten.
pub fn fresh_log_path(out: &Path) -> PathBuf {
    if !out.exists() {
        return out.to_path_buf();
    }
    let stem = out.file_stem().map_or_else(|| "log".into(), |s| s.to_string_lossy().into_owned());
    let ext = out.extension().map_or_else(|| "mcap".into(), |s| s.to_string_lossy().into_owned());
    (1u32..)
        .map(|n| out.with_file_name(format!("{stem}-{n}.{ext}")))
        .find(|p| !p.exists())
        .expect("some name is free")
}

impl RecorderRole {
    /// Creates `out` (or, if it exists, [`fresh_log_path`] of it) and subscribes to the
    /// run's whole key space. With `cfg`, the run's settings go into the file's metadata.
    pub fn start(zenoh: &ZenohArgs, out: &Path, cfg: Option<&TrainConfig>) -> anyhow::Result<RecorderRole> {
        if let Some(dir) = out.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
        }
        let chosen = fresh_log_path(out);
        if chosen != out {
            tracing::info!("{} exists: recording to {} instead", out.display(), chosen.display());
        }
        let out = &chosen;
        let mut writer = LogWriter::create(out)?;
        if let Some(cfg) = cfg {
            writer.write_run_metadata(cfg)?;
        }
        let bus = Bus::open(zenoh, "recorder")?;
        // Bounded: if the disk cannot keep up, zenoh's callback blocks and
        // backpressure (congestion control Block) slows the publishers, nothing is dropped.
        let (tx, rx) = sync_channel::<Sample>(4096);
        let sub = bus.subscribe_raw(&bus.keys().all(), move |key, bytes, _ts| {
            let _ = tx.send((key.to_string(), bytes, now_ns()));
        })?;
        let experts = bus.watch_alive("expert")?;
        Ok(RecorderRole {
            writer,
            bus,
            sub,
            rx,
            experts,
            file: out.to_path_buf(),
            deadline: None,
            learner_timeout: None,
        })
    }
}

impl RecorderRole {
    /// The file being written.
    pub fn file(&self) -> &Path {
        &self.file
    }
}

impl Role for RecorderRole {
    type Summary = RecordStats;

    /// Writes every sample until `stop` is set (or the deadline passes), then what already
    /// arrived, and finishes the file with its summary section.
    fn run(mut self, stop: Arc<AtomicBool>) -> anyhow::Result<RecordStats> {
        let start = Instant::now();
        let deadline = self.deadline.map(|d| start + d);
        let watch = LearnerWatch::start(&self.bus, self.learner_timeout, stop.clone())?;
        let mut last_flush = Instant::now();
        let mut dirty = false;
        let mut result = Ok(());
        let expert_key = self.bus.keys().expert();
        // Hashes of the expert batches recorded, so a fetched batch is not recorded twice.
        let mut experts_seen = HashSet::new();
        while !stop.load(Ordering::Relaxed) && deadline.is_none_or(|d| Instant::now() < d) {
            while let Ok((_, true)) = self.experts.1.try_recv() {
                for (key, bytes) in self.bus.fetch_raw(&expert_key, EXPERT_FETCH) {
                    if experts_seen.insert(hash(&bytes)) {
                        let t = now_ns();
                        if let Err(e) = self.writer.write_sample(&key, &bytes, t) {
                            result = Err(e);
                        }
                        dirty = true;
                    }
                }
            }
            if result.is_err() {
                break;
            }
            match self.rx.recv_timeout(Duration::from_millis(50)) {
                Ok((key, bytes, t)) => {
                    if key == expert_key && !experts_seen.insert(hash(&bytes)) {
                        continue;
                    }
                    if let Err(e) = self.writer.write_sample(&key, &bytes, t) {
                        result = Err(e);
                        break;
                    }
                    dirty = true;
                }
                Err(RecvTimeoutError::Timeout) => {}
                Err(RecvTimeoutError::Disconnected) => break,
            }
            if dirty && last_flush.elapsed() >= FLUSH_EVERY {
                if let Err(e) = self.writer.flush() {
                    result = Err(e);
                    break;
                }
                dirty = false;
                last_flush = Instant::now();
            }
        }
        if watch.is_some() && stop.load(Ordering::Relaxed) {
            // The learner's last messages and the actors' last episodes may still be in flight.
            std::thread::sleep(Duration::from_millis(300));
        }
        drop(self.sub);
        // What already arrived is written too.
        while let Ok((key, bytes, t)) = self.rx.try_recv() {
            if result.is_ok() {
                result = self.writer.write_sample(&key, &bytes, t);
            }
        }
        self.bus.close();
        let w = self.writer.finish()?;
        result?;
        outcome(&watch, "recorder")?;
        let file = self.file.file_name().map_or_else(|| self.file.display().to_string(), |f| f.to_string_lossy().into_owned());
        Ok(RecordStats {
            file,
            messages: w.messages,
            mirrors: w.mirrors,
            bytes: w.bytes,
            channels: w.channels,
            flushes: w.flushes,
            seconds: start.elapsed().as_secs_f64(),
        })
    }
}

//! [`ExpertServer`]: the expert stream's transport: publishes demonstration batches on the
//! run's expert key and answers every query with all of them, so a discriminator that joins
//! late still gets every batch.

use super::bus::{Bus, SharedSet};
use std::sync::PoisonError;
use trgail_proto::ExpertBatch;
use zenoh::liveliness::LivelinessToken;
use zenoh::query::Queryable;

/// The expert stream: demonstrations published once and served to every query.
pub struct ExpertServer {
    _queryable: Queryable<()>,
    _alive: LivelinessToken,
    batches: usize,
}

impl ExpertServer {
    /// Publishes `batches` on the run's expert key (in order) and keeps answering queries with
    /// all of them until dropped.
    pub fn start(bus: &Bus, batches: &[ExpertBatch]) -> anyhow::Result<ExpertServer> {
        let key = bus.keys().expert();
        let set = SharedSet::default();
        let queryable = bus.serve_all(&key, set.clone())?;
        let publisher = bus.publisher(&key)?;
        for b in batches {
            let mut b = b.clone();
            b.header = bus.header();
            let bytes = bus.put(&publisher, &b)?;
            set.lock().unwrap_or_else(PoisonError::into_inner).push(bytes);
        }
        Ok(ExpertServer { _queryable: queryable, _alive: bus.alive_token("expert")?, batches: batches.len() })
    }

    /// Batches served.
    pub fn batches(&self) -> usize {
        self.batches
    }
}

//! zenoh wiring shared by every role: session configuration from the
//! command line ([`ZenohArgs`]) and a [`Bus`] that publishes and subscribes
//! trgail messages on the run's key prefix.
//!
//! Roles never see zenoh types beyond this module: the actor loop gets a
//! policy source and a rollout sink, the learner loop an I/O object, and both
//! are implemented here over a `Bus`.

mod args;
mod bus;
mod disc_link;
mod expert_server;
mod inbox;
mod roles;
pub mod tls;

pub use args::{free_port, parse_seconds, ZenohArgs};
pub use bus::{AliveEvents, Bus, Incoming, LatestPublisher, LatestSlot, SharedSet};
pub use disc_link::DiscLink;
pub use expert_server::ExpertServer;
pub use inbox::{FetchPolicy, SnapshotInbox, Versioned};
pub use roles::{actor_links, LearnerLink, PolicyInbox, ReportHook, RolloutOutbox};

//! Process wiring of the training roles: the learner and actor roles over
//! zenoh, the run monitor (metrics.csv, progress bar, curve), evaluation.

pub mod actor;
pub mod discriminator;
pub mod evaluate;
pub mod expert_stream;
pub mod learner;
pub mod monitor;
pub mod plot;

//! trgail's root package: the CLI's commands and the process wiring of the
//! roles (zenoh transport, learner/actor runners, run monitor, policy
//! files). The binary (`src/main.rs`) only parses arguments and calls
//! [`commands::run`]; end-to-end tests in `tests/` use these modules directly.
//!
//! Data flow of a training run: actors ([`run::actor`]) step MuJoCo and
//! publish rollout fragments on `trgail/<run>/rollout/<actor>`; the learner
//! ([`run::learner`]) consumes them, runs PPO and publishes policy snapshots
//! on `trgail/<run>/policy` (also served to late joiners by a queryable);
//! [`run::monitor`] turns episode summaries and update reports into
//! `metrics.csv`, a progress bar and `curve.svg`.

pub mod cli;
pub mod commands;
pub mod config;
pub mod demos;
pub mod logfmt;
pub mod policy_file;
pub mod record;
pub mod run;
pub mod transport;

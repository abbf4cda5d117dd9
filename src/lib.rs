//! trgail's root package: the one CLI binary's commands, the process wiring of the roles, the
//! MCAP log format with its recorder and reader, and replay / rescore / export / benches. The
//! binary (`src/main.rs`) only parses arguments and calls [`commands::run`]; end-to-end tests
//! in `tests/` use these modules directly.
//!
//! Data flow of a training run (every role started from one [`run::RunContext`]):
//! - actors ([`run::actor`]) step MuJoCo and publish rollout fragments on
//!   `trgail/<run>/rollout/<actor>` and episode summaries on `.../episodes/<actor>`;
//! - the expert stream ([`run::expert_stream`]) publishes the demonstrations on `.../expert`;
//! - the discriminator ([`run::discriminator`]) trains D on both streams and publishes
//!   snapshots on `.../disc`;
//! - the learner ([`run::learner`]) composes `w_task·r_task + w_il·ψ(D)`, runs PPO (or BC) and
//!   publishes policy snapshots on `.../policy` (served to late joiners by a queryable);
//!   [`run::monitor`] turns episode summaries and update reports into `metrics.csv`, a
//!   progress bar and `curve.svg`;
//! - the recorder ([`run::recorder`]) writes everything under `trgail/<run>/` to MCAP
//!   ([`logfmt`], [`record`]), which `replay`, `rescore` and `export` read back.
//!
//! [`config`] is the run config (`D/config.toml`: one section per crate's settings), [`cli`]
//! the flags that override it, [`transport`] the zenoh side of every role.

pub mod cli;
pub mod commands;
pub mod config;
pub mod demos;
pub mod fuzz;
pub mod logfmt;
pub mod policy_file;
pub mod record;
pub mod run;
pub mod transport;

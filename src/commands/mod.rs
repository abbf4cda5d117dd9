//! Subcommand implementations; each module handles one command group.

mod bench_env;
mod bench_record;
mod bench_train;
mod roofline;
mod certs;
mod env;
pub mod experiment;
pub mod eval;
mod expert;
mod log_info;
pub mod record;
mod router;
mod rescore;
mod replay;
mod export;
pub mod train;

use crate::cli::{BenchCommand, Command, EnvCommand, ExpertCommand, LogCommand, TaskArgs};
use std::sync::Arc;
use trgail_actor::TaskModel;

/// Runs one parsed command.
pub fn run(command: Command) -> anyhow::Result<()> {
    match command {
        Command::Env(EnvCommand::Info(a)) => env::info(&a),
        Command::Env(EnvCommand::Rollout(a)) => env::rollout(&a),
        Command::Bench(BenchCommand::Env(a)) => bench_env::run(&a),
        Command::Bench(BenchCommand::Train(a)) => bench_train::run(&a),
        Command::Train(a) => train::train(&a),
        Command::Learner(a) => train::learner(&a),
        Command::Actor(a) => train::actor(&a),
        Command::Discriminator(a) => train::discriminator(&a),
        Command::ExpertStream(a) => train::expert_stream(&a),
        Command::Eval(a) => eval::run(&a),
        Command::Expert(ExpertCommand::Record(a)) => expert::record(&a),
        Command::Router(a) => router::run(&a),
        Command::Certs(a) => certs::run(&a),
        Command::Rescore(a) => rescore::run(&a),
        Command::Replay(a) => replay::run(&a),
        Command::Export(a) => export::run(&a),
        Command::Record(a) => record::run(&a),
        Command::Experiment(crate::cli::ExperimentCommand::Paper(a)) => experiment::paper(&a),
        Command::Log(LogCommand::Info(a)) => log_info::run(&a),
        Command::Bench(BenchCommand::Record(a)) => bench_record::run(&a),
    }
}

/// Loads the task's model (embedded, or `--model`), with the path in the error.
fn load_task(args: &TaskArgs) -> anyhow::Result<Arc<TaskModel>> {
    crate::config::load_task_model(args.task, args.model.as_deref())
}

/// Prints a value as pretty JSON on stdout. A closed pipe (`| head`) ends
/// the output quietly instead of failing.
fn print_json(v: &serde_json::Value) -> anyhow::Result<()> {
    use std::io::Write;
    let text = serde_json::to_string_pretty(v)?;
    match writeln!(std::io::stdout().lock(), "{text}") {
        Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => Err(e.into()),
        _ => Ok(()),
    }
}

//! Process wiring of the training roles: the learner and actor roles over
//! zenoh, the run monitor (metrics.csv, progress bar, curve), evaluation.

pub mod actor;
pub mod discriminator;
pub mod evaluate;
pub mod expert_stream;
pub mod learner;
pub mod monitor;
pub mod plot;

/// A role's model must be the one of its config's task (the caller loaded it with
/// [`TrainConfig::task_model`](crate::config::TrainConfig::task_model)).
fn check_model(cfg: &crate::config::TrainConfig, tm: &trgail_actor::TaskModel) -> anyhow::Result<()> {
    if tm.task.name() != cfg.task {
        anyhow::bail!("the {} model was given for a {} run", tm.task, cfg.task);
    }
    Ok(())
}

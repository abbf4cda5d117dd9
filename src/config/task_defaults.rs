//! The task defaults: where one task's default settings differ from [`TrainConfig::default`],
//! and the layering that puts them under a config file's keys.
//!
//! A run's settings are, from the bottom: [`TrainConfig::default`]; the defaults of its task
//! and algorithm ([`TrainConfig::defaults_for`], unless `task_defaults = false`); the keys
//! its `--config` file sets ([`TrainConfig::layered`]); the command-line flags.
//!
//! Today one task has defaults of its own. Thrower, for the algorithms that train PPO from a
//! fresh policy (trgail, gail, ppo): the policy's log σ held at or above its start (0, σ 1)
//! for the first half of the run, then lowered linearly to −1 by its end. Without it the
//! σ-1 start narrows to 0.6–0.7 by 1–1.5M steps, before a far throw has paid, and the
//! policy never learns the far corner of the goal square; with it Thrower's TRGAIL row
//! rises in every cell (five seeds each; the README's "Releasing the floor"). Runs that
//! start from behaviour cloning (bc+ppo, trgail+bc) keep the global defaults: their policy
//! starts narrow on purpose.

use super::{Algo, TrainConfig};
use anyhow::Context;
use std::path::Path;
use trgail_actor::Task;

impl TrainConfig {
    /// The defaults of a run of `algo` on `task`: [`TrainConfig::default`] with the task's
    /// own defaults (see the module docs) applied.
    pub fn defaults_for(task: Task, algo: Algo) -> TrainConfig {
        let mut c = TrainConfig { task: task.name().to_string(), algo, ..TrainConfig::default() };
        if task == Task::Thrower && !algo.uses_bc() {
            c.ppo.min_log_std = Some(0.0);
            c.ppo.min_log_std_release = Some(0.5);
            c.ppo.min_log_std_end = -1.0;
        }
        c
    }

    /// The settings a run starts from before its flags: the defaults of its task and
    /// algorithm (`task` and `algo` as the flags give them, else as the file sets them, else
    /// the global defaults), with every key of `file` on top. With `task_defaults = false`
    /// (in the file, or `task_defaults` here) the task's defaults are left out.
    pub fn layered(
        file: Option<&Path>,
        task: Option<Task>,
        algo: Option<Algo>,
        task_defaults: Option<bool>,
    ) -> anyhow::Result<TrainConfig> {
        // No file: an empty one, which sets no key.
        let Some(path) = file else { return TrainConfig::layered_toml("", "(none)", task, algo, task_defaults) };
        let text = std::fs::read_to_string(path).with_context(|| format!("cannot read config {}", path.display()))?;
        TrainConfig::layered_toml(&text, &path.display().to_string(), task, algo, task_defaults)
    }

    /// [`Self::layered`] on TOML text (`origin` names it in errors).
    pub fn layered_toml(
        text: &str,
        origin: &str,
        task: Option<Task>,
        algo: Option<Algo>,
        task_defaults: Option<bool>,
    ) -> anyhow::Result<TrainConfig> {
        // The file alone first: its errors name their line.
        let plain = TrainConfig::from_toml(text, origin)?;
        let task = match task {
            Some(t) => t,
            None => plain.task.parse().with_context(|| format!("invalid config {origin}"))?,
        };
        let algo = algo.unwrap_or(plain.algo);
        if !task_defaults.unwrap_or(plain.task_defaults) {
            return Ok(TrainConfig { task: task.name().to_string(), algo, task_defaults: false, ..plain });
        }
        let keys: toml::Table = toml::from_str(text).with_context(|| format!("invalid config {origin}"))?;
        let toml::Value::Table(mut merged) = toml::Value::try_from(TrainConfig::defaults_for(task, algo))
            .context("serialize the task defaults")?
        else {
            unreachable!("a config serializes to a table")
        };
        merge(&mut merged, keys);
        let mut c: TrainConfig =
            toml::Value::Table(merged).try_into().with_context(|| format!("invalid config {origin}"))?;
        c.task = task.name().to_string();
        c.algo = algo;
        c.task_defaults = task_defaults.unwrap_or(c.task_defaults);
        Ok(c)
    }
}

/// Sets every key of `over` in `base`: tables merge key by key, any other value replaces.
fn merge(base: &mut toml::Table, over: toml::Table) {
    for (key, value) in over {
        match (base.get_mut(&key), value) {
            (Some(toml::Value::Table(b)), toml::Value::Table(o)) => merge(b, o),
            (_, v) => {
                base.insert(key, v);
            }
        }
    }
}

/// The task defaults of one dotted config key (`ppo.min_log_std`) as the help shows them:
/// `thrower: 0.0 (trgail, gail, ppo)` for each task where some algorithm's default differs
/// from the global one; empty when none does.
pub fn task_default_notes(key: &str) -> Vec<String> {
    let value = |c: &TrainConfig| {
        let v = toml::Value::try_from(c).ok()?;
        key.split('.').try_fold(&v, |v, k| v.get(k)).cloned()
    };
    let mut notes = Vec::new();
    for task in Task::ALL {
        let differing: Vec<(Algo, Option<toml::Value>)> = Algo::ALL
            .into_iter()
            .filter_map(|a| {
                let global = TrainConfig { task: task.name().to_string(), algo: a, ..TrainConfig::default() };
                let own = value(&TrainConfig::defaults_for(task, a));
                (own != value(&global)).then_some((a, own))
            })
            .collect();
        let Some((_, Some(v))) = differing.first() else { continue };
        let algos: Vec<&str> = differing.iter().map(|(a, _)| a.name()).collect();
        notes.push(format!("{}: {v} ({})", task.name(), algos.join(", ")));
    }
    notes
}

#[cfg(test)]
mod tests {
    use super::*;

    fn layered(text: &str, task: Option<Task>, algo: Option<Algo>) -> TrainConfig {
        TrainConfig::layered_toml(text, "t.toml", task, algo, None).unwrap()
    }

    #[test]
    fn thrower_runs_from_scratch_hold_their_sigma_for_half_the_run() {
        for algo in [Algo::Trgail, Algo::Gail, Algo::Ppo] {
            let c = TrainConfig::defaults_for(Task::Thrower, algo);
            assert_eq!((c.ppo.min_log_std, c.ppo.min_log_std_release, c.ppo.min_log_std_end), (Some(0.0), Some(0.5), -1.0));
            c.validate().unwrap();
        }
        for algo in [Algo::Bc, Algo::BcPpo, Algo::TrgailBc] {
            assert_eq!(TrainConfig::defaults_for(Task::Thrower, algo).ppo, TrainConfig::default().ppo, "{algo}");
        }
        for task in [Task::Pusher, Task::Striker] {
            let c = TrainConfig::defaults_for(task, Algo::Trgail);
            assert_eq!(c, TrainConfig { task: task.name().into(), ..TrainConfig::default() });
        }
    }

    #[test]
    fn a_file_sets_its_keys_over_the_task_defaults() {
        let c = layered("task = \"thrower\"\n[ppo]\nmin_log_std_end = -2.0\n", None, None);
        assert_eq!((c.ppo.min_log_std, c.ppo.min_log_std_end), (Some(0.0), -2.0));
        assert_eq!(c.ppo.learning_rate, TrainConfig::default().ppo.learning_rate);
        // The flags' task and algorithm pick the defaults, not the file's.
        let c = layered("task = \"pusher\"\nalgo = \"bc\"\n", Some(Task::Thrower), Some(Algo::Gail));
        assert_eq!((c.task.as_str(), c.algo, c.ppo.min_log_std), ("thrower", Algo::Gail, Some(0.0)));
        let c = layered("task = \"thrower\"\n", None, Some(Algo::BcPpo));
        assert_eq!(c.ppo.min_log_std, None);
    }

    #[test]
    fn task_defaults_false_leaves_them_out() {
        let c = layered("task = \"thrower\"\ntask_defaults = false\n", None, None);
        assert_eq!(c.ppo, TrainConfig::default().ppo);
        assert!(!c.task_defaults);
        let c = TrainConfig::layered(None, Some(Task::Thrower), None, Some(false)).unwrap();
        assert_eq!((c.task.as_str(), c.ppo.min_log_std, c.task_defaults), ("thrower", None, false));
        // The run's config.toml says so, and reads back without the floor.
        assert_eq!(layered(&c.to_toml().unwrap(), None, None), c);
        let c = TrainConfig::layered(None, Some(Task::Thrower), None, None).unwrap();
        assert_eq!(c, TrainConfig::defaults_for(Task::Thrower, Algo::Trgail));
    }

    #[test]
    fn a_written_config_reads_back_as_it_was() {
        for (task, algo) in [(Task::Thrower, Algo::Gail), (Task::Pusher, Algo::Trgail), (Task::Thrower, Algo::BcPpo)] {
            let c = TrainConfig { seed: 7, ..TrainConfig::defaults_for(task, algo) };
            assert_eq!(layered(&c.to_toml().unwrap(), None, None), c, "{task} {algo}");
        }
    }

    #[test]
    fn layered_errors_name_the_file_and_line() {
        let e = TrainConfig::layered_toml("steps = 5\nnope = 1\n", "my.toml", None, None, None).unwrap_err();
        assert!(format!("{e:#}").contains("my.toml: line 2"), "{e:#}");
        let e = TrainConfig::layered_toml("task = \"walker\"\n", "my.toml", None, None, None).unwrap_err();
        assert!(format!("{e:#}").contains("walker"), "{e:#}");
        let e = TrainConfig::layered(Some(Path::new("/no/such.toml")), None, None, None).unwrap_err();
        assert!(format!("{e:#}").contains("/no/such.toml"), "{e:#}");
    }

    #[test]
    fn the_help_notes_name_the_task_and_its_algorithms() {
        assert_eq!(task_default_notes("ppo.min_log_std"), ["thrower: 0.0 (trgail, gail, ppo)"]);
        assert_eq!(task_default_notes("ppo.min_log_std_end"), ["thrower: -1.0 (trgail, gail, ppo)"]);
        for key in ["steps", "task", "algo", "task_defaults", "ppo.learning_rate"] {
            assert!(task_default_notes(key).is_empty(), "{key}");
        }
        assert!(task_default_notes("no.such.key").is_empty());
    }
}

//! Arguments of `trgail experiment ...`: the paper's experiment grid.

use super::parse_task;
use crate::commands::experiment::Row;
use clap::{Args, Subcommand};
use std::path::PathBuf;
use trgail_actor::Task;

/// `trgail experiment ...`
#[derive(Debug, Subcommand)]
pub enum ExperimentCommand {
    /// Train the grid task × demonstration trajectories × algorithm × seed, then write
    /// the results table beside the paper's numbers.
    ///
    /// Each run is an embedded `trgail train` (as `trgail train --config FILE --task T
    /// --algo A --trajectories K --seed S`) with the grid's values on top of --config (or
    /// the defaults). ppo uses no demonstrations, so it runs once per task and seed and
    /// its result fills every trajectory column.
    ///
    /// Files under --out: runs/NAME/ (each run's directory), cells/NAME.json (the
    /// result of each finished run), paper-table.md and paper-table.json (the table, from
    /// every cell found). NAME is TASK-ALGO-Ktraj-seedS ('+' written '-'; ppo:
    /// TASK-ppo-seedS).
    ///
    /// Resumable: finished runs are skipped ("cached"), so after a stop (Ctrl-C, a crash)
    /// the same command continues; a damaged cell file is run again. A cell made with
    /// other settings (say, another --steps) is never silently reused: the command
    /// refuses to start until you pick another --out or delete those cell files.
    /// --dry-run lists what would run and rebuilds the table.
    ///
    /// Example, a quick look: trgail experiment paper --tasks pusher --trajectories 1
    /// --algos trgail,ppo --seeds 1 --steps 100000 --eval-episodes 10 --out results-quick
    Paper(PaperArgs),
}

/// `trgail experiment paper` (the grid, the output directory and the run settings).
#[derive(Debug, Args)]
pub struct PaperArgs {
    /// Tasks, comma-separated: pusher, striker, thrower.
    #[arg(
        long,
        value_name = "TASK,...",
        value_delimiter = ',',
        value_parser = parse_task,
        default_value = "pusher,striker,thrower"
    )]
    pub tasks: Vec<Task>,
    /// Numbers of demonstration trajectories, comma-separated (the table's columns; each ≥ 1).
    #[arg(
        long,
        value_name = "K,...",
        value_delimiter = ',',
        value_parser = parse_trajectories,
        default_value = "1,5,10,15"
    )]
    pub trajectories: Vec<usize>,
    /// Rows, comma-separated: the algorithms trgail, gail, ppo, bc, bc+ppo, trgail+bc (BC
    /// pretraining, then TRGAIL: beyond the paper, not in the default grid), and the variants
    /// trgail:paper-weighting (w_il 1, ψ log D, the paper's weighting) and trgail:adaptive
    /// (the adaptive imitation schedule). ppo uses no demonstrations, so it runs once per task
    /// and seed and fills every column.
    #[arg(
        long,
        value_name = "ROW,...",
        value_delimiter = ',',
        value_parser = parse_row,
        default_value = "trgail,gail,ppo,bc,bc+ppo"
    )]
    pub algos: Vec<Row>,
    /// Number of seeds: runs seeds 0, 1, …, S−1.
    #[arg(long, value_name = "S", value_parser = parse_seed_count, default_value_t = 2)]
    pub seeds: u64,
    /// Explicit seeds instead of --seeds, comma-separated (e.g. 3,7).
    #[arg(long, value_name = "SEED,...", value_delimiter = ',', conflicts_with = "seeds")]
    pub seed_list: Option<Vec<u64>>,
    /// Env steps per run, comma-separated entries: N for every task, TASK=N for one task
    /// (a later entry wins), e.g. 1000000,thrower=3000000 [default: the config's steps,
    /// 1000000].
    #[arg(long, value_name = "N|TASK=N,...", value_delimiter = ',', value_parser = parse_steps)]
    pub steps: Vec<StepsEntry>,
    /// Output directory (created if missing).
    #[arg(long, value_name = "DIR", default_value = "results")]
    pub out: PathBuf,
    /// TOML config every run starts from (e.g. a previous run's D/config.toml); the grid
    /// sets task, algo, trajectories and seed, and --steps/--eval-episodes override it.
    #[arg(long, value_name = "FILE")]
    pub config: Option<PathBuf>,
    /// Start each run from its task's own defaults (today Thrower's σ floor for trgail, gail
    /// and ppo) under --config's keys; false = the global defaults for every task, as grids
    /// made before 2026-12-25 ran [default: the config's task_defaults, true].
    #[arg(long, value_name = "BOOL")]
    pub task_defaults: Option<bool>,
    /// Episodes of the deterministic evaluation of each run's best and final policy
    /// [default: the config's eval_episodes, 100].
    #[arg(long, value_name = "N", value_parser = parse_eval_episodes)]
    pub eval_episodes: Option<usize>,
    /// Record each run's traffic to runs/<name>/log.mcap (large; off by default).
    #[arg(long)]
    pub record: bool,
    /// Only list the runs (cached or to do) and rebuild the table from the finished ones.
    #[arg(long)]
    pub dry_run: bool,
}

/// One `--steps` entry: a budget for every task, or for one task.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StepsEntry {
    /// `N`: every task.
    All(u64),
    /// `TASK=N`: one task.
    Task(Task, u64),
}

impl PaperArgs {
    /// The last plain `N` of `--steps`: the budget of every task without its own entry.
    pub fn steps_all(&self) -> Option<u64> {
        self.steps.iter().rev().find_map(|e| match *e {
            StepsEntry::All(n) => Some(n),
            StepsEntry::Task(..) => None,
        })
    }

    /// The `--steps` budget of `task`: its last `TASK=N` entry, else [`Self::steps_all`];
    /// `None` when neither was given (the config's steps apply).
    pub fn steps_for(&self, task: Task) -> Option<u64> {
        let own = self.steps.iter().rev().find_map(|e| match *e {
            StepsEntry::Task(k, n) if k == task => Some(n),
            _ => None,
        });
        own.or_else(|| self.steps_all())
    }
}

fn parse_row(s: &str) -> Result<Row, String> {
    s.parse()
}

fn parse_positive(s: &str, what: &str) -> Result<u64, String> {
    match s.trim().parse::<u64>() {
        Ok(0) => Err(format!("{what} must be at least 1")),
        Ok(v) => Ok(v),
        Err(_) => Err(format!("{s:?} is not a whole number ({what})")),
    }
}

fn parse_trajectories(s: &str) -> Result<usize, String> {
    let v = parse_positive(s, "trajectories")?;
    usize::try_from(v).map_err(|_| format!("{s} trajectories is too many"))
}

fn parse_seed_count(s: &str) -> Result<u64, String> {
    parse_positive(s, "seeds")
}

fn parse_steps(s: &str) -> Result<StepsEntry, String> {
    match s.split_once('=') {
        None => parse_positive(s, "steps").map(StepsEntry::All),
        Some((task, n)) => {
            let task = parse_task(task.trim()).map_err(|e| format!("--steps {s:?}: {e}"))?;
            Ok(StepsEntry::Task(task, parse_positive(n, "steps")?))
        }
    }
}

fn parse_eval_episodes(s: &str) -> Result<usize, String> {
    let v = parse_positive(s, "eval-episodes")?;
    usize::try_from(v).map_err(|_| format!("{s} evaluation episodes is too many"))
}

#[cfg(test)]
mod tests {
    use super::super::{Cli, Command};
    use super::*;
    use crate::config::Algo;
    use clap::Parser;

    fn parse(args: &[&str]) -> Result<PaperArgs, String> {
        let argv = ["trgail", "experiment", "paper"].iter().chain(args);
        match Cli::try_parse_from(argv).map_err(|e| e.to_string())?.command {
            Command::Experiment(ExperimentCommand::Paper(a)) => Ok(a),
            other => panic!("parsed as {other:?}"),
        }
    }

    #[test]
    fn experiment_defaults_are_the_papers_grid() {
        let a = parse(&[]).unwrap();
        assert_eq!(a.tasks, Task::ALL.to_vec());
        assert_eq!(a.trajectories, vec![1, 5, 10, 15]);
        assert_eq!(a.algos, [Algo::Trgail, Algo::Gail, Algo::Ppo, Algo::Bc, Algo::BcPpo].map(Row::plain));
        assert_eq!(a.seeds, 2);
        assert_eq!(a.seed_list, None);
        assert_eq!((a.steps.is_empty(), a.eval_episodes, a.record, a.dry_run), (true, None, false, false));
        assert_eq!(a.steps_for(Task::Pusher), None);
        assert_eq!(a.out, PathBuf::from("results"));
    }

    #[test]
    fn experiment_lists_are_comma_separated() {
        let a = parse(&[
            "--tasks",
            "striker,pusher",
            "--trajectories",
            "5,1",
            "--algos",
            "bc+ppo,ppo,trgail:adaptive",
            "--seed-list",
            "3,7",
            "--steps",
            "2000",
            "--eval-episodes",
            "5",
            "--out",
            "r",
            "--record",
            "--dry-run",
        ])
        .unwrap();
        assert_eq!(a.tasks, vec![Task::Striker, Task::Pusher]);
        assert_eq!(a.trajectories, vec![5, 1]);
        assert_eq!(a.algos, [Algo::BcPpo, Algo::Ppo].map(Row::plain).into_iter().chain(["trgail:adaptive".parse().unwrap()]).collect::<Vec<_>>());
        assert_eq!(a.seed_list, Some(vec![3, 7]));
        assert_eq!((a.steps_for(Task::Thrower), a.eval_episodes, a.record, a.dry_run), (Some(2000), Some(5), true, true));
    }

    #[test]
    fn experiment_steps_take_per_task_budgets() {
        let a = parse(&["--steps", "thrower=3000,1000,pusher=5,thrower=4000"]).unwrap();
        assert_eq!(a.steps_for(Task::Thrower), Some(4000));
        assert_eq!(a.steps_for(Task::Pusher), Some(5));
        assert_eq!(a.steps_for(Task::Striker), Some(1000));
        let a = parse(&["--steps", "striker=7"]).unwrap();
        assert_eq!((a.steps_for(Task::Striker), a.steps_for(Task::Pusher)), (Some(7), None));
    }

    #[test]
    fn experiment_rejects_bad_values_with_clear_errors() {
        for (args, needle) in [
            (&["--tasks", "pusher,reacher"][..], "reacher"),
            (&["--tasks", "pusher,,striker"][..], "task"),
            (&["--algos", "trgail,sac"][..], "unknown algorithm"),
            (&["--trajectories", "1,0"][..], "trajectories must be at least 1"),
            (&["--trajectories", "1,x"][..], "not a whole number"),
            (&["--seeds", "0"][..], "seeds must be at least 1"),
            (&["--steps", "0"][..], "steps must be at least 1"),
            (&["--steps", "thrower=0"][..], "steps must be at least 1"),
            (&["--steps", "reacher=10"][..], "reacher"),
            (&["--steps", "thrower=x"][..], "not a whole number"),
            (&["--eval-episodes", "0"][..], "eval-episodes must be at least 1"),
            (&["--seeds", "3", "--seed-list", "1"][..], "cannot be used with"),
        ] {
            let err = parse(args).unwrap_err();
            assert!(err.contains(needle), "{args:?}: {err}");
        }
    }
}
